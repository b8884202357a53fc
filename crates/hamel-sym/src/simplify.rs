//! Expansion, trigonometric normal form, rational normal form, collection and `simplify`.
//!
//! All passes are iterative and memoised over the DAG (`Context::map_bottom_up` or a
//! topological order), so 10^4-deep trees do not overflow the stack and a shared node is
//! processed once. Sums are built with `add_many` (hash-based collection), so expanding into
//! 10^6 terms costs time linear in the number of generated terms.
//!
//! ## The trigonometric normal form
//!
//! [`Context::trig_normal`] expands completely (products over sums, positive integer powers
//! of sums, also inside function arguments), rewrites `tan u = sin u / cos u`, and replaces
//! every `sin(u)^k` with `k ≥ 2` by `sin(u)^(k mod 2) (1 − cos(u)^2)^(k div 2)`. For
//! polynomials (and Laurent polynomials in `cos`) in `sin(u_i)`, `cos(u_i)` of algebraically
//! independent arguments `u_i` and any other atoms this is a canonical form: two such
//! expressions are equal iff their normal forms are the same `ExprId`. It decides
//! `sin² + cos² = 1`, `det R = 1`, `RᵀR = I` for rotation matrices built from independent
//! angles. The hyperbolic functions are treated alike: `tanh u = sinh u / cosh u` and
//! `sinh(u)^k` reduced with `sinh² = cosh² − 1` (so `cosh² − sinh² = 1` is decided); the
//! inverse functions and `atan2` are opaque atoms (their arguments are normalised). It does **not** know angle-addition or multiple-angle formulas (`sin(2x)` and
//! `2 sin x cos x` are different atoms), `exp`/`ln` rules, or `sqrt(x^2) = |x|`.
//!
//! [`Context::together`] brings an expression over a common denominator (products of powers
//! of atoms and of normalised sums) with the numerator in trigonometric normal form.
//! [`Context::equivalent`] tests whether the numerator of `a − b` is zero: it never answers
//! `true` wrongly (up to float rounding in float constants); it may answer `false` for
//! equal expressions outside the class above.
//!
//! ## What `simplify` guarantees
//!
//! [`Context::simplify`] returns an expression equal to its input (as a function, away from
//! removable singularities cancelled by the canonical constructors, like `x/x = 1`) and:
//!
//! - it is `0` whenever `equivalent(e, 0)` (identities simplify to zero), and a number `c`
//!   whenever `e` has no sums in denominators and `equivalent(e, c)` (the normal form of such
//!   an `e` is then `c` itself);
//! - the form it starts from is the smallest (in `dag_size`) of the normal forms it tried
//!   (sin-reduced, cos-reduced, each expanded and over a common denominator), or the input
//!   when the input was strictly smaller than all of those (so `(x + y)^10` stays as it is);
//! - a readability pass then groups terms by their time-dependent factors with the constant
//!   coefficients summed (`k x − m Ω² x` reads `(k − m Ω²) x`), takes factors common to a
//!   coefficient out (`g l m0 + g l m1 -> g l (m0 + m1)`), and writes `sin(u)^a cos(u)^−b` as
//!   `tan(u)^min(a,b) …`; this pass changes the form only, never the value.
//!
//! It does not guarantee a unique result for equal inputs (use [`Context::trig_normal`] or
//! [`Context::equivalent`] for decisions), polynomial gcd cancellation of non-identical
//! factors (`(x² − 1)/(x − 1)` stays a quotient), nor factorisation.

use crate::expr::{Context, ExprId, Func, FxMap, Node};
use crate::number::Number;

/// Which trigonometric square to eliminate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrigReduce {
    /// Plain expansion, no trigonometric rewriting.
    None,
    /// `sin(u)^2 -> 1 - cos(u)^2` (the canonical choice).
    SinToCos,
    /// `cos(u)^2 -> 1 - sin(u)^2`.
    CosToSin,
}

/// Largest positive integer power of a sum that expansion multiplies out.
const MAX_EXPAND_POWER: i128 = 4096;

/// The expansion engine, parametrised by the trigonometric reduction.
struct Normalizer {
    trig: TrigReduce,
    /// rewrite `tan u` as `sin u / cos u`
    tan: bool,
    reduce_memo: FxMap<ExprId, ExprId>,
}

impl Normalizer {
    fn new(trig: TrigReduce, tan: bool) -> Normalizer {
        Normalizer {
            trig,
            tan,
            reduce_memo: FxMap::default(),
        }
    }

    /// Normal form of several roots.
    fn run(&mut self, ctx: &mut Context, roots: &[ExprId]) -> Vec<ExprId> {
        ctx.map_bottom_up(roots, |ctx, e, cs| self.node(ctx, e, cs))
    }

    /// Normal form of a node whose children are in normal form.
    fn node(&mut self, ctx: &mut Context, e: ExprId, cs: &[ExprId]) -> ExprId {
        match ctx.node(e).clone() {
            Node::Num(_) | Node::Sym(_) | Node::Undefined => e,
            Node::Add(ts) => {
                if *ts == *cs {
                    e
                } else {
                    ctx.add_many(cs.iter().copied())
                }
            }
            Node::Mul(fs) => {
                let m = if *fs == *cs {
                    e
                } else {
                    ctx.mul_many(cs.iter().copied())
                };
                self.expand_factors(ctx, m)
            }
            Node::Pow(b, x) => {
                let p = if [b, x] == cs[..2] {
                    e
                } else {
                    ctx.pow(cs[0], cs[1])
                };
                self.expand_factors(ctx, p)
            }
            Node::Func(Func::Tan, _) if self.tan => {
                self.quotient_form(ctx, Func::Sin, Func::Cos, cs[0])
            }
            Node::Func(Func::Tanh, _) if self.tan => {
                self.quotient_form(ctx, Func::Sinh, Func::Cosh, cs[0])
            }
            Node::Func(f, _) => {
                let r = ctx.func(f, cs[0]);
                // the canonical constructor may turn `sin(-u)` into `-sin(u)`: still a monomial
                self.reduce(ctx, r)
            }
            Node::Func2(f, ..) => {
                // an atom (its arguments are normal): `atan2(-y, x)` may become `-atan2(y, x)`
                let r = ctx.func2(f, cs[0], cs[1]);
                self.reduce(ctx, r)
            }
        }
    }

    /// `tan u = sin u / cos u`, `tanh u = sinh u / cosh u`.
    fn quotient_form(&mut self, ctx: &mut Context, num: Func, den: Func, a: ExprId) -> ExprId {
        let s = ctx.func(num, a);
        let c = ctx.func(den, a);
        let ci = ctx.pow(c, Context::MINUS_ONE);
        let r = ctx.mul(s, ci);
        self.reduce(ctx, r)
    }

    /// Fully expand a canonical product/power of normal forms (a sum is returned as is: its
    /// terms are already normal).
    fn expand_factors(&mut self, ctx: &mut Context, x: ExprId) -> ExprId {
        if let Node::Add(_) = ctx.node(x) {
            return x;
        }
        let expandable = |ctx: &Context, f: ExprId| match ctx.node(f) {
            Node::Add(_) => true,
            Node::Pow(b, p) => {
                matches!(ctx.node(*b), Node::Add(_))
                    && ctx
                        .as_number(*p)
                        .and_then(|n| n.as_integer())
                        .is_some_and(|k| (1..=MAX_EXPAND_POWER).contains(&k))
            }
            _ => false,
        };
        let plain = match ctx.node(x) {
            Node::Mul(fs) => !fs.iter().any(|&f| expandable(ctx, f)),
            _ => !expandable(ctx, x),
        };
        if plain {
            return self.reduce(ctx, x);
        }
        let (coeff, rest) = ctx.split_coeff(x);
        let mut monos = Vec::new();
        let mut sums: Vec<ExprId> = Vec::new();
        for f in ctx.factors(rest) {
            match ctx.node(f).clone() {
                Node::Add(_) => sums.push(f),
                Node::Pow(b, p) if matches!(ctx.node(b), Node::Add(_)) => {
                    match ctx.as_number(p).and_then(|n| n.as_integer()) {
                        Some(k) if (1..=MAX_EXPAND_POWER).contains(&k) => {
                            let s = self.pow_expand(ctx, b, k);
                            sums.push(s);
                        }
                        _ => monos.push(f),
                    }
                }
                _ => monos.push(f),
            }
        }
        let c = ctx.number(coeff);
        monos.push(c);
        let mono = ctx.mul_many(monos);
        let mono = self.reduce(ctx, mono);
        if sums.is_empty() {
            return mono;
        }
        let mut acc = ctx.terms(mono);
        let last = sums.len() - 1;
        for (i, s) in sums.into_iter().enumerate() {
            let ts = ctx.terms(s);
            let p = self.product(ctx, &acc, &ts);
            if i == last {
                return p;
            }
            acc = ctx.terms(p);
        }
        unreachable!("the loop returns at the last sum")
    }

    /// `b^k` expanded, for a normal-form sum `b`.
    fn pow_expand(&mut self, ctx: &mut Context, b: ExprId, k: i128) -> ExprId {
        let bt = ctx.terms(b);
        let mut acc = b;
        for _ in 1..k {
            let at = ctx.terms(acc);
            acc = self.product(ctx, &at, &bt);
        }
        acc
    }

    /// Expanded, reduced, collected product of two lists of terms.
    fn product(&mut self, ctx: &mut Context, a: &[ExprId], b: &[ExprId]) -> ExprId {
        let mut out = Vec::with_capacity(a.len() * b.len());
        for &x in a {
            for &y in b {
                let p = ctx.mul(x, y);
                let r = self.reduce(ctx, p);
                match ctx.node(r) {
                    Node::Add(ts) => out.extend_from_slice(ts),
                    _ => out.push(r),
                }
            }
        }
        ctx.add_many(out)
    }

    /// Trigonometric reduction of one monomial (returns a sum or a monomial). The hyperbolic
    /// squares are reduced alongside: `sinh² = cosh² − 1` with `SinToCos`, `cosh² = 1 + sinh²`
    /// with `CosToSin` (so `cosh² − sinh² = 1` is decided too).
    fn reduce(&mut self, ctx: &mut Context, t: ExprId) -> ExprId {
        // (function to eliminate, the other one, `f² = c0 + c2 other²`)
        let rules: [(Func, Func, i128, i128); 2] = match self.trig {
            TrigReduce::None => return t,
            TrigReduce::SinToCos => [
                (Func::Sin, Func::Cos, 1, -1),
                (Func::Sinh, Func::Cosh, -1, 1),
            ],
            TrigReduce::CosToSin => [
                (Func::Cos, Func::Sin, 1, -1),
                (Func::Cosh, Func::Sinh, 1, 1),
            ],
        };
        if let Some(&r) = self.reduce_memo.get(&t) {
            return r;
        }
        let mut keep = Vec::new();
        // (argument, the power's base, exponent, rule)
        let mut reps: Vec<(ExprId, ExprId, i128, usize)> = Vec::new();
        for f in ctx.factors(t) {
            if let Node::Pow(b, p) = ctx.node(f) {
                if let Node::Func(g, u) = ctx.node(*b) {
                    if let Some(ri) = rules.iter().position(|r| r.0 == *g) {
                        if let Some(k) = ctx.as_number(*p).and_then(|n| n.as_integer()) {
                            if k >= 2 {
                                reps.push((*u, *b, k, ri));
                                continue;
                            }
                        }
                    }
                }
            }
            keep.push(f);
        }
        if reps.is_empty() {
            self.reduce_memo.insert(t, t);
            return t;
        }
        let base = ctx.mul_many(keep);
        let mut acc = vec![base];
        for (u, b, k, ri) in reps {
            let (_, other, c0, c2) = rules[ri];
            if k % 2 == 1 {
                for a in acc.iter_mut() {
                    *a = ctx.mul(*a, b);
                }
            }
            let m = k / 2;
            let o = ctx.func(other, u);
            // (c0 + c2 o^2)^m = Σ_j C(m, j) c0^(m-j) c2^j o^(2j), with c0, c2 = ±1
            let mut binom = Vec::with_capacity(m as usize + 1);
            let mut c = Number::ONE;
            for j in 0..=m {
                let negative = (c0 < 0 && (m - j) % 2 == 1) != (c2 < 0 && j % 2 == 1);
                let sign = if negative { c.neg() } else { c };
                let oj = ctx.powi(o, (2 * j) as i64);
                binom.push(ctx.scale(sign, oj));
                c = c
                    .mul(Number::int(m - j))
                    .div(Number::int(j + 1))
                    .unwrap_or(c);
            }
            let mut next = Vec::with_capacity(acc.len() * binom.len());
            for &a in &acc {
                for &bt in &binom {
                    next.push(ctx.mul(a, bt));
                }
            }
            acc = next;
        }
        let r = ctx.add_many(acc);
        self.reduce_memo.insert(t, r);
        r
    }
}

/// `(numerator, denominator)` with the denominator's numeric coefficient moved up.
fn rat(ctx: &mut Context, num: ExprId, den: ExprId) -> (ExprId, ExprId) {
    let (c, rest) = ctx.split_coeff(den);
    if c.is_one() && c.is_exact() {
        return (num, rest);
    }
    match c.recip() {
        Some(r) => (ctx.scale(r, num), rest),
        None => (Context::UNDEFINED, Context::ONE),
    }
}

fn combine(ctx: &mut Context, num: ExprId, den: ExprId) -> ExprId {
    if den == Context::ONE {
        return num;
    }
    let di = ctx.pow(den, Context::MINUS_ONE);
    ctx.mul(num, di)
}

impl Normalizer {
    /// Rational normal form: `(numerator, denominator)` for every node, bottom-up.
    fn together(&mut self, ctx: &mut Context, e: ExprId) -> (ExprId, ExprId) {
        let order = ctx.topo_order(&[e]);
        let mut memo: FxMap<ExprId, (ExprId, ExprId)> = FxMap::default();
        for x in order {
            let r = match ctx.node(x).clone() {
                Node::Num(_) | Node::Sym(_) | Node::Undefined => (x, Context::ONE),
                Node::Func(f, a) => {
                    let (n, d) = memo[&a];
                    let arg = combine(ctx, n, d);
                    if f == Func::Tan && self.tan {
                        let s = ctx.sin(arg);
                        let c = ctx.cos(arg);
                        (s, c)
                    } else if f == Func::Tanh && self.tan {
                        let s = ctx.func(Func::Sinh, arg);
                        let c = ctx.func(Func::Cosh, arg);
                        (s, c)
                    } else {
                        let v = ctx.func(f, arg);
                        let v = self.reduce(ctx, v);
                        (v, Context::ONE)
                    }
                }
                Node::Func2(f, a, b) => {
                    let (an, ad) = memo[&a];
                    let (bn, bd) = memo[&b];
                    let a = combine(ctx, an, ad);
                    let b = combine(ctx, bn, bd);
                    let v = ctx.func2(f, a, b);
                    let v = self.reduce(ctx, v);
                    (v, Context::ONE)
                }
                Node::Mul(fs) => {
                    let nums: Vec<ExprId> = fs.iter().map(|f| memo[f].0).collect();
                    let dens: Vec<ExprId> = fs.iter().map(|f| memo[f].1).collect();
                    let n = ctx.mul_many(nums);
                    let n = self.expand_factors(ctx, n);
                    let d = ctx.mul_many(dens);
                    rat(ctx, n, d)
                }
                Node::Add(ts) => {
                    let parts: Vec<(ExprId, ExprId)> = ts.iter().map(|t| memo[t]).collect();
                    // lcm of the denominators: largest numeric exponent of every base
                    let mut order: Vec<ExprId> = Vec::new();
                    let mut maxe: FxMap<ExprId, Number> = FxMap::default();
                    for &(_, d) in &parts {
                        for f in ctx.factors(d) {
                            let (b, p) = ctx.split_pow(f);
                            let (b, p) = match ctx.as_number(p) {
                                Some(n) => (b, n),
                                None => (f, Number::ONE),
                            };
                            match maxe.get_mut(&b) {
                                Some(m) => {
                                    if p.total_cmp(*m).is_gt() {
                                        *m = p;
                                    }
                                }
                                None => {
                                    maxe.insert(b, p);
                                    order.push(b);
                                }
                            }
                        }
                    }
                    let lcm_fs: Vec<ExprId> = order
                        .iter()
                        .filter(|&&b| b != Context::ONE)
                        .map(|&b| {
                            let p = ctx.number(maxe[&b]);
                            ctx.pow(b, p)
                        })
                        .collect();
                    let den = ctx.mul_many(lcm_fs);
                    let mut terms = Vec::with_capacity(parts.len());
                    for (n, d) in parts {
                        let t = if d == den {
                            n
                        } else {
                            let di = ctx.pow(d, Context::MINUS_ONE);
                            let cof = ctx.mul(den, di);
                            let m = ctx.mul(n, cof);
                            self.expand_factors(ctx, m)
                        };
                        match ctx.node(t) {
                            Node::Add(ts) => terms.extend_from_slice(ts),
                            _ => terms.push(t),
                        }
                    }
                    let n = ctx.add_many(terms);
                    (n, den)
                }
                Node::Pow(b, p) => {
                    let (bn, bd) = memo[&b];
                    let pn = ctx.as_number(p);
                    match pn {
                        Some(Number::Rational(k, 1)) if k != 0 && k.abs() <= MAX_EXPAND_POWER => {
                            let (top, bottom) = if k > 0 { (bn, bd) } else { (bd, bn) };
                            let kk = ctx.number(Number::int(k.abs()));
                            let t = ctx.pow(top, kk);
                            let t = self.expand_factors(ctx, t);
                            let u = ctx.pow(bottom, kk);
                            rat(ctx, t, u)
                        }
                        Some(n) if n.is_negative() => {
                            let base = combine(ctx, bn, bd);
                            let pos = ctx.number(n.neg());
                            let v = ctx.pow(base, pos);
                            rat(ctx, Context::ONE, v)
                        }
                        _ => {
                            let base = combine(ctx, bn, bd);
                            let (en, ed) = memo[&p];
                            let ex = combine(ctx, en, ed);
                            let v = ctx.pow(base, ex);
                            let v = self.reduce(ctx, v);
                            (v, Context::ONE)
                        }
                    }
                }
            };
            memo.insert(x, r);
        }
        memo[&e]
    }
}

/// Memoised "does this node contain a time-dependent symbol" for everything under `root`.
fn time_dependence(ctx: &Context, root: ExprId) -> FxMap<ExprId, bool> {
    depends_on(ctx, root, |s| ctx.is_time_dependent(s))
}

/// Memoised "does this node contain a symbol satisfying `pred`" for everything under `root`.
fn depends_on(
    ctx: &Context,
    root: ExprId,
    pred: impl Fn(crate::expr::SymbolId) -> bool,
) -> FxMap<ExprId, bool> {
    let mut m: FxMap<ExprId, bool> = FxMap::default();
    let mut kids = Vec::new();
    for x in ctx.topo_order(&[root]) {
        let v = match ctx.node(x) {
            Node::Sym(s) => pred(*s),
            _ => {
                kids.clear();
                ctx.push_children(x, &mut kids);
                kids.iter().any(|k| m[k])
            }
        };
        m.insert(x, v);
    }
    m
}

impl Context {
    /// Expand products over sums and positive integer powers of sums (up to the 4096th),
    /// everywhere, including inside function arguments and non-integer powers.
    pub fn expand(&mut self, e: ExprId) -> ExprId {
        Normalizer::new(TrigReduce::None, false).run(self, &[e])[0]
    }

    /// [`Context::expand`] of several roots sharing one memo.
    pub fn expand_many(&mut self, es: &[ExprId]) -> Vec<ExprId> {
        Normalizer::new(TrigReduce::None, false).run(self, es)
    }

    /// The canonical trigonometric normal form (`tan -> sin/cos`, expanded, every
    /// `sin(u)^k`, `k ≥ 2`, reduced with `sin² = 1 − cos²`); see the module docs.
    pub fn trig_normal(&mut self, e: ExprId) -> ExprId {
        Normalizer::new(TrigReduce::SinToCos, true).run(self, &[e])[0]
    }

    /// Expanded normal form with a chosen trigonometric reduction (`tan` is rewritten as
    /// `sin/cos` unless the reduction is `None`).
    pub fn normal_form(&mut self, e: ExprId, reduce: TrigReduce) -> ExprId {
        let tan = reduce != TrigReduce::None;
        Normalizer::new(reduce, tan).run(self, &[e])[0]
    }

    /// Trigonometric simplification: the smaller of the sin-reduced and cos-reduced normal
    /// forms, with `sin(u)/cos(u)` written `tan(u)`.
    pub fn trigsimp(&mut self, e: ExprId) -> ExprId {
        let a = self.normal_form(e, TrigReduce::SinToCos);
        let a = self.tan_recombine(a);
        let b = self.normal_form(e, TrigReduce::CosToSin);
        let b = self.tan_recombine(b);
        if self.dag_size(&[b]) < self.dag_size(&[a]) {
            b
        } else {
            a
        }
    }

    /// `(numerator, denominator)`: the expression over a common denominator, numerator in
    /// trigonometric normal form, denominator a product of powers of atoms and normal-form
    /// sums (no gcd cancellation beyond identical factors).
    pub fn numer_denom(&mut self, e: ExprId) -> (ExprId, ExprId) {
        Normalizer::new(TrigReduce::SinToCos, true).together(self, e)
    }

    /// `numerator / denominator` of [`Context::numer_denom`].
    pub fn together(&mut self, e: ExprId) -> ExprId {
        let (n, d) = self.numer_denom(e);
        combine(self, n, d)
    }

    /// Whether `a` and `b` are equal: the numerator of `a − b` over a common denominator is
    /// zero in the trigonometric normal form. `false` when either contains `Undefined`.
    pub fn equivalent(&mut self, a: ExprId, b: ExprId) -> bool {
        if a == b {
            return a != Context::UNDEFINED;
        }
        let d = self.sub(a, b);
        if d == Context::UNDEFINED {
            return false;
        }
        if d == Context::ZERO {
            return true;
        }
        let (n, _) = self.numer_denom(d);
        self.is_zero(n)
    }

    /// A readable simplified form; see the module docs for what it guarantees.
    pub fn simplify(&mut self, e: ExprId) -> ExprId {
        if self.as_number(e).is_some() || self.symbol_id(e).is_some() {
            return e;
        }
        let mut cands: Vec<ExprId> = Vec::new();
        let mut has_den = false;
        for mode in [TrigReduce::SinToCos, TrigReduce::CosToSin] {
            let mut nz = Normalizer::new(mode, true);
            let (n, d) = nz.together(self, e);
            if n == Context::ZERO {
                return Context::ZERO;
            }
            if n == Context::UNDEFINED {
                return Context::UNDEFINED;
            }
            if d != Context::ONE {
                has_den = true;
                let rn = self.readable(n);
                cands.push(combine(self, rn, d));
            } else {
                cands.push(n);
            }
        }
        if has_den {
            for mode in [TrigReduce::SinToCos, TrigReduce::CosToSin] {
                let f = Normalizer::new(mode, true).run(self, &[e])[0];
                cands.push(f);
            }
        }
        for c in cands.iter_mut() {
            *c = self.tan_recombine(*c);
        }
        let mut best = cands[0];
        let mut best_size = self.dag_size(&[best]);
        for &c in &cands[1..] {
            let s = self.dag_size(&[c]);
            if s < best_size {
                best = c;
                best_size = s;
            }
        }
        if self.dag_size(&[e]) < best_size {
            best = e;
        }
        let r = if best == e {
            self.tan_recombine(e)
        } else {
            best
        };
        self.readable(r)
    }

    /// Group the terms of a sum by their time-dependent factors (constant coefficients
    /// summed): `k*x - m*Omega^2*x + m*x''` -> `(k - m*Omega^2)*x + m*x''`.
    fn readable(&mut self, e: ExprId) -> ExprId {
        let Node::Add(ts) = self.node(e).clone() else {
            return e;
        };
        let dep = time_dependence(self, e);
        let mut order: Vec<ExprId> = Vec::new();
        let mut groups: FxMap<ExprId, Vec<ExprId>> = FxMap::default();
        for &t in ts.iter() {
            let (c, r) = self.split_coeff(t);
            let mut td = Vec::new();
            let mut cst = Vec::new();
            for f in self.factors(r) {
                if dep.get(&f).copied().unwrap_or(false) {
                    td.push(f);
                } else {
                    cst.push(f);
                }
            }
            let key = self.mul_many(td);
            let k = self.mul_many(cst);
            let k = self.scale(c, k);
            match groups.get_mut(&key) {
                Some(v) => v.push(k),
                None => {
                    groups.insert(key, vec![k]);
                    order.push(key);
                }
            }
        }
        if order.len() == ts.len() {
            return e;
        }
        let mut out = Vec::with_capacity(order.len());
        for key in order {
            let parts = groups.remove(&key).expect("group exists");
            let coeff = self.add_many(parts);
            // `-(m1 + m2)*x` rather than `(-m1 - m2)*x` (the sign stays outside the sum only
            // as a factor of a product, so only when there is a time-dependent part)
            let negative = key != Context::ONE
                && matches!(self.node(coeff), Node::Add(_))
                && self
                    .terms(coeff)
                    .into_iter()
                    .all(|t| self.split_coeff(t).0.is_negative());
            if negative {
                let pos = self.neg(coeff);
                let pos = self.factor_common(pos);
                out.push(self.mul_many([Context::MINUS_ONE, pos, key]));
            } else {
                let coeff = self.factor_common(coeff);
                out.push(self.mul(coeff, key));
            }
        }
        self.add_many(out)
    }

    /// Take the factors common to every term of a sum out: `g*l*m0 + g*l*m1 -> g*l*(m0 + m1)`
    /// (symbolic factors with numeric exponents of one sign, smallest power; numeric
    /// coefficients stay inside, since the canonical form distributes them again).
    pub fn factor_common(&mut self, s: ExprId) -> ExprId {
        let Node::Add(ts) = self.node(s).clone() else {
            return s;
        };
        let numeric_pow = |ctx: &mut Context, f: ExprId| -> (ExprId, Option<Number>) {
            let (b, p) = ctx.split_pow(f);
            match ctx.as_number(p) {
                Some(n) => (b, Some(n)),
                None => (f, None),
            }
        };
        let (_, r0) = self.split_coeff(ts[0]);
        let mut common: Vec<(ExprId, Number)> = Vec::new();
        for f in self.factors(r0) {
            if let (b, Some(n)) = numeric_pow(self, f) {
                if r0 != Context::ONE {
                    common.push((b, n));
                }
            }
        }
        for &t in ts[1..].iter() {
            if common.is_empty() {
                return s;
            }
            let (_, r) = self.split_coeff(t);
            let mut here: FxMap<ExprId, Number> = FxMap::default();
            for f in self.factors(r) {
                if let (b, Some(n)) = numeric_pow(self, f) {
                    if r != Context::ONE {
                        here.insert(b, n);
                    }
                }
            }
            common.retain_mut(|(b, n)| match here.get(b) {
                Some(&m) if m.is_negative() == n.is_negative() => {
                    let smaller = if n.is_negative() {
                        m.total_cmp(*n).is_gt()
                    } else {
                        m.total_cmp(*n).is_lt()
                    };
                    if smaller {
                        *n = m;
                    }
                    true
                }
                _ => false,
            });
        }
        if common.is_empty() {
            return s;
        }
        let fs: Vec<ExprId> = common
            .iter()
            .map(|&(b, n)| {
                let nn = self.number(n);
                self.pow(b, nn)
            })
            .collect();
        let c = self.mul_many(fs);
        let ci = self.pow(c, Context::MINUS_ONE);
        let rest: Vec<ExprId> = ts.iter().map(|&t| self.mul(t, ci)).collect();
        let rest = self.add_many(rest);
        self.mul(c, rest)
    }

    /// Coefficients of an expression linear in `xs`: `e = Σ coeffs[i] * xs[i] + rest`, with
    /// `rest` free of every `x`. `None` when `e` is not linear in them (a power, a product of
    /// two of them, or one inside a function). Coefficients are in expanded canonical form.
    /// One expansion for all `xs` (a whole mass-matrix row from `e` and the `q''`).
    pub fn linear_coefficients(
        &mut self,
        e: ExprId,
        xs: &[ExprId],
    ) -> Option<(Vec<ExprId>, ExprId)> {
        let mut vars = Vec::with_capacity(xs.len());
        let mut cur = e;
        let mut back = Vec::new();
        for (i, &x) in xs.iter().enumerate() {
            let (v, e2) = self.as_variable(cur, x, i);
            cur = e2;
            vars.push(v);
            if v != x {
                back.push((v, x));
            }
        }
        let ex = self.expand(cur);
        let var_syms: Vec<crate::expr::SymbolId> =
            vars.iter().filter_map(|&v| self.symbol_id(v)).collect();
        let dep = depends_on(self, ex, |s| var_syms.contains(&s));
        let index: FxMap<ExprId, usize> = vars.iter().enumerate().map(|(i, &v)| (v, i)).collect();
        let mut parts: Vec<Vec<ExprId>> = vec![Vec::new(); vars.len()];
        let mut rest = Vec::new();
        for t in self.terms(ex) {
            if !dep[&t] {
                rest.push(t);
                continue;
            }
            let fs = self.factors(t);
            let mut which = None;
            let mut others = Vec::with_capacity(fs.len());
            for f in fs {
                if let Some(&i) = index.get(&f) {
                    if which.is_some() {
                        return None;
                    }
                    which = Some(i);
                } else if dep.get(&f).copied().unwrap_or(true) {
                    return None;
                } else {
                    others.push(f);
                }
            }
            let i = which?;
            parts[i].push(self.mul_many(others));
        }
        let mut coeffs = Vec::with_capacity(vars.len());
        for p in parts {
            let c = self.add_many(p);
            coeffs.push(self.subs(c, &back));
        }
        let r = self.add_many(rest);
        let r = self.subs(r, &back);
        Some((coeffs, r))
    }

    /// In every term, `sin(u)^a * cos(u)^-b` (a, b > 0) -> `tan(u)^min(a,b) * ...`.
    pub fn tan_recombine(&mut self, e: ExprId) -> ExprId {
        self.map_bottom_up(&[e], |ctx, x, cs| {
            let r = ctx.rebuild(x, cs);
            let Node::Mul(fs) = ctx.node(r).clone() else {
                return r;
            };
            let mut sin_pow: FxMap<ExprId, (usize, i128)> = FxMap::default();
            for (i, &f) in fs.iter().enumerate() {
                let (b, p) = ctx.split_pow(f);
                if let (Node::Func(Func::Sin, u), Some(k)) =
                    (ctx.node(b), ctx.as_number(p).and_then(|n| n.as_integer()))
                {
                    if k > 0 {
                        sin_pow.insert(*u, (i, k));
                    }
                }
            }
            if sin_pow.is_empty() {
                return r;
            }
            let mut out: Vec<ExprId> = fs.to_vec();
            let mut changed = false;
            for (j, &f) in fs.iter().enumerate() {
                let (b, p) = ctx.split_pow(f);
                let (Node::Func(Func::Cos, u), Some(k)) = (
                    ctx.node(b).clone(),
                    ctx.as_number(p).and_then(|n| n.as_integer()),
                ) else {
                    continue;
                };
                if k >= 0 {
                    continue;
                }
                let Some(&(i, a)) = sin_pow.get(&u) else {
                    continue;
                };
                let m = a.min(-k);
                let s = ctx.sin(u);
                let c = ctx.cos(u);
                let tn = ctx.func(Func::Tan, u);
                out[i] = ctx.powi(s, (a - m) as i64);
                out[j] = ctx.powi(c, (k + m) as i64);
                out.push(ctx.powi(tn, m as i64));
                changed = true;
            }
            if changed {
                ctx.mul_many(out)
            } else {
                r
            }
        })[0]
    }

    /// The coefficient of `x^power` in the expansion of `e`; `x` is a symbol or any
    /// subexpression (`sin(theta)`, `r''`, `theta'^2`), matched as [`Context::subs`] matches.
    /// Terms where `x` occurs other than as an integer power (inside a function, say) count
    /// as free of `x` (like SymPy's `coeff`). No trigonometric rewriting is done.
    pub fn coefficient(&mut self, e: ExprId, x: ExprId, power: i64) -> ExprId {
        let (var, e2) = self.as_variable(e, x, 0);
        let ex = self.expand(e2);
        let want = Number::int(power as i128);
        let mut out = Vec::new();
        for t in self.terms(ex) {
            let (k, rest) = self.split_power_of(t, var);
            if k == want {
                out.push(rest);
            }
        }
        let c = self.add_many(out);
        if var == x {
            c
        } else {
            self.subs(c, &[(var, x)])
        }
    }

    /// Collect `e` in the given symbols/subexpressions: group the expanded terms by their
    /// monomial in `xs`; each coefficient is simplified.
    pub fn collect(&mut self, e: ExprId, xs: &[ExprId]) -> ExprId {
        let mut vars = Vec::with_capacity(xs.len());
        let mut cur = e;
        let mut back = Vec::new();
        for (i, &x) in xs.iter().enumerate() {
            let (v, e2) = self.as_variable(cur, x, i);
            cur = e2;
            vars.push(v);
            if v != x {
                back.push((v, x));
            }
        }
        let ex = self.expand(cur);
        let mut order: Vec<ExprId> = Vec::new();
        let mut groups: FxMap<ExprId, Vec<ExprId>> = FxMap::default();
        for t in self.terms(ex) {
            let mut rest = t;
            let mut mono = Vec::new();
            for &v in &vars {
                let (k, r) = self.split_power_of(rest, v);
                rest = r;
                if !k.is_zero() {
                    let kn = self.number(k);
                    mono.push(self.pow(v, kn));
                }
            }
            let key = self.mul_many(mono);
            match groups.get_mut(&key) {
                Some(g) => g.push(rest),
                None => {
                    groups.insert(key, vec![rest]);
                    order.push(key);
                }
            }
        }
        let mut out = Vec::with_capacity(order.len());
        for key in order {
            let parts = groups.remove(&key).expect("group exists");
            let c = self.add_many(parts);
            let c = self.subs(c, &back);
            let c = self.simplify(c);
            let k = self.subs(key, &back);
            out.push(self.mul(c, k));
        }
        self.add_many(out)
    }

    /// `(variable symbol, e with x replaced by it)`: `x` itself when it is a symbol.
    fn as_variable(&mut self, e: ExprId, x: ExprId, index: usize) -> (ExprId, ExprId) {
        if self.symbol_id(x).is_some() {
            return (x, e);
        }
        let v = self.scratch_symbol("coeffvar", index);
        let e2 = self.subs(e, &[(x, v)]);
        (v, e2)
    }

    /// Split a monomial into `(k, rest)` with `t = v^k * rest` (`k` numeric, 0 if absent).
    fn split_power_of(&mut self, t: ExprId, v: ExprId) -> (Number, ExprId) {
        let fs = self.factors(t);
        let mut rest = Vec::with_capacity(fs.len());
        let mut k = Number::ZERO;
        for f in fs {
            let (b, p) = self.split_pow(f);
            match self.as_number(p) {
                Some(n) if b == v => k = k.add(n),
                _ => rest.push(f),
            }
        }
        if k.is_zero() {
            return (k, t);
        }
        let r = self.mul_many(rest);
        (k, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expand_binomial() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let y = c.symbol("y");
        let s = c.add(x, y);
        let p = c.powi(s, 2);
        let e = c.expand(p);
        let x2 = c.powi(x, 2);
        let y2 = c.powi(y, 2);
        let xy = c.mul_many([Context::TWO, x, y]);
        assert_eq!(e, c.add_many([x2, y2, xy]));
    }

    #[test]
    fn pythagoras() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let s = c.sin(x);
        let co = c.cos(x);
        let s2 = c.powi(s, 2);
        let c2 = c.powi(co, 2);
        let e = c.add(s2, c2);
        assert_eq!(c.trig_normal(e), Context::ONE);
        assert_eq!(c.simplify(e), Context::ONE);
        assert!(c.equivalent(e, Context::ONE));
    }

    #[test]
    fn deep_expand_does_not_overflow() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let y = c.symbol("y");
        let mut e = x;
        for _ in 0..20000 {
            let s = c.sin(e);
            e = c.mul(s, y);
            e = c.add(e, x);
        }
        let r = c.expand(e);
        assert!(c.dag_size(&[r]) > 20000);
    }
}
