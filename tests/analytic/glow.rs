//! A sphere `glow` of positive radius lights as Radiance's does: by shadow
//! rays within its radius of the centre (source.c, `srcray`), by ambient
//! rays that travel further than it (m_light.c, `distglow`), so that just
//! beyond the radius a point gets almost nothing. Checked against
//! Radiance's recorded rtrace -ab 1 (tests/data/radiance/glow_proximity.txt)
//! with the glow unrestricted as the scale: E = π L sin²α cos θ.

use crate::support::*;
use glam::Vec3;
use slowlight::pipeline::{EstimateConfig, Renderer};
use std::sync::Arc;

const SCENE: &str = include_str!("../data/radiance/glow_proximity.rad");
const RECORDED: &str = include_str!("../data/radiance/glow_proximity.txt");

/// The glow's irradiance at floor point (x, 0, 0) with no radius (a sphere
/// of radiance 5 and radius .25 at height 1, above the horizon).
fn unrestricted(x: f64) -> f64 {
    let d2 = x * x + 1.0;
    std::f64::consts::PI * 5.0 * 0.25 * 0.25 / d2 / d2.sqrt()
}

#[test]
fn a_sphere_glow_lights_as_radiance_inside_and_beyond_its_radius() {
    let scene = scene(SCENE);
    let map = map(&scene, 100_000, 3);
    let r = Renderer::new(Arc::new(world(&scene)), Arc::new(map));
    let rows: Vec<Vec<f64>> = RECORDED
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|s| s.parse().expect("glow_proximity.txt: a number")).collect())
        .collect();
    let pts: Vec<_> = rows.iter().map(|v| (Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32), Vec3::Z)).collect();
    let got = r.irradiance(&pts, &EstimateConfig { n: 200, ..EstimateConfig::default() }, None).expect("irradiance");
    for (v, e) in rows.iter().zip(got) {
        // Radiance's ambient part varies by 2 % of the full value between
        // runs of 32768 rays; slowlight's shadow rays by less.
        let full = unrestricted(v[0]);
        check_abs(&format!("glow at x = {}", v[0]), grey(e.map(|c| c as f64)), v[6], 0.04 * full);
        if v[0] <= 1.1 {
            check_rel(&format!("glow within its radius at x = {}", v[0]), v[6], full, 0.01);
        }
    }
}
