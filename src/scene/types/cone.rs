//! The surfaces of Radiance's cone.c: `cylinder` and `tube` (end points and
//! a radius), `cone` and `cup` (end points and two radii; equal radii make
//! a cylinder) and `ring` (centre, normal and two radii). `tube` and `cup`
//! are the inside-out twins; negative radii turn a surface inside out.

use super::{norm, signed_radius, sub, unit, v3, FTINY};
use crate::scene::model::Shape;
use glam::Vec3;

pub(super) fn cylinder(r: &[f64], inward: bool) -> Result<Shape, (usize, String)> {
    let (radius, inward) = signed_radius(r, 6, inward)?;
    let (p0, p1) = ends(r)?;
    Ok(Shape::Cylinder { p0, p1, radius, inward })
}

pub(super) fn cone(r: &[f64], inward: bool) -> Result<Shape, (usize, String)> {
    let (s0, s1) = radius_signs(r)?;
    let negative = s0 < 0.0 || s1 < 0.0;
    let (r0, r1) = (r[6] * s0, r[7] * s1);
    let (p0, p1) = ends(r)?;
    let inward = inward ^ negative;
    Ok(if (r1 - r0).abs() <= FTINY {
        Shape::Cylinder {
            p0,
            p1,
            radius: r0 as f32,
            inward,
        }
    } else {
        Shape::Cone {
            p0,
            p1,
            r0: r0 as f32,
            r1: r1 as f32,
            inward,
        }
    })
}

pub(super) fn ring(r: &[f64], _inward: bool) -> Result<Shape, (usize, String)> {
    let (s0, s1) = radius_signs(r)?;
    if s0 < 0.0 || s1 < 0.0 {
        return Err((6, format!("has negative radii {} and {}", r[6], r[7])));
    }
    let (r0, r1) = (r[6] * s0, r[7] * s1);
    if (r1 - r0).abs() <= FTINY {
        return Err((6, format!("has equal inner and outer radii ({r0})")));
    }
    let normal = unit([r[3], r[4], r[5]]).ok_or((3, "has a zero normal".to_string()))?;
    Ok(Shape::Ring {
        center: v3(r),
        normal,
        r0: r0.min(r1) as f32,
        r1: r0.max(r1) as f32,
    })
}

/// The signs (-1, 0 or 1, within `FTINY`) of the two radii in reals 6 and
/// 7, which may not both be zero nor opposite.
fn radius_signs(r: &[f64]) -> Result<(f64, f64), (usize, String)> {
    let sgn = |x: f64| {
        if x < -FTINY {
            -1.0
        } else if x > FTINY {
            1.0
        } else {
            0.0
        }
    };
    let (s0, s1) = (sgn(r[6]), sgn(r[7]));
    if s0 + s1 == 0.0 {
        return Err((
            6,
            format!(
                "has illegal radii {} and {}: not both may be zero, nor of opposite sign",
                r[6], r[7]
            ),
        ));
    }
    Ok((s0, s1))
}

/// The two end points, which must differ.
fn ends(r: &[f64]) -> Result<(Vec3, Vec3), (usize, String)> {
    if norm(sub(&r[3..6], &r[..3])) == 0.0 {
        return Err((0, "has zero length (both end points are the same)".into()));
    }
    Ok((v3(r), v3(&r[3..])))
}

#[cfg(test)]
mod tests {
    use crate::scene::types::tests::shape;
    use crate::scene::Shape;
    use glam::Vec3;

    #[test]
    fn radiance_radius_rules() {
        assert_eq!(
            shape("tube t 0 0 7 0 0 0 1 0 0 -1").unwrap(),
            Shape::Cylinder {
                p0: Vec3::ZERO,
                p1: Vec3::X,
                radius: 1.0,
                inward: false
            }
        );
        assert_eq!(
            shape("cone c 0 0 8 0 0 0 1 0 0 -1 -2").unwrap(),
            Shape::Cone {
                p0: Vec3::ZERO,
                p1: Vec3::X,
                r0: 1.0,
                r1: 2.0,
                inward: true
            }
        );
        assert_eq!(
            shape("cone c 0 0 8 0 0 0 1 0 0 1 1").unwrap(),
            Shape::Cylinder {
                p0: Vec3::ZERO,
                p1: Vec3::X,
                radius: 1.0,
                inward: false
            }
        );
        assert_eq!(
            shape("ring r 0 0 8 0 0 0 0 3 0 2 0").unwrap(),
            Shape::Ring {
                center: Vec3::ZERO,
                normal: Vec3::Y,
                r0: 0.0,
                r1: 2.0
            }
        );
        for (bad, msg) in [
            ("cylinder c 0 0 7 0 0 0 0 0 0 1", "t.rad:1: cylinder 'c' has zero length (both end points are the same)"),
            ("cone c 0 0 8 0 0 0 0 0 1 0 0", "t.rad:1: cone 'c' has illegal radii 0 and 0: not both may be zero, nor of opposite sign"),
            ("cone c 0 0 8 0 0 0 0 0 1 1 -1", "t.rad:1: cone 'c' has illegal radii 1 and -1: not both may be zero, nor of opposite sign"),
            ("ring r 0 0 8 0 0 0 0 0 1 -1 -2", "t.rad:1: ring 'r' has negative radii -1 and -2"),
            ("ring r 0 0 8 0 0 0 0 0 0 0 1", "t.rad:1: ring 'r' has a zero normal"),
            ("ring r 0 0 8 0 0 0 0 0 1 1 1", "t.rad:1: ring 'r' has equal inner and outer radii (1)"),
        ] {
            assert_eq!(shape(bad).unwrap_err(), msg);
        }
    }
}
