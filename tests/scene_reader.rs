//! Integration tests of the Radiance scene reader: the Cornell box, includes
//! and `!xform` transforms, `!genbox`, aliases, every error class, refused
//! shell commands, property tests (random input never panics; mutated scenes
//! fail with `file:line` inside the file) and a 100k-polygon timing check.

use glam::Vec3;
use proptest::prelude::*;
use slowlight::scene::parser::{load_files, parse_str, LoadOptions};
use slowlight::scene::{Material, Scene, Shape};
use std::path::Path;

fn opts() -> LoadOptions {
    LoadOptions::default()
}

fn parse(s: &str) -> Result<Scene, String> {
    parse_str(s, "t.rad", &opts()).map_err(|e| e.to_string())
}

fn verts(s: &Scene, i: usize) -> Vec<Vec3> {
    match &s.surfaces[i].shape {
        Shape::Polygon { vertices } => vertices.clone(),
        other => panic!("surface {i} is {other:?}"),
    }
}

fn near(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

fn normal(v: &[Vec3]) -> Vec3 {
    (v[1] - v[0]).cross(v[2] - v[0]).normalize()
}

/// A temporary directory holding one scene file; returns its absolute path.
fn temp_scene(text: &str) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("obj.rad");
    std::fs::write(&path, text).unwrap();
    let p = path.display().to_string();
    (dir, p)
}

#[test]
fn cornell_box_loads() {
    let s = load_files(&["examples/cornell/cornell.rad"], &opts()).unwrap();
    assert_eq!(s.surfaces.len(), 16);
    assert!(s
        .surfaces
        .iter()
        .all(|x| matches!(x.shape, Shape::Polygon { .. }) && x.material.is_some()));
    assert_eq!(s.files, [Path::new("examples/cornell/cornell.rad")]);
    let lamps: Vec<_> = s
        .surfaces
        .iter()
        .filter(|x| matches!(s.material(x.material.unwrap()), Material::Light { .. }))
        .collect();
    assert_eq!(lamps.len(), 1);
}

#[test]
fn cornell_xform_shifts_by_ten() {
    let base = load_files(&["examples/cornell/cornell.rad"], &opts()).unwrap();
    let moved = load_files(&["tests/data/scenes/cornell_xform.rad"], &opts()).unwrap();
    assert_eq!(moved.surfaces.len(), 16);
    for (i, (a, b)) in base.surfaces.iter().zip(&moved.surfaces).enumerate() {
        assert_eq!(a.name, b.name);
        let (va, vb) = (verts(&base, i), verts(&moved, i));
        assert_eq!(va.len(), vb.len());
        for (p, q) in va.iter().zip(&vb) {
            // 1e-3 mm: f32 rounding at coordinates up to ~570 mm.
            assert!(
                near(*p + Vec3::new(10.0, 0.0, 0.0), *q, 1e-3),
                "{}: {p} -> {q}",
                a.name
            );
        }
        assert_eq!(b.loc.line, a.loc.line);
        assert!(b.loc.file.ends_with("examples/cornell/cornell.rad"));
    }
    assert_eq!(moved.files.len(), 2);
}

#[test]
fn nested_includes_resolve_relative_and_compose() {
    let s = load_files(&["tests/data/scenes/include_outer.rad"], &opts()).unwrap();
    let names: Vec<_> = s.surfaces.iter().map(|x| x.name.as_str()).collect();
    assert_eq!(names, ["top.mid.tri", "top.ball"]);
    // leaf: rotated 90° about z by the inner xform, then lifted by 1 in z.
    let want = [
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(0.0, 2.0, 1.0),
        Vec3::new(-1.0, 1.0, 1.0),
    ];
    for (p, q) in verts(&s, 0).iter().zip(want) {
        assert!(near(*p, q, 1e-6), "{p} vs {q}");
    }
    assert_eq!(
        s.surfaces[1].shape,
        Shape::Sphere {
            center: Vec3::new(1.0, 0.0, 1.0),
            radius: 0.5,
            inward: false
        }
    );
    assert!(s.surfaces[0].loc.file.ends_with("sub/leaf.rad"));
    assert_eq!(s.surfaces[1].loc.line, 2);
    assert_eq!(s.files.len(), 3);
}

#[test]
fn include_cycle_is_reported_with_chain() {
    let e = load_files(&["tests/data/scenes/cycle_a.rad"], &opts())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "tests/data/scenes/cycle_b.rad:2: include cycle: tests/data/scenes/cycle_a.rad -> tests/data/scenes/cycle_b.rad -> tests/data/scenes/cycle_a.rad"
    );
}

#[test]
fn missing_include_and_missing_file() {
    let e = load_files(&["tests/data/scenes/missing_include.rad"], &opts())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("tests/data/scenes/missing_include.rad:2: cannot open 'nowhere.rad' (tests/data/scenes/nowhere.rad): "),
        "{e}"
    );
    let e = load_files(&["tests/data/scenes/no_such.rad"], &opts())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("tests/data/scenes/no_such.rad: cannot open: "),
        "{e}"
    );
}

const OBJ: &str = "void plastic grey 0 0 5 .5 .5 .5 0 0
grey polygon tri 0 0 9  1 0 0  2 0 0  1 1 0
grey sphere ball 0 0 4  1 0 0  0.5
grey ring disk 0 0 8  0 0 0  0 0 1  0 1
grey cylinder rod 0 0 7  0 0 0  1 0 0  0.25
grey cone horn 0 0 8  0 0 0  0 1 0  1 0.5
void source sun 0 0 4  1 0 0  0.5
void spotlight spot 0 0 7  1 1 1  40  0 0 -3
void glow halo 0 0 4  1 1 1  2
void dielectric water 0 0 5  .81 .81 .81  1.33 0
";

#[test]
fn xform_rotate_scale_translate() {
    let (_d, obj) = temp_scene(OBJ);
    let s = parse(&format!("!xform -rz 90 -s 2 -t 1 0 0 {obj}")).unwrap();
    // (x, y, z) -> (-y, x, z) -> doubled -> +(1, 0, 0).
    let want = [
        Vec3::new(1.0, 2.0, 0.0),
        Vec3::new(1.0, 4.0, 0.0),
        Vec3::new(-1.0, 2.0, 0.0),
    ];
    for (p, q) in verts(&s, 0).iter().zip(want) {
        assert!(near(*p, q, 1e-6), "{p} vs {q}");
    }
    let t = 1e-6;
    match &s.surfaces[1].shape {
        Shape::Sphere {
            center,
            radius,
            inward: false,
        } => assert!(near(*center, Vec3::new(1.0, 2.0, 0.0), t) && *radius == 1.0),
        o => panic!("{o:?}"),
    }
    match &s.surfaces[2].shape {
        Shape::Ring {
            center,
            normal,
            r0,
            r1,
        } => {
            assert!(
                near(*center, Vec3::new(1.0, 0.0, 0.0), t)
                    && near(*normal, Vec3::Z, t)
                    && (*r0, *r1) == (0.0, 2.0)
            )
        }
        o => panic!("{o:?}"),
    }
    match &s.surfaces[3].shape {
        Shape::Cylinder { p0, p1, radius, .. } => {
            assert!(
                near(*p0, Vec3::new(1.0, 0.0, 0.0), t)
                    && near(*p1, Vec3::new(1.0, 2.0, 0.0), t)
                    && *radius == 0.5
            )
        }
        o => panic!("{o:?}"),
    }
    match &s.surfaces[4].shape {
        Shape::Cone {
            p0,
            p1,
            r0,
            r1,
            inward: false,
        } => {
            assert!(
                near(*p0, Vec3::new(1.0, 0.0, 0.0), t)
                    && near(*p1, Vec3::new(-1.0, 0.0, 0.0), t)
                    && (*r0, *r1) == (2.0, 1.0)
            )
        }
        o => panic!("{o:?}"),
    }
    match &s.surfaces[5].shape {
        Shape::Source { dir, angle } => assert!(near(*dir, Vec3::Y, t) && *angle == 0.5),
        o => panic!("{o:?}"),
    }
    let m: Vec<_> = s.materials.iter().map(|m| &m.material).collect();
    match m[1] {
        Material::Spotlight { dir, angle, .. } => {
            assert!(near(*dir, Vec3::new(0.0, 0.0, -6.0), t) && *angle == 40.0)
        }
        o => panic!("{o:?}"),
    }
    assert_eq!(
        m[2],
        &Material::Glow {
            color: [1.0; 3],
            max_rad: 4.0
        }
    );
    // Transmission per unit length: 0.81 over a doubled length is 0.9.
    match m[3] {
        Material::Dielectric { color, .. } => assert!(color.iter().all(|c| (c - 0.9).abs() < 1e-6)),
        o => panic!("{o:?}"),
    }
}

#[test]
fn xform_mirror_keeps_normals_right() {
    // Normal +x; mirrored in x it must face -x.
    let (_d, obj) = temp_scene("void polygon p 0 0 9 0 0 0 0 1 0 0 0 1\n");
    let s = parse(&format!("!xform {obj}\n!xform -mx {obj}\n!xform -I {obj}")).unwrap();
    assert!(near(normal(&verts(&s, 0)), Vec3::X, 1e-6));
    assert!(near(normal(&verts(&s, 1)), -Vec3::X, 1e-6));
    assert_eq!(verts(&s, 1)[0], Vec3::new(0.0, 0.0, 1.0), "order reversed");
    assert!(
        near(normal(&verts(&s, 2)), -Vec3::X, 1e-6),
        "-I turns it around"
    );
}

#[test]
fn xform_arrays_repeats_names_and_modifiers() {
    let (_d, obj) =
        temp_scene("void plastic grey 0 0 5 .5 .5 .5 0 0\ngrey sphere b 0 0 4 0 0 0 1\n");
    let s = parse(&format!(
        "void plastic red 0 0 5 1 0 0 0 0\n!xform -a 3 -t 2 0 0 {obj}\n!xform -n row -m red -a 2 -t 0 5 0 {obj}\n\
         !xform -i 2 -t 1 0 0 {obj}\n!xform -I {obj}"
    ))
    .unwrap();
    let got: Vec<_> = s
        .surfaces
        .iter()
        .map(|x| match x.shape {
            Shape::Sphere { center, inward, .. } => {
                (x.name.as_str(), x.modifier.as_str(), center, inward)
            }
            _ => panic!(),
        })
        .collect();
    let v = Vec3::new;
    assert_eq!(
        got,
        [
            ("a0.b", "grey", v(0.0, 0.0, 0.0), false),
            ("a1.b", "grey", v(2.0, 0.0, 0.0), false),
            ("a2.b", "grey", v(4.0, 0.0, 0.0), false),
            ("row.0.b", "red", v(0.0, 0.0, 0.0), false),
            ("row.1.b", "red", v(0.0, 5.0, 0.0), false),
            ("b", "grey", v(2.0, 0.0, 0.0), false),
            ("b", "grey", v(0.0, 0.0, 0.0), true),
        ]
    );
    assert_eq!(
        s.surfaces[3].material,
        Some(0),
        "-m red uses the material 'red'"
    );
    let e = parse(&format!("!xform -m nosuch {obj}")).unwrap_err();
    assert!(
        e.ends_with(":2: undefined modifier 'nosuch' (given by xform -m)"),
        "{e}"
    );
    let e = parse("\n!xform -t 1 0 0 -n late x.rad").unwrap_err();
    assert!(
        e.starts_with("t.rad:2: xform: command line error at '-n'"),
        "{e}"
    );
}

#[test]
fn genbox_in_scene_and_inside_xform() {
    let s = parse("void plastic grey 0 0 5 .5 .5 .5 0 0\n!genbox grey box 1 2 3\n").unwrap();
    assert_eq!(s.surfaces.len(), 6);
    assert_eq!(s.surfaces[0].name, "box.1540");
    assert_eq!(s.surfaces[0].loc.line, 2);
    assert_eq!(
        verts(&s, 0),
        [
            Vec3::X,
            Vec3::new(1.0, 0.0, 3.0),
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::ZERO
        ]
    );
    // Every face points outward: away from the box centre.
    let c = Vec3::new(0.5, 1.0, 1.5);
    for i in 0..6 {
        let v = verts(&s, i);
        assert!(normal(&v).dot(v[0] - c) > 0.0, "face {i}");
    }
    let (_d, obj) = temp_scene("!genbox grey b 1 1 1 -r .1\n");
    let s = parse(&format!(
        "void plastic grey 0 0 5 .5 .5 .5 0 0\n!xform -t 5 0 0 {obj}"
    ))
    .unwrap();
    assert_eq!(s.surfaces.len(), 26);
    match &s.surfaces[25].shape {
        Shape::Sphere { center, radius, .. } => {
            assert!(near(*center, Vec3::new(5.9, 0.9, 0.9), 1e-6) && (*radius - 0.1).abs() < 1e-7)
        }
        o => panic!("{o:?}"),
    }
    let e = parse("!genbox grey box 1 2").unwrap_err();
    assert!(e.starts_with("t.rad:1: genbox: usage"), "{e}");
}

#[test]
fn aliases_and_redefinition() {
    let s = parse(
        "void plastic grey 0 0 5 .5 .5 .5 0 0\n\
         void alias g2 grey\n\
         inherit alias g3 g2\n\
         g3 sphere a 0 0 4 0 0 0 1\n\
         void plastic grey 0 0 5 .9 .9 .9 0 0\n\
         grey sphere b 0 0 4 0 0 0 1\n\
         g2 sphere c 0 0 4 0 0 0 1\n",
    )
    .unwrap();
    let mats: Vec<_> = s.surfaces.iter().map(|x| x.material).collect();
    assert_eq!(mats, [Some(0), Some(1), Some(0)]);
    assert_eq!(s.materials.len(), 2);
    let e = parse("void plastic grey 0 0 5 .5 .5 .5 0 0\n\nvoid alias g nosuch").unwrap_err();
    assert_eq!(
        e,
        "t.rad:3: alias 'g' refers to undefined modifier 'nosuch'"
    );
    let e = parse("void plastic a 0 0 5 .5 .5 .5 0 0\nvoid plastic b 0 0 5 1 1 1 0 0\na alias c b")
        .unwrap_err();
    assert!(
        e.starts_with("t.rad:3: alias 'c' would put material 'b' under material 'a'"),
        "{e}"
    );
    let e = parse("void plastic a 0 0 5 .5 .5 .5 0 0\na plastic b 0 0 5 1 1 1 0 0").unwrap_err();
    assert!(
        e.starts_with("t.rad:2: plastic 'b' cannot be modified by material 'a'"),
        "{e}"
    );
}

#[test]
fn each_error_class_names_file_and_line() {
    let cases = [
        ("void xyz a 0 0 0", "t.rad:1: unknown primitive type 'xyz'"),
        ("\nvoid brightfunc sky 2 nosuchvar . 0 0", "t.rad:2: brightfunc 'sky': t.rad: brightfunc 'sky' string 1:1:1: undefined variable `nosuchvar`"),
        ("void polygon p 0 0\n7 0 0 0 1 0 0 0", "t.rad:2: polygon 'p' needs a multiple of 3 reals (at least 9), found 7"),
        ("void sphere s 0 0 3 0 0 0", "t.rad:1: sphere 's' needs 4 reals (x y z radius), found 3"),
        ("void plastic x 0 0 5 1 1\n'1' 0 0", "t.rad:2: expected a real number for argument 3 of plastic 'x', found '1'"),
        ("void plastic x 0 0 5 1 1 abc 0 0", "t.rad:1: expected a real number for argument 3 of plastic 'x', found 'abc'"),
        ("void plastic x 0 0 5 1 1 nan 0 0", "t.rad:1: real argument 3 of plastic 'x' is not a finite single-precision number: 'nan'"),
        ("void plastic x 0 0 5 1 1 1e999 0 0", "t.rad:1: real argument 3 of plastic 'x' is not a finite single-precision number: '1e999'"),
        ("void plastic x 0 0 5 1 # c\n", "t.rad:1: expected a real number for argument 2 of plastic 'x', found '#' (comments and commands cannot appear inside a primitive)"),
        ("\n\nred polygon p 0 0 9 0 0 0 1 0 0 0 1 0", "t.rad:3: undefined modifier 'red'"),
        ("void plastic x\n0\n0\n5 1\n1\n", "t.rad:5: unexpected end of file: expected 5 reals for plastic 'x', found 2"),
        ("void plastic", "t.rad:1: unexpected end of file: expected an identifier after 'void plastic'"),
        ("void plastic x 0 0 1000000000000 1", "t.rad:1: absurd number of real arguments for plastic 'x': 1000000000000 (at most 16777216)"),
        ("void plastic x 0 0 99999 1 2", "t.rad:1: unexpected end of file: expected 99999 reals for plastic 'x', found 2"),
        ("void plastic x -1 0 5 1 1 1 0 0", "t.rad:1: expected the number of string arguments for plastic 'x', found '-1'"),
        ("void plastic x 0 0 5 1 1 1 0 0\nvoid\u{7}", "t.rad:2: control character 0x07 in the scene text (is this a binary file?)"),
        ("void antimatter a 1 nosuch 0 0", "t.rad:1: undefined modifier 'nosuch'"),
        ("void illum i 1 nosuch 0 3 1 1 1", "t.rad:1: undefined modifier 'nosuch'"),
        ("void glass g 0 0 5 1 1 1 1 1", "t.rad:1: glass 'g' needs 3 or 4 reals (red green blue [index]), found 5"),
        ("void mirror m 2 a b 0 3 1 1 1", "t.rad:1: mirror 'm' takes at most 1 string argument (the alternate material), found 2"),
        ("inherit sphere s 0 0 4 0 0 0 1", "t.rad:1: 'inherit' can only be the modifier of an alias"),
        ("!", "t.rad:1: empty command after '!'"),
    ];
    for (text, want) in cases {
        assert_eq!(parse(text).unwrap_err(), want, "{text:?}");
    }
}

#[test]
fn binary_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bin.rad");
    std::fs::write(&path, b"void plastic x\n0 0 5 1 1 1 0 0\n\xff\xfe\x00junk").unwrap();
    let e = load_files(&[&path], &opts()).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}:3: invalid UTF-8 (byte 0xff): not a Radiance scene text (is this a binary file?)",
            path.display()
        )
    );
}

#[test]
fn shell_commands_are_refused_and_not_run() {
    let dir = tempfile::tempdir().unwrap();
    let flag = dir.path().join("flag");
    let scene = format!(
        "void plastic x 0 0 5 1 1 1 0 0\n!touch {}\n",
        flag.display()
    );
    let e = parse(&scene).unwrap_err();
    assert_eq!(
        e,
        format!("t.rad:2: refusing to run shell command 'touch {}' found in the scene (pass --allow-shell to allow it)", flag.display())
    );
    assert!(!flag.exists(), "the refused command must not run");
    // A pipeline is native only when every program in it is.
    let e = parse("!genbox m b 1 1 1 | sed s/m/n/ | xform -t 1 0 0").unwrap_err();
    assert!(
        e.starts_with("t.rad:1: refusing to run shell command 'genbox m b 1 1 1 | sed s/m/n/ | xform -t 1 0 0'"),
        "{e}"
    );
}

#[test]
fn allowed_shell_output_is_parsed_in_place() {
    let yes = LoadOptions { allow_shell: true, ..LoadOptions::default() };
    let s = parse_str(
        "!echo void plastic sh 0 0 5 1 1 1 0 0\nsh sphere b 0 0 4 0 0 0 1\n",
        "t.rad",
        &yes,
    )
    .unwrap();
    assert_eq!(s.materials[0].name, "sh");
    assert_eq!(s.materials[0].loc.line, 1);
    assert_eq!(s.surfaces[0].material, Some(0));
    let e = parse_str(
        "\n!printf 'void plastic a 0 0 5 1 1 1 0 0\\nvoid bogus b'",
        "t.rad",
        &yes,
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("t.rad:2 (output of 'printf"), "{e}");
    assert!(e.ends_with("):2: unknown primitive type 'bogus'"), "{e}");
    let e = parse_str("!exit 3", "t.rad", &yes).unwrap_err().to_string();
    assert!(
        e.starts_with("t.rad:1: shell command 'exit 3' failed"),
        "{e}"
    );
}

#[test]
fn sky_generators_report_at_the_command_line() {
    // Whatever the sky module returns, failures are placed at this line.
    if let Err(e) = parse("\n!gensky 3 21 12 +s") {
        assert!(e.starts_with("t.rad:2"), "{e}");
    }
}

#[test]
fn hundred_thousand_polygons_parse_fast() {
    let mut text = String::from("void plastic m 0 0 5 .5 .5 .5 0 0\n");
    for i in 0..100_000 {
        let x = i as f32 * 0.01;
        text += &format!("m polygon p{i}\n0\n0\n9 {x} 0 0  {x} 1 0  {x} 0 1\n");
    }
    let t = std::time::Instant::now();
    let s = parse(&text).unwrap();
    let dt = t.elapsed();
    assert_eq!(s.surfaces.len(), 100_000);
    // Typically ~0.1 s; generous for a loaded 2-core machine.
    assert!(dt.as_secs_f64() < 2.0, "took {dt:?}");
}

/// A valid scene touching most of the grammar, for mutation tests.
const BASE: &str = "# mutation base
void plastic grey
0
0
5 .5 .5 .5 0 .01
void light lamp 0 0 3 10 10 10
void alias g2 grey
void glass win 0 0 3 .9 .9 .9
void illum il 1 win 0 3 1 1 1
grey polygon floor
0
0
12 0 0 0  1 0 0  1 1 0  0 1 0
g2 sphere ball 0 0 4 .5 .5 .5 .25
lamp ring disk 0 0 8 .5 .5 1  0 0 -1  0 .1
grey cone horn 0 0 8 0 0 0 0 0 1 .2 .1
grey cylinder rod 0 0 7 0 0 0 1 0 0 .05
void antimatter hole 1 grey 0 0
!genbox grey box 1 1 1 -b .1
void source sun 0 0 4 0 0 1 .5
";

const JUNK: &[&str] = &[
    "nan",
    "inf",
    "1e999",
    "-1",
    "0",
    "3",
    "9",
    "1000000000000",
    "x",
    "\"",
    "'",
    "#",
    "!",
    "alias",
    "void",
    "polygon",
    "sphere",
    "brightfunc",
    "bogus",
    "-0",
    "1e-9",
    "\u{1}",
    "é",
    "inherit",
    "-r",
];

/// Checks that an error names `file` and a line inside a text of `nlines` lines.
fn located(err: &str, file: &str, nlines: usize) -> Result<(), TestCaseError> {
    let rest = err.strip_prefix(file).and_then(|r| r.strip_prefix(':'));
    let rest = rest.ok_or_else(|| TestCaseError::fail(format!("no '{file}:' prefix: {err}")))?;
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    let line: usize = digits
        .parse()
        .map_err(|_| TestCaseError::fail(format!("no line number: {err}")))?;
    prop_assert!(
        (1..=nlines.max(1)).contains(&line),
        "line {} outside 1..={}: {}",
        line,
        nlines,
        err
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.rad");
        std::fs::write(&path, &bytes).unwrap();
        let _ = load_files(&[&path], &opts());
        let _ = parse_str(&String::from_utf8_lossy(&bytes), "r.rad", &opts());
    }

    #[test]
    fn random_text_errors_are_located(text in "[ -~\t\n]{0,300}") {
        if let Err(e) = parse_str(&text, "r.rad", &opts()) {
            located(&e.to_string(), "r.rad", text.lines().count())?;
        }
    }

    #[test]
    fn mutated_scenes_parse_or_fail_inside_the_file(
        ops in proptest::collection::vec((0u8..4, any::<prop::sample::Index>(), any::<prop::sample::Index>()), 1..5),
        truncate in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        // Tokens with their line; mutations keep each token on its line.
        let mut toks: Vec<(String, usize)> = BASE
            .lines()
            .enumerate()
            .flat_map(|(l, s)| s.split_whitespace().map(move |t| (t.to_string(), l)))
            .collect();
        for (op, a, b) in ops {
            if toks.is_empty() {
                break;
            }
            let i = a.index(toks.len());
            match op {
                0 => { toks.remove(i); }
                1 => { let t = toks[i].clone(); toks.insert(i, t); }
                2 => toks[i].0 = JUNK[b.index(JUNK.len())].to_string(),
                _ => toks[i].0 = toks[b.index(toks.len())].0.clone(),
            }
        }
        if let Some(t) = truncate {
            let n = t.index(toks.len() + 1);
            toks.truncate(n);
        }
        let nlines = toks.last().map_or(0, |t| t.1 + 1);
        let mut text = String::new();
        for l in 0..nlines {
            let line: Vec<&str> = toks.iter().filter(|t| t.1 == l).map(|t| t.0.as_str()).collect();
            text += &line.join(" ");
            text.push('\n');
        }
        match parse_str(&text, "m.rad", &opts()) {
            Ok(s) => {
                for x in &s.surfaces {
                    prop_assert!((1..=nlines).contains(&x.loc.line), "{} at line {}", x.name, x.loc.line);
                }
            }
            Err(e) => located(&e.to_string(), "m.rad", nlines)?,
        }
    }
}
