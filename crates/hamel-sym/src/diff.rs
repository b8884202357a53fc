//! Symbolic differentiation: partial derivatives and the total time derivative.
//!
//! Both are forward-mode passes over the DAG: every node's derivative is computed once from
//! its children's derivatives (iteratively, children first, so 10^4-deep trees are fine) and
//! built with the canonical constructors, so results are in automatic canonical form (not
//! expanded). A [`Differentiator`] keeps its memo between calls: differentiating many
//! expressions that share subexpressions with respect to the same variable (∂/∂q_k of all
//! ∂T/∂q'_j, say) differentiates each shared node once.
//!
//! Rules: `d sin u = cos u du`, `d cos u = -sin u du`, `d tan u = du / cos(u)^2`,
//! `d exp u = exp u du`, `d ln u = du / u`, `d abs u = sign(u) du`, `d sign u = 0`,
//! `d asin u = du / sqrt(1 - u^2)`, `d acos u = -du / sqrt(1 - u^2)`, `d atan u = du / (1 + u^2)`,
//! `d sinh u = cosh u du`, `d cosh u = sinh u du`, `d tanh u = du / cosh(u)^2`,
//! `d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)`,
//! `d u^n = n u^(n-1) du` (numeric `n`), `d u^v = u^v (dv ln u + v du / u)` otherwise.
//!
//! Total time derivative: `d/dt` of a coordinate `x` of order `k` is the symbol of order
//! `k+1`, of `t` is 1, of a parameter is 0; so `dt(e) = Σ ∂e/∂s · s' + ∂e/∂t` in one pass.

use crate::expr::{Context, ExprId, Func, Func2, FxMap, Node, SymbolId, SymbolKind};

/// What a [`Differentiator`] differentiates with respect to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiffVar {
    /// Partial derivative with respect to this symbol (every other symbol held constant).
    Partial(ExprId),
    /// Total derivative with respect to time `t` (coordinates are functions of time).
    Time,
    /// Directional derivative `Σ_k ∂e/∂v_k · w_k` along the seeds `(v_k, w_k)` of
    /// [`Differentiator::directional`] (every other symbol held constant).
    Directional,
}

/// A memoising differentiator for one variable; reuse it for many expressions.
#[derive(Clone, Debug)]
pub struct Differentiator {
    var: DiffVar,
    memo: FxMap<ExprId, ExprId>,
    /// The derivative of each seed symbol ([`DiffVar::Directional`] only).
    seeds: FxMap<ExprId, ExprId>,
}

impl Differentiator {
    /// Partial derivatives with respect to the symbol `wrt`.
    ///
    /// Panics when `wrt` is not a symbol (a programmer error; [`Context::diff`] accepts any
    /// subexpression).
    pub fn partial(ctx: &Context, wrt: ExprId) -> Differentiator {
        assert!(
            ctx.symbol_id(wrt).is_some(),
            "Differentiator::partial needs a symbol"
        );
        Differentiator {
            var: DiffVar::Partial(wrt),
            memo: FxMap::default(),
            seeds: FxMap::default(),
        }
    }

    /// Total time derivatives.
    pub fn time() -> Differentiator {
        Differentiator {
            var: DiffVar::Time,
            memo: FxMap::default(),
            seeds: FxMap::default(),
        }
    }

    /// Directional derivatives `Σ_k ∂e/∂v_k · w_k` along `dirs = [(v_k, w_k)]`, all `v_k`
    /// symbols: one memoised pass instead of `k` partials. With `v = (q, t)` and `w = (q', 1)`
    /// it is the part of `de/dt` that holds the rates `q'` fixed (no `q''`).
    ///
    /// Panics when a `v_k` is not a symbol (a programmer error).
    pub fn directional(ctx: &Context, dirs: &[(ExprId, ExprId)]) -> Differentiator {
        assert!(
            dirs.iter().all(|&(v, _)| ctx.symbol_id(v).is_some()),
            "Differentiator::directional needs symbols"
        );
        Differentiator {
            var: DiffVar::Directional,
            memo: FxMap::default(),
            seeds: dirs.iter().copied().collect(),
        }
    }

    /// The variable.
    pub fn var(&self) -> DiffVar {
        self.var
    }

    /// Number of memoised nodes.
    pub fn memo_len(&self) -> usize {
        self.memo.len()
    }

    /// Derivative of `e` (memoised across calls).
    pub fn diff(&mut self, ctx: &mut Context, e: ExprId) -> ExprId {
        if let Some(&d) = self.memo.get(&e) {
            return d;
        }
        let mut stack: Vec<(ExprId, bool)> = vec![(e, false)];
        let mut kids = Vec::new();
        while let Some((x, expanded)) = stack.pop() {
            if self.memo.contains_key(&x) {
                continue;
            }
            if !expanded {
                stack.push((x, true));
                kids.clear();
                ctx.push_children(x, &mut kids);
                for &k in kids.iter().rev() {
                    if !self.memo.contains_key(&k) {
                        stack.push((k, false));
                    }
                }
                continue;
            }
            let d = self.rule(ctx, x);
            self.memo.insert(x, d);
        }
        self.memo[&e]
    }

    /// [`Differentiator::diff`], skipping every subtree that `deps` shows free of the
    /// variable (its derivative is zero): the same result, without visiting those nodes.
    pub fn diff_pruned(&mut self, ctx: &mut Context, e: ExprId, deps: &mut Dependence) -> ExprId {
        // nodes whose mask has no bit in common with `wbit` have derivative zero
        let wbit = match self.var {
            DiffVar::Partial(w) => {
                let s = ctx.symbol_id(w).expect("partial with respect to a symbol");
                if !ctx.is_time_dependent(s) {
                    // parameters are not tracked by the masks: no pruning
                    return self.diff(ctx, e);
                }
                deps.bit(ctx, s)
            }
            DiffVar::Time => u64::MAX,
            DiffVar::Directional => {
                let mut b = 0u64;
                for &v in self.seeds.keys() {
                    let s = ctx.symbol_id(v).expect("seed is a symbol");
                    if !ctx.is_time_dependent(s) {
                        return self.diff(ctx, e);
                    }
                    b |= deps.bit(ctx, s);
                }
                b
            }
        };
        if let Some(&d) = self.memo.get(&e) {
            return d;
        }
        if deps.mask(ctx, e) & wbit == 0 {
            return Context::ZERO;
        }
        let mut stack: Vec<(ExprId, bool)> = vec![(e, false)];
        let mut kids = Vec::new();
        while let Some((x, expanded)) = stack.pop() {
            if self.memo.contains_key(&x) {
                continue;
            }
            if !expanded {
                stack.push((x, true));
                kids.clear();
                ctx.push_children(x, &mut kids);
                for &k in kids.iter().rev() {
                    if self.memo.contains_key(&k) {
                        continue;
                    }
                    if deps.mask(ctx, k) & wbit == 0 {
                        self.memo.insert(k, Context::ZERO);
                        continue;
                    }
                    stack.push((k, false));
                }
                continue;
            }
            let d = self.rule(ctx, x);
            self.memo.insert(x, d);
        }
        self.memo[&e]
    }

    /// Derivatives of several expressions.
    pub fn diff_many(&mut self, ctx: &mut Context, es: &[ExprId]) -> Vec<ExprId> {
        es.iter().map(|&e| self.diff(ctx, e)).collect()
    }

    /// The derivative of node `x`, all children already differentiated.
    fn rule(&self, ctx: &mut Context, x: ExprId) -> ExprId {
        let d = |c: ExprId| self.memo[&c];
        match ctx.node(x).clone() {
            Node::Num(_) => Context::ZERO,
            Node::Undefined => Context::UNDEFINED,
            Node::Sym(s) => match self.var {
                DiffVar::Partial(w) => {
                    if x == w {
                        Context::ONE
                    } else {
                        Context::ZERO
                    }
                }
                DiffVar::Time => match ctx.symbol_info(s).kind {
                    SymbolKind::Parameter => Context::ZERO,
                    SymbolKind::Time => Context::ONE,
                    SymbolKind::Coordinate { .. } => ctx.derivative_of_symbol(s, 1),
                },
                DiffVar::Directional => self.seeds.get(&x).copied().unwrap_or(Context::ZERO),
            },
            Node::Add(ts) => {
                let ds: Vec<ExprId> = ts
                    .iter()
                    .map(|&t| d(t))
                    .filter(|&v| v != Context::ZERO)
                    .collect();
                ctx.add_many(ds)
            }
            Node::Mul(fs) => {
                let mut terms = Vec::new();
                for (i, &f) in fs.iter().enumerate() {
                    let df = d(f);
                    if df == Context::ZERO {
                        continue;
                    }
                    let mut parts: Vec<ExprId> = Vec::with_capacity(fs.len());
                    parts.extend(fs[..i].iter().copied());
                    parts.extend(fs[i + 1..].iter().copied());
                    parts.push(df);
                    terms.push(ctx.mul_many(parts));
                }
                ctx.add_many(terms)
            }
            Node::Pow(b, p) => {
                let (db, dp) = (d(b), d(p));
                if db == Context::ZERO && dp == Context::ZERO {
                    return Context::ZERO;
                }
                if ctx.as_number(p).is_some() {
                    // n b^(n-1) db
                    let pm1 = ctx.add(p, Context::MINUS_ONE);
                    let bp = ctx.pow(b, pm1);
                    return ctx.mul_many([p, bp, db]);
                }
                // b^p (dp ln b + p db / b)
                let mut inner = Vec::new();
                if dp != Context::ZERO {
                    let lnb = ctx.func(Func::Ln, b);
                    inner.push(ctx.mul(dp, lnb));
                }
                if db != Context::ZERO {
                    let binv = ctx.pow(b, Context::MINUS_ONE);
                    inner.push(ctx.mul_many([p, db, binv]));
                }
                let s = ctx.add_many(inner);
                ctx.mul(x, s)
            }
            Node::Func(f, a) => {
                let da = d(a);
                if da == Context::ZERO || f == Func::Sign {
                    return Context::ZERO;
                }
                let outer = ctx.func_derivative(f, a);
                ctx.mul(outer, da)
            }
            Node::Func2(f, a, b) => {
                let (da, db) = (d(a), d(b));
                if da == Context::ZERO && db == Context::ZERO {
                    return Context::ZERO;
                }
                let (pa, pb) = ctx.func2_partials(f, a, b);
                let ta = ctx.mul(pa, da);
                let tb = ctx.mul(pb, db);
                ctx.add(ta, tb)
            }
        }
    }
}

/// Which time-dependent symbols (coordinates, their derivatives, `t`) each node contains, as
/// a bit mask per node (memoised): a subtree without the variable of a derivative is skipped.
/// The first 63 such symbols met get a bit of their own; later ones share the all-ones mask,
/// which only disables the skipping. Parameters are not tracked. `Undefined` counts as
/// containing everything (so its derivative stays undefined).
#[derive(Clone, Debug, Default)]
pub struct Dependence {
    masks: FxMap<ExprId, u64>,
    bits: FxMap<SymbolId, u64>,
}

impl Dependence {
    pub fn new() -> Dependence {
        Dependence::default()
    }

    /// The bit of symbol `s` (0 for a parameter).
    pub fn bit(&mut self, ctx: &Context, s: SymbolId) -> u64 {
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
                Node::Num(_) => {
                    self.masks.insert(x, 0);
                    continue;
                }
                Node::Undefined => {
                    self.masks.insert(x, u64::MAX);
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

    /// Whether `e` contains a coordinate, a coordinate derivative or `t`.
    pub fn is_time_dependent(&mut self, ctx: &Context, e: ExprId) -> bool {
        self.mask(ctx, e) != 0
    }
}

/// Differentiators for several variables, created on demand and kept (mechanics: ∂/∂q_k of
/// every ∂T/∂q'_j reuses one memo per `q_k`). Subtrees free of a coordinate-like variable
/// are skipped ([`Dependence`]): this is the derivative cache every derivation method uses.
#[derive(Clone, Debug, Default)]
pub struct DiffCache {
    partial: FxMap<ExprId, Differentiator>,
    time: Option<Differentiator>,
    deps: Dependence,
}

impl DiffCache {
    pub fn new() -> DiffCache {
        DiffCache::default()
    }

    /// `∂e/∂wrt` for a symbol `wrt` (any subexpression falls back to [`Context::diff`],
    /// uncached).
    pub fn diff(&mut self, ctx: &mut Context, e: ExprId, wrt: ExprId) -> ExprId {
        if ctx.symbol_id(wrt).is_none() {
            return ctx.diff(e, wrt);
        }
        self.partial
            .entry(wrt)
            .or_insert_with(|| Differentiator::partial(ctx, wrt))
            .diff_pruned(ctx, e, &mut self.deps)
    }

    /// `d e / dt`.
    pub fn dt(&mut self, ctx: &mut Context, e: ExprId) -> ExprId {
        self.time
            .get_or_insert_with(Differentiator::time)
            .diff_pruned(ctx, e, &mut self.deps)
    }

    /// The directional derivative `Σ_k ∂e/∂v_k · w_k` with a differentiator made by
    /// [`Differentiator::directional`] (kept by the caller: one per direction), skipping the
    /// subtrees this cache's [`Dependence`] shows free of every `v_k`.
    pub fn along(&mut self, ctx: &mut Context, dir: &mut Differentiator, e: ExprId) -> ExprId {
        dir.diff_pruned(ctx, e, &mut self.deps)
    }

    /// The dependence masks (which time-dependent symbols each node contains).
    pub fn dependence(&mut self) -> &mut Dependence {
        &mut self.deps
    }
}

impl Context {
    /// `f'(a)`, the derivative of the function at `a` (so `d f(u) = f'(u) du`; the rules of
    /// the module docs). `sign' = 0` (almost everywhere), `abs' = sign`.
    pub fn func_derivative(&mut self, f: Func, a: ExprId) -> ExprId {
        match f {
            Func::Sin => self.cos(a),
            Func::Cos => {
                let s = self.sin(a);
                self.neg(s)
            }
            Func::Tan => {
                let c = self.cos(a);
                self.powi(c, -2)
            }
            Func::Exp => self.func(Func::Exp, a),
            Func::Ln => self.pow(a, Context::MINUS_ONE),
            Func::Abs => self.func(Func::Sign, a),
            Func::Sign => Context::ZERO,
            Func::Asin | Func::Acos => {
                // ±(1 - u^2)^(-1/2)
                let a2 = self.powi(a, 2);
                let m = self.sub(Context::ONE, a2);
                let h = self.rational(-1, 2);
                let r = self.pow(m, h);
                if f == Func::Acos {
                    self.neg(r)
                } else {
                    r
                }
            }
            Func::Atan => {
                let a2 = self.powi(a, 2);
                let s = self.add(Context::ONE, a2);
                self.pow(s, Context::MINUS_ONE)
            }
            Func::Sinh => self.func(Func::Cosh, a),
            Func::Cosh => self.func(Func::Sinh, a),
            Func::Tanh => {
                let c = self.func(Func::Cosh, a);
                self.powi(c, -2)
            }
        }
    }

    /// The partial derivatives `(∂f/∂a, ∂f/∂b)` of a function of two arguments at `(a, b)`:
    /// for `atan2(y, x)`, `(x, -y) / (x^2 + y^2)`.
    pub fn func2_partials(&mut self, f: Func2, a: ExprId, b: ExprId) -> (ExprId, ExprId) {
        match f {
            Func2::Atan2 => {
                let (y, x) = (a, b);
                let x2 = self.powi(x, 2);
                let y2 = self.powi(y, 2);
                let s = self.add(x2, y2);
                let inv = self.pow(s, Context::MINUS_ONE);
                let dy = self.mul(x, inv);
                let my = self.neg(y);
                let dx = self.mul(my, inv);
                (dy, dx)
            }
        }
    }

    /// Partial derivative `∂e/∂wrt`. `wrt` is normally a symbol (a parameter, a coordinate, a
    /// coordinate's derivative such as `x'`, or `t` held explicit); any other subexpression
    /// (`sin(theta)`, `x*y`) is treated as an independent variable: its occurrences in `e`
    /// (as found by [`Context::subs`]) are replaced by a fresh symbol, differentiated, and
    /// substituted back.
    pub fn diff(&mut self, e: ExprId, wrt: ExprId) -> ExprId {
        if self.symbol_id(wrt).is_some() {
            let mut d = Differentiator::partial(self, wrt);
            return d.diff(self, e);
        }
        if self.as_number(wrt).is_some() || wrt == Context::UNDEFINED {
            // a derivative with respect to a constant is meaningless
            return Context::UNDEFINED;
        }
        let fresh = self.scratch_symbol("diffvar", 0);
        let e2 = self.subs(e, &[(wrt, fresh)]);
        let mut d = Differentiator::partial(self, fresh);
        let de = d.diff(self, e2);
        self.subs(de, &[(fresh, wrt)])
    }

    /// Total time derivative `de/dt` (coordinates `x` → `x'`, `x'` → `x''`, `t` → 1).
    pub fn dt(&mut self, e: ExprId) -> ExprId {
        let mut d = Differentiator::time();
        d.diff(self, e)
    }

    /// `∂^n e / ∂wrt^n`.
    pub fn diff_n(&mut self, e: ExprId, wrt: ExprId, n: u32) -> ExprId {
        let mut r = e;
        for _ in 0..n {
            r = self.diff(r, wrt);
        }
        r
    }

    /// The scratch parameter `#{hint}{index}` used inside one pass (created on first use,
    /// then reused: passes substitute it back before returning, so results never contain it;
    /// `#` names cannot be written in the parser's syntax, so they cannot clash with user
    /// symbols).
    pub fn scratch_symbol(&mut self, hint: &str, index: usize) -> ExprId {
        let name = format!("#{hint}{index}");
        match self.lookup(&name) {
            Some(e) => e,
            None => self.symbol(&name),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basic_rules() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let s = c.sin(x);
        let s2 = c.powi(s, 2);
        let d = c.diff(s2, x);
        let co = c.cos(x);
        let expect = c.mul_many([Context::TWO, s, co]);
        assert_eq!(d, expect);
        let l = c.func(Func::Ln, x);
        assert_eq!(c.diff(l, x), c.pow(x, Context::MINUS_ONE));
        // x^x
        let xx = c.pow(x, x);
        let d = c.diff(xx, x);
        let lx = c.func(Func::Ln, x);
        let one_plus = c.add(Context::ONE, lx);
        assert_eq!(d, c.mul(xx, one_plus));
    }

    #[test]
    fn dt_of_kinetic_energy() {
        let mut c = Context::new();
        let r = c.coordinate("r");
        let th = c.coordinate("theta");
        let m = c.symbol("m");
        let rd = c.symbol("r'");
        let thd = c.symbol("theta'");
        let rdd = c.symbol("r''");
        let thdd = c.symbol("theta''");
        let _ = (r, th);
        let rd2 = c.powi(rd, 2);
        let r2 = c.powi(r, 2);
        let thd2 = c.powi(thd, 2);
        let a = c.mul(r2, thd2);
        let s = c.add(rd2, a);
        let t = c.mul_many([Context::HALF, m, s]);
        let d = c.dt(t);
        let e1 = c.mul_many([m, rd, rdd]);
        let e2 = c.mul_many([m, r, rd, thd2]);
        let e3 = c.mul_many([m, r2, thd, thdd]);
        let expect = c.add_many([e1, e2, e3]);
        let de = c.expand(d);
        assert_eq!(de, expect);
    }

    #[test]
    fn deep_tree_does_not_overflow() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let mut e = x;
        for _ in 0..20000 {
            let s = c.sin(e);
            e = c.add(s, x);
        }
        let d = c.diff(e, x);
        assert!(c.dag_size(&[d]) > 20000);
    }

    #[test]
    fn cache_and_directional_equal_the_plain_derivatives() {
        // the pruned cache gives the very same nodes as the unpruned derivative; the
        // directional derivative equals the chain of partials; with more than 63
        // time-dependent symbols (shared masks) too
        for extra in [0usize, 70] {
            let mut c = Context::new();
            let x = c.coordinate("x");
            let y = c.coordinate("y");
            let xd = c.symbol("x'");
            let yd = c.symbol("y'");
            let a = c.symbol("a");
            let t = c.time();
            let mut es =
                vec![
                    crate::parse(&mut c, "a*x^2*y*sin(x*t) + exp(y)*x'^2 + tan(x)*y' + a^y")
                        .unwrap(),
                ];
            let mut sum = Vec::new();
            for i in 0..extra {
                let z = c.coordinate(&format!("z{i}"));
                sum.push(c.mul(z, x));
            }
            let s = c.add_many(sum);
            es.push(c.add(s, es[0]));
            let mut cache = DiffCache::new();
            for &e in &es {
                for v in [x, y, xd, yd, a, t] {
                    assert_eq!(cache.diff(&mut c, e, v), c.diff(e, v));
                }
                assert_eq!(cache.dt(&mut c, e), c.dt(e));
                let mut dir =
                    Differentiator::directional(&c, &[(x, xd), (y, yd), (t, Context::ONE)]);
                let along = cache.along(&mut c, &mut dir, e);
                let (dx, dy, dtt) = (c.diff(e, x), c.diff(e, y), c.diff(e, t));
                let (m1, m2) = (c.mul(dx, xd), c.mul(dy, yd));
                let chain = c.add_many([m1, m2, dtt]);
                let v = |c: &Context, e: ExprId| {
                    c.eval(e, &|s| Some(0.3 + 0.1 * s.index() as f64)).unwrap()
                };
                let (va, vc) = (v(&c, along), v(&c, chain));
                assert!((va - vc).abs() < 1e-12 * vc.abs().max(1.0), "{va} vs {vc}");
            }
            assert!(cache.dependence().is_time_dependent(&c, es[0]));
            assert!(!cache.dependence().is_time_dependent(&c, a));
        }
    }

    #[test]
    fn diff_wrt_subexpression() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let s = c.sin(x);
        let s3 = c.powi(s, 3);
        let d = c.diff(s3, s);
        let three = c.int(3);
        let s2 = c.powi(s, 2);
        assert_eq!(d, c.mul(three, s2));
    }
}
