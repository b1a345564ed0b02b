//! Fuzz target for the BSDF XML reader: any text must give a BSDF file or
//! an error, never a panic, a hang or an allocation beyond the input's
//! size. What reads is built into the material (Klems matrices, tensor
//! trees), which is then evaluated, integrated and searched for its
//! through peak at a few directions. Run with `cargo fuzz run read_bsdf_xml`.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use slowlight::scene::bsdf::xml;
use slowlight::shading::bsdf::BsdfMaterial;

/// Local directions on both sides: the pole, oblique, near grazing.
const DIRS: [[f64; 3]; 4] = [[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, -0.6, -0.8], [0.99, 0.0, -0.141]];

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(file) = xml::parse(text, "fuzz.xml") else { return };
    let m = BsdfMaterial::new(&file, Vec3::Z, &[0.1; 9], true);
    for wi in DIRS {
        let _ = m.non_diffuse_albedo(wi);
        let _ = m.through(wi);
        for wo in DIRS {
            let _ = m.value(wi, wo);
        }
    }
});
