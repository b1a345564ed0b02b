//! Correctness of the transient photon map against cases with closed-form
//! answers: direct arrival from a small lamp, the integrating sphere, time
//! integrals of the estimators, energy conservation, the refractive delay of
//! a dielectric slab, a spotlight's focal distance, direct light through
//! glass and trans, the sun through prism1 panes, a mirror's alternate
//! material, a sphere glow's radius, and thread-count independence.
//!
//! Each tolerance is derived in its test from the number of photons the
//! checked quantity rests on (relative noise ≈ 1/√photons) plus the RGBE
//! rounding of the flux (at most 1/256 relative). Run with
//! `cargo test --release --test analytic`; the bias/noise table of
//! `docs/estimators.md` is an ignored test:
//! `cargo test --release --test analytic -- --ignored --nocapture estimator_table`.

#[path = "analytic/support.rs"]
mod support;

#[path = "analytic/clock.rs"]
mod clock;
#[path = "analytic/direct.rs"]
mod direct;
#[path = "analytic/energy.rs"]
mod energy;
#[path = "analytic/eye_paths.rs"]
mod eye_paths;
#[path = "analytic/glass.rs"]
mod glass;
#[path = "analytic/glow.rs"]
mod glow;
#[path = "analytic/ior.rs"]
mod ior;
#[path = "analytic/mirror.rs"]
mod mirror;
#[path = "analytic/prism.rs"]
mod prism;
#[path = "analytic/sphere.rs"]
mod sphere;
#[path = "analytic/spot.rs"]
mod spot;
#[path = "analytic/table.rs"]
mod table;
#[path = "analytic/threads.rs"]
mod threads;
