//! A built-in 5x9 bitmap font for labels burnt into images (frame times,
//! colour-bar ticks, plot axes), so no system font library is needed.
//!
//! Glyphs are 5 pixels wide and 9 tall: rows 0-6 hold capitals and digits,
//! rows 7-8 descenders (g, j, p, q, y, comma, µ). Spacing is proportional:
//! each glyph advances by its ink width plus one pixel, a space by four,
//! and all digits are 5 wide so numbers line up in columns. `\n` starts a
//! new line [`LINE_HEIGHT`] pixels lower. Covered: printable ASCII plus
//! `µ ² ³ ° × ±`; any other character is drawn as `?`.
//!
//! `scale` multiplies every font pixel into a `scale` x `scale` block
//! (0 counts as 1). Drawing clips at the image edges and never panics.

/// Glyph rows, including the descender rows.
pub const GLYPH_HEIGHT: u32 = 9;
/// Distance between baselines of consecutive lines (unscaled).
pub const LINE_HEIGHT: u32 = GLYPH_HEIGHT + 2;

/// Packs "#..#. ..." rows (left pixel = bit 4) at compile time.
const fn rows(s: &str) -> [u8; 9] {
    let b = s.as_bytes();
    let mut out = [0u8; 9];
    let (mut i, mut row, mut col) = (0, 0, 0);
    while i < b.len() {
        match b[i] {
            b' ' => {
                row += 1;
                col = 0;
            }
            c => {
                if c == b'#' {
                    out[row] |= 1 << (4 - col);
                }
                col += 1;
            }
        }
        i += 1;
    }
    out
}

macro_rules! glyphs {
    ($($c:literal $s:literal)*) => { [$(($c, rows($s))),*] };
}

#[rustfmt::skip]
static GLYPHS: [(char, [u8; 9]); 100] = glyphs! {
    '!' "..#.. ..#.. ..#.. ..#.. ..#.. ..... ..#.."
    '"' ".#.#. .#.#. .#.#."
    '#' ".#.#. .#.#. ##### .#.#. ##### .#.#. .#.#."
    '$' "..#.. .#### #.#.. .###. ..#.# ####. ..#.."
    '%' "##... ##..# ...#. ..#.. .#... #..## ...##"
    '&' ".##.. #..#. #.#.. .#... #.#.# #..#. .##.#"
    '\'' "..#.. ..#.. .#..."
    '(' "...#. ..#.. .#... .#... .#... ..#.. ...#."
    ')' ".#... ..#.. ...#. ...#. ...#. ..#.. .#..."
    '*' "..... ..#.. #.#.# .###. #.#.# ..#.. ....."
    '+' "..... ..#.. ..#.. ##### ..#.. ..#.. ....."
    ',' "..... ..... ..... ..... ..... .##.. ..#.. .#..."
    '-' "..... ..... ..... .###. ..... ..... ....."
    '.' "..... ..... ..... ..... ..... .##.. .##.."
    '/' "....# ...#. ...#. ..#.. .#... .#... #...."
    '0' ".###. #...# #..## #.#.# ##..# #...# .###."
    '1' "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###."
    '2' ".###. #...# ....# ...#. ..#.. .#... #####"
    '3' "##### ...#. ..#.. ...#. ....# #...# .###."
    '4' "...#. ..##. .#.#. #..#. ##### ...#. ...#."
    '5' "##### #.... ####. ....# ....# #...# .###."
    '6' "..##. .#... #.... ####. #...# #...# .###."
    '7' "##### ....# ...#. ..#.. .#... .#... .#..."
    '8' ".###. #...# #...# .###. #...# #...# .###."
    '9' ".###. #...# #...# .#### ....# ...#. .##.."
    ':' "..... .##.. .##.. ..... .##.. .##.. ....."
    ';' "..... .##.. .##.. ..... .##.. ..#.. .#..."
    '<' "...#. ..#.. .#... #.... .#... ..#.. ...#."
    '=' "..... ..... ##### ..... ##### ..... ....."
    '>' ".#... ..#.. ...#. ....# ...#. ..#.. .#..."
    '?' ".###. #...# ....# ...#. ..#.. ..... ..#.."
    '@' ".###. #...# ....# .##.# #.#.# #.#.# .###."
    'A' ".###. #...# #...# ##### #...# #...# #...#"
    'B' "####. #...# #...# ####. #...# #...# ####."
    'C' ".###. #...# #.... #.... #.... #...# .###."
    'D' "###.. #..#. #...# #...# #...# #..#. ###.."
    'E' "##### #.... #.... ####. #.... #.... #####"
    'F' "##### #.... #.... ####. #.... #.... #...."
    'G' ".###. #...# #.... #.### #...# #...# .####"
    'H' "#...# #...# #...# ##### #...# #...# #...#"
    'I' ".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###."
    'J' "..### ...#. ...#. ...#. ...#. #..#. .##.."
    'K' "#...# #..#. #.#.. ##... #.#.. #..#. #...#"
    'L' "#.... #.... #.... #.... #.... #.... #####"
    'M' "#...# ##.## #.#.# #.#.# #...# #...# #...#"
    'N' "#...# #...# ##..# #.#.# #..## #...# #...#"
    'O' ".###. #...# #...# #...# #...# #...# .###."
    'P' "####. #...# #...# ####. #.... #.... #...."
    'Q' ".###. #...# #...# #...# #.#.# #..#. .##.#"
    'R' "####. #...# #...# ####. #.#.. #..#. #...#"
    'S' ".#### #.... #.... .###. ....# ....# ####."
    'T' "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#.."
    'U' "#...# #...# #...# #...# #...# #...# .###."
    'V' "#...# #...# #...# #...# #...# .#.#. ..#.."
    'W' "#...# #...# #...# #.#.# #.#.# #.#.# .#.#."
    'X' "#...# #...# .#.#. ..#.. .#.#. #...# #...#"
    'Y' "#...# #...# .#.#. ..#.. ..#.. ..#.. ..#.."
    'Z' "##### ....# ...#. ..#.. .#... #.... #####"
    '[' ".###. .#... .#... .#... .#... .#... .###."
    '\\' "#.... .#... .#... ..#.. ...#. ...#. ....#"
    ']' ".###. ...#. ...#. ...#. ...#. ...#. .###."
    '^' "..#.. .#.#. #...#"
    '_' "..... ..... ..... ..... ..... ..... ..... #####"
    '`' ".#... ..#.."
    'a' "..... ..... .###. ....# .#### #...# .####"
    'b' "#.... #.... #.##. ##..# #...# #...# ####."
    'c' "..... ..... .###. #.... #.... #...# .###."
    'd' "....# ....# .##.# #..## #...# #...# .####"
    'e' "..... ..... .###. #...# ##### #.... .###."
    'f' "..##. .#..# .#... ###.. .#... .#... .#..."
    'g' "..... ..... .#### #...# #...# #...# .#### ....# .###."
    'h' "#.... #.... #.##. ##..# #...# #...# #...#"
    'i' "..#.. ..... .##.. ..#.. ..#.. ..#.. .###."
    'j' "...#. ..... ..##. ...#. ...#. ...#. ...#. #..#. .##.."
    'k' "#.... #.... #..#. #.#.. ##... #.#.. #..#."
    'l' ".##.. ..#.. ..#.. ..#.. ..#.. ..#.. .###."
    'm' "..... ..... ##.#. #.#.# #.#.# #.#.# #.#.#"
    'n' "..... ..... #.##. ##..# #...# #...# #...#"
    'o' "..... ..... .###. #...# #...# #...# .###."
    'p' "..... ..... ####. #...# #...# #...# ####. #.... #...."
    'q' "..... ..... .#### #...# #...# #...# .#### ....# ....#"
    'r' "..... ..... #.##. ##..# #.... #.... #...."
    's' "..... ..... .###. #.... .###. ....# ####."
    't' ".#... .#... ###.. .#... .#... .#..# ..##."
    'u' "..... ..... #...# #...# #...# #..## .##.#"
    'v' "..... ..... #...# #...# #...# .#.#. ..#.."
    'w' "..... ..... #...# #...# #.#.# #.#.# .#.#."
    'x' "..... ..... #...# .#.#. ..#.. .#.#. #...#"
    'y' "..... ..... #...# #...# #...# #...# .#### ....# .###."
    'z' "..... ..... ##### ...#. ..#.. .#... #####"
    '{' "...#. ..#.. ..#.. .#... ..#.. ..#.. ...#."
    '|' "..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..#.."
    '}' ".#... ..#.. ..#.. ...#. ..#.. ..#.. .#..."
    '~' "..... ..... .#... #.#.# ...#. ..... ....."
    'µ' "..... ..... #...# #...# #...# #..## ###.# #.... #...."
    '²' ".##.. #..#. ..#.. .#... ####."
    '³' "###.. ...#. .##.. ...#. ###.."
    '°' ".##.. #..#. #..#. .##.."
    '×' "..... #...# .#.#. ..#.. .#.#. #...#"
    '±' "..#.. ..#.. ##### ..#.. ..#.. ..... #####"
};

/// Advance of a space (unscaled); other glyphs advance by ink width + 1.
const SPACE_WIDTH: u32 = 4;

/// Rows, first ink column and ink width of `c` (a space has no ink).
fn glyph(c: char) -> ([u8; 9], u32, u32) {
    if c == ' ' {
        return ([0; 9], 0, SPACE_WIDTH - 1);
    }
    let g = GLYPHS
        .iter()
        .find(|(k, _)| *k == c)
        .or_else(|| GLYPHS.iter().find(|(k, _)| *k == '?'))
        .map_or([0; 9], |(_, r)| *r);
    if c.is_ascii_digit() {
        return (g, 0, 5); // tabular figures
    }
    let mask = g.iter().fold(0u8, |m, r| m | r);
    // Bit 4 is column 0.
    let first = (mask.leading_zeros() - 3).min(4);
    let last = 4 - mask.trailing_zeros().min(4);
    (g, first, (last + 1).saturating_sub(first))
}

/// Ink width and height in pixels of `text` at `scale` (widest line; lines
/// are [`LINE_HEIGHT`] apart).
pub fn text_size(text: &str, scale: u32) -> (u32, u32) {
    let s = scale.max(1);
    let mut lines = 0;
    let mut widest = 0;
    for line in text.split('\n') {
        lines += 1;
        let w: u32 = line.chars().map(|c| glyph(c).2 + 1).sum();
        widest = widest.max(w.saturating_sub(1));
    }
    (widest * s, ((lines - 1) * LINE_HEIGHT + GLYPH_HEIGHT) * s)
}

/// Draws `text` with its top-left ink corner at (`x`, `y`) into the
/// `width` x `height` image `img` (row 0 at the top). With a `background`,
/// the text's box, widened by one font pixel on every side, is filled
/// first. Pixels outside the image (or beyond `img.len()`) are skipped.
#[allow(clippy::too_many_arguments)] // mirrors the usual (image, position, text, style) call
pub fn draw_text(
    img: &mut [[u8; 3]],
    width: u32,
    height: u32,
    x: i32,
    y: i32,
    text: &str,
    scale: u32,
    color: [u8; 3],
    background: Option<[u8; 3]>,
) {
    let s = scale.max(1) as i64;
    let (w, h) = (
        width as i64,
        (height as i64).min(img.len() as i64 / (width.max(1) as i64)),
    );
    let mut fill = |x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]| {
        for py in y0.max(0)..y1.min(h) {
            for px in x0.max(0)..x1.min(w) {
                img[(py * w + px) as usize] = c;
            }
        }
    };
    let (x, y) = (x as i64, y as i64);
    if let Some(bg) = background {
        let (tw, th) = text_size(text, scale);
        fill(x - s, y - s, x + tw as i64 + s, y + th as i64 + s, bg);
    }
    for (line_no, line) in text.split('\n').enumerate() {
        let top = y + line_no as i64 * LINE_HEIGHT as i64 * s;
        let mut left = x;
        for c in line.chars() {
            let (rows, first, ink) = glyph(c);
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..ink {
                    if bits & (1 << (4 - first - col)) != 0 {
                        let px = left + col as i64 * s;
                        let py = top + r as i64 * s;
                        fill(px, py, px + s, py + s, color);
                    }
                }
            }
            left += (ink + 1) as i64 * s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn render(text: &str, scale: u32) -> (Vec<[u8; 3]>, u32, u32) {
        let (w, h) = text_size(text, scale);
        let mut img = vec![[0u8; 3]; (w * h) as usize];
        draw_text(&mut img, w, h, 0, 0, text, scale, [255; 3], None);
        (img, w, h)
    }

    fn ascii(img: &[[u8; 3]], w: u32) -> Vec<String> {
        img.chunks(w as usize)
            .map(|r| r.iter().map(|p| if p[0] > 0 { '#' } else { '.' }).collect())
            .collect()
    }

    #[test]
    fn glyphs_render_as_drawn_with_proportional_spacing() {
        // "1.5": the digit one (5 wide), a 2-wide period, a 1-pixel gap each.
        let (img, w, h) = render("1.5", 1);
        assert_eq!((w, h), (5 + 1 + 2 + 1 + 5, 9));
        let rows = ascii(&img, w);
        assert_eq!(rows[0], "..#......#####");
        assert_eq!(rows[5], "..#...##.#...#");
        assert_eq!(rows[6], ".###..##..###.");
        assert_eq!(rows[7], "..............");
    }

    #[test]
    fn scale_multiplies_pixels_and_descenders_reach_row_8() {
        let (img, w, h) = render("y", 2);
        assert_eq!((w, h), (10, 18));
        let rows = ascii(&img, w);
        assert_eq!(rows[16], "..######..");
        assert_eq!(rows[17], "..######..");
        assert_eq!(rows[0], "..........");
    }

    #[test]
    fn every_glyph_has_ink_and_unknown_chars_fall_back() {
        for (c, rows) in GLYPHS.iter() {
            assert!(rows.iter().any(|&r| r != 0), "{c:?} is blank");
        }
        assert_eq!(render("\u{2603}", 1).0, render("?", 1).0);
        assert_eq!(
            text_size("ab\ncde", 1),
            (5 + 1 + 5 + 1 + 5, LINE_HEIGHT + 9)
        );
        assert_eq!(text_size("", 3), (0, 27));
    }

    #[test]
    fn clips_at_edges_and_fills_background() {
        let mut img = vec![[9u8; 3]; 12 * 6];
        // Mostly outside on every side; must neither panic nor wrap rows.
        for (x, y) in [(-8, -4), (9, 3), (-100, 100), (i32::MAX, i32::MIN)] {
            draw_text(&mut img, 12, 6, x, y, "W8", 2, [255; 3], Some([1; 3]));
        }
        // Short buffer for the stated size and zero width are tolerated too.
        draw_text(&mut img[..5], 12, 6, 0, 0, "X", 1, [7; 3], None);
        draw_text(&mut [], 0, 0, 0, 0, "X", 1, [7; 3], Some([1; 3]));

        let mut img = vec![[9u8; 3]; 10 * 12];
        draw_text(&mut img, 10, 12, 2, 2, "-", 1, [255; 3], Some([0; 3]));
        // Box = ink (3x9) + 1 pixel margin: columns 1..=5, rows 1..=11.
        let at = |x: usize, y: usize| img[y * 10 + x];
        assert_eq!(at(1, 1), [0; 3]);
        assert_eq!(at(5, 11), [0; 3]);
        assert_eq!(at(6, 5), [9; 3]);
        assert_eq!(at(0, 5), [9; 3]);
        assert_eq!((at(2, 5), at(4, 5), at(2, 4)), ([255; 3], [255; 3], [0; 3]));
    }
}
