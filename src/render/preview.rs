//! A quick steady-state preview: direct light with shadows, before any
//! photon is traced, so the view and the scene can be checked.
//!
//! Parameters: `shadow_samples` points per source per hit (stratified), and
//! `spp` jittered eye rays per pixel. Mirrors and glass are followed up to
//! `MAX_DEPTH` specular bounces. Pixel values are radiance in W/sr/m².

use crate::geometry::{offset_origin, Intersector, Ray};
use crate::materials::{glass_rt, mean, reflect, Response};
use crate::photons::emitter::Emitters;
use crate::base::sampling::Rng;
use crate::render::camera::Camera;
use crate::render::direct::DirectLight;
use crate::scene::{Material, Rgb, Scene};
use rayon::prelude::*;

const MAX_DEPTH: u32 = 6;

pub struct Preview<'a> {
    pub scene: &'a Scene,
    pub accel: &'a dyn Intersector,
    pub emitters: &'a Emitters,
    pub responses: &'a [Response],
    pub shadow_samples: u32,
    pub spp: u32,
}

impl Preview<'_> {
    /// Renders `width × height` pixels, row 0 at the top.
    pub fn render(&self, camera: &Camera, width: u32, height: u32) -> Vec<Rgb> {
        let mut pixels = vec![[0.0f32; 3]; (width * height) as usize];
        pixels.par_chunks_mut(width as usize).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let index = y as u64 * width as u64 + x as u64;
                let mut rng = Rng::new(0x5eed, index);
                let mut sum = [0.0f32; 3];
                for k in 0..self.spp {
                    let (jx, jy) = if self.spp == 1 { (0.5, 0.5) } else { (rng.next_f32(), rng.next_f32()) };
                    if let Some((ray, tmax)) = camera.ray(x as f64 + jx as f64, y as f64 + jy as f64) {
                        let l = self.radiance(ray, tmax, &mut rng, k);
                        for c in 0..3 {
                            sum[c] += l[c];
                        }
                    }
                }
                *px = sum.map(|v| v / self.spp as f32);
            }
        });
        pixels
    }

    fn direct(&self) -> DirectLight<'_> {
        DirectLight::new(self.emitters, self.accel, self.shadow_samples, None)
    }

    fn radiance(&self, mut ray: Ray, mut tmax: f32, rng: &mut Rng, sample: u32) -> Rgb {
        let mut weight = [1.0f32; 3];
        let mut out = [0.0f32; 3];
        let mut depth = 0;
        while depth <= MAX_DEPTH {
            let Some(hit) = self.accel.intersect(&ray, tmax) else { break };
            tmax = f32::INFINITY;
            let front = hit.front(&ray);
            let n = if front { hit.n } else { -hit.n };
            let surface = &self.scene.surfaces[hit.surface as usize];
            match self.responses[hit.surface as usize] {
                Response::Black => {
                    let emitted = surface.material.map(|m| self.scene.material(m));
                    if let (true, Some(Material::Light { color } | Material::Glow { color, .. } | Material::Spotlight { color, .. })) =
                        (front, emitted)
                    {
                        for c in 0..3 {
                            out[c] += weight[c] * color[c];
                        }
                    }
                    break;
                }
                Response::Transparent => {
                    ray.o = offset_origin(hit.p, n, ray.d);
                    continue;
                }
                Response::Lobes(l) => {
                    if mean(l.diffuse_r) > 0.0 {
                        let e = self.direct().irradiance(hit.p, n, rng, sample);
                        for c in 0..3 {
                            out[c] += weight[c] * l.diffuse_r[c] / std::f32::consts::PI * e[c];
                        }
                    }
                    if mean(l.spec_r) <= 0.0 {
                        break;
                    }
                    weight = [0, 1, 2].map(|c| weight[c] * l.spec_r[c]);
                    let d = reflect(ray.d, n);
                    ray = Ray::new(offset_origin(hit.p, n, d), d);
                }
                Response::Glass { tn, n: eta } => {
                    let (_, t) = glass_rt(-ray.d.dot(n), tn, eta);
                    weight = [0, 1, 2].map(|c| weight[c] * t[c]);
                    ray.o = offset_origin(hit.p, n, ray.d);
                }
                Response::Dielectric { .. } => {
                    // The preview does not refract: it shows what lies behind.
                    ray.o = offset_origin(hit.p, n, ray.d);
                }
            }
            depth += 1;
        }
        out
    }
}
