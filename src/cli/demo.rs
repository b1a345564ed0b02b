//! `slowlight demo`: the built-in Cornell box (units mm), checked and
//! previewed into `slowlight-demo/`. Works from any directory: the scene
//! and view are compiled into the binary.

use super::check::summary;
use super::preview::preview_meta;
use crate::geometry::{self, Backend};
use crate::materials::Response;
use crate::output::write_image;
use crate::photons::emitter::Emitters;
use crate::photons::trace::surface_responses;
use crate::render::camera::Camera;
use crate::render::preview::Preview;
use crate::scene::parser::{parse_str, LoadOptions};
use crate::scene::view::View;
use crate::scene::Scene;
use clap::Args;
use std::path::PathBuf;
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
}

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
    let responses = surface_responses(&scene);
    let include = |i: usize| responses[i] != Response::Transparent;
    let accel = geometry::build(&scene, &include, Backend::Bvh)?;
    let view = cornell_view()?;
    let (w, h) = view.resolution(a.size, a.size, 1.0);
    let camera = Camera::new(&view, w, h)?;
    let emitters = Emitters::from_scene(&scene, 1e-3);
    let preview = Preview { scene: &scene, accel: accel.as_ref(), emitters: &emitters, responses: &responses, shadow_samples: 16, spp: 4 };
    let pixels = preview.render(&camera, w, h);
    let exposure = crate::output::tonemap::auto_exposure(&pixels);
    let meta = preview_meta(&view, exposure);
    let png = a.out.join("preview.png");
    let hdr = a.out.join("preview.hdr");
    write_image(&png, w, h, &pixels, &meta)?;
    write_image(&hdr, w, h, &pixels, &meta)?;
    let t_preview = t1.elapsed();

    println!("== wrote");
    println!("  {}  steady preview, direct light only ({w}x{h}, PNG exposure {exposure:.4})", png.display());
    println!("  {}  same, radiance in W/sr/m² (Radiance RGBE)", hdr.display());
    println!("== timings");
    println!("  check    {:>8.3} s", t_check.as_secs_f64());
    println!("  preview  {:>8.3} s", t_preview.as_secs_f64());
    println!("  total    {:>8.3} s", t0.elapsed().as_secs_f64());
    Ok(())
}
