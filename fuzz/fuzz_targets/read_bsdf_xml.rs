//! Fuzz target for the BSDF XML reader: any text must give a BSDF file or
//! an error, never a panic, a hang or an allocation beyond the input's
//! size. What reads is built into the material (Klems matrices, tensor
//! trees), which is then evaluated, integrated, searched for its through
//! peak and sampled (photons, eye paths, preview) at a few directions on
//! both sides. Run with `cargo fuzz run read_bsdf_xml`.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use slowlight::scene::bsdf::xml;
use slowlight::base::sampling::Rng;
use slowlight::shading::bsdf::{At, BsdfMaterial};
use slowlight::shading::{Context, Mode};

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
    let mut rng = Rng::new(1, 0);
    for mode in [Mode::Importance, Mode::Radiance, Mode::Preview] {
        let ctx = Context::new(mode);
        for front in [true, false] {
            let at = At { m: &m, n: Vec3::Z, front };
            for d in DIRS {
                let d = -Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32);
                for _ in 0..4 {
                    let _ = at.sample(&ctx, d, &mut rng);
                }
                let _ = at.eval(d, Vec3::Z);
            }
        }
    }
});
