use crate::support::*;
use slowlight::pmap::estimate::{Kernel, PhotonFilter, Quantity};
#[test]
fn scratch_hist() {
    let t0 = std::time::Instant::now();
    let m = map(&scene(&integrating_sphere()), 1_600_000, 3);
    eprintln!("map {:?}", t0.elapsed());
    let pts = sphere_points(64, 1.0);
    for n in [50usize, 100, 200] {
        let mut p = Probe::new(&m.tree, settings(n, Kernel::Box, 1.0), PhotonFilter::default());
        let h: Vec<f64> = (0..=160).map(|k| { let t = k as f64 * 0.1 / C; pts.iter().map(|(x, nn)| p.at(Quantity::Density, *x, *nn, t)).sum::<f64>() / 64.0 }).collect();
        for w in [(4.0, 8.0), (5.0, 11.0), (6.0, 12.0), (8.0, 14.0)] {
            let (mut sx, mut sy, mut sxx, mut sxy, mut k) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (i, v) in h.iter().enumerate() {
                let s = i as f64 * 0.1;
                if s >= w.0 && s <= w.1 { let (x, y) = (s, v.ln()); sx += x; sy += y; sxx += x*x; sxy += x*y; k += 1.0; }
            }
            eprintln!("n {n} {w:?} slope {}  r {}", -(k * sxy - sx * sy) / (k * sxx - sx * sx), p.radius());
        }
    }
    eprintln!("total {:?}", t0.elapsed());
}
