//! `bench rays`: nearest-hit Mrays/s of every back end, and on scenes of
//! your own against Radiance's `rtrace` over the same rays.

use super::radiance::{find_radiance, Radiance};
use super::*;
use crate::geometry::bench::incoherent_rays;
use crate::geometry::{build, Ray};
use crate::scene::Scene;
use std::io::Write;

#[derive(Args, Debug)]
pub(super) struct RaysArgs {
    /// Rays per measurement (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    pub(super) rays: u64,
    /// Runs of each measurement; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    /// A scene of your own (Radiance files or an octree, repeatable), timed
    /// beside the built-in ones. With Radiance found, its `rtrace -oL` (ray
    /// casting only) and `rtrace -ab 0` (with direct light) trace the same
    /// incoherent rays in the same run.
    #[arg(long = "scene", value_name = "FILE")]
    pub(super) scenes: Vec<PathBuf>,
    #[command(flatten)]
    pub(super) radiance: RadianceOpts,
}

/// Radiance's `rtrace` over the rays of one of your scenes.
#[derive(Serialize)]
pub(super) struct RadianceRays {
    pub(super) scene: String,
    pub(super) rays: u64,
    /// `rtrace -oL`: ray casting only, Mrays/s on one process and on `threads` (`-n`).
    pub(super) cast_mrays_per_s: Vec<(usize, f64)>,
    /// `rtrace -ab 0 -ov`: the same rays with materials and direct light, one process.
    pub(super) ab0_mrays_per_s: f64,
    /// Of the rays that hit, the share whose distance both agree on within 1e-3 (relative).
    pub(super) same_distance: f64,
}

#[derive(Serialize)]
pub(super) struct RaysReport {
    pub(super) machine: Machine,
    pub(super) results: Vec<RayBenchResult>,
    /// BVH Mrays/s over Embree Mrays/s for each scene, kind and thread count.
    pub(super) bvh_over_embree: Vec<(String, &'static str, usize, f64)>,
    pub(super) radiance: Vec<RadianceRays>,
}

pub(super) fn bench_rays(a: RaysArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let mut backends = vec![Backend::Bvh];
    if cfg!(feature = "embree") {
        backends.push(Backend::Embree);
    }
    let rays = usize::try_from(a.rays).context("--rays is too large")?;
    let mut scenes = vec![(cornell_scene(), "cornell".to_string()), (tessellated_scene(100_000), "100k triangles".to_string())];
    for path in &a.scenes {
        let scene = Scene::load(&[path], &LoadOptions::default()).context("bench rays --scene")?;
        scenes.push((scene, path.display().to_string()));
    }
    let mut results: Vec<RayBenchResult> = Vec::new();
    // Each round measures every back end, so a disturbed moment is shared out.
    for _ in 0..a.repeat {
        for (scene, name) in &scenes {
            for r in run_ray_bench(scene, name, &backends, rays, machine.threads)? {
                let same = |b: &&mut RayBenchResult| {
                    b.scene == r.scene && b.backend == r.backend && b.kind == r.kind && b.threads == r.threads
                };
                match results.iter_mut().find(same) {
                    Some(best) if best.mrays_per_s >= r.mrays_per_s => {}
                    Some(best) => *best = r,
                    None => results.push(r),
                }
            }
        }
    }
    println!("best of {} runs each", a.repeat);
    println!("{:<16} {:<8} {:<11} {:>7} {:>10}", "scene", "backend", "rays", "threads", "Mrays/s");
    for r in &results {
        println!("{:<16} {:<8} {:<11} {:>7} {:>10.2}", r.scene, r.backend, r.kind, r.threads, r.mrays_per_s);
    }
    let mut ratios = Vec::new();
    for b in results.iter().filter(|r| r.backend == Backend::Bvh.name()) {
        let e = results.iter().find(|e| {
            e.backend == Backend::Embree.name() && e.scene == b.scene && e.kind == b.kind && e.threads == b.threads
        });
        if let Some(e) = e {
            let ratio = b.mrays_per_s / e.mrays_per_s;
            println!("bvh/embree {:<16} {:<11} {} threads: {ratio:.2}", b.scene, b.kind, b.threads);
            ratios.push((b.scene.clone(), b.kind, b.threads, ratio));
        }
    }
    let pick = |backend: Backend| {
        results.iter().find(|r| {
            r.backend == backend.name()
                && r.scene == "100k triangles"
                && r.kind == "incoherent"
                && r.threads == machine.threads
        })
    };
    let mut summary = format!(
        "bench rays: 100k triangles, incoherent, {} threads: bvh {:.2} Mrays/s",
        machine.threads,
        pick(Backend::Bvh).map_or(0.0, |r| r.mrays_per_s)
    );
    if let Some(e) = pick(Backend::Embree) {
        summary += &format!(", embree {:.2} Mrays/s", e.mrays_per_s);
    } else {
        summary += " (built without Embree: cargo build --release --features embree)";
    }
    println!("{summary}");
    let radiance = match (a.scenes.is_empty(), find_radiance(&a.radiance)?) {
        (false, Some(rad)) => {
            let mut out = Vec::new();
            for (path, (scene, name)) in a.scenes.iter().zip(&scenes[2..]) {
                let r = radiance_rays(&rad, path, scene, rays, machine.threads, a.repeat)?;
                let ours = |threads: usize| results.iter().find(|b| &b.scene == name && b.backend == Backend::Bvh.name() && b.kind == "incoherent" && b.threads == threads).map_or(0.0, |b| b.mrays_per_s);
                for &(t, m) in &r.cast_mrays_per_s {
                    println!("{name}: {t} thread(s): slowlight {:.2} Mrays/s, Radiance rtrace -oL {m:.2} Mrays/s: {:.1}x", ours(t), ours(t) / m.max(1e-9));
                }
                println!(
                    "{name}: Radiance rtrace -ab 0 (materials, direct light) {:.3} Mrays/s on 1 process; distances agree on {:.2} % of the rays that hit",
                    r.ab0_mrays_per_s,
                    100.0 * r.same_distance
                );
                out.push(r);
            }
            out
        }
        _ => Vec::new(),
    };
    write_json(&a.radiance.json, &RaysReport { machine, results, bvh_over_embree: ratios, radiance })
}

/// Times Radiance's rtrace on the incoherent rays `bench rays` casts in
/// `scene` (read from `path`: an octree as it is, Radiance files through
/// oconv), and compares its hit distances with ours.
fn radiance_rays(rad: &Radiance, path: &Path, scene: &Scene, n: usize, threads: usize, repeat: u32) -> anyhow::Result<RadianceRays> {
    let dir = tempfile::tempdir()?;
    // Radiance reads the scene's relative paths from its own folder.
    let cwd = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    let octree = if crate::scene::octree::is_octree(path) {
        path.canonicalize()?
    } else {
        let oct = dir.path().join("scene.oct");
        let o = rad.command("oconv").arg(path.file_name().context("scene path")?).current_dir(&cwd).output()?;
        anyhow::ensure!(o.status.success(), "oconv {}: {}", path.display(), String::from_utf8_lossy(&o.stderr).trim());
        std::fs::write(&oct, o.stdout)?;
        oct
    };
    let rays = incoherent_rays(scene, n, 7);
    // Binary floats in (rtrace -ff): text parsing would be most of Radiance's time.
    let input = dir.path().join("rays.bin");
    let mut f = std::io::BufWriter::new(File::create(&input)?);
    for r in &rays {
        for v in [r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z] {
            f.write_all(&v.to_ne_bytes())?;
        }
    }
    f.flush()?;
    drop(f);
    let time = |args: &[&str]| -> anyhow::Result<(f64, Vec<u8>)> {
        let mut best = (f64::INFINITY, Vec::new());
        for _ in 0..repeat {
            let start = Instant::now();
            let o = rad.command("rtrace").args(args).arg(&octree).current_dir(&cwd).stdin(File::open(&input)?).output()?;
            anyhow::ensure!(o.status.success(), "rtrace {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr).trim());
            let s = start.elapsed().as_secs_f64();
            if s < best.0 {
                best = (s, o.stdout);
            }
        }
        Ok(best)
    };
    let mut cast = Vec::new();
    let (s1, lengths) = time(&["-h", "-ff", "-oL"])?;
    cast.push((1, n as f64 / s1 / 1e6));
    if threads > 1 {
        let (s, _) = time(&["-h", "-ff", "-oL", "-n", &threads.to_string()])?;
        cast.push((threads, n as f64 / s / 1e6));
    }
    let (s0, _) = time(&["-h", "-ff", "-ab", "0", "-ov"])?;
    let same_distance = agreement(scene, &rays, &lengths)?;
    Ok(RadianceRays { scene: path.display().to_string(), rays: n as u64, cast_mrays_per_s: cast, ab0_mrays_per_s: n as f64 / s0 / 1e6, same_distance })
}

/// The share of rays that hit (in both) whose distances agree within 1e-3,
/// from rtrace's binary `-oL` output (a miss is a huge length).
fn agreement(scene: &Scene, rays: &[Ray], lengths: &[u8]) -> anyhow::Result<f64> {
    anyhow::ensure!(lengths.len() == rays.len() * 4, "rtrace -oL wrote {} bytes for {} rays", lengths.len(), rays.len());
    let isect = build(scene, &|_| true, Backend::Bvh)?;
    let (mut hits, mut same) = (0u64, 0u64);
    for (r, b) in rays.iter().zip(lengths.chunks_exact(4)).take(100_000) {
        let theirs = f32::from_ne_bytes([b[0], b[1], b[2], b[3]]);
        let ours = isect.intersect(r, f32::INFINITY).map(|h| h.t * r.d.length());
        if let Some(t) = ours.filter(|_| theirs < 1e9) {
            hits += 1;
            same += u64::from((t - theirs).abs() <= 1e-3 * theirs.max(1e-3));
        }
    }
    Ok(if hits == 0 { 0.0 } else { same as f64 / hits as f64 })
}
