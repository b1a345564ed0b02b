//! False-colour pictures of scalar images (time of peak, first arrival,
//! photon density) with a labelled colour bar, for writing as PNG.
//!
//! [`false_color`] maps each value through viridis ([`super::colormap`]):
//! `lo` is the dark purple end, `hi` the yellow end, values outside are
//! clamped. Non-finite values (no data, e.g. a pixel light never reached)
//! are black, and a "no data" swatch then appears in the legend. Below the
//! image, on white, comes a horizontal bar with round ticks (at most one
//! per 50 pixels of image width, 3 to 6; [`super::plot::ticks`]) labelled
//! by `tick_format`, and the quantity's `label` (with its unit) under it. The canvas is widened, with
//! the image centred, when the image is too narrow for the labels.
//! If `hi <= lo` (or either is not finite) every finite value gets the
//! middle colour and the bar shows one tick at `lo`.
//! A `values` slice shorter than `width` x `height` leaves the remaining
//! pixels as no data; extra values are ignored.

use super::colormap::colormap;
use super::text::{draw_text, text_size, Style};
use super::plot;

const WHITE: [u8; 3] = [255; 3];
const BLACK: [u8; 3] = [0; 3];
const NO_DATA: &str = "no data";

/// The false-colour image with its colour bar, and the new width and height.
pub fn false_color(
    values: &[f32],
    width: u32,
    height: u32,
    lo: f32,
    hi: f32,
    label: &str,
    tick_format: impl Fn(f32) -> String,
) -> (Vec<[u8; 3]>, u32, u32) {
    let valid_range = lo.is_finite() && hi.is_finite() && hi > lo;
    let to_t = |v: f32| {
        if valid_range {
            (v - lo) / (hi - lo)
        } else {
            0.5
        }
    };
    let n = width as usize * height as usize;
    let has_no_data = n > values.len() || values[..n].iter().any(|v| !v.is_finite());

    // Layout unit in pixels; the text is 13 of them high.
    let s = (1 + width / 500).min(4);
    let si = s as i64;
    let size = 13.0 * s as f32;
    let (ticks, step) = if valid_range {
        // Fewer ticks on narrow images, whose labels would need a wider canvas.
        let t = plot::ticks(lo as f64, hi as f64, (width / 50).clamp(3, 6) as usize);
        let step = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
        (t, step)
    } else {
        let t: Vec<f64> = [lo as f64].into_iter().filter(|v| v.is_finite()).collect();
        (t, 0.0)
    };
    let tick_labels: Vec<String> = ticks.iter().map(|&t| tick_format(t as f32)).collect();
    let widest_tick = tick_labels
        .iter()
        .map(|l| text_size(l, size).0)
        .max()
        .unwrap_or(0) as i64;
    let label_w = text_size(label, size).0 as i64;
    let line_h = text_size("", size).1 as i64;
    let swatch = 10 * si;
    let no_data_text_w = text_size(NO_DATA, size).0 as i64;
    // Gap, swatch, gap, text, right margin.
    let no_data_w = if has_no_data {
        8 * si + swatch + 3 * si + no_data_text_w + 6 * si
    } else {
        0
    };
    let margin = (6 * si).max(widest_tick / 2 + 2 * si);
    // Adjacent tick labels need their width plus a gap between them.
    let min_bar = if step > 0.0 {
        ((widest_tick + 6 * si) as f64 * (hi as f64 - lo as f64) / step).ceil() as i64
    } else {
        0
    };
    let canvas_w = (width as i64)
        .max(label_w + no_data_w + 12 * si)
        .max(2 * margin + min_bar.max(60 * si));
    let (bar_h, tick_len) = (12 * si, 3 * si);
    let bar_top = height as i64 + 6 * si;
    let tick_text_top = bar_top + bar_h + tick_len + si;
    let label_top = tick_text_top + line_h + 2 * si;
    let canvas_h = label_top + line_h + 4 * si;
    let (cw, ch) = (canvas_w as u32, canvas_h as u32);

    let mut out = vec![WHITE; canvas_w as usize * canvas_h as usize];
    let x_off = ((canvas_w - width as i64) / 2) as usize;
    for y in 0..height as usize {
        let row = &mut out[y * canvas_w as usize + x_off..][..width as usize];
        for (x, px) in row.iter_mut().enumerate() {
            *px = match values.get(y * width as usize + x) {
                Some(&v) if v.is_finite() => colormap(to_t(v)),
                _ => BLACK,
            };
        }
    }

    let (bar_x0, bar_x1) = (margin, canvas_w - margin);
    let bar_len = (bar_x1 - bar_x0 - 1).max(1) as f32;
    for x in bar_x0..bar_x1 {
        let c = if valid_range {
            colormap((x - bar_x0) as f32 / bar_len)
        } else {
            colormap(0.5)
        };
        for y in bar_top..bar_top + bar_h {
            out[(y * canvas_w + x) as usize] = c;
        }
    }
    for (&t, text) in ticks.iter().zip(&tick_labels) {
        let x = if valid_range {
            bar_x0 + ((t as f32 - lo) / (hi - lo) * bar_len).round() as i64
        } else {
            (bar_x0 + bar_x1) / 2
        };
        let x = x.clamp(bar_x0, bar_x1 - si);
        for y in bar_top + bar_h..bar_top + bar_h + tick_len {
            for dx in 0..si {
                out[(y * canvas_w + x + dx) as usize] = BLACK;
            }
        }
        let tw = text_size(text, size).0 as i64;
        let tx = (x + si / 2 - tw / 2) as i32;
        draw_text(&mut out, (cw, ch), (tx, tick_text_top as i32), text, &Style { size, color: BLACK, background: None });
    }

    // The label is centred in the room the no-data swatch leaves.
    let label_room = canvas_w - no_data_w;
    let lx = ((label_room - label_w) / 2).max(2 * si) as i32;
    draw_text(&mut out, (cw, ch), (lx, label_top as i32), label, &Style { size, color: BLACK, background: None });
    if has_no_data {
        let sx = canvas_w - 6 * si - no_data_text_w - 3 * si - swatch;
        let top = label_top + (line_h - swatch) / 2;
        for y in top..top + swatch {
            for x in sx..sx + swatch {
                out[(y * canvas_w + x) as usize] = BLACK;
            }
        }
        let tx = (sx + swatch + 3 * si) as i32;
        draw_text(&mut out, (cw, ch), (tx, label_top as i32), NO_DATA, &Style { size, color: BLACK, background: None });
    }
    (out, cw, ch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    #[test]
    fn maps_values_and_draws_bar_with_round_ticks() {
        let (w, h) = (600u32, 40u32);
        // Left half ramps 0..10 ns along x, right half is no data.
        let values: Vec<f32> = (0..w * h)
            .map(|i| {
                let x = i % w;
                if x < w / 2 {
                    x as f32 * 10.0 / (w / 2 - 1) as f32
                } else {
                    f32::NAN
                }
            })
            .collect();
        let asked = RefCell::new(Vec::new());
        let (img, cw, ch) = false_color(&values, w, h, 0.0, 10.0, "time of peak (ns)", |t| {
            asked.borrow_mut().push(t);
            format!("{t:.1}")
        });
        assert_eq!(cw, w, "wide image keeps its width");
        assert!(ch > h + 40 && img.len() == (cw * ch) as usize);
        assert_eq!(*asked.borrow(), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);

        let at = |x: u32, y: u32| img[(y * cw + x) as usize];
        assert_eq!(at(0, 5), colormap(0.0));
        assert_eq!(at(w / 2 - 1, 5), colormap(1.0));
        let (got, want) = (at(150, 5), colormap(150.0 / 299.0));
        assert!(
            (0..3).all(|k| got[k].abs_diff(want[k]) <= 1),
            "{got:?} {want:?}"
        );
        assert_eq!(at(w - 1, h - 1), BLACK);
        // A row through the bar (12 px below the image at scale 2, 24 px
        // high) runs from the low to the high colour.
        let bar_y = h + 12 + 6;
        let bar: Vec<[u8; 3]> = (0..cw)
            .map(|x| at(x, bar_y))
            .filter(|&p| p != WHITE)
            .collect();
        assert_eq!(bar.first(), Some(&colormap(0.0)));
        assert_eq!(bar.last(), Some(&colormap(1.0)));
        // Text (black) below the bar: tick labels, label and the no-data swatch.
        let black_below = img[((bar_y + 12) * cw) as usize..]
            .iter()
            .filter(|&&p| p == BLACK)
            .count();
        assert!(black_below > 500, "{black_below}");
    }

    #[test]
    fn narrow_image_is_centred_on_a_wider_canvas() {
        let values = vec![1.0f32; 8 * 8];
        let (img, cw, ch) = false_color(&values, 8, 8, 0.0, 2.0, "first arrival (ns)", |t| {
            t.to_string()
        });
        assert!(cw > 8, "{cw}");
        let x0 = (cw - 8) / 2;
        assert_eq!(img[(3 * cw + x0) as usize], colormap(0.5));
        assert_eq!(img[(3 * cw + x0 - 1) as usize], WHITE);
        assert_eq!(img.len(), (cw * ch) as usize);
        // No "no data" swatch: nothing black left of the label's row end except text.
        assert!(img[..(8 * cw) as usize].iter().all(|&p| p != BLACK));
    }

    #[test]
    fn degenerate_range_and_short_input_do_not_panic() {
        let (img, cw, ch) = false_color(&[5.0; 3], 4, 2, 5.0, 5.0, "", |t| format!("{t}"));
        let x0 = (cw - 4) / 2;
        assert_eq!(img[x0 as usize], colormap(0.5));
        assert_eq!(
            img[(cw + x0 + 3) as usize],
            BLACK,
            "missing value is no data"
        );
        assert_eq!(img.len(), (cw * ch) as usize);
        let (img, cw, ch) = false_color(&[], 0, 0, f32::NAN, f32::INFINITY, "x", |_| String::new());
        assert_eq!(img.len(), (cw * ch) as usize);
    }
}
