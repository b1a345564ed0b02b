//! `illum`, Radiance's secondary source (mkillum's windows), by source.c's
//! rules: its light (radiance times its distribution) is a source of its
//! own; it stops the light of glows (which it stands for) and passes a
//! `light` source's (the sun), as its alternate material.
//!
//! A grey floor (reflectance 0.05: nothing above it reflects, so there is
//! no indirect light) at z = 0 under a 1 × 1 illum at z = 1 facing down,
//! with a sun at the zenith (`light`, 0.5°) and a uniform sky (`glow` of
//! radiance 1 over the upper hemisphere) above. At the floor's centre:
//! E = L_i F + E_sun + (π − F), F the window's projected solid angle
//! (computed here by quadrature): the sky's share through the window is
//! replaced by the illum's light, the sun's passes.
//!
//! Scenes are in metres with c = 299 792 458 units/s.

use glam::Vec3;
use slowlight::base::units::C_METRES_PER_SECOND;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{DirectMode, EstimateConfig, Renderer, World};
use slowlight::scene::parser::{parse_str, LoadOptions};
use std::sync::Arc;

const L_ILLUM: f64 = 2.0;
const L_SUN: f64 = 2e4;

fn scene(illum_modifier: &str) -> String {
    format!(
        "void light solar 0 0 3 {L_SUN} {L_SUN} {L_SUN}
solar source sun 0 0 4 0 0 1 0.5
void glow skyglow 0 0 4 1 1 1 0
skyglow source sky 0 0 4 0 0 1 180
void plastic grey 0 0 5 .05 .05 .05 0 0
grey polygon floor 0 0 12  -4 -4 0  4 -4 0  4 4 0  -4 4 0
{illum_modifier} illum window 1 void 0 3 {L_ILLUM} {L_ILLUM} {L_ILLUM}
window polygon pane 0 0 12  -.5 -.5 1  -.5 .5 1  .5 .5 1  .5 -.5 1
"
    )
}

fn renderer(text: &str) -> Renderer {
    renderer_with(text, &LoadOptions::default())
}

fn renderer_with(text: &str, opts: &LoadOptions) -> Renderer {
    let scene = parse_str(text, "<illum>", opts).expect("test scene parses");
    let world = Arc::new(World::new(scene, Backend::Bvh).expect("accelerator"));
    let settings = MapSettings { command_line: "tests/illum".into(), ..MapSettings::new(1_000_000, C_METRES_PER_SECOND) };
    let map = PhotonMap::build(&world, &settings).expect("map builds");
    Renderer::new(world, Arc::new(map))
}

/// ∫ k(cos θ) cos θ cos θ' / d² dA over the window seen from the origin
/// facing up (θ = θ' at a window parallel to the floor), by the midpoint rule.
fn over_window(k: impl Fn(f64) -> f64) -> f64 {
    let m = 400;
    let mut sum = 0.0;
    for i in 0..m {
        for j in 0..m {
            let (x, y) = (-0.5 + (i as f64 + 0.5) / m as f64, -0.5 + (j as f64 + 0.5) / m as f64);
            let d2 = x * x + y * y + 1.0;
            sum += k(1.0 / d2.sqrt()) / (d2 * d2);
        }
    }
    sum / (m * m) as f64
}

/// The window's projected solid angle seen from the origin.
fn window_form_factor() -> f64 {
    over_window(|_| 1.0)
}

fn sun() -> f64 {
    L_SUN * std::f64::consts::TAU * (1.0 - 0.25f64.to_radians().cos())
}

fn centre(r: &Renderer, cfg: &EstimateConfig) -> f64 {
    let v = r.irradiance(&[(Vec3::new(0.0, 0.0, 0.001), Vec3::Z)], cfg, None).expect("irradiance")[0];
    (v[0] + v[1] + v[2]) as f64 / 3.0
}

#[test]
fn an_illum_replaces_the_sky_behind_it_and_passes_the_sun() {
    let f = window_form_factor();
    let want = L_ILLUM * f + sun() + (std::f64::consts::PI - f);
    let r = renderer(&scene("void"));
    // Shadow rays (direct light here is all there is).
    let got = centre(&r, &EstimateConfig { n: 400, gather: Some(0), ..EstimateConfig::default() });
    assert!((got / want - 1.0).abs() < 0.02, "shadow rays: {got} W/m² vs {want} (F = {f})");
    // The same from the photons alone: sky photons end on the illum, the sun's pass it.
    let photons = centre(&r, &EstimateConfig { n: 2000, gather: Some(0), direct: DirectMode::Photons, ..EstimateConfig::default() });
    assert!((photons / want - 1.0).abs() < 0.06, "photons: {photons} W/m² vs {want}");
}

#[test]
fn an_illum_emits_its_distribution() {
    // brightfunc 2·Dz² where the ray towards the window looks up (Dz > 0): L(θ) = 2 L_ILLUM cos²θ.
    let f = window_form_factor();
    let illum = L_ILLUM * over_window(|cos| 2.0 * cos * cos);
    let want = illum + sun() + (std::f64::consts::PI - f);
    let text = format!("void brightfunc dist 2 2*Dz*Dz . 0 0\n{}", scene("dist"));
    let r = renderer(&text);
    let got = centre(&r, &EstimateConfig { n: 400, gather: Some(0), ..EstimateConfig::default() });
    assert!((got / want - 1.0).abs() < 0.02, "{got} W/m² vs {want}");
    // Without its distribution the window would read L_ILLUM F instead.
    assert!((illum - L_ILLUM * f).abs() > 0.1 * want, "the test tells the two apart");
}

#[test]
fn read_as_its_alternate_an_illum_passes_the_sky() {
    // --illum-as-alternate: the void alternate is clear, the sky and the sun
    // come through whole, and the recorded light is not a source.
    let r = renderer_with(&scene("void"), &LoadOptions { illum_as_alternate: true, ..LoadOptions::default() });
    let want = sun() + std::f64::consts::PI;
    let got = centre(&r, &EstimateConfig { n: 400, gather: Some(0), ..EstimateConfig::default() });
    assert!((got / want - 1.0).abs() < 0.02, "{got} W/m² vs {want}");
    assert!(r.map().header.sources.iter().all(|s| s.kind != "illum"), "the illum is no source");
}
