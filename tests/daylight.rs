//! Daylight: native skies as photon emitters, checked against the analytic
//! overcast-sky irradiance, and photon ports checked against emission over
//! the whole scene (same answer, less noise).
//!
//! Scenes are in metres with c = 299 792 458 units/s.

use glam::Vec3;
use slowlight::base::photon::Photon;
use slowlight::base::units::C_METRES_PER_SECOND;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::estimate::{Estimator, EstimatorSettings, Kernel, PhotonFilter, Quantity};
use slowlight::map::{Neighbours, PhotonMap};
use slowlight::photons::distant::{PortSide, PortSpec};
use slowlight::pipeline::{EstimateConfig, QuantityKind, Renderer, World};
use std::sync::Arc;
use slowlight::scene::parser::{parse_str, LoadOptions};
use slowlight::scene::Scene;

const C: f64 = C_METRES_PER_SECOND;

fn scene(text: &str) -> Scene {
    parse_str(text, "<daylight>", &LoadOptions::default()).expect("test scene parses")
}

fn map(scene: &Scene, stored: u64, seed: u64, ports: &[PortSpec]) -> PhotonMap {
    let world = World::new(scene.clone(), Backend::Bvh).expect("accelerator");
    let mut settings = MapSettings { command_line: "tests/daylight".into(), ports: ports.to_vec(), ..MapSettings::new(stored, C) };
    settings.trace.seed = seed;
    PhotonMap::build(&world, &settings).expect("map builds")
}

/// Steady irradiance (mean of R, G, B) at `x` facing `n`.
fn irradiance(m: &PhotonMap, x: Vec3, n: Vec3, settings: EstimatorSettings, filter: PhotonFilter) -> f64 {
    let est = Estimator::new(&m.tree, settings, filter);
    let mut scratch = Neighbours::with_capacity(1024);
    let e = est.irradiance(Quantity::Steady, x, n, 0.0, &mut scratch);
    (e[0] + e[1] + e[2]) as f64 / 3.0
}

fn knn(n: usize) -> EstimatorSettings {
    EstimatorSettings {
        n,
        max_radius: f32::INFINITY,
        kernel: Kernel::Box,
        time_scale: 1.0,
        c: C,
        meters_per_unit: 1.0,
        late_factor: 1,
    }
}

/// A fixed-radius box estimate (n far above the photons inside `r`), so
/// maps of different densities are smoothed alike.
fn disk(r: f32) -> EstimatorSettings {
    EstimatorSettings {
        n: 1 << 20,
        max_radius: r,
        ..knn(1)
    }
}

#[test]
fn overcast_sky_on_open_ground_matches_seven_ninths_pi_lz() {
    // CIE overcast L(θ) = Lz (1 + 2 cos θ) / 3 gives E = ∫ L cos θ dω =
    // (7π/9) Lz = 80.27 W/m² for gensky's Lz = 32.85; Radiance's rtrace -I
    // gives 80.19 (the horizon blend with the ground value). Photons are
    // stored at their first hit, so the direct (bounce 0) estimate does not
    // depend on the ground's reflectance.
    let s = scene(
        "!gensky 3 21 12 -c -a 40 -o 105 -m 105
skyfunc glow skyglow 0 0 4 1 1 1 0
skyglow source sky 0 0 4 0 0 1 180
void plastic ground 0 0 5 .2 .2 .2 0 0
ground polygon floor 0 0 12  -100 -100 0  100 -100 0  100 100 0  -100 100 0
",
    );
    let m = map(&s, 300_000, 1, &[]);
    assert_eq!(m.header.sources.len(), 1);
    assert_eq!(m.header.sources[0].name, "sky");
    assert!(m.header.time_origin.contains("plane wavefront"), "{}", m.header.time_origin);
    let direct = PhotonFilter {
        sources: None,
        bounces: Some((0, 0)),
        caustic: false,
    };
    // Average a few well-separated points: each is a 3000-photon estimate (1.8 %).
    let pts = [
        Vec3::ZERO,
        Vec3::new(30.0, 0.0, 0.0),
        Vec3::new(-20.0, 25.0, 0.0),
        Vec3::new(0.0, -30.0, 0.0),
    ];
    let e: f64 = pts
        .iter()
        .map(|&p| irradiance(&m, p, Vec3::Z, knn(3000), direct.clone()))
        .sum::<f64>()
        / pts.len() as f64;
    let analytic = 7.0 * std::f64::consts::PI / 9.0 * 32.85;
    assert!((analytic - 80.27).abs() < 0.01);
    assert!(
        (e / 80.19 - 1.0).abs() < 0.03,
        "horizontal irradiance {e:.2} W/m², Radiance 80.19, analytic {analytic:.2}"
    );
}

#[test]
fn sun_irradiance_normal_to_the_beam_is_radiance_times_solid_angle() {
    // A 0.533-degree sun of L = 1e6 straight overhead: E = L · 2π(1 − cos α/2).
    let s = scene(
        "void light solar 0 0 3 1e6 1e6 1e6
solar source sun 0 0 4 0 0 1 0.533
void plastic ground 0 0 5 .2 .2 .2 0 0
ground polygon floor 0 0 12  -10 -10 0  10 -10 0  10 10 0  -10 10 0
",
    );
    let m = map(&s, 100_000, 2, &[]);
    let expect = 1e6 * std::f64::consts::TAU * (1.0 - (0.533f64.to_radians() / 2.0).cos());
    let direct = PhotonFilter {
        sources: None,
        bounces: Some((0, 0)),
        caustic: false,
    };
    let e = irradiance(&m, Vec3::new(1.0, 2.0, 0.0), Vec3::Z, knn(2000), direct);
    assert!((e / expect - 1.0).abs() < 0.06, "{e:.3} vs {expect:.3} W/m²");
    // The disk touches the sphere around the floor on the sun's side: the
    // floor (z = 0) is R_s below that plane, so the first photons arrive at R_s / c.
    let r_s = (20f64 * 20.0 * 2.0).sqrt() / 2.0;
    let s_min = m.tree.photons().iter().map(|p| p.s()).fold(f32::INFINITY, f32::min) as f64;
    assert!((s_min / r_s - 1.0).abs() < 0.01, "first arrival at s = {s_min}, R_s = {r_s}");
}

/// A closed 4 × 5 × 3 m room (floor at z = 0.05) with a 2 × 1.2 m opening
/// in its south wall, on a 30 × 30 m ground, under a clear sky with sun
/// (March 21, noon, 40° N: the sun patch lies on the floor) and a ground
/// glow. The opening holds an antimatter port facing into the room (+y).
const ROOM: &str = "!gensky 3 21 12 +s -a 40 -o 105 -m 105
skyfunc glow skyglow 0 0 4 1 1 1 0
skyglow source sky 0 0 4 0 0 1 180
skyfunc glow groundglow 0 0 4 1 1 1 0
groundglow source ground 0 0 4 0 0 -1 180
void plastic wall 0 0 5 .6 .6 .6 0 0
void plastic earth 0 0 5 .25 .25 .25 0 0
void antimatter port 1 void 0 0
earth polygon terrain 0 0 12  -13 -12.5 0  17 -12.5 0  17 17.5 0  -13 17.5 0
wall polygon floor 0 0 12  0 0 .05  4 0 .05  4 5 .05  0 5 .05
wall polygon ceiling 0 0 12  0 0 3  0 5 3  4 5 3  4 0 3
wall polygon west 0 0 12  0 0 0  0 0 3  0 5 3  0 5 0
wall polygon east 0 0 12  4 0 0  4 5 0  4 5 3  4 0 3
wall polygon north 0 0 12  0 5 0  0 5 3  4 5 3  4 5 0
wall polygon s_low 0 0 12  0 0 0  4 0 0  4 0 1  0 0 1
wall polygon s_high 0 0 12  0 0 2.2  4 0 2.2  4 0 3  0 0 3
wall polygon s_left 0 0 12  0 0 1  1 0 1  1 0 2.2  0 0 2.2
wall polygon s_right 0 0 12  3 0 1  4 0 1  4 0 2.2  3 0 2.2
port polygon window 0 0 12  1 0 1  1 0 2.2  3 0 2.2  3 0 1
";

/// The test scenes' photon port: modifier `port`, emitting forwards.
fn port() -> [PortSpec; 1] {
    [PortSpec { modifier: "port".into(), side: PortSide::Forward }]
}

fn room() -> Scene {
    scene(ROOM)
}

#[test]
fn ports_give_the_same_interior_light_with_less_noise() {
    let s = room();
    let ports = port();
    // Floor in the sun patch, floor in the shade, back wall, ceiling.
    let probes = [
        (Vec3::new(2.0, 1.4, 0.05), Vec3::Z),
        (Vec3::new(2.0, 3.8, 0.05), Vec3::Z),
        (Vec3::new(2.0, 5.0, 1.5), -Vec3::Y),
        (Vec3::new(2.0, 2.5, 3.0), -Vec3::Z),
    ];
    let seeds = 4;
    let run = |ports: &[PortSpec], stored: u64| -> (Vec<Vec<f64>>, u64) {
        let mut emitted = 0;
        let per_seed = (0..seeds)
            .map(|seed| {
                let m = map(&s, stored, 10 + seed, ports);
                emitted = m.header.emitted;
                probes
                    .iter()
                    .map(|&(p, n)| irradiance(&m, p, n, disk(0.4), PhotonFilter::default()))
                    .collect()
            })
            .collect();
        (per_seed, emitted)
    };
    let (open, emitted_open) = run(&[], 600_000);
    let (ported, emitted_ported) = run(&ports, 600_000);
    let stats = |v: &[Vec<f64>], k: usize| {
        let xs: Vec<f64> = v.iter().map(|r| r[k]).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
        (mean, (var / xs.len() as f64).sqrt())
    };
    let mut report = format!("emitted without ports {emitted_open}, with ports {emitted_ported}\n");
    let (mut rel_open, mut rel_ported) = (0.0, 0.0);
    for k in 0..probes.len() {
        let (m0, e0) = stats(&open, k);
        let (m1, e1) = stats(&ported, k);
        report += &format!("probe {k}: without {m0:.2} ± {e0:.2}, with ports {m1:.2} ± {e1:.2} W/m²\n");
        rel_open += e0 / m0;
        rel_ported += e1 / m1;
        let sigma = (e0 * e0 + e1 * e1).sqrt();
        assert!((m0 - m1).abs() < 4.0 * sigma + 0.02 * m0, "ports biased at probe {k}:\n{report}");
    }
    eprintln!("{report}");
    assert!(rel_ported < rel_open / 2.0, "ports should cut the noise:\n{report}");
}

/// The light that the ground reflects in through a window comes from the
/// outside photons, which carry the whole sky's and sun's power over the
/// emission disk: each would enter far heavier than a port photon, and a
/// few of them would make the discs of a cube's late frames. Their first
/// reflection in front of the port splits them, so that they enter no
/// heavier than the port's own photons (the light they carry is checked
/// unbiased by `ports_give_the_same_interior_light_with_less_noise`).
#[test]
fn light_reflected_in_through_a_port_enters_as_light_as_the_ports_photons() {
    let s = room();
    let ports = port();
    let m = map(&s, 400_000, 5, &ports);
    let index = |name: &str| m.header.sources.iter().position(|i| i.name == name).unwrap() as u16;
    let (outside, window) = (index("sun@outside"), index("sun@window"));
    // Within the room's walls and on their inner faces (a wall's outer face
    // keeps photons whose normal points away from the room's centre).
    let inside = |p: &Photon| {
        let x = p.pos();
        let within = x.x > -0.01 && x.x < 4.01 && x.y > -0.01 && x.y < 5.01 && x.z > 0.04 && x.z < 3.01;
        within && p.normal().dot(Vec3::new(2.0, 2.5, 1.5) - x) > 0.0
    };
    let mean_flux = |src: u16, bounce: u8| {
        let (mut sum, mut count) = (0.0, 0usize);
        for p in m.tree.photons().iter().filter(|p| p.source() == src && p.bounce() == bounce && inside(p)) {
            sum += p.flux().iter().sum::<f32>() as f64 / 3.0;
            count += 1;
        }
        (sum / count.max(1) as f64, count)
    };
    let (reflected, n_reflected) = mean_flux(outside, 1);
    let (port, n_port) = mean_flux(window, 0);
    let ratio = reflected / port;
    eprintln!("{n_reflected} reflected-in photons of {reflected:.3e} W, {n_port} port photons of {port:.3e} W: ratio {ratio:.2}");
    assert!(n_reflected > 1000 && n_port > 1000, "too few photons to compare: {n_reflected}, {n_port}");
    assert!(ratio < 2.0, "reflected-in photons {ratio:.2} times as heavy as the port's");
}

#[test]
fn port_maps_name_one_source_per_distant_source_and_opening() {
    let s = room();
    let ports = port();
    let m = map(&s, 20_000, 3, &ports);
    let names: Vec<(&str, &str)> = m.header.sources.iter().map(|i| (i.name.as_str(), i.modifier.as_str())).collect();
    assert_eq!(
        names,
        [
            ("sun@outside", "sun"),
            ("sun@window", "sun"),
            ("sky@outside", "sky"),
            ("sky@window", "sky"),
            ("ground@outside", "ground"),
            ("ground@window", "ground")
        ]
    );
    // Direct sun through the window: E⊥ · A · (−ω·n) with ω the sun direction.
    let sun = &s.surfaces[s.distant[0] as usize];
    let slowlight::scene::Shape::Source { dir, angle } = sun.shape else {
        panic!()
    };
    let omega = std::f64::consts::TAU * (1.0 - (angle as f64 * 0.5).to_radians().cos());
    let l = match s.material(sun.material.unwrap()) {
        slowlight::scene::Material::Light { color } => color[0] as f64,
        _ => panic!(),
    };
    let expect = l * omega * 2.4 * (-dir.normalize().y as f64);
    let got = m.header.sources[1].power[0];
    assert!(
        (got / expect - 1.0).abs() < 1e-3,
        "sun through the window {got} W, expected {expect}"
    );
    // A port facing away from every source is an error, not an empty map.
    let s2 = scene("void light solar 0 0 3 1 1 1\nsolar source sun 0 0 4 0 0 1 1\nvoid antimatter port 1 void 0 0\nvoid plastic g 0 0 5 .5 .5 .5 0 0\ng polygon f 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\nport polygon p 0 0 12 -1 -1 1 1 -1 1 1 1 1 -1 1 1\n");
    let world = World::new(s2, Backend::Bvh).unwrap();
    let build = |ports: &[PortSpec]| PhotonMap::build(&world, &MapSettings { ports: ports.to_vec(), ..MapSettings::new(1000, C) });
    let e = build(&ports).err().expect("port faces up, sun above").to_string();
    assert!(e.contains("normals must point into the interior"), "{e}");
    let e = build(&[PortSpec { modifier: "nope".into(), side: PortSide::Forward }]).err().unwrap().to_string();
    assert!(e.contains("'nope' is not used by any surface"), "{e}");
}

/// Steady irradiance (mean of R, G, B) at each point from a renderer over
/// `scene` and its map: shadow rays for direct light where `direct` allows.
fn rendered(s: &Scene, m: PhotonMap, points: &[(Vec3, Vec3)], cfg: &EstimateConfig, time: Option<f64>) -> Vec<f64> {
    let world = Arc::new(World::new(s.clone(), Backend::Bvh).expect("accelerator"));
    let r = Renderer::new(world, Arc::new(m));
    let e = r.irradiance(points, cfg, time).expect("irradiance");
    e.iter().map(|v| (v[0] + v[1] + v[2]) as f64 / 3.0).collect()
}

/// A lone floor: what it reflects leaves the scene, so there is no indirect
/// light and the estimate is the shadow rays' alone.
const FLOOR: &str = "void plastic grey 0 0 5 .2 .2 .2 0 0
grey polygon floor 0 0 12  -10 -10 0  10 -10 0  10 10 0  -10 10 0
";

#[test]
fn sky_shadow_rays_through_a_port_stay_exact_right_behind_it() {
    // A uniform sky (L = 1) through a 2 × 2 m opening (the port) in a black
    // room's ceiling: at h below its centre E = π L F, F the view factor of
    // the opening. Sampling the port by area alone is unbounded as h → 0
    // (the office's blinds right behind its window threw fireflies of 2.6×).
    let s = scene("void glow sky 0 0 4 1 1 1 0\nsky source dome 0 0 4 0 0 1 180\n\
        void plastic black 0 0 5 0 0 0 0 0\nvoid plastic dim 0 0 5 .01 .01 .01 0 0\nvoid antimatter port 1 void 0 0\n\
        dim polygon floor 0 0 12  0 0 0  4 0 0  4 4 0  0 4 0\n\
        black polygon w1 0 0 12  0 0 0  0 0 3  4 0 3  4 0 0\nblack polygon w2 0 0 12  4 0 0  4 0 3  4 4 3  4 4 0\n\
        black polygon w3 0 0 12  4 4 0  4 4 3  0 4 3  0 4 0\nblack polygon w4 0 0 12  0 4 0  0 4 3  0 0 3  0 0 0\n\
        black polygon c1 0 0 12  0 0 3  0 4 3  1 4 3  1 0 3\nblack polygon c2 0 0 12  3 0 3  3 4 3  4 4 3  4 0 3\n\
        black polygon c3 0 0 12  1 0 3  1 1 3  3 1 3  3 0 3\nblack polygon c4 0 0 12  1 3 3  1 4 3  3 4 3  3 3 3\n\
        port polygon opening 0 0 12  1 1 3  1 3 3  3 3 3  3 1 3\n");
    let ports = port();
    let m = map(&s, 20_000, 1, &ports);
    // View factor from a point at height h below a corner of an a × b rectangle parallel to it.
    let corner = |a: f64, b: f64, h: f64| {
        let (x, y) = (a / h, b / h);
        let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
        (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / std::f64::consts::TAU
    };
    let hs = [0.01, 0.03, 0.1, 0.3, 1.0];
    let pts: Vec<(Vec3, Vec3)> = hs.iter().map(|&h| (Vec3::new(2.0, 2.0, 3.0 - h as f32), Vec3::Z)).collect();
    let cfg = EstimateConfig { gather: Some(0), ..EstimateConfig::default() };
    let e = rendered(&s, m, &pts, &cfg, None);
    for (h, v) in hs.iter().zip(e) {
        let expect = std::f64::consts::PI * 4.0 * corner(1.0, 1.0, *h);
        assert!((v / expect - 1.0).abs() < 0.03, "h = {h} m: {v:.4} vs {expect:.4} W/m²");
    }
}

#[test]
fn shadow_rays_give_a_tilted_sun_exactly_e_cos_theta() {
    // L = 1e6 in a 0.5° disc from 40° off the zenith: E = L Ω cos 40°.
    let (th, ph) = (40f64.to_radians(), 0.7f64);
    let w = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
    let s = scene(&format!("void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} {} {} 0.5\n{FLOOR}", w[0], w[1], w[2]));
    let omega = std::f64::consts::TAU * (1.0 - (0.25f64.to_radians()).cos());
    let expect = 1e6 * omega * th.cos();
    let pts = [(Vec3::new(1.0, 2.0, 0.0), Vec3::Z), (Vec3::new(-3.0, 0.5, 0.0), Vec3::Z)];
    let e = rendered(&s, map(&s, 20_000, 1, &[]), &pts, &EstimateConfig::default(), None);
    for v in e {
        assert!((v / expect - 1.0).abs() < 1e-4, "{v:.4} vs {expect:.4} W/m²");
    }
}

#[test]
fn shadow_rays_give_a_uniform_sky_pi_l_on_a_horizontal_plane() {
    let s = scene(&format!("void glow skyglow 0 0 4 2 2 2 0\nskyglow source sky 0 0 4 0 0 1 180\n{FLOOR}"));
    let pts = [(Vec3::new(1.0, 2.0, 0.0), Vec3::Z), (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.866, 0.0, 0.5))];
    let m = map(&s, 20_000, 1, &[]);
    let no_gather = EstimateConfig { gather: Some(0), ..EstimateConfig::default() };
    let e = rendered(&s, m, &pts, &no_gather, None);
    let pi_l = std::f64::consts::PI * 2.0;
    assert!((e[0] / pi_l - 1.0).abs() < 1e-4, "horizontal: {:.5} vs {pi_l:.5}", e[0]);
    // Tilted 60° from the zenith: the sky fills (1 + cos 60°)/2 of its view.
    let tilted = pi_l * 0.75;
    assert!((e[1] / tilted - 1.0).abs() < 0.02, "tilted: {:.5} vs {tilted:.5}", e[1]);
    // With the default gather the tilted point also sees the floor below
    // its horizon, of radiance ρ L (the floor gets π L): + ρ π L (1 − cos 60°)/2.
    let e = rendered(&s, map(&s, 20_000, 1, &[]), &pts[1..], &EstimateConfig::default(), None);
    let with_floor = pi_l * (0.75 + 0.2 * 0.25);
    assert!((e[0] / with_floor - 1.0).abs() < 0.02, "tilted, gathered: {:.5} vs {with_floor:.5}", e[0]);
}

#[test]
fn shadow_ray_sun_arrives_on_the_photons_wavefront() {
    // The sun's plane wave reaches floor points at times that differ by
    // (p1 − p2)·ω / c, and a direct photon landing at p carries the path
    // length of the shadow-ray arrival there (to the disc's spread).
    let w = Vec3::new(0.5, -0.3, 0.8124).normalize();
    let s = scene(&format!("void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} {} {} 0.5\n{FLOOR}", w.x, w.y, w.z));
    let m = map(&s, 50_000, 3, &[]);
    // The direct photon nearest the emission sphere's centre (the floor's
    // middle): its own direction in the disc moves it off the mean arrival
    // by at most |x − C| sin(α/2) / c there.
    let photon = *m.tree.photons().iter().filter(|p| p.bounce() == 0).min_by(|a, b| a.pos().length().total_cmp(&b.pos().length())).expect("a direct photon");
    let spread = photon.pos().length() as f64 * 0.25f64.to_radians().sin() / C;
    let pts = [Vec3::new(-8.0, -8.0, 0.0), Vec3::new(7.0, 6.0, 0.0), photon.pos()];
    let world = Arc::new(World::new(s.clone(), Backend::Bvh).expect("accelerator"));
    let r = Renderer::new(world, Arc::new(m));
    let step = EstimateConfig { quantity: Some(QuantityKind::Step), ..EstimateConfig::default() };
    // The arrival: where the step crosses half its final value (bisection to 1 fs).
    let arrival = |p: Vec3| {
        let full = r.irradiance(&[(p, Vec3::Z)], &step, Some(1e-6)).unwrap()[0][0];
        let (mut lo, mut hi) = (0.0f64, 1e-6);
        while hi - lo > 1e-15 {
            let mid = 0.5 * (lo + hi);
            if r.irradiance(&[(p, Vec3::Z)], &step, Some(mid)).unwrap()[0][0] < 0.5 * full {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let t: Vec<f64> = pts.iter().map(|&p| arrival(p)).collect();
    let geometric = (pts[0] - pts[1]).dot(w) as f64 / C;
    assert!(((t[1] - t[0]) - geometric).abs() < 1e-12, "difference {:.6e} s vs {:.6e} s", t[1] - t[0], geometric);
    let photon_t = photon.s() as f64 / C;
    assert!(spread < 1e-11 && (t[2] - photon_t).abs() < spread + 1e-13, "shadow-ray arrival {:.6e} s vs the photon's {:.6e} s", t[2], photon_t);
}

/// A large wall (x = 0, facing +x, ρ = 0.5) under a sun from `w` (w.x > 0)
/// and nothing else: a point p = (d, 0, 0) facing the wall gets no direct
/// light, only the wall's reflection.
fn sunlit_wall(w: Vec3) -> Scene {
    scene(&format!(
        "void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} {} {} 0.5\n\
         void plastic white 0 0 5 .5 .5 .5 0 0\n\
         white polygon wall 0 0 12  0 -200 -200  0 200 -200  0 200 200  0 -200 200\n",
        w.x, w.y, w.z
    ))
}

#[test]
fn gather_of_a_sunlit_wall_gives_rho_e_and_arrives_after_the_bounce_path() {
    let w = Vec3::new(0.6, 0.3, 0.7416).normalize();
    let s = sunlit_wall(w);
    let m = map(&s, 20_000, 5, &[]);
    let sphere = slowlight::photons::distant::EmissionSphere::of(&s).expect("bounds");
    let world = Arc::new(World::new(s.clone(), Backend::Bvh).expect("accelerator"));
    let r = Renderer::new(world, Arc::new(m));
    let d = 1.0f32;
    let (p, n) = (Vec3::new(d, 0.0, 0.0), -Vec3::X);
    // Steady: the 400 m wall fills all but ~1e-5 of p's cosine-weighted
    // hemisphere, so E = ρ E_sun cos θ_wall.
    let omega = std::f64::consts::TAU * (1.0 - (0.25f64.to_radians()).cos());
    let expect = 0.5 * 1e6 * omega * w.x as f64;
    let gather = EstimateConfig { gather: Some(1024), ..EstimateConfig::default() };
    let e = r.irradiance(&[(p, n)], &gather, None).unwrap()[0][0] as f64;
    assert!((e / expect - 1.0).abs() < 2e-3, "gathered {e:.4} vs ρ E cos θ = {expect:.4} W/m²");
    // Without the gather the estimate at p (in mid-air, no photons) is empty.
    let plain = r.irradiance(&[(p, n)], &EstimateConfig { gather: Some(0), ..EstimateConfig::default() }, None).unwrap()[0][0];
    assert_eq!(plain, 0.0);
    // In time: light of the sun's direction ω first leaves the wall at x*
    // where the ray to p mirrors ω, after s(x*) = R − (x* − C)·ω on the
    // wavefront, and takes |x* − p| = d / ω.x more; the earliest over the
    // disc (a fine grid of its directions) is the first light at p.
    let bounce_path = |w: glam::DVec3| {
        let (p, c) = (p.as_dvec3(), sphere.center.as_dvec3());
        let x_star = p + glam::DVec3::new(-w.x, w.y, w.z) * (d as f64 / w.x);
        (sphere.radius as f64 - (x_star - c).dot(w) + d as f64 / w.x) / C
    };
    let axis = w.as_dvec3();
    let (t1, t2) = (axis.any_orthonormal_vector(), axis.cross(axis.any_orthonormal_vector()));
    let half = 0.25f64.to_radians();
    let t_min = (0..=40)
        .flat_map(|i| (0..72).map(move |j| (i as f64 / 40.0 * half, j as f64 * std::f64::consts::TAU / 72.0)))
        .map(|(a, phi)| bounce_path(axis * a.cos() + (t1 * phi.cos() + t2 * phi.sin()) * a.sin()))
        .fold(f64::INFINITY, f64::min);
    let step = EstimateConfig { quantity: Some(QuantityKind::Step), gather: Some(4096), ..EstimateConfig::default() };
    let at = |t: f64| r.irradiance(&[(p, n)], &step, Some(t)).unwrap()[0][0] as f64;
    assert_eq!(at(t_min - 1e-12), 0.0, "light before the bounce path's time");
    // The first light, found by bisection, within 20 ps of it.
    let (mut lo, mut hi) = (t_min - 1e-12, t_min + 1e-9);
    assert!(at(hi) > 0.0);
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if at(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    assert!(hi >= t_min && hi < t_min + 20e-12, "first gathered light at {:.4e} s, bounce path at {t_min:.4e} s", hi);
    // Everything has arrived long after: the step equals the steady value.
    let late = at(t_min + 1e-6);
    assert!((late / e - 1.0).abs() < 2e-3, "step {late:.4} vs steady {e:.4}");
}

#[test]
fn gather_without_shadow_rays_keeps_the_direct_photons_at_the_point() {
    // A lone floor under the sun, direct light from photons (as daylight
    // through glass gets it): every gather ray escapes, so the whole
    // E = L Ω cos θ must come from the direct photons at the point itself
    // (the gather used to drop them and return 0).
    let th = 40f64.to_radians();
    let s = scene(&format!("void light solar 0 0 3 1e6 1e6 1e6\nsolar source sun 0 0 4 {} 0 {} 0.5\n{FLOOR}", th.sin(), th.cos()));
    let omega = std::f64::consts::TAU * (1.0 - (0.25f64.to_radians()).cos());
    let expect = 1e6 * omega * th.cos();
    let m = map(&s, 20_000, 2, &[]);
    let world = Arc::new(World::new(s.clone(), Backend::Bvh).expect("accelerator"));
    let r = Renderer::new(world, Arc::new(m));
    let pts = [(Vec3::new(1.0, 2.0, 0.0), Vec3::Z), (Vec3::new(-3.0, 0.5, 0.0), Vec3::Z)];
    let cfg = EstimateConfig { n: 400, direct: slowlight::pipeline::DirectMode::Photons, gather: Some(256), ..EstimateConfig::default() };
    // 400 photons: relative noise about 1/√400 = 5 %; 4σ.
    for (k, v) in r.irradiance(&pts, &cfg, None).unwrap().iter().enumerate() {
        let e = (v[0] + v[1] + v[2]) as f64 / 3.0;
        assert!((e / expect - 1.0).abs() < 0.2, "point {k}: gathered {e:.4} vs L Ω cos θ = {expect:.4} W/m²");
    }
    // The same at a time: the step long after arrival equals the steady value.
    let steady = r.irradiance(&pts[..1], &cfg, None).unwrap()[0][0] as f64;
    let step = EstimateConfig { quantity: Some(QuantityKind::Step), ..cfg.clone() };
    let late = r.irradiance(&pts[..1], &step, Some(1e-6)).unwrap()[0][0] as f64;
    assert!((late / steady - 1.0).abs() < 1e-3, "step {late:.4} vs steady {steady:.4}");
}

#[test]
fn ports_in_a_room_with_a_mesh_build_a_map() {
    // Ports index the scene's own surfaces; a mesh's triangles (hit indices
    // past them) used to panic the port accelerator ("index out of bounds").
    let mesh = format!("{}/tests/data/mesh/quad.rtm", env!("CARGO_MANIFEST_DIR"));
    let s = scene(&format!("{ROOM}void plastic red 0 0 5 .2 .8 .2 0 0\nvoid plastic blue 0 0 5 .9 .9 .9 0 0\nvoid mesh table 5 {mesh} -t 2 2 0.5 0 0\n"));
    assert!(!s.instances.is_empty(), "the mesh is placed as an instance");
    let ports = port();
    let m = map(&s, 5_000, 1, &ports);
    assert!(m.header.stored >= 5_000);
    // Shadow rays through the ports (the sky's) index them the same way.
    let e = rendered(&s, m, &[(Vec3::new(2.0, 2.5, 3.0), -Vec3::Z)], &EstimateConfig { gather: Some(16), ..EstimateConfig::default() }, None);
    assert!(e[0] > 0.0, "ceiling {e:?}");
}

#[test]
fn a_glazed_port_gives_the_light_of_the_same_glazing_without_ports() {
    // The window is glass and its own port: port photons start outside it
    // and cross it inwards, and used to be dropped as light the port
    // "already carried" (the corpus's trans and office lost 75-97 %).
    let s = scene(&ROOM.replace("void antimatter port 1 void 0 0", "void glass port 0 0 3 .9 .9 .9"));
    let ports = port();
    // Floor in the sun patch, floor in the shade, back wall, ceiling.
    let probes = [
        (Vec3::new(2.0, 1.4, 0.05), Vec3::Z),
        (Vec3::new(2.0, 3.8, 0.05), Vec3::Z),
        (Vec3::new(2.0, 5.0, 1.5), -Vec3::Y),
        (Vec3::new(2.0, 2.5, 3.0), -Vec3::Z),
    ];
    let open = map(&s, 1_000_000, 21, &[]);
    let ported = map(&s, 1_000_000, 22, &ports);
    for (k, &(p, n)) in probes.iter().enumerate() {
        let e0 = irradiance(&open, p, n, disk(1.0), PhotonFilter::default());
        let e1 = irradiance(&ported, p, n, disk(1.0), PhotonFilter::default());
        // Loose: without ports few photons get in (~1 % of 1M; about 150 in
        // a 1 m disc, ±8 %), and the bug lost nearly all the light.
        assert!((e1 / e0 - 1.0).abs() < 0.25, "probe {k}: with ports {e1:.3} vs without {e0:.3} W/m²");
    }
}

#[test]
fn a_port_larger_than_an_antimatter_opening_counts_its_light_once() {
    // The corpus's mirror diorama: a glass pane inside a thick wall, the
    // opening cut by antimatter, the pane the port. Sunlight that crossed
    // the antimatter reached the pane at a t shortened by the crossings,
    // the pane's own port test missed it, and that light came twice.
    let s = scene("void light solar 0 0 3 1e5 1e5 1e5\nsolar source sun 0 0 4 0 -0.6 0.8 0.5\n\
        void plastic wall 0 0 5 .5 .5 .5 0 0\n!genbox wall slab 6 .2 3 | xform -t -3 0 0\n\
        void antimatter hole 1 wall 0 0\n!genbox hole cut 1.2 .22 1.2 | xform -t -.6 -.01 .9\n\
        void glass pane 0 0 3 .9 .9 .9\npane polygon glazing 0 0 12  -2 .1 0  -2 .1 3  2 .1 3  2 .1 0\n\
        wall polygon floor 0 0 12  -3 .2 0  3 .2 0  3 5 0  -3 5 0\n");
    let ports = [PortSpec { modifier: "pane".into(), side: PortSide::Forward }];
    // In the sun patch through the opening (centre about y = 0.1 + 1.5 · 0.75).
    let p = (Vec3::new(0.0, 1.2, 0.0), Vec3::Z);
    assert_eq!(s.surfaces.len(), 15, "the genbox boxes are there");
    let open = map(&s, 400_000, 31, &[]);
    let ported = map(&s, 400_000, 32, &ports);
    let e0 = irradiance(&open, p.0, p.1, disk(0.3), PhotonFilter::default());
    let e1 = irradiance(&ported, p.0, p.1, disk(0.3), PhotonFilter::default());
    // About 2000 photons in the disc without ports (±2.2 %); the bug doubled it.
    assert!(e0 > 1.0 && (e1 / e0 - 1.0).abs() < 0.1, "with ports {e1:.2} vs without {e0:.2} W/m²");
}

/// A closed dark room (2 × 2 × 1 m, walls and ceiling single polygons, the
/// floor 2 cm above the ground that runs under it) in the sun.
const SUNLIT_GROUND_AND_A_DARK_ROOM: &str = "void light solar 0 0 3 1e6 1e6 1e6
solar source sun 0 0 4 0.3 0.2 0.93 0.5
void plastic grey 0 0 5 .5 .5 .5 0 0
grey polygon ground 0 0 12  -10 -10 0  10 -10 0  10 10 0  -10 10 0
grey polygon floor 0 0 12  -1 -1 0.02  1 -1 0.02  1 1 0.02  -1 1 0.02
grey polygon ceiling 0 0 12  -1 -1 1  -1 1 1  1 1 1  1 -1 1
grey polygon south 0 0 12  -1 -1 0  1 -1 0  1 -1 1  -1 -1 1
grey polygon north 0 0 12  -1 1 0  -1 1 1  1 1 1  1 1 0
grey polygon west 0 0 12  -1 -1 0  -1 -1 1  -1 1 1  -1 1 0
grey polygon east 0 0 12  1 -1 0  1 1 0  1 1 1  1 -1 1
";

#[test]
fn sunlit_ground_does_not_leak_into_a_dark_room_through_a_thin_wall() {
    // No light enters the room: every estimate inside is 0. Before the
    // surface test, the floor's lookups within ~0.2 m of the walls took the
    // ground's photons just beyond them (same normal, 2 cm lower), and a
    // gather from the ceiling saw that strip.
    let s = scene(SUNLIT_GROUND_AND_A_DARK_ROOM);
    let m = map(&s, 200_000, 1, &[]);
    let photons = EstimateConfig { direct: slowlight::pipeline::DirectMode::Photons, gather: Some(0), n: 50, ..EstimateConfig::default() };
    // Points 1 cm above their surface, as rtrace -I points often are.
    let pts = [
        (Vec3::new(0.97, 0.0, 0.03), Vec3::Z),  // inside floor by the east wall
        (Vec3::new(0.0, -0.97, 0.03), Vec3::Z), // by the south wall
        (Vec3::new(4.0, 3.0, 0.01), Vec3::Z),   // the ground outside, in the sun
    ];
    let e = rendered(&s, m, &pts, &photons, None);
    assert_eq!(&e[..2], &[0.0, 0.0], "inside");
    // Outside: E = L Ω cos θ from the direct photons (N = 50: 14 % noise,
    // 3σ). The lookup is made on the ground below the point: at the point
    // itself the ground's photons within 0.2 m would be off its surface.
    let omega = std::f64::consts::TAU * (1.0 - (0.25f64.to_radians()).cos());
    let sun = 1e6 * omega * 0.93 / (0.3f64 * 0.3 + 0.2 * 0.2 + 0.93 * 0.93).sqrt();
    assert!((e[2] / sun - 1.0).abs() < 0.42, "ground outside {:.1} vs {sun:.1} W/m²", e[2]);
    // The default estimate (shadow rays, gather) at the inside ceiling.
    let m = map(&s, 200_000, 1, &[]);
    let e = rendered(&s, m, &[(Vec3::new(0.0, 0.0, 0.99), -Vec3::Z)], &EstimateConfig::default(), None);
    assert_eq!(e[0], 0.0, "ceiling");
}
