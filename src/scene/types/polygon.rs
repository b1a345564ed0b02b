//! `polygon`: a planar polygon from its vertices (face.c).

use super::{norm, sub, v3, FTINY};
use crate::scene::model::Shape;

pub(super) fn polygon(r: &[f64], _inward: bool) -> Result<Shape, (usize, String)> {
    let mut n = r.len() / 3;
    // A closing vertex that repeats the first is dropped, as Radiance does.
    if n > 3 && norm(sub(&r[..3], &r[3 * n - 3..])) <= FTINY {
        n -= 1;
    }
    Ok(Shape::Polygon {
        vertices: r[..3 * n].chunks_exact(3).map(v3).collect(),
    })
}

#[cfg(test)]
mod tests {
    use crate::scene::types::tests::shape;
    use crate::scene::Shape;
    use glam::Vec3;

    #[test]
    fn a_closing_vertex_is_dropped() {
        let closed = shape("polygon p 0 0 12 0 0 0 1 0 0 0 1 0 0 0 0").unwrap();
        assert_eq!(
            closed,
            Shape::Polygon {
                vertices: vec![Vec3::ZERO, Vec3::X, Vec3::Y]
            }
        );
    }
}
