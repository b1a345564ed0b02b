//! Radiance `dielectric`: a smooth interface to a medium of index `n`,
//! reflecting by Fresnel's law and refracting by Snell's; inside, light is
//! attenuated per unit length travelled.
//!
//! | parameter | meaning |
//! |---|---|
//! | `rtn gtn btn` | transmission per unit length inside the medium, per channel |
//! | `n` | refractive index |
//! | `hartmann` | Hartmann dispersion constant (read, not used: one index for all channels) |

use super::fresnel::{fresnel, reflect, refract};
use super::{Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::Rgb;
use glam::Vec3;

/// A dielectric interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// Transmission per unit length inside.
    pub color: Rgb,
    pub n: f32,
}

impl Dielectric {
    /// A ray along `d` meets the interface whose normal, turned to the
    /// incident side, is `n`; `front` says it comes from outside, and
    /// `inside_len` is the length it travelled inside (attenuated by the
    /// colour per unit length). Fresnel reflectance picks reflection or
    /// refraction with one uniform number; total internal reflection always
    /// reflects. The sample's weight is the absorption along the segment
    /// that just ended. The preview looks straight through.
    pub fn sample(&self, mode: Mode, d: Vec3, n: Vec3, front: bool, inside_len: f32, rng: &mut Rng) -> Sample {
        if mode == Mode::Preview {
            return Sample { dir: d, weight: [1.0; 3], prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None };
        }
        let u = rng.next_f32();
        let weight = if front { [1.0; 3] } else { self.color.map(|c| c.max(0.0).powf(inside_len)) };
        let (n1, n2) = if front { (1.0, self.n) } else { (self.n, 1.0) };
        let d0 = d.normalize();
        let f = fresnel(-d0.dot(n), n1, n2);
        let (dir, lobe, medium) = match refract(d0, n, n1 / n2) {
            Some(t) if u >= f => (t, Lobe::SpecularTransmission, Some(n2)),
            _ => (reflect(d0, n), Lobe::SpecularReflection, None),
        };
        Sample { dir, weight, prob: 1.0, lobe, delta: true, medium }
    }
}
