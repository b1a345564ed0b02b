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
//! Radiance is taken from `--radiance DIR` (a bin folder), else from PATH,
//! else from an installed pyradiance (`pip install pyradiance==1.3.1`);
//! `--no-radiance` skips it. Processes are timed with `wait4`: wall time,
//! CPU time (less affected by other jobs) and peak RSS. `--repeat N` keeps
//! the fastest of N runs of each measurement. Each subcommand prints a table
//! and a one-line summary; `--json FILE` also writes the figures as JSON.

use super::args::{parse_count, parse_time};
use super::common::{load, SceneArgs};
use super::demo::{cornell_view, CORNELL_RAD, CORNELL_VF};
use super::estimate_opts::EstimateOpts;
use super::render::{render_frame, FrameJob};
use crate::geometry::bench::{cornell_scene, run_ray_bench, tessellated_scene, RayBenchResult};
use crate::geometry::Backend;
use crate::shading::mean;
use crate::base::sampling::Rng;
use crate::photons::trace::TraceSettings;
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

/// The Cornell box is in millimetres: c in mm/s.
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
    /// The one-pass transient cube against a single frame at the same size and N.
    Cube(CubeBenchArgs),
    /// The measured part of `bench mkpmap`, run as a child process; prints JSON.
    #[command(hide = true)]
    Pipeline(PipelineArgs),
}

#[derive(Args, Debug)]
struct RaysArgs {
    /// Rays per measurement (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    rays: u64,
    /// Runs of each measurement; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Also write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct RadianceOpts {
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

#[derive(Args, Debug)]
struct MkpmapBenchArgs {
    /// Photons to store (suffixes k and m).
    #[arg(long, default_value = "10m", value_parser = parse_count)]
    photons: u64,
    /// Runs of each program; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    #[command(flatten)]
    radiance: RadianceOpts,
}

#[derive(Args, Debug)]
struct RenderBenchArgs {
    /// Photons in the map (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    photons: u64,
    /// Image size in pixels (square view, so square frames).
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Photons per estimate.
    #[arg(short = 'N', default_value_t = 50)]
    n: usize,
    /// Time of the `density` frame.
    #[arg(long, default_value = "5ns", value_parser = parse_time)]
    time: f64,
    /// Runs of each frame; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    #[command(flatten)]
    radiance: RadianceOpts,
}

#[derive(Args, Debug)]
struct CubeBenchArgs {
    /// Photons in the map (suffixes k and m).
    #[arg(long, default_value = "2m", value_parser = parse_count)]
    photons: u64,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 256)]
    size: u32,
    /// Photons per estimate, the same for the frame and the cube.
    #[arg(short = 'N', default_value_t = 100)]
    n: usize,
    /// Bins of the cube over 0..15 ns.
    #[arg(long, default_value_t = 300)]
    bins: usize,
    /// Runs of each; the fastest is kept.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Also write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct PipelineArgs {
    #[arg(long, value_parser = parse_count)]
    photons: u64,
    #[arg(short = 'o', long)]
    output: PathBuf,
    /// Scene in millimetres.
    scene: PathBuf,
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    match a.what {
        What::Rays(a) => bench_rays(a),
        What::Mkpmap(a) => bench_mkpmap(a),
        What::Render(a) => bench_render(a),
        What::Cube(a) => bench_cube(a),
        What::Pipeline(a) => {
            let times = pipeline(&a.scene, a.photons, &a.output)?;
            println!("{}", serde_json::to_string(&times)?);
            Ok(())
        }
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

// ---------------------------------------------------------------- rays

#[derive(Serialize)]
struct RaysReport {
    machine: Machine,
    results: Vec<RayBenchResult>,
    /// BVH Mrays/s over Embree Mrays/s for each scene, kind and thread count.
    bvh_over_embree: Vec<(String, &'static str, usize, f64)>,
}

fn bench_rays(a: RaysArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let mut backends = vec![Backend::Bvh];
    if cfg!(feature = "embree") {
        backends.push(Backend::Embree);
    }
    let rays = usize::try_from(a.rays).context("--rays is too large")?;
    let scenes = [(cornell_scene(), "cornell"), (tessellated_scene(100_000), "100k triangles")];
    let mut results: Vec<RayBenchResult> = Vec::new();
    // Each round measures every back end, so a disturbed moment is shared out.
    for _ in 0..a.repeat {
        for (scene, name) in &scenes {
            for r in run_ray_bench(scene, name, &backends, rays, machine.threads)? {
                let same = |b: &&mut RayBenchResult| {
                    b.scene == r.scene && b.backend == r.backend && b.kind == r.kind && b.threads == r.threads
                };
                match results.iter_mut().find(same) {
                    Some(best) if best.mrays_per_s >= r.mrays_per_s => {}
                    Some(best) => *best = r,
                    None => results.push(r),
                }
            }
        }
    }
    println!("best of {} runs each", a.repeat);
    println!("{:<16} {:<8} {:<11} {:>7} {:>10}", "scene", "backend", "rays", "threads", "Mrays/s");
    for r in &results {
        println!("{:<16} {:<8} {:<11} {:>7} {:>10.2}", r.scene, r.backend, r.kind, r.threads, r.mrays_per_s);
    }
    let mut ratios = Vec::new();
    for b in results.iter().filter(|r| r.backend == Backend::Bvh.name()) {
        let e = results.iter().find(|e| {
            e.backend == Backend::Embree.name() && e.scene == b.scene && e.kind == b.kind && e.threads == b.threads
        });
        if let Some(e) = e {
            let ratio = b.mrays_per_s / e.mrays_per_s;
            println!("bvh/embree {:<16} {:<11} {} threads: {ratio:.2}", b.scene, b.kind, b.threads);
            ratios.push((b.scene.clone(), b.kind, b.threads, ratio));
        }
    }
    let pick = |backend: Backend| {
        results.iter().find(|r| {
            r.backend == backend.name()
                && r.scene == "100k triangles"
                && r.kind == "incoherent"
                && r.threads == machine.threads
        })
    };
    let mut summary = format!(
        "bench rays: 100k triangles, incoherent, {} threads: bvh {:.2} Mrays/s",
        machine.threads,
        pick(Backend::Bvh).map_or(0.0, |r| r.mrays_per_s)
    );
    if let Some(e) = pick(Backend::Embree) {
        summary += &format!(", embree {:.2} Mrays/s", e.mrays_per_s);
    } else {
        summary += " (built without Embree: cargo build --release --features embree)";
    }
    println!("{summary}");
    write_json(&a.json, &RaysReport { machine, results, bvh_over_embree: ratios })
}

// ---------------------------------------------------------------- child processes

/// Wall time, CPU time and peak resident memory of one finished child process.
#[derive(Serialize, Clone, Copy, Debug)]
struct Measured {
    seconds: f64,
    /// User + system CPU seconds of the process and its waited-for children:
    /// less affected than wall time when other jobs share the cores.
    cpu_seconds: Option<f64>,
    /// Largest resident set of the process and its waited-for children, MB.
    peak_rss_mb: Option<f64>,
}

/// Runs `cmd` with stdout and stderr sent to files (no pipe can fill up),
/// and fails with the end of its stderr if it does not exit with 0.
fn measure(cmd: &mut Command, name: &str, stdout: &Path, stderr: &Path) -> anyhow::Result<Measured> {
    let open = |p: &Path| File::create(p).with_context(|| format!("{}: cannot create", p.display()));
    cmd.stdin(std::process::Stdio::null()).stdout(open(stdout)?).stderr(open(stderr)?);
    let t0 = Instant::now();
    let child = cmd.spawn().with_context(|| format!("cannot start {name} ({:?})", cmd.get_program()))?;
    let (status, usage) = wait_with_usage(child).with_context(|| format!("waiting for {name}"))?;
    let seconds = t0.elapsed().as_secs_f64();
    if !status.success() {
        let err = std::fs::read_to_string(stderr).unwrap_or_default();
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        bail!("{name} failed ({status}):\n{}", tail.join("\n"));
    }
    Ok(Measured {
        seconds,
        cpu_seconds: usage.map(|u| u.cpu_seconds),
        peak_rss_mb: usage.map(|u| u.peak_rss_bytes as f64 / 1e6),
    })
}

#[derive(Clone, Copy, Debug)]
struct Usage {
    cpu_seconds: f64,
    peak_rss_bytes: u64,
}

/// Waits with `wait4`, which returns the child's own resource usage
/// (std's `wait` does not).
#[cfg(unix)]
fn wait_with_usage(child: std::process::Child) -> std::io::Result<(std::process::ExitStatus, Option<Usage>)> {
    use std::os::unix::process::ExitStatusExt;
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain data, and wait4 only writes to the two
    // pointers for our own, not yet reaped, child.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        if unsafe { libc::wait4(pid, &mut status, 0, &mut ru) } == pid {
            break;
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    // Linux reports ru_maxrss in KiB.
    let usage =
        Usage { cpu_seconds: secs(ru.ru_utime) + secs(ru.ru_stime), peak_rss_bytes: ru.ru_maxrss as u64 * 1024 };
    Ok((std::process::ExitStatus::from_raw(status), Some(usage)))
}

#[cfg(not(unix))]
fn wait_with_usage(mut child: std::process::Child) -> std::io::Result<(std::process::ExitStatus, Option<Usage>)> {
    Ok((child.wait()?, None))
}

/// The fastest of `repeat` runs of `f` (by the seconds `time` reads from
/// its result): the run least disturbed by other jobs on the machine.
fn best_of<T>(repeat: u32, time: impl Fn(&T) -> f64, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<T> {
    let mut best = f()?;
    for _ in 1..repeat {
        let r = f()?;
        if time(&r) < time(&best) {
            best = r;
        }
    }
    Ok(best)
}

/// This binary, with the thread count of this run.
fn slowlight_command(threads: usize) -> anyhow::Result<Command> {
    let exe = std::env::current_exe().context("cannot find the slowlight executable")?;
    let mut cmd = Command::new(exe);
    cmd.arg("--threads").arg(threads.to_string());
    Ok(cmd)
}

/// The built-in Cornell box files (`cornell.rad`, `cornell.vf`) in `dir`.
fn write_cornell(dir: &Path) -> anyhow::Result<PathBuf> {
    let rad = dir.join("cornell.rad");
    std::fs::write(&rad, CORNELL_RAD).with_context(|| format!("{}: cannot write", rad.display()))?;
    let vf = dir.join("cornell.vf");
    std::fs::write(&vf, CORNELL_VF).with_context(|| format!("{}: cannot write", vf.display()))?;
    Ok(rad)
}

fn file_size(path: &Path) -> anyhow::Result<u64> {
    Ok(std::fs::metadata(path).with_context(|| format!("{}: missing", path.display()))?.len())
}

// ---------------------------------------------------------------- Radiance

/// A Radiance installation: its bin folder and, if it has one beside it,
/// the library path its programs need (`rayinit.cal`).
#[derive(Debug)]
struct Radiance {
    bin: PathBuf,
    raypath: Option<std::ffi::OsString>,
    version: String,
}

const RADIANCE_TOOLS: [&str; 3] = ["oconv", "mkpmap", "rpict"];

fn has_tools(dir: &Path) -> bool {
    RADIANCE_TOOLS.iter().all(|t| dir.join(t).is_file())
}

impl Radiance {
    fn at(bin: PathBuf) -> Radiance {
        // pyradiance keeps rayinit.cal in ../lib, an installation in ../lib/ray.
        let lib = [bin.join("../lib"), bin.join("../lib/ray")].into_iter().find(|d| d.join("rayinit.cal").is_file());
        let raypath = lib.map(|lib| {
            let mut paths = vec![PathBuf::from("."), lib];
            if let Some(old) = std::env::var_os("RAYPATH") {
                paths.extend(std::env::split_paths(&old));
            }
            std::env::join_paths(paths).unwrap_or_default()
        });
        let mut r = Radiance { bin, raypath, version: String::new() };
        r.version = r
            .command("rpict")
            .arg("-version")
            .output()
            .ok()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .filter(|v| !v.is_empty())
            .unwrap_or_else(|| "Radiance".to_string());
        r
    }

    fn command(&self, tool: &str) -> Command {
        let mut cmd = Command::new(self.bin.join(tool));
        if let Some(p) = &self.raypath {
            cmd.env("RAYPATH", p);
        }
        cmd
    }
}

fn find_radiance(opts: &RadianceOpts) -> anyhow::Result<Option<Radiance>> {
    if opts.no_radiance {
        return Ok(None);
    }
    if let Some(dir) = &opts.radiance {
        anyhow::ensure!(
            has_tools(dir),
            "{}: --radiance needs Radiance's bin folder, with {}",
            dir.display(),
            RADIANCE_TOOLS.join(", ")
        );
        return Ok(Some(Radiance::at(dir.clone())));
    }
    let on_path = std::env::var_os("PATH").and_then(|p| std::env::split_paths(&p).find(|d| has_tools(d)));
    let from_python = || {
        let out = Command::new("python3")
            .args(["-c", "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))"])
            .output()
            .ok()
            .filter(|o| o.status.success())?;
        let bin = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()).join("bin");
        has_tools(&bin).then_some(bin)
    };
    match on_path.or_else(from_python) {
        Some(bin) => Ok(Some(Radiance::at(bin))),
        None => {
            eprintln!("bench: Radiance not found (give --radiance DIR, or pip install pyradiance==1.3.1); slowlight figures only");
            Ok(None)
        }
    }
}

/// The stored photon count in `mkpmap -v` output: `Saving FILE (N photons)`.
fn radiance_stored(stderr: &str) -> Option<u64> {
    stderr
        .lines()
        .filter(|l| l.trim_start().starts_with("Saving"))
        .find_map(|l| l.rsplit_once('(')?.1.split_whitespace().next()?.parse().ok())
}

/// `oconv cornell.rad > cornell.oct` in `dir`.
fn radiance_octree(rad: &Radiance, dir: &Path) -> anyhow::Result<Measured> {
    let mut cmd = rad.command("oconv");
    cmd.current_dir(dir).arg("cornell.rad");
    measure(&mut cmd, "oconv", &dir.join("cornell.oct"), &dir.join("oconv.err"))
}

/// `mkpmap -v -apg cornell.gpm N -n THREADS -fo+ cornell.oct` in `dir`:
/// its time and the stored count it prints.
fn radiance_mkpmap(rad: &Radiance, dir: &Path, photons: u64, threads: usize) -> anyhow::Result<(Measured, u64)> {
    let mut cmd = rad.command("mkpmap");
    cmd.current_dir(dir).args([
        "-v",
        "-apg",
        "cornell.gpm",
        &photons.to_string(),
        "-n",
        &threads.to_string(),
        "-fo+",
        "cornell.oct",
    ]);
    let err = dir.join("mkpmap.err");
    let m = measure(&mut cmd, "Radiance mkpmap", &dir.join("mkpmap.out"), &err)?;
    let text = std::fs::read_to_string(&err).unwrap_or_default();
    let stored = radiance_stored(&text)
        .with_context(|| format!("{}: no 'Saving FILE (N photons)' line in mkpmap -v output", err.display()))?;
    Ok((m, stored))
}

// ---------------------------------------------------------------- mkpmap

/// What the pipeline child reports; seconds per stage.
#[derive(Serialize, Deserialize, Clone, Debug)]
struct PipelineTimes {
    stored: u64,
    emitted: u64,
    scene_s: f64,
    trace_s: f64,
    tree_s: f64,
    write_s: f64,
    total_s: f64,
    file_bytes: u64,
}

/// Scene, trace, kd-tree and file: what `slowlight photons` does.
fn pipeline(scene: &Path, photons: u64, output: &Path) -> anyhow::Result<PipelineTimes> {
    let t0 = Instant::now();
    let loaded = load(&SceneArgs { scene: vec![scene.to_path_buf()], allow_shell: false, backend: Backend::Bvh })?;
    let scene_s = t0.elapsed().as_secs_f64();
    let settings = MapSettings {
        trace: TraceSettings { target_stored: photons, progress: false, ..Default::default() },
        c: C_MM,
        command_line: "slowlight bench pipeline".into(),
    };
    let built = build_map(&loaded.scene, loaded.accel.as_ref(), &settings)?;
    let t1 = Instant::now();
    write_tpm(output, &built.header, &built.tree, true)?;
    let write_s = t1.elapsed().as_secs_f64();
    Ok(PipelineTimes {
        stored: built.tree.len() as u64,
        emitted: built.header.emitted,
        scene_s,
        trace_s: built.trace_time.as_secs_f64(),
        tree_s: built.build_time.as_secs_f64(),
        write_s,
        total_s: t0.elapsed().as_secs_f64(),
        file_bytes: file_size(output)?,
    })
}

/// One program's map-building figures.
#[derive(Serialize, Debug)]
struct MapRow {
    program: String,
    /// Photons stored in the map (Radiance's global map: indirect only).
    stored: u64,
    /// Process wall time, seconds.
    seconds: f64,
    stored_per_s: f64,
    /// Process CPU time (all threads and children), seconds.
    cpu_seconds: Option<f64>,
    stored_per_cpu_s: Option<f64>,
    file_bytes_per_photon: f64,
    peak_rss_mb: Option<f64>,
}

impl MapRow {
    fn new(program: String, stored: u64, m: Measured, file_bytes: u64) -> MapRow {
        MapRow {
            program,
            stored,
            seconds: m.seconds,
            stored_per_s: stored as f64 / m.seconds.max(1e-9),
            cpu_seconds: m.cpu_seconds,
            stored_per_cpu_s: m.cpu_seconds.map(|c| stored as f64 / c.max(1e-9)),
            file_bytes_per_photon: file_bytes as f64 / stored.max(1) as f64,
            peak_rss_mb: m.peak_rss_mb,
        }
    }
}

#[derive(Serialize)]
struct MkpmapReport {
    machine: Machine,
    requested: u64,
    photon_record_bytes: usize,
    slowlight_stages: PipelineTimes,
    rows: Vec<MapRow>,
    radiance_oconv_s: Option<f64>,
    /// slowlight stored photons per wall-clock second over Radiance's.
    ratio: Option<f64>,
    /// The same per CPU second (per core).
    ratio_cpu: Option<f64>,
}

fn print_map_rows(rows: &[MapRow]) {
    println!(
        "{:<16} {:>12} {:>9} {:>11} {:>9} {:>13} {:>10} {:>12}",
        "program", "stored", "seconds", "M stored/s", "CPU s", "M stored/CPU", "file B/ph", "peak RSS MB"
    );
    for r in rows {
        let opt = |v: Option<f64>, scale: f64| v.map_or("-".to_string(), |v| format!("{:.3}", v * scale));
        println!(
            "{:<16} {:>12} {:>9.3} {:>11.3} {:>9} {:>13} {:>10.2} {:>12}",
            r.program,
            r.stored,
            r.seconds,
            r.stored_per_s / 1e6,
            opt(r.cpu_seconds, 1.0),
            opt(r.stored_per_cpu_s, 1e-6),
            r.file_bytes_per_photon,
            r.peak_rss_mb.map_or("-".to_string(), |m| format!("{m:.1}"))
        );
    }
}

fn bench_mkpmap(a: MkpmapBenchArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let radiance = find_radiance(&a.radiance)?;
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let dir = tmp.path();
    let rad_file = write_cornell(dir)?;

    let tpm = dir.join("cornell.tpm");
    let json = dir.join("pipeline.json");
    let (m, stages) = best_of(
        a.repeat,
        |r: &(Measured, PipelineTimes)| r.0.seconds,
        || {
            let mut cmd = slowlight_command(machine.threads)?;
            cmd.args(["bench", "pipeline", "--photons", &a.photons.to_string(), "-o"]).arg(&tpm).arg(&rad_file);
            let m = measure(&mut cmd, "slowlight bench pipeline", &json, &dir.join("pipeline.err"))?;
            let stages: PipelineTimes = serde_json::from_str(&std::fs::read_to_string(&json)?)
                .with_context(|| format!("{}: unexpected output of the pipeline child", json.display()))?;
            // Not needed any more: free the disk space before the next map is written.
            std::fs::remove_file(&tpm).ok();
            Ok((m, stages))
        },
    )?;
    let mut rows = vec![MapRow::new("slowlight".into(), stages.stored, m, stages.file_bytes)];

    let mut oconv_s = None;
    if let Some(rad) = &radiance {
        oconv_s = Some(radiance_octree(rad, dir)?.seconds);
        let gpm = dir.join("cornell.gpm");
        let (m, stored, bytes) = best_of(
            a.repeat,
            |r: &(Measured, u64, u64)| r.0.seconds,
            || {
                let (m, stored) = radiance_mkpmap(rad, dir, a.photons, machine.threads)?;
                Ok((m, stored, file_size(&gpm)?))
            },
        )?;
        rows.push(MapRow::new(rad.version.clone(), stored, m, bytes));
    }
    println!("best of {} runs each", a.repeat);

    print_map_rows(&rows);
    println!(
        "slowlight stages: scene {:.3} s, trace {:.3} s, kd-tree {:.3} s, file {:.3} s; {} B per photon in memory; {} emitted",
        stages.scene_s, stages.trace_s, stages.tree_s, stages.write_s, PHOTON_SIZE, stages.emitted
    );
    if let Some(s) = oconv_s {
        println!("Radiance oconv {s:.3} s (not counted); its global map stores indirect photons only");
    }
    let ratio = rows.get(1).map(|r| rows[0].stored_per_s / r.stored_per_s);
    let ratio_cpu = rows.get(1).and_then(|r| Some(rows[0].stored_per_cpu_s? / r.stored_per_cpu_s?));
    let mut summary = format!(
        "bench mkpmap: slowlight {:.3} M stored photons/s ({} threads)",
        rows[0].stored_per_s / 1e6,
        machine.threads
    );
    if let (Some(r), Some(row)) = (ratio, rows.get(1)) {
        summary +=
            &format!(", Radiance mkpmap {:.3} M/s: slowlight/Radiance {r:.2} (target >= 10)", row.stored_per_s / 1e6);
        if let Some(rc) = ratio_cpu {
            summary += &format!(", per CPU second {rc:.2}");
        }
    }
    println!("{summary}");
    let report = MkpmapReport {
        machine,
        requested: a.photons,
        photon_record_bytes: PHOTON_SIZE,
        slowlight_stages: stages,
        rows,
        radiance_oconv_s: oconv_s,
        ratio,
        ratio_cpu,
    };
    write_json(&a.radiance.json, &report)
}

// ---------------------------------------------------------------- render

#[derive(Serialize, Debug)]
struct RenderRow {
    step: String,
    program: String,
    threads: usize,
    seconds: f64,
    /// CPU seconds, all threads (in process: of this process over the step).
    cpu_seconds: Option<f64>,
    estimates_per_s: Option<f64>,
}

impl RenderRow {
    fn new(step: String, program: &str, threads: usize, seconds: f64, cpu_seconds: Option<f64>) -> RenderRow {
        RenderRow { step, program: program.to_string(), threads, seconds, cpu_seconds, estimates_per_s: None }
    }
}

#[derive(Serialize)]
struct RenderReport {
    machine: Machine,
    width: u32,
    height: u32,
    n: usize,
    photons: u64,
    /// Photon-map estimates per frame (diffuse eye-path vertices).
    estimates: u64,
    rows: Vec<RenderRow>,
    /// Mean pixel values of the steady frames, W/sr/m²: slowlight, Radiance.
    mean_radiance: (f64, Option<f64>),
    /// Radiance rpict wall time over slowlight rpict wall time, all threads and one.
    speedup: Option<f64>,
    speedup_one_thread: Option<f64>,
    /// Radiance rpict CPU time over slowlight rpict CPU time (all threads).
    speedup_cpu: Option<f64>,
    /// The same with `--no-interp` (one photon search per pixel), all threads.
    speedup_no_interp: Option<f64>,
}

/// CPU seconds this process has used so far, all threads.
#[cfg(unix)]
fn own_cpu_seconds() -> Option<f64> {
    // SAFETY: getrusage only writes the rusage it is given.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return None;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some(secs(ru.ru_utime) + secs(ru.ru_stime))
}

#[cfg(not(unix))]
fn own_cpu_seconds() -> Option<f64> {
    None
}

/// Runs `f`, returning its value, wall seconds and CPU seconds.
fn timed<T>(f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<(T, f64, Option<f64>)> {
    let (c0, t0) = (own_cpu_seconds(), Instant::now());
    let v = f()?;
    let cpu = own_cpu_seconds().zip(c0).map(|(c1, c0)| c1 - c0);
    Ok((v, t0.elapsed().as_secs_f64(), cpu))
}

/// Photon-map estimates a frame makes: one per diffuse side with a non-zero
/// weight at each diffuse eye-path vertex, as `RenderContext::shade` does.
fn count_estimates(
    ctx: &RenderContext<'_, impl AsRef<[crate::map::Photon]> + Sync>,
    camera: &Camera,
    w: u32,
    h: u32,
) -> u64 {
    let settings = FrameSettings::default();
    let mut path = EyePath::default();
    let mut count = 0u64;
    for y in 0..h {
        for x in 0..w {
            let mut rng = Rng::new(settings.seed, y as u64 * w as u64 + x as u64);
            let Some((ray, tmax)) = camera.ray(x as f64 + 0.5, y as f64 + 0.5) else {
                continue;
            };
            ctx.trace_eye(ray, tmax, settings.max_depth, &mut rng, &mut path);
            for v in &path.vertices {
                count += (mean(v.weight_r) > 0.0) as u64 + (mean(v.weight_t) > 0.0) as u64;
            }
        }
    }
    count
}

fn mean_value(pixels: &[[f32; 3]]) -> f64 {
    pixels.iter().map(|p| mean(*p) as f64).sum::<f64>() / pixels.len().max(1) as f64
}

fn bench_render(a: RenderBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.size > 0 && a.size <= 16384, "--size must be between 1 and 16384 pixels");
    let machine = Machine::now();
    machine.print();
    let threads = machine.threads;
    let radiance = find_radiance(&a.radiance)?;
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let dir = tmp.path();
    let rad_file = write_cornell(dir)?;
    let mut rows = Vec::new();

    let tpm = dir.join("cornell.tpm");
    let ((loaded, map), seconds, cpu) = timed(|| {
        let loaded = load(&SceneArgs { scene: vec![rad_file.clone()], allow_shell: false, backend: Backend::Bvh })?;
        let settings = MapSettings {
            trace: TraceSettings { target_stored: a.photons, progress: false, ..Default::default() },
            c: C_MM,
            command_line: "slowlight bench render".into(),
        };
        let built = build_map(&loaded.scene, loaded.accel.as_ref(), &settings)?;
        write_tpm(&tpm, &built.header, &built.tree, true)?;
        Ok((loaded, load_tpm(&tpm, false)?))
    })?;
    rows.push(RenderRow::new(format!("map, {} photons", map.tree.len()), "slowlight", threads, seconds, cpu));

    let view = cornell_view()?;
    let (w, h) = view.resolution(a.size, a.size, 1.0);
    let est =
        EstimateOpts::default();
    let mut job =
        FrameJob { view, width: w, height: h, time: None, n: a.n, spp: 1, interpolate: true, exposure: None, outputs: vec![], est };
    let estimates = {
        let r = job.est.resolve(&map, a.n, None)?;
        count_estimates(&loaded.context(&map, &r), &Camera::new(&job.view, w, h)?, w, h)
    };
    let mut steady_mean = 0.0;
    for (time, interpolate) in [(None, true), (None, false), (Some(a.time), true)] {
        (job.time, job.interpolate) = (time, interpolate);
        let label = match time {
            None if interpolate => format!("steady {w}x{h} N={}", a.n),
            None => "same, --no-interp".to_string(),
            Some(t) => format!("density {}, N={}", super::args::fmt_time(t), a.n),
        };
        // Set-up (map statistics for the automatic radius) and frame apart:
        // only the frame makes estimates.
        let (r, seconds, cpu) = timed(|| job.est.resolve(&map, a.n, time))?;
        rows.push(RenderRow::new("estimator set-up".into(), "slowlight", threads, seconds, cpu));
        let (pixels, seconds, cpu) =
            best_of(a.repeat, |t: &(_, f64, _)| t.1, || timed(|| render_frame(&loaded, &map, &r, &job)))?;
        if time.is_none() && interpolate {
            steady_mean = mean_value(&pixels);
        }
        let mut row = RenderRow::new(label, "slowlight", threads, seconds, cpu);
        row.estimates_per_s = Some(estimates as f64 / seconds.max(1e-9));
        rows.push(row);
    }

    // The same frame as processes, slowlight's and Radiance's, end to end.
    let (n, size) = (a.n.to_string(), a.size.to_string());
    let mut thread_counts = vec![threads];
    if threads > 1 {
        thread_counts.push(1);
    }
    // rpict[0]: all threads, rpict[1]: all threads with --no-interp, then one thread.
    let mut rpict = Vec::new();
    let mut runs = vec![(threads, true), (threads, false)];
    if threads > 1 {
        runs.push((1, true));
    }
    for (t, interpolate) in runs {
        let mut cmd = slowlight_command(t)?;
        cmd.current_dir(dir)
            .args(["rpict", "-ap", "cornell.tpm", &n, "-x", &size, "-y", &size, "-vf", "cornell.vf"])
            .args(["-o", "slowlight.hdr", "cornell.rad"]);
        if !interpolate {
            cmd.arg("--no-interp");
        }
        let (out, err) = (dir.join("rpict.out"), dir.join("rpict.err"));
        let m = best_of(a.repeat, |m: &Measured| m.seconds, || measure(&mut cmd, "slowlight rpict", &out, &err))?;
        let label = if interpolate { "rpict process" } else { "rpict --no-interp process" };
        rows.push(RenderRow::new(label.into(), "slowlight", t, m.seconds, m.cpu_seconds));
        rpict.push(m);
    }
    let mut radiance_mean = None;
    let (mut speedup, mut speedup_one, mut speedup_cpu, mut speedup_no_interp) = (None, None, None, None);
    if let Some(rad) = &radiance {
        radiance_octree(rad, dir)?;
        let (m, stored) = radiance_mkpmap(rad, dir, a.photons, threads)?;
        rows.push(RenderRow::new(
            format!("mkpmap -apg, {stored} photons"),
            &rad.version,
            threads,
            m.seconds,
            m.cpu_seconds,
        ));
        let mut cmd = rad.command("rpict");
        cmd.current_dir(dir).args(["-ab", "-1", "-ap", "cornell.gpm", &n, "-x", &size, "-y", &size]);
        cmd.args(["-vf", "cornell.vf", "cornell.oct"]);
        let hdr = dir.join("radiance.hdr");
        let err = dir.join("rpict-radiance.err");
        let m = best_of(a.repeat, |m: &Measured| m.seconds, || measure(&mut cmd, "Radiance rpict", &hdr, &err))?;
        rows.push(RenderRow::new("rpict -ab -1 process".into(), &rad.version, 1, m.seconds, m.cpu_seconds));
        let (_, _, pixels, _) = crate::output::hdr::read_hdr_file(&hdr)?;
        radiance_mean = Some(mean_value(&pixels));
        speedup = Some(m.seconds / rpict[0].seconds);
        speedup_no_interp = Some(m.seconds / rpict[1].seconds);
        speedup_one = rpict.get(2).map(|s| m.seconds / s.seconds);
        speedup_cpu = m.cpu_seconds.zip(rpict[0].cpu_seconds).map(|(r, s)| r / s);
    }

    println!(
        "{:<28} {:<16} {:>7} {:>9} {:>9} {:>13}",
        "step", "program", "threads", "seconds", "CPU s", "M estimates/s"
    );
    for r in &rows {
        let opt = |v: Option<f64>, scale: f64| v.map_or("-".to_string(), |v| format!("{:.3}", v * scale));
        let (cpu, eps) = (opt(r.cpu_seconds, 1.0), opt(r.estimates_per_s, 1e-6));
        println!("{:<28} {:<16} {:>7} {:>9.3} {cpu:>9} {eps:>13}", r.step, r.program, r.threads, r.seconds);
    }
    println!("best of {} runs of each frame; {estimates} estimates per frame; steady mean pixel: slowlight {steady_mean:.4} W/sr/m²", a.repeat);
    if let Some(m) = radiance_mean {
        println!("Radiance steady mean pixel {m:.4} W/sr/m² (direct light by shadow rays, indirect from its map)");
    }
    let mut summary = format!(
        "bench render: {w}x{h} N={} steady frame, slowlight rpict {:.3} s ({threads} threads)",
        a.n, rpict[0].seconds
    );
    if let (Some(s), Some(rad_row)) = (speedup, rows.last()) {
        summary += &format!(
            ", Radiance rpict {:.3} s (1 thread): speed ratio Radiance time/slowlight time {s:.2} (target >= 5)",
            rad_row.seconds
        );
        if let Some(s) = speedup_no_interp {
            summary += &format!(", {s:.2} with --no-interp (one photon search per pixel)");
        }
        if let Some(s1) = speedup_one {
            summary += &format!(", {s1:.2} with slowlight on 1 thread");
        }
        if let Some(sc) = speedup_cpu {
            summary += &format!(", {sc:.2} in CPU time");
        }
    }
    println!("{summary}");
    let report = RenderReport {
        machine,
        width: w,
        height: h,
        n: a.n,
        photons: a.photons,
        estimates,
        rows,
        mean_radiance: (steady_mean, radiance_mean),
        speedup,
        speedup_one_thread: speedup_one,
        speedup_cpu,
        speedup_no_interp,
    };
    write_json(&a.radiance.json, &report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radiance_stored_count_is_read_from_mkpmap_output() {
        let text = "\nPhoton distribution @ 2 procs\n\tMAIN PASS on source light (128 partitions)\n\nBuilding global photon map\n\nSaving cornell.gpm (998149 photons)\n";
        assert_eq!(radiance_stored(text), Some(998149));
        assert_eq!(radiance_stored("Building global photon map\n"), None);
        assert_eq!(radiance_stored("Saving x.gpm (many photons)\n"), None);
    }

    #[test]
    fn measured_child_reports_status_and_memory() {
        let dir = tempfile::tempdir().unwrap();
        let (out, err) = (dir.path().join("out"), dir.path().join("err"));
        let m = measure(Command::new("sh").args(["-c", "echo hello"]), "sh", &out, &err).unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "hello\n");
        assert!(m.seconds >= 0.0);
        // Any running process has some resident memory, and sh far less than 1 GB.
        let rss = m.peak_rss_mb.unwrap();
        assert!(rss > 0.0 && rss < 1000.0, "{rss} MB");
        // A single-threaded busy loop: CPU time is positive and cannot exceed
        // wall time (plus the kernel's 1-tick accounting granularity).
        let busy = "i=0; while [ $i -lt 100000 ]; do i=$((i+1)); done";
        let m = measure(Command::new("sh").args(["-c", busy]), "sh", &out, &err).unwrap();
        let cpu = m.cpu_seconds.unwrap();
        assert!(cpu > 0.0 && cpu <= m.seconds + 0.01, "{cpu} s CPU in {} s", m.seconds);
        let e = measure(Command::new("sh").args(["-c", "echo broken >&2; exit 3"]), "sh", &out, &err).unwrap_err();
        let e = format!("{e:#}");
        assert!(e.contains("sh failed") && e.contains('3') && e.contains("broken"), "{e}");
    }

    #[test]
    fn best_of_keeps_the_fastest_run_and_stops_on_errors() {
        let mut times = [3.0, 1.0, 2.0].into_iter();
        assert_eq!(best_of(3, |t: &f64| *t, || Ok(times.next().unwrap())).unwrap(), 1.0);
        let mut calls = 0;
        let r = best_of(3, |t: &f64| *t, || {
            calls += 1;
            anyhow::ensure!(calls < 2, "run {calls} failed");
            Ok(1.0)
        });
        assert_eq!(r.unwrap_err().to_string(), "run 2 failed");
    }

    #[test]
    fn radiance_folder_must_have_the_tools() {
        let dir = tempfile::tempdir().unwrap();
        let opts = |d: &Path| RadianceOpts { radiance: Some(d.to_path_buf()), no_radiance: false, json: None };
        let e = find_radiance(&opts(dir.path())).unwrap_err().to_string();
        assert!(e.contains("oconv, mkpmap, rpict"), "{e}");
        for t in RADIANCE_TOOLS {
            std::fs::write(dir.path().join(t), "").unwrap();
        }
        let r = find_radiance(&opts(dir.path())).unwrap().unwrap();
        assert_eq!(r.bin, dir.path());
        // No rayinit.cal beside it: RAYPATH is left to the environment.
        assert!(r.raypath.is_none());
        let none = RadianceOpts { radiance: None, no_radiance: true, json: None };
        assert!(find_radiance(&none).unwrap().is_none());
    }

    #[test]
    fn pipeline_writes_a_map_of_the_requested_size() {
        let dir = tempfile::tempdir().unwrap();
        let rad = write_cornell(dir.path()).unwrap();
        let out = dir.path().join("m.tpm");
        let t = pipeline(&rad, 200_000, &out).unwrap();
        // Emission is sized from a 32k-photon prepass, so the count is close, not exact.
        assert!((t.stored as f64 - 200_000.0).abs() < 20_000.0, "{} stored", t.stored);
        // The file is the photon records plus a header of at most a few kB.
        let records = t.stored * PHOTON_SIZE as u64;
        assert!(t.file_bytes > records && t.file_bytes < records + 64 * 1024, "{} bytes", t.file_bytes);
        assert!(t.total_s >= t.trace_s + t.tree_s + t.write_s);
    }

    #[test]
    fn estimates_are_counted_per_diffuse_hit() {
        let dir = tempfile::tempdir().unwrap();
        let rad = write_cornell(dir.path()).unwrap();
        let loaded = load(&SceneArgs { scene: vec![rad.clone()], allow_shell: false, backend: Backend::Bvh }).unwrap();
        let out = dir.path().join("m.tpm");
        pipeline(&rad, 5_000, &out).unwrap();
        let map = load_tpm(&out, false).unwrap();
        let r = EstimateOpts::default()
        .resolve(&map, 20, None)
        .unwrap();
        let ctx = loaded.context(&map, &r);
        let view = cornell_view().unwrap();
        let camera = Camera::new(&view, 24, 24).unwrap();
        // Every surface of the box is opaque diffuse plastic, so each eye ray
        // that hits something other than the lamp makes exactly one estimate.
        let lamp = loaded.scene.surfaces.iter().position(|s| s.name == "light").unwrap() as u32;
        let mut expected = 0;
        for y in 0..24 {
            for x in 0..24 {
                let (ray, tmax) = camera.ray(x as f64 + 0.5, y as f64 + 0.5).unwrap();
                if loaded.accel.intersect(&ray, tmax).is_some_and(|h| h.surface != lamp) {
                    expected += 1;
                }
            }
        }
        assert!(expected > 24 * 24 / 2, "{expected}");
        assert_eq!(count_estimates(&ctx, &camera, 24, 24), expected);
    }
}

/// `bench cube`: a `density` frame at 5 ns and a T-bin cube over 0..15 ns,
/// both at the same size and N, on the built-in Cornell box.
fn bench_cube(a: CubeBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.size > 0 && a.size <= 4096, "--size must be between 1 and 4096 pixels");
    let machine = Machine::now();
    machine.print();
    let loaded = super::common::Loaded::new(super::demo::cornell_scene()?, Backend::Bvh)?;
    let settings = MapSettings {
        trace: TraceSettings { target_stored: a.photons, progress: false, ..Default::default() },
        c: C_MM,
        command_line: "slowlight bench cube".into(),
    };
    let built = build_map(&loaded.scene, loaded.accel.as_ref(), &settings)?;
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let tpm = tmp.path().join("cornell.tpm");
    write_tpm(&tpm, &built.header, &built.tree, true)?;
    let map = load_tpm(&tpm, false)?;
    let view = cornell_view()?;
    let (w, h) = view.resolution(a.size, a.size, 1.0);
    let camera = Camera::new(&view, w, h)?;
    let est = EstimateOpts::default();
    let job = FrameJob { view, width: w, height: h, time: Some(5e-9), n: a.n, spp: 1, interpolate: true, exposure: None, outputs: vec![], est };
    let r = job.est.resolve(&map, a.n, job.time)?;
    let (_, frame_s, _) = best_of(a.repeat, |t: &(_, f64, _)| t.1, || timed(|| render_frame(&loaded, &map, &r, &job)))?;
    let mut steady = job.est.clone();
    steady.quantity = Some("steady".into());
    let rs = steady.resolve(&map, a.n, None)?;
    let ctx = loaded.context(&map, &rs);
    let bins = crate::base::TimeBins::new(0.0, 15e-9, a.bins).map_err(anyhow::Error::msg)?;
    let (_, cube_s, _) = best_of(a.repeat, |t: &(_, f64, _)| t.1, || {
        timed(|| Ok(ctx.render_cube(&camera, w, h, bins, crate::render::frame::Clock::World, 0.0, 1, 0, 8, None)))
    })?;
    let ratio = cube_s / frame_s.max(1e-9);
    println!("{:<40} {:>10}", "step", "seconds");
    println!("{:<40} {:>10.3}", format!("density frame {w}x{h} at 5 ns, N={}", a.n), frame_s);
    println!("{:<40} {:>10.3}", format!("cube {w}x{h}x{} over 0..15 ns, N={}", a.bins, a.n), cube_s);
    println!("bench cube: the {}-bin cube costs {ratio:.2}x one frame at the same size and N (target <= 5)", a.bins);
    write_json(
        &a.json,
        &serde_json::json!({ "machine": machine, "frame_s": frame_s, "cube_s": cube_s, "bins": a.bins, "ratio": ratio, "size": a.size, "n": a.n, "photons": map.tree.len() }),
    )
}
