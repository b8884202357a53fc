//! Printers: plain text that [`crate::parse::parse`] reads back to the same expression, and LaTeX.
//!
//! Both print the canonical form in a readable, deterministic order (independent of the order
//! in which nodes were created): sum terms by descending degree, positive before negative,
//! then by their text, numbers last; product factors numbers first, then powers of symbols, functions and sums, each by
//! text. Minimal parentheses; `x - y` rather than `x + -1*y`; negative powers as division
//! (`m*g/l`, `1/sqrt(x)`); `sqrt(x)` for `x^(1/2)`. Exact rationals print as `3/4`; float
//! constants as `float(0.1)` in the text form (shortest round-trip digits, so the parser reads
//! them back as the same `f64`) and as plain decimals in LaTeX.
//!
//! LaTeX: Greek names (`theta` -> `\theta`, `Omega` -> `\Omega`), subscripts (`m_w` -> `m_{w}`,
//! `k_alpha` -> `k_{\alpha}`), time derivatives as dots (`r'` -> `\dot{r}`, `theta''` ->
//! `\ddot{\theta}`, `x'''` -> `\dddot{x}`, `x''''` -> `x^{(4)}`), `\frac{}{}`, `\sqrt{}`,
//! `\left( \right)`, `\cdot` between adjacent numbers; `\arcsin`, `\arctan`, `\sinh`, … and
//! `\operatorname{atan2}\left(y, x\right)` for the functions.
//!
//! The printers walk the DAG bottom-up without recursion, so 10^4-deep trees print fine.
//! Symbol names that are not parser names (built through the API with spaces, say) print as
//! they are and do not read back.

use crate::expr::{Context, ExprId, Func, Func2, Node};
use crate::number::Number;
use std::fmt;

/// Plain text of `e`; [`crate::parse::parse`] in the same context gives back `e`.
pub fn to_text(ctx: &Context, e: ExprId) -> String {
    walk(ctx, e, false)
}

/// LaTeX (math mode, without delimiters) of `e`.
pub fn to_latex(ctx: &Context, e: ExprId) -> String {
    walk(ctx, e, true)
}

/// A [`fmt::Display`] adapter: `println!("{}", ctx.display(e))`.
#[derive(Clone, Copy)]
pub struct Printer<'a> {
    ctx: &'a Context,
    expr: ExprId,
    latex: bool,
}

impl fmt::Display for Printer<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&walk(self.ctx, self.expr, self.latex))
    }
}

impl fmt::Debug for Printer<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

impl Context {
    /// Display `e` as parser-readable text.
    pub fn display(&self, e: ExprId) -> Printer<'_> {
        Printer {
            ctx: self,
            expr: e,
            latex: false,
        }
    }

    /// Display `e` as LaTeX.
    pub fn display_latex(&self, e: ExprId) -> Printer<'_> {
        Printer {
            ctx: self,
            expr: e,
            latex: true,
        }
    }
}

/// Binding strength of a printed piece (what it may be embedded in without parentheses).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Mul,
    Pow,
    Atom,
}

/// A printed node: `text` is the magnitude; the full form is `-text` when `neg`.
#[derive(Clone, Debug)]
struct Piece {
    text: String,
    neg: bool,
    prec: Prec,
    /// For a power with a negative exponent: the form with the exponent negated (its place in
    /// a denominator).
    den: Option<Box<Piece>>,
    /// LaTeX function head (`\sin`) and argument part (`\left(x\right)`), for `\sin^{2}(x)`.
    func: Option<Box<(String, String)>>,
    /// LaTeX: the text already ends in a superscript (`x^{(4)}`, `e^{x}`).
    sup: bool,
}

impl Piece {
    fn new(text: String, neg: bool, prec: Prec) -> Piece {
        Piece {
            text,
            neg,
            prec,
            den: None,
            func: None,
            sup: false,
        }
    }

    fn full(&self) -> String {
        if self.neg {
            format!("-{}", self.text)
        } else {
            self.text.clone()
        }
    }
}

/// How a product splits for printing (shared by both styles so they order alike).
struct Parts {
    coeff: Number,
    /// Numerator factors, in print order.
    num: Vec<ExprId>,
    /// Factors with negative exponents (printed through their `den` form), in print order.
    den: Vec<ExprId>,
}

/// Per-node values for the nodes of one walk, indexed densely (no hashing).
struct Dense<'a, T> {
    /// Position of each arena node in the walk's order (`u32::MAX` when not reached).
    pos: &'a [u32],
    vals: Vec<Option<T>>,
}

impl<'a, T> Dense<'a, T> {
    fn new(pos: &'a [u32], n: usize) -> Self {
        let mut vals = Vec::with_capacity(n);
        vals.resize_with(n, || None);
        Dense { pos, vals }
    }
    fn insert(&mut self, e: ExprId, v: T) {
        self.vals[self.pos[e.index()] as usize] = Some(v);
    }
    fn remove(&mut self, e: &ExprId) {
        self.vals[self.pos[e.index()] as usize] = None;
    }
}

impl<T> std::ops::Index<&ExprId> for Dense<'_, T> {
    type Output = T;
    fn index(&self, e: &ExprId) -> &T {
        self.vals[self.pos[e.index()] as usize]
            .as_ref()
            .expect("children are printed before their parents")
    }
}

fn walk(ctx: &Context, root: ExprId, latex: bool) -> String {
    let order = ctx.topo_order(&[root]);
    let mut pos = vec![u32::MAX; ctx.len()];
    for (i, e) in order.iter().enumerate() {
        pos[e.index()] = i as u32;
    }
    // parent references, to free pieces once their last parent is printed
    let mut refs = vec![0u32; order.len()];
    let mut kids = Vec::new();
    for &e in &order {
        kids.clear();
        ctx.push_children(e, &mut kids);
        for &k in &kids {
            refs[pos[k.index()] as usize] += 1;
        }
    }
    let n = order.len();
    let mut degree: Dense<'_, f64> = Dense::new(&pos, n);
    let mut text: Dense<'_, Piece> = Dense::new(&pos, n);
    let mut tex: Dense<'_, Piece> = Dense::new(&pos, if latex { n } else { 0 });
    for &e in &order {
        let d = node_degree(ctx, e, &degree);
        degree.insert(e, d);
        let t = text_piece(ctx, e, &text, &degree);
        if latex {
            let l = latex_piece(ctx, e, &text, &tex, &degree);
            tex.insert(e, l);
        }
        text.insert(e, t);
        kids.clear();
        ctx.push_children(e, &mut kids);
        for &k in &kids {
            let r = &mut refs[pos[k.index()] as usize];
            *r -= 1;
            if *r == 0 {
                text.remove(&k);
                if latex {
                    tex.remove(&k);
                }
            }
        }
    }
    let memo = if latex { &tex } else { &text };
    memo[&root].full()
}

/// Polynomial degree used to order sum terms (symbols count 1, functions 0).
fn node_degree(ctx: &Context, e: ExprId, deg: &Dense<'_, f64>) -> f64 {
    match ctx.node(e) {
        Node::Num(_) | Node::Undefined | Node::Func(..) | Node::Func2(..) => 0.0,
        Node::Sym(_) => 1.0,
        Node::Add(ts) => ts.iter().map(|t| deg[t]).fold(0.0, f64::max),
        Node::Mul(fs) => fs.iter().map(|f| deg[f]).sum(),
        Node::Pow(b, x) => match ctx.as_number(*x) {
            Some(n) => deg[b] * n.to_f64(),
            None => deg[b],
        },
    }
}

/// Whether a power's exponent is negative (a numeric exponent below zero or a product with a
/// negative coefficient): such powers print in a denominator.
fn negative_exponent(ctx: &Context, x: ExprId) -> bool {
    match ctx.node(x) {
        Node::Num(n) => n.is_negative(),
        Node::Mul(fs) => fs
            .iter()
            .any(|&f| ctx.as_number(f).is_some_and(|n| n.is_negative())),
        _ => false,
    }
}

/// Sort class of a product factor: numbers' powers, then symbols, functions, sums, others.
fn factor_class(ctx: &Context, f: ExprId) -> u8 {
    let (b, _) = ctx.split_pow(f);
    match ctx.node(b) {
        Node::Num(_) => 0,
        Node::Sym(_) => 1,
        Node::Func(..) | Node::Func2(..) => 2,
        Node::Add(_) => 3,
        _ => 4,
    }
}

fn product_parts(ctx: &Context, e: ExprId, text: &Dense<'_, Piece>) -> Parts {
    let factors: Vec<ExprId> = match ctx.node(e) {
        Node::Mul(fs) => fs.to_vec(),
        _ => vec![e],
    };
    let mut coeff = Number::ONE;
    let mut num = Vec::new();
    let mut den = Vec::new();
    for f in factors {
        match ctx.node(f) {
            Node::Num(n) => coeff = *n,
            Node::Pow(_, x) if negative_exponent(ctx, *x) => den.push(f),
            _ => num.push(f),
        }
    }
    let key = |f: &ExprId, den: bool| {
        let p = &text[f];
        let t = if den {
            p.den.as_ref().map_or(&p.text, |d| &d.text)
        } else {
            &p.text
        };
        (factor_class(ctx, *f), t.clone())
    };
    num.sort_by_cached_key(|f| key(f, false));
    den.sort_by_cached_key(|f| key(f, true));
    Parts { coeff, num, den }
}

fn sum_order(
    ctx: &Context,
    e: ExprId,
    text: &Dense<'_, Piece>,
    degree: &Dense<'_, f64>,
) -> Vec<ExprId> {
    let ts = ctx.terms(e);
    let mut keyed: Vec<(bool, f64, bool, &str, ExprId)> = ts
        .iter()
        .map(|&t| {
            let p = &text[&t];
            (
                ctx.as_number(t).is_some(),
                -degree[&t],
                p.neg,
                p.text.as_str(),
                t,
            )
        })
        .collect();
    keyed.sort_by(|a, b| {
        a.0.cmp(&b.0)
            .then_with(|| a.1.total_cmp(&b.1))
            .then_with(|| a.2.cmp(&b.2))
            .then_with(|| a.3.cmp(b.3))
    });
    keyed.into_iter().map(|k| k.4).collect()
}

// ----- text ----------------------------------------------------------------------------------

const I128_MIN_TEXT: &str = "(-170141183460469231731687303715884105727 - 1)";

fn text_wrap(p: &Piece, min: Prec) -> String {
    if p.neg || p.prec < min {
        format!("({})", p.full())
    } else {
        p.text.clone()
    }
}

fn text_float(x: f64) -> String {
    format!("float({x:?})")
}

/// The text piece of a number.
fn text_number(n: Number) -> Piece {
    match n {
        Number::Rational(i128::MIN, 1) => Piece::new(I128_MIN_TEXT.into(), false, Prec::Atom),
        Number::Rational(i128::MIN, d) => {
            Piece::new(format!("{I128_MIN_TEXT}/{d}"), false, Prec::Mul)
        }
        Number::Rational(p, 1) => Piece::new(p.abs().to_string(), p < 0, Prec::Atom),
        Number::Rational(p, d) => Piece::new(format!("{}/{d}", p.abs()), p < 0, Prec::Mul),
        Number::Float(x) if x.is_nan() => {
            // keep the sign bit (x86 produces the negative quiet NaN)
            let s = if x.is_sign_negative() {
                "float(-NaN)"
            } else {
                "float(NaN)"
            };
            Piece::new(s.into(), false, Prec::Atom)
        }
        Number::Float(x) => {
            let neg = x < 0.0;
            Piece::new(text_float(x.abs()), neg, Prec::Atom)
        }
    }
}

/// `base ^ exponent` with a non-negative displayed exponent (`mag`, whose value is `val` when
/// numeric).
fn text_pow(base: &Piece, mag: &Piece, val: Option<Number>) -> Piece {
    if let Some(v) = val {
        if v.is_one() && v.is_exact() {
            return base.clone();
        }
        if v == Number::Rational(1, 2) {
            return Piece::new(format!("sqrt({})", base.full()), false, Prec::Atom);
        }
    }
    let b = text_wrap(base, Prec::Atom);
    let x = text_wrap(mag, Prec::Pow);
    Piece::new(format!("{b}^{x}"), false, Prec::Pow)
}

/// The magnitude of an exponent (for the denominator form of `b^-x`).
fn exponent_magnitude(
    ctx: &Context,
    x: ExprId,
    pieces: &Dense<'_, Piece>,
    latex: bool,
) -> (Piece, Option<Number>) {
    match ctx.as_number(x) {
        Some(n) => {
            let m = n.neg();
            (
                if latex {
                    latex_number(m)
                } else {
                    text_number(m)
                },
                Some(m),
            )
        }
        None => {
            let p = &pieces[&x];
            let mut q = p.clone();
            q.neg = false;
            (q, None)
        }
    }
}

fn text_product(ctx: &Context, parts: &Parts, text: &Dense<'_, Piece>) -> Piece {
    let mut neg = false;
    let mut num: Vec<String> = Vec::new();
    let mut den: Vec<String> = Vec::new();
    let mut single_prec = Prec::Atom;
    match parts.coeff {
        Number::Rational(p, q) => {
            if p == i128::MIN {
                num.push(I128_MIN_TEXT.into());
            } else {
                neg = p < 0;
                if p.abs() != 1 {
                    num.push(p.abs().to_string());
                }
            }
            if q != 1 {
                den.push(q.to_string());
            }
        }
        Number::Float(x) if x.is_nan() => num.push(text_number(parts.coeff).text),
        Number::Float(x) => {
            neg = x < 0.0;
            num.push(text_float(x.abs()));
        }
    }
    for f in &parts.num {
        let p = &text[f];
        single_prec = p.prec;
        num.push(text_wrap(p, Prec::Pow));
    }
    for f in &parts.den {
        let p = text[f]
            .den
            .as_deref()
            .expect("negative power has a denominator form");
        den.push(text_wrap(p, Prec::Pow));
    }
    // `1/(2*(x - 1))` would read back as `1/(2*x - 2)` (a number times a sum distributes):
    // write `1/(x - 1)/2`
    if den.len() == 2 && parts.coeff.is_exact() && {
        let f = parts.den[0];
        let (b, _) = ctx.split_pow(f);
        matches!(ctx.node(b), Node::Add(_)) && *ctx.node(f) == Node::Pow(b, Context::MINUS_ONE)
    } {
        den.swap(0, 1);
        let numerator = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        return Piece::new(format!("{numerator}/{}/{}", den[0], den[1]), neg, Prec::Mul);
    }
    let numerator = if num.is_empty() {
        "1".to_string()
    } else {
        num.join("*")
    };
    let (text, prec) = match den.len() {
        0 if num.len() == 1 => (numerator, single_prec),
        0 => (numerator, Prec::Mul),
        1 => (format!("{numerator}/{}", den[0]), Prec::Mul),
        _ => (format!("{numerator}/({})", den.join("*")), Prec::Mul),
    };
    Piece::new(text, neg, prec)
}

fn text_piece(ctx: &Context, e: ExprId, text: &Dense<'_, Piece>, degree: &Dense<'_, f64>) -> Piece {
    match ctx.node(e) {
        Node::Num(n) => text_number(*n),
        Node::Sym(s) => Piece::new(ctx.symbol_name(*s).to_string(), false, Prec::Atom),
        Node::Undefined => Piece::new("undefined".into(), false, Prec::Atom),
        Node::Func(f, a) => Piece::new(
            format!("{}({})", f.name(), text[a].full()),
            false,
            Prec::Atom,
        ),
        Node::Func2(f, a, b) => Piece::new(
            format!("{}({}, {})", f.name(), text[a].full(), text[b].full()),
            false,
            Prec::Atom,
        ),
        Node::Add(_) => {
            let mut s = String::new();
            for (i, t) in sum_order(ctx, e, text, degree).iter().enumerate() {
                let p = &text[t];
                if i == 0 {
                    s.push_str(&p.full());
                } else {
                    s.push_str(if p.neg { " - " } else { " + " });
                    s.push_str(&p.text);
                }
            }
            Piece::new(s, false, Prec::Sum)
        }
        Node::Mul(_) => {
            let parts = product_parts(ctx, e, text);
            text_product(ctx, &parts, text)
        }
        Node::Pow(b, x) => {
            if negative_exponent(ctx, *x) {
                let (mag, val) = exponent_magnitude(ctx, *x, text, false);
                let den = text_pow(&text[b], &mag, val);
                let body = match den.prec {
                    Prec::Atom | Prec::Pow => den.text.clone(),
                    _ => format!("({})", den.full()),
                };
                let mut p = Piece::new(format!("1/{body}"), false, Prec::Mul);
                p.den = Some(Box::new(den));
                p
            } else {
                let val = ctx.as_number(*x);
                text_pow(&text[b], &text[x], val)
            }
        }
    }
}

// ----- LaTeX ---------------------------------------------------------------------------------

const GREEK: [&str; 40] = [
    "alpha",
    "beta",
    "gamma",
    "delta",
    "epsilon",
    "varepsilon",
    "zeta",
    "eta",
    "theta",
    "vartheta",
    "iota",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "varpi",
    "rho",
    "varrho",
    "sigma",
    "varsigma",
    "tau",
    "upsilon",
    "phi",
    "varphi",
    "chi",
    "psi",
    "omega",
    "Gamma",
    "Delta",
    "Theta",
    "Lambda",
    "Xi",
    "Pi",
    "Sigma",
    "Upsilon",
    "Phi",
    "Psi",
    "Omega",
];

/// Greek capitals that look like Latin ones, and omicron.
const GREEK_LATIN: [(&str, &str); 15] = [
    ("Alpha", "A"),
    ("Beta", "B"),
    ("Epsilon", "E"),
    ("Zeta", "Z"),
    ("Eta", "H"),
    ("Iota", "I"),
    ("Kappa", "K"),
    ("Mu", "M"),
    ("Nu", "N"),
    ("Omicron", "O"),
    ("omicron", "o"),
    ("Rho", "P"),
    ("Tau", "T"),
    ("Chi", "X"),
    ("ell", "\\ell"),
];

/// One name part: `theta` -> `\theta`, `x` -> `x`, `wing` -> `\mathrm{wing}`, `12` -> `12`.
fn latex_name_part(s: &str) -> String {
    if GREEK.contains(&s) {
        return format!("\\{s}");
    }
    if let Some((_, l)) = GREEK_LATIN.iter().find(|(g, _)| *g == s) {
        return (*l).to_string();
    }
    if s.chars().count() <= 1 || s.chars().all(|c| c.is_ascii_digit()) {
        return s.to_string();
    }
    let escaped = s.replace('_', "\\_");
    format!("\\mathrm{{{escaped}}}")
}

/// LaTeX of a symbol name; `sup` when it ends in a superscript.
fn latex_symbol(name: &str) -> (String, bool) {
    let base = name.trim_end_matches('\'');
    let primes = name.len() - base.len();
    // `r0`, `eta1`, `k12`: letters then digits read as a subscript, like `r_0`
    let digits_at = base
        .char_indices()
        .find(|(_, c)| c.is_ascii_digit())
        .map(|(i, _)| i)
        .filter(|&i| {
            i > 0
                && base[..i].chars().all(|c| c.is_ascii_alphabetic())
                && base[i..].chars().all(|c| c.is_ascii_digit())
        });
    let (main, sub) = match (base.find('_'), digits_at) {
        (None, Some(i)) => (&base[..i], Some(&base[i..])),
        (Some(0) | None, _) => (base, None),
        (Some(i), _) => (&base[..i], Some(&base[i + 1..])),
    };
    let mut main = latex_name_part(main);
    match primes {
        0 => {}
        1 => main = format!("\\dot{{{main}}}"),
        2 => main = format!("\\ddot{{{main}}}"),
        3 => main = format!("\\dddot{{{main}}}"),
        _ => {}
    }
    let mut s = main;
    if let Some(sub) = sub {
        let parts: Vec<String> = sub
            .split('_')
            .filter(|p| !p.is_empty())
            .map(latex_name_part)
            .collect();
        if !parts.is_empty() {
            s.push_str(&format!("_{{{}}}", parts.join(",")));
        }
    }
    if primes > 3 {
        s.push_str(&format!("^{{({primes})}}"));
        return (s, true);
    }
    (s, false)
}

fn latex_float(x: f64) -> (String, Prec) {
    if x.is_nan() {
        return ("\\mathrm{NaN}".into(), Prec::Atom);
    }
    if x.is_infinite() {
        return ("\\infty".into(), Prec::Atom);
    }
    let s = format!("{x:?}");
    match s.split_once('e') {
        Some((m, e)) => (format!("{m} \\cdot 10^{{{e}}}"), Prec::Mul),
        None => (s, Prec::Atom),
    }
}

fn latex_number(n: Number) -> Piece {
    match n {
        Number::Rational(p, 1) => Piece::new(p.unsigned_abs().to_string(), p < 0, Prec::Atom),
        Number::Rational(p, d) => Piece::new(
            format!("\\frac{{{}}}{{{d}}}", p.unsigned_abs()),
            p < 0,
            Prec::Mul,
        ),
        Number::Float(x) => {
            let (s, prec) = latex_float(x.abs());
            Piece::new(s, x < 0.0, prec)
        }
    }
}

fn latex_wrap(p: &Piece, min: Prec) -> String {
    if p.neg || p.prec < min {
        format!("\\left({}\\right)", p.full())
    } else {
        p.text.clone()
    }
}

fn latex_pow(base: &Piece, mag: &Piece, val: Option<Number>) -> Piece {
    if let Some(v) = val {
        if v.is_one() && v.is_exact() {
            return base.clone();
        }
        if let Number::Rational(1, q) = v {
            if q == 2 {
                return Piece::new(format!("\\sqrt{{{}}}", base.full()), false, Prec::Atom);
            }
            if q <= 9 {
                return Piece::new(format!("\\sqrt[{q}]{{{}}}", base.full()), false, Prec::Atom);
            }
        }
        // sin^2(x)
        if let (Some(k), Some(f)) = (v.as_integer(), base.func.as_deref()) {
            if k > 0 {
                return Piece::new(format!("{}^{{{k}}}{}", f.0, f.1), false, Prec::Pow);
            }
        }
    }
    let b = if base.sup && !base.neg {
        format!("\\left({}\\right)", base.text)
    } else {
        latex_wrap(base, Prec::Atom)
    };
    let mut p = Piece::new(format!("{b}^{{{}}}", mag.full()), false, Prec::Pow);
    p.sup = true;
    p
}

/// Join factors by juxtaposition, with `\cdot` where a digit would touch a digit.
fn latex_join(fs: &[String]) -> String {
    let mut s = String::new();
    for f in fs {
        if !s.is_empty() {
            let digit_next = f.starts_with(|c: char| c.is_ascii_digit());
            s.push_str(if digit_next { " \\cdot " } else { " " });
        }
        s.push_str(f);
    }
    s
}

fn latex_piece(
    ctx: &Context,
    e: ExprId,
    text: &Dense<'_, Piece>,
    tex: &Dense<'_, Piece>,
    degree: &Dense<'_, f64>,
) -> Piece {
    match ctx.node(e) {
        Node::Num(n) => latex_number(*n),
        Node::Sym(s) => {
            let (t, sup) = latex_symbol(ctx.symbol_name(*s));
            let mut p = Piece::new(t, false, Prec::Atom);
            p.sup = sup;
            p
        }
        Node::Undefined => Piece::new("\\text{undefined}".into(), false, Prec::Atom),
        Node::Func(f, a) => {
            let arg = tex[a].full();
            let head = match f {
                Func::Sin => "\\sin",
                Func::Cos => "\\cos",
                Func::Tan => "\\tan",
                Func::Ln => "\\ln",
                Func::Sign => "\\operatorname{sign}",
                Func::Asin => "\\arcsin",
                Func::Acos => "\\arccos",
                Func::Atan => "\\arctan",
                Func::Sinh => "\\sinh",
                Func::Cosh => "\\cosh",
                Func::Tanh => "\\tanh",
                Func::Exp => {
                    let mut p = Piece::new(format!("e^{{{arg}}}"), false, Prec::Pow);
                    p.sup = true;
                    return p;
                }
                Func::Abs => return Piece::new(format!("\\left|{arg}\\right|"), false, Prec::Atom),
            };
            let paren = format!("\\left({arg}\\right)");
            let mut p = Piece::new(format!("{head}{paren}"), false, Prec::Atom);
            p.func = Some(Box::new((head.to_string(), paren)));
            p
        }
        Node::Func2(f, a, b) => {
            let head = match f {
                Func2::Atan2 => "\\operatorname{atan2}",
            };
            let paren = format!("\\left({}, {}\\right)", tex[a].full(), tex[b].full());
            let mut p = Piece::new(format!("{head}{paren}"), false, Prec::Atom);
            p.func = Some(Box::new((head.to_string(), paren)));
            p
        }
        Node::Add(_) => {
            let mut s = String::new();
            for (i, t) in sum_order(ctx, e, text, degree).iter().enumerate() {
                let p = &tex[t];
                if i == 0 {
                    s.push_str(&p.full());
                } else {
                    s.push_str(if p.neg { " - " } else { " + " });
                    s.push_str(&p.text);
                }
            }
            Piece::new(s, false, Prec::Sum)
        }
        Node::Mul(_) => {
            let parts = product_parts(ctx, e, text);
            latex_product(&parts, tex)
        }
        Node::Pow(b, x) => {
            if negative_exponent(ctx, *x) {
                let (mag, val) = exponent_magnitude(ctx, *x, tex, true);
                let den = latex_pow(&tex[b], &mag, val);
                let mut p = Piece::new(format!("\\frac{{1}}{{{}}}", den.full()), false, Prec::Mul);
                p.den = Some(Box::new(den));
                p
            } else {
                latex_pow(&tex[b], &tex[x], ctx.as_number(*x))
            }
        }
    }
}

fn latex_product(parts: &Parts, tex: &Dense<'_, Piece>) -> Piece {
    let neg;
    let mut num: Vec<String> = Vec::new();
    let mut den: Vec<String> = Vec::new();
    let mut single_prec = Prec::Atom;
    match parts.coeff {
        Number::Rational(p, q) => {
            neg = p < 0;
            if p.unsigned_abs() != 1 {
                num.push(p.unsigned_abs().to_string());
            }
            if q != 1 {
                den.push(q.to_string());
            }
        }
        Number::Float(x) => {
            neg = x < 0.0;
            let (s, prec) = latex_float(x.abs());
            single_prec = prec;
            num.push(s);
        }
    }
    let alone = num.is_empty() && parts.num.len() == 1;
    for f in &parts.num {
        let p = &tex[f];
        single_prec = p.prec;
        let wrap_below = if alone && !parts.den.is_empty() {
            Prec::Sum
        } else {
            Prec::Mul
        };
        num.push(latex_wrap(p, wrap_below));
    }
    for f in &parts.den {
        let p = tex[f]
            .den
            .as_deref()
            .expect("negative power has a denominator form");
        let wrap_below = if den.is_empty() && parts.den.len() == 1 {
            Prec::Sum
        } else {
            Prec::Mul
        };
        den.push(latex_wrap(p, wrap_below));
    }
    let numerator = if num.is_empty() {
        "1".to_string()
    } else {
        latex_join(&num)
    };
    let (text, prec) = if den.is_empty() {
        let prec = if num.len() == 1 {
            single_prec
        } else {
            Prec::Mul
        };
        (numerator, prec)
    } else {
        (
            format!("\\frac{{{numerator}}}{{{}}}", latex_join(&den)),
            Prec::Mul,
        )
    };
    Piece::new(text, neg, prec)
}
