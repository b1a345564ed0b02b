//! The isotropic Ward specular lobe about the mirror direction, sampled
//! through its half vector (tan² θh = −α² ln u, Walter's form).
//!
//! The lobe's f·cos is its reflectance times the density of that sampling,
//! so a sampled direction carries exactly the reflectance (what the tracer
//! has always used); directions sent below the surface are absorbed, as in
//! Radiance. α = 0 is a perfect mirror (a delta lobe).

use super::fresnel::reflect;
use crate::base::sampling::basis;
use glam::Vec3;

/// A direction from the lobe for a ray travelling along `d` onto a surface
/// with normal `n` on the incident side.
pub fn sample(d: Vec3, n: Vec3, alpha: f32, u: [f32; 2]) -> Vec3 {
    if alpha <= 0.0 {
        return reflect(d, n);
    }
    let tan2 = -alpha * alpha * (1.0 - u[0]).max(1e-12).ln();
    let cos_h = 1.0 / (1.0 + tan2).sqrt();
    let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
    let phi = 2.0 * std::f32::consts::PI * u[1];
    let (t, b) = basis(n);
    let h = (t * (sin_h * phi.cos()) + b * (sin_h * phi.sin()) + n * cos_h).normalize();
    reflect(d, h)
}

/// Density (per steradian) of [`sample`] at `wi` for unit `d`, `n`; 0 below
/// the surface and for the mirror (α = 0).
pub fn pdf(d: Vec3, n: Vec3, alpha: f32, wi: Vec3) -> f32 {
    let h = (wi - d).normalize_or_zero();
    let cos_h = h.dot(n);
    if alpha <= 0.0 || wi.dot(n) <= 0.0 || cos_h <= 0.0 {
        return 0.0;
    }
    let tan2 = (1.0 - cos_h * cos_h) / (cos_h * cos_h);
    let a2 = alpha * alpha;
    // Half-vector density exp(−tan²/α²)/(π α² cos³), times dωh/dωi = 1/(4 |wi·h|).
    (-tan2 / a2).exp() / (std::f32::consts::PI * a2 * cos_h.powi(3) * 4.0 * wi.dot(h).abs())
}
