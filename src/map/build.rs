//! From a scene to a photon map: trace, check memory, build the tree and
//! fill in the header. Used by `mkpmap`, `photons`, the demo and benchmarks.

use super::file::{SourceInfo, TpmHeader, TPM_VERSION};
use super::kdtree::PhotonTree;
use crate::base::photon::{Photon, PHOTON_SIZE};
use crate::geometry::Intersector;
use crate::photons::distant::PortSpec;
use crate::photons::emitter::Emitters;
use crate::photons::trace::{trace_photons, TraceSettings};
use crate::scene::Scene;
use crate::base::units::C_METRES_PER_SECOND;
use std::time::{Duration, Instant};


pub const TIME_ORIGIN_LOCAL: &str =
    "t = 0 when a local source emits; t = s/c with s the optical path length from the emitting surface";

#[derive(Clone, Debug)]
pub struct MapSettings {
    pub trace: TraceSettings,
    /// Speed of light in scene units per second.
    pub c: f64,
    pub command_line: String,
    /// Photon ports for the distant sources (`-apo`); none emits from the bounding disk.
    pub ports: Vec<PortSpec>,
}

impl MapSettings {
    /// About `stored` photons with speed of light `c` (scene units per
    /// second), seed 0, no ports, no progress bar.
    pub fn new(stored: u64, c: f64) -> MapSettings {
        MapSettings {
            trace: TraceSettings { target_stored: stored, ..TraceSettings::default() },
            c,
            command_line: String::new(),
            ports: Vec::new(),
        }
    }
}

pub struct BuiltMap {
    pub header: TpmHeader,
    pub tree: PhotonTree,
    pub trace_time: Duration,
    pub build_time: Duration,
}

/// Peak bytes per stored photon while mapping: the chunk buffers and the
/// final array both exist while they are concatenated, plus slack for the
/// store ratio guessed from the prepass.
pub const PEAK_BYTES_PER_PHOTON: u64 = 3 * PHOTON_SIZE as u64;

/// Memory the kernel reports as available, in bytes (Linux), if known.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuses up front a photon count whose peak memory exceeds what is available.
pub fn check_memory(target: u64) -> anyhow::Result<()> {
    let need = target.saturating_mul(PEAK_BYTES_PER_PHOTON);
    if let Some(avail) = available_memory() {
        anyhow::ensure!(
            need <= avail,
            "{target} photons need about {:.1} GB while mapping ({} B per photon in the map, {} B at the peak), but only {:.1} GB of memory is available; ask for at most {} photons",
            need as f64 / 1e9,
            PHOTON_SIZE,
            PEAK_BYTES_PER_PHOTON,
            avail as f64 / 1e9,
            avail / PEAK_BYTES_PER_PHOTON
        );
    }
    Ok(())
}

/// The time origin of a map with distant sources: the reference plane of
/// [`distant`](crate::photons::distant), with the sphere it is tangent to.
pub fn time_origin_distant(center: [f32; 3], radius: f32) -> String {
    format!(
        "local sources: t = 0 at emission; distant sources (sun, sky, ground): t = 0 when the plane wavefront from direction w reaches the plane (x - C).w = R, tangent on the source side to the sphere C = ({}, {}, {}), R = {} scene units (the same plane for every photon of that direction, ports included); t = s/c",
        center[0], center[1], center[2], radius
    )
}

/// Traces the photons of `settings` and builds their tree and header.
pub fn build_map(
    scene: &Scene,
    accel: &dyn Intersector,
    settings: &MapSettings,
) -> anyhow::Result<BuiltMap> {
    anyhow::ensure!(
        settings.c.is_finite() && settings.c > 0.0,
        "the speed of light must be a positive number of scene units per second, got {}",
        settings.c
    );
    check_memory(settings.trace.target_stored / settings.trace.shard.map_or(1, |s| s.of as u64))?;
    let meters_per_unit = C_METRES_PER_SECOND / settings.c;
    let emitters = Emitters::with_ports(scene, meters_per_unit, &settings.ports)?;
    let t0 = Instant::now();
    let traced = trace_photons(scene, accel, &emitters, &settings.trace)?;
    let trace_time = t0.elapsed();
    let t1 = Instant::now();
    let photons: Vec<Photon> = traced.photons;
    // A shard keeps emission order: merge-maps builds the tree of them all.
    let shard = settings.trace.shard;
    let tree = if shard.is_some() { PhotonTree::from_tree_order(photons) } else { PhotonTree::build(photons) };
    let build_time = t1.elapsed();
    let header = map_header(scene, &emitters, settings, traced.emitted, tree.len() as u64, traced.stored_flux);
    Ok(BuiltMap {
        header,
        tree,
        trace_time,
        build_time,
    })
}

/// The header of a map of `settings` before the fields derived from its
/// photons are filled in on writing.
pub(crate) fn map_header(scene: &Scene, emitters: &Emitters, settings: &MapSettings, emitted: u64, stored: u64, stored_flux: [f64; 3]) -> TpmHeader {
    let (lo, hi) = scene.bounds().unwrap_or_default();
    TpmHeader {
        version: TPM_VERSION,
        c: settings.c,
        meters_per_unit: C_METRES_PER_SECOND / settings.c,
        emitted,
        stored,
        total_power: emitters.total_power(),
        stored_flux,
        bbox_min: lo.to_array(),
        bbox_max: hi.to_array(),
        s_min: 0.0,
        s_max: 0.0,
        sources: emitters
            .sources()
            .into_iter()
            .map(|e| SourceInfo {
                name: e.name,
                modifier: e.modifier,
                kind: e.kind.to_string(),
                power: e.power,
            })
            .collect(),
        command_line: settings.command_line.clone(),
        seed: settings.trace.seed,
        max_bounces: settings.trace.max_bounces,
        time_origin: match emitters.sphere.filter(|_| !emitters.distant.is_empty()) {
            Some(sp) => time_origin_distant(sp.center.to_array(), sp.radius),
            None => TIME_ORIGIN_LOCAL.to_string(),
        },
        block_size: 0,
        record_size: PHOTON_SIZE as u32,
        created_by: crate::base::progress::software(),
        shard: settings.trace.shard,
        pass: settings.trace.pass,
        paged: None,
        refraction_bounces: scene.bends_light(),
    }
}
