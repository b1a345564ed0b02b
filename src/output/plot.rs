//! Line plots as PNG, for probe time profiles (irradiance time density
//! against time) and similar 1D data, drawn by `plotters` into a pixel
//! buffer with the bundled font ([`super::text::FONT_DATA`]) and written by
//! [`super::png::write_png`] (atomically, with `Software` and `Title` text).
//!
//! [`line_plot`] draws a white figure of `width` x `height` pixels (at least
//! 160 x 120): a title, a framed plot area with light grid lines at round
//! ticks, tick labels, axis labels (the y label rotated), a legend of the
//! named series and one line per series in distinct colours (Tableau 10,
//! cycling). Ticks much larger than 1e4 or smaller than 1e-2 share a power
//! of ten, shown above the y axis or after the x label (`×10¹⁰`). Points
//! with a non-finite x or y break the line. The x range is the data range;
//! the y range has 3% headroom and starts at 0 for data whose minimum is
//! below half its maximum. Text grows with the figure: 14 pixels high up to
//! about 1000 pixels.

use super::OutputError;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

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
const GRID: RGBColor = RGBColor(225, 225, 225);
/// The family name the bundled font is registered under with plotters.
const FAMILY: &str = "sans-serif";

/// Round ticks (plotters' choice) of at most `max` in [`lo`, `hi`].
pub fn ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    RangedCoordf64::from(lo..hi).key_points(max)
}

/// Spacing of `ticks` (0 for fewer than two).
fn step(ticks: &[f64]) -> f64 {
    if ticks.len() > 1 { ticks[1] - ticks[0] } else { 0.0 }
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

/// The power of ten to factor out of ticks up to `top` in magnitude, if any.
fn shared_power(lo: f64, hi: f64, max: usize) -> i32 {
    let top = ticks(lo, hi, max).iter().fold(0f64, |m, t| m.max(t.abs()));
    if top >= 1e4 || (top > 0.0 && top < 1e-2) {
        top.log10().floor() as i32
    } else {
        0
    }
}

/// "×10" and `exp` in superscript digits.
fn power_text(exp: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = exp.unsigned_abs().to_string().bytes().map(|b| SUP[(b - b'0') as usize]).collect();
    format!("×10{}{digits}", if exp < 0 { "⁻" } else { "" })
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
    let widen = |(lo, hi): (f64, f64)| {
        if hi > lo {
            (lo, hi)
        } else {
            let half = if lo == 0.0 { 0.5 } else { lo.abs() * 0.05 };
            (lo - half, hi + half)
        }
    };
    let xr = widen(xr);
    let yr = widen((yr.0, yr.1 + 0.03 * (yr.1 - yr.0)));

    // Drawn at twice the size and averaged down: plotters does not
    // anti-alias wide lines or polygons.
    const SUPER: u32 = 2;
    let (width2, height2) = (width * SUPER, height * SUPER);
    let s = 1 + width.min(height * 3 / 2) / 1000;
    let text_h = 14.0 * s as f32;
    let s = s * SUPER;
    let text_h = text_h * SUPER as f32;
    let line_h = super::text::text_size("", text_h).1 as i32;
    let pad = 6 * s as i32;
    // Tick counts follow the room available.
    let (x_max, y_max) = ((width2 / (90 * s)).clamp(3, 11) as usize, (height2 / (50 * s)).clamp(3, 11) as usize);
    let (x_exp, y_exp) = (shared_power(xr.0, xr.1, x_max), shared_power(yr.0, yr.1, y_max));
    let (x_unit, y_unit) = (10f64.powi(x_exp), 10f64.powi(y_exp));
    let (xr, yr) = ((xr.0 / x_unit, xr.1 / x_unit), (yr.0 / y_unit, yr.1 / y_unit));
    let (x_step, y_step) = (step(&ticks(xr.0, xr.1, x_max)), step(&ticks(yr.0, yr.1, y_max)));
    let y_label_w = ticks(yr.0, yr.1, y_max)
        .iter()
        .map(|&t| super::text::text_size(&format_tick(t, y_step), text_h).0 as i32)
        .max()
        .unwrap_or(0);
    let x_label = match x_exp {
        0 => x_label.to_string(),
        e => format!("{x_label} {}", power_text(e)),
    };

    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The bundled font is valid (text::tests parse it), so this cannot fail.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, super::text::FONT_DATA);
    });
    let plot_err = |e: &dyn std::fmt::Display| OutputError::format(path, format!("drawing the plot: {e}"));
    let mut rgb = vec![255u8; width2 as usize * height2 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width2, height2)).into_drawing_area();
        let mut builder = ChartBuilder::on(&root);
        builder
            .margin(pad)
            .margin_top(pad + line_h) // room for the y power of ten
            .margin_right(pad + 2 * line_h) // the last x tick label overhangs
            .x_label_area_size(line_h * 2 + 3 * pad)
            .y_label_area_size(y_label_w + line_h + 3 * pad);
        if !title.is_empty() {
            builder.caption(title, (FAMILY, 1.5 * text_h as f64));
        }
        let mut chart = builder
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(|e| plot_err(&e))?;
        let (x_format, y_format) = (|v: &f64| format_tick(*v, x_step), |v: &f64| format_tick(*v, y_step));
        chart
            .configure_mesh()
            .x_labels(x_max)
            .y_labels(y_max)
            .x_label_formatter(&x_format)
            .y_label_formatter(&y_format)
            .set_all_tick_mark_size(4 * s)
            .x_desc(&x_label)
            .y_desc(y_label)
            .label_style((FAMILY, text_h as f64))
            .axis_desc_style((FAMILY, text_h as f64))
            .bold_line_style(GRID.stroke_width(SUPER))
            .light_line_style(TRANSPARENT)
            .axis_style(BLACK.stroke_width(s))
            .draw()
            .map_err(|e| plot_err(&e))?;
        chart
            .draw_series([Rectangle::new([(xr.0, yr.0), (xr.1, yr.1)], BLACK.stroke_width(s))])
            .map_err(|e| plot_err(&e))?;
        let stroke = 2 * s; // 2 pixels once averaged down (plotters truncates a 3-pixel width to 2)
        for (i, sr) in series.iter().enumerate() {
            let [r, g, b] = PALETTE[i % PALETTE.len()];
            let style = RGBColor(r, g, b).stroke_width(stroke);
            // Runs of finite points; the legend entry goes with the first.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (&x, &y) in sr.x.iter().zip(&sr.y) {
                if x.is_finite() && y.is_finite() {
                    runs.last_mut().expect("runs is never empty").push((x / x_unit, y / y_unit));
                } else if !runs.last().expect("runs is never empty").is_empty() {
                    runs.push(Vec::new());
                }
            }
            for (k, run) in runs.into_iter().enumerate() {
                // Segment by segment with round joins: plotters fills a wide
                // polyline as one polygon, which breaks up at sharp peaks.
                let joins = run.iter().map(|&p| Circle::new(p, stroke / 2, style.filled()));
                chart.draw_series(joins).map_err(|e| plot_err(&e))?;
                let segments = run.windows(2).map(|w| PathElement::new(w.to_vec(), style));
                let drawn = chart.draw_series(segments).map_err(|e| plot_err(&e))?;
                if k == 0 && !sr.name.is_empty() {
                    let sample = 20 * s as i32;
                    drawn.label(&sr.name).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + sample, y)], RGBColor(r, g, b).stroke_width(2 * s))
                    });
                }
            }
        }
        if series.iter().any(|sr| !sr.name.is_empty()) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .margin(pad)
                .legend_area_size(24 * s as i32)
                .background_style(WHITE)
                .border_style(RGBColor(160, 160, 160))
                .label_font((FAMILY, text_h as f64))
                .draw()
                .map_err(|e| plot_err(&e))?;
        }
        if y_exp != 0 {
            let (x0, y0) = chart.plotting_area().get_base_pixel();
            root.draw_text(
                &power_text(y_exp),
                &TextStyle::from((FAMILY, text_h as f64)).color(&BLACK),
                (x0, y0 - line_h - 2),
            )
            .map_err(|e| plot_err(&e))?;
        }
        root.present().map_err(|e| plot_err(&e))?;
    }
    let px = downsample(&rgb, width, height, SUPER);
    let software = crate::base::progress::software();
    let mut text = vec![("Software", software.as_str())];
    if !title.is_empty() {
        text.push(("Title", title));
    }
    super::png::write_png(path, width, height, &px, &text)
}

/// Averages `k` x `k` blocks of the RGB buffer `rgb` (`k * width` wide) down to `width` x `height`.
fn downsample(rgb: &[u8], width: u32, height: u32, k: u32) -> Vec<[u8; 3]> {
    let (w, k) = (width as usize, k as usize);
    let mut out = Vec::with_capacity(w * height as usize);
    for y in 0..height as usize {
        for x in 0..w {
            let mut sum = [0u32; 3];
            for dy in 0..k {
                let row = &rgb[((y * k + dy) * w * k + x * k) * 3..][..k * 3];
                for (i, &v) in row.iter().enumerate() {
                    sum[i % 3] += v as u32;
                }
            }
            let n = (k * k) as u32;
            out.push(sum.map(|v| ((v + n / 2) / n) as u8));
        }
    }
    out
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
    fn ticks_are_round_and_formatted_briefly() {
        assert_eq!(ticks(0.0, 10.0, 6), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(0.13, 0.87, 4);
        let want = [0.2, 0.4, 0.6, 0.8];
        assert_eq!(t.len(), want.len(), "{t:?}");
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
        assert!(ticks(f64::NAN, 1.0, 5).is_empty());
        assert_eq!(step(&t), t[1] - t[0]);
        assert_eq!(step(&[1.0]), 0.0);
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(2.5, 0.25), "2.50");
        assert_eq!(format_tick(-1e-17, 0.5), "0.0");
        assert_eq!(format_tick(2000.0, 500.0), "2000");
        assert_eq!(downsample(&[0, 0, 0, 255, 255, 255, 10, 20, 30, 10, 20, 30], 1, 1, 2), [[69, 74, 79]]);
    }

    #[test]
    fn large_and_small_ranges_share_a_power_of_ten() {
        assert_eq!(shared_power(0.0, 3.2e9, 5), 9);
        assert_eq!(shared_power(0.0, 0.004, 5), -3);
        assert_eq!(shared_power(0.0, 20.0, 5), 0);
        assert_eq!(power_text(10), "×10¹⁰");
        assert_eq!(power_text(-3), "×10⁻³");
    }

    #[test]
    fn plot_draws_axes_lines_labels_and_legend() {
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
        let dark = |q: &[u8; 3]| q.iter().all(|&c| c < 80);
        // A frame line: some row is dark across most of the width.
        let long_dark_row = (0..h as usize)
            .any(|y| px[y * w as usize..(y + 1) * w as usize].iter().filter(|q| dark(q)).count() > 600);
        assert!(long_dark_row);
        // Text: dark pixels in the title band, under the x axis (tick labels
        // and label) and left of the y axis (tick labels, rotated label).
        let dark_in = |xs: std::ops::Range<u32>, ys: std::ops::Range<u32>| {
            ys.flat_map(|y| xs.clone().map(move |x| (x, y)))
                .filter(|&(x, y)| dark(&px[(y * w + x) as usize]))
                .count()
        };
        assert!(dark_in(250..550, 0..30) > 100, "title");
        assert!(dark_in(300..500, 460..500) > 50, "x label");
        assert!(dark_in(0..25, 150..350) > 50, "rotated y label");
        assert!(dark_in(0..800, 0..500) < 800 * 500 / 10);
        let dec = ::png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&p).unwrap()));
        let reader = dec.read_info().unwrap();
        let text: Vec<(&str, &str)> = reader
            .info()
            .uncompressed_latin1_text
            .iter()
            .map(|c| (c.keyword.as_str(), c.text.as_str()))
            .collect();
        assert!(text.iter().any(|&(k, v)| k == "Software" && v.starts_with("slowlight")), "{text:?}");
        assert!(text.contains(&("Title", "Probe time profiles")));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary left");
    }

    #[test]
    fn smallest_plot_with_gaps_and_small_values_is_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("small.png");
        let s = Series {
            name: String::new(),
            x: vec![0.0, 1.0, 2.0, 3.0, 4.0],
            y: vec![-1e-3, 2e-3, f64::NAN, 3e-3, 1e-3],
        };
        line_plot(&p, &[s], "tiny", "x", "y", 160, 120).unwrap();
        let (w, h, px) = read_png(&p);
        assert_eq!((w, h), (160, 120));
        assert!(px.iter().any(|q| q[2] > q[0] + 60), "the curve is drawn");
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
