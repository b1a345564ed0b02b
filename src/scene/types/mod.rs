//! The Radiance types the scene reader knows, as one table ([`TYPES`]): per
//! type its name, how many string, integer and real arguments it takes
//! (Radiance's three counted lists) and the builder that turns them into
//! the model (a [`Shape`], a [`Material`] or a sky pattern). The reader
//! ([`super::parser`]) reads the lists, checks their counts against the
//! entry (`file:line: type 'name' needs …, found …`) and hands them over;
//! supporting another type takes one entry here and its builder in a file.
//!
//! Files, one a family whose builders share code: `polygon.rs`, `sphere.rs`
//! (sphere, bubble), `cone.rs` (cone, cup, cylinder, tube, ring, as
//! Radiance's cone.c), `source.rs`, `plastic.rs` (plastic, metal, trans),
//! `aniso.rs` (plastic2, metal2, trans2, ashik2: oriented by functions),
//! `mirror.rs`, `glass.rs` (glass, dielectric, interface), `mist.rs`, `light.rs` (light, glow,
//! spotlight, illum), `antimatter.rs`, `func.rs` (brightfunc, colorfunc, texfunc, mixfunc),
//! `brtdfunc.rs` (BRTDfunc), `wgmdfunc.rs` (WGMDfunc), `prism.rs` (prism1, prism2),
//! `bsdf.rs` (BSDF, aBSDF: LBNL XML files), `data.rs` (brightdata,
//! colordata, colorpict, texdata, mixdata, mixpict), `text.rs`
//! (brighttext, colortext, mixtext),
//! `spectrum.rs` (spectrum, specfile, specdata, specfunc, specpict).

mod aniso;
mod brdf;
mod brtdfunc;
mod wgmdfunc;
mod antimatter;
mod bsdf;
mod cone;
mod data;
pub(super) mod func;
mod glass;
mod light;
mod mirror;
mod mist;
mod plastic;
mod polygon;
mod prism;
mod source;
mod spectrum;
mod sphere;
mod text;

use super::error::SceneError;
use super::lexer::Tok;
use super::model::{Material, MaterialId, Rgb, Shape};
use super::parser::{Prim, Source};
use super::modifier::{Coef, ModKind, ModifierId};
use super::xform::{SurfKind, Transform, XformCtx};
use glam::Vec3;

/// One Radiance type.
pub(super) struct TypeDef {
    pub name: &'static str,
    pub strings: Count,
    pub ints: Count,
    pub reals: Count,
    pub build: Build,
}

/// How a primitive of the type becomes part of the model.
pub(super) enum Build {
    /// A surface: its kind under `!xform` and its shape builder.
    Surface(SurfKind, ShapeFn),
    Material(MaterialType),
    /// A pattern, texture or mixture (a mixture of materials is a material).
    Pattern(PatternFn),
    /// `instance` and `mesh`: an octree or a mesh placed by a transform
    /// (the loader reads it, see `octree_scene.rs`).
    Instance,
}

/// Builds and checks a shape from its transformed reals and whether it is
/// inside out, with Radiance's rules (face.c, sphere.c, cone.c); an error
/// names the index of the offending real.
pub(super) type ShapeFn = fn(&[f64], bool) -> Result<Shape, (usize, String)>;

/// Builds a pattern, texture or mixture.
pub(super) type PatternFn = fn(&mut PatternArgs) -> Result<PatternBuilt, SceneError>;

/// What a modifier name in a string argument stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Named {
    Void,
    Material(MaterialId),
    Modifier(ModifierId),
}

/// A pattern as its builder sees it.
pub(super) struct PatternArgs<'a, 't> {
    pub p: &'a Prim<'t>,
    pub reals: &'a [f64],
    pub src: &'a Source,
    /// The folder of the file being read (function files are found there too).
    pub dir: &'a std::path::Path,
    pub ctx: &'a XformCtx,
    pub cal: &'a mut func::CalState,
    /// What a name means at this point of the scene (`lastmod`).
    pub named: &'a dyn Fn(&str) -> Option<Named>,
}

impl PatternArgs<'_, '_> {
    /// The modifier named by string `i` (a mixture's side).
    fn side(&self, i: usize) -> Result<Named, SceneError> {
        let t = &self.p.strings[i];
        (self.named)(t.text).ok_or_else(|| self.src.err(t.line, format!("{}: undefined modifier '{}'", self.p.desc(), super::parser::clip(t.text))))
    }
}

/// What a pattern builder makes.
pub(super) enum PatternBuilt {
    Modifier { kind: ModKind, to_local: Transform, to_world: Transform },
    /// A mixture of materials: a material, whose coefficient is a modifier.
    MaterialMix { fore: Option<MaterialId>, back: Option<MaterialId>, coef: ModKind, to_local: Transform, to_world: Transform },
}

impl PatternBuilt {
    fn modifier(kind: ModKind, to_local: Transform, to_world: Transform) -> PatternBuilt {
        PatternBuilt::Modifier { kind, to_local, to_world }
    }

    /// A mixture: of patterns if neither side is a material, else of
    /// materials (a pattern side then counts as void, as in Radiance).
    fn mixture(sides: [Named; 2], coef: Coef, to_local: Transform, to_world: Transform) -> PatternBuilt {
        let material = |n: Named| match n {
            Named::Material(m) => Some(m),
            _ => None,
        };
        let pattern = |n: Named| match n {
            Named::Modifier(m) => Some(m),
            _ => None,
        };
        if sides.iter().any(|n| matches!(n, Named::Material(_))) {
            PatternBuilt::MaterialMix { fore: material(sides[0]), back: material(sides[1]), coef: ModKind::Coefficient(coef), to_local, to_world }
        } else {
            PatternBuilt::modifier(ModKind::Mix { fore: pattern(sides[0]), back: pattern(sides[1]), coef }, to_local, to_world)
        }
    }
}

/// How a material type is built.
pub(super) struct MaterialType {
    /// What `!xform` does to its reals (as xform.c).
    pub transform: fn(&XformCtx, &mut [f64]),
    pub build: fn(&Args) -> Result<Material, SceneError>,
}

/// Reals that do not change under a transform.
const UNTRANSFORMED: fn(&XformCtx, &mut [f64]) = |_, _| {};

/// A material or pattern as its builder sees it.
pub(super) struct Args<'a, 't> {
    pub p: &'a Prim<'t>,
    /// The reals, transformed and in range.
    pub reals: &'a [f64],
    pub src: &'a Source,
    /// The material a modifier named in a string argument stands for.
    pub lookup: &'a dyn Fn(&Tok) -> Result<MaterialId, SceneError>,
    /// What a name means at this point of the scene (`lastmod`).
    pub named: &'a dyn Fn(&str) -> Option<Named>,
    /// The enclosing `!xform` (xform.c appends it to a function's transform).
    pub ctx: &'a XformCtx,
    /// The scene's function language and modifiers (a material's own
    /// functions, such as an orientation that varies, are read into them).
    pub cal: &'a std::cell::RefCell<func::CalState>,
    pub modifiers: &'a std::cell::RefCell<Vec<super::modifier::Modifier>>,
}

impl Args<'_, '_> {
    fn err(&self, line: usize, msg: impl Into<String>) -> SceneError {
        self.src.err(line, msg)
    }

    fn rgb(&self) -> Rgb {
        rgb(self.reals)
    }

    fn f(&self, i: usize) -> f32 {
        self.reals[i] as f32
    }
}

/// How many arguments one of the three lists takes, with what they are for
/// messages (empty: nothing to add).
#[derive(Clone, Copy, Debug)]
pub(super) enum Count {
    /// Any number: the builder checks them.
    Any,
    None(&'static str),
    Exactly(usize, &'static str),
    AtMost(usize, &'static str),
    AtLeast(usize, &'static str),
    Either(usize, usize, &'static str),
    /// A multiple of the first, at least the second (polygon vertices).
    Multiple(usize, usize),
}

/// The three argument lists of a primitive, for messages.
#[derive(Clone, Copy, Debug)]
pub(super) enum List {
    Strings,
    Integers,
    Reals,
}

impl List {
    /// What `n` arguments of the list are called ("1 string argument", "4 reals").
    fn noun(self, n: usize) -> &'static str {
        match (self, n == 1) {
            (List::Strings, true) => "string argument",
            (List::Strings, false) => "string arguments",
            (List::Integers, true) => "integer argument",
            (List::Integers, false) => "integer arguments",
            (List::Reals, true) => "real",
            (List::Reals, false) => "reals",
        }
    }
}

impl Count {
    fn allows(self, n: usize) -> bool {
        match self {
            Count::Any => true,
            Count::None(_) => n == 0,
            Count::Exactly(k, _) => n == k,
            Count::AtMost(k, _) => n <= k,
            Count::AtLeast(k, _) => n >= k,
            Count::Either(a, b, _) => n == a || n == b,
            Count::Multiple(m, min) => n >= min && n % m == 0,
        }
    }

    /// What is wrong with `n` arguments in `list`, if anything, e.g.
    /// `needs 4 reals (x y z radius), found 3`.
    pub fn check(self, list: List, n: usize) -> Option<String> {
        if self.allows(n) {
            return None;
        }
        let (rule, what) = match self {
            Count::Any => return None,
            Count::None(w) => (format!("takes no {}", list.noun(0)), w),
            Count::Exactly(k, w) => (format!("needs {k} {}", list.noun(k)), w),
            Count::AtMost(k, w) => (format!("takes at most {k} {}", list.noun(k)), w),
            Count::AtLeast(k, w) => (format!("needs at least {k} {}", list.noun(k)), w),
            Count::Either(a, b, w) => (format!("needs {a} or {b} {}", list.noun(b)), w),
            Count::Multiple(m, min) => (format!("needs a multiple of {m} {} (at least {min})", list.noun(0)), ""),
        };
        Some(if what.is_empty() {
            format!("{rule}, found {n}")
        } else {
            format!("{rule} ({what}), found {n}")
        })
    }
}

const NO_STRINGS: Count = Count::None("");
const NO_INTEGERS: Count = Count::None("no Radiance primitive does");

const fn surface(name: &'static str, reals: Count, kind: SurfKind, shape: ShapeFn) -> TypeDef {
    TypeDef { name, strings: NO_STRINGS, ints: NO_INTEGERS, reals, build: Build::Surface(kind, shape) }
}

const fn material(name: &'static str, strings: Count, reals: Count, m: MaterialType) -> TypeDef {
    TypeDef { name, strings, ints: NO_INTEGERS, reals, build: Build::Material(m) }
}

/// A pattern type: its builder checks the strings; reals go to its functions.
const fn pattern(name: &'static str, build: PatternFn) -> TypeDef {
    TypeDef { name, strings: Count::Any, ints: NO_INTEGERS, reals: Count::Any, build: Build::Pattern(build) }
}

/// Every type the reader builds.
pub(super) static TYPES: &[TypeDef] = &[
    surface("polygon", Count::Multiple(3, 9), SurfKind::Polygon, polygon::polygon),
    surface("sphere", Count::Exactly(4, "x y z radius"), SurfKind::Sphere, sphere::sphere),
    surface("bubble", Count::Exactly(4, "x y z radius"), SurfKind::Bubble, sphere::sphere),
    surface("ring", Count::Exactly(8, "center, normal, inner and outer radius"), SurfKind::Ring, cone::ring),
    surface("cylinder", Count::Exactly(7, "two end points and the radius"), SurfKind::Cylinder, cone::cylinder),
    surface("tube", Count::Exactly(7, "two end points and the radius"), SurfKind::Tube, cone::cylinder),
    surface("cone", Count::Exactly(8, "two end points and their radii"), SurfKind::Cone, cone::cone),
    surface("cup", Count::Exactly(8, "two end points and their radii"), SurfKind::Cup, cone::cone),
    surface("source", Count::Exactly(4, "direction x y z and angle"), SurfKind::Source, source::source),
    material("plastic", NO_STRINGS, Count::Exactly(5, "red green blue spec rough"), plastic::PLASTIC),
    material("metal", NO_STRINGS, Count::Exactly(5, "red green blue spec rough"), plastic::METAL),
    material("trans", NO_STRINGS, Count::Exactly(7, "red green blue spec rough trans tspec"), plastic::TRANS),
    material("plastic2", Count::AtLeast(4, "ux uy uz funcfile [transform]"), Count::Exactly(6, "red green blue spec urough vrough"), aniso::PLASTIC2),
    material("metal2", Count::AtLeast(4, "ux uy uz funcfile [transform]"), Count::Exactly(6, "red green blue spec urough vrough"), aniso::METAL2),
    material("trans2", Count::AtLeast(4, "ux uy uz funcfile [transform]"), Count::Exactly(8, "red green blue spec urough vrough trans tspec"), aniso::TRANS2),
    material("ashik2", Count::AtLeast(4, "ux uy uz funcfile [transform]"), Count::Exactly(8, "dred dgrn dblu sred sgrn sblu u-power v-power"), aniso::ASHIK2),
    material("plasfunc", Count::AtLeast(2, "func funcfile [transform]"), Count::AtLeast(4, "red green blue spec A5 .."), brdf::PLASFUNC),
    material("metfunc", Count::AtLeast(2, "func funcfile [transform]"), Count::AtLeast(4, "red green blue spec A5 .."), brdf::METFUNC),
    material("transfunc", Count::AtLeast(2, "func funcfile [transform]"), Count::AtLeast(6, "red green blue rspec trans tspec A7 .."), brdf::TRANSFUNC),
    material("plasdata", Count::AtLeast(4, "func datafile funcfile x1 .. xn [transform]"), Count::AtLeast(4, "red green blue spec A5 .."), brdf::PLASDATA),
    material("metdata", Count::AtLeast(4, "func datafile funcfile x1 .. xn [transform]"), Count::AtLeast(4, "red green blue spec A5 .."), brdf::METDATA),
    material("transdata", Count::AtLeast(4, "func datafile funcfile x1 .. xn [transform]"), Count::AtLeast(6, "red green blue rspec trans tspec A7 .."), brdf::TRANSDATA),
    material("BRTDfunc", Count::AtLeast(10, "rrefl grefl brefl rtrns gtrns btrns rbrtd gbrtd bbrtd funcfile [transform]"), Count::AtLeast(9, "rfdif gfdif bfdif rbdif gbdif bbdif rtdif gtdif btdif A10 .."), brtdfunc::BRTDFUNC),
    material("WGMDfunc", Count::AtLeast(13, "rs_mod rs rs_urough rs_vrough ts_mod ts ts_urough ts_vrough td_mod ux uy uz funcfile [transform]"), Count::AtLeast(9, "rfdif gfdif bfdif rbdif gbdif bbdif rtdif gtdif btdif A10 .."), wgmdfunc::WGMDFUNC),
    material("prism1", Count::AtLeast(5, "coef dx dy dz funcfile [transform]"), Count::Any, prism::PRISM1),
    material("prism2", Count::AtLeast(9, "coef1 dx1 dy1 dz1 coef2 dx2 dy2 dz2 funcfile [transform]"), Count::Any, prism::PRISM2),
    material("mirror", Count::AtMost(1, "the alternate material"), Count::Exactly(3, "red green blue"), mirror::MIRROR),
    material("glass", NO_STRINGS, Count::Either(3, 4, "red green blue [index]"), glass::GLASS),
    material("dielectric", NO_STRINGS, Count::Exactly(5, "red green blue index hartmann"), glass::DIELECTRIC),
    material("interface", NO_STRINGS, Count::Exactly(8, "r1 g1 b1 n1 r2 g2 b2 n2"), glass::INTERFACE),
    material("mist", Count::Any, Count::AtMost(7, "extinction, albedo and eccentricity"), mist::MIST),
    material("light", NO_STRINGS, Count::Exactly(3, "red green blue"), light::LIGHT),
    material("glow", NO_STRINGS, Count::Exactly(4, "red green blue maxrad"), light::GLOW),
    material("spotlight", NO_STRINGS, Count::Exactly(7, "red green blue angle xdir ydir zdir"), light::SPOTLIGHT),
    material("illum", Count::AtMost(1, "the alternate material"), Count::Exactly(3, "red green blue"), light::ILLUM),
    material("BSDF", Count::AtLeast(6, "thick BSDFfile ux uy uz funcfile [transform]"), Count::Any, bsdf::BSDF),
    material("aBSDF", Count::AtLeast(5, "BSDFfile ux uy uz funcfile [transform]"), Count::Any, bsdf::ABSDF),
    material("antimatter", Count::AtLeast(1, "the modifiers it cancels"), Count::Exactly(0, "none"), antimatter::ANTIMATTER),
    TypeDef { name: "instance", strings: Count::AtLeast(1, "the octree, then its transform"), ints: NO_INTEGERS, reals: Count::Exactly(0, "none"), build: Build::Instance },
    TypeDef { name: "mesh", strings: Count::AtLeast(1, "the .rtm or .obj file, then its transform"), ints: NO_INTEGERS, reals: Count::Exactly(0, "none"), build: Build::Instance },
    pattern("brightfunc", func::brightfunc),
    pattern("colorfunc", func::colorfunc),
    pattern("texfunc", func::texfunc),
    pattern("mixfunc", func::mixfunc),
    pattern("brightdata", data::brightdata),
    pattern("colordata", data::colordata),
    pattern("colorpict", data::colorpict),
    pattern("texdata", data::texdata),
    pattern("mixdata", data::mixdata),
    pattern("mixpict", data::mixpict),
    pattern("brighttext", text::brighttext),
    pattern("colortext", text::colortext),
    pattern("mixtext", text::mixtext),
    pattern("spectrum", spectrum::spectrum),
    pattern("specfile", spectrum::specfile),
    pattern("specdata", spectrum::specdata),
    pattern("specfunc", spectrum::specfunc),
    pattern("specpict", spectrum::specpict),
];

/// Radiance types (otypes.h) that are recognised but not handled yet.
pub(super) const UNSUPPORTED: &[&str] = &[
];

/// The entry of type `name`.
pub(super) fn find(name: &str) -> Option<&'static TypeDef> {
    TYPES.iter().find(|t| t.name == name)
}

/// Radiance's tolerance for zero radii (`FTINY`).
const FTINY: f64 = 1e-6;

fn v3(r: &[f64]) -> Vec3 {
    Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32)
}

fn rgb(r: &[f64]) -> Rgb {
    [r[0] as f32, r[1] as f32, r[2] as f32]
}

fn sub(a: &[f64], b: &[f64]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Unit vector, or `None` for a zero vector.
fn unit(v: [f64; 3]) -> Option<Vec3> {
    let l = norm(v);
    (l > 0.0).then(|| v3(&[v[0] / l, v[1] / l, v[2] / l]))
}

/// The radius in real `i` and whether the surface is inside out: a negative
/// radius turns it (sphere.c, cone.c), a zero one is an error.
fn signed_radius(r: &[f64], i: usize, inward: bool) -> Result<(f32, bool), (usize, String)> {
    let radius = r[i];
    if radius < -FTINY {
        Ok((-radius as f32, !inward))
    } else if radius <= FTINY {
        Err((i, format!("has zero radius ({radius})")))
    } else {
        Ok((radius as f32, inward))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parser::{parse_str, LoadOptions};
    use crate::scene::Scene;
    use glam::Vec3;

    pub fn parse(s: &str) -> Result<Scene, String> {
        parse_str(s, "t.rad", &LoadOptions::default()).map_err(|e| e.to_string())
    }

    /// The shape of `void <s>`, or the error.
    pub fn shape(s: &str) -> Result<Shape, String> {
        parse(&format!("void {s}")).map(|sc| sc.surfaces[0].shape.clone())
    }

    #[test]
    fn every_supported_type_parses() {
        let s = parse(
            "void plastic p 0 0 5 .1 .2 .3 .04 .05\n\
             void metal m 0 0 5 1 1 1 .9 0\n\
             void trans t 0 0 7 .5 .5 .5 0 0 .6 .2\n\
             void mirror mi 0 0 3 .9 .9 .9\n\
             void glass g3 0 0 3 .96 .96 .96\n\
             void glass g4 0 0 4 .96 .96 .96 1.4\n\
             void dielectric d 0 0 5 .9 .9 .9 1.33 0\n\
             void light l 0 0 3 100 100 100\n\
             void glow gl 0 0 4 1 2 3 -1\n\
             void spotlight sp 0 0 7 5 5 5 30 0 0 -2\n\
             void illum il 1 g3 0 3 1 1 1\n\
             void illum il0 0 0 3 1 1 1\n\
             void antimatter am 2 void p 0 0\n\
             p polygon tri 0 0 9 0 0 0 1 0 0 0 1 0\n\
             p sphere s 0 0 4 1 2 3 .5\n\
             p bubble b 0 0 4 1 2 3 .5\n\
             p ring r 0 0 8 0 0 0 0 0 2 1 .5\n\
             p cylinder c 0 0 7 0 0 0 0 0 1 .25\n\
             p tube tu 0 0 7 0 0 0 0 0 1 .25\n\
             p cone co 0 0 8 0 0 0 0 0 1 .5 0\n\
             p cup cu 0 0 8 0 0 0 0 0 1 .5 .25\n\
             void source sun 0 0 4 0 0 2 .5\n",
        )
        .unwrap();
        let mats: Vec<_> = s.materials.iter().map(|m| m.material.clone()).collect();
        assert_eq!(
            mats,
            vec![
                Material::Plastic {
                    color: [0.1, 0.2, 0.3],
                    spec: 0.04,
                    rough: 0.05
                },
                Material::Metal {
                    color: [1.0; 3],
                    spec: 0.9,
                    rough: 0.0
                },
                Material::Trans {
                    color: [0.5; 3],
                    spec: 0.0,
                    rough: 0.0,
                    trans: 0.6,
                    tspec: 0.2
                },
                Material::Mirror { color: [0.9; 3], alternate: crate::scene::model::MirrorAlternate::Absent },
                Material::Glass {
                    color: [0.96; 3],
                    n: 1.52
                },
                Material::Glass {
                    color: [0.96; 3],
                    n: 1.4
                },
                Material::Dielectric {
                    color: [0.9; 3],
                    n: 1.33,
                    hartmann: 0.0
                },
                Material::Light { color: [100.0; 3] },
                Material::Glow {
                    color: [1.0, 2.0, 3.0],
                    max_rad: -1.0
                },
                Material::Spotlight {
                    color: [5.0; 3],
                    angle: 30.0,
                    dir: Vec3::new(0.0, 0.0, -2.0)
                },
                Material::Illum {
                    color: [1.0; 3],
                    alternate: Some(4)
                },
                Material::Illum {
                    color: [1.0; 3],
                    alternate: None
                },
                Material::Antimatter { cancels: vec![0] },
            ]
        );
        let shapes: Vec<_> = s.surfaces.iter().map(|s| s.shape.clone()).collect();
        let z = Vec3::ZERO;
        assert_eq!(
            shapes,
            vec![
                Shape::Polygon {
                    vertices: vec![z, Vec3::X, Vec3::Y]
                },
                Shape::Sphere {
                    center: Vec3::new(1.0, 2.0, 3.0),
                    radius: 0.5,
                    inward: false
                },
                Shape::Sphere {
                    center: Vec3::new(1.0, 2.0, 3.0),
                    radius: 0.5,
                    inward: true
                },
                Shape::Ring {
                    center: z,
                    normal: Vec3::Z,
                    r0: 0.5,
                    r1: 1.0
                },
                Shape::Cylinder {
                    p0: z,
                    p1: Vec3::Z,
                    radius: 0.25,
                    inward: false
                },
                Shape::Cylinder {
                    p0: z,
                    p1: Vec3::Z,
                    radius: 0.25,
                    inward: true
                },
                Shape::Cone {
                    p0: z,
                    p1: Vec3::Z,
                    r0: 0.5,
                    r1: 0.0,
                    inward: false
                },
                Shape::Cone {
                    p0: z,
                    p1: Vec3::Z,
                    r0: 0.5,
                    r1: 0.25,
                    inward: true
                },
                Shape::Source {
                    dir: Vec3::Z,
                    angle: 0.5
                },
            ]
        );
        assert_eq!(s.surfaces[0].material, Some(0));
        assert_eq!(s.surfaces[8].material, None);
        assert_eq!(s.surfaces[3].loc.line, 17);
    }

    #[test]
    fn names_are_unique_and_not_also_unsupported() {
        for (i, t) in TYPES.iter().enumerate() {
            assert!(TYPES[..i].iter().all(|u| u.name != t.name), "{} twice", t.name);
            assert!(!UNSUPPORTED.contains(&t.name) && t.name != "alias", "{}", t.name);
            assert!(std::ptr::eq(find(t.name).unwrap(), t));
        }
    }

    #[test]
    fn count_messages() {
        assert_eq!(NO_STRINGS.check(List::Strings, 1).unwrap(), "takes no string arguments, found 1");
        assert_eq!(
            NO_INTEGERS.check(List::Integers, 3).unwrap(),
            "takes no integer arguments (no Radiance primitive does), found 3"
        );
        assert_eq!(
            Count::AtLeast(1, "the modifiers it cancels").check(List::Strings, 0).unwrap(),
            "needs at least 1 string argument (the modifiers it cancels), found 0"
        );
        assert_eq!(Count::Exactly(0, "none").check(List::Reals, 2).unwrap(), "needs 0 reals (none), found 2");
        assert_eq!(Count::Multiple(3, 9).check(List::Reals, 6).unwrap(), "needs a multiple of 3 reals (at least 9), found 6");
        assert!(Count::Multiple(3, 9).check(List::Reals, 12).is_none());
        assert!(Count::Either(3, 4, "").check(List::Reals, 4).is_none() && Count::Any.check(List::Reals, 7).is_none());
    }
}
