//! Anti-aliased text labels for 8-bit RGB images (contact sheets, colour
//! bars, video frames and plots), rasterised by `ab_glyph` from DejaVu Sans
//! (assets/fonts/DejaVuSans.ttf, Bitstream Vera licence beside it), which
//! is compiled into the binary so no system font is needed.
//!
//! Sizes are font heights in pixels (ascent to descent, `ab_glyph`'s
//! `PxScale`); one line of text is that high, with its baseline at the
//! ascent below the top. Glyphs are placed with kerning at sub-pixel x and
//! a whole-pixel baseline, which keeps small labels crisp; coverage is
//! raised to the power 0.7 before blending so their stems stay solid.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use std::sync::LazyLock;

/// The bundled font file, also registered with plotters ([`super::plot`]).
pub static FONT_DATA: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

static FONT: LazyLock<FontRef<'static>> =
    LazyLock::new(|| FontRef::try_from_slice(FONT_DATA).expect("the bundled font parses"));

/// Width (the advance, rounded up) and height in pixels of the one-line
/// `text` at font height `size`.
pub fn text_size(text: &str, size: f32) -> (u32, u32) {
    let font = FONT.as_scaled(size);
    (layout(text, size).1.ceil() as u32, font.height().ceil() as u32)
}

/// Each glyph of `text` with its pen x (kerned), and the total advance.
fn layout(text: &str, size: f32) -> (Vec<(ab_glyph::GlyphId, f32)>, f32) {
    let font = FONT.as_scaled(size);
    let mut out = Vec::with_capacity(text.len());
    let mut x = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            x += font.kern(p, id);
        }
        out.push((id, x));
        x += font.h_advance(id);
        prev = Some(id);
    }
    (out, x)
}

/// How a label is drawn: font height `size` in pixels, `color` blended by
/// glyph coverage, and with a `background` the line box widened by an
/// eighth of `size` on every side filled first.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    pub size: f32,
    pub color: [u8; 3],
    pub background: Option<[u8; 3]>,
}

/// Draws the one-line `text` in `style` with the top-left of its line box at
/// `(x, y)` into the `width` x `height` image `img` (row 0 at the top).
/// Pixels outside the image (or beyond `img.len()`) are skipped.
pub fn draw_text(img: &mut [[u8; 3]], (width, height): (u32, u32), (x, y): (i32, i32), text: &str, style: &Style) {
    let Style { size, color, background } = *style;
    let (w, h) = (width as i64, (height as i64).min(img.len() as i64 / (width.max(1) as i64)));
    let (x, y) = (x as i64, y as i64);
    if let Some(bg) = background {
        let (tw, th) = text_size(text, size);
        let m = (size / 8.0).ceil() as i64;
        for py in (y - m).max(0)..(y + th as i64 + m).min(h) {
            for px in (x - m).max(0)..(x + tw as i64 + m).min(w) {
                img[(py * w + px) as usize] = bg;
            }
        }
    }
    let font = FONT.as_scaled(size);
    let baseline = y as f32 + font.ascent().round();
    for (id, pen) in layout(text, size).0 {
        let glyph = id.with_scale_and_position(size, point(x as f32 + pen, baseline));
        let Some(outline) = FONT.outline_glyph(glyph) else {
            continue; // a space
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, a| {
            let (px, py) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
            if (0..w).contains(&px) && (0..h).contains(&py) {
                let d = &mut img[(py * w + px) as usize];
                // Raising the coverage keeps thin stems of small text from
                // washing out to grey.
                let a = a.clamp(0.0, 1.0).powf(0.7);
                *d = std::array::from_fn(|k| (d[k] as f32 * (1.0 - a) + color[k] as f32 * a + 0.5) as u8);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bounding box (x0, y0, x1, y1, exclusive) of pixels that differ from `bg`.
    fn ink_box(img: &[[u8; 3]], w: u32, bg: [u8; 3]) -> Option<(u32, u32, u32, u32)> {
        let mut b: Option<(u32, u32, u32, u32)> = None;
        for (i, &p) in img.iter().enumerate() {
            if p != bg {
                let (x, y) = (i as u32 % w, i as u32 / w);
                b = Some(match b {
                    None => (x, y, x + 1, y + 1),
                    Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1)),
                });
            }
        }
        b
    }

    #[test]
    fn text_lies_inside_its_measured_box() {
        let (tw, th) = text_size("t = 1.250 ns (W/m²)", 16.0);
        assert!((100..220).contains(&tw) && th == 16, "{tw}x{th}");
        let (w, h) = (tw + 20, th + 20);
        let mut img = vec![[0u8; 3]; (w * h) as usize];
        draw_text(&mut img, (w, h), (10, 10), "t = 1.250 ns (W/m²)", &Style { size: 16.0, color: [255; 3], background: None });
        let (x0, y0, x1, y1) = ink_box(&img, w, [0; 3]).expect("some ink");
        assert!(x0 >= 10 && y0 >= 10 && x1 <= 10 + tw + 1 && y1 <= 10 + th, "{:?}", (x0, y0, x1, y1));
        // The ink fills most of the box: not a stray pixel or a tiny glyph.
        assert!(x1 - x0 > tw * 9 / 10 && y1 - y0 > th * 6 / 10, "{:?} in {tw}x{th}", (x0, y0, x1, y1));
        assert!(img.contains(&[255; 3]), "stems are fully covered");
        // Wider text measures wider, larger text larger.
        assert!(text_size("0000", 16.0).0 > text_size("00", 16.0).0);
        assert!(text_size("x", 32.0).1 > 2 * text_size("x", 15.0).1);
        assert_eq!(text_size("", 12.0).0, 0);
    }

    #[test]
    fn clips_at_edges_and_fills_background() {
        let mut img = vec![[9u8; 3]; 12 * 6];
        // Mostly outside on every side; must neither panic nor wrap rows.
        for (x, y) in [(-8, -4), (9, 3), (-100, 100), (i32::MAX, i32::MIN)] {
            draw_text(&mut img, (12, 6), (x, y), "W8", &Style { size: 16.0, color: [255; 3], background: Some([1; 3]) });
        }
        draw_text(&mut img[..5], (12, 6), (0, 0), "X", &Style { size: 8.0, color: [7; 3], background: None });
        draw_text(&mut [], (0, 0), (0, 0), "X", &Style { size: 8.0, color: [7; 3], background: Some([1; 3]) });

        let (w, h) = (40u32, 30u32);
        let mut img = vec![[9u8; 3]; (w * h) as usize];
        draw_text(&mut img, (w, h), (8, 6), "H", &Style { size: 16.0, color: [255; 3], background: Some([0; 3]) });
        let (tw, th) = text_size("H", 16.0);
        // Box = line box + 2 pixels (16 / 8) on each side.
        let at = |x: u32, y: u32| img[(y * w + x) as usize];
        assert_eq!(at(6, 4), [0; 3]);
        assert_eq!(at(5, 4), [9; 3]);
        assert_eq!(at(6, 3), [9; 3]);
        assert_eq!(at(8 + tw + 1, 6 + th + 1), [0; 3]);
        assert_eq!(at(8 + tw + 2, 6 + th + 1), [9; 3]);
        // The letter's ink (brighter than both fills) stays inside the box.
        let ink: Vec<u32> = (0..w * h).filter(|&i| img[i as usize][0] > 9).collect();
        assert!(ink.iter().filter(|&&i| img[i as usize][0] > 128).count() > 20, "the H is drawn");
        assert!(ink.iter().all(|&i| (8..8 + tw + 1).contains(&(i % w)) && (6..6 + th).contains(&(i / w))));
    }
}
