//! Progressive passes: one map per pass (`mkpmap --pass i`), each estimated
//! with a bandwidth shrunk by the progressive rule, and the passes averaged
//! (Knaus and Zwicker's probabilistic progressive photon mapping; in time
//! as Jarabo et al. 2014).
//!
//! Pass i (0-based, from the map's header) takes N_i = N·(i+1)^(α−1)
//! photons per estimate, at least [`MIN_PHOTONS`]. On a surface N ∝ r², so
//! this is the rule r_i² = r_1²·(i+1)^(α−1) for the search radius; the time
//! windows of single-time estimates follow the neighbourhood and shrink
//! with it. α ([`EstimateConfig::alpha`], `--alpha`) = 4/7 by default
//! (Jarabo's value for space and time). Bias
//! falls with the bandwidth while the average over passes keeps the noise
//! falling: the error has no fixed floor.
//!
//! Each pass also seeds its eye and shadow rays with its index, so direct
//! light averages over passes too. Pass 0 alone is exactly the plain
//! estimate, and the average is summed in pass order, so the result does
//! not depend on the order the maps are given in.

use super::config::EstimateConfig;
use super::probe::{summarise, ProbeConfig, ProbePoint, Profile};
use super::renderer::{CubeConfig, CubeResult, Frame, FrameConfig, PointKind, PointTracer, Renderer};
use super::world::World;
use crate::map::file::PhotonMap;
use crate::scene::Rgb;
use glam::Vec3;
use std::sync::Arc;

/// Jarabo et al.'s α for space and time.
pub const DEFAULT_ALPHA: f64 = 4.0 / 7.0;

/// Fewest photons an estimate of a late pass takes (unless N is smaller).
pub const MIN_PHOTONS: usize = 8;

/// Photons per estimate in pass `pass` (0-based) for a first-pass N.
pub fn photons_for_pass(n: usize, pass: u64, alpha: f64) -> usize {
    let shrunk = (n as f64 * ((pass + 1) as f64).powf(alpha - 1.0)).round() as usize;
    shrunk.max(MIN_PHOTONS.min(n))
}

/// One renderer per pass, in pass order.
pub struct Passes {
    passes: Vec<(u64, Renderer)>,
}

/// An α for [`EstimateConfig::alpha`] from text, in (0, 1].
pub fn parse_alpha(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(a) if a > 0.0 && a <= 1.0 => Ok(a),
        _ => Err(format!("the progressive alpha must be a number in (0, 1] (4/7 = 0.5714 by default), found '{s}'")),
    }
}

impl Passes {
    /// The passes of `maps` (any order; one map is a plain render). Refuses
    /// maps of different scenes, photon counts or speeds of light, and a
    /// pass given twice.
    /// Without a world (`None`), estimates come from the photons alone.
    pub fn new(world: Option<Arc<World>>, maps: Vec<(String, Arc<PhotonMap>)>) -> anyhow::Result<Passes> {
        anyhow::ensure!(!maps.is_empty(), "no photon map given");
        let (name0, h0) = (&maps[0].0, &maps[0].1.header);
        for (name, m) in &maps[1..] {
            let h = &m.header;
            let same = h.c == h0.c && h.emitted == h0.emitted && h.seed == h0.seed && h.sources == h0.sources && h.total_power == h0.total_power;
            anyhow::ensure!(same, "{name}: not a pass of the same map as {name0} (scene, photon count, seed or speed of light differ)");
        }
        let mut passes: Vec<(u64, String, Arc<PhotonMap>)> = maps.into_iter().map(|(n, m)| (m.header.pass, n, m)).collect();
        passes.sort_by_key(|p| p.0);
        for w in passes.windows(2) {
            anyhow::ensure!(w[0].0 != w[1].0, "{} and {} are both pass {}", w[0].1, w[1].1, w[0].0);
        }
        let renderer = |m| match &world {
            Some(w) => Renderer::new(w.clone(), m),
            None => Renderer::map_only(m),
        };
        let passes = passes.into_iter().map(|(i, _, m)| (i, renderer(m))).collect();
        Ok(Passes { passes })
    }

    /// The passes of one map: a plain renderer.
    pub fn single(renderer: Renderer) -> Passes {
        let pass = renderer.map().header.pass;
        Passes { passes: vec![(pass, renderer)] }
    }

    pub fn len(&self) -> usize {
        self.passes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.passes.is_empty()
    }

    /// One map of pass 0: the plain estimate, with nothing to state.
    pub fn is_plain(&self) -> bool {
        self.passes.len() == 1 && self.passes[0].0 == 0
    }

    /// The first pass's renderer (for the map's header, the scene …).
    pub fn first(&self) -> &Renderer {
        &self.passes[0].1
    }

    /// `est` for pass `pass`: the shrunk N and the pass's seed.
    pub fn config(&self, est: &EstimateConfig, pass: u64) -> EstimateConfig {
        EstimateConfig { n: photons_for_pass(est.n, pass, est.alpha), seed: est.seed.wrapping_add(pass), ..est.clone() }
    }

    /// What the passes are, for output headers: `8 passes 0..7, alpha 0.5714, N 500 to 208`.
    pub fn describe(&self, est: &EstimateConfig) -> String {
        let (lo, hi) = (self.passes[0].0, self.passes[self.passes.len() - 1].0);
        format!(
            "{} pass{} {lo}..{hi}, alpha {:.4}, N {} to {} per estimate",
            self.len(),
            if self.len() == 1 { "" } else { "es" },
            est.alpha,
            photons_for_pass(est.n, lo, est.alpha),
            photons_for_pass(est.n, hi, est.alpha)
        )
    }

    /// The frame averaged over the passes.
    pub fn frame(&self, cfg: &FrameConfig) -> anyhow::Result<Frame> {
        let mut first: Option<Frame> = None;
        let mut sum: Vec<[f64; 3]> = Vec::new();
        for (pass, r) in &self.passes {
            let f = r.frame(&FrameConfig { estimate: self.config(&cfg.estimate, *pass), ..cfg.clone() })?;
            add(&mut sum, &f.pixels);
            first.get_or_insert(f);
        }
        let mut frame = first.ok_or_else(|| anyhow::anyhow!("no passes"))?;
        frame.pixels = mean(&sum, self.len());
        self.damage()?;
        Ok(frame)
    }

    /// The cube averaged over the passes (the exposure is the first pass's).
    pub fn cube(&self, cfg: &CubeConfig) -> anyhow::Result<CubeResult> {
        // One pass is its own average: no f64 copy of the whole cube.
        if let [(pass, r)] = &self.passes[..] {
            let c = r.cube(&CubeConfig { estimate: self.config(&cfg.estimate, *pass), ..cfg.clone() })?;
            self.damage()?;
            return Ok(c);
        }
        let mut first: Option<CubeResult> = None;
        let mut sum: Vec<f64> = Vec::new();
        for (pass, r) in &self.passes {
            let c = r.cube(&CubeConfig { estimate: self.config(&cfg.estimate, *pass), ..cfg.clone() })?;
            sum.resize(c.cube.data.len(), 0.0);
            sum.iter_mut().zip(&c.cube.data).for_each(|(s, &v)| *s += v as f64);
            first.get_or_insert(c);
        }
        let mut result = first.ok_or_else(|| anyhow::anyhow!("no passes"))?;
        let k = self.len() as f64;
        result.cube.data.iter_mut().zip(&sum).for_each(|(v, &s)| *v = (s / k) as f32);
        self.damage()?;
        Ok(result)
    }

    /// Time profiles at points averaged over the passes, then summarised.
    pub fn probe(&self, points: &[ProbePoint], cfg: &ProbeConfig) -> anyhow::Result<Vec<Profile>> {
        let mut sums: Vec<(Vec<f64>, f64)> = Vec::new();
        for (pass, r) in &self.passes {
            let profiles = r.probe(points, &ProbeConfig { estimate: self.config(&cfg.estimate, *pass), ..cfg.clone() })?;
            sums.resize(profiles.len(), (vec![0.0; cfg.bins.count], 0.0));
            for ((d, e), p) in sums.iter_mut().zip(&profiles) {
                d.iter_mut().zip(&p.density).for_each(|(s, v)| *s += v);
                *e += p.summary.steady;
            }
        }
        let k = self.len() as f64;
        self.damage()?;
        Ok(sums
            .into_iter()
            .map(|(d, e)| {
                let density: Vec<f64> = d.iter().map(|v| v / k).collect();
                let summary = summarise(&density, &cfg.bins, e / k);
                Profile { density, summary }
            })
            .collect())
    }

    /// Values at points, one after the other, averaged over the passes (rtrace).
    pub fn points(&self, cfg: &EstimateConfig, time: Option<f64>, kind: PointKind) -> anyhow::Result<PassTracer<'_>> {
        let tracers = self.passes.iter().map(|(pass, r)| r.points(&self.config(cfg, *pass), time, kind)).collect::<anyhow::Result<Vec<_>>>()?;
        Ok(PassTracer { tracers })
    }

    /// Irradiance at each (point, normal), averaged over the passes.
    pub fn irradiance(&self, points: &[(Vec3, Vec3)], cfg: &EstimateConfig, time: Option<f64>) -> anyhow::Result<Vec<Rgb>> {
        let mut t = self.points(cfg, time, PointKind::Irradiance)?;
        let values = points.iter().map(|&(p, n)| t.value(p, n)).collect();
        self.damage()?;
        Ok(values)
    }

    /// The first damaged block any query met in a map opened in place
    /// (checked before a result is returned: never a silent wrong picture).
    pub fn damage(&self) -> anyhow::Result<()> {
        for (_, r) in &self.passes {
            r.map().damage()?;
        }
        Ok(())
    }
}

/// One [`PointTracer`] per pass.
pub struct PassTracer<'a> {
    tracers: Vec<PointTracer<'a>>,
}

impl PassTracer<'_> {
    pub fn unit(&self) -> &'static str {
        self.tracers[0].unit()
    }

    /// The first pass's tracer (its resolved estimator).
    pub fn first(&self) -> &PointTracer<'_> {
        &self.tracers[0]
    }

    /// The mean over the passes of the value at `p` (see [`PointTracer::value`]).
    pub fn value(&mut self, p: Vec3, d: Vec3) -> Rgb {
        let mut s = [0.0f64; 3];
        for t in &mut self.tracers {
            let v = t.value(p, d);
            (0..3).for_each(|c| s[c] += v[c] as f64);
        }
        let k = self.tracers.len() as f64;
        s.map(|v| (v / k) as f32)
    }
}

fn add(sum: &mut Vec<[f64; 3]>, pixels: &[Rgb]) {
    sum.resize(pixels.len(), [0.0; 3]);
    for (s, p) in sum.iter_mut().zip(pixels) {
        (0..3).for_each(|c| s[c] += p[c] as f64);
    }
}

fn mean(sum: &[[f64; 3]], k: usize) -> Vec<Rgb> {
    sum.iter().map(|s| s.map(|v| (v / k as f64) as f32)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bandwidth_follows_the_progressive_rule() {
        assert_eq!(photons_for_pass(500, 0, DEFAULT_ALPHA), 500);
        // r² ∝ N: r_i²/r_1² = i^(α−1); pass 63 is the 64th.
        let n63 = photons_for_pass(500, 63, DEFAULT_ALPHA) as f64;
        assert!((n63 / 500.0 - 64f64.powf(-3.0 / 7.0)).abs() < 0.002, "{n63}");
        assert_eq!(photons_for_pass(500, 5, 1.0), 500);
        assert_eq!(photons_for_pass(50, 1_000_000, DEFAULT_ALPHA), MIN_PHOTONS);
        assert_eq!(photons_for_pass(4, 9, DEFAULT_ALPHA), 4);
    }
}
