//! Direct light by shadow rays, as Radiance computes it: each local source
//! is sampled at `samples` stratified points and every unoccluded point adds
//! L·A·cosθ_r·cosθ_e/(d²·k) (for a spotlight of focal distance f,
//! /((d + f)²·k), as Radiance's `srcray`). Used by the preview and, for `steady`
//! estimates and transient cubes, in place of the direct photons (the photon
//! map then supplies only the indirect light), which removes the photon
//! noise and the density estimate's blur and edge bias from direct light.
//!
//! In cubes and probes the light is also spread over its arrival times
//! (distance / c). A mesh source is cut into cells, about `samples` of
//! them, each with one shadow ray for its visibility, and each cell into
//! up to [`FINE`]² fine triangles with their own geometry factor: those
//! of [`FINE_AT`] shadow rays, whose size more rays keep (their smaller
//! cells get fewer pieces: the same time resolution). Over a small
//! triangle the distance varies almost linearly, so its light arrives with
//! the triangular density spanned by its corners' distances, which is
//! binned exactly: a front starts where the nearest point of the source
//! puts it, not half a sample spacing later. Analytic sources (spheres,
//! rings) spread each stratum's share over a SUB × SUB grid of point
//! distances.

use crate::render::shadow::Shadow;
use crate::shading::{Shading, RayKind};
use crate::geometry::{offset_origin, Intersector, Ray};
use crate::render::distant::{DistantDirect, Report, Strata};
use crate::photons::emitter::{Emitter, Emitters};
use crate::base::sampling::Rng;
use crate::base::TimeBins;
use crate::map::window::{span, triangular_cdf, Window};
use crate::scene::Rgb;
use glam::Vec3;
use std::sync::OnceLock;

/// Arrival distances per stratum of an analytic source in cubes: a SUB × SUB
/// grid inside it.
pub const SUB: usize = 4;

/// Pieces per side of a stratum whose spread of arrivals a single-time
/// estimate takes as linear (SPAN² per stratum; the convexity correction
/// assumes 2).
pub const SPAN: usize = 2;

/// Most fine triangles per side of a cell of a mesh source (FINE² per cell).
pub const FINE: usize = 4;

/// The shadow rays per source whose cells get FINE² fine triangles each;
/// more rays cut the cells smaller and each into fewer (one from about 16×).
pub const FINE_AT: u32 = 16;

/// Fine triangles of a source beyond which its time quadrature falls back to strata.
const MAX_FINE: usize = 1 << 14;

/// One cell in PILOT of a point's cells takes a pilot shadow ray first.
const PILOT: usize = 2;

/// Triangles of a source up to which [`DirectLight::earliest_arrival`] is exact.
const EXACT_REACH: usize = 64;

/// Which cells or strata of each source a call takes: those whose index is
/// ≡ `index` mod `of`, their shares scaled by `of`. `of` eye rays through
/// one pixel, each with its own part, sample the pixel's area and the
/// sources together for the cost of one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Part {
    pub index: u32,
    pub of: u32,
}

impl Part {
    pub const ALL: Part = Part { index: 0, of: 1 };
}

/// A binned direct-light query ([`DirectLight::add_binned`]).
#[derive(Clone, Copy, Debug)]
pub struct DirectBins<'a> {
    pub p: Vec3,
    pub n: Vec3,
    /// Added to every arrival time (the eye path's, on the camera clock), s.
    pub delay: f64,
    /// Speed of light, scene units per second.
    pub c: f64,
    pub bins: &'a TimeBins,
    pub weight: Rgb,
    pub part: Part,
}

/// A single-time direct-light query ([`DirectLight::windowed`]).
#[derive(Clone, Copy, Debug)]
pub struct DirectAt {
    pub p: Vec3,
    pub n: Vec3,
    /// Added to every arrival time (the eye path's, on the camera clock), s.
    pub delay: f64,
    /// Speed of light, scene units per second.
    pub c: f64,
    pub window: Window,
    /// Multiplies the result (1/width for a density).
    pub scale: f64,
    /// The earliest arrival at `p` (s): no stratum's spread starts before it.
    pub earliest: f64,
}

/// Light of one stratum of a source reaching a point.
enum Arrival<'t> {
    /// A stratum's irradiance share (W/m²) split evenly over point arrivals (s).
    Points { share: Rgb, times: &'t [f64] },
    /// A stratum's share arriving with the spread of a linear function over
    /// it, from its corners' times (s): see [`Window::span_mass`].
    Span { share: Rgb, t: [f64; 4] },
}

/// What a caller of [`DirectLight::arrivals`] does with each part of the
/// light. A trait rather than one closure over an enum: the fine triangles'
/// method is then inlined into their loop, the hot loop of cubes.
trait Receive {
    /// A fine triangle: radiance × geometry factor (W/m² once multiplied),
    /// arriving with the triangular density on the sorted corner times (s).
    fn triangle(&mut self, radiance: Rgb, g: f32, t: [f64; 3]);
    /// A stratum of an analytic, distant or large source.
    fn stratum(&mut self, arrival: Arrival);
}

/// Sums irradiance (W/m²), ignoring times.
struct Sum(Rgb);

impl Receive for Sum {
    #[inline]
    fn triangle(&mut self, radiance: Rgb, g: f32, _: [f64; 3]) {
        for (e, r) in self.0.iter_mut().zip(radiance) {
            *e += r * g;
        }
    }

    fn stratum(&mut self, arrival: Arrival) {
        let (Arrival::Points { share, .. } | Arrival::Span { share, .. }) = arrival;
        for (e, s) in self.0.iter_mut().zip(share) {
            *e += s;
        }
    }
}

/// Adds arrivals to time bins as densities (see [`DirectLight::add_binned`]).
struct Binned<'a> {
    bins: &'a TimeBins,
    weight: Rgb,
    /// 1/dt, per second.
    inv_dt: f32,
    /// The parts of the cells taken: each stands for this many.
    of: f32,
    acc: &'a mut [Rgb],
    /// The last triangle's radiance and its factor, reused while a source's
    /// radiance is uniform.
    last: (Rgb, Rgb),
}

impl Receive for Binned<'_> {
    #[inline]
    fn triangle(&mut self, radiance: Rgb, g: f32, t: [f64; 3]) {
        let bins = self.bins;
        if t[2] < bins.t0 || t[0] >= bins.t0 + bins.count as f64 * bins.dt {
            return;
        }
        if radiance != self.last.0 {
            self.last = (radiance, [0, 1, 2].map(|k| self.weight[k] * radiance[k] * self.inv_dt * self.of));
        }
        let w = self.last.1;
        // `as` truncates and saturates (below 0, and for `last` past u32):
        // floor().max(0.0) without libm's floor; u32 casts are the cheaper.
        let first = ((t[0] - bins.t0) / bins.dt) as u32 as usize;
        let last = (((t[2] - bins.t0) / bins.dt) as u32 as usize).min(bins.count - 1);
        let mut below = triangular_cdf(bins.t0 + first as f64 * bins.dt, t);
        for (b, out) in (first..).zip(&mut self.acc[first..=last]) {
            let next = triangular_cdf(bins.t0 + (b + 1) as f64 * bins.dt, t);
            let share = g * (next - below) as f32;
            below = next;
            for k in 0..3 {
                out[k] += w[k] * share;
            }
        }
    }

    fn stratum(&mut self, arrival: Arrival) {
        let Arrival::Points { share, times } = arrival else { unreachable!("bins take grid arrivals") };
        let scale = self.inv_dt / (SUB * SUB) as f32;
        let add = [0, 1, 2].map(|k| (self.weight[k], share[k]));
        for &t in times {
            if let Some(b) = self.bins.index(t) {
                for (a, (w, s)) in self.acc[b].iter_mut().zip(add) {
                    *a += w * s * scale;
                }
            }
        }
    }
}

/// Weighs arrivals by a time window (see [`DirectLight::windowed`]).
struct Windowed<'a> {
    window: &'a Window,
    earliest: f64,
    e: [f64; 3],
}

impl Receive for Windowed<'_> {
    #[inline]
    fn triangle(&mut self, radiance: Rgb, g: f32, t: [f64; 3]) {
        let m = self.window.triangular_mass(t);
        for (e, r) in self.e.iter_mut().zip(radiance) {
            *e += (r * g) as f64 * m;
        }
    }

    fn stratum(&mut self, arrival: Arrival) {
        let Arrival::Span { share, mut t } = arrival else { unreachable!("windows take corner arrivals") };
        // The linear fit may reach a little before the nearest point of the source.
        let (lo, _, _) = span(t);
        if lo < self.earliest {
            t = t.map(|v| v + (self.earliest - lo));
        }
        let m = self.window.span_mass(t);
        for (e, s) in self.e.iter_mut().zip(share) {
            *e += s as f64 * m;
        }
    }
}

/// Where [`DirectLight::source_samples`] samples from: `rotate` shifts the
/// strata between calls; `times` says which distances each sample reports.
#[derive(Clone, Copy, Debug)]
struct SampleAt {
    p: Vec3,
    n: Vec3,
    rotate: u32,
    times: Times,
    part: Part,
}

/// How [`DirectLight::arrivals`] turns distances into times: distance /
/// `c` (scene units per second) + `delay` (s), none before `earliest` (s).
#[derive(Clone, Copy, Debug)]
struct Timing {
    c: f64,
    delay: f64,
    earliest: f64,
}

/// The distances a stratum reports with its share.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Times {
    None,
    /// A SUB × SUB grid inside it (point arrivals, for bins).
    Grid,
    /// Its four corners (a linear spread of arrivals, for windows).
    Corners,
}

pub struct DirectLight<'a> {
    pub emitters: &'a Emitters,
    /// Where shadow rays stop (and which surfaces they pass).
    shadow: Shadow<'a>,
    /// Shadow rays per source per point.
    pub samples: u32,
    /// Sources to include, indexed like `emitters.list` (None = all).
    pub sources: Option<Vec<bool>>,
    /// Per source, its cells for time-resolved direct light, made on first use.
    cells: OnceLock<Vec<Option<Cells>>>,
    /// Per mesh source, its bounding box, made on first use.
    boxes: OnceLock<Vec<Option<(Vec3, Vec3)>>>,
    /// The distant sources sampled with the local ones.
    distant: Option<DistantDirect<'a>>,
    /// Cells weigh their light by the geometry at their shadow ray's point
    /// instead of taking that ray's visibility for the whole cell, which is
    /// unbiased (with a control variate for uniform sources: exact where
    /// the cell is fully seen or fully hidden, see
    /// [`DirectLight::point_weighted_cells`]). For the final gather's
    /// single stratum a source triangle (half of a lamp of two), where a
    /// point seen in part of a cell would get all its light or none.
    point_weighted: bool,
    /// Pilot rays decide whether a point's other cells need theirs (see
    /// [`DirectLight::with_pilots`]).
    pilots: bool,
}

/// A mesh source cut into cells (one shadow ray each) and each cell into
/// `per_cell` fine triangles (`fine[i * per_cell ..]` for cell i).
struct Cells {
    coarse: Vec<[Vec3; 3]>,
    fine: Vec<Fine>,
    per_cell: usize,
}

#[derive(Clone, Copy)]
struct Fine {
    corners: [Vec3; 3],
    centroid: Vec3,
    normal: Vec3,
    area: f32,
}

impl Cells {
    /// Cells of `tris`, about `samples` in all; None if there would be too
    /// many fine triangles.
    fn new(tris: &[[Vec3; 3]], samples: u32) -> Option<Cells> {
        let side = |samples: u32| ((samples as f64 / tris.len() as f64).sqrt().round() as usize).max(1);
        let m = side(samples);
        let cells = tris.len() * m * m;
        // The fine triangles' size at FINE_AT rays, kept.
        let k = (FINE as f64 * side(FINE_AT) as f64 / m as f64).round().clamp(1.0, FINE as f64) as usize;
        if cells * k * k > MAX_FINE {
            return None;
        }
        let mut coarse = Vec::new();
        for t in tris {
            subdivide(t, m, &mut coarse);
        }
        let mut fine = Vec::with_capacity(cells * k * k);
        let mut part = Vec::with_capacity(k * k);
        for c in &coarse {
            part.clear();
            subdivide(c, k, &mut part);
            fine.extend(part.iter().map(|t| {
                let cross = (t[1] - t[0]).cross(t[2] - t[0]);
                Fine { corners: *t, centroid: (t[0] + t[1] + t[2]) / 3.0, normal: cross.normalize_or_zero(), area: 0.5 * cross.length() }
            }));
        }
        Some(Cells { coarse, fine, per_cell: k * k })
    }
}

/// A fine triangle's light at `p` (normal `n`): its geometry factor times
/// area (cos·cos/d² · A), the vector to its centroid and its length; None
/// if it does not face `p` or the source does not emit towards `p`.
#[inline]
fn fine_geometry(p: Vec3, n: Vec3, tri: &Fine, em: &Emitter) -> Option<(f32, Vec3, f32)> {
    let v = tri.centroid - p;
    let d2 = v.length_squared();
    let d = d2.sqrt();
    let (cos_r, cos_e) = (v.dot(n) / d, -v.dot(tri.normal) / d);
    if cos_r <= 0.0 || cos_e <= 0.0 || !em.emits_towards(-v / d) {
        return None;
    }
    // A spotlight's focus dims it as from further back (Radiance's srcray).
    Some((cos_r * cos_e / d2 * tri.area * em.falloff(d), v, d))
}

/// A cell's light as its shadow ray found it: the scale of its fine
/// triangles' own light and the transmission of the surfaces it passed.
#[derive(Clone, Copy)]
struct CellLight {
    scale: f32,
    through: Rgb,
}

/// Gives `to` the light of a cell's fine triangles at `p` (normal `n`),
/// as `light` weighs it, with the arrival times `times` asks for.
#[inline]
fn fine_arrivals(p: Vec3, n: Vec3, em: &Emitter, fine: &[Fine], light: CellLight, times: Times, timing: &Timing, to: &mut impl Receive) {
    let CellLight { scale, through } = light;
    let Timing { c, delay, earliest } = *timing;
    for tri in fine {
        let Some((g, v, d)) = fine_geometry(p, n, tri, em) else { continue };
        let mut radiance = em.radiance_towards(tri.centroid, tri.normal, -v / d);
        if through != [1.0; 3] {
            radiance = [0, 1, 2].map(|c| radiance[c] * through[c]);
        }
        let mut t = [0.0; 3];
        if times != Times::None {
            let dist = tri.corners.map(|q| (q - p).length() as f64);
            // Distance is convex: the corners' linear spread puts the
            // light late. For a quadratic distance the triangle's mean
            // is (3·d(centroid) + the corners' mean) / 4; shift to it.
            let shift = 0.75 * (d as f64 - (dist[0] + dist[1] + dist[2]) / 3.0);
            t = dist.map(|v| (v + shift) / c + delay);
            // Three compare-and-swaps: `sort_by` is a call per cell here.
            for (i, j) in [(0, 1), (1, 2), (0, 1)] {
                if t[j] < t[i] {
                    t.swap(i, j);
                }
            }
            if t[0] < earliest {
                t = t.map(|v| v + (earliest - t[0]));
            }
        }
        to.triangle(radiance, g * scale, t);
    }
}

/// Irradiance at `p` (normal `n`) per unit radiance of a uniform
/// triangle `t` with front normal `nt` (∫ cos·cos/d² dA over it, 0 unless
/// `p` is in front of it), from the part of it above p's tangent plane:
/// Lambert's formula for a polygon, ½ Σ θ_i n·(v_i × v_{i+1})/|v_i × v_{i+1}|
/// over its edges seen from p, θ_i the angle each spans.
fn triangle_irradiance(p: Vec3, n: Vec3, t: &[Vec3; 3], nt: Vec3) -> f32 {
    if (p - t[0]).dot(nt) <= 0.0 {
        return 0.0;
    }
    let n = n.as_dvec3();
    let v = t.map(|q| (q - p).as_dvec3());
    // Clipped to n·v ≥ 0 (Sutherland–Hodgman): at most four corners.
    let mut poly = [glam::DVec3::ZERO; 4];
    let mut k = 0;
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let (ha, hb) = (n.dot(a), n.dot(b));
        if ha >= 0.0 {
            poly[k] = a;
            k += 1;
        }
        if (ha >= 0.0) != (hb >= 0.0) {
            poly[k] = a + (b - a) * (ha / (ha - hb));
            k += 1;
        }
    }
    let mut s = 0.0;
    for i in 0..k {
        let (a, b) = (poly[i], poly[(i + 1) % k]);
        let c = a.cross(b);
        let len = c.length();
        if len > 0.0 {
            // The angle in f32 (of f64 sides): a tenth of the cost, 1e-7 of it.
            s += (len as f32).atan2(a.dot(b) as f32) as f64 * n.dot(c) / len;
        }
    }
    (0.5 * s.abs()) as f32
}

/// Cuts triangle `t` into m² congruent triangles of the same orientation.
fn subdivide(t: &[Vec3; 3], m: usize, out: &mut Vec<[Vec3; 3]>) {
    let (ab, ac) = ((t[1] - t[0]) / m as f32, (t[2] - t[0]) / m as f32);
    let at = |i: usize, j: usize| t[0] + ab * i as f32 + ac * j as f32;
    for i in 0..m {
        for j in 0..m - i {
            out.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
            if i + j + 1 < m {
                out.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
}

/// Distance from `p` to the triangle `t` (Ericson, Real-Time Collision
/// Detection, 5.1.5: the nearest point by its Voronoi region).
fn triangle_distance(p: Vec3, t: &[Vec3; 3]) -> f32 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).length();
    }
    let denom = 1.0 / (va + vb + vc);
    (p - (a + ab * (vb * denom) + ac * (vc * denom))).length()
}

impl<'a> DirectLight<'a> {
    pub fn new(emitters: &'a Emitters, accel: &'a dyn Intersector, samples: u32, sources: Option<Vec<bool>>) -> Self {
        DirectLight { emitters, shadow: Shadow::opaque(accel), samples, sources, cells: OnceLock::new(), boxes: OnceLock::new(), distant: None, point_weighted: false, pilots: false }
    }

    /// The same, with shadow rays passing the surfaces of `shading` that
    /// transmit them (see [`Shadow`]).
    pub fn through(self, shading: &'a Shading) -> Self {
        DirectLight { shadow: Shadow::through(self.shadow.accel, shading), ..self }
    }

    /// The same, for points seen as `view` (the shadow rays of gathers:
    /// [`RayKind::Indirect`]; frames' and points' are [`RayKind::Eye`]).
    pub fn seen_from(self, view: RayKind) -> Self {
        DirectLight { shadow: self.shadow.seen_from(view), ..self }
    }

    /// The same, with cells weighted by their shadow ray's point (see the field).
    pub fn point_weighted(self) -> Self {
        DirectLight { point_weighted: true, ..self }
    }

    /// The same, with pilot shadow rays if `yes`: of the cells a point takes
    /// of a mesh source (at least 2 × [`PILOT`]), every PILOT-th takes its
    /// ray first; when all of those see the source unobstructed the point
    /// is taken to be outside every penumbra and the other cells take no
    /// ray, otherwise every cell takes its own. Lit points then cost about
    /// 1/PILOT of the rays; the bias is the light of cells hidden between
    /// unobstructed pilots (on the Cornell cube at 256 rays: 17 % less
    /// render time, relative RMS 0.0682 → 0.0685 against mitransient).
    pub fn with_pilots(self, yes: bool) -> Self {
        DirectLight { pilots: yes, ..self }
    }

    /// The same, also sampling the distant sources of `distant`.
    pub fn with_distant(self, distant: Option<DistantDirect<'a>>) -> Self {
        DirectLight { distant, ..self }
    }

    /// Calls `f` for every distant sample, reporting path lengths as `times` asks.
    fn distant_samples(&self, at: &SampleAt, rng: &mut Rng, f: &mut dyn FnMut(Rgb, &[f32])) {
        if let Some(d) = &self.distant {
            let report = match at.times {
                Times::None => Report::None,
                Times::Grid => Report::Grid,
                Times::Corners => Report::Corners,
            };
            let q = Strata { shadow: &self.shadow, p: at.p, n: at.n, k: self.samples, rotate: at.rotate, part: (at.part.index, at.part.of), report };
            d.samples(&q, rng, f);
        }
    }

    fn included(&self, idx: usize) -> bool {
        self.sources.as_ref().is_none_or(|s| s.get(idx).copied().unwrap_or(false))
    }

    /// The earliest time (seconds after emission, for `c` in scene units
    /// per second) at which light of the included sources can reach `p`.
    pub fn earliest_arrival(&self, p: Vec3, c: f64) -> f64 {
        let local = self.nearest_distance(p).map_or(f64::INFINITY, |d| d as f64);
        let distant = self.distant.as_ref().map_or(f64::INFINITY, |d| d.earliest_path(p));
        let s = local.min(distant);
        if s.is_finite() {
            s.max(0.0) / c
        } else {
            0.0
        }
    }

    /// The nearest and farthest distance from `p` to source `idx`, for a
    /// mesh of up to [`EXACT_REACH`] triangles (distance is convex: the
    /// farthest point is a vertex).
    fn distance_range(&self, idx: usize, p: Vec3) -> Option<(f32, f32)> {
        let tris = self.emitters.list[idx].triangles().filter(|t| t.len() <= EXACT_REACH)?;
        let near = tris.iter().fold(f32::INFINITY, |b, t| b.min(triangle_distance(p, t)));
        let far = tris.iter().flatten().fold(0.0f32, |b, v| b.max((*v - p).length()));
        // The strata's linear spreads reach a little past the vertices' range.
        Some((near * (1.0 - 1e-3), far * (1.0 + 1e-3)))
    }

    /// A lower bound on the distance from `p` to the included local sources:
    /// exact for meshes of up to [`EXACT_REACH`] triangles, to their bounding
    /// box for larger ones, 0 if any is analytic; `None` without any.
    fn nearest_distance(&self, p: Vec3) -> Option<f32> {
        let boxes = self.boxes.get_or_init(|| {
            self.emitters
                .list
                .iter()
                .map(|em| {
                    let t = em.triangles()?;
                    let lo = t.iter().flatten().fold(Vec3::INFINITY, |a, &v| a.min(v));
                    let hi = t.iter().flatten().fold(Vec3::NEG_INFINITY, |a, &v| a.max(v));
                    Some((lo, hi))
                })
                .collect()
        });
        let mut best = f32::INFINITY;
        for (idx, em) in self.emitters.list.iter().enumerate() {
            if !self.included(idx) {
                continue;
            }
            match (em.triangles(), boxes[idx]) {
                (Some(tris), _) if tris.len() <= EXACT_REACH => best = tris.iter().fold(best, |b, t| b.min(triangle_distance(p, t))),
                (_, Some((lo, hi))) => best = best.min((p - p.clamp(lo, hi)).length()),
                _ => return Some(0.0),
            }
        }
        best.is_finite().then_some(best)
    }

    /// Irradiance at `p` (normal `n`) from all included sources, W/m²: mesh
    /// sources by their cells, as cubes and single-time estimates take them
    /// (so those integrate to this exactly), others by strata. `rotate`
    /// shifts the strata between calls (e.g. the pixel sample index).
    pub fn irradiance(&self, p: Vec3, n: Vec3, rng: &mut Rng, rotate: u32) -> Rgb {
        let at = SampleAt { p, n, rotate, times: Times::None, part: Part::ALL };
        let mut sum = Sum([0.0; 3]);
        self.arrivals(&at, &Timing { c: 1.0, delay: 0.0, earliest: f64::NEG_INFINITY }, &|_| false, rng, &mut sum);
        sum.0
    }

    /// Calls `f(irradiance share in W/m², distances in scene units)` for
    /// every unoccluded shadow sample of source `idx` seen from `at.p` whose
    /// stratum is in `at.part`. With `Times::Corners`, the distances are to
    /// the stratum's four corners (u, v) = (0, 0), (1, 0), (0, 1), (1, 1); with `Times::Grid`,
    /// the distances are to a SUB × SUB grid of points spread evenly (by
    /// area) over the sample's stratum (visibility is taken as the ray's
    /// across the stratum); with `Times::None`, the slice is empty.
    fn source_samples(&self, idx: usize, at: &SampleAt, rng: &mut Rng, f: &mut impl FnMut(Rgb, &[f32])) {
        let SampleAt { p, n, rotate, times, part } = *at;
        let k = self.samples.max(1);
        let side = (k as f32).sqrt().ceil() as u32;
        let em = &self.emitters.list[idx];
        // Areas and distances are both in scene units: A/d² is a solid angle.
        let scale = em.area() / k as f32 * part.of as f32;
        for i in (part.index..k).step_by(part.of as usize) {
            let cell = (i + rotate.wrapping_mul(7)) % (side * side);
            let u = [((cell % side) as f32 + rng.next_f32()) / side as f32, ((cell / side) as f32 + rng.next_f32()) / side as f32];
            let (q, nq) = em.point(u);
            let to = q - p;
            let d2 = to.length_squared();
            let dist = d2.sqrt();
            let w = to / dist;
            let cos_r = w.dot(n);
            let cos_e = -w.dot(nq);
            if cos_r <= 0.0 || cos_e <= 0.0 || !em.emits_towards(-w) || em.unseen_at(p, dist) {
                continue;
            }
            let Some(through) = self.visible(em, p, n, w, q) else { continue };
            // A spotlight's focus dims it as from further back (Radiance's srcray).
            let g = cos_r * cos_e / d2 * scale * em.falloff(dist);
            // The sampler is area-uniform in u, so an even grid in the
            // stratum's u is an even spread over its area.
            let (cx, cy) = ((cell % side) as f32, (cell / side) as f32);
            let h = 1.0 / (side as usize * SUB) as f32;
            let radiance = em.radiance_towards(q, nq, -w);
            let share = [0, 1, 2].map(|c| radiance[c] * through[c] * g);
            match times {
                Times::Grid => {
                    let dist: [f32; SUB * SUB] = std::array::from_fn(|j| {
                        let u = [(cx * SUB as f32 + (j % SUB) as f32 + 0.5) * h, (cy * SUB as f32 + (j / SUB) as f32 + 0.5) * h];
                        (em.point(u).0 - p).length()
                    });
                    f(share, &dist);
                }
                Times::Corners => {
                    // The grid's distances, then its geometry factors (which
                    // weigh the pieces: near parts of a source send more light).
                    let s = (side as usize * SPAN) as f32;
                    let g = SPAN + 1;
                    let mut vals = [0.0f32; 2 * (SPAN + 1) * (SPAN + 1)];
                    for j in 0..g * g {
                        let u = [(cx * SPAN as f32 + (j % g) as f32) / s, (cy * SPAN as f32 + (j / g) as f32) / s];
                        let (q, nq) = em.point(u);
                        let v = q - p;
                        let d2 = v.length_squared();
                        let d = d2.sqrt();
                        vals[j] = d;
                        vals[g * g + j] = (v.dot(n) / d).max(0.0) * (-v.dot(nq) / d).max(0.0) / d2;
                    }
                    f(share, &vals);
                }
                Times::None => f(share, &[]),
            }
        }
    }

    /// Adds the direct light at `q.p` to `q.bins` as a time density
    /// (irradiance per second, times `q.weight`), arriving at
    /// distance/`q.c` plus `q.delay`: mesh sources by their cells (see the module notes),
    /// others by strata split among their SUB × SUB arrival times, only
    /// those in `q.part`.
    pub fn add_binned(&self, q: &DirectBins, rng: &mut Rng, acc: &mut [Rgb]) {
        let DirectBins { p, n, delay, c, bins, weight, part } = *q;
        let earliest = self.earliest_arrival(p, c) + delay;
        let mut to = Binned { bins, weight, inv_dt: 1.0 / bins.dt as f32, of: part.of as f32, acc, last: ([f32::NAN; 3], [0.0; 3]) };
        self.arrivals(&SampleAt { p, n, rotate: 0, times: Times::Grid, part }, &Timing { c, delay, earliest }, &|_| false, rng, &mut to);
    }

    /// The direct light at `q.p` weighted in time by `q.window` (irradiance
    /// × the window's weight of each arrival, times `q.scale`): `step`,
    /// `pulse` and `density` at one time. Every source is taken as
    /// [`irradiance`](Self::irradiance) takes it, with the same random
    /// numbers: mesh sources by the cells cubes use, each fine triangle's
    /// light with its exact triangular spread of arrivals; others by strata,
    /// each spread as a linear function of its corners' times. A front is as
    /// sharp as the source's own spread of distances, and a window that
    /// holds every arrival gives exactly the steady value.
    pub fn windowed(&self, q: &DirectAt, rng: &mut Rng) -> Rgb {
        let window = q.window;
        let at = SampleAt { p: q.p, n: q.n, rotate: 0, times: Times::Corners, part: Part::ALL };
        // A source all of whose light arrives outside the window needs no
        // shadow ray (nothing of it counts; a window holding all of it keeps
        // the steady random numbers).
        let outside = |idx: usize| {
            self.distance_range(idx, q.p).is_some_and(|(near, far)| {
                let (a, b) = (near as f64 / q.c + q.delay, far as f64 / q.c + q.delay);
                window.mean_over(a, b.max(a * (1.0 + 1e-9) + f64::MIN_POSITIVE)) == 0.0
            })
        };
        let mut to = Windowed { window: &window, earliest: q.earliest, e: [0.0; 3] };
        self.arrivals(&at, &Timing { c: q.c, delay: q.delay, earliest: q.earliest }, &outside, rng, &mut to);
        to.e.map(|v| (v * q.scale) as f32)
    }

    /// Gives `to` each part of the included sources' light arriving at
    /// `at.p` (times as `timing` gives them): a mesh source's fine triangles
    /// of visible cells when it has them, else each unoccluded stratum with
    /// its point arrivals.
    fn arrivals(&self, at: &SampleAt, timing: &Timing, skip: &dyn Fn(usize) -> bool, rng: &mut Rng, to: &mut impl Receive) {
        let Timing { c, delay, .. } = *timing;
        let SampleAt { p, n, part, .. } = *at;
        let all_cells = self.cells.get_or_init(|| {
            self.emitters.list.iter().map(|em| em.triangles().and_then(|t| Cells::new(t, self.samples.max(1)))).collect()
        });
        for (idx, em) in self.emitters.list.iter().enumerate() {
            if !self.included(idx) || skip(idx) {
                continue;
            }
            let Some(source_cells) = all_cells[idx].as_ref() else {
                self.source_samples(idx, at, rng, &mut |share, vals| spread(share, vals, at.times, c, delay, &mut |a| to.stratum(a)));
                continue;
            };
            let chosen = source_cells.coarse.iter().zip(source_cells.fine.chunks_exact(source_cells.per_cell)).skip(part.index as usize).step_by(part.of as usize);
            if self.point_weighted {
                self.point_weighted_cells(p, n, em, chosen, rng, &mut |fine, light| fine_arrivals(p, n, em, fine, light, at.times, timing, to));
                continue;
            }
            // Pilot rays first, if asked (see `with_pilots`).
            let count = source_cells.coarse.len().saturating_sub(part.index as usize).div_ceil(part.of as usize);
            let mut clear = self.pilots && count >= 2 * PILOT;
            if clear {
                for (cell, fine) in chosen.clone().step_by(PILOT) {
                    if self.cell_visible(em, p, n, cell, fine[0].normal, rng) != Some([1.0; 3]) {
                        clear = false;
                        break;
                    }
                }
            }
            for (cell, fine) in chosen {
                let through = if clear { Some([1.0; 3]) } else { self.cell_visible(em, p, n, cell, fine[0].normal, rng) };
                if let Some(through) = through {
                    fine_arrivals(p, n, em, fine, CellLight { scale: 1.0, through }, at.times, timing, to);
                }
            }
        }
        self.distant_samples(at, rng, &mut |share, vals| spread(share, vals, at.times, c, delay, &mut |a| to.stratum(a)));
    }

    /// Each chosen cell's light by one shadow ray to a random point q of it,
    /// an unbiased estimate of ∫ V·G dA over the cell (V visibility, G the
    /// geometry factor), given to `emit` as the scale of the cell's fine
    /// triangles (which then carry that total, spread as their own light).
    ///
    /// For a uniform source the cell's unoccluded light E = ∫ G dA is
    /// known ([`triangle_irradiance`]), and V·G(q)·A − α·(G(q)·A − E) is
    /// as unbiased for any α that does not depend on q: α = 1 is exact
    /// where the cell is fully seen, α = 0 where it is fully hidden. α is
    /// the visibility of the previous cell's ray (the first cell takes the
    /// last one's), which shows which of the two a point is in, so only
    /// points in a penumbra keep the noise of their shadow rays. (A source
    /// of one cell keeps α = 0.)
    fn point_weighted_cells<'c>(
        &self,
        p: Vec3,
        n: Vec3,
        em: &Emitter,
        cells: impl Iterator<Item = (&'c [Vec3; 3], &'c [Fine])>,
        rng: &mut Rng,
        emit: &mut dyn FnMut(&'c [Fine], CellLight),
    ) {
        // With surfaces that pass shadow rays, their transmission varies
        // over a cell, so E no longer bounds what the ray sees: no α.
        let uniform = em.is_uniform() && !self.shadow.passes();
        let total = |cell: &[Vec3; 3], fine: &[Fine], (g, seen): (f32, Option<Rgb>), alpha: bool| {
            let seen = seen.is_some();
            let area = 0.5 * (cell[1] - cell[0]).cross(cell[2] - cell[0]).length();
            let point = if seen { g * area } else { 0.0 };
            if alpha && uniform {
                point - (g * area - triangle_irradiance(p, n, cell, fine[0].normal))
            } else {
                point
            }
        };
        // The cell's total over its fine triangles' own sum of light.
        let mut send = |fine: &'c [Fine], t: f32, through: Option<Rgb>| {
            if t == 0.0 {
                return;
            }
            let sum: f32 = fine.iter().map(|f| fine_geometry(p, n, f, em).map_or(0.0, |(g, ..)| g)).sum();
            if sum > 0.0 {
                emit(fine, CellLight { scale: t / sum, through: through.unwrap_or([1.0; 3]) });
            }
        };
        let (mut first, mut prev, mut count) = (None, false, 0u32);
        for (cell, fine) in cells {
            let s = self.point_sample(p, n, cell, fine[0].normal, em, rng);
            if count == 0 {
                first = Some((cell, fine, s));
            } else {
                send(fine, total(cell, fine, s, prev), s.1);
            }
            prev = s.1.is_some();
            count += 1;
        }
        if let Some((cell, fine, s)) = first {
            // A single cell's own ray cannot be its α.
            send(fine, total(cell, fine, s, count > 1 && prev), s.1);
        }
    }

    /// The geometry factor cos·cos/d² (per unit area; 0 if either faces
    /// away) at a random point of `cell` (front normal `nq`) seen from `p`,
    /// and the transmission of a shadow ray to it (`None`: stopped, or it
    /// faces away).
    fn point_sample(&self, p: Vec3, n: Vec3, cell: &[Vec3; 3], nq: Vec3, em: &Emitter, rng: &mut Rng) -> (f32, Option<Rgb>) {
        let (mut b1, mut b2) = (rng.next_f32(), rng.next_f32());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        let q = cell[0] + (cell[1] - cell[0]) * b1 + (cell[2] - cell[0]) * b2;
        let v = q - p;
        let d2 = v.length_squared();
        let d = d2.sqrt();
        let w = v / d;
        let (cos_r, cos_e) = (w.dot(n), -w.dot(nq));
        if cos_r > 0.0 && cos_e > 0.0 && em.emits_towards(-w) {
            (cos_r * cos_e / d2 * em.falloff(d), self.visible(em, p, n, w, q))
        } else {
            (0.0, None)
        }
    }

    /// The transmission of a shadow ray from `p` to a random point of
    /// `cell` (front normal `nq`), `None` if it is stopped; if that point
    /// is behind `p` or the source, the ray goes to the cell's centre instead.
    fn cell_visible(&self, em: &Emitter, p: Vec3, n: Vec3, cell: &[Vec3; 3], nq: Vec3, rng: &mut Rng) -> Option<Rgb> {
        let (mut b1, mut b2) = (rng.next_f32(), rng.next_f32());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        let random = cell[0] + (cell[1] - cell[0]) * b1 + (cell[2] - cell[0]) * b2;
        let centre = (cell[0] + cell[1] + cell[2]) / 3.0;
        for q in [random, centre] {
            let to = q - p;
            let dist = to.length();
            let w = to / dist;
            if w.dot(n) > 0.0 && -w.dot(nq) > 0.0 {
                return self.visible(em, p, n, w, q);
            }
        }
        None
    }

    /// How much of source point `q` (in unit direction `w` from `p`) is
    /// seen from `p` (`None`: none): the shadow ray starts off the surface
    /// and stops just short of `q`, both measured from its own origin (the
    /// offset scales with the coordinates, not with the distance, so a
    /// margin relative to the distance from `p` could let the source
    /// occlude itself).
    fn visible(&self, em: &Emitter, p: Vec3, n: Vec3, w: Vec3, q: Vec3) -> Option<Rgb> {
        let o = offset_origin(p, n, w);
        let to = q - o;
        let dist = to.length();
        let margin = (q.abs().max_element() + 1.0) * 1e-4;
        if dist <= 0.0 || to.dot(w) <= 0.0 || dist <= margin {
            return Some([1.0; 3]);
        }
        self.shadow.aimed_at_weak(em.is_weak()).transmittance(&Ray::new(o, to / dist), dist - margin)
    }
}

/// Reports one stratum's share with its distances or path lengths `vals`
/// (scene units; arriving at vals / `c` + `delay`) as `f` takes them: with
/// `Times::Corners`, SPAN × SPAN pieces, each with its corners' times and a
/// part of the share by its corners' integrand; otherwise point arrivals.
fn spread(share: Rgb, vals: &[f32], mode: Times, c: f64, delay: f64, f: &mut impl FnMut(Arrival)) {
    let mut times = [0.0f64; if SUB * SUB > (SPAN + 1) * (SPAN + 1) { SUB * SUB } else { (SPAN + 1) * (SPAN + 1) }];
    let g = SPAN + 1;
    let n_times = if mode == Times::Corners { g * g } else { vals.len() };
    for (t, &s) in times.iter_mut().zip(&vals[..n_times]) {
        *t = s as f64 / c + delay;
    }
    match mode {
        // SPAN × SPAN pieces, each with its corners' times and a
        // part of the share by its corners' integrand.
        Times::Corners => {
            // Distance is convex over a source: the pieces' linear fits
            // put the stratum's light late. Shift them all so their mean
            // time is Simpson's mean over the 3 × 3 grid.
            let sum = |idx: &[usize]| idx.iter().map(|&i| times[i]).sum::<f64>();
            let (corners, mids, centre) = (sum(&[0, 2, 6, 8]), sum(&[1, 3, 5, 7]), times[4]);
            let shift = (corners + 4.0 * mids + 16.0 * centre) / 36.0 - (corners + 2.0 * mids + 4.0 * centre) / 16.0;
            for t in &mut times[..g * g] {
                *t += shift;
            }
            let w = &vals[g * g..];
            let corner = |x: usize, y: usize, dx: usize, dy: usize| (y + dy) * g + x + dx;
            let weight = |j: usize| {
                let (x, y) = (j % SPAN, j / SPAN);
                w[corner(x, y, 0, 0)] + w[corner(x, y, 1, 0)] + w[corner(x, y, 0, 1)] + w[corner(x, y, 1, 1)]
            };
            let total: f32 = (0..SPAN * SPAN).map(weight).sum();
            for j in 0..SPAN * SPAN {
                let (x, y) = (j % SPAN, j / SPAN);
                let k = if total > 0.0 { weight(j) / total } else { 1.0 / (SPAN * SPAN) as f32 };
                let c = |dx: usize, dy: usize| times[corner(x, y, dx, dy)];
                f(Arrival::Span { share: share.map(|v| v * k), t: [c(0, 0), c(1, 0), c(0, 1), c(1, 1)] });
            }
        }
        _ => f(Arrival::Points { share, times: &times[..n_times] }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{self, Backend};
    use crate::scene::parser::{parse_str, LoadOptions};

    /// A 100 × 80 lamp of radiance 10 at height 300, facing down.
    const LAMP: &str = "void light lamp 0 0 3 10 10 10\n\
        lamp polygon l 0 0 12  0 300 0  100 300 0  100 300 80  0 300 80\n";

    #[test]
    fn cells_cover_the_source_once() {
        let t = [Vec3::ZERO, Vec3::new(3.0, 0.0, 0.0), Vec3::new(0.0, 2.0, 0.0)];
        for m in [1, 2, 3, 5] {
            let mut out = Vec::new();
            subdivide(&t, m, &mut out);
            assert_eq!(out.len(), m * m);
            let area: f32 = out.iter().map(|c| 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length()).sum();
            assert!((area - 3.0).abs() < 1e-4, "m {m}: {area}");
            // Same orientation as the source triangle (its front side).
            assert!(out.iter().all(|c| (c[1] - c[0]).cross(c[2] - c[0]).z > 0.0));
        }
        // Distances to the triangle: above its inside, beside an edge, off a corner.
        assert!((triangle_distance(Vec3::new(0.5, 0.5, 2.0), &t) - 2.0).abs() < 1e-6);
        assert!((triangle_distance(Vec3::new(1.0, -1.0, 0.0), &t) - 1.0).abs() < 1e-6);
        assert!((triangle_distance(Vec3::new(-3.0, -4.0, 0.0), &t) - 5.0).abs() < 1e-6);
        assert_eq!(triangular_cdf(1.0, [1.0, 1.0, 1.0]), 0.0);
        assert_eq!(triangular_cdf(1.5, [1.0, 1.0, 1.0]), 1.0);
        // Mode in the middle: half below it; the density is linear on each side.
        assert!((triangular_cdf(2.0, [1.0, 2.0, 3.0]) - 0.5).abs() < 1e-12);
        assert!((triangular_cdf(1.5, [1.0, 2.0, 3.0]) - 0.125).abs() < 1e-12);
        assert!((triangular_cdf(2.0, [1.0, 1.0, 3.0]) - 0.75).abs() < 1e-12);
    }

    /// The time profile of direct light at points below the lamp against a
    /// brute-force integration over 1000 × 800 points of the lamp: each bin
    /// within 2 % of the peak bin, the total within 0.2 %; and four eye rays
    /// with a quarter of the cells each add up to the whole. (Where a point's
    /// foot lies under the lamp its distance is quadratic, not linear, over
    /// the fine triangle there: the first bin is then 1.4 % low.) With more
    /// shadow rays the cells are smaller and cut into fewer fine triangles
    /// (one each at 256): the profile holds as well.
    #[test]
    fn binned_direct_light_matches_brute_force_integration() {
        let scene = parse_str(LAMP, "lamp.rad", &LoadOptions::default()).unwrap();
        let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        let c = 1e9; // scene units per second: 1 unit = 1 ns
        let bins = TimeBins::new(250.0e-9, 450.0e-9, 100).unwrap();
        for (samples, p) in [16, 64, 256].into_iter().flat_map(|s| [Vec3::new(50.0, 0.0, 40.0), Vec3::new(-120.0, 0.0, 200.0), Vec3::new(100.0, 0.0, 80.0)].map(|p| (s, p))) {
            let direct = DirectLight::new(&emitters, accel.as_ref(), samples, None);
            let n = Vec3::Y;
            let mut rng = Rng::new(1, 2);
            let mut got = vec![[0.0f32; 3]; bins.count];
            let q = DirectBins { p, n, delay: 0.0, c, bins: &bins, weight: [1.0; 3], part: Part::ALL };
            direct.add_binned(&q, &mut rng, &mut got);
            let mut parts = vec![[0.0f32; 3]; bins.count];
            for j in 0..4 {
                direct.add_binned(&DirectBins { weight: [0.25; 3], part: Part { index: j, of: 4 }, ..q }, &mut rng, &mut parts);
            }
            let mut want = vec![0.0f64; bins.count];
            let (mx, mz) = (1000, 800);
            for i in 0..mx {
                for k in 0..mz {
                    let q = Vec3::new((i as f32 + 0.5) * 0.1, 300.0, (k as f32 + 0.5) * 0.1);
                    let v = q - p;
                    let d = v.length();
                    let g = (v.dot(n) / d) * (v.y / d) / (d * d) * 0.01;
                    if let Some(b) = bins.index(d as f64 / c) {
                        want[b] += 10.0 * g as f64 / bins.dt;
                    }
                }
            }
            let peak = want.iter().cloned().fold(0.0, f64::max);
            for b in 0..bins.count {
                assert!((got[b][0] as f64 - want[b]).abs() < 0.02 * peak, "{samples} rays, {p}: bin {b}: {} vs {}", got[b][0], want[b]);
                assert!((parts[b][0] - got[b][0]).abs() <= 1e-4 * peak as f32, "{samples} rays, {p}: bin {b}: parts {} vs {}", parts[b][0], got[b][0]);
            }
            let (sg, sw) = (got.iter().map(|v| v[0] as f64).sum::<f64>(), want.iter().sum::<f64>());
            assert!((sg / sw - 1.0).abs() < 2e-3, "{samples} rays, {p}: total {sg} vs {sw}");
        }
    }

    #[test]
    fn pilot_rays_keep_the_light_of_lit_and_penumbra_points() {
        // The lamp and a plate at y = 200 hiding everything at z < 20 there.
        let text = format!("{LAMP}void plastic black 0 0 5 0 0 0 0 0\nblack polygon plate 0 0 12  -500 200 -500  500 200 -500  500 200 20  -500 200 20\n");
        let scene = parse_str(&text, "lamp.rad", &LoadOptions::default()).unwrap();
        let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        let bins = TimeBins::new(250.0e-9, 450.0e-9, 100).unwrap();
        let c = 1e9;
        let n = Vec3::Y;
        let run = |pilots: bool, p: Vec3| {
            let direct = DirectLight::new(&emitters, accel.as_ref(), 256, None).with_pilots(pilots);
            let mut got = vec![[0.0f32; 3]; bins.count];
            direct.add_binned(&DirectBins { p, n, delay: 0.0, c, bins: &bins, weight: [1.0; 3], part: Part::ALL }, &mut Rng::new(1, 2), &mut got);
            got.iter().map(|v| v[0] as f64 * bins.dt).sum::<f64>()
        };
        // Lit (every line to the lamp crosses y = 200 at z ≥ 20): the same light, exactly.
        let lit = Vec3::new(50.0, 0.0, 200.0);
        assert!(run(false, lit) > 0.0);
        assert_eq!(run(true, lit), run(false, lit));
        // Hidden (every line crosses at z < 20): none either way.
        let hidden = Vec3::new(50.0, 0.0, -150.0);
        assert_eq!((run(true, hidden), run(false, hidden)), (0.0, 0.0));
        // In the penumbra the pilots disagree and every cell takes its ray:
        // the lamp's unhidden part, as a brute-force sum finds it.
        let p = Vec3::new(50.0, 0.0, 40.0);
        let mut want = 0.0f64;
        for i in 0..500 {
            for k in 0..400 {
                let q = Vec3::new((i as f32 + 0.5) * 0.2, 300.0, (k as f32 + 0.5) * 0.2);
                let z = p.z + (q.z - p.z) * (200.0 / 300.0);
                if z >= 20.0 {
                    let v = q - p;
                    let d = v.length();
                    want += 10.0 * ((v.dot(n) / d) * (v.y / d) / (d * d) * 0.04) as f64;
                }
            }
        }
        let got = run(true, p);
        assert!(want > 0.1 * run(false, lit) && (got / want - 1.0).abs() < 0.03, "penumbra {got} vs {want}");
    }

    /// The density at one time (a window of ± 0.5 ps) against the binned
    /// profile of the same cells at the same points: equal where the profile
    /// is smooth over a bin.
    #[test]
    fn density_at_a_time_matches_the_binned_profile() {
        let scene = parse_str(LAMP, "lamp.rad", &LoadOptions::default()).unwrap();
        let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        let c = 1e9;
        for samples in [4, 16] {
            let direct = DirectLight::new(&emitters, accel.as_ref(), samples, None);
            let bins = TimeBins::new(250.0e-9, 450.0e-9, 400).unwrap();
            for p in [Vec3::new(50.0, 0.0, 40.0), Vec3::new(-120.0, 0.0, 200.0)] {
                let n = Vec3::Y;
                let mut got = vec![[0.0f32; 3]; bins.count];
                direct.add_binned(&DirectBins { p, n, delay: 0.0, c, bins: &bins, weight: [1.0; 3], part: Part::ALL }, &mut Rng::new(1, 2), &mut got);
                let peak = got.iter().map(|v| v[0]).fold(0.0, f32::max);
                let earliest = direct.earliest_arrival(p, c);
                for b in (0..bins.count).step_by(7) {
                    let t = bins.t0 + (b as f64 + 0.5) * bins.dt;
                    let h = 0.5e-12;
                    let q = DirectAt { p, n, delay: 0.0, c, window: Window::Box { lo: t - h, hi: t + h }, scale: 0.5 / h, earliest };
                    let at = direct.windowed(&q, &mut Rng::new(1, 2))[0];
                    let smooth = b > 0 && b + 1 < bins.count && (got[b - 1][0] - got[b + 1][0]).abs() < 0.05 * peak;
                    if smooth {
                        assert!((at - got[b][0]).abs() < 0.03 * peak, "{samples} samples, {p}, t {t:e}: at t {at} vs bin {}", got[b][0]);
                    }
                }
            }
        }
    }

    /// ∫ cos·cos/d² dA over a triangle by the midpoint rule on 250² congruent pieces.
    fn brute_irradiance(p: Vec3, n: Vec3, t: &[Vec3; 3], visible: impl Fn(Vec3) -> bool) -> f64 {
        let nt = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        let mut pieces = Vec::new();
        subdivide(t, 250, &mut pieces);
        let mut e = 0.0;
        for c in &pieces {
            let q = (c[0] + c[1] + c[2]) / 3.0;
            let v = (q - p).as_dvec3();
            let d2 = v.length_squared();
            let (cos_r, cos_e) = (v.dot(n.as_dvec3()) / d2.sqrt(), -v.dot(nt.as_dvec3()) / d2.sqrt());
            if cos_r > 0.0 && cos_e > 0.0 && visible(q) {
                e += cos_r * cos_e / d2 * 0.5 * ((c[1] - c[0]).cross(c[2] - c[0]).length() as f64);
            }
        }
        e
    }

    /// Lambert's polygon formula against the midpoint rule: a triangle
    /// wholly in front of the point, one cut by its tangent plane, one
    /// seen from behind (nothing).
    #[test]
    fn triangle_irradiance_matches_integration() {
        let t = [Vec3::new(0.0, 3.0, 0.0), Vec3::new(2.0, 3.0, 0.0), Vec3::new(0.0, 3.0, 2.0)];
        let nt = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        assert!(nt.y < 0.0, "the triangle faces down");
        let cases = [
            (Vec3::new(0.5, 0.0, 0.5), Vec3::Y),
            (Vec3::new(-1.0, 1.0, 0.3), Vec3::X),
            // The tangent plane x = 1 cuts the triangle.
            (Vec3::new(1.0, 2.0, 0.2), Vec3::new(1.0, 0.2, 0.0).normalize()),
            (Vec3::new(0.3, 2.9, 0.3), Vec3::new(0.0, 1.0, 1.0).normalize()),
        ];
        for (p, n) in cases {
            let want = brute_irradiance(p, n, &t, |_| true);
            let got = triangle_irradiance(p, n, &t, nt) as f64;
            assert!(want > 1e-3 && (got / want - 1.0).abs() < 1e-3, "{p} {n}: {got} vs {want}");
        }
        assert_eq!(triangle_irradiance(Vec3::new(0.5, 4.0, 0.5), -Vec3::Y, &t, nt), 0.0);
        // A polygon large enough to fill the hemisphere gives π.
        let big = [Vec3::new(-1e4, 1.0, -1e4), Vec3::new(3e4, 1.0, -1e4), Vec3::new(-1e4, 1.0, 3e4)];
        let nb = (big[1] - big[0]).cross(big[2] - big[0]).normalize();
        assert!((triangle_irradiance(Vec3::ZERO, Vec3::Y, &big, nb) - std::f32::consts::PI).abs() < 2e-3);
    }

    /// The final gather's one ray per cell with its control variate, over
    /// many random streams, against the integral with visibility below a
    /// lamp of two triangles half hidden by an opaque sheet at height 150
    /// (x < 50): a point in full view (where it is exact, every stream
    /// alike), one in the penumbra and one in the umbra (nothing).
    #[test]
    fn point_weighted_cells_are_unbiased_and_exact_in_full_view() {
        let text = format!("{LAMP}void plastic black 0 0 5 0 0 0 0 0\nblack polygon sheet 0 0 12  -2000 150 -2000  50 150 -2000  50 150 2000  -2000 150 2000\n");
        let scene = parse_str(&text, "lamp.rad", &LoadOptions::default()).unwrap();
        let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
        let emitters = Emitters::from_scene(&scene, 1.0);
        let direct = DirectLight::new(&emitters, accel.as_ref(), 1, None).point_weighted();
        let tris = emitters.list[0].triangles().unwrap().to_vec();
        assert_eq!(tris.len(), 2);
        for (p, what) in [(Vec3::new(300.0, 0.0, 40.0), "lit"), (Vec3::new(50.0, 0.0, 40.0), "penumbra"), (Vec3::new(-300.0, 0.0, 60.0), "umbra")] {
            let n = Vec3::Y;
            // The sheet hides a source point q where the segment p–q crosses y = 150 at x < 50.
            let seen = |q: Vec3| {
                let s = (150.0 - p.y) / (q.y - p.y);
                p.x + s * (q.x - p.x) >= 50.0
            };
            let want: f64 = 10.0 * tris.iter().map(|t| brute_irradiance(p, n, t, seen)).sum::<f64>();
            let runs = 20000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for k in 0..runs {
                let e = direct.irradiance(p, n, &mut Rng::new(7, k), 0)[0] as f64;
                sum += e;
                sum2 += e * e;
            }
            let mean = sum / runs as f64;
            let sd = (sum2 / runs as f64 - mean * mean).max(0.0).sqrt();
            match what {
                "lit" => assert!(sd < 1e-5 * mean && (mean / want - 1.0).abs() < 1e-3, "{what}: {mean} ± {sd} vs {want}"),
                "umbra" => assert!(want == 0.0 && mean == 0.0 && sd == 0.0, "{what}: {mean} vs {want}"),
                _ => {
                    let tol = 4.0 * sd / (runs as f64).sqrt() + 1e-3 * want;
                    assert!(sd > 0.0 && (mean - want).abs() < tol, "{what}: {mean} ± {sd} vs {want}");
                }
            }
        }
    }
}
