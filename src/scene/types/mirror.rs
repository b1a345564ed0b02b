//! `mirror`: a perfect specular reflector (its alternate material, the
//! optional string argument, is refused).

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const MIRROR: MaterialType = MaterialType { transform: UNTRANSFORMED, build: mirror };

fn mirror(a: &Args) -> Result<Material, SceneError> {
    if let Some(s) = a.p.strings.first() {
        return Err(a.err(
            s.line,
            format!("{}: an alternate material for mirror is not supported yet", a.p.desc()),
        ));
    }
    Ok(Material::Mirror { color: a.rgb() })
}
