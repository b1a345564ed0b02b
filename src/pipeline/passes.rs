//! Progressive passes: one map per pass (`mkpmap --pass i`), each estimated
//! with a bandwidth shrunk by the progressive rule, and the passes averaged
//! (Knaus and Zwicker's probabilistic progressive photon mapping; in time
//! as Jarabo et al. 2014).
//!
//! Pass i (0-based, from the map's header) takes N_i = N·(i+1)^(α−1)
//! photons per estimate, at least [`MIN_PHOTONS`]. On a surface N ∝ r², so
//! this is the rule r_i² = r_1²·(i+1)^(α−1) for the search radius; the time
//! windows of single-time estimates follow the neighbourhood and shrink
//! with it, and the time blur of indirect photons (`--time-blur`, a 1D
//! kernel whose width is its measure) shrinks by the same (i+1)^(α−1),
//! so that it leaves no fixed smoothing in cubes and probes. α ([`EstimateConfig::alpha`], `--alpha`) = 4/7 by default
//! (Jarabo's value for space and time). Bias
//! falls with the bandwidth while the average over passes keeps the noise
//! falling: the error has no fixed floor.
//!
//! Each pass also seeds its eye and shadow rays with its index, so direct
//! light averages over passes too. Pass 0 alone is exactly the plain
//! estimate, and the average is summed in pass order, so the result does
//! not depend on the order the maps are given in.
//!
//! Passes not given as maps (`--passes P`, `--pass-of K/P`) are traced in
//! memory in turn with the settings of the map given ([`Passes::select`]),
//! each dropped once its pass is estimated: the same bytes as the list of
//! all P maps from `mkpmap --pass i`.

use super::config::EstimateConfig;
use super::probe::{summarise, ProbeConfig, ProbePoint, Profile};
use super::renderer::{CubeConfig, CubeResult, Frame, FrameConfig, PointKind, PointTracer, Renderer};
use super::world::World;
use crate::map::build::MapSettings;
use crate::map::file::{PhotonMap, TpmHeader};
use crate::scene::Scene;
use crate::scene::Rgb;
use anyhow::Context;
use glam::Vec3;
use std::sync::Arc;

/// Jarabo et al.'s α for space and time.
pub const DEFAULT_ALPHA: f64 = 4.0 / 7.0;

/// Fewest photons an estimate of a late pass takes (unless N is smaller).
pub const MIN_PHOTONS: usize = 8;

/// The progressive rule's factor for each kernel's measure in pass `pass`
/// (0-based): (pass + 1)^(α−1).
pub fn shrink(pass: u64, alpha: f64) -> f64 {
    ((pass + 1) as f64).powf(alpha - 1.0)
}

/// Photons per estimate in pass `pass` (0-based) for a first-pass N.
pub fn photons_for_pass(n: usize, pass: u64, alpha: f64) -> usize {
    let shrunk = (n as f64 * shrink(pass, alpha)).round() as usize;
    shrunk.max(MIN_PHOTONS.min(n))
}

/// The passes to average, in pass order: each with its renderer when its
/// map was given, or traced in memory when it is needed and dropped after
/// (`--passes P`, `--pass-of K/P`).
pub struct Passes {
    passes: Vec<(u64, Option<Renderer>)>,
    /// The lowest pass given as a map (its header, scene and sources).
    first: Renderer,
    world: Option<Arc<World>>,
    /// The settings the passes not given are traced with (`trace.pass` set per pass).
    tracing: Option<MapSettings>,
}

/// An α for [`EstimateConfig::alpha`] from text, in (0, 1].
pub fn parse_alpha(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(a) if a > 0.0 && a <= 1.0 => Ok(a),
        _ => Err(format!("the progressive alpha must be a number in (0, 1] (4/7 = 0.5714 by default), found '{s}'")),
    }
}

/// Pass `index` of an average over passes `0..of` (`--pass-of K/P`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassOf {
    pub index: u64,
    pub of: u64,
}

impl std::str::FromStr for PassOf {
    type Err = String;

    /// `K/P` with 0 ≤ K < P.
    fn from_str(s: &str) -> Result<PassOf, String> {
        let bad = || format!("a pass is K/P with 0 <= K < P (pass K of the mean of passes 0..P-1, e.g. 3/16), found '{s}'");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, of): (u64, u64) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if of == 0 || index >= of {
            return Err(bad());
        }
        Ok(PassOf { index, of })
    }
}

/// Why `header`'s photons do not suit `scene`'s shadow rays, if they do
/// not: a map traced before refractions counted as bounces holds the light
/// that dielectrics, interfaces and prisms bend as direct light, which the
/// estimates drop where shadow rays take the direct light.
pub fn stale_map(scene: &Scene, name: &str, header: &TpmHeader) -> Option<String> {
    (scene.bends_light() && !header.refraction_bounces).then(|| {
        format!(
            "{name}: traced before refractions counted as bounces, but the scene has dielectric, interface \
             or prism materials: the light they bend would be dropped as direct light; rebuild the map with mkpmap"
        )
    })
}

/// Whether two maps are passes of one map (scene sources, photon count, seed, speed of light).
pub fn same_map(a: &TpmHeader, b: &TpmHeader) -> bool {
    a.c == b.c && a.emitted == b.emitted && a.seed == b.seed && a.sources == b.sources && a.total_power == b.total_power
}

impl Passes {
    /// The passes of `maps` (any order; one map is a plain render). Refuses
    /// maps of different scenes, photon counts or speeds of light, and a
    /// pass given twice.
    /// Without a world (`None`), estimates come from the photons alone.
    pub fn new(world: Option<Arc<World>>, maps: Vec<(String, Arc<PhotonMap>)>) -> anyhow::Result<Passes> {
        let wanted: Vec<u64> = maps.iter().map(|m| m.1.header.pass).collect();
        Passes::select(world, maps, &wanted, None)
    }

    /// Passes `wanted` (any order): those among `maps` from their maps,
    /// the others traced in turn with `tracing` (pass index set per pass),
    /// each map in memory only while its pass is estimated. A given map of
    /// a pass not wanted only stands for the map the passes belong to.
    pub fn select(world: Option<Arc<World>>, maps: Vec<(String, Arc<PhotonMap>)>, wanted: &[u64], tracing: Option<MapSettings>) -> anyhow::Result<Passes> {
        anyhow::ensure!(!maps.is_empty(), "no photon map given");
        let (name0, h0) = (&maps[0].0, &maps[0].1.header);
        for (name, m) in &maps[1..] {
            anyhow::ensure!(same_map(&m.header, h0), "{name}: not a pass of the same map as {name0} (scene, photon count, seed or speed of light differ)");
        }
        if let Some(w) = &world {
            for w in maps.iter().filter_map(|(name, m)| stale_map(&w.scene, name, &m.header)) {
                eprintln!("slowlight: warning: {w}");
            }
        }
        let mut given: Vec<(u64, String, Arc<PhotonMap>)> = maps.into_iter().map(|(n, m)| (m.header.pass, n, m)).collect();
        given.sort_by_key(|p| p.0);
        for w in given.windows(2) {
            anyhow::ensure!(w[0].0 != w[1].0, "{} and {} are both pass {}", w[0].1, w[1].1, w[0].0);
        }
        let renderer = |m: Arc<PhotonMap>| match &world {
            Some(w) => Renderer::new(w.clone(), m),
            None => Renderer::map_only(m),
        };
        let first = renderer(given[0].2.clone());
        let mut wanted = wanted.to_vec();
        wanted.sort_unstable();
        wanted.dedup();
        let mut passes = Vec::with_capacity(wanted.len());
        for i in wanted {
            let r = given.iter().find(|g| g.0 == i).map(|g| renderer(g.2.clone()));
            if r.is_none() {
                anyhow::ensure!(tracing.is_some(), "pass {i}: no map of it given");
                anyhow::ensure!(world.is_some(), "pass {i}: tracing its photons needs the scene");
            }
            passes.push((i, r));
        }
        anyhow::ensure!(!passes.is_empty(), "no passes to estimate");
        Ok(Passes { passes, first, world, tracing })
    }

    /// The passes of one map: a plain renderer.
    pub fn single(renderer: Renderer) -> Passes {
        let pass = renderer.map().header.pass;
        Passes { passes: vec![(pass, Some(renderer.clone()))], first: renderer, world: None, tracing: None }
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

    /// Whether some pass is traced rather than given as a map.
    pub fn traces(&self) -> bool {
        self.passes.iter().any(|p| p.1.is_none())
    }

    /// The lowest given pass's renderer (for the map's header, the scene …).
    pub fn first(&self) -> &Renderer {
        &self.first
    }

    /// `est` for pass `pass`: the shrunk N and time blur, and the pass's seed.
    pub fn config(&self, est: &EstimateConfig, pass: u64) -> EstimateConfig {
        pass_config(est, pass)
    }

    /// What the passes are, for output headers: `8 passes 0..7, alpha 0.5714, N 500 to 208`.
    pub fn describe(&self, est: &EstimateConfig) -> String {
        describe_passes(est, self.passes[0].0, self.passes[self.passes.len() - 1].0, self.len())
    }

    /// Calls `f` with each pass's renderer in pass order, tracing the
    /// passes not given (one map in memory at a time), with a heading per
    /// pass when there are several.
    fn each(&self, mut f: impl FnMut(u64, &Renderer) -> anyhow::Result<()>) -> anyhow::Result<()> {
        let total = self.passes.len();
        for (k, (pass, r)) in self.passes.iter().enumerate() {
            match r {
                Some(r) => {
                    if total > 1 {
                        eprintln!("pass {pass} ({} of {total}): from its map", k + 1);
                    }
                    f(*pass, r)?;
                }
                None => {
                    let r = self.trace(*pass, k, total)?;
                    f(*pass, &r)?;
                }
            }
        }
        Ok(())
    }

    /// Pass `pass`'s map traced in memory, as `mkpmap --pass` would write it.
    fn trace(&self, pass: u64, k: usize, total: usize) -> anyhow::Result<Renderer> {
        let (Some(world), Some(tracing)) = (&self.world, &self.tracing) else { anyhow::bail!("pass {pass}: no map of it given") };
        let mut settings = tracing.clone();
        settings.trace.pass = pass;
        eprintln!("pass {pass} ({} of {total}): tracing {} photons", k + 1, settings.trace.target_stored);
        let map = PhotonMap::build(world, &settings).with_context(|| format!("pass {pass}"))?;
        anyhow::ensure!(
            same_map(&map.header, &self.first.map().header),
            "pass {pass}: traced with the map's recorded settings, it is not a pass of the same map (its scene's sources or photon count differ)"
        );
        Ok(Renderer::new(world.clone(), Arc::new(map)))
    }

    /// The frame averaged over the passes.
    pub fn frame(&self, cfg: &FrameConfig) -> anyhow::Result<Frame> {
        let mut first: Option<Frame> = None;
        let mut sum: Vec<[f64; 3]> = Vec::new();
        self.each(|pass, r| {
            let f = r.frame(&FrameConfig { estimate: self.config(&cfg.estimate, pass), ..cfg.clone() })?;
            add(&mut sum, &f.pixels);
            first.get_or_insert(f);
            Ok(())
        })?;
        let mut frame = first.ok_or_else(|| anyhow::anyhow!("no passes"))?;
        frame.pixels = mean(&sum, self.len());
        self.damage()?;
        Ok(frame)
    }

    /// The cube averaged over the passes (the exposure is the first pass's).
    pub fn cube(&self, cfg: &CubeConfig) -> anyhow::Result<CubeResult> {
        let mut first: Option<CubeResult> = None;
        let mut sum: Vec<f64> = Vec::new();
        let one = self.len() == 1;
        self.each(|pass, r| {
            let c = r.cube(&CubeConfig { estimate: self.config(&cfg.estimate, pass), ..cfg.clone() })?;
            // One pass is its own average: no f64 copy of the whole cube.
            if !one {
                sum.resize(c.cube.data.len(), 0.0);
                sum.iter_mut().zip(&c.cube.data).for_each(|(s, &v)| *s += v as f64);
            }
            first.get_or_insert(c);
            Ok(())
        })?;
        let mut result = first.ok_or_else(|| anyhow::anyhow!("no passes"))?;
        if !one {
            let k = self.len() as f64;
            result.cube.data.iter_mut().zip(&sum).for_each(|(v, &s)| *v = (s / k) as f32);
        }
        self.damage()?;
        Ok(result)
    }

    /// The passes' sums of the time profiles at points (density per bin,
    /// steady value), in pass order, before they are divided by the number of passes.
    pub fn probe_sums(&self, points: &[ProbePoint], cfg: &ProbeConfig) -> anyhow::Result<Vec<(Vec<f64>, f64)>> {
        let mut sums: Vec<(Vec<f64>, f64)> = Vec::new();
        self.each(|pass, r| {
            let profiles = r.probe(points, &ProbeConfig { estimate: self.config(&cfg.estimate, pass), ..cfg.clone() })?;
            sums.resize(profiles.len(), (vec![0.0; cfg.bins.count], 0.0));
            for ((d, e), p) in sums.iter_mut().zip(&profiles) {
                d.iter_mut().zip(&p.density).for_each(|(s, v)| *s += v);
                *e += p.summary.steady;
            }
            Ok(())
        })?;
        self.damage()?;
        Ok(sums)
    }

    /// Time profiles at points averaged over the passes, then summarised.
    pub fn probe(&self, points: &[ProbePoint], cfg: &ProbeConfig) -> anyhow::Result<Vec<Profile>> {
        let sums = self.probe_sums(points, cfg)?;
        Ok(mean_profiles(sums, self.len(), cfg))
    }

    /// Values at points, one after the other, averaged over the passes
    /// (rtrace reading its input as it comes); every map must be given.
    pub fn points(&self, cfg: &EstimateConfig, time: Option<f64>, kind: PointKind) -> anyhow::Result<PassTracer<'_>> {
        let tracers = self
            .passes
            .iter()
            .map(|(pass, r)| match r {
                Some(r) => r.points(&self.config(cfg, *pass), time, kind),
                None => anyhow::bail!("pass {pass}: traced passes give values at a list of points (Passes::values), not one by one"),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(PassTracer { tracers })
    }

    /// The lowest given pass's tracer alone, for what a header states (quantity, unit, gather).
    pub fn first_tracer(&self, cfg: &EstimateConfig, time: Option<f64>, kind: PointKind) -> anyhow::Result<PointTracer<'_>> {
        self.first.points(&self.config(cfg, self.first.map().header.pass), time, kind)
    }

    /// Values at each (point, direction) averaged over the passes, pass by
    /// pass: the same numbers as [`Passes::points`] one at a time, since
    /// each input has its own random stream (input i is input `first` + i
    /// of the whole list).
    pub fn values(&self, inputs: &[(Vec3, Vec3)], first: u64, cfg: &EstimateConfig, time: Option<f64>, kind: PointKind) -> anyhow::Result<Vec<Rgb>> {
        let mut sum = vec![[0.0f64; 3]; inputs.len()];
        let indexed: Vec<(u64, Vec3, Vec3)> = inputs.iter().enumerate().map(|(i, &(p, d))| (first + i as u64, p, d)).collect();
        self.each(|pass, r| {
            let t = r.points(&self.config(cfg, pass), time, kind)?;
            for (s, v) in sum.iter_mut().zip(t.values(&indexed)) {
                (0..3).for_each(|c| s[c] += v[c] as f64);
            }
            Ok(())
        })?;
        self.damage()?;
        Ok(mean(&sum, self.len()))
    }

    /// Irradiance at each (point, normal), averaged over the passes.
    pub fn irradiance(&self, points: &[(Vec3, Vec3)], cfg: &EstimateConfig, time: Option<f64>) -> anyhow::Result<Vec<Rgb>> {
        self.values(points, 0, cfg, time, PointKind::Irradiance)
    }

    /// The first damaged block any query met in a map opened in place
    /// (checked before a result is returned: never a silent wrong picture).
    pub fn damage(&self) -> anyhow::Result<()> {
        for r in self.passes.iter().filter_map(|p| p.1.as_ref()) {
            r.map().damage()?;
        }
        Ok(())
    }
}

/// `est` for pass `pass` (see [`Passes::config`]); pass 0 is `est` itself.
pub fn pass_config(est: &EstimateConfig, pass: u64) -> EstimateConfig {
    EstimateConfig {
        n: photons_for_pass(est.n, pass, est.alpha),
        time_blur: est.time_blur * shrink(pass, est.alpha),
        seed: est.seed.wrapping_add(pass),
        ..est.clone()
    }
}

/// What passes `lo..hi`, `count` of them, are, for output headers.
pub fn describe_passes(est: &EstimateConfig, lo: u64, hi: u64, count: usize) -> String {
    format!(
        "{count} pass{} {lo}..{hi}, alpha {:.4}, N {} to {} per estimate",
        if count == 1 { "" } else { "es" },
        est.alpha,
        photons_for_pass(est.n, lo, est.alpha),
        photons_for_pass(est.n, hi, est.alpha)
    )
}

/// Profiles from the sums of `passes` passes ([`Passes::probe_sums`]).
pub fn mean_profiles(sums: Vec<(Vec<f64>, f64)>, passes: usize, cfg: &ProbeConfig) -> Vec<Profile> {
    let k = passes as f64;
    sums.into_iter()
        .map(|(d, e)| {
            let density: Vec<f64> = d.iter().map(|v| v / k).collect();
            let summary = summarise(&density, &cfg.bins, e / k);
            Profile { density, summary }
        })
        .collect()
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

    /// The mean over the passes of the values of `inputs` (index, point,
    /// direction; see [`PointTracer::value`]), on all worker threads.
    pub fn values(&self, inputs: &[(u64, Vec3, Vec3)]) -> Vec<Rgb> {
        let mut sum = vec![[0.0f64; 3]; inputs.len()];
        for t in &self.tracers {
            for (s, v) in sum.iter_mut().zip(t.values(inputs)) {
                (0..3).for_each(|c| s[c] += v[c] as f64);
            }
        }
        mean(&sum, self.tracers.len())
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

    #[test]
    fn the_time_blur_shrinks_with_the_passes() {
        // A fixed blur would be a bias floor that no number of passes removes.
        let est = EstimateConfig { n: 500, time_blur: 0.05, ..EstimateConfig::default() };
        assert_eq!(pass_config(&est, 0), est);
        let late = pass_config(&est, 63);
        assert!((late.time_blur - 0.05 * 64f64.powf(-3.0 / 7.0)).abs() < 1e-12, "{}", late.time_blur);
        assert_eq!((late.n, late.seed), (photons_for_pass(500, 63, DEFAULT_ALPHA), est.seed + 63));
        let none = EstimateConfig { time_blur: 0.0, ..est.clone() };
        assert_eq!(pass_config(&none, 9).time_blur, 0.0);
    }

    /// Maps of scenes with refracting materials record the bounce rule;
    /// a map without it is named in a warning, other scenes' maps are not.
    #[test]
    fn maps_of_refracting_scenes_record_the_bounce_rule() {
        use crate::geometry::Backend;
        use crate::scene::parser::{parse_str, LoadOptions};
        let base = "void light lamp 0 0 3 100 100 100\nlamp sphere bulb 0 0 4 0 0 2 0.2\n\
                    void plastic grey 0 0 5 .5 .5 .5 0 0\ngrey polygon floor 0 0 12 -2 -2 0 2 -2 0 2 2 0 -2 2 0\n";
        let glass = format!("{base}void dielectric crown 0 0 5 1 1 1 1.5 0\ncrown sphere ball 0 0 4 0 0 1 0.3\n");
        for (text, bends) in [(base.to_string(), false), (glass, true)] {
            let scene = parse_str(&text, "t.rad", &LoadOptions::default()).unwrap();
            assert_eq!(scene.bends_light(), bends);
            let world = World::new(scene, Backend::Bvh).unwrap();
            let map = PhotonMap::build(&world, &MapSettings::new(2000, 299_792_458.0)).unwrap();
            assert_eq!(map.header.refraction_bounces, bends);
            let json = serde_json::to_string(&map.header).unwrap();
            assert_eq!(json.contains("refraction_bounces"), bends, "{json}");
            assert!(stale_map(&world.scene, "m.tpm", &map.header).is_none());
            let old = TpmHeader { refraction_bounces: false, ..map.header.clone() };
            let warning = stale_map(&world.scene, "m.tpm", &old);
            assert_eq!(warning.is_some(), bends);
            if let Some(w) = warning {
                assert!(w.starts_with("m.tpm: ") && w.contains("rebuild the map"), "{w}");
            }
        }
    }
}
