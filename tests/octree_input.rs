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
    let mats = s.materials.iter().map(|m| format!("{} {:?} {:?}", m.name, m.material, m.modifier.map(|i| &s.modifiers[i as usize].kind)));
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

// ---- instances ----

use glam::Vec3;
use slowlight::geometry::bench::Pcg32;
use slowlight::geometry::{self, Backend, Ray};
use slowlight::photons::emitter::Emitters;

const INSTANCES: &str = "tests/data/octree/instances.rad";

/// Nearest positive root of |o + t d - c| = r, if any.
fn sphere_t(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let (oc, a) = (o - c, d.length_squared());
    let b = oc.dot(d);
    let disc = b * b - a * (oc.length_squared() - r * r);
    if disc < 0.0 {
        return None;
    }
    [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a].into_iter().find(|&t| t > 1e-4)
}

/// The z = 4 square [0, 3]² of the lamp.
fn lamp_t(o: Vec3, d: Vec3) -> Option<f32> {
    let t = (4.0 - o.z) / d.z;
    let p = o + d * t;
    (t > 0.0 && (0.0..=3.0).contains(&p.x) && (0.0..=3.0).contains(&p.y)).then_some(t)
}

#[test]
fn instanced_geometry_has_the_analytic_hit_distances() {
    let scene = load(INSTANCES).unwrap();
    assert_eq!((scene.instances.len(), scene.objects.len(), scene.surfaces.len()), (3, 2, 0));
    let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
    let mut rng = Pcg32::new(7);
    let (big, small) = ((Vec3::new(5.0, 0.0, 0.0), 2.0), (Vec3::new(0.0, 5.0, 0.0), 1.0));
    let mut hits = [0; 3];
    for _ in 0..20_000 {
        let o = Vec3::new(1.5, 1.5, 1.0);
        let d = rng.direction();
        let want = [sphere_t(o, d, big.0, big.1), sphere_t(o, d, small.0, small.1), lamp_t(o, d)];
        let nearest = want.iter().enumerate().filter_map(|(k, t)| t.map(|t| (k, t))).min_by(|a, b| a.1.total_cmp(&b.1));
        let h = accel.intersect(&Ray::new(o, d), f32::INFINITY);
        match (nearest, h) {
            (None, None) => {}
            (Some((k, t)), Some(h)) => {
                assert!((h.t - t).abs() <= 1e-4 * t, "{k}: t {} vs analytic {t}", h.t);
                assert!((h.p - (o + d * t)).length() <= 1e-4 * t.max(1.0), "{k}: {} vs {}", h.p, o + d * t);
                let (s, m) = scene.hit_surface(h.surface).unwrap();
                let material = &scene.materials[m.unwrap() as usize].name;
                match k {
                    0 => assert!((h.n - (h.p - big.0) / big.1).length() < 1e-4 && material == "red", "{h:?} {material}"),
                    // The instance's modifier replaces the stored red.
                    1 => assert!((h.n - (h.p - small.0) / small.1).length() < 1e-4 && material == "blue", "{h:?} {material}"),
                    _ => assert!((h.n - Vec3::NEG_Z).length() < 1e-5 && s.name == "panel" && material == "glow", "{h:?}"),
                }
                assert!(accel.occluded(&Ray::new(o, d), t * 1.001) && !accel.occluded(&Ray::new(o, d), t * 0.999));
                hits[k] += 1;
            }
            (want, got) => panic!("analytic {want:?}, traced {got:?} along {d}"),
        }
    }
    assert!(hits.iter().all(|&n| n > 100), "{hits:?}");
}

#[test]
fn light_sources_inside_instances_emit() {
    let scene = load(INSTANCES).unwrap();
    let e = Emitters::from_scene(&scene, 1.0);
    assert_eq!(e.list.len(), 1);
    // Radiance 10 over the 3 x 3 square: 10 * 9 * pi W per channel.
    let want = 10.0 * 9.0 * std::f64::consts::PI;
    assert!(e.list[0].power.iter().all(|p| (p - want).abs() < 1e-3 * want), "{:?}", e.list[0].power);
    for u in [[0.1, 0.2], [0.9, 0.7], [0.5, 0.5]] {
        let (p, n) = e.list[0].point(u);
        assert!((p.z - 4.0).abs() < 1e-5 && (0.0..=3.0).contains(&p.x) && (0.0..=3.0).contains(&p.y) && n == Vec3::NEG_Z, "{p} {n}");
    }
    assert_eq!(e.list[0].name, "lamp.panel");
}

#[test]
fn a_thousand_instances_cost_one_object_and_their_placements() {
    use slowlight::geometry::bvh::Bvh;
    use slowlight::geometry::instance::Instanced;
    use slowlight::scene::xform::parse_transform;
    use slowlight::scene::{Block, Instance, Location, Object, Shape, Surface};
    let loc = Location { file: std::sync::Arc::new("<test>".into()), line: 1 };
    // 100k triangles: a 224 x 224 grid of quads, each split in two.
    let n = 224;
    let mut surfaces = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (i as f32, j as f32);
            let quad = [Vec3::new(x, y, 0.0), Vec3::new(x + 1.0, y, 0.0), Vec3::new(x + 1.0, y + 1.0, 0.1), Vec3::new(x, y + 1.0, 0.0)];
            for tri in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                surfaces.push(Surface { name: "t".into(), shape: Shape::Polygon { vertices: tri.to_vec() }, material: None, modifier: "void".into(), loc: loc.clone() });
            }
        }
    }
    assert!(surfaces.len() > 100_000);
    let mut scene = Scene { objects: vec![Object { file: "grid.oct".into(), surfaces, vertices: Vec::new(), nested: Vec::new() }], ..Scene::default() };
    scene.blocks.push(Block { object: 0, material: None, first: 0 });
    for k in 0..1000 {
        let args: Vec<String> = format!("-rz {k} -t {} 0 {}", k % 10 * 300, k / 10 * 5).split_whitespace().map(String::from).collect();
        let xform = parse_transform(&args).unwrap().0;
        scene.instances.push(Instance { name: format!("i{k}"), object: 0, xform, block: 0, modifier: "void".into(), loc: loc.clone() });
    }
    let one = geometry::instance::object_bvh(&scene, 0, &|_| true);
    let accel = Instanced::new(&scene, Bvh::new(Vec::new()), &|_| true);
    let (top, objects) = accel.bytes();
    assert_eq!(objects, one.bytes(), "the object's BVH is stored once");
    assert!(top < 1000 * 256, "{top} bytes for 1000 placements");
    eprintln!("1000 instances of {} triangles: object {objects} bytes, placements {} bytes per instance", one.len(), top / 1000);
}

#[test]
fn instance_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let p = write("a.rad", "void instance x 1 nowhere.oct 0 0\n");
    let e = load(&p).unwrap_err();
    assert!(e.starts_with(&format!("{p}:1: instance 'x': cannot find octree 'nowhere.oct' on RAYPATH or in ")), "{e}");
    let p = write("b.rad", "void instance x 1 b.rad 0 0\n");
    assert_eq!(load(&p).unwrap_err(), format!("{p}:1: 'b.rad' is not a Radiance octree"));
    let p = write("c.rad", &format!("void instance x 3 {} -s 0 0 0\n", std::fs::canonicalize("tests/data/octree/unit.oct").unwrap().display()));
    assert_eq!(load(&p).unwrap_err(), format!("{p}:1: instance 'x': '-s' needs a non-zero scale factor"));
    let p = write("d.rad", "void instance x 2 unit.oct -q 0 0\n");
    std::fs::copy("tests/data/octree/unit.oct", dir.path().join("unit.oct")).unwrap();
    assert_eq!(load(&p).unwrap_err(), format!("{p}:1: instance 'x': expected a transform option, found '-q'"));

    // A normal octree whose scene instances the octree itself.
    let rad = write("self.rad", "void instance me 1 self.oct 0 0\n");
    let mut b = b"#?RADIANCE\nFORMAT=Radiance_octree\n\n".to_vec();
    b.extend_from_slice(&287u16.to_be_bytes());
    for s in ["0", "0", "0", "1", rad.as_str(), ""] {
        b.extend_from_slice(s.as_bytes());
        b.push(0);
    }
    b.extend_from_slice(&1u32.to_be_bytes());
    b.push(0);
    let oct = dir.path().join("self.oct");
    std::fs::write(&oct, &b).unwrap();
    let e = load(&rad).unwrap_err();
    let canon = std::fs::canonicalize(&oct).unwrap();
    assert_eq!(e, format!("{rad}:1: instance cycle: {} -> {}", canon.display(), canon.display()));
}

// ---- nested instances (tests/data/nested, see make_refs.py there) ----

use slowlight::scene::Material;

/// Every ray of `case` against rtrace's first hit: distance, normal (up to
/// its sign) and the glow's value, which names the material.
fn nested_case(case: &str) -> [usize; 5] {
    let d = Path::new("tests/data/nested");
    let scene = load(d.join(format!("{case}.rad")).to_str().unwrap()).unwrap();
    let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
    let num = |f: &str| -> Vec<Vec<f32>> {
        std::fs::read_to_string(d.join(f)).unwrap().lines().map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect()).collect()
    };
    let (rays, out) = (num(&format!("{case}.rays")), num(&format!("{case}.out")));
    assert_eq!(rays.len(), out.len());
    let colours = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.5, 0.5, 0.5]];
    let mut seen = [0; 5];
    for (r, o) in rays.iter().zip(&out) {
        let ray = Ray::new(Vec3::new(r[0], r[1], r[2]), Vec3::new(r[3], r[4], r[5]));
        let h = accel.intersect(&ray, f32::INFINITY);
        let value = [o[4], o[5], o[6]];
        let k = colours.iter().position(|c| *c == value).unwrap_or_else(|| panic!("value {value:?}"));
        seen[k] += 1;
        let Some(h) = h else {
            assert!(o[0] >= 1e9, "{case}: missed along {r:?}, rtrace hit at {}", o[0]);
            continue;
        };
        assert!((h.t - o[0]).abs() <= 1e-4 * o[0], "{case}: t {} vs rtrace {} along {r:?}", h.t, o[0]);
        let n = Vec3::new(o[1], o[2], o[3]);
        assert!((h.n.dot(n).abs() - 1.0).abs() < 1e-4, "{case}: normal {} vs rtrace {n}", h.n);
        let (_, m) = scene.hit_surface(h.surface).unwrap();
        let Material::Glow { color, .. } = scene.materials[m.unwrap() as usize].material else { panic!() };
        assert_eq!(color, value, "{case}: material along {r:?}");
    }
    seen
}

#[test]
fn nested_instances_hit_as_rtrace() {
    let top = load("tests/data/nested/top.rad").unwrap();
    // 3 of mid.oct, each with its 2 of leaf.oct; mid and leaf stored once.
    assert_eq!((top.instances.len(), top.objects.len()), (9, 2));
    // leaf.oct placed directly and inside mid.oct is stored once, whichever comes first.
    let dir = tempfile::tempdir().unwrap();
    let abs = |f: &str| std::fs::canonicalize(Path::new("tests/data/nested").join(f)).unwrap().display().to_string();
    for order in [["leaf.oct", "mid.oct"], ["mid.oct", "leaf.oct"]] {
        let p = dir.path().join("both.rad");
        std::fs::write(&p, format!("void instance a 1 {} 0 0\nvoid instance b 1 {} 0 0\n", abs(order[0]), abs(order[1]))).unwrap();
        let s = load(p.to_str().unwrap()).unwrap();
        assert_eq!((s.instances.len(), s.objects.len(), s.blocks.len()), (4, 2, 3), "{order:?}");
    }
    for case in ["top", "deep"] {
        let seen = nested_case(case);
        // Misses, red, green, blue and the white override all occur.
        assert!(seen.iter().all(|&n| n > 10), "{case}: {seen:?}");
    }
}

#[test]
fn nesting_deeper_than_the_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // One more than the loader's limit (MAX_DEPTH in octree_scene.rs).
    let levels = 17;
    // lvK.oct: a normal octree of lvK.rad, which instances lv(K+1).oct; the
    // last holds a sphere.
    for k in (1..=levels).rev() {
        let rad = dir.path().join(format!("lv{k}.rad"));
        let text = if k == levels { "void plastic p 0 0 5 .5 .5 .5 0 0\np sphere s 0 0 4 0 0 0 1\n".to_string() } else { format!("void instance x 1 lv{}.oct 0 0\n", k + 1) };
        std::fs::write(&rad, text).unwrap();
        let count: u32 = if k == levels { 2 } else { 1 };
        let mut b = b"#?RADIANCE\nFORMAT=Radiance_octree\n\n".to_vec();
        b.extend_from_slice(&287u16.to_be_bytes());
        for s in ["0", "0", "0", "1", rad.to_str().unwrap(), ""] {
            b.extend_from_slice(s.as_bytes());
            b.push(0);
        }
        b.extend_from_slice(&count.to_be_bytes());
        b.push(0);
        std::fs::write(dir.path().join(format!("lv{k}.oct")), &b).unwrap();
    }
    // 16 octrees deep load; 17 do not.
    let ok = dir.path().join("ok.rad");
    std::fs::write(&ok, "void instance top 1 lv2.oct 0 0\n").unwrap();
    let s = load(ok.to_str().unwrap()).unwrap();
    // Only the last octree has a surface: one instance is placed.
    assert_eq!((s.instances.len(), s.objects.len(), s.objects[0].surfaces.len()), (1, 16, 1));
    let bad = dir.path().join("bad.rad");
    std::fs::write(&bad, "void instance top 1 lv1.oct 0 0\n").unwrap();
    let e = load(bad.to_str().unwrap()).unwrap_err();
    assert!(e.starts_with(&format!("{}:1: ", dir.path().join("lv16.rad").display())), "{e}");
    assert!(e.contains("instances nested more than 16 octrees deep") && e.contains("lv17.oct"), "{e}");
}
