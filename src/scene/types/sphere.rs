//! `sphere` and `bubble` (its inside-out twin): centre and radius (sphere.c).

use super::{signed_radius, v3};
use crate::scene::model::Shape;

pub(super) fn sphere(r: &[f64], inward: bool) -> Result<Shape, (usize, String)> {
    let (radius, inward) = signed_radius(r, 3, inward)?;
    Ok(Shape::Sphere {
        center: v3(r),
        radius,
        inward,
    })
}

#[cfg(test)]
mod tests {
    use crate::scene::types::tests::shape;
    use crate::scene::Shape;
    use glam::Vec3;

    #[test]
    fn radiance_radius_rules() {
        assert_eq!(
            shape("sphere s 0 0 4 0 0 0 -2").unwrap(),
            Shape::Sphere {
                center: Vec3::ZERO,
                radius: 2.0,
                inward: true
            }
        );
        assert_eq!(shape("sphere s 0 0 4 0 0 0 0").unwrap_err(), "t.rad:1: sphere 's' has zero radius (0)");
    }
}
