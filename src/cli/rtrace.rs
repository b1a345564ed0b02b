//! `slowlight rtrace` in Radiance's form: values at points or along rays.
//!
//! `rtrace -h -I -ap map.tpm N [T] scene.rad < points.txt`
//!
//! With `-I`, each input line `x y z nx ny nz` is a point on a surface with
//! that normal and the output line `R G B` is its irradiance estimate:
//! W/m² for `steady`, `step` and `pulse`, W/m²/s for `density`. Without
//! `-I`, each line `ox oy oz dx dy dz` is a ray and the output is the
//! radiance it sees (W/sr/m², or W/sr/m²/s with a time). `-h` drops the header.
//! Each input has its own random stream (its index among the inputs), so
//! `--shard K/N` (the K-th of N contiguous ranges of the inputs) and
//! `--pass-of K/P` (one progressive pass) give shares of the same values:
//! both write `-o FILE` as a partial output (`FILE[.pass-K-of-P][.shard-K-of-N]`,
//! f64 values) and `slowlight merge` writes FILE from all of them, the same
//! bytes as one `rtrace … -o FILE`. `-o` alone writes the output there
//! (atomically) instead of to standard output.

use super::args::parse_time;
use super::common::SceneArgs;
use super::estimate_opts::{apply_flag, Ambient, ESTIMATE_FLAGS};
use crate::pipeline::{EstimateConfig, PointKind};
use anyhow::{bail, Context};
use clap::Args;
use glam::Vec3;
use crate::output::atomic::write_atomic;
use std::io::{BufRead, Write};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RtraceArgs {
    /// Radiance rtrace arguments, e.g. `-h -I -ap map.tpm 200 scene.rad`.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
    pub args: Vec<String>,
}

pub struct RtraceJob {
    pub map: PathBuf,
    pub time: Option<f64>,
    pub header: bool,
    pub irradiance: bool,
    pub est: EstimateConfig,
    pub scene: SceneArgs,
    /// `--passes P` or `--pass-of K/P`.
    pub passes: super::render::PassArgs,
    /// `--shard K/N`: only that range of the inputs.
    pub shard: Option<crate::photons::trace::Shard>,
    /// `-o FILE`: the output file (the whole job's, for partial outputs).
    pub output: Option<PathBuf>,
}

/// What an rtrace partial output records to write the whole job's output.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct RtraceRecord {
    pub output: PathBuf,
    /// The header's lines as one process writes them (none with `-h`).
    pub header: Vec<String>,
}

pub fn parse_rtrace(args: &[String]) -> anyhow::Result<RtraceJob> {
    let mut job = RtraceJob {
        map: PathBuf::new(),
        time: None,
        header: true,
        irradiance: false,
        est: EstimateConfig { n: 50, ..EstimateConfig::default() },
        scene: SceneArgs { scene: Vec::new(), allow_shell: false, illum_as_alternate: false, backend: crate::geometry::Backend::Bvh },
        passes: Default::default(),
        shard: None,
        output: None,
    };
    let mut have_map = false;
    let mut ambient = Ambient::default();
    let mut i = 0;
    let need = |i: usize, opt: &str, what: &str| -> anyhow::Result<String> {
        args.get(i).cloned().with_context(|| format!("rtrace: {opt} needs {what}"))
    };
    while i < args.len() {
        let a = args[i].as_str();
        let consumed = job.passes.apply(args, i, "rtrace")?;
        if consumed > 0 {
            i += consumed;
            continue;
        }
        match a {
            "-ap" => {
                job.map = PathBuf::from(need(i + 1, a, "a photon map file and a bandwidth")?);
                let bw = need(i + 2, a, "a bandwidth (photons per estimate) after the file")?;
                job.est.n = bw.parse().map_err(|_| anyhow::anyhow!("rtrace: -ap: expected a bandwidth (photons per estimate), found '{bw}'"))?;
                have_map = true;
                i += 3;
                if let Some(t) = args.get(i).and_then(|s| parse_time(s).ok()) {
                    job.time = Some(t);
                    i += 1;
                }
            }
            "-h" | "-h-" => {
                job.header = false;
                i += 1;
            }
            "-h+" => {
                job.header = true;
                i += 1;
            }
            "-I" | "-I+" | "-i" | "-i+" => {
                job.irradiance = true;
                i += 1;
            }
            "-I-" | "-i-" => {
                job.irradiance = false;
                i += 1;
            }
            "-am" => {
                let v = need(i + 1, a, "a maximum search radius")?;
                job.est.max_radius = v.parse().map_err(|_| anyhow::anyhow!("rtrace: -am needs a radius in scene units, found '{v}'"))?;
                i += 2;
            }
            _ if ESTIMATE_FLAGS.contains(&a) => {
                apply_flag(&mut job.est, a, &need(i + 1, a, "a value")?, "rtrace")?;
                i += 2;
            }
            "--shard" => {
                let v = need(i + 1, a, "K/N (shard K of N, 0-based)")?;
                job.shard = Some(v.parse().map_err(|e| anyhow::anyhow!("rtrace: --shard: {e}"))?);
                i += 2;
            }
            "-o" => {
                job.output = Some(PathBuf::from(need(i + 1, a, "an output file")?));
                i += 2;
            }
            "--allow-shell" => {
                job.scene.allow_shell = true;
                i += 1;
            }
            "--illum-as-alternate" => {
                job.scene.illum_as_alternate = true;
                i += 1;
            }
            "--shadow-pilots" => {
                job.est.shadow_pilots = true;
                i += 1;
            }
            "-ab" | "-ad" => {
                ambient.set(a, need(i + 1, a, "a number")?);
                i += 2;
            }
            "-aa" | "-ar" | "-as" | "-av" | "-aw" | "-lw" | "-lr" | "-dj" | "-ds" | "-dt" | "-dc" | "-dr" | "-dp" | "-ss" | "-st" | "-n" => {
                eprintln!("rtrace: note: {a} {} ignored (slowlight takes all light from the photon map)", args.get(i + 1).map_or("", |s| s));
                i += 2;
            }
            "-w" | "-w+" | "-w-" | "-u" | "-u+" | "-u-" | "-ov" | "-fa" | "-faa" => i += 1,
            _ if a.starts_with('-') && a.len() > 1 => bail!("rtrace: unknown option '{a}'"),
            _ => {
                job.scene.scene.push(PathBuf::from(a));
                i += 1;
            }
        }
    }
    ambient.apply(&mut job.est, "rtrace")?;
    anyhow::ensure!(
        job.output.is_some() || (job.passes.pass_of.is_none() && job.shard.is_none()),
        "rtrace: --pass-of and --shard write a partial output: give -o FILE, the file `slowlight merge` then writes the values to"
    );
    anyhow::ensure!(have_map, "rtrace: no photon map; give -ap map.tpm N [T]");
    anyhow::ensure!(!job.scene.scene.is_empty(), "rtrace: no scene files given");
    Ok(job)
}

/// Parses `x y z nx ny nz` (or a ray) from one input line.
fn parse_line(line: &str, lineno: usize) -> anyhow::Result<Option<(Vec3, Vec3)>> {
    let t = line.trim();
    if t.is_empty() || t.starts_with('#') {
        return Ok(None);
    }
    let mut v = [0.0f32; 6];
    let mut it = t.split_whitespace();
    for (k, slot) in v.iter_mut().enumerate() {
        let tok = it.next().with_context(|| format!("standard input:{lineno}: expected 6 numbers (x y z nx ny nz), found {k}"))?;
        *slot = tok.parse::<f32>().ok().filter(|x| x.is_finite()).with_context(|| format!("standard input:{lineno}: '{tok}' is not a finite number"))?;
    }
    let d = Vec3::new(v[3], v[4], v[5]);
    anyhow::ensure!(d.length_squared() > 0.0, "standard input:{lineno}: the direction (normal) is zero");
    Ok(Some((Vec3::new(v[0], v[1], v[2]), d.normalize())))
}

pub fn run(a: RtraceArgs) -> anyhow::Result<()> {
    if super::usage::asked(&a.args, super::usage::RTRACE) {
        return Ok(());
    }
    let job = parse_rtrace(&a.args)?;
    let renderer = super::render::renderer(&job.scene, &job.map, job.passes)?;
    let kind = if job.irradiance { PointKind::Irradiance } else { PointKind::Radiance };
    let header = if job.header { header_lines(&renderer, &job, kind)? } else { Vec::new() };
    if job.shard.is_some() || job.passes.pass_of.is_some() {
        return write_part(&renderer, &job, kind, header);
    }
    let emit = |out: &mut dyn Write| -> anyhow::Result<()> {
        for line in &header {
            writeln!(out, "{line}")?;
        }
        if renderer.traces() {
            // Passes traced in turn: every input first, then pass by pass.
            for v in renderer.values(&read_inputs()?, 0, &job.est, job.time, kind)? {
                writeln!(out, "{}", value_line(v))?;
            }
            return Ok(());
        }
        let tracer = renderer.points(&job.est, job.time, kind)?;
        let lines = input_lines();
        let (mut lineno, mut index) = (0usize, 0u64);
        // Each batch is every line already waiting (at most BATCH), computed
        // on all threads; a lone line is answered at once.
        while let Ok(first) = lines.recv() {
            let mut batch = Vec::new();
            let mut failure = None;
            for line in std::iter::once(first).chain(std::iter::from_fn(|| lines.try_recv().ok()).take(BATCH - 1)) {
                lineno += 1;
                match line.context("reading standard input").and_then(|l| parse_line(&l, lineno)) {
                    Ok(Some((p, d))) => {
                        batch.push((index, p, d));
                        index += 1;
                    }
                    Ok(None) => {}
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                }
            }
            let values = tracer.values(&batch);
            // A damaged block of a map read in place stops the output before the batch it spoiled.
            renderer.damage()?;
            for v in values {
                writeln!(out, "{}", value_line(v))?;
            }
            if let Some(e) = failure {
                return Err(e);
            }
            out.flush()?;
        }
        Ok(())
    };
    match &job.output {
        Some(path) => {
            let mut failure = None;
            let written = write_atomic(path, |w| {
                emit(w).map_err(|e| {
                    let io = std::io::Error::other(e.to_string());
                    failure = Some(e);
                    io
                })
            });
            match failure {
                Some(e) => Err(e),
                None => Ok(written?),
            }
        }
        None => {
            let stdout = std::io::stdout();
            let mut out = std::io::BufWriter::new(stdout.lock());
            let r = emit(&mut out);
            out.flush()?;
            r
        }
    }
}

/// One output line: R G B.
fn value_line(v: [f32; 3]) -> String {
    format!("{:e}\t{:e}\t{:e}", v[0], v[1], v[2])
}

/// Input lines per batch of [`PassTracer::values`](crate::pipeline::PassTracer::values).
const BATCH: usize = 1024;

/// Standard input's lines, read on a thread of their own so that a batch
/// can take the lines already waiting without blocking for more.
fn input_lines() -> std::sync::mpsc::Receiver<std::io::Result<String>> {
    let (tx, rx) = std::sync::mpsc::sync_channel(BATCH);
    std::thread::spawn(move || {
        for line in std::io::stdin().lock().lines() {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Every input point or ray from standard input.
fn read_inputs() -> anyhow::Result<Vec<(Vec3, Vec3)>> {
    let mut inputs = Vec::new();
    for (k, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.context("reading standard input")?;
        inputs.extend(parse_line(&line, k + 1)?);
    }
    Ok(inputs)
}

/// The header one process writes: the passes line states the whole job's
/// passes also for one pass of them (`--pass-of K/P`).
fn header_lines(renderer: &crate::pipeline::passes::Passes, job: &RtraceJob, kind: PointKind) -> anyhow::Result<Vec<String>> {
    let first = renderer.first_tracer(&job.est, job.time, kind)?;
    let mut lines = vec!["#?RADIANCE".to_string(), format!("SOFTWARE={}", crate::base::progress::software()), format!("QUANTITY={}", first.resolved.quantity.name())];
    let passes = match job.passes.pass_of {
        Some(k) if k.of > 1 => Some(crate::pipeline::passes::describe_passes(&job.est, 0, k.of - 1, k.of as usize)),
        Some(_) => None,
        None => (!renderer.is_plain()).then(|| renderer.describe(&job.est)),
    };
    if let Some(p) = passes {
        lines.push(format!("PASSES={p}"));
    }
    lines.push(format!("UNIT={}", first.unit()));
    lines.push(format!("FINAL_GATHER={}", first.resolved.gather_note()));
    if let Some(t) = job.time {
        lines.push(format!("TIME={t:e} s"));
    }
    lines.push("FORMAT=ascii\n".to_string());
    Ok(lines)
}

/// This shard's inputs, this pass: a partial output of f64 values (3 per input).
fn write_part(renderer: &crate::pipeline::passes::Passes, job: &RtraceJob, kind: PointKind, header: Vec<String>) -> anyhow::Result<()> {
    let Some(output) = job.output.clone() else { bail!("rtrace: a partial output needs -o FILE") };
    let inputs = read_inputs()?;
    let sh = job.shard.unwrap_or(crate::photons::trace::Shard::WHOLE);
    let rows = crate::render::frame::shard_rows(inputs.len() as u32, sh.index, sh.of);
    let part = &inputs[rows.0 as usize..rows.1 as usize];
    let values: Vec<f64> = renderer.values(part, rows.0 as u64, &job.est, job.time, kind)?.iter().flat_map(|v| v.map(f64::from)).collect();
    let h = &renderer.first().map().header;
    let key = format!(
        "map: c {:e}, emitted {}, seed {}, power {:?}; inputs {:?}; estimate {:?}; time {:?}; kind {kind:?}; output {output:?}; header {}",
        h.c,
        h.emitted,
        h.seed,
        h.total_power,
        inputs.iter().map(|(p, d)| (p.to_array(), d.to_array())).collect::<Vec<_>>(),
        job.est,
        job.time,
        job.header
    );
    let record = RtraceRecord { output: output.clone(), header };
    let pass = super::render::pass_part(job.passes.pass_of, key);
    let part_header = super::render::point_part_header("rtrace", sh, 3, inputs.len(), rows, serde_json::to_value(record)?, pass);
    super::render::write_point_part(&output, &part_header, &values, "inputs")
}

/// Writes the output of an rtrace job from its values' pass means (merge).
pub fn write_values(record: &RtraceRecord, means: &[f64]) -> anyhow::Result<()> {
    write_atomic(&record.output, |w| {
        for line in &record.header {
            writeln!(w, "{line}")?;
        }
        for v in means.chunks_exact(3) {
            writeln!(w, "{}", value_line([v[0] as f32, v[1] as f32, v[2] as f32]))?;
        }
        Ok(())
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_rtrace_line_parses() {
        let args: Vec<String> = "-h -I -ap map.tpm 200 5ns scene.rad".split_whitespace().map(String::from).collect();
        let j = parse_rtrace(&args).unwrap();
        assert!(!j.header && j.irradiance && !j.est.shadow_pilots);
        assert_eq!((j.est.n, j.time), (200, Some(5e-9)));
        let args: Vec<String> = "-I -ap map.tpm 200 --shadow-pilots scene.rad".split_whitespace().map(String::from).collect();
        assert!(parse_rtrace(&args).unwrap().est.shadow_pilots);
    }

    #[test]
    fn bad_partial_options_are_clear_errors() {
        let parse = |line: &str| parse_rtrace(&line.split_whitespace().map(String::from).collect::<Vec<_>>()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(parse("-I -ap m.tpm 50 --shard 2/2 -o v.txt s.rad").contains("rtrace: --shard: a shard is K/N"));
        assert!(parse("-I -ap m.tpm 50 --shard half -o v.txt s.rad").contains("rtrace: --shard"));
        assert!(parse("-I -ap m.tpm 50 s.rad -o").contains("rtrace: -o needs an output file"));
        assert!(parse("-I -ap m.tpm 50 --pass-of 1/3 s.rad").contains("give -o FILE"));
    }

    #[test]
    fn bad_points_are_reported_with_line() {
        assert!(parse_line("1 2 3 0 0 1", 1).unwrap().is_some());
        assert!(parse_line("# comment", 1).unwrap().is_none());
        let e = parse_line("1 2 3 0 0", 7).unwrap_err().to_string();
        assert!(e.contains(":7:") && e.contains("6 numbers"), "{e}");
        let e = parse_line("1 2 x 0 0 1", 3).unwrap_err().to_string();
        assert!(e.contains("'x'"), "{e}");
        assert!(parse_line("1 2 3 0 0 0", 1).is_err());
    }
}
