//! Photon tracing with optical path length.
//!
//! Photons leave local sources at t = 0 (distant ones at the time their
//! wavefront reaches the emission plane, see [`distant`](super::distant))
//! and are stored at every diffuse hit,
//! the first one included (the direct wavefront is what a transient map is
//! for), with the flux they arrive with. The path length s accumulates n·d
//! over each segment, n being the index of the medium crossed, so
//! t = s / c is the true time of flight through glass and dielectrics.
//! A photon's bounce counts its scatterings except the straight passes
//! that shadow rays follow too (glass, trans's specular transmission), so
//! light refracted by a dielectric or turned by a prism is indirect; a
//! photon that has scattered by specular lobes only (mirror, refraction,
//! glossy and function lobes, none diffuse) is marked caustic (see [`Photon`]).
//! A spotlight's photon takes its focus's falloff (see
//! [`emitter`](super::emitter)) at its first diffuse hit, from the distance
//! it has travelled. A sphere glow's photon is lost where Radiance sees its
//! light neither by shadow rays nor by ambient rays (`Emitter::unseen_at`). Where a mirror shows the eye a diffuse alternate
//! material, photons are stored on it too and reflect by the mirror. With
//! photon ports, an outside photon splits at its first diffuse reflection
//! in front of a port ([`OUTSIDE_SPLIT`]), so that the light it reflects in
//! enters as many photons about as heavy as the ports' own.
//!
//! Parameters (see `TraceSettings`): the target number of stored photons,
//! the seed (`-apr`), the bounce limit (`-lr`) and the maximum path length
//! (`-ld`) and the shard (`--shard K/N`). Work is split into fixed chunks
//! of photon indices and every photon has its own random stream, so the
//! result is the same on any number of threads, and the shards of a map,
//! concatenated in order, are the photons one process would store.

use crate::geometry::{offset_origin, Intersector, Ray};
use crate::photons::emitter::{spot_falloff, Emitters};
use crate::base::sampling::{Halton, Rng};
use crate::base::photon::Photon;
use crate::scene::Scene;
use crate::shading::{Bsdf, Context, Lobe, Mode, Shaded, Shading, RayKind};
use glam::Vec3;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Photons traced per work unit: large enough to amortise scheduling, small
/// enough for a smooth progress bar.
const CHUNK: u64 = 8192;

/// Photons an outside photon's first diffuse reflection on the outer side
/// of a port splits into (see [`Tracer::follow`]). At 8 (the ratio of such
/// a photon's mean flux, as it enters the daylit house, to a port photon's)
/// its heaviest photons still made faint discs; 32 leaves none there, for
/// 11 % fewer photons emitted (docs/daylight.md).
const OUTSIDE_SPLIT: u32 = 32;

/// A photon's state along its path.
#[derive(Clone, Copy)]
struct Path {
    flux: [f32; 3],
    ray: Ray,
    /// Optical path length so far, scene units.
    s: f32,
    /// Not scattered yet, from an emission disk with ports (a port it crosses carries it).
    unscattered: bool,
    /// From an emission disk with ports: guided towards them.
    outside: bool,
    /// Split already (at most once: see [`Tracer::follow`]).
    split: bool,
    /// Index of the medium it is in.
    medium: f32,
    /// A spotlight's focus, until the first diffuse hit takes the falloff.
    focus: f32,
    /// Geometric distance travelled.
    travelled: f32,
    bounce: u32,
    /// Every scattering so far by a specular lobe: what is stored is
    /// caustic once it has scattered.
    specular_only: bool,
}

/// Photons traced first to learn how many are stored per emitted photon.
const PREPASS: u64 = 1 << 15;

#[derive(Clone, Debug)]
pub struct TraceSettings {
    /// Number of photons to store (approximately: emission is sized from a prepass).
    pub target_stored: u64,
    pub seed: u64,
    /// Maximum number of bounces (`-lr`; refractions count, straight passes
    /// through glass and trans do not); 0 means no limit but Russian roulette.
    pub max_bounces: u32,
    /// Maximum optical path length in scene units (`-ld`); infinite by default.
    pub max_path: f32,
    pub progress: bool,
    /// Which contiguous share of the emitted photons' chunks to trace
    /// (`None`: all, for a whole map).
    pub shard: Option<Shard>,
    /// Progressive pass (`--pass i`): pass i traces the photon indices
    /// `[i·E, (i+1)·E)`, E emitted per pass, so passes continue one
    /// low-discrepancy sequence and depend on their index only.
    pub pass: u64,
}

/// Shard `index` of `of` (0-based): a contiguous range of the chunks of
/// photon indices. Every shard runs the same prepass, so all agree on the
/// number emitted and on each photon's flux.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: u32,
    pub of: u32,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, of: 1 };

    /// The photon indices of this shard out of `emitted`, on chunk edges.
    pub fn range(self, emitted: u64) -> (u64, u64) {
        let chunks = emitted.div_ceil(CHUNK);
        let edge = |k: u32| (chunks * k as u64 / self.of as u64 * CHUNK).min(emitted);
        (edge(self.index), edge(self.index + 1))
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with 0 ≤ K < N.
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("a shard is K/N with 0 <= K < N (e.g. 2/4), found '{s}'");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, of): (u32, u32) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if of == 0 || index >= of {
            return Err(bad());
        }
        Ok(Shard { index, of })
    }
}

impl Default for TraceSettings {
    fn default() -> Self {
        TraceSettings { target_stored: 100_000, seed: 0, max_bounces: 0, max_path: f32::INFINITY, progress: false, shard: None, pass: 0 }
    }
}

pub struct TraceResult {
    pub photons: Vec<Photon>,
    /// Photons emitted by the whole map (not only this shard).
    pub emitted: u64,
    /// Flux summed over stored photons, W per channel (before RGBE rounding).
    pub stored_flux: [f64; 3],
    /// Same, for the direct (bounce 0) photons only.
    pub direct_flux: [f64; 3],
}

/// Read-only state shared by all threads.
struct Tracer<'a> {
    accel: &'a dyn Intersector,
    emitters: &'a Emitters,
    shading: Shading,
    /// 1 / number of photons emitted in the main pass.
    inv_emitted: f64,
    settings: &'a TraceSettings,
    halton: Halton,
}

impl Tracer<'_> {
    /// Traces photon `index`, appending what it stores to `out`.
    fn trace(&self, index: u64, out: &mut Vec<Photon>, flux_sum: &mut [f64; 6]) {
        let (src, p_src) = self.emitters.pick(self.halton.at(index, 0));
        let u = [1, 2, 3, 4].map(|d| self.halton.at(index, d));
        let Some(start) = self.emitters.start(src, u, self.accel) else { return };
        // Source chosen with probability p_src: its photon carries power / (emitted · p_src).
        let path = Path {
            flux: start.power.map(|p| (p * self.inv_emitted / p_src) as f32),
            ray: Ray::new(start.o, start.d),
            s: start.s0,
            // Until a photon of the outside part meets a surface, a port it
            // crosses already carries it (a port's own photons start outside a
            // glazed port and cross it: they are the port's light).
            unscattered: start.outside,
            outside: start.outside,
            split: false,
            medium: 1.0,
            focus: start.focus,
            travelled: 0.0,
            bounce: 0,
            specular_only: true,
        };
        let mut rng = Rng::new(self.settings.seed, index);
        self.follow(path, src, &mut rng, out, flux_sum);
    }

    /// Follows `path` of source `src` until it is absorbed or leaves,
    /// storing it at every diffuse hit. An outside photon's first diffuse
    /// reflection on the outer side of a port (wherever it has been before)
    /// splits into [`OUTSIDE_SPLIT`] photons of 1/K of its flux each,
    /// followed in turn.
    fn follow(&self, mut path: Path, src: usize, rng: &mut Rng, out: &mut Vec<Photon>, flux_sum: &mut [f64; 6]) {
        let max_bounces = if self.settings.max_bounces == 0 { u8::MAX as u32 } else { self.settings.max_bounces };
        for _ in 0..4 * u8::MAX as u32 {
            let ray = path.ray;
            let hit = self.accel.intersect(&ray, f32::INFINITY);
            if path.unscattered && self.emitters.crosses_port(&ray, hit.as_ref()) {
                return;
            }
            let Some(hit) = hit else { return };
            let length = hit.t * ray.d.length();
            path.s += path.medium * length;
            path.travelled += length;
            if path.s > self.settings.max_path {
                return;
            }
            if self.shading.is_emitter(hit.surface) {
                return; // a source absorbs the photon, whatever its pattern
            }
            // A sphere glow's light where Radiance counts it neither as
            // direct nor as ambient is lost there (see `Emitter::unseen_at`).
            if path.bounce == 0 && self.emitters.list.get(src).is_some_and(|e| e.unseen_at(hit.p, path.travelled)) {
                return;
            }
            let n = hit.facing(&ray);
            let shaded = match self.shading.at(&hit, &ray, RayKind::Indirect) {
                // An illum passes only a primary source's unscattered light (see `emitter`).
                Shaded::Illum if path.bounce == 0 && self.emitters.passes_illums(src) => self.shading.alternate(&hit, &ray, RayKind::Indirect),
                shaded => shaded,
            };
            path.unscattered &= matches!(shaded, Shaded::Transparent);
            let bsdf = match shaded {
                Shaded::Emitter(_) | Shaded::Illum => return,
                Shaded::Transparent => {
                    path.ray.o = offset_origin(hit.p, n, ray.d);
                    continue;
                }
                Shaded::Surface(bsdf) => bsdf,
            };
            let diffuse = bsdf.is_diffuse();
            if path.focus > 0.0 && diffuse {
                // Specular surfaces before it (mirrors, glass) pass the
                // distance on, as Radiance's virtual sources and shadow rays
                // through glass keep the spot's focus.
                let k = spot_falloff(path.travelled, path.focus);
                path.flux = path.flux.map(|f| f * k);
                path.focus = 0.0;
            }
            // A mirror that shows the eye a diffuse alternate: the photon is
            // also stored there, for the eye's estimate of the light it
            // meets, and goes on by the mirror (as Radiance's ambient rays
            // from the alternate see the light that the mirror reflects).
            let store = diffuse
                || (self.shading.has_alternate(hit.surface) && matches!(self.shading.at(&hit, &ray, RayKind::Eye), Shaded::Surface(b) if b.is_diffuse()));
            // A non-finite hit (degenerate geometry) is never stored: loads refuse such maps.
            if store && hit.p.is_finite() && path.s.is_finite() {
                let kept = if path.focus > 0.0 { path.flux.map(|f| f * spot_falloff(path.travelled, path.focus)) } else { path.flux };
                out.push(
                    Photon::new(hit.p, path.s, kept, n, src as u16, path.bounce.min(255) as u8)
                        .with_caustic(path.specular_only && path.bounce > 0)
                        .with_direction(ray.d.normalize_or_zero()),
                );
                for c in 0..3 {
                    flux_sum[c] += kept[c] as f64;
                    if path.bounce == 0 {
                        flux_sum[3 + c] += kept[c] as f64;
                    }
                }
            }
            // Outside photons reflected diffusely may be aimed at the ports.
            let guide = |u: [f32; 3]| self.emitters.guided_diffuse(hit.p, n, u);
            let ctx = Context { mode: Mode::Importance, guide: path.outside.then_some(&guide as _) };
            // Light that the ground or a facade reflects in through an
            // opening comes from few outside photons, each far heavier than
            // the ports' own: split there, so that it enters as many lighter
            // photons (the mean is unchanged; the discs they made are not).
            if path.outside && !path.split && diffuse && self.emitters.faces_port(hit.p) {
                path.flux = path.flux.map(|f| f / OUTSIDE_SPLIT as f32);
                path.split = true;
                for _ in 1..OUTSIDE_SPLIT {
                    let mut child = path;
                    if scatter(&mut child, &bsdf, &ctx, hit.p, n, max_bounces, rng) {
                        self.follow(child, src, rng, out, flux_sum);
                    }
                }
            }
            if !scatter(&mut path, &bsdf, &ctx, hit.p, n, max_bounces, rng) {
                return;
            }
        }
    }
}

/// Samples `p`'s next direction at `x` (normal `n` on its side) into it;
/// false if it is absorbed or past the bounce limit.
#[inline(always)]
fn scatter(p: &mut Path, bsdf: &Bsdf, ctx: &Context, x: Vec3, n: Vec3, max_bounces: u32, rng: &mut Rng) -> bool {
    let d = p.ray.d;
    let Some(sc) = bsdf.sample(ctx, d, rng) else { return false };
    // A straight pass that shadow rays make too (glass, trans's specular
    // part) is not a scattering: the light stays direct. Refraction and
    // every other turn is, as reflections are.
    let straight = sc.lobe == Lobe::SpecularTransmission && sc.delta && sc.dir == d && bsdf.straight_through(d).is_some();
    if !straight {
        p.bounce += 1;
    }
    p.specular_only &= matches!(sc.lobe, Lobe::SpecularReflection | Lobe::SpecularTransmission);
    if let Some(m) = sc.medium {
        p.medium = m;
    }
    p.flux = sc.apply(p.flux);
    p.ray = Ray::new(offset_origin(x, n, sc.dir), sc.dir);
    p.bounce <= max_bounces
}

impl Tracer<'_> {
    /// Traces photon indices `[lo, hi)` in fixed chunks, in parallel, keeping index order.
    fn run(&self, lo: u64, hi: u64, bar: &ProgressBar) -> (Vec<Photon>, [f64; 6]) {
        let chunks: Vec<u64> = (lo..hi).step_by(CHUNK as usize).collect();
        let done = AtomicU64::new(0);
        let parts: Vec<(Vec<Photon>, [f64; 6])> = chunks
            .par_iter()
            .map(|&start| {
                let end = (start + CHUNK).min(hi);
                let mut out = Vec::with_capacity(((end - start) * 3) as usize);
                let mut sums = [0.0; 6];
                for i in start..end {
                    self.trace(i, &mut out, &mut sums);
                }
                bar.set_position(done.fetch_add(end - start, Ordering::Relaxed) + end - start);
                (out, sums)
            })
            .collect();
        let total: usize = parts.iter().map(|p| p.0.len()).sum();
        let mut photons = Vec::with_capacity(total);
        let mut sums = [0.0; 6];
        for (p, s) in parts {
            photons.extend_from_slice(&p);
            for k in 0..6 {
                sums[k] += s[k];
            }
        }
        (photons, sums)
    }
}

/// Emits photons until about `settings.target_stored` are stored; together
/// the emitted photons carry exactly the sources' power. A shard traces
/// only its range of them ([`Shard::range`]).
pub fn trace_photons(
    scene: &Scene,
    accel: &dyn Intersector,
    emitters: &Emitters,
    settings: &TraceSettings,
) -> anyhow::Result<TraceResult> {
    anyhow::ensure!(!emitters.is_empty(), "the scene has no light sources (light, glow or spotlight surfaces, or distant sources)");
    anyhow::ensure!(settings.target_stored > 0, "the photon count must be at least 1");
    let mut tracer = Tracer { accel, emitters, shading: Shading::new(scene), inv_emitted: 0.0, settings, halton: Halton::new(settings.seed) };
    let hidden = ProgressBar::hidden();

    // Prepass: the same photon indices are traced again in the main pass,
    // so this only decides how many to emit.
    let pre = PREPASS.min(settings.target_stored.max(1024));
    tracer.inv_emitted = 1.0 / pre as f64;
    let (pre_photons, _) = tracer.run(0, pre, &hidden);
    anyhow::ensure!(
        !pre_photons.is_empty(),
        "no photon reached a diffuse surface in {pre} emitted: the sources face away from the scene or it has no diffuse material"
    );
    let per_photon = pre_photons.len() as f64 / pre as f64;
    let emitted = ((settings.target_stored as f64 / per_photon).ceil() as u64).max(pre);
    drop(pre_photons);

    tracer.inv_emitted = 1.0 / emitted as f64;
    let (lo, hi) = settings.shard.unwrap_or(Shard::WHOLE).range(emitted);
    let first = settings.pass.checked_mul(emitted).filter(|f| f.checked_add(emitted).is_some());
    let first = first.ok_or_else(|| anyhow::anyhow!("pass {} of {emitted} photons runs past 2^64 photon indices", settings.pass))?;
    let (lo, hi) = (first + lo, first + hi);
    let bar = if settings.progress { crate::base::progress::progress_bar(hi - lo, "tracing photons") } else { hidden };
    let (photons, sums) = tracer.run(lo, hi, &bar);
    bar.finish_and_clear();
    Ok(TraceResult {
        photons,
        emitted,
        stored_flux: [sums[0], sums[1], sums[2]],
        direct_flux: [sums[3], sums[4], sums[5]],
    })
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_emitted_photons_on_chunk_edges() {
        for emitted in [1, CHUNK - 1, CHUNK, 10 * CHUNK + 3, 1_000_003] {
            for of in [1, 2, 3, 7, 40] {
                let mut next = 0;
                for index in 0..of {
                    let (lo, hi) = Shard { index, of }.range(emitted);
                    assert_eq!(lo, next, "shard {index}/{of} of {emitted}");
                    assert!(lo % CHUNK == 0 && (hi % CHUNK == 0 || hi == emitted));
                    next = hi;
                }
                assert_eq!(next, emitted);
            }
        }
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, of: 4 }));
        for bad in ["4/4", "1/0", "x/2", "3", "-1/2"] {
            assert!(bad.parse::<Shard>().unwrap_err().contains("K/N"), "{bad}");
        }
    }
}
