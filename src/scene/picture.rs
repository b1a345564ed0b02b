//! Radiance pictures as data, as `getpict` in Radiance's src/common/data.c
//! makes them for `colorpict` (and `mixpict`): three 2-D arrays (red,
//! green, blue), indexed (y, x) with y up from the bottom edge and x right
//! from the left edge whatever the scanline order of the file (all eight
//! orders of the resolution string are read).
//!
//! Coordinates: the shorter side of the picture (after `PIXASPECT`)
//! spans 0 to 1 and the longer one 0 to its ratio: for `xr <= yr *
//! aspect` y runs to `aspect * yr / xr` and x to 1, otherwise y to 1 and x
//! to `xr / yr / aspect`. The first pixel lies at 0 and the last at the
//! end of its axis (Radiance interpolates between pixel centres placed
//! so), and values outside follow [`DataArray::value`]: one more pixel's
//! worth of linear extension, then a harmonic taper to zero.
//!
//! Values are the stored RGBE values (`colrval`): `EXPOSURE` lines are
//! ignored, as in Radiance. Only `32-bit_rle_rgbe` is accepted (Radiance
//! refuses XYZE pictures here too). PNG and EXR pictures are not read.
//!
//! Also the scanline decoder that `output/hdr.rs` shares: Radiance's
//! `freadcolrs` with new-style run-length, old-style run-length and flat
//! scanlines.

use super::data::{locate, Axis, DataArray, DataError};
use std::io::{self, BufRead, Read};
use std::path::Path;

/// Shortest scanline written run-length encoded (Radiance's `MINELEN`).
pub const MINELEN: usize = 8;
/// Longest scanline written run-length encoded (Radiance's `MAXELEN`).
pub const MAXELEN: usize = 0x7fff;

/// A picture as data: one array per channel, all with the same axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// Width and height in pixels.
    pub xres: usize,
    pub yres: usize,
    /// Red, green and blue, each indexed (y from the bottom, x from the left).
    pub channels: [DataArray; 3],
}

impl Picture {
    /// Reads picture `name`, found on RAYPATH or beside the scene.
    pub fn read(name: &str, scene_dir: Option<&Path>) -> Result<Picture, DataError> {
        let path = locate(name, scene_dir, "picture file")?;
        Picture::read_path(&path)
    }

    /// Reads a picture at `path`.
    pub fn read_path(path: &Path) -> Result<Picture, DataError> {
        let f = std::fs::File::open(path).map_err(|e| DataError::File {
            file: path.display().to_string(),
            msg: format!("cannot open picture file: {e}"),
        })?;
        Picture::parse(&mut io::BufReader::new(f), &path.display().to_string())
    }

    /// Reads a picture from `r`; `name` is used in errors.
    pub fn parse(r: &mut dyn BufRead, name: &str) -> Result<Picture, DataError> {
        let bad = |msg: String| DataError::File { file: name.to_string(), msg };
        let mut aspect = 1.0f64;
        let mut buf = Vec::new();
        let mut nline = 0;
        loop {
            buf.clear();
            nline += 1;
            let n = r.read_until(b'\n', &mut buf).map_err(|e| bad(format!("cannot read: {e}")))?;
            if n == 0 {
                return Err(bad("the picture header ends before its blank line".into()));
            }
            let line = String::from_utf8_lossy(&buf);
            let line = line.trim_end_matches(['\n', '\r']);
            if line.is_empty() {
                break;
            }
            if let Some(v) = line.strip_prefix("PIXASPECT=") {
                aspect *= atof(v);
            } else if let Some(f) = line.strip_prefix("FORMAT=") {
                if f.trim() != "32-bit_rle_rgbe" {
                    return Err(bad(format!(
                        "header line {nline}: picture format '{}' (expected 32-bit_rle_rgbe)",
                        f.trim()
                    )));
                }
            }
        }
        if aspect <= 1e-6 {
            return Err(bad(format!("pixel aspect ratio {aspect} (PIXASPECT must be positive)")));
        }
        buf.clear();
        r.read_until(b'\n', &mut buf).map_err(|e| bad(format!("cannot read: {e}")))?;
        let res = Resolution::parse(&String::from_utf8_lossy(&buf))
            .ok_or_else(|| bad(format!("bad resolution string '{}'", String::from_utf8_lossy(&buf).trim())))?;
        let (xr, yr) = (res.xr, res.yr);
        // A 1-pixel side has no interval to interpolate in (Radiance reads
        // such a picture and then interpolates out of bounds).
        if xr < 2 || yr < 2 {
            return Err(bad(format!("a {xr}x{yr} picture (a picture as data needs at least 2 pixels a side)")));
        }
        let n = xr.checked_mul(yr).filter(|&n| n <= 1 << 30).ok_or_else(|| bad(format!("a {xr}x{yr} picture is too large")))?;
        let (ysiz, xsiz) = if (xr as f64) <= yr as f64 * aspect {
            (aspect * yr as f64 / xr as f64, 1.0)
        } else {
            (1.0, xr as f64 / yr as f64 / aspect)
        };
        let (sl, ns) = if res.ymajor { (xr, yr) } else { (yr, xr) };
        let mut chans = [vec![0f32; n], vec![0f32; n], vec![0f32; n]];
        let mut line = vec![[0u8; 4]; sl];
        for s in 0..ns {
            read_scanline(r, &mut line).map_err(|e| bad(format!("scanline {} of {ns}: {e}", s + 1)))?;
            for (k, c) in line.iter().enumerate() {
                let (mut x, mut y) = if res.ymajor { (k, s) } else { (s, k) };
                if res.xdecr {
                    x = xr - 1 - x;
                }
                if res.ydecr {
                    y = yr - 1 - y;
                }
                let v = from_rgbe(*c);
                for (ch, val) in chans.iter_mut().zip(v) {
                    ch[y * xr + x] = val;
                }
            }
        }
        let axes = vec![Axis::even(0.0, ysiz as f32, yr), Axis::even(0.0, xsiz as f32, xr)];
        let [r0, g0, b0] = chans;
        let mk = |v: Vec<f32>| DataArray::new(name, axes.clone(), v);
        Ok(Picture { xres: xr, yres: yr, channels: [mk(r0)?, mk(g0)?, mk(b0)?] })
    }

    /// The colour at picture coordinates (x, y) = (u, v): what `colorpict`
    /// gives before its functions.
    pub fn color(&self, u: f64, v: f64) -> [f64; 3] {
        let pt = [v, u];
        [self.channels[0].value(&pt), self.channels[1].value(&pt), self.channels[2].value(&pt)]
    }

    /// The extent of the coordinates: (x end, y end), the starts being 0.
    pub fn extent(&self) -> (f64, f64) {
        let a = self.channels[0].axes();
        (a[1].siz as f64, a[0].siz as f64)
    }
}

/// Reads a hyperspectral picture (`FORMAT=Radiance_spectra`, with `NCOMP`
/// and `WAVELENGTH_SPLITS`, standard scanline order) as `getspec` does: a
/// 3-D array (y from the bottom, x, wavelength from the longest), the
/// picture axes as in [`Picture`], the wavelength axis over the band
/// centres. Found on RAYPATH or beside the scene.
pub fn read_spectral(name: &str, scene_dir: Option<&Path>) -> Result<DataArray, DataError> {
    let path = locate(name, scene_dir, "hyperspectral image")?;
    let file = path.display().to_string();
    let bad = |msg: String| DataError::File { file: file.clone(), msg };
    let f = std::fs::File::open(&path).map_err(|e| bad(format!("cannot open hyperspectral image: {e}")))?;
    let mut r = io::BufReader::new(f);
    let (mut aspect, mut nc, mut wl) = (1.0f64, 0usize, [0f32; 4]);
    let mut buf = Vec::new();
    loop {
        buf.clear();
        if r.read_until(b'\n', &mut buf).map_err(|e| bad(format!("cannot read: {e}")))? == 0 {
            return Err(bad("the picture header ends before its blank line".into()));
        }
        let line = String::from_utf8_lossy(&buf);
        let line = line.trim_end_matches(['\n', '\r']);
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("PIXASPECT=") {
            aspect *= atof(v);
        } else if let Some(v) = line.strip_prefix("NCOMP=") {
            nc = atoi(v).max(0) as usize;
        } else if let Some(v) = line.strip_prefix("WAVELENGTH_SPLITS=") {
            for (w, t) in wl.iter_mut().zip(v.split_whitespace()) {
                *w = atof(t) as f32;
            }
        } else if let Some(f) = line.strip_prefix("FORMAT=") {
            if f.trim() != "Radiance_spectra" {
                return Err(bad(format!("picture format '{}' (expected Radiance_spectra)", f.trim())));
            }
        }
    }
    if nc <= 3 || nc > super::spectrum::MAX_SAMPLES || wl[3] < 1.0 || aspect <= 1e-6 {
        return Err(bad(format!("NCOMP={nc}, WAVELENGTH_SPLITS={wl:?}, PIXASPECT={aspect}: expected 4 to 24 components and positive wavelengths")));
    }
    buf.clear();
    r.read_until(b'\n', &mut buf).map_err(|e| bad(format!("cannot read: {e}")))?;
    let res = Resolution::parse(&String::from_utf8_lossy(&buf)).filter(|r| r.ymajor && r.ydecr && !r.xdecr);
    let Some(res) = res else {
        return Err(bad(format!("resolution string '{}' (expected -Y height +X width)", String::from_utf8_lossy(&buf).trim())));
    };
    let (sl, ns) = (res.xr, res.yr);
    if sl < 2 || ns < 2 {
        return Err(bad(format!("a {sl}x{ns} picture (a picture as data needs at least 2 pixels a side)")));
    }
    let (ysiz, xsiz) = if (sl as f64) <= ns as f64 * aspect { (aspect * ns as f64 / sl as f64, 1.0) } else { (1.0, sl as f64 / ns as f64 / aspect) };
    let wsiz = wl[3] - wl[0];
    let worg = (wl[0] as f64 + 0.5 * wsiz as f64 / nc as f64) as f32;
    let wsiz = (wsiz as f64 * ((nc as f64 - 1.0) / nc as f64)) as f32;
    let n = sl.checked_mul(ns).and_then(|n| n.checked_mul(nc)).filter(|&n| n <= 1 << 30).ok_or_else(|| bad("too large".into()))?;
    let mut values = vec![0f32; n];
    let mut pix = vec![0u8; (nc + 1) * sl];
    for s in 0..ns {
        r.read_exact(&mut pix).map_err(|e| bad(format!("scanline {} of {ns}: {e}", s + 1)))?;
        let y = ns - 1 - s;
        for (x, p) in pix.chunks_exact(nc + 1).enumerate() {
            let e = p[nc];
            for (k, &m) in p[..nc].iter().enumerate() {
                values[(y * sl + x) * nc + k] = if e == 0 { 0.0 } else { from_rgbe([m, 0, 0, e])[0] };
            }
        }
    }
    let axes = vec![Axis::even(0.0, ysiz as f32, ns), Axis::even(0.0, xsiz as f32, sl), Axis::even(worg, wsiz, nc)];
    DataArray::new(&file, axes, values)
}

/// C's `atof`: the longest leading number, 0 if none.
fn atof(s: &str) -> f64 {
    let s = s.trim_start();
    (1..=s.len()).rev().filter(|&k| s.is_char_boundary(k)).find_map(|k| s[..k].parse::<f64>().ok()).unwrap_or(0.0)
}

/// C's `atoi`.
fn atoi(s: &str) -> i64 {
    let s = s.trim_start();
    let b = s.as_bytes();
    let sign = b.first().is_some_and(|&c| c == b'+' || c == b'-') as usize;
    let end = sign + b[sign..].iter().take_while(|c| c.is_ascii_digit()).count();
    s[..end].parse().unwrap_or(0)
}

/// A resolution string as Radiance's `str2resolu` reads it.
struct Resolution {
    ymajor: bool,
    xdecr: bool,
    ydecr: bool,
    xr: usize,
    yr: usize,
}

impl Resolution {
    fn parse(s: &str) -> Option<Resolution> {
        // fgets reads 31 characters at most.
        let s: String = s.chars().take(31).collect();
        let xi = s.rfind('X')?;
        let yi = s.rfind('Y')?;
        let before = |i: usize| i > 0 && s.as_bytes()[i - 1] == b'-';
        let (xr, yr) = (atoi(&s[xi + 1..]), atoi(&s[yi + 1..]));
        if xr <= 0 || yr <= 0 {
            return None;
        }
        Some(Resolution { ymajor: xi > yi, xdecr: before(xi), ydecr: before(yi), xr: xr as usize, yr: yr as usize })
    }
}

/// Radiance's `colr_color()`: RGBE to RGB.
pub fn from_rgbe(c: [u8; 4]) -> [f32; 3] {
    if c[3] == 0 {
        return [0.0; 3];
    }
    let f = (2f64).powi(c[3] as i32 - (128 + 8));
    [
        ((c[0] as f64 + 0.5) * f) as f32,
        ((c[1] as f64 + 0.5) * f) as f32,
        ((c[2] as f64 + 0.5) * f) as f32,
    ]
}

/// Radiance's `freadcolrs()` with its old-format fallback.
pub fn read_scanline(r: &mut dyn BufRead, line: &mut [[u8; 4]]) -> io::Result<()> {
    let len = line.len();
    let mut first = [0u8; 4];
    r.read_exact(&mut first)?;
    let new_style = first[0] == 2 && first[1] == 2 && first[2] & 0x80 == 0;
    if !new_style || !(MINELEN..=MAXELEN).contains(&len) {
        line[0] = first;
        return read_old_scanline(r, line);
    }
    if ((first[2] as usize) << 8 | first[3] as usize) != len {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            "scanline length mismatch",
        ));
    }
    let overrun = || io::Error::new(io::ErrorKind::InvalidData, "run overruns the scanline");
    let mut b = [0u8; 1];
    for i in 0..4 {
        let mut j = 0;
        while j < len {
            r.read_exact(&mut b)?;
            let code = b[0] as usize;
            if code > 128 {
                let n = code & 127;
                r.read_exact(&mut b)?;
                if j + n > len {
                    return Err(overrun());
                }
                line[j..j + n].iter_mut().for_each(|c| c[i] = b[0]);
                j += n;
            } else {
                if j + code > len {
                    return Err(overrun());
                }
                for c in &mut line[j..j + code] {
                    r.read_exact(&mut b)?;
                    c[i] = b[0];
                }
                j += code;
            }
        }
    }
    Ok(())
}

/// Flat pixels, where (1,1,1,n) repeats the previous pixel n << shift times.
fn read_old_scanline(r: &mut dyn BufRead, line: &mut [[u8; 4]]) -> io::Result<()> {
    let mut j = 1;
    let mut shift = 0u32;
    while j < line.len() {
        let mut c = [0u8; 4];
        r.read_exact(&mut c)?;
        if c[0] == 1 && c[1] == 1 && c[2] == 1 {
            let n = (c[3] as usize)
                .checked_shl(shift)
                .unwrap_or(usize::MAX)
                .min(line.len() - j);
            let prev = line[j - 1];
            line[j..j + n].fill(prev);
            j += n;
            shift += 8;
        } else {
            line[j] = c;
            j += 1;
            shift = 0;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::data::reference::{close, reference};

    fn pattern_file(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data").join(name)
    }

    #[test]
    fn colorpict_matches_rtrace_in_every_scanline_order() {
        for k in 0..8 {
            let p = Picture::read_path(&pattern_file(&format!("pic{k}.hdr"))).unwrap();
            assert_eq!((p.xres, p.yres), (4, 3));
            let refs = reference(&format!("colorpict{k}"));
            assert_eq!(refs.len(), 99);
            for (x, y, want) in refs {
                let got = p.color(x, y);
                assert!(close(got, want), "pic{k} at ({x}, {y}): {got:?} vs rtrace {want:?}");
            }
        }
    }

    #[test]
    fn pixel_aspect_stretches_the_long_side() {
        let p = Picture::read_path(&pattern_file("tall.hdr")).unwrap();
        // 2 x 5 pixels of aspect 0.5: y runs to 0.5 * 5 / 2.
        assert_eq!(p.extent(), (1.0, 1.25));
        for (x, y, want) in reference("colorpict_tall") {
            let got = p.color(x, y);
            assert!(close(got, want), "tall at ({x}, {y}): {got:?} vs rtrace {want:?}");
        }
    }

    #[test]
    fn bad_pictures_say_why() {
        let err = |b: &[u8]| Picture::parse(&mut &b[..], "p.hdr").unwrap_err().to_string();
        assert_eq!(err(b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 2 +X 2\n"),
            "p.hdr: header line 2: picture format '32-bit_rle_xyze' (expected 32-bit_rle_rgbe)");
        assert_eq!(err(b"#?RADIANCE\n\n-Y 2 +Z 2\n"), "p.hdr: bad resolution string '-Y 2 +Z 2'");
        assert_eq!(err(b"#?RADIANCE\n\n-Y 1 +X 2\n"), "p.hdr: a 2x1 picture (a picture as data needs at least 2 pixels a side)");
        assert!(err(b"#?RADIANCE\n\n-Y 2 +X 2\n\x01\x02").starts_with("p.hdr: scanline 1 of 2:"));
        assert_eq!(err(b"#?RADIANCE\n"), "p.hdr: the picture header ends before its blank line");
    }
}
