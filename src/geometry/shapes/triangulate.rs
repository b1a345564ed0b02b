//! Triangulation of planar Radiance polygons (fan for convex ones, ear
//! clipping otherwise), keeping the polygon's winding.

use glam::{DVec2, DVec3, Vec3};
use std::f64::consts::PI;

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

#[cfg(test)]
pub(super) mod tests {
    use super::super::sample::triangle_area;
    use super::super::{area, intersect_triangle, sample_point, PreparedRay};
    use super::*;
    use crate::geometry::Ray;
    use crate::scene::Shape;

    fn tri_area_sum(tris: &[[Vec3; 3]]) -> f64 {
        tris.iter().map(triangle_area).sum()
    }

    pub(in crate::geometry::shapes) fn poly(v: &[[f32; 2]]) -> Vec<Vec3> {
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
}
