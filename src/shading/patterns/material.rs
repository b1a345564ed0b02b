//! The function-language parts of BRTDfunc, WGMDfunc, prism1, prism2 and
//! plasdata, metdata, transdata ([`ModKind::Material`]), evaluated at a hit
//! on the per-thread evaluator the patterns use.
//!
//! [`Chains::material`] sets the ray channels in the material's frame, the
//! perturbed normal `NxP NyP NzP`, its `RdotP` and the colour `CrP CgP CbP`
//! (m_brdf.c's setbrdfunc); `DxA DyA DzA` read 0, as Radiance gives rays
//! that do not aim at a virtual source. A value that fails or is not
//! finite is `None` (and warned about once, as the patterns' rule).

use super::{ray_state, Chains, PatternContext};
use crate::scene::cal::Evaluator;
use crate::scene::modifier::MaterialFuncs;
use crate::scene::{ModKind, Modifier, ModifierId, Rgb};
use glam::{DVec3, Vec3};

/// A material's functions at one hit.
pub struct MaterialEval<'e> {
    ev: &'e mut Evaluator,
    m: &'e Modifier,
    f: &'e MaterialFuncs,
    chains: &'e Chains,
}

impl Chains {
    /// Runs `f` on the functions of modifier `id` at `at`, with the unit
    /// normal `n` (perturbed, facing the ray) and colour `color` as the
    /// `…P` variables; `None` if the scene has no functions.
    pub fn material<R>(&self, id: ModifierId, at: &PatternContext, n: Vec3, color: Rgb, f: impl FnOnce(&mut MaterialEval) -> R) -> Option<R> {
        let m = &self.mods[id as usize];
        let ModKind::Material(funcs) = &m.kind else { return None };
        self.with_evaluator(|ev| {
            let ev = ev?;
            let mut r = ray_state(m, at, crate::scene::cal::chans::ALL);
            r.n_perturbed = local_dir(m, n);
            r.rdot_perturbed = -at.d.dot(n) as f64;
            r.c_perturbed = color.map(f64::from);
            ev.set_ray(&r);
            Some(f(&mut MaterialEval { ev, m, f: funcs, chains: self }))
        })
    }
}

/// World direction `v` in the modifier's frame, unscaled.
fn local_dir(m: &Modifier, v: Vec3) -> [f64; 3] {
    let x = &m.to_local;
    x.vector(v.as_dvec3().to_array()).map(|c| c / x.sca)
}

impl MaterialEval<'_> {
    /// Expression `i` at the hit.
    pub fn expr(&mut self, i: usize) -> Option<f64> {
        let v = self.ev.expr(self.f.exprs[i]);
        self.chains.value(self.m, v)
    }

    /// Function `i` of the world direction `w` (x y z in the material's
    /// frame, then the source solid angle 0), after `lead` leading
    /// arguments (the data value of the *data materials); 0 if not given.
    pub fn call(&mut self, i: usize, lead: Option<f64>, w: Vec3) -> Option<f64> {
        let Some((h, n)) = self.f.funcs[i] else { return Some(0.0) };
        let d = local_dir(self.m, w);
        let mut args = [0.0; 5];
        let k = usize::from(lead.is_some());
        args[0] = lead.unwrap_or(0.0);
        args[k..k + 3].copy_from_slice(&d);
        let v = self.ev.call(h, &args[..(n as usize).min(k + 4)]);
        self.chains.value(self.m, v)
    }

    /// The interpolated data value at the coordinates functions
    /// `from..from + dims` give for `w` (plasdata, metdata, transdata).
    pub fn data_value(&mut self, from: usize, w: Vec3) -> Option<f64> {
        let data = self.f.data.clone()?;
        let mut pt = [0.0; crate::scene::data::MAX_DIMS];
        for (k, p) in pt.iter_mut().enumerate().take(data.dims()) {
            *p = self.call(from + k, None, w)?;
        }
        Some(data.value(&pt[..data.dims()]))
    }

    /// Vector `v` of the material's frame in world space (a prism's
    /// direction, an orientation).
    pub fn to_world(&self, v: [f64; 3]) -> Vec3 {
        DVec3::from_array(self.m.to_world.vector(v)).as_vec3()
    }
}
