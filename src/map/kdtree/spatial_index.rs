//! The 3D index of spatial-only queries ([`SpatialIndex`]): balanced 3D
//! kd-trees over the photons of each bounce class, each built on first
//! use, and how the traversal reads them.

use super::{search, Layout, PhotonTree, Query, Visitor, LEAF_SCAN, PAR_BUILD_MIN};
use crate::base::photon::Photon;
use std::cmp::Ordering;

/// A balanced 3D kd-tree over photon indices for spatial-only queries,
/// 16 bytes per photon: entry `j` of the implicit layout (same as the photon
/// tree's) holds the photon's position, and its index in the low 30 bits
/// of a u32 with the split axis (0 = x, 1 = y, 2 = z) in the top 2.
/// Subranges of at most 16 entries are left unsplit, sorted by index for
/// memory locality.
///
/// The index comes in parts, each built on first use: the direct photons
/// (bounce 0), and the indirect ones either in one part or in two (one
/// bounce, and two or more), as the query's [`IndirectSearch`] says. A query
/// searches the parts that hold its bounces, so frames whose direct light
/// comes from shadow rays, and the estimators that give direct, one-bounce
/// and later light a neighbourhood each, never visit (or index) the photons
/// they would reject. A process that uses one way of searching indirect
/// light holds at most 16 bytes per photon; one that uses both (a frame and
/// a cube from one `Renderer`) holds 16 more per indirect photon.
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

impl<S: AsRef<[Photon]>> PhotonTree<S> {
    /// The parts of the 3D index that spatial-only queries (`s_weight` = 0)
    /// for bounce counts in `bounces` (inclusive) use, in the order they are
    /// searched ([`Part::for_bounces`]). Each is built on first use
    /// (parallel, O(n log n), 16 bytes per photon; the result does not
    /// depend on the thread count). `None` above 2^30 photons, where those
    /// queries fall back to the 4D tree.
    pub fn spatial_index(&self, bounces: (u8, u8), indirect: IndirectSearch) -> Option<[Option<&SpatialIndex>; 3]> {
        let p = self.photons();
        if p.len() > INDEX_MASK as usize + 1 || self.paging.is_some() {
            return None;
        }
        Some(Part::for_bounces(bounces, indirect).map(|part| part.map(|part| self.part(part))))
    }

    /// One part, built (or read from the map file) on first use.
    fn part(&self, part: Part) -> &SpatialIndex {
        self.spatial[part as usize].get_or_init(|| match (&self.stored, part) {
            (Some(words), Part::Indirect) => SpatialIndex::from_words(self.photons(), words.words()),
            _ => SpatialIndex::build(self.photons(), part),
        })
    }

    /// The index part of the indirect photons (bounce ≥ 1), which frames,
    /// rtrace points and probes search, as the node words a map file stores (4
    /// bytes per entry: its positions are the photons'); built on the way
    /// if need be. `None` where spatial-only queries use the 4D tree.
    pub fn indirect_index_words(&self) -> Option<Vec<u32>> {
        if self.photons().len() > INDEX_MASK as usize + 1 || self.paging.is_some() {
            return None;
        }
        if let (None, Some(words)) = (self.spatial[Part::Indirect as usize].get(), &self.stored) {
            return Some(words.words().to_vec());
        }
        Some(self.part(Part::Indirect).nodes.iter().map(|e| e.node).collect())
    }

    /// Takes `words` ([`indirect_index_words`](Self::indirect_index_words)
    /// as a file stored them) as the indirect photons' index, read on first
    /// use instead of built. Refused, with the first bad entry, if a word
    /// names a photon beyond the map or an axis beyond z: queries then
    /// stay in bounds. Whether it is a 3D tree of exactly those photons is
    /// [`check_stored_index`](Self::check_stored_index)'s (`info`) to say.
    pub fn with_stored_index(mut self, words: StoredIndex) -> Result<Self, String> {
        let n = self.photons().len();
        if n > INDEX_MASK as usize + 1 || words.words().len() > n {
            return Err(format!("{} entries for {n} photons", words.words().len()));
        }
        let bad = words.words().iter().position(|&w| (w & INDEX_MASK) as usize >= n || w >> INDEX_BITS > 2);
        if let Some(k) = bad {
            let w = words.words()[k];
            return Err(format!("entry {k} names photon {} (axis {}) in a map of {n}", w & INDEX_MASK, w >> INDEX_BITS));
        }
        self.stored = Some(words);
        Ok(self)
    }

    /// Entries of the index part the map file stored, if it stored one.
    pub fn stored_index_len(&self) -> Option<usize> {
        self.stored.as_ref().map(|w| w.words().len())
    }

    /// Checks a stored index (if any) as [`check_order`](Self::check_order)
    /// checks the tree: a 3D kd-tree holding every indirect photon with a
    /// position once, and nothing else.
    pub fn check_stored_index(&self) -> Result<(), String> {
        match &self.stored {
            Some(words) => check_part(self.photons(), words.words(), Part::Indirect),
            None => Ok(()),
        }
    }

    /// Bytes held by the parts of the 3D index built so far.
    pub fn spatial_index_bytes(&self) -> usize {
        self.spatial.iter().filter_map(|part| part.get()).map(SpatialIndex::memory_bytes).sum()
    }

    /// A spatial-only search over the index parts for `bounces`.
    pub(super) fn spatial_search(&self, bounces: (u8, u8), indirect: IndirectSearch, q: &Query, v: &mut impl Visitor) {
        match self.spatial_index(bounces, indirect) {
            Some(parts) => {
                for index in parts.into_iter().flatten() {
                    search(&IndexLayout { photons: self.photons(), nodes: &index.nodes }, q, v);
                }
            }
            None => self.tree_search(q, v),
        }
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
            // 0..photons.len(), `from_words` only words that
            // `with_stored_index` checked against them, and the index is only
            // ever paired with those photons (the tree owns both).
            let p = unsafe { self.photons.get_unchecked(i as usize) };
            v.visit(i, d2, p);
        }
    }
}

/// An index part as a map file stores it: its node words, in layout order.
#[derive(Clone)]
pub struct StoredIndex(std::sync::Arc<dyn AsRef<[u32]> + Send + Sync>);

impl StoredIndex {
    pub fn new(words: std::sync::Arc<dyn AsRef<[u32]> + Send + Sync>) -> StoredIndex {
        StoredIndex(words)
    }

    fn words(&self) -> &[u32] {
        (*self.0).as_ref()
    }
}

impl std::fmt::Debug for StoredIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "StoredIndex({} entries)", self.words().len())
    }
}

/// Checks that `words` are a 3D kd-tree in the implicit layout over exactly
/// the photons `part` holds (with a position), each once.
fn check_part(photons: &[Photon], words: &[u32], part: Part) -> Result<(), String> {
    let mut seen = vec![false; photons.len()];
    let all = (f32::NEG_INFINITY, f32::INFINITY);
    check_range(photons, words, 0, [all; 3], part, &mut seen)?;
    let want = photons.iter().filter(|p| part.holds(p.bounce()) && !p.pos().is_nan()).count();
    if want != words.len() {
        return Err(format!("{} entries, but the map has {want} such photons", words.len()));
    }
    Ok(())
}

/// [`check_part`] on the subrange of `words` starting at entry `offset`,
/// within `bounds` (per axis, by value: the search compares values).
fn check_range(p: &[Photon], words: &[u32], offset: usize, bounds: [(f32, f32); 3], part: Part, seen: &mut [bool]) -> Result<(), String> {
    let mut take = |k: usize, w: u32| {
        let i = (w & INDEX_MASK) as usize;
        let ph = p.get(i).ok_or_else(|| format!("entry {k} names photon {i} of {}", p.len()))?;
        let x = ph.pos().to_array();
        if !(0..3).all(|a| x[a] >= bounds[a].0 && x[a] <= bounds[a].1) {
            return Err(format!("entry {k} (photon {i}) is out of 3D kd-tree order"));
        }
        if !part.holds(ph.bounce()) || std::mem::replace(&mut seen[i], true) {
            return Err(format!("entry {k} (photon {i}) is not an indirect photon, or is listed twice"));
        }
        Ok(())
    };
    if words.len() <= LEAF_SCAN {
        for (j, &w) in words.iter().enumerate() {
            take(offset + j, w)?;
            if w >> INDEX_BITS != 0 {
                return Err(format!("entry {} is in a leaf but carries a split axis", offset + j));
            }
        }
        return Ok(());
    }
    let mid = words.len() / 2;
    let (w, axis) = (words[mid], (words[mid] >> INDEX_BITS) as usize);
    take(offset + mid, w)?;
    if axis > 2 {
        return Err(format!("entry {} has split axis {axis}", offset + mid));
    }
    let split = p[(w & INDEX_MASK) as usize].key(axis);
    let (mut l, mut r) = (bounds, bounds);
    l[axis].1 = split;
    r[axis].0 = split;
    check_range(p, &words[..mid], offset, l, part, seen)?;
    check_range(p, &words[mid + 1..], offset + mid + 1, r, part, seen)
}

impl SpatialIndex {
    /// The index of the stored `words` (checked to be in bounds, see
    /// [`PhotonTree::with_stored_index`]): the positions gathered from
    /// `photons` on up to `rayon::current_num_threads()` scoped threads (as
    /// in [`build`](Self::build)).
    fn from_words(photons: &[Photon], words: &[u32]) -> SpatialIndex {
        let mut nodes = vec![Entry { x: [0.0; 3], node: 0 }; words.len()];
        let chunk = words.len().div_ceil(rayon::current_num_threads()).max(PAR_BUILD_MIN);
        let fill = move |dst: &mut [Entry], src: &[u32]| {
            for (e, &w) in dst.iter_mut().zip(src) {
                *e = Entry { x: photons[(w & INDEX_MASK) as usize].pos().to_array(), node: w };
            }
        };
        std::thread::scope(|sc| {
            let mut pieces = nodes.chunks_mut(chunk).zip(words.chunks(chunk));
            let last = pieces.next_back();
            for (dst, src) in pieces {
                sc.spawn(move || fill(dst, src));
            }
            if let Some((dst, src)) = last {
                fill(dst, src);
            }
        });
        SpatialIndex { nodes }
    }

    /// Builds the index of `photons` (at most 2^30 of them) on up to
    /// `rayon::current_num_threads()` scoped threads. Not rayon tasks: the
    /// build may start inside a rayon task that holds the tree's `OnceLock`,
    /// and a rayon join there could steal another query of the same tree
    /// and re-enter the lock.
    fn build(photons: &[Photon], part: Part) -> SpatialIndex {
        debug_assert!(photons.len() <= INDEX_MASK as usize + 1);
        // Selection runs on a packed copy of the positions: following
        // indices into the 28-byte records costs a cache miss per compare.
        let mut entries: Vec<Entry> = photons
            .iter()
            .enumerate()
            // A NaN position (a damaged map) is never within reach of a
            // search, and left out it keeps the selection's `<` a total order.
            .filter(|(_, p)| part.holds(p.bounce()) && !p.pos().is_nan())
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

/// How a search for all indirect light (bounces 1 and up) reads the index.
/// Either way it finds the same photons; the choice is the estimator's, so
/// that one command builds one set of parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IndirectSearch {
    /// One part of all indirect photons, which map files store: one tree
    /// to descend, and nothing to build after a load (frames, points,
    /// probes). A search of one bounce class skips the others' photons.
    #[default]
    Together,
    /// The one-bounce and the later parts, which binned estimates with a
    /// late part search apart: built after a load, then cheaper per search
    /// when there are many (cubes, and the steady frames of their exposure).
    ByBounce,
}

/// A part of the spatial index: the photons of one bounce class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Part {
    Direct = 0,
    OneBounce = 1,
    Late = 2,
    Indirect = 3,
}

impl Part {
    fn holds(self, bounce: u8) -> bool {
        match self {
            Part::Direct => bounce == 0,
            Part::OneBounce => bounce == 1,
            Part::Late => bounce >= 2,
            Part::Indirect => bounce >= 1,
        }
    }

    /// The parts holding bounce counts in `bounces` (inclusive). `Together`
    /// reads any indirect range from the one part of all indirect photons
    /// (the query's filter, which takes only its range, leaves the rest).
    pub(super) fn for_bounces((lo, hi): (u8, u8), indirect: IndirectSearch) -> [Option<Part>; 3] {
        let has = |a: u8, b: u8| lo <= b && a <= hi;
        if indirect == IndirectSearch::Together {
            return [has(0, 0).then_some(Part::Direct), has(1, u8::MAX).then_some(Part::Indirect), None];
        }
        [has(0, 0).then_some(Part::Direct), has(1, 1).then_some(Part::OneBounce), has(2, u8::MAX).then_some(Part::Late)]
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
    let mut grow = |e: &Entry| {
        for a in 0..3 {
            lo[a] = lo[a].min(e.x[a]);
            hi[a] = hi[a].max(e.x[a]);
        }
    };
    // Plain loops: `step_by` compiles to a slower one, and most levels scan every entry.
    if nodes.len() > 1024 {
        let stride = nodes.len() / 256;
        let mut i = 0;
        while i < nodes.len() {
            grow(&nodes[i]);
            i += stride;
        }
    } else {
        nodes.iter().for_each(grow);
    }
    let e: [f32; 3] = std::array::from_fn(|a| hi[a] - lo[a]);
    let axis = (1..3).fold(0, |best, a| if e[a] > e[best] { a } else { best });
    let mid = nodes.len() / 2;
    // Plain `<` per axis: positions are not NaN (see `build`), and `total_cmp`'s bit
    // twiddling per compare (with the axis read at run time) was a fifth of
    // the build. Selection only asks "less?", so ties need no Equal.
    fn select<const A: usize>(nodes: &mut [Entry], mid: usize) {
        nodes.select_nth_unstable_by(mid, |a, b| if a.x[A] < b.x[A] { Ordering::Less } else { Ordering::Greater });
    }
    match axis {
        0 => select::<0>(nodes, mid),
        1 => select::<1>(nodes, mid),
        _ => select::<2>(nodes, mid),
    }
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

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;

    #[test]
    fn spatial_index_is_a_3d_tree_independent_of_thread_count() {
        let tree = PhotonTree::build(pseudo_random_photons(100_000));
        let parts = [Part::Direct, Part::OneBounce, Part::Late, Part::Indirect];
        let build = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                parts.map(|part| {
                    let nodes = SpatialIndex::build(tree.photons(), part).nodes;
                    let pos = |e: &Entry| tree.photons()[(e.node & INDEX_MASK) as usize].pos().to_array();
                    assert!(nodes.iter().all(|e| e.x == pos(e)));
                    nodes.iter().map(|e| e.node).collect::<Vec<u32>>()
                })
            })
        };
        let built = build(1);
        assert!(built == build(3));
        // Each part is a 3D tree of exactly its bounce class, so each way of
        // searching (parts 0, 1, 2 or parts 0, 3) covers every photon once.
        for (words, part) in built.iter().zip(parts) {
            assert!(!words.is_empty());
            check_part(tree.photons(), words, part).unwrap();
        }
        for indirect in [IndirectSearch::Together, IndirectSearch::ByBounce] {
            let parts = tree.spatial_index((0, u8::MAX), indirect).unwrap();
            let bytes: usize = parts.iter().flatten().map(|p| p.memory_bytes()).sum();
            assert_eq!(bytes, 16 * tree.len());
        }
    }

    #[test]
    fn a_nan_position_neither_breaks_the_build_nor_is_found() {
        use super::super::{Budget, Neighbours};
        use glam::Vec3;
        let mut photons = pseudo_random_photons(5_000);
        let at = photons[0].pos();
        for p in photons.iter_mut().step_by(7) {
            *p = Photon::new(Vec3::new(f32::NAN, p.pos().y, p.pos().z), p.s(), [1.0; 3], Vec3::Z, 0, 2);
        }
        let tree = PhotonTree::build(photons);
        let nan = |i: u32| tree.photons()[i as usize].pos().x.is_nan();
        let nodes = SpatialIndex::build(tree.photons(), Part::Late).nodes;
        assert!(!nodes.is_empty() && !nodes.iter().any(|e| nan(e.node & INDEX_MASK)));
        let mut nb = Neighbours::with_capacity(64);
        tree.knn_spatial(at, (2, u8::MAX), IndirectSearch::Together, Budget { k: 64, max_dist2: f32::INFINITY }, |p| p.bounce() >= 2, &mut nb);
        // The 64 nearest of the others, as a brute force finds them.
        let mut want: Vec<f32> = tree.photons().iter().filter(|p| p.bounce() >= 2 && !p.pos().x.is_nan()).map(|p| (p.pos() - at).length_squared()).collect();
        want.sort_by(f32::total_cmp);
        let mut got: Vec<f32> = nb.iter().map(|(d2, _)| d2).collect();
        got.sort_by(f32::total_cmp);
        assert_eq!(got, want[..64]);
        assert!(nb.iter().all(|(_, i)| !nan(i)));
    }

    #[test]
    fn queries_search_the_parts_that_hold_their_bounces() {
        use IndirectSearch::*;
        use Part::*;
        for how in [Together, ByBounce] {
            assert_eq!(Part::for_bounces((0, 0), how), [Some(Direct), None, None]);
        }
        assert_eq!(Part::for_bounces((0, 1), ByBounce), [Some(Direct), Some(OneBounce), None]);
        assert_eq!(Part::for_bounces((1, 1), ByBounce), [None, Some(OneBounce), None]);
        assert_eq!(Part::for_bounces((1, 3), ByBounce), [None, Some(OneBounce), Some(Late)]);
        assert_eq!(Part::for_bounces((2, u8::MAX), ByBounce), [None, None, Some(Late)]);
        assert_eq!(Part::for_bounces((3, 5), ByBounce), [None, None, Some(Late)]);
        // Together: every indirect range from the one part (the map file's).
        for range in [(1, 1), (1, 3), (2, u8::MAX), (3, 5), (1, u8::MAX)] {
            assert_eq!(Part::for_bounces(range, Together), [None, Some(Indirect), None]);
        }
        assert_eq!(Part::for_bounces((0, 1), Together), [Some(Direct), Some(Indirect), None]);
        assert_eq!(Part::for_bounces((0, u8::MAX), Together), [Some(Direct), Some(Indirect), None]);
        assert_eq!(Part::for_bounces((0, u8::MAX), ByBounce), [Some(Direct), Some(OneBounce), Some(Late)]);
        assert_eq!(Part::for_bounces((1, u8::MAX), ByBounce), [None, Some(OneBounce), Some(Late)]);
    }
}
