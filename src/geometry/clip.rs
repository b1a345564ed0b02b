//! Radiance's `antimatter` (m_clip.c, raytrace.c `raycont`): a ray that
//! meets an antimatter surface from its front enters the volume and becomes
//! blind to the surfaces of the materials the antimatter names; meeting one
//! from the back it leaves, and sees them again. Where a ray leaves (or
//! enters) the volume while inside an object of those materials, the
//! antimatter surface is shaded by the first named material with its
//! normal flipped: the cut face of a wall looks like the wall.
//!
//! [`Clipped`] wraps an accelerator that holds the antimatter surfaces and
//! answers nearest-hit and shadow queries so, for every ray (eye rays,
//! photons, shadow rays, gathers). Radiance carries the blind set from ray
//! to ray and counts the crossings of a ray's ancestors; here both are
//! found from the geometry, which is the same for closed volumes with
//! outward normals and rays that started outside them (Radiance's rules):
//! a ray starts blind to an antimatter's materials when the first
//! antimatter surface along it is met from the back (it starts inside,
//! after glass or a scattering there), and a point is inside an object of
//! a material when the first of its surfaces along the ray is met from the
//! back. The shaded cut face is reported as a hit on the first surface of
//! that material (the shading is per material), normal flipped; without
//! such a surface the face stays invisible. An antimatter of `void` only,
//! or inside an instance, stays transparent (left out of the accelerator).
//!
//! Parameters: the scene (which surfaces are antimatter, what they cancel)
//! and the inner accelerator.

use super::{build, offset_origin, Backend, GeometryError, Hit, Intersector, Ray};
use crate::scene::{Material, Scene};
use glam::Vec3;

/// Crossings followed along one ray, at most (a ray past them is taken as blocked).
const MAX_CROSSINGS: usize = 64;

/// Materials a ray can be blind to at once.
const MAX_SET: usize = 16;

const NONE: u32 = u32::MAX;

/// One antimatter material.
struct Anti {
    cancels: Vec<u32>,
    /// The hit index the cut face shades as (a surface of the first cancelled material).
    face: Option<u32>,
}

/// Which surfaces are antimatter and what every surface's material is.
pub struct Antimatter {
    /// Per hit index: the material (NONE without one).
    material: Vec<u32>,
    /// Per hit index: its entry in `anti` (NONE if not antimatter).
    role: Vec<u32>,
    anti: Vec<Anti>,
}

impl Antimatter {
    /// The scene's antimatter surfaces; `None` if no antimatter of the
    /// scene's own surfaces cancels a material.
    pub fn of(scene: &Scene) -> Option<Antimatter> {
        let n = scene.hit_surfaces();
        let material: Vec<u32> = (0..n as u32).map(|i| scene.hit_surface(i).and_then(|(_, m)| m).unwrap_or(NONE)).collect();
        let mut anti_of_material = vec![NONE; scene.materials.len()];
        let mut anti = Vec::new();
        let mut role = vec![NONE; n];
        for (i, s) in scene.surfaces.iter().enumerate() {
            let Some(m) = s.material else { continue };
            let Material::Antimatter { cancels } = &scene.materials[m as usize].material else { continue };
            if cancels.is_empty() {
                continue;
            }
            if anti_of_material[m as usize] == NONE {
                let face = material.iter().position(|&x| x == cancels[0]).map(|k| k as u32);
                anti_of_material[m as usize] = anti.len() as u32;
                anti.push(Anti { cancels: cancels.clone(), face });
            }
            role[i] = anti_of_material[m as usize];
        }
        (!anti.is_empty()).then_some(Antimatter { material, role, anti })
    }

    /// True for the antimatter surfaces the accelerator must hold.
    pub fn is_antimatter(&self, surface: usize) -> bool {
        self.role.get(surface).is_some_and(|&r| r != NONE)
    }

    /// `inner` (built from `scene` with the antimatter surfaces) answering
    /// as Radiance's antimatter.
    pub fn wrap(self, scene: &Scene, inner: Box<dyn Intersector>) -> Result<Clipped, GeometryError> {
        let volumes = build(scene, &|i| self.is_antimatter(i), Backend::Bvh)?;
        Ok(Clipped { inner, volumes, clip: self })
    }
}

/// An accelerator whose rays are blinded by antimatter (see the module notes).
pub struct Clipped {
    inner: Box<dyn Intersector>,
    /// The antimatter surfaces alone, to find whether a ray starts inside one.
    volumes: Box<dyn Intersector>,
    clip: Antimatter,
}

/// The materials a ray is blind to, on the stack.
struct Blind {
    ids: [u32; MAX_SET],
    len: usize,
}

impl Blind {
    fn contains(&self, id: u32) -> bool {
        self.ids[..self.len].contains(&id)
    }

    /// Enters (adds `ids`) or leaves (removes them); a full set takes no more.
    fn update(&mut self, ids: &[u32], enter: bool) {
        for &id in ids {
            match (self.ids[..self.len].iter().position(|&x| x == id), enter) {
                (None, true) if self.len < MAX_SET => {
                    self.ids[self.len] = id;
                    self.len += 1;
                }
                (Some(k), false) => {
                    self.ids[k] = self.ids[self.len - 1];
                    self.len -= 1;
                }
                _ => {}
            }
        }
    }
}

impl Clipped {
    fn role(&self, surface: u32) -> u32 {
        self.clip.role.get(surface as usize).copied().unwrap_or(NONE)
    }

    fn material(&self, surface: u32) -> u32 {
        self.clip.material.get(surface as usize).copied().unwrap_or(NONE)
    }

    /// True if `o` lies inside an object of one of `cancels`: the first of
    /// their surfaces along `d` is met from the back (closed objects with
    /// outward normals, as Radiance's count of crossings assumes).
    fn inside_cancelled(&self, o: Vec3, d: Vec3, cancels: &[u32]) -> bool {
        let mut o = o;
        for _ in 0..MAX_CROSSINGS {
            let Some(h) = self.inner.intersect(&Ray::new(o, d), f32::INFINITY) else { return false };
            if cancels.contains(&self.material(h.surface)) {
                return d.dot(h.n) > 0.0;
            }
            o = offset_origin(h.p, h.n, d);
        }
        false
    }
}

impl Intersector for Clipped {
    fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit> {
        let mut blind = Blind { ids: [NONE; MAX_SET], len: 0 };
        // A ray that starts inside an antimatter volume (its first antimatter
        // surface met from the back) is blind to what it cancels, as
        // Radiance's rays that entered it and scattered or passed glass there.
        if let Some(h) = self.volumes.intersect(ray, f32::INFINITY) {
            if ray.d.dot(h.n) > 0.0 {
                blind.update(&self.clip.anti[self.role(h.surface) as usize].cancels, true);
            }
        }
        let (mut o, mut t0) = (ray.o, 0.0f32);
        // Each crossing restarts from an offset origin: the hit's parameter
        // is measured on the first ray, or a port coinciding with the hit
        // would seem beyond it (see `Ports::crossed`).
        let inv_d2 = ray.d.length_squared().recip();
        for _ in 0..MAX_CROSSINGS {
            let h = self.inner.intersect(&Ray::new(o, ray.d), tmax - t0)?;
            let t = if t0 == 0.0 { h.t } else { (h.p - ray.o).dot(ray.d) * inv_d2 };
            match self.role(h.surface) {
                NONE => {
                    let m = self.material(h.surface);
                    if m == NONE || !blind.contains(m) {
                        return Some(Hit { t, ..h });
                    }
                }
                r => {
                    let a = &self.clip.anti[r as usize];
                    blind.update(&a.cancels, ray.d.dot(h.n) < 0.0);
                    if let Some(face) = a.face {
                        if self.inside_cancelled(offset_origin(h.p, h.n, ray.d), ray.d, &a.cancels) {
                            return Some(Hit { t, n: -h.n, ns: -h.ns, surface: face, ..h });
                        }
                    }
                }
            }
            o = offset_origin(h.p, h.n, ray.d);
            t0 = (o - ray.o).dot(ray.d) * inv_d2;
            if t0 >= tmax {
                return None;
            }
        }
        None
    }

    fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        // Most shadow rays meet nothing at all: only blocked ones need the walk.
        self.inner.occluded(ray, tmax) && self.intersect(ray, tmax).is_some()
    }

    fn backend(&self) -> &'static str {
        self.inner.backend()
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parser::{parse_str, LoadOptions};

    /// A wall slab x ∈ [0, 1] (outward normals), and an antimatter box
    /// cutting a hole through it around y = z = 0, a little longer than
    /// the wall is thick.
    const PORTAL: &str = "void plastic wall 0 0 5 .5 .5 .5 0 0\n\
        wall polygon w_in 0 0 12  1 -5 -5  1 5 -5  1 5 5  1 -5 5\n\
        wall polygon w_out 0 0 12  0 -5 -5  0 -5 5  0 5 5  0 5 -5\n\
        void antimatter hole 1 wall 0 0\n\
        hole polygon h_out 0 0 12  -0.1 -1 -1  -0.1 -1 1  -0.1 1 1  -0.1 1 -1\n\
        hole polygon h_in 0 0 12  1.1 -1 -1  1.1 1 -1  1.1 1 1  1.1 -1 1\n\
        hole polygon h_side 0 0 12  -0.1 1 -1  -0.1 1 1  1.1 1 1  1.1 1 -1\n";

    fn clipped(text: &str) -> Clipped {
        let scene = parse_str(text, "portal.rad", &LoadOptions::default()).unwrap();
        let clip = Antimatter::of(&scene).expect("antimatter");
        let accel = build(&scene, &|_| true, Backend::Bvh).unwrap();
        clip.wrap(&scene, accel).unwrap()
    }

    #[test]
    fn antimatter_cuts_a_hole_and_shades_its_cut_face() {
        let c = clipped(PORTAL);
        // Through the hole, either way: nothing.
        assert!(c.intersect(&Ray::new(Vec3::new(-3.0, 0.2, 0.3), Vec3::X), f32::INFINITY).is_none());
        assert!(c.intersect(&Ray::new(Vec3::new(3.0, 0.2, 0.3), -Vec3::X), f32::INFINITY).is_none());
        assert!(!c.occluded(&Ray::new(Vec3::new(-3.0, 0.2, 0.3), Vec3::X), 10.0));
        // Beside the hole the wall is there, on its own surface.
        let h = c.intersect(&Ray::new(Vec3::new(-3.0, 2.0, 0.3), Vec3::X), f32::INFINITY).unwrap();
        assert!((h.t - 3.0).abs() < 1e-4 && h.surface == 1, "{h:?}");
        assert!(c.occluded(&Ray::new(Vec3::new(-3.0, 2.0, 0.3), Vec3::X), 10.0));
        // Into the hole and out through its side inside the wall: the cut
        // face, shaded as the wall (surface 0 is the wall's first), facing the ray.
        let d = Vec3::new(1.0, 1.0, 0.0).normalize();
        let h = c.intersect(&Ray::new(Vec3::new(-0.5, 0.0, 0.0), d), f32::INFINITY).unwrap();
        assert!((h.p.y - 1.0).abs() < 1e-4 && h.p.x > 0.0 && h.p.x < 1.0, "{h:?}");
        assert_eq!(h.surface, 0);
        assert!(h.n.dot(d) < 0.0 && (h.t - 2f32.sqrt()).abs() < 1e-3, "{h:?}");
        // Through both faces of the wall, then out through the side beyond
        // it (x = 1.05): crossed in and out, so no cut face, nothing.
        let h = c.intersect(&Ray::new(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(1.55, 1.0, 0.0).normalize()), f32::INFINITY);
        assert!(h.is_none(), "{h:?}");
        // Starting inside the hole and the wall (past glass there): blind to the wall.
        assert!(c.intersect(&Ray::new(Vec3::new(0.5, 0.0, 0.0), Vec3::X), f32::INFINITY).is_none());
        assert!(c.intersect(&Ray::new(Vec3::new(0.5, 0.0, 0.0), -Vec3::X), f32::INFINITY).is_none());
        // Starting inside the wall beside the hole: the wall is there.
        assert!(c.intersect(&Ray::new(Vec3::new(0.5, 3.0, 0.0), Vec3::X), f32::INFINITY).is_some());
    }

    #[test]
    fn a_hit_through_the_hole_is_at_its_distance_on_the_first_ray() {
        // A pane at x = 0.5 inside the hole and a screen at x = 3: the
        // crossings before them must not shorten t (photon ports on such a
        // pane compare t with their own, mirror.rad's portal).
        let text = format!("{PORTAL}void glass g 0 0 3 .9 .9 .9\ng polygon pane 0 0 12  0.5 -1 -1  0.5 1 -1  0.5 1 1  0.5 -1 1\n\
            wall polygon screen 0 0 12  3 -5 -5  3 -5 5  3 5 5  3 5 -5\n");
        let c = clipped(&text);
        let d = Vec3::new(1.0, 0.1, -0.05);
        let o = Vec3::new(-3.0, 0.1, 0.2);
        let h = c.intersect(&Ray::new(o, d), f32::INFINITY).unwrap();
        assert!(((h.t - 3.5) / 3.5).abs() < 1e-6, "{h:?}");
        let past = Ray::new(h.p + d * 1e-3, d);
        let h2 = c.intersect(&past, f32::INFINITY).unwrap();
        assert!(((h2.t - (6.0 - 3.5 - 1e-3)) / 2.5).abs() < 1e-5, "{h2:?}");
    }

    #[test]
    fn void_antimatter_cancels_nothing() {
        let scene = parse_str("void antimatter a 1 void 0 0\na sphere s 0 0 4 0 0 0 1\n", "a.rad", &LoadOptions::default()).unwrap();
        assert!(Antimatter::of(&scene).is_none());
    }
}
