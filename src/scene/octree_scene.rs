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
//! * `mod instance id / 1+ octree xform-args / 0 / 0`: the octree is looked
//!   for on `RAYPATH` (`:`-separated folders), then in the folder of the
//!   scene file. Each distinct octree is read once (its own namespace of
//!   names) into a [`super::instance::Object`]; its materials join the
//!   scene's table. A modifier other than `void` replaces the stored
//!   materials. An `!xform` around the instance applies after the
//!   instance's own transform (`-m` replaces its modifier, `-n` prefixes
//!   its name). Instances inside an instanced octree are read with it and
//!   placed with it, their transforms composed (see `instance.rs`), up to
//!   [`MAX_DEPTH`] octrees deep and [`MAX_INSTANCES`] placements in all.
//!   An octree that instances itself, directly or not, is an `instance
//!   cycle` error.

use super::error::SceneError;
use super::instance::{Block, Instance, Nested, Object};
use super::lexer::Tok;
use super::mesh::{self, VertexAttrs};
use super::model::{Material, MaterialId, MirrorAlternate, Shape};
use super::modifier::{ModKind, ModifierId};
use super::octree::{self, FrozenObject};
use super::parser::{clip, Loader, Prim, Source};
use super::types;
use super::xform::{parse_transform, XformCtx};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Most octrees inside each other (the scene's own level not counted).
pub const MAX_DEPTH: usize = 16;

/// Most instances after nested ones are expanded (about 170 bytes each in
/// the accelerator).
pub const MAX_INSTANCES: usize = 10_000_000;

impl Loader<'_> {
    /// Reads an octree given as a scene argument.
    pub(super) fn read_octree(&mut self, path: &Path) -> Result<(), SceneError> {
        let oct = octree::read(path)?;
        if oct.frozen() {
            self.scene.files.push(path.to_path_buf());
            return self.frozen(&oct.objects, path);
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
    pub(super) fn frozen(&mut self, objects: &[FrozenObject], path: &Path) -> Result<(), SceneError> {
        let src = Source::of_file(path);
        for (i, o) in objects.iter().enumerate() {
            self.object(objects, i, &src).map_err(|e| match e {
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

impl Loader<'_> {
    /// `instance`: reads the octree (once) and places it.
    pub(super) fn instance(&mut self, p: &Prim, src: &Source, ctx: &XformCtx) -> Result<(), SceneError> {
        let line = p.m.line;
        let d = p.desc();
        let modifier = ctx.newmod.as_deref().unwrap_or(p.m.text);
        let material = match modifier {
            "void" => None,
            name => Some(self.modifier_id(name, line, src)?),
        };
        let args: Vec<String> = p.strings[1..].iter().map(|t| t.text.to_string()).collect();
        let (xf, used) = parse_transform(&args).map_err(|e| src.err(line, format!("{d}: {e}")))?;
        if let Some(extra) = args.get(used) {
            return Err(src.err(p.strings[1 + used].line, format!("{d}: expected a transform option, found '{}'", clip(extra))));
        }
        let file = p.strings[0].text;
        let what = if p.ty == "mesh" { "mesh" } else { "octree" };
        let path = find_on_raypath(file, &src.dir)
            .ok_or_else(|| src.err(p.strings[0].line, format!("{d}: cannot find {what} '{}' on RAYPATH or in '{}'", clip(file), src.dir.display())))?;
        let object = if p.ty == "mesh" { self.mesh_of(&path, file, line, src)? } else { self.object_of(&path, file, line, src)? };
        let name = ctx.name(p.id.text);
        let xform = xf.then(&ctx.xf);
        let loc = super::model::Location { file: std::sync::Arc::new(PathBuf::from(&src.name)), line };
        let nested = self.scene.objects[object as usize].nested.len();
        if self.scene.instances.len() + 1 + nested > MAX_INSTANCES {
            return Err(src.err(line, format!("{d}: more than {MAX_INSTANCES} instances once the instances inside '{}' are placed ({nested} of them)", clip(file))));
        }
        // An octree of instances only places them.
        if !self.scene.objects[object as usize].surfaces.is_empty() {
            self.place(Instance { name: name.clone(), object, xform: xform.clone(), block: 0, modifier: modifier.to_string(), loc: loc.clone() }, material);
        }
        for k in 0..nested {
            let n = &self.scene.objects[object as usize].nested[k];
            let (m, modifier) = match material {
                Some(_) => (material, modifier.to_string()),
                None => (n.material, n.modifier.clone()),
            };
            let inst = Instance { name: format!("{name}.{}", n.name), object: n.object, xform: n.xform.then(&xform), block: 0, modifier, loc: loc.clone() };
            self.place(inst, m);
        }
        Ok(())
    }

    /// Adds an instance with its block, that of (object, material).
    fn place(&mut self, mut inst: Instance, material: Option<MaterialId>) {
        let object = inst.object;
        let block = match self.scene.blocks.iter().position(|b| b.object == object && b.material == material) {
            Some(b) => b,
            None => {
                let first = self.scene.blocks.iter().map(|b| self.scene.objects[b.object as usize].surfaces.len() as u32).sum();
                self.scene.blocks.push(Block { object, material, first });
                self.scene.blocks.len() - 1
            }
        };
        inst.block = block as u32;
        self.scene.instances.push(inst);
    }

    fn modifier_id(&self, name: &str, line: usize, src: &Source) -> Result<MaterialId, SceneError> {
        self.lookup(&Tok { text: name, line, quoted: false }, src)
    }

    /// The object of the octree at `path`, read on first use.
    fn object_of(&mut self, path: &Path, file: &str, line: usize, src: &Source) -> Result<u32, SceneError> {
        let canon = std::fs::canonicalize(path).map_err(|e| src.err(line, format!("cannot open octree '{}': {e}", clip(file))))?;
        if let Some(&k) = self.instanced.get(&canon) {
            return Ok(k);
        }
        if let Some(i) = self.chain.iter().position(|c| *c == canon) {
            let names: Vec<String> = self.chain[i..].iter().chain([&canon]).map(|c| c.display().to_string()).collect();
            return Err(src.err(line, format!("instance cycle: {}", names.join(" -> "))));
        }
        if !octree::is_octree(path) {
            return Err(src.err(line, format!("'{}' is not a Radiance octree", clip(file))));
        }
        if self.chain.len() >= MAX_DEPTH {
            let names: Vec<String> = self.chain.iter().chain([&canon]).map(|c| c.display().to_string()).collect();
            return Err(src.err(line, format!("instances nested more than {MAX_DEPTH} octrees deep: {}", names.join(" -> "))));
        }
        let mut inner = Loader::new(self.opts);
        inner.chain = self.chain.iter().cloned().chain([canon.clone()]).collect();
        inner.cal = std::mem::take(&mut self.cal);
        let read = inner.read_octree(path);
        self.cal = std::mem::take(&mut inner.cal);
        read?;
        let shift = self.absorb(&mut inner.scene);
        let mut surfaces = std::mem::take(&mut inner.scene.surfaces);
        for s in &mut surfaces {
            s.material = s.material.map(|m| m + shift);
        }
        let nested = self.absorb_objects(&mut inner, shift);
        self.scene.files.append(&mut inner.scene.files);
        Ok(self.add_object(path, canon, surfaces, Vec::new(), nested))
    }

    /// Moves the objects an inner loader read into this scene (one already
    /// here by its path is not added again) and returns its instances as
    /// nested ones, their materials moved by `shift`.
    fn absorb_objects(&mut self, inner: &mut Loader, shift: MaterialId) -> Vec<Nested> {
        let mut canon = vec![PathBuf::new(); inner.scene.objects.len()];
        for (c, &k) in &inner.instanced {
            canon[k as usize] = c.clone();
        }
        let sm = |m: Option<MaterialId>| m.map(|m| m + shift);
        // Nested objects are read before the object holding them, so `to` is
        // filled for them when an object's own nested list is moved.
        let mut to = Vec::with_capacity(canon.len());
        for (k, mut o) in std::mem::take(&mut inner.scene.objects).into_iter().enumerate() {
            if let Some(&here) = self.instanced.get(&canon[k]) {
                to.push(here);
                continue;
            }
            for s in &mut o.surfaces {
                s.material = sm(s.material);
            }
            for n in &mut o.nested {
                n.object = to[n.object as usize];
                n.material = sm(n.material);
            }
            let nested = std::mem::take(&mut o.nested);
            to.push(self.add_object(&o.file, std::mem::take(&mut canon[k]), o.surfaces, o.vertices, nested));
        }
        inner
            .scene
            .instances
            .iter()
            .map(|i| Nested {
                name: i.name.clone(),
                object: to[i.object as usize],
                xform: i.xform.clone(),
                material: sm(inner.scene.blocks[i.block as usize].material),
                modifier: i.modifier.clone(),
            })
            .collect()
    }

    fn add_object(&mut self, path: &Path, canon: PathBuf, surfaces: Vec<super::model::Surface>, vertices: Vec<Option<VertexAttrs>>, nested: Vec<Nested>) -> u32 {
        self.scene.objects.push(Object { file: path.to_path_buf(), surfaces, vertices, nested });
        let k = self.scene.objects.len() as u32 - 1;
        self.instanced.insert(canon, k);
        k
    }

    /// The object of the mesh (`.rtm`, or `.obj`) at `path`, read on first
    /// use: a polygon per face with the face's material (an `.rtm`'s own
    /// materials; for an `.obj`, the scene's materials its `usemtl` name).
    fn mesh_of(&mut self, path: &Path, file: &str, line: usize, src: &Source) -> Result<u32, SceneError> {
        let canon = std::fs::canonicalize(path).map_err(|e| src.err(line, format!("cannot open mesh '{}': {e}", clip(file))))?;
        if let Some(&k) = self.instanced.get(&canon) {
            return Ok(k);
        }
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| SceneError::Open { file: shown.clone(), source })?;
        let (mesh, ids) = if mesh::is_rtm(&bytes) {
            let m = mesh::parse_rtm(&bytes, &shown)?;
            let mut inner = Loader::new(self.opts);
            inner.cal = std::mem::take(&mut self.cal);
            let read = inner.frozen(&m.materials, path);
            self.cal = std::mem::take(&mut inner.cal);
            read?;
            let shift = self.absorb(&mut inner.scene);
            let ids: Vec<Option<MaterialId>> = m.materials.iter().map(|o| inner.mods.get(&o.name).map(|&id| id + shift)).collect();
            (m, ids)
        } else if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
            let text = String::from_utf8(bytes).map_err(|_| src.err(line, format!("mesh '{}' is not a text .obj file", clip(file))))?;
            let m = mesh::parse_obj(&text, &shown)?;
            let ids = m.names.iter().map(|n| self.modifier_id(n, line, src).map(Some)).collect::<Result<_, _>>()?;
            (m, ids)
        } else {
            return Err(src.err(line, format!("'{}' is neither a Radiance mesh (.rtm) nor a Wavefront .obj file", clip(file))));
        };
        let loc = super::model::Location { file: std::sync::Arc::new(path.to_path_buf()), line: 0 };
        let (mut surfaces, mut vertices) = (Vec::with_capacity(mesh.faces.len()), Vec::new());
        for (k, f) in mesh.faces.into_iter().enumerate() {
            let material = f.material.and_then(|m| ids[m]);
            let modifier = f.material.map_or("void".to_string(), |m| mesh.materials.get(m).map_or_else(|| mesh.names[m].clone(), |o| o.name.clone()));
            let surface = |vertices: Vec<Vec3>| super::model::Surface { name: format!("face{k}"), shape: Shape::Polygon { vertices }, material, modifier: modifier.clone(), loc: super::model::Location { line: k + 1, ..loc.clone() } };
            if f.n.is_none() && f.uv.is_none() {
                surfaces.push(surface(f.v));
                continue;
            }
            // Normals and (u, v) interpolate over triangles: a polygon
            // face (from an .obj) becomes a fan of them, as obj2mesh makes.
            vertices.resize(surfaces.len(), None);
            for i in 1..f.v.len().saturating_sub(1) {
                let c = [0, i, i + 1];
                vertices.push(Some(VertexAttrs { v: c.map(|j| f.v[j]), n: f.n.as_ref().map(|n| c.map(|j| n[j])), uv: f.uv.as_ref().map(|t| c.map(|j| t[j])) }));
                surfaces.push(surface(c.map(|j| f.v[j]).to_vec()));
            }
        }
        if !vertices.is_empty() {
            vertices.resize(surfaces.len(), None);
        }
        self.scene.files.push(path.to_path_buf());
        Ok(self.add_object(path, canon, surfaces, vertices, Vec::new()))
    }
}

/// Material ids inside a material, moved into a larger table.
impl Loader<'_> {
    /// Moves an inner loader's materials and modifiers into this scene,
    /// renumbered after the ones here; the shift of material ids.
    fn absorb(&mut self, inner: &mut super::model::Scene) -> MaterialId {
        let shift = self.scene.materials.len() as MaterialId;
        let mshift = self.scene.modifiers.len() as ModifierId;
        let sm = |m: &mut Option<MaterialId>| *m = m.map(|m| m + shift);
        let sx = |m: &mut Option<ModifierId>| *m = m.map(|m| m + mshift);
        for mut nm in inner.materials.drain(..) {
            match &mut nm.material {
                Material::Illum { alternate, .. } => sm(alternate),
                Material::Mirror { alternate: MirrorAlternate::Material(m), .. } => *m += shift,
                Material::Antimatter { cancels } => cancels.iter_mut().for_each(|c| *c += shift),
                Material::Mix { fore, back, coef } => {
                    sm(fore);
                    sm(back);
                    *coef += mshift;
                }
                _ => {}
            }
            sx(&mut nm.modifier);
            self.scene.materials.push(nm);
        }
        for mut m in inner.modifiers.drain(..) {
            sx(&mut m.next);
            if let ModKind::Mix { fore, back, .. } = &mut m.kind {
                sx(fore);
                sx(back);
            }
            self.scene.modifiers.push(m);
        }
        shift
    }
}

/// `file` as Radiance's `getpath` finds it: as given when absolute or
/// starting with `.`, else in each `RAYPATH` folder, then in `dir`.
fn find_on_raypath(file: &str, dir: &Path) -> Option<PathBuf> {
    let f = Path::new(file);
    if f.is_absolute() || file.starts_with("./") || file.starts_with("../") {
        return f.exists().then(|| f.to_path_buf());
    }
    let raypath = std::env::var("RAYPATH").unwrap_or_default();
    raypath
        .split(':')
        .filter(|d| !d.is_empty())
        .map(|d| Path::new(d).join(f))
        .chain([dir.join(f)])
        .find(|p| p.is_file())
}
