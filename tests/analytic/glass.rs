//! Direct light through glass and trans (issues #13, #15): shadow rays pass
//! them as Radiance's do, with glass's transmission at the angle of
//! incidence (m_glass.c) and trans's specular transmission (normal.c).
//! Checked three ways: the sun through each pane against E = L Ω cos θ × T,
//! a lamp and the sun through both against Radiance's recorded rtrace -ab 0
//! (tests/data/radiance/glass_pane.txt), and the direct (bounce 0) photons
//! against the shadow rays, so that shadow rays plus the photons of
//! bounce ≥ 1 count nothing twice.

use crate::support::*;
use glam::Vec3;
use slowlight::base::sampling::Rng;
use slowlight::map::estimate::{Kernel, PhotonFilter, Quantity};
use slowlight::photons::emitter::Emitters;
use slowlight::pipeline::{EstimateConfig, Renderer};
use slowlight::render::direct::DirectLight;
use slowlight::render::distant::DistantDirect;
use slowlight::scene::Scene;
use std::sync::Arc;

const SCENE: &str = include_str!("../data/radiance/glass_pane.rad");
const RECORDED: &str = include_str!("../data/radiance/glass_pane.txt");
/// The sun: 40° from the zenith, radiance per channel, a 0.5° disc.
const SUN: [f64; 3] = [1e6, 9e5, 8e5];
const SUN_ZENITH_DEG: f64 = 40.0;

/// Radiance's thin-glass transmission (m_glass.c, written out from its
/// comments and formulas): Fresnel at both faces, the inter-reflections
/// summed, absorption tn^(1/cos θt).
fn glass_t(cos_i: f64, tn: f64) -> f64 {
    let n = 1.52;
    let cos2 = ((1.0 - 1.0 / (n * n)) + cos_i * cos_i / (n * n)).sqrt();
    let d = tn.powf(1.0 / cos2);
    let r1e = ((cos_i - n * cos2) / (cos_i + n * cos2)).powi(2);
    let r1m = ((1.0 / cos_i - n / cos2) / (1.0 / cos_i + n / cos2)).powi(2);
    0.5 * (1.0 - r1e).powi(2) * d / (1.0 - r1e * r1e * d * d) + 0.5 * (1.0 - r1m).powi(2) * d / (1.0 - r1m * r1m * d * d)
}

/// Shadow-ray direct light of every source of `scene` at `points` (facing up), R G B.
fn direct(scene: &Scene, points: &[Vec3], samples: u32) -> Vec<[f64; 3]> {
    let world = world(scene);
    let emitters = Emitters::from_scene(scene, 1.0);
    let distant = DistantDirect::new(scene, &emitters, &|_| true, &[]).expect("distant sources");
    let direct = DirectLight::new(&emitters, world.accel.as_ref(), samples, None).through(&world.shading).with_distant(distant);
    points.iter().map(|&p| direct.irradiance(p, Vec3::Z, &mut Rng::new(1, 2), 0).map(|v| v as f64)).collect()
}

/// The scene without its lamp: the sun alone.
fn sun_only() -> Scene {
    scene(&SCENE.lines().filter(|l| !l.contains("lamp")).collect::<Vec<_>>().join("\n"))
}

#[test]
fn the_sun_through_glass_and_trans_is_l_omega_cos_theta_times_t() {
    let omega = std::f64::consts::TAU * (1.0 - 0.25f64.to_radians().cos());
    let cos = SUN_ZENITH_DEG.to_radians().cos();
    let open = SUN.map(|l| l * omega * cos);
    // Under the glass (tn .9 .8 .7), in the gap, under trans (C .8 .7 .6,
    // trans .5, all of it specular: 0.5 C).
    let points = [Vec3::new(-3.5, 1.0, 0.001), Vec3::new(0.0, 0.0, 0.001), Vec3::new(3.5, 0.0, 0.001)];
    let t = [[0.9, 0.8, 0.7].map(|tn| glass_t(cos, tn)), [1.0; 3], [0.4, 0.35, 0.3]];
    let got = direct(&sun_only(), &points, 256);
    for (k, (g, t)) in got.iter().zip(t).enumerate() {
        for c in 0..3 {
            // 256 strata of the disc, whose 0.25° change cos θ · T by 0.4 %.
            check_rel(&format!("point {k} channel {c}"), g[c], open[c] * t[c], 1e-4);
        }
    }
}

#[test]
fn a_lamp_and_the_sun_through_the_panes_match_radiance() {
    let recorded: Vec<Vec<f64>> = RECORDED
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|s| s.parse().expect("glass_pane.txt: a number")).collect())
        .collect();
    assert_eq!(recorded.len(), 5);
    let points: Vec<Vec3> = recorded.iter().map(|v| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)).collect();
    let got = direct(&scene(SCENE), &points, 256);
    for (v, g) in recorded.iter().zip(&got) {
        for c in 0..3 {
            // The lamp is 2 % of the light at most: 256 stratified rays over it
            // and Radiance's -ds 0.001 agree far below the 0.1 % allowed.
            check_rel(&format!("({}, {}) channel {c} vs rtrace -ab 0", v[0], v[1]), g[c], v[6 + c], 1e-3);
        }
    }
}

#[test]
fn direct_photons_through_the_panes_carry_what_shadow_rays_bring() {
    // The trans pane now also transmits diffusely (tspec .5): that part is
    // scattered, bounce 1, and no shadow ray's.
    let s = scene(&SCENE.replace("0 0 .5 1\n", "0 0 .5 .5\n"));
    let m = map(&s, 1_000_000, 7);
    const N: usize = 1000;
    let mut probe = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), PhotonFilter { sources: None, bounces: Some((0, 0)), caustic: false });
    let points: Vec<Vec3> = [-4.5f32, -3.5, -2.5, 2.5, 3.5, 4.5].iter().flat_map(|&x| [-1.5f32, 1.5].map(|y| Vec3::new(x, y, 0.001))).collect();
    let shadow = direct(&s, &points, 64);
    for half in [&points[..6], &points[6..]] {
        let first = points.iter().position(|p| p == &half[0]).unwrap();
        let e: Vec<f64> = half.iter().map(|&p| probe.at(Quantity::Steady, p, Vec3::Z, 0.0)).collect();
        let want: f64 = shadow[first..first + half.len()].iter().map(|v| (v[0] + v[1] + v[2]) / 3.0).sum::<f64>() / half.len() as f64;
        // N photons per estimate: ≤ 1/√N each, 4σ over the points, plus RGBE
        // rounding; the lamp's falloff over an estimate's radius adds less.
        let tol = 4.0 / ((N * half.len()) as f64).sqrt() + 1.0 / 256.0;
        check_rel(&format!("direct photons vs shadow rays at x = {}", half[0].x), mean_sem(&e).0, want, tol);
    }
    // The whole estimate (shadow rays, then photons of bounce ≥ 1) against
    // the photons alone: equal to their noise, nothing counted twice.
    let world = Arc::new(world(&s));
    let r = Renderer::new(world, Arc::new(m));
    let pts: Vec<(Vec3, Vec3)> = points.iter().map(|&p| (p, Vec3::Z)).collect();
    let shadowed = r.irradiance(&pts, &EstimateConfig { gather: Some(0), ..EstimateConfig::default() }, None).expect("shadow rays apply");
    let photons = r.irradiance(&pts, &EstimateConfig { gather: Some(0), direct: slowlight::pipeline::DirectMode::Photons, ..EstimateConfig::default() }, None).unwrap();
    let grey = |v: &[f32; 3]| (v[0] + v[1] + v[2]) as f64 / 3.0;
    let (a, b): (f64, f64) = (shadowed.iter().map(grey).sum(), photons.iter().map(grey).sum());
    // The default estimate's 200 photons per point, 12 points: 4σ ≈ 8 %.
    check_rel("shadow rays + indirect photons vs photons alone", a, b, 4.0 / (200.0 * 12.0f64).sqrt() + 1.0 / 256.0);
}
