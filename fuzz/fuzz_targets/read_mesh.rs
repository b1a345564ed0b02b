//! Fuzz target for the mesh readers: any bytes must give a mesh or an
//! error from the `.rtm` reader (`obj2mesh` output) and, when they are
//! text, from the `.obj` reader, never a panic, a hang or an allocation
//! beyond the input's size. Run with `cargo fuzz run read_mesh`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slowlight::scene::mesh;

fuzz_target!(|data: &[u8]| {
    if mesh::is_rtm(data) {
        let _ = mesh::parse_rtm(data, "fuzz.rtm");
    } else if let Ok(text) = std::str::from_utf8(data) {
        let _ = mesh::parse_obj(text, "fuzz.obj");
    }
});
