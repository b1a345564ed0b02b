//! The parsed scene: surfaces and the materials that modify them.
//!
//! This is what the `.rad` reader produces and what every later stage
//! (geometry, photon tracing, rendering) consumes. Nothing here refers back
//! to the parser, so data flows one way.

use super::modifier::{ModKind, Modifier, ModifierId};
use glam::Vec3;
use std::path::PathBuf;
use std::sync::Arc;

/// Where a primitive came from, for error messages (`file:line`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    pub file: Arc<PathBuf>,
    pub line: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

/// RGB triple in Radiance's convention (reflectance, transmittance or radiance).
pub type Rgb = [f32; 3];

/// Index into [`Scene::materials`].
pub type MaterialId = u32;

/// A material, with Radiance's argument meanings.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    /// `plastic`: diffuse colour plus uncoloured Ward specular.
    Plastic { color: Rgb, spec: f32, rough: f32 },
    /// `metal`: like plastic but the specular lobe takes the colour.
    Metal { color: Rgb, spec: f32, rough: f32 },
    /// `trans`: plastic that also transmits (`trans` = fraction transmitted
    /// of what is not specularly reflected, `tspec` = specular part of that).
    Trans { color: Rgb, spec: f32, rough: f32, trans: f32, tspec: f32 },
    /// `mirror`: perfect specular reflector; `alternate` is what Radiance
    /// shows to the rays that do not see the mirror (`shading::RayKind`).
    Mirror { color: Rgb, alternate: MirrorAlternate },
    /// `plastic2` (`metal` false) and `metal2`: plastic and metal with an
    /// anisotropic Ward highlight, roughness `rough` along u and v; u is
    /// `orient` (world space) projected onto the surface.
    Plastic2 { color: Rgb, spec: f32, rough: [f32; 2], orient: Orient, metal: bool },
    /// `trans2`: trans with the anisotropic lobes of `plastic2`.
    Trans2 { color: Rgb, spec: f32, rough: [f32; 2], trans: f32, tspec: f32, orient: Orient },
    /// `ashik2`: Ashikhmin–Shirley, diffuse and specular colours, Phong powers along u and v.
    Ashik2 { diffuse: Rgb, spec: Rgb, power: [f32; 2], orient: Orient },
    /// `interface`: a boundary between two dielectrics, `[inside, outside]`
    /// (transmission per unit length and index of each).
    Interface { color: [Rgb; 2], n: [f32; 2] },
    /// `mist`: a participating medium's boundary; rays pass it (the medium is ignored).
    Mist,
    /// `glass`: thin glass with multiple inter-reflection (Radiance's model);
    /// `color` is the transmissivity at normal incidence.
    Glass { color: Rgb, n: f32 },
    /// `dielectric`: an interface to a medium of index `n`.
    Dielectric { color: Rgb, n: f32, hartmann: f32 },
    /// `light`: Lambertian emitter, radiance in W/sr/m² per channel.
    Light { color: Rgb },
    /// `glow`: emitter that only acts as a source within `max_rad` (0 = never, < 0 = everywhere).
    Glow { color: Rgb, max_rad: f32 },
    /// `spotlight`: emitter restricted to a cone of full angle `angle` (degrees) around `dir`.
    Spotlight { color: Rgb, angle: f32, dir: Vec3 },
    /// `illum`: a secondary source; photons see its alternate material instead.
    Illum { color: Rgb, alternate: Option<MaterialId> },
    /// `antimatter`: rays inside its volume do not see the materials it cancels (see `geometry::clip`).
    Antimatter { cancels: Vec<MaterialId> },
    /// `BSDF` (`aperture` false) or `aBSDF`: scattering from an LBNL BSDF
    /// file, oriented by the up vector; `thickness` in scene units; extra
    /// diffuse reflectance front and back and transmittance.
    Bsdf { file: Arc<crate::scene::bsdf::BsdfFile>, up: Vec3, thickness: f32, diffuse: [Rgb; 3], aperture: bool },
    /// `plasfunc`, `metfunc`, `transfunc`: plastic, metal or trans with a
    /// highlight given by a function of the light direction ([`super::ModKind::Brdf`]).
    Func { color: Rgb, spec: f32, trans: f32, tspec: f32, kind: FuncKind, brdf: super::ModifierId },
    /// `BRTDfunc`: diffuse reflectance front and back and transmittance;
    /// the mirror and transmission colours and the directional-diffuse
    /// functions (`dd`: any given) are a [`super::ModKind::Material`].
    Brtd { diffuse: [Rgb; 3], funcs: ModifierId, dd: bool },
    /// `WGMDfunc`: diffuse reflectance front and back and transmittance;
    /// the expressions of specular reflection and transmission and the
    /// orientation are a [`super::ModKind::Material`]; `mods` colour
    /// specular reflection, specular transmission, diffuse transmission.
    Wgmd { diffuse: [Rgb; 3], funcs: ModifierId, mods: [CompMod; 3] },
    /// `prism1` (`two` false) and `prism2`: redirections whose coefficients
    /// and directions are a [`super::ModKind::Material`].
    Prism { funcs: ModifierId, two: bool },
    /// `mixfunc` between two materials (`None`: void, seen through): the
    /// foreground with the probability its coefficient gives.
    Mix { fore: Option<MaterialId>, back: Option<MaterialId>, coef: ModifierId },
}

/// A `mirror`'s optional string argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MirrorAlternate {
    /// None given: every ray sees the mirror.
    Absent,
    /// `void`: the rays that would see an alternate pass the mirror.
    Void,
    Material(MaterialId),
}

/// Which of the function materials: the highlight is tinted by the colour
/// for metfunc (reflection) and transfunc (transmission); the *data ones
/// take it from interpolated data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FuncKind {
    Plas,
    Met,
    Trans,
    PlasData,
    MetData,
    TransData,
}

impl FuncKind {
    /// metfunc, metdata: the highlight takes the colour.
    pub fn metal(self) -> bool {
        matches!(self, FuncKind::Met | FuncKind::MetData)
    }

    /// transfunc, transdata: transmits.
    pub fn transmits(self) -> bool {
        matches!(self, FuncKind::Trans | FuncKind::TransData)
    }

    /// plasdata, metdata, transdata.
    pub fn data(self) -> bool {
        matches!(self, FuncKind::PlasData | FuncKind::MetData | FuncKind::TransData)
    }
}

/// The modifier of one component of a WGMDfunc.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompMod {
    /// `void`: white.
    White,
    /// `inherit`: the material's own modifier.
    Inherit,
    /// A pattern chain.
    Chain(super::ModifierId),
}

/// The orientation vector of an anisotropic material (projected onto the
/// surface at each hit): constant, or from its expressions per hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Orient {
    /// In world space.
    Fixed(Vec3),
    /// A [`super::ModKind::Orientation`] modifier.
    Func(super::ModifierId),
}

impl Orient {
    /// The constant vector (zero for one that varies: it is set per hit).
    pub fn fixed(self) -> Vec3 {
        match self {
            Orient::Fixed(v) => v,
            Orient::Func(_) => Vec3::ZERO,
        }
    }

    /// The modifier giving it per hit.
    pub fn func(self) -> Option<super::ModifierId> {
        match self {
            Orient::Fixed(_) => None,
            Orient::Func(id) => Some(id),
        }
    }
}

impl Material {
    pub fn type_name(&self) -> &'static str {
        match self {
            Material::Plastic { .. } => "plastic",
            Material::Metal { .. } => "metal",
            Material::Trans { .. } => "trans",
            Material::Mirror { .. } => "mirror",
            Material::Plastic2 { metal: false, .. } => "plastic2",
            Material::Plastic2 { metal: true, .. } => "metal2",
            Material::Trans2 { .. } => "trans2",
            Material::Ashik2 { .. } => "ashik2",
            Material::Interface { .. } => "interface",
            Material::Mist => "mist",
            Material::Glass { .. } => "glass",
            Material::Dielectric { .. } => "dielectric",
            Material::Light { .. } => "light",
            Material::Glow { .. } => "glow",
            Material::Spotlight { .. } => "spotlight",
            Material::Illum { .. } => "illum",
            Material::Antimatter { .. } => "antimatter",
            Material::Bsdf { aperture: false, .. } => "BSDF",
            Material::Bsdf { aperture: true, .. } => "aBSDF",
            Material::Mix { .. } => "mixfunc",
            Material::Func { kind: FuncKind::Plas, .. } => "plasfunc",
            Material::Func { kind: FuncKind::Met, .. } => "metfunc",
            Material::Func { kind: FuncKind::Trans, .. } => "transfunc",
            Material::Func { kind: FuncKind::PlasData, .. } => "plasdata",
            Material::Func { kind: FuncKind::MetData, .. } => "metdata",
            Material::Func { kind: FuncKind::TransData, .. } => "transdata",
            Material::Brtd { .. } => "BRTDfunc",
            Material::Wgmd { .. } => "WGMDfunc",
            Material::Prism { two: false, .. } => "prism1",
            Material::Prism { two: true, .. } => "prism2",
        }
    }

    /// What a scene that uses this material is warned of when it loads.
    pub fn warning(&self) -> Option<&'static str> {
        match self {
            Material::Mist => Some("mist medium ignored (participating media are not supported yet): its surfaces are transparent"),
            _ => None,
        }
    }

    /// Emitted radiance if this material is a light source.
    pub fn emission(&self) -> Option<Rgb> {
        match self {
            Material::Light { color } | Material::Glow { color, .. } | Material::Spotlight { color, .. } => Some(*color),
            _ => None,
        }
    }
}

/// A named material as it appears in the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    pub name: String,
    pub material: Material,
    /// The head of its modifier chain (patterns, textures, mixtures), if
    /// not void.
    pub modifier: Option<ModifierId>,
    pub loc: Location,
}

/// Surface geometry in Radiance's definitions. The front side is the one the
/// normal points to; `inward` marks the inside-out variants (`bubble`, `tube`, `cup`).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Planar polygon, counter-clockwise seen from the front; may be concave.
    Polygon { vertices: Vec<Vec3> },
    Sphere { center: Vec3, radius: f32, inward: bool },
    /// Disk or annulus with normal `normal` between radii `r0` and `r1`.
    Ring { center: Vec3, normal: Vec3, r0: f32, r1: f32 },
    Cylinder { p0: Vec3, p1: Vec3, radius: f32, inward: bool },
    Cone { p0: Vec3, p1: Vec3, r0: f32, r1: f32, inward: bool },
    /// Distant source: direction towards the source and full angle in degrees.
    Source { dir: Vec3, angle: f32 },
}

impl Shape {
    pub fn type_name(&self) -> &'static str {
        match self {
            Shape::Polygon { .. } => "polygon",
            Shape::Sphere { inward: false, .. } => "sphere",
            Shape::Sphere { inward: true, .. } => "bubble",
            Shape::Ring { .. } => "ring",
            Shape::Cylinder { inward: false, .. } => "cylinder",
            Shape::Cylinder { inward: true, .. } => "tube",
            Shape::Cone { inward: false, .. } => "cone",
            Shape::Cone { inward: true, .. } => "cup",
            Shape::Source { .. } => "source",
        }
    }
}

/// A surface primitive with its material. `material` is `None` for `void`.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub name: String,
    pub shape: Shape,
    pub material: Option<MaterialId>,
    /// Name of the modifier as written, kept for `-apo MOD` and `--source`.
    pub modifier: String,
    pub loc: Location,
}

/// A whole parsed scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub materials: Vec<NamedMaterial>,
    pub surfaces: Vec<Surface>,
    /// Every file read, in order, for `check` and provenance.
    pub files: Vec<PathBuf>,
    /// Indices of the distant `source` surfaces (sun, sky, ground), kept by
    /// the reader so that escaped rays need not scan every surface.
    pub distant: Vec<u32>,
    /// Instanced geometry (see [`super::instance`]): each distinct octree
    /// once, its placements, and the (object, modifier) pairs hits report.
    pub objects: Vec<super::instance::Object>,
    pub instances: Vec<super::instance::Instance>,
    pub blocks: Vec<super::instance::Block>,
    /// `file:line: what` for what the reader accepted with a caveat.
    pub warnings: Vec<String>,
    /// Patterns, textures and mixtures, referred to by materials.
    pub modifiers: Vec<Modifier>,
    /// The function language read for them (every `.cal` file and
    /// expression of the scene, one program as in Radiance).
    pub cal: Option<CalProgram>,
    /// Every `illum` is its alternate material (`--illum-as-alternate`):
    /// light passes it as the scene's true sources send it, with its times,
    /// instead of its recorded distribution being a source.
    pub illum_as_alternate: bool,
}

/// The scene's compiled function language (equal when it is the same program).
#[derive(Clone, Debug)]
pub struct CalProgram(pub Arc<crate::scene::cal::Program>);

impl PartialEq for CalProgram {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Scene {
    pub fn material(&self, id: MaterialId) -> &Material {
        &self.materials[id as usize].material
    }

    /// Whether some material refracts or redirects light (dielectric,
    /// interface, prisms): photons turned there are indirect since maps
    /// record `refraction_bounces`; older maps counted them as direct.
    pub fn bends_light(&self) -> bool {
        self.materials.iter().any(|m| matches!(m.material, Material::Dielectric { .. } | Material::Interface { .. } | Material::Prism { .. }))
    }

    /// The sky function of a material whose whole chain is one native
    /// sky `brightfunc` (`skybright.cal`, `perezlum.cal`).
    pub fn sky_func(&self, nm: &NamedMaterial) -> Option<&crate::scene::sky::SkyFunc> {
        let m = &self.modifiers[nm.modifier? as usize];
        match &m.kind {
            ModKind::Sky(f) if m.next.is_none() => Some(f),
            _ => None,
        }
    }

    /// Radiance seen along a ray that leaves the scene in unit direction
    /// `dir`: the distant source with the smallest angle that contains
    /// `dir` (as Radiance's `sourcehit`), its colour times its pattern.
    pub fn sky_radiance(&self, dir: Vec3) -> Option<Rgb> {
        let mut best: Option<(f32, Rgb)> = None;
        for &i in &self.distant {
            let s = &self.surfaces[i as usize];
            let (Shape::Source { dir: axis, angle }, Some(mid)) = (&s.shape, s.material) else { continue };
            let nm = &self.materials[mid as usize];
            let color = match nm.material {
                Material::Light { color } | Material::Glow { color, .. } => color,
                _ => continue,
            };
            let cos_half = (angle.to_radians() * 0.5).cos();
            if dir.dot(axis.normalize_or_zero()) < cos_half || best.is_some_and(|(a, _)| a <= *angle) {
                continue;
            }
            let f = self.sky_func(nm).map_or(1.0, |p| p.eval(dir.as_dvec3()) as f32);
            best = Some((*angle, color.map(|c| c * f)));
        }
        best.map(|(_, l)| l)
    }

    /// Bounding box of the finite surfaces (distant sources excluded) and
    /// of the instances, in scene units.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for (a, b) in self.surfaces.iter().filter_map(|s| s.shape.bounds()) {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        for inst in &self.instances {
            let Some((a, b)) = self.objects[inst.object as usize].bounds() else { continue };
            for k in 0..8 {
                let c = Vec3::new([a.x, b.x][k & 1], [a.y, b.y][(k >> 1) & 1], [a.z, b.z][k >> 2]);
                let w = inst.xform.apply_point(c);
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        (lo.x <= hi.x).then_some((lo, hi))
    }
}

impl Shape {
    /// Bounding box of a finite shape (`None` for a distant source).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        Some(match self {
            Shape::Polygon { vertices } => vertices.iter().fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(a, b), v| (a.min(*v), b.max(*v)),
            ),
            Shape::Sphere { center, radius, .. } => (*center - *radius, *center + *radius),
            Shape::Ring { center, r1, .. } => (*center - *r1, *center + *r1),
            Shape::Cylinder { p0, p1, radius, .. } => (p0.min(*p1) - *radius, p0.max(*p1) + *radius),
            Shape::Cone { p0, p1, r0, r1, .. } => {
                let r = r0.max(*r1);
                (p0.min(*p1) - r, p0.max(*p1) + r)
            }
            Shape::Source { .. } => return None,
        })
    }
}
