//! Binary little-endian PLY point clouds, e.g. photon maps for viewing in
//! MeshLab, CloudCompare or Blender. Each vertex has
//! `float x y z; uchar red green blue; float time; float flux_r flux_g flux_b`
//! (31 bytes, packed); `comment` lines carry units and provenance.
//! Vertices are streamed from an iterator, so millions of points need no
//! second buffer. Written atomically (`-` = standard output).

use super::atomic::write_atomic;
use super::OutputError;
use std::io;
use std::path::Path;

/// One point of the cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlyVertex {
    pub pos: [f32; 3],
    /// Display colour.
    pub rgb: [u8; 3],
    /// Arrival time or path length, in the unit named by a comment.
    pub time: f32,
    pub flux: [f32; 3],
}

/// Bytes per vertex in the file.
pub const VERTEX_BYTES: usize = 31;

/// Writes `n` vertices taken from `vertices`; an iterator that yields
/// fewer or more than `n` is an error and leaves no file behind.
pub fn write_ply(
    path: &Path,
    comments: &[String],
    n: usize,
    vertices: impl Iterator<Item = PlyVertex>,
) -> Result<(), OutputError> {
    let mut count = 0usize;
    let res = write_atomic(path, |w| {
        writeln!(w, "ply\nformat binary_little_endian 1.0")?;
        for c in comments {
            writeln!(w, "comment {}", c.replace(['\n', '\r'], " "))?;
        }
        writeln!(w, "element vertex {n}")?;
        for p in [
            "float x",
            "float y",
            "float z",
            "uchar red",
            "uchar green",
            "uchar blue",
        ] {
            writeln!(w, "property {p}")?;
        }
        for p in ["float time", "float flux_r", "float flux_g", "float flux_b"] {
            writeln!(w, "property {p}")?;
        }
        writeln!(w, "end_header")?;
        let mut buf = [0u8; VERTEX_BYTES];
        for v in vertices {
            count += 1;
            if count > n {
                return Err(io::Error::other(format!(
                    "more than the {n} vertices announced"
                )));
            }
            encode(&v, &mut buf);
            w.write_all(&buf)?;
        }
        if count < n {
            return Err(io::Error::other(format!(
                "only {count} of the {n} vertices announced"
            )));
        }
        Ok(())
    });
    res
}

fn encode(v: &PlyVertex, buf: &mut [u8; VERTEX_BYTES]) {
    let floats = |out: &mut [u8], xs: &[f32]| {
        for (o, x) in out.chunks_exact_mut(4).zip(xs) {
            o.copy_from_slice(&x.to_le_bytes());
        }
    };
    floats(&mut buf[0..12], &v.pos);
    buf[12..15].copy_from_slice(&v.rgb);
    floats(&mut buf[15..19], &[v.time]);
    floats(&mut buf[19..31], &v.flux);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimal reader for this writer's layout: (comments, vertices).
    fn read(bytes: &[u8]) -> (Vec<String>, Vec<PlyVertex>) {
        let end = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        let header = std::str::from_utf8(&bytes[..end]).unwrap();
        let comments = header
            .lines()
            .filter_map(|l| l.strip_prefix("comment "))
            .map(String::from)
            .collect();
        let n: usize = header
            .lines()
            .find_map(|l| l.strip_prefix("element vertex "))
            .unwrap()
            .parse()
            .unwrap();
        let f = |b: &[u8]| f32::from_le_bytes(b.try_into().unwrap());
        let data = &bytes[end..];
        assert_eq!(data.len(), n * VERTEX_BYTES);
        let verts = data
            .chunks_exact(VERTEX_BYTES)
            .map(|c| PlyVertex {
                pos: [f(&c[0..4]), f(&c[4..8]), f(&c[8..12])],
                rgb: [c[12], c[13], c[14]],
                time: f(&c[15..19]),
                flux: [f(&c[19..23]), f(&c[23..27]), f(&c[27..31])],
            })
            .collect();
        (comments, verts)
    }

    fn vertex(i: usize) -> PlyVertex {
        let x = i as f32;
        PlyVertex {
            pos: [x, -x, 0.5],
            rgb: [i as u8, 7, 255],
            time: x * 1e-9,
            flux: [1e-3, 2e-3, x],
        }
    }

    #[test]
    fn round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("photons.ply");
        let comments = vec!["units: m, s, W".to_string(), "two\nlines".to_string()];
        write_ply(&p, &comments, 100, (0..100).map(vertex)).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(
            bytes.starts_with(b"ply\nformat binary_little_endian 1.0\ncomment units: m, s, W\n")
        );
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains(
            "property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n\
             property uchar blue\nproperty float time\nproperty float flux_r\nproperty float flux_g\n\
             property float flux_b\nend_header\n"
        ));
        let (c, v) = read(&bytes);
        assert_eq!(c, ["units: m, s, W", "two lines"]);
        assert_eq!(v, (0..100).map(vertex).collect::<Vec<_>>());
    }

    #[test]
    fn count_mismatch_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.ply");
        let e = write_ply(&p, &[], 5, (0..3).map(vertex))
            .unwrap_err()
            .to_string();
        assert!(e.contains("only 3 of the 5"), "{e}");
        let e = write_ply(&p, &[], 2, (0..3).map(vertex))
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than the 2"), "{e}");
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
