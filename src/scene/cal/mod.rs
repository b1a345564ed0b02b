//! Radiance's function language: `.cal` files and `-e` expressions, read
//! once into a [`Program`] and evaluated per ray by many threads.
//!
//! # Use
//!
//! ```
//! use slowlight::scene::cal::{Compiler, Dialect, Evaluator, RayState};
//! use std::sync::Arc;
//! let mut c = Compiler::new(Dialect::Renderer);
//! c.source("stripes(w) = if(frac(Px/w) - .5, 1, .2); k = stripes(A1);", "<-e>", "").unwrap();
//! let prog = Arc::new(c.finish());
//! let k = prog.variable("k", "").unwrap();
//! let mut ev = Evaluator::new(prog.clone());        // one per thread
//! let args = [0.5];
//! ev.set_ray(&RayState { p: [0.3, 0., 0.], args: &args, ..RayState::default() });
//! assert_eq!(ev.var(k).unwrap(), 1.0);
//! let f = prog.function("stripes", "").unwrap();
//! assert_eq!(ev.call(f, &[1.0]).unwrap(), 0.2);    // Px = 0.3: frac(.3) - .5 < 0
//! ```
//!
//! * [`Compiler`]: `file(path, ctx)`, `source(text, name, ctx)` (an `-e`
//!   string), `expression(text, name, ctx)` (a primitive's string argument,
//!   giving an [`ExprHandle`]), then `finish()`. [`Dialect::Renderer`]
//!   starts from what rtrace defines (the ray channels below, `arg`, `erf`,
//!   `erfc`, the noise functions, and all of `rayinit.cal`, embedded);
//!   [`Dialect::Rcalc`] from what rcalc defines (the calfunc library, `PI`)
//!   and reads `$N = e;` output assignments; [`Dialect::Generator`] from
//!   the calfunc library alone, without channels, as genrev, gensurf and
//!   genworm: the host adds its constants and functions with
//!   `constant(name, value)` and `native(name, nargs, f)` (calcomp's
//!   `varset` and `funset`; natives are constant functions, and a
//!   definition of the same name in the sources takes precedence).
//! * [`Program::value`] computes an expression once against a finished
//!   program (calcomp's `eval`: a generator's segment counts).
//! * Contexts: a pattern's file `wood.cal` is read in context
//!   `context_for_file("wood.cal")` = "`wood" as Radiance's getfunc does;
//!   its names are then `name`wood`, and names not defined there are found
//!   in the global context (rayinit.cal). Use "" for `-e` strings.
//! * [`Program::variable`] / [`Program::function`] look up a name in a
//!   context and give a handle; [`Evaluator`] (`Send`, one per thread,
//!   reusable, no allocation in steady state) evaluates: `set_ray` (or
//!   `set_inputs` for `$N`, or `new_point` for generators) starts a new
//!   point, then `var`, `expr`, `call`, `call2`.
//!
//! # Ray state
//!
//! [`RayState`] holds what func.c's `chanvalue` gives a pattern, already in
//! the primitive's local frame: the caller applies the modifier's
//! transform (`-t`, `-s`, `-rx` … after the string arguments, composed with
//! the instance's) to D, N, P (P as a point, D and N as directions divided
//! by the scale), and sets S, T (origin) and I, J, K (the frame's unit
//! vectors) from it; distances T and Ts are multiplied by the scale. With no
//! transform: S = 1, origin 0, I J K the axes. The channels are
//! `$1-3` D, `$4-6` N, `$7-9` P, `$10` T, `$11` Rdot, `$12` S, `$13-15`
//! Tx Ty Tz, `$16-24` I J K, `$25` Ts, `$26-27` Lu Lv, as func.c; slowlight
//! adds `$28-34` NxP NyP NzP RdotP CrP CgP CbP and `$35-37` DxA DyA DzA,
//! which Radiance sets by other means.
//!
//! # Errors and numbers
//!
//! Syntax errors are `file:line:column: … expected` (a [`CalError`]).
//! Evaluation errors (undefined name, too few arguments, recursion deeper
//! than a fixed frame budget, `arg(n)` past the primitive's arguments) are an
//! [`EvalError`] naming where the name was used; Radiance quits on them.
//! Division by zero gives 0, as Radiance (which also warns); other
//! operations follow IEEE and the C library, as Radiance 6.0a does: NaN and
//! infinities propagate (`sqrt(-1)` is NaN, `log(0)` is −inf), and
//! `select` out of range gives 0. Redefining a name replaces it everywhere
//! (Radiance's hard links); in the renderer dialect a changed definition is
//! recorded in [`Program::warnings`] ("redefined constant expression"), as
//! rtrace warns. Numbers already folded from a constant keep its old value.
//! Documented in `docs/function-language.md`.

mod builtins;
mod compile;
mod eval;
mod noise;
mod program;
#[cfg(test)]
mod tests;

pub use builtins::Builtin;
pub use compile::context_path;
pub use eval::Evaluator;
pub use noise::{fnoise3, perlin_noise};
pub use program::{NativeFn, Program};

use std::path::{Path, PathBuf};

/// Radiance's rayinit.cal (Radiance 6.0a, LBNL BSD-style licence, see
/// tests/data/cal/README.md), read as the renderer's base context.
pub(crate) const RAYINIT_CAL: &str = include_str!("rayinit.cal");

/// Library files of Radiance 6.0a built in (LBNL BSD-style licence, see
/// tests/data/cal/README.md).
const BUILT_IN_FILES: [(&str, &str); 3] = [
    ("skybright.cal", include_str!("lib/skybright.cal")),
    ("perezlum.cal", include_str!("lib/perezlum.cal")),
    ("tmesh.cal", include_str!("lib/tmesh.cal")),
];

/// func.c's channel variables, plus the BRDF and prism extras.
pub(crate) const RAY_CHANNELS: &str = "Dx=$1;Dy=$2;Dz=$3;Nx=$4;Ny=$5;Nz=$6;Px=$7;Py=$8;Pz=$9;\
T=$10;Ts=$25;Rdot=$11;S=$12;Tx=$13;Ty=$14;Tz=$15;Ix=$16;Iy=$17;Iz=$18;Jx=$19;Jy=$20;Jz=$21;\
Kx=$22;Ky=$23;Kz=$24;Lu=$26;Lv=$27;NxP=$28;NyP=$29;NzP=$30;RdotP=$31;CrP=$32;CgP=$33;CbP=$34;\
DxA=$35;DyA=$36;DzA=$37;";

/// Number of ray channels.
pub const CHANNELS: usize = 37;

/// Which program's language: rcalc's (input and output channels), the
/// renderer's (ray channels, rayinit.cal) or the generators' (neither).
/// All three fold constants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dialect {
    #[default]
    Renderer,
    Rcalc,
    /// genrev, gensurf, genworm: the calfunc library, no `$N`.
    Generator,
}

/// A reading error: syntax (with file, line and column) or a file not
/// found; or, from [`Program::value`], an evaluation error.
#[derive(Debug, thiserror::Error)]
pub enum CalError {
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error("{file}:{line}:{col}: {msg}")]
    Syntax { file: String, line: u32, col: u32, msg: String },
    #[error("cannot find function file \"{name}\" (looked in {looked})")]
    NotFound { name: String, looked: String },
    #[error("{path}: {err}")]
    Io { path: String, err: std::io::Error },
}

/// An evaluation error: the message starts with `file:line:col` of the use.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct EvalError {
    pub message: String,
}

/// A variable of a program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VarHandle(pub(crate) u32);
/// A function of a program (defined or from the library).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FnHandle(pub(crate) u32);
/// An expression compiled with [`Compiler::expression`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExprHandle(pub(crate) u32);

/// What a pattern sees at a hit, in the primitive's frame (see the module
/// documentation for the transform); `args` are its real arguments.
#[derive(Clone, Copy, Debug)]
pub struct RayState<'a> {
    /// Dx Dy Dz: ray direction.
    pub d: [f64; 3],
    /// Nx Ny Nz: surface normal.
    pub n: [f64; 3],
    /// Px Py Pz: intersection point.
    pub p: [f64; 3],
    /// T: distance from the ray's start (the eye for primary rays).
    pub t: f64,
    /// Ts: single-ray (shadow) distance.
    pub ts: f64,
    /// Rdot: cosine between ray and normal, in [-1, 1].
    pub rdot: f64,
    /// S: scale of the transform.
    pub s: f64,
    /// Tx Ty Tz: origin of the transform.
    pub origin: [f64; 3],
    /// Ix…Kz: unit vectors of the transform.
    pub i: [f64; 3],
    pub j: [f64; 3],
    pub k: [f64; 3],
    /// Lu Lv: local (u, v) of mesh surfaces.
    pub uv: [f64; 2],
    /// NxP NyP NzP, RdotP, CrP CgP CbP: the perturbed normal, its dot product
    /// and the material colour (*func and *data materials).
    pub n_perturbed: [f64; 3],
    pub rdot_perturbed: f64,
    pub c_perturbed: [f64; 3],
    /// DxA DyA DzA: direction to the target source (prism1, prism2).
    pub to_source: [f64; 3],
    /// The primitive's real arguments: `arg(n)`, A1…A10, AC.
    pub args: &'a [f64],
}

impl Default for RayState<'_> {
    fn default() -> Self {
        RayState {
            d: [0.0; 3],
            n: [0.0; 3],
            p: [0.0; 3],
            t: 0.0,
            ts: 0.0,
            rdot: 0.0,
            s: 1.0,
            origin: [0.0; 3],
            i: [1.0, 0.0, 0.0],
            j: [0.0, 1.0, 0.0],
            k: [0.0, 0.0, 1.0],
            uv: [0.0; 2],
            n_perturbed: [0.0; 3],
            rdot_perturbed: 0.0,
            c_perturbed: [0.0; 3],
            to_source: [0.0; 3],
            args: &[],
        }
    }
}

/// Sets of ray channels, bit `c - 1` for `$c` (what [`Program::channels_read`]
/// gives and [`Evaluator::set_ray_reading`] takes).
pub mod chans {
    pub const D: u64 = 0b111;
    pub const N: u64 = 0b111 << 3;
    pub const P: u64 = 0b111 << 6;
    pub const T: u64 = 1 << 9;
    pub const RDOT: u64 = 1 << 10;
    pub const S: u64 = 1 << 11;
    pub const ORIGIN: u64 = 0b111 << 12;
    pub const I: u64 = 0b111 << 15;
    pub const J: u64 = 0b111 << 18;
    pub const K: u64 = 0b111 << 21;
    pub const TS: u64 = 1 << 24;
    pub const UV: u64 = 0b11 << 25;
    /// `$28-37`: the perturbed normal, its Rdot, the material colour, the direction to the source.
    pub const EXTRAS: u64 = 0b11_1111_1111 << 27;
    pub const ALL: u64 = !0;
}

impl RayState<'_> {
    /// The channels `$1 … $37` in order; only the parts in `reads` (see
    /// [`chans`]) are written.
    #[inline(always)]
    fn channels(&self, c: &mut [f64; CHANNELS], reads: u64) {
        let mut put = |at: usize, part: &[f64]| {
            if reads >> at & ((1 << part.len()) - 1) != 0 {
                c[at..at + part.len()].copy_from_slice(part);
            }
        };
        put(0, &self.d);
        put(3, &self.n);
        put(6, &self.p);
        put(9, &[self.t, self.rdot.clamp(-1.0, 1.0), self.s]);
        put(12, &self.origin);
        put(15, &self.i);
        put(18, &self.j);
        put(21, &self.k);
        put(24, &[self.ts]);
        put(25, &self.uv);
        put(27, &self.n_perturbed);
        put(30, &[self.rdot_perturbed]);
        put(31, &self.c_perturbed);
        put(34, &self.to_source);
    }
}

/// The ray channels of a new evaluation point, written part by part in
/// place ([`Evaluator::set_ray_with`]): what [`RayState`] holds, for a
/// caller that computes only the parts its expressions read
/// ([`Program::channels_read`]). A part not written keeps its old value.
pub struct Channels<'a>(&'a mut [f64; CHANNELS]);

impl Channels<'_> {
    #[inline(always)]
    fn put<const N: usize>(&mut self, at: usize, v: [f64; N]) {
        if let Some(c) = self.0.get_mut(at..at + N) {
            c.copy_from_slice(&v);
        }
    }
    /// Dx Dy Dz.
    pub fn d(&mut self, v: [f64; 3]) {
        self.put(0, v);
    }
    /// Nx Ny Nz.
    pub fn n(&mut self, v: [f64; 3]) {
        self.put(3, v);
    }
    /// Px Py Pz.
    pub fn p(&mut self, v: [f64; 3]) {
        self.put(6, v);
    }
    pub fn t(&mut self, t: f64) {
        self.put(9, [t]);
    }
    /// Rdot, clamped to [-1, 1] as in `RayState`.
    pub fn rdot(&mut self, r: f64) {
        self.put(10, [r.clamp(-1.0, 1.0)]);
    }
    pub fn s(&mut self, s: f64) {
        self.put(11, [s]);
    }
    /// Tx Ty Tz.
    pub fn origin(&mut self, o: [f64; 3]) {
        self.put(12, o);
    }
    /// The frame's unit vector `k` (0: I, 1: J, 2: K).
    pub fn axis(&mut self, k: usize, v: [f64; 3]) {
        self.put(15 + 3 * k.min(2), v);
    }
    pub fn ts(&mut self, ts: f64) {
        self.put(24, [ts]);
    }
    /// Lu Lv.
    pub fn uv(&mut self, uv: [f64; 2]) {
        self.put(25, uv);
    }
    /// `$28-37` (the perturbed normal, its Rdot, the material colour, the
    /// direction to the source) at `RayState`'s default, zero.
    pub fn extras_zero(&mut self) {
        self.put(27, [0.0; 10]);
    }
}

/// Reads sources into a [`Program`].
pub struct Compiler {
    b: compile::Builder,
    raypath: Option<String>,
}

impl Compiler {
    pub fn new(dialect: Dialect) -> Compiler {
        Compiler { b: compile::Builder::new(dialect), raypath: None }
    }

    /// Uses this search path instead of the environment's RAYPATH.
    pub fn with_raypath(mut self, raypath: &str) -> Compiler {
        self.raypath = Some(raypath.to_string());
        self
    }

    /// Reads a `.cal` file found on RAYPATH (relative names also beside
    /// `scene_dir`) in context `ctx`; its path.
    ///
    /// Radiance's `skybright.cal`, `perezlum.cal` and `tmesh.cal` (what
    /// gensky, gendaylit and obj2rad output name) are built in: used when
    /// the search finds no file of that name.
    pub fn file(&mut self, name: &str, scene_dir: Option<&Path>, ctx: &str) -> Result<PathBuf, CalError> {
        let found = match &self.raypath {
            Some(rp) => find_in(name, rp, scene_dir),
            None => find_on_raypath(name, scene_dir),
        };
        let path = match found {
            Ok(p) => p,
            Err(e) => {
                let base = name.rsplit(['/', '\\']).next().unwrap_or(name);
                let Some((_, text)) = BUILT_IN_FILES.iter().find(|(n, _)| *n == base) else { return Err(e) };
                self.b.add_source(text, &format!("{base} (built in)"), ctx)?;
                return Ok(PathBuf::from(base));
            }
        };
        let text = std::fs::read_to_string(&path).map_err(|err| CalError::Io { path: path.display().to_string(), err })?;
        self.b.add_source(&text, &path.display().to_string(), ctx)?;
        Ok(path)
    }

    /// Reads definitions from a string (an `-e` argument).
    pub fn source(&mut self, text: &str, name: &str, ctx: &str) -> Result<(), CalError> {
        self.b.add_source(text, name, ctx)
    }

    /// Reads one expression (a primitive's string argument).
    pub fn expression(&mut self, text: &str, name: &str, ctx: &str) -> Result<ExprHandle, CalError> {
        self.b.add_expression(text, name, ctx)?;
        Ok(ExprHandle((self.b.program().exprs.len() - 1) as u32))
    }

    /// Defines the global constant `name` (calcomp's `varset` with `:`).
    pub fn constant(&mut self, name: &str, value: f64) {
        self.b.define_constant(name, value);
    }

    /// Defines the global library function `name` of `nargs` arguments
    /// (calcomp's `funset` with `:`): constant, so calls with constant
    /// arguments are folded when read; a definition in the sources hides it.
    pub fn native(&mut self, name: &str, nargs: u32, f: NativeFn) {
        self.b.define_native(name, nargs, f);
    }

    /// Flattens sums and products of everything read so far, as calcomp's
    /// `doptimize(1)` (genrev, gensurf and genworm call it before they
    /// evaluate): `a*(b*c)` is computed `(a*b)*c`, and `2*x*3` as `6*x`.
    pub fn optimize(&mut self) {
        self.b.optimize();
    }

    pub fn finish(self) -> Program {
        self.b.finish()
    }

    /// A function defined so far (or in the library), with its number of
    /// parameters (None for the library), looked up from context `ctx`.
    pub fn function(&self, name: &str, ctx: &str) -> Option<(FnHandle, Option<u32>)> {
        let p = self.b.program();
        p.function(name, ctx).map(|f| (f, p.nparams(f)))
    }

    /// The value of an expression read so far if it reads no ray parameter
    /// and no argument (a material's constant orientation); else the error
    /// says what it read.
    pub fn constant_value(&self, e: ExprHandle) -> Result<f64, EvalError> {
        let p = self.b.program();
        eval::fold(p, p.exprs[e.0 as usize])
    }
}

/// The context Radiance's getfunc gives a pattern's file argument: the
/// name without `.cal`, or "" for ".".
pub fn context_for_file(arg: &str) -> String {
    if arg == "." {
        return String::new();
    }
    context_path(arg.strip_suffix(".cal").filter(|s| !s.is_empty()).unwrap_or(arg))
}

impl Program {
    fn slot(&self, name: &str, ctx: &str) -> Option<u32> {
        (0..)
            .map_while(|lvl| compile::qualname(name, lvl, ctx))
            .find_map(|q| self.slots.iter().position(|s| s.name == q))
            .map(|s| s as u32)
    }

    /// A defined variable, looked up from context `ctx` as Radiance does.
    pub fn variable(&self, name: &str, ctx: &str) -> Option<VarHandle> {
        let s = self.slot(name, ctx)?;
        matches!(self.slots[s as usize].def, Some(program::Def::Var { .. })).then_some(VarHandle(s))
    }

    /// A defined or library function.
    pub fn function(&self, name: &str, ctx: &str) -> Option<FnHandle> {
        let s = self.slot(name, ctx).or_else(|| self.slot(&format!("{name}`"), ""))?;
        let slot = &self.slots[s as usize];
        (matches!(slot.def, Some(program::Def::Func { .. })) || (slot.def.is_none() && slot.lib.is_some()))
            .then_some(FnHandle(s))
    }

    /// The number of parameters of a defined or native function (None for
    /// the library, whose functions take variable counts).
    pub fn nparams(&self, f: FnHandle) -> Option<u32> {
        let slot = &self.slots[f.0 as usize];
        match (slot.def, slot.lib) {
            (Some(program::Def::Func { nparams, .. }), _) => Some(nparams),
            (None, Some(Builtin::Native(k))) => Some(self.natives[k as usize].nargs),
            _ => None,
        }
    }

    /// The value of the expression `text` (named `name` in errors) in
    /// context `ctx`, computed once against this program's definitions,
    /// as calcomp's `eval`. Reads a copy of the program: for values wanted
    /// once (a count), not per point.
    pub fn value(&self, text: &str, name: &str, ctx: &str) -> Result<f64, CalError> {
        let mut b = compile::Builder::resume(self.clone());
        let e = b.add_expression(text, name, ctx)?;
        Ok(eval::value_of(b.finish(), e)?)
    }

    /// Warnings of the renderer dialect (redefinitions), as rtrace prints them.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The ray channels (bit `c - 1` for `$c`, see [`chans`]) that
    /// evaluating these expressions can read: those of the nodes reachable
    /// through the definitions and functions they use. A channel left out
    /// is never read by them, so the caller need not compute it.
    pub fn channels_read(&self, exprs: &[ExprHandle]) -> u64 {
        use program::{Def, Node};
        let mut seen = vec![false; self.slots.len()];
        let mut todo: Vec<u32> = exprs.iter().map(|e| self.exprs[e.0 as usize]).collect();
        let mut reads = 0u64;
        let mut def = |s: u32, todo: &mut Vec<u32>| {
            if !std::mem::replace(&mut seen[s as usize], true) {
                if let Some(Def::Var { body, .. } | Def::Func { body, .. }) = self.slots[s as usize].def {
                    todo.push(body);
                }
            }
        };
        while let Some(id) = todo.pop() {
            match self.nodes[id as usize] {
                Node::Num(_) | Node::Arg(_) => {}
                Node::Chan(c) => reads |= if (1..=64).contains(&c) { 1 << (c - 1) } else { 0 },
                Node::Var(s) => def(s, &mut todo),
                Node::Neg(a) => todo.push(a),
                Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => todo.extend([a, b]),
                Node::Call { f, args, n } => {
                    // A function passed by name is a `Var` among the arguments.
                    if let program::Callee::Slot(s) = f {
                        def(s, &mut todo);
                    }
                    todo.extend_from_slice(&self.arglist[args as usize..(args + n) as usize]);
                }
            }
        }
        reads
    }

    /// rcalc's output channels, in order.
    pub fn output_channels(&self) -> impl Iterator<Item = u32> + '_ {
        self.outputs.iter().map(|o| o.0)
    }
}

/// Radiance's default library path when RAYPATH is not set.
pub const DEFAULT_RAYPATH: &str = ".:/usr/local/lib/ray";

/// Finds a file as Radiance's `getpath` with RAYPATH (default
/// [`DEFAULT_RAYPATH`]): absolute names and names starting with `./` or
/// `../` as they are, others in each RAYPATH folder in turn (`.` is the
/// current directory), then, if `scene_dir` is given, beside the scene file
/// that names it (slowlight reads scenes from other folders than the
/// current one). The error lists every place tried.
pub fn find_on_raypath(name: &str, scene_dir: Option<&Path>) -> Result<PathBuf, CalError> {
    let rp = std::env::var("RAYPATH").unwrap_or_else(|_| DEFAULT_RAYPATH.to_string());
    find_in(name, &rp, scene_dir)
}

/// [`find_on_raypath`] with an explicit search path.
pub fn find_in(name: &str, raypath: &str, scene_dir: Option<&Path>) -> Result<PathBuf, CalError> {
    let p = Path::new(name);
    let explicit = p.is_absolute() || name.starts_with("./") || name.starts_with("../");
    let cands: Vec<PathBuf> = if explicit {
        vec![p.to_path_buf()]
    } else {
        let dirs = raypath.split(':').map(|d| PathBuf::from(if d.is_empty() { "." } else { d }));
        dirs.chain(scene_dir.map(Path::to_path_buf)).map(|d| d.join(p)).collect()
    };
    match cands.iter().find(|c| c.is_file()) {
        Some(c) => Ok(c.clone()),
        None => Err(CalError::NotFound {
            name: name.to_string(),
            looked: cands.iter().map(|c| c.display().to_string()).collect::<Vec<_>>().join(", "),
        }),
    }
}
