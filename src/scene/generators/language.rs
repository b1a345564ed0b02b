//! The generators' [`Language`] over slowlight's function language
//! (`scene::cal`, [`Dialect::Generator`]): what genrev, gensurf and genworm
//! get from Radiance's calcomp.
//!
//! [`Cal`] compiles, in this order, the generator's constants (`varset`:
//! `PI`) and functions (`funset`: `hermite`, `bezier`, `bspline`, gensurf's
//! data lookup), then the sources as given (`-e` texts and `-f` files in
//! the global context, the generator's own `Z`SYS`(t)=...;` definitions).
//! The compiled functions are evaluated with one [`Evaluator`] at one
//! point, as calcomp's clock stays put while a generator runs; counts are
//! [`Program::value`]s.

use super::{Builtin, CalSource, Functions, Language};
use crate::scene::cal::{Compiler, Dialect, Evaluator, FnHandle, Program};
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::Arc;

/// The function language of Radiance's generators.
pub struct Cal;

impl Language for Cal {
    fn compile(
        &self,
        sources: &[CalSource],
        constants: &[(&str, f64)],
        builtins: &[Builtin],
    ) -> Result<Box<dyn Functions>, String> {
        let mut c = Compiler::new(Dialect::Generator);
        for &(name, value) in constants {
            c.constant(name, value);
        }
        for b in builtins {
            c.native(b.name, b.nargs as u32, b.f.clone());
        }
        for s in sources {
            match s {
                CalSource::Text(t) => c.source(t, "-e", "").map_err(|e| format!("in '{t}': {e}"))?,
                CalSource::File(p) => {
                    let shown = p.display().to_string();
                    let text = std::fs::read_to_string(p).map_err(|e| format!("{shown}: {e}"))?;
                    c.source(&text, &shown, "").map_err(|e| e.to_string())?;
                }
            }
        }
        c.optimize();
        let prog = Arc::new(c.finish());
        let ev = RefCell::new(Evaluator::new(prog.clone()));
        Ok(Box::new(Compiled { prog, ev, handles: RefCell::new(HashMap::new()) }))
    }
}

struct Compiled {
    prog: Arc<Program>,
    ev: RefCell<Evaluator>,
    /// Functions looked up so far (the generators call a few names often).
    handles: RefCell<HashMap<String, Option<FnHandle>>>,
}

impl Compiled {
    fn handle(&self, name: &str) -> Option<FnHandle> {
        if let Some(&h) = self.handles.borrow().get(name) {
            return h;
        }
        let h = self.prog.function(name, "");
        self.handles.borrow_mut().insert(name.to_string(), h);
        h
    }
}

impl Functions for Compiled {
    fn call(&self, name: &str, args: &[f64]) -> Result<f64, String> {
        let h = self.handle(name).ok_or_else(|| format!("undefined function `{name}`"))?;
        self.ev.borrow_mut().call(h, args).map_err(|e| e.to_string())
    }

    fn arity(&self, name: &str) -> Option<usize> {
        self.handle(name).and_then(|h| self.prog.nparams(h)).map(|n| n as usize)
    }

    fn eval(&self, expr: &str) -> Result<f64, String> {
        self.prog.value(expr, "count", "").map_err(|e| format!("in '{expr}': {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compiled(sources: &[&str]) -> Result<Box<dyn Functions>, String> {
        let s: Vec<CalSource> = sources.iter().map(|t| CalSource::Text(t.to_string())).collect();
        Cal.compile(&s, &super::super::CONSTANTS, &super::super::spline_builtins())
    }

    #[test]
    fn definitions_constants_and_natives() {
        let f = compiled(&["z1(t)=hermite(0,3,5,3,t);", "Z`SYS`(t)=z1(t)*PI;", "valid(s,t)=s-t;"]).unwrap();
        // hermite(p0,p1,r0,r1,t) at t = .5: (p0+p1)/2 + (r0-r1)/8.
        assert!((f.call("Z`SYS`", &[0.5]).unwrap() - (1.5 + 0.25) * std::f64::consts::PI).abs() < 1e-14);
        assert_eq!(f.call("bezier", &[2.0, 5.0, 7.0, 9.0, 1.0]).unwrap(), 9.0);
        assert_eq!(f.arity("valid"), Some(2));
        assert_eq!(f.arity("hermite"), Some(5));
        assert_eq!(f.arity("sin"), None);
        assert_eq!(f.arity("nothing"), None);
        assert_eq!(f.eval("2*PI/PI+.4").unwrap(), 2.4);
        assert_eq!(f.eval("z1(1)").unwrap(), 3.0);
    }

    #[test]
    fn a_definition_hides_a_native() {
        // noise2.cal of the cabin defines its own hermite.
        let f = compiled(&["hermite(a,b,c,d,t)=a+b+c+d+t;"]).unwrap();
        assert_eq!(f.call("hermite", &[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap(), 15.0);
    }

    #[test]
    fn errors_say_where() {
        let e = compiled(&["Z`SYS`(t)=q(t;"]).err().unwrap();
        assert_eq!(e, "in 'Z`SYS`(t)=q(t;': -e:1:14: ')' expected");
        let f = compiled(&["Z`SYS`(t)=q(t);"]).unwrap();
        assert_eq!(f.call("Z`SYS`", &[0.5]).unwrap_err(), "-e:1:11: undefined function `q`");
        assert_eq!(f.call("R`SYS`", &[0.5]).unwrap_err(), "undefined function `R`SYS``");
        assert!(f.eval("1+").unwrap_err().starts_with("in '1+': count:1:3:"));
        assert_eq!(f.eval("undefd").unwrap_err(), "in 'undefd': count:1:1: undefined variable `undefd`");
        // No channels in the generators' language.
        assert!(compiled(&["x(t)=$1;"]).err().unwrap().contains("unexpected character"));
        assert!(compiled(&["$1=2;"]).err().unwrap().contains("illegal variable name"));
    }
}
