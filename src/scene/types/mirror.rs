//! `mirror`: a perfect specular reflector, with an optional alternate
//! material (`void` for none) that Radiance shows to rays outside its direct
//! calculation. Photons and eye paths here reflect, as Radiance's photon
//! map does; the alternate is kept in the model.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const MIRROR: MaterialType = MaterialType { transform: UNTRANSFORMED, build: mirror };

fn mirror(a: &Args) -> Result<Material, SceneError> {
    let alternate = match a.p.strings.first() {
        Some(s) if s.text != "void" => Some((a.lookup)(s)?),
        _ => None,
    };
    Ok(Material::Mirror { color: a.rgb(), alternate })
}

#[cfg(test)]
mod tests {
    use crate::scene::model::Material;
    use crate::scene::types::tests::parse;

    #[test]
    fn mirror_names_its_alternate() {
        let s = parse("void plastic pink 0 0 5 .9 .5 .6 .8 .015\nvoid mirror m 1 pink 0 3 .8 .8 .8\nvoid mirror v 1 void 0 3 1 1 1\n").unwrap();
        assert_eq!(s.materials[1].material, Material::Mirror { color: [0.8; 3], alternate: Some(0) });
        assert_eq!(s.materials[2].material, Material::Mirror { color: [1.0; 3], alternate: None });
        let e = parse("void mirror m 1 nothing 0 3 .8 .8 .8\n").unwrap_err();
        assert!(e.contains("nothing"), "{e}");
    }
}
