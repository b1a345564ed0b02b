//! The radius query ([`PhotonTree::within`]): every photon within a
//! distance in any [`Metric`], handed to a callback.

use super::{Metric, PhotonTree, Query, Visitor};
use crate::base::photon::Photon;
use glam::Vec3;

pub(super) struct Within<A, F> {
    pub(super) r2: f32,
    pub(super) accept: A,
    pub(super) f: F,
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
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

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
    }
}
