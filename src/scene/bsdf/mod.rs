//! BSDF data from LBNL's WindowElement XML files (WINDOW, genBSDF), as the
//! `BSDF` and `aBSDF` materials load them: Klems matrices over an angle
//! basis, or Shirley–Chiu tensor trees (`TensorTree3` isotropic,
//! `TensorTree4` anisotropic). This is the data as read ([`xml`] is the
//! reader); evaluation and sampling live in `shading::bsdf`.
//!
//! Sides follow Radiance (bsdf_m.c, bsdf_t.c): the front is the side the
//! surface normal points to (+z of the local frame), and that is WINDOW's
//! *back*, so the file's "Reflection Back" is [`Sides::rf`] and its
//! "Transmission Front" (light arriving at the back, +z out) is [`Sides::tb`].
//! Every direction points away from the surface.

pub mod xml;

use std::f64::consts::PI;

/// One latitude band of a Klems basis, angles in degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct Ring {
    pub theta0: f64,
    pub theta1: f64,
    pub nphis: u32,
}

/// A Klems angle basis: rings from the pole to 90°, each cut into equal
/// azimuth patches, patch 0 of a ring centred on φ = 0 (bsdf_m.c).
#[derive(Clone, Debug, PartialEq)]
pub struct Basis {
    pub name: String,
    pub rings: Vec<Ring>,
}

impl Basis {
    /// One of LBNL's standard bases, by name (case-insensitive).
    pub fn standard(name: &str) -> Option<Basis> {
        let bands: &[(f64, u32)] = match name.to_ascii_lowercase().as_str() {
            "lbnl/klems full" => &[(0., 1), (5., 8), (15., 16), (25., 20), (35., 24), (45., 24), (55., 24), (65., 16), (75., 12)],
            "lbnl/klems half" => &[(0., 1), (6.5, 8), (19.5, 12), (32.5, 16), (45.5, 20), (58.5, 12), (71.5, 8)],
            "lbnl/klems quarter" => &[(0., 1), (9., 8), (27., 12), (45., 12), (63., 8)],
            _ => return None,
        };
        let rings = bands
            .iter()
            .enumerate()
            .map(|(i, &(t0, n))| Ring { theta0: t0, theta1: bands.get(i + 1).map_or(90.0, |b| b.0), nphis: n })
            .collect();
        Some(Basis { name: name.to_string(), rings })
    }

    /// Number of patches.
    pub fn len(&self) -> usize {
        self.rings.iter().map(|r| r.nphis as usize).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The patch holding the direction with polar angle `acos(z)` and
    /// azimuth `atan2(y, x)`, taking `z ≥ 0` (as fo_getndx; `None` below).
    pub fn index(&self, x: f64, y: f64, z: f64) -> Option<usize> {
        if !(0.0..=1.00001).contains(&z) {
            return None;
        }
        let pol = z.min(1.0).acos().to_degrees();
        let azi = y.atan2(x).to_degrees().rem_euclid(360.0);
        let mut first = 0;
        for r in &self.rings {
            if pol < r.theta1 || r.theta1 >= 90.0 {
                let k = ((azi / 360.0 * r.nphis as f64 + 0.5) as u32) % r.nphis;
                return Some(first + k as usize);
            }
            first += r.nphis as usize;
        }
        None
    }

    /// The ring of patch `i` and the patch's place in it.
    fn ring_of(&self, mut i: usize) -> (&Ring, usize) {
        for r in &self.rings {
            if i < r.nphis as usize {
                return (r, i);
            }
            i -= r.nphis as usize;
        }
        panic!("patch {i} beyond the basis")
    }

    /// Projected solid angle of patch `i` (io_getohm).
    pub fn proj_solid_angle(&self, i: usize) -> f64 {
        let (r, _) = self.ring_of(i);
        let c = |t: f64| t.to_radians().cos().powi(2);
        PI * (c(r.theta0) - c(r.theta1)) / r.nphis as f64
    }

    /// A direction in patch `i` (z ≥ 0), uniform in projected solid angle
    /// for uniform `u` (fo_getvec).
    pub fn direction(&self, i: usize, u: [f64; 2]) -> [f64; 3] {
        let (r, k) = self.ring_of(i);
        let c = |t: f64| t.to_radians().cos().powi(2);
        let z = ((1.0 - u[0]) * c(r.theta0) + u[0] * c(r.theta1)).max(0.0).sqrt();
        let azi = 2.0 * PI * (k as f64 + u[1] - 0.5) / r.nphis as f64;
        let s = (1.0 - z * z).max(0.0).sqrt();
        [azi.cos() * s, azi.sin() * s, z]
    }
}

/// A Klems matrix: `y[o * ninc + i]` is the BSDF (1/sr) from incident
/// patch `i` to outgoing patch `o` (bsdf_m.h's layout), in CIE Y, with CIE
/// X and Z when the file gives them (colour).
#[derive(Clone, Debug, PartialEq)]
pub struct KlemsMatrix {
    pub inc: Basis,
    pub out: Basis,
    pub y: Vec<f32>,
    pub xz: Option<(Vec<f32>, Vec<f32>)>,
}

/// A node of a tensor tree over the unit hypercube of `ndim` dimensions.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// `2^ndim` children; bit `d` of a child's index is the upper half of dimension `d`.
    Branch(Vec<Node>),
    /// A regular grid of `2^(ndim·log2)` values, dimension 0 varying slowest.
    Grid { log2: u8, values: Vec<f32> },
}

/// A tensor tree: CIE Y, with CIE u′ and v′ trees when the file gives them.
/// Coordinates (bsdf_t.c): for 3 dimensions, `0.5 − 0.5·sin θi` and the
/// outgoing direction rotated so the incident one lies at φ = 180°, mapped
/// square-to-disk; for 4, both directions mapped (the incident one reversed
/// in x and y).
#[derive(Clone, Debug, PartialEq)]
pub struct TensorTree {
    pub ndim: u8,
    pub y: Node,
    pub uv: Option<(Node, Node)>,
}

/// The four parts of a BSDF in Radiance's sides.
#[derive(Clone, Debug, PartialEq)]
pub struct Sides<T> {
    /// Front reflection (file: "Reflection Back").
    pub rf: Option<T>,
    /// Back reflection ("Reflection Front").
    pub rb: Option<T>,
    /// Transmission of light arriving at the front ("Transmission Back").
    pub tf: Option<T>,
    /// Transmission of light arriving at the back ("Transmission Front").
    pub tb: Option<T>,
}

impl<T> Default for Sides<T> {
    fn default() -> Self {
        Sides { rf: None, rb: None, tf: None, tb: None }
    }
}

/// The scattering data of a file.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    Klems(Box<Sides<KlemsMatrix>>),
    Tree(Box<Sides<TensorTree>>),
}

/// A loaded BSDF file.
#[derive(Clone, Debug, PartialEq)]
pub struct BsdfFile {
    /// The file, for messages.
    pub path: String,
    /// `Material/Thickness` in metres (0 when absent); informative only,
    /// the material's own thickness argument is what Radiance uses.
    pub thickness_m: f64,
    pub data: Distribution,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_bases_have_their_patch_counts_and_cover_the_hemisphere() {
        for (name, n) in [("LBNL/Klems Full", 145), ("LBNL/Klems Half", 77), ("lbnl/klems quarter", 41)] {
            let b = Basis::standard(name).unwrap();
            assert_eq!(b.len(), n, "{name}");
            let total: f64 = (0..n).map(|i| b.proj_solid_angle(i)).sum();
            assert!((total - PI).abs() < 1e-12, "{name}: {total}");
        }
        assert!(Basis::standard("LBNL/Klems Eighth").is_none());
    }

    #[test]
    fn patch_index_matches_the_klems_layout() {
        let b = Basis::standard("LBNL/Klems Full").unwrap();
        assert_eq!(b.index(0.0, 0.0, 1.0), Some(0));
        // 10° off the pole at φ = 0 is the first patch of ring 1; at φ = 90°, the third (8 patches).
        let t = 10f64.to_radians();
        assert_eq!(b.index(t.sin(), 0.0, t.cos()), Some(1));
        assert_eq!(b.index(0.0, t.sin(), t.cos()), Some(3));
        // Just below 360° wraps to patch 0 of the ring.
        let p = 359f64.to_radians();
        assert_eq!(b.index(t.sin() * p.cos(), t.sin() * p.sin(), t.cos()), Some(1));
        assert_eq!(b.index(1.0, 0.0, 0.0), Some(133));
        assert_eq!(b.index(0.0, 0.0, -0.5), None);
        for i in 0..b.len() {
            let d = b.direction(i, [0.37, 0.81]);
            assert_eq!(b.index(d[0], d[1], d[2]), Some(i));
        }
    }
}
