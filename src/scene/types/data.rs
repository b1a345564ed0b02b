//! The data patterns: `brightdata`, `colordata` and `colorpict`, as
//! Radiance's p_data.c sets them up (the data themselves: `scene::data`,
//! `scene::picture`).
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `brightdata` | `func datafile funcfile x1 .. xN [transform]` | passed to the file |
//! | `colordata` | `rfunc gfunc bfunc rfile gfile bfile funcfile x1 .. xN [transform]` | same |
//! | `colorpict` | `rfunc gfunc bfunc picture funcfile u v [transform]` | same |
//!
//! The N coordinate expressions (one per dimension of the data) and the
//! functions are compiled in the context of `funcfile` (`.` for none).
//! `brightdata` multiplies by `func(value)`; the colour types by
//! `rfunc(r, g, b)` and, for green and blue, `gfunc(g)` and `bfunc(b)`
//! when those take fewer than 3 arguments, else `gfunc(r, g, b)`… (as
//! Radiance). The three files of `colordata` must have the same number
//! of dimensions. Data and pictures are found on RAYPATH, then beside the
//! scene file.

use super::{PatternArgs, PatternBuilt};
use crate::scene::cal::context_for_file;
use crate::scene::data::DataArray;
use crate::scene::error::SceneError;
use crate::scene::modifier::{DataMod, DataSource, FuncRef, ModKind};
use crate::scene::picture::Picture;
use std::sync::Arc;

fn need(a: &PatternArgs, n: usize, what: &str) -> Result<(), SceneError> {
    let p = a.p;
    if p.strings.len() < n {
        return Err(a.src.err(p.m.line, format!("{} needs at least {n} string arguments ({what}), found {}", p.desc(), p.strings.len())));
    }
    Ok(())
}

fn read_data(a: &PatternArgs, i: usize) -> Result<Arc<DataArray>, SceneError> {
    let t = &a.p.strings[i];
    DataArray::read(t.text, Some(a.dir)).map(Arc::new).map_err(|e| a.src.err(t.line, format!("{}: {e}", a.p.desc())))
}

fn funcs(a: &PatternArgs, n: usize, file_at: usize) -> Vec<FuncRef> {
    let ctx = context_for_file(a.p.strings[file_at].text);
    (0..n).map(|i| FuncRef { name: a.p.strings[i].text.to_string(), ctx: ctx.clone(), handle: None, nparams: 0 }).collect()
}

fn built(a: &mut PatternArgs, source: DataSource, nfunc: usize, file_at: usize, ncoord: usize) -> Result<PatternBuilt, SceneError> {
    let p = a.p;
    if p.strings.len() < file_at + 1 + ncoord {
        return Err(a.src.err(p.m.line, format!("{} needs {ncoord} coordinate expressions after its function file (one per dimension of its data), found {}", p.desc(), p.strings.len() - file_at - 1)));
    }
    let f = a.funcs(file_at, ((1u32 << ncoord) - 1) << (file_at + 1))?;
    let d = DataMod { source, coords: f.exprs, funcs: funcs(a, nfunc, file_at) };
    Ok(PatternBuilt::modifier(ModKind::Data(Box::new(d)), f.to_local, f.to_world))
}

pub(super) fn brightdata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 4, "func datafile funcfile x1 .. xN [transform]")?;
    let d = read_data(a, 1)?;
    let n = d.dims();
    built(a, DataSource::Arrays(vec![d]), 1, 2, n)
}

pub(super) fn colordata(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 8, "rfunc gfunc bfunc rfile gfile bfile funcfile x1 .. xN [transform]")?;
    let r = read_data(a, 3)?;
    let mut arrays = vec![r.clone()];
    for i in 4..6 {
        // The same file name is the same data (p_data.c).
        let d = if a.p.strings[i].text == a.p.strings[3].text { r.clone() } else { read_data(a, i)? };
        if d.dims() != r.dims() {
            let t = &a.p.strings[i];
            return Err(a.src.err(t.line, format!("{}: {} has {} dimensions, {} has {} (dimension error)", a.p.desc(), t.text, d.dims(), a.p.strings[3].text, r.dims())));
        }
        arrays.push(d);
    }
    let n = r.dims();
    built(a, DataSource::Arrays(arrays), 3, 6, n)
}

pub(super) fn colorpict(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need(a, 7, "rfunc gfunc bfunc picture funcfile u v [transform]")?;
    let t = &a.p.strings[3];
    let pic = Picture::read(t.text, Some(a.dir)).map_err(|e| a.src.err(t.line, format!("{}: {e}", a.p.desc())))?;
    built(a, DataSource::Picture(Arc::new(pic)), 3, 4, 2)
}
