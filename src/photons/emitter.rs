//! Light sources as photon emitters.
//!
//! Every surface whose material is `light`, `glow` or `spotlight` emits from
//! its front side with Lambertian radiance L, so its power per channel is
//! L·A·π (times the cone's share for a spotlight). A spotlight's cone is a
//! hard cut-off around its direction, as in Radiance. Powers are in W: the
//! area is converted to m² with the scene's metres per unit.

use crate::geometry::shapes::SurfaceSampler;
use crate::photons::sampling::cosine_hemisphere;
use crate::scene::{Material, Rgb, Scene, Shape};
use glam::Vec3;

/// One emitting surface.
pub struct Emitter {
    /// Index into `Scene::surfaces`.
    pub surface: u32,
    pub name: String,
    pub modifier: String,
    /// Radiance type of the emitting material (`light`, `glow`, `spotlight`).
    pub kind: &'static str,
    /// Emitted power per channel, W.
    pub power: [f64; 3],
    /// Radiance of the front side, W/sr/m² per channel.
    radiance: Rgb,
    sampler: SurfaceSampler,
    /// Spotlight cone: unit axis and cosine of the half-angle.
    cone: Option<(Vec3, f32)>,
}

impl Emitter {
    /// A point on the emitter, its normal and a direction leaving it, from four uniform numbers.
    /// Returns `None` when a spotlight sample falls outside its cone (the
    /// power already accounts for that share, so the photon is simply lost).
    pub fn sample(&self, u: [f32; 4]) -> Option<(Vec3, Vec3, Vec3)> {
        let (p, n) = self.sampler.sample([u[0], u[1]]);
        let d = cosine_hemisphere(n, [u[2], u[3]]);
        self.emits_towards(d).then_some((p, n, d))
    }

    pub fn radiance(&self) -> Rgb {
        self.radiance
    }

    /// Area in scene units².
    pub fn area(&self) -> f32 {
        self.sampler.area()
    }

    /// A uniformly chosen point on the emitter and its front normal.
    pub fn point(&self, u: [f32; 2]) -> (Vec3, Vec3) {
        self.sampler.sample(u)
    }

    /// False where a spotlight's cone excludes direction `d` (leaving the source).
    pub fn emits_towards(&self, d: Vec3) -> bool {
        self.cone.map_or(true, |(axis, cos_half)| d.dot(axis) >= cos_half)
    }
}

/// Share of a cosine-weighted hemisphere about `n` that lies inside the cone
/// (`axis`, `cos_half`), found by a fixed stratified quadrature so it is
/// deterministic.
fn cone_share(n: Vec3, axis: Vec3, cos_half: f32) -> f64 {
    let m = 256;
    let mut inside = 0u32;
    for i in 0..m {
        for j in 0..m {
            let u = [(i as f32 + 0.5) / m as f32, (j as f32 + 0.5) / m as f32];
            if cosine_hemisphere(n, u).dot(axis) >= cos_half {
                inside += 1;
            }
        }
    }
    inside as f64 / (m * m) as f64
}

/// All emitters of a scene with their powers, and a power-proportional picker.
pub struct Emitters {
    pub list: Vec<Emitter>,
    /// Cumulative share of mean power, for choosing a source.
    cdf: Vec<f64>,
}

impl Emitters {
    /// Finds the emitting surfaces. `meters_per_unit` converts areas to m².
    pub fn from_scene(scene: &Scene, meters_per_unit: f64) -> Emitters {
        let mut list = Vec::new();
        for (i, s) in scene.surfaces.iter().enumerate() {
            let Some(mid) = s.material else { continue };
            let mat = scene.material(mid);
            let (radiance, cone): (Rgb, Option<(f32, Vec3)>) = match mat {
                Material::Light { color } | Material::Glow { color, .. } => (*color, None),
                Material::Spotlight { color, angle, dir } => (*color, Some((*angle, *dir))),
                _ => continue,
            };
            if matches!(s.shape, Shape::Source { .. }) {
                continue; // distant sources are emitted separately
            }
            let Some(sampler) = SurfaceSampler::new(&s.shape) else { continue };
            let area_m2 = sampler.area() as f64 * meters_per_unit * meters_per_unit;
            let (share, cone) = match cone {
                None => (1.0, None),
                Some((angle, dir)) => {
                    let axis = dir.normalize_or_zero();
                    let cos_half = (angle.to_radians() * 0.5).cos();
                    // The cone is fixed in space: use the mean normal of the surface.
                    let n = sampler.sample([0.5, 0.5]).1;
                    (cone_share(n, axis, cos_half), Some((axis, cos_half)))
                }
            };
            let power = radiance.map(|l| l as f64 * area_m2 * std::f64::consts::PI * share);
            if power.iter().all(|&p| p <= 0.0) {
                continue;
            }
            list.push(Emitter {
                surface: i as u32,
                name: s.name.clone(),
                modifier: s.modifier.clone(),
                kind: mat.type_name(),
                power,
                radiance,
                sampler,
                cone,
            });
        }
        let total: f64 = list.iter().map(|e| mean3(e.power)).sum();
        let mut acc = 0.0;
        let cdf = list
            .iter()
            .map(|e| {
                acc += mean3(e.power) / total;
                acc
            })
            .collect();
        Emitters { list, cdf }
    }

    pub fn total_power(&self) -> [f64; 3] {
        self.list.iter().fold([0.0; 3], |a, e| [a[0] + e.power[0], a[1] + e.power[1], a[2] + e.power[2]])
    }

    /// Picks a source for uniform `u`: returns its index and the probability.
    pub fn pick(&self, u: f32) -> (usize, f64) {
        let u = u as f64;
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        (i, self.cdf[i] - lo)
    }
}

pub fn mean3(c: [f64; 3]) -> f64 {
    (c[0] + c[1] + c[2]) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spotlight_share_matches_solid_angle_formula() {
        // Cone about the normal: the cosine-weighted share is sin²(half-angle).
        let share = cone_share(Vec3::Z, Vec3::Z, (30f32).to_radians().cos());
        assert!((share - 0.25).abs() < 0.003, "{share}");
    }
}
