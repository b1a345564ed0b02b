//! Labelled frames: contact sheets of a time sequence and time stamps
//! burnt into video frames.
//!
//! [`contact_sheet`] lays out equally sized 8-bit frames row by row,
//! `columns` across (clamped to 1..=frame count), each over a dark strip
//! holding its label (e.g. "t = 1.250 ns") in white, centred and cut to
//! the frame width; 2-pixel grey lines separate the cells and frame the
//! sheet. The strip is left out when no frame has a label. The text
//! ([`super::text`]) grows with the frame width: 13 pixels high up to
//! 312-pixel frames, a 24th of the width above, at most 28.
//! A frame shorter than `width` x `height` pixels is padded with black.
//! [`burn_label`] writes white-on-black text into a frame's top-left corner.

use super::text::{draw_text, text_size, Style};

const SEPARATOR: [u8; 3] = [96; 3];
const STRIP: [u8; 3] = [24; 3];
const TEXT: [u8; 3] = [255; 3];
const SEP_WIDTH: usize = 2;

/// Font height in pixels for labels of frames `width` pixels wide.
fn text_height(width: u32) -> f32 {
    (width as f32 / 24.0).clamp(13.0, 28.0)
}

/// The longest prefix of `text` at most `max_w` pixels wide at font height `size`.
fn fit(text: &str, max_w: u32, size: f32) -> &str {
    let mut end = 0;
    for (i, c) in text.char_indices() {
        let next = i + c.len_utf8();
        if text_size(&text[..next], size).0 > max_w {
            break;
        }
        end = next;
    }
    &text[..end]
}

/// A grid of `frames` (each `width` x `height`, row 0 at the top) with
/// `labels[i]` under frame `i` (missing labels are blank); returns the
/// sheet and its width and height. No frames (or a zero size) give an
/// empty 0 x 0 sheet.
pub fn contact_sheet(
    frames: &[&[[u8; 3]]],
    width: u32,
    height: u32,
    labels: &[String],
    columns: usize,
) -> (Vec<[u8; 3]>, u32, u32) {
    if frames.is_empty() || width == 0 || height == 0 {
        return (Vec::new(), 0, 0);
    }
    let (w, h) = (width as usize, height as usize);
    let cols = columns.clamp(1, frames.len());
    let rows = frames.len().div_ceil(cols);
    let size = text_height(width);
    let pad = (size / 4.0).round() as usize;
    let labelled = labels.iter().take(frames.len()).any(|l| !l.is_empty());
    let strip = if labelled {
        text_size("", size).1 as usize + 2 * pad
    } else {
        0
    };
    let (cell_w, cell_h) = (w + SEP_WIDTH, h + strip + SEP_WIDTH);
    let (sheet_w, sheet_h) = (cols * cell_w + SEP_WIDTH, rows * cell_h + SEP_WIDTH);
    let mut out = vec![SEPARATOR; sheet_w * sheet_h];

    for (i, frame) in frames.iter().enumerate() {
        let (x0, y0) = (
            SEP_WIDTH + (i % cols) * cell_w,
            SEP_WIDTH + (i / cols) * cell_h,
        );
        for y in 0..h {
            let dst = &mut out[(y0 + y) * sheet_w + x0..][..w];
            let src = frame.get(y * w..).unwrap_or(&[]);
            for (x, d) in dst.iter_mut().enumerate() {
                *d = src.get(x).copied().unwrap_or([0; 3]);
            }
        }
        if strip == 0 {
            continue;
        }
        for y in y0 + h..y0 + h + strip {
            out[y * sheet_w + x0..][..w].fill(STRIP);
        }
        let label = labels
            .get(i)
            .map_or("", |l| fit(l, width.saturating_sub(2 * pad as u32), size));
        let tw = text_size(label, size).0 as usize;
        let tx = x0 + (w - tw.min(w)) / 2;
        let ty = y0 + h + pad;
        draw_text(&mut out, (sheet_w as u32, sheet_h as u32), (tx as i32, ty as i32), label, &Style { size, color: TEXT, background: None });
    }
    (out, sheet_w as u32, sheet_h as u32)
}

/// Writes `text` in white on a black box into the top-left corner of a
/// `width` x `height` frame (clipped; never panics).
pub fn burn_label(frame: &mut [[u8; 3]], width: u32, height: u32, text: &str) {
    let size = text_height(width);
    let m = (size / 4.0).round() as i32;
    draw_text(frame, (width, height), (m, m), text, &Style { size, color: TEXT, background: Some([0; 3]) });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_places_frames_labels_and_separators() {
        let colours = [[200, 0, 0], [0, 200, 0], [0, 0, 200]];
        let frames: Vec<Vec<[u8; 3]>> = colours.iter().map(|&c| vec![c; 40 * 30]).collect();
        let refs: Vec<&[[u8; 3]]> = frames.iter().map(|f| f.as_slice()).collect();
        let labels: Vec<String> = ["t = 0.5", "t = 1.0", "t = 1.5 ns, much too long a label"]
            .map(String::from)
            .to_vec();
        let (img, w, h) = contact_sheet(&refs, 40, 30, &labels, 2);
        let strip = text_size("", 13.0).1 as usize + 2 * 3;
        assert_eq!(
            (w as usize, h as usize),
            (2 * 40 + 3 * 2, 2 * (30 + strip) + 3 * 2)
        );
        let at = |x: usize, y: usize| img[y * w as usize + x];
        assert_eq!(at(2, 2), colours[0]);
        assert_eq!(at(2 + 39, 2 + 29), colours[0]);
        assert_eq!(at(44, 2), colours[1]);
        assert_eq!(at(2, 2 + 30 + strip + 2), colours[2]);
        assert_eq!(at(0, 0), SEPARATOR);
        assert_eq!(at(42, 10), SEPARATOR, "vertical separator");
        assert_eq!(at(60, 60), SEPARATOR, "unused cell");
        // Each strip holds light text inside its padding, and the long
        // label is cut to its cell.
        let light = |p: [u8; 3]| p[0] > 128;
        for (x0, y0) in [(2usize, 32usize), (44, 32), (2, 32 + strip + 2 + 30)] {
            let count = |ys: std::ops::Range<usize>| {
                ys.flat_map(|y| (x0..x0 + 40).map(move |x| (x, y)))
                    .filter(|&(x, y)| light(at(x, y)))
                    .count()
            };
            assert!(count(y0..y0 + strip) > 20, "strip at {x0},{y0}");
            assert_eq!(count(y0..y0 + 2), 0, "top padding at {x0},{y0}");
            assert_eq!(at(x0, y0 + strip / 2), STRIP, "left padding at {x0},{y0}");
        }
        assert!((0..h as usize).all(|y| !light(at(42, y)) && !light(at(43, y))));
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(contact_sheet(&[], 4, 4, &[], 3), (Vec::new(), 0, 0));
        // A short frame is padded with black; no labels means no strip.
        let short = vec![[9u8; 3]; 5];
        let (img, w, h) = contact_sheet(&[&short], 4, 2, &[], 0);
        assert_eq!((w, h), (4 + 4, 2 + 4));
        assert_eq!(img[2 * 8 + 2], [9; 3]);
        assert_eq!(img[3 * 8 + 2], [9; 3]);
        assert_eq!(img[3 * 8 + 3], [0; 3]);
        assert_eq!(fit("abc", 0, 12.0), "");
        assert_eq!(fit("t = 1", 1000, 12.0), "t = 1");
        let cut = fit("t = 1.5 ns", 40, 12.0);
        assert!(cut.len() < 10 && text_size(cut, 12.0).0 <= 40, "{cut}");
    }

    #[test]
    fn burnt_label_is_in_the_corner() {
        let mut f = vec![[100u8; 3]; 64 * 32];
        burn_label(&mut f, 64, 32, "t = 2 ns");
        let at = |x: usize, y: usize| f[y * 64 + x];
        // Text at (3, 3), 13 pixels high, on a box 2 pixels wider all round.
        let bottom = 3 + text_size("", 13.0).1 as usize + 2;
        assert_eq!(at(1, 1), [0; 3], "box corner");
        assert_eq!((at(0, 1), at(1, 0)), ([100; 3], [100; 3]));
        assert_eq!(at(1, bottom - 1), [0; 3]);
        assert!(f[..bottom * 64].iter().filter(|p| p[0] > 128).count() > 20, "white text");
        assert!(f[bottom * 64..].iter().all(|&p| p == [100; 3]));
        burn_label(&mut f[..3], 64, 32, "x"); // short buffer: no panic
    }
}
