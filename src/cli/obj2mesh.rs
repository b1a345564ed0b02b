//! `slowlight obj2mesh in.obj out.rtm`: Radiance's obj2mesh without
//! materials (`-a`): the faces of a Wavefront `.obj` as a compiled `.rtm`
//! mesh for the `mesh` primitive (see `output::rtm`).

use crate::output::rtm::write_rtm;
use crate::scene::mesh::parse_obj;
use anyhow::Context;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Obj2meshArgs {
    /// The Wavefront .obj file.
    #[arg(value_name = "IN.obj")]
    input: PathBuf,
    /// The mesh to write.
    #[arg(value_name = "OUT.rtm")]
    output: PathBuf,
}

pub fn run(a: Obj2meshArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.input).with_context(|| format!("{}: cannot read", a.input.display()))?;
    let mesh = parse_obj(&text, &a.input.display().to_string())?;
    if !mesh.names.is_empty() {
        eprintln!("obj2mesh: {} usemtl names ignored: the triangles are void, the mesh primitive's modifier gives their material", mesh.names.len());
    }
    write_rtm(&mesh, &format!("slowlight obj2mesh {}", a.input.display()), &a.output)?;
    eprintln!("obj2mesh: wrote {} ({} faces)", a.output.display(), mesh.faces.len());
    Ok(())
}
