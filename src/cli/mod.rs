//! The `slowlight` command line (clap derive). Each subcommand lives in its
//! own file; Radiance-style commands (`mkpmap`, `rpict`, `rtrace`,
//! `gensky`, `gendaylit`) take their arguments verbatim so that Radiance
//! command lines can be pasted.

pub mod args;
mod bench;
pub(crate) mod calc;
mod check;
mod common;
mod cube;
mod demo;
mod estimate_opts;
mod info;
mod merge;
mod merge_maps;
mod mkpmap;
mod obj2mesh;
mod points;
mod preview;
mod probe;
mod render;
mod rtrace;
mod usage;
mod view_args;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(name = "slowlight", version, about = "Transient photon-map renderer for Radiance scenes: light in extreme slow motion.")]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// Memory budget in bytes (binary units: 8G = 8 GiB, 512M): mkpmap builds
    /// out of core past it, and queries keep the whole process within it (the
    /// scene, a map loaded whole or the blocks of one built so, a cube's buffers).
    #[arg(long, global = true, value_parser = crate::map::external::parse_mem)]
    mem: Option<u64>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Speed figures with same-run baselines (rays, mkpmap, render, cube; against Radiance when found).
    Bench(bench::BenchArgs),
    /// Run the built-in Cornell box demo (map, transient frames, steady frame).
    Demo(demo::DemoArgs),
    /// Parse a scene and print a summary (surfaces, materials, sources, bounds, power in W).
    Check(check::CheckArgs),
    /// Render a quick steady preview with direct light and shadows.
    Preview(preview::PreviewArgs),
    /// Radiance's mkpmap: `mkpmap -apt map.tpm 2m 2.99792458e11 scene.rad` (`mkpmap --help` lists its options).
    #[command(disable_help_flag = true)]
    Mkpmap(mkpmap::MkpmapArgs),
    /// Trace photons into a transient photon map (.tpm).
    Photons(mkpmap::PhotonsArgs),
    /// Print a photon map's header, with units, and verify its checksums.
    Info(info::InfoArgs),
    /// Join the shards of `mkpmap --shard K/N` into the map one process would write (same bytes).
    MergeMaps(merge_maps::MergeMapsArgs),
    /// Join the partial outputs of `render --shard K/N` and write the job's outputs (same bytes as one render).
    Merge(merge::MergeArgs),
    /// Write a photon map as a PLY point cloud coloured by time of flight.
    Points(points::PointsArgs),
    /// Render a frame from a photon map (format from the extension).
    Render(render::RenderArgs),
    /// Time profiles of irradiance at points, with rise times and decay constants.
    Probe(probe::ProbeArgs),
    /// Radiance's rpict: `rpict -ap map.tpm 100 5e-9 -vf view.vf scene.rad > frame.hdr` (`rpict --help` lists its options).
    #[command(disable_help_flag = true)]
    Rpict(render::RpictArgs),
    /// Radiance's rtrace: `rtrace -h -I -ap map.tpm 200 [T] scene.rad < points.txt` (`rtrace --help` lists its options).
    #[command(disable_help_flag = true)]
    Rtrace(rtrace::RtraceArgs),
    /// Radiance's rcalc: `calc -e '$1=sqrt($1)' -f file.cal < records`.
    #[command(disable_help_flag = true)]
    Calc(RawArgs),
    /// Radiance's obj2mesh (no materials): `obj2mesh in.obj out.rtm`.
    Obj2mesh(obj2mesh::Obj2meshArgs),
    /// Radiance's gensky, natively: prints the same sky primitives.
    #[command(disable_help_flag = true)]
    Gensky(RawArgs),
    /// Radiance's gendaylit (Perez all-weather sky), natively.
    #[command(disable_help_flag = true)]
    Gendaylit(RawArgs),
}

#[derive(clap::Args, Debug)]
struct RawArgs {
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
    args: Vec<String>,
}

/// Entry point used by the binary: prints errors as `slowlight: error: …`
/// and exits with status 1 (2 for usage errors, via clap).
pub fn main() -> ExitCode {
    let mut argv: Vec<String> = std::env::args().collect();
    if matches!(subcommand(&argv), Some("preview" | "render")) {
        argv = view_args::extract_view_options(argv);
    }
    let cli = Cli::parse_from(argv);
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("slowlight: error: cannot set up {n} threads: {e}");
            return ExitCode::FAILURE;
        }
    }
    if let Some(m) = cli.mem {
        let _ = args::MEM.set(m);
    }
    let result = match cli.command {
        Command::Bench(a) => bench::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Check(a) => check::run(a),
        Command::Preview(a) => preview::run(a),
        Command::Mkpmap(a) => mkpmap::run_mkpmap(a),
        Command::Photons(a) => mkpmap::run_photons(a),
        Command::Info(a) => info::run(a),
        Command::MergeMaps(a) => merge_maps::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Points(a) => points::run(a),
        Command::Render(a) => render::run_render(a),
        Command::Rpict(a) => render::run_rpict(a),
        Command::Probe(a) => probe::run(a),
        Command::Rtrace(a) => rtrace::run(a),
        Command::Calc(a) => calc::run(&a.args),
        Command::Obj2mesh(a) => obj2mesh::run(a),
        Command::Gensky(a) => print_generated(crate::scene::sky::gensky(&a.args)),
        Command::Gendaylit(a) => print_generated(crate::scene::sky::gendaylit(&a.args)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slowlight: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The subcommand's name, skipping the global `--threads N` before it.
fn subcommand(argv: &[String]) -> Option<&str> {
    let mut i = 1;
    while let Some(a) = argv.get(i) {
        match a.as_str() {
            "--threads" | "--mem" => i += 2,
            _ if a.starts_with("--threads=") || a.starts_with("--mem=") => i += 1,
            _ => return Some(a),
        }
    }
    None
}

fn print_generated(r: Result<String, String>) -> anyhow::Result<()> {
    print!("{}", r.map_err(anyhow::Error::msg)?);
    Ok(())
}
