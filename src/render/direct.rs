//! Direct light by shadow rays, as Radiance computes it: each local source
//! is sampled at `samples` stratified points and every unoccluded point adds
//! L·A·cosθ_r·cosθ_e/(d²·k). Used by the preview and, for `steady`
//! estimates, in place of the direct photons (the photon map then supplies
//! only the indirect light), which removes the photon noise of direct light.

use crate::geometry::{offset_origin, Intersector, Ray};
use crate::photons::emitter::Emitters;
use crate::photons::sampling::Rng;
use crate::scene::Rgb;
use glam::Vec3;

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
        let k = self.samples.max(1);
        let side = (k as f32).sqrt().ceil() as u32;
        for (idx, em) in self.emitters.list.iter().enumerate() {
            if self.sources.as_ref().is_some_and(|s| !s.get(idx).copied().unwrap_or(false)) {
                continue;
            }
            let radiance = em.radiance();
            let mut sum = 0.0f32;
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
                sum += cos_r * cos_e / d2;
            }
            // Areas and distances are both in scene units: A/d² is a solid angle.
            let f = sum * em.area() / k as f32;
            for c in 0..3 {
                e[c] += radiance[c] * f;
            }
        }
        e
    }
}
