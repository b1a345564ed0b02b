//! Photon tracing: sources emit photons at t = 0, which scatter through the
//! scene and are stored at diffuse hits with their optical path length.

pub mod distant;
pub mod emitter;
mod pattern_table;
pub mod trace;
