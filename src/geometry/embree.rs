//! Intel Embree 3 back end (cargo feature `embree`, Debian package `libembree-dev`).
//!
//! Triangles go into one Embree triangle mesh; analytic shapes (spheres,
//! rings, cones) into one Embree user geometry whose callbacks run the same
//! f64 code as the BVH back end, so both back ends agree on those shapes.
//! The scene is built with `HIGH` quality and the `ROBUST` flag (no
//! optimisations that could let rays slip between triangles). Hit points and
//! normals are recomputed from our own copy of the primitive, so `Hit.n` is
//! the front normal of [`Primitive`] exactly as with the BVH.
//!
//! Instances are not instanced here: [`super::build`] flattens them into
//! world-space primitives (one copy of the geometry per instance), where
//! the BVH back end keeps one copy per object ([`super::instance`]).

use super::shapes::{PreparedRay, Primitive, SurfacePoint};
use super::{GeometryError, Hit, Intersector, Ray};
use embree3::{
    BufferUsage, BuildQuality, Device, Format, GeometryKind, IntersectContext,
    IntersectFunctionNArgs, OccludedFunctionNArgs, SceneFlags, INVALID_ID,
};
use glam::Vec3;
use std::sync::Arc;

/// An Embree scene plus the data needed to turn Embree hits into [`Hit`]s.
pub struct EmbreeScene {
    scene: embree3::Scene<'static>,
    /// Triangles in Embree primitive-ID order, with their surfaces.
    tris: Vec<([Vec3; 3], u32)>,
    /// Analytic shapes in user-geometry primitive-ID order, shared with the callbacks.
    analytic: Arc<Vec<(Primitive, u32)>>,
    tri_geom: u32,
    user_geom: u32,
}

fn err(what: &str, e: embree3::Error) -> GeometryError {
    GeometryError::Embree(format!("{what}: {e:?}"))
}

impl EmbreeScene {
    pub fn new(prims: Vec<(Primitive, u32)>) -> Result<Self, GeometryError> {
        let device = Device::new().map_err(|e| err("cannot create device", e))?;
        let mut scene = device
            .create_scene()
            .map_err(|e| err("cannot create scene", e))?;
        scene.set_flags(SceneFlags::ROBUST);
        scene.set_build_quality(BuildQuality::HIGH);
        let mut tris = Vec::new();
        let mut analytic = Vec::new();
        for (p, s) in prims {
            match p {
                Primitive::Triangle(v) => tris.push((v, s)),
                _ => analytic.push((p, s)),
            }
        }
        let analytic = Arc::new(analytic);
        let (mut tri_geom, mut user_geom) = (INVALID_ID, INVALID_ID);
        if !tris.is_empty() {
            let mut g = device
                .create_geometry(GeometryKind::TRIANGLE)
                .map_err(|e| err("cannot create mesh", e))?;
            let n = tris.len();
            g.set_new_buffer::<[f32; 3]>(BufferUsage::VERTEX, 0, Format::FLOAT3, 12, 3 * n)
                .map_err(|e| err("cannot allocate vertices", e))?
                .iter_mut()
                .zip(tris.iter().flat_map(|(v, _)| v.iter()))
                .for_each(|(dst, v)| *dst = v.to_array());
            g.set_new_buffer::<[u32; 3]>(BufferUsage::INDEX, 0, Format::UINT3, 12, n)
                .map_err(|e| err("cannot allocate indices", e))?
                .iter_mut()
                .enumerate()
                .for_each(|(i, dst)| *dst = [3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
            tri_geom = scene.attach_geometry(&g.commit());
        }
        if !analytic.is_empty() {
            let mut g = device
                .create_geometry(GeometryKind::USER)
                .map_err(|e| err("cannot create user geometry", e))?;
            g.set_primitive_count(analytic.len() as u32);
            let a = analytic.clone();
            g.set_bounds_function::<_, ()>(move |b, prim, _time, _| {
                let (lo, hi) = a[prim as usize].0.bounds();
                (b.lower_x, b.lower_y, b.lower_z) = (lo.x, lo.y, lo.z);
                (b.upper_x, b.upper_y, b.upper_z) = (hi.x, hi.y, hi.z);
            });
            let a = analytic.clone();
            g.set_intersect_function::<_, ()>(move |args: &mut IntersectFunctionNArgs<'_, ()>| {
                let prim = &a[args.prim_id() as usize].0;
                for i in 0..args.len() {
                    if args.valid_n()[i] == 0 {
                        continue;
                    }
                    let mut ray = args.ray(i);
                    let r = Ray::new(Vec3::from_array(ray.org()), Vec3::from_array(ray.dir()));
                    if let Some(t) = prim
                        .intersect_analytic(&r, ray.tfar)
                        .filter(|&t| t > ray.tnear)
                    {
                        let n = prim.normal_at(r.at(t));
                        let hit = embree3::Hit {
                            Ng_x: n.x,
                            Ng_y: n.y,
                            Ng_z: n.z,
                            u: 0.0,
                            v: 0.0,
                            primID: args.prim_id(),
                            geomID: args.geom_id(),
                            instID: [INVALID_ID],
                        };
                        ray.tfar = t;
                        args.commit_hit(i, &ray, &hit);
                    }
                }
            });
            let a = analytic.clone();
            g.set_occluded_function::<_, ()>(move |args: &mut OccludedFunctionNArgs<'_, ()>| {
                let prim = &a[args.prim_id() as usize].0;
                for i in 0..args.len() {
                    if args.valid_n()[i] == 0 {
                        continue;
                    }
                    let ray = args.ray(i);
                    let r = Ray::new(Vec3::from_array(ray.org()), Vec3::from_array(ray.dir()));
                    if prim
                        .intersect_analytic(&r, ray.tfar)
                        .is_some_and(|t| t > ray.tnear)
                    {
                        args.set_occluded(i);
                    }
                }
            });
            user_geom = scene.attach_geometry(&g.commit());
        }
        scene.commit();
        Ok(EmbreeScene {
            scene,
            tris,
            analytic,
            tri_geom,
            user_geom,
        })
    }
}

fn embree_ray(ray: &Ray, tmax: f32) -> embree3::Ray {
    embree3::Ray::segment(ray.o.to_array(), ray.d.to_array(), 0.0, tmax)
}

impl Intersector for EmbreeScene {
    fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit> {
        let mut ctx = IntersectContext::incoherent();
        let mut rh = embree3::RayHit::from(embree_ray(ray, tmax));
        self.scene.intersect(&mut ctx, &mut rh);
        let (geom, prim, t) = (rh.hit.geomID, rh.hit.primID as usize, rh.ray.tfar);
        if geom == INVALID_ID || !(t > 0.0 && t < tmax) {
            return None;
        }
        if geom == self.tri_geom {
            let (v, surface) = self.tris.get(prim)?;
            let (u, w) = (rh.hit.u, rh.hit.v);
            let p = v[0] * (1.0 - u - w) + v[1] * u + v[2] * w;
            Some(Hit::new(t, SurfacePoint::on_triangle(v, p, [u, w]), *surface))
        } else if geom == self.user_geom {
            let (shape, surface) = self.analytic.get(prim)?;
            Some(Hit::new(t, shape.surface_at(&PreparedRay::new(ray), t), *surface))
        } else {
            None
        }
    }

    fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        let mut ctx = IntersectContext::incoherent();
        let mut r = embree_ray(ray, tmax);
        self.scene.occluded(&mut ctx, &mut r)
    }

    fn backend(&self) -> &'static str {
        "embree"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bench::{cornell_scene, incoherent_rays, Pcg32};
    use crate::geometry::{build, Backend};

    #[test]
    fn embree_agrees_with_bvh() {
        // Cornell box plus a sphere, a bubble, a ring, a tube and a cup.
        let mut scene = cornell_scene();
        let extra = [
            crate::scene::Shape::Sphere {
                center: Vec3::new(150.0, 300.0, 300.0),
                radius: 60.0,
                inward: false,
            },
            crate::scene::Shape::Sphere {
                center: Vec3::new(400.0, 450.0, 150.0),
                radius: 40.0,
                inward: true,
            },
            crate::scene::Shape::Ring {
                center: Vec3::new(300.0, 500.0, 400.0),
                normal: Vec3::Y,
                r0: 10.0,
                r1: 50.0,
            },
            crate::scene::Shape::Cylinder {
                p0: Vec3::new(80.0, 0.0, 450.0),
                p1: Vec3::new(80.0, 200.0, 450.0),
                radius: 30.0,
                inward: true,
            },
            crate::scene::Shape::Cone {
                p0: Vec3::new(450.0, 330.0, 320.0),
                p1: Vec3::new(450.0, 420.0, 320.0),
                r0: 40.0,
                r1: 5.0,
                inward: true,
            },
        ];
        for shape in extra {
            let mut s = scene.surfaces[0].clone();
            s.shape = shape;
            scene.surfaces.push(s);
        }
        let bvh = build(&scene, &|_| true, Backend::Bvh).unwrap();
        let emb = build(&scene, &|_| true, Backend::Embree).unwrap();
        assert_eq!(emb.backend(), "embree");
        let mut rng = Pcg32::new(4);
        let mut disagree = 0;
        let rays = incoherent_rays(&scene, 20_000, 3);
        for ray in &rays {
            let (a, b) = (
                bvh.intersect(ray, f32::INFINITY),
                emb.intersect(ray, f32::INFINITY),
            );
            match (a, b) {
                (Some(a), Some(b)) => {
                    // Different triangle tests differ in the last bits; a different
                    // surface is only allowed at (near-)equal distance, i.e. on an edge.
                    assert!(
                        (a.t - b.t).abs() <= 1e-3 * a.t.max(1.0),
                        "{} vs {}",
                        a.t,
                        b.t
                    );
                    if a.surface == b.surface {
                        assert!(a.n.dot(b.n) > 0.9999 && (a.p - b.p).length() < 1e-2);
                    } else {
                        disagree += 1;
                    }
                }
                (None, None) => {}
                _ => disagree += 1,
            }
            let tmax = 1.0 + 800.0 * rng.next_f32();
            if bvh.occluded(ray, tmax) != emb.occluded(ray, tmax) {
                disagree += 1;
            }
        }
        assert!(disagree <= 4, "{disagree} of {} rays disagree", rays.len());
    }
}
