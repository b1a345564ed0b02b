//! Final gather, Radiance's `-ab 1 -ad M` over a photon map: the light
//! reaching an eye vertex p from other surfaces is found by `rays`
//! cosine-weighted rays, one in each of `rays` cells of equal area
//! ([`Strata`]). Each follows specular surfaces (as eye paths do) to
//! its first diffuse hit x, whose outgoing radiance is ρ/π times the
//! irradiance there: direct light by one shadow ray per source triangle
//! (when the estimate has shadow rays; exact where x sees the whole of a
//! uniform source, see `DirectLight::point_weighted`) plus the photon
//! estimate, and where it transmits diffusely τ/π times the same on its far
//! side, so that
//! E(p) = (π / M) Σ L_i. Rays that escape or meet a source add nothing:
//! direct light at p is the shadow rays' or, when the estimate has none
//! (`--direct photons`, sources shadow rays cannot sample), the direct
//! photons' at p, which the gather then adds itself. So is the light that
//! reached p from a source by specular lobes only (a dielectric's or a
//! mirror's caustic, a plastic's highlight, the rough transmission of
//! trans2: `Photon::caustic`), which the gather rays would meet only as a
//! source behind non-diffuse surfaces or not at all (a diffuse hit gives
//! its diffuse parts): the caustic photons at p.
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
use crate::map::estimate::{BinnedQuery, Estimator, Quantity};
use crate::map::window::TimeQuery;
use crate::map::kdtree::Neighbours;
use crate::render::direct::{DirectBins, DirectLight, Part};
use crate::render::frame::{FrameSettings, RenderContext, Site};
use crate::scene::Rgb;
use crate::shading::{mean, Context, Mode, Shaded, RayKind};
use glam::Vec3;

/// The gather of an estimate.
pub struct Gather<'a, S: AsRef<[Photon]>> {
    /// Rays per gather (Radiance's -ad).
    pub rays: u32,
    /// Direct light at the gather hits (one ray per source triangle), if the
    /// estimate takes direct light from shadow rays.
    pub direct: Option<DirectLight<'a>>,
    /// Add the direct (bounce 0) photons at the gathering point itself:
    /// set when the estimate has no shadow rays and its filter takes direct
    /// photons, since the gather rays see only light that left surfaces.
    pub direct_photons: bool,
    /// The estimate's filter on caustic photons only, added at the
    /// gathering point itself; `None` where no surface makes them.
    pub caustic: Option<Estimator<'a, S>>,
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

/// `m` cells of equal area that tile the unit square: ⌊√m⌋ rows, the
/// first m mod rows of them with one cell more, each row as tall as its
/// share of the cells (so every ray of the gather stands for the same part
/// of the hemisphere; a √m × √m grid when m is a square).
#[derive(Clone, Copy, Debug)]
struct Strata {
    m: u32,
    /// Cells per narrow row, and the cells of the wide rows before the narrow ones.
    q: u32,
    wide: u32,
}

impl Strata {
    fn new(m: u32) -> Strata {
        let m = m.max(1);
        let mut rows = (m as f64).sqrt() as u32;
        while rows * rows > m {
            rows -= 1;
        }
        while (rows + 1) * (rows + 1) <= m {
            rows += 1;
        }
        let q = m / rows;
        Strata { m, q, wide: (m % rows) * (q + 1) }
    }

    /// Cell `i`: its lower corner and size.
    fn cell(&self, i: u32) -> ([f32; 2], [f32; 2]) {
        let Strata { m, q, wide } = *self;
        let (start, width, k) = if i < wide { (i / (q + 1) * (q + 1), q + 1, i % (q + 1)) } else { (i - (i - wide) % q, q, (i - wide) % q) };
        let (w, m) = (width as f32, m as f32);
        ([k as f32 / w, start as f32 / m], [1.0 / w, w / m])
    }
}

impl<S: AsRef<[Photon]> + Sync> RenderContext<'_, S> {
    /// The direction of gather ray `i` at normal `n`: jittered in its cell of `strata`.
    fn gather_dir(strata: &Strata, i: u32, n: Vec3, rng: &mut Rng) -> Vec3 {
        let (lo, size) = strata.cell(i);
        cosine_hemisphere(n, [lo[0] + rng.next_f32() * size[0], lo[1] + rng.next_f32() * size[1]])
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
            let bsdf = match self.shading.at(&hit, &ray, RayKind::Indirect) {
                Shaded::Transparent => {
                    ray.o = offset_origin(hit.p, nh, ray.d);
                    continue;
                }
                // Radiance's ambient rays see neither sources nor what an illum stands for.
                Shaded::Emitter(_) | Shaded::Illum => return None,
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
    pub(crate) fn gathered(&self, g: &Gather<S>, settings: &FrameSettings, at: Site, t: f64, scratch: &mut Neighbours, rng: &mut Rng) -> (Rgb, f32) {
        let Site { p, n } = at;
        let c = self.estimator.settings.c;
        let mut e = [0.0f32; 3];
        let (mut inv_len, mut hits) = (0.0f32, 0u32);
        let strata = Strata::new(g.rays);
        for i in 0..g.rays {
            let d = Self::gather_dir(&strata, i, n, rng);
            let Some(h) = self.gather_hit(p, n, d, settings.max_depth, rng) else { continue };
            inv_len += 1.0 / h.s.max(1e-6);
            hits += 1;
            let tx = t - h.s as f64 / c;
            // The near side, then the far side of a surface that transmits
            // diffusely, each with its direct light.
            for (side, weight) in [(h.n, h.weight_r), (-h.n, h.weight_t)] {
                if mean(weight) > 0.0 {
                    let mut ex = self.photon_estimate(settings, h.p, side, tx, scratch);
                    if let Some(dl) = &g.direct {
                        let ed = self.direct_light(dl, settings.quantity, h.p, side, tx, rng);
                        for k in 0..3 {
                            ex[k] += ed[k];
                        }
                    }
                    for k in 0..3 {
                        e[k] += weight[k] * ex[k];
                    }
                }
            }
        }
        let k = std::f32::consts::PI / g.rays.max(1) as f32;
        let mean_len = if hits > 0 { hits as f32 / inv_len } else { f32::INFINITY };
        let mut e = e.map(|v| v * k);
        // The point's own photons are looked up on its surface (a ray; only when used).
        let x = if g.direct_photons || g.caustic.is_some() { self.lookup_point(p, n) } else { p };
        let at_point = |est: &Estimator<S>, bounces: (u8, u8), scratch: &mut Neighbours| match settings.quantity {
            Quantity::Steady | Quantity::Seed => est.steady_part(x, n, bounces, scratch),
            q => {
                let at = TimeQuery { x, n, delay: 0.0, earliest: f64::NEG_INFINITY, blur: settings.blur, weight: [1.0; 3] };
                est.windowed_part(q, t, &at, bounces, scratch)
            }
        };
        if g.direct_photons {
            let d = at_point(&self.estimator, (0, 0), scratch);
            for k in 0..3 {
                e[k] += d[k];
            }
        }
        if let Some(est) = &g.caustic {
            let d = at_point(est, (1, u8::MAX), scratch);
            for k in 0..3 {
                e[k] += d[k];
            }
        }
        (e, mean_len)
    }

    /// Adds the gathered light at `q.p` to `acc` as a time density, each
    /// gathered photon and shadow stratum binned at its arrival at p.
    pub(crate) fn gather_binned(&self, g: &Gather<S>, q: &GatherBins, max_depth: u32, scratch: &mut Neighbours, rng: &mut Rng, acc: &mut [Rgb]) {
        let c = self.estimator.settings.c;
        let k = std::f32::consts::PI / g.rays.max(1) as f32;
        // The point's own photons are looked up on its surface (a ray; only when used).
        let x = if g.direct_photons || g.caustic.is_some() { self.lookup_point(q.p, q.n) } else { q.p };
        let bq = BinnedQuery { x, n: q.n, delay: q.delay, earliest: q.delay, bins: q.bins, blur: q.blur, weight: q.weight };
        if g.direct_photons {
            self.estimator.binned_part(&bq, (0, 0), scratch, acc);
        }
        if let Some(est) = &g.caustic {
            est.binned_part(&bq, (1, u8::MAX), scratch, acc);
        }
        let strata = Strata::new(g.rays);
        for i in 0..g.rays {
            let d = Self::gather_dir(&strata, i, q.n, rng);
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

#[cfg(test)]
mod tests {
    use super::Strata;

    /// The cells tile the unit square, each of area 1/m: every point of a
    /// fine grid lies in exactly one cell, for squares and other counts.
    #[test]
    fn strata_tile_the_square_in_equal_cells() {
        for m in [1, 2, 3, 7, 10, 50, 1000, 1024, 4097] {
            let strata = Strata::new(m);
            let cells: Vec<_> = (0..m).map(|i| strata.cell(i)).collect();
            for (lo, size) in &cells {
                assert!((size[0] as f64 * size[1] as f64 - 1.0 / m as f64).abs() < 1e-6 / m as f64, "m {m}: {size:?}");
                assert!(lo[0] >= 0.0 && lo[1] >= 0.0 && lo[0] + size[0] <= 1.0 + 1e-6 && lo[1] + size[1] <= 1.0 + 1e-6);
            }
            let g = 211;
            for a in 0..g {
                for b in 0..g {
                    let u = [(a as f32 + 0.3719) / g as f32, (b as f32 + 0.6173) / g as f32];
                    let inside = cells.iter().filter(|(lo, s)| (0..2).all(|k| u[k] >= lo[k] && u[k] < lo[k] + s[k])).count();
                    assert_eq!(inside, 1, "m {m}: {u:?} in {inside} cells");
                }
            }
        }
    }
}
