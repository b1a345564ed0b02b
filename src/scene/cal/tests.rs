//! Unit tests of the reader and evaluator (expected values from Radiance's
//! documented semantics and rcalc runs noted beside them).

use super::*;
use std::sync::Arc;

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
