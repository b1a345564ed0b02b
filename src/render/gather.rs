//! Final gather, Radiance's `-ab 1 -ad M` over a photon map: the light
//! reaching an eye vertex p from other surfaces is found by `rays` stratified
//! cosine-weighted rays. Each follows specular surfaces (as eye paths do) to
//! its first diffuse hit x, whose outgoing radiance is ρ/π times the
//! irradiance there: direct light by one shadow stratum per source (when
//! the estimate has shadow rays) plus the photon estimate, and where it
//! transmits diffusely τ/π times the same on its far side, so that
//! E(p) = (π / M) Σ L_i. Rays that escape or meet a source add nothing:
//! direct light at p is the shadow rays' or, when the estimate has none
//! (dielectric or BSDF surfaces, `--direct photons`), the direct photons' at p,
//! which the gather then adds itself.
//!
//! In time, light leaving x at t_x reaches p at t_x + s_g/c, s_g the gather
//! segment's optical length: single-time estimates evaluate x at t − s_g/c
//! and binned ones add s_g/c to every arrival at x, so each gathered photon
//! arrives at s_p + s_g. Cubes and probes gather once per pixel and bin each
//! gathered photon: the cost does not grow with the number of bins.

use crate::base::sampling::{cosine_hemisphere, Rng};
use crate::base::photon::Photon;
use crate::base::TimeBins;
use crate::geometry::{offset_origin, Ray};
use crate::map::estimate::{BinnedQuery, Quantity};
use crate::map::window::TimeQuery;
use crate::map::kdtree::Neighbours;
use crate::render::direct::{DirectBins, DirectLight, Part};
use crate::render::frame::{FrameSettings, RenderContext, Site};
use crate::scene::Rgb;
use crate::shading::{mean, Context, Mode, Shaded};
use glam::Vec3;

/// The gather of an estimate.
pub struct Gather<'a> {
    /// Rays per gather (Radiance's -ad).
    pub rays: u32,
    /// Direct light at the gather hits (one stratum per source), if the
    /// estimate takes direct light from shadow rays.
    pub direct: Option<DirectLight<'a>>,
    /// Add the direct (bounce 0) photons at the gathering point itself:
    /// set when the estimate has no shadow rays and its filter takes direct
    /// photons, since the gather rays see only light that left surfaces.
    pub direct_photons: bool,
}

/// A gather ray's first diffuse hit.
#[derive(Clone, Copy, Debug)]
struct GatherHit {
    p: Vec3,
    n: Vec3,
    /// Throughput × ρ/π and × τ/π there.
    weight_r: Rgb,
    weight_t: Rgb,
    /// Optical length of the gather segment, scene units.
    s: f32,
}

/// A binned gather at an eye vertex ([`RenderContext::gather_binned`]).
#[derive(Clone, Copy, Debug)]
pub struct GatherBins<'a> {
    pub p: Vec3,
    pub n: Vec3,
    /// The eye path's delay at p (camera clock), s.
    pub delay: f64,
    pub bins: &'a TimeBins,
    pub blur: f64,
    /// The eye vertex's weight (throughput × ρ/π).
    pub weight: Rgb,
}

impl<S: AsRef<[Photon]> + Sync> RenderContext<'_, S> {
    /// The direction of gather ray `i` of `g.rays` at normal `n` (stratified, jittered).
    fn gather_dir(rays: u32, i: u32, n: Vec3, rng: &mut Rng) -> Vec3 {
        let side = (rays as f32).sqrt().ceil() as u32;
        let (cx, cy) = ((i % side) as f32, (i / side) as f32);
        cosine_hemisphere(n, [(cx + rng.next_f32()) / side as f32, (cy + rng.next_f32()) / side as f32])
    }

    /// Follows a gather ray from `p` along `d` through transparent and
    /// specular surfaces to its first diffuse hit (up to `max_depth` turns).
    fn gather_hit(&self, p: Vec3, n: Vec3, d: Vec3, max_depth: u32, rng: &mut Rng) -> Option<GatherHit> {
        let mut ray = Ray::new(offset_origin(p, n, d), d);
        let (mut weight, mut s, mut medium) = ([1.0f32; 3], 0.0f32, 1.0f32);
        let mut depth = 0;
        for _ in 0..64 {
            let hit = self.accel.intersect(&ray, f32::INFINITY)?;
            s += medium * hit.t * ray.d.length();
            let nh = hit.facing(&ray);
            let bsdf = match self.shading.at(&hit, &ray) {
                Shaded::Transparent => {
                    ray.o = offset_origin(hit.p, nh, ray.d);
                    continue;
                }
                Shaded::Emitter(_) => return None,
                Shaded::Surface(b) => b,
            };
            if bsdf.is_diffuse() {
                let inv_pi = std::f32::consts::FRAC_1_PI;
                let (rho, tau) = (bsdf.diffuse_reflectance(), bsdf.diffuse_transmittance());
                let w = |k: Rgb| [0, 1, 2].map(|c| weight[c] * k[c] * inv_pi);
                return Some(GatherHit { p: hit.p, n: nh, weight_r: w(rho), weight_t: w(tau), s });
            }
            if depth >= max_depth {
                return None;
            }
            let sc = bsdf.sample(&Context::new(Mode::Radiance), ray.d, rng)?;
            weight = sc.apply(weight);
            if let Some(m) = sc.medium {
                medium = m;
            }
            ray = Ray::new(offset_origin(hit.p, nh, sc.dir), sc.dir);
            depth += 1;
        }
        None
    }

    /// The gathered irradiance at `at` at time `t` (world clock at its
    /// point) and the harmonic mean length of the gather rays that hit.
    pub(crate) fn gathered(&self, g: &Gather, settings: &FrameSettings, at: Site, t: f64, scratch: &mut Neighbours, rng: &mut Rng) -> (Rgb, f32) {
        let Site { p, n } = at;
        let c = self.estimator.settings.c;
        let mut e = [0.0f32; 3];
        let (mut inv_len, mut hits) = (0.0f32, 0u32);
        for i in 0..g.rays {
            let d = Self::gather_dir(g.rays, i, n, rng);
            let Some(h) = self.gather_hit(p, n, d, settings.max_depth, rng) else { continue };
            inv_len += 1.0 / h.s.max(1e-6);
            hits += 1;
            let tx = t - h.s as f64 / c;
            if mean(h.weight_r) > 0.0 {
                let mut ex = self.photon_estimate(settings, h.p, h.n, tx, scratch);
                if let Some(dl) = &g.direct {
                    let ed = self.direct_light(dl, settings.quantity, h.p, h.n, tx, rng);
                    for k in 0..3 {
                        ex[k] += ed[k];
                    }
                }
                for k in 0..3 {
                    e[k] += h.weight_r[k] * ex[k];
                }
            }
            if mean(h.weight_t) > 0.0 {
                // The far side's light, direct light there included.
                let mut ex = self.photon_estimate(settings, h.p, -h.n, tx, scratch);
                if let Some(dl) = &g.direct {
                    let ed = self.direct_light(dl, settings.quantity, h.p, -h.n, tx, rng);
                    for k in 0..3 {
                        ex[k] += ed[k];
                    }
                }
                for k in 0..3 {
                    e[k] += h.weight_t[k] * ex[k];
                }
            }
        }
        let k = std::f32::consts::PI / g.rays.max(1) as f32;
        let mean_len = if hits > 0 { hits as f32 / inv_len } else { f32::INFINITY };
        let mut e = e.map(|v| v * k);
        if g.direct_photons {
            let d = match settings.quantity {
                Quantity::Steady | Quantity::Seed => self.estimator.steady_part(p, n, (0, 0), scratch),
                q => {
                    let at = TimeQuery { x: p, n, delay: 0.0, earliest: f64::NEG_INFINITY, blur: settings.blur, weight: [1.0; 3] };
                    self.estimator.windowed_part(q, t, &at, (0, 0), scratch)
                }
            };
            for k in 0..3 {
                e[k] += d[k];
            }
        }
        (e, mean_len)
    }

    /// Adds the gathered light at `q.p` to `acc` as a time density, each
    /// gathered photon and shadow stratum binned at its arrival at p.
    pub(crate) fn gather_binned(&self, g: &Gather, q: &GatherBins, max_depth: u32, scratch: &mut Neighbours, rng: &mut Rng, acc: &mut [Rgb]) {
        let c = self.estimator.settings.c;
        let k = std::f32::consts::PI / g.rays.max(1) as f32;
        if g.direct_photons {
            let bq = BinnedQuery { x: q.p, n: q.n, delay: q.delay, earliest: q.delay, bins: q.bins, blur: q.blur, weight: q.weight };
            self.estimator.binned_part(&bq, (0, 0), scratch, acc);
        }
        for i in 0..g.rays {
            let d = Self::gather_dir(g.rays, i, q.n, rng);
            let Some(h) = self.gather_hit(q.p, q.n, d, max_depth, rng) else { continue };
            let delay = q.delay + h.s as f64 / c;
            let w = |hw: Rgb| [0, 1, 2].map(|ch| q.weight[ch] * hw[ch] * k);
            let earliest = delay + self.direct.as_ref().map_or(0.0, |dl| dl.earliest_arrival(h.p, c));
            let bq = BinnedQuery { x: h.p, n: h.n, delay, earliest, bins: q.bins, blur: q.blur, weight: w(h.weight_r) };
            if mean(h.weight_r) > 0.0 {
                self.estimator.binned(&bq, scratch, acc);
                if let Some(dl) = &g.direct {
                    let dq = DirectBins { p: h.p, n: h.n, delay, c, bins: q.bins, weight: bq.weight, part: Part::ALL };
                    dl.add_binned(&dq, rng, acc);
                }
            }
            if mean(h.weight_t) > 0.0 {
                let bt = BinnedQuery { n: -h.n, weight: w(h.weight_t), ..bq };
                self.estimator.binned(&bt, scratch, acc);
                if let Some(dl) = &g.direct {
                    let dq = DirectBins { p: h.p, n: -h.n, delay, c, bins: q.bins, weight: bt.weight, part: Part::ALL };
                    dl.add_binned(&dq, rng, acc);
                }
            }
        }
    }
}
