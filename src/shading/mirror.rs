//! Radiance `mirror`: a perfect specular reflector (a delta lobe of
//! `lobes.rs` with α = 0).
//!
//! | parameter | meaning |
//! |---|---|
//! | `red green blue` | reflectance per channel |

use super::lobes::Lobes;
use crate::scene::Rgb;

/// Reflects `color` in the mirror direction, nothing else.
pub fn mirror(color: Rgb) -> Lobes {
    Lobes { spec_r: color, ..Default::default() }
}
