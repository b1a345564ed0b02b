//! Shading: what a surface does to light where a ray meets it, in
//! Radiance's definitions, for photons, eye paths and the preview alike.
//!
//! [`Shading`] is built once from a scene and owns what it needs. Every
//! integrator makes one call per hit, [`Shading::at`], and gets a
//! [`Shaded`]: transparent (antimatter: the ray goes on), an emitter with
//! its radiance, an `illum`, or a surface with its [`Bsdf`]. The Bsdf
//! makes every scattering decision: [`Bsdf::sample`] for the transport mode
//! of the [`Context`] (Mitsuba's radiance/importance, plus the preview),
//! [`Bsdf::eval`], and the diffuse parts photon storage and gathering need.
//! Rays that leave the scene see the distant sources through
//! [`Shading::escaped`], where their patterns are evaluated.
//!
//! As in Radiance, the modifier chain gives a colour factor and a normal
//! perturbation ([`patterns::Chains`]) and the material builds its lobes
//! from them at the hit; materials without a chain keep lobes built once.
//! A `mixfunc` between materials picks one side per ray with the
//! probability its coefficient gives (Radiance blends both; the choice is
//! unbiased and made from the hit, so it is the same at any thread count).
//!
//! | file | material or part |
//! |---|---|
//! | `plastic.rs` | `plastic`, `metal` |
//! | `trans.rs` | `trans` |
//! | `mirror.rs` | `mirror` |
//! | `glass.rs` | `glass` (thin sheet) |
//! | `dielectric.rs` | `dielectric` |
//! | `interface.rs` | `interface` (two dielectrics) |
//! | `aniso.rs` | `plastic2`, `metal2`, `trans2` (anisotropic Ward) |
//! | `ashikhmin.rs` | `ashik2` |
//! | `funcmat.rs` | `plasfunc`, `metfunc`, `transfunc` |
//! | `brtdfunc.rs` | `BRTDfunc` |
//! | `wgmdfunc.rs` | `WGMDfunc` |
//! | `prism.rs` | `prism1`, `prism2` |
//! | `bsdf/` | `BSDF`, `aBSDF` (LBNL BSDF files: Klems matrices, tensor trees) |
//! | `emitters.rs` | `light`, `glow`, `spotlight` |
//! | `lobes.rs` | the four-lobe surface of plastic, metal, trans and mirror |
//! | `lambert.rs`, `ward.rs`, `fresnel.rs` | Lambertian and Ward lobes, Fresnel and Snell |
//! | `patterns/` | the modifier chain: patterns, textures, mixtures |
//!
//! A `mirror` with an alternate material shows the one or the other by
//! the ray's [`RayKind`], as m_mirror.c does. An `illum` is a secondary
//! source (source.c's rules): eye rays see its alternate material (clear
//! without one), and so do the unscattered light of a `light`, `spotlight`
//! or `source` of `light` (the sun) and the shadow rays aimed at one;
//! everything else stops there (the illum stands for it: photons of glows
//! and of other illums, scattered photons, gather rays, shadow rays aimed
//! at a glow or an illum). [`Shaded::Illum`] leaves that choice to the
//! integrator, and [`Shading::alternate`] gives what passes it. Its own
//! light, with its distribution, is a local source
//! (`photons::emitter`); `antimatter` and `mist` (its medium ignored) are transparent (what
//! antimatter cancels, the accelerator hides: `geometry::clip`).

pub mod aniso;
pub mod ashikhmin;
pub mod brtdfunc;
pub mod bsdf;
pub mod dielectric;
pub mod emitters;
pub mod fresnel;
pub mod funcmat;
pub mod glass;
pub mod interface;
pub mod lambert;
pub mod lobes;
pub mod mirror;
pub mod patterns;
pub mod plastic;
pub mod prism;
pub mod trans;
pub mod ward;
pub mod wgmdfunc;

#[cfg(test)]
mod tests;

use crate::base::sampling::Rng;
use crate::geometry::{Hit, Ray};
use crate::scene::{Material, MirrorAlternate, ModifierId, Orient, Rgb, Scene, Shape};
use dielectric::{Dielectric, Smooth};
use emitters::Emitter;
use glam::{Vec2, Vec3};
use glass::Glass;
use lobes::Lobes;
use patterns::{Chains, Modified, PatternContext};
use std::sync::Arc;

/// The mean of the three channels (the albedo lobes are picked by).
pub fn mean(c: Rgb) -> f32 {
    (c[0] + c[1] + c[2]) / 3.0
}

fn scale(c: Rgb, k: f32) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

/// Russian roulette: the index `u` in [0, 1) falls on among probabilities
/// `p` (summing to at most 1), `None` past them (absorbed).
fn roulette(p: &[f32], mut u: f32) -> Option<usize> {
    p.iter().position(|&q| {
        let hit = q > 0.0 && u < q;
        u -= q.max(0.0);
        hit
    })
}

/// Which way light is carried along the path being sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Photons: every lobe by Russian roulette, absorption ends the path.
    Importance,
    /// Eye paths: one specular lobe (the photon map stands for the diffuse ones).
    Radiance,
    /// The preview: deterministic mirror reflection, straight through glass.
    Preview,
}

/// Which rays a surface is seen by, where that matters: a `mirror` with an
/// alternate material (m_mirror.c). Radiance shows the alternate to the rays
/// with no diffuse (ambient) or rough specular sample in their history and
/// to rays that meet the mirror's back; the mirror to the others, unless
/// the alternate is one of its transparent types (trans, trans2, glass,
/// dielectric, interface, mist, aBSDF), which all of them see. A `void`
/// alternate is seen through. Shadow rays take the view of the point they
/// leave (frames' and points' are eye rays' even past a rough sample, where
/// Radiance's would be indirect: only a `void` alternate tells them apart),
/// and a mirror that shows itself stops them (slowlight has no virtual
/// sources: the light it redirects comes by photons).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    /// Eye rays and their continuations through delta lobes (mirrors, glass,
    /// straight through), the preview, and the shadow rays of frames and points.
    Eye,
    /// Photons, gather rays and their shadow rays, eye paths past a rough
    /// specular sample. Photons stand for Radiance's ambient rays and virtual
    /// sources: they reflect by the mirror's front, and see the alternate
    /// behind it as ambient rays do (pmapmat.c would absorb them there).
    Indirect,
}

/// Aims a photon's diffuse reflection (photon ports): from three uniform
/// numbers, the direction and a weight factor (0: absorbed), or `None` to
/// sample the lobe as usual.
pub type Guide<'a> = &'a dyn Fn([f32; 3]) -> Option<(Vec3, f32)>;

/// How [`Bsdf::sample`] is asked.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    pub mode: Mode,
    /// Photons only: aims diffuse reflections.
    pub guide: Option<Guide<'a>>,
}

impl Context<'_> {
    pub fn new(mode: Mode) -> Self {
        Context { mode, guide: None }
    }
}

/// The lobe a sample came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    DiffuseReflection,
    DiffuseTransmission,
    /// Ward, mirror, Fresnel reflection.
    SpecularReflection,
    /// Straight through (trans, glass) or refracted (dielectric).
    SpecularTransmission,
}

impl Lobe {
    /// True if the ray goes to the other side of the surface.
    pub fn transmits(self) -> bool {
        matches!(self, Lobe::DiffuseTransmission | Lobe::SpecularTransmission)
    }
}

/// One sampled scattering event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub dir: Vec3,
    /// Throughput factor per channel, still to be divided by `prob`.
    pub weight: Rgb,
    /// Probability of the discrete choice made, where it is not already in `weight` (else 1).
    pub prob: f32,
    pub lobe: Lobe,
    /// A delta lobe (mirror, straight through, Fresnel): not in [`Bsdf::eval`].
    pub delta: bool,
    /// Index of the medium the ray now travels in, when it refracted into one.
    pub medium: Option<f32>,
}

impl Sample {
    /// The throughput `t` after this event.
    #[inline]
    pub fn apply(&self, t: Rgb) -> Rgb {
        // x / 1 is x: most samples skip the three divisions.
        if self.prob == 1.0 {
            return [0, 1, 2].map(|c| t[c] * self.weight[c]);
        }
        [0, 1, 2].map(|c| t[c] * self.weight[c] / self.prob)
    }
}

/// How a material scatters.
#[derive(Clone, Debug, PartialEq)]
enum Scatterer {
    Lobes(Lobes),
    Glass(Glass),
    Dielectric(Dielectric),
    Interface(interface::Interface),
    /// With the orientation modifier, where it varies over the surface.
    Aniso(aniso::Aniso, Option<ModifierId>),
    Ashikhmin(ashikhmin::Ashikhmin, Option<ModifierId>),
    /// Shared by every surface of the material.
    Bsdf(Arc<bsdf::BsdfMaterial>),
    Func(funcmat::FuncBrdf),
    Brtd(brtdfunc::Brtd),
    Wgmd(wgmdfunc::Wgmd),
    Prism(prism::Prism),
}

impl Scatterer {
    /// Its scattering at a hit whose pattern colour is `pcol` (`material`
    /// rebuilds lobes that take the colour, as Radiance's materials do).
    /// Function materials evaluate through `chains` at `at`.
    #[inline]
    fn at<'s>(&'s self, material: Option<&Material>, pcol: Rgb, chains: &'s Chains, at: impl FnOnce() -> PatternContext) -> Kind<'s> {
        let tint = |c: Rgb| [0, 1, 2].map(|k| c[k] * pcol[k]);
        match (self, material) {
            (Scatterer::Func(b), m) => {
                let m = match m {
                    Some(&Material::Func { color, spec, trans, tspec, kind, brdf }) => funcmat::FuncBrdf::new(tint(color), spec, trans, tspec, kind, brdf),
                    _ => *b,
                };
                Kind::Func(funcmat::FuncAt { m, chains, at: at() })
            }
            (Scatterer::Bsdf(m), _) => Kind::Bsdf(m, pcol),
            (Scatterer::Wgmd(m), _) => Kind::Wgmd(wgmdfunc::WgmdHit { m, pcol, chains, at: at() }),
            (Scatterer::Prism(m), _) => Kind::Prism(prism::PrismAt { m: *m, chains, at: at() }),
            (Scatterer::Brtd(m), _) => Kind::Brtd(brtdfunc::BrtdAt { m, pcol, chains, at: at() }),
            (_, Some(&Material::Plastic { color, spec, rough })) => Kind::Lobes(plastic::plastic(tint(color), spec, rough)),
            (_, Some(&Material::Metal { color, spec, rough })) => Kind::Lobes(plastic::metal(tint(color), spec, rough)),
            (_, Some(&Material::Trans { color, spec, rough, trans, tspec })) => Kind::Lobes(trans::trans(tint(color), spec, rough, trans, tspec)),
            (_, Some(&Material::Mirror { color, .. })) => Kind::Lobes(mirror::mirror(tint(color))),
            (_, Some(&Material::Glass { color, n })) => Kind::Glass(Glass { tn: tint(color), n }),
            (_, Some(&Material::Dielectric { color, n, .. })) => Kind::Dielectric(Dielectric { color: tint(color), n }),
            // As aniso.c, ashikhmin.c (the diffuse colour only) and dielectric.c (both media).
            (_, Some(&Material::Plastic2 { color, spec, rough, orient, metal: false })) => Kind::Aniso(aniso::plastic2(tint(color), spec, rough, orient.fixed())),
            (_, Some(&Material::Plastic2 { color, spec, rough, orient, metal: true })) => Kind::Aniso(aniso::metal2(tint(color), spec, rough, orient.fixed())),
            (_, Some(&Material::Trans2 { color, spec, rough, trans, tspec, orient })) => Kind::Aniso(aniso::trans2(tint(color), spec, rough, trans, tspec, orient.fixed())),
            (Scatterer::Ashikhmin(a, _), Some(Material::Ashik2 { .. })) => Kind::Ashikhmin(ashikhmin::Ashikhmin { diffuse: tint(a.diffuse), ..*a }),
            (_, Some(&Material::Interface { color, n })) => Kind::Interface(interface::Interface { color: color.map(tint), n }),
            (Scatterer::Lobes(l), _) => Kind::Lobes(*l),
            (Scatterer::Glass(g), _) => Kind::Glass(*g),
            (Scatterer::Dielectric(d), _) => Kind::Dielectric(*d),
            (Scatterer::Interface(m), _) => Kind::Interface(*m),
            (Scatterer::Aniso(m, _), _) => Kind::Aniso(*m),
            (Scatterer::Ashikhmin(m, _), _) => Kind::Ashikhmin(*m),
        }
    }
}

/// A surface's scattering as evaluated at one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind<'a> {
    Lobes(Lobes),
    Glass(Glass),
    Dielectric(Dielectric),
    Interface(interface::Interface),
    Aniso(aniso::Aniso),
    Ashikhmin(ashikhmin::Ashikhmin),
    /// The file's BSDF, scaled by the pattern colour.
    Bsdf(&'a bsdf::BsdfMaterial, Rgb),
    Func(funcmat::FuncAt<'a>),
    Brtd(brtdfunc::BrtdAt<'a>),
    Wgmd(wgmdfunc::WgmdHit<'a>),
    Prism(prism::PrismAt<'a>),
}

/// A surface's scattering at one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bsdf<'a> {
    /// Unit shading normal on the side the ray arrives from (perturbed by
    /// textures).
    pub n: Vec3,
    /// The ray arrived from the front side.
    pub front: bool,
    /// Length of the segment that ended here (for absorption inside dielectrics).
    inside_len: f32,
    kind: Kind<'a>,
}

/// Channel by channel product.
fn times(c: Rgb, k: Rgb) -> Rgb {
    [c[0] * k[0], c[1] * k[1], c[2] * k[2]]
}

/// Radiance's `bright()` (its default primaries), as the function materials weigh colours.
fn bright(c: Rgb) -> f32 {
    0.265_074 * c[0] + 0.670_115 * c[1] + 0.064_811 * c[2]
}

impl Bsdf<'_> {
    fn file_bsdf<'m>(&self, m: &'m bsdf::BsdfMaterial) -> bsdf::At<'m> {
        bsdf::At { m, n: self.n, front: self.front }
    }

    /// Samples how a ray travelling along `d` (not necessarily unit, the
    /// one that met the surface) scatters, drawing uniform numbers from
    /// `rng` as the mode needs them; `None` is absorption (or an eye path
    /// that ends).
    #[inline(always)]
    pub fn sample(&self, ctx: &Context, d: Vec3, rng: &mut Rng) -> Option<Sample> {
        match &self.kind {
            Kind::Lobes(l) => l.sample(ctx, d, self.n, rng),
            Kind::Glass(g) => g.sample(ctx.mode, d, self.n, rng),
            Kind::Dielectric(m) => Some(m.sample(ctx.mode, d, self.n, self.front, self.inside_len, rng)),
            Kind::Interface(m) => Some(m.sample(ctx.mode, d, self.n, self.front, self.inside_len, rng)),
            Kind::Aniso(m) => m.sample(ctx, d, self.n, rng),
            Kind::Ashikhmin(m) => m.sample(ctx, d, self.n, rng),
            Kind::Func(m) => m.sample(ctx, d, self.n, rng),
            Kind::Brtd(m) => m.sample(ctx, self.front, d, self.n, rng),
            Kind::Wgmd(m) => m.resolve(self.front, self.n).sample(ctx, d, rng),
            Kind::Prism(m) => m.sample(ctx, self.n, rng),
            Kind::Bsdf(m, tint) => self.file_bsdf(m).sample(ctx, d, rng).map(|s| Sample { weight: times(s.weight, *tint), ..s }),
        }
    }

    /// For glass, dielectric and interface: the reflected and the
    /// transmitted ray, each with its full weight, that an eye path may
    /// follow both of instead of sampling one (Radiance's rpict traces
    /// both). `None` for every other material.
    pub fn branches(&self, d: Vec3) -> Option<[Option<Sample>; 2]> {
        match &self.kind {
            Kind::Glass(g) => Some(g.branches(d, self.n)),
            Kind::Dielectric(m) => Some(m.branches(d, self.n, self.front, self.inside_len)),
            Kind::Interface(m) => Some(m.branches(d, self.n, self.front, self.inside_len)),
            _ => None,
        }
    }

    /// f·|cos θi| of the non-delta lobes for unit `d` onto the surface and
    /// unit `wi` away from it (the transport mode does not change it).
    pub fn eval(&self, _ctx: &Context, d: Vec3, wi: Vec3) -> Rgb {
        match &self.kind {
            Kind::Lobes(l) => l.eval(d, self.n, wi),
            Kind::Aniso(m) => m.eval(d, self.n, wi),
            Kind::Ashikhmin(m) => m.eval(d, self.n, wi),
            Kind::Func(m) => m.eval(d, self.n, wi),
            Kind::Brtd(m) => m.eval(self.front, self.n, wi),
            Kind::Wgmd(m) => m.resolve(self.front, self.n).eval(d, wi),
            Kind::Glass(_) | Kind::Dielectric(_) | Kind::Interface(_) | Kind::Prism(_) => [0.0; 3],
            Kind::Bsdf(m, tint) => times(self.file_bsdf(m).eval(d, wi), *tint),
        }
    }

    /// Diffuse reflectance ρ, for radiance = ρ/π · irradiance.
    pub fn diffuse_reflectance(&self) -> Rgb {
        match &self.kind {
            Kind::Lobes(l) => l.diffuse_r,
            Kind::Aniso(m) => m.diffuse_r,
            Kind::Ashikhmin(m) => m.diffuse,
            Kind::Func(m) => m.m.diffuse_r(),
            Kind::Brtd(m) => m.diffuse_r(self.front),
            Kind::Wgmd(m) => m.resolve(self.front, self.n).rd,
            Kind::Bsdf(m, tint) => times(m.diffuse_reflectance(self.front), *tint),
            _ => [0.0; 3],
        }
    }

    /// Diffuse transmittance τ (light from behind), radiance = τ/π · irradiance.
    pub fn diffuse_transmittance(&self) -> Rgb {
        match &self.kind {
            Kind::Lobes(l) => l.diffuse_t,
            Kind::Aniso(m) => m.diffuse_t,
            Kind::Func(m) => m.m.diffuse_t(),
            Kind::Brtd(m) => m.diffuse_t(),
            Kind::Wgmd(m) => m.resolve(self.front, self.n).td,
            Kind::Bsdf(m, tint) => times(m.diffuse_transmittance(self.front), *tint),
            _ => [0.0; 3],
        }
    }

    /// The transmission a shadow ray along unit `d` keeps when it passes
    /// this surface straight on: what photons carry through it unscattered
    /// on the same line, on average (glass's sheet transmission at this
    /// angle, the specular transmission of trans's four lobes). `None`: the
    /// shadow ray stops here.
    pub fn straight_through(&self, d: Vec3) -> Option<Rgb> {
        let t = match &self.kind {
            Kind::Lobes(l) => l.spec_t,
            Kind::Glass(g) => glass::glass_rt(-d.dot(self.n), g.tn, g.n).1,
            _ => return None,
        };
        (mean(t) > 0.0).then_some(t)
    }

    /// True for a rough (Ward) specular reflection: the highlight an eye
    /// path samples with extra rays towards what it reflects.
    pub fn has_glossy(&self) -> bool {
        match &self.kind {
            Kind::Lobes(l) => l.rough > 0.0 && mean(l.spec_r) > 0.0,
            Kind::Aniso(m) => m.alpha.iter().all(|&a| a > 0.0) && mean(m.spec_r) > 0.0,
            _ => false,
        }
    }

    /// True where photons are stored and eye paths gather: any diffuse lobe.
    #[inline(always)]
    pub fn is_diffuse(&self) -> bool {
        match &self.kind {
            Kind::Lobes(l) => l.is_diffuse(),
            Kind::Aniso(m) => m.is_diffuse(),
            Kind::Ashikhmin(m) => m.is_diffuse(),
            Kind::Func(m) => m.is_diffuse(),
            Kind::Brtd(m) => m.is_diffuse(self.front),
            Kind::Wgmd(m) => m.is_diffuse(self.front),
            Kind::Bsdf(m, _) => mean(m.diffuse_reflectance(self.front)) > 0.0 || mean(m.diffuse_transmittance(self.front)) > 0.0,
            _ => false,
        }
    }
}

/// An emitter met by a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emission {
    pub radiance: Rgb,
    /// The ray arrived from the front side (and the emitter is shown).
    pub front: bool,
    /// The ray looks into a spotlight's beam (always true for other emitters).
    pub in_beam: bool,
}

impl Emission {
    /// The radiance the ray sees: from the front, inside the beam.
    pub fn seen(&self) -> Option<Rgb> {
        (self.front && self.in_beam).then_some(self.radiance)
    }
}

/// What a ray finds where it meets a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shaded<'a> {
    /// It goes on unchanged (antimatter).
    Transparent,
    /// A light source: the path ends.
    Emitter(Emission),
    /// An `illum`: what passes it sees [`Shading::alternate`], the rest
    /// ends here (see the module notes).
    Illum,
    Surface(Bsdf<'a>),
}

/// What a surface is, once its material is resolved.
#[derive(Clone, Debug, PartialEq)]
enum Shader {
    Transparent,
    Emitter(Emitter),
    Scatter(Scatterer),
    /// A material with a modifier chain: the shader it would be without
    /// one, changed per hit by the chain (the material rebuilds coloured lobes).
    Patterned(Box<Shader>, Box<Material>, ModifierId),
    /// `mixfunc` between materials: foreground, background, coefficient.
    Mix(Box<[Shader; 2]>, ModifierId),
    /// `mirror` with an alternate: the mirror, the alternate (transparent
    /// for `void`), and whether every view sees the alternate (its type is
    /// transparent to Radiance, see [`RayKind`]).
    Mirror(Box<[Shader; 2]>, bool),
    /// `illum`, with its alternate (transparent for `void`).
    Illum(Box<Shader>),
}

impl Shader {
    /// `lookup` resolves an `illum`'s alternate and a mixture's sides, with
    /// their chains.
    fn of(material: &Material, chain: Option<ModifierId>, lookup: &dyn Fn(u32) -> Option<(Material, Option<ModifierId>)>) -> Shader {
        if let Material::Mirror { color, alternate: alt @ (MirrorAlternate::Void | MirrorAlternate::Material(_)) } = *material {
            // The mirror keeps its own chain; the alternate has its own (m_mirror.c shades with it alone).
            let mirror = Shader::of(&Material::Mirror { color, alternate: MirrorAlternate::Absent }, chain, lookup);
            return match alt {
                MirrorAlternate::Material(id) => match lookup(id) {
                    Some((m, c)) => Shader::Mirror(Box::new([mirror, Shader::of(&m, c, lookup)]), transparent_to_radiance(&m)),
                    None => mirror,
                },
                _ => Shader::Mirror(Box::new([mirror, Shader::Transparent]), false),
            };
        }
        let base = Shader::plain(material, lookup);
        match (chain, &base) {
            (Some(c), Shader::Emitter(_) | Shader::Scatter(_)) => Shader::Patterned(Box::new(base), Box::new(material.clone()), c),
            _ => base,
        }
    }

    fn plain(material: &Material, lookup: &dyn Fn(u32) -> Option<(Material, Option<ModifierId>)>) -> Shader {
        let lobes = |l| Shader::Scatter(Scatterer::Lobes(l));
        let aniso = |a, o: Orient| Shader::Scatter(Scatterer::Aniso(a, o.func()));
        match *material {
            Material::Bsdf { ref file, up, ref diffuse, aperture, .. } => {
                Shader::Scatter(Scatterer::Bsdf(Arc::new(bsdf::BsdfMaterial::new(file, up, diffuse.as_flattened(), aperture))))
            }
            Material::Plastic { color, spec, rough } => lobes(plastic::plastic(color, spec, rough)),
            Material::Metal { color, spec, rough } => lobes(plastic::metal(color, spec, rough)),
            Material::Trans { color, spec, rough, trans, tspec } => lobes(trans::trans(color, spec, rough, trans, tspec)),
            Material::Mirror { color, .. } => lobes(mirror::mirror(color)),
            Material::Plastic2 { color, spec, rough, orient, metal: false } => aniso(aniso::plastic2(color, spec, rough, orient.fixed()), orient),
            Material::Plastic2 { color, spec, rough, orient, metal: true } => aniso(aniso::metal2(color, spec, rough, orient.fixed()), orient),
            Material::Trans2 { color, spec, rough, trans, tspec, orient } => aniso(aniso::trans2(color, spec, rough, trans, tspec, orient.fixed()), orient),
            Material::Ashik2 { diffuse, spec, power, orient } => {
                Shader::Scatter(Scatterer::Ashikhmin(ashikhmin::Ashikhmin { diffuse, spec, power, orient: orient.fixed() }, orient.func()))
            }
            Material::Func { color, spec, trans, tspec, kind, brdf } => {
                Shader::Scatter(Scatterer::Func(funcmat::FuncBrdf::new(color, spec, trans, tspec, kind, brdf)))
            }
            Material::Brtd { diffuse, funcs, dd } => Shader::Scatter(Scatterer::Brtd(brtdfunc::Brtd { diffuse, funcs, dd })),
            Material::Wgmd { diffuse, funcs, mods } => Shader::Scatter(Scatterer::Wgmd(wgmdfunc::Wgmd { diffuse, funcs, mods })),
            Material::Prism { funcs, two } => Shader::Scatter(Scatterer::Prism(prism::Prism { funcs, two })),
            Material::Interface { color, n } => Shader::Scatter(Scatterer::Interface(interface::Interface { color, n })),
            Material::Glass { color, n } => Shader::Scatter(Scatterer::Glass(Glass { tn: color, n })),
            Material::Dielectric { color, n, .. } => Shader::Scatter(Scatterer::Dielectric(Dielectric { color, n })),
            Material::Light { .. } | Material::Glow { .. } | Material::Spotlight { .. } => {
                Emitter::of(material).map_or(Shader::Transparent, Shader::Emitter)
            }
            // An emitter as the alternate absorbs unseen (Radiance would show it).
            Material::Illum { alternate, .. } => Shader::Illum(Box::new(match alternate.and_then(lookup).map(|(m, c)| Shader::of(&m, c, &|_| None)) {
                Some(Shader::Emitter(e)) => Shader::Emitter(Emitter { shown: false, ..e }),
                Some(s) => s,
                None => Shader::Transparent,
            })),
            Material::Antimatter { .. } | Material::Mist => Shader::Transparent,
            Material::Mix { fore, back, coef } => {
                let side = |m: Option<u32>| m.and_then(lookup).map_or(Shader::Transparent, |(m, c)| Shader::of(&m, c, lookup));
                Shader::Mix(Box::new([side(fore), side(back)]), coef)
            }
        }
    }
}

impl Shader {
    /// Whether some scatterer of this shader (through patterns and both
    /// sides of mixtures) satisfies `f`.
    fn any_scatterer(&self, f: &dyn Fn(&Scatterer) -> bool) -> bool {
        match self {
            Shader::Transparent | Shader::Emitter(_) => false,
            Shader::Patterned(base, _, _) => base.any_scatterer(f),
            Shader::Mix(sides, _) | Shader::Mirror(sides, _) => sides.iter().any(|s| s.any_scatterer(f)),
            Shader::Illum(alternate) => alternate.any_scatterer(f),
            Shader::Scatter(s) => f(s),
        }
    }

    /// Whether this shader passes some shadow rays ([`Bsdf::straight_through`]):
    /// a mirror seen through, or a transmitting surface.
    fn passes(&self) -> bool {
        matches!(self, Shader::Mirror(sides, _) if sides[1] == Shader::Transparent)
            || matches!(self, Shader::Illum(alternate) if **alternate == Shader::Transparent)
            || self.any_scatterer(&|s| match s {
            Scatterer::Lobes(l) => mean(l.spec_t) > 0.0,
            Scatterer::Glass(g) => mean(g.tn) > 0.0,
            _ => false,
        })
    }

    /// Whether a photon may scatter here by a specular lobe that shadow
    /// rays do not follow (mirrors, glass's reflection, refraction, prisms,
    /// highlights, the other materials' specular parts), so that it may
    /// arrive caustic. Four-lobe surfaces by their specular reflection
    /// only (their specular transmission is straight); the rest always.
    fn focuses(&self) -> bool {
        self.any_scatterer(&|s| match s {
            Scatterer::Lobes(l) => mean(l.spec_r) > 0.0,
            _ => true,
        })
    }
}

/// Radiance's `istransp`: the alternate types a mirror shows to every ray
/// (otspecial.h). BRTDfunc and WGMDfunc, which it counts by their
/// transmission strings, are taken as opaque.
fn transparent_to_radiance(m: &Material) -> bool {
    matches!(
        m,
        Material::Trans { .. } | Material::Trans2 { .. } | Material::Dielectric { .. } | Material::Interface { .. } | Material::Mist | Material::Glass { .. } | Material::Bsdf { aperture: true, .. }
    )
}

/// A deterministic number in [0, 1) from a hit and the ray that made it
/// (picks a mixture's side: uncorrelated between photons and pixels).
fn hit_unit(p: Vec3, d: Vec3) -> f32 {
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    for x in [p.x, p.y, p.z, d.x, d.y, d.z] {
        h = (h ^ x.to_bits() as u64).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        h ^= h >> 33;
    }
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// A distant source (`source` with `light` or `glow`) as rays leaving the scene see it.
#[derive(Clone, Debug, PartialEq)]
struct DistantSource {
    axis: Vec3,
    /// Full angle, degrees.
    angle: f32,
    radiance: Rgb,
    pattern: Option<ModifierId>,
}

/// The shading of every surface of a scene, indexed like hits (`Scene::surfaces`,
/// then the instanced surfaces).
#[derive(Clone, Debug, PartialEq)]
pub struct Shading {
    surfaces: Arc<[Shader]>,
    distant: Arc<[DistantSource]>,
    chains: Chains,
    /// Some surface is an `illum` (asked per shading point by shadow rays).
    illums: bool,
}

impl Shading {
    pub fn new(scene: &Scene) -> Shading {
        let lookup = |id: u32| scene.materials.get(id as usize).map(|m| (m.material.clone(), m.modifier));
        // Once per material: surfaces share what it holds (a BSDF's tables).
        let shaders: Vec<Shader> = scene
            .materials
            .iter()
            .map(|m| match Shader::of(&m.material, m.modifier, &lookup) {
                Shader::Illum(alternate) if scene.illum_as_alternate => *alternate,
                s => s,
            })
            .collect();
        // Every hit index: the scene's own surfaces, then the instanced ones.
        let surfaces: Arc<[Shader]> = (0..scene.hit_surfaces() as u32)
            .map(|i| match scene.hit_surface(i).and_then(|(_, m)| m) {
                None => Shader::Transparent,
                Some(id) => shaders[id as usize].clone(),
            })
            .collect();
        let distant = scene
            .distant
            .iter()
            .filter_map(|&i| {
                let s = &scene.surfaces[i as usize];
                let (Shape::Source { dir, angle }, Some(mid)) = (&s.shape, s.material) else { return None };
                let nm = &scene.materials[mid as usize];
                let radiance = match nm.material {
                    Material::Light { color } | Material::Glow { color, .. } => color,
                    _ => return None,
                };
                Some(DistantSource { axis: *dir, angle: *angle, radiance, pattern: nm.modifier })
            })
            .collect();
        let illums = surfaces.iter().any(|s| matches!(s, Shader::Illum(_)));
        Shading { surfaces, distant, chains: Chains::new(scene), illums }
    }

    /// True for surfaces light passes untouched (left out of the accelerator).
    pub fn is_transparent(&self, surface: usize) -> bool {
        self.surfaces[surface] == Shader::Transparent
    }

    /// True where a photon ends: a light source, patterned or not (the
    /// photon tracer need not evaluate the pattern to know that).
    #[inline]
    pub fn is_emitter(&self, surface: u32) -> bool {
        match &self.surfaces[surface as usize] {
            Shader::Emitter(_) => true,
            Shader::Patterned(base, ..) => matches!(**base, Shader::Emitter(_)),
            _ => false,
        }
    }

    /// True if some surface is an `illum`.
    #[inline]
    pub fn has_illums(&self) -> bool {
        self.illums
    }

    /// True for a mirror whose views differ (see [`RayKind`]).
    #[inline]
    pub fn has_alternate(&self, surface: u32) -> bool {
        matches!(self.surfaces[surface as usize], Shader::Mirror(..))
    }

    /// True if some surface passes shadow rays ([`Bsdf::straight_through`]).
    pub fn passes_shadow_rays(&self) -> bool {
        self.surfaces.iter().any(Shader::passes)
    }

    /// True if some surface may make caustic photons (see `Shader::focuses`
    /// and `base::photon`): a final gather then adds them at its point.
    pub fn focuses_light(&self) -> bool {
        self.surfaces.iter().any(Shader::focuses)
    }

    /// What `ray`, seen as `view`, finds at `hit`.
    #[inline(always)]
    pub fn at(&self, hit: &Hit, ray: &Ray, view: RayKind) -> Shaded<'_> {
        // Plain surfaces, most hits, first: in `shade` the compiler hoists
        // the patterned and mixed cases' work above the match.
        match &self.surfaces[hit.surface as usize] {
            Shader::Transparent => Shaded::Transparent,
            Shader::Scatter(s) => self.scatter(s, hit, ray),
            shader => self.shade(shader, hit, ray, view),
        }
    }

    #[inline(always)]
    fn scatter<'s>(&'s self, s: &'s Scatterer, hit: &Hit, ray: &Ray) -> Shaded<'s> {
        let kind = match s {
            Scatterer::Lobes(l) => Kind::Lobes(*l),
            _ => self.oriented(s, s.at(None, [1.0; 3], &self.chains, || Self::context(hit, ray)), hit, ray),
        };
        self.surface(kind, &Modified::NONE, hit, ray)
    }

    #[inline(never)]
    fn shade<'s>(&'s self, shader: &'s Shader, hit: &Hit, ray: &Ray, view: RayKind) -> Shaded<'s> {
        match shader {
            Shader::Transparent => Shaded::Transparent,
            Shader::Emitter(e) => Shaded::Emitter(Self::emission(e, hit, ray, [1.0; 3])),
            Shader::Scatter(s) => self.scatter(s, hit, ray),
            Shader::Patterned(base, material, chain) => {
                let m = self.chains.eval(*chain, &Self::context(hit, ray));
                match &**base {
                    Shader::Emitter(e) => Shaded::Emitter(Self::emission(e, hit, ray, m.pcol)),
                    Shader::Scatter(s) => self.surface(self.oriented(s, s.at(Some(material), m.pcol, &self.chains, || Self::context(hit, ray)), hit, ray), &m, hit, ray),
                    other => self.shade(other, hit, ray, view),
                }
            }
            Shader::Mix(sides, coef) => {
                let c = self.chains.coefficient(*coef, &Self::context(hit, ray));
                let side = if hit_unit(hit.p, ray.d) < c { &sides[0] } else { &sides[1] };
                self.shade(side, hit, ray, view)
            }
            Shader::Mirror(sides, all) => {
                let alternate = view == RayKind::Eye || *all || !hit.front(ray);
                self.shade(&sides[alternate as usize], hit, ray, view)
            }
            Shader::Illum(_) => Shaded::Illum,
        }
    }

    /// What passes an `illum` at `hit` sees: its alternate material (for
    /// other surfaces, what [`at`](Self::at) gives).
    pub fn alternate(&self, hit: &Hit, ray: &Ray, view: RayKind) -> Shaded<'_> {
        match &self.surfaces[hit.surface as usize] {
            Shader::Illum(alternate) => self.shade(alternate, hit, ray, view),
            _ => self.at(hit, ray, view),
        }
    }

    /// An anisotropic material's orientation where it varies: its
    /// expressions at this hit (aniso.c's getacoords).
    #[inline]
    fn oriented<'s>(&self, s: &Scatterer, kind: Kind<'s>, hit: &Hit, ray: &Ray) -> Kind<'s> {
        match (s, kind) {
            (Scatterer::Aniso(_, Some(id)), Kind::Aniso(a)) => Kind::Aniso(aniso::Aniso { orient: self.chains.vector(*id, &Self::context(hit, ray)), ..a }),
            (Scatterer::Ashikhmin(_, Some(id)), Kind::Ashikhmin(a)) => {
                Kind::Ashikhmin(ashikhmin::Ashikhmin { orient: self.chains.vector(*id, &Self::context(hit, ray)), ..a })
            }
            (_, k) => k,
        }
    }

    fn emission(e: &Emitter, hit: &Hit, ray: &Ray, pcol: Rgb) -> Emission {
        Emission { radiance: times(e.radiance, pcol), front: e.shown && hit.front(ray), in_beam: e.in_beam(ray.d) }
    }

    #[inline(always)]
    fn surface<'s>(&self, kind: Kind<'s>, m: &Modified, hit: &Hit, ray: &Ray) -> Shaded<'s> {
        // Only the boundaries of media attenuate by the length travelled.
        let inside_len = if matches!(kind, Kind::Dielectric(_) | Kind::Interface(_)) { hit.t * ray.d.length() } else { 0.0 };
        let front = hit.front(ray);
        // A mesh's vertex normal perturbs the normal before textures do (o_mesh.c).
        let n = if hit.ns == hit.n {
            m.normal(hit.facing(ray), front, ray.d)
        } else {
            Modified { pert: m.pert + (hit.ns - hit.n), ..*m }.normal(hit.facing(ray), front, ray.d)
        };
        Shaded::Surface(Bsdf { n, front, inside_len, kind })
    }

    /// What a pattern sees at a hit.
    fn context(hit: &Hit, ray: &Ray) -> PatternContext {
        let len = ray.d.length();
        PatternContext { p: hit.p, d: ray.d / len, n: hit.n, uv: hit.uv, t: hit.t * len }
    }

    /// Radiance seen along a ray that leaves the scene: the distant source
    /// with the smallest angle that contains its direction (as Radiance's
    /// `sourcehit`), its colour times its pattern.
    pub fn escaped(&self, ray: &Ray) -> Option<Rgb> {
        let dir = ray.d.normalize();
        let mut best: Option<(f32, Rgb)> = None;
        for s in self.distant.iter() {
            let cos_half = (s.angle.to_radians() * 0.5).cos();
            if dir.dot(s.axis.normalize_or_zero()) < cos_half || best.is_some_and(|(a, _)| a <= s.angle) {
                continue;
            }
            let f = match s.pattern {
                Some(p) => self.chains.eval(p, &PatternContext { p: ray.o, d: dir, n: -dir, uv: Vec2::ZERO, t: 0.0 }).pcol,
                None => [1.0; 3],
            };
            best = Some((s.angle, [0, 1, 2].map(|c| s.radiance[c] * f[c])));
        }
        best.map(|(_, l)| l)
    }
}
