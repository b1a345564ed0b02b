//! Radiance's emitters `light`, `glow` and `spotlight`: seen from the front
//! they show their radiance; they absorb what reaches them (photons end
//! there, eye paths stop). An `illum` emits as a `light` does, but only
//! the light it sends (photons and shadow rays) is its own: rays see its
//! alternate material (see the shading's module notes).
//!
//! | material | parameters |
//! |---|---|
//! | `light` | `red green blue`: radiance in W/sr/m² per channel |
//! | `glow` | `red green blue` radiance, `maxrad` (Radiance's radius of shadow testing; photons and shadow rays take every glow of maxrad ≥ 0 everywhere, and none of negative maxrad: it never lights the scene) |
//! | `spotlight` | `red green blue` radiance, `angle` (full cone angle, degrees), `xdir ydir zdir` (cone axis) |
//! | `illum` | string: the alternate material (or `void`); `red green blue` radiance, times its distribution (its modifier, e.g. mkillum's `colordata`) |
//!
//! What a ray sees of a local emitter is its plain radiance times its
//! pattern; photon emission and shadow rays apply the pattern too
//! (`photons::emitter`), distant sources theirs (see `Shading::escaped`).

use crate::scene::{Material, Rgb};
use glam::Vec3;

/// A spotlight's cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// Full angle in degrees.
    pub angle: f32,
    pub dir: Vec3,
}

/// An emitting material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitter {
    pub radiance: Rgb,
    pub spot: Option<Spot>,
    /// Unit cone axis and cos(angle / 2), for what a ray sees.
    pub(super) beam: Option<(Vec3, f32)>,
    /// False for an `illum`'s alternate: it absorbs without being seen.
    pub shown: bool,
}

impl Emitter {
    /// The emitter a material is, if it is one.
    pub fn of(material: &Material) -> Option<Emitter> {
        let (radiance, spot) = match *material {
            Material::Light { color } | Material::Glow { color, .. } | Material::Illum { color, .. } => (color, None),
            Material::Spotlight { color, angle, dir } => (color, Some(Spot { angle, dir })),
            _ => return None,
        };
        let beam = spot.map(|s| (s.dir.normalize_or_zero(), (s.angle.to_radians() * 0.5).cos()));
        Some(Emitter { radiance, spot, beam, shown: true })
    }

    /// True if a ray travelling along `d` looks into the beam (always, for
    /// `light` and `glow`).
    pub fn in_beam(&self, d: Vec3) -> bool {
        self.beam.is_none_or(|(axis, cos_half)| (-d.normalize()).dot(axis) >= cos_half)
    }
}
