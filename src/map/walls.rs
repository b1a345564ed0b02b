//! Walls across a lookup's disc, found by short rays, so that photons on
//! the same plane beyond a wall of zero thickness are not counted.
//!
//! A floor polygon that runs under a partition belongs to both rooms: its
//! photons in the next room lie on the query's plane and face its way, so
//! no test on the photon and the query alone ([`OnSurface`]) can reject
//! them. After the first search gives the radius r, [`WALL_RAYS`] rays
//! leave x (lifted by [`LIFT`] r along n) in the tangent plane, up to r.
//! A surface they meet that stands at more than 60° to n (a photon there
//! would fail the normal test) is a wall: its plane clips the disc, and
//! the search is made again without the photons behind it.
//!
//! The kernel is still normalised over the whole disc, as Radiance's is. At
//! the foot of a wall the light often changes steeply (a block's face by
//! the floor its block shades), and normalising over the disc's part in
//! front of the walls was unbiased only for an even density: on the
//! Cornell box's short block, 1 mm above the floor, it gave 0.18 W/m²
//! against Radiance's 0.095, where the whole disc gives 0.095.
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

/// The rays' azimuths (cos, sin), evenly spaced: made once, not per lookup.
static AZIMUTHS: LazyLock<[(f32, f32); WALL_RAYS]> = LazyLock::new(|| {
    std::array::from_fn(|k| {
        let a = k as f32 * (std::f32::consts::TAU / WALL_RAYS as f32);
        (a.cos(), a.sin())
    })
});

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
        for &(cos, sin) in AZIMUTHS.iter() {
            let d = t * cos + b * sin;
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
}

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
    fn a_wall_across_the_disc_is_found_from_either_side() {
        // Floor z = 0 (n = +z), a wall x = 0.5 within r = 1, either side facing the query.
        let (x, n) = (Vec3::ZERO, Vec3::Z);
        for w in [Vec3::X, -Vec3::X] {
            let walls = Walls::find(&Plane { w, c: w.x * 0.5 }, x, n, 1.0);
            assert_eq!(walls.len(), 1, "{walls:?}");
            assert!(walls.keeps(Vec3::new(0.49, 0.3, 0.0)) && walls.keeps(Vec3::new(0.5, 0.0, 0.0)));
            assert!(!walls.keeps(Vec3::new(0.52, 0.0, 0.0)) && !walls.keeps(Vec3::new(0.9, -0.2, 0.0)));
        }
    }

    /// A floor z = 0 whose photons beyond a wall x = 0.5 of zero thickness
    /// carry 10 times the flux (the next room): with the wall, lookups near
    /// it give exactly what a map of the near side alone gives; without it
    /// they take in the far side's light.
    #[test]
    fn lookups_by_a_thin_wall_see_their_own_side_only() {
        use crate::base::photon::Photon;
        use crate::base::sampling::Rng;
        use crate::map::estimate::{Estimator, EstimatorSettings, Kernel, PhotonFilter, Quantity};
        use crate::map::kdtree::{Neighbours, PhotonTree};
        let mut rng = Rng::new(1, 1);
        // 200k photons of 1e-5 W on the unit square (2 W/m²), 1e-4 W beyond
        // the wall, none within 1 mm of it (the planes' tolerance).
        let photons: Vec<Photon> = (0..200_000)
            .map(|_| Vec3::new(rng.next_f32(), rng.next_f32(), 0.0))
            .filter(|p| (p.x - 0.5).abs() > 1e-3)
            .map(|p| Photon::new(p, 1.0, [if p.x > 0.5 { 1e-4 } else { 1e-5 }; 3], Vec3::Z, 0, 0))
            .collect();
        let near: Vec<Photon> = photons.iter().filter(|p| p.pos().x < 0.5).copied().collect();
        let (both, near) = (PhotonTree::build(photons), PhotonTree::build(near));
        let wall = Plane { w: Vec3::X, c: 0.5 };
        let mut nb = Neighbours::with_capacity(400);
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            let st = EstimatorSettings { n: 400, max_radius: f32::INFINITY, kernel, time_scale: 1.0, c: 1.0, meters_per_unit: 1.0, late_factor: 1 };
            let walled = Estimator::new(&both, st.clone(), PhotonFilter::default()).with_walls(&wall);
            let leaky = Estimator::new(&both, st.clone(), PhotonFilter::default());
            let alone = Estimator::new(&near, st, PhotonFilter::default());
            // r ≈ 0.025 for 400 photons: points 0.002 to 0.02 from the wall.
            for gap in [0.002f32, 0.01, 0.02] {
                for i in 0..16 {
                    let x = Vec3::new(0.5 - gap, 0.1 + 0.05 * i as f32, 0.0);
                    let e = |est: &Estimator<'_, Vec<Photon>>, nb: &mut Neighbours| est.irradiance(Quantity::Steady, x, Vec3::Z, 0.0, nb)[0];
                    let (w, l, a) = (e(&walled, &mut nb), e(&leaky, &mut nb), e(&alone, &mut nb));
                    // The same photons (summed in another order).
                    assert!((w - a).abs() <= 1e-5 * a, "{kernel:?} at {x}: {w} W/m² with the wall, {a} without the far side");
                    assert!(l > 1.05 * a, "{kernel:?} at {x}: {l} W/m² without the wall");
                }
            }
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
    }
}
