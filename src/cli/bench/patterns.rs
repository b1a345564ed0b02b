//! `bench patterns`: photon tracing in the Cornell box with every material
//! (the lamp too) modified by a `colorfunc` from a `.cal` file, against the
//! same box with plain materials, in the same run: trace seconds per
//! emitted photon and the ratio. `--photons N` (stored, default 1m),
//! `--repeat N` keeps the fastest.

use super::*;

#[derive(Args, Debug)]
pub(super) struct PatternsBenchArgs {
    /// Photons to store per run (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    pub(super) photons: u64,
    /// Runs of each measurement; the fastest is kept.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    #[arg(long)]
    json: Option<PathBuf>,
}

/// A colour pattern of the kind real scenes use: noise and trigonometry in
/// the surface's coordinates, through a user function.
const PATTERN_CAL: &str = "grain(x) = .85 + .15*noise3(x*.02, Py*.02, Pz*.02);\n\
    pr = grain(Px); pg = grain(Px + 7)*(.9 + .1*sin(Pz*.05)); pb = .8 + .2*frac(Px*.01 + Py*.013);\n";

#[derive(Serialize)]
struct PatternsResult {
    machine: Machine,
    photons_emitted: [u64; 2],
    seconds_per_emitted_photon: [f64; 2],
    ratio: f64,
}

pub(super) fn bench_patterns(a: PatternsBenchArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let dir = tempfile::tempdir()?;
    let plain = write_cornell(dir.path())?;
    std::fs::write(dir.path().join("benchpat.cal"), PATTERN_CAL)?;
    let patterned = dir.path().join("patterned.rad");
    let mut text = String::from("void colorfunc pat 4 pr pg pb benchpat.cal\n0\n0\n");
    for line in CORNELL_RAD.lines() {
        text.push_str(&line.strip_prefix("void ").map_or(line.to_string(), |rest| format!("pat {rest}")));
        text.push('\n');
    }
    std::fs::write(&patterned, text)?;
    let mut per = [0.0f64; 2];
    let mut emitted = [0u64; 2];
    for (k, path) in [&plain, &patterned].into_iter().enumerate() {
        let world = load_cornell(path)?;
        let settings = MapSettings { command_line: "slowlight bench patterns".into(), ..MapSettings::new(a.photons, C_MM) };
        let built = best_of(a.repeat, |b: &crate::map::build::BuiltMap| b.trace_time.as_secs_f64(), || build_map(&world.scene, world.accel.as_ref(), &settings))?;
        emitted[k] = built.header.emitted;
        per[k] = built.trace_time.as_secs_f64() / emitted[k].max(1) as f64;
    }
    let ratio = per[1] / per[0];
    println!("{:<34} {:>14} {:>16}", "scene", "emitted", "trace ns/photon");
    for (k, name) in ["Cornell box, plain materials", "every material colorfunc-patterned"].iter().enumerate() {
        println!("{:<34} {:>14} {:>16.1}", name, emitted[k], per[k] * 1e9);
    }
    println!("patterned / plain: {ratio:.2}x per emitted photon (target: at most 1.5x)");
    write_json(&a.json, &PatternsResult { machine, photons_emitted: emitted, seconds_per_emitted_photon: per, ratio })
}
