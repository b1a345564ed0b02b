//! A spotlight's focal distance (Radiance's ray.html: the length of the
//! direction vector is "the distance of the effective focus behind the
//! source center"). Radiance's shadow rays (source.c, `srcray`) scale the
//! source's solid angle at distance d by d²/(d + f)², the cone measured from
//! the point of the source; for a disk of radius r and radiance L at height
//! h facing down, at horizontal offset ρ inside the cone,
//! E = ∫ L·cos²θ/(d + f)² dA, cos θ = h/d, and on its axis in closed form
//! E = 2πL·h²·[F(√(h² + r²)) − F(h)], F(x) = ln(x/(x + f))/f² + 1/(f·(x + f)).
//! Checked three ways: the formula against Radiance's recorded rtrace
//! (tests/data/radiance/spot_focus.txt), slowlight's shadow rays and its
//! direct photons against the formula.

use crate::support::*;
use glam::Vec3;
use slowlight::base::sampling::Rng;
use slowlight::map::estimate::{Kernel, PhotonFilter, Quantity};
use slowlight::photons::emitter::Emitters;
use slowlight::render::direct::DirectLight;

const SCENE: &str = include_str!("../data/radiance/spot_focus.rad");
const RECORDED: &str = include_str!("../data/radiance/spot_focus.txt");
const L: f64 = 100.0;
const F: f64 = 2.0;
const R: f64 = 0.1;
const HEIGHT: f64 = 2.0;
const HALF_ANGLE: f64 = 30.0;

/// E at floor point (x, 0, z) by a polar quadrature of the disk (every
/// source point checked against the cone, as Radiance's `spotout`).
fn expected(x: f64, z: f64) -> f64 {
    let h = HEIGHT - z;
    let (n, m) = (400, 800);
    let cos_half = HALF_ANGLE.to_radians().cos();
    let mut e = 0.0;
    for i in 0..n {
        let rho = (i as f64 + 0.5) / n as f64 * R;
        for j in 0..m {
            let a = std::f64::consts::TAU * (j as f64 + 0.5) / m as f64;
            let (dx, dy) = (x - rho * a.cos(), -rho * a.sin());
            let d = (dx * dx + dy * dy + h * h).sqrt();
            if h / d < cos_half {
                continue;
            }
            e += L * (h / d).powi(2) / (d + F).powi(2) * rho * (R / n as f64) * (std::f64::consts::TAU / m as f64);
        }
    }
    e
}

/// The recorded points: (x, z, E).
fn recorded() -> Vec<(f64, f64, f64)> {
    RECORDED
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|s| s.parse().expect("spot_focus.txt: a number")).collect();
            (v[0], v[2], v[6])
        })
        .collect()
}

#[test]
fn spotlight_focus_matches_radiance() {
    // The quadrature is the closed form on the axis.
    let h = HEIGHT - 0.001;
    let big_f = |x: f64| (x / (x + F)).ln() / (F * F) + 1.0 / (F * (x + F));
    let closed = std::f64::consts::TAU * L * h * h * (big_f((h * h + R * R).sqrt()) - big_f(h));
    check_rel("spot: quadrature vs closed form on the axis", expected(0.0, 0.001), closed, 1e-5);

    let scene = scene(SCENE);
    let world = world(&scene);
    let emitters = Emitters::from_scene(&scene, 1.0);
    let direct = DirectLight::new(&emitters, world.accel.as_ref(), 64, None);
    for (x, z, e_rad) in recorded() {
        let want = expected(x, z);
        // Radiance with -ds 0.01 -dj 0 samples the disk finely: within 0.05 %.
        if want == 0.0 {
            assert_eq!(e_rad, 0.0, "spot: Radiance outside the cone at x = {x}");
        } else {
            check_rel(&format!("spot: Radiance at x = {x} vs the formula"), e_rad, want, 5e-4);
        }
        // 64 stratified shadow rays over a disk whose integrand varies by
        // under 1 % across it: within 0.2 %.
        let got = direct.irradiance(Vec3::new(x as f32, 0.0, z as f32), Vec3::Z, &mut Rng::new(1, 2), 0);
        let got = (got[0] + got[1] + got[2]) as f64 / 3.0;
        if want == 0.0 {
            assert_eq!(got, 0.0, "spot: shadow rays outside the cone at x = {x}");
        } else {
            check_rel(&format!("spot: shadow rays at x = {x} vs the formula"), got, want, 2e-3);
        }
    }
}

#[test]
fn spotlight_focus_photons_match_the_formula() {
    // Everything the floor reflects leaves the scene: all photons are direct.
    let m = map(&scene(SCENE), 400_000, 1);
    const N: usize = 400;
    let mut p = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), PhotonFilter::default());
    // Rings of points 0.13 m and 0.26 m apart, beyond an estimate's 2r ≈ 0.08 m.
    let points = 24;
    for rho in [0.5f32, 1.0] {
        let pts = ring(points, rho);
        let e: Vec<f64> = pts.iter().map(|x| p.at(Quantity::Steady, *x, Vec3::Z, 0.0)).collect();
        let (e_mean, _) = mean_sem(&e);
        // N photons per estimate: relative noise ≤ 1/√N each, 4σ over the
        // points, plus the RGBE rounding of the fluxes.
        let tol = 4.0 / ((N * points) as f64).sqrt() + 1.0 / 256.0;
        check_rel(&format!("spot: photons at ρ = {rho} vs the formula"), e_mean, expected(rho as f64, 0.0), tol);
    }
}
