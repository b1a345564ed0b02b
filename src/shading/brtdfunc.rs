//! Radiance `BRTDfunc` (m_brdf.c's m_brdf): programmable reflection and
//! transmission.
//!
//! | parameter | meaning |
//! |---|---|
//! | `rrefl grefl brefl` (strings) | expressions: the mirror reflection's colour, per hit |
//! | `rtrns gtrns btrns` (strings) | expressions: the straight-through transmission's colour |
//! | `rbrtd gbrtd bbrtd` (strings) | functions f(x, y, z, ω) of the light direction: the directional-diffuse BRDF/BTDF per channel; `0` for none |
//! | `funcfile transform` (strings) | where they are defined, their frame |
//! | `rfdif gfdif bfdif` | diffuse reflectance seen from the front, times the pattern |
//! | `rbdif gbdif bbdif` | diffuse reflectance seen from the back |
//! | `rtdif gtdif btdif` | diffuse transmittance, both ways |
//!
//! As m_brdf.c, the surface is not turned towards the ray (`Rdot`, `Nx…`
//! keep their signs, the diffuse reflectance is the side's), but `NxP
//! NyP NzP`, `RdotP` face the ray and `CrP CgP CbP` are the pattern colour.
//! The mirror direction is about the perturbed normal; transmission goes
//! straight on (a texture does not bend it here). The directional-diffuse
//! part contributes f·C·|cos θ| with the light on either side (the
//! functions see no colour factor) and counts as 0 where its brightness is
//! ≤ 1e-6, as Radiance.
//!
//! Photons play roulette over the two diffuse lobes and the two delta
//! lobes by albedo, and over the directional-diffuse part on each side
//! with probability (1 − those)/2 (its albedo is unknown), sampled by
//! cosine with weight π·f/p. Eye paths follow the mirror or the
//! transmission (picked by albedo) and gather the diffuse lobes from the
//! photon map; like plasfunc's highlight, the directional-diffuse part is
//! in [`BrtdAt::eval`] only (Radiance computes it towards sources only).
//! Shadow rays are stopped, where Radiance lets them through by the
//! transmission colour.

use super::fresnel::reflect;
use super::patterns::{Chains, PatternContext};
use super::{bright, lambert, mean, scale, times, Context, Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::{ModifierId, Rgb};
use glam::Vec3;
use std::f32::consts::PI;

/// The parts of a BRTDfunc that do not vary over the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brtd {
    /// Diffuse reflectance front, back; diffuse transmittance.
    pub diffuse: [Rgb; 3],
    /// Its [`crate::scene::ModKind::Material`]: 6 expressions, 3 functions.
    pub funcs: ModifierId,
    /// A directional-diffuse function is given (not three `0`).
    pub dd: bool,
}

/// A BRTDfunc at one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrtdAt<'a> {
    pub m: &'a Brtd,
    /// The pattern colour.
    pub pcol: Rgb,
    pub chains: &'a Chains,
    pub at: PatternContext,
}

impl BrtdAt<'_> {
    pub fn diffuse_r(&self, front: bool) -> Rgb {
        times(self.m.diffuse[if front { 0 } else { 1 }], self.pcol)
    }

    pub fn diffuse_t(&self) -> Rgb {
        times(self.m.diffuse[2], self.pcol)
    }

    pub fn is_diffuse(&self, front: bool) -> bool {
        mean(self.diffuse_r(front)) > 0.0 || mean(self.diffuse_t()) > 0.0
    }

    /// The mirror and transmission colours at the hit (`n` the ray-facing
    /// normal); a triple that fails, or a negative value, is 0.
    pub fn specular(&self, n: Vec3) -> [Rgb; 2] {
        let v = self.chains.material(self.m.funcs, &self.at, n, self.pcol, |e| {
            [0, 3].map(|k| match [e.expr(k), e.expr(k + 1), e.expr(k + 2)] {
                [Some(r), Some(g), Some(b)] => [r, g, b].map(|x| x.max(0.0) as f32),
                _ => [0.0; 3],
            })
        });
        v.unwrap_or([[0.0; 3]; 2])
    }

    /// The directional-diffuse colour f towards unit `wi`.
    fn dd(&self, n: Vec3, wi: Vec3) -> Rgb {
        if !self.m.dd {
            return [0.0; 3];
        }
        let v = self.chains.material(self.m.funcs, &self.at, n, self.pcol, |e| {
            match [0, 1, 2].map(|i| e.call(i, None, wi)) {
                [Some(r), Some(g), Some(b)] => [r as f32, g as f32, b as f32],
                _ => [0.0; 3],
            }
        });
        let c = v.unwrap_or([0.0; 3]);
        if bright(c) > 1e-6 {
            c
        } else {
            [0.0; 3]
        }
    }

    /// f·|cos θi| of the non-delta parts towards unit `wi` (`n` faces the ray).
    pub fn eval(&self, front: bool, n: Vec3, wi: Vec3) -> Rgb {
        let c = wi.dot(n);
        if c.abs() <= 1e-6 {
            return [0.0; 3];
        }
        let (dr, dt) = (self.diffuse_r(front), self.diffuse_t());
        let (fr, ft) = (lambert::eval(n, wi), lambert::eval(-n, wi));
        let f = self.dd(n, wi);
        [0, 1, 2].map(|k| dr[k] * fr + dt[k] * ft + f[k] * c.abs())
    }

    /// The scattering of `ctx.mode` for a ray along `d` (see the module doc).
    pub fn sample(&self, ctx: &Context, front: bool, d: Vec3, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        let d = d.normalize();
        let [refl, trans] = self.specular(n);
        let mirror = |w: Rgb| Sample { dir: reflect(d, n).normalize(), weight: w, prob: 1.0, lobe: Lobe::SpecularReflection, delta: true, medium: None };
        let through = |w: Rgb| Sample { dir: d, weight: w, prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None };
        match ctx.mode {
            Mode::Preview => (mean(refl) > 0.0).then(|| mirror(refl)),
            Mode::Radiance => {
                let (pr, pt) = (mean(refl), mean(trans));
                if pr + pt <= 0.0 {
                    return None;
                }
                Some(if rng.next_f32() * (pr + pt) < pr { mirror(scale(refl, (pr + pt) / pr)) } else { through(scale(trans, (pr + pt) / pt)) })
            }
            Mode::Importance => {
                let u = [rng.next_f32(), rng.next_f32(), rng.next_f32()];
                let (dr, dt) = (self.diffuse_r(front), self.diffuse_t());
                let known = [dr, dt, refl, trans].map(|c| mean(c).max(0.0));
                let sum: f32 = known.iter().sum();
                // The directional-diffuse part, if any, on each side.
                let q = if self.m.dd { (1.0 - sum).max(0.1) * 0.5 } else { 0.0 };
                let norm = (sum + 2.0 * q).max(1.0);
                let p = [known[0], known[1], known[2], known[3], q, q].map(|x| x / norm);
                if let Some(guide) = ctx.guide.filter(|_| u[0] < p[0]) {
                    if let Some((dir, k)) = guide([u[1], u[2], rng.next_f32()]) {
                        let weight = scale(dr, k / p[0]);
                        return (k > 0.0).then_some(Sample { dir, weight, prob: 1.0, lobe: Lobe::DiffuseReflection, delta: false, medium: None });
                    }
                }
                let i = super::roulette(&p, u[0])?;
                let v = [u[1], u[2]];
                let s = match i {
                    0 => Sample { dir: lambert::sample(n, v), weight: dr, prob: 1.0, lobe: Lobe::DiffuseReflection, delta: false, medium: None },
                    1 => Sample { dir: lambert::sample(-n, v), weight: dt, prob: 1.0, lobe: Lobe::DiffuseTransmission, delta: false, medium: None },
                    2 => mirror(refl),
                    3 => through(trans),
                    _ => {
                        let side = if i == 4 { n } else { -n };
                        let dir = lambert::sample(side, v);
                        // f cos / (cos / π).
                        let weight = scale(self.dd(n, dir), PI);
                        let lobe = if i == 4 { Lobe::SpecularReflection } else { Lobe::SpecularTransmission };
                        Sample { dir, weight, prob: 1.0, lobe, delta: false, medium: None }
                    }
                };
                (mean(s.weight) > 0.0).then_some(Sample { weight: scale(s.weight, 1.0 / p[i]), ..s })
            }
        }
    }

    /// The density of photon roulette's non-delta choices at `wi`, absorbed ones left out (tests).
    #[cfg(test)]
    pub fn importance_pdf(&self, front: bool, n: Vec3, wi: Vec3) -> f32 {
        let [refl, trans] = self.specular(n);
        let known = [self.diffuse_r(front), self.diffuse_t(), refl, trans].map(|c| mean(c).max(0.0));
        let sum: f32 = known.iter().sum();
        let q = if self.m.dd { (1.0 - sum).max(0.1) * 0.5 } else { 0.0 };
        let norm = (sum + 2.0 * q).max(1.0);
        // Directional-diffuse samples where f is 0 are absorbed.
        let q = if mean(self.dd(n, wi)) > 0.0 { q } else { 0.0 };
        ((known[0] + q) * lambert::eval(n, wi) + (known[1] + q) * lambert::eval(-n, wi)) / norm
    }
}
