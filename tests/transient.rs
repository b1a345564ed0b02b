//! Single-time estimates (frames and points at one time) against the steady
//! estimate, the cube and causality, on the Cornell box: one 2M-photon map,
//! N = 400, at the 14 points of scripts/compare_radiance_cornell.py.

use glam::Vec3;
use slowlight::base::TimeBins;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::kdtree::IndirectSearch;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{CubeConfig, EstimateConfig, FrameConfig, QuantityKind, Renderer, World};
use slowlight::render::camera::Camera;
use slowlight::scene::view::View;
use slowlight::scene::Shape;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

const C_MM: f64 = 2.99792458e11;
const N: usize = 400;

fn cornell() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell")
}

/// The scene and a 2M-photon map, built once for every test here.
fn renderer() -> &'static Renderer {
    static R: OnceLock<Renderer> = OnceLock::new();
    R.get_or_init(|| {
        let world = Arc::new(World::load(&[cornell().join("cornell.rad")], &Default::default(), Backend::Bvh).unwrap());
        let map = Arc::new(PhotonMap::build(&world, &MapSettings::new(2_000_000, C_MM)).unwrap());
        Renderer::new(world, map)
    })
}

/// The 14 points (0.1 mm in front of their surfaces) and normals.
fn points(r: &Renderer) -> Vec<(Vec3, Vec3)> {
    let spots = [
        ("floor", 0.19, 0.18),
        ("floor", 0.73, 0.72),
        ("floor", 0.09, 0.93),
        ("floor", 0.90, 0.05),
        ("ceiling", 0.20, 0.20),
        ("ceiling", 0.80, 0.80),
        ("back_wall", 0.30, 0.50),
        ("back_wall", 0.70, 0.80),
        ("right_wall", 0.50, 0.50),
        ("left_wall", 0.50, 0.50),
        ("short_top", 0.50, 0.50),
        ("tall_top", 0.50, 0.50),
        ("short_side1", 0.50, 0.50),
        ("tall_side2", 0.50, 0.50),
    ];
    let scene = &r.world().unwrap().scene;
    spots
        .iter()
        .map(|&(name, u, v)| {
            let s = scene.surfaces.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("no surface {name}"));
            let Shape::Polygon { vertices: q } = &s.shape else { panic!("{name} is not a polygon") };
            let p = q[0] * (1.0 - u) * (1.0 - v) + q[1] * u * (1.0 - v) + q[2] * u * v + q[3] * (1.0 - u) * v;
            let n = (q[1] - q[0]).cross(q[3] - q[0]).normalize();
            (p + 0.1 * n, n)
        })
        .collect()
}

fn grey(v: [f32; 3]) -> f64 {
    (v[0] as f64 + v[1] as f64 + v[2] as f64) / 3.0
}

fn config(q: QuantityKind) -> EstimateConfig {
    EstimateConfig { n: N, quantity: Some(q), ..EstimateConfig::default() }
}

#[test]
fn step_after_the_response_equals_steady() {
    let r = renderer();
    let pts = points(r);
    let steady = r.irradiance(&pts, &config(QuantityKind::Steady), None).unwrap();
    let step = r.irradiance(&pts, &config(QuantityKind::Step), Some(200e-9)).unwrap();
    for (i, (a, b)) in steady.iter().zip(&step).enumerate() {
        let (a, b) = (grey(*a), grey(*b));
        assert!(a > 0.0, "point {i}: no steady light");
        assert!((b / a - 1.0).abs() < 0.01, "point {i}: step at 200 ns {b} W/m² vs steady {a} W/m²");
    }
}

#[test]
fn box_pulses_tiling_time_sum_to_steady() {
    // 80 pulses of 0.5 ns at t = 0.5, 1.0, …, 40 ns: each delivers what
    // arrived over [t − 0.5 ns, t], so together they hold 0..40 ns.
    let r = renderer();
    let pts = points(r);
    let steady = r.irradiance(&pts, &config(QuantityKind::Steady), None).unwrap();
    let pulse = EstimateConfig { pulse: Some(0.5e-9), ..config(QuantityKind::Pulse) };
    let mut sum = vec![0.0f64; pts.len()];
    for i in 1..=80 {
        let e = r.irradiance(&pts, &pulse, Some(i as f64 * 0.5e-9)).unwrap();
        for (s, v) in sum.iter_mut().zip(&e) {
            *s += grey(*v);
        }
    }
    let mut err: Vec<f64> = sum.iter().zip(&steady).map(|(s, e)| (s / grey(*e) - 1.0).abs()).collect();
    err.sort_by(f64::total_cmp);
    let median = 0.5 * (err[6] + err[7]);
    assert!(median < 0.02, "median |sum of pulses / steady − 1| = {median} (all: {err:?})");
}

fn view() -> View {
    View::from_file(&cornell().join("cornell.vf")).unwrap()
}

#[test]
fn a_frame_agrees_with_the_cube_bin_at_its_time() {
    let r = renderer();
    let (w, h) = (64, 64);
    for t in [1.2e-9, 2e-9, 5e-9] {
        // Four eye rays a pixel, as the cube takes direct light: at 64² one
        // central ray aliases the sharp ring of a front (+5 % at 2 ns).
        let frame = r.frame(&FrameConfig { time: Some(t), estimate: config(QuantityKind::Density), spp: 4, ..FrameConfig::new(view(), w, h) }).unwrap();
        // The frame is the density at t; at the fronts (t < 3 ns) a bin of
        // ± 0.025 ns (mitransient's 0.05 ns bins) around t, later, where the
        // response varies slowly, ± 0.1 ns.
        let half = if t < 3e-9 { 0.025e-9 } else { 0.1e-9 };
        let bins = TimeBins::new(t - half, t + half, 1).unwrap();
        let cube = r.cube(&CubeConfig { estimate: EstimateConfig { n: N, ..EstimateConfig::default() }, exposure: Some(1.0), ..CubeConfig::new(view(), w, h, bins) }).unwrap();
        let (f, c) = (frame.mean(), cube.mean());
        eprintln!("t = {t:e} s: frame mean {f} vs cube bin mean {c} W/sr/m²/s");
        assert!(c > 0.0 && (f / c - 1.0).abs() < 0.03, "t = {t:e} s: frame mean {f} vs cube bin mean {c} W/sr/m²/s");
    }
}

/// The lamp's rectangle (axis-aligned, y = const) as its corners' box:
/// a point's distance to the lamp is its distance to its clamp into it.
fn lamp_box(world: &World) -> (Vec3, Vec3) {
    let lamp = world.scene.surfaces.iter().find(|s| s.name == "light").unwrap();
    let Shape::Polygon { vertices: q } = &lamp.shape else { panic!("the lamp is not a polygon") };
    (q.iter().fold(Vec3::INFINITY, |a, &v| a.min(v)), q.iter().fold(Vec3::NEG_INFINITY, |a, &v| a.max(v)))
}

#[test]
fn nothing_is_seen_before_light_can_arrive() {
    let r = renderer();
    let world = r.world().unwrap();
    let (lo, hi) = lamp_box(world);
    let (w, h) = (64, 64);
    let camera = Camera::new(&view(), w, h).unwrap();
    for quantity in [QuantityKind::Density, QuantityKind::Step] {
        let t = 1.0e-9;
        let frame = r.frame(&FrameConfig { time: Some(t), estimate: config(quantity), interpolate: false, ..FrameConfig::new(view(), w, h) }).unwrap();
        let (mut dark, mut lit) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let (ray, tmax) = camera.ray(x as f64 + 0.5, y as f64 + 0.5).unwrap();
                let Some(hit) = world.accel.intersect(&ray, tmax) else { continue };
                let d = (hit.p - hit.p.clamp(lo, hi)).length() as f64;
                let v = grey(frame.pixels[(y * w + x) as usize]);
                if d / C_MM > t * 1.001 {
                    assert_eq!(v, 0.0, "{quantity:?}: pixel ({x}, {y}) is {d} mm from the lamp but lit at {t:e} s");
                    dark += 1;
                } else if v > 0.0 {
                    lit += 1;
                }
            }
        }
        assert!(dark > 100 && lit > 10, "{quantity:?}: {dark} dark and {lit} lit pixels");
    }
}

/// Cubes share the estimate of light of two or more bounces over 2×2
/// blocks (`CubeConfig::late_block`): the same light as each pixel's own
/// estimate, in total and pixel by pixel, and still none before it can arrive.
#[test]
fn late_light_shared_by_blocks_agrees_with_each_pixels_own() {
    let r = renderer();
    let world = r.world().unwrap();
    let (lo, hi) = lamp_box(world);
    let (w, h, t) = (128u32, 128u32, 60usize);
    let bins = TimeBins::new(0.0, 12e-9, t).unwrap();
    let cube = |late_block| {
        let cfg = CubeConfig { estimate: EstimateConfig { n: N, ..EstimateConfig::default() }, exposure: Some(1.0), late_block, ..CubeConfig::new(view(), w, h, bins) };
        r.cube(&cfg).unwrap().cube
    };
    let (own, shared) = (cube(1), cube(2));
    assert_eq!((own.late_block, shared.late_block), (1, 2), "the blocks each cube says it used");
    // Late bins (after 6 ns, two or more bounces dominate): totals within
    // 0.5 %, each pixel's late curve within 15 % RMS of its own estimate's (measured 9 %:
    // the noise of two neighbourhoods that overlap in part).
    let late = |c: &slowlight::render::cube::Cube, x: u32, y: u32| (30..t).map(|b| grey(c.pixel(x, y, b))).sum::<f64>();
    let (mut sum_own, mut sum_shared, mut d2, mut o2, mut differ) = (0.0, 0.0, 0.0, 0.0, 0);
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (late(&own, x, y), late(&shared, x, y));
            sum_own += a;
            sum_shared += b;
            d2 += (a - b) * (a - b);
            o2 += a * a;
            differ += usize::from(a != b);
        }
    }
    let rel = (d2 / o2).sqrt();
    eprintln!("late light: per pixel {sum_own:e}, shared {sum_shared:e}; RMS difference {rel:.4} of the per-pixel RMS; {differ} pixels differ");
    assert!(differ > (w * h / 2) as usize, "the blocks were not shared: only {differ} pixels differ");
    assert!((sum_shared / sum_own - 1.0).abs() < 0.005, "late light per pixel {sum_own:e}, shared {sum_shared:e}");
    assert!(rel < 0.15, "shared late light differs from each pixel's own by {rel:.4} RMS");
    // Causality: no bin that ends before the lamp's light reaches the pixel holds light.
    let camera = Camera::new(&view(), w, h).unwrap();
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            // The nearest of the pixel's corners and centre: direct light
            // is taken over the pixel's area.
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)];
            let ds: Option<Vec<f64>> = corners
                .iter()
                .map(|&(jx, jy)| {
                    let (ray, tmax) = camera.ray(x as f64 + jx, y as f64 + jy)?;
                    let hit = world.accel.intersect(&ray, tmax)?;
                    Some((hit.p - hit.p.clamp(lo, hi)).length() as f64 / C_MM)
                })
                .collect();
            let Some(d) = ds.map(|v| v.into_iter().fold(f64::INFINITY, f64::min)) else { continue };
            for b in 0..t {
                if (b + 1) as f64 * bins.dt < d * 0.999 {
                    assert_eq!(grey(own.pixel(x, y, b)), 0.0, "own: pixel ({x}, {y}) {d:e} s from the lamp is lit in bin {b}");
                    assert_eq!(grey(shared.pixel(x, y, b)), 0.0, "pixel ({x}, {y}) {d:e} s from the lamp is lit in bin {b}");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 1000, "only {checked} bins before arrival");
}

#[test]
fn a_frame_and_a_cube_each_build_one_index_of_indirect_light() {
    // Frames search all indirect photons in one part of the 3D index, cubes
    // by bounce (one, and two or more); each command holds one of the two,
    // 16 B per indirect photon (direct light is by shadow rays here), and
    // the photons found are the same either way.
    let world = Arc::new(World::load(&[cornell().join("cornell.rad")], &Default::default(), Backend::Bvh).unwrap());
    let map = Arc::new(PhotonMap::build(&world, &MapSettings::new(100_000, C_MM)).unwrap());
    let indirect = map.tree.photons().iter().filter(|p| p.bounce() >= 1).count();
    let bins = TimeBins::new(0.0, 10e-9, 20).unwrap();
    let cube_cfg = CubeConfig { estimate: EstimateConfig { n: 50, ..EstimateConfig::default() }, ..CubeConfig::new(view(), 24, 24, bins) };
    let frame_cfg = FrameConfig { time: Some(3e-9), estimate: config(QuantityKind::Density), ..FrameConfig::new(view(), 24, 24) };

    let cube_first = Renderer::new(world.clone(), Arc::new(PhotonMap::build(&world, &MapSettings::new(100_000, C_MM)).unwrap()));
    let cube = cube_first.cube(&cube_cfg).unwrap();
    assert!(cube_cfg.pictures, "the cube chooses an exposure by a steady frame");
    assert_eq!(cube_first.map().tree.spatial_index_bytes(), 16 * indirect);

    let r = Renderer::new(world.clone(), map.clone());
    let frame = r.frame(&frame_cfg).unwrap();
    assert_eq!(r.map().tree.spatial_index_bytes(), 16 * indirect);
    // Both ways in one process: the indirect photons twice.
    assert!(r.cube(&cube_cfg).unwrap().cube.data == cube.cube.data);
    assert_eq!(r.map().tree.spatial_index_bytes(), 32 * indirect);

    // A frame from a frame's context and from a cube's (searching by bounce).
    let est = config(QuantityKind::Density);
    let camera = Camera::new(&view(), 24, 24).unwrap();
    let render = |(ctx, res): (slowlight::render::frame::RenderContext<'_, _>, slowlight::pipeline::Resolved)| {
        let settings = slowlight::render::frame::FrameSettings { quantity: res.quantity, clock: res.clock, time: 3e-9, blur: res.blur, ..Default::default() };
        ctx.render(&camera, 24, 24, &settings, None)
    };
    let together = render(r.context(&est, Some(3e-9), 16).unwrap());
    let by_bounce = render(r.context_searching(&est, Some(3e-9), 16, IndirectSearch::ByBounce).unwrap());
    let max = together.iter().flatten().fold(0.0f32, |m, v| m.max(*v));
    assert!(max > 0.0 && frame.pixels.iter().flatten().any(|v| *v > 0.0));
    for (a, b) in together.iter().zip(&by_bounce) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-5 * max, "{a:?} vs {b:?}");
        }
    }
}
