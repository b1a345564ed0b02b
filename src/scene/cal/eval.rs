//! Evaluation of a compiled [`Program`] with Radiance's semantics: variables
//! are computed at most once per evaluation point (a clock, as calcomp's
//! `eclock`; `:` constants once for good), function arguments are computed
//! lazily on first use and then kept for the call, and a variable that
//! refers back to itself reads its stale value (0 at first) instead of
//! recursing, as calcomp does. All state lives in the [`Evaluator`], one per
//! thread; after its first evaluations it allocates nothing.

use super::builtins::Builtin;
use super::noise::{fnoise3, NoiseCache};
use super::program::{Callee, Def, ExprCode, Node, NodeId, Op, Program, SlotId, OP_STACK};
use super::{Channels, EvalError, FnHandle, RayState, VarHandle, ExprHandle, CHANNELS};
use std::sync::Arc;

const NONE: u32 = u32::MAX;
const FOREVER: u32 = u32::MAX;
/// Budget of nested evaluation frames (the sum of the heights of the
/// expressions being evaluated), so that recursion ends in an error well
/// before a 2 MiB thread stack does.
const FRAME_LIMIT: u32 = 6000;

#[derive(Clone, Copy, Debug)]
struct Act {
    /// Start of the call's argument nodes in `arglist`, or NONE for values
    /// given by the caller of the API.
    args: u32,
    n: u32,
    parent: u32,
    /// Where the cached argument values live in `vals`.
    base: u32,
    mask: u64,
    slot: SlotId,
}

#[derive(Clone, Copy)]
enum Args {
    Nodes { start: u32, n: u32, act: u32 },
    Act(u32),
}

/// Per-thread evaluation state over a shared program.
#[derive(Debug)]
pub struct Evaluator {
    prog: Arc<Program>,
    st: State,
}

#[derive(Debug)]
struct State {
    clock: u32,
    stamp: Vec<u32>,
    cache: Vec<f64>,
    chan: Vec<f64>,
    /// `$N` is readable; false while folding constants, when division by
    /// zero and `select` out of range are errors too.
    chan_ok: bool,
    ray_args: Vec<f64>,
    has_ray: bool,
    acts: Vec<Act>,
    vals: Vec<f64>,
    frames: u32,
    err: Option<EvalError>,
    /// calcomp's errno: set by a division by zero (or by NaN) and by `select`
    /// out of range; a library function or `^` during whose evaluation it
    /// was set gives 0 (rcalc's "range error", "Illegal power").
    errno: bool,
    noise: NoiseCache,
}

impl Evaluator {
    pub fn new(prog: Arc<Program>) -> Evaluator {
        let st = State::new(&prog, true);
        Evaluator { prog, st }
    }

    pub fn program(&self) -> &Arc<Program> {
        &self.prog
    }

    /// Starts a new evaluation point with no ray (generators, rcalc without
    /// input): variables are recomputed from here on.
    pub fn new_point(&mut self) {
        self.st.tick();
    }

    /// Sets the ray channels (Dx … Lv and the BRDF extras, `arg(n)`) and
    /// starts a new evaluation point.
    pub fn set_ray(&mut self, r: &RayState) {
        self.set_ray_reading(r, super::chans::ALL);
    }

    /// `set_ray` for expressions that read only the channels in `reads`
    /// ([`Program::channels_read`]): the others are left as they were.
    /// Inlined, so that a caller's `RayState` need not be built in memory.
    #[inline(always)]
    pub fn set_ray_reading(&mut self, r: &RayState, reads: u64) {
        if let Some(c) = self.st.chan.first_chunk_mut::<CHANNELS>() {
            r.channels(c, reads);
        }
        self.st.ray_args.clear();
        self.st.ray_args.extend_from_slice(r.args);
        self.st.has_ray = true;
        self.st.tick();
    }

    /// Starts a new evaluation point with the channels written by `fill`
    /// (the others left as they were) and the primitive's real arguments
    /// `args`: `set_ray_reading` for a caller that computes only what is read.
    #[inline(always)]
    pub fn set_ray_with(&mut self, args: &[f64], fill: impl FnOnce(&mut Channels)) {
        if let Some(c) = self.st.chan.first_chunk_mut::<CHANNELS>() {
            fill(&mut Channels(c));
        }
        self.st.ray_args.clear();
        self.st.ray_args.extend_from_slice(args);
        self.st.has_ray = true;
        self.st.tick();
    }

    /// Sets `$1 $2 …` to `fields` (missing ones read 0, as rcalc) and starts
    /// a new evaluation point.
    pub fn set_inputs(&mut self, fields: &[f64]) {
        let c = &mut self.st.chan;
        if c.len() < fields.len() {
            c.resize(fields.len(), 0.0);
        }
        c[..fields.len()].copy_from_slice(fields);
        c[fields.len()..].fill(0.0);
        self.st.tick();
    }

    /// The value of a variable at the current point.
    pub fn var(&mut self, h: VarHandle) -> Result<f64, EvalError> {
        let v = self.st.var(&self.prog, h.0, NONE);
        self.st.result(v)
    }

    /// The value of an expression compiled with `add_expression`.
    pub fn expr(&mut self, h: ExprHandle) -> Result<f64, EvalError> {
        let p = &*self.prog;
        let v = match p.expr_code.get(h.0 as usize) {
            Some(&Some(e)) => self.st.var_code(p, e),
            _ => self.st.root(p, p.exprs[h.0 as usize]),
        };
        self.st.result(v)
    }

    /// Calls a function with numeric arguments.
    pub fn call(&mut self, f: FnHandle, args: &[f64]) -> Result<f64, EvalError> {
        let v = self.st.call_direct(&self.prog, f.0, args);
        self.st.result(v)
    }

    /// `call` with two arguments, for generators' `x(s,t)`.
    pub fn call2(&mut self, f: FnHandle, a: f64, b: f64) -> Result<f64, EvalError> {
        self.call(f, &[a, b])
    }

    /// rcalc's output channels `$N = e;` in order of N, as (N, value).
    pub fn outputs(&mut self, out: &mut Vec<(u32, f64)>) -> Result<(), EvalError> {
        out.clear();
        for &(ch, node) in &self.prog.outputs {
            let v = self.st.framed(&self.prog, node, NONE);
            self.st.result(v)?;
            out.push((ch, v));
        }
        Ok(())
    }
}

/// Evaluates a node of a program under construction with no channels:
/// compile-time folding of constant expressions.
pub(crate) fn fold(prog: &Program, node: NodeId) -> Result<f64, EvalError> {
    let mut st = State::new(prog, false);
    let v = st.ev(prog, node, NONE);
    st.result(v)
}

/// Evaluates `node` of `prog` once, at a fresh point.
pub(crate) fn value_of(prog: Program, node: NodeId) -> Result<f64, EvalError> {
    let mut st = State::new(&prog, true);
    let v = st.framed(&prog, node, NONE);
    st.result(v)
}

impl State {
    fn new(prog: &Program, chan_ok: bool) -> State {
        let n = prog.slots.len();
        State {
            clock: 1,
            stamp: vec![0; n],
            cache: vec![0.0; n],
            // No channels while folding: every read takes the slow path's error.
            chan: if chan_ok { vec![0.0; CHANNELS] } else { Vec::new() },
            chan_ok,
            ray_args: Vec::new(),
            has_ray: false,
            acts: Vec::new(),
            vals: Vec::new(),
            frames: 0,
            err: None,
            errno: false,
            noise: NoiseCache::default(),
        }
    }

    fn tick(&mut self) {
        self.clock += 1;
        if self.clock == FOREVER {
            for s in &mut self.stamp {
                if *s != FOREVER {
                    *s = 0;
                }
            }
            self.clock = 1;
        }
    }

    #[inline]
    fn result(&mut self, v: f64) -> Result<f64, EvalError> {
        if self.err.is_none() {
            return Ok(v);
        }
        match self.err.take() {
            None => Ok(v),
            Some(e) => {
                // An error leaves activations behind; the next call starts clean.
                self.acts.clear();
                self.vals.clear();
                self.frames = 0;
                Err(e)
            }
        }
    }

    fn fail(&mut self, prog: &Program, at: NodeId, msg: String) -> f64 {
        if self.err.is_none() {
            let at = if (at as usize) < prog.pos.len() { prog.where_(at) } else { "<call>".into() };
            self.err = Some(EvalError { message: format!("{at}: {msg}") });
        }
        0.0
    }

    /// The value of node `id`: by its postfix code if it has some.
    #[inline]
    fn ev(&mut self, p: &Program, id: NodeId, act: u32) -> f64 {
        match p.code_at.get(id as usize) {
            Some(&at) if at != NONE => self.run(p, at as usize, act),
            _ => self.tree(p, id, act),
        }
    }

    /// Runs postfix code from `pc` (the same operations in the same order
    /// as the tree walker, errno and the slow paths included).
    fn run(&mut self, p: &Program, pc: usize, act: u32) -> f64 {
        // The top of the stack lives in `acc`, the rest in `st`; indices
        // are masked to its size, so no bounds checks (the compiler keeps
        // the depth within it).
        const M: usize = OP_STACK - 1;
        let mut st = [0.0f64; OP_STACK];
        let mut sp = 0usize;
        let mut acc = 0.0f64;
        for &op in &p.code[pc..] {
            let v = match op {
                Op::Num(x) => x,
                // `$0` wraps to an index past the end: the slow path's error.
                Op::Chan(c, id) => match self.chan.get((c as usize).wrapping_sub(1)) {
                    Some(&x) => x,
                    None => self.chan(p, c, id),
                },
                Op::ChanMulK(c, id, k) => {
                    let x = match self.chan.get(usize::from(c).wrapping_sub(1)) {
                        Some(&x) => x,
                        None => self.chan(p, u32::from(c), id),
                    };
                    x * k
                }
                Op::Var(s, id) => {
                    let t = self.stamp[s as usize];
                    if t == self.clock || t == FOREVER {
                        self.cache[s as usize]
                    } else {
                        self.var(p, s, id)
                    }
                }
                Op::Arg(i, id) => self.arg(p, act, i, id),
                Op::Node(id) => self.tree(p, id, act),
                Op::LibEnter => f64::from(u8::from(std::mem::take(&mut self.errno))),
                Op::Load(k) => st[M - (k & M)],
                Op::Ret => return acc,
                _ => {
                    // `c + acc`, not `acc += c`: the operands in the order written.
                    #[allow(clippy::assign_op_pattern)]
                    match op {
                        Op::Neg => acc = -acc,
                        Op::AddK(c) => acc += c,
                        Op::SubK(c) => acc -= c,
                        Op::MulK(c) => acc *= c,
                        Op::KAdd(c) => acc = c + acc,
                        Op::KSub(c) => acc = c - acc,
                        Op::KMul(c) => acc = c * acc,
                        Op::KMulKAdd(k, c) => acc = c + k * acc,
                        Op::MulKAddK(k, c) => acc = acc * k + c,
                        Op::Tee(k) => st[M - (k & M)] = acc,
                        Op::Add | Op::Sub | Op::Mul => {
                            sp = sp.wrapping_sub(1);
                            let a = st[sp & M];
                            acc = match op {
                                Op::Add => a + acc,
                                Op::Sub => a - acc,
                                _ => a * acc,
                            };
                        }
                        Op::Lib(b, n, guarded) => {
                            // The arguments are the n - 1 below the top and the
                            // top; below them the saved errno if guarded.
                            let n = usize::from(n).clamp(1, 3);
                            let b0 = sp.wrapping_sub(n - 1);
                            let mut x = [st[b0 & M], st[b0.wrapping_add(1) & M], 0.0];
                            x[n - 1] = acc;
                            let v = self.postfix_builtin(b, x);
                            if guarded {
                                sp = b0.wrapping_sub(1);
                                acc = if self.errno {
                                    0.0
                                } else {
                                    self.errno = st[sp & M] != 0.0;
                                    v
                                };
                            } else {
                                sp = b0;
                                acc = v;
                            }
                        }
                        _ => {}
                    }
                    continue;
                }
            };
            st[sp & M] = acc;
            sp = sp.wrapping_add(1);
            acc = v;
        }
        acc
    }

    /// A library function of postfix code on its computed arguments (what
    /// `builtin` does with them; those past its arity are not read).
    #[inline]
    fn postfix_builtin(&mut self, b: Builtin, x: [f64; 3]) -> f64 {
        use Builtin::*;
        match b {
            Atan2 => x[0].atan2(x[1]),
            Fnoise3 => fnoise3([x[0], x[1], x[2]]),
            Noise3x => self.noise.noise3([x[0], x[1], x[2]], 0),
            Noise3y => self.noise.noise3([x[0], x[1], x[2]], 1),
            Noise3z => self.noise.noise3([x[0], x[1], x[2]], 2),
            Noise3 => self.noise.noise3([x[0], x[1], x[2]], 3),
            _ => b.math1(x[0]),
        }
    }

    fn tree(&mut self, p: &Program, id: NodeId, act: u32) -> f64 {
        match p.nodes[id as usize] {
            Node::Num(x) => x,
            Node::Chan(c) => self.chan(p, c, id),
            Node::Var(s) => self.var(p, s, id),
            Node::Arg(i) => self.arg(p, act, i, id),
            Node::Neg(a) => -self.operand(p, a, act),
            Node::Add(a, b) => {
                let x = self.operand(p, a, act);
                x + self.operand(p, b, act)
            }
            Node::Sub(a, b) => {
                let x = self.operand(p, a, act);
                x - self.operand(p, b, act)
            }
            Node::Mul(a, b) => {
                let x = self.operand(p, a, act);
                x * self.operand(p, b, act)
            }
            Node::Div(a, b) => {
                // calexpr.c: the divisor first; division by zero gives 0.
                let d = self.ev(p, b, act);
                // rcalc 6.0a: a NaN divisor is a division by zero when folding.
                if !self.chan_ok && d.is_nan() {
                    return self.fail(p, id, "division by zero".into());
                }
                if d == 0.0 {
                    if !self.chan_ok {
                        return self.fail(p, id, "division by zero".into());
                    }
                    self.errno = true;
                    0.0
                } else {
                    self.errno |= d.is_nan();
                    self.operand(p, a, act) / d
                }
            }
            Node::Pow(a, b) => {
                let last = std::mem::take(&mut self.errno);
                let x = self.operand(p, a, act);
                let v = x.powf(self.operand(p, b, act));
                if self.errno {
                    return 0.0;
                }
                self.errno = last;
                v
            }
            Node::Call { f, args, n } => self.call(p, f, args, n, act, id),
        }
    }

    /// An operand: numbers, channels and already computed arguments without
    /// a recursive call (most operands are leaves).
    #[inline(always)]
    fn operand(&mut self, p: &Program, id: NodeId, act: u32) -> f64 {
        match p.nodes[id as usize] {
            Node::Num(x) => x,
            Node::Chan(c) if c > 0 && (c as usize) <= self.chan.len() => self.chan[c as usize - 1],
            Node::Arg(i) if act != NONE && i < 64 => {
                let a = &self.acts[act as usize];
                if a.mask >> i & 1 != 0 {
                    self.vals[(a.base + i) as usize]
                } else {
                    self.arg(p, act, i, id)
                }
            }
            Node::Var(v) if self.stamp[v as usize] == self.clock || self.stamp[v as usize] == FOREVER => self.cache[v as usize],
            _ => self.ev(p, id, act),
        }
    }

    fn chan(&mut self, p: &Program, c: u32, id: NodeId) -> f64 {
        if !self.chan_ok {
            return self.fail(p, id, "ray parameter used in constant expression".into());
        }
        match self.chan.get((c as usize).wrapping_sub(1)) {
            Some(&v) if c > 0 => v,
            _ if c > 0 && p.dialect == super::Dialect::Rcalc => 0.0,
            _ => self.fail(p, id, format!("illegal channel number ${c}")),
        }
    }

    fn var(&mut self, p: &Program, s: SlotId, id: NodeId) -> f64 {
        let si = s as usize;
        match p.slots[si].def {
            Some(Def::Var { body, constant }) => {
                let st = self.stamp[si];
                if st == self.clock || st == FOREVER {
                    return self.cache[si];
                }
                // Stamped before evaluation: a self-reference reads the old value.
                self.stamp[si] = if constant { FOREVER } else { self.clock };
                let v = self.framed(p, body, NONE);
                self.cache[si] = v;
                v
            }
            _ => {
                let name = p.slot_name(s).to_string();
                self.fail(p, id, format!("undefined variable `{name}`"))
            }
        }
    }

    /// `framed(node)` at the top: an expression that names a variable (a
    /// pattern's `pr`) goes to the variable without the tree walker between.
    #[inline]
    fn root(&mut self, p: &Program, node: NodeId) -> f64 {
        let Node::Var(s) = p.nodes[node as usize] else { return self.framed(p, node, NONE) };
        let h = p.heights[node as usize];
        if self.frames + h > FRAME_LIMIT {
            return self.fail(p, node, format!("recursion too deep ({} nested calls)", self.acts.len()));
        }
        self.frames += h;
        let v = self.var(p, s, node);
        self.frames -= h;
        v
    }

    /// `root` of a variable whose body has postfix code: the same checks,
    /// stamps and frames, without the steps between.
    #[inline]
    fn var_code(&mut self, p: &Program, e: ExprCode) -> f64 {
        if self.frames + e.frames > FRAME_LIMIT {
            return self.root(p, e.node);
        }
        let si = e.slot as usize;
        let (Some(&t), Some(&c)) = (self.stamp.get(si), self.cache.get(si)) else { return self.root(p, e.node) };
        if t == self.clock || t == FOREVER {
            return c;
        }
        self.stamp[si] = if e.constant { FOREVER } else { self.clock };
        self.frames += e.frames;
        let v = self.run(p, e.pc as usize, NONE);
        self.frames -= e.frames;
        self.cache[si] = v;
        v
    }

    /// Evaluates `node` as a new frame of the recursion budget.
    fn framed(&mut self, p: &Program, node: NodeId, act: u32) -> f64 {
        let h = p.heights[node as usize];
        if self.frames + h > FRAME_LIMIT {
            return self.fail(p, node, format!("recursion too deep ({} nested calls)", self.acts.len()));
        }
        self.frames += h;
        let v = self.ev(p, node, act);
        self.frames -= h;
        v
    }

    fn arg(&mut self, p: &Program, act: u32, i: u32, id: NodeId) -> f64 {
        if act == NONE {
            return self.fail(p, id, "function parameter used outside a call".into());
        }
        let a = self.acts[act as usize];
        if i < 64 && a.mask >> i & 1 != 0 {
            return self.vals[(a.base + i) as usize];
        }
        if i >= a.n || a.args == NONE {
            let name = p.slot_name(a.slot).to_string();
            return self.fail(p, id, format!("{name}: too few arguments"));
        }
        let e = p.arglist[(a.args + i) as usize];
        let v = self.framed(p, e, a.parent);
        if i < 64 {
            let a = &mut self.acts[act as usize];
            a.mask |= 1 << i;
            self.vals[(a.base + i) as usize] = v;
        }
        v
    }

    /// The slot named by parameter `i` of activation `act` (a function passed
    /// by name, possibly through several calls).
    fn argf(&mut self, p: &Program, mut act: u32, mut i: u32, id: NodeId) -> Option<SlotId> {
        loop {
            if act == NONE {
                self.fail(p, id, "function parameter used outside a call".into());
                return None;
            }
            let a = self.acts[act as usize];
            if a.args == NONE || i >= a.n {
                let name = p.slot_name(a.slot).to_string();
                let what = if a.args == NONE { "argument not a function" } else { "too few arguments" };
                self.fail(p, id, format!("{name}: {what}"));
                return None;
            }
            match p.nodes[p.arglist[(a.args + i) as usize] as usize] {
                Node::Var(s) => return Some(s),
                Node::Arg(j) => {
                    act = a.parent;
                    i = j;
                }
                _ => {
                    let name = p.slot_name(a.slot).to_string();
                    self.fail(p, id, format!("{name}: argument not a function"));
                    return None;
                }
            }
        }
    }

    fn push(&mut self, args: u32, n: u32, parent: u32, slot: SlotId) -> u32 {
        let base = self.vals.len() as u32;
        self.vals.resize(self.vals.len() + n as usize, 0.0);
        self.acts.push(Act { args, n, parent, base, mask: 0, slot });
        (self.acts.len() - 1) as u32
    }

    fn pop(&mut self) {
        if let Some(a) = self.acts.pop() {
            self.vals.truncate(a.base as usize);
        }
    }

    #[inline(never)]
    fn call(&mut self, p: &Program, f: Callee, args: u32, n: u32, act: u32, id: NodeId) -> f64 {
        if self.err.is_some() {
            return 0.0;
        }
        let s = match f {
            Callee::Slot(s) => s,
            Callee::Param(i) => match self.argf(p, act, i, id) {
                Some(s) => s,
                None => return 0.0,
            },
        };
        let slot = &p.slots[s as usize];
        match (slot.def, slot.lib) {
            (Some(Def::Func { body, .. }), _) => {
                let a = self.push(args, n, act, s);
                let v = self.framed(p, body, a);
                self.pop();
                v
            }
            (_, Some(b)) => self.library(p, b, Args::Nodes { start: args, n, act }, id),
            _ => {
                let name = p.slot_name(s).to_string();
                self.fail(p, id, format!("undefined function `{name}`"))
            }
        }
    }

    fn call_direct(&mut self, p: &Program, s: SlotId, vals: &[f64]) -> f64 {
        let n = vals.len() as u32;
        let a = self.push(NONE, n, NONE, s);
        let base = self.acts[a as usize].base as usize;
        self.vals[base..base + vals.len()].copy_from_slice(vals);
        self.acts[a as usize].mask = if n >= 64 { !0 } else { (1u64 << n) - 1 };
        let slot = &p.slots[s as usize];
        let at = p.nodes.len() as NodeId;
        let v = match (slot.def, slot.lib) {
            (Some(Def::Func { body, .. }), _) => self.framed(p, body, a),
            (_, Some(b)) => self.library(p, b, Args::Act(a), at),
            _ => {
                let name = p.slot_name(s).to_string();
                self.fail(p, at, format!("undefined function `{name}`"))
            }
        };
        self.pop();
        v
    }

    fn get(&mut self, p: &Program, a: Args, k: u32, id: NodeId) -> f64 {
        match a {
            Args::Nodes { start, n, act } => {
                if k >= n {
                    return self.fail(p, id, "too few arguments".into());
                }
                self.operand(p, p.arglist[(start + k) as usize], act)
            }
            Args::Act(act) => self.arg(p, act, k, id),
        }
    }

    fn count(&self, a: Args) -> u32 {
        match a {
            Args::Nodes { n, .. } => n,
            Args::Act(act) => self.acts[act as usize].n,
        }
    }

    /// calfunc.c's `libfunc`: errno cleared before, checked after.
    fn library(&mut self, p: &Program, b: Builtin, a: Args, id: NodeId) -> f64 {
        let last = std::mem::take(&mut self.errno);
        let v = self.builtin(p, b, a, id);
        if self.errno {
            return 0.0; // errno stays set: enclosing library calls give 0 too
        }
        self.errno = last;
        v
    }

    #[inline(never)]
    fn builtin(&mut self, p: &Program, b: Builtin, a: Args, id: NodeId) -> f64 {
        use Builtin::*;
        let n = self.count(a);
        if let Native(k) = b {
            return self.native(p, k, a, id);
        }
        if n < b.nargs() {
            return self.fail(p, id, format!("{}: too few arguments", builtin_name(p, id, b)));
        }
        match b {
            If => {
                if self.get(p, a, 0, id) > 0.0 {
                    self.get(p, a, 1, id)
                } else {
                    self.get(p, a, 2, id)
                }
            }
            Select => {
                // Rounded down, as rcalc 6.0a does (select(-0.8, …) is out of range).
                let k = (self.get(p, a, 0, id) + 0.5).floor() as i64;
                if k == 0 {
                    f64::from(n - 1)
                } else if k < 1 || k > i64::from(n) - 1 {
                    if !self.chan_ok {
                        return self.fail(p, id, "select: domain error".into());
                    }
                    self.errno = true;
                    0.0 // calfunc.c: domain error, 0
                } else {
                    self.get(p, a, k as u32, id)
                }
            }
            Min | Max => {
                let mut m = self.get(p, a, 0, id);
                for k in 1..n {
                    let x = self.get(p, a, k, id);
                    if (b == Min && x < m) || (b == Max && x > m) {
                        m = x;
                    }
                }
                m
            }
            Atan2 => {
                let y = self.get(p, a, 0, id);
                y.atan2(self.get(p, a, 1, id))
            }
            Arg => {
                if !self.has_ray {
                    return self.fail(p, id, "arg(n) called without a context".into());
                }
                let k = (self.get(p, a, 0, id) + 0.5) as i64;
                if k < 1 {
                    self.ray_args.len() as f64
                } else {
                    match self.ray_args.get(k as usize - 1) {
                        Some(&v) => v,
                        None => self.fail(p, id, format!("missing real argument {k}")),
                    }
                }
            }
            Noise3 | Noise3x | Noise3y | Noise3z | Fnoise3 => {
                let x = [self.get(p, a, 0, id), self.get(p, a, 1, id), self.get(p, a, 2, id)];
                match b {
                    Fnoise3 => fnoise3(x),
                    Noise3x => self.noise.noise3(x, 0),
                    Noise3y => self.noise.noise3(x, 1),
                    Noise3z => self.noise.noise3(x, 2),
                    _ => self.noise.noise3(x, 3),
                }
            }
            _ => {
                let x = self.get(p, a, 0, id);
                b.math1(x)
            }
        }
    }
}

impl State {
    /// A host function: its arguments are computed in order onto the value
    /// stack (calls among them push above them) and handed over as a slice.
    fn native(&mut self, p: &Program, k: u32, a: Args, id: NodeId) -> f64 {
        let nat = &p.natives[k as usize];
        if self.count(a) < nat.nargs {
            return self.fail(p, id, format!("{}: too few arguments", nat.name));
        }
        let start = self.vals.len();
        for i in 0..nat.nargs {
            let v = self.get(p, a, i, id);
            self.vals.push(v);
        }
        let v = if self.err.is_some() { 0.0 } else { (nat.f)(&self.vals[start..]) };
        self.vals.truncate(start);
        v
    }
}

fn builtin_name(p: &Program, id: NodeId, b: Builtin) -> String {
    match p.nodes.get(id as usize) {
        Some(Node::Call { f: Callee::Slot(s), .. }) => p.slot_name(*s).to_string(),
        _ => format!("{b:?}").to_lowercase(),
    }
}
