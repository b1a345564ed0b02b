//! The text patterns `brighttext` and `colortext` and the text mixture
//! `mixtext` (Radiance's text.c; the font and layout are `scene::font`).
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `brighttext` | `fontfile textfile` or `fontfile . word ..` | `Ax Ay Az Rx Ry Rz Dx Dy Dz fore back [spacing]` |
//! | `colortext` | same | `Ax Ay Az Rx Ry Rz Dx Dy Dz fr fg fb br bg bb [spacing]` |
//! | `mixtext` | `foreground background fontfile textfile` or `foreground background fontfile . word ..` | `Ax Ay Az Rx Ry Rz Dx Dy Dz [spacing]` |
//!
//! `mixtext` applies its foreground modifier inside the glyphs and its
//! background one elsewhere (patterns, textures or `void`; or materials,
//! then it is a material). Under `!xform` the anchor moves as a point and
//! R and D as vectors (as xform.c transforms text). Fonts and text files
//! are found on RAYPATH, then beside the scene file.

use super::{PatternArgs, PatternBuilt};
use crate::scene::error::SceneError;
use crate::scene::data::DataError;
use crate::scene::font::{text_lines, Font, Text, TextPattern};
use crate::scene::modifier::{Coef, ModKind};
use crate::scene::xform::Transform;
use std::sync::Arc;

fn text(a: &mut PatternArgs, colour: bool) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    let ty = if colour { "colortext" } else { "brighttext" };
    let reals = placed(a);
    let strings: Vec<String> = p.strings.iter().map(|t| t.text.to_string()).collect();
    let dir = a.dir;
    let fonts = &mut a.cal.files.fonts;
    let mut load = |name: &str| font(fonts, name, dir);
    let pattern = TextPattern::from_args(colour, &strings, &reals, Some(dir), &mut load).map_err(|e| a.src.err(p.m.line, format!("{}: {e}", p.desc())))?;
    Ok(PatternBuilt::modifier(ModKind::Text { ty, pattern: Arc::new(pattern) }, Transform::IDENTITY, Transform::IDENTITY))
}

pub(super) fn brighttext(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    text(a, false)
}

pub(super) fn colortext(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    text(a, true)
}

/// Font `name`, read once per scene.
fn font(cache: &mut super::func::FontCache, name: &str, dir: &std::path::Path) -> Result<Arc<Font>, DataError> {
    let key = (name.to_string(), dir.to_path_buf());
    if let Some(f) = cache.get(&key) {
        return Ok(f.clone());
    }
    let f = Arc::new(Font::read(name, Some(dir))?);
    cache.insert(key, f.clone());
    Ok(f)
}

/// The reals with the anchor and motion vectors under the enclosing `!xform`.
fn placed(a: &PatternArgs) -> Vec<f64> {
    let mut reals = a.reals.to_vec();
    if reals.len() >= 9 {
        a.ctx.point(&mut reals[0..3]);
        a.ctx.vector(&mut reals[3..6]);
        a.ctx.vector(&mut reals[6..9]);
    }
    reals
}

pub(super) fn mixtext(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if p.strings.len() < 4 || a.reals.len() < 9 {
        return Err(a.src.err(
            p.m.line,
            format!(
                "{} needs 4 or more strings (foreground background fontfile, then a text file or . and words) and 9 or more reals (Ax Ay Az Rx Ry Rz Dx Dy Dz [spacing]), found {} and {}",
                p.desc(),
                p.strings.len(),
                a.reals.len()
            ),
        ));
    }
    let sides = [a.side(0)?, a.side(1)?];
    let reals = placed(a);
    let err = |e: String| a.src.err(p.m.line, format!("{}: {e}", p.desc()));
    let strings: Vec<String> = p.strings[3..].iter().map(|t| t.text.to_string()).collect();
    let lines = text_lines(&strings, Some(a.dir)).map_err(|e| err(e.to_string()))?;
    let t = &p.strings[2];
    let font = font(&mut a.cal.files.fonts, t.text, a.dir).map_err(|e| a.src.err(t.line, format!("{}: {e}", p.desc())))?;
    let v = |k: usize| [reals[k], reals[k + 1], reals[k + 2]];
    let text = Text::new(font, lines, v(0), v(3), v(6), reals.get(9).copied()).map_err(err)?;
    Ok(PatternBuilt::mixture(sides, Coef::Text(Arc::new(text)), Transform::IDENTITY, Transform::IDENTITY))
}
