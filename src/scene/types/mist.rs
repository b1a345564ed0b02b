//! `mist`: the boundary of a participating medium (`mod mist id N
//! sources… 0 0|3|6|7 extinction [albedo [eccentricity]]`). The medium is
//! not simulated yet: the scene loads with a warning and rays pass the
//! boundary unchanged.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const MIST: MaterialType = MaterialType { transform: UNTRANSFORMED, build: mist };

fn mist(a: &Args) -> Result<Material, SceneError> {
    let n = a.reals.len();
    if ![0, 3, 6, 7].contains(&n) {
        return Err(a.err(a.p.m.line, format!("{} needs 0, 3, 6 or 7 reals (extinction, albedo, eccentricity), found {n}", a.p.desc())));
    }
    Ok(Material::Mist)
}

#[cfg(test)]
mod tests {
    use crate::scene::model::Material;
    use crate::scene::types::tests::parse;

    #[test]
    fn mist_loads_with_a_warning() {
        let s = parse("void mist fog\n1 sun\n0\n3 .1 .1 .1\n").unwrap();
        assert_eq!(s.materials[0].material, Material::Mist);
        assert_eq!(s.warnings, vec!["t.rad:1: mist 'fog': mist medium ignored (participating media are not supported yet): its surfaces are transparent".to_string()]);
        let e = parse("void mist fog 0 0 2 .1 .1\n").unwrap_err();
        assert_eq!(e, "t.rad:1: mist 'fog' needs 0, 3, 6 or 7 reals (extinction, albedo, eccentricity), found 2");
    }
}
