//! Scenes with known answers and the plumbing to map and probe them.
//!
//! All scenes are in metres with c = 299 792 458 units/s, so s (path length)
//! is in metres and t = s / c. The formulas each scene is checked against
//! are copied into the test that uses them.

use glam::Vec3;
use slowlight::base::units::C_METRES_PER_SECOND;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::estimate::{Estimator, EstimatorSettings, Kernel, PhotonFilter, Quantity};
use slowlight::map::{MappedPhotons, Neighbours, Photon, PhotonMap, PhotonTree};
use slowlight::pipeline::World;
use slowlight::scene::parser::{parse_str, LoadOptions};
use slowlight::scene::Scene;

pub const C: f64 = C_METRES_PER_SECOND;

/// A small lamp: 0.1 m square `light` polygon of L = 100 W/sr/m² at
/// height 2 m facing down, over a square diffuse floor of half-width
/// `half` (ρ = 0.5) facing up. Power Φ = π·L·A = π W.
pub fn lamp_over_floor(half: f32) -> String {
    format!(
        "void light lamp 0 0 3 100 100 100
void plastic grey 0 0 5 0.5 0.5 0.5 0 0
lamp polygon emitter 0 0 12  -0.05 -0.05 2  -0.05 0.05 2  0.05 0.05 2  0.05 -0.05 2
grey polygon floor 0 0 12  {m} {m} 0  {h} {m} 0  {h} {h} 0  {m} {h} 0
",
        h = half,
        m = -half
    )
}

pub const LAMP_RADIANCE: f64 = 100.0;
pub const LAMP_AREA: f64 = 0.01;
pub const LAMP_HEIGHT: f64 = 2.0;

/// An integrating sphere: a `bubble` of radius `R_SPHERE` (normals inward)
/// with a grey plastic wall of reflectance `RHO_SPHERE`, lit by a tiny
/// `light` sphere of radius 0.01 m at the centre.
pub fn integrating_sphere() -> String {
    format!(
        "void plastic wall 0 0 5 {r} {r} {r} 0 0
void light bulbmat 0 0 3 1000 1000 1000
wall bubble shell 0 0 4 0 0 0 {big}
bulbmat sphere bulb 0 0 4 0 0 0 0.01
",
        r = RHO_SPHERE,
        big = R_SPHERE
    )
}

pub const R_SPHERE: f64 = 1.0;
pub const RHO_SPHERE: f64 = 0.5;

/// Parses a test scene (a failure here is a bug in the test).
pub fn scene(text: &str) -> Scene {
    parse_str(text, "<analytic>", &LoadOptions::default()).expect("test scene parses")
}

/// The scene ready to trace (a failure here is a bug in the test).
pub fn world(scene: &Scene) -> World {
    World::new(scene.clone(), Backend::Bvh).expect("accelerator")
}

/// Traces about `stored` photons with `seed` into a map, on the current rayon pool.
pub fn map(scene: &Scene, stored: u64, seed: u64) -> PhotonMap {
    let mut settings = MapSettings::new(stored, C);
    settings.trace.seed = seed;
    settings.command_line = "tests/analytic".into();
    PhotonMap::build(&world(scene), &settings).expect("map builds")
}

/// Estimator settings in metres with no radius bound (pure N nearest).
pub fn settings(n: usize, kernel: Kernel, time_scale: f32) -> EstimatorSettings {
    EstimatorSettings {
        n,
        max_radius: f32::INFINITY,
        kernel,
        time_scale,
        c: C,
        meters_per_unit: 1.0,
        late_factor: 1,
    }
}

/// A probe: one estimator and its scratch space.
pub struct Probe<'a> {
    pub est: Estimator<'a, MappedPhotons>,
    pub nb: Neighbours,
}

impl<'a> Probe<'a> {
    pub fn new(tree: &'a PhotonTree<MappedPhotons>, settings: EstimatorSettings, filter: PhotonFilter) -> Self {
        let nb = Neighbours::with_capacity(settings.n);
        Probe {
            est: Estimator::new(tree, settings, filter),
            nb,
        }
    }

    /// Grey estimate (mean of the channels) at `x`, normal `n`, time `t` seconds.
    pub fn at(&mut self, q: Quantity, x: Vec3, n: Vec3, t: f64) -> f64 {
        let v = self.est.irradiance(q, x, n, t, &mut self.nb);
        (v[0] as f64 + v[1] as f64 + v[2] as f64) / 3.0
    }

    /// Search radius of the last estimate (N-th neighbour distance).
    pub fn radius(&self) -> f64 {
        (self.nb.max_dist2() as f64).sqrt()
    }
}

/// Mean flux of a photon over the channels, W.
pub fn flux(p: &Photon) -> f64 {
    p.flux().iter().map(|&f| f as f64).sum::<f64>() / 3.0
}

/// Mean of the three channels of a power.
pub fn grey(p: [f64; 3]) -> f64 {
    (p[0] + p[1] + p[2]) / 3.0
}

/// `m` points spread evenly over a sphere of radius `r` (Fibonacci lattice),
/// each with the inward normal.
pub fn sphere_points(m: usize, r: f32) -> Vec<(Vec3, Vec3)> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..m)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / m as f32;
            let rho = (1.0 - z * z).sqrt();
            let phi = golden * i as f32;
            let u = Vec3::new(rho * phi.cos(), rho * phi.sin(), z);
            (u * r, -u)
        })
        .collect()
}

/// `m` points on the floor on a circle of radius `rho` about the origin.
pub fn ring(m: usize, rho: f32) -> Vec<Vec3> {
    (0..m)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / m as f32;
            Vec3::new(rho * a.cos(), rho * a.sin(), 0.0)
        })
        .collect()
}

/// Mean and standard error of the mean.
pub fn mean_sem(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, (var / n).sqrt())
}

/// Six polygons of an axis-aligned box from `lo` to `hi`, normals outward
/// (or inward for a room), in Radiance's counter-clockwise convention.
pub fn box_polygons(material: &str, name: &str, lo: [f64; 3], hi: [f64; 3], inward: bool) -> String {
    let mut out = String::new();
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for (side, plane) in [(1.0, hi[a]), (-1.0, lo[a])] {
            // (b, c) counter-clockwise seen from +a gives the normal +a.
            let mut quad: Vec<[f64; 3]> = [(lo[b], lo[c]), (hi[b], lo[c]), (hi[b], hi[c]), (lo[b], hi[c])]
                .iter()
                .map(|&(u, v)| {
                    let mut p = [0.0; 3];
                    p[a] = plane;
                    p[b] = u;
                    p[c] = v;
                    p
                })
                .collect();
            if (side < 0.0) != inward {
                quad.reverse();
            }
            let coords: Vec<String> = quad.iter().flat_map(|p| p.iter().map(|v| v.to_string())).collect();
            out.push_str(&format!(
                "{material} polygon {name}_{a}{side} 0 0 12 {}\n",
                coords.join(" ")
            ));
        }
    }
    out
}

/// Fails unless |got/want − 1| < tol; prints the comparison either way
/// (visible with `--nocapture`), so a run reports every measured value.
pub fn check_rel(what: &str, got: f64, want: f64, tol: f64) {
    let err = got / want - 1.0;
    eprintln!(
        "{what}: {got:.6e} vs {want:.6e}: {:+.3} % (tolerance {:.3} %)",
        err * 100.0,
        tol * 100.0
    );
    assert!(
        err.abs() < tol,
        "{what}: {got:.6e}, expected {want:.6e} within {:.3} %",
        tol * 100.0
    );
}

/// Fails unless |got − want| < tol; prints the comparison either way.
pub fn check_abs(what: &str, got: f64, want: f64, tol: f64) {
    eprintln!(
        "{what}: {got:.6e} vs {want:.6e}: {:+.3e} (tolerance {tol:.1e})",
        got - want
    );
    assert!(
        (got - want).abs() < tol,
        "{what}: {got:.6e}, expected {want:.6e} within {tol:.1e}"
    );
}
