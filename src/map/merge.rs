//! Joining the shards of a photon map (`mkpmap --shard K/N`) into the map
//! one process would have written, byte for byte: every shard traced its
//! contiguous range of photon indices after the same prepass, so their
//! photons, concatenated in shard order, are the single process's photons
//! before the tree is built.
//!
//! Every input is loaded with its checksums verified. A missing, duplicated
//! or foreign shard (another scene, photon count, seed, version …) is
//! refused by name.

use super::file::{load_shard, PhotonMap, TpmHeader};
use super::kdtree::PhotonTree;
use crate::base::photon::Photon;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

/// The file name shard `index` of `of` is written to for the map `output`.
pub fn shard_path(output: &Path, index: u32, of: u32) -> PathBuf {
    let mut name = output.as_os_str().to_owned();
    name.push(format!(".shard-{index}-of-{of}"));
    PathBuf::from(name)
}

/// The fields every shard of one map shares: the header without what is
/// derived from a shard's own photons.
fn identity(h: &TpmHeader) -> serde_json::Value {
    let mut h = h.clone();
    h.shard = None;
    h.stored = 0;
    h.stored_flux = [0.0; 3];
    (h.bbox_min, h.bbox_max, h.s_min, h.s_max) = ([0.0; 3], [0.0; 3], 0.0, 0.0);
    serde_json::to_value(h).unwrap_or_default()
}

/// The header fields in which `a` and `b` differ, for the message.
fn differences(a: &serde_json::Value, b: &serde_json::Value) -> String {
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else { return String::new() };
    let keys: Vec<&str> = a.iter().filter(|(k, v)| b.get(*k) != Some(v)).map(|(k, _)| k.as_str()).collect();
    keys.join(", ")
}

/// Loads and checks `paths` (in any order) and returns the whole map's
/// header and tree, ready for [`super::write_tpm`].
pub fn merge_shards(paths: &[PathBuf]) -> anyhow::Result<(TpmHeader, PhotonTree)> {
    anyhow::ensure!(!paths.is_empty(), "merge-maps: no shard files given");
    let mut shards: Vec<(&Path, PhotonMap)> = Vec::with_capacity(paths.len());
    for p in paths {
        let m = load_shard(p)?;
        if m.header.shard.is_none() {
            bail!("{}: a whole photon map, not a shard (made without --shard)", p.display());
        }
        shards.push((p, m));
    }
    let (first, head) = (shards[0].0, shards[0].1.header.clone());
    let of = head.shard.map_or(1, |s| s.of);
    let id = identity(&head);
    let mut by_index: Vec<Option<&Path>> = vec![None; of as usize];
    for (p, m) in &shards {
        let sh = m.header.shard.context("checked above")?;
        if sh.of != of {
            bail!("{}: shard {}/{} does not belong with {} (shard {}/{})", p.display(), sh.index, sh.of, first.display(), head.shard.map_or(0, |s| s.index), of);
        }
        let other = identity(&m.header);
        if other != id {
            bail!("{}: shard {}/{} is from another map than {} (they differ in: {})", p.display(), sh.index, of, first.display(), differences(&id, &other));
        }
        if let Some(q) = by_index[sh.index as usize].replace(p) {
            bail!("{} and {} are both shard {}/{}", q.display(), p.display(), sh.index, of);
        }
    }
    let missing: Vec<String> = (0..of).filter(|&k| by_index[k as usize].is_none()).map(|k| format!("{k}/{of}")).collect();
    if !missing.is_empty() {
        bail!("merge-maps: shard{} {} of {} missing (given {} of {of})", if missing.len() > 1 { "s" } else { "" }, missing.join(", "), first.display(), shards.len());
    }
    shards.sort_by_key(|(_, m)| m.header.shard.map_or(0, |s| s.index));
    let total: usize = shards.iter().map(|(_, m)| m.tree.len()).sum();
    let mut photons: Vec<Photon> = Vec::with_capacity(total);
    for (_, m) in &shards {
        photons.extend_from_slice(m.tree.photons());
    }
    let mut header = head;
    header.shard = None;
    Ok((header, PhotonTree::build(photons)))
}
