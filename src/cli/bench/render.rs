//! `bench render`: frames in process and `rpict` as processes, against
//! Radiance's rpict.

use super::*;
use crate::shading::mean;

#[derive(Args, Debug)]
pub(super) struct RenderBenchArgs {
    /// Photons in the map (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    pub(super) photons: u64,
    /// Image size in pixels (square view, so square frames).
    #[arg(long, default_value_t = 512)]
    pub(super) size: u32,
    /// Photons per estimate.
    #[arg(short = 'N', default_value_t = 50)]
    pub(super) n: usize,
    /// Time of the `density` frame.
    #[arg(long, default_value = "5ns", value_parser = parse_time)]
    pub(super) time: f64,
    /// Runs of each frame; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    #[command(flatten)]
    pub(super) radiance: RadianceOpts,
}

#[derive(Serialize, Debug)]
pub(super) struct RenderRow {
    pub(super) step: String,
    pub(super) program: String,
    pub(super) threads: usize,
    pub(super) seconds: f64,
    /// CPU seconds, all threads (in process: of this process over the step).
    pub(super) cpu_seconds: Option<f64>,
    pub(super) estimates_per_s: Option<f64>,
}

impl RenderRow {
    fn new(step: String, program: &str, threads: usize, seconds: f64, cpu_seconds: Option<f64>) -> RenderRow {
        RenderRow { step, program: program.to_string(), threads, seconds, cpu_seconds, estimates_per_s: None }
    }
}

#[derive(Serialize)]
pub(super) struct RenderReport {
    pub(super) machine: Machine,
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) n: usize,
    pub(super) photons: u64,
    /// Photon-map estimates per frame (diffuse eye-path vertices).
    pub(super) estimates: u64,
    pub(super) rows: Vec<RenderRow>,
    /// Mean pixel values of the steady frames, W/sr/m²: slowlight, Radiance.
    pub(super) mean_radiance: (f64, Option<f64>),
    /// Radiance rpict wall time over slowlight rpict wall time, all threads and one.
    pub(super) speedup: Option<f64>,
    pub(super) speedup_one_thread: Option<f64>,
    /// Radiance rpict CPU time over slowlight rpict CPU time (all threads).
    pub(super) speedup_cpu: Option<f64>,
    /// The same with `--no-interp` (one photon search per pixel), all threads.
    pub(super) speedup_no_interp: Option<f64>,
    /// Transient frames as processes (all threads): what, seconds, and
    /// Radiance's steady rpict time over it.
    pub(super) transient: Vec<(String, f64, Option<f64>)>,
    /// `rtrace -I` points per second at a time (all threads, a process):
    /// with `-ab 0`, and with the default final gather.
    pub(super) rtrace_points_per_s: [f64; 2],
}

/// Photon-map estimates a frame makes: one per diffuse side with a non-zero
/// weight at each diffuse eye-path vertex, as `RenderContext::shade` does.
pub(super) fn count_estimates(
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

pub(super) fn mean_value(pixels: &[[f32; 3]]) -> f64 {
    pixels.iter().map(|p| mean(*p) as f64).sum::<f64>() / pixels.len().max(1) as f64
}

pub(super) fn bench_render(a: RenderBenchArgs) -> anyhow::Result<()> {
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
    let (renderer, seconds, cpu) = timed(|| {
        let world = load_cornell(&rad_file)?;
        let settings = MapSettings { command_line: "slowlight bench render".into(), ..MapSettings::new(a.photons, C_MM) };
        let built = build_map(&world.scene, world.accel.as_ref(), &settings)?;
        write_tpm(&tpm, &built.header, &built.tree, true)?;
        Ok(Renderer::new(Arc::new(world), Arc::new(load_tpm(&tpm, false)?)))
    })?;
    let map = renderer.map();
    rows.push(RenderRow::new(format!("map, {} photons", map.tree.len()), "slowlight", threads, seconds, cpu));

    let view = cornell_view()?;
    let (w, h) = view.resolution(a.size, a.size, 1.0);
    let mut job = FrameConfig { estimate: EstimateConfig { n: a.n, ..EstimateConfig::default() }, ..FrameConfig::new(view, w, h) };
    let estimates = {
        let (ctx, _) = renderer.context(&job.estimate, None, 0)?;
        count_estimates(&ctx, &Camera::new(&job.view, w, h)?, w, h)
    };
    let mut steady_mean = 0.0;
    for (time, interpolate) in [(None, true), (None, false), (Some(a.time), true)] {
        (job.time, job.interpolate) = (time, interpolate);
        let label = match time {
            None if interpolate => format!("steady {w}x{h} N={}", a.n),
            None => "same, --no-interp".to_string(),
            Some(t) => format!("density {}, N={}", super::super::args::fmt_time(t), a.n),
        };
        // Set-up (map statistics for the automatic radius) and frame apart:
        // only the frame makes estimates.
        let (_, seconds, cpu) = timed(|| renderer.resolve(&job.estimate, time))?;
        rows.push(RenderRow::new("estimator set-up".into(), "slowlight", threads, seconds, cpu));
        let (frame, seconds, cpu) = best_of(a.repeat, |t: &(_, f64, _)| t.1, || timed(|| renderer.frame(&job)))?;
        if time.is_none() && interpolate {
            steady_mean = frame.mean();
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
    // Transient frames, the seed's own command among them (`-ap map 100 5e-9`).
    let (t_front, t_late) = (format!("{:e}", 1.2e-9), format!("{:e}", a.time));
    let transient_runs = [
        (format!("rpict at 1.2 ns (front), N={}", a.n), vec![n.clone(), t_front]),
        (format!("rpict at {}, N={}", super::super::args::fmt_time(a.time), a.n), vec![n.clone(), t_late]),
        ("rpict -ap map 100 5e-9 (seed)".to_string(), vec!["100".to_string(), "5e-9".to_string()]),
    ];
    let mut transient = Vec::new();
    for (label, ap) in transient_runs {
        let mut cmd = slowlight_command(threads)?;
        cmd.current_dir(dir).args(["rpict", "-ap", "cornell.tpm"]).args(&ap);
        cmd.args(["-x", &size, "-y", &size, "-vf", "cornell.vf", "-o", "transient.hdr", "cornell.rad"]);
        let (out, err) = (dir.join("rpict.out"), dir.join("rpict.err"));
        let m = best_of(a.repeat, |m: &Measured| m.seconds, || measure(&mut cmd, "slowlight rpict", &out, &err))?;
        rows.push(RenderRow::new(label.clone(), "slowlight", threads, m.seconds, m.cpu_seconds));
        transient.push((label, m.seconds, None));
    }
    // rtrace at a time: points on the floor, one per line.
    const POINTS: usize = 20_000;
    let pts: String = (0..POINTS).map(|i| format!("{} 0.5 {} 0 1 0\n", 10.0 + (i % 200) as f64 * 2.7, 10.0 + (i / 200) as f64 * 5.3)).collect();
    std::fs::write(dir.join("points.txt"), pts)?;
    // The harness gives children no standard input: the shell redirects it, then becomes slowlight.
    let exe = std::env::current_exe().context("cannot find the slowlight executable")?;
    // Without a final gather (-ab 0: the estimate at the point itself), then
    // with rtrace's default gather on a twentieth of the points.
    let mut rtrace_points_per_s = [0.0; 2];
    for (k, (ab, count)) in [("-ab 0 ", POINTS), ("", POINTS / 20)].into_iter().enumerate() {
        let line = format!("head -n {count} points.txt | exec '{}' --threads {threads} rtrace -h -I {ab}-ap cornell.tpm {n} {:e} cornell.rad", exe.display(), a.time);
        let mut cmd = Command::new("sh");
        cmd.current_dir(dir).args(["-c", &line]);
        let (out, err) = (dir.join("rtrace.out"), dir.join("rtrace.err"));
        let m = best_of(a.repeat, |m: &Measured| m.seconds, || measure(&mut cmd, "slowlight rtrace", &out, &err))?;
        rtrace_points_per_s[k] = count as f64 / m.seconds.max(1e-9);
        let what = if ab.is_empty() { "default final gather" } else { "-ab 0" };
        rows.push(RenderRow::new(format!("rtrace -I {count} points at {}, {what}", super::super::args::fmt_time(a.time)), "slowlight", threads, m.seconds, m.cpu_seconds));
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
        for t in &mut transient {
            t.2 = Some(m.seconds / t.1);
        }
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
    for (label, seconds, ratio) in &transient {
        match ratio {
            Some(r) => println!("bench render: transient {label}: {seconds:.3} s, Radiance's steady rpict / this {r:.2} (target >= 5)"),
            None => println!("bench render: transient {label}: {seconds:.3} s"),
        }
    }
    println!("bench render: rtrace -I at a time: {:.0} points/s with -ab 0, {:.0} points/s with the default final gather", rtrace_points_per_s[0], rtrace_points_per_s[1]);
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
        transient,
        rtrace_points_per_s,
    };
    write_json(&a.radiance.json, &report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_are_counted_per_diffuse_hit() {
        let dir = tempfile::tempdir().unwrap();
        let rad = write_cornell(dir.path()).unwrap();
        let out = dir.path().join("m.tpm");
        pipeline(&rad, 5_000, &out).unwrap();
        let renderer = Renderer::new(Arc::new(load_cornell(&rad).unwrap()), Arc::new(load_tpm(&out, false).unwrap()));
        let (ctx, _) = renderer.context(&EstimateConfig { n: 20, ..EstimateConfig::default() }, None, 0).unwrap();
        let loaded = renderer.world().unwrap();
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
