//! The Lambertian lobe: f = ρ/π, sampled by cosine about the normal of the
//! side it scatters to (the incident side for reflection, the other for
//! diffuse transmission).

use crate::base::sampling::cosine_hemisphere;
use glam::Vec3;

/// A cosine-distributed direction about `n` (the side it scatters to).
#[inline]
pub fn sample(n: Vec3, u: [f32; 2]) -> Vec3 {
    cosine_hemisphere(n, u)
}

/// f·cos θ per unit reflectance towards `wi`: cos θ / π on `n`'s side, else 0.
#[inline]
pub fn eval(n: Vec3, wi: Vec3) -> f32 {
    wi.dot(n).max(0.0) * std::f32::consts::FRAC_1_PI
}
