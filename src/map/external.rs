//! The out-of-core build (`mkpmap --mem SIZE`): a map whose photons do not
//! fit in `mem` bytes.
//!
//! 1. The photons are traced in parts (the shards of `--shard K/P`, which
//!    concatenated are the photons of one process, in the same order),
//!    each appended to a spill file beside the output.
//! 2. The top levels of the same implicit 4D tree as [`PhotonTree::build`]
//!    (split axis the widest extent of bounds handed down, split at the
//!    median) are split on disk: the exact median key of a range by two
//!    passes of a 65536-bucket histogram of its keys' order-preserving
//!    bits, then one pass writing the photons below and above it to their
//!    halves (ties in stream order). Halves ping-pong between the spill
//!    file and the output.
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
//! Disk: the spill file and the output, 2 × 28 bytes per photon.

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

struct Splitter<'a> {
    out: Store<'a>,
    s_weight: f32,
    /// Longest range built in memory.
    leaf: usize,
    buf: Vec<Photon>,
    splits: u32,
    leaves: u32,
}

impl Splitter<'_> {
    /// Puts the photons of range `lo..hi`, held unordered in `from` at the
    /// same indices, into tree order in the output; `other` is the second
    /// file of the ping-pong (the output is one of the two).
    fn range(&mut self, from: Store, other: Store, lo: usize, hi: usize, blo: [f32; 4], bhi: [f32; 4]) -> std::io::Result<()> {
        if hi - lo <= self.leaf {
            let mut p = vec![Photon::zeroed(); hi - lo];
            from.read(lo, &mut p)?;
            build_range_within(&mut p, self.s_weight, blo, bhi);
            self.out.write(lo, &p)?;
            self.leaves += 1;
            return Ok(());
        }
        self.splits += 1;
        // The axis as `build_range` chooses it.
        let extent = |a: usize| if a == 3 { (bhi[3] - blo[3]) * self.s_weight } else { bhi[a] - blo[a] };
        let axis = (1..4).fold(0, |best, a| if extent(a) > extent(best) { a } else { best });
        let mid = (hi - lo) / 2;
        let mut buf = std::mem::take(&mut self.buf);
        // The key of rank `mid`: its high 16 bits, then its low 16.
        let mut counts = vec![0u64; 1 << 16];
        from.scan(lo, hi, &mut buf, |ps| ps.iter().for_each(|p| counts[(ordered(p.key(axis)) >> 16) as usize] += 1))?;
        let (high, below_high) = rank_bucket(&counts, mid as u64);
        counts.fill(0);
        from.scan(lo, hi, &mut buf, |ps| {
            for p in ps {
                let o = ordered(p.key(axis));
                if o >> 16 == high {
                    counts[(o & 0xffff) as usize] += 1;
                }
            }
        })?;
        let (low, below_low) = rank_bucket(&counts, mid as u64 - below_high);
        let split_o = high << 16 | low;
        let below = (below_high + below_low) as usize;
        // Partition: `below` keys less than the split, then ties in stream
        // order to fill the left half, one tie the node, the rest right.
        let mut ties_left = mid - below;
        let mut node: Option<Photon> = None;
        let (mut left, mut right) = (Vec::with_capacity(IO_PHOTONS), Vec::with_capacity(IO_PHOTONS));
        let (mut at_left, mut at_right) = (lo, lo + mid + 1);
        let mut result = Ok(());
        from.scan(lo, hi, &mut buf, |ps| {
            for p in ps {
                let o = ordered(p.key(axis));
                let goes_left = o < split_o || (o == split_o && ties_left > 0);
                if o == split_o && ties_left > 0 {
                    ties_left -= 1;
                } else if o == split_o && node.is_none() {
                    node = Some(*p);
                    continue;
                }
                let (side, at) = if goes_left { (&mut left, &mut at_left) } else { (&mut right, &mut at_right) };
                side.push(*p);
                if side.len() == IO_PHOTONS {
                    if result.is_ok() {
                        result = other.write(*at, side);
                    }
                    *at += side.len();
                    side.clear();
                }
            }
        })?;
        result?;
        other.write(at_left, &left)?;
        other.write(at_right, &right)?;
        debug_assert!(at_left + left.len() == lo + mid && at_right + right.len() == hi);
        self.buf = buf;
        let Some(mut node) = node else {
            return Err(std::io::Error::other("external split: the median photon was not found"));
        };
        node.set_axis(axis);
        self.out.write(lo + mid, &[node])?;
        let split = from_ordered(split_o);
        let (mut left_hi, mut right_lo) = (bhi, blo);
        left_hi[axis] = split;
        right_lo[axis] = split;
        self.range(other, from, lo, lo + mid, blo, left_hi)?;
        self.range(other, from, lo + mid + 1, hi, right_lo, bhi)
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

    // 1. Trace in parts, spilled in emission order; the key bounds as the
    // in-core build takes them.
    let t0 = Instant::now();
    let part = (mem / 2 / PEAK_BYTES_PER_PHOTON).max(1);
    let parts = settings.trace.target_stored.div_ceil(part).clamp(1, u32::MAX as u64) as u32;
    let spill = tempfile::Builder::new().prefix(".slowlight-spill-").tempfile_in(dir).with_context(|| ctx("cannot create the spill file"))?;
    let spill_store = Store { file: spill.as_file(), base: 0 };
    let (mut n, mut emitted, mut traced_flux) = (0usize, 0u64, [0f64; 3]);
    let (mut lo, mut hi) = ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]);
    for k in 0..parts {
        let trace = TraceSettings { shard: Some(Shard { index: k, of: parts }), ..settings.trace.clone() };
        let t = trace_photons(scene, accel, &emitters, &trace)?;
        for p in &t.photons {
            for a in 0..4 {
                lo[a] = lo[a].min(p.key(a));
                hi[a] = hi[a].max(p.key(a));
            }
        }
        spill_store.write(n, &t.photons).with_context(|| ctx("writing the spill file"))?;
        n += t.photons.len();
        emitted = t.emitted;
        traced_flux = std::array::from_fn(|c| traced_flux[c] + t.stored_flux[c]);
    }
    anyhow::ensure!(n as u64 <= u32::MAX as u64, "{n} photons: a map holds at most 2^32 − 1");
    let trace_time = t0.elapsed();

    // 2–3. The tree, in a file sized for the header reserved below.
    let t1 = Instant::now();
    let depth = page_depth(n as u64, block.max(1));
    let (blocks, top) = layout(n, depth);
    let mut header = map_header(scene, &emitters, settings, emitted, n as u64, traced_flux);
    header.paged = Some(PagedInfo {
        depth,
        top_crc: u32::MAX,
        block_crcs: vec![u32::MAX; blocks.len()],
        s_spread: -1.234_567_9e-30,
        mean_s: -1.234_567_890_123_456_7e-300,
    });
    let placeholder = |h: &mut TpmHeader| {
        h.stored_flux = [-1.234_567_890_123_456_7e-300; 3];
        h.bbox_min = [-1.234_567_9e-30; 3];
        h.bbox_max = [-1.234_567_9e-30; 3];
        (h.s_min, h.s_max) = (-1.234_567_9e-30, -1.234_567_9e-30);
    };
    let mut probe = StreamStats::new(&header).finish_with_crcs().0;
    placeholder(&mut probe);
    let json_len = serde_json::to_vec_pretty(&probe)?.len() + 256;
    let data_off = photons_offset(json_len);
    let n_crc = n.div_ceil(probe.block_size as usize);
    let total = data_off as u64 + (n * PHOTON_SIZE) as u64 + 4 * n_crc as u64 + TPM_TRAILER.len() as u64;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".slowlight-").suffix(".tpm.tmp");
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir).with_context(|| ctx("cannot create the output"))?;
    reserve(tmp.as_file(), total).with_context(|| ctx(&format!("reserving {} for the map", fmt_bytes(total))))?;
    let out = Store { file: tmp.as_file(), base: data_off as u64 };
    let mut sp = Splitter { out, s_weight: bounds_and_s_weight(lo, hi), leaf, buf: Vec::new(), splits: 0, leaves: 0 };
    if n > 0 {
        sp.range(spill_store, out, 0, n, lo, hi).with_context(|| ctx("building the tree out of core"))?;
    }
    drop(spill);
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
    tmp.as_file().write_all_at(&tail, (data_off + n * PHOTON_SIZE) as u64).with_context(|| ctx("writing the checksums"))?;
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
