//! Shadow rays that pass transmitting surfaces, as Radiance's do: a shadow
//! ray that meets `glass` goes on with the sheet's transmission at its
//! angle (m_glass.c), one that meets `trans` goes on with its specular
//! transmission, the diffuse part stopping (normal.c); every other surface
//! stops it. So a shadow ray brings exactly what photons carry to its
//! point without scattering (their bounce 0: straight through glass and
//! trans, see `photons::trace`), and direct light by shadow rays plus the
//! photons of bounce ≥ 1 counts nothing twice. Light that a dielectric,
//! interface, prism or any other surface turns off the straight line is a
//! bounce (indirect, `base::photon`): shadow rays stop there and the
//! photons bring it.
//!
//! Radiance passes `trans` only when its roughness is 0; slowlight's trans
//! sends its specular transmission straight on at any roughness (a delta
//! lobe, `shading::lobes`), photons included, so shadow rays pass it at any
//! roughness too. Thin sheets keep the path length (photons add n = 1 on
//! both sides), so arrival times stay the straight line's.
//!
//! An `illum` passes the shadow rays aimed at a `light`, a `spotlight` or
//! a distant `light` (the sun) by its alternate and stops those aimed at a
//! glow or another illum, whose light it stands for (source.c's
//! `illumblock`); photons do the same (`photons::emitter`).
//!
//! Parameters: the accelerator and, where some surface passes shadow rays,
//! the shading.

use crate::geometry::{offset_origin, Intersector, Ray};
use crate::scene::Rgb;
use crate::shading::{Shaded, Shading, RayKind};

/// Surfaces a shadow ray passes at most (one past them is taken as blocked).
const MAX_CROSSINGS: usize = 64;

/// How shadow rays meet the scene.
#[derive(Clone, Copy)]
pub struct Shadow<'a> {
    pub accel: &'a dyn Intersector,
    /// The shading, if any surface passes shadow rays.
    shading: Option<&'a Shading>,
    /// The view of the points the rays leave.
    view: RayKind,
    /// Aimed at a glow or an illum: illums stop the rays.
    weak: bool,
}

impl<'a> Shadow<'a> {
    /// Every surface stops shadow rays.
    pub fn opaque(accel: &'a dyn Intersector) -> Shadow<'a> {
        Shadow { accel, shading: None, view: RayKind::Eye, weak: false }
    }

    /// Shadow rays pass the surfaces of `shading` that transmit them.
    pub fn through(accel: &'a dyn Intersector, shading: &'a Shading) -> Shadow<'a> {
        Shadow { accel, shading: shading.passes_shadow_rays().then_some(shading), view: RayKind::Eye, weak: false }
    }

    /// The same, for rays that leave points seen as `view`.
    pub fn seen_from(self, view: RayKind) -> Shadow<'a> {
        Shadow { view, ..self }
    }

    /// The same, for rays aimed at a weak source (a glow or an illum) if `weak`.
    #[inline]
    pub fn aimed_at_weak(self, weak: bool) -> Shadow<'a> {
        Shadow { weak, ..self }
    }

    /// True if an illum may stop rays aimed at weak sources and not the others'.
    pub fn illums_stop_weak(&self) -> bool {
        self.shading.is_some_and(Shading::has_illums)
    }

    /// True if some surface passes shadow rays.
    pub fn passes(&self) -> bool {
        self.shading.is_some()
    }

    /// The transmission along `ray` (unit direction) up to `tmax`: all ones
    /// when nothing is in the way, `None` when something stops it.
    #[inline]
    pub fn transmittance(&self, ray: &Ray, tmax: f32) -> Option<Rgb> {
        if !self.accel.occluded(ray, tmax) {
            return Some([1.0; 3]);
        }
        self.walk(self.shading?, ray, tmax)
    }

    /// Follows a blocked ray through the surfaces that pass it.
    fn walk(&self, shading: &Shading, ray: &Ray, tmax: f32) -> Option<Rgb> {
        let mut t = [1.0f32; 3];
        let mut r = *ray;
        let mut left = tmax;
        for _ in 0..MAX_CROSSINGS {
            let Some(hit) = self.accel.intersect(&r, left) else { return Some(t) };
            let shaded = match shading.at(&hit, &r, self.view) {
                Shaded::Illum if !self.weak => shading.alternate(&hit, &r, self.view),
                shaded => shaded,
            };
            match shaded {
                Shaded::Transparent => {}
                Shaded::Emitter(_) | Shaded::Illum => return None,
                Shaded::Surface(bsdf) => {
                    let k = bsdf.straight_through(r.d)?;
                    t = [0, 1, 2].map(|c| t[c] * k[c]);
                }
            }
            let o = offset_origin(hit.p, hit.n, r.d);
            left -= (o - r.o).dot(r.d);
            if left <= 0.0 {
                return Some(t);
            }
            r = Ray::new(o, r.d);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{self, Backend};
    use crate::scene::parser::{parse_str, LoadOptions};
    use crate::shading::glass::glass_rt;
    use glam::Vec3;

    /// Two panes (glass, then trans) and an opaque wall along +x.
    const PANES: &str = "void glass g 0 0 3 .9 .8 .7\n\
        void trans t 0 0 7 .5 .6 .7 0 0 .8 .25\n\
        void plastic wall 0 0 5 .5 .5 .5 0 0\n\
        g polygon pane 0 0 12  1 -5 -5  1 5 -5  1 5 5  1 -5 5\n\
        t polygon diffuser 0 0 12  2 -5 -5  2 -5 5  2 5 5  2 5 -5\n\
        wall polygon w 0 0 12  3 -5 -5  3 5 -5  3 5 5  3 -5 5\n";

    #[test]
    fn shadow_rays_keep_the_panes_transmission() {
        let scene = parse_str(PANES, "panes.rad", &LoadOptions::default()).unwrap();
        let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
        let shading = Shading::new(&scene);
        let shadow = Shadow::through(accel.as_ref(), &shading);
        let d = Vec3::new(1.0, 0.3, -0.2).normalize();
        let ray = Ray::new(Vec3::ZERO, d);
        // Glass at its angle (m_glass.c), then trans's (1 − spec)·trans·tspec·C.
        let tg = glass_rt(d.x, [0.9, 0.8, 0.7], 1.52).1;
        let want = [0, 1, 2].map(|c| tg[c] * [0.5, 0.6, 0.7][c] * 0.8 * 0.25);
        let got = shadow.transmittance(&ray, 2.5 / d.x).expect("passes both panes");
        for c in 0..3 {
            assert!((got[c] - want[c]).abs() < 1e-6, "{got:?} vs {want:?}");
        }
        // Up to the glass only, and before it: nothing in the way.
        let one = shadow.transmittance(&ray, 1.5 / d.x).unwrap();
        assert!((one[1] - tg[1]).abs() < 1e-6, "{one:?}");
        assert_eq!(shadow.transmittance(&ray, 0.5 / d.x), Some([1.0; 3]));
        // The wall stops it; an opaque shadow stops at the glass.
        assert_eq!(shadow.transmittance(&ray, f32::INFINITY), None);
        assert_eq!(Shadow::opaque(accel.as_ref()).transmittance(&ray, 1.5 / d.x), None);
    }

    #[test]
    fn dielectric_stops_shadow_rays() {
        let text = "void dielectric d 0 0 5 .9 .9 .9 1.5 0\nd sphere s 0 0 4 2 0 0 .5\n";
        let scene = parse_str(text, "d.rad", &LoadOptions::default()).unwrap();
        let accel = geometry::build(&scene, &|_| true, Backend::Bvh).unwrap();
        let shading = Shading::new(&scene);
        assert!(!shading.passes_shadow_rays());
        let shadow = Shadow::through(accel.as_ref(), &shading);
        assert_eq!(shadow.transmittance(&Ray::new(Vec3::ZERO, Vec3::X), f32::INFINITY), None);
    }
}
