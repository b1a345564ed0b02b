//! The `.tpm` photon-map file: a self-describing JSON header followed by the
//! photons in kd-tree order, so loading is a memory map and a cast.
//!
//! Layout (little-endian, version 1):
//!
//! | offset            | size            | contents                                          |
//! |-------------------|-----------------|---------------------------------------------------|
//! | 0                 | 8               | magic `b"SLTPM\0\r\n"` (NUL and CR/LF catch text-mode mangling) |
//! | 8                 | 4               | format version (u32)                              |
//! | 12                | 4               | header length `H` (u32)                           |
//! | 16                | 4               | CRC-32 of the header bytes (u32)                  |
//! | 20                | H               | [`TpmHeader`] as JSON                             |
//! | 20 + H            | to 64-byte edge | zero padding                                      |
//! | D = align64(20+H) | 28·N            | N [`Photon`]s in tree order                       |
//! | D + 28·N          | 4·⌈N/B⌉         | CRC-32 of each block of B = `block_size` photons  |
//! | I = D + 28·N + 4·⌈N/B⌉ | 16 + 4·E   | optional: the 3D index (below)                    |
//! | end − 8           | 8               | trailer `b"SLTPMEND"`                             |
//!
//! The 3D index is the part of the spatial index ([`PhotonTree::spatial_index`])
//! over the E indirect photons (bounce ≥ 1), which frames, rtrace points
//! and probes search: magic `b"SLIDX3D\0"`, E (u32), the CRC-32 of the words (u32), then
//! E u32 node words in layout order (photon index in the low 30 bits, split
//! axis in the top 2). A loaded map reads it instead of building it (the
//! build was about a third of a 14-point rtrace's instructions); maps
//! without it (older files, shards, maps built out of core) still load and
//! build it on first use.
//!
//! A map built out of core (`mkpmap --mem`, `map::external`) has the same
//! layout and a `paged` header field ([`PagedInfo`]): the depth of its
//! blocks (the subtrees of that depth in the implicit tree), a checksum of
//! each block and one of the nodes above them, and the statistics that
//! queries would otherwise sample from all photons. Every reader loads it as
//! a whole map (the field is ignored by older ones: serde skips unknown
//! fields); `map::paged` opens it in place, block by block.
//!
//! Writing goes to a temporary file in the target directory that is renamed
//! into place, so readers never see a half-written map. Loading validates
//! every size against the file length before trusting any count, then
//! every block checksum (in parallel: a flipped byte is never a silent wrong
//! picture) and, with `check_order`, the kd-tree order; a damaged file gives
//! an error naming it and the block, never a panic.

use super::kdtree::{PhotonTree, StoredIndex};
use crate::photons::trace::Shard;
use crate::base::photon::{Photon, PHOTON_SIZE};
use memmap2::Mmap;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub const TPM_MAGIC: &[u8; 8] = b"SLTPM\x00\r\n";
pub const TPM_TRAILER: &[u8; 8] = b"SLTPMEND";
/// Starts the optional 3D index section.
const INDEX_MAGIC: &[u8; 8] = b"SLIDX3D\0";
pub const TPM_VERSION: u32 = 1;
/// Photons per checksum block unless the header asks otherwise.
pub const DEFAULT_BLOCK_SIZE: u32 = 65536;
const PREFIX_LEN: usize = 20;

/// One light source as recorded in the header.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceInfo {
    pub name: String,
    pub modifier: String,
    pub kind: String,
    /// Emitted power, W per channel.
    pub power: [f64; 3],
}

/// Everything needed to interpret the photons; stored as JSON so it can be
/// read with `head -c`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TpmHeader {
    pub version: u32,
    /// Speed of light in scene units per second.
    pub c: f64,
    pub meters_per_unit: f64,
    /// Photons emitted (paths traced), stored or not.
    pub emitted: u64,
    pub stored: u64,
    /// Total emitted power, W per channel.
    pub total_power: [f64; 3],
    /// Sum of the stored photons' (decoded) flux, W per channel.
    pub stored_flux: [f64; 3],
    pub bbox_min: [f32; 3],
    pub bbox_max: [f32; 3],
    pub s_min: f32,
    pub s_max: f32,
    pub sources: Vec<SourceInfo>,
    pub command_line: String,
    pub seed: u64,
    pub max_bounces: u32,
    /// Convention for t = 0, in words (e.g. "emission at the source surface").
    pub time_origin: String,
    pub block_size: u32,
    pub record_size: u32,
    pub created_by: String,
    /// Set in a shard's file (`mkpmap --shard K/N`): its photons are in
    /// emission order, not tree order, and only `merge-maps` reads it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// Progressive pass index (`mkpmap --pass i`); 0, the default, is
    /// not written, so pass 0 is today's map byte for byte.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub pass: u64,
    /// Set in a map built out of core: its blocks for queries in place.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paged: Option<PagedInfo>,
    /// Set in maps of scenes that bend light ([`Scene::bends_light`]):
    /// their photons count refractions and prisms' turns as bounces. Maps
    /// without it were traced before that rule (or of scenes without such
    /// materials); the field is absent then, so other maps keep their bytes.
    ///
    /// [`Scene::bends_light`]: crate::scene::Scene::bends_light
    #[serde(default, skip_serializing_if = "is_false")]
    pub refraction_bounces: bool,
}

/// The blocks of a map built out of core (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PagedInfo {
    /// The blocks are the 2^depth subtrees at this depth of the tree.
    pub depth: u32,
    /// CRC-32 of the 2^depth − 1 nodes above the blocks, in file order.
    pub top_crc: u32,
    /// CRC-32 of each block's photons, blocks in file order.
    pub block_crcs: Vec<u32>,
    /// 5th-to-95th percentile spread of s over the photons at a stride of
    /// ⌊N/20000⌋, as `MapStats` samples a whole map.
    pub s_spread: f32,
    /// Flux-weighted mean s (scene units) over the photons at a stride of
    /// ⌊N/100000⌋, as the cube's exposure samples a whole map; 0 if no flux.
    pub mean_s: f64,
}

fn is_false(v: &bool) -> bool {
    !*v
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

/// Errors reading or writing a `.tpm` file; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum PmapError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: exists; use -fo+ to overwrite", path.display())]
    Exists { path: PathBuf },
    #[error("{}: not a slowlight photon map (bad magic number)", path.display())]
    BadMagic { path: PathBuf },
    #[error("{}: written by a newer slowlight (version {version}), this reads version {TPM_VERSION}", path.display())]
    NewerVersion { path: PathBuf, version: u32 },
    #[error("{}: truncated: expected {expected} bytes, found {found}", path.display())]
    Truncated {
        path: PathBuf,
        expected: u64,
        found: u64,
    },
    #[error("{}: header: {source}", path.display())]
    HeaderJson {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("{}: block {block} (photons {first}..{end}) checksum mismatch", path.display())]
    BlockChecksum {
        path: PathBuf,
        block: u64,
        first: u64,
        end: u64,
    },
    #[error("{}: {what}", path.display())]
    Invalid { path: PathBuf, what: String },
    /// A damaged block met in a map opened in place; `what` names the file.
    #[error("{what}")]
    Damaged { what: String },
}

/// Photons borrowed from a memory-mapped `.tpm` file.
pub struct MappedPhotons {
    map: std::sync::Arc<Mmap>,
    start: usize,
    len: usize,
}

impl AsRef<[Photon]> for MappedPhotons {
    fn as_ref(&self) -> &[Photon] {
        // Cannot fail: load_tpm checked range and alignment (the map is page
        // aligned and `start` a multiple of 64).
        bytemuck::cast_slice(&self.map[self.start..self.start + self.len * PHOTON_SIZE])
    }
}

impl MappedPhotons {
    /// `len` photons from byte `start` of `map` (checked by the caller).
    pub(crate) fn shared(map: std::sync::Arc<Mmap>, start: usize, len: usize) -> MappedPhotons {
        MappedPhotons { map, start, len }
    }
}

/// A stored 3D index's node words, borrowed from the mapped file.
struct MappedWords {
    map: std::sync::Arc<Mmap>,
    start: usize,
    len: usize,
}

impl AsRef<[u32]> for MappedWords {
    fn as_ref(&self) -> &[u32] {
        // Cannot fail: `start` is a multiple of 4 in a page-aligned map.
        bytemuck::cast_slice(&self.map[self.start..self.start + 4 * self.len])
    }
}

impl std::fmt::Debug for MappedPhotons {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "MappedPhotons({} photons at byte {})",
            self.len, self.start
        )
    }
}

/// A loaded photon map.
#[derive(Debug)]
pub struct PhotonMap {
    pub header: TpmHeader,
    pub tree: PhotonTree<MappedPhotons>,
    /// True when the block checksums were verified: always for a loaded
    /// file (a mismatch is an error), false for a map built in memory.
    pub checksums_ok: bool,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> PmapError + '_ {
    move |source| PmapError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn invalid(path: &Path, what: impl Into<String>) -> PmapError {
    PmapError::Invalid {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

fn check_endian(path: &Path) -> Result<(), PmapError> {
    if cfg!(target_endian = "big") {
        return Err(invalid(
            path,
            "the .tpm format is little-endian and this machine is big-endian",
        ));
    }
    Ok(())
}

fn data_offset(header_len: usize) -> usize {
    (PREFIX_LEN + header_len).next_multiple_of(64)
}

/// Per-block results of the write pass; merged in block order so the header
/// does not depend on thread scheduling.
struct BlockStats {
    crc: u32,
    flux: [f64; 3],
    lo: [f32; 4],
    hi: [f32; 4],
}

impl BlockStats {
    fn new(crc: u32) -> Self {
        let (lo, hi) = ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]);
        BlockStats {
            crc,
            flux: [0.0; 3],
            lo,
            hi,
        }
    }

    fn include(&mut self, flux: [f64; 3], lo: [f32; 4], hi: [f32; 4]) {
        self.flux = std::array::from_fn(|c| self.flux[c] + flux[c]);
        self.lo = std::array::from_fn(|a| self.lo[a].min(lo[a]));
        self.hi = std::array::from_fn(|a| self.hi[a].max(hi[a]));
    }
}

fn block_stats(block: &[Photon]) -> BlockStats {
    let mut st = BlockStats::new(crc32fast::hash(bytemuck::cast_slice(block)));
    for p in block {
        let k = [p.pos().x, p.pos().y, p.pos().z, p.s()];
        st.include(p.flux().map(f64::from), k, k);
    }
    st
}

/// `header` with the fields derived from the photons filled in (`version`,
/// `stored`, `stored_flux`, bounding box, s range, `record_size`, a default
/// `block_size`), and the per-block statistics of the file's blocks.
fn finished_header(header: &TpmHeader, photons: &[Photon]) -> (TpmHeader, Vec<BlockStats>) {
    let mut st = StreamStats::new(header);
    st.add(photons);
    st.finish()
}

/// [`finished_header`] over photons handed in pieces, in file order, each
/// piece but the last a whole number of blocks (the out-of-core writer).
pub(crate) struct StreamStats {
    header: TpmHeader,
    stats: Vec<BlockStats>,
    stored: u64,
}

impl StreamStats {
    pub(crate) fn new(header: &TpmHeader) -> StreamStats {
        let mut header = header.clone();
        if header.block_size == 0 {
            header.block_size = DEFAULT_BLOCK_SIZE;
        }
        StreamStats { header, stats: Vec::new(), stored: 0 }
    }

    pub(crate) fn block_size(&self) -> usize {
        self.header.block_size as usize
    }

    pub(crate) fn add(&mut self, photons: &[Photon]) {
        debug_assert!(self.stored % self.header.block_size as u64 == 0);
        self.stats.par_extend(photons.par_chunks(self.block_size()).map(block_stats));
        self.stored += photons.len() as u64;
    }

    fn finish(self) -> (TpmHeader, Vec<BlockStats>) {
        let mut h = self.header;
        let mut total = BlockStats::new(0);
        for st in &self.stats {
            total.include(st.flux, st.lo, st.hi);
        }
        let (mut lo, mut hi) = (total.lo, total.hi);
        if self.stored == 0 {
            (lo, hi) = ([0.0; 4], [0.0; 4]);
        }
        h.version = TPM_VERSION;
        h.stored = self.stored;
        h.record_size = PHOTON_SIZE as u32;
        h.stored_flux = total.flux;
        (h.bbox_min, h.bbox_max) = ([lo[0], lo[1], lo[2]], [hi[0], hi[1], hi[2]]);
        (h.s_min, h.s_max) = (lo[3], hi[3]);
        (h, self.stats)
    }

    /// The finished header and the block checksum table.
    pub(crate) fn finish_with_crcs(self) -> (TpmHeader, Vec<u32>) {
        let (h, stats) = self.finish();
        (h, stats.iter().map(|s| s.crc).collect())
    }
}

/// The prefix of a file with header `json` (padded to `json_len` with
/// spaces, which JSON ignores): magic, version, length, CRC, JSON, zeros
/// to the 64-byte edge where the photons start.
pub(crate) fn file_prefix(json: &[u8], json_len: usize) -> Vec<u8> {
    let mut json = json.to_vec();
    json.resize(json_len, b' ');
    let mut head = Vec::with_capacity(data_offset(json_len));
    head.extend_from_slice(TPM_MAGIC);
    head.extend_from_slice(&TPM_VERSION.to_le_bytes());
    head.extend_from_slice(&(json_len as u32).to_le_bytes());
    head.extend_from_slice(&crc32fast::hash(&json).to_le_bytes());
    head.extend_from_slice(&json);
    head.resize(data_offset(json_len), 0);
    head
}

/// Where the photons start in a file whose header is `json_len` bytes.
pub(crate) fn photons_offset(json_len: usize) -> usize {
    data_offset(json_len)
}

impl PhotonMap {
    /// A map held in memory, as [`load_tpm`] would return it after
    /// [`write_tpm`]: the same header and the photons in the same order (in
    /// an anonymous mapping, so every map has one type).
    pub fn in_memory(header: &TpmHeader, tree: &PhotonTree) -> std::io::Result<PhotonMap> {
        let photons = tree.photons();
        let (header, _) = finished_header(header, photons);
        let bytes: &[u8] = bytemuck::cast_slice(photons);
        let mut anon = memmap2::MmapMut::map_anon(bytes.len().max(1))?;
        anon[..bytes.len()].copy_from_slice(bytes);
        let stored = MappedPhotons { map: std::sync::Arc::new(anon.make_read_only()?), start: 0, len: photons.len() };
        Ok(PhotonMap { header, tree: PhotonTree::from_tree_order(stored), checksums_ok: false })
    }

    /// The first damaged block a query met in a map opened in place
    /// (`map::paged`), as an error naming the file and the block; results
    /// computed from it are not to be used.
    pub fn damage(&self) -> Result<(), PmapError> {
        match self.tree.paging().and_then(|p| p.pager.damage()) {
            Some(what) => Err(PmapError::Damaged { what }),
            None => Ok(()),
        }
    }

    /// Takes `bytes` from a map read in place for other memory about to be
    /// held (a cube's buffers), until [`PhotonMap::release`]: false, and
    /// nothing taken, when the blocks would be left less than a query needs.
    /// Maps held whole are not budgeted: always true.
    pub fn reserve(&self, bytes: u64) -> bool {
        self.tree.paging().is_none_or(|p| p.pager.reserve(bytes))
    }

    /// Gives back what [`PhotonMap::reserve`] took.
    pub fn release(&self, bytes: u64) {
        if let Some(p) = self.tree.paging() {
            p.pager.release(bytes)
        }
    }

    /// Loads a `.tpm` file ([`load_tpm`]).
    pub fn load(path: &Path, check_order: bool) -> Result<PhotonMap, PmapError> {
        load_tpm(path, check_order)
    }

    /// Writes the map to `path` atomically ([`write_tpm`]).
    pub fn save(&self, path: &Path, overwrite: bool) -> Result<(), PmapError> {
        write_tpm(path, &self.header, &self.tree, overwrite)
    }
}

/// Writes `tree` with `header` to `path` atomically. The fields derived from
/// the photons (`version`, `stored`, `stored_flux`, bounding box, s range,
/// `record_size`) are recomputed; `block_size = 0` means the default.
/// Refuses to replace an existing file unless `overwrite`.
pub fn write_tpm<S: AsRef<[Photon]> + Sync>(
    path: &Path,
    header: &TpmHeader,
    tree: &PhotonTree<S>,
    overwrite: bool,
) -> Result<(), PmapError> {
    check_endian(path)?;
    if !overwrite && path.exists() {
        return Err(PmapError::Exists {
            path: path.to_path_buf(),
        });
    }
    let (h, stats) = finished_header(header, tree.photons());
    let photons = tree.photons();
    let json = serde_json::to_vec_pretty(&h).map_err(|source| PmapError::HeaderJson {
        path: path.to_path_buf(),
        source,
    })?;
    // serde_json writes NaN and infinities as null, which would not load back.
    if serde_json::from_slice::<TpmHeader>(&json).is_err() {
        return Err(invalid(
            path,
            "header contains a non-finite number (NaN or infinity)",
        ));
    }
    let header_len = u32::try_from(json.len()).map_err(|_| invalid(path, "header too large"))?;

    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".slowlight-").suffix(".tpm.tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // NamedTempFile defaults to 0600; the final file should follow the umask.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir).map_err(io_err(path))?;
    let pad = data_offset(json.len()) - PREFIX_LEN - json.len();
    let mut head = Vec::with_capacity(PREFIX_LEN + json.len() + pad);
    head.extend_from_slice(TPM_MAGIC);
    head.extend_from_slice(&TPM_VERSION.to_le_bytes());
    head.extend_from_slice(&header_len.to_le_bytes());
    head.extend_from_slice(&crc32fast::hash(&json).to_le_bytes());
    head.extend_from_slice(&json);
    head.resize(head.len() + pad, 0);
    let crcs: Vec<u8> = stats.iter().flat_map(|st| st.crc.to_le_bytes()).collect();
    // A shard's photons are not in tree order: no index.
    let words = if h.shard.is_none() { tree.indirect_index_words() } else { None };
    let mut index = Vec::new();
    if let Some(words) = &words {
        index.extend_from_slice(INDEX_MAGIC);
        index.extend_from_slice(&(words.len() as u32).to_le_bytes());
        index.extend_from_slice(&crc32fast::hash(bytemuck::cast_slice(words)).to_le_bytes());
    }
    let words: &[u8] = words.as_deref().map_or(&[], bytemuck::cast_slice);
    let pieces = [&head[..], bytemuck::cast_slice(photons), &crcs[..], &index[..], words, &TPM_TRAILER[..]];
    write_mapped(tmp.as_file(), &pieces)
        .and_then(|done| if done { Ok(()) } else { write_buffered(tmp.as_file(), &pieces) })
        .map_err(io_err(path))?;
    // No fsync: the rename alone is atomic for readers, who see the old file
    // or the complete new one; waiting for the disk would only add crash
    // durability, which Radiance's mkpmap does not offer either.
    let persisted = if overwrite {
        tmp.persist(path)
    } else {
        tmp.persist_noclobber(path)
    };
    persisted.map(drop).map_err(|e| match e.error.kind() {
        std::io::ErrorKind::AlreadyExists => PmapError::Exists {
            path: path.to_path_buf(),
        },
        _ => PmapError::Io {
            path: path.to_path_buf(),
            source: e.error,
        },
    })
}

/// Writes `pieces` one after the other from the start of `file`.
fn write_buffered(file: &File, pieces: &[&[u8]]) -> std::io::Result<()> {
    let mut w = BufWriter::with_capacity(1 << 20, file);
    for p in pieces {
        w.write_all(p)?;
    }
    w.flush()
}

/// Bytes of a file mapped and filled at a time, so the mapped pages add
/// little to the resident set.
const MAP_WINDOW: usize = 32 << 20;

/// Writes `pieces` one after the other into `file` (empty) through shared
/// mappings, copying on all threads: one `write` fills the page cache on one
/// core, and where fresh pages are slow to fault in (measured on a 2-core VM:
/// 0.7–1 s for 280 MB, against 0.15 s for this) that copy was the file stage. The space is
/// reserved first so that a full disk is an error here, not a SIGBUS in the
/// copy. `Ok(false)`: the file system cannot reserve or map, write instead.
#[cfg(target_os = "linux")]
fn write_mapped(file: &File, pieces: &[&[u8]]) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    let total: usize = pieces.iter().map(|p| p.len()).sum();
    // SAFETY: plain syscall on an open descriptor.
    if unsafe { libc::fallocate(file.as_raw_fd(), 0, 0, total as libc::off_t) } != 0 {
        let e = std::io::Error::last_os_error();
        return match e.raw_os_error() {
            Some(libc::EOPNOTSUPP | libc::ENOSYS) => Ok(false),
            _ => Err(e),
        };
    }
    for start in (0..total).step_by(MAP_WINDOW) {
        let len = MAP_WINDOW.min(total - start);
        // SAFETY: the file is our own new temporary file, not truncated while mapped.
        let map = unsafe { memmap2::MmapOptions::new().offset(start as u64).len(len).map_mut(file) };
        let Ok(mut map) = map else { return Ok(false) };
        map.par_chunks_mut(1 << 20)
            .enumerate()
            .for_each(|(k, dst)| copy_from_pieces(pieces, start + (k << 20), dst));
    }
    Ok(true)
}

#[cfg(not(target_os = "linux"))]
fn write_mapped(_: &File, _: &[&[u8]]) -> std::io::Result<bool> {
    Ok(false)
}

/// Fills `dst` with bytes `at..at + dst.len()` of the concatenated `pieces`.
fn copy_from_pieces(pieces: &[&[u8]], mut at: usize, mut dst: &mut [u8]) {
    for p in pieces {
        if dst.is_empty() {
            return;
        }
        if at >= p.len() {
            at -= p.len();
            continue;
        }
        let n = dst.len().min(p.len() - at);
        let (now, rest) = std::mem::take(&mut dst).split_at_mut(n);
        now.copy_from_slice(&p[at..at + n]);
        dst = rest;
        at = 0;
    }
}

fn read_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Memory-maps a `.tpm` file and checks every block CRC in parallel (about
/// 0.1 s per GB on two cores). With `check_order`, also checks the kd-tree
/// order (`slowlight info`).
///
/// The file must not be modified while the map is alive (a general
/// limitation of memory mapping).
pub fn load_tpm(path: &Path, check_order: bool) -> Result<PhotonMap, PmapError> {
    read_tpm(path, check_order, false)
}

/// Maps a shard's file (or a whole map's), checksums verified; its photons
/// are in the order they were written.
pub fn load_shard(path: &Path) -> Result<PhotonMap, PmapError> {
    read_tpm(path, false, true)
}

/// A mapped `.tpm` file whose prefix, header, sizes and trailer are checked
/// (not yet its photon blocks): the map, its header and the photons' range.
pub(crate) struct CheckedFile {
    pub map: Mmap,
    pub header: TpmHeader,
    pub start: usize,
    pub len: usize,
    /// The 3D index section, if any: where its words start, how many, and
    /// their CRC (not yet verified).
    pub index: Option<(usize, usize, u32)>,
}

fn read_tpm(path: &Path, check_order: bool, allow_shard: bool) -> Result<PhotonMap, PmapError> {
    let CheckedFile { map, header, start, len, index } = open_checked(path)?;
    let stored = len as u64;
    let photon_bytes = &map[start..start + len * PHOTON_SIZE];
    {
        let table = start + len * PHOTON_SIZE;
        let block_bytes = header.block_size as usize * PHOTON_SIZE;
        // One parallel pass per block: its checksum, then (the block hot in
        // cache) whether every position and path length is finite. Values
        // that are not, under a matching checksum, were written so (a forged
        // or foreign file), and no search could place them.
        let finite = |p: &Photon| (p.pos() * 0.0).cmpeq(glam::Vec3::ZERO).all() && p.s() * 0.0 == 0.0;
        let per_block: Vec<(bool, Option<usize>)> = photon_bytes
            .par_chunks(block_bytes)
            .enumerate()
            .map(|(b, bytes)| {
                if crc32fast::hash(bytes) != read_u32(&map, table + 4 * b) {
                    return (false, None);
                }
                let ps: &[Photon] = bytemuck::cast_slice(bytes);
                // Branch-free over the block; the first bad photon only where there is one.
                let odd = (!ps.iter().fold(true, |ok, p| ok & finite(p))).then(|| ps.iter().position(|p| !finite(p))).flatten();
                (true, odd.map(|j| b * header.block_size as usize + j))
            })
            .collect();
        if let Some(block) = per_block.iter().position(|(crc_ok, _)| !crc_ok) {
            let block = block as u64;
            let first = block * header.block_size as u64;
            let end = (first + header.block_size as u64).min(stored);
            return Err(PmapError::BlockChecksum {
                path: path.to_path_buf(),
                block,
                first,
                end,
            });
        }
        if let Some(i) = per_block.iter().find_map(|&(_, odd)| odd) {
            return Err(invalid(path, format!("photon {i} (byte {}) has a position or path length that is not a finite number", start + i * PHOTON_SIZE)));
        }
    }
    if let Some(sh) = header.shard {
        if !allow_shard {
            return Err(invalid(
                path,
                format!("this is shard {}/{} of a photon map; join all {} with `slowlight merge-maps`", sh.index, sh.of, sh.of),
            ));
        }
    }
    if let Some((at, n, crc)) = index {
        if crc32fast::hash(&map[at..at + 4 * n]) != crc {
            return Err(invalid(path, format!("3D index (bytes {at}..{}) checksum mismatch", at + 4 * n)));
        }
    }
    let map = std::sync::Arc::new(map);
    let mut tree = PhotonTree::from_tree_order(MappedPhotons { map: map.clone(), start, len });
    if let Some((start, len, _)) = index {
        tree = tree
            .with_stored_index(StoredIndex::new(std::sync::Arc::new(MappedWords { map, start, len })))
            .map_err(|e| invalid(path, format!("3D index: {e}")))?;
    }
    if check_order {
        tree.check_order()
            .map_err(|i| invalid(path, format!("photon {i} is out of kd-tree order")))?;
        tree.check_stored_index().map_err(|e| invalid(path, format!("3D index: {e}")))?;
    }
    Ok(PhotonMap {
        header,
        tree,
        checksums_ok: true,
    })
}


/// Maps `path` and checks everything but the photon blocks ([`CheckedFile`]).
pub(crate) fn open_checked(path: &Path) -> Result<CheckedFile, PmapError> {
    check_endian(path)?;
    let file = File::open(path).map_err(io_err(path))?;
    // SAFETY: the mapping is read-only; concurrent truncation by another
    // process is the documented caveat of memory-mapped files.
    let map = unsafe { Mmap::map(&file) }.map_err(io_err(path))?;
    let found = map.len() as u64;
    let truncated = |expected: u64| PmapError::Truncated {
        path: path.to_path_buf(),
        expected,
        found,
    };

    if map.len() < TPM_MAGIC.len() || &map[..8] != TPM_MAGIC {
        return Err(PmapError::BadMagic {
            path: path.to_path_buf(),
        });
    }
    if map.len() < PREFIX_LEN {
        return Err(truncated(PREFIX_LEN as u64));
    }
    let version = read_u32(&map, 8);
    if version > TPM_VERSION {
        return Err(PmapError::NewerVersion {
            path: path.to_path_buf(),
            version,
        });
    }
    if version != TPM_VERSION {
        return Err(invalid(path, format!("unsupported version {version}")));
    }
    let header_len = read_u32(&map, 12) as usize;
    let header_end = PREFIX_LEN as u64 + header_len as u64;
    if header_end > found {
        return Err(truncated(header_end));
    }
    let json = &map[PREFIX_LEN..PREFIX_LEN + header_len];
    if crc32fast::hash(json) != read_u32(&map, 16) {
        return Err(invalid(path, "header checksum mismatch"));
    }
    let header: TpmHeader =
        serde_json::from_slice(json).map_err(|source| PmapError::HeaderJson {
            path: path.to_path_buf(),
            source,
        })?;
    if header.version != version {
        return Err(invalid(
            path,
            format!(
                "header says version {} but the file is version {version}",
                header.version
            ),
        ));
    }
    if header.record_size as usize != PHOTON_SIZE {
        return Err(invalid(
            path,
            format!(
                "record size {} (this reads {PHOTON_SIZE}-byte photons)",
                header.record_size
            ),
        ));
    }
    if header.block_size == 0 {
        return Err(invalid(path, "block size 0"));
    }

    // Check the photon count against the file length before using it; with
    // at most 2^32 photons none of the sizes below can overflow a u64.
    let stored = header.stored;
    if stored > u32::MAX as u64 {
        return Err(invalid(path, format!("implausible photon count {stored}")));
    }
    let n_blocks = stored.div_ceil(header.block_size as u64);
    let data_off = data_offset(header_len) as u64;
    let base = data_off + stored * PHOTON_SIZE as u64 + 4 * n_blocks;
    let mut expected = base + TPM_TRAILER.len() as u64;
    // The optional index section, recognised by its magic where the trailer would be.
    let mut index = None;
    if found >= expected && &map[base as usize..expected as usize] == INDEX_MAGIC {
        expected = base + 16 + TPM_TRAILER.len() as u64;
        if found < expected {
            return Err(truncated(expected));
        }
        let n = read_u32(&map, base as usize + 8) as u64;
        if n > stored {
            return Err(invalid(path, format!("3D index of {n} entries for {stored} photons")));
        }
        expected += 4 * n;
        index = Some(((base + 16) as usize, n as usize, read_u32(&map, base as usize + 12)));
    }
    if found < expected {
        return Err(truncated(expected));
    }
    if found > expected {
        return Err(invalid(
            path,
            format!(
                "{} unexpected bytes after {expected} (header says {stored} photons)",
                found - expected
            ),
        ));
    }
    if &map[map.len() - 8..] != TPM_TRAILER {
        return Err(invalid(path, "bad trailer (file damaged at the end)"));
    }

    let (start, len) = (data_off as usize, stored as usize);
    if bytemuck::try_cast_slice::<u8, Photon>(&map[start..start + len * PHOTON_SIZE]).is_err() {
        return Err(invalid(path, "photon data is misaligned in memory"));
    }
    Ok(CheckedFile { map, header, start, len, index })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn header(block_size: u32) -> TpmHeader {
        TpmHeader {
            version: 0,
            c: 299_792_458.0,
            meters_per_unit: 1.0,
            emitted: 1000,
            stored: 0,
            total_power: [10.0, 20.0, 30.0],
            stored_flux: [0.0; 3],
            bbox_min: [0.0; 3],
            bbox_max: [0.0; 3],
            s_min: 0.0,
            s_max: 0.0,
            sources: vec![SourceInfo {
                name: "lamp".into(),
                modifier: "bright".into(),
                kind: "sphere".into(),
                power: [10.0, 20.0, 30.0],
            }],
            command_line: "slowlight photons -o x.tpm".into(),
            seed: 7,
            max_bounces: 5,
            time_origin: "t = 0 at emission".into(),
            block_size,
            record_size: 0,
            created_by: "test".into(),
            shard: None,
            pass: 0,
            paged: None,
            refraction_bounces: false,
        }
    }

    fn tree(n: usize) -> PhotonTree {
        let ps = (0..n)
            .map(|i| {
                let f = i as f32;
                Photon::new(
                    Vec3::new(f.sin(), f.cos() * 2.0, f * 0.1),
                    1.0 + f,
                    [0.5, 0.25, 1.0],
                    Vec3::Y,
                    i as u16 % 3,
                    (i % 4) as u8,
                )
            })
            .collect();
        PhotonTree::build(ps)
    }

    #[test]
    fn mapped_and_buffered_writes_give_the_same_bytes() {
        // Pieces that straddle map windows and copy chunks.
        let big: Vec<u8> = (0..MAP_WINDOW + 3 * (1 << 20) + 5).map(|i| (i * 31 % 251) as u8).collect();
        let pieces = [&b"head"[..], &[][..], &big[..7], &big[7..], &b"END"[..]];
        let want: Vec<u8> = pieces.concat();
        let dir = tempfile::tempdir().unwrap();
        let mapped = File::options().read(true).write(true).create_new(true).open(dir.path().join("m")).unwrap();
        let buffered = File::create_new(dir.path().join("b")).unwrap();
        // `false` where the file system cannot reserve space or map files.
        let done = write_mapped(&mapped, &pieces).unwrap();
        write_buffered(&buffered, &pieces).unwrap();
        assert!(std::fs::read(dir.path().join("b")).unwrap() == want);
        if done {
            assert!(std::fs::read(dir.path().join("m")).unwrap() == want);
        }
    }

    #[test]
    fn round_trip_preserves_photons_and_header() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.tpm");
        let t = tree(1000);
        write_tpm(&path, &header(300), &t, false).unwrap();
        let m = load_tpm(&path, true).unwrap();
        assert!(m.checksums_ok);
        assert!(
            bytemuck::cast_slice::<_, u8>(m.tree.photons())
                == bytemuck::cast_slice::<_, u8>(t.photons())
        );
        let h = &m.header;
        assert_eq!(
            (h.version, h.stored, h.record_size, h.block_size),
            (1, 1000, 28, 300)
        );
        // 0.5, 0.25 and 1.0 are exact in RGBE.
        assert_eq!(h.stored_flux, [500.0, 250.0, 1000.0]);
        assert_eq!((h.s_min, h.s_max), (1.0, 1000.0));
        assert_eq!(h.bbox_max[2], 99.9);
        let mut expect = header(300);
        (expect.version, expect.stored, expect.record_size) = (1, 1000, 28);
        (expect.stored_flux, expect.bbox_min, expect.bbox_max) =
            (h.stored_flux, h.bbox_min, h.bbox_max);
        (expect.s_min, expect.s_max) = (h.s_min, h.s_max);
        assert_eq!(h, &expect);
        // Photon data starts on a 64-byte boundary of the file.
        let bytes = std::fs::read(&path).unwrap();
        let hl = read_u32(&bytes, 12) as usize;
        assert_eq!(
            &bytes[data_offset(hl)..data_offset(hl) + 28],
            bytemuck::bytes_of(&t.photons()[0])
        );
        assert_eq!(data_offset(hl) % 64, 0);
    }

    #[test]
    fn empty_map_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.tpm");
        write_tpm(&path, &header(0), &tree(0), false).unwrap();
        let m = load_tpm(&path, true).unwrap();
        assert_eq!((m.tree.len(), m.header.block_size), (0, DEFAULT_BLOCK_SIZE));
    }

    #[test]
    fn refuses_to_overwrite_unless_asked() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("o.tpm");
        write_tpm(&path, &header(0), &tree(10), false).unwrap();
        let e = write_tpm(&path, &header(0), &tree(20), false).unwrap_err();
        assert!(matches!(e, PmapError::Exists { .. }));
        assert!(
            e.to_string()
                .ends_with("o.tpm: exists; use -fo+ to overwrite"),
            "{e}"
        );
        assert_eq!(load_tpm(&path, true).unwrap().tree.len(), 10);
        write_tpm(&path, &header(0), &tree(20), true).unwrap();
        assert_eq!(load_tpm(&path, true).unwrap().tree.len(), 20);
        // No temporary files left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn non_finite_header_is_rejected_on_write() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("n.tpm");
        let mut h = header(0);
        h.c = f64::NAN;
        assert!(matches!(
            write_tpm(&path, &h, &tree(3), false),
            Err(PmapError::Invalid { .. })
        ));
        assert!(!path.exists());
    }

    fn write_bytes(dir: &Path, bytes: &[u8]) -> PathBuf {
        let p = dir.join("m.tpm");
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn truncation_at_any_offset_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.tpm");
        write_tpm(&path, &header(16), &tree(50), false).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        for cut in 0..bytes.len() {
            let p = write_bytes(dir.path(), &bytes[..cut]);
            let e = load_tpm(&p, false)
                .err()
                .unwrap_or_else(|| panic!("cut at {cut} loaded"));
            // Shorter than the magic number there is nothing to recognise.
            if cut >= TPM_MAGIC.len() {
                assert!(
                    matches!(e, PmapError::Truncated { found, .. } if found == cut as u64),
                    "cut {cut}: {e}"
                );
                assert!(e.to_string().contains(": truncated: expected "), "{e}");
            }
        }
    }

    #[test]
    fn every_flipped_byte_is_caught_or_harmless() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.tpm");
        let t = tree(40);
        write_tpm(&path, &header(16), &t, false).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let hl = read_u32(&bytes, 12) as usize;
        let padding = PREFIX_LEN + hl..data_offset(hl);
        assert!(!padding.is_empty(), "test needs a file with padding");
        for i in 0..bytes.len() {
            for flip in [0x01u8, 0x80, 0xff] {
                let mut b = bytes.clone();
                b[i] ^= flip;
                let p = write_bytes(dir.path(), &b);
                match load_tpm(&p, true) {
                    Ok(m) => {
                        assert!(
                            padding.contains(&i),
                            "flip {flip:#x} at byte {i} went unnoticed"
                        );
                        assert!(m.tree.photons() == t.photons());
                    }
                    Err(e) => assert!(e.to_string().starts_with(&p.display().to_string()), "{e}"),
                }
            }
        }
    }

    #[test]
    fn specific_corruptions_have_specific_messages() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.tpm");
        write_tpm(&path, &header(16), &tree(40), false).unwrap();
        let bytes = std::fs::read(&path).unwrap();

        let mut b = bytes.clone();
        b[8..12].copy_from_slice(&2u32.to_le_bytes());
        let e = load_tpm(&write_bytes(dir.path(), &b), false).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("written by a newer slowlight (version 2), this reads version 1"),
            "{e}"
        );

        // A CRLF -> LF conversion shifts everything after byte 6.
        let mut b = bytes.clone();
        b.remove(6);
        assert!(matches!(
            load_tpm(&write_bytes(dir.path(), &b), false),
            Err(PmapError::BadMagic { .. })
        ));

        let hl = read_u32(&bytes, 12) as usize;
        let mut b = bytes.clone();
        b[data_offset(hl) + 28 * 20] ^= 4; // photon 20 lies in block 1 (16..32)
        let e = load_tpm(&write_bytes(dir.path(), &b), true).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("block 1 (photons 16..32) checksum mismatch"),
            "{e}"
        );
        // The blocks are verified on every load, not only by `info`.
        let e = load_tpm(&write_bytes(dir.path(), &b), false).unwrap_err();
        assert!(e.to_string().ends_with("block 1 (photons 16..32) checksum mismatch"), "{e}");

        let mut b = bytes.clone();
        b.extend_from_slice(b"junk");
        assert!(matches!(
            load_tpm(&write_bytes(dir.path(), &b), false),
            Err(PmapError::Invalid { .. })
        ));
    }

    /// A file with a valid prefix, header and trailer but only 64 bytes of data.
    fn forged(h: &TpmHeader) -> (Vec<u8>, usize) {
        let json = serde_json::to_vec(h).unwrap();
        let mut b = TPM_MAGIC.to_vec();
        b.extend_from_slice(&1u32.to_le_bytes());
        b.extend_from_slice(&(json.len() as u32).to_le_bytes());
        b.extend_from_slice(&crc32fast::hash(&json).to_le_bytes());
        b.extend_from_slice(&json);
        b.resize(data_offset(json.len()) + 64, 0);
        b.extend_from_slice(TPM_TRAILER);
        (b, json.len())
    }

    #[test]
    fn huge_photon_count_is_rejected_without_allocating() {
        let dir = tempfile::tempdir().unwrap();
        let mut h = header(16);
        (h.version, h.record_size) = (1, 28);
        h.block_size = 1;
        for stored in [u64::MAX, u64::MAX / 2, 1 << 33] {
            h.stored = stored;
            let e = load_tpm(&write_bytes(dir.path(), &forged(&h).0), true).unwrap_err();
            assert!(
                e.to_string()
                    .contains(&format!("implausible photon count {stored}")),
                "{e}"
            );
        }
        (h.stored, h.block_size) = (1 << 31, 16);
        let (b, hl) = forged(&h);
        let expected = data_offset(hl) as u64 + 28 * (1 << 31) + 4 * (1 << 27) + 8;
        let e = load_tpm(&write_bytes(dir.path(), &b), true).unwrap_err();
        assert!(
            matches!(e, PmapError::Truncated { expected: x, found, .. } if x == expected && found == b.len() as u64),
            "{e}"
        );
    }

    /// Where the 3D index section starts in `bytes`, a file of `n` photons in blocks of `b`.
    fn index_at(bytes: &[u8], n: usize, b: usize) -> usize {
        data_offset(read_u32(bytes, 12) as usize) + 28 * n + 4 * n.div_ceil(b)
    }

    /// `tree(n)` written to `dir/name` in blocks of `block`: the path and the bytes.
    fn written(dir: &Path, name: &str, n: usize, block: u32) -> (PathBuf, Vec<u8>) {
        let path = dir.join(name);
        write_tpm(&path, &header(block), &tree(n), false).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        (path, bytes)
    }

    #[test]
    fn the_3d_index_is_stored_and_read_back_instead_of_built() {
        use crate::map::kdtree::{Budget, IndirectSearch, Neighbours};
        let dir = tempfile::tempdir().unwrap();
        let (path, bytes) = written(dir.path(), "i.tpm", 1000, 300);
        let t = tree(1000);
        let at = index_at(&bytes, 1000, 300);
        assert_eq!(&bytes[at..at + 8], INDEX_MAGIC);
        // Bounce i % 4: 750 indirect photons, 4 bytes each.
        assert_eq!(read_u32(&bytes, at + 8), 750);
        assert_eq!(bytes.len(), at + 16 + 4 * 750 + 8);
        let m = load_tpm(&path, true).unwrap();
        assert_eq!(m.tree.stored_index_len(), Some(750));
        // A file without the section (as older slowlight wrote) loads and builds it.
        let mut old = bytes[..at].to_vec();
        old.extend_from_slice(TPM_TRAILER);
        let o = load_tpm(&write_bytes(dir.path(), &old), true).unwrap();
        assert_eq!(o.tree.stored_index_len(), None);
        let built = t.indirect_index_words().unwrap();
        assert_eq!(built.len(), 750);
        assert_eq!(o.tree.indirect_index_words().unwrap(), built);
        assert_eq!(m.tree.indirect_index_words().unwrap(), built);
        // Searches through the stored index find what a built one finds.
        let (mut a, mut b) = (Neighbours::with_capacity(20), Neighbours::with_capacity(20));
        for k in 0..50 {
            let x = t.photons()[k * 20].pos() + Vec3::new(0.01, -0.02, 0.03);
            let budget = Budget { k: 20, max_dist2: f32::INFINITY };
            m.tree.knn_spatial(x, (1, u8::MAX), IndirectSearch::Together, budget, |_| true, &mut a);
            o.tree.knn_spatial(x, (1, u8::MAX), IndirectSearch::Together, budget, |_| true, &mut b);
            assert_eq!(a.iter().collect::<Vec<_>>(), b.iter().collect::<Vec<_>>());
            assert_eq!(a.iter().count(), 20);
        }
    }

    #[test]
    fn a_forged_3d_index_is_refused_with_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let (_, bytes) = written(dir.path(), "x.tpm", 1000, 300);
        let at = index_at(&bytes, 1000, 300);
        // Words changed with their checksum mended: only the checks of the words catch it.
        let forge = |k: usize, word: u32| {
            let mut b = bytes.clone();
            b[at + 16 + 4 * k..at + 20 + 4 * k].copy_from_slice(&word.to_le_bytes());
            let crc = crc32fast::hash(&b[at + 16..at + 16 + 4 * 750]);
            b[at + 12..at + 16].copy_from_slice(&crc.to_le_bytes());
            write_bytes(dir.path(), &b)
        };
        let e = load_tpm(&forge(3, 5000), false).unwrap_err().to_string();
        assert!(e.ends_with("3D index: entry 3 names photon 5000 (axis 0) in a map of 1000"), "{e}");
        let e = load_tpm(&forge(3, 7 | 3 << 30), false).unwrap_err().to_string();
        assert!(e.ends_with("3D index: entry 3 names photon 7 (axis 3) in a map of 1000"), "{e}");
        // In bounds but listing a photon twice: queries stay safe, `info`'s check names it.
        let first = read_u32(&bytes, at + 16) & ((1 << 30) - 1);
        let twice = forge(1, first);
        assert!(load_tpm(&twice, false).is_ok());
        let e = load_tpm(&twice, true).unwrap_err().to_string();
        assert!(e.contains("3D index: entry ") && e.ends_with("is not an indirect photon, or is listed twice"), "{e}");
        // Damage the checksum does catch.
        let mut b = bytes.clone();
        b[at + 40] ^= 1;
        let e = load_tpm(&write_bytes(dir.path(), &b), false).unwrap_err().to_string();
        assert!(e.ends_with(&format!("3D index (bytes {}..{}) checksum mismatch", at + 16, at + 16 + 3000)), "{e}");
        // More entries than photons.
        let mut b = bytes.clone();
        b[at + 8..at + 12].copy_from_slice(&1001u32.to_le_bytes());
        let e = load_tpm(&write_bytes(dir.path(), &b), false).unwrap_err().to_string();
        assert!(e.ends_with("3D index of 1001 entries for 1000 photons"), "{e}");
    }

    #[test]
    fn a_photon_at_a_non_finite_place_is_refused_by_offset() {
        let dir = tempfile::tempdir().unwrap();
        let (_, mut bytes) = written(dir.path(), "nan.tpm", 100, 16);
        let d = data_offset(read_u32(&bytes, 12) as usize);
        // Photon 37's y made NaN, its block's checksum mended: only the value is wrong.
        let at = d + 37 * 28;
        bytes[at + 4..at + 8].copy_from_slice(&f32::NAN.to_le_bytes());
        let crc = crc32fast::hash(&bytes[d + 32 * 28..d + 48 * 28]);
        let table = d + 100 * 28;
        bytes[table + 8..table + 12].copy_from_slice(&crc.to_le_bytes());
        let p = write_bytes(dir.path(), &bytes);
        let e = load_tpm(&p, false).unwrap_err().to_string();
        assert!(e.starts_with(&p.display().to_string()), "{e}");
        assert!(e.ends_with(&format!("photon 37 (byte {at}) has a position or path length that is not a finite number")), "{e}");
    }

    #[test]
    fn missing_file_names_the_file() {
        let e = load_tpm(Path::new("/nonexistent/dir/x.tpm"), false).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/dir/x.tpm: "), "{e}");
    }
}
