//! Radiance's sky `brightfunc`s (`skybright.cal`: CIE clear, overcast,
//! uniform and intermediate skies; `perezlum.cal`: the Perez all-weather
//! model) as a pattern: a grey factor depending on the viewing direction
//! only. The functions themselves are the scene reader's [`SkyFunc`].
//!
//! | parameter | meaning |
//! |---|---|
//! | `skybright.cal`: `type zenith ground factor sunx suny sunz` | sky type, zenith and ground brightness, normalisation, sun direction |
//! | `perezlum.cal`: `diffuse ground a b c d e sunx suny sunz` | diffuse normalisation, ground brightness, Perez coefficients, sun direction |

use super::{Pattern, PatternContext};
use crate::scene::sky::SkyFunc;
use crate::scene::Rgb;

/// A sky brightness function modifying a `light` or `glow`.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyPattern(pub SkyFunc);

impl Pattern for SkyPattern {
    fn color(&self, ctx: &PatternContext) -> Rgb {
        [self.0.eval(ctx.d.as_dvec3()) as f32; 3]
    }
}
