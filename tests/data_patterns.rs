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

// ---- texdata and the mixtures (tests/data/mixtures, see make_refs.py there) ----

use slowlight::scene::parser::load_files;
use slowlight::scene::{Material, Modifier};

fn mix_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mixtures")
}

/// The scene of a mixture case and its rays' points (x, y) with rtrace's output rows.
fn mix_case(case: &str) -> (Scene, Vec<(Vec3, Vec<f64>)>) {
    let d = mix_dir();
    let scene = Scene::load(&[d.join(format!("{case}.rad"))], &LoadOptions::default()).unwrap_or_else(|e| panic!("{case}: {e:#}"));
    let rays = numbers(&std::fs::read_to_string(d.join(format!("{case}.rays"))).unwrap());
    let out = numbers(&std::fs::read_to_string(d.join(format!("{case}.out"))).unwrap());
    assert_eq!(rays.len(), out.len(), "{case}");
    let rows = rays.iter().zip(out).map(|(r, o)| (Vec3::new(r[0] as f32, r[1] as f32, 0.0), o)).collect();
    (scene, rows)
}

fn down(p: Vec3) -> PatternContext {
    PatternContext { p, d: Vec3::NEG_Z, n: Vec3::Z, uv: Vec2::ZERO, t: 1.0 }
}

/// How many rays show the foreground alone, the background alone and a blend.
fn sides(rows: &[([f32; 3], [f64; 3])], fore: [f64; 3], back: [f64; 3]) -> [usize; 3] {
    let mut n = [0; 3];
    for (_, w) in rows {
        let k = if close(fore.map(|x| x as f32), *w) { 0 } else if close(back.map(|x| x as f32), *w) { 1 } else { 2 };
        n[k] += 1;
    }
    n
}

#[test]
fn pattern_mixtures_match_rtrace() {
    let (red, blue) = ([1.0, 0.2, 0.1], [0.1, 0.3, 1.0]);
    for (case, blends) in [("mixdata", true), ("mixpict", true), ("mixtext", false)] {
        let (scene, rows) = mix_case(case);
        let chains = Chains::new(&scene);
        let head = scene.materials.iter().find(|m| m.name == "g").unwrap().modifier.unwrap();
        let got: Vec<([f32; 3], [f64; 3])> = rows.iter().map(|(p, o)| (chains.eval(head, &down(*p)).pcol, [o[0], o[1], o[2]])).collect();
        let bad = got.iter().filter(|(g, w)| !close(*g, *w)).count();
        // mixtext: a point within a few 1e-7 of a glyph edge may fall on
        // the other side in single precision; none do so far.
        assert!(bad == 0, "{case}: {bad} of {} points differ from rtrace: {:?}", got.len(), got.iter().find(|(g, w)| !close(*g, *w)));
        // Both modifiers show (mixpict's background is void: white).
        let back = if case == "mixpict" { [1.0; 3] } else { blue };
        let n = sides(&got, red, back);
        assert!(n[0] > 0 && n[1] > 0 && (n[2] > 0) == blends, "{case}: fore, back, blends {n:?}");
    }
}

#[test]
fn material_mixtures_match_rtrace() {
    let (g1, g2) = ([2.0f32, 0.5, 0.0], [0.0f32, 0.25, 1.0]);
    for case in ["mixdata_mat", "mixpict_mat", "mixtext_mat"] {
        let (scene, rows) = mix_case(case);
        let chains = Chains::new(&scene);
        let m = scene.materials.iter().find(|m| m.name == "g").unwrap();
        let Material::Mix { fore: Some(_), back: Some(_), coef } = m.material else { panic!("{case}: {:?}", m.material) };
        let mut n = [0; 3];
        for (p, o) in &rows {
            // rtrace shades both glows and blends them by the coefficient.
            let c = chains.coefficient(coef, &down(*p));
            let want = [0, 1, 2].map(|k| c * g1[k] + (1.0 - c) * g2[k]);
            assert!(close(want, [o[0], o[1], o[2]]), "{case} at {p}: coefficient {c} gives {want:?}, rtrace {o:?}");
            n[if c == 1.0 { 0 } else if c == 0.0 { 1 } else { 2 }] += 1;
        }
        assert!(n[0] > 0 && n[1] > 0 && (n[2] > 0) == (case != "mixtext_mat"), "{case}: {n:?}");
    }
}

#[test]
fn texdata_perturbs_the_normal_as_rtrace() {
    let (scene, rows) = mix_case("texdata");
    let (_, plain) = mix_case("tex_plain");
    let chains = Chains::new(&scene);
    let head = scene.materials.iter().find(|m| m.name == "g").unwrap().modifier.unwrap();
    let light = Vec3::new(1.0, 0.5, 2.0).normalize();
    let mut changed = 0;
    for ((p, o), (_, q)) in rows.iter().zip(&plain) {
        let m = chains.eval(head, &down(*p));
        let n = m.normal(Vec3::Z, true, Vec3::NEG_Z);
        let want = Vec3::new(o[3] as f32, o[4] as f32, o[5] as f32);
        assert!((n - want).length() < 2e-6, "at {p}: normal {n} vs rtrace {want}");
        // Diffuse light from the distant source scales with the cosine at
        // the perturbed normal: rtrace's value against the untextured one.
        let ratio = o[0] / q[0];
        let cos = (n.dot(light) / light.z) as f64;
        assert!((ratio - cos).abs() < 1e-5, "at {p}: rtrace's ratio {ratio}, cosines {cos}");
        changed += usize::from((ratio - 1.0).abs() > 0.01);
    }
    assert!(changed * 2 > rows.len(), "{changed} of {} points shaded differently", rows.len());
}

/// The error of loading `text` (as `bad.rad` beside the mixture data).
fn load_error(text: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    for f in ["coef.dat", "coef.hdr", "tx.dat", "ty.dat", "tex.cal", "mix.cal", "helvet.fnt"] {
        std::fs::copy(mix_dir().join(f), tmp.path().join(f)).unwrap();
    }
    std::fs::write(tmp.path().join("two.dat"), "2\n0 1 2\n0 1 2\n1 2\n3 4\n").unwrap();
    let p = tmp.path().join("bad.rad");
    std::fs::write(&p, text).unwrap();
    let e = load_files(&[&p], &LoadOptions::default()).map(|_: Scene| ()).unwrap_err().to_string();
    e.replace(&format!("{}/", tmp.path().display()), "")
}

#[test]
fn mixture_and_texdata_errors_name_the_line() {
    const SIDES: &str = "void colorfunc red 4 1 0 0 .\n0\n0\nvoid colorfunc blue 4 0 0 1 .\n0\n0\n";
    let cases = [
        ("void texdata t 8 px py pz nope.dat ty.dat tx.dat tex.cal Px\n0\n0\n", "bad.rad:1: texdata 't':", "nope.dat"),
        ("void texdata t 8 px py pz tx.dat two.dat tx.dat tex.cal Px\n0\n0\n", "bad.rad:1: texdata 't': two.dat has 2 dimensions, tx.dat has 1", "dimension error"),
        ("void texdata t 7 px py pz tx.dat ty.dat tx.dat tex.cal\n0\n0\n", "bad.rad:1: texdata 't' needs at least 8 string arguments", "found 7"),
        ("void texdata t 8 px py pz two.dat two.dat two.dat tex.cal Px\n0\n0\n", "bad.rad:1: texdata 't' needs 2 coordinate expressions", "found 1"),
        ("void texdata t 8 px py nofunc tx.dat ty.dat tx.dat tex.cal Px\n0\n0\n", "bad.rad:1: texdata 't': undefined function 'nofunc'", ""),
        ("\nvoid mixdata m 6 red blue sc nope.dat mix.cal Px\n0\n0\n", "bad.rad:2: mixdata 'm':", "nope.dat"),
        ("void mixdata m 5 red blue sc coef.dat mix.cal\n0\n0\n", "bad.rad:1: mixdata 'm' needs at least 6 string arguments", "found 5"),
        ("void mixdata m 6 red nobody sc coef.dat mix.cal Px\n0\n0\n", "bad.rad:1: mixdata 'm': undefined modifier 'nobody'", ""),
        ("void mixdata m 6 red blue sc two.dat mix.cal Px\n0\n0\n", "bad.rad:1: mixdata 'm' needs 2 coordinate expressions", ""),
        ("void mixpict m 7 red blue lum nope.hdr mix.cal Px Py\n0\n0\n", "bad.rad:1: mixpict 'm':", "nope.hdr"),
        ("void mixpict m 6 red blue lum coef.hdr mix.cal Px\n0\n0\n", "bad.rad:1: mixpict 'm' needs at least 7 string arguments", "found 6"),
        ("void mixtext m 3 red blue helvet.fnt\n0\n9 0 0 0 1 0 0 0 -1 0\n", "bad.rad:1: mixtext 'm' needs 4 or more strings", "found 3 and 9"),
        ("void mixtext m 5 red blue helvet.fnt . Hi\n0\n8 0 0 0 1 0 0 0 -1\n", "bad.rad:1: mixtext 'm' needs 4 or more strings", "found 5 and 8"),
        ("void mixtext m 5 red blue nope.fnt . Hi\n0\n9 0 0 0 1 0 0 0 -1 0\n", "bad.rad:1: mixtext 'm':", "nope.fnt"),
        ("void mixtext m 5 red blue helvet.fnt . Hi\n0\n9 0 0 0 1 0 0 2 0 0\n", "bad.rad:1: mixtext 'm': illegal motion vector", ""),
    ];
    for (text, start, also) in cases {
        let e = load_error(&format!("{SIDES}{text}"));
        // The sides take 6 lines.
        let start = start.replace("bad.rad:1:", "bad.rad:7:").replace("bad.rad:2:", "bad.rad:8:");
        assert!(e.starts_with(&start) && e.contains(also), "{text}: {e}");
    }
    // A mixture of materials must not be modified (Radiance: inappropriate modifier).
    let e = load_error("void glow a 0 0 4 1 1 1 0\nvoid colorfunc c 4 1 1 1 .\n0\n0\nc mixdata m 6 a void noop coef.dat . Px\n0\n0\n");
    assert!(e.starts_with("bad.rad:5: mixdata 'm' mixes materials and must have modifier void"), "{e}");
}

#[test]
fn mixture_sides_are_the_modifiers_named_before() {
    let (scene, _) = mix_case("mixdata");
    let m: &Modifier = scene.modifiers.iter().find(|m| m.name == "m").unwrap();
    let name = |k: Option<u32>| k.map(|k| scene.modifiers[k as usize].name.as_str());
    let slowlight::scene::ModKind::Mix { fore, back, .. } = &m.kind else { panic!("{:?}", m.kind) };
    assert_eq!((name(*fore), name(*back), m.kind.type_name()), (Some("red"), Some("blue"), "mixdata"));
}
