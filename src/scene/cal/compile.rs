//! The reader of Radiance's function language (calexpr.c, caldefn.c):
//! tokens, the recursive-descent grammar and the symbol table, building a
//! [`Program`] source by source. Grammar, with Radiance's precedence:
//!
//! ```text
//! statement := ';' | '$'N '=' E1 | name ['(' param {',' param} ')'] ('='|':') E1
//! E1 := E1 ('+'|'-') E2 | E2          E2 := E2 ('*'|'/') E3 | E3
//! E3 := E4 '^' E3 | E4  (right)        E4 := '-' E5 | '+' E5 | E5
//! E5 := '(' E1 ')' | '$'N | number | name | name '(' E1 {',' E1} ')'
//! ```
//!
//! So `-x^2` is `(-x)^2` and `2^-3` is `2^(-3)`; `--x` is an error, as in
//! rcalc. Names resolve when read, to the most qualified existing name in
//! the current context (caldefn.c's `varinsert`), so a later definition
//! replaces an earlier one everywhere it is used. Constant subexpressions,
//! `:` constants and calls of constant functions with constant arguments
//! are folded when read (E_RCONST, which rcalc 6.0a and rtrace both use; a
//! folded constant keeps its value if redefined later, with a warning);
//! `x / c` becomes `x * (1/c)` and a constant divisor without an inverse is
//! an error, as in Radiance 6.0a.

use super::builtins;
use super::eval::fold;
use super::builtins::Builtin;
use super::program::{Callee, Def, ExprCode, Native, NativeFn, Node, NodeId, Op, Pos, Program, Slot, SlotId, OP_STACK};
use super::{CalError, Dialect};
use std::collections::HashMap;

/// Deepest nesting of parentheses, calls and operators before the reader
/// gives up (its own stack).
const MAX_NESTING: u32 = 200;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Chan(u32),
    Punct(u8),
    Eof,
}

struct Parser<'a> {
    text: &'a [u8],
    i: usize,
    line: u32,
    col: u32,
    tok: Tok,
    tpos: Pos,
    src: u32,
    name: &'a str,
    nesting: u32,
    /// Parameters of the function being defined.
    params: Vec<String>,
}

fn is_id(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'`'
}

impl<'a> Parser<'a> {
    fn err<T>(&self, msg: &str) -> Result<T, CalError> {
        Err(CalError::Syntax { file: self.name.to_string(), line: self.tpos.line, col: self.tpos.col, msg: msg.to_string() })
    }

    fn bump(&mut self) {
        if self.text[self.i] == b'\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        self.i += 1;
    }

    fn peek(&self) -> Option<u8> {
        self.text.get(self.i).copied()
    }

    /// Skips white space and `{ … }` comments, which nest.
    fn skip(&mut self) -> Result<(), CalError> {
        while let Some(c) = self.peek() {
            if c.is_ascii_whitespace() {
                self.bump();
            } else if c == b'{' {
                let start = Pos { src: self.src, line: self.line, col: self.col };
                let mut depth = 0u32;
                loop {
                    match self.peek() {
                        None => {
                            self.tpos = start;
                            return self.err("'}' expected to close this comment");
                        }
                        Some(b'{') => depth += 1,
                        Some(b'}') => depth -= 1,
                        _ => {}
                    }
                    self.bump();
                    if depth == 0 {
                        break;
                    }
                }
            } else {
                break;
            }
        }
        Ok(())
    }

    fn digits(&mut self, s: &mut String) {
        while let Some(c) = self.peek().filter(u8::is_ascii_digit) {
            s.push(c as char);
            self.bump();
        }
    }

    fn next(&mut self) -> Result<(), CalError> {
        self.skip()?;
        self.tpos = Pos { src: self.src, line: self.line, col: self.col };
        let Some(c) = self.peek() else {
            self.tok = Tok::Eof;
            return Ok(());
        };
        self.tok = if c.is_ascii_alphabetic() || c == b'`' {
            let start = self.i;
            while self.peek().is_some_and(is_id) {
                self.bump();
            }
            Tok::Name(String::from_utf8_lossy(&self.text[start..self.i]).into_owned())
        } else if c.is_ascii_digit() || c == b'.' {
            let mut s = String::new();
            self.digits(&mut s);
            if self.peek() == Some(b'.') {
                s.push('.');
                self.bump();
                if s.len() == 1 && !self.peek().is_some_and(|c| c.is_ascii_digit()) {
                    return self.err("badly formed number");
                }
                self.digits(&mut s);
            }
            if matches!(self.peek(), Some(b'e' | b'E')) {
                s.push('e');
                self.bump();
                if let Some(c @ (b'+' | b'-')) = self.peek() {
                    s.push(c as char);
                    self.bump();
                }
                if !self.peek().is_some_and(|c| c.is_ascii_digit()) {
                    return self.err("missing exponent");
                }
                self.digits(&mut s);
            }
            match s.parse::<f64>() {
                Ok(x) => Tok::Num(x),
                Err(_) => return self.err("badly formed number"),
            }
        } else if c == b'$' {
            self.bump();
            let mut s = String::new();
            self.digits(&mut s);
            Tok::Chan(s.parse().unwrap_or(0))
        } else {
            self.bump();
            Tok::Punct(c)
        };
        Ok(())
    }

    fn is(&self, c: u8) -> bool {
        self.tok == Tok::Punct(c)
    }

    fn expect(&mut self, c: u8) -> Result<(), CalError> {
        if !self.is(c) {
            return self.err(&format!("'{}' expected", c as char));
        }
        self.next()
    }
}

/// Builds a [`Program`]: sources are read in order into one symbol table.
pub struct Builder {
    prog: Program,
    index: HashMap<String, SlotId>,
}

impl Builder {
    pub fn new(dialect: Dialect) -> Builder {
        let mut b = Builder { prog: Program { dialect, ..Program::default() }, index: HashMap::new() };
        let base: &[(&str, &str)] = match dialect {
            // rcalc 6.0a knows PI without any file.
            Dialect::Rcalc => &[("PI : 3.14159265358979323846;", "<rcalc>")],
            Dialect::Renderer => &[(super::RAY_CHANNELS, "<func.c>"), (super::RAYINIT_CAL, "rayinit.cal")],
            // The generators' PI and curves come from the host (`constant`, `native`).
            Dialect::Generator => &[],
        };
        // Library names have slots from the start, so that they can be looked up.
        for name in builtins::names(dialect) {
            b.slot_exact(name, name);
        }
        for (text, name) in base {
            if let Err(e) = b.add_source(text, name, "") {
                unreachable!("built-in source {name} does not compile: {e}");
            }
        }
        b
    }

    pub fn finish(mut self) -> Program {
        self.lower();
        self.prog
    }

    /// Rewrites, for speed, what evaluates the same without the indirection
    /// (same operations in the same order, so the same bits): a use of a
    /// variable defined as a ray channel (rayinit's `Px = $7`) reads the
    /// channel, and a call of a small function that calls only the library
    /// is replaced by its body with the arguments in place of the parameters
    /// (only where each parameter is used at most once or its argument is a
    /// leaf: an argument is computed at its first use either way, and
    /// leaves give the same value at each use). The redefinitions are done
    /// by then: this runs on the finished symbol table.
    fn lower(&mut self) {
        let n = self.prog.nodes.len();
        for id in 0..n {
            if let Node::Var(s) = self.prog.nodes[id] {
                if let Some(Def::Var { body, constant: false }) = self.prog.slots[s as usize].def {
                    if let Node::Chan(c) = self.prog.nodes[body as usize] {
                        if c >= 1 && (c as usize <= super::CHANNELS || self.prog.dialect == Dialect::Rcalc) {
                            self.prog.nodes[id] = Node::Chan(c);
                        }
                    }
                }
            }
        }
        let mut changed = false;
        for id in 0..n {
            let Node::Call { f: Callee::Slot(s), args, n: nargs } = self.prog.nodes[id] else { continue };
            let Some(Def::Func { body, nparams, .. }) = self.prog.slots[s as usize].def else { continue };
            if nargs < nparams || !self.inlinable(body, args) {
                continue;
            }
            let actual: Vec<NodeId> = self.prog.arglist[args as usize..(args + nparams) as usize].to_vec();
            let root = self.copy_body(body, &actual);
            self.prog.nodes[id] = self.prog.nodes[root as usize];
            self.prog.pos[id] = self.prog.pos[root as usize];
            changed = true;
        }
        if changed {
            self.prog.heights = heights(&self.prog);
        }
        self.postfix();
    }

    /// Postfix code for each arithmetic node (see [`Op`]) of height at most
    /// 16 that is not part of its parent's code: the roots of definitions
    /// and expressions, and the operands of what stays in the tree.
    fn postfix(&mut self) {
        let p = &mut self.prog;
        let n = p.nodes.len();
        let mut covered = vec![false; n];
        for id in 0..n {
            if p.heights[id] <= MAX_CODE_HEIGHT && simple(p, id as NodeId) {
                let kids: Vec<NodeId> = children(p, id as NodeId).collect();
                for k in kids {
                    covered[k as usize] = true;
                }
            }
        }
        p.code.clear();
        p.code_at = vec![u32::MAX; n];
        let mut code = std::mem::take(&mut p.code);
        for (id, &covered) in covered.iter().enumerate() {
            if covered || p.heights[id] > MAX_CODE_HEIGHT || !simple(p, id as NodeId) {
                continue;
            }
            let start = code.len();
            let mut e = Emit { p, code: &mut code, depth: 0, top: 0, tmps: 0, params: None };
            e.emit(id as NodeId);
            if e.top + e.tmps > OP_STACK {
                code.truncate(start);
                continue;
            }
            code.push(Op::Ret);
            p.code_at[id] = start as u32;
        }
        p.code = code;
        let entry = |node: NodeId| {
            let Node::Var(slot) = p.nodes[node as usize] else { return None };
            let Some(Def::Var { body, constant }) = p.slots[slot as usize].def else { return None };
            let pc = p.code_at[body as usize];
            let frames = p.heights[node as usize] + p.heights[body as usize];
            (pc != u32::MAX).then_some(ExprCode { node, slot, constant, pc, frames })
        };
        p.expr_code = p.exprs.iter().map(|&e| entry(e)).collect();
    }

    /// A body of at most 48 nodes calling only library functions, each of
    /// whose parameters is used at most once unless the call's argument
    /// for it is a leaf.
    fn inlinable(&self, body: NodeId, args: u32) -> bool {
        let p = &self.prog;
        let mut uses = [0u32; 16];
        let mut todo = vec![body];
        let mut size = 0;
        while let Some(id) = todo.pop() {
            size += 1;
            if size > 48 {
                return false;
            }
            match p.nodes[id as usize] {
                Node::Num(_) | Node::Chan(_) | Node::Var(_) => {}
                Node::Arg(i) => match uses.get_mut(i as usize) {
                    Some(u) => *u += 1,
                    None => return false,
                },
                Node::Neg(a) => todo.push(a),
                Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => {
                    todo.extend([a, b]);
                }
                Node::Call { f: Callee::Slot(s), args, n } => {
                    let slot = &p.slots[s as usize];
                    if slot.def.is_some() || slot.lib.is_none() {
                        return false;
                    }
                    todo.extend_from_slice(&p.arglist[args as usize..(args + n) as usize]);
                }
                Node::Call { f: Callee::Param(_), .. } => return false,
            }
        }
        uses.iter().enumerate().all(|(i, &u)| {
            u <= 1 || matches!(p.nodes[p.arglist[args as usize + i] as usize], Node::Num(_) | Node::Chan(_) | Node::Var(_) | Node::Arg(_))
        })
    }

    /// A copy of the body `id` with parameter `i` replaced by node `actual[i]`.
    fn copy_body(&mut self, id: NodeId, actual: &[NodeId]) -> NodeId {
        let pos = self.prog.pos[id as usize];
        let n = self.prog.nodes[id as usize];
        let two = |b: &mut Self, a: NodeId, c: NodeId| (b.copy_body(a, actual), b.copy_body(c, actual));
        let new = match n {
            Node::Num(_) | Node::Chan(_) | Node::Var(_) => return id,
            Node::Arg(i) => return actual[i as usize],
            Node::Neg(a) => Node::Neg(self.copy_body(a, actual)),
            Node::Add(a, b) => {
                let (a, b) = two(self, a, b);
                Node::Add(a, b)
            }
            Node::Sub(a, b) => {
                let (a, b) = two(self, a, b);
                Node::Sub(a, b)
            }
            Node::Mul(a, b) => {
                let (a, b) = two(self, a, b);
                Node::Mul(a, b)
            }
            Node::Div(a, b) => {
                let (a, b) = two(self, a, b);
                Node::Div(a, b)
            }
            Node::Pow(a, b) => {
                let (a, b) = two(self, a, b);
                Node::Pow(a, b)
            }
            Node::Call { f, args, n } => {
                let new: Vec<NodeId> = (args..args + n).map(|i| self.prog.arglist[i as usize]).collect();
                let new: Vec<NodeId> = new.into_iter().map(|a| self.copy_body(a, actual)).collect();
                let start = self.prog.arglist.len() as u32;
                self.prog.arglist.extend_from_slice(&new);
                Node::Call { f, args: start, n }
            }
        };
        self.node(new, pos)
    }

    /// Goes on building a finished program (its symbol table rebuilt).
    pub fn resume(prog: Program) -> Builder {
        let index = prog.slots.iter().enumerate().map(|(i, s)| (s.name.clone(), i as SlotId)).collect();
        Builder { prog, index }
    }

    /// calcomp's `doptimize` (`epflatten`) on everything read so far: a
    /// chain of sums (or of products) is one list, added (multiplied) left
    /// to right, whatever the parentheses, and its constants are combined
    /// into the first one's place: `a+(b+2)+3` is `(a+b)+5`.
    pub fn optimize(&mut self) {
        for s in 0..self.prog.slots.len() {
            let def = match self.prog.slots[s].def {
                Some(Def::Var { body, constant }) => Def::Var { body: self.flatten(body), constant },
                Some(Def::Func { body, nparams, constant }) => Def::Func { body: self.flatten(body), nparams, constant },
                None => continue,
            };
            self.prog.slots[s].def = Some(def);
        }
        for i in 0..self.prog.outputs.len() {
            self.prog.outputs[i].1 = self.flatten(self.prog.outputs[i].1);
        }
        for i in 0..self.prog.exprs.len() {
            self.prog.exprs[i] = self.flatten(self.prog.exprs[i]);
        }
    }

    /// `id` with its sums and products flattened (new nodes; the old ones
    /// stay unreferenced).
    fn flatten(&mut self, id: NodeId) -> NodeId {
        let pos = self.prog.pos[id as usize];
        let n = self.prog.nodes[id as usize];
        let add = matches!(n, Node::Add(..));
        match n {
            Node::Add(..) | Node::Mul(..) => {
                let mut terms = Vec::new();
                self.terms(id, add, &mut terms);
                let mut first_num: Option<(usize, f64)> = None;
                let mut kept = Vec::with_capacity(terms.len());
                for t in terms {
                    match (self.num(t), &mut first_num) {
                        (Some(x), Some((_, c))) => *c = if add { *c + x } else { *c * x },
                        (Some(x), None) => {
                            first_num = Some((kept.len(), x));
                            kept.push(t);
                        }
                        (None, _) => kept.push(self.flatten(t)),
                    }
                }
                if let Some((k, c)) = first_num {
                    kept[k] = self.node(Node::Num(c), self.prog.pos[kept[k] as usize]);
                }
                let mut acc = kept[0];
                for &t in &kept[1..] {
                    acc = self.node(if add { Node::Add(acc, t) } else { Node::Mul(acc, t) }, pos);
                }
                acc
            }
            Node::Neg(a) => {
                let a = self.flatten(a);
                self.node(Node::Neg(a), pos)
            }
            Node::Sub(a, b) | Node::Div(a, b) | Node::Pow(a, b) => {
                let (a, b) = (self.flatten(a), self.flatten(b));
                let n = match n {
                    Node::Sub(..) => Node::Sub(a, b),
                    Node::Div(..) => Node::Div(a, b),
                    _ => Node::Pow(a, b),
                };
                self.node(n, pos)
            }
            Node::Call { f, args, n } => {
                let new: Vec<NodeId> = (args..args + n).map(|i| self.prog.arglist[i as usize]).collect();
                let new: Vec<NodeId> = new.into_iter().map(|a| self.flatten(a)).collect();
                let start = self.prog.arglist.len() as u32;
                self.prog.arglist.extend_from_slice(&new);
                self.node(Node::Call { f, args: start, n }, pos)
            }
            Node::Num(_) | Node::Chan(_) | Node::Var(_) | Node::Arg(_) => id,
        }
    }

    /// The terms of the chain of sums (`add`) or products at `id`, in order
    /// (a loop: a chain is as long as the source's `+x+x…`).
    fn terms(&self, id: NodeId, add: bool, out: &mut Vec<NodeId>) {
        let mut todo = vec![id];
        while let Some(n) = todo.pop() {
            match (self.prog.nodes[n as usize], add) {
                (Node::Add(a, b), true) | (Node::Mul(a, b), false) => todo.extend([b, a]),
                _ => out.push(n),
            }
        }
    }

    /// The global slot of a name the host defines.
    fn host_slot(&mut self, name: &str) -> SlotId {
        let q = qualname(name, 0, "").unwrap_or_else(|| name.to_string());
        self.slot_exact(&q, &q)
    }

    /// calcomp's `varset(name, ':', value)`: a global constant.
    pub fn define_constant(&mut self, name: &str, value: f64) {
        self.prog.sources.push("<host>".into());
        let pos = Pos { src: (self.prog.sources.len() - 1) as u32, line: 0, col: 0 };
        let body = self.node(Node::Num(value), pos);
        let s = self.host_slot(name);
        self.prog.slots[s as usize].def = Some(Def::Var { body, constant: true });
    }

    /// calcomp's `funset(name, nargs, ':', f)`: a global library function; a
    /// definition of the same name in the sources takes precedence.
    pub fn define_native(&mut self, name: &str, nargs: u32, f: NativeFn) {
        let s = self.host_slot(name);
        let k = self.prog.natives.len() as u32;
        let name = self.prog.slots[s as usize].name.clone();
        self.prog.natives.push(Native { name, nargs, f });
        self.prog.slots[s as usize].lib = Some(builtins::Builtin::Native(k));
    }

    pub(crate) fn program(&self) -> &Program {
        &self.prog
    }

    fn node(&mut self, n: Node, pos: Pos) -> NodeId {
        let h = |id: &NodeId| self.prog.heights[*id as usize];
        let height = 1 + match n {
            Node::Neg(a) => h(&a),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => h(&a).max(h(&b)),
            Node::Call { args, n, .. } => {
                self.prog.arglist[args as usize..(args + n) as usize].iter().map(h).max().unwrap_or(0)
            }
            _ => 0,
        };
        self.prog.nodes.push(n);
        self.prog.heights.push(height);
        self.prog.pos.push(pos);
        (self.prog.nodes.len() - 1) as NodeId
    }

    fn slot_exact(&mut self, qname: &str, lib_name: &str) -> SlotId {
        if let Some(&s) = self.index.get(qname) {
            return s;
        }
        let lib = builtins::lookup(lib_name, self.prog.dialect);
        self.prog.slots.push(Slot { name: qname.to_string(), def: None, lib });
        let s = (self.prog.slots.len() - 1) as SlotId;
        self.index.insert(qname.to_string(), s);
        s
    }

    /// caldefn.c's `varlookup`: the most qualified existing name.
    pub(crate) fn lookup(&self, name: &str, ctx: &str) -> Option<SlotId> {
        (0..).map_while(|lvl| qualname(name, lvl, ctx)).find_map(|q| self.index.get(&q).copied())
    }

    /// caldefn.c's `varinsert`: link a name used in an expression.
    fn reference(&mut self, name: &str, ctx: &str) -> SlotId {
        if let Some(s) = self.lookup(name, ctx) {
            return s;
        }
        if builtins::lookup(name, self.prog.dialect).is_some() {
            return self.slot_exact(name, name);
        }
        let q = qualname(name, 0, ctx).unwrap_or_else(|| name.to_string());
        self.slot_exact(&q, &q)
    }

    /// Reads one source (a file's text or an `-e` string) in context `ctx`
    /// (as Radiance's `setcontext` gives it: "" or "`name").
    pub fn add_source(&mut self, text: &str, name: &str, ctx: &str) -> Result<(), CalError> {
        let mut p = self.parser(text, name);
        p.next()?;
        while p.tok != Tok::Eof {
            self.statement(&mut p, ctx)?;
        }
        Ok(())
    }

    /// Reads one expression (a primitive's string argument); its node.
    pub fn add_expression(&mut self, text: &str, name: &str, ctx: &str) -> Result<NodeId, CalError> {
        let mut p = self.parser(text, name);
        p.next()?;
        let e = self.e1(&mut p, ctx)?;
        if p.tok != Tok::Eof {
            return p.err("unexpected character");
        }
        self.prog.exprs.push(e);
        Ok(e)
    }

    fn parser<'a>(&mut self, text: &'a str, name: &'a str) -> Parser<'a> {
        self.prog.sources.push(name.to_string());
        let src = (self.prog.sources.len() - 1) as u32;
        Parser { text: text.as_bytes(), i: 0, line: 1, col: 1, tok: Tok::Eof, tpos: Pos::default(), src, name, nesting: 0, params: Vec::new() }
    }

    fn statement(&mut self, p: &mut Parser, ctx: &str) -> Result<(), CalError> {
        if p.is(b';') {
            return p.next();
        }
        if let Tok::Chan(ch) = p.tok {
            if self.prog.dialect == Dialect::Rcalc {
                p.next()?;
                p.expect(b'=')?;
                let e = self.e1(p, ctx)?;
                let outs = &mut self.prog.outputs;
                match outs.binary_search_by_key(&ch, |o| o.0) {
                    Ok(i) => outs[i].1 = e,
                    Err(i) => outs.insert(i, (ch, e)),
                }
                return self.end_statement(p);
            }
        }
        let Tok::Name(name) = p.tok.clone() else {
            return p.err("illegal variable name");
        };
        let def_pos = p.tpos;
        p.next()?;
        let mut nparams = None;
        if p.is(b'(') {
            p.params.clear();
            loop {
                p.next()?;
                match &p.tok {
                    Tok::Name(n) if n.as_bytes()[0].is_ascii_alphabetic() && !n.contains('`') => p.params.push(n.clone()),
                    _ => return p.err("illegal parameter name"),
                }
                p.next()?;
                if !p.is(b',') {
                    break;
                }
            }
            p.expect(b')')?;
            nparams = Some(p.params.len() as u32);
        }
        let constant = match p.tok {
            Tok::Punct(b'=') => false,
            Tok::Punct(b':') => true,
            _ => return p.err("'=' or ':' expected"),
        };
        p.next()?;
        let body = self.e1(p, ctx);
        p.params.clear();
        let body = body?;
        let def = match nparams {
            Some(nparams) => Def::Func { body, nparams, constant },
            None => Def::Var { body, constant },
        };
        let q = qualname(&name, 0, ctx).unwrap_or(name);
        let s = self.slot_exact(&q, &q);
        let slot = &self.prog.slots[s as usize];
        let (old, lib) = (slot.def, slot.lib);
        let body_of = |d: Def| match d {
            Def::Var { body, .. } | Def::Func { body, .. } => body,
        };
        let at = format!("{}:{}:{}", p.name, def_pos.line, def_pos.col);
        if let Some(old) = old {
            let same_kind = matches!((old, def), (Def::Var { .. }, Def::Var { .. }) | (Def::Func { .. }, Def::Func { .. }));
            if !same_kind || !self.prog.same_expr(body_of(old), body) {
                let was_constant = matches!(old, Def::Var { constant: true, .. } | Def::Func { constant: true, .. });
                // rcalc warns of changed constants only; rtrace (E_REDEFW) of all.
                if was_constant {
                    self.prog.warnings.push(format!("{at}: {q}: constant redefined"));
                } else if self.prog.dialect == Dialect::Renderer {
                    self.prog.warnings.push(format!("{at}: {q}: redefined"));
                }
            }
        } else if nparams.is_some() && lib.is_some() && self.prog.dialect == Dialect::Renderer {
            self.prog.warnings.push(format!("{at}: {q}: definition hides library function"));
        }
        self.prog.slots[s as usize].def = Some(def);
        self.end_statement(p)
    }

    fn end_statement(&mut self, p: &mut Parser) -> Result<(), CalError> {
        if p.tok != Tok::Eof {
            p.expect(b';')?;
        }
        Ok(())
    }

    fn num(&self, id: NodeId) -> Option<f64> {
        match self.prog.nodes[id as usize] {
            Node::Num(x) => Some(x),
            _ => None,
        }
    }

    /// Folds a node whose operands are numbers (Radiance's `rconst`).
    fn constant(&mut self, id: NodeId, pos: Pos, p: &Parser) -> Result<NodeId, CalError> {
        let bad = |p: &Parser, m: String| {
            Err(CalError::Syntax { file: p.name.to_string(), line: pos.line, col: pos.col, msg: format!("bad constant expression: {m}") })
        };
        match fold(&self.prog, id) {
            Ok(v) => {
                // Reuse the slot: the folded tree stays unreferenced.
                Ok(self.node(Node::Num(v), pos))
            }
            Err(e) => bad(p, e.message),
        }
    }

    fn binary(&mut self, n: Node, a: NodeId, b: NodeId, pos: Pos, p: &Parser) -> Result<NodeId, CalError> {
        let n = match (n, self.num(a), self.num(b)) {
            (_, Some(_), Some(_)) => {
                let id = self.node(n, pos);
                return self.constant(id, pos, p);
            }
            // calexpr.c: E*0, 0*E and 0/E are the zero.
            (Node::Mul(..), None, Some(0.0)) => return Ok(b),
            (Node::Mul(..) | Node::Div(..), Some(0.0), None) => return Ok(a),
            // calexpr.c: E - c is read as E + (-c) (the same number), so that
            // `optimize` joins it to the sum around it.
            (Node::Sub(..), None, Some(c)) => {
                let r = self.node(Node::Num(-c), pos);
                Node::Add(a, r)
            }
            // calexpr.c: a constant divisor becomes a factor, and must have an inverse.
            (Node::Div(..), None, Some(c)) => {
                if !(1.0 / c).is_finite() {
                    return Err(CalError::Syntax { file: p.name.to_string(), line: pos.line, col: pos.col, msg: "divide by zero constant".into() });
                }
                let r = self.node(Node::Num(1.0 / c), pos);
                Node::Mul(a, r)
            }
            _ => n,
        };
        Ok(self.node(n, pos))
    }

    fn nest(&mut self, p: &mut Parser) -> Result<(), CalError> {
        p.nesting += 1;
        if p.nesting > MAX_NESTING {
            return p.err("expression nested too deeply");
        }
        Ok(())
    }

    fn e1(&mut self, p: &mut Parser, ctx: &str) -> Result<NodeId, CalError> {
        self.nest(p)?;
        let mut a = self.e2(p, ctx)?;
        while let Tok::Punct(op @ (b'+' | b'-')) = p.tok {
            let pos = p.tpos;
            p.next()?;
            let b = self.e2(p, ctx)?;
            let n = if op == b'+' { Node::Add(a, b) } else { Node::Sub(a, b) };
            a = self.binary(n, a, b, pos, p)?;
        }
        p.nesting -= 1;
        Ok(a)
    }

    fn e2(&mut self, p: &mut Parser, ctx: &str) -> Result<NodeId, CalError> {
        let mut a = self.e3(p, ctx)?;
        while let Tok::Punct(op @ (b'*' | b'/')) = p.tok {
            let pos = p.tpos;
            p.next()?;
            let b = self.e3(p, ctx)?;
            let n = if op == b'*' { Node::Mul(a, b) } else { Node::Div(a, b) };
            a = self.binary(n, a, b, pos, p)?;
        }
        Ok(a)
    }

    fn e3(&mut self, p: &mut Parser, ctx: &str) -> Result<NodeId, CalError> {
        let a = self.e4(p, ctx)?;
        if p.is(b'^') {
            let pos = p.tpos;
            p.next()?;
            self.nest(p)?;
            let b = self.e3(p, ctx)?;
            p.nesting -= 1;
            return self.binary(Node::Pow(a, b), a, b, pos, p);
        }
        Ok(a)
    }

    fn e4(&mut self, p: &mut Parser, ctx: &str) -> Result<NodeId, CalError> {
        if p.is(b'-') {
            let pos = p.tpos;
            p.next()?;
            let a = self.e5(p, ctx)?;
            if let Some(x) = self.num(a) {
                return Ok(self.node(Node::Num(-x), pos));
            }
            if let Node::Neg(inner) = self.prog.nodes[a as usize] {
                return Ok(inner); // calexpr.c: no -(-E)
            }
            return Ok(self.node(Node::Neg(a), pos));
        }
        if p.is(b'+') {
            p.next()?;
        }
        self.e5(p, ctx)
    }

    fn e5(&mut self, p: &mut Parser, ctx: &str) -> Result<NodeId, CalError> {
        let pos = p.tpos;
        match p.tok.clone() {
            Tok::Punct(b'(') => {
                p.next()?;
                let e = self.e1(p, ctx)?;
                p.expect(b')')?;
                Ok(e)
            }
            // The generators turn channels off (no E_INCHAN).
            Tok::Chan(_) if self.prog.dialect == Dialect::Generator => p.err("unexpected character, expression expected"),
            Tok::Chan(c) => {
                p.next()?;
                Ok(self.node(Node::Chan(c), pos))
            }
            Tok::Num(x) => {
                p.next()?;
                Ok(self.node(Node::Num(x), pos))
            }
            Tok::Name(name) => {
                p.next()?;
                let param = p.params.iter().position(|q| *q == name).map(|i| i as u32);
                if p.is(b'(') {
                    let f = match param {
                        Some(i) => Callee::Param(i),
                        None => Callee::Slot(self.reference(&name, ctx)),
                    };
                    let mut args = Vec::new();
                    loop {
                        p.next()?;
                        args.push(self.e1(p, ctx)?);
                        if !p.is(b',') {
                            break;
                        }
                    }
                    p.expect(b')')?;
                    let start = self.prog.arglist.len() as u32;
                    self.prog.arglist.extend_from_slice(&args);
                    let id = self.node(Node::Call { f, args: start, n: args.len() as u32 }, pos);
                    if self.constant_call(f, &args) {
                        return self.constant(id, pos, p);
                    }
                    return Ok(id);
                }
                if let Some(i) = param {
                    return Ok(self.node(Node::Arg(i), pos));
                }
                let s = self.reference(&name, ctx);
                let id = self.node(Node::Var(s), pos);
                if matches!(self.prog.slots[s as usize].def, Some(Def::Var { constant: true, .. })) {
                    return self.constant(id, pos, p);
                }
                Ok(id)
            }
            Tok::Eof => p.err("unexpected end of input, expression expected"),
            _ => p.err("unexpected character, expression expected"),
        }
    }

    fn constant_fn(&self, s: SlotId) -> bool {
        let slot = &self.prog.slots[s as usize];
        match slot.def {
            Some(Def::Func { constant, .. }) => constant,
            Some(Def::Var { .. }) => false,
            None => slot.lib.is_some_and(|b| b.is_constant()),
        }
    }

    /// calexpr.c's `isconstvar` for a call: a constant function whose
    /// arguments are numbers or constant functions passed by name.
    fn constant_call(&self, f: Callee, args: &[NodeId]) -> bool {
        let Callee::Slot(s) = f else { return false };
        self.constant_fn(s)
            && args.iter().all(|&a| match self.prog.nodes[a as usize] {
                Node::Num(_) => true,
                Node::Var(v) => self.constant_fn(v),
                _ => false,
            })
    }
}

/// caldefn.c's `qualname`: `name` qualified for search level `lvl` of
/// context `ctx` ("" or "`a`b"); None past the global level. A trailing
/// mark makes a name global, a leading one local (no outer search).
pub(crate) fn qualname(name: &str, lvl: usize, ctx: &str) -> Option<String> {
    let mut nam = name;
    if let Some(rest) = nam.strip_prefix('`') {
        if lvl > 0 {
            return None;
        }
        nam = rest;
    }
    if let Some(g) = nam.strip_suffix('`') {
        return if lvl > 0 { None } else { Some(g.to_string()) };
    }
    let mut c = ctx;
    for _ in 0..lvl {
        if c.is_empty() {
            return None;
        }
        c = match c[1..].find('`') {
            Some(i) => &c[i + 1..],
            None => "",
        };
    }
    Some(format!("{nam}{c}"))
}

/// Radiance's `setcontext`: the context path for a context name (a `.cal`
/// file's name without its suffix): a leading mark, non-name characters as
/// `_`.
pub fn context_path(name: &str) -> String {
    let name = name.trim_start_matches('`');
    if name.is_empty() {
        return String::new();
    }
    let mut c = String::from("`");
    c.extend(name.bytes().map(|b| if is_id(b) { b as char } else { '_' }));
    while c.len() > 1 && c.ends_with('`') {
        c.pop();
    }
    c
}

/// Tallest node given postfix code (its value stack stays within `OP_STACK`).
const MAX_CODE_HEIGHT: u32 = 16;

/// The library functions postfix code calls, with their fixed arity.
fn postfix_builtin(b: Builtin, n: u32) -> bool {
    use Builtin::*;
    match b {
        If | Select | Min | Max | Arg | Native(_) => false,
        _ => n == b.nargs(),
    }
}

/// A node postfix code computes itself (not by the tree walker): an
/// operator, a library call of fixed arity, or a call of a function whose
/// body is all such (see [`inline_body`]).
fn simple(p: &Program, id: NodeId) -> bool {
    simple_lib(p, id) || inline_body(p, id).is_some()
}

fn simple_lib(p: &Program, id: NodeId) -> bool {
    match p.nodes[id as usize] {
        Node::Neg(_) | Node::Add(..) | Node::Sub(..) | Node::Mul(..) => true,
        Node::Call { f: Callee::Slot(s), n, .. } => {
            let slot = &p.slots[s as usize];
            slot.def.is_none() && slot.lib.is_some_and(|b| postfix_builtin(b, n))
        }
        _ => false,
    }
}

/// Postfix code runs a call of a defined function in place when its body
/// (at most 48 nodes, at most 8 parameters) is operators, library calls
/// and leaves: straight-line code, so an argument is computed where its
/// parameter is first used, as the tree walker's lazy arguments are, and
/// kept in a temporary for the later uses. The body and parameter count.
fn inline_body(p: &Program, id: NodeId) -> Option<(NodeId, u32)> {
    let Node::Call { f: Callee::Slot(s), n, .. } = p.nodes[id as usize] else { return None };
    let Some(Def::Func { body, nparams, .. }) = p.slots[s as usize].def else { return None };
    if n < nparams || nparams > 8 {
        return None;
    }
    let mut todo = vec![body];
    let mut size = 0;
    while let Some(x) = todo.pop() {
        size += 1;
        match p.nodes[x as usize] {
            Node::Num(_) | Node::Chan(_) | Node::Var(_) => {}
            Node::Arg(i) if i < nparams => {}
            _ if size <= 48 && simple_lib(p, x) => todo.extend(children(p, x)),
            _ => return None,
        }
    }
    Some((body, nparams))
}

/// A parameter of a call being emitted in place: its argument, its uses
/// in the body and the temporary holding it once computed.
struct Param {
    arg: NodeId,
    uses: u32,
    tmp: Option<usize>,
}

/// Appends the postfix code of a node (height at most `MAX_CODE_HEIGHT`,
/// so the recursion is shallow), tracking the stack depth (`top` the
/// deepest) and the temporaries, which live at the stack's far end.
struct Emit<'a> {
    p: &'a Program,
    code: &'a mut Vec<Op>,
    depth: usize,
    top: usize,
    tmps: usize,
    /// The parameters of the call whose body is being emitted.
    params: Option<Vec<Param>>,
}

impl Emit<'_> {
    fn push(&mut self, op: Op) {
        self.code.push(op);
        self.depth += 1;
        self.top = self.top.max(self.depth);
    }

    fn emit(&mut self, id: NodeId) {
        let p = self.p;
        match p.nodes[id as usize] {
            Node::Num(x) => self.push(Op::Num(x)),
            Node::Chan(c) => self.push(Op::Chan(c, id)),
            Node::Var(s) => self.push(Op::Var(s, id)),
            Node::Arg(i) => self.param(i, id),
            Node::Neg(a) => {
                self.emit(a);
                self.code.push(Op::Neg);
            }
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => {
                let k = |x: NodeId| match p.nodes[x as usize] {
                    Node::Num(c) => Some(c),
                    _ => None,
                };
                let op = match (p.nodes[id as usize], k(a), k(b)) {
                    (Node::Add(..), _, Some(c)) => Some((a, Op::AddK(c))),
                    (Node::Sub(..), _, Some(c)) => Some((a, Op::SubK(c))),
                    (Node::Mul(..), _, Some(c)) => Some((a, Op::MulK(c))),
                    (Node::Add(..), Some(c), None) => Some((b, Op::KAdd(c))),
                    (Node::Sub(..), Some(c), None) => Some((b, Op::KSub(c))),
                    (Node::Mul(..), Some(c), None) => Some((b, Op::KMul(c))),
                    _ => None,
                };
                if let Some((x, op)) = op {
                    self.emit(x);
                    if let (Op::MulK(k), Some(Op::Chan(c, cid))) = (op, self.code.last().copied()) {
                        if let Ok(c) = u16::try_from(c) {
                            self.code.pop();
                            self.code.push(Op::ChanMulK(c, cid, k));
                            return;
                        }
                    }
                    // `c + k*x` and `x*k + c` as one step (the same two operations).
                    let fused = match (self.code.last(), op) {
                        (Some(&Op::KMul(k)), Op::KAdd(c)) => Some(Op::KMulKAdd(k, c)),
                        (Some(&Op::MulK(k)), Op::AddK(c)) => Some(Op::MulKAddK(k, c)),
                        _ => None,
                    };
                    if let Some(f) = fused {
                        self.code.pop();
                        self.code.push(f);
                    } else {
                        self.code.push(op);
                    }
                    return;
                }
                self.emit(a);
                self.emit(b);
                self.code.push(match p.nodes[id as usize] {
                    Node::Add(..) => Op::Add,
                    Node::Sub(..) => Op::Sub,
                    _ => Op::Mul,
                });
                self.depth -= 1;
            }
            Node::Call { f: Callee::Slot(s), args, n } if simple_lib(p, id) => {
                let Some(b) = p.slots[s as usize].lib else { unreachable!("simple_lib() checked the library function") };
                let start = self.code.len();
                self.push(Op::LibEnter);
                for &a in &p.arglist[args as usize..(args + n) as usize] {
                    self.emit(a);
                }
                // errno is saved and restored only if an argument can set it.
                let guarded = self.code[start + 1..].iter().any(|op| {
                    matches!(op, Op::Var(..) | Op::Arg(..) | Op::Node(_) | Op::LibEnter | Op::Lib(_, _, true))
                });
                if !guarded {
                    self.code.remove(start);
                }
                self.code.push(Op::Lib(b, n as u8, guarded));
                self.depth -= n as usize;
            }
            Node::Call { args, .. } if self.params.is_none() && inline_body(p, id).is_some() => {
                let Some((body, nparams)) = inline_body(p, id) else { return };
                let mut params: Vec<Param> =
                    (0..nparams).map(|i| Param { arg: p.arglist[(args + i) as usize], uses: 0, tmp: None }).collect();
                let mut todo = vec![body];
                while let Some(x) = todo.pop() {
                    match p.nodes[x as usize] {
                        Node::Arg(i) => params[i as usize].uses += 1,
                        _ => todo.extend(children(p, x)),
                    }
                }
                self.params = Some(params);
                self.emit(body);
                self.params = None;
            }
            _ => self.push(Op::Node(id)),
        }
    }

    /// A parameter's value: outside an in-place body the activation's
    /// argument; inside one, the call's argument computed at its first use.
    fn param(&mut self, i: u32, id: NodeId) {
        let Some(params) = &mut self.params else { return self.push(Op::Arg(i, id)) };
        let q = &mut params[i as usize];
        let (arg, uses, tmp) = (q.arg, q.uses, q.tmp);
        let leaf = matches!(self.p.nodes[arg as usize], Node::Num(_) | Node::Chan(_) | Node::Var(_) | Node::Arg(_));
        if let Some(t) = tmp {
            return self.push(Op::Load(t));
        }
        // The argument belongs to the caller: emitted outside the body.
        let saved = self.params.take();
        self.emit(arg);
        self.params = saved;
        if uses > 1 && !leaf {
            let t = self.tmps;
            self.tmps += 1;
            self.code.push(Op::Tee(t));
            if let Some(params) = &mut self.params {
                params[i as usize].tmp = Some(t);
            }
        }
    }
}

/// The operands of node `id`.
fn children(p: &Program, id: NodeId) -> impl Iterator<Item = NodeId> + '_ {
    let (two, args): ([Option<NodeId>; 2], &[NodeId]) = match p.nodes[id as usize] {
        Node::Neg(a) => ([Some(a), None], &[]),
        Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => ([Some(a), Some(b)], &[]),
        Node::Call { args, n, .. } => ([None, None], &p.arglist[args as usize..(args + n) as usize]),
        _ => ([None, None], &[]),
    };
    two.into_iter().flatten().chain(args.iter().copied())
}

/// Every node's height (1 + its tallest operand), without recursion (a
/// chain of sums may be as long as the source).
fn heights(p: &Program) -> Vec<u32> {
    let n = p.nodes.len();
    let mut h = vec![0u32; n];
    let mut todo: Vec<(NodeId, bool)> = Vec::new();
    for root in 0..n as NodeId {
        if h[root as usize] != 0 {
            continue;
        }
        todo.push((root, false));
        while let Some((id, expanded)) = todo.pop() {
            if h[id as usize] != 0 {
                continue;
            }
            if expanded {
                h[id as usize] = 1 + children(p, id).map(|c| h[c as usize]).max().unwrap_or(0);
            } else {
                todo.push((id, true));
                todo.extend(children(p, id).filter(|&c| h[c as usize] == 0).map(|c| (c, false)));
            }
        }
    }
    h
}
