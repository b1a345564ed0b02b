//! Radiance's generator programs, run natively for `!` commands: one file
//! per program, each text for text like the C program (same primitives,
//! names and `%g` numbers), so that a scene reads the same as under
//! Radiance.
//!
//! [`run`] takes a command's words (`words[0]` is the program) and an
//! [`Env`]: the directory the command runs in (vertex and data files are
//! relative to it, `-f` files are looked up along `RAYPATH` as Radiance's
//! `getpath` does) and the function language, if the reader has one.
//!
//! `genrev`, `gensurf` and `genworm` evaluate function-language expressions.
//! They are written against the seam below ([`Language`] compiles the `-e`
//! and `-f` texts and the generator's own definitions into [`Functions`]);
//! [`language::Cal`] is that seam over slowlight's function language
//! (`scene::cal`). Without a language they fail with "needs the function
//! language".

pub mod genblinds;
pub mod genbox;
pub mod genprism;
pub mod genrev;
pub mod gensurf;
pub mod genworm;
pub mod language;

use super::cal::NativeFn;
use super::cformat::fmt_g;
use super::sky;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a generator runs.
#[derive(Clone, Copy)]
pub struct Env<'a> {
    /// Directory of the file holding the command (empty: the current one).
    pub dir: &'a Path,
    /// The function language, for genrev, gensurf and genworm.
    pub lang: Option<&'a dyn Language>,
}

/// Whether `program` runs natively (as a generator or as `xform`).
pub fn is_native(program: &str) -> bool {
    program == "xform" || generator(program).is_some()
}

type Program = fn(&[String], &Env) -> Result<String, String>;

fn generator(program: &str) -> Option<Program> {
    Some(match program {
        "genbox" => |w, _| genbox::genbox(w),
        "genprism" => genprism::genprism,
        "genblinds" => |w, _| genblinds::genblinds(w),
        "genrev" => genrev::genrev,
        "gensurf" => gensurf::gensurf,
        "genworm" => genworm::genworm,
        "gensky" => |w, _| sky::gensky(&w[1..]),
        "gendaylit" => |w, _| sky::gendaylit(&w[1..]),
        _ => return None,
    })
}

/// Runs the generator `words[0]` and returns its standard output, or `None`
/// when that program is not a native generator.
pub fn run(words: &[String], env: &Env) -> Option<Result<String, String>> {
    let program = generator(words.first()?)?;
    Some(program(words, env))
}

/// The comment line Radiance's generators start with (`printargs`): `# `
/// and the words, quoted as `fputword` quotes them.
pub fn header(words: &[String]) -> String {
    let mut s = String::from("#");
    for w in words {
        s.push(' ');
        let inner = |q: char| w.char_indices().any(|(i, c)| c == q && i > 0 && i + 1 < w.len());
        let quote = if inner('"') {
            Some('\'')
        } else if inner('\'') || w.is_empty() || w.chars().any(char::is_whitespace) {
            Some('"')
        } else {
            None
        };
        match quote {
            Some(q) => {
                s.push(q);
                s.push_str(w);
                s.push(q);
            }
            None => s.push_str(w),
        }
    }
    s.push('\n');
    s
}

/// C's `%18.12g`, the generators' number format.
pub fn g18(x: f64) -> String {
    format!("{:>18}", fmt_g(x, 12))
}

/// A number argument: finite, or an error with the program's usage.
pub fn number(s: &str, usage: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("'{s}' is not a number; {usage}"))
}

/// A text of the function language, in the order Radiance compiles them.
#[derive(Clone, Debug, PartialEq)]
pub enum CalSource {
    /// `-e expr` or a definition the generator makes (`Z`SYS`(t)=...;`).
    Text(String),
    /// `-f file`, already found along `RAYPATH`.
    File(PathBuf),
}

/// A function the generator defines in C (`funset`): the language calls it
/// with its arguments.
#[derive(Clone)]
pub struct Builtin {
    pub name: &'static str,
    pub nargs: usize,
    pub f: NativeFn,
}

/// Compiled definitions, as calcomp's `funvalue`, `fundefined` and `eval`.
pub trait Functions {
    /// Value of function `name` at `args` (a variable when `args` is empty).
    fn call(&self, name: &str, args: &[f64]) -> Result<f64, String>;
    /// Number of arguments of the function `name`, if it is defined
    /// (`fundefined`: gensurf checks for `valid(s,t)`).
    fn arity(&self, name: &str) -> Option<usize>;
    /// Value of an expression (`eval`: the segment counts).
    fn eval(&self, expr: &str) -> Result<f64, String>;
}

/// The function language: compiles sources in order, with the generator's
/// constants and built-in functions defined first.
pub trait Language {
    fn compile(
        &self,
        sources: &[CalSource],
        constants: &[(&str, f64)],
        builtins: &[Builtin],
    ) -> Result<Box<dyn Functions>, String>;
}

/// The curve functions genrev, gensurf and genworm give the language, with
/// `PI`: `hermite`, `bezier` and `bspline` of four control values and t.
pub fn spline_builtins() -> [Builtin; 3] {
    [
        Builtin { name: "hermite", nargs: 5, f: Arc::new(hermite) },
        Builtin { name: "bezier", nargs: 5, f: Arc::new(bezier) },
        Builtin { name: "bspline", nargs: 5, f: Arc::new(bspline) },
    ]
}

/// `PI` as the generators define it.
pub const CONSTANTS: [(&str, f64); 1] = [("PI", std::f64::consts::PI)];

fn hermite(a: &[f64]) -> f64 {
    let t = a[4];
    a[0] * ((2.0 * t - 3.0) * t * t + 1.0)
        + a[1] * (-2.0 * t + 3.0) * t * t
        + a[2] * ((t - 2.0) * t + 1.0) * t
        + a[3] * (t - 1.0) * t * t
}

fn bezier(a: &[f64]) -> f64 {
    let t = a[4];
    a[0] * (1. + t * (-3. + t * (3. - t)))
        + a[1] * 3. * t * (1. + t * (-2. + t))
        + a[2] * 3. * t * t * (1. - t)
        + a[3] * t * t * t
}

fn bspline(a: &[f64]) -> f64 {
    let t = a[4];
    a[0] * (1. / 6. + t * (-1. / 2. + t * (1. / 2. - 1. / 6. * t)))
        + a[1] * (2. / 3. + t * t * (-1. + 1. / 2. * t))
        + a[2] * (1. / 6. + t * (1. / 2. + t * (1. / 2. - 1. / 2. * t)))
        + a[3] * (1. / 6. * t * t * t)
}

/// Options shared by genrev, gensurf and genworm: `-e expr` and `-f file`
/// become sources in order; `flag` handles the program's own options and
/// returns false for an unknown one.
pub fn cal_options(
    opts: &[String],
    env: &Env,
    usage: &str,
    flag: &mut dyn FnMut(&str) -> bool,
) -> Result<Vec<CalSource>, String> {
    let mut sources = Vec::new();
    let mut i = 0;
    while i < opts.len() {
        let o = opts[i].as_str();
        match o {
            "-e" | "-f" => {
                let v = opts.get(i + 1).ok_or_else(|| format!("'{o}' needs an argument; {usage}"))?;
                sources.push(if o == "-e" {
                    CalSource::Text(v.clone())
                } else {
                    CalSource::File(find_on_raypath(v, env.dir).ok_or_else(|| format!("cannot find file '{v}'"))?)
                });
                i += 1;
            }
            _ if flag(o) => {}
            _ => return Err(format!("unknown option '{o}'; {usage}")),
        }
        i += 1;
    }
    Ok(sources)
}

/// Compiles `sources` with `env`'s language, or explains that there is none.
pub fn compile(env: &Env, sources: &[CalSource], builtins: &[Builtin]) -> Result<Box<dyn Functions>, String> {
    let lang = env.lang.ok_or(
        "needs the function language (Radiance's .cal expressions), which this build does not have yet",
    )?;
    lang.compile(sources, &CONSTANTS, builtins)
}

/// A segment count, as `eval(arg) + .5` truncated; zero or less is an error.
pub fn count(f: &dyn Functions, expr: &str, usage: &str) -> Result<usize, String> {
    let n = f.eval(expr)? + 0.5;
    if (1.0..1e9).contains(&n) {
        Ok(n as usize)
    } else {
        Err(format!("'{expr}' is not a positive count; {usage}"))
    }
}

/// Radiance's `getpath(name, RAYPATH)`: absolute names and names starting
/// with `./` or `../` as they are (relative to `dir`), others along
/// `RAYPATH` (default `.:/usr/local/lib/ray`), `.` being `dir`.
pub fn find_on_raypath(name: &str, dir: &Path) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() || name.starts_with("./") || name.starts_with("../") {
        let full = dir.join(p);
        return full.is_file().then_some(full);
    }
    let raypath = std::env::var("RAYPATH").unwrap_or_else(|_| ".:/usr/local/lib/ray".into());
    raypath.split(':').find_map(|d| {
        let base = if d.is_empty() || d == "." { dir.to_path_buf() } else { dir.join(d) };
        let full = base.join(p);
        full.is_file().then_some(full)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sv(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn header_quotes_like_fputword() {
        let w = vec!["genrev".into(), "m".into(), "a b".into(), "f(\"x\")".into(), "it's".into(), String::new()];
        assert_eq!(header(&w), "# genrev m \"a b\" 'f(\"x\")' \"it's\" \"\"\n");
        assert_eq!(header(&sv("genbox m b 1 2 3")), "# genbox m b 1 2 3\n");
    }

    #[test]
    fn splines_match_their_definitions() {
        // Endpoint and tangent properties: hermite(p0,p1,r0,r1,t) is p0 at 0 and p1 at 1;
        // bezier passes through its end control points; a constant bspline is constant.
        assert_eq!(hermite(&[2.0, 5.0, 7.0, 9.0, 0.0]), 2.0);
        assert_eq!(hermite(&[2.0, 5.0, 7.0, 9.0, 1.0]), 5.0);
        assert_eq!(bezier(&[2.0, 5.0, 7.0, 9.0, 1.0]), 9.0);
        assert!((bezier(&[0.0, 1.0, 2.0, 3.0, 0.5]) - 1.5).abs() < 1e-15);
        assert!((bspline(&[4.0, 4.0, 4.0, 4.0, 0.3]) - 4.0).abs() < 1e-14);
    }

    #[test]
    fn without_language_the_expression_generators_say_so() {
        let env = Env { dir: Path::new(""), lang: None };
        for cmd in ["genrev m r t 1+t 8", "genworm m w t 0 0 .1 4", "gensurf m s s t 0 2 2"] {
            let e = run(&sv(cmd), &env).unwrap().unwrap_err();
            assert!(e.contains("needs the function language"), "{cmd}: {e}");
        }
        assert!(run(&sv("cat x"), &env).is_none());
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/generators");
        assert_eq!(find_on_raypath("./verts.txt", &data), Some(data.join("./verts.txt")));
        assert_eq!(find_on_raypath("./nothing.cal", &data), None);
        let abs = data.join("xyz.txt");
        assert_eq!(find_on_raypath(abs.to_str().unwrap(), Path::new("elsewhere")), Some(abs.clone()));
        assert!(is_native("xform") && is_native("genprism") && !is_native("cnt"));
    }
}

#[cfg(test)]
mod recorded;
