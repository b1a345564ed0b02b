//! `slowlight merge-maps [-o map.tpm] [-fo+] shards…`: joins the shards of
//! `mkpmap --shard K/N` into the map one process writes, byte for byte.
//! Without `-o` the output is the shards' common name without its
//! `.shard-K-of-N` suffix.

use crate::map::file::write_tpm;
use crate::map::merge::merge_shards;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct MergeMapsArgs {
    /// The shard files, in any order (map.tpm.shard-0-of-4 …).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output map (default: the shards' name without .shard-K-of-N).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Overwrite an existing output (Radiance's -fo+ is accepted too).
    #[arg(long, visible_alias = "fo+")]
    pub force: bool,
}

/// `map.tpm` from `map.tpm.shard-2-of-4`.
fn default_output(shard: &std::path::Path) -> Option<PathBuf> {
    let name = shard.to_str()?;
    let (base, tail) = name.rsplit_once(".shard-")?;
    let (k, n) = tail.split_once("-of-")?;
    (k.parse::<u32>().is_ok() && n.parse::<u32>().is_ok()).then(|| PathBuf::from(base))
}

pub fn run(a: MergeMapsArgs) -> anyhow::Result<()> {
    let output = match a.output {
        Some(o) => o,
        None => default_output(&a.shards[0])
            .with_context(|| format!("merge-maps: {} is not named FILE.shard-K-of-N; give the output with -o", a.shards[0].display()))?,
    };
    if !a.force && output.exists() {
        anyhow::bail!("{}: exists; use --force (or -fo+) to overwrite", output.display());
    }
    let (header, tree) = merge_shards(&a.shards)?;
    write_tpm(&output, &header, &tree, a.force)?;
    eprintln!("merge-maps: joined {} shards: {} photons from {} emitted; wrote {}", a.shards.len(), tree.len(), header.emitted, output.display());
    Ok(())
}
