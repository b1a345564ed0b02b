//! One tensor tree as Radiance evaluates and samples it (bsdf_t.c): the
//! directions map to a point of the unit hypercube through the Shirley–Chiu
//! square-to-disk mapping (for 3 dimensions: `0.5 − 0.5·sin θi` and the
//! outgoing direction turned so that the incident one lies at φ = 180°; for
//! 4: the reversed incident direction and the outgoing one), and the leaf
//! holding the point gives the BSDF. Sampling picks a leaf cell of the
//! 2D slice through the incident coordinates by its value times its area
//! (two passes over the slice, nothing stored), then a point uniformly in
//! it: uniform in square area is uniform in projected solid angle (π per
//! unit square). The smallest value is taken out as a Lambertian term first.
//!
//! Which hemispheres a tree joins (`SD_FREFL` …): [`Kind`]. As in Radiance,
//! a 3D transmission tree met from its outgoing side is evaluated by
//! reciprocity but not sampled (bsdf_t.c: "unhandled reciprocity").

use super::yuv_to_rgb;
use crate::scene::bsdf::{Node, TensorTree};
use crate::scene::Rgb;
use std::f64::consts::PI;
use std::ops::ControlFlow;

/// Radiance's guard keeping `0.5 − 0.5·sin θ` below 0.5.
const FTINY: f64 = 1e-6;

/// The hemispheres of a tree: reflection on the front or back, or
/// transmission from the front (to the back) or from the back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    FrontReflection,
    BackReflection,
    FrontTransmission,
    BackTransmission,
}

/// A tree ready to evaluate and sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Tree {
    kind: Kind,
    ndim: usize,
    y: Node,
    uv: Option<(Node, Node)>,
}

/// Shirley–Chiu: unit disk to unit square (disk2square.c).
pub fn disk_to_square(x: f64, y: f64) -> [f64; 2] {
    let r = (x * x + y * y).sqrt();
    let mut phi = y.atan2(x);
    if phi < -PI / 4.0 {
        phi += 2.0 * PI;
    }
    let q = PI / 4.0;
    let (a, b) = if phi < q {
        (r, phi * r / q)
    } else if phi < 3.0 * q {
        (-(phi - PI / 2.0) * r / q, r)
    } else if phi < 5.0 * q {
        (-r, (phi - PI) * -r / q)
    } else {
        ((phi - 3.0 * PI / 2.0) * r / q, -r)
    };
    [a * (0.5 / 0.9999999999999) + 0.5, b * (0.5 / 0.9999999999999) + 0.5]
}

/// Shirley–Chiu: unit square to unit disk (square2disk).
pub fn square_to_disk(sx: f64, sy: f64) -> [f64; 2] {
    let (a, b) = (2.0 * sx - 1.0, 2.0 * sy - 1.0);
    let q = PI / 4.0;
    let (r, phi) = if a > -b {
        if a > b {
            (a, q * (b / a))
        } else {
            (b, q * (2.0 - a / b))
        }
    } else if a < b {
        (-a, q * (4.0 + b / a))
    } else {
        (-b, if b != 0.0 { q * (6.0 - a / b) } else { 0.0 })
    };
    let r = r * 0.9999999999999;
    [r * phi.cos(), r * phi.sin()]
}

/// `v` turned about z by `angle` (right-handed).
fn spin(v: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    [v[0] * c - v[1] * s, v[0] * s + v[1] * c, v[2]]
}

/// The leaf value at `pos` and the leaf's width (SDlookupTre).
fn lookup(mut node: &Node, ndim: usize, pos: &[f64; 4]) -> (f32, f64) {
    let mut p = *pos;
    let mut size = 1.0;
    loop {
        match node {
            Node::Branch(kids) => {
                size *= 0.5;
                let mut n = 0;
                for (d, c) in p.iter_mut().enumerate().take(ndim) {
                    *c *= 2.0;
                    if *c >= 1.0 {
                        n |= 1 << d;
                        *c -= 1.0;
                    }
                }
                node = &kids[n];
            }
            Node::Grid { log2, values } => {
                let k = 1usize << log2;
                let idx = (0..ndim).fold(0, |acc, d| (acc << log2) | ((p[d] * k as f64) as usize).min(k - 1));
                return (values[idx], size / k as f64);
            }
        }
    }
}

/// Visits the leaf cells of the slice where the dimensions in `fixed` take
/// their given values, as (value, corner and width in the two free dimensions
/// `free`), in a fixed order; stops when `f` breaks.
fn slice<B>(
    node: &Node,
    ndim: usize,
    fixed: &[Option<f64>; 4],
    free: [usize; 2],
    lo: [f64; 4],
    size: f64,
    f: &mut impl FnMut(f32, [f64; 2], f64) -> ControlFlow<B>,
) -> ControlFlow<B> {
    match node {
        Node::Branch(kids) => {
            let half = size * 0.5;
            'kid: for (n, kid) in kids.iter().enumerate() {
                let mut l = lo;
                for (d, ld) in l.iter_mut().enumerate().take(ndim) {
                    if n & (1 << d) != 0 {
                        *ld += half;
                    }
                    if let Some(x) = fixed[d] {
                        if x < *ld || x >= *ld + half {
                            continue 'kid;
                        }
                    }
                }
                slice(kid, ndim, fixed, free, l, half, f)?;
            }
            ControlFlow::Continue(())
        }
        Node::Grid { log2, values } => {
            let k = 1usize << log2;
            let w = size / k as f64;
            let mut cell = [0usize; 4];
            for d in 0..ndim {
                if let Some(x) = fixed[d] {
                    cell[d] = (((x - lo[d]) / w) as usize).min(k - 1);
                }
            }
            for ja in 0..k {
                for jb in 0..k {
                    cell[free[0]] = ja;
                    cell[free[1]] = jb;
                    let idx = (0..ndim).fold(0, |acc, d| (acc << log2) | cell[d]);
                    f(values[idx], [lo[free[0]] + ja as f64 * w, lo[free[1]] + jb as f64 * w], w)?;
                }
            }
            ControlFlow::Continue(())
        }
    }
}

/// The smallest leaf value, over dimension 0 below `limit0` only.
fn min_value(node: &Node, lo0: f64, size: f64, limit0: f64) -> f32 {
    if lo0 >= limit0 {
        return f32::INFINITY;
    }
    match node {
        Node::Branch(kids) => kids
            .iter()
            .enumerate()
            .map(|(n, k)| min_value(k, lo0 + if n & 1 != 0 { size * 0.5 } else { 0.0 }, size * 0.5, limit0))
            .fold(f32::INFINITY, f32::min),
        Node::Grid { log2, values } => {
            let rows = 1usize << log2;
            let per_row = values.len() / rows;
            let w = size / rows as f64;
            (0..rows)
                .filter(|r| lo0 + *r as f64 * w < limit0)
                .flat_map(|r| values[r * per_row..(r + 1) * per_row].iter().copied())
                .fold(f32::INFINITY, f32::min)
        }
    }
}

fn subtract(node: &mut Node, v: f32) {
    match node {
        Node::Branch(kids) => kids.iter_mut().for_each(|k| subtract(k, v)),
        Node::Grid { values, .. } => values.iter_mut().for_each(|x| *x = (*x - v).max(0.0)),
    }
}

/// The 2D slice of the hypercube sampled for one incident direction.
struct Slice {
    /// The incident coordinates.
    fixed: [Option<f64>; 4],
    /// The two dimensions of the outgoing square.
    free: [usize; 2],
    /// Sign of the outgoing z.
    z: f64,
    /// Turn about z of an isotropic tree's outgoing direction.
    turn: f64,
    /// −1 where the square holds a reversed direction (4D reciprocity).
    flip: f64,
}

impl Tree {
    /// The tree `t` for `kind`, and the Lambertian part (π·minimum) taken out of it
    /// (bsdf_t.c's `subtract_min_Y`; colour trees lose a grey minimum).
    pub fn new(t: &TensorTree, kind: Kind) -> (Tree, Rgb) {
        let ndim = t.ndim as usize;
        let mut y = t.y.clone();
        // The 3D tree uses only the lower half of dimension 0.
        let min = min_value(&y, 0.0, 1.0, if ndim == 3 { 0.5 } else { 1.0 });
        let lamb = if min < 1.5 / std::f32::consts::PI && min > 0.01 / std::f32::consts::PI {
            subtract(&mut y, min);
            std::f32::consts::PI * min
        } else {
            0.0
        };
        (Tree { kind, ndim, y, uv: t.uv.clone() }, [lamb; 3])
    }

    /// The (incident, outgoing) pair as the tree holds it, swapped for the reverse of a transmission.
    fn oriented(&self, wi: [f64; 3], wo: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        match self.kind {
            Kind::FrontReflection => (wi[2] >= 0.0 && wo[2] >= 0.0).then_some((wi, wo)),
            Kind::BackReflection => (wi[2] <= 0.0 && wo[2] <= 0.0).then_some((wi, wo)),
            Kind::FrontTransmission => match (wi[2] > 0.0, wo[2] > 0.0) {
                (_, true) if wi[2] <= 0.0 => Some((wo, wi)),
                (_, true) => None,
                (_, false) => (wi[2] >= 0.0).then_some((wi, wo)),
            },
            Kind::BackTransmission => match (wi[2] > 0.0, wo[2] > 0.0) {
                (true, _) if wo[2] <= 0.0 => Some((wo, wi)),
                (true, _) => None,
                (false, _) => (wo[2] >= 0.0).then_some((wi, wo)),
            },
        }
    }

    /// The hypercube point of an oriented pair (SDqueryTre).
    fn point(&self, wi: [f64; 3], wo: [f64; 3]) -> [f64; 4] {
        if self.ndim == 3 {
            let r = spin(wo, -(-wi[1]).atan2(-wi[0]));
            let s = disk_to_square(r[0], r[1]);
            [(0.5 - FTINY) - 0.5 * (wi[0] * wi[0] + wi[1] * wi[1]).sqrt(), s[0], s[1], 0.0]
        } else {
            let a = disk_to_square(-wi[0], -wi[1]);
            let b = disk_to_square(wo[0], wo[1]);
            [a[0], a[1], b[0], b[1]]
        }
    }

    /// The BSDF (1/sr) from `wi` to `wo`, 0 outside the tree's hemispheres.
    pub fn eval(&self, wi: [f64; 3], wo: [f64; 3]) -> Rgb {
        let Some((i, o)) = self.oriented(wi, wo) else { return [0.0; 3] };
        let p = self.point(i, o);
        let (y, _) = lookup(&self.y, self.ndim, &p);
        match &self.uv {
            Some((u, v)) => yuv_to_rgb(y, lookup(u, self.ndim, &p).0, lookup(v, self.ndim, &p).0),
            None => [y; 3],
        }
    }

    /// Projected solid angle of the leaf holding the pair (SDqueryTreProjSA), 0 outside the tree.
    pub fn cell_psa(&self, wi: [f64; 3], wo: [f64; 3]) -> f64 {
        let Some((i, o)) = self.oriented(wi, wo) else { return 0.0 };
        let (_, w) = lookup(&self.y, self.ndim, &self.point(i, o));
        PI * w * w
    }

    /// Projected solid angle of the smallest leaf (get_extrema's minProjSA).
    pub fn min_psa(&self) -> f64 {
        fn smallest(n: &Node) -> f64 {
            match n {
                Node::Branch(kids) => 0.5 * kids.iter().map(smallest).fold(1.0, f64::min),
                Node::Grid { log2, .. } => 1.0 / (1u64 << log2) as f64,
            }
        }
        let w = smallest(&self.y);
        PI * w * w
    }

    /// The slice sampled for light from `wi` (SDgetTreCDist, build_scaffold);
    /// `None` where the tree does not scatter `wi`.
    fn slice_for(&self, wi: [f64; 3]) -> Option<Slice> {
        let (front_in, out_front) = match self.kind {
            Kind::FrontReflection => (true, true),
            Kind::BackReflection => (false, false),
            Kind::FrontTransmission => (true, false),
            Kind::BackTransmission => (false, true),
        };
        let reflection = matches!(self.kind, Kind::FrontReflection | Kind::BackReflection);
        let forward = (wi[2] > 0.0) == front_in;
        if !forward && (reflection || self.ndim == 3) {
            return None;
        }
        let z = if forward == out_front { 1.0 } else { -1.0 };
        if self.ndim == 3 {
            let x = (0.5 - FTINY) - 0.5 * (wi[0] * wi[0] + wi[1] * wi[1]).sqrt();
            Some(Slice { fixed: [Some(x), None, None, None], free: [1, 2], z, turn: (-wi[1]).atan2(-wi[0]), flip: 1.0 })
        } else if forward {
            let a = disk_to_square(-wi[0], -wi[1]);
            Some(Slice { fixed: [Some(a[0]), Some(a[1]), None, None], free: [2, 3], z, turn: 0.0, flip: 1.0 })
        } else {
            // Reciprocity: the incident direction takes the outgoing
            // coordinates, and the free ones are those of a reversed direction.
            let b = disk_to_square(wi[0], wi[1]);
            Some(Slice { fixed: [None, None, Some(b[0]), Some(b[1])], free: [0, 1], z, turn: 0.0, flip: -1.0 })
        }
    }

    /// Y hemispherical reflectance or transmittance for light from `wi`.
    pub fn albedo(&self, wi: [f64; 3]) -> f64 {
        let Some(sl) = self.slice_for(wi) else { return 0.0 };
        let mut sum = 0.0;
        let _ = slice(&self.y, self.ndim, &sl.fixed, sl.free, [0.0; 4], 1.0, &mut |v, _, w| {
            sum += v as f64 * w * w;
            ControlFlow::<()>::Continue(())
        });
        sum * PI
    }

    /// A direction from `wi` with density Y·|cos| / albedo, from uniform `u`.
    pub fn sample(&self, wi: [f64; 3], u: [f64; 3]) -> Option<[f64; 3]> {
        let sl = self.slice_for(wi)?;
        let total = self.albedo(wi) / PI;
        if total <= 0.0 {
            return None;
        }
        let mut left = u[0] * total;
        let mut last = None;
        let picked = slice(&self.y, self.ndim, &sl.fixed, sl.free, [0.0; 4], 1.0, &mut |v, c, w| {
            let m = v as f64 * w * w;
            if m > 0.0 {
                last = Some((c, w));
                if left < m {
                    return ControlFlow::Break((c, w));
                }
                left -= m;
            }
            ControlFlow::Continue(())
        });
        let (c, w) = match picked {
            ControlFlow::Break(cw) => cw,
            ControlFlow::Continue(()) => last?, // rounding at the very end
        };
        let d = square_to_disk(c[0] + u[1] * w, c[1] + u[2] * w);
        let z = sl.z * (1.0 - d[0] * d[0] - d[1] * d[1]).max(0.0).sqrt();
        Some(spin([sl.flip * d[0], sl.flip * d[1], z], sl.turn))
    }

    /// The largest albedo over incident directions, by Radiance's steps in dimension 0
    /// (and 1 for 4D) of at most 1/32 (get_extrema), taken at their centres.
    pub fn max_albedo(&self) -> f64 {
        let steps = 32;
        let mut best = 0.0f64;
        for a in 0..steps {
            let x0 = (a as f64 + 0.5) / steps as f64;
            if self.ndim == 3 {
                if x0 >= 0.5 {
                    break;
                }
                let s = ((0.5 - x0) * 2.0).min(1.0);
                let wi = match self.kind {
                    Kind::FrontReflection | Kind::FrontTransmission => [-s, 0.0, (1.0 - s * s).sqrt()],
                    _ => [-s, 0.0, -(1.0 - s * s).sqrt()],
                };
                best = best.max(self.albedo(wi));
            } else {
                for b in 0..steps {
                    let d = square_to_disk(x0, (b as f64 + 0.5) / steps as f64);
                    let r2 = d[0] * d[0] + d[1] * d[1];
                    let z = (1.0 - r2).max(0.0).sqrt();
                    let z = if matches!(self.kind, Kind::FrontReflection | Kind::FrontTransmission) { z } else { -z };
                    best = best.max(self.albedo([-d[0], -d[1], z]));
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shirley_chiu_round_trips_and_keeps_radiance_quadrants() {
        for &(x, y) in &[(0.1, 0.2), (0.9, 0.5), (0.3, 0.95), (0.02, 0.6), (0.5, 0.5), (0.7, 0.1)] {
            let d = square_to_disk(x, y);
            let s = disk_to_square(d[0], d[1]);
            assert!((s[0] - x).abs() < 1e-9 && (s[1] - y).abs() < 1e-9, "{x} {y} -> {d:?} -> {s:?}");
        }
        // Region 1 (right edge) is φ = 0, region 2 (top) φ = 90°.
        let d = square_to_disk(1.0, 0.5);
        assert!((d[0] - 1.0).abs() < 1e-9 && d[1].abs() < 1e-9);
        let d = square_to_disk(0.5, 1.0);
        assert!(d[0].abs() < 1e-9 && (d[1] - 1.0).abs() < 1e-9);
    }
}
