//! The data patterns `brightdata`, `colordata` and `colorpict` (as
//! Radiance's p_data.c sets them up), the data texture `texdata`
//! (t_data.c) and the data mixtures `mixdata` and `mixpict` (mx_data.c);
//! the data themselves: `scene::data`, `scene::picture`.
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `brightdata` | `func datafile funcfile x1 .. xN [transform]` | passed to the file |
//! | `colordata` | `rfunc gfunc bfunc rfile gfile bfile funcfile x1 .. xN [transform]` | same |
//! | `colorpict` | `rfunc gfunc bfunc picture funcfile u v [transform]` | same |
//! | `texdata` | `xfunc yfunc zfunc xfile yfile zfile funcfile x1 .. xN [transform]` | same |
//! | `mixdata` | `foreground background func datafile funcfile x1 .. xN [transform]` | same |
//! | `mixpict` | `foreground background func picture funcfile u v [transform]` | same |
//!
//! The N coordinate expressions (one per dimension of the data) and the
//! functions are compiled in the context of `funcfile` (`.` for none).
//! `brightdata` multiplies by `func(value)`; the colour types by
//! `rfunc(r, g, b)` and, for green and blue, `gfunc(g)` and `bfunc(b)`
//! when those take fewer than 3 arguments, else `gfunc(r, g, b)`… (as
//! Radiance). `texdata` adds `(xfunc, yfunc, zfunc)(dx, dy, dz)` to the
//! normal, the three values interpolated from the three files (turned by
//! the transform). `mixdata` blends its two modifiers (patterns,
//! textures or `void`; or materials, then it is a material) by
//! `func(value)`, `mixpict` by `func(r, g, b)` of the picture at (u, v):
//! 1 is all foreground. The three files of `colordata` and of `texdata`
//! must have the same number of dimensions. Data and pictures are found
//! on RAYPATH, then beside the scene file.

use super::{PatternArgs, PatternBuilt};
use crate::scene::cal::context_for_file;
use crate::scene::data::DataArray;
use crate::scene::error::SceneError;
use crate::scene::modifier::{Coef, DataMod, DataSource, FuncRef, ModKind};
use crate::scene::xform::Transform;
use crate::scene::picture::Picture;
use std::sync::Arc;

fn need(a: &PatternArgs, n: usize, what: &str) -> Result<(), SceneError> {
    let p = a.p;
    if p.strings.len() < n {
        return Err(a.src.err(p.m.line, format!("{} needs at least {n} string arguments ({what}), found {}", p.desc(), p.strings.len())));
    }
    Ok(())
}

fn read_data(a: &mut PatternArgs, i: usize) -> Result<Arc<DataArray>, SceneError> {
    let t = &a.p.strings[i];
    let key = (t.text.to_string(), a.dir.to_path_buf());
    if let Some(d) = a.cal.files.data.get(&key) {
        return Ok(d.clone());
    }
    let d = DataArray::read(t.text, Some(a.dir)).map(Arc::new).map_err(|e| a.src.err(t.line, format!("{}: {e}", a.p.desc())))?;
    a.cal.files.data.insert(key, d.clone());
    Ok(d)
}

/// The picture named by string `i`.
fn read_picture(a: &mut PatternArgs, i: usize) -> Result<Arc<Picture>, SceneError> {
    let t = &a.p.strings[i];
    let key = (t.text.to_string(), a.dir.to_path_buf());
    if let Some(p) = a.cal.files.pictures.get(&key) {
        return Ok(p.clone());
    }
    let p = Picture::read(t.text, Some(a.dir)).map(Arc::new).map_err(|e| a.src.err(t.line, format!("{}: {e}", a.p.desc())))?;
    a.cal.files.pictures.insert(key, p.clone());
    Ok(p)
}

/// The functions named by strings `names`, looked up in the context of
/// the file in string `file_at`.
fn funcs(a: &PatternArgs, names: std::ops::Range<usize>, file_at: usize) -> Vec<FuncRef> {
    let ctx = context_for_file(a.p.strings[file_at].text);
    names.map(|i| FuncRef { name: a.p.strings[i].text.to_string(), ctx: ctx.clone(), handle: None, nparams: 0 }).collect()
}

/// The data, its `ncoord` coordinate expressions after the function file
/// in string `file_at`, the functions of strings `names`, and the frames.
fn data_mod(a: &mut PatternArgs, source: DataSource, names: std::ops::Range<usize>, file_at: usize, ncoord: usize) -> Result<(DataMod, Transform, Transform), SceneError> {
    let p = a.p;
    if p.strings.len() < file_at + 1 + ncoord {
        return Err(a.src.err(p.m.line, format!("{} needs {ncoord} coordinate expressions after its function file (one per dimension of its data), found {}", p.desc(), p.strings.len() - file_at - 1)));
    }
    let f = a.funcs(file_at, ((1u32 << ncoord) - 1) << (file_at + 1))?;
    let d = DataMod { source, coords: f.exprs, funcs: funcs(a, names, file_at) };
    Ok((d, f.to_local, f.to_world))
}

fn built(a: &mut PatternArgs, source: DataSource, nfunc: usize, file_at: usize, ncoord: usize) -> Result<PatternBuilt, SceneError> {
    let (d, to_local, to_world) = data_mod(a, source, 0..nfunc, file_at, ncoord)?;
    Ok(PatternBuilt::modifier(ModKind::Data(Box::new(d)), to_local, to_world))
}

/// Strings `first..first + 3`: three data files of the same number of
/// dimensions (the same name is the same data, as p_data.c).
fn three_arrays(a: &mut PatternArgs, first: usize) -> Result<Vec<Arc<DataArray>>, SceneError> {
    let r = read_data(a, first)?;
    let mut arrays = vec![r.clone()];
    for i in first + 1..first + 3 {
        let d = if a.p.strings[i].text == a.p.strings[first].text { r.clone() } else { read_data(a, i)? };
        if d.dims() != r.dims() {
            let t = &a.p.strings[i];
            return Err(a.src.err(t.line, format!("{}: {} has {} dimensions, {} has {} (dimension error)", a.p.desc(), t.text, d.dims(), a.p.strings[first].text, r.dims())));
        }
        arrays.push(d);
    }
    Ok(arrays)
}

pub(super) fn brightdata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 4, "func datafile funcfile x1 .. xN [transform]")?;
    let d = read_data(a, 1)?;
    let n = d.dims();
    built(a, DataSource::Arrays(vec![d]), 1, 2, n)
}

pub(super) fn colordata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 8, "rfunc gfunc bfunc rfile gfile bfile funcfile x1 .. xN [transform]")?;
    let arrays = three_arrays(a, 3)?;
    let n = arrays[0].dims();
    built(a, DataSource::Arrays(arrays), 3, 6, n)
}

pub(super) fn colorpict(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 7, "rfunc gfunc bfunc picture funcfile u v [transform]")?;
    let pic = read_picture(a, 3)?;
    built(a, DataSource::Picture(pic), 3, 4, 2)
}

pub(super) fn texdata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 8, "xfunc yfunc zfunc xfile yfile zfile funcfile x1 .. xN [transform]")?;
    let arrays = three_arrays(a, 3)?;
    let n = arrays[0].dims();
    let (d, to_local, to_world) = data_mod(a, DataSource::Arrays(arrays), 0..3, 6, n)?;
    Ok(PatternBuilt::modifier(ModKind::Texdata(Box::new(d)), to_local, to_world))
}

pub(super) fn mixdata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 6, "foreground background func datafile funcfile x1 .. xN [transform]")?;
    let sides = [a.side(0)?, a.side(1)?];
    let d = read_data(a, 3)?;
    let n = d.dims();
    let (d, to_local, to_world) = data_mod(a, DataSource::Arrays(vec![d]), 2..3, 4, n)?;
    Ok(PatternBuilt::mixture(sides, Coef::Data(Box::new(d)), to_local, to_world))
}

pub(super) fn mixpict(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 7, "foreground background func picture funcfile u v [transform]")?;
    let sides = [a.side(0)?, a.side(1)?];
    let pic = read_picture(a, 3)?;
    let (d, to_local, to_world) = data_mod(a, DataSource::Picture(pic), 2..3, 4, 2)?;
    Ok(PatternBuilt::mixture(sides, Coef::Data(Box::new(d)), to_local, to_world))
}
