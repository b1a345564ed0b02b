//! `mirror`: a perfect specular reflector, with an optional alternate
//! material (`void`: invisible) that Radiance shows to rays outside its
//! direct calculation; which rays see which is `shading::RayKind`.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::{Material, MirrorAlternate};

pub(super) const MIRROR: MaterialType = MaterialType { transform: UNTRANSFORMED, build: mirror };

fn mirror(a: &Args) -> Result<Material, SceneError> {
    let alternate = match a.p.strings.first() {
        Some(s) if s.text == "void" => MirrorAlternate::Void,
        Some(s) => MirrorAlternate::Material((a.lookup)(s)?),
        None => MirrorAlternate::Absent,
    };
    Ok(Material::Mirror { color: a.rgb(), alternate })
}

#[cfg(test)]
mod tests {
    use crate::scene::model::{Material, MirrorAlternate};
    use crate::scene::types::tests::parse;

    #[test]
    fn mirror_names_its_alternate() {
        let s = parse("void plastic pink 0 0 5 .9 .5 .6 .8 .015\nvoid mirror m 1 pink 0 3 .8 .8 .8\nvoid mirror v 1 void 0 3 1 1 1\nvoid mirror a 0 0 3 .5 .5 .5\n").unwrap();
        assert_eq!(s.materials[1].material, Material::Mirror { color: [0.8; 3], alternate: MirrorAlternate::Material(0) });
        assert_eq!(s.materials[2].material, Material::Mirror { color: [1.0; 3], alternate: MirrorAlternate::Void });
        assert_eq!(s.materials[3].material, Material::Mirror { color: [0.5; 3], alternate: MirrorAlternate::Absent });
        let e = parse("void mirror m 1 nothing 0 3 .8 .8 .8\n").unwrap_err();
        assert!(e.contains("nothing"), "{e}");
    }
}
