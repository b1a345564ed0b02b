//! Unit tests of the reader and evaluator (expected values from Radiance's
//! documented semantics and rcalc runs noted beside them).

use super::*;
use std::sync::Arc;
use super::program::{Def, Node, Op};

fn rc(text: &str) -> Vec<f64> {
    let mut c = Compiler::new(Dialect::Rcalc);
    c.source(text, "<-e>", "").unwrap();
    let mut ev = Evaluator::new(Arc::new(c.finish()));
    ev.new_point();
    let mut out = Vec::new();
    ev.outputs(&mut out).unwrap();
    out.into_iter().map(|o| o.1).collect()
}

#[test]
fn precedence_as_rcalc() {
    // rcalc 6.0a: -2^2 = 4, 2^-2 = .25, 2^3^2 = 512, 2^3^2*2 = 1024, -x^2 = 9 (x = 3)
    assert_eq!(rc("$1=-2^2;$2=2^-2;$3=2^3^2;$4=2 ^ 3 ^ 2 * 2;$5=-x^2;x=3;$6=2*-3;$7=2^+3"), [4.0, 0.25, 512.0, 1024.0, 9.0, -6.0, 8.0]);
}

fn renderer(text: &str) -> (Arc<Program>, Evaluator) {
    let mut c = Compiler::new(Dialect::Renderer);
    c.source(text, "t.cal", "").unwrap();
    let p = Arc::new(c.finish());
    let ev = Evaluator::new(p.clone());
    (p, ev)
}

fn rc_err(text: &str) -> String {
    let mut c = Compiler::new(Dialect::Rcalc);
    match c.source(text, "e.cal", "") {
        Err(e) => e.to_string(),
        Ok(()) => {
            let mut ev = Evaluator::new(Arc::new(c.finish()));
            ev.set_inputs(&[1.0]);
            ev.outputs(&mut Vec::new()).unwrap_err().to_string()
        }
    }
}

#[test]
fn numbers_comments_names() {
    // rcalc: 1e3, .5, 5., 1.5e+2, 1.e2; nested comments are white space
    assert_eq!(rc("$1=1e3;$2=.5;$3=5.;$4=1.5e+2;$5=1.e2;$6=1 { a { nested } comment } + 2"), [1000.0, 0.5, 5.0, 150.0, 100.0, 3.0]);
    assert_eq!(rc("a.b`c = 3; $1 = a.b`c;; $2=x_1; x_1=4"), [3.0, 4.0]);
}

#[test]
fn syntax_errors_name_place_and_expectation() {
    assert_eq!(rc_err("$1=--2"), "e.cal:1:5: unexpected character, expression expected");
    assert_eq!(rc_err("$1=1e"), "e.cal:1:4: missing exponent");
    assert_eq!(rc_err("$1=."), "e.cal:1:4: badly formed number");
    assert_eq!(rc_err("$1=3 $2=4"), "e.cal:1:6: ';' expected");
    assert_eq!(rc_err("x=3;\n  f(a = 2"), "e.cal:2:7: ')' expected");
    assert_eq!(rc_err("x = 1 { open"), "e.cal:1:7: '}' expected to close this comment");
    assert_eq!(rc_err("$1=$1/(1-1)"), "e.cal:1:6: divide by zero constant");
    assert!(rc_err("$1=1/0").contains("bad constant expression: ") , "{}", rc_err("$1=1/0"));
    assert!(rc_err("$1=select(5,1,2)").contains("bad constant expression"));
    assert_eq!(rc_err("f(a`b) = 1"), "e.cal:1:3: illegal parameter name");
    let deep = format!("$1={}1{}", "(".repeat(300), ")".repeat(300));
    assert!(rc_err(&deep).contains("nested too deeply"));
}

#[test]
fn evaluation_errors_name_the_use() {
    assert_eq!(rc_err("$1 = 2 +\n und"), "e.cal:2:2: undefined variable `und`");
    assert_eq!(rc_err("$1 = undf(1)"), "e.cal:1:6: undefined function `undf`");
    assert_eq!(rc_err("f(a,b)=b; $1=f(2)"), "e.cal:1:8: f: too few arguments");
    let e = rc_err("f(x)=f(x)+1; $1=f(1)");
    assert!(e.contains("recursion too deep"), "{e}");
    // exponential recursion ends too (each call stops once an error is set)
    assert!(rc_err("f(x)=f(x)+f(x); $1=f(1)").contains("recursion too deep"));
}

#[test]
fn recursion_error_fits_a_small_thread_stack() {
    let h = std::thread::Builder::new().stack_size(2 << 20).spawn(|| rc_err("f(x)=if(x,f(x-1)*1+0,0)*(1+1); $1=f(1e9)"));
    assert!(h.unwrap().join().unwrap().contains("recursion too deep"));
}

#[test]
fn radiance_semantics_of_variables_and_arguments() {
    // rcalc 6.0a: a self-referring variable reads its stale value (0)
    assert_eq!(rc("$1=x;x=y;y=x"), [0.0]);
    // lazy arguments: the unused branch is never evaluated (no error)
    assert_eq!(rc("$1=if(1, 2, undefined_thing); $2=select(1, 7, 1/und2)"), [2.0, 7.0]);
    // functions passed by name, through two calls, and library functions
    assert_eq!(rc("g(f,x)=f(x);k(f,x)=g(f,x);h(x)=x*2;$1=k(h,3);$2=g(sqrt,16)"), [6.0, 4.0]);
    // extra arguments are ignored; select(0,…) is the count; rounding down
    assert_eq!(rc("f(a)=a;$1=f(2,3);$2=select(0,5,6,7);$3=select(2.4,5,6,7)"), [2.0, 3.0, 6.0]);
    // a later definition replaces an earlier one everywhere (hard links)
    assert_eq!(rc("a=1;b=a*2;a=5;$1=b"), [10.0]);
}

#[test]
fn constants_fold_and_warn_when_redefined() {
    // rcalc 6.0a: "a: constant redefined", the folded use keeps 2
    let mut c = Compiler::new(Dialect::Rcalc);
    c.source("a:2;$1=$1*a;a:3;$2=$1*a", "k", "").unwrap();
    let p = c.finish();
    assert_eq!(p.warnings(), ["k:1:13: a: constant redefined"]);
    let mut ev = Evaluator::new(Arc::new(p));
    ev.set_inputs(&[3.0]);
    let mut out = Vec::new();
    ev.outputs(&mut out).unwrap();
    assert_eq!(out, [(1, 6.0), (2, 9.0)]);
    // a ray channel in a constant is an error in the renderer
    let mut c = Compiler::new(Dialect::Renderer);
    let e = c.source("k : Px; y = k;", "r.cal", "").unwrap_err().to_string();
    assert!(e.starts_with("r.cal:1:13: bad constant expression") && e.contains("ray parameter"), "{e}");
}

#[test]
fn variables_follow_the_ray_and_are_cached_per_point() {
    let (p, mut ev) = renderer("r = rand(Px) + Py; s = r*0 + A2; u = U; v = V;");
    let (r, s) = (p.variable("r", "").unwrap(), p.variable("s", "").unwrap());
    let args = [4.0, 5.0];
    ev.set_ray(&RayState { p: [0.25, 1.0, 0.0], n: [0.0, 0.0, 1.0], args: &args, ..RayState::default() });
    assert_eq!(ev.var(r).unwrap(), builtins::rand(0.25) + 1.0);
    assert_eq!(ev.var(s).unwrap(), 5.0);
    ev.set_ray(&RayState { p: [0.5, 2.0, 0.0], n: [0.0, 0.0, 1.0], args: &args, ..RayState::default() });
    assert_eq!(ev.var(r).unwrap(), builtins::rand(0.5) + 2.0);
    // rayinit.cal's U, V on a plane with normal +z: U = Px, V = Py
    let (u, v) = (p.variable("u", "").unwrap(), p.variable("v", "").unwrap());
    assert_eq!((ev.var(u).unwrap(), ev.var(v).unwrap()), (0.5, 2.0));
    // arg(n) past the arguments
    let (p, mut ev) = renderer("z = A3;");
    ev.set_ray(&RayState { args: &args, ..RayState::default() });
    let e = ev.var(p.variable("z", "").unwrap()).unwrap_err();
    assert!(e.message.contains("missing real argument 3"), "{e}");
}

/// The channels an expression can read: through variables, user and
/// rayinit functions, and a function passed by name; `$N` bit N - 1.
#[test]
fn channels_read_follow_definitions() {
    let mut c = Compiler::new(Dialect::Renderer);
    c.source("f(x) = x*Dy; g(h) = h(2); k : 3;", "t.cal", "").unwrap();
    let e = [
        c.expression("f(Px) + noise3(Pz, k, 0)", "a", "").unwrap(),
        c.expression("g(N)", "b", "").unwrap(), // rayinit's N(i) = select(i, Nx, Ny, Nz)
        c.expression("k + arg(0)", "c", "").unwrap(),
        c.expression("Rdot + Lu", "d", "").unwrap(),
    ];
    let p = c.finish();
    assert_eq!(p.channels_read(&e[..1]), 1 << 1 | 1 << 6 | 1 << 8);
    assert_eq!(p.channels_read(&e[1..2]), chans::N);
    assert_eq!(p.channels_read(&e[2..3]), 0);
    assert_eq!(p.channels_read(&e[3..]), chans::RDOT | 1 << 25);
    assert_eq!(p.channels_read(&e), 1 << 1 | chans::N | 1 << 6 | 1 << 8 | chans::RDOT | 1 << 25);
    // The channels read are set, the others are left as they were.
    let p = Arc::new(p);
    let mut ev = Evaluator::new(p.clone());
    ev.set_ray(&RayState { d: [0.0, 2.0, 0.0], p: [3.0, 0.0, 0.0], ..RayState::default() });
    let full = ev.expr(e[0]).unwrap();
    ev.set_ray_reading(&RayState { d: [0.0, 5.0, 0.0], p: [7.0, 0.0, 0.0], ..RayState::default() }, chans::P);
    assert_eq!(ev.expr(e[0]).unwrap(), full - 6.0 + 14.0);
}

#[test]
fn rayinit_functions() {
    let (p, mut ev) = renderer("");
    let f = |n: &str| p.function(n, "").unwrap();
    ev.new_point();
    assert_eq!(ev.call(f("abs"), &[-3.0]).unwrap(), 3.0);
    assert_eq!(ev.call(f("sgn"), &[-0.5]).unwrap(), -1.0);
    assert_eq!(ev.call(f("bound"), &[0.0, 2.0, 1.0]).unwrap(), 1.0);
    assert_eq!(ev.call2(f("mod"), 7.5, 2.0).unwrap(), 1.5);
    assert_eq!(ev.call(f("linterp"), &[0.25, 2.0, 6.0]).unwrap(), 3.0);
    assert_eq!(ev.call(f("erf"), &[0.0]).unwrap(), 0.0);
    let pi = ev.var(p.variable("PI", "").unwrap()).unwrap();
    assert_eq!(pi, std::f64::consts::PI);
    assert_eq!(ev.var(p.variable("DEGREE", "").unwrap()).unwrap(), std::f64::consts::PI / 180.0);
    // dot and cross take functions: D, N are rayinit's select functions
    let (p, mut ev) = renderer("c = cross(3, D, N); d = dot(D, N);");
    ev.set_ray(&RayState { d: [1.0, 0.0, 0.0], n: [0.0, 1.0, 0.0], ..RayState::default() });
    assert_eq!(ev.var(p.variable("c", "").unwrap()).unwrap(), 1.0);
    assert_eq!(ev.var(p.variable("d", "").unwrap()).unwrap(), 0.0);
}

#[test]
fn contexts_as_radiance() {
    let mut c = Compiler::new(Dialect::Renderer);
    c.source("k = 2; f(x) = x*k;", "wood.cal", &context_for_file("wood.cal")).unwrap();
    c.source("k = 5;", "-e", "").unwrap();
    let p = c.finish();
    assert_eq!(context_for_file("lib/wood.cal"), "`lib_wood");
    let mut ev = Evaluator::new(Arc::new(p));
    ev.new_point();
    let prog = ev.program().clone();
    assert_eq!(ev.call(prog.function("f", "`wood").unwrap(), &[3.0]).unwrap(), 6.0);
    assert_eq!(ev.var(prog.variable("k", "").unwrap()).unwrap(), 5.0);
    assert_eq!(ev.var(prog.variable("k`wood", "").unwrap()).unwrap(), 2.0);
    // rayinit's PI is found from the file's context
    assert!(prog.variable("PI", "`wood").is_some());
}

#[test]
fn noise3_quirk_at_a_new_point() {
    // noise3.c: noise3x at a point not seen before returns noise3 there
    let (p, mut ev) = renderer("a = noise3x(Px,.4,.5); b = noise3(Px,.4,.5) + noise3x(Px,.4,.5);");
    ev.set_ray(&RayState { p: [0.3, 0.0, 0.0], ..RayState::default() });
    let a = ev.var(p.variable("a", "").unwrap()).unwrap();
    assert_eq!(a, perlin_noise(0.3, 0.4, 0.5));
    let mut ev = Evaluator::new(p.clone());
    ev.set_ray(&RayState { p: [0.3, 0.0, 0.0], ..RayState::default() });
    let b = ev.var(p.variable("b", "").unwrap()).unwrap();
    let d = (perlin_noise(0.3, 0.4, 0.5) - perlin_noise(0.3 - 0.0005, 0.4, 0.5)) / 0.0005;
    assert_eq!(b, perlin_noise(0.3, 0.4, 0.5) + d);
}

#[test]
fn noise_matches_rtrace() {
    let text = include_str!("../../../tests/data/cal/noise3_rtrace.txt");
    let fs = ["noise3(X,Y,Z)", "noise3x(X,Y,Z)", "noise3y(X,Y,Z)", "noise3z(X,Y,Z)", "fnoise3(X,Y,Z)", "noise3x(X,Y,Z) + 0*noise3(X,Y,Z)"];
    let mut c = Compiler::new(Dialect::Renderer);
    // `zero` rather than 0: calexpr drops `0*E` when reading; the recorded
    // runs evaluated noise3 at the point first.
    c.source("X = Px*1.37; Y = Py*0.91 + 0.2; Z = 0.37*Px - 1.1; zero = 0;", "nz.cal", "").unwrap();
    let hs: Vec<_> = fs.iter().map(|f| c.expression(&format!("2 + zero*noise3(X,Y,Z) + {f}"), "e", "").unwrap()).collect();
    let p = Arc::new(c.finish());
    let mut n = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let v: Vec<f64> = line.split_whitespace().map(|w| w.parse().unwrap()).collect();
        for (k, &h) in hs.iter().enumerate() {
            // a fresh evaluator per value, as each rtrace run was a new process
            let mut ev = Evaluator::new(p.clone());
            ev.set_ray(&RayState { p: [v[0], v[1], 0.0], ..RayState::default() });
            let got = ev.expr(h).unwrap();
            let want = v[2 + k];
            // rtrace prints 7 digits of a float colour
            assert!((got - want).abs() <= 2e-6 * want.abs().max(1.0), "{} at {:?}: {got} vs rtrace {want}", fs[k], &v[..2]);
            n += 1;
        }
    }
    assert_eq!(n, 240);
}

/// Parses `V` lines: rcalc's values ("nan" for NaN).
fn values(l: &str) -> Vec<f64> {
    l.split_whitespace().map(|w| if w == "nan" { f64::NAN } else { w.parse().unwrap() }).collect()
}

fn same(g: f64, w: f64) -> bool {
    (g.is_nan() && w.is_nan()) || g == w || (g - w).abs() <= 1e-12 * g.abs().max(w.abs())
}

fn inputs(l: &str) -> Vec<Vec<f64>> {
    l.split(" | ").map(values).collect()
}

#[test]
fn generated_expressions_match_rcalc() {
    let text = include_str!("../../../tests/data/cal/rcalc_exprs.txt");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let defs = lines.next().unwrap().strip_prefix("D ").unwrap();
    let recs = inputs(lines.next().unwrap().strip_prefix("I ").unwrap());
    let (mut checked, mut refused) = (0, 0);
    while let Some(l) = lines.next() {
        if let Some(x) = l.strip_prefix("X ") {
            let (e, _) = x.rsplit_once(" : ").unwrap();
            let mut c = Compiler::new(Dialect::Rcalc);
            c.source(defs, "D", "").unwrap();
            assert!(c.source(&format!("$1={e}"), "X", "").is_err(), "rcalc refuses {e}");
            refused += 1;
            continue;
        }
        let e = l.strip_prefix("E ").unwrap();
        let want = values(lines.next().unwrap().strip_prefix("V ").unwrap());
        let mut c = Compiler::new(Dialect::Rcalc);
        c.source(defs, "D", "").unwrap();
        c.source(&format!("$1={e}"), "E", "").unwrap_or_else(|err| panic!("{e}: {err}"));
        let mut ev = Evaluator::new(Arc::new(c.finish()));
        let mut out = Vec::new();
        for (rec, &w) in recs.iter().zip(&want) {
            ev.set_inputs(rec);
            ev.outputs(&mut out).unwrap();
            assert!(same(out[0].1, w), "{e} at {rec:?}: {} vs rcalc {w}", out[0].1);
            checked += 1;
        }
    }
    assert_eq!((checked, refused), (600 * 6, 2));
}

/// Library calls where rcalc 6.0a differs at some input and the cause is
/// not found: at out-of-range `select` indices inside recursive constant
/// functions (klems, Ashikhmin) rcalc neither warns nor gives 0, as it does
/// elsewhere (see docs/function-language.md). Each is checked to still differ.
const KNOWN_LIB: &[&str] = &[
    "Ashikhmin.cal lobe2($1,$2,$3,$1,$2,$3)",
    "Ashikhmin.cal lobe1($1,$2,$3,$1,$2,$3,$1,$2)",
    "klems_ang.cal nphis_above($1)",
    "klems_full.cal kaccum($1)",
    "klems_full.cal kfindrow($1,$2)",
    "klems_half.cal khaccum($1)",
    "klems_half.cal khfindrow($1,$2)",
    "klems_quarter.cal kqaccum($1)",
    "klems_quarter.cal kqfindrow($1,$2)",
    "spharm.cal SphericalHarmonicB($1,$2,$3)",
];

#[test]
fn library_files_match_rcalc() {
    let text = include_str!("../../../tests/data/cal/rcalc_lib.txt");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/cal/lib");
    let mut lines = text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("S "));
    let recs = inputs(lines.next().unwrap().strip_prefix("I ").unwrap());
    let mut ev: Option<Evaluator> = None;
    let mut checked = 0;
    let mut differ = Vec::new();
    let mut file = String::new();
    while let Some(l) = lines.next() {
        if let Some(f) = l.strip_prefix("F ") {
            file = f.to_string();
            continue;
        }
        let call = l.strip_prefix("E ").unwrap();
        let want = values(lines.next().unwrap().strip_prefix("V ").unwrap());
        let mut c = Compiler::new(Dialect::Rcalc).with_raypath(dir);
        c.file(&file, None, "").unwrap();
        c.source(&format!("$1={call}"), "E", "").unwrap();
        let e = ev.insert(Evaluator::new(Arc::new(c.finish())));
        let mut out = Vec::new();
        let known = KNOWN_LIB.contains(&format!("{file} {call}").as_str());
        let mut differs = false;
        for (rec, &w) in recs.iter().zip(&want) {
            e.set_inputs(rec);
            e.outputs(&mut out).unwrap_or_else(|err| panic!("{file} {call}: {err}"));
            differs |= !same(out[0].1, w);
            if !known {
                assert!(same(out[0].1, w), "{file}: {call} at {rec:?}: {} vs rcalc {w}", out[0].1);
                checked += 1;
            }
        }
        if known {
            differ.push(format!("{file} {call}"));
            assert!(differs, "{file} {call} now matches rcalc: remove it from KNOWN_LIB");
        }
    }
    assert_eq!(differ.len(), KNOWN_LIB.len());
    assert_eq!(checked, (492 - KNOWN_LIB.len()) * 6);
}

mod props {
    //! Property tests: no panic on any input, and precedence against an
    //! independent shunting-yard evaluator on a small subset.
    use super::*;
    use proptest::prelude::*;

    #[derive(Clone, Debug)]
    enum Tok {
        Num(f64),
        In(usize),
        Op(char),
        Neg,
        Open,
        Close,
    }

    /// Radiance's precedences: unary minus on a primary above `^` (right),
    /// above `* /`, above `+ -` (left).
    /// Also says whether a division by zero or NaN happened (calcomp's
    /// errno, which makes `^` give 0: not modelled here).
    fn reference(toks: &[Tok], inputs: &[f64]) -> (f64, bool) {
        let mut errno = false;
        let prec = |c: char| match c {
            'n' => 4,
            '^' => 3,
            '*' | '/' => 2,
            _ => 1,
        };
        // Values with whether they are constant: calexpr.c folds E*0, 0*E
        // and 0/E to the zero when E is not constant.
        let mut out: Vec<(f64, bool)> = Vec::new();
        let mut ops: Vec<char> = Vec::new();
        let mut apply = |out: &mut Vec<(f64, bool)>, op: char| {
            if op == 'n' {
                let (a, k) = out.pop().unwrap();
                out.push((-a, k));
                return;
            }
            let (b, kb) = out.pop().unwrap();
            let (a, ka) = out.pop().unwrap();
            let zero = |x: f64, k: bool| k && x == 0.0;
            if (op == '*' && ((zero(b, kb) && !ka) || (zero(a, ka) && !kb))) || (op == '/' && zero(a, ka) && !kb) {
                out.push((0.0, true));
                return;
            }
            out.push((match op {
                '+' => a + b,
                '-' => a - b,
                '*' => a * b,
                '/' => {
                    errno |= b == 0.0 || b.is_nan();
                    if b == 0.0 { 0.0 } else { a / b }
                }
                _ => a.powf(b),
            }, ka && kb));
        };
        for t in toks {
            match t {
                Tok::Num(x) => out.push((*x, true)),
                Tok::In(i) => out.push((inputs[*i], false)),
                Tok::Neg => ops.push('n'),
                Tok::Open => ops.push('('),
                Tok::Close => {
                    while let Some(op) = ops.pop() {
                        if op == '(' {
                            break;
                        }
                        apply(&mut out, op);
                    }
                    // a unary minus before the parenthesis applies now
                    while ops.last() == Some(&'n') {
                        apply(&mut out, 'n');
                        ops.pop();
                    }
                }
                Tok::Op(c) => {
                    while let Some(&top) = ops.last() {
                        let pops = top != '(' && (prec(top) > prec(*c) || (prec(top) == prec(*c) && *c != '^'));
                        if !pops {
                            break;
                        }
                        apply(&mut out, top);
                        ops.pop();
                    }
                    ops.push(*c);
                }
            }
            // a unary minus applies to the primary just completed
            if matches!(t, Tok::Num(_) | Tok::In(_)) {
                while ops.last() == Some(&'n') {
                    apply(&mut out, 'n');
                    ops.pop();
                }
            }
        }
        while let Some(op) = ops.pop() {
            apply(&mut out, op);
        }
        (out.pop().unwrap().0, errno)
    }

    fn expr(depth: u32) -> BoxedStrategy<Vec<Tok>> {
        let leaf = prop_oneof![(1u32..9).prop_map(|n| vec![Tok::Num(f64::from(n))]), (0usize..3).prop_map(|i| vec![Tok::In(i)])];
        let primary = if depth == 0 {
            leaf.boxed()
        } else {
            prop_oneof![3 => leaf, 1 => expr(depth - 1).prop_map(|mut e| { e.insert(0, Tok::Open); e.push(Tok::Close); e })].boxed()
        };
        let term = (any::<bool>(), primary).prop_map(|(neg, mut p)| {
            if neg {
                p.insert(0, Tok::Neg);
            }
            p
        });
        (term.clone(), prop::collection::vec((prop::sample::select(vec!['+', '-', '*', '/', '^']), term), 0..4))
            .prop_map(|(first, rest)| {
                let mut v = first;
                for (op, t) in rest {
                    v.push(Tok::Op(op));
                    v.extend(t);
                }
                v
            })
            .boxed()
    }

    fn text(toks: &[Tok]) -> String {
        toks.iter()
            .map(|t| match t {
                Tok::Num(x) => format!("{x}"),
                Tok::In(i) => format!("${}", i + 1),
                Tok::Op(c) => c.to_string(),
                Tok::Neg => "-".into(),
                Tok::Open => "(".into(),
                Tok::Close => ")".into(),
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    proptest! {
        #[test]
        fn precedence_matches_reference(toks in expr(3), ins in prop::array::uniform3(-3i32..4)) {
            let inputs = ins.map(|i| f64::from(i) * 0.5 + 0.25);
            let src = format!("$1 = {};", text(&toks));
            let mut c = Compiler::new(Dialect::Rcalc);
            match c.source(&src, "p", "") {
                // a constant divisor that is 0 or has no finite inverse is refused, as rcalc
                Err(e) => prop_assert!(e.to_string().contains("divide by zero") || e.to_string().contains("bad constant"), "{src}: {e}"),
                Ok(()) => {
                    let mut ev = Evaluator::new(Arc::new(c.finish()));
                    ev.set_inputs(&inputs);
                    let mut out = Vec::new();
                    ev.outputs(&mut out).unwrap();
                    let (want, errno) = reference(&toks, &inputs);
                    prop_assume!(!errno);
                    let got = out[0].1;
                    // x / c is read as x * (1/c): a few ulps
                    let ok = (got.is_nan() && want.is_nan()) || got == want || (got - want).abs() <= 1e-9 * got.abs().max(want.abs());
                    prop_assert!(ok, "{src}: {got} vs reference {want}");
                }
            }
        }

        #[test]
        fn any_text_compiles_or_errs(s in "[-+*/^(),;=:$ a-z0-9.`{}\n]{0,80}") {
            let mut c = Compiler::new(Dialect::Rcalc);
            if c.source(&s, "f", "").is_ok() {
                let mut ev = Evaluator::new(Arc::new(c.finish()));
                ev.set_inputs(&[1.0, 2.0]);
                let _ = ev.outputs(&mut Vec::new());
            }
            let mut c = Compiler::new(Dialect::Renderer);
            let _ = c.source(&s, "f", "`ctx");
        }
    }
}

#[test]
fn optimize_flattens_sums_and_products_as_rcalc() {
    // rcalc 6.0a optimizes (doptimize) before it reads input:
    //   echo 0.1 0.2 0.3 | rcalc -e '$1=($1*($2*$3)-0.006)*1e20'            -> 86.7361738
    //   echo 0.010309278350515464 | rcalc -e '$1=($1+.1+.2-0.3103092783505)*1e18' -> 15524.0404
    //   echo 0.05154639175257732 | rcalc -e '$1=(3*$1*5-0.7731958762886)*1e18'     -> 59729.9987
    // Read as written these are 0, 15487.6 and 59841.0.
    let run = |text: &str, inputs: &[f64], optimize: bool| {
        let mut c = Compiler::new(Dialect::Rcalc);
        c.source(text, "<-e>", "").unwrap();
        if optimize {
            c.optimize();
        }
        let mut ev = Evaluator::new(Arc::new(c.finish()));
        ev.set_inputs(inputs);
        let mut out = Vec::new();
        ev.outputs(&mut out).unwrap();
        out[0].1
    };
    let cases: [(&str, &[f64], f64); 3] = [
        ("$1=($1*($2*$3)-0.006)*1e20", &[0.1, 0.2, 0.3], 86.7361738),
        ("$1=($1+.1+.2-0.3103092783505)*1e18", &[0.010309278350515464], 15524.0404),
        ("$1=(3*$1*5-0.7731958762886)*1e18", &[0.05154639175257732], 59729.9987),
    ];
    for (text, inputs, want) in cases {
        let got = run(text, inputs, true);
        assert!((got - want).abs() <= 1e-6 * want, "{text}: {got}, rcalc {want}");
        let plain = run(text, inputs, false);
        assert!((plain - want).abs() > 1e-3 * want, "{text}: the probe tells the orders apart");
    }
}

#[test]
fn host_constants_natives_and_values() {
    let mut c = Compiler::new(Dialect::Generator);
    c.constant("PI", std::f64::consts::PI);
    c.native("twice", 1, Arc::new(|a: &[f64]| 2.0 * a[0]));
    c.native("hyp", 2, Arc::new(|a: &[f64]| a[0].hypot(a[1])));
    c.native("Z`SYS`", 1, Arc::new(|a: &[f64]| a[0] + 0.5));
    c.source("f(t) = twice(t) + hyp(3, twice(t)); k = twice(PI); g(t) = Z`SYS(t) * 2; h(t) = hyp(t);", "-e", "").unwrap();
    let p = Arc::new(c.finish());
    let mut ev = Evaluator::new(p.clone());
    let f = p.function("f", "").unwrap();
    // Nested natives: twice(2) + hyp(3, 4).
    assert_eq!(ev.call(f, &[2.0]).unwrap(), 9.0);
    assert_eq!(ev.var(p.variable("k", "").unwrap()).unwrap(), 2.0 * std::f64::consts::PI);
    assert_eq!(ev.call(p.function("g", "").unwrap(), &[1.0]).unwrap(), 3.0);
    assert_eq!(ev.call(p.function("h", "").unwrap(), &[1.0]).unwrap_err().to_string(), "-e:1:80: hyp: too few arguments");
    assert_eq!(ev.call(p.function("twice", "").unwrap(), &[4.0]).unwrap(), 8.0);
    assert_eq!(p.nparams(p.function("hyp", "").unwrap()), Some(2));
    assert_eq!(p.nparams(p.function("sin", "").unwrap()), None);
    // calcomp's eval: an expression against the finished program, as often as wanted.
    assert_eq!(p.value("f(2) + 1", "count", "").unwrap(), 10.0);
    assert_eq!(p.value("twice(k) / PI", "count", "").unwrap(), 4.0);
    assert_eq!(p.value("nothing", "count", "").unwrap_err().to_string(), "count:1:1: undefined variable `nothing`");
    assert_eq!(p.value("1 +", "count", "").unwrap_err().to_string(), "count:1:4: unexpected end of input, expression expected");
    // The generators have no channels and no renderer library.
    let mut c = Compiler::new(Dialect::Generator);
    assert!(c.source("x = $1;", "-e", "").unwrap_err().to_string().contains("unexpected character"));
    c.source("y = noise3(1,2,3);", "-e", "").unwrap();
    let p = c.finish();
    assert!(p.value("y", "count", "").unwrap_err().to_string().contains("undefined function `noise3`"));
}

#[test]
fn a_source_definition_hides_a_native_and_constant_natives_fold() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let mut c = Compiler::new(Dialect::Generator);
    c.native("hermite", 5, Arc::new(|a: &[f64]| {
        CALLS.fetch_add(1, Ordering::Relaxed);
        a[4]
    }));
    c.source("v = hermite(1,2,3,4,.5); w(t) = hermite(1,2,3,4,t);", "-e", "").unwrap();
    // Folded when read: one call, none when evaluated.
    assert_eq!(CALLS.load(Ordering::Relaxed), 1);
    c.source("hermite(a,b,c,d,t) = a+b+c+d+t;", "-e", "").unwrap();
    let p = Arc::new(c.finish());
    let mut ev = Evaluator::new(p.clone());
    assert_eq!(ev.var(p.variable("v", "").unwrap()).unwrap(), 0.5);
    assert_eq!(ev.call(p.function("w", "").unwrap(), &[1.0]).unwrap(), 11.0);
    assert_eq!(CALLS.load(Ordering::Relaxed), 1);
}

#[test]
fn optimize_takes_long_chains_in_a_small_stack() {
    // 200000 terms: the chain is collected in a loop, and evaluating it
    // (as an output, also unoptimized) is a depth error, not a stack overflow.
    let text = format!("$1 = 1{};", "+2*$1".repeat(200_000));
    let h = std::thread::Builder::new().stack_size(2 << 20).spawn(move || {
        let mut c = Compiler::new(Dialect::Rcalc);
        c.source(&text, "long.cal", "").unwrap();
        c.optimize();
        let mut ev = Evaluator::new(Arc::new(c.finish()));
        ev.set_inputs(&[1.0]);
        ev.outputs(&mut Vec::new()).unwrap_err().to_string()
    });
    assert!(h.unwrap().join().unwrap().contains("recursion too deep"));
}

/// A library call whose arguments cannot set errno runs without saving
/// it; one whose argument divides by zero still gives 0 (calfunc.c's
/// errno check), through an enclosing call too.
#[test]
fn library_calls_keep_errno() {
    let (p, mut ev) = renderer("a = cos(1/Px); b = cos(Px); c = 2 + 3*cos(sin(1/Px)); d = 2 + 3*cos(Px);");
    ev.set_ray(&RayState::default());
    let v = |ev: &mut Evaluator, n: &str| ev.var(p.variable(n, "").unwrap()).unwrap();
    assert_eq!([v(&mut ev, "a"), v(&mut ev, "b"), v(&mut ev, "c"), v(&mut ev, "d")], [0.0, 1.0, 2.0, 5.0]);
    let code = |n: &str| {
        let s = p.variable(n, "").unwrap().0 as usize;
        let Some(Def::Var { body, .. }) = p.slots[s].def else { panic!("{n} is a variable") };
        let at = p.code_at[body as usize] as usize;
        let end = at + p.code[at..].iter().position(|op| *op == Op::Ret).unwrap();
        p.code[at..end].to_vec()
    };
    assert_eq!(code("b"), [Op::Chan(7, code_node(&p, "b")), Op::Lib(Builtin::Cos, 1, false)]);
    assert_eq!(code("d").last(), Some(&Op::KMulKAdd(3.0, 2.0)));
    assert!(code("d").contains(&Op::Lib(Builtin::Cos, 1, false)));
    assert_eq!(code("c").iter().filter(|op| matches!(op, Op::Lib(_, _, true))).count(), 2);
}

/// The node of variable `n`'s body that reads a channel (for `Op::Chan`'s place).
fn code_node(p: &Program, n: &str) -> u32 {
    let s = p.variable(n, "").unwrap().0 as usize;
    let Some(Def::Var { body, .. }) = p.slots[s].def else { panic!("{n} is a variable") };
    let Node::Call { args, .. } = p.nodes[body as usize] else { panic!("{n} is a call") };
    p.arglist[args as usize]
}

/// `set_ray_with` writes each part where rayinit's names read it; the
/// parts not written keep their values.
#[test]
fn set_ray_with_writes_named_channels() {
    let names = "Dx Dy Dz Nx Ny Nz Px Py Pz T Rdot S Tx Ty Tz Ix Iy Iz Jx Jy Jz Kx Ky Kz Ts Lu Lv NxP CbP DzA";
    let text: String = names.split(' ').enumerate().map(|(i, n)| format!("v{i} = {n};")).collect();
    let (p, mut ev) = renderer(&(text + "a = arg(1);"));
    let args = [42.0];
    ev.set_ray_with(&args, |c| {
        c.d([1.0, 2.0, 3.0]);
        c.n([4.0, 5.0, 6.0]);
        c.p([7.0, 8.0, 9.0]);
        c.t(10.0);
        c.rdot(-3.0);
        c.s(12.0);
        c.origin([13.0, 14.0, 15.0]);
        for k in 0..3 {
            let b = 16.0 + 3.0 * k as f64;
            c.axis(k, [b, b + 1.0, b + 2.0]);
        }
        c.ts(25.0);
        c.uv([26.0, 27.0]);
    });
    let read = |ev: &mut Evaluator, i: usize| ev.var(p.variable(&format!("v{i}"), "").unwrap()).unwrap();
    let want = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, -1.0, 12.0, 13.0, 14.0, 15.0, 16.0, 17.0, 18.0, 19.0, 20.0, 21.0, 22.0, 23.0, 24.0, 25.0, 26.0, 27.0];
    for (i, w) in want.iter().enumerate() {
        assert_eq!(read(&mut ev, i), *w, "{}", names.split(' ').nth(i).unwrap());
    }
    assert_eq!(ev.var(p.variable("a", "").unwrap()).unwrap(), 42.0);
    ev.set_ray(&RayState { n_perturbed: [5.0; 3], c_perturbed: [6.0; 3], to_source: [7.0; 3], ..RayState::default() });
    assert_eq!([read(&mut ev, 27), read(&mut ev, 28), read(&mut ev, 29)], [5.0, 6.0, 7.0]);
    ev.set_ray_with(&[], |c| c.p([1.0, 1.0, 1.0]));
    assert_eq!([read(&mut ev, 0), read(&mut ev, 6), read(&mut ev, 27)], [0.0, 1.0, 5.0]);
    ev.set_ray_with(&[], |c| c.extras_zero());
    assert_eq!([read(&mut ev, 27), read(&mut ev, 28), read(&mut ev, 29)], [0.0; 3]);
}
