//! Radiance `trans`: plastic that also transmits, diffusely and straight
//! through (unrefracted); the lobes are those of `lobes.rs`.
//!
//! | parameter | meaning |
//! |---|---|
//! | `red green blue` | colour C |
//! | `spec` | specularity s: the white Ward highlight reflects s |
//! | `rough` | Ward roughness α of the highlight |
//! | `trans` | t: the fraction of the non-specular (1−s) that is transmitted; (1−s)(1−t)·C is diffusely reflected |
//! | `tspec` | ts: the fraction of the transmitted light that goes straight through, (1−s)·t·ts·C; the rest (1−s)·t·(1−ts)·C is diffuse |

use super::lobes::Lobes;
use super::scale;
use crate::scene::Rgb;

/// The four lobes of a `trans` material.
pub fn trans(color: Rgb, spec: f32, rough: f32, trans: f32, tspec: f32) -> Lobes {
    Lobes {
        diffuse_r: scale(color, (1.0 - spec) * (1.0 - trans)),
        diffuse_t: scale(color, (1.0 - spec) * trans * (1.0 - tspec)),
        spec_r: [spec; 3],
        spec_t: scale(color, (1.0 - spec) * trans * tspec),
        rough,
    }
}
