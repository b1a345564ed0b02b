//! Intersectable primitives made from Radiance surfaces, and area sampling
//! of those surfaces for light emission.
//!
//! * `intersect.rs`: ray tests. Triangles use the watertight test of Woop,
//!   Benthin and Wald (JCGT 2013), so a ray through an edge shared by two
//!   triangles hits at least one; spheres/bubbles, rings, cylinders/tubes and
//!   cones/cups stay analytic. Cylinders are cones with equal radii.
//!   Inside-out variants (`inward`) have their front normal pointing towards
//!   the axis or centre.
//! * `triangulate.rs`: polygons become triangles: convex ones
//!   as a fan, concave ones by ear clipping in the polygon's plane (collinear
//!   vertices and the zero-width "seams" Radiance uses to cut holes are
//!   tolerated; degenerate polygons give no triangles). Triangles keep the
//!   polygon's winding, so their normal is the polygon's front normal.
//! * `sample.rs`: sampling ([`SurfaceSampler`], [`sample_point`]) is uniform by
//!   area and returns the front normal; [`area`] is in scene units².

mod intersect;
mod sample;
mod triangulate;

pub use intersect::{intersect_triangle, PreparedRay, SurfacePoint};
pub use sample::{area, sample_point, SurfaceSampler};
pub use triangulate::triangulate;

use crate::scene::Shape;
use glam::Vec3;

/// One intersectable piece of a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// Counter-clockwise seen from the front.
    Triangle([Vec3; 3]),
    Sphere {
        center: Vec3,
        radius: f32,
        inward: bool,
    },
    /// Annulus `r0 <= |p - center| <= r1` in the plane through `center` with unit `normal`.
    Ring {
        center: Vec3,
        normal: Vec3,
        r0: f32,
        r1: f32,
    },
    /// Open frustum from `p0` (radius `r0`) to `p1` (radius `r1`); a cylinder when equal.
    Cone {
        p0: Vec3,
        p1: Vec3,
        r0: f32,
        r1: f32,
        inward: bool,
    },
}

/// Converts a scene shape into primitives, appended to `out`. Degenerate
/// shapes (zero-area polygons, zero radius, coincident axis ends, non-finite
/// numbers) add nothing; distant sources are not geometry and add nothing.
pub fn primitives(shape: &Shape, out: &mut Vec<Primitive>) {
    match *shape {
        Shape::Polygon { ref vertices } => {
            let mut tris = Vec::new();
            triangulate(vertices, &mut tris);
            out.extend(tris.into_iter().map(Primitive::Triangle));
        }
        Shape::Sphere {
            center,
            radius,
            inward,
        } => {
            let radius = radius.abs();
            if radius > 0.0 && radius.is_finite() && center.is_finite() {
                out.push(Primitive::Sphere {
                    center,
                    radius,
                    inward,
                });
            }
        }
        Shape::Ring {
            center,
            normal,
            r0,
            r1,
        } => {
            let normal = normal.normalize_or_zero();
            let (r0, r1) = (r0.abs().min(r1.abs()), r0.abs().max(r1.abs()));
            if normal != Vec3::ZERO && r1 > r0 && r1.is_finite() && center.is_finite() {
                out.push(Primitive::Ring {
                    center,
                    normal,
                    r0,
                    r1,
                });
            }
        }
        Shape::Cylinder {
            p0,
            p1,
            radius,
            inward,
        } => {
            let r = radius.abs();
            if p0 != p1 && p0.is_finite() && p1.is_finite() && r > 0.0 && r.is_finite() {
                out.push(Primitive::Cone {
                    p0,
                    p1,
                    r0: r,
                    r1: r,
                    inward,
                });
            }
        }
        Shape::Cone {
            p0,
            p1,
            r0,
            r1,
            inward,
        } => {
            let (r0, r1) = (r0.abs(), r1.abs());
            if p0 != p1
                && p0.is_finite()
                && p1.is_finite()
                && r0.max(r1) > 0.0
                && r0.is_finite()
                && r1.is_finite()
            {
                out.push(Primitive::Cone {
                    p0,
                    p1,
                    r0,
                    r1,
                    inward,
                });
            }
        }
        Shape::Source { .. } => {}
    }
}
