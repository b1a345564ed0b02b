//! Scene input: the Radiance `.rad` reader (with native `!xform` and the
//! generators of `generators/`, sky generators in `sky/`) and its table of
//! Radiance types (`types/`), view files (`.vf`), and the parsed scene model.

pub mod cal;
pub mod cformat;
pub mod error;
pub mod bsdf;
pub mod generators;
pub mod lexer;
pub mod model;
pub mod parser;
pub mod sky;
mod types;
pub mod view;
pub mod xform;

pub use model::*;

impl Scene {
    /// Reads Radiance scene files in order, as oconv would.
    pub fn load<P: AsRef<std::path::Path>>(paths: &[P], opts: &parser::LoadOptions) -> anyhow::Result<Scene> {
        if let Some(oct) = paths.iter().map(AsRef::as_ref).find(|f| f.extension().is_some_and(|e| e == "oct")) {
            anyhow::bail!(
                "{}: octree files cannot be read; pass the .rad files the octree was made from",
                oct.display()
            );
        }
        Ok(parser::load_files(paths, opts)?)
    }
}
