//! The integrating sphere (radius R, Lambertian reflectance ρ = ½, source
//! of power Φ at the centre). The direct light E₀ = Φ/(4πR²) arrives
//! everywhere at s = R; every later bounce is uniform over the wall, so the
//! steady irradiance is E₀/(1 − ρ). Chords from a wall point have the pdf
//! ℓ/(2R²) on [0, 2R], so h(s) decays late as e^(−λs) with
//! 2ρ·[eˣ(x − 1) + 1]/x² = 1, x = 2Rλ: for ρ = ½, x = 1 and the decay rate
//! in time is c/(2R).
//!
//! The tests below also check the time integrals of the estimators: the
//! indirect response is broad (metres of path) compared with the search
//! ball, so ∫h dt must equal the steady irradiance of the same photons.

use crate::support::*;
use glam::Vec3;
use slowlight::map::PhotonMap;
use slowlight::map::estimate::{Kernel, PhotonFilter, PulseShape, Quantity};

const POINTS: usize = 64;
const N: usize = 400;
/// Path-length grid of the h(s) probes, metres.
const S_STEP: f64 = 0.1;
const S_END: f64 = 16.0;

fn sphere_map() -> PhotonMap {
    map(&scene(&integrating_sphere()), 400_000, 3)
}

fn e0(m: &PhotonMap) -> f64 {
    grey(m.header.total_power) / (4.0 * std::f64::consts::PI * R_SPHERE * R_SPHERE)
}

/// Wall-averaged h on the grid s = k·S_STEP, W/m²/s.
fn mean_h(p: &mut Probe, pts: &[(Vec3, Vec3)]) -> Vec<f64> {
    (0..=(S_END / S_STEP) as usize)
        .map(|k| {
            let t = k as f64 * S_STEP / C;
            pts.iter().map(|(x, n)| p.at(Quantity::Density, *x, *n, t)).sum::<f64>() / pts.len() as f64
        })
        .collect()
}

#[test]
fn integrating_sphere_steady_and_arrival() {
    let m = sphere_map();
    let pts = sphere_points(POINTS, R_SPHERE as f32);
    let mut p = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), PhotonFilter::default());

    // Steady: 64 independent estimates of N photons each: 4/√(N·64) = 2.5 %,
    // plus RGBE rounding (1/256).
    let e: Vec<f64> = pts.iter().map(|(x, n)| p.at(Quantity::Steady, *x, *n, 0.0)).collect();
    let (e_mean, _) = mean_sem(&e);
    let want = e0(&m) / (1.0 - RHO_SPHERE);
    let tol = 4.0 / ((N * POINTS) as f64).sqrt() + 1.0 / 256.0;
    check_rel("sphere: wall-mean steady E (W/m²) vs E₀/(1−ρ)", e_mean, want, tol);

    // Direct arrival: bounce-0 photons left the bulb (radius 0.01 m) at
    // t = 0 and reach the wall at s = R ± 0.01 m; nothing arrives earlier.
    for ph in m.tree.photons() {
        let s = ph.s() as f64;
        if ph.bounce() == 0 {
            assert!((s - R_SPHERE).abs() <= 0.0101, "direct photon at s = {s}");
        } else {
            assert!(
                s >= R_SPHERE - 0.0101,
                "bounce-{} photon at s = {s} before the direct light",
                ph.bounce()
            );
        }
    }

    // The density estimate must not rise before the front: direct photons
    // are spread over widths of their own (the ⌈N/4⌉-th neighbour in s,
    // here ~1 mm), not over the kNN ball's tail. Probed on a 1 mm grid;
    // the front itself is ±0.01 m wide (the bulb's radius).
    let fine: Vec<f64> = (0..=200)
        .map(|k| {
            let t = (0.9 + k as f64 * 0.001) * R_SPHERE / C;
            pts.iter().map(|(x, n)| p.at(Quantity::Density, *x, *n, t)).sum::<f64>()
        })
        .collect();
    let peak = fine.iter().cloned().fold(0.0, f64::max);
    let onset = 0.9 + fine.iter().position(|&v| v > 0.05 * peak).unwrap() as f64 * 0.001;
    check_abs("sphere: onset of h, 5 % of peak (m of path) vs R − bulb radius", onset, R_SPHERE - 0.01, 0.005);
    // Earlier than 15 mm before the front only the indirect light's 4D
    // ball reaches back in time (its radius is unbounded here; `-am`
    // bounds it in use): ~1e-4 of the peak.
    let before = fine[..85].iter().cloned().fold(0.0, f64::max) / peak; // s < 0.985 R
    assert!(before < 1e-3, "density {before} of the peak more than 15 mm of path before the front");
}

/// The late tail needs more photons than the rest: at s = 12R only ~1 % of
/// them remain, and with 400k the ball grows past the 60° normal cut-off
/// (chord R), which clips it and steepens the slope by ~5 %. With 1.6M
/// photons and N = 100 the ball stays below 0.6R there.
#[test]
fn integrating_sphere_late_decay_rate() {
    let m = map(&scene(&integrating_sphere()), 1_600_000, 4);
    let pts = sphere_points(POINTS, R_SPHERE as f32);
    let mut p = Probe::new(&m.tree, settings(100, Kernel::Box, 1.0), PhotonFilter::default());
    // Least-squares slope of ln h against t over s ∈ [6R, 12R] (7 to 13
    // bounces, where the higher modes have died out).
    let h = mean_h(&mut p, &pts);
    let (mut sx, mut sy, mut sxx, mut sxy, mut k) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, v) in h.iter().enumerate() {
        let s = i as f64 * S_STEP;
        if (6.0 * R_SPHERE..=12.0 * R_SPHERE).contains(&s) {
            let (x, y) = (s / C, v.ln());
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
            k += 1.0;
        }
    }
    let rate = -(k * sxy - sx * sy) / (k * sxx - sx * sx);
    let want_rate = C / (2.0 * R_SPHERE);
    // Each grid value averages 64 estimates of 100 photons (≤ 1.3 % noise);
    // the photons' own histogram fluctuates by ~2 % in slope between
    // windows and seeds: allow 5 %.
    check_rel("sphere: late decay rate (1/s) vs c/(2R)", rate, want_rate, 0.05);
}

#[test]
fn time_integrals_step_and_pulse_match_steady() {
    let m = sphere_map();
    let pts = sphere_points(POINTS, R_SPHERE as f32);
    let indirect = PhotonFilter {
        sources: None,
        bounces: Some((1, u8::MAX)),
        caustic: false,
    };
    let mut p = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), indirect);

    // ∫h dt of the indirect response (E₀ρ/(1−ρ) = E₀) against steady of
    // the same photons. The tails past s = 16R hold ρ^11 ≈ 0.05 %.
    let h = mean_h(&mut p, &pts);
    let integral = h.iter().sum::<f64>() * S_STEP / C;
    let steady: f64 = pts
        .iter()
        .map(|(x, n)| p.at(Quantity::Steady, *x, *n, 0.0))
        .sum::<f64>()
        / POINTS as f64;
    let tol = 4.0 / ((N * POINTS) as f64).sqrt();
    check_rel(
        "sphere: ∫h dt of the indirect light vs its steady E",
        integral,
        steady,
        tol,
    );
    check_rel(
        "sphere: indirect steady E vs E₀ρ/(1−ρ) = E₀",
        steady,
        e0(&m),
        tol + 1.0 / 256.0,
    );

    let mut all = Probe::new(&m.tree, settings(N, Kernel::Box, 1.0), PhotonFilter::default());
    let late = 40.0 * R_SPHERE / C;
    for (x, n) in &pts {
        let steady = all.at(Quantity::Steady, *x, *n, 0.0);
        // Nothing before the direct light; after ~30 bounces (ρ³⁰ ≈ 1e-9) step is steady.
        assert_eq!(all.at(Quantity::Step, *x, *n, 0.98 * R_SPHERE / C), 0.0);
        let step = all.at(Quantity::Step, *x, *n, late);
        assert!(
            (step / steady - 1.0).abs() < 1e-5,
            "step at 40R/c {step} vs steady {steady}"
        );
        // A box pulse covering [0, 2·late] is the step response at its end.
        let pulse = all.at(
            Quantity::Pulse {
                width: 2.0 * late,
                shape: PulseShape::Box,
            },
            *x,
            *n,
            late,
        );
        assert!(
            (pulse / step - 1.0).abs() < 1e-5,
            "long box pulse {pulse} vs step {step}"
        );
    }
    // A long Gaussian pulse centred on the response weighs it by
    // exp(−π(Δs/cW)²) ≥ 0.977 over s ≤ 20R for cW = 200R: mean weight > 0.99.
    let gauss = Quantity::Pulse {
        width: 200.0 * R_SPHERE / C,
        shape: PulseShape::Gaussian,
    };
    let g: f64 = pts
        .iter()
        .map(|(x, n)| all.at(gauss, *x, *n, 3.0 * R_SPHERE / C))
        .sum::<f64>();
    let s: f64 = pts
        .iter()
        .map(|(x, n)| all.at(Quantity::Steady, *x, *n, 0.0))
        .sum::<f64>();
    check_abs(
        "sphere: long gaussian pulse / steady (expected in (0.99, 1])",
        g / s,
        0.995,
        0.005 + 1e-5,
    );
}
