//! slowlight: a transient photon-map renderer for Radiance scenes.
//!
//! Data flows one way through the modules, in this order:
//!
//! ```text
//! scene (.rad, .vf)  ->  geometry (BVH)  ->  shading (materials, patterns)  ->  photons (tracing)  ->  pmap (4D kd-tree, .tpm, estimators)
//!                                                                        |
//!                                             output (HDR/EXR/PNG/...) <- render (camera, film, frames)
//! ```

pub mod base;
pub mod geometry;
pub mod output;
pub mod photons;
pub mod map;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod shading;
pub mod cli;
