//! The stored photon record: 28 bytes, `#[repr(C)]`, plain old data so a
//! `.tpm` file can be memory-mapped and cast to `&[Photon]` without a copy.
//!
//! | bytes  | field    | meaning                                                     |
//! |--------|----------|-------------------------------------------------------------|
//! | 0..12  | `pos`    | hit position, scene units (f32 x, y, z)                     |
//! | 12..16 | `s`      | optical path length from the source, scene units (f32)     |
//! | 16..20 | `flux`   | flux in W per channel, Radiance RGBE (shared exponent)      |
//! | 20..23 | `normal` | unit surface normal × 127, rounded (i8 each)                |
//! | 23     | `flags`  | bits 0-1: kd split axis (0 = x, 1 = y, 2 = z, 3 = s); bit 2: caustic; bit 3: 0; bits 4-7: `dir`'s high 4 bits |
//! | 24..26 | `source` | light source index (u16)                                    |
//! | 26     | `bounce` | scatterings before storage that shadow rays do not follow (0 = direct) |
//! | 27     | `dir`    | low 8 bits of the 12-bit travel direction (below); 0 with bits 4-7 = none |
//!
//! `dir` holds the tangential components (u, v) of the photon's unit travel
//! direction d in the frame `any_orthonormal_pair` of the stored normal
//! (computed alike on write and read), 6 bits each: q = round(31·u) +
//! 32 in 1..=63, u in the low 6 bits, v in the high 6. It gives the first
//! order of the photon's wavefront across its neighbourhood: the same light
//! reaches a point x near x_p at s_p + (x − x_p)·d ([`Photon::lead`]), so an
//! estimate at x does not smear a front by the search radius. The step of
//! 1/31 is at most 0.016 r of path at radius r. Maps written without it (all
//! zero) have no lead.
//!
//! `bounce` counts every scattering (diffuse, glossy, mirror reflection,
//! refraction, a prism's redirection, a BSDF's or function material's
//! transmission) except the straight passes that shadow rays make too
//! (glass, trans's specular transmission: `Bsdf::straight_through`), so
//! bounce 0 is exactly the light shadow rays bring. A photon is *caustic*
//! when it has scattered (bounce ≥ 1) by specular lobes only (mirror,
//! refraction, Ward and function lobes; no diffuse one): light a final
//! gather cannot reach (its rays follow non-diffuse surfaces to a source,
//! which they do not count, and take a diffuse surface's diffuse parts
//! only), so the gather adds it at its point.
//! Maps made before this meaning (refraction and the rest at bounce 0, no
//! caustic bit) must be rebuilt for scenes with such surfaces.
//!
//! RGBE uses Radiance's layout (8-bit mantissas, exponent biased by 128,
//! exponent byte 0 = black) but rounds to the nearest mantissa on encode and
//! decodes to the mantissa itself. Radiance instead truncates and decodes to
//! `mantissa + 0.5`; both place the reconstruction at the centre of the
//! quantisation cell, but ours keeps a zero channel exactly zero (Radiance's
//! +0.5 gives a pure-red photon a spurious ~0.2 % of green and blue).
//! The error is at most half a mantissa step: 1/256 of the largest channel,
//! or 1/255.5 when rounding carries into the next exponent.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One stored photon; see the module documentation for the layout.
/// Exactly 28 bytes (checked at compile time).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Photon {
    pos: [f32; 3],
    s: f32,
    flux: [u8; 4],
    normal: [i8; 3],
    flags: u8,
    source: u16,
    bounce: u8,
    dir: u8,
}

/// Size of one record in bytes (also written into `.tpm` headers).
pub const PHOTON_SIZE: usize = 28;
const _: () = assert!(std::mem::size_of::<Photon>() == PHOTON_SIZE);

const AXIS_MASK: u8 = 0b11;
const CAUSTIC: u8 = 0b100;
/// Bits 4-7 of `flags`: the direction code's high bits.
const DIR_SHIFT: u8 = 4;

impl Photon {
    /// Packs a photon; `flux` is in W per channel (negative or NaN channels
    /// are stored as 0), `normal` should be unit length.
    #[inline]
    pub fn new(pos: Vec3, s: f32, flux: [f32; 3], normal: Vec3, source: u16, bounce: u8) -> Photon {
        let pack = |v: f32| round_small(v.clamp(-1.0, 1.0) * 127.0) as i8;
        Photon {
            pos: pos.to_array(),
            s,
            flux: encode_rgbe(flux),
            normal: [pack(normal.x), pack(normal.y), pack(normal.z)],
            flags: 0,
            source,
            bounce,
            dir: 0,
        }
    }

    /// This photon with the unit travel direction `d` (towards the surface)
    /// stored for [`Photon::lead`]; none with a zero normal.
    #[inline]
    pub fn with_direction(mut self, d: Vec3) -> Photon {
        let Some((t1, t2)) = self.tangents() else { return self };
        let q = |v: f32| (round_small(v.clamp(-1.0, 1.0) * 31.0) + 32) as u16;
        let code = q(d.dot(t1)) | q(d.dot(t2)) << 6;
        self.dir = code as u8;
        self.flags = (self.flags & !(0xf << DIR_SHIFT)) | ((code >> 8) as u8) << DIR_SHIFT;
        self
    }

    /// How much further (scene units) the photon's wavefront travels to
    /// reach `x` near it: (x − x_p)·d by the stored direction, 0 without one.
    #[inline]
    pub fn lead(&self, x: Vec3) -> f32 {
        let code = self.dir as u16 | u16::from(self.flags >> DIR_SHIFT) << 8;
        if code == 0 {
            return 0.0;
        }
        let Some((t1, t2)) = self.tangents() else { return 0.0 };
        let un = |q: u16| (q as f32 - 32.0) / 31.0;
        let dx = x - self.pos();
        dx.dot(t1) * un(code & 63) + dx.dot(t2) * un(code >> 6)
    }

    /// The tangent frame of the stored normal; None for a zero normal.
    /// The packed normal / 127 is unit within 1/127, so the frame is
    /// orthonormal within about 1 %, without a square root per photon.
    #[inline]
    fn tangents(&self) -> Option<(Vec3, Vec3)> {
        if self.normal == [0; 3] {
            return None;
        }
        Some((self.packed_normal() * (1.0 / 127.0)).any_orthonormal_pair())
    }

    pub fn pos(&self) -> Vec3 {
        Vec3::from_array(self.pos)
    }

    /// Optical path length from the light source, scene units.
    pub fn s(&self) -> f32 {
        self.s
    }

    /// Flux in W per channel.
    pub fn flux(&self) -> [f32; 3] {
        decode_rgbe(self.flux)
    }

    /// Unit surface normal (zero if the photon was stored with a zero normal).
    pub fn normal(&self) -> Vec3 {
        Vec3::new(
            self.normal[0] as f32,
            self.normal[1] as f32,
            self.normal[2] as f32,
        )
        .normalize_or_zero()
    }

    /// The stored normal as packed: unit length × 127 (± 1), not normalised.
    #[inline]
    pub fn packed_normal(&self) -> Vec3 {
        Vec3::new(self.normal[0] as f32, self.normal[1] as f32, self.normal[2] as f32)
    }

    /// Whether the stored normal is within the cone `cos_min` of unit `n`,
    /// without normalising (queries test this for every candidate): the
    /// packed normal has length 127 ± 1, well inside any useful threshold.
    #[inline]
    pub fn faces(&self, n: Vec3, cos_min: f32) -> bool {
        self.packed_normal().dot(n) > cos_min * 127.0
    }

    /// kd-tree split axis of this node: 0, 1, 2 = x, y, z; 3 = s.
    pub fn axis(&self) -> usize {
        (self.flags & AXIS_MASK) as usize
    }

    pub fn source(&self) -> u16 {
        self.source
    }

    pub fn bounce(&self) -> u8 {
        self.bounce
    }

    /// Scattered by specular lobes only since the source (see the module documentation).
    #[inline]
    pub fn caustic(&self) -> bool {
        self.flags & CAUSTIC != 0
    }

    /// This photon with the caustic bit `yes`.
    pub fn with_caustic(mut self, yes: bool) -> Photon {
        self.flags = (self.flags & !CAUSTIC) | if yes { CAUSTIC } else { 0 };
        self
    }

    /// Coordinate `axis` of the 4D key [x, y, z, s].
    #[inline]
    pub(crate) fn key(&self, axis: usize) -> f32 {
        if axis < 3 {
            self.pos[axis]
        } else {
            self.s
        }
    }

    pub(crate) fn set_axis(&mut self, axis: usize) {
        self.flags = (self.flags & !AXIS_MASK) | (axis as u8 & AXIS_MASK);
    }
}

/// Smallest non-zero value whose exponent fits the biased exponent byte.
const RGBE_MIN: f64 = 1.0 / (1u128 << 127) as f64 / 2.0; // 2^-128

/// `2^e` for `e` within the normal f64 range, built from the bits so it is exact.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

/// `x.round() as i32` for |x| < 2^23 (NaN gives 0), inline: on x86-64
/// `round` is a libm call, and this runs for every stored photon.
#[inline]
fn round_small(x: f32) -> i32 {
    let t = x as i32; // truncates; exact in this range
    let f = x - t as f32; // exact
    t + (f >= 0.5) as i32 - (f <= -0.5) as i32
}

/// `x.round() as u64` for 0 <= x < 2^52, inline like [`round_small`].
/// Through i64: x86-64 converts signed integers in one instruction and
/// unsigned ones in about ten.
#[inline]
fn round_mantissa(x: f64) -> u64 {
    let t = x as i64;
    (t + (x - t as f64 >= 0.5) as i64) as u64
}

fn encode_rgbe(c: [f32; 3]) -> [u8; 4] {
    // `v > 0.0` is false for NaN, so NaN becomes 0; +inf saturates below.
    let c = c.map(|v| {
        if v > 0.0 {
            (v as f64).min(f32::MAX as f64)
        } else {
            0.0
        }
    });
    let d = c[0].max(c[1]).max(c[2]);
    if d < RGBE_MIN {
        return [0; 4];
    }
    // frexp: d = m·2^e with m in [0.5, 1); the largest mantissa is m·256.
    let mut e = ((d.to_bits() >> 52) & 0x7ff) as i32 - 1022;
    let mut scale = pow2(8 - e);
    if round_mantissa(d * scale) >= 256 {
        // Rounding carried out of the mantissa: renormalise.
        e += 1;
        scale = pow2(8 - e);
    }
    let biased = e + 128;
    if biased > 255 {
        return [255; 4];
    }
    let m = c.map(|v| round_mantissa(v * scale) as u8);
    [m[0], m[1], m[2], biased as u8]
}

fn decode_rgbe(c: [u8; 4]) -> [f32; 3] {
    if c[3] == 0 {
        return [0.0; 3];
    }
    let f = pow2(c[3] as i32 - (128 + 8));
    [
        (c[0] as f64 * f) as f32,
        (c[1] as f64 * f) as f32,
        (c[2] as f64 * f) as f32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel_err(a: [f32; 3], b: [f32; 3]) -> f32 {
        let m = a[0].max(a[1]).max(a[2]);
        (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f32::max) / m
    }

    #[test]
    fn inline_rounding_matches_round() {
        let mut xs = vec![f32::NAN, 0.5 - f32::EPSILON / 4.0, 126.5, -126.5, 127.0, -0.0];
        xs.extend((-2600..=2600).map(|i| i as f32 * 0.05));
        for x in xs {
            assert_eq!(round_small(x), x.round() as i32, "{x}");
            if x >= 0.0 {
                assert_eq!(round_mantissa(x as f64), (x as f64).round() as u64, "{x}");
                let y = x as f64 + 0.5 - f64::EPSILON * 64.0;
                assert_eq!(round_mantissa(y), y.round() as u64, "{y}");
            }
        }
    }

    #[test]
    fn layout_is_28_bytes_in_documented_order() {
        let p = Photon::new(
            Vec3::new(1.0, 2.0, 3.0),
            4.0,
            [1.0, 0.5, 0.25],
            Vec3::Z,
            0x0102,
            7,
        );
        let b = bytemuck::bytes_of(&p);
        assert_eq!(b.len(), 28);
        assert_eq!(&b[0..4], &1.0f32.to_le_bytes());
        assert_eq!(&b[12..16], &4.0f32.to_le_bytes());
        // 1.0 = 0.5·2^1 -> exponent byte 129, mantissas 128, 64, 32.
        assert_eq!(&b[16..20], &[128, 64, 32, 129]);
        assert_eq!(&b[20..24], &[0, 0, 127, 0]);
        assert_eq!(&b[24..28], &[0x02, 0x01, 7, 0]);
    }

    #[test]
    fn rgbe_round_trip_error_is_bounded() {
        // Deterministic pseudo-random channels spanning many decades.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..100_000 {
            let scale = 10f64.powf(next() * 60.0 - 30.0);
            let c = [next(), next(), next()].map(|v| (v * scale) as f32);
            let p = Photon::new(Vec3::ZERO, 0.0, c, Vec3::Z, 0, 0);
            let e = rel_err(c, p.flux());
            // Half a step relative to a max mantissa >= 128 (>= 255.5 of the
            // finer step when rounding carried into the next exponent).
            assert!(e <= 1.0 / 255.5 + 1e-6, "{c:?} -> {:?}: {e}", p.flux());
            assert!(e < 1.0 / 128.0);
        }
    }

    #[test]
    fn rgbe_is_unbiased_on_average() {
        // Values spread uniformly across one mantissa step average out.
        let n = 10_000;
        let (mut sum_in, mut sum_out) = (0.0f64, 0.0f64);
        for i in 0..n {
            let v = 1.0 + 0.125 * (i as f32 + 0.5) / n as f32; // fixed max channel
                                                               // Exactly two quantisation steps (1/128 W each at this exponent).
            let g = 0.3 + (2.0 / 128.0) * (i as f32 + 0.5) / n as f32;
            let p = Photon::new(Vec3::ZERO, 0.0, [v, g, 0.0], Vec3::Z, 0, 0);
            sum_in += g as f64;
            sum_out += p.flux()[1] as f64;
        }
        let bias = (sum_out - sum_in) / sum_in;
        // A truncating encoder (without Radiance's +0.5) would sit ~1.3 % low.
        assert!(bias.abs() < 1e-4, "relative bias {bias}");
    }

    #[test]
    fn zero_negative_nan_and_huge_flux() {
        let p = Photon::new(Vec3::ZERO, 0.0, [0.0; 3], Vec3::Z, 0, 0);
        assert_eq!(p.flux(), [0.0; 3]);
        let p = Photon::new(Vec3::ZERO, 0.0, [-1.0, f32::NAN, 2.0], Vec3::Z, 0, 0);
        assert_eq!(p.flux(), [0.0, 0.0, 2.0]);
        let p = Photon::new(Vec3::ZERO, 0.0, [f32::INFINITY, 1.0, 0.0], Vec3::Z, 0, 0);
        assert!(p.flux()[0] > 1e38 && p.flux()[0].is_finite());
        // Below 2^-128 the exponent byte cannot represent the value.
        let p = Photon::new(Vec3::ZERO, 0.0, [1e-39, 0.0, 0.0], Vec3::Z, 0, 0);
        assert_eq!(p.flux(), [0.0; 3]);
    }

    #[test]
    fn rounding_carry_renormalises() {
        // 255.7/256 of a power of two rounds up to the next exponent.
        let v = 255.7 / 256.0;
        let p = Photon::new(Vec3::ZERO, 0.0, [v, 0.0, 0.0], Vec3::Z, 0, 0);
        assert_eq!(p.flux, [128, 0, 0, 129]);
        assert_eq!(p.flux(), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn normal_packing_error() {
        let mut worst = 0.0f32;
        for i in 0..200 {
            for j in 0..100 {
                let phi = i as f32 * std::f32::consts::TAU / 200.0;
                let z = -1.0 + 2.0 * (j as f32 + 0.5) / 100.0;
                let r = (1.0 - z * z).sqrt();
                let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                let m = Photon::new(Vec3::ZERO, 0.0, [1.0; 3], n, 0, 0).normal();
                assert!((m.length() - 1.0).abs() < 1e-6);
                worst = worst.max(n.angle_between(m));
            }
        }
        // Each component is within 0.5/127, so the angle is within ~sqrt(3)·0.5/127.
        assert!(worst < 0.0069, "worst angle {worst}");
    }

    #[test]
    fn the_lead_is_the_wavefront_path_to_a_nearby_point() {
        // A photon at the origin on z = 0, arriving along d: a point x on the
        // surface meets the same plane wavefront (x − x_p)·d further on.
        let d = Vec3::new(0.6, -0.3, -0.74).normalize();
        for n in [Vec3::Z, Vec3::new(0.0, 0.0, -1.0)] {
            let p = Photon::new(Vec3::ZERO, 5.0, [1.0; 3], n, 0, 1).with_direction(d);
            for x in [Vec3::new(0.1, 0.0, 0.0), Vec3::new(-0.05, 0.2, 0.0), Vec3::new(0.0, -0.3, 0.0)] {
                let exact = x.dot(d);
                // Each component is within 0.5/31, each tangent coordinate within |x|.
                assert!((p.lead(x) - exact).abs() <= x.length() * 1.0 / 31.0 + 1e-6, "{n} {x}: {} vs {exact}", p.lead(x));
            }
        }
        // Without a direction (and so in maps written before it) there is no lead.
        let bare = Photon::new(Vec3::ZERO, 5.0, [1.0; 3], Vec3::Z, 0, 1);
        assert_eq!(bare.lead(Vec3::X), 0.0);
        // Straight down the normal: no tangential part, no lead, yet stored.
        let down = bare.with_direction(-Vec3::Z);
        assert_ne!(down, bare);
        assert_eq!(down.lead(Vec3::new(0.3, 0.4, 0.0)), 0.0);
        // The other fields and bits keep their values.
        let mut q = Photon::new(Vec3::ONE, 2.0, [1.0; 3], Vec3::X, 3, 4).with_caustic(true).with_direction(d);
        q.set_axis(3);
        let lead = q.lead(Vec3::new(1.0, 1.2, 0.9));
        assert!((lead - Vec3::new(0.0, 0.2, -0.1).dot(d)).abs() < 0.3 / 31.0);
        assert!(q.caustic() && q.axis() == 3 && q.source() == 3 && q.bounce() == 4 && q.s() == 2.0);
        assert!(!q.with_caustic(false).caustic() && q.with_caustic(false).lead(Vec3::new(1.0, 1.2, 0.9)) == lead);
    }

    #[test]
    fn axis_bits_do_not_disturb_other_fields() {
        let mut p = Photon::new(Vec3::ONE, 2.0, [1.0; 3], Vec3::X, 3, 4);
        let before = p;
        for a in [3, 1, 2, 0, 3] {
            p.set_axis(a);
            assert_eq!(p.axis(), a);
        }
        assert_eq!(p.flags & !AXIS_MASK, 0);
        assert_eq!(
            (p.pos(), p.s(), p.flux(), p.source(), p.bounce()),
            (before.pos(), 2.0, before.flux(), 3, 4)
        );
        // The caustic bit and the axis keep each other.
        let mut c = p.with_caustic(true);
        assert!(c.caustic() && !p.caustic() && c.axis() == 3);
        c.set_axis(1);
        assert!(c.caustic() && c.axis() == 1);
        assert!(!c.with_caustic(false).caustic() && c.with_caustic(false).axis() == 1);
    }
}
