//! Patterns: functions evaluated where a ray meets a surface (or leaves
//! the scene) that modify what the material there shows, as Radiance's
//! modifier chain does. A pattern gives a colour factor from a
//! [`PatternContext`] (position, direction, normal, surface (u, v), as
//! pbrt's `TextureEvalContext`).
//!
//! Each pattern lives in a file of its own and is one variant of
//! [`Patterns`], so that shading dispatches without a virtual call:
//!
//! * `sky.rs`: the `brightfunc`s of `skybright.cal` and `perezlum.cal`
//!   (Radiance's sky luminance distributions).

mod sky;

pub use sky::SkyPattern;

use crate::scene::Rgb;
use glam::{Vec2, Vec3};

/// Where and how a pattern is looked at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternContext {
    /// Point on the surface (the ray origin for distant sources).
    pub p: Vec3,
    /// Unit direction of the ray that looks (Radiance's `Dx Dy Dz`).
    pub d: Vec3,
    /// Unit surface normal (towards the viewer for distant sources).
    pub n: Vec3,
    /// Surface (u, v) (zero for distant sources).
    pub uv: Vec2,
}

/// Something evaluated at a shading point.
pub trait Pattern {
    /// The colour factor at `ctx`.
    fn color(&self, ctx: &PatternContext) -> Rgb;
}

/// Every pattern slowlight knows.
#[derive(Clone, Debug, PartialEq)]
pub enum Patterns {
    Sky(SkyPattern),
}

impl Pattern for Patterns {
    fn color(&self, ctx: &PatternContext) -> Rgb {
        match self {
            Patterns::Sky(p) => p.color(ctx),
        }
    }
}
