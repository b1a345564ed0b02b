//! Radiance views: the `-vt -vp -vd -vu -vh -vv -vo -va -vs -vl -vf` options,
//! `.vf` view files, and the `VIEW=` line written into picture headers.
//!
//! Parameters (Radiance's meanings and defaults, `-vtv -vp 0 0 0 -vd 0 1 0
//! -vu 0 0 1 -vh 45 -vv 45 -vo 0 -va 0 -vs 0 -vl 0`):
//! - `-vt{v,l,a,h,c,s}`: perspective, parallel, angular fisheye,
//!   hemispherical fisheye, cylindrical panorama, planisphere (stereographic).
//! - `-vp x y z` eye point, `-vd x y z` view direction (any length),
//!   `-vu x y z` up vector (must not be parallel to `-vd`).
//! - `-vh`, `-vv`: horizontal and vertical view size, degrees (scene units
//!   for parallel views).
//! - `-vo`, `-va`: fore and aft clipping distances (0 = no aft clipping).
//! - `-vs`, `-vl`: view shift and lift, in image widths and heights.
//! - `-vf file`: read options from a view file. A `.vf` file holds options
//!   over any number of lines, each line optionally starting with a program
//!   name (`rview`, `rpict`, `rvu`, `VIEW=`, ...), `#` starting a comment.
//!   A nested `-vf` is relative to the including file. A Radiance picture
//!   (`#?RADIANCE` header) is also accepted: its `VIEW=` lines are used.
//!
//! Unlike Radiance, which skips words it does not understand, an unknown
//! option in a view file is an error, so that a typo such as `-vh45` is
//! reported instead of silently ignored.

use glam::DVec3;
use std::path::{Path, PathBuf};

/// Radiance's `FTINY`: tolerance of its view checks.
const FTINY: f64 = 1e-6;

/// The projection of a view (`-vt` letter in the comments).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewType {
    /// `v`
    Perspective,
    /// `l`
    Parallel,
    /// `a`
    Angular,
    /// `h`
    Hemispherical,
    /// `c`
    Cylindrical,
    /// `s`
    Planisphere,
}

impl ViewType {
    /// The `-vt` letter.
    pub fn letter(self) -> char {
        match self {
            ViewType::Perspective => 'v',
            ViewType::Parallel => 'l',
            ViewType::Angular => 'a',
            ViewType::Hemispherical => 'h',
            ViewType::Cylindrical => 'c',
            ViewType::Planisphere => 's',
        }
    }

    pub fn from_letter(c: char) -> Option<ViewType> {
        Some(match c {
            'v' => ViewType::Perspective,
            'l' => ViewType::Parallel,
            'a' => ViewType::Angular,
            'h' => ViewType::Hemispherical,
            'c' => ViewType::Cylindrical,
            's' => ViewType::Planisphere,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            ViewType::Perspective => "perspective",
            ViewType::Parallel => "parallel",
            ViewType::Angular => "angular fisheye",
            ViewType::Hemispherical => "hemispherical fisheye",
            ViewType::Cylindrical => "cylindrical panorama",
            ViewType::Planisphere => "planisphere",
        }
    }
}

/// A bad view option or an impossible view.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViewError {
    /// A malformed option; `at` is `file:line` or the command-line origin.
    #[error("{at}: {msg}")]
    Syntax { at: String, msg: String },
    /// Options that parse but describe no view (Radiance's `setview` checks).
    #[error("invalid view: {0}")]
    Invalid(String),
}

/// A Radiance view. `vd` is kept as given (its length is Radiance's view
/// distance, printed back by [`View::to_radiance`]).
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub vtype: ViewType,
    pub vp: DVec3,
    pub vd: DVec3,
    pub vu: DVec3,
    pub vh: f64,
    pub vv: f64,
    pub vo: f64,
    pub va: f64,
    pub vs: f64,
    pub vl: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            vtype: ViewType::Perspective,
            vp: DVec3::ZERO,
            vd: DVec3::Y,
            vu: DVec3::Z,
            vh: 45.0,
            vv: 45.0,
            vo: 0.0,
            va: 0.0,
            vs: 0.0,
            vl: 0.0,
        }
    }
}

const OPTIONS_HINT: &str = "-vt[vlahcs], -vp, -vd, -vu, -vh, -vv, -vo, -va, -vs, -vl or -vf";

impl View {
    /// Reads a view file (or a Radiance picture's `VIEW=` header) on top of
    /// the default view. The result is not validated, so that later options
    /// can still complete it; call [`View::validate`] when done.
    pub fn from_file(path: &Path) -> Result<View, ViewError> {
        let mut v = View::default();
        v.include(path, &path.display().to_string(), &mut Vec::new())?;
        Ok(v)
    }

    /// Applies the one view option at `args[0]` (with its values) and returns
    /// how many words it took, or 0 if `args[0]` is not a view option.
    /// `origin` names where the words came from in error messages; a `-vf`
    /// file is relative to the current directory.
    pub fn apply_args(&mut self, args: &[String], origin: &str) -> Result<usize, ViewError> {
        let words: Vec<&str> = args.iter().take(4).map(String::as_str).collect();
        self.apply_option(
            &words,
            &|_| origin.to_string(),
            Path::new(""),
            &mut Vec::new(),
        )
    }

    /// Radiance's `setview()` checks: clipping planes, a non-zero `vd`, a `vu`
    /// not parallel to it, and the size limits of each view type.
    pub fn validate(&self) -> Result<(), ViewError> {
        let bad = |m: String| Err(ViewError::Invalid(m));
        let finite = [self.vp, self.vd, self.vu].iter().all(|v| v.is_finite())
            && [self.vh, self.vv, self.vo, self.va, self.vs, self.vl]
                .iter()
                .all(|x| x.is_finite());
        if !finite {
            return bad("view parameters must be finite numbers".into());
        }
        if self.vo < -FTINY || self.va < -FTINY || (self.va > FTINY && self.va <= self.vo) {
            return bad(format!(
                "illegal fore/aft clipping planes -vo {} -va {} (need 0 <= vo < va, or va = 0)",
                fmt_g(self.vo),
                fmt_g(self.va)
            ));
        }
        if self.vd.length() <= FTINY {
            return bad("zero view direction -vd".into());
        }
        if self.vu.length() == 0.0 {
            return bad("zero view up vector -vu".into());
        }
        if self.vd.normalize().cross(self.vu.normalize()).length() <= FTINY {
            return bad("view up -vu parallel to view direction -vd".into());
        }
        // Upper size limits per type as in setview(); `true` = limit excluded.
        let (h, v) = match self.vtype {
            ViewType::Parallel => ((f64::INFINITY, false), (f64::INFINITY, false)),
            ViewType::Perspective => ((180.0, true), (180.0, true)),
            ViewType::Cylindrical => ((360.0, false), (180.0, true)),
            ViewType::Angular => ((360.0, false), (360.0, false)),
            ViewType::Hemispherical => ((180.0, false), (180.0, false)),
            ViewType::Planisphere => ((360.0, true), (360.0, true)),
        };
        for (name, dir, x, (max, open)) in [
            ("-vh", "horizontal", self.vh, h),
            ("-vv", "vertical", self.vv, v),
        ] {
            let too_big = if open {
                x >= max - FTINY
            } else {
                x > max + FTINY
            };
            if x <= FTINY || too_big {
                let limit = match (max.is_finite(), open) {
                    (false, _) => format!("{name} > 0"),
                    (true, true) => format!("0 < {name} < {max}"),
                    (true, false) => format!("0 < {name} <= {max}"),
                };
                return bad(format!(
                    "illegal {dir} view size {name} {} for a {} view (need {limit})",
                    fmt_g(x),
                    self.vtype.name()
                ));
            }
        }
        Ok(())
    }

    /// The view as Radiance's `fprintview()` writes it after `VIEW=`
    /// (leading space, `%.6g` numbers).
    pub fn to_radiance(&self) -> String {
        let v3 = |v: DVec3| format!("{} {} {}", fmt_g(v.x), fmt_g(v.y), fmt_g(v.z));
        format!(
            " -vt{} -vp {} -vd {} -vu {} -vh {} -vv {} -vo {} -va {} -vs {} -vl {}",
            self.vtype.letter(),
            v3(self.vp),
            v3(self.vd),
            v3(self.vu),
            fmt_g(self.vh),
            fmt_g(self.vv),
            fmt_g(self.vo),
            fmt_g(self.va),
            fmt_g(self.vs),
            fmt_g(self.vl)
        )
    }

    /// rpict's `normaspect()`: the largest resolution within `xmax` x `ymax`
    /// whose aspect matches the view's, given the pixel aspect ratio
    /// (height/width of a pixel, rpict's `-pa`). `pixel_aspect` <= 0 keeps
    /// `xmax` x `ymax` as given (the pixels then take whatever shape fits).
    pub fn resolution(&self, xmax: u32, ymax: u32, pixel_aspect: f64) -> (u32, u32) {
        let (hn, vn) = self.image_extents();
        let va = vn / hn;
        if !(pixel_aspect > FTINY) || !va.is_finite() || va <= 0.0 {
            return (xmax, ymax);
        }
        let (x, y) = (xmax as f64, ymax as f64);
        // C truncates the `+ .5` result to int; `as u32` truncates too.
        if va * x > pixel_aspect * y {
            (((y / va * pixel_aspect + 0.5) as u32).max(1), ymax)
        } else {
            (xmax, ((x * va / pixel_aspect + 0.5) as u32).max(1))
        }
    }

    /// Image-plane extents per unit image width and height: Radiance's
    /// `sqrt(hn2)` and `sqrt(vn2)` before they are squared in `setview()`.
    pub(crate) fn image_extents(&self) -> (f64, f64) {
        let half_tan = |a: f64| 2.0 * (a * (std::f64::consts::PI / 360.0)).tan();
        let half_sin = |a: f64| 2.0 * (a * (std::f64::consts::PI / 360.0)).sin();
        let stereo = |a: f64| {
            let t = a * (std::f64::consts::PI / 360.0);
            2.0 * t.sin() / (1.0 + t.cos())
        };
        let rad = |a: f64| a.to_radians();
        match self.vtype {
            ViewType::Parallel => (self.vh, self.vv),
            ViewType::Perspective => (half_tan(self.vh), half_tan(self.vv)),
            ViewType::Cylindrical => (rad(self.vh), half_tan(self.vv)),
            ViewType::Angular => (rad(self.vh), rad(self.vv)),
            ViewType::Hemispherical => (half_sin(self.vh), half_sin(self.vv)),
            ViewType::Planisphere => (stereo(self.vh), stereo(self.vv)),
        }
    }

    /// Applies one option at `w[0]`; `at(i)` locates word `i`, `dir` is
    /// where a `-vf` path is relative to, `stack` the files being read.
    fn apply_option(
        &mut self,
        w: &[&str],
        at: &dyn Fn(usize) -> String,
        dir: &Path,
        stack: &mut Vec<PathBuf>,
    ) -> Result<usize, ViewError> {
        let Some(&opt) = w.first() else { return Ok(0) };
        let err = |i: usize, msg: String| ViewError::Syntax {
            at: at(i.min(w.len() - 1)),
            msg,
        };
        let num = |i: usize, need: &str| -> Result<f64, ViewError> {
            match w.get(i) {
                None => Err(err(i, format!("{opt} needs {need}, found nothing"))),
                Some(s) => match s.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(err(i, format!("{opt} needs {need}, found '{s}'"))),
                },
            }
        };
        let vec3 = || -> Result<DVec3, ViewError> {
            Ok(DVec3::new(
                num(1, "3 numbers")?,
                num(2, "3 numbers")?,
                num(3, "3 numbers")?,
            ))
        };
        if let Some(t) = opt.strip_prefix("-vt") {
            let mut c = t.chars();
            return match (c.next().and_then(ViewType::from_letter), c.next()) {
                (Some(vt), None) => {
                    self.vtype = vt;
                    Ok(1)
                }
                _ => Err(err(
                    0,
                    format!(
                        "unknown view type {opt} (expected -vtv, -vtl, -vta, -vth, -vtc or -vts)"
                    ),
                )),
            };
        }
        match opt {
            "-vp" => self.vp = vec3()?,
            "-vd" => self.vd = vec3()?,
            "-vu" => self.vu = vec3()?,
            "-vh" | "-vv" | "-vo" | "-va" | "-vs" | "-vl" => {
                let x = num(1, "a number")?;
                *match opt {
                    "-vh" => &mut self.vh,
                    "-vv" => &mut self.vv,
                    "-vo" => &mut self.vo,
                    "-va" => &mut self.va,
                    "-vs" => &mut self.vs,
                    _ => &mut self.vl,
                } = x;
                return Ok(2);
            }
            "-vf" => {
                let Some(file) = w.get(1) else {
                    return Err(err(1, "-vf needs a file name, found nothing".into()));
                };
                self.include(&dir.join(file), &at(1), stack)?;
                return Ok(2);
            }
            _ => return Ok(0),
        }
        Ok(4)
    }

    /// Reads options from `path` into `self`; `at` locates the reference
    /// to the file for errors about the file as a whole.
    fn include(
        &mut self,
        path: &Path,
        at: &str,
        stack: &mut Vec<PathBuf>,
    ) -> Result<(), ViewError> {
        let syntax = |at: String, msg: String| ViewError::Syntax { at, msg };
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if stack.contains(&key) {
            return Err(syntax(
                at.into(),
                format!("view file '{}' includes itself", path.display()),
            ));
        }
        let bytes = std::fs::read(path).map_err(|e| {
            syntax(
                at.into(),
                format!("cannot read view file '{}': {e}", path.display()),
            )
        })?;
        let picture = bytes.starts_with(b"#?");
        // A picture's header ends at its first empty line; binary data follows.
        let text = if picture {
            let end = bytes
                .windows(2)
                .position(|p| p == b"\n\n")
                .unwrap_or(bytes.len());
            String::from_utf8_lossy(&bytes[..end]).into_owned()
        } else {
            String::from_utf8_lossy(&bytes).into_owned()
        };
        let dir = path.parent().unwrap_or(Path::new(""));
        let name = path.display().to_string();

        // Words with their line numbers; `#` starts a comment in view files.
        let mut words: Vec<(&str, usize, bool)> = Vec::new(); // (word, line, first on line)
        for (n, line) in text.lines().enumerate() {
            let line = if picture {
                match line.strip_prefix("VIEW=") {
                    Some(rest) => rest,
                    None => continue,
                }
            } else {
                line
            };
            for (k, word) in line.split_whitespace().enumerate() {
                if word.starts_with('#') && !picture {
                    break;
                }
                words.push((word, n + 1, k == 0));
            }
        }
        if picture && words.is_empty() {
            return Err(syntax(name, "picture header has no VIEW= line".into()));
        }

        stack.push(key);
        let mut i = 0;
        while i < words.len() {
            let (word, line, first) = words[i];
            if first && !word.starts_with('-') {
                i += 1; // program name such as rvu or VIEW=
                continue;
            }
            let slice: Vec<&str> = words[i..].iter().take(4).map(|w| w.0).collect();
            let at = |k: usize| format!("{name}:{}", words[i + k].1);
            match self.apply_option(&slice, &at, dir, stack) {
                Ok(0) => {
                    stack.pop();
                    return Err(syntax(
                        format!("{name}:{line}"),
                        format!("expected a view option ({OPTIONS_HINT}), found '{word}'"),
                    ));
                }
                Ok(n) => i += n,
                Err(e) => {
                    stack.pop();
                    return Err(e);
                }
            }
        }
        stack.pop();
        Ok(())
    }
}

/// C's `%.6g`, as Radiance prints view parameters.
pub fn fmt_g(x: f64) -> String {
    super::cformat::fmt_g(x, 6)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    /// Applies all options of `s` as a command line would.
    fn apply_all(v: &mut View, s: &str) -> Result<(), ViewError> {
        let a = args(s);
        let mut i = 0;
        while i < a.len() {
            let n = v.apply_args(&a[i..], "command line")?;
            assert!(n > 0, "not a view option: {}", a[i]);
            i += n;
        }
        Ok(())
    }

    #[test]
    fn default_is_radiance_stdview() {
        assert_eq!(
            View::default().to_radiance(),
            " -vtv -vp 0 0 0 -vd 0 1 0 -vu 0 0 1 -vh 45 -vv 45 -vo 0 -va 0 -vs 0 -vl 0"
        );
    }

    #[test]
    fn each_option() {
        let mut v = View::default();
        apply_all(
            &mut v,
            "-vtl -vp 1 2 3 -vd 0 0 -2 -vu 0 1 0 -vh 10 -vv 20 -vo 0.5 -va 100 -vs 0.25 -vl -0.125",
        )
        .unwrap();
        assert_eq!(v.vtype, ViewType::Parallel);
        assert_eq!(v.vp, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(v.vd, DVec3::new(0.0, 0.0, -2.0));
        assert_eq!(v.vu, DVec3::Y);
        assert_eq!(
            (v.vh, v.vv, v.vo, v.va, v.vs, v.vl),
            (10.0, 20.0, 0.5, 100.0, 0.25, -0.125)
        );
        for (opt, t) in [
            ("-vtv", ViewType::Perspective),
            ("-vta", ViewType::Angular),
            ("-vth", ViewType::Hemispherical),
            ("-vtc", ViewType::Cylindrical),
            ("-vts", ViewType::Planisphere),
        ] {
            assert_eq!(v.apply_args(&args(opt), "cl"), Ok(1));
            assert_eq!(v.vtype, t);
        }
    }

    #[test]
    fn apply_args_counts_and_ignores_other_options() {
        let mut v = View::default();
        assert_eq!(v.apply_args(&args("-vp 1 2 3 -x 512"), "cl"), Ok(4));
        assert_eq!(v.apply_args(&args("-vh 30 -vv 20"), "cl"), Ok(2));
        assert_eq!(v.apply_args(&args("-x 512"), "cl"), Ok(0));
        assert_eq!(v.apply_args(&[], "cl"), Ok(0));
        assert_eq!(v.vh, 30.0);
    }

    #[test]
    fn command_line_errors() {
        let mut v = View::default();
        let e = v
            .apply_args(&args("-vp 1 abc 3"), "command line")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "command line: -vp needs 3 numbers, found 'abc'"
        );
        let e = v.apply_args(&args("-vh"), "command line").unwrap_err();
        assert_eq!(
            e.to_string(),
            "command line: -vh needs a number, found nothing"
        );
        let e = v.apply_args(&args("-vtq"), "command line").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("command line: unknown view type -vtq"),
            "{e}"
        );
        assert!(v.apply_args(&args("-vh inf"), "cl").is_err());
        assert!(v.apply_args(&args("-vh NaN"), "cl").is_err());
        assert_eq!(
            v,
            View::default(),
            "failed options leave the view unchanged"
        );
    }

    #[test]
    fn view_file_with_program_name_comments_and_lines() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.vf");
        std::fs::write(
            &p,
            "# saved by rvu\nrvu -vtv -vp 278 273 -800 # eye\n  -vd 0 0 1 -vu 0 1 0\nrview -vh 39.3 -vv 39.3\n",
        )
        .unwrap();
        let v = View::from_file(&p).unwrap();
        assert_eq!(v.vp, DVec3::new(278.0, 273.0, -800.0));
        assert_eq!(v.vd, DVec3::Z);
        assert_eq!(v.vu, DVec3::Y);
        assert_eq!(
            v.to_radiance(),
            " -vtv -vp 278 273 -800 -vd 0 0 1 -vu 0 1 0 -vh 39.3 -vv 39.3 -vo 0 -va 0 -vs 0 -vl 0"
        );
    }

    #[test]
    fn view_file_errors_name_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("view.vf");
        std::fs::write(&p, "rview -vtv\n-vp 1 2 abc\n").unwrap();
        let e = View::from_file(&p).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("{}:2: -vp needs 3 numbers, found 'abc'", p.display())
        );

        std::fs::write(&p, "-vp 1 2\n").unwrap();
        let e = View::from_file(&p).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("{}:1: -vp needs 3 numbers, found nothing", p.display())
        );

        std::fs::write(&p, "-vtv\n-vh 30 -vh45\n").unwrap();
        let e = View::from_file(&p).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}:2: expected a view option", p.display())),
            "{e}"
        );
        assert!(e.ends_with("found '-vh45'"), "{e}");

        let missing = dir.path().join("nope.vf");
        let e = View::from_file(&missing).unwrap_err().to_string();
        assert!(
            e.contains("cannot read view file") && e.contains("nope.vf"),
            "{e}"
        );
    }

    #[test]
    fn nested_view_files_are_relative_and_cycle_safe() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(dir.path().join("sub/a.vf"), "-vh 20 -vf b.vf -vv 10\n").unwrap();
        std::fs::write(dir.path().join("sub/b.vf"), "-vta -vh 180\n").unwrap();
        let v = View::from_file(&dir.path().join("sub/a.vf")).unwrap();
        // b.vf's -vh 180 overrides a.vf's -vh 20; a.vf's -vv 10 comes after.
        assert_eq!((v.vtype, v.vh, v.vv), (ViewType::Angular, 180.0, 10.0));

        std::fs::write(dir.path().join("sub/b.vf"), "-vh 1\n-vf a.vf\n").unwrap();
        let e = View::from_file(&dir.path().join("sub/a.vf"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("b.vf:2: view file") && e.contains("includes itself"),
            "{e}"
        );
    }

    #[test]
    fn reads_view_from_picture_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pic.hdr");
        let mut bytes = b"#?RADIANCE\nrpict -x 64 -vp 9 9 9\nVIEW= -vth -vp 1 2 3 -vh 180\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 1\n".to_vec();
        bytes.extend_from_slice(&[0x80, 0x80, 0x80, 0x81, b'\n', b'\n']);
        std::fs::write(&p, bytes).unwrap();
        let v = View::from_file(&p).unwrap();
        assert_eq!(
            (v.vtype, v.vp, v.vh),
            (ViewType::Hemispherical, DVec3::new(1.0, 2.0, 3.0), 180.0)
        );
    }

    #[test]
    fn validate_like_setview() {
        let ok = |s: &str| {
            let mut v = View::default();
            apply_all(&mut v, s).unwrap();
            v.validate()
        };
        assert!(ok("-vh 179").is_ok());
        assert!(ok("-vh 180")
            .unwrap_err()
            .to_string()
            .contains("need 0 < -vh < 180"));
        assert!(ok("-vh 0").is_err());
        assert!(ok("-vv -5").is_err());
        assert!(ok("-vd 0 0 0")
            .unwrap_err()
            .to_string()
            .contains("zero view direction"));
        assert!(ok("-vu 0 0 0").is_err());
        assert!(ok("-vd 0 0 3")
            .unwrap_err()
            .to_string()
            .contains("parallel"));
        assert!(ok("-vo 2 -va 1")
            .unwrap_err()
            .to_string()
            .contains("clipping"));
        assert!(ok("-vo -1").is_err());
        assert!(ok("-vo 2 -va 0").is_ok());
        assert!(ok("-vth -vh 180 -vv 180").is_ok());
        assert!(ok("-vth -vh 181").is_err());
        assert!(ok("-vta -vh 360 -vv 360").is_ok());
        assert!(ok("-vta -vh 361").is_err());
        assert!(ok("-vtc -vh 360 -vv 90").is_ok());
        assert!(ok("-vtc -vv 180").is_err());
        assert!(ok("-vts -vh 359").is_ok());
        assert!(ok("-vts -vh 360").is_err());
        assert!(ok("-vtl -vh 5000 -vv 5000").is_ok());
    }

    #[test]
    fn radiance_number_format() {
        let cases = [
            (39.3, "39.3"),
            (-800.0, "-800"),
            (0.1 + 0.2, "0.3"),
            (1.0 / 3.0, "0.333333"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001234, "1.234e-05"),
            (999999.5, "1e+06"),
            (-0.0, "-0"),
        ];
        for (x, s) in cases {
            assert_eq!(fmt_g(x), s, "{x}");
        }
    }

    #[test]
    fn resolution_like_normaspect() {
        let view = |s: &str| {
            let mut v = View::default();
            apply_all(&mut v, s).unwrap();
            v
        };
        assert_eq!(view("").resolution(512, 512, 1.0), (512, 512));
        // aspect = tan(22.5)/tan(30) = 0.717439; y = 1024*0.717439 + .5 = 735.17 -> 735
        assert_eq!(
            view("-vh 60 -vv 45").resolution(1024, 1024, 1.0),
            (1024, 735)
        );
        // aspect = 1.393847 > 1; x = 1024/1.393847 + .5 = 735.17 -> 735
        assert_eq!(
            view("-vh 45 -vv 60").resolution(1024, 1024, 1.0),
            (735, 1024)
        );
        // pa 0: resolution as given
        assert_eq!(view("-vh 60 -vv 45").resolution(640, 480, 0.0), (640, 480));
        // aspect 1, pixels twice as tall as wide: y = 512/2 + .5 -> 256
        assert_eq!(
            view("-vta -vh 180 -vv 180").resolution(512, 512, 2.0),
            (512, 256)
        );
        // parallel 10 x 5 units: y = 800*0.5 + .5 -> 400
        assert_eq!(
            view("-vtl -vh 10 -vv 5").resolution(800, 800, 1.0),
            (800, 400)
        );
        // cylindrical 360 x 90: aspect = 2 tan(45) / (2 pi) = 0.3183; y = 1000*0.3183+.5 -> 318
        assert_eq!(
            view("-vtc -vh 360 -vv 90").resolution(1000, 1000, 1.0),
            (1000, 318)
        );
    }
}
