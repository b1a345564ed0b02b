//! `slowlight demo`: the built-in Cornell box (units mm), checked and
//! previewed into `slowlight-demo/`. Works from any directory: the scene
//! and view are compiled into the binary.

use super::check::summary;
use super::preview::preview_meta;
use super::render::{render_cube_job, CubeOptions, FrameJob};
use crate::base::TimeBins;
use crate::geometry::Backend;
use crate::map::build::{build_map, MapSettings};
use crate::map::file::{load_tpm, write_tpm};
use crate::output::write_image;
use crate::pipeline::{EstimateConfig, FrameConfig, Passes, Renderer, World};
use crate::scene::parser::{parse_str, LoadOptions};
use crate::scene::view::View;
use crate::scene::Scene;
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

pub const CORNELL_RAD: &str = include_str!("../../examples/cornell/cornell.rad");
pub const CORNELL_VF: &str = include_str!("../../examples/cornell/cornell.vf");

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(short = 'o', long, default_value = "slowlight-demo")]
    pub out: PathBuf,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Photons to store in the demo map.
    #[arg(long, default_value = "1m", value_parser = super::args::parse_count)]
    pub photons: u64,
    /// Photons per estimate.
    #[arg(short = 'N', long, default_value_t = 100)]
    pub bandwidth: usize,
    /// Progressive passes averaged into the cube (each traces its own
    /// photons and shrinks N): one pass leaves late light mottled in
    /// patches a search radius wide; 16 fill the box smoothly, at 16× the
    /// cube's time.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub cube_passes: u64,
}

/// The instants the demo renders: the front leaves the lamp, reaches the
/// box tops, the floor, and fills the box.
const DEMO_TIMES_NS: [f64; 6] = [0.8, 1.2, 1.6, 2.0, 3.0, 5.0];

/// The built-in Cornell box scene.
pub fn cornell_scene() -> anyhow::Result<Scene> {
    Ok(parse_str(CORNELL_RAD, "examples/cornell/cornell.rad", &LoadOptions::default())?)
}

/// The built-in Cornell box view.
pub fn cornell_view() -> anyhow::Result<View> {
    let args: Vec<String> = CORNELL_VF.split_whitespace().skip(1).map(String::from).collect();
    let mut view = View::default();
    let mut i = 0;
    while i < args.len() {
        let n = view.apply_args(&args[i..], "examples/cornell/cornell.vf")?;
        anyhow::ensure!(n > 0, "examples/cornell/cornell.vf: unexpected '{}'", args[i]);
        i += n;
    }
    view.validate()?;
    Ok(view)
}

pub fn run(a: DemoArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    std::fs::create_dir_all(&a.out).map_err(|e| anyhow::anyhow!("{}: cannot create folder: {e}", a.out.display()))?;
    let scene = cornell_scene()?;
    println!("== Cornell box (built in, units mm)\n{}", summary(&scene, 1e-3, "mm"));
    let t_check = t0.elapsed();

    let t1 = Instant::now();
    let world = Arc::new(World::new(scene, Backend::Bvh)?);
    let view = cornell_view()?;
    let (w, h) = view.resolution(a.size, a.size, 1.0);
    let pixels = world.preview(&view, w, h, 4, 16)?;
    let exposure = crate::output::tonemap::auto_exposure(&pixels);
    let meta = preview_meta(&view, exposure);
    let png = a.out.join("preview.png");
    let hdr = a.out.join("preview.hdr");
    write_image(&png, w, h, &pixels, &meta)?;
    write_image(&hdr, w, h, &pixels, &meta)?;
    let t_preview = t1.elapsed();

    // Photons: the map is written next to the images.
    let t2 = Instant::now();
    let mut settings = MapSettings::new(a.photons, 2.99792458e11);
    settings.trace.progress = true;
    settings.command_line = "slowlight demo".into();
    let built = build_map(&world.scene, world.accel.as_ref(), &settings)?;
    let map_path = a.out.join("cornell.tpm");
    write_tpm(&map_path, &built.header, &built.tree, true)?;
    drop(built);
    let t_map = t2.elapsed();
    let map = Arc::new(load_tpm(&map_path, false)?);
    let renderer = Passes::single(Renderer::new(world.clone(), map.clone()));
    let stored = renderer.first().map().tree.len();

    // Steady frame first: it sets the exposure of every transient frame.
    let t3 = Instant::now();
    let estimate = EstimateConfig { n: a.bandwidth, ..EstimateConfig::default() };
    let mut frame_cfg = FrameConfig { estimate, progress: true, ..FrameConfig::new(view.clone(), w, h) };
    // 16 shadow rays: the default 4 leave the penumbrae dithered (docs/estimators.md).
    let steady = renderer.frame(&FrameConfig { shadow_samples: 16, ..frame_cfg.clone() })?;
    let e_steady = steady.auto_exposure();
    let tau = renderer.first().mean_time_of_flight();
    let e_density = e_steady * tau as f32;
    let mut written = vec![(png.clone(), "steady preview, direct light only".to_string()), (hdr.clone(), "same, radiance in W/sr/m² (Radiance RGBE)".to_string())];
    for ext in ["png", "hdr"] {
        let path = a.out.join(format!("steady.{ext}"));
        write_image(&path, w, h, &steady.pixels, &steady.image_meta(e_steady))?;
        written.push((path, "steady frame from the photon map, W/sr/m²".to_string()));
    }
    let t_steady = t3.elapsed();
    let mut t_frames = Vec::new();
    for t_ns in DEMO_TIMES_NS {
        let t4 = Instant::now();
        frame_cfg.time = Some(t_ns * 1e-9);
        let frame = renderer.frame(&frame_cfg)?;
        for ext in ["png", "hdr"] {
            let path = a.out.join(format!("t{:05.2}ns.{ext}", t_ns));
            write_image(&path, w, h, &frame.pixels, &frame.image_meta(e_density))?;
            written.push((path, format!("t = {t_ns} ns, time density of radiance, W/sr/m²/s")));
        }
        t_frames.push((t_ns, t4.elapsed()));
    }

    // The whole response as a cube: contact sheet, animation, peak times.
    let t5 = Instant::now();
    frame_cfg.time = None;
    frame_cfg.estimate.n = 500;
    let cube_job = FrameJob { frame: frame_cfg, exposure: Some(e_density), outputs: vec![a.out.join("sheet.png"), a.out.join("light.gif"), a.out.join("peak.png")], shard: None, pass_of: None };
    let opts = CubeOptions { fps: 24.0, streak: None, tof: None, late_block: crate::pipeline::LATE_BLOCK, direct_side: crate::render::cube::DIRECT_SIDE };
    let bins = TimeBins::new(0.0, 8e-9, 160).map_err(anyhow::Error::msg)?;
    // Pass 0 is the map above; the others are traced in memory in turn.
    settings.trace.progress = false;
    let passes: Vec<u64> = (0..a.cube_passes).collect();
    let cube_passes = Passes::select(Some(world), vec![(map_path.display().to_string(), map)], &passes, Some(settings))?;
    render_cube_job(&cube_passes, &cube_job, bins, &opts)?;
    let sheet = format!("contact sheet, 0 to 8 ns in 160 bins of 50 ps, the mean of {} progressive passes, W/sr/m²/s, same exposure", a.cube_passes);
    for (p, what) in [
        ("sheet.png", sheet.as_str()),
        ("light.gif", "the 160 bins as an animation"),
        ("peak.png", "time of each pixel's peak, ns"),
    ] {
        written.push((a.out.join(p), what.to_string()));
    }
    let t_cube = t5.elapsed();

    println!("== wrote");
    for (p, what) in &written {
        println!("  {:<32} {what}", p.display());
    }
    println!("  {:<32} photon map: {} photons, 28 B each", map_path.display(), stored);
    println!("== exposure");
    println!("  steady PNG exposure {e_steady:.4e}; transient PNGs {e_density:.4e} = steady x mean time of flight {:.3} ns (fixed for all frames)", tau * 1e9);
    println!("== timings");
    println!("  check            {:>8.3} s", t_check.as_secs_f64());
    println!("  preview          {:>8.3} s", t_preview.as_secs_f64());
    println!("  photon map       {:>8.3} s ({} stored photons)", t_map.as_secs_f64(), stored);
    println!("  steady frame     {:>8.3} s", t_steady.as_secs_f64());
    for (t, d) in &t_frames {
        println!("  frame {t:>4.1} ns     {:>8.3} s", d.as_secs_f64());
    }
    println!("  cube 160 bins    {:>8.3} s ({} passes of {} photons)", t_cube.as_secs_f64(), a.cube_passes, a.photons);
    println!("  total            {:>8.3} s", t0.elapsed().as_secs_f64());
    Ok(())
}
