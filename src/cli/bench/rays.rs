//! `bench rays`: nearest-hit Mrays/s of every back end.

use super::*;

#[derive(Args, Debug)]
pub(super) struct RaysArgs {
    /// Rays per measurement (suffixes k and m).
    #[arg(long, default_value = "1m", value_parser = parse_count)]
    pub(super) rays: u64,
    /// Runs of each measurement; the fastest is kept (the one least disturbed by other jobs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    /// Also write the results as JSON.
    #[arg(long)]
    pub(super) json: Option<PathBuf>,
}

#[derive(Serialize)]
pub(super) struct RaysReport {
    pub(super) machine: Machine,
    pub(super) results: Vec<RayBenchResult>,
    /// BVH Mrays/s over Embree Mrays/s for each scene, kind and thread count.
    pub(super) bvh_over_embree: Vec<(String, &'static str, usize, f64)>,
}

pub(super) fn bench_rays(a: RaysArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let mut backends = vec![Backend::Bvh];
    if cfg!(feature = "embree") {
        backends.push(Backend::Embree);
    }
    let rays = usize::try_from(a.rays).context("--rays is too large")?;
    let scenes = [(cornell_scene(), "cornell"), (tessellated_scene(100_000), "100k triangles")];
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
    write_json(&a.json, &RaysReport { machine, results, bvh_over_embree: ratios })
}
