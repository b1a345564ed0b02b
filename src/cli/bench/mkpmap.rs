//! `bench mkpmap`: the whole map pipeline in a child process against
//! Radiance's mkpmap, and that child (`bench pipeline`).

use super::*;

#[derive(Args, Debug)]
pub(super) struct MkpmapBenchArgs {
    /// Photons to store (suffixes k and m).
    #[arg(long, default_value = "10m", value_parser = parse_count)]
    pub(super) photons: u64,
    /// Runs of each program; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    #[command(flatten)]
    pub(super) radiance: RadianceOpts,
}

#[derive(Args, Debug)]
pub(super) struct PipelineArgs {
    #[arg(long, value_parser = parse_count)]
    pub(super) photons: u64,
    #[arg(short = 'o', long)]
    pub(super) output: PathBuf,
    /// Scene in millimetres.
    pub(super) scene: PathBuf,
}

/// The child of `bench mkpmap`: prints its figures as JSON.
pub(super) fn run_pipeline(a: PipelineArgs) -> anyhow::Result<()> {
    let times = pipeline(&a.scene, a.photons, &a.output)?;
    println!("{}", serde_json::to_string(&times)?);
    Ok(())
}

/// What the pipeline child reports; seconds per stage.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub(super) struct PipelineTimes {
    pub(super) stored: u64,
    pub(super) emitted: u64,
    pub(super) scene_s: f64,
    pub(super) trace_s: f64,
    pub(super) tree_s: f64,
    pub(super) write_s: f64,
    pub(super) total_s: f64,
    pub(super) file_bytes: u64,
}

/// Scene, trace, kd-tree and file: what `slowlight photons` does.
pub(super) fn pipeline(scene: &Path, photons: u64, output: &Path) -> anyhow::Result<PipelineTimes> {
    let t0 = Instant::now();
    let world = load_cornell(scene)?;
    let scene_s = t0.elapsed().as_secs_f64();
    let settings = MapSettings { command_line: "slowlight bench pipeline".into(), ..MapSettings::new(photons, C_MM) };
    let built = build_map(&world.scene, world.accel.as_ref(), &settings)?;
    let t1 = Instant::now();
    write_tpm(output, &built.header, &built.tree, true)?;
    let write_s = t1.elapsed().as_secs_f64();
    Ok(PipelineTimes {
        stored: built.tree.len() as u64,
        emitted: built.header.emitted,
        scene_s,
        trace_s: built.trace_time.as_secs_f64(),
        tree_s: built.build_time.as_secs_f64(),
        write_s,
        total_s: t0.elapsed().as_secs_f64(),
        file_bytes: file_size(output)?,
    })
}

/// One program's map-building figures.
#[derive(Serialize, Debug)]
pub(super) struct MapRow {
    pub(super) program: String,
    /// Photons stored in the map (Radiance's global map: indirect only).
    pub(super) stored: u64,
    /// Process wall time, seconds.
    pub(super) seconds: f64,
    pub(super) stored_per_s: f64,
    /// Process CPU time (all threads and children), seconds.
    pub(super) cpu_seconds: Option<f64>,
    pub(super) stored_per_cpu_s: Option<f64>,
    pub(super) file_bytes_per_photon: f64,
    pub(super) peak_rss_mb: Option<f64>,
}

impl MapRow {
    fn new(program: String, stored: u64, m: Measured, file_bytes: u64) -> MapRow {
        MapRow {
            program,
            stored,
            seconds: m.seconds,
            stored_per_s: stored as f64 / m.seconds.max(1e-9),
            cpu_seconds: m.cpu_seconds,
            stored_per_cpu_s: m.cpu_seconds.map(|c| stored as f64 / c.max(1e-9)),
            file_bytes_per_photon: file_bytes as f64 / stored.max(1) as f64,
            peak_rss_mb: m.peak_rss_mb,
        }
    }
}

#[derive(Serialize)]
pub(super) struct MkpmapReport {
    pub(super) machine: Machine,
    pub(super) requested: u64,
    pub(super) photon_record_bytes: usize,
    pub(super) slowlight_stages: PipelineTimes,
    pub(super) rows: Vec<MapRow>,
    pub(super) radiance_oconv_s: Option<f64>,
    /// slowlight stored photons per wall-clock second over Radiance's.
    pub(super) ratio: Option<f64>,
    /// The same per CPU second (per core).
    pub(super) ratio_cpu: Option<f64>,
}

pub(super) fn print_map_rows(rows: &[MapRow]) {
    println!(
        "{:<16} {:>12} {:>9} {:>11} {:>9} {:>13} {:>10} {:>12}",
        "program", "stored", "seconds", "M stored/s", "CPU s", "M stored/CPU", "file B/ph", "peak RSS MB"
    );
    for r in rows {
        let opt = |v: Option<f64>, scale: f64| v.map_or("-".to_string(), |v| format!("{:.3}", v * scale));
        println!(
            "{:<16} {:>12} {:>9.3} {:>11.3} {:>9} {:>13} {:>10.2} {:>12}",
            r.program,
            r.stored,
            r.seconds,
            r.stored_per_s / 1e6,
            opt(r.cpu_seconds, 1.0),
            opt(r.stored_per_cpu_s, 1e-6),
            r.file_bytes_per_photon,
            r.peak_rss_mb.map_or("-".to_string(), |m| format!("{m:.1}"))
        );
    }
}

pub(super) fn bench_mkpmap(a: MkpmapBenchArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let radiance = find_radiance(&a.radiance)?;
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let dir = tmp.path();
    let rad_file = write_cornell(dir)?;

    let tpm = dir.join("cornell.tpm");
    let json = dir.join("pipeline.json");
    let (m, stages) = best_of(
        a.repeat,
        |r: &(Measured, PipelineTimes)| r.0.seconds,
        || {
            let mut cmd = slowlight_command(machine.threads)?;
            cmd.args(["bench", "pipeline", "--photons", &a.photons.to_string(), "-o"]).arg(&tpm).arg(&rad_file);
            let m = measure(&mut cmd, "slowlight bench pipeline", &json, &dir.join("pipeline.err"))?;
            let stages: PipelineTimes = serde_json::from_str(&std::fs::read_to_string(&json)?)
                .with_context(|| format!("{}: unexpected output of the pipeline child", json.display()))?;
            // Not needed any more: free the disk space before the next map is written.
            std::fs::remove_file(&tpm).ok();
            Ok((m, stages))
        },
    )?;
    let mut rows = vec![MapRow::new("slowlight".into(), stages.stored, m, stages.file_bytes)];

    let mut oconv_s = None;
    if let Some(rad) = &radiance {
        oconv_s = Some(radiance_octree(rad, dir)?.seconds);
        let gpm = dir.join("cornell.gpm");
        let (m, stored, bytes) = best_of(
            a.repeat,
            |r: &(Measured, u64, u64)| r.0.seconds,
            || {
                let (m, stored) = radiance_mkpmap(rad, dir, a.photons, machine.threads)?;
                Ok((m, stored, file_size(&gpm)?))
            },
        )?;
        rows.push(MapRow::new(rad.version.clone(), stored, m, bytes));
    }
    println!("best of {} runs each", a.repeat);

    print_map_rows(&rows);
    println!(
        "slowlight stages: scene {:.3} s, trace {:.3} s, kd-tree {:.3} s, file and its 3D index {:.3} s; {} B per photon in memory; {} emitted",
        stages.scene_s, stages.trace_s, stages.tree_s, stages.write_s, PHOTON_SIZE, stages.emitted
    );
    if let Some(s) = oconv_s {
        println!("Radiance oconv {s:.3} s (not counted); its global map stores indirect photons only");
    }
    let ratio = rows.get(1).map(|r| rows[0].stored_per_s / r.stored_per_s);
    let ratio_cpu = rows.get(1).and_then(|r| Some(rows[0].stored_per_cpu_s? / r.stored_per_cpu_s?));
    let mut summary = format!(
        "bench mkpmap: slowlight {:.3} M stored photons/s ({} threads)",
        rows[0].stored_per_s / 1e6,
        machine.threads
    );
    if let (Some(r), Some(row)) = (ratio, rows.get(1)) {
        summary +=
            &format!(", Radiance mkpmap {:.3} M/s: slowlight/Radiance {r:.2} (target >= 10)", row.stored_per_s / 1e6);
        if let Some(rc) = ratio_cpu {
            summary += &format!(", per CPU second {rc:.2}");
        }
    }
    println!("{summary}");
    let report = MkpmapReport {
        machine,
        requested: a.photons,
        photon_record_bytes: PHOTON_SIZE,
        slowlight_stages: stages,
        rows,
        radiance_oconv_s: oconv_s,
        ratio,
        ratio_cpu,
    };
    write_json(&a.radiance.json, &report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipeline_writes_a_map_of_the_requested_size() {
        let dir = tempfile::tempdir().unwrap();
        let rad = write_cornell(dir.path()).unwrap();
        let out = dir.path().join("m.tpm");
        let t = pipeline(&rad, 200_000, &out).unwrap();
        // Emission is sized from a 32k-photon prepass, so the count is close, not exact.
        assert!((t.stored as f64 - 200_000.0).abs() < 20_000.0, "{} stored", t.stored);
        // The file is the photon records, the 3D index of the indirect ones
        // (4 B each, about half of them here) and a header of a few kB.
        let records = t.stored * PHOTON_SIZE as u64;
        let extra = t.file_bytes as f64 - records as f64;
        assert!(extra > 1.0 * t.stored as f64 && extra < 3.0 * t.stored as f64 + 65536.0, "{} bytes", t.file_bytes);
        assert!(t.total_s >= t.trace_s + t.tree_s + t.write_s);
    }
}
