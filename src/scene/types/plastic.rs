//! `plastic`, `metal` and `trans`: a colour with a Ward specular lobe
//! (uncoloured for plastic, coloured for metal), trans also transmitting.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const PLASTIC: MaterialType = MaterialType { transform: UNTRANSFORMED, build: plastic };
pub(super) const METAL: MaterialType = MaterialType { transform: UNTRANSFORMED, build: metal };
pub(super) const TRANS: MaterialType = MaterialType { transform: UNTRANSFORMED, build: trans };

fn plastic(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Plastic {
        color: a.rgb(),
        spec: a.f(3),
        rough: a.f(4),
    })
}

fn metal(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Metal {
        color: a.rgb(),
        spec: a.f(3),
        rough: a.f(4),
    })
}

fn trans(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Trans {
        color: a.rgb(),
        spec: a.f(3),
        rough: a.f(4),
        trans: a.f(5),
        tspec: a.f(6),
    })
}
