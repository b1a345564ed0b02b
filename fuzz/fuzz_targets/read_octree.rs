//! Fuzz target for the octree reader: any bytes must give an octree or an
//! error, never a panic, a hang or an allocation beyond the input's size.
//! A normal octree stops at its file list (the files are not read); a
//! frozen one (`oconv -f`) is built into a scene through the type registry
//! as loading the file does. Run with `cargo fuzz run read_octree`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slowlight::scene::octree;
use slowlight::scene::parser::LoadOptions;

fuzz_target!(|data: &[u8]| {
    if let Ok(oct) = octree::parse(data, "fuzz.oct") {
        if oct.frozen() {
            let _ = octree::frozen_scene(data, "fuzz.oct", &LoadOptions::default());
        }
    }
});
