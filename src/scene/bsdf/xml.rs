//! The reader of LBNL WindowElement BSDF files (the facts from Radiance's
//! bsdf.c, bsdf_m.c and bsdf_t.c; the XML syntax by roxmltree).
//!
//! Read: `Optical/Layer` with `Material/Thickness` (unit attribute),
//! `DataDefinition/IncidentDataStructure` (`Columns`, `Rows`,
//! `TensorTree3`, `TensorTree4`), custom `AngleBasis` blocks, and every
//! `WavelengthData` (`Visible`, and `CIE-X`/`CIE-Z` for Klems or
//! `CIE-u`/`CIE-v` for trees; others are skipped as Radiance does) with its
//! `WavelengthDataBlock`s. Ignored, as Radiance's renderer does: the MGF
//! `Geometry`, `Width`/`Height`, names, emissivities, `ScatteringDataType`.
//!
//! Stricter than Radiance: a block with a missing or unknown
//! `WavelengthDataDirection`, and `ScatteringData` with more values than the
//! bases need, are errors. Every error is `file:line: what was expected`.

use super::{Basis, BsdfFile, Distribution, KlemsMatrix, Node, Ring, Sides, TensorTree};
use roxmltree::{Document, Node as XNode};
use std::path::Path;

/// A problem in a BSDF file, at a line.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}: {msg}")]
pub struct BsdfError {
    pub file: String,
    pub line: u32,
    pub msg: String,
}

/// Reads the BSDF file at `path`.
pub fn load(path: &Path) -> Result<BsdfFile, BsdfError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| BsdfError { file: name.clone(), line: 0, msg: format!("cannot read: {e}") })?;
    parse(&text, &name)
}

/// Reads BSDF XML text; `name` is the file name for messages.
pub fn parse(text: &str, name: &str) -> Result<BsdfFile, BsdfError> {
    let doc = Document::parse(text).map_err(|e| BsdfError { file: name.into(), line: e.pos().row, msg: format!("malformed XML: {e}") })?;
    let r = Reader { doc: &doc, name };
    r.file()
}

struct Reader<'a, 'i> {
    doc: &'a Document<'i>,
    name: &'a str,
}

/// The first child element named `tag` (local name, any namespace).
fn child<'a, 'i>(n: XNode<'a, 'i>, tag: &str) -> Option<XNode<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn children<'a, 'i: 'a>(n: XNode<'a, 'i>, tag: &'a str) -> impl Iterator<Item = XNode<'a, 'i>> + 'a {
    n.children().filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

fn text<'a>(n: XNode<'a, '_>) -> &'a str {
    n.text().unwrap_or("").trim()
}

/// Metres per unit (bsdf.c's `to_meters`).
fn to_meters(unit: Option<&str>) -> Option<f64> {
    let Some(u) = unit else { return Some(1.0) };
    Some(match u.to_ascii_lowercase().as_str() {
        "meter" => 1.0,
        "foot" => 0.3048,
        "inch" => 0.0254,
        "centimeter" => 0.01,
        "millimeter" => 0.001,
        _ => return None,
    })
}

/// Which part of the data a wavelength block fills.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Channel {
    Y,
    /// CIE X (Klems) or u′ (trees).
    C1,
    /// CIE Z (Klems) or v′ (trees).
    C2,
}

/// The Radiance side a `WavelengthDataDirection` names (front and back swapped from WINDOW's).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    Rf,
    Rb,
    Tf,
    Tb,
}

const DIRECTIONS: &str = "'Transmission Front', 'Transmission Back', 'Reflection Front' or 'Reflection Back'";

fn slot<T>(s: &mut Sides<T>, side: Side) -> &mut Option<T> {
    match side {
        Side::Rf => &mut s.rf,
        Side::Rb => &mut s.rb,
        Side::Tf => &mut s.tf,
        Side::Tb => &mut s.tb,
    }
}

/// Y, X and Z (or u′, v′) data of one side, with the line of the Y block.
struct Parts<T> {
    y: Option<(T, u32)>,
    c1: Option<T>,
    c2: Option<T>,
}

impl<T> Default for Parts<T> {
    fn default() -> Self {
        Parts { y: None, c1: None, c2: None }
    }
}

impl<'a, 'i> Reader<'a, 'i> {
    fn err(&self, n: XNode, msg: impl Into<String>) -> BsdfError {
        self.err_at(n.range().start, msg)
    }

    fn err_at(&self, offset: usize, msg: impl Into<String>) -> BsdfError {
        BsdfError { file: self.name.into(), line: self.doc.text_pos_at(offset).row, msg: msg.into() }
    }

    fn need(&self, parent: XNode<'a, 'i>, tag: &str) -> Result<XNode<'a, 'i>, BsdfError> {
        child(parent, tag).ok_or_else(|| self.err(parent, format!("<{}> has no <{tag}>", parent.tag_name().name())))
    }

    fn file(&self) -> Result<BsdfFile, BsdfError> {
        let root = self.doc.root_element();
        if root.tag_name().name() != "WindowElement" {
            return Err(self.err(root, format!("top-level element is <{}>, expected <WindowElement>", root.tag_name().name())));
        }
        if let Some(ft) = child(root, "FileType") {
            if text(ft) != "BSDF" {
                return Err(self.err(ft, format!("FileType is '{}', expected 'BSDF'", text(ft))));
            }
        }
        let optical = self.need(root, "Optical")?;
        let layer = self.need(optical, "Layer")?;
        let thickness_m = self.thickness(layer)?;
        let def = self.need(layer, "DataDefinition")?;
        let ids = self.need(def, "IncidentDataStructure")?;
        let data = match text(ids).to_ascii_lowercase().as_str() {
            "columns" => Distribution::Klems(Box::new(self.klems(layer, def, false)?)),
            "rows" => Distribution::Klems(Box::new(self.klems(layer, def, true)?)),
            "tensortree3" => Distribution::Tree(Box::new(self.trees(layer, 3)?)),
            "tensortree4" => Distribution::Tree(Box::new(self.trees(layer, 4)?)),
            other => {
                return Err(self.err(ids, format!("IncidentDataStructure '{other}' is not supported (expected Columns, Rows, TensorTree3 or TensorTree4)")))
            }
        };
        Ok(BsdfFile { path: self.name.into(), thickness_m, data })
    }

    fn thickness(&self, layer: XNode) -> Result<f64, BsdfError> {
        let Some(t) = child(layer, "Material").and_then(|m| child(m, "Thickness")) else { return Ok(0.0) };
        let unit = t.attribute("unit");
        let k = to_meters(unit).ok_or_else(|| self.err(t, format!("unknown unit '{}' (expected meter, foot, inch, centimeter or millimeter)", unit.unwrap_or(""))))?;
        if text(t).is_empty() {
            return Ok(0.0); // as Radiance's atof: genBSDF writes empty ones
        }
        let v: f64 = text(t).parse().map_err(|_| self.err(t, format!("Thickness '{}' is not a number", text(t))))?;
        if v < 0.0 {
            return Err(self.err(t, format!("negative Thickness {v}")));
        }
        Ok(v * k)
    }

    /// The channel of a `WavelengthData`, `None` for those Radiance skips.
    fn channel(&self, wd: XNode, c1: &str, c2: &str) -> Option<Channel> {
        let w = child(wd, "Wavelength").map(text).unwrap_or("");
        match w {
            _ if w.eq_ignore_ascii_case("Visible") => Some(Channel::Y),
            _ if w.eq_ignore_ascii_case(c1) => Some(Channel::C1),
            _ if w.eq_ignore_ascii_case(c2) => Some(Channel::C2),
            _ => None,
        }
    }

    fn side(&self, block: XNode) -> Result<Side, BsdfError> {
        let d = self.need(block, "WavelengthDataDirection")?;
        Ok(match text(d).to_ascii_lowercase().as_str() {
            "transmission front" => Side::Tb,
            "transmission back" => Side::Tf,
            "reflection front" => Side::Rb,
            "reflection back" => Side::Rf,
            other => return Err(self.err(d, format!("WavelengthDataDirection '{other}' (expected {DIRECTIONS})"))),
        })
    }

    /// Every data block of the layer by side and channel.
    fn blocks<T>(
        &self,
        layer: XNode<'a, 'i>,
        names: (&str, &str),
        mut read: impl FnMut(XNode<'a, 'i>) -> Result<T, BsdfError>,
    ) -> Result<[Parts<T>; 4], BsdfError> {
        let mut parts: [Parts<T>; 4] = Default::default();
        for wd in children(layer, "WavelengthData") {
            let Some(ch) = self.channel(wd, names.0, names.1) else { continue };
            for block in children(wd, "WavelengthDataBlock") {
                let side = self.side(block)?;
                let v = read(block)?;
                let p = &mut parts[side as usize];
                match ch {
                    Channel::Y => p.y = Some((v, block.range().start as u32)),
                    Channel::C1 => p.c1 = Some(v),
                    Channel::C2 => p.c2 = Some(v),
                }
            }
        }
        Ok(parts)
    }

    fn klems(&self, layer: XNode<'a, 'i>, def: XNode<'a, 'i>, rows_incident: bool) -> Result<Sides<KlemsMatrix>, BsdfError> {
        let mut bases: Vec<Basis> = Vec::new();
        for ab in children(def, "AngleBasis") {
            let b = self.basis(ab)?;
            if Basis::standard(&b.name).is_none() && !bases.iter().any(|o| o.name.eq_ignore_ascii_case(&b.name)) {
                bases.push(b);
            }
        }
        let find = |block: XNode<'a, 'i>, tag: &str| -> Result<Basis, BsdfError> {
            let n = self.need(block, tag)?;
            let name = text(n);
            Basis::standard(name)
                .or_else(|| bases.iter().find(|b| b.name.eq_ignore_ascii_case(name)).cloned())
                .ok_or_else(|| self.err(n, format!("{tag} '{name}' is not a known basis (LBNL/Klems Full, Half, Quarter, or an AngleBasis defined in DataDefinition)")))
        };
        let parts = self.blocks(layer, ("CIE-X", "CIE-Z"), |block| {
            let inc = find(block, "ColumnAngleBasis")?;
            let out = find(block, "RowAngleBasis")?;
            let (ni, no) = (inc.len(), out.len());
            let sd = self.need(block, "ScatteringData")?;
            let what = format!(
                "ScatteringData of '{}'",
                child(block, "WavelengthDataDirection").map(text).unwrap_or("")
            );
            let n = ni.checked_mul(no).ok_or_else(|| self.err(sd, format!("{what}: bases of {ni} and {no} patches are too large")))?;
            let vals = self.numbers(sd, &what, n)?;
            let mut y = vec![0.0f32; ni * no];
            for (k, v) in vals.into_iter().enumerate() {
                // Radiance's matrix is y[o·ninc + i]; Columns already run over i.
                let at = if rows_incident { (k % no) * ni + k / no } else { k };
                y[at] = v;
            }
            Ok(KlemsMatrix { inc, out, y, xz: None })
        })?;
        let mut sides = Sides::default();
        for (i, p) in parts.into_iter().enumerate() {
            let Some((mut m, _)) = p.y else { continue };
            if let (Some(x), Some(z)) = (p.c1, p.c2) {
                let same = |o: &KlemsMatrix| o.inc == m.inc && o.out == m.out;
                if same(&x) && same(&z) {
                    m.xz = Some((x.y, z.y));
                }
            }
            *slot(&mut sides, [Side::Rf, Side::Rb, Side::Tf, Side::Tb][i]) = Some(m);
        }
        Ok(sides)
    }

    /// An `AngleBasis` block: its name and, for a custom basis, its rings.
    fn basis(&self, ab: XNode) -> Result<Basis, BsdfError> {
        let name_node = self.need(ab, "AngleBasisName")?;
        let name = text(name_node).to_string();
        if name.is_empty() {
            return Err(self.err(name_node, "empty AngleBasisName"));
        }
        if let Some(b) = Basis::standard(&name) {
            return Ok(b); // Radiance assumes a standard name means the standard basis.
        }
        let mut rings: Vec<Ring> = Vec::new();
        for bb in children(ab, "AngleBasisBlock") {
            let num = |parent: XNode, tag: &str| -> Result<f64, BsdfError> {
                let n = self.need(parent, tag)?;
                text(n).parse().map_err(|_| self.err(n, format!("{tag} '{}' is not a number", text(n))))
            };
            let bounds = self.need(bb, "ThetaBounds")?;
            let hi = num(bounds, "UpperTheta")?;
            let lo = match rings.last() {
                None => 0.0,
                Some(prev) => {
                    let lo = num(bounds, "LowerTheta")?;
                    if (lo - prev.theta1).abs() > 1e-6 * prev.theta1.abs().max(1.0) {
                        return Err(self.err(bounds, format!("LowerTheta {lo} of basis '{name}' differs from the previous UpperTheta {}", prev.theta1)));
                    }
                    lo
                }
            };
            let np = self.need(bb, "nPhis")?;
            let nphis: u32 = text(np).parse().map_err(|_| self.err(np, format!("nPhis '{}' is not a positive integer", text(np))))?;
            if nphis == 0 || (nphis == 1 && lo > 1e-6) {
                return Err(self.err(np, format!("nPhis {nphis} is not allowed for a ring from {lo}° (1 only at the pole)")));
            }
            if hi <= lo || hi > 90.0 + 1e-6 {
                return Err(self.err(bounds, format!("UpperTheta {hi} of basis '{name}' must lie in ({lo}, 90]")));
            }
            rings.push(Ring { theta0: lo, theta1: hi, nphis });
        }
        match rings.last() {
            None => Err(self.err(ab, format!("basis '{name}' has no AngleBasisBlock"))),
            Some(r) if (r.theta1 - 90.0).abs() > 1e-6 => Err(self.err(ab, format!("basis '{name}' ends at {}°, expected 90°", r.theta1))),
            _ => Ok(Basis { name, rings }),
        }
    }

    /// The text of `n` and the byte offset where it starts in the file.
    fn body(&self, n: XNode<'a, 'i>) -> (&'a str, usize) {
        match n.first_child().filter(|c| c.is_text()) {
            Some(t) => (t.text().unwrap_or(""), t.range().start),
            None => ("", n.range().start),
        }
    }

    /// Exactly `count` reals separated by white space or commas; negative ones become 0 (as Radiance).
    fn numbers(&self, n: XNode<'a, 'i>, what: &str, count: usize) -> Result<Vec<f32>, BsdfError> {
        let (s, start) = self.body(n);
        // A value takes at least 2 bytes: a count the text cannot hold reserves no more than it can.
        let mut out = Vec::with_capacity(count.min(s.len() / 2 + 1));
        for (off, tok) in tokens(s) {
            let v: f32 = tok.parse().map_err(|_| self.err_at(start + off, format!("{what}: '{}' is not a number", clip(tok))))?;
            out.push(v.max(0.0));
        }
        if out.len() != count {
            return Err(self.err(n, format!("{what} has {} values, the bases need {count}", out.len())));
        }
        Ok(out)
    }

    fn trees(&self, layer: XNode<'a, 'i>, ndim: u8) -> Result<Sides<TensorTree>, BsdfError> {
        let parts = self.blocks(layer, ("CIE-u", "CIE-v"), |block| {
            let ab = self.need(block, "AngleBasis")?;
            if !text(ab).eq_ignore_ascii_case("LBNL/Shirley-Chiu") {
                return Err(self.err(ab, format!("AngleBasis '{}' of a tensor tree (expected LBNL/Shirley-Chiu)", text(ab))));
            }
            let sd = self.need(block, "ScatteringData")?;
            let (s, start) = self.body(sd);
            let mut p = TreeParser { s, pos: 0, ndim, depth: 0 };
            let node = p.node().map_err(|(off, msg)| self.err_at(start + off, format!("ScatteringData: {msg}")))?;
            p.skip_space();
            if p.pos < s.len() {
                return Err(self.err_at(start + p.pos, "ScatteringData: extra characters after the tree"));
            }
            Ok(node)
        })?;
        let mut sides = Sides::default();
        for (i, p) in parts.into_iter().enumerate() {
            let Some((y, _)) = p.y else { continue };
            let uv = p.c1.zip(p.c2);
            *slot(&mut sides, [Side::Rf, Side::Rb, Side::Tf, Side::Tb][i]) = Some(TensorTree { ndim, y, uv });
        }
        Ok(sides)
    }
}

/// Words separated by white space or commas, with their byte offsets.
fn tokens(s: &str) -> impl Iterator<Item = (usize, &str)> {
    s.split(|c: char| c.is_whitespace() || c == ',').filter(|t| !t.is_empty()).map(move |t| (t.as_ptr() as usize - s.as_ptr() as usize, t))
}

fn clip(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Nested `{ }` lists of a tensor tree (bsdf_t.c's `load_tree_data`).
struct TreeParser<'s> {
    s: &'s str,
    pos: usize,
    ndim: u8,
    depth: u32,
}

/// Deeper nesting cannot come from a real tree (2^40 cells a side).
const MAX_DEPTH: u32 = 40;

impl TreeParser<'_> {
    fn skip_space(&mut self) {
        let rest = &self.s[self.pos..];
        self.pos += rest.len() - rest.trim_start().len();
    }

    fn eat(&mut self, c: u8) -> bool {
        self.skip_space();
        if self.s.as_bytes().get(self.pos) == Some(&c) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn node(&mut self) -> Result<Node, (usize, String)> {
        if !self.eat(b'{') {
            return Err((self.pos, "expected '{'".into()));
        }
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err((self.pos, format!("tree nested more than {MAX_DEPTH} deep")));
        }
        self.skip_space();
        let node = if self.s.as_bytes().get(self.pos) == Some(&b'{') {
            let n = 1usize << self.ndim;
            let mut kids = Vec::with_capacity(n);
            for _ in 0..n {
                kids.push(self.node()?);
            }
            Node::Branch(kids)
        } else {
            let start = self.pos;
            let end = self.s[start..].find(['{', '}']).map_or(self.s.len(), |k| start + k);
            let mut values = Vec::new();
            for (off, tok) in tokens(&self.s[start..end]) {
                let v: f32 = tok.parse().map_err(|_| (start + off, format!("'{}' is not a number", clip(tok))))?;
                values.push(v.max(0.0));
            }
            let nd = self.ndim as u32;
            let log2 = (0..=(30 / nd)).find(|k| 1usize << (k * nd) == values.len());
            let Some(log2) = log2 else {
                return Err((start, format!("a leaf grid of {} values (expected 2^{nd}k values: 1, {}, {}, ... for a {nd}-dimensional tree)", values.len(), 1 << nd, 1 << (2 * nd))));
            };
            self.pos = end;
            Node::Grid { log2: log2 as u8, values }
        };
        if !self.eat(b'}') {
            return Err((self.pos, format!("expected '}}' after {} children", 1 << self.ndim)));
        }
        self.eat(b',');
        self.depth -= 1;
        Ok(node)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn klems_doc(structure: &str, bases: &str, blocks: &str) -> String {
        format!(
            "<?xml version=\"1.0\"?>\n<WindowElement xmlns=\"http://windows.lbl.gov\">\n<FileType>BSDF</FileType>\n<Optical><Layer>\n\
             <Material><Thickness unit=\"Millimeter\">3</Thickness></Material>\n\
             <DataDefinition><IncidentDataStructure>{structure}</IncidentDataStructure>\n{bases}</DataDefinition>\n{blocks}</Layer></Optical></WindowElement>\n"
        )
    }

    const TWO: &str = "<AngleBasis><AngleBasisName>Two</AngleBasisName>\n\
        <AngleBasisBlock><Theta>0</Theta><nPhis>1</nPhis><ThetaBounds><LowerTheta>0</LowerTheta><UpperTheta>45</UpperTheta></ThetaBounds></AngleBasisBlock>\n\
        <AngleBasisBlock><Theta>60</Theta><nPhis>2</nPhis><ThetaBounds><LowerTheta>45</LowerTheta><UpperTheta>90</UpperTheta></ThetaBounds></AngleBasisBlock>\n\
        </AngleBasis>\n";

    fn block(dir: &str, basis: &str, data: &str) -> String {
        format!(
            "<WavelengthDataBlock><WavelengthDataDirection>{dir}</WavelengthDataDirection>\n\
             <ColumnAngleBasis>{basis}</ColumnAngleBasis><RowAngleBasis>{basis}</RowAngleBasis>\n\
             <ScatteringData>{data}</ScatteringData></WavelengthDataBlock>\n"
        )
    }

    fn wd(w: &str, blocks: &str) -> String {
        format!("<WavelengthData><Wavelength unit=\"Integral\">{w}</Wavelength>\n{blocks}</WavelengthData>\n")
    }

    fn err(s: &str) -> String {
        parse(s, "t.xml").unwrap_err().to_string()
    }

    #[test]
    fn custom_basis_columns_and_rows_give_the_same_matrix() {
        let data_cols = "1 2 3\n4 5 6\n7 8 -9"; // a line per outgoing patch
        let data_rows = "1 4 7\n2 5 8\n3 6 -9"; // a line per incident patch
        for (s, d) in [("Columns", data_cols), ("Rows", data_rows)] {
            let f = parse(&klems_doc(s, TWO, &wd("Visible", &block("Reflection Back", "Two", d))), "t.xml").unwrap();
            assert_eq!(f.thickness_m, 0.003);
            let Distribution::Klems(sides) = f.data else { panic!() };
            let m = sides.rf.expect("Reflection Back is Radiance's front reflection");
            assert!(sides.rb.is_none() && sides.tf.is_none() && sides.tb.is_none());
            assert_eq!(m.inc.rings, vec![Ring { theta0: 0.0, theta1: 45.0, nphis: 1 }, Ring { theta0: 45.0, theta1: 90.0, nphis: 2 }]);
            // y[o·3 + i]: incident patch 1 to outgoing patch 0 is 2; negatives are 0.
            assert_eq!(m.y, vec![1., 2., 3., 4., 5., 6., 7., 8., 0.], "{s}");
        }
    }

    #[test]
    fn directions_map_to_radiance_sides_and_colour_is_kept() {
        let b = |d| block(d, "LBNL/Klems Quarter", &"0.5 ".repeat(41 * 41));
        let all = [b("Transmission Front"), b("Transmission Back"), b("Reflection Front")].concat();
        let doc = klems_doc("Columns", "", &[wd("Visible", &all), wd("CIE-X", &b("Transmission Front")), wd("CIE-Z", &b("Transmission Front")), wd("Solar", &b("Reflection Back"))].concat());
        let Distribution::Klems(s) = parse(&doc, "t.xml").unwrap().data else { panic!() };
        assert!(s.tb.as_ref().unwrap().xz.is_some() && s.tf.as_ref().unwrap().xz.is_none());
        assert!(s.rb.is_some() && s.rf.is_none(), "a Solar block is skipped");
    }

    #[test]
    fn errors_name_the_file_the_line_and_what_was_expected() {
        assert_eq!(err("<WindowElement><Optical>\n</WindowElement>"), "t.xml:2: malformed XML: expected 'Optical' tag, not 'WindowElement' at 2:1");
        let good = wd("Visible", &block("Reflection Back", "LBNL/Klems Quarter", &"1 ".repeat(41 * 41)));
        assert_eq!(err(&klems_doc("Diagonal", "", &good)), "t.xml:6: IncidentDataStructure 'diagonal' is not supported (expected Columns, Rows, TensorTree3 or TensorTree4)");
        let bad_basis = wd("Visible", &block("Reflection Back", "LBNL/Klems Eighth", "1"));
        assert_eq!(
            err(&klems_doc("Columns", "", &bad_basis)),
            "t.xml:10: ColumnAngleBasis 'LBNL/Klems Eighth' is not a known basis (LBNL/Klems Full, Half, Quarter, or an AngleBasis defined in DataDefinition)"
        );
        let short = wd("Visible", &block("Transmission Front", "LBNL/Klems Quarter", "1 2 3"));
        assert_eq!(err(&klems_doc("Columns", "", &short)), "t.xml:11: ScatteringData of 'Transmission Front' has 3 values, the bases need 1681");
        let word = wd("Visible", &block("Transmission Front", "Two", "1 2 3\n4 x 6\n7 8 9"));
        assert_eq!(err(&klems_doc("Columns", TWO, &word)), "t.xml:16: ScatteringData of 'Transmission Front': 'x' is not a number");
        let dir = wd("Visible", &block("Sideways", "Two", "1"));
        assert_eq!(
            err(&klems_doc("Columns", TWO, &dir)),
            "t.xml:13: WavelengthDataDirection 'sideways' (expected 'Transmission Front', 'Transmission Back', 'Reflection Front' or 'Reflection Back')"
        );
        let no_dir = wd("Visible", "<WavelengthDataBlock><ScatteringData>1</ScatteringData></WavelengthDataBlock>\n");
        assert_eq!(err(&klems_doc("Columns", TWO, &no_dir)), "t.xml:13: <WavelengthDataBlock> has no <WavelengthDataDirection>");
        let gap = TWO.replace("<LowerTheta>45", "<LowerTheta>40");
        assert_eq!(err(&klems_doc("Columns", &gap, &good)), "t.xml:9: LowerTheta 40 of basis 'Two' differs from the previous UpperTheta 45");
        assert_eq!(err(&klems_doc("Columns", &TWO.replace("<nPhis>2", "<nPhis>1"), &good)), "t.xml:9: nPhis 1 is not allowed for a ring from 45° (1 only at the pole)");
        assert_eq!(err(&klems_doc("Columns", "", &good).replace("Millimeter", "furlong")), "t.xml:5: unknown unit 'furlong' (expected meter, foot, inch, centimeter or millimeter)");
        assert_eq!(err("<Other/>"), "t.xml:1: top-level element is <Other>, expected <WindowElement>");
    }

    fn tree_doc(ndim: u8, data: &str) -> String {
        format!(
            "<WindowElement><Optical><Layer><DataDefinition><IncidentDataStructure>TensorTree{ndim}</IncidentDataStructure></DataDefinition>\n\
             <WavelengthData><Wavelength>Visible</Wavelength><WavelengthDataBlock>\n\
             <WavelengthDataDirection>Transmission Front</WavelengthDataDirection><AngleBasis>LBNL/Shirley-Chiu</AngleBasis>\n\
             <ScatteringData>{data}</ScatteringData></WavelengthDataBlock></WavelengthData></Layer></Optical></WindowElement>"
        )
    }

    #[test]
    fn tensor_trees_nest_branches_and_grids() {
        let data = "{\n { 1 2 3 4 5 6 7 8 }, {0.5} {0.5} {0.5} {0.5} {0.5} {0.5}\n { -1 } }";
        let Distribution::Tree(s) = parse(&tree_doc(3, data), "t.xml").unwrap().data else { panic!() };
        let t = s.tb.unwrap();
        assert_eq!(t.ndim, 3);
        let Node::Branch(kids) = &t.y else { panic!() };
        assert_eq!(kids.len(), 8);
        assert_eq!(kids[0], Node::Grid { log2: 1, values: vec![1., 2., 3., 4., 5., 6., 7., 8.] });
        assert_eq!(kids[7], Node::Grid { log2: 0, values: vec![0.0] });
        let e = parse(&tree_doc(3, "{ 1 2 3 }"), "t.xml").unwrap_err().to_string();
        assert_eq!(e, "t.xml:4: ScatteringData: a leaf grid of 3 values (expected 2^3k values: 1, 8, 64, ... for a 3-dimensional tree)");
        let e = parse(&tree_doc(4, "{ {1} {1} \n {1} }"), "t.xml").unwrap_err().to_string();
        assert_eq!(e, "t.xml:5: ScatteringData: expected '{'");
        let e = parse(&tree_doc(3, "{ 1 } }"), "t.xml").unwrap_err().to_string();
        assert_eq!(e, "t.xml:4: ScatteringData: extra characters after the tree");
        let e = parse(&tree_doc(3, &"{".repeat(50)), "t.xml").unwrap_err().to_string();
        assert!(e.contains("nested more than 40 deep"), "{e}");
    }

    #[test]
    fn a_huge_custom_basis_is_an_error_without_a_huge_allocation() {
        // Two rings of 4294967295 patches: the square matrix's size overflows 64 bits.
        let big = "<AngleBasis><AngleBasisName>Big</AngleBasisName>\n\
            <AngleBasisBlock><nPhis>4294967295</nPhis><ThetaBounds><UpperTheta>45</UpperTheta></ThetaBounds></AngleBasisBlock>\n\
            <AngleBasisBlock><nPhis>4294967295</nPhis><ThetaBounds><LowerTheta>45</LowerTheta><UpperTheta>90</UpperTheta></ThetaBounds></AngleBasisBlock>\n\
            </AngleBasis>\n";
        let e = err(&klems_doc("Columns", big, &wd("Visible", &block("Reflection Back", "Big", "1 2"))));
        assert_eq!(e, "t.xml:15: ScatteringData of 'Reflection Back': bases of 8589934590 and 8589934590 patches are too large");
        let one = "<WavelengthDataBlock><WavelengthDataDirection>Reflection Back</WavelengthDataDirection>\n\
                   <ColumnAngleBasis>Big</ColumnAngleBasis><RowAngleBasis>LBNL/Klems Quarter</RowAngleBasis>\n\
                   <ScatteringData>1 2</ScatteringData></WavelengthDataBlock>\n";
        let e = err(&klems_doc("Columns", big, &wd("Visible", one)));
        assert_eq!(e, "t.xml:15: ScatteringData of 'Reflection Back' has 2 values, the bases need 352187318190");
    }

    #[test]
    fn minimal_template_has_no_data_structure() {
        let e = load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bsdf/minimalBSDFt.xml"))).unwrap_err();
        assert!(e.to_string().ends_with("minimalBSDFt.xml:14: <DataDefinition> has no <IncidentDataStructure>"), "{e}");
    }

    proptest::proptest! {
        /// Arbitrary text, and good files cut short or with a byte changed, give errors or data, never a panic.
        #[test]
        fn never_panics(junk in ".{0,300}", cut in 0usize..4000, at in 0usize..4000, b in 0u8..128) {
            let _ = parse(&junk, "j.xml");
            let good = klems_doc("Columns", TWO, &wd("Visible", &block("Reflection Back", "Two", "1 2 3 4 5 6 7 8 9")));
            let _ = parse(&good[..cut.min(good.len())], "c.xml");
            let mut bytes = good.clone().into_bytes();
            let k = at % bytes.len();
            bytes[k] = b;
            if let Ok(s) = String::from_utf8(bytes) {
                let _ = parse(&s, "m.xml");
            }
            let tree = tree_doc(3, "{ {1 2 3 4 5 6 7 8} {1} {1} {1} {1} {1} {1} {1} }");
            let _ = parse(&tree[..cut.min(tree.len())], "t.xml");
        }
    }
}
