//! Scene input: the Radiance `.rad` reader (with native `!xform` and the
//! generators of `generators/`, sky generators in `sky/`), octrees
//! (`octree.rs` the binary format, `octree_scene.rs` into the model),
//! instances and meshes, its table of Radiance types (`types/`), view
//! files (`.vf`), and the parsed scene model.

pub mod cal;
pub mod cformat;
pub mod data;
pub mod font;
pub mod error;
pub mod bsdf;
pub mod generators;
pub mod instance;
pub mod lexer;
pub mod mesh;
pub mod model;
pub mod modifier;
pub mod octree;
mod octree_scene;
pub mod parser;
pub mod picture;
pub mod sky;
pub mod spectrum;
mod types;
pub mod view;
pub mod xform;

pub use instance::{Block, Instance, Object};
pub use model::*;
pub use modifier::{ModKind, Modifier, ModifierId};

impl Scene {
    /// Reads Radiance scene files in order, as oconv would; an octree
    /// (told by its header) stands for the scene it was made from.
    pub fn load<P: AsRef<std::path::Path>>(paths: &[P], opts: &parser::LoadOptions) -> anyhow::Result<Scene> {
        let scene = parser::load_files(paths, opts)?;
        for w in &scene.warnings {
            eprintln!("slowlight: warning: {w}");
        }
        Ok(scene)
    }
}
