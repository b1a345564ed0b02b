//! The emitters `light`, `glow` (a source only within its maximum radius,
//! which scales with a transform) and `spotlight` (a cone about a direction,
//! which turns with it), and `illum`, a secondary source that photons see as
//! its alternate material. Patterns scale their radiance, as Radiance.

use super::{v3, Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const LIGHT: MaterialType = MaterialType { transform: UNTRANSFORMED, build: light };
pub(super) const GLOW: MaterialType = MaterialType { transform: |ctx, r| r[3] = ctx.length(r[3]), build: glow };
pub(super) const SPOTLIGHT: MaterialType = MaterialType { transform: |ctx, r| ctx.vector(&mut r[4..7]), build: spotlight };
pub(super) const ILLUM: MaterialType = MaterialType { transform: UNTRANSFORMED, build: illum };

fn light(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Light { color: a.rgb() })
}

fn glow(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Glow {
        color: a.rgb(),
        max_rad: a.f(3),
    })
}

fn spotlight(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Spotlight {
        color: a.rgb(),
        angle: a.f(3),
        dir: v3(&a.reals[4..]),
    })
}

fn illum(a: &Args) -> Result<Material, SceneError> {
    let alternate = match a.p.strings.first() {
        Some(s) if s.text != "void" => Some((a.lookup)(s)?),
        _ => None,
    };
    Ok(Material::Illum {
        color: a.rgb(),
        alternate,
    })
}
