//! `slowlight info map.tpm`: the photon map's header, with units.

use super::args::fmt_time;
use crate::map::file::load_tpm;
use crate::map::kdtree::SPATIAL_INDEX_BYTES;
use crate::map::PHOTON_SIZE;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Photon map (.tpm).
    pub map: PathBuf,
}

pub fn run(a: InfoArgs) -> anyhow::Result<()> {
    let map = load_tpm(&a.map, true)?;
    let h = &map.header;
    let mpu = h.meters_per_unit;
    let bounces = {
        let mut counts = [0u64; 4];
        for p in map.tree.photons() {
            counts[(p.bounce() as usize).min(3)] += 1;
        }
        counts
    };
    println!("file:               {}", a.map.display());
    println!(
        "format:             slowlight .tpm version {} ({PHOTON_SIZE} B per photon on disk and in memory; the 3D search index of steady and binned estimates adds {SPATIAL_INDEX_BYTES} B in memory per photon it indexes, and the file stores its part of the indirect photons in 4 B each)",
        h.version
    );
    println!("created by:         {}", h.created_by);
    println!("command:            {}", h.command_line);
    println!("speed of light c:   {} scene units/s ({} m per scene unit)", h.c, mpu);
    println!("photons emitted:    {}", h.emitted);
    if h.pass > 0 {
        println!("progressive pass:   {} (photon indices {} to {}; estimate with -ap p0.tpm,…,p{}.tpm N)", h.pass, h.pass * h.emitted, (h.pass + 1) * h.emitted - 1, h.pass);
    }
    println!("photons stored:     {} ({:.1} MB)", h.stored, (h.stored as f64 * PHOTON_SIZE as f64) / 1e6);
    println!(
        "  by bounce:        direct {}, 1 bounce {}, 2 bounces {}, 3 or more {}",
        bounces[0], bounces[1], bounces[2], bounces[3]
    );
    println!("emitted power:      {:.6} {:.6} {:.6} W (R G B)", h.total_power[0], h.total_power[1], h.total_power[2]);
    println!("stored flux:        {:.6} {:.6} {:.6} W (sum over stored photons)", h.stored_flux[0], h.stored_flux[1], h.stored_flux[2]);
    println!(
        "bounding box:       ({}, {}, {}) to ({}, {}, {}) scene units",
        h.bbox_min[0], h.bbox_min[1], h.bbox_min[2], h.bbox_max[0], h.bbox_max[1], h.bbox_max[2]
    );
    println!("path length s:      {} to {} scene units", h.s_min, h.s_max);
    println!("time of flight:     {} to {} ({:.6e} to {:.6e} s)", fmt_time(h.s_min as f64 / h.c), fmt_time(h.s_max as f64 / h.c), h.s_min as f64 / h.c, h.s_max as f64 / h.c);
    println!("time origin:        {}", h.time_origin);
    println!("seed:               {}", h.seed);
    println!("bounce limit:       {}", if h.max_bounces == 0 { "none (Russian roulette)".to_string() } else { h.max_bounces.to_string() });
    println!("sources:            {}", h.sources.len());
    for (i, s) in h.sources.iter().enumerate() {
        println!("  [{i}] {:<20} {:<10} {:<10} {:.6} {:.6} {:.6} W", s.name, s.kind, s.modifier, s.power[0], s.power[1], s.power[2]);
    }
    match map.tree.stored_index_len() {
        Some(n) => println!("3D index:           stored for the {n} indirect photons ({:.1} MB on disk, 4 B each; order verified), read instead of built", n as f64 * 4e-6),
        None => println!("3D index:           not stored (built when a query first needs it)"),
    }
    println!("checksums:          {}", if map.checksums_ok { "OK (every block verified)" } else { "not verified" });
    Ok(())
}
