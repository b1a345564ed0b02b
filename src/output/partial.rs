//! Partial outputs: one shard's rows of a frame, a cube or a probe's
//! points (`render --shard K/N`, `probe --shard K/N`), or one progressive
//! pass of them (`--pass-of K/P`), which `slowlight merge` joins (and
//! averages) and writes as the whole job would have, byte for byte.
//!
//! Layout (little-endian):
//!
//! | offset | size | contents |
//! |---|---|---|
//! | 0 | 8 | magic `b"SLPART1\n"` |
//! | 8 | 4 | header length H (u32) |
//! | 12 | H | [`PartialHeader`] as JSON |
//! | 12 + H | 8 | number of values V (u64) |
//! | 20 + H | B·V | the values (f32, or f64 when `value_bytes` is 8): rows × width × (bins ×) channels |
//! | 20 + H + BV | 4 | CRC-32 of everything before it |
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
    /// `frame`, `cube` or `probe`.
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
    /// Set when this is one progressive pass of a mean over passes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pass: Option<PassPart>,
    /// Values per pixel and bin (3, R G B; 1 for probes).
    #[serde(default = "three", skip_serializing_if = "is_three")]
    pub channels: u32,
    /// Bytes per value: 4 (f32) or 8 (f64, probes).
    #[serde(default = "four", skip_serializing_if = "is_four")]
    pub value_bytes: u32,
    /// Set when this shard holds every pass of a mean already joined
    /// (`merge --band`): f32 values are the mean, f64 ones the passes' sum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_of: Option<MeanOf>,
}

/// The passes a band of `merge --band` joined: `of` passes of the job `key` names.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MeanOf {
    pub of: u64,
    pub key: String,
}

/// Pass `index` of a mean over passes `0..of`: `slowlight merge` sums the
/// passes' values in pass order and divides by `of`, as one process averaging
/// `-ap p0.tpm,…` does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PassPart {
    pub index: u64,
    pub of: u64,
    /// This pass's weight in the mean, 1/of.
    pub weight: f64,
    /// What every pass of one job shares (the map the passes are of, the
    /// estimate's options before the pass shrinks them, the view, the
    /// outputs): a pass with another key is foreign.
    pub key: String,
}

fn three() -> u32 {
    3
}
fn is_three(v: &u32) -> bool {
    *v == 3
}
fn four() -> u32 {
    4
}
fn is_four(v: &u32) -> bool {
    *v == 4
}

impl PartialHeader {
    /// Values per row.
    pub fn row_len(&self) -> usize {
        self.width as usize * self.bins.max(1) * self.channels as usize
    }
}

fn bad(path: &Path, what: impl Into<String>) -> OutputError {
    OutputError::format(path, what)
}

/// Writes `values` (the header's rows, f32) with `header` to `path`, atomically.
pub fn write_partial(path: &Path, header: &PartialHeader, values: &[f32]) -> Result<(), OutputError> {
    write_values(path, header, 4, values.len(), bytemuck::cast_slice(values))
}

/// Writes f64 `values` (a header with `value_bytes` 8) to `path`, atomically.
pub fn write_partial_f64(path: &Path, header: &PartialHeader, values: &[f64]) -> Result<(), OutputError> {
    write_values(path, header, 8, values.len(), bytemuck::cast_slice(values))
}

fn write_values(path: &Path, header: &PartialHeader, size: u32, count: usize, data: &[u8]) -> Result<(), OutputError> {
    let rows = (header.rows.1 - header.rows.0) as usize;
    if count != rows * header.row_len() || header.value_bytes != size {
        return Err(bad(path, format!("{count} values of {size} bytes for {rows} rows of {} values of {} bytes", header.row_len(), header.value_bytes)));
    }
    let json = serde_json::to_vec(header).map_err(|e| bad(path, format!("header: {e}")))?;
    let mut bytes = Vec::with_capacity(24 + json.len() + data.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u32).to_le_bytes());
    bytes.extend_from_slice(&json);
    bytes.extend_from_slice(&(count as u64).to_le_bytes());
    bytes.extend_from_slice(data);
    let crc = crc32fast::hash(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    write_atomic(path, |w| w.write_all(&bytes))
}

/// Reads a partial output of f32 values, verifying its lengths and checksum.
pub fn read_partial(path: &Path) -> Result<(PartialHeader, Vec<f32>), OutputError> {
    let (header, bytes, at) = read_values(path, 4)?;
    Ok((header, bytes[at.0..at.1].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()))
}

/// Reads a partial output of f64 values (probes), verifying its lengths and checksum.
pub fn read_partial_f64(path: &Path) -> Result<(PartialHeader, Vec<f64>), OutputError> {
    let (header, bytes, at) = read_values(path, 8)?;
    Ok((header, bytes[at.0..at.1].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default())).collect()))
}

/// Reads only the header of a partial output (checked in full when its values are read).
pub fn read_partial_header(path: &Path) -> Result<PartialHeader, OutputError> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| OutputError::io(path, e))?;
    let mut prefix = [0u8; 12];
    f.read_exact(&mut prefix).map_err(|_| bad(path, "truncated before the header length at byte 12"))?;
    if &prefix[..8] != MAGIC {
        return Err(bad(path, "not a slowlight partial output (bad magic number; made by render --shard K/N?)"));
    }
    let hl = u32::from_le_bytes([prefix[8], prefix[9], prefix[10], prefix[11]]) as u64;
    let len = f.metadata().map_err(|e| OutputError::io(path, e))?.len();
    if len < 12 + hl {
        return Err(bad(path, format!("truncated at byte {len} (needs at least {})", 12 + hl)));
    }
    let mut json = vec![0u8; hl as usize];
    f.read_exact(&mut json).map_err(|e| OutputError::io(path, e))?;
    serde_json::from_slice(&json).map_err(|e| bad(path, format!("header at byte 12: {e}")))
}

/// A partial output read and checked: its header, the file's bytes and where its values lie.
type Checked = (PartialHeader, Vec<u8>, (usize, usize));

/// The header, the file's bytes and where its values lie, all checked.
fn read_values(path: &Path, size: u32) -> Result<Checked, OutputError> {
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
    let header: PartialHeader = serde_json::from_slice(&bytes[12..12 + hl]).map_err(|e| bad(path, format!("header at byte 12: {e}")))?;
    if header.value_bytes != size {
        return Err(bad(path, format!("values of {} bytes where {size} were expected (a partial output of another kind of job)", header.value_bytes)));
    }
    let end = (v as u128 * size as u128 + vals_at as u128 + 4).min(usize::MAX as u128) as usize;
    if bytes.len() != end {
        return Err(if bytes.len() < end { truncated(end) } else { bad(path, format!("{} bytes after the end at byte {end}", bytes.len() - end)) });
    }
    let crc = u32::from_le_bytes(bytes[end - 4..].try_into().unwrap_or_default());
    if crc32fast::hash(&bytes[..end - 4]) != crc {
        return Err(bad(path, "checksum mismatch (the file is damaged)"));
    }
    let count = (end - 4 - vals_at) / size as usize;
    let rows = header.rows.1.checked_sub(header.rows.0).ok_or_else(|| bad(path, "rows end before they start"))? as usize;
    if header.rows.1 > header.height || count != rows * header.row_len() {
        return Err(bad(path, format!("{count} values do not fill rows {}..{} of a {}-row image", header.rows.0, header.rows.1, header.height)));
    }
    Ok((header, bytes, (vals_at, end - 4)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> PartialHeader {
        PartialHeader { kind: "frame".into(), index: 1, of: 2, width: 3, height: 4, rows: (2, 4), bins: 0, job: serde_json::json!({"outputs": ["a.png"]}), created_by: "test".into(), pass: None, channels: 3, value_bytes: 4, mean_of: None }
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
