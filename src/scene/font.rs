//! Radiance's vector fonts (`.fnt`, src/common/font.c) and the text of
//! the `brighttext`, `colortext` and `mixtext` primitives (src/rt/text.c):
//! layout of the lines and the test whether a point lies inside a glyph.
//!
//! # Font files
//! Integers separated by white space, `#` comments as in data files. Per
//! glyph: its character code (1 to 255), its number of vertices n (0 for
//! a space), then n (x, y) pairs in 0 ..= 255, y up. A glyph's polygon is
//! closed (last vertex to first). Fonts are found on RAYPATH.
//!
//! # Text primitives
//! ```text
//! mod brighttext id  2 fontfile textfile         | N+2 fontfile . word1 .. wordN
//! 0
//! 11+ Ax Ay Az  Rx Ry Rz  Dx Dy Dz  foreground background  [spacing]
//! mod colortext id   (same strings)
//! 0
//! 15+ Ax Ay Az  Rx Ry Rz  Dx Dy Dz  fr fg fb  br bg bb  [spacing]
//! mod mixtext id  4+ foremod backmod fontfile textfile | fontfile . words..
//! 0
//! 9+ Ax Ay Az  Rx Ry Rz  Dx Dy Dz  [spacing]
//! ```
//! A is the upper left corner of the first character, R the step to the
//! next character, D the step to the next line. Text from a file is one
//! line per file line; the words of a single line are joined by one
//! space. Spacing 0 (or none) gives every character the same cell;
//! positive spacing s spaces characters proportionally with a gap of s
//! (in character widths) and negative s squeezes them to a gap of |s|.
//! As in Radiance, a given spacing (even 0) makes the horizontal unit the
//! font's mean glyph width plus 255|s| instead of 255. The point tested is
//! the hit in the primitive's frame (Radiance's `rop` through the
//! inverse transform); the caller provides it.

use super::data::{locate, DataError, Words};
use std::path::Path;
use std::sync::Arc;

/// Radiance's `FTINY`.
const FTINY: f64 = 1e-6;

/// One glyph: its polygon and extent (Radiance starts the extent at 128,
/// so it always contains 128; kept for the same layout).
#[derive(Clone, Debug, PartialEq)]
pub struct Glyph {
    pub left: u8,
    pub right: u8,
    pub top: u8,
    pub bottom: u8,
    /// (x, y) vertices; empty for a space.
    pub verts: Vec<[u8; 2]>,
}

/// A vector font.
#[derive(Clone, Debug, PartialEq)]
pub struct Font {
    /// Glyphs by character code (0 is never defined).
    glyphs: Vec<Option<Glyph>>,
    /// Mean width and height of the glyphs with an area.
    pub mwidth: i32,
    pub mheight: i32,
}

impl Font {
    /// Reads font `name`, found on RAYPATH or beside the scene.
    pub fn read(name: &str, scene_dir: Option<&Path>) -> Result<Font, DataError> {
        let path = locate(name, scene_dir, "font file")?;
        let text = std::fs::read(&path).map_err(|e| DataError::File {
            file: path.display().to_string(),
            msg: format!("cannot read font file: {e}"),
        })?;
        Font::parse(&text, &path.display().to_string())
    }

    /// Parses the text of a font file; `name` is used in errors.
    pub fn parse(text: &[u8], name: &str) -> Result<Font, DataError> {
        let mut w = Words::new(text, name);
        let mut glyphs: Vec<Option<Glyph>> = vec![None; 256];
        let (mut wsum, mut hsum, mut ngly) = (0u32, 0u32, 0u32);
        while let Some(word) = w.next_word()? {
            let gn: i64 = word.parse().map_err(|_| w.error(format!("expected a character code (an integer), found '{word}'")))?;
            if !(1..=255).contains(&gn) {
                return Err(w.error(format!("character code {gn} (expected 1 to 255)")));
            }
            let slot = &mut glyphs[gn as usize];
            if slot.is_some() {
                return Err(w.error(format!("duplicate character ({gn})")));
            }
            let nv = w.int(&format!("the number of vertices of character {gn}"))?;
            if !(0..=32000).contains(&nv) {
                return Err(w.error(format!("bad number of vertices ({nv}) for character {gn}")));
            }
            let mut g = Glyph { left: 128, right: 128, top: 128, bottom: 128, verts: Vec::with_capacity(nv as usize) };
            for _ in 0..nv {
                let mut xy = [0u8; 2];
                for (k, c) in xy.iter_mut().enumerate() {
                    let v = w.int(&format!("a vertex of character {gn}"))?;
                    if !(0..=255).contains(&v) {
                        return Err(w.error(format!("bad vertex ({v}) for character {gn} (expected 0 to 255)")));
                    }
                    *c = v as u8;
                    // font.c's `if below … else if above`, from 128.
                    let (lo, hi) = if k == 0 { (&mut g.left, &mut g.right) } else { (&mut g.bottom, &mut g.top) };
                    if *c < *lo {
                        *lo = *c;
                    } else if *c > *hi {
                        *hi = *c;
                    }
                }
                g.verts.push(xy);
            }
            if g.right != g.left && g.top != g.bottom {
                ngly += 1;
                wsum += (g.right - g.left) as u32;
                hsum += (g.top - g.bottom) as u32;
            }
            glyphs[gn as usize] = Some(g);
        }
        let mean = |sum: u32| sum.checked_div(ngly).unwrap_or(0) as i32;
        let (mwidth, mheight) = (mean(wsum), mean(hsum));
        Ok(Font { glyphs, mwidth, mheight })
    }

    /// The glyph of byte `c`, if the font has one.
    pub fn glyph(&self, c: u8) -> Option<&Glyph> {
        self.glyphs[c as usize].as_ref()
    }

    /// Radiance's `uniftext`: every character with a glyph takes 255.
    fn uniform(&self, line: &[u8], sp: &mut [i32]) -> i32 {
        sp[0] = 0;
        let mut len = 0;
        for (k, &c) in line.iter().enumerate() {
            sp[k + 1] = if self.glyph(c).is_some() { 255 } else { 0 };
            len += sp[k + 1];
        }
        len
    }

    /// Radiance's `squeeztext`: glyphs `cis` apart (a space takes the mean
    /// width).
    fn squeeze(&self, line: &[u8], sp: &mut [i32], cis: i32) -> i32 {
        let mut linelen = 0;
        let (mut t, mut s) = (0usize, 0usize);
        let mut gp = None;
        // Leading characters without a glyph.
        while t < line.len() {
            t += 1;
            gp = self.glyph(line[t - 1]);
            if gp.is_some() {
                break;
            }
            sp[s] = 0;
            s += 1;
        }
        let cis = cis / 2;
        sp[s] = cis;
        while let Some(g) = gp {
            if !g.verts.is_empty() {
                sp[s] += cis - g.left as i32;
                linelen += sp[s];
                s += 1;
                sp[s] = g.right as i32 + cis;
            } else {
                linelen += sp[s];
                s += 1;
                sp[s] = self.mwidth;
            }
            gp = None;
            while t < line.len() {
                t += 1;
                gp = self.glyph(line[t - 1]);
                if gp.is_some() {
                    break;
                }
                linelen += sp[s];
                s += 1;
                sp[s] = 0;
            }
        }
        sp[s] += cis;
        linelen + sp[s]
    }

    /// Radiance's `proptext`: squeezed, then each word (a glyph with the
    /// spaces after it, up to `nsi` of them) stretched to the target
    /// width `mwidth + cis` per character.
    fn proportional(&self, line: &[u8], sp: &mut [i32], cis: i32, nsi: usize) -> i32 {
        self.squeeze(line, sp, cis);
        let at = |k: usize| line.get(k).and_then(|&c| self.glyph(c));
        let mut width = sp[0];
        let mut s = 1usize;
        let mut t = 0usize;
        while t < line.len() {
            let (mut len, mut alen) = (0i32, 0i32);
            let mut nsp = s;
            let mut end = t;
            let mut tab = t;
            while end < line.len() {
                tab = end + 1;
                alen += sp[nsp];
                nsp += 1;
                if at(end).is_some() {
                    while at(tab).is_some_and(|g| g.verts.is_empty()) {
                        alen += sp[nsp];
                        nsp += 1;
                        tab += 1;
                    }
                    len += (tab - end) as i32;
                }
                if nsi > 0 && tab - end > nsi {
                    break;
                }
                end = tab;
            }
            len *= self.mwidth + cis;
            width += len;
            len -= alen;
            while s < nsp {
                let a = len / (nsp - s) as i32;
                sp[s] += a;
                s += 1;
                len -= a;
            }
            t = tab;
        }
        width
    }
}

/// Radiance's `inglyph`: is (x, y), in glyph units [0, 255), inside `g`?
/// Crossings of the ray towards +x with the polygon's edges, vertices
/// moved by half a unit so that no comparison is an equality.
fn inglyph(x: f64, y: f64, g: &Glyph) -> bool {
    let (xl, yl) = (x as i32, y as i32);
    if (g.left as i32) > xl || (g.right as i32) <= xl || (g.bottom as i32) > yl || (g.top as i32) <= yl {
        return false;
    }
    let (xlb, ylb) = (xl << 1 | 1, yl << 1 | 1);
    let n = g.verts.len();
    let mut ncross = 0u32;
    for k in 0..n {
        let p0 = g.verts[(k + n - 1) % n].map(i32::from);
        let p1 = g.verts[k].map(i32::from);
        if ((p0[1] << 1) > ylb) != ((p1[1] << 1) > ylb) {
            let tv = ((p0[0] << 1) > xlb) as u32 | (((p1[0] << 1) > xlb) as u32) << 1;
            if tv == 3 {
                ncross += 1;
            } else if tv != 0 {
                let side = (p0[1] as f64 - y) * (p1[0] as f64 - x) > (p0[0] as f64 - x) * (p1[1] as f64 - y);
                ncross += ((p1[1] > p0[1]) ^ side) as u32;
            }
        }
    }
    ncross & 1 == 1
}

/// One line of text and its character spacing.
#[derive(Clone, Debug, PartialEq)]
struct Line {
    bytes: Vec<u8>,
    /// `spc[0]` the lead, `spc[k + 1]` the advance after byte k.
    spc: Vec<i32>,
    width: i32,
}

/// Laid-out text: where its glyphs are in space.
#[derive(Clone, Debug, PartialEq)]
pub struct Text {
    font: Arc<Font>,
    lines: Vec<Line>,
    anchor: [f64; 3],
    /// The dual vectors of R and D: `v·right` counts characters along R,
    /// `v·down` lines along D.
    right: [f64; 3],
    down: [f64; 3],
    /// Horizontal units per character step.
    xscale: f64,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Text {
    /// Lays out `lines` in `font` from anchor `a` with character step `r`
    /// and line step `d`; `spacing` is the optional last real argument.
    /// Fails for parallel or zero motion vectors.
    pub fn new(font: Arc<Font>, lines: Vec<Vec<u8>>, a: [f64; 3], r: [f64; 3], d: [f64; 3], spacing: Option<f64>) -> Result<Text, String> {
        let dxr = cross(d, r);
        let mut right = cross(dxr, d);
        let n = dot(right, right);
        if n <= FTINY * FTINY * FTINY * FTINY {
            return Err("illegal motion vector (R and D are parallel or zero)".into());
        }
        let k = dot(d, d) / n;
        right = right.map(|c| c * k);
        let mut down = cross(r, dxr);
        let k = dot(r, r) / dot(down, down);
        down = down.map(|c| c * k);
        let cis = (spacing.unwrap_or(0.0) * 255.0) as i32;
        let lines = lines
            .into_iter()
            .map(|bytes| {
                let mut spc = vec![0i32; bytes.len() + 1];
                let width = match cis {
                    c if c < 0 => font.squeeze(&bytes, &mut spc, -c),
                    c if c > 0 => font.proportional(&bytes, &mut spc, c, 3),
                    _ => font.uniform(&bytes, &mut spc),
                };
                Line { bytes, spc, width }
            })
            .collect();
        let xscale = match spacing {
            Some(s) => font.mwidth as f64 + 255.0 * s.abs(),
            None => 255.0,
        };
        Ok(Text { font, lines, anchor: a, right, down, xscale })
    }

    /// Radiance's `intext`: is `p` (in the primitive's frame) inside a glyph?
    pub fn inside(&self, p: [f64; 3]) -> bool {
        let v = [p[0] - self.anchor[0], p[1] - self.anchor[1], p[2] - self.anchor[2]];
        let mut x = dot(v, self.right) * self.xscale;
        let mut h = x as i32;
        let y = dot(v, self.down);
        let i = y as i32;
        if x < 0.0 || y < 0.0 {
            return false;
        }
        x -= h as f64;
        let y = ((i + 1) as f64 - y) * 255.0;
        let Some(line) = self.lines.get(i as usize) else { return false };
        if h >= line.width {
            return false;
        }
        for (k, &adv) in line.spc.iter().enumerate() {
            h -= adv;
            if h < 0 {
                break;
            }
            if h < 255 {
                if let Some(g) = line.bytes.get(k).and_then(|&c| self.font.glyph(c)) {
                    if inglyph(h as f64 + x, y, g) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// The lines of a text primitive from its strings after the font: one
/// string names a text file (found on RAYPATH, read as Radiance's `fgets`
/// with a 512-byte buffer does), several are one line of words.
pub fn text_lines(strings: &[String], scene_dir: Option<&Path>) -> Result<Vec<Vec<u8>>, DataError> {
    match strings {
        [] => Err(DataError::NotFound("a text primitive needs a text file or words after its font".into())),
        [file] => {
            let path = locate(file, scene_dir, "text file")?;
            let text = std::fs::read(&path).map_err(|e| DataError::File {
                file: path.display().to_string(),
                msg: format!("cannot read text file: {e}"),
            })?;
            let mut lines = Vec::new();
            for l in text.split_inclusive(|&b| b == b'\n') {
                for chunk in l.chunks(511) {
                    lines.push(chunk.strip_suffix(b"\n").unwrap_or(chunk).to_vec());
                }
            }
            Ok(lines)
        }
        [_, words @ ..] => Ok(vec![words.join(" ").into_bytes()]),
    }
}

/// `brighttext` and `colortext`: the foreground colour inside the glyphs,
/// the background colour elsewhere.
#[derive(Clone, Debug, PartialEq)]
pub struct TextPattern {
    pub text: Text,
    pub foreground: [f64; 3],
    pub background: [f64; 3],
}

impl TextPattern {
    /// From a primitive's arguments: `colour` is false for `brighttext`
    /// (11+ reals), true for `colortext` (15+ reals); `strings` are the
    /// string arguments (font, then text file or `.` and words); `font`
    /// loads a font by name (so that the caller may share loaded fonts).
    pub fn from_args(
        colour: bool,
        strings: &[String],
        reals: &[f64],
        scene_dir: Option<&Path>,
        font: &mut dyn FnMut(&str) -> Result<Arc<Font>, DataError>,
    ) -> Result<TextPattern, String> {
        let nreal = if colour { 15 } else { 11 };
        let kind = if colour { "colortext" } else { "brighttext" };
        if strings.len() < 2 || reals.len() < nreal {
            return Err(format!(
                "{kind} needs 2 or more strings (font, text file or words) and {nreal} or more reals, got {} and {}",
                strings.len(),
                reals.len()
            ));
        }
        let lines = text_lines(&strings[1..], scene_dir).map_err(|e| e.to_string())?;
        let f = font(&strings[0]).map_err(|e| e.to_string())?;
        let v = |k: usize| [reals[k], reals[k + 1], reals[k + 2]];
        let text = Text::new(f, lines, v(0), v(3), v(6), reals.get(nreal).copied())?;
        let (foreground, background) = if colour { (v(9), v(12)) } else { ([reals[9]; 3], [reals[10]; 3]) };
        Ok(TextPattern { text, foreground, background })
    }

    /// The colour factor at `p` (in the primitive's frame).
    pub fn value(&self, p: [f64; 3]) -> [f64; 3] {
        if self.text.inside(p) {
            self.foreground
        } else {
            self.background
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::data::reference::{close, reference};

    fn dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data")
    }

    fn helvet() -> Arc<Font> {
        Arc::new(Font::read(dir().join("helvet.fnt").to_str().unwrap(), None).unwrap())
    }

    /// A case's primitive line: (type, strings, reals).
    fn primitive(name: &str) -> (String, Vec<String>, Vec<f64>) {
        let rad = std::fs::read_to_string(dir().join(format!("{name}.rad"))).unwrap();
        let w: Vec<&str> = rad.split_whitespace().collect();
        let ns: usize = w[3].parse().unwrap();
        let strings = w[4..4 + ns].iter().map(|s| s.to_string()).collect();
        let nr: usize = w[5 + ns].parse().unwrap();
        let reals = w[6 + ns..6 + ns + nr].iter().map(|s| s.parse().unwrap()).collect();
        (w[1].to_string(), strings, reals)
    }

    #[test]
    fn text_patterns_match_rtrace() {
        let f = helvet();
        let dirp = dir();
        for case in ["text_line", "text_file", "text_prop", "text_squeeze", "text_zero", "colortext"] {
            let (ty, strings, reals) = primitive(case);
            let mut load = |_: &str| Ok(f.clone());
            let pat = TextPattern::from_args(ty == "colortext", &strings, &reals, Some(&dirp), &mut load).unwrap();
            let refs = reference(case);
            let mut fore = 0;
            for (x, y, want) in &refs {
                let got = pat.value([*x, *y, 0.0]);
                fore += (got == pat.foreground) as usize;
                assert!(close(got, *want), "{case} at ({x}, {y}): {got:?} vs rtrace {want:?}");
            }
            // Both sides of the glyphs are exercised.
            assert!(fore > 100 && fore < refs.len() - 100, "{case}: {fore} of {} inside", refs.len());
        }
    }

    #[test]
    fn font_and_text_errors() {
        let e = Font::parse(b"65 3 0 0 10 0 300 5", "f.fnt").unwrap_err().to_string();
        assert_eq!(e, "f.fnt:1: bad vertex (300) for character 65 (expected 0 to 255)");
        let e = Font::parse(b"65 0\n65 0", "f.fnt").unwrap_err().to_string();
        assert_eq!(e, "f.fnt:2: duplicate character (65)");
        let e = Font::parse(b"\n\n256 0", "f.fnt").unwrap_err().to_string();
        assert_eq!(e, "f.fnt:3: character code 256 (expected 1 to 255)");
        let f = Arc::new(Font::parse(b"65 0", "f.fnt").unwrap());
        let e = Text::new(f, vec![], [0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], None).unwrap_err();
        assert!(e.starts_with("illegal motion vector"));
    }

    #[test]
    fn a_square_glyph_is_inside_where_it_covers() {
        // One glyph 'A': the square 0..255 (minus the outer unit), a cell
        // of 1 x 1 along R = x, D = -y from (0, 0).
        let f = Arc::new(Font::parse(b"65 4 10 10 245 10 245 245 10 245", "sq.fnt").unwrap());
        let t = Text::new(f, vec![b"AA".to_vec()], [0.0; 3], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], None).unwrap();
        assert!(t.inside([0.5, -0.5, 0.0]));
        assert!(t.inside([1.5, -0.5, 0.0]));
        assert!(!t.inside([0.02, -0.5, 0.0]));
        assert!(!t.inside([2.5, -0.5, 0.0]));
        assert!(!t.inside([0.5, 0.5, 0.0]));
        assert!(!t.inside([0.5, -1.5, 0.0]));
    }
}
