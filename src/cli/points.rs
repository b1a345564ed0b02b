//! `slowlight points map.tpm -o cloud.ply`: the photons as a point cloud
//! coloured by time of flight (viridis), with `time` (s) and flux (W) properties.

use crate::output::colormap::colormap;
use crate::output::ply::{write_ply, PlyVertex};
use crate::map::file::load_tpm;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PointsArgs {
    /// Photon map (.tpm).
    pub map: PathBuf,
    /// Output point cloud (.ply, binary little-endian).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// At most this many points (evenly spaced through the map; default: all).
    #[arg(long, value_parser = super::args::parse_count)]
    pub max: Option<u64>,
    /// Only photons with this many bounces: 0 (direct), 1..3 or 2.. .
    #[arg(long, value_parser = crate::pipeline::config::parse_bounces)]
    pub bounces: Option<(u8, u8)>,
}

pub fn run(a: PointsArgs) -> anyhow::Result<()> {
    let map = load_tpm(&a.map, false)?;
    let range = a.bounces.unwrap_or((0, u8::MAX));
    let selected: Vec<&crate::map::Photon> = map.tree.photons().iter().filter(|p| (range.0..=range.1).contains(&p.bounce())).collect();
    let photons = &selected[..];
    let n_all = photons.len();
    anyhow::ensure!(n_all > 0, "{}: the map holds no photons", a.map.display());
    let stride = a.max.map_or(1, |m| n_all.div_ceil(m.max(1) as usize)).max(1);
    let n = n_all.div_ceil(stride);
    // Colours span the 1st..99th percentile of time so outliers don't flatten the scale.
    let mut s: Vec<f32> = photons.iter().step_by((n_all / 50_000).max(1)).map(|p| p.s()).collect();
    s.sort_by(f32::total_cmp);
    let (lo, hi) = (s[s.len() / 100], s[(s.len() * 99) / 100].max(s[s.len() / 100] + f32::EPSILON));
    let c = map.header.c;
    let comments = vec![
        format!("slowlight photon map {}", a.map.display()),
        "x y z in scene units; time = time of flight in s; flux_r/g/b in W".to_string(),
        format!("colour: viridis over time {:.6e} s to {:.6e} s", lo as f64 / c, hi as f64 / c),
    ];
    let vertices = photons.iter().step_by(stride).map(|&p| {
        let pos = p.pos();
        PlyVertex {
            pos: pos.to_array(),
            rgb: colormap(((p.s() - lo) / (hi - lo)).clamp(0.0, 1.0)),
            time: (p.s() as f64 / c) as f32,
            flux: p.flux(),
        }
    });
    write_ply(&a.output, &comments, n, vertices)?;
    eprintln!("points: wrote {} ({n} points of {n_all}; time {:.3} ns to {:.3} ns mapped to viridis)", a.output.display(), lo as f64 / c * 1e9, hi as f64 / c * 1e9);
    Ok(())
}
