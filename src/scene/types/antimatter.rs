//! `antimatter`: rays inside its volume do not see the modifiers named in
//! its string arguments (`void` names none; the first shades its cut face);
//! see `geometry::clip`.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const ANTIMATTER: MaterialType = MaterialType { transform: UNTRANSFORMED, build: antimatter };

fn antimatter(a: &Args) -> Result<Material, SceneError> {
    let mut cancels = Vec::new();
    for s in a.p.strings.iter().filter(|s| s.text != "void") {
        let id = (a.lookup)(s)?;
        if !cancels.contains(&id) {
            cancels.push(id);
        }
    }
    Ok(Material::Antimatter { cancels })
}
