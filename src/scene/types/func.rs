//! The function-language modifiers: `brightfunc`, `colorfunc`, `texfunc`
//! and `mixfunc`, set up as Radiance's getfunc does (func.c).
//!
//! | type | strings | reals |
//! |---|---|---|
//! | `brightfunc` | `expr funcfile [transform]` | passed to the file (`arg(n)`, `A1` …) |
//! | `colorfunc` | `red green blue funcfile [transform]` | same |
//! | `texfunc` | `xpert ypert zpert funcfile [transform]` | same |
//! | `mixfunc` | `foreground background coef funcfile [transform]` | same |
//!
//! Each expression string is compiled in the context of its file (`.` for
//! none), which is read once per scene. The transform is inverted for the
//! ray channels the functions see, after the enclosing `!xform`.
//! `brightfunc skybr skybright.cal` and `brightfunc skybright perezlum.cal`
//! become the native sky functions.

use super::{PatternArgs, PatternBuilt};
use crate::scene::cal::{context_for_file, Compiler, ExprHandle};
use crate::scene::error::SceneError;
use crate::scene::modifier::{inverse, Coef, ModKind};
use crate::scene::parser::clip;
use crate::scene::sky::SkyFunc;
use crate::scene::xform::{parse_transform, Transform, XformCtx};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::Arc;

/// The scene's function language while it is read: one compiler, and the
/// contexts whose file is already in; and the files of patterns read so far.
pub(in crate::scene) struct CalState {
    pub compiler: Compiler,
    loaded: HashSet<String>,
    pub(super) files: Files,
}

impl Default for CalState {
    fn default() -> Self {
        CalState { compiler: Compiler::new(crate::scene::cal::Dialect::Renderer), loaded: HashSet::new(), files: Files::default() }
    }
}

/// Data files, pictures and fonts by name and the folder of the scene file
/// that names them, each read once (Radiance's getdata, getpict and
/// getfont keep them by name: the cabin's tree names one picture in 2801
/// patterns).
#[derive(Default)]
pub(super) struct Files {
    pub data: HashMap<(String, PathBuf), Arc<crate::scene::data::DataArray>>,
    pub pictures: HashMap<(String, PathBuf), Arc<crate::scene::picture::Picture>>,
    pub fonts: FontCache,
}

pub(super) type FontCache = HashMap<(String, PathBuf), Arc<crate::scene::font::Font>>;

/// A function modifier's expressions and frames.
pub(super) struct Funcs {
    pub exprs: Vec<ExprHandle>,
    pub to_local: Transform,
    pub to_world: Transform,
}

/// Where a function modifier is read.
struct Site<'a, 't> {
    p: &'a crate::scene::parser::Prim<'t>,
    src: &'a crate::scene::parser::Source,
    dir: &'a std::path::Path,
    ctx: &'a XformCtx,
}

impl PatternArgs<'_, '_> {
    /// Radiance's getfunc for this primitive (see [`CalState::funcs`]).
    pub(super) fn funcs(&mut self, file_at: usize, exprs: u32) -> Result<Funcs, SceneError> {
        let site = Site { p: self.p, src: self.src, dir: self.dir, ctx: self.ctx };
        self.cal.funcs(&site, file_at, exprs)
    }
}

impl CalState {
    /// getfunc for a material's `ux uy uz funcfile [transform]`: the three
    /// expressions and frames, and their values where all three are constant.
    pub(super) fn orientation(&mut self, a: &super::Args) -> Result<(Funcs, Option<[f64; 3]>), SceneError> {
        let site = Site { p: a.p, src: a.src, dir: a.src.dir(), ctx: a.ctx };
        let f = self.funcs(&site, 3, 0b111)?;
        let c: Result<Vec<f64>, _> = f.exprs.iter().map(|&e| self.compiler.constant_value(e)).collect();
        Ok((f, c.ok().map(|v| [v[0], v[1], v[2]])))
    }
}

impl CalState {
    /// getfunc for a material's `func funcfile [transform]`: the frames and
    /// the function `func` with its number of parameters (None: library).
    pub(super) fn brdf(&mut self, a: &super::Args) -> Result<(Funcs, crate::scene::cal::FnHandle, Option<u32>), SceneError> {
        let site = Site { p: a.p, src: a.src, dir: a.src.dir(), ctx: a.ctx };
        let f = self.funcs(&site, 1, 0)?;
        let name = a.p.strings[0].text;
        let ctx = context_for_file(a.p.strings[1].text);
        let (h, n) = self.compiler.function(name, &ctx).ok_or_else(|| {
            a.src.err(a.p.strings[0].line, format!("{}: function '{}' is not defined (in {} or the library)", a.p.desc(), clip(name), a.p.strings[1].text))
        })?;
        Ok((f, h, n))
    }
}

impl CalState {
    /// getfunc for BRTDfunc, WGMDfunc, prism1, prism2 and the *data
    /// materials: the file in string `file_at`, the expressions flagged in
    /// `exprs`, the transform after the file.
    pub(super) fn material(&mut self, a: &super::Args, file_at: usize, exprs: u32) -> Result<Funcs, SceneError> {
        let site = Site { p: a.p, src: a.src, dir: a.src.dir(), ctx: a.ctx };
        self.funcs(&site, file_at, exprs)
    }
}

/// Radiance's `isxfopt`: a transform option starts the transform.
fn is_xf_option(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() >= 2 && b[0] == b'-' && matches!(b[1], b't' | b'r' | b's' | b'm' | b'i')
}

impl CalState {
    /// getfunc: loads the file in string `file_at`, compiles the strings
    /// flagged in `exprs` (bit i: string i), and reads the transform that
    /// follows the file and any other strings.
    fn funcs(&mut self, a: &Site, file_at: usize, exprs: u32) -> Result<Funcs, SceneError> {
        let p = a.p;
        let s = &p.strings;
        let line = p.m.line;
        let file = s[file_at].text;
        let ctx = context_for_file(file);
        if file != "." && self.loaded.insert(ctx.clone()) {
            self.compiler
                .file(file, Some(a.dir), &ctx)
                .map_err(|e| a.src.err(s[file_at].line, format!("{}: {e}", p.desc())))?;
        }
        let mut handles = Vec::new();
        // Strings past the 32nd (long transforms) are never expressions.
        for (i, t) in s.iter().enumerate().filter(|&(i, _)| exprs.checked_shr(i as u32).unwrap_or(0) & 1 == 1) {
            let name = format!("{}: {} string {}", a.src.name, p.desc(), i + 1);
            let h = self.compiler.expression(t.text, &name, &ctx).map_err(|e| a.src.err(t.line, e.to_string()))?;
            handles.push(h);
        }
        let start = (file_at + 1).max(32 - exprs.leading_zeros() as usize);
        let xf_at = (start..s.len()).find(|&i| is_xf_option(s[i].text)).unwrap_or(s.len());
        let words: Vec<String> = s[xf_at..].iter().map(|t| t.text.to_string()).collect();
        let (own, used) = parse_transform(&words).map_err(|e| a.src.err(line, format!("{}: bad transform: {e}", p.desc())))?;
        if used != words.len() {
            return Err(a.src.err(line, format!("{}: bad transform argument '{}'", p.desc(), clip(&words[used]))));
        }
        let to_world = own.then(&a.ctx.xf);
        let mut to_local = inverse(&to_world);
        to_local.sca = to_local.sca.abs();
        let mut to_world = to_world;
        to_world.sca = to_world.sca.abs();
        Ok(Funcs { exprs: handles, to_local, to_world })
    }
}

pub(super) fn brightfunc(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need_strings(a, 2, "expression funcfile [transform]")?;
    if let Some(f) = sky_function(a)? {
        return Ok(PatternBuilt::modifier(ModKind::Sky(f), Transform::IDENTITY, Transform::IDENTITY));
    }
    let f = a.funcs(1, 0b1)?;
    Ok(PatternBuilt::modifier(ModKind::Brightfunc(f.exprs[0]), f.to_local, f.to_world))
}

pub(super) fn colorfunc(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need_strings(a, 4, "red green blue funcfile [transform]")?;
    let f = a.funcs(3, 0b111)?;
    let e = [f.exprs[0], f.exprs[1], f.exprs[2]];
    Ok(PatternBuilt::modifier(ModKind::Colorfunc(e), f.to_local, f.to_world))
}

pub(super) fn texfunc(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need_strings(a, 4, "xpert ypert zpert funcfile [transform]")?;
    let f = a.funcs(3, 0b111)?;
    let e = [f.exprs[0], f.exprs[1], f.exprs[2]];
    Ok(PatternBuilt::modifier(ModKind::Texfunc(e), f.to_local, f.to_world))
}

pub(super) fn mixfunc(a: &mut PatternArgs) -> Result<PatternBuilt, SceneError> {
    need_strings(a, 4, "foreground background coef funcfile [transform]")?;
    let sides = [a.side(0)?, a.side(1)?];
    let f = a.funcs(3, 0b100)?;
    Ok(PatternBuilt::mixture(sides, Coef::Expr(f.exprs[0]), f.to_local, f.to_world))
}

fn need_strings(a: &PatternArgs, n: usize, what: &str) -> Result<(), SceneError> {
    let p = a.p;
    if p.strings.len() < n {
        return Err(a.src.err(p.m.line, format!("{} needs at least {n} string arguments ({what}), found {}", p.desc(), p.strings.len())));
    }
    Ok(())
}

/// The native sky function, for `skybr skybright.cal` or `skybright perezlum.cal`.
fn sky_function(a: &PatternArgs) -> Result<Option<SkyFunc>, SceneError> {
    let p = a.p;
    let file = p.strings[1].text;
    let base = file.rsplit(['/', '\\']).next().unwrap_or(file);
    let native = matches!((p.strings[0].text, base), ("skybr", "skybright.cal") | ("skybright", "perezlum.cal"));
    if !native || p.strings.len() != 2 {
        return Ok(None);
    }
    let strings: Vec<String> = p.strings.iter().map(|t| t.text.to_string()).collect();
    let mut f = SkyFunc::from_brightfunc(&strings, a.reals).map_err(|e| a.src.err(p.m.line, format!("{}: {e}", p.desc())))?;
    Ok(turn_sun(&mut f, a.ctx).then_some(f))
}

/// Under `!xform` the sun direction turns with the scene. A transform that
/// tilts the z axis changes the sky's zenith: false, and the file is
/// evaluated by the function language instead, in the transformed frame.
fn turn_sun(f: &mut SkyFunc, ctx: &XformCtx) -> bool {
    let mut z = [0.0, 0.0, 1.0];
    ctx.vector(&mut z);
    let zn = super::norm(z);
    if zn <= 0.0 || (z[2] / zn - 1.0).abs() > 1e-6 {
        return false;
    }
    let sun = match f {
        SkyFunc::Skybright { sun, .. } | SkyFunc::Perezlum { sun, .. } => sun,
    };
    let mut v = sun.to_array();
    ctx.vector(&mut v);
    let len = super::norm(v);
    if len > 0.0 {
        *sun = glam::DVec3::from_array(v) / len;
    }
    true
}

#[cfg(test)]
mod tests {
    use crate::scene::parser::{load_files, LoadOptions};
    use crate::scene::sky;

    #[test]
    fn sky_patterns_turn_with_xform_about_z_only() {
        let dir = std::env::temp_dir().join(format!("slowlight-sky-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("sky.rad"), "void brightfunc f 2 skybr skybright.cal 0 7 1 10 2 1 1 0 0\nf glow g 0 0 4 1 1 1 0\n").unwrap();
        let main = dir.join("main.rad");
        std::fs::write(&main, "!xform -rz 90 sky.rad\n").unwrap();
        let s = load_files(&[&main], &LoadOptions::default()).unwrap();
        let Some(sky::SkyFunc::Skybright { sun, .. }) = s.sky_func(&s.materials[0]) else { panic!() };
        assert!((sun.y - 1.0).abs() < 1e-9 && sun.x.abs() < 1e-9, "{sun}");
        // Tilted: Radiance's skybright.cal in the function language, in the tilted frame.
        std::fs::write(&main, "!xform -rx 10 sky.rad\n").unwrap();
        std::fs::write(dir.join("skybright.cal"), "skybr = Dz;\n").unwrap();
        let s = load_files(&[&main], &LoadOptions::default()).unwrap();
        assert!(s.sky_func(&s.materials[0]).is_none());
        assert!(matches!(s.modifiers[0].kind, crate::scene::ModKind::Brightfunc(_)));
        // Without the file, Radiance's own skybright.cal (built in).
        std::fs::remove_file(dir.join("skybright.cal")).unwrap();
        let s = load_files(&[&main], &LoadOptions::default()).unwrap();
        assert!(matches!(s.modifiers[0].kind, crate::scene::ModKind::Brightfunc(_)));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
