//! The library's entry point. The CLI, the tests, the benches and the demo
//! all go through it:
//!
//! ```no_run
//! use slowlight::pipeline::{FrameConfig, Renderer, World};
//! use slowlight::{geometry::Backend, map::build::MapSettings, map::PhotonMap, scene::parser::LoadOptions};
//! use std::sync::Arc;
//! # fn main() -> anyhow::Result<()> {
//! let world = Arc::new(World::load(&["scene.rad"], &LoadOptions::default(), Backend::Bvh)?);
//! let map = Arc::new(PhotonMap::build(&world, &MapSettings::new(200_000, 299_792_458.0))?);
//! let view = slowlight::scene::view::View::default();
//! let frame = Renderer::new(world, map).frame(&FrameConfig::new(view, 64, 64))?;
//! println!("mean {} {}", frame.mean(), frame.unit());
//! # Ok(()) }
//! ```
//!
//! - [`world`]: [`World`], a scene loaded and ready to trace.
//! - [`config`]: [`EstimateConfig`], the estimator's options, typed, and
//!   their resolution against a map.
//! - [`renderer`]: [`Renderer`], owning a world and a map: frames, cubes,
//!   values at points.
//! - [`passes`]: [`Passes`], progressive passes (one map each) with
//!   shrinking bandwidths, averaged.
//! - [`probe`]: time profiles at points and their summaries.
//!
//! Everything here owns its data (`Arc` where shared), so a Python object,
//! a server or a distributed worker can hold it.

pub mod config;
pub mod passes;
pub mod probe;
pub mod renderer;
pub mod world;

pub use config::{DirectMode, EstimateConfig, QuantityKind, Resolved};
pub use passes::{PassTracer, Passes};
pub use probe::{ProbeConfig, ProbePoint, Profile, ProfileSummary};
pub use renderer::{CubeConfig, CubeResult, Frame, FrameConfig, PointKind, PointTracer, Renderer, LATE_BLOCK};
pub use world::World;

use crate::map::build::{build_map, MapSettings};
use crate::map::file::PhotonMap;

impl PhotonMap {
    /// Traces a photon map of `world` and keeps it in memory; the same
    /// photons and header as `mkpmap` would write with these settings.
    pub fn build(world: &World, settings: &MapSettings) -> anyhow::Result<PhotonMap> {
        let built = build_map(&world.scene, world.accel.as_ref(), settings)?;
        Ok(PhotonMap::in_memory(&built.header, &built.tree)?)
    }
}
