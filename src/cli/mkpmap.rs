//! `slowlight mkpmap` (Radiance's form, pasted verbatim) and
//! `slowlight photons` (the friendly form): trace photons into a `.tpm` map.
//!
//! Radiance form: `mkpmap -apt map.tpm 2m 2.99792458e11 [-apr seed] [-lr N]
//! [-ld dist] [-fo+] [-n procs] [-t secs] [-v] [-apo[+|-|0] mod]
//! [-apO[+|-|0] modfile] scene.rad …`. Photon ports as Radiance's: surfaces
//! with modifier `mod` emit the distant sources' photons into the half-space
//! their normal points to (`+`, the default), the other one (`-`) or both
//! (`0`); `-apO` reads the modifiers from a file (whitespace-separated,
//! `#` comments). Unlike Radiance, light scattered outside (the ground)
//! still enters through the ports. The `photons` form takes `--port MOD`
//! and `--ports-file FILE` (forward ports).
//!
//! Both take `--shard K/N` (0 ≤ K < N): trace only the K-th of N contiguous
//! shares of the photons and write `FILE.shard-K-of-N`; `slowlight
//! merge-maps` joins the N files into the map one process writes, byte for
//! byte (the header records the command line without `--shard`).
//!
//! `--pass i` traces progressive pass i: its own photons, continuing the
//! sequence of passes 0 … i−1 (pass 0 is the default map). Estimates over
//! `-ap p0.tpm,p1.tpm,… N` shrink their bandwidth pass by pass.

use super::args::{fmt_time, parse_count, parse_units};
use super::common::SceneArgs;
use crate::geometry::Backend;
use crate::photons::distant::{PortSide, PortSpec};
use crate::map::build::{build_map, MapSettings};
use crate::base::units::C_METRES_PER_SECOND;
use crate::map::file::write_tpm;
use crate::map::PHOTON_SIZE;
use crate::map::merge::shard_path;
use crate::photons::trace::{Shard, TraceSettings};
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// Everything either form of the command sets.
#[derive(Debug)]
pub struct MapJob {
    pub output: PathBuf,
    pub count: u64,
    pub c: f64,
    pub seed: u64,
    pub max_bounces: u32,
    pub max_path: f32,
    pub overwrite: bool,
    pub verbose: bool,
    /// Photon ports for the distant sources.
    pub ports: Vec<PortSpec>,
    pub scene: SceneArgs,
    /// `--shard K/N` (even 0/1): write `output.shard-K-of-N` for merge-maps.
    pub shard: Option<Shard>,
    /// `--pass i`: progressive pass i (0 is the default map).
    pub pass: u64,
    /// `--mem SIZE`: past this budget, build out of core.
    pub mem: Option<u64>,
}

#[derive(Args, Debug)]
pub struct MkpmapArgs {
    /// Radiance mkpmap arguments, e.g. `-apt map.tpm 2m 2.99792458e11 scene.rad`.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
    pub args: Vec<String>,
}

#[derive(Args, Debug)]
pub struct PhotonsArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Number of photons to store (suffixes k and m: 2m = 2 million).
    #[arg(short = 'n', long = "count", default_value = "1m", value_parser = parse_count)]
    pub count: u64,
    /// Speed of light in scene units per second (2.99792458e11 for mm). Default: from --units.
    #[arg(long)]
    pub c: Option<f64>,
    /// Scene length unit, used when --c is not given (mm, cm, m, in, ft).
    #[arg(long, short = 'u', default_value = "m")]
    pub units: String,
    /// Output photon map (.tpm).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Maximum reflections per photon (0 = Russian roulette only).
    #[arg(long, default_value_t = 0)]
    pub max_bounces: u32,
    /// Maximum optical path length in scene units (default: unlimited).
    #[arg(long)]
    pub max_path: Option<f32>,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Surfaces with this modifier are photon ports for the sun and sky
    /// (normals pointing into the interior, as Radiance's -apo). Repeatable.
    #[arg(long = "port", value_name = "MOD")]
    pub ports: Vec<String>,
    /// File listing photon port modifiers (whitespace-separated, # comments), as Radiance's -apO.
    #[arg(long = "ports-file", value_name = "FILE")]
    pub ports_file: Option<PathBuf>,
    /// Trace only shard K of N (0-based) and write OUTPUT.shard-K-of-N; join them with merge-maps.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Progressive pass index: pass i traces its own photons (see -ap a.tpm,b.tpm,… N).
    #[arg(long, default_value_t = 0)]
    pub pass: u64,
}

pub fn run_photons(a: PhotonsArgs) -> anyhow::Result<()> {
    run_job(photons_job(a)?)
}

/// The job of the `photons` form.
fn photons_job(a: PhotonsArgs) -> anyhow::Result<MapJob> {
    let c = match a.c {
        Some(c) => c,
        None => C_METRES_PER_SECOND / parse_units(&a.units).map_err(anyhow::Error::msg)?,
    };
    let mut ports: Vec<PortSpec> = a.ports.iter().map(|m| PortSpec { modifier: m.clone(), side: PortSide::Forward }).collect();
    if let Some(f) = &a.ports_file {
        ports.extend(read_port_file(f, PortSide::Forward)?);
    }
    Ok(MapJob {
        output: a.output,
        ports,
        count: a.count,
        c,
        seed: a.seed,
        max_bounces: a.max_bounces,
        max_path: a.max_path.unwrap_or(f32::INFINITY),
        overwrite: a.force,
        verbose: true,
        scene: a.scene,
        shard: a.shard,
        pass: a.pass,
        mem: None,
    })
}

/// The `photons` form's arguments alone, to read a recorded command line.
#[derive(clap::Parser)]
struct PhotonsLine {
    #[command(flatten)]
    args: PhotonsArgs,
}

/// The settings that traced the map `name` with header `h`, read back from
/// its recorded command line (`mkpmap` or `photons` form), to trace more
/// passes of it (`--passes`, `--pass-of`). The scene is the one the
/// estimation command loads; `--mem` and `-n` are left out (the passes are
/// traced in memory, on the threads of this process).
pub fn pass_settings(name: &str, h: &crate::map::file::TpmHeader) -> anyhow::Result<MapSettings> {
    let words: Vec<String> = h.command_line.split_whitespace().map(String::from).collect();
    let mut i = 1;
    while let Some(w) = words.get(i) {
        match w.as_str() {
            "--mem" | "--threads" => i += 2,
            w if w.starts_with("--mem=") || w.starts_with("--threads=") => i += 1,
            _ => break,
        }
    }
    let context = || format!("{name}: reading the options of its recorded command line `{}` to trace its other passes", h.command_line);
    let mkpmap = words.get(i).map(String::as_str) == Some("mkpmap");
    let mut rest: Vec<String> = Vec::new();
    let mut k = i + 1;
    while k < words.len() {
        match words[k].as_str() {
            // mkpmap's -n is its number of processes (photons' -n its count).
            "-n" if mkpmap => k += 2,
            "--mem" => k += 2,
            _ => {
                rest.push(words[k].clone());
                k += 1;
            }
        }
    }
    let job = match words.get(i).map(String::as_str) {
        Some("mkpmap") => parse_mkpmap(&rest).with_context(context)?,
        Some("photons") => {
            let line = <PhotonsLine as clap::Parser>::try_parse_from(std::iter::once("photons".to_string()).chain(rest)).map_err(|e| anyhow::anyhow!("{}", e.render()))
                .with_context(context)?;
            photons_job(line.args).with_context(context)?
        }
        _ => bail!("{name}: its header records no mkpmap or photons command line (`{}`), so its other passes cannot be traced; make them with mkpmap --pass i", h.command_line),
    };
    anyhow::ensure!(
        job.c == h.c && job.seed == h.seed && job.max_bounces == h.max_bounces,
        "{name}: its recorded command line `{}` does not give its header's speed of light, seed and bounce limit; make its passes with mkpmap --pass i",
        h.command_line
    );
    Ok(map_settings(&job, h.command_line.clone()))
}

/// What `job` traces, recording `command_line`.
fn map_settings(job: &MapJob, command_line: String) -> MapSettings {
    MapSettings {
        trace: TraceSettings {
            target_stored: job.count,
            seed: job.seed,
            max_bounces: job.max_bounces,
            max_path: job.max_path,
            progress: true,
            shard: job.shard,
            pass: job.pass,
        },
        c: job.c,
        command_line,
        ports: job.ports.clone(),
    }
}

/// Port modifiers from a file: whitespace-separated words, `#` to end of line a comment.
fn read_port_file(path: &std::path::Path, side: PortSide) -> anyhow::Result<Vec<PortSpec>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read photon port file", path.display()))?;
    let ports: Vec<PortSpec> = text
        .lines()
        .flat_map(|l| l.split('#').next().unwrap_or("").split_whitespace())
        .map(|m| PortSpec { modifier: m.to_string(), side })
        .collect();
    anyhow::ensure!(!ports.is_empty(), "{}: no photon port modifiers in the file", path.display());
    Ok(ports)
}

/// The port side from the suffix of `-apo`/`-apO` (`+`, `-`, `0` or none).
fn port_side(opt: &str) -> Option<PortSide> {
    match opt.get(4..) {
        Some("" | "+") => Some(PortSide::Forward),
        Some("-") => Some(PortSide::Backward),
        Some("0") => Some(PortSide::Both),
        _ => None,
    }
}

fn value<'a>(args: &'a [String], i: usize, opt: &str, what: &str) -> anyhow::Result<&'a str> {
    args.get(i).map(String::as_str).with_context(|| format!("mkpmap: {opt} needs {what}"))
}

fn number<T: std::str::FromStr>(args: &[String], i: usize, opt: &str, what: &str) -> anyhow::Result<T> {
    let v = value(args, i, opt, what)?;
    v.parse().map_err(|_| anyhow::anyhow!("mkpmap: {opt} needs {what}, found '{v}'"))
}

/// Parses Radiance's mkpmap command line.
pub fn parse_mkpmap(args: &[String]) -> anyhow::Result<MapJob> {
    let mut out: Option<(PathBuf, u64, f64)> = None;
    let (mut seed, mut max_bounces, mut max_path, mut overwrite, mut verbose) = (0u64, 0u32, f32::INFINITY, false, false);
    let (mut allow_shell, mut illum_as_alternate) = (false, false);
    let mut backend = Backend::Bvh;
    let mut files = Vec::new();
    let mut ports = Vec::new();
    let mut shard = None;
    let mut pass = 0u64;
    let mut mem = None;
    let mut i = 0;
    while i < args.len() {
        let a = args[i].as_str();
        match a {
            "-apt" => {
                let file = value(args, i + 1, a, "a file name, a photon count and the speed of light")?;
                let n = parse_count(value(args, i + 2, a, "a photon count after the file name")?)
                    .map_err(|e| anyhow::anyhow!("mkpmap: -apt: {e}"))?;
                let c: f64 = number(args, i + 3, a, "the speed of light in scene units per second (2.99792458e11 for mm)")?;
                anyhow::ensure!(c.is_finite() && c > 0.0, "mkpmap: -apt: the speed of light must be positive, found {c}");
                out = Some((PathBuf::from(file), n, c));
                i += 4;
            }
            "-apg" | "-apc" | "-apd" | "-apv" | "-apC" | "-app" => {
                bail!("mkpmap: {a}: slowlight builds transient maps only; use -apt FILE COUNT C (C = speed of light in scene units per second)")
            }
            "-apr" => {
                seed = number(args, i + 1, a, "a seed (integer)")?;
                i += 2;
            }
            "-lr" | "-apm" => {
                let v: i64 = number(args, i + 1, a, "a bounce limit (integer)")?;
                max_bounces = v.max(0) as u32;
                i += 2;
            }
            "-ld" => {
                let v: f32 = number(args, i + 1, a, "a maximum path length in scene units")?;
                anyhow::ensure!(v > 0.0 && !v.is_nan(), "mkpmap: -ld must be positive, found {v}");
                max_path = v;
                i += 2;
            }
            "-fo+" | "-fo" => {
                overwrite = true;
                i += 1;
            }
            "-fo-" => {
                overwrite = false;
                i += 1;
            }
            "-n" => {
                let n: usize = number(args, i + 1, a, "a number of processes")?;
                anyhow::ensure!(n > 0, "mkpmap: -n must be at least 1");
                // The global pool may already be set by --threads; then it wins.
                let _ = rayon::ThreadPoolBuilder::new().num_threads(n).build_global();
                i += 2;
            }
            "-t" => {
                let _: f64 = number(args, i + 1, a, "a report interval in seconds")?;
                // Progress is always shown on a terminal; the interval is not needed.
                i += 2;
            }
            "-v" => {
                verbose = true;
                i += 1;
            }
            "-apD" | "-apM" => {
                let _: f64 = number(args, i + 1, a, "a number")?;
                eprintln!("mkpmap: note: {a} has no effect: slowlight sizes emission from a prepass");
                i += 2;
            }
            _ if (a.starts_with("-apo") || a.starts_with("-apO")) && port_side(a).is_some() => {
                let side = port_side(a).unwrap_or(PortSide::Forward);
                let v = value(args, i + 1, a, if a.starts_with("-apO") { "a file of port modifiers" } else { "a port modifier" })?;
                if a.starts_with("-apO") {
                    ports.extend(read_port_file(std::path::Path::new(v), side).map_err(|e| anyhow::anyhow!("mkpmap: {a}: {e}"))?);
                } else {
                    ports.push(PortSpec { modifier: v.to_string(), side });
                }
                i += 2;
            }
            "-api" | "-apI" | "-aps" | "-apS" => {
                bail!("mkpmap: {a} is not supported yet (regions of interest and virtual receivers)")
            }
            "--allow-shell" => {
                allow_shell = true;
                i += 1;
            }
            "--illum-as-alternate" => {
                illum_as_alternate = true;
                i += 1;
            }
            "--backend" => {
                backend = value(args, i + 1, a, "bvh or embree")?.parse()?;
                i += 2;
            }
            "--shard" => {
                shard = Some(value(args, i + 1, a, "K/N")?.parse().map_err(|e| anyhow::anyhow!("mkpmap: --shard: {e}"))?);
                i += 2;
            }
            "--pass" => {
                pass = number(args, i + 1, a, "a pass index (0, 1, 2 …)")?;
                i += 2;
            }
            "--mem" => {
                let v = value(args, i + 1, a, "a memory size (e.g. 8G, 512M)")?;
                mem = Some(crate::map::external::parse_mem(v).map_err(|e| anyhow::anyhow!("mkpmap: --mem: {e}"))?);
                i += 2;
            }
            _ if a.starts_with('-') && a.len() > 1 => bail!("mkpmap: unknown option '{a}'"),
            _ => {
                files.push(PathBuf::from(a));
                i += 1;
            }
        }
    }
    let Some((output, count, c)) = out else {
        bail!("mkpmap: no photon map requested; use -apt FILE COUNT C, e.g. -apt map.tpm 2m 2.99792458e11")
    };
    anyhow::ensure!(!files.is_empty(), "mkpmap: no scene files given");
    Ok(MapJob {
        output,
        count,
        c,
        seed,
        max_bounces,
        max_path,
        overwrite,
        verbose,
        ports,
        scene: SceneArgs { scene: files, allow_shell, illum_as_alternate, backend },
        shard,
        pass,
        mem,
    })
}

pub fn run_mkpmap(a: MkpmapArgs) -> anyhow::Result<()> {
    if super::usage::asked(&a.args, super::usage::MKPMAP) {
        return Ok(());
    }
    run_job(parse_mkpmap(&a.args)?)
}

/// The command line as recorded in the header: the program's file name and
/// its arguments without `--shard K/N` and `--threads N`, which do not
/// change the photons, so that joined shards and one process, on any
/// machine, write the same bytes.
fn recorded_command_line() -> String {
    let args: Vec<String> = std::env::args().collect();
    let program = args.first().map(|a| std::path::Path::new(a).file_name().map_or(a.clone(), |f| f.to_string_lossy().into_owned()));
    let mut kept: Vec<String> = program.into_iter().collect();
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--shard" | "--threads" => i += 2,
            a if a.starts_with("--shard=") || a.starts_with("--threads=") => i += 1,
            a => {
                kept.push(a.to_string());
                i += 1;
            }
        }
    }
    kept.join(" ")
}

pub fn run_job(job: MapJob) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let output = match job.shard {
        Some(s) => shard_path(&job.output, s.index, s.of),
        None => job.output.clone(),
    };
    if !job.overwrite && output.exists() {
        bail!("{}: exists; use -fo+ (or --force) to overwrite", output.display());
    }
    let world = job.scene.load()?;
    let t_load = t0.elapsed();
    let settings = map_settings(&job, recorded_command_line());
    let mem = job.mem.or(super::args::MEM.get().copied());
    if let Some(mem) = mem.filter(|&m| crate::map::external::needs_external(job.count, m)) {
        let e = crate::map::external::build_external(&world.scene, world.accel.as_ref(), &settings, mem, &output, job.overwrite)?;
        let h = &e.header;
        eprintln!(
            "mkpmap: stored {} photons ({:.1} MB) from {} emitted, out of core within --mem {}: {} traced parts, {} ranges split on disk, {} built in memory, {} blocks for queries in place",
            h.stored,
            (h.stored * PHOTON_SIZE as u64) as f64 / 1e6,
            h.emitted,
            crate::map::external::fmt_bytes(mem),
            e.parts,
            e.splits,
            e.leaves,
            h.paged.as_ref().map_or(0, |p| p.block_crcs.len())
        );
        eprintln!("mkpmap: path lengths up to {:.4} scene units (times up to {})", h.s_max, fmt_time(h.s_max as f64 / job.c));
        eprintln!("mkpmap: wrote {}", output.display());
        if job.verbose {
            eprintln!(
                "mkpmap: timings: scene {:.3} s, tracing {:.3} s, kd-tree {:.3} s, file {:.3} s; {:.2} M stored photons/s overall",
                t_load.as_secs_f64(),
                e.trace_time.as_secs_f64(),
                e.build_time.as_secs_f64(),
                e.write_time.as_secs_f64(),
                h.stored as f64 / 1e6 / t0.elapsed().as_secs_f64()
            );
        }
        return Ok(());
    }
    let built = build_map(&world.scene, world.accel.as_ref(), &settings)?;
    let t2 = Instant::now();
    write_tpm(&output, &built.header, &built.tree, job.overwrite)?;
    let t_write = t2.elapsed();
    let n = built.tree.len();
    let smax = built.tree.photons().iter().map(|p| p.s()).fold(0.0f32, f32::max);
    let p = built.header.total_power;
    eprintln!(
        "mkpmap: stored {n} photons ({} B each, {:.1} MB) from {} emitted; total power {:.4} {:.4} {:.4} W",
        PHOTON_SIZE,
        (n * PHOTON_SIZE) as f64 / 1e6,
        built.header.emitted,
        p[0],
        p[1],
        p[2]
    );
    eprintln!("mkpmap: path lengths up to {smax:.4} scene units (times up to {})", fmt_time(smax as f64 / job.c));
    match built.header.shard {
        Some(s) => eprintln!("mkpmap: wrote {} (shard {}/{}; join all {} with merge-maps)", output.display(), s.index, s.of, s.of),
        None => eprintln!("mkpmap: wrote {}", output.display()),
    }
    if job.verbose {
        eprintln!(
            "mkpmap: timings: scene {:.3} s, tracing {:.3} s, kd-tree {:.3} s, file {:.3} s; {:.2} M stored photons/s overall",
            t_load.as_secs_f64(),
            built.trace_time.as_secs_f64(),
            built.build_time.as_secs_f64(),
            t_write.as_secs_f64(),
            n as f64 / 1e6 / t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn seed_command_form_parses() {
        let j = parse_mkpmap(&args("-apt bonzo.tpm 100m 2.99792458e11 -apr 7 -lr 12 -ld 1e5 -fo+ scene.rad other.rad")).unwrap();
        assert_eq!(j.output, PathBuf::from("bonzo.tpm"));
        assert_eq!(j.count, 100_000_000);
        assert_eq!(j.c, 2.99792458e11);
        assert_eq!((j.seed, j.max_bounces, j.max_path, j.overwrite), (7, 12, 1e5, true));
        assert_eq!(j.scene.scene.len(), 2);
        assert!(j.ports.is_empty());
    }

    #[test]
    fn photon_port_options() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("ports.txt");
        std::fs::write(&f, "win_s  # the south window\nskylight\n").unwrap();
        let line = format!("-apt m.tpm 1k 299792458 -apo a -apo+ b -apo- c -apo0 d -apO- {} s.rad", f.display());
        let j = parse_mkpmap(&args(&line)).unwrap();
        let got: Vec<(&str, PortSide)> = j.ports.iter().map(|p| (p.modifier.as_str(), p.side)).collect();
        use PortSide::*;
        assert_eq!(got, [("a", Forward), ("b", Forward), ("c", Backward), ("d", Both), ("win_s", Backward), ("skylight", Backward)]);
        assert_eq!(j.scene.scene, [PathBuf::from("s.rad")]);
    }

    #[test]
    fn bad_mkpmap_lines_are_explained() {
        for (line, want) in [
            ("-apt map.tpm", "photon count"),
            ("-apt map.tpm 2m fast scene.rad", "speed of light"),
            ("-apt map.tpm 2m -1 scene.rad", "positive"),
            ("-apt map.tpm lots 3e8 scene.rad", "count"),
            ("-apg map.gpm 2m scene.rad", "transient maps only"),
            ("-apt map.tpm 2m 3e8", "no scene files"),
            ("scene.rad", "no photon map requested"),
            ("-apt map.tpm 2m 3e8 -xyz scene.rad", "unknown option"),
            ("-apt map.tpm 2m 3e8 -lr", "-lr needs"),
            ("-apt map.tpm 2m 3e8 -apo", "-apo needs a port modifier"),
            ("-apt map.tpm 2m 3e8 -apO /nonexistent/ports scene.rad", "cannot read photon port file"),
            ("-apt map.tpm 2m 3e8 -apox port scene.rad", "unknown option"),
        ] {
            let e = parse_mkpmap(&args(line)).unwrap_err().to_string();
            assert!(e.contains(want), "{line}: {e}");
        }
    }
}
