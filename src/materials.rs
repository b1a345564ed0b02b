//! How surfaces scatter light, in Radiance's definitions, shared by photon
//! tracing and eye rays.
//!
//! Each material is split into up to four lobes: diffuse reflection,
//! diffuse transmission, specular reflection and specular transmission
//! (Radiance's `plastic`, `metal` and `trans` arguments map onto them
//! directly). `glass` and `dielectric` are pure Fresnel interfaces. Emitters
//! (`light`, `glow`, `spotlight`) absorb what reaches them.
//!
//! | material | diffuse refl. | diffuse trans. | specular refl. | specular trans. |
//! |---|---|---|---|---|
//! | plastic  | (1−s)·C | – | s (white), Ward α = rough | – |
//! | metal    | (1−s)·C | – | s·C, Ward α = rough | – |
//! | trans    | (1−s)(1−t)·C | (1−s)·t·(1−ts)·C | s | (1−s)·t·ts·C (unrefracted) |
//! | mirror   | – | – | C | – |
//! | glass    | – | – | Fresnel (thin sheet, multiple reflections) | the rest |
//! | dielectric | – | – | Fresnel | refracted into index n |

use crate::base::sampling::{basis, cosine_hemisphere};
use crate::scene::{Material, Rgb};
use glam::Vec3;

/// The per-lobe reflectances of an opaque or translucent surface.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lobes {
    pub diffuse_r: Rgb,
    pub diffuse_t: Rgb,
    pub spec_r: Rgb,
    pub spec_t: Rgb,
    /// Ward roughness α of the specular lobes (0 = perfect mirror).
    pub rough: f32,
}

pub fn mean(c: Rgb) -> f32 {
    (c[0] + c[1] + c[2]) / 3.0
}

fn scale(c: Rgb, k: f32) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

/// How a material looks to light, after resolving `illum` to its alternate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Response {
    /// Light passes through untouched (antimatter, void `illum`).
    Transparent,
    /// Emitters: absorb everything that reaches them.
    Black,
    Lobes(Lobes),
    /// Radiance `glass`: thin sheet, per-channel transmissivity at normal incidence.
    Glass { tn: Rgb, n: f32 },
    /// Radiance `dielectric`: interface to a medium of index `n`, with
    /// per-unit-length transmission `color` inside it.
    Dielectric { color: Rgb, n: f32 },
}

impl Response {
    pub fn of(material: &Material, lookup: &dyn Fn(u32) -> Option<Material>) -> Response {
        match material {
            Material::Plastic { color, spec, rough } => Response::Lobes(Lobes {
                diffuse_r: scale(*color, 1.0 - spec),
                spec_r: [*spec; 3],
                rough: *rough,
                ..Default::default()
            }),
            Material::Metal { color, spec, rough } => Response::Lobes(Lobes {
                diffuse_r: scale(*color, 1.0 - spec),
                spec_r: scale(*color, *spec),
                rough: *rough,
                ..Default::default()
            }),
            Material::Trans { color, spec, rough, trans, tspec } => Response::Lobes(Lobes {
                diffuse_r: scale(*color, (1.0 - spec) * (1.0 - trans)),
                diffuse_t: scale(*color, (1.0 - spec) * trans * (1.0 - tspec)),
                spec_r: [*spec; 3],
                spec_t: scale(*color, (1.0 - spec) * trans * tspec),
                rough: *rough,
            }),
            Material::Mirror { color } => {
                Response::Lobes(Lobes { spec_r: *color, ..Default::default() })
            }
            Material::Glass { color, n } => Response::Glass { tn: *color, n: *n },
            Material::Dielectric { color, n, .. } => Response::Dielectric { color: *color, n: *n },
            Material::Light { .. } | Material::Glow { .. } | Material::Spotlight { .. } => Response::Black,
            Material::Illum { alternate, .. } => match alternate.and_then(lookup) {
                Some(m) => Response::of(&m, &|_| None),
                None => Response::Transparent,
            },
            Material::Antimatter { .. } => Response::Transparent,
        }
    }

    /// Diffuse reflectance ρ, for radiance = ρ/π · irradiance.
    pub fn diffuse_reflectance(&self) -> Rgb {
        match self {
            Response::Lobes(l) => l.diffuse_r,
            _ => [0.0; 3],
        }
    }

    pub fn diffuse_transmittance(&self) -> Rgb {
        match self {
            Response::Lobes(l) => l.diffuse_t,
            _ => [0.0; 3],
        }
    }

    /// True where photons are stored: any diffuse lobe.
    pub fn is_diffuse(&self) -> bool {
        match self {
            Response::Lobes(l) => mean(l.diffuse_r) > 0.0 || mean(l.diffuse_t) > 0.0,
            _ => false,
        }
    }
}

/// One sampled scattering event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scatter {
    pub dir: Vec3,
    /// Flux multiplier per channel (already divided by the choice probability).
    pub weight: Rgb,
    pub diffuse: bool,
    /// The ray crosses to the other side of the surface.
    pub transmitted: bool,
}

/// Reflect `d` about unit normal `n`.
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

/// Refract unit `d` through a surface with unit normal `n` facing the
/// incident side, with relative index `eta` = n_incident / n_transmitted.
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| (d * eta + n * (eta * cos_i - k.sqrt())).normalize())
}

/// Unpolarised Fresnel reflectance between indices n1 (incident) and n2.
pub fn fresnel(cos_i: f32, n1: f32, n2: f32) -> f32 {
    let eta = n1 / n2;
    let sin_t2 = eta * eta * (1.0 - cos_i * cos_i);
    if sin_t2 >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t2).sqrt();
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    0.5 * (rs * rs + rp * rp)
}

/// What happens at a Radiance `dielectric` interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricEvent {
    pub dir: Vec3,
    /// Absorption inside the medium over the segment that just ended.
    pub attenuation: Rgb,
    /// Index of the medium the ray now travels in, when it refracted.
    pub refracted_into: Option<f32>,
}

/// A ray along `d` meets a dielectric of index `eta` whose normal, turned
/// to the incident side, is `n`; `front` says it comes from outside, and
/// `inside_len` is the length it travelled inside (attenuated by `color`
/// per unit length). Fresnel reflectance picks reflection or refraction with
/// the uniform number `u`; total internal reflection always reflects.
pub fn dielectric_event(d: Vec3, n: Vec3, front: bool, color: Rgb, eta: f32, inside_len: f32, u: f32) -> DielectricEvent {
    let attenuation = if front { [1.0; 3] } else { color.map(|c| c.max(0.0).powf(inside_len)) };
    let (n1, n2) = if front { (1.0, eta) } else { (eta, 1.0) };
    let d0 = d.normalize();
    let f = fresnel(-d0.dot(n), n1, n2);
    match refract(d0, n, n1 / n2) {
        Some(t) if u >= f => DielectricEvent { dir: t, attenuation, refracted_into: Some(n2) },
        _ => DielectricEvent { dir: reflect(d0, n), attenuation, refracted_into: None },
    }
}

/// Radiance's thin-glass reflectance and transmittance (m_glass.c): Fresnel
/// at both faces with the inter-reflections summed, per channel.
pub fn glass_rt(cos_i: f32, tn: Rgb, n: f32) -> (Rgb, Rgb) {
    let cos_i = cos_i.clamp(1e-6, 1.0);
    let cos_t = (1.0 - (1.0 - cos_i * cos_i) / (n * n)).sqrt();
    let r_te = ((cos_i - n * cos_t) / (cos_i + n * cos_t)).powi(2);
    let r_tm = ((1.0 / cos_i - n / cos_t) / (1.0 / cos_i + n / cos_t)).powi(2);
    let mut r = [0.0; 3];
    let mut t = [0.0; 3];
    for c in 0..3 {
        let tau = tn[c].max(0.0).powf(1.0 / cos_t);
        let part = |r1: f32| {
            let d = 1.0 - (r1 * tau).powi(2);
            (r1 * (1.0 + (1.0 - 2.0 * r1) * tau * tau) / d, tau * (1.0 - r1).powi(2) / d)
        };
        let (re, te) = part(r_te);
        let (rm, tm) = part(r_tm);
        r[c] = 0.5 * (re + rm);
        t[c] = 0.5 * (te + tm);
    }
    (r, t)
}

/// A direction from the isotropic Ward lobe about the mirror direction.
fn ward_sample(d: Vec3, n: Vec3, alpha: f32, u: [f32; 2]) -> Vec3 {
    if alpha <= 0.0 {
        return reflect(d, n);
    }
    let tan2 = -alpha * alpha * (1.0 - u[0]).max(1e-12).ln();
    let cos_h = 1.0 / (1.0 + tan2).sqrt();
    let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
    let phi = 2.0 * std::f32::consts::PI * u[1];
    let (t, b) = basis(n);
    let h = (t * (sin_h * phi.cos()) + b * (sin_h * phi.sin()) + n * cos_h).normalize();
    reflect(d, h)
}

/// Samples how a particle travelling along unit `d` scatters off a surface
/// whose normal, turned towards the incident side, is `n`. `u` are three
/// uniform numbers; the first picks the lobe (Russian roulette by albedo, so
/// absorption returns `None` and the weights stay near 1).
pub fn sample_lobes(l: &Lobes, d: Vec3, n: Vec3, u: [f32; 3]) -> Option<Scatter> {
    let lobes = [l.diffuse_r, l.diffuse_t, l.spec_r, l.spec_t];
    let p = lobes.map(mean);
    let mut pick = u[0];
    for (i, (&c, &pi)) in lobes.iter().zip(&p).enumerate() {
        if pi <= 0.0 {
            continue;
        }
        if pick >= pi {
            pick -= pi;
            continue;
        }
        let weight = scale(c, 1.0 / pi);
        let v = [u[1], u[2]];
        let (dir, diffuse, transmitted) = match i {
            0 => (cosine_hemisphere(n, v), true, false),
            1 => (cosine_hemisphere(-n, v), true, true),
            2 => (ward_sample(d, n, l.rough, v), false, false),
            _ => (d, false, true),
        };
        // A rough lobe can send the ray below the surface: absorb it, as Radiance does.
        if (dir.dot(n) > 0.0) == transmitted {
            return None;
        }
        return Some(Scatter { dir, weight, diffuse, transmitted });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::sampling::Rng;

    #[test]
    fn fresnel_normal_incidence_matches_formula() {
        // ((n-1)/(n+1))² = 0.0426 for n = 1.52.
        assert!((fresnel(1.0, 1.0, 1.52) - 0.04258).abs() < 1e-4);
        assert_eq!(fresnel(0.1, 1.52, 1.0), 1.0); // beyond the critical angle
    }

    #[test]
    fn glass_energy_balance_and_clear_glass_transmittance() {
        // Lossless glass conserves energy: R + T = 1.
        let (r, t) = glass_rt(0.7, [1.0; 3], 1.52);
        assert!((r[0] + t[0] - 1.0).abs() < 1e-4);
        // Radiance's 0.96 transmissivity is ≈ 0.88 transmittance at normal incidence.
        let (_, t) = glass_rt(1.0, [0.96; 3], 1.52);
        assert!((t[0] - 0.884).abs() < 0.005, "{}", t[0]);
    }

    #[test]
    fn refraction_obeys_snell() {
        let d = Vec3::new(0.6, 0.0, -0.8);
        let t = refract(d, Vec3::Z, 1.0 / 1.5).unwrap();
        assert!((t.x - 0.6 / 1.5).abs() < 1e-5);
        assert!(refract(Vec3::new(0.9, 0.0, -0.43589).normalize(), Vec3::Z, 1.5).is_none());
    }

    #[test]
    fn roulette_preserves_mean_flux() {
        // Expected weight of the surviving particles equals the albedo.
        let l = Lobes { diffuse_r: [0.63, 0.065, 0.05], spec_r: [0.1; 3], rough: 0.05, ..Default::default() };
        let mut rng = Rng::new(3, 9);
        let n = 400_000;
        let mut sum = [0.0f64; 3];
        for _ in 0..n {
            let u = [rng.next_f32(), rng.next_f32(), rng.next_f32()];
            if let Some(s) = sample_lobes(&l, -Vec3::Z, Vec3::Z, u) {
                for c in 0..3 {
                    sum[c] += s.weight[c] as f64;
                }
            }
        }
        // Normal incidence with a narrow lobe: almost nothing lost below the surface.
        for c in 0..3 {
            let want = (l.diffuse_r[c] + l.spec_r[c]) as f64;
            assert!((sum[c] / n as f64 - want).abs() < 0.01 * want + 0.002, "{c}: {}", sum[c] / n as f64);
        }
    }
}
