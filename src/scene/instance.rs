//! Instanced geometry in the model (Radiance's `instance`): geometry stored
//! once ([`Object`], an octree's surfaces in its own coordinates) and placed
//! by [`Instance`]s, each a transform of it.
//!
//! Hits on instanced geometry report surface indices after those of
//! `Scene::surfaces`: instance `i`'s local surface `j` is
//! `surfaces.len() + blocks[i.block].first + j`. A [`Block`] is one distinct
//! (object, modifier) pair, so a hundred instances of one octree share one
//! block; an instance whose modifier is not `void` replaces the object's
//! materials by its own (as Radiance does), and gets a block of its own.
//!
//! Instances inside an instanced octree are kept with its object
//! ([`Object::nested`], placed in the object's frame, already expanded
//! through any deeper levels) and expanded when the object is placed: each
//! becomes an instance of its own with the composed transform. A non-void
//! modifier of the outer instance replaces the materials of the nested
//! ones too (Radiance's o_instance.c), else theirs apply.

use super::model::{MaterialId, Scene, Shape, Surface};
use super::xform::Transform;
use glam::Vec3;
use std::path::PathBuf;

/// Geometry stored once: the surfaces of an instanced octree, in its own
/// coordinates; their materials index `Scene::materials`.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub file: PathBuf,
    pub surfaces: Vec<Surface>,
    /// Per surface, a mesh triangle's vertex normals and (u, v); empty when
    /// no surface has any.
    pub vertices: Vec<Option<super::mesh::VertexAttrs>>,
    /// The instances inside it, in its own coordinates.
    pub nested: Vec<Nested>,
}

/// An instance inside an instanced object.
#[derive(Clone, Debug, PartialEq)]
pub struct Nested {
    pub name: String,
    /// Index into `Scene::objects`.
    pub object: u32,
    /// Its object to this object's frame.
    pub xform: Transform,
    /// Its modifier replacing the stored materials, if not `void`.
    pub material: Option<MaterialId>,
    pub modifier: String,
}

/// One placement of an object.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    pub name: String,
    /// Index into `Scene::objects`.
    pub object: u32,
    /// Object to world (Radiance's row-vector convention; `sca` the scale).
    pub xform: Transform,
    /// Index into `Scene::blocks`.
    pub block: u32,
    pub modifier: String,
    pub loc: super::model::Location,
}

/// The surfaces of one (object, modifier) pair as hits report them.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub object: u32,
    /// The instance's material replacing the stored ones, if not `void`.
    pub material: Option<MaterialId>,
    /// First index after `Scene::surfaces.len()`.
    pub first: u32,
}

impl Object {
    /// Bounding box of its surfaces, in its own coordinates.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.surfaces.iter().filter_map(|s| s.shape.bounds()).reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }
}

fn v3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

fn d3(v: Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

impl Transform {
    pub fn apply_point(&self, p: Vec3) -> Vec3 {
        v3(self.point(d3(p)))
    }

    pub fn apply_vector(&self, v: Vec3) -> Vec3 {
        v3(self.vector(d3(v)))
    }
}

impl Shape {
    /// The shape under a transform that keeps angles (`sca` its signed scale;
    /// a mirror reverses polygons so that their front stays the same side).
    pub fn transformed(&self, xf: &Transform) -> Shape {
        let s = xf.sca.abs() as f32;
        let p = |v: &Vec3| xf.apply_point(*v);
        match self {
            Shape::Polygon { vertices } => {
                let mut vertices: Vec<Vec3> = vertices.iter().map(p).collect();
                if xf.sca < 0.0 {
                    vertices.reverse();
                }
                Shape::Polygon { vertices }
            }
            Shape::Sphere { center, radius, inward } => Shape::Sphere { center: p(center), radius: radius * s, inward: *inward },
            Shape::Ring { center, normal, r0, r1 } => {
                Shape::Ring { center: p(center), normal: xf.apply_vector(*normal).normalize_or_zero(), r0: r0 * s, r1: r1 * s }
            }
            Shape::Cylinder { p0, p1, radius, inward } => Shape::Cylinder { p0: p(p0), p1: p(p1), radius: radius * s, inward: *inward },
            Shape::Cone { p0, p1, r0, r1, inward } => Shape::Cone { p0: p(p0), p1: p(p1), r0: r0 * s, r1: r1 * s, inward: *inward },
            Shape::Source { dir, angle } => Shape::Source { dir: xf.apply_vector(*dir).normalize_or_zero(), angle: *angle },
        }
    }
}

impl Scene {
    /// Number of surface indices hits may report (own and instanced).
    pub fn hit_surfaces(&self) -> usize {
        self.surfaces.len() + self.blocks.iter().map(|b| self.objects[b.object as usize].surfaces.len()).sum::<usize>()
    }

    /// The surface behind hit index `i` (its shape in object coordinates
    /// when instanced) and its material.
    pub fn hit_surface(&self, i: u32) -> Option<(&Surface, Option<MaterialId>)> {
        let i = i as usize;
        if let Some(s) = self.surfaces.get(i) {
            return Some((s, s.material));
        }
        let k = i - self.surfaces.len();
        let b = self.blocks.iter().rev().find(|b| b.first as usize <= k)?;
        let s = self.objects[b.object as usize].surfaces.get(k - b.first as usize)?;
        Some((s, b.material.or(s.material)))
    }

    /// Every instanced surface whose material passes `keep`, in world
    /// coordinates with its hit index and material (what emission needs:
    /// light sources inside instances emit like the scene's own).
    pub fn instanced_in_world(&self, keep: &dyn Fn(Option<MaterialId>) -> bool) -> Vec<(u32, Surface)> {
        let base = self.surfaces.len() as u32;
        let mut out = Vec::new();
        for inst in &self.instances {
            let b = &self.blocks[inst.block as usize];
            for (j, s) in self.objects[b.object as usize].surfaces.iter().enumerate() {
                let material = b.material.or(s.material);
                if !keep(material) || matches!(s.shape, Shape::Source { .. }) {
                    continue;
                }
                let world = Surface {
                    name: format!("{}.{}", inst.name, s.name),
                    shape: s.shape.transformed(&inst.xform),
                    material,
                    modifier: if b.material.is_some() { inst.modifier.clone() } else { s.modifier.clone() },
                    loc: s.loc.clone(),
                };
                out.push((base + b.first + j as u32, world));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::xform::parse_transform;

    fn xf(args: &str) -> Transform {
        let a: Vec<String> = args.split_whitespace().map(String::from).collect();
        parse_transform(&a).unwrap().0
    }

    #[test]
    fn shapes_move_scale_and_mirror() {
        let t = xf("-s 2 -t 1 0 0");
        let s = Shape::Sphere { center: Vec3::Z, radius: 1.0, inward: false }.transformed(&t);
        assert_eq!(s, Shape::Sphere { center: Vec3::new(1.0, 0.0, 2.0), radius: 2.0, inward: false });
        let tri = Shape::Polygon { vertices: vec![Vec3::ZERO, Vec3::X, Vec3::Y] };
        let Shape::Polygon { vertices } = tri.transformed(&xf("-mz")) else { panic!() };
        // Mirrored in z, reversed: the front (+z before) faces -z, as the mirror image does.
        let n = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
        assert!(n.z < 0.0 && vertices.len() == 3, "{vertices:?}");
        let ring = Shape::Ring { center: Vec3::ZERO, normal: Vec3::Z, r0: 0.0, r1: 1.0 }.transformed(&xf("-rx 90 -s 3"));
        let Shape::Ring { normal, r1, .. } = ring else { panic!() };
        assert!((normal - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-6 && r1 == 3.0, "{normal} {r1}");
    }
}
