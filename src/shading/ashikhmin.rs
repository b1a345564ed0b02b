//! Radiance `ashik2` (ashikhmin.c): the Ashikhmin–Shirley anisotropic
//! Phong model, as Radiance evaluates it.
//!
//! | parameter | meaning |
//! |---|---|
//! | `ux uy uz` (strings) | orientation: u is this vector projected onto the surface plane, v = n × u |
//! | `funcfile [transform]` (strings) | where the names in `ux uy uz` are defined, and their transform |
//! | `dred dgrn dblu` | diffuse reflectance ρd |
//! | `sred sgrn sblu` | specular reflectance ρs at normal incidence |
//! | `u-power v-power` | Phong exponents nu, nv along u and v |
//!
//! With ωo towards the viewer and h the unit half vector:
//! specular colour ρs' = ρs + (1 − ρs)(1 − cos θo)⁵ (Schlick);
//! f_s = ρs' √((nu+1)(nv+1)) (n·h)^((nu (h·u)² + nv (h·v)²)/(1 − (n·h)²)) / (8π (ωi·h) max(cos θi, cos θo));
//! f_d = ρd (1 − (1 − cos θi)⁵)/π. The highlight is sampled as Ashikhmin
//! and Shirley's paper and ashikhmin.c (tan φ = √((nu+1)/(nv+1)) tan 2πξ₁,
//! cos θh = ξ₂^(1/(nu cos²φ + nv sin²φ + 1))), whose density is exactly
//! normalised, so a sample weighs ρs' cos θi / max(cos θi, cos θo); the
//! diffuse part by cosine, weighing ρd (1 − (1 − cos θi)⁵). Photon maps
//! and gathering use ρd as the diffuse reflectance, as Radiance's ambient
//! calculation does. A zero projection of the orientation takes any
//! tangent and the harmonic mean power (getacoords_as).

use super::aniso::frame;
use super::fresnel::reflect;
use super::{lambert, mean, scale, Context, Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::Rgb;
use glam::Vec3;
use std::f32::consts::PI;

/// An `ashik2` surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ashikhmin {
    pub diffuse: Rgb,
    pub spec: Rgb,
    /// nu, nv.
    pub power: [f32; 2],
    /// The orientation vector in world space.
    pub orient: Vec3,
}

/// (1 − c)⁵, Schlick's factor.
fn schlick(c: f32) -> f32 {
    (1.0 - c).clamp(0.0, 1.0).powi(5)
}

/// The frame at one hit.
struct Frame {
    n: Vec3,
    u: Vec3,
    v: Vec3,
    power: [f32; 2],
}

impl Ashikhmin {
    fn frame(&self, n: Vec3) -> Frame {
        let (u, v, _) = frame(self.orient, n, [1.0, 1.0]);
        let [nu, nv] = self.power;
        let degenerate = n.cross(self.orient).length_squared() <= 1e-12 * self.orient.length_squared().max(1e-30);
        let power = if degenerate {
            let m = 2.0 / (1.0 / (nu + 1e-5) + 1.0 / (nv + 1e-5));
            [m, m]
        } else {
            self.power
        };
        Frame { n, u, v, power }
    }

    /// The specular colour for a ray arriving at cosine `cos_o` (Schlick).
    fn spec_color(&self, cos_o: f32) -> Rgb {
        let f = schlick(cos_o.max(0.001));
        self.spec.map(|s| s + (1.0 - s) * f)
    }

    pub fn is_diffuse(&self) -> bool {
        mean(self.diffuse) > 0.0
    }

    /// The probabilities of the diffuse and specular lobes for photons.
    fn probs(&self, cos_o: f32) -> [f32; 2] {
        let p = [mean(self.diffuse), mean(self.spec_color(cos_o))];
        let k = 1.0 / (p[0] + p[1]).max(1.0);
        [p[0] * k, p[1] * k]
    }

    fn sample_spec(&self, f: &Frame, d: Vec3, u: [f32; 2], c: Rgb) -> Option<Sample> {
        let [nu, nv] = f.power;
        let a = 2.0 * PI * u[0];
        let (cp, sp) = ((nv + 1.0).sqrt() * a.cos(), (nu + 1.0).sqrt() * a.sin());
        let l = (cp * cp + sp * sp).sqrt();
        let (cp, sp) = (cp / l, sp / l);
        let cos_h = (1.0 - u[1]).powf(1.0 / (nu * cp * cp + nv * sp * sp + 1.0));
        if cos_h <= 1e-6 {
            return None;
        }
        let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
        let h = f.u * (cp * sin_h) + f.v * (sp * sin_h) + f.n * cos_h;
        let wi = reflect(d, h).normalize();
        let cos_i = wi.dot(f.n);
        if cos_i <= 0.0 {
            return None;
        }
        let k = cos_i / cos_i.max((-d.dot(f.n)).max(0.001));
        Some(Sample { dir: wi, weight: scale(c, k), prob: 1.0, lobe: Lobe::SpecularReflection, delta: false, medium: None })
    }

    /// f_s·cos θi per unit ρs'.
    fn spec_eval(f: &Frame, d: Vec3, wi: Vec3) -> f32 {
        let cos_i = wi.dot(f.n);
        if cos_i <= 0.0 {
            return 0.0;
        }
        let h = (wi - d).normalize();
        let (hu, hv, hn) = (h.dot(f.u), h.dot(f.v), h.dot(f.n));
        let [nu, nv] = f.power;
        let s2 = 1.0 - hn * hn;
        let lobe = if s2 > 1e-9 { hn.max(0.0).powf((nu * hu * hu + nv * hv * hv) / s2) } else { 1.0 };
        let cos_o = (-d.dot(f.n)).max(0.001);
        ((nu + 1.0) * (nv + 1.0)).sqrt() * lobe / (8.0 * PI * wi.dot(h) * cos_i.max(cos_o)) * cos_i
    }

    /// Photons: roulette between the two lobes by albedo (diffuse aimed by
    /// `ctx.guide`); eye paths: the highlight; preview: the mirror direction.
    pub fn sample(&self, ctx: &Context, d: Vec3, n: Vec3, rng: &mut Rng) -> Option<Sample> {
        let d = d.normalize();
        let cos_o = -d.dot(n);
        let f = self.frame(n);
        let sc = self.spec_color(cos_o);
        match ctx.mode {
            Mode::Importance => {
                let u = [rng.next_f32(), rng.next_f32(), rng.next_f32()];
                let p = self.probs(cos_o);
                if u[0] < p[0] {
                    let diffuse = |dir: Vec3, k: f32| {
                        let c = scale(self.diffuse, k * (1.0 - schlick(dir.dot(n))) / p[0]);
                        Sample { dir, weight: c, prob: 1.0, lobe: Lobe::DiffuseReflection, delta: false, medium: None }
                    };
                    if let Some((dir, k)) = ctx.guide.and_then(|g| g([u[1], u[2], rng.next_f32()])) {
                        return (k > 0.0).then(|| diffuse(dir, k));
                    }
                    Some(diffuse(lambert::sample(n, [u[1], u[2]]), 1.0))
                } else if u[0] < p[0] + p[1] {
                    self.sample_spec(&f, d, [u[1], u[2]], scale(sc, 1.0 / p[1]))
                } else {
                    None
                }
            }
            Mode::Radiance => (mean(self.spec) > 0.0).then(|| self.sample_spec(&f, d, [rng.next_f32(), rng.next_f32()], sc)).flatten(),
            Mode::Preview => (mean(self.spec) > 0.0).then(|| Sample {
                dir: reflect(d, n),
                weight: sc,
                prob: 1.0,
                lobe: Lobe::SpecularReflection,
                delta: true,
                medium: None,
            }),
        }
    }

    /// f·cos θi towards unit `wi` for unit `d` onto the surface.
    pub fn eval(&self, d: Vec3, n: Vec3, wi: Vec3) -> Rgb {
        let cos_i = wi.dot(n);
        if cos_i <= 0.0 {
            return [0.0; 3];
        }
        let f = self.frame(n);
        let fd = lambert::eval(n, wi) * (1.0 - schlick(cos_i));
        let sc = self.spec_color(-d.dot(n));
        let fs = if mean(self.spec) > 0.0 { Self::spec_eval(&f, d, wi) } else { 0.0 };
        [0, 1, 2].map(|c| self.diffuse[c] * fd + sc[c] * fs)
    }

    /// The density photon roulette samples `wi` with (tests: χ² against it).
    #[cfg(test)]
    pub fn importance_pdf(&self, d: Vec3, n: Vec3, wi: Vec3) -> f32 {
        let f = self.frame(n);
        let p = self.probs(-d.dot(n));
        let cos_i = wi.dot(n);
        if cos_i <= 0.0 {
            return 0.0;
        }
        let h = (wi - d).normalize();
        let (hu, hv, hn) = (h.dot(f.u), h.dot(f.v), h.dot(f.n));
        let [nu, nv] = f.power;
        let s2 = 1.0 - hn * hn;
        let e = if s2 > 1e-9 { (nu * hu * hu + nv * hv * hv) / s2 } else { 0.0 };
        let ph = ((nu + 1.0) * (nv + 1.0)).sqrt() / (2.0 * PI) * hn.max(0.0).powf(e);
        p[0] * lambert::eval(n, wi) + p[1] * ph / (4.0 * wi.dot(h))
    }
}
