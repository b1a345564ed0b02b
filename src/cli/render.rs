//! `slowlight render` (friendly form) and `slowlight rpict` (Radiance's
//! form): one transient or steady frame from a photon map.
//!
//! `rpict -ap map.tpm N [T] -vf view.vf -x 512 -y 512 scene.rad > frame.hdr`
//! renders with N photons per estimate at time T (seconds, or `5ns`);
//! without T the frame is steady.

use super::args::{fmt_time, parse_time};
use super::common::{load, Loaded, SceneArgs};
use super::estimate_opts::{shadow_direct, EstimateOpts, Resolved};
use super::view_args::ViewArgs;
use crate::output::{write_image, ImageMeta};
use crate::map::file::{load_tpm, PhotonMap};
use crate::base::progress::progress_bar;
use crate::render::camera::Camera;
use crate::photons::emitter::Emitters;
use crate::render::direct::DirectLight;
use crate::render::frame::FrameSettings;
use crate::scene::view::View;
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;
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
    /// Photons per estimate (the bandwidth N): default 100 for a frame, 500
    /// for a cube (--times), whose 3D gather is shared by all bins.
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
    /// With --times: each indirect photon is spread evenly over its arrival
    /// time ± TIME_BLUR × its time of flight (0.4 of that for one-bounce
    /// photons; direct light is never spread), which averages the noise of
    /// slowly varying multi-bounce light; 0 = plain bins.
    #[arg(long, default_value_t = 0.05)]
    pub time_blur: f64,
    /// With --times: frames per second of .mp4/.gif outputs.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f32,
    /// Write one set of outputs per light source (file names get the source name).
    #[arg(long)]
    pub split_sources: bool,
}

/// A frame request after parsing either form.
pub struct FrameJob {
    pub view: View,
    pub width: u32,
    pub height: u32,
    pub time: Option<f64>,
    pub n: usize,
    pub spp: u32,
    /// Steady frames: interpolate photon estimates between neighbouring
    /// pixels (see `FrameSettings::interpolate`).
    pub interpolate: bool,
    pub exposure: Option<f32>,
    pub outputs: Vec<PathBuf>,
    pub est: EstimateOpts,
}

pub fn run_render(a: RenderArgs) -> anyhow::Result<()> {
    let (view, width, height) = a.view.resolve()?;
    let loaded = load(&a.scene)?;
    let map = load_tpm(&a.map, false)?;
    anyhow::ensure!(a.fps > 0.0 && a.fps.is_finite(), "--fps must be positive");
    anyhow::ensure!(a.time_blur >= 0.0 && a.time_blur <= 1.0, "--time-blur must be between 0 and 1, found {}", a.time_blur);
    let jobs: Vec<(EstimateOpts, Vec<PathBuf>)> = if a.split_sources {
        map.header
            .sources
            .iter()
            .map(|s| {
                let mut est = a.est.clone();
                est.sources = vec![s.name.clone()];
                (est, a.outputs.iter().map(|o| with_suffix(o, &s.name)).collect())
            })
            .collect()
    } else {
        vec![(a.est.clone(), a.outputs.clone())]
    };
    for (est, outputs) in jobs {
        let n = a.n.unwrap_or(if a.times.is_some() { 500 } else { 100 });
        let job = FrameJob { view: view.clone(), width, height, time: a.time, n, spp: a.spp, interpolate: !a.no_interp, exposure: a.exposure, outputs, est };
        match a.times {
            Some((t0, t1, count)) => {
                let opts = CubeOptions { time_blur: a.time_blur, fps: a.fps, streak: a.streak.clone(), tof: a.tof.clone() };
                render_cube_job(&loaded, &map, &job, (t0, t1, count), &opts)?
            }
            None => {
                anyhow::ensure!(a.streak.is_none() && a.tof.is_none(), "--streak and --tof need --times");
                render_job(&loaded, &map, &job)?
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

/// Shadow rays per source per eye vertex in cubes: the direct response of a
/// point spreads over the source's range of distances, several bins.
const CUBE_SHADOW_SAMPLES: u32 = 16;

/// Cube-only settings.
pub struct CubeOptions {
    pub time_blur: f64,
    pub fps: f32,
    pub streak: Option<String>,
    pub tof: Option<String>,
}

pub fn render_cube_job(loaded: &Loaded, map: &PhotonMap, job: &FrameJob, times: (f64, f64, usize), a: &CubeOptions) -> anyhow::Result<()> {
    use crate::map::estimate::Quantity;
    use crate::base::TimeBins;
    let t0 = Instant::now();
    let bins = TimeBins::new(times.0, times.1, times.2).map_err(anyhow::Error::msg)?;
    let need = crate::render::cube::Cube::bytes(job.width, job.height, bins.count);
    if let Some(avail) = crate::map::build::available_memory() {
        anyhow::ensure!(
            need < avail / 2,
            "a {}x{}x{} cube needs {:.2} GB but only {:.2} GB of memory is available; use fewer bins or pixels",
            job.width, job.height, bins.count, need as f64 / 1e9, avail as f64 / 1e9
        );
    }
    // The cube gathers in 3D; its bandwidth is the steady one.
    let mut est = job.est.clone();
    est.quantity = Some("steady".into());
    let mut r = est.resolve(map, job.n, None)?;
    let camera = Camera::new(&job.view, job.width, job.height)?;
    let emitters = Emitters::from_scene(&loaded.scene, map.header.meters_per_unit);
    let mask = shadow_direct(&est, &mut r, map, &emitters)?;
    let mut ctx = loaded.context(map, &r);
    ctx.direct = mask.map(|m| DirectLight::new(&emitters, loaded.accel.as_ref(), CUBE_SHADOW_SAMPLES, Some(m)));
    let clock = super::estimate_opts::parse_clock(&job.est.clock)?;
    let bar = progress_bar(job.height as u64, "rendering cube");
    let cube = ctx.render_cube(&camera, job.width, job.height, bins, clock, a.time_blur, job.spp, 0, 8, Some(&bar));
    bar.finish_and_clear();
    eprintln!(
        "cube {}x{}x{} ({} to {}, bins of {}), {} clock, N = {}, {:.2} s",
        job.width, job.height, bins.count, fmt_time(bins.t0), fmt_time(times.1), fmt_time(bins.dt), clock.name(), job.n, t0.elapsed().as_secs_f64()
    );
    let (exposure, exposure_note) = match job.exposure {
        Some(e) => (e, format!("exposure {e:.4e} (given)")),
        None => {
            // At half size and interpolated: the exposure needs the image's
            // level (a percentile), not every pixel's own search.
            let (w, h) = (job.width.div_ceil(2), job.height.div_ceil(2));
            let settings = FrameSettings { quantity: Quantity::Steady, spp: job.spp.max(1), interpolate: true, ..Default::default() };
            let steady = ctx.render(&Camera::new(&job.view, w, h)?, w, h, &settings, None);
            let es = crate::output::tonemap::auto_exposure(&steady);
            let tau = mean_time_of_flight(map);
            let e = es * tau as f32;
            (e, format!("exposure {e:.4e} = steady exposure {es:.4e} x mean time of flight {}", fmt_time(tau)))
        }
    };
    let meta = super::cube::CubeMeta {
        view: job.view.to_radiance(),
        clock: clock.name().to_string(),
        c: map.header.c,
        n: job.n,
        exposure,
        exposure_note,
        fps: a.fps,
    };
    super::cube::write_cube_outputs(&cube, &job.outputs, &meta)?;
    let near = job.outputs.first().cloned().unwrap_or_else(|| PathBuf::from("."));
    if let Some(sp) = &a.streak {
        let y: u32 = sp
            .strip_prefix("row=")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| anyhow::anyhow!("--streak: expected row=Y, found '{sp}'"))?;
        anyhow::ensure!(y < job.height, "--streak row={y}: the image has rows 0 to {}", job.height - 1);
        super::cube::write_streak(&cube, y, &near, &meta)?;
    }
    if let Some(f) = &a.tof {
        let hz = parse_frequency(f)?;
        super::cube::write_tof(&cube, hz, &near, &meta)?;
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

/// Renders a frame and writes every requested output.
pub fn render_job(loaded: &Loaded, map: &PhotonMap, job: &FrameJob) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let r = job.est.resolve(map, job.n, job.time)?;
    let pixels = render_frame(loaded, map, &r, job)?;
    let exposure = job.exposure.unwrap_or_else(|| crate::output::tonemap::auto_exposure(&pixels));
    let meta = frame_meta(&job.view, &r, job, exposure);
    for out in &job.outputs {
        write_image(out, job.width, job.height, &pixels, &meta)?;
        if out.as_os_str() != "-" {
            eprintln!("wrote {}", out.display());
        }
    }
    eprintln!(
        "{} {}x{} frame, {} in {}, N = {}, {:.2} s (PNG exposure {exposure:.4e})",
        r.quantity.name(),
        job.width,
        job.height,
        describe_time(job.time, &r),
        r.quantity.radiance_unit(),
        job.n,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Flux-weighted mean time of flight of the map's photons, seconds: the
/// time scale that turns a steady exposure into one for time densities.
pub fn mean_time_of_flight(map: &PhotonMap) -> f64 {
    let photons = map.tree.photons();
    let stride = (photons.len() / 100_000).max(1);
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for p in photons.iter().step_by(stride) {
        let f = p.flux();
        let w = (f[0] + f[1] + f[2]) as f64;
        num += w * p.s() as f64;
        den += w;
    }
    if den > 0.0 {
        num / den / map.header.c
    } else {
        1e-9
    }
}

fn describe_time(time: Option<f64>, r: &Resolved) -> String {
    match time {
        Some(t) => format!("t = {} ({} clock)", fmt_time(t), r.clock.name()),
        None => "steady".to_string(),
    }
}

pub fn render_frame(loaded: &Loaded, map: &PhotonMap, r: &Resolved, job: &FrameJob) -> anyhow::Result<Vec<[f32; 3]>> {
    let camera = Camera::new(&job.view, job.width, job.height)?;
    let emitters = Emitters::from_scene(&loaded.scene, map.header.meters_per_unit);
    let mut r = Resolved { quantity: r.quantity, settings: r.settings.clone(), filter: r.filter.clone(), clock: r.clock };
    let mask = shadow_direct(&job.est, &mut r, map, &emitters)?;
    let mut ctx = loaded.context(map, &r);
    ctx.direct = mask.map(|m| DirectLight::new(&emitters, loaded.accel.as_ref(), 4, Some(m)));
    let settings = FrameSettings {
        quantity: r.quantity,
        clock: r.clock,
        time: job.time.unwrap_or(0.0),
        spp: job.spp.max(1),
        interpolate: job.interpolate,
        ..Default::default()
    };
    let bar = progress_bar(job.height as u64, "rendering rows");
    let pixels = ctx.render(&camera, job.width, job.height, &settings, Some(&bar));
    bar.finish_and_clear();
    Ok(pixels)
}

pub fn frame_meta(view: &View, r: &Resolved, job: &FrameJob, exposure: f32) -> ImageMeta {
    let mut attrs = vec![
        ("QUANTITY".to_string(), r.quantity.name().to_string()),
        ("UNIT".to_string(), r.quantity.radiance_unit().to_string()),
        ("CLOCK".to_string(), r.clock.name().to_string()),
        ("PHOTONS_PER_ESTIMATE".to_string(), job.n.to_string()),
        ("MAX_RADIUS".to_string(), format!("{} scene units", r.settings.max_radius)),
        ("TIME_SCALE".to_string(), r.settings.time_scale.to_string()),
    ];
    if let Some(t) = job.time {
        attrs.insert(0, ("TIME".to_string(), format!("{t:e} s")));
    }
    if let crate::map::estimate::Quantity::Pulse { width, .. } = r.quantity {
        attrs.push(("PULSE".to_string(), format!("{width:e} s")));
    }
    ImageMeta { view: Some(view.to_radiance()), exposure, attrs }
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
    &["-ab", "-aa", "-ar", "-ad", "-as", "-av", "-aw", "-lw", "-dj", "-ds", "-dt", "-dc", "-dr", "-dp", "-ss", "-st", "-pj", "-pm", "-pd", "-t", "-sj"];

/// Parses Radiance's rpict command line into a frame job and scene options.
pub fn parse_rpict(args: &[String]) -> anyhow::Result<(PathBuf, SceneArgs, FrameJob)> {
    let mut map: Option<PathBuf> = None;
    let mut n = 50usize;
    let mut time = None;
    let mut view = View::default();
    let (mut xmax, mut ymax, mut pa) = (512u32, 512u32, 1.0f64);
    let mut outputs = Vec::new();
    let mut files = Vec::new();
    let mut est = EstimateOpts::default();
    let mut spp = 1;
    let mut interpolate = true;
    let mut exposure = None;
    let mut allow_shell = false;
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
            "--quantity" | "--clock" | "--kernel" | "--pulse-shape" | "--bounces" | "--source" | "--pulse" | "--time-scale" | "--direct" => {
                let v = need(i + 1, a, "a value")?;
                match a {
                    "--direct" => est.direct = Some(v),
                    "--quantity" => est.quantity = Some(v),
                    "--clock" => est.clock = v,
                    "--kernel" => est.kernel = v,
                    "--pulse-shape" => est.pulse_shape = v,
                    "--bounces" => est.bounces = Some(v),
                    "--source" => est.sources.push(v),
                    "--pulse" => est.pulse = Some(parse_time(&v).map_err(|e| anyhow::anyhow!("rpict: --pulse: {e}"))?),
                    _ => est.time_scale = Some(v.parse().map_err(|_| anyhow::anyhow!("rpict: --time-scale needs a number, found '{v}'"))?),
                }
                i += 2;
            }
            "--no-interp" => {
                interpolate = false;
                i += 1;
            }
            "--allow-shell" => {
                allow_shell = true;
                i += 1;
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
    let map = map.context("rpict: no photon map; give -ap map.tpm N [T]")?;
    anyhow::ensure!(!files.is_empty(), "rpict: no scene files given");
    anyhow::ensure!(xmax > 0 && ymax > 0 && xmax <= 16384 && ymax <= 16384, "rpict: -x and -y must be between 1 and 16384");
    view.validate()?;
    let (width, height) = view.resolution(xmax, ymax, pa);
    if outputs.is_empty() {
        outputs.push(PathBuf::from("-"));
    }
    let scene = SceneArgs { scene: files, allow_shell, backend: crate::geometry::Backend::Bvh };
    Ok((map, scene, FrameJob { view, width, height, time, n, spp, interpolate, exposure, outputs, est }))
}

pub fn run_rpict(a: RpictArgs) -> anyhow::Result<()> {
    let (map_path, scene, job) = parse_rpict(&a.args)?;
    if job.outputs.iter().any(|o| o.as_os_str() == "-") && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        bail!("rpict: refusing to write a binary picture to the terminal; redirect it (> frame.hdr) or use -o frame.hdr");
    }
    let loaded = load(&scene)?;
    let map = load_tpm(&map_path, false)?;
    render_job(&loaded, &map, &job)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn seed_rpict_line_parses() {
        let (map, scene, job) = parse_rpict(&args("-ap bonzo.tpm 100 5e-9 -vtv -vp 0 0 0 -vd 0 1 0 -x 64 -y 32 -ab 2 scene.rad")).unwrap();
        assert_eq!(map, PathBuf::from("bonzo.tpm"));
        assert_eq!(job.n, 100);
        assert_eq!(job.time, Some(5e-9));
        assert_eq!(scene.scene, vec![PathBuf::from("scene.rad")]);
        assert_eq!(job.outputs, vec![PathBuf::from("-")]);
        // Square 45° view into a 64x32 box: rpict keeps the aspect, so 32x32.
        assert_eq!((job.width, job.height), (32, 32));
        let (_, _, job) = parse_rpict(&args("-ap m.tpm 50 scene.rad")).unwrap();
        assert_eq!(job.time, None);
        let (_, _, job) = parse_rpict(&args("-ap m.tpm 50 5ns -o f.hdr scene.rad")).unwrap();
        assert_eq!(job.time, Some(5e-9));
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
