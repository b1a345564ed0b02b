//! Eye paths through glass and off glossy surfaces (issue #15's picture
//! pairs): an eye ray follows both the reflected and the transmitted ray
//! at glass, as Radiance's rpict does, so a glow seen through a pane has
//! no noise; a rough highlight is Radiance's Ward lobe (normal.c) and
//! takes `HIGHLIGHT_PROBES` extra rays, which keep its mean (against
//! Radiance's rtrace) and cut its noise.

use crate::support::*;
use glam::Vec3;
use slowlight::pipeline::{EstimateConfig, PointKind, Renderer};
use slowlight::render::frame::HIGHLIGHT_PROBES;
use std::sync::Arc;

/// Radiance's thin-glass transmission at normal incidence (m_glass.c's
/// formulas, as in glass.rs): Fresnel at both faces, the
/// inter-reflections summed, absorption tn.
fn glass_t_normal(tn: f64) -> f64 {
    let n = 1.52f64;
    let r = ((1.0 - n) / (1.0 + n)).powi(2);
    (1.0 - r).powi(2) * tn / (1.0 - r * r * tn * tn)
}

/// Radiance along `rays` (origin, direction), each traced `repeat` times
/// in turn: per ray the mean and the standard deviation of one value
/// (grey, the mean of R, G and B).
fn along(text: &str, rays: &[(Vec3, Vec3)], repeat: usize) -> Vec<(f64, f64)> {
    let sc = scene(text);
    let map = map(&sc, 20_000, 1);
    let renderer = Renderer::new(Arc::new(world(&sc)), Arc::new(map));
    let cfg = EstimateConfig { gather: Some(0), n: 50, ..EstimateConfig::default() };
    let mut tracer = renderer.points(&cfg, None, PointKind::Radiance).expect("a tracer");
    // Each repeat its own random stream (input index i·repeat + j).
    rays.iter()
        .enumerate()
        .map(|(i, &(o, d))| {
            let v: Vec<f64> = (0..repeat).map(|j| grey(tracer.value((i * repeat + j) as u64, o, d).map(|c| c as f64))).collect();
            let (m, _) = mean_sem(&v);
            let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            (m, sd)
        })
        .collect()
}

#[test]
fn a_glow_through_glass_is_seen_at_its_transmission_without_noise() {
    // Glass (tn 0.9) across the view, a glow of radiance 10 behind it, a
    // white patch out of view for the photons; nothing behind the camera,
    // so the reflected branch sees black.
    let text = "void glass pane_glass 0 0 3 .9 .9 .9\n\
        pane_glass polygon pane 0 0 12  -5 0 -5  5 0 -5  5 0 5  -5 0 5\n\
        void glow wall_glow 0 0 4 10 10 10 0\n\
        wall_glow polygon wall 0 0 12  -20 5 -20  20 5 -20  20 5 20  -20 5 20\n\
        void plastic white 0 0 5 .5 .5 .5 0 0\n\
        white polygon patch 0 0 12  -20 4 -20  -20 -20 -20  20 -20 -20  20 4 -20\n";
    let want = 10.0 * glass_t_normal(0.9);
    let got = along(text, &[(Vec3::new(0.0, -3.0, 0.0), Vec3::Y)], 64);
    let (m, sd) = got[0];
    // Both branches every time: the same value for every repeat (a random
    // choice between them would spread it by about 10 × √(R·T)).
    check_rel("through the pane", m, want, 1e-3);
    assert!(sd <= 1e-6 * want, "the value varies between repeats: sd {sd}");
}

#[test]
fn a_rough_highlight_keeps_radiances_mean_with_less_noise() {
    // A black glossy floor (specular 0.05, roughness 0.1) reflecting a
    // panel of radiance 10: pure highlight, no diffuse part.
    let text = include_str!("../data/radiance/gloss.rad");
    let recorded: Vec<Vec<f64>> = include_str!("../data/radiance/gloss.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|s| s.parse().expect("gloss.txt: a number")).collect())
        .collect();
    assert_eq!(recorded.len(), 5);
    let rays: Vec<(Vec3, Vec3)> = recorded
        .iter()
        .map(|v| (Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32), Vec3::new(v[3] as f32, v[4] as f32, v[5] as f32)))
        .collect();
    let repeat = 2000;
    let got = along(text, &rays, repeat);
    for (k, ((m, sd), rec)) in got.iter().zip(&recorded).enumerate() {
        let (want, want_se) = (rec[6], rec[7]);
        // Ours: sd/√repeat; Radiance's mean of 40 runs: its standard error;
        // 4 of both combined.
        let tol = 4.0 * ((sd * sd) / repeat as f64 + want_se * want_se).sqrt();
        check_abs(&format!("ray {k}"), *m, want, tol);
    }
    // At the centre of the highlight one ray hits the panel or misses it.
    // With HIGHLIGHT_PROBES + 1 rays the spread falls by about
    // √(HIGHLIGHT_PROBES + 1); require at least half of that fall.
    // One ray's value is 0 or h ≈ 10 × 0.05 (Ward's sample weight is near 1
    // there), so with mean m its spread is √(m (h − m)).
    let (m, sd) = got[2];
    let single = (m * (0.5 - m)).sqrt();
    let fall = ((HIGHLIGHT_PROBES + 1) as f64).sqrt();
    assert!(sd < single / (0.5 * fall), "sd {sd} at mean {m}: the probes do not cut the one-ray spread {single}");
}
