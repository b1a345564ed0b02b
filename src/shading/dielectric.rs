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

/// A smooth boundary (dielectric, interface): what it does to a ray is its
/// [`Boundary`] there; sampling and both-way branching follow from it.
pub(super) trait Smooth {
    /// A ray along `d` meets the boundary whose normal, turned to the
    /// incident side, is `n`; `front` says it comes from the front side,
    /// having travelled `inside_len` in the medium behind it.
    fn boundary(&self, d: Vec3, n: Vec3, front: bool, inside_len: f32) -> Boundary;

    /// Fresnel reflectance picks reflection or refraction with one uniform
    /// number; total internal reflection always reflects. The sample's
    /// weight is the absorption along the segment that just ended. The
    /// preview looks straight through.
    fn sample(&self, mode: Mode, d: Vec3, n: Vec3, front: bool, inside_len: f32, rng: &mut Rng) -> Sample {
        if mode == Mode::Preview {
            return Sample { dir: d, weight: [1.0; 3], prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None };
        }
        let u = rng.next_f32();
        self.boundary(d, n, front, inside_len).choose(u)
    }

    /// Both ways on from the boundary, each with its full weight (for eye
    /// paths that follow both, as Radiance's rpict does).
    fn branches(&self, d: Vec3, n: Vec3, front: bool, inside_len: f32) -> [Option<Sample>; 2] {
        self.boundary(d, n, front, inside_len).branches()
    }
}

/// From outside (`front`) no absorption; from inside, the colour per unit
/// length over `inside_len`.
impl Smooth for Dielectric {
    fn boundary(&self, d: Vec3, n: Vec3, front: bool, inside_len: f32) -> Boundary {
        let weight = if front { [1.0; 3] } else { self.color.map(|c| c.max(0.0).powf(inside_len)) };
        let (n1, n2) = if front { (1.0, self.n) } else { (self.n, 1.0) };
        Boundary::new(d, n, n1, n2, weight)
    }
}

/// What a smooth boundary between indices `n1` (incident side) and `n2`
/// does to a ray: Fresnel reflectance `f`, the mirror direction and the
/// refracted one (none past the critical angle); `weight` is the
/// absorption along the segment that ended there. Shared by dielectric
/// and interface.
pub(super) struct Boundary {
    weight: Rgb,
    f: f32,
    reflected: Vec3,
    refracted: Option<Vec3>,
    n2: f32,
}

impl Boundary {
    pub(super) fn new(d: Vec3, n: Vec3, n1: f32, n2: f32, weight: Rgb) -> Boundary {
        let d0 = d.normalize();
        let f = fresnel(-d0.dot(n), n1, n2);
        Boundary { weight, f, reflected: reflect(d0, n), refracted: refract(d0, n, n1 / n2), n2 }
    }

    /// One way on, picked by the uniform number `u` with Fresnel's odds;
    /// total internal reflection always reflects.
    pub(super) fn choose(&self, u: f32) -> Sample {
        let (dir, lobe, medium) = match self.refracted {
            Some(t) if u >= self.f => (t, Lobe::SpecularTransmission, Some(self.n2)),
            _ => (self.reflected, Lobe::SpecularReflection, None),
        };
        Sample { dir, weight: self.weight, prob: 1.0, lobe, delta: true, medium }
    }

    /// Reflection and refraction, each weighted by its Fresnel share.
    pub(super) fn branches(&self) -> [Option<Sample>; 2] {
        let Some(t) = self.refracted else { return [Some(self.choose(0.0)), None] };
        let part = |k: f32| self.weight.map(|w| w * k);
        let reflected = Sample { dir: self.reflected, weight: part(self.f), prob: 1.0, lobe: Lobe::SpecularReflection, delta: true, medium: None };
        let refracted = Sample { dir: t, weight: part(1.0 - self.f), prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: Some(self.n2) };
        [(self.f > 0.0).then_some(reflected), (self.f < 1.0).then_some(refracted)]
    }
}
