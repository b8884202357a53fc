//! Multivariate Taylor expansion about a point, to a given total order.
//!
//! `taylor(e, [(x_i, p_i)], n) = Σ_{k=0..n} (1/k!) (Σ_i (x_i − p_i) ∂/∂x_i)^k e |_{x = p}`.
//! Order 1 is the linearisation `e(p) + Σ ∂e/∂x_i(p) (x_i − p_i)`, used to linearise
//! equations of motion about an equilibrium (pass every coordinate *and* its derivatives
//! `x'`, `x''` with their equilibrium values, usually 0).
//!
//! Computed along the ray `x = p + ε (x − p)`: the k-th term is `g^(k)(0)/k!` for
//! `g(ε) = e(p + ε (x − p))`, with one memoising [`Differentiator`] for `ε`, so all orders
//! share the derivative DAG. The result is in automatic canonical form (not expanded);
//! `expand` or `collect` it as needed. A point where `e` is undefined gives `Undefined`.

use crate::diff::Differentiator;
use crate::expr::{Context, ExprId};
use crate::number::Number;

impl Context {
    /// Taylor polynomial of `e` about `point` (pairs `(symbol, value)`) to total `order`.
    /// The symbols may also be subexpressions (replaced as [`Context::subs`] replaces).
    pub fn taylor(&mut self, e: ExprId, point: &[(ExprId, ExprId)], order: u32) -> ExprId {
        if point.is_empty() {
            return e;
        }
        let eps = self.scratch_symbol("eps", 0);
        // x_i -> p_i + eps (x_i - p_i), simultaneously
        let ray: Vec<(ExprId, ExprId)> = point
            .iter()
            .map(|&(x, p)| {
                let h = self.sub(x, p);
                let eh = self.mul(eps, h);
                (x, self.add(p, eh))
            })
            .collect();
        let g = self.subs(e, &ray);
        let mut d = Differentiator::partial(self, eps);
        let at_zero = [(eps, Context::ZERO)];
        let mut terms = Vec::with_capacity(order as usize + 1);
        let mut cur = g;
        let mut fact = Number::ONE;
        for k in 0..=order {
            if k > 0 {
                cur = d.diff(self, cur);
                fact = fact.mul(Number::int(k as i128));
            }
            if cur == Context::ZERO {
                break;
            }
            let v = self.subs(cur, &at_zero);
            let inv = fact.recip().unwrap_or(Number::ONE);
            terms.push(self.scale(inv, v));
        }
        self.add_many(terms)
    }

    /// First-order Taylor polynomial (linearisation) about `point`.
    pub fn linearize(&mut self, e: ExprId, point: &[(ExprId, ExprId)]) -> ExprId {
        self.taylor(e, point, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_to_third_order() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let s = c.sin(x);
        let t = c.taylor(s, &[(x, Context::ZERO)], 4);
        let x3 = c.powi(x, 3);
        let k = c.scale(Number::rational(-1, 6).unwrap(), x3);
        assert_eq!(t, c.add(x, k));
    }
}
