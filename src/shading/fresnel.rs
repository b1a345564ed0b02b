//! Specular geometry and Fresnel's law: mirror reflection, Snell refraction
//! and the unpolarised reflectance of a smooth interface.

use glam::Vec3;

/// Reflect `d` about unit normal `n`.
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

/// Refract unit `d` through a surface with unit normal `n` facing the
/// incident side, with relative index `eta` = n_incident / n_transmitted.
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| (d * eta + n * (eta * cos_i - k.sqrt())).normalize())
}

/// Unpolarised Fresnel reflectance between indices n1 (incident) and n2.
pub fn fresnel(cos_i: f32, n1: f32, n2: f32) -> f32 {
    let eta = n1 / n2;
    let sin_t2 = eta * eta * (1.0 - cos_i * cos_i);
    if sin_t2 >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t2).sqrt();
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    0.5 * (rs * rs + rp * rp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_normal_incidence_matches_formula() {
        // ((n-1)/(n+1))² = 0.0426 for n = 1.52.
        assert!((fresnel(1.0, 1.0, 1.52) - 0.04258).abs() < 1e-4);
        assert_eq!(fresnel(0.1, 1.52, 1.0), 1.0); // beyond the critical angle
    }

    #[test]
    fn refraction_obeys_snell() {
        let d = Vec3::new(0.6, 0.0, -0.8);
        let t = refract(d, Vec3::Z, 1.0 / 1.5).unwrap();
        assert!((t.x - 0.6 / 1.5).abs() < 1e-5);
        assert!(refract(Vec3::new(0.9, 0.0, -0.43589).normalize(), Vec3::Z, 1.5).is_none());
    }
}
