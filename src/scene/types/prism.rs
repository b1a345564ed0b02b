//! `prism1` and `prism2`: redirecting materials (m_direct.c).
//!
//! `mod prism1 id 5+ coef dx dy dz funcfile [transform] 0 n A1 …`;
//! `mod prism2 id 9+ coef1 dx1 dy1 dz1 coef2 dx2 dy2 dz2 funcfile [transform] 0 n A1 …`.
//! The expressions are compiled in `funcfile`'s context ("." for none);
//! the directions are turned by the transform and the enclosing `!xform`.
//! The shading is `shading::prism`.

use super::brtdfunc::push;
use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;
use crate::scene::modifier::MaterialFuncs;

pub(super) const PRISM1: MaterialType = MaterialType { transform: UNTRANSFORMED, build: prism1 };
pub(super) const PRISM2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: prism2 };

fn build(a: &Args, two: bool) -> Result<Material, SceneError> {
    let (file_at, mask, ty) = if two { (8, 0xFF, "prism2") } else { (4, 0xF, "prism1") };
    let f = a.cal.borrow_mut().material(a, file_at, mask)?;
    let exprs = f.exprs.clone();
    let funcs = push(a, f, MaterialFuncs { ty, exprs, funcs: Vec::new(), data: None });
    Ok(Material::Prism { funcs, two })
}

fn prism1(a: &Args) -> Result<Material, SceneError> {
    build(a, false)
}

fn prism2(a: &Args) -> Result<Material, SceneError> {
    build(a, true)
}

#[cfg(test)]
mod tests {
    use crate::scene::model::Material;
    use crate::scene::types::tests::parse;
    use crate::scene::ModKind;

    #[test]
    fn prisms_are_read() {
        let s = parse("void prism1 p 5 .5 Dx Dy -Dz . 0 0\nvoid prism2 q 11 .5 Dx Dy -Dz .4 0 0 1 . -rz 90 0 2 1.5 .2\n").unwrap();
        let Material::Prism { funcs, two: false } = s.materials[0].material else { panic!("{:?}", s.materials[0].material) };
        let ModKind::Material(m) = &s.modifiers[funcs as usize].kind else { panic!() };
        assert_eq!(m.exprs.len(), 4);
        let Material::Prism { funcs, two: true } = s.materials[1].material else { panic!() };
        let ModKind::Material(m) = &s.modifiers[funcs as usize].kind else { panic!() };
        assert_eq!((m.exprs.len(), s.modifiers[funcs as usize].args.len()), (8, 2));
        assert_eq!(s.materials[1].material.type_name(), "prism2");
    }

    #[test]
    fn prism_errors() {
        let e = parse("void prism1 p 4 .5 Dx Dy -Dz 0 0\n").unwrap_err();
        assert!(e.contains("needs at least 5 string arguments"), "{e}");
        let e = parse("void prism2 p 9 .5 Dx Dy -Dz .5 Dx Dy nothing_z . 0 0\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: ") && e.contains("nothing_z"), "{e}");
        let e = parse("void prism1 p 5 .5 Dx Dy -Dz nofile.cal 0 0\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: prism1 'p': cannot find function file \"nofile.cal\""), "{e}");
    }
}
