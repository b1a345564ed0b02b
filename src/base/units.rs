//! Physical constants shared by every stage.

/// The speed of light in vacuum, m/s.
pub const C_METRES_PER_SECOND: f64 = 299_792_458.0;
