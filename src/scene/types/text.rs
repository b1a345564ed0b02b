//! The text patterns `brighttext` and `colortext` (Radiance's text.c; the
//! font and layout are `scene::font`).
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `brighttext` | `fontfile textfile` or `fontfile . word ..` | `Ax Ay Az Rx Ry Rz Dx Dy Dz fore back [spacing]` |
//! | `colortext` | same | `Ax Ay Az Rx Ry Rz Dx Dy Dz fr fg fb br bg bb [spacing]` |
//!
//! Under `!xform` the anchor moves as a point and R and D as vectors (as
//! xform.c transforms text). Fonts and text files are found on RAYPATH,
//! then beside the scene file. `mixtext` is not supported yet.

use super::{PatternArgs, PatternBuilt};
use crate::scene::error::SceneError;
use crate::scene::font::{Font, TextPattern};
use crate::scene::modifier::ModKind;
use crate::scene::xform::Transform;
use std::sync::Arc;

fn text(a: &mut PatternArgs, colour: bool) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    let ty = if colour { "colortext" } else { "brighttext" };
    let mut reals = a.reals.to_vec();
    if reals.len() >= 9 {
        a.ctx.point(&mut reals[0..3]);
        a.ctx.vector(&mut reals[3..6]);
        a.ctx.vector(&mut reals[6..9]);
    }
    let strings: Vec<String> = p.strings.iter().map(|t| t.text.to_string()).collect();
    let dir = a.dir;
    let mut load = |name: &str| Font::read(name, Some(dir)).map(Arc::new);
    let pattern = TextPattern::from_args(colour, &strings, &reals, Some(dir), &mut load).map_err(|e| a.src.err(p.m.line, format!("{}: {e}", p.desc())))?;
    Ok(PatternBuilt::modifier(ModKind::Text { ty, pattern: Arc::new(pattern) }, Transform::IDENTITY, Transform::IDENTITY))
}

pub(super) fn brighttext(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    text(a, false)
}

pub(super) fn colortext(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    text(a, true)
}
