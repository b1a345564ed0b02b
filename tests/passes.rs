//! Progressive passes (`mkpmap --pass i`, `-ap p0.tpm,p1.tpm,… N`) on the
//! Cornell box: one pass is the plain estimate, the order of the maps does
//! not matter, and 8 passes of 150k photons, each with its bandwidth shrunk
//! by the progressive rule, beat every one of their passes alone against
//! Radiance's converged irradiance at the 14 points of
//! scripts/compare_radiance_cornell.py.

use glam::Vec3;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{EstimateConfig, Passes, Renderer, World};
use std::path::Path;
use std::sync::{Arc, OnceLock};

const C_MM: f64 = 2.99792458e11;
const PASSES: u64 = 8;

/// The 14 points, 0.1 mm in front of their surfaces, and their normals
/// (printed by the comparison script's geometry).
const POINTS: [[f32; 6]; 14] = [
    [447.30144, 0.1, 100.656, 0.0, 1.0, 0.0],
    [148.63392, 0.1, 402.624, 0.0, 1.0, 0.0],
    [500.33984, 0.1, 520.056, 0.0, 1.0, 0.0],
    [55.264, 0.1, 27.96, 0.0, 1.0, 0.0],
    [444.8, 548.7, 111.84, 0.0, -1.0, 0.0],
    [111.2, 548.7, 447.36, 0.0, -1.0, 0.0],
    [386.96, 274.4, 559.1, 0.0, 0.0, -1.0],
    [166.416, 439.04, 559.1, 0.0, 0.0, -1.0],
    [0.1, 274.4, 279.6, 1.0, 0.0, 0.0],
    [553.5, 274.4009, 279.5997, -0.99995766, 0.008745985, -0.002861109],
    [185.5, 165.1, 169.0, 0.0, 1.0, 0.0],
    [368.5, 330.1, 351.25, 0.0, 1.0, 0.0],
    [265.09534, 82.5, 193.03017, 0.9534001, 0.0, 0.3017089],
    [393.03017, 165.0, 431.09534, 0.3017089, 0.0, 0.9534001],
];

/// Radiance's converged irradiance there, W/m² (mean of R, G, B):
/// `rtrace -I -ab 30 -aa 0 -ad 65536 -as 32768 -lr -10 -lw 1e-9`, from
/// docs/radiance-comparison.md (its convergence check agrees within 0.15 %).
const REFERENCE: [f64; 14] = [3.8789, 5.5732, 0.9407, 1.5514, 1.6786, 2.5398, 5.4849, 5.8148, 6.4537, 5.6939, 8.2158, 19.0103, 2.2623, 1.9567];

fn world() -> Arc<World> {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
    Arc::new(World::load(&[scene], &Default::default(), Backend::Bvh).unwrap())
}

/// Pass `i`'s 150k-photon map, each built once.
fn maps() -> &'static (Arc<World>, Vec<Arc<PhotonMap>>) {
    static M: OnceLock<(Arc<World>, Vec<Arc<PhotonMap>>)> = OnceLock::new();
    M.get_or_init(|| {
        let w = world();
        let maps = (0..PASSES)
            .map(|i| {
                let mut s = MapSettings::new(150_000, C_MM);
                s.trace.pass = i;
                Arc::new(PhotonMap::build(&w, &s).unwrap())
            })
            .collect();
        (w, maps)
    })
}

fn passes(which: &[usize]) -> anyhow::Result<Passes> {
    let (w, maps) = maps();
    Passes::new(Some(w.clone()), which.iter().map(|&i| (format!("p{i}.tpm"), maps[i].clone())).collect())
}

fn points() -> Vec<(Vec3, Vec3)> {
    POINTS.iter().map(|p| (Vec3::new(p[0], p[1], p[2]), Vec3::new(p[3], p[4], p[5]))).collect()
}

fn grey(v: [f32; 3]) -> f64 {
    (v[0] as f64 + v[1] as f64 + v[2] as f64) / 3.0
}

/// Relative RMS error against the reference.
fn rms(values: &[[f32; 3]]) -> f64 {
    let sq: f64 = values.iter().zip(REFERENCE).map(|(v, r)| (grey(*v) / r - 1.0).powi(2)).sum();
    (sq / values.len() as f64).sqrt()
}

fn est() -> EstimateConfig {
    EstimateConfig { n: 200, ..EstimateConfig::default() }
}

#[test]
fn one_pass_is_the_plain_estimate_and_order_does_not_matter() {
    let (w, maps) = maps();
    let plain = Renderer::new(w.clone(), maps[0].clone()).irradiance(&points(), &est(), None).unwrap();
    assert_eq!(passes(&[0]).unwrap().irradiance(&points(), &est(), None).unwrap(), plain);
    let ab = passes(&[0, 1, 2]).unwrap().irradiance(&points(), &est(), Some(3e-9)).unwrap();
    let ba = passes(&[2, 0, 1]).unwrap().irradiance(&points(), &est(), Some(3e-9)).unwrap();
    assert_eq!(ab, ba);
}

#[test]
fn passes_converge_past_each_pass_alone() {
    let (w, maps) = maps();
    let single: Vec<f64> = maps.iter().map(|m| rms(&Renderer::new(w.clone(), m.clone()).irradiance(&points(), &est(), None).unwrap())).collect();
    let all: Vec<usize> = (0..PASSES as usize).collect();
    let mean = rms(&passes(&all).unwrap().irradiance(&points(), &est(), None).unwrap());
    let best = single.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(mean < best, "8 passes: RMS {:.2} %, but a single pass reaches {:.2} % (all: {single:.4?})", 100.0 * mean, 100.0 * best);
    let four = rms(&passes(&all[..4]).unwrap().irradiance(&points(), &est(), None).unwrap());
    assert!(mean < four && four < single[0], "RMS of 1, 4, 8 passes: {:.2} %, {:.2} %, {:.2} %", 100.0 * single[0], 100.0 * four, 100.0 * mean);
}

#[test]
fn passes_of_other_maps_or_twice_the_same_are_refused() {
    let (w, maps) = maps();
    let e = passes(&[1, 0, 1]).err().unwrap().to_string();
    assert!(e.contains("are both pass 1"), "{e}");
    let other = Arc::new(PhotonMap::build(w, &MapSettings::new(20_000, C_MM / 1000.0)).unwrap());
    let e = Passes::new(Some(w.clone()), vec![("a.tpm".into(), maps[0].clone()), ("m.tpm".into(), other)]).err().unwrap().to_string();
    assert!(e.contains("m.tpm: not a pass of the same map as a.tpm"), "{e}");
}
