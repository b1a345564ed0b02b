//! Patterns, textures and mixtures: Radiance's modifiers that are not
//! materials. A material names the head of its chain
//! ([`super::NamedMaterial::modifier`]); each link names the one it is
//! itself modified by (`next`), down to `void`. Where a ray meets the
//! surface, every link applies: patterns multiply the material's colour,
//! textures add to its normal, and a mixture blends what its two sides
//! give (Radiance's raytexture and raymixture; the shading stage
//! evaluates them, see `shading::patterns`).
//!
//! Function-language modifiers keep handles into the scene's one
//! [`super::cal::Program`] ([`super::Scene::cal`]); their frame is the
//! transform written after their file argument, composed with the
//! `!xform` they were read under (as Radiance's xform appends it).

use super::cal::{ExprHandle, FnHandle};
use super::data::DataArray;
use super::font::{Text, TextPattern};
use super::model::{Location, Rgb};
use super::picture::Picture;
use super::sky::SkyFunc;
use super::xform::Transform;
use std::sync::Arc;

/// Index into [`super::Scene::modifiers`].
pub type ModifierId = u32;

/// One pattern, texture or mixture.
#[derive(Clone, Debug, PartialEq)]
pub struct Modifier {
    pub name: String,
    pub kind: ModKind,
    /// The modifier this one is modified by (`None`: void).
    pub next: Option<ModifierId>,
    /// World to the modifier's frame (what its ray channels see).
    pub to_local: Transform,
    /// The modifier's frame to world (turns a texture's perturbation).
    pub to_world: Transform,
    /// Its real arguments (`arg(n)`, `A1` …).
    pub args: Arc<[f64]>,
    pub loc: Location,
}

/// What a modifier computes.
#[derive(Clone, Debug, PartialEq)]
pub enum ModKind {
    /// `brightfunc` of `skybright.cal` or `perezlum.cal`, evaluated natively
    /// (the photon tracer samples it exactly).
    Sky(SkyFunc),
    /// `brightfunc`: a grey factor.
    Brightfunc(ExprHandle),
    /// `colorfunc`: a factor per channel.
    Colorfunc([ExprHandle; 3]),
    /// `texfunc`: a perturbation added to the surface normal.
    Texfunc([ExprHandle; 3]),
    /// `texdata`: a perturbation added to the surface normal, from three
    /// arrays (x, y, z) interpolated at coordinates given by expressions,
    /// component k being `funcs[k](dx, dy, dz)`.
    Texdata(Box<DataMod>),
    /// `mixfunc`, `mixdata`, `mixpict` or `mixtext` of two patterns or
    /// textures (`None`: void): the sides' results blended by the
    /// coefficient (clipped to [0, 1]).
    Mix { fore: Option<ModifierId>, back: Option<ModifierId>, coef: Coef },
    /// The coefficient of such a mixture between materials (the material
    /// is [`super::Material::Mix`]).
    Coefficient(Coef),
    /// The orientation vector `ux uy uz` of plastic2, metal2, trans2 or
    /// ashik2 where it varies over the surface (the modifier is named after
    /// the material; it is not a link of a chain).
    Orientation([ExprHandle; 3]),
    /// The reflectance function of plasfunc, metfunc or transfunc (named
    /// after the material; not a link of a chain), called with `nargs` of
    /// the light direction's x y z and the source solid angle.
    Brdf { f: super::cal::FnHandle, nargs: u32 },
    /// The expressions and functions of BRTDfunc, WGMDfunc, prism1,
    /// prism2 and the *data materials (named after the material; not a link
    /// of a chain; `shading::patterns::material` evaluates them).
    Material(Box<MaterialFuncs>),
    /// `brightdata`, `colordata`, `colorpict`: data interpolated at
    /// coordinates given by expressions, then passed through functions.
    Data(Box<DataMod>),
    /// `brighttext`, `colortext` (`ty`): one colour inside the glyphs,
    /// another outside (the point seen in world coordinates).
    Text { ty: &'static str, pattern: Arc<TextPattern> },
    /// `spectrum`, `specfile` (`ty`): a constant colour factor.
    Constant { ty: &'static str, rgb: Rgb },
    /// `specdata`: a spectrum interpolated from data whose last axis is
    /// the wavelength, at coordinates given by expressions, each sample
    /// through `func(value, wavelength)`.
    Specdata(Box<DataMod>),
    /// `specpict`: a hyperspectral picture's spectrum at (u, v), each
    /// sample through `func(value, wavelength)`.
    Specpict(Box<DataMod>),
    /// `specfunc`: `func(wavelength)` sampled over `wl` (nm).
    Specfunc { func: FuncRef, wl: [f64; 2] },
}

/// A data pattern's data, coordinates and functions.
#[derive(Clone, Debug, PartialEq)]
pub struct DataMod {
    pub source: DataSource,
    /// One expression per dimension (for a picture: u, then v).
    pub coords: Vec<ExprHandle>,
    /// The function applied to the value (`brightdata`) or one per channel.
    pub funcs: Vec<FuncRef>,
}

/// A mixture's coefficient, by type.
#[derive(Clone, Debug, PartialEq)]
pub enum Coef {
    /// `mixfunc`: an expression.
    Expr(ExprHandle),
    /// `mixdata` (one array, `funcs[0](value)`) or `mixpict` (a picture,
    /// `funcs[0](r, g, b)`).
    Data(Box<DataMod>),
    /// `mixtext`: 1 inside the glyphs (the foreground), else 0 (the point
    /// seen in world coordinates).
    Text(Arc<Text>),
}

impl Coef {
    pub fn type_name(&self) -> &'static str {
        match self {
            Coef::Expr(_) => "mixfunc",
            Coef::Data(d) if matches!(d.source, DataSource::Picture(_)) => "mixpict",
            Coef::Data(_) => "mixdata",
            Coef::Text(_) => "mixtext",
        }
    }

    /// Its coordinate or coefficient expressions.
    fn exprs(&self) -> &[ExprHandle] {
        match self {
            Coef::Expr(e) => std::slice::from_ref(e),
            Coef::Data(d) => &d.coords,
            Coef::Text(_) => &[],
        }
    }
}

/// A material's expressions and functions, by position as its type lists them.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialFuncs {
    /// The material type, for messages.
    pub ty: &'static str,
    pub exprs: Vec<ExprHandle>,
    /// Functions with their number of parameters (`None`: none given, as
    /// BRTDfunc's `0`).
    pub funcs: Vec<Option<(FnHandle, u32)>>,
    /// The data of plasdata, metdata and transdata.
    pub data: Option<Arc<DataArray>>,
}

/// Where a data pattern's values come from.
#[derive(Clone, Debug, PartialEq)]
pub enum DataSource {
    /// One array (`brightdata`) or one per channel (`colordata`).
    Arrays(Vec<Arc<DataArray>>),
    /// `colorpict`.
    Picture(Arc<Picture>),
}

/// A function named in a string argument, resolved once the scene's
/// program is complete ([`resolve`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FuncRef {
    pub name: String,
    /// The context of the pattern's file, where the name is looked up.
    pub ctx: String,
    pub handle: Option<FnHandle>,
    /// Its number of parameters (library functions count as 1).
    pub nparams: u32,
}

/// Finds the functions a modifier names in the finished program.
pub fn resolve(m: &mut Modifier, prog: &super::cal::Program) -> Result<(), String> {
    let funcs = match &mut m.kind {
        ModKind::Data(d) | ModKind::Specdata(d) | ModKind::Specpict(d) | ModKind::Texdata(d) => &mut d.funcs[..],
        ModKind::Mix { coef: Coef::Data(d), .. } | ModKind::Coefficient(Coef::Data(d)) => &mut d.funcs[..],
        ModKind::Specfunc { func, .. } => std::slice::from_mut(func),
        _ => return Ok(()),
    };
    for f in funcs {
        let h = prog.function(&f.name, &f.ctx).ok_or_else(|| format!("undefined function '{}'", f.name))?;
        f.handle = Some(h);
        f.nparams = prog.nparams(h).unwrap_or(1);
    }
    Ok(())
}

impl ModKind {
    pub fn type_name(&self) -> &'static str {
        match self {
            ModKind::Sky(_) | ModKind::Brightfunc(_) => "brightfunc",
            ModKind::Colorfunc(_) => "colorfunc",
            ModKind::Texfunc(_) => "texfunc",
            ModKind::Texdata(_) => "texdata",
            ModKind::Mix { coef, .. } | ModKind::Coefficient(coef) => coef.type_name(),
            ModKind::Orientation(_) => "orientation of",
            ModKind::Data(d) => match (&d.source, d.funcs.len()) {
                (DataSource::Picture(_), _) => "colorpict",
                (_, 1) => "brightdata",
                _ => "colordata",
            },
            ModKind::Text { ty, .. } | ModKind::Constant { ty, .. } => ty,
            ModKind::Specdata(_) => "specdata",
            ModKind::Specpict(_) => "specpict",
            ModKind::Specfunc { .. } => "specfunc",
            ModKind::Brdf { .. } => "reflectance function of",
            ModKind::Material(m) => m.ty,
        }
    }
}

/// Evaluates a function modifier's expressions once on a plain ray (an
/// error is one that rendering would meet).
pub fn try_once(m: &Modifier, ev: &mut super::cal::Evaluator) -> Result<(), super::cal::EvalError> {
    let exprs: &[ExprHandle] = match &m.kind {
        ModKind::Sky(_) | ModKind::Brdf { .. } | ModKind::Text { .. } | ModKind::Constant { .. } | ModKind::Specfunc { .. } => &[],
        ModKind::Data(d) | ModKind::Specdata(d) | ModKind::Specpict(d) | ModKind::Texdata(d) => &d.coords,
        ModKind::Material(m) => &m.exprs,
        ModKind::Coefficient(c) | ModKind::Mix { coef: c, .. } => c.exprs(),
        ModKind::Brightfunc(e) => std::slice::from_ref(e),
        ModKind::Colorfunc(e) | ModKind::Texfunc(e) | ModKind::Orientation(e) => e,
    };
    ev.set_ray(&super::cal::RayState { d: [0.0, 0.0, -1.0], n: [0.0, 0.0, 1.0], rdot: 1.0, args: &m.args, ..Default::default() });
    exprs.iter().try_for_each(|&e| ev.expr(e).map(|_| ()))
}

/// The inverse of a transform (affine, aspect-preserving), with the scale
/// inverted.
pub fn inverse(t: &Transform) -> Transform {
    let g = glam::DMat4::from_cols_array_2d(&t.m).inverse();
    Transform { m: g.to_cols_array_2d(), sca: 1.0 / t.sca }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::xform::parse_transform;

    #[test]
    fn inverse_undoes_a_transform() {
        let args: Vec<String> = "-s 2 -rz 30 -t 1 2 3".split(' ').map(String::from).collect();
        let (t, n) = parse_transform(&args).unwrap();
        assert_eq!(n, args.len());
        let inv = inverse(&t);
        let p = [0.3, -1.5, 2.0];
        let q = inv.point(t.point(p));
        for k in 0..3 {
            assert!((q[k] - p[k]).abs() < 1e-12, "{q:?}");
        }
        assert!((inv.sca - 0.5).abs() < 1e-15);
        // Scaled by 2 then moved by (1, 2, 3): the origin lands at (1, 2, 3).
        assert_eq!(inv.point([1.0, 2.0, 3.0]).map(|x| (x * 1e9).round() / 1e9), [0.0, 0.0, 0.0]);
    }
}
