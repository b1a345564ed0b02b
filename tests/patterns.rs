//! The modifier chain end to end: patterns, textures and mixtures written
//! in the function language, against Radiance's own rtrace, and colour
//! bleeding from a patterned floor.
//!
//! `tests/data/patterns/radiance_ab0.txt` was made with Radiance 6.0a
//! (pyradiance 1.3.1), RAYPATH=.:<pyradiance>/lib, from that folder:
//! `oconv chain.rad > chain.oct; rtrace -h -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -lr 1 -ov chain.oct < rays.txt`.
//! `radiance_lamps_ab0.txt` the same way: `oconv lamps.rad > lamps.oct;
//! rtrace -h -I -ab 0 -av 0 0 0 -dj 0 -ds .01 -dt 0 -dc 1 -lr 1 -ov lamps.oct < lamp_points.txt`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/patterns")
}

/// Runs slowlight in the data folder (RAYPATH: that folder only) and returns its standard output.
fn run(args: &[&str], stdin: Option<&Path>) -> String {
    let mut c = Command::new(env!("CARGO_BIN_EXE_slowlight"));
    c.args(args).current_dir(data()).env("RAYPATH", ".");
    c.stdin(match stdin {
        Some(p) => Stdio::from(std::fs::File::open(p).unwrap()),
        None => Stdio::null(),
    });
    let o = c.output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

fn rows(text: &str) -> Vec<[f64; 3]> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Rays 1–8 look at a glow under a brightfunc × colorfunc chain with
/// transforms, arguments and noise; 9–16 at a glow under a mixfunc of two
/// colorfuncs; 17–24 at a plastic whose normal a texfunc perturbs, lit by a
/// small sphere. Emitters match Radiance to print precision; the textured
/// surface (shadow-ray sampling of the sphere) within 3 %.
#[test]
fn chain_mixture_and_texture_match_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("chain.tpm");
    run(&["mkpmap", "-apt", map.to_str().unwrap(), "20k", "3e8", "chain.rad"], None);
    let got = rows(&run(&["rtrace", "-h", "-ap", map.to_str().unwrap(), "50", "chain.rad"], Some(&data().join("rays.txt"))));
    let want = rows(&std::fs::read_to_string(data().join("radiance_ab0.txt")).unwrap());
    assert_eq!(got.len(), 24);
    assert_eq!(want.len(), 24);
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        let tol = if i < 16 { 1e-5 } else { 0.03 };
        for c in 0..3 {
            assert!((g[c] / w[c] - 1.0).abs() < tol, "ray {}: {g:?} vs Radiance {w:?}", i + 1);
        }
    }
}

/// A red-and-white checkered floor (a colorfunc) gives a pinkish ceiling,
/// as much as a uniform floor of the checker's mean colour does.
#[test]
fn checkered_floor_tints_the_ceiling() {
    let dir = tempfile::tempdir().unwrap();
    let points = dir.path().join("ceiling.txt");
    std::fs::write(&points, ".25 .25 1 0 0 -1\n.5 .2 1 0 0 -1\n.8 .7 1 0 0 -1\n.3 .8 1 0 0 -1\n").unwrap();
    let ceiling = |floor: &str| {
        let map = dir.path().join(format!("{floor}.tpm"));
        run(&["mkpmap", "-apt", map.to_str().unwrap(), "200k", "3e8", "box.rad", floor], None);
        rows(&run(&["rtrace", "-h", "-I", "-ap", map.to_str().unwrap(), "200", "box.rad", floor], Some(&points)))
    };
    let checker = ceiling("checker_floor.rad");
    let uniform = ceiling("uniform_floor.rad");
    for (c, u) in checker.iter().zip(&uniform) {
        // Red over green: the floor's red squares tint the ceiling.
        assert!(c[0] / c[1] > 1.2 && (c[1] - c[2]).abs() < 1e-6 * c[1], "{c:?}");
        for k in 0..3 {
            assert!((c[k] / u[k] - 1.0).abs() < 0.04, "checkered {c:?} vs uniform {u:?}");
        }
    }
}

/// Lamps under a pattern of direction emit their photons from the
/// pattern's table: a cos³ beam and a step (full power one way, a quarter
/// the other) light a floor as Radiance's shadow rays say. One channel is
/// enough (grey). The estimates take N = 5000 photons: 1.4 % noise, so 4.5 %
/// is about three standard deviations (the peak under the beam also
/// loses about 0.7 % to the kernel's width).
#[test]
fn patterned_lamps_light_the_floor_as_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("lamps.tpm");
    run(&["mkpmap", "-apt", map.to_str().unwrap(), "1m", "3e8", "lamps.rad"], None);
    let got = rows(&run(&["rtrace", "-h", "-I", "--direct", "photons", "-ap", map.to_str().unwrap(), "5000", "lamps.rad"], Some(&data().join("lamp_points.txt"))));
    let want = rows(&std::fs::read_to_string(data().join("radiance_lamps_ab0.txt")).unwrap());
    assert_eq!(got.len(), 9);
    assert_eq!(want.len(), 9);
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert!((g[0] / w[0] - 1.0).abs() < 0.045, "point {}: {g:?} vs Radiance {w:?}", i + 1);
    }
}
