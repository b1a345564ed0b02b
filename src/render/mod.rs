//! Rendering: cameras, eye paths, film and transient frames.

pub mod camera;
pub mod cube;
pub mod direct;
pub mod distant;
pub mod frame;
pub mod gather;
pub mod preview;
pub mod shadow;
