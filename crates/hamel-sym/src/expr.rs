//! The expression arena: hash-consed nodes addressed by [`ExprId`].
//!
//! Every node is interned in a [`Context`], so identical subtrees are one node and structural
//! equality of canonical forms is `ExprId` equality. The constructors (`add`, `mul`, `pow`,
//! `func`) build the *automatic canonical form*:
//!
//! - sums and products are flattened, their operands sorted by id, like terms collected
//!   (`x + 2x -> 3x`, `x * x^2 -> x^3`), exact rationals folded;
//! - a product keeps at most one numeric factor, a sum at most one numeric term;
//! - `x^0 -> 1`, `x^1 -> x`, `(x^a)^n -> x^(a n)` for integer `n`, `(x y)^n -> x^n y^n`;
//! - odd functions pull a negative coefficient out (`sin(-x) -> -sin(x)`; `asin`, `atan`,
//!   `sinh`, `tanh`, `sign` and `atan2` in its first argument likewise), even ones drop it
//!   (`cos`, `cosh`, `abs`);
//! - functions of float constants are evaluated, a few exact values are known (`sin(0) = 0`,
//!   `cosh(0) = 1`, `acos(1) = 0`, `atan2(y, 2) = atan(y/2)`); none whose value involves π,
//!   since `pi` is an ordinary symbol;
//! - domain: `ln` of a negative number and `asin`/`acos` outside `[-1, 1]` stay unevaluated
//!   and evaluate to `NaN` in `f64` (see [`Func`]).
//!
//! ## Powers of negative numbers
//!
//! One convention holds in the constructors and in every numeric path (`Context::eval`, the
//! tape, generated Rust, `f64` evaluation elsewhere): a negative base with a non-integer
//! exponent has no real value, as for `f64::powf`. So `(-8)^(1/3)` and `(-8)^(2/3)` are
//! *not* folded to the real root (`-2`, `4`); they stay unevaluated and evaluate to `NaN`,
//! like `x^(1/3)` at `x = -8` and `sqrt(-1)`. Integer powers of negative numbers fold
//! (`(-2)^3 = -8`), roots of non-negative ones fold when exact (`(27/8)^(2/3) = 9/4`), and
//! the real cube root of a negative number is written `-(8^(1/3))` (`-8^(1/3)` parses so).
//!
//! Expansion, trigonometric identities and collection are separate passes (`simplify`).
//!
//! Symbols know their time derivatives: a *coordinate* `x` (a function of time) has derivative
//! symbols `x'`, `x''`, … created on demand, so `d/dt` is a pass, not a trick. The symbol `t`
//! is time itself. Every other symbol is a constant parameter.

use crate::number::Number;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Index of an interned node in a [`Context`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(pub(crate) u32);

impl ExprId {
    /// Position in the arena (stable for the life of the context).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Index of a symbol in a [`Context`]'s symbol table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SymbolId(pub(crate) u32);

/// Built-in functions of one argument.
///
/// Real-valued, evaluated like `f64` does: `ln` of a negative number and `asin`/`acos`
/// outside `[-1, 1]` are `NaN` (not errors), like roots of negative numbers. The inverse
/// trigonometric functions give principal values: `asin`, `atan` in `[-π/2, π/2]`, `acos` in
/// `[0, π]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Abs,
    Sign,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
}

impl Func {
    /// All built-in functions, in a fixed order.
    pub const ALL: [Func; 13] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Ln,
        Func::Abs,
        Func::Sign,
        Func::Asin,
        Func::Acos,
        Func::Atan,
        Func::Sinh,
        Func::Cosh,
        Func::Tanh,
    ];

    /// The name used by the parser and the text printer.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Asin => "asin",
            Func::Acos => "acos",
            Func::Atan => "atan",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Tanh => "tanh",
        }
    }

    /// The function of that name (`log` is accepted for `ln`, `sgn` for `sign`).
    pub fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "exp" => Func::Exp,
            "ln" | "log" => Func::Ln,
            "abs" => Func::Abs,
            "sign" | "sgn" => Func::Sign,
            "asin" => Func::Asin,
            "acos" => Func::Acos,
            "atan" => Func::Atan,
            "sinh" => Func::Sinh,
            "cosh" => Func::Cosh,
            "tanh" => Func::Tanh,
            _ => return None,
        })
    }

    /// Whether `f(-x) = -f(x)`.
    pub fn is_odd(self) -> bool {
        matches!(
            self,
            Func::Sin | Func::Tan | Func::Sign | Func::Asin | Func::Atan | Func::Sinh | Func::Tanh
        )
    }

    /// Whether `f(-x) = f(x)`.
    pub fn is_even(self) -> bool {
        matches!(self, Func::Cos | Func::Abs | Func::Cosh)
    }

    /// Evaluate on an `f64`.
    pub fn eval(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Abs => x.abs(),
            Func::Sign => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Func::Asin => x.asin(),
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Tanh => x.tanh(),
        }
    }
}

/// Built-in functions of two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func2 {
    /// `atan2(y, x)`: the angle (rad, in `(-π, π]`) of the point `(x, y)`, as `f64::atan2`.
    Atan2,
}

impl Func2 {
    /// All built-in functions of two arguments.
    pub const ALL: [Func2; 1] = [Func2::Atan2];

    /// The name used by the parser and the text printer.
    pub fn name(self) -> &'static str {
        match self {
            Func2::Atan2 => "atan2",
        }
    }

    /// The function of that name.
    pub fn from_name(name: &str) -> Option<Func2> {
        match name {
            "atan2" => Some(Func2::Atan2),
            _ => None,
        }
    }

    /// Evaluate on `f64`s (`a`, `b` in the order written: `atan2(a, b)`).
    pub fn eval(self, a: f64, b: f64) -> f64 {
        match self {
            Func2::Atan2 => a.atan2(b),
        }
    }
}

/// One interned node.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// An exact rational or a float constant.
    Num(Number),
    /// A symbol: a parameter, a coordinate, a derivative of a coordinate, or time `t`.
    Sym(SymbolId),
    /// A canonical sum (at least two operands, sorted by id).
    Add(Box<[ExprId]>),
    /// A canonical product (at least two operands, sorted by id).
    Mul(Box<[ExprId]>),
    /// `base ^ exponent`.
    Pow(ExprId, ExprId),
    /// A built-in function applied to one argument.
    Func(Func, ExprId),
    /// A built-in function of two arguments (`atan2(y, x)`: `Func2(Atan2, y, x)`).
    Func2(Func2, ExprId, ExprId),
    /// The result of an undefined operation such as `1/0`; absorbs every operation.
    Undefined,
}

/// What a symbol stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymbolKind {
    /// A constant (a parameter): `d/dt` of it is zero.
    Parameter,
    /// Time `t`.
    Time,
    /// A function of time; `order` is the derivative order (0 for the coordinate itself),
    /// `base` the coordinate it is a derivative of.
    Coordinate { base: SymbolId, order: u32 },
}

/// A symbol table entry.
#[derive(Clone, Debug)]
pub struct SymbolInfo {
    pub name: String,
    pub kind: SymbolKind,
    /// The next time derivative, once created.
    next: Option<SymbolId>,
    expr: ExprId,
}

/// A small, fast, deterministic hasher (FxHash) for the interning tables.
#[derive(Default, Clone, Copy)]
pub struct FxHasher(u64);

impl Hasher for FxHasher {
    fn finish(&self) -> u64 {
        // Final avalanche (murmur3 fmix64): the multiply-rotate state has poorly mixed low
        // bits (the bucket index) when inputs differ only in high bytes, such as names
        // `c1`, `c2`, … — without this, interning 10^6 symbols degrades to long probe runs.
        let mut x = self.0;
        x ^= x >> 33;
        x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
        x ^= x >> 33;
        x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        x ^ (x >> 33)
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(b));
        }
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64)
    }
    fn write_u8(&mut self, i: u8) {
        self.write_u64(i as u64)
    }
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64)
    }
}

/// Hash map with the [`FxHasher`].
pub type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// The arena of interned nodes and the symbol table.
#[derive(Clone)]
pub struct Context {
    nodes: Vec<Node>,
    index: FxMap<Node, ExprId>,
    symbols: Vec<SymbolInfo>,
    symbol_index: FxMap<String, SymbolId>,
    time: SymbolId,
}

impl Default for Context {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for Context {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Context {{ {} nodes, {} symbols }}",
            self.nodes.len(),
            self.symbols.len()
        )
    }
}

impl Context {
    /// The id of `0`, `1`, `-1`, `2` and `1/2`, interned first in every context.
    pub const ZERO: ExprId = ExprId(0);
    pub const ONE: ExprId = ExprId(1);
    pub const MINUS_ONE: ExprId = ExprId(2);
    pub const TWO: ExprId = ExprId(3);
    pub const HALF: ExprId = ExprId(4);
    /// The id of `Undefined`.
    pub const UNDEFINED: ExprId = ExprId(5);

    pub fn new() -> Context {
        let mut c = Context {
            nodes: Vec::new(),
            index: FxMap::default(),
            symbols: Vec::new(),
            symbol_index: FxMap::default(),
            time: SymbolId(0),
        };
        for n in [
            Number::ZERO,
            Number::ONE,
            Number::MINUS_ONE,
            Number::int(2),
            Number::Rational(1, 2),
        ] {
            c.intern(Node::Num(n));
        }
        c.intern(Node::Undefined);
        let t = c.new_symbol("t", SymbolKind::Time);
        c.time = t;
        c
    }

    fn intern(&mut self, node: Node) -> ExprId {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = ExprId(u32::try_from(self.nodes.len()).expect("expression arena overflow"));
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// Number of interned nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a context holds the basic constants from the start.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The node behind an id.
    pub fn node(&self, e: ExprId) -> &Node {
        &self.nodes[e.index()]
    }

    // ----- symbols -------------------------------------------------------------------------

    fn new_symbol(&mut self, name: &str, kind: SymbolKind) -> SymbolId {
        let id = SymbolId(self.symbols.len() as u32);
        let expr = self.intern(Node::Sym(id));
        self.symbols.push(SymbolInfo {
            name: name.to_string(),
            kind,
            next: None,
            expr,
        });
        self.symbol_index.insert(name.to_string(), id);
        id
    }

    /// The symbol of that name, created as a parameter if new. `t` is time. A name ending in
    /// primes (`x'`, `x''`) is the derivative of coordinate `x` (declared a coordinate if new).
    pub fn symbol(&mut self, name: &str) -> ExprId {
        if let Some(&s) = self.symbol_index.get(name) {
            return self.symbols[s.index()].expr;
        }
        let primes = name.len() - name.trim_end_matches('\'').len();
        if primes > 0 {
            let base = &name[..name.len() - primes];
            let c = self.coordinate(base);
            let s = self.symbol_id(c).expect("coordinate is a symbol");
            return self.derivative_of_symbol(s, primes as u32);
        }
        let s = self.new_symbol(name, SymbolKind::Parameter);
        self.symbols[s.index()].expr
    }

    /// Declare `name` a coordinate (a function of time) and return it. An existing parameter of
    /// that name becomes a coordinate; declaring twice is harmless.
    pub fn coordinate(&mut self, name: &str) -> ExprId {
        if let Some(&s) = self.symbol_index.get(name) {
            let info = &mut self.symbols[s.index()];
            if info.kind == SymbolKind::Parameter {
                info.kind = SymbolKind::Coordinate { base: s, order: 0 };
            }
            return info.expr;
        }
        let id = SymbolId(self.symbols.len() as u32);
        let s = self.new_symbol(name, SymbolKind::Coordinate { base: id, order: 0 });
        self.symbols[s.index()].expr
    }

    /// Time `t`.
    pub fn time(&self) -> ExprId {
        self.symbols[self.time.index()].expr
    }

    /// The symbol id behind `e`, when `e` is a symbol.
    pub fn symbol_id(&self, e: ExprId) -> Option<SymbolId> {
        match self.node(e) {
            Node::Sym(s) => Some(*s),
            _ => None,
        }
    }

    /// Symbol table entry.
    pub fn symbol_info(&self, s: SymbolId) -> &SymbolInfo {
        &self.symbols[s.index()]
    }

    /// Name of a symbol.
    pub fn symbol_name(&self, s: SymbolId) -> &str {
        &self.symbols[s.index()].name
    }

    /// Look a symbol up by name without creating it.
    pub fn lookup(&self, name: &str) -> Option<ExprId> {
        self.symbol_index
            .get(name)
            .map(|s| self.symbols[s.index()].expr)
    }

    /// All symbols, in creation order.
    pub fn symbols(&self) -> impl Iterator<Item = (SymbolId, &SymbolInfo)> {
        self.symbols
            .iter()
            .enumerate()
            .map(|(i, s)| (SymbolId(i as u32), s))
    }

    /// Whether the symbol depends on time (time itself or a coordinate or its derivatives).
    pub fn is_time_dependent(&self, s: SymbolId) -> bool {
        !matches!(self.symbols[s.index()].kind, SymbolKind::Parameter)
    }

    /// The `order`-th time derivative of coordinate symbol `s` as an expression
    /// (`order` counted from `s` itself). For a parameter, zero; for `t`, one (order 1) or zero.
    pub fn derivative_of_symbol(&mut self, s: SymbolId, order: u32) -> ExprId {
        let mut cur = s;
        for k in 0..order {
            match self.symbols[cur.index()].kind {
                SymbolKind::Parameter => return Self::ZERO,
                SymbolKind::Time => {
                    return if k + 1 == order {
                        Self::ONE
                    } else {
                        Self::ZERO
                    }
                }
                SymbolKind::Coordinate { base, order: o } => {
                    if let Some(n) = self.symbols[cur.index()].next {
                        cur = n;
                    } else {
                        let base_name = self.symbols[base.index()].name.clone();
                        let name = format!("{}{}", base_name, "'".repeat(o as usize + 1));
                        let n =
                            self.new_symbol(&name, SymbolKind::Coordinate { base, order: o + 1 });
                        self.symbols[cur.index()].next = Some(n);
                        cur = n;
                    }
                }
            }
        }
        self.symbols[cur.index()].expr
    }

    // ----- numbers -------------------------------------------------------------------------

    /// A number node.
    pub fn number(&mut self, n: Number) -> ExprId {
        let n = match n {
            Number::Float(x) => Number::float(x),
            r => r,
        };
        self.intern(Node::Num(n))
    }

    /// An integer.
    pub fn int(&mut self, n: i64) -> ExprId {
        self.number(Number::int(n as i128))
    }

    /// The exact rational `n/d` (`Undefined` for `d == 0`).
    pub fn rational(&mut self, n: i64, d: i64) -> ExprId {
        match Number::rational(n as i128, d as i128) {
            Some(r) => self.number(r),
            None => Self::UNDEFINED,
        }
    }

    /// A float constant.
    pub fn float(&mut self, x: f64) -> ExprId {
        self.number(Number::float(x))
    }

    /// The number behind `e`, when `e` is a number.
    pub fn as_number(&self, e: ExprId) -> Option<Number> {
        match self.node(e) {
            Node::Num(n) => Some(*n),
            _ => None,
        }
    }

    /// Whether `e` is the exact or float zero.
    pub fn is_zero(&self, e: ExprId) -> bool {
        self.as_number(e).is_some_and(|n| n.is_zero())
    }

    /// Whether `e` or any subexpression is `Undefined`.
    pub fn contains_undefined(&self, e: ExprId) -> bool {
        self.any_node(e, |n| matches!(n, Node::Undefined))
    }

    /// Whether any node reachable from `e` satisfies `pred` (iterative, visits shared nodes once).
    pub fn any_node(&self, e: ExprId, mut pred: impl FnMut(&Node) -> bool) -> bool {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            let n = self.node(x);
            if pred(n) {
                return true;
            }
            self.push_children(x, &mut stack);
        }
        false
    }

    /// Push the children of `e` onto `out`.
    pub fn push_children(&self, e: ExprId, out: &mut Vec<ExprId>) {
        match self.node(e) {
            Node::Add(a) | Node::Mul(a) => out.extend_from_slice(a),
            Node::Pow(b, x) => {
                out.push(*b);
                out.push(*x);
            }
            Node::Func(_, a) => out.push(*a),
            Node::Func2(_, a, b) => {
                out.push(*a);
                out.push(*b);
            }
            Node::Num(_) | Node::Sym(_) | Node::Undefined => {}
        }
    }

    /// The operands of a sum (`[e]` when `e` is not a sum).
    pub fn terms(&self, e: ExprId) -> Vec<ExprId> {
        match self.node(e) {
            Node::Add(a) => a.to_vec(),
            _ => vec![e],
        }
    }

    /// The operands of a product (`[e]` when `e` is not a product).
    pub fn factors(&self, e: ExprId) -> Vec<ExprId> {
        match self.node(e) {
            Node::Mul(a) => a.to_vec(),
            _ => vec![e],
        }
    }

    /// Split a term into its numeric coefficient and the rest: `3*x*y -> (3, x*y)`, `5 -> (5, 1)`.
    pub fn split_coeff(&mut self, e: ExprId) -> (Number, ExprId) {
        match self.node(e) {
            Node::Num(n) => (*n, Self::ONE),
            Node::Mul(fs) => {
                let fs = fs.clone();
                match fs.iter().position(|&f| self.as_number(f).is_some()) {
                    Some(pos) => {
                        let n = self.as_number(fs[pos]).expect("checked");
                        let mut rest = fs.to_vec();
                        rest.remove(pos);
                        (n, self.mul_raw(rest))
                    }
                    None => (Number::ONE, e),
                }
            }
            _ => (Number::ONE, e),
        }
    }

    /// Split a factor into base and exponent: `x^3 -> (x, 3)`, `y -> (y, 1)`.
    pub fn split_pow(&self, e: ExprId) -> (ExprId, ExprId) {
        match self.node(e) {
            Node::Pow(b, x) => (*b, *x),
            _ => (e, Self::ONE),
        }
    }

    /// A product of already-canonical, distinct-base, non-numeric factors (sorted here).
    fn mul_raw(&mut self, mut fs: Vec<ExprId>) -> ExprId {
        match fs.len() {
            0 => Self::ONE,
            1 => fs[0],
            _ => {
                fs.sort_unstable();
                self.intern(Node::Mul(fs.into_boxed_slice()))
            }
        }
    }

    /// A sum of already-canonical terms with distinct non-numeric parts (sorted here).
    fn add_raw(&mut self, mut ts: Vec<ExprId>) -> ExprId {
        match ts.len() {
            0 => Self::ZERO,
            1 => ts[0],
            _ => {
                ts.sort_unstable();
                self.intern(Node::Add(ts.into_boxed_slice()))
            }
        }
    }

    /// `coeff * rest` for a canonical non-numeric `rest` (no re-collection needed).
    pub fn scale(&mut self, coeff: Number, rest: ExprId) -> ExprId {
        if coeff.is_zero() {
            // exact 0 times anything is 0; a float 0 gives the float 0 (one form, not `0.0*x`)
            return if coeff.is_exact() {
                Self::ZERO
            } else {
                self.float(0.0)
            };
        }
        if let Node::Undefined = self.node(rest) {
            return Self::UNDEFINED;
        }
        if let Some(n) = self.as_number(rest) {
            return self.number(coeff.mul(n));
        }
        if coeff.is_one() && coeff.is_exact() {
            return rest;
        }
        if let Node::Add(ts) = self.node(rest) {
            // numeric factors distribute over sums, so `2(x + y)` has one form: `2x + 2y`
            let ts = ts.clone();
            let scaled: Vec<ExprId> = ts.iter().map(|&t| self.scale(coeff, t)).collect();
            return self.add_raw(scaled);
        }
        let (c0, r0) = self.split_coeff(rest);
        let c = coeff.mul(c0);
        if c.is_one() && c.is_exact() {
            return r0;
        }
        let cn = self.number(c);
        let mut fs = self.factors(r0);
        fs.push(cn);
        self.mul_raw(fs)
    }

    // ----- canonical constructors ----------------------------------------------------------

    /// Canonical sum of any number of terms.
    pub fn add_many(&mut self, terms: impl IntoIterator<Item = ExprId>) -> ExprId {
        /// Below this many distinct terms a linear scan beats hashing (and allocates nothing).
        const LINEAR: usize = 16;
        let mut constant = Number::ZERO;
        // (non-numeric part, summed coefficient, the original term while it is alone)
        let mut groups: Vec<(ExprId, Number, Option<ExprId>)> = Vec::new();
        let mut index: FxMap<ExprId, usize> = FxMap::default();
        let mut stack: Vec<ExprId> = terms.into_iter().collect();
        stack.reverse();
        while let Some(t) = stack.pop() {
            match self.node(t) {
                Node::Undefined => return Self::UNDEFINED,
                Node::Num(n) => constant = constant.add(*n),
                Node::Add(ts) => {
                    for &x in ts.iter().rev() {
                        stack.push(x);
                    }
                }
                _ => {
                    let (c, r) = self.split_coeff(t);
                    let found = if groups.len() < LINEAR {
                        groups.iter().position(|g| g.0 == r)
                    } else {
                        for (i, g) in groups.iter().enumerate().skip(index.len()) {
                            index.insert(g.0, i);
                        }
                        index.get(&r).copied()
                    };
                    match found {
                        Some(i) => {
                            let g = &mut groups[i];
                            g.1 = g.1.add(c);
                            g.2 = None;
                        }
                        None => groups.push((r, c, Some(t))),
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(groups.len() + 1);
        for (r, c, alone) in groups {
            if let Some(t) = alone {
                // a canonical term that met no like term is its own scaled form
                if !c.is_zero() {
                    out.push(t);
                }
                continue;
            }
            if c.is_zero() {
                continue;
            }
            let term = self.scale(c, r);
            out.push(term);
        }
        if out.is_empty() {
            return self.number(constant);
        }
        if !constant.is_zero() {
            let k = self.number(constant);
            out.push(k);
        }
        self.add_raw(out)
    }

    /// `a + b`.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a == Self::ZERO {
            return b;
        }
        if b == Self::ZERO {
            return a;
        }
        self.add_many([a, b])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// `-a`.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.scale(Number::MINUS_ONE, a)
    }

    /// Canonical product of any number of factors.
    pub fn mul_many(&mut self, factors: impl IntoIterator<Item = ExprId>) -> ExprId {
        /// Below this many distinct bases a linear scan beats hashing (and allocates nothing).
        const LINEAR: usize = 16;
        let mut coeff = Number::ONE;
        // (base, first exponent, further exponents) in first-encounter order
        let mut groups: Vec<(ExprId, ExprId, Vec<ExprId>)> = Vec::new();
        let mut index: FxMap<ExprId, usize> = FxMap::default();
        let mut stack: Vec<ExprId> = factors.into_iter().collect();
        while let Some(f) = stack.pop() {
            match self.node(f) {
                Node::Undefined => return Self::UNDEFINED,
                Node::Num(n) => coeff = coeff.mul(*n),
                Node::Mul(fs) => stack.extend_from_slice(fs),
                _ => {
                    let (b, x) = self.split_pow(f);
                    let found = if groups.len() < LINEAR {
                        groups.iter().position(|g| g.0 == b)
                    } else {
                        for (i, g) in groups.iter().enumerate().skip(index.len()) {
                            index.insert(g.0, i);
                        }
                        index.get(&b).copied()
                    };
                    match found {
                        Some(i) => groups[i].2.push(x),
                        None => groups.push((b, x, Vec::new())),
                    }
                }
            }
        }
        if coeff.is_zero() && coeff.is_exact() {
            return Self::ZERO;
        }
        let mut out: Vec<ExprId> = Vec::with_capacity(groups.len());
        let mut again: Vec<ExprId> = Vec::new();
        for (b, x0, more) in groups {
            let x = if more.is_empty() {
                x0
            } else {
                self.add_many(std::iter::once(x0).chain(more))
            };
            let p = self.pow(b, x);
            match self.node(p) {
                Node::Undefined => return Self::UNDEFINED,
                Node::Num(n) => coeff = coeff.mul(*n),
                Node::Mul(_) => again.push(p),
                _ => out.push(p),
            }
        }
        if !again.is_empty() {
            // a power that split into a product (numeric root times symbol, say): re-collect
            out.extend(again);
            let c = self.number(coeff);
            out.push(c);
            return self.mul_many(out);
        }
        let r = self.mul_raw(out);
        self.scale(coeff, r)
    }

    /// `a * b`.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a == Self::ONE {
            return b;
        }
        if b == Self::ONE {
            return a;
        }
        self.mul_many([a, b])
    }

    /// `a / b` (`Undefined` when `b` is zero).
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let r = self.pow(b, Self::MINUS_ONE);
        self.mul(a, r)
    }

    /// `a ^ n` for an integer `n`.
    pub fn powi(&mut self, a: ExprId, n: i64) -> ExprId {
        let e = self.int(n);
        self.pow(a, e)
    }

    /// `sqrt(a) = a^(1/2)`.
    pub fn sqrt(&mut self, a: ExprId) -> ExprId {
        self.pow(a, Self::HALF)
    }

    /// Canonical power `base ^ exponent`.
    pub fn pow(&mut self, base: ExprId, exponent: ExprId) -> ExprId {
        if matches!(self.node(base), Node::Undefined)
            || matches!(self.node(exponent), Node::Undefined)
        {
            return Self::UNDEFINED;
        }
        let en = self.as_number(exponent);
        let bn = self.as_number(base);
        if let Some(e) = en {
            if e.is_zero() {
                return if e.is_exact() {
                    Self::ONE
                } else {
                    self.float(1.0)
                };
            }
            if e.is_one() && e.is_exact() {
                return base;
            }
        }
        if let Some(b) = bn {
            if b.is_one() && b.is_exact() {
                return Self::ONE;
            }
            if b.is_zero() {
                return match en {
                    Some(e) if e.is_negative() => Self::UNDEFINED,
                    Some(_) => base,
                    None => self.intern(Node::Pow(base, exponent)),
                };
            }
        }
        if let (Some(b), Some(e)) = (bn, en) {
            {
                if let Some(k) = e.as_integer() {
                    if k.abs() <= 512 {
                        if let Some(r) = b.powi(k) {
                            return self.number(r);
                        }
                    }
                }
                if !b.is_exact() || !e.is_exact() {
                    let v = b.to_f64().powf(e.to_f64());
                    if v.is_nan() {
                        return self.intern(Node::Pow(base, exponent));
                    }
                    return self.float(v);
                }
                // exact rational power p/q of a non-negative rational: exact root when it
                // exists. A negative base stays unevaluated: its real odd root is not the value
                // `f64::powf` (and so every numeric path) gives, NaN (see the module docs).
                if let Number::Rational(p, q) = e {
                    if q > 1 && q <= 64 && p.abs() <= 512 && !b.is_negative() {
                        if let Some(root) = b.exact_root(q as u32) {
                            if let Some(r) = root.powi(p) {
                                return self.number(r);
                            }
                        }
                    }
                }
                return self.intern(Node::Pow(base, exponent));
            }
        }
        match self.node(base).clone() {
            Node::Pow(b0, e0) => {
                // (b^e0)^e = b^(e0 e) when e is an integer
                if en.and_then(|e| e.as_integer()).is_some() {
                    let ne = self.mul(e0, exponent);
                    return self.pow(b0, ne);
                }
                self.intern(Node::Pow(base, exponent))
            }
            Node::Mul(fs) if en.and_then(|e| e.as_integer()).is_some() => {
                let parts: Vec<ExprId> = fs.iter().map(|&f| self.pow(f, exponent)).collect();
                self.mul_many(parts)
            }
            _ => self.intern(Node::Pow(base, exponent)),
        }
    }

    /// Canonical function application.
    pub fn func(&mut self, f: Func, arg: ExprId) -> ExprId {
        if matches!(self.node(arg), Node::Undefined) {
            return Self::UNDEFINED;
        }
        if let Some(n) = self.as_number(arg) {
            if !n.is_exact() {
                return self.float(f.eval(n.to_f64()));
            }
            // exact values that are rational; π-valued ones (`acos(0)`, `asin(1)`) stay
            // unevaluated: `pi` is an ordinary symbol that a model may redefine
            match f {
                Func::Sin
                | Func::Tan
                | Func::Sign
                | Func::Asin
                | Func::Atan
                | Func::Sinh
                | Func::Tanh
                    if n.is_zero() =>
                {
                    return Self::ZERO
                }
                Func::Cos | Func::Exp | Func::Cosh if n.is_zero() => return Self::ONE,
                Func::Acos if n.is_one() => return Self::ZERO,
                Func::Ln if n.is_one() => return Self::ZERO,
                Func::Ln if n.is_zero() => return Self::UNDEFINED,
                Func::Abs => {
                    return if n.is_negative() {
                        let m = n.neg();
                        self.number(m)
                    } else {
                        arg
                    }
                }
                Func::Sign => {
                    return if n.is_negative() {
                        Self::MINUS_ONE
                    } else {
                        Self::ONE
                    }
                }
                _ => {}
            }
        }
        // odd and even functions: take a negative leading coefficient out
        let (c, _) = self.split_coeff(arg);
        if c.is_negative() && (f.is_odd() || f.is_even()) {
            let pos = self.neg(arg);
            let inner = self.func(f, pos);
            return if f.is_odd() { self.neg(inner) } else { inner };
        }
        match (f, self.node(arg).clone()) {
            (Func::Exp, Node::Func(Func::Ln, x)) => return x,
            (Func::Ln, Node::Func(Func::Exp, x)) => return x,
            (Func::Abs, Node::Func(Func::Abs, _)) => return arg,
            _ => {}
        }
        self.intern(Node::Func(f, arg))
    }

    /// Canonical application of a function of two arguments.
    ///
    /// `atan2(y, x)`: two float constants are evaluated; `atan2(0, x) = 0` for an exact
    /// positive `x`, and `atan2(y, x) = atan(y/x)` for any `y` and an exact positive `x`;
    /// `atan2` is odd in `y` (`atan2(-y, x) = -atan2(y, x)`, exact everywhere off the branch
    /// cut `y = 0, x < 0`, and there too in `f64` with signed zeros); `π`-valued points
    /// (`atan2(1, 0)`, `atan2(0, -1)`) stay unevaluated.
    pub fn func2(&mut self, f: Func2, a: ExprId, b: ExprId) -> ExprId {
        if matches!(self.node(a), Node::Undefined) || matches!(self.node(b), Node::Undefined) {
            return Self::UNDEFINED;
        }
        match f {
            Func2::Atan2 => {
                let (y, x) = (a, b);
                if let (Some(yn), Some(xn)) = (self.as_number(y), self.as_number(x)) {
                    if !yn.is_exact() || !xn.is_exact() {
                        return self.float(f.eval(yn.to_f64(), xn.to_f64()));
                    }
                }
                if let Some(xn) = self.as_number(x) {
                    if xn.is_exact() && !xn.is_negative() && !xn.is_zero() {
                        let q = self.div(y, x);
                        return self.func(Func::Atan, q);
                    }
                }
                let (c, _) = self.split_coeff(y);
                if c.is_negative() {
                    let pos = self.neg(y);
                    let inner = self.func2(f, pos, x);
                    return self.neg(inner);
                }
                self.intern(Node::Func2(f, y, x))
            }
        }
    }

    /// `atan2(y, x)`.
    pub fn atan2(&mut self, y: ExprId, x: ExprId) -> ExprId {
        self.func2(Func2::Atan2, y, x)
    }

    /// `sin(a)`.
    pub fn sin(&mut self, a: ExprId) -> ExprId {
        self.func(Func::Sin, a)
    }

    /// `cos(a)`.
    pub fn cos(&mut self, a: ExprId) -> ExprId {
        self.func(Func::Cos, a)
    }

    /// Rebuild a node from new children through the canonical constructors (used by passes
    /// that map over the tree: substitution, simplification).
    pub fn rebuild(&mut self, e: ExprId, children: &[ExprId]) -> ExprId {
        match self.node(e).clone() {
            Node::Num(_) | Node::Sym(_) | Node::Undefined => e,
            Node::Add(_) => self.add_many(children.iter().copied()),
            Node::Mul(_) => self.mul_many(children.iter().copied()),
            Node::Pow(..) => self.pow(children[0], children[1]),
            Node::Func(f, _) => self.func(f, children[0]),
            Node::Func2(f, ..) => self.func2(f, children[0], children[1]),
        }
    }

    /// Children of `e` in order (empty for leaves).
    pub fn children(&self, e: ExprId) -> Vec<ExprId> {
        let mut v = Vec::new();
        self.push_children(e, &mut v);
        v
    }

    /// Apply `f` bottom-up to every node reachable from the roots, memoised, without recursion
    /// (safe for very deep trees). `f` receives the node id and its already-mapped children and
    /// returns the new id. Returns the mapped roots.
    pub fn map_bottom_up(
        &mut self,
        roots: &[ExprId],
        mut f: impl FnMut(&mut Context, ExprId, &[ExprId]) -> ExprId,
    ) -> Vec<ExprId> {
        let mut memo: FxMap<ExprId, ExprId> = FxMap::default();
        let mut stack: Vec<(ExprId, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        let mut kids = Vec::new();
        while let Some((e, expanded)) = stack.pop() {
            if memo.contains_key(&e) {
                continue;
            }
            if !expanded {
                stack.push((e, true));
                kids.clear();
                self.push_children(e, &mut kids);
                for &k in kids.iter().rev() {
                    if !memo.contains_key(&k) {
                        stack.push((k, false));
                    }
                }
            } else {
                let cs: Vec<ExprId> = self.children(e).iter().map(|k| memo[k]).collect();
                let r = f(self, e, &cs);
                memo.insert(e, r);
            }
        }
        roots.iter().map(|r| memo[r]).collect()
    }

    /// Node ids reachable from the roots in a topological order (children before parents).
    pub fn topo_order(&self, roots: &[ExprId]) -> Vec<ExprId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut out = Vec::new();
        let mut stack: Vec<(ExprId, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        let mut kids = Vec::new();
        while let Some((e, expanded)) = stack.pop() {
            if expanded {
                out.push(e);
                continue;
            }
            if std::mem::replace(&mut seen[e.index()], true) {
                continue;
            }
            stack.push((e, true));
            kids.clear();
            self.push_children(e, &mut kids);
            for &k in kids.iter().rev() {
                if !seen[k.index()] {
                    stack.push((k, false));
                }
            }
        }
        out
    }

    /// The symbols occurring in `e`, sorted by id.
    pub fn free_symbols(&self, e: ExprId) -> Vec<SymbolId> {
        let mut v: Vec<SymbolId> = self
            .topo_order(&[e])
            .into_iter()
            .filter_map(|x| self.symbol_id(x))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Number of distinct nodes reachable from the roots (a size measure after sharing).
    pub fn dag_size(&self, roots: &[ExprId]) -> usize {
        self.topo_order(roots).len()
    }
}

impl SymbolId {
    /// Position in the symbol table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl SymbolInfo {
    /// The expression node of this symbol.
    pub fn expr(&self) -> ExprId {
        self.expr
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn like_terms_collect_and_numbers_fold() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let y = c.symbol("y");
        let two_x = c.mul(Context::TWO, x);
        let s = c.add_many([x, two_x, y, Context::ONE, Context::ONE]);
        let three = c.int(3);
        let three_x = c.mul(three, x);
        let expect = c.add_many([y, three_x, Context::TWO]);
        assert_eq!(s, expect);
        let d = c.sub(s, s);
        assert_eq!(d, Context::ZERO);
    }

    #[test]
    fn powers_collect() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let x2 = c.powi(x, 2);
        let p = c.mul_many([x, x2, x]);
        assert_eq!(p, c.clone().powi(x, 4));
        let q = c.div(p, x2);
        assert_eq!(q, x2);
        let one = c.div(x, x);
        assert_eq!(one, Context::ONE);
        let h = c.sqrt(c.clone().int(4));
        assert_eq!(h, Context::TWO);
        let z = c.div(x, Context::ZERO);
        assert_eq!(z, Context::UNDEFINED);
    }

    #[test]
    fn parity_of_functions() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let mx = c.neg(x);
        let s = c.sin(mx);
        let sx = c.sin(x);
        assert_eq!(s, c.neg(sx));
        let co = c.cos(mx);
        assert_eq!(co, c.cos(x));
    }

    #[test]
    fn coordinates_know_their_derivatives() {
        let mut c = Context::new();
        let r = c.coordinate("r");
        let rs = c.symbol_id(r).unwrap();
        let rd = c.derivative_of_symbol(rs, 1);
        assert_eq!(c.symbol_name(c.symbol_id(rd).unwrap()), "r'");
        assert_eq!(c.symbol("r'"), rd);
        let rdd = c.symbol("r''");
        assert_eq!(c.derivative_of_symbol(rs, 2), rdd);
        let th = c.symbol("theta'");
        assert!(c.is_time_dependent(c.symbol_id(th).unwrap()));
        let m = c.symbol("m");
        let ms = c.symbol_id(m).unwrap();
        assert_eq!(c.derivative_of_symbol(ms, 1), Context::ZERO);
    }
}
