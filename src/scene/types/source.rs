//! `source`: a distant source by its direction and full angle in degrees.

use super::unit;
use crate::scene::model::Shape;

pub(super) fn source(r: &[f64], _inward: bool) -> Result<Shape, (usize, String)> {
    let dir = unit([r[0], r[1], r[2]]).ok_or((0, "has a zero direction".to_string()))?;
    Ok(Shape::Source {
        dir,
        angle: r[3] as f32,
    })
}

#[cfg(test)]
mod tests {
    use crate::scene::types::tests::shape;

    #[test]
    fn a_zero_direction_is_an_error() {
        assert_eq!(shape("source s 0 0 4 0 0 0 1").unwrap_err(), "t.rad:1: source 's' has a zero direction");
    }
}
