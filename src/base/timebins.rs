//! Contiguous time bins, the time axis shared by cubes, probes and the
//! shadow-ray direct light.

/// Contiguous time bins: bin i covers [t0 + i·dt, t0 + (i+1)·dt), seconds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeBins {
    pub t0: f64,
    pub dt: f64,
    pub count: usize,
}

impl TimeBins {
    pub fn new(t0: f64, t1: f64, count: usize) -> Result<TimeBins, String> {
        if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
            return Err(format!(
                "the time range must be increasing, found {t0:e} s to {t1:e} s"
            ));
        }
        if count == 0 || count > 100_000 {
            return Err(format!(
                "the number of time bins must be between 1 and 100000, found {count}"
            ));
        }
        Ok(TimeBins {
            t0,
            dt: (t1 - t0) / count as f64,
            count,
        })
    }

    /// The bin holding time `t`, if any.
    #[inline]
    pub fn index(&self, t: f64) -> Option<usize> {
        let u = (t - self.t0) / self.dt;
        // u < count ≤ 100000: through u32, a cheaper cast than to usize.
        (u >= 0.0 && u < self.count as f64).then_some(u as u32 as usize)
    }

    /// Centre of bin `i`, seconds.
    pub fn centre(&self, i: usize) -> f64 {
        self.t0 + (i as f64 + 0.5) * self.dt
    }
}
