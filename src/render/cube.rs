//! The transient cube: every pixel over a time range, in one pass.
//!
//! Each pixel's eye path is traced once and each diffuse vertex gathers its
//! N nearest photons once (in 3D, all times); every photon then adds to the
//! bin of its arrival time, so T bins cost little more than one frame.
//! Bin i covers [t0 + i·Δt, t0 + (i+1)·Δt) and holds the time density of
//! radiance averaged over the bin, W/sr/m²/s. With the camera clock the
//! arrival time includes the eye path's own delay s_eye/c. Light of two or
//! more bounces, smooth in space and the costliest search (4 × N photons),
//! is estimated once per block of `late_block`² pixels and taken by the
//! pixels on the block's plane near its centre ([`BlockLate`]).
//!
//! With `RenderContext::direct` set (and the estimator's filter excluding
//! bounce 0) direct light comes from shadow rays instead, spread over its
//! arrival times (distance / c, see `DirectLight::add_binned`): no photon
//! noise, blur or edge bias in the strongest part of the response. It and
//! the sources seen directly are taken along [`DIRECT_SIDE`]² stratified eye
//! rays per pixel (`CubeSettings::direct_side`), each with its share of the sources' cells, so the
//! pixel's area is averaged (as a box filter, as path tracers do) at the
//! cost of one ray's shadow rays: edges and silhouettes, where the light
//! of a pixel's centre is not that of its area, are where it shows.
//!
//! `blur` spreads indirect photons over a box in time that widens with
//! their time of flight and bounce count (see `Estimator::binned`). The
//! layout is (H, W, T, 3), row 0 at the top, as
//! NumPy expects.

use super::camera::Camera;
use super::direct::{DirectBins, Part};
use super::gather::GatherBins;
use super::frame::{clamp_rows, Clock, EyePath, RenderContext, Site, ALL_ROWS};
use crate::base::sampling::Rng;
use crate::base::TimeBins;
use crate::map::estimate::{BinnedQuery, Parts};
use crate::map::kdtree::Neighbours;
use crate::base::photon::Photon;
use crate::scene::Rgb;
use glam::Vec3;
use rayon::prelude::*;

/// Eye rays per side of a pixel for direct light by default (the square
/// per pixel, `--direct-side`). 4, not 2: a pixel across an edge whose
/// sides are lit at different times (a box's top against the wall behind)
/// is then split in sixteenths, not quarters; the Cornell cube's error
/// against mitransient fell from 0.070 to 0.063 (4M photons, N = 1000, 256
/// shadow rays) for 9 % more CPU time.
pub const DIRECT_SIDE: u32 = 4;
/// The most eye rays per side of a pixel for direct light.
pub const MAX_DIRECT_SIDE: u32 = 8;

/// How a cube is rendered.
#[derive(Clone, Copy, Debug)]
pub struct CubeSettings {
    pub bins: TimeBins,
    pub clock: Clock,
    /// Relative half-width of indirect photons' time boxes (see `Estimator::binned`).
    pub blur: f64,
    /// Jittered eye rays per pixel for the photon gathers.
    pub spp: u32,
    pub seed: u64,
    /// Maximum number of specular bounces along an eye path.
    pub max_depth: u32,
    /// The image rows to render, `[first, end)`: a shard of the cube, bit
    /// for bit those rows of the whole (see [`super::frame::FrameSettings::rows`]).
    pub rows: (u32, u32),
    /// Pixels per side of the blocks that share the estimate of light of
    /// two or more bounces (`--late-block`; 1: each pixel its own).
    pub late_block: u32,
    /// Stratified eye rays per side of a pixel for direct light and the
    /// sources seen directly (1 to [`MAX_DIRECT_SIDE`]).
    pub direct_side: u32,
}

impl CubeSettings {
    /// `bins` with the defaults of frames: world clock, 1 ray per pixel, seed 0, 8 specular bounces, every row.
    pub fn new(bins: TimeBins, blur: f64) -> CubeSettings {
        CubeSettings { bins, clock: Clock::World, blur, spp: 1, seed: 0, max_depth: 8, rows: ALL_ROWS, late_block: 1, direct_side: DIRECT_SIDE }
    }
}

pub struct Cube {
    pub width: u32,
    pub height: u32,
    pub bins: TimeBins,
    /// (H, W, T, 3) radiance time densities, W/sr/m²/s.
    pub data: Vec<f32>,
    /// Pixels per side of the blocks that shared the late estimate (1: none).
    pub late_block: u32,
}

impl Cube {
    /// Bytes a cube of this size needs.
    pub fn bytes(width: u32, height: u32, bins: usize) -> u64 {
        width as u64 * height as u64 * bins as u64 * 12
    }

    fn offset(&self, x: u32, y: u32, bin: usize) -> usize {
        ((y as usize * self.width as usize + x as usize) * self.bins.count + bin) * 3
    }

    pub fn pixel(&self, x: u32, y: u32, bin: usize) -> Rgb {
        let o = self.offset(x, y, bin);
        [self.data[o], self.data[o + 1], self.data[o + 2]]
    }

    /// One bin as an image, row 0 at the top.
    pub fn frame(&self, bin: usize) -> Vec<Rgb> {
        (0..self.height).flat_map(|y| (0..self.width).map(move |x| (x, y))).map(|(x, y)| self.pixel(x, y, bin)).collect()
    }

    /// Sum over bins times Δt: the time integral per pixel, W/sr/m².
    pub fn integral(&self) -> Vec<Rgb> {
        let dt = self.bins.dt as f32;
        // Pixels are stored bin-major per pixel: one contiguous run each.
        self.data
            .par_chunks(self.bins.count * 3)
            .map(|px| {
                let mut s = [0.0f32; 3];
                for v in px.chunks_exact(3) {
                    for c in 0..3 {
                        s[c] += v[c] * dt;
                    }
                }
                s
            })
            .collect()
    }

    /// Streak image: the x–t slice of row `y` (rows are bins, earliest at the top).
    pub fn streak(&self, y: u32) -> Vec<Rgb> {
        (0..self.bins.count).flat_map(|b| (0..self.width).map(move |x| (x, b))).map(|(x, b)| self.pixel(x, y, b)).collect()
    }
}

/// The late part of a block of pixels' estimate (light of two or more
/// bounces, [`Parts::Late`]), made once at the block's centre: irradiance
/// time densities per bin, W/m²/s, at `p` (normal `n`) with kernel radius² `r2`.
/// Its bins are kept apart, in one buffer for a row of blocks.
#[derive(Clone, Copy)]
struct BlockLate {
    p: Vec3,
    n: Vec3,
    r2: f32,
    earliest: f64,
}

impl BlockLate {
    /// Whether a pixel's vertex at `p` (normal `n`) may take this estimate:
    /// on the same plane, within a small part of the kernel's radius.
    fn serves(&self, p: Vec3, n: Vec3) -> bool {
        let d = p - self.p;
        let d2 = d.length_squared();
        n.dot(self.n) > 0.99 && d2 <= SHARE_RADIUS * SHARE_RADIUS * self.r2 && d.dot(self.n).abs() <= 0.05 * d2.sqrt()
    }

    /// Adds this estimate times `weight` to `acc`, for a vertex that no light
    /// reaches before `earliest` (seconds): light the block's own cut let
    /// through earlier goes to that time, as the per-pixel estimate puts it.
    fn add_to(&self, late: &[Rgb], weight: Rgb, earliest: f64, bins: &TimeBins, acc: &mut [Rgb]) {
        let first = if earliest > self.earliest {
            match bins.index(earliest) {
                Some(b) => b,
                None if earliest >= bins.t0 => return,
                None => 0,
            }
        } else {
            0
        };
        for (a, v) in acc[first..].iter_mut().zip(&late[first..]) {
            for c in 0..3 {
                a[c] += weight[c] * v[c];
            }
        }
        for v in &late[..first] {
            for c in 0..3 {
                acc[first][c] += weight[c] * v[c];
            }
        }
    }
}

/// A pixel takes its block's late estimate when its vertex lies within this
/// fraction of the late kernel's radius from the block's (in the Cornell
/// cube at 256², 98 % of pixels with 2×2 blocks; the error against
/// mitransient unchanged, 0.0648, docs/estimators.md).
const SHARE_RADIUS: f32 = 0.5;

/// Random streams of the blocks' centre rays, apart from the pixels'.
const BLOCK_STREAMS: u64 = 1 << 62;

impl<S: AsRef<[Photon]> + Sync> RenderContext<'_, S> {
    /// Renders the cube of `settings` (its rows: the cube's height is theirs).
    pub fn render_cube(&self, camera: &Camera, width: u32, height: u32, settings: &CubeSettings, progress: Option<&indicatif::ProgressBar>) -> Cube {
        let CubeSettings { bins, clock, blur, spp, seed, max_depth, rows, late_block, .. } = *settings;
        let (y0, y1) = clamp_rows(rows, height);
        let t = bins.count;
        let mut data = vec![0.0f32; width as usize * (y1 - y0) as usize * t * 3];
        let spp = spp.max(1);
        // Blocks share the late estimate only where every pixel's would be
        // made alike: one ray per pixel, no delay, photons looked up directly.
        let share = late_block > 1 && spp == 1 && clock == Clock::World && self.gather.is_none() && self.estimator.has_late_part();
        let side = if share { late_block } else { 1 };
        // Units of whole blocks' rows (cut at the shard's edges, which keeps
        // each pixel's value: a block's estimate depends only on its index).
        let row_len = width as usize * t * 3;
        let mut units = Vec::new();
        let (mut rest, mut y) = (&mut data[..], y0);
        while y < y1 {
            let end = ((y / side + 1) * side).min(y1);
            let (unit, tail) = rest.split_at_mut((end - y) as usize * row_len);
            units.push((y, end, unit));
            (rest, y) = (tail, end);
        }
        let blocks_per_row = width.div_ceil(side);
        units.into_par_iter().for_each_init(
            || {
                let nb = || Neighbours::with_capacity(self.estimator.settings.n);
                let late = if share { vec![[0.0f32; 3]; blocks_per_row as usize * t] } else { Vec::new() };
                (EyePath::default(), nb(), nb(), vec![[0.0f32; 3]; t], Vec::<Option<BlockLate>>::new(), late)
            },
            |(path, scratch, block_scratch, acc, blocks, late), (u0, u1, unit)| {
                // The unit's blocks left to right, then its rows. Each search
                // history starts afresh (a unit's rows, and each row), so that
                // a pixel's value does not depend on the thread's other work.
                blocks.clear();
                if share {
                    block_scratch.forget();
                    late.fill([0.0; 3]);
                    let by = u0 / side;
                    let ys = (by * side) as f64..((by + 1) * side).min(height) as f64;
                    for bx in 0..blocks_per_row {
                        let xs = (bx * side) as f64..((bx + 1) * side).min(width) as f64;
                        let centre = ((xs.start + xs.end) / 2.0, (ys.start + ys.end) / 2.0);
                        let rng = Rng::new(seed, BLOCK_STREAMS + by as u64 * blocks_per_row as u64 + bx as u64);
                        let out = &mut late[bx as usize * t..(bx as usize + 1) * t];
                        blocks.push(self.block_late(camera, centre, &bins, blur, max_depth, rng, path, block_scratch, out));
                    }
                }
                for y in u0..u1 {
                    scratch.forget();
                    for x in 0..width {
                        let bx = (x / side) as usize;
                        let block = blocks.get(bx).and_then(Option::as_ref).map(|b| (b, &late[bx * t..(bx + 1) * t]));
                        self.cube_pixel(camera, (x, y), width, settings, block, path, scratch, acc);
                        let o = ((y - u0) as usize * width as usize + x as usize) * t * 3;
                        for (b, v) in acc.iter().enumerate() {
                            unit[o + b * 3..o + b * 3 + 3].copy_from_slice(v);
                        }
                    }
                }
                if let Some(bar) = progress {
                    bar.inc((u1 - u0) as u64);
                }
            },
        );
        Cube { width, height: y1 - y0, bins, data, late_block: side }
    }

    /// The late estimate of the block whose centre is at image point
    /// `centre`, along its own eye ray (None where that ray meets no diffuse
    /// surface or no photons), its bins added into `late`.
    #[allow(clippy::too_many_arguments)]
    fn block_late(&self, camera: &Camera, centre: (f64, f64), bins: &TimeBins, blur: f64, max_depth: u32, mut rng: Rng, path: &mut EyePath, scratch: &mut Neighbours, late: &mut [Rgb]) -> Option<BlockLate> {
        let c = self.estimator.settings.c;
        let (ray, tmax) = camera.ray(centre.0, centre.1)?;
        self.trace_eye(ray, tmax, max_depth, &mut rng, path);
        let v = path.vertices.first().filter(|v| v.weight_r.iter().any(|&w| w > 0.0))?;
        let earliest = self.direct.as_ref().map_or(0.0, |d| d.earliest_arrival(v.p, c));
        let q = BinnedQuery { x: v.p, n: v.n, delay: 0.0, earliest, bins, blur, weight: [1.0; 3] };
        let r2 = self.estimator.binned_parts(&q, Parts::Late, scratch, late)?;
        Some(BlockLate { p: v.p, n: v.n, r2, earliest })
    }

    /// One pixel's time profile into `acc`: photon estimates at the diffuse
    /// vertices of its eye rays (the first one's late part from `block`
    /// when that serves it), then direct light along stratified rays.
    #[allow(clippy::too_many_arguments)]
    fn cube_pixel(&self, camera: &Camera, (x, y): (u32, u32), width: u32, settings: &CubeSettings, block: Option<(&BlockLate, &[Rgb])>, path: &mut EyePath, scratch: &mut Neighbours, acc: &mut [Rgb]) {
        let CubeSettings { bins, clock, blur, spp, seed, max_depth, direct_side, .. } = *settings;
        let spp = spp.max(1);
        let c = self.estimator.settings.c;
        acc.iter_mut().for_each(|v| *v = [0.0; 3]);
        let mut rng = Rng::new(seed, y as u64 * width as u64 + x as u64);
        let delay = |s_eye: f32| match clock {
            Clock::World => 0.0,
            Clock::Camera => s_eye as f64 / c,
        };
        let (x, y) = (x as f64, y as f64);
        // Photon gathers along the pixel's `spp` rays.
        let w_spp = 1.0 / spp as f32;
        for _ in 0..spp {
            let (jx, jy) = if spp == 1 { (0.5, 0.5) } else { (rng.next_f32() as f64, rng.next_f32() as f64) };
            let Some((ray, tmax)) = camera.ray(x + jx, y + jy) else { continue };
            self.trace_eye(ray, tmax, max_depth, &mut rng, path);
            for (i, v) in path.vertices.iter().enumerate() {
                // No light reaches v before its distance to the sources.
                let earliest = delay(v.s_eye) + self.direct.as_ref().map_or(0.0, |d| d.earliest_arrival(v.p, c));
                let q = BinnedQuery { x: v.p, n: v.n, delay: delay(v.s_eye), earliest, bins: &bins, blur, weight: v.weight_r.map(|w| w * w_spp) };
                if v.weight_r.iter().any(|&w| w > 0.0) {
                    match &self.gather {
                        Some(g) => {
                            let gq = GatherBins { p: v.p, n: v.n, delay: q.delay, bins: &bins, blur, weight: q.weight };
                            self.gather_binned(g, &gq, max_depth, scratch, &mut rng, acc);
                        }
                        None => match block.filter(|(b, _)| i == 0 && b.serves(v.p, v.n)) {
                            Some((b, late)) => {
                                self.estimator.binned_parts(&q, Parts::Early, scratch, acc);
                                b.add_to(late, q.weight, earliest, &bins, acc);
                            }
                            None => self.estimator.binned(&q, scratch, acc),
                        },
                    }
                }
                if v.weight_t.iter().any(|&w| w > 0.0) {
                    self.estimator.binned(&BinnedQuery { n: -v.n, weight: v.weight_t.map(|w| w * w_spp), ..q }, scratch, acc);
                }
            }
            if self.direct.is_none() {
                self.add_emissions(path, &bins, delay, w_spp, acc);
            }
        }
        // Direct light and sources seen directly along direct_side²
        // stratified rays, each with its share of the sources' cells:
        // the pixel's area is averaged as a box filter would.
        if let Some(d) = &self.direct {
            let side = direct_side.clamp(1, MAX_DIRECT_SIDE) as usize;
            let rays = side * side;
            let w_d = 1.0 / rays as f32;
            // Which share of the cells each stratum takes, shuffled
            // per pixel (and so per pass): a fixed pairing would tie
            // each part of a source to one part of every pixel, an
            // error at edges that no number of passes averages out.
            let mut order = [0u8; (MAX_DIRECT_SIDE * MAX_DIRECT_SIDE) as usize];
            order[..rays].iter_mut().enumerate().for_each(|(j, o)| *o = j as u8);
            for j in (1..rays).rev() {
                order.swap(j, (rng.next_f32() * (j + 1) as f32) as usize % (j + 1));
            }
            for (j, &cells) in order[..rays].iter().enumerate() {
                let (sx, sy) = ((j % side) as f64, (j / side) as f64);
                let jx = (sx + rng.next_f32() as f64) / side as f64;
                let jy = (sy + rng.next_f32() as f64) / side as f64;
                let Some((ray, tmax)) = camera.ray(x + jx, y + jy) else { continue };
                self.trace_eye(ray, tmax, max_depth, &mut rng, path);
                let part = Part { index: cells as u32, of: rays as u32 };
                for v in &path.vertices {
                    // The near side, then the far side of a surface that transmits diffusely.
                    for (side, weight) in [(v.ns, v.weight_r), (-v.ns, v.weight_t)] {
                        if weight.iter().any(|&w| w > 0.0) {
                            let q = DirectBins { p: v.p, n: side, delay: delay(v.s_eye), c, bins: &bins, weight: weight.map(|w| w * w_d), part };
                            d.add_binned(&q, &mut rng, acc);
                        }
                    }
                }
                self.add_emissions(path, &bins, delay, w_d, acc);
            }
        }
    }

    /// The time profile of irradiance at `at` into `acc` (W/m²/s per bin):
    /// the photons' (or the gather's) and the shadow rays'.
    pub fn binned_irradiance(&self, at: Site, bins: &TimeBins, blur: f64, scratch: &mut Neighbours, rng: &mut Rng, acc: &mut [Rgb]) {
        let Site { p, n } = at;
        let c = self.estimator.settings.c;
        match &self.gather {
            Some(g) => self.gather_binned(g, &GatherBins { p, n, delay: 0.0, bins, blur, weight: [1.0; 3] }, 8, scratch, rng, acc),
            None => {
                let earliest = self.direct.as_ref().map_or(0.0, |d| d.earliest_arrival(p, c));
                let x = self.lookup_point(p, n);
                self.estimator.binned(&BinnedQuery { x, n, delay: 0.0, earliest, bins, blur, weight: [1.0; 3] }, scratch, acc);
            }
        }
        if let Some(d) = &self.direct {
            d.add_binned(&DirectBins { p, n, delay: 0.0, c, bins, weight: [1.0; 3], part: Part::ALL }, rng, acc);
        }
    }

    /// A source seen directly along `path` is a pulse at its emission time.
    fn add_emissions(&self, path: &EyePath, bins: &TimeBins, delay: impl Fn(f32) -> f64, weight: f32, acc: &mut [Rgb]) {
        for e in &path.emissions {
            if let Some(b) = bins.index(delay(e.s_eye)) {
                for (a, r) in acc[b].iter_mut().zip(e.radiance) {
                    *a += weight * r / bins.dt as f32;
                }
            }
        }
    }
}
