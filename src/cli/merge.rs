//! `slowlight merge shards…`: joins the partial outputs of `render --shard
//! K/N` (frames and cubes, by rows) and writes every output the whole job
//! names, byte for byte as one `render` would: the automatic exposure,
//! the streak and the time-of-flight images come from the joined image.
//!
//! Every shard is verified (checksum, lengths); a missing, duplicated or
//! foreign shard (another job, size or version) is refused by name, and
//! nothing is written then.

use super::render::{write_cube_job, write_frame, CubeRecord, FrameRecord};
use crate::output::partial::{read_partial, PartialHeader};
use crate::render::cube::Cube;
use crate::render::frame::shard_rows;
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The partial outputs, in any order (sheet.png.shard-0-of-4 …).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

/// A header without what differs between the shards of one job.
fn identity(h: &PartialHeader) -> PartialHeader {
    PartialHeader { index: 0, rows: (0, 0), ..h.clone() }
}

pub fn run(a: MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::with_capacity(a.shards.len());
    for p in &a.shards {
        let (h, v) = read_partial(p)?;
        parts.push((p.clone(), h, v));
    }
    let (first, h0) = (parts[0].0.clone(), parts[0].1.clone());
    let id = identity(&h0);
    let mut seen: Vec<Option<PathBuf>> = vec![None; h0.of as usize];
    for (p, h, _) in &parts {
        if identity(h) != id {
            bail!("{}: shard {}/{} is not part of the same render as {}", p.display(), h.index, h.of, first.display());
        }
        if h.rows != shard_rows(h.height, h.index, h.of) {
            bail!("{}: rows {}..{} are not those of shard {}/{}", p.display(), h.rows.0, h.rows.1, h.index, h.of);
        }
        if let Some(q) = seen[h.index as usize].replace(p.clone()) {
            bail!("{} and {} are both shard {}/{}", q.display(), p.display(), h.index, h.of);
        }
    }
    let missing: Vec<String> = (0..h0.of).filter(|&k| seen[k as usize].is_none()).map(|k| format!("{k}/{}", h0.of)).collect();
    if !missing.is_empty() {
        bail!("merge: shard{} {} of {} missing (given {} of {})", if missing.len() > 1 { "s" } else { "" }, missing.join(", "), first.display(), parts.len(), h0.of);
    }
    parts.sort_by_key(|(_, h, _)| h.index);
    let values: Vec<f32> = parts.iter().flat_map(|(_, _, v)| v.iter().copied()).collect();
    match h0.kind.as_str() {
        "frame" => {
            let r: FrameRecord = serde_json::from_value(h0.job.clone()).with_context(|| format!("{}: the frame's record", first.display()))?;
            let pixels: Vec<[f32; 3]> = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            write_frame(&pixels, h0.width, h0.height, r.meta, r.exposure, &r.outputs)?;
        }
        "cube" => {
            let r: CubeRecord = serde_json::from_value(h0.job.clone()).with_context(|| format!("{}: the cube's record", first.display()))?;
            let cube = Cube { width: h0.width, height: h0.height, bins: r.bins, data: values };
            write_cube_job(&cube, &r.outputs, &r.meta, &r.options)?;
        }
        k => bail!("{}: unknown kind of partial output '{k}'", first.display()),
    }
    eprintln!("merge: joined {} shards of a {}x{} {}", parts.len(), h0.width, h0.height, h0.kind);
    Ok(())
}
