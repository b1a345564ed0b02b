//! Radiance `plastic` and `metal`: a Lambertian base under an isotropic Ward
//! highlight (see `lobes.rs`); plastic's highlight is white, metal's takes
//! the colour.
//!
//! | parameter | meaning |
//! |---|---|
//! | `red green blue` | colour C |
//! | `spec` | specularity s: the highlight reflects s (plastic) or s·C (metal), the base (1−s)·C |
//! | `rough` | Ward roughness α (0 = a mirror highlight) |

use super::lobes::Lobes;
use super::scale;
use crate::scene::Rgb;

/// `plastic`: diffuse (1−s)·C, specular s (white).
pub fn plastic(color: Rgb, spec: f32, rough: f32) -> Lobes {
    Lobes { diffuse_r: scale(color, 1.0 - spec), spec_r: [spec; 3], rough, ..Default::default() }
}

/// `metal`: diffuse (1−s)·C, specular s·C.
pub fn metal(color: Rgb, spec: f32, rough: f32) -> Lobes {
    Lobes { diffuse_r: scale(color, 1.0 - spec), spec_r: scale(color, spec), rough, ..Default::default() }
}
