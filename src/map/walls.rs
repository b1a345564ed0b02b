//! Walls across a lookup's disc, found by short rays, so that photons on
//! the same plane beyond a wall of zero thickness are not counted.
//!
//! A floor polygon that runs under a partition belongs to both rooms: its
//! photons in the next room lie on the query's plane and face its way, so
//! no test on the photon and the query alone ([`OnSurface`]) can reject
//! them. After the first search gives the radius r, [`WALL_RAYS`] rays
//! leave x (lifted by [`LIFT`] r along n) in the tangent plane, up to r.
//! A surface they meet that stands at more than 60° to n (a photon there
//! would fail the normal test) is a wall: its plane clips the disc, the
//! search is made again without the photons behind it, and the kernel is
//! normalised over the part of the disc in front of the walls
//! ([`Walls::kernel_share`]). At the foot of a wall this also removes the
//! usual underestimate of a disc half empty.
//!
//! [`OnSurface`]: super::estimate::OnSurface

use crate::geometry::{Intersector, Ray};
use glam::{Vec3, Vec4};
use std::sync::LazyLock;

/// Rays per lookup, evenly spaced in azimuth.
pub const WALL_RAYS: usize = 8;
/// Height of the rays above the surface, relative to the radius: below a
/// wall's foot gap of that size the wall is found.
pub const LIFT: f32 = 0.01;
/// Points of the disc over which the kernel's share in front of the walls
/// is summed (a sunflower pattern: even in area).
const SHARE_POINTS: usize = 256;

/// Up to [`WALL_RAYS`] clipping planes; a photon at p is kept when
/// w·p ≥ c − tol for each (w, c), w facing the query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walls {
    planes: [Vec4; WALL_RAYS],
    len: usize,
}

impl Walls {
    pub const NONE: Walls = Walls { planes: [Vec4::ZERO; WALL_RAYS], len: 0 };

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn len(&self) -> usize {
        self.len
    }

    /// The walls within `r` of `x` (unit normal `n`) that `accel` finds.
    pub fn find(accel: &dyn Intersector, x: Vec3, n: Vec3, r: f32) -> Walls {
        let mut walls = Walls::NONE;
        if !(r > 0.0 && r.is_finite()) {
            return walls;
        }
        let (t, b) = n.any_orthonormal_pair();
        let o = x + n * (LIFT * r);
        // Planes within this of one already found are the same wall.
        let tol = 1e-3 * r;
        for k in 0..WALL_RAYS {
            let a = k as f32 * (std::f32::consts::TAU / WALL_RAYS as f32);
            let d = t * a.cos() + b * a.sin();
            let Some(hit) = accel.intersect(&Ray::new(o, d), r) else { continue };
            if hit.n.dot(n).abs() >= super::estimate::NORMAL_COS {
                continue; // the query's own surface curving up, or one parallel to it
            }
            let w = if hit.n.dot(x - hit.p) >= 0.0 { hit.n } else { -hit.n };
            let c = w.dot(hit.p) - tol;
            let plane = w.extend(c);
            if walls.planes[..walls.len].iter().any(|q| q.truncate().dot(w) > 0.9995 && (q.w - c).abs() < tol) {
                continue;
            }
            walls.planes[walls.len] = plane;
            walls.len += 1;
        }
        walls
    }

    /// Whether a photon at `p` is in front of every wall.
    #[inline(always)]
    pub fn keeps(&self, p: Vec3) -> bool {
        self.planes[..self.len].iter().all(|q| q.truncate().dot(p) >= q.w)
    }

    /// The share of the kernel's weight over the disc of radius `r` about
    /// `x` in the tangent plane of `n` that lies in front of the walls:
    /// (box, Epanechnikov). Both 1 without walls.
    pub fn kernel_share(&self, x: Vec3, n: Vec3, r: f32) -> (f32, f32) {
        if self.len == 0 {
            return (1.0, 1.0);
        }
        let (t, b) = n.any_orthonormal_pair();
        let (mut boxed, mut epa, mut epa_all) = (0usize, 0.0f32, 0.0f32);
        for &(u, v, rho2) in SUNFLOWER.iter() {
            let w = 1.0 - rho2;
            epa_all += w;
            if self.keeps(x + (t * u + b * v) * r) {
                boxed += 1;
                epa += w;
            }
        }
        // Never 0: the query point itself is in front of its walls.
        ((boxed as f32 / SHARE_POINTS as f32).max(1.0 / SHARE_POINTS as f32), (epa / epa_all).max(1.0 / SHARE_POINTS as f32))
    }
}

/// The unit disc's sunflower points (u, v, u² + v²).
static SUNFLOWER: LazyLock<[(f32, f32, f32); SHARE_POINTS]> = LazyLock::new(|| {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    std::array::from_fn(|i| {
        let rho2 = (i as f64 + 0.5) / SHARE_POINTS as f64;
        let (s, c) = (i as f64 * golden).sin_cos();
        let rho = rho2.sqrt();
        ((rho * c) as f32, (rho * s) as f32, rho2 as f32)
    })
});

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::SurfacePoint;
    use crate::geometry::Hit;

    /// One infinite plane w·p = c, as an intersector.
    struct Plane {
        w: Vec3,
        c: f32,
    }

    impl Intersector for Plane {
        fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit> {
            let t = (self.c - self.w.dot(ray.o)) / self.w.dot(ray.d);
            (t > 0.0 && t < tmax).then(|| Hit::new(t, SurfacePoint { p: ray.o + ray.d * t, n: self.w, uv: glam::Vec2::ZERO, tangent: self.w.any_orthogonal_vector() }, 0))
        }
        fn backend(&self) -> &'static str {
            "plane"
        }
    }

    #[test]
    fn a_wall_across_the_disc_clips_it_by_the_segment_beyond() {
        // Floor z = 0 (n = +z), a wall x = 0.5 within r = 1, either side facing the query.
        let (x, n, r, d) = (Vec3::ZERO, Vec3::Z, 1.0, 0.5f32);
        for w in [Vec3::X, -Vec3::X] {
            let walls = Walls::find(&Plane { w, c: w.x * d }, x, n, r);
            assert_eq!(walls.len(), 1, "{walls:?}");
            assert!(walls.keeps(Vec3::new(0.49, 0.3, 0.0)) && walls.keeps(Vec3::new(0.5, 0.0, 0.0)));
            assert!(!walls.keeps(Vec3::new(0.52, 0.0, 0.0)) && !walls.keeps(Vec3::new(0.9, -0.2, 0.0)));
            // Box: the circular segment beyond d, (acos d − d √(1 − d²)) / π.
            let beyond = (d.acos() - d * (1.0 - d * d).sqrt()) / std::f32::consts::PI;
            // Epanechnikov (weight 1 − ρ², total π/2): the segment's weight
            // ∫_d^1 (4/3)(1 − u²)^{3/2} du, over π/2 (midpoint rule).
            let steps = 20000;
            let h = (1.0 - d as f64) / steps as f64;
            let seg: f64 = (0..steps).map(|i| d as f64 + (i as f64 + 0.5) * h).map(|u| (4.0 / 3.0) * (1.0 - u * u).powf(1.5) * h).sum();
            let beyond_epa = seg / std::f64::consts::FRAC_PI_2;
            let (boxed, epa) = walls.kernel_share(x, n, r);
            assert!((boxed - (1.0 - beyond)).abs() < 0.01, "{boxed} against {}", 1.0 - beyond);
            assert!((epa as f64 - (1.0 - beyond_epa)).abs() < 0.01, "{epa} against {}", 1.0 - beyond_epa);
        }
    }

    #[test]
    fn walls_out_of_reach_or_near_the_surface_s_own_slope_are_none() {
        let (x, n) = (Vec3::ZERO, Vec3::Z);
        assert!(Walls::find(&Plane { w: Vec3::X, c: 1.5 }, x, n, 1.0).is_empty());
        // A surface at 30° to n (the normal test would keep its photons) is not a wall; one at 70° is.
        for (deg, wall) in [(30.0f32, false), (70.0, true)] {
            let w = Vec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
            let found = Walls::find(&Plane { w, c: w.dot(Vec3::new(0.5, 0.0, 0.0)) }, x, n, 1.0);
            assert_eq!(!found.is_empty(), wall, "{deg}°: {found:?}");
        }
        assert_eq!(Walls::NONE.kernel_share(x, n, 1.0), (1.0, 1.0));
    }
}
