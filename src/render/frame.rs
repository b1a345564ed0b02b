//! Transient frames: eye rays from a camera (or points) meet the photon map.
//!
//! An eye path follows specular surfaces (mirror, glass, dielectric and the
//! specular lobes of plastic and metal) to diffuse hits, up to `max_depth`,
//! accumulating its own optical path length s_eye. At each diffuse hit the
//! pixel gains weight·ρ/π·estimate. The surface is evaluated at
//!
//! * `Clock::World`: time t, as in the seed (everything "at once");
//! * `Clock::Camera`: time t − s_eye/c, what a time-resolved camera at the
//!   eye records at t (delays through mirrors and glass included).
//!
//! Light sources seen directly, distant ones (sky, sun) included, are part of the response: in `steady`, `step`
//! and `pulse` they show their radiance once they are on, and in `density`
//! they are a pulse at their emission time, drawn as L spread over the
//! estimate's own time window so that it integrates to L over time.
//!
//! Rows are rendered in parallel (rayon); every pixel has its own random
//! stream, so the image does not depend on the thread count.

use crate::geometry::{offset_origin, Hit, Intersector, Ray};
use crate::base::sampling::Rng;
use crate::map::estimate::{Estimator, PulseShape, Quantity};
use crate::map::window::{window_for, TimeQuery, Window};
use crate::map::kdtree::Neighbours;
use crate::base::photon::Photon;
use crate::render::camera::Camera;
use crate::render::direct::{DirectAt, DirectLight};
use crate::render::gather::Gather;
use crate::scene::{Rgb, Scene};
use crate::shading::{mean, Bsdf, Context, Mode, Shaded, Shading, RayKind};
use glam::Vec3;
use rayon::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Clock {
    World,
    Camera,
}

impl Clock {
    pub fn name(&self) -> &'static str {
        match self {
            Clock::World => "world",
            Clock::Camera => "camera",
        }
    }
}

#[derive(Clone, Debug)]
pub struct FrameSettings {
    pub quantity: Quantity,
    pub clock: Clock,
    /// Time in seconds (ignored by `steady`).
    pub time: f64,
    /// Jittered eye rays per pixel (1 = through the pixel centre).
    pub spp: u32,
    /// Maximum number of specular bounces along an eye path.
    pub max_depth: u32,
    pub seed: u64,
    /// Relative half-width of indirect photons' time boxes in `density`,
    /// `step` and `pulse` (see [`crate::map::window`]).
    pub blur: f64,
    /// Frames with one eye ray per pixel (all quantities but `seed`): the
    /// photon map is searched at every other pixel of every other row. A pixel between
    /// two searched or interpolated ones (along its row, or else its
    /// column) that see the same plane close by (well inside the photon
    /// search radius) takes the mean of their photon estimates instead of
    /// its own, as Radiance's rpict interpolates between its `-ps` samples;
    /// direct light and everything else is still computed per pixel.
    pub interpolate: bool,
    /// The image rows to render, `[first, end)` (clamped to the height): a
    /// shard of the frame. Each pixel keeps its own random stream, so the
    /// rows are those of the whole frame, bit for bit.
    pub rows: (u32, u32),
}

impl Default for FrameSettings {
    fn default() -> Self {
        FrameSettings { quantity: Quantity::Steady, clock: Clock::World, time: 0.0, spp: 1, max_depth: 8, seed: 0, blur: 0.05, interpolate: false, rows: ALL_ROWS }
    }
}

/// Every row of an image.
pub const ALL_ROWS: (u32, u32) = (0, u32::MAX);

/// The rows of shard `index` of `of` of an image `height` rows high: whole
/// row pairs, so that an interpolated frame's odd rows find their even
/// neighbours' estimates in the same shard.
pub fn shard_rows(height: u32, index: u32, of: u32) -> (u32, u32) {
    let pairs = height.div_ceil(2) as u64;
    let edge = |k: u32| ((2 * (pairs * k as u64 / of as u64)) as u32).min(height);
    (edge(index), edge(index + 1))
}

/// `rows` clamped to an image `height` rows high.
pub fn clamp_rows(rows: (u32, u32), height: u32) -> (u32, u32) {
    let end = rows.1.min(height);
    (rows.0.min(end), end)
}

/// Share of a gather's harmonic mean ray length within which neighbouring
/// pixels may take its mean (as the search radius bounds photon estimates).
const GATHER_REACH: f32 = 0.1;

/// A point on a surface and the unit normal on the side its light is
/// wanted from.
#[derive(Clone, Copy, Debug)]
pub struct Site {
    pub p: Vec3,
    pub n: Vec3,
}

/// Half-width (s) of the window whose mean is taken as the direct light's
/// density at t: far narrower than any source's spread of arrivals, so it
/// blurs no front, and independent of N.
const DIRECT_DENSITY_HALF: f64 = 0.5e-12;

/// A pixel's photon estimate at its one diffuse point, kept for its
/// neighbours to interpolate.
#[derive(Clone, Copy, Debug)]
struct PixelEstimate {
    e: Rgb,
    /// Search radius of the estimate (of the nearer one for a mean), scene units.
    r: f32,
    p: Vec3,
    n: Vec3,
}

/// Per-row eye paths for interpolated frames, reused between rows.
#[derive(Default)]
struct RowPaths {
    paths: Vec<EyePath>,
    rngs: Vec<Rng>,
}

/// A diffuse point reached by an eye path: where to evaluate the photon map.
#[derive(Clone, Copy, Debug)]
pub struct EyeVertex {
    pub p: Vec3,
    /// Normal on the side the eye path arrives from.
    pub n: Vec3,
    /// The shading normal there (`n` perturbed by textures): direct light's cosine.
    pub ns: Vec3,
    /// Path throughput times ρ/π (reflection) at this vertex.
    pub weight_r: Rgb,
    /// Path throughput times τ/π (diffuse transmission, light from behind).
    pub weight_t: Rgb,
    /// Optical path length of the eye path up to here, scene units.
    pub s_eye: f32,
}

/// An emitter seen along an eye path.
#[derive(Clone, Copy, Debug)]
pub struct EyeEmission {
    pub radiance: Rgb,
    pub s_eye: f32,
}

/// Everything an eye path needs that does not change between pixels.
pub struct RenderContext<'a, S: AsRef<[Photon]>> {
    pub scene: &'a Scene,
    pub shading: &'a Shading,
    pub accel: &'a dyn Intersector,
    pub estimator: Estimator<'a, S>,
    /// For `steady` frames and cubes: direct light by shadow rays instead of
    /// direct photons (the estimator's filter must then exclude bounce 0).
    pub direct: Option<DirectLight<'a>>,
    /// A final gather at every eye vertex in place of its photon estimate.
    pub gather: Option<Gather<'a, S>>,
}

/// The most branches one eye ray splits into at glass and dielectrics.
pub const MAX_BRANCHES: usize = 8;

/// Extra rays an eye path sends from a highlight (a rough specular lobe at
/// its first hit) to find the emitters it reflects: one ray alone shows a
/// lamp's highlight as speckle.
pub const HIGHLIGHT_PROBES: u32 = 8;

/// Where a highlight's probes start from: the path's state at the hit.
#[derive(Clone, Copy)]
struct Probe {
    p: Vec3,
    /// Normal on the side the ray arrived from.
    n: Vec3,
    weight: Rgb,
    s: f32,
    medium: f32,
}

/// What an eye ray meets at a surface ([`RenderContext::meet`]).
enum Met<'s> {
    Passed,
    Ended,
    Surface(Bsdf<'s>),
}

/// An eye-path branch still to follow.
#[derive(Clone, Copy)]
struct Branch {
    ray: Ray,
    tmax: f32,
    weight: Rgb,
    /// Optical path length so far, scene units.
    s: f32,
    /// Index of the medium the ray travels in.
    medium: f32,
    depth: u32,
    /// The share of the emission it meets through mirror-like surfaces
    /// that it stands for: below 1 after a highlight's probes took the
    /// rest, 1 again past a diffuse or rough surface.
    share: f32,
    /// Eye until a sample that is not a delta lobe.
    view: RayKind,
}

/// Vertices along one eye path; reused to avoid allocating per pixel.
#[derive(Default)]
pub struct EyePath {
    pub vertices: Vec<EyeVertex>,
    pub emissions: Vec<EyeEmission>,
}

impl<S: AsRef<[Photon]> + Sync> RenderContext<'_, S> {
    /// Follows an eye ray through specular surfaces, recording the diffuse
    /// vertices and emitters it meets. Glass, dielectrics and interfaces
    /// split the path into the reflected and the transmitted ray, as
    /// Radiance's rpict does, while the eye ray has fewer than
    /// [`MAX_BRANCHES`] branches; past that (and at every other specular
    /// surface) one way is chosen at random, weights adjusted, so the cost
    /// stays bounded. Every branch's vertices go into `path`.
    pub fn trace_eye(&self, ray: Ray, tmax: f32, max_depth: u32, rng: &mut Rng, path: &mut EyePath) {
        path.vertices.clear();
        path.emissions.clear();
        let mut waiting = [None; MAX_BRANCHES];
        let (mut queued, mut started) = (0, 1);
        let mut next = Some(Branch { ray, tmax, weight: [1.0; 3], s: 0.0, medium: 1.0, depth: 0, share: 1.0, view: RayKind::Eye });
        while let Some(Branch { mut ray, mut tmax, mut weight, mut s, mut medium, mut depth, mut share, mut view }) = next {
            let mut passes = 0;
            while depth <= max_depth && passes < 64 {
                let Some(hit) = self.accel.intersect(&ray, tmax) else {
                    // Escaped: it sees the distant sources (sky, sun, ground glow)
                    // in its direction, unless the camera's far clip stopped it.
                    if tmax.is_infinite() {
                        if let Some(l) = self.shading.escaped(&ray) {
                            path.emissions.push(EyeEmission { radiance: [0, 1, 2].map(|c| weight[c] * l[c] * share), s_eye: s });
                        }
                    }
                    break;
                };
                tmax = f32::INFINITY;
                s += medium * hit.t * ray.d.length();
                let n = hit.facing(&ray);
                let bsdf = match self.meet(&hit, &mut ray, n, weight.map(|w| w * share), s, view, path) {
                    Met::Passed => {
                        passes += 1;
                        continue;
                    }
                    Met::Ended => break,
                    Met::Surface(bsdf) => bsdf,
                };
                if bsdf.is_diffuse() {
                    share = 1.0;
                    let inv_pi = std::f32::consts::FRAC_1_PI;
                    let (rho, tau) = (bsdf.diffuse_reflectance(), bsdf.diffuse_transmittance());
                    path.vertices.push(EyeVertex {
                        p: hit.p,
                        n,
                        ns: bsdf.n,
                        weight_r: [0, 1, 2].map(|c| weight[c] * rho[c] * inv_pi),
                        weight_t: [0, 1, 2].map(|c| weight[c] * tau[c] * inv_pi),
                        s_eye: s,
                    });
                }
                let sc = match bsdf.branches(ray.d).filter(|_| started < MAX_BRANCHES) {
                    Some([Some(a), Some(b)]) => {
                        waiting[queued] = Some(Branch {
                            ray: Ray::new(offset_origin(hit.p, n, b.dir), b.dir),
                            tmax: f32::INFINITY,
                            weight: b.apply(weight),
                            s,
                            medium: b.medium.unwrap_or(medium),
                            depth: depth + 1,
                            share,
                            view,
                        });
                        queued += 1;
                        started += 1;
                        a
                    }
                    Some([Some(a), None] | [None, Some(a)]) => a,
                    Some([None, None]) => break,
                    None => {
                        let sc = bsdf.sample(&Context::new(Mode::Radiance), ray.d, rng);
                        // A highlight at the first hit: what the lobe reflects
                        // where it first meets a surface, from HIGHLIGHT_PROBES more
                        // rays; the path goes on with its share of that.
                        if depth == 0 && bsdf.has_glossy() {
                            share = self.probe_highlight(&bsdf, &ray, Probe { p: hit.p, n, weight, s, medium }, rng, path);
                        } else if sc.is_some_and(|sc| !sc.delta) {
                            share = 1.0;
                        }
                        match sc {
                            Some(sc) => sc,
                            None => break,
                        }
                    }
                };
                weight = sc.apply(weight);
                if let Some(m) = sc.medium {
                    medium = m;
                }
                if !sc.delta {
                    view = RayKind::Indirect;
                }
                ray = Ray::new(offset_origin(hit.p, n, sc.dir), sc.dir);
                depth += 1;
            }
            next = if queued > 0 {
                queued -= 1;
                waiting[queued].take()
            } else {
                None
            };
        }
    }

    /// What `ray`, seen as `view`, meets at `hit` (`n`: the normal on its side): a transparent
    /// surface it passes (its origin moved on), an emitter that ends it (the
    /// emission seen, times `weight`, recorded at path length `s`), or a
    /// surface to scatter from.
    #[allow(clippy::too_many_arguments)]
    fn meet<'s>(&'s self, hit: &Hit, ray: &mut Ray, n: Vec3, weight: Rgb, s: f32, view: RayKind, path: &mut EyePath) -> Met<'s> {
        // Eye paths see an illum's alternate (source.c's `passillum`).
        match self.shading.alternate(hit, ray, view) {
            Shaded::Transparent => {
                ray.o = offset_origin(hit.p, n, ray.d);
                Met::Passed
            }
            Shaded::Emitter(e) => {
                if let Some(l) = e.seen() {
                    path.emissions.push(EyeEmission { radiance: [0, 1, 2].map(|c| weight[c] * l[c]), s_eye: s });
                }
                Met::Ended
            }
            Shaded::Illum => Met::Ended,
            Shaded::Surface(b) => Met::Surface(b),
        }
    }

    /// Samples `bsdf`'s scattering of `ray` at `at.p` (normal `at.n`)
    /// [`HIGHLIGHT_PROBES`] more times. Each probe follows mirror-like
    /// surfaces (glass, dielectrics, mirrors) and adds the emission it meets
    /// before any diffuse or rough one, as one of `HIGHLIGHT_PROBES` + 1
    /// equal shares; the path's own sample keeps the last share of what it
    /// meets that way (`Branch::share`). A highlight's lamps and windows
    /// are then found by more than one ray, and the mean is unchanged.
    /// Returns the path's share.
    fn probe_highlight(&self, bsdf: &Bsdf, ray: &Ray, at: Probe, rng: &mut Rng, path: &mut EyePath) -> f32 {
        let share = 1.0 / (HIGHLIGHT_PROBES + 1) as f32;
        let ctx = Context::new(Mode::Radiance);
        for _ in 0..HIGHLIGHT_PROBES {
            let Some(sc) = bsdf.sample(&ctx, ray.d, rng) else { continue };
            let view = if sc.delta { RayKind::Eye } else { RayKind::Indirect };
            let mut weight = sc.apply(at.weight);
            let mut medium = sc.medium.unwrap_or(at.medium);
            let mut r = Ray::new(offset_origin(at.p, at.n, sc.dir), sc.dir);
            let mut s = at.s;
            for _ in 0..64 {
                let Some(hit) = self.accel.intersect(&r, f32::INFINITY) else {
                    if let Some(l) = self.shading.escaped(&r) {
                        path.emissions.push(EyeEmission { radiance: [0, 1, 2].map(|c| weight[c] * l[c] * share), s_eye: s });
                    }
                    break;
                };
                s += medium * hit.t * r.d.length();
                let n = hit.facing(&r);
                let b = match self.meet(&hit, &mut r, n, weight.map(|w| w * share), s, view, path) {
                    Met::Passed => continue,
                    Met::Ended => break,
                    Met::Surface(b) => b,
                };
                let next = if b.is_diffuse() { None } else { b.sample(&ctx, r.d, rng) };
                let Some(next) = next.filter(|x| x.delta) else { break };
                weight = next.apply(weight);
                if let Some(m) = next.medium {
                    medium = m;
                }
                r = Ray::new(offset_origin(hit.p, n, next.dir), next.dir);
            }
        }
        share
    }

    /// The picture value along one eye path, in the quantity's radiance unit.
    pub fn shade(&self, path: &EyePath, settings: &FrameSettings, scratch: &mut Neighbours, rng: &mut Rng) -> Rgb {
        self.shade_with(path, settings, scratch, rng, None, None)
    }

    /// [`shade`](Self::shade), where a path with one vertex may take its
    /// photon estimate from `given` instead of a search, and hands the one
    /// it used to `record` (if it reflects only).
    fn shade_with(
        &self,
        path: &EyePath,
        settings: &FrameSettings,
        scratch: &mut Neighbours,
        rng: &mut Rng,
        given: Option<PixelEstimate>,
        mut record: Option<&mut Option<PixelEstimate>>,
    ) -> Rgb {
        let single = path.vertices.len() == 1;
        let c = self.estimator.settings.c;
        let mut out = [0.0f32; 3];
        let eval_time = |s_eye: f32| match settings.clock {
            Clock::World => settings.time,
            Clock::Camera => settings.time - s_eye as f64 / c,
        };
        for v in &path.vertices {
            let t = eval_time(v.s_eye);
            if settings.quantity.needs_time() && t < 0.0 && settings.quantity != Quantity::Density {
                continue; // nothing has arrived yet
            }
            if mean(v.weight_r) > 0.0 {
                let est = match given.filter(|_| single) {
                    Some(g) => g,
                    None => match &self.gather {
                        // Interpolated within a tenth of the gather rays' harmonic mean length.
                        Some(g) => {
                            let (e, len) = self.gathered(g, settings, Site { p: v.p, n: v.n }, t, scratch, rng);
                            PixelEstimate { e, r: GATHER_REACH * len, p: v.p, n: v.n }
                        }
                        None => {
                            let e = self.photon_estimate(settings, v.p, v.n, t, scratch);
                            PixelEstimate { e, r: scratch.max_dist2().sqrt(), p: v.p, n: v.n }
                        }
                    },
                };
                if let Some(r) = record.as_deref_mut().filter(|_| single && mean(v.weight_t) <= 0.0) {
                    *r = Some(est);
                }
                let mut e = est.e;
                if let Some(d) = &self.direct {
                    let ed = self.direct_light(d, settings.quantity, v.p, v.ns, t, rng);
                    for k in 0..3 {
                        e[k] += ed[k];
                    }
                }
                for k in 0..3 {
                    out[k] += v.weight_r[k] * e[k];
                }
            }
            if mean(v.weight_t) > 0.0 {
                // The far side's light, direct light there included.
                let mut e = self.photon_estimate(settings, v.p, -v.n, t, scratch);
                if let Some(d) = &self.direct {
                    let ed = self.direct_light(d, settings.quantity, v.p, -v.ns, t, rng);
                    for k in 0..3 {
                        e[k] += ed[k];
                    }
                }
                for k in 0..3 {
                    out[k] += v.weight_t[k] * e[k];
                }
            }
        }
        for em in &path.emissions {
            let t = eval_time(em.s_eye);
            let f = match settings.quantity {
                Quantity::Steady => 1.0,
                Quantity::Step | Quantity::Seed => (t >= 0.0) as u8 as f32,
                Quantity::Pulse { width, shape: PulseShape::Box } => (t >= 0.0 && t <= width) as u8 as f32,
                Quantity::Pulse { width, shape: PulseShape::Gaussian } => Window::Gauss { t: 0.0, width }.at(t) as f32,
                // A pulse at t = 0, spread over the estimator's time window after it.
                Quantity::Density => {
                    let half = self.density_half_window();
                    if (0.0..2.0 * half).contains(&t) {
                        (1.0 / (2.0 * half)) as f32
                    } else {
                        0.0
                    }
                }
            };
            for k in 0..3 {
                out[k] += em.radiance[k] * f;
            }
        }
        out
    }

    /// Irradiance at `p` (normal `n`) at `settings.time`: the photon
    /// estimate plus, with `direct`, the direct light by shadow rays.
    pub fn irradiance(&self, settings: &FrameSettings, p: Vec3, n: Vec3, scratch: &mut Neighbours, rng: &mut Rng) -> Rgb {
        let t = settings.time;
        let mut e = match &self.gather {
            Some(g) => self.gathered(g, settings, Site { p, n }, t, scratch, rng).0,
            None => self.photon_estimate(settings, self.lookup_point(p, n), n, t, scratch),
        };
        if let Some(d) = &self.direct {
            let ed = self.direct_light(d, settings.quantity, p, n, t, rng);
            for k in 0..3 {
                e[k] += ed[k];
            }
        }
        e
    }

    /// Where the photons for a point `p` (normal `n`) are looked up: the
    /// surface point behind p, along −n within the bound on the search
    /// radius, on a surface facing n; else p. Points given by the user
    /// (rtrace -I, probes) often sit a little above their surface, and a
    /// lookup counts only photons on a surface through it
    /// ([`crate::map::estimate::OnSurface`]). One short ray.
    pub(crate) fn lookup_point(&self, p: Vec3, n: Vec3) -> Vec3 {
        let o = offset_origin(p, n, n);
        let ray = Ray::new(o, -n);
        let reach = self.estimator.settings.max_radius + (o - p).length();
        match self.accel.intersect(&ray, reach) {
            Some(h) if h.facing(&ray).dot(n) > 0.5 => h.p,
            _ => p,
        }
    }

    /// The photon estimate at `x` (normal `n`) at time `t` on the world
    /// clock: steady and seed as they are, the others from the 3D
    /// neighbourhood weighted in time (see [`crate::map::window`]), cut
    /// where light cannot yet have arrived.
    pub(crate) fn photon_estimate(&self, settings: &FrameSettings, x: Vec3, n: Vec3, t: f64, scratch: &mut Neighbours) -> Rgb {
        match settings.quantity {
            Quantity::Steady | Quantity::Seed => self.estimator.irradiance(settings.quantity, x, n, t, scratch),
            q => {
                let c = self.estimator.settings.c;
                let earliest = self.direct.as_ref().map_or(f64::NEG_INFINITY, |d| d.earliest_arrival(x, c));
                let at = TimeQuery { x, n, delay: 0.0, earliest, blur: settings.blur, weight: [1.0; 3] };
                self.estimator.windowed(q, t, &at, scratch)
            }
        }
    }

    /// The direct light at `p` by shadow rays for `quantity` at time `t`:
    /// all by the same strata and random numbers, each stratum's light
    /// spread over its range of arrival times, so that `step` equals
    /// `steady` once everything has arrived and pulses that tile time add
    /// up to it.
    pub(crate) fn direct_light(&self, d: &DirectLight, quantity: Quantity, p: Vec3, n: Vec3, t: f64, rng: &mut Rng) -> Rgb {
        let c = self.estimator.settings.c;
        let (window, scale) = match quantity {
            Quantity::Steady => return d.irradiance(p, n, rng, 0),
            // The seed's form takes direct light from its photons.
            Quantity::Seed => return [0.0; 3],
            // The density at t itself (the arrivals' exact spreads over a
            // window too narrow to blur any front; independent of N).
            Quantity::Density => (Window::Box { lo: t - DIRECT_DENSITY_HALF, hi: t + DIRECT_DENSITY_HALF }, 0.5 / DIRECT_DENSITY_HALF),
            q => (window_for(q, t).expect("step and pulse have windows"), 1.0),
        };
        d.windowed(&DirectAt { p, n, delay: 0.0, c, window, scale, earliest: d.earliest_arrival(p, c) }, rng)
    }

    /// Half-width in seconds of the temporal window used to draw emitters in
    /// `density` frames: the bound on the search radius in path length, or
    /// 10 ps when the radius is unbounded.
    fn density_half_window(&self) -> f64 {
        let st = &self.estimator.settings;
        if st.max_radius.is_finite() {
            st.max_radius as f64 / (st.time_scale as f64 * st.c)
        } else {
            1e-11
        }
    }

    /// Renders one frame (its `settings.rows`), row 0 at the top, in the
    /// quantity's radiance unit.
    pub fn render(&self, camera: &Camera, width: u32, height: u32, settings: &FrameSettings, progress: Option<&indicatif::ProgressBar>) -> Vec<Rgb> {
        if settings.interpolate && settings.spp <= 1 && settings.quantity != Quantity::Seed {
            return self.render_interpolated(camera, width, height, settings, progress);
        }
        let (y0, y1) = clamp_rows(settings.rows, height);
        let mut pixels = vec![[0.0f32; 3]; (width * (y1 - y0)) as usize];
        let spp = settings.spp.max(1);
        pixels.par_chunks_mut(width as usize).enumerate().for_each_init(
            || (EyePath::default(), Neighbours::with_capacity(self.estimator.settings.n)),
            |(path, scratch), (i, row)| {
                let y = y0 as usize + i;
                scratch.forget(); // a row's result must not depend on the thread's previous rows
                for (x, px) in row.iter_mut().enumerate() {
                    let mut rng = Rng::new(settings.seed, (y as u64) * width as u64 + x as u64);
                    let mut sum = [0.0f32; 3];
                    for _ in 0..spp {
                        let (jx, jy) = if spp == 1 { (0.5, 0.5) } else { (rng.next_f32() as f64, rng.next_f32() as f64) };
                        let Some((ray, tmax)) = camera.ray(x as f64 + jx, y as f64 + jy) else { continue };
                        self.trace_eye(ray, tmax, settings.max_depth, &mut rng, path);
                        let v = self.shade(path, settings, scratch, &mut rng);
                        for k in 0..3 {
                            sum[k] += v[k];
                        }
                    }
                    *px = sum.map(|v| v / spp as f32);
                }
                if let Some(bar) = progress {
                    bar.inc(1);
                }
            },
        );
        pixels
    }

    /// [`render`](Self::render) with `settings.interpolate`. The even rows
    /// go first: each is traced, its even pixels searched, then its odd
    /// ones interpolated where [`interpolable`] allows. Then the odd rows,
    /// each pixel from the pixels above and below where it allows. Every
    /// row depends only on its own pixels and the even rows, so the frame
    /// does not depend on the thread count.
    fn render_interpolated(&self, camera: &Camera, width: u32, height: u32, settings: &FrameSettings, progress: Option<&indicatif::ProgressBar>) -> Vec<Rgb> {
        let (w, h) = (width as usize, height as usize);
        let (y0, y1) = clamp_rows(settings.rows, height);
        // Row pairs [a, b) are ours; a shard ending on an even row also
        // needs that row's estimates for its last odd row.
        let (a, b) = (y0 as usize / 2, (y1 as usize).div_ceil(2));
        let kb = (b + 1).min(h.div_ceil(2));
        let mut pixels = vec![[0.0f32; 3]; 2 * w * (kb - a)];
        // The even rows' estimates, row k holding image row 2(a + k).
        let mut kept: Vec<Option<PixelEstimate>> = vec![None; w * (kb - a)];
        let init = || (RowPaths::default(), Neighbours::with_capacity(self.estimator.settings.n));
        let done = || {
            if let Some(bar) = progress {
                bar.inc(1);
            }
        };
        // A chunk is a row pair: the even row, then the odd one.
        pixels.par_chunks_mut(2 * w).zip(kept.par_chunks_mut(w)).enumerate().for_each_init(init, |(rp, scratch), (k, (px, est))| {
            scratch.forget(); // a row's result must not depend on the thread's previous rows
            self.trace_row(camera, 2 * (a + k), width, settings, rp);
            let RowPaths { paths, rngs } = rp;
            let row = &mut px[..w];
            for x in (0..w).step_by(2) {
                row[x] = self.shade_with(&paths[x], settings, scratch, &mut rngs[x], None, Some(&mut est[x]));
            }
            for x in (1..w).step_by(2) {
                let given = interpolable(&paths[x], est[x - 1], est.get(x + 1).copied().flatten());
                row[x] = self.shade_with(&paths[x], settings, scratch, &mut rngs[x], given, Some(&mut est[x]));
            }
            if a + k < b {
                done();
            }
        });
        let kept = &kept;
        pixels.par_chunks_mut(2 * w).enumerate().for_each_init(init, |(rp, scratch), (k, px)| {
            let y = 2 * (a + k) + 1;
            if y >= h || a + k >= b {
                return;
            }
            scratch.forget();
            self.trace_row(camera, y, width, settings, rp);
            let RowPaths { paths, rngs } = rp;
            let above = &kept[k * w..(k + 1) * w];
            let below = kept.get((k + 1) * w..(k + 2) * w);
            for x in 0..w {
                let given = below.and_then(|b| interpolable(&paths[x], above[x], b[x]));
                px[w + x] = self.shade_with(&paths[x], settings, scratch, &mut rngs[x], given, None);
            }
            done();
        });
        let first = (y0 as usize - 2 * a) * w;
        pixels.drain(..first);
        pixels.truncate(w * (y1 - y0) as usize);
        pixels
    }

    /// Traces the eye paths through the pixel centres of row `y`, with each
    /// pixel's own random stream.
    fn trace_row(&self, camera: &Camera, y: usize, width: u32, settings: &FrameSettings, rp: &mut RowPaths) {
        let w = width as usize;
        rp.paths.resize_with(w, EyePath::default);
        rp.rngs.clear();
        for (x, path) in rp.paths.iter_mut().enumerate() {
            let mut rng = Rng::new(settings.seed, (y as u64) * width as u64 + x as u64);
            match camera.ray(x as f64 + 0.5, y as f64 + 0.5) {
                Some((ray, tmax)) => self.trace_eye(ray, tmax, settings.max_depth, &mut rng, path),
                None => {
                    path.vertices.clear();
                    path.emissions.clear();
                }
            }
            rp.rngs.push(rng);
        }
    }
}

/// The mean of the photon estimates `a` and `b` (of the pixels on either
/// side) for a pixel whose eye `path` sees one diffuse point, if the three
/// lie on one plane (normals within 2.6°, offsets along the normal under
/// 1 % of the reach) with the pixel's point inside both estimates' search
/// discs (the reach is the smaller radius): both discs then cover the
/// pixel's point, their mean is exact where irradiance varies linearly,
/// and it differs from the pixel's own estimate by less than that
/// estimate's noise (tests/cli.rs compares both ways).
fn interpolable(path: &EyePath, a: Option<PixelEstimate>, b: Option<PixelEstimate>) -> Option<PixelEstimate> {
    let (a, b) = (a?, b?);
    let v = match path.vertices.as_slice() {
        [v] if mean(v.weight_t) <= 0.0 => v,
        _ => return None,
    };
    let reach = a.r.min(b.r);
    for u in [&a, &b] {
        let d = u.p - v.p;
        if u.n.dot(v.n) < 0.999 || d.length() > reach || d.dot(v.n).abs() > 0.01 * reach {
            return None;
        }
    }
    Some(PixelEstimate { e: [0, 1, 2].map(|c| 0.5 * (a.e[c] + b.e[c])), r: a.r.min(b.r), p: v.p, n: v.n })
}
