//! Light slows down in glass: a `dielectric` slab of index n and thickness
//! d between the lamp and the floor adds (n − 1)·d of optical path to the
//! straight-down route, the fastest one (Fermat), and to the mean of the
//! photons near it.

use crate::support::*;
use glam::Vec2;

const N_GLASS: f64 = 1.5;
const THICKNESS: f64 = 0.5;
/// Radius of the disc under the lamp whose photons are compared.
const DISC: f32 = 0.2;

/// The lamp-over-floor scene with, optionally, a 10 m wide slab of
/// dielectric from z = 0.5 to z = 1.0 m (a closed box, normals outward).
fn slab_scene(with_slab: bool) -> String {
    let mut text = lamp_over_floor(3.0);
    if with_slab {
        text.push_str(&format!("void dielectric glass 0 0 5 1 1 1 {N_GLASS} 0\n"));
        text.push_str(&box_polygons(
            "glass",
            "slab",
            [-5.0, -5.0, 0.5],
            [5.0, 5.0, 0.5 + THICKNESS],
            false,
        ));
    }
    text
}

/// Earliest and mean path length of the unscattered photons in the disc:
/// bounce 0 without the slab, and with it caustic photons of bounce 2 (in
/// and out by refraction, each a bounce; a Fresnel reflection adds more).
fn under_lamp(with_slab: bool) -> (f64, f64, usize) {
    let bounce = if with_slab { 2 } else { 0 };
    let m = map(&scene(&slab_scene(with_slab)), 300_000, 7);
    let s: Vec<f64> = m
        .tree
        .photons()
        .iter()
        .filter(|p| p.bounce() == bounce && p.caustic() == with_slab && Vec2::new(p.pos().x, p.pos().y).length() < DISC)
        .map(|p| p.s() as f64)
        .collect();
    let min = s.iter().cloned().fold(f64::INFINITY, f64::min);
    (min, s.iter().sum::<f64>() / s.len() as f64, s.len())
}

#[test]
fn dielectric_slab_delays_by_n_minus_one_times_d() {
    let (min0, mean0, n0) = under_lamp(false);
    let (min1, mean1, n1) = under_lamp(true);
    assert!(n0 > 1000 && n1 > 1000, "too few photons under the lamp: {n0}, {n1}");
    let want = (N_GLASS - 1.0) * THICKNESS;
    // The earliest of >1000 photons is within ~(0.2/√1000)²/4 m of the
    // straight path in both scenes: 1 mm.
    check_abs(
        "slab: delay of the earliest arrival (m of path) vs (n−1)d",
        min1 - min0,
        want,
        1e-3,
    );
    // Mean over the disc: the extra path of an offset δ is δ²/(2·L), with
    // L = 2 m in air and (h − d) + d/n = 1.83 m through the slab: the
    // means differ by ≈ 0.02·(1/3.67 − 1/4) = 0.5 mm more than (n−1)d.
    // Their statistical error is < 0.2 mm: allow 1 % of the delay.
    check_abs(
        "slab: delay of the mean arrival (m of path) vs (n−1)d",
        mean1 - mean0,
        want,
        0.01 * want,
    );
}
