//! Estimator options shared by `render`, `rpict`, `rtrace` and `probe`:
//! quantity, pulse, kernel, time-axis weight, radius bound, clock, photon
//! isolation (`--source`, `--bounces`) and direct light. They parse into the
//! library's [`EstimateConfig`].

use super::args::parse_time;
use crate::map::estimate::{Kernel, PulseShape};
use crate::pipeline::config::parse_bounces;
use crate::pipeline::{DirectMode, EstimateConfig, QuantityKind};
use crate::render::frame::Clock;
use clap::{Args, ValueEnum};

#[derive(Args, Debug, Clone)]
pub struct EstimateOpts {
    /// What to estimate: density (W/m²/s; default with a time), step, pulse
    /// (W/m²), steady (W/m²; default without a time) or seed (the prototype's estimate).
    #[arg(long, value_enum)]
    pub quantity: Option<QuantityKind>,
    /// Pulse length for `--quantity pulse` (e.g. 100ps); implies pulse.
    #[arg(long, value_parser = parse_time)]
    pub pulse: Option<f64>,
    /// Pulse shape.
    #[arg(long, value_enum, default_value_t = PulseShape::Box)]
    pub pulse_shape: PulseShape,
    /// Radial kernel: box (as Radiance) or epanechnikov (smoother, shorter time
    /// tails, about 1.2x the noise at equal N). `seed` always uses the box.
    #[arg(long, value_enum, default_value_t = Kernel::Box)]
    pub kernel: Kernel,
    /// Weight of the path-length axis in the 4D metric (default: automatic
    /// from the scene's extent and the photons' path-length spread).
    #[arg(long)]
    pub time_scale: Option<f32>,
    /// Bound on the search radius in scene units (Radiance -am; 0 = automatic).
    #[arg(long = "am", default_value_t = 0.0)]
    pub max_radius: f32,
    /// Time axis for eye rays: world (surface at t) or camera (surface at t − eye distance/c).
    #[arg(long, value_enum, default_value_t = Clock::World)]
    pub clock: Clock,
    /// Only photons from these light sources (name or modifier; repeatable).
    #[arg(long = "source")]
    pub sources: Vec<String>,
    /// Only photons with this many bounces: 0 (direct), 1..3 or 2.. .
    #[arg(long, value_parser = parse_bounces)]
    pub bounces: Option<(u8, u8)>,
    /// Direct light in every estimate but `seed`: shadow (shadow rays to the
    /// local sources, the sun and the sky (through the map's ports), as
    /// Radiance does for its sources, photons for the indirect part; at a
    /// time and in cubes and probes each ray's share is spread over its
    /// arrival times, distance/c or the sun's wavefront), photons (direct
    /// photons too), or auto (shadow when every source of the map is one of
    /// the scene's: shadow rays pass glass and trans and stop at dielectric,
    /// prisms, BSDF and function materials, whose light photons bring).
    #[arg(long, value_enum, default_value_t = DirectMode::Auto)]
    pub direct: DirectMode,
    /// Each indirect photon is spread evenly over its arrival time ±
    /// TIME_BLUR × its time of flight (0.4 of that for one-bounce photons,
    /// b − 1 times it after b = 2 to 4 bounces, 3 times after more;
    /// direct light and caustics, light turned by specular lobes only, are
    /// never spread), which averages the noise of slowly
    /// varying multi-bounce light in frames, cubes and probes; 0 = none.
    /// Progressive passes shrink it as they shrink N.
    #[arg(long, default_value_t = 0.05)]
    pub time_blur: f64,
    /// With progressive passes (`-ap p0.tpm,p1.tpm,… N`): pass i takes
    /// N·(i+1)^(ALPHA−1) photons per estimate, shrinking radius and time window.
    #[arg(long, default_value_t = crate::pipeline::passes::DEFAULT_ALPHA, value_parser = crate::pipeline::passes::parse_alpha)]
    pub alpha: f64,
    /// Final gather (Radiance's -ab 1 -ad M): M stratified cosine-weighted
    /// rays per estimate find the photon density (and the direct light)
    /// where they land; each gathered photon arrives delayed by its ray's
    /// length/c. 0 = none (the photon estimate at the point itself).
    #[arg(long)]
    pub gather: Option<u32>,
    /// Pilot shadow rays (rpict and rtrace take `--shadow-pilots` too): a
    /// point's shadow rays to a source start with every
    /// other cell, and when all of those see the source unobstructed the
    /// rest take no ray. Faster where most points are lit (about 17 % off a
    /// Cornell cube at 256 shadow rays), biased where an occluder hides only
    /// cells between the pilots (thin slats, small gaps).
    #[arg(long)]
    pub shadow_pilots: bool,
    /// Cubes and probes find LATE_BANDWIDTH × N photons for the light of two
    /// or more bounces: it varies slowly in space but spreads thin over the
    /// time bins, so N photons leave it mottled at late times (one-bounce
    /// light keeps N and its detail). 1 = N for all indirect light.
    #[arg(long, default_value_t = 4)]
    pub late_bandwidth: u32,
}

impl EstimateOpts {
    /// The library's configuration with `n` photons per estimate.
    pub fn config(&self, n: usize) -> EstimateConfig {
        EstimateConfig {
            n,
            quantity: self.quantity,
            pulse: self.pulse,
            pulse_shape: self.pulse_shape,
            kernel: self.kernel,
            time_scale: self.time_scale,
            max_radius: self.max_radius,
            clock: self.clock,
            sources: self.sources.clone(),
            bounces: self.bounces,
            direct: self.direct,
            late_factor: self.late_bandwidth,
            time_blur: self.time_blur,
            seed: 0,
            alpha: self.alpha,
            gather: self.gather,
            shadow_pilots: self.shadow_pilots,
        }
    }
}

/// `-ab` and `-ad` as a Radiance-form parser meets them, applied once the
/// whole line is read ([`apply_ambient`]).
#[derive(Default)]
pub struct Ambient {
    ab: Option<String>,
    ad: Option<String>,
}

impl Ambient {
    /// Keeps the value of `flag` (`-ab` or `-ad`).
    pub fn set(&mut self, flag: &str, v: String) {
        if flag == "-ab" {
            self.ab = Some(v)
        } else {
            self.ad = Some(v)
        }
    }

    pub fn apply(&self, cfg: &mut EstimateConfig, cmd: &str) -> anyhow::Result<()> {
        apply_ambient(cfg, self.ab.as_deref(), self.ad.as_deref(), cmd)
    }
}

/// Radiance's `-ab B` and `-ad M` as a final gather: `-ab 0` none, `-ab 1`
/// or more M rays (Radiance's default 1024 without -ad); slowlight gathers
/// once and the photon map supplies the further bounces. `cmd` names the
/// command in errors and notes.
pub fn apply_ambient(cfg: &mut EstimateConfig, ab: Option<&str>, ad: Option<&str>, cmd: &str) -> anyhow::Result<()> {
    let num = |flag: &str, v: &str| v.parse::<i64>().map_err(|_| anyhow::anyhow!("{cmd}: {flag} needs a whole number, found '{v}'"));
    let ad = ad.map(|v| num("-ad", v)).transpose()?;
    if let Some(ad) = ad {
        anyhow::ensure!(ad >= 0, "{cmd}: -ad must not be negative, found {ad}");
    }
    if let Some(ab) = ab.map(|v| num("-ab", v)).transpose()? {
        if ab > 1 {
            eprintln!("{cmd}: note: -ab {ab}: slowlight gathers once (-ab 1); the photon map supplies the further bounces");
        }
        cfg.gather = Some(if ab >= 1 { ad.unwrap_or(1024).min(u32::MAX as i64) as u32 } else { 0 });
    }
    Ok(())
}

/// The estimator flags Radiance-form commands (`rpict`, `rtrace`) accept
/// among their own; each takes one value.
pub const ESTIMATE_FLAGS: &[&str] =
    &["--quantity", "--clock", "--kernel", "--pulse-shape", "--bounces", "--source", "--pulse", "--time-scale", "--direct", "--time-blur", "--gather", "--alpha", "--late-bandwidth"];

/// Applies one of [`ESTIMATE_FLAGS`] with its value to `cfg`; `cmd` names
/// the command in errors.
pub fn apply_flag(cfg: &mut EstimateConfig, flag: &str, v: &str, cmd: &str) -> anyhow::Result<()> {
    match flag {
        "--quantity" => cfg.quantity = Some(choice(cmd, flag, v)?),
        "--clock" => cfg.clock = choice(cmd, flag, v)?,
        "--kernel" => cfg.kernel = choice(cmd, flag, v)?,
        "--pulse-shape" => cfg.pulse_shape = choice(cmd, flag, v)?,
        "--direct" => cfg.direct = choice(cmd, flag, v)?,
        "--bounces" => cfg.bounces = Some(parse_bounces(v).map_err(|e| anyhow::anyhow!("{cmd}: {e}"))?),
        "--source" => cfg.sources.push(v.to_string()),
        "--pulse" => cfg.pulse = Some(parse_time(v).map_err(|e| anyhow::anyhow!("{cmd}: --pulse: {e}"))?),
        "--late-bandwidth" => cfg.late_factor = v.parse().ok().filter(|&k| k >= 1).ok_or_else(|| anyhow::anyhow!("{cmd}: --late-bandwidth needs a whole number of at least 1 (times N), found '{v}'"))?,
        "--time-blur" => cfg.time_blur = v.parse().map_err(|_| anyhow::anyhow!("{cmd}: --time-blur needs a number, found '{v}'"))?,
        "--alpha" => cfg.alpha = crate::pipeline::passes::parse_alpha(v).map_err(|e| anyhow::anyhow!("{cmd}: --alpha: {e}"))?,
        "--gather" => cfg.gather = Some(v.parse().map_err(|_| anyhow::anyhow!("{cmd}: --gather needs a number of rays, found '{v}'"))?),
        "--time-scale" => cfg.time_scale = Some(v.parse().map_err(|_| anyhow::anyhow!("{cmd}: --time-scale needs a number, found '{v}'"))?),
        _ => anyhow::bail!("{cmd}: unknown option '{flag}'"),
    }
    Ok(())
}

/// One of a [`ValueEnum`]'s values by name (or alias), or an error listing them.
fn choice<T: ValueEnum>(cmd: &str, flag: &str, v: &str) -> anyhow::Result<T> {
    T::from_str(v, false).map_err(|_| {
        let names: Vec<String> = T::value_variants().iter().filter_map(|x| x.to_possible_value()).map(|p| p.get_name().to_string()).collect();
        anyhow::anyhow!("{cmd}: {flag}: expected {}, found '{v}'", names.join(", "))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_parse_into_the_config() {
        let mut cfg = EstimateConfig::default();
        apply_flag(&mut cfg, "--kernel", "epan", "rpict").unwrap();
        apply_flag(&mut cfg, "--bounces", "2..", "rpict").unwrap();
        apply_flag(&mut cfg, "--pulse", "50ps", "rpict").unwrap();
        assert_eq!((cfg.kernel, cfg.bounces, cfg.pulse), (Kernel::Epanechnikov, Some((2, 255)), Some(50e-12)));
        let e = apply_flag(&mut cfg, "--direct", "sideways", "rtrace").unwrap_err().to_string();
        assert!(e.contains("rtrace: --direct: expected auto, shadow, photons, found 'sideways'"), "{e}");
        let e = apply_flag(&mut cfg, "--time-blur", "wide", "rpict").unwrap_err().to_string();
        assert!(e.contains("rpict: --time-blur needs a number, found 'wide'"), "{e}");
        let e = apply_flag(&mut cfg, "--bounces", "3..1", "rtrace").unwrap_err().to_string();
        assert!(e.contains("rtrace: --bounces: empty range"), "{e}");
        apply_flag(&mut cfg, "--gather", "256", "rpict").unwrap();
        assert_eq!(cfg.gather, Some(256));
        let e = apply_flag(&mut cfg, "--gather", "many", "rpict").unwrap_err().to_string();
        assert!(e.contains("rpict: --gather needs a number of rays, found 'many'"), "{e}");
        apply_flag(&mut cfg, "--late-bandwidth", "2", "rtrace").unwrap();
        assert_eq!(cfg.late_factor, 2);
        let e = apply_flag(&mut cfg, "--late-bandwidth", "-1", "rtrace").unwrap_err().to_string();
        assert!(e.contains("rtrace: --late-bandwidth needs a whole number of at least 1 (times N), found '-1'"), "{e}");
    }

    #[test]
    fn radiance_ambient_options_set_the_gather() {
        let gather = |ab: Option<&str>, ad: Option<&str>| {
            let mut cfg = EstimateConfig::default();
            apply_ambient(&mut cfg, ab, ad, "rtrace").map(|_| cfg.gather)
        };
        assert_eq!(gather(Some("1"), Some("4096")).unwrap(), Some(4096));
        assert_eq!(gather(Some("2"), None).unwrap(), Some(1024));
        assert_eq!(gather(Some("0"), Some("4096")).unwrap(), Some(0));
        assert_eq!(gather(None, Some("4096")).unwrap(), None);
        let e = gather(Some("one"), None).unwrap_err().to_string();
        assert!(e.contains("rtrace: -ab needs a whole number, found 'one'"), "{e}");
        let e = gather(Some("1"), Some("-5")).unwrap_err().to_string();
        assert!(e.contains("rtrace: -ad must not be negative"), "{e}");
    }
}
