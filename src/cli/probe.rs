//! `slowlight probe map.tpm scene.rad --points pts.txt --times 0..40ns:400
//! -o profile.csv --plot profile.png`: time profiles of irradiance at
//! chosen points, with rise times and decay constants.
//!
//! The point file has lines `x y z nx ny nz [name]` (scene units; the normal
//! faces the side light is measured on). The CSV has one row per bin: the
//! bin centre time in s, then per point the time density of irradiance in
//! W/m²/s (Radiance's luminance weighting of R, G, B). The summary
//! (steady irradiance, arrival, peak, rise times, decay; see
//! [`crate::pipeline::probe`]) is printed and written beside the CSV as
//! `<name>-summary.csv`.
//!
//! `--shard K/N` probes the K-th of N contiguous ranges of the points (each
//! point has its own random stream) and `--pass-of K/P` one progressive
//! pass; both write `OUTPUT[.pass-K-of-P][.shard-K-of-N]`, partial outputs
//! of f64 values that `slowlight merge` joins into the same bytes.

use super::args::fmt_time;
use super::cube::parse_times;
use super::estimate_opts::EstimateOpts;
use crate::base::TimeBins;
use crate::geometry::Backend;
use crate::output::atomic::write_atomic;
use crate::output::plot::{line_plot, Series};
use crate::pipeline::probe::{read_points, ProbePoint};
use crate::pipeline::{ProbeConfig, Profile, ProfileSummary, World};
use crate::scene::parser::LoadOptions;
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Args, Debug)]
pub struct ProbeArgs {
    /// Photon map (.tpm).
    pub map: PathBuf,
    /// Scene files: direct light by shadow rays to its sources (without, the
    /// probes use the map's direct photons).
    #[arg(value_name = "SCENE.rad")]
    pub scene: Vec<PathBuf>,
    /// Point file: lines `x y z nx ny nz [name]`.
    #[arg(long)]
    pub points: PathBuf,
    /// Time bins T0..T1:N, e.g. 0..40ns:400.
    #[arg(long, value_parser = parse_times)]
    pub times: (f64, f64, usize),
    /// Output CSV (time density of irradiance, W/m²/s).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Also plot the profiles to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Photons gathered per point (shared by all bins).
    #[arg(short = 'N', long = "photons", default_value_t = 500)]
    pub n: usize,
    #[command(flatten)]
    pub est: EstimateOpts,
    /// Allow shell `!command` lines in the scene (off by default).
    #[arg(long)]
    pub allow_shell: bool,
    /// Read every `illum` as its alternate material (as mkpmap's and render's flag).
    #[arg(long)]
    pub illum_as_alternate: bool,
    /// Probe only shard K of N (0-based) of the points and write
    /// OUTPUT.shard-K-of-N; `slowlight merge` writes the outputs from all N.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<crate::photons::trace::Shard>,
    #[command(flatten)]
    pub passes: super::render::PassArgs,
}

/// What a probe's partial output records to write the whole job's outputs.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ProbeRecord {
    pub output: PathBuf,
    pub plot: Option<PathBuf>,
    pub bins: TimeBins,
    /// Every point's name, in file order.
    pub names: Vec<String>,
}

fn cell(t: f64) -> String {
    if t.is_finite() { format!("{t:.6e}") } else { "not reached".into() }
}

pub fn run(a: ProbeArgs) -> anyhow::Result<()> {
    let world = match a.scene.is_empty() {
        true => None,
        false => Some(Arc::new(World::load(&a.scene, &LoadOptions { allow_shell: a.allow_shell, illum_as_alternate: a.illum_as_alternate }, Backend::Bvh)?)),
    };
    let renderer = super::render::passes(world, &a.map, a.passes)?;
    let points = read_points(&a.points)?;
    let bins = TimeBins::new(a.times.0, a.times.1, a.times.2).map_err(anyhow::Error::msg)?;
    let estimate = a.est.config(a.n);
    if a.shard.is_none() && a.passes.pass_of.is_none() {
        let results = renderer.probe(&points, &ProbeConfig { bins, estimate, first_point: 0 })?;
        let names: Vec<String> = points.iter().map(|p| p.name.clone()).collect();
        return write_probe_outputs(&names, &bins, &results, &a.output, a.plot.as_deref());
    }
    // A partial output: this shard's points (each with its own stream), this pass.
    let sh = a.shard.unwrap_or(crate::photons::trace::Shard::WHOLE);
    let rows = crate::render::frame::shard_rows(points.len() as u32, sh.index, sh.of);
    let part: &[ProbePoint] = &points[rows.0 as usize..rows.1 as usize];
    let results = renderer.probe(part, &ProbeConfig { bins, estimate: estimate.clone(), first_point: rows.0 as u64 })?;
    let values: Vec<f64> = results.iter().flat_map(|r| r.density.iter().copied().chain([r.summary.steady])).collect();
    let h = &renderer.first().map().header;
    let key = format!(
        "map: c {:e}, emitted {}, seed {}, power {:?}; points {:?}; estimate {:?}; bins {bins:?}; output {:?}, plot {:?}",
        h.c,
        h.emitted,
        h.seed,
        h.total_power,
        points.iter().map(|p| (p.p.to_array(), p.n.to_array())).collect::<Vec<_>>(),
        estimate,
        a.output,
        a.plot
    );
    let record = ProbeRecord { output: a.output.clone(), plot: a.plot.clone(), bins, names: points.iter().map(|p| p.name.clone()).collect() };
    let pass = super::render::pass_part(a.passes.pass_of, key);
    let header = super::render::point_part_header("probe", sh, bins.count as u32 + 1, points.len(), rows, serde_json::to_value(record)?, pass);
    super::render::write_point_part(&a.output, &header, &values, "points")
}

/// Writes the profiles' CSV, the summary CSV beside it and the plot, and
/// prints the summary: what `probe` writes, and `merge` from its partial outputs.
pub fn write_probe_outputs(names: &[String], bins: &TimeBins, results: &[Profile], output: &std::path::Path, plot: Option<&std::path::Path>) -> anyhow::Result<()> {
    anyhow::ensure!(names.len() == results.len(), "{} point names for {} profiles", names.len(), results.len());
    let bins = *bins;
    let profiles: Vec<&Vec<f64>> = results.iter().map(|r| &r.density).collect();
    let summaries: Vec<ProfileSummary> = results.iter().map(|r| r.summary).collect();
    write_atomic(output, |f| {
        write!(f, "time_s")?;
        for name in names {
            write!(f, ",{name} [W/m^2/s]")?;
        }
        writeln!(f)?;
        for b in 0..bins.count {
            write!(f, "{:.6e}", bins.centre(b))?;
            for h in &profiles {
                write!(f, ",{:.6e}", h[b])?;
            }
            writeln!(f)?;
        }
        Ok(())
    })?;
    let stem = output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "profile".into());
    let summary_path = output.with_file_name(format!("{stem}-summary.csv"));
    let header = "point,steady_W/m^2,first_arrival_s,peak_s,rise50_s,rise90_s,rise99_s,decay_time_constant_s";
    write_atomic(&summary_path, |f| {
        writeln!(f, "{header}")?;
        for (name, s) in names.iter().zip(&summaries) {
            writeln!(f, "{},{:.6e},{},{},{},{},{},{}", name, s.steady, cell(s.arrival), cell(s.peak), cell(s.rise[0]), cell(s.rise[1]), cell(s.rise[2]), cell(s.decay))?;
        }
        Ok(())
    })?;
    let ft = |t: f64| if t.is_finite() { fmt_time(t) } else { "—".to_string() };
    println!("{:<14} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}", "point", "steady W/m²", "arrival", "peak", "rise 50%", "rise 90%", "rise 99%", "decay τ");
    for (name, s) in names.iter().zip(&summaries) {
        println!("{:<14} {:>12.5} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}", name, s.steady, ft(s.arrival), ft(s.peak), ft(s.rise[0]), ft(s.rise[1]), ft(s.rise[2]), ft(s.decay));
    }
    let window_end = bins.t0 + bins.dt * bins.count as f64;
    for ((name, h), s) in names.iter().zip(&profiles).zip(&summaries) {
        let integral: f64 = h.iter().sum::<f64>() * bins.dt;
        let s = s.steady;
        if s > 0.0 && (integral / s) < 0.95 {
            eprintln!("probe: note: {name}: the window (to {}) holds {:.0} % of the steady value; extend --times for rise times", fmt_time(window_end), 100.0 * integral / s);
        }
    }
    eprintln!("wrote {} and {}", output.display(), summary_path.display());
    if let Some(plot) = plot {
        let series: Vec<Series> = names
            .iter()
            .zip(&profiles)
            .map(|(name, h)| Series { name: name.clone(), x: (0..bins.count).map(|b| bins.centre(b) * 1e9).collect(), y: h.to_vec() })
            .collect();
        line_plot(plot, &series, "irradiance time profiles", "time (ns)", "irradiance time density (W/m²/s)", 900, 560)?;
        eprintln!("wrote {}", plot.display());
    }
    Ok(())
}
