//! The data, picture, text and spectral patterns end to end: each case of
//! tests/data/pattern_data (a glow square of radiance 1 in z = 0 modified by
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
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data")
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
    let cases = ["spec_flat", "spec_ramp", "spec_narrow", "spec_down", "spec_wide", "spec_three", "specfile_even", "specfile_uneven", "specdata", "specfunc", "specpict6", "specpict12"];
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

/// `slowlight rtrace` on every case: the glow seen directly gives the
/// pattern's value (a diffuse ceiling above the glow, out of the rays'
/// way, gives the map its photons).
#[test]
fn slowlight_rtrace_matches_rtrace() {
    use std::process::{Command, Stdio};
    let tmp = tempfile::tempdir().unwrap();
    let ceiling = tmp.path().join("ceiling.rad");
    std::fs::write(&ceiling, "void plastic grey 0 0 5 .5 .5 .5 0 0\ngrey polygon c 0 0 12 -30 -30 2 -30 30 2 30 30 2 30 -30 2\n").unwrap();
    let map = tmp.path().join("m.tpm");
    let mut cases: Vec<String> = Vec::new();
    for e in std::fs::read_dir(dir()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "out") {
            cases.push(p.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    cases.sort();
    assert_eq!(cases.len(), 31);
    let exe = env!("CARGO_BIN_EXE_slowlight");
    for case in &cases {
        let rad = dir().join(format!("{case}.rad"));
        let o = Command::new(exe)
            .args(["mkpmap", "-fo+", "-apt", map.to_str().unwrap(), "1k", "2.99792458e11"])
            .arg(&rad)
            .arg(&ceiling)
            .output()
            .unwrap();
        assert!(o.status.success(), "{case}: {}", String::from_utf8_lossy(&o.stderr));
        let rays = std::fs::File::open(dir().join(format!("{case}.rays"))).unwrap();
        let o = Command::new(exe)
            .args(["rtrace", "-h", "-ap", map.to_str().unwrap(), "50"])
            .arg(&rad)
            .arg(&ceiling)
            .stdin(Stdio::from(rays))
            .output()
            .unwrap();
        assert!(o.status.success(), "{case}: {}", String::from_utf8_lossy(&o.stderr));
        let got = numbers(&String::from_utf8(o.stdout).unwrap());
        let want = numbers(&std::fs::read_to_string(dir().join(format!("{case}.out"))).unwrap());
        assert_eq!(got.len(), want.len(), "{case}");
        let bad = got.iter().zip(&want).filter(|(g, w)| !close([g[0] as f32, g[1] as f32, g[2] as f32], [w[0], w[1], w[2]])).count();
        // Hit points are single precision: a ray exactly on a glyph edge or
        // on the jump of datavalue one interval past the data (bright2d's
        // (2, 4)) may land on the other side. Allow 1 ray in 500.
        assert!(bad * 500 <= got.len(), "{case}: {bad} of {} rays differ from rtrace", got.len());
    }
}
