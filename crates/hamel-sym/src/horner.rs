//! Greedy multivariate Horner factoring: a pass that rewrites every sum so that the factor
//! shared by most of its terms is pulled out, recursively,
//!
//! ```text
//! a*x*y + b*x*y + c*x + d   →   x*(y*(a + b) + c) + d
//! ```
//!
//! It keeps the value exactly (it only re-associates products over sums) and cuts the
//! multiplications of the expanded polynomials that derivations produce — kinetic energies in
//! inertial coordinates are sums of thousands of monomials in rates and direction cosines.
//! Used before compilation ([`crate::compile::Tape`]); the result is still canonical, just
//! no longer expanded.

use crate::expr::{Context, ExprId, FxMap, Node};
use crate::number::Number;

/// A term of a sum: numeric coefficient and factors `(base, integer exponent ≥ 1)`, plus the
/// factors that are not positive integer powers (kept whole).
#[derive(Clone)]
struct Term {
    coeff: Number,
    powers: Vec<(ExprId, i64)>,
    other: Vec<ExprId>,
}

impl Context {
    /// Rewrite every sum in the roots by greedy Horner factoring (see the module doc).
    pub fn horner_many(&mut self, roots: &[ExprId]) -> Vec<ExprId> {
        self.map_bottom_up(roots, |ctx, e, kids| {
            let rebuilt = ctx.rebuild(e, kids);
            match ctx.node(rebuilt) {
                Node::Add(ts) if ts.len() > 2 => {
                    let ts = ts.to_vec();
                    ctx.horner_sum(&ts)
                }
                _ => rebuilt,
            }
        })
    }

    /// [`Context::horner_many`] for one expression.
    pub fn horner(&mut self, e: ExprId) -> ExprId {
        self.horner_many(&[e])[0]
    }

    fn split_term(&mut self, t: ExprId) -> Term {
        let (coeff, rest) = self.split_coeff(t);
        let mut powers = Vec::new();
        let mut other = Vec::new();
        if rest != Context::ONE {
            for f in self.factors(rest) {
                let (b, x) = self.split_pow(f);
                match self.as_number(x).and_then(|n| n.as_integer()) {
                    Some(k) if k >= 1 && k <= i64::MAX as i128 => powers.push((b, k as i64)),
                    _ => other.push(f),
                }
            }
        }
        Term {
            coeff,
            powers,
            other,
        }
    }

    fn join_term(&mut self, t: &Term) -> ExprId {
        let mut fs: Vec<ExprId> = t.other.clone();
        for &(b, k) in &t.powers {
            let p = self.powi(b, k);
            fs.push(p);
        }
        let prod = self.mul_many(fs);
        self.scale(t.coeff, prod)
    }

    fn horner_sum(&mut self, ts: &[ExprId]) -> ExprId {
        let terms: Vec<Term> = ts.iter().map(|&t| self.split_term(t)).collect();
        self.factor_terms(terms)
    }

    fn factor_terms(&mut self, terms: Vec<Term>) -> ExprId {
        if terms.len() < 2 {
            return match terms.first() {
                Some(t) => self.join_term(t),
                None => Context::ZERO,
            };
        }
        // the base occurring (to a positive integer power) in most terms
        let mut count: FxMap<ExprId, usize> = FxMap::default();
        for t in &terms {
            for &(b, _) in &t.powers {
                *count.entry(b).or_insert(0) += 1;
            }
        }
        let best = count
            .iter()
            .filter(|(_, &c)| c >= 2)
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
            .map(|(&b, _)| b);
        let Some(b) = best else {
            let parts: Vec<ExprId> = terms.iter().map(|t| self.join_term(t)).collect();
            return self.add_many(parts);
        };
        let mut with = Vec::new();
        let mut without = Vec::new();
        for mut t in terms {
            if let Some(pos) = t.powers.iter().position(|&(x, _)| x == b) {
                if t.powers[pos].1 == 1 {
                    t.powers.remove(pos);
                } else {
                    t.powers[pos].1 -= 1;
                }
                with.push(t);
            } else {
                without.push(t);
            }
        }
        let inner = self.factor_terms(with);
        let lead = self.mul(b, inner);
        if without.is_empty() {
            return lead;
        }
        let rest = self.factor_terms(without);
        self.add(lead, rest)
    }
}

#[cfg(test)]
mod tests {
    use crate::compile::Tape;
    use crate::expr::Context;
    use crate::parse;

    #[test]
    fn horner_keeps_the_value_and_saves_operations() {
        let mut ctx = Context::new();
        let src = "a*x*y + b*x*y + c*x + d + 3*x^2*y*z - 2*x^3 + sin(u)*x*y^2";
        let e = parse(&mut ctx, src).unwrap();
        let h = ctx.horner(e);
        let vars: Vec<_> = ["a", "b", "c", "d", "x", "y", "z", "u"]
            .iter()
            .map(|n| ctx.lookup(n).unwrap())
            .collect();
        let t0 = Tape::compile(&ctx, &vars, &[e]).unwrap();
        let t1 = Tape::compile(&ctx, &vars, &[h]).unwrap();
        let pt = [0.3, -1.2, 0.7, 2.0, 1.1, -0.4, 0.9, 0.5];
        let (v0, v1) = (t0.eval_to_vec(&pt)[0], t1.eval_to_vec(&pt)[0]);
        assert!((v0 - v1).abs() < 1e-13 * v0.abs().max(1.0), "{v0} vs {v1}");
        assert!(
            t1.op_count() < t0.op_count(),
            "{} !< {}",
            t1.op_count(),
            t0.op_count()
        );
        // expanding the factored form gives the original back exactly
        let back = ctx.expand(h);
        assert_eq!(back, ctx.expand(e));
    }
}
