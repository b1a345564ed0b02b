//! `plastic2`, `metal2`, `trans2` (anisotropic Ward) and `ashik2`
//! (Ashikhmin–Shirley): materials whose highlight is oriented by a vector.
//!
//! `mod plastic2 id 4+ ux uy uz funcfile [transform] 0 6 red green blue spec urough vrough`;
//! metal2 the same, trans2 with 8 reals (`… trans tspec`), ashik2 with 8
//! (`dred dgrn dblu sred sgrn sblu u-power v-power`). `ux uy uz` are
//! expressions of the function language with the names of `funcfile` ("."
//! for none) in its context, read into the scene's program as Radiance's
//! getfunc does. Constant ones are evaluated once here; others become an
//! orientation modifier that the shading evaluates per hit (ray channels in
//! the material's frame, its reals as `arg(n)`). The vector is turned by
//! the transform after `funcfile` and then by the enclosing `!xform`
//! (xform.c appends it there). Radiance refuses roughness ≤ 1e-6
//! ("roughness too small"), and so does this reader.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::{Material, Orient};
use crate::scene::modifier::{ModKind, Modifier, ModifierId};
use glam::Vec3;

pub(super) const PLASTIC2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: plastic2 };
pub(super) const METAL2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: metal2 };
pub(super) const TRANS2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: trans2 };
pub(super) const ASHIK2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: ashik2 };

/// The orientation of `ux uy uz funcfile [transform]`: a world-space
/// vector if the three expressions are constant, else an orientation
/// modifier evaluated per hit (with the material's reals as `arg(n)`).
fn orientation(a: &Args) -> Result<Orient, SceneError> {
    let (f, constant) = a.cal.borrow_mut().orientation(a)?;
    if let Some(u) = constant {
        let w = f.to_world.vector(u);
        let v = Vec3::new(w[0] as f32, w[1] as f32, w[2] as f32);
        if !v.is_finite() {
            return Err(a.err(a.p.strings[0].line, format!("{}: the orientation vector is not finite", a.p.desc())));
        }
        return Ok(Orient::Fixed(v));
    }
    let mut mods = a.modifiers.borrow_mut();
    mods.push(Modifier {
        name: a.p.id.text.to_string(),
        kind: ModKind::Orientation([f.exprs[0], f.exprs[1], f.exprs[2]]),
        next: None,
        to_local: f.to_local,
        to_world: f.to_world,
        args: a.reals.into(),
        loc: a.src.loc(a.p.m.line),
    });
    Ok(Orient::Func((mods.len() - 1) as ModifierId))
}

/// Reals `i`, `i + 1`: two roughnesses (or powers), checked against `min`.
fn pair(a: &Args, i: usize, what: &str, min: f64) -> Result<[f32; 2], SceneError> {
    let r = [a.reals[i], a.reals[i + 1]];
    if r.iter().any(|&x| x <= min) {
        return Err(a.err(a.p.m.line, format!("{}: {what} too small ({} {}): Radiance needs both > {min}", a.p.desc(), r[0], r[1])));
    }
    Ok([r[0] as f32, r[1] as f32])
}

fn ward(a: &Args, metal: bool) -> Result<Material, SceneError> {
    Ok(Material::Plastic2 { color: a.rgb(), spec: a.f(3), rough: pair(a, 4, "roughness", 1e-6)?, orient: orientation(a)?, metal })
}

fn plastic2(a: &Args) -> Result<Material, SceneError> {
    ward(a, false)
}

fn metal2(a: &Args) -> Result<Material, SceneError> {
    ward(a, true)
}

fn trans2(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Trans2 {
        color: a.rgb(),
        spec: a.f(3),
        rough: pair(a, 4, "roughness", 1e-6)?,
        trans: a.f(6),
        tspec: a.f(7),
        orient: orientation(a)?,
    })
}

fn ashik2(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Ashik2 {
        diffuse: a.rgb(),
        spec: [a.f(3), a.f(4), a.f(5)],
        power: pair(a, 6, "power", -1.0)?,
        orient: orientation(a)?,
    })
}

#[cfg(test)]
mod tests {
    use crate::scene::model::{Material, Orient};
    use crate::scene::types::tests::parse;
    use crate::scene::ModKind;
    use glam::Vec3;

    #[test]
    fn orientations_are_evaluated_and_turned() {
        let s = parse(
            "void plastic2 p 4 0 0 1 . 0 6 .5 .5 .5 .05 .1 .2\n\
             void metal2 m 6 sqrt(4) 0 -1/2 . -rz 90 0 6 1 1 1 .9 .1 .1\n\
             void trans2 t 4 1 0 0 . 0 8 .5 .5 .5 0 .1 .1 .5 .5\n\
             void ashik2 k 4 0 1 0 . 0 8 .3 .1 .05 .05 .05 .08 5 30\n\
             void plastic2 f 6 Nx arg(4) 0 . -rz 90 0 6 .5 .5 .5 .05 .1 .2\n",
        )
        .unwrap();
        let m: Vec<_> = s.materials.iter().map(|m| m.material.clone()).collect();
        assert_eq!(m[0], Material::Plastic2 { color: [0.5; 3], spec: 0.05, rough: [0.1, 0.2], orient: Orient::Fixed(Vec3::Z), metal: false });
        let Material::Plastic2 { orient: Orient::Fixed(orient), metal: true, .. } = m[1] else { panic!("{:?}", m[1]) };
        // (2, 0, −1/2) turned by 90° about z.
        assert!((orient - Vec3::new(0.0, 2.0, -0.5)).length() < 1e-6, "{orient}");
        assert_eq!(m[2], Material::Trans2 { color: [0.5; 3], spec: 0.0, rough: [0.1, 0.1], trans: 0.5, tspec: 0.5, orient: Orient::Fixed(Vec3::X) });
        assert_eq!(m[3], Material::Ashik2 { diffuse: [0.3, 0.1, 0.05], spec: [0.05, 0.05, 0.08], power: [5.0, 30.0], orient: Orient::Fixed(Vec3::Y) });
        assert_eq!(s.materials[1].material.type_name(), "metal2");
        // Ray parameters and arguments: evaluated per hit, by a modifier in the material's frame.
        let Material::Plastic2 { orient: Orient::Func(id), .. } = m[4] else { panic!("{:?}", m[4]) };
        let md = &s.modifiers[id as usize];
        assert!(matches!(md.kind, ModKind::Orientation(_)) && md.name == "f" && md.args.len() == 6);
        assert!((md.to_world.vector([1.0, 0.0, 0.0])[1] - 1.0).abs() < 1e-12);
        assert!(s.cal.is_some());
    }

    #[test]
    fn orientation_errors() {
        let e = parse("void plastic2 p\n4 undefined_u 0 1 .\n0\n6 .5 .5 .5 .05 .1 .2\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: orientation of 'p': ") && e.contains("undefined_u"), "{e}");
        let e = parse("void plastic2 p 4 0 0 1 . 0 6 .5 .5 .5 .05 0 .2\n").unwrap_err();
        assert_eq!(e, "t.rad:1: plastic2 'p': roughness too small (0 0.2): Radiance needs both > 0.000001");
        let e = parse("void plastic2 p 4 0 0 1 . 0 5 .5 .5 .5 .05 .1\n").unwrap_err();
        assert!(e.contains("needs 6 reals (red green blue spec urough vrough), found 5"), "{e}");
        let e = parse("void plastic2 p 4 0 0 1 no_such.cal 0 6 .5 .5 .5 .05 .1 .2\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: plastic2 'p': cannot find function file \"no_such.cal\""), "{e}");
        let e = parse("void plastic2 p 6 0 0 1 . -rz x 0 6 .5 .5 .5 .05 .1 .2\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: plastic2 'p': bad transform"), "{e}");
    }
}
