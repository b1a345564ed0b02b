//! Criterion benchmark of nearest-hit ray casting: the ~100k-triangle
//! tessellated scene and the Cornell box, coherent and incoherent rays, with
//! the BVH and (when built with `--features embree`) Embree.
//!
//! Run with `cargo bench --bench rays [--features embree]`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use slowlight::geometry::bench::{
    coherent_rays, cornell_scene, incoherent_rays, tessellated_scene,
};
use slowlight::geometry::{build, Backend};
use slowlight::scene::Scene;

const RAYS: usize = 20_000;

fn backends() -> Vec<Backend> {
    let mut b = vec![Backend::Bvh];
    if cfg!(feature = "embree") {
        b.push(Backend::Embree);
    }
    b
}

/// The Cornell box from the example file when the parser can read it, else built in code.
fn cornell() -> Scene {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
    slowlight::scene::parser::load_files(&[path], &Default::default())
        .unwrap_or_else(|_| cornell_scene())
}

fn bench_rays(c: &mut Criterion) {
    for (name, scene) in [
        ("tessellated100k", tessellated_scene(100_000)),
        ("cornell", cornell()),
    ] {
        let sets = [
            ("coherent", coherent_rays(&scene, RAYS)),
            ("incoherent", incoherent_rays(&scene, RAYS, 7)),
        ];
        let mut group = c.benchmark_group(format!("rays/{name}"));
        group.throughput(Throughput::Elements(RAYS as u64));
        group.sample_size(20);
        for backend in backends() {
            let isect = build(&scene, &|_| true, backend).expect("build");
            for (kind, rays) in &sets {
                group.bench_function(format!("{}/{kind}", backend.name()), |b| {
                    b.iter(|| {
                        rays.iter()
                            .filter(|r| isect.intersect(r, f32::INFINITY).is_some())
                            .count()
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench_rays);
criterion_main!(benches);
