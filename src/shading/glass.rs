//! Radiance `glass`: a thin sheet with Fresnel reflection at both faces and
//! the inter-reflections between them summed (m_glass.c); rays go straight
//! through (the two refractions cancel), so there is no diffuse lobe.
//!
//! | parameter | meaning |
//! |---|---|
//! | `rtn gtn btn` | transmissivity at normal incidence per channel (0.96 for clear glass, about 0.88 transmittance) |
//! | `n` (optional 4th real, default 1.52) | refractive index |

use super::fresnel::reflect;
use super::{mean, Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::Rgb;
use glam::Vec3;

/// A thin glass sheet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Glass {
    /// Transmissivity at normal incidence per channel.
    pub tn: Rgb,
    pub n: f32,
}

/// Radiance's thin-glass reflectance and transmittance (m_glass.c): Fresnel
/// at both faces with the inter-reflections summed, per channel.
pub fn glass_rt(cos_i: f32, tn: Rgb, n: f32) -> (Rgb, Rgb) {
    let cos_i = cos_i.clamp(1e-6, 1.0);
    let cos_t = (1.0 - (1.0 - cos_i * cos_i) / (n * n)).sqrt();
    let r_te = ((cos_i - n * cos_t) / (cos_i + n * cos_t)).powi(2);
    let r_tm = ((1.0 / cos_i - n / cos_t) / (1.0 / cos_i + n / cos_t)).powi(2);
    let mut r = [0.0; 3];
    let mut t = [0.0; 3];
    for c in 0..3 {
        let tau = tn[c].max(0.0).powf(1.0 / cos_t);
        let part = |r1: f32| {
            let d = 1.0 - (r1 * tau).powi(2);
            (r1 * (1.0 + (1.0 - 2.0 * r1) * tau * tau) / d, tau * (1.0 - r1).powi(2) / d)
        };
        let (re, te) = part(r_te);
        let (rm, tm) = part(r_tm);
        r[c] = 0.5 * (re + rm);
        t[c] = 0.5 * (te + tm);
    }
    (r, t)
}

impl Glass {
    /// Reflects or passes straight on, by the sheet's reflectance and
    /// transmittance for a ray along `d` onto normal `n` (incident side).
    /// Photons are absorbed with the rest; eye paths always go on; the
    /// preview only looks through.
    pub fn sample(&self, mode: Mode, d: Vec3, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        let specular = |dir, weight, prob, lobe| Some(Sample { dir, weight, prob, lobe, delta: true, medium: None });
        match mode {
            Mode::Importance => {
                let (r, t) = glass_rt(-d.dot(n), self.tn, self.n);
                let (pr, pt) = (mean(r), mean(t));
                let u = rng.next_f32();
                if u < pr {
                    specular(reflect(d, n), r, pr, Lobe::SpecularReflection)
                } else if u < pr + pt {
                    specular(d, t, pt, Lobe::SpecularTransmission)
                } else {
                    None
                }
            }
            Mode::Radiance => {
                let (r, t) = glass_rt(-d.normalize().dot(n), self.tn, self.n);
                let (pr, pt) = (mean(r), mean(t));
                if pr + pt <= 0.0 {
                    return None;
                }
                if rng.next_f32() * (pr + pt) < pr {
                    specular(reflect(d, n), r.map(|v| v * (pr + pt) / pr), 1.0, Lobe::SpecularReflection)
                } else {
                    specular(d, t.map(|v| v * (pr + pt) / pt), 1.0, Lobe::SpecularTransmission)
                }
            }
            Mode::Preview => specular(d, glass_rt(-d.dot(n), self.tn, self.n).1, 1.0, Lobe::SpecularTransmission),
        }
    }

    /// Reflection and the straight-through ray, each with its full weight
    /// (eye paths that follow both, as Radiance's rpict does).
    pub fn branches(&self, d: Vec3, n: Vec3) -> [Option<Sample>; 2] {
        let (r, t) = glass_rt(-d.normalize().dot(n), self.tn, self.n);
        let specular = |dir, weight: Rgb, lobe| (mean(weight) > 0.0).then_some(Sample { dir, weight, prob: 1.0, lobe, delta: true, medium: None });
        [specular(reflect(d, n), r, Lobe::SpecularReflection), specular(d, t, Lobe::SpecularTransmission)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glass_energy_balance_and_clear_glass_transmittance() {
        // Lossless glass conserves energy: R + T = 1.
        let (r, t) = glass_rt(0.7, [1.0; 3], 1.52);
        assert!((r[0] + t[0] - 1.0).abs() < 1e-4);
        // Radiance's 0.96 transmissivity is ≈ 0.88 transmittance at normal incidence.
        let (_, t) = glass_rt(1.0, [0.96; 3], 1.52);
        assert!((t[0] - 0.884).abs() < 0.005, "{}", t[0]);
    }
}
