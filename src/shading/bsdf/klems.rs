//! One Klems matrix as Radiance evaluates and samples it (bsdf_m.c): the
//! value of the patch pair holding the two directions, reciprocity when the
//! pair is given the other way round, and sampling by a cumulative
//! distribution over the outgoing patches of the incident one (or over the
//! incident patches, reversed), then uniformly in projected solid angle
//! inside the patch. The constant part (the smallest value, when it is
//! worth it) is taken out as a Lambertian term first, as `extract_diffuse`.
//!
//! Directions are local (z = surface normal) and point away from the surface.

use super::{luminance, xyz_to_rgb};
use crate::scene::bsdf::{Basis, KlemsMatrix};
use crate::scene::Rgb;

/// Which hemisphere a basis covers and how a direction is mirrored onto
/// the basis's own (bsdf_m.c's fo/fi/bo/bi index functions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror(pub [f64; 3]);

/// Front exiting: as is.
pub const FO: Mirror = Mirror([1.0, 1.0, 1.0]);
/// Front incident: azimuth turned by 180°.
pub const FI: Mirror = Mirror([-1.0, -1.0, 1.0]);
/// Back exiting: z mirrored.
pub const BO: Mirror = Mirror([1.0, 1.0, -1.0]);
/// Back incident: reversed.
pub const BI: Mirror = Mirror([-1.0, -1.0, -1.0]);

impl Mirror {
    fn apply(self, v: [f64; 3]) -> [f64; 3] {
        [v[0] * self.0[0], v[1] * self.0[1], v[2] * self.0[2]]
    }
}

/// A basis with its mirror.
#[derive(Clone, Debug, PartialEq)]
struct Side {
    basis: Basis,
    mirror: Mirror,
    /// Projected solid angle per patch.
    omega: Vec<f64>,
}

impl Side {
    fn index(&self, v: [f64; 3]) -> Option<usize> {
        let m = self.mirror.apply(v);
        self.basis.index(m[0], m[1], m[2])
    }

    fn direction(&self, i: usize, u: [f64; 2]) -> [f64; 3] {
        self.mirror.apply(self.basis.direction(i, u))
    }
}

/// For each of `n` rows, the running sums of `value(row, k)·omega[k]`, from 0.
fn cumulative(n: usize, omega: &[f64], value: impl Fn(usize, usize) -> f32) -> Vec<f64> {
    let mut t = Vec::with_capacity(n * (omega.len() + 1));
    for r in 0..n {
        let mut s = 0.0;
        t.push(0.0);
        for (k, om) in omega.iter().enumerate() {
            s += value(r, k) as f64 * om;
            t.push(s);
        }
    }
    t
}

/// A matrix ready to evaluate and sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Klems {
    inc: Side,
    out: Side,
    /// Y, as `y[o·ninc + i]`, with the Lambertian part taken out.
    y: Vec<f32>,
    /// RGB per entry when the file has colour.
    rgb: Option<Vec<Rgb>>,
    /// Per incident patch: cumulative Y·Ω over the outgoing patches (`nout + 1` each).
    rows: Vec<f64>,
    /// Per outgoing patch: cumulative Y·Ω over the incident patches (reciprocity).
    cols: Vec<f64>,
}

impl Klems {
    /// The matrix `m` with its hemispheres, and the Lambertian reflectance or
    /// transmittance (π·minimum) taken out of it.
    pub fn new(m: &KlemsMatrix, inc: Mirror, out: Mirror) -> (Klems, Rgb) {
        let side = |b: &Basis, mirror| Side { omega: (0..b.len()).map(|i| b.proj_solid_angle(i)).collect(), basis: b.clone(), mirror };
        let (inc, out) = (side(&m.inc, inc), side(&m.out, out));
        let mut y = m.y.clone();
        let mut rgb: Option<Vec<Rgb>> = m.xz.as_ref().map(|(x, z)| (0..y.len()).map(|k| xyz_to_rgb([x[k], y[k], z[k]])).collect());
        // bsdf_m.c's subtract_min: not worth it below 0.01/π.
        let lamb = match &mut rgb {
            None => {
                let min = y.iter().copied().fold(f32::INFINITY, f32::min);
                if min > 0.01 / std::f32::consts::PI {
                    y.iter_mut().for_each(|v| *v -= min);
                    [std::f32::consts::PI * min; 3]
                } else {
                    [0.0; 3]
                }
            }
            Some(c) => {
                let min = c.iter().fold([f32::INFINITY; 3], |a, v| [0, 1, 2].map(|k| a[k].min(v[k])));
                if luminance(min) > 0.01 / std::f32::consts::PI {
                    for (v, yv) in c.iter_mut().zip(y.iter_mut()) {
                        *v = [0, 1, 2].map(|k| (v[k] - min[k]).max(0.0));
                        *yv = luminance(*v);
                    }
                    min.map(|v| std::f32::consts::PI * v)
                } else {
                    [0.0; 3]
                }
            }
        };
        let (ni, no) = (inc.omega.len(), out.omega.len());
        let rows = cumulative(ni, &out.omega, |i, o| y[o * ni + i]);
        let cols = cumulative(no, &inc.omega, |o, i| y[o * ni + i]);
        (Klems { inc, out, y, rgb, rows, cols }, lamb)
    }

    fn value(&self, i: usize, o: usize) -> Rgb {
        let k = o * self.inc.omega.len() + i;
        match &self.rgb {
            Some(c) => c[k],
            None => [self.y[k]; 3],
        }
    }

    /// The patch pair of `wi` → `wo`, tried the other way round when neither fits (SDgetMtxBSDF).
    fn pair(&self, wi: [f64; 3], wo: [f64; 3]) -> Option<(usize, usize)> {
        match (self.inc.index(wi), self.out.index(wo)) {
            (Some(i), Some(o)) => Some((i, o)),
            (None, None) => self.inc.index(wo).zip(self.out.index(wi)),
            _ => None,
        }
    }

    /// The BSDF (1/sr) from `wi` to `wo`, 0 where the matrix does not apply.
    pub fn eval(&self, wi: [f64; 3], wo: [f64; 3]) -> Rgb {
        self.pair(wi, wo).map_or([0.0; 3], |(i, o)| self.value(i, o))
    }

    /// The smaller projected solid angle of the patch pair of `wi` → `wo` (SDqueryMtxProjSA), 0 if none.
    pub fn cell_psa(&self, wi: [f64; 3], wo: [f64; 3]) -> f64 {
        self.pair(wi, wo).map_or(0.0, |(i, o)| self.inc.omega[i].min(self.out.omega[o]))
    }

    /// The smallest patch of either basis (get_extrema's minProjSA).
    pub fn min_psa(&self) -> f64 {
        self.inc.omega.iter().chain(&self.out.omega).copied().fold(f64::INFINITY, f64::min)
    }

    /// The cumulative table for `wi` and whether it runs over the incident patches.
    fn table(&self, wi: [f64; 3]) -> Option<(&[f64], bool)> {
        let (ni, no) = (self.inc.omega.len(), self.out.omega.len());
        if let Some(i) = self.inc.index(wi) {
            return Some((&self.rows[i * (no + 1)..(i + 1) * (no + 1)], false));
        }
        let o = self.out.index(wi)?;
        Some((&self.cols[o * (ni + 1)..(o + 1) * (ni + 1)], true))
    }

    /// Y hemispherical reflectance or transmittance for light from `wi`.
    pub fn albedo(&self, wi: [f64; 3]) -> f64 {
        self.table(wi).map_or(0.0, |(t, _)| t[t.len() - 1])
    }

    /// The largest albedo over the incident patches (get_extrema).
    pub fn max_albedo(&self) -> f64 {
        let n = self.out.omega.len() + 1;
        self.rows.chunks_exact(n).map(|r| r[n - 1]).fold(0.0, f64::max)
    }

    /// A direction from `wi` with density Y·|cos| / albedo, from uniform `u`.
    pub fn sample(&self, wi: [f64; 3], u: [f64; 3]) -> Option<[f64; 3]> {
        let (t, reversed) = self.table(wi)?;
        let total = t[t.len() - 1];
        if total <= 0.0 {
            return None;
        }
        let target = u[0] * total;
        // The first patch whose cumulative end passes the target (zero-width ones never match).
        let k = t[1..].partition_point(|&c| c <= target).min(t.len() - 2);
        let side = if reversed { &self.inc } else { &self.out };
        Some(side.direction(k, [u[1], u[2]]))
    }
}
