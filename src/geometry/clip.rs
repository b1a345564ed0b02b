//! Radiance's `antimatter` (m_clip.c, raytrace.c `raycont`): a ray that
//! meets an antimatter surface from its front enters the volume and becomes
//! blind to the surfaces of the materials the antimatter names; meeting one
//! from the back it leaves, and sees them again. Where a ray leaves (or
//! enters) the volume while inside an object of those materials (their
//! surfaces skipped more often from the front than from the back), the
//! antimatter surface is shaded by the first named material with its
//! normal flipped: the cut face of a wall looks like the wall.
//!
//! [`Clipped`] wraps an accelerator that holds the antimatter surfaces and
//! answers nearest-hit and shadow queries so, for every ray (eye rays,
//! photons, shadow rays, gathers): each ray starts blind to nothing, as in
//! Radiance with the viewpoint outside every antimatter volume (its rule);
//! a ray that starts inside one (after scattering there) sees its
//! materials. The shaded cut face is reported as a hit on the first scene
//! surface of that material (the shading is per material), normal
//! flipped; without such a surface the face stays invisible. An
//! antimatter of `void` only, or inside an instance, stays transparent
//! (left out of the accelerator).
//!
//! Parameters: the scene (which surfaces are antimatter, what they cancel)
//! and the inner accelerator.

use super::{offset_origin, Hit, Intersector, Ray};
use crate::scene::{Material, Scene};

/// Crossings followed along one ray, at most (a ray past them is taken as blocked).
const MAX_CROSSINGS: usize = 64;

/// Materials a ray can be blind to at once, and cancelled materials whose crossings it counts.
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

    /// `inner` (built with the antimatter surfaces) answering as Radiance's antimatter.
    pub fn wrap(self, inner: Box<dyn Intersector>) -> Clipped {
        Clipped { inner, clip: self }
    }
}

/// An accelerator whose rays are blinded by antimatter (see the module notes).
pub struct Clipped {
    inner: Box<dyn Intersector>,
    clip: Antimatter,
}

/// A small set of materials with a count each, on the stack.
struct Counts {
    ids: [u32; MAX_SET],
    counts: [i32; MAX_SET],
    len: usize,
}

impl Counts {
    fn new() -> Self {
        Counts { ids: [NONE; MAX_SET], counts: [0; MAX_SET], len: 0 }
    }

    fn get(&self, id: u32) -> i32 {
        self.ids[..self.len].iter().position(|&x| x == id).map_or(0, |k| self.counts[k])
    }

    /// Adds `by` to `id`'s count (a full set drops new materials, as if never crossed).
    fn add(&mut self, id: u32, by: i32) {
        match self.ids[..self.len].iter().position(|&x| x == id) {
            Some(k) => self.counts[k] += by,
            None if self.len < MAX_SET => {
                self.ids[self.len] = id;
                self.counts[self.len] = by;
                self.len += 1;
            }
            None => {}
        }
    }

    fn set(&mut self, id: u32, v: i32) {
        let by = v - self.get(id);
        self.add(id, by);
    }
}

impl Intersector for Clipped {
    fn intersect(&self, ray: &Ray, tmax: f32) -> Option<Hit> {
        // Materials the ray is blind to (count > 0), and the net front-minus-back
        // crossings of the surfaces it skipped, per material.
        let mut blind = Counts::new();
        let mut crossed = Counts::new();
        let (mut o, mut t0) = (ray.o, 0.0f32);
        for _ in 0..MAX_CROSSINGS {
            let h = self.inner.intersect(&Ray::new(o, ray.d), tmax - t0)?;
            let t = t0 + h.t;
            let front = ray.d.dot(h.n) < 0.0;
            let s = h.surface as usize;
            match self.clip.role.get(s).copied().unwrap_or(NONE) {
                NONE => {
                    let m = self.clip.material.get(s).copied().unwrap_or(NONE);
                    if m == NONE || blind.get(m) <= 0 {
                        return Some(Hit { t, ..h });
                    }
                    crossed.add(m, if front { 1 } else { -1 });
                }
                r => {
                    let a = &self.clip.anti[r as usize];
                    for &m in &a.cancels {
                        blind.set(m, front as i32);
                    }
                    let inside: i32 = a.cancels.iter().map(|&m| crossed.get(m)).sum();
                    if let (true, Some(face)) = (inside > 0, a.face) {
                        return Some(Hit { t, n: -h.n, surface: face, ..h });
                    }
                }
            }
            o = offset_origin(h.p, h.n, ray.d);
            t0 = t;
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
    use crate::geometry::{build, Backend};
    use crate::scene::parser::{parse_str, LoadOptions};
    use glam::Vec3;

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
        clip.wrap(accel)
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
    }

    #[test]
    fn void_antimatter_cancels_nothing() {
        let scene = parse_str("void antimatter a 1 void 0 0\na sphere s 0 0 4 0 0 0 1\n", "a.rad", &LoadOptions::default()).unwrap();
        assert!(Antimatter::of(&scene).is_none());
    }
}
