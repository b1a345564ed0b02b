//! Rendering: cameras, eye paths, film and transient frames.

pub mod camera;
pub mod cube;
pub mod frame;
pub mod preview;
