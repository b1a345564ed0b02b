//! `slowlight preview`: a quick steady image with direct light and shadows.

use super::common::{load, SceneArgs};
use super::view_args::ViewArgs;
use crate::output::{write_image, ImageMeta};
use crate::photons::emitter::Emitters;
use crate::render::camera::Camera;
use crate::render::preview::Preview;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PreviewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output image; the format follows the extension (.png, .hdr, .exr).
    #[arg(short = 'o', long, value_name = "FILE")]
    pub output: PathBuf,
    /// Jittered eye rays per pixel.
    #[arg(long, default_value_t = 4)]
    pub spp: u32,
    /// Shadow rays per light source per hit.
    #[arg(long, default_value_t = 16)]
    pub shadow_samples: u32,
    /// PNG exposure multiplier (default: automatic, stated in the output).
    #[arg(long)]
    pub exposure: Option<f32>,
}

pub fn run(a: PreviewArgs) -> anyhow::Result<()> {
    let loaded = load(&a.scene)?;
    let (view, w, h) = a.view.resolve()?;
    let camera = Camera::new(&view, w, h)?;
    // The preview's values are radiance, which does not depend on the unit.
    let emitters = Emitters::from_scene(&loaded.scene, 1.0);
    let p = Preview {
        scene: &loaded.scene,
        accel: loaded.accel.as_ref(),
        emitters: &emitters,
        shading: &loaded.shading,
        shadow_samples: a.shadow_samples,
        spp: a.spp.max(1),
    };
    let pixels = p.render(&camera, w, h);
    let exposure = a.exposure.unwrap_or_else(|| crate::output::tonemap::auto_exposure(&pixels));
    write_image(&a.output, w, h, &pixels, &preview_meta(&view, exposure))?;
    eprintln!("wrote {} ({w}x{h}, radiance in W/sr/m², PNG exposure {exposure:.4})", a.output.display());
    Ok(())
}

pub fn preview_meta(view: &crate::scene::view::View, exposure: f32) -> ImageMeta {
    ImageMeta {
        view: Some(view.to_radiance()),
        exposure,
        attrs: vec![
            ("QUANTITY".into(), "preview (direct light only, steady)".into()),
            ("UNIT".into(), "W/sr/m^2".into()),
        ],
    }
}
