//! Rendering: cameras, eye paths, film and transient frames.

pub mod camera;
pub mod frame;
pub mod preview;
