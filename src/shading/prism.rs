//! Radiance `prism1` and `prism2` (m_direct.c): light redirected into
//! directions that functions give.
//!
//! | parameter | meaning |
//! |---|---|
//! | `coef dx dy dz` (strings) | expressions: the redirected fraction (grey) and its direction in the function's frame |
//! | `coef2 dx2 dy2 dz2` (prism2) | the second redirection |
//! | `funcfile transform` (strings) | where the names are defined, their frame |
//! | `A1 …` | arguments to the functions |
//!
//! The direction need not be unit and may lie on either side of the
//! surface; a failed expression or a zero direction drops that
//! redirection (Radiance's compute error), as does a coefficient ≤ 0.
//! Radiance also builds virtual light sources through these surfaces for
//! its direct calculation, where `DxA DyA DzA` aim at the source; here
//! nothing is virtual: photons and eye paths follow the redirected
//! directions and `DxA DyA DzA` read 0, as Radiance gives every ray that
//! does not aim at a virtual source. The surface stores no photons and
//! stops shadow rays.
//!
//! The coefficient is a ratio of radiances (m_direct.c: an eye ray's value
//! is coef × the value along its redirection), so an eye path picks a
//! redirection by coefficient, weighted by their sum, while a photon's
//! weight is the coefficient times |cos θout| dωout / (|cos θin| dωin),
//! the flux that rule carries (dωout/dωin from the functions themselves).
//! Radiance's virtual sources, with `-dj 0` shadow rays to their centres,
//! count the relayed source's whole solid angle instead (dωout = dωin).

use super::patterns::{Chains, PatternContext};
use super::{Context, Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::ModifierId;
use glam::Vec3;

/// A prism material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prism {
    /// Its [`crate::scene::ModKind::Material`]: 4 or 8 expressions.
    pub funcs: ModifierId,
    pub two: bool,
}

/// A prism at one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrismAt<'a> {
    pub m: Prism,
    pub chains: &'a Chains,
    pub at: PatternContext,
}

impl PrismAt<'_> {
    /// The redirections' coefficients (0: none) and unit world directions,
    /// `n` the normal facing the ray.
    pub fn redirect(&self, n: Vec3) -> [(f32, Vec3); 2] {
        let count = if self.m.two { 2 } else { 1 };
        let v = self.chains.material(self.m.funcs, &self.at, n, [1.0; 3], |e| {
            let mut out = [(0.0, Vec3::ZERO); 2];
            for (k, o) in out.iter_mut().enumerate().take(count) {
                let b = 4 * k;
                if let [Some(c), Some(x), Some(y), Some(z)] = [e.expr(b), e.expr(b + 1), e.expr(b + 2), e.expr(b + 3)] {
                    if let Some(d) = e.to_world([x, y, z]).try_normalize() {
                        *o = ((c as f32).max(0.0), d);
                    }
                }
            }
            out
        });
        v.unwrap_or([(0.0, Vec3::ZERO); 2])
    }

    /// The photons' weights: the coefficients times the change of
    /// projected solid angle, |cos θout| dωout / (|cos θin| dωin), so that
    /// photons carry the flux of Radiance's radiance rule (L along the
    /// eye ray = coef × L along its redirection; the coefficient alone
    /// would be a fraction of flux). dωout/dωin by finite differences of
    /// the functions around the photon's direction; 0 where they fail.
    fn photon_weights(&self, n: Vec3, r: [(f32, Vec3); 2]) -> [f32; 2] {
        // The functions are in f64; the step in f32 directions keeps ~1e-4.
        const H: f32 = 1e-3;
        let d = self.at.d;
        let cos_in = d.dot(n).abs();
        if cos_in <= 0.0 {
            return [0.0; 2];
        }
        let a = d.any_orthonormal_vector();
        let turned = |t: Vec3, s: f32| PrismAt { at: PatternContext { d: (d + s * t).normalize(), ..self.at }, ..*self }.redirect(n);
        // Each redirection's derivative along `t`, from the side where it holds.
        let derivative = |t: Vec3| -> [Option<Vec3>; 2] {
            let ahead = turned(t, H);
            let mut behind = None;
            [0, 1].map(|k| {
                let (c, q) = r[k];
                if c <= 0.0 {
                    return None;
                }
                if ahead[k].0 > 0.0 {
                    return Some((ahead[k].1 - q) / H);
                }
                let b = *behind.get_or_insert_with(|| turned(t, -H));
                (b[k].0 > 0.0).then(|| (q - b[k].1) / H)
            })
        };
        let (da, db) = (derivative(a), derivative(d.cross(a)));
        [0, 1].map(|k| match (da[k], db[k]) {
            (Some(u), Some(v)) => {
                let w = r[k].0 * r[k].1.dot(n).abs() / cos_in * u.cross(v).length();
                if w.is_finite() { w } else { 0.0 }
            }
            _ => 0.0,
        })
    }

    /// One redirection, picked by coefficient: photons by roulette (the
    /// rest is absorbed where the coefficients sum below 1), eye paths
    /// always (weighted by the sum), the preview the larger.
    pub fn sample(&self, ctx: &Context, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        let r = self.redirect(n);
        let sum = r[0].0 + r[1].0;
        if sum <= 0.0 {
            return None;
        }
        let (i, total) = match ctx.mode {
            Mode::Preview => (usize::from(r[1].0 > r[0].0), r[0].0.max(r[1].0)),
            Mode::Radiance => (usize::from(rng.next_f32() * sum >= r[0].0), sum),
            Mode::Importance => {
                let w = self.photon_weights(n, r);
                let norm = (w[0] + w[1]).max(1.0);
                let i = super::roulette(&[w[0] / norm, w[1] / norm], rng.next_f32())?;
                (i, norm)
            }
        };
        let dir = r[i].1;
        let lobe = if dir.dot(n) > 0.0 { Lobe::SpecularReflection } else { Lobe::SpecularTransmission };
        let weight = if ctx.mode == Mode::Preview { r[i].0 } else { total };
        Some(Sample { dir, weight: [weight; 3], prob: 1.0, lobe, delta: true, medium: None })
    }
}
