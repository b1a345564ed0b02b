//! Time profiles of irradiance at chosen points, with their summary: the
//! steady irradiance (W/m²), the first arrival (first bin reaching 5 % of
//! the peak), the peak time, the times at which the step response (the
//! running integral of the profile) reaches 50, 90 and 99 % of the steady
//! value, and the decay time constant of the tail (log-linear fit from the
//! 90 % rise time to where the profile falls below 1e-3 of its peak).
//!
//! With the scene, direct light comes from shadow rays to its sources
//! (256 strata each, every stratum spread over its arrival times), as in
//! frames and cubes, so arrivals are those of the point itself rather than
//! of its photon neighbourhood; `--direct photons`, `--bounces` or no scene
//! use the direct photons. With `--gather M` the indirect part is gathered
//! (see [`crate::render::gather`]), each gathered photon binned once.

use super::config::EstimateConfig;
use super::renderer::{Renderer, POINT_SHADOW_SAMPLES};
use crate::base::sampling::Rng;
use crate::base::TimeBins;
use crate::map::estimate::{BinnedQuery, Estimator, Quantity};
use crate::map::kdtree::Neighbours;
use crate::output::tonemap::luminance;
use crate::render::frame::{FrameSettings, Site};
use anyhow::Context;
use glam::Vec3;
use std::path::Path;

/// A point to probe: position and the normal of the side light is measured on.
#[derive(Clone, Debug)]
pub struct ProbePoint {
    pub p: Vec3,
    pub n: Vec3,
    pub name: String,
}

/// Reads a point file: lines `x y z nx ny nz [name]`, `#` comments.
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

/// How to probe: the bins and the estimator (resolved as `steady`: one 3D
/// gather per point, shared by all bins).
#[derive(Clone, Debug)]
pub struct ProbeConfig {
    pub bins: TimeBins,
    pub estimate: EstimateConfig,
    /// The random stream of the k-th point is `first_point + k`, so a shard
    /// of a point file (`probe --shard`) gives its points' values of the whole file.
    pub first_point: u64,
}

impl ProbeConfig {
    /// `bins` with the defaults (N = 500, time blur 0.05).
    pub fn new(bins: TimeBins) -> ProbeConfig {
        ProbeConfig { bins, estimate: EstimateConfig { n: 500, ..EstimateConfig::default() }, first_point: 0 }
    }
}

/// One point's profile: the time density of irradiance per bin (W/m²/s,
/// Radiance's luminance weighting of R, G, B) and its summary.
#[derive(Clone, Debug)]
pub struct Profile {
    pub density: Vec<f64>,
    pub summary: ProfileSummary,
}

/// The summary figures of one profile (times in s, NaN where not reached).
#[derive(Debug, Clone, Copy)]
pub struct ProfileSummary {
    /// Steady irradiance, W/m².
    pub steady: f64,
    pub arrival: f64,
    pub peak: f64,
    pub rise: [f64; 3],
    pub decay: f64,
}

impl Renderer {
    /// The time profile at each point.
    pub fn probe(&self, points: &[ProbePoint], cfg: &ProbeConfig) -> anyhow::Result<Vec<Profile>> {
        let map = self.map();
        let bins = cfg.bins;
        let est_cfg = cfg.estimate.as_steady();
        let mut nb = Neighbours::with_capacity(est_cfg.n);
        let mut out = Vec::with_capacity(points.len());
        let mut acc = vec![[0.0f32; 3]; bins.count];
        let mut push = |acc: &[[f32; 3]], e: [f32; 3]| {
            let density: Vec<f64> = acc.iter().map(|v| luminance(*v) as f64).collect();
            let summary = summarise(&density, &bins, luminance(e) as f64);
            out.push(Profile { density, summary });
        };
        if self.world().is_some() {
            // Shadow rays and the gather as the configuration resolves them.
            let (ctx, r) = self.context(&est_cfg, None, POINT_SHADOW_SAMPLES)?;
            let settings = FrameSettings { quantity: Quantity::Steady, blur: r.blur, ..Default::default() };
            for (k, pt) in points.iter().enumerate() {
                // Its own stream and no search hints from the previous point:
                // a point's profile does not depend on the others (probe --shard).
                let mut rng = Rng::new(est_cfg.seed, cfg.first_point + k as u64);
                nb.forget();
                acc.iter_mut().for_each(|v| *v = [0.0; 3]);
                ctx.binned_irradiance(Site { p: pt.p, n: pt.n }, &bins, r.blur, &mut nb, &mut rng, &mut acc);
                let e = ctx.irradiance(&settings, pt.p, pt.n, &mut nb, &mut rng);
                push(&acc, e);
            }
        } else {
            let r = self.resolve(&est_cfg, None)?;
            let est = Estimator::new(&map.tree, r.settings.clone(), r.filter.clone());
            for pt in points {
                nb.forget();
                acc.iter_mut().for_each(|v| *v = [0.0; 3]);
                let q = BinnedQuery { x: pt.p, n: pt.n, delay: 0.0, earliest: 0.0, bins: &bins, blur: r.blur, weight: [1.0; 3] };
                est.binned(&q, &mut nb, &mut acc);
                let e = est.irradiance(Quantity::Steady, pt.p, pt.n, 0.0, &mut nb);
                push(&acc, e);
            }
        }
        Ok(out)
    }
}

/// The summary of profile `h` over `bins` whose steady value is `steady`.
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
        if slope < 0.0 {
            -1.0 / slope
        } else {
            nan
        }
    } else {
        nan
    };
    ProfileSummary { steady, arrival, peak: bins.centre(imax), rise, decay }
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
                if t >= 1e-9 {
                    e / tau * (-(t - 1e-9) / tau).exp()
                } else {
                    0.0
                }
            })
            .collect();
        let s = summarise(&h, &bins, e);
        assert!((s.arrival - 1e-9).abs() < 2e-11, "{}", s.arrival);
        assert!((s.peak - 1e-9).abs() < 2e-11);
        // Step response 1 − e^{-(t-1)/τ}: 50 % at 1 + τ ln 2, 90 % at 1 + τ ln 10.
        assert!((s.rise[0] - (1e-9 + tau * 2f64.ln())).abs() < 3e-11, "{}", s.rise[0]);
        assert!((s.rise[1] - (1e-9 + tau * 10f64.ln())).abs() < 3e-11, "{}", s.rise[1]);
        assert!((s.decay - tau).abs() < 0.01 * tau, "{}", s.decay);
        let flat = summarise(&[0.0; 10], &TimeBins::new(0.0, 1.0, 10).unwrap(), 0.0);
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
