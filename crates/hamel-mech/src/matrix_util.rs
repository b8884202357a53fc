//! Small building blocks shared by the derivation methods: memoised partial derivatives,
//! symbol substitution, numeric evaluation of expression sets and a dense linear solve.
//!
//! The partial-derivative cache is the hot path of every method: Lagrange's `∂T/∂q'`,
//! `∂p/∂q'`, `∂p/∂q`, Whittaker's `∂m_ij/∂q_k`, Olsen's `∂²R/∂q_j∂q_k` all differentiate shared
//! subexpressions many times; [`Partials`] differentiates each `(node, variable)` pair once.

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use hamel_sym::expr::FxMap;
use hamel_sym::{Context, ExprId, Func, Node, Number, SymbolId};

/// Memoised partial differentiation `∂e/∂x` with respect to symbols (coordinates, their
/// derivatives and `t` are independent variables here; this is the partial, not `d/dt`).
/// Declare every coordinate before using a cache: it remembers which nodes are constant.
#[derive(Default)]
pub struct Partials {
    memo: FxMap<(ExprId, ExprId), ExprId>,
    /// Per node: a bit mask of the time-dependent symbols it contains (so subtrees without
    /// the variable are skipped); `u64::MAX` when more than 63 such symbols exist.
    masks: FxMap<ExprId, u64>,
    bits: FxMap<SymbolId, u64>,
}

impl Partials {
    pub fn new() -> Partials {
        Partials::default()
    }

    fn bit(&mut self, ctx: &Context, s: SymbolId) -> u64 {
        if !ctx.is_time_dependent(s) {
            return 0;
        }
        let n = self.bits.len();
        *self
            .bits
            .entry(s)
            .or_insert(if n < 63 { 1u64 << n } else { u64::MAX })
    }

    /// The mask of the time-dependent symbols in `e` (memoised, iterative).
    pub fn mask(&mut self, ctx: &Context, e: ExprId) -> u64 {
        if let Some(&m) = self.masks.get(&e) {
            return m;
        }
        let mut stack = vec![(e, false)];
        let mut kids = Vec::new();
        while let Some((x, expanded)) = stack.pop() {
            if self.masks.contains_key(&x) {
                continue;
            }
            match ctx.node(x) {
                Node::Num(_) | Node::Undefined => {
                    self.masks.insert(x, 0);
                    continue;
                }
                Node::Sym(s) => {
                    let b = self.bit(ctx, *s);
                    self.masks.insert(x, b);
                    continue;
                }
                _ => {}
            }
            kids.clear();
            ctx.push_children(x, &mut kids);
            if expanded {
                let m = kids.iter().fold(0u64, |m, k| m | self.masks[k]);
                self.masks.insert(x, m);
            } else {
                stack.push((x, true));
                for &k in kids.iter() {
                    if !self.masks.contains_key(&k) {
                        stack.push((k, false));
                    }
                }
            }
        }
        self.masks[&e]
    }

    /// `∂e/∂wrt`, `wrt` a symbol.
    pub fn d(&mut self, ctx: &mut Context, e: ExprId, wrt: ExprId) -> ExprId {
        if let Some(&r) = self.memo.get(&(e, wrt)) {
            return r;
        }
        let wbit = match ctx.symbol_id(wrt) {
            Some(s) => self.bit(ctx, s),
            None => 0,
        };
        if wbit != u64::MAX && self.mask(ctx, e) & wbit == 0 {
            return Context::ZERO;
        }
        // Iterative post-order to survive deep trees.
        let mut stack: Vec<(ExprId, bool)> = vec![(e, false)];
        let mut kids = Vec::new();
        while let Some((x, expanded)) = stack.pop() {
            if self.memo.contains_key(&(x, wrt)) {
                continue;
            }
            match ctx.node(x) {
                Node::Num(_) | Node::Undefined => {
                    self.memo.insert((x, wrt), Context::ZERO);
                    continue;
                }
                Node::Sym(_) => {
                    let r = if x == wrt {
                        Context::ONE
                    } else {
                        Context::ZERO
                    };
                    self.memo.insert((x, wrt), r);
                    continue;
                }
                _ => {}
            }
            if !expanded {
                stack.push((x, true));
                kids.clear();
                ctx.push_children(x, &mut kids);
                for &k in kids.iter() {
                    if self.memo.contains_key(&(k, wrt)) {
                        continue;
                    }
                    if wbit != u64::MAX && self.mask(ctx, k) & wbit == 0 {
                        self.memo.insert((k, wrt), Context::ZERO);
                        continue;
                    }
                    stack.push((k, false));
                }
                continue;
            }
            let r = self.rule(ctx, x, wrt);
            self.memo.insert((x, wrt), r);
        }
        self.memo[&(e, wrt)]
    }

    fn rule(&mut self, ctx: &mut Context, x: ExprId, wrt: ExprId) -> ExprId {
        let dm = |s: &Self, c: ExprId| s.memo[&(c, wrt)];
        match ctx.node(x).clone() {
            Node::Add(ts) => {
                let ds: Vec<ExprId> = ts.iter().map(|&c| dm(self, c)).collect();
                ctx.add_many(ds)
            }
            Node::Mul(fs) => {
                let mut terms = Vec::new();
                for (i, &fi) in fs.iter().enumerate() {
                    let di = dm(self, fi);
                    if ctx.is_zero(di) {
                        continue;
                    }
                    let mut prod = Vec::with_capacity(fs.len());
                    prod.push(di);
                    for (j, &fj) in fs.iter().enumerate() {
                        if j != i {
                            prod.push(fj);
                        }
                    }
                    terms.push(ctx.mul_many(prod));
                }
                ctx.add_many(terms)
            }
            Node::Pow(b, ex) => {
                let db = dm(self, b);
                let de = dm(self, ex);
                if ctx.is_zero(de) {
                    if ctx.is_zero(db) {
                        return Context::ZERO;
                    }
                    // e b^(e-1) b'
                    let em1 = ctx.sub(ex, Context::ONE);
                    let p = ctx.pow(b, em1);
                    ctx.mul_many([ex, p, db])
                } else {
                    // b^e (e' ln b + e b'/b)
                    let lnb = ctx.func(Func::Ln, b);
                    let t1 = ctx.mul(de, lnb);
                    let q = ctx.div(db, b);
                    let t2 = ctx.mul(ex, q);
                    let s = ctx.add(t1, t2);
                    ctx.mul(x, s)
                }
            }
            Node::Func(f, a) => {
                let da = dm(self, a);
                if ctx.is_zero(da) {
                    return Context::ZERO;
                }
                let outer = match f {
                    Func::Sin => ctx.cos(a),
                    Func::Cos => {
                        let s = ctx.sin(a);
                        ctx.neg(s)
                    }
                    Func::Tan => {
                        let t2 = ctx.powi(x, 2);
                        ctx.add(Context::ONE, t2)
                    }
                    Func::Exp => x,
                    Func::Ln => ctx.powi(a, -1),
                    Func::Abs => ctx.func(Func::Sign, a),
                    Func::Sign => Context::ZERO,
                    Func::Asin | Func::Acos | Func::Atan | Func::Sinh | Func::Cosh | Func::Tanh => {
                        ctx.func_derivative(f, a)
                    }
                };
                ctx.mul(outer, da)
            }
            Node::Func2(f, a, b) => {
                let (da, db) = (dm(self, a), dm(self, b));
                let (pa, pb) = ctx.func2_partials(f, a, b);
                let ta = ctx.mul(pa, da);
                let tb = ctx.mul(pb, db);
                ctx.add(ta, tb)
            }
            Node::Num(_) | Node::Sym(_) | Node::Undefined => unreachable!("leaves handled"),
        }
    }

    /// The total time derivative `de/dt = ∂e/∂t + Σ ∂e/∂x x'` over every time-dependent symbol
    /// of `e` (coordinates and their derivatives).
    pub fn dt(&mut self, ctx: &mut Context, e: ExprId) -> ExprId {
        let syms = ctx.free_symbols(e);
        let mut terms = Vec::new();
        for s in syms {
            let info = ctx.symbol_info(s);
            let sx = info.expr();
            match info.kind {
                hamel_sym::SymbolKind::Parameter => {}
                hamel_sym::SymbolKind::Time => {
                    let d = self.d(ctx, e, sx);
                    terms.push(d);
                }
                hamel_sym::SymbolKind::Coordinate { .. } => {
                    let d = self.d(ctx, e, sx);
                    let next = ctx.derivative_of_symbol(s, 1);
                    let m = ctx.mul(d, next);
                    terms.push(m);
                }
            }
        }
        ctx.add_many(terms)
    }
}

/// The directional derivative `Σ_k ∂e/∂v_k · w_k` along `dirs = [(v_k, w_k)]` (symbols `v_k`),
/// in one memoised pass over `e`: with `v = (q, t)` and `w = (q', 1)` it is the part of
/// `de/dt` that does not involve `q''`, computed without forming the `n` partials.
pub fn directional(ctx: &mut Context, e: ExprId, dirs: &[(ExprId, ExprId)]) -> ExprId {
    let table: FxMap<ExprId, ExprId> = dirs.iter().copied().collect();
    let mut memo: FxMap<ExprId, ExprId> = FxMap::default();
    let order = ctx.topo_order(&[e]);
    for x in order {
        let r = match ctx.node(x).clone() {
            Node::Num(_) | Node::Undefined => Context::ZERO,
            Node::Sym(_) => table.get(&x).copied().unwrap_or(Context::ZERO),
            Node::Add(ts) => {
                let ds: Vec<ExprId> = ts.iter().map(|c| memo[c]).collect();
                ctx.add_many(ds)
            }
            Node::Mul(fs) => {
                let mut terms = Vec::new();
                for (i, &fi) in fs.iter().enumerate() {
                    let di = memo[&fi];
                    if ctx.is_zero(di) {
                        continue;
                    }
                    let mut prod = Vec::with_capacity(fs.len());
                    prod.push(di);
                    prod.extend(
                        fs.iter()
                            .enumerate()
                            .filter(|(j, _)| *j != i)
                            .map(|(_, &f)| f),
                    );
                    terms.push(ctx.mul_many(prod));
                }
                ctx.add_many(terms)
            }
            Node::Pow(b, ex) => {
                let db = memo[&b];
                let de = memo[&ex];
                if ctx.is_zero(de) {
                    if ctx.is_zero(db) {
                        Context::ZERO
                    } else {
                        let em1 = ctx.sub(ex, Context::ONE);
                        let p = ctx.pow(b, em1);
                        ctx.mul_many([ex, p, db])
                    }
                } else {
                    let lnb = ctx.func(Func::Ln, b);
                    let t1 = ctx.mul(de, lnb);
                    let q = ctx.div(db, b);
                    let t2 = ctx.mul(ex, q);
                    let s = ctx.add(t1, t2);
                    ctx.mul(x, s)
                }
            }
            Node::Func(f, a) => {
                let da = memo[&a];
                if ctx.is_zero(da) {
                    Context::ZERO
                } else {
                    let outer = match f {
                        Func::Sin => ctx.cos(a),
                        Func::Cos => {
                            let s = ctx.sin(a);
                            ctx.neg(s)
                        }
                        Func::Tan => {
                            let t2 = ctx.powi(x, 2);
                            ctx.add(Context::ONE, t2)
                        }
                        Func::Exp => x,
                        Func::Ln => ctx.powi(a, -1),
                        Func::Abs => ctx.func(Func::Sign, a),
                        Func::Sign => Context::ZERO,
                        Func::Asin
                        | Func::Acos
                        | Func::Atan
                        | Func::Sinh
                        | Func::Cosh
                        | Func::Tanh => ctx.func_derivative(f, a),
                    };
                    ctx.mul(outer, da)
                }
            }
            Node::Func2(f, a, b) => {
                let (da, db) = (memo[&a], memo[&b]);
                let (pa, pb) = ctx.func2_partials(f, a, b);
                let ta = ctx.mul(pa, da);
                let tb = ctx.mul(pb, db);
                ctx.add(ta, tb)
            }
        };
        memo.insert(x, r);
    }
    memo[&e]
}

/// Regroup a sum by its state-dependent factors: terms `c·s` with the same state part `s`
/// (factors containing coordinates, rates or `t`) and constant parts `c` (numbers and
/// parameters) become `(Σ c)·s`. Exact; makes the parameter combinations (mass moments,
/// inertias) shared nodes, which the compiler evaluates once.
pub fn group_by_state(ctx: &mut Context, e: ExprId, masks: &mut Partials) -> ExprId {
    let Node::Add(ts) = ctx.node(e).clone() else {
        return e;
    };
    let mut is_state = |ctx: &Context, f: ExprId| -> bool { masks.mask(ctx, f) != 0 };
    let mut order: Vec<ExprId> = Vec::new();
    let mut groups: FxMap<ExprId, Vec<ExprId>> = FxMap::default();
    for &t in ts.iter() {
        let fs = ctx.factors(t);
        let mut c = Vec::new();
        let mut st = Vec::new();
        for f in fs {
            if is_state(ctx, f) {
                st.push(f);
            } else {
                c.push(f);
            }
        }
        let key = ctx.mul_many(st);
        let coeff = ctx.mul_many(c);
        groups
            .entry(key)
            .or_insert_with(|| {
                order.push(key);
                Vec::new()
            })
            .push(coeff);
    }
    let terms: Vec<ExprId> = order
        .into_iter()
        .map(|k| {
            let cs = groups.remove(&k).expect("group");
            let c = ctx.add_many(cs);
            ctx.mul(c, k)
        })
        .collect();
    ctx.add_many(terms)
}

/// Rewrite a sum of products in greedy multivariate Horner form for evaluation: the factor
/// occurring in the most terms is pulled out (`a·x·y + b·x·z + c -> x·(a·y + b·z) + c`),
/// recursively. Exact; fewer multiplications for the compiler. Not for display.
pub fn horner(ctx: &mut Context, e: ExprId) -> ExprId {
    let Node::Add(ts) = ctx.node(e).clone() else {
        return e;
    };
    // each term as a list of (base, integer power) factors; the numeric coefficient stays
    // a factor of its own
    let mut terms: Vec<Vec<(ExprId, i64)>> = Vec::with_capacity(ts.len());
    for &t in ts.iter() {
        let mut fs = Vec::new();
        for f in ctx.factors(t) {
            let (b, x) = ctx.split_pow(f);
            match ctx.as_number(x) {
                Some(Number::Rational(k, 1)) if k > 0 && ctx.as_number(b).is_none() => {
                    fs.push((b, k as i64))
                }
                _ => fs.push((f, 1)),
            }
        }
        terms.push(fs);
    }
    horner_terms(ctx, terms)
}

fn horner_terms(ctx: &mut Context, terms: Vec<Vec<(ExprId, i64)>>) -> ExprId {
    if terms.len() < 2 {
        return terms
            .into_iter()
            .next()
            .map_or(Context::ZERO, |t| build_term(ctx, &t));
    }
    let mut count: FxMap<ExprId, usize> = FxMap::default();
    for t in &terms {
        for &(b, _) in t {
            if ctx.as_number(b).is_none() {
                *count.entry(b).or_insert(0) += 1;
            }
        }
    }
    let best = count
        .iter()
        .filter(|(_, &c)| c >= 2)
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(&b, _)| b);
    let Some(x) = best else {
        let parts: Vec<ExprId> = terms.iter().map(|t| build_term(ctx, t)).collect();
        return ctx.add_many(parts);
    };
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for mut t in terms {
        if let Some(i) = t.iter().position(|&(b, _)| b == x) {
            if t[i].1 > 1 {
                t[i].1 -= 1;
            } else {
                t.remove(i);
            }
            with.push(t);
        } else {
            without.push(t);
        }
    }
    let inner = horner_terms(ctx, with);
    let a = ctx.mul(x, inner);
    if without.is_empty() {
        return a;
    }
    let b = horner_terms(ctx, without);
    ctx.add(a, b)
}

fn build_term(ctx: &mut Context, t: &[(ExprId, i64)]) -> ExprId {
    let fs: Vec<ExprId> = t.iter().map(|&(b, k)| ctx.powi(b, k)).collect();
    ctx.mul_many(fs)
}

/// Replace symbols by expressions everywhere in `roots` (one simultaneous substitution).
pub fn subs_all(ctx: &mut Context, roots: &[ExprId], map: &[(ExprId, ExprId)]) -> Vec<ExprId> {
    if map.is_empty() {
        return roots.to_vec();
    }
    let table: FxMap<ExprId, ExprId> = map.iter().copied().collect();
    ctx.map_bottom_up(roots, |c, e, kids| {
        if let Some(&r) = table.get(&e) {
            return r;
        }
        c.rebuild(e, kids)
    })
}

/// Replace symbols in one expression.
pub fn subs(ctx: &mut Context, e: ExprId, map: &[(ExprId, ExprId)]) -> ExprId {
    subs_all(ctx, &[e], map)[0]
}

/// Numeric value of many expressions at once, sharing common subexpressions. `value` gives
/// each symbol's value; a symbol without one is an error naming it.
pub fn eval_many(
    ctx: &Context,
    roots: &[ExprId],
    value: &dyn Fn(SymbolId) -> Option<f64>,
) -> Result<Vec<f64>, String> {
    let order = ctx.topo_order(roots);
    let mut vals: FxMap<ExprId, f64> = FxMap::default();
    for e in order {
        let v = match ctx.node(e) {
            Node::Num(n) => n.to_f64(),
            Node::Sym(s) => match value(*s) {
                Some(v) => v,
                None => return Err(format!("no value for symbol `{}`", ctx.symbol_name(*s))),
            },
            Node::Add(a) => a.iter().map(|k| vals[k]).sum(),
            Node::Mul(a) => a.iter().map(|k| vals[k]).product(),
            Node::Pow(b, x) => {
                let bv = vals[b];
                match ctx.as_number(*x) {
                    Some(Number::Rational(n, 1)) if n.abs() < 64 => bv.powi(n as i32),
                    _ => bv.powf(vals[x]),
                }
            }
            Node::Func(f, a) => f.eval(vals[a]),
            Node::Func2(f, a, b) => f.eval(vals[a], vals[b]),
            Node::Undefined => f64::NAN,
        };
        vals.insert(e, v);
    }
    Ok(roots.iter().map(|r| vals[r]).collect())
}

/// Solve the dense system `a x = b` by Gaussian elimination with partial pivoting.
/// Returns `Err(column)` for the first column found without a usable pivot (relative tolerance
/// `1e-10` of the largest entry), i.e. the unknown the matrix does not determine.
pub fn solve_dense(a: &[Vec<f64>], b: &[f64]) -> Result<Vec<f64>, usize> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = a.to_vec();
    let mut rhs = b.to_vec();
    let scale = m
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |s, v| s.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut perm: Vec<usize> = (0..n).collect();
    for col in 0..n {
        let (piv, pv) = (col..n)
            .map(|r| (r, m[r][col].abs()))
            .fold((col, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if pv.is_nan() || pv <= 1e-10 * scale {
            return Err(col);
        }
        m.swap(col, piv);
        rhs.swap(col, piv);
        perm.swap(col, piv);
        for r in col + 1..n {
            let f = m[r][col] / m[col][col];
            if f != 0.0 {
                for c in col..n {
                    m[r][c] -= f * m[col][c];
                }
                rhs[r] -= f * rhs[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let mut s = rhs[r];
        for c in r + 1..n {
            s -= m[r][c] * x[c];
        }
        x[r] = s / m[r][r];
    }
    Ok(x)
}

/// A deterministic pseudo-random generator (SplitMix64) for reproducible random states.
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next value uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Next value uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Numeric values of the symbols of a system at one random state: coordinates, rates,
/// accelerations and `t` uniform in `[0.3, 1.3)`, parameters their value (or uniform in
/// `[0.5, 1.5)` when they have none).
pub struct StateValues(pub FxMap<SymbolId, f64>);

impl StateValues {
    pub fn get(&self, s: SymbolId) -> Option<f64> {
        self.0.get(&s).copied()
    }
}

/// A random state for `sys` (see [`StateValues`]).
pub fn random_state(
    ctx: &mut Context,
    sys: &crate::model::System,
    rng: &mut SplitMix,
) -> StateValues {
    let mut m: FxMap<SymbolId, f64> = FxMap::default();
    let t = ctx.symbol_id(ctx.time()).expect("t");
    m.insert(t, rng.uniform(0.3, 1.3));
    for &c in &sys.coordinates {
        let s = ctx.symbol_id(c).expect("coordinate");
        for k in 0..3 {
            let d = ctx.derivative_of_symbol(s, k);
            let ds = ctx.symbol_id(d).expect("derivative");
            m.insert(ds, rng.uniform(0.3, 1.3));
        }
    }
    for p in &sys.parameters {
        let s = ctx.symbol_id(p.symbol).expect("parameter");
        m.insert(s, p.value.unwrap_or_else(|| rng.uniform(0.5, 1.5)));
    }
    StateValues(m)
}

/// The expression as parser-readable text (the engine's printer).
pub fn text(ctx: &Context, e: ExprId) -> String {
    hamel_sym::print::to_text(ctx, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_chain_rules() {
        let mut c = Context::new();
        let x = c.coordinate("x");
        let a = c.symbol("a");
        let sx = c.sin(x);
        let x2 = c.powi(x, 2);
        let e = c.mul_many([a, x2, sx]); // a x^2 sin x
        let mut p = Partials::new();
        let d = p.d(&mut c, e, x);
        // numeric check against a central difference
        let f = |c: &Context, e: ExprId, xv: f64| {
            eval_many(c, &[e], &|s| match c.symbol_name(s) {
                "x" => Some(xv),
                "a" => Some(1.7),
                _ => None,
            })
            .unwrap()[0]
        };
        let h = 1e-6;
        let fd = (f(&c, e, 0.8 + h) - f(&c, e, 0.8 - h)) / (2.0 * h);
        assert!((f(&c, d, 0.8) - fd).abs() < 1e-7);
    }

    #[test]
    fn horner_grouping_and_directional_derivative_are_exact() {
        let mut c = Context::new();
        c.coordinate("x");
        c.coordinate("y");
        let e = hamel_sym::parse(
            &mut c,
            "a*x^2*y*sin(x) + b*x*y^2 + 3*x*y + a*x^2*y + c*y + 2*b*x*y^2",
        )
        .unwrap();
        let mut p = Partials::new();
        let g = group_by_state(&mut c, e, &mut p);
        let h = horner(&mut c, e);
        let x = c.lookup("x").unwrap();
        let xd = c.symbol("x'");
        let y = c.lookup("y").unwrap();
        let yd = c.symbol("y'");
        let dir = directional(&mut c, e, &[(x, xd), (y, yd)]);
        let dx = p.d(&mut c, e, x);
        let dy = p.d(&mut c, e, y);
        let a1 = c.mul(dx, xd);
        let a2 = c.mul(dy, yd);
        let chain = c.add(a1, a2);
        let vals = |c: &Context, s: SymbolId| -> Option<f64> {
            Some(match c.symbol_name(s) {
                "x" => 0.7,
                "y" => -1.3,
                "a" => 1.1,
                "b" => 0.4,
                "c" => 2.5,
                "x'" => 0.3,
                "y'" => 0.9,
                _ => return None,
            })
        };
        let r = eval_many(&c, &[e, g, h, dir, chain], &|s| vals(&c, s)).unwrap();
        for v in &r[1..3] {
            assert!((v - r[0]).abs() < 1e-12 * r[0].abs().max(1.0));
        }
        assert!((r[3] - r[4]).abs() < 1e-12 * r[4].abs().max(1.0));
        // grouping merged b*x*y^2 + 2*b*x*y^2 (already canonical) and a*x^2*y terms stay
        // apart from the sin term; Horner pulls x and y out
        assert!(c.dag_size(&[h]) <= c.dag_size(&[e]) + 4);
    }

    #[test]
    fn dense_solve_and_singular_column() {
        let a = vec![vec![2.0, 1.0], vec![1.0, 3.0]];
        let x = solve_dense(&a, &[3.0, 5.0]).unwrap();
        assert!((x[0] - 0.8).abs() < 1e-12 && (x[1] - 1.4).abs() < 1e-12);
        let s = vec![vec![1.0, 0.0], vec![0.0, 0.0]];
        assert_eq!(solve_dense(&s, &[1.0, 1.0]), Err(1));
    }
}
