//! Substitution of symbols and subexpressions.
//!
//! All pairs `(key, value)` are applied *simultaneously* (values are never substituted
//! into again) in one memoised, iterative pass over the DAG; the result is rebuilt with the
//! canonical constructors. A key matches:
//!
//! - any node equal to it (so `sin(theta) -> s` replaces every `sin(theta)`; the node is not
//!   searched further);
//! - a key that is a **sum** also matches a sub-sum of a larger sum, up to a common numeric
//!   multiple: `x + y -> u` turns `x + y + z` into `u + z` and `2x + 2y + z` into `2u + z`;
//! - a key that is a **product** or a power with a numeric exponent also matches a
//!   sub-product, taking the largest integer power of the key that divides it:
//!   `m*l -> a` turns `m^2*l^3*g` into `a^2*l*g`, `x^2 -> y` turns `x^5` into `y^2*x`.
//!
//! Matching is structural on the canonical form (no expansion, no trigonometric identities).
//! When several keys match one node, the exact match wins, then keys in the order given.

use crate::expr::{Context, ExprId, FxMap, Node};
use crate::number::Number;

#[derive(Clone, Debug)]
struct SumKey {
    /// `(non-numeric part, coefficient)` of each key term
    terms: Vec<(ExprId, Number)>,
    value: ExprId,
}

#[derive(Clone, Debug)]
struct ProdKey {
    coeff: Number,
    /// `(base, exponent)` with a numeric exponent
    factors: Vec<(ExprId, Number)>,
    value: ExprId,
}

/// A prepared simultaneous substitution; reuse it for many expressions (memoised).
#[derive(Clone, Debug)]
pub struct Substituter {
    exact: FxMap<ExprId, ExprId>,
    sums: Vec<SumKey>,
    prods: Vec<ProdKey>,
    memo: FxMap<ExprId, ExprId>,
}

/// Split a factor into `(base, numeric exponent)`.
fn factor_parts(ctx: &Context, f: ExprId) -> (ExprId, Option<Number>) {
    match ctx.node(f) {
        Node::Pow(b, x) => match ctx.as_number(*x) {
            Some(n) => (*b, Some(n)),
            None => (f, Some(Number::ONE)),
        },
        _ => (f, Some(Number::ONE)),
    }
}

impl Substituter {
    /// Prepare the substitution `map` (pairs `(key, value)`; a later duplicate key is ignored).
    pub fn new(ctx: &mut Context, map: &[(ExprId, ExprId)]) -> Substituter {
        let mut exact = FxMap::default();
        let mut sums = Vec::new();
        let mut prods = Vec::new();
        for &(k, v) in map {
            if exact.contains_key(&k) {
                continue;
            }
            exact.insert(k, v);
            match ctx.node(k).clone() {
                Node::Add(ts) => {
                    let terms = ts
                        .iter()
                        .map(|&t| {
                            let (c, r) = ctx.split_coeff(t);
                            (r, c)
                        })
                        .collect();
                    sums.push(SumKey { terms, value: v });
                }
                Node::Mul(_) | Node::Pow(..) => {
                    let (coeff, rest) = ctx.split_coeff(k);
                    let mut factors = Vec::new();
                    let mut ok = true;
                    for f in ctx.factors(rest) {
                        match factor_parts(ctx, f) {
                            (b, Some(n)) if !n.is_zero() => factors.push((b, n)),
                            _ => ok = false,
                        }
                    }
                    // a bare power with a symbolic exponent only matches exactly
                    // (a numeric multiple like `2*x` only matches exactly: dividing every
                    // `x` by 2 would surprise more than help)
                    let sub_matchable = ok
                        && coeff.is_one()
                        && coeff.is_exact()
                        && !(factors.len() == 1 && factors[0].1.is_one());
                    if sub_matchable {
                        prods.push(ProdKey {
                            coeff,
                            factors,
                            value: v,
                        });
                    }
                }
                _ => {}
            }
        }
        Substituter {
            exact,
            sums,
            prods,
            memo: FxMap::default(),
        }
    }

    /// Apply the substitution to `e`.
    pub fn apply(&mut self, ctx: &mut Context, e: ExprId) -> ExprId {
        if let Some(&r) = self.memo.get(&e) {
            return r;
        }
        let mut stack: Vec<(ExprId, bool)> = vec![(e, false)];
        let mut kids = Vec::new();
        while let Some((x, expanded)) = stack.pop() {
            if self.memo.contains_key(&x) {
                continue;
            }
            if !expanded {
                if let Some(&v) = self.exact.get(&x) {
                    self.memo.insert(x, v);
                    continue;
                }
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
            let r = self.rebuild(ctx, x);
            self.memo.insert(x, r);
        }
        self.memo[&e]
    }

    fn rebuild(&mut self, ctx: &mut Context, x: ExprId) -> ExprId {
        let children = ctx.children(x);
        let mapped: Vec<ExprId> = children.iter().map(|c| self.memo[c]).collect();
        if !self.sums.is_empty() {
            if let Node::Add(_) = ctx.node(x) {
                if let Some(r) = self.match_sum(ctx, &children, &mapped) {
                    return r;
                }
            }
        }
        if !self.prods.is_empty() && matches!(ctx.node(x), Node::Mul(_) | Node::Pow(..)) {
            if let Some(r) = self.match_prod(ctx, x) {
                return r;
            }
        }
        if mapped == children {
            return x;
        }
        ctx.rebuild(x, &mapped)
    }

    /// Sub-sum matching on the original terms; unmatched terms use their mapped versions.
    fn match_sum(&self, ctx: &mut Context, terms: &[ExprId], mapped: &[ExprId]) -> Option<ExprId> {
        let parts: Vec<(Number, ExprId)> = terms.iter().map(|&t| ctx.split_coeff(t)).collect();
        let mut pos: FxMap<ExprId, usize> = FxMap::default();
        for (i, &(_, r)) in parts.iter().enumerate() {
            pos.insert(r, i);
        }
        let mut used = vec![false; terms.len()];
        let mut extra = Vec::new();
        for key in &self.sums {
            if key.terms.len() > terms.len() {
                continue;
            }
            let mut lambda: Option<Number> = None;
            let mut idx = Vec::with_capacity(key.terms.len());
            let mut ok = true;
            for &(r, c) in &key.terms {
                match pos.get(&r) {
                    Some(&i) if !used[i] => {
                        let Some(l) = parts[i].0.div(c) else {
                            ok = false;
                            break;
                        };
                        match lambda {
                            None => lambda = Some(l),
                            Some(l0) if l0 == l => {}
                            Some(_) => {
                                ok = false;
                                break;
                            }
                        }
                        idx.push(i);
                    }
                    _ => {
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                for i in idx {
                    used[i] = true;
                }
                let l = lambda.unwrap_or(Number::ONE);
                extra.push(ctx.scale(l, key.value));
            }
        }
        if extra.is_empty() {
            return None;
        }
        for (i, &m) in mapped.iter().enumerate() {
            if !used[i] {
                extra.push(m);
            }
        }
        Some(ctx.add_many(extra))
    }

    /// Sub-product matching: the largest integer power of a key dividing the product.
    fn match_prod(&mut self, ctx: &mut Context, x: ExprId) -> Option<ExprId> {
        let (coeff, rest) = ctx.split_coeff(x);
        let fs = ctx.factors(rest);
        // (base, exponent, original factor)
        let mut parts: Vec<(ExprId, Option<Number>, ExprId)> = fs
            .iter()
            .map(|&f| {
                let (b, n) = factor_parts(ctx, f);
                (b, n, f)
            })
            .collect();
        let mut coeff = coeff;
        let mut extra = Vec::new();
        let mut changed = false;
        let prods = std::mem::take(&mut self.prods);
        for key in &prods {
            let mut lambda: Option<i128> = None;
            let mut idx = Vec::with_capacity(key.factors.len());
            for &(b, ke) in &key.factors {
                let found = parts.iter().position(|p| p.0 == b && p.1.is_some());
                let Some(i) = found else {
                    lambda = Some(0);
                    break;
                };
                let ne = parts[i].1.expect("checked");
                let k = match ne.div(ke) {
                    Some(Number::Rational(n, d)) if n > 0 => n / d,
                    _ => 0,
                };
                lambda = Some(lambda.map_or(k, |l: i128| l.min(k)));
                idx.push(i);
            }
            let l = lambda.unwrap_or(0);
            if l < 1 {
                continue;
            }
            let ln = Number::int(l);
            for (&i, &(_, ke)) in idx.iter().zip(&key.factors) {
                let ne = parts[i].1.expect("checked");
                parts[i].1 = Some(ne.sub(ke.mul(ln)));
            }
            if !key.coeff.is_one() {
                match key.coeff.powi(l).and_then(|p| coeff.div(p)) {
                    Some(c) => coeff = c,
                    None => continue,
                }
            }
            let lv = ctx.number(ln);
            extra.push(ctx.pow(key.value, lv));
            changed = true;
        }
        self.prods = prods;
        if !changed {
            return None;
        }
        for (b, n, f) in parts {
            match n {
                Some(n) if !(n.is_one() && n.is_exact() && f == b) => {
                    if n.is_zero() {
                        continue;
                    }
                    let base = self.apply(ctx, b);
                    let ne = ctx.number(n);
                    extra.push(ctx.pow(base, ne));
                }
                _ => {
                    let m = self.apply(ctx, f);
                    extra.push(m);
                }
            }
        }
        let c = ctx.number(coeff);
        extra.push(c);
        Some(ctx.mul_many(extra))
    }
}

impl Context {
    /// Simultaneous substitution of `(key, value)` pairs in `e` (see the module docs for what
    /// a key matches).
    pub fn subs(&mut self, e: ExprId, map: &[(ExprId, ExprId)]) -> ExprId {
        if map.is_empty() {
            return e;
        }
        let mut s = Substituter::new(self, map);
        s.apply(self, e)
    }

    /// The same substitution applied to several expressions (shared memo).
    pub fn subs_many(&mut self, es: &[ExprId], map: &[(ExprId, ExprId)]) -> Vec<ExprId> {
        let mut s = Substituter::new(self, map);
        es.iter().map(|&e| s.apply(self, e)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symbols_and_subexpressions() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let y = c.symbol("y");
        let z = c.symbol("z");
        let u = c.symbol("u");
        let xy = c.add(x, y);
        let e = c.add(xy, z);
        assert_eq!(c.subs(e, &[(xy, u)]), c.add(u, z));
        // simultaneous swap
        let e = c.sub(x, y);
        let swapped = c.subs(e, &[(x, y), (y, x)]);
        assert_eq!(swapped, c.sub(y, x));
        // 2x + 2y + z
        let e2 = c.scale(Number::int(2), xy);
        let e2 = c.add(e2, z);
        let u2 = c.scale(Number::int(2), u);
        assert_eq!(c.subs(e2, &[(xy, u)]), c.add(u2, z));
    }

    #[test]
    fn sub_products_and_powers() {
        let mut c = Context::new();
        let m = c.symbol("m");
        let l = c.symbol("l");
        let g = c.symbol("g");
        let a = c.symbol("a");
        let ml = c.mul(m, l);
        let m2 = c.powi(m, 2);
        let l3 = c.powi(l, 3);
        let e = c.mul_many([m2, l3, g]);
        let a2 = c.powi(a, 2);
        assert_eq!(c.subs(e, &[(ml, a)]), c.mul_many([a2, l, g]));
        let x = c.symbol("x");
        let y = c.symbol("y");
        let x2 = c.powi(x, 2);
        let x5 = c.powi(x, 5);
        let y2 = c.powi(y, 2);
        assert_eq!(c.subs(x5, &[(x2, y)]), c.mul(y2, x));
        let s = c.sin(x);
        let e = c.add(s, x2);
        let e = c.powi(e, 2);
        let r = c.subs(e, &[(s, y)]);
        let inner = c.add(y, x2);
        assert_eq!(r, c.powi(inner, 2));
    }

    #[test]
    fn deep_tree_does_not_overflow() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let y = c.symbol("y");
        let mut e = x;
        for _ in 0..20000 {
            let s = c.sin(e);
            e = c.add(s, x);
        }
        let r = c.subs(e, &[(x, y)]);
        assert_eq!(c.free_symbols(r), vec![c.symbol_id(y).unwrap()]);
    }
}
