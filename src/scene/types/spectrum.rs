//! The constant spectral patterns `spectrum` and `specfile`, converted to
//! an RGB factor as Radiance 6.0a does in RGB mode (`scene::spectrum`).
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `spectrum` | none | `nmA nmB s1 s2 s3 ..` (5 or more) |
//! | `specfile` | `datafile` (1-D over wavelength in nm) | none |

use super::{PatternArgs, PatternBuilt};
use crate::scene::data::DataArray;
use crate::scene::error::SceneError;
use crate::scene::modifier::ModKind;
use crate::scene::spectrum::{specfile_rgb, spectrum_args};
use crate::scene::xform::Transform;

fn constant(ty: &'static str, rgb: [f32; 3]) -> PatternBuilt {
    PatternBuilt::modifier(ModKind::Constant { ty, rgb }, Transform::IDENTITY, Transform::IDENTITY)
}

pub(super) fn spectrum(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if !p.strings.is_empty() {
        return Err(a.src.err(p.m.line, format!("{} takes no string arguments, found {}", p.desc(), p.strings.len())));
    }
    let rgb = spectrum_args(a.reals).map_err(|e| a.src.err(p.m.line, format!("{}: {e}", p.desc())))?;
    Ok(constant("spectrum", rgb))
}

pub(super) fn specfile(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if p.strings.len() != 1 || !a.reals.is_empty() {
        return Err(a.src.err(p.m.line, format!("{} needs 1 string argument (the data file) and no reals, found {} and {}", p.desc(), p.strings.len(), a.reals.len())));
    }
    let t = &p.strings[0];
    let d = DataArray::read(t.text, Some(a.dir)).map_err(|e| a.src.err(t.line, format!("{}: {e}", p.desc())))?;
    let rgb = specfile_rgb(&d).map_err(|e| a.src.err(t.line, format!("{}: {e}", p.desc())))?;
    Ok(constant("specfile", rgb))
}
