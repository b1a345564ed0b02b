//! A quick steady-state preview: direct light with shadows, before any
//! photon is traced, so the view and the scene can be checked.
//!
//! Parameters: `shadow_samples` points per source per hit (stratified), and
//! `spp` jittered eye rays per pixel. Mirrors and glass are followed up to
//! `MAX_DEPTH` specular bounces. Pixel values are radiance in W/sr/m².

use crate::geometry::{offset_origin, Intersector, Ray};
use crate::photons::emitter::Emitters;
use crate::base::sampling::Rng;
use crate::render::camera::Camera;
use crate::render::direct::DirectLight;
use crate::scene::{Rgb, Scene};
use crate::shading::{mean, Context, Mode, Shaded, Shading, RayKind};
use rayon::prelude::*;

const MAX_DEPTH: u32 = 6;

pub struct Preview<'a> {
    pub scene: &'a Scene,
    pub accel: &'a dyn Intersector,
    pub emitters: &'a Emitters,
    pub shading: &'a Shading,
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
        DirectLight::new(self.emitters, self.accel, self.shadow_samples, None).through(self.shading)
    }

    fn radiance(&self, mut ray: Ray, mut tmax: f32, rng: &mut Rng, sample: u32) -> Rgb {
        let mut weight = [1.0f32; 3];
        let mut out = [0.0f32; 3];
        let mut depth = 0;
        while depth <= MAX_DEPTH {
            let Some(hit) = self.accel.intersect(&ray, tmax) else { break };
            tmax = f32::INFINITY;
            let n = hit.facing(&ray);
            let bsdf = match self.shading.alternate(&hit, &ray, RayKind::Eye) {
                Shaded::Emitter(e) => {
                    // The preview shows spotlights from any angle in front.
                    if e.front {
                        for c in 0..3 {
                            out[c] += weight[c] * e.radiance[c];
                        }
                    }
                    break;
                }
                Shaded::Transparent => {
                    ray.o = offset_origin(hit.p, n, ray.d);
                    continue;
                }
                Shaded::Illum => break,
                Shaded::Surface(bsdf) => bsdf,
            };
            let rho = bsdf.diffuse_reflectance();
            if mean(rho) > 0.0 {
                let e = self.direct().irradiance(hit.p, n, rng, sample);
                for c in 0..3 {
                    out[c] += weight[c] * rho[c] / std::f32::consts::PI * e[c];
                }
            }
            let Some(sc) = bsdf.sample(&Context::new(Mode::Preview), ray.d, rng) else { break };
            weight = sc.apply(weight);
            ray = Ray::new(offset_origin(hit.p, n, sc.dir), sc.dir);
            depth += 1;
        }
        out
    }
}
