//! Photons and brute-force references shared by the kd-tree tests.

use crate::base::photon::Photon;
use crate::map::estimate::OnSurface;
use glam::Vec3;
use proptest::prelude::*;

pub(super) fn photon(k: [f32; 4], source: u16) -> Photon {
    // Normals by source, for the estimators' surface test.
    let normal = [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::ONE.normalize()][source as usize % 4];
    Photon::new(
        Vec3::new(k[0], k[1], k[2]),
        k[3],
        [1.0; 3],
        normal,
        source,
        (source % 3) as u8,
    )
}

/// The filters the queries are checked with: none, by source, or the
/// estimators' surface test at the query point `x` (normal +z), which
/// depends on the photon's position.
pub(super) fn filter(kind: u8, x: [f32; 4]) -> impl Fn(&Photon) -> bool {
    let on = OnSurface::new(Vec3::new(x[0], x[1], x[2]), Vec3::Z);
    move |p: &Photon| match kind {
        0 => true,
        1 => accept(p),
        _ => on.holds(p),
    }
}

/// Reference distance, written out independently of `Query::dist2` but
/// with the same operation order so results compare exactly.
pub(super) fn ref_dist2(p: &Photon, x: [f32; 4], w: f32) -> f32 {
    let (a, b) = (p.pos(), p.s());
    let (dx, dy, dz) = (a.x - x[0], a.y - x[1], a.z - x[2]);
    let spatial = dx * dx + dy * dy + dz * dz;
    if w == 0.0 {
        spatial
    } else {
        spatial + (w * (b - x[3])) * (w * (b - x[3]))
    }
}

pub(super) fn accept(p: &Photon) -> bool {
    p.source() != 0
}

pub(super) fn sorted(mut v: Vec<f32>) -> Vec<f32> {
    v.sort_by(f32::total_cmp);
    v
}

/// Coordinates mixing a small lattice (duplicates, ties, equal split
/// keys) with arbitrary values.
pub(super) fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![(0i32..5).prop_map(|v| v as f32 * 0.5), -3.0f32..3.0]
}

pub(super) fn key() -> impl Strategy<Value = [f32; 4]> {
    [coord(), coord(), coord(), coord()]
}

pub(super) fn photons() -> impl Strategy<Value = Vec<Photon>> {
    prop::collection::vec((key(), 0u16..4), 0..400)
        .prop_map(|v| v.into_iter().map(|(k, src)| photon(k, src)).collect())
}

pub(super) fn radius2() -> impl Strategy<Value = f32> {
    prop_oneof![Just(f32::INFINITY), 0.0f32..4.0]
}

pub(super) fn pseudo_random_photons(n: usize) -> Vec<Photon> {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 40) as f32 / (1u64 << 24) as f32
    };
    // Coarse quantisation gives many equal keys, stressing tie handling.
    (0..n)
        .map(|_| {
            let k = [next(), next(), next(), next()].map(|v| (v * 64.0).floor());
            photon(k, (next() * 4.0) as u16)
        })
        .collect()
}
