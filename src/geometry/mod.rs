//! Geometry and acceleration: turns scene surfaces into intersectable
//! primitives and finds the nearest hit along a ray.
//!
//! The interface ([`Intersector`], [`Ray`], [`Hit`]) is separate from the
//! back ends: the pure-Rust SAH BVH (default) and Intel Embree (`--features embree`).
//!
//! * [`shapes`]: Radiance shapes as primitives (polygons triangulated, the
//!   rest analytic), watertight triangle test, area sampling of emitters.
//! * [`bvh`]: the BVH back end; [`embree`] (feature `embree`): the Embree one.
//! * [`instance`]: two-level acceleration for instanced octrees (the BVH
//!   back end; Embree gets them flattened into world space).
//! * [`clip`]: Radiance's antimatter, a wrapper around either back end.
//! * [`bench`](mod@bench): benchmark scenes and the ray-casting benchmark.
//!
//! [`build`] makes an intersector for a scene. Hits report the surface's
//! front normal (never flipped towards the ray), its (u, v) and tangent
//! frame, and the surface index (instanced surfaces after the scene's own,
//! see [`crate::scene::instance`]), and
//! both back ends give the same answers up to the last bits of `t` (they use
//! the same code for spheres, rings and cones).

pub mod bench;
pub mod bvh;
pub mod clip;
#[cfg(feature = "embree")]
pub mod embree;
pub mod instance;
pub mod shapes;

pub use shapes::{area, sample_point, SurfacePoint, SurfaceSampler};

use crate::scene::{Scene, Shape};
use glam::{Vec2, Vec3};

/// A ray `o + t·d`; `d` need not be normalised but usually is.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o, d }
    }
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// The nearest intersection found along a ray.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Hit position in scene units.
    pub p: Vec3,
    /// Unit geometric normal on the surface's front side (Radiance's
    /// orientation: polygons counter-clockwise, spheres outward, bubbles inward).
    pub n: Vec3,
    /// Unit shading normal before textures, on the same side: a mesh
    /// triangle's interpolated vertex normal, else `n`.
    pub ns: Vec3,
    /// Surface parameters (u, v) at the hit (see [`shapes::SurfacePoint`]).
    pub uv: Vec2,
    /// Direction of growing u in the surface, perpendicular to `n` (not
    /// normalised: photon paths, most of the hits, never need it; see [`Hit::frame`]).
    pub tangent: Vec3,
    /// Index of the surface in `Scene::surfaces`.
    pub surface: u32,
}

impl Hit {
    /// The hit at `t` on a surface point of surface `surface`.
    #[inline]
    pub fn new(t: f32, sp: SurfacePoint, surface: u32) -> Self {
        Hit { t, p: sp.p, n: sp.n, ns: sp.n, uv: sp.uv, tangent: sp.tangent, surface }
    }

    /// The local frame's unit tangent along u and `n × tangent` (with `n`, right-handed).
    pub fn frame(&self) -> (Vec3, Vec3) {
        let t = self.tangent.normalize_or_zero();
        (t, self.n.cross(t))
    }

    /// True when the ray arrived from the front side of the surface.
    #[inline]
    pub fn front(&self, ray: &Ray) -> bool {
        ray.d.dot(self.n) < 0.0
    }

    /// The normal turned towards the side the ray arrived from.
    #[inline]
    pub fn facing(&self, ray: &Ray) -> Vec3 {
        if self.front(ray) {
            self.n
        } else {
            -self.n
        }
    }
}

/// Anything that can answer nearest-hit and shadow queries. Implementations
/// are immutable after construction and shared between threads.
pub trait Intersector: Send + Sync {
    /// Nearest hit with `t` in `(0, tmax)`; the origin must already be offset
    /// from the surface it leaves (see [`offset_origin`]).
    fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit>;
    /// True if anything blocks the ray in `(0, tmax)`.
    fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        self.intersect(ray, tmax).is_some()
    }
    /// Name of the back end, for benchmarks and `check`.
    fn backend(&self) -> &'static str;
}

/// Moves a hit point off its surface, to the side that `dir` leaves towards,
/// by a few f32 ulps of the coordinates so that the new ray cannot re-hit
/// the surface it starts on (no shadow acne) nor tunnel through a thin wall.
pub fn offset_origin(p: Vec3, n: Vec3, dir: Vec3) -> Vec3 {
    let eps = (p.abs().max_element() + 1.0) * 2.0e-5;
    if dir.dot(n) >= 0.0 {
        p + n * eps
    } else {
        p - n * eps
    }
}

/// Which acceleration structure answers ray queries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The built-in SAH BVH (pure Rust, always available).
    Bvh,
    /// Intel Embree 3 (needs the `embree` cargo feature).
    Embree,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Bvh => "bvh",
            Backend::Embree => "embree",
        }
    }
}

impl std::str::FromStr for Backend {
    type Err = GeometryError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "bvh" => Ok(Backend::Bvh),
            "embree" => Ok(Backend::Embree),
            other => Err(GeometryError::UnknownBackend(other.to_string())),
        }
    }
}

/// Errors from building an intersector.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("slowlight was built without the 'embree' feature; rebuild with --features embree")]
    EmbreeUnavailable,
    #[error("unknown ray-tracing back end '{0}' (expected 'bvh' or 'embree')")]
    UnknownBackend(String),
    #[error("embree: {0}")]
    Embree(String),
    #[error("ray benchmark: {0}")]
    Bench(String),
}

/// The primitives of the included, finite surfaces, each with its surface index.
pub(crate) fn scene_primitives(
    scene: &Scene,
    include: &dyn Fn(usize) -> bool,
) -> Vec<(shapes::Primitive, u32)> {
    let mut out = Vec::new();
    let mut tmp = Vec::new();
    for (i, s) in scene.surfaces.iter().enumerate() {
        if matches!(s.shape, Shape::Source { .. }) || !include(i) {
            continue;
        }
        tmp.clear();
        shapes::primitives(&s.shape, &mut tmp);
        out.extend(tmp.iter().map(|p| (*p, i as u32)));
    }
    out
}

/// The primitives of the instanced surfaces placed in world space, with
/// their hit indices (for back ends without instancing).
#[cfg(feature = "embree")]
pub(crate) fn flattened_instances(scene: &Scene, include: &dyn Fn(usize) -> bool) -> Vec<(shapes::Primitive, u32)> {
    let mut out = Vec::new();
    let mut tmp = Vec::new();
    for (i, s) in scene.instanced_in_world(&|_| true) {
        if include(i as usize) {
            tmp.clear();
            shapes::primitives(&s.shape, &mut tmp);
            out.extend(tmp.iter().map(|p| (*p, i)));
        }
    }
    out
}

/// Builds an intersector over the scene's surfaces for which
/// `include(surface_index)` is true (the tracer excludes e.g. antimatter or
/// void surfaces); distant `Source` shapes are never included.
pub fn build(
    scene: &Scene,
    include: &dyn Fn(usize) -> bool,
    backend: Backend,
) -> Result<Box<dyn Intersector>, GeometryError> {
    let prims = scene_primitives(scene, include);
    match backend {
        Backend::Bvh if scene.instances.is_empty() => Ok(Box::new(bvh::Bvh::new(prims))),
        Backend::Bvh => Ok(Box::new(instance::Instanced::new(scene, bvh::Bvh::new(prims), include))),
        #[cfg(feature = "embree")]
        Backend::Embree => {
            let mut prims = prims;
            prims.extend(flattened_instances(scene, include));
            Ok(Box::new(embree::EmbreeScene::new(prims)?))
        }
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(GeometryError::EmbreeUnavailable),
    }
}

#[cfg(test)]
mod tests {
    use super::bench::{cornell_scene, Pcg32};
    use super::*;
    use crate::scene::{Location, Surface};
    use glam::Quat;
    use std::sync::Arc;

    fn backends() -> Vec<Backend> {
        let mut b = vec![Backend::Bvh];
        if cfg!(feature = "embree") {
            b.push(Backend::Embree);
        }
        b
    }

    fn scene_of(shapes: Vec<Shape>) -> Scene {
        let loc = Location {
            file: Arc::new("<test>".into()),
            line: 1,
        };
        let surfaces = shapes
            .into_iter()
            .enumerate()
            .map(|(i, shape)| Surface {
                name: format!("s{i}"),
                shape,
                material: None,
                modifier: "void".into(),
                loc: loc.clone(),
            })
            .collect();
        Scene {
            surfaces,
            ..Scene::default()
        }
    }

    /// A closed box of edge 2 centred at `C`, turned by `ROT`, walls facing
    /// inwards; also returns its corners (local corner `i` has bits x, y, z).
    const C: Vec3 = Vec3::new(3.0, -2.0, 7.0);
    fn rot() -> Quat {
        Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7)
    }
    fn to_world(local: Vec3) -> Vec3 {
        C + rot() * (local * 2.0 - Vec3::ONE)
    }
    fn closed_box() -> (Scene, [Vec3; 8]) {
        let corner = |i: usize| {
            to_world(Vec3::new(
                (i & 1) as f32,
                ((i >> 1) & 1) as f32,
                ((i >> 2) & 1) as f32,
            ))
        };
        let k: [Vec3; 8] = std::array::from_fn(corner);
        // Each face counter-clockwise seen from inside the box.
        let faces = [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ];
        let shapes = faces
            .iter()
            .map(|f| Shape::Polygon {
                vertices: f.iter().map(|&i| k[i]).collect(),
            })
            .collect();
        (scene_of(shapes), k)
    }

    #[test]
    fn closed_box_walls_face_inwards() {
        let (scene, _) = closed_box();
        for b in backends() {
            let isect = build(&scene, &|_| true, b).unwrap();
            let mut rng = Pcg32::new(1);
            for _ in 0..1000 {
                let ray = Ray::new(C, rng.direction());
                let h = isect
                    .intersect(&ray, f32::INFINITY)
                    .expect("inside a closed box");
                assert!(h.front(&ray), "{b:?}: wall {} faces outwards", h.surface);
                // Both back ends give the local frame (tangent, bitangent, normal), right-handed.
                let (t, b2) = h.frame();
                assert!((t.cross(b2) - h.n).length() < 1e-5, "{b:?}: {h:?}");
            }
        }
    }

    #[test]
    fn closed_box_never_leaks() {
        // Rays aimed exactly at edges shared by two triangles (face diagonals),
        // at box edges and corners, and in random directions must all hit.
        let (scene, k) = closed_box();
        let edges: Vec<(Vec3, Vec3)> = {
            let mut e = Vec::new();
            for i in 0..8 {
                for j in i + 1..8 {
                    // Box edges (one differing bit) and face diagonals (two).
                    if ((i ^ j) as u32).count_ones() <= 2 {
                        e.push((k[i], k[j]));
                    }
                }
            }
            e
        };
        for b in backends() {
            let isect = build(&scene, &|_| true, b).unwrap();
            let mut rng = Pcg32::new(2);
            for n in 0..60_000 {
                let local = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 0.96 + 0.02;
                let o = to_world(local);
                let d = match n % 3 {
                    0 => {
                        let (a, e) = edges[rng.next_u32() as usize % edges.len()];
                        a + (e - a) * rng.next_f32() - o
                    }
                    1 => k[rng.next_u32() as usize % 8] - o,
                    _ => rng.direction(),
                };
                let ray = Ray::new(o, d);
                let h = isect.intersect(&ray, f32::INFINITY);
                assert!(h.is_some(), "{b:?}: ray {n} from {o} towards {d} leaked");
                // The hit lies on the box: distance to the centre along the
                // box axes is 1 in at least one axis.
                let q = rot().inverse() * (h.unwrap().p - C);
                assert!(
                    (q.abs().max_element() - 1.0).abs() < 1e-4,
                    "{b:?}: hit {q} off the box"
                );
                assert!(isect.occluded(&ray, f32::INFINITY));
            }
        }
    }

    #[test]
    fn grazing_rays_inside_box_hit_a_wall() {
        let (scene, _) = closed_box();
        for b in backends() {
            let isect = build(&scene, &|_| true, b).unwrap();
            let mut rng = Pcg32::new(3);
            for n in 0..20_000 {
                // Just inside the floor (local z = -1), running parallel to it.
                let gap = [1e-3, 1e-5, 1e-6][n % 3];
                let local = Vec3::new(
                    rng.next_f32() * 1.8 - 0.9,
                    rng.next_f32() * 1.8 - 0.9,
                    -1.0 + gap,
                );
                let phi = rng.next_f32() * std::f32::consts::TAU;
                let ray = Ray::new(
                    C + rot() * local,
                    rot() * Vec3::new(phi.cos(), phi.sin(), 0.0),
                );
                let h = isect.intersect(&ray, f32::INFINITY);
                assert!(h.is_some(), "{b:?}: grazing ray {n} leaked");
            }
        }
    }

    #[test]
    fn offset_origin_prevents_self_hits_on_planes() {
        let (scene, _) = closed_box();
        for b in backends() {
            let isect = build(&scene, &|_| true, b).unwrap();
            let mut rng = Pcg32::new(4);
            for (i, s) in scene.surfaces.iter().enumerate() {
                let sampler = SurfaceSampler::new(&s.shape).unwrap();
                for _ in 0..2000 {
                    let (p, n) = sampler.sample([rng.next_f32(), rng.next_f32()]);
                    let mut d = rng.direction();
                    if d.dot(n) < 0.0 {
                        d = -d;
                    }
                    // Into the box: another wall, never the one we left.
                    let h = isect
                        .intersect(&Ray::new(offset_origin(p, n, d), d), f32::INFINITY)
                        .expect("inside");
                    assert!(
                        h.surface as usize != i,
                        "{b:?}: self-hit on wall {i} at t = {}",
                        h.t
                    );
                    // Out of the box through the wall we are on: nothing.
                    let out = Ray::new(offset_origin(p, n, -d), -d);
                    assert!(
                        isect.intersect(&out, f32::INFINITY).is_none(),
                        "{b:?}: acne leaving wall {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn offset_origin_prevents_self_hits_on_curved_surfaces() {
        let shapes = vec![
            Shape::Sphere {
                center: Vec3::new(10.0, 0.0, 0.0),
                radius: 1.5,
                inward: false,
            },
            Shape::Sphere {
                center: Vec3::new(-10.0, 0.0, 0.0),
                radius: 0.25,
                inward: true,
            },
            Shape::Cylinder {
                p0: Vec3::new(0.0, 10.0, 0.0),
                p1: Vec3::new(1.0, 13.0, 0.5),
                radius: 0.8,
                inward: false,
            },
            Shape::Cone {
                p0: Vec3::new(0.0, -10.0, 0.0),
                p1: Vec3::new(0.0, -10.0, 2.0),
                r0: 1.0,
                r1: 0.3,
                inward: true,
            },
        ];
        let scene = scene_of(shapes);
        for b in backends() {
            let isect = build(&scene, &|_| true, b).unwrap();
            let mut rng = Pcg32::new(5);
            for (i, s) in scene.surfaces.iter().enumerate() {
                let sampler = SurfaceSampler::new(&s.shape).unwrap();
                let convex_out = matches!(
                    s.shape,
                    Shape::Sphere { inward: false, .. } | Shape::Sphere { inward: true, .. }
                );
                for _ in 0..3000 {
                    let (p, n) = sampler.sample([rng.next_f32(), rng.next_f32()]);
                    let d = rng.direction();
                    let h = isect.intersect(&Ray::new(offset_origin(p, n, d), d), f32::INFINITY);
                    if let Some(h) = h.filter(|h| h.surface as usize == i) {
                        // A genuine second crossing of the same surface is far away.
                        assert!(
                            h.t > 1e-3,
                            "{b:?}: acne on {} at t = {}",
                            s.shape.type_name(),
                            h.t
                        );
                    }
                    // Leaving a sphere away from its centre never meets it again.
                    if convex_out && (p - sampler_center(&s.shape)).dot(d) > 0.0 {
                        assert!(
                            h.is_none_or(|h| h.surface as usize != i),
                            "{b:?}: sphere re-hit"
                        );
                    }
                }
            }
        }
    }

    fn sampler_center(shape: &Shape) -> Vec3 {
        match shape {
            Shape::Sphere { center, .. } => *center,
            _ => Vec3::ZERO,
        }
    }

    #[test]
    fn include_filter_and_sources_are_respected() {
        let mut shapes = vec![
            Shape::Sphere {
                center: Vec3::new(0.0, 0.0, 5.0),
                radius: 1.0,
                inward: false,
            },
            Shape::Sphere {
                center: Vec3::new(0.0, 0.0, 10.0),
                radius: 1.0,
                inward: false,
            },
        ];
        shapes.push(Shape::Source {
            dir: Vec3::Z,
            angle: 0.5,
        });
        let scene = scene_of(shapes);
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        for b in backends() {
            let all = build(&scene, &|_| true, b).unwrap();
            assert_eq!(all.intersect(&ray, f32::INFINITY).unwrap().surface, 0);
            let skip_first = build(&scene, &|i| i != 0, b).unwrap();
            let h = skip_first.intersect(&ray, f32::INFINITY).unwrap();
            assert_eq!((h.surface, h.t), (1, 9.0));
            assert!(!skip_first.occluded(&ray, 8.9) && skip_first.occluded(&ray, 9.1));
        }
    }

    #[test]
    fn empty_and_degenerate_scenes_build() {
        let scenes = [
            Scene::default(),
            scene_of(vec![
                Shape::Polygon {
                    vertices: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
                },
                Shape::Sphere {
                    center: Vec3::ZERO,
                    radius: 0.0,
                    inward: false,
                },
                Shape::Source {
                    dir: Vec3::Z,
                    angle: 0.5,
                },
            ]),
        ];
        for scene in scenes {
            for b in backends() {
                let isect = build(&scene, &|_| true, b).unwrap();
                let ray = Ray::new(Vec3::new(0.5, 0.0, -1.0), Vec3::Z);
                assert!(isect.intersect(&ray, f32::INFINITY).is_none());
                assert!(!isect.occluded(&ray, f32::INFINITY));
            }
        }
    }

    #[test]
    fn embree_backend_reports_missing_feature() {
        let r = build(&cornell_scene(), &|_| true, Backend::Embree);
        if cfg!(feature = "embree") {
            assert!(r.is_ok());
        } else {
            let msg = r.err().expect("error").to_string();
            assert_eq!(
                msg,
                "slowlight was built without the 'embree' feature; rebuild with --features embree"
            );
        }
        assert_eq!("bvh".parse::<Backend>().unwrap(), Backend::Bvh);
        assert!("optix".parse::<Backend>().is_err());
    }
}
