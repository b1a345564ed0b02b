//! The k-nearest query in 3D within a path-length window
//! ([`PhotonTree::knn_window`]), on the 4D tree, whose s splits cull on the
//! window.

use super::knn::{Budget, Knn, Neighbours};
use super::{PhotonTree, Query};
use crate::base::photon::Photon;
use glam::Vec3;

impl<S: AsRef<[Photon]>> PhotonTree<S> {
    /// The `k` nearest photons in 3D among those with `s_lo <= s_p <= s_hi`
    /// (a path-length window), `dist² <= max_dist2` and `accept(photon)`.
    pub fn knn_window(
        &self,
        x: Vec3,
        s_lo: f32,
        s_hi: f32,
        budget: Budget,
        accept: impl Fn(&Photon) -> bool,
        out: &mut Neighbours,
    ) {
        let Budget { k, max_dist2 } = budget;
        out.reset(k);
        if k > 0 {
            let q = Query::new(x, 0.0, 0.0, Some((s_lo, s_hi)));
            // The 4D tree: only its s splits can cull on the window.
            self.tree_search(
                &q,
                &mut Knn {
                    out,
                    max_dist2,
                    accept,
                },
            );
        }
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
        fn knn_window_matches_brute_force(
            ps in photons(), q in key(), k in 1usize..30, r2 in radius2(),
            a in coord(), width in prop_oneof![Just(0.0f32), 0.0f32..3.0],
            kind in 0u8..3,
        ) {
            let tree = PhotonTree::build(ps);
            let (lo, hi) = (a, a + width);
            let ok = filter(kind, q);
            let mut out = Neighbours::with_capacity(k);
            tree.knn_window(Vec3::new(q[0], q[1], q[2]), lo, hi, Budget { k, max_dist2: r2 }, &ok, &mut out);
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
}
