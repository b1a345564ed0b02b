//! Pure-Rust bounding volume hierarchy: binned SAH build and f32 traversal.
//!
//! * Build: 16 centroid bins per axis on every node, surface area heuristic
//!   with traversal cost 1 and intersection cost 1 per primitive, leaves of
//!   at most [`MAX_LEAF`] primitives (larger only when primitives cannot be
//!   separated or the tree reaches [`MAX_DEPTH`]). Subtrees above
//!   [`PARALLEL_MIN`] primitives are built in parallel with rayon.
//! * Layout: a flat array of 32-byte nodes in depth-first order; an interior
//!   node's first child follows it, the second is at `first`; primitives are
//!   reordered so each leaf owns a contiguous range.
//! * Traversal: both children's boxes are tested and the nearer one visited
//!   first; boxes use the conservative slab test of Ize (2013) so that the
//!   watertight triangle test is not undone by rounding at box faces.
//!   `occluded` stops at the first hit.

use super::shapes::{PreparedRay, Primitive};
use super::{Hit, Intersector, Ray};
use glam::{Vec3, Vec3A, Vec4};

/// Leaf size limit in primitives.
pub const MAX_LEAF: usize = 8;
/// Depth at which nodes become leaves regardless of size (bounds the traversal stack).
pub const MAX_DEPTH: usize = 60;
/// Subtrees with more primitives than this are built on separate rayon tasks.
pub const PARALLEL_MIN: usize = 4096;
const BINS: usize = 16;
/// 1 + 2γ₃ (Ize 2013): widens the slab interval by its worst rounding error.
const SLAB_EPS: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Bounds with the child/primitive index and the primitive count stored as
/// bits in the spare `w` lanes, so a node is two aligned SIMD loads.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    /// `w`: interior, index of the second child; leaf, first primitive.
    lo: Vec4,
    /// `w`: 0 for interior nodes, else the number of primitives.
    hi: Vec4,
}

impl Node {
    fn new(b: &Aabb, first: u32, count: u32) -> Self {
        Node {
            lo: b.lo.extend(f32::from_bits(first)),
            hi: b.hi.extend(f32::from_bits(count)),
        }
    }
    #[inline(always)]
    fn first(&self) -> u32 {
        self.lo.w.to_bits()
    }
    #[inline(always)]
    fn count(&self) -> u32 {
        self.hi.w.to_bits()
    }
}

const _: () = assert!(std::mem::size_of::<Node>() == 32);

/// Bounding box with the usual helpers.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: Vec3::INFINITY,
        hi: Vec3::NEG_INFINITY,
    };
    fn grow(&mut self, b: &Aabb) {
        self.lo = self.lo.min(b.lo);
        self.hi = self.hi.max(b.hi);
    }
    fn grow_point(&mut self, p: Vec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    fn half_area(&self) -> f32 {
        let e = (self.hi - self.lo).max(Vec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

#[derive(Clone, Copy)]
struct BuildPrim {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

/// A hierarchy over boxes: the nodes, and the input indices of the boxes in
/// leaf order (a leaf's `first..first + count` indexes `order`). The
/// primitive BVH and the top level of instanced geometry both use it.
pub(crate) struct BoxTree {
    nodes: Vec<Node>,
    pub order: Vec<u32>,
}

impl BoxTree {
    /// Builds the tree; boxes that are empty or not finite are dropped.
    pub fn new(boxes: impl Iterator<Item = (Vec3, Vec3)>) -> Self {
        let mut items: Vec<BuildPrim> = boxes
            .enumerate()
            .filter(|(_, (lo, hi))| lo.is_finite() && hi.is_finite() && lo.cmple(*hi).all())
            .map(|(i, (lo, hi))| BuildPrim { bounds: Aabb { lo, hi }, centroid: (lo + hi) * 0.5, index: i as u32 })
            .collect();
        if items.is_empty() {
            return BoxTree { nodes: Vec::new(), order: Vec::new() };
        }
        let nodes = build_node(&mut items, 0, 0);
        BoxTree { nodes, order: items.iter().map(|b| b.index).collect() }
    }

    /// True if `hit(leaf range, tmax)` holds for a leaf the ray reaches
    /// (stops at the first).
    pub fn any(&self, r: &PreparedRay, tmax: f32, mut hit: impl FnMut(std::ops::Range<usize>, f32) -> bool) -> bool {
        let mut found = false;
        self.traverse(r, tmax, |range, t| {
            found = hit(range, t);
            if found {
                -1.0
            } else {
                t
            }
        });
        found
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>() + self.order.len() * 4
    }

    /// Visits leaves front to back, calling `leaf(range, tmax) -> new tmax`;
    /// returns early when `leaf` returns a negative value (any-hit).
    #[inline(always)]
    pub fn traverse(
        &self,
        r: &PreparedRay,
        mut tmax: f32,
        mut leaf: impl FnMut(std::ops::Range<usize>, f32) -> f32,
    ) {
        if self.nodes.is_empty() || slab(&self.nodes[0], r, tmax).is_none() {
            return;
        }
        // Left uninitialised: zeroing it was a memset per ray (1.3 % of mkpmap).
        let mut stack = [std::mem::MaybeUninit::<(u32, f32)>::uninit(); MAX_DEPTH + 4];
        let mut sp = 0;
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.count() > 0 {
                let first = n.first() as usize;
                tmax = leaf(first..first + n.count() as usize, tmax);
                if tmax < 0.0 {
                    return;
                }
            } else {
                let (a, b) = (node + 1, n.first() as usize);
                let ta = slab(&self.nodes[a], r, tmax);
                let tb = slab(&self.nodes[b], r, tmax);
                match (ta, tb) {
                    (Some(ta), Some(tb)) => {
                        let (near, far, tfar) = if ta <= tb { (a, b, tb) } else { (b, a, ta) };
                        stack[sp] = std::mem::MaybeUninit::new((far as u32, tfar));
                        sp += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node that may still hold something nearer than tmax.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                // SAFETY: every entry below the old sp was written by a push.
                let (nd, tn) = unsafe { stack[sp].assume_init() };
                if tn <= tmax {
                    node = nd as usize;
                    break;
                }
            }
        }
    }
}

/// A BVH over primitives, each tagged with the index of its scene surface.
pub struct Bvh {
    tree: BoxTree,
    prims: Vec<Primitive>,
    surfaces: Vec<u32>,
}

impl Bvh {
    /// Builds the hierarchy; primitives with empty or non-finite bounds are dropped.
    pub fn new(input: Vec<(Primitive, u32)>) -> Self {
        let mut tree = BoxTree::new(input.iter().map(|(p, _)| p.bounds()));
        let prims = tree.order.iter().map(|&i| input[i as usize].0).collect();
        let surfaces = tree.order.iter().map(|&i| input[i as usize].1).collect();
        // The primitives are in leaf order now: the order itself is not needed.
        tree.order = Vec::new();
        Bvh { tree, prims, surfaces }
    }

    /// Number of primitives (triangles and analytic shapes) in the hierarchy.
    pub fn len(&self) -> usize {
        self.prims.len()
    }

    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    /// Bytes held (nodes, primitives, their surfaces).
    pub fn bytes(&self) -> usize {
        self.tree.bytes() + self.prims.len() * (std::mem::size_of::<Primitive>() + 4)
    }

    #[inline(always)]
    fn traverse(&self, r: &PreparedRay, tmax: f32, leaf: impl FnMut(std::ops::Range<usize>, f32) -> f32) {
        self.tree.traverse(r, tmax, leaf)
    }
}

/// Entry distance of the ray into the node's box within `[0, tmax]`, if any.
#[inline(always)]
fn slab(n: &Node, r: &PreparedRay, tmax: f32) -> Option<f32> {
    // Vec3A ignores the `w` lanes that hold the indices.
    let lo = (Vec3A::from_vec4(n.lo) - r.o_a) * r.inv_d;
    let hi = (Vec3A::from_vec4(n.hi) - r.o_a) * r.inv_d;
    // Clamping in SIMD avoids the NaN fix-ups of scalar f32::min/max.
    let t0 = lo.min(hi).max(Vec3A::ZERO).max_element();
    let t1 = (lo.max(hi) * SLAB_EPS)
        .min(Vec3A::splat(tmax))
        .min_element();
    (t0 <= t1).then_some(t0)
}

impl Intersector for Bvh {
    fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit> {
        let r = PreparedRay::new(ray);
        let mut best = usize::MAX;
        let mut best_t = tmax;
        self.traverse(&r, tmax, |range, mut t| {
            for i in range {
                if let Some(th) = self.prims[i].intersect(&r, t) {
                    t = th;
                    best = i;
                }
            }
            best_t = t;
            t
        });
        (best != usize::MAX).then(|| {
            Hit::new(best_t, self.prims[best].surface_at(&r, best_t), self.surfaces[best])
        })
    }

    fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        let r = PreparedRay::new(ray);
        self.tree.any(&r, tmax, |range, t| self.prims[range].iter().any(|p| p.intersect(&r, t).is_some()))
    }

    fn backend(&self) -> &'static str {
        "bvh"
    }
}

/// Builds the subtree over `items` (which start at primitive `base`), returning
/// its nodes in depth-first order with indices relative to the subtree root.
fn build_node(items: &mut [BuildPrim], base: usize, depth: usize) -> Vec<Node> {
    let mut bounds = Aabb::EMPTY;
    let mut cbounds = Aabb::EMPTY;
    for it in items.iter() {
        bounds.grow(&it.bounds);
        cbounds.grow_point(it.centroid);
    }
    let leaf = |count: usize| Node::new(&bounds, base as u32, count as u32);
    let n = items.len();
    if n == 1 || depth >= MAX_DEPTH {
        return vec![leaf(n)];
    }
    let mid = match best_split(items, &bounds, &cbounds) {
        Some((axis, pos)) => partition(items, |c| c[axis] < pos),
        None if n <= MAX_LEAF => return vec![leaf(n)],
        // Inseparable centroids but too many primitives: split the list in half.
        None => n / 2,
    };
    let (left_items, right_items) = items.split_at_mut(mid);
    let (left, right) = if n > PARALLEL_MIN {
        rayon::join(
            || build_node(left_items, base, depth + 1),
            || build_node(right_items, base + mid, depth + 1),
        )
    } else {
        (
            build_node(left_items, base, depth + 1),
            build_node(right_items, base + mid, depth + 1),
        )
    };
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    let right_root = 1 + left.len();
    nodes.push(Node::new(&bounds, right_root as u32, 0));
    let shift = |nd: Node, by: usize| {
        if nd.count() == 0 {
            Node {
                lo: nd
                    .lo
                    .truncate()
                    .extend(f32::from_bits(nd.first() + by as u32)),
                hi: nd.hi,
            }
        } else {
            nd
        }
    };
    nodes.extend(left.into_iter().map(|nd| shift(nd, 1)));
    nodes.extend(right.into_iter().map(|nd| shift(nd, right_root)));
    nodes
}

/// Best SAH split `(axis, centroid position)` if splitting beats a leaf (or
/// the node is too big to be one); `None` if the centroids cannot be separated.
fn best_split(items: &[BuildPrim], bounds: &Aabb, cbounds: &Aabb) -> Option<(usize, f32)> {
    let n = items.len();
    let extent = cbounds.hi - cbounds.lo;
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        // Also skips NaN extents.
        if extent[axis].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        let scale = BINS as f32 / extent[axis];
        let bin_of = |c: Vec3| (((c[axis] - cbounds.lo[axis]) * scale) as usize).min(BINS - 1);
        let mut bins = [(Aabb::EMPTY, 0u32); BINS];
        for it in items {
            let b = &mut bins[bin_of(it.centroid)];
            b.0.grow(&it.bounds);
            b.1 += 1;
        }
        // Sweep from the right to get suffix costs, then from the left.
        let mut right_cost = [0f32; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0u32);
        for i in (1..BINS).rev() {
            acc.grow(&bins[i].0);
            cnt += bins[i].1;
            right_cost[i] = if cnt > 0 {
                acc.half_area() * cnt as f32
            } else {
                0.0
            };
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0u32);
        for i in 0..BINS - 1 {
            acc.grow(&bins[i].0);
            cnt += bins[i].1;
            if cnt == 0 || cnt as usize == n {
                continue;
            }
            let cost = acc.half_area() * cnt as f32 + right_cost[i + 1];
            if best.is_none_or(|(c, _, _)| cost < c) {
                let pos = cbounds.lo[axis] + (i + 1) as f32 / scale;
                best = Some((cost, axis, pos));
            }
        }
    }
    let (cost, axis, pos) = best?;
    // Leaf cost n·A vs traversal 1·A plus the children's cost.
    let area = bounds.half_area();
    if n <= MAX_LEAF && n as f32 * area <= area + cost {
        return None;
    }
    Some((axis, pos))
}

/// Moves items whose centroid satisfies `left` to the front; returns how many.
/// Falls back to a half split if rounding put everything on one side.
fn partition(items: &mut [BuildPrim], left: impl Fn(Vec3) -> bool) -> usize {
    let mut i = 0;
    for j in 0..items.len() {
        if left(items[j].centroid) {
            items.swap(i, j);
            i += 1;
        }
    }
    if i == 0 || i == items.len() {
        items.len() / 2
    } else {
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(prims: &[(Primitive, u32)], ray: &Ray, tmax: f32) -> Option<(f32, u32)> {
        let r = PreparedRay::new(ray);
        let mut best: Option<(f32, u32)> = None;
        for (p, s) in prims {
            if let Some(t) = p.intersect(&r, best.map_or(tmax, |b| b.0)) {
                best = Some((t, *s));
            }
        }
        best
    }

    fn v3() -> impl Strategy<Value = Vec3> {
        (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn bvh_matches_brute_force(
            tris in prop::collection::vec((v3(), v3(), v3()), 1..300),
            spheres in prop::collection::vec((v3(), 0.1f32..2.0, any::<bool>()), 0..10),
            rays in prop::collection::vec((v3(), v3()), 50),
        ) {
            let mut prims: Vec<Primitive> = tris.iter().map(|(a, b, c)| Primitive::Triangle([*a, *b, *c])).collect();
            prims.extend(spheres.iter().map(|&(center, radius, inward)| Primitive::Sphere { center, radius, inward }));
            let prims: Vec<(Primitive, u32)> = prims.into_iter().enumerate().map(|(i, p)| (p, i as u32)).collect();
            let bvh = Bvh::new(prims.clone());
            for (o, d) in rays {
                if d.length() < 1e-3 { continue; }
                let ray = Ray::new(o, d.normalize());
                let expect = brute(&prims, &ray, f32::INFINITY);
                let got = bvh.intersect(&ray, f32::INFINITY);
                match (expect, got) {
                    (None, None) => {}
                    (Some((t, s)), Some(h)) => {
                        prop_assert_eq!(h.t, t);
                        // Equal t with different surfaces happens only on shared points.
                        if h.surface != s {
                            let other = prims[h.surface as usize].0;
                            prop_assert_eq!(other.intersect(&PreparedRay::new(&ray), f32::INFINITY), Some(t));
                        }
                    }
                    (e, g) => prop_assert!(false, "brute {:?} vs bvh {:?}", e, g.map(|h| (h.t, h.surface))),
                }
                prop_assert_eq!(bvh.occluded(&ray, f32::INFINITY), expect.is_some());
                if let Some((t, _)) = expect {
                    // Shadow rays just short of the first hit see nothing.
                    let short = brute(&prims, &ray, t * 0.999).is_some();
                    prop_assert_eq!(bvh.occluded(&ray, t * 0.999), short);
                }
            }
        }
    }

    #[test]
    fn empty_bvh_misses() {
        let bvh = Bvh::new(Vec::new());
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert!(bvh.intersect(&ray, f32::INFINITY).is_none());
        assert!(!bvh.occluded(&ray, f32::INFINITY));
    }

    #[test]
    fn many_identical_triangles_build_and_hit() {
        // Inseparable centroids must not recurse forever or overflow the stack.
        let tri = Primitive::Triangle([
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]);
        let bvh = Bvh::new((0..1000).map(|i| (tri, i)).collect());
        let hit = bvh
            .intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z), f32::INFINITY)
            .expect("hit");
        assert!((hit.t - 5.0).abs() < 1e-6);
        assert_eq!(hit.n, Vec3::Z);
    }
}
