//! `glass` (thin glass; index 1.52 unless given) and `dielectric` (an
//! interface to a medium, whose transmission per unit length changes with
//! the scale of a transform).

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const GLASS: MaterialType = MaterialType { transform: UNTRANSFORMED, build: glass };
pub(super) const DIELECTRIC: MaterialType = MaterialType {
    transform: |ctx, r| {
        for t in &mut r[..3] {
            *t = ctx.transmission(*t);
        }
    },
    build: dielectric,
};

fn glass(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Glass {
        color: a.rgb(),
        n: a.reals.get(3).map_or(1.52, |&n| n as f32),
    })
}

fn dielectric(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Dielectric {
        color: a.rgb(),
        n: a.f(3),
        hartmann: a.f(4),
    })
}
