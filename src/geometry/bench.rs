//! Ray-casting benchmark shared by `slowlight bench rays` and `benches/rays.rs`.
//!
//! * [`tessellated_scene`]: a deterministic scene of about `n` triangles
//!   (displaced tessellated spheres on a tessellated ground plane, metres).
//! * [`cornell_scene`]: the Cornell box of `examples/cornell/cornell.rad`
//!   built in code (millimetres).
//! * [`run_ray_bench`]: nearest-hit queries with coherent rays (a pinhole
//!   camera grid looking at the scene centre) and incoherent rays (uniform
//!   random origins inside the bounds, uniform random directions), for each
//!   back end, on one thread and on `threads` rayon threads.
//!
//! Rays come from a seeded [`Pcg32`], so runs are repeatable.

use super::{build, Backend, GeometryError, Intersector, Ray};
use crate::scene::{Location, Material, NamedMaterial, Scene, Shape, Surface};
use glam::Vec3;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// One measurement.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RayBenchResult {
    pub scene: String,
    pub backend: &'static str,
    /// `coherent` or `incoherent`.
    pub kind: &'static str,
    pub rays: u64,
    pub seconds: f64,
    pub mrays_per_s: f64,
    pub threads: usize,
}

/// PCG-XSH-RR 32-bit generator (O'Neill 2014): small, fast, seedable.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
}

impl Pcg32 {
    pub fn new(seed: u64) -> Self {
        let mut r = Pcg32 {
            state: seed.wrapping_add(0x853c_49e6_748f_ea9b),
        };
        r.next_u32();
        r
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }
    /// Uniform in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
    /// Uniform direction on the unit sphere.
    pub fn direction(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.next_f32();
        let phi = std::f32::consts::TAU * self.next_f32();
        let s = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), z)
    }
}

fn material(name: &str, material: Material, loc: &Location) -> NamedMaterial {
    NamedMaterial {
        name: name.to_string(),
        material,
        modifier: None,
        loc: loc.clone(),
    }
}

fn polygon(
    name: String,
    vertices: Vec<Vec3>,
    material: u32,
    modifier: &str,
    loc: &Location,
) -> Surface {
    Surface {
        name,
        shape: Shape::Polygon { vertices },
        material: Some(material),
        modifier: modifier.to_string(),
        loc: loc.clone(),
    }
}

/// About `n_triangles` triangles: a ground quad grid plus six bumpy spheres,
/// each quad or triangle a separate polygon surface. Units: metres.
pub fn tessellated_scene(n_triangles: usize) -> Scene {
    let loc = Location {
        file: Arc::new(PathBuf::from("<tessellated>")),
        line: 0,
    };
    let mut scene = Scene {
        materials: vec![material(
            "grey",
            Material::Plastic {
                color: [0.5; 3],
                spec: 0.0,
                rough: 0.0,
            },
            &loc,
        )],
        ..Scene::default()
    };
    // A fifth of the triangles for the ground, the rest for the spheres.
    let g = ((n_triangles as f64 / 10.0).sqrt().ceil() as usize).max(1);
    let size = 20.0;
    for i in 0..g {
        for j in 0..g {
            let (x0, x1) = (
                size * (i as f32 / g as f32 - 0.5),
                size * ((i + 1) as f32 / g as f32 - 0.5),
            );
            let (z0, z1) = (
                size * (j as f32 / g as f32 - 0.5),
                size * ((j + 1) as f32 / g as f32 - 0.5),
            );
            let h = |x: f32, z: f32| 0.05 * (x * 1.3).sin() * (z * 0.7).cos();
            // Counter-clockwise seen from above (+y).
            let v = [
                Vec3::new(x0, h(x0, z0), z0),
                Vec3::new(x0, h(x0, z1), z1),
                Vec3::new(x1, h(x1, z1), z1),
                Vec3::new(x1, h(x1, z0), z0),
            ];
            // Split into triangles: the bumps make the quads non-planar.
            scene.surfaces.push(polygon(
                format!("ground.{i}.{j}.a"),
                vec![v[0], v[1], v[2]],
                0,
                "grey",
                &loc,
            ));
            scene.surfaces.push(polygon(
                format!("ground.{i}.{j}.b"),
                vec![v[0], v[2], v[3]],
                0,
                "grey",
                &loc,
            ));
        }
    }
    let spheres = 6;
    let per_sphere = n_triangles.saturating_sub(2 * g * g) / spheres;
    let nu = ((per_sphere as f64).sqrt().ceil() as usize).max(4); // nu × nu/2 quads ≈ nu² triangles
    let nv = (nu / 2).max(2);
    for s in 0..spheres {
        let a = s as f32 / spheres as f32 * std::f32::consts::TAU;
        let radius = 1.0 + 0.4 * (s % 3) as f32;
        let center = Vec3::new(6.0 * a.cos(), radius, 6.0 * a.sin());
        let point = |iu: usize, iv: usize| {
            let phi = iu as f32 / nu as f32 * std::f32::consts::TAU;
            let theta = iv as f32 / nv as f32 * std::f32::consts::PI;
            let bump = 1.0 + 0.08 * (5.0 * theta + s as f32).sin() * (7.0 * phi).cos();
            let dir = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            center + dir * radius * bump
        };
        for iu in 0..nu {
            for iv in 0..nv {
                // Outward winding; the pole rows collapse to triangles.
                let v = [
                    point(iu, iv),
                    point(iu + 1, iv),
                    point(iu + 1, iv + 1),
                    point(iu, iv + 1),
                ];
                let tris: &[[usize; 3]] = if iv == 0 {
                    &[[0, 2, 3]]
                } else if iv == nv - 1 {
                    &[[0, 1, 2]]
                } else {
                    &[[0, 1, 2], [0, 2, 3]]
                };
                for (k, t) in tris.iter().enumerate() {
                    let name = format!("sphere{s}.{iu}.{iv}.{k}");
                    scene.surfaces.push(polygon(
                        name,
                        t.iter().map(|&i| v[i]).collect(),
                        0,
                        "grey",
                        &loc,
                    ));
                }
            }
        }
    }
    scene
}

/// The Cornell box with the coordinates of `examples/cornell/cornell.rad`
/// (millimetres; open at the front like the original).
pub fn cornell_scene() -> Scene {
    let loc = Location {
        file: Arc::new(PathBuf::from("examples/cornell/cornell.rad")),
        line: 0,
    };
    let plastic = |c: [f32; 3]| Material::Plastic {
        color: c,
        spec: 0.0,
        rough: 0.0,
    };
    let materials = vec![
        material("white", plastic([0.75, 0.75, 0.75]), &loc),
        material("red", plastic([0.63, 0.065, 0.05]), &loc),
        material("green", plastic([0.14, 0.45, 0.091]), &loc),
        material("lamp", Material::Light { color: [100.0; 3] }, &loc),
    ];
    const W: u32 = 0;
    let faces: [(&str, u32, [[f32; 3]; 4]); 16] = [
        (
            "floor",
            W,
            [
                [552.8, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 559.2],
                [549.6, 0.0, 559.2],
            ],
        ),
        (
            "ceiling",
            W,
            [
                [556.0, 548.8, 0.0],
                [556.0, 548.8, 559.2],
                [0.0, 548.8, 559.2],
                [0.0, 548.8, 0.0],
            ],
        ),
        (
            "back_wall",
            W,
            [
                [549.6, 0.0, 559.2],
                [0.0, 0.0, 559.2],
                [0.0, 548.8, 559.2],
                [556.0, 548.8, 559.2],
            ],
        ),
        (
            "right_wall",
            2,
            [
                [0.0, 0.0, 559.2],
                [0.0, 0.0, 0.0],
                [0.0, 548.8, 0.0],
                [0.0, 548.8, 559.2],
            ],
        ),
        (
            "left_wall",
            1,
            [
                [552.8, 0.0, 0.0],
                [549.6, 0.0, 559.2],
                [556.0, 548.8, 559.2],
                [556.0, 548.8, 0.0],
            ],
        ),
        (
            "light",
            3,
            [
                [343.0, 548.0, 227.0],
                [343.0, 548.0, 332.0],
                [213.0, 548.0, 332.0],
                [213.0, 548.0, 227.0],
            ],
        ),
        (
            "short_top",
            W,
            [
                [130.0, 165.0, 65.0],
                [82.0, 165.0, 225.0],
                [240.0, 165.0, 272.0],
                [290.0, 165.0, 114.0],
            ],
        ),
        (
            "short_side1",
            W,
            [
                [290.0, 0.0, 114.0],
                [290.0, 165.0, 114.0],
                [240.0, 165.0, 272.0],
                [240.0, 0.0, 272.0],
            ],
        ),
        (
            "short_side2",
            W,
            [
                [130.0, 0.0, 65.0],
                [130.0, 165.0, 65.0],
                [290.0, 165.0, 114.0],
                [290.0, 0.0, 114.0],
            ],
        ),
        (
            "short_side3",
            W,
            [
                [82.0, 0.0, 225.0],
                [82.0, 165.0, 225.0],
                [130.0, 165.0, 65.0],
                [130.0, 0.0, 65.0],
            ],
        ),
        (
            "short_side4",
            W,
            [
                [240.0, 0.0, 272.0],
                [240.0, 165.0, 272.0],
                [82.0, 165.0, 225.0],
                [82.0, 0.0, 225.0],
            ],
        ),
        (
            "tall_top",
            W,
            [
                [423.0, 330.0, 247.0],
                [265.0, 330.0, 296.0],
                [314.0, 330.0, 456.0],
                [472.0, 330.0, 406.0],
            ],
        ),
        (
            "tall_side1",
            W,
            [
                [423.0, 0.0, 247.0],
                [423.0, 330.0, 247.0],
                [472.0, 330.0, 406.0],
                [472.0, 0.0, 406.0],
            ],
        ),
        (
            "tall_side2",
            W,
            [
                [472.0, 0.0, 406.0],
                [472.0, 330.0, 406.0],
                [314.0, 330.0, 456.0],
                [314.0, 0.0, 456.0],
            ],
        ),
        (
            "tall_side3",
            W,
            [
                [314.0, 0.0, 456.0],
                [314.0, 330.0, 456.0],
                [265.0, 330.0, 296.0],
                [265.0, 0.0, 296.0],
            ],
        ),
        (
            "tall_side4",
            W,
            [
                [265.0, 0.0, 296.0],
                [265.0, 330.0, 296.0],
                [423.0, 330.0, 247.0],
                [423.0, 0.0, 247.0],
            ],
        ),
    ];
    let surfaces = faces
        .iter()
        .map(|(name, m, v)| {
            let modifier = materials[*m as usize].name.as_str();
            polygon(
                name.to_string(),
                v.iter().map(|p| Vec3::from_array(*p)).collect(),
                *m,
                modifier,
                &loc,
            )
        })
        .collect();
    Scene {
        materials,
        surfaces,
        ..Scene::default()
    }
}

/// Scene bounds, or a unit box for an empty scene.
fn scene_box(scene: &Scene) -> (Vec3, Vec3) {
    scene.bounds().unwrap_or((Vec3::ZERO, Vec3::ONE))
}

/// `n` primary rays on a square grid of a 60° pinhole camera placed outside
/// the bounds and looking at their centre.
pub fn coherent_rays(scene: &Scene, n: usize) -> Vec<Ray> {
    let (lo, hi) = scene_box(scene);
    let (c, diag) = ((lo + hi) * 0.5, (hi - lo).length().max(1e-6));
    let eye = c + Vec3::new(0.45, 0.35, 0.8).normalize() * diag * 0.9;
    let fwd = (c - eye).normalize();
    let right = fwd.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(fwd);
    let side = (n as f64).sqrt().ceil() as usize;
    let half = (30f32).to_radians().tan();
    (0..n)
        .map(|k| {
            let (i, j) = (k % side, k / side);
            let x = ((i as f32 + 0.5) / side as f32 * 2.0 - 1.0) * half;
            let y = (1.0 - (j as f32 + 0.5) / side as f32 * 2.0) * half;
            Ray::new(eye, (fwd + right * x + up * y).normalize())
        })
        .collect()
}

/// `n` rays with uniform origins inside the bounds and uniform directions.
pub fn incoherent_rays(scene: &Scene, n: usize, seed: u64) -> Vec<Ray> {
    let (lo, hi) = scene_box(scene);
    let mut rng = Pcg32::new(seed);
    (0..n)
        .map(|_| {
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            Ray::new(lo + (hi - lo) * u, rng.direction())
        })
        .collect()
}

/// Casts every ray (nearest hit) and returns the number of hits, so the work
/// cannot be optimised away.
fn cast(isect: &dyn Intersector, rays: &[Ray]) -> u64 {
    rays.iter()
        .filter(|r| isect.intersect(r, f32::INFINITY).is_some())
        .count() as u64
}

/// Times nearest-hit queries for each back end and ray kind, on one thread and
/// (if `threads > 1`) on a rayon pool of `threads` threads.
pub fn run_ray_bench(
    scene: &Scene,
    name: &str,
    backends: &[Backend],
    n_rays: usize,
    threads: usize,
) -> Result<Vec<RayBenchResult>, GeometryError> {
    let sets = [
        ("coherent", coherent_rays(scene, n_rays)),
        ("incoherent", incoherent_rays(scene, n_rays, 7)),
    ];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| GeometryError::Bench(format!("cannot start {threads} threads: {e}")))?;
    let mut out = Vec::new();
    for &backend in backends {
        let isect = build(scene, &|_| true, backend)?;
        for (kind, rays) in &sets {
            // Warm-up pass, so page faults and lazy set-up are not timed.
            cast(isect.as_ref(), &rays[..rays.len().min(1000)]);
            let mut thread_counts = vec![1];
            if threads > 1 {
                thread_counts.push(threads);
            }
            for &t in &thread_counts {
                let start = Instant::now();
                let hits = if t == 1 {
                    cast(isect.as_ref(), rays)
                } else {
                    pool.install(|| {
                        rays.par_chunks(256)
                            .map(|c| cast(isect.as_ref(), c))
                            .sum::<u64>()
                    })
                };
                let seconds = start.elapsed().as_secs_f64();
                std::hint::black_box(hits);
                out.push(RayBenchResult {
                    scene: name.to_string(),
                    backend: isect.backend(),
                    kind,
                    rays: rays.len() as u64,
                    seconds,
                    mrays_per_s: rays.len() as f64 / seconds.max(1e-9) / 1e6,
                    threads: t,
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tessellated_scene_has_about_the_requested_triangles() {
        let scene = tessellated_scene(20_000);
        let prims = super::super::scene_primitives(&scene, &|_| true);
        assert!(
            prims.len() > 18_000 && prims.len() < 24_000,
            "{} triangles",
            prims.len()
        );
        // Deterministic: the same scene twice.
        assert_eq!(tessellated_scene(20_000), scene);
    }

    #[test]
    fn bench_runs_and_most_rays_hit() {
        let scene = cornell_scene();
        let res = run_ray_bench(&scene, "cornell", &[Backend::Bvh], 2000, 2).unwrap();
        assert_eq!(res.len(), 4);
        assert!(res.iter().all(|r| r.rays == 2000 && r.mrays_per_s > 0.0));
        // Rays from inside the (open-fronted) box mostly hit a wall.
        let isect = build(&scene, &|_| true, Backend::Bvh).unwrap();
        let rays = incoherent_rays(&scene, 2000, 1);
        assert!(cast(isect.as_ref(), &rays) > 1500);
    }

    #[test]
    fn cornell_scene_matches_the_example_file() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
        let file = crate::scene::parser::load_files(&[path], &Default::default())
            .expect("cornell.rad parses");
        let ours = cornell_scene();
        assert_eq!(file.surfaces.len(), ours.surfaces.len());
        for (a, b) in file.surfaces.iter().zip(&ours.surfaces) {
            assert_eq!(
                (&a.name, &a.shape, &a.modifier),
                (&b.name, &b.shape, &b.modifier)
            );
        }
        let names = |s: &Scene| {
            s.materials
                .iter()
                .map(|m| (m.name.clone(), m.material.clone()))
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&file), names(&ours));
    }

    #[test]
    fn pcg_is_uniform_enough() {
        let mut r = Pcg32::new(3);
        let mean = (0..100_000).map(|_| r.next_f32() as f64).sum::<f64>() / 100_000.0;
        // Standard error of the mean is 1/sqrt(12·1e5) ≈ 0.0009.
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
    }
}
