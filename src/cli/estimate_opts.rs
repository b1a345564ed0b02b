//! Estimator options shared by `render`, `rpict`, `rtrace` and `probe`:
//! quantity, bandwidth, time, kernel, time-axis weight, radius bound and
//! photon isolation (`--source`, `--bounces`).

use super::args::parse_time;
use crate::map::estimate::{EstimatorSettings, Kernel, MapStats, PhotonFilter, PulseShape, Quantity};
use crate::map::file::PhotonMap;
use crate::photons::emitter::Emitters;
use crate::render::frame::Clock;
use clap::Args;
use glam::Vec3;

#[derive(Args, Debug, Clone)]
pub struct EstimateOpts {
    /// What to estimate: density (W/m²/s; default with a time), step, pulse
    /// (W/m²), steady (W/m²; default without a time) or seed (the prototype's estimate).
    #[arg(long)]
    pub quantity: Option<String>,
    /// Pulse length for `--quantity pulse` (e.g. 100ps); implies pulse.
    #[arg(long, value_parser = parse_time)]
    pub pulse: Option<f64>,
    /// Pulse shape: box or gaussian.
    #[arg(long, default_value = "box")]
    pub pulse_shape: String,
    /// Radial kernel: box (as Radiance) or epanechnikov (smoother, shorter time
    /// tails, about 1.2x the noise at equal N). `seed` always uses the box.
    #[arg(long, default_value = "box")]
    pub kernel: String,
    /// Weight of the path-length axis in the 4D metric (default: automatic
    /// from the scene's extent and the photons' path-length spread).
    #[arg(long)]
    pub time_scale: Option<f32>,
    /// Bound on the search radius in scene units (Radiance -am; 0 = automatic).
    #[arg(long = "am", default_value_t = 0.0)]
    pub max_radius: f32,
    /// Time axis for eye rays: world (surface at t) or camera (surface at t − eye distance/c).
    #[arg(long, default_value = "world")]
    pub clock: String,
    /// Only photons from these light sources (name or modifier; repeatable).
    #[arg(long = "source")]
    pub sources: Vec<String>,
    /// Only photons with this many bounces: 0 (direct), 1..3 or 2.. .
    #[arg(long)]
    pub bounces: Option<String>,
    /// Direct light in `steady` estimates and `--times` cubes: shadow (shadow
    /// rays to the local sources, as Radiance does, photons for the indirect
    /// part; in cubes and probes each ray's share is spread over the arrival
    /// times, distance/c, of its part of the source), photons
    /// (direct photons too), or auto (shadow when every source is local).
    #[arg(long)]
    pub direct: Option<String>,
}

/// Decides whether a `steady` estimate (or a cube, which resolves as one)
/// takes direct light from shadow rays.
/// If so, restricts the photons to bounce ≥ 1 and returns the mask of
/// sources (indexed like the map's and the scene's emitters) to sample.
pub fn shadow_direct(opts: &EstimateOpts, r: &mut Resolved, map: &PhotonMap, emitters: &Emitters) -> anyhow::Result<Option<Vec<bool>>> {
    let mode = opts.direct.as_deref().unwrap_or("auto");
    let local = emitters.list.len() == map.header.sources.len()
        && emitters.list.iter().zip(&map.header.sources).all(|(e, s)| e.name == s.name && e.modifier == s.modifier);
    let wanted = match mode {
        "photons" => false,
        "auto" => r.quantity == Quantity::Steady && local && opts.bounces.is_none(),
        "shadow" => {
            anyhow::ensure!(r.quantity == Quantity::Steady, "--direct shadow applies to --quantity steady only");
            anyhow::ensure!(local, "--direct shadow needs every source of the map to be a local source of this scene");
            anyhow::ensure!(opts.bounces.is_none(), "--direct shadow cannot be combined with --bounces");
            true
        }
        other => anyhow::bail!("--direct: expected shadow, photons or auto, found '{other}'"),
    };
    if !wanted {
        return Ok(None);
    }
    r.filter.bounces = Some((1, u8::MAX));
    Ok(Some(r.filter.sources.clone().unwrap_or_else(|| vec![true; emitters.list.len()])))
}

/// The same defaults as the command line, for callers that build options in code.
impl Default for EstimateOpts {
    fn default() -> Self {
        EstimateOpts {
            quantity: None,
            pulse: None,
            pulse_shape: "box".into(),
            kernel: "box".into(),
            time_scale: None,
            max_radius: 0.0,
            clock: "world".into(),
            sources: Vec::new(),
            bounces: None,
            direct: None,
        }
    }
}

pub fn parse_clock(s: &str) -> anyhow::Result<Clock> {
    match s {
        "world" => Ok(Clock::World),
        "camera" => Ok(Clock::Camera),
        _ => anyhow::bail!("--clock: expected 'world' or 'camera', found '{s}'"),
    }
}

/// Parses `0`, `1..3` or `2..` into an inclusive range.
pub fn parse_bounces(s: &str) -> anyhow::Result<(u8, u8)> {
    let bad = || anyhow::anyhow!("--bounces: expected N, A..B or A.. (e.g. 0, 1..3, 2..), found '{s}'");
    let num = |t: &str| t.trim().parse::<u8>().map_err(|_| bad());
    match s.split_once("..") {
        None => {
            let n = num(s)?;
            Ok((n, n))
        }
        Some((a, "")) => Ok((num(a)?, u8::MAX)),
        Some((a, b)) => {
            let (a, b) = (num(a)?, num(b)?);
            anyhow::ensure!(a <= b, "--bounces: empty range '{s}'");
            Ok((a, b))
        }
    }
}

/// The estimator configuration for a map, with the automatic choices made.
pub struct Resolved {
    pub quantity: Quantity,
    pub settings: EstimatorSettings,
    pub filter: PhotonFilter,
    pub clock: Clock,
}

impl EstimateOpts {
    /// Resolves the options against `map`. `n` is the bandwidth (photons per
    /// estimate) and `time` the evaluation time in seconds, if any.
    pub fn resolve(&self, map: &PhotonMap, n: usize, time: Option<f64>) -> anyhow::Result<Resolved> {
        anyhow::ensure!(n >= 2, "the bandwidth (number of photons per estimate) must be at least 2, found {n}");
        anyhow::ensure!(n <= 100_000, "the bandwidth must be at most 100000 photons, found {n}");
        let pulse_shape = match self.pulse_shape.as_str() {
            "box" => PulseShape::Box,
            "gaussian" | "gauss" => PulseShape::Gaussian,
            other => anyhow::bail!("--pulse-shape: expected 'box' or 'gaussian', found '{other}'"),
        };
        let quantity = match (self.quantity.as_deref(), self.pulse) {
            (None, Some(w)) | (Some("pulse"), Some(w)) => Quantity::Pulse { width: w, shape: pulse_shape },
            (Some("pulse"), None) => Quantity::Pulse { width: 100e-12, shape: pulse_shape },
            (None, None) => {
                if time.is_some() {
                    Quantity::Density
                } else {
                    Quantity::Steady
                }
            }
            (Some("density"), _) => Quantity::Density,
            (Some("step"), _) => Quantity::Step,
            (Some("steady"), _) => Quantity::Steady,
            (Some("seed"), _) => Quantity::Seed,
            (Some(other), _) => anyhow::bail!("--quantity: expected density, step, pulse, steady or seed, found '{other}'"),
        };
        if let Quantity::Pulse { width, .. } = quantity {
            anyhow::ensure!(width > 0.0 && width.is_finite(), "--pulse must be a positive time, found {width}");
        }
        if quantity.needs_time() && time.is_none() {
            anyhow::bail!("--quantity {} needs a time (e.g. --time 5ns, or a time after the bandwidth in -ap)", quantity.name());
        }
        let kernel = match self.kernel.as_str() {
            "box" => Kernel::Box,
            "epanechnikov" | "epan" => Kernel::Epanechnikov,
            other => anyhow::bail!("--kernel: expected 'box' or 'epanechnikov', found '{other}'"),
        };
        anyhow::ensure!(self.max_radius >= 0.0 && self.max_radius.is_finite(), "-am must be a non-negative radius in scene units");
        let h = &map.header;
        let stats = MapStats::new(map.tree.photons(), Vec3::from(h.bbox_min), Vec3::from(h.bbox_max));
        let time_scale = match self.time_scale {
            Some(w) => {
                anyhow::ensure!(w > 0.0 && w.is_finite(), "--time-scale must be positive, found {w}");
                w
            }
            None => stats.auto_time_scale(),
        };
        let max_radius =
            if self.max_radius > 0.0 { self.max_radius } else { stats.auto_max_radius(quantity, n, time_scale, h.c) };
        let sources = if self.sources.is_empty() {
            None
        } else {
            let mut allowed = vec![false; h.sources.len()];
            for want in &self.sources {
                let mut found = false;
                for (i, s) in h.sources.iter().enumerate() {
                    if &s.name == want || &s.modifier == want {
                        allowed[i] = true;
                        found = true;
                    }
                }
                if !found {
                    let names: Vec<&str> = h.sources.iter().map(|s| s.name.as_str()).collect();
                    anyhow::bail!("--source {want}: no such light source in the map (it has: {})", names.join(", "));
                }
            }
            Some(allowed)
        };
        let bounces = self.bounces.as_deref().map(parse_bounces).transpose()?;
        Ok(Resolved {
            quantity,
            settings: EstimatorSettings { n, max_radius, kernel, time_scale, c: h.c, meters_per_unit: h.meters_per_unit },
            filter: PhotonFilter { sources, bounces },
            clock: parse_clock(&self.clock)?,
        })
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
