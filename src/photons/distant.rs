//! Distant sources (sun, sky, ground) as photon emitters, and photon ports.
//!
//! A distant source is a `source` surface (unit direction ω towards the
//! source, full angle α) whose material is `light` or `glow`, optionally
//! modified by a sky pattern: its radiance towards the scene from direction
//! ω is `L(ω) = colour × pattern(ω)` (pattern 1 when absent). Light from it
//! crosses an aperture of area A with power `Φ = A ∫ L(ω) cos θ dω` over the
//! source's cone, θ being the angle to the aperture's normal. Apertures:
//!
//! * the **emission disk**: radius R_s, perpendicular to ω, tangent on the
//!   source side to the sphere of radius R_s (just larger than the scene's
//!   bounding sphere, centre C). Here cos θ = 1 and A = π R_s².
//! * a **photon port** (`-apo MOD`): a planar polygon or ring whose emission
//!   normal n points into the interior; only directions with ω·n < 0 (from
//!   outside) cross it, with cos θ = −ω·n. A port photon carries what the
//!   source sends through the port *unscattered*: if the ray from the port
//!   point back towards ω meets any surface, the photon is dropped.
//!
//! With ports, ports change only where distant photons start; the emission
//! disk still emits (entries `NAME@outside`) so light reflected by the
//! ground or by neighbouring walls into an opening is kept (Radiance drops
//! it). To count each path once, a distant photon that has not yet met any
//! surface is dropped when it crosses a port in that port's emission
//! direction: that light is exactly what the port emits. Every unscattered
//! path is thus carried by the last port it crosses (or by the disk before
//! the first one), and every scattered path by whichever photon scattered.
//!
//! Light scattered outside reaches an opening rarely (the ground in front of
//! a window is a small part of the ground), so photons from the disks are
//! *guided* at diffuse reflections on the outer side of a port: with
//! probability [`GUIDE_SHARE`] the direction aims at a uniform point of the
//! ports facing that point, otherwise it is cosine-distributed; the flux is
//! weighted by `(cos θ / π) / pdf_mix`, with `pdf_mix` the mixture's density
//! in that direction (both strategies counted), so the result is unchanged
//! and the weight never exceeds `1 / (1 − GUIDE_SHARE)`. The first such
//! reflection also splits the photon (`photons::trace`), so that the light
//! reflected in enters as photons about as heavy as the ports' own.
//!
//! For the same reason, with ports half the disk photons ([`SPOT_SHARE`])
//! start in spots of the emission plane in front of each port (radius 3 ×
//! √area), weighted by the density of the mixture.
//!
//! Directions are drawn from a table over the source's cone, (cos θ', φ)
//! about its axis in equal solid-angle cells, each weighted by the mean of
//! `pattern × cos θ` over 2×2 points; the photon's flux is `A · L(ω) cos θ /
//! pdf(ω)`, so the estimate is unbiased whatever the table's resolution.
//!
//! Time origin: t = 0 when the source's plane wavefront reaches the plane
//! `(x − C)·ω = R_s`, the plane of the emission disk. A photon starting at p
//! (on the disk or on a port) starts with path length `s = R_s − (p − C)·ω`,
//! so ports do not shift arrival times.

use crate::geometry::shapes::SurfaceSampler;
use crate::geometry::{offset_origin, Hit, Intersector, Ray};
use crate::base::sampling::{concentric_disk, cosine_hemisphere};
use crate::scene::sky::SkyFunc;
use crate::scene::{ModifierId, Scene, Shape};
use crate::shading::patterns::{Chains, PatternContext};
use crate::shading::emitters::Emitter;
use glam::{DVec3, Vec3};

/// Which side of a port emits (Radiance's `-apo`, `-apo+`, `-apo-`, `-apo0`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortSide {
    /// Into the half-space the surface normal points to (the default).
    Forward,
    /// Into the half-space behind the surface.
    Backward,
    /// Both sides.
    Both,
}

impl PortSide {
    /// True if a photon travelling along `d` across a port with front normal `n` is one the port emits.
    pub fn emits(self, d: Vec3, n: Vec3) -> bool {
        match self {
            PortSide::Forward => d.dot(n) > 0.0,
            PortSide::Backward => d.dot(n) < 0.0,
            PortSide::Both => true,
        }
    }
}

/// A port modifier and the side its surfaces emit from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PortSpec {
    pub modifier: String,
    pub side: PortSide,
}

/// A piecewise-constant direction density over a cone: rows of equal
/// Δ(cos θ') from the axis, columns of equal Δφ (cells of equal solid angle).
struct DirTable {
    axis: DVec3,
    t: DVec3,
    b: DVec3,
    cos_max: f64,
    nu: usize,
    nphi: usize,
    /// Cumulative row weights, normalised to end at 1.
    rows: Vec<f64>,
    /// Per row, cumulative cell weights normalised to end at 1.
    cells: Vec<f64>,
    /// Cell weights (mean of f over the cell).
    w: Vec<f64>,
    /// Σ w · (cell solid angle): the table's estimate of ∫ f dω.
    integral: f64,
}

fn basis64(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

impl DirTable {
    /// Tabulates `f` (≥ 0) over the cone of half-angle with cosine `cos_max`
    /// about unit `axis`. Cells where `f` vanished at every test point keep
    /// a small floor so that no direction with f > 0 has zero density.
    fn new(axis: DVec3, cos_max: f64, f: &dyn Fn(DVec3) -> f64) -> Option<DirTable> {
        let (t, b) = basis64(axis);
        let (nu, nphi) = if cos_max > 0.996 { (4, 8) } else { (48, 96) };
        let du = (1.0 - cos_max) / nu as f64;
        let dphi = std::f64::consts::TAU / nphi as f64;
        let mut tab = DirTable {
            axis,
            t,
            b,
            cos_max,
            nu,
            nphi,
            rows: Vec::new(),
            cells: vec![0.0; nu * nphi],
            w: vec![0.0; nu * nphi],
            integral: 0.0,
        };
        let mut max_w = 0.0f64;
        for i in 0..nu {
            for j in 0..nphi {
                let mut sum = 0.0;
                for (a, c) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    sum += f(tab.dir(i, j, a, c)).max(0.0);
                }
                tab.w[i * nphi + j] = sum / 4.0;
                max_w = max_w.max(sum / 4.0);
            }
        }
        if max_w <= 0.0 {
            return None;
        }
        let floor = max_w * 1e-4;
        let mut acc = 0.0;
        for i in 0..nu {
            let row = &mut tab.w[i * nphi..(i + 1) * nphi];
            let mut racc = 0.0;
            for (j, w) in row.iter_mut().enumerate() {
                *w = w.max(floor);
                racc += *w;
                tab.cells[i * nphi + j] = racc;
            }
            for c in &mut tab.cells[i * nphi..(i + 1) * nphi] {
                *c /= racc;
            }
            acc += racc;
            tab.rows.push(acc);
        }
        for r in &mut tab.rows {
            *r /= acc;
        }
        tab.integral = acc * du * dphi;
        Some(tab)
    }

    /// Direction at fractional position (`a`, `c`) inside cell (`i`, `j`).
    fn dir(&self, i: usize, j: usize, a: f64, c: f64) -> DVec3 {
        let u = 1.0 - (i as f64 + a) * (1.0 - self.cos_max) / self.nu as f64;
        let phi = (j as f64 + c) * std::f64::consts::TAU / self.nphi as f64;
        let r = (1.0 - u * u).max(0.0).sqrt();
        (self.t * (r * phi.cos()) + self.b * (r * phi.sin()) + self.axis * u).normalize()
    }

    /// A direction and its density (per steradian) from two uniform numbers.
    fn sample(&self, u: [f32; 2]) -> (DVec3, f64) {
        let pick = |cdf: &[f64], x: f64| {
            let i = cdf.partition_point(|&c| c <= x).min(cdf.len() - 1);
            let lo = if i == 0 { 0.0 } else { cdf[i - 1] };
            (i, ((x - lo) / (cdf[i] - lo)).clamp(0.0, 1.0))
        };
        let (i, a) = pick(&self.rows, u[0] as f64);
        let (j, c) = pick(&self.cells[i * self.nphi..(i + 1) * self.nphi], u[1] as f64);
        let cell_omega = (1.0 - self.cos_max) / self.nu as f64 * std::f64::consts::TAU / self.nphi as f64;
        let total: f64 = self.integral / cell_omega;
        (self.dir(i, j, a, c), self.w[i * self.nphi + j] / (total * cell_omega))
    }
}

/// Where a distant emitter's photons start.
enum Aperture {
    /// The emission disk perpendicular to the source direction; with ports,
    /// `spots` (port centre, radius) where more photons start.
    Disk { spots: Vec<(DVec3, f64)> },
    /// A port: its surface, the emission normal (into the interior) and
    /// whether the port surface itself scatters (then photons start outside it).
    Port {
        surface: u32,
        sampler: SurfaceSampler,
        normal: Vec3,
        opaque: bool,
    },
}

/// One distant source seen through one aperture.
pub struct DistantEmitter {
    /// `sun`, or `sun@window` / `sun@outside` when ports are used.
    pub name: String,
    /// The material's modifier name, or the source's name when ports split it
    /// (so `--source sun` selects every part).
    pub modifier: String,
    pub kind: &'static str,
    /// Index of the `source` surface.
    pub surface: u32,
    /// Power through the aperture per channel, W (the table's quadrature).
    pub power: [f64; 3],
    color: [f64; 3],
    pattern: Option<SkyPattern>,
    table: DirTable,
    aperture: Aperture,
    /// Square metres per square scene unit.
    m2: f64,
}

/// The pattern of a distant source: a native sky function, or any chain.
#[derive(Clone)]
enum SkyPattern {
    Native(SkyFunc),
    Chain(Chains, ModifierId),
}

impl SkyPattern {
    /// The factor per channel for unit direction `w` towards the source
    /// (seen as by a ray leaving the scene along `w`).
    fn eval(&self, w: DVec3) -> [f64; 3] {
        match self {
            SkyPattern::Native(f) => [f.eval(w); 3],
            SkyPattern::Chain(chains, head) => {
                let d = w.as_vec3();
                let at = PatternContext { p: Vec3::ZERO, d, n: -d, uv: glam::Vec2::ZERO, t: 0.0 };
                chains.eval(*head, &at).pcol.map(|c| c as f64)
            }
        }
    }
}

/// Where a distant photon starts, its direction, path length and power
/// (before division by the number of photons and the pick probability).
pub struct DistantStart {
    pub o: Vec3,
    pub d: Vec3,
    pub s0: f32,
    pub power: [f64; 3],
}

/// The sphere around the scene that the emission disk touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmissionSphere {
    pub center: Vec3,
    pub radius: f32,
}

impl EmissionSphere {
    /// Just outside the bounding sphere of the scene's finite surfaces.
    pub fn of(scene: &Scene) -> Option<EmissionSphere> {
        let (lo, hi) = scene.bounds()?;
        let r = (hi - lo).length() * 0.5;
        Some(EmissionSphere {
            center: (lo + hi) * 0.5,
            radius: r * 1.001 + 1e-4 * (1.0 + (lo + hi).abs().max_element()),
        })
    }
}

impl DistantEmitter {
    /// A photon from uniform numbers `u` (direction from `u[0..2]`, position
    /// from `u[2..4]`); `None` when it carries nothing (a port point that
    /// the source cannot see unscattered, or a zero-density tail sample).
    pub fn sample(&self, u: [f32; 4], sphere: EmissionSphere, accel: &dyn Intersector) -> Option<DistantStart> {
        let (w, pdf) = self.table.sample([u[0], u[1]]);
        let omega = w.as_vec3();
        let pattern = self.pattern.as_ref().map_or([1.0; 3], |p| p.eval(w));
        let d = -omega;
        let (o, cos, area) = match &self.aperture {
            Aperture::Disk { spots } => {
                let (t, b) = basis64(w);
                let r = sphere.radius as f64;
                let center = sphere.center.as_dvec3();
                let disk0 = center + w * r;
                // The spot around port j, moved along ω onto the emission plane.
                let spot = |(c, rj): &(DVec3, f64)| (*c + w * (r - (*c - center).dot(w)), *rj);
                let u2 = u[2] as f64;
                let (q0, rq, v) = if u2 < SPOT_SHARE && !spots.is_empty() {
                    let x = u2 / SPOT_SHARE * spots.len() as f64;
                    let j = (x as usize).min(spots.len() - 1);
                    let (q, rj) = spot(&spots[j]);
                    (q, rj, x - j as f64)
                } else {
                    let share = if spots.is_empty() { 0.0 } else { SPOT_SHARE };
                    (disk0, r, (u2 - share) / (1.0 - share))
                };
                let (x, y) = concentric_disk([v.clamp(0.0, 1.0 - 1e-7) as f32, u[3]]);
                let q = q0 + (t * x as f64 + b * y as f64) * rq;
                if (q - disk0).length_squared() > r * r {
                    return None; // beyond the disk no light enters the scene's sphere
                }
                // Density per unit area of the mixture at q (both strategies counted).
                let mut pdf_q = std::f64::consts::PI.recip() / (r * r);
                if !spots.is_empty() {
                    pdf_q *= 1.0 - SPOT_SHARE;
                    for sp in spots {
                        let (c, rj) = spot(sp);
                        if (q - c).length_squared() <= rj * rj {
                            pdf_q += SPOT_SHARE / spots.len() as f64 / (std::f64::consts::PI * rj * rj);
                        }
                    }
                }
                (q.as_vec3(), 1.0, 1.0 / pdf_q)
            }
            Aperture::Port {
                sampler, normal, opaque, ..
            } => {
                let cos = -w.dot(normal.as_dvec3());
                if cos <= 0.0 {
                    return None;
                }
                let (p, _) = sampler.sample([u[2], u[3]]);
                // Outside the port, looking back at the source: anything in
                // the way means this light reaches the port only scattered.
                let outside = offset_origin(p, *normal, omega);
                if accel.occluded(&Ray::new(outside, omega), f32::INFINITY) {
                    return None;
                }
                // A port that scatters (e.g. glazing) is met by the photon like any surface.
                (if *opaque { outside } else { offset_origin(p, *normal, d) }, cos, sampler.area() as f64)
            }
        };
        let s0 = (sphere.radius as f64 - (o.as_dvec3() - sphere.center.as_dvec3()).dot(w)).max(0.0) as f32;
        let k = area * self.m2 * cos / pdf;
        Some(DistantStart {
            o,
            d,
            s0,
            power: [0, 1, 2].map(|c| self.color[c] * pattern[c] * k),
        })
    }

    /// The unit direction towards the source and the cosine of its half-angle.
    pub fn cone(&self) -> (DVec3, f64) {
        (self.table.axis, self.table.cos_max)
    }

    /// Radiance arriving from unit direction `w` (towards the source),
    /// W/sr/m² per channel: colour × pattern inside the cone, 0 outside.
    pub fn radiance(&self, w: DVec3) -> [f64; 3] {
        if w.dot(self.table.axis) < self.table.cos_max {
            return [0.0; 3];
        }
        let k = self.pattern.as_ref().map_or([1.0; 3], |p| p.eval(w));
        [0, 1, 2].map(|c| self.color[c] * k[c])
    }

    /// The port surface this emitter emits from, if any.
    pub fn port_surface(&self) -> Option<u32> {
        match self.aperture {
            Aperture::Port { surface, .. } => Some(surface),
            Aperture::Disk { .. } => None,
        }
    }
}

/// With ports, share of the emission-disk photons that start in the spots
/// in front of the ports (the rest uniformly over the disk); the flux is
/// weighted by the mixture's density, so the result is unchanged.
pub const SPOT_SHARE: f64 = 0.5;

/// Spot radius in units of the square root of the port's area.
const SPOT_RADIUS: f64 = 3.0;

/// Probability that a guided diffuse reflection aims at a port.
pub const GUIDE_SHARE: f32 = 0.5;

/// One emitting side of a port, for guiding.
struct PortFace {
    surface: u32,
    sampler: SurfaceSampler,
    /// Emission normal (into the interior) and a point of the plane.
    normal: Vec3,
    point: Vec3,
    area: f32,
}

impl PortFace {
    /// True if `p` is on the outer side of this face (light from `p` would enter through it).
    fn faces(&self, p: Vec3) -> bool {
        (p - self.point).dot(self.normal) < 0.0
    }
}

/// Port surfaces, for dropping unscattered distant photons that cross them
/// and for guiding photons scattered outside towards them.
pub struct Ports {
    accel: Box<dyn Intersector>,
    /// Emitting side per scene surface (`None` = not a port).
    side: Vec<Option<PortSide>>,
    faces: Vec<PortFace>,
}

impl Ports {
    /// True if the outer side of some port face contains `p`.
    pub fn faces(&self, p: Vec3) -> bool {
        self.faces.iter().any(|f| f.faces(p))
    }

    /// Total area of the port faces whose outer side contains `p`.
    fn facing_area(&self, p: Vec3) -> f32 {
        self.faces.iter().filter(|f| f.faces(p)).map(|f| f.area).sum()
    }

    /// Density (per sr) of aiming from `p` along unit `d` at a uniform
    /// point of the facing ports, whose total area is `area`.
    fn port_pdf(&self, p: Vec3, n: Vec3, d: Vec3, area: f32) -> f32 {
        let mut r = Ray::new(offset_origin(p, n, d), d);
        let mut pdf = 0.0;
        for _ in 0..16 {
            let Some(h) = self.accel.intersect(&r, f32::INFINITY) else { break };
            let cos = d.dot(h.n).abs();
            if cos > 0.0 && self.faces.iter().any(|f| f.surface == h.surface && f.faces(p)) {
                pdf += (h.p - p).length_squared() / (cos * area);
            }
            r.o = offset_origin(h.p, h.n, d);
        }
        pdf
    }

    /// A guided diffuse reflection at `p` (normal `n` on the side the photon
    /// is on) from three uniform numbers: the direction and the factor
    /// `(cos θ / π) / pdf_mix` that replaces cosine sampling's 1. `None`
    /// when no port faces `p` (use ordinary sampling) — checked first — or
    /// when the direction goes below the surface (the photon is absorbed:
    /// `Some((d, 0))`).
    pub fn guided_diffuse(&self, p: Vec3, n: Vec3, u: [f32; 3]) -> Option<(Vec3, f32)> {
        let area = self.facing_area(p);
        if area <= 0.0 {
            return None;
        }
        let d = if u[0] < GUIDE_SHARE {
            // Choose a facing port by area; reuse the rest of u[1] inside it.
            let mut pick = u[1] * area;
            let mut chosen = None;
            for f in self.faces.iter().filter(|f| f.faces(p)) {
                chosen = Some((f, (pick / f.area).clamp(0.0, 1.0 - f32::EPSILON)));
                if pick < f.area {
                    break;
                }
                pick -= f.area;
            }
            let (face, v) = chosen?;
            let (q, _) = face.sampler.sample([v, u[2]]);
            (q - p).normalize_or_zero()
        } else {
            cosine_hemisphere(n, [u[1], u[2]])
        };
        let cos = d.dot(n);
        if cos <= 0.0 {
            return Some((d, 0.0));
        }
        let cos_pdf = cos * std::f32::consts::FRAC_1_PI;
        let mix = (1.0 - GUIDE_SHARE) * cos_pdf + GUIDE_SHARE * self.port_pdf(p, n, d, area);
        Some((d, cos_pdf / mix))
    }

    /// True if the ray crosses a port in its emission direction before its
    /// `hit`, or at it: the hit surface itself (glazing used as its own
    /// port), or a port coinciding with it (`tmax` slightly extended).
    pub fn crossed(&self, ray: &Ray, hit: Option<&Hit>) -> bool {
        if let Some(h) = hit {
            if self.side.get(h.surface as usize).copied().flatten().is_some_and(|s| s.emits(ray.d, h.n)) {
                return true;
            }
        }
        let tmax = hit.map_or(f32::INFINITY, |h| h.t);
        let end = if tmax.is_finite() {
            ray.at(tmax * (1.0 + 1e-5) + 1e-6)
        } else {
            Vec3::INFINITY
        };
        let mut r = *ray;
        let mut t = if tmax.is_finite() {
            tmax * (1.0 + 1e-5) + 1e-6
        } else {
            f32::INFINITY
        };
        for _ in 0..64 {
            let Some(h) = self.accel.intersect(&r, t) else { return false };
            // Ports are the scene's own surfaces, never instanced ones.
            if self.side.get(h.surface as usize).copied().flatten().is_some_and(|s| s.emits(r.d, h.n)) {
                return true;
            }
            r.o = offset_origin(h.p, h.n, r.d);
            if end.is_finite() {
                t = (end - r.o).dot(r.d) / r.d.length_squared();
                if t <= 0.0 {
                    return false;
                }
            }
        }
        false
    }
}

/// The distant sources of a scene: `(surface index, material id)`.
fn distant_sources(scene: &Scene) -> impl Iterator<Item = (u32, u32)> + '_ {
    scene.surfaces.iter().enumerate().filter_map(|(i, s)| match (&s.shape, s.material) {
        // Spotlights cannot be distant.
        (Shape::Source { .. }, Some(m)) if Emitter::of(scene.material(m)).is_some_and(|e| e.spot.is_none()) => {
            Some((i as u32, m))
        }
        _ => None,
    })
}

/// Builds the distant emitters: one per source over the emission disk, and
/// with ports one per source and port side plus the disk (`@outside`).
/// `responses_transparent(i)` tells whether surface `i` lets light through untouched.
pub fn distant_emitters(
    scene: &Scene,
    meters_per_unit: f64,
    sphere: Option<EmissionSphere>,
    ports: &[PortSpec],
    transparent: &dyn Fn(usize) -> bool,
) -> anyhow::Result<(Vec<DistantEmitter>, Option<Ports>)> {
    let m2 = meters_per_unit * meters_per_unit;
    let mut port_faces: Vec<(u32, SurfaceSampler, Vec3, String)> = Vec::new();
    let mut guide = Vec::new();
    let mut side = vec![None; scene.surfaces.len()];
    for spec in ports {
        let mut found = false;
        for (i, s) in scene.surfaces.iter().enumerate() {
            if s.modifier != spec.modifier || matches!(s.shape, Shape::Source { .. }) {
                continue;
            }
            found = true;
            if !matches!(s.shape, Shape::Polygon { .. } | Shape::Ring { .. }) {
                anyhow::bail!(
                    "{}: photon port {} '{}' must be a polygon or a ring",
                    s.loc,
                    s.shape.type_name(),
                    s.name
                );
            }
            let Some(sampler) = SurfaceSampler::new(&s.shape) else {
                anyhow::bail!("{}: photon port '{}' has no area", s.loc, s.name)
            };
            let (point, n) = sampler.sample([0.5, 0.5]);
            side[i] = Some(spec.side);
            let mut add = |normal: Vec3, suffix: &str| {
                guide.push(PortFace {
                    surface: i as u32,
                    sampler: sampler.clone(),
                    normal,
                    point,
                    area: sampler.area(),
                });
                port_faces.push((i as u32, sampler.clone(), normal, format!("{}{suffix}", s.name)))
            };
            match spec.side {
                PortSide::Forward => add(n, ""),
                PortSide::Backward => add(-n, ""),
                PortSide::Both => {
                    add(n, "+");
                    add(-n, "-");
                }
            }
        }
        anyhow::ensure!(found, "photon port modifier '{}' is not used by any surface", spec.modifier);
    }
    let mut out = Vec::new();
    let chains = Chains::new(scene);
    for (si, mid) in distant_sources(scene) {
        let s = &scene.surfaces[si as usize];
        let Shape::Source { dir, angle } = s.shape else { continue };
        let nm = &scene.materials[mid as usize];
        let color = nm.material.emission().unwrap_or([0.0; 3]).map(|c| c as f64);
        if color.iter().all(|&c| c <= 0.0) {
            continue;
        }
        let Some(sphere) = sphere else { continue };
        let axis = dir.as_dvec3().normalize();
        let cos_max = (angle.clamp(1e-4, 360.0) as f64 * 0.5).to_radians().cos();
        let pattern = match (scene.sky_func(nm), nm.modifier) {
            (Some(f), _) => Some(SkyPattern::Native(f.clone())),
            (None, Some(head)) => Some(SkyPattern::Chain(chains.clone(), head)),
            (None, None) => None,
        };
        // The table follows the channels' mean; each photon carries its own colour.
        let lum = |w: DVec3| pattern.as_ref().map_or(1.0, |p| p.eval(w).iter().sum::<f64>() / 3.0);
        let grouped = !port_faces.is_empty();
        let modifier = if grouped { s.name.clone() } else { s.modifier.clone() };
        let kind = nm.material.type_name();
        let mut push = |name: String, table: DirTable, aperture: Aperture, area_m2: f64| {
            let k = table.integral * area_m2;
            out.push(DistantEmitter {
                name,
                modifier: modifier.clone(),
                kind,
                surface: si,
                power: color.map(|c| c * k),
                color,
                pattern: pattern.clone(),
                table,
                aperture,
                m2,
            });
        };
        if let Some(table) = DirTable::new(axis, cos_max, &lum) {
            let r = sphere.radius as f64;
            let name = if grouped { format!("{}@outside", s.name) } else { s.name.clone() };
            let spots = guide.iter().map(|f| (f.sampler.sample([0.5, 0.5]).0.as_dvec3(), SPOT_RADIUS * (f.area as f64).sqrt())).collect();
            push(name, table, Aperture::Disk { spots }, std::f64::consts::PI * r * r * m2);
        }
        for (pi, sampler, normal, pname) in &port_faces {
            let nd = normal.as_dvec3();
            let f = |w: DVec3| lum(w) * (-w.dot(nd)).max(0.0);
            let Some(table) = DirTable::new(axis, cos_max, &f) else { continue };
            let aperture = Aperture::Port {
                surface: *pi,
                sampler: sampler.clone(),
                normal: *normal,
                opaque: !transparent(*pi as usize),
            };
            push(format!("{}@{pname}", s.name), table, aperture, sampler.area() as f64 * m2);
        }
    }
    let ports = if port_faces.is_empty() {
        None
    } else {
        anyhow::ensure!(
            out.iter().any(|e| e.port_surface().is_some()),
            "no distant source shines through the photon ports: their normals must point into the interior (or use -apo- / -apo0)"
        );
        // Hit indices past the scene's surfaces are instanced objects', never ports.
        let accel = crate::geometry::build(scene, &|i| side.get(i).is_some_and(|s| s.is_some()), crate::geometry::Backend::Bvh)?;
        Some(Ports { accel, side, faces: guide })
    };
    Ok((out, ports))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::sampling::Rng;

    #[test]
    fn table_density_integrates_cosine_weighted_hemisphere() {
        // f = cos θ over the upper hemisphere: ∫ f dω = π; E[f/pdf] = π too.
        let f = |w: DVec3| w.z.max(0.0);
        let t = DirTable::new(DVec3::Z, 0.0, &f).unwrap();
        assert!((t.integral - std::f64::consts::PI).abs() < 0.01, "{}", t.integral);
        let mut rng = Rng::new(3, 1);
        let n = 200_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let (w, pdf) = t.sample(rng.next_2d());
            assert!(w.z >= -1e-9 && pdf > 0.0);
            sum += f(w) / pdf;
        }
        let mean = sum / n as f64;
        assert!((mean - std::f64::consts::PI).abs() < 0.01, "{mean}");
    }

    #[test]
    fn sun_cone_table_gives_its_solid_angle() {
        // A 0.533-degree sun: Ω = 2π (1 − cos 0.2665°) = 6.80e-5 sr.
        let axis = DVec3::new(0.3, -0.4, 0.866).normalize();
        let cos_max = (0.533f64.to_radians() * 0.5).cos();
        let t = DirTable::new(axis, cos_max, &|_| 1.0).unwrap();
        let omega = std::f64::consts::TAU * (1.0 - cos_max);
        assert!((t.integral / omega - 1.0).abs() < 1e-9);
        let (w, pdf) = t.sample([0.3, 0.7]);
        assert!(w.dot(axis) >= cos_max - 1e-12 && (pdf * omega - 1.0).abs() < 1e-6);
    }

    #[test]
    fn port_sides() {
        let n = Vec3::Z;
        assert!(PortSide::Forward.emits(Vec3::Z, n) && !PortSide::Forward.emits(-Vec3::Z, n));
        assert!(PortSide::Backward.emits(-Vec3::Z, n) && !PortSide::Backward.emits(Vec3::Z, n));
        assert!(PortSide::Both.emits(Vec3::Z, n) && PortSide::Both.emits(-Vec3::Z, n));
    }
}
