//! Radiance scene reader (`.rad` files) into the [`Scene`] model.
//!
//! Grammar (Radiance reference manual, `readobj.c`): each primitive is
//! `modifier type identifier`, then string, integer and real argument lists,
//! each led by its count; `# comments` and `!commands` may appear between
//! primitives. Later definitions of a name replace earlier ones for what
//! follows; `mod alias new old` gives a modifier another name (`void` or
//! `inherit` as its modifier; anything else would mean a pattern on the
//! material). Surfaces need a material (or `void`: no material).
//!
//! Supported (the table in `types/mod.rs`): the surfaces polygon, sphere,
//! bubble, ring, cylinder, tube, cone, cup and source; `instance` (an
//! octree placed by a transform) and `mesh` (an .rtm or .obj placed so),
//! both in `octree_scene.rs`; the materials
//! plastic, metal, trans, mirror, glass, dielectric, light, glow,
//! spotlight, illum and antimatter; the pattern `brightfunc` for the sky
//! functions of `skybright.cal` and `perezlum.cal` only (evaluated natively
//! by [`sky::SkyFunc`]), modifying a `light` or `glow` (the
//! `gensky`/`gendaylit` idiom). Other Radiance types are refused with
//! `primitive type 'T' is not supported yet`; to support one, add its entry
//! (argument counts and builder) to that table and the builder in a file
//! beside it. The builders check argument values as Radiance does (zero
//! radii are errors, a negative sphere/cylinder radius or negative cone
//! radii turn the surface inside out, a cone with equal radii is a
//! cylinder).
//!
//! Commands: `!xform` (see [`super::xform`]) and the generators of
//! [`super::generators`] (`genbox`, `genprism`, `genblinds`, `genrev`,
//! `gensurf`, `genworm`, `gensky`, `gendaylit`) run natively and their
//! output is read in place, also as pipelines (`!genbox ... | xform ... |
//! xform ...`: an xform without files reads the command before it). xform's
//! files are found relative to the directory of the including file, then
//! along `RAYPATH` (the current directory for [`parse_str`]). Any other
//! command, or a pipeline with any other program in it, is refused unless
//! [`LoadOptions::allow_shell`] is set, in which case it runs with `sh -c`
//! in that directory and its standard output is read.
//!
//! Argument counts are never trusted for allocation: lists grow as tokens
//! are read, and a count above [`MAX_ARGS`] is an error.

use super::error::SceneError;
use super::lexer::{split_pipeline, Item, Lexer, Tok};
use super::model::{CalProgram, Location, Material, MaterialId, NamedMaterial, Scene, Shape, Surface};
use super::modifier::{Modifier, ModifierId};
use super::types::{self, Args, Build, List, MaterialType, PatternArgs, PatternBuilt, PatternFn, ShapeFn};
use super::xform::{self, RunError, SurfKind, XformCtx};
use super::generators;
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Run `!commands` other than the native ones with `sh -c`.
    pub allow_shell: bool,
    /// Read every `illum` as its alternate material (see [`Scene::illum_as_alternate`]).
    pub illum_as_alternate: bool,
}

/// Largest argument count accepted in one list.
pub const MAX_ARGS: usize = 1 << 24;
/// Deepest nesting of includes and command output.
const MAX_DEPTH: usize = 32;

/// Reads scene files in order into one scene (names carry over between files).
pub fn load_files<P: AsRef<Path>>(paths: &[P], opts: &LoadOptions) -> Result<Scene, SceneError> {
    let mut ld = Loader::new(opts);
    for p in paths {
        let path = p.as_ref();
        if super::octree::is_octree(path) {
            ld.read_octree(path)?;
        } else {
            ld.read_top_file(path)?;
        }
    }
    ld.finish()
}

impl Loader<'_> {
    /// The scene read, with its function language compiled; each function
    /// modifier is tried once on a plain ray, so that an undefined name or
    /// a missing argument is an error now rather than mid-render.
    pub(super) fn finish(mut self) -> Result<Scene, SceneError> {
        if !self.scene.modifiers.is_empty() {
            let prog = Arc::new(std::mem::take(&mut self.cal).compiler.finish());
            for w in prog.warnings() {
                eprintln!("warning: {w}");
            }
            for m in &mut self.scene.modifiers {
                super::modifier::resolve(m, &prog).map_err(|e| SceneError::at(&m.loc.file.display().to_string(), m.loc.line, format!("{} '{}': {e}", m.kind.type_name(), clip(&m.name))))?;
            }
            let mut ev = super::cal::Evaluator::new(prog.clone());
            for m in &self.scene.modifiers {
                super::modifier::try_once(m, &mut ev)
                    .map_err(|e| SceneError::at(&m.loc.file.display().to_string(), m.loc.line, format!("{} '{}': {e}", m.kind.type_name(), clip(&m.name))))?;
            }
            self.scene.cal = Some(CalProgram(prog));
        }
        self.scene.illum_as_alternate = self.opts.illum_as_alternate;
        Ok(self.scene)
    }

    /// Reads one scene file given on the command line (or listed in an octree).
    pub(super) fn read_top_file(&mut self, path: &Path) -> Result<(), SceneError> {
        let name = path.display().to_string();
        let text = match read_text(path) {
            Ok(t) => t,
            Err(ReadError::Io(source)) => return Err(SceneError::Open { file: name, source }),
            Err(ReadError::Utf8 { line, byte }) => return Err(SceneError::at(&name, line, utf8_msg(byte))),
        };
        let canon = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.read_file(path, canon, &text, &XformCtx::identity())
    }
}

/// Parses scene text; `name` is used as the file name in errors and
/// locations, and includes are resolved relative to the current directory.
pub fn parse_str(text: &str, name: &str, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let mut ld = Loader::new(opts);
    let src = Source {
        name: name.to_string(),
        file: Arc::new(PathBuf::from(name)),
        fixed_line: None,
        dir: PathBuf::new(),
    };
    ld.parse(text, &src, &XformCtx::identity())?;
    ld.finish()
}

/// Text for messages: long tokens (binary junk) are cut short.
pub(super) fn clip(s: &str) -> String {
    const MAX: usize = 60;
    match s.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.to_string(),
    }
}

/// `type 'identifier'`, for messages.
pub(super) struct Desc<'a> {
    ty: &'a str,
    id: &'a str,
}

impl fmt::Display for Desc<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} '{}'", self.ty, clip(self.id))
    }
}

/// The parts of a primitive that building it needs.
pub(super) struct Prim<'t> {
    /// The modifier; its line is the primitive's.
    pub m: Tok<'t>,
    pub id: Tok<'t>,
    pub ty: &'t str,
    pub strings: Vec<Tok<'t>>,
}

impl Prim<'_> {
    pub fn desc(&self) -> Desc<'_> {
        Desc {
            ty: self.ty,
            id: self.id.text,
        }
    }
}

/// Text being parsed: a file, or the output of a command.
pub(super) struct Source {
    /// Name used in error positions.
    pub name: String,
    /// File recorded in primitive locations.
    file: Arc<PathBuf>,
    /// For command output: every primitive is located at the command's line.
    fixed_line: Option<usize>,
    /// Base for relative includes.
    pub dir: PathBuf,
}

impl Source {
    /// A file read as it is (primitive locations are its "lines").
    pub fn of_file(path: &Path) -> Source {
        Source {
            name: path.display().to_string(),
            file: Arc::new(path.to_path_buf()),
            fixed_line: None,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        }
    }

    pub fn err(&self, line: usize, msg: impl Into<String>) -> SceneError {
        SceneError::at(&self.name, line, msg)
    }

    /// The folder relative names in this text are found from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub(super) fn loc(&self, line: usize) -> Location {
        Location {
            file: self.file.clone(),
            line: self.fixed_line.unwrap_or(line),
        }
    }
}

enum ReadError {
    Io(std::io::Error),
    Utf8 { line: usize, byte: u8 },
}

fn utf8_msg(byte: u8) -> String {
    format!("invalid UTF-8 (byte 0x{byte:02x}): not a Radiance scene text (is this a binary file?)")
}

fn utf8_error(e: &std::string::FromUtf8Error) -> (usize, u8) {
    let b = e.as_bytes();
    let off = e.utf8_error().valid_up_to();
    (
        1 + b[..off].iter().filter(|&&c| c == b'\n').count(),
        b.get(off).copied().unwrap_or(0),
    )
}

fn read_text(path: &Path) -> Result<String, ReadError> {
    // Refuse devices and pipes (e.g. /dev/zero) rather than read forever.
    if !std::fs::metadata(path).map_err(ReadError::Io)?.is_file() {
        return Err(ReadError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        )));
    }
    let bytes = std::fs::read(path).map_err(ReadError::Io)?;
    String::from_utf8(bytes).map_err(|e| {
        let (line, byte) = utf8_error(&e);
        ReadError::Utf8 { line, byte }
    })
}

fn next<'t>(
    lx: &mut Lexer<'t>,
    src: &Source,
    expected: impl FnOnce() -> String,
) -> Result<Tok<'t>, SceneError> {
    match lx.word() {
        Ok(Some(t)) => Ok(t),
        Ok(None) => Err(src.err(
            lx.last_line(),
            format!("unexpected end of file: expected {}", expected()),
        )),
        Err(e) => Err(src.err(e.line, e.msg)),
    }
}

fn hint(t: &Tok) -> &'static str {
    if !t.quoted && (t.text.starts_with('#') || t.text.starts_with('!')) {
        " (comments and commands cannot appear inside a primitive)"
    } else {
        ""
    }
}

fn count(
    lx: &mut Lexer<'_>,
    src: &Source,
    what: &str,
    d: &Desc,
) -> Result<(usize, usize), SceneError> {
    let t = next(lx, src, || {
        format!("the number of {what} arguments for {d}")
    })?;
    let digits = t.text.strip_prefix('+').unwrap_or(t.text);
    if !t.quoted && !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
        return match digits.parse::<usize>() {
            Ok(n) if n <= MAX_ARGS => Ok((n, t.line)),
            _ => Err(src.err(
                t.line,
                format!(
                    "absurd number of {what} arguments for {d}: {} (at most {MAX_ARGS})",
                    clip(t.text)
                ),
            )),
        };
    }
    Err(src.err(
        t.line,
        format!(
            "expected the number of {what} arguments for {d}, found '{}'{}",
            clip(t.text),
            hint(&t)
        ),
    ))
}

fn real(t: &Tok, src: &Source, d: &Desc, i: usize) -> Result<f64, SceneError> {
    match t.text.parse::<f64>() {
        Ok(v) if !t.quoted && v.is_finite() && v.abs() <= f32::MAX as f64 => Ok(v),
        Ok(_) if !t.quoted => Err(src.err(
            t.line,
            format!(
                "real argument {i} of {d} is not a finite single-precision number: '{}'",
                clip(t.text)
            ),
        )),
        _ => Err(src.err(
            t.line,
            format!(
                "expected a real number for argument {i} of {d}, found '{}'{}",
                clip(t.text),
                hint(t)
            ),
        )),
    }
}

pub(super) struct Loader<'o> {
    pub opts: &'o LoadOptions,
    pub scene: Scene,
    /// Primitives read, as oconv counts them (an octree's staleness check).
    pub count: usize,
    /// The modifier namespace: materials and aliases, latest definition wins.
    pub mods: HashMap<String, MaterialId>,
    /// Patterns, textures and pattern mixtures, in the same namespace as
    /// `mods` (a name is in at most one of the two).
    pub modnames: HashMap<String, ModifierId>,
    /// The function language of the scene's patterns.
    pub cal: types::func::CalState,
    /// Files being read (canonical path, display name), for cycle detection.
    open: Vec<(PathBuf, String)>,
    seen: HashSet<PathBuf>,
    depth: usize,
    /// Reused buffers for real arguments and their lines.
    pub reals: Vec<f64>,
    pub lines: Vec<usize>,
    /// Instanced octrees read so far (canonical path → `Scene::objects` index).
    pub instanced: HashMap<PathBuf, u32>,
    /// The octrees being read as instances, outermost first (cycle detection).
    pub chain: Vec<PathBuf>,
}

impl<'o> Loader<'o> {
    pub fn new(opts: &'o LoadOptions) -> Self {
        Loader {
            opts,
            scene: Scene::default(),
            count: 0,
            mods: HashMap::new(),
            modnames: HashMap::new(),
            cal: types::func::CalState::default(),
            open: Vec::new(),
            seen: HashSet::new(),
            depth: 0,
            reals: Vec::new(),
            lines: Vec::new(),
            instanced: HashMap::new(),
            chain: Vec::new(),
        }
    }

    pub(super) fn read_file(
        &mut self,
        path: &Path,
        canon: PathBuf,
        text: &str,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        if self.seen.insert(canon.clone()) {
            self.scene.files.push(path.to_path_buf());
        }
        let src = Source::of_file(path);
        self.open.push((canon, src.name.clone()));
        self.depth += 1;
        let r = self.parse(text, &src, ctx);
        self.depth -= 1;
        self.open.pop();
        r
    }

    fn parse(&mut self, text: &str, src: &Source, ctx: &XformCtx) -> Result<(), SceneError> {
        let mut lx = Lexer::new(text);
        loop {
            match lx.next_item().map_err(|e| src.err(e.line, e.msg))? {
                None => return Ok(()),
                Some(Item::Command { text, line }) => self.command(text, line, src, ctx)?,
                Some(Item::Primitive) => self.primitive(&mut lx, src, ctx)?,
            }
        }
    }

    fn primitive(
        &mut self,
        lx: &mut Lexer<'_>,
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        let m = next(lx, src, || "a modifier".into())?;
        let ty = next(lx, src, || {
            format!("a primitive type after modifier '{}'", clip(m.text))
        })?;
        let def = match types::find(ty.text) {
            Some(def) => Some(def),
            None if ty.text == "alias" => None,
            None if types::UNSUPPORTED.contains(&ty.text) => {
                return Err(src.err(
                    ty.line,
                    format!("primitive type '{}' is not supported yet", ty.text),
                ));
            }
            None => {
                return Err(src.err(
                    ty.line,
                    format!("unknown primitive type '{}'", clip(ty.text)),
                ))
            }
        };
        let id = next(lx, src, || {
            format!("an identifier after '{} {}'", clip(m.text), ty.text)
        })?;
        let Some(def) = def else {
            let old = next(lx, src, || {
                format!("the modifier that alias '{}' stands for", clip(id.text))
            })?;
            self.count += 1;
            return self.alias(m, id, old, src);
        };
        let d = Desc {
            ty: ty.text,
            id: id.text,
        };
        let (ns, ns_line) = count(lx, src, "string", &d)?;
        let mut strings = Vec::new();
        for i in 0..ns {
            strings.push(next(lx, src, || {
                format!("{ns} strings for {d}, found {i}")
            })?);
        }
        let (ni, ni_line) = count(lx, src, "integer", &d)?;
        // No type takes integers, so there are none to read.
        if let Some(msg) = def.ints.check(List::Integers, ni) {
            return Err(src.err(ni_line, format!("{d} {msg}")));
        }
        let (nr, nr_line) = count(lx, src, "real", &d)?;
        self.reals.clear();
        self.lines.clear();
        for i in 0..nr {
            let t = next(lx, src, || format!("{nr} reals for {d}, found {i}"))?;
            self.reals.push(real(&t, src, &d, i + 1)?);
            self.lines.push(t.line);
        }
        let p = Prim {
            m,
            id,
            ty: ty.text,
            strings,
        };
        self.build(def, &p, [ns_line, nr_line], src, ctx)
    }

    /// Checks the counts of a primitive whose reals are in `self.reals`
    /// (their lines in `self.lines`; `lines` those of the string and real
    /// counts) and builds it.
    pub(super) fn build(&mut self, def: &types::TypeDef, p: &Prim, lines: [usize; 2], src: &Source, ctx: &XformCtx) -> Result<(), SceneError> {
        let d = p.desc();
        if let Some(msg) = def.strings.check(List::Strings, p.strings.len()) {
            return Err(src.err(lines[0], format!("{d} {msg}")));
        }
        if let Some(msg) = def.reals.check(List::Reals, self.reals.len()) {
            return Err(src.err(lines[1], format!("{d} {msg}")));
        }
        self.count += 1;
        let mut reals = std::mem::take(&mut self.reals);
        let r = match &def.build {
            Build::Surface(kind, shape) => self.surface(*kind, *shape, p, &mut reals, src, ctx),
            Build::Material(t) => self.material(t, p, &mut reals, src, ctx),
            Build::Pattern(f) => self.pattern(*f, p, &reals, src, ctx),
            Build::Instance => self.instance(p, src, ctx),
        };
        self.reals = reals;
        r
    }

    /// Error if transformed values no longer fit the f32 model.
    fn check_range(&self, r: &[f64], p: &Prim, src: &Source) -> Result<(), SceneError> {
        if r.iter().all(|x| (*x as f32).is_finite()) {
            Ok(())
        } else {
            Err(src.err(
                p.m.line,
                format!(
                    "{} has arguments outside the single-precision range after its transform",
                    p.desc()
                ),
            ))
        }
    }

    pub(super) fn lookup(&self, t: &Tok, src: &Source) -> Result<MaterialId, SceneError> {
        self.mods
            .get(t.text)
            .copied()
            .ok_or_else(|| src.err(t.line, format!("undefined modifier '{}'", clip(t.text))))
    }

    fn surface(
        &mut self,
        kind: SurfKind,
        shape: ShapeFn,
        p: &Prim,
        r: &mut [f64],
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        let modifier = ctx.newmod.as_deref().unwrap_or(p.m.text);
        let material = match modifier {
            "void" => None,
            "inherit" => {
                return Err(src.err(p.m.line, "'inherit' can only be the modifier of an alias"))
            }
            name => match self.mods.get(name) {
                Some(&id) => Some(id),
                None if self.modnames.contains_key(name) => {
                    return Err(src.err(
                        p.m.line,
                        format!(
                            "{} is modified by pattern '{}': a surface's modifier must be a material (put the pattern on the material)",
                            p.desc(),
                            clip(name)
                        ),
                    ))
                }
                None => {
                    let from = if ctx.newmod.is_some() {
                        " (given by xform -m)"
                    } else {
                        ""
                    };
                    return Err(src.err(
                        p.m.line,
                        format!("undefined modifier '{}'{from}", clip(name)),
                    ));
                }
            },
        };
        let k = ctx.surface(kind, r);
        self.check_range(r, p, src)?;
        let shape = shape(r, k.inside_out()).map_err(|(arg, msg)| {
            src.err(
                self.lines.get(arg).copied().unwrap_or(p.m.line),
                format!("{} {msg}", p.desc()),
            )
        })?;
        if matches!(shape, Shape::Source { .. }) {
            self.scene.distant.push(self.scene.surfaces.len() as u32);
        }
        self.scene.surfaces.push(Surface {
            name: ctx.name(p.id.text),
            shape,
            material,
            modifier: modifier.to_string(),
            loc: src.loc(p.m.line),
        });
        Ok(())
    }

    fn material(
        &mut self,
        t: &MaterialType,
        p: &Prim,
        r: &mut [f64],
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        let modifier = self.chain_head(p, src)?;
        (t.transform)(ctx, r);
        self.check_range(r, p, src)?;
        let cal = std::cell::RefCell::new(std::mem::take(&mut self.cal));
        let modifiers = std::cell::RefCell::new(std::mem::take(&mut self.scene.modifiers));
        let lookup = |s: &Tok| self.lookup(s, src);
        let named = |n: &str| self.named(n);
        let built = (t.build)(&Args { p, reals: r, src, lookup: &lookup, named: &named, ctx, cal: &cal, modifiers: &modifiers });
        self.cal = cal.into_inner();
        self.scene.modifiers = modifiers.into_inner();
        let material = built?;
        if let Some(w) = material.warning() {
            self.scene.warnings.push(format!("{}: {}: {w}", src.loc(p.m.line), p.desc()));
        }
        let id = MaterialId::try_from(self.scene.materials.len())
            .map_err(|_| src.err(p.m.line, "too many materials"))?;
        self.scene.materials.push(NamedMaterial {
            name: p.id.text.to_string(),
            material,
            modifier,
            loc: src.loc(p.m.line),
        });
        self.modnames.remove(p.id.text);
        self.mods.insert(p.id.text.to_string(), id);
        Ok(())
    }

    /// The modifier chain a material or pattern starts: its modifier,
    /// void or a pattern (a material there is an error, as Radiance's
    /// "conflicting material").
    fn chain_head(&self, p: &Prim, src: &Source) -> Result<Option<ModifierId>, SceneError> {
        match p.m.text {
            "void" => Ok(None),
            "inherit" => Err(src.err(p.m.line, "'inherit' can only be the modifier of an alias")),
            name if self.modnames.contains_key(name) => Ok(self.modnames.get(name).copied()),
            name if self.mods.contains_key(name) => Err(src.err(
                p.m.line,
                format!("{} cannot be modified by material '{}': only patterns, textures and mixtures of them modify materials and patterns", p.desc(), clip(name)),
            )),
            name => Err(src.err(p.m.line, format!("undefined modifier '{}'", clip(name)))),
        }
    }

    /// What `name` stands for here (Radiance's `lastmod`).
    fn named(&self, name: &str) -> Option<types::Named> {
        match name {
            "void" => Some(types::Named::Void),
            _ => self
                .mods
                .get(name)
                .map(|&m| types::Named::Material(m))
                .or_else(|| self.modnames.get(name).map(|&m| types::Named::Modifier(m))),
        }
    }

    /// A pattern, texture or mixture (built by `build`), named in the
    /// modifier namespace; a mixture of materials becomes a material.
    fn pattern(&mut self, build: PatternFn, p: &Prim, r: &[f64], src: &Source, ctx: &XformCtx) -> Result<(), SceneError> {
        // A pattern modified by a material (Radiance's rayshade walks on to
        // it) makes a material: that one, with this pattern on its chain.
        let under = match p.m.text {
            name if !self.modnames.contains_key(name) => self.mods.get(name).copied(),
            _ => None,
        };
        let next = match under {
            Some(m) => self.scene.materials[m as usize].modifier,
            None => self.chain_head(p, src)?,
        };
        let mut cal = std::mem::take(&mut self.cal);
        let built = {
            let named = |n: &str| self.named(n);
            let mut a = PatternArgs { p, reals: r, src, dir: &src.dir, ctx, cal: &mut cal, named: &named };
            build(&mut a)
        };
        self.cal = cal;
        let args: Arc<[f64]> = r.into();
        let loc = src.loc(p.m.line);
        let name = p.id.text.to_string();
        let push = |ld: &mut Self, kind, next, to_local, to_world| {
            ld.scene.modifiers.push(Modifier { name: name.clone(), kind, next, to_local, to_world, args: args.clone(), loc: loc.clone() });
            (ld.scene.modifiers.len() - 1) as ModifierId
        };
        match built? {
            PatternBuilt::Modifier { kind, to_local, to_world } => {
                let id = push(self, kind, next, to_local, to_world);
                if let Some(m) = under {
                    let mut nm = self.scene.materials[m as usize].clone();
                    nm.name = name.clone();
                    nm.modifier = Some(id);
                    nm.loc = loc.clone();
                    let mid = MaterialId::try_from(self.scene.materials.len()).map_err(|_| src.err(p.m.line, "too many materials"))?;
                    self.scene.materials.push(nm);
                    self.modnames.remove(p.id.text);
                    self.mods.insert(name.clone(), mid);
                } else {
                    self.mods.remove(p.id.text);
                    self.modnames.insert(name.clone(), id);
                }
            }
            PatternBuilt::MaterialMix { fore, back, coef, to_local, to_world } => {
                if next.is_some() || under.is_some() {
                    return Err(src.err(p.m.line, format!("{} mixes materials and must have modifier void (Radiance: inappropriate modifier)", p.desc())));
                }
                let coef = push(self, coef, None, to_local, to_world);
                let id = MaterialId::try_from(self.scene.materials.len()).map_err(|_| src.err(p.m.line, "too many materials"))?;
                self.scene.materials.push(NamedMaterial { name: name.clone(), material: Material::Mix { fore, back, coef }, modifier: None, loc: loc.clone() });
                self.modnames.remove(p.id.text);
                self.mods.insert(name.clone(), id);
            }
        }
        Ok(())
    }

    /// `mod alias new old` (readobj.c): with `void` or `inherit` a new name
    /// for `old`; another modifier would have to be a pattern.
    pub(super) fn alias(&mut self, m: Tok, id: Tok, old: Tok, src: &Source) -> Result<(), SceneError> {
        match m.text {
            "void" | "inherit" => {}
            // A copy of material `old` modified by pattern `name` (readobj.c).
            name if self.modnames.contains_key(name) => {
                let Some(&target) = self.mods.get(old.text) else {
                    return Err(src.err(old.line, format!("alias '{}' with pattern '{}' needs a material to copy, and '{}' is not one", clip(id.text), clip(name), clip(old.text))));
                };
                let mut copy = self.scene.materials[target as usize].clone();
                copy.name = id.text.to_string();
                copy.modifier = self.modnames.get(name).copied();
                copy.loc = src.loc(m.line);
                let nid = MaterialId::try_from(self.scene.materials.len()).map_err(|_| src.err(m.line, "too many materials"))?;
                self.scene.materials.push(copy);
                self.modnames.remove(id.text);
                self.mods.insert(id.text.to_string(), nid);
                return Ok(());
            }
            name if self.mods.contains_key(name) => {
                return Err(src.err(
                    m.line,
                    format!(
                        "alias '{}' would put material '{}' under material '{}': only patterns, textures and mixtures modify materials",
                        clip(id.text),
                        clip(old.text),
                        clip(name)
                    ),
                ));
            }
            name => return Err(src.err(m.line, format!("undefined modifier '{}'", clip(name)))),
        }
        if let Some(&target) = self.mods.get(old.text) {
            self.modnames.remove(id.text);
            self.mods.insert(id.text.to_string(), target);
        } else if let Some(&target) = self.modnames.get(old.text) {
            self.mods.remove(id.text);
            self.modnames.insert(id.text.to_string(), target);
        } else {
            return Err(src.err(
                old.line,
                format!("alias '{}' refers to undefined modifier '{}'", clip(id.text), clip(old.text)),
            ));
        }
        Ok(())
    }

    fn command(
        &mut self,
        raw: &str,
        line: usize,
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        let shown = clip(raw.replace("\\\n", " ").trim());
        if shown.is_empty() {
            return Err(src.err(line, "empty command after '!'"));
        }
        if self.depth > MAX_DEPTH {
            return Err(src.err(
                line,
                format!("includes and commands nested more than {MAX_DEPTH} deep"),
            ));
        }
        match split_pipeline(raw) {
            Some(stages) if stages.iter().all(|w| generators::is_native(&w[0])) => {
                let out = self.output_source(&shown, line, src);
                self.pipeline(&stages, None, &out, line, src, ctx)
            }
            _ => self.shell(raw, &shown, line, src, ctx),
        }
    }

    /// Runs native `stages` (`a | xform ... | xform ...`): the last xform
    /// is the outermost transform; an xform without files reads the stages
    /// before it, and the first stage's generator runs once (`text`).
    fn pipeline(
        &mut self,
        stages: &[Vec<String>],
        mut text: Option<String>,
        out: &Source,
        line: usize,
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        let Some((last, before)) = stages.split_last() else {
            return Ok(());
        };
        let program = last[0].as_str();
        if program != "xform" {
            if !before.is_empty() {
                return Err(src.err(line, format!("{program}: only xform reads the output of a command before it")));
            }
            let text = match text {
                Some(t) => t,
                None => self.generate(last, line, src)?,
            };
            return self.generated(&text, out, ctx);
        }
        let dir = src.dir.clone();
        let argfile = move |f: &str| {
            let path = dir.join(f);
            std::fs::read_to_string(&path).map_err(|e| format!("cannot open argument file '{}': {e}", path.display()))
        };
        let r = xform::for_each_run(last, &argfile, &mut |run: xform::XformRun| {
            let sub = run.ctx.within(ctx);
            if !run.files.is_empty() {
                return run.files.iter().try_for_each(|f| self.include(f, line, src, &sub));
            }
            if before.is_empty() {
                return Err(src.err(line, "xform: no file given and no command before it to read"));
            }
            if text.is_none() && before.len() == 1 && before[0][0] != "xform" {
                text = Some(self.generate(&before[0], line, src)?);
            }
            self.pipeline(before, text.clone(), out, line, src, &sub)
        });
        match r {
            Ok(()) => Ok(()),
            Err(RunError::Args(m)) => Err(src.err(line, format!("xform: {m}"))),
            Err(RunError::Inner(e)) => Err(e),
        }
    }

    /// Output of the native generator `words[0]`.
    fn generate(&self, words: &[String], line: usize, src: &Source) -> Result<String, SceneError> {
        let env = generators::Env { dir: &src.dir, lang: Some(&generators::language::Cal) };
        let fail = |e: String| src.err(line, format!("{}: {e}", words[0]));
        generators::run(words, &env).unwrap_or_else(|| Err("not a native generator".into())).map_err(fail)
    }

    fn include(
        &mut self,
        file: &str,
        line: usize,
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        // As xform's getpath: along RAYPATH, `.` being the file's directory.
        let path = generators::find_on_raypath(file, &src.dir).unwrap_or_else(|| src.dir.join(file));
        let shown = path.display().to_string();
        let cant = |e: &dyn fmt::Display| {
            let resolved = if shown == file {
                String::new()
            } else {
                format!(" ({shown})")
            };
            src.err(line, format!("cannot open '{}'{resolved}: {e}", clip(file)))
        };
        let canon = std::fs::canonicalize(&path).map_err(|e| cant(&e))?;
        if let Some(i) = self.open.iter().position(|(c, _)| *c == canon) {
            let chain: Vec<&str> = self.open[i..]
                .iter()
                .map(|(_, n)| n.as_str())
                .chain([shown.as_str()])
                .collect();
            return Err(src.err(line, format!("include cycle: {}", chain.join(" -> "))));
        }
        let text = match read_text(&path) {
            Ok(t) => t,
            Err(ReadError::Io(e)) => return Err(cant(&e)),
            Err(ReadError::Utf8 { line, byte }) => {
                return Err(SceneError::at(&shown, line, utf8_msg(byte)))
            }
        };
        self.read_file(&path, canon, &text, ctx)
    }

    fn output_source(&self, shown: &str, line: usize, src: &Source) -> Source {
        Source {
            name: format!("{}:{} (output of '{}')", src.name, line, shown),
            file: src.file.clone(),
            fixed_line: Some(src.fixed_line.unwrap_or(line)),
            dir: src.dir.clone(),
        }
    }

    fn generated(&mut self, text: &str, out: &Source, ctx: &XformCtx) -> Result<(), SceneError> {
        self.depth += 1;
        let r = self.parse(text, out, ctx);
        self.depth -= 1;
        r
    }

    fn shell(
        &mut self,
        raw: &str,
        shown: &str,
        line: usize,
        src: &Source,
        ctx: &XformCtx,
    ) -> Result<(), SceneError> {
        if !self.opts.allow_shell {
            return Err(src.err(
                line,
                format!("refusing to run shell command '{shown}' found in the scene (pass --allow-shell to allow it)"),
            ));
        }
        let mut cmd = std::process::Command::new("sh");
        cmd.arg("-c")
            .arg(raw)
            .stdin(std::process::Stdio::null())
            .stderr(std::process::Stdio::inherit());
        if !src.dir.as_os_str().is_empty() {
            cmd.current_dir(&src.dir);
        }
        let out = cmd
            .output()
            .map_err(|e| src.err(line, format!("cannot run shell command '{shown}': {e}")))?;
        if !out.status.success() {
            return Err(src.err(
                line,
                format!("shell command '{shown}' failed ({})", out.status),
            ));
        }
        let osrc = self.output_source(shown, line, src);
        let text = String::from_utf8(out.stdout).map_err(|e| {
            let (l, byte) = utf8_error(&e);
            osrc.err(l, utf8_msg(byte))
        })?;
        self.generated(&text, &osrc, ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn parse(s: &str) -> Result<Scene, String> {
        parse_str(s, "t.rad", &LoadOptions::default()).map_err(|e| e.to_string())
    }

    #[test]
    fn error_points_at_the_offending_line() {
        let e = parse("void sphere s\n0\n0\n4 0 0 0\n0\n").unwrap_err();
        assert_eq!(e, "t.rad:5: sphere 's' has zero radius (0)");
        let e = parse("void plastic x\n0\n3 1 2 3\n").unwrap_err();
        assert_eq!(
            e,
            "t.rad:3: plastic 'x' takes no integer arguments (no Radiance primitive does), found 3"
        );
        let e = parse("void plastic x\n1 'a b'\n0\n5 1 1 1 0 0\n").unwrap_err();
        assert_eq!(e, "t.rad:2: plastic 'x' takes no string arguments, found 1");
        let e = parse("void mirror x 1 nothing 0 3 1 1 1").unwrap_err();
        assert!(e.contains("nothing"), "{e}");
    }

    #[test]
    fn gensky_idiom_loads_with_sky_patterns() {
        let s = parse(
            "!gensky 3 21 12 +s -a 40 -o 105 -m 105\n\
             skyfunc glow skyglow 0 0 4 1 1 1 0\n\
             skyglow source sky 0 0 4 0 0 1 180\n\
             skyfunc glow groundglow 0 0 4 1 .8 .5 0\n\
             groundglow source ground 0 0 4 0 0 -1 180\n",
        )
        .unwrap();
        let names: Vec<&str> = s.distant.iter().map(|&i| s.surfaces[i as usize].name.as_str()).collect();
        assert_eq!(names, ["sun", "sky", "ground"]);
        let glow = s.materials.iter().find(|m| m.name == "skyglow").unwrap();
        let Some(crate::scene::sky::SkyFunc::Skybright { sky_type: 1, sun, .. }) = s.sky_func(glow) else {
            panic!("skyglow has no clear-sky pattern: {:?}", glow.modifier)
        };
        // gensky +s writes the same unit sun vector into `source sun` and the pattern.
        let Shape::Source { dir, .. } = s.surfaces[s.distant[0] as usize].shape else { panic!() };
        assert!((sun.as_vec3() - dir).length() < 1e-5, "{sun} vs {dir}");
        assert!(s.materials.iter().find(|m| m.name == "solar").unwrap().modifier.is_none());
        // Looking up: the sky; looking down: the ground glow (its own pattern, 0.8 green).
        let up = s.sky_radiance(Vec3::Z).unwrap();
        assert!(up[0] > 0.0 && up[0] == up[2], "{up:?}");
        let down = s.sky_radiance(-Vec3::Z).unwrap();
        assert!((down[1] / down[0] - 0.8).abs() < 1e-5, "{down:?}");
        // Towards the sun the 0.5-degree sun wins over the sky (smallest angle).
        assert!(s.sky_radiance(dir).unwrap()[0] > 1e5);
    }

    #[test]
    fn pattern_errors_are_explained() {
        let e = parse("void brightfunc f\n2 fn my_missing.cal\n0 0").unwrap_err();
        assert!(e.starts_with("t.rad:2: brightfunc 'f': cannot find function file \"my_missing.cal\" (looked in "), "{e}");
        let e = parse("void brightfunc f 2 skybr skybright.cal 0 2 2 1").unwrap_err();
        assert!(e.starts_with("t.rad:1: brightfunc 'f': skybright.cal"), "{e}");
        let e = parse("void brightfunc f 1 x 0 0").unwrap_err();
        assert!(e.contains("needs at least 2 string arguments (expression funcfile [transform])"), "{e}");
        let e = parse("void colorfunc f 4 1 (2 3 . 0 0").unwrap_err();
        assert!(e.starts_with("t.rad:1: t.rad: colorfunc 'f' string 2:1:"), "{e}");
        let e = parse("void brightfunc f 2 undefined_thing . 0 0").unwrap_err();
        assert!(e.contains("brightfunc 'f'") && e.contains("undefined_thing"), "{e}");
        let e = parse("void brightfunc f 2 arg(3) . 0 2 1 2").unwrap_err();
        assert!(e.contains("brightfunc 'f'"), "{e}");
        let e = parse("void brightfunc f 4 Px . -s q 0 0").unwrap_err();
        assert!(e.contains("bad transform"), "{e}");
        let pat = "void brightfunc f 2 .5 . 0 0\n";
        let e = parse(&format!("{pat}f sphere s 0 0 4 0 0 0 1")).unwrap_err();
        assert!(e.contains("a surface's modifier must be a material"), "{e}");
        // A later material of the same name replaces the pattern.
        let s = parse(&format!("{pat}void glow f 0 0 4 1 1 1 0\nf glow g 0 0 4 1 1 1 0")).unwrap_err();
        assert!(s.contains("cannot be modified by material 'f'"), "{s}");
        let e = parse("void mixfunc m 4 nothere void .5 . 0 0").unwrap_err();
        assert!(e.contains("undefined modifier 'nothere'"), "{e}");
    }

    #[test]
    fn chains_link_patterns_materials_and_aliases() {
        let s = parse_str(
            "void brightfunc a 2 .5 . 0 0\n\
             a colorfunc b 6 1 2 3 . -s 2 0 0\n\
             b plastic p 0 0 5 1 1 1 0 0\n\
             void plastic q 0 0 5 1 1 1 0 0\n\
             void mixfunc mx 4 p q .25 . 0 0\n\
             a alias pa q\n\
             void alias b2 b\n\
             b2 plastic r 0 0 5 1 1 1 0 0\n",
            "t.rad",
            &LoadOptions::default(),
        )
        .unwrap();
        assert_eq!(s.modifiers.len(), 3, "{:?}", s.modifiers);
        let m = |n: &str| s.materials.iter().position(|m| m.name == n).unwrap();
        assert_eq!(s.materials[m("p")].modifier, Some(1));
        assert_eq!(s.modifiers[1].next, Some(0));
        assert_eq!(s.modifiers[1].to_local.sca, 0.5);
        assert_eq!(s.materials[m("q")].modifier, None);
        assert_eq!(s.materials[m("mx")].material, Material::Mix { fore: Some(m("p") as u32), back: Some(m("q") as u32), coef: 2 });
        assert_eq!(s.materials[m("pa")].modifier, Some(0));
        assert_eq!(s.materials[m("r")].modifier, Some(1));
        assert!(s.cal.is_some());
    }
}
