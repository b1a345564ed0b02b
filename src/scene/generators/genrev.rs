//! Native `!genrev`: Radiance's `genrev` (src/gen/genrev.c), text for text.
//!
//! ```text
//! genrev material name 'z(t)' 'r(t)' nseg [-e expr] [-f file] [-s]
//! ```
//!
//! A surface of revolution about z: the profile (z(t), r(t)) for t in
//! [0, 1] is cut into `nseg` segments, each a cone (`cup` where z falls),
//! a cylinder (`tube`) or a ring, named `name.1` ... Segments of no extent
//! are skipped. The normal points out where z grows. `-s` smooths the
//! surface: each segment gets a `texfunc Phong` with `rev.cal`'s linear
//! normal interpolation and uses it as its modifier. `-e`/`-f` add
//! definitions; `nseg` is an expression too.

use super::{cal_options, compile, count, g18, header, spline_builtins, CalSource, Env, Functions};
use std::fmt::Write;

const USAGE: &str = "usage: genrev material name z(t) r(t) nseg [-e expr] [-f file] [-s]";
const ZNAME: &str = "Z`SYS`";
const RNAME: &str = "R`SYS`";
const FTINY: f64 = 1e-9;

/// Runs genrev (`words[0]` is the program name) and returns its output.
pub fn genrev(words: &[String], env: &Env) -> Result<String, String> {
    if words.len() < 6 {
        return Err(USAGE.into());
    }
    let mut smooth = false;
    let mut sources = cal_options(&words[6..], env, USAGE, &mut |o| {
        smooth |= o == "-s";
        o == "-s"
    })?;
    sources.push(CalSource::Text(format!("{ZNAME}(t)={};", words[3])));
    sources.push(CalSource::Text(format!("{RNAME}(t)={};", words[4])));
    let f = compile(env, &sources, &spline_builtins())?;
    let nseg = count(&*f, &words[5], USAGE)?;
    revolve(words, &*f, nseg, smooth)
}

/// Unit normal (nz, nr) of the profile segment from (z0, r0) to (z1, r1).
fn normal(z0: f64, r0: f64, z1: f64, r1: f64) -> (f64, f64) {
    let (dz, dr) = (r0 - r1, z1 - z0);
    let len = (dr * dr + dz * dz).sqrt();
    (dz / len, dr / len)
}

/// The surface from the compiled profile (`Z`SYS`(t)`, `R`SYS`(t)`).
fn revolve(words: &[String], f: &dyn Functions, nseg: usize, smooth: bool) -> Result<String, String> {
    let (mat, name) = (&words[1], &words[2]);
    let at = |i: usize| -> Result<(f64, f64), String> {
        let t = [i as f64 / nseg as f64];
        Ok((f.call(ZNAME, &t)?, f.call(RNAME, &t)?))
    };
    let modname = if smooth { "Phong" } else { mat.as_str() };
    let mut out = header(words);
    let (mut lastz, mut lastr) = at(0)?;
    let (mut z, mut r) = at(1)?;
    let (mut lastn, mut n) = ((0.0, 0.0), normal(lastz, lastr, z, r));
    for i in 1..=nseg {
        let (mut nextz, mut nextr, mut nextn) = (0.0, 0.0, (0.0, 0.0));
        if i < nseg {
            (nextz, nextr) = at(i + 1)?;
            nextn = normal(z, r, nextz, nextr);
        }
        let down = z < lastz - FTINY;
        let up = !down && z > lastz + FTINY;
        let inward = r < lastr - FTINY;
        let outward = !inward && r > lastr + FTINY;
        if up || down || inward || outward {
            if smooth {
                let _ = write!(out, "\n{mat} texfunc Phong\n4 rev_dx rev_dy rev_dz rev.cal\n0\n4\n");
                let line = |out: &mut String, m: f64, b: f64| {
                    let _ = writeln!(out, "\t{}\t{}", g18(m), g18(b));
                };
                if up || down {
                    let t = (nextn.0 - lastn.0) / (z - lastz);
                    line(&mut out, t, lastn.0 - t * lastz);
                } else {
                    let _ = writeln!(out, "\t0\t{}", if inward { 1 } else { -1 });
                }
                if inward || outward {
                    let t = (nextn.1 - lastn.1) / (r - lastr);
                    line(&mut out, t, lastn.1 - t * lastr);
                } else {
                    let _ = writeln!(out, "\t0\t{}", if up { 1 } else { -1 });
                }
            }
            let (ty, args) = if !(inward || outward) {
                let ty = if down { "tube" } else { "cylinder" };
                (ty, format!("7\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\n", g18(lastz), g18(z), g18(r)))
            } else if !(up || down) {
                let dir = g18(if inward { 1.0 } else { -1.0 });
                ("ring", format!("8\n\t0\t0\t{}\n\t0\t0\t{dir}\n\t{}\t{}\n", g18(z), g18(lastr), g18(r)))
            } else {
                let ty = if down { "cup" } else { "cone" };
                (ty, format!("8\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\t{}\n", g18(lastz), g18(z), g18(lastr), g18(r)))
            };
            let _ = write!(out, "\n{modname} {ty} {name}.{i}\n0\n0\n{args}");
        }
        (lastz, lastr, z, r) = (z, r, nextz, nextr);
        (lastn, n) = (n, nextn);
    }
    Ok(out)
}
