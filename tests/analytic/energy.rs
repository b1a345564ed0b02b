//! Energy conservation of photon emission and scattering, counted on the
//! stored photons themselves (no density estimate involved).

use crate::support::*;
use slowlight::map::Photon;

/// Sum of the stored (RGBE-decoded) flux and count of photons whose bounce is in `range`.
fn stored(photons: &[Photon], range: std::ops::RangeInclusive<u8>) -> (f64, u64) {
    photons
        .iter()
        .filter(|p| range.contains(&p.bounce()))
        .fold((0.0, 0), |(f, n), p| (f + flux(p), n + 1))
}

/// RGBE keeps 8 bits of mantissa: each photon's flux is off by at most
/// half a step, 1/256 of its value.
const RGBE: f64 = 1.0 / 256.0;

/// A closed 1 m cube of grey plastic (ρ = 0.5) facing inwards, lit by a
/// `light` sphere of radius 0.02 m at its centre: every photon's first hit
/// is a diffuse wall, so the direct photons carry exactly the emitted power,
/// and Russian roulette keeps the expected flux, so all bounces together
/// carry Φ·(1 + ρ + ρ² + …) = Φ/(1 − ρ).
#[test]
fn closed_box_conserves_power() {
    let text = format!(
        "void plastic wall 0 0 5 0.5 0.5 0.5 0 0\nvoid light bulbmat 0 0 3 500 500 500\nbulbmat sphere bulb 0 0 4 0 0 0 0.02\n{}",
        box_polygons("wall", "room", [-0.5; 3], [0.5; 3], true)
    );
    let m = map(&scene(&text), 200_000, 5);
    let phi = grey(m.header.total_power);
    let emitted = m.header.emitted;
    // Φ = π·L·4πr² for a Lambertian sphere of radiance L.
    let want_phi = std::f64::consts::PI * 500.0 * 4.0 * std::f64::consts::PI * 0.02f64.powi(2);
    check_rel("box: source power (W) vs π·L·4πr²", phi, want_phi, 1e-5);

    let (direct, n_direct) = stored(m.tree.photons(), 0..=0);
    assert_eq!(
        n_direct, emitted,
        "every emitted photon is stored once at its first (diffuse) hit"
    );
    check_rel("box: stored direct flux (W) vs Φ", direct, phi, RGBE);

    // Stores per emitted photon K: geometric, mean 1/(1−ρ) = 2, variance
    // ρ/(1−ρ)² = 2, so the total's relative error is √2/(2√emitted)
    // (0.3 % for 100k): allow 4 of those plus RGBE. Photons that come back
    // to the bulb (share ≈ its area / the walls' = 8e-4 per bounce) are absorbed.
    let (total, _) = stored(m.tree.photons(), 0..=u8::MAX);
    let want = phi / (1.0 - 0.5);
    let tol = 4.0 * 2f64.sqrt() / (2.0 * (emitted as f64).sqrt()) + RGBE + 1e-3;
    check_rel("box: stored flux of all bounces (W) vs Φ/(1−ρ)", total, want, tol);
}

/// The lamp over a 4 m × 4 m floor (half-width a = 2 m at h = 2 m): the
/// share of a small Lambertian emitter's power that reaches a parallel
/// centred square is the view factor F = (4/π)·A/√(1+A²)·atan(A/√(1+A²)),
/// A = a/h (four corner rectangles, each
/// (1/2π)[A/√(1+A²) atan(B/√(1+A²)) + B/√(1+B²) atan(A/√(1+B²))]).
#[test]
fn open_scene_direct_flux_is_view_factor() {
    let m = map(&scene(&lamp_over_floor(2.0)), 200_000, 6);
    let a = 2.0 / LAMP_HEIGHT;
    let q = a / (1.0 + a * a).sqrt();
    let f = 4.0 / std::f64::consts::PI * q * q.atan();
    let phi = grey(m.header.total_power);
    let emitted = m.header.emitted as f64;
    let (direct, n_direct) = stored(m.tree.photons(), 0..=0);
    // Binomial noise of the hit share √(F(1−F)/emitted) ≈ 0.2 % of F for
    // 360k photons: 4σ. The 0.1 m lamp changes F by O((0.05/2)²·F) ≈ 0.06 %.
    let sigma = (f * (1.0 - f) / emitted).sqrt() / f;
    let share = n_direct as f64 / emitted;
    check_rel(
        "open: share of photons stored on the floor vs view factor F",
        share,
        f,
        4.0 * sigma + 1e-3,
    );
    check_rel(
        "open: stored direct flux (W) vs Φ·F",
        direct,
        phi * f,
        4.0 * sigma + 1e-3 + RGBE,
    );
    // What the floor reflects leaves the scene (or is absorbed by the lamp).
    assert_eq!(n_direct as usize, m.tree.len());
}
