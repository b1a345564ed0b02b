//! Port of Radiance's `gensky`: CIE sky descriptions for a date, time and
//! site (or given solar angles).
//!
//! Arguments (after the program name), exactly as gensky's:
//! * `month day time` — time is `HH`, `HH.hh` or `HH:MM`, standard time,
//!   optionally followed by a time-zone name (`12PDT`, which then overrides
//!   `-m`); a leading `+` means local *solar* time. Or `-ang alt azi`
//!   (degrees; azimuth from south, west-positive). Or `-defaults` alone.
//! * Sky type: `+s` sunny with sun (default), `-s` sunny without sun,
//!   `+i`/`-i` intermediate with/without sun, `-c` CIE overcast, `-u` uniform.
//! * `-g rfl` ground reflectance (0.2); `-b L` zenith radiance (W/sr/m²) or
//!   `-B E` horizontal diffuse irradiance (W/m²); `-r L` solar radiance or
//!   `-R E` solar horizontal irradiance; `-t T` turbidity (2.45);
//!   `-a lat`, `-o lon`, `-m mer` in degrees (west-positive); `-y year`
//!   switches to Michalsky's solar-position algorithm.
//!
//! Output: a `# ...` comment header, then optionally `void light solar` +
//! `solar source sun` (0.5 deg), then
//! `void brightfunc skyfunc 2 skybr skybright.cal 0 3|7 type zenith ground
//! [F2 sx sy sz]`.

use super::solar::{jdate, sdec, sun_direction, Site};
use super::{fmt_e, fmt_f, header, parse_num, ArgCursor};
use std::f64::consts::PI;

/// Lumens per watt Radiance assumes for skylight (D65) and direct sun.
const SKYEFFICACY: f64 = 203.0;
const SUNEFFICACY: f64 = 208.0;

/// Time zones gensky knows, with their standard meridians (degrees west).
/// Order matters: the first match wins, as in gensky (AST/ADT appear twice).
#[rustfmt::skip]
const TZONES: [(&str, f64); 30] = [
    ("YST", 135.0), ("YDT", 120.0), ("PST", 120.0), ("PDT", 105.0),
    ("MST", 105.0), ("MDT", 90.0), ("CST", 90.0), ("CDT", 75.0),
    ("EST", 75.0), ("EDT", 60.0), ("AST", 60.0), ("ADT", 45.0),
    ("NST", 52.5), ("NDT", 37.5), ("GMT", 0.0), ("BST", -15.0),
    ("CET", -15.0), ("CEST", -30.0), ("EET", -30.0), ("EEST", -45.0),
    ("AST", -45.0), ("ADT", -60.0), ("GST", -60.0), ("GDT", -75.0),
    ("IST", -82.5), ("IDT", -97.5), ("JST", -135.0), ("NDT", -150.0),
    ("NZST", -180.0), ("NZDT", -195.0),
];

#[derive(Clone, Copy, PartialEq, Debug)]
enum SkyType {
    Clear = 1,
    Overcast = 2,
    Uniform = 3,
    Intermediate = 4,
}

/// How a user-given brightness is meant: as a radiance or an irradiance.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Given {
    No,
    Radiance(f64),
    Irradiance(f64),
}

/// A parsed time argument.
#[derive(Debug, PartialEq)]
struct Time {
    hour: f64,
    solar: bool,
    /// Standard meridian (degrees west) named by a time-zone suffix.
    zone_meridian: Option<f64>,
}

/// Radiance `gensky ARGS` (ARGS without the program name): the sky
/// description as Radiance text, or a usage error.
pub fn gensky(args: &[String]) -> Result<String, String> {
    if args.len() == 1 && args[0] == "-defaults" {
        return Ok(defaults());
    }
    if args.len() < 3 {
        return Err(usage("arg count"));
    }
    let mut site = Site::default();
    let mut date = None;
    let (mut altitude, mut azimuth) = (0.0, 0.0);
    let mut got_meridian = false;
    if args[0] == "-ang" {
        altitude = parse_num("gensky", "-ang altitude", &args[1])?.to_radians();
        azimuth = parse_num("gensky", "-ang azimuth", &args[2])?.to_radians();
    } else {
        let month = parse_int(&args[0]).filter(|m| (1..=12).contains(m));
        let month = month.ok_or_else(|| usage(&format!("bad month '{}'", args[0])))?;
        let day = parse_int(&args[1]).filter(|d| (1..=31).contains(d));
        let day = day.ok_or_else(|| usage(&format!("bad day '{}'", args[1])))?;
        let time = parse_time(&args[2])?;
        if let Some(m) = time.zone_meridian {
            site.meridian = m.to_radians();
            got_meridian = true;
        }
        date = Some((month, day, time));
    }

    let mut sky = SkyType::Clear;
    let mut dosun = true;
    let mut year = 0;
    let mut zenith = Given::No;
    let mut solar = Given::No;
    let mut turbidity = 2.45;
    let mut gprefl = 0.2;
    let mut cur = ArgCursor::new("gensky", args, 3);
    while let Some(opt) = cur.next_opt() {
        let mut chars = opt.chars();
        let (sign, letter) = (chars.next(), chars.next());
        if !matches!(sign, Some('-' | '+')) {
            return Err(usage(&format!("bad option '{opt}'")));
        }
        let plus = sign == Some('+');
        match letter {
            Some('s') => (sky, dosun) = (SkyType::Clear, plus),
            Some('i') => (sky, dosun) = (SkyType::Intermediate, plus),
            Some('c') => sky = SkyType::Overcast,
            Some('u') => sky = SkyType::Uniform,
            Some('y') => {
                let y = cur.value(opt)?;
                year = y as i32;
            }
            Some('r') => solar = Given::Radiance(cur.value(opt)?),
            Some('R') => solar = Given::Irradiance(cur.value(opt)?),
            Some('b') => zenith = Given::Radiance(cur.value(opt)?),
            Some('B') => zenith = Given::Irradiance(cur.value(opt)?),
            Some('t') => turbidity = cur.value(opt)?,
            Some('g') => gprefl = cur.value(opt)?,
            Some('a') => site.latitude = cur.value(opt)?.to_radians(),
            Some('o') => site.longitude = cur.value(opt)?.to_radians(),
            Some('m') => {
                let m = cur.value(opt)?;
                if !got_meridian {
                    site.meridian = m.to_radians();
                }
            }
            _ => return Err(usage(&format!("unknown option: {opt}"))),
        }
    }

    let overcast = matches!(sky, SkyType::Overcast | SkyType::Uniform);
    let mut out = header("gensky", args);
    if let Some((month, day, time)) = date {
        let (sd, st) = if year != 0 {
            let mjd = site.mjdate(year, month, day, time.hour);
            match site.msdec(mjd, !time.solar) {
                (sd, Some(st)) => (sd, st),
                (sd, None) => (sd, time.hour),
            }
        } else {
            let jd = jdate(month, day);
            let st = if time.solar {
                time.hour
            } else {
                time.hour + site.stadj(jd)
            };
            (sdec(jd), st)
        };
        altitude = site.salt(sd, st);
        azimuth = site.sazi(sd, st);
        out += &format!("# Local solar time: {}\n", fmt_f(st, 2));
        out += &format!(
            "# Solar altitude and azimuth: {} {}\n",
            fmt_f(altitude.to_degrees(), 1),
            fmt_f(azimuth.to_degrees(), 1)
        );
    }
    if !overcast && altitude > 87.0_f64.to_radians() {
        out += "# warning - sun too close to zenith, reducing altitude to 87 degrees\n";
        altitude = 87.0_f64.to_radians();
    }
    let sundir = sun_direction(altitude, azimuth);

    // Ratio of horizontal diffuse irradiance to pi * zenith radiance.
    let mut f2 = 0.0;
    let normfactor = match sky {
        SkyType::Uniform => 1.0,
        SkyType::Overcast => 0.777778,
        SkyType::Clear => {
            f2 = 0.274
                * (0.91 + 10.0 * (-3.0 * (PI / 2.0 - altitude)).exp() + 0.45 * sundir.z * sundir.z);
            normsc(altitude, false) / f2 / PI
        }
        SkyType::Intermediate => {
            f2 = (2.739 + 0.9891 * (0.3119 + 2.6 * altitude).sin())
                * (-(PI / 2.0 - altitude) * (0.4441 + 1.48 * altitude)).exp();
            normsc(altitude, true) / f2 / PI
        }
    };
    let zenithbr = match zenith {
        Given::Irradiance(e) => e / (normfactor * PI),
        Given::Radiance(l) => l,
        Given::No => {
            // CIE zenith luminance models, in kcd/m².
            let mut z = if overcast {
                8.6 * sundir.z + 0.123
            } else {
                (1.376 * turbidity - 1.81) * altitude.tan() + 0.38
            };
            if sky == SkyType::Intermediate {
                z = (z + 8.6 * sundir.z + 0.123) / 2.0;
            }
            if z < 0.0 {
                0.0
            } else {
                z * 1000.0 / SKYEFFICACY
            }
        }
    };
    let mut groundbr = zenithbr * normfactor;
    out += &format!("# Ground ambient level: {}\n", fmt_f(groundbr, 1));
    let mut solarbr = 0.0;
    let wants_sun = match solar {
        Given::No => true,
        Given::Radiance(v) | Given::Irradiance(v) => v > 0.0,
    };
    if !overcast && sundir.z > 0.0 && wants_sun {
        solarbr = match solar {
            // 5.98e-5 sr: the solid angle of the 0.5 deg solar disc.
            Given::Irradiance(e) => e / (5.98e-5 * sundir.z),
            Given::Radiance(l) => l,
            Given::No => {
                let b = 1.5e9 / SUNEFFICACY * (1.147 - 0.147 / sundir.z.max(0.16));
                if sky == SkyType::Intermediate {
                    b * 0.15 // gensky's own "fudge factor"
                } else {
                    b
                }
            }
        };
        groundbr += 6e-5 / PI * solarbr * sundir.z;
    } else {
        dosun = false;
    }
    groundbr *= gprefl;

    if dosun {
        let s = fmt_e(solarbr, 3);
        out += &format!("\nvoid light solar\n0\n0\n3 {s} {s} {s}\n");
        out += &format!(
            "\nsolar source sun\n0\n0\n4 {} {} {} 0.5\n",
            fmt_f(sundir.x, 6),
            fmt_f(sundir.y, 6),
            fmt_f(sundir.z, 6)
        );
    }
    out += "\nvoid brightfunc skyfunc\n2 skybr skybright.cal\n0\n";
    if overcast {
        out += &format!(
            "3 {} {} {}\n",
            sky as i32,
            fmt_e(zenithbr, 3),
            fmt_e(groundbr, 3)
        );
    } else {
        out += &format!(
            "7 {} {} {} {} {} {} {}\n",
            sky as i32,
            fmt_e(zenithbr, 3),
            fmt_e(groundbr, 3),
            fmt_e(f2, 3),
            fmt_f(sundir.x, 6),
            fmt_f(sundir.y, 6),
            fmt_f(sundir.z, 6)
        );
    }
    Ok(out)
}

/// Polynomial fit of E0*F2/L0 (horizontal irradiance times the
/// normalisation over zenith radiance) in solar altitude.
pub(super) fn normsc(altitude: f64, intermediate: bool) -> f64 {
    const NFC: [[f64; 5]; 2] = [
        [2.766521, 0.547665, -0.369832, 0.009237, 0.059229], // clear
        [3.5556, -2.7152, -1.3081, 1.0660, 0.60227],         // intermediate
    ];
    let nf = &NFC[intermediate as usize];
    let x = (altitude - PI / 4.0) / (PI / 4.0);
    nf.iter().rev().fold(0.0, |acc, c| acc * x + c)
}

/// Parses gensky's time: `[+]HH[.hh|:MM][ZONE]`.
fn parse_time(s: &str) -> Result<Time, String> {
    let bad = || format!("gensky: bad time format: '{s}'");
    let solar = s.starts_with('+');
    let body = s.strip_prefix('+').unwrap_or(s);
    let num_end = body
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == ':'))
        .unwrap_or(body.len());
    let (num, zone) = body.split_at(num_end);
    let hour = match num.split_once(':') {
        Some((h, m)) => {
            let h: u32 = h.parse().map_err(|_| bad())?;
            let m: u32 = if m.is_empty() {
                0
            } else {
                m.parse().map_err(|_| bad())?
            };
            h as f64 + m as f64 / 60.0
        }
        None => num.parse::<f64>().map_err(|_| bad())?,
    };
    if zone.is_empty() {
        return Ok(Time {
            hour,
            solar,
            zone_meridian: None,
        });
    }
    if solar || !zone.chars().all(|c| c.is_ascii_alphabetic()) {
        return Err(bad());
    }
    let upper = zone.to_ascii_uppercase();
    match TZONES.iter().find(|(name, _)| *name == upper) {
        Some(&(_, mer)) => Ok(Time {
            hour,
            solar,
            zone_meridian: Some(mer),
        }),
        None => {
            let known: Vec<&str> = TZONES.iter().map(|(n, _)| *n).collect();
            Err(format!(
                "gensky: unknown time zone: {zone} (known: {})",
                known.join(" ")
            ))
        }
    }
}

fn parse_int(s: &str) -> Option<i32> {
    s.trim().parse().ok()
}

fn usage(msg: &str) -> String {
    format!(
        "gensky: {msg}\nUsage: gensky month day hour [options]\n   Or: gensky -ang altitude azimuth [options]\n   Or: gensky -defaults"
    )
}

/// The text of `gensky -defaults`.
fn defaults() -> String {
    let s = Site::default();
    format!(
        "+s\t\t\t\t# Sunny sky with sun\n-g {}\t\t\t# Ground plane reflectance\n-t {}\t\t\t# Atmospheric turbidity\n-a {}\t\t\t# Site latitude (degrees)\n-o {}\t\t\t# Site longitude (degrees)\n-m {}\t\t\t# Standard meridian (degrees)\n",
        fmt_f(0.2, 6),
        fmt_f(2.45, 6),
        fmt_f(s.latitude.to_degrees(), 6),
        fmt_f(s.longitude.to_degrees(), 6),
        fmt_f(s.meridian.to_degrees(), 6)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(a: &str) -> Result<String, String> {
        let v: Vec<String> = a.split_whitespace().map(String::from).collect();
        gensky(&v)
    }

    #[test]
    fn time_formats() {
        let t = parse_time("10:30").unwrap();
        assert_eq!((t.hour, t.solar, t.zone_meridian), (10.5, false, None));
        let t = parse_time("+14.25").unwrap();
        assert_eq!((t.hour, t.solar), (14.25, true));
        assert_eq!(parse_time("12pdt").unwrap().zone_meridian, Some(105.0));
        assert!(parse_time("+12PDT").is_err(), "zone with solar time");
        assert!(parse_time("12XYZ")
            .unwrap_err()
            .contains("unknown time zone"));
        assert!(parse_time("noon").is_err());
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(run("13 1 12")
            .unwrap_err()
            .starts_with("gensky: bad month '13'"));
        assert!(run("3 0 12")
            .unwrap_err()
            .starts_with("gensky: bad day '0'"));
        assert!(run("3 1").unwrap_err().starts_with("gensky: arg count"));
        assert!(run("3 1 12 -a").unwrap_err().contains("-a needs a value"));
        assert!(run("3 1 12 -a north")
            .unwrap_err()
            .contains("bad number 'north'"));
        assert!(run("3 1 12 -q").unwrap_err().contains("unknown option: -q"));
        assert!(run("3 1 12 s").unwrap_err().contains("bad option 's'"));
    }

    #[test]
    fn zone_overrides_meridian() {
        // A zone suffix fixes the meridian; a later -m is ignored.
        assert_eq!(
            run("6 21 12PDT -m 0").unwrap().lines().nth(1),
            run("6 21 12 -m 105").unwrap().lines().nth(1)
        );
    }

    #[test]
    fn overcast_zenith_follows_cie_formula() {
        // -ang 30: zenith luminance 8.6 sin(30 deg) + 0.123 kcd/m², over
        // 203 lm/W; ground = zenith * 7/9 * 0.2.
        let out = run("-ang 30 0 -c").unwrap();
        let last = out.lines().last().unwrap();
        let nums: Vec<f64> = last
            .split_whitespace()
            .map(|w| w.parse().unwrap())
            .collect();
        let lz = (8.6 * 0.5 + 0.123) * 1000.0 / 203.0;
        assert_eq!(nums[..2], [3.0, 2.0]);
        assert!((nums[2] - lz).abs() / lz < 1e-3);
        assert!((nums[3] - lz * 0.777778 * 0.2).abs() / nums[3] < 1e-3);
    }

    #[test]
    fn irradiance_inputs_invert_the_normalisation() {
        // -B E gives zenith radiance E / (pi * normfactor); uniform: E / pi.
        let out = run("-ang 30 0 -u -B 100").unwrap();
        let z: f64 = out
            .lines()
            .last()
            .unwrap()
            .split_whitespace()
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        assert!((z - 100.0 / PI).abs() < 0.01);
        // Sun below the horizon: no sun source even with +s.
        assert!(!run("-ang -10 0 +s").unwrap().contains("solar source"));
    }
}
