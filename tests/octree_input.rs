//! Octrees as scene input: octrees made by Radiance's oconv (normal and
//! frozen, `tests/data/octree/`) load into the same model as their `.rad`
//! file; stale and damaged octrees are refused with the file, the byte
//! offset and the reason.

use slowlight::scene::parser::{load_files, LoadOptions};
use slowlight::scene::Scene;
use std::path::Path;
use std::time::{Duration, SystemTime};

const RAD: &str = "tests/data/octree/scene.rad";
const OCT: &str = "tests/data/octree/scene.oct";
const FROZEN: &str = "tests/data/octree/scene_frozen.oct";

fn load(p: &str) -> Result<Scene, String> {
    load_files(&[p], &LoadOptions::default()).map_err(|e| e.to_string())
}

/// The Debug text split into numbers and the rest.
fn tokens(s: &str) -> Vec<Result<f64, String>> {
    let mut out = Vec::new();
    let mut word = String::new();
    for c in s.chars() {
        let numeric = c.is_ascii_digit() || c == '.' || c == '-' || c == 'e';
        if numeric != word.chars().next().is_some_and(|w| w.is_ascii_digit() || w == '.' || w == '-' || w == 'e') && !word.is_empty() {
            out.push(word.parse::<f64>().map_err(|_| word.clone()));
            word.clear();
        }
        word.push(c);
    }
    out.push(word.parse::<f64>().map_err(|_| word.clone()));
    out
}

/// Equal but for numbers, which agree to 1e-6 relative (frozen reals carry
/// a 31-bit mantissa, then become f32).
fn assert_close(a: &str, b: &str) {
    let (ta, tb) = (tokens(a), tokens(b));
    assert_eq!(ta.len(), tb.len(), "{a}\nvs\n{b}");
    for (x, y) in ta.iter().zip(&tb) {
        match (x, y) {
            (Ok(x), Ok(y)) => assert!((x - y).abs() <= 1e-6 * x.abs().max(1.0), "{x} vs {y} in\n{a}\nvs\n{b}"),
            _ => assert_eq!(x, y, "in\n{a}\nvs\n{b}"),
        }
    }
}

/// Surfaces and materials as everything downstream sees them (locations apart).
fn model(s: &Scene) -> Vec<String> {
    let mats = s.materials.iter().map(|m| format!("{} {:?} {:?}", m.name, m.material, m.pattern));
    let surfs = s.surfaces.iter().map(|x| format!("{} {} {:?} {:?}", x.name, x.modifier, x.material, x.shape));
    mats.chain(surfs).chain([format!("{:?}", s.distant)]).collect()
}

/// Makes the committed octree newer than its scene file (a checkout sets
/// both times in no particular order).
fn freshen(p: &str) {
    std::fs::File::options().append(true).open(p).unwrap().set_modified(SystemTime::now()).unwrap();
}

#[test]
fn frozen_octree_loads_like_its_scene_file() {
    let rad = load(RAD).unwrap();
    let frozen = load(FROZEN).unwrap();
    assert_eq!(rad.surfaces.len(), 9);
    let (a, b) = (model(&rad), model(&frozen));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_close(x, y);
    }
    assert_eq!(frozen.files, [Path::new(FROZEN)]);
    // Locations are object numbers: the floor is object 7 (after 5 materials and the alias).
    let floor = frozen.surfaces.iter().find(|s| s.name == "floor").unwrap();
    assert_eq!(floor.loc.to_string(), format!("{FROZEN}:7"));
}

#[test]
fn normal_octree_rereads_its_files() {
    freshen(OCT);
    let rad = load(RAD).unwrap();
    let oct = load(OCT).unwrap();
    assert_eq!(model(&rad), model(&oct));
    assert_eq!(oct.files, [Path::new(OCT), Path::new(RAD)]);
}

#[test]
fn octrees_are_told_by_their_header_not_their_name() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("scene.rad");
    std::fs::copy(FROZEN, &p).unwrap();
    let s = load(p.to_str().unwrap()).unwrap();
    assert_eq!(model(&s).len(), model(&load(FROZEN).unwrap()).len());
}

#[test]
fn stale_octrees_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.oct");
    std::fs::copy(OCT, &old).unwrap();
    let f = std::fs::File::options().append(true).open(&old).unwrap();
    f.set_modified(SystemTime::UNIX_EPOCH + Duration::from_secs(1000)).unwrap();
    let e = load(old.to_str().unwrap()).unwrap_err();
    assert_eq!(e, format!("{}: byte 0: octree stale: '{RAD}' is newer than the octree (run oconv again)", old.display()));

    // The object count follows the file names; one more than the files hold.
    let mut b = std::fs::read(OCT).unwrap();
    let names = format!("{RAD}\0\0");
    let at = b.windows(names.len()).position(|w| w == names.as_bytes()).unwrap() + names.len();
    let count = u32::from_be_bytes(b[at..at + 4].try_into().unwrap());
    b[at..at + 4].copy_from_slice(&(count + 1).to_be_bytes());
    let wrong = dir.path().join("wrong.oct");
    std::fs::write(&wrong, &b).unwrap();
    let e = load(wrong.to_str().unwrap()).unwrap_err();
    assert_eq!(
        e,
        format!("{}: byte 0: octree stale: its files now hold {count} primitives, the octree counted {} (run oconv again)", wrong.display(), count + 1)
    );
}

#[test]
fn damaged_octrees_name_the_offset() {
    let b = std::fs::read(FROZEN).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.oct");
    std::fs::write(&p, &b[..b.len() - 10]).unwrap();
    let e = load(p.to_str().unwrap()).unwrap_err();
    assert!(e.starts_with(&format!("{}: byte ", p.display())) && e.contains("truncated octree: expected"), "{e}");
    // A listed file that is gone.
    let mut b = std::fs::read(OCT).unwrap();
    let at = b.windows(RAD.len()).rposition(|w| w == RAD.as_bytes()).unwrap();
    b[at + RAD.len() - 5] = b'X';
    let gone = dir.path().join("gone.oct");
    std::fs::write(&gone, &b).unwrap();
    let e = load(gone.to_str().unwrap()).unwrap_err();
    assert!(e.starts_with(&format!("{}: byte 0: cannot open 'tests/data/octree/scenX.rad', a scene file the octree lists:", gone.display())), "{e}");
}

#[test]
fn every_command_takes_an_octree() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_slowlight")).args(["check", FROZEN]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text} {}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("surfaces: 9 (1 cone, 1 cylinder, 3 polygons, 1 ring, 2 sources, 1 sphere)"), "{text}");
}
