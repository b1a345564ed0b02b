//! Line plots as PNG, for probe time profiles (irradiance time density
//! against time) and similar 1D data, drawn with the built-in
//! [`super::font`] so no font or plotting library is needed.
//!
//! [`line_plot`] draws a white figure of `width` x `height` pixels (at least
//! 160 x 120): a title, a framed plot area with light grid lines at "nice"
//! round ticks ([`nice_ticks`]), tick labels, axis labels (the y label
//! rotated), a legend of the named series and one anti-aliased polyline per
//! series in distinct colours (Tableau 10, cycling). Ticks much larger than
//! 1e4 or smaller than 1e-2 share a power of ten shown at the axis end
//! (`×10^9`). Points with a non-finite x or y break the line. The x range
//! is the data range; the y range is padded to whole ticks and starts at 0
//! for data whose minimum is below half its maximum.
//! Text grows with the figure: font scale 1 up to about 1000 pixels.

use super::font::{draw_text, text_size, GLYPH_HEIGHT};
use super::OutputError;
use std::path::Path;

/// One named curve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

#[rustfmt::skip]
const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
    [140, 86, 75], [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207],
];
const WHITE: [u8; 3] = [255; 3];
const BLACK: [u8; 3] = [0; 3];
const GRID: [u8; 3] = [225; 3];

/// About `target` intervals' worth of round ticks (1, 2 or 5 x 10^k apart)
/// inside [`lo`, `hi`], and their spacing. A degenerate or non-finite
/// range gives the single tick `lo` (if finite) and step 0.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return (if lo.is_finite() { vec![lo] } else { vec![] }, 0.0);
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let step = mag
        * if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        };
    // The tolerance keeps ticks that land on the ends despite rounding.
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks = (first..=last)
        .map(|k| if k == 0 { 0.0 } else { k as f64 * step })
        .collect();
    (ticks, step)
}

/// `v` with just enough decimals to tell ticks `step` apart.
pub fn format_tick(v: f64, step: f64) -> String {
    let decimals = (0..=12)
        .find(|&d| {
            let s = step * 10f64.powi(d);
            (s - s.round()).abs() <= 1e-6 * s.abs().max(1.0)
        })
        .unwrap_or(12) as usize;
    let v = if v.abs() < step.abs() * 1e-9 { 0.0 } else { v };
    format!("{v:.decimals$}")
}

/// An axis: data range, tick positions (in data units) and their labels.
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    labels: Vec<String>,
    /// Power of ten factored out of the labels, e.g. "×10^9".
    power: Option<String>,
}

impl Axis {
    fn new(mut lo: f64, mut hi: f64, target: usize, pad_to_ticks: bool) -> Axis {
        if hi <= lo {
            let half = if lo == 0.0 { 0.5 } else { lo.abs() * 0.05 };
            (lo, hi) = (lo - half, hi + half);
        }
        let (mut ticks, step) = nice_ticks(lo, hi, target);
        if pad_to_ticks {
            lo = (lo / step).floor() * step;
            hi = (hi / step).ceil() * step;
            (ticks, _) = nice_ticks(lo, hi, target);
        }
        let top = ticks.iter().fold(0f64, |m, t| m.max(t.abs()));
        let exp = if top >= 1e4 || (top > 0.0 && top < 1e-2) {
            top.log10().floor() as i32
        } else {
            0
        };
        let unit = 10f64.powi(exp);
        let labels = ticks
            .iter()
            .map(|&t| format_tick(t / unit, step / unit))
            .collect();
        Axis {
            lo,
            hi,
            ticks,
            labels,
            power: (exp != 0).then(|| format!("×10^{exp}")),
        }
    }
}

/// A figure being drawn.
struct Canvas {
    px: Vec<[u8; 3]>,
    w: u32,
    h: u32,
}

impl Canvas {
    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0.max(0)..y1.min(self.h as i64) {
            for x in x0.max(0)..x1.min(self.w as i64) {
                self.px[(y * self.w as i64 + x) as usize] = c;
            }
        }
    }
    fn text(&mut self, x: i64, y: i64, s: &str, scale: u32) {
        let (x, y) = (
            x.clamp(-1 << 20, 1 << 20) as i32,
            y.clamp(-1 << 20, 1 << 20) as i32,
        );
        draw_text(&mut self.px, self.w, self.h, x, y, s, scale, BLACK, None);
    }
    /// Text turned 90° anticlockwise with its (rotated) top-left at (x, y).
    fn text_up(&mut self, x: i64, y: i64, s: &str, scale: u32) {
        let (tw, th) = text_size(s, scale);
        let mut tmp = vec![WHITE; (tw * th) as usize];
        draw_text(&mut tmp, tw, th, 0, 0, s, scale, BLACK, None);
        for ty in 0..th as i64 {
            for tx in 0..tw as i64 {
                let (dx, dy) = (x + ty, y + tw as i64 - 1 - tx);
                if tmp[(ty * tw as i64 + tx) as usize] == BLACK {
                    self.rect(dx, dy, dx + 1, dy + 1, BLACK);
                }
            }
        }
    }
}

/// Writes a PNG line plot of `series` to `path` (see the module docs).
pub fn line_plot(
    path: &Path,
    series: &[Series],
    title: &str,
    x_label: &str,
    y_label: &str,
    width: u32,
    height: u32,
) -> Result<(), OutputError> {
    if !(160..=16384).contains(&width) || !(120..=16384).contains(&height) {
        return Err(OutputError::format(
            path,
            format!("plot size {width}x{height} is outside 160x120 .. 16384x16384"),
        ));
    }
    if series.is_empty() {
        return Err(OutputError::format(path, "no series to plot"));
    }
    let (mut xr, mut yr) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for s in series {
        if s.x.len() != s.y.len() {
            return Err(OutputError::format(
                path,
                format!(
                    "series '{}' has {} x values but {} y values",
                    s.name,
                    s.x.len(),
                    s.y.len()
                ),
            ));
        }
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() {
                xr = (xr.0.min(x), xr.1.max(x));
                yr = (yr.0.min(y), yr.1.max(y));
            }
        }
    }
    if xr.0 > xr.1 {
        return Err(OutputError::format(path, "no finite data points to plot"));
    }
    if yr.0 > 0.0 && yr.0 < 0.5 * yr.1 {
        yr.0 = 0.0;
    } else if yr.1 < 0.0 && yr.1 > 0.5 * yr.0 {
        yr.1 = 0.0;
    }
    let headroom = 0.03 * (yr.1 - yr.0);

    let s = 1 + width.min(height * 3 / 2) / 1000;
    let (tick_len, pad) = (4 * s as i64, 6 * s as i64);
    let line_h = (GLYPH_HEIGHT * s) as i64;
    let title_s = if title.is_empty() { 0 } else { 2 * s };

    // Tick counts follow the room available; labels are sized afterwards.
    let xa = Axis::new(xr.0, xr.1, (width / (90 * s)).clamp(2, 10) as usize, false);
    let ya = Axis::new(
        yr.0,
        yr.1 + headroom,
        (height / (50 * s)).clamp(2, 10) as usize,
        true,
    );
    let y_label_w = ya
        .labels
        .iter()
        .map(|l| text_size(l, s).0 as i64)
        .max()
        .unwrap_or(0);
    let x0 = pad + line_h + pad + y_label_w + tick_len + pad / 2;
    let y0 =
        pad + if title.is_empty() {
            0
        } else {
            (GLYPH_HEIGHT * title_s) as i64 + pad
        } + line_h
            + pad / 2; // room for the y power of ten
    let last_x_label = xa.labels.last().map_or(0, |l| text_size(l, s).0 as i64);
    let x1 = width as i64 - pad - (last_x_label / 2).max(pad);
    let y1 = height as i64 - pad - line_h - pad - line_h - tick_len - pad / 2;
    if x1 - x0 < 40 || y1 - y0 < 40 {
        return Err(OutputError::format(
            path,
            format!("plot size {width}x{height} leaves no room for the data inside the labels"),
        ));
    }
    let map_x = |x: f64| x0 as f64 + (x - xa.lo) / (xa.hi - xa.lo) * (x1 - x0) as f64;
    let map_y = |y: f64| y1 as f64 - (y - ya.lo) / (ya.hi - ya.lo) * (y1 - y0) as f64;

    let mut c = Canvas {
        px: vec![WHITE; width as usize * height as usize],
        w: width,
        h: height,
    };
    for &t in &xa.ticks {
        let x = map_x(t).round() as i64;
        c.rect(x, y0, x + 1, y1, GRID);
        c.rect(x, y1, x + 1, y1 + tick_len, BLACK);
    }
    for &t in &ya.ticks {
        let y = map_y(t).round() as i64;
        c.rect(x0, y, x1, y + 1, GRID);
        c.rect(x0 - tick_len, y, x0, y + 1, BLACK);
    }
    // Frame drawn after the grid so it stays on top.
    c.rect(x0 - 1, y0 - 1, x1 + 1, y0, BLACK);
    c.rect(x0 - 1, y1, x1 + 1, y1 + 1, BLACK);
    c.rect(x0 - 1, y0 - 1, x0, y1 + 1, BLACK);
    c.rect(x1, y0 - 1, x1 + 1, y1 + 1, BLACK);

    let (pw, ph) = ((x1 - x0) as usize, (y1 - y0) as usize);
    let mut coverage = vec![0f32; pw * ph];
    let half_width = 0.8 * s as f64;
    for (i, sr) in series.iter().enumerate() {
        coverage.fill(0.0);
        let pts = sr.x.iter().zip(&sr.y).map(|(&x, &y)| (map_x(x), map_y(y)));
        let mut prev: Option<(f64, f64)> = None;
        for p in pts {
            let ok = p.0.is_finite() && p.1.is_finite();
            if let (true, Some(q)) = (ok, prev) {
                stroke(
                    &mut coverage,
                    pw,
                    ph,
                    (q.0 - x0 as f64, q.1 - y0 as f64),
                    (p.0 - x0 as f64, p.1 - y0 as f64),
                    half_width,
                );
            }
            prev = ok.then_some(p);
        }
        let col = PALETTE[i % PALETTE.len()];
        for (k, &a) in coverage.iter().enumerate() {
            if a > 0.0 {
                let idx = (y0 as usize + k / pw) * width as usize + x0 as usize + k % pw;
                let d = &mut c.px[idx];
                *d = std::array::from_fn(|j| {
                    (d[j] as f32 * (1.0 - a) + col[j] as f32 * a + 0.5) as u8
                });
            }
        }
    }

    // Labels.
    for (&t, l) in xa.ticks.iter().zip(&xa.labels) {
        let lw = text_size(l, s).0 as i64;
        c.text(
            map_x(t).round() as i64 - lw / 2,
            y1 + tick_len + pad / 2,
            l,
            s,
        );
    }
    for (&t, l) in ya.ticks.iter().zip(&ya.labels) {
        let lw = text_size(l, s).0 as i64;
        c.text(
            x0 - tick_len - pad / 2 - lw,
            map_y(t).round() as i64 - line_h / 2,
            l,
            s,
        );
    }
    if let Some(p) = &ya.power {
        c.text(x0, y0 - pad / 2 - line_h, p, s);
    }
    let x_label = match &xa.power {
        Some(p) => format!("{x_label} {p}"),
        None => x_label.to_string(),
    };
    let (xlw, _) = text_size(&x_label, s);
    c.text(
        (x0 + x1) / 2 - xlw as i64 / 2,
        height as i64 - pad - line_h,
        &x_label,
        s,
    );
    let (ylw, _) = text_size(y_label, s);
    c.text_up(pad, (y0 + y1) / 2 - ylw as i64 / 2, y_label, s);
    if !title.is_empty() {
        let (tw, _) = text_size(title, title_s);
        c.text(width as i64 / 2 - tw as i64 / 2, pad, title, title_s);
    }
    legend(&mut c, series, x1 - pad, y0 + pad, s);

    let software = crate::base::progress::software();
    let mut text = vec![("Software", software.as_str())];
    if !title.is_empty() {
        text.push(("Title", title));
    }
    super::png::write_png(path, width, height, &c.px, &text)
}

/// Adds to `cov` (a `w` x `h` grid) the coverage of a line of `half_width`
/// from `a` to `b`, by each pixel centre's distance to the segment.
fn stroke(cov: &mut [f32], w: usize, h: usize, a: (f64, f64), b: (f64, f64), half_width: f64) {
    let r = half_width + 1.0;
    let xs = (
        (a.0.min(b.0) - r).floor().max(0.0) as usize,
        (a.0.max(b.0) + r).ceil().min(w as f64) as usize,
    );
    let ys = (
        (a.1.min(b.1) - r).floor().max(0.0) as usize,
        (a.1.max(b.1) + r).ceil().min(h as f64) as usize,
    );
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    for y in ys.0..ys.1 {
        for x in xs.0..xs.1 {
            let (px, py) = (x as f64 + 0.5 - a.0, y as f64 + 0.5 - a.1);
            let t = if len2 > 0.0 {
                ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = ((px - t * dx).powi(2) + (py - t * dy).powi(2)).sqrt();
            let v = (half_width + 0.5 - d).clamp(0.0, 1.0) as f32;
            let cell = &mut cov[y * w + x];
            *cell = cell.max(v);
        }
    }
}

/// The legend box, right-aligned at `right`, top at `top`; series without
/// a name are left out.
fn legend(c: &mut Canvas, series: &[Series], right: i64, top: i64, s: u32) {
    let named: Vec<(usize, &str)> = series
        .iter()
        .enumerate()
        .filter(|(_, sr)| !sr.name.is_empty())
        .map(|(i, sr)| (i, sr.name.as_str()))
        .collect();
    if named.is_empty() {
        return;
    }
    let s64 = s as i64;
    let (sample, gap, row) = (20 * s64, 5 * s64, (GLYPH_HEIGHT as i64 + 4) * s64);
    let text_w = named
        .iter()
        .map(|(_, n)| text_size(n, s).0 as i64)
        .max()
        .unwrap_or(0);
    let (bw, bh) = (
        gap + sample + gap + text_w + gap,
        named.len() as i64 * row + gap,
    );
    let left = right - bw;
    c.rect(left, top, right, top + bh, [160; 3]);
    c.rect(left + 1, top + 1, right - 1, top + bh - 1, WHITE);
    for (k, (i, name)) in named.iter().enumerate() {
        let y = top + gap + k as i64 * row;
        let mid = y + GLYPH_HEIGHT as i64 * s64 / 2 - s64;
        c.rect(
            left + gap,
            mid,
            left + gap + sample,
            mid + 2 * s64,
            PALETTE[i % PALETTE.len()],
        );
        c.text(left + 2 * gap + sample, y, name, s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_png(p: &Path) -> (u32, u32, Vec<[u8; 3]>) {
        let img = image::open(p).unwrap().to_rgb8();
        let px = img.pixels().map(|p| p.0).collect();
        (img.width(), img.height(), px)
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            (vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0], 2.0)
        );
        let (t, step) = nice_ticks(0.13, 0.87, 4);
        assert!((step - 0.2).abs() < 1e-15, "{step}");
        let want = [0.2, 0.4, 0.6, 0.8];
        assert_eq!(t.len(), want.len());
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
        assert_eq!(
            nice_ticks(-3e9, 4e9, 7).0,
            [-3e9, -2e9, -1e9, 0.0, 1e9, 2e9, 3e9, 4e9]
        );
        assert_eq!(nice_ticks(1.0, 1.0, 5), (vec![1.0], 0.0));
        assert_eq!(nice_ticks(f64::NAN, 1.0, 5).0, Vec::<f64>::new());

        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(2.5, 0.25), "2.50");
        assert_eq!(format_tick(-1e-17, 0.5), "0.0");
        assert_eq!(format_tick(2000.0, 500.0), "2000");
    }

    #[test]
    fn axis_factors_out_large_powers() {
        let a = Axis::new(0.0, 3.2e9, 4, true);
        assert_eq!(a.power.as_deref(), Some("×10^9"));
        assert_eq!(a.labels, ["0", "1", "2", "3", "4"]);
        assert_eq!((a.lo, a.hi), (0.0, 4e9));
        let b = Axis::new(0.5, 0.5, 4, false);
        assert!(b.lo < 0.5 && b.hi > 0.5 && b.power.is_none());
    }

    #[test]
    fn plot_draws_axes_lines_and_legend() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("profile.png");
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let pulse = |t0: f64, a: f64| {
            t.iter()
                .map(|&x| a * (-(x - t0).powi(2) / 0.5).exp())
                .collect()
        };
        let series = [
            Series {
                name: "probe A".into(),
                x: t.clone(),
                y: pulse(3.0, 2.5e9),
            },
            Series {
                name: "probe B (floor)".into(),
                x: t.clone(),
                y: pulse(6.0, 1.2e9),
            },
        ];
        line_plot(
            &p,
            &series,
            "Probe time profiles",
            "time (ns)",
            "irradiance time density (W/m²/s)",
            800,
            500,
        )
        .unwrap();
        let (w, h, px) = read_png(&p);
        assert_eq!((w, h), (800, 500));
        let count = |c: [u8; 3]| px.iter().filter(|&&q| q == c).count();
        // Both curves and the legend samples are drawn in their colours.
        assert!(count(PALETTE[0]) > 150, "{}", count(PALETTE[0]));
        assert!(count(PALETTE[1]) > 150, "{}", count(PALETTE[1]));
        assert_eq!(count(PALETTE[2]), 0);
        // A frame line: some row is black across most of the width.
        let long_black_row = (0..h as usize).any(|y| {
            px[y * w as usize..(y + 1) * w as usize]
                .iter()
                .filter(|&&q| q == BLACK)
                .count()
                > 600
        });
        assert!(long_black_row);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.png");
        let ok = Series {
            name: "a".into(),
            x: vec![0.0, 1.0],
            y: vec![1.0, 2.0],
        };
        let mismatched = Series {
            name: "b".into(),
            x: vec![0.0],
            y: vec![],
        };
        let nan = Series {
            name: "c".into(),
            x: vec![f64::NAN],
            y: vec![1.0],
        };
        let cases: [(&[Series], u32, &str); 4] = [
            (&[], 400, "no series to plot"),
            (
                &[ok.clone(), mismatched],
                400,
                "series 'b' has 1 x values but 0 y values",
            ),
            (&[nan], 400, "no finite data points to plot"),
            (&[ok], 100, "plot size 100x300 is outside"),
        ];
        for (s, w, msg) in cases {
            let e = line_plot(&p, s, "", "x", "y", w, 300)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&p.display().to_string()) && e.contains(msg),
                "{e}"
            );
        }
        assert!(!p.exists());
    }
}
