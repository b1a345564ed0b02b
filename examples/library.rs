//! slowlight used as a library, with nothing from its command line:
//! the Cornell box, a 200k-photon map in memory, a steady frame, a
//! transient cube and a probe, each printed as its mean and unit.
//!
//! `cargo run --release --example library`

use slowlight::base::TimeBins;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{CubeConfig, EstimateConfig, FrameConfig, ProbeConfig, ProbePoint, Renderer, World};
use slowlight::scene::parser::LoadOptions;
use slowlight::scene::view::View;
use glam::Vec3;
use std::path::Path;
use std::sync::Arc;

fn main() -> anyhow::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell");
    let world = Arc::new(World::load(&[dir.join("cornell.rad")], &LoadOptions::default(), Backend::Bvh)?);
    // The box is in millimetres: c in mm/s.
    let map = Arc::new(PhotonMap::build(&world, &MapSettings::new(200_000, 2.99792458e11))?);
    println!("map: {} photons stored, {} B each", map.tree.len(), slowlight::map::PHOTON_SIZE);
    let view = View::from_file(&dir.join("cornell.vf"))?;
    let renderer = Renderer::new(world, map);

    let frame = renderer.frame(&FrameConfig::new(view.clone(), 64, 64))?;
    println!("steady frame 64x64: mean radiance {:.4} {}", frame.mean(), frame.unit());

    let bins = TimeBins::new(0.0, 10e-9, 50).map_err(anyhow::Error::msg)?;
    let cube = renderer.cube(&CubeConfig { exposure: Some(1.0), ..CubeConfig::new(view, 64, 64, bins) })?;
    println!("cube 64x64x50 over 0..10 ns: mean {:.4e} {}", cube.mean(), slowlight::pipeline::CubeResult::UNIT);

    // The middle of the floor (mm), facing up.
    let point = ProbePoint { p: Vec3::new(278.0, 0.5, 280.0), n: Vec3::Y, name: "floor".into() };
    let probe = ProbeConfig { estimate: EstimateConfig { n: 500, ..EstimateConfig::default() }, ..ProbeConfig::new(TimeBins::new(0.0, 20e-9, 200).map_err(anyhow::Error::msg)?) };
    let profile = &renderer.probe(&[point], &probe)?[0];
    let mean = profile.density.iter().sum::<f64>() / profile.density.len() as f64;
    println!(
        "probe at the floor's centre: mean {mean:.4e} W/m^2/s over 0..20 ns, steady {:.4} W/m^2, first light at {:.3} ns",
        profile.summary.steady,
        profile.summary.arrival * 1e9
    );
    Ok(())
}
