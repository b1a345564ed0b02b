//! Physical constants shared by every stage.

/// The speed of light in vacuum, m/s.
pub const C_METRES_PER_SECOND: f64 = 299_792_458.0;

/// Formats seconds with a readable unit (`4.20 ns`).
pub fn fmt_time(t: f64) -> String {
    let a = t.abs();
    let (v, u) = if a == 0.0 {
        (0.0, "s")
    } else if a < 1e-12 {
        (t * 1e15, "fs")
    } else if a < 1e-9 {
        (t * 1e12, "ps")
    } else if a < 1e-6 {
        (t * 1e9, "ns")
    } else if a < 1e-3 {
        (t * 1e6, "µs")
    } else if a < 1.0 {
        (t * 1e3, "ms")
    } else {
        (t, "s")
    };
    format!("{v:.3} {u}")
}
