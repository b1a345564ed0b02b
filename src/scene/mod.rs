//! Scene input: the Radiance `.rad` reader (with native `!xform`, `!genbox`
//! and sky generators) and its table of Radiance types (`types/`), view
//! files (`.vf`), and the parsed scene model.

pub mod cformat;
pub mod error;
pub mod genbox;
pub mod lexer;
pub mod model;
pub mod parser;
pub mod sky;
mod types;
pub mod view;
pub mod xform;

pub use model::*;
