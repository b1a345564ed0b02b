//! Fuzz target for the function-language reader and evaluator: any input
//! must compile or give an error, and evaluating every output channel of
//! what compiles, as read and optimized (`Compiler::optimize`), must give a
//! value or an error, never a panic, a hang or a stack overflow. Run with
//! `cargo fuzz run parse_cal`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slowlight::scene::cal::{Compiler, Dialect, Evaluator};
use std::sync::Arc;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        for optimize in [false, true] {
            let mut c = Compiler::new(Dialect::Rcalc);
            if c.source(text, "fuzz.cal", "").is_err() {
                return;
            }
            if optimize {
                c.optimize();
            }
            let mut ev = Evaluator::new(Arc::new(c.finish()));
            ev.set_inputs(&[0.5, -2.0, 3.0]);
            let _ = ev.outputs(&mut Vec::new());
        }
    }
});
