//! `brightfunc`, for the sky functions of `skybright.cal` and `perezlum.cal`
//! only (decoded by [`SkyFunc`]). Under `!xform` the sun direction turns
//! with the scene; a transform that tilts the z axis would change the
//! sky's zenith and is refused.

use super::{norm, Args};
use crate::scene::error::SceneError;
use crate::scene::parser::clip;
use crate::scene::sky::SkyFunc;
use crate::scene::xform::XformCtx;

pub(super) fn brightfunc(a: &Args, ctx: &XformCtx) -> Result<SkyFunc, SceneError> {
    let p = a.p;
    let strings: Vec<String> = p.strings.iter().map(|t| t.text.to_string()).collect();
    if let Some(file) = strings.get(1) {
        let base = file.rsplit(['/', '\\']).next().unwrap_or(file);
        if base != "skybright.cal" && base != "perezlum.cal" {
            return Err(a.err(
                p.strings[1].line,
                format!(
                    "{} uses '{}': only skybright.cal and perezlum.cal are supported (no general .cal interpreter yet)",
                    p.desc(),
                    clip(file)
                ),
            ));
        }
    }
    let mut f = SkyFunc::from_brightfunc(&strings, a.reals)
        .map_err(|e| a.err(p.m.line, format!("{}: {e}", p.desc())))?;
    let mut z = [0.0, 0.0, 1.0];
    ctx.vector(&mut z);
    let zn = norm(z);
    if zn <= 0.0 || (z[2] / zn - 1.0).abs() > 1e-6 {
        return Err(a.err(
            p.m.line,
            format!("{}: a transform that tilts the z axis is not supported on sky functions (rotate about z only)", p.desc()),
        ));
    }
    let sun = match &mut f {
        SkyFunc::Skybright { sun, .. } | SkyFunc::Perezlum { sun, .. } => sun,
    };
    let mut v = sun.to_array();
    ctx.vector(&mut v);
    let len = norm(v);
    if len > 0.0 {
        *sun = glam::DVec3::from_array(v) / len;
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use crate::scene::parser::{load_files, LoadOptions};
    use crate::scene::sky;

    #[test]
    fn sky_patterns_turn_with_xform_about_z_only() {
        let dir = std::env::temp_dir().join(format!("slowlight-sky-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("sky.rad"), "void brightfunc f 2 skybr skybright.cal 0 7 1 10 2 1 1 0 0\nf glow g 0 0 4 1 1 1 0\n").unwrap();
        let main = dir.join("main.rad");
        std::fs::write(&main, "!xform -rz 90 sky.rad\n").unwrap();
        let s = load_files(&[&main], &LoadOptions::default()).unwrap();
        let Some(sky::SkyFunc::Skybright { sun, .. }) = &s.materials[0].pattern else { panic!() };
        assert!((sun.y - 1.0).abs() < 1e-9 && sun.x.abs() < 1e-9, "{sun}");
        std::fs::write(&main, "!xform -rx 10 sky.rad\n").unwrap();
        let e = load_files(&[&main], &LoadOptions::default()).unwrap_err().to_string();
        assert!(e.contains("tilts the z axis"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
