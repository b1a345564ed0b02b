//! The spatial-only k-nearest query ([`PhotonTree::knn_spatial`]) over the
//! parts of the 3D index for a bounce range, starting from the previous
//! query's radius when it is near.

use super::knn::{Budget, Hint, Knn, Neighbours};
use super::within::Within;
use super::{IndirectSearch, PhotonTree, Query};
use crate::base::photon::Photon;
use glam::Vec3;

impl<S: AsRef<[Photon]>> PhotonTree<S> {
    /// The `k` nearest photons in 3D with `dist² <= max_dist2` and
    /// `accept(photon)`, where `accept` takes only bounce counts in the
    /// inclusive range `bounces` (a promise that lets the search skip the
    /// direct or the indirect photons altogether), over the index parts
    /// `indirect` chooses.
    pub fn knn_spatial(
        &self,
        x: Vec3,
        bounces: (u8, u8),
        indirect: IndirectSearch,
        budget: Budget,
        accept: impl Fn(&Photon) -> bool,
        out: &mut Neighbours,
    ) {
        let Budget { k, max_dist2 } = budget;
        let slot = match bounces { (0, 0) => 0, (0 | 1, _) => 1, _ => 2 };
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
            self.spatial_search(bounces, indirect, &q, &mut v);
            let h = &mut out.heap;
            if h.len() >= k {
                h.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
                h.truncate(k);
                h.swap(0, k - 1); // `max_dist2` reads the farthest at the root
            } else if let Some(far) = (0..h.len()).max_by(|&a, &b| h[a].0.total_cmp(&h[b].0)) {
                // Fewer than k, in visiting order: the farthest to the root too,
                // as the heap of a search without a hint has it.
                h.swap(0, far);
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
        self.spatial_search(bounces, indirect, &q, &mut v);
        remember(out);
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn knn_spatial_matches_brute_force(
            ps in photons(), q in key(), k in 0usize..30, r2 in radius2(),
            bounces in prop::sample::select(vec![(0u8, 0u8), (1, u8::MAX), (0, u8::MAX), (2, 2)]),
            step in [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0],
            kind in 0u8..3,
            indirect in prop::sample::select(vec![IndirectSearch::Together, IndirectSearch::ByBounce]),
        ) {
            let tree = PhotonTree::build(ps);
            let mut out = Neighbours::with_capacity(4);
            // The second query starts from the first one's radius (the hint),
            // with a filter of its own when it depends on the query point.
            for q in [q, [q[0] + step[0], q[1] + step[1], q[2] + step[2], q[3]]] {
                let f = filter(kind, q);
                let ok = |p: &Photon| (bounces.0..=bounces.1).contains(&p.bounce()) && f(p);
                tree.knn_spatial(Vec3::new(q[0], q[1], q[2]), bounces, indirect, Budget { k, max_dist2: r2 }, ok, &mut out);
                let mut want = sorted(tree.photons().iter().filter(|p| ok(p))
                    .map(|p| ref_dist2(p, q, 0.0)).filter(|&d| d <= r2).collect());
                want.truncate(k);
                prop_assert_eq!(sorted(out.iter().map(|e| e.0).collect()), want);
                // The farthest found at the root, hint or not (frames take it as an estimate's reach).
                prop_assert_eq!(out.max_dist2(), out.iter().map(|e| e.0).fold(0.0, f32::max));
            }
        }
    }
}
