//! Native evaluation of the two sky brightness functions Radiance's sky
//! generators reference, so no `.cal` interpreter is needed for them.
//!
//! * `skybright.cal` (`skybr`, from gensky), real arguments
//!   `type zenith ground [factor sx sy sz]`: type 1 CIE clear, 2 CIE
//!   overcast, 3 uniform, 4 CIE intermediate; 3 reals suffice for types 2-3.
//! * `perezlum.cal` (`skybright`, from gendaylit), 10 reals:
//!   `diffuse_norm ground a b c d e sx sy sz` (Perez all-weather model).
//!
//! Both blend sky and ground with weights `(Dz+1.01)^±10`, which smooths the
//! horizon; the value is the multiplier a `glow`/`light` modifier's colour is
//! scaled by in direction `D` (unit, from the scene towards the sky, z up).
//! Radiance's `Acos` clamps its argument to [-1, 1] and `Exp(x)` is 0 below
//! x = -100 (`rayinit.cal`); both are reproduced.

use glam::DVec3;

/// A sky brightness function with its arguments decoded.
#[derive(Clone, Debug, PartialEq)]
pub enum SkyFunc {
    /// `skybright.cal`: `sky_type` 1 = CIE clear, 2 = CIE overcast,
    /// 3 = uniform, 4 = CIE intermediate. `factor` and `sun` are unused (1
    /// and zero) for types 2 and 3 when given only 3 arguments.
    Skybright {
        sky_type: i32,
        zenith: f64,
        ground: f64,
        factor: f64,
        sun: DVec3,
    },
    /// `perezlum.cal`: Perez coefficients a..e, scaled by `diffuse_norm`.
    Perezlum {
        diffuse_norm: f64,
        ground: f64,
        coef: [f64; 5],
        sun: DVec3,
    },
}

impl SkyFunc {
    /// Decodes a `brightfunc` primitive's string and real arguments, e.g.
    /// `["skybr", "skybright.cal"]` and `[2, 32.85, 5.11]`.
    pub fn from_brightfunc(strings: &[String], reals: &[f64]) -> Result<SkyFunc, String> {
        let [func, file, rest @ ..] = strings else {
            return Err(format!(
                "brightfunc needs a function name and a .cal file, got {} string argument(s)",
                strings.len()
            ));
        };
        if !rest.is_empty() {
            return Err(format!(
                "brightfunc {func} {file}: transform arguments ({}) are not supported on sky functions",
                rest.join(" ")
            ));
        }
        let base = file.rsplit(['/', '\\']).next().unwrap_or(file);
        let want = |n: usize| -> Result<(), String> {
            if reals.len() == n {
                Ok(())
            } else {
                Err(format!(
                    "{base}: {func} expects {n} real arguments, got {}",
                    reals.len()
                ))
            }
        };
        match (base, func.as_str()) {
            ("skybright.cal", "skybr" | "skybright") => {
                let t = reals.first().copied().unwrap_or(0.0);
                // select() rounds its index to the nearest integer.
                let sky_type = (t + 0.5).floor() as i32;
                if !(1..=4).contains(&sky_type) {
                    return Err(format!("skybright.cal: sky type {t} is not 1, 2, 3 or 4"));
                }
                if reals.len() == 3 && (sky_type == 2 || sky_type == 3) {
                    return Ok(SkyFunc::Skybright {
                        sky_type,
                        zenith: reals[1],
                        ground: reals[2],
                        factor: 1.0,
                        sun: DVec3::ZERO,
                    });
                }
                want(7)?;
                Ok(SkyFunc::Skybright {
                    sky_type,
                    zenith: reals[1],
                    ground: reals[2],
                    factor: reals[3],
                    sun: DVec3::new(reals[4], reals[5], reals[6]),
                })
            }
            ("perezlum.cal", "skybright") => {
                want(10)?;
                Ok(SkyFunc::Perezlum {
                    diffuse_norm: reals[0],
                    ground: reals[1],
                    coef: [reals[2], reals[3], reals[4], reals[5], reals[6]],
                    sun: DVec3::new(reals[7], reals[8], reals[9]),
                })
            }
            _ => Err(format!(
                "brightfunc {func} {file}: only skybr/skybright from skybright.cal and skybright from perezlum.cal are supported (no general .cal interpreter yet)"
            )),
        }
    }

    /// Brightness multiplier in direction `dir` (unit, from the scene towards
    /// the sky), exactly as the `.cal` file computes it, ground branch and
    /// horizon blend included.
    pub fn eval(&self, dir: DVec3) -> f64 {
        let dz = dir.z;
        let (sky, ground) = match *self {
            SkyFunc::Skybright {
                sky_type,
                zenith,
                ground,
                factor,
                sun,
            } => {
                let sky = match sky_type {
                    1 => {
                        let cosg = dir.dot(sun);
                        let gamma = acos_clamped(cosg);
                        let horizon = if dz - 0.01 > 0.0 {
                            1.0 - (-0.32 / dz).exp()
                        } else {
                            1.0
                        };
                        zenith * (0.91 + 10.0 * (-3.0 * gamma).exp() + 0.45 * cosg * cosg) * horizon
                            / factor
                    }
                    2 => zenith * (1.0 + 2.0 * dz) / 3.0,
                    3 => zenith,
                    _ => {
                        let gamma = acos_clamped(dir.dot(sun));
                        let zt = acos_clamped(sun.z);
                        let eta = acos_clamped(dz);
                        zenith
                            * (((1.35 * (5.631 - 3.59 * eta).sin() + 3.12)
                                * (4.396 - 2.6 * zt).sin())
                                + 6.37
                                - eta)
                            / 2.326
                            * (gamma * -0.563 * ((2.629 - eta) * (1.562 - zt) + 0.812)).exp()
                            / factor
                    }
                };
                (sky, ground)
            }
            SkyFunc::Perezlum {
                diffuse_norm,
                ground,
                coef: [a, b, c, d, e],
                sun,
            } => {
                let cosg = dir.dot(sun);
                let gamma = acos_clamped(cosg);
                let dz_eff = if dz - 0.01 > 0.0 { dz } else { 0.01 };
                let sky = diffuse_norm
                    * (1.0 + a * cal_exp(b / dz_eff))
                    * (1.0 + c * cal_exp(d * gamma) + e * cosg * cosg);
                (sky, ground)
            }
        };
        let wsky = (dz + 1.01).powf(10.0);
        let wgnd = (dz + 1.01).powf(-10.0);
        (wsky * sky + wgnd * ground) / (wsky + wgnd)
    }
}

/// `rayinit.cal`'s `Acos`: arccosine of the argument clamped to [-1, 1].
fn acos_clamped(x: f64) -> f64 {
    let b = if -1.0 - x > 0.0 {
        -1.0
    } else if x - 1.0 > 0.0 {
        1.0
    } else {
        x
    };
    b.acos()
}

/// `rayinit.cal`'s `Exp`: 0 below -100 rather than a denormal.
fn cal_exp(x: f64) -> f64 {
    if -x - 100.0 > 0.0 {
        0.0
    } else {
        x.exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn parses_gensky_and_gendaylit_forms() {
        let f =
            SkyFunc::from_brightfunc(&s(&["skybr", "skybright.cal"]), &[2.0, 32.85, 5.11]).unwrap();
        assert_eq!(
            f,
            SkyFunc::Skybright {
                sky_type: 2,
                zenith: 32.85,
                ground: 5.11,
                factor: 1.0,
                sun: DVec3::ZERO
            }
        );
        let p = SkyFunc::from_brightfunc(
            &s(&["skybright", "/usr/local/lib/ray/perezlum.cal"]),
            &[
                33.86, 34.88, -0.99, -0.22, 24.4, -5.9, 1.5, 0.04, -0.25, 0.97,
            ],
        )
        .unwrap();
        assert!(matches!(p, SkyFunc::Perezlum { coef: [_, b, ..], .. } if b == -0.22));
    }

    #[test]
    fn rejects_what_it_cannot_evaluate() {
        let e = SkyFunc::from_brightfunc(&s(&["foo", "bar.cal"]), &[]).unwrap_err();
        assert!(e.contains("no general .cal interpreter"), "{e}");
        assert!(
            SkyFunc::from_brightfunc(&s(&["skybr", "skybright.cal"]), &[1.0, 2.0, 3.0]).is_err()
        );
        assert!(
            SkyFunc::from_brightfunc(&s(&["skybr", "skybright.cal"]), &[7.0, 2.0, 3.0]).is_err()
        );
        assert!(SkyFunc::from_brightfunc(
            &s(&["skybr", "skybright.cal", "-rz", "90"]),
            &[2.0, 2.0, 3.0]
        )
        .unwrap_err()
        .contains("transform"));
        assert!(SkyFunc::from_brightfunc(&s(&["skybright", "perezlum.cal"]), &[1.0; 7]).is_err());
    }

    #[test]
    fn overcast_values_by_hand() {
        let f = SkyFunc::Skybright {
            sky_type: 2,
            zenith: 30.0,
            ground: 6.0,
            factor: 1.0,
            sun: DVec3::ZERO,
        };
        // Zenith: weights 2.01^10 vs 2.01^-10 make the ground share ~1e-6.
        let w = 2.01f64.powi(20);
        let expect = (w * 30.0 + 6.0) / (w + 1.0);
        assert!((f.eval(DVec3::Z) - expect).abs() < 1e-12);
        // Horizon: sky L_z/3 = 10 and ground 6 weighted 1.01^10 : 1.01^-10.
        let (a, b) = (1.01f64.powi(10), 1.01f64.powi(-10));
        assert!((f.eval(DVec3::X) - (a * 10.0 + b * 6.0) / (a + b)).abs() < 1e-12);
        // Straight down is the ground value up to the 0.01^20 weight.
        assert!((f.eval(-DVec3::Z) - 6.0).abs() < 1e-9);
    }

    #[test]
    fn clear_sky_peaks_at_the_sun() {
        let sun = DVec3::new(0.0, -0.5, 0.75f64.sqrt());
        let f = SkyFunc::Skybright {
            sky_type: 1,
            zenith: 10.0,
            ground: 3.0,
            factor: 1.0,
            sun,
        };
        // At the sun: gamma = 0, so 0.91 + 10 + 0.45, times the horizon term.
        // Then the horizon blend with the ground (3) by (Dz+1.01)^±10.
        let sky = 10.0 * (0.91 + 10.0 + 0.45) * (1.0 - (-0.32 / sun.z).exp());
        let (a, b) = ((sun.z + 1.01).powi(10), (sun.z + 1.01).powi(-10));
        let at_sun = (a * sky + b * 3.0) / (a + b);
        assert!((f.eval(sun) - at_sun).abs() / at_sun < 1e-6); // acos(1 - ulp) ~ 1e-8
        assert!(f.eval(sun) > f.eval(DVec3::new(0.0, 0.5, 0.75f64.sqrt())));
    }

    #[test]
    fn perez_with_flat_coefficients_is_uniform() {
        // a = c = e = 0: luminance is diffuse_norm everywhere above the horizon.
        let f = SkyFunc::Perezlum {
            diffuse_norm: 5.0,
            ground: 1.0,
            coef: [0.0, -1.0, 0.0, -3.0, 0.0],
            sun: DVec3::Z,
        };
        let d = DVec3::new(0.6, 0.0, 0.8);
        let (a, b) = (1.81f64.powi(10), 1.81f64.powi(-10));
        assert!((f.eval(d) - (a * 5.0 + b) / (a + b)).abs() < 1e-12);
        // Exp underflow guard: b/Dz far below -100 gives exactly 1 + 0.
        let g = SkyFunc::Perezlum {
            diffuse_norm: 1.0,
            ground: 1.0,
            coef: [1.0, -2.0, 0.0, 0.0, 0.0],
            sun: DVec3::Z,
        };
        assert_eq!(g.eval(DVec3::new(1.0, 0.0, 0.0)), 1.0);
    }
}
