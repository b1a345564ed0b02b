//! `slowlight render` (friendly form) and `slowlight rpict` (Radiance's
//! form): one transient or steady frame from a photon map.
//!
//! `rpict -ap map.tpm N [T] -vf view.vf -x 512 -y 512 scene.rad > frame.hdr`
//! renders with N photons per estimate at time T (seconds, or `5ns`);
//! without T the frame is steady.

use super::args::{fmt_time, parse_time};
use super::common::SceneArgs;
use super::estimate_opts::{apply_flag, Ambient, EstimateOpts, ESTIMATE_FLAGS};
use super::view_args::ViewArgs;
use crate::base::TimeBins;
use crate::map::file::load_tpm;
use crate::output::write_image;
use crate::pipeline::passes::{describe_passes, PassOf};
use crate::pipeline::renderer::{CUBE_SHADOW_SAMPLES, FRAME_SHADOW_SAMPLES};
use crate::pipeline::{CubeConfig, EstimateConfig, FrameConfig, Passes};
use crate::output::partial::{write_partial, PartialHeader, PassPart};
use crate::output::ImageMeta;
use crate::render::cube::Cube;
use crate::render::frame::{shard_rows, ALL_ROWS};
use crate::scene::view::View;
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Photon map (.tpm) made by `mkpmap -apt` or `photons`.
    pub map: PathBuf,
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    /// Time of the frame (5ns, 250ps, 5e-9); omit for a steady frame.
    #[arg(long, value_parser = parse_time)]
    pub time: Option<f64>,
    /// Photons per estimate (the bandwidth N): default 100 for a steady
    /// frame, 500 for a frame at a time and a cube (--times), whose 3D
    /// neighbourhood is spread over time (fewer would leave a frame at a time
    /// noisier than the cube's bin).
    #[arg(short = 'N', long = "photons")]
    pub n: Option<usize>,
    #[command(flatten)]
    pub est: EstimateOpts,
    /// Jittered eye rays per pixel.
    #[arg(long, default_value_t = 1)]
    pub spp: u32,
    /// Steady frames: one photon estimate per pixel. By default photons are
    /// searched at every other pixel of every other row, and a pixel whose
    /// neighbours on either side (in its row, or else above and below) see
    /// the same plane inside their search radius takes the mean of their
    /// estimates (direct light is still traced per pixel).
    #[arg(long)]
    pub no_interp: bool,
    /// Shadow rays per light source at each visible point, as strata over
    /// the source (default 4 in frames, 64 in cubes). More give smoother
    /// penumbrae, and in cubes direct arrivals closer to the truth, at the
    /// cost of as many more rays.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub shadow_samples: Option<u32>,
    /// PNG exposure multiplier (default: automatic, stated).
    #[arg(long)]
    pub exposure: Option<f32>,
    /// Output images; the format follows each extension (.hdr, .exr, .png;
    /// with --times also .npy, .mp4, .gif, frame%04d.exr, peak.png, arrival.png).
    #[arg(short = 'o', long = "output", required = true)]
    pub outputs: Vec<PathBuf>,
    /// Render the transient cube over T0..T1 in N bins (e.g. 0..15ns:300) in one pass.
    #[arg(long, value_parser = super::cube::parse_times)]
    pub times: Option<(f64, f64, usize)>,
    /// With --times: also write the x–t streak image of one row, `row=Y`.
    #[arg(long)]
    pub streak: Option<String>,
    /// With --times: AMCW time-of-flight phase, amplitude and depth at this modulation frequency (e.g. 20MHz).
    #[arg(long)]
    pub tof: Option<String>,
    /// With --times: frames per second of .mp4/.gif outputs.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f32,
    /// With --times: blocks of B×B pixels share one estimate of light of
    /// two or more bounces (smooth in space; --late-bandwidth), made at the
    /// block's centre and taken by each pixel on the same plane near it.
    /// 1: every pixel its own (larger blocks show as a mosaic in late
    /// frames). Only with the world clock, one ray per pixel and no gather.
    #[arg(long, value_name = "B", default_value_t = crate::pipeline::LATE_BLOCK, value_parser = clap::value_parser!(u32).range(1..=2))]
    pub late_block: u32,
    /// With --times: S×S stratified eye rays per pixel for the direct light
    /// and the sources seen directly (each with its share of the shadow
    /// rays), so that a pixel across an edge averages its area. 1: one ray
    /// per pixel, faster and with aliased edges.
    #[arg(long, value_name = "S", default_value_t = crate::render::cube::DIRECT_SIDE, value_parser = clap::value_parser!(u32).range(1..=crate::render::cube::MAX_DIRECT_SIDE as i64))]
    pub direct_side: u32,
    /// Write one set of outputs per light source (file names get the source name).
    #[arg(long)]
    pub split_sources: bool,
    /// Render only shard K of N (0-based) of the rows and write
    /// FIRST_OUTPUT.shard-K-of-N; `slowlight merge` writes the outputs from all N.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<crate::photons::trace::Shard>,
    #[command(flatten)]
    pub passes: PassArgs,
}

/// `--passes P` and `--pass-of K/P`, as every estimation command takes them.
#[derive(Args, Debug, Clone, Copy, Default)]
pub struct PassArgs {
    /// Average progressive passes 0..P-1: the passes given as maps (`-ap
    /// p0.tpm,… N`, or the one map) are read, the others traced in memory
    /// in turn with the options the map records (as `mkpmap --pass i`
    /// would write them) and dropped after their estimate: the same bytes
    /// as the list of all P maps.
    #[arg(long, value_name = "P")]
    pub passes: Option<u64>,
    /// Estimate only pass K of the mean of passes 0..P-1 (traced in memory
    /// unless the map given is pass K) and write FIRST_OUTPUT.pass-K-of-P;
    /// `slowlight merge` of all P writes the mean's outputs.
    #[arg(long, value_name = "K/P")]
    pub pass_of: Option<PassOf>,
}

impl PassArgs {
    /// Reads `--passes P` or `--pass-of K/P` at `args[i]` (Radiance-form
    /// parsers); returns the arguments used, 0 if neither.
    pub fn apply(&mut self, args: &[String], i: usize, cmd: &str) -> anyhow::Result<usize> {
        let flag = args[i].as_str();
        if flag != "--passes" && flag != "--pass-of" {
            return Ok(0);
        }
        let v = args.get(i + 1).with_context(|| format!("{cmd}: {flag} needs a value"))?;
        if flag == "--passes" {
            self.passes = Some(v.parse().map_err(|_| anyhow::anyhow!("{cmd}: --passes needs a number of passes, found '{v}'"))?);
        } else {
            self.pass_of = Some(v.parse().map_err(|e| anyhow::anyhow!("{cmd}: --pass-of: {e}"))?);
        }
        Ok(2)
    }
}

/// A frame request after parsing either form.
pub struct FrameJob {
    pub frame: FrameConfig,
    pub exposure: Option<f32>,
    pub outputs: Vec<PathBuf>,
    /// Render this shard of the rows into a partial output.
    pub shard: Option<crate::photons::trace::Shard>,
    /// Render this pass of a mean over passes into a partial output.
    pub pass_of: Option<PassOf>,
}

/// The scene and the map, or the progressive passes' maps given as a
/// comma-separated list (`p0.tpm,p1.tpm,…`), ready to render, with the
/// passes that `--passes` or `--pass-of` asks for.
pub fn renderer(scene: &SceneArgs, map: &std::path::Path, choice: PassArgs) -> anyhow::Result<Passes> {
    let world = Arc::new(scene.load()?);
    passes(Some(world), map, choice)
}

/// The passes of the maps of `spec` that `choice` asks for: those given,
/// all of 0..P-1 (`--passes P`) or pass K alone (`--pass-of K/P`), the
/// ones not given traced with the first map's recorded options.
pub fn passes(world: Option<Arc<crate::pipeline::World>>, spec: &std::path::Path, choice: PassArgs) -> anyhow::Result<Passes> {
    let maps = load_maps(spec)?;
    let wanted: Vec<u64> = match (choice.passes, choice.pass_of) {
        (Some(_), Some(_)) => bail!("give --passes P (the mean of all passes) or --pass-of K/P (one of them), not both"),
        (Some(p), None) => {
            anyhow::ensure!(p >= 1, "--passes needs at least 1 pass");
            if let Some((name, m)) = maps.iter().find(|m| m.1.header.pass >= p) {
                bail!("{name} is pass {}, but --passes {p} averages passes 0..{}", m.header.pass, p - 1);
            }
            (0..p).collect()
        }
        (None, Some(k)) => vec![k.index],
        (None, None) => return Passes::new(world, maps),
    };
    let given = |i: &u64| maps.iter().any(|m| m.1.header.pass == *i);
    let tracing = match wanted.iter().all(given) {
        true => None,
        false => Some(super::mkpmap::pass_settings(&maps[0].0, &maps[0].1.header)?),
    };
    Passes::select(world, maps, &wanted, tracing)
}

/// What a pass's partial output shares with every other pass of its job.
fn pass_key(renderer: &Passes, f: &FrameConfig, job: &str) -> String {
    let h = &renderer.first().map().header;
    let sources: Vec<&str> = h.sources.iter().map(|s| s.name.as_str()).collect();
    format!(
        "map: c {:e}, emitted {}, seed {}, power {:?}, sources {sources:?}; view {}; {}x{}, time {:?}, spp {}, interpolate {}; estimate {:?}; {job}",
        h.c,
        h.emitted,
        h.seed,
        h.total_power,
        f.view.to_radiance(),
        f.width,
        f.height,
        f.time,
        f.spp,
        f.interpolate,
        EstimateConfig { seed: 0, ..f.estimate.clone() }
    )
}

/// The `PASSES` attribute of a job's outputs, if it averages passes.
fn passes_note(renderer: &Passes, job: &FrameJob) -> Option<String> {
    match job.pass_of {
        Some(k) => (k.of > 1).then(|| describe_passes(&job.frame.estimate, 0, k.of - 1, k.of as usize)),
        None => (!renderer.is_plain()).then(|| renderer.describe(&job.frame.estimate)),
    }
}

/// The maps of `a.tpm` or of a list of passes `p0.tpm,p1.tpm,…`.
/// With `--mem`, each map gets an equal share of the budget: a map that
/// fits it is loaded whole, a map built out of core (`mkpmap --mem`) is
/// read block by block, and any other is refused with what it needs.
pub fn load_maps(spec: &std::path::Path) -> anyhow::Result<Vec<(String, Arc<crate::map::PhotonMap>)>> {
    let names: Vec<String> = spec.to_string_lossy().split(',').map(String::from).collect();
    let total = super::args::MEM.get().copied();
    let share = total.map(|m| m / names.len() as u64);
    names
        .into_iter()
        .map(|m| {
            let path = std::path::Path::new(&m);
            let map = match share {
                Some(mem) => crate::map::paged::open_share(path, mem, total.unwrap_or(mem))?,
                None => load_tpm(path, false)?,
            };
            Ok((m.clone(), Arc::new(map)))
        })
        .collect()
}

pub fn run_render(a: RenderArgs) -> anyhow::Result<()> {
    let (view, width, height) = a.view.resolve()?;
    let renderer = renderer(&a.scene, &a.map, a.passes)?;
    anyhow::ensure!(a.fps > 0.0 && a.fps.is_finite(), "--fps must be positive");
    let n = a.n.unwrap_or(if a.times.is_some() || a.time.is_some() { 500 } else { 100 });
    let est = a.est.config(n);
    let jobs: Vec<(EstimateConfig, Vec<PathBuf>)> = if a.split_sources {
        renderer
            .first()
            .map()
            .header
            .sources
            .iter()
            .map(|s| (EstimateConfig { sources: vec![s.name.clone()], ..est.clone() }, a.outputs.iter().map(|o| with_suffix(o, &s.name)).collect()))
            .collect()
    } else {
        vec![(est, a.outputs.clone())]
    };
    for (estimate, outputs) in jobs {
        let rows = a.shard.map_or(ALL_ROWS, |s| shard_rows(height, s.index, s.of));
        let frame = FrameConfig { view: view.clone(), width, height, time: a.time, estimate, spp: a.spp, interpolate: !a.no_interp, shadow_samples: a.shadow_samples.unwrap_or(if a.times.is_some() { CUBE_SHADOW_SAMPLES } else { FRAME_SHADOW_SAMPLES }), progress: true, rows };
        let job = FrameJob { frame, exposure: a.exposure, outputs, shard: a.shard, pass_of: a.passes.pass_of };
        match a.times {
            Some((t0, t1, count)) => {
                let bins = TimeBins::new(t0, t1, count).map_err(anyhow::Error::msg)?;
                let opts = CubeOptions { fps: a.fps, streak: a.streak.clone(), tof: a.tof.clone(), late_block: a.late_block, direct_side: a.direct_side };
                render_cube_job(&renderer, &job, bins, &opts)?
            }
            None => {
                anyhow::ensure!(a.streak.is_none() && a.tof.is_none(), "--streak and --tof need --times");
                render_job(&renderer, &job)?
            }
        }
    }
    Ok(())
}

/// `dir/name.ext` → `dir/name-SUFFIX.ext` (keeping a `%04d` pattern intact).
fn with_suffix(p: &std::path::Path, suffix: &str) -> PathBuf {
    let clean: String = suffix.chars().map(|c| if c.is_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}-{clean}.{}", e.to_string_lossy()),
        None => format!("{stem}-{clean}"),
    };
    p.with_file_name(name)
}

/// Cube-only settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CubeOptions {
    pub fps: f32,
    pub streak: Option<String>,
    pub tof: Option<String>,
    /// See `RenderArgs::late_block`.
    pub late_block: u32,
    /// See `RenderArgs::direct_side`.
    pub direct_side: u32,
}

/// Renders the cube of `job`'s view over `bins` and writes its outputs.
pub fn render_cube_job(renderer: &Passes, job: &FrameJob, bins: TimeBins, a: &CubeOptions) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let f = &job.frame;
    let cfg = CubeConfig {
        view: f.view.clone(),
        width: f.width,
        height: f.height,
        bins,
        estimate: f.estimate.clone(),
        spp: f.spp,
        shadow_samples: f.shadow_samples,
        exposure: job.exposure,
        pictures: super::cube::needs_exposure(&job.outputs, a.streak.is_some() || a.tof.is_some()),
        progress: true,
        rows: f.rows,
        mem: super::args::MEM.get().copied(),
        late_block: a.late_block,
        direct_side: a.direct_side,
    };
    let result = renderer.cube(&cfg)?;
    let end = bins.t0 + bins.dt * bins.count as f64;
    eprintln!(
        "cube {}x{}x{} ({} to {}, bins of {}), {} clock, N = {} ({} for light of two or more bounces{}; searches within {:.4} scene units), {:.2} s",
        f.width, f.height, bins.count, fmt_time(bins.t0), fmt_time(end), fmt_time(bins.dt), result.clock.name(), f.estimate.n, f.estimate.n * f.estimate.late_factor as usize,
        match result.cube.late_block { 1 => String::new(), b => format!(", shared by {b}x{b} pixels") },
        result.radius_bound,
        t0.elapsed().as_secs_f64()
    );
    if let Some(note) = passes_note(renderer, job) {
        eprintln!("cube: the mean of {note}");
    }
    let meta = super::cube::CubeMeta {
        view: f.view.to_radiance(),
        clock: result.clock.name().to_string(),
        c: renderer.first().map().header.c,
        n: f.estimate.n,
        late_factor: f.estimate.late_factor,
        late_block: result.cube.late_block,
        radius_bound: result.radius_bound,
        direct_side: a.direct_side,
        direct_by_rays: result.direct_by_rays,
        exposure: result.exposure,
        exposure_note: result.exposure_note.clone(),
        fps: a.fps,
    };
    if job.shard.is_some() || job.pass_of.is_some() {
        let key = pass_key(renderer, f, &format!("bins {bins:?}, exposure {:?}, {a:?}, outputs {:?}", job.exposure, job.outputs));
        let record = CubeRecord { outputs: job.outputs.clone(), bins, meta, options: a.clone() };
        let header = partial_header("cube", job, f.rows, bins.count, serde_json::to_value(record)?, key);
        return write_part(&job.outputs, &header, &result.cube.data);
    }
    write_cube_job(&result.cube, &job.outputs, &meta, a)
}

/// What a cube shard records to write the whole job's outputs.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct CubeRecord {
    pub outputs: Vec<PathBuf>,
    pub bins: TimeBins,
    pub meta: super::cube::CubeMeta,
    pub options: CubeOptions,
}

/// What a frame shard records to write the whole job's outputs.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct FrameRecord {
    pub outputs: Vec<PathBuf>,
    /// The image metadata without the exposure, which the whole image sets.
    pub meta: ImageMeta,
    /// `--exposure`, if given.
    pub exposure: Option<f32>,
}

/// The header of a shard's or a pass's partial output of `job`.
fn partial_header(kind: &str, job: &FrameJob, rows: (u32, u32), bins: usize, record: serde_json::Value, key: String) -> PartialHeader {
    let f = &job.frame;
    let sh = job.shard.unwrap_or(crate::photons::trace::Shard::WHOLE);
    let rows = crate::render::frame::clamp_rows(rows, f.height);
    let pass = pass_part(job.pass_of, key);
    PartialHeader {
        kind: kind.into(),
        index: sh.index,
        of: sh.of,
        width: f.width,
        height: f.height,
        rows,
        bins,
        job: record,
        created_by: crate::base::progress::software(),
        pass,
        channels: 3,
        value_bytes: 4,
        mean_of: None,
    }
}

/// `FIRST_OUTPUT[.pass-K-of-P][.shard-S-of-N]`: where a partial output goes.
pub fn partial_path(first: &std::path::Path, header: &PartialHeader) -> PathBuf {
    let mut path = first.to_path_buf();
    if let Some(p) = &header.pass {
        let mut name = path.into_os_string();
        name.push(format!(".pass-{}-of-{}", p.index, p.of));
        path = PathBuf::from(name);
    }
    if header.of > 1 || header.pass.is_none() {
        path = crate::map::merge::shard_path(&path, header.index, header.of);
    }
    path
}

/// Says what a partial output is part of: `shard 1/4`, `pass 2/8`, `pass 2/8, shard 1/4`.
pub fn part_name(h: &PartialHeader) -> String {
    let shard = format!("shard {}/{}", h.index, h.of);
    match &h.pass {
        Some(p) if h.of > 1 => format!("pass {}/{}, {shard}", p.index, p.of),
        Some(p) => format!("pass {}/{}", p.index, p.of),
        None => shard,
    }
}

/// The pass a partial output is part of (`--pass-of K/P`), with the job's key.
pub(super) fn pass_part(pass_of: Option<PassOf>, key: String) -> Option<PassPart> {
    pass_of.map(|k| PassPart { index: k.index, of: k.of, weight: 1.0 / k.of as f64, key })
}

/// The header of a partial output of one f64 row of `width` values per
/// point (probes, rtrace inputs): shard `sh`'s `rows` of `height` points.
pub(super) fn point_part_header(kind: &str, sh: crate::photons::trace::Shard, width: u32, height: usize, rows: (u32, u32), job: serde_json::Value, pass: Option<PassPart>) -> PartialHeader {
    PartialHeader {
        kind: kind.into(),
        index: sh.index,
        of: sh.of,
        width,
        height: height as u32,
        rows,
        bins: 0,
        job,
        created_by: crate::base::progress::software(),
        pass,
        channels: 1,
        value_bytes: 8,
        mean_of: None,
    }
}

/// Writes a point job's partial output beside `output`; `noun` names its rows.
pub(super) fn write_point_part(output: &std::path::Path, header: &PartialHeader, values: &[f64], noun: &str) -> anyhow::Result<()> {
    let path = partial_path(output, header);
    crate::output::partial::write_partial_f64(&path, header, values)?;
    eprintln!("wrote {} ({noun} {}..{} of {}; {}: join all with slowlight merge)", path.display(), header.rows.0, header.rows.1, header.height, part_name(header));
    Ok(())
}

/// Writes a shard's or a pass's partial output beside the job's first output.
fn write_part(outputs: &[PathBuf], header: &PartialHeader, values: &[f32]) -> anyhow::Result<()> {
    let first = outputs.first().context("no output given")?;
    let path = partial_path(first, header);
    write_partial(&path, header, values)?;
    eprintln!("wrote {} (rows {}..{} of {}; {}: join all with slowlight merge)", path.display(), header.rows.0, header.rows.1, header.height, part_name(header));
    Ok(())
}

/// Writes a cube's outputs: the files of `outputs`, the streak and the ToF images.
pub fn write_cube_job(cube: &Cube, outputs: &[PathBuf], meta: &super::cube::CubeMeta, a: &CubeOptions) -> anyhow::Result<()> {
    super::cube::write_cube_outputs(cube, outputs, meta)?;
    let near = outputs.first().cloned().unwrap_or_else(|| PathBuf::from("."));
    if let Some(sp) = &a.streak {
        let y: u32 = sp
            .strip_prefix("row=")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| anyhow::anyhow!("--streak: expected row=Y, found '{sp}'"))?;
        anyhow::ensure!(y < cube.height, "--streak row={y}: the image has rows 0 to {}", cube.height - 1);
        super::cube::write_streak(cube, y, &near, meta)?;
    }
    if let Some(fr) = &a.tof {
        let hz = parse_frequency(fr)?;
        super::cube::write_tof(cube, hz, &near, meta)?;
    }
    Ok(())
}

/// `20MHz`, `1.5GHz`, `2e7` → Hz.
pub fn parse_frequency(s: &str) -> anyhow::Result<f64> {
    let t = s.trim();
    let lower = t.to_ascii_lowercase();
    let (num, mul) = [("ghz", 1e9), ("mhz", 1e6), ("khz", 1e3), ("hz", 1.0)]
        .iter()
        .find_map(|(u, m)| lower.strip_suffix(u).map(|n| (n.to_string(), *m)))
        .unwrap_or((lower.clone(), 1.0));
    let v: f64 = num.trim().parse().map_err(|_| anyhow::anyhow!("--tof: expected a frequency such as 20MHz, found '{s}'"))?;
    anyhow::ensure!(v > 0.0 && v.is_finite(), "--tof: the frequency must be positive, found '{s}'");
    Ok(v * mul)
}

/// Renders a frame and writes every requested output (or, for a shard, its partial output).
pub fn render_job(renderer: &Passes, job: &FrameJob) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let frame = renderer.frame(&job.frame)?;
    let mut meta = frame.image_meta(0.0);
    if let Some(note) = passes_note(renderer, job) {
        meta.attrs.push(("PASSES".to_string(), note));
    }
    let r = &frame.resolved;
    let when = match frame.time {
        Some(t) => format!("t = {} ({} clock)", fmt_time(t), r.clock.name()),
        None => "steady".to_string(),
    };
    let what = format!("{} {}x{} frame, {when} in {}, N = {}", r.quantity.name(), frame.width, frame.height, r.quantity.radiance_unit(), r.settings.n);
    if job.shard.is_some() || job.pass_of.is_some() {
        let key = pass_key(renderer, &job.frame, &format!("frame, exposure {:?}, outputs {:?}", job.exposure, job.outputs));
        let record = FrameRecord { outputs: job.outputs.clone(), meta, exposure: job.exposure };
        let header = partial_header("frame", job, frame.rows, 0, serde_json::to_value(record)?, key);
        eprintln!("{what}, rows {}..{}, {:.2} s", frame.rows.0, frame.rows.1, t0.elapsed().as_secs_f64());
        return write_part(&job.outputs, &header, bytemuck::cast_slice(&frame.pixels));
    }
    let exposure = write_frame(&frame.pixels, frame.width, frame.height, meta, job.exposure, &job.outputs)?;
    eprintln!("{what}, {:.2} s (PNG exposure {exposure:.4e})", t0.elapsed().as_secs_f64());
    Ok(())
}

/// Writes a frame's outputs with `exposure` or the automatic one; returns it.
pub fn write_frame(pixels: &[crate::scene::Rgb], width: u32, height: u32, mut meta: ImageMeta, exposure: Option<f32>, outputs: &[PathBuf]) -> anyhow::Result<f32> {
    meta.exposure = exposure.unwrap_or_else(|| crate::output::tonemap::auto_exposure(pixels));
    for out in outputs {
        write_image(out, width, height, pixels, &meta)?;
        if out.as_os_str() != "-" {
            eprintln!("wrote {}", out.display());
        }
    }
    Ok(meta.exposure)
}

#[derive(Args, Debug)]
pub struct RpictArgs {
    /// Radiance rpict arguments, e.g. `-ap map.tpm 100 5e-9 -vf view.vf -x 512 -y 512 scene.rad`.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
    pub args: Vec<String>,
}

/// Radiance options that only matter to Radiance's own ambient calculation;
/// accepted so pasted command lines work, with a note.
const IGNORED_WITH_VALUE: &[&str] =
    &["-aa", "-ar", "-as", "-av", "-aw", "-lw", "-dj", "-ds", "-dt", "-dc", "-dr", "-dp", "-ss", "-st", "-pj", "-pm", "-pd", "-t", "-sj"];

/// Parses Radiance's rpict command line into a frame job and scene options.
pub fn parse_rpict(args: &[String]) -> anyhow::Result<(PathBuf, SceneArgs, FrameJob, PassArgs)> {
    let mut map: Option<PathBuf> = None;
    let mut n = 50usize;
    let mut time = None;
    let mut view = View::default();
    let (mut xmax, mut ymax, mut pa) = (512u32, 512u32, 1.0f64);
    let mut outputs = Vec::new();
    let mut files = Vec::new();
    let mut est = EstimateConfig::default();
    let mut spp = 1;
    let mut interpolate = true;
    let mut shadow_samples = FRAME_SHADOW_SAMPLES;
    let mut exposure = None;
    let (mut allow_shell, mut illum_as_alternate) = (false, false);
    let mut ambient = Ambient::default();
    let mut passes = PassArgs::default();
    let mut i = 0;
    let need = |i: usize, opt: &str, what: &str| -> anyhow::Result<String> {
        args.get(i).cloned().with_context(|| format!("rpict: {opt} needs {what}"))
    };
    while i < args.len() {
        let a = args[i].as_str();
        let consumed = view.apply_args(&args[i..], "rpict command line")?;
        if consumed > 0 {
            i += consumed;
            continue;
        }
        let consumed = passes.apply(args, i, "rpict")?;
        if consumed > 0 {
            i += consumed;
            continue;
        }
        match a {
            "-ap" => {
                map = Some(PathBuf::from(need(i + 1, a, "a photon map file and a bandwidth")?));
                let bw = need(i + 2, a, "a bandwidth (photons per estimate) after the file")?;
                n = bw.parse().map_err(|_| anyhow::anyhow!("rpict: -ap: expected a bandwidth (photons per estimate), found '{bw}'"))?;
                i += 3;
                // An optional time follows: it is a number or has a time unit.
                if let Some(t) = args.get(i).and_then(|s| parse_time(s).ok()) {
                    time = Some(t);
                    i += 1;
                }
            }
            "-x" | "-y" => {
                let v = need(i + 1, a, "a number of pixels")?;
                let v: u32 = v.parse().map_err(|_| anyhow::anyhow!("rpict: {a} needs a number of pixels, found '{v}'"))?;
                if a == "-x" {
                    xmax = v
                } else {
                    ymax = v
                }
                i += 2;
            }
            "-pa" => {
                let v = need(i + 1, a, "a pixel aspect ratio")?;
                pa = v.parse().map_err(|_| anyhow::anyhow!("rpict: -pa needs a number, found '{v}'"))?;
                i += 2;
            }
            "-ps" | "--spp" => {
                let v = need(i + 1, a, "a number of samples per pixel")?;
                spp = v.parse().map_err(|_| anyhow::anyhow!("rpict: {a} needs a number of samples per pixel, found '{v}'"))?;
                i += 2;
            }
            "-o" => {
                outputs.push(PathBuf::from(need(i + 1, a, "an output file")?));
                i += 2;
            }
            "-am" => {
                let v = need(i + 1, a, "a maximum search radius")?;
                est.max_radius = v.parse().map_err(|_| anyhow::anyhow!("rpict: -am needs a radius in scene units, found '{v}'"))?;
                i += 2;
            }
            "-e" | "--exposure" => {
                let v = need(i + 1, a, "an exposure multiplier")?;
                exposure = Some(v.parse().map_err(|_| anyhow::anyhow!("rpict: {a} needs a number, found '{v}'"))?);
                i += 2;
            }
            _ if ESTIMATE_FLAGS.contains(&a) => {
                apply_flag(&mut est, a, &need(i + 1, a, "a value")?, "rpict")?;
                i += 2;
            }
            "--no-interp" => {
                interpolate = false;
                i += 1;
            }
            "--shadow-pilots" => {
                est.shadow_pilots = true;
                i += 1;
            }
            "--shadow-samples" => {
                let v = need(i + 1, a, "a count of shadow rays per source")?;
                shadow_samples = v.parse().ok().filter(|n| (1..=4096).contains(n)).ok_or_else(|| anyhow::anyhow!("rpict: {a} needs a whole number from 1 to 4096, found '{v}'"))?;
                i += 2;
            }
            "--allow-shell" => {
                allow_shell = true;
                i += 1;
            }
            "--illum-as-alternate" => {
                illum_as_alternate = true;
                i += 1;
            }
            "-ab" | "-ad" => {
                ambient.set(a, need(i + 1, a, "a number")?);
                i += 2;
            }
            _ if IGNORED_WITH_VALUE.contains(&a) => {
                eprintln!("rpict: note: {a} {} ignored (slowlight takes all indirect light from the photon map)", args.get(i + 1).map_or("", |s| s));
                i += 2;
            }
            "-i" | "-I" | "-w" | "-w-" | "-w+" | "-u" | "-u+" | "-u-" | "-bv" | "-bv+" | "-bv-" => {
                i += 1;
            }
            _ if a.starts_with('-') && a.len() > 1 => bail!("rpict: unknown option '{a}'"),
            _ => {
                files.push(PathBuf::from(a));
                i += 1;
            }
        }
    }
    ambient.apply(&mut est, "rpict")?;
    let map = map.context("rpict: no photon map; give -ap map.tpm N [T]")?;
    anyhow::ensure!(!files.is_empty(), "rpict: no scene files given");
    anyhow::ensure!(xmax > 0 && ymax > 0 && xmax <= 16384 && ymax <= 16384, "rpict: -x and -y must be between 1 and 16384");
    view.validate()?;
    let (width, height) = view.resolution(xmax, ymax, pa);
    if outputs.is_empty() {
        outputs.push(PathBuf::from("-"));
    }
    let scene = SceneArgs { scene: files, allow_shell, illum_as_alternate, backend: crate::geometry::Backend::Bvh };
    let frame = FrameConfig { view, width, height, time, estimate: EstimateConfig { n, ..est }, spp, interpolate, shadow_samples, progress: true, rows: ALL_ROWS };
    Ok((map, scene, FrameJob { frame, exposure, outputs, shard: None, pass_of: passes.pass_of }, passes))
}

pub fn run_rpict(a: RpictArgs) -> anyhow::Result<()> {
    if super::usage::asked(&a.args, super::usage::RPICT) {
        return Ok(());
    }
    let (map_path, scene, job, passes) = parse_rpict(&a.args)?;
    if job.outputs.iter().any(|o| o.as_os_str() == "-") && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        bail!("rpict: refusing to write a binary picture to the terminal; redirect it (> frame.hdr) or use -o frame.hdr");
    }
    render_job(&renderer(&scene, &map_path, passes)?, &job)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn seed_rpict_line_parses() {
        let (map, scene, job, _) = parse_rpict(&args("-ap bonzo.tpm 100 5e-9 -vtv -vp 0 0 0 -vd 0 1 0 -x 64 -y 32 -ab 2 scene.rad")).unwrap();
        assert_eq!(map, PathBuf::from("bonzo.tpm"));
        assert_eq!(job.frame.estimate.n, 100);
        assert_eq!(job.frame.time, Some(5e-9));
        assert_eq!(scene.scene, vec![PathBuf::from("scene.rad")]);
        assert_eq!(job.outputs, vec![PathBuf::from("-")]);
        // Square 45° view into a 64x32 box: rpict keeps the aspect, so 32x32.
        assert_eq!((job.frame.width, job.frame.height), (32, 32));
        let (_, _, job, _) = parse_rpict(&args("-ap m.tpm 50 scene.rad")).unwrap();
        assert_eq!(job.frame.time, None);
        let (_, _, job, p) = parse_rpict(&args("-ap m.tpm 50 5ns -o f.hdr --passes 16 scene.rad")).unwrap();
        assert_eq!(p.passes, Some(16));
        assert_eq!(job.frame.time, Some(5e-9));
        assert_eq!(job.outputs, vec![PathBuf::from("f.hdr")]);
    }

    #[test]
    fn frequencies_and_suffixes() {
        assert_eq!(parse_frequency("20MHz").unwrap(), 2e7);
        assert_eq!(parse_frequency("2e7").unwrap(), 2e7);
        assert!(parse_frequency("fast").is_err());
        assert!(parse_frequency("-1MHz").is_err());
        assert_eq!(with_suffix(std::path::Path::new("out/f%04d.exr"), "sun"), PathBuf::from("out/f%04d-sun.exr"));
        assert_eq!(with_suffix(std::path::Path::new("a.png"), "sky glow"), PathBuf::from("a-sky_glow.png"));
    }

    #[test]
    fn bad_rpict_lines_are_explained() {
        for (line, want) in [
            ("scene.rad", "no photon map"),
            ("-ap m.tpm", "bandwidth"),
            ("-ap m.tpm many scene.rad", "bandwidth"),
            ("-ap m.tpm 50", "no scene files"),
            ("-ap m.tpm 50 -x big scene.rad", "pixels"),
            ("-ap m.tpm 50 -zz scene.rad", "unknown option"),
            ("-ap m.tpm 50 -vp 1 2 scene.rad", "-vp"),
        ] {
            let e = match parse_rpict(&args(line)) {
                Ok(_) => panic!("{line}: accepted"),
                Err(e) => format!("{e:#}"),
            };
            assert!(e.contains(want), "{line}: {e}");
        }
    }
}
