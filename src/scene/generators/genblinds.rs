//! Native `!genblinds`: Radiance's `genblinds` (src/gen/genblinds.c), text
//! for text.
//!
//! ```text
//! genblinds material name depth width height nslats angle [-r|+r rcurv]
//! ```
//!
//! Venetian blinds: `nslats` slats of `depth` (along x) by `width` (along
//! y), stacked over `height` in z, each tilted by `angle` degrees. With
//! `-r rcurv` the slats curve upward with that radius (`+r`: downward),
//! cut into flat strips of at most 3 degrees; slat n's strip k is the
//! polygon `name.n.k`.

use super::{g18, header, number};
use std::f64::consts::PI;
use std::fmt::Write;

const USAGE: &str = "usage: genblinds mat name depth width height nslats angle [-r|+r rcurv]";
/// Largest angle one strip of a curved slat spans, in degrees.
const DELTA: f64 = 3.0;

/// One flat strip: (0,0,0), (0,w,0), (d,w,h), (d,0,h) for depth d tilted by a.
fn flat(w: f64, d: f64, a: f64) -> [[f64; 3]; 4] {
    let h = d * a.sin();
    let d = d * a.cos();
    [[0.0, 0.0, 0.0], [0.0, w, 0.0], [d, w, h], [d, 0.0, h]]
}

/// Runs genblinds (`words[0]` is the program name) and returns its output.
pub fn genblinds(words: &[String]) -> Result<String, String> {
    if words.len() != 8 && words.len() != 10 {
        return Err(USAGE.into());
    }
    let num = |i: usize| number(&words[i], USAGE);
    let (depth, width, height, angle) = (num(3)?, num(4)?, num(5)?, num(7)?);
    let nslats: u32 = words[6]
        .parse()
        .ok()
        .filter(|&n| n <= 1_000_000)
        .ok_or_else(|| format!("'{}' is not a slat count; {USAGE}", words[6]))?;
    let rcurv = match words.get(8).map(String::as_str) {
        None => 0.0,
        Some("-r") => num(9)?,
        Some("+r") => -num(9)?,
        Some(o) => return Err(format!("unknown option '{o}'; {USAGE}")),
    };
    let deg = PI / 180.;
    let strips: Vec<[[f64; 3]; 4]> = if rcurv != 0.0 {
        let r = rcurv.abs();
        let theta = 2. * (depth / (2. * r)).asin();
        if !theta.is_finite() {
            return Err(format!("slat depth {depth} exceeds the curvature's diameter {}", 2. * r));
        }
        let nsurf = (theta / (deg * DELTA) + 0.99999) as u32;
        let mydelta = (180. / PI) * theta / f64::from(nsurf);
        let delem = 2. * r * (deg * (mydelta / 2.)).sin();
        let gamma = (PI - theta) / 2. - deg * angle;
        let a = if rcurv < 0.0 {
            [-(r * gamma.cos()), 0.0, r * gamma.sin()]
        } else {
            [r * (gamma + theta).cos(), 0.0, -(r * (gamma + theta).sin())]
        };
        (0..nsurf)
            .map(|k| {
                let step = f64::from(k) * deg * mydelta;
                let (chi, x) = if rcurv < 0.0 {
                    let g = gamma + step;
                    (deg * ((180. - mydelta) / 2.) - g, [(-r) * g.cos() - a[0], 0.0, r * g.sin() - a[2]])
                } else {
                    let chi = (PI - (gamma + theta) + step) - deg * ((180. - mydelta) / 2.);
                    let g = gamma + theta - step;
                    (chi, [r * g.cos() - a[0], 0.0, (-r) * g.sin() - a[2]])
                };
                flat(width, delem, chi).map(|p| [p[0] + x[0], p[1] + x[1], p[2] + x[2]])
            })
            .collect()
    } else {
        vec![flat(width, depth, angle * deg)]
    };
    let mut out = header(words);
    for n in 1..=nslats {
        let dz = height * (f64::from(n) - 0.5) / f64::from(nslats);
        for (k, s) in strips.iter().enumerate() {
            let _ = write!(out, "\n{} polygon {}.{n}.{k}\n0\n0\n12\n", words[1], words[2]);
            for p in s {
                let _ = writeln!(out, "\t{}\t{}\t{}", g18(p[0]), g18(p[1]), g18(p[2] + dz));
            }
        }
    }
    Ok(out)
}
