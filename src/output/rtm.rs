//! Radiance compiled meshes (`.rtm`) written from `.obj` faces, as
//! `obj2mesh` without `-a` does (every triangle void, so the `mesh`
//! primitive's modifier gives the material). The format is the one
//! [`crate::scene::mesh`] reads (Radiance's src/ot/writemesh.c):
//!
//! * header (`FORMAT=Radiance_tmesh`), magic 323 (4-byte indices);
//! * the cube: the vertices' box, widened by 1 % (so quantised vertices
//!   stay inside it), as `%.12g` strings; the uv limits, widened below so
//!   that a stored u of 0 (Radiance's "no uv") never occurs;
//! * the octree of triangle ids (`patch << 10 | local`): a node splits while
//!   more than [`OBJLIM`] triangles' boxes overlap it and it is larger than
//!   the cube / [`RESOLU`] (obj2mesh's defaults) and its parent held more
//!   triangles (overlap is by bounding box, so a node all of whose parent's
//!   triangles cover it stays a leaf), children in Radiance's order (bit 0
//!   x, bit 1 y, bit 2 z: the upper half);
//! * no materials (an empty type table and the end marker);
//! * patches of at most 85 triangles, each with its own 3 vertices (255 at
//!   most), so that no joiners are needed: normals as direction codes
//!   (0 where a vertex has none), uv as 32-bit fractions of the limits.
//!
//! Polygons are triangulated by [`crate::geometry::shapes::triangulate`];
//! a triangle vertex keeps the normal and uv of the face corner it came from.

use super::atomic::write_atomic;
use super::OutputError;
use crate::geometry::shapes::triangulate;
use crate::scene::mesh::{encode_dir, MeshFile};
use glam::{Vec2, Vec3};
use std::path::Path;

/// Triangles per leaf before a node splits (obj2mesh `-n`).
pub const OBJLIM: usize = 9;
/// Smallest node, as a fraction of the cube (obj2mesh `-r`).
pub const RESOLU: f64 = 16384.0;
/// Most objects in one leaf that Radiance reads (object.h `MAXSET`).
const MAXSET: usize = 511;
const PATCH_TRIS: usize = 85;

/// One triangle with what its corners carry.
struct Tri {
    v: [Vec3; 3],
    n: [Option<Vec3>; 3],
    uv: [Option<Vec2>; 3],
}

/// The triangles of the mesh's faces.
fn triangles(mesh: &MeshFile) -> Vec<Tri> {
    let mut out = Vec::new();
    let mut tris = Vec::new();
    for f in &mesh.faces {
        tris.clear();
        triangulate(&f.v, &mut tris);
        let corner = |p: Vec3| f.v.iter().position(|q| *q == p).unwrap_or(0);
        for t in &tris {
            let k = t.map(corner);
            out.push(Tri {
                v: *t,
                n: k.map(|i| f.n.as_ref().map(|n| n[i])),
                uv: k.map(|i| f.uv.as_ref().map(|uv| uv[i])),
            });
        }
    }
    out
}

/// Radiance's `putflt`: a 4-byte mantissa (a fraction of 2³¹−1) and a 1-byte exponent.
fn put_real(out: &mut Vec<u8>, f: f64) {
    let (m, e) = if f == 0.0 {
        (0i64, 0i64)
    } else {
        let e = f.abs().log2().floor() as i64 + 1;
        let frac = f / 2f64.powi(e as i32);
        // frexp's fraction is in [0.5, 1); rounding of log2 may miss by one.
        let (frac, e) = if frac.abs() >= 1.0 { (frac / 2.0, e + 1) } else if frac.abs() < 0.5 { (frac * 2.0, e - 1) } else { (frac, e) };
        ((frac * 2147483647.0) as i64, e)
    };
    out.extend_from_slice(&(m as i32).to_be_bytes());
    out.push(e as i8 as u8);
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(s.as_bytes());
    out.push(0);
}

/// Writes the octree over `ids` (triangles overlapping the node `org`, `size`).
fn put_tree(out: &mut Vec<u8>, boxes: &[(Vec3, Vec3)], ids: &[u32], org: [f64; 3], size: f64, min: f64, split: bool) -> Result<(), String> {
    if ids.is_empty() {
        out.push(0);
        return Ok(());
    }
    if ids.len() <= OBJLIM || size / 2.0 < min || !split {
        if ids.len() > MAXSET {
            return Err(format!("{} triangles meet in one octree leaf (Radiance reads at most {MAXSET})", ids.len()));
        }
        out.push(1);
        out.extend_from_slice(&(ids.len() as u32).to_be_bytes());
        let mut sorted: Vec<u32> = ids.iter().map(|&i| id(i)).collect();
        sorted.sort_unstable();
        sorted.iter().for_each(|i| out.extend_from_slice(&i.to_be_bytes()));
        return Ok(());
    }
    out.push(2);
    let h = size / 2.0;
    for k in 0..8 {
        let o: [f64; 3] = std::array::from_fn(|a| org[a] + if k >> a & 1 == 1 { h } else { 0.0 });
        let inside: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&i| {
                let (lo, hi) = boxes[i as usize];
                (0..3).all(|a| (lo[a] as f64) <= o[a] + h && (hi[a] as f64) >= o[a])
            })
            .collect();
        // A child that keeps every triangle (boxes larger than it) is a leaf:
        // splitting it again would not separate them.
        let split = inside.len() < ids.len();
        put_tree(out, boxes, &inside, o, h, min, split)?;
    }
    Ok(())
}

/// Triangle `i`'s id: its patch and its place in it.
fn id(i: u32) -> u32 {
    (i / PATCH_TRIS as u32) << 10 | i % PATCH_TRIS as u32
}

/// The `.rtm` bytes of a mesh; `command` goes into the header.
pub fn rtm_bytes(mesh: &MeshFile, command: &str) -> Result<Vec<u8>, String> {
    let tris = triangles(mesh);
    if tris.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let (lo, hi) = tris.iter().flat_map(|t| t.v).fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(p), b.max(p)));
    let size = ((hi - lo).max_element() as f64 * 1.01).max(1e-6);
    let org: [f64; 3] = std::array::from_fn(|a| lo[a] as f64 - 0.005 * size);
    let uvs: Vec<Vec2> = tris.iter().flat_map(|t| t.uv).flatten().collect();
    let (ulo, uhi) = uvs.iter().fold((Vec2::INFINITY, Vec2::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
    let uvlim = if uvs.is_empty() {
        [0.0; 4]
    } else {
        let span = (uhi - ulo).max(Vec2::splat(1e-6)).as_dvec2() * 1.01;
        [ulo.x as f64 - 0.005 * span.x, ulo.x as f64 + 1.005 * span.x, ulo.y as f64 - 0.005 * span.y, ulo.y as f64 + 1.005 * span.y]
    };
    let mut out = format!("#?RADIANCE\n{command}\nFORMAT=Radiance_tmesh\n\n").into_bytes();
    out.extend_from_slice(&323u16.to_be_bytes());
    for c in org.iter().chain([&size]) {
        put_str(&mut out, &format!("{c:.12e}"));
    }
    uvlim.iter().for_each(|&u| put_real(&mut out, u));
    let boxes: Vec<(Vec3, Vec3)> = tris.iter().map(|t| (t.v[0].min(t.v[1]).min(t.v[2]), t.v[0].max(t.v[1]).max(t.v[2]))).collect();
    let all: Vec<u32> = (0..tris.len() as u32).collect();
    put_tree(&mut out, &boxes, &all, org, size, size / RESOLU, true)?;
    // No materials: an empty type table, then the end marker.
    out.push(0);
    out.push(255);
    let chunks: Vec<&[Tri]> = tris.chunks(PATCH_TRIS).collect();
    out.extend_from_slice(&(chunks.len() as u32).to_be_bytes());
    let has_n = tris.iter().any(|t| t.n.iter().any(Option::is_some));
    for patch in chunks {
        out.push(1 | if has_n { 2 } else { 0 } | if uvs.is_empty() { 0 } else { 4 });
        out.extend_from_slice(&(3 * patch.len() as u16).to_be_bytes());
        for p in patch.iter().flat_map(|t| t.v) {
            for a in 0..3 {
                let q = ((p[a] as f64 - org[a]) / size * 4294967296.0 - 0.5).round().clamp(0.0, 4294967295.0);
                out.extend_from_slice(&(q as u32).to_be_bytes());
            }
        }
        if has_n {
            for n in patch.iter().flat_map(|t| t.n) {
                out.extend_from_slice(&n.map_or(0, encode_dir).to_be_bytes());
            }
        }
        if !uvs.is_empty() {
            for uv in patch.iter().flat_map(|t| t.uv) {
                let code = |x: f32, lo: f64, hi: f64| ((x as f64 - lo) / (hi - lo) * 4294967296.0 - 0.5).round().clamp(1.0, 4294967295.0) as u32;
                let (u, v) = uv.map_or((0, 0), |uv| (code(uv.x, uvlim[0], uvlim[1]), code(uv.y, uvlim[2], uvlim[3])));
                out.extend_from_slice(&u.to_be_bytes());
                out.extend_from_slice(&v.to_be_bytes());
            }
        }
        out.extend_from_slice(&(patch.len() as u16).to_be_bytes());
        for k in 0..patch.len() as u8 {
            out.extend_from_slice(&[3 * k, 3 * k + 1, 3 * k + 2]);
        }
        // One material for all (void), no joiners, no double joiners.
        out.extend_from_slice(&1u16.to_be_bytes());
        out.extend_from_slice(&(-1i16).to_be_bytes());
        out.extend_from_slice(&[0, 0, 0, 0]);
    }
    Ok(out)
}

/// Writes a mesh as `.rtm` to `path` (atomically).
pub fn write_rtm(mesh: &MeshFile, command: &str, path: &Path) -> Result<(), OutputError> {
    let bytes = rtm_bytes(mesh, command).map_err(|e| OutputError::io(path, std::io::Error::other(e)))?;
    write_atomic(path, |w| w.write_all(&bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh::{parse_obj, parse_rtm};

    #[test]
    fn reals_round_trip_through_radiance_encoding() {
        let mut b = Vec::new();
        for f in [0.0, 1.0, -0.3, 12345.678, 1e-7] {
            b.clear();
            put_real(&mut b, f);
            let m = i32::from_be_bytes(b[..4].try_into().unwrap()) as f64;
            let back = if m == 0.0 { 0.0 } else { (m + 0.5 - (m < 0.0) as i32 as f64) / 2147483647.0 * 2f64.powi(b[4] as i8 as i32) };
            assert!((back - f).abs() <= 1e-9 * f.abs(), "{f} -> {back}");
        }
    }

    #[test]
    fn our_meshes_read_back() {
        let obj = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nv 1 .5 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf 1 2 5\n";
        let m = parse_obj(obj, "t.obj").unwrap();
        let back = parse_rtm(&rtm_bytes(&m, "test").unwrap(), "t.rtm").unwrap();
        assert_eq!(back.faces.len(), 3);
        let area: f32 = back.faces.iter().map(|f| (f.v[1] - f.v[0]).cross(f.v[2] - f.v[0]).length() / 2.0).sum();
        // The 2 x 1 square and the triangle (base 2, slanted height sqrt(0.5² + 1)).
        let want = 2.0 + (0.25f32 + 1.0).sqrt();
        assert!((area - want).abs() < 1e-5, "{area} vs {want}");
        for f in &back.faces[..2] {
            assert!(f.n.as_ref().unwrap().iter().all(|n| (*n - Vec3::Z).length() < 1e-3), "{f:?}");
            for (p, uv) in f.v.iter().zip(f.uv.as_ref().unwrap()) {
                assert!((*uv - Vec2::new(p.x / 2.0, p.y)).length() < 1e-5, "{p} {uv}");
            }
        }
        assert!(back.faces[2].n.is_none() && back.faces[2].uv.is_none() && back.faces[2].material.is_none());
    }
}
