//! Direct light by shadow rays in a scene with a dielectric, and the light
//! the dielectric refracts as (caustic) photons.
//!
//! A floor of reflectance 0.05 under a 0.5° sun at the zenith (L = 1e6,
//! E = L Ω = 59.8 W/m²), a black square at z = 1 whose shadow has a sharp
//! edge, and a slab of `dielectric` (n = 1.5, no absorption) at 0.5–0.7.
//! The beam leaves a flat slab parallel to itself, so under it
//! E = L Ω T with T = (1 − F)/(1 + F), F = ((n − 1)/(n + 1))² = 0.04 the
//! reflectance of each face at normal incidence (every inner reflection
//! summed): T = 12/13. The floor reflects little, so indirect light
//! (floor, slab's underside, floor) is below 0.5 % of E.
//!
//! Scenes are in metres with c = 299 792 458 units/s.

use glam::Vec3;
use slowlight::base::units::C_METRES_PER_SECOND;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{EstimateConfig, Renderer, World};
use slowlight::scene::parser::{parse_str, LoadOptions};
use std::sync::Arc;

/// A box of `material` from `lo` to `hi`, its faces' normals outwards.
fn slab(material: &str, lo: [f32; 3], hi: [f32; 3]) -> String {
    let [x0, y0, z0] = lo;
    let [x1, y1, z1] = hi;
    let faces = [
        [[x0, y0, z0], [x0, y1, z0], [x1, y1, z0], [x1, y0, z0]],
        [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],
        [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]],
        [[x0, y1, z0], [x0, y1, z1], [x1, y1, z1], [x1, y1, z0]],
        [[x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]],
        [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],
    ];
    let mut out = String::new();
    for (k, f) in faces.iter().enumerate() {
        let v: Vec<String> = f.iter().map(|p| format!("{} {} {}", p[0], p[1], p[2])).collect();
        out += &format!("{material} polygon face{k} 0 0 12 {}\n", v.join("  "));
    }
    out
}

fn renderer() -> Renderer {
    let text = format!(
        "void light solar 0 0 3 1e6 1e6 1e6
solar source sun 0 0 4 0 0 1 0.5
void plastic grey 0 0 5 .05 .05 .05 0 0
void plastic black 0 0 5 0 0 0 0 0
void dielectric water 0 0 5 1 1 1 1.5 0
grey polygon floor 0 0 12  -4 -4 0  4 -4 0  4 4 0  -4 4 0
black polygon blocker 0 0 12  -3 -1 1  -1 -1 1  -1 1 1  -3 1 1
{}",
        slab("water", [1.0, -1.0, 0.5], [3.0, 1.0, 0.7])
    );
    let scene = parse_str(&text, "<caustics>", &LoadOptions::default()).expect("test scene parses");
    let world = Arc::new(World::new(scene, Backend::Bvh).expect("accelerator"));
    let settings = MapSettings { command_line: "tests/caustics".into(), ..MapSettings::new(400_000, C_METRES_PER_SECOND) };
    let map = PhotonMap::build(&world, &settings).expect("map builds");
    Renderer::new(world, Arc::new(map))
}

fn sun() -> f64 {
    1e6 * std::f64::consts::TAU * (1.0 - 0.25f64.to_radians().cos())
}

/// Mean of R, G, B at each point (facing up) for `cfg`.
fn irradiance(r: &Renderer, points: &[Vec3], cfg: &EstimateConfig) -> Vec<f64> {
    let pts: Vec<(Vec3, Vec3)> = points.iter().map(|&p| (p, Vec3::Z)).collect();
    r.irradiance(&pts, cfg, None).expect("irradiance").iter().map(|v| (v[0] + v[1] + v[2]) as f64 / 3.0).collect()
}

#[test]
fn direct_light_is_by_shadow_rays_beside_a_dielectric() {
    // The shadow's edge is at x = −1 (penumbra ±4.4 mm); 2 cm either side.
    // A photon estimate of the direct light would average over its
    // neighbourhood (≈ 20 cm for 1000 photons) and read about half on both.
    let r = renderer();
    let e = sun();
    for cfg in [EstimateConfig { n: 1000, ..EstimateConfig::default() }, EstimateConfig { n: 1000, gather: Some(0), ..EstimateConfig::default() }] {
        let v = irradiance(&r, &[Vec3::new(-0.98, 0.0, 0.0), Vec3::new(-1.02, 0.0, 0.0), Vec3::new(0.0, -2.5, 0.0)], &cfg);
        assert!((v[0] / e - 1.0).abs() < 0.01, "lit side {:.3} vs {e:.3} W/m² (gather {:?})", v[0], cfg.gather);
        assert!(v[1] / e < 0.01, "shadow side {:.3} vs 0 (E = {e:.3} W/m², gather {:?})", v[1], cfg.gather);
        assert!((v[2] / e - 1.0).abs() < 0.01, "open floor {:.3} vs {e:.3} W/m²", v[2]);
    }
}

#[test]
fn light_through_a_dielectric_slab_arrives_as_caustic_photons() {
    // Shadow rays stop at the slab; the refracted sun must come from the
    // photons, with the gather (which adds the caustic photons at its point)
    // and without it. Four points 0.5 m apart, each a 1000-photon estimate
    // (relative noise ≈ 1/√1000 = 3.2 % each, 1.6 % for their mean, less with
    // the tracer's low-discrepancy emission); 2.5σ + 0.5 % indirect on the mean.
    let r = renderer();
    let want = sun() * 12.0 / 13.0;
    let pts = [Vec3::new(1.75, -0.25, 0.0), Vec3::new(2.25, -0.25, 0.0), Vec3::new(1.75, 0.25, 0.0), Vec3::new(2.25, 0.25, 0.0)];
    for cfg in [EstimateConfig { n: 1000, ..EstimateConfig::default() }, EstimateConfig { n: 1000, gather: Some(0), ..EstimateConfig::default() }] {
        let v = irradiance(&r, &pts, &cfg);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean / want - 1.0).abs() < 0.045, "under the slab {v:.3?} (mean {mean:.3}) vs E T = {want:.3} W/m² (gather {:?})", cfg.gather);
        for x in &v {
            assert!((x / want - 1.0).abs() < 0.13, "under the slab {v:.3?} vs E T = {want:.3} W/m² (gather {:?})", cfg.gather);
        }
    }
}
