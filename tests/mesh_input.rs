//! Meshes: `.rtm` files made by Radiance's obj2mesh read into the same
//! triangles as their `.obj` (`tests/data/mesh/`, commands in its README).

use glam::Vec3;
use slowlight::scene::mesh::{parse_obj, parse_rtm, MeshFace};

/// A triangle with its vertices rotated so the smallest comes first (the
/// winding, which says where the front is, is kept).
fn canonical(v: &[Vec3]) -> [[f32; 3]; 3] {
    let k = (0..3).min_by(|&a, &b| v[a].to_array().partial_cmp(&v[b].to_array()).unwrap()).unwrap();
    [v[k].to_array(), v[(k + 1) % 3].to_array(), v[(k + 2) % 3].to_array()]
}

/// Area vector of a planar polygon (Newell): its length is the area.
fn area(v: &[Vec3]) -> Vec3 {
    (0..v.len()).map(|i| v[i].cross(v[(i + 1) % v.len()])).sum::<Vec3>() * 0.5
}

fn near(a: &[[f32; 3]; 3], b: &[[f32; 3]; 3]) -> bool {
    (0..3).all(|k| (Vec3::from(a[k]) - Vec3::from(b[k])).abs().max_element() <= 1e-5)
}

#[test]
fn obj2mesh_output_has_the_faces_of_its_obj() {
    for (obj, rtm) in [("tests/data/mesh/cab.obj", "tests/data/mesh/cab.rtm"), ("tests/data/mesh/quad.obj", "tests/data/mesh/quad.rtm")] {
        let o = parse_obj(&std::fs::read_to_string(obj).unwrap(), obj).unwrap();
        let m = parse_rtm(&std::fs::read(rtm).unwrap(), rtm).unwrap();
        // obj2mesh triangulates polygons its own way: the triangles of each
        // face are not compared, their area vectors (size and facing) are.
        let sum = |fs: &[MeshFace]| fs.iter().map(|f| area(&f.v)).sum::<Vec3>();
        let (a, b) = (sum(&o.faces), sum(&m.faces));
        let total: f32 = m.faces.iter().map(|f| area(&f.v).length()).sum();
        assert!((a - b).length() <= 1e-5 * total, "{obj}: {a} vs {b}");
        let area_o: f32 = o.faces.iter().map(|f| area(&f.v).length()).sum();
        assert!((area_o - total).abs() <= 1e-5 * total, "{obj}: area {area_o} vs {total}");
        // Triangles of the .obj are triangles of the mesh, vertices to the
        // 32-bit fractions of the cube the .rtm stores (1e-5 is far above them).
        let mesh: Vec<_> = m.faces.iter().map(|f| canonical(&f.v)).collect();
        for f in o.faces.iter().filter(|f| f.v.len() == 3 && area(&f.v).length() > 0.0) {
            let c = canonical(&f.v);
            assert!(mesh.iter().any(|t| near(t, &c)), "{obj}: triangle {c:?} missing from {rtm}");
        }
    }
}

#[test]
fn rtm_carries_normals_uv_and_materials() {
    let m = parse_rtm(&std::fs::read("tests/data/mesh/quad.rtm").unwrap(), "quad.rtm").unwrap();
    let names: Vec<&str> = m.materials.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["red", "blue"]);
    assert_eq!(m.faces.len(), 4);
    let apex = Vec3::splat(0.5);
    for t in &m.faces {
        // The apex (0.5, 0.5, 0.5) has normal (0, 0.6, 0.8) and uv (0.5, 0.5); the rest (0, 0, 1).
        let (n, uv) = (t.n.clone().unwrap(), t.uv.clone().unwrap());
        for k in 0..3 {
            let at_apex = (t.v[k] - apex).length() < 1e-5;
            let want = if at_apex { Vec3::new(0.0, 0.6, 0.8) } else { Vec3::Z };
            assert!((n[k] - want).length() < 1e-3, "{:?}", t);
            let p = t.v[k];
            assert!((uv[k] - glam::Vec2::new(p.x, p.y)).length() < 1e-5, "{t:?}");
        }
        // Red faces touch y = 0 or x = 1, blue ones y = 1 or x = 0.
        let red = t.v.iter().any(|p| p.y < 1e-5) && t.v.iter().any(|p| p.x > 1.0 - 1e-5);
        assert_eq!(t.material, Some(if red { 0 } else { 1 }), "{t:?}");
    }
}

#[test]
fn damaged_meshes_are_errors_with_offsets() {
    let b = std::fs::read("tests/data/mesh/quad.rtm").unwrap();
    for cut in (0..b.len()).step_by(7) {
        let e = parse_rtm(&b[..cut], "quad.rtm").unwrap_err().to_string();
        assert!(e.starts_with("quad.rtm: byte "), "{e}");
    }
    let mut rng = slowlight::geometry::bench::Pcg32::new(3);
    for _ in 0..2000 {
        let mut c = b.clone();
        let i = rng.next_u32() as usize % c.len();
        c[i] ^= 1 << (rng.next_u32() % 8);
        if let Err(e) = parse_rtm(&c, "quad.rtm") {
            assert!(e.to_string().starts_with("quad.rtm: byte "), "{e}");
        }
    }
}

#[test]
fn mesh_primitives_place_rtm_and_obj_files() {
    use slowlight::geometry::{self, Backend, Ray};
    use slowlight::scene::parser::{load_files, LoadOptions};
    use slowlight::scene::Material;
    let scene = load_files(&["tests/data/mesh/meshes.rad"], &LoadOptions::default()).unwrap();
    assert_eq!((scene.objects.len(), scene.instances.len()), (2, 2));
    let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
    // Straight down at x = 0.25, y = 0.5: the pyramid face over x = 0, whose plane is z = x.
    for (x, z0, grey) in [(0.25, 1.0, 0.1), (2.25, 0.0, 0.9)] {
        let h = accel.intersect(&Ray::new(Vec3::new(x, 0.5, 5.0), Vec3::NEG_Z), f32::INFINITY).unwrap();
        let want = z0 + (x - (x as i32) as f32);
        assert!((h.p.z - want).abs() < 1e-5, "hit {} vs {want}", h.p);
        assert!((h.n - Vec3::new(-1.0, 0.0, 1.0).normalize()).length() < 1e-4, "{}", h.n);
        // The .rtm's own blue; the .obj's usemtl blue is the scene's (0.9 grey) blue.
        let m = scene.hit_surface(h.surface).and_then(|(_, m)| m).unwrap();
        let nm = &scene.materials[m as usize];
        assert_eq!(nm.name, "blue");
        assert!(matches!(nm.material, Material::Plastic { color, .. } if (color[0] - grey).abs() < 1e-6), "{:?}", nm.material);
    }
}

#[test]
fn our_obj2mesh_writes_what_our_reader_reads() {
    let obj = "tests/data/mesh/cab.obj";
    let o = parse_obj(&std::fs::read_to_string(obj).unwrap(), obj).unwrap();
    let ours = parse_rtm(&slowlight::output::rtm::rtm_bytes(&o, "test").unwrap(), "ours.rtm").unwrap();
    let theirs = parse_rtm(&std::fs::read("tests/data/mesh/cab.rtm").unwrap(), "cab.rtm").unwrap();
    // Both triangulate the same faces (not necessarily the same way): the
    // same area vectors, and the same triangles where the .obj has triangles.
    let sum = |fs: &[MeshFace]| fs.iter().map(|f| area(&f.v)).sum::<Vec3>();
    let total: f32 = theirs.faces.iter().map(|f| area(&f.v).length()).sum();
    assert!((sum(&ours.faces) - sum(&theirs.faces)).length() <= 1e-5 * total);
    let mine: f32 = ours.faces.iter().map(|f| area(&f.v).length()).sum();
    assert!((mine - total).abs() <= 1e-5 * total, "{mine} vs {total}");
    let written: Vec<_> = ours.faces.iter().map(|f| canonical(&f.v)).collect();
    for f in o.faces.iter().filter(|f| f.v.len() == 3 && area(&f.v).length() > 0.0) {
        assert!(written.iter().any(|t| near(t, &canonical(&f.v))));
    }
}

/// Rays 1–3 meet a mesh whose vertex normals lean 30° (flat shading would be
/// 15 % brighter), rays 4–7 a mesh coloured by its `Lu` (the triangles'
/// barycentric u would be up to 2.6× off): Radiance's `rtrace -ab 0` within
/// 1 % (the sphere's shadow-ray sampling), from the `.rtm` and the `.obj`.
#[test]
fn vertex_normals_and_uv_shade_as_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mesh/smooth");
    let first = |text: &str| -> Vec<f64> { text.lines().filter(|l| !l.trim().is_empty()).map(|l| l.split_whitespace().next().unwrap().parse().unwrap()).collect() };
    let want = first(&std::fs::read_to_string(data.join("radiance_ab0.txt")).unwrap());
    assert_eq!(want.len(), 7);
    for scene in ["smooth.rad", "smooth-obj.rad"] {
        let map = dir.path().join(format!("{scene}.tpm"));
        let sl = |args: &[&str], stdin: std::process::Stdio| {
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_slowlight")).args(args).current_dir(&data).stdin(stdin).output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            String::from_utf8(o.stdout).unwrap()
        };
        sl(&["mkpmap", "-apt", map.to_str().unwrap(), "5k", "3e8", scene], std::process::Stdio::null());
        let rays = std::fs::File::open(data.join("rays.txt")).unwrap();
        let got = first(&sl(&["rtrace", "-h", "-ap", map.to_str().unwrap(), "50", scene], rays.into()));
        assert_eq!(got.len(), want.len());
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!((g / w - 1.0).abs() < 0.01, "{scene} ray {}: {g} vs Radiance {w}", i + 1);
        }
    }
}
