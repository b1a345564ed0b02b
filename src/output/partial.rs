//! Partial outputs: one shard's rows of a frame or a cube (`render --shard
//! K/N`), which `slowlight merge` joins and writes as the whole job would
//! have, byte for byte.
//!
//! Layout (little-endian):
//!
//! | offset | size | contents |
//! |---|---|---|
//! | 0 | 8 | magic `b"SLPART1\n"` |
//! | 8 | 4 | header length H (u32) |
//! | 12 | H | [`PartialHeader`] as JSON |
//! | 12 + H | 8 | number of values V (u64) |
//! | 20 + H | 4·V | the values (f32): rows × width × (bins ×) 3 |
//! | 20 + H + 4V | 4 | CRC-32 of everything before it |
//!
//! Written to a temporary file and renamed; read with every length checked
//! against the file and the checksum verified, with errors naming the file.

use super::atomic::write_atomic;
use super::OutputError;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"SLPART1\n";

/// What a partial output is part of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartialHeader {
    /// `frame` or `cube`.
    pub kind: String,
    /// Shard `index` of `of`.
    pub index: u32,
    pub of: u32,
    pub width: u32,
    /// The whole image's height.
    pub height: u32,
    /// The rows held, `[first, end)`.
    pub rows: (u32, u32),
    /// Time bins per pixel (cubes; 0 for frames).
    pub bins: usize,
    /// Everything else the job needs to write its outputs (the command's
    /// own record); equal in every shard of one job.
    pub job: serde_json::Value,
    pub created_by: String,
}

impl PartialHeader {
    /// Values per row.
    pub fn row_len(&self) -> usize {
        self.width as usize * self.bins.max(1) * 3
    }
}

fn bad(path: &Path, what: impl Into<String>) -> OutputError {
    OutputError::format(path, what)
}

/// Writes `values` (the header's rows) with `header` to `path`, atomically.
pub fn write_partial(path: &Path, header: &PartialHeader, values: &[f32]) -> Result<(), OutputError> {
    let rows = (header.rows.1 - header.rows.0) as usize;
    if values.len() != rows * header.row_len() {
        return Err(bad(path, format!("{} values for {rows} rows of {}", values.len(), header.row_len())));
    }
    let json = serde_json::to_vec(header).map_err(|e| bad(path, format!("header: {e}")))?;
    let mut bytes = Vec::with_capacity(24 + json.len() + 4 * values.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u32).to_le_bytes());
    bytes.extend_from_slice(&json);
    bytes.extend_from_slice(&(values.len() as u64).to_le_bytes());
    bytes.extend_from_slice(bytemuck::cast_slice(values));
    let crc = crc32fast::hash(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    write_atomic(path, |w| w.write_all(&bytes))
}

/// Reads a partial output, verifying its lengths and checksum.
pub fn read_partial(path: &Path) -> Result<(PartialHeader, Vec<f32>), OutputError> {
    let bytes = std::fs::read(path).map_err(|e| OutputError::io(path, e))?;
    let truncated = |at: usize| bad(path, format!("truncated at byte {} (needs at least {at})", bytes.len()));
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(bad(path, "not a slowlight partial output (bad magic number; made by render --shard K/N?)"));
    }
    let hl = u32::from_le_bytes(bytes[8..12].try_into().unwrap_or_default()) as usize;
    let vals_at = 12usize.checked_add(hl).and_then(|v| v.checked_add(8)).ok_or_else(|| truncated(usize::MAX))?;
    if bytes.len() < vals_at {
        return Err(truncated(vals_at));
    }
    let v = u64::from_le_bytes(bytes[vals_at - 8..vals_at].try_into().unwrap_or_default());
    let end = (v as u128 * 4 + vals_at as u128 + 4).min(usize::MAX as u128) as usize;
    if bytes.len() != end {
        return Err(if bytes.len() < end { truncated(end) } else { bad(path, format!("{} bytes after the end at byte {end}", bytes.len() - end)) });
    }
    let crc = u32::from_le_bytes(bytes[end - 4..].try_into().unwrap_or_default());
    if crc32fast::hash(&bytes[..end - 4]) != crc {
        return Err(bad(path, "checksum mismatch (the file is damaged)"));
    }
    let header: PartialHeader = serde_json::from_slice(&bytes[12..12 + hl]).map_err(|e| bad(path, format!("header at byte 12: {e}")))?;
    let values: Vec<f32> = bytes[vals_at..end - 4].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let rows = header.rows.1.checked_sub(header.rows.0).ok_or_else(|| bad(path, "rows end before they start"))? as usize;
    if header.rows.1 > header.height || values.len() != rows * header.row_len() {
        return Err(bad(path, format!("{} values do not fill rows {}..{} of a {}-row image", values.len(), header.rows.0, header.rows.1, header.height)));
    }
    Ok((header, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> PartialHeader {
        PartialHeader { kind: "frame".into(), index: 1, of: 2, width: 3, height: 4, rows: (2, 4), bins: 0, job: serde_json::json!({"outputs": ["a.png"]}), created_by: "test".into() }
    }

    #[test]
    fn round_trip_and_every_damage_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.part");
        let values: Vec<f32> = (0..18).map(|i| i as f32 * 0.5).collect();
        write_partial(&p, &header(), &values).unwrap();
        assert_eq!(read_partial(&p).unwrap(), (header(), values.clone()));
        let bytes = std::fs::read(&p).unwrap();
        for cut in [0, 5, 11, 40, bytes.len() - 1] {
            std::fs::write(&p, &bytes[..cut]).unwrap();
            let e = read_partial(&p).unwrap_err().to_string();
            assert!(e.contains("a.part"), "{e}");
        }
        for i in (0..bytes.len()).step_by(7) {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            std::fs::write(&p, &b).unwrap();
            assert!(read_partial(&p).is_err(), "flip at byte {i} went unnoticed");
        }
        assert!(write_partial(&p, &header(), &values[..17]).is_err());
    }
}
