//! Intersectable primitives made from Radiance surfaces, and area sampling
//! of those surfaces for light emission.
//!
//! * Polygons become triangles: convex ones as a fan, concave ones by ear
//!   clipping in the polygon's plane (collinear vertices and the zero-width
//!   "seams" Radiance uses to cut holes are tolerated; degenerate polygons
//!   give no triangles). Triangles keep the polygon's winding, so their
//!   normal is the polygon's front normal.
//! * Spheres/bubbles, rings, cylinders/tubes and cones/cups stay analytic.
//!   Cylinders are cones with equal radii. Inside-out variants (`inward`)
//!   have their front normal pointing towards the axis or centre.
//! * Triangles use the watertight test of Woop, Benthin and Wald (JCGT 2013),
//!   so a ray through an edge shared by two triangles hits at least one.
//!
//! Sampling ([`SurfaceSampler`], [`sample_point`]) is uniform by area and
//! returns the front normal; [`area`] is in scene units².

use super::Ray;
use crate::scene::Shape;
use glam::{DVec2, DVec3, Vec3, Vec3A};
use std::f64::consts::PI;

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

/// A ray with the per-ray constants of the watertight triangle test and of
/// slab tests, computed once per query.
#[derive(Clone, Copy, Debug)]
pub struct PreparedRay {
    pub o: Vec3,
    pub d: Vec3,
    /// Origin and inverse direction (zero components made tiny) in SIMD form for slab tests.
    pub o_a: Vec3A,
    pub inv_d: Vec3A,
    /// Axis permutation `[kx, ky, kz]` (kz: dominant direction axis) and shear `[Sx, Sy, Sz]`.
    k: [usize; 3],
    shear: [f32; 3],
}

impl PreparedRay {
    pub fn new(ray: &Ray) -> Self {
        let d = ray.d;
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keeps the winding (and so the sign of U, V, W) independent of the axis choice.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = [d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]];
        // Tiny instead of zero components keep slab products finite (0·∞ would be NaN).
        let safe = Vec3::from_array(d.to_array().map(|c| {
            if c.abs() < 1e-20 {
                1e-20f32.copysign(c)
            } else {
                c
            }
        }));
        PreparedRay {
            o: ray.o,
            d,
            o_a: ray.o.into(),
            inv_d: safe.recip().into(),
            k: [kx, ky, kz],
            shear,
        }
    }

    fn ray(&self) -> Ray {
        Ray::new(self.o, self.d)
    }
}

/// Watertight ray/triangle test. Returns `(t, [b0, b1, b2])` with barycentric
/// weights of the three vertices, for `t` in `(0, tmax)`.
#[inline(always)]
pub fn intersect_triangle(r: &PreparedRay, v: &[Vec3; 3], tmax: f32) -> Option<(f32, [f32; 3])> {
    // Translate to the ray origin, permute and shear so the ray is +z. The
    // result depends only on (ray, vertex), so shared edges agree exactly.
    let [kx, ky, kz] = r.k;
    let [sx, sy, sz] = r.shear;
    let tr = |p: Vec3| {
        let q = (p - r.o).to_array();
        (q[kx] - sx * q[kz], q[ky] - sy * q[kz], sz * q[kz])
    };
    let (ax, ay, az) = tr(v[0]);
    let (bx, by, bz) = tr(v[1]);
    let (cx, cy, cz) = tr(v[2]);
    let mut u = cx * by - cy * bx;
    let mut w_ = bx * ay - by * ax;
    let mut v_ = ax * cy - ay * cx;
    if u == 0.0 || v_ == 0.0 || w_ == 0.0 {
        // Exact products of f32 in f64: the sign on an edge is then exact.
        let f = |p: f32, q: f32, s: f32, t: f32| (p as f64 * q as f64 - s as f64 * t as f64) as f32;
        u = f(cx, by, cy, bx);
        v_ = f(ax, cy, ay, cx);
        w_ = f(bx, ay, by, ax);
    }
    if (u < 0.0 || v_ < 0.0 || w_ < 0.0) && (u > 0.0 || v_ > 0.0 || w_ > 0.0) {
        return None;
    }
    let det = u + v_ + w_;
    if det == 0.0 {
        return None;
    }
    let t_scaled = u * az + v_ * bz + w_ * cz;
    let hit = if det < 0.0 {
        t_scaled < 0.0 && t_scaled > tmax * det
    } else {
        t_scaled > 0.0 && t_scaled < tmax * det
    };
    if !hit {
        return None;
    }
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    (t > 0.0 && t < tmax).then_some((t, [u * inv, v_ * inv, w_ * inv]))
}

/// Both roots (ascending) of `a t² + 2 b t + c = 0`, computed stably; a
/// vanishing `a` (ray parallel to a cone's side) gives the one linear root twice.
fn roots(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    if a.abs() <= 1e-12 * b.abs().max(c.abs()) || a == 0.0 {
        return (b != 0.0).then(|| (-c / (2.0 * b), -c / (2.0 * b)));
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -(b + disc.sqrt().copysign(b));
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (t0, t1) = (c / q, q / a);
    Some((t0.min(t1), t0.max(t1)))
}

/// Sphere roots with the discriminant computed as `a (r² - |f - (b/a) d|²)`,
/// which avoids cancellation for distant or grazing rays.
fn sphere_roots(o: DVec3, d: DVec3, center: DVec3, radius: f64) -> Option<(f64, f64)> {
    let f = o - center;
    let a = d.dot(d);
    let b = f.dot(d);
    let c = f.dot(f) - radius * radius;
    let l = f - d * (b / a);
    let disc = a * (radius * radius - l.dot(l));
    if disc < 0.0 || a == 0.0 {
        return None;
    }
    let q = -(b + disc.sqrt().copysign(b));
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (t0, t1) = (c / q, q / a);
    Some((t0.min(t1), t0.max(t1)))
}

/// Frame of a cone: unit axis, length and radius slope `dr/dh`.
fn cone_frame(p0: DVec3, p1: DVec3, r0: f64, r1: f64) -> Option<(DVec3, f64, f64)> {
    let axis = p1 - p0;
    let len = axis.length();
    (len > 0.0 && len.is_finite()).then(|| (axis / len, len, (r1 - r0) / len))
}

/// Outward (away from the axis) unit normal of a cone at a point.
fn cone_normal(p: DVec3, p0: DVec3, axis: DVec3, slope: f64) -> DVec3 {
    let q = p - p0;
    let radial = (q - axis * q.dot(axis)).normalize_or_zero();
    (radial - axis * slope).normalize_or_zero()
}

impl Primitive {
    /// Axis-aligned bounds (conservative for analytic shapes).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Primitive::Triangle(v) => (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2])),
            Primitive::Sphere { center, radius, .. } => (center - radius, center + radius),
            Primitive::Ring {
                center, normal, r1, ..
            } => {
                // A disk's extent along each axis is r·sqrt(1 - n_i²).
                let e = (Vec3::ONE - normal * normal)
                    .max(Vec3::ZERO)
                    .to_array()
                    .map(f32::sqrt);
                let e = Vec3::from_array(e) * r1;
                (center - e, center + e)
            }
            Primitive::Cone { p0, p1, r0, r1, .. } => {
                let axis = (p1 - p0).normalize_or_zero();
                let e = Vec3::from_array(
                    (Vec3::ONE - axis * axis)
                        .max(Vec3::ZERO)
                        .to_array()
                        .map(f32::sqrt),
                );
                (p0.min(p1) - e * r0.max(r1), p0.max(p1) + e * r0.max(r1))
            }
        }
    }

    /// Ray parameter of the nearest intersection in `(0, tmax)`.
    #[inline(always)]
    pub fn intersect(&self, r: &PreparedRay, tmax: f32) -> Option<f32> {
        match self {
            Primitive::Triangle(v) => intersect_triangle(r, v, tmax).map(|(t, _)| t),
            _ => self.intersect_analytic(&r.ray(), tmax),
        }
    }

    /// Nearest `t` in `(0, tmax)` for the analytic shapes (in f64); `None` for triangles.
    pub fn intersect_analytic(&self, ray: &Ray, tmax: f32) -> Option<f32> {
        let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
        // Picks the first root that is in range and on the bounded surface.
        let pick = |(t0, t1): (f64, f64), on: &dyn Fn(f64) -> bool| {
            [t0, t1].into_iter().find(|&t| {
                let tf = t as f32;
                tf > 0.0 && tf < tmax && on(t)
            })
        };
        let t = match *self {
            Primitive::Triangle(_) => None,
            Primitive::Sphere { center, radius, .. } => pick(
                sphere_roots(o, d, center.as_dvec3(), radius as f64)?,
                &|_| true,
            ),
            Primitive::Ring {
                center,
                normal,
                r0,
                r1,
            } => {
                let (c, n) = (center.as_dvec3(), normal.as_dvec3());
                let dn = d.dot(n);
                if dn == 0.0 {
                    return None;
                }
                let t = (c - o).dot(n) / dn;
                let (r0, r1) = (r0 as f64, r1 as f64);
                let on = |t: f64| {
                    let r2 = (o + d * t - c).length_squared();
                    r2 >= r0 * r0 && r2 <= r1 * r1
                };
                pick((t, t), &on)
            }
            Primitive::Cone { p0, p1, r0, r1, .. } => {
                let (p0, r0, r1) = (p0.as_dvec3(), r0 as f64, r1 as f64);
                let (axis, len, slope) = cone_frame(p0, p1.as_dvec3(), r0, r1)?;
                let f = o - p0;
                let (fa, da) = (f.dot(axis), d.dot(axis));
                let (fp, dp) = (f - axis * fa, d - axis * da);
                // |f⊥ + t d⊥| = r0 + slope·h(t), squared.
                let (m, k) = (r0 + slope * fa, slope * da);
                let rts = roots(dp.dot(dp) - k * k, fp.dot(dp) - m * k, fp.dot(fp) - m * m)?;
                // The squared equation also holds on the mirrored nappe (negative radius).
                let on = |t: f64| {
                    let h = fa + t * da;
                    (0.0..=len).contains(&h) && m + k * t >= 0.0
                };
                pick(rts, &on)
            }
        };
        t.map(|t| t as f32)
    }

    /// Surface area in scene units².
    pub fn area(&self) -> f64 {
        match *self {
            Primitive::Triangle(ref t) => triangle_area(t),
            Primitive::Sphere { radius, .. } => 4.0 * PI * (radius as f64).powi(2),
            Primitive::Ring { r0, r1, .. } => PI * ((r1 as f64).powi(2) - (r0 as f64).powi(2)),
            Primitive::Cone { p0, p1, r0, r1, .. } => {
                let (r0, r1) = (r0 as f64, r1 as f64);
                let len = (p1.as_dvec3() - p0.as_dvec3()).length();
                PI * (r0 + r1) * (len * len + (r1 - r0).powi(2)).sqrt()
            }
        }
    }

    /// Unit front normal of an analytic shape at a point on it (triangles: their plane normal).
    pub fn normal_at(&self, p: Vec3) -> Vec3 {
        let flip = |n: Vec3, inward: bool| if inward { -n } else { n };
        match *self {
            Primitive::Triangle(v) => (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero(),
            Primitive::Sphere { center, inward, .. } => {
                flip((p - center).normalize_or_zero(), inward)
            }
            Primitive::Ring { normal, .. } => normal,
            Primitive::Cone {
                p0,
                p1,
                r0,
                r1,
                inward,
            } => {
                let (p0d, p1d) = (p0.as_dvec3(), p1.as_dvec3());
                match cone_frame(p0d, p1d, r0 as f64, r1 as f64) {
                    Some((axis, _, slope)) => flip(
                        cone_normal(p.as_dvec3(), p0d, axis, slope).as_vec3(),
                        inward,
                    ),
                    None => Vec3::ZERO,
                }
            }
        }
    }

    /// Hit point and unit front normal for a hit at `t` found by [`Primitive::intersect`].
    pub fn surface_at(&self, r: &PreparedRay, t: f32) -> (Vec3, Vec3) {
        let p = match self {
            // Barycentric interpolation keeps the point on the triangle's plane.
            Primitive::Triangle(v) => match intersect_triangle(r, v, f32::INFINITY) {
                Some((_, b)) => v[0] * b[0] + v[1] * b[1] + v[2] * b[2],
                None => r.o + r.d * t,
            },
            // Analytic shapes: `o + t d` is off the surface by the rounding of
            // `t` times the ray length, so project the point back onto it.
            _ => {
                let p = r.o.as_dvec3() + r.d.as_dvec3() * t as f64;
                match *self {
                    Primitive::Sphere { center, radius, .. } => {
                        let c = center.as_dvec3();
                        c + (p - c).normalize_or_zero() * radius as f64
                    }
                    Primitive::Ring { center, normal, .. } => {
                        let n = normal.as_dvec3();
                        p - n * (p - center.as_dvec3()).dot(n)
                    }
                    Primitive::Cone { p0, p1, r0, r1, .. } => {
                        let (p0, r0) = (p0.as_dvec3(), r0 as f64);
                        match cone_frame(p0, p1.as_dvec3(), r0, r1 as f64) {
                            Some((axis, _, slope)) => {
                                let h = (p - p0).dot(axis);
                                let radial = (p - p0 - axis * h).normalize_or_zero();
                                p0 + axis * h + radial * (r0 + slope * h)
                            }
                            None => p,
                        }
                    }
                    Primitive::Triangle(_) => p,
                }
                .as_vec3()
            }
        };
        (p, self.normal_at(p))
    }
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

/// 2D orientation: twice the signed area of triangle `abc` (positive if counter-clockwise).
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Triangulates a planar polygon given counter-clockwise seen from its front,
/// appending triangles with the same winding to `out`. Handles concave
/// polygons, collinear and repeated vertices, and the coincident seam edges
/// Radiance uses to connect holes; degenerate polygons add nothing.
pub fn triangulate(vertices: &[Vec3], out: &mut Vec<[Vec3; 3]>) {
    if vertices.iter().any(|v| !v.is_finite()) {
        return;
    }
    let mut pts: Vec<Vec3> = Vec::with_capacity(vertices.len());
    for &v in vertices {
        if pts.last() != Some(&v) {
            pts.push(v);
        }
    }
    while pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    if pts.len() < 3 {
        return;
    }
    // Newell's normal (area-weighted, valid for concave polygons), relative to
    // the first vertex so that far-away polygons keep their precision.
    let o = pts[0].as_dvec3();
    let rel: Vec<DVec3> = pts.iter().map(|p| p.as_dvec3() - o).collect();
    let n = rel.len();
    let normal: DVec3 = (0..n).map(|i| rel[i].cross(rel[(i + 1) % n])).sum();
    let (lo, hi) = rel
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let scale2 = (hi - lo).length_squared();
    // Zero, tiny or NaN normal: a degenerate polygon.
    if normal.length().partial_cmp(&(1e-12 * scale2)) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let nz = normal.normalize();
    let u = nz.any_orthonormal_vector();
    let v = nz.cross(u); // (u, v, nz) right-handed: the polygon is counter-clockwise in 2D
    let p2: Vec<DVec2> = rel.iter().map(|q| DVec2::new(q.dot(u), q.dot(v))).collect();
    let eps = 1e-12 * scale2;
    let nz32 = nz.as_vec3();
    let mut emit = |i: usize, j: usize, k: usize| {
        // A sliver that is positive in f64 can round to the other winding in
        // f32; keep it facing the polygon's way.
        let t = [pts[i], pts[j], pts[k]];
        if (t[1] - t[0]).cross(t[2] - t[0]).dot(nz32) < 0.0 {
            out.push([t[0], t[2], t[1]]);
        } else {
            out.push(t);
        }
    };
    if is_convex(&p2, eps) {
        for i in 1..n - 1 {
            if orient(p2[0], p2[i], p2[i + 1]) > eps {
                emit(0, i, i + 1);
            }
        }
    } else {
        ear_clip(&p2, eps, &mut emit);
    }
}

/// Convex (allowing collinear vertices) and winding once: every turn is to the
/// left and the turns add up to one full revolution (rules out star shapes).
fn is_convex(p: &[DVec2], eps: f64) -> bool {
    let n = p.len();
    let mut total = 0.0;
    for i in 0..n {
        let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
        let (e0, e1) = (b - a, c - b);
        let cr = e0.perp_dot(e1);
        if cr < -eps {
            return false;
        }
        total += cr.atan2(e0.dot(e1));
    }
    (total - 2.0 * PI).abs() < 1e-6
}

/// Ear clipping on a counter-clockwise simple (or weakly simple) polygon.
/// Zero-area corners are dropped without a triangle; if no valid ear is
/// found after a full pass (numerical trouble), the first convex corner is
/// clipped anyway so the loop always terminates.
fn ear_clip(p: &[DVec2], eps: f64, emit: &mut impl FnMut(usize, usize, usize)) {
    let n = p.len();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut remaining = n;
    let mut cur = 0;
    let mut stall = 0;
    while remaining >= 3 {
        let (a, b, c) = (prev[cur], cur, next[cur]);
        let cr = orient(p[a], p[b], p[c]);
        let (clip, triangle) = if cr.abs() <= eps {
            (true, false)
        } else if cr > 0.0 && (stall > remaining || is_ear(p, &next, a, b, c, eps)) {
            (true, true)
        } else {
            (stall > 2 * remaining, false)
        };
        if clip {
            if triangle {
                emit(a, b, c);
            }
            next[a] = c;
            prev[c] = a;
            remaining -= 1;
            stall = 0;
            cur = c;
        } else {
            stall += 1;
            cur = c;
        }
    }
}

/// No other remaining vertex lies inside or on triangle `abc`; vertices at the
/// same position as a corner (seams) do not count.
fn is_ear(p: &[DVec2], next: &[usize], a: usize, b: usize, c: usize, eps: f64) -> bool {
    let (pa, pb, pc) = (p[a], p[b], p[c]);
    let mut j = next[c];
    while j != a {
        let q = p[j];
        if q != pa
            && q != pb
            && q != pc
            && orient(pa, pb, q) >= -eps
            && orient(pb, pc, q) >= -eps
            && orient(pc, pa, q) >= -eps
        {
            return false;
        }
        j = next[j];
    }
    true
}

/// Area of a shape in scene units²; 0 for distant sources and degenerate shapes.
pub fn area(shape: &Shape) -> f32 {
    SurfaceSampler::new(shape).map_or(0.0, |s| s.area())
}

/// A uniformly distributed point on the shape and its front normal, from two
/// uniform numbers in `[0, 1)`. Triangulates polygons on every call: build a
/// [`SurfaceSampler`] once to sample an emitter repeatedly.
pub fn sample_point(shape: &Shape, u: [f32; 2]) -> Option<(Vec3, Vec3)> {
    SurfaceSampler::new(shape).map(|s| s.sample(u))
}

/// Area-uniform sampler for one surface, built once per emitter so that
/// sampling never allocates.
#[derive(Clone, Debug)]
pub struct SurfaceSampler {
    kind: SamplerKind,
    area: f64,
}

#[derive(Clone, Debug)]
enum SamplerKind {
    /// Triangles with their cumulative area fractions (last = 1).
    Triangles {
        tris: Vec<[Vec3; 3]>,
        cdf: Vec<f64>,
    },
    Analytic(Primitive),
}

/// The point with barycentric weights `b1`, `b2` of vertices 1 and 2, and the triangle's normal.
fn sample_triangle(t: &[Vec3; 3], b1: f64, b2: f64) -> (Vec3, Vec3) {
    let (a, b, c) = (t[0].as_dvec3(), t[1].as_dvec3(), t[2].as_dvec3());
    let p = a + (b - a) * b1 + (c - a) * b2;
    (
        p.as_vec3(),
        (b - a).cross(c - a).normalize_or_zero().as_vec3(),
    )
}

fn triangle_area(t: &[Vec3; 3]) -> f64 {
    let (a, b, c) = (t[0].as_dvec3(), t[1].as_dvec3(), t[2].as_dvec3());
    0.5 * (b - a).cross(c - a).length()
}

impl SurfaceSampler {
    /// `None` for distant sources and shapes with no area.
    pub fn new(shape: &Shape) -> Option<Self> {
        let mut prims = Vec::new();
        primitives(shape, &mut prims);
        let (kind, area) = match prims.as_slice() {
            [] => return None,
            [p @ (Primitive::Sphere { .. } | Primitive::Ring { .. } | Primitive::Cone { .. })] => {
                (SamplerKind::Analytic(*p), p.area())
            }
            _ => {
                let tris: Vec<[Vec3; 3]> = prims
                    .iter()
                    .filter_map(|p| {
                        if let Primitive::Triangle(t) = p {
                            Some(*t)
                        } else {
                            None
                        }
                    })
                    .collect();
                let mut acc = 0.0;
                let mut cdf: Vec<f64> = tris
                    .iter()
                    .map(|t| {
                        acc += triangle_area(t);
                        acc
                    })
                    .collect();
                cdf.iter_mut().for_each(|c| *c /= acc);
                (SamplerKind::Triangles { tris, cdf }, acc)
            }
        };
        (area > 0.0 && area.is_finite()).then_some(SurfaceSampler { kind, area })
    }

    pub fn area(&self) -> f32 {
        self.area as f32
    }

    /// The triangles sampled, if the surface is a mesh (front normal by the
    /// right-hand rule, as [`sample`](Self::sample) returns it).
    pub fn triangles(&self) -> Option<&[[Vec3; 3]]> {
        match &self.kind {
            SamplerKind::Triangles { tris, .. } => Some(tris),
            SamplerKind::Analytic(_) => None,
        }
    }

    /// Point and unit front normal, uniform by area, from `u` in `[0, 1)²`.
    pub fn sample(&self, u: [f32; 2]) -> (Vec3, Vec3) {
        let (u0, u1) = (u[0].clamp(0.0, 1.0) as f64, u[1].clamp(0.0, 1.0) as f64);
        match &self.kind {
            SamplerKind::Triangles { tris, cdf } => {
                let i = cdf.partition_point(|&c| c <= u0).min(tris.len() - 1);
                let lo = if i == 0 { 0.0 } else { cdf[i - 1] };
                // Reuse the position of u0 inside the chosen interval as a fresh uniform number.
                let su = (((u0 - lo) / (cdf[i] - lo)).clamp(0.0, 1.0)).sqrt();
                sample_triangle(&tris[i], su * (1.0 - u1), su * u1)
            }
            SamplerKind::Analytic(prim) => {
                let phi = 2.0 * PI * u1;
                let p = match *prim {
                    Primitive::Sphere { center, radius, .. } => {
                        let z = 1.0 - 2.0 * u0;
                        let s = (1.0 - z * z).max(0.0).sqrt();
                        center.as_dvec3()
                            + DVec3::new(s * phi.cos(), s * phi.sin(), z) * radius as f64
                    }
                    Primitive::Ring {
                        center,
                        normal,
                        r0,
                        r1,
                    } => {
                        let (r0, r1) = (r0 as f64, r1 as f64);
                        let r = (r0 * r0 + u0 * (r1 * r1 - r0 * r0)).sqrt();
                        let (a, b) = normal.as_dvec3().any_orthonormal_pair();
                        center.as_dvec3() + (a * phi.cos() + b * phi.sin()) * r
                    }
                    Primitive::Cone { p0, p1, r0, r1, .. } => {
                        let (p0, p1, r0, r1) = (p0.as_dvec3(), p1.as_dvec3(), r0 as f64, r1 as f64);
                        // The circumference grows linearly with the radius, so the
                        // radius is sampled with density ∝ r (inverse CDF of r²).
                        let h = if (r1 - r0).abs() < 1e-9 * r0.max(r1) {
                            u0
                        } else {
                            let r = (r0 * r0 + u0 * (r1 * r1 - r0 * r0)).sqrt();
                            (r - r0) / (r1 - r0)
                        };
                        let r = r0 + (r1 - r0) * h;
                        let (a, b) = (p1 - p0).normalize().any_orthonormal_pair();
                        p0 + (p1 - p0) * h + (a * phi.cos() + b * phi.sin()) * r
                    }
                    Primitive::Triangle(t) => {
                        let su = u0.sqrt();
                        return sample_triangle(&t, su * (1.0 - u1), su * u1);
                    }
                };
                let p = p.as_vec3();
                (p, prim.normal_at(p))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bench::Pcg32;

    const EPS: f32 = 1e-5;

    fn hit(p: &Primitive, o: [f32; 3], d: [f32; 3]) -> Option<(f32, Vec3, Vec3)> {
        let r = PreparedRay::new(&Ray::new(Vec3::from_array(o), Vec3::from_array(d)));
        let t = p.intersect(&r, f32::INFINITY)?;
        let (pt, n) = p.surface_at(&r, t);
        Some((t, pt, n))
    }

    fn close(a: Vec3, b: [f32; 3]) -> bool {
        (a - Vec3::from_array(b)).abs().max_element() < EPS
    }

    #[test]
    fn sphere_and_bubble_normals() {
        let sphere = Primitive::Sphere {
            center: Vec3::ZERO,
            radius: 2.0,
            inward: false,
        };
        let bubble = Primitive::Sphere {
            center: Vec3::ZERO,
            radius: 2.0,
            inward: true,
        };
        let (t, p, n) = hit(&sphere, [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]).unwrap();
        assert!((t - 3.0).abs() < EPS && close(p, [0.0, 0.0, -2.0]) && close(n, [0.0, 0.0, -1.0]));
        let (_, _, n) = hit(&bubble, [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]).unwrap();
        assert!(close(n, [0.0, 0.0, 1.0]));
        // From the centre: the far side, normal outward for a sphere, inward for a bubble.
        let (t, _, n) = hit(&sphere, [0.0; 3], [0.0, 1.0, 0.0]).unwrap();
        assert!((t - 2.0).abs() < EPS && close(n, [0.0, 1.0, 0.0]));
        let (_, _, n) = hit(&bubble, [0.0; 3], [0.0, 1.0, 0.0]).unwrap();
        assert!(close(n, [0.0, -1.0, 0.0]));
        let off = Primitive::Sphere {
            center: Vec3::new(1.0, 2.0, 3.0),
            radius: 1.0,
            inward: false,
        };
        let (t, p, _) = hit(&off, [1.0, 2.0, 10.0], [0.0, 0.0, -1.0]).unwrap();
        assert!((t - 6.0).abs() < EPS && close(p, [1.0, 2.0, 4.0]));
        assert!(
            hit(&off, [1.0, 2.0, 10.0], [0.0, 0.0, 1.0]).is_none(),
            "sphere behind the ray"
        );
    }

    #[test]
    fn sphere_grazing_rays() {
        let s = Primitive::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inward: false,
        };
        let (t, _, _) = hit(&s, [-5.0, 0.9999, 0.0], [1.0, 0.0, 0.0]).unwrap();
        // Chord half-length sqrt(1 - 0.9999²) ≈ 0.01414.
        assert!((t - (5.0 - 0.014141782)).abs() < 1e-4, "{t}");
        assert!(hit(&s, [-5.0, 1.0001, 0.0], [1.0, 0.0, 0.0]).is_none());
        // Far away, the stable discriminant still finds the sphere.
        let (t, _, _) = hit(&s, [0.0, 0.0, -1.0e5], [0.0, 0.0, 1.0]).unwrap();
        assert!((t - (1.0e5 - 1.0)).abs() < 0.02, "{t}");
    }

    #[test]
    fn ring_hits_between_radii_with_fixed_front_normal() {
        let ring = Primitive::Ring {
            center: Vec3::new(0.0, 0.0, 1.0),
            normal: Vec3::Z,
            r0: 1.0,
            r1: 2.0,
        };
        let (t, p, n) = hit(&ring, [1.5, 0.0, 5.0], [0.0, 0.0, -1.0]).unwrap();
        assert!((t - 4.0).abs() < EPS && close(p, [1.5, 0.0, 1.0]) && close(n, [0.0, 0.0, 1.0]));
        // From below: same front normal (it is not turned towards the ray).
        let (_, _, n) = hit(&ring, [0.0, -1.5, -3.0], [0.0, 0.0, 1.0]).unwrap();
        assert!(close(n, [0.0, 0.0, 1.0]));
        assert!(
            hit(&ring, [0.5, 0.0, 5.0], [0.0, 0.0, -1.0]).is_none(),
            "inside the hole"
        );
        assert!(
            hit(&ring, [2.5, 0.0, 5.0], [0.0, 0.0, -1.0]).is_none(),
            "outside"
        );
        assert!(
            hit(&ring, [1.5, 0.0, 5.0], [1.0, 0.0, 0.0]).is_none(),
            "parallel"
        );
    }

    #[test]
    fn cylinder_and_tube() {
        let cyl = Primitive::Cone {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 0.0, 2.0),
            r0: 1.0,
            r1: 1.0,
            inward: false,
        };
        let tube = Primitive::Cone {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 0.0, 2.0),
            r0: 1.0,
            r1: 1.0,
            inward: true,
        };
        let (t, p, n) = hit(&cyl, [-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap();
        assert!((t - 4.0).abs() < EPS && close(p, [-1.0, 0.0, 1.0]) && close(n, [-1.0, 0.0, 0.0]));
        let (_, _, n) = hit(&tube, [-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap();
        assert!(close(n, [1.0, 0.0, 0.0]));
        // From the axis outwards: far wall, outward normal (+x) for the cylinder.
        let (t, _, n) = hit(&cyl, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap();
        assert!((t - 1.0).abs() < EPS && close(n, [1.0, 0.0, 0.0]));
        assert!(
            hit(&cyl, [-5.0, 0.0, 2.5], [1.0, 0.0, 0.0]).is_none(),
            "beyond the end (open, no caps)"
        );
        // Down the axis of an open cylinder: nothing.
        assert!(hit(&cyl, [0.0, 0.0, -3.0], [0.0, 0.0, 1.0]).is_none());
        // Slanted ray entering through the open end hits the inside wall: z = 2 - 0.5·t... at x = 1.
        let d = Vec3::new(1.0, 0.0, -1.0).normalize();
        let (_, p, _) = hit(&cyl, [0.0, 0.0, 2.5], d.to_array()).unwrap();
        assert!(close(p, [1.0, 0.0, 1.5]), "{p}");
    }

    #[test]
    fn cone_and_cup() {
        // Radius 2 at z = 0 narrowing to a point at z = 2: radius 1 at z = 1.
        let cone = Primitive::Cone {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 0.0, 2.0),
            r0: 2.0,
            r1: 0.0,
            inward: false,
        };
        let cup = Primitive::Cone {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 0.0, 2.0),
            r0: 2.0,
            r1: 0.0,
            inward: true,
        };
        let (t, p, n) = hit(&cone, [-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap();
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!(
            (t - 4.0).abs() < EPS && close(p, [-1.0, 0.0, 1.0]),
            "{t} {p}"
        );
        assert!(close(n, [-s, 0.0, s]), "outward and upward: {n}");
        let (_, _, n) = hit(&cup, [-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap();
        assert!(close(n, [s, 0.0, -s]));
        // Down the axis onto the apex region from above: the tip at z = 2.
        let (t, _, _) = hit(&cone, [0.3, 0.0, 5.0], [0.0, 0.0, -1.0]).unwrap();
        assert!((t - (5.0 - 1.7)).abs() < 1e-4, "radius 0.3 at z = 1.7: {t}");
        assert!(
            hit(&cone, [-5.0, 0.0, 2.5], [1.0, 0.0, 0.0]).is_none(),
            "above the apex"
        );
        // Ray parallel to the side (a = 0 in the quadratic): one linear root.
        let d = Vec3::new(1.0, 0.0, -1.0).normalize();
        let (_, p, _) = hit(&cone, [-3.0, 0.0, 1.5], d.to_array()).unwrap();
        assert!(close(p, [-1.75, 0.0, 0.25]), "{p}");
    }

    #[test]
    fn hit_points_from_far_rays_lie_on_the_surface() {
        // From 1000 units away the rounding of t alone would put `o + t d`
        // about 6e-5 off; the projection brings it back to f32 rounding of p.
        let o = Vec3::new(-600.0, 300.0, 700.0);
        let ring = Primitive::Ring {
            center: Vec3::new(0.5, 0.0, 1.0),
            normal: Vec3::Z,
            r0: 0.0,
            r1: 2.0,
        };
        let cone = Primitive::Cone {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 0.0, 2.0),
            r0: 2.0,
            r1: 0.5,
            inward: false,
        };
        let mut rng = Pcg32::new(8);
        for _ in 0..500 {
            let target = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, 1.0);
            let (_, p, _) = hit(&ring, o.to_array(), (target - o).to_array()).expect("ring");
            assert!((p.z - 1.0).abs() < 3e-7, "{p}");
            // Aim at the cone's wall on the side facing the origin.
            let (h, phi) = (
                2.0 * rng.next_f32(),
                (o.y.atan2(o.x)) + rng.next_f32() - 0.5,
            );
            let wall = Vec3::new(phi.cos(), phi.sin(), 0.0) * (2.0 - 0.75 * h) + Vec3::Z * h;
            let (_, p, _) = hit(&cone, o.to_array(), (wall - o).to_array()).expect("cone");
            let want = 2.0 - 0.75 * p.z;
            assert!((p.truncate().length() - want).abs() < 1e-6, "{p}");
        }
    }

    fn tri_area_sum(tris: &[[Vec3; 3]]) -> f64 {
        tris.iter().map(triangle_area).sum()
    }

    fn poly(v: &[[f32; 2]]) -> Vec<Vec3> {
        v.iter().map(|p| Vec3::new(p[0], p[1], 0.0)).collect()
    }

    fn check_winding(tris: &[[Vec3; 3]], n: Vec3) {
        for t in tris {
            let tn = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
            assert!(tn.dot(n) > 0.999, "triangle {t:?} faces {tn}");
        }
    }

    #[test]
    fn triangulates_convex_and_concave_polygons() {
        let mut tris = Vec::new();
        triangulate(
            &poly(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
            &mut tris,
        );
        assert_eq!(tris.len(), 2);
        assert!((tri_area_sum(&tris) - 1.0).abs() < 1e-6);
        check_winding(&tris, Vec3::Z);
        // L shape of three unit squares, with a collinear vertex at (1, 0).
        let l = poly(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]);
        tris.clear();
        triangulate(&l, &mut tris);
        assert!(
            (tri_area_sum(&tris) - 3.0).abs() < 1e-6,
            "{}",
            tri_area_sum(&tris)
        );
        check_winding(&tris, Vec3::Z);
        // Clockwise input: the front is -z.
        let mut rev = l.clone();
        rev.reverse();
        tris.clear();
        triangulate(&rev, &mut tris);
        assert!((tri_area_sum(&tris) - 3.0).abs() < 1e-6);
        check_winding(&tris, -Vec3::Z);
        // A 5-pointed star (10 vertices, concave): shoelace area by hand is
        // 10 · ½ · R · r · sin 36° for outer radius R = 1, inner r = 0.4.
        let star: Vec<[f32; 2]> = (0..10)
            .map(|i| {
                let a = i as f32 * std::f32::consts::PI / 5.0;
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        tris.clear();
        triangulate(&poly(&star), &mut tris);
        let expect = 10.0 * 0.5 * 0.4 * (36f64).to_radians().sin();
        assert!(
            (tri_area_sum(&tris) - expect).abs() < 1e-5,
            "{} vs {expect}",
            tri_area_sum(&tris)
        );
        assert_eq!(tris.len(), 8);
    }

    #[test]
    fn polygon_with_seamed_hole() {
        // Radiance-style hole: outer square, seam to the hole, hole clockwise, back.
        let v = poly(&[
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 4.0],
            [0.0, 4.0],
            [0.0, 0.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [3.0, 3.0],
            [3.0, 1.0],
            [1.0, 1.0],
        ]);
        let mut tris = Vec::new();
        triangulate(&v, &mut tris);
        assert!(
            (tri_area_sum(&tris) - 12.0).abs() < 1e-5,
            "{}",
            tri_area_sum(&tris)
        );
        check_winding(&tris, Vec3::Z);
        // Nothing covers the hole's centre.
        let down = PreparedRay::new(&Ray::new(Vec3::new(2.0, 2.1, 1.0), -Vec3::Z));
        assert!(tris
            .iter()
            .all(|t| intersect_triangle(&down, t, f32::INFINITY).is_none()));
        let ring = PreparedRay::new(&Ray::new(Vec3::new(0.5, 2.1, 1.0), -Vec3::Z));
        assert_eq!(
            tris.iter()
                .filter(|t| intersect_triangle(&ring, t, f32::INFINITY).is_some())
                .count(),
            1
        );
    }

    #[test]
    fn degenerate_polygons_give_nothing() {
        let mut tris = Vec::new();
        for v in [
            vec![],
            poly(&[[0.0, 0.0], [1.0, 0.0]]),
            poly(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]),
            poly(&[[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]),
            vec![Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)],
        ] {
            triangulate(&v, &mut tris);
            assert!(tris.is_empty(), "{v:?}");
            assert_eq!(
                area(&Shape::Polygon {
                    vertices: v.clone()
                }),
                0.0
            );
            assert!(sample_point(&Shape::Polygon { vertices: v }, [0.5, 0.5]).is_none());
        }
    }

    #[test]
    fn shared_edges_are_watertight() {
        // A planar quad (x + y + z = 6, exactly) split along its diagonal; rays
        // aimed exactly at points on the diagonal must hit one of the halves.
        let q = [
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(5.0, 1.0, 0.0),
            Vec3::new(4.0, 5.0, -3.0),
            Vec3::new(0.0, 4.0, 2.0),
        ];
        let (t1, t2) = ([q[0], q[1], q[2]], [q[0], q[2], q[3]]);
        let mut rng = Pcg32::new(11);
        for _ in 0..20_000 {
            let s = rng.next_f32();
            let target = q[0] + (q[2] - q[0]) * s;
            let o = target + rng.direction() * (1.0 + 10.0 * rng.next_f32());
            let r = PreparedRay::new(&Ray::new(o, target - o));
            let hits = [&t1, &t2]
                .iter()
                .filter(|t| intersect_triangle(&r, t, f32::INFINITY).is_some())
                .count();
            assert!(hits >= 1, "leak at s = {s}, origin {o}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
        /// Star-shaped polygons (random radii at increasing angles) are simple
        /// and often very concave; the triangles must cover the shoelace area.
        #[test]
        fn star_polygons_triangulate_to_their_area(radii in proptest::collection::vec(0.05f64..3.0, 3..60)) {
            let n = radii.len();
            let pts: Vec<[f64; 2]> = radii.iter().enumerate().map(|(i, r)| {
                let a = i as f64 / n as f64 * 2.0 * PI;
                [r * a.cos(), r * a.sin()]
            }).collect();
            let shoelace: f64 = (0..n).map(|i| {
                let (p, q) = (pts[i], pts[(i + 1) % n]);
                0.5 * (p[0] * q[1] - q[0] * p[1])
            }).sum();
            // Tilt the plane so that no coordinate axis is special.
            let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 1.1);
            let v: Vec<Vec3> = pts.iter().map(|p| (rot * DVec3::new(p[0], p[1], 0.0)).as_vec3()).collect();
            let mut tris = Vec::new();
            triangulate(&v, &mut tris);
            proptest::prop_assert!(tris.len() <= n - 2);
            let area = tri_area_sum(&tris);
            proptest::prop_assert!((area - shoelace).abs() < 1e-4 * shoelace.max(1.0), "{} vs {}", area, shoelace);
            check_winding(&tris, (rot * DVec3::Z).as_vec3());
        }

        /// Arbitrary (self-intersecting, degenerate) vertex lists never panic
        /// or loop forever, and give at most n - 2 triangles.
        #[test]
        fn arbitrary_polygons_do_not_panic(v in proptest::collection::vec((-5.0f32..5.0, -5.0f32..5.0, -0.1f32..0.1), 0..40)) {
            let v: Vec<Vec3> = v.into_iter().map(|(x, y, z)| Vec3::new(x, y, z)).collect();
            let mut tris = Vec::new();
            triangulate(&v, &mut tris);
            proptest::prop_assert!(tris.len() <= v.len().saturating_sub(2));
        }
    }

    fn sampler(shape: Shape) -> SurfaceSampler {
        SurfaceSampler::new(&shape).expect("sampler")
    }

    #[test]
    fn areas_by_hand() {
        let l = poly(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]);
        assert!((area(&Shape::Polygon { vertices: l }) - 3.0).abs() < 1e-6);
        let pi = std::f32::consts::PI;
        let sphere = Shape::Sphere {
            center: Vec3::ONE,
            radius: 2.0,
            inward: true,
        };
        assert!((area(&sphere) - 16.0 * pi).abs() < 1e-4);
        let ring = Shape::Ring {
            center: Vec3::ZERO,
            normal: Vec3::Y,
            r0: 1.0,
            r1: 2.0,
        };
        assert!((area(&ring) - 3.0 * pi).abs() < 1e-5);
        let cyl = Shape::Cylinder {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 3.0, 0.0),
            radius: 0.5,
            inward: false,
        };
        assert!((area(&cyl) - 3.0 * pi).abs() < 1e-5);
        // Pointed cone of height 3 and base radius 4: slant 5, area π·4·5.
        let cone = Shape::Cone {
            p0: Vec3::ZERO,
            p1: Vec3::new(0.0, 0.0, 3.0),
            r0: 4.0,
            r1: 0.0,
            inward: false,
        };
        assert!((area(&cone) - 20.0 * pi).abs() < 1e-4);
        assert_eq!(
            area(&Shape::Source {
                dir: Vec3::Z,
                angle: 0.5
            }),
            0.0
        );
    }

    #[test]
    fn samples_lie_on_the_surface_with_front_normals() {
        let mut rng = Pcg32::new(5);
        let c = Vec3::new(1.0, -2.0, 0.5);
        let cone_axis = Vec3::new(1.0, 1.0, 0.0).normalize();
        let shapes = [
            Shape::Sphere {
                center: c,
                radius: 2.0,
                inward: false,
            },
            Shape::Sphere {
                center: c,
                radius: 2.0,
                inward: true,
            },
            Shape::Ring {
                center: c,
                normal: Vec3::new(0.0, 0.6, 0.8),
                r0: 0.5,
                r1: 1.5,
            },
            Shape::Cylinder {
                p0: c,
                p1: c + cone_axis * 3.0,
                radius: 0.7,
                inward: false,
            },
            Shape::Cone {
                p0: c,
                p1: c + cone_axis * 3.0,
                r0: 1.0,
                r1: 0.25,
                inward: true,
            },
        ];
        for shape in shapes {
            let s = sampler(shape.clone());
            for _ in 0..2000 {
                let (p, n) = s.sample([rng.next_f32(), rng.next_f32()]);
                assert!((n.length() - 1.0).abs() < 1e-5);
                match shape {
                    Shape::Sphere { inward, .. } => {
                        assert!(((p - c).length() - 2.0).abs() < 1e-5);
                        let out = (p - c).normalize();
                        assert!(n.dot(out) * if inward { -1.0 } else { 1.0 } > 0.9999);
                    }
                    Shape::Ring { normal, .. } => {
                        assert!((p - c).dot(normal).abs() < 1e-5);
                        let r = (p - c).length();
                        assert!((0.5 - 1e-5..=1.5 + 1e-5).contains(&r));
                        assert!(n.dot(normal) > 0.9999);
                    }
                    Shape::Cylinder { .. } | Shape::Cone { .. } => {
                        let (r0, r1, inward) = match shape {
                            Shape::Cone { r0, r1, inward, .. } => (r0, r1, inward),
                            _ => (0.7, 0.7, false),
                        };
                        let h = (p - c).dot(cone_axis);
                        assert!((-1e-5..=3.0 + 1e-5).contains(&h));
                        let radial = (p - c) - cone_axis * h;
                        let want_r = r0 + (r1 - r0) * h / 3.0;
                        assert!((radial.length() - want_r).abs() < 1e-4);
                        // The normal leans away from the axis (towards it when inward).
                        assert!(n.dot(radial.normalize()) * if inward { -1.0 } else { 1.0 } > 0.9);
                    }
                    _ => unreachable!(),
                }
            }
        }
    }

    /// Chi-square statistic of observed counts against equal expectations.
    fn chi2(counts: &[u32], total: u32, fractions: &[f64]) -> f64 {
        counts
            .iter()
            .zip(fractions)
            .map(|(&c, &f)| (c as f64 - f * total as f64).powi(2) / (f * total as f64))
            .sum()
    }

    #[test]
    fn polygon_sampling_is_uniform() {
        // L shape split by ear clipping into unequal triangles; 12 half-unit
        // cells of equal area. The 99.9 % point of χ² with 11 dof is 31.3.
        let l = poly(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]);
        let s = sampler(Shape::Polygon { vertices: l });
        let mut rng = Pcg32::new(9);
        let n = 60_000;
        let mut cells = std::collections::HashMap::new();
        for _ in 0..n {
            let (p, nrm) = s.sample([rng.next_f32(), rng.next_f32()]);
            assert!(nrm.dot(Vec3::Z) > 0.9999 && p.z.abs() < 1e-6);
            let key = ((p.x * 2.0).floor() as i32, (p.y * 2.0).floor() as i32);
            *cells.entry(key).or_insert(0u32) += 1;
        }
        assert_eq!(cells.len(), 12, "{cells:?}");
        let counts: Vec<u32> = cells.values().copied().collect();
        let x2 = chi2(&counts, n, &[1.0 / 12.0; 12]);
        assert!(x2 < 31.3, "chi² = {x2}");
    }

    #[test]
    fn analytic_sampling_is_uniform() {
        let mut rng = Pcg32::new(21);
        let n = 40_000u32;
        // Fractions of area by hand: a sphere's cap above z = 0.5·r holds 1/4;
        // a ring's inner part out to sqrt((r0²+r1²)/2) holds 1/2; a pointed
        // cone's half nearer the apex (radius ≤ R/2) holds 1/4.
        type Case = (Shape, f64, Box<dyn Fn(Vec3) -> bool>);
        let cases: [Case; 3] = [
            (
                Shape::Sphere {
                    center: Vec3::ZERO,
                    radius: 1.0,
                    inward: false,
                },
                0.25,
                Box::new(|p: Vec3| p.z > 0.5),
            ),
            (
                Shape::Ring {
                    center: Vec3::ZERO,
                    normal: Vec3::Z,
                    r0: 1.0,
                    r1: 3.0,
                },
                0.5,
                Box::new(|p: Vec3| p.length() < 5f32.sqrt()),
            ),
            (
                Shape::Cone {
                    p0: Vec3::ZERO,
                    p1: Vec3::Z * 2.0,
                    r0: 0.0,
                    r1: 1.0,
                    inward: false,
                },
                0.25,
                Box::new(|p: Vec3| p.z < 1.0),
            ),
        ];
        for (shape, frac, inside) in cases {
            let s = sampler(shape.clone());
            let k = (0..n)
                .filter(|_| inside(s.sample([rng.next_f32(), rng.next_f32()]).0))
                .count() as u32;
            let x2 = chi2(&[k, n - k], n, &[frac, 1.0 - frac]);
            // 99.9 % point of χ² with 1 dof is 10.8.
            assert!(x2 < 10.8, "{} chi² = {x2} ({k} of {n})", shape.type_name());
        }
    }
}
