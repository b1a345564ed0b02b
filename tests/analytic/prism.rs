//! The sun through a `prism1` pane: the light its functions redirect, as
//! photons, against Radiance's radiance rule (m_direct.c: an eye ray's
//! value is coef × the value along its redirection).
//!
//! A 0.5° sun 40° from the zenith travelling towards +x (L = 1e6,
//! E = L Ω = 59.8 W/m²), a horizontal pane at z = 1 from x = −4 to 2 and
//! y = ±2, and a floor of reflectance 0.05 at z = 0; the points are in the
//! pane's shadow, where the light the pane redirects is all there is (the
//! floor reflects little: indirect light below 0.5 % of E). Under the
//! rule, a sun of solid angle Ω redirected to q, whose image has solid
//! angle Ω · dωq/dωd, gives E = coef · L Ω · (dωq/dωd) · cos θq on the floor.
//!
//! - A mirror image across the plane normal to (cos 20°, 0, sin 20°), a
//!   redirection that keeps solid angle (and is its own inverse, as the
//!   functions must be for light both ways): q is straight down,
//!   coef = 0.5, E = 0.5 L Ω = 29.9 W/m². Radiance's rtrace -ab 0 -dj 0
//!   gives 29.906 (its virtual source is exact when solid angle is kept).
//!   The coefficient as a fraction of flux would give 0.5 L Ω cos 40° = 22.9.
//! - q ∝ A d with A = (0 0 −1.3; 0 1 0; −1/1.3 0 0) (A² = 1, |det A| = 1:
//!   dωq/dωd = 1/|A d|³), coef = 1: |A d| = 1.1119, cos θq = 0.4448,
//!   E = L Ω · 0.4448 / 1.1119³ = 19.35 W/m². Radiance follows the rule
//!   with its eye rays: with a 5° distant `glow` of the same L Ω in place
//!   of the sun, which only its indirect rays find, `rtrace -I -ab 1 -aa 0
//!   -ad 400000 -as 0 -lw 1e-9` at (2.01, 0, 0) reads 19.51 (a Monte Carlo
//!   of the rule for that source 19.41). Its virtual source for the sun
//!   (rtrace -ab 0 -dj 0) gives 26.60 = L Ω cos θq: it keeps the sun's
//!   solid angle. The coefficient as a fraction of flux would give 45.8.
//!
//! Scenes are in metres with c = 299 792 458 units/s.

use crate::support::{map, scene, world};
use glam::Vec3;
use slowlight::pipeline::{EstimateConfig, Renderer};
use std::sync::Arc;

fn renderer(prism: &str) -> Renderer {
    let (s, c) = (40f64.to_radians().sin(), 40f64.to_radians().cos());
    let text = format!(
        "void light solar 0 0 3 1e6 1e6 1e6
solar source sun 0 0 4 {} 0 {c} 0.5
void plastic grey 0 0 5 .05 .05 .05 0 0
{prism}
grey polygon floor 0 0 12  -8 -8 0  8 -8 0  8 8 0  -8 8 0
turn polygon pane 0 0 12  -4 -2 1  2 -2 1  2 2 1  -4 2 1
",
        -s
    );
    let sc = scene(&text);
    let m = map(&sc, 400_000, 0);
    Renderer::new(Arc::new(world(&sc)), Arc::new(m))
}

fn sun() -> f64 {
    1e6 * std::f64::consts::TAU * (1.0 - 0.25f64.to_radians().cos())
}

/// Checks the irradiance at four points facing up around (`x`, 0, 0)
/// against `want`, with the gather (which adds these caustic photons at
/// its point) and without it. Each point is a 1000-photon estimate
/// (relative noise ≈ 1/√1000 = 3.2 %, 1.6 % for the mean of four); 2.5σ
/// plus 0.5 % indirect on the mean, 4σ each. Its disc (radius < 0.9 m at
/// the patch's density) stays inside the lit patch and the pane's shadow.
fn check(prism: &str, x: f32, want: f64) {
    let r = renderer(prism);
    let pts: Vec<(Vec3, Vec3)> = [(-0.3, -0.5), (0.3, -0.5), (-0.3, 0.5), (0.3, 0.5)].iter().map(|&(dx, y)| (Vec3::new(x + dx, y, 0.0), Vec3::Z)).collect();
    for cfg in [EstimateConfig { n: 1000, ..EstimateConfig::default() }, EstimateConfig { n: 1000, gather: Some(0), ..EstimateConfig::default() }] {
        let v: Vec<f64> = r.irradiance(&pts, &cfg, None).expect("irradiance").iter().map(|v| (v[0] + v[1] + v[2]) as f64 / 3.0).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean / want - 1.0).abs() < 0.045, "{prism}: {v:.3?} (mean {mean:.3}) vs {want:.3} W/m² (gather {:?})", cfg.gather);
        for e in &v {
            assert!((e / want - 1.0).abs() < 0.13, "{prism}: {v:.3?} vs {want:.3} W/m² (gather {:?})", cfg.gather);
        }
    }
}

#[test]
fn a_prism_that_keeps_solid_angle_passes_coef_times_the_suns_radiance() {
    let (mx, mz) = (20f64.to_radians().cos(), 20f64.to_radians().sin());
    let dot = format!("(Dx*{mx}+Dz*{mz})");
    let m = format!("void prism1 turn 5 .5 Dx-2*{dot}*{mx} Dy Dz-2*{dot}*{mz} . 0 0");
    check(&m, -1.0, 0.5 * sun());
}

#[test]
fn a_prism_that_changes_solid_angle_passes_the_suns_image() {
    let (s, c) = (40f64.to_radians().sin(), 40f64.to_radians().cos());
    let ad = Vec3::new((1.3 * c) as f32, 0.0, (-s / 1.3) as f32);
    let len = ad.length() as f64;
    let want = sun() * (-ad.z as f64 / len) / len.powi(3);
    assert!((want - 19.35).abs() < 0.01, "{want}");
    check("void prism1 turn 5 1 -1.3*Dz Dy -Dx/1.3 . 0 0", 0.0, want);
}
