//! Radiance RGBE pictures (`.hdr`, `.pic`): writer and reader.
//!
//! The writer produces what `rpict` does: the `#?RADIANCE` header with
//! `SOFTWARE=`, `VIEW=`, optional `EXPOSURE=` and extra `KEY=value` lines,
//! `FORMAT=32-bit_rle_rgbe`, a blank line, the standard resolution string
//! `-Y height +X width`, then one scanline per row from the top, new-style
//! run-length encoded (flat for widths below 8 or above 32767, as Radiance).
//! Colours are converted with Radiance's `setcolr()` (truncating mantissas),
//! read back with `colr_color()` (mantissa + 0.5), so values keep about 1%
//! relative precision on the largest channel of each pixel.
//!
//! `EXPOSURE=` follows Radiance: stored values are the original values
//! times the product of all `EXPOSURE` lines, and `pvalue -o` divides it out.
//! [`write_hdr`] therefore takes original values and multiplies them by
//! [`HdrHeader::exposure`] when set; [`read_hdr`] divides by the exposure
//! product so it returns original values. Negative, NaN and infinite
//! channels are stored as 0 (negative, NaN) or the largest RGBE value.

use super::OutputError;
pub use crate::scene::picture::from_rgbe;
use crate::scene::picture::{read_scanline, MAXELEN, MINELEN};
use std::io::{self, BufRead, Write};
use std::path::Path;

const MINRUN: usize = 4;

/// Header contents other than the fixed lines.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HdrHeader {
    /// Value of the `VIEW=` line (a leading space is added if missing).
    pub view: Option<String>,
    /// Multiplier applied to the stored values, written as `EXPOSURE=`.
    pub exposure: Option<f64>,
    /// Further `KEY=value` lines, e.g. ("TIME", "5e-09"), ("QUANTITY", "density").
    pub extra: Vec<(String, String)>,
    /// Value of the `SOFTWARE=` line.
    pub software: String,
}

/// Radiance's `setcolr()`: RGB to shared-exponent RGBE.
pub fn to_rgbe(c: [f32; 3]) -> [u8; 4] {
    let ch = |x: f32| -> f64 {
        if x.is_nan() || x <= 0.0 {
            0.0
        } else {
            (x as f64).min(f32::MAX as f64)
        }
    };
    let (r, g, b) = (ch(c[0]), ch(c[1]), ch(c[2]));
    let d = r.max(g).max(b);
    if d <= 1e-32 {
        return [0; 4];
    }
    // frexp: d = m * 2^e with m in [0.5, 1); d is a normal f64 here.
    let e = ((d.to_bits() >> 52) & 0x7ff) as i32 - 1022;
    if e + 128 > 255 {
        return [255; 4];
    }
    let scale = (2f64).powi(-e) * 256.0;
    [
        (r * scale) as u8,
        (g * scale) as u8,
        (b * scale) as u8,
        (e + 128) as u8,
    ]
}

/// Writes a picture; `pixels` holds `width * height` values, row 0 at the top.
pub fn write_hdr(
    w: &mut dyn Write,
    width: u32,
    height: u32,
    pixels: &[[f32; 3]],
    header: &HdrHeader,
) -> io::Result<()> {
    let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
    let (wd, ht) = (width as usize, height as usize);
    if wd == 0 || ht == 0 || wd * ht != pixels.len() {
        return Err(invalid(format!(
            "a {width}x{height} picture needs {} pixels, got {}",
            wd * ht,
            pixels.len()
        )));
    }
    let one_line = |s: &str| s.replace(['\n', '\r'], " ");
    writeln!(w, "#?RADIANCE")?;
    writeln!(w, "SOFTWARE= {}", one_line(&header.software))?;
    if let Some(v) = &header.view {
        let v = one_line(v);
        writeln!(w, "VIEW={}{v}", if v.starts_with(' ') { "" } else { " " })?;
    }
    if let Some(e) = header.exposure {
        if !(e.is_finite() && e > 0.0) {
            return Err(invalid(format!(
                "EXPOSURE must be a positive number, got {e}"
            )));
        }
        writeln!(w, "EXPOSURE={e}")?;
    }
    for (k, v) in &header.extra {
        if k.is_empty() || k.contains(|c: char| c == '=' || c.is_whitespace()) || k == "FORMAT" {
            return Err(invalid(format!(
                "'{k}' cannot be a picture header variable name"
            )));
        }
        writeln!(w, "{k}={}", one_line(v))?;
    }
    writeln!(w, "FORMAT=32-bit_rle_rgbe")?;
    writeln!(w)?;
    writeln!(w, "-Y {height} +X {width}")?;

    let scale = header.exposure.unwrap_or(1.0) as f32;
    let mut line = vec![[0u8; 4]; wd];
    let mut out = Vec::with_capacity(wd * 4 + 4 + wd / 64);
    for row in pixels.chunks_exact(wd) {
        for (c, p) in line.iter_mut().zip(row) {
            *c = to_rgbe([p[0] * scale, p[1] * scale, p[2] * scale]);
        }
        out.clear();
        encode_scanline(&line, &mut out);
        w.write_all(&out)?;
    }
    Ok(())
}

/// Radiance's `fwritecolrs()`, byte for byte.
fn encode_scanline(line: &[[u8; 4]], out: &mut Vec<u8>) {
    let len = line.len();
    if !(MINELEN..=MAXELEN).contains(&len) {
        out.extend(line.iter().flatten());
        return;
    }
    out.extend_from_slice(&[2, 2, (len >> 8) as u8, (len & 0xff) as u8]);
    for i in 0..4 {
        let mut j = 0;
        while j < len {
            // Find the next run of at least MINRUN equal bytes.
            let mut beg = j;
            let mut cnt = 1;
            while beg < len {
                cnt = 1;
                while cnt < 127 && beg + cnt < len && line[beg + cnt][i] == line[beg][i] {
                    cnt += 1;
                }
                if cnt >= MINRUN {
                    break;
                }
                beg += cnt;
            }
            // A short run just before the long one is still worth a run code.
            if beg - j > 1 && beg - j < MINRUN && (j + 1..beg).all(|k| line[k][i] == line[j][i]) {
                out.extend_from_slice(&[(128 + beg - j) as u8, line[j][i]]);
                j = beg;
            }
            while j < beg {
                let n = (beg - j).min(128);
                out.push(n as u8);
                out.extend(line[j..j + n].iter().map(|c| c[i]));
                j += n;
            }
            if cnt >= MINRUN {
                out.extend_from_slice(&[(128 + cnt) as u8, line[beg][i]]);
                j += cnt;
            }
        }
    }
}

/// Reads a Radiance RGBE picture: `(width, height, pixels row 0 at the top,
/// header lines)`. The header lines include the `#?` line but not the blank
/// line ending the header. Pixels are original values (divided by the
/// product of `EXPOSURE` lines). New-style RLE, old-style RLE and flat
/// scanlines are accepted; `+Y` (bottom-up) pictures are flipped.
pub fn read_hdr(
    r: &mut dyn BufRead,
) -> Result<(u32, u32, Vec<[f32; 3]>, Vec<String>), OutputError> {
    read_hdr_named(r, Path::new("<input>"))
}

/// [`read_hdr`] of a file, with its name in errors.
pub fn read_hdr_file(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>, Vec<String>), OutputError> {
    let f = std::fs::File::open(path).map_err(|e| OutputError::io(path, e))?;
    read_hdr_named(&mut io::BufReader::new(f), path)
}

fn read_hdr_named(
    r: &mut dyn BufRead,
    name: &Path,
) -> Result<(u32, u32, Vec<[f32; 3]>, Vec<String>), OutputError> {
    let bad = |m: String| OutputError::format(name, m);
    let io_err = |e: io::Error| OutputError::io(name, e);
    let mut lines = Vec::new();
    let mut exposure = 1.0f64;
    let mut buf = Vec::new();
    loop {
        buf.clear();
        if r.read_until(b'\n', &mut buf).map_err(io_err)? == 0 {
            return Err(bad("picture header ends before its blank line".into()));
        }
        let line = String::from_utf8_lossy(&buf)
            .trim_end_matches(['\n', '\r'])
            .to_string();
        if lines.is_empty() && !line.starts_with("#?") {
            return Err(bad(
                "not a Radiance picture (expected a '#?RADIANCE' first line)".into(),
            ));
        }
        if line.is_empty() {
            break;
        }
        if let Some(f) = line.strip_prefix("FORMAT=") {
            if f.trim() != "32-bit_rle_rgbe" {
                return Err(bad(format!(
                    "unsupported picture format '{}' (expected 32-bit_rle_rgbe)",
                    f.trim()
                )));
            }
        }
        if let Some(e) = line.strip_prefix("EXPOSURE=") {
            match e.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => exposure *= x,
                _ => {
                    return Err(bad(format!(
                        "header line {}: bad EXPOSURE value '{}'",
                        lines.len() + 1,
                        e.trim()
                    )))
                }
            }
        }
        lines.push(line);
    }
    buf.clear();
    r.read_until(b'\n', &mut buf).map_err(io_err)?;
    let res = String::from_utf8_lossy(&buf).trim().to_string();
    let f: Vec<&str> = res.split_whitespace().collect();
    let (top_down, height, width) = match f.as_slice() {
        [y @ ("-Y" | "+Y"), h, "+X", w] => match (h.parse::<u32>(), w.parse::<u32>()) {
            (Ok(h), Ok(w)) if h > 0 && w > 0 => (*y == "-Y", h, w),
            _ => return Err(bad(format!("bad resolution string '{res}'"))),
        },
        _ => {
            return Err(bad(format!(
                "unsupported resolution string '{res}' (expected '-Y height +X width' or '+Y height +X width')"
            )))
        }
    };
    let (wd, ht) = (width as usize, height as usize);
    let mut pixels = vec![[0f32; 3]; wd * ht];
    let mut line = vec![[0u8; 4]; wd];
    let inv = (1.0 / exposure) as f32;
    for y in 0..ht {
        read_scanline(r, &mut line).map_err(|e| bad(format!("scanline {} of {ht}: {e}", y + 1)))?;
        let row = if top_down { y } else { ht - 1 - y };
        for (p, c) in pixels[row * wd..(row + 1) * wd].iter_mut().zip(&line) {
            let v = from_rgbe(*c);
            *p = [v[0] * inv, v[1] * inv, v[2] * inv];
        }
    }
    Ok((width, height, pixels, lines))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> HdrHeader {
        HdrHeader {
            view: Some(" -vtv -vp 0 0 0".into()),
            exposure: None,
            extra: vec![
                ("TIME".into(), "5e-09".into()),
                ("QUANTITY".into(), "density".into()),
            ],
            software: "slowlight test".into(),
        }
    }

    fn image(w: usize, h: usize) -> Vec<[f32; 3]> {
        // Smooth areas (runs) plus noise-like values (non-runs), over a wide range.
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                if x < 10.0 {
                    [0.25, 0.5, 1.0]
                } else {
                    let s = ((i * 7919) % 1013) as f32 / 1013.0;
                    [s * 1e3, (x + 1.0) * 1e-4, (y + 1.0) * s + 1e-20]
                }
            })
            .collect()
    }

    fn round_trip(w: usize, h: usize, hd: &HdrHeader) -> (Vec<u8>, Vec<[f32; 3]>, Vec<String>) {
        let px = image(w, h);
        let mut bytes = Vec::new();
        write_hdr(&mut bytes, w as u32, h as u32, &px, hd).unwrap();
        let (rw, rh, back, lines) = read_hdr(&mut &bytes[..]).unwrap();
        assert_eq!((rw as usize, rh as usize), (w, h));
        for (a, b) in px.iter().zip(&back) {
            let max = a[0].max(a[1]).max(a[2]);
            for k in 0..3 {
                // RGBE keeps 8 mantissa bits relative to the largest channel.
                assert!((a[k] - b[k]).abs() <= max * 0.01, "{a:?} -> {b:?}");
            }
        }
        (bytes, back, lines)
    }

    #[test]
    fn header_lines() {
        let (bytes, _, lines) = round_trip(20, 3, &header());
        assert_eq!(
            lines,
            [
                "#?RADIANCE",
                "SOFTWARE= slowlight test",
                "VIEW= -vtv -vp 0 0 0",
                "TIME=5e-09",
                "QUANTITY=density",
                "FORMAT=32-bit_rle_rgbe"
            ]
        );
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("FORMAT=32-bit_rle_rgbe\n\n-Y 3 +X 20\n"));
    }

    #[test]
    fn rle_and_flat_round_trip() {
        let hd = header();
        let (rle, _, _) = round_trip(300, 4, &hd);
        let data = &rle[rle.windows(12).position(|w| w == b"-Y 4 +X 300\n").unwrap() + 12..];
        assert_eq!(
            &data[..4],
            &[2, 2, 1, 44],
            "new-style scanline marker with length 300"
        );
        assert!(
            data.len() < 300 * 4 * 4,
            "runs compress the flat left strip"
        );
        let (flat, _, _) = round_trip(5, 3, &hd);
        let data = &flat[flat.windows(10).position(|w| w == b"-Y 3 +X 5\n").unwrap() + 10..];
        assert_eq!(data.len(), 5 * 3 * 4, "narrow pictures are written flat");
    }

    #[test]
    fn rle_encoding_matches_hand_worked_bytes() {
        // Radiance's fwritecolrs on 9 pixels, per component: runs of >= 4
        // equal bytes are coded 128+n; the stretch before a run is a count
        // and the bytes, unless it is 2 or 3 equal bytes (a short run).
        let red = [1u8, 2, 3, 7, 7, 9, 9, 9, 9];
        let green = [4u8, 4, 9, 9, 9, 9, 9, 9, 9];
        let px: Vec<[u8; 4]> = (0..9).map(|k| [red[k], green[k], 0, 128]).collect();
        let mut out = Vec::new();
        encode_scanline(&px, &mut out);
        #[rustfmt::skip]
        let expect = [
            2, 2, 0, 9,
            5, 1, 2, 3, 7, 7, 132, 9,
            130, 4, 135, 9,
            137, 0,
            137, 128,
        ];
        assert_eq!(out, expect);
    }

    #[test]
    fn exposure_is_applied_and_removed() {
        let mut hd = header();
        hd.exposure = Some(4.0);
        let px = vec![[1.0f32, 2.0, 0.5]; 8];
        let mut bytes = Vec::new();
        write_hdr(&mut bytes, 8, 1, &px, &hd).unwrap();
        assert!(String::from_utf8_lossy(&bytes).contains("\nEXPOSURE=4\n"));
        // Stored (4, 8, 2): 8 = 0.5 * 2^4, so mantissas (64, 128, 32), exponent
        // 132, each one run of 8 in the scanline.
        assert_eq!(
            bytes[bytes.len() - 8..],
            [136, 64, 136, 128, 136, 32, 136, 132]
        );
        let (_, _, back, _) = read_hdr(&mut &bytes[..]).unwrap();
        for p in back {
            assert!(
                (p[1] - 2.0).abs() < 0.02 && (p[0] - 1.0).abs() < 0.02,
                "{p:?}"
            );
        }
    }

    #[test]
    fn rgbe_edge_values() {
        assert_eq!(to_rgbe([0.0, -1.0, f32::NAN]), [0, 0, 0, 0]);
        // 1.0 = 0.5 * 2^1: mantissa 128, exponent 129.
        assert_eq!(to_rgbe([1.0, 0.5, 0.0]), [128, 64, 0, 129]);
        assert_eq!(to_rgbe([f32::INFINITY, 1.0, 1.0]), [255, 255, 255, 255]);
        assert_eq!(
            from_rgbe([128, 64, 0, 129]),
            [(128.5 / 128.0), (64.5 / 128.0), (0.5 / 128.0)]
        );
    }

    #[test]
    fn reads_old_style_rle_and_bottom_up() {
        let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n+Y 2 +X 3\n".to_vec();
        // Row read first is the bottom row: one pixel repeated twice more.
        bytes.extend_from_slice(&[128, 0, 0, 129, 1, 1, 1, 2]);
        bytes.extend_from_slice(&[0, 128, 0, 129, 0, 0, 128, 129, 0, 0, 128, 129]);
        let (w, h, px, _) = read_hdr(&mut &bytes[..]).unwrap();
        assert_eq!((w, h), (3, 2));
        let red = from_rgbe([128, 0, 0, 129]);
        assert_eq!(&px[3..], &[red, red, red]);
        assert_eq!(px[0], from_rgbe([0, 128, 0, 129]));
    }

    #[test]
    fn read_errors() {
        let e = read_hdr(&mut &b"P6\n3 2\n"[..]).unwrap_err().to_string();
        assert!(e.contains("not a Radiance picture"), "{e}");
        let e = read_hdr(&mut &b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n"[..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("unsupported picture format"), "{e}");
        let e = read_hdr(&mut &b"#?RADIANCE\n\n-Y 2 +X 2\n\x80\x80\x80\x81"[..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("scanline 1 of 2"), "{e}");
        let e = read_hdr(&mut &b"#?RADIANCE\n\n+X 2 -Y 2\n"[..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("unsupported resolution string"), "{e}");
        let mut bytes = Vec::new();
        let bad = HdrHeader {
            extra: vec![("A B".into(), "x".into())],
            ..header()
        };
        assert!(write_hdr(&mut bytes, 1, 1, &[[1.0; 3]], &bad).is_err());
        assert!(write_hdr(&mut bytes, 2, 1, &[[1.0; 3]], &header()).is_err());
    }
}
