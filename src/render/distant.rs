//! Direct light of distant sources (the sun, the sky and ground glows) by
//! shadow rays, on the photons' time origin (see
//! [`photons::distant`](crate::photons::distant)): light from direction ω
//! reaches p after the path length `s(ω) = R − (p − C)·ω` (C, R: the
//! emission sphere), exactly what a photon arriving at p unscattered carries.
//!
//! * A **narrow** source (half-angle ≤ [`NARROW_DEG`], the sun) is sampled
//!   uniformly over its cone in stratified cells of equal solid angle Ω/k:
//!   each unoccluded ray adds `L(ω) cos θ Ω / k`.
//! * The **wide** sources (sky, ground) are summed into one radiance
//!   `L(ω)` (each source inside its own cone). Without ports, k stratified
//!   cosine-weighted directions each add `π L(ω) / k`. With ports each port
//!   polygon is sampled by area as well (`L cos θ cos θ_q A / (d² k)`). A
//!   direction through a port belongs to the first port it crosses, and is
//!   shared between that port's strategy and the hemisphere's by the
//!   balance heuristic (Veach's multiple importance sampling): area
//!   sampling alone is unbounded for points near the port (a window's
//!   blinds and sill, d² → 0), cosine sampling alone misses small openings.
//!
//! A ray counts with what passes to infinity: all if nothing is in its
//! way (ports are antimatter, absent from the accelerator), the
//! transmission of the glass and trans it crosses (see
//! [`shadow`](super::shadow)), nothing if another surface stops it. Each
//! sample reports the path lengths of a 16 × 16 grid over its stratum (for
//! bins), or of its 3 × 3 corners together with the integrand there (for
//! windows), as the local sources do.

use crate::base::sampling::{basis, cosine_hemisphere, Rng};
use crate::geometry::shapes::SurfaceSampler;
use crate::geometry::{offset_origin, Backend, Intersector, Ray};
use crate::render::shadow::Shadow;
use crate::photons::distant::{DistantEmitter, EmissionSphere};
use crate::photons::emitter::{is_weak, Emitters};
use crate::scene::{Rgb, Scene};
use glam::{DVec3, Vec3};

/// Sources of at most this half-angle (degrees) are sampled over their cone.
pub const NARROW_DEG: f64 = 5.0;

/// For bins, a stratum's arrivals are taken at (GRID_BLOCKS · SUB)² points
/// of it, reported in blocks of SUB² (cheap: no ray, one dot product each).
const GRID_BLOCKS: usize = 4;

/// One port polygon or ring, sampled by area.
struct Port {
    surface: u32,
    sampler: SurfaceSampler,
    area: f64,
}

/// The ports of a scene and an accelerator over them alone.
struct PortSet {
    ports: Vec<Port>,
    accel: Box<dyn Intersector>,
}

/// The distant sources to sample and where their time origin is.
pub struct DistantDirect<'a> {
    narrow: Vec<&'a DistantEmitter>,
    wide: Vec<&'a DistantEmitter>,
    ports: Option<PortSet>,
    center: DVec3,
    radius: f64,
    /// Whether the wide sources are all weak, all not, or both (`None`), see `samples`.
    wide_weak: Option<bool>,
}

/// How one direct sample reports its arrival (see `direct::Times`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Report {
    None,
    Grid,
    Corners,
}

/// A direction sampler over the unit square: the direction at u and the
/// integrand per unit of the square's measure there (0 where it adds nothing).
type DirAt<'f> = &'f dyn Fn([f32; 2]) -> (DVec3, f32);

impl<'a> DistantDirect<'a> {
    /// The distant sources of `emitters` whose `source` surfaces `include`
    /// accepts, with the scene surfaces named `port_names` as ports. `None`
    /// when no distant source is included.
    pub fn new(scene: &Scene, emitters: &'a Emitters, include: &dyn Fn(u32) -> bool, port_names: &[String]) -> anyhow::Result<Option<DistantDirect<'a>>> {
        let Some(EmissionSphere { center, radius }) = emitters.sphere else { return Ok(None) };
        let (mut narrow, mut wide) = (Vec::new(), Vec::new());
        let mut seen = Vec::new();
        for e in &emitters.distant {
            if seen.contains(&e.surface) || !include(e.surface) {
                continue;
            }
            seen.push(e.surface);
            let (_, cos_max) = e.cone();
            if cos_max >= NARROW_DEG.to_radians().cos() {
                narrow.push(e);
            } else {
                wide.push(e);
            }
        }
        if narrow.is_empty() && wide.is_empty() {
            return Ok(None);
        }
        let is_port: Vec<bool> = scene.surfaces.iter().map(|s| port_names.contains(&s.name)).collect();
        let ports: Vec<Port> = scene
            .surfaces
            .iter()
            .enumerate()
            .filter(|(i, _)| is_port[*i])
            .filter_map(|(i, s)| SurfaceSampler::new(&s.shape).map(|sampler| Port { surface: i as u32, area: sampler.area() as f64, sampler }))
            .collect();
        let ports = if ports.is_empty() || wide.is_empty() {
            None
        } else {
            // Hit indices past the scene's own surfaces are instanced: never ports.
            Some(PortSet { ports, accel: crate::geometry::build(scene, &|i| is_port.get(i).copied().unwrap_or(false), Backend::Bvh)? })
        };
        let wide_weak = match (wide.iter().any(|e| is_weak(e.kind)), wide.iter().all(|e| is_weak(e.kind))) {
            (true, false) => None,
            (_, all) => Some(all),
        };
        Ok(Some(DistantDirect { narrow, wide, ports, center: center.as_dvec3(), radius: radius as f64, wide_weak }))
    }

    /// Path length of the plane wave from direction `w` at `p`.
    fn path(&self, p: Vec3, w: DVec3) -> f64 {
        self.radius - (p.as_dvec3() - self.center).dot(w)
    }

    /// A lower bound on the path length of any included source's light at `p`.
    pub fn earliest_path(&self, p: Vec3) -> f64 {
        let v = p.as_dvec3() - self.center;
        let len = v.length();
        self.narrow
            .iter()
            .chain(&self.wide)
            .map(|e| {
                let (axis, cos_max) = e.cone();
                // The largest (p − C)·ω over the cone: |v| cos(max(0, β − α)).
                let beta = (v.dot(axis) / len.max(1e-30)).clamp(-1.0, 1.0).acos();
                let reach = len * (beta - cos_max.clamp(-1.0, 1.0).acos()).max(0.0).cos();
                self.radius - reach
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The wide sources' radiance from `w`, of the weak ones only or the
    /// others only if `weak` says which.
    fn wide_radiance(&self, w: DVec3, weak: Option<bool>) -> [f64; 3] {
        self.wide.iter().filter(|e| weak.is_none_or(|k| is_weak(e.kind) == k)).fold([0.0; 3], |a, e| {
            let l = e.radiance(w);
            [a[0] + l[0], a[1] + l[1], a[2] + l[2]]
        })
    }

    /// The first port `ray` crosses, if any.
    fn first_port(&self, ray: &Ray) -> Option<u32> {
        self.ports.as_ref()?.accel.intersect(ray, f32::INFINITY).map(|h| h.surface)
    }

    /// The balance-heuristic weight of the hemisphere strategy along unit
    /// `ray.d` (cosine `cos_r` to the normal): 1 unless it crosses a port,
    /// whose area sampling has density d² / (A cos θ_q) there.
    fn hemisphere_weight(&self, ray: &Ray, cos_r: f64) -> f32 {
        let Some(ports) = &self.ports else { return 1.0 };
        let Some(h) = ports.accel.intersect(ray, f32::INFINITY) else { return 1.0 };
        let Some(port) = ports.ports.iter().find(|q| q.surface == h.surface) else { return 1.0 };
        let p_port = (h.t as f64).powi(2) / (port.area * ray.d.dot(h.n).abs() as f64).max(1e-30);
        let p_hemi = cos_r / std::f64::consts::PI;
        (p_hemi / (p_hemi + p_port)) as f32
    }

    /// Calls `f(irradiance share in W/m², path lengths)` for every
    /// unoccluded shadow sample of the distant sources from `q.p` (normal
    /// `q.n`) in the strata `q` names; path lengths as `q.report` asks (see
    /// the module notes).
    pub(crate) fn samples(&self, q: &Strata, rng: &mut Rng, f: &mut dyn FnMut(Rgb, &[f32])) {
        let strata = Strata { k: q.k.max(1), ..*q };
        let n = q.n;
        for e in &self.narrow {
            let shadow = q.shadow.aimed_at_weak(is_weak(e.kind));
            let strata = Strata { shadow: &shadow, ..strata };
            let (axis, cos_max) = e.cone();
            let omega = std::f64::consts::TAU * (1.0 - cos_max);
            let (t, b) = basis64(axis);
            let dir = |u: [f32; 2]| {
                let z = 1.0 - u[0] as f64 * (1.0 - cos_max);
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = std::f64::consts::TAU * u[1] as f64;
                let w = (t * (r * phi.cos()) + b * (r * phi.sin()) + axis * z).normalize();
                let cos_r = w.dot(n.as_dvec3()).max(0.0);
                (w, (cos_r * omega) as f32)
            };
            self.stratified(&strata, &dir, &|w| e.radiance(w), &|_| 1.0, rng, f);
        }
        if self.wide.is_empty() {
            return;
        }
        // Illums stop the rays aimed at glows but not the others' (see
        // `shadow`): where both kinds are wide and an illum may be in the
        // way, each kind takes its own rays.
        let groups: &[Option<bool>] = match self.wide_weak {
            None if q.shadow.illums_stop_weak() => &[Some(true), Some(false)],
            _ => &[None],
        };
        for &group in groups {
            let aimed = q.shadow.aimed_at_weak(group.or(self.wide_weak).unwrap_or(true));
            self.wide_samples(&Strata { shadow: &aimed, ..strata }, group, rng, f);
        }
    }

    /// The samples of the wide sources (all, or the weak or the others only, see `wide_radiance`).
    fn wide_samples(&self, strata: &Strata, group: Option<bool>, rng: &mut Rng, f: &mut dyn FnMut(Rgb, &[f32])) {
        let (p, n) = (strata.p, strata.n);
        let hemi = |u: [f32; 2]| (cosine_hemisphere(n, u).as_dvec3(), std::f32::consts::PI);
        let weight = |ray: &Ray| self.hemisphere_weight(ray, ray.d.dot(n) as f64);
        let radiance = |w: DVec3| self.wide_radiance(w, group);
        self.stratified(strata, &hemi, &radiance, &weight, rng, f);
        let Some(ports) = &self.ports else { return };
        for port in &ports.ports {
            let area = port.area;
            let dir = |u: [f32; 2]| {
                let (q, nq) = port.sampler.sample(u);
                let v = (q - p).as_dvec3();
                let d2 = v.length_squared();
                let w = v / d2.sqrt();
                let cos_r = w.dot(n.as_dvec3()).max(0.0);
                let cos_q = w.dot(nq.as_dvec3()).abs();
                // Integrand over the port's area, times this strategy's balance weight.
                let p_port = d2 / (area * cos_q).max(1e-30);
                let p_hemi = cos_r / std::f64::consts::PI;
                (w, (cos_r * cos_q * area / d2.max(1e-30) * p_port / (p_port + p_hemi)) as f32)
            };
            let mine = |ray: &Ray| if self.first_port(ray) == Some(port.surface) { 1.0 } else { 0.0 };
            self.stratified(strata, &dir, &radiance, &mine, rng, f);
        }
    }

    /// One strategy's stratified samples: `dir` maps the unit square to
    /// directions and their integrand per measure, `radiance` is the
    /// sources' radiance, `weight` the strategy's share of a ray (0: not its own).
    fn stratified(&self, s: &Strata, dir: DirAt, radiance: &dyn Fn(DVec3) -> [f64; 3], weight: &dyn Fn(&Ray) -> f32, rng: &mut Rng, f: &mut dyn FnMut(Rgb, &[f32])) {
        let (p, n) = (s.p, s.n);
        let side = (s.k as f32).sqrt().ceil() as u32;
        let scale = s.part.1 as f32 / s.k as f32;
        for i in (s.part.0..s.k).step_by(s.part.1 as usize) {
            let cell = (i + s.rotate.wrapping_mul(7)) % (side * side);
            let (cx, cy) = ((cell % side) as f32, (cell / side) as f32);
            let u = [(cx + rng.next_f32()) / side as f32, (cy + rng.next_f32()) / side as f32];
            let (w, g) = dir(u);
            if g <= 0.0 {
                continue;
            }
            let l = radiance(w);
            if l.iter().all(|&v| v <= 0.0) {
                continue;
            }
            let wf = w.as_vec3();
            let ray = Ray::new(offset_origin(p, n, wf), wf);
            let mis = weight(&ray);
            if mis <= 0.0 {
                continue;
            }
            let Some(through) = s.shadow.transmittance(&ray, f32::INFINITY) else { continue };
            let mut share = l.map(|v| v as f32 * g * mis * scale);
            if through != [1.0; 3] {
                share = [0, 1, 2].map(|c| share[c] * through[c]);
            }
            match s.report {
                Report::None => f(share, &[]),
                Report::Grid => {
                    // A fine grid: the sky's arrivals spread over tens of ns
                    // across one stratum, so coarse grids show as rings in bins.
                    const SUB: usize = super::direct::SUB;
                    let fine = SUB * GRID_BLOCKS;
                    let h = 1.0 / (side as usize * fine) as f32;
                    let part = share.map(|v| v / (GRID_BLOCKS * GRID_BLOCKS) as f32);
                    for block in 0..GRID_BLOCKS * GRID_BLOCKS {
                        let (bx, by) = (block % GRID_BLOCKS * SUB, block / GRID_BLOCKS * SUB);
                        let paths: [f32; SUB * SUB] = std::array::from_fn(|j| {
                            let (ix, iy) = (bx + j % SUB, by + j / SUB);
                            let u = [(cx * fine as f32 + ix as f32 + 0.5) * h, (cy * fine as f32 + iy as f32 + 0.5) * h];
                            self.path(p, dir(u).0) as f32
                        });
                        f(part, &paths);
                    }
                }
                Report::Corners => {
                    const G: usize = super::direct::SPAN + 1;
                    let span = (side as usize * super::direct::SPAN) as f32;
                    let mut vals = [0.0f32; 2 * G * G];
                    for j in 0..G * G {
                        let u = [(cx * super::direct::SPAN as f32 + (j % G) as f32) / span, (cy * super::direct::SPAN as f32 + (j / G) as f32) / span];
                        let (w, g) = dir(u);
                        vals[j] = self.path(p, w) as f32;
                        vals[G * G + j] = g * crate::photons::emitter::mean3(radiance(w)) as f32;
                    }
                    f(share, &vals);
                }
            }
        }
    }
}

/// A query of [`DistantDirect::samples`]: where, which strata and what it
/// reports.
#[derive(Clone, Copy)]
pub(crate) struct Strata<'a> {
    pub shadow: &'a Shadow<'a>,
    pub p: Vec3,
    pub n: Vec3,
    /// Strata per narrow source, per hemisphere and per port.
    pub k: u32,
    /// Shifts the strata between calls.
    pub rotate: u32,
    /// Only the strata ≡ `part.0` mod `part.1` (shares scaled by `part.1`).
    pub part: (u32, u32),
    pub report: Report,
}

fn basis64(n: DVec3) -> (DVec3, DVec3) {
    let (t, _) = basis(n.as_vec3());
    // Re-orthogonalise in f64 so the narrow cone keeps its exact solid angle.
    let t = (t.as_dvec3() - n * n.dot(t.as_dvec3())).normalize();
    (t, n.cross(t))
}
