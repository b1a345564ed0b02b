//! The library functions Radiance's calcomp provides (calfunc.c: if,
//! select, rand, min, max and the C math functions) and those the renderer
//! adds (func.c: arg, erf, erfc; noise3.c: noise3, noise3x/y/z, fnoise3).
//! Which set a program sees depends on its [`super::Dialect`]. A host
//! program adds its own with [`super::Compiler::native`] ([`Builtin::Native`]).

use super::Dialect;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    If,
    Select,
    Rand,
    Min,
    Max,
    Floor,
    Ceil,
    Sqrt,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Exp,
    Log,
    Log10,
    Erf,
    Erfc,
    Arg,
    Noise3,
    Noise3x,
    Noise3y,
    Noise3z,
    Fnoise3,
    /// A function of the host program (calcomp's `funset`): an index into
    /// `Program::natives`.
    Native(u32),
}

const COMMON: [(&str, Builtin); 18] = [
    ("acos", Builtin::Acos),
    ("asin", Builtin::Asin),
    ("atan", Builtin::Atan),
    ("atan2", Builtin::Atan2),
    ("ceil", Builtin::Ceil),
    ("cos", Builtin::Cos),
    ("exp", Builtin::Exp),
    ("floor", Builtin::Floor),
    ("if", Builtin::If),
    ("log", Builtin::Log),
    ("log10", Builtin::Log10),
    ("max", Builtin::Max),
    ("min", Builtin::Min),
    ("rand", Builtin::Rand),
    ("select", Builtin::Select),
    ("sin", Builtin::Sin),
    ("sqrt", Builtin::Sqrt),
    ("tan", Builtin::Tan),
];

const RENDERER: [(&str, Builtin); 8] = [
    ("arg", Builtin::Arg),
    ("erf", Builtin::Erf),
    ("erfc", Builtin::Erfc),
    ("fnoise3", Builtin::Fnoise3),
    ("noise3", Builtin::Noise3),
    ("noise3x", Builtin::Noise3x),
    ("noise3y", Builtin::Noise3y),
    ("noise3z", Builtin::Noise3z),
];

/// The library function `name` in `dialect`, if any (an exact, unqualified name).
pub fn lookup(name: &str, dialect: Dialect) -> Option<Builtin> {
    let find = |t: &[(&str, Builtin)]| t.iter().find(|(n, _)| *n == name).map(|&(_, b)| b);
    find(&COMMON).or_else(|| if dialect == Dialect::Renderer { find(&RENDERER) } else { None })
}

/// The names of the library of `dialect`.
pub fn names(dialect: Dialect) -> impl Iterator<Item = &'static str> {
    let extra: &[(&str, Builtin)] = if dialect == Dialect::Renderer { &RENDERER } else { &[] };
    COMMON.iter().chain(extra).map(|(n, _)| *n)
}

impl Builtin {
    /// Arguments it reads (`select`, `min`, `max`: at least this many; a
    /// native's count is in its `Program::natives` entry).
    pub fn nargs(self) -> u32 {
        use Builtin::*;
        match self {
            If | Noise3 | Noise3x | Noise3y | Noise3z | Fnoise3 => 3,
            Atan2 => 2,
            _ => 1,
        }
    }

    /// Constant functions (Radiance's `':'` library entries) may be folded at
    /// compile time; `arg` depends on the primitive. Natives are constant,
    /// as every `funset` of Radiance's generators.
    pub fn is_constant(self) -> bool {
        self != Builtin::Arg
    }

    /// The one-argument math functions.
    pub fn math1(self, x: f64) -> f64 {
        use Builtin::*;
        match self {
            Floor => x.floor(),
            Ceil => x.ceil(),
            Sqrt => x.sqrt(),
            Sin => x.sin(),
            Cos => x.cos(),
            Tan => x.tan(),
            Asin => x.asin(),
            Acos => x.acos(),
            Atan => x.atan(),
            Exp => x.exp(),
            Log => x.ln(),
            Log10 => x.log10(),
            Erf => c_erf(x),
            Erfc => c_erfc(x),
            Rand => rand(x),
            _ => f64::NAN,
        }
    }
}

/// calfunc.c's `rand`: a hash of x to [0, 1).
#[allow(clippy::approx_constant)] // Radiance's literals, not E and PI/4
pub fn rand(mut x: f64) -> f64 {
    x *= 1.0 / (1.0 + x * x) + 2.71828182845904;
    x += 0.785398163397447 - x.floor();
    x = 1e5 / x;
    x - x.floor()
}

extern "C" {
    // The C library's, which Radiance calls (std links libm).
    fn erf(x: f64) -> f64;
    fn erfc(x: f64) -> f64;
}

fn c_erf(x: f64) -> f64 {
    // SAFETY: a pure function of a double.
    unsafe { erf(x) }
}

fn c_erfc(x: f64) -> f64 {
    // SAFETY: a pure function of a double.
    unsafe { erfc(x) }
}
