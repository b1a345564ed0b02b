//! The estimator configuration every estimate starts from, typed, and its
//! resolution against a map: the automatic time-axis weight and radius
//! bound, the photon filter, and whether direct light comes from shadow
//! rays (local and distant sources) or from the direct photons.
//!
//! | field | meaning | default |
//! |---|---|---|
//! | `n` | photons per estimate (the bandwidth) | 100 |
//! | `quantity` | density (W/m²/s), step, pulse, steady (W/m²) or seed | density with a time, steady without |
//! | `pulse`, `pulse_shape` | pulse length (s) and shape of `pulse` | 100 ps, box |
//! | `kernel` | radial kernel: box (as Radiance) or epanechnikov | box |
//! | `time_scale` | weight of the path-length axis in the 4D metric | from the map |
//! | `max_radius` | bound on the search radius, scene units (Radiance -am; 0 = automatic) | 0 |
//! | `clock` | world (surface at t) or camera (t − eye distance/c) | world |
//! | `sources`, `bounces` | only photons of these sources / bounce counts | all |
//! | `direct` | direct light by shadow rays, by photons, or auto | auto |
//! | `time_blur` | each indirect photon but the caustic ones spread over its arrival ± this × its time of flight (0.4 of that after one bounce, b − 1 times it after b = 2 to 4, 3 times after more) (shrunk with the passes, see `passes`) | 0.05 |
//! | `late_factor` | binned estimates (cubes, probes) take this many times N photons for light of two or more bounces (`--late-bandwidth`; 1: N) | 4 |
//! | `shadow_pilots` | a point's shadow rays start with every other cell of a source; when all of those see it unobstructed, the rest take no ray (faster, and biased where an occluder hides only cells between them) | off |
//! | `gather` | final-gather rays per estimate (Radiance `-ab 1 -ad M`; 0 = none) | automatic, see [`EstimateConfig::gather_rays`] |

use crate::map::estimate::{EstimatorSettings, Kernel, MapStats, PhotonFilter, PulseShape, Quantity};
use crate::map::build::time_origin_distant;
use crate::map::file::PhotonMap;
use crate::photons::emitter::Emitters;
use crate::render::frame::Clock;
use glam::Vec3;

/// What an estimate measures (with `pulse`'s length and shape kept apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum QuantityKind {
    Density,
    Step,
    Pulse,
    Steady,
    Seed,
}

/// Where direct light comes from in `steady` estimates and cubes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum DirectMode {
    /// Shadow rays when every source of the map is a source of the scene.
    #[default]
    Auto,
    /// Shadow rays to every source (local, sun, sky), photons for the indirect part.
    Shadow,
    /// The map's direct photons.
    Photons,
}

#[derive(Clone, Debug, PartialEq)]
pub struct EstimateConfig {
    pub n: usize,
    pub quantity: Option<QuantityKind>,
    pub pulse: Option<f64>,
    pub pulse_shape: PulseShape,
    pub kernel: Kernel,
    pub time_scale: Option<f32>,
    pub max_radius: f32,
    pub clock: Clock,
    pub sources: Vec<String>,
    pub bounces: Option<(u8, u8)>,
    pub direct: DirectMode,
    pub time_blur: f64,
    /// Seed of the eye rays' and shadow rays' random numbers (a progressive
    /// pass adds its index).
    pub seed: u64,
    /// Progressive passes' α in (0, 1]: pass i takes N·(i+1)^(α−1) photons
    /// per estimate (see [`super::passes`]).
    pub alpha: f64,
    /// Final-gather rays per estimate (0 = none; None = automatic).
    pub gather: Option<u32>,
    /// Pilot shadow rays (see the table above and `DirectLight::with_pilots`).
    pub shadow_pilots: bool,
    /// N × this for the light of two or more bounces in binned estimates.
    pub late_factor: u32,
}

impl Default for EstimateConfig {
    fn default() -> Self {
        EstimateConfig {
            n: 100,
            quantity: None,
            pulse: None,
            pulse_shape: PulseShape::Box,
            kernel: Kernel::Box,
            time_scale: None,
            max_radius: 0.0,
            clock: Clock::World,
            sources: Vec::new(),
            bounces: None,
            direct: DirectMode::Auto,
            time_blur: 0.05,
            seed: 0,
            alpha: super::passes::DEFAULT_ALPHA,
            gather: None,
            shadow_pilots: false,
            late_factor: 4,
        }
    }
}

/// The estimator configuration for a map, with the automatic choices made.
#[derive(Clone, Debug)]
pub struct Resolved {
    pub quantity: Quantity,
    pub settings: EstimatorSettings,
    pub filter: PhotonFilter,
    pub clock: Clock,
    /// Relative half-width of indirect photons' time boxes.
    pub blur: f64,
    /// Final-gather rays per estimate (0 = none).
    pub gather: u32,
}

impl Resolved {
    /// The final gather as output headers state it.
    pub fn gather_note(&self) -> String {
        match self.gather {
            0 => "none (the photon estimate at each point; --gather M or -ab 1 -ad M to gather)".to_string(),
            m => format!("{m} rays (-ab 1 -ad {m}; --gather 0 for none)"),
        }
    }
}

impl EstimateConfig {
    /// The same configuration measuring `steady`: cubes and probes gather in
    /// 3D with the steady bandwidth and bin the photons they find.
    pub fn as_steady(&self) -> EstimateConfig {
        EstimateConfig { quantity: Some(QuantityKind::Steady), ..self.clone() }
    }

    /// Resolves the configuration against `map` for an estimate at `time`
    /// (seconds), if any.
    pub fn resolve(&self, map: &PhotonMap, time: Option<f64>) -> anyhow::Result<Resolved> {
        self.resolve_with(map, &map_stats(map), time)
    }

    /// [`resolve`](Self::resolve) with the map's statistics computed once.
    pub fn resolve_with(&self, map: &PhotonMap, stats: &MapStats, time: Option<f64>) -> anyhow::Result<Resolved> {
        let n = self.n;
        anyhow::ensure!(n >= 2, "the bandwidth (number of photons per estimate) must be at least 2, found {n}");
        anyhow::ensure!(n <= 100_000, "the bandwidth must be at most 100000 photons, found {n}");
        let quantity = match (self.quantity, self.pulse) {
            (None | Some(QuantityKind::Pulse), Some(w)) => Quantity::Pulse { width: w, shape: self.pulse_shape },
            (Some(QuantityKind::Pulse), None) => Quantity::Pulse { width: 100e-12, shape: self.pulse_shape },
            (None, None) => {
                if time.is_some() {
                    Quantity::Density
                } else {
                    Quantity::Steady
                }
            }
            (Some(QuantityKind::Density), _) => Quantity::Density,
            (Some(QuantityKind::Step), _) => Quantity::Step,
            (Some(QuantityKind::Steady), _) => Quantity::Steady,
            (Some(QuantityKind::Seed), _) => Quantity::Seed,
        };
        if let Quantity::Pulse { width, .. } = quantity {
            anyhow::ensure!(width > 0.0 && width.is_finite(), "--pulse must be a positive time, found {width}");
        }
        if quantity.needs_time() && time.is_none() {
            anyhow::bail!("--quantity {} needs a time (e.g. --time 5ns, or a time after the bandwidth in -ap)", quantity.name());
        }
        anyhow::ensure!(self.max_radius >= 0.0 && self.max_radius.is_finite(), "-am must be a non-negative radius in scene units");
        anyhow::ensure!(self.late_factor >= 1, "--late-bandwidth must be a whole number of at least 1 (times N), found {}", self.late_factor);
        anyhow::ensure!(self.time_blur >= 0.0 && self.time_blur <= 1.0, "--time-blur must be between 0 and 1, found {}", self.time_blur);
        let h = &map.header;
        let time_scale = match self.time_scale {
            Some(w) => {
                anyhow::ensure!(w > 0.0 && w.is_finite(), "--time-scale must be positive, found {w}");
                w
            }
            None => stats.auto_time_scale(),
        };
        let max_radius =
            if self.max_radius > 0.0 { self.max_radius } else { stats.auto_max_radius(quantity, n) };
        Ok(Resolved {
            quantity,
            settings: EstimatorSettings { n, max_radius, kernel: self.kernel, time_scale, c: h.c, meters_per_unit: h.meters_per_unit, late_factor: self.late_factor },
            filter: PhotonFilter { sources: self.source_mask(map)?, bounces: self.bounces, caustic: false },
            clock: self.clock,
            blur: self.time_blur,
            gather: self.gather_rays(quantity),
        })
    }

    /// Final-gather rays for `quantity`: as given, else none (see
    /// docs/estimators.md, "Final gather", for the measurements behind it).
    /// `seed` never gathers.
    pub fn gather_rays(&self, quantity: Quantity) -> u32 {
        if quantity == Quantity::Seed {
            return 0;
        }
        self.gather.unwrap_or(0)
    }

    /// The sources `sources` names (by name or modifier), indexed like the map's.
    fn source_mask(&self, map: &PhotonMap) -> anyhow::Result<Option<Vec<bool>>> {
        if self.sources.is_empty() {
            return Ok(None);
        }
        let sources = &map.header.sources;
        let mut allowed = vec![false; sources.len()];
        for want in &self.sources {
            let mut found = false;
            for (i, s) in sources.iter().enumerate() {
                if &s.name == want || &s.modifier == want {
                    allowed[i] = true;
                    found = true;
                }
            }
            if !found {
                let names: Vec<&str> = sources.iter().map(|s| s.name.as_str()).collect();
                anyhow::bail!("--source {want}: no such light source in the map (it has: {})", names.join(", "));
            }
        }
        Ok(Some(allowed))
    }

    /// Decides whether an estimate (all but `seed`, the prototype's) takes
    /// direct light from shadow rays. If so, restricts `r`'s photons to
    /// bounce ≥ 1 and returns the sources to sample: that needs every source
    /// of the map to be a local source of the scene (same index, name and
    /// modifier) or a part of one of its distant sources (`NAME` or
    /// `NAME@PORT`, on the same time origin), and a `--source` selection
    /// to take each distant source whole (all its ports) or not at all.
    /// Light refracted or turned on its way is indirect (bounce ≥ 1, see
    /// `base::photon`), so any scene may take its direct light by shadow rays.
    pub fn shadow_direct(&self, r: &mut Resolved, map: &PhotonMap, emitters: &Emitters) -> anyhow::Result<Option<DirectSources>> {
        let sources = direct_sources(map, emitters, r.filter.sources.as_deref());
        let wanted = match self.direct {
            DirectMode::Photons => false,
            DirectMode::Auto => r.quantity != Quantity::Seed && sources.is_ok() && self.bounces.is_none(),
            DirectMode::Shadow => {
                anyhow::ensure!(r.quantity != Quantity::Seed, "--direct shadow does not apply to --quantity seed (the prototype's estimate, from photons only)");
                anyhow::ensure!(self.bounces.is_none(), "--direct shadow cannot be combined with --bounces");
                sources.as_ref().map_err(|e| anyhow::anyhow!("--direct shadow: {e}"))?;
                true
            }
        };
        if !wanted {
            return Ok(None);
        }
        r.filter.bounces = Some((1, u8::MAX));
        Ok(sources.ok())
    }
}

/// The sources direct light samples by shadow rays (see [`EstimateConfig::shadow_direct`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DirectSources {
    /// Local sources to sample, indexed like the emitters' `list` (and the map's first sources).
    pub local: Vec<bool>,
    /// Names of the distant `source` surfaces to sample.
    pub distant: Vec<String>,
    /// Names of the map's photon ports (the part after `@` of its distant
    /// sources, with and without a trailing side sign).
    pub ports: Vec<String>,
}

/// Maps the map's sources onto the scene's local and distant sources, with
/// the selection `allowed` (indexed like the map's sources; None = all).
fn direct_sources(map: &PhotonMap, emitters: &Emitters, allowed: Option<&[bool]>) -> Result<DirectSources, String> {
    let sources = &map.header.sources;
    let nl = emitters.list.len();
    let is_allowed = |i: usize| allowed.is_none_or(|a| a.get(i).copied().unwrap_or(false));
    if sources.len() < nl || !emitters.list.iter().zip(sources).all(|(e, s)| e.name == s.name && e.modifier == s.modifier) {
        return Err("the map's local sources are not those of this scene".into());
    }
    let mut out = DirectSources { local: (0..nl).map(is_allowed).collect(), distant: Vec::new(), ports: Vec::new() };
    // Per distant source of the scene: (any part allowed, any part left out).
    let mut parts: Vec<(String, bool, bool)> = Vec::new();
    for (i, s) in sources.iter().enumerate().skip(nl) {
        let (base, port) = match s.name.split_once('@') {
            Some((b, p)) => (b, Some(p)),
            None => (s.name.as_str(), None),
        };
        if !emitters.distant.iter().any(|e| e.name == base) {
            return Err(format!("the map's source '{}' is not a source of this scene", s.name));
        }
        if let Some(p) = port.filter(|p| *p != "outside") {
            for name in [p, p.trim_end_matches(['+', '-'])] {
                if !out.ports.iter().any(|q| q == name) {
                    out.ports.push(name.to_string());
                }
            }
        }
        let ok = is_allowed(i);
        match parts.iter_mut().find(|(b, _, _)| b == base) {
            Some(e) => {
                e.1 |= ok;
                e.2 |= !ok;
            }
            None => parts.push((base.to_string(), ok, !ok)),
        }
    }
    if parts.is_empty() {
        return Ok(out);
    }
    let origin = emitters.sphere.map(|sp| time_origin_distant(sp.center.to_array(), sp.radius));
    if origin.as_deref() != Some(map.header.time_origin.as_str()) {
        return Err("the map's distant sources start from another time origin (another scene?)".into());
    }
    for (base, some, left_out) in parts {
        if some && left_out {
            return Err(format!("--source takes only some parts of '{base}'; shadow rays sample a distant source whole"));
        }
        if some {
            out.distant.push(base);
        }
    }
    Ok(out)
}

/// What the automatic choices need to know about `map`.
pub fn map_stats(map: &PhotonMap) -> MapStats {
    let h = &map.header;
    match &h.paged {
        // Sampled at build time: a map read in place does not read every block.
        Some(p) => MapStats::with_spread(h.stored as usize, Vec3::from(h.bbox_min), Vec3::from(h.bbox_max), p.s_spread),
        None => MapStats::new(map.tree.photons(), Vec3::from(h.bbox_min), Vec3::from(h.bbox_max)),
    }
}

/// Parses `0`, `1..3` or `2..` into an inclusive bounce range.
pub fn parse_bounces(s: &str) -> Result<(u8, u8), String> {
    let bad = || format!("--bounces: expected N, A..B or A.. (e.g. 0, 1..3, 2..), found '{s}'");
    let num = |t: &str| t.trim().parse::<u8>().map_err(|_| bad());
    match s.split_once("..") {
        None => {
            let n = num(s)?;
            Ok((n, n))
        }
        Some((a, "")) => Ok((num(a)?, u8::MAX)),
        Some((a, b)) => {
            let (a, b) = (num(a)?, num(b)?);
            if a > b {
                return Err(format!("--bounces: empty range '{s}'"));
            }
            Ok((a, b))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounce_ranges() {
        assert_eq!(parse_bounces("0").unwrap(), (0, 0));
        assert_eq!(parse_bounces("1..3").unwrap(), (1, 3));
        assert_eq!(parse_bounces("2..").unwrap(), (2, 255));
        assert!(parse_bounces("3..1").is_err());
        assert!(parse_bounces("x").is_err());
    }
}
