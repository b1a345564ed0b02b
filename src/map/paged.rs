//! Maps built out of core (`mkpmap --mem`) queried in place: the file is
//! memory-mapped, and a block (a subtree at the header's page depth, see
//! [`PagedInfo`]) is verified against its checksum the first time a query
//! reaches it. Blocks mapped in count against a budget of bytes; past it,
//! the least recently used ones are dropped from the process (their pages
//! stay in the file, and a later touch maps them in again).
//!
//! Parameters: the file, and `budget`, the bytes of blocks kept mapped
//! (`u64::MAX`: never drop). A damaged block is skipped by the query that
//! meets it and remembered; [`PhotonMap::damage`] reports it (file and
//! block), and the pipeline refuses to return a result from a map with
//! damage, so a flipped byte is an error, never a silent wrong picture.

use super::file::{open_checked, CheckedFile, MappedPhotons, PagedInfo, PhotonMap, PmapError};
use super::kdtree::{Pager, Paging, PhotonTree};
use crate::base::photon::PHOTON_SIZE;
use memmap2::Mmap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

/// Subtree ranges of the implicit tree over `n` photons down to `depth`:
/// the blocks (ranges at `depth`, left to right) and the nodes above them
/// (positions, ascending). Every range above the blocks is longer than a
/// bucket of the tree when `n >= min_photons(depth)`.
pub fn layout(n: usize, depth: u32) -> (Vec<(usize, usize)>, Vec<usize>) {
    fn walk(lo: usize, hi: usize, d: u32, blocks: &mut Vec<(usize, usize)>, top: &mut Vec<usize>) {
        if d == 0 {
            blocks.push((lo, hi));
            return;
        }
        let mid = lo + (hi - lo) / 2;
        walk(lo, mid, d - 1, blocks, top);
        top.push(mid);
        walk(mid + 1, hi, d - 1, blocks, top);
    }
    let (mut blocks, mut top) = (Vec::new(), Vec::new());
    walk(0, n, depth, &mut blocks, &mut top);
    (blocks, top)
}

/// Positions of the nodes above the blocks in heap order (root first,
/// children of h at 2h+1 and 2h+2), as the paged search numbers them.
fn heap_order(n: usize, depth: u32) -> Vec<usize> {
    let count = (1usize << depth) - 1;
    let mut pos = vec![0; count];
    let mut ranges = vec![(0usize, n, 0usize)];
    while let Some((lo, hi, h)) = ranges.pop() {
        if h < count {
            let mid = lo + (hi - lo) / 2;
            pos[h] = mid;
            ranges.push((lo, mid, 2 * h + 1));
            ranges.push((mid + 1, hi, 2 * h + 2));
        }
    }
    pos
}

/// Fewest photons for which blocks at `depth` leave no bucket above them:
/// every range above depth d holds at least 2^(d+1)·17 − 1 photons.
pub fn min_photons(depth: u32) -> u64 {
    (1u64 << depth) * 2 * 17
}

const NEW: u8 = 0;
const OK: u8 = 1;
const BAD: u8 = 2;

/// The blocks of a mapped file and what is known of each.
#[derive(Debug)]
pub struct FilePager {
    path: PathBuf,
    map: Arc<Mmap>,
    /// Byte offset of photon 0 in the file.
    start: usize,
    blocks: Vec<(usize, usize)>,
    crcs: Vec<u32>,
    state: Vec<AtomicU8>,
    resident: Vec<AtomicBool>,
    last_use: Vec<AtomicU64>,
    /// Advances on every block mapped in: blocks used since carry the same
    /// stamp, so the oldest stamps are the least recently used.
    clock: AtomicU64,
    resident_bytes: AtomicU64,
    peak_bytes: AtomicU64,
    verified: AtomicU64,
    /// Bytes of blocks to keep mapped (less what [`Pager::reserve`] took).
    budget: AtomicU64,
    /// The least budget a query needs: one block per thread plus one.
    floor: u64,
    /// The whole process's memory limit (`--mem`): within the blocks being
    /// mapped in of it, blocks are evicted whatever their count says
    /// (pages a thread faults in again in a block being dropped are the
    /// process's, not the count's).
    limit: u64,
    evicting: Mutex<()>,
    damage: Mutex<Option<String>>,
}

impl FilePager {
    fn bytes(&self, b: usize) -> &[u8] {
        let (lo, hi) = self.blocks[b];
        &self.map[self.start + lo * PHOTON_SIZE..self.start + hi * PHOTON_SIZE]
    }

    fn first_touch(&self, b: usize) -> bool {
        if self.state[b].load(Ordering::Acquire) == NEW {
            // Two threads may verify the same block at once; both agree.
            if crc32fast::hash(self.bytes(b)) != self.crcs[b] {
                self.state[b].store(BAD, Ordering::Release);
                let (lo, hi) = self.blocks[b];
                let msg = format!("{}: block {b} (photons {lo}..{hi}) checksum mismatch", self.path.display());
                self.damage.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(msg);
                return false;
            }
            if self.state[b].swap(OK, Ordering::AcqRel) == NEW {
                self.verified.fetch_add(1, Ordering::Relaxed);
            }
        }
        if self.state[b].load(Ordering::Acquire) == BAD {
            return false;
        }
        if !self.resident[b].swap(true, Ordering::AcqRel) {
            let now = self.clock.fetch_add(1, Ordering::Relaxed) + 1;
            self.last_use[b].store(now, Ordering::Relaxed);
            let len = self.bytes(b).len() as u64;
            let total = self.resident_bytes.fetch_add(len, Ordering::Relaxed) + len;
            self.peak_bytes.fetch_max(total, Ordering::Relaxed);
            if total > self.budget.load(Ordering::Relaxed) || process_resident_bytes().is_some_and(|r| r + self.floor > self.limit) {
                self.evict(b);
            }
        }
        true
    }

    /// Drops the least recently used blocks other than `keep` until the
    /// mapped blocks take three quarters of the budget.
    fn evict(&self, keep: usize) {
        let Ok(_guard) = self.evicting.try_lock() else { return };
        let target = self.budget.load(Ordering::Relaxed) / 4 * 3;
        let mut order: Vec<(u64, usize)> = (0..self.blocks.len())
            .filter(|&b| b != keep && self.resident[b].load(Ordering::Relaxed))
            .map(|b| (self.last_use[b].load(Ordering::Relaxed), b))
            .collect();
        order.sort_unstable();
        for (_, b) in order {
            if self.resident_bytes.load(Ordering::Relaxed) <= target {
                break;
            }
            self.drop_pages(b);
            self.resident[b].store(false, Ordering::Release);
            self.resident_bytes.fetch_sub(self.bytes(b).len() as u64, Ordering::Relaxed);
        }
    }

    /// Unmaps the pages of block `b` from this process.
    fn drop_pages(&self, b: usize) {
        let (lo, hi) = self.blocks[b];
        // Whole pages, the ones shared with a neighbour included: the nodes
        // above the blocks are read from a copy, and a neighbouring block
        // still in use faults its page in again (a kernel mapping large
        // folios around faults kept far more than a page per edge mapped).
        let page = page_size();
        let first = (self.start + lo * PHOTON_SIZE) / page * page;
        let end = (self.start + hi * PHOTON_SIZE).next_multiple_of(page).min(self.map.len());
        if end > first {
            // SAFETY: a read-only shared file mapping: other threads reading
            // these pages fault them in again from the file, same bytes.
            let _ = unsafe { self.map.unchecked_advise_range(memmap2::UncheckedAdvice::DontNeed, first, end - first) };
        }
    }

    /// Bytes of blocks mapped at the most.
    pub fn peak_bytes(&self) -> u64 {
        self.peak_bytes.load(Ordering::Relaxed)
    }
}

fn page_size() -> usize {
    // SAFETY: plain libc query.
    let p = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    if p > 0 {
        p as usize
    } else {
        4096
    }
}

impl Pager for FilePager {
    #[inline]
    fn touch(&self, block: usize) -> bool {
        if self.state[block].load(Ordering::Acquire) == OK && self.resident[block].load(Ordering::Relaxed) {
            let now = self.clock.load(Ordering::Relaxed);
            if self.last_use[block].load(Ordering::Relaxed) != now {
                self.last_use[block].store(now, Ordering::Relaxed);
            }
            return true;
        }
        self.first_touch(block)
    }

    fn damage(&self) -> Option<String> {
        self.damage.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    fn verified(&self) -> (usize, usize) {
        (self.verified.load(Ordering::Relaxed) as usize, self.blocks.len())
    }

    fn reserve(&self, bytes: u64) -> bool {
        let floor = self.floor;
        self.budget.fetch_update(Ordering::AcqRel, Ordering::Acquire, |b| b.checked_sub(bytes).filter(|&left| left >= floor)).is_ok()
    }

    fn release(&self, bytes: u64) {
        self.budget.fetch_add(bytes, Ordering::AcqRel);
    }
}

/// Bytes a query of the paged map at `path` needs at the least, given the
/// header: the pages of the nodes above the blocks, and one block being
/// read per thread plus one being mapped in.
pub fn query_need(info: &PagedInfo, stored: u64) -> u64 {
    let top = (1u64 << info.depth) - 1;
    top * page_size() as u64 + blocks_need(info, stored)
}

/// The blocks part of [`query_need`]: one block being read per thread plus
/// one being mapped in.
fn blocks_need(info: &PagedInfo, stored: u64) -> u64 {
    let (blocks, top) = (1u64 << info.depth, (1u64 << info.depth) - 1);
    let largest = stored.saturating_sub(top).div_ceil(blocks) * PHOTON_SIZE as u64;
    (rayon::current_num_threads() as u64 + 1) * largest
}

/// Opens the paged map at `path` in place: checks the file as
/// [`load_tpm`](super::file::load_tpm) does except the photon blocks, and
/// the nodes above the blocks against their checksum; the blocks are
/// verified on first touch. `budget`: bytes of blocks kept mapped.
pub fn open_paged(path: &Path, budget: u64) -> Result<PhotonMap, PmapError> {
    open_paged_within(path, budget, u64::MAX)
}

/// [`open_paged`] in a process limited to `limit` bytes in all.
fn open_paged_within(path: &Path, budget: u64, limit: u64) -> Result<PhotonMap, PmapError> {
    let invalid = |what: String| PmapError::Invalid { path: path.to_path_buf(), what };
    let CheckedFile { map, header, start, len, .. } = open_checked(path)?;
    if header.shard.is_some() {
        return Err(invalid("a shard's file cannot be queried; join the shards with `slowlight merge-maps`".into()));
    }
    let Some(info) = header.paged.clone() else {
        return Err(invalid("not built out of core (no `paged` header field); it loads only whole".into()));
    };
    if info.depth > 30 || (info.depth > 0 && (len as u64) < min_photons(info.depth)) {
        return Err(invalid(format!("page depth {} does not fit {len} photons", info.depth)));
    }
    let (blocks, top) = layout(len, info.depth);
    if info.block_crcs.len() != blocks.len() {
        return Err(invalid(format!("{} block checksums for {} blocks", info.block_crcs.len(), blocks.len())));
    }
    let mut h = crc32fast::Hasher::new();
    for &i in &top {
        h.update(&map[start + i * PHOTON_SIZE..start + (i + 1) * PHOTON_SIZE]);
    }
    if h.finalize() != info.top_crc {
        return Err(invalid(format!("checksum mismatch in the {} nodes above the blocks", top.len())));
    }
    let photon = |i: usize| bytemuck::pod_read_unaligned(&map[start + i * PHOTON_SIZE..start + (i + 1) * PHOTON_SIZE]);
    let top_heap: Vec<crate::base::photon::Photon> = heap_order(len, info.depth).into_iter().map(photon).collect();
    // The pages read for the nodes leave the process: blocks come in on touch.
    // SAFETY: a read-only shared file mapping; nothing reads it yet.
    let _ = unsafe { map.unchecked_advise(memmap2::UncheckedAdvice::DontNeed) };
    let map = Arc::new(map);
    let n = blocks.len();
    let pager = FilePager {
        path: path.to_path_buf(),
        map: map.clone(),
        start,
        crcs: info.block_crcs.clone(),
        state: (0..n).map(|_| AtomicU8::new(NEW)).collect(),
        resident: (0..n).map(|_| AtomicBool::new(false)).collect(),
        last_use: (0..n).map(|_| AtomicU64::new(0)).collect(),
        blocks,
        clock: AtomicU64::new(0),
        resident_bytes: AtomicU64::new(0),
        peak_bytes: AtomicU64::new(0),
        verified: AtomicU64::new(0),
        budget: AtomicU64::new(budget),
        floor: blocks_need(&info, len as u64).min(budget),
        limit,
        evicting: Mutex::new(()),
        damage: Mutex::new(None),
    };
    let paging = Paging { depth: info.depth, pager: Arc::new(pager), top: top_heap };
    let tree = PhotonTree::paged(MappedPhotons::shared(map, start, len), paging);
    Ok(PhotonMap { header, tree, checksums_ok: false })
}

/// Opens `path` for queries within `mem` bytes: whole when the file and
/// its 3D index fit, block by block when it was built out of core, and
/// otherwise an error saying what it needs.
pub fn open_within(path: &Path, mem: u64) -> anyhow::Result<PhotonMap> {
    open_share(path, mem, mem)
}

/// [`open_within`] for one of several maps sharing a process limited to
/// `limit` bytes (the passes of `-ap p0.tpm,p1.tpm,…`): this map's share
/// is `mem`.
pub fn open_share(path: &Path, mem: u64, limit: u64) -> anyhow::Result<PhotonMap> {
    use super::external::fmt_bytes;
    let CheckedFile { map, header, len, .. } = open_checked(path)?;
    let file_bytes = map.len() as u64;
    drop(map);
    let whole = file_bytes + super::kdtree::SPATIAL_INDEX_BYTES as u64 * len as u64;
    // The budget is the process's: what it already holds (the scene) and
    // a margin for a frame's buffers and the threads' stacks come first.
    let held = held_bytes();
    if whole + held <= mem {
        return Ok(super::file::load_tpm(path, false)?);
    }
    let Some(info) = &header.paged else {
        anyhow::bail!(
            "{}: this map needs {} of memory to be read whole ({len} photons of {PHOTON_SIZE} B and their {}-byte 3D index entries, and {} the process holds); --mem {} is below that: rebuild it with `mkpmap --mem` to read it block by block",
            path.display(),
            fmt_bytes(whole + held),
            super::kdtree::SPATIAL_INDEX_BYTES,
            fmt_bytes(held),
            fmt_bytes(mem)
        );
    };
    let need = query_need(info, len as u64);
    anyhow::ensure!(
        mem >= need + held,
        "{}: a query of this map needs at least {} of memory (the {} nodes above its {} blocks, a page each, and one block of up to {} per thread plus one), besides the {} the process holds (the scene, and {} for buffers); --mem {} is below that",
        path.display(),
        fmt_bytes(need + held),
        (1u64 << info.depth) - 1,
        1u64 << info.depth,
        fmt_bytes((len as u64).div_ceil(1 << info.depth) * PHOTON_SIZE as u64),
        fmt_bytes(held),
        fmt_bytes(PROCESS_MARGIN),
        fmt_bytes(mem)
    );
    let top_bytes = ((1u64 << info.depth) - 1) * page_size() as u64;
    Ok(open_paged_within(path, mem - top_bytes - held, limit)?)
}

/// Memory kept out of a paged map's budget for the process's own growth
/// while it queries (a frame's rows, the threads' stacks and scratch).
const PROCESS_MARGIN: u64 = 96 << 20;

/// What [`open_within`] keeps out of a `--mem` budget before the map: the
/// process's resident memory now (the scene) and [`PROCESS_MARGIN`].
pub fn held_bytes() -> u64 {
    process_resident_bytes().unwrap_or(0) + PROCESS_MARGIN
}

/// The process's resident memory (Linux `/proc/self/statm`), if known.
/// Read into a stack buffer: this runs at every block mapped in.
fn process_resident_bytes() -> Option<u64> {
    use std::io::Read;
    let mut buf = [0u8; 128];
    let len = std::fs::File::open("/proc/self/statm").ok()?.read(&mut buf).ok()?;
    let text = std::str::from_utf8(&buf[..len]).ok()?;
    let pages: u64 = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * page_size() as u64)
}
