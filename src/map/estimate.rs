//! Density estimates of irradiance in space and time, each with its unit.
//!
//! A photon carries flux Φ in W (power of a source that is on for good), and
//! path length s; the time density of irradiance at x is
//! h(x, t) = Σ Φ_p δ(t − s_p/c) / dA, in W/m²/s, whose integral over t is the
//! steady irradiance. The estimators (`Quantity`):
//!
//! | quantity | search | estimate | unit |
//! |---|---|---|---|
//! | `density` | indirect photons: N nearest in 4D, metric \|Δx\|² + (w·Δs)² | c·w·ΣΦ / ((4/3)π r³) | W/m²/s |
//! |           | direct photons: N nearest in 3D, each over its own width τ in s | c·ΣΦ·K_τ(s_p − c·t) / (π r²) | W/m²/s |
//! | `step`    | N nearest in 3D with s_p ≤ c·t | ΣΦ / (π r²) | W/m² |
//! | `pulse`   | N nearest in 3D with s_p within the pulse | Σ w(τ)Φ / (π r²) | W/m² |
//! | `steady`  | N nearest in 3D | ΣΦ / (π r²) | W/m² |
//! | `seed`    | N nearest in 4D, w = 1 | ΣΦ / (π r²) | W/m² |
//!
//! Why `density` divides by a 3D ball: surface photons fill a 2D surface
//! times 1D path length, so a 4D ball of radius r around (x, c·t) meets
//! them in a 3D ellipsoid of extent r on the surface and r/w in s, of volume
//! (4/3)π r³/w (surface area × path length). Dividing ΣΦ by it gives flux
//! per area per unit path length; one unit of s is 1/c seconds. The seed's
//! ΣΦ/(πr²) over the 4D ball therefore equals h times an implicit pulse of
//! length (4/3)·r/(w·c): its normalisation is only right in the limit.
//!
//! The 4D ball expects photons to fill path length around the surface
//! smoothly, which indirect light does. A direct wavefront is sharper than
//! the ball, which then keeps growing on both sides of the front to find N
//! photons: its time integral over a sharp front would be 3/2 of the steady
//! value with the box kernel (5/4 with Epanechnikov). So direct photons get
//! a neighbourhood of their own, the N nearest in 3D at any time, and each
//! is spread over a width τ_p in s, the distance to its ⌈N/4⌉-th neighbour
//! in s among them. τ_p does not depend on t, so this part integrates over
//! time to the steady estimate of the same photons exactly, and the front
//! is as sharp as the photons' own spread of arrivals across the disc
//! (tests/analytic: ∫h dt / steady = 1.000 at a sharp front). The one-pass
//! [`Estimator::binned`] (cubes and probes) searches in space only and bins
//! in time, and integrates to the steady value exactly too.
//!
//! `pulse` is the irradiance at t when each source emits a pulse of length
//! Δt at its rated power: h convolved with a window of area Δt (box of
//! width Δt, or the Gaussian exp(−π τ²/Δt²)). It tends to `step` as Δt grows.
//!
//! All estimates use N−1 of the N neighbours' worth of flux (the N-th photon
//! lies on the boundary by construction), which makes the box estimate
//! unbiased for a uniform density; the Epanechnikov kernel gives the
//! boundary photon zero weight and is unbiased in the same sense.
//! Photons whose stored normal is more than 60° from the query normal are
//! ignored, as Radiance does, so that light on the other side of a thin wall
//! or on a perpendicular wall does not leak in; so are photons on a
//! parallel surface just in front of or behind the query's (the ground
//! under a floor, beyond a wall of zero thickness), which Radiance counts
//! ([`OnSurface`]); with the scene, neither are photons beyond a wall
//! across the lookup's disc ([`Walls`]). Lookups are made on surfaces: user points off them
//! are first moved onto the surface behind them (`render::frame`); a
//! probe of a map without its scene looks up at the points as given.

use super::kdtree::{Budget, IndirectSearch, Metric, Neighbours, PhotonTree};
use super::walls::Walls;
use super::window::TimeQuery;
use crate::base::photon::Photon;
use crate::geometry::Intersector;
use crate::base::TimeBins;
use glam::Vec3;
use std::f32::consts::PI;

/// What to estimate; see the module documentation for the formulas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Quantity {
    Density,
    Step,
    Pulse { width: f64, shape: PulseShape },
    Steady,
    Seed,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PulseShape {
    Box,
    #[value(alias = "gauss")]
    Gaussian,
}

impl Quantity {
    pub fn name(&self) -> &'static str {
        match self {
            Quantity::Density => "density",
            Quantity::Step => "step",
            Quantity::Pulse { .. } => "pulse",
            Quantity::Steady => "steady",
            Quantity::Seed => "seed",
        }
    }

    /// Unit of the irradiance-like estimate.
    pub fn irradiance_unit(&self) -> &'static str {
        match self {
            Quantity::Density => "W/m^2/s",
            _ => "W/m^2",
        }
    }

    /// Unit of the radiance a picture shows (ρ/π times the estimate).
    pub fn radiance_unit(&self) -> &'static str {
        match self {
            Quantity::Density => "W/sr/m^2/s",
            _ => "W/sr/m^2",
        }
    }

    /// Whether the estimate needs a time.
    pub fn needs_time(&self) -> bool {
        !matches!(self, Quantity::Steady)
    }
}

/// Radial kernel over the search ball.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kernel {
    Box,
    /// (1 − d²/r²), normalised for the ball's dimension.
    #[value(alias = "epan")]
    Epanechnikov,
}

/// Which photons count: by source and by bounce.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhotonFilter {
    /// Allowed source indices (None = all).
    pub sources: Option<Vec<bool>>,
    /// Inclusive bounce range.
    pub bounces: Option<(u8, u8)>,
    /// Caustic photons only (`Photon::caustic`).
    pub caustic: bool,
}

impl PhotonFilter {
    /// Whether the filter can accept direct (bounce 0) and indirect photons.
    pub fn bounce_parts(&self) -> (bool, bool) {
        match self.bounces {
            Some((lo, hi)) => (lo == 0, hi >= 1 && hi >= lo),
            None => (true, true),
        }
    }

    #[inline]
    pub fn accepts(&self, p: &Photon) -> bool {
        if self.caustic && !p.caustic() {
            return false;
        }
        if let Some(s) = &self.sources {
            if !s.get(p.source() as usize).copied().unwrap_or(false) {
                return false;
            }
        }
        match self.bounces {
            Some((lo, hi)) => (lo..=hi).contains(&p.bounce()),
            None => true,
        }
    }
}

#[derive(Clone, Debug)]
pub struct EstimatorSettings {
    /// Number of nearest photons (Radiance's bandwidth).
    pub n: usize,
    /// Bound on the search radius in scene units (`-am`); infinite = automatic.
    pub max_radius: f32,
    pub kernel: Kernel,
    /// Weight w of the path-length axis in the 4D metric of `density`:
    /// larger is sharper in time and wider in space.
    pub time_scale: f32,
    /// Speed of light in scene units per second.
    pub c: f64,
    pub meters_per_unit: f64,
    /// Binned estimates (cubes, probes) find `late_factor` × N photons for
    /// the light of two or more bounces, which varies slowly in space and
    /// spreads thin over the time bins (1: N for all indirect light).
    pub late_factor: u32,
}

/// Half-width of the time box of one-bounce photons in binned estimates, as
/// a share of that of photons with more bounces (see [`Estimator::binned`]).
pub const FIRST_BOUNCE_BLUR: f64 = 0.4;

/// The half-width (s) of photon `p`'s time box: `blur` × its time of
/// flight `flight` (s) × a factor of its bounces: [`FIRST_BOUNCE_BLUR`]
/// after one, b − 1 after b = 2 to 4, 3 after more (each bounce convolves
/// the response once more, so later light is smoother in time still: on the
/// Cornell cube this lowers the 5–15 ns error by a quarter). None for direct
/// and caustic photons (turned by specular lobes only), which keep their front.
#[inline]
pub(crate) fn box_half_width(p: &Photon, blur: f64, flight: f64) -> f64 {
    let g = match p.bounce() {
        _ if p.caustic() => return 0.0,
        0 => return 0.0,
        1 => FIRST_BOUNCE_BLUR,
        b => (b.min(4) - 1) as f64,
    };
    g * blur * flight
}

/// Cosine between stored photon normal and query normal below which a photon is ignored.
pub(crate) const NORMAL_COS: f32 = 0.5;

/// Slack of the surface test ([`OnSurface`]): the sine of the angle by
/// which the chord from the query to a photon may leave the plane that
/// bisects their normals.
pub const CHORD_SLACK: f32 = 0.02;

/// The photons a lookup at `x` (unit normal `n`, on the surface) counts:
/// their stored normal m within 60° of n, as Radiance's, and lying on a
/// surface through x, not on a parallel one a little in front or behind
/// (the ground 2 cm under a floor, beyond a wall of zero thickness).
///
/// Two points of one sphere, cylinder or plane satisfy
/// (p − x)·(n + m) = 0 exactly (|p − c|² = |x − c|² for a sphere of
/// centre c), whatever the curvature, while a parallel surface at offset
/// δ gives 2δ. A photon is kept when
/// ((p − x)·(n + m))² ≤ d² (4τ² + 2|n − m|²) + ε², d = |p − x|:
/// τ = [`CHORD_SLACK`] covers the rounding of the stored normal (≤ 0.007)
/// and surfaces that are not quite spheres, the |n − m| term creases and
/// facets (two facets meeting at angle θ reach 2 sin(θ/2) of d), and ε,
/// 10⁻⁵ of the largest coordinate of x, the rounding of hit points.
/// Photons of a parallel surface (m = n) at offset δ are rejected within
/// d < δ/τ, 1 m at δ = 2 cm. The test depends on the photon and the query only, so a
/// k-nearest search stays exact for it.
#[derive(Clone, Copy, Debug)]
pub struct OnSurface {
    x: Vec3,
    /// n × 127, the scale of the packed normals.
    n127: Vec3,
    eps2: f32,
}

impl OnSurface {
    pub fn new(x: Vec3, n: Vec3) -> Self {
        let eps = 1e-5 * x.abs().max_element().max(1.0) * 2.0 * 127.0;
        OnSurface { x, n127: n * 127.0, eps2: eps * eps }
    }

    #[inline(always)]
    pub fn holds(&self, p: &Photon) -> bool {
        let m = p.packed_normal();
        if m.dot(self.n127) <= NORMAL_COS * 127.0 * 127.0 {
            return false;
        }
        let v = p.pos() - self.x;
        let t = v.dot(self.n127 + m);
        const S: f32 = 4.0 * CHORD_SLACK * CHORD_SLACK * 127.0 * 127.0;
        let (t2, d2) = (t * t, v.length_squared());
        // Most photons lie on the query's plane: the crease term only for the rest.
        t2 <= d2 * S + self.eps2 || t2 <= d2 * (S + 2.0 * (self.n127 - m).length_squared()) + self.eps2
    }
}

pub struct Estimator<'a, S: AsRef<[Photon]>> {
    pub tree: &'a PhotonTree<S>,
    pub settings: EstimatorSettings,
    pub filter: PhotonFilter,
    /// The scene, where lookups look for walls across their disc ([`Walls`]).
    pub walls: Option<&'a dyn Intersector>,
    /// How its searches for all indirect light read the 3D index.
    pub indirect: IndirectSearch,
}

impl<'a, S: AsRef<[Photon]> + Sync> Estimator<'a, S> {
    pub fn new(tree: &'a PhotonTree<S>, settings: EstimatorSettings, filter: PhotonFilter) -> Self {
        // The 3D index's parts are read from the map file or built by the
        // first query that needs them: cubes search different parts.
        Estimator { tree, settings, filter, walls: None, indirect: IndirectSearch::Together }
    }

    /// The same estimator, with lookups clipped by the walls of `scene`.
    pub fn with_walls(self, scene: &'a dyn Intersector) -> Self {
        Estimator { walls: Some(scene), ..self }
    }

    /// The same estimator, searching all indirect light as `indirect` says.
    /// Cubes search it by bounce, as their binned estimates with a late part
    /// do, so that they (and the steady frame that sets a cube's exposure)
    /// build those parts only. The photons found are the same.
    pub fn searching(self, indirect: IndirectSearch) -> Self {
        Estimator { indirect, ..self }
    }

    /// The estimate at `x` with unit normal `n` (facing the side light is
    /// wanted from) at time `t` in seconds (ignored by `steady`), in the
    /// quantity's unit. `scratch` is reused between calls.
    pub fn irradiance(
        &self,
        quantity: Quantity,
        x: Vec3,
        n: Vec3,
        t: f64,
        scratch: &mut Neighbours,
    ) -> [f32; 3] {
        let st = &self.settings;
        let on = OnSurface::new(x, n);
        let accept = |p: &Photon| on.holds(p) && self.filter.accepts(p);
        let max_d2 = st.max_radius * st.max_radius;
        let s0 = (st.c * t) as f32;
        let area_scale = (1.0 / (st.meters_per_unit * st.meters_per_unit)) as f32;
        match quantity {
            Quantity::Steady => self.steady_part(x, n, self.filter.bounces.unwrap_or((0, u8::MAX)), scratch),
            Quantity::Seed => {
                // The prototype's estimate is a plain box sum over the 4D ball.
                self.tree
                    .knn(x, s0, Metric::ISOTROPIC, Budget { k: st.n, max_dist2: max_d2 }, accept, scratch);
                let Some((r2, share)) = self.radius2(scratch) else {
                    return [0.0; 3];
                };
                let photons = self.tree.photons();
                let mut sum = [0.0f32; 3];
                for (_, i) in scratch.iter() {
                    let f = photons[i as usize].flux();
                    for c in 0..3 {
                        sum[c] += f[c];
                    }
                }
                sum.map(|v| v * share / (PI * r2) * area_scale)
            }
            // Sharp in time: no photon is spread, nothing is cut before it arrives.
            q => self.windowed(q, t, &TimeQuery { x, n, delay: 0.0, earliest: f64::NEG_INFINITY, blur: 0.0, weight: [1.0; 3] }, scratch),
        }
    }

    /// The steady irradiance at `x` (normal `n`) from the photons of
    /// `bounces` (inclusive) that the filter accepts.
    pub fn steady_part(&self, x: Vec3, n: Vec3, bounces: (u8, u8), scratch: &mut Neighbours) -> [f32; 3] {
        let st = &self.settings;
        let Some((r2, norm)) = self.neighbourhood(x, n, bounces, scratch) else {
            return [0.0; 3];
        };
        let area_scale = (1.0 / (st.meters_per_unit * st.meters_per_unit)) as f32;
        self.surface_sum(scratch, r2, norm).map(|v| v * area_scale)
    }

    /// Finds the N nearest photons of `bounces` on the surface at `x`
    /// (unit normal `n`) that the filter accepts, in front of the walls
    /// across their disc when the estimator has the scene ([`Walls`]: the
    /// search is made again without the photons behind them, at most
    /// twice). Returns r² and the kernel's normalisation per unit area
    /// (scene units), or None without photons.
    pub(super) fn neighbourhood(&self, x: Vec3, n: Vec3, bounces: (u8, u8), scratch: &mut Neighbours) -> Option<(f32, f32)> {
        self.neighbourhood_k(x, n, bounces, self.settings.n, scratch)
    }

    fn neighbourhood_k(&self, x: Vec3, n: Vec3, bounces: (u8, u8), k: usize, scratch: &mut Neighbours) -> Option<(f32, f32)> {
        let st = &self.settings;
        let on = OnSurface::new(x, n);
        let budget = Budget { k, max_dist2: st.max_radius * st.max_radius };
        let base = |p: &Photon| (bounces.0..=bounces.1).contains(&p.bounce()) && on.holds(p) && self.filter.accepts(p);
        self.tree.knn_spatial(x, bounces, self.indirect, budget, base, scratch);
        let mut walls = Walls::NONE;
        if let Some(scene) = self.walls {
            let mut r = self.radius2(scratch)?.0.sqrt();
            for _ in 0..2 {
                let found = Walls::find(scene, x, n, r);
                if found.len() <= walls.len() {
                    break;
                }
                walls = found;
                self.tree.knn_spatial(x, bounces, self.indirect, budget, |p: &Photon| base(p) && walls.keeps(p.pos()), scratch);
                let grown = self.radius2(scratch)?.0.sqrt();
                if grown <= r {
                    break;
                }
                r = grown;
            }
        }
        let (r2, share) = self.radius2(scratch)?;
        Some((
            r2,
            match st.kernel {
                Kernel::Box => share / (PI * r2),
                Kernel::Epanechnikov => 2.0 / (PI * r2),
            },
        ))
    }

    /// The time density of irradiance (W/m²/s) averaged over each bin of
    /// `q.bins` at `q.x` (normal `q.n`), in one pass: the N nearest photons in 3D (all times) are found
    /// once and each adds its kernel-weighted flux at its arrival time
    /// (s_p + [`Photon::lead`])/c + `delay` (seconds): when its wavefront
    /// reaches x. Adds into `out` (one entry per bin) scaled by `weight`
    /// (e.g. ρ/π for radiance).
    ///
    /// `blur` > 0 spreads each indirect photon evenly over t ± w around its
    /// arrival, w = [`box_half_width`]: `blur` × its time of flight s_p/c ×
    /// a factor that grows with its bounces (direct and caustic photons are
    /// never spread). Each bounce convolves the response once
    /// more, so later, more-bounced light varies slowly in time and the box
    /// averages mostly noise, while the sharp fronts of direct and
    /// first-bounce light stay sharp. A box is cut at `earliest` (seconds,
    /// on the same clock), the time before which no light can reach x, and
    /// one wholly before it goes to that time: spreading never moves light
    /// before it can arrive. Each photon's energy is kept (within the
    /// window) and its box depends only on the photon and x, so parts by
    /// source and bounce still add up.
    pub fn binned(&self, q: &BinnedQuery, scratch: &mut Neighbours, out: &mut [[f32; 3]]) {
        self.binned_parts(q, Parts::All, scratch, out);
    }

    /// Whether [`Estimator::binned`] has a late part of its own (light of two
    /// or more bounces with `late_factor` × N photons), which a cube may
    /// share between neighbouring pixels ([`Parts::Late`]).
    pub fn has_late_part(&self) -> bool {
        self.settings.late_factor > 1 && self.filter.bounce_parts().1
    }

    /// The `parts` of [`Estimator::binned`]; returns the late part's kernel
    /// radius² (scene units²) when it was estimated.
    pub fn binned_parts(&self, q: &BinnedQuery, parts: Parts, scratch: &mut Neighbours, out: &mut [[f32; 3]]) -> Option<f32> {
        // Direct and indirect photons get a neighbourhood each: a dense direct
        // patch (a sun spot, the floor under a lamp) would otherwise shrink
        // the radius until its later, indirect light is a few photons.
        // A part the filter excludes (direct light by shadow rays) is not
        // searched: no photon of it would be accepted, so the search would
        // visit every one within the radius bound.
        // Light of two or more bounces is smooth in space but thin in each
        // time bin: with `late_factor` > 1 it takes that many times N photons
        // (see the field), one-bounce light keeps N and its detail.
        let (direct, indirect) = self.filter.bounce_parts();
        let n = self.settings.n;
        let late = self.has_late_part();
        if parts != Parts::Late {
            let indirect_hi = if late { 1 } else { u8::MAX };
            for (bounces, wanted) in [((0, 0), direct), ((1, indirect_hi), indirect)] {
                if wanted {
                    self.binned_part_k(q, bounces, n, scratch, out);
                }
            }
        }
        if !late || parts == Parts::Early {
            return None;
        }
        self.binned_part_k(q, (2, u8::MAX), n.saturating_mul(self.settings.late_factor as usize), scratch, out)
    }

    /// [`Estimator::binned`] for the photons of `bounces` only.
    pub fn binned_part(&self, q: &BinnedQuery, bounces: (u8, u8), scratch: &mut Neighbours, out: &mut [[f32; 3]]) {
        self.binned_part_k(q, bounces, self.settings.n, scratch, out);
    }

    /// Returns the kernel radius² (None without photons).
    fn binned_part_k(&self, q: &BinnedQuery, bounces: (u8, u8), k: usize, scratch: &mut Neighbours, out: &mut [[f32; 3]]) -> Option<f32> {
        let BinnedQuery { x, n, delay, earliest, bins, blur, weight } = *q;
        let st = &self.settings;
        let (r2, norm) = self.neighbourhood_k(x, n, bounces, k, scratch)?;
        let area_scale = (1.0 / (st.meters_per_unit * st.meters_per_unit)) as f32;
        let norm = norm * area_scale / bins.dt as f32;
        let inv_c = 1.0 / st.c;
        let photons = self.tree.photons();
        // Boxes add their whole bins as a difference (+ at the first, − past
        // the last) summed once at the end, so a wide box costs two adds.
        // Zeroed on the first box only: gathers without boxes skip the O(T) fill.
        let mut diff = std::mem::take(&mut scratch.spread);
        let mut spread_any = false;
        let end = bins.t0 + bins.count as f64 * bins.dt;
        // Multiplications: f64 divisions per photon stalled this loop.
        let inv_dt = 1.0 / bins.dt;
        for (d2, i) in scratch.iter() {
            let p = &photons[i as usize];
            let flight = p.s() as f64 * inv_c;
            // The photon's front where it meets x, not where it landed.
            let t = (p.s() + p.lead(x)) as f64 * inv_c + delay;
            let k = match st.kernel {
                Kernel::Box => norm,
                Kernel::Epanechnikov => norm * (1.0 - d2 / r2),
            };
            let f = p.flux();
            let v: [f32; 3] = std::array::from_fn(|c| weight[c] * k * f[c]);
            let w = box_half_width(p, blur, flight);
            if w < 0.5 * bins.dt {
                // Unspread, but not before light can arrive either: a photon
                // landed nearer the source than x may have a front (s_p +
                // lead) earlier than x's distance allows.
                if let Some(b) = bins.index(t.max(earliest)) {
                    for c in 0..3 {
                        out[b][c] += v[c];
                    }
                }
                continue;
            }
            let (a, b) = ((t - w).max(earliest), t + w);
            if b <= a {
                if let Some(j) = bins.index(a) {
                    for c in 0..3 {
                        out[j][c] += v[c];
                    }
                }
                continue;
            }
            let (lo, hi) = (a.max(bins.t0), b.min(end));
            if hi <= lo {
                continue;
            }
            // In bin units: the box covers [fa, fb), density `per` per bin.
            let (fa, fb) = ((lo - bins.t0) * inv_dt, (hi - bins.t0) * inv_dt);
            let per = (bins.dt / (b - a)) as f32;
            // Both in [0, count] (count ≤ 100000): through u32, a cheaper saturating cast.
            let (ia, ib) = ((fa as u32 as usize).min(bins.count - 1), (fb as u32 as usize).min(bins.count));
            let mut add = |j: usize, share: f32| {
                for c in 0..3 {
                    out[j][c] += v[c] * per * share;
                }
            };
            if ia == ib {
                add(ia, (fb - fa) as f32);
                continue;
            }
            add(ia, (ia + 1) as f32 - fa as f32);
            if ib < bins.count {
                add(ib, (fb - ib as f64) as f32);
            }
            if ia + 1 < ib {
                if !spread_any {
                    diff.clear();
                    diff.resize(bins.count + 1, [0.0; 3]);
                }
                for c in 0..3 {
                    diff[ia + 1][c] += v[c] * per;
                    diff[ib][c] -= v[c] * per;
                }
                spread_any = true;
            }
        }
        if spread_any {
            let mut run = [0.0f32; 3];
            for (o, d) in out.iter_mut().zip(&diff) {
                for c in 0..3 {
                    run[c] += d[c];
                    o[c] += run[c];
                }
            }
        }
        scratch.spread = diff;
        Some(r2)
    }

    /// The kernel radius² and the share of the box sum to keep. With N
    /// neighbours found, r is the N-th distance and N−1 of N count; when the
    /// radius bound stopped the search first, r is the bound and it is a
    /// fixed-radius estimate in which every photon counts.
    pub(super) fn radius2(&self, nb: &Neighbours) -> Option<(f32, f32)> {
        let bound2 = self.settings.max_radius * self.settings.max_radius;
        if nb.len() >= nb.k().max(1) {
            let r2 = nb.max_dist2();
            (nb.len() >= 2 && r2 > 0.0).then(|| (r2, (nb.len() - 1) as f32 / nb.len() as f32))
        } else {
            (bound2.is_finite() && bound2 > 0.0 && !nb.is_empty()).then_some((bound2, 1.0))
        }
    }

    /// Σ Φ over the neighbours with the 2D kernel of radius² `r2`, times `norm`.
    fn surface_sum(&self, nb: &Neighbours, r2: f32, norm: f32) -> [f32; 3] {
        let photons = self.tree.photons();
        let mut sum = [0.0f32; 3];
        for (d2, i) in nb.iter() {
            let k = match self.settings.kernel {
                Kernel::Box => 1.0,
                Kernel::Epanechnikov => 1.0 - d2 / r2,
            };
            let f = photons[i as usize].flux();
            for c in 0..3 {
                sum[c] += k * f[c];
            }
        }
        sum.map(|v| v * norm)
    }

}

/// Which parts of a binned estimate to make: all, all but the late part
/// (two or more bounces, when it has its own neighbourhood), or that alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parts {
    All,
    Early,
    Late,
}

/// A binned gather ([`Estimator::binned`]): where, on which time axis, and
/// how the photons' arrivals are spread.
#[derive(Clone, Copy, Debug)]
pub struct BinnedQuery<'a> {
    pub x: Vec3,
    pub n: Vec3,
    /// Added to each photon's time of flight (the eye path's, on the camera clock), s.
    pub delay: f64,
    /// No light reaches x before this time (same clock), s.
    pub earliest: f64,
    pub bins: &'a TimeBins,
    /// Relative half-width of an indirect photon's time box (0 = plain bins).
    pub blur: f64,
    /// Scale of every contribution (e.g. ρ/π for radiance).
    pub weight: [f32; 3],
}

/// The 5th-to-95th percentile spread of the sampled path lengths `s`.
pub fn s_spread_of(mut s: Vec<f32>) -> f32 {
    s.sort_by(f32::total_cmp);
    let q = |f: f32| if s.is_empty() { 0.0 } else { s[((s.len() - 1) as f32 * f) as usize] };
    q(0.95) - q(0.05)
}

/// What the automatic choices need to know about a map.
#[derive(Clone, Copy, Debug)]
pub struct MapStats {
    pub photons: usize,
    /// Surface area of the bounding box, scene units² (a stand-in for the
    /// area photons land on).
    pub area: f32,
    /// Spread of path lengths (5th to 95th percentile), scene units.
    pub s_spread: f32,
    pub diagonal: f32,
}

impl MapStats {
    pub fn new(photons: &[Photon], bbox_min: Vec3, bbox_max: Vec3) -> MapStats {
        let s: Vec<f32> = photons
            .iter()
            .step_by((photons.len() / 20_000).max(1))
            .map(|p| p.s())
            .collect();
        MapStats::with_spread(photons.len(), bbox_min, bbox_max, s_spread_of(s))
    }

    /// The statistics of a map of `photons` whose spread of s is known (a
    /// map read in place keeps it in its header).
    pub fn with_spread(photons: usize, bbox_min: Vec3, bbox_max: Vec3, s_spread: f32) -> MapStats {
        let d = (bbox_max - bbox_min).max(Vec3::ZERO);
        MapStats {
            photons,
            area: 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x),
            s_spread,
            diagonal: d.length(),
        }
    }

    /// Default time-axis weight w for `density`: equal relative resolution
    /// in space and in path length, w = (spread of s) / (scene diagonal).
    /// Never below 1, so the temporal kernel is never wider than the spatial
    /// one in c-scaled units.
    pub fn auto_time_scale(&self) -> f32 {
        if self.diagonal > 0.0 {
            (self.s_spread / self.diagonal).max(1.0)
        } else {
            1.0
        }
    }

    /// Default bound on the search radius (`-am 0`): twice the radius
    /// that would hold N photons if the map's photons were spread evenly over
    /// the bounding box's surface (and, for the seed's 4D search, evenly
    /// over the path-length spread). Regions with fewer photons get a
    /// fixed-radius estimate instead of a search across the scene.
    pub fn auto_max_radius(&self, quantity: Quantity, n: usize) -> f32 {
        let per_area = self.photons.max(1) as f32 / self.area.max(f32::MIN_POSITIVE);
        let spread = self
            .s_spread
            .max(self.diagonal * 1e-3)
            .max(f32::MIN_POSITIVE);
        let r = match quantity {
            // All but the seed's search in 3D at all times.
            Quantity::Steady | Quantity::Step | Quantity::Pulse { .. } | Quantity::Density => (n as f32 / (PI * per_area)).sqrt(),
            Quantity::Seed => (3.0 * n as f32 * spread / (4.0 * PI * per_area)).cbrt(),
        };
        2.0 * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::sampling::Rng;

    /// Photons spread uniformly over the unit square z = 0 with s uniform in
    /// [0, S): a known steady irradiance and a known time density.
    fn uniform_sheet(n: usize, s_max: f32, flux: f32) -> PhotonTree {
        let mut rng = Rng::new(1, 1);
        let photons = (0..n)
            .map(|_| {
                let p = Vec3::new(rng.next_f32(), rng.next_f32(), 0.0);
                Photon::new(p, rng.next_f32() * s_max, [flux; 3], Vec3::Z, 0, 0)
            })
            .collect();
        PhotonTree::build(photons)
    }

    fn settings(n: usize, kernel: Kernel) -> EstimatorSettings {
        EstimatorSettings {
            n,
            max_radius: f32::INFINITY,
            kernel,
            time_scale: 1.0,
            c: 1.0,
            meters_per_unit: 1.0,
            late_factor: 1,
        }
    }

    #[test]
    fn a_wavefront_arrives_at_the_query_point_not_at_its_photons() {
        // A point source 1 above the plane z = 0: direct photons uniform in
        // the disc of radius 0.2 around x = (1, 0, 0), each at its own
        // distance s = |p − q|. At x the light arrives at |x − q| = √2
        // (c = 1). Without directions, the photons' own times spread over
        // ±0.2·sin 45° ≈ ±0.14; with them, each is moved to its front at x
        // (first order: the second-order rest is r²/(2d) ≤ 0.014), in the
        // cube's bins and in a frame's single-time estimate alike.
        let q = Vec3::new(0.0, 0.0, 1.0);
        let x = Vec3::new(1.0, 0.0, 0.0);
        let mut rng = Rng::new(3, 3);
        let mut bare = Vec::new();
        while bare.len() < 2000 {
            let p = x + Vec3::new(rng.next_f32() * 0.4 - 0.2, rng.next_f32() * 0.4 - 0.2, 0.0);
            if p.distance(x) <= 0.2 {
                bare.push(Photon::new(p, p.distance(q), [1e-4; 3], Vec3::Z, 0, 0));
            }
        }
        let aimed: Vec<Photon> = bare.iter().map(|p| p.with_direction((p.pos() - q).normalize())).collect();
        let bins = TimeBins::new(2f64.sqrt() - 0.2, 2f64.sqrt() + 0.2, 20).unwrap(); // 0.02 wide
        let at = bins.index(2f64.sqrt()).unwrap();
        let mut nb = Neighbours::with_capacity(2000);
        let share = |photons: Vec<Photon>, nb: &mut Neighbours| {
            let tree = PhotonTree::build(photons);
            let est = Estimator::new(&tree, settings(2000, Kernel::Box), PhotonFilter::default());
            let mut out = vec![[0.0f32; 3]; 20];
            est.binned(&BinnedQuery { x, n: Vec3::Z, delay: 0.0, earliest: f64::NEG_INFINITY, bins: &bins, blur: 0.0, weight: [1.0; 3] }, nb, &mut out);
            let total: f32 = out.iter().map(|v| v[0]).sum();
            (out[at.saturating_sub(1)..=at + 1].iter().map(|v| v[0]).sum::<f32>() / total, total)
        };
        // A frame at one time: the step (light arrived so far) just before
        // and just after √2, as a share of all of it.
        let step = |photons: &[Photon], nb: &mut Neighbours| {
            let tree = PhotonTree::build(photons.to_vec());
            let est = Estimator::new(&tree, settings(2000, Kernel::Box), PhotonFilter::default());
            let q = TimeQuery { x, n: Vec3::Z, delay: 0.0, earliest: f64::NEG_INFINITY, blur: 0.0, weight: [1.0; 3] };
            let at = |t: f64, nb: &mut Neighbours| est.windowed(Quantity::Step, t, &q, nb)[0];
            let all = at(10.0, nb);
            (at(2f64.sqrt() - 0.03, nb) / all, at(2f64.sqrt() + 0.03, nb) / all)
        };
        let (before, after) = step(&aimed, &mut nb);
        assert!(before < 0.05 && after > 0.95, "with directions: {before} before, {after} after");
        let (before, after) = step(&bare, &mut nb);
        assert!(before > 0.2 && after < 0.8, "without directions: {before} before, {after} after");
        let (sharp, e1) = share(aimed, &mut nb);
        let (smeared, e0) = share(bare, &mut nb);
        // Within the three bins around √2 (±0.03): all but the second-order rest.
        assert!(sharp > 0.9, "with directions {sharp}");
        assert!(smeared < 0.5, "without directions {smeared}");
        // Moving photons in time keeps their energy.
        assert!((e1 - e0).abs() < 1e-4 * e0);
    }

    #[test]
    fn late_light_takes_more_photons_and_keeps_its_energy() {
        // 200k photons of 1e-5 W on 1 m² (E = 2 W/m²), bounces 1 to 4 in
        // turn. Binned with N = 100 and 4 × N for two or more bounces: the
        // bins sum to E at the centre either way, and the late part's
        // noise over 64 points falls by about the square root of 4.
        let mut rng = Rng::new(5, 5);
        let photons: Vec<Photon> = (0..200_000)
            .map(|i| Photon::new(Vec3::new(rng.next_f32(), rng.next_f32(), 0.0), rng.next_f32(), [1e-5; 3], Vec3::Z, 0, 1 + (i % 4) as u8))
            .collect();
        let tree = PhotonTree::build(photons);
        let bins = TimeBins::new(0.0, 1.0, 10).unwrap();
        let mut nb = Neighbours::with_capacity(400);
        let mut run = |late: u32, bounces: Option<(u8, u8)>| {
            let est = Estimator::new(&tree, EstimatorSettings { late_factor: late, ..settings(100, Kernel::Box) }, PhotonFilter { bounces, ..PhotonFilter::default() });
            (0..64)
                .map(|k| {
                    let x = Vec3::new(0.3 + 0.05 * (k % 8) as f32, 0.3 + 0.05 * (k / 8) as f32, 0.0);
                    let mut out = vec![[0.0f32; 3]; 10];
                    est.binned(&BinnedQuery { x, n: Vec3::Z, delay: 0.0, earliest: f64::NEG_INFINITY, bins: &bins, blur: 0.0, weight: [1.0; 3] }, &mut nb, &mut out);
                    out.iter().map(|v| v[0] as f64 * bins.dt).sum::<f64>()
                })
                .collect::<Vec<f64>>()
        };
        let stats = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (m, (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt() / m)
        };
        // Tolerances: 3.5 σ of the mean of 64 independent estimates (σ ≈ 1/√N each).
        for (late, tol) in [(1, 0.045), (4, 0.025)] {
            let (mean, _) = stats(&run(late, None));
            assert!((mean / 2.0 - 1.0).abs() < tol, "late factor {late}: E = {mean} W/m² vs 2");
        }
        // The late photons alone (bounces 2..): E = 1.5 W/m², noise ~1/√N.
        let (m1, n1) = stats(&run(1, Some((2, u8::MAX))));
        let (m4, n4) = stats(&run(4, Some((2, u8::MAX))));
        assert!((m1 / 1.5 - 1.0).abs() < 0.045 && (m4 / 1.5 - 1.0).abs() < 0.025, "{m1} {m4} vs 1.5");
        assert!(n4 < 0.7 * n1, "noise {n4} with 4 N against {n1} with N");
    }

    #[test]
    fn steady_density_and_step_on_a_uniform_sheet() {
        // 200k photons of 1e-5 W on 1 m²: E = 2 W/m²; s uniform on [0, 1): h = 2 W/m² per unit s.
        let tree = uniform_sheet(200_000, 1.0, 1e-5);
        let mut nb = Neighbours::with_capacity(400);
        let x = Vec3::new(0.5, 0.5, 0.0);
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            let est = Estimator::new(&tree, settings(400, kernel), PhotonFilter::default());
            let e = est.irradiance(Quantity::Steady, x, Vec3::Z, 0.0, &mut nb)[0];
            // Relative noise of a 400-neighbour estimate is about 1/√400 = 5 %.
            assert!((e - 2.0).abs() < 0.2, "{kernel:?} steady {e}");
            // Single-time estimates weigh the same 400 photons in time. Mean
            // over 16 points 0.05 apart (disjoint discs, r ≈ 0.025): density
            // counts about N/4 = 100 photons (10 % each, 2.5 % over 16),
            // step at 0.25 about 100, the 0.2 pulses about 80 (11-13 %, ~3 %
            // over 16). Tolerances are 3 of those standard errors.
            let mean = |q: Quantity, t: f64, nb: &mut Neighbours| {
                (0..16).map(|i| est.irradiance(q, Vec3::new(0.1 + 0.05 * i as f32, 0.5, 0.0), Vec3::Z, t, nb)[0]).sum::<f32>() / 16.0
            };
            let h = mean(Quantity::Density, 0.5, &mut nb);
            assert!((h - 2.0).abs() < 0.15, "{kernel:?} density {h}");
            let step = mean(Quantity::Step, 0.25, &mut nb);
            assert!((step - 0.5).abs() < 0.04, "{kernel:?} step {step}");
            // A box pulse emitted over [0, 0.2] delivers at 0.5 what arrived over [0.3, 0.5].
            let pulse = mean(Quantity::Pulse { width: 0.2, shape: PulseShape::Box }, 0.5, &mut nb);
            assert!((pulse - 0.4).abs() < 0.04, "{kernel:?} pulse {pulse}");
            let g = mean(Quantity::Pulse { width: 0.2, shape: PulseShape::Gaussian }, 0.5, &mut nb);
            assert!((g - 0.4).abs() < 0.04, "{kernel:?} gaussian pulse {g}");
            // After everything has arrived, step is the steady sum of the same photons.
            let late = est.irradiance(Quantity::Step, x, Vec3::Z, 2.0, &mut nb)[0];
            assert!((late - e).abs() <= 1e-5 * e, "{kernel:?} step {late} vs steady {e}");
        }
    }

    #[test]
    fn seed_estimate_is_density_times_implicit_pulse() {
        // The seed's ΣΦ/(πr²) over the 4D ball ≈ h · (4/3) r / c.
        let tree = uniform_sheet(200_000, 1.0, 1e-5);
        let mut nb = Neighbours::with_capacity(200);
        let est = Estimator::new(&tree, settings(200, Kernel::Box), PhotonFilter::default());
        let x = Vec3::new(0.5, 0.5, 0.0);
        let seed = est.irradiance(Quantity::Seed, x, Vec3::Z, 0.5, &mut nb)[0];
        let r = nb.max_dist2().sqrt();
        let implied = 2.0 * 4.0 / 3.0 * r;
        assert!(
            (seed - implied).abs() < 0.15 * implied,
            "seed {seed} vs h·4r/3c {implied}"
        );
    }

    #[test]
    fn normal_test_and_filters_exclude_photons() {
        let tree = uniform_sheet(20_000, 1.0, 1e-4);
        let mut nb = Neighbours::with_capacity(50);
        let est = Estimator::new(&tree, settings(50, Kernel::Box), PhotonFilter::default());
        let x = Vec3::new(0.5, 0.5, 0.0);
        assert_eq!(
            est.irradiance(Quantity::Steady, x, -Vec3::Z, 0.0, &mut nb),
            [0.0; 3]
        );
        let only_other_source = PhotonFilter {
            sources: Some(vec![false, true]),
            bounces: None,
            caustic: false,
        };
        let est = Estimator::new(&tree, settings(50, Kernel::Box), only_other_source);
        assert_eq!(
            est.irradiance(Quantity::Steady, x, Vec3::Z, 0.0, &mut nb),
            [0.0; 3]
        );
    }

    /// Photons of `flux` W uniform over a square of half-width `half` at
    /// z = `z` centred on (`cx`, 0), normal +z.
    fn square(n: usize, cx: f32, half: f32, z: f32, flux: f32, seed: u64) -> Vec<Photon> {
        let mut rng = Rng::new(seed, 1);
        (0..n)
            .map(|_| {
                let p = Vec3::new(cx + half * (2.0 * rng.next_f32() - 1.0), half * (2.0 * rng.next_f32() - 1.0), z);
                Photon::new(p, 1.0, [flux; 3], Vec3::Z, 0, 1)
            })
            .collect()
    }

    #[test]
    fn a_parallel_surface_behind_a_thin_wall_does_not_leak_in() {
        // A dark room's floor (z = 0.02, x < 0, no photons) over bright
        // ground (z = 0, x > 0: 40k photons of 1e-4 W on 4 m², E = 1 W/m²)
        // beyond a wall of zero thickness at x = 0. Next to the wall inside,
        // the irradiance is 0; Radiance's normal test alone takes the
        // ground's photons (the ground faces the same way).
        let ground = square(40_000, 1.0, 1.0, 0.0, 1e-4, 3);
        let tree = PhotonTree::build(ground);
        let mut st = settings(50, Kernel::Box);
        st.max_radius = 0.3; // below δ/τ = 0.4: every ground photon in reach is rejected
        let est = Estimator::new(&tree, st, PhotonFilter::default());
        let mut nb = Neighbours::with_capacity(50);
        for x in [-0.01f32, -0.05, -0.2] {
            let q = Vec3::new(x, 0.0, 0.02);
            let faced = tree.photons().iter().filter(|p| p.faces(Vec3::Z, 0.5) && p.pos().distance(q) <= 0.3).count();
            assert!(faced >= 50, "x {x}: {faced} photons pass the normal test alone");
            for quantity in [Quantity::Steady, Quantity::Step, Quantity::Density] {
                assert_eq!(est.irradiance(quantity, q, Vec3::Z, 2.0, &mut nb), [0.0; 3], "x {x} {quantity:?}");
            }
            let bins = TimeBins::new(0.0, 2.0, 4).unwrap();
            let mut out = vec![[0.0f32; 3]; 4];
            est.binned(&BinnedQuery { x: q, n: Vec3::Z, delay: 0.0, earliest: 0.0, bins: &bins, blur: 0.0, weight: [1.0; 3] }, &mut nb, &mut out);
            assert!(out.iter().all(|v| *v == [0.0; 3]), "x {x} binned");
        }
        // On the ground itself, beside the wall: E = 1 W/m². 8 points 0.1 m
        // apart (r ≈ 0.04): 50 photons each, 14 %/√8; 3σ.
        let e = (0..8).map(|i| est.irradiance(Quantity::Steady, Vec3::new(0.05, -0.35 + 0.1 * i as f32, 0.0), Vec3::Z, 0.0, &mut nb)[0]).sum::<f32>() / 8.0;
        assert!((e - 1.0).abs() < 3.0 * 0.14 / 8f32.sqrt(), "ground {e}");
    }

    #[test]
    fn curved_and_creased_surfaces_keep_their_photons() {
        // A sphere of radius 0.1 with 100k photons of 1e-5 W: E = 1/(4π·0.01)
        // = 7.96 W/m². A ball of chord radius r cuts a cap of area exactly πr²
        // from a sphere (Archimedes), so the box estimate is unbiased however
        // far the cap bends away from the tangent plane: with N = 4000,
        // r ≈ 0.04, the cap's rim lies r²/2R = 8 mm off it, four times what
        // a test of the distance to that plane with the same slack would
        // allow (τ·r = 2 mm). 8 points, caps nearly disjoint: 1.6 %/√8
        // noise; 3σ, plus the RGBE rounding.
        let r_sphere = 0.1f32;
        let mut rng = Rng::new(9, 2);
        let photons: Vec<Photon> = (0..100_000)
            .map(|_| {
                let z = 2.0 * rng.next_f32() - 1.0;
                let phi = 2.0 * PI * rng.next_f32();
                let d = Vec3::new((1.0 - z * z).sqrt() * phi.cos(), (1.0 - z * z).sqrt() * phi.sin(), z);
                Photon::new(d * r_sphere, 1.0, [1e-5; 3], d, 0, 1)
            })
            .collect();
        let tree = PhotonTree::build(photons);
        let est = Estimator::new(&tree, settings(4000, Kernel::Box), PhotonFilter::default());
        let mut nb = Neighbours::with_capacity(4000);
        let want = 1e-5 * 100_000.0 / (4.0 * PI * r_sphere * r_sphere);
        let dirs: Vec<Vec3> = (0..8)
            .map(|i| {
                let z = -0.875 + 0.25 * i as f32;
                let phi = 2.4 * i as f32;
                Vec3::new((1.0 - z * z).sqrt() * phi.cos(), (1.0 - z * z).sqrt() * phi.sin(), z)
            })
            .collect();
        let mut mean = 0.0;
        for d in &dirs {
            mean += est.irradiance(Quantity::Steady, *d * r_sphere, *d, 0.0, &mut nb)[0] / 8.0;
            let r = nb.max_dist2().sqrt();
            assert!(r * r / (2.0 * r_sphere) > 3.0 * CHORD_SLACK * r, "cap too flat to test: r {r}");
        }
        assert!((mean - want).abs() < 3.0 * 0.016 / 8f32.sqrt() * want + want / 256.0, "sphere {mean} vs {want}");

        // Two half-planes 0.2 × 0.4 m meeting at 20° along the y axis, 1e-5 W
        // photons at 1e5 per m² (E = 1 W/m²). On the crease, each gives a half
        // disc. A photon of the tilted one at distance a from the crease is
        // a·sin 20° off the chord test's plane, which τ alone would reject
        // beyond a/|Δy| = 0.3: the |n − m| term keeps it.
        let tilt = 20f32.to_radians();
        let (n2, u2) = (Vec3::new(-tilt.sin(), 0.0, tilt.cos()), Vec3::new(tilt.cos(), 0.0, tilt.sin()));
        let mut rng = Rng::new(4, 4);
        let photons: Vec<Photon> = (0..16_000)
            .map(|i| {
                let (a, y) = (0.2 * rng.next_f32(), 0.2 * (2.0 * rng.next_f32() - 1.0));
                if i % 2 == 0 {
                    Photon::new(Vec3::new(-a, y, 0.0), 1.0, [1e-5; 3], Vec3::Z, 0, 1)
                } else {
                    Photon::new(u2 * a + Vec3::new(0.0, y, 0.0), 1.0, [1e-5; 3], n2, 0, 1)
                }
            })
            .collect();
        let tree = PhotonTree::build(photons);
        let est = Estimator::new(&tree, settings(400, Kernel::Box), PhotonFilter::default());
        // 4 points on the crease 0.08 apart (r ≈ 0.036, disjoint): 5 %/√4; 3σ.
        let e = (0..4).map(|i| est.irradiance(Quantity::Steady, Vec3::new(0.0, -0.12 + 0.08 * i as f32, 0.0), Vec3::Z, 0.0, &mut nb)[0]).sum::<f32>() / 4.0;
        assert!((e - 1.0).abs() < 3.0 * 0.05 / 2.0 + 1.0 / 256.0, "crease {e}");
    }

    #[test]
    fn auto_time_scale_follows_spread_over_diagonal() {
        let photons: Vec<Photon> = (0..1000)
            .map(|i| Photon::new(Vec3::ZERO, i as f32 * 10.0, [1.0; 3], Vec3::Z, 0, 0))
            .collect();
        // s spread 5th..95th percentile ≈ 9000, diagonal 1000 → w ≈ 9.
        let w = MapStats::new(&photons, Vec3::ZERO, Vec3::new(1000.0, 0.0, 0.0)).auto_time_scale();
        assert!((w - 9.0).abs() < 0.2, "{w}");
        assert_eq!(
            MapStats::new(&photons[..1], Vec3::ZERO, Vec3::splat(1e6)).auto_time_scale(),
            1.0
        );
    }

    #[test]
    fn binned_density_integrates_to_steady() {
        // Same sheet: h = 2 W/m² per unit s on [0, 1) with c = 1, so each of
        // 10 bins of 0.1 s holds 2 W/m²/s and the bins sum to E = 2 W/m².
        let tree = uniform_sheet(200_000, 1.0, 1e-5);
        let mut nb = Neighbours::with_capacity(4000);
        let est = Estimator::new(&tree, settings(4000, Kernel::Box), PhotonFilter::default());
        let bins = TimeBins::new(0.0, 1.0, 10).unwrap();
        let mut out = vec![[0.0f32; 3]; 10];
        let at = |delay| BinnedQuery { x: Vec3::new(0.5, 0.5, 0.0), n: Vec3::Z, delay, earliest: f64::NEG_INFINITY, bins: &bins, blur: 0.0, weight: [1.0; 3] };
        est.binned(&at(0.0), &mut nb, &mut out);
        for (i, v) in out.iter().enumerate() {
            // 400 photons per bin: 5 % noise.
            assert!((v[0] - 2.0).abs() < 0.3, "bin {i}: {}", v[0]);
        }
        let total: f32 = out.iter().map(|v| v[0] * bins.dt as f32).sum();
        assert!((total - 2.0).abs() < 0.1, "{total}");
        // A delay shifts photons later: with 0.5 s delay the first 5 bins are empty.
        let mut late = vec![[0.0f32; 3]; 10];
        est.binned(&at(0.5), &mut nb, &mut late);
        assert!(late[..5].iter().all(|v| v[0] == 0.0));
        assert!(TimeBins::new(1.0, 0.0, 3).is_err() && TimeBins::new(0.0, 1.0, 0).is_err());
        // The time box: direct photons stay in their bin; a photon of two
        // bounces arriving at 5 s with blur 0.1 spreads evenly over 4.5–5.5 s,
        // a one-bounce photon over 0.4 of that, one of 3 over twice and of 7
        // over 3 times; energy is kept.
        let bins = TimeBins::new(0.0, 10.0, 100).unwrap();
        for (bounce, half) in [(0u8, 0.0f64), (1, 0.2), (2, 0.5), (3, 1.0), (7, 1.5)] {
            let tree = PhotonTree::build(
                [0.49, 0.5, 0.51]
                    .iter()
                    .map(|&x| Photon::new(Vec3::new(x, 0.5, 0.0), 5.0, [1.0; 3], Vec3::Z, 0, bounce))
                    .collect(),
            );
            let est = Estimator::new(&tree, settings(3, Kernel::Box), PhotonFilter::default());
            let mut sharp = vec![[0.0f32; 3]; 100];
            let mut soft = vec![[0.0f32; 3]; 100];
            for (blur, out) in [(0.0, &mut sharp), (0.1, &mut soft)] {
                est.binned(&BinnedQuery { x: Vec3::new(0.5, 0.5, 0.0), n: Vec3::Z, delay: 0.0, earliest: f64::NEG_INFINITY, bins: &bins, blur, weight: [1.0; 3] }, &mut nb, out);
            }
            let sum = |v: &[[f32; 3]]| v.iter().map(|x| x[0]).sum::<f32>();
            assert!((sum(&soft) - sum(&sharp)).abs() < 1e-4 * sum(&sharp), "bounce {bounce}");
            let lit: Vec<usize> = (0..100).filter(|&i| soft[i][0] > 0.0).collect();
            let lo = bins.index(5.0 - half + 1e-9).unwrap();
            let hi = if half > 0.0 { bins.index(5.0 + half - 1e-9).unwrap() } else { lo };
            assert_eq!(lit, (lo..=hi).collect::<Vec<_>>(), "bounce {bounce}");
            // Whole bins inside the box hold the same density.
            let inner: Vec<f32> = soft[lo + 1..hi.max(lo + 1)].iter().map(|v| v[0]).collect();
            assert!(inner.iter().all(|&v| (v - inner[0]).abs() < 1e-4 * inner[0]), "bounce {bounce}: {inner:?}");
            // Light that cannot reach x before 4.9 s: the box starts there, same energy.
            let mut cut = vec![[0.0f32; 3]; 100];
            est.binned(&BinnedQuery { x: Vec3::new(0.5, 0.5, 0.0), n: Vec3::Z, delay: 0.0, earliest: 4.9, bins: &bins, blur: 0.1, weight: [1.0; 3] }, &mut nb, &mut cut);
            assert!((sum(&cut) - sum(&sharp)).abs() < 1e-4 * sum(&sharp), "bounce {bounce}");
            assert!(cut[..49].iter().all(|v| v[0] == 0.0), "bounce {bounce}");
        }
        assert_eq!(bins.index(0.05), Some(0));
        assert_eq!(bins.index(10.0), None);
    }

    #[test]
    fn radius_bound_gives_fixed_radius_estimate() {
        // 20k photons of 1e-4 W on 1 m²: E = 2 W/m². Bound r = 0.05 holds ≈ 157 photons < N.
        let tree = uniform_sheet(20_000, 1.0, 1e-4);
        let mut nb = Neighbours::with_capacity(1000);
        let mut st = settings(1000, Kernel::Box);
        st.max_radius = 0.05;
        let est = Estimator::new(&tree, st, PhotonFilter::default());
        let e = est.irradiance(
            Quantity::Steady,
            Vec3::new(0.5, 0.5, 0.0),
            Vec3::Z,
            0.0,
            &mut nb,
        )[0];
        assert!(nb.len() < 1000);
        // About 157 photons: relative noise 8 %.
        assert!((e - 2.0).abs() < 0.4, "{e}");
    }

    #[test]
    fn parts_by_source_and_bounce_add_up_to_the_whole() {
        // Two sources, bounces 0..3; a radius bound smaller than the N-th
        // neighbour makes every part a fixed-radius estimate over the same disk.
        let mut rng = Rng::new(5, 5);
        let photons: Vec<Photon> = (0..50_000)
            .map(|i| {
                let p = Vec3::new(rng.next_f32(), rng.next_f32(), 0.0);
                Photon::new(
                    p,
                    rng.next_f32(),
                    [1e-5, 2e-5, 3e-5],
                    Vec3::Z,
                    (i % 2) as u16,
                    (i % 4) as u8,
                )
            })
            .collect();
        let tree = PhotonTree::build(photons);
        let mut nb = Neighbours::with_capacity(100_000);
        let mut st = settings(100_000, Kernel::Box);
        st.max_radius = 0.05;
        let x = Vec3::new(0.4, 0.6, 0.0);
        let est = |filter: PhotonFilter, q: Quantity, nb: &mut Neighbours| {
            Estimator::new(&tree, st.clone(), filter).irradiance(q, x, Vec3::Z, 0.5, nb)
        };
        for q in [
            Quantity::Steady,
            Quantity::Step,
            Quantity::Pulse {
                width: 0.2,
                shape: PulseShape::Box,
            },
        ] {
            let whole = est(PhotonFilter::default(), q, &mut nb);
            let mut by_source = [0.0f32; 3];
            for s in 0..2 {
                let mut mask = vec![false; 2];
                mask[s] = true;
                let part = est(
                    PhotonFilter {
                        sources: Some(mask),
                        bounces: None,
                        caustic: false,
                    },
                    q,
                    &mut nb,
                );
                (0..3).for_each(|c| by_source[c] += part[c]);
            }
            let mut by_bounce = [0.0f32; 3];
            for range in [(0, 0), (1, 2), (3, 255)] {
                let part = est(
                    PhotonFilter {
                        sources: None,
                        bounces: Some(range),
                        caustic: false,
                    },
                    q,
                    &mut nb,
                );
                (0..3).for_each(|c| by_bounce[c] += part[c]);
            }
            // Steady sums are exact. Single-time estimates give each part
            // boxes as wide as its own gaps in time (a quarter of the photons,
            // four times the gaps), so the fractions of the boxes straddling
            // the window's edges differ: by 2 % here, against 4-5 % noise.
            let tol = if q == Quantity::Steady { 1e-5 } else { 3e-2 };
            for c in 0..3 {
                assert!(whole[c] > 0.0);
                assert!(
                    (by_source[c] - whole[c]).abs() < tol * whole[c],
                    "{q:?} sources {by_source:?} vs {whole:?}"
                );
                assert!(
                    (by_bounce[c] - whole[c]).abs() < tol * whole[c],
                    "{q:?} bounces {by_bounce:?} vs {whole:?}"
                );
            }
        }
    }
}
