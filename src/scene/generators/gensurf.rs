//! Native `!gensurf`: Radiance's `gensurf` (src/gen/gensurf.c), text for
//! text.
//!
//! ```text
//! gensurf material name 'x(s,t)' 'y(s,t)' 'z(s,t)' m n [-e expr] [-f file] [-s] [-i]
//! gensurf material name 'x(s,t)' 'y(s,t)' zfile m n ...
//! gensurf material name xyzfile xyzfile xyzfile m n ...
//! ```
//!
//! A parametric surface over s, t in [0, 1], cut into m by n squares, each
//! put out as one polygon `name.<k>` when flat or as two triangles
//! (squares or triangles with a zero-area half lose it). If `valid(s,t)`
//! is defined, points where it is not positive are left out. The normal
//! follows the right-hand rule on (s, t); `-i` reverses it. `-s` smooths:
//! each polygon gets a `texfunc Phong` with `surf.cal`'s bilinear normal
//! interpolation (vertex normals from central differences). With a data
//! file for z (or the same file named three times, for x, y, z triplets)
//! the values are read from it, (m+1)(n+1) of them, or m·n without border,
//! and interpolated bilinearly. `-o` (Wavefront output) is refused: it
//! is not a scene.

use super::{cal_options, compile, count, g18, header, spline_builtins, Builtin, CalSource, Env, Functions};
use crate::scene::cal::NativeFn;
use std::fmt::Write;
use std::sync::{Arc, OnceLock};

const USAGE: &str = "usage: gensurf material name x(s,t) y(s,t) z(s,t) m n [-s][-e expr][-f file][-i]";
const NAMES: [&str; 3] = ["X`SYS", "Y`SYS", "Z`SYS"];
const VNAME: &str = "valid";
const FTINY: f64 = 1e-6;

type V3 = [f64; 3];

/// Values read from a data file: (m+1)·(n+1) with border, or m·n without,
/// s varying fastest.
#[derive(Debug)]
struct Data {
    border: bool,
    triplets: bool,
    m: usize,
    n: usize,
    v: Vec<f64>,
}

impl Data {
    fn load(path: &std::path::Path, m: usize, n: usize, triplets: bool) -> Result<Data, String> {
        let shown = path.display();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{shown}: cannot open: {e}"))?;
        let k = if triplets { 3 } else { 1 };
        let v = text
            .split_whitespace()
            .map(|w| w.parse::<f64>().map_err(|_| format!("{shown}: garbled data value: {w}")))
            .collect::<Result<Vec<_>, _>>()?;
        let (border, m, n) = if v.len() == (m + 1) * (n + 1) * k {
            (true, m + 1, n + 1)
        } else if v.len() == m * n * k {
            (false, m, n)
        } else {
            return Err(format!("{shown}: bad number of data points"));
        };
        if m < 2 || n < 2 {
            return Err(format!("{shown}: bad number of data points"));
        }
        Ok(Data { border, triplets, m, n, v })
    }

    /// gensurf's `l_dataval` for coordinate `axis` (0 x, 1 y, 2 z).
    fn value(&self, axis: usize, a: &[f64]) -> f64 {
        let (mut u, mut v) = (a[0], a[1]);
        if self.border {
            u *= (self.m - 1) as f64;
            v *= (self.n - 1) as f64;
        } else {
            u = u * self.m as f64 - 0.5;
            v = v * self.n as f64 - 0.5;
        }
        // C truncates toward zero, then clamps.
        let i = (u as i64).clamp(0, self.m as i64 - 2) as usize;
        let j = (v as i64).clamp(0, self.n as i64 - 2) as usize;
        let (k, off) = if self.triplets { (3, axis) } else { (1, 0) };
        let at = |row: usize, col: usize| self.v[k * (row * self.m + col) + off];
        let (d00, d01, d10, d11) = (at(j, i), at(j, i + 1), at(j + 1, i), at(j + 1, i + 1));
        let (fi, fj) = (i as f64, j as f64);
        (fj + 1. - v) * ((fi + 1. - u) * d00 + (u - fi) * d01) + (v - fj) * ((fi + 1. - u) * d10 + (u - fi) * d11)
    }
}

/// Runs gensurf (`words[0]` is the program name) and returns its output.
pub fn gensurf(words: &[String], env: &Env) -> Result<String, String> {
    if words.len() < 8 {
        return Err(USAGE.into());
    }
    let (mut smooth, mut rev, mut obj) = (false, false, false);
    let mut sources = cal_options(&words[8..], env, USAGE, &mut |o| match o {
        "-s" => {
            smooth = true;
            true
        }
        "-i" => {
            rev = true;
            true
        }
        "-o" => {
            obj = true;
            true
        }
        _ => false,
    })?;
    if obj {
        return Err("-o writes Wavefront .OBJ, not a scene; leave it out".into());
    }
    let zarg = &words[5];
    let file = (zarg != "-" && env.dir.join(zarg).is_file()).then(|| env.dir.join(zarg));
    if zarg == "-" {
        return Err("reading data from standard input is not supported".into());
    }
    let all3 = file.is_some() && words[3] == *zarg && words[4] == *zarg;
    let define = |sources: &mut Vec<CalSource>, k: usize| {
        sources.push(CalSource::Text(format!("{}(s,t)={};", NAMES[k], words[3 + k])));
    };
    for k in 0..if file.is_some() { 2 } else { 3 } {
        if !all3 {
            define(&mut sources, k);
        }
    }
    // The counts are needed to read the data, and the data to compile: the
    // data functions look the values up once loaded.
    let loaded = Arc::new(OnceLock::<Data>::new());
    let data_fn = |axis: usize| -> NativeFn {
        let cell = loaded.clone();
        Arc::new(move |a: &[f64]| cell.get().map_or(0.0, |d| d.value(axis, a)))
    };
    let mut builtins: Vec<Builtin> = spline_builtins().into();
    if file.is_some() {
        builtins.push(Builtin { name: NAMES[2], nargs: 2, f: data_fn(2) });
        if all3 {
            builtins.push(Builtin { name: NAMES[0], nargs: 2, f: data_fn(0) });
            builtins.push(Builtin { name: NAMES[1], nargs: 2, f: data_fn(1) });
        }
    }
    let f = compile(env, &sources, &builtins)?;
    let m = count(&*f, &words[6], USAGE)?;
    let n = count(&*f, &words[7], USAGE)?;
    if let Some(path) = &file {
        let d = Data::load(path, m, n, all3)?;
        let _ = loaded.set(d);
    }
    surface(words, &*f, m, n, smooth, rev)
}

/// One sample of the surface.
#[derive(Clone, Copy, Default)]
struct Point {
    valid: bool,
    p: V3,
    /// Averaged normal (smoothing only).
    n: V3,
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a + f·b`, as Radiance's `fvsum`.
fn sum(a: V3, b: V3, f: f64) -> V3 {
    [a[0] + f * b[0], a[1] + f * b[1], a[2] + f * b[2]]
}

/// Radiance's `normalize` (first-order near unit length); returns the
/// vector and whether it was not zero.
fn normalize(v: V3) -> (V3, bool) {
    let d = dot(v, v);
    if d == 0.0 {
        return (v, false);
    }
    let s = if (1.0 - FTINY..=1.0 + FTINY).contains(&d) { 2.0 - (0.5 + 0.5 * d) } else { 1.0 / d.sqrt() };
    ([v[0] * s, v[1] * s, v[2] * s], true)
}

/// Radiance's `invmat4`: Gauss-Jordan with partial pivoting; `None` when
/// a pivot is at most FTINY.
fn invert4(mut m: [[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for i in 0..4 {
        let mut best = FTINY;
        let mut piv = None;
        for (k, row) in m.iter().enumerate().skip(i) {
            if row[i].abs() > best {
                best = row[i].abs();
                piv = Some(k);
            }
        }
        let j = piv?;
        m.swap(i, j);
        inv.swap(i, j);
        let d = m[i][i];
        for k in 0..4 {
            m[i][k] /= d;
            inv[i][k] /= d;
        }
        for j in 0..4 {
            if j != i {
                let t = m[j][i];
                for k in 0..4 {
                    m[j][k] -= m[i][k] * t;
                    inv[j][k] -= inv[i][k] * t;
                }
            }
        }
    }
    Some(inv)
}

struct Surf<'a> {
    f: &'a dyn Functions,
    n: usize,
    smooth: bool,
    rev: bool,
    check_valid: bool,
    out: String,
    mat: &'a str,
    name: &'a str,
    nout: usize,
}

impl Surf<'_> {
    /// Row at s: points j = -1 ..= n+1 when smoothing (index j+1), else 0 ..= n.
    fn row(&self, s: f64, row: &mut [Point]) -> Result<(), String> {
        let (lo, hi) = if self.smooth {
            (-1, self.n as i64 + 1)
        } else {
            if !(-FTINY..=1.0 + FTINY).contains(&s) {
                return Ok(());
            }
            (0, self.n as i64)
        };
        for j in lo..=hi {
            let st = [s, j as f64 / self.n as f64];
            let pt = &mut row[(j + 1) as usize];
            if self.check_valid && self.f.call(VNAME, &st)? <= 0.0 {
                // The normal is left from the buffer's last row, as in
                // gensurf, where the interpolation still reads it.
                pt.valid = false;
                pt.p = [0.0; 3];
            } else {
                pt.valid = true;
                for (k, name) in NAMES.iter().enumerate() {
                    pt.p[k] = self.f.call(name, &st)?;
                }
            }
        }
        Ok(())
    }

    /// Vertex normals of row r1 from its neighbours (gensurf's `compnorms`).
    fn normals(&self, r0: &[Point], r1: &mut [Point], r2: &[Point]) {
        if !self.smooth {
            return;
        }
        for c in 1..=self.n + 1 {
            if !r1[c].valid {
                continue;
            }
            let v1 = match (r0[c].valid, r2[c].valid) {
                (false, false) => {
                    r1[c].n = [0.0; 3];
                    continue;
                }
                (false, true) => sum(r2[c].p, r1[c].p, -1.0),
                (true, false) => sum(r1[c].p, r0[c].p, -1.0),
                (true, true) => sum(r2[c].p, r0[c].p, -1.0),
            };
            let v2 = match (r1[c - 1].valid, r1[c + 1].valid) {
                (false, false) => {
                    r1[c].n = [0.0; 3];
                    continue;
                }
                (false, true) => sum(r1[c + 1].p, r1[c].p, -1.0),
                (true, false) => sum(r1[c].p, r1[c - 1].p, -1.0),
                (true, true) => sum(r1[c + 1].p, r1[c - 1].p, -1.0),
            };
            let n = if self.rev { cross(v2, v1) } else { cross(v1, v2) };
            r1[c].n = normalize(n).0;
        }
    }

    /// Normal interpolation over a square (gensurf's `norminterp`): the
    /// dominant axis and the 4×3 matrix, or `None`.
    fn interp(&self, p: [&Point; 4]) -> Option<(usize, [V3; 4])> {
        if !self.smooth {
            return None;
        }
        let v = p.iter().fold([0.0; 3], |acc, q| sum(acc, q.n, 1.0));
        let ax = if v[0].abs() > v[1].abs() { 0 } else { 1 };
        let ax = if v[ax].abs() > v[2].abs() { ax } else { 2 };
        let (u, w) = ((ax + 1) % 3, (ax + 2) % 3);
        let eq = p.map(|q| [q.p[u] * q.p[w], q.p[u], q.p[w], 1.0]);
        let inv = invert4(eq)?;
        let mut res = [[0.0; 3]; 4];
        for (j, r) in res.iter_mut().enumerate() {
            for (i, x) in r.iter_mut().enumerate() {
                *x = inv[j][0] * p[0].n[i] + inv[j][1] * p[1].n[i] + inv[j][2] * p[2].n[i] + inv[j][3] * p[3].n[i];
            }
        }
        Some((ax, res))
    }

    fn vec(&mut self, v: V3) {
        let _ = writeln!(self.out, "{} {} {}", g18(v[0]), g18(v[1]), g18(v[2]));
    }

    /// One polygon, led by its Phong texfunc when smoothing; `last` is the
    /// matrix's constant row with the face normal taken off.
    fn polygon(&mut self, interp: &Option<(usize, [V3; 4])>, last: impl Fn(V3) -> V3, pts: &[V3]) {
        let _ = write!(self.out, "\n{} ", self.mat);
        if let Some((ax, m)) = interp {
            let _ = write!(self.out, "texfunc Phong\n4 surf_dx surf_dy surf_dz surf.cal\n0\n13\t{ax}\n");
            for r in &m[..3] {
                self.vec(*r);
            }
            self.vec(last(m[3]));
            self.out.push_str("\nPhong ");
        }
        self.nout += 1;
        let _ = write!(self.out, "polygon {}.{}\n0\n0\n{}\n", self.name, self.nout, 3 * pts.len());
        for p in pts {
            self.vec(*p);
        }
    }

    /// gensurf's `putsquare`.
    fn square(&mut self, p0: &Point, p1: &Point, p2: &Point, p3: &Point) {
        let (p1, p2) = if self.rev { (p2, p1) } else { (p1, p2) };
        let face = |ok: bool, a: V3, b: V3| {
            let (n, nonzero) = if ok { normalize(cross(a, b)) } else { ([0.0; 3], false) };
            nonzero.then_some(n)
        };
        let vc1 = face(p0.valid && p1.valid && p2.valid, sub(p1.p, p0.p), sub(p2.p, p0.p));
        let vc2 = face(p1.valid && p2.valid && p3.valid, sub(p2.p, p3.p), sub(p1.p, p3.p));
        if vc1.is_none() && vc2.is_none() {
            return;
        }
        let interp = self.interp([p0, p1, p2, p3]);
        if let (Some(a), Some(b)) = (vc1, vc2) {
            if dot(a, b) >= 1.0 - FTINY * FTINY {
                self.polygon(&interp, |r| sum(sum(r, a, -0.5), b, -0.5), &[p0.p, p1.p, p3.p, p2.p]);
                return;
            }
        }
        if let Some(a) = vc1 {
            self.polygon(&interp, |r| sum(r, a, -1.0), &[p0.p, p1.p, p2.p]);
        }
        if let Some(b) = vc2 {
            self.polygon(&interp, |r| sum(r, b, -1.0), &[p2.p, p1.p, p3.p]);
        }
    }
}

/// The surface from the compiled `X`SYS(s,t)`, `Y`SYS`, `Z`SYS` (and
/// `valid` if defined), m by n squares.
fn surface(
    words: &[String],
    f: &dyn Functions,
    m: usize,
    n: usize,
    smooth: bool,
    rev: bool,
) -> Result<String, String> {
    let mut sf = Surf {
        f,
        n,
        smooth,
        rev,
        check_valid: f.arity(VNAME) == Some(2),
        out: header(words),
        mat: &words[1],
        name: &words[2],
        nout: 0,
    };
    let mut rows = [vec![Point::default(); n + 3], vec![Point::default(); n + 3], vec![Point::default(); n + 3]];
    let mf = m as f64;
    for (k, r) in rows.iter_mut().enumerate() {
        sf.row((k as f64 - 1.0) / mf, r)?;
    }
    let [r0, r1, r2] = &mut rows;
    sf.normals(r0, r1, r2);
    for i in 0..m {
        rows.rotate_left(1);
        sf.row((i + 2) as f64 / mf, &mut rows[2])?;
        let [r0, r1, r2] = &mut rows;
        sf.normals(r0, r1, r2);
        for j in 1..=n {
            let (a0, a1, b0, b1) = (&r0[j], &r0[j + 1], &r1[j], &r1[j + 1]);
            let mut orient = (j - 1) & 1 == 1;
            if !(a0.valid && b1.valid) {
                orient = true;
            } else if !(b0.valid && a1.valid) {
                orient = false;
            }
            if orient {
                sf.square(a0, b0, a1, b1);
            } else {
                sf.square(b0, b1, a0, a1);
            }
        }
    }
    Ok(sf.out)
}
