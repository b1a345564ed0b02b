//! Building a [`PhotonTree`]: the split axis of each subrange from bounds
//! handed down by its parent, the median put in place by
//! [`select_median`], both halves in parallel (the result depends only on
//! the input order); the normalising s weight; and
//! [`PhotonTree::check_order`], which checks the result (or a loaded file)
//! against the kd-tree invariant.

use super::select::select_median;
use super::{PhotonTree, LEAF_SCAN, PAR_BUILD_MIN};
use crate::base::photon::Photon;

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

/// Builds `p` in place as the subtree whose keys lie within `lo..=hi`, as
/// [`PhotonTree::build`] builds each subrange (the external build of
/// `map::external` hands its blocks here with the bounds of their place in
/// the whole tree). `lo`/`hi` and `s_weight` are [`key_bounds`] and
/// [`s_weight_of_bounds`] of the whole map, narrowed by the splits above.
pub fn build_range_within(p: &mut [Photon], s_weight: f32, lo: [f32; 4], hi: [f32; 4]) {
    build_range(p, s_weight.abs(), lo, hi)
}

/// The normalising s weight of key bounds `lo..hi` (NaN keys left out of
/// them), as [`PhotonTree::build`] takes it from all its photons' bounds.
pub fn bounds_and_s_weight(lo: [f32; 4], hi: [f32; 4]) -> f32 {
    s_weight_of_bounds(lo, hi)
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

impl<S: AsRef<[Photon]>> PhotonTree<S> {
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

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use crate::map::kdtree::{Budget, Metric, Neighbours};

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
                Budget { k: 50, max_dist2: 400.0 },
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
            tree.knn_window(qp.pos(), lo, hi, Budget { k: 50, max_dist2: f32::INFINITY }, |_| true, &mut out);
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
}
