//! The bias/noise table of `docs/estimators.md` (ignored by default; about
//! a minute in release mode):
//! `cargo test --release --test analytic -- --ignored --nocapture estimator_table`
//!
//! For each estimator setting it measures, on the lamp over the floor (24
//! points at d = 2.5 m) and on the integrating sphere (64 wall points):
//! - the onset error: first time h exceeds 5 % of its peak, minus the
//!   analytic d/c (or R/c), mean ± spread over points, in picoseconds;
//! - the centroid error of the direct pulse, ps, and its time integral
//!   over the steady irradiance;
//! - on the sphere, over s ∈ [1.5R, 6R] (the indirect light), the bias of
//!   the wall-mean h against the photons' own path-length histogram (the
//!   exact h of this photon set, averaged over the wall) and the noise, the
//!   spread of single-point estimates relative to it.
//!
//! `seed` is turned into a time density through its implied pulse
//! 4r/(3c) (see the module documentation of `map::estimate`).

use crate::support::*;
use glam::Vec3;
use slowlight::map::PhotonMap;
use slowlight::map::estimate::{Kernel, MapStats, PhotonFilter, Quantity};

#[derive(Clone, Copy)]
enum Scale {
    Auto,
    Fixed(f32),
}

struct Setting {
    quantity: Quantity,
    kernel: Kernel,
    scale: Scale,
    n: usize,
}

fn probe<'a>(m: &'a PhotonMap, s: &Setting) -> (Probe<'a>, f32) {
    let h = &m.header;
    let stats = MapStats::new(m.tree.photons(), Vec3::from(h.bbox_min), Vec3::from(h.bbox_max));
    let w = match s.scale {
        Scale::Auto => stats.auto_time_scale(),
        Scale::Fixed(w) => w,
    };
    let mut st = settings(s.n, s.kernel, w);
    // As the command line resolves `-am 0`.
    st.max_radius = stats.auto_max_radius(s.quantity, s.n);
    (Probe::new(&m.tree, st, PhotonFilter::default()), w)
}

/// h at one point and time, W/m²/s, for `density` or `seed`.
fn h_at(p: &mut Probe, q: Quantity, x: Vec3, n: Vec3, t: f64) -> f64 {
    let v = p.at(q, x, n, t);
    match q {
        Quantity::Seed if v > 0.0 => v * 3.0 * C / (4.0 * p.radius()),
        _ => v,
    }
}

/// First grid index where `h` exceeds 5 % of its maximum.
fn onset(h: &[f64]) -> usize {
    let peak = h.iter().cloned().fold(0.0, f64::max);
    h.iter().position(|&v| v > 0.05 * peak).unwrap_or(0)
}

fn ps(seconds: f64) -> f64 {
    seconds * 1e12
}

fn stats(v: &[f64]) -> (f64, f64) {
    let (m, sem) = mean_sem(v);
    (m, sem * (v.len() as f64).sqrt())
}

#[test]
#[ignore]
fn estimator_table() {
    let direct = map(&scene(&lamp_over_floor(20.0)), 400_000, 11);
    let sphere = map(&scene(&integrating_sphere()), 400_000, 12);
    let ring_pts = ring(24, 1.5);
    let wall = sphere_points(64, R_SPHERE as f32);
    let d = 2.5;

    // The exact wall-mean h of the sphere's photons: flux per path-length bin.
    let bin = 0.05;
    let bins = (8.0 / bin) as usize;
    let mut truth = vec![0.0; bins];
    for p in sphere.tree.photons() {
        let k = (p.s() as f64 / bin) as usize;
        if k < bins {
            truth[k] += flux(p);
        }
    }
    let area = 4.0 * std::f64::consts::PI * R_SPHERE * R_SPHERE;
    truth.iter_mut().for_each(|v| *v /= area * bin / C);

    let mut settings_list = Vec::new();
    for n in [50, 100, 200] {
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            for scale in [Scale::Auto, Scale::Fixed(1.0), Scale::Fixed(4.0)] {
                settings_list.push(Setting {
                    quantity: Quantity::Density,
                    kernel,
                    scale,
                    n,
                });
            }
        }
        // The prototype's estimate has no kernel choice.
        settings_list.push(Setting {
            quantity: Quantity::Seed,
            kernel: Kernel::Box,
            scale: Scale::Fixed(1.0),
            n,
        });
    }

    println!("| quantity | kernel | w (lamp / sphere) | N | lamp onset error, ps | lamp centroid error, ps | lamp ∫h dt / E | sphere onset error, ps | sphere bias of h | sphere noise of h |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for s in &settings_list {
        let q = s.quantity;
        // Lamp: a ±0.5 m path grid in 2 mm steps around d.
        let (mut p, w_lamp) = probe(&direct, s);
        let ds = 0.002;
        let (mut on, mut cen, mut integ) = (Vec::new(), Vec::new(), Vec::new());
        for x in &ring_pts {
            let t: Vec<f64> = (-250..=250).map(|k| (d + k as f64 * ds) / C).collect();
            let h: Vec<f64> = t.iter().map(|&t| h_at(&mut p, q, *x, Vec3::Z, t)).collect();
            let sum: f64 = h.iter().sum();
            on.push(ps(t[onset(&h)] - d / C));
            cen.push(ps(h.iter().zip(&t).map(|(h, t)| h * t).sum::<f64>() / sum - d / C));
            integ.push(sum * ds / C / p.at(Quantity::Steady, *x, Vec3::Z, 0.0));
        }
        // Sphere: the bin centres of the truth histogram.
        let (mut p, w_sphere) = probe(&sphere, s);
        let mut mean_h = vec![0.0; bins];
        let mut spread = Vec::new();
        let mut sphere_on = Vec::new();
        let mut all = vec![vec![0.0; bins]; wall.len()];
        for (j, (x, n)) in wall.iter().enumerate() {
            for k in 0..bins {
                all[j][k] = h_at(&mut p, q, *x, *n, (k as f64 + 0.5) * bin / C);
                mean_h[k] += all[j][k] / wall.len() as f64;
            }
            // Onset on a 5 mm (17 ps) grid over s ∈ [0.5R, 1.5R].
            let fine: Vec<f64> = (0..=200)
                .map(|k| h_at(&mut p, q, *x, *n, (0.5 + k as f64 * 0.005) * R_SPHERE / C))
                .collect();
            sphere_on.push(ps(((0.5 + onset(&fine) as f64 * 0.005) * R_SPHERE - R_SPHERE) / C));
        }
        let window = (1.5 / bin) as usize..(6.0 / bin) as usize;
        let bias =
            window.clone().map(|k| mean_h[k] - truth[k]).sum::<f64>() / window.clone().map(|k| truth[k]).sum::<f64>();
        for k in window.clone() {
            let v: Vec<f64> = all.iter().map(|h| h[k]).collect();
            spread.push(stats(&v).1 / truth[k]);
        }
        let noise = spread.iter().sum::<f64>() / spread.len() as f64;
        let (on_m, on_s) = stats(&on);
        let (cen_m, cen_s) = stats(&cen);
        let (int_m, int_s) = stats(&integ);
        let (son_m, son_s) = stats(&sphere_on);
        let w = match q {
            Quantity::Seed => "1".to_string(),
            _ => format!("{w_lamp:.2} / {w_sphere:.2}"),
        };
        let scale = match (q, s.scale) {
            (Quantity::Seed, _) | (_, Scale::Fixed(_)) => w,
            (_, Scale::Auto) => format!("auto: {w}"),
        };
        println!(
            "| {} | {:?} | {scale} | {} | {on_m:+.0} ± {on_s:.0} | {cen_m:+.1} ± {cen_s:.1} | {int_m:.3} ± {int_s:.3} | {son_m:+.0} ± {son_s:.0} | {:+.1} % | {:.1} % |",
            q.name(),
            s.kernel,
            s.n,
            bias * 100.0,
            noise * 100.0
        );
    }
}
