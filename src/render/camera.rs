//! Eye rays for a Radiance view, exactly as Radiance's `viewray()` computes
//! them, for all six view types including view shift (`-vs`), lift (`-vl`)
//! and fore/aft clipping (`-vo`, `-va`).
//!
//! Image positions are in pixels with (0, 0) at the top-left corner of the
//! image, x to the right and y downward, so `(x + 0.5, y + 0.5)` is the
//! centre of pixel (x, y). (Radiance's own image y axis points up; the flip
//! happens here.)
//!
//! Clipping follows Radiance: for perspective and cylindrical views the
//! fore and aft clipping surfaces are a plane (cylinder) at distance `vo`
//! (`va`) along the view direction, so off-axis rays start further than `vo`
//! from the eye; for the other types they are at distance `vo`/`va` along
//! each ray. The returned `tmax` is measured from the clipped origin.

use crate::geometry::Ray;
use crate::scene::view::{View, ViewError, ViewType};
use glam::DVec3;

/// Radiance's `FTINY`.
const FTINY: f64 = 1e-6;

/// A view precomputed for one image resolution (Radiance's `setview()`).
#[derive(Clone, Debug)]
pub struct Camera {
    vtype: ViewType,
    vp: DVec3,
    /// Unit view direction.
    vdir: DVec3,
    /// Horizontal and vertical image vectors, scaled as in `setview()`
    /// (unit length for angular, planisphere and, horizontally, cylindrical).
    hvec: DVec3,
    vvec: DVec3,
    /// Squared image extents (`hn2`, `vn2`).
    hn2: f64,
    vn2: f64,
    vh: f64,
    vv: f64,
    vs: f64,
    vl: f64,
    vo: f64,
    va: f64,
    inv_w: f64,
    inv_h: f64,
}

impl Camera {
    /// Validates `view` and precomputes its image vectors for a
    /// `width` x `height` image.
    pub fn new(view: &View, width: u32, height: u32) -> Result<Camera, ViewError> {
        view.validate()?;
        if width == 0 || height == 0 {
            return Err(ViewError::Invalid(format!(
                "image resolution {width}x{height} has no pixels"
            )));
        }
        let vdir = view.vd.normalize();
        let hdir = vdir.cross(view.vu.normalize()).normalize();
        let vdir_up = hdir.cross(vdir);
        let (hn, vn) = view.image_extents();
        let (hscale, vscale) = match view.vtype {
            ViewType::Angular | ViewType::Planisphere => (1.0, 1.0),
            ViewType::Cylindrical => (1.0, vn),
            _ => (hn, vn),
        };
        Ok(Camera {
            vtype: view.vtype,
            vp: view.vp,
            vdir,
            hvec: hdir * hscale,
            vvec: vdir_up * vscale,
            hn2: hn * hn,
            vn2: vn * vn,
            vh: view.vh,
            vv: view.vv,
            vs: view.vs,
            vl: view.vl,
            vo: view.vo,
            va: view.va,
            inv_w: 1.0 / width as f64,
            inv_h: 1.0 / height as f64,
        })
    }

    /// Eye ray through image position (x, y) in pixels (see the module doc),
    /// with its normalised direction and the aft clipping distance along it
    /// (`f32::INFINITY` when `-va` is 0). `None` where the view has no ray
    /// (outside a fisheye's circle).
    pub fn ray(&self, x: f64, y: f64) -> Option<(Ray, f32)> {
        let x = x * self.inv_w + self.vs - 0.5;
        let y = (1.0 - y * self.inv_h) + self.vl - 0.5;
        let aft = self.va > FTINY;
        let along = |dir: DVec3| self.vdir * dir.x + self.hvec * dir.y + self.vvec * dir.z;
        // (origin, unnormalised direction, aft distance along that direction)
        let (o, d, tmax) = match self.vtype {
            ViewType::Parallel => {
                let o = self.vp + self.vdir * self.vo + self.hvec * x + self.vvec * y;
                (o, self.vdir, self.va - self.vo)
            }
            ViewType::Perspective => {
                let d = along(DVec3::new(1.0, x, y));
                let len = d.length();
                (self.vp + d * self.vo, d, (self.va - self.vo) * len)
            }
            ViewType::Hemispherical => {
                let z = 1.0 - x * x * self.hn2 - y * y * self.vn2;
                if z < 0.0 {
                    return None;
                }
                let d = along(DVec3::new(z.sqrt(), x, y));
                (self.vp + d * self.vo, d, self.va - self.vo)
            }
            ViewType::Cylindrical => {
                let a = x * self.vh.to_radians();
                let d = along(DVec3::new(a.cos(), a.sin(), y));
                let len = d.length();
                (self.vp + d * self.vo, d, (self.va - self.vo) * len)
            }
            ViewType::Angular => {
                let (x, y) = (x * self.vh / 180.0, y * self.vv / 180.0);
                let r2 = x * x + y * y;
                if r2 > 1.0 {
                    return None;
                }
                let r = r2.sqrt();
                let z = (std::f64::consts::PI * r).cos();
                let s = if r <= FTINY {
                    std::f64::consts::PI
                } else {
                    (1.0 - z * z).max(0.0).sqrt() / r
                };
                let d = along(DVec3::new(z, x * s, y * s));
                (self.vp + d * self.vo, d, self.va - self.vo)
            }
            ViewType::Planisphere => {
                let (x, y) = (x * self.hn2.sqrt(), y * self.vn2.sqrt());
                let r2 = x * x + y * y;
                let z = (1.0 - r2) / (1.0 + r2);
                let d = along(DVec3::new(z, x * (1.0 + z), y * (1.0 + z)));
                (self.vp + d * self.vo, d, self.va - self.vo)
            }
        };
        let dir = d.normalize();
        let tmax = if aft { tmax as f32 } else { f32::INFINITY };
        Some((Ray::new(o.as_vec3(), dir.as_vec3()), tmax))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn view(s: &str) -> View {
        let a: Vec<String> = s.split_whitespace().map(String::from).collect();
        let mut v = View::default();
        let mut i = 0;
        while i < a.len() {
            let n = v.apply_args(&a[i..], "test").unwrap();
            assert!(n > 0, "{}", a[i]);
            i += n;
        }
        v
    }

    fn cam(s: &str, w: u32, h: u32) -> Camera {
        Camera::new(&view(s), w, h).unwrap()
    }

    fn angle_deg(a: Vec3, b: Vec3) -> f32 {
        a.normalize()
            .dot(b.normalize())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    const TYPES: [&str; 6] = [
        "-vtv -vh 60 -vv 40",
        "-vtl -vh 10 -vv 8",
        "-vta -vh 180 -vv 180",
        "-vth -vh 180 -vv 180",
        "-vtc -vh 360 -vv 90",
        "-vts -vh 180 -vv 180",
    ];

    #[test]
    fn centre_ray_is_view_direction_for_every_type() {
        for t in TYPES {
            let c = cam(&format!("{t} -vp 1 2 3 -vd 1 1 0 -vu 0 0 1"), 64, 48);
            let (r, tmax) = c.ray(32.0, 24.0).unwrap();
            let vd = Vec3::new(1.0, 1.0, 0.0).normalize();
            assert!((r.d - vd).length() < 1e-6, "{t}: {:?}", r.d);
            assert!(
                (r.o - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-5,
                "{t}: {:?}",
                r.o
            );
            assert_eq!(tmax, f32::INFINITY);
        }
    }

    #[test]
    fn perspective_edges_make_half_the_view_angle() {
        let c = cam("-vh 90 -vv 60", 200, 100);
        let vd = Vec3::Y;
        let (left, _) = c.ray(0.0, 50.0).unwrap();
        let (right, _) = c.ray(200.0, 50.0).unwrap();
        let (top, _) = c.ray(100.0, 0.0).unwrap();
        assert!((angle_deg(left.d, vd) - 45.0).abs() < 1e-4);
        assert!((angle_deg(right.d, vd) - 45.0).abs() < 1e-4);
        assert!((angle_deg(top.d, vd) - 30.0).abs() < 1e-4);
        // Image x goes along vd x vu = +X, image row 0 is at the top (+Z).
        assert!(left.d.x < 0.0 && right.d.x > 0.0 && top.d.z > 0.0);
        // Top-left corner: the ray's components are (-tan 45, 1, tan 30).
        let (corner, _) = c.ray(0.0, 0.0).unwrap();
        let expect = Vec3::new(-1.0, 1.0, 30f32.to_radians().tan()).normalize();
        assert!((corner.d - expect).length() < 1e-6);
    }

    #[test]
    fn parallel_rays_are_parallel_and_span_the_view_size() {
        let c = cam("-vtl -vh 10 -vv 8 -vp 0 0 0", 100, 80);
        let (a, _) = c.ray(0.0, 40.0).unwrap();
        let (b, _) = c.ray(100.0, 40.0).unwrap();
        let (t, _) = c.ray(50.0, 0.0).unwrap();
        assert_eq!(a.d, Vec3::Y);
        assert_eq!(b.d, Vec3::Y);
        assert!((b.o - a.o - Vec3::new(10.0, 0.0, 0.0)).length() < 1e-5);
        assert!((t.o - Vec3::new(0.0, 0.0, 4.0)).length() < 1e-5);
    }

    #[test]
    fn fisheyes_have_no_ray_outside_their_circle() {
        let c = cam("-vth -vh 180 -vv 180", 100, 100);
        assert!(c.ray(0.5, 0.5).is_none());
        let (edge, _) = c.ray(100.0, 50.0).unwrap();
        assert!((angle_deg(edge.d, Vec3::Y) - 90.0).abs() < 1e-3);

        let c = cam("-vta -vh 360 -vv 360", 100, 100);
        assert!(c.ray(1.0, 1.0).is_none());
        // Half way to the edge of a 360-degree fisheye looks sideways.
        let (side, _) = c.ray(75.0, 50.0).unwrap();
        assert!((angle_deg(side.d, Vec3::Y) - 90.0).abs() < 1e-3);
        let (back, _) = c.ray(100.0, 50.0).unwrap();
        assert!((angle_deg(back.d, Vec3::Y) - 180.0).abs() < 0.1);

        let c = cam("-vta -vh 180 -vv 180", 100, 100);
        let (edge, _) = c.ray(100.0, 50.0).unwrap();
        assert!((angle_deg(edge.d, Vec3::Y) - 90.0).abs() < 1e-3);
    }

    #[test]
    fn cylindrical_and_planisphere() {
        let c = cam("-vtc -vh 360 -vv 90", 360, 100);
        // x = 3/4 of the width is 90 degrees to the right, at the horizon.
        let (r, _) = c.ray(270.0, 50.0).unwrap();
        assert!((r.d - Vec3::X).length() < 1e-6, "{:?}", r.d);
        let (back, _) = c.ray(0.0, 50.0).unwrap();
        assert!((back.d + Vec3::Y).length() < 1e-6, "{:?}", back.d);
        // Top edge: elevation vv/2 = 45 degrees, whatever the azimuth.
        for x in [0.0, 90.0, 200.0] {
            let (t, _) = c.ray(x, 0.0).unwrap();
            assert!((t.d.z.asin().to_degrees() - 45.0).abs() < 1e-3);
        }

        let c = cam("-vts -vh 180 -vv 180", 100, 100);
        let (edge, _) = c.ray(0.0, 50.0).unwrap();
        assert!((edge.d + Vec3::X).length() < 1e-6, "{:?}", edge.d);
        // Stereographic: image radius r (edge = 1) maps to angle 2 atan(r).
        let (q, _) = c.ray(75.0, 50.0).unwrap();
        assert!((angle_deg(q.d, Vec3::Y) - 2.0 * 0.5f32.atan().to_degrees()).abs() < 1e-3);
        for (r, _) in [c.ray(3.0, 7.0).unwrap(), c.ray(99.0, 1.0).unwrap()] {
            assert!((r.d.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn shift_and_lift() {
        // -vs 1 moves the image one width right: the centre pixel looks
        // through the image plane at x = hn = 2 tan(45) = 2.
        let c = cam("-vh 90 -vv 90 -vs 1", 10, 10);
        let (r, _) = c.ray(5.0, 5.0).unwrap();
        assert!((r.d - Vec3::new(2.0, 1.0, 0.0).normalize()).length() < 1e-6);
        let c = cam("-vh 90 -vv 90 -vl 0.5", 10, 10);
        let (r, _) = c.ray(5.0, 5.0).unwrap();
        assert!((r.d - Vec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn clipping_planes() {
        let c = cam("-vh 90 -vv 90 -vo 2 -va 10", 10, 10);
        for (x, y) in [(5.0, 5.0), (0.0, 5.0), (10.0, 0.0)] {
            let (r, tmax) = c.ray(x, y).unwrap();
            // Origin on the plane y = 2, far end on the plane y = 10.
            assert!((r.o.y - 2.0).abs() < 1e-5, "{:?}", r.o);
            assert!((r.at(tmax).y - 10.0).abs() < 1e-4, "{:?}", r.at(tmax));
        }
        let c = cam("-vth -vh 180 -vv 180 -vo 2 -va 10", 10, 10);
        let (r, tmax) = c.ray(9.0, 5.0).unwrap();
        assert!((r.o.length() - 2.0).abs() < 1e-5);
        assert!((tmax - 8.0).abs() < 1e-5);
    }

    #[test]
    fn rejects_bad_views() {
        assert!(Camera::new(&view("-vh 200"), 10, 10).is_err());
        assert!(Camera::new(&view(""), 0, 10).is_err());
    }
}
