//! `bench gather`: the final gather at the Cornell box's 14 reference points
//! (tests/data/radiance/cornell_irradiance.txt, a converged Radiance
//! reference) against Radiance's `rtrace -h -I -ab 1 -aa 0 -ad M -ap MAP N`
//! on a global photon map of the same size, both as processes in the same
//! run (load, gather, write), with each one's RMS error against the
//! reference; then the cost of a gathered cube against an ungathered one.

use super::*;

/// The reference: `x y z nx ny nz E se` per line, `#` comments.
const REFERENCE: &str = include_str!("../../../tests/data/radiance/cornell_irradiance.txt");

#[derive(Args, Debug)]
pub(super) struct GatherBenchArgs {
    /// Photons in each map (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    photons: u64,
    /// Gather rays per point (Radiance's -ad).
    #[arg(long, default_value_t = 1024)]
    ad: u32,
    /// Photons per estimate at the gather hits (Radiance's -ap MAP N).
    #[arg(short = 'N', default_value_t = 50)]
    n: usize,
    /// Runs of each; the fastest is kept.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Cube size (square) and gather rays for the cube's cost.
    #[arg(long, default_value_t = 48)]
    cube_size: u32,
    #[arg(long, default_value_t = 64)]
    cube_gather: u32,
    #[command(flatten)]
    radiance: RadianceOpts,
}

/// The reference points and values.
fn reference() -> anyhow::Result<(String, Vec<f64>)> {
    let (mut points, mut values) = (String::new(), Vec::new());
    for (k, line) in REFERENCE.lines().enumerate().filter(|(_, l)| !l.trim_start().starts_with('#') && !l.trim().is_empty()) {
        let v: Vec<&str> = line.split_whitespace().collect();
        anyhow::ensure!(v.len() == 8, "cornell_irradiance.txt:{}: expected x y z nx ny nz E se", k + 1);
        points.push_str(&v[..6].join(" "));
        points.push('\n');
        values.push(v[6].parse().with_context(|| format!("cornell_irradiance.txt:{}: bad value", k + 1))?);
    }
    Ok((points, values))
}

/// RMS relative error of rtrace's output (R G B per line) against `want`.
fn rms_error(out: &Path, want: &[f64]) -> anyhow::Result<f64> {
    let text = std::fs::read_to_string(out).with_context(|| format!("{}: cannot read", out.display()))?;
    let got: Vec<f64> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().take(3).filter_map(|v| v.parse::<f64>().ok()).sum::<f64>() / 3.0)
        .collect();
    anyhow::ensure!(got.len() == want.len(), "{}: {} values for {} points", out.display(), got.len(), want.len());
    Ok((got.iter().zip(want).map(|(g, w)| (g / w - 1.0).powi(2)).sum::<f64>() / want.len() as f64).sqrt())
}

pub(super) fn bench_gather(a: GatherBenchArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let (points, want) = reference()?;
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let dir = tmp.path();
    std::fs::write(dir.join("cornell.rad"), CORNELL_RAD)?;
    let pts = dir.join("points.txt");
    std::fs::write(&pts, &points)?;
    let exe = std::env::current_exe().context("cannot find the slowlight executable")?;
    let (ad, n) = (a.ad.to_string(), a.n.to_string());
    let mut map = Command::new(&exe);
    map.current_dir(dir).args(["mkpmap", "-apt", "cornell.tpm", &a.photons.to_string(), &C_MM.to_string(), "cornell.rad"]);
    measure(&mut map, "slowlight mkpmap", &dir.join("mkpmap.out"), &dir.join("mkpmap.err"))?;
    let sl_out = dir.join("slowlight.out");
    let sl = best_of(a.repeat, |m: &Measured| m.seconds, || {
        let mut cmd = Command::new(&exe);
        cmd.current_dir(dir).args(["rtrace", "-h", "-I", "-ab", "1", "-ad", &ad, "-ap", "cornell.tpm", &n, "cornell.rad"]);
        measure_input(&mut cmd, "slowlight rtrace", Some(&pts), &sl_out, &dir.join("slowlight.err"))
    })?;
    let sl_rms = rms_error(&sl_out, &want)?;
    println!("{:<58} {:>9} {:>9} {:>8}", "step", "wall s", "CPU s", "RMS err");
    let cpu = |m: &Measured| m.cpu_seconds.map_or("-".to_string(), |c| format!("{c:.3}"));
    println!("{:<58} {:>9.3} {:>9} {:>7.2}%", format!("slowlight rtrace -I -ab 1 -ad {ad} -ap map {n}"), sl.seconds, cpu(&sl), 100.0 * sl_rms);
    let mut json = serde_json::json!({ "machine": machine, "photons": a.photons, "ad": a.ad, "n": a.n, "slowlight": sl, "slowlight_rms": sl_rms });
    if let Some(rad) = find_radiance(&a.radiance)? {
        radiance_octree(&rad, dir)?;
        radiance_mkpmap(&rad, dir, a.photons, 1)?;
        let rad_out = dir.join("radiance.out");
        let r = best_of(a.repeat, |m: &Measured| m.seconds, || {
            let mut cmd = rad.command("rtrace");
            cmd.current_dir(dir).args(["-h", "-I", "-ab", "1", "-aa", "0", "-ad", &ad, "-ap", "cornell.gpm", &n, "cornell.oct"]);
            measure_input(&mut cmd, "Radiance rtrace", Some(&pts), &rad_out, &dir.join("radiance.err"))
        })?;
        let r_rms = rms_error(&rad_out, &want)?;
        println!("{:<58} {:>9.3} {:>9} {:>7.2}%", format!("Radiance rtrace -I -ab 1 -aa 0 -ad {ad} -ap map {n}"), r.seconds, cpu(&r), 100.0 * r_rms);
        let ratio = r.seconds / sl.seconds.max(1e-9);
        let cpu_ratio = r.cpu_seconds.zip(sl.cpu_seconds).map(|(a, b)| a / b.max(1e-9));
        let cpu_text = cpu_ratio.map_or(String::new(), |c| format!(", {c:.1}x by CPU time"));
        println!("bench gather: slowlight {ratio:.1}x Radiance's speed (wall{cpu_text}) at {:.2} % RMS against its {:.2} %", 100.0 * sl_rms, 100.0 * r_rms);
        json["radiance"] = serde_json::to_value(r)?;
        json["radiance_rms"] = r_rms.into();
    }
    // A gathered cube against an ungathered one (same size, N, bins).
    let renderer = Renderer::new(Arc::new(World::new(super::super::demo::cornell_scene()?, Backend::Bvh)?), Arc::new(load_tpm(&dir.join("cornell.tpm"), false)?));
    let view = cornell_view()?;
    let (w, h) = view.resolution(a.cube_size, a.cube_size, 1.0);
    let camera = Camera::new(&view, w, h)?;
    let bins = crate::base::TimeBins::new(0.0, 15e-9, 100).map_err(anyhow::Error::msg)?;
    let settings = CubeSettings::new(bins, 0.05);
    let mut cube_s = [0.0; 2];
    for (k, rays) in [0, a.cube_gather].into_iter().enumerate() {
        let est = EstimateConfig { n: a.n, gather: Some(rays), ..EstimateConfig::default() }.as_steady();
        let (ctx, _) = renderer.cube_context(&est, crate::pipeline::renderer::CUBE_SHADOW_SAMPLES)?;
        cube_s[k] = best_of(a.repeat, |t: &(_, f64, _)| t.1, || timed(|| Ok(ctx.render_cube(&camera, w, h, &settings, None))))?.1;
    }
    println!("{:<58} {:>9.3}", format!("cube {w}x{h}x100, N={}, no gather", a.n), cube_s[0]);
    println!("{:<58} {:>9.3}", format!("cube {w}x{h}x100, N={}, --gather {}", a.n, a.cube_gather), cube_s[1]);
    println!("bench gather: a {}-ray gathered cube costs {:.1}x an ungathered one", a.cube_gather, cube_s[1] / cube_s[0].max(1e-9));
    json["cube_s"] = serde_json::json!({ "plain": cube_s[0], "gathered": cube_s[1], "gather_rays": a.cube_gather });
    write_json(&a.radiance.json, &json)
}
