//! The `slowlight` command line (clap derive). Each subcommand lives in its
//! own file; Radiance-style commands (`mkpmap`, `rpict`, `rtrace`) take
//! their arguments verbatim so that Radiance command lines can be pasted.

pub mod args;
mod check;
mod common;
mod demo;
mod preview;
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
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the built-in Cornell box demo: check the scene and preview it.
    Demo(demo::DemoArgs),
    /// Parse a scene and print a summary (surfaces, materials, sources, bounds, power in W).
    Check(check::CheckArgs),
    /// Render a quick steady preview with direct light and shadows.
    Preview(preview::PreviewArgs),
}

/// Entry point used by the binary: prints errors as `slowlight: error: …`
/// and exits with status 1 (2 for usage errors, via clap).
pub fn main() -> ExitCode {
    let mut argv: Vec<String> = std::env::args().collect();
    if matches!(argv.get(1).map(String::as_str), Some("preview" | "render")) {
        argv = view_args::extract_view_options(argv);
    }
    let cli = Cli::parse_from(argv);
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("slowlight: error: cannot set up {n} threads: {e}");
            return ExitCode::FAILURE;
        }
    }
    let result = match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Check(a) => check::run(a),
        Command::Preview(a) => preview::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slowlight: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
