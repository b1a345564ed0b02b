//! A small Lambertian lamp (radiance L, area A) at height h = 2 m over a
//! floor: at horizontal offset ρ the light arrives at t = d/c with
//! d = √(h² + ρ²), and the steady irradiance is
//! E = L·A·cos θ_e·cos θ_r / d² = L·A·h² / d⁴ (θ_e = θ_r, cos θ = h/d).
//! Only direct light is stored: what the floor reflects leaves the scene.

use crate::support::*;
use glam::Vec3;
use slowlight::map::estimate::{Kernel, PhotonFilter, Quantity};

/// Horizontal offset of the probe ring and the lamp distance there.
const RHO: f64 = 1.5;
const D: f64 = 2.5;
/// Points on the ring, 0.39 m apart: more than the 2r ≈ 0.2 m of an
/// estimate, so their errors are independent.
const POINTS: usize = 24;
const N: usize = 400;

fn expected_e(d: f64) -> f64 {
    LAMP_RADIANCE * LAMP_AREA * (LAMP_HEIGHT / d).powi(2) / (d * d)
}

#[test]
fn direct_arrival_time_and_irradiance() {
    let m = map(&scene(&lamp_over_floor(20.0)), 400_000, 1);
    let mut p = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), PhotonFilter::default());
    let pts = ring(POINTS, RHO as f32);

    // (b) Steady irradiance. Each estimate rests on N photons: relative
    // noise ≤ 1/√N (less with the quasi-random emission), so the ring mean
    // is within 4/√(N·POINTS) = 4.1 % unless something is wrong; RGBE
    // rounding of the equal photon fluxes adds at most 1/256.
    let e: Vec<f64> = pts.iter().map(|x| p.at(Quantity::Steady, *x, Vec3::Z, 0.0)).collect();
    let (e_mean, _) = mean_sem(&e);
    let e_want = expected_e(D);
    let tol = 4.0 / ((N * POINTS) as f64).sqrt() + 1.0 / 256.0;
    check_rel("direct: ring-mean steady E (W/m²) vs L·A·cos²θ/d²", e_mean, e_want, tol);

    // (a) Centroid of h(t) over a grid of ±0.5 m of path around d, at
    // every ring point: must be d/c within 1 %. (The photons in a ball
    // spread over ±0.06 m of path, so its statistical error is ~0.1 %.)
    let dt = 0.005 / C;
    let mut centroid = Vec::new();
    for x in &pts {
        let (mut ht, mut h) = (0.0, 0.0);
        for k in -100..=100 {
            let t = D / C + k as f64 * dt;
            let v = p.at(Quantity::Density, *x, Vec3::Z, t);
            ht += v * t;
            h += v;
        }
        centroid.push(ht / h);
    }
    let (c_mean, _) = mean_sem(&centroid);
    check_rel("direct: centroid of h(t) (s) vs d/c", c_mean, D / C, 0.01);
    // No photon arrives before the light could: s ≥ d − (lamp half-diagonal).
    let earliest = m.tree.photons().iter().map(|p| p.s()).fold(f32::INFINITY, f32::min) as f64;
    check_abs("direct: earliest photon's path (m) vs h", earliest, LAMP_HEIGHT, 0.0708);
}

/// A wavefront much sharper than the search ball (directly under the
/// lamp: s ≈ 2 + ρ²/4 varies by ±13 mm across a ball of r ≈ 0.1 m). A
/// 4D ball that keeps growing on both sides of the front to find N photons
/// would integrate to (3/2)·E here (h ∝ (a² + w²Δs²)^(−3/2) away from the
/// front; see docs/estimators.md). The direct photons' `density` instead
/// spreads each photon over a width that does not depend on t, so ∫h dt is
/// the steady E of the same N photons, and the front keeps its width.
#[test]
fn sharp_wavefront_integrates_to_steady() {
    let m = map(&scene(&lamp_over_floor(20.0)), 400_000, 2);
    let mut p = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), PhotonFilter::default());
    let pts = ring(8, 0.25);
    // Path offsets from the front: 0.1 mm steps over ±30 mm (the front and
    // most of its widths of a few mm), then steps growing by 5 % to ±2 m.
    let mut u: Vec<f64> = (0..=300).map(|k| k as f64 * 1e-4).collect();
    while *u.last().unwrap() < 2.0 {
        let next = u.last().unwrap() * 1.05;
        u.push(next);
    }
    let offsets: Vec<f64> = u.iter().rev().map(|v| -v).chain(u.iter().skip(1).copied()).collect();
    let front = (LAMP_HEIGHT * LAMP_HEIGHT + 0.25f64.powi(2)).sqrt();
    let (mut ratio, mut outside) = (Vec::new(), 0.0f64);
    for x in &pts {
        let steady = p.at(Quantity::Steady, *x, Vec3::Z, 0.0);
        let h: Vec<f64> = offsets
            .iter()
            .map(|o| p.at(Quantity::Density, *x, Vec3::Z, (front + o) / C))
            .collect();
        // Trapezoid rule over the uneven grid, dt = ds/c.
        let part = |keep: &dyn Fn(f64) -> bool| -> f64 {
            (1..h.len())
                .filter(|&i| keep(offsets[i]) && keep(offsets[i - 1]))
                .map(|i| 0.5 * (h[i] + h[i - 1]) * (offsets[i] - offsets[i - 1]) / C)
                .sum()
        };
        ratio.push(part(&|_| true) / steady);
        // What lies more than 50 mm of path from the front: the photons in
        // the ball arrive within ±13 mm of it (±5 mm more across the lamp),
        // and their widths reach a quarter of that spread beyond.
        outside = outside.max(part(&|o: f64| o.abs() >= 0.05) / steady);
    }
    let (r, _) = mean_sem(&ratio);
    // The trapezoid rule on 0.1 mm steps against box kernels of a few mm
    // errs by a few % per photon edge at most, and those errors average out
    // over N = 400 photons and 8 points.
    check_abs("direct: ∫h dt / steady at a sharp front", r, 1.0, 0.02);
    assert!(outside == 0.0, "density {outside} of steady lies over 50 mm of path from the front");
}
