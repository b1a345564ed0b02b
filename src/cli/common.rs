//! Options shared by several subcommands: scene files, shell permission
//! and the ray-tracing back end.

use crate::geometry::Backend;
use crate::pipeline::World;
use crate::scene::parser::LoadOptions;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Radiance scene files (.rad), read in order as oconv would.
    #[arg(required = true, value_name = "SCENE.rad")]
    pub scene: Vec<PathBuf>,
    /// Allow `!command` lines other than the built-in xform and generators
    /// (genbox, genprism, genblinds, gensky, gendaylit, ...) to run through the
    /// shell (Radiance's behaviour). Off by default.
    #[arg(long)]
    pub allow_shell: bool,
    /// Read every `illum` (mkillum's windows) as its alternate material:
    /// light passes it from the scene's own sources, with its times, instead
    /// of its recorded distribution lighting the room from t = 0 (Radiance's
    /// reading, the default). Give it to mkpmap and to the estimate alike.
    #[arg(long)]
    pub illum_as_alternate: bool,
    /// Ray-tracing back end: `bvh` (built in) or `embree` (needs the `embree` feature).
    #[arg(long, value_enum, default_value_t = Backend::Bvh)]
    pub backend: Backend,
}

impl SceneArgs {
    /// The scene files, loaded and ready to trace.
    pub fn load(&self) -> anyhow::Result<World> {
        World::load(&self.scene, &LoadOptions { allow_shell: self.allow_shell, illum_as_alternate: self.illum_as_alternate }, self.backend)
    }
}
