//! `plastic2`, `metal2`, `trans2` (anisotropic Ward) and `ashik2`
//! (Ashikhmin–Shirley): materials whose highlight is oriented by a vector.
//!
//! `mod plastic2 id 4+ ux uy uz funcfile [transform] 0 6 red green blue spec urough vrough`;
//! metal2 the same, trans2 with 8 reals (`… trans tspec`), ashik2 with 8
//! (`dred dgrn dblu sred sgrn sblu u-power v-power`). `ux uy uz` are
//! expressions of the function language with the names of `funcfile` ("."
//! for none) in its context; they must not read ray parameters yet (per-hit
//! orientations come with the modifier chain), so they are evaluated once
//! here. The vector is turned by the transform after `funcfile` and then by
//! the enclosing `!xform` (xform.c appends it there). Radiance refuses
//! roughness ≤ 1e-6 ("roughness too small"), and so does this reader.

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::cal::{context_for_file, Compiler, Dialect};
use crate::scene::error::SceneError;
use crate::scene::model::Material;
use crate::scene::xform::parse_transform;
use glam::Vec3;

pub(super) const PLASTIC2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: plastic2 };
pub(super) const METAL2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: metal2 };
pub(super) const TRANS2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: trans2 };
pub(super) const ASHIK2: MaterialType = MaterialType { transform: UNTRANSFORMED, build: ashik2 };

/// The orientation vector of `ux uy uz funcfile [transform]`, in world space.
fn orientation(a: &Args) -> Result<Vec3, SceneError> {
    let s = &a.p.strings;
    let d = a.p.desc();
    let file = &s[3];
    let mut c = Compiler::new(Dialect::Renderer);
    let ctx = context_for_file(file.text);
    if file.text != "." {
        c.file(file.text, Some(a.src.dir()), &ctx).map_err(|e| a.err(file.line, format!("{d}: {e}")))?;
    }
    let mut exprs = Vec::with_capacity(3);
    for t in &s[..3] {
        exprs.push(c.expression(t.text, &format!("{d} argument"), &ctx).map_err(|e| a.err(t.line, format!("{d}: {e}")))?);
    }
    let prog = c.finish();
    let mut u = [0.0f64; 3];
    for (k, (e, t)) in exprs.into_iter().zip(&s[..3]).enumerate() {
        u[k] = prog.constant(e).map_err(|e| {
            a.err(t.line, format!("{d}: orientation '{}': not supported yet: an orientation that varies over the surface ({e})", t.text))
        })?;
    }
    let args: Vec<String> = s[4..].iter().map(|t| t.text.to_string()).collect();
    let (xf, used) = parse_transform(&args).map_err(|e| a.err(a.p.m.line, format!("{d}: transform: {e}")))?;
    if used != args.len() {
        return Err(a.err(s[4 + used].line, format!("{d}: unexpected transform argument '{}'", args[used])));
    }
    let u = a.ctx.xf.vector(xf.vector(u));
    let v = Vec3::new(u[0] as f32, u[1] as f32, u[2] as f32);
    if !v.is_finite() {
        return Err(a.err(s[0].line, format!("{d}: the orientation vector is not finite")));
    }
    Ok(v)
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
    use crate::scene::model::Material;
    use crate::scene::types::tests::parse;
    use glam::Vec3;

    #[test]
    fn orientations_are_evaluated_and_turned() {
        let s = parse(
            "void plastic2 p 4 0 0 1 . 0 6 .5 .5 .5 .05 .1 .2\n\
             void metal2 m 6 a b 2*a . -rz 90 0 6 1 1 1 .9 .1 .1\n\
             void trans2 t 4 1 0 0 . 0 8 .5 .5 .5 0 .1 .1 .5 .5\n\
             void ashik2 k 4 0 1 0 . 0 8 .3 .1 .05 .05 .05 .08 5 30\n",
        );
        // 'a' and 'b' are not defined: an error naming them.
        let e = s.unwrap_err();
        assert!(e.starts_with("t.rad:2: metal2 'm': orientation 'a': not supported yet"), "{e}");
        let s = parse(
            "void plastic2 p 4 0 0 1 . 0 6 .5 .5 .5 .05 .1 .2\n\
             void metal2 m 6 sqrt(4) 0 -1/2 . -rz 90 0 6 1 1 1 .9 .1 .1\n\
             void trans2 t 4 1 0 0 . 0 8 .5 .5 .5 0 .1 .1 .5 .5\n\
             void ashik2 k 4 0 1 0 . 0 8 .3 .1 .05 .05 .05 .08 5 30\n",
        )
        .unwrap();
        let m: Vec<_> = s.materials.iter().map(|m| m.material.clone()).collect();
        assert_eq!(m[0], Material::Plastic2 { color: [0.5; 3], spec: 0.05, rough: [0.1, 0.2], orient: Vec3::Z, metal: false });
        let Material::Plastic2 { orient, metal: true, .. } = m[1] else { panic!("{:?}", m[1]) };
        // (2, 0, −1/2) turned by 90° about z.
        assert!((orient - Vec3::new(0.0, 2.0, -0.5)).length() < 1e-6, "{orient}");
        assert_eq!(m[2], Material::Trans2 { color: [0.5; 3], spec: 0.0, rough: [0.1, 0.1], trans: 0.5, tspec: 0.5, orient: Vec3::X });
        assert_eq!(m[3], Material::Ashik2 { diffuse: [0.3, 0.1, 0.05], spec: [0.05, 0.05, 0.08], power: [5.0, 30.0], orient: Vec3::Y });
        assert_eq!(s.materials[1].material.type_name(), "metal2");
    }

    #[test]
    fn orientation_errors() {
        let e = parse("void plastic2 p\n4 Nx 0 1 .\n0\n6 .5 .5 .5 .05 .1 .2\n").unwrap_err();
        assert!(e.starts_with("t.rad:2: plastic2 'p': orientation 'Nx': not supported yet: an orientation that varies over the surface"), "{e}");
        let e = parse("void plastic2 p 4 0 0 1 . 0 6 .5 .5 .5 .05 0 .2\n").unwrap_err();
        assert_eq!(e, "t.rad:1: plastic2 'p': roughness too small (0 0.2): Radiance needs both > 0.000001");
        let e = parse("void plastic2 p 4 0 0 1 . 0 5 .5 .5 .5 .05 .1\n").unwrap_err();
        assert!(e.contains("needs 6 reals (red green blue spec urough vrough), found 5"), "{e}");
        let e = parse("void plastic2 p 4 0 0 1 no_such.cal 0 6 .5 .5 .5 .05 .1 .2\n").unwrap_err();
        assert!(e.starts_with("t.rad:1: plastic2 'p': cannot find function file \"no_such.cal\""), "{e}");
        let e = parse("void plastic2 p 5 0 0 1 . -q 0 6 .5 .5 .5 .05 .1 .2\n").unwrap_err();
        assert_eq!(e, "t.rad:1: plastic2 'p': unexpected transform argument '-q'");
    }
}
