//! Octrees as scene input: what [`super::octree`] reads, turned into the
//! model by the same type registry and builders as `.rad` text.
//!
//! * A frozen octree (`oconv -f`): each stored object is handed to its
//!   type's builder with its lists, as the text reader does; its modifier
//!   (an object index) is looked up by that object's name, which is what
//!   Radiance resolved when it froze the scene. Locations of its surfaces
//!   and materials are `file.oct:N`, N the 1-based object number; errors in
//!   an object name the octree, the object's byte offset and the object.
//! * A normal octree: the scene files it lists are read again, relative to
//!   the working directory as Radiance does. It is refused as stale when a
//!   listed file is newer than the octree or when the files no longer hold
//!   the number of primitives the octree counted.

use super::error::SceneError;
use super::lexer::Tok;
use super::octree::{self, FrozenObject, Octree};
use super::parser::{clip, Loader, Prim, Source};
use super::types;
use super::xform::XformCtx;
use std::path::Path;

impl Loader<'_> {
    /// Reads an octree given as a scene argument.
    pub(super) fn read_octree(&mut self, path: &Path) -> Result<(), SceneError> {
        let oct = octree::read(path)?;
        if oct.frozen() {
            self.scene.files.push(path.to_path_buf());
            return self.frozen(&oct, path);
        }
        let name = path.display().to_string();
        let made = std::fs::metadata(path).and_then(|m| m.modified()).map_err(|source| SceneError::Open { file: name.clone(), source })?;
        for f in &oct.files {
            let t = std::fs::metadata(f).and_then(|m| m.modified()).map_err(|e| {
                SceneError::binary(&name, 0, format!("cannot open '{}', a scene file the octree lists: {e}", clip(f)))
            })?;
            if t > made {
                return Err(SceneError::binary(&name, 0, format!("octree stale: '{}' is newer than the octree (run oconv again)", clip(f))));
            }
        }
        self.scene.files.push(path.to_path_buf());
        let before = self.count;
        for f in &oct.files {
            self.read_top_file(Path::new(f))?;
        }
        let read = (self.count - before) as i64;
        if read != oct.count {
            return Err(SceneError::binary(
                &name,
                0,
                format!("octree stale: its files now hold {read} primitives, the octree counted {} (run oconv again)", oct.count),
            ));
        }
        Ok(())
    }

    /// Builds the objects of a frozen octree into the scene.
    pub(super) fn frozen(&mut self, oct: &Octree, path: &Path) -> Result<(), SceneError> {
        let src = Source::of_file(path);
        for (i, o) in oct.objects.iter().enumerate() {
            self.object(&oct.objects, i, &src).map_err(|e| match e {
                SceneError::At { pos, msg } if pos.file == src.name => {
                    SceneError::binary(&src.name, o.offset, format!("object {} ({} '{}'): {msg}", i + 1, o.ty, clip(&o.name)))
                }
                e => e,
            })?;
        }
        Ok(())
    }

    /// Object `i`: through the registry like a primitive of scene text,
    /// located at "line" `i + 1`.
    fn object<'t>(&mut self, objs: &'t [FrozenObject], i: usize, src: &Source) -> Result<(), SceneError> {
        let o = &objs[i];
        let line = i + 1;
        let tok = |text: &'t str| Tok { text, line, quoted: false };
        let m = tok(o.modifier.map_or("void", |k| objs[k].name.as_str()));
        let id = tok(&o.name);
        if o.ty == "alias" {
            // Frozen aliases keep their target as the modifier (readobj.c),
            // or as a string when a pattern modifies them.
            self.count += 1;
            return match o.strings.first() {
                None => self.alias(tok("void"), id, m, src),
                Some(old) => self.alias(m, id, tok(old), src),
            };
        }
        let def = match types::find(&o.ty) {
            Some(def) => def,
            None if types::UNSUPPORTED.contains(&o.ty.as_str()) => {
                return Err(src.err(line, format!("primitive type '{}' is not supported yet", o.ty)))
            }
            None => return Err(src.err(line, format!("unknown primitive type '{}'", clip(&o.ty)))),
        };
        let p = Prim { m, id, ty: &o.ty, strings: o.strings.iter().map(|s| tok(s.as_str())).collect() };
        self.reals.clear();
        self.reals.extend_from_slice(&o.reals);
        self.lines.clear();
        self.lines.resize(o.reals.len(), line);
        self.build(def, &p, [line, line], src, &XformCtx::identity())
    }
}
