//! [`Renderer`]: a scene and a photon map, owned, and everything estimated
//! from them — frames, cubes, probes and values at points — returned as
//! plain arrays with their units.
//!
//! Direct light comes from shadow rays where the configuration resolves to
//! them (see [`EstimateConfig::shadow_direct`]), with these samples per
//! source and per estimate:
//!
//! | estimate | shadow samples | why |
//! |---|---|---|
//! | frame | 4 (jittered per pixel) | neighbouring pixels average the strata |
//! | cube | 16 (per eye ray, split over 4 rays) | a point's response spreads over several bins |
//! | probe, point | 256 | one estimate carries the whole result |

use super::config::{map_stats, DirectSources, EstimateConfig, Resolved};
use super::world::World;
use crate::base::progress::progress_bar;
use crate::base::sampling::Rng;
use crate::base::TimeBins;
use crate::geometry::Ray;
use crate::map::estimate::{Estimator, MapStats, PhotonFilter, Quantity};
use crate::map::file::{MappedPhotons, PhotonMap};
use crate::map::kdtree::{IndirectSearch, Neighbours};
use crate::output::tonemap::auto_exposure;
use crate::output::ImageMeta;
use crate::photons::emitter::Emitters;
use crate::shading::RayKind;
use crate::render::camera::Camera;
use crate::render::cube::{Cube, CubeSettings, DIRECT_SIDE};
use crate::render::direct::DirectLight;
use crate::render::distant::DistantDirect;
use crate::render::gather::Gather;
use crate::render::frame::{clamp_rows, Clock, EyePath, FrameSettings, RenderContext, ALL_ROWS};
use crate::scene::view::View;
use crate::scene::Rgb;
use glam::Vec3;
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};

/// Shadow rays per source per eye vertex in frames (strata, jittered per pixel).
pub const FRAME_SHADOW_SAMPLES: u32 = 4;
/// In cubes: a point's direct response spreads over several bins, and each
/// of a pixel's 16 strata takes a sixteenth of the cells. 64, not 16: the
/// Cornell cube's relative RMS against mitransient's 20480-spp reference
/// falls from 0.088 to 0.071 for 10–20 % more render time (docs/scale.md).
pub const CUBE_SHADOW_SAMPLES: u32 = 64;
/// Cubes' blocks sharing the late estimate, pixels per side (`--late-block`).
pub const LATE_BLOCK: u32 = 2;
/// At probes and rtrace points, where one estimate is the whole result.
pub const POINT_SHADOW_SAMPLES: u32 = 256;
/// Final-gather rays of values at points (rtrace) by default:
/// within 4 % of a converged Radiance reference in the daylit room at 2M
/// photons where the photon estimate alone is off by up to 16 %
/// (docs/estimators.md, "Final gather").
pub const POINT_GATHER: u32 = 1024;

/// A frame to render.
#[derive(Clone, Debug)]
pub struct FrameConfig {
    pub view: View,
    pub width: u32,
    pub height: u32,
    /// Time of the frame, s; `None` for a steady frame.
    pub time: Option<f64>,
    pub estimate: EstimateConfig,
    /// Jittered eye rays per pixel.
    pub spp: u32,
    /// Steady frames: interpolate photon estimates between neighbouring
    /// pixels (see `FrameSettings::interpolate`).
    pub interpolate: bool,
    /// Shadow rays per source at each eye vertex (strata over the source;
    /// [`FRAME_SHADOW_SAMPLES`] by default): more for smooth penumbrae.
    pub shadow_samples: u32,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// The rows to render, `[first, end)` ([`ALL_ROWS`], or a shard's
    /// [`shard_rows`](crate::render::frame::shard_rows)).
    pub rows: (u32, u32),
}

impl FrameConfig {
    /// A steady frame of `view` at `width` × `height` with the defaults.
    pub fn new(view: View, width: u32, height: u32) -> FrameConfig {
        FrameConfig { view, width, height, time: None, estimate: EstimateConfig::default(), spp: 1, interpolate: true, shadow_samples: FRAME_SHADOW_SAMPLES, progress: false, rows: ALL_ROWS }
    }
}

/// A rendered frame: radiance per pixel, row 0 at the top.
#[derive(Clone, Debug)]
pub struct Frame {
    pub view: View,
    pub width: u32,
    pub height: u32,
    /// The rows `pixels` hold, `[first, end)`: all unless a shard.
    pub rows: (u32, u32),
    pub pixels: Vec<Rgb>,
    pub time: Option<f64>,
    /// The estimator as resolved against the map.
    pub resolved: Resolved,
}

impl Frame {
    /// Unit of the pixels (W/sr/m², or W/sr/m²/s for a time density).
    pub fn unit(&self) -> &'static str {
        self.resolved.quantity.radiance_unit()
    }

    /// Mean over pixels and channels.
    pub fn mean(&self) -> f64 {
        mean_rgb(&self.pixels)
    }

    /// The automatic PNG exposure (see [`auto_exposure`]).
    pub fn auto_exposure(&self) -> f32 {
        auto_exposure(&self.pixels)
    }

    /// What the frame's files state: view, exposure, quantity, unit, time and estimator.
    pub fn image_meta(&self, exposure: f32) -> ImageMeta {
        let r = &self.resolved;
        let mut attrs = vec![
            ("QUANTITY".to_string(), r.quantity.name().to_string()),
            ("UNIT".to_string(), r.quantity.radiance_unit().to_string()),
            ("CLOCK".to_string(), r.clock.name().to_string()),
            ("PHOTONS_PER_ESTIMATE".to_string(), r.settings.n.to_string()),
            ("MAX_RADIUS".to_string(), format!("{} scene units", r.settings.max_radius)),
            ("TIME_SCALE".to_string(), r.settings.time_scale.to_string()),
            ("FINAL_GATHER".to_string(), r.gather_note()),
        ];
        if let Some(t) = self.time {
            attrs.insert(0, ("TIME".to_string(), format!("{t:e} s")));
        }
        if let Quantity::Pulse { width, .. } = r.quantity {
            attrs.push(("PULSE".to_string(), format!("{width:e} s")));
        }
        ImageMeta { view: Some(self.view.to_radiance()), exposure, attrs }
    }
}

/// A transient cube to render.
#[derive(Clone, Debug)]
pub struct CubeConfig {
    pub view: View,
    pub width: u32,
    pub height: u32,
    pub bins: TimeBins,
    /// Resolved as `steady`: the cube gathers in 3D with the steady bandwidth.
    pub estimate: EstimateConfig,
    pub spp: u32,
    /// Shadow rays per source at each pixel ([`CUBE_SHADOW_SAMPLES`] by
    /// default): in the Cornell cube the direct part's sampling is most of
    /// the error against mitransient (docs/scale.md).
    pub shadow_samples: u32,
    /// PNG exposure; `None` chooses one from the steady image.
    pub exposure: Option<f32>,
    /// Whether any output is a picture that needs the exposure: without one
    /// (only `.npy` data) none is chosen, which saves a steady frame.
    pub pictures: bool,
    pub progress: bool,
    /// The rows to render (see [`FrameConfig::rows`]); the cube holds only them.
    pub rows: (u32, u32),
    /// The process's memory budget in bytes (`--mem`), if any: the cube's
    /// buffers must fit beside what the process holds.
    pub mem: Option<u64>,
    /// Pixels per side of the blocks sharing the estimate of light of two
    /// or more bounces ([`LATE_BLOCK`] by default; 1: per pixel).
    pub late_block: u32,
    /// Stratified eye rays per side of a pixel for direct light
    /// ([`DIRECT_SIDE`] by default; see `CubeSettings::direct_side`).
    pub direct_side: u32,
}

impl CubeConfig {
    /// A cube of `view` over `bins` with the defaults (N = 500, time blur 0.05).
    pub fn new(view: View, width: u32, height: u32, bins: TimeBins) -> CubeConfig {
        CubeConfig {
            view,
            width,
            height,
            bins,
            estimate: EstimateConfig { n: 500, ..EstimateConfig::default() },
            spp: 1,
            shadow_samples: CUBE_SHADOW_SAMPLES,
            exposure: None,
            pictures: true,
            progress: false,
            rows: ALL_ROWS,
            mem: None,
            late_block: LATE_BLOCK,
            direct_side: DIRECT_SIDE,
        }
    }
}

/// A rendered cube with the exposure its pictures share.
pub struct CubeResult {
    pub cube: Cube,
    pub clock: Clock,
    pub exposure: f32,
    /// How the exposure was chosen, for the outputs' metadata.
    pub exposure_note: String,
    /// The photon searches' radius bound (scene units): an estimate takes
    /// fewer photons than asked where they are sparser than that allows.
    pub radius_bound: f32,
    /// Whether direct light came from shadow rays (along the direct eye
    /// rays of `CubeConfig::direct_side`), not from direct photons.
    pub direct_by_rays: bool,
}

impl CubeResult {
    /// Unit of the cube's values.
    pub const UNIT: &'static str = "W/sr/m^2/s";

    /// Mean over pixels, bins and channels.
    pub fn mean(&self) -> f64 {
        self.cube.data.iter().map(|&v| v as f64).sum::<f64>() / self.cube.data.len().max(1) as f64
    }
}

/// A scene and a photon map. Cheap to clone; safe to share between threads.
#[derive(Clone)]
pub struct Renderer {
    world: Option<Arc<World>>,
    map: Arc<PhotonMap>,
    /// The scene's sources in the map's units (for shadow rays).
    emitters: Option<Arc<Emitters>>,
    /// The map's statistics for the automatic choices, computed once.
    stats: Arc<OnceLock<MapStats>>,
}

impl Renderer {
    pub fn new(world: Arc<World>, map: Arc<PhotonMap>) -> Renderer {
        let emitters = Some(Arc::new(Emitters::from_scene(&world.scene, map.header.meters_per_unit)));
        Renderer { world: Some(world), map, emitters, stats: Arc::default() }
    }

    /// A renderer without a scene: probes then use the map's direct photons.
    pub fn map_only(map: Arc<PhotonMap>) -> Renderer {
        Renderer { world: None, map, emitters: None, stats: Arc::default() }
    }

    pub fn map(&self) -> &PhotonMap {
        &self.map
    }

    pub fn world(&self) -> Option<&World> {
        self.world.as_deref()
    }

    fn need_world(&self) -> anyhow::Result<(&World, &Emitters)> {
        match (&self.world, &self.emitters) {
            (Some(w), Some(e)) => Ok((w, e)),
            _ => anyhow::bail!("this needs the scene, not only the photon map"),
        }
    }

    /// `cfg` resolved against the map for an estimate at `time`.
    pub fn resolve(&self, cfg: &EstimateConfig, time: Option<f64>) -> anyhow::Result<Resolved> {
        cfg.resolve_with(&self.map, self.stats.get_or_init(|| map_stats(&self.map)), time)
    }

    /// Resolves `cfg` for an estimate at `time` and decides on shadow rays:
    /// the render context with `shadow_samples` per source where they apply.
    pub fn context(&self, cfg: &EstimateConfig, time: Option<f64>, shadow_samples: u32) -> anyhow::Result<(RenderContext<'_, MappedPhotons>, Resolved)> {
        self.context_searching(cfg, time, shadow_samples, IndirectSearch::Together)
    }

    /// The context a cube renders with (steady `cfg`, resolved for no
    /// time): its estimators search indirect light by bounce, as its binned
    /// estimates with a late part do, and so does the frame that sets its
    /// exposure.
    pub fn cube_context(&self, cfg: &EstimateConfig, shadow_samples: u32) -> anyhow::Result<(RenderContext<'_, MappedPhotons>, Resolved)> {
        self.context_searching(cfg, None, shadow_samples, IndirectSearch::ByBounce)
    }

    /// [`Renderer::context`] whose estimators search all indirect light as
    /// `indirect` says.
    pub fn context_searching(&self, cfg: &EstimateConfig, time: Option<f64>, shadow_samples: u32, indirect: IndirectSearch) -> anyhow::Result<(RenderContext<'_, MappedPhotons>, Resolved)> {
        let (world, emitters) = self.need_world()?;
        let estimator = |filter: PhotonFilter, settings| Estimator::new(&self.map.tree, settings, filter).with_walls(world.accel.as_ref()).searching(indirect);
        let mut r = self.resolve(cfg, time)?;
        let sources = cfg.shadow_direct(&mut r, &self.map, emitters)?;
        let direct = sources.as_ref().map(|s| self.direct_light(s, shadow_samples).map(|d| d.with_pilots(cfg.shadow_pilots))).transpose()?;
        // At gather hits one shadow stratum per source: the rays average them.
        let gather = if r.gather > 0 {
            let direct_photons = sources.is_none() && r.filter.bounce_parts().0;
            let caustic = (world.shading.focuses_light() && r.filter.bounce_parts().1)
                .then(|| estimator(PhotonFilter { caustic: true, ..r.filter.clone() }, r.settings.clone()));
            let direct = sources.as_ref().map(|s| self.direct_light(s, 1).map(|d| d.point_weighted().seen_from(RayKind::Indirect))).transpose()?;
            Some(Gather { rays: r.gather, direct, direct_photons, caustic })
        } else {
            None
        };
        let ctx = RenderContext {
            scene: &world.scene,
            shading: &world.shading,
            accel: world.accel.as_ref(),
            estimator: estimator(r.filter.clone(), r.settings.clone()),
            direct,
            gather,
        };
        Ok((ctx, r))
    }

    /// Shadow rays to `sources` with `samples` strata per source (and per
    /// hemisphere and port for the sky).
    pub(crate) fn direct_light(&self, sources: &DirectSources, samples: u32) -> anyhow::Result<DirectLight<'_>> {
        let (world, emitters) = self.need_world()?;
        let scene = &world.scene;
        let include = |surface: u32| sources.distant.iter().any(|n| *n == scene.surfaces[surface as usize].name);
        let distant = DistantDirect::new(scene, emitters, &include, &sources.ports)?;
        Ok(DirectLight::new(emitters, world.accel.as_ref(), samples, Some(sources.local.clone())).through(&world.shading).with_distant(distant))
    }

    /// Renders a frame.
    pub fn frame(&self, cfg: &FrameConfig) -> anyhow::Result<Frame> {
        let camera = Camera::new(&cfg.view, cfg.width, cfg.height)?;
        let (ctx, resolved) = self.context(&cfg.estimate, cfg.time, cfg.shadow_samples.max(1))?;
        let settings = FrameSettings {
            quantity: resolved.quantity,
            clock: resolved.clock,
            time: cfg.time.unwrap_or(0.0),
            spp: cfg.spp.max(1),
            interpolate: cfg.interpolate,
            blur: resolved.blur,
            seed: cfg.estimate.seed,
            rows: cfg.rows,
            ..Default::default()
        };
        let rows = clamp_rows(cfg.rows, cfg.height);
        let bar = cfg.progress.then(|| progress_bar((rows.1 - rows.0) as u64, "rendering rows"));
        let pixels = ctx.render(&camera, cfg.width, cfg.height, &settings, bar.as_ref());
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(Frame { view: cfg.view.clone(), width: cfg.width, height: cfg.height, rows, pixels, time: cfg.time, resolved })
    }

    /// Renders a transient cube in one pass, refusing one that would not fit
    /// in memory, and chooses its exposure unless given.
    pub fn cube(&self, cfg: &CubeConfig) -> anyhow::Result<CubeResult> {
        let bins = cfg.bins;
        let rows = clamp_rows(cfg.rows, cfg.height);
        let need = Cube::bytes(cfg.width, rows.1 - rows.0, bins.count);
        if let Some(avail) = crate::map::build::available_memory() {
            anyhow::ensure!(
                need < avail / 2,
                "a {}x{}x{} cube needs {:.2} GB but only {:.2} GB of memory is available; use fewer bins or pixels",
                cfg.width,
                cfg.height,
                bins.count,
                need as f64 / 1e9,
                avail as f64 / 1e9
            );
        }
        // Within `--mem`: beside what the process holds (a map loaded whole
        // among it), and taken from the blocks' budget of a map read in place.
        let fits = cfg.mem.is_none_or(|mem| crate::map::paged::held_bytes() + need <= mem);
        anyhow::ensure!(
            fits && self.map.reserve(need),
            "a {}x{}x{} cube needs {:.2} GB, more than the --mem budget leaves beside the photon map; use fewer bins or pixels, row shards (--shard K/N), or a larger --mem",
            cfg.width,
            cfg.height,
            bins.count,
            need as f64 / 1e9
        );
        let result = self.cube_within(cfg);
        self.map.release(need);
        result
    }

    /// [`Renderer::cube`] once its memory is checked.
    fn cube_within(&self, cfg: &CubeConfig) -> anyhow::Result<CubeResult> {
        let bins = cfg.bins;
        let rows = clamp_rows(cfg.rows, cfg.height);
        let steady = cfg.estimate.as_steady();
        let camera = Camera::new(&cfg.view, cfg.width, cfg.height)?;
        let (ctx, resolved) = self.cube_context(&steady, cfg.shadow_samples.max(1))?;
        let clock = cfg.estimate.clock;
        let settings = CubeSettings { clock, spp: cfg.spp, seed: cfg.estimate.seed, rows, late_block: cfg.late_block, direct_side: cfg.direct_side, ..CubeSettings::new(bins, resolved.blur) };
        let bar = cfg.progress.then(|| progress_bar((rows.1 - rows.0) as u64, "rendering cube"));
        let cube = ctx.render_cube(&camera, cfg.width, cfg.height, &settings, bar.as_ref());
        let direct_by_rays = ctx.direct.is_some();
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let (exposure, exposure_note) = match cfg.exposure {
            Some(e) => (e, format!("exposure {e:.4e} (given)")),
            None if !cfg.pictures => (0.0, "no exposure chosen: no output is a picture".to_string()),
            None => {
                // At half size and interpolated: the exposure needs the image's
                // level (a percentile), not every pixel's own search.
                let (w, h) = (cfg.width.div_ceil(2), cfg.height.div_ceil(2));
                let settings = FrameSettings { quantity: Quantity::Steady, spp: cfg.spp.max(1), interpolate: true, ..Default::default() };
                let steady = ctx.render(&Camera::new(&cfg.view, w, h)?, w, h, &settings, None);
                let es = auto_exposure(&steady);
                let tau = self.mean_time_of_flight();
                let e = es * tau as f32;
                (e, format!("exposure {e:.4e} = steady exposure {es:.4e} x mean time of flight {}", crate::base::units::fmt_time(tau)))
            }
        };
        Ok(CubeResult { cube, clock, exposure, exposure_note, radius_bound: resolved.settings.max_radius, direct_by_rays })
    }

    /// Flux-weighted mean time of flight of the map's photons, seconds: the
    /// time scale that turns a steady exposure into one for time densities.
    pub fn mean_time_of_flight(&self) -> f64 {
        if let Some(p) = &self.map.header.paged {
            // Sampled at build time, the same way (a paged map is not read whole).
            return if p.mean_s > 0.0 { p.mean_s / self.map.header.c } else { 1e-9 };
        }
        let photons = self.map.tree.photons();
        let stride = (photons.len() / 100_000).max(1);
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for p in photons.iter().step_by(stride) {
            let f = p.flux();
            let w = (f[0] + f[1] + f[2]) as f64;
            num += w * p.s() as f64;
            den += w;
        }
        if den > 0.0 {
            num / den / self.map.header.c
        } else {
            1e-9
        }
    }

    /// Values at points or along rays, one at a time in order (rtrace).
    /// Values gather with [`POINT_GATHER`] rays unless `cfg.gather` says
    /// otherwise (every quantity alike, so that a step ends at the steady
    /// value; `seed` never gathers).
    pub fn points(&self, cfg: &EstimateConfig, time: Option<f64>, kind: PointKind) -> anyhow::Result<PointTracer<'_>> {
        let gather = cfg.gather.unwrap_or(POINT_GATHER);
        let cfg = EstimateConfig { gather: Some(gather), ..cfg.clone() };
        // The point's own direct light as finely sampled as its gather (in a
        // penumbra 256 shadow rays leave the larger error).
        let (ctx, resolved) = self.context(&cfg, time, POINT_SHADOW_SAMPLES.max(gather))?;
        let settings = FrameSettings { quantity: resolved.quantity, clock: resolved.clock, time: time.unwrap_or(0.0), blur: resolved.blur, ..Default::default() };
        Ok(PointTracer {
            scratch: Neighbours::with_capacity(cfg.n),
            ctx,
            resolved,
            settings,
            kind,
            n: cfg.n,
            path: EyePath::default(),
            seed: cfg.seed,
        })
    }

    /// Irradiance at each (point, normal): W/m², or W/m²/s for a time density.
    pub fn irradiance(&self, points: &[(Vec3, Vec3)], cfg: &EstimateConfig, time: Option<f64>) -> anyhow::Result<Vec<Rgb>> {
        let t = self.points(cfg, time, PointKind::Irradiance)?;
        Ok(t.values(&points.iter().enumerate().map(|(i, &(p, n))| (i as u64, p, n)).collect::<Vec<_>>()))
    }
}

/// What [`PointTracer::value`] measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointKind {
    /// At a surface point with its normal (rtrace -I).
    Irradiance,
    /// Along a ray from an origin in a direction (rtrace).
    Radiance,
}

/// Values at points or along rays, each with the random stream of its
/// index among the inputs: a share of the points (`rtrace --shard`) gives
/// the same values as all of them, and a batch of them computed in
/// parallel ([`PointTracer::values`]) the same as one at a time.
pub struct PointTracer<'a> {
    ctx: RenderContext<'a, MappedPhotons>,
    pub resolved: Resolved,
    settings: FrameSettings,
    kind: PointKind,
    /// Photons per estimate (the scratch space's size).
    n: usize,
    scratch: Neighbours,
    path: EyePath,
    seed: u64,
}

impl PointTracer<'_> {
    /// Unit of the values.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            PointKind::Irradiance => self.resolved.quantity.irradiance_unit(),
            PointKind::Radiance => self.resolved.quantity.radiance_unit(),
        }
    }

    /// The value at point `p` with normal `d`, or along the ray from `p` in direction `d`.
    pub fn value(&mut self, index: u64, p: Vec3, d: Vec3) -> Rgb {
        let (scratch, path) = (&mut self.scratch, &mut self.path);
        Self::eval(&self.ctx, &self.settings, self.kind, self.seed, (index, p, d), scratch, path)
    }

    /// The values of `inputs` (index, point or origin, normal or direction)
    /// on all worker threads, in their order: the same numbers as
    /// [`PointTracer::value`] one at a time.
    pub fn values(&self, inputs: &[(u64, Vec3, Vec3)]) -> Vec<Rgb> {
        inputs
            .par_iter()
            .map_init(
                || (Neighbours::with_capacity(self.n), EyePath::default()),
                |(scratch, path), &input| Self::eval(&self.ctx, &self.settings, self.kind, self.seed, input, scratch, path),
            )
            .collect()
    }

    fn eval(
        ctx: &RenderContext<'_, MappedPhotons>,
        settings: &FrameSettings,
        kind: PointKind,
        seed: u64,
        (index, p, d): (u64, Vec3, Vec3),
        scratch: &mut Neighbours,
        path: &mut EyePath,
    ) -> Rgb {
        let mut rng = Rng::new(seed, index);
        match kind {
            PointKind::Irradiance => ctx.irradiance(settings, p, d, scratch, &mut rng),
            PointKind::Radiance => {
                ctx.trace_eye(Ray::new(p, d), f32::INFINITY, settings.max_depth, &mut rng, path);
                ctx.shade(path, settings, scratch, &mut rng)
            }
        }
    }
}

fn mean_rgb(pixels: &[Rgb]) -> f64 {
    pixels.iter().map(|p| p.iter().map(|&v| v as f64).sum::<f64>()).sum::<f64>() / (3 * pixels.len().max(1)) as f64
}
