//! The vocabulary every stage shares, below all of them: the 28-byte photon
//! record, random numbers and warps, time bins, physical constants and
//! progress reporting. It uses no other module of the crate.

pub mod photon;
pub mod progress;
pub mod sampling;
pub mod timebins;
pub mod units;

pub use timebins::TimeBins;
