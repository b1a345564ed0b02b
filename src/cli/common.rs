//! Options shared by several subcommands: scene files, shell permission,
//! units and the ray-tracing back end.

use crate::geometry::{self, Backend, Intersector};
use crate::shading::Shading;
use crate::map::estimate::Estimator;
use crate::map::file::{MappedPhotons, PhotonMap};
use crate::render::frame::RenderContext;
use crate::scene::parser::{load_files, LoadOptions};
use crate::scene::Scene;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Radiance scene files (.rad), read in order as oconv would.
    #[arg(required = true, value_name = "SCENE.rad")]
    pub scene: Vec<PathBuf>,
    /// Allow `!command` lines other than the built-in xform, genbox, gensky
    /// and gendaylit to run through the shell (Radiance's behaviour). Off by default.
    #[arg(long)]
    pub allow_shell: bool,
    /// Ray-tracing back end: `bvh` (built in) or `embree` (needs the `embree` feature).
    #[arg(long, default_value = "bvh", value_parser = parse_backend)]
    pub backend: Backend,
}

pub fn parse_backend(s: &str) -> Result<Backend, String> {
    match s {
        "bvh" => Ok(Backend::Bvh),
        "embree" => Ok(Backend::Embree),
        _ => Err(format!("expected 'bvh' or 'embree', found '{s}'")),
    }
}

pub fn load_scene(files: &[PathBuf], allow_shell: bool) -> anyhow::Result<Scene> {
    if let Some(oct) = files.iter().find(|f| f.extension().is_some_and(|e| e == "oct")) {
        anyhow::bail!(
            "{}: octree files cannot be read; pass the .rad files the octree was made from",
            oct.display()
        );
    }
    Ok(load_files(files, &LoadOptions { allow_shell })?)
}

/// The scene with its accelerator over the surfaces that light interacts with.
pub struct Loaded {
    pub scene: Scene,
    pub shading: Shading,
    pub accel: Box<dyn Intersector>,
}

pub fn load(args: &SceneArgs) -> anyhow::Result<Loaded> {
    Loaded::new(load_scene(&args.scene, args.allow_shell)?, args.backend)
}

impl Loaded {
    /// A render context over this scene and `map` with the estimator `r`;
    /// direct light comes from the map until the caller sets `direct`.
    pub fn context<'a>(&'a self, map: &'a PhotonMap, r: &super::estimate_opts::Resolved) -> RenderContext<'a, MappedPhotons> {
        RenderContext {
            scene: &self.scene,
            shading: &self.shading,
            accel: self.accel.as_ref(),
            estimator: Estimator::new(&map.tree, r.settings.clone(), r.filter.clone()),
            direct: None,
        }
    }

    /// The shading and the accelerator for a parsed scene.
    pub fn new(scene: Scene, backend: Backend) -> anyhow::Result<Loaded> {
        let shading = Shading::new(&scene);
        // Transparent surfaces (antimatter, void) are left out: rays pass them.
        let include = |i: usize| !shading.is_transparent(i);
        let accel = geometry::build(&scene, &include, backend).context("building the ray-tracing accelerator")?;
        Ok(Loaded { scene, shading, accel })
    }
}
