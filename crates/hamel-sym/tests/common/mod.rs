//! Shared test support: random expressions for property tests.
//!
//! Use from a test file with `mod common;` then `common::ast()` (a proptest strategy of
//! [`Ast`]), [`context`] (a context with the symbols declared) and [`Ast::build`] (the
//! expression through the canonical constructors). [`Ast::eval`] is an independent reference
//! evaluator of the same tree in `f64` (for diff-vs-dual or tape-vs-tree tests).
//!
//! Symbols: parameters `x`, `y`, `z`, a coordinate `q` with its derivative `q'`, and time `t`.
//! Leaves: small integers, rationals, floats. Nodes: sums, differences, products, quotients,
//! integer, half-integer, rational and symbolic powers, `sqrt` and all built-in functions
//! (of one and of two arguments).
#![allow(dead_code)]

use hamel_sym::{Context, ExprId, Func, Func2, Number};
use proptest::prelude::*;

/// Names of the symbols the strategy uses (`q` is a coordinate, `q'` its rate, `t` time).
pub const SYMBOLS: [&str; 6] = ["x", "y", "z", "q", "q'", "t"];

/// A random expression before canonicalisation.
#[derive(Clone, Debug)]
pub enum Ast {
    /// `SYMBOLS[i]`.
    Sym(usize),
    Int(i64),
    /// `n/d`, `d > 0`.
    Rat(i64, i64),
    Float(f64),
    Add(Vec<Ast>),
    Mul(Vec<Ast>),
    Sub(Box<Ast>, Box<Ast>),
    Div(Box<Ast>, Box<Ast>),
    Neg(Box<Ast>),
    /// `a ^ n`.
    Powi(Box<Ast>, i64),
    /// `a ^ (n/d)`.
    PowRat(Box<Ast>, i64, i64),
    /// `a ^ b`.
    Pow(Box<Ast>, Box<Ast>),
    Sqrt(Box<Ast>),
    Fun(Func, Box<Ast>),
    /// `f(a, b)`.
    Fun2(Func2, Box<Ast>, Box<Ast>),
}

/// Every built-in function.
pub fn func() -> impl Strategy<Value = Func> {
    proptest::sample::select(Func::ALL.to_vec())
}

/// Every built-in function of two arguments.
pub fn func2() -> impl Strategy<Value = Func2> {
    proptest::sample::select(Func2::ALL.to_vec())
}

/// Leaves: symbols (most often), integers, rationals, floats.
pub fn leaf() -> impl Strategy<Value = Ast> {
    prop_oneof![
        6 => (0..SYMBOLS.len()).prop_map(Ast::Sym),
        2 => (-6i64..7).prop_map(Ast::Int),
        1 => (-9i64..10, 1i64..7).prop_map(|(n, d)| Ast::Rat(n, d)),
        1 => prop_oneof![
            (-4.0f64..4.0),
            Just(0.1),
            Just(1e-7),
            Just(2.5e12),
            Just(-0.30000000000000004),
        ]
        .prop_map(Ast::Float),
    ]
}

/// Random expressions of up to `depth` levels and about `size` nodes.
pub fn ast_sized(depth: u32, size: u32) -> impl Strategy<Value = Ast> {
    leaf().prop_recursive(depth, size, 4, |inner| {
        let b = |a: Ast| Box::new(a);
        prop_oneof![
            3 => prop::collection::vec(inner.clone(), 2..5).prop_map(Ast::Add),
            3 => prop::collection::vec(inner.clone(), 2..4).prop_map(Ast::Mul),
            2 => (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ast::Sub(b(x), b(y))),
            2 => (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ast::Div(b(x), b(y))),
            1 => inner.clone().prop_map(move |x| Ast::Neg(b(x))),
            2 => (inner.clone(), -3i64..5).prop_map(move |(x, n)| Ast::Powi(b(x), n)),
            1 => (inner.clone(), -5i64..6, 2i64..4).prop_map(move |(x, n, d)| Ast::PowRat(b(x), n, d)),
            1 => (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ast::Pow(b(x), b(y))),
            1 => inner.clone().prop_map(move |x| Ast::Sqrt(b(x))),
            2 => (func(), inner.clone()).prop_map(move |(f, x)| Ast::Fun(f, b(x))),
            1 => (func2(), inner.clone(), inner).prop_map(move |(f, x, y)| Ast::Fun2(f, b(x), b(y))),
        ]
    })
}

/// Random expressions of moderate size (depth 5, about 40 nodes).
pub fn ast() -> impl Strategy<Value = Ast> {
    ast_sized(5, 40)
}

/// A context with the strategy's symbols declared (`q` a coordinate).
pub fn context() -> Context {
    let mut c = Context::new();
    for s in ["x", "y", "z"] {
        c.symbol(s);
    }
    c.coordinate("q");
    c.symbol("q'");
    c
}

impl Ast {
    /// The expression through the canonical constructors of `ctx` (may be `Undefined`, e.g.
    /// for a division by a zero constant).
    pub fn build(&self, ctx: &mut Context) -> ExprId {
        match self {
            Ast::Sym(i) => ctx.symbol(SYMBOLS[*i]),
            Ast::Int(n) => ctx.int(*n),
            Ast::Rat(n, d) => ctx.rational(*n, *d),
            Ast::Float(x) => ctx.float(*x),
            Ast::Add(v) => {
                let ts: Vec<ExprId> = v.iter().map(|a| a.build(ctx)).collect();
                ctx.add_many(ts)
            }
            Ast::Mul(v) => {
                let fs: Vec<ExprId> = v.iter().map(|a| a.build(ctx)).collect();
                ctx.mul_many(fs)
            }
            Ast::Sub(a, b) => {
                let (a, b) = (a.build(ctx), b.build(ctx));
                ctx.sub(a, b)
            }
            Ast::Div(a, b) => {
                let (a, b) = (a.build(ctx), b.build(ctx));
                ctx.div(a, b)
            }
            Ast::Neg(a) => {
                let a = a.build(ctx);
                ctx.neg(a)
            }
            Ast::Powi(a, n) => {
                let a = a.build(ctx);
                ctx.powi(a, *n)
            }
            Ast::PowRat(a, n, d) => {
                let a = a.build(ctx);
                let e = ctx.rational(*n, *d);
                ctx.pow(a, e)
            }
            Ast::Pow(a, b) => {
                let (a, b) = (a.build(ctx), b.build(ctx));
                ctx.pow(a, b)
            }
            Ast::Sqrt(a) => {
                let a = a.build(ctx);
                ctx.sqrt(a)
            }
            Ast::Fun(f, a) => {
                let a = a.build(ctx);
                ctx.func(*f, a)
            }
            Ast::Fun2(f, a, b) => {
                let (a, b) = (a.build(ctx), b.build(ctx));
                ctx.func2(*f, a, b)
            }
        }
    }

    /// Reference value in `f64` with `value(name)` for the symbols (independent of the engine).
    pub fn eval(&self, value: &dyn Fn(&str) -> f64) -> f64 {
        match self {
            Ast::Sym(i) => value(SYMBOLS[*i]),
            Ast::Int(n) => *n as f64,
            Ast::Rat(n, d) => *n as f64 / *d as f64,
            Ast::Float(x) => *x,
            Ast::Add(v) => v.iter().map(|a| a.eval(value)).sum(),
            Ast::Mul(v) => v.iter().map(|a| a.eval(value)).product(),
            Ast::Sub(a, b) => a.eval(value) - b.eval(value),
            Ast::Div(a, b) => a.eval(value) / b.eval(value),
            Ast::Neg(a) => -a.eval(value),
            Ast::Powi(a, n) => a.eval(value).powi(*n as i32),
            Ast::PowRat(a, n, d) => a.eval(value).powf(*n as f64 / *d as f64),
            Ast::Pow(a, b) => a.eval(value).powf(b.eval(value)),
            Ast::Sqrt(a) => a.eval(value).sqrt(),
            Ast::Fun(f, a) => f.eval(a.eval(value)),
            Ast::Fun2(f, a, b) => f.eval(a.eval(value), b.eval(value)),
        }
    }

    /// Number of nodes of the tree.
    pub fn size(&self) -> usize {
        match self {
            Ast::Sym(_) | Ast::Int(_) | Ast::Rat(..) | Ast::Float(_) => 1,
            Ast::Add(v) | Ast::Mul(v) => 1 + v.iter().map(Ast::size).sum::<usize>(),
            Ast::Sub(a, b) | Ast::Div(a, b) | Ast::Pow(a, b) | Ast::Fun2(_, a, b) => {
                1 + a.size() + b.size()
            }
            Ast::Neg(a) | Ast::Powi(a, _) | Ast::PowRat(a, ..) | Ast::Sqrt(a) | Ast::Fun(_, a) => {
                1 + a.size()
            }
        }
    }
}

/// A random exact rational with `i64` numerator and denominator (for number-level tests).
pub fn rational() -> impl Strategy<Value = Number> {
    (any::<i64>(), 1i64..i64::MAX)
        .prop_map(|(n, d)| Number::rational(n as i128, d as i128).expect("d > 0"))
}
