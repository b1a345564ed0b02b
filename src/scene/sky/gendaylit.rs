//! Port of Radiance's `gendaylit` (version 2.6 logic, as shipped with
//! Radiance 6): the Perez all-weather sky from measured or modelled
//! irradiances.
//!
//! Arguments (after the program name):
//! * `month day hour [-y year]` (hour as a decimal, `+hour` for solar time)
//!   or `-ang altitude azimuth`, then one of
//!   `-P epsilon delta` (Perez clearness and brightness),
//!   `-W direct_normal diffuse_horizontal` (W/m²),
//!   `-G direct_horizontal diffuse_horizontal` (W/m²),
//!   `-L direct_normal diffuse_horizontal` (lux),
//!   `-E global_horizontal` (W/m², Erbs split; rough).
//! * `-O 0|1|2` output units: visible W/sr/m² (default), solar W/sr/m²,
//!   cd/m²; `+s`/`-s` with/without sun; `-g rfl` ground reflectance (0.2);
//!   `-d dewpoint` (°C, sets precipitable water); `-i minutes` time step
//!   (averages the sun position at sunrise/sunset steps); `-a -o -m` site in
//!   degrees (west-positive); `-w` (warnings are not reproduced anyway).
//!   `-b`, `-t`, `-R`, `-c`, `-l` are accepted as gendaylit accepts them;
//!   `-C` (coloured output) is not supported.
//!
//! Where gendaylit prints its "error sky" (sun down, zero or impossible
//! irradiance, out-of-model parameters) the same zero sky is returned.

use super::gensky::normsc;
use super::solar::{jdate, sdec, sun_direction, Site};
use super::{fmt_e, fmt_f, header, parse_num, ArgCursor};
use glam::DVec3;
use std::f64::consts::PI;

/// Lumens per watt of Radiance's uniform white.
const WHTEFFICACY: f64 = 179.0;
const SOLAR_CONSTANT_E: f64 = 1367.0; // W/m²
const SOLAR_CONSTANT_L: f64 = 127500.0; // lux
const HALF_SUN_ANGLE: f64 = 0.2665; // degrees
const SKYCLEARINF: f64 = 1.0;
const SKYCLEARSUP: f64 = 12.01;
const SKYBRIGINF: f64 = 0.01;
const SKYBRIGSUP: f64 = 0.6;
const DEFAULT_DEWPOINT: f64 = 10.97353115; // gives 2 cm precipitable water

/// Perez sky-luminance coefficients: 8 clearness bins x 5 parameters
/// (a..e) x 4 terms, single precision as gendaylit stores them.
#[rustfmt::skip]
const COEFF_PEREZ: [f32; 160] = [
    1.3525,-0.2576,-0.2690,-1.4366,-0.7670,0.0007,1.2734,-0.1233,2.8000,0.6004,1.2375,1.000,1.8734,0.6297,
    0.9738,0.2809,0.0356,-0.1246,-0.5718,0.9938,-1.2219,-0.7730,1.4148,1.1016,-0.2054,0.0367,-3.9128,0.9156,
    6.9750,0.1774,6.4477,-0.1239,-1.5798,-0.5081,-1.7812,0.1080,0.2624,0.0672,-0.2190,-0.4285,-1.1000,-0.2515,
    0.8952,0.0156,0.2782,-0.1812,-4.5000,1.1766,24.7219,-13.0812,-37.7000,34.8438,-5.0000,1.5218,3.9229,
    -2.6204,-0.0156,0.1597,0.4199,-0.5562,-0.5484,-0.6654,-0.2672,0.7117,0.7234,-0.6219,-5.6812,2.6297,
    33.3389,-18.3000,-62.2500,52.0781,-3.5000,0.0016,1.1477,0.1062,0.4659,-0.3296,-0.0876,-0.0329,-0.6000,
    -0.3566,-2.5000,2.3250,0.2937,0.0496,-5.6812,1.8415,21.0000,-4.7656,-21.5906,7.2492,-3.5000,-0.1554,
    1.4062,0.3988,0.0032,0.0766,-0.0656,-0.1294,-1.0156,-0.3670,1.0078,1.4051,0.2875,-0.5328,-3.8500,3.3750,
    14.0000,-0.9999,-7.1406,7.5469,-3.4000,-0.1078,-1.0750,1.5702,-0.0672,0.4016,0.3017,-0.4844,-1.0000,
    0.0211,0.5025,-0.5119,-0.3000,0.1922,0.7023,-1.6317,19.0000,-5.0000,1.2438,-1.9094,-4.0000,0.0250,0.3844,
    0.2656,1.0468,-0.3788,-2.4517,1.4656,-1.0500,0.0289,0.4260,0.3590,-0.3250,0.1156,0.7781,0.0025,31.0625,
    -14.5000,-46.1148,55.3750,-7.2312,0.4050,13.3500,0.6234,1.5000,-0.6426,1.8564,0.5636,
];

/// The 145 sky patches (zenith angle in degrees, patch count per ring) that
/// gendaylit integrates the Perez model over to normalise it.
const RINGS: [(f32, u32); 8] = [
    (84.0, 30),
    (72.0, 30),
    (60.0, 24),
    (48.0, 24),
    (36.0, 18),
    (24.0, 12),
    (12.0, 6),
    (0.0, 1),
];

/// Lower bounds of Perez's 8 clearness (epsilon) bins.
const CLEARNESS_BINS: [f64; 8] = [1.0, 1.065, 1.230, 1.500, 1.950, 2.800, 4.500, 6.200];

/// Why gendaylit stopped early.
enum Stop {
    /// gendaylit prints its zero "error sky" and exits successfully.
    ErrorSky,
    /// gendaylit fails with this message.
    Fail(String),
}

#[derive(Clone, Copy, PartialEq)]
enum Input {
    Perez,
    DirectNormal,
    Illuminance,
    DirectHorizontal,
    Global,
}

/// gendaylit's state; fields mirror its globals because its checks clamp
/// and overwrite them as they go.
struct Daylit {
    site: Site,
    date: Option<(i32, i32, f64, bool)>,
    year: i32,
    altitude: f64,
    azimuth: f64,
    st: f64,
    daynumber: f64,
    sunzenith: f64,
    epsilon: f64,
    delta: f64,
    diffuse_irr: f64,
    direct_irr: f64,
    global_irr: f64,
    diffuse_ill: f64,
    direct_ill: f64,
    water: f64,
    input: Input,
    output: i32,
    dosun: bool,
    cloudy: bool,
    gprefl: f64,
    timeinterval: f64,
    out: String,
}

/// Radiance `gendaylit ARGS` (ARGS without the program name): the Perez
/// sky as Radiance text, or a usage error.
pub fn gendaylit(args: &[String]) -> Result<String, String> {
    if args.len() == 1 && args[0] == "-defaults" {
        let s = Site::default();
        return Ok(format!(
            "-g {}\t\t\t# Ground plane reflectance\n-t {}\t\t\t# Atmospheric betaturbidity\n-a {}\t\t\t# Site latitude (degrees)\n-o {}\t\t\t# Site longitude (degrees)\n-m {}\t\t\t# Standard meridian (degrees)\n",
            fmt_f(0.2, 6),
            fmt_f(0.1, 6),
            fmt_f(s.latitude.to_degrees(), 6),
            fmt_f(s.longitude.to_degrees(), 6),
            fmt_f(s.meridian.to_degrees(), 6)
        ));
    }
    let mut d = Daylit::parse(args)?;
    d.out = header("gendaylit", args);
    match d.compute() {
        Ok(sky) => {
            d.print_sky(&sky);
            Ok(d.out)
        }
        Err(Stop::ErrorSky) => {
            d.print_error_sky();
            Ok(d.out)
        }
        Err(Stop::Fail(msg)) => Err(format!("gendaylit: {msg}")),
    }
}

fn usage(msg: &str) -> String {
    format!(
        "gendaylit: {msg}\nUsage: gendaylit month day hour [-y year] [-P eps delta | -W dirnorm diffhor | -G dirhor diffhor | -L dirnorm_lux diffhor_lux | -E globhor] [options]\n   or: gendaylit -ang altitude azimuth [...]"
    )
}

impl Daylit {
    fn parse(args: &[String]) -> Result<Daylit, String> {
        if args.len() < 3 {
            return Err(usage("arg count"));
        }
        let mut d = Daylit {
            site: Site::default(),
            date: None,
            year: 0,
            altitude: 0.0,
            azimuth: 0.0,
            st: 0.0,
            daynumber: 0.0,
            sunzenith: 0.0,
            epsilon: 0.0,
            delta: 0.0,
            diffuse_irr: 0.0,
            direct_irr: 0.0,
            global_irr: 0.0,
            diffuse_ill: 0.0,
            direct_ill: 0.0,
            water: 0.0,
            input: Input::Perez,
            output: 0,
            dosun: true,
            cloudy: false,
            gprefl: 0.2,
            timeinterval: 0.0,
            out: String::new(),
        };
        if args[0] == "-ang" {
            d.altitude = parse_num("gendaylit", "-ang altitude", &args[1])?.to_radians();
            d.azimuth = parse_num("gendaylit", "-ang azimuth", &args[2])?.to_radians();
        } else {
            let month = args[0]
                .trim()
                .parse::<i32>()
                .ok()
                .filter(|m| (1..=12).contains(m));
            let month = month.ok_or_else(|| usage(&format!("bad month '{}'", args[0])))?;
            let day = args[1]
                .trim()
                .parse::<i32>()
                .ok()
                .filter(|d| (1..=31).contains(d));
            let day = day.ok_or_else(|| usage(&format!("bad day '{}'", args[1])))?;
            let hour = args[2]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|h| (0.0..24.0).contains(h));
            let hour = hour.ok_or_else(|| usage(&format!("bad hour '{}'", args[2])))?;
            d.date = Some((month, day, hour, args[2].starts_with('+')));
        }
        let mut dewpoint = DEFAULT_DEWPOINT;
        let mut cur = ArgCursor::new("gendaylit", args, 3);
        while let Some(opt) = cur.next_opt() {
            let mut chars = opt.chars();
            let (sign, letter) = (chars.next(), chars.next());
            if !matches!(sign, Some('-' | '+')) {
                return Err(usage(&format!("bad option '{opt}'")));
            }
            match letter {
                Some('d') => {
                    dewpoint = cur.value(opt)?;
                    if !(-40.0..=40.0).contains(&dewpoint) {
                        dewpoint = DEFAULT_DEWPOINT;
                    }
                }
                Some('s') => (d.cloudy, d.dosun) = (false, sign == Some('+')),
                Some('y') => d.year = cur.value(opt)? as i32,
                Some('c') => (d.cloudy, d.dosun) = (true, false),
                Some('C') if opt.starts_with("-CIE") => {} // only changes colour loci
                Some('C') => {
                    return Err(usage("-C (coloured sky, perezlum_c.cal) is not supported"));
                }
                Some('l') => {
                    for _ in 0..7 {
                        cur.value(opt)?; // colour locus: only used with -C
                    }
                }
                // Accepted but without effect on gendaylit's output.
                Some('R' | 't' | 'b') => {
                    cur.value(opt)?;
                }
                Some('w') => {}
                Some('g') => d.gprefl = cur.value(opt)?,
                Some('a') => d.site.latitude = cur.value(opt)?.to_radians(),
                Some('o') => d.site.longitude = cur.value(opt)?.to_radians(),
                Some('m') => d.site.meridian = cur.value(opt)?.to_radians(),
                Some('O') => d.output = cur.value(opt)? as i32,
                Some('P') => {
                    d.input = Input::Perez;
                    d.epsilon = cur.value(opt)?;
                    d.delta = cur.value(opt)?;
                }
                Some('W') | Some('G') => {
                    d.input = if letter == Some('W') {
                        Input::DirectNormal
                    } else {
                        Input::DirectHorizontal
                    };
                    d.direct_irr = cur.value(opt)?;
                    d.diffuse_irr = cur.value(opt)?;
                }
                Some('L') => {
                    d.input = Input::Illuminance;
                    d.direct_ill = cur.value(opt)?;
                    d.diffuse_ill = cur.value(opt)?;
                }
                Some('E') => {
                    d.input = Input::Global;
                    d.global_irr = cur.value(opt)?;
                }
                Some('i') => d.timeinterval = cur.value(opt)?,
                _ => return Err(usage(&format!("unknown option: {opt}"))),
            }
        }
        d.water = (0.07 * dewpoint - 0.075).exp();
        Ok(d)
    }

    /// Solar position, inputs to Perez parameters and normalisation.
    fn compute(&mut self) -> Result<Sky, Stop> {
        if let Some((month, day, hour, tsolar)) = self.date {
            let sd;
            self.st = hour;
            if self.year != 0 {
                let mjd = self.site.mjdate(self.year, month, day, hour);
                let (dec, st) = self.site.msdec(mjd, !tsolar);
                sd = dec;
                if let Some(st) = st {
                    self.st = st;
                }
            } else {
                let jd = jdate(month, day);
                sd = sdec(jd);
                if !tsolar {
                    self.st = hour + self.site.stadj(jd);
                }
            }
            let (rise, set) = sunrise_sunset(&self.site, month, day);
            let ti = self.timeinterval / 120.0;
            let down = if self.timeinterval != 0.0 {
                if self.timeinterval < 0.0 {
                    return Err(Stop::Fail("time interval negative".into()));
                }
                // A step straddling sunrise or sunset: use the mid-point of its
                // daylit part.
                if (rise - self.st).abs() <= ti {
                    self.st = (self.st + ti + rise) / 2.0;
                }
                if (set - self.st).abs() < ti {
                    self.st = (self.st - ti + set) / 2.0;
                }
                self.st < rise - ti || self.st > set + ti
            } else {
                self.st < rise || self.st > set
            };
            self.altitude = self.site.salt(sd, self.st);
            self.azimuth = self.site.sazi(sd, self.st);
            if down {
                return Err(Stop::ErrorSky);
            }
            self.daynumber = jdate(month, day) as f64;
        }
        if !self.cloudy && self.altitude > 87.0_f64.to_radians() {
            self.altitude = 87.0_f64.to_radians();
        }
        let sundir = sun_direction(self.altitude, self.azimuth);
        self.sunzenith = 90.0 - self.altitude.to_degrees();
        let visible = self.output == 0 || self.output == 2;

        match self.input {
            Input::Perez => {
                self.check_parametrization();
                self.diffuse_irr = self.diffuse_from_brightness();
                self.direct_irr =
                    self.diffuse_from_brightness() * ((self.epsilon - 1.0) * (1.0 + self.z3()));
                self.check_irradiances()?;
            }
            Input::DirectNormal | Input::DirectHorizontal | Input::Global => {
                match self.input {
                    Input::DirectHorizontal if self.altitude <= 0.0 => {
                        self.direct_irr = 0.0;
                        self.diffuse_irr = 0.0;
                    }
                    Input::DirectHorizontal => self.direct_irr /= self.altitude.sin(),
                    Input::Global => self.erbs(),
                    _ => {}
                }
                self.check_irradiances()?;
                self.delta = self.sky_brightness();
                self.epsilon = self.sky_clearness();
                self.check_parametrization();
            }
            Input::Illuminance => {
                self.check_illuminances()?;
                self.illu_to_irra_index()?;
                self.check_parametrization();
            }
        }
        if visible && self.input != Input::Illuminance {
            self.diffuse_ill = self.diffuse_irr * self.diffuse_efficacy()?;
            self.direct_ill = self.direct_irr * self.direct_efficacy()?;
            self.check_illuminances()?;
        }

        let z = self.sunzenith.to_radians();
        let c_perez = perez_coefficients(z, self.epsilon, self.delta)?;
        let mut integral = 0.0;
        for &(theta, n) in &RINGS {
            for k in 0..n {
                let phi = (k * 360 / n) as f32;
                let (t, p) = ((theta as f64).to_radians(), (phi as f64).to_radians());
                let cosg = z.cos() * t.cos() + z.sin() * t.sin() * p.cos();
                let gamma = if cosg > 1.1 {
                    return Err(Stop::Fail(
                        "error in calculation of gamma (angle between point and sun)".into(),
                    ));
                } else if cosg > 1.0 {
                    0.0
                } else {
                    cosg.acos()
                };
                let lv = relative_luminance(&c_perez, t, gamma) as f32;
                integral += lv as f64 * (theta as f64).to_radians().cos();
            }
        }
        integral *= 2.0 * PI / 145.0;
        let diffnorm = match self.output {
            0 => self.diffuse_ill / integral / WHTEFFICACY,
            1 => self.diffuse_irr / integral,
            2 => self.diffuse_ill / integral,
            _ => return Err(Stop::Fail("Wrong output specification.".into())),
        };
        // Radiance of a uniform solar disc of half-angle HALF_SUN_ANGLE.
        let disc = 2.0 * PI * (1.0 - HALF_SUN_ANGLE.to_radians().cos());
        let solarradiance = match self.output {
            0 => self.direct_ill / disc / WHTEFFICACY,
            1 => self.direct_irr / disc,
            _ => self.direct_ill / disc,
        };

        let zenithbr = relative_luminance(&c_perez, 0.0, z) * diffnorm;
        // Ground: gensky's normalisation for the CIE sky nearest in clearness.
        let mut normfactor = 0.0;
        if self.epsilon == 1.0 {
            normfactor = 0.777778;
        }
        if self.epsilon >= 6.0 {
            let f2 = 0.274
                * (0.91
                    + 10.0 * (-3.0 * (PI / 2.0 - self.altitude)).exp()
                    + 0.45 * sundir.z * sundir.z);
            normfactor = normsc(self.altitude, false) / f2 / PI;
        }
        if self.epsilon > 1.0 && self.epsilon < 6.0 {
            let f2 = (2.739 + 0.9891 * (0.3119 + 2.6 * self.altitude).sin())
                * (-(PI / 2.0 - self.altitude) * (0.4441 + 1.48 * self.altitude)).exp();
            normfactor = normsc(self.altitude, true) / f2 / PI;
        }
        let mut groundbr = zenithbr * normfactor;
        if self.dosun && self.epsilon > 1.0 {
            groundbr += 6.8e-5 / PI * solarradiance * sundir.z;
        }
        groundbr *= self.gprefl;
        if c_perez[1] > 0.0 {
            return Err(Stop::ErrorSky);
        }
        Ok(Sky {
            c_perez,
            diffnorm,
            groundbr,
            solarradiance,
            sundir,
        })
    }

    /// `1.041 Z³` (Z the solar zenith angle in radians), Perez's clearness
    /// correction, evaluated in gendaylit's order.
    fn z3(&self) -> f64 {
        let sz = self.sunzenith;
        1.041 * sz * PI / 180.0 * sz * PI / 180.0 * sz * PI / 180.0
    }

    /// Kasten's relative air mass; clamps the zenith angle to 90 deg as
    /// gendaylit does (which also affects everything after).
    fn air_mass(&mut self) -> f64 {
        if self.sunzenith > 90.0 {
            self.sunzenith = 90.0;
        }
        let sz = self.sunzenith;
        1.0 / ((sz * PI / 180.0).cos() + 0.15 * ((93.885 - sz).ln() * -1.253).exp())
    }

    /// Earth-orbit eccentricity correction (R0/R)² for the day number.
    fn eccentricity(&self) -> f64 {
        let a = 2.0 * PI * (self.daynumber - 1.0) / 365.0;
        1.00011
            + 0.034221 * a.cos()
            + 0.00128 * a.sin()
            + 0.000719 * (2.0 * a).cos()
            + 0.000077 * (2.0 * a).sin()
    }

    fn sky_brightness(&mut self) -> f64 {
        self.diffuse_irr * self.air_mass() / (SOLAR_CONSTANT_E * self.eccentricity())
    }

    fn sky_clearness(&self) -> f64 {
        ((self.diffuse_irr + self.direct_irr) / self.diffuse_irr + self.z3()) / (1.0 + self.z3())
    }

    fn diffuse_from_brightness(&mut self) -> f64 {
        self.delta / self.air_mass() * (SOLAR_CONSTANT_E * self.eccentricity())
    }

    /// Clamps epsilon and delta into the model's range.
    fn check_parametrization(&mut self) {
        if self.epsilon < SKYCLEARINF {
            self.epsilon = SKYCLEARINF;
        }
        if self.epsilon > SKYCLEARSUP {
            self.epsilon = SKYCLEARSUP - 0.001;
        }
        self.delta = self.delta.clamp(SKYBRIGINF, SKYBRIGSUP);
    }

    fn check_irradiances(&mut self) -> Result<(), Stop> {
        self.direct_irr = self.direct_irr.max(0.0);
        self.diffuse_irr = self.diffuse_irr.max(0.0);
        let dark = self.direct_irr + self.diffuse_irr == 0.0 && self.altitude > 0.0;
        if dark || self.direct_irr > SOLAR_CONSTANT_E {
            return Err(Stop::ErrorSky);
        }
        Ok(())
    }

    fn check_illuminances(&mut self) -> Result<(), Stop> {
        self.direct_ill = self.direct_ill.max(0.0);
        self.diffuse_ill = self.diffuse_ill.max(0.0);
        let dark = self.direct_ill + self.diffuse_ill == 0.0 && self.altitude > 0.0;
        if dark || self.direct_ill > SOLAR_CONSTANT_L {
            return Err(Stop::ErrorSky);
        }
        Ok(())
    }

    /// Perez diffuse luminous efficacy (lm/W).
    fn diffuse_efficacy(&mut self) -> Result<f64, Stop> {
        const A: [f64; 8] = [
            97.24, 107.22, 104.97, 102.39, 100.71, 106.42, 141.88, 152.23,
        ];
        const B: [f64; 8] = [-0.46, 1.15, 2.96, 5.59, 5.94, 3.83, 1.90, 0.35];
        const C: [f64; 8] = [12.00, 0.59, -5.53, -13.95, -22.75, -36.15, -53.24, -45.27];
        const D: [f64; 8] = [-8.91, -3.95, -8.77, -13.90, -23.74, -28.83, -14.03, -7.98];
        self.check_parametrization();
        let i = clearness_bin(self.epsilon, 12.01).ok_or(Stop::ErrorSky)?;
        Ok(A[i]
            + B[i] * self.water
            + C[i] * (self.sunzenith * PI / 180.0).cos()
            + D[i] * self.delta.ln())
    }

    /// Perez direct-normal luminous efficacy (lm/W), never negative.
    fn direct_efficacy(&self) -> Result<f64, Stop> {
        const A: [f64; 8] = [57.20, 98.99, 109.83, 110.34, 106.36, 107.19, 105.75, 101.18];
        const B: [f64; 8] = [-4.55, -3.46, -4.90, -5.84, -3.97, -1.25, 0.77, 1.58];
        const C: [f64; 8] = [-2.98, -1.21, -1.71, -1.99, -1.75, -1.51, -1.26, -1.10];
        const D: [f64; 8] = [117.12, 12.38, -8.81, -4.56, -6.16, -26.73, -34.44, -8.29];
        let i = clearness_bin(self.epsilon, 12.1).ok_or(Stop::ErrorSky)?;
        let v = A[i]
            + B[i] * self.water
            + C[i] * (5.73 * self.sunzenith * PI / 180.0 - 5.0).exp()
            + D[i] * self.delta;
        Ok(v.max(0.0))
    }

    /// Illuminances to irradiances by iterating the efficacy models (a fixed
    /// 9 rounds in practice, as in gendaylit).
    fn illu_to_irra_index(&mut self) -> Result<(), Stop> {
        let (mut test1, mut test2) = (0.1, 0.1);
        self.diffuse_irr = self.diffuse_ill * SOLAR_CONSTANT_E / SOLAR_CONSTANT_L;
        self.direct_irr = self.direct_ill * SOLAR_CONSTANT_E / SOLAR_CONSTANT_L;
        self.epsilon = self.sky_clearness();
        self.delta = self.sky_brightness();
        self.check_parametrization();
        let mut counter = 0;
        while ((self.diffuse_irr - test1).abs() > 10.0
            || (self.direct_irr - test2).abs() > 10.0
            || !(self.epsilon < SKYCLEARINF || self.epsilon > SKYCLEARSUP)
            || !(self.delta < SKYBRIGINF || self.delta > SKYBRIGSUP))
            && counter != 9
        {
            test1 = self.diffuse_irr;
            test2 = self.direct_irr;
            counter += 1;
            self.diffuse_irr = self.diffuse_ill / self.diffuse_efficacy()?;
            let d_eff = self.direct_efficacy()?;
            self.direct_irr = if d_eff < 0.1 {
                0.0
            } else {
                self.direct_ill / d_eff
            };
            self.delta = self.sky_brightness();
            self.epsilon = self.sky_clearness();
            self.check_parametrization();
        }
        Ok(())
    }

    /// Erbs' split of global horizontal irradiance into diffuse and direct.
    fn erbs(&mut self) {
        if self.altitude <= 0.0 {
            (self.global_irr, self.diffuse_irr, self.direct_irr) = (0.0, 0.0, 0.0);
            return;
        }
        let s0 = SOLAR_CONSTANT_E * self.eccentricity() * self.altitude.sin();
        if self.global_irr > s0 {
            self.global_irr = s0 * 0.999;
        }
        let kt = self.global_irr / s0;
        let g = self.global_irr;
        if kt <= 0.22 {
            self.diffuse_irr = g * (1.0 - 0.09 * kt);
        } else if kt <= 0.8 {
            self.diffuse_irr = g
                * (0.9511 - 0.1604 * kt + 4.388 * kt.powi(2) - 16.638 * kt.powi(3)
                    + 12.336 * kt.powi(4));
        } else if kt < 1.0 {
            self.diffuse_irr = g * 0.165;
        }
        self.direct_irr = g - self.diffuse_irr;
        self.out += &format!(
            "# erbs_s0, erbs_kt, irr_dir_h, irr_diff: {} {} {} {}\n# WARNING: the -E option is only recommended for a rough estimation!\n",
            fmt_f(s0, 3),
            fmt_f(kt, 3),
            fmt_f(self.direct_irr, 3),
            fmt_f(self.diffuse_irr, 3)
        );
        self.direct_irr /= self.altitude.sin();
    }

    fn sun_comments(&mut self) {
        self.out += &format!(
            "# Local solar time: {}\n# Solar altitude and azimuth: {} {}\n",
            fmt_f(self.st, 2),
            fmt_f(self.altitude.to_degrees(), 1),
            fmt_f(self.azimuth.to_degrees(), 1)
        );
    }

    fn print_sky(&mut self, sky: &Sky) {
        self.sun_comments();
        self.out += &format!(
            "# epsilon, delta, atmospheric precipitable water content : {} {} {} \n",
            fmt_f(self.epsilon, 4),
            fmt_f(self.delta, 4),
            fmt_f(self.water, 4)
        );
        let d = sky.sundir;
        let dir = format!("{} {} {}", fmt_f(d.x, 6), fmt_f(d.y, 6), fmt_f(d.z, 6));
        if self.dosun {
            let r = if self.epsilon > 1.0 {
                let r = fmt_e(sky.solarradiance, 3);
                format!("{r} {r} {r}")
            } else {
                "0.0 0.0 0.0".to_string()
            };
            self.out += &format!(
                "\nvoid light solar\n0\n0\n3 {r}\n\nsolar source sun\n0\n0\n4 {dir} {}\n",
                fmt_f(2.0 * HALF_SUN_ANGLE, 6)
            );
        }
        let c: Vec<String> = sky.c_perez.iter().map(|&v| fmt_f(v, 6)).collect();
        self.out += &format!(
            "\nvoid brightfunc skyfunc\n2 skybright perezlum.cal\n0\n10 {} {} {} {dir} \n",
            fmt_e(sky.diffnorm, 3),
            fmt_e(sky.groundbr, 3),
            c.join(" ")
        );
    }

    /// gendaylit's zero sky for conditions it cannot model.
    fn print_error_sky(&mut self) {
        let d = sun_direction(self.altitude, self.azimuth);
        self.sun_comments();
        self.out += &format!(
            "\nvoid brightfunc skyfunc\n2 skybright perezlum.cal\n0\n10 0.00 0.00  0.000 0.000 0.000 0.000 0.000  {} {} {} \n",
            fmt_f(d.x, 6),
            fmt_f(d.y, 6),
            fmt_f(d.z, 6)
        );
    }
}

/// What [`Daylit::compute`] hands to the printer.
struct Sky {
    c_perez: [f64; 5],
    diffnorm: f64,
    groundbr: f64,
    solarradiance: f64,
    sundir: DVec3,
}

/// Index of the Perez clearness bin holding `eps`; `top` closes the last.
fn clearness_bin(eps: f64, top: f64) -> Option<usize> {
    (0..8).rev().find(|&i| {
        let hi = if i == 7 { top } else { CLEARNESS_BINS[i + 1] };
        eps >= CLEARNESS_BINS[i] && eps < hi
    })
}

/// The five Perez luminance coefficients for solar zenith `z` (radians),
/// clearness `eps` and brightness `delta`.
fn perez_coefficients(z: f64, eps: f64, delta: f64) -> Result<[f64; 5], Stop> {
    #[allow(clippy::manual_range_contains)] // a NaN passes, as in gendaylit
    if eps < SKYCLEARINF || eps >= SKYCLEARSUP {
        return Err(Stop::Fail(
            "epsilon out of range in function coeff_lum_perez".into(),
        ));
    }
    // Perez's correction for low-brightness intermediate skies.
    let delta = if eps > 1.065 && eps < 2.8 && delta < 0.2 {
        0.2
    } else {
        delta
    };
    // gendaylit bins a single-precision epsilon.
    let e = eps as f32 as f64;
    let bin = CLEARNESS_BINS[1..].iter().take_while(|&&b| e >= b).count();
    let x = |i: usize, j: usize| COEFF_PEREZ[20 * bin + 4 * i + j] as f64;
    let lin = |i: usize| x(i, 0) + x(i, 1) * z + delta * (x(i, 2) + x(i, 3) * z);
    Ok(if bin != 0 {
        [lin(0), lin(1), lin(2), lin(3), lin(4)]
    } else {
        [
            lin(0),
            lin(1),
            (delta * (x(2, 0) + x(2, 1) * z)).powf(x(2, 2)).exp() - x(2, 3),
            -(delta * (x(3, 0) + x(3, 1) * z)).exp() + x(3, 2) + delta * x(3, 3),
            lin(4),
        ]
    })
}

/// Perez relative luminance at zenith angle `dzeta` and angle `gamma` from
/// the sun.
fn relative_luminance(c: &[f64; 5], dzeta: f64, gamma: f64) -> f64 {
    (1.0 + c[0] * (c[1] / dzeta.cos()).exp())
        * (1.0 + c[2] * (c[3] * gamma).exp() + c[4] * gamma.cos() * gamma.cos())
}

/// Sunrise and sunset in solar hours, from the simple declination model
/// (even with `-y`), in single precision where gendaylit uses it.
fn sunrise_sunset(site: &Site, month: i32, day: i32) -> (f64, f64) {
    let w = (-(site.latitude.tan() * sdec(jdate(month, day)).tan())) as f32;
    let half = PI / 2.0 - (w as f64).atan2(((1.0f32 - w * w) as f64).sqrt());
    let h = half * 180.0 / (PI * 15.0);
    (12.0 - h, 12.0 + h)
}
