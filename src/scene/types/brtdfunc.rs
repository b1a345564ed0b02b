//! `BRTDfunc`: reflection and transmission programmed in the function
//! language (m_brdf.c).
//!
//! `mod BRTDfunc id 10+ rrefl grefl brefl rtrns gtrns btrns rbrtd gbrtd bbrtd funcfile [transform] 0 9+ rfdif gfdif bfdif rbdif gbdif bbdif rtdif gtdif btdif A10 …`.
//! The six colour strings are expressions compiled in `funcfile`'s context
//! ("." for none); the three `brtd` strings name functions of the light
//! direction (and source solid angle), `0` for none (all three `0`: no
//! directional-diffuse part). All reals are `arg(n)` to them. The shading
//! is `shading::brtdfunc`.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::cal::context_for_file;
use crate::scene::error::SceneError;
use crate::scene::model::Material;
use crate::scene::modifier::{MaterialFuncs, ModKind, Modifier, ModifierId};
use crate::scene::parser::clip;

pub(super) const BRTDFUNC: MaterialType = MaterialType { transform: UNTRANSFORMED, build: brtdfunc };

/// The function named by string `i` of `a`, with its number of
/// parameters (a library function takes what it is given: `max`).
pub(super) fn function(a: &Args, i: usize, file_at: usize, max: u32) -> Result<(crate::scene::cal::FnHandle, u32), SceneError> {
    let t = &a.p.strings[i];
    let ctx = context_for_file(a.p.strings[file_at].text);
    let found = a.cal.borrow().compiler.function(t.text, &ctx);
    let (h, n) = found.ok_or_else(|| {
        a.err(t.line, format!("{}: function '{}' is not defined (in {} or the library)", a.p.desc(), clip(t.text), a.p.strings[file_at].text))
    })?;
    Ok((h, n.unwrap_or(max).min(max)))
}

/// Pushes a material's functions as a modifier named after it.
pub(super) fn push(a: &Args, f: super::func::Funcs, m: MaterialFuncs) -> ModifierId {
    let mut mods = a.modifiers.borrow_mut();
    mods.push(Modifier {
        name: a.p.id.text.to_string(),
        kind: ModKind::Material(Box::new(m)),
        next: None,
        to_local: f.to_local,
        to_world: f.to_world,
        args: a.reals.into(),
        loc: a.src.loc(a.p.m.line),
    });
    (mods.len() - 1) as ModifierId
}

fn brtdfunc(a: &Args) -> Result<Material, SceneError> {
    let f = a.cal.borrow_mut().material(a, 9, 0x3F)?;
    let mut funcs = Vec::new();
    for i in 6..9 {
        funcs.push(if a.p.strings[i].text == "0" { None } else { Some(function(a, i, 9, 4)?) });
    }
    let dd = funcs.iter().any(Option::is_some);
    let exprs = f.exprs.clone();
    let r = |i: usize| [a.f(i), a.f(i + 1), a.f(i + 2)];
    let funcs = push(a, f, MaterialFuncs { ty: "BRTDfunc", exprs, funcs, data: None });
    Ok(Material::Brtd { diffuse: [r(0), r(3), r(6)], funcs, dd })
}

#[cfg(test)]
mod tests {
    use crate::scene::model::Material;
    use crate::scene::types::tests::parse;
    use crate::scene::ModKind;

    #[test]
    fn brtdfunc_is_read() {
        let s = parse("void BRTDfunc b 10 .1 .1 .1+Rdot 0 0 0 0 0 0 . 0 9 .5 .4 .3 .2 .2 .2 .1 .1 .1\n\
                       void BRTDfunc c 10 0 0 0 0 0 0 sqrt 0 sqrt . 0 9 0 0 0 0 0 0 0 0 0\n").unwrap();
        let Material::Brtd { diffuse, funcs, dd } = s.materials[0].material else { panic!("{:?}", s.materials[0].material) };
        assert_eq!((diffuse, dd), ([[0.5, 0.4, 0.3], [0.2; 3], [0.1; 3]], false));
        let ModKind::Material(m) = &s.modifiers[funcs as usize].kind else { panic!() };
        assert_eq!((m.exprs.len(), m.funcs.len(), m.funcs.iter().all(Option::is_none)), (6, 3, true));
        let Material::Brtd { funcs, dd: true, .. } = s.materials[1].material else { panic!("{:?}", s.materials[1].material) };
        let ModKind::Material(m) = &s.modifiers[funcs as usize].kind else { panic!() };
        assert!(m.funcs[0].is_some() && m.funcs[1].is_none());
        assert_eq!(s.materials[1].material.type_name(), "BRTDfunc");
    }

    #[test]
    fn brtdfunc_errors() {
        let e = parse("void BRTDfunc b 10 0 0 0 0 0 0 nofunc 0 0 . 0 9 0 0 0 0 0 0 0 0 0\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: BRTDfunc 'b': function 'nofunc' is not defined"), "{e}");
        let e = parse("void BRTDfunc b 9 0 0 0 0 0 0 0 0 0 0 9 0 0 0 0 0 0 0 0 0\n").unwrap_err();
        assert!(e.contains("needs at least 10 string arguments"), "{e}");
        let e = parse("void BRTDfunc b 10 0 0 0 0 0 0 0 0 0 . 0 8 0 0 0 0 0 0 0 0\n").unwrap_err();
        assert!(e.contains("needs at least 9 reals"), "{e}");
        let e = parse("void BRTDfunc b 10 0 0 0 0 0 0 0 0 0 missing.cal 0 9 0 0 0 0 0 0 0 0 0\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: BRTDfunc 'b': cannot find function file \"missing.cal\""), "{e}");
        let e = parse("void BRTDfunc b\n10 0 0 0 0 0 (1 0 0 0 .\n0 9 0 0 0 0 0 0 0 0 0\n").unwrap_err();
        assert!(e.starts_with("t.rad:2: "), "{e}");
    }
}
