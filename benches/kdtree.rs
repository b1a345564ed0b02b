//! Photon kd-tree benchmarks: parallel build of 1 M and 10 M photons, and
//! k-nearest queries (k = 50, 100) per second on one thread and on the rayon
//! pool, against a brute-force baseline measured on a 100 k-photon set.
//!
//! Photons are uniform in a 10 × 10 × 3 room with s uniform in [0, 40]
//! (scene units); queries are drawn from the same distribution, with no
//! radius limit, in the isotropic 4D metric (also, for 1 M photons on one
//! thread, spatial-only and in a ±1 path-length window).
//!
//! With `SLOWLIGHT_BENCH_TPM=map.tpm`, the `map` group times the queries
//! the estimators make on a real map: 20 k query points at stored photons
//! (with their normals, so the normal filter applies), automatic radius
//! bounds, spatial k = 50 and 500, 4D k = 50 at the automatic time scale and
//! a window of ±5 % of the path-length spread at k = 50.
//!
//! Run with `cargo bench --bench kdtree` (the 10 M build takes a minute);
//! `cargo bench --bench kdtree -- map` for the real map only.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use rayon::prelude::*;
use slowlight::map::estimate::{MapStats, PulseShape, Quantity};
use slowlight::map::{load_tpm, Budget, Metric, Neighbours, Photon, PhotonTree};
use std::hint::black_box;
use std::time::Duration;

/// Deterministic uniform photons (and query points) in the benchmark room.
fn random_photons(n: usize, seed: u64) -> Vec<Photon> {
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let pos = Vec3::new(next() * 10.0, next() * 10.0, next() * 3.0);
            Photon::new(pos, next() * 40.0, [1e-6; 3], Vec3::Z, 0, 1)
        })
        .collect()
}

fn bench_build(c: &mut Criterion) {
    let mut g = c.benchmark_group("build");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for n in [1_000_000, 10_000_000] {
        let photons = random_photons(n, 1);
        g.measurement_time(Duration::from_secs(if n > 1_000_000 { 40 } else { 15 }));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_batched(
                || photons.clone(),
                PhotonTree::build,
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

/// The query kinds the estimators use.
#[derive(Clone, Copy)]
enum Kind {
    Isotropic,
    Spatial,
    /// 3D among photons within ±1 scene unit of the query's s.
    Window,
}

/// Sum of the k-th distances, so the work cannot be optimised away.
fn knn_serial(tree: &PhotonTree, queries: &[Photon], k: usize, kind: Kind) -> f32 {
    let mut out = Neighbours::with_capacity(k);
    let mut sum = 0.0;
    let inf = f32::INFINITY;
    for q in queries {
        match kind {
            Kind::Isotropic => tree.knn(
                q.pos(),
                q.s(),
                Metric::ISOTROPIC,
                Budget { k, max_dist2: inf },
                |_| true,
                &mut out,
            ),
            Kind::Spatial => tree.knn(q.pos(), q.s(), Metric::SPATIAL, Budget { k, max_dist2: inf }, |_| true, &mut out),
            Kind::Window => tree.knn_window(
                q.pos(),
                q.s() - 1.0,
                q.s() + 1.0,
                Budget { k, max_dist2: inf },
                |_| true,
                &mut out,
            ),
        }
        sum += out.max_dist2();
    }
    sum
}

fn knn_parallel(tree: &PhotonTree, queries: &[Photon], k: usize) -> f32 {
    queries
        .par_chunks(256)
        .map_init(
            || Neighbours::with_capacity(k),
            |out, chunk| {
                let mut sum = 0.0;
                for q in chunk {
                    tree.knn(
                        q.pos(),
                        q.s(),
                        Metric::ISOTROPIC,
                        Budget { k, max_dist2: f32::INFINITY },
                        |_| true,
                        out,
                    );
                    sum += out.max_dist2();
                }
                sum
            },
        )
        .sum()
}

/// Baseline: every distance, then a partial selection of the k smallest.
fn knn_brute(photons: &[Photon], queries: &[Photon], k: usize) -> f32 {
    let mut d2 = Vec::with_capacity(photons.len());
    let mut sum = 0.0;
    for q in queries {
        d2.clear();
        d2.extend(photons.iter().map(|p| {
            let ds = p.s() - q.s();
            p.pos().distance_squared(q.pos()) + ds * ds
        }));
        let (_, kth, _) = d2.select_nth_unstable_by(k - 1, f32::total_cmp);
        sum += *kth;
    }
    sum
}

fn bench_knn(c: &mut Criterion) {
    let mut g = c.benchmark_group("knn");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    for n in [100_000, 1_000_000, 10_000_000] {
        let tree = PhotonTree::build(random_photons(n, 1));
        let queries = random_photons(20_000, 2);
        for k in [50, 100] {
            g.throughput(Throughput::Elements(queries.len() as u64));
            let id = format!("{n}/k{k}");
            g.bench_function(BenchmarkId::new("serial", &id), |b| {
                b.iter(|| black_box(knn_serial(&tree, &queries, k, Kind::Isotropic)))
            });
            if n == 1_000_000 {
                for (name, kind) in [
                    ("serial-spatial", Kind::Spatial),
                    ("serial-window", Kind::Window),
                ] {
                    g.bench_function(BenchmarkId::new(name, &id), |b| {
                        b.iter(|| black_box(knn_serial(&tree, &queries, k, kind)))
                    });
                }
            }
            g.bench_function(BenchmarkId::new("rayon", &id), |b| {
                b.iter(|| black_box(knn_parallel(&tree, &queries, k)))
            });
            if n == 100_000 {
                let few = &queries[..100];
                g.throughput(Throughput::Elements(few.len() as u64));
                g.bench_function(BenchmarkId::new("brute", &id), |b| {
                    b.iter(|| black_box(knn_brute(tree.photons(), few, k)))
                });
            }
        }
    }
    g.finish();
}

fn bench_map(c: &mut Criterion) {
    let Some(path) = std::env::var_os("SLOWLIGHT_BENCH_TPM") else {
        return;
    };
    let map = load_tpm(path.as_ref(), false).expect("SLOWLIGHT_BENCH_TPM: cannot load the map");
    let (tree, h) = (&map.tree, &map.header);
    let stats = MapStats::new(
        tree.photons(),
        Vec3::from(h.bbox_min),
        Vec3::from(h.bbox_max),
    );
    let w = stats.auto_time_scale();
    let half = stats.s_spread * 0.05;
    let pulse = Quantity::Pulse {
        width: 2.0 * half as f64 / h.c,
        shape: PulseShape::Box,
    };
    let queries: Vec<Photon> = tree
        .photons()
        .iter()
        .step_by((tree.len() / 20_000).max(1))
        .copied()
        .collect();
    let mut g = c.benchmark_group("map");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements(queries.len() as u64));
    let cases = [
        ("spatial/k50", Quantity::Steady, 50),
        ("spatial/k500", Quantity::Steady, 500),
        ("4d/k50", Quantity::Density, 50),
        ("window/k50", pulse, 50),
    ];
    for (name, quantity, k) in cases {
        let r = stats.auto_max_radius(quantity, k);
        let max_d2 = r * r;
        g.bench_function(name, |b| {
            let mut out = Neighbours::with_capacity(k);
            b.iter(|| {
                let mut sum = 0.0;
                for q in &queries {
                    let n = q.normal();
                    let accept = |p: &Photon| p.normal().dot(n) > 0.5;
                    let (x, s) = (q.pos(), q.s());
                    match quantity {
                        Quantity::Steady => {
                            tree.knn(x, 0.0, Metric::SPATIAL, Budget { k, max_dist2: max_d2 }, accept, &mut out)
                        }
                        Quantity::Density => {
                            tree.knn(x, s, Metric { s_weight: w }, Budget { k, max_dist2: max_d2 }, accept, &mut out)
                        }
                        _ => tree.knn_window(x, s - half, s + half, Budget { k, max_dist2: max_d2 }, accept, &mut out),
                    }
                    sum += out.max_dist2();
                }
                black_box(sum)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_build, bench_knn, bench_map);
criterion_main!(benches);
