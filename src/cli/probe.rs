//! `slowlight probe map.tpm scene.rad --points pts.txt --times 0..40ns:400
//! -o profile.csv --plot profile.png`: time profiles of irradiance at
//! chosen points, with rise times and decay constants.
//!
//! The point file has lines `x y z nx ny nz [name]` (scene units; the normal
//! faces the side light is measured on). The CSV has one row per bin: the
//! bin centre time in s, then per point the time density of irradiance in
//! W/m²/s (Radiance's luminance weighting of R, G, B). The summary, printed
//! and written beside the CSV as `<name>-summary.csv`, gives per point the
//! steady irradiance (W/m²), the first arrival (first bin reaching 5 % of
//! the peak), the peak time, the times at which the step response (the
//! running integral of the profile) reaches 50, 90 and 99 % of the steady
//! value, and the decay time constant of the tail (log-linear fit from the
//! 90 % rise time to where the profile falls below 1e-3 of its peak).
//!
//! Given the scene, direct light comes from shadow rays to its local
//! sources (256 strata each, every stratum spread over its arrival times),
//! as in frames and cubes, so arrivals are those of the point itself
//! rather than of its photon neighbourhood; `--direct photons`, `--bounces`
//! or no scene use the direct photons.

use super::args::fmt_time;
use super::common::{load_scene, Loaded};
use super::cube::parse_times;
use super::estimate_opts::{shadow_direct, EstimateOpts};
use crate::geometry::Backend;
use crate::output::atomic::write_atomic;
use crate::output::plot::{line_plot, Series};
use crate::output::tonemap::luminance;
use crate::map::estimate::{Estimator, Quantity};
use crate::base::TimeBins;
use crate::map::file::load_tpm;
use crate::photons::emitter::Emitters;
use crate::base::sampling::Rng;
use crate::map::kdtree::Neighbours;
use crate::render::direct::DirectLight;
use anyhow::Context;
use clap::Args;
use glam::Vec3;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct ProbeArgs {
    /// Photon map (.tpm).
    pub map: PathBuf,
    /// Scene files: direct light by shadow rays to its sources (without, the
    /// probes use the map's direct photons).
    #[arg(value_name = "SCENE.rad")]
    pub scene: Vec<PathBuf>,
    /// Point file: lines `x y z nx ny nz [name]`.
    #[arg(long)]
    pub points: PathBuf,
    /// Time bins T0..T1:N, e.g. 0..40ns:400.
    #[arg(long, value_parser = parse_times)]
    pub times: (f64, f64, usize),
    /// Output CSV (time density of irradiance, W/m²/s).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Also plot the profiles to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Photons gathered per point (shared by all bins).
    #[arg(short = 'N', long = "photons", default_value_t = 500)]
    pub n: usize,
    /// Relative half-width of the time box of indirect photons (see
    /// `render --time-blur`).
    #[arg(long, default_value_t = 0.05)]
    pub time_blur: f64,
    #[command(flatten)]
    pub est: EstimateOpts,
    /// Allow shell `!command` lines in the scene (off by default).
    #[arg(long)]
    pub allow_shell: bool,
}

#[derive(Debug)]
pub struct ProbePoint {
    pub p: Vec3,
    pub n: Vec3,
    pub name: String,
}

pub fn read_points(path: &Path) -> anyhow::Result<Vec<ProbePoint>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the point file", path.display()))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let at = format!("{}:{}", path.display(), k + 1);
        let toks: Vec<&str> = t.split_whitespace().collect();
        anyhow::ensure!(toks.len() >= 6, "{at}: expected x y z nx ny nz [name], found {} values", toks.len());
        let mut v = [0.0f32; 6];
        for (i, slot) in v.iter_mut().enumerate() {
            *slot = toks[i].parse::<f32>().ok().filter(|x| x.is_finite()).with_context(|| format!("{at}: '{}' is not a finite number", toks[i]))?;
        }
        let n = Vec3::new(v[3], v[4], v[5]);
        anyhow::ensure!(n.length_squared() > 0.0, "{at}: the normal is zero");
        let name = if toks.len() > 6 { toks[6..].join("_") } else { format!("p{}", out.len() + 1) };
        out.push(ProbePoint { p: Vec3::new(v[0], v[1], v[2]), n: n.normalize(), name });
    }
    anyhow::ensure!(!out.is_empty(), "{}: no points", path.display());
    Ok(out)
}

/// The summary figures of one profile (times in s, NaN where not reached).
#[derive(Debug, Clone, Copy)]
pub struct ProfileSummary {
    pub steady: f64,
    pub arrival: f64,
    pub peak: f64,
    pub rise: [f64; 3],
    pub decay: f64,
}

pub fn summarise(h: &[f64], bins: &TimeBins, steady: f64) -> ProfileSummary {
    let nan = f64::NAN;
    let (imax, vmax) = h.iter().copied().enumerate().fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if vmax <= 0.0 {
        return ProfileSummary { steady, arrival: nan, peak: nan, rise: [nan; 3], decay: nan };
    }
    let arrival = h.iter().position(|&v| v >= 0.05 * vmax).map_or(nan, |i| bins.centre(i));
    let mut rise = [nan; 3];
    let mut acc = 0.0;
    for (i, &v) in h.iter().enumerate() {
        let before = acc;
        acc += v * bins.dt;
        for (k, f) in [0.5, 0.9, 0.99].iter().enumerate() {
            let goal = f * steady;
            if rise[k].is_nan() && steady > 0.0 && acc >= goal {
                // Linear within the bin.
                let frac = if acc > before { (goal - before) / (acc - before) } else { 0.0 };
                rise[k] = bins.t0 + (i as f64 + frac) * bins.dt;
            }
        }
    }
    // Tail fit: from the 90 % rise (or the peak) to the last bin above 1e-3 of the peak.
    let start = if rise[1].is_finite() { bins.index(rise[1]).unwrap_or(imax).max(imax) } else { imax };
    let end = h.iter().rposition(|&v| v > 1e-3 * vmax).unwrap_or(imax);
    let pts: Vec<(f64, f64)> = (start..=end).filter(|&i| h[i] > 0.0).map(|i| (bins.centre(i), h[i].ln())).collect();
    let decay = if pts.len() >= 5 {
        let n = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (mx, my) = (sx / n, sy / n);
        let (num, den) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx).powi(2)));
        let slope = num / den;
        if slope < 0.0 { -1.0 / slope } else { nan }
    } else {
        nan
    };
    ProfileSummary { steady, arrival, peak: bins.centre(imax), rise, decay }
}

fn cell(t: f64) -> String {
    if t.is_finite() { format!("{t:.6e}") } else { "not reached".into() }
}

pub fn run(a: ProbeArgs) -> anyhow::Result<()> {
    let loaded = match a.scene.is_empty() {
        true => None,
        false => Some(Loaded::new(load_scene(&a.scene, a.allow_shell)?, Backend::Bvh)?),
    };
    let map = load_tpm(&a.map, false)?;
    let points = read_points(&a.points)?;
    let bins = TimeBins::new(a.times.0, a.times.1, a.times.2).map_err(anyhow::Error::msg)?;
    anyhow::ensure!(a.time_blur >= 0.0 && a.time_blur <= 1.0, "--time-blur must be between 0 and 1");
    let mut est_opts = a.est.clone();
    est_opts.quantity = Some("steady".into());
    let mut r = est_opts.resolve(&map, a.n, None)?;
    let emitters = loaded.as_ref().map(|l| Emitters::from_scene(&l.scene, map.header.meters_per_unit));
    let mask = match &emitters {
        Some(em) => shadow_direct(&est_opts, &mut r, &map, em)?,
        None => None,
    };
    let direct = loaded.as_ref().zip(emitters.as_ref()).zip(mask).map(|((l, em), m)| DirectLight::new(em, l.accel.as_ref(), 256, Some(m)));
    let est = Estimator::new(&map.tree, r.settings.clone(), r.filter.clone());
    let mut rng = Rng::new(0, 0);
    let mut nb = Neighbours::with_capacity(a.n);
    let mut profiles = Vec::new();
    let mut summaries = Vec::new();
    for pt in &points {
        let mut acc = vec![[0.0f32; 3]; bins.count];
        let earliest = direct.as_ref().map_or(0.0, |d| d.earliest_arrival(pt.p, map.header.c));
        est.binned(pt.p, pt.n, 0.0, earliest, &bins, a.time_blur, [1.0; 3], &mut nb, &mut acc);
        let mut e = est.irradiance(Quantity::Steady, pt.p, pt.n, 0.0, &mut nb);
        if let Some(d) = &direct {
            d.add_binned(pt.p, pt.n, &mut rng, 0.0, map.header.c, &bins, [1.0; 3], (0, 1), &mut acc);
            let ed = d.irradiance(pt.p, pt.n, &mut rng, 1);
            for c in 0..3 {
                e[c] += ed[c];
            }
        }
        let h: Vec<f64> = acc.iter().map(|v| luminance(*v) as f64).collect();
        let steady = luminance(e) as f64;
        summaries.push(summarise(&h, &bins, steady));
        profiles.push(h);
    }
    write_atomic(&a.output, |f| {
        write!(f, "time_s")?;
        for p in &points {
            write!(f, ",{} [W/m^2/s]", p.name)?;
        }
        writeln!(f)?;
        for b in 0..bins.count {
            write!(f, "{:.6e}", bins.centre(b))?;
            for h in &profiles {
                write!(f, ",{:.6e}", h[b])?;
            }
            writeln!(f)?;
        }
        Ok(())
    })?;
    let stem = a.output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "profile".into());
    let summary_path = a.output.with_file_name(format!("{stem}-summary.csv"));
    let header = "point,steady_W/m^2,first_arrival_s,peak_s,rise50_s,rise90_s,rise99_s,decay_time_constant_s";
    write_atomic(&summary_path, |f| {
        writeln!(f, "{header}")?;
        for (p, s) in points.iter().zip(&summaries) {
            writeln!(f, "{},{:.6e},{},{},{},{},{},{}", p.name, s.steady, cell(s.arrival), cell(s.peak), cell(s.rise[0]), cell(s.rise[1]), cell(s.rise[2]), cell(s.decay))?;
        }
        Ok(())
    })?;
    let ft = |t: f64| if t.is_finite() { fmt_time(t) } else { "—".to_string() };
    println!("{:<14} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}", "point", "steady W/m²", "arrival", "peak", "rise 50%", "rise 90%", "rise 99%", "decay τ");
    for (p, s) in points.iter().zip(&summaries) {
        println!("{:<14} {:>12.5} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}", p.name, s.steady, ft(s.arrival), ft(s.peak), ft(s.rise[0]), ft(s.rise[1]), ft(s.rise[2]), ft(s.decay));
    }
    let window_end = bins.t0 + bins.dt * bins.count as f64;
    for (p, h) in points.iter().zip(&profiles) {
        let integral: f64 = h.iter().sum::<f64>() * bins.dt;
        let s = summaries.iter().zip(&points).find(|(_, q)| q.name == p.name).map(|x| x.0.steady).unwrap_or(0.0);
        if s > 0.0 && (integral / s) < 0.95 {
            eprintln!("probe: note: {}: the window (to {}) holds {:.0} % of the steady value; extend --times for rise times", p.name, fmt_time(window_end), 100.0 * integral / s);
        }
    }
    eprintln!("wrote {} and {}", a.output.display(), summary_path.display());
    if let Some(plot) = &a.plot {
        let series: Vec<Series> = points
            .iter()
            .zip(&profiles)
            .map(|(p, h)| Series { name: p.name.clone(), x: (0..bins.count).map(|b| bins.centre(b) * 1e9).collect(), y: h.clone() })
            .collect();
        line_plot(plot, &series, "irradiance time profiles", "time (ns)", "irradiance time density (W/m²/s)", 900, 560)?;
        eprintln!("wrote {}", plot.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_an_exponential_decay() {
        // h(t) = (E/τ) e^{-(t-1)/τ} for t ≥ 1 ns, τ = 2 ns, E = 3 W/m².
        let bins = TimeBins::new(0.0, 40e-9, 4000).unwrap();
        let (tau, e) = (2e-9, 3.0);
        let h: Vec<f64> = (0..bins.count)
            .map(|i| {
                let t = bins.centre(i);
                if t >= 1e-9 { e / tau * (-(t - 1e-9) / tau).exp() } else { 0.0 }
            })
            .collect();
        let s = summarise(&h, &bins, e);
        assert!((s.arrival - 1e-9).abs() < 2e-11, "{}", s.arrival);
        assert!((s.peak - 1e-9).abs() < 2e-11);
        // Step response 1 − e^{-(t-1)/τ}: 50 % at 1 + τ ln 2, 90 % at 1 + τ ln 10.
        assert!((s.rise[0] - (1e-9 + tau * 2f64.ln())).abs() < 3e-11, "{}", s.rise[0]);
        assert!((s.rise[1] - (1e-9 + tau * 10f64.ln())).abs() < 3e-11, "{}", s.rise[1]);
        assert!((s.decay - tau).abs() < 0.01 * tau, "{}", s.decay);
        let flat = summarise(&vec![0.0; 10], &TimeBins::new(0.0, 1.0, 10).unwrap(), 0.0);
        assert!(flat.peak.is_nan() && flat.decay.is_nan());
    }

    #[test]
    fn point_file_errors_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pts.txt");
        std::fs::write(&p, "# points\n1 2 3 0 0 1 floor\n1 2 3 0 0\n").unwrap();
        let e = read_points(&p).unwrap_err().to_string();
        assert!(e.contains("pts.txt:3:") && e.contains("found 5"), "{e}");
        std::fs::write(&p, "1 2 3 0 0 1 floor\n4 5 6 0 1 0\n").unwrap();
        let pts = read_points(&p).unwrap();
        assert_eq!((pts[0].name.as_str(), pts[1].name.as_str()), ("floor", "p2"));
        std::fs::write(&p, "1 2 3 0 0 0\n").unwrap();
        assert!(read_points(&p).unwrap_err().to_string().contains("normal is zero"));
    }
}
