//! Direct light by shadow rays, as Radiance computes it: each local source
//! is sampled at `samples` stratified points and every unoccluded point adds
//! L·A·cosθ_r·cosθ_e/(d²·k). Used by the preview and, for `steady`
//! estimates and transient cubes, in place of the direct photons (the photon
//! map then supplies only the indirect light), which removes the photon
//! noise and the density estimate's blur and edge bias from direct light.
//! In a cube each shadow sample arrives at its own distance / c.

use crate::geometry::{offset_origin, Intersector, Ray};
use crate::photons::emitter::Emitters;
use crate::photons::sampling::Rng;
use crate::pmap::estimate::TimeBins;
use crate::scene::Rgb;
use glam::Vec3;

/// Distances per stratum handed to [`DirectLight::for_each_sample`]: a
/// SUB × SUB grid inside it.
pub const SUB: usize = 4;

pub struct DirectLight<'a> {
    pub emitters: &'a Emitters,
    pub accel: &'a dyn Intersector,
    /// Shadow rays per source per point.
    pub samples: u32,
    /// Sources to include, indexed like `emitters.list` (None = all).
    pub sources: Option<Vec<bool>>,
}

impl DirectLight<'_> {
    /// Irradiance at `p` (normal `n`) from all included sources, W/m².
    /// `rotate` shifts the strata between calls (e.g. the pixel sample index).
    pub fn irradiance(&self, p: Vec3, n: Vec3, rng: &mut Rng, rotate: u32) -> Rgb {
        let mut e = [0.0f32; 3];
        self.for_each_sample(p, n, rng, rotate, false, |share, _| {
            for c in 0..3 {
                e[c] += share[c];
            }
        });
        e
    }

    /// Calls `f(irradiance share in W/m², distances in scene units)` for
    /// every unoccluded shadow sample; the shares add up to
    /// [`irradiance`](Self::irradiance). With `times`, the distances are to
    /// a SUB × SUB grid of points spread evenly (by area) over the sample's
    /// stratum of the source: transient cubes split each share among their
    /// arrival times, the time response of SUB² times the samples for one
    /// shadow ray each (visibility is taken as the ray's across the
    /// stratum). Without, the slice is empty.
    #[allow(clippy::too_many_arguments)]
    pub fn for_each_sample(&self, p: Vec3, n: Vec3, rng: &mut Rng, rotate: u32, times: bool, mut f: impl FnMut(Rgb, &[f32])) {
        let k = self.samples.max(1);
        let side = (k as f32).sqrt().ceil() as u32;
        for (idx, em) in self.emitters.list.iter().enumerate() {
            if self.sources.as_ref().is_some_and(|s| !s.get(idx).copied().unwrap_or(false)) {
                continue;
            }
            let radiance = em.radiance();
            // Areas and distances are both in scene units: A/d² is a solid angle.
            let scale = em.area() / k as f32;
            for i in 0..k {
                let cell = (i + rotate.wrapping_mul(7)) % (side * side);
                let u = [((cell % side) as f32 + rng.next_f32()) / side as f32, ((cell / side) as f32 + rng.next_f32()) / side as f32];
                let (q, nq) = em.point(u);
                let to = q - p;
                let d2 = to.length_squared();
                let dist = d2.sqrt();
                let w = to / dist;
                let cos_r = w.dot(n);
                let cos_e = -w.dot(nq);
                if cos_r <= 0.0 || cos_e <= 0.0 || !em.emits_towards(-w) {
                    continue;
                }
                let shadow = Ray::new(offset_origin(p, n, w), w);
                if self.accel.occluded(&shadow, dist * (1.0 - 1e-4)) {
                    continue;
                }
                let g = cos_r * cos_e / d2 * scale;
                // The sampler is area-uniform in u, so an even grid in the
                // stratum's u is an even spread over its area.
                let (cx, cy) = ((cell % side) as f32, (cell / side) as f32);
                let h = 1.0 / (side as usize * SUB) as f32;
                let share = [0, 1, 2].map(|c| radiance[c] * g);
                if times {
                    let dist: [f32; SUB * SUB] = std::array::from_fn(|j| {
                        let u = [(cx * SUB as f32 + (j % SUB) as f32 + 0.5) * h, (cy * SUB as f32 + (j / SUB) as f32 + 0.5) * h];
                        (em.point(u).0 - p).length()
                    });
                    f(share, &dist);
                } else {
                    f(share, &[]);
                }
            }
        }
    }

    /// Adds the direct light at `p` to time bins as a time density
    /// (irradiance per second, times `weight`): each shadow sample's share
    /// is split among its stratum's arrival times distance/`c` + `delay`
    /// (`c` in scene units per second).
    #[allow(clippy::too_many_arguments)]
    pub fn add_binned(&self, p: Vec3, n: Vec3, rng: &mut Rng, delay: f64, c: f64, bins: &TimeBins, weight: Rgb, acc: &mut [Rgb]) {
        let scale = 1.0 / (bins.dt as f32 * (SUB * SUB) as f32);
        self.for_each_sample(p, n, rng, 0, true, |e, dist| {
            for &s in dist {
                if let Some(b) = bins.index(s as f64 / c + delay) {
                    for k in 0..3 {
                        acc[b][k] += weight[k] * e[k] * scale;
                    }
                }
            }
        });
    }
}
