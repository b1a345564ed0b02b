//! A 4D kd-tree over photons keyed on [x, y, z, s], all in scene units.
//!
//! The tree is the photon array itself, in an implicit balanced layout with
//! no pointers: the node of a subrange `lo..hi` is the photon at
//! `mid = lo + (hi - lo) / 2`, its children are `lo..mid` and `mid+1..hi`, and
//! its split axis lives in the photon's flag bits. Keys in the left subrange
//! are `<=` the node's key on that axis, keys in the right subrange `>=`.
//! Subranges of at most 16 photons are unordered buckets (queries scan them
//! linearly anyway); older files ordered down to single photons read too.
//! Because nothing but the order is stored, a `.tpm` file mapped into memory
//! is a ready tree ([`PhotonTree<S>`] is generic over its storage).
//!
//! Build: O(n log n), parallel (`rayon::join` on the two subranges), median by
//! a sampled-band selection over block partitions (`select_median`), split
//! axis = widest extent of the subrange's bounds (handed down from the
//! parent, not rescanned) with s scaled by `s_weight`
//! ([`PhotonTree::build_with_s_weight`]).
//! The result depends only on the input order, not on the thread count.
//!
//! The s weight of the build only changes speed. s splits cannot cull a
//! spatial-only query, and spatial splits cannot cull on a path-length
//! window, so no single weight suits every query. Measured on 1 M uniform
//! photons in a 10×10×3 room with s ∈ [0, 40], k = 50: with the default
//! (s range normalised to the widest spatial range, here 0.25) 4D queries
//! cost ~1.1–1.4× and spatial-only ~0.5× what they cost on a raw-s tree
//! (weight 1), windows 0.5–1×; a purely spatial tree (weight 0) is another
//! ~3× faster for spatial-only queries but ~5× slower for 4D and narrow
//! windows.
//!
//! Spatial-only queries (`s_weight` = 0, as the steady and binned
//! estimators make) go instead to a [`SpatialIndex`]: balanced 3D kd-trees
//! over the direct and the other photons, each built on first use, 16 bytes
//! per indexed photon (its position and index). A 512² steady frame from a
//! 1 M-photon Cornell box map, direct light by shadow rays, took 1.28 s of
//! CPU with one 4-byte index over all photons, 0.88 s indexing the indirect
//! photons apart, 0.75 s with positions in the index, and 0.61 s once a
//! query near the previous one collects the photons inside the previous
//! N-th radius (plus the distance moved) and selects instead of keeping a
//! heap (A/B, same machine). Maps above 2^30 photons fall back to the 4D tree.
//!
//! Queries take a [`Metric`] (`dist² = |x_p − x|² + (s_weight·(s_p − s))²`),
//! a per-photon `accept` filter and caller-owned scratch, traverse with a
//! fixed-size stack (scanning subtrees of at most 16 photons linearly, which
//! is ~30 % faster than descending to single photons) and never allocate.

use crate::base::photon::Photon;
use glam::Vec3;
use std::sync::OnceLock;

/// Distance used by the queries: `|x_p − x|² + (s_weight·(s_p − s))²`.
/// `s_weight = 1` is the isotropic 4D metric; `s_weight = 0` is purely
/// spatial (s is ignored entirely, so s splits cannot cull).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metric {
    pub s_weight: f32,
}

impl Metric {
    pub const SPATIAL: Metric = Metric { s_weight: 0.0 };
    pub const ISOTROPIC: Metric = Metric { s_weight: 1.0 };
}

/// Bounded max-heap of the best `(dist², index)` pairs found so far (after
/// a hinted spatial query, just the k best with the farthest first); reuse
/// one per thread so queries do not allocate once it has grown.
///
/// It also remembers, per part of the spatial index, where the last full
/// spatial query was and how far its N-th photon lay: a query near it
/// first searches only within that radius plus the distance moved (which
/// by the triangle inequality holds the last query's N photons), and
/// searches again without the bound only if that finds fewer. The result
/// is the same set either way; callers that need results independent of
/// thread scheduling call [`forget`](Self::forget) where work is split
/// (rows of an image).
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    heap: Vec<(f32, u32)>,
    k: usize,
    hints: [Option<Hint>; 2],
    /// Scratch of the binned estimates (their spread photons' running sums).
    pub(crate) spread: Vec<[f32; 3]>,
}

/// A previous spatial query: its point, N-th distance and settings.
#[derive(Clone, Copy, Debug)]
struct Hint {
    x: Vec3,
    r: f32,
    k: usize,
    bounces: (u8, u8),
}

impl Neighbours {
    pub fn with_capacity(k: usize) -> Self {
        Neighbours {
            heap: Vec::with_capacity(k),
            k,
            hints: [None; 2],
            spread: Vec::new(),
        }
    }

    /// Drops the remembered queries, so the next ones do not depend on
    /// what this scratch was used for before.
    pub fn forget(&mut self) {
        self.hints = [None; 2];
    }

    pub fn len(&self) -> usize {
        self.heap.len()
    }

    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Largest dist² among the neighbours found (0 if none).
    pub fn max_dist2(&self) -> f32 {
        self.heap.first().map_or(0.0, |e| e.0)
    }

    /// `(dist², index into tree order)`, in no particular order.
    pub fn iter(&self) -> impl Iterator<Item = (f32, u32)> + '_ {
        self.heap.iter().copied()
    }

    pub fn clear(&mut self) {
        self.heap.clear();
    }

    /// Replaces each neighbour's dist² by its photon's path length and sorts
    /// by it: `(s, index)` pairs, nearest first in s. The heap is spent (the
    /// next query resets it); read [`max_dist2`](Self::max_dist2) before.
    pub fn sort_by_s(&mut self, photons: &[Photon]) -> &[(f32, u32)] {
        for e in self.heap.iter_mut() {
            e.0 = photons[e.1 as usize].s();
        }
        self.heap.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        &self.heap
    }

    fn reset(&mut self, k: usize) {
        self.heap.clear();
        self.heap.reserve(k); // allocates only when k grows past the capacity
        self.k = k;
    }

    /// Adds a candidate; callers only offer `d2 <= bound(..)`, so a full
    /// heap is only changed by a strictly nearer photon.
    #[inline(always)]
    fn offer(&mut self, d2: f32, i: u32) {
        let h = &mut self.heap;
        let n = h.len();
        if n < self.k {
            // Sift up with a hole: move parents down, write once.
            let mut c = n;
            h.push((d2, i));
            while c > 0 {
                let p = (c - 1) / 2;
                if h[p].0 >= d2 {
                    break;
                }
                h[c] = h[p];
                c = p;
            }
            h[c] = (d2, i);
        } else if n > 0 && d2 < h[0].0 {
            // Sift down from the root with a hole.
            let mut p = 0;
            loop {
                let l = 2 * p + 1;
                if l >= n {
                    break;
                }
                let r = l + 1;
                let m = if r < n && h[r].0 > h[l].0 { r } else { l };
                if h[m].0 <= d2 {
                    break;
                }
                h[p] = h[m];
                p = m;
            }
            h[p] = (d2, i);
        }
    }

    /// Current search radius² for a query limited to `max_dist2`.
    #[inline(always)]
    fn bound(&self, max_dist2: f32) -> f32 {
        if self.heap.len() < self.k {
            max_dist2
        } else {
            self.heap[0].0
        }
    }
}

/// Photons in kd-tree order over any storage: an owned `Vec` (after
/// [`build`](PhotonTree::build)) or a memory-mapped file (see `file.rs`),
/// plus the spatial index built on the first spatial-only query.
#[derive(Clone, Debug)]
pub struct PhotonTree<S: AsRef<[Photon]> = Vec<Photon>> {
    photons: S,
    /// The spatial index: direct photons (bounce 0), then the rest.
    spatial: [OnceLock<SpatialIndex>; 2],
}

/// A balanced 3D kd-tree over photon indices for spatial-only queries,
/// 16 bytes per photon: entry `j` of the implicit layout (same as the photon
/// tree's) holds the photon's position, and its index in the low 30 bits
/// of a u32 with the split axis (0 = x, 1 = y, 2 = z) in the top 2.
/// Subranges of at most 16 entries are left unsplit, sorted by index for
/// memory locality.
///
/// The index comes in two parts, each built on first use: one over the
/// direct photons (bounce 0) and one over the rest. Frames whose direct
/// light comes from shadow rays, and the estimators that give direct and
/// indirect light a neighbourhood each, then never visit (or index) the
/// photons they would reject.
#[derive(Clone, Debug)]
pub struct SpatialIndex {
    nodes: Vec<Entry>,
}

/// Bytes the spatial index takes per photon it indexes.
pub const SPATIAL_INDEX_BYTES: usize = std::mem::size_of::<Entry>();
const _: () = assert!(SPATIAL_INDEX_BYTES == 16);

/// The spatial index addresses photons with 30 bits.
const INDEX_BITS: u32 = 30;
const INDEX_MASK: u32 = (1 << INDEX_BITS) - 1;

/// Subranges whose halves are at most this long are built sequentially.
const PAR_BUILD_MIN: usize = 8192;
/// A balanced tree over at most 2^32 photons is at most 33 levels deep, and
/// traversal pushes at most one deferred subtree per level.
const STACK_DEPTH: usize = 64;
/// Subranges this short are scanned linearly: cheaper than descending.
const LEAF_SCAN: usize = 16;

impl PhotonTree<Vec<Photon>> {
    /// Builds with s scaled so that its range equals the widest spatial
    /// range ([`normalising_s_weight`]): a compromise between spatial-only,
    /// path-length-window and 4D queries (see the module documentation).
    pub fn build(photons: Vec<Photon>) -> Self {
        let (lo, hi) = key_bounds(&photons);
        let w = s_weight_of_bounds(lo, hi);
        Self::build_within(photons, w, lo, hi)
    }

    /// Builds choosing split axes as if s were multiplied by `s_weight`
    /// (0 never splits on s, giving a purely spatial tree; 1 uses the raw s).
    /// Only speed depends on it: every metric and window query is exact on
    /// any tree.
    ///
    /// Panics if there are more than `u32::MAX` photons (indices are u32).
    pub fn build_with_s_weight(photons: Vec<Photon>, s_weight: f32) -> Self {
        let (lo, hi) = key_bounds(&photons);
        Self::build_within(photons, s_weight, lo, hi)
    }

    /// [`build_with_s_weight`](Self::build_with_s_weight) with the key
    /// bounds known.
    fn build_within(mut photons: Vec<Photon>, s_weight: f32, lo: [f32; 4], hi: [f32; 4]) -> Self {
        assert!(
            photons.len() <= u32::MAX as usize,
            "photon tree limited to 2^32-1 photons"
        );
        build_range(&mut photons, s_weight.abs(), lo, hi);
        PhotonTree::from_tree_order(photons)
    }

    pub fn into_photons(self) -> Vec<Photon> {
        self.photons
    }
}

/// Builds the subtree of `p`, whose keys lie within `lo..=hi`. The bounds are
/// handed down from the parent (the split value replaces one side) instead
/// of being rescanned at every level, which halves the passes over the data;
/// they may be looser than the tightest box, which only affects the choice
/// of axis.
fn build_range(p: &mut [Photon], s_weight: f32, lo: [f32; 4], hi: [f32; 4]) {
    // Queries scan subranges this short linearly, so they stay unordered
    // buckets (which saves the last four levels of selection).
    if p.len() <= LEAF_SCAN {
        for leaf in p {
            leaf.set_axis(0); // unused in buckets; fixed so output is canonical
        }
        return;
    }
    let extent = |a: usize| if a == 3 { (hi[3] - lo[3]) * s_weight } else { hi[a] - lo[a] };
    // NaN extents (infinite keys) never win a comparison.
    let axis = (1..4).fold(0, |best, a| if extent(a) > extent(best) { a } else { best });
    let mid = p.len() / 2;
    match axis {
        0 => select_median::<0>(p, mid),
        1 => select_median::<1>(p, mid),
        2 => select_median::<2>(p, mid),
        _ => select_median::<3>(p, mid),
    }
    let split = p[mid].key(axis);
    p[mid].set_axis(axis);
    let (mut left_hi, mut right_lo) = (hi, lo);
    left_hi[axis] = split;
    right_lo[axis] = split;
    let (left, rest) = p.split_at_mut(mid);
    let right = &mut rest[1..];
    if mid > PAR_BUILD_MIN {
        rayon::join(
            || build_range(left, s_weight, lo, left_hi),
            || build_range(right, s_weight, right_lo, hi),
        );
    } else {
        build_range(left, s_weight, lo, left_hi);
        build_range(right, s_weight, right_lo, hi);
    }
}

/// Subranges shorter than this go straight to [`quickselect`].
const SAMPLE_SELECT_MIN: usize = 1024;
/// Most keys [`select_median`] samples.
const SAMPLE_MAX: usize = 4096;

/// Puts the photon of rank `mid` on axis `A` (constant, so the key lookup
/// compiles away) at `mid`, keys `<=` its own before it and `>=` after. Two
/// keys sampled just below and above the median bound a thin band (Floyd
/// and Rivest): two partition passes and a selection inside the band
/// replace the several passes of a plain quickselect.
fn select_median<const A: usize>(p: &mut [Photon], mid: usize) {
    let n = p.len();
    if n < SAMPLE_SELECT_MIN {
        quickselect::<A>(p, mid);
        return;
    }
    let m = (n / 16).min(SAMPLE_MAX);
    let mut sample = [0f32; SAMPLE_MAX];
    let sample = &mut sample[..m];
    for (i, k) in sample.iter_mut().enumerate() {
        *k = p[i * n / m].key(A);
    }
    // The median's rank in the sample has a spread of sqrt(m)/2: three of
    // them on either side.
    let r = mid * m / n;
    let d = 3 * (m as f64).sqrt() as usize / 2 + 1;
    let (lo, hi) = (r.saturating_sub(d), (r + d).min(m - 1));
    let (_, &mut a, rest) = sample.select_nth_unstable_by(lo, f32::total_cmp);
    let b = *rest.select_nth_unstable_by(hi - lo - 1, f32::total_cmp).1;
    let i = partition(p, |k| k.key(A).total_cmp(&a).is_lt());
    let j = i + partition(&mut p[i..], |k| k.key(A).total_cmp(&b).is_le());
    // Unlucky samples leave the median outside the band: still exact.
    if mid < i {
        quickselect::<A>(&mut p[..i], mid);
    } else if mid >= j {
        quickselect::<A>(&mut p[j..], mid - j);
    } else {
        quickselect::<A>(&mut p[i..j], mid - i);
    }
}

/// Quickselect on axis `A` with a median-of-3 pivot and [`partition`],
/// falling back to the standard library's introselect on long runs of bad
/// pivots.
fn quickselect<const A: usize>(mut p: &mut [Photon], mut k: usize) {
    let mut rounds = 0;
    while p.len() > 1 {
        let n = p.len();
        rounds += 1;
        if rounds > 64 {
            p.select_nth_unstable_by(k, |a, b| a.key(A).total_cmp(&b.key(A)));
            return;
        }
        let (x, y, z) = (p[n / 4].key(A), p[n / 2].key(A), p[3 * n / 4].key(A));
        let v = if x.total_cmp(&y).is_lt() {
            if y.total_cmp(&z).is_lt() { y } else if x.total_cmp(&z).is_lt() { z } else { x }
        } else if x.total_cmp(&z).is_lt() {
            x
        } else if y.total_cmp(&z).is_lt() {
            z
        } else {
            y
        };
        let i = partition(p, |ph| ph.key(A).total_cmp(&v).is_lt());
        if k < i {
            p = &mut p[..i];
            continue;
        }
        if i > 0 {
            p = &mut p[i..];
            k -= i;
            continue;
        }
        // v is the least key: split off the keys equal to it.
        let j = partition(p, |ph| ph.key(A).total_cmp(&v).is_le());
        if k < j {
            return;
        }
        p = &mut p[j..];
        k -= j;
    }
}

/// Photons per block of [`partition`].
const BLOCK: usize = 128;

/// Moves the photons satisfying `left` to the front, returning how many.
/// Block partition (Edelkamp and Weiß's BlockQuicksort): the tests fill
/// offset buffers without branches, and only misplaced photons move, once
/// each, along a cycle.
#[inline(always)]
fn partition(p: &mut [Photon], left: impl Fn(&Photon) -> bool) -> usize {
    let base = p.as_mut_ptr();
    let (mut l, mut r) = (0, p.len());
    let mut offs_l = [0u8; BLOCK];
    let mut offs_r = [0u8; BLOCK];
    let (mut start_l, mut end_l, mut start_r, mut end_r) = (0, 0, 0, 0);
    // SAFETY: the blocks [l, l + BLOCK) and [r - BLOCK, r) lie inside p and
    // do not overlap, and the offsets index into them.
    unsafe {
        while r - l >= 2 * BLOCK {
            if start_l == end_l {
                (start_l, end_l) = (0, 0);
                for i in 0..BLOCK {
                    offs_l[end_l] = i as u8;
                    end_l += !left(&*base.add(l + i)) as usize;
                }
            }
            if start_r == end_r {
                (start_r, end_r) = (0, 0);
                for i in 0..BLOCK {
                    offs_r[end_r] = i as u8;
                    end_r += left(&*base.add(r - 1 - i)) as usize;
                }
            }
            let k = (end_l - start_l).min(end_r - start_r);
            if k > 0 {
                let at_l = |t: usize| base.add(l + offs_l[start_l + t] as usize);
                let at_r = |t: usize| base.add(r - 1 - offs_r[start_r + t] as usize);
                // Swaps k pairs as one cycle: one move per photon.
                let tmp = std::ptr::read(at_l(0));
                move_photon(at_r(0), at_l(0));
                for t in 1..k {
                    move_photon(at_l(t), at_r(t - 1));
                    move_photon(at_r(t), at_l(t));
                }
                std::ptr::write(at_r(k - 1), tmp);
                start_l += k;
                start_r += k;
            }
            if start_l == end_l {
                l += BLOCK;
            }
            if start_r == end_r {
                r -= BLOCK;
            }
        }
    }
    // The rest, with partly sorted blocks, from scratch.
    l + partition_lomuto(&mut p[l..r], left)
}

/// [`partition`] for short slices: branch-free Lomuto with a moving gap
/// (as in the standard library's quickselect).
#[inline(always)]
fn partition_lomuto(p: &mut [Photon], left: impl Fn(&Photon) -> bool) -> usize {
    let n = p.len();
    if n == 0 {
        return 0;
    }
    let base = p.as_mut_ptr();
    // SAFETY: every pointer is below base + n; `gap` is the one slot whose
    // photon is held in `first` or was moved elsewhere, so each photon
    // stays in exactly one slot, and the last step fills the gap.
    unsafe {
        let first = std::ptr::read(base);
        let mut gap = base;
        let mut count = 0;
        for j in 1..=n {
            let r = if j < n { base.add(j) } else { &first as *const Photon as *mut Photon };
            let is_left = left(&*r);
            let l = base.add(count);
            move_photon(l, gap);
            move_photon(r, l);
            count += is_left as usize;
            gap = r;
        }
        count
    }
}

/// Copies a photon as 16 + 8 + 4 bytes, always the same pieces: the
/// compiler's own copies mix overlapping 16-byte stores with other widths,
/// and a load that straddles two earlier stores stalls (no store
/// forwarding) on nearly every step of [`partition`].
///
/// # Safety
/// Both pointers must be valid for a photon; they may be equal.
#[inline(always)]
unsafe fn move_photon(src: *const Photon, dst: *mut Photon) {
    let (s, d) = (src as *const u8, dst as *mut u8);
    let a = (s as *const [u8; 16]).read_unaligned();
    let b = (s.add(16) as *const u64).read_unaligned();
    let c = (s.add(24) as *const u32).read_unaligned();
    (d as *mut [u8; 16]).write_unaligned(a);
    (d.add(16) as *mut u64).write_unaligned(b);
    (d.add(24) as *mut u32).write_unaligned(c);
}

/// Photons per parallel task of [`key_bounds`]; shorter slices are scanned
/// on one thread.
const PAR_SCAN_CHUNK: usize = 1 << 16;

/// Lowest and highest keys [x, y, z, s] of `p` (NaN keys are ignored).
/// Parallel: the build starts with one such pass over all photons.
fn key_bounds(p: &[Photon]) -> ([f32; 4], [f32; 4]) {
    use rayon::prelude::*;
    let scan = |p: &[Photon]| {
        let mut lo = [f32::INFINITY; 4];
        let mut hi = [f32::NEG_INFINITY; 4];
        for ph in p {
            for a in 0..4 {
                let k = ph.key(a);
                lo[a] = lo[a].min(k);
                hi[a] = hi[a].max(k);
            }
        }
        (lo, hi)
    };
    // min and max do not depend on the order they are taken in.
    p.par_chunks(PAR_SCAN_CHUNK).map(scan).reduce(
        || ([f32::INFINITY; 4], [f32::NEG_INFINITY; 4]),
        |(l0, h0), (l1, h1)| (std::array::from_fn(|a| l0[a].min(l1[a])), std::array::from_fn(|a| h0[a].max(h1[a]))),
    )
}

/// The s weight that makes the range of s·weight equal the widest spatial
/// range of `photons` (1 when either range is empty or not finite).
pub fn normalising_s_weight(photons: &[Photon]) -> f32 {
    let (lo, hi) = key_bounds(photons);
    s_weight_of_bounds(lo, hi)
}

/// [`normalising_s_weight`] from the key bounds (NaN keys ignored; an empty
/// slice has lo = inf, hi = -inf).
fn s_weight_of_bounds(lo: [f32; 4], hi: [f32; 4]) -> f32 {
    let e: [f32; 4] = std::array::from_fn(|a| hi[a] - lo[a]);
    let w = e[0].max(e[1]).max(e[2]) / e[3];
    if w.is_finite() && w > 0.0 {
        w
    } else {
        1.0
    }
}

/// A query point with its metric and, optionally, an s window.
struct Query {
    x: [f32; 3],
    s: f32,
    s_weight: f32,
    /// False for s_weight = 0: s then contributes nothing, even for NaN/inf s.
    use_s: bool,
    window: Option<(f32, f32)>,
}

impl Query {
    /// Hands photon `i` to the visitor if it is in the window and radius.
    #[inline(always)]
    fn offer(&self, i: usize, p: &Photon, v: &mut impl Visitor) {
        let in_window = match self.window {
            Some((a, b)) => a <= p.s() && p.s() <= b,
            None => true,
        };
        if in_window {
            let d2 = self.dist2(p);
            if d2 <= v.bound() {
                v.visit(i as u32, d2, p);
            }
        }
    }

    #[inline(always)]
    fn dist2(&self, p: &Photon) -> f32 {
        let dx = p.key(0) - self.x[0];
        let dy = p.key(1) - self.x[1];
        let dz = p.key(2) - self.x[2];
        let d2 = dx * dx + dy * dy + dz * dz;
        if self.use_s {
            let t = self.s_weight * (p.s() - self.s);
            d2 + t * t
        } else {
            d2
        }
    }
}

/// What a traversal does with photons inside its current radius.
trait Visitor {
    /// Current search radius²; subtrees farther than this are culled.
    fn bound(&self) -> f32;
    fn visit(&mut self, i: u32, d2: f32, p: &Photon);
}

struct Knn<'a, F> {
    out: &'a mut Neighbours,
    max_dist2: f32,
    accept: F,
}

impl<F: Fn(&Photon) -> bool> Visitor for Knn<'_, F> {
    #[inline(always)]
    fn bound(&self) -> f32 {
        self.out.bound(self.max_dist2)
    }
    #[inline(always)]
    fn visit(&mut self, i: u32, d2: f32, p: &Photon) {
        if (self.accept)(p) {
            self.out.offer(d2, i);
        }
    }
}

struct Within<A, F> {
    r2: f32,
    accept: A,
    f: F,
}

impl<A: Fn(&Photon) -> bool, F: FnMut(u32, f32)> Visitor for Within<A, F> {
    #[inline(always)]
    fn bound(&self) -> f32 {
        self.r2
    }
    #[inline(always)]
    fn visit(&mut self, i: u32, d2: f32, p: &Photon) {
        if (self.accept)(p) {
            (self.f)(i, d2);
        }
    }
}

impl<S: AsRef<[Photon]>> PhotonTree<S> {
    /// Wraps photons that are already in kd-tree order (e.g. from a file);
    /// [`check_order`](Self::check_order) verifies that claim.
    pub(crate) fn from_tree_order(photons: S) -> Self {
        PhotonTree {
            photons,
            spatial: [OnceLock::new(), OnceLock::new()],
        }
    }

    /// The parts of the 3D index that spatial-only queries (`s_weight` = 0)
    /// for bounce counts in `bounces` (inclusive) use: direct photons, then
    /// the rest. Each is built on first use (parallel, O(n log n), 16 bytes
    /// per photon; the result does not depend on the thread count). `None`
    /// above 2^30 photons, where those queries fall back to the 4D tree.
    /// Call it before a parallel render to keep the build out of the first
    /// query.
    pub fn spatial_index(&self, bounces: (u8, u8)) -> Option<[Option<&SpatialIndex>; 2]> {
        let p = self.photons();
        if p.len() > INDEX_MASK as usize + 1 {
            return None;
        }
        let wanted = [bounces.0 == 0, bounces.1 >= 1];
        Some(std::array::from_fn(|part| {
            wanted[part].then(|| self.spatial[part].get_or_init(|| SpatialIndex::build(p, part == 0)))
        }))
    }

    /// The photons in tree order; query results index into this slice.
    pub fn photons(&self) -> &[Photon] {
        self.photons.as_ref()
    }

    pub fn len(&self) -> usize {
        self.photons().len()
    }

    pub fn is_empty(&self) -> bool {
        self.photons().is_empty()
    }

    /// The `k` nearest photons in `metric` with `dist² <= max_dist2` and
    /// `accept(photon)`, replacing the contents of `out`.
    #[allow(clippy::too_many_arguments)]
    pub fn knn(
        &self,
        x: Vec3,
        s: f32,
        metric: Metric,
        k: usize,
        max_dist2: f32,
        accept: impl Fn(&Photon) -> bool,
        out: &mut Neighbours,
    ) {
        out.reset(k);
        if k > 0 {
            let q = Query::new(x, s, metric.s_weight, None);
            self.dispatch(
                &q,
                &mut Knn {
                    out,
                    max_dist2,
                    accept,
                },
            );
        }
    }

    /// Calls `f(index, dist²)` for every photon with `dist² <= r2` in
    /// `metric` and `accept(photon)`, in no particular order.
    pub fn within(
        &self,
        x: Vec3,
        s: f32,
        metric: Metric,
        r2: f32,
        accept: impl Fn(&Photon) -> bool,
        f: impl FnMut(u32, f32),
    ) {
        let q = Query::new(x, s, metric.s_weight, None);
        self.dispatch(&q, &mut Within { r2, accept, f });
    }

    /// The `k` nearest photons in 3D with `dist² <= max_dist2` and
    /// `accept(photon)`, where `accept` takes only bounce counts in the
    /// inclusive range `bounces` (a promise that lets the search skip the
    /// direct or the indirect photons altogether).
    #[allow(clippy::too_many_arguments)]
    pub fn knn_spatial(
        &self,
        x: Vec3,
        bounces: (u8, u8),
        k: usize,
        max_dist2: f32,
        accept: impl Fn(&Photon) -> bool,
        out: &mut Neighbours,
    ) {
        let slot = usize::from(bounces != (0, 0));
        let hint = out.hints[slot]
            .filter(|h| h.k == k && h.bounces == bounces)
            .map(|h| {
                let r = h.r + (x - h.x).length();
                (r * r * (1.0 + 1e-5)).min(max_dist2)
            });
        let q = Query::new(x, 0.0, 0.0, None);
        out.reset(k);
        if k == 0 {
            return;
        }
        // Inside the hint's ball the photons are few: collecting them all and
        // selecting the k nearest once is cheaper than keeping a heap.
        // A query that finds fewer than k within the bound remembers the
        // bound: every photon within it was found.
        let remember = |out: &mut Neighbours| {
            let r2 = if out.len() == k { out.max_dist2() } else { max_dist2 };
            out.hints[slot] = r2.is_finite().then(|| Hint { x, r: r2.sqrt(), k, bounces });
        };
        if let Some(r2) = hint {
            let mut v = Within {
                r2,
                accept: &accept,
                f: |i, d2| out.heap.push((d2, i)),
            };
            self.spatial_search(bounces, &q, &mut v);
            if out.heap.len() >= k {
                let h = &mut out.heap;
                h.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
                h.truncate(k);
                h.swap(0, k - 1); // `max_dist2` reads the farthest at the root
            }
            if out.len() == k || r2 >= max_dist2 {
                remember(out);
                return;
            }
            out.reset(k);
        }
        let mut v = Knn {
            out: &mut *out,
            max_dist2,
            accept: &accept,
        };
        self.spatial_search(bounces, &q, &mut v);
        remember(out);
    }

    /// A spatial-only search over the index parts for `bounces`.
    fn spatial_search(&self, bounces: (u8, u8), q: &Query, v: &mut impl Visitor) {
        match self.spatial_index(bounces) {
            Some(parts) => {
                for index in parts.into_iter().flatten() {
                    search(&IndexLayout { photons: self.photons(), nodes: &index.nodes }, q, v);
                }
            }
            None => search(&TreeLayout(self.photons()), q, v),
        }
    }

    /// The `k` nearest photons in 3D among those with `s_lo <= s_p <= s_hi`
    /// (a path-length window), `dist² <= max_dist2` and `accept(photon)`.
    #[allow(clippy::too_many_arguments)]
    pub fn knn_window(
        &self,
        x: Vec3,
        s_lo: f32,
        s_hi: f32,
        k: usize,
        max_dist2: f32,
        accept: impl Fn(&Photon) -> bool,
        out: &mut Neighbours,
    ) {
        out.reset(k);
        if k > 0 {
            let q = Query::new(x, 0.0, 0.0, Some((s_lo, s_hi)));
            // The 4D tree: only its s splits can cull on the window.
            search(
                &TreeLayout(self.photons()),
                &q,
                &mut Knn {
                    out,
                    max_dist2,
                    accept,
                },
            );
        }
    }

    /// Spatial-only queries go to the spatial index, the rest to the 4D tree.
    fn dispatch(&self, q: &Query, v: &mut impl Visitor) {
        if q.use_s {
            search(&TreeLayout(self.photons()), q, v);
        } else {
            self.spatial_search((0, u8::MAX), q, v);
        }
    }

    /// Checks the kd-tree invariant (every photon lies on the correct side of
    /// all its ancestors' splits); on failure returns the first bad index.
    /// O(n); use it on data from outside, e.g. a loaded file.
    pub fn check_order(&self) -> Result<(), usize> {
        // Bounds in `total_cmp` order, whose extremes are negative and
        // positive NaN with all payload bits set.
        let lo = [f32::from_bits(u32::MAX); 4];
        let hi = [f32::from_bits(i32::MAX as u32); 4];
        check_range(self.photons(), 0, lo, hi)
    }
}

/// How a traversal reads an implicit tree of `len()` entries.
trait Layout {
    fn len(&self) -> usize;
    /// Split axis of entry `j` and its key on that axis.
    fn split(&self, j: usize) -> (usize, f32);
    /// Hands entry `j`'s photon to the visitor if it is inside the query.
    fn offer(&self, j: usize, q: &Query, v: &mut impl Visitor);
}

struct TreeLayout<'a>(&'a [Photon]);

impl Layout for TreeLayout<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.0.len()
    }
    #[inline(always)]
    fn split(&self, j: usize) -> (usize, f32) {
        let p = &self.0[j];
        (p.axis(), p.key(p.axis()))
    }
    #[inline(always)]
    fn offer(&self, j: usize, q: &Query, v: &mut impl Visitor) {
        q.offer(j, &self.0[j], v);
    }
}

/// The spatial index: spatial-only queries, never a window.
struct IndexLayout<'a> {
    photons: &'a [Photon],
    nodes: &'a [Entry],
}

impl Layout for IndexLayout<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.nodes.len()
    }
    #[inline(always)]
    fn split(&self, j: usize) -> (usize, f32) {
        let e = &self.nodes[j];
        let axis = (e.node >> INDEX_BITS) as usize;
        (axis, e.x[axis])
    }
    #[inline(always)]
    fn offer(&self, j: usize, q: &Query, v: &mut impl Visitor) {
        debug_assert!(!q.use_s && q.window.is_none());
        let e = &self.nodes[j];
        // The same operations as `Query::dist2`, so distances are identical.
        let dx = e.x[0] - q.x[0];
        let dy = e.x[1] - q.x[1];
        let dz = e.x[2] - q.x[2];
        let d2 = dx * dx + dy * dy + dz * dz;
        if d2 <= v.bound() {
            let i = e.node & INDEX_MASK;
            // SAFETY: `SpatialIndex::build(photons, ..)` stores indices in
            // 0..photons.len(), and the index is only ever paired with the
            // photons it was built from (the tree owns both).
            let p = unsafe { self.photons.get_unchecked(i as usize) };
            v.visit(i, d2, p);
        }
    }
}

fn search(t: &impl Layout, q: &Query, v: &mut impl Visitor) {
    // Deferred far subtrees with their distance² to the splitting plane.
    let mut stack = [(0usize, 0usize, 0f32); STACK_DEPTH];
    let mut sp = 0;
    let (mut lo, mut hi) = (0, t.len());
    loop {
        while lo < hi {
            if hi - lo <= LEAF_SCAN {
                for j in lo..hi {
                    t.offer(j, q, v);
                }
                break;
            }
            let mid = lo + (hi - lo) / 2;
            t.offer(mid, q, v);
            let (axis, split) = t.split(mid);
            let (left, right) = ((lo, mid), (mid + 1, hi));
            let (near, far, plane2, far_ok, near_ok);
            if axis < 3 {
                let d = q.x[axis] - split;
                (near, far) = if d < 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                (plane2, near_ok, far_ok) = (d * d, true, true);
            } else {
                let t = q.s_weight * (q.s - split);
                plane2 = if q.use_s { t * t } else { 0.0 };
                (near, far) = if q.s < split {
                    (left, right)
                } else {
                    (right, left)
                };
                // Left keys are <= split, right keys >= split.
                let (l_ok, r_ok) = q
                    .window
                    .map_or((true, true), |(a, b)| (a <= split, split <= b));
                (near_ok, far_ok) = if near == left {
                    (l_ok, r_ok)
                } else {
                    (r_ok, l_ok)
                };
            }
            if far_ok && far.0 < far.1 && plane2 <= v.bound() {
                stack[sp] = (far.0, far.1, plane2);
                sp += 1;
            }
            if !near_ok {
                break;
            }
            (lo, hi) = near;
        }
        // Resume the most recent deferred subtree still inside the radius.
        loop {
            if sp == 0 {
                return;
            }
            sp -= 1;
            let (l, h, plane2) = stack[sp];
            if plane2 <= v.bound() {
                (lo, hi) = (l, h);
                break;
            }
        }
    }
}

impl SpatialIndex {
    /// Builds the index of `photons` (at most 2^30 of them) on up to
    /// `rayon::current_num_threads()` scoped threads. Not rayon tasks: the
    /// build may start inside a rayon task that holds the tree's `OnceLock`,
    /// and a rayon join there could steal another query of the same tree
    /// and re-enter the lock.
    fn build(photons: &[Photon], direct: bool) -> SpatialIndex {
        debug_assert!(photons.len() <= INDEX_MASK as usize + 1);
        // Selection runs on a packed copy of the positions: following
        // indices into the 28-byte records costs a cache miss per compare.
        let mut entries: Vec<Entry> = photons
            .iter()
            .enumerate()
            .filter(|(_, p)| (p.bounce() == 0) == direct)
            .map(|(i, p)| Entry { x: p.pos().to_array(), node: i as u32 })
            .collect();
        let depth = rayon::current_num_threads()
            .next_power_of_two()
            .trailing_zeros();
        build_index(&mut entries, depth);
        SpatialIndex { nodes: entries }
    }

    /// Memory used, in bytes (16 per indexed photon).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Entry>()
    }
}

/// An index entry: a copy of the photon's position (so that distance tests
/// do not follow the index into the 28-byte records, a cache miss each),
/// and the photon index in the low 30 bits with the split axis in the top 2.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    x: [f32; 3],
    node: u32,
}

/// Orders `nodes` into the implicit 3D layout, forking `fork_depth` more
/// levels onto scoped threads.
fn build_index(nodes: &mut [Entry], fork_depth: u32) {
    if nodes.len() <= LEAF_SCAN {
        nodes.sort_unstable_by_key(|e| e.node);
        return;
    }
    // The split axis is the widest extent of the subrange's own positions
    // (photons lie on surfaces, so bounds handed down from the parent would
    // pick flat axes); above 1024 entries, of 256 evenly spaced ones, which
    // finds the same axis at a fraction of a full scan per level.
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let stride = if nodes.len() > 1024 { nodes.len() / 256 } else { 1 };
    for e in nodes.iter().step_by(stride) {
        for a in 0..3 {
            lo[a] = lo[a].min(e.x[a]);
            hi[a] = hi[a].max(e.x[a]);
        }
    }
    let e: [f32; 3] = std::array::from_fn(|a| hi[a] - lo[a]);
    let axis = (1..3).fold(0, |best, a| if e[a] > e[best] { a } else { best });
    let mid = nodes.len() / 2;
    nodes.select_nth_unstable_by(mid, |a, b| a.x[axis].total_cmp(&b.x[axis]));
    nodes[mid].node |= (axis as u32) << INDEX_BITS;
    let (left, rest) = nodes.split_at_mut(mid);
    let right = &mut rest[1..];
    if fork_depth > 0 && mid > PAR_BUILD_MIN {
        std::thread::scope(|sc| {
            sc.spawn(|| build_index(left, fork_depth - 1));
            build_index(right, fork_depth - 1);
        });
    } else {
        build_index(left, 0);
        build_index(right, 0);
    }
}

fn check_range(p: &[Photon], offset: usize, lo: [f32; 4], hi: [f32; 4]) -> Result<(), usize> {
    let inside = |ph: &Photon| (0..4).all(|a| ph.key(a).total_cmp(&lo[a]).is_ge() && ph.key(a).total_cmp(&hi[a]).is_le());
    if p.len() <= LEAF_SCAN {
        // A bucket: any order, but within its ancestors' splits.
        return match p.iter().position(|ph| !inside(ph)) {
            Some(j) => Err(offset + j),
            None => Ok(()),
        };
    }
    let mid = p.len() / 2;
    let node = &p[mid];
    if !inside(node) {
        return Err(offset + mid);
    }
    let axis = node.axis();
    let split = node.key(axis);
    let (mut left_hi, mut right_lo) = (hi, lo);
    left_hi[axis] = split;
    right_lo[axis] = split;
    let left = || check_range(&p[..mid], offset, lo, left_hi);
    let right = || check_range(&p[mid + 1..], offset + mid + 1, right_lo, hi);
    if p.len() > PAR_BUILD_MIN {
        // Every load of a map checks it: both halves at once. The left
        // error wins, as in the sequential order.
        let (l, r) = rayon::join(left, right);
        l.and(r)
    } else {
        left()?;
        right()
    }
}

impl Query {
    fn new(x: Vec3, s: f32, s_weight: f32, window: Option<(f32, f32)>) -> Self {
        Query {
            x: x.to_array(),
            s,
            s_weight,
            use_s: s_weight != 0.0,
            window,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn photon(k: [f32; 4], source: u16) -> Photon {
        Photon::new(
            Vec3::new(k[0], k[1], k[2]),
            k[3],
            [1.0; 3],
            Vec3::Z,
            source,
            (source % 3) as u8,
        )
    }

    /// Reference distance, written out independently of `Query::dist2` but
    /// with the same operation order so results compare exactly.
    fn ref_dist2(p: &Photon, x: [f32; 4], w: f32) -> f32 {
        let (a, b) = (p.pos(), p.s());
        let (dx, dy, dz) = (a.x - x[0], a.y - x[1], a.z - x[2]);
        let spatial = dx * dx + dy * dy + dz * dz;
        if w == 0.0 {
            spatial
        } else {
            spatial + (w * (b - x[3])) * (w * (b - x[3]))
        }
    }

    fn accept(p: &Photon) -> bool {
        p.source() != 0
    }

    fn sorted(mut v: Vec<f32>) -> Vec<f32> {
        v.sort_by(f32::total_cmp);
        v
    }

    /// Coordinates mixing a small lattice (duplicates, ties, equal split
    /// keys) with arbitrary values.
    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![(0i32..5).prop_map(|v| v as f32 * 0.5), -3.0f32..3.0]
    }

    fn key() -> impl Strategy<Value = [f32; 4]> {
        [coord(), coord(), coord(), coord()]
    }

    fn photons() -> impl Strategy<Value = Vec<Photon>> {
        prop::collection::vec((key(), 0u16..4), 0..400)
            .prop_map(|v| v.into_iter().map(|(k, src)| photon(k, src)).collect())
    }

    fn radius2() -> impl Strategy<Value = f32> {
        prop_oneof![Just(f32::INFINITY), 0.0f32..4.0]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn knn_matches_brute_force(
            ps in photons(), q in key(), k in 0usize..30, r2 in radius2(),
            w in prop::sample::select(vec![0.0f32, 0.3, 1.0, 4.0]),
            build_w in prop::sample::select(vec![0.0f32, 1.0]),
            filtered in any::<bool>(),
        ) {
            let tree = PhotonTree::build_with_s_weight(ps, build_w);
            prop_assert_eq!(tree.check_order(), Ok(()));
            let ok = |p: &Photon| !filtered || accept(p);
            let mut out = Neighbours::with_capacity(4);
            tree.knn(Vec3::new(q[0], q[1], q[2]), q[3], Metric { s_weight: w }, k, r2, ok, &mut out);
            // w = 0 went through the spatial index.
            prop_assert_eq!(tree.spatial[1].get().is_some(), w == 0.0 && k > 0);
            let mut want = sorted(tree.photons().iter().filter(|p| ok(p))
                .map(|p| ref_dist2(p, q, w)).filter(|&d| d <= r2).collect());
            want.truncate(k);
            let got = sorted(out.iter().map(|(d, i)| {
                assert_eq!(d, ref_dist2(&tree.photons()[i as usize], q, w));
                d
            }).collect());
            prop_assert_eq!(out.max_dist2(), got.last().copied().unwrap_or(0.0));
            prop_assert_eq!(got, want);
        }

        #[test]
        fn knn_spatial_matches_brute_force(
            ps in photons(), q in key(), k in 0usize..30, r2 in radius2(),
            bounces in prop::sample::select(vec![(0u8, 0u8), (1, u8::MAX), (0, u8::MAX), (2, 2)]),
            step in [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0],
        ) {
            let tree = PhotonTree::build(ps);
            let ok = |p: &Photon| (bounces.0..=bounces.1).contains(&p.bounce());
            let mut out = Neighbours::with_capacity(4);
            // The second query starts from the first one's radius (the hint).
            for q in [q, [q[0] + step[0], q[1] + step[1], q[2] + step[2], q[3]]] {
                tree.knn_spatial(Vec3::new(q[0], q[1], q[2]), bounces, k, r2, ok, &mut out);
                let mut want = sorted(tree.photons().iter().filter(|p| ok(p))
                    .map(|p| ref_dist2(p, q, 0.0)).filter(|&d| d <= r2).collect());
                want.truncate(k);
                prop_assert_eq!(sorted(out.iter().map(|e| e.0).collect()), want);
            }
        }

        #[test]
        fn within_matches_brute_force(
            ps in photons(), q in key(), r2 in radius2(),
            w in prop::sample::select(vec![0.0f32, 0.5, 1.0, 2.0]),
            filtered in any::<bool>(),
        ) {
            let tree = PhotonTree::build(ps);
            let ok = |p: &Photon| !filtered || accept(p);
            let mut got = Vec::new();
            tree.within(Vec3::new(q[0], q[1], q[2]), q[3], Metric { s_weight: w }, r2, ok, |i, d| got.push((i, d)));
            got.sort_by_key(|e| e.0);
            let want: Vec<(u32, f32)> = tree.photons().iter().enumerate()
                .filter(|(_, p)| ok(p))
                .map(|(i, p)| (i as u32, ref_dist2(p, q, w)))
                .filter(|e| e.1 <= r2).collect();
            prop_assert_eq!(got, want);
        }

        #[test]
        fn knn_window_matches_brute_force(
            ps in photons(), q in key(), k in 1usize..30, r2 in radius2(),
            a in coord(), width in prop_oneof![Just(0.0f32), 0.0f32..3.0],
            filtered in any::<bool>(),
        ) {
            let tree = PhotonTree::build(ps);
            let (lo, hi) = (a, a + width);
            let ok = |p: &Photon| !filtered || accept(p);
            let mut out = Neighbours::with_capacity(k);
            tree.knn_window(Vec3::new(q[0], q[1], q[2]), lo, hi, k, r2, ok, &mut out);
            let mut want = sorted(tree.photons().iter()
                .filter(|p| ok(p) && lo <= p.s() && p.s() <= hi)
                .map(|p| ref_dist2(p, q, 0.0)).filter(|&d| d <= r2).collect());
            want.truncate(k);
            for (_, i) in out.iter() {
                let s = tree.photons()[i as usize].s();
                prop_assert!(lo <= s && s <= hi);
            }
            prop_assert_eq!(sorted(out.iter().map(|e| e.0).collect()), want);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn select_median_splits_at_the_median(
            keys in prop::collection::vec(coord(), 1..5000),
            stride in 1usize..4,
        ) {
            // Short lattices of keys make long runs of ties; stride > 1
            // leaves the sampled positions correlated with the values.
            let mut p: Vec<Photon> = keys.iter().enumerate()
                .map(|(i, &k)| photon([k, (i % stride) as f32, 0.0, 0.0], (i % 7) as u16)).collect();
            let mut want: Vec<u32> = p.iter().map(|ph| ph.key(0).to_bits()).collect();
            let mid = p.len() / 2;
            select_median::<0>(&mut p, mid);
            let m = p[mid].key(0);
            prop_assert!(p[..mid].iter().all(|ph| ph.key(0) <= m));
            prop_assert!(p[mid + 1..].iter().all(|ph| ph.key(0) >= m));
            let mut got: Vec<u32> = p.iter().map(|ph| ph.key(0).to_bits()).collect();
            got.sort_unstable();
            want.sort_unstable();
            prop_assert_eq!(got, want);
        }

        #[test]
        fn partition_keeps_the_photons(
            keys in prop::collection::vec(-3.0f32..3.0, 0..2000), v in -3.0f32..3.0,
        ) {
            let mut p: Vec<Photon> = keys.iter().enumerate().map(|(i, &k)| photon([k, 0.0, 0.0, 0.0], i as u16)).collect();
            let i = partition(&mut p, |ph| ph.key(0) < v);
            prop_assert_eq!(i, keys.iter().filter(|&&k| k < v).count());
            prop_assert!(p[..i].iter().all(|ph| ph.key(0) < v) && p[i..].iter().all(|ph| ph.key(0) >= v));
            let mut ids: Vec<u16> = p.iter().map(|ph| ph.source()).collect();
            ids.sort_unstable();
            prop_assert!(ids.iter().enumerate().all(|(j, &id)| id as usize == j));
        }
    }

    fn pseudo_random_photons(n: usize) -> Vec<Photon> {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 40) as f32 / (1u64 << 24) as f32
        };
        // Coarse quantisation gives many equal keys, stressing tie handling.
        (0..n)
            .map(|_| {
                let k = [next(), next(), next(), next()].map(|v| (v * 64.0).floor());
                photon(k, (next() * 4.0) as u16)
            })
            .collect()
    }

    #[test]
    fn build_is_independent_of_thread_count() {
        let input = pseudo_random_photons(200_000);
        let build = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| PhotonTree::build(input.clone()).into_photons())
        };
        let one = build(1);
        let two = build(2);
        assert!(bytemuck::cast_slice::<_, u8>(&one) == bytemuck::cast_slice::<_, u8>(&two));
        let tree = PhotonTree::from_tree_order(one);
        assert_eq!(tree.check_order(), Ok(()));
        // Same multiset of photons as the input (flags aside).
        let fields = |p: &Photon| {
            (
                p.pos().to_array().map(f32::to_bits),
                p.s().to_bits(),
                p.source(),
            )
        };
        let mut a: Vec<_> = input.iter().map(fields).collect();
        let mut b: Vec<_> = tree.photons().iter().map(fields).collect();
        a.sort_unstable();
        b.sort_unstable();
        assert!(a == b);
    }

    #[test]
    fn parallel_built_tree_answers_like_brute_force() {
        // Large enough that the build forks, with many tied keys.
        let tree = PhotonTree::build(pseudo_random_photons(30_000));
        let queries = pseudo_random_photons(40);
        let mut out = Neighbours::with_capacity(50);
        for (qi, qp) in queries.iter().enumerate() {
            let q = [qp.pos().x, qp.pos().y, qp.pos().z, qp.s()];
            let w = [0.0, 1.0, 0.25][qi % 3];
            tree.knn(
                qp.pos(),
                qp.s(),
                Metric { s_weight: w },
                50,
                400.0,
                accept,
                &mut out,
            );
            let mut want = sorted(
                tree.photons()
                    .iter()
                    .filter(|p| accept(p))
                    .map(|p| ref_dist2(p, q, w))
                    .filter(|&d| d <= 400.0)
                    .collect(),
            );
            want.truncate(50);
            assert_eq!(sorted(out.iter().map(|e| e.0).collect()), want);
            let (lo, hi) = (q[3] - 3.0, q[3] + 3.0);
            tree.knn_window(qp.pos(), lo, hi, 50, f32::INFINITY, |_| true, &mut out);
            let mut want = sorted(
                tree.photons()
                    .iter()
                    .filter(|p| lo <= p.s() && p.s() <= hi)
                    .map(|p| ref_dist2(p, q, 0.0))
                    .collect(),
            );
            want.truncate(50);
            assert_eq!(sorted(out.iter().map(|e| e.0).collect()), want);
        }
    }

    /// Checks that `nodes[lo..hi]` is a 3D kd-tree within `bounds` (per
    /// axis, in `total_cmp` order) and marks each photon index seen.
    fn check_index(p: &[Photon], nodes: &[u32], bounds: [(f32, f32); 3], seen: &mut [bool]) {
        let inside = |i: u32| {
            let x = p[(i & INDEX_MASK) as usize].pos().to_array();
            (0..3).all(|a| {
                x[a].total_cmp(&bounds[a].0).is_ge() && x[a].total_cmp(&bounds[a].1).is_le()
            })
        };
        for &e in nodes {
            assert!(inside(e));
        }
        if nodes.len() <= LEAF_SCAN {
            for &e in nodes {
                assert_eq!(e >> INDEX_BITS, 0, "leaf entries carry no axis");
                assert!(!std::mem::replace(&mut seen[e as usize], true));
            }
            return;
        }
        let mid = nodes.len() / 2;
        let (i, axis) = (nodes[mid] & INDEX_MASK, (nodes[mid] >> INDEX_BITS) as usize);
        assert!(axis < 3 && !std::mem::replace(&mut seen[i as usize], true));
        let split = p[i as usize].key(axis);
        let (mut l, mut r) = (bounds, bounds);
        l[axis].1 = split;
        r[axis].0 = split;
        check_index(p, &nodes[..mid], l, seen);
        check_index(p, &nodes[mid + 1..], r, seen);
    }

    #[test]
    fn spatial_index_is_a_3d_tree_independent_of_thread_count() {
        let tree = PhotonTree::build(pseudo_random_photons(100_000));
        let build = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                [true, false].map(|direct| {
                    let nodes = SpatialIndex::build(tree.photons(), direct).nodes;
                    let pos = |e: &Entry| tree.photons()[(e.node & INDEX_MASK) as usize].pos().to_array();
                    assert!(nodes.iter().all(|e| e.x == pos(e)));
                    nodes.iter().map(|e| e.node).collect::<Vec<u32>>()
                })
            })
        };
        let [d, rest] = build(1);
        assert!([d.clone(), rest.clone()] == build(3));
        assert!(!d.is_empty() && !rest.is_empty());
        let mut seen = vec![false; tree.len()];
        let all = (f32::NEG_INFINITY, f32::INFINITY);
        check_index(tree.photons(), &d, [all; 3], &mut seen);
        check_index(tree.photons(), &rest, [all; 3], &mut seen);
        assert!(seen.iter().all(|&s| s));
        let bounce = |e: &u32| tree.photons()[(e & INDEX_MASK) as usize].bounce();
        assert!(d.iter().all(|e| bounce(e) == 0) && rest.iter().all(|e| bounce(e) > 0));
        let parts = tree.spatial_index((0, u8::MAX)).unwrap();
        let bytes: usize = parts.iter().flatten().map(|p| p.memory_bytes()).sum();
        assert_eq!(bytes, 16 * tree.len());
    }

    #[test]
    fn check_order_detects_a_misplaced_photon() {
        let mut ps = PhotonTree::build(pseudo_random_photons(1000)).into_photons();
        // The first and last photons sit at opposite ends of the root split
        // unless their keys tie on that axis; find a pair that does not tie.
        let root_axis = ps[500].axis();
        let j = (1..1000)
            .rev()
            .find(|&j| ps[j].key(root_axis) > ps[500].key(root_axis))
            .unwrap();
        ps.swap(0, j);
        assert!(PhotonTree::from_tree_order(ps).check_order().is_err());
    }

    #[test]
    fn empty_and_single_photon_trees() {
        let mut out = Neighbours::with_capacity(5);
        let t = PhotonTree::build(Vec::new());
        t.knn(
            Vec3::ZERO,
            0.0,
            Metric::ISOTROPIC,
            5,
            f32::INFINITY,
            |_| true,
            &mut out,
        );
        assert!(out.is_empty());
        let t = PhotonTree::build(vec![photon([1.0, 0.0, 0.0, 2.0], 1)]);
        t.knn(
            Vec3::ZERO,
            0.0,
            Metric::ISOTROPIC,
            5,
            f32::INFINITY,
            |_| true,
            &mut out,
        );
        assert_eq!(out.iter().collect::<Vec<_>>(), vec![(5.0, 0)]);
        t.knn(
            Vec3::ZERO,
            0.0,
            Metric::SPATIAL,
            5,
            f32::INFINITY,
            |_| true,
            &mut out,
        );
        assert_eq!(out.iter().collect::<Vec<_>>(), vec![(1.0, 0)]);
    }
}
