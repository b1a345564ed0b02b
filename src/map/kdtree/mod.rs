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
//! over the photons of no, one, and two or more bounces, each built on
//! first use, 16 bytes per indexed photon (its position and index). A 512² steady frame from a
//! 1 M-photon Cornell box map, direct light by shadow rays, took 1.28 s of
//! CPU with one 4-byte index over all photons, 0.88 s indexing the indirect
//! photons apart, 0.75 s with positions in the index, and 0.61 s once a
//! query near the previous one collects the photons inside the previous
//! N-th radius (plus the distance moved) and selects instead of keeping a
//! heap (A/B, same machine). A cube, whose one-bounce and later light take
//! a neighbourhood each, took 5.8 % fewer instructions once those classes
//! were indexed apart. Maps above 2^30 photons fall back to the 4D tree.
//! A map file stores the part of all indirect photons ([`StoredIndex`], 4
//! bytes per entry), which a load reads instead of building it.
//!
//! Queries take a [`Metric`] (`dist² = |x_p − x|² + (s_weight·(s_p − s))²`),
//! a per-photon `accept` filter and caller-owned scratch, traverse with a
//! fixed-size stack (scanning subtrees of at most 16 photons linearly, which
//! is ~30 % faster than descending to single photons) and never allocate.
//!
//! A paged tree (a map built out of core, `mkpmap --mem`, and queried in
//! place) has a [`Pager`]: the subtrees at its page depth are blocks, and a
//! traversal asks the pager for a block (verify its checksum on first
//! touch, map it in) before it reads a photon of it. The top levels above
//! are the same implicit tree, so a paged search visits the photons in the
//! order the plain search does and finds the same neighbours. Paged trees
//! answer spatial-only queries on the 4D tree (a 3D index over all photons
//! would touch every block).
//!
//! Files: `construction.rs` (the build and the order check), `select.rs`
//! (median selection), one query each in `knn.rs`, `within.rs`,
//! `knn_spatial.rs` and `knn_window.rs`, the 3D index in
//! `spatial_index.rs`; here the tree type, the metric and the traversal
//! every query shares.

mod construction;
mod knn;
mod knn_spatial;
mod knn_window;
mod select;
mod spatial_index;
#[cfg(test)]
mod testing;
mod within;

pub use construction::{bounds_and_s_weight, build_range_within, normalising_s_weight};
pub use knn::{Budget, Neighbours};
pub use spatial_index::{IndirectSearch, SpatialIndex, StoredIndex, SPATIAL_INDEX_BYTES};

use crate::base::photon::Photon;
use glam::Vec3;
use std::mem::MaybeUninit;
use std::sync::{Arc, OnceLock};

/// Gives a paged tree's blocks (the subtrees at its page depth) to
/// traversals: verified and mapped in on first touch.
pub trait Pager: Send + Sync + std::fmt::Debug {
    /// Block `block` (the `block`-th subtree at the page depth, left to
    /// right) is about to be read; false if it is damaged, then the
    /// traversal skips it and the pager remembers the damage for its owner
    /// to report.
    fn touch(&self, block: usize) -> bool;
    /// The first damaged block met, as an error message naming it.
    fn damage(&self) -> Option<String>;
    /// Blocks verified so far, of all.
    fn verified(&self) -> (usize, usize);
    /// Takes `bytes` from the blocks' budget for other memory the query's
    /// owner is about to hold (a cube's buffers); false, and nothing taken,
    /// when what would be left is below what a query needs.
    fn reserve(&self, bytes: u64) -> bool;
    /// Gives back what [`Pager::reserve`] took.
    fn release(&self, bytes: u64);
}

/// A tree's pager, the depth of its blocks (2^depth of them) and a copy of
/// the nodes above them in heap order (children of h at 2h+1 and 2h+2), so
/// that the top levels never touch the file's pages between the blocks.
#[derive(Clone, Debug)]
pub struct Paging {
    pub depth: u32,
    pub pager: Arc<dyn Pager>,
    pub top: Vec<Photon>,
}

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

/// Photons in kd-tree order over any storage: an owned `Vec` (after
/// [`build`](PhotonTree::build)) or a memory-mapped file (see `file.rs`),
/// plus the spatial index built on the first spatial-only query.
#[derive(Clone, Debug)]
pub struct PhotonTree<S: AsRef<[Photon]> = Vec<Photon>> {
    photons: S,
    /// The spatial index's parts, by bounce class (see `spatial_index.rs`).
    spatial: [OnceLock<SpatialIndex>; 4],
    /// The indirect photons' part as a map file stores it, read on first use.
    stored: Option<StoredIndex>,
    /// Set for a map queried in place block by block.
    paging: Option<Paging>,
}

/// Subranges whose halves are at most this long are built sequentially.
const PAR_BUILD_MIN: usize = 8192;
/// A balanced tree over at most 2^32 photons is at most 33 levels deep, and
/// traversal pushes at most one deferred subtree per level.
const STACK_DEPTH: usize = 64;
/// Subranges this short are scanned linearly: cheaper than descending.
const LEAF_SCAN: usize = 16;

impl<S: AsRef<[Photon]>> PhotonTree<S> {
    /// Wraps photons that are already in kd-tree order (e.g. from a file);
    /// [`check_order`](Self::check_order) verifies that claim.
    pub(crate) fn from_tree_order(photons: S) -> Self {
        PhotonTree {
            photons,
            spatial: std::array::from_fn(|_| OnceLock::new()),
            stored: None,
            paging: None,
        }
    }

    /// A tree in tree order whose blocks are read through `paging`.
    pub(crate) fn paged(photons: S, paging: Paging) -> Self {
        PhotonTree { paging: Some(paging), ..Self::from_tree_order(photons) }
    }

    pub fn paging(&self) -> Option<&Paging> {
        self.paging.as_ref()
    }

    /// The 4D tree search, block by block when paged.
    fn tree_search(&self, q: &Query, v: &mut impl Visitor) {
        let t = TreeLayout(self.photons());
        match &self.paging {
            Some(p) => search_paged(&t, p, q, v),
            None => search(&t, q, v),
        }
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

    /// Spatial-only queries go to the spatial index, the rest to the 4D tree.
    fn dispatch(&self, q: &Query, v: &mut impl Visitor) {
        if q.use_s {
            self.tree_search(q, v);
        } else {
            self.spatial_search((0, u8::MAX), IndirectSearch::Together, q, v);
        }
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
    fn new(x: Vec3, s: f32, s_weight: f32, window: Option<(f32, f32)>) -> Self {
        Query {
            x: x.to_array(),
            s,
            s_weight,
            use_s: s_weight != 0.0,
            window,
        }
    }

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

/// The near and far children of node `mid` of `lo..hi` for `q`: their
/// ranges, the far side's distance² to the splitting plane, and whether each
/// side can hold photons inside the s window.
#[inline(always)]
fn children(q: &Query, (axis, split): (usize, f32), lo: usize, mid: usize, hi: usize) -> ((usize, usize), (usize, usize), f32, bool, bool) {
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
    (near, far, plane2, near_ok, far_ok)
}

fn search(t: &impl Layout, q: &Query, v: &mut impl Visitor) {
    search_range(t, 0, t.len(), q, v)
}

/// The search of the subtree `lo..hi` (a subtree of the implicit layout is
/// an implicit tree itself).
fn search_range(t: &impl Layout, lo: usize, hi: usize, q: &Query, v: &mut impl Visitor) {
    // Deferred far subtrees with their distance² to the splitting plane.
    // Left uninitialised: zeroing 1.5 kB per search was a memset per query.
    let mut stack = [MaybeUninit::<(usize, usize, f32)>::uninit(); STACK_DEPTH];
    let mut sp = 0;
    let (mut lo, mut hi) = (lo, hi);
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
            let (near, far, plane2, near_ok, far_ok) = children(q, t.split(mid), lo, mid, hi);
            if far_ok && far.0 < far.1 && plane2 <= v.bound() {
                stack[sp] = MaybeUninit::new((far.0, far.1, plane2));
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
            // SAFETY: every entry below the old sp was written by a push.
            let (l, h, plane2) = unsafe { stack[sp].assume_init() };
            if plane2 <= v.bound() {
                (lo, hi) = (l, h);
                break;
            }
        }
    }
}

/// [`search`] over a paged tree: the same traversal of the top levels
/// (tracking each subtree's heap number, children 2h+1 and 2h+2), and each
/// block reached handed to the pager before it is searched. The blocks are
/// searched whole before the deferred subtrees above them, as the plain
/// search would, so both visit the photons in the same order.
fn search_paged(t: &impl Layout, paging: &Paging, q: &Query, v: &mut impl Visitor) {
    let first_block = (1usize << paging.depth) - 1;
    let mut stack = [MaybeUninit::<(usize, usize, f32, usize)>::uninit(); STACK_DEPTH];
    let mut sp = 0;
    let (mut lo, mut hi, mut h) = (0, t.len(), 0usize);
    loop {
        while lo < hi {
            if h >= first_block {
                if paging.pager.touch(h - first_block) {
                    search_range(t, lo, hi, q, v);
                }
                break;
            }
            // The build makes every range above the blocks longer than a bucket.
            let mid = lo + (hi - lo) / 2;
            let node = &paging.top[h];
            q.offer(mid, node, v);
            let (near, far, plane2, near_ok, far_ok) = children(q, (node.axis(), node.key(node.axis())), lo, mid, hi);
            let child = |r: (usize, usize)| if r.0 == lo { 2 * h + 1 } else { 2 * h + 2 };
            if far_ok && far.0 < far.1 && plane2 <= v.bound() {
                stack[sp] = MaybeUninit::new((far.0, far.1, plane2, child(far)));
                sp += 1;
            }
            if !near_ok {
                break;
            }
            (lo, hi, h) = (near.0, near.1, child(near));
        }
        loop {
            if sp == 0 {
                return;
            }
            sp -= 1;
            // SAFETY: as in `search_range`.
            let (l, hh, plane2, n) = unsafe { stack[sp].assume_init() };
            if plane2 <= v.bound() {
                (lo, hi, h) = (l, hh, n);
                break;
            }
        }
    }
}
