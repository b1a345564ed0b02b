//! NumPy `.npy` (format version 1.0) float32 arrays: little-endian, C order,
//! any shape, e.g. a transient image stack `(frames, height, width, 3)`
//! readable with `numpy.load`. The header is padded with spaces so that
//! the data starts at a multiple of 64 bytes, as the format requires.
//! Written atomically (`-` = standard output).

use super::atomic::{write_atomic, write_atomic_parts};
use super::OutputError;
use std::path::Path;

const MAGIC: &[u8] = b"\x93NUMPY";

/// Writes `data` (C order) as an array of the given `shape`.
pub fn write_npy_f32(path: &Path, shape: &[usize], data: &[f32]) -> Result<(), OutputError> {
    let n = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    if n != Some(data.len()) {
        return Err(OutputError::format(
            path,
            format!("shape {shape:?} does not hold {} values", data.len()),
        ));
    }
    let header = header(shape);
    let len = u16::try_from(header.len()).map_err(|_| {
        OutputError::format(
            path,
            format!("shape {shape:?} is too long for a .npy v1.0 header"),
        )
    })?;
    let mut head = MAGIC.to_vec();
    head.extend_from_slice(&[1, 0]);
    head.extend_from_slice(&len.to_le_bytes());
    head.extend_from_slice(header.as_bytes());
    // The array's own bytes where they are already little-endian (large
    // outputs past the page cache); otherwise converted in chunks, without
    // a second copy.
    if cfg!(target_endian = "little") {
        return write_atomic_parts(path, &[&head, bytemuck::cast_slice(data)]);
    }
    write_atomic(path, |w| {
        w.write_all(&head)?;
        let mut buf = [0u8; 4096];
        for chunk in data.chunks(buf.len() / 4) {
            for (b, x) in buf.chunks_exact_mut(4).zip(chunk) {
                b.copy_from_slice(&x.to_le_bytes());
            }
            w.write_all(&buf[..chunk.len() * 4])?;
        }
        Ok(())
    })
}

/// The header dictionary, padded so magic + version + length + header
/// is a multiple of 64 bytes and ending in a newline.
fn header(shape: &[usize]) -> String {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let tuple = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut h = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {tuple}, }}");
    let total = MAGIC.len() + 2 + 2 + h.len() + 1;
    h.extend(std::iter::repeat_n(' ', total.next_multiple_of(64) - total));
    h.push('\n');
    h
}

/// Reads a `.npy` file of little-endian float32 in C order: (shape, data).
pub fn read_npy_f32(path: &Path) -> Result<(Vec<usize>, Vec<f32>), OutputError> {
    let bad = |m: &str| OutputError::format(path, m.to_string());
    let bytes = std::fs::read(path).map_err(|e| OutputError::io(path, e))?;
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err(bad("not a .npy file"));
    }
    let (hlen, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            12,
        ),
        _ => return Err(bad("unsupported .npy version")),
    };
    let header = bytes
        .get(start..start + hlen)
        .ok_or_else(|| bad("truncated .npy header"))?;
    let header = std::str::from_utf8(header).map_err(|_| bad("header is not text"))?;
    let compact: String = header.chars().filter(|c| !c.is_whitespace()).collect();
    if !compact.contains("'descr':'<f4'") {
        return Err(bad("expected little-endian float32 data ('descr': '<f4')"));
    }
    if !compact.contains("'fortran_order':False") {
        return Err(bad("expected C-order data ('fortran_order': False)"));
    }
    let shape_str = compact
        .split_once("'shape':(")
        .and_then(|(_, rest)| rest.split_once(')'))
        .map(|(s, _)| s)
        .ok_or_else(|| bad("header has no shape"))?;
    let shape = shape_str
        .split(',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| bad("bad shape in header")))
        .collect::<Result<Vec<_>, _>>()?;
    let data = &bytes[start + hlen..];
    let n: usize = shape.iter().product();
    if data.len() != n * 4 {
        return Err(bad(&format!(
            "shape {shape:?} needs {} data bytes, file has {}",
            n * 4,
            data.len()
        )));
    }
    Ok((
        shape,
        data.chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_layout() {
        let h = header(&[2, 3]);
        assert!(h.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"));
        assert_eq!((10 + h.len()) % 64, 0);
        assert!(h.ends_with(" \n"));
        assert!(header(&[5]).contains("'shape': (5,)"));
        assert!(header(&[]).contains("'shape': ()"));
    }

    #[test]
    fn round_trip_shapes() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.npy");
        for shape in [vec![7], vec![2, 3], vec![2, 2, 4, 3], vec![]] {
            let n: usize = shape.iter().product();
            let data: Vec<f32> = (0..n).map(|i| i as f32 * 0.5 - 3.0).collect();
            write_npy_f32(&p, &shape, &data).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
            assert_eq!(
                bytes.len(),
                64 * ((bytes.len() - n * 4) / 64) + n * 4,
                "data starts at a multiple of 64"
            );
            assert_eq!(read_npy_f32(&p).unwrap(), (shape, data));
        }
        // 5000 values: more than one write chunk
        let data: Vec<f32> = (0..5000).map(|i| i as f32).collect();
        write_npy_f32(&p, &[50, 100], &data).unwrap();
        assert_eq!(read_npy_f32(&p).unwrap().1, data);
    }

    #[test]
    fn shape_mismatch() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.npy");
        let e = write_npy_f32(&p, &[2, 2], &[1.0; 3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("shape [2, 2] does not hold 3 values"), "{e}");
        assert!(!p.exists());
    }
}
