//! Radiance `interface` (dielectric.c): the smooth boundary between two
//! dielectric media, medium 1 behind the surface (inside) and medium 2 in
//! front (outside). It reflects by Fresnel's law and refracts by Snell's
//! with the ratio of the two indices; the ray then travels in the index of
//! the side it went to (photon and eye-path clocks use it), and a segment
//! that ends here is attenuated by the transmission of the medium it
//! crossed.
//!
//! | parameter | meaning |
//! |---|---|
//! | `r1 g1 b1` | transmission per unit length of medium 1 (inside) |
//! | `n1` | refractive index of medium 1 |
//! | `r2 g2 b2` | transmission per unit length of medium 2 (outside) |
//! | `n2` | refractive index of medium 2 |

use super::dielectric::Boundary;
use super::{Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::Rgb;
use glam::Vec3;

/// A dielectric–dielectric boundary: `[inside, outside]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interface {
    /// Transmission per unit length of each medium.
    pub color: [Rgb; 2],
    pub n: [f32; 2],
}

impl Interface {
    /// A ray along `d` meets the boundary whose normal, turned to the
    /// incident side, is `n`; `front` says it comes from medium 2, having
    /// travelled `inside_len` in it. As `Dielectric::sample`: one uniform
    /// number picks reflection or refraction by Fresnel reflectance, total
    /// internal reflection always reflects, the preview looks straight through.
    pub fn sample(&self, mode: Mode, d: Vec3, n: Vec3, front: bool, inside_len: f32, rng: &mut Rng) -> Sample {
        if mode == Mode::Preview {
            return Sample { dir: d, weight: [1.0; 3], prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None };
        }
        let u = rng.next_f32();
        self.boundary(d, n, front, inside_len).choose(u)
    }

    /// Both ways on from the boundary, each with its full weight (eye paths).
    pub fn branches(&self, d: Vec3, n: Vec3, front: bool, inside_len: f32) -> [Option<Sample>; 2] {
        self.boundary(d, n, front, inside_len).branches()
    }

    fn boundary(&self, d: Vec3, n: Vec3, front: bool, inside_len: f32) -> Boundary {
        let (from, to) = if front { (1, 0) } else { (0, 1) };
        let weight = self.color[from].map(|c| c.max(0.0).powf(inside_len));
        Boundary::new(d, n, self.n[from], self.n[to], weight)
    }
}
