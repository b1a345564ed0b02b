//! Geometry and acceleration: turns scene surfaces into intersectable
//! primitives and finds the nearest hit along a ray.
//!
//! The interface ([`Intersector`], [`Ray`], [`Hit`]) is separate from the
//! back ends: the pure-Rust SAH BVH (default) and Intel Embree (`--features embree`).

pub mod bench;
pub mod bvh;
#[cfg(feature = "embree")]
pub mod embree;
pub mod shapes;

pub use shapes::{area, sample_point, SurfaceSampler};

use crate::scene::{Scene, Shape};
use glam::Vec3;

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
    /// Index of the surface in `Scene::surfaces`.
    pub surface: u32,
}

impl Hit {
    /// True when the ray arrived from the front side of the surface.
    pub fn front(&self, ray: &Ray) -> bool {
        ray.d.dot(self.n) < 0.0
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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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

/// Options for [`build`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildOptions {
    pub backend: Backend,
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
pub(crate) fn scene_primitives(scene: &Scene, include: &dyn Fn(usize) -> bool) -> Vec<(shapes::Primitive, u32)> {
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

/// Builds an intersector over the scene's surfaces for which
/// `include(surface_index)` is true (the tracer excludes e.g. antimatter or
/// void surfaces); distant `Source` shapes are never included.
pub fn build(scene: &Scene, include: &dyn Fn(usize) -> bool, backend: Backend) -> Result<Box<dyn Intersector>, GeometryError> {
    let prims = scene_primitives(scene, include);
    match backend {
        Backend::Bvh => Ok(Box::new(bvh::Bvh::new(prims))),
        #[cfg(feature = "embree")]
        Backend::Embree => Ok(Box::new(embree::EmbreeScene::new(prims)?)),
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(GeometryError::EmbreeUnavailable),
    }
}
