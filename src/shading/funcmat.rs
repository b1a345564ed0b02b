//! Radiance `plasfunc`, `metfunc` and `transfunc`, and `plasdata`,
//! `metdata` and `transdata` (m_brdf.c): Lambertian reflection and
//! transmission plus a highlight whose BRDF f is a function of the scene's
//! function language, evaluated per hit and direction (for the *data
//! types, of the value interpolated from a data file).
//!
//! | parameter | meaning |
//! |---|---|
//! | `func funcfile [transform]` (strings) | f(x, y, z[, ω]) of the direction to the light in the function's frame |
//! | `func datafile funcfile x1 … xn [transform]` (*data) | f = func(v, x, y, z, ω) of the value v of the n-dimensional data at the coordinates x1(x, y, z, ω) … xn(…) |
//! | `red green blue` | colour C (times the pattern colour) |
//! | `spec` (`rspec`) | s: diffuse reflection is (1 − t − s)·C, the highlight s·f (metfunc: s·C·f) |
//! | `trans tspec` (transfunc) | t = trans·(1 − s) is transmitted, ts = t·tspec of it as tspec·C·f, the rest diffusely |
//!
//! Eye paths see the highlight only towards sources (shadow rays through
//! [`FuncAt::eval`]), as Radiance does: it traces no rays for it. Photons
//! play roulette over the lobes by albedo; the highlight, whose albedo is
//! unknown, is chosen with probability mean(s) (mean(ts) behind) and its
//! direction drawn from a mixture that needs nothing of f: half by cosine
//! on its side, half from Phong lobes cosᵏ of exponents 10, 100, 1000 and
//! 10000 about the mirror direction (behind: straight on), where most
//! functions peak, so a narrow lobe (the corpus's tfunc: widths of
//! 0.02–0.2 rad) is not found by one photon in a hundred with a weight of
//! a hundred. The weight f·cos/pdf is unbiased for any f (the cosine part
//! covers the hemisphere) and unbounded where f·cos exceeds the mixture,
//! as an energy-gaining function allows. The solid angle ω of the fourth
//! argument is 0: photons and shadow rays carry no source size.

use super::patterns::{Chains, PatternContext};
use super::{lambert, mean, scale, Context, Lobe, Mode, Sample};
use crate::base::sampling::{basis, Rng};
use crate::scene::model::FuncKind;
use crate::scene::{ModifierId, Rgb};
use glam::Vec3;
use std::f32::consts::PI;

/// A function material's lobes, kept as their parameters (small: every
/// hit's `Bsdf` carries one by value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuncBrdf {
    /// C: the function's CrP CgP CbP.
    pub color: Rgb,
    spec: f32,
    trans: f32,
    tspec: f32,
    metal: bool,
    pub brdf: ModifierId,
    /// f from data (plasdata, metdata, transdata).
    pub data: bool,
}

impl FuncBrdf {
    /// The lobes of m_brdf2 for colour `c` (already times the pattern).
    pub fn new(c: Rgb, spec: f32, trans: f32, tspec: f32, kind: FuncKind, brdf: ModifierId) -> FuncBrdf {
        FuncBrdf { color: c, spec, trans, tspec, metal: kind.metal(), brdf, data: kind.data() }
    }

    /// The factors of diffuse reflection, diffuse transmission and f for
    /// light in front and behind.
    pub fn lobes(&self) -> [Rgb; 4] {
        let c = self.color;
        let white = [1.0; 3];
        [scale(c, 1.0 - self.trans - self.spec), scale(c, self.trans - self.tspec), scale(if self.metal { c } else { white }, self.spec), scale(c, self.tspec)]
    }

    pub fn diffuse_r(&self) -> Rgb {
        self.lobes()[0]
    }

    pub fn diffuse_t(&self) -> Rgb {
        self.lobes()[1]
    }
}

/// The lobes at one hit, with what the function needs to be evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuncAt<'a> {
    pub m: FuncBrdf,
    pub chains: &'a Chains,
    pub at: PatternContext,
}

impl FuncAt<'_> {
    /// f towards unit `wi` for unit `d` onto the side of normal `n`; values ≤ 1e-6 count as 0 (m_brdf.c's FTINY).
    fn f(&self, d: Vec3, n: Vec3, wi: Vec3) -> f32 {
        let f = if self.m.data {
            let v = self.chains.material(self.m.brdf, &self.at, n, self.m.color, |e| {
                let v = e.data_value(1, wi)?;
                e.call(0, Some(v), wi)
            });
            v.flatten().unwrap_or(0.0) as f32
        } else {
            self.chains.brdf(self.m.brdf, &self.at, n, -d.dot(n), self.m.color, wi)
        };
        if f > 1e-6 {
            f
        } else {
            0.0
        }
    }

    pub fn is_diffuse(&self) -> bool {
        mean(self.m.diffuse_r()) > 0.0 || mean(self.m.diffuse_t()) > 0.0
    }

    /// f·|cos θi| of all lobes towards unit `wi`.
    pub fn eval(&self, d: Vec3, n: Vec3, wi: Vec3) -> Rgb {
        let c = wi.dot(n);
        let (fr, ft) = (lambert::eval(n, wi), lambert::eval(-n, wi));
        let [dr, dt, sr, st] = self.m.lobes();
        let spec = if c > 0.0 { sr } else { st };
        let fs = if mean(spec) > 0.0 && c.abs() > 1e-6 { self.f(d, n, wi) * c.abs() } else { 0.0 };
        [0, 1, 2].map(|k| dr[k] * fr + dt[k] * ft + spec[k] * fs)
    }

    /// Photons: roulette over diffuse reflection (aimed by `ctx.guide`),
    /// diffuse transmission and the highlight in front and behind. Eye paths
    /// and the preview trace nothing from these materials.
    pub fn sample(&self, ctx: &Context, d: Vec3, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        if ctx.mode != Mode::Importance {
            return None;
        }
        let d = d.normalize();
        let u = [rng.next_f32(), rng.next_f32(), rng.next_f32()];
        let lobes = self.m.lobes();
        let p = lobes.map(mean);
        if let Some(guide) = ctx.guide.filter(|_| u[0] < p[0]) {
            if let Some((dir, k)) = guide([u[1], u[2], rng.next_f32()]) {
                let weight = scale(lobes[0], k / p[0]);
                return (k > 0.0).then_some(Sample { dir, weight, prob: 1.0, lobe: Lobe::DiffuseReflection, delta: false, medium: None });
            }
        }
        let mut pick = u[0];
        let i = (0..4).find(|&i| {
            let hit = p[i] > 0.0 && pick < p[i];
            pick -= p[i].max(0.0);
            hit
        })?;
        let side = if i % 2 == 0 { n } else { -n };
        if i < 2 {
            let dir = lambert::sample(side, [u[1], u[2]]);
            let lobe = if i == 0 { Lobe::DiffuseReflection } else { Lobe::DiffuseTransmission };
            return Some(Sample { dir, weight: scale(lobes[i], 1.0 / p[i]), prob: 1.0, lobe, delta: false, medium: None });
        }
        let axis = highlight_axis(d, n, i == 2);
        let dir = mixture_sample(axis, side, rng.next_f32(), [u[1], u[2]]);
        let pdf = mixture_pdf(axis, side, dir);
        if pdf <= 0.0 {
            return None; // a Phong direction below the surface
        }
        let k = self.f(d, n, dir) * dir.dot(side) / pdf;
        let lobe = if i == 2 { Lobe::SpecularReflection } else { Lobe::SpecularTransmission };
        (k > 0.0).then_some(Sample { dir, weight: scale(lobes[i], k / p[i]), prob: 1.0, lobe, delta: false, medium: None })
    }

    /// The sampling density of photon roulette at `wi`, for unit `d`,
    /// highlight samples where f is 0 (absorbed) left out (tests).
    #[cfg(test)]
    pub fn importance_pdf(&self, d: Vec3, n: Vec3, wi: Vec3) -> f32 {
        let p = self.m.lobes().map(mean);
        let d = d.normalize();
        let f = self.f(d, n, wi) > 0.0;
        let highlight = |i: usize, side: Vec3| if f && p[i] > 0.0 { p[i] * mixture_pdf(highlight_axis(d, n, i == 2), side, wi) } else { 0.0 };
        p[0] * lambert::eval(n, wi) + p[1] * lambert::eval(-n, wi) + highlight(2, n) + highlight(3, -n)
    }
}

/// Exponents of the Phong lobes photons draw highlights from (half of the
/// mixture, an eighth each; lobes about 0.4, 0.14, 0.045 and 0.014 rad wide).
const PHONG: [f32; 4] = [10.0, 100.0, 1000.0, 10000.0];

/// Where a highlight is looked for: the mirror direction of unit `d` about
/// `n` (on d's side), or straight on behind.
fn highlight_axis(d: Vec3, n: Vec3, reflect: bool) -> Vec3 {
    if reflect {
        (d - 2.0 * d.dot(n) * n).normalize()
    } else {
        d
    }
}

/// A direction of the mixture: by cosine about `side` for `pick` < ½, else
/// from the Phong lobe `pick` falls on about `axis` (maybe below the surface).
fn mixture_sample(axis: Vec3, side: Vec3, pick: f32, u: [f32; 2]) -> Vec3 {
    if pick < 0.5 {
        return lambert::sample(side, u);
    }
    let k = PHONG[(((pick - 0.5) * 8.0) as usize).min(3)];
    let z = u[0].powf(1.0 / (k + 1.0));
    let r = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let (t, b) = basis(axis);
    (t * (r * phi.cos()) + b * (r * phi.sin()) + axis * z).normalize()
}

/// The mixture's density at unit `w`, 0 off the side of `side`.
fn mixture_pdf(axis: Vec3, side: Vec3, w: Vec3) -> f32 {
    if w.dot(side) <= 0.0 {
        return 0.0;
    }
    let c = w.dot(axis).max(0.0) as f64;
    let phong: f64 = PHONG.iter().map(|&k| (k as f64 + 1.0) / (2.0 * std::f64::consts::PI) * c.powf(k as f64)).sum();
    0.5 * lambert::eval(side, w) + (0.125 * phong) as f32
}
