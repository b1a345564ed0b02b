//! The four-lobe surface of Radiance's `plastic`, `metal`, `trans` and
//! `mirror`: diffuse reflection and transmission (Lambertian), specular
//! reflection (Ward, α = `rough`) and unrefracted specular transmission
//! (a delta lobe straight through).
//!
//! How a lobe is chosen depends on the transport mode (see [`Mode`]):
//! photons play Russian roulette over all four by albedo (absorption ends
//! them), eye paths follow one specular lobe picked by albedo (the photon map
//! stands for the diffuse ones), and the preview follows the mirror
//! direction of the specular reflection.

use super::fresnel::reflect;
use super::{lambert, mean, scale, ward, Context, Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::Rgb;
use glam::Vec3;

/// The per-lobe reflectances of an opaque or translucent surface.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lobes {
    pub diffuse_r: Rgb,
    pub diffuse_t: Rgb,
    pub spec_r: Rgb,
    pub spec_t: Rgb,
    /// Ward roughness α of the specular lobes (0 = perfect mirror).
    pub rough: f32,
}

impl Lobes {
    /// True where photons are stored and eye paths gather: any diffuse lobe.
    pub fn is_diffuse(&self) -> bool {
        mean(self.diffuse_r) > 0.0 || mean(self.diffuse_t) > 0.0
    }

    /// Photon roulette over the four lobes with the uniform numbers `u`:
    /// `u[0]` picks a lobe by albedo (none: absorbed, `None`), the others
    /// sample it. `d` travels onto the surface, `n` faces it.
    #[inline]
    fn roulette(&self, d: Vec3, n: Vec3, u: [f32; 3]) -> Option<Sample> {
        let lobes = [self.diffuse_r, self.diffuse_t, self.spec_r, self.spec_t];
        let p = lobes.map(mean);
        let mut pick = u[0];
        for (i, (&c, &pi)) in lobes.iter().zip(&p).enumerate() {
            if pi <= 0.0 {
                continue;
            }
            if pick >= pi {
                pick -= pi;
                continue;
            }
            let weight = scale(c, 1.0 / pi);
            let v = [u[1], u[2]];
            let (dir, lobe) = match i {
                0 => (lambert::sample(n, v), Lobe::DiffuseReflection),
                1 => (lambert::sample(-n, v), Lobe::DiffuseTransmission),
                2 => (ward::sample(d, n, self.rough, v), Lobe::SpecularReflection),
                _ => (d, Lobe::SpecularTransmission),
            };
            // A rough lobe can send the ray below the surface: absorb it, as Radiance does.
            if (dir.dot(n) > 0.0) == lobe.transmits() {
                return None;
            }
            let delta = i == 3 || (i == 2 && self.rough <= 0.0);
            let weight = if i == 2 && !delta { scale(weight, ward::weight(d.normalize(), n, dir)) } else { weight };
            return Some(Sample { dir, weight, prob: 1.0, lobe, delta, medium: None });
        }
        None
    }

    /// One specular lobe for an eye path, picked by albedo from `rng`
    /// (`None`: no specular lobe, or a rough one sent the ray below).
    fn follow_specular(&self, d: Vec3, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        let (pr, pt) = (mean(self.spec_r), mean(self.spec_t));
        if pr + pt <= 0.0 {
            return None;
        }
        if rng.next_f32() * (pr + pt) < pr {
            let dir = if self.rough > 0.0 {
                let d = d.normalize();
                let dir = ward::sample(d, n, self.rough, [rng.next_f32(), rng.next_f32()]);
                (dir.dot(n) > 0.0).then_some(dir)?
            } else {
                reflect(d, n)
            };
            let w = if self.rough > 0.0 { ward::weight(d.normalize(), n, dir) } else { 1.0 };
            let weight = self.spec_r.map(|v| v * w * (pr + pt) / pr);
            Some(Sample { dir, weight, prob: 1.0, lobe: Lobe::SpecularReflection, delta: self.rough <= 0.0, medium: None })
        } else {
            let weight = self.spec_t.map(|v| v * (pr + pt) / pt);
            Some(Sample { dir: d, weight, prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None })
        }
    }

    /// The scattering of `ctx.mode`. Photons may have their diffuse
    /// reflection aimed by `ctx.guide` (photon ports), with the lobe picked as usual.
    #[inline]
    pub fn sample(&self, ctx: &Context, d: Vec3, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        match ctx.mode {
            Mode::Importance => {
                let u = [rng.next_f32(), rng.next_f32(), rng.next_f32()];
                let p_diffuse = mean(self.diffuse_r);
                let guided = match ctx.guide {
                    Some(guide) if u[0] < p_diffuse => guide([u[1], u[2], rng.next_f32()]),
                    _ => None,
                };
                match guided {
                    Some((_, 0.0)) => None,
                    Some((dir, k)) => {
                        let weight = self.diffuse_r.map(|c| c / p_diffuse * k);
                        Some(Sample { dir, weight, prob: 1.0, lobe: Lobe::DiffuseReflection, delta: false, medium: None })
                    }
                    None => self.roulette(d, n, u),
                }
            }
            Mode::Radiance => self.follow_specular(d, n, rng),
            Mode::Preview => preview_reflection(self.spec_r, d, n),
        }
    }

    /// f·cos θi of the non-delta lobes towards `wi`, for unit `d` onto the surface.
    pub fn eval(&self, d: Vec3, n: Vec3, wi: Vec3) -> Rgb {
        let (fr, ft) = (lambert::eval(n, wi), lambert::eval(-n, wi));
        let fs = ward::eval(d, n, self.rough, wi);
        [0, 1, 2].map(|c| self.diffuse_r[c] * fr + self.diffuse_t[c] * ft + self.spec_r[c] * fs)
    }
}

/// The preview's deterministic mirror reflection of a surface with specular
/// reflectance `spec_r` (none without one).
pub(super) fn preview_reflection(spec_r: Rgb, d: Vec3, n: Vec3) -> Option<Sample> {
    (mean(spec_r) > 0.0).then(|| Sample { dir: reflect(d, n), weight: spec_r, prob: 1.0, lobe: Lobe::SpecularReflection, delta: true, medium: None })
}
