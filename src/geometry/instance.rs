//! Two-level acceleration for instanced geometry (Radiance's `instance`).
//!
//! * Object level: one [`Bvh`] per distinct object (`Scene::objects`), over
//!   its surfaces in its own coordinates, built once however many instances
//!   place it.
//! * Top level: a [`BoxTree`] over the instances' world boxes (the object's
//!   box, its 8 corners transformed), beside the BVH of the scene's own
//!   surfaces.
//! * A ray meeting an instance's box is taken into object space by the
//!   inverse transform (`o' = M⁻¹o`, `d' = M⁻¹d`; the ray parameter `t` is
//!   the same in both spaces, so hits compare directly); a hit comes back
//!   with its point, normal and tangent mapped by `M` (normals by the
//!   rotation: Radiance's transforms keep angles) and its surface index
//!   moved to the instance's block (see [`crate::scene::instance`]).
//!
//! Memory per instance: one [`Placed`] (two 48-byte affine maps and two
//! indices, 104 bytes) plus its share of the top tree (about two 32-byte
//! nodes and a 4-byte index): about 170 bytes, whatever the object's size.
//!
//! An object surface is in the object's BVH when `include` accepts it for
//! any of the object's blocks: a block whose modifier makes the whole
//! object transparent (an `antimatter` instance modifier) still blocks rays
//! where another block of the same octree does not.

use super::bvh::{BoxTree, Bvh};
use super::shapes::{self, PreparedRay};
use super::{Hit, Intersector, Ray};
use crate::scene::mesh::VertexAttrs;
use crate::scene::{Scene, Shape};
use glam::{Affine3A, DAffine3, DVec3, Vec3};

/// One instance: its maps between object and world, its object, and the
/// first hit index of its block.
pub(crate) struct Placed {
    to_local: Affine3A,
    to_world: Affine3A,
    object: u32,
    base: u32,
}

/// The BVH of object `k` in its own coordinates (surface ids local), over
/// the surfaces `include` accepts for any of its blocks.
pub fn object_bvh(scene: &Scene, k: usize, include: &dyn Fn(usize) -> bool) -> Bvh {
    let base = scene.surfaces.len();
    let firsts: Vec<usize> = scene.blocks.iter().filter(|b| b.object as usize == k).map(|b| base + b.first as usize).collect();
    let mut prims = Vec::new();
    let mut tmp = Vec::new();
    for (j, s) in scene.objects[k].surfaces.iter().enumerate() {
        if matches!(s.shape, Shape::Source { .. }) || !firsts.iter().any(|f| include(f + j)) {
            continue;
        }
        tmp.clear();
        shapes::primitives(&s.shape, &mut tmp);
        prims.extend(tmp.iter().map(|p| (*p, j as u32)));
    }
    Bvh::new(prims)
}

/// The scene's own surfaces plus placed objects.
pub struct Instanced {
    own: Bvh,
    objects: Vec<Bvh>,
    /// Per object, its surfaces' vertex normals and (u, v) (empty: none).
    vertices: Vec<Vec<Option<VertexAttrs>>>,
    placed: Vec<Placed>,
    tree: BoxTree,
}

impl Instanced {
    /// Builds both levels; `own` is the BVH of the scene's own surfaces and
    /// `include` filters hit indices (see [`super::build`]).
    pub fn new(scene: &Scene, own: Bvh, include: &dyn Fn(usize) -> bool) -> Self {
        let base = scene.surfaces.len();
        let objects: Vec<Bvh> = (0..scene.objects.len()).map(|k| object_bvh(scene, k, include)).collect();
        let bounds: Vec<Option<(Vec3, Vec3)>> = scene.objects.iter().map(|o| o.bounds()).collect();
        let mut placed = Vec::with_capacity(scene.instances.len());
        let mut boxes = Vec::with_capacity(scene.instances.len());
        for inst in &scene.instances {
            let m = &inst.xform.m;
            let row = |i: usize| DVec3::new(m[i][0], m[i][1], m[i][2]);
            // Row-vector convention: rows 0-2 are the images of the axes, row 3 the translation.
            let world = DAffine3::from_cols(row(0), row(1), row(2), row(3));
            placed.push(Placed {
                to_local: world.inverse().as_affine3a(),
                to_world: world.as_affine3a(),
                object: inst.object,
                base: (base + scene.blocks[inst.block as usize].first as usize) as u32,
            });
            boxes.push(bounds[inst.object as usize].map_or((Vec3::NAN, Vec3::NAN), |(lo, hi)| {
                (0..8).fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), k| {
                    let c = Vec3::new([lo.x, hi.x][k & 1], [lo.y, hi.y][(k >> 1) & 1], [lo.z, hi.z][k >> 2]);
                    let w = world.transform_point3(c.as_dvec3()).as_vec3();
                    (a.min(w), b.max(w))
                })
            }));
        }
        let vertices = scene.objects.iter().map(|o| o.vertices.clone()).collect();
        Instanced { own, objects, vertices, placed, tree: BoxTree::new(boxes.into_iter()) }
    }

    /// Bytes held by the instance level (placements and top tree), and by the objects' BVHs.
    pub fn bytes(&self) -> (usize, usize) {
        let top = self.placed.len() * std::mem::size_of::<Placed>() + self.tree.bytes();
        (top, self.objects.iter().map(Bvh::bytes).sum())
    }

    /// The ray in instance `k`'s object space.
    #[inline]
    fn local_ray(&self, k: usize, ray: &Ray) -> Ray {
        let pl = &self.placed[k];
        Ray::new(pl.to_local.transform_point3(ray.o), pl.to_local.transform_vector3(ray.d))
    }
}

impl Intersector for Instanced {
    fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit> {
        let best = self.own.intersect(ray, tmax);
        let r = PreparedRay::new(ray);
        // The nearest object-space hit and its instance; mapped to the world once, at the end.
        let mut local: Option<(Hit, usize)> = None;
        self.tree.traverse(&r, best.map_or(tmax, |h| h.t), |range, mut t| {
            for &k in &self.tree.order[range] {
                let pl = &self.placed[k as usize];
                if let Some(h) = self.objects[pl.object as usize].intersect(&self.local_ray(k as usize, ray), t) {
                    t = h.t;
                    local = Some((h, k as usize));
                }
            }
            t
        });
        let Some((h, k)) = local else { return best };
        let pl = &self.placed[k];
        let m = pl.to_world.matrix3;
        let n = (m * h.n).normalize();
        // A mesh triangle's vertex normals and (u, v), interpolated in its own space.
        let attrs = self.vertices[pl.object as usize].get(h.surface as usize).and_then(Option::as_ref);
        let (ns, uv) = attrs.map_or((None, None), |a| a.at(h.p));
        Some(Hit {
            t: h.t,
            p: pl.to_world.transform_point3(h.p),
            n,
            ns: ns.map_or(n, |v| (m * v).normalize()),
            uv: uv.unwrap_or(h.uv),
            tangent: m * h.tangent,
            surface: pl.base + h.surface,
        })
    }

    fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        if self.own.occluded(ray, tmax) {
            return true;
        }
        let r = PreparedRay::new(ray);
        self.tree.any(&r, tmax, |range, t| {
            self.tree.order[range].iter().any(|&k| {
                let pl = &self.placed[k as usize];
                self.objects[pl.object as usize].occluded(&self.local_ray(k as usize, ray), t)
            })
        })
    }

    fn backend(&self) -> &'static str {
        "bvh"
    }
}
