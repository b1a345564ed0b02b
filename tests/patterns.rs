//! The data, picture, text and spectral patterns end to end: each case of
//! tests/data/patterns (a glow square of radiance 1 in z = 0 modified by
//! one pattern, recorded with Radiance's `rtrace -h -ab 0 -ov`, see
//! make_refs.py there) is read by the scene reader, and the modifier chain
//! evaluated where each recorded ray meets the square must give rtrace's
//! radiance.

use glam::{Vec2, Vec3};
use slowlight::scene::parser::LoadOptions;
use slowlight::scene::Scene;
use slowlight::shading::patterns::{Chains, PatternContext};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/patterns")
}

fn numbers(text: &str) -> Vec<Vec<f64>> {
    text.lines().map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect()).collect()
}

/// The chain's factor and rtrace's radiance at each ray of `case`.
fn compare(case: &str) -> Vec<([f32; 3], [f64; 3])> {
    let d = dir();
    let scene = Scene::load(&[d.join(format!("{case}.rad"))], &LoadOptions::default()).unwrap_or_else(|e| panic!("{case}: {e:#}"));
    let chains = Chains::new(&scene);
    let glow = scene.materials.iter().find(|m| m.name == "g").unwrap();
    let head = glow.modifier.expect("the glow is patterned");
    let rays = numbers(&std::fs::read_to_string(d.join(format!("{case}.rays"))).unwrap());
    let out = numbers(&std::fs::read_to_string(d.join(format!("{case}.out"))).unwrap());
    assert_eq!(rays.len(), out.len(), "{case}");
    rays.iter()
        .zip(&out)
        .map(|(r, o)| {
            // Straight down from z = 1 onto z = 0.
            let at = PatternContext { p: Vec3::new(r[0] as f32, r[1] as f32, 0.0), d: Vec3::NEG_Z, n: Vec3::Z, uv: Vec2::ZERO, t: 1.0 };
            (chains.eval(head, &at).pcol, [o[0], o[1], o[2]])
        })
        .collect()
}

/// Within the single-precision position and colour of the chain.
fn close(a: [f32; 3], b: [f64; 3]) -> bool {
    let m = b.iter().fold(0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).all(|(&x, y)| (x as f64 - y).abs() <= 2e-5 * m + 1e-7)
}

#[test]
fn data_and_picture_patterns_match_rtrace() {
    let mut cases: Vec<String> = ["bright1d", "bright2d", "brightdown", "colordata", "colorpict_tall"].map(String::from).to_vec();
    cases.extend((0..8).map(|k| format!("colorpict{k}")));
    for case in &cases {
        for (got, want) in compare(case) {
            assert!(close(got, want), "{case}: {got:?} vs rtrace {want:?}");
        }
    }
}

#[test]
fn spectral_patterns_match_rtrace() {
    // specfunc's step lies between its samples, so its jitter (random in
    // rtrace, hashed here) does not change the value.
    let cases = ["spec_flat", "spec_ramp", "spec_narrow", "spec_down", "spec_wide", "spec_three", "specfile_even", "specfile_uneven", "specdata", "specfunc"];
    for case in cases {
        for (got, want) in compare(case) {
            assert!(close(got, want), "{case}: {got:?} vs rtrace {want:?}");
        }
    }
}

#[test]
fn text_patterns_match_rtrace() {
    // Points are single precision in the chain: a point within a few 1e-7
    // of a glyph edge may fall on the other side (none do here so far;
    // allow 1 in 2000).
    for case in ["text_line", "text_file", "text_prop", "text_squeeze", "text_zero", "colortext"] {
        let v = compare(case);
        let bad = v.iter().filter(|(g, w)| !close(*g, *w)).count();
        assert!(bad * 2000 <= v.len(), "{case}: {bad} of {} points differ from rtrace", v.len());
    }
}
