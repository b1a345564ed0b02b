//! Scene input: the Radiance `.rad` reader (with native `!xform` and
//! `!genbox`), view files (`.vf`), and the parsed scene model.

pub mod model;
pub use model::*;
