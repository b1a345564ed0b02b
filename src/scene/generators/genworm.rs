//! Native `!genworm`: Radiance's `genworm` (src/gen/genworm.c), text for
//! text.
//!
//! ```text
//! genworm material name 'x(t)' 'y(t)' 'z(t)' 'r(t)' nseg [-e expr] [-f file]
//! ```
//!
//! A worm: spheres `name.s0` ... `name.s<nseg>` of radius r(t) at the
//! points (x(t), y(t), z(t)) for t = i/nseg, joined by cylinders (equal
//! radii) or cones `name.c1` ... whose ends are moved so that they meet
//! the spheres tangentially.

use super::{cal_options, compile, count, g18, header, spline_builtins, CalSource, Env, Functions};
use std::fmt::Write;

const USAGE: &str = "usage: genworm material name x(t) y(t) z(t) r(t) nseg [-e expr] [-f file]";
const NAMES: [&str; 4] = ["X`SYS`", "Y`SYS`", "Z`SYS`", "R`SYS`"];
const FTINY: f64 = 1e-6;

/// Runs genworm (`words[0]` is the program name) and returns its output.
pub fn genworm(words: &[String], env: &Env) -> Result<String, String> {
    if words.len() < 8 {
        return Err(USAGE.into());
    }
    let mut sources = cal_options(&words[8..], env, USAGE, &mut |_| false)?;
    for (n, expr) in NAMES.iter().zip(&words[3..7]) {
        sources.push(CalSource::Text(format!("{n}(t)={expr};")));
    }
    let f = compile(env, &sources, &spline_builtins())?;
    let nseg = count(&*f, &words[7], USAGE)?;
    worm(words, &*f, nseg)
}

fn line3(out: &mut String, p: [f64; 3]) {
    let _ = writeln!(out, "{} {} {}", g18(p[0]), g18(p[1]), g18(p[2]));
}

/// The worm from the compiled `X`SYS`(t)` ... `R`SYS`(t)`.
fn worm(words: &[String], f: &dyn Functions, nseg: usize) -> Result<String, String> {
    let (mat, name) = (&words[1], &words[2]);
    let mut out = header(words);
    let (mut lastp, mut lastr) = ([0.0; 3], 0.0);
    for i in 0..=nseg {
        let t = [i as f64 / nseg as f64];
        let p = [f.call(NAMES[0], &t)?, f.call(NAMES[1], &t)?, f.call(NAMES[2], &t)?];
        let r = f.call(NAMES[3], &t)?;
        if i > 0 {
            if lastr <= r + FTINY && lastr >= r - FTINY {
                let _ = write!(out, "\n{mat} cylinder {name}.c{i}\n0\n0\n7\n");
                line3(&mut out, lastp);
                line3(&mut out, p);
                let _ = writeln!(out, "{}", g18(r));
            } else {
                let _ = write!(out, "\n{mat} cone {name}.c{i}\n0\n0\n8\n");
                let d2: f64 = (0..3).map(|k| (p[k] - lastp[k]) * (p[k] - lastp[k])).sum();
                let f = (lastr - r) / d2;
                line3(&mut out, std::array::from_fn(|k| lastp[k] + f * lastr * (p[k] - lastp[k])));
                line3(&mut out, std::array::from_fn(|k| p[k] + f * r * (p[k] - lastp[k])));
                let f = 1.0 - (lastr - r) * f;
                let f = if f <= 0.0 { 0.0 } else { f.sqrt() };
                let _ = writeln!(out, "{} {}", g18(f * lastr), g18(f * r));
            }
        }
        let _ = write!(out, "\n{mat} sphere {name}.s{i}\n0\n0\n4 ");
        let _ = writeln!(out, "{} {} {} {}", g18(p[0]), g18(p[1]), g18(p[2]), g18(r));
        (lastp, lastr) = (p, r);
    }
    Ok(out)
}
