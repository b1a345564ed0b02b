//! Ray intersection of the primitives: the watertight triangle test, the
//! analytic quadrics in f64, and the hit point projected back onto the
//! surface with its front normal.

use super::Primitive;
use crate::geometry::Ray;
use glam::{DVec3, Vec2, Vec3, Vec3A};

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

    /// The surface point of a hit at `t` found by [`Primitive::intersect`].
    pub fn surface_at(&self, r: &PreparedRay, t: f32) -> SurfacePoint {
        let p = match self {
            // Barycentric interpolation keeps the point on the triangle's plane.
            Primitive::Triangle(v) => {
                return match intersect_triangle(r, v, f32::INFINITY) {
                    Some((_, b)) => SurfacePoint::on_triangle(v, v[0] * b[0] + v[1] * b[1] + v[2] * b[2], [b[1], b[2]]),
                    None => SurfacePoint::on_triangle(v, r.o + r.d * t, [0.0; 2]),
                }
            }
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
        let n = self.normal_at(p);
        let (uv, tangent) = self.parameters(p);
        SurfacePoint { p, n, uv, tangent }
    }

    /// Surface (u, v) and the unit tangent along u of an analytic shape at a
    /// point on it. u ∈ [0, 1) turns once around the centre or axis (spheres
    /// about +z from +x; rings and cones from the first vector of
    /// `any_orthonormal_pair` of the normal or axis); v is θ/π on spheres,
    /// (r − r0)/(r1 − r0) on rings and the fraction of the way from `p0` to
    /// `p1` on cones.
    fn parameters(&self, p: Vec3) -> (Vec2, Vec3) {
        let turn = |x: f32, y: f32| (y.atan2(x) * (0.5 * std::f32::consts::FRAC_1_PI)).rem_euclid(1.0);
        // d/du of a cos φ + b sin φ, with a fallback where φ is undefined.
        let along = |a: Vec3, b: Vec3, x: f32, y: f32| (b * x - a * y).try_normalize().unwrap_or(b);
        match *self {
            Primitive::Triangle(_) => (Vec2::ZERO, Vec3::ZERO),
            Primitive::Sphere { center, radius, .. } => {
                let q = (p - center) / radius;
                let v = q.z.clamp(-1.0, 1.0).acos() * std::f32::consts::FRAC_1_PI;
                (Vec2::new(turn(q.x, q.y), v), along(Vec3::X, Vec3::Y, q.x, q.y))
            }
            Primitive::Ring { center, normal, r0, r1 } => {
                let (a, b) = normal.any_orthonormal_pair();
                let q = p - center;
                let (x, y) = (q.dot(a), q.dot(b));
                (Vec2::new(turn(x, y), (q.length() - r0) / (r1 - r0)), along(a, b, x, y))
            }
            Primitive::Cone { p0, p1, .. } => {
                let axis = (p1 - p0).normalize_or_zero();
                let (a, b) = axis.any_orthonormal_pair();
                let q = p - p0;
                let (x, y) = (q.dot(a), q.dot(b));
                (Vec2::new(turn(x, y), q.dot(axis) / (p1 - p0).length()), along(a, b, x, y))
            }
        }
    }
}

/// Where a ray meets a primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub p: Vec3,
    /// Unit front normal.
    pub n: Vec3,
    /// Surface parameters (triangles: the barycentric weights of vertices 1 and 2).
    pub uv: Vec2,
    /// Tangent along u, perpendicular to `n`: unit for analytic shapes, a
    /// triangle's first edge as it is (normalised only when asked, by `Hit::frame`).
    pub tangent: Vec3,
}

impl SurfacePoint {
    /// The point `p` with parameters `uv` on triangle `v` (tangent along its first edge).
    pub fn on_triangle(v: &[Vec3; 3], p: Vec3, uv: [f32; 2]) -> Self {
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
        SurfacePoint { p, n, uv: Vec2::from_array(uv), tangent: v[1] - v[0] }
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
        let sp = p.surface_at(&r, t);
        Some((t, sp.p, sp.n))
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

    #[test]
    fn hits_carry_uv_and_an_orthonormal_frame() {
        let prims = [
            Primitive::Triangle([Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 0.0)]),
            Primitive::Sphere { center: Vec3::new(0.5, 0.0, 0.0), radius: 2.0, inward: true },
            Primitive::Ring { center: Vec3::ZERO, normal: Vec3::new(0.0, 0.6, 0.8), r0: 0.5, r1: 2.0 },
            Primitive::Cone { p0: Vec3::new(0.0, 0.0, -1.0), p1: Vec3::new(0.3, 0.2, 1.0), r0: 2.0, r1: 1.0, inward: false },
        ];
        let mut rng = Pcg32::new(12);
        for prim in prims {
            let mut hits = 0;
            for _ in 0..2000 {
                let o = rng.direction() * 6.0;
                let target = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5;
                let r = PreparedRay::new(&Ray::new(o, target - o));
                let Some(t) = prim.intersect(&r, f32::INFINITY) else { continue };
                hits += 1;
                let sp = prim.surface_at(&r, t);
                let unit = sp.tangent.normalize_or_zero();
                assert!(unit.length() > 0.5 && unit.dot(sp.n).abs() < 1e-4, "{prim:?}: {sp:?}");
                assert!(matches!(prim, Primitive::Triangle(_)) || (sp.tangent.length() - 1.0).abs() < 1e-5, "{prim:?}: {sp:?}");
                assert!(sp.uv.cmpge(Vec2::splat(-1e-6)).all() && sp.uv.cmple(Vec2::splat(1.0 + 1e-6)).all(), "{sp:?}");
                match prim {
                    // Triangles: (u, v) are the barycentric weights of vertices 1 and 2.
                    Primitive::Triangle(v) => {
                        let q = v[0] + (v[1] - v[0]) * sp.uv.x + (v[2] - v[0]) * sp.uv.y;
                        assert!((q - sp.p).length() < 1e-5);
                    }
                    // Analytic shapes: moving along the tangent increases u.
                    _ => {
                        let du = (prim.parameters(sp.p + sp.tangent * 1e-3).0.x - sp.uv.x + 0.5).rem_euclid(1.0) - 0.5;
                        assert!(du > 0.0, "{prim:?}: u does not grow along the tangent ({du})");
                    }
                }
            }
            assert!(hits > 100, "{prim:?}: {hits} hits");
        }
        // A sphere's poles are v = 0 (+z) and v = 1 (−z).
        let s = Primitive::Sphere { center: Vec3::ZERO, radius: 1.0, inward: false };
        assert!((s.parameters(Vec3::Z).0.y).abs() < 1e-6 && (s.parameters(-Vec3::Z).0.y - 1.0).abs() < 1e-6);
    }

}
