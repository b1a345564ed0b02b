//! Fuzz target for the Radiance scene reader: any input must give a scene
//! or an error, never a panic or a hang. Run with `cargo fuzz run parse_rad`
//! from the repository root. Shell commands stay refused (default options).
#![no_main]

use libfuzzer_sys::fuzz_target;
use slowlight::scene::parser::{parse_str, LoadOptions};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = parse_str(text, "fuzz.rad", &LoadOptions::default());
    }
});
