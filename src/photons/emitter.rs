//! Light sources as photon emitters.
//!
//! Every surface whose material is `light`, `glow` (unless its radius is
//! negative: such a glow is only seen, as in Radiance), `spotlight` or
//! `illum` (a secondary source: see below) emits from
//! its front side (surfaces inside instances too, placed in the world) with Lambertian radiance L, so its power per channel is
//! L·A·π (times the cone's share for a spotlight). A spotlight's cone is a
//! hard cut-off around its direction, as in Radiance. Powers are in W: the
//! area is converted to m² with the scene's metres per unit.
//!
//! A spotlight's direction vector has the length of its focal distance f
//! (ray.html: "the distance of the effective focus behind the source
//! center"): Radiance's shadow rays (source.c, `srcray`) scale the source's
//! solid angle at distance d by d²/(d + f)², the light falling off as from a
//! point f behind the surface, while the cone stays measured from the point
//! of the surface the light leaves. [`Emitter::falloff`] is that factor;
//! photons take it at their first diffuse hit (see `trace`), shadow rays
//! at every sample, so the two agree. Radiance's own photon map ignores f.
//!
//! The side of a `mixfunc` that is a `light`, `glow` or `spotlight` emits
//! too, its radiance times its share (the coefficient, or one minus it).
//!
//! A patterned source's photons carry the power of its pattern's table
//! ([`pattern_table`](super::pattern_table)), scaled so that the source
//! still emits the pattern's mean power; shadow rays evaluate the pattern.
//!
//! An `illum` (mkillum's windows) stands for the light of the weak sources
//! (glows and other illums) that would come through it, as in Radiance's
//! source.c: its own light is emitted with its distribution, leaving it at
//! t = 0 (the distribution keeps no times), photons of weak sources end on
//! it, and only the unscattered light of the others (`light`, `spotlight`,
//! the sun) passes it, as its alternate material ([`Emitters::passes_illums`]).
//!
//! Distant `source`s (sun, sky, ground) are emitted by
//! [`distant`](super::distant), over the scene's emission disk or through
//! photon ports. Source indices (stored in every photon) run over the local
//! emitters first, then the distant ones. Sources are picked in proportion
//! to their power, except that with ports the emission disks (`NAME@outside`,
//! needed only for light scattered outside before it enters) get
//! [`OUTSIDE_SHARE`] of the distant photons between them.

use crate::geometry::shapes::SurfaceSampler;
use crate::geometry::{offset_origin, Hit, Intersector, Ray};
use crate::photons::distant::{distant_emitters, DistantEmitter, EmissionSphere, PortSpec, Ports};
use crate::photons::pattern_table::PatternTable;
use crate::base::sampling::cosine_hemisphere;
use crate::scene::{Material, ModifierId, Rgb, Scene, Shape};
use crate::shading::emitters::Emitter as EmittingMaterial;
use crate::shading::patterns::{Chains, PatternContext};
use crate::shading::Shading;
use glam::Vec3;

/// Share of the distant-source photons emitted from the emission disks when
/// photon ports are used (the rest start on the ports).
pub const OUTSIDE_SHARE: f64 = 0.25;

/// Where a photon starts: origin (already off the surface), direction,
/// initial path length, power (W, before dividing by the photon count and
/// pick probability) and whether it comes from a distant source.
pub struct Start {
    pub o: Vec3,
    pub d: Vec3,
    pub s0: f32,
    pub power: [f64; 3],
    /// A spotlight's focal distance (scene units; 0 for other sources):
    /// the power still to be scaled by [`spot_falloff`] at the first diffuse hit.
    pub focus: f32,
    pub distant: bool,
    /// From an emission disk while ports are used: guided towards the ports.
    pub outside: bool,
}

/// A source as listed in a map's header.
pub struct SourceDesc {
    pub name: String,
    pub modifier: String,
    pub kind: &'static str,
    pub power: [f64; 3],
}

/// One emitting surface.
pub struct Emitter {
    /// Hit index of the surface (`Scene::surfaces`, then the instanced ones).
    pub surface: u32,
    pub name: String,
    pub modifier: String,
    /// Radiance type of the emitting material (`light`, `glow`, `spotlight`, `illum`).
    pub kind: &'static str,
    /// Emitted power per channel, W.
    pub power: [f64; 3],
    /// Radiance of the front side, W/sr/m² per channel.
    radiance: Rgb,
    sampler: SurfaceSampler,
    /// Spotlight cone: unit axis and cosine of the half-angle.
    cone: Option<(Vec3, f32)>,
    /// Spotlight focal distance behind the surface, scene units (0 for others).
    focus: f32,
    /// Share of the cosine-distributed photons a spotlight's cone lets out (1 for others).
    share: f64,
    /// The material's pattern chain, scaling the radiance by point and
    /// direction, and the mixture's share (see `mix`), with the chains that
    /// evaluate them (`None` when there is neither).
    pattern: Option<(Chains, Option<ModifierId>)>,
    /// The pattern's mean over the emitted photons, per channel (1 without one).
    mean: [f64; 3],
    /// With a pattern: its table for emission and the power per unit of
    /// the table's value (the power over the table's own mean), per channel.
    table: Option<(PatternTable, [f64; 3])>,
    /// A sphere `glow` of positive radius: its split between shadow and ambient rays.
    proximity: Option<Proximity>,
    /// The emitting side of a `mixfunc`: its coefficient and whether the
    /// side is the foreground (weighted by the coefficient c, else 1 − c).
    mix: Option<(ModifierId, bool)>,
    /// A glow or an illum (see [`Emitter::is_weak`]), decided once: shadow rays ask per ray.
    weak: bool,
}

/// A sphere `glow` of radius `max_rad` > 0 lights a point as Radiance does:
/// by shadow rays only within `max_rad` of its centre (source.c, `srcray`;
/// Radiance's rtrace -ab 0 cuts off there sharply), and by ambient rays
/// only those that travel further than `max_rad` to its surface
/// (`distglow`, m_light.c). Points a little further than `max_rad` from the
/// centre get almost neither: a dark ring around the pool its shadow rays
/// light. Flat sources sample their surface, which leaves no gap.
#[derive(Clone, Copy, Debug)]
struct Proximity {
    max_rad: f32,
    centre: Vec3,
}

impl Emitter {
    /// A point on the emitter, its normal and a direction leaving it, from four uniform numbers.
    /// Returns `None` when a spotlight sample falls outside its cone (the
    /// photon is lost; those inside carry the power over the cone's share).
    pub fn sample(&self, u: [f32; 4]) -> Option<(Vec3, Vec3, Vec3)> {
        let (p, n) = self.sampler.sample([u[0], u[1]]);
        let d = cosine_hemisphere(n, [u[2], u[3]]);
        self.emits_towards(d).then_some((p, n, d))
    }

    /// A glow or an illum: Radiance's weak sources, whose light an illum
    /// stands for (source.c, `weaksrcmat`).
    #[inline]
    pub fn is_weak(&self) -> bool {
        self.weak
    }

    /// Radiance of the front side without its pattern, W/sr/m² per channel.
    pub fn radiance(&self) -> Rgb {
        self.radiance
    }

    /// Radiance leaving point `q` (front normal `nq`) in unit direction `w`,
    /// with the pattern (evaluated as on a ray arriving at the source along −w).
    pub fn radiance_towards(&self, q: Vec3, nq: Vec3, w: Vec3) -> Rgb {
        let Some((chains, head)) = &self.pattern else { return self.radiance };
        let at = PatternContext { p: q, d: -w, n: nq, uv: glam::Vec2::ZERO, t: 0.0 };
        let k = head.map_or([1.0; 3], |h| chains.eval(h, &at).pcol);
        let share = self.mix.map_or(1.0, |(coef, fore)| {
            let c = chains.coefficient(coef, &at);
            if fore { c } else { 1.0 - c }
        });
        [0, 1, 2].map(|c| self.radiance[c] * k[c] * share)
    }

    /// The power a photon of sample numbers `u` stands for: the mean power,
    /// or with a pattern the power the pattern's table gives there.
    #[inline]
    fn power_at(&self, u: [f32; 4]) -> [f64; 3] {
        match &self.table {
            None => self.power,
            Some((table, per)) => {
                let k = table.at(u);
                [0, 1, 2].map(|c| per[c] * k[c] as f64)
            }
        }
    }

    /// The pattern's colour factor for sample numbers `u`, evaluated.
    fn pattern_at(&self, u: [f32; 4]) -> [f32; 3] {
        let (p, n) = self.sampler.sample([u[0], u[1]]);
        let d = cosine_hemisphere(n, [u[2], u[3]]);
        let l = self.radiance_towards(p, n, d);
        [0, 1, 2].map(|c| if self.radiance[c] > 0.0 { l[c] / self.radiance[c] } else { 0.0 })
    }

    /// Area in scene units².
    pub fn area(&self) -> f32 {
        self.sampler.area()
    }

    /// The emitting triangles, if the surface is a mesh.
    pub fn triangles(&self) -> Option<&[[Vec3; 3]]> {
        self.sampler.triangles()
    }

    /// A uniformly chosen point on the emitter and its front normal.
    pub fn point(&self, u: [f32; 2]) -> (Vec3, Vec3) {
        self.sampler.sample(u)
    }

    /// The means of the pattern and of its table over emission as photons
    /// sample it (area-uniform points, cosine directions, inside a
    /// spotlight's cone), by a fixed low-discrepancy set, so that the power
    /// is deterministic.
    fn mean_pattern(&self, table: &PatternTable) -> ([f64; 3], [f64; 3]) {
        const N: u32 = 4096;
        // The R4 sequence (Roberts 2018): well spread in four dimensions.
        let g = 1.167_303_978_261_418_7_f64;
        let alpha = [1.0 / g, 1.0 / (g * g), 1.0 / (g * g * g), 1.0 / (g * g * g * g)];
        let (mut sum, mut tsum, mut n) = ([0.0f64; 3], [0.0f64; 3], 0u32);
        for i in 0..N {
            let u = alpha.map(|a| ((0.5 + a * i as f64) % 1.0) as f32);
            let Some((p, nq, d)) = self.sample(u) else { continue };
            let l = self.radiance_towards(p, nq, d);
            let t = table.at(u);
            for c in 0..3 {
                if self.radiance[c] > 0.0 {
                    sum[c] += (l[c] / self.radiance[c]) as f64;
                    tsum[c] += t[c] as f64;
                }
            }
            n += 1;
        }
        let mean = |s: [f64; 3]| s.map(|x| if n > 0 { x / n as f64 } else { 0.0 });
        (mean(sum), mean(tsum))
    }

    /// Whether the source sends the same radiance from every point in every
    /// direction in front of it (no pattern, cone or focus): then its light
    /// at a point, unoccluded, is known in closed form.
    pub fn is_uniform(&self) -> bool {
        self.pattern.is_none() && self.cone.is_none() && self.focus == 0.0
    }

    /// True if the glow's light travelling `dist` from its surface to `p`
    /// is counted by neither Radiance's shadow rays nor its ambient rays
    /// (see [`Proximity`]).
    #[inline]
    pub fn unseen_at(&self, p: Vec3, dist: f32) -> bool {
        self.proximity.is_some_and(|g| dist <= g.max_rad && (p - g.centre).length() > g.max_rad)
    }

    /// False where a spotlight's cone excludes direction `d` (leaving the source).
    pub fn emits_towards(&self, d: Vec3) -> bool {
        self.cone.is_none_or(|(axis, cos_half)| d.dot(axis) >= cos_half)
    }

    /// What reaches distance `d` (scene units) of the source, relative to
    /// the inverse-square law: d²/(d + f)² for a spotlight of focal
    /// distance f, as Radiance's `srcray` scales a spot's solid angle; 1 for
    /// other emitters.
    #[inline]
    pub fn falloff(&self, d: f32) -> f32 {
        spot_falloff(d, self.focus)
    }
}

/// d²/(d + f)²: a spotlight's light at distance d relative to the inverse-square law (1 for f = 0).
#[inline]
pub fn spot_falloff(d: f32, focus: f32) -> f32 {
    if focus > 0.0 {
        let k = d / (d + focus);
        k * k
    } else {
        1.0
    }
}

/// Share of a cosine-weighted hemisphere about `n` that lies inside the cone
/// (`axis`, `cos_half`), found by a fixed stratified quadrature so it is
/// deterministic.
fn cone_share(n: Vec3, axis: Vec3, cos_half: f32) -> f64 {
    let m = 256;
    let mut inside = 0u32;
    for i in 0..m {
        for j in 0..m {
            let u = [(i as f32 + 0.5) / m as f32, (j as f32 + 0.5) / m as f32];
            if cosine_hemisphere(n, u).dot(axis) >= cos_half {
                inside += 1;
            }
        }
    }
    inside as f64 / (m * m) as f64
}

/// All emitters of a scene with their powers, and a power-proportional picker.
pub struct Emitters {
    /// Local (surface) emitters.
    pub list: Vec<Emitter>,
    /// Distant sources, per aperture; source index `list.len() + i`.
    pub distant: Vec<DistantEmitter>,
    /// The sphere the emission disks touch (also the time-origin reference).
    pub sphere: Option<EmissionSphere>,
    ports: Option<Ports>,
    /// Cumulative pick probabilities over `list` then `distant`.
    cdf: Vec<f64>,
}

impl Emitters {
    /// Finds the emitting surfaces and distant sources, without ports.
    /// `meters_per_unit` converts areas to m².
    pub fn from_scene(scene: &Scene, meters_per_unit: f64) -> Emitters {
        Self::with_ports(scene, meters_per_unit, &[]).expect("no ports, no port errors")
    }

    /// Like [`from_scene`](Self::from_scene), with distant sources emitted
    /// through the surfaces whose modifiers are `ports` (Radiance's `-apo`).
    pub fn with_ports(scene: &Scene, meters_per_unit: f64, ports: &[PortSpec]) -> anyhow::Result<Emitters> {
        let list = Self::local(scene, meters_per_unit);
        let sphere = EmissionSphere::of(scene);
        let shading = Shading::new(scene);
        let transparent = |i: usize| shading.is_transparent(i);
        let (distant, ports) = distant_emitters(scene, meters_per_unit, sphere, ports, &transparent)?;
        let mut weights: Vec<f64> = list.iter().map(|e| mean3(e.power)).chain(distant.iter().map(|e| mean3(e.power))).collect();
        if ports.is_some() {
            let l = list.len();
            let port_sum: f64 = distant.iter().enumerate().filter(|(_, e)| e.port_surface().is_some()).map(|(i, _)| weights[l + i]).sum();
            let disk_sum: f64 = distant.iter().enumerate().filter(|(_, e)| e.port_surface().is_none()).map(|(i, _)| weights[l + i]).sum();
            if disk_sum > 0.0 {
                let k = port_sum * OUTSIDE_SHARE / (1.0 - OUTSIDE_SHARE) / disk_sum;
                for (i, e) in distant.iter().enumerate() {
                    if e.port_surface().is_none() {
                        weights[l + i] *= k;
                    }
                }
            }
        }
        let total: f64 = weights.iter().sum();
        let mut acc = 0.0;
        let cdf = weights
            .iter()
            .map(|w| {
                acc += w / total;
                acc
            })
            .collect();
        Ok(Emitters { list, distant, sphere, ports, cdf })
    }

    /// Number of sources (local and distant), i.e. of source indices.
    pub fn len(&self) -> usize {
        self.list.len() + self.distant.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when distant photons are emitted through ports.
    pub fn has_ports(&self) -> bool {
        self.ports.is_some()
    }

    /// Every source in source-index order, for map headers.
    pub fn sources(&self) -> Vec<SourceDesc> {
        let local = self.list.iter().map(|e| SourceDesc { name: e.name.clone(), modifier: e.modifier.clone(), kind: e.kind, power: e.power });
        let distant = self.distant.iter().map(|e| SourceDesc { name: e.name.clone(), modifier: e.modifier.clone(), kind: e.kind, power: e.power });
        local.chain(distant).collect()
    }

    /// Starts a photon of source `i` from four uniform numbers; `None` when
    /// the sample carries nothing (outside a spotlight's cone, a port point
    /// the source does not see).
    pub fn start(&self, i: usize, u: [f32; 4], accel: &dyn Intersector) -> Option<Start> {
        match self.list.get(i) {
            Some(e) => {
                let (p, n, d) = e.sample(u)?;
                // Only the cone's share of the photons leaves a spotlight: they carry all its power.
                let power = e.power_at(u).map(|w| w / e.share);
                Some(Start { o: offset_origin(p, n, d), d, s0: 0.0, power, focus: e.focus, distant: false, outside: false })
            }
            None => {
                let sphere = self.sphere?;
                let e = &self.distant[i - self.list.len()];
                let st = e.sample(u, sphere, accel)?;
                let outside = self.ports.is_some() && e.port_surface().is_none();
                Some(Start { o: st.o, d: st.d, s0: st.s0, power: st.power, focus: 0.0, distant: true, outside })
            }
        }
    }

    /// True if an unscattered distant photon along `ray` crosses a port
    /// (in its emission direction) before its `hit` or at it: the port carries that light.
    pub fn crosses_port(&self, ray: &Ray, hit: Option<&Hit>) -> bool {
        self.ports.as_ref().is_some_and(|p| p.crossed(ray, hit))
    }

    /// A diffuse reflection of an outside photon guided towards the ports
    /// (see [`distant`](super::distant)); `None` means sample as usual.
    pub fn guided_diffuse(&self, p: Vec3, n: Vec3, u: [f32; 3]) -> Option<(Vec3, f32)> {
        self.ports.as_ref()?.guided_diffuse(p, n, u)
    }

    /// True if `p` is on the outer side of a port (light from it would enter).
    pub fn faces_port(&self, p: Vec3) -> bool {
        self.ports.as_ref().is_some_and(|ports| ports.faces(p))
    }

    fn local(scene: &Scene, meters_per_unit: f64) -> Vec<Emitter> {
        let mut list = Vec::new();
        // Sources inside instances emit from their place in the world.
        let placed = scene.instanced_in_world(&|m| m.is_some_and(|m| !emitting_sides(scene, m).is_empty()));
        let chains = Chains::new(scene);
        let own = scene.surfaces.iter().enumerate().map(|(i, s)| (i as u32, s));
        let sides = own.chain(placed.iter().map(|(i, s)| (*i, s))).flat_map(|(i, s)| {
            let sides = s.material.map_or(Vec::new(), |m| emitting_sides(scene, m));
            sides.into_iter().map(move |side| (i, s, side))
        });
        for (i, s, (mid, mix)) in sides {
            let mat = scene.material(mid);
            let Some(e) = EmittingMaterial::of(mat) else { continue };
            // A glow of negative radius never lights the scene (ray.html;
            // source.c skips it and its ambient rays discard it): only seen.
            if matches!(mat, Material::Glow { max_rad, .. } if *max_rad < -1e-6) {
                continue;
            }
            let (radiance, cone): (Rgb, Option<(f32, Vec3)>) = (e.radiance, e.spot.map(|s| (s.angle, s.dir)));
            if matches!(s.shape, Shape::Source { .. }) {
                continue; // distant sources are emitted separately
            }
            let Some(sampler) = SurfaceSampler::new(&s.shape) else { continue };
            let area_m2 = sampler.area() as f64 * meters_per_unit * meters_per_unit;
            let (share, cone, focus) = match cone {
                None => (1.0, None, 0.0),
                Some((angle, dir)) => {
                    let axis = dir.normalize_or_zero();
                    let cos_half = (angle.to_radians() * 0.5).cos();
                    // The cone is fixed in space: use the mean normal of the surface.
                    let n = sampler.sample([0.5, 0.5]).1;
                    (cone_share(n, axis, cos_half), Some((axis, cos_half)), dir.length())
                }
            };
            let mut e = Emitter {
                surface: i,
                name: s.name.clone(),
                modifier: s.modifier.clone(),
                kind: mat.type_name(),
                power: [0.0; 3],
                radiance,
                sampler,
                cone,
                focus,
                share,
                pattern: match (scene.materials[mid as usize].modifier, mix) {
                    (None, None) => None,
                    (head, _) => Some((chains.clone(), head)),
                },
                mean: [1.0; 3],
                table: None,
                proximity: match (mat, &s.shape) {
                    (&Material::Glow { max_rad, .. }, &Shape::Sphere { center, .. }) if max_rad > 1e-6 => {
                        Some(Proximity { max_rad, centre: center })
                    }
                    _ => None,
                },
                mix,
                weak: is_weak(mat.type_name()),
            };
            let mut table_mean = [1.0; 3];
            if e.pattern.is_some() {
                let table = PatternTable::new(|u| e.pattern_at(u));
                (e.mean, table_mean) = e.mean_pattern(&table);
                e.table = Some((table, [0.0; 3]));
            }
            e.power = [0, 1, 2].map(|c| radiance[c] as f64 * e.mean[c] * area_m2 * std::f64::consts::PI * share);
            // Photons weighted by the table carry the pattern's mean power in all.
            if let Some((_, per)) = &mut e.table {
                *per = [0, 1, 2].map(|c| if table_mean[c] > 0.0 { e.power[c] / table_mean[c] } else { 0.0 });
            }
            if e.power.iter().all(|&p| p <= 0.0) {
                continue;
            }
            list.push(e);
        }
        list
    }

    /// True if the unscattered light of source `i` passes an `illum` (by
    /// its alternate): a `light`, a `spotlight` or a distant `light`; that
    /// of glows and illums stops there (see the module notes).
    pub fn passes_illums(&self, i: usize) -> bool {
        match self.list.get(i) {
            Some(e) => !e.is_weak(),
            None => self.distant.get(i - self.list.len()).is_some_and(|e| !is_weak(e.kind)),
        }
    }

    /// Power of all sources, W per channel. With ports the `@outside`
    /// disks include light that is then dropped where it crosses a port
    /// unscattered (the port entries carry it), so this exceeds what enters.
    pub fn total_power(&self) -> [f64; 3] {
        let powers = self.list.iter().map(|e| e.power).chain(self.distant.iter().map(|e| e.power));
        powers.fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
    }

    /// Picks a source for uniform `u`: returns its index and the probability.
    pub fn pick(&self, u: f32) -> (usize, f64) {
        let u = u as f64;
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        (i, self.cdf[i] - lo)
    }
}

/// The emitting materials of material `mid`: itself, or the sides of a
/// `mixfunc` that emit, each with the mixture's coefficient and whether it
/// is the foreground. (Radiance blends a mixture's sides; photons and
/// shadow rays take the emitting side's light times its share.)
fn emitting_sides(scene: &Scene, mid: u32) -> Vec<(u32, Option<(ModifierId, bool)>)> {
    match *scene.material(mid) {
        Material::Illum { .. } if scene.illum_as_alternate => Vec::new(),
        Material::Mix { fore, back, coef } => [(fore, true), (back, false)]
            .into_iter()
            .filter_map(|(side, is_fore)| side.filter(|&m| EmittingMaterial::of(scene.material(m)).is_some()).map(|m| (m, Some((coef, is_fore)))))
            .collect(),
        ref m if EmittingMaterial::of(m).is_some() => vec![(mid, None)],
        _ => Vec::new(),
    }
}

/// Radiance's weak source types (`weaksrcmat`): `glow` and `illum`.
pub fn is_weak(kind: &str) -> bool {
    matches!(kind, "glow" | "illum")
}

pub fn mean3(c: [f64; 3]) -> f64 {
    (c[0] + c[1] + c[2]) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_glow_does_not_emit() {
        // ray.html: "If maxrad is negative, then the surface will never contribute to scene illumination."
        let text = "void glow seen 0 0 4 1 1 1 -1\nseen sphere a 0 0 4 0 0 0 1\n\
                    void glow lit 0 0 4 1 1 1 0.5\nlit sphere b 0 0 4 5 0 0 1\n\
                    void glow ambient 0 0 4 1 1 1 0\nambient sphere c 0 0 4 10 0 0 1\n";
        let scene = crate::scene::parser::parse_str(text, "glows.rad", &Default::default()).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        let names: Vec<&str> = emitters.list.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["b", "c"]);
    }

    #[test]
    fn patterned_lamp_emits_its_mean_power() {
        // A unit square facing down under brightfunc Dz (the ray towards the
        // lamp looks up): radiance L cos θ, power L·A·π·2/3, the mean of
        // cos θ over cosine-distributed directions being 2/3.
        let text = "void brightfunc cos 2 Dz .\n0\n0\ncos light lamp 0 0 3 10 10 10\n\
                    lamp polygon l 0 0 12 0 0 1 0 1 1 1 1 1 1 0 1\n";
        let scene = crate::scene::parser::parse_str(text, "lamp.rad", &Default::default()).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        let e = &emitters.list[0];
        let want = 10.0 * std::f64::consts::PI * 2.0 / 3.0;
        assert!((e.power[0] / want - 1.0).abs() < 2e-3, "{:?} vs {want}", e.power);
        // The photons' powers average to it, on a stratified grid apart from the quadrature.
        let m = 20;
        let mut sum = 0.0;
        for i in 0..m * m * m * m {
            let u = [i % m, i / m % m, i / (m * m) % m, i / (m * m * m)].map(|k| (k as f32 + 0.5) / m as f32);
            sum += e.power_at(u)[0];
        }
        let mean = sum / (m * m * m * m) as f64;
        assert!((mean / want - 1.0).abs() < 2e-3, "{mean} vs {want}");
    }

    #[test]
    fn the_glowing_side_of_a_mixture_emits_its_share() {
        // torus.rad's stripes: a mixfunc of a glow (where x > 0.5 on a unit
        // square) and a plastic. The glow's half emits L·π·A/2, and the
        // photons' table sends nothing from the plastic half.
        let text = "void glow red 0 0 4 4 2 1 0
void plastic grey 0 0 5 .5 .5 .5 0 0
                    void mixfunc striped 4 red grey if(Px-.5,1,0) .
0
0
                    striped polygon s 0 0 12 0 0 0 1 0 0 1 1 0 0 1 0
";
        let scene = crate::scene::parser::parse_str(text, "mix.rad", &Default::default()).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        assert_eq!(emitters.list.len(), 1);
        let e = &emitters.list[0];
        assert_eq!(e.kind, "glow");
        let want = 4.0 * std::f64::consts::PI * 0.5;
        assert!((e.power[0] / want - 1.0).abs() < 0.01, "{:?} vs {want}", e.power);
        assert_eq!(e.radiance_towards(Vec3::new(0.75, 0.5, 0.0), Vec3::Z, Vec3::Z), [4.0, 2.0, 1.0]);
        assert_eq!(e.radiance_towards(Vec3::new(0.25, 0.5, 0.0), Vec3::Z, Vec3::Z), [0.0; 3]);
        assert!(e.power_at([0.1, 0.5, 0.5, 0.5])[0] < 0.05 * e.power_at([0.9, 0.5, 0.5, 0.5])[0]);
    }

    #[test]
    fn spotlight_share_matches_solid_angle_formula() {
        // Cone about the normal: the cosine-weighted share is sin²(half-angle).
        let share = cone_share(Vec3::Z, Vec3::Z, (30f32).to_radians().cos());
        assert!((share - 0.25).abs() < 0.003, "{share}");
    }
}
