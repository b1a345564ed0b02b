//! `BSDF` and `aBSDF`: a material from an LBNL BSDF XML file (read here, at
//! parse time, so that a bad file is an error of the scene).
//!
//! `mod BSDF id 6+ thick BSDFfile ux uy uz funcfile [transform] 0 0|3|6|9 …`
//! and `mod aBSDF id 5+ BSDFfile ux uy uz funcfile [transform] 0 0|3|6|9 …`;
//! the reals are extra diffuse reflectance (front, back) and transmittance.
//! The file is found beside the scene file, then on `RAYPATH`, then from the
//! current directory. Thickness and up vector must be numbers (names defined
//! in the function file are not supported yet); the transform turns the up
//! vector and scales the thickness (as m_bsdf.c).

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::bsdf::xml;
use crate::scene::error::SceneError;
use crate::scene::model::Material;
use crate::scene::xform::parse_transform;
use glam::Vec3;
use std::path::PathBuf;
use std::sync::Arc;

pub(super) const BSDF: MaterialType = MaterialType { transform: UNTRANSFORMED, build: bsdf };
pub(super) const ABSDF: MaterialType = MaterialType { transform: UNTRANSFORMED, build: absdf };

fn bsdf(a: &Args) -> Result<Material, SceneError> {
    build(a, true)
}

fn absdf(a: &Args) -> Result<Material, SceneError> {
    build(a, false)
}

/// Where `name` is: beside the scene file, on RAYPATH, or from here.
fn find(a: &Args, name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.is_absolute() {
        return p;
    }
    let beside = a.src.dir().join(&p);
    if beside.is_file() {
        return beside;
    }
    let on_path = std::env::var_os("RAYPATH").and_then(|rp| std::env::split_paths(&rp).map(|d| d.join(&p)).find(|f| f.is_file()));
    on_path.unwrap_or(p)
}

fn build(a: &Args, thick: bool) -> Result<Material, SceneError> {
    let s = &a.p.strings;
    let first = thick as usize;
    let line = a.p.m.line;
    let number = |i: usize, what: &str| -> Result<f64, SceneError> {
        s[i].text.parse::<f64>().map_err(|_| {
            a.err(
                s[i].line,
                format!(
                    "{}: not supported yet: {what} from a function file ('{}' in '{}'); give a number",
                    a.p.desc(),
                    s[i].text,
                    s[first + 4].text
                ),
            )
        })
    };
    let thickness = if thick { number(0, "thickness")? } else { 0.0 };
    let up = [number(first + 1, "up vector")?, number(first + 2, "up vector")?, number(first + 3, "up vector")?];
    let args: Vec<String> = s[first + 5..].iter().map(|t| t.text.to_string()).collect();
    let (xf, used) = parse_transform(&args).map_err(|e| a.err(line, format!("{}: transform: {e}", a.p.desc())))?;
    if used != args.len() {
        return Err(a.err(s[first + 5 + used].line, format!("{}: unexpected transform argument '{}'", a.p.desc(), args[used])));
    }
    let up = xf.vector(up);
    if up.iter().all(|&c| c == 0.0) {
        return Err(a.err(s[first + 1].line, format!("{}: the up vector is zero", a.p.desc())));
    }
    let n = a.reals.len();
    if n > 9 || n % 3 != 0 {
        return Err(a.err(line, format!("{} needs 0, 3, 6 or 9 reals (front, back diffuse reflectance, diffuse transmittance), found {n}", a.p.desc())));
    }
    let tok = &s[first];
    let file = xml::load(&find(a, tok.text)).map_err(|e| a.err(tok.line, format!("{}: BSDF file: {e}", a.p.desc())))?;
    let mut extra = [[0.0f32; 3]; 3];
    for (k, c) in a.reals.chunks_exact(3).enumerate() {
        extra[k] = [c[0] as f32, c[1] as f32, c[2] as f32];
    }
    Ok(Material::Bsdf {
        file: Arc::new(file),
        up: Vec3::new(up[0] as f32, up[1] as f32, up[2] as f32),
        thickness: (thickness * xf.sca) as f32,
        diffuse: extra,
        aperture: !thick,
    })
}

#[cfg(test)]
mod tests {
    use crate::scene::model::Material;
    use crate::scene::types::tests::parse;
    use glam::Vec3;

    fn data(name: &str) -> String {
        format!("{}/tests/data/bsdf/{name}", env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn bsdf_and_absdf_load_their_files() {
        let s = parse(&format!(
            "void BSDF b 6 0.01 {} 0 0 1 . 0 3 .1 .2 .3\nvoid aBSDF a 9 {} 0 1 0 . -rz 90 -s 2\n0\n9 0 0 0 .1 .1 .1 .2 .2 .2\n",
            data("sawtooth.xml"),
            data("tt3.xml")
        ))
        .unwrap();
        let Material::Bsdf { file, up, thickness, diffuse, aperture } = &s.materials[0].material else { panic!() };
        assert!(matches!(file.data, crate::scene::bsdf::Distribution::Klems(_)));
        assert_eq!((*up, *thickness, *diffuse, *aperture), (Vec3::Z, 0.01, [[0.1, 0.2, 0.3], [0.0; 3], [0.0; 3]], false));
        assert_eq!(s.materials[0].material.type_name(), "BSDF");
        let Material::Bsdf { up, diffuse, aperture, .. } = &s.materials[1].material else { panic!() };
        // -rz 90 turns +y to −x.
        assert!((*up - Vec3::new(-2.0, 0.0, 0.0)).length() < 1e-6, "{up}");
        assert_eq!((diffuse[2], *aperture), ([0.2; 3], true));
    }

    #[test]
    fn bsdf_errors_name_the_line_and_what_is_wrong() {
        let saw = data("sawtooth.xml");
        let e = parse(&format!("void BSDF m\n6 0 {saw} ux uy uz blinds.cal\n0 0\n")).unwrap_err();
        assert_eq!(e, "t.rad:2: BSDF 'm': not supported yet: up vector from a function file ('ux' in 'blinds.cal'); give a number");
        let e = parse(&format!("void BSDF m\n6 thick {saw} 0 0 1 blinds.cal\n0 0\n")).unwrap_err();
        assert_eq!(e, "t.rad:2: BSDF 'm': not supported yet: thickness from a function file ('thick' in 'blinds.cal'); give a number");
        let e = parse(&format!("void BSDF m 6 0 {saw} 0 0 1 .\n0\n4 1 1 1 1\n")).unwrap_err();
        assert_eq!(e, "t.rad:1: BSDF 'm' needs 0, 3, 6 or 9 reals (front, back diffuse reflectance, diffuse transmittance), found 4");
        let e = parse(&format!("void BSDF m 6 0 {saw} 0 0 0 . 0 0\n")).unwrap_err();
        assert_eq!(e, "t.rad:1: BSDF 'm': the up vector is zero");
        let e = parse(&format!("void BSDF m 5 {saw} 0 0 1 . 0 0\n")).unwrap_err();
        assert!(e.starts_with("t.rad:1: BSDF 'm' needs at least 6 string arguments"), "{e}");
        let e = parse("void aBSDF m\n5 no_such.xml 0 0 1 .\n0 0\n").unwrap_err();
        assert!(e.starts_with("t.rad:2: aBSDF 'm': BSDF file: no_such.xml:0: cannot read:"), "{e}");
        let e = parse(&format!("void aBSDF m 5 {} 0 0 1 . 0 0\n", data("minimalBSDFt.xml"))).unwrap_err();
        assert!(e.starts_with("t.rad:1: aBSDF 'm': BSDF file: ") && e.ends_with("minimalBSDFt.xml:14: <DataDefinition> has no <IncidentDataStructure>"), "{e}");
    }
}
