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

use super::dielectric::{Boundary, Smooth};
use crate::scene::Rgb;
use glam::Vec3;

/// A dielectric–dielectric boundary: `[inside, outside]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interface {
    /// Transmission per unit length of each medium.
    pub color: [Rgb; 2],
    pub n: [f32; 2],
}

/// `front`: from medium 2 (outside) into medium 1; the segment that ends
/// here crossed the medium it came from.
impl Smooth for Interface {
    fn boundary(&self, d: Vec3, n: Vec3, front: bool, inside_len: f32) -> Boundary {
        let (from, to) = if front { (1, 0) } else { (0, 1) };
        let weight = self.color[from].map(|c| c.max(0.0).powf(inside_len));
        Boundary::new(d, n, self.n[from], self.n[to], weight)
    }
}
