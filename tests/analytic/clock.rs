//! The two clocks of eye rays: `--clock camera` evaluates a diffuse point at
//! t − (eye path length)/c, exactly, and a mirror adds its extra leg.

use crate::support::*;
use glam::Vec3;
use slowlight::base::sampling::Rng;
use slowlight::geometry::Ray;
use slowlight::map::estimate::{Estimator, Kernel, PhotonFilter, Quantity};
use slowlight::map::Neighbours;
use slowlight::render::frame::{Clock, EyePath, FrameSettings, RenderContext};

#[test]
fn camera_clock_shifts_by_the_eye_path_and_mirrors_add_their_leg() {
    // The lamp-over-floor scene plus a mirror standing at x = 3 facing −x.
    let text = format!(
        "{}void mirror chrome 0 0 3 1 1 1
chrome polygon wall 0 0 12  3 -3 -1  3 3 -1  3 3 3  3 -3 3
",
        lamp_over_floor(20.0)
    );
    let sc = scene(&text);
    let m = map(&sc, 300_000, 3);
    let w = world(&sc);
    let ctx = RenderContext {
        scene: &w.scene,
        shading: &w.shading,
        accel: w.accel.as_ref(),
        estimator: Estimator::new(&m.tree, settings(100, Kernel::Box, 1.0), PhotonFilter::default()),
        direct: None,
        gather: None,
    };
    let mut path = EyePath::default();
    let mut rng = Rng::new(0, 0);
    let mut nb = Neighbours::with_capacity(100);

    // Straight down from 1.5 m onto the floor at (1, 0, 0): eye path 1.5 m.
    let eye = Vec3::new(1.0, 0.0, 1.5);
    ctx.trace_eye(Ray::new(eye, -Vec3::Z), f32::INFINITY, 8, &mut rng, &mut path);
    assert_eq!(path.vertices.len(), 1);
    let v = path.vertices[0];
    check_abs("diffuse eye path length (m)", v.s_eye as f64, 1.5, 1e-5);

    // The camera clock at t equals the world clock at t − 1.5 m / c. The
    // point is √5 m from the lamp (7.46 ns): at 14 ns the camera sees it at
    // 9 ns, lit.
    let t = 14e-9;
    let mut step = |clock, time| {
        let fs = FrameSettings { quantity: Quantity::Step, clock, time, ..Default::default() };
        ctx.shade(&path, &fs, &mut nb, &mut Rng::new(0, 0))[0]
    };
    let camera = step(Clock::Camera, t);
    let world = step(Clock::World, t - 1.5 / C);
    assert!(camera > 0.0);
    assert_eq!(camera, world, "camera clock at t must be the world clock at t - s_eye/c");
    // 2 ns after the direct front reached the point, the world clock sees it
    // lit; the camera, 1.5 m (5 ns) away, has not seen it yet.
    let d = (1.0f64 + 4.0).sqrt() / C; // lamp to (1, 0, 0)
    let lit = step(Clock::World, d + 2e-9);
    let dark = step(Clock::Camera, d + 2e-9);
    assert!(lit > 0.0 && dark == 0.0, "world {lit} vs camera {dark}");

    // Through the mirror: from (1, 0, 1) towards +x with a downward slope,
    // reflected at x = 3 onto the floor; the eye path is both legs.
    let dir = Vec3::new(2.0, 0.0, -0.5).normalize();
    let o = Vec3::new(1.0, 0.0, 1.0);
    ctx.trace_eye(Ray::new(o, dir), f32::INFINITY, 8, &mut rng, &mut path);
    assert_eq!(path.vertices.len(), 1, "one diffuse hit after the mirror");
    let v = path.vertices[0];
    // It drops 0.5 m over the 2 m to the mirror (z = 0.5 there) and another
    // 0.5 m over the 2 m back, landing at x = 1: unfolded, a straight line of
    // 4 m across and 1 m down, √17 m long.
    check_abs("mirror eye path length (m)", v.s_eye as f64, (16.0f64 + 1.0).sqrt(), 1e-4);
    // Ray origins are offset from surfaces by ~2e-5 relative, hence 1 mm.
    check_abs("hit after the mirror, x (m)", v.p.x as f64, 1.0, 1e-3);
}
