//! The k-nearest query in any [`Metric`] ([`PhotonTree::knn`]), its result
//! heap [`Neighbours`] (shared with the spatial and the window kNN) and the
//! visitor that fills it.

use super::{Metric, PhotonTree, Query, Visitor};
use crate::base::photon::Photon;
use glam::Vec3;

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
    pub(super) heap: Vec<(f32, u32)>,
    k: usize,
    pub(super) hints: [Option<Hint>; 3],
    /// Scratch of the binned estimates (their spread photons' running sums).
    pub(crate) spread: Vec<[f32; 3]>,
    /// Scratch of the single-time estimates: the neighbours' sort keys
    /// (arrival time bits << 32 | position in `arrivals`) and, per
    /// neighbour, (arrival time in s, photon index, dist²).
    pub(crate) timed: Vec<u64>,
    pub(crate) arrivals: Vec<(f64, u32, f32)>,
}

/// A previous spatial query: its point, N-th distance and settings.
#[derive(Clone, Copy, Debug)]
pub(super) struct Hint {
    pub(super) x: Vec3,
    pub(super) r: f32,
    pub(super) k: usize,
    pub(super) bounces: (u8, u8),
}

impl Neighbours {
    pub fn with_capacity(k: usize) -> Self {
        Neighbours {
            heap: Vec::with_capacity(k),
            k,
            hints: [None; 3],
            spread: Vec::new(),
            timed: Vec::new(),
            arrivals: Vec::new(),
        }
    }

    /// Drops the remembered queries, so the next ones do not depend on
    /// what this scratch was used for before.
    pub fn forget(&mut self) {
        self.hints = [None; 3];
    }

    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// The number of neighbours the last search asked for.
    pub fn k(&self) -> usize {
        self.k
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

    pub(super) fn reset(&mut self, k: usize) {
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

pub(super) struct Knn<'a, F> {
    pub(super) out: &'a mut Neighbours,
    pub(super) max_dist2: f32,
    pub(super) accept: F,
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

/// How far a k-nearest search goes: the `k` nearest, none beyond `max_dist2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    pub k: usize,
    pub max_dist2: f32,
}

impl<S: AsRef<[Photon]>> PhotonTree<S> {
    /// The `k` nearest photons in `metric` with `dist² <= max_dist2` and
    /// `accept(photon)`, replacing the contents of `out`.
    pub fn knn(
        &self,
        x: Vec3,
        s: f32,
        metric: Metric,
        budget: Budget,
        accept: impl Fn(&Photon) -> bool,
        out: &mut Neighbours,
    ) {
        let Budget { k, max_dist2 } = budget;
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
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn knn_matches_brute_force(
            ps in photons(), q in key(), k in 0usize..30, r2 in radius2(),
            w in prop::sample::select(vec![0.0f32, 0.3, 1.0, 4.0]),
            build_w in prop::sample::select(vec![0.0f32, 1.0]),
            kind in 0u8..3,
        ) {
            let tree = PhotonTree::build_with_s_weight(ps, build_w);
            prop_assert_eq!(tree.check_order(), Ok(()));
            let ok = filter(kind, q);
            let mut out = Neighbours::with_capacity(4);
            tree.knn(Vec3::new(q[0], q[1], q[2]), q[3], Metric { s_weight: w }, Budget { k, max_dist2: r2 }, &ok, &mut out);
            // w = 0 went through the spatial index.
            prop_assert_eq!(tree.spatial[3].get().is_some(), w == 0.0 && k > 0);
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
    }

    #[test]
    fn empty_and_single_photon_trees() {
        let mut out = Neighbours::with_capacity(5);
        let t = PhotonTree::build(Vec::new());
        t.knn(
            Vec3::ZERO,
            0.0,
            Metric::ISOTROPIC,
            Budget { k: 5, max_dist2: f32::INFINITY },
            |_| true,
            &mut out,
        );
        assert!(out.is_empty());
        let t = PhotonTree::build(vec![photon([1.0, 0.0, 0.0, 2.0], 1)]);
        t.knn(
            Vec3::ZERO,
            0.0,
            Metric::ISOTROPIC,
            Budget { k: 5, max_dist2: f32::INFINITY },
            |_| true,
            &mut out,
        );
        assert_eq!(out.iter().collect::<Vec<_>>(), vec![(5.0, 0)]);
        t.knn(
            Vec3::ZERO,
            0.0,
            Metric::SPATIAL,
            Budget { k: 5, max_dist2: f32::INFINITY },
            |_| true,
            &mut out,
        );
        assert_eq!(out.iter().collect::<Vec<_>>(), vec![(1.0, 0)]);
    }
}
