//! A patterned emitter's pattern, tabulated once for photon emission.
//!
//! Radiance's `mkpmap` samples a modified source's pattern over directions
//! at the origin of each of the source's partitions and emits that
//! partition's photons from the table (`pmapsrc.c`, `initPhotonEmission`).
//! Here the table lives in the emitter's four sample numbers: `u0, u1`
//! (the point, area-uniform through the surface sampler) and `u2 = sin²θ,
//! u3 = φ/2π` (the cosine-distributed direction about the point's normal,
//! as `cosine_hemisphere` maps them). The pattern is evaluated at the
//! centres of a regular grid of cells over `u0, u1, θ = asin √u2, u3`
//! ([`NP`]² points × [`NS`] · [`NPHI`] directions, φ periodic: even in
//! angle, so that grazing directions are resolved as well as those about
//! the normal; even in sinθ, one cell spanned 70°–90°, and a luminaire's
//! candela data under `flatcorr` put 48 % too much light on the walls
//! beside it in the corpus's spectra diorama) and a photon's factor is the
//! multilinear interpolation of the nodes around its own numbers
//! (constant beyond the outer ones), so an emitted photon costs no
//! evaluation of the function language.
//!
//! When every point gives the same values (a pattern of direction only) the
//! table keeps one point; when every direction does (a pattern of position
//! only) one direction: both are detected from the values, bit for bit.
//! The emitter divides by the table's mean over its own quadrature, so the
//! power emitted stays the pattern's mean power (see `emitter.rs`).

/// Nodes per axis of the point's unit square.
pub const NP: usize = 4;
/// Nodes over θ ∈ [0, π/2] (2.8° apart).
pub const NS: usize = 32;
/// Nodes over `u3 = φ/2π`, periodic.
pub const NPHI: usize = 16;

/// The pattern's colour factor at the grid's nodes.
pub struct PatternTable {
    /// Point nodes per axis: `NP`, or 1 when the pattern does not vary with the point.
    np: usize,
    /// Direction nodes: (`NS`, `NPHI`), or (1, 1) when it does not vary with direction.
    nd: (usize, usize),
    /// Index `((a·np + b)·ns + s)·nphi + φ`.
    v: Vec<[f32; 3]>,
}

/// Node `i` of `n` on an axis over [0, 1]: the centre of the `i`-th of `n`
/// equal cells. Centres keep the nodes off the pole θ = 0, where every φ
/// is the same direction and a pattern that changes across it (a step in
/// `Dx`) would be lost.
#[inline]
fn node(i: usize, n: usize) -> f32 {
    (i as f32 + 0.5) / n as f32
}

/// The node below `x` in [0, 1] on `n` centred nodes, the one above and
/// the fraction between; constant beyond the first and last node.
#[inline]
fn bracket(x: f32, n: usize) -> (usize, usize, f32) {
    if n == 1 {
        return (0, 0, 0.0);
    }
    let t = (x * n as f32 - 0.5).clamp(0.0, (n - 1) as f32);
    let i = (t as usize).min(n - 2);
    (i, i + 1, t - i as f32)
}

/// As [`bracket`] on `n` periodic nodes over [0, 1).
#[inline]
fn bracket_periodic(x: f32, n: usize) -> (usize, usize, f32) {
    if n == 1 {
        return (0, 0, 0.0);
    }
    let t = x.clamp(0.0, 1.0) * n as f32 - 0.5;
    if t < 0.0 {
        return (n - 1, 0, t + 1.0);
    }
    let i = (t as usize).min(n - 1);
    (i, (i + 1) % n, t - i as f32)
}

/// θ / (π/2) for the sample number `u2 = sin²θ`.
#[inline]
fn polar(u2: f32) -> f32 {
    u2.clamp(0.0, 1.0).sqrt().asin() * std::f32::consts::FRAC_2_PI
}

#[inline]
fn lerp(x: [f32; 3], y: [f32; 3], f: f32) -> [f32; 3] {
    [0, 1, 2].map(|c| x[c] + (y[c] - x[c]) * f)
}

impl PatternTable {
    /// Tabulates `f`, the pattern's colour factor for the emitter's sample numbers `u`.
    pub fn new(f: impl Fn([f32; 4]) -> [f32; 3]) -> PatternTable {
        let mut v = Vec::with_capacity(NP * NP * NS * NPHI);
        for a in 0..NP {
            for b in 0..NP {
                for s in 0..NS {
                    for p in 0..NPHI {
                        let r = (node(s, NS) * std::f32::consts::FRAC_PI_2).sin();
                        v.push(f([node(a, NP), node(b, NP), r * r, node(p, NPHI)]));
                    }
                }
            }
        }
        let nd = NS * NPHI;
        let same = |x: &[f32; 3], y: &[f32; 3]| x.map(f32::to_bits) == y.map(f32::to_bits);
        // Point-independent: every point's directions equal the first point's.
        let (np, v) = if v.chunks(nd).all(|c| c.iter().zip(&v[..nd]).all(|(x, y)| same(x, y))) { (1, v[..nd].to_vec()) } else { (NP, v) };
        // Direction-independent: one value per point.
        if v.chunks(nd).all(|c| c.iter().all(|x| same(x, &c[0]))) {
            let v = v.chunks(nd).map(|c| c[0]).collect();
            PatternTable { np, nd: (1, 1), v }
        } else {
            PatternTable { np, nd: (NS, NPHI), v }
        }
    }

    /// The interpolated colour factor for sample numbers `u`.
    #[inline]
    pub fn at(&self, u: [f32; 4]) -> [f32; 3] {
        let (ns, nphi) = self.nd;
        let per_point = ns * nphi;
        let dirs = (per_point > 1).then(|| (bracket(polar(u[2]), ns), bracket_periodic(u[3], nphi)));
        // The directions' bilinear interpolation at one point node.
        let at_point = |point: usize| -> [f32; 3] {
            let base = point * per_point;
            match dirs {
                None => self.v[base],
                Some(((s0, s1, fs), (p0, p1, fp))) => {
                    let (r0, r1) = (base + s0 * nphi, base + s1 * nphi);
                    let low = lerp(self.v[r0 + p0], self.v[r0 + p1], fp);
                    let high = lerp(self.v[r1 + p0], self.v[r1 + p1], fp);
                    lerp(low, high, fs)
                }
            }
        };
        if self.np == 1 {
            return at_point(0);
        }
        let (a0, a1, fa) = bracket(u[0], self.np);
        let (b0, b1, fb) = bracket(u[1], self.np);
        let n = self.np;
        let low = lerp(at_point(a0 * n + b0), at_point(a0 * n + b1), fb);
        let high = lerp(at_point(a1 * n + b0), at_point(a1 * n + b1), fb);
        lerp(low, high, fa)
    }

    /// Nodes kept.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.v.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_multilinear_functions_exactly_and_collapses_constant_axes() {
        let f = |u: [f32; 4]| [1.0 + u[0] + 2.0 * u[1], 1.0 + 3.0 * polar(u[2]), 2.0 - u[0] * polar(u[2])];
        let t = PatternTable::new(f);
        assert_eq!(t.len(), NP * NP * NS * NPHI);
        // Inside the outer nodes the interpolation of a multilinear function (of θ) is exact.
        for u in [[0.2, 0.7, 0.33, 0.0], [0.85, 0.13, 0.5, 0.6], [0.5, 0.5, 0.92, 0.99]] {
            let (g, w) = (t.at(u), f(u));
            for c in 0..3 {
                assert!((g[c] - w[c]).abs() < 1e-5, "{u:?}: {g:?} vs {w:?}");
            }
        }
        // Beyond them it is constant.
        let pole = (node(0, NS) * std::f32::consts::FRAC_PI_2).sin().powi(2);
        assert_eq!(t.at([0.0, 0.0, 0.0, 0.0]), f([node(0, NP), node(0, NP), pole, 0.0]));
        // Direction only: one point kept. Position only: one direction kept.
        assert_eq!(PatternTable::new(|u| [u[2]; 3]).len(), NS * NPHI);
        assert_eq!(PatternTable::new(|u| [u[0]; 3]).len(), NP * NP);
        // Periodic in φ: between the last node and the first.
        let t = PatternTable::new(|u| [if u[3] < 1.0 / NPHI as f32 { 1.0 } else { 0.0 }; 3]);
        for (u3, want) in [(0.0, 0.5), (1.0, 0.5), (0.75 / NPHI as f32, 0.75), (1.0 - 0.25 / NPHI as f32, 0.25)] {
            let x = t.at([0.5, 0.5, 0.5, u3]);
            assert!((x[0] - want).abs() < 1e-4, "u3 {u3}: {x:?}");
        }
    }
}
