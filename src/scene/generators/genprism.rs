//! Native `!genprism`: Radiance's `genprism` (src/gen/genprism.c), text for
//! text.
//!
//! ```text
//! genprism material name { N x1 y1 .. xN yN | vfile } [-l lx ly lz] [-r radius] [-c] [-e]
//! ```
//!
//! Extrudes the polygon of N vertices in the xy plane along `-l` (default
//! 0 0 1): the bottom `name.b`, the top `name.t` and sides `name.1` ...
//! `name.N`. `vfile` holds the vertices as pairs of numbers (relative to
//! the command's directory). `-e` leaves out the ends, `-c` says the
//! polygon is already closed (no side from the last vertex back to the
//! first), `-r radius` rounds the edges with cylinders and spheres (sides
//! shrink, `name.e*`, `name.be*`, `name.te*`, `name.bc*`, `name.tc*`).
//! The vertex order and the direction of `-l` decide which way the
//! normals face.

use super::{g18, header, number, Env};
use std::fmt::Write;

const USAGE: &str = "usage: genprism material name { - | vfile | N v1 v2 .. vN } [-l lvect][-r radius][-c][-e]";
const MAXVERT: usize = 1024;
const FTINY: f64 = 1e-6;

struct Prism<'a> {
    out: String,
    mat: &'a str,
    name: &'a str,
    v: Vec<[f64; 2]>,
    l: [f64; 3],
    /// Sign of the extrusion's z.
    dir: f64,
    len: f64,
    /// Rounding radius, signed by `dir`.
    crad: f64,
    /// Unit vectors along the edges into each vertex, and corner trims.
    u: Vec<[f64; 2]>,
    a: Vec<f64>,
}

impl Prism<'_> {
    fn head(&mut self, ty: &str, id: std::fmt::Arguments) {
        let _ = write!(self.out, "\n{} {ty} {}.{id}\n0\n0\n", self.mat, self.name);
    }

    fn pt(&mut self, x: f64, y: f64, z: f64) {
        let _ = writeln!(self.out, "\t{}\t{}\t{}", g18(x), g18(y), g18(z));
    }

    fn side(&mut self, n0: usize, n1: usize) {
        self.head("polygon", format_args!("{}", n0 + 1));
        self.out.push_str("12\n");
        let ([x0, y0], [x1, y1], l) = (self.v[n0], self.v[n1], self.l);
        self.pt(x0, y0, 0.0);
        self.pt(x0 + l[0], y0 + l[1], l[2]);
        self.pt(x1 + l[0], y1 + l[1], l[2]);
        self.pt(x1, y1, 0.0);
    }

    /// A vertex moved by `shift`, then pulled in by the rounding radius
    /// along its corner's bisector (summed in genprism's order).
    fn inset(&self, i: usize, shift: [f64; 2]) -> [f64; 2] {
        let (v, u, a, c) = (self.v[i], self.u[i], self.a[i], self.crad);
        [
            v[0] + shift[0] + c * (a * u[0] - u[1]),
            v[1] + shift[1] + c * (a * u[1] + u[0]),
        ]
    }

    fn rside(&mut self, n0: usize, n1: usize) {
        let (l, c, u) = (self.l, self.crad, self.u[n1]);
        let s = self.dir * (l[1] * u[0] - l[0] * u[1]) / self.len;
        let t = if !(-FTINY..=FTINY).contains(&s) {
            let co = (1.0 - s * s).sqrt();
            [(co - 1.0) * u[1], (1.0 - co) * u[0], s]
        } else {
            [0.0; 3]
        };
        let ([x0, y0], [x1, y1]) = (self.v[n0], self.v[n1]);
        let (a0, a1) = (self.a[n0], self.a[n1]);
        self.head("polygon", format_args!("{}", n0 + 1));
        self.out.push_str("12\n");
        self.pt(x0 + c * (t[0] - a0 * u[0]), y0 + c * (t[1] - a0 * u[1]), c * (t[2] + 1.0));
        self.pt(
            x0 + l[0] + c * (t[0] - a0 * u[0]),
            y0 + l[1] + c * (t[1] - a0 * u[1]),
            l[2] + c * (t[2] - 1.0),
        );
        self.pt(
            x1 + l[0] + c * (t[0] + a1 * u[0]),
            y1 + l[1] + c * (t[1] + a1 * u[1]),
            l[2] + c * (t[2] - 1.0),
        );
        self.pt(x1 + c * (t[0] + a1 * u[0]), y1 + c * (t[1] + a1 * u[1]), c * (t[2] + 1.0));
        if self.dir * a1 < 0.0 {
            return;
        }
        let [bx, by] = self.inset(n1, [0.0; 2]);
        let [tx, ty] = self.inset(n1, [l[0], l[1]]);
        self.head("cylinder", format_args!("e{}", n0 + 1));
        self.out.push_str("7\n");
        self.pt(bx, by, c);
        self.pt(tx, ty, l[2] - c);
        let _ = writeln!(self.out, "\t{}", g18(self.dir * c));
    }

    /// Edge unit vectors and corner trims (genprism's `compute_rounding`).
    fn rounding(&mut self) -> Result<(), String> {
        let n = self.v.len();
        self.u = Vec::with_capacity(n);
        let mut v0 = self.v[n - 1];
        for &v1 in &self.v {
            let d = [v0[0] - v1[0], v0[1] - v1[1]];
            let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if l <= FTINY {
                return Err("degenerate side in prism".into());
            }
            self.u.push([d[0] / l, d[1] / l]);
            v0 = v1;
        }
        self.a = vec![0.0; n];
        let mut v1 = self.u[0];
        for i in (0..n).rev() {
            let v0 = self.u[i];
            let l = v0[0] * v1[0] + v0[1] * v1[1];
            if 1.0 + l <= FTINY {
                return Err("overlapping sides in prism".into());
            }
            if 1.0 - l > 0.0 {
                let a = ((1.0 - l) / (1.0 + l)).sqrt();
                self.a[i] = if v1[0] * v0[1] - v1[1] * v0[0] < 0.0 { -a } else { a };
            }
            v1 = v0;
        }
        Ok(())
    }

    fn ends(&mut self) {
        let n = self.v.len();
        self.head("polygon", format_args!("b"));
        let _ = writeln!(self.out, "{}", 3 * n);
        for i in 0..n {
            let [x, y] = self.v[i];
            self.pt(x, y, 0.0);
        }
        self.head("polygon", format_args!("t"));
        let _ = writeln!(self.out, "{}", 3 * n);
        let l = self.l;
        for i in (0..n).rev() {
            let [x, y] = self.v[i];
            self.pt(x + l[0], y + l[1], l[2]);
        }
    }

    fn rounded_ends(&mut self) {
        let n = self.v.len();
        let (l, c) = (self.l, self.crad);
        self.head("polygon", format_args!("b"));
        let _ = writeln!(self.out, "{}", 3 * n);
        for i in 0..n {
            let [x, y] = self.inset(i, [0.0; 2]);
            self.pt(x, y, 0.0);
        }
        self.head("polygon", format_args!("t"));
        let _ = writeln!(self.out, "{}", 3 * n);
        for i in (0..n).rev() {
            let [x, y] = self.inset(i, [l[0], l[1]]);
            self.pt(x, y, l[2]);
        }
        for (end, shift, z) in [("b", [0.0, 0.0], c), ("t", [l[0], l[1]], l[2] - c)] {
            let at = |p: [f64; 2]| [p[0], p[1], z];
            let mut c0 = at(self.inset(n - 1, shift));
            for i in 0..n {
                let c1 = at(self.inset(i, shift));
                if self.dir * self.a[i] > 0.0 {
                    self.head("sphere", format_args!("{end}c{}", i + 1));
                    let _ = writeln!(
                        self.out,
                        "4 {} {} {} {}",
                        g18(c1[0]),
                        g18(c1[1]),
                        g18(c1[2]),
                        g18(self.dir * c)
                    );
                }
                self.head("cylinder", format_args!("{end}e{}", i + 1));
                self.out.push_str("7\n");
                self.pt(c0[0], c0[1], c0[2]);
                self.pt(c1[0], c1[1], c1[2]);
                let _ = writeln!(self.out, "\t{}", g18(self.dir * c));
                c0 = c1;
            }
        }
    }
}

/// Reads vertex pairs as `fscanf("%lf %lf")` does, stopping at the first
/// word that is not a number.
fn read_vertices(path: &std::path::Path) -> Result<Vec<[f64; 2]>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot open: {e}", path.display()))?;
    let nums: Vec<f64> = text.split_whitespace().map_while(|w| w.parse().ok()).collect();
    if nums.len() / 2 > MAXVERT {
        return Err(format!("{}: too many vertices", path.display()));
    }
    Ok(nums.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
}

/// Runs genprism (`words[0]` is the program name) and returns its output.
pub fn genprism(words: &[String], env: &Env) -> Result<String, String> {
    if words.len() < 4 {
        return Err(USAGE.into());
    }
    let num = |s: &String| number(s, USAGE);
    let src = words[3].as_str();
    let (v, mut an) = if src == "-" {
        return Err("reading vertices from standard input is not supported".into());
    } else if src.starts_with(|c: char| c.is_ascii_digit()) {
        let n: usize = src.parse().map_err(|_| format!("'{src}' is not a vertex count; {USAGE}"))?;
        if n > MAXVERT {
            return Err("too many vertices".into());
        }
        if words.len() < 4 + 2 * n {
            return Err(format!("{n} vertices need {} numbers; {USAGE}", 2 * n));
        }
        let v = (0..n)
            .map(|i| Ok([num(&words[4 + 2 * i])?, num(&words[5 + 2 * i])?]))
            .collect::<Result<Vec<_>, String>>()?;
        (v, 4 + 2 * n)
    } else {
        (read_vertices(&env.dir.join(src))?, 4)
    };
    if v.len() < 3 {
        return Err("not enough vertices".into());
    }
    let mut p = Prism {
        out: header(words),
        mat: &words[1],
        name: &words[2],
        v,
        l: [0.0, 0.0, 1.0],
        dir: 1.0,
        len: 1.0,
        crad: 0.0,
        u: Vec::new(),
        a: Vec::new(),
    };
    let (mut ends, mut complete) = (true, false);
    let arg = |o: &str, i: usize| words.get(i).ok_or_else(|| format!("'{o}' needs more arguments; {USAGE}"));
    while an < words.len() {
        let o = words[an].as_str();
        if !o.starts_with('-') {
            return Err(format!("unexpected '{o}'; {USAGE}"));
        }
        match o.as_bytes().get(1) {
            Some(b'l') => {
                for k in 0..3 {
                    p.l[k] = num(arg(o, an + 1 + k)?)?;
                }
                an += 3;
                p.dir = if p.l[2] < -FTINY {
                    -1.0
                } else if p.l[2] > FTINY {
                    1.0
                } else {
                    return Err("illegal extrusion vector".into());
                };
                p.len = (p.l[0] * p.l[0] + p.l[1] * p.l[1] + p.l[2] * p.l[2]).sqrt();
            }
            Some(b'r') => {
                p.crad = num(arg(o, an + 1)?)?;
                an += 1;
            }
            Some(b'e') => ends = !ends,
            Some(b'c') => complete = !complete,
            _ => return Err(format!("unknown option '{o}'; {USAGE}")),
        }
        an += 1;
    }
    let round = p.crad > FTINY;
    if round {
        if p.crad > p.dir * p.l[2] {
            return Err("rounding greater than height".into());
        }
        p.crad *= p.dir;
        p.rounding()?;
        if ends {
            p.rounded_ends();
        }
    } else if ends {
        p.ends();
    }
    let n = p.v.len();
    let last = if complete { n - 1 } else { n };
    for i in 0..last {
        let j = (i + 1) % n;
        if round {
            p.rside(i, j);
        } else {
            p.side(i, j);
        }
    }
    Ok(p.out)
}
