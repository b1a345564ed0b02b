//! The native generators against Radiance's recorded output
//! (`tests/data/generators/`, made by `scripts/record_generators.sh`):
//! every command there is run natively and compared primitive by
//! primitive, words exactly and numbers to 1e-9 relative (to the largest
//! number of the primitive, so that rounding noise around zero, 1e-16 for
//! 0, passes), and the whole text byte for byte except for the runs
//! listed in [`NOT_EXACT`].
//!
//! genrev, gensurf and genworm run with a stand-in language ([`Fake`]): it
//! knows each definition text those commands hand over (the `-e` texts,
//! `Z`SYS`(t)=...;`) as a Rust closure computing the same expression, and
//! refuses any other text, so the test also checks what is handed over.

use super::{run, Builtin, CalSource, Env, Functions, Language};
use crate::scene::lexer::split_command;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

type F = fn(&[f64]) -> f64;

/// Runs that differ from Radiance in the last bits only: gensurf's smoothed
/// normal matrices have entries of rounding noise (2e-16 where Radiance
/// has -7e-17 or 0).
const NOT_EXACT: [&str; 2] = ["surf_sphere_smooth", "surf_valid_smooth"];

/// Definition texts of the recorded commands and what they compute.
fn definitions() -> HashMap<&'static str, F> {
    use std::f64::consts::PI;
    let defs: [(&str, F); 34] = [
        ("Z`SYS`(t)=t;", |a| a[0]),
        ("R`SYS`(t)=1+t;", |a| 1.0 + a[0]),
        ("Z`SYS`(t)=cos(PI*t);", |a| (PI * a[0]).cos()),
        ("R`SYS`(t)=sin(PI*t);", |a| (PI * a[0]).sin()),
        ("Z`SYS`(t)=if(t-.5,1,2*t);", |a| if a[0] - 0.5 > 0.0 { 1.0 } else { 2.0 * a[0] }),
        ("R`SYS`(t)=if(t-.5,1+2*(t-.5),1);", |a| if a[0] - 0.5 > 0.0 { 1.0 + 2.0 * (a[0] - 0.5) } else { 1.0 }),
        ("Z`SYS`(t)=if(t-.5,0,1-2*t);", |a| if a[0] - 0.5 > 0.0 { 0.0 } else { 1.0 - 2.0 * a[0] }),
        ("zz(t)=t*t", |a| a[0] * a[0]),
        ("rr(t)=.5+t", |a| 0.5 + a[0]),
        ("Z`SYS`(t)=zz(t);", |a| a[0] * a[0]),
        ("R`SYS`(t)=rr(t);", |a| 0.5 + a[0]),
        ("X`SYS`(t)=t;", |a| a[0]),
        ("Y`SYS`(t)=0;", |_| 0.0),
        ("Z`SYS`(t)=0;", |_| 0.0),
        ("R`SYS`(t)=.1;", |_| 0.1),
        ("X`SYS`(t)=cos(2*PI*t);", |a| (2.0 * PI * a[0]).cos()),
        ("Y`SYS`(t)=sin(2*PI*t);", |a| (2.0 * PI * a[0]).sin()),
        ("R`SYS`(t)=.05+.1*t;", |a| 0.05 + 0.1 * a[0]),
        ("Y`SYS`(t)=t*t;", |a| a[0] * a[0]),
        ("R`SYS`(t)=if(t-.5,.2,.1);", |a| if a[0] - 0.5 > 0.0 { 0.2 } else { 0.1 }),
        ("X`SYS(s,t)=s;", |a| a[0]),
        ("Y`SYS(s,t)=t;", |a| a[1]),
        ("Z`SYS(s,t)=0;", |_| 0.0),
        ("Z`SYS(s,t)=s*t;", |a| a[0] * a[1]),
        ("Z`SYS(s,t)=s*s+t*t;", |a| a[0] * a[0] + a[1] * a[1]),
        ("X`SYS(s,t)=sin(PI*s)*cos(2*PI*t);", |a| (PI * a[0]).sin() * (2.0 * PI * a[1]).cos()),
        ("Y`SYS(s,t)=sin(PI*s)*sin(2*PI*t);", |a| (PI * a[0]).sin() * (2.0 * PI * a[1]).sin()),
        ("Z`SYS(s,t)=cos(PI*s);", |a| (PI * a[0]).cos()),
        ("valid(s,t)=.7-s*t", |a| 0.7 - a[0] * a[1]),
        ("Z`SYS(s,t)=.5*s*s;", |a| 0.5 * a[0] * a[0]),
        ("valid(s,t)=.8-s*t", |a| 0.8 - a[0] * a[1]),
        ("X`SYS(s,t)=2*s;", |a| 2.0 * a[0]),
        ("R`SYS`(t)=1;", |_| 1.0),
        ("R`SYS`(t)=if(t-.5,.9,.1);", |a| if a[0] - 0.5 > 0.0 { 0.9 } else { 0.1 }),
    ];
    defs.into_iter().collect()
}

/// Stand-in for the function language: see the module comment.
struct Fake(HashMap<&'static str, F>);

/// A built-in function handed over by the generator: name, arguments, body.
type Given<'a> = (&'a str, usize, &'a dyn Fn(&[f64]) -> f64);

struct Compiled<'a> {
    fns: HashMap<String, (usize, F)>,
    builtins: Vec<Given<'a>>,
}

impl Language for Fake {
    fn compile<'a>(
        &self,
        sources: &[CalSource],
        constants: &[(&str, f64)],
        builtins: &[Builtin<'a>],
    ) -> Result<Box<dyn Functions + 'a>, String> {
        assert_eq!(constants, [("PI", std::f64::consts::PI)]);
        let mut fns = HashMap::new();
        for s in sources {
            let CalSource::Text(t) = s else { return Err(format!("no file expected: {s:?}")) };
            let f = *self.0.get(t.as_str()).ok_or_else(|| format!("the test language does not know '{t}'"))?;
            let (name, rest) = t.split_once('(').ok_or("not a function definition")?;
            let nargs = rest.split(')').next().unwrap_or("").split(',').count();
            fns.insert(name.to_string(), (nargs, f));
        }
        let builtins = builtins.iter().map(|b| (b.name, b.nargs, b.f)).collect();
        Ok(Box::new(Compiled { fns, builtins }))
    }
}

impl Functions for Compiled<'_> {
    fn call(&self, name: &str, args: &[f64]) -> Result<f64, String> {
        if let Some((n, f)) = self.fns.get(name) {
            assert_eq!(*n, args.len(), "{name}");
            return Ok(f(args));
        }
        let (_, n, f) = self.builtins.iter().find(|b| b.0 == name).ok_or_else(|| format!("undefined '{name}'"))?;
        assert_eq!(*n, args.len(), "{name}");
        Ok(f(args))
    }
    fn arity(&self, name: &str) -> Option<usize> {
        self.fns.get(name).map(|f| f.0).or_else(|| self.builtins.iter().find(|b| b.0 == name).map(|b| b.1))
    }
    fn eval(&self, expr: &str) -> Result<f64, String> {
        expr.parse().map_err(|_| format!("the test language cannot evaluate '{expr}'"))
    }
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/generators")
}

/// `id: command` lines of a commands.txt.
fn commands(dir: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    text.lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (id, cmd) = l.split_once(": ").unwrap();
            (id.to_string(), cmd.to_string())
        })
        .collect()
}

fn is_number(w: &str) -> Option<f64> {
    w.parse::<f64>().ok()
}

/// Compares two generator outputs primitive by primitive (blank-line
/// separated), words exactly and numbers to 1e-9 relative.
fn compare(ours: &str, theirs: &str) -> Result<(), String> {
    let (a, b): (Vec<&str>, Vec<&str>) = (ours.split("\n\n").collect(), theirs.split("\n\n").collect());
    if a.len() != b.len() {
        return Err(format!("{} primitives, Radiance has {}", a.len(), b.len()));
    }
    for (k, (pa, pb)) in a.iter().zip(&b).enumerate() {
        let (wa, wb): (Vec<&str>, Vec<&str>) = (pa.split_whitespace().collect(), pb.split_whitespace().collect());
        let scale = wb.iter().filter_map(|w| is_number(w)).fold(0.0, |m: f64, x| m.max(x.abs()));
        let same = wa.len() == wb.len()
            && wa.iter().zip(&wb).all(|(x, y)| match (is_number(x), is_number(y)) {
                (Some(u), Some(v)) => (u - v).abs() <= 1e-9 * scale,
                _ => x == y,
            });
        if !same {
            return Err(format!("primitive {k} differs:\n{pa}\n--- Radiance:\n{pb}"));
        }
    }
    Ok(())
}

#[test]
fn generators_match_recorded_radiance_output() {
    let dir = data_dir();
    let lang = Fake(definitions());
    let env = Env { dir: &dir, lang: Some(&lang) };
    let cmds = commands(&dir);
    assert!(cmds.len() >= 40, "the recorded set is there");
    let mut exact = 0;
    let mut failures = Vec::new();
    for (id, cmd) in &cmds {
        let words = split_command(cmd).unwrap();
        let ours = run(&words, &env).unwrap_or_else(|| panic!("{id}: not native")).unwrap_or_else(|e| panic!("{id}: {e}"));
        let theirs = std::fs::read_to_string(dir.join(format!("{id}.rad"))).unwrap();
        assert!(theirs.len() > 20, "{id}: recorded output is there");
        if ours == theirs {
            exact += 1;
        } else if let Err(e) = compare(&ours, &theirs) {
            failures.push(format!("{id}: {e}"));
        } else if !NOT_EXACT.contains(&id.as_str()) {
            failures.push(format!("{id}: within 1e-9 but not byte for byte"));
        }
    }
    assert!(failures.is_empty(), "{} of {} byte-exact; failures:\n{}", exact, cmds.len(), failures.join("\n\n"));
    assert_eq!(exact, cmds.len() - NOT_EXACT.len(), "byte-exact runs");
}

#[test]
fn comparison_can_fail() {
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 3\n", "\nm polygon a\n0\n0\n3\n1 2 3.0000000001\n").is_ok());
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 3\n", "\nm polygon a\n0\n0\n3\n1 2 3.00001\n").is_err());
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 1e-16\n", "\nm polygon a\n0\n0\n3\n1 2 0\n").is_ok());
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 1e-8\n", "\nm polygon a\n0\n0\n3\n1 2 0\n").is_err());
    assert!(compare("\nm polygon a\n", "\nm polygon b\n").is_err());
    assert!(compare("\nm polygon a\n", "\nm polygon a\n\nm polygon b\n").is_err());
}

#[test]
fn language_errors_and_options_reach_the_caller() {
    let dir = data_dir();
    let lang = Fake(definitions());
    let env = Env { dir: &dir, lang: Some(&lang) };
    let err = |cmd: &str| run(&split_command(cmd).unwrap(), &env).unwrap().unwrap_err();
    assert!(err("genrev m r t 1+t 0").contains("'0' is not a positive count"));
    assert!(err("genworm m w t 0 0 .1 -3").contains("not a positive count"));
    assert!(err("gensurf m s s t 0 0 3").contains("not a positive count"));
    assert!(err("genrev m r t 'q(t)' 8").contains("does not know 'R`SYS`(t)=q(t);'"));
    assert!(err("genrev m r t 1+t 8 -x").contains("unknown option '-x'"));
    assert!(err("genrev m r t 1+t 8 -e").contains("'-e' needs an argument"));
    assert!(err("gensurf m d s t zdata6.txt 3 3").contains("bad number of data points"));
    // `-f` hands over the file found (here by its ./ name) before the definitions.
    let e = err("genrev m r t 1+t 8 -f ./verts.txt -s");
    assert!(e.starts_with("no file expected: File("), "{e}");
    assert!(e.contains("verts.txt"), "{e}");
}
