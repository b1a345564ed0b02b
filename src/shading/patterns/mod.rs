//! Patterns, textures and mixtures evaluated where a ray meets a surface
//! (or leaves the scene), as Radiance's modifier chain does: each link of a
//! material's chain ([`crate::scene::Modifier`]) multiplies the colour
//! factor `pcol` or adds to the normal perturbation `pert`, and a mixture
//! blends what its two sides give. The material then builds its lobes
//! from them (`Shading::at`).
//!
//! [`Chains::eval`] takes a [`PatternContext`] (position, direction,
//! normal, surface (u, v), distance, as pbrt's `TextureEvalContext`) in
//! world space; each modifier sees it in its own frame. Function-language
//! modifiers run on a per-thread [`Evaluator`] of the scene's program,
//! made once per thread, so evaluation allocates nothing.
//!
//! A value that is not finite, or an evaluation error, leaves that link
//! out at that point (Radiance's "compute error" rule) and is reported
//! once per scene.

mod material;
pub use material::MaterialEval;

use crate::scene::cal::{chans, Channels, Evaluator, Program, RayState};
use crate::scene::xform::Transform;
use crate::scene::data::MAX_DIMS;
use crate::scene::spectrum::{specdata_rgb, specfunc_rgb, specpict_rgb, MAX_SPECDATA_POINTS};
use crate::scene::modifier::{Coef, DataMod, DataSource};
use crate::scene::{ModKind, Modifier, ModifierId, Rgb, Scene};
use glam::{DVec3, Vec2, Vec3};
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Where and how a pattern is looked at, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternContext {
    /// Point on the surface (the ray origin for distant sources).
    pub p: Vec3,
    /// Unit direction of the ray that looks (Radiance's `Dx Dy Dz`).
    pub d: Vec3,
    /// Unit normal on the surface's front side (towards the viewer for
    /// distant sources).
    pub n: Vec3,
    /// Surface (u, v) (zero for distant sources).
    pub uv: Vec2,
    /// Distance along the ray to the point (`T`).
    pub t: f32,
}

/// What a chain does at a point: the colour factor and the normal perturbation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modified {
    pub pcol: Rgb,
    pub pert: Vec3,
}

impl Modified {
    pub const NONE: Modified = Modified { pcol: [1.0; 3], pert: Vec3::ZERO };

    /// True if the normal is perturbed (Radiance's `hastexture`).
    pub fn has_texture(&self) -> bool {
        self.pert.length_squared() > 1e-12
    }

    /// Radiance's `raynormal`: the unit normal `n` facing the ray along `d`
    /// (front or back), perturbed, and kept on the ray's side.
    #[inline]
    pub fn normal(&self, n: Vec3, front: bool, d: Vec3) -> Vec3 {
        if !self.has_texture() {
            return n;
        }
        let d = d.normalize_or_zero();
        let Some(mut m) = (n + if front { self.pert } else { -self.pert }).try_normalize() else { return n };
        let dot = -m.dot(d);
        if dot <= 0.0 {
            m = (m + 2.0 * dot * d).normalize_or(n);
        }
        m
    }
}

/// The scene's modifiers, ready to be evaluated by many threads.
#[derive(Clone, Debug)]
pub struct Chains {
    mods: Arc<[Modifier]>,
    /// Per modifier: the ray channels its expressions can read (all for
    /// the kinds that also call functions by handle).
    reads: Arc<[u64]>,
    prog: Option<Arc<Program>>,
    warned: Arc<AtomicBool>,
}

impl PartialEq for Chains {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.mods, &other.mods)
    }
}

thread_local! {
    static EVALUATOR: RefCell<Option<Evaluator>> = const { RefCell::new(None) };
}

impl Chains {
    pub fn new(scene: &Scene) -> Chains {
        let prog = scene.cal.as_ref().map(|c| c.0.clone());
        let reads = scene
            .modifiers
            .iter()
            .map(|m| {
                let exprs: &[crate::scene::cal::ExprHandle] = match &m.kind {
                    ModKind::Brightfunc(e) | ModKind::Coefficient(Coef::Expr(e)) | ModKind::Mix { coef: Coef::Expr(e), .. } => std::slice::from_ref(e),
                    ModKind::Colorfunc(es) | ModKind::Texfunc(es) | ModKind::Orientation(es) => es,
                    _ => return chans::ALL,
                };
                prog.as_ref().map_or(chans::ALL, |p| p.channels_read(exprs))
            })
            .collect();
        Chains {
            mods: scene.modifiers.clone().into(),
            reads,
            prog,
            warned: Arc::new(AtomicBool::new(false)),
        }
    }

    /// The colour factor and perturbation of the chain starting at `head`.
    pub fn eval(&self, head: ModifierId, at: &PatternContext) -> Modified {
        let mut out = Modified::NONE;
        self.with_evaluator(|ev| self.apply(head, at, ev, &mut out));
        out
    }

    /// The coefficient of a mixture of materials, in [0, 1].
    pub fn coefficient(&self, id: ModifierId, at: &PatternContext) -> f32 {
        self.with_evaluator(|ev| {
            let m = &self.mods[id as usize];
            match (&m.kind, ev) {
                (ModKind::Coefficient(c), ev) => self.coef(id, c, at, ev).map_or(1.0, |c| c.clamp(0.0, 1.0) as f32),
                _ => 1.0,
            }
        })
    }

    /// The orientation vector of modifier `id` ([`ModKind::Orientation`]) at
    /// `at`, in world space; zero where it fails (Radiance then takes any
    /// tangent).
    pub fn vector(&self, id: ModifierId, at: &PatternContext) -> Vec3 {
        self.with_evaluator(|ev| {
            let m = &self.mods[id as usize];
            match (&m.kind, ev) {
                (ModKind::Orientation(es), Some(ev)) => {
                    self.set_ray(ev, id, at);
                    match es.map(|e| self.value(m, ev.expr(e))) {
                        [Some(x), Some(y), Some(z)] => DVec3::from_array(m.to_world.vector([x, y, z])).as_vec3(),
                        _ => Vec3::ZERO,
                    }
                }
                _ => Vec3::ZERO,
            }
        })
    }

    /// The reflectance function of modifier `id` ([`ModKind::Brdf`]) at
    /// `at` towards unit `wi`, with the perturbed normal `n` (facing the
    /// ray), its `rdot` and the material colour; 0 where it fails
    /// (m_brdf.c's compute error).
    pub fn brdf(&self, id: ModifierId, at: &PatternContext, n: Vec3, rdot: f32, color: Rgb, wi: Vec3) -> f32 {
        self.with_evaluator(|ev| {
            let m = &self.mods[id as usize];
            match (&m.kind, ev) {
                (&ModKind::Brdf { f, nargs }, Some(ev)) => {
                    let x = &m.to_local;
                    let dir = |v: Vec3| x.vector(v.as_dvec3().to_array()).map(|c| c / x.sca);
                    let mut r = ray_state(m, at, chans::ALL);
                    r.n_perturbed = dir(n);
                    r.rdot_perturbed = rdot as f64;
                    r.c_perturbed = color.map(f64::from);
                    ev.set_ray(&r);
                    let w = dir(wi);
                    let args = [w[0], w[1], w[2], 0.0];
                    self.value(m, ev.call(f, &args[..nargs as usize])).map_or(0.0, |v| v as f32)
                }
                _ => 0.0,
            }
        })
    }

    fn with_evaluator<R>(&self, f: impl FnOnce(Option<&mut Evaluator>) -> R) -> R {
        let Some(prog) = &self.prog else { return f(None) };
        EVALUATOR.with(|cell| {
            let mut slot = cell.borrow_mut();
            if !slot.as_ref().is_some_and(|e| Arc::ptr_eq(e.program(), prog)) {
                *slot = Some(Evaluator::new(prog.clone()));
            }
            f(slot.as_mut())
        })
    }

    /// Starts modifier `id`'s evaluation at `at`, with the channels it reads.
    #[inline(always)]
    fn set_ray(&self, ev: &mut Evaluator, id: ModifierId, at: &PatternContext) {
        let (m, reads) = (&self.mods[id as usize], self.reads[id as usize]);
        ev.set_ray_with(&m.args, |c| ray_channels(m, at, reads, c));
    }

    /// A function value, or `None` (and a warning, once) when it failed.
    #[inline]
    fn value(&self, m: &Modifier, v: Result<f64, crate::scene::cal::EvalError>) -> Option<f64> {
        match v {
            Ok(x) if x.is_finite() => Some(x),
            other => self.failed(m, other),
        }
    }

    #[cold]
    fn failed(&self, m: &Modifier, v: Result<f64, crate::scene::cal::EvalError>) -> Option<f64> {
        let problem = match v {
            Ok(x) => format!("gave {x}"),
            Err(e) => e.to_string(),
        };
        if !self.warned.swap(true, Ordering::Relaxed) {
            eprintln!(
                "warning: {} '{}' ({}): {problem}; left out where this happens (Radiance's compute-error rule; further cases not reported)",
                m.kind.type_name(),
                m.name,
                m.loc
            );
        }
        None
    }

    fn apply(&self, head: ModifierId, at: &PatternContext, mut ev: Option<&mut Evaluator>, out: &mut Modified) {
        let mut next = Some(head);
        while let Some(id) = next {
            let m = &self.mods[id as usize];
            next = m.next;
            match &m.kind {
                ModKind::Sky(f) => {
                    let k = f.eval(at.d.as_dvec3()) as f32;
                    out.pcol = out.pcol.map(|c| c * k);
                }
                ModKind::Brightfunc(e) => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    if let Some(k) = self.value(m, ev.expr(*e)) {
                        out.pcol = out.pcol.map(|c| c * k as f32);
                    }
                }
                ModKind::Colorfunc(es) => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    // All three are evaluated, in order, even when one fails.
                    let r = self.value(m, ev.expr(es[0]));
                    let g = self.value(m, ev.expr(es[1]));
                    let b = self.value(m, ev.expr(es[2]));
                    if let (Some(r), Some(g), Some(b)) = (r, g, b) {
                        out.pcol = [out.pcol[0] * r as f32, out.pcol[1] * g as f32, out.pcol[2] * b as f32];
                    }
                }
                ModKind::Texfunc(es) => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    if let [Some(x), Some(y), Some(z)] = es.map(|e| self.value(m, ev.expr(e))) {
                        let w = DVec3::from_array(m.to_world.vector([x, y, z])) / m.to_world.sca;
                        out.pert += w.as_vec3();
                    }
                }
                ModKind::Texdata(d) => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    if let Some(v) = self.texdata(m, d, ev) {
                        let w = DVec3::from_array(m.to_world.vector(v)) / m.to_world.sca;
                        out.pert += w.as_vec3();
                    }
                }
                ModKind::Mix { fore, back, coef } => {
                    let Some(c) = self.coef(id, coef, at, ev.as_deref_mut()) else { continue };
                    let c = c.clamp(0.0, 1.0) as f32;
                    let mut sides = [Modified::NONE; 2];
                    // A side of weight 0 is not evaluated (raymixture).
                    let used = [c > FTINY, c < 1.0 - FTINY];
                    for ((side, s), used) in [fore, back].into_iter().zip(&mut sides).zip(used) {
                        if let (Some(h), true) = (side, used) {
                            self.apply(*h, at, ev.as_deref_mut(), s);
                        }
                    }
                    let [f, b] = sides;
                    out.pcol = [0, 1, 2].map(|k| out.pcol[k] * (c * f.pcol[k] + (1.0 - c) * b.pcol[k]));
                    out.pert += c * f.pert + (1.0 - c) * b.pert;
                }
                ModKind::Coefficient(_) | ModKind::Orientation(_) | ModKind::Brdf { .. } | ModKind::Material(_) => {}
                ModKind::Constant { rgb, .. } => {
                    out.pcol = [out.pcol[0] * rgb[0], out.pcol[1] * rgb[1], out.pcol[2] * rgb[2]];
                }
                ModKind::Text { pattern, .. } => {
                    let c = pattern.value(at.p.as_dvec3().to_array());
                    out.pcol = [0, 1, 2].map(|k| out.pcol[k] * c[k] as f32);
                }
                ModKind::Specdata(d) | ModKind::Specpict(d) => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    let pict = matches!(m.kind, ModKind::Specpict(_));
                    if let Some(c) = self.specdata(m, d, ev, pict) {
                        out.pcol = [0, 1, 2].map(|k| out.pcol[k] * c[k]);
                    }
                }
                ModKind::Specfunc { func, wl } => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    let Some(h) = func.handle else { continue };
                    let mut failed = None;
                    let mut seed = hash_point(at.p);
                    let c = specfunc_rgb(wl[0], wl[1], |w| match ev.call(h, &[w]) {
                        Ok(v) if v.is_finite() => v,
                        other => {
                            failed.get_or_insert(other);
                            0.0
                        }
                    }, || {
                        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                        (seed >> 11) as f64 / (1u64 << 53) as f64
                    });
                    match (c, failed) {
                        (Some(c), None) => out.pcol = [0, 1, 2].map(|k| out.pcol[k] * c[k]),
                        (_, Some(e)) => {
                            self.value(m, e);
                        }
                        _ => {}
                    }
                }
                ModKind::Data(d) => {
                    let Some(ev) = ev.as_deref_mut() else { continue };
                    self.set_ray(ev, id, at);
                    if let Some(c) = self.data(m, d, ev) {
                        out.pcol = [0, 1, 2].map(|k| out.pcol[k] * c[k] as f32);
                    }
                }
            }
        }
    }
}

/// Radiance's `FTINY` (a mixture's side of weight below it is skipped).
const FTINY: f32 = 1e-6;

impl Chains {
    /// A mixture's coefficient at `at` (before clipping), `None` where a
    /// function failed.
    fn coef(&self, id: ModifierId, c: &Coef, at: &PatternContext, ev: Option<&mut Evaluator>) -> Option<f64> {
        if let Coef::Text(t) = c {
            return Some(if t.inside(at.p.as_dvec3().to_array()) { 1.0 } else { 0.0 });
        }
        let ev = ev?;
        let m = &self.mods[id as usize];
        self.set_ray(ev, id, at);
        match c {
            Coef::Expr(e) => self.value(m, ev.expr(*e)),
            Coef::Data(d) => {
                let mut pt = [0.0; MAX_DIMS];
                for (x, &e) in pt.iter_mut().zip(&d.coords) {
                    *x = self.value(m, ev.expr(e))?;
                }
                let f = d.funcs[0].handle?;
                match &d.source {
                    // mixdata: func(value); mixpict: func(r, g, b).
                    DataSource::Arrays(a) => self.value(m, ev.call(f, &[a[0].value(&pt)])),
                    DataSource::Picture(p) => self.value(m, ev.call(f, &p.color(pt[0], pt[1]))),
                }
            }
            Coef::Text(_) => None,
        }
    }

    /// A `texdata` perturbation in the modifier's frame (t_data.c): each
    /// function of the three interpolated values.
    fn texdata(&self, m: &Modifier, d: &DataMod, ev: &mut Evaluator) -> Option<[f64; 3]> {
        let DataSource::Arrays(a) = &d.source else { return None };
        let mut pt = [0.0; MAX_DIMS];
        for (x, &e) in pt.iter_mut().zip(&d.coords) {
            *x = self.value(m, ev.expr(e))?;
        }
        let dval = [a[0].value(&pt), a[1].value(&pt), a[2].value(&pt)];
        let mut out = [0.0; 3];
        for (o, f) in out.iter_mut().zip(&d.funcs) {
            *o = self.value(m, ev.call(f.handle?, &dval))?;
        }
        Some(out)
    }

    /// A data pattern's factor (p_data.c), `None` where a function failed.
    fn data(&self, m: &Modifier, d: &DataMod, ev: &mut Evaluator) -> Option<[f64; 3]> {
        let mut pt = [0.0; MAX_DIMS];
        for (x, &e) in pt.iter_mut().zip(&d.coords) {
            *x = self.value(m, ev.expr(e))?;
        }
        let col = match &d.source {
            DataSource::Arrays(a) if d.funcs.len() == 1 => {
                let v = a[0].value(&pt);
                let b = self.value(m, ev.call(d.funcs[0].handle?, &[v]))?;
                return Some([b; 3]);
            }
            DataSource::Arrays(a) => {
                let r = a[0].value(&pt);
                let v = |k: usize| if Arc::ptr_eq(&a[k], &a[0]) { r } else { a[k].value(&pt) };
                [r, v(1), v(2)]
            }
            DataSource::Picture(p) => p.color(pt[0], pt[1]),
        };
        let mut out = [0.0; 3];
        for (k, (o, f)) in out.iter_mut().zip(&d.funcs).enumerate() {
            let args: &[f64] = if k > 0 && f.nparams < 3 { std::slice::from_ref(&col[k]) } else { &col };
            *o = self.value(m, ev.call(f.handle?, args))?;
        }
        Some(out)
    }
}

impl Chains {
    /// A `specdata` or (`pict`) `specpict` factor (p_data.c), `None`
    /// where a function failed.
    fn specdata(&self, m: &Modifier, d: &DataMod, ev: &mut Evaluator, pict: bool) -> Option<[f32; 3]> {
        let DataSource::Arrays(a) = &d.source else { return None };
        let data = &a[0];
        let mut pt = [0.0; MAX_DIMS];
        for (x, &e) in pt.iter_mut().zip(&d.coords) {
            *x = self.value(m, ev.expr(e))?;
        }
        if pict {
            // u, v: y major.
            pt.swap(0, 1);
        }
        let axis = &data.axes()[data.dims() - 1];
        let mut vector = [0f32; MAX_SPECDATA_POINTS];
        let mut samples = [0f32; MAX_SPECDATA_POINTS];
        let (vector, samples) = (&mut vector[..axis.ne], &mut samples[..axis.ne]);
        data.vector(&pt, vector);
        let h = d.funcs[0].handle?;
        let mut failed = None;
        let mut f = |v: f64, wl: f64| match ev.call(h, &[v, wl]) {
            Ok(x) if x.is_finite() => x,
            other => {
                failed.get_or_insert(other);
                0.0
            }
        };
        let c = if pict { specpict_rgb(axis, vector, samples, &mut f) } else { specdata_rgb(axis, vector, samples, &mut f) };
        match failed {
            None => Some(c),
            Some(e) => {
                self.value(m, e);
                None
            }
        }
    }
}

/// A 64-bit hash of a point, the seed of `specfunc`'s jitter there.
fn hash_point(p: Vec3) -> u64 {
    let mut h = 0xcbf29ce484222325u64;
    for c in p.to_array() {
        h = (h ^ c.to_bits() as u64).wrapping_mul(0x100000001b3);
    }
    h
}

/// What modifier `m` sees at `at` (func.c's `chanvalue`, with the
/// modifier's inverse transform), part by part.
struct Local<'a> {
    x: &'a Transform,
    at: &'a PatternContext,
}

impl Local<'_> {
    #[inline(always)]
    fn dir(&self, v: Vec3) -> [f64; 3] {
        self.x.vector(v.as_dvec3().to_array()).map(|c| c / self.x.sca)
    }
    #[inline(always)]
    fn point(&self) -> [f64; 3] {
        self.x.point(self.at.p.as_dvec3().to_array())
    }
    #[inline(always)]
    fn rdot(&self) -> f64 {
        -(self.at.d.dot(self.at.n)) as f64
    }
    /// T and Ts.
    #[inline(always)]
    fn t(&self) -> f64 {
        self.at.t as f64 * self.x.sca
    }
    #[inline(always)]
    fn origin(&self) -> [f64; 3] {
        [self.x.m[3][0], self.x.m[3][1], self.x.m[3][2]]
    }
    /// The frame's unit vector `i` (0: I, 1: J, 2: K).
    #[inline(always)]
    fn axis(&self, i: usize) -> [f64; 3] {
        let (m, s) = (&self.x.m, self.x.sca);
        [m[i][0] / s, m[i][1] / s, m[i][2] / s]
    }
    #[inline(always)]
    fn uv(&self) -> [f64; 2] {
        [self.at.uv.x as f64, self.at.uv.y as f64]
    }
}

/// Modifier `m`'s ray state at `at`: the parts in `reads` (see [`chans`]);
/// the directions, the point, Rdot and the frame's axes only if read.
fn ray_state<'a>(m: &'a Modifier, at: &PatternContext, reads: u64) -> RayState<'a> {
    let l = Local { x: &m.to_local, at };
    let mut r = RayState { t: l.t(), ts: l.t(), s: l.x.sca, origin: l.origin(), uv: l.uv(), args: &m.args, ..RayState::default() };
    if reads & chans::D != 0 {
        r.d = l.dir(at.d);
    }
    if reads & chans::N != 0 {
        r.n = l.dir(at.n);
    }
    if reads & chans::P != 0 {
        r.p = l.point();
    }
    if reads & chans::RDOT != 0 {
        r.rdot = l.rdot();
    }
    for (axis, bits, i) in [(&mut r.i, chans::I, 0), (&mut r.j, chans::J, 1), (&mut r.k, chans::K, 2)] {
        if reads & bits != 0 {
            *axis = l.axis(i);
        }
    }
    r
}

/// The channels in `reads` of modifier `m`'s ray state at `at`, written in
/// place: the values `ray_state` gives them, nothing else computed.
#[inline(always)]
fn ray_channels(m: &Modifier, at: &PatternContext, reads: u64, c: &mut Channels) {
    let l = Local { x: &m.to_local, at };
    if reads & chans::D != 0 {
        c.d(l.dir(at.d));
    }
    if reads & chans::N != 0 {
        c.n(l.dir(at.n));
    }
    if reads & chans::P != 0 {
        c.p(l.point());
    }
    if reads & chans::T != 0 {
        c.t(l.t());
    }
    if reads & chans::RDOT != 0 {
        c.rdot(l.rdot());
    }
    if reads & chans::S != 0 {
        c.s(l.x.sca);
    }
    if reads & chans::ORIGIN != 0 {
        c.origin(l.origin());
    }
    for (i, bits) in [chans::I, chans::J, chans::K].into_iter().enumerate() {
        if reads & bits != 0 {
            c.axis(i, l.axis(i));
        }
    }
    if reads & chans::TS != 0 {
        c.ts(l.t());
    }
    if reads & chans::UV != 0 {
        c.uv(l.uv());
    }
    if reads & chans::EXTRAS != 0 {
        c.extras_zero();
    }
}
