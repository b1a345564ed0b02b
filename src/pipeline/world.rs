//! A loaded scene ready to trace: the parsed description, its shading (how
//! each surface scatters light), and the ray-tracing accelerator over the surfaces
//! light interacts with. It owns all three, so a caller (a Python object, a
//! server, a worker) can keep it in an `Arc`.

use crate::geometry::clip::Antimatter;
use crate::geometry::{self, Backend, Intersector};
use crate::scene::parser::LoadOptions;
use crate::photons::emitter::Emitters;
use crate::render::camera::Camera;
use crate::render::preview::Preview;
use crate::shading::Shading;
use crate::scene::view::View;
use crate::scene::{Rgb, Scene};
use anyhow::Context;
use std::path::Path;

pub struct World {
    pub scene: Scene,
    pub shading: Shading,
    pub accel: Box<dyn Intersector>,
}

impl World {
    /// The shading and the accelerator for a parsed scene.
    pub fn new(scene: Scene, backend: Backend) -> anyhow::Result<World> {
        let shading = Shading::new(&scene);
        // Transparent surfaces (void, antimatter cancelling nothing) are left
        // out: rays pass them. Antimatter that cancels materials is kept for
        // the wrapper that blinds rays inside it.
        let clip = Antimatter::of(&scene);
        let include = |i: usize| !shading.is_transparent(i) || clip.as_ref().is_some_and(|c| c.is_antimatter(i));
        let accel = geometry::build(&scene, &include, backend).context("building the ray-tracing accelerator")?;
        let accel: Box<dyn Intersector> = match clip {
            Some(c) => Box::new(c.wrap(&scene, accel).context("building the antimatter volumes")?),
            None => accel,
        };
        Ok(World { scene, shading, accel })
    }

    /// Reads the scene files in order (as oconv would) and prepares them.
    pub fn load<P: AsRef<Path>>(paths: &[P], opts: &LoadOptions, backend: Backend) -> anyhow::Result<World> {
        World::new(Scene::load(paths, opts)?, backend)
    }

    /// A quick steady picture of `view` with direct light and shadows
    /// (radiance, W/sr/m²): `spp` jittered eye rays per pixel and
    /// `shadow_samples` shadow rays per source per hit.
    pub fn preview(&self, view: &View, width: u32, height: u32, spp: u32, shadow_samples: u32) -> anyhow::Result<Vec<Rgb>> {
        let camera = Camera::new(view, width, height)?;
        // Radiance does not depend on the unit.
        let emitters = Emitters::from_scene(&self.scene, 1.0);
        let p = Preview { scene: &self.scene, accel: self.accel.as_ref(), emitters: &emitters, shading: &self.shading, shadow_samples, spp: spp.max(1) };
        Ok(p.render(&camera, width, height))
    }
}
