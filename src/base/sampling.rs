//! Random numbers and sample warps for photon tracing and rendering.
//!
//! Every photon (and every pixel sample) owns its own generator, seeded from
//! the user's seed and its index, so results do not depend on how work is
//! split between threads. Emission uses a scrambled Halton sequence so the
//! first few dimensions of a path (source, position, direction) are well
//! stratified; later bounces use PCG32.

use glam::Vec3;
use std::f32::consts::PI;

/// SplitMix64 finaliser: decorrelates seeds and indices.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// PCG32 (O'Neill), one independent stream per photon or pixel sample.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Rng {
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut r = Rng { state: 0, inc: (mix64(stream ^ 0x5851_F42D_4C95_7F2D) << 1) | 1 };
        r.next_u32();
        r.state = r.state.wrapping_add(mix64(seed));
        r.next_u32();
        r
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    pub fn next_2d(&mut self) -> [f32; 2] {
        [self.next_f32(), self.next_f32()]
    }
}

/// `K`-digit reversals in base `B`: entry `m` has the digits of `m` in the
/// opposite order (`N = B^K` entries, checked at compile time).
const fn reversal_table<const B: usize, const K: u32, const N: usize>() -> [u16; N] {
    assert!(B.pow(K) == N && N <= 1 << 16);
    let mut t = [0u16; N];
    let mut m = 0;
    while m < N {
        let (mut x, mut r, mut k) = (m, 0, 0);
        while k < K {
            r = r * B + x % B;
            x /= B;
            k += 1;
        }
        t[m] = r as u16;
        m += 1;
    }
    t
}

static REV3: [u16; 729] = reversal_table::<3, 6, 729>();
static REV5: [u16; 625] = reversal_table::<5, 4, 625>();
static REV7: [u16; 2401] = reversal_table::<7, 4, 2401>();
static REV11: [u16; 1331] = reversal_table::<11, 3, 1331>();
static REV13: [u16; 2197] = reversal_table::<13, 3, 2197>();
static REV17: [u16; 289] = reversal_table::<17, 2, 289>();
static REV19: [u16; 361] = reversal_table::<19, 2, 361>();

/// Radical inverse of `i` in the base whose digit reversals `rev` holds: the
/// digits are reversed exactly, several per table lookup, then divided once
/// (correctly rounded), which is several times faster than a digit at a
/// time (this runs for every photon).
#[inline]
fn radical_inverse<const N: usize>(rev: &[u16; N], mut i: u64) -> f64 {
    if i >= 1 << 40 {
        return radical_inverse_wide(rev, i);
    }
    // Below 2^40, N^digits < 2^52: exact in u64 and f64.
    let (mut r, mut scale) = (0u64, 1u64);
    while i > 0 {
        r = r * N as u64 + rev[(i % N as u64) as usize] as u64;
        i /= N as u64;
        scale *= N as u64;
    }
    r as f64 / scale as f64
}

/// [`radical_inverse`] for any index (N^digits may exceed u64).
#[cold]
fn radical_inverse_wide<const N: usize>(rev: &[u16; N], mut i: u64) -> f64 {
    let (mut r, mut scale) = (0u128, 1u128);
    while i > 0 {
        r = r * N as u128 + rev[(i % N as u64) as usize] as u128;
        i /= N as u64;
        scale *= N as u128;
    }
    r as f64 / scale as f64
}

/// The Halton sequence's first 8 dimensions, rotated by a per-seed
/// Cranley–Patterson shift so different seeds give different sets. The
/// shifts are computed once: this runs for every photon.
pub struct Halton {
    shift: [f64; 8],
}

impl Halton {
    pub fn new(seed: u64) -> Halton {
        let shift = std::array::from_fn(|dim| (mix64(seed.wrapping_add(dim as u64 * 0x1000_0001)) >> 11) as f64 / (1u64 << 53) as f64);
        Halton { shift }
    }

    /// Dimension `dim` (< 8) at `index`, in [0, 1).
    #[inline]
    pub fn at(&self, index: u64, dim: usize) -> f32 {
        let r = match dim {
            0 => (index.reverse_bits() >> 11) as f64 * (1.0 / (1u64 << 53) as f64),
            1 => radical_inverse(&REV3, index),
            2 => radical_inverse(&REV5, index),
            3 => radical_inverse(&REV7, index),
            4 => radical_inverse(&REV11, index),
            5 => radical_inverse(&REV13, index),
            6 => radical_inverse(&REV17, index),
            _ => radical_inverse(&REV19, index),
        };
        let v = r + self.shift[dim & 7];
        let v = if v >= 1.0 { v - 1.0 } else { v };
        (v as f32).min(1.0 - f32::EPSILON / 2.0)
    }
}

/// An orthonormal basis (t, b, n) around unit `n` (Duff et al. 2017).
#[inline]
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Cosine-weighted direction about unit `n` (pdf cos θ / π).
#[inline]
pub fn cosine_hemisphere(n: Vec3, u: [f32; 2]) -> Vec3 {
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let (t, b) = basis(n);
    let z = (1.0 - u[0]).max(0.0).sqrt();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize()
}

/// Uniform direction within the cone of half-angle with cosine `cos_max` about `axis`.
pub fn uniform_cone(axis: Vec3, cos_max: f32, u: [f32; 2]) -> Vec3 {
    let z = 1.0 - u[0] * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let (t, b) = basis(axis);
    (t * (r * phi.cos()) + b * (r * phi.sin()) + axis * z).normalize()
}

/// Uniform point on the unit disk (concentric map keeps strata compact).
pub fn concentric_disk(u: [f32; 2]) -> (f32, f32) {
    let a = 2.0 * u[0] - 1.0;
    let b = 2.0 * u[1] - 1.0;
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) = if a.abs() > b.abs() { (a, PI / 4.0 * (b / a)) } else { (b, PI / 2.0 - PI / 4.0 * (a / b)) };
    (r * phi.cos(), r * phi.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_streams_differ_and_are_uniform() {
        let mut a = Rng::new(1, 0);
        let mut b = Rng::new(1, 1);
        let same = (0..100).filter(|_| a.next_u32() == b.next_u32()).count();
        assert!(same < 3);
        let mut r = Rng::new(7, 3);
        let n = 100_000;
        let mean: f64 = (0..n).map(|_| r.next_f32() as f64).sum::<f64>() / n as f64;
        // Standard error of the mean is 1/sqrt(12 n) ≈ 0.0009.
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
    }

    #[test]
    fn halton_matches_the_radical_inverse_definition() {
        // Base 3: index 5 = 12₃ → 0.21₃ = 2/3 + 1/9; base 2: 6 = 110₂ → 0.011₂ = 3/8.
        assert_eq!(radical_inverse(&REV3, 5), 7.0 / 9.0);
        assert_eq!((6u64.reverse_bits() >> 11) as f64 / (1u64 << 53) as f64, 0.375);
        // A digit at a time, as the definition reads.
        fn reference(b: u64, mut i: u64) -> f64 {
            let (mut f, mut r) = (1.0 / b as f64, 0.0);
            while i > 0 {
                r += f * (i % b) as f64;
                i /= b;
                f /= b as f64;
            }
            r
        }
        let tables: [(u64, &dyn Fn(u64) -> f64); 7] = [
            (3, &|i| radical_inverse(&REV3, i)),
            (5, &|i| radical_inverse(&REV5, i)),
            (7, &|i| radical_inverse(&REV7, i)),
            (11, &|i| radical_inverse(&REV11, i)),
            (13, &|i| radical_inverse(&REV13, i)),
            (17, &|i| radical_inverse(&REV17, i)),
            (19, &|i| radical_inverse(&REV19, i)),
        ];
        let indices = (0..5000).chain([123_456_789, 6_518_141, 1 << 40, u64::MAX / 3, u64::MAX]);
        for i in indices {
            for (b, f) in &tables {
                let (got, want) = (f(i), reference(*b, i));
                assert!((0.0..1.0).contains(&got) && (got - want).abs() < 1e-14, "base {b}, index {i}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn halton_is_stratified() {
        // The first 2^k base-2 points fall one per interval of width 2^-k.
        let mut bins = [0u32; 64];
        for i in 0..64 {
            bins[(Halton::new(0).at(i, 0) * 64.0) as usize] += 1;
        }
        let shifted = bins.iter().filter(|&&c| c == 1).count();
        // A shift moves each point by the same amount, so strata stay one per cell.
        assert_eq!(shifted, 64);
    }

    #[test]
    fn cosine_hemisphere_mean_cosine_is_two_thirds() {
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mut r = Rng::new(2, 2);
        let m = 200_000;
        let mut sum = 0.0f64;
        for _ in 0..m {
            let d = cosine_hemisphere(n, r.next_2d());
            assert!(d.dot(n) >= -1e-6);
            sum += d.dot(n) as f64;
        }
        // E[cos θ] under the cos/π density is 2/3.
        assert!((sum / m as f64 - 2.0 / 3.0).abs() < 0.003);
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(1.0, 2.0, -3.0).normalize()] {
            let (t, b) = basis(n);
            assert!(t.dot(b).abs() < 1e-5 && t.dot(n).abs() < 1e-5 && b.dot(n).abs() < 1e-5);
            assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
        }
    }
}
