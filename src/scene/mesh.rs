//! Radiance compiled meshes (`.rtm`, written by `obj2mesh`) and Wavefront
//! `.obj` files, read into triangles for the `mesh` primitive.
//!
//! `.rtm` format (Radiance's src/common/readmesh.c, mesh.c, mesh.h,
//! dircode.c; src/ot/writemesh.c): a header with `FORMAT=Radiance_tmesh`
//! and an empty line; a 2-byte magic number 319 + the size of an object
//! index (323 for 4 bytes); the cube (4 ASCII numbers); the uv limits (umin,
//! umax, vmin, vmax as reals); an octree of triangle ids (skipped); the
//! materials in the frozen-octree format; a 4-byte patch count; the patches.
//! A patch: flags (1 vertices, 2 normals, 4 uv), a 2-byte vertex count
//! (1..=256), each vertex as 3 unsigned 4-byte fractions of the cube (+½),
//! normals as 4-byte direction codes (dircode.c; 0 = none), uv as unsigned
//! 4-byte fractions of the limits (u = 0 means none); 2-byte count of local
//! triangles (≤ 512), 3 one-byte vertex indices each; their materials (a
//! 2-byte count: 1 for one material for all, else one per triangle; 2-byte
//! indices into the mesh's materials, −1 void); joiners (≤ 256: a 4-byte
//! vertex id `patch << 8 | index`, two local indices, a material) and
//! double joiners (two vertex ids, one local index, a material).
//!
//! `.obj` (as obj2mesh reads it): `v`, `vt`, `vn` and `f` with 1-based or
//! negative (relative) indices in `v`, `v/t`, `v//n` or `v/t/n` form;
//! faces stay polygons (the geometry triangulates them, as obj2mesh does in
//! the face's dominant plane); `usemtl NAME` names the material of the
//! faces that follow (none before the first; obj2mesh's fall-back to group
//! names is not followed). Other statements are ignored, as obj2mesh does.

use super::error::SceneError;
use super::octree::{header_end, objects, open, skip_tree, FrozenObject};
use glam::{Vec2, Vec3};

const FORMAT: &str = "FORMAT=Radiance_tmesh";
/// mesh.h `MESHMAGIC` (1·8 + 311) less the size of an object index.
const MAGIC: i64 = 319;

/// One face (a triangle of an `.rtm`, a polygon of an `.obj`) with what
/// its vertices carry.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshFace {
    pub v: Vec<Vec3>,
    /// Unit vertex normals, if every vertex has one.
    pub n: Option<Vec<Vec3>>,
    pub uv: Option<Vec<Vec2>>,
    /// Index into the mesh's materials, `None` for void.
    pub material: Option<usize>,
}

/// A mesh triangle's corners with what they carry: Radiance's o_mesh.c
/// interpolates the normals (as a normal perturbation) and (u, v) (as `Lu`,
/// `Lv`) by the hit's barycentric weights, in the mesh's own coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexAttrs {
    pub v: [Vec3; 3],
    pub n: Option<[Vec3; 3]>,
    pub uv: Option<[Vec2; 3]>,
}

impl VertexAttrs {
    /// The barycentric weights of `p` (projected onto the triangle's
    /// plane); `None` for a degenerate triangle.
    pub fn weights(&self, p: Vec3) -> Option<[f32; 3]> {
        let [a, b, c] = self.v;
        let n = (b - a).cross(c - a);
        let area2 = n.length_squared();
        if area2 <= 0.0 || !area2.is_finite() {
            return None;
        }
        let w1 = (p - a).cross(c - a).dot(n) / area2;
        let w2 = (b - a).cross(p - a).dot(n) / area2;
        Some([1.0 - w1 - w2, w1, w2])
    }

    /// The unit interpolated normal (if the corners have normals and it is
    /// not zero) and (u, v) at `p`.
    pub fn at(&self, p: Vec3) -> (Option<Vec3>, Option<Vec2>) {
        let Some(w) = self.weights(p) else { return (None, None) };
        let n = self.n.and_then(|n| (n[0] * w[0] + n[1] * w[1] + n[2] * w[2]).try_normalize());
        let uv = self.uv.map(|t| t[0] * w[0] + t[1] * w[1] + t[2] * w[2]);
        (n, uv)
    }
}

/// A mesh as read: its materials (frozen objects for `.rtm`, names only
/// for `.obj`) and faces.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MeshFile {
    pub materials: Vec<FrozenObject>,
    /// Material names of an `.obj` (`usemtl`), which the scene defines.
    pub names: Vec<String>,
    pub faces: Vec<MeshFace>,
}

/// True if the file starts with a Radiance header naming the mesh format.
pub fn is_rtm(bytes: &[u8]) -> bool {
    header_end(bytes, FORMAT).is_some_and(|(f, _)| f)
}

/// Radiance's `decodedir`: a 4-byte direction code to a unit vector.
pub fn decode_dir(dc: i32) -> Option<Vec3> {
    const SCALE: f64 = 11584.5;
    if dc == 0 {
        return None;
    }
    let d1 = ((dc >> 5) & 0x1fff) as f64 / SCALE;
    let d2 = ((dc >> 18) & 0x1fff) as f64 / SCALE;
    let der = (1.0 - d1 * d1 - d2 * d2).max(0.0).sqrt();
    let axes = match ((dc & 0o20 != 0), (dc & 0o10 != 0)) {
        (false, false) => [1, 0, 2],
        (false, true) => [0, 1, 2],
        (true, false) => [1, 2, 0],
        (true, true) => [0, 2, 1],
    };
    let mut v = [0.0; 3];
    v[axes[0]] = d1;
    v[axes[1]] = d2;
    v[axes[2]] = der;
    for (i, c) in v.iter_mut().enumerate() {
        if dc & (1 << i) != 0 {
            *c = -*c;
        }
    }
    Some(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
}

/// Radiance's `encodedir`: a unit vector to its 4-byte code (0 only for
/// a zero vector).
pub fn encode_dir(d: Vec3) -> i32 {
    const SCALE: f64 = 11584.5;
    let mut dc = 0;
    let cd: [i32; 3] = std::array::from_fn(|i| {
        if d[i] < 0.0 {
            dc |= 1 << i;
        }
        (d[i].abs() as f64 * SCALE + 0.5) as i32
    });
    if cd == [0; 3] {
        return 0;
    }
    let cm = if cd[0] <= cd[1] {
        dc |= 0o10 | cd[0] << 5;
        cd[1]
    } else {
        dc |= cd[1] << 5;
        cd[0]
    };
    dc |= if cd[2] <= cm { 0o20 | cd[2] << 18 } else { cm << 18 };
    if dc == 0 {
        0o10
    } else {
        dc
    }
}

/// One patch's vertices (positions, normals, uv) as read.
struct Patch {
    v: Vec<Vec3>,
    n: Vec<Option<Vec3>>,
    uv: Vec<Option<Vec2>>,
}

/// A triangle by vertex ids (`patch << 8 | index`) and material.
type Ids = ([u32; 3], i64);

/// Parses `.rtm` bytes; `name` is the file named in errors.
pub fn parse_rtm(bytes: &[u8], name: &str) -> Result<MeshFile, SceneError> {
    let (mut r, index) = open(bytes, name, FORMAT, "mesh", MAGIC)?;
    let cube = r.cube()?;
    let mut uvlim = [0.0; 4];
    for u in uvlim.iter_mut() {
        *u = r.real("the uv limits")?;
    }
    skip_tree(&mut r, index)?;
    let materials = objects(&mut r, index)?;
    let at = r.pos;
    let npatches = r.int(4, "the patch count")?;
    // Each patch takes at least 17 bytes: a count beyond that is damage, not a reason to allocate.
    if npatches < 0 || npatches as usize > (bytes.len() - r.pos) / 17 {
        return Err(SceneError::binary(name, at, format!("damaged mesh: {npatches} patches cannot fit in the rest of the file")));
    }
    let res = cube[3] / 4294967296.0;
    let mut patches = Vec::new();
    let mut ids: Vec<Ids> = Vec::new();
    for pn in 0..npatches as u32 {
        let at = r.pos;
        let flags = r.int(1, "a patch's flags")?;
        if flags & 1 == 0 || flags & !7 != 0 {
            return Err(SceneError::binary(name, at, format!("damaged mesh: patch {pn} has flags {flags} (expected 1, 3, 5 or 7)")));
        }
        let at = r.pos;
        let nv = r.int(2, "a patch's vertex count")?;
        if !(1..=256).contains(&nv) {
            return Err(SceneError::binary(name, at, format!("damaged mesh: patch {pn} has {nv} vertices (expected 1 to 256)")));
        }
        let mut p = Patch { v: Vec::new(), n: vec![None; nv as usize], uv: vec![None; nv as usize] };
        for _ in 0..nv {
            let mut c = [0.0; 3];
            for (j, x) in c.iter_mut().enumerate() {
                *x = cube[j] + ((r.int(4, "a vertex coordinate")? & 0xffff_ffff) as f64 + 0.5) * res;
            }
            p.v.push(Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32));
        }
        if flags & 2 != 0 {
            for n in p.n.iter_mut() {
                *n = decode_dir(r.int(4, "a vertex normal")? as i32);
            }
        }
        if flags & 4 != 0 {
            for uv in p.uv.iter_mut() {
                let u = r.int(4, "a vertex u")? & 0xffff_ffff;
                let v = r.int(4, "a vertex v")? & 0xffff_ffff;
                let f = |x: i64, lo: f64, hi: f64| (lo + (hi - lo) * (x as f64 + 0.5) / 4294967296.0) as f32;
                *uv = (u != 0).then(|| Vec2::new(f(u, uvlim[0], uvlim[1]), f(v, uvlim[2], uvlim[3])));
            }
        }
        let local = |k: i64| -> Result<u32, SceneError> {
            if k < 0 || k >= nv {
                return Err(SceneError::binary(name, at, format!("damaged mesh: patch {pn} names vertex {k} of {nv}")));
            }
            Ok(pn << 8 | k as u32)
        };
        let at = r.pos;
        let nt = r.int(2, "a patch's triangle count")?;
        if !(0..=512).contains(&nt) {
            return Err(SceneError::binary(name, at, format!("damaged mesh: patch {pn} has {nt} triangles (expected 0 to 512)")));
        }
        let first = ids.len();
        for _ in 0..nt {
            let (a, b, c) = (r.int(1, "a triangle vertex")? & 0xff, r.int(1, "a triangle vertex")? & 0xff, r.int(1, "a triangle vertex")? & 0xff);
            ids.push(([local(a)?, local(b)?, local(c)?], -1));
        }
        if r.int(2, "the triangles' material count")? > 1 {
            for t in &mut ids[first..] {
                t.1 = r.int(2, "a triangle's material")?;
            }
        } else {
            let m = r.int(2, "the patch's material")?;
            ids[first..].iter_mut().for_each(|t| t.1 = m);
        }
        for double in [false, true] {
            let at = r.pos;
            let nj = r.int(2, "a joiner count")?;
            if !(0..=256).contains(&nj) {
                return Err(SceneError::binary(name, at, format!("damaged mesh: patch {pn} has {nj} joiners (expected 0 to 256)")));
            }
            for _ in 0..nj {
                let v1 = (r.int(4, "a joiner's vertex id")? & 0xffff_ffff) as u32;
                let v2 = if double { (r.int(4, "a joiner's vertex id")? & 0xffff_ffff) as u32 } else { local(r.int(1, "a joiner's vertex")? & 0xff)? };
                let v3 = local(r.int(1, "a joiner's vertex")? & 0xff)?;
                ids.push(([v1, v2, v3], r.int(2, "a joiner's material")?));
            }
        }
        patches.push(p);
    }
    let vertex = |id: u32| -> Result<(Vec3, Option<Vec3>, Option<Vec2>), SceneError> {
        let p = patches.get((id >> 8) as usize).filter(|p| ((id & 0xff) as usize) < p.v.len()).ok_or_else(|| {
            SceneError::binary(name, at, format!("damaged mesh: a joiner names vertex {} of patch {}, which does not exist", id & 0xff, id >> 8))
        })?;
        let k = (id & 0xff) as usize;
        Ok((p.v[k], p.n[k], p.uv[k]))
    };
    let mut faces = Vec::with_capacity(ids.len());
    for (v, m) in ids {
        let [a, b, c] = [vertex(v[0])?, vertex(v[1])?, vertex(v[2])?];
        let material = match m {
            -1 => None,
            m if m >= 0 && (m as usize) < materials.len() => Some(m as usize),
            m => return Err(SceneError::binary(name, at, format!("damaged mesh: a triangle has material {m} of {}", materials.len()))),
        };
        faces.push(MeshFace {
            v: vec![a.0, b.0, c.0],
            n: a.1.zip(b.1).zip(c.1).map(|((x, y), z)| vec![x, y, z]),
            uv: a.2.zip(b.2).zip(c.2).map(|((x, y), z)| vec![x, y, z]),
            material,
        });
    }
    Ok(MeshFile { materials, names: Vec::new(), faces })
}

/// Parses `.obj` text; `name` is the file named in errors (`file:line`).
pub fn parse_obj(text: &str, name: &str) -> Result<MeshFile, SceneError> {
    let (mut v, mut vt, mut vn) = (Vec::new(), Vec::new(), Vec::new());
    let mut out = MeshFile::default();
    let mut material = None;
    for (ln, line) in text.lines().enumerate() {
        let err = |msg: String| SceneError::at(name, ln + 1, msg);
        let mut w = line.split_whitespace();
        let nums = |w: std::str::SplitWhitespace, k: usize| -> Result<Vec<f32>, SceneError> {
            let x: Vec<f32> = w.take(k).map(|s| s.parse::<f32>().map_err(|_| err(format!("expected a number, found '{}'", super::parser::clip(s))))).collect::<Result<_, _>>()?;
            if x.len() < k || x.iter().any(|c| !c.is_finite()) {
                return Err(err(format!("expected {k} finite numbers")));
            }
            Ok(x)
        };
        match w.next() {
            Some("v") => v.push(Vec3::from_slice(&nums(w, 3)?)),
            Some("vt") => vt.push(Vec2::from_slice(&nums(w, 2)?)),
            Some("vn") => vn.push(Vec3::from_slice(&nums(w, 3)?).normalize_or_zero()),
            Some("usemtl") => {
                let m = w.next().ok_or_else(|| err("usemtl needs a material name".into()))?;
                let k = out.names.iter().position(|n| n == m).unwrap_or_else(|| {
                    out.names.push(m.to_string());
                    out.names.len() - 1
                });
                material = Some(k);
            }
            Some("f") => {
                let mut corners = Vec::new();
                for c in w {
                    let mut parts = c.split('/');
                    let index = |s: Option<&str>, n: usize, what: &str| -> Result<Option<usize>, SceneError> {
                        match s.filter(|s| !s.is_empty()) {
                            None => Ok(None),
                            Some(s) => {
                                let i: i64 = s.parse().map_err(|_| err(format!("bad {what} index '{}' in face corner '{c}'", super::parser::clip(s))))?;
                                let k = if i < 0 { n as i64 + i } else { i - 1 };
                                if k < 0 || k >= n as i64 {
                                    return Err(err(format!("{what} index {i} out of range (there are {n})")));
                                }
                                Ok(Some(k as usize))
                            }
                        }
                    };
                    let p = index(parts.next(), v.len(), "vertex")?.ok_or_else(|| err(format!("face corner '{c}' has no vertex")))?;
                    let t = index(parts.next(), vt.len(), "texture")?;
                    let n = index(parts.next(), vn.len(), "normal")?;
                    corners.push((v[p], t.map(|t| vt[t]), n.map(|n| vn[n])));
                }
                if corners.len() < 3 {
                    return Err(err(format!("a face needs at least 3 corners, found {}", corners.len())));
                }
                out.faces.push(MeshFace {
                    v: corners.iter().map(|c| c.0).collect(),
                    n: corners.iter().map(|c| c.2).collect(),
                    uv: corners.iter().map(|c| c.1).collect(),
                    material,
                });
            }
            _ => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_codes_decode_to_unit_vectors() {
        // Codes of Radiance's encodedir for +z, -x and (1, 1, 1)/√3.
        assert_eq!(decode_dir(0), None, "0 is the code of no normal");
        // +z: cd = (0, 0, 11585): cd0 <= cd1 so F1X | 0; cd2 > cm (0) so cm << F2SFT = 0: code F1X.
        assert_eq!(decode_dir(0o10), Some(Vec3::Z));
        let s = (11584.5f64 / 3f64.sqrt() + 0.5) as i32;
        let d = decode_dir(0o10 | s << 5 | 0o20 | s << 18).unwrap();
        assert!((d - Vec3::ONE.normalize()).length() < 1e-4, "{d}");
        let mx = decode_dir(0o1 | 0o20).unwrap();
        assert!((mx - Vec3::NEG_X).length() < 1e-6, "{mx}");
    }

    #[test]
    fn direction_codes_round_trip_within_radiance_accuracy() {
        let mut rng = crate::base::sampling::Rng::new(5, 0);
        for _ in 0..10_000 {
            let d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5).normalize();
            let back = decode_dir(encode_dir(d)).unwrap();
            // dircode.c: at most 0.0058 degrees off.
            let angle = 2.0 * ((d - back).length() as f64 / 2.0).asin();
            assert!(angle.to_degrees() < 0.006, "{d} -> {back}");
        }
    }

    #[test]
    fn obj_faces_keep_their_corners_and_materials() {
        let m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 2\nf 1 2 3\nusemtl red\nf 1//1 -3//1 3//1 4//1\n", "q.obj").unwrap();
        assert_eq!(m.faces.len(), 2);
        assert_eq!(m.names, ["red"]);
        assert_eq!((m.faces[0].material, m.faces[1].material), (None, Some(0)));
        assert_eq!(m.faces[1].v, [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]);
        assert_eq!(m.faces[1].n, Some(vec![Vec3::Z; 4]));
        assert_eq!(m.faces[0].n, None);
        let e = parse_obj("v 0 0 0\nf 1 2 3\n", "q.obj").unwrap_err().to_string();
        assert_eq!(e, "q.obj:2: vertex index 2 out of range (there are 1)");
    }
}
