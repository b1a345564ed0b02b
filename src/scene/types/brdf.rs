//! `plasfunc`, `metfunc`, `transfunc`: plastic, metal and trans whose
//! highlight is a function of the direction to the light (m_brdf.c).
//!
//! `mod plasfunc id 2+ func funcfile [transform] 0 4+ red green blue spec A5 …`;
//! metfunc the same; transfunc with 6+ reals `red green blue rspec trans tspec A7 …`.
//! `func` is a function of `funcfile` ("." for none) or the library, called
//! with the light direction's x y z in the function's frame (and, if it
//! takes a fourth, the source solid angle); it sees the ray channels and
//! `NxP NyP NzP RdotP CrP CgP CbP`, and all the reals as `arg(n)`.
//! As m_brdf.c: diffuse reflection (1 − trans − spec)·C, transmission
//! trans = t·(1 − spec) of which tspec = trans·ts goes through the function
//! and the rest diffusely; the function's value f is the highlight's BRDF,
//! scaled by spec (times C for metfunc) or tspec·C (transfunc, light behind).
//!
//! `plasdata`, `metdata`, `transdata`: the same reals, with strings
//! `func datafile funcfile x1 … xn [transform]`: `datafile` (RAYPATH, then
//! beside the scene) has n dimensions, `x1 … xn` name functions of the
//! light direction (and solid angle) giving the coordinates, and `func`
//! of the value then the direction (`noop` keeps the value).

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::{FuncKind, Material};
use super::brtdfunc::{function, push};
use crate::scene::data::DataArray;
use crate::scene::modifier::{MaterialFuncs, ModKind, Modifier, ModifierId};
use std::sync::Arc;

pub(super) const PLASFUNC: MaterialType = MaterialType { transform: UNTRANSFORMED, build: plasfunc };
pub(super) const METFUNC: MaterialType = MaterialType { transform: UNTRANSFORMED, build: metfunc };
pub(super) const TRANSFUNC: MaterialType = MaterialType { transform: UNTRANSFORMED, build: transfunc };
pub(super) const PLASDATA: MaterialType = MaterialType { transform: UNTRANSFORMED, build: plasdata };
pub(super) const METDATA: MaterialType = MaterialType { transform: UNTRANSFORMED, build: metdata };
pub(super) const TRANSDATA: MaterialType = MaterialType { transform: UNTRANSFORMED, build: transdata };

/// The function as a modifier named after the material.
fn brdf(a: &Args) -> Result<ModifierId, SceneError> {
    let (f, h, n) = a.cal.borrow_mut().brdf(a)?;
    let mut mods = a.modifiers.borrow_mut();
    mods.push(Modifier {
        name: a.p.id.text.to_string(),
        kind: ModKind::Brdf { f: h, nargs: n.unwrap_or(3).min(4) },
        next: None,
        to_local: f.to_local,
        to_world: f.to_world,
        args: a.reals.into(),
        loc: a.src.loc(a.p.m.line),
    });
    Ok((mods.len() - 1) as ModifierId)
}

/// The data, `func` and coordinate functions of a *data material, as a modifier named after it.
fn data(a: &Args) -> Result<ModifierId, SceneError> {
    let t = &a.p.strings[1];
    let d = DataArray::read(t.text, Some(a.src.dir())).map_err(|e| a.err(t.line, format!("{}: {e}", a.p.desc())))?;
    let n = d.dims();
    if a.p.strings.len() < 3 + n {
        return Err(a.err(a.p.m.line, format!("{}: {} has {n} dimensions, so it needs {n} coordinate functions after the function file, found {}", a.p.desc(), t.text, a.p.strings.len() - 3)));
    }
    let f = a.cal.borrow_mut().material(a, 2, 0)?;
    let mut funcs = vec![Some(function(a, 0, 2, 5)?)];
    for i in 3..3 + n {
        funcs.push(Some(function(a, i, 2, 4)?));
    }
    let ty = match a.p.ty {
        "metdata" => "metdata",
        "transdata" => "transdata",
        _ => "plasdata",
    };
    Ok(push(a, f, MaterialFuncs { ty, exprs: Vec::new(), funcs, data: Some(Arc::new(d)) }))
}

fn build(a: &Args, kind: FuncKind) -> Result<Material, SceneError> {
    let spec = a.f(3);
    let (trans, tspec) = if kind.transmits() {
        let t = a.f(4) * (1.0 - spec);
        (t, t * a.f(5))
    } else {
        (0.0, 0.0)
    };
    let brdf = if kind.data() { data(a)? } else { brdf(a)? };
    Ok(Material::Func { color: a.rgb(), spec, trans, tspec, kind, brdf })
}

fn plasdata(a: &Args) -> Result<Material, SceneError> {
    build(a, FuncKind::PlasData)
}

fn metdata(a: &Args) -> Result<Material, SceneError> {
    build(a, FuncKind::MetData)
}

fn transdata(a: &Args) -> Result<Material, SceneError> {
    build(a, FuncKind::TransData)
}

fn plasfunc(a: &Args) -> Result<Material, SceneError> {
    build(a, FuncKind::Plas)
}

fn metfunc(a: &Args) -> Result<Material, SceneError> {
    build(a, FuncKind::Met)
}

fn transfunc(a: &Args) -> Result<Material, SceneError> {
    build(a, FuncKind::Trans)
}

#[cfg(test)]
mod tests {
    use crate::scene::model::{FuncKind, Material};
    use crate::scene::types::tests::parse;
    use crate::scene::ModKind;

    #[test]
    fn function_materials_are_read() {
        let s = parse("void plasfunc p 2 sqrt . 0 4 .5 .5 .5 .05
void transfunc t 2 sqrt . 0 6 .5 .5 .5 .2 .5 .4
").unwrap();
        let m: Vec<_> = s.materials.iter().map(|m| m.material.clone()).collect();
        assert!(matches!(m[0], Material::Func { kind: FuncKind::Plas, trans: 0.0, tspec: 0.0, .. }), "{:?}", m[0]);
        let Material::Func { spec, trans, tspec, kind, brdf, .. } = m[1] else { panic!("{:?}", m[1]) };
        assert_eq!((kind, spec), (FuncKind::Trans, 0.2));
        // trans = t (1 − spec), tspec = trans · ts (m_brdf.c).
        assert!((trans - 0.4).abs() < 1e-6 && (tspec - 0.16).abs() < 1e-6, "{trans} {tspec}");
        let md = &s.modifiers[brdf as usize];
        assert!(matches!(md.kind, ModKind::Brdf { .. }) && md.name == "t" && md.args.len() == 6);
        assert_eq!(s.materials[1].material.type_name(), "transfunc");
    }

    #[test]
    fn function_errors() {
        let e = parse("void plasfunc p 2 nofunc . 0 4 .5 .5 .5 .05\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: plasfunc 'p': function 'nofunc' is not defined"), "{e}");
        let e = parse("void transfunc p 2 sqrt . 0 4 .5 .5 .5 .05\n").unwrap_err();
        assert!(e.contains("needs at least 6 reals"), "{e}");
    }

    #[test]
    fn data_materials_are_read_and_checked() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/materials/");
        let m = |s: &str| s.replace("D/", dir);
        let s = parse(&m("void metdata m 4 noop D/lobe.dat D/brdfdata.cal cosl 0 4 .9 .7 .5 .6\n")).unwrap();
        let Material::Func { kind: FuncKind::MetData, brdf, .. } = s.materials[0].material else { panic!("{:?}", s.materials[0].material) };
        let ModKind::Material(f) = &s.modifiers[brdf as usize].kind else { panic!() };
        assert_eq!((f.funcs.len(), f.data.as_ref().map(|d| d.dims())), (2, Some(1)));
        assert_eq!(s.materials[0].material.type_name(), "metdata");
        let e = parse(&m("void plasdata m\n4 noop D/nothing.dat D/brdfdata.cal cosl\n0 4 .9 .7 .5 .6\n")).unwrap_err();
        assert!(e.starts_with("t.rad:2: plasdata 'm': ") && e.contains("nothing.dat"), "{e}");
        let e = parse(&m("void plasdata m 3 noop D/lobe.dat D/brdfdata.cal 0 4 .9 .7 .5 .6\n")).unwrap_err();
        assert!(e.contains("needs at least 4 string arguments"), "{e}");
        let e = parse(&m("void transdata m 4 noop D/lobe.dat D/brdfdata.cal nofunc 0 6 .9 .7 .5 .6 .5 .5\n")).unwrap_err();
        assert!(e.starts_with("t.rad:1: transdata 'm': function 'nofunc' is not defined"), "{e}");
        let e = parse(&m("void transdata m 4 noop D/lobe.dat D/brdfdata.cal cosl 0 4 .9 .7 .5 .6\n")).unwrap_err();
        assert!(e.contains("needs at least 6 reals"), "{e}");
    }
}
