//! Area-uniform sampling of a surface (for emission) and the areas of
//! shapes and primitives.

use super::{primitives, Primitive};
use crate::scene::Shape;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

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

pub(super) fn triangle_area(t: &[Vec3; 3]) -> f64 {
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

impl Primitive {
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
}

#[cfg(test)]
mod tests {
    use super::super::triangulate::tests::poly;
    use super::*;
    use crate::geometry::bench::Pcg32;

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
