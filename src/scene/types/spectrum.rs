//! The constant spectral patterns `spectrum` and `specfile`, converted to
//! an RGB factor as Radiance 6.0a does in RGB mode (`scene::spectrum`).
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `spectrum` | none | `nmA nmB s1 s2 s3 ..` (5 or more) |
//! | `specfile` | `datafile` (1-D over wavelength in nm) | none |
//! | `specdata` | `func datafile funcfile x1 .. xN [transform]` (data of N+1 dimensions, the last wavelength, at most 256 points) | passed to the file |
//! | `specpict` | `func picture funcfile u v [transform]` (a `Radiance_spectra` picture) | passed to the file |
//! | `specfunc` | `func funcfile [transform]` | `nmA nmB A3 ..` |
//!
//! `specdata` multiplies by the spectrum `func(value, nm)` of the data
//! interpolated at (x1 .. xN); `specfunc` by `func(nm)` sampled at up to
//! 24 wavelengths between nmA and nmB (within 380–780), each jittered
//! within its interval as Radiance does, by a hash of the hit point here
//! (deterministic).

use super::{PatternArgs, PatternBuilt};
use crate::scene::data::DataArray;
use crate::scene::error::SceneError;
use crate::scene::cal::context_for_file;
use crate::scene::modifier::{DataMod, DataSource, FuncRef, ModKind};
use std::sync::Arc;
use crate::scene::spectrum::{specfile_rgb, spectrum_args, MAX_SPECDATA_POINTS};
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


fn func_ref(a: &PatternArgs, file_at: usize) -> FuncRef {
    FuncRef { name: a.p.strings[0].text.to_string(), ctx: context_for_file(a.p.strings[file_at].text), handle: None, nparams: 0 }
}

pub(super) fn specdata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if p.strings.len() < 4 {
        return Err(a.src.err(p.m.line, format!("{} needs at least 4 string arguments (func datafile funcfile x1 .. xN [transform]), found {}", p.desc(), p.strings.len())));
    }
    let t = &p.strings[1];
    let d = DataArray::read(t.text, Some(a.dir)).map_err(|e| a.src.err(t.line, format!("{}: {e}", p.desc())))?;
    if d.dims() < 2 {
        return Err(a.src.err(t.line, format!("{}: {} has 1 dimension, specdata needs at least 2 (the last is the wavelength)", p.desc(), t.text)));
    }
    let ne = d.axes()[d.dims() - 1].ne;
    if ne > MAX_SPECDATA_POINTS {
        return Err(a.src.err(t.line, format!("{}: {} has {ne} wavelengths, at most {MAX_SPECDATA_POINTS} are supported", p.desc(), t.text)));
    }
    let n = d.dims() - 1;
    if p.strings.len() < 3 + n {
        return Err(a.src.err(p.m.line, format!("{} needs {n} coordinate expressions after its function file, found {}", p.desc(), p.strings.len() - 3)));
    }
    let f = a.funcs(2, ((1u32 << n) - 1) << 3)?;
    let m = DataMod { source: DataSource::Arrays(vec![Arc::new(d)]), coords: f.exprs, funcs: vec![func_ref(a, 2)] };
    Ok(PatternBuilt::modifier(ModKind::Specdata(Box::new(m)), f.to_local, f.to_world))
}

pub(super) fn specfunc(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if p.strings.len() < 2 || a.reals.len() < 2 {
        return Err(a.src.err(p.m.line, format!("{} needs 2 or more string arguments (func funcfile [transform]) and 2 or more reals (nmA nmB ..), found {} and {}", p.desc(), p.strings.len(), a.reals.len())));
    }
    if crate::scene::spectrum::specfunc_sampling(a.reals[0], a.reals[1]).is_none() {
        return Err(a.src.err(p.m.line, format!("{}: wavelengths {} to {} miss 380 to 780 nm (incompatible wavelength sampling)", p.desc(), a.reals[0], a.reals[1])));
    }
    let f = a.funcs(1, 0)?;
    let kind = ModKind::Specfunc { func: func_ref(a, 1), wl: [a.reals[0], a.reals[1]] };
    Ok(PatternBuilt::modifier(kind, f.to_local, f.to_world))
}

pub(super) fn specpict(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if p.strings.len() < 5 {
        return Err(a.src.err(p.m.line, format!("{} needs at least 5 string arguments (func picture funcfile u v [transform]), found {}", p.desc(), p.strings.len())));
    }
    let t = &p.strings[1];
    let d = crate::scene::picture::read_spectral(t.text, Some(a.dir)).map_err(|e| a.src.err(t.line, format!("{}: {e}", p.desc())))?;
    let f = a.funcs(2, 0b11 << 3)?;
    let m = DataMod { source: DataSource::Arrays(vec![Arc::new(d)]), coords: f.exprs, funcs: vec![func_ref(a, 2)] };
    Ok(PatternBuilt::modifier(ModKind::Specpict(Box::new(m)), f.to_local, f.to_world))
}
