//! Radiance's N-dimensional data files (`.dat`), as `getdata` and
//! `datavalue` in Radiance's src/common/data.c read and interpolate them:
//! the data behind `brightdata`, `colordata`, `specfile`, `specdata` (and
//! `texdata`, `mixdata`). Pictures become the same arrays (`picture.rs`).
//!
//! # Format
//! White-space separated words; a `#` at the start of a word comments out
//! the rest of its line. First the number of dimensions N (1 to 6), then
//! per axis either `begin end n` (n ≥ 2 evenly spaced points, `begin` ≠
//! `end`) or `0 0 n p1 … pn` (n explicit points, monotonic), then the
//! product of the n's values, the last axis changing fastest. Numbers are
//! stored as 32-bit floats, as Radiance does. Words after the last value
//! are ignored (so does Radiance).
//!
//! # Interpolation (`datavalue`)
//! Multilinear between the two neighbouring points of each axis. Outside
//! an axis the last interval is extended linearly for one more interval,
//! and beyond that the value tapers off harmonically to zero (Radiance's
//! coefficients `c0 = 1/(i-1-x)`, `c1 = -2 c0` past the end). A branch
//! whose accumulated weight is within 1e-6 of zero is skipped, as in
//! data.c. Evenly spaced axes find their interval by truncation, explicit
//! ones by Radiance's bisection.
//!
//! Files are found as Radiance finds them: [`find_on_raypath`].

use crate::scene::cal::find_on_raypath;
use std::path::{Path, PathBuf};

/// Radiance's `MAXDDIM`.
pub const MAX_DIMS: usize = 6;
/// Radiance's `FTINY` (double precision build).
const FTINY: f64 = 1e-6;

/// Errors reading data, pictures, fonts and text files.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// Something wrong at a line of a text file.
    #[error("{file}:{line}: {msg}")]
    At { file: String, line: usize, msg: String },
    /// Something wrong with a file as a whole (a binary picture, a count).
    #[error("{file}: {msg}")]
    File { file: String, msg: String },
    /// The file is not on RAYPATH nor beside the scene.
    #[error("{0}")]
    NotFound(String),
}

impl DataError {
    fn io(path: &Path, e: std::io::Error) -> DataError {
        DataError::File { file: path.display().to_string(), msg: format!("cannot read: {e}") }
    }
}

/// Finds `name` on RAYPATH (then beside the scene), naming `what` (e.g.
/// "data file") when it is nowhere.
pub(crate) fn locate(name: &str, scene_dir: Option<&Path>, what: &str) -> Result<PathBuf, DataError> {
    find_on_raypath(name, scene_dir).map_err(|e| match e {
        crate::scene::cal::CalError::NotFound { looked, .. } => {
            DataError::NotFound(format!("cannot find {what} \"{name}\" (looked in {looked})"))
        }
        other => DataError::NotFound(other.to_string()),
    })
}

/// One axis: `ne` points from `org` over `siz`, or explicit `points`.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// First coordinate.
    pub org: f32,
    /// Last coordinate minus the first (negative for decreasing axes).
    pub siz: f32,
    /// Number of points (at least 2).
    pub ne: usize,
    /// Explicit coordinates, or `None` for evenly spaced points.
    pub points: Option<Vec<f32>>,
}

impl Axis {
    /// An evenly spaced axis.
    pub fn even(org: f32, siz: f32, ne: usize) -> Axis {
        Axis { org, siz, ne, points: None }
    }

    /// The interval index `i` (0 ..= ne-2) and the fractional index `x` of
    /// coordinate `t`, as data.c computes them.
    fn locate(&self, t: f64) -> (usize, f64) {
        let last = self.ne as i64 - 2;
        match &self.points {
            None => {
                let x = (t - self.org as f64) / self.siz as f64 * (self.ne - 1) as f64;
                // C's (int) truncation toward zero, then the clamp.
                let i = (x as i64).clamp(0, last);
                (i as usize, x)
            }
            Some(p) => {
                let (mut lower, mut upper) = if self.siz > 0.0 { (0usize, self.ne) } else { (self.ne, 0usize) };
                let mut i;
                loop {
                    i = (lower + upper) >> 1;
                    if t >= p[i] as f64 {
                        lower = i;
                    } else {
                        upper = i;
                    }
                    if i == (lower + upper) >> 1 {
                        break;
                    }
                }
                let i = (i as i64).min(last) as usize;
                let x = i as f64 + (t - p[i] as f64) / (p[i + 1] as f64 - p[i] as f64);
                (i, x)
            }
        }
    }
}

/// The weights of points `i` and `i + 1` for fractional index `x`.
fn weights(i: usize, x: f64) -> (f64, f64) {
    let fi = i as f64;
    if x > fi + 2.0 {
        let c0 = 1.0 / (fi - 1.0 - x);
        (c0, -2.0 * c0)
    } else if x < fi - 1.0 {
        let c1 = 1.0 / (x - fi);
        (-2.0 * c1, c1)
    } else {
        (fi + 1.0 - x, x - fi)
    }
}

/// An N-dimensional array of values on a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct DataArray {
    name: String,
    axes: Vec<Axis>,
    /// `strides[k]`: how far apart neighbours along axis k are in `values`.
    strides: Vec<usize>,
    values: Vec<f32>,
}

impl DataArray {
    /// An array from its parts; `values.len()` must be the product of the
    /// axes' counts (checked).
    pub fn new(name: &str, axes: Vec<Axis>, values: Vec<f32>) -> Result<DataArray, DataError> {
        let bad = |msg: String| DataError::File { file: name.to_string(), msg };
        if axes.is_empty() || axes.len() > MAX_DIMS {
            return Err(bad(format!("{} dimensions (expected 1 to {MAX_DIMS})", axes.len())));
        }
        if let Some(a) = axes.iter().find(|a| a.ne < 2 || a.points.as_ref().is_some_and(|p| p.len() != a.ne)) {
            return Err(bad(format!("an axis of {} points (expected at least 2)", a.ne)));
        }
        let mut strides = vec![1usize; axes.len()];
        for k in (0..axes.len() - 1).rev() {
            strides[k] = strides[k + 1] * axes[k + 1].ne;
        }
        let n = strides[0] * axes[0].ne;
        if values.len() != n {
            return Err(bad(format!("expected {n} values, found {}", values.len())));
        }
        Ok(DataArray { name: name.to_string(), axes, strides, values })
    }

    /// Reads data file `name`, found on RAYPATH or beside the scene.
    pub fn read(name: &str, scene_dir: Option<&Path>) -> Result<DataArray, DataError> {
        let path = locate(name, scene_dir, "data file")?;
        DataArray::read_path(&path)
    }

    /// Reads a data file at `path`.
    pub fn read_path(path: &Path) -> Result<DataArray, DataError> {
        let text = std::fs::read(path).map_err(|e| DataError::io(path, e))?;
        DataArray::parse(&text, &path.display().to_string())
    }

    /// Parses the text of a data file; `name` is used in errors.
    pub fn parse(text: &[u8], name: &str) -> Result<DataArray, DataError> {
        let mut w = Words::new(text, name);
        let nd = w.int("the number of dimensions")?;
        if !(1..=MAX_DIMS as i64).contains(&nd) {
            return Err(w.error(format!("{nd} dimensions (expected 1 to {MAX_DIMS})")));
        }
        let mut axes = Vec::with_capacity(nd as usize);
        let mut total = 1usize;
        for k in 0..nd as usize {
            let what = |s: &str| format!("the {s} of axis {}", k + 1);
            let org = w.float(&what("beginning"))?;
            let end = w.float(&what("end"))?;
            let ne = w.int(&what("number of points"))?;
            if ne < 2 {
                return Err(w.error(format!("axis {} has {ne} points (expected at least 2)", k + 1)));
            }
            let ne = ne as usize;
            total = total.checked_mul(ne).filter(|&t| t <= 1 << 31).ok_or_else(|| w.error("more than 2^31 values".into()))?;
            let siz = end - org;
            if siz != 0.0 {
                axes.push(Axis::even(org, siz, ne));
                continue;
            }
            let mut p = Vec::with_capacity(ne);
            for j in 0..ne {
                p.push(w.float(&format!("point {} of {ne} of axis {}", j + 1, k + 1))?);
            }
            if p.windows(3).any(|q| (q[0] < q[1]) != (q[1] < q[2])) {
                return Err(w.error(format!("the points of axis {} are not monotonic", k + 1)));
            }
            let (org, siz) = (p[0], p[ne - 1] - p[0]);
            axes.push(Axis { org, siz, ne, points: Some(p) });
        }
        let mut values = Vec::with_capacity(total);
        for _ in 0..total {
            match w.next_word()? {
                Some(word) => values.push(w.parse_float(word, "a data value")?),
                None => {
                    return Err(w.error(format!("expected {total} values, found {}", values.len())));
                }
            }
        }
        DataArray::new(name, axes, values)
    }

    /// The file name given when reading.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of dimensions.
    pub fn dims(&self) -> usize {
        self.axes.len()
    }

    /// The axes, first (slowest) to last.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// The values, last axis fastest.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// An error unless the array has `n` dimensions; `who` names what
    /// needs them (e.g. "brightdata 'floor' with 2 coordinates").
    pub fn expect_dims(&self, n: usize, who: &str) -> Result<(), DataError> {
        if self.dims() == n {
            return Ok(());
        }
        Err(DataError::File {
            file: self.name.clone(),
            msg: format!("has {} dimensions but {who} needs {n}", self.dims()),
        })
    }

    /// Radiance's `datavalue`: the interpolated value at `pt`, one
    /// coordinate per dimension (the caller checks the count once with
    /// [`DataArray::expect_dims`]; extra coordinates are ignored).
    pub fn value(&self, pt: &[f64]) -> f64 {
        debug_assert!(pt.len() >= self.dims());
        self.interp(0, 0, pt, 1.0, None)
    }

    /// Radiance's `datavector`: the values along the last axis, each
    /// interpolated at `pt` in the other axes, added to `out` (which has
    /// one entry per point of the last axis and should start at zero;
    /// floats, as Radiance accumulates them). Needs at least 2 dimensions.
    pub fn vector(&self, pt: &[f64], out: &mut [f32]) {
        debug_assert!(self.dims() >= 2 && out.len() == self.axes[self.dims() - 1].ne);
        self.interp(0, 0, pt, 1.0, Some(out));
    }

    /// data.c's `data_interp` over axes `d..`, starting at `base`.
    fn interp(&self, d: usize, base: usize, pt: &[f64], coef: f64, rvec: Option<&mut [f32]>) -> f64 {
        if (-FTINY..=FTINY).contains(&coef) {
            return 0.0;
        }
        let axis = &self.axes[d];
        let (i, x) = axis.locate(pt[d]);
        let (c0, c1) = weights(i, x);
        let (c0, c1) = (c0 * coef, c1 * coef);
        let nd = self.axes.len() - d;
        let stride = self.strides[d];
        let a = base + i * stride;
        match rvec {
            Some(out) if nd == 2 => {
                let v = &self.values;
                for (k, o) in out.iter_mut().enumerate() {
                    *o = (*o as f64 + (c0 * v[a + k] as f64 + c1 * v[a + k + stride] as f64)) as f32;
                }
                0.0
            }
            Some(out) if nd > 1 => {
                let y0 = self.interp(d + 1, a, pt, c0, Some(&mut *out));
                y0 + self.interp(d + 1, a + stride, pt, c1, Some(out))
            }
            None if nd > 1 => self.interp(d + 1, a, pt, c0, None) + self.interp(d + 1, a + stride, pt, c1, None),
            _ => c0 * self.values[a] as f64 + c1 * self.values[a + 1] as f64,
        }
    }
}

/// [`DataArray::value`] of a 1-D array given as its axis and values (the
/// vector of [`DataArray::vector`]).
pub fn interp_1d(axis: &Axis, values: &[f32], t: f64) -> f64 {
    let (i, x) = axis.locate(t);
    let (c0, c1) = weights(i, x);
    c0 * values[i] as f64 + c1 * values[i + 1] as f64
}

/// The words of a data or font file, as Radiance's `fgetval` reads them.
pub(crate) struct Words<'a> {
    text: &'a [u8],
    at: usize,
    line: usize,
    /// Line of the last word returned.
    word_line: usize,
    name: &'a str,
}

impl<'a> Words<'a> {
    pub(crate) fn new(text: &'a [u8], name: &'a str) -> Words<'a> {
        Words { text, at: 0, line: 1, word_line: 1, name }
    }

    /// An error at the line of the last word read.
    pub(crate) fn error(&self, msg: String) -> DataError {
        DataError::At { file: self.name.to_string(), line: self.word_line, msg }
    }

    /// The next word, `None` at the end. A `#` starting a word comments
    /// out the rest of the line; a `#` inside a word ends the word.
    pub(crate) fn next_word(&mut self) -> Result<Option<&'a str>, DataError> {
        let t = self.text;
        loop {
            while self.at < t.len() && t[self.at].is_ascii_whitespace() {
                self.line += (t[self.at] == b'\n') as usize;
                self.at += 1;
            }
            if self.at < t.len() && t[self.at] == b'#' {
                while self.at < t.len() && t[self.at] != b'\n' {
                    self.at += 1;
                }
                continue;
            }
            break;
        }
        if self.at >= t.len() {
            // Errors at the end point at the last word.
            return Ok(None);
        }
        let start = self.at;
        while self.at < t.len() && !t[self.at].is_ascii_whitespace() && t[self.at] != b'#' {
            self.at += 1;
        }
        self.word_line = self.line;
        // fgetval's buffer holds 63 characters.
        if self.at - start > 63 {
            return Err(self.error("a word longer than 63 characters".into()));
        }
        std::str::from_utf8(&t[start..self.at])
            .map(Some)
            .map_err(|_| self.error("a word that is not text".into()))
    }

    fn expect(&mut self, what: &str) -> Result<&'a str, DataError> {
        match self.next_word()? {
            Some(w) => Ok(w),
            None => Err(self.error(format!("unexpected end of file, expected {what}"))),
        }
    }

    /// An integer as Radiance's `isint` accepts it.
    pub(crate) fn int(&mut self, what: &str) -> Result<i64, DataError> {
        let w = self.expect(what)?;
        let digits = w.strip_prefix(['+', '-']).unwrap_or(w);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(self.error(format!("expected {what} (an integer), found '{w}'")));
        }
        w.parse::<i64>().map_err(|_| self.error(format!("{what} '{w}' is out of range")))
    }

    /// A number as Radiance's `isflt` accepts it, stored as a float.
    pub(crate) fn float(&mut self, what: &str) -> Result<f32, DataError> {
        let w = self.expect(what)?;
        self.parse_float(w, what)
    }

    fn parse_float(&self, w: &str, what: &str) -> Result<f32, DataError> {
        if !is_flt(w) {
            return Err(self.error(format!("expected {what} (a number), found '{w}'")));
        }
        // atof then a float, as fgetval(…, 'f', …).
        w.parse::<f64>().map(|v| v as f32).map_err(|_| self.error(format!("expected {what} (a number), found '{w}'")))
    }
}

/// Radiance's `isflt`: `[+-]digits[.digits][(e|E)[+-]digits]` with at
/// least one digit before the exponent.
fn is_flt(w: &str) -> bool {
    let b = w.as_bytes();
    let mut k = (b.first().is_some_and(|&c| c == b'+' || c == b'-')) as usize;
    let digits = |k: &mut usize| {
        let s = *k;
        while *k < b.len() && b[*k].is_ascii_digit() {
            *k += 1;
        }
        *k - s
    };
    let mut n = digits(&mut k);
    if k < b.len() && b[k] == b'.' {
        k += 1;
        n += digits(&mut k);
    }
    if n == 0 {
        return false;
    }
    if k < b.len() && (b[k] == b'e' || b[k] == b'E') {
        k += 1;
        k += (k < b.len() && (b[k] == b'+' || b[k] == b'-')) as usize;
        if digits(&mut k) == 0 {
            return false;
        }
    }
    k == b.len()
}

/// The recorded rtrace references of tests/data/pattern_data.
#[cfg(test)]
pub(crate) mod reference {
    use std::path::Path;

    /// (x, y, rtrace's RGB) of each ray of case `name`.
    pub(crate) fn reference(name: &str) -> Vec<(f64, f64, [f64; 3])> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data");
        let read = |ext: &str| std::fs::read_to_string(dir.join(format!("{name}.{ext}"))).unwrap();
        let nums = |l: &str| l.split_whitespace().map(|w| w.parse::<f64>().unwrap()).collect::<Vec<_>>();
        let (rays, out) = (read("rays"), read("out"));
        let v: Vec<_> = rays
            .lines()
            .zip(out.lines())
            .map(|(r, o)| {
                let (r, o) = (nums(r), nums(o));
                (r[0], r[1], [o[0], o[1], o[2]])
            })
            .collect();
        assert_eq!(v.len(), rays.lines().count(), "{name}: one output line a ray");
        v
    }

    /// Within rtrace's printed precision (7 digits) and its float colours.
    pub(crate) fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 2e-6 * y.abs().max(x.abs()) + 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<DataArray, DataError> {
        DataArray::parse(s.as_bytes(), "t.dat")
    }

    #[test]
    fn one_dimension_inside_is_linear() {
        // 0, 10, 20 at x = 0, 1, 2
        let d = parse("1\n0 2 3\n0 10 20\n").unwrap();
        assert_eq!(d.dims(), 1);
        assert!((d.value(&[0.5]) - 5.0).abs() < 1e-12);
        assert!((d.value(&[1.25]) - 12.5).abs() < 1e-12);
        assert_eq!(d.value(&[2.0]), 20.0);
        assert_eq!(d.value(&[0.0]), 0.0);
    }

    #[test]
    fn outside_extends_one_interval_then_tapers() {
        // values 1, 3 at x = 0, 1: slope 2.
        let d = parse("1 0 1 2 1 3").unwrap();
        // One interval beyond each end: linear.
        assert!((d.value(&[1.5]) - 4.0).abs() < 1e-12);
        assert!((d.value(&[2.0]) - 5.0).abs() < 1e-12);
        assert!((d.value(&[-1.0]) - -1.0).abs() < 1e-12);
        // Beyond: x = 3 gives c0 = 1/(0-1-3) = -1/4, c1 = 1/2: -1/4 + 3/2.
        assert!((d.value(&[3.0]) - 1.25).abs() < 1e-12);
        // x = -3: c1 = 1/(-3) , c0 = 2/3: 2/3 - 1.
        assert!((d.value(&[-3.0]) - (2.0 / 3.0 - 1.0)).abs() < 1e-12);
        // Far away it goes to zero.
        assert!(d.value(&[1e9]).abs() < 1e-8);
    }

    #[test]
    fn explicit_points_and_comments() {
        let d = parse("# a comment\n1 # dims\n0 0 3 1 2 4 # points\n10 20 40\n").unwrap();
        assert!((d.value(&[3.0]) - 30.0).abs() < 1e-12);
        assert!((d.value(&[1.5]) - 15.0).abs() < 1e-12);
        // Decreasing points.
        let d = parse("1 0 0 3 4 2 1 40 20 10").unwrap();
        assert!((d.value(&[3.0]) - 30.0).abs() < 1e-12);
        assert!((d.value(&[1.5]) - 15.0).abs() < 1e-12);
    }

    #[test]
    fn two_dimensions_are_bilinear_last_axis_fastest() {
        // f(y, x) = y*10 + x on y in {0,1}, x in {0,1,2}.
        let d = parse("2\n0 1 2\n0 2 3\n0 1 2\n10 11 12\n").unwrap();
        assert!((d.value(&[0.5, 1.5]) - 6.5).abs() < 1e-12);
        let mut v = [0.0f32; 3];
        d.vector(&[0.25, 0.0], &mut v);
        assert!((v[0] - 2.5).abs() < 1e-12 && (v[2] - 4.5).abs() < 1e-12);
    }

    fn pattern_file(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data").join(name)
    }

    #[test]
    fn brightdata_matches_rtrace() {
        // brightdata ramp 4 noop ramp.dat . Px
        let d = DataArray::read_path(&pattern_file("ramp.dat")).unwrap();
        let refs = reference::reference("bright1d");
        assert_eq!(refs.len(), 81);
        for (x, _, want) in refs {
            let v = d.value(&[x]);
            assert!(reference::close([v; 3], want), "ramp at {x}: {v} vs rtrace {want:?}");
        }
        // brightdata down 4 noop down.dat . Px (decreasing explicit points)
        let d = DataArray::read_path(&pattern_file("down.dat")).unwrap();
        for (x, _, want) in reference::reference("brightdown") {
            let v = d.value(&[x]);
            assert!(reference::close([v; 3], want), "down at {x}: {v} vs rtrace {want:?}");
        }
        // brightdata grid 5 f grid.dat scale.cal Py Px, f(v) = A1 * v, A1 = 0.5
        let d = DataArray::read_path(&pattern_file("grid.dat")).unwrap();
        d.expect_dims(2, "grid").unwrap();
        for (x, y, want) in reference::reference("bright2d") {
            let v = 0.5 * d.value(&[y, x]);
            assert!(reference::close([v; 3], want), "grid at ({x}, {y}): {v} vs rtrace {want:?}");
        }
    }

    #[test]
    fn colordata_matches_rtrace() {
        // colordata cd 9 noop noop noop cr.dat cr.dat cb.dat . Px Py
        let r = DataArray::read_path(&pattern_file("cr.dat")).unwrap();
        let b = DataArray::read_path(&pattern_file("cb.dat")).unwrap();
        for (x, y, want) in reference::reference("colordata") {
            let (vr, vb) = (r.value(&[x, y]), b.value(&[x, y]));
            assert!(reference::close([vr, vr, vb], want), "at ({x}, {y}): {vr} {vb} vs rtrace {want:?}");
        }
    }

    #[test]
    fn errors_name_the_file_line_and_what_was_expected() {
        let e = parse("2\n0 1 2\n0 1 2\n1 2 3\n").unwrap_err().to_string();
        assert_eq!(e, "t.dat:4: expected 4 values, found 3");
        let e = parse("1\n0 1 x\n").unwrap_err().to_string();
        assert!(e.starts_with("t.dat:2: expected the number of points of axis 1 (an integer)"), "{e}");
        let e = parse("7\n").unwrap_err().to_string();
        assert_eq!(e, "t.dat:1: 7 dimensions (expected 1 to 6)");
        let e = parse("1\n0 0 3 1 3 2\n1 2 3").unwrap_err().to_string();
        assert_eq!(e, "t.dat:2: the points of axis 1 are not monotonic");
        let e = parse("1 0 1 1 5").unwrap_err().to_string();
        assert!(e.contains("1 points (expected at least 2)"), "{e}");
        let d = parse("1 0 1 2 1 3").unwrap();
        let e = d.expect_dims(2, "brightdata 'b'").unwrap_err().to_string();
        assert_eq!(e, "t.dat: has 1 dimensions but brightdata 'b' needs 2");
    }

    #[test]
    fn numbers_as_radiance_reads_them() {
        for ok in ["1", "-1.5", "+.5", "5.", "1e3", "1.5E-2"] {
            assert!(is_flt(ok), "{ok}");
        }
        for bad in [".", "1e", "e5", "inf", "nan", "1.5x", "--1"] {
            assert!(!is_flt(bad), "{bad}");
        }
    }
}
