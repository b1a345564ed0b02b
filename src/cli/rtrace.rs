//! `slowlight rtrace` in Radiance's form: values at points or along rays.
//!
//! `rtrace -h -I -ap map.tpm N [T] scene.rad < points.txt`
//!
//! With `-I`, each input line `x y z nx ny nz` is a point on a surface with
//! that normal and the output line `R G B` is its irradiance estimate:
//! W/m² for `steady`, `step` and `pulse`, W/m²/s for `density`. Without
//! `-I`, each line `ox oy oz dx dy dz` is a ray and the output is the
//! radiance it sees (W/sr/m², or W/sr/m²/s with a time). `-h` drops the header.

use super::args::parse_time;
use super::common::SceneArgs;
use super::estimate_opts::{apply_flag, Ambient, ESTIMATE_FLAGS};
use crate::pipeline::{EstimateConfig, PointKind};
use anyhow::{bail, Context};
use clap::Args;
use glam::Vec3;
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
    /// `--passes P` (`--pass-of` is for commands with partial outputs).
    pub passes: super::render::PassArgs,
}

pub fn parse_rtrace(args: &[String]) -> anyhow::Result<RtraceJob> {
    let mut job = RtraceJob {
        map: PathBuf::new(),
        time: None,
        header: true,
        irradiance: false,
        est: EstimateConfig { n: 50, ..EstimateConfig::default() },
        scene: SceneArgs { scene: Vec::new(), allow_shell: false, backend: crate::geometry::Backend::Bvh },
        passes: Default::default(),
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
            "--allow-shell" => {
                job.scene.allow_shell = true;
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
    anyhow::ensure!(job.passes.pass_of.is_none(), "rtrace: --pass-of is for render, rpict and probe, which write partial outputs; give rtrace the passes with --passes P or -ap p0.tpm,p1.tpm,… N");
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
    let job = parse_rtrace(&a.args)?;
    let renderer = super::render::renderer(&job.scene, &job.map, job.passes)?;
    let kind = if job.irradiance { PointKind::Irradiance } else { PointKind::Radiance };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    if job.header {
        let first = renderer.first_tracer(&job.est, job.time, kind)?;
        writeln!(out, "#?RADIANCE")?;
        writeln!(out, "SOFTWARE={}", crate::base::progress::software())?;
        writeln!(out, "QUANTITY={}", first.resolved.quantity.name())?;
        if !renderer.is_plain() {
            writeln!(out, "PASSES={}", renderer.describe(&job.est))?;
        }
        writeln!(out, "UNIT={}", first.unit())?;
        writeln!(out, "FINAL_GATHER={}", first.resolved.gather_note())?;
        if let Some(t) = job.time {
            writeln!(out, "TIME={t:e} s")?;
        }
        writeln!(out, "FORMAT=ascii\n")?;
    }
    if renderer.traces() {
        // Passes traced in turn: every input first, then pass by pass.
        let mut inputs = Vec::new();
        for (k, line) in std::io::stdin().lock().lines().enumerate() {
            let line = line.context("reading standard input")?;
            inputs.extend(parse_line(&line, k + 1)?);
        }
        for v in renderer.values(&inputs, &job.est, job.time, kind)? {
            writeln!(out, "{:e}\t{:e}\t{:e}", v[0], v[1], v[2])?;
        }
        out.flush()?;
        return Ok(());
    }
    let mut tracer = renderer.points(&job.est, job.time, kind)?;
    for (k, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.context("reading standard input")?;
        let Some((p, d)) = parse_line(&line, k + 1)? else { continue };
        let v = tracer.value(p, d);
        // A damaged block of a map read in place stops the output before the value it spoiled.
        if let Err(e) = renderer.damage() {
            out.flush()?;
            return Err(e);
        }
        writeln!(out, "{:e}\t{:e}\t{:e}", v[0], v[1], v[2])?;
    }
    out.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_rtrace_line_parses() {
        let args: Vec<String> = "-h -I -ap map.tpm 200 5ns scene.rad".split_whitespace().map(String::from).collect();
        let j = parse_rtrace(&args).unwrap();
        assert!(!j.header && j.irradiance);
        assert_eq!((j.est.n, j.time), (200, Some(5e-9)));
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
