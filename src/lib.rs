//! slowlight: a transient photon-map renderer for Radiance scenes.
//!
//! Data flows one way through the modules, in this order:
//!
//! ```text
//! scene (.rad, .vf)  ->  geometry (BVH)  ->  photons (tracing, materials)  ->  pmap (4D kd-tree, .tpm, estimators)
//!                                                                        |
//!                                             output (HDR/EXR/PNG/...) <- render (camera, film, frames)
//! ```

pub mod base;
pub mod geometry;
pub mod materials;
pub mod output;
pub mod photons;
pub mod map;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod cli;
