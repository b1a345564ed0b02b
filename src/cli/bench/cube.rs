//! `bench cube`: the one-pass cube against one frame at the same size and N.

use super::*;

#[derive(Args, Debug)]
pub(super) struct CubeBenchArgs {
    /// Photons in the map (suffixes k and m).
    #[arg(long, default_value = "2m", value_parser = parse_count)]
    pub(super) photons: u64,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 256)]
    pub(super) size: u32,
    /// Photons per estimate, the same for the frame and the cube.
    #[arg(short = 'N', default_value_t = 100)]
    pub(super) n: usize,
    /// Bins of the cube over 0..15 ns.
    #[arg(long, default_value_t = 300)]
    pub(super) bins: usize,
    /// Runs of each; the fastest is kept.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    /// Also write the results as JSON.
    #[arg(long)]
    pub(super) json: Option<PathBuf>,
}

/// `bench cube`: a `density` frame at 5 ns and a T-bin cube over 0..15 ns,
/// both at the same size and N, on the built-in Cornell box.
pub(super) fn bench_cube(a: CubeBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.size > 0 && a.size <= 4096, "--size must be between 1 and 4096 pixels");
    let machine = Machine::now();
    machine.print();
    let world = World::new(super::super::demo::cornell_scene()?, Backend::Bvh)?;
    let settings = MapSettings { command_line: "slowlight bench cube".into(), ..MapSettings::new(a.photons, C_MM) };
    let built = build_map(&world.scene, world.accel.as_ref(), &settings)?;
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let tpm = tmp.path().join("cornell.tpm");
    write_tpm(&tpm, &built.header, &built.tree, true)?;
    let renderer = Renderer::new(Arc::new(world), Arc::new(load_tpm(&tpm, false)?));
    let map = renderer.map();
    let view = cornell_view()?;
    let (w, h) = view.resolution(a.size, a.size, 1.0);
    let camera = Camera::new(&view, w, h)?;
    let estimate = EstimateConfig { n: a.n, ..EstimateConfig::default() };
    let job = FrameConfig { time: Some(5e-9), estimate: estimate.clone(), ..FrameConfig::new(view, w, h) };
    let (_, frame_s, _) = best_of(a.repeat, |t: &(_, f64, _)| t.1, || timed(|| renderer.frame(&job)))?;
    // The cube's own operation: one 3D gather per pixel binned, direct light from photons, plain bins.
    let steady = EstimateConfig { direct: DirectMode::Photons, ..estimate.as_steady() };
    let (ctx, _) = renderer.cube_context(&steady, 0)?;
    let bins = crate::base::TimeBins::new(0.0, 15e-9, a.bins).map_err(anyhow::Error::msg)?;
    let settings = CubeSettings::new(bins, 0.0);
    let (_, cube_s, _) = best_of(a.repeat, |t: &(_, f64, _)| t.1, || timed(|| Ok(ctx.render_cube(&camera, w, h, &settings, None))))?;
    let ratio = cube_s / frame_s.max(1e-9);
    println!("{:<40} {:>10}", "step", "seconds");
    println!("{:<40} {:>10.3}", format!("density frame {w}x{h} at 5 ns, N={}", a.n), frame_s);
    println!("{:<40} {:>10.3}", format!("cube {w}x{h}x{} over 0..15 ns, N={}", a.bins, a.n), cube_s);
    println!("bench cube: the {}-bin cube costs {ratio:.2}x one frame at the same size and N (target <= 5)", a.bins);
    write_json(
        &a.json,
        &serde_json::json!({ "machine": machine, "frame_s": frame_s, "cube_s": cube_s, "bins": a.bins, "ratio": ratio, "size": a.size, "n": a.n, "photons": map.tree.len() }),
    )
}
