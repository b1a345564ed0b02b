//! `glass` (thin glass; index 1.52 unless given), `dielectric` (an
//! interface to a medium, whose transmission per unit length changes with
//! the scale of a transform) and `interface` (between two media: `r1 g1 b1
//! n1` inside, `r2 g2 b2 n2` outside, both transmissions scaled so).

use super::{Args, MaterialType, UNTRANSFORMED};
use crate::scene::error::SceneError;
use crate::scene::model::Material;

pub(super) const GLASS: MaterialType = MaterialType { transform: UNTRANSFORMED, build: glass };
pub(super) const DIELECTRIC: MaterialType = MaterialType {
    transform: |ctx, r| {
        for t in &mut r[..3] {
            *t = ctx.transmission(*t);
        }
    },
    build: dielectric,
};

pub(super) const INTERFACE: MaterialType = MaterialType {
    transform: |ctx, r| {
        for i in [0, 1, 2, 4, 5, 6] {
            r[i] = ctx.transmission(r[i]);
        }
    },
   
    build: interface,
};

fn interface(a: &Args) -> Result<Material, SceneError> {
    let r = a.reals;
    if r[3] <= 0.0 || r[7] <= 0.0 {
        return Err(a.err(a.p.m.line, format!("{}: the indices must be positive, found {} and {}", a.p.desc(), r[3], r[7])));
    }
    Ok(Material::Interface { color: [a.rgb(), super::rgb(&r[4..])], n: [a.f(3), a.f(7)] })
}

fn glass(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Glass {
        color: a.rgb(),
        n: a.reals.get(3).map_or(1.52, |&n| n as f32),
    })
}

fn dielectric(a: &Args) -> Result<Material, SceneError> {
    Ok(Material::Dielectric {
        color: a.rgb(),
        n: a.f(3),
        hartmann: a.f(4),
    })
}
