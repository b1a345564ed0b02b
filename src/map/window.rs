//! Single-time estimates by a separable kernel: the N nearest photons in 3D
//! (found at all times, as the steady estimate finds them) each weighted in
//! time by a window around t. `density` is the mean time density over a
//! short window, `step` everything that has arrived by t, `pulse` what a
//! box or Gaussian pulse of the sources delivers at t.
//!
//! Each photon arrives when its wavefront reaches the point,
//! (s_p + [`Photon::lead`])/c + delay, and, as in the cube's bins
//! ([`Estimator::binned`]), an indirect photon that is not caustic is
//! spread evenly over ± `blur` × its time of flight × a factor of its
//! bounces ([`box_half_width`]), cut at
//! the earliest time light can reach the point. Because the neighbourhood
//! does not depend on t:
//!
//! * `step` after the response has died is exactly the steady sum of the
//!   same photons, and windows that tile time sum to it too;
//! * one search per pixel serves any window, so a transient frame costs
//!   what a steady one does, and the steady frames' interpolation between
//!   pixels applies unchanged.
//!
//! For `density` the width in time follows the neighbourhood: each
//! photon's box is at least as wide as the time to its ⌈N/4⌉-th neighbour
//! in arrival time on either side, up to ± [`MAX_WIDEN`] of its time of
//! flight, so up to about N/2 boxes overlap any t (noise ≈ 1.4/√N) while a front stays as sharp as the photons' own spread of
//! arrivals (as the old 4D ball adapted, but from one 3D search); a box
//! reaches back no further than the ⌈N/4⌉-th earlier arrival, so none
//! starts before the neighbourhood's first light. Density is
//! the boxes' height at t; the boxes do not depend on t, so it integrates
//! over time to the steady value of the same photons exactly. Such a box
//! depends on its neighbours in time, so parts by source or bounce are
//! each estimated with their own widths. `step` and `pulse` integrate over
//! time already and keep the photons' own boxes: nothing counts before it
//! arrives (less its blur). Before the earliest arrival nothing is
//! estimated.

use super::estimate::{box_half_width, Estimator, Kernel, PulseShape, Quantity};
use super::kdtree::Neighbours;
use crate::base::photon::Photon;

/// The widest a `density` box grows by its gaps in time, as a share of the
/// photon's time of flight.
pub const MAX_WIDEN: f64 = 0.1;

/// The weight a single-time estimate gives an arrival at time τ (seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Window {
    /// 1 on [lo, hi), 0 elsewhere (`lo` may be −∞).
    Box { lo: f64, hi: f64 },
    /// exp(−π (τ − t)² / width²), of area `width`.
    Gauss { t: f64, width: f64 },
}

impl Window {
    /// The mean weight over [a, b] (a < b): what an arrival spread evenly
    /// over that interval receives.
    pub fn mean_over(&self, a: f64, b: f64) -> f64 {
        match *self {
            Window::Box { lo, hi } => (b.min(hi) - a.max(lo)).max(0.0) / (b - a),
            // Narrow spans: erf's absolute error would dominate the difference.
            Window::Gauss { width, .. } if b - a < 1e-2 * width => self.at(0.5 * (a + b)),
            Window::Gauss { t, width } => {
                // ∫ exp(−π u²/W²) du = (W/2) erf(√π u / W).
                let k = std::f64::consts::PI.sqrt() / width;
                0.5 * width * (erf(k * (b - t)) - erf(k * (a - t))) / (b - a)
            }
        }
    }

    /// The weight of an arrival at exactly τ.
    pub fn at(&self, tau: f64) -> f64 {
        match *self {
            Window::Box { lo, hi } => f64::from(u8::from(tau >= lo && tau < hi)),
            Window::Gauss { t, width } => (-std::f64::consts::PI * ((tau - t) / width).powi(2)).exp(),
        }
    }

    /// The mass of the triangular density on the sorted times `t` (see
    /// [`triangular_cdf`]) that the window weighs in.
    pub fn triangular_mass(&self, t: [f64; 3]) -> f64 {
        match *self {
            Window::Box { lo, hi } => triangular_cdf(hi, t) - triangular_cdf(lo, t),
            Window::Gauss { .. } => {
                // Midpoints of 16 equal steps: the density is piecewise linear.
                const STEPS: usize = 16;
                let h = (t[2] - t[0]) / STEPS as f64;
                if h <= 0.0 {
                    return self.at(t[0]);
                }
                let mut below = 0.0;
                (0..STEPS)
                    .map(|i| {
                        let next = triangular_cdf(t[0] + (i + 1) as f64 * h, t);
                        let m = (next - below) * self.at(t[0] + (i as f64 + 0.5) * h);
                        below = next;
                        m
                    })
                    .sum()
            }
        }
    }

    /// The mass a window weighs in of the arrivals of a small square piece
    /// of a source whose corners (u, v) = (0, 0), (1, 0), (0, 1), (1, 1)
    /// arrive at `t`: the time is taken as linear over the piece, c + a·u +
    /// b·v, whose spread is that of the sum of two uniform variables.
    pub fn span_mass(&self, t: [f64; 4]) -> f64 {
        let (lo, p, q) = span(t);
        match *self {
            Window::Box { lo: wl, hi: wh } => span_cdf(wh - lo, p, q) - span_cdf(wl - lo, p, q),
            Window::Gauss { .. } => {
                const STEPS: usize = 16;
                let h = (p + q) / STEPS as f64;
                if h <= 0.0 {
                    return self.at(lo);
                }
                let mut below = 0.0;
                (0..STEPS)
                    .map(|i| {
                        let next = span_cdf((i + 1) as f64 * h, p, q);
                        let m = (next - below) * self.at(lo + (i as f64 + 0.5) * h);
                        below = next;
                        m
                    })
                    .sum()
            }
        }
    }

    /// No arrival outside [lo, hi] gets a weight above 1e-6 (for cheap rejection).
    fn support(&self) -> (f64, f64) {
        match *self {
            Window::Box { lo, hi } => (lo, hi),
            // exp(−π u²) < 1e-6 for |u| > 2.1.
            Window::Gauss { t, width } => (t - 2.1 * width, t + 2.1 * width),
        }
    }
}

/// The window of the cumulative quantities at time `t` (seconds): `step`,
/// and `pulse`, where a box pulse emitted over [0, width] delivers at t what
/// arrived over [t − width, t]. `None` for the others (a density is read at
/// t; steady and seed have no time).
pub fn window_for(quantity: Quantity, t: f64) -> Option<Window> {
    match quantity {
        Quantity::Step => Some(Window::Box { lo: f64::NEG_INFINITY, hi: t }),
        Quantity::Pulse { width, shape: PulseShape::Box } => Some(Window::Box { lo: t - width, hi: t }),
        Quantity::Pulse { width, shape: PulseShape::Gaussian } => Some(Window::Gauss { t, width }),
        Quantity::Density | Quantity::Steady | Quantity::Seed => None,
    }
}

/// A single-time gather: the point, and how its photons' arrivals are placed in time.
#[derive(Clone, Copy, Debug)]
pub struct TimeQuery {
    pub x: glam::Vec3,
    pub n: glam::Vec3,
    /// Added to each photon's time of flight (the eye path's, on the camera clock), s.
    pub delay: f64,
    /// No light reaches x before this time (same clock), s.
    pub earliest: f64,
    /// Relative half-width of an indirect photon's time box (0 = points).
    pub blur: f64,
    /// Scale of the result (e.g. ρ/π for radiance).
    pub weight: [f32; 3],
}

impl<S: AsRef<[Photon]> + Sync> Estimator<'_, S> {
    /// `quantity` (density, step or pulse) at time `t` seconds at `q.x`,
    /// from the N nearest photons the filter accepts (the neighbourhood of
    /// the steady estimate), scaled by `q.weight`.
    pub fn windowed(&self, quantity: Quantity, t: f64, q: &TimeQuery, scratch: &mut Neighbours) -> [f32; 3] {
        self.windowed_part(quantity, t, q, self.filter.bounces.unwrap_or((0, u8::MAX)), scratch)
    }

    /// [`Estimator::windowed`] for the photons of `bounces` only.
    pub fn windowed_part(&self, quantity: Quantity, t: f64, q: &TimeQuery, bounces: (u8, u8), scratch: &mut Neighbours) -> [f32; 3] {
        let st = &self.settings;
        let Some((r2, norm)) = self.neighbourhood(q.x, q.n, bounces, scratch) else {
            return [0.0; 3];
        };
        if t < q.earliest {
            return [0.0; 3];
        }
        // `density` is the boxes' height at t itself; the other windows weigh their boxes.
        let window = match quantity {
            Quantity::Density => None,
            _ => match window_for(quantity, t) {
                Some(w) => Some(w),
                None => return [0.0; 3],
            },
        };
        let area_scale = (1.0 / (st.meters_per_unit * st.meters_per_unit)) as f32;
        let norm = norm * area_scale;
        let inv_c = 1.0 / st.c;
        let photons = self.tree.photons();
        // The neighbours by arrival time (as integers: a non-negative f32's
        // bits order as its value). For `density` each photon's box is at
        // least as wide as the gap to its ⌈N/4⌉-th neighbour in time on either
        // side; the cumulative windows need no widening, and stay causal.
        let widen = quantity == Quantity::Density;
        let (mut timed, mut arrivals) = (std::mem::take(&mut scratch.timed), std::mem::take(&mut scratch.arrivals));
        arrivals.clear();
        arrivals.extend(scratch.iter().map(|(d2, i)| {
            let p = &photons[i as usize];
            // The photon's front where it meets x, not where it landed.
            ((p.s() + p.lead(q.x)) as f64 * inv_c + q.delay, i, d2)
        }));
        timed.clear();
        timed.extend(arrivals.iter().enumerate().map(|(j, a)| u64::from((a.0.max(0.0) as f32).to_bits()) << 32 | j as u64));
        if widen {
            timed.sort_unstable();
        }
        let time = |e: &u64| f32::from_bits((e >> 32) as u32) as f64;
        let m = timed.len();
        let k = m.div_ceil(4).clamp(1, m.saturating_sub(1).max(1));
        // Equal arrivals would give zero widths; none below this.
        let tau_min = 1e-3 * r2.sqrt() as f64 * inv_c;
        let (lo, hi) = window.map_or((t, t), |w| w.support());
        let mut sum = [0.0f64; 3];
        for (j, e) in timed.iter().enumerate() {
            let (tp, i, d2) = arrivals[*e as u32 as usize];
            let p = &photons[i as usize];
            let flight = p.s() as f64 * inv_c;
            let blur = box_half_width(p, q.blur, flight);
            // Widened boxes reach back no further than the ⌈N/4⌉-th earlier
            // arrival: none starts before the neighbourhood's first light.
            let (back, ahead) = if widen {
                let (early, late) = (time(e) - time(&timed[j.saturating_sub(k)]), time(&timed[(j + k).min(m - 1)]) - time(e));
                let own = blur.max(tau_min);
                // No wider than ± MAX_WIDEN of the time of flight, which keeps
                // the slope of a decaying tail.
                let w = early.max(late).min(MAX_WIDEN * flight).max(own);
                (w.min(early.max(own)), w)
            } else {
                (blur.max(tau_min), blur.max(tau_min))
            };
            let (a, b) = ((tp - back).max(q.earliest), tp + ahead);
            if b.max(a) < lo || a > hi {
                continue;
            }
            let share = match window {
                None if b > a && a <= t && t < b => 1.0 / (b - a),
                None => 0.0,
                // A box wholly before the earliest arrival goes to that time.
                Some(win) if b <= a => win.at(a),
                Some(win) => win.mean_over(a, b),
            };
            if share == 0.0 {
                continue;
            }
            let kern = match st.kernel {
                Kernel::Box => 1.0,
                Kernel::Epanechnikov => 1.0 - d2 / r2,
            } as f64
                * share;
            let f = p.flux();
            for c in 0..3 {
                sum[c] += kern * f[c] as f64;
            }
        }
        (scratch.timed, scratch.arrivals) = (timed, arrivals);
        [0, 1, 2].map(|c| (sum[c] as f32) * norm * q.weight[c])
    }
}

/// Share of a triangular density on [a, c] with its mode at b (a ≤ b ≤ c)
/// that lies below x: the distribution of a linear function over a triangle.
pub fn triangular_cdf(x: f64, [a, b, c]: [f64; 3]) -> f64 {
    if x <= a {
        0.0
    } else if x >= c {
        1.0
    } else if x <= b {
        (x - a) * (x - a) / ((c - a) * (b - a))
    } else {
        1.0 - (c - x) * (c - x) / ((c - a) * (c - b))
    }
}

/// The linear fit c + a·u + b·v to a square's corner times `t` (see
/// [`Window::span_mass`]): its earliest time and the two spreads |a| ≤ |b|.
pub fn span(t: [f64; 4]) -> (f64, f64, f64) {
    let a = 0.5 * ((t[1] - t[0]) + (t[3] - t[2]));
    let b = 0.5 * ((t[2] - t[0]) + (t[3] - t[1]));
    let mean = 0.25 * (t[0] + t[1] + t[2] + t[3]);
    (mean - 0.5 * (a.abs() + b.abs()), a.abs().min(b.abs()), a.abs().max(b.abs()))
}

/// P(X + Y ≤ s) for X, Y uniform on [0, p] and [0, q], p ≤ q: a trapezoid.
fn span_cdf(s: f64, p: f64, q: f64) -> f64 {
    if s <= 0.0 {
        0.0
    } else if s >= p + q {
        1.0
    } else if p <= 0.0 {
        s / q
    } else if s <= p {
        s * s / (2.0 * p * q)
    } else if s <= q {
        (2.0 * s - p) / (2.0 * q)
    } else {
        1.0 - (p + q - s) * (p + q - s) / (2.0 * p * q)
    }
}

/// The error function, |error| < 1.2e-7 (Numerical Recipes' erfc by Chebyshev fit).
pub fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196 + t * (0.09678418 + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - erfc
    } else {
        erfc - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_known_values() {
        // erf(0.5), erf(1), erf(2) from tables (Abramowitz & Stegun 7.1).
        for (x, want) in [(0.0, 0.0), (0.5, 0.5204998778), (1.0, 0.8427007929), (2.0, 0.9953222650), (-1.0, -0.8427007929)] {
            assert!((erf(x) - want).abs() < 2e-7, "erf({x}) = {} not {want}", erf(x));
        }
    }

    #[test]
    fn windows_weigh_spread_arrivals_by_their_overlap() {
        let w = Window::Box { lo: 1.0, hi: 2.0 };
        assert_eq!(w.mean_over(0.0, 4.0), 0.25);
        assert_eq!(w.mean_over(1.5, 1.7), 1.0);
        assert_eq!(w.mean_over(2.0, 3.0), 0.0);
        assert_eq!((w.at(1.0), w.at(2.0)), (1.0, 0.0));
        // The Gaussian window has area `width`: a box far wider than it sees width / box length.
        let g = Window::Gauss { t: 0.0, width: 0.1 };
        assert!((g.mean_over(-10.0, 10.0) - 0.1 / 20.0).abs() < 1e-9);
        // A narrow box at the centre sees the peak weight 1.
        assert!((g.mean_over(-1e-6, 1e-6) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn span_mass_is_the_spread_of_a_linear_time() {
        // Corners at 0, 1, 2, 3 (a = 1, b = 2): the sum of U[0, 1] and U[0, 2].
        let t = [0.0, 1.0, 2.0, 3.0];
        let all = Window::Box { lo: f64::NEG_INFINITY, hi: 10.0 };
        assert_eq!(all.span_mass(t), 1.0);
        // Below 0.5: 0.5² / (2·1·2); below 1.5: (3 − 1)/4; by symmetry half below 1.5.
        assert!((Window::Box { lo: -1.0, hi: 0.5 }.span_mass(t) - 0.0625).abs() < 1e-12);
        assert!((Window::Box { lo: -1.0, hi: 1.5 }.span_mass(t) - 0.5).abs() < 1e-12);
        // A Monte Carlo of c + a·u + b·v agrees in a window.
        let mut rng = crate::base::sampling::Rng::new(3, 0);
        let w = Window::Box { lo: 0.7, hi: 2.2 };
        let hits = (0..200_000).filter(|_| w.at(rng.next_f32() as f64 + 2.0 * rng.next_f32() as f64) == 1.0).count();
        assert!((hits as f64 / 2e5 - w.span_mass(t)).abs() < 0.005);
        // All corners at one time: a point arrival.
        assert_eq!(Window::Box { lo: 0.0, hi: 1.0 }.span_mass([0.5; 4]), 1.0);
        assert_eq!(Window::Box { lo: 0.6, hi: 1.0 }.span_mass([0.5; 4]), 0.0);
    }

    #[test]
    fn triangular_mass_in_windows() {
        // Density on [0, 2] with its mode at 1: a quarter lies below 0.5·√2.
        let t = [0.0, 1.0, 2.0];
        assert!((Window::Box { lo: f64::NEG_INFINITY, hi: 1.0 }.triangular_mass(t) - 0.5).abs() < 1e-12);
        assert!((Window::Box { lo: 0.5f64.sqrt(), hi: 5.0 }.triangular_mass(t) - 0.75).abs() < 1e-12);
        // A Gaussian window far wider than the density: its peak weight, 1.
        assert!((Window::Gauss { t: 1.0, width: 1e3 }.triangular_mass(t) - 1.0).abs() < 1e-5);
        // A point arrival (all corners at one time) is all or nothing in a box.
        assert_eq!(Window::Box { lo: 0.0, hi: 1.0 }.triangular_mass([0.5; 3]), 1.0);
    }
}
