//! Radiance octree files (`.oct`, written by `oconv`), read as scene input.
//!
//! Format (Radiance's src/common/readoct.c, sceneio.c, portio.c and
//! doc/filefmts.md "Octree Format"):
//!
//! * a text header of lines, ending with an empty line; it must hold
//!   `FORMAT=Radiance_octree`;
//! * a 2-byte magic number, 283 + the size of an object index: 285, 287 or
//!   291 (2, 4 or 8 bytes);
//! * the enclosing cube: 4 NUL-terminated ASCII numbers (min x y z, size);
//! * the scene file names, each NUL-terminated, ending with an empty string
//!   (none in a frozen octree);
//! * the object count (an index-sized integer);
//! * the tree in pre-order: node byte 0 (empty), 1 (full: a count, then that
//!   many object indices) or 2 (tree: 8 children). It is skipped: slowlight
//!   builds its own BVH;
//! * for a frozen octree (`oconv -f`), the objects: the table of type names
//!   (NUL-terminated, ending with an empty one), then per object its type
//!   byte (an index into that table), its modifier's object index (−1 for
//!   `void`), its name, its string count (2 bytes) and strings, its real
//!   count (2 bytes) and reals; type byte 255 ends the list. Radiance is
//!   built without integer arguments (`IARGS`), so there are none.
//!
//! Integers are big-endian and sign-extended; a real is a 4-byte mantissa
//! (a fraction of 2³¹−1) and a 1-byte exponent. Every read is bounded by the
//! file's length: a truncated or damaged file is an error naming the file,
//! the byte offset and what was expected, never a panic.

use super::error::SceneError;
use std::path::Path;

/// The header's format line.
const FORMAT: &str = "FORMAT=Radiance_octree";
/// Magic number less the size of an object index (octree.h `OCTMAGIC`).
const MAGIC: i64 = 283;
/// Type byte ending a frozen scene's objects (−1 sign-extended).
const END: i64 = -1;

/// One object of a frozen octree, as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenObject {
    pub ty: String,
    /// Index of the modifier among the file's objects, `None` for `void`.
    pub modifier: Option<usize>,
    pub name: String,
    pub strings: Vec<String>,
    pub reals: Vec<f64>,
    /// Byte offset of the object's type byte, for messages.
    pub offset: usize,
}

/// What an octree file holds besides its tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Octree {
    /// Size of an object index in bytes (2, 4 or 8).
    pub index_size: usize,
    /// The cube: minimum corner and edge length.
    pub cube: [f64; 4],
    /// The scene files the octree was made from (empty when frozen).
    pub files: Vec<String>,
    /// The number of objects oconv read.
    pub count: i64,
    /// The objects of a frozen octree (empty otherwise).
    pub objects: Vec<FrozenObject>,
}

impl Octree {
    pub fn frozen(&self) -> bool {
        self.files.is_empty()
    }
}

/// True if the file starts with a Radiance header naming the octree format
/// (how octrees are told from scene text, whatever their extension).
pub fn is_octree(path: &Path) -> bool {
    use std::io::Read;
    let mut head = Vec::new();
    let Ok(f) = std::fs::File::open(path) else { return false };
    if f.take(64 * 1024).read_to_end(&mut head).is_err() {
        return false;
    }
    header_end(&head, FORMAT).is_some_and(|(has_format, _)| has_format)
}

/// Whether the header holds the line `format`, and where the binary data
/// starts; `None` if no empty line ends a header.
pub(super) fn header_end(b: &[u8], format: &str) -> Option<(bool, usize)> {
    let mut pos = 0;
    let mut found = false;
    while pos < b.len() {
        let end = b[pos..].iter().position(|&c| c == b'\n')? + pos;
        let line = &b[pos..end];
        if line.is_empty() {
            return Some((found, end + 1));
        }
        found |= line.trim_ascii_end() == format.as_bytes();
        pos = end + 1;
    }
    None
}

/// Reads an octree file.
pub fn read(path: &Path) -> Result<Octree, SceneError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| SceneError::Open { file: name.clone(), source })?;
    parse(&bytes, &name)
}

/// Parses octree bytes; `name` is the file named in errors.
pub fn parse(bytes: &[u8], name: &str) -> Result<Octree, SceneError> {
    let (mut r, index_size) = open(bytes, name, FORMAT, "octree", MAGIC)?;
    let cube = r.cube()?;
    let files = r.strings("a scene file name or the empty string ending them")?;
    let count = r.int(index_size, "the object count")?;
    if count < 0 {
        return Err(SceneError::binary(name, r.pos - index_size, format!("negative object count {count}")));
    }
    skip_tree(&mut r, index_size)?;
    let mut oct = Octree { index_size, cube, files, count, objects: Vec::new() };
    if oct.frozen() {
        oct.objects = objects(&mut r, index_size)?;
        if oct.objects.len() as i64 != count {
            return Err(SceneError::binary(
                name,
                r.pos,
                format!("the octree holds {} objects but its count says {count}", oct.objects.len()),
            ));
        }
    }
    Ok(oct)
}

/// Builds the scene of a frozen octree given as bytes, as loading the file
/// does (`name` names it in messages and is where its instances and meshes
/// are looked for). A normal octree is refused: its scene is in the files
/// it lists. Used by the `read_octree` fuzz target.
pub fn frozen_scene(bytes: &[u8], name: &str, opts: &super::parser::LoadOptions) -> Result<super::model::Scene, SceneError> {
    let oct = parse(bytes, name)?;
    if !oct.frozen() {
        return Err(SceneError::binary(name, 0, "not a frozen octree: its scene is in the files it lists"));
    }
    let mut ld = super::parser::Loader::new(opts);
    ld.frozen(&oct.objects, Path::new(name))?;
    ld.finish()
}

/// Checks the header (it must hold `format`) and the magic number
/// (`magic` + the size of an object index, 2, 4 or 8); returns the cursor
/// after them and the index size. `kind` names the format in messages.
pub(super) fn open<'a>(bytes: &'a [u8], name: &'a str, format: &str, kind: &'a str, magic: i64) -> Result<(Bytes<'a>, usize), SceneError> {
    let Some((true, start)) = header_end(bytes, format) else {
        return Err(SceneError::binary(name, 0, format!("not a Radiance {kind}: no header with '{format}' and an empty line")));
    };
    let mut r = Bytes { name, kind, b: bytes, pos: start };
    let m = r.int(2, "the magic number")?;
    match m - magic {
        s @ (2 | 4 | 8) => Ok((r, s as usize)),
        _ => Err(SceneError::binary(
            name,
            start,
            format!("unsupported {kind} magic number {m} (expected {}, {} or {}: 2-, 4- or 8-byte object indices)", magic + 2, magic + 4, magic + 8),
        )),
    }
}

/// Skips the tree (pre-order), without recursion: `pending` counts the
/// nodes still to read.
pub(super) fn skip_tree(r: &mut Bytes, index_size: usize) -> Result<(), SceneError> {
    let mut pending: u64 = 1;
    while pending > 0 {
        let at = r.pos;
        match r.int(1, "an octree node (0, 1 or 2)")? {
            0 => pending -= 1,
            1 => {
                let n = r.int(index_size, "the size of a leaf's set")?;
                let len = usize::try_from(n).ok().and_then(|n| n.checked_mul(index_size));
                match len {
                    Some(len) if len <= r.b.len() - r.pos => r.pos += len,
                    _ => return Err(SceneError::binary(r.name, at, format!("truncated {}: a leaf of {n} objects runs past the end of the file", r.kind))),
                }
                pending -= 1;
            }
            2 => pending += 7,
            k => return Err(SceneError::binary(r.name, at, format!("damaged {}: node type {k} (expected 0, 1 or 2)", r.kind))),
        }
    }
    Ok(())
}

/// The objects of a frozen octree (or a mesh's materials): the type table,
/// then the objects up to the end marker.
pub(super) fn objects(r: &mut Bytes, index_size: usize) -> Result<Vec<FrozenObject>, SceneError> {
    let types = r.strings("a type name or the empty string ending them")?;
    let mut out = Vec::new();
    loop {
        let offset = r.pos;
        let t = r.int(1, "an object's type or the end marker 255")?;
        if t == END {
            return Ok(out);
        }
        let ty = types
            .get(t as usize)
            .ok_or_else(|| SceneError::binary(r.name, offset, format!("object {} has type {t}, beyond the {} types listed", out.len(), types.len())))?
            .clone();
        let mod_at = r.pos;
        let m = r.int(index_size, "the modifier's object index")?;
        let modifier = match m {
            -1 => None,
            m if m >= 0 && (m as usize) < out.len() => Some(m as usize),
            m => {
                return Err(SceneError::binary(
                    r.name,
                    mod_at,
                    format!("object {} names modifier {m}, not one of the {} objects before it", out.len(), out.len()),
                ))
            }
        };
        let name = r.string("the object's name")?;
        let ns = r.int(2, "the number of string arguments")?;
        let mut strings = Vec::new();
        for _ in 0..ns.max(0) {
            strings.push(r.string("a string argument")?);
        }
        let nr = r.int(2, "the number of real arguments")?;
        let mut reals = Vec::new();
        for _ in 0..nr.max(0) {
            reals.push(r.real("a real argument")?);
        }
        if ns < 0 || nr < 0 {
            return Err(SceneError::binary(r.name, offset, format!("object {} '{}' has a negative argument count", out.len(), super::parser::clip(&name))));
        }
        out.push(FrozenObject { ty, modifier, name, strings, reals, offset });
    }
}

/// A cursor over the file's bytes; `kind` names the format in messages.
pub(super) struct Bytes<'a> {
    pub name: &'a str,
    pub kind: &'a str,
    pub b: &'a [u8],
    pub pos: usize,
}

impl Bytes<'_> {
    fn truncated(&self, what: &str) -> SceneError {
        SceneError::binary(self.name, self.pos, format!("truncated {}: expected {what}", self.kind))
    }

    /// The cube: 4 ASCII numbers, the minimum corner and the edge length.
    pub fn cube(&mut self) -> Result<[f64; 4], SceneError> {
        let mut cube = [0.0; 4];
        for (i, c) in cube.iter_mut().enumerate() {
            let at = self.pos;
            let s = self.string("a number of the cube")?;
            *c = s.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                SceneError::binary(self.name, at, format!("expected number {} of the cube, found '{}'", i + 1, super::parser::clip(&s)))
            })?;
        }
        Ok(cube)
    }

    /// A big-endian, sign-extended integer of `size` bytes.
    pub fn int(&mut self, size: usize, what: &str) -> Result<i64, SceneError> {
        let b = self.b.get(self.pos..self.pos + size).ok_or_else(|| self.truncated(what))?;
        let first = b[0] as i8 as i64;
        let v = b[1..].iter().fold(first, |v, &c| (v << 8) | c as i64);
        self.pos += size;
        Ok(v)
    }

    /// A real: 4-byte mantissa, a fraction of 2³¹−1, and 1-byte exponent (portio.c).
    pub fn real(&mut self, what: &str) -> Result<f64, SceneError> {
        let m = self.int(4, what)?;
        let e = self.int(1, what)?;
        if m == 0 {
            return Ok(0.0);
        }
        let d = (m as f64 + 0.5 - (m < 0) as i64 as f64) / 2_147_483_647.0;
        Ok(d * 2f64.powi(e as i32))
    }

    /// NUL-terminated strings up to an empty one.
    pub fn strings(&mut self, what: &str) -> Result<Vec<String>, SceneError> {
        let mut out = Vec::new();
        loop {
            let s = self.string(what)?;
            if s.is_empty() {
                return Ok(out);
            }
            out.push(s);
        }
    }

    /// A NUL-terminated string (bytes that are not UTF-8 are replaced).
    pub fn string(&mut self, what: &str) -> Result<String, SceneError> {
        let rest = &self.b[self.pos..];
        let n = rest.iter().position(|&c| c == 0).ok_or_else(|| self.truncated(what))?;
        let s = String::from_utf8_lossy(&rest[..n]).into_owned();
        self.pos += n + 1;
        Ok(s)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Writes integers and reals as Radiance's portio.c does.
    pub(crate) fn put_int(out: &mut Vec<u8>, v: i64, size: usize) {
        for k in (0..size).rev() {
            out.push((v >> (8 * k)) as u8);
        }
    }

    fn put_str(out: &mut Vec<u8>, s: &str) {
        out.extend_from_slice(s.as_bytes());
        out.push(0);
    }

    /// A frozen octree by hand: a plastic and a sphere it modifies.
    fn frozen_bytes(index: usize) -> Vec<u8> {
        let mut b = b"#?RADIANCE\noconv -f t.rad\nFORMAT=Radiance_octree\n\n".to_vec();
        put_int(&mut b, MAGIC + index as i64, 2);
        for c in ["-1", "-1", "-1", "2"] {
            put_str(&mut b, c);
        }
        put_str(&mut b, "");
        put_int(&mut b, 2, index);
        // A tree node with one full leaf holding object 1, seven empty.
        b.push(2);
        b.push(1);
        put_int(&mut b, 1, index);
        put_int(&mut b, 1, index);
        b.extend_from_slice(&[0; 7]);
        for t in ["plastic", "sphere"] {
            put_str(&mut b, t);
        }
        put_str(&mut b, "");
        // void plastic red 0 0 5 .5 0 0 0 0 (reals: 0.5 = mantissa 2^30 exp 0).
        b.push(0);
        put_int(&mut b, -1, index);
        put_str(&mut b, "red");
        put_int(&mut b, 0, 2);
        put_int(&mut b, 5, 2);
        for m in [0x4000_0000i64, 0, 0, 0, 0] {
            put_int(&mut b, m, 4);
            put_int(&mut b, 0, 1);
        }
        // red sphere ball 0 0 4 0 0 0 -3 (-3 = -0.75 * 2^2).
        b.push(1);
        put_int(&mut b, 0, index);
        put_str(&mut b, "ball");
        put_int(&mut b, 0, 2);
        put_int(&mut b, 4, 2);
        for (m, e) in [(0, 0), (0, 0), (0, 0), (-0x6000_0000i64, 2)] {
            put_int(&mut b, m, 4);
            put_int(&mut b, e, 1);
        }
        b.push(255);
        b
    }

    #[test]
    fn reads_a_frozen_octree_of_every_index_size() {
        for index in [2, 4, 8] {
            let o = parse(&frozen_bytes(index), "t.oct").unwrap();
            assert_eq!((o.index_size, o.cube, o.count), (index, [-1.0, -1.0, -1.0, 2.0], 2));
            assert!(o.frozen());
            assert_eq!(o.objects.len(), 2);
            assert_eq!((o.objects[0].ty.as_str(), o.objects[0].modifier, o.objects[0].name.as_str()), ("plastic", None, "red"));
            // Radiance's reader adds half a unit to the mantissa (portio.c).
            let expected = (1073741824.0 + 0.5) / 2147483647.0;
            assert_eq!(o.objects[0].reals[0], expected, "{:?}", o.objects[0].reals);
            assert_eq!(&o.objects[0].reals[1..], &[0.0; 4]);
            assert_eq!((o.objects[1].ty.as_str(), o.objects[1].modifier), ("sphere", Some(0)));
            assert!((o.objects[1].reals[3] + 3.0).abs() < 1e-8, "{:?}", o.objects[1].reals);
        }
    }

    #[test]
    fn frozen_bytes_build_a_scene_and_a_normal_octree_is_refused() {
        let scene = frozen_scene(&frozen_bytes(4), "t.oct", &Default::default()).unwrap();
        assert_eq!((scene.materials.len(), scene.surfaces.len()), (1, 1));
        // A normal octree: one scene file listed, no objects.
        let mut b = b"#?RADIANCE\nFORMAT=Radiance_octree\n\n".to_vec();
        put_int(&mut b, MAGIC + 4, 2);
        for c in ["0", "0", "0", "1", "s.rad", ""] {
            put_str(&mut b, c);
        }
        put_int(&mut b, 0, 4);
        b.push(0);
        assert_eq!(parse(&b, "n.oct").unwrap().files, ["s.rad"]);
        let e = frozen_scene(&b, "n.oct", &Default::default()).unwrap_err().to_string();
        assert_eq!(e, "n.oct: byte 0: not a frozen octree: its scene is in the files it lists");
    }

    #[test]
    fn refuses_other_files_and_magic_numbers() {
        let e = parse(b"void plastic p 0 0 5 1 1 1 0 0\n", "a.rad").unwrap_err().to_string();
        assert_eq!(e, "a.rad: byte 0: not a Radiance octree: no header with 'FORMAT=Radiance_octree' and an empty line");
        let mut b = frozen_bytes(4);
        let at = b.windows(2).position(|w| w == b"\n\n").unwrap() + 2;
        b[at + 1] = 30; // 256 + 30 = 286: a 3-byte index
        let e = parse(&b, "t.oct").unwrap_err().to_string();
        assert_eq!(e, format!("t.oct: byte {at}: unsupported octree magic number 286 (expected 285, 287 or 291: 2-, 4- or 8-byte object indices)"));
    }

    #[test]
    fn truncation_names_the_offset_and_what_was_expected() {
        let b = frozen_bytes(4);
        let e = parse(&b[..b.len() - 1], "t.oct").unwrap_err().to_string();
        assert_eq!(e, format!("t.oct: byte {}: truncated octree: expected an object's type or the end marker 255", b.len() - 1));
        let e = parse(&b[..b.len() - 3], "t.oct").unwrap_err().to_string();
        assert_eq!(e, format!("t.oct: byte {}: truncated octree: expected a real argument", b.len() - 6));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// Any prefix of a good octree is an error naming an offset within the file.
        #[test]
        fn every_truncation_is_an_error(cut in 0usize..200) {
            let b = frozen_bytes(4);
            let cut = cut.min(b.len() - 1);
            let e = parse(&b[..cut], "t.oct").unwrap_err().to_string();
            let off: usize = e.strip_prefix("t.oct: byte ").and_then(|s| s.split(':').next()).and_then(|s| s.parse().ok()).unwrap();
            prop_assert!(off <= cut, "{e}");
        }

        /// Flipped bytes never panic; an error still names the file and an offset.
        #[test]
        fn byte_flips_never_panic(flips in proptest::collection::vec((0usize..200, any::<u8>()), 1..6)) {
            let mut b = frozen_bytes(2);
            for (i, v) in flips {
                let n = b.len();
                b[i % n] ^= v;
            }
            if let Err(e) = parse(&b, "t.oct") {
                prop_assert!(e.to_string().starts_with("t.oct: byte "), "{e}");
            }
        }
    }
}
