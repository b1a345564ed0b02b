//! The out-of-core build (`mkpmap --mem SIZE`): a map whose photons do not
//! fit in `mem` bytes.
//!
//! 1. The photons are traced in parts (the shards of `--shard K/P`, which
//!    concatenated are the photons of one process, in the same order),
//!    each written to the output where its photons will lie.
//! 2. The top levels of the same implicit 4D tree as [`PhotonTree::build`]
//!    (split axis the widest extent of bounds handed down, split at the
//!    median) are split in place: the exact median key of a range by two
//!    passes of a 65536-bucket histogram of its keys' order-preserving
//!    bits, then Hoare's partition through a window at each end of the
//!    range (ties to the left half first, counted from both ends), one
//!    pass reading and writing each photon once.
//! 3. A range of at most `mem / 2` bytes is read, built in memory by the
//!    same code as an in-core tree (parallel), and written in place.
//! 4. One pass over the output fills in the header: the block checksums of
//!    a plain map, and the `paged` field ([`PagedInfo`]): the depth of the
//!    blocks for queries in place (about [`BLOCK_PHOTONS`] each), their
//!    checksums and that of the nodes above them, and the sampled statistics.
//!
//! The file is a whole, valid map: any reader loads it, and every kNN query
//! finds the same neighbours as in the in-core map of the same photons (the
//! tree differs in which of tied keys sit where, so sums may differ in the
//! last bits, see docs/scale.md). The bytes depend on the seed and `mem`
//! (the size of the ranges built in memory), not on the thread count: the
//! ranges are split one after the other and each build is deterministic.
//! Disk: the output only, 28 bytes per photon (checked before tracing).

use super::build::{map_header, MapSettings, PEAK_BYTES_PER_PHOTON};
use super::file::{file_prefix, photons_offset, PagedInfo, PmapError, StreamStats, TpmHeader, TPM_TRAILER};
use super::kdtree::{bounds_and_s_weight, build_range_within};
use super::paged::{layout, min_photons};
use crate::base::photon::{Photon, PHOTON_SIZE};
use crate::geometry::Intersector;
use crate::photons::emitter::Emitters;
use crate::photons::trace::{trace_photons, Shard, TraceSettings};
use crate::scene::Scene;
use anyhow::Context;
use bytemuck::Zeroable;
use std::fs::File;
use std::os::unix::fs::FileExt;
use std::path::Path;
use std::time::{Duration, Instant};

/// Photons per block of a paged map, at most (7.3 MB): small enough that a
/// query maps in little it does not need, large enough that the nodes
/// above the blocks (one page each) are few.
pub const BLOCK_PHOTONS: u64 = 1 << 18;
/// Least `--mem` of a build: the buffers of the passes and a useful range.
pub const MIN_BUILD_MEM: u64 = 64 << 20;
/// Photons per read or write of the passes (3.7 MB).
const IO_PHOTONS: usize = 1 << 17;

/// What the build did, for `mkpmap -v`.
pub struct ExternalMap {
    pub header: TpmHeader,
    pub parts: u32,
    /// Ranges split on disk, and built in memory.
    pub splits: u32,
    pub leaves: u32,
    pub trace_time: Duration,
    pub build_time: Duration,
    pub write_time: Duration,
}

/// The depth of the blocks for `n` photons: the least giving blocks of at
/// most `block` photons (e.g. [`BLOCK_PHOTONS`]), keeping every range above them longer than a bucket.
pub fn page_depth(n: u64, block: u64) -> u32 {
    let mut d = 0;
    while n.div_ceil(1 << d) > block && n >= min_photons(d + 1) {
        d += 1;
    }
    d
}

/// Whether `stored` photons need the out-of-core build under `mem` bytes.
pub fn needs_external(stored: u64, mem: u64) -> bool {
    stored.saturating_mul(PEAK_BYTES_PER_PHOTON) > mem
}

/// Photons in a file at a byte offset, by index.
#[derive(Clone, Copy)]
struct Store<'a> {
    file: &'a File,
    base: u64,
}

impl Store<'_> {
    fn read(&self, at: usize, out: &mut [Photon]) -> std::io::Result<()> {
        self.file.read_exact_at(bytemuck::cast_slice_mut(out), self.base + (at * PHOTON_SIZE) as u64)
    }
    fn write(&self, at: usize, ps: &[Photon]) -> std::io::Result<()> {
        self.file.write_all_at(bytemuck::cast_slice(ps), self.base + (at * PHOTON_SIZE) as u64)
    }
    /// Calls `f` on the photons `lo..hi` in order, a buffer at a time.
    fn scan(&self, lo: usize, hi: usize, buf: &mut Vec<Photon>, mut f: impl FnMut(&[Photon])) -> std::io::Result<()> {
        let mut at = lo;
        while at < hi {
            let n = IO_PHOTONS.min(hi - at);
            buf.resize(n, Photon::zeroed());
            self.read(at, buf)?;
            f(buf);
            at += n;
        }
        Ok(())
    }
}

/// A file's key order as unsigned integers (the order of `f32::total_cmp`).
fn ordered(k: f32) -> u32 {
    let b = k.to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | 1 << 31
    }
}

fn from_ordered(u: u32) -> f32 {
    f32::from_bits(if u >> 31 == 1 { u & !(1 << 31) } else { !u })
}

/// Bytes free to this user on the file system holding `dir`, if known.
fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let path = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut st = std::mem::MaybeUninit::<libc::statvfs>::uninit();
    // SAFETY: a NUL-terminated path and a buffer of the struct's size.
    if unsafe { libc::statvfs(path.as_ptr(), st.as_mut_ptr()) } != 0 {
        return None;
    }
    // SAFETY: statvfs succeeded, so it filled the struct.
    let st = unsafe { st.assume_init() };
    Some(st.f_bavail as u64 * st.f_frsize as u64)
}

/// Refuses a build whose map (`expected` bytes) would not fit in the
/// `free` bytes of the output's file system, before any tracing.
fn disk_room(output: &Path, expected: u64, free: Option<u64>) -> anyhow::Result<()> {
    match free {
        Some(free) if free < expected => {
            anyhow::bail!("{}: the map needs about {} on disk and {} is free there", output.display(), fmt_bytes(expected), fmt_bytes(free))
        }
        _ => Ok(()),
    }
}

/// Reserves `len` bytes for `file` so that a full disk is an error now.
fn reserve(file: &File, len: u64) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    // SAFETY: plain syscall on an open descriptor.
    if unsafe { libc::fallocate(file.as_raw_fd(), 0, 0, len as libc::off_t) } != 0 {
        let e = std::io::Error::last_os_error();
        return match e.raw_os_error() {
            Some(libc::EOPNOTSUPP | libc::ENOSYS) => file.set_len(len),
            _ => Err(e),
        };
    }
    Ok(())
}

/// Where a photon of a split range goes: the median's left (keys below it,
/// then the first `ties_left` of its ties), the median node (the next
/// tie), or its right. Ties are counted from the front by the left pointer
/// of the partition and from the back by the right, so each tie has one
/// index whichever pointer meets it.
struct Sides {
    axis: usize,
    split: u32,
    ties_left: usize,
    ties: usize,
    front: usize,
    back: usize,
    /// The split axis of each half split again on disk, and the histogram
    /// of its keys' high 16 bits, counted as the photons pass.
    children: [Option<(usize, Vec<u64>)>; 2],
}

#[derive(PartialEq)]
enum Side {
    Left,
    Node,
    Right,
}

impl Sides {
    fn of_tie(&self, k: usize) -> Side {
        match k.cmp(&self.ties_left) {
            std::cmp::Ordering::Less => Side::Left,
            std::cmp::Ordering::Equal => Side::Node,
            std::cmp::Ordering::Greater => Side::Right,
        }
    }
    fn side(&mut self, p: &Photon, from_front: bool) -> Side {
        let o = ordered(p.key(self.axis));
        let side = if o != self.split {
            if o < self.split {
                Side::Left
            } else {
                Side::Right
            }
        } else {
            let k = if from_front { self.front } else { self.ties - 1 - self.back };
            if from_front {
                self.front += 1;
            } else {
                self.back += 1;
            }
            self.of_tie(k)
        };
        let child = match side {
            Side::Left => &mut self.children[0],
            Side::Right => &mut self.children[1],
            Side::Node => return side,
        };
        if let Some((axis, counts)) = child {
            counts[(ordered(p.key(*axis)) >> 16) as usize] += 1;
        }
        side
    }
}

/// Two buffered windows on a range of the file, one at each end of
/// Hoare's partition: `[l0, l0 + left.len())` and `[r0, r0 + right.len())`,
/// disjoint. A window is written back when its pointer leaves it.
struct Windows {
    /// Photons per window ([`IO_PHOTONS`]; tests use a few).
    cap: usize,
    l0: usize,
    left: Vec<Photon>,
    r0: usize,
    right: Vec<Photon>,
}

impl Windows {
    fn get(&mut self, at: usize) -> Option<&mut Photon> {
        if at >= self.l0 && at < self.l0 + self.left.len() {
            Some(&mut self.left[at - self.l0])
        } else if at >= self.r0 && at < self.r0 + self.right.len() {
            Some(&mut self.right[at - self.r0])
        } else {
            None
        }
    }
    /// The photon at `at` for the left pointer: past both windows, the
    /// left one is written back and the next one read (up to the right one).
    fn front(&mut self, store: Store, at: usize) -> std::io::Result<Photon> {
        if self.get(at).is_none() {
            store.write(self.l0, &self.left)?;
            let end = (at + self.cap).min(self.r0);
            self.left.resize(end - at, Photon::zeroed());
            self.l0 = at;
            store.read(at, &mut self.left)?;
        }
        Ok(*self.get(at).unwrap())
    }
    /// The photon at `at` for the right pointer, reading the window that
    /// ends at `at + 1` (down to the left one) when it is in neither.
    fn back(&mut self, store: Store, at: usize) -> std::io::Result<Photon> {
        if self.get(at).is_none() {
            store.write(self.r0, &self.right)?;
            let start = (at + 1).saturating_sub(self.cap).max(self.l0 + self.left.len());
            self.right.resize(at + 1 - start, Photon::zeroed());
            self.r0 = start;
            store.read(start, &mut self.right)?;
        }
        Ok(*self.get(at).unwrap())
    }
    fn flush(&mut self, store: Store) -> std::io::Result<()> {
        store.write(self.l0, &self.left)?;
        store.write(self.r0, &self.right)?;
        self.left.clear();
        self.right.clear();
        Ok(())
    }
}

struct Splitter<'a> {
    out: Store<'a>,
    s_weight: f32,
    /// Longest range built in memory.
    leaf: usize,
    buf: Vec<Photon>,
    windows: Windows,
    splits: u32,
    leaves: u32,
}

impl Splitter<'_> {
    /// The split axis of a range with key bounds `blo..bhi`, as
    /// `build_range` chooses it.
    fn axis(&self, blo: [f32; 4], bhi: [f32; 4]) -> usize {
        let extent = |a: usize| if a == 3 { (bhi[3] - blo[3]) * self.s_weight } else { bhi[a] - blo[a] };
        (1..4).fold(0, |best, a| if extent(a) > extent(best) { a } else { best })
    }

    /// Puts the photons of range `lo..hi`, unordered in the file, into
    /// tree order in place. `high` is the histogram of the high 16 bits of
    /// their keys on the range's split axis, when counted already (as the
    /// photons were traced, or passed through the parent's partition).
    fn range(&mut self, lo: usize, hi: usize, blo: [f32; 4], bhi: [f32; 4], high: Option<Vec<u64>>) -> std::io::Result<()> {
        let store = self.out;
        if hi - lo <= self.leaf {
            let mut p = vec![Photon::zeroed(); hi - lo];
            store.read(lo, &mut p)?;
            build_range_within(&mut p, self.s_weight, blo, bhi);
            store.write(lo, &p)?;
            self.leaves += 1;
            return Ok(());
        }
        self.splits += 1;
        let axis = self.axis(blo, bhi);
        let mid = (hi - lo) / 2;
        let mut buf = std::mem::take(&mut self.buf);
        // The key of rank `mid`: its high 16 bits, then its low 16.
        let mut counts = match high {
            Some(c) => c,
            None => {
                let mut c = vec![0u64; 1 << 16];
                store.scan(lo, hi, &mut buf, |ps| ps.iter().for_each(|p| c[(ordered(p.key(axis)) >> 16) as usize] += 1))?;
                c
            }
        };
        if counts.iter().sum::<u64>() != (hi - lo) as u64 {
            return Err(std::io::Error::other("external split: the histogram does not count the range"));
        }
        let (high, below_high) = rank_bucket(&counts, mid as u64);
        counts.fill(0);
        store.scan(lo, hi, &mut buf, |ps| {
            for p in ps {
                let o = ordered(p.key(axis));
                if o >> 16 == high {
                    counts[(o & 0xffff) as usize] += 1;
                }
            }
        })?;
        self.buf = buf;
        let (low, below_low) = rank_bucket(&counts, mid as u64 - below_high);
        let below = (below_high + below_low) as usize;
        let split_o = high << 16 | low;
        let split = from_ordered(split_o);
        let (mut left_hi, mut right_lo) = (bhi, blo);
        left_hi[axis] = split;
        right_lo[axis] = split;
        // Halves split again on disk get their first histogram from this pass.
        let child = |len: usize, axis: usize| (len > self.leaf).then(|| (axis, vec![0u64; 1 << 16]));
        let children = [child(mid, self.axis(blo, left_hi)), child(hi - lo - mid - 1, self.axis(right_lo, bhi))];
        let mut sides = Sides { axis, split: split_o, ties_left: mid - below, ties: counts[low as usize] as usize, front: 0, back: 0, children };
        let node_at = self.partition(lo, hi, &mut sides)?;
        // The node to the middle, the photon there to where the node was.
        let (mut node, mut there) = ([Photon::zeroed()], [Photon::zeroed()]);
        store.read(node_at, &mut node)?;
        store.read(lo + mid, &mut there)?;
        store.write(node_at, &there)?;
        node[0].set_axis(axis);
        store.write(lo + mid, &node)?;
        let [left, right] = sides.children;
        self.range(lo, lo + mid, blo, left_hi, left.map(|c| c.1))?;
        self.range(lo + mid + 1, hi, right_lo, bhi, right.map(|c| c.1))
    }

    /// Hoare's partition of `lo..hi` in place, the left side and the node
    /// before the right side, one pass reading and writing each photon once.
    /// Returns where the node is.
    fn partition(&mut self, lo: usize, hi: usize, sides: &mut Sides) -> std::io::Result<usize> {
        let store = self.out;
        let w = &mut self.windows;
        (w.l0, w.r0) = (lo, hi);
        w.left.clear();
        w.right.clear();
        let (mut a, mut b) = (lo, hi);
        let mut node_at = None;
        // Whether the photon at `a` was met and belongs right.
        let mut stopped = false;
        loop {
            if !stopped {
                if a == b {
                    break;
                }
                match sides.side(&w.front(store, a)?, true) {
                    Side::Right => stopped = true,
                    side => {
                        if side == Side::Node {
                            node_at = Some(a);
                        }
                        a += 1;
                        continue;
                    }
                }
            }
            if b - 1 == a {
                break;
            }
            let side = sides.side(&w.back(store, b - 1)?, false);
            if side == Side::Right {
                b -= 1;
                continue;
            }
            if side == Side::Node {
                node_at = Some(a);
            }
            let (pa, pb) = (*w.get(a).unwrap(), *w.get(b - 1).unwrap());
            *w.get(a).unwrap() = pb;
            *w.get(b - 1).unwrap() = pa;
            (a, b, stopped) = (a + 1, b - 1, false);
        }
        w.flush(store)?;
        let left = (hi - lo) / 2 + 1;
        match node_at {
            Some(at) if a == lo + left => Ok(at),
            _ => Err(std::io::Error::other("external split: the median photon was not found")),
        }
    }
}

/// The bucket holding rank `rank` (0-based) and the count below it.
fn rank_bucket(counts: &[u64], rank: u64) -> (u32, u64) {
    let mut below = 0;
    for (b, &c) in counts.iter().enumerate() {
        if below + c > rank {
            return (b as u32, below);
        }
        below += c;
    }
    (counts.len() as u32 - 1, below)
}

/// Traces the photons of `settings` in parts within `mem` bytes and writes
/// their paged map to `output` (atomically; refuses an existing file
/// unless `overwrite`).
pub fn build_external(scene: &Scene, accel: &dyn Intersector, settings: &MapSettings, mem: u64, output: &Path, overwrite: bool) -> anyhow::Result<ExternalMap> {
    let leaf = ((mem / 2) as usize / PHOTON_SIZE).max(1);
    build_external_with(scene, accel, settings, mem, Limits { leaf, block: BLOCK_PHOTONS }, output, overwrite)
}

/// Sizes of the build in photons: ranges of at most `leaf` are built in
/// memory, blocks for queries in place hold at most `block`.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub leaf: usize,
    pub block: u64,
}

/// [`build_external`] with explicit [`Limits`] (tests split small maps
/// on disk into many blocks with it).
pub fn build_external_with(scene: &Scene, accel: &dyn Intersector, settings: &MapSettings, mem: u64, limits: Limits, output: &Path, overwrite: bool) -> anyhow::Result<ExternalMap> {
    let Limits { leaf, block } = limits;
    anyhow::ensure!(leaf > 16, "ranges built in memory must be longer than a bucket of the tree");
    anyhow::ensure!(settings.c.is_finite() && settings.c > 0.0, "the speed of light must be a positive number of scene units per second, got {}", settings.c);
    anyhow::ensure!(settings.trace.shard.is_none(), "--mem builds a whole map; trace shards (--shard) in memory and join them with merge-maps");
    anyhow::ensure!(
        mem >= MIN_BUILD_MEM,
        "--mem {}: the out-of-core build needs at least {} MiB (buffers of its passes and the ranges it builds in memory)",
        fmt_bytes(mem),
        MIN_BUILD_MEM >> 20
    );
    if !overwrite && output.exists() {
        return Err(PmapError::Exists { path: output.to_path_buf() }.into());
    }
    let meters_per_unit = crate::base::units::C_METRES_PER_SECOND / settings.c;
    let emitters = Emitters::with_ports(scene, meters_per_unit, &settings.ports)?;
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let ctx = |what: &str| format!("{}: {what}", output.display());

    // The header's room, reserved for up to twice the photons asked (the
    // stored count is the asked one within a fraction of a percent).
    let target = settings.trace.target_stored;
    anyhow::ensure!(target <= u32::MAX as u64, "{target} photons: a map holds at most 2^32 − 1 (split them into passes, --pass)");
    let n_bound = target.saturating_mul(2).saturating_add(1 << 20).min(u32::MAX as u64);
    let (blocks_bound, _) = layout(n_bound as usize, page_depth(n_bound, block.max(1)));
    let mut probe = map_header(scene, &emitters, settings, u64::MAX, n_bound, [0.0; 3]);
    probe.paged = Some(PagedInfo {
        depth: u32::MAX,
        top_crc: u32::MAX,
        block_crcs: vec![u32::MAX; blocks_bound.len()],
        s_spread: -1.234_567_9e-30,
        mean_s: -1.234_567_890_123_456_7e-300,
    });
    let mut probe = StreamStats::new(&probe).finish_with_crcs().0;
    probe.stored_flux = [-1.234_567_890_123_456_7e-300; 3];
    probe.bbox_min = [-1.234_567_9e-30; 3];
    probe.bbox_max = [-1.234_567_9e-30; 3];
    (probe.s_min, probe.s_max) = (-1.234_567_9e-30, -1.234_567_9e-30);
    let json_len = serde_json::to_vec_pretty(&probe)?.len() + 256;
    let data_off = photons_offset(json_len) as u64;
    let crc_bytes = |n: u64| 4 * n.div_ceil(probe.block_size as u64) + TPM_TRAILER.len() as u64;
    let expected = data_off + target * PHOTON_SIZE as u64 + crc_bytes(target);
    disk_room(output, expected, free_bytes(dir))?;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".slowlight-").suffix(".tpm.tmp");
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir).with_context(|| ctx("cannot create the output"))?;
    let out = Store { file: tmp.as_file(), base: data_off };

    // 1. Trace in parts, written to the output in emission order; the key
    // bounds as the in-core build takes them.
    let t0 = Instant::now();
    let part = (mem / 2 / PEAK_BYTES_PER_PHOTON).max(1);
    let parts = target.div_ceil(part).clamp(1, u32::MAX as u64) as u32;
    let (mut n, mut emitted, mut traced_flux) = (0usize, 0u64, [0f64; 3]);
    let (mut lo, mut hi) = ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]);
    // The top split's first histogram, on each axis it may take.
    let mut high: Vec<Vec<u64>> = vec![vec![0u64; 1 << 16]; 4];
    for k in 0..parts {
        let trace = TraceSettings { shard: Some(Shard { index: k, of: parts }), ..settings.trace.clone() };
        let t = trace_photons(scene, accel, &emitters, &trace)?;
        for p in &t.photons {
            for a in 0..4 {
                lo[a] = lo[a].min(p.key(a));
                hi[a] = hi[a].max(p.key(a));
                high[a][(ordered(p.key(a)) >> 16) as usize] += 1;
            }
        }
        let end = n + t.photons.len();
        anyhow::ensure!(end as u64 <= u32::MAX as u64, "{end} photons: a map holds at most 2^32 − 1");
        anyhow::ensure!(
            end as u64 <= n_bound,
            "{}: {end} photons stored of {target} asked, more than the header was sized for",
            output.display()
        );
        let len = data_off + (end * PHOTON_SIZE) as u64;
        reserve(tmp.as_file(), len).with_context(|| ctx(&format!("reserving {} for the map", fmt_bytes(len))))?;
        out.write(n, &t.photons).with_context(|| ctx("writing the traced photons"))?;
        n = end;
        emitted = t.emitted;
        traced_flux = std::array::from_fn(|c| traced_flux[c] + t.stored_flux[c]);
    }
    let trace_time = t0.elapsed();

    // 2–3. The tree, in place.
    let t1 = Instant::now();
    let depth = page_depth(n as u64, block.max(1));
    let (blocks, top) = layout(n, depth);
    let header = map_header(scene, &emitters, settings, emitted, n as u64, traced_flux);
    let total = data_off + (n * PHOTON_SIZE) as u64 + crc_bytes(n as u64);
    reserve(tmp.as_file(), total).with_context(|| ctx(&format!("reserving {} for the map", fmt_bytes(total))))?;
    let windows = Windows { cap: IO_PHOTONS, l0: 0, left: Vec::with_capacity(IO_PHOTONS), r0: 0, right: Vec::with_capacity(IO_PHOTONS) };
    let mut sp = Splitter { out, s_weight: bounds_and_s_weight(lo, hi), leaf, buf: Vec::new(), windows, splits: 0, leaves: 0 };
    if n > 0 {
        let axis = sp.axis(lo, hi);
        sp.range(0, n, lo, hi, Some(high.swap_remove(axis))).with_context(|| ctx("building the tree out of core"))?;
    }
    let (splits, leaves) = (sp.splits, sp.leaves);
    drop(sp);
    let build_time = t1.elapsed();

    // 4. Checksums and statistics in one pass, then the header.
    let t2 = Instant::now();
    let mut stats = StreamStats::new(&header);
    let chunk = stats.block_size() * 16;
    let (stride_spread, stride_mean) = ((n / 20_000).max(1), (n / 100_000).max(1));
    let (mut s_sample, mut num, mut den) = (Vec::new(), 0f64, 0f64);
    let mut crcs = Vec::with_capacity(blocks.len());
    let (mut block_hash, mut top_hash) = (crc32fast::Hasher::new(), crc32fast::Hasher::new());
    let (mut seg, mut buf) = (0usize, vec![Photon::zeroed(); chunk]);
    for c0 in (0..n).step_by(chunk) {
        let c1 = (c0 + chunk).min(n);
        let ps = &mut buf[..c1 - c0];
        out.read(c0, ps).with_context(|| ctx("reading back the tree"))?;
        stats.add(ps);
        for (j, p) in ps.iter().enumerate() {
            let i = c0 + j;
            if i % stride_spread == 0 {
                s_sample.push(p.s());
            }
            if i % stride_mean == 0 {
                let f = p.flux();
                let w = (f[0] + f[1] + f[2]) as f64;
                num += w * p.s() as f64;
                den += w;
            }
        }
        // Blocks and the nodes between them alternate: block, node, block …
        let mut at = c0;
        while at < c1 {
            if seg % 2 == 0 {
                let (_, bhi) = blocks[seg / 2];
                let end = bhi.min(c1);
                block_hash.update(bytemuck::cast_slice(&ps[at - c0..end - c0]));
                at = end;
                if at == bhi {
                    crcs.push(std::mem::take(&mut block_hash).finalize());
                    seg += 1;
                }
            } else {
                debug_assert_eq!(top[seg / 2], at);
                top_hash.update(bytemuck::bytes_of(&ps[at - c0]));
                at += 1;
                seg += 1;
            }
        }
    }
    let (mut header, table) = stats.finish_with_crcs();
    header.paged = Some(PagedInfo {
        depth,
        top_crc: top_hash.finalize(),
        block_crcs: crcs,
        s_spread: crate::map::estimate::s_spread_of(s_sample),
        mean_s: if den > 0.0 { num / den } else { 0.0 },
    });
    let json = serde_json::to_vec_pretty(&header)?;
    anyhow::ensure!(json.len() <= json_len, "internal: the header outgrew its reserved {json_len} bytes");
    if serde_json::from_slice::<TpmHeader>(&json).is_err() {
        anyhow::bail!("{}: header contains a non-finite number (NaN or infinity)", output.display());
    }
    let head = file_prefix(&json, json_len);
    tmp.as_file().write_all_at(&head, 0).with_context(|| ctx("writing the header"))?;
    let mut tail: Vec<u8> = table.iter().flat_map(|c| c.to_le_bytes()).collect();
    tail.extend_from_slice(TPM_TRAILER);
    tmp.as_file().write_all_at(&tail, data_off + (n * PHOTON_SIZE) as u64).with_context(|| ctx("writing the checksums"))?;
    let persisted = if overwrite { tmp.persist(output) } else { tmp.persist_noclobber(output) };
    persisted.map_err(|e| match e.error.kind() {
        std::io::ErrorKind::AlreadyExists => anyhow::Error::from(PmapError::Exists { path: output.to_path_buf() }),
        _ => anyhow::Error::from(PmapError::Io { path: output.to_path_buf(), source: e.error }),
    })?;
    Ok(ExternalMap { header, parts, splits, leaves, trace_time, build_time, write_time: t2.elapsed() })
}

/// `bytes` as `64 KiB`, `512 MiB` or `8.0 GiB` (rounded up).
pub fn fmt_bytes(bytes: u64) -> String {
    if bytes >= 1 << 30 {
        format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
    } else if bytes < 1 << 20 {
        format!("{} KiB", bytes.div_ceil(1 << 10))
    } else {
        format!("{} MiB", bytes.div_ceil(1 << 20))
    }
}

/// Parses a memory size: a number with an optional binary suffix k, M, G
/// or T (`8G` = 8 GiB, `512M`), or plain bytes.
pub fn parse_mem(s: &str) -> Result<u64, String> {
    let bad = || format!("a memory size is a number with k, M, G or T (e.g. 8G, 512M), found '{s}'");
    let t = s.trim();
    let (num, shift) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let shift = match c.to_ascii_uppercase() {
                'K' => 10,
                'M' => 20,
                'G' => 30,
                'T' => 40,
                _ => return Err(bad()),
            };
            (&t[..i], shift)
        }
        _ => (t, 0),
    };
    let v: f64 = num.parse().map_err(|_| bad())?;
    let bytes = v * (1u64 << shift) as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(bad());
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_bits_sort_as_total_cmp_and_invert() {
        let keys = [f32::NEG_INFINITY, -3.5e30, -1.0, -1e-40, -0.0, 0.0, 1e-40, 0.5, 1.0, 2.0, 7e37, f32::INFINITY];
        for a in keys {
            assert_eq!(from_ordered(ordered(a)).to_bits(), a.to_bits());
            for b in keys {
                assert_eq!(ordered(a).cmp(&ordered(b)), a.total_cmp(&b), "{a} vs {b}");
            }
        }
    }

    /// The splits in place through windows of a few photons, on keys with
    /// many ties: the file ends in a valid kd-tree order of the same photons.
    #[test]
    fn splits_in_place_give_a_tree_of_the_same_photons() {
        use crate::map::kdtree::PhotonTree;
        let mut seed = 7u64;
        let mut next = move |m: u64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) % m
        };
        for (n, cap, levels, leaf) in [(5000, 7, 3, 40), (4099, 1, 1000, 17), (2000, 64, 2, 100), (777, 3, 1, 20)] {
            let photons: Vec<Photon> = (0..n)
                .map(|i| {
                    let k = [next(levels), next(levels), next(levels), next(levels)].map(|v| v as f32);
                    Photon::new(glam::Vec3::new(k[0], k[1], k[2]), k[3], [1.0; 3], glam::Vec3::Z, i as u16, 0)
                })
                .collect();
            let file = tempfile::tempfile().unwrap();
            let store = Store { file: &file, base: 40 };
            store.write(0, &photons).unwrap();
            let (mut lo, mut hi) = ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]);
            for p in &photons {
                for a in 0..4 {
                    lo[a] = lo[a].min(p.key(a));
                    hi[a] = hi[a].max(p.key(a));
                }
            }
            let windows = Windows { cap, l0: 0, left: Vec::new(), r0: 0, right: Vec::new() };
            let mut sp = Splitter { out: store, s_weight: bounds_and_s_weight(lo, hi), leaf, buf: Vec::new(), windows, splits: 0, leaves: 0 };
            sp.range(0, n, lo, hi, None).unwrap();
            assert!(sp.splits >= 3, "n {n}: {} splits", sp.splits);
            let mut back = vec![Photon::zeroed(); n];
            store.read(0, &mut back).unwrap();
            let mut ids: Vec<u16> = back.iter().map(|p| p.source()).collect();
            ids.sort_unstable();
            assert!(ids.iter().enumerate().all(|(i, &id)| id as usize == i), "n {n} cap {cap}: photons lost or repeated");
            assert_eq!(PhotonTree::from_tree_order(back).check_order(), Ok(()), "n {n} cap {cap} levels {levels}");
        }
    }

    #[test]
    fn a_map_larger_than_the_free_disk_is_refused_before_tracing() {
        let out = Path::new("/maps/big.tpm");
        let e = disk_room(out, 56 << 30, Some(40 << 30)).unwrap_err().to_string();
        assert_eq!(e, "/maps/big.tpm: the map needs about 56.0 GiB on disk and 40.0 GiB is free there");
        assert!(disk_room(out, 56 << 30, Some(57 << 30)).is_ok() && disk_room(out, 56 << 30, None).is_ok());
    }

    #[test]
    fn rank_bucket_finds_the_bucket_of_a_rank() {
        let counts = [0, 3, 0, 2, 5];
        let want = [(1, 0), (1, 0), (1, 0), (3, 3), (3, 3), (4, 5), (4, 5), (4, 5), (4, 5), (4, 5)];
        for (rank, w) in want.iter().enumerate() {
            assert_eq!(rank_bucket(&counts, rank as u64), *w, "rank {rank}");
        }
    }

    #[test]
    fn memory_sizes() {
        assert_eq!(parse_mem("8G"), Ok(8 << 30));
        assert_eq!(parse_mem("512M"), Ok(512 << 20));
        assert_eq!(parse_mem("64k"), Ok(64 << 10));
        assert_eq!(parse_mem("1.5g"), Ok(3 << 29));
        assert_eq!(parse_mem("4096"), Ok(4096));
        for bad in ["", "G", "8X", "-1G", "0", "lots"] {
            assert!(parse_mem(bad).unwrap_err().contains("memory size"), "{bad}");
        }
        assert_eq!((fmt_bytes(64 << 10), fmt_bytes(13 << 20), fmt_bytes(8 << 30)), ("64 KiB".into(), "13 MiB".into(), "8.0 GiB".into()));
    }

    #[test]
    fn blocks_and_nodes_tile_the_tree() {
        for n in [0usize, 1, 40, 1000, 12345] {
            for depth in 0..4 {
                if depth > 0 && (n as u64) < min_photons(depth) {
                    continue;
                }
                let (blocks, top) = layout(n, depth);
                assert_eq!((blocks.len(), top.len()), (1 << depth, (1 << depth) - 1));
                // Block, node, block, … covering 0..n in order.
                let mut next = 0;
                for (b, &(lo, hi)) in blocks.iter().enumerate() {
                    assert!(lo == next && hi - lo > 16 || depth == 0, "n {n} depth {depth}");
                    next = hi;
                    if b < top.len() {
                        assert_eq!(top[b], next);
                        next += 1;
                    }
                }
                assert_eq!(next, n);
            }
        }
        assert_eq!((page_depth(100, 1 << 18), page_depth(300_000, 20_000), page_depth(2_000_000_000, BLOCK_PHOTONS)), (0, 4, 13));
    }
}
