//! Radiance's `BSDF` and `aBSDF` materials: scattering from an LBNL BSDF
//! file (read by `scene::bsdf`), in the local frame of the surface normal
//! (z) and the material's up vector (y: the part of up across the normal;
//! x = up × normal, as bsdf.c's `SDcompXform`).
//!
//! As Radiance (bsdf.c, m_bsdf.c, pmapmat.c): the file's Klems matrices or
//! tensor trees lose their smallest value as a Lambertian part (per side),
//! the material's reals add diffuse reflection (front, back) and
//! transmission, and the rest is the non-diffuse part. A missing
//! transmission side borrows the other's. The normal is not turned to the
//! ray: front (+z) and back may differ.
//!
//! | mode | what happens |
//! |---|---|
//! | photons | roulette over diffuse reflection, diffuse transmission, non-diffuse reflection and transmission by albedo (pmapmat.c's `bsdfPhotonScatter`); stored where a diffuse part exists |
//! | eye paths | the photon map stands for the diffuse parts; the path follows the non-diffuse reflection or transmission, picked by albedo |
//! | preview | only the diffuse parts show (an aBSDF's through part is followed) |
//!
//! `aBSDF`: the peak of the transmission straight through (found as
//! m_bsdf.c's `compute_through`) is, for eye paths, a delta lobe along the
//! ray, and scattered transmission samples within the finest cell of it are
//! left out; photons sample the whole BSDF, as Radiance's photon map does.
//!
//! Files: `klems.rs` (matrices), `tensor.rs` (trees). Approximations are
//! listed in docs/materials.md.

pub mod klems;
pub mod tensor;

use super::{lambert, mean, scale, Context, Lobe, Mode, Sample};
use crate::base::sampling::Rng;
use crate::scene::bsdf::{BsdfFile, Distribution};
use crate::scene::Rgb;
use glam::{DVec3, Vec3};
use klems::{Klems, BI, BO, FI, FO};
use tensor::{Kind, Tree};

/// Radiance's CIE XYZ → RGB (its standard primaries, equal-energy white).
const XYZ_TO_RGB: [[f32; 3]; 3] = [
    [2.565_313, -1.166_85, -0.398_463],
    [-1.022_108, 1.978_287, 0.043_822],
    [0.074_724, -0.251_940, 1.177_215],
];

/// CIE Y of a Radiance RGB.
pub fn luminance(c: Rgb) -> f32 {
    0.265_106 * c[0] + 0.670_106 * c[1] + 0.064_788 * c[2]
}

/// RGB of CIE XYZ, negative parts clipped.
pub fn xyz_to_rgb(xyz: [f32; 3]) -> Rgb {
    XYZ_TO_RGB.map(|r| (r[0] * xyz[0] + r[1] * xyz[1] + r[2] * xyz[2]).max(0.0))
}

/// RGB of CIE Y and u′ v′.
pub fn yuv_to_rgb(y: f32, u: f32, v: f32) -> Rgb {
    let d = 6.0 * u - 16.0 * v + 12.0;
    if d <= 0.0 || v <= 0.0 {
        return [y; 3];
    }
    let (cx, cy) = (9.0 * u / d, 4.0 * v / d);
    xyz_to_rgb([cx / cy * y, y, (1.0 - cx - cy) / cy * y])
}

/// One side's non-diffuse part.
#[derive(Clone, Debug, PartialEq)]
enum Part {
    Klems(Klems),
    Tree(Tree),
}

impl Part {
    fn eval(&self, wi: [f64; 3], wo: [f64; 3]) -> Rgb {
        match self {
            Part::Klems(k) => k.eval(wi, wo),
            Part::Tree(t) => t.eval(wi, wo),
        }
    }

    fn albedo(&self, wi: [f64; 3]) -> f64 {
        match self {
            Part::Klems(k) => k.albedo(wi),
            Part::Tree(t) => t.albedo(wi),
        }
    }

    fn sample(&self, wi: [f64; 3], u: [f64; 3]) -> Option<[f64; 3]> {
        match self {
            Part::Klems(k) => k.sample(wi, u),
            Part::Tree(t) => t.sample(wi, u),
        }
    }

    fn cell_psa(&self, wi: [f64; 3], wo: [f64; 3]) -> f64 {
        match self {
            Part::Klems(k) => k.cell_psa(wi, wo),
            Part::Tree(t) => t.cell_psa(wi, wo),
        }
    }

    fn min_psa(&self) -> f64 {
        match self {
            Part::Klems(k) => k.min_psa(),
            Part::Tree(t) => t.min_psa(),
        }
    }
}

/// Where m_bsdf.c's `compute_through` looks for the peak around the
/// through direction, in units of the finest cell's width.
const THROUGH_OFFSETS: [[f64; 2]; 29] = [
    [0.0, 0.0], [-0.6, 0.0], [0.0, 0.6], [0.0, -0.6], [0.6, 0.0], [-0.6, 0.6], [-0.6, -0.6], [0.6, 0.6], [0.6, -0.6],
    [-1.2, 0.0], [0.0, 1.2], [0.0, -1.2], [1.2, 0.0], [-1.2, 1.2], [-1.2, -1.2], [1.2, 1.2], [1.2, -1.2], [-1.8, 0.0],
    [0.0, 1.8], [0.0, -1.8], [1.8, 0.0], [-1.8, 1.8], [-1.8, -1.8], [1.8, 1.8], [1.8, -1.8], [-2.4, 0.0], [0.0, 2.4],
    [0.0, -2.4], [2.4, 0.0],
];

/// Indices into the four sides.
const RF: usize = 0;
const RB: usize = 1;
const TF: usize = 2;
const TB: usize = 3;

/// A loaded `BSDF` or `aBSDF` material.
#[derive(Clone, Debug, PartialEq)]
pub struct BsdfMaterial {
    /// Non-diffuse parts: front and back reflection, transmission from the front and from the back.
    parts: [Option<Part>; 4],
    /// Lambertian reflectance (front, back) and transmittance (from the front, from the back) of the file.
    lamb: [Rgb; 4],
    /// The reals: diffuse reflectance front, back, and diffuse transmittance.
    extra: [Rgb; 3],
    up: Vec3,
    /// `aBSDF`: a peak straight through is a delta lobe for eye paths.
    aperture: bool,
}

/// Parts whose largest albedo is at most this are dropped (bsdf.c).
const INSIGNIFICANT: f64 = 0.001;

impl BsdfMaterial {
    /// The material of `file` with up vector `up` and the 0, 3, 6 or 9
    /// reals `extra` (diffuse reflectance front, back, transmittance).
    pub fn new(file: &BsdfFile, up: Vec3, extra: &[f32], aperture: bool) -> BsdfMaterial {
        let mut parts: [Option<Part>; 4] = Default::default();
        let mut lamb = [[0.0; 3]; 4];
        match &file.data {
            Distribution::Klems(s) => {
                for (k, (m, mirrors)) in [(&s.rf, (FI, FO)), (&s.rb, (BI, BO)), (&s.tf, (FI, BO)), (&s.tb, (BI, FO))].into_iter().enumerate() {
                    if let Some(m) = m {
                        let (p, l) = Klems::new(m, mirrors.0, mirrors.1);
                        parts[k] = (p.max_albedo() > INSIGNIFICANT).then_some(Part::Klems(p));
                        lamb[k] = l;
                    }
                }
            }
            Distribution::Tree(s) => {
                let kinds = [Kind::FrontReflection, Kind::BackReflection, Kind::FrontTransmission, Kind::BackTransmission];
                for (k, t) in [&s.rf, &s.rb, &s.tf, &s.tb].into_iter().enumerate() {
                    if let Some(t) = t {
                        let (p, l) = Tree::new(t, kinds[k]);
                        parts[k] = (p.max_albedo() > INSIGNIFICANT).then_some(Part::Tree(p));
                        lamb[k] = l;
                    }
                }
            }
        }
        // A missing transmission side borrows the other's Lambertian part.
        let has = |k: usize| match &file.data {
            Distribution::Klems(s) => [s.tf.is_some(), s.tb.is_some()][k - TF],
            Distribution::Tree(s) => [s.tf.is_some(), s.tb.is_some()][k - TF],
        };
        if !has(TF) {
            lamb[TF] = lamb[TB];
        } else if !has(TB) {
            lamb[TB] = lamb[TF];
        }
        let mut e = [[0.0; 3]; 3];
        for (k, c) in extra.chunks_exact(3).take(3).enumerate() {
            e[k] = [c[0], c[1], c[2]];
        }
        BsdfMaterial { parts, lamb, extra: e, up, aperture }
    }

    /// The transmission part for light from the front or back, borrowing the other's.
    fn transmission(&self, from_front: bool) -> Option<&Part> {
        let (a, b) = if from_front { (TF, TB) } else { (TB, TF) };
        self.parts[a].as_ref().or(self.parts[b].as_ref())
    }

    fn reflection(&self, front: bool) -> Option<&Part> {
        self.parts[if front { RF } else { RB }].as_ref()
    }

    /// Diffuse reflectance seen on the front or back: the file's Lambertian part plus the reals'.
    pub fn diffuse_reflectance(&self, front: bool) -> Rgb {
        let (l, e) = if front { (self.lamb[RF], self.extra[0]) } else { (self.lamb[RB], self.extra[1]) };
        [0, 1, 2].map(|c| l[c] + e[c])
    }

    /// Diffuse transmittance at a hit on the front or back (m_bsdf.c: tLambFront on the front).
    pub fn diffuse_transmittance(&self, front: bool) -> Rgb {
        let l = if front { self.lamb[TF] } else { self.lamb[TB] };
        [0, 1, 2].map(|c| l[c] + self.extra[2][c])
    }

    /// The local frame at a hit with geometric normal `ng`: x = up × n, y = n × x
    /// (any perpendicular where up is along the normal, where Radiance refuses).
    fn frame(&self, ng: Vec3) -> [DVec3; 3] {
        let z = ng.as_dvec3().normalize();
        let x = self.up.as_dvec3().cross(z).try_normalize().unwrap_or_else(|| z.any_orthonormal_vector());
        [x, z.cross(x), z]
    }

    /// The BSDF value (1/sr, RGB) between local directions `wi` and `wo` (bsdf.c's SDevalBSDF).
    pub fn value(&self, wi: [f64; 3], wo: [f64; 3]) -> Rgb {
        let front = wi[2] > 0.0;
        let (diffuse, part) = if front == (wo[2] > 0.0) {
            (self.diffuse_reflectance(front), self.reflection(front))
        } else {
            (self.diffuse_transmittance(front), self.transmission(front))
        };
        let p = part.map_or([0.0; 3], |p| p.eval(wi, wo));
        [0, 1, 2].map(|c| diffuse[c] * std::f32::consts::FRAC_1_PI + p[c])
    }

    /// The aBSDF's through part for light from local `v` (m_bsdf.c's
    /// `compute_through`): the BTDF at 29 points about the straight-through
    /// direction, the finest-cell ones that stand out forming the peak
    /// (value × cell size, less the Lambertian part), and the radius² about
    /// the through direction that scattered samples then leave out.
    /// `None` without a clear peak (under 0.05 %, or too little surround).
    pub fn through(&self, v: [f64; 3]) -> Option<(Rgb, f64)> {
        let front = v[2] > 0.0;
        let part = self.transmission(front)?;
        let min_psa = part.min_psa();
        let r = min_psa.sqrt();
        let mut samples = THROUGH_OFFSETS.map(|o| {
            let t = DVec3::new(-v[0] + o[0] * r, -v[1] + o[1] * r, -v[2]).normalize();
            let t = [t.x, t.y, t.z];
            let c = self.value(v, t);
            (luminance(c) as f64, t, c)
        });
        samples.sort_by(|a, b| b.0.total_cmp(&a.0));
        if samples[0].0 <= 1e-6 {
            return None;
        }
        let (mut peak, mut surround) = ([0.0f64; 3], [0.0f64; 3]);
        let (mut peak_y, mut om_peak, mut om_surround, mut n) = (0.0, 0.0, 0.0, 0.0);
        for (i, &(y, t, c)) in samples.iter().enumerate() {
            if i > 0 && y == samples[i - 1].0 {
                continue; // the same cell again
            }
            let om = part.cell_psa(v, t);
            let add = |acc: &mut [f64; 3]| (0..3).for_each(|k| acc[k] += c[k] as f64 * om);
            if om > 1.5 * min_psa || peak_y > 8.0 * y * n {
                if i == 0 {
                    return None;
                }
                add(&mut surround);
                om_surround += om;
                continue;
            }
            add(&mut peak);
            om_peak += om;
            peak_y += y;
            n += 1.0;
        }
        if om_surround < 0.2 * om_peak {
            return None;
        }
        let lamb = self.diffuse_transmittance(front).map(|x| x as f64 / std::f64::consts::PI);
        let cthru: Rgb = [0, 1, 2].map(|k| (peak[k] - om_peak * lamb[k]).max(0.0) as f32);
        (luminance(cthru) >= 0.0005).then_some((cthru, min_psa))
    }

    /// Y albedo of the non-diffuse reflection and transmission for local `wi`.
    pub fn non_diffuse_albedo(&self, wi: [f64; 3]) -> (f64, f64) {
        let front = wi[2] > 0.0;
        (self.reflection(front).map_or(0.0, |p| p.albedo(wi)), self.transmission(front).map_or(0.0, |p| p.albedo(wi)))
    }
}

fn local(f: &[DVec3; 3], v: Vec3) -> [f64; 3] {
    let v = v.as_dvec3();
    [v.dot(f[0]), v.dot(f[1]), v.dot(f[2])]
}

fn world(f: &[DVec3; 3], v: [f64; 3]) -> Vec3 {
    (f[0] * v[0] + f[1] * v[1] + f[2] * v[2]).normalize().as_vec3()
}

/// A `BSDF` material at one hit: `n` faces the ray, `front` says which side it is.
pub struct At<'a> {
    pub m: &'a BsdfMaterial,
    pub n: Vec3,
    pub front: bool,
}

impl At<'_> {
    fn ng(&self) -> Vec3 {
        if self.front {
            self.n
        } else {
            -self.n
        }
    }

    /// f·|cos θ| towards `wi` for a ray along unit `d`.
    pub fn eval(&self, d: Vec3, wi: Vec3) -> Rgb {
        let f = self.m.frame(self.ng());
        let (v, w) = (local(&f, -d), local(&f, wi));
        scale(self.m.value(v, w), w[2].abs() as f32)
    }

    /// A direction of the non-diffuse part `reflect` (or transmission) from
    /// local `v`, with weight value / Y (the albedo already chose it).
    fn non_diffuse(&self, f: &[DVec3; 3], v: [f64; 3], reflect: bool, u: [f64; 3]) -> Option<(Vec3, Rgb)> {
        let front = v[2] > 0.0;
        let part = if reflect { self.m.reflection(front) } else { self.m.transmission(front) }?;
        let w = part.sample(v, u)?;
        let c = part.eval(v, w);
        let y = luminance(c);
        (y > 0.0).then(|| (world(f, w), c.map(|x| x / y)))
    }

    pub fn sample(&self, ctx: &Context, d: Vec3, rng: &mut Rng) -> Option<Sample> {
        let f = self.m.frame(self.ng());
        let v = local(&f, -d.normalize());
        let (hr, ht) = self.m.non_diffuse_albedo(v);
        let spec = |reflect: bool, k: f32, rng: &mut Rng| {
            let u = [rng.next_f32() as f64, rng.next_f32() as f64, rng.next_f32() as f64];
            let (dir, w) = self.non_diffuse(&f, v, reflect, u)?;
            let lobe = if reflect { Lobe::SpecularReflection } else { Lobe::SpecularTransmission };
            Some(Sample { dir, weight: scale(w, k), prob: 1.0, lobe, delta: false, medium: None })
        };
        match ctx.mode {
            Mode::Importance => {
                let (dr, dt) = (self.m.diffuse_reflectance(self.front), self.m.diffuse_transmittance(self.front));
                let p = [mean(dr), mean(dt), hr as f32, ht as f32];
                let mut pick = rng.next_f32();
                let u = [rng.next_f32(), rng.next_f32()];
                if pick < p[0] {
                    // Photon ports may aim the diffuse reflection.
                    let (dir, k) = match ctx.guide.and_then(|g| g([u[0], u[1], rng.next_f32()])) {
                        Some((_, 0.0)) => return None,
                        Some(aimed) => aimed,
                        None => (lambert::sample(self.n, u), 1.0),
                    };
                    return Some(Sample { dir, weight: scale(dr, k / p[0]), prob: 1.0, lobe: Lobe::DiffuseReflection, delta: false, medium: None });
                }
                pick -= p[0];
                if pick < p[1] {
                    return Some(Sample { dir: lambert::sample(-self.n, u), weight: scale(dt, 1.0 / p[1]), prob: 1.0, lobe: Lobe::DiffuseTransmission, delta: false, medium: None });
                }
                pick -= p[1];
                if pick < p[2] {
                    return spec(true, 1.0, rng);
                }
                pick -= p[2];
                (pick < p[3]).then(|| spec(false, 1.0, rng))?
            }
            Mode::Radiance => {
                let through = if self.m.aperture { self.m.through(v) } else { None };
                let pt = through.map_or(0.0, |(c, _)| mean(c) as f64);
                let total = hr + ht + pt;
                if total <= 0.0 {
                    return None;
                }
                let pick = (rng.next_f32() as f64) * total;
                if pick < pt {
                    let (c, _) = through?;
                    return Some(Sample { dir: d, weight: scale(c, (total / pt) as f32), prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None });
                }
                let s = spec(pick < pt + hr, total as f32, rng)?;
                // The peak went straight through: samples near it are left out (m_bsdf.c).
                if let (Some((_, r2)), Lobe::SpecularTransmission) = (through, s.lobe) {
                    let w = local(&f, s.dir);
                    if (v[0] + w[0]).powi(2) + (v[1] + w[1]).powi(2) <= r2 {
                        return None;
                    }
                }
                Some(s)
            }
            Mode::Preview => {
                let (c, _) = self.m.aperture.then(|| self.m.through(v)).flatten()?;
                Some(Sample { dir: d, weight: c, prob: 1.0, lobe: Lobe::SpecularTransmission, delta: true, medium: None })
            }
        }
    }
}

#[cfg(test)]
mod tests;
