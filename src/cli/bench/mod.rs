//! `slowlight bench`: speed figures anyone can rerun. Shared machines are
//! noisy, so every comparison is against a baseline measured in the same run
//! and the same-run ratios are the figures to quote.
//!
//! * `bench rays [--rays N]`: nearest-hit Mrays/s of every back end in this
//!   build (Embree only with `--features embree`) on the Cornell box and a
//!   100k-triangle scene, coherent and incoherent rays, on 1 thread and on
//!   all threads (the global `--threads` sets "all"); BVH/Embree ratios.
//! * `bench mkpmap [--photons 10m] [--radiance DIR]`: slowlight's whole map
//!   pipeline (scene, trace, kd-tree, `.tpm` file) on the built-in Cornell
//!   box, run in a child process so that its peak RSS is the pipeline's own;
//!   stored photons/s, file bytes per photon and peak RSS. With Radiance,
//!   `oconv` and `mkpmap -apg FILE N -n THREADS` on the same scene file and
//!   the ratio of stored photons/s. Radiance's global map stores indirect
//!   photons only; its count is the one it prints.
//! * `bench render [--photons 1m] [--size 512] [-N 50] [--time 5ns]
//!   [--radiance DIR]`: a Cornell map, then a steady and a `density` frame
//!   rendered in process (frame time, estimates/s), and `slowlight rpict`
//!   on all threads and on one as processes; with Radiance, `mkpmap -apg`
//!   and `rpict -ab -1 -ap MAP N` (one thread: rpict has no `-n`) with the
//!   same view and size, and the speed ratios, process against process
//!   (load, render, write).
//!
//! * `bench gather [--photons 1m] [--ad 1024] [-N 50]`: slowlight's final
//!   gather against Radiance's `rtrace -ab 1 -aa 0 -ad M -ap MAP N` at the
//!   Cornell reference points (process against process, with each RMS
//!   error), then a gathered cube's cost against an ungathered one.
//!
//! * `bench patterns [--photons 1m]`: photon tracing with every material
//!   modified by a `.cal` colorfunc against plain materials, per emitted
//!   photon, same run (the function language's cost in the hot loop).
//!
//! Radiance is taken from `--radiance DIR` (a bin folder), else from PATH,
//! else from an installed pyradiance (`pip install pyradiance==1.3.1`);
//! `--no-radiance` skips it. Processes are timed with `wait4`: wall time,
//! CPU time (less affected by other jobs) and peak RSS. `--repeat N` keeps
//! the fastest of N runs of each measurement. Each subcommand prints a table
//! and a one-line summary; `--json FILE` also writes the figures as JSON.

use super::args::{parse_count, parse_time};
use super::demo::{cornell_view, CORNELL_RAD, CORNELL_VF};
use crate::geometry::bench::{cornell_scene, run_ray_bench, tessellated_scene, RayBenchResult};
use crate::geometry::Backend;
use crate::base::sampling::Rng;
use crate::pipeline::{DirectMode, EstimateConfig, FrameConfig, Renderer, World};
use crate::render::cube::CubeSettings;
use crate::scene::parser::LoadOptions;
use std::sync::Arc;
use crate::map::build::{build_map, MapSettings};
use crate::map::file::{load_tpm, write_tpm};
use crate::map::PHOTON_SIZE;
use crate::render::camera::Camera;
use crate::render::frame::{EyePath, FrameSettings, RenderContext};
use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;


mod cal;
mod cube;
mod gather;
mod harness;
mod mkpmap;
mod patterns;
mod radiance;
mod rays;
mod render;

use cal::*;
use cube::*;
use gather::*;
use harness::*;
use mkpmap::*;
use patterns::*;
use radiance::*;
use rays::*;
use render::*;

/// c in millimetres per second (the Cornell box is in mm).
const C_MM: f64 = crate::base::units::C_METRES_PER_SECOND * 1000.0;

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand, Debug)]
enum What {
    /// Ray casting: Mrays/s per back end, scene, ray kind and thread count.
    Rays(RaysArgs),
    /// Photon-map building: stored photons/s and peak memory, against Radiance's mkpmap.
    Mkpmap(MkpmapBenchArgs),
    /// Frames from a photon map: time and estimates/s, against Radiance's rpict.
    Render(RenderBenchArgs),
    /// The function language against rcalc: records/s on the same definitions and input.
    Cal(CalBenchArgs),
    /// The one-pass transient cube against a single frame at the same size and N.
    Cube(CubeBenchArgs),
    /// The final gather at the Cornell box's 14 reference points against Radiance's rtrace -ab 1 -ap, and a gathered cube's cost.
    Gather(GatherBenchArgs),
    /// Photon tracing with every material patterned by a .cal function, against plain materials.
    Patterns(PatternsBenchArgs),
    /// The measured part of `bench mkpmap`, run as a child process; prints JSON.
    #[command(hide = true)]
    Pipeline(PipelineArgs),
}

#[derive(Args, Debug)]
pub(super) struct RadianceOpts {
    /// Radiance's bin folder (with oconv, mkpmap, rpict). Default: PATH, then pyradiance.
    #[arg(long, value_name = "DIR")]
    radiance: Option<PathBuf>,
    /// Do not look for Radiance; slowlight figures only.
    #[arg(long, conflicts_with = "radiance")]
    no_radiance: bool,
    /// Also write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    match a.what {
        What::Rays(a) => bench_rays(a),
        What::Cal(a) => bench_cal(a),
        What::Mkpmap(a) => bench_mkpmap(a),
        What::Render(a) => bench_render(a),
        What::Cube(a) => bench_cube(a),
        What::Gather(a) => bench_gather(a),
        What::Patterns(a) => bench_patterns(a),
        What::Pipeline(a) => run_pipeline(a),
    }
}

/// Where and when a run was made, so a JSON file can be judged later.
#[derive(Serialize, Debug)]
struct Machine {
    cpu: String,
    cores: usize,
    threads: usize,
    /// 1-minute load average when the run started: high means noisy figures.
    load_average: Option<f64>,
    unix_time: u64,
    slowlight: &'static str,
}

impl Machine {
    fn now() -> Machine {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find_map(|l| {
                l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let load_average =
            std::fs::read_to_string("/proc/loadavg").ok().and_then(|s| s.split_whitespace().next()?.parse().ok());
        Machine {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            threads: rayon::current_num_threads(),
            load_average,
            unix_time: std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()),
            slowlight: env!("CARGO_PKG_VERSION"),
        }
    }

    fn print(&self) {
        let load = self.load_average.map_or("unknown".to_string(), |l| format!("{l:.2}"));
        println!("machine: {} ({} cores), {} threads, load average {load}", self.cpu, self.cores, self.threads);
    }
}

fn write_json<T: Serialize>(path: &Option<PathBuf>, value: &T) -> anyhow::Result<()> {
    if let Some(path) = path {
        let text = serde_json::to_string_pretty(value)?;
        std::fs::write(path, text + "\n").with_context(|| format!("{}: cannot write", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// This binary, with the thread count of this run.
pub(super) fn slowlight_command(threads: usize) -> anyhow::Result<Command> {
    let exe = std::env::current_exe().context("cannot find the slowlight executable")?;
    let mut cmd = Command::new(exe);
    cmd.arg("--threads").arg(threads.to_string());
    Ok(cmd)
}

/// The built-in Cornell box files (`cornell.rad`, `cornell.vf`) in `dir`.
pub(super) fn write_cornell(dir: &Path) -> anyhow::Result<PathBuf> {
    let rad = dir.join("cornell.rad");
    std::fs::write(&rad, CORNELL_RAD).with_context(|| format!("{}: cannot write", rad.display()))?;
    let vf = dir.join("cornell.vf");
    std::fs::write(&vf, CORNELL_VF).with_context(|| format!("{}: cannot write", vf.display()))?;
    Ok(rad)
}

/// A scene file loaded for the benchmarks (pure-Rust BVH, no shell).
pub(super) fn load_cornell(path: &Path) -> anyhow::Result<World> {
    World::load(&[path], &LoadOptions::default(), Backend::Bvh)
}

pub(super) fn file_size(path: &Path) -> anyhow::Result<u64> {
    Ok(std::fs::metadata(path).with_context(|| format!("{}: missing", path.display()))?.len())
}
