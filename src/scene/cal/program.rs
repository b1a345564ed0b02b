//! The compiled form of a set of `.cal` sources: a flat array of expression
//! nodes, the argument lists of calls, and the symbol table (one slot per
//! qualified name, as Radiance's VARDEF hard links). Built by `compile.rs`,
//! read by `eval.rs`; immutable once built, so it is `Send + Sync`.

use super::builtins::Builtin;
use std::sync::Arc;

/// Index of a node in [`Program::nodes`].
pub(crate) type NodeId = u32;
/// Index of a slot in [`Program::slots`].
pub(crate) type SlotId = u32;

/// What a call calls: a named slot, or a parameter of the enclosing
/// function holding a function's name (`dot(v1,v2) : v1(1)*v2(1)+…`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Callee {
    Slot(SlotId),
    Param(u32),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Node {
    Num(f64),
    /// `$N`, 1-based: an input field (rcalc) or a ray channel (renderer).
    Chan(u32),
    Var(SlotId),
    /// A parameter of the function being defined, 0-based.
    Arg(u32),
    Neg(NodeId),
    Add(NodeId, NodeId),
    Sub(NodeId, NodeId),
    Mul(NodeId, NodeId),
    Div(NodeId, NodeId),
    Pow(NodeId, NodeId),
    /// Arguments are `Program::arglist[args .. args + n]`.
    Call { f: Callee, args: u32, n: u32 },
}

/// A step of the postfix code `compile.rs` makes of the arithmetic parts
/// of the tree (what `eval.rs` runs without a call per node): each pushes
/// onto a small value stack or combines its top. The node ids are for the
/// slow paths (a variable not yet computed, an error's place).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Op {
    Num(f64),
    Chan(u32, NodeId),
    Var(SlotId, NodeId),
    Arg(u32, NodeId),
    Neg,
    Add,
    Sub,
    Mul,
    /// The top with a number on its right (`x + 2`) or left (`2 * x`),
    /// operands in the order written.
    AddK(f64),
    SubK(f64),
    MulK(f64),
    KAdd(f64),
    KSub(f64),
    KMul(f64),
    /// `KMul(k)` then `KAdd(c)`, one step: `c + k * top`.
    KMulKAdd(f64, f64),
    /// `MulK(k)` then `AddK(c)`, one step: `top * k + c`.
    MulKAddK(f64, f64),
    /// Before a library call's arguments: saves errno on the stack and clears it.
    LibEnter,
    /// A library call of fixed arity (`Builtin::nargs`, the `u8`). `true`:
    /// its arguments sit above the errno `LibEnter` saved; `false`: no
    /// `LibEnter`, as nothing in its arguments can set errno (no variable,
    /// parameter, tree node or guarded call), so errno is left as it is.
    Lib(Builtin, u8, bool),
    /// `$c * k` (a scaled coordinate), one step: `Chan` then `MulK`.
    ChanMulK(u16, NodeId, f64),
    /// Copies the top into temporary k (at the stack's far end) / pushes it.
    Tee(usize),
    Load(usize),
    /// Any other node, evaluated by the tree walker.
    Node(NodeId),
    Ret,
}

// A step is three words (the fused steps hold two numbers).
const _: () = assert!(std::mem::size_of::<Op>() == 24);

/// Deepest value stack postfix code may use.
pub(crate) const OP_STACK: usize = 16;

/// Where a node came from, for error messages.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Pos {
    pub src: u32,
    pub line: u32,
    pub col: u32,
}

/// The current definition of a name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Def {
    /// `x = e;` or `x : e;` (`constant`: cached for good once computed).
    Var { body: NodeId, constant: bool },
    /// `f(a,b) = e;`
    Func { body: NodeId, nparams: u32, constant: bool },
}

#[derive(Clone, Debug)]
pub(crate) struct Slot {
    /// Fully qualified name (with its context, as Radiance's `qualname`).
    pub name: String,
    pub def: Option<Def>,
    /// Library function of that name; a definition takes precedence.
    pub lib: Option<Builtin>,
}

/// The body of a native function: its arguments in, a value out. Shared
/// by the threads that evaluate the program, so `Send + Sync`.
pub type NativeFn = Arc<dyn Fn(&[f64]) -> f64 + Send + Sync>;

/// A function of the host program (calcomp's `funset`).
#[derive(Clone)]
pub(crate) struct Native {
    pub name: String,
    pub nargs: u32,
    pub f: NativeFn,
}

impl std::fmt::Debug for Native {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.name, self.nargs)
    }
}

/// A compiled set of sources. Shared between threads behind an `Arc`; each
/// thread evaluates it with its own [`super::Evaluator`].
#[derive(Clone, Debug, Default)]
pub struct Program {
    pub(crate) nodes: Vec<Node>,
    /// Height of each node's subtree: the stack depth an evaluation of it takes.
    pub(crate) heights: Vec<u32>,
    pub(crate) pos: Vec<Pos>,
    pub(crate) arglist: Vec<NodeId>,
    pub(crate) slots: Vec<Slot>,
    /// Source names, indexed by `Pos::src`.
    pub(crate) sources: Vec<String>,
    /// rcalc's output assignments `$N = e;`, sorted by channel.
    pub(crate) outputs: Vec<(u32, NodeId)>,
    /// Expressions compiled on their own (`add_expression`).
    pub(crate) exprs: Vec<NodeId>,
    pub(crate) warnings: Vec<String>,
    pub(crate) dialect: super::Dialect,
    /// Functions of the host program, indexed by `Builtin::Native`.
    pub(crate) natives: Vec<Native>,
    /// Postfix code of some nodes (made by `finish`), ending in `Op::Ret`.
    pub(crate) code: Vec<Op>,
    /// Per node: where its code starts in `code`, or `u32::MAX`.
    pub(crate) code_at: Vec<u32>,
    /// Per expression of `exprs` that names a variable whose body has
    /// postfix code (a pattern's `pr`): what evaluating it takes, so that
    /// `Evaluator::expr` goes straight to the code.
    pub(crate) expr_code: Vec<Option<ExprCode>>,
}

/// An expression naming a variable with postfix code (see `Program::expr_code`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ExprCode {
    /// The expression's node (the slow path's, for errors).
    pub node: NodeId,
    pub slot: SlotId,
    pub constant: bool,
    /// Where the body's code starts in `Program::code`.
    pub pc: u32,
    /// The recursion budget it takes: the heights of the node and of the body.
    pub frames: u32,
}

impl Program {
    pub(crate) fn where_(&self, id: NodeId) -> String {
        let p = self.pos[id as usize];
        let src = self.sources.get(p.src as usize).map_or("<expr>", String::as_str);
        format!("{src}:{}:{}", p.line, p.col)
    }

    /// The name as written by the user: the qualified name without its context.
    pub(crate) fn slot_name(&self, s: SlotId) -> &str {
        let n = &self.slots[s as usize].name;
        match n.find('`') {
            Some(i) if i > 0 => &n[..i],
            _ => n,
        }
    }

    /// Structural equality of two expressions, as Radiance's `epcmp` (numbers
    /// equal to 1e-12 relative), for the redefinition warning.
    pub(crate) fn same_expr(&self, a: NodeId, b: NodeId) -> bool {
        use Node::*;
        let same = |x, y| self.same_expr(x, y);
        match (self.nodes[a as usize], self.nodes[b as usize]) {
            (Num(x), Num(y)) => {
                if y == 0.0 {
                    x == 0.0
                } else {
                    let d = x / y;
                    (0.999999999999..=1.000000000001).contains(&d)
                }
            }
            (Chan(x), Chan(y)) | (Arg(x), Arg(y)) => x == y,
            (Var(x), Var(y)) => x == y,
            (Neg(x), Neg(y)) => same(x, y),
            (Add(a1, b1), Add(a2, b2))
            | (Sub(a1, b1), Sub(a2, b2))
            | (Mul(a1, b1), Mul(a2, b2))
            | (Div(a1, b1), Div(a2, b2))
            | (Pow(a1, b1), Pow(a2, b2)) => same(a1, a2) && same(b1, b2),
            (Call { f: f1, args: a1, n: n1 }, Call { f: f2, args: a2, n: n2 }) => {
                f1 == f2
                    && n1 == n2
                    && (0..n1).all(|i| same(self.arglist[(a1 + i) as usize], self.arglist[(a2 + i) as usize]))
            }
            _ => false,
        }
    }
}
