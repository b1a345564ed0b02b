//! `slowlight merge parts…`: joins the partial outputs of `render --shard
//! K/N` (frames and cubes, by rows), `probe --shard K/N` and `rtrace
//! --shard K/N -o FILE` (by points),
//! averages those of `--pass-of K/P` (progressive passes, each a file, any
//! of them possibly split in shards), and writes every output the whole job
//! names, byte for byte as one `render` or `probe` would: the automatic
//! exposure, the streak and the time-of-flight images come from the joined
//! image, and the passes are summed in pass order in f64 and divided by P,
//! as one process averaging `-ap p0.tpm,…,pP-1.tpm N` does.
//!
//! `merge --band PARTS…` joins the passes of one shard only into that
//! shard's band (`FIRST_OUTPUT.shard-S-of-N`, the mean for frames and
//! cubes, the passes' f64 sum for probes and rtrace), so that the shards of
//! a many-pass job are merged on many machines at once; `merge BANDS…`
//! then writes the same bytes as one merge of every part.
//!
//! Every part is verified (checksum, lengths); a missing, duplicated or
//! foreign part (another job, size, pass set or version) is refused by
//! name, and nothing is written then. The headers are checked first; the
//! values are then read one file at a time, the passes of one shard after
//! another (memory: the whole image or cube in f32 and one shard's f64 sums).

use super::render::{part_name, write_cube_job, write_frame, CubeRecord, FrameRecord};
use crate::output::partial::{read_partial, read_partial_f64, read_partial_header, write_partial, write_partial_f64, MeanOf, PartialHeader};
use crate::pipeline::passes::mean_profiles;
use crate::pipeline::ProbeConfig;
use crate::render::cube::Cube;
use crate::render::frame::shard_rows;
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The partial outputs, in any order (sheet.png.shard-0-of-4, cube.npy.pass-3-of-16 …).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Join every pass of one shard into its band (FIRST_OUTPUT.shard-S-of-N)
    /// instead of writing the job's outputs; `merge` of all the bands then
    /// writes them.
    #[arg(long)]
    pub band: bool,
}

/// A header without what differs between the parts of one job: the shard,
/// its rows, and for passes the pass index and its own record (N, time
/// scale and exposure of that pass), compared within a pass instead.
fn identity(h: &PartialHeader) -> PartialHeader {
    let pass = h.pass.clone().map(|p| crate::output::partial::PassPart { index: 0, ..p });
    let job = if h.pass.is_some() { serde_json::Value::Null } else { h.job.clone() };
    PartialHeader { index: 0, rows: (0, 0), pass, job, ..h.clone() }
}

pub fn run(a: MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::with_capacity(a.shards.len());
    for p in &a.shards {
        parts.push((p.clone(), read_partial_header(p)?));
    }
    let (first, h0) = (parts[0].0.clone(), parts[0].1.clone());
    let id = identity(&h0);
    let job_name = match h0.kind.as_str() {
        "probe" => "probe",
        "rtrace" => "rtrace",
        _ => "render",
    };
    let passes = h0.pass.as_ref().map_or(1, |p| p.of) as usize;
    let shards = h0.of as usize;
    // With --band, the one shard whose passes are joined.
    let band = if a.band {
        if h0.pass.is_none() || shards < 2 {
            bail!("merge --band: {} is {}, not a pass of a sharded job (--band joins the passes of one shard: --pass-of K/P with --shard S/N)", first.display(), part_name(&h0));
        }
        if let Some((p, h)) = parts.iter().find(|(_, h)| h.index != h0.index) {
            bail!("merge --band: {} is shard {}/{}, {} shard {}/{}: --band joins the passes of one shard", p.display(), h.index, h.of, first.display(), h0.index, h0.of);
        }
        Some(h0.index as usize)
    } else {
        None
    };
    // seen[pass][shard]
    let mut seen: Vec<Vec<Option<usize>>> = vec![vec![None; shards]; passes];
    for (k, (p, h)) in parts.iter().enumerate() {
        if identity(h) != id {
            bail!("{}: {} is not part of the same {job_name} as {}", p.display(), part_name(h), first.display());
        }
        if h.rows != shard_rows(h.height, h.index, h.of) {
            bail!("{}: rows {}..{} are not those of {}", p.display(), h.rows.0, h.rows.1, part_name(h));
        }
        let pass = h.pass.as_ref().map_or(0, |p| p.index) as usize;
        if let Some(q) = seen[pass][h.index as usize].replace(k) {
            bail!("{} and {} are both {}", parts[q].0.display(), p.display(), part_name(h));
        }
    }
    let mut missing = Vec::new();
    for (pass, row) in seen.iter().enumerate() {
        for (shard, s) in row.iter().enumerate() {
            if s.is_none() && band.is_none_or(|b| b == shard) {
                let h = PartialHeader { index: shard as u32, pass: h0.pass.clone().map(|p| crate::output::partial::PassPart { index: pass as u64, ..p }), ..h0.clone() };
                missing.push(part_name(&h));
            }
        }
    }
    if !missing.is_empty() {
        let want = if band.is_some() { passes } else { passes * shards };
        bail!("merge: {} of {} missing (given {} of {want})", missing.join(", "), first.display(), parts.len());
    }
    if let Some(b) = band {
        return write_band(&parts, &seen, b, &first);
    }
    // The shards of one pass share its record.
    for row in &seen {
        let Some(k0) = row[0] else { continue };
        for &k in row.iter().flatten() {
            if parts[k].1.job != parts[k0].1.job {
                bail!("{}: {} is not part of the same {job_name} as {}", parts[k].0.display(), part_name(&parts[k].1), parts[k0].0.display());
            }
        }
    }
    let order: Vec<usize> = seen.iter().flatten().flatten().copied().collect();
    // The record of pass 0 (the first pass's exposure and settings, as one process states them).
    let record = parts[order[0]].1.job.clone();
    let row_len = h0.row_len();
    // Passes in the f64 sums: the parts' own, or those bands already summed.
    let summed = h0.mean_of.as_ref().map_or(passes, |m| m.of as usize);
    match h0.kind.as_str() {
        "frame" | "cube" => {
            let values = if passes == 1 {
                let mut values: Vec<f32> = Vec::with_capacity(h0.height as usize * row_len);
                for &k in &order {
                    values.extend(read_partial(&parts[k].0)?.1);
                }
                values
            } else {
                // Shard by shard, each summed over the passes in pass order:
                // the f64 sums of one shard's rows at a time.
                let p = passes as f64;
                let mut values = vec![0.0f32; h0.height as usize * row_len];
                for shard in 0..shards {
                    let (lo, hi) = shard_rows(h0.height, shard as u32, h0.of);
                    let sum = pass_sum(parts.as_slice(), seen.iter().map(|row| row[shard].unwrap_or(0)), (hi - lo) as usize * row_len)?;
                    let at = lo as usize * row_len;
                    values[at..at + sum.len()].iter_mut().zip(&sum).for_each(|(v, &s)| *v = (s / p) as f32);
                }
                values
            };
            if h0.kind == "frame" {
                let r: FrameRecord = serde_json::from_value(record).with_context(|| format!("{}: the frame's record", first.display()))?;
                let pixels: Vec<[f32; 3]> = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                write_frame(&pixels, h0.width, h0.height, r.meta, r.exposure, &r.outputs)?;
            } else {
                let r: CubeRecord = serde_json::from_value(record).with_context(|| format!("{}: the cube's record", first.display()))?;
                let cube = Cube { width: h0.width, height: h0.height, bins: r.bins, data: values, late_block: r.meta.late_block };
                write_cube_job(&cube, &r.outputs, &r.meta, &r.options)?;
            }
        }
        "probe" => {
            let r: super::probe::ProbeRecord = serde_json::from_value(record).with_context(|| format!("{}: the probe's record", first.display()))?;
            let sum = sum_f64_parts(&parts, &order, h0.height as usize * row_len, row_len)?;
            let sums: Vec<(Vec<f64>, f64)> = sum.chunks_exact(row_len).map(|c| (c[..row_len - 1].to_vec(), c[row_len - 1])).collect();
            let results = mean_profiles(sums, summed, &ProbeConfig::new(r.bins));
            super::probe::write_probe_outputs(&r.names, &r.bins, &results, &r.output, r.plot.as_deref())?;
        }
        "rtrace" => {
            let r: super::rtrace::RtraceRecord = serde_json::from_value(record).with_context(|| format!("{}: the rtrace's record", first.display()))?;
            let sum = sum_f64_parts(&parts, &order, h0.height as usize * row_len, row_len)?;
            let p = summed as f64;
            let means: Vec<f64> = sum.iter().map(|s| s / p).collect();
            super::rtrace::write_values(&r, &means)?;
        }
        k => bail!("{}: unknown kind of partial output '{k}'", first.display()),
    }
    let what = if passes > 1 { format!("{passes} passes of {shards} shard{}", if shards > 1 { "s" } else { "" }) } else { format!("{shards} shards") };
    eprintln!("merge: joined {what} of a {}x{} {}", h0.width, h0.height, h0.kind);
    Ok(())
}

/// Writes shard `band`'s passes (`seen[pass][band]`, all given) joined: the
/// f32 mean (frames, cubes) or the f64 sum in pass order (probes, rtrace),
/// exactly the values a merge of every part computes for those rows, beside
/// the first part as `FIRST_OUTPUT.shard-S-of-N`, with pass 0's record.
fn write_band(parts: &[(PathBuf, PartialHeader)], seen: &[Vec<Option<usize>>], band: usize, first: &std::path::Path) -> anyhow::Result<()> {
    let mine: Vec<usize> = seen.iter().map(|row| row[band]).collect::<Option<_>>().context("merge --band: a pass is missing")?;
    let h0 = &parts[mine[0]].1;
    let pass = h0.pass.as_ref().context("merge --band: not a pass")?;
    let header = PartialHeader { pass: None, mean_of: Some(MeanOf { of: pass.of, key: pass.key.clone() }), ..h0.clone() };
    let sum = pass_sum(parts, mine.iter().copied(), (h0.rows.1 - h0.rows.0) as usize * h0.row_len())?;
    let path = band_path(&parts[mine[0]].0, pass.index, pass.of)?;
    if h0.value_bytes == 8 {
        write_partial_f64(&path, &header, &sum)?;
    } else {
        let p = pass.of as f64;
        let means: Vec<f32> = sum.iter().map(|&s| (s / p) as f32).collect();
        write_partial(&path, &header, &means)?;
    }
    eprintln!("merge: joined {} passes of shard {}/{} ({}) into {}; merge all {} bands to write the outputs", pass.of, h0.index, h0.of, first.display(), path.display(), h0.of);
    Ok(())
}

/// The f64 sum of one shard's passes `picks` (indices into `parts`, in pass
/// order), `len` values, f32 or f64 parts alike.
fn pass_sum(parts: &[(PathBuf, PartialHeader)], picks: impl Iterator<Item = usize>, len: usize) -> anyhow::Result<Vec<f64>> {
    let mut sum = vec![0.0f64; len];
    for k in picks {
        if parts[k].1.value_bytes == 8 {
            sum.iter_mut().zip(&read_partial_f64(&parts[k].0)?.1).for_each(|(s, &x)| *s += x);
        } else {
            sum.iter_mut().zip(&read_partial(&parts[k].0)?.1).for_each(|(s, &x)| *s += x as f64);
        }
    }
    Ok(sum)
}

/// A pass part's path without its `.pass-K-of-P`: the band's.
fn band_path(part: &std::path::Path, index: u64, of: u64) -> anyhow::Result<PathBuf> {
    let name = part.file_name().and_then(|n| n.to_str()).context("merge --band: a part's name is not UTF-8")?;
    let tag = format!(".pass-{index}-of-{of}");
    anyhow::ensure!(name.contains(&tag), "merge --band: {} is pass {index}/{of} but its name lacks `{tag}` (renamed?): cannot name its band", part.display());
    Ok(part.with_file_name(name.replacen(&tag, "", 1)))
}

/// The f64 values of the parts `order` picks (passes in pass order, each
/// shard at its rows), summed in that order as one process sums its passes.
fn sum_f64_parts(parts: &[(PathBuf, PartialHeader)], order: &[usize], len: usize, row_len: usize) -> anyhow::Result<Vec<f64>> {
    let mut sum = vec![0.0f64; len];
    for &k in order {
        let (h, v) = read_partial_f64(&parts[k].0)?;
        let at = h.rows.0 as usize * row_len;
        sum[at..at + v.len()].iter_mut().zip(&v).for_each(|(s, &x)| *s += x);
    }
    Ok(sum)
}
