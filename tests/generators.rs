//! Native `!` commands in scenes: xform with every option and pipelines of
//! native generators into xform, read natively and compared with reading
//! Radiance's recorded output of the same command
//! (`tests/data/generators/xform/`, by `scripts/record_generators.sh`);
//! and the `file:line: program: ...` errors of bad generator arguments.

use slowlight::scene::parser::{load_files, parse_str, LoadOptions};
use slowlight::scene::{Scene, Shape};
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/generators/xform")
}

fn parse(s: &str) -> Result<Scene, String> {
    parse_str(s, "t.rad", &LoadOptions::default()).map_err(|e| e.to_string())
}

fn numbers(s: &Shape) -> Vec<f32> {
    match s {
        Shape::Polygon { vertices } => vertices.iter().flat_map(|v| v.to_array()).collect(),
        Shape::Sphere { center, radius, .. } => [center.to_array().as_slice(), &[*radius]].concat(),
        Shape::Ring { center, normal, r0, r1 } => [center.to_array(), normal.to_array()].concat().into_iter().chain([*r0, *r1]).collect(),
        Shape::Cylinder { p0, p1, radius, .. } => [p0.to_array(), p1.to_array()].concat().into_iter().chain([*radius]).collect(),
        Shape::Cone { p0, p1, r0, r1, .. } => [p0.to_array(), p1.to_array()].concat().into_iter().chain([*r0, *r1]).collect(),
        Shape::Source { dir, angle } => dir.to_array().into_iter().chain([*angle]).collect(),
    }
}

/// Same surfaces (names, modifiers, types) with geometry equal to f32
/// rounding of Radiance's 12 printed digits, and the same materials.
fn same_scene(ours: &Scene, theirs: &Scene) -> Result<(), String> {
    if ours.surfaces.len() != theirs.surfaces.len() {
        return Err(format!("{} surfaces, Radiance {}", ours.surfaces.len(), theirs.surfaces.len()));
    }
    for (a, b) in ours.surfaces.iter().zip(&theirs.surfaces) {
        let (na, nb) = (numbers(&a.shape), numbers(&b.shape));
        let close = na.len() == nb.len() && na.iter().zip(&nb).all(|(x, y)| (x - y).abs() <= 2e-6 * (1.0 + y.abs()));
        if a.name != b.name || a.modifier != b.modifier || a.shape.type_name() != b.shape.type_name() || !close {
            return Err(format!("surface differs:\n ours {} {} {} {na:?}\n them {} {} {} {nb:?}",
                a.modifier, a.shape.type_name(), a.name, b.modifier, b.shape.type_name(), b.name));
        }
    }
    let mats = |s: &Scene| s.materials.iter().map(|m| (m.name.clone(), m.material.clone())).collect::<Vec<_>>();
    if mats(ours) != mats(theirs) {
        return Err("materials differ".into());
    }
    Ok(())
}

/// The `id: command` lines of the recorded set.
fn commands() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(data().join("commands.txt")).unwrap();
    text.lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split_once(": ").map(|(a, b)| (a.to_string(), b.to_string())).unwrap())
        .collect()
}

#[test]
fn xform_and_pipelines_match_recorded_radiance() {
    let dir = tempfile::tempdir().unwrap();
    for f in ["shapes.rad", "cmd.rad", "args.txt"] {
        std::fs::copy(data().join(f), dir.path().join(f)).unwrap();
    }
    // The generators' material, for outputs that do not define it.
    let mats = dir.path().join("mats.rad");
    std::fs::write(&mats, "void plastic m 0 0 5 .5 .5 .5 0 0\n").unwrap();
    let cmds = commands();
    assert!(cmds.len() >= 17);
    for (id, cmd) in &cmds {
        let run = dir.path().join(format!("{id}_run.rad"));
        std::fs::write(&run, format!("!{cmd}\n")).unwrap();
        let ours = load_files(&[&mats, &run], &LoadOptions::default()).unwrap_or_else(|e| panic!("{id}: {e}"));
        let recorded = data().join(format!("{id}.rad"));
        let theirs = load_files(&[&mats, &recorded], &LoadOptions::default()).unwrap_or_else(|e| panic!("{id} (recorded): {e}"));
        assert!(!theirs.surfaces.is_empty(), "{id}: recorded output has surfaces");
        same_scene(&ours, &theirs).unwrap_or_else(|e| panic!("{id}: {cmd}: {e}"));
    }
}

#[test]
fn comparison_can_fail() {
    let a = parse("void plastic m 0 0 5 .5 .5 .5 0 0\nm sphere s 0 0 4 0 0 0 1\n").unwrap();
    let b = parse("void plastic m 0 0 5 .5 .5 .5 0 0\nm sphere s 0 0 4 0 0 0.0001 1\n").unwrap();
    let c = parse("void plastic m 0 0 5 .5 .5 .5 0 0\nm bubble s 0 0 4 0 0 0 1\n").unwrap();
    assert!(same_scene(&a, &a).is_ok());
    assert!(same_scene(&a, &b).is_err());
    assert!(same_scene(&a, &c).is_err());
}

#[test]
fn bad_generator_arguments_name_file_line_and_program() {
    let cases = [
        ("!genprism m p", "t.rad:1: genprism: usage: genprism material name"),
        ("!genprism m p 2 0 0 1 1", "t.rad:1: genprism: not enough vertices"),
        ("!genprism m p 3 0 0 1 0", "t.rad:1: genprism: 3 vertices need 6 numbers"),
        ("!genprism m p 3 0 0 1 0 x 1", "t.rad:1: genprism: 'x' is not a number"),
        ("!genprism m p 3 0 0 1 0 0 1 -l 0 0", "t.rad:1: genprism: '-l' needs more arguments"),
        ("!genprism m p 3 0 0 1 0 0 1 -l 1 1 0", "t.rad:1: genprism: illegal extrusion vector"),
        ("!genprism m p 3 0 0 1 0 0 1 -r 2", "t.rad:1: genprism: rounding greater than height"),
        ("!genprism m p 3 0 0 0 0 0 1 -r .1", "t.rad:1: genprism: degenerate side in prism"),
        ("!genprism m p 3 0 0 1 0 0 1 -q", "t.rad:1: genprism: unknown option '-q'"),
        ("!genprism m p nofile.txt", "t.rad:1: genprism: nofile.txt: cannot open"),
        ("!genblinds m b 1 1 1", "t.rad:1: genblinds: usage: genblinds mat name"),
        ("!genblinds m b .1 1 1 x 0", "t.rad:1: genblinds: 'x' is not a slat count"),
        ("!genblinds m b .1 1 1 2 0 -q 1", "t.rad:1: genblinds: unknown option '-q'"),
        ("!genblinds m b .5 1 1 2 0 -r .1", "t.rad:1: genblinds: slat depth 0.5 exceeds"),
        ("!genrev m r t 'q(t)' 8", "t.rad:1: genrev: -e:1:11: undefined function `q`"),
        ("!gensurf m s s t 0 '4+' 4 -s", "t.rad:1: gensurf: in '4+': count:1:3: unexpected end of input"),
        ("!genworm m w t 0 0 .1 4 -e 'x=(1'", "t.rad:1: genworm: in 'x=(1': -e:1:5: ')' expected"),
        ("!genrev m r t", "t.rad:1: genrev: usage: genrev material name"),
        ("!gensurf m s s t 0 4 4 -o", "t.rad:1: gensurf: -o writes Wavefront"),
        ("!genworm m w t 0 0 .1 4 -f nowhere.cal", "t.rad:1: genworm: cannot find file 'nowhere.cal'"),
        ("!genbox m b 1 1 1 | xform -t 1 0", "t.rad:1: xform: '-t' needs 3 numbers"),
        ("!xform -t 1 0 0", "t.rad:1: xform: no file given and no command before it"),
        ("!xform -t 1 0 0 | genbox m b 1 1 1", "t.rad:1: genbox: only xform reads the output"),
        ("!genbox m b 1 1 | xform -t 1 0 0", "t.rad:1: genbox: usage"),
    ];
    for (scene, want) in cases {
        let e = parse(scene).unwrap_err();
        assert!(e.starts_with(want), "{scene}: {e}");
    }
}

#[test]
fn pipeline_chains_compose_left_to_right() {
    // genbox's corner 0 0 0 of face 1540 moved by -t, then turned about z, then scaled.
    let s = parse("void plastic m 0 0 5 .5 .5 .5 0 0\n!genbox m b 1 1 1 | xform -t 1 0 0 | xform -rz 90 | xform -s 2\n").unwrap();
    let Shape::Polygon { vertices } = &s.surfaces[0].shape else { panic!() };
    // Face 1540's last vertex is (0,0,0): (1,0,0), then (0,1,0), then (0,2,0).
    assert!((vertices[3] - glam::Vec3::new(0.0, 2.0, 0.0)).length() < 1e-6, "{vertices:?}");
    assert_eq!(s.surfaces[0].name, "b.1540");
    let s = parse("void plastic m 0 0 5 .5 .5 .5 0 0\n!genbox m b 1 1 1 | xform -a 3 -t 2 0 0\n").unwrap();
    assert_eq!(s.surfaces.len(), 18);
    assert_eq!(s.surfaces[17].name, "a2.b.6457");
}
