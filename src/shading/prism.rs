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
//! directions (one picked by coefficient, weighted so the sum is kept) and
//! `DxA DyA DzA` read 0, as Radiance gives every ray that does not aim at
//! a virtual source. The surface stores no photons and stops shadow rays.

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
                let norm = sum.max(1.0);
                let i = super::roulette(&[r[0].0 / norm, r[1].0 / norm], rng.next_f32())?;
                (i, norm)
            }
        };
        let dir = r[i].1;
        let lobe = if dir.dot(n) > 0.0 { Lobe::SpecularReflection } else { Lobe::SpecularTransmission };
        let weight = if ctx.mode == Mode::Preview { r[i].0 } else { total };
        Some(Sample { dir, weight: [weight; 3], prob: 1.0, lobe, delta: true, medium: None })
    }
}
