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

use super::args::fmt_time;
use super::cube::parse_times;
use super::estimate_opts::EstimateOpts;
use crate::base::TimeBins;
use crate::geometry::Backend;
use crate::output::atomic::write_atomic;
use crate::output::plot::{line_plot, Series};
use crate::pipeline::probe::read_points;
use crate::pipeline::{Passes, ProbeConfig, ProfileSummary, World};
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
}

fn cell(t: f64) -> String {
    if t.is_finite() { format!("{t:.6e}") } else { "not reached".into() }
}

pub fn run(a: ProbeArgs) -> anyhow::Result<()> {
    let world = match a.scene.is_empty() {
        true => None,
        false => Some(Arc::new(World::load(&a.scene, &LoadOptions { allow_shell: a.allow_shell }, Backend::Bvh)?)),
    };
    let renderer = Passes::new(world, super::render::load_maps(&a.map)?)?;
    let points = read_points(&a.points)?;
    let bins = TimeBins::new(a.times.0, a.times.1, a.times.2).map_err(anyhow::Error::msg)?;
    let cfg = ProbeConfig { bins, estimate: a.est.config(a.n) };
    let results = renderer.probe(&points, &cfg)?;
    let profiles: Vec<&Vec<f64>> = results.iter().map(|r| &r.density).collect();
    let summaries: Vec<ProfileSummary> = results.iter().map(|r| r.summary).collect();
    write_atomic(&a.output, |f| {
        write!(f, "time_s")?;
        for p in &points {
            write!(f, ",{} [W/m^2/s]", p.name)?;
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
    let stem = a.output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "profile".into());
    let summary_path = a.output.with_file_name(format!("{stem}-summary.csv"));
    let header = "point,steady_W/m^2,first_arrival_s,peak_s,rise50_s,rise90_s,rise99_s,decay_time_constant_s";
    write_atomic(&summary_path, |f| {
        writeln!(f, "{header}")?;
        for (p, s) in points.iter().zip(&summaries) {
            writeln!(f, "{},{:.6e},{},{},{},{},{},{}", p.name, s.steady, cell(s.arrival), cell(s.peak), cell(s.rise[0]), cell(s.rise[1]), cell(s.rise[2]), cell(s.decay))?;
        }
        Ok(())
    })?;
    let ft = |t: f64| if t.is_finite() { fmt_time(t) } else { "—".to_string() };
    println!("{:<14} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}", "point", "steady W/m²", "arrival", "peak", "rise 50%", "rise 90%", "rise 99%", "decay τ");
    for (p, s) in points.iter().zip(&summaries) {
        println!("{:<14} {:>12.5} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}", p.name, s.steady, ft(s.arrival), ft(s.peak), ft(s.rise[0]), ft(s.rise[1]), ft(s.rise[2]), ft(s.decay));
    }
    let window_end = bins.t0 + bins.dt * bins.count as f64;
    for (p, h) in points.iter().zip(&profiles) {
        let integral: f64 = h.iter().sum::<f64>() * bins.dt;
        let s = summaries.iter().zip(&points).find(|(_, q)| q.name == p.name).map(|x| x.0.steady).unwrap_or(0.0);
        if s > 0.0 && (integral / s) < 0.95 {
            eprintln!("probe: note: {}: the window (to {}) holds {:.0} % of the steady value; extend --times for rise times", p.name, fmt_time(window_end), 100.0 * integral / s);
        }
    }
    eprintln!("wrote {} and {}", a.output.display(), summary_path.display());
    if let Some(plot) = &a.plot {
        let series: Vec<Series> = points
            .iter()
            .zip(&profiles)
            .map(|(p, h)| Series { name: p.name.clone(), x: (0..bins.count).map(|b| bins.centre(b) * 1e9).collect(), y: h.to_vec() })
            .collect();
        line_plot(plot, &series, "irradiance time profiles", "time (ns)", "irradiance time density (W/m²/s)", 900, 560)?;
        eprintln!("wrote {}", plot.display());
    }
    Ok(())
}
