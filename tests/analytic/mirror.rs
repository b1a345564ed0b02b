//! A mirror with an alternate material (m_mirror.c): eye rays see the
//! alternate, the light is still redirected by the mirror. The scene
//! (tests/data/radiance/mirror_alternate.rad): a mirror of reflectance .8
//! on the floor with a diffuse pink alternate, a square lamp of radiance L
//! facing down above it, a near-black ceiling that sees the lamp only in
//! the mirror. Checked three ways: the quadrature below against Radiance's
//! recorded rtrace (tests/data/radiance/mirror_alternate.txt), and
//! slowlight's eye rays (ρ/π · E of the alternate), photons stored on the
//! mirror for them (`--direct photons`) and the mirror's caustic on the
//! ceiling against the quadrature.

use crate::support::*;
use glam::Vec3;
use slowlight::pipeline::{DirectMode, EstimateConfig, PointKind, Renderer};
use std::sync::Arc;

const SCENE: &str = include_str!("../data/radiance/mirror_alternate.rad");
const RECORDED: &str = include_str!("../data/radiance/mirror_alternate.txt");
const L: f64 = 1000.0;
const HALF: f64 = 0.05;
const LAMP_Z: f64 = 1.0;
const MIRROR: f64 = 0.8;
const PINK: [f64; 3] = [0.9, 0.5, 0.6];

/// Irradiance at (x, y, z) below the lamp, facing up: ∫ L cos θ cos θ' / d² dA.
fn lamp_below(x: f64, y: f64, z: f64) -> f64 {
    let m = 200;
    let h = LAMP_Z - z;
    let da = (2.0 * HALF / m as f64).powi(2);
    let mut e = 0.0;
    for i in 0..m {
        for j in 0..m {
            let (qx, qy) = (-HALF + (i as f64 + 0.5) * 2.0 * HALF / m as f64, -HALF + (j as f64 + 0.5) * 2.0 * HALF / m as f64);
            let d2 = (qx - x).powi(2) + (qy - y).powi(2) + h * h;
            e += L * h * h / (d2 * d2) * da;
        }
    }
    e
}

/// The expected irradiance at a recorded point: facing up on the floor
/// (the lamp), facing down on the ceiling (its image in the mirror, seen
/// from the ceiling point's own image below the floor).
fn expected(p: [f64; 3], up: bool) -> f64 {
    if up {
        lamp_below(p[0], p[1], p[2])
    } else {
        MIRROR * lamp_below(p[0], p[1], -p[2])
    }
}

/// Recorded rows of one kind ("L" or "E"): their numbers.
fn recorded(kind: &str) -> Vec<Vec<f64>> {
    RECORDED
        .lines()
        .filter_map(|l| l.strip_prefix(kind).filter(|_| !l.starts_with('#')))
        .map(|l| l.split_whitespace().map(|s| s.parse().expect("mirror_alternate.txt: a number")).collect())
        .collect()
}

fn renderer() -> Renderer {
    let scene = scene(SCENE);
    let map = map(&scene, 300_000, 7);
    Renderer::new(Arc::new(world(&scene)), Arc::new(map))
}

#[test]
fn the_quadrature_is_radiance() {
    // Radiance with -ds 0.01 -dj 0 samples the lamp finely: within 0.1 %.
    for r in recorded("E") {
        check_rel(&format!("mirror: Radiance E at {:?}", &r[..3]), r[6], expected([r[0], r[1], r[2]], r[5] > 0.0), 1e-3);
    }
    for r in recorded("L") {
        let e = lamp_below(r[0] + r[3] * r[2], r[1] + r[4] * r[2], 0.0);
        for c in 0..3 {
            check_rel(&format!("mirror: Radiance L[{c}] at {:?}", &r[..3]), r[6 + c], PINK[c] / std::f64::consts::PI * e, 1e-3);
        }
    }
}

#[test]
fn eye_rays_see_the_alternate_and_light_the_mirror() {
    let r = renderer();
    // Eye rays: the alternate's ρ/π times the lamp's light by shadow rays
    // (the indirect light, from a ceiling of reflectance .001, is below
    // 0.1 %). Before the alternate was shown they saw the dark ceiling.
    let cfg = EstimateConfig { n: 200, ..EstimateConfig::default() };
    let mut eye = r.points(&cfg, None, PointKind::Radiance).expect("point tracer");
    for (i, row) in recorded("L").into_iter().enumerate() {
        let (o, d) = (Vec3::new(row[0] as f32, row[1] as f32, row[2] as f32), Vec3::new(row[3] as f32, row[4] as f32, row[5] as f32));
        let v = eye.value(i as u64, o, d);
        for c in 0..3 {
            check_rel(&format!("mirror: eye ray L[{c}] from {o}"), v[c] as f64, row[6 + c], 0.01);
        }
    }
    // The ceiling's light comes from the mirror only: its caustic photons.
    // N = 1000 of them: a relative noise of 1/√N ≈ 3.2 %, within 4σ, plus
    // the RGBE rounding of the flux.
    let n = 1000;
    let tol = 4.0 / (n as f64).sqrt() + 1.0 / 256.0;
    let cfg = EstimateConfig { n, ..EstimateConfig::default() };
    let ceiling: Vec<_> = recorded("E").into_iter().filter(|row| row[5] < 0.0).collect();
    let pts: Vec<_> = ceiling.iter().map(|row| (Vec3::new(row[0] as f32, row[1] as f32, row[2] as f32), Vec3::new(0.0, 0.0, -1.0))).collect();
    for (row, e) in ceiling.iter().zip(r.irradiance(&pts, &cfg, None).expect("irradiance")) {
        check_rel(&format!("mirror: ceiling E at {:?}", &row[..3]), grey(e.map(|v| v as f64)), row[6], tol);
    }
    // On the mirror by its photons alone: those the mirror reflects are
    // stored there too, as the light its alternate shows the eye.
    let cfg = EstimateConfig { n, direct: DirectMode::Photons, gather: Some(0), ..EstimateConfig::default() };
    let floor: Vec<_> = recorded("E").into_iter().filter(|row| row[5] > 0.0).collect();
    let pts: Vec<_> = floor.iter().map(|row| (Vec3::new(row[0] as f32, row[1] as f32, row[2] as f32), Vec3::Z)).collect();
    for (row, e) in floor.iter().zip(r.irradiance(&pts, &cfg, None).expect("irradiance")) {
        check_rel(&format!("mirror: E on the mirror by photons at {:?}", &row[..3]), grey(e.map(|v| v as f64)), row[6], tol);
    }
}
