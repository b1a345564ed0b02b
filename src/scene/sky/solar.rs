//! Solar position, as Radiance's `sun.c` computes it for `gensky` and
//! `gendaylit`.
//!
//! Conventions (all Radiance's): angles in radians; latitude north-positive;
//! longitude and standard meridian in radians **west** of Greenwich; hours in
//! local standard time unless stated as solar time. Solar azimuth is measured
//! from south, positive towards west. Two declination models exist: the
//! simple one from the day of the year ([`sdec`], used without `-y year`) and
//! Michalsky's almanac algorithm ([`msdec`], used with `-y year`, valid
//! 1950-2050).

use glam::DVec3;
use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

/// A site: latitude, longitude and standard meridian, in radians (longitude
/// and meridian west-positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    pub latitude: f64,
    pub longitude: f64,
    pub meridian: f64,
}

impl Default for Site {
    /// Radiance's built-in site (San Francisco Bay Area): 0.66 rad N,
    /// 2.13 rad W, meridian 120 degrees W.
    fn default() -> Self {
        Site {
            latitude: 0.66,
            longitude: 2.13,
            meridian: 120.0 * DEG,
        }
    }
}

/// Day of the year (1..=365) for a month (1..=12) and day, ignoring leap
/// years. Months outside 1..=12 are clamped (callers validate first).
pub fn jdate(month: i32, day: i32) -> i32 {
    const MO_DA: [i32; 12] = [0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334];
    MO_DA[(month.clamp(1, 12) - 1) as usize] + day
}

impl Site {
    /// Hours to add to standard time to get solar time (equation of time
    /// plus the meridian/longitude offset).
    pub fn stadj(&self, jd: i32) -> f64 {
        let jd = jd as f64;
        0.170 * ((4.0 * PI / 373.0) * (jd - 80.0)).sin()
            - 0.129 * ((2.0 * PI / 355.0) * (jd - 8.0)).sin()
            + (12.0 / PI) * (self.meridian - self.longitude)
    }

    /// Solar altitude from declination `sd` and solar time `st` (hours).
    pub fn salt(&self, sd: f64, st: f64) -> f64 {
        (self.latitude.sin() * sd.sin() - self.latitude.cos() * sd.cos() * (st * (PI / 12.0)).cos())
            .asin()
    }

    /// Solar azimuth (from south, west-positive) from declination and
    /// solar time.
    pub fn sazi(&self, sd: f64, st: f64) -> f64 {
        -f64::atan2(
            sd.cos() * (st * (PI / 12.0)).sin(),
            -self.latitude.cos() * sd.sin()
                - self.latitude.sin() * sd.cos() * (st * (PI / 12.0)).cos(),
        )
    }

    /// Almanac day number relative to noon UT, 1 January 2000, from a local
    /// standard date and time.
    pub fn mjdate(&self, year: i32, month: i32, day: i32, hour: f64) -> f64 {
        let mut jd = jdate(month, day);
        jd += ((month > 2) && (year & 3) == 0) as i32;
        jd += (year - 1949) * 365 + (year - 1949) / 4;
        let hour = hour + self.meridian * (12.0 / PI);
        jd as f64 + hour / 24.0 + (2432916.5 - 2451545.0)
    }

    /// Michalsky's solar declination for almanac day `mjd`; also returns the
    /// local solar time (hours) when `want_time` is set.
    pub fn msdec(&self, mjd: f64, want_time: bool) -> (f64, Option<f64>) {
        let l_mean = norm_cir(280.460 * DEG + 0.9856474 * DEG * mjd, 2.0 * PI);
        let g = norm_cir(357.528 * DEG + 0.9856003 * DEG * mjd, 2.0 * PI);
        let l = l_mean + 1.915 * DEG * g.sin() + 0.020 * DEG * (2.0 * g).sin();
        let ep = 23.439 * DEG - 4e-7 * DEG * mjd;
        let sin_l = l.sin();
        let st = want_time.then(|| {
            let ra = f64::atan2(sin_l * ep.cos(), l.cos());
            let utime = 24.0 * (mjd - mjd.floor()) + 12.0;
            let gmst = 6.697375 + 0.0657098242 * mjd + utime;
            let lmst = gmst - self.longitude * (12.0 / PI);
            norm_cir(lmst - ra * (12.0 / PI) + 12.0, 24.0)
        });
        ((ep.sin() * sin_l).asin(), st)
    }
}

/// Solar declination from the day of the year (simple model).
pub fn sdec(jd: i32) -> f64 {
    0.4093 * ((2.0 * PI / 365.0) * (jd as f64 - 81.0)).sin()
}

/// Wraps `r` into [0, p); `rem_euclid` rather than Radiance's loops so that
/// huge inputs cannot spin.
fn norm_cir(r: f64, p: f64) -> f64 {
    let w = r.rem_euclid(p);
    if w >= p {
        0.0
    } else {
        w
    }
}

/// Unit vector towards the sun (x east, y north, z up) from altitude and
/// azimuth, as gensky writes it.
pub fn sun_direction(altitude: f64, azimuth: f64) -> DVec3 {
    DVec3::new(
        -azimuth.sin() * altitude.cos(),
        -azimuth.cos() * altitude.cos(),
        altitude.sin(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn day_of_year() {
        assert_eq!(jdate(1, 1), 1);
        assert_eq!(jdate(3, 21), 80);
        assert_eq!(jdate(12, 31), 365);
    }

    #[test]
    fn equinox_noon_sun_is_at_colatitude() {
        // Solar noon (st = 12) at the equinox (declination ~0): altitude is
        // 90 deg - latitude and the sun is due south (azimuth 0).
        let site = Site {
            latitude: 40.0 * DEG,
            ..Site::default()
        };
        let sd = sdec(jdate(3, 22));
        assert!(sd.abs() < 0.01, "declination {sd}");
        let alt = site.salt(0.0, 12.0);
        assert!((alt - 50.0 * DEG).abs() < 1e-12);
        assert!(site.sazi(0.0, 12.0).abs() < 1e-12);
        // Afternoon sun is in the west (positive azimuth in Radiance).
        assert!(site.sazi(0.0, 15.0) > 0.0);
    }

    #[test]
    fn solstice_declination_near_tilt() {
        // Earth's axial tilt is 23.44 deg; the simple model peaks at 0.4093 rad.
        let sd = sdec(jdate(6, 21));
        assert!((sd.to_degrees() - 23.44).abs() < 0.1, "{}", sd.to_degrees());
        let (md, st) = Site::default().msdec(Site::default().mjdate(2020, 6, 20, 12.0), true);
        assert!(
            (md.to_degrees() - 23.44).abs() < 0.02,
            "{}",
            md.to_degrees()
        );
        let st = st.unwrap_or(f64::NAN);
        assert!((0.0..24.0).contains(&st));
    }
}
