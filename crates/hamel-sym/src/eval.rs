//! Numerical evaluation of an expression tree to `f64`.
//!
//! The evaluation walks the DAG iteratively (no recursion, so trees 10^4 levels deep are fine)
//! and evaluates every shared node once. Symbols get their values from a closure; the first
//! symbol without one (in a deterministic children-first order) is named in the error.
//! `ln` of a negative number, `asin`/`acos` outside `[-1, 1]` and similar domain problems give
//! `NaN` like `f64` does; they are not errors (the value is still a faithful `f64` evaluation of
//! the expression).

use crate::expr::{Context, ExprId, FxMap, Node, SymbolId};
use thiserror::Error;

/// Why an expression could not be evaluated.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EvalError {
    /// A symbol had no value.
    #[error("symbol `{name}` has no value")]
    UnboundSymbol { name: String, symbol: SymbolId },
    /// The expression contains `Undefined` (such as `1/0`).
    #[error(
        "expression is undefined (it contains the result of an undefined operation such as 1/0)"
    )]
    Undefined,
}

impl Context {
    /// Evaluate `e` to an `f64`, with symbol values given by `value`.
    pub fn eval(
        &self,
        e: ExprId,
        value: &dyn Fn(SymbolId) -> Option<f64>,
    ) -> Result<f64, EvalError> {
        let mut memo: FxMap<ExprId, f64> = FxMap::default();
        self.eval_memo(e, value, &mut memo)
    }

    /// Evaluate several roots sharing one memo (shared subexpressions evaluated once).
    pub fn eval_many(
        &self,
        roots: &[ExprId],
        value: &dyn Fn(SymbolId) -> Option<f64>,
    ) -> Result<Vec<f64>, EvalError> {
        let mut memo: FxMap<ExprId, f64> = FxMap::default();
        roots
            .iter()
            .map(|&r| self.eval_memo(r, value, &mut memo))
            .collect()
    }

    fn eval_memo(
        &self,
        e: ExprId,
        value: &dyn Fn(SymbolId) -> Option<f64>,
        memo: &mut FxMap<ExprId, f64>,
    ) -> Result<f64, EvalError> {
        if let Some(&v) = memo.get(&e) {
            return Ok(v);
        }
        let mut stack: Vec<(ExprId, bool)> = vec![(e, false)];
        let mut kids = Vec::new();
        while let Some((x, expanded)) = stack.pop() {
            if memo.contains_key(&x) {
                continue;
            }
            if !expanded {
                stack.push((x, true));
                kids.clear();
                self.push_children(x, &mut kids);
                for &k in kids.iter().rev() {
                    if !memo.contains_key(&k) {
                        stack.push((k, false));
                    }
                }
                continue;
            }
            let v = match self.node(x) {
                Node::Num(n) => n.to_f64(),
                Node::Sym(s) => match value(*s) {
                    Some(v) => v,
                    None => {
                        return Err(EvalError::UnboundSymbol {
                            name: self.symbol_name(*s).to_string(),
                            symbol: *s,
                        })
                    }
                },
                Node::Undefined => return Err(EvalError::Undefined),
                Node::Add(ts) => ts.iter().map(|t| memo[t]).sum(),
                Node::Mul(fs) => fs.iter().map(|f| memo[f]).product(),
                Node::Pow(b, p) => {
                    let (bv, pv) = (memo[b], memo[p]);
                    match self.as_number(*p).and_then(|n| n.as_integer()) {
                        Some(k) if k.abs() <= i32::MAX as i128 => bv.powi(k as i32),
                        _ => {
                            if *p == Context::HALF {
                                bv.sqrt()
                            } else {
                                bv.powf(pv)
                            }
                        }
                    }
                }
                Node::Func(f, a) => f.eval(memo[a]),
                Node::Func2(f, a, b) => f.eval(memo[a], memo[b]),
            };
            memo.insert(x, v);
        }
        Ok(memo[&e])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_with_values_and_names_missing_symbol() {
        let mut c = Context::new();
        let x = c.symbol("x");
        let y = c.symbol("y");
        let s = c.sin(x);
        let y2 = c.powi(y, 2);
        let e = c.add_many([s, y2, Context::HALF]);
        let xs = c.symbol_id(x).unwrap();
        let ys = c.symbol_id(y).unwrap();
        let v = c
            .eval(e, &|s| {
                if s == xs {
                    Some(0.3)
                } else if s == ys {
                    Some(-2.0)
                } else {
                    None
                }
            })
            .unwrap();
        assert!((v - (0.3f64.sin() + 4.0 + 0.5)).abs() < 1e-15);
        let err = c.eval(e, &|s| (s == xs).then_some(1.0)).unwrap_err();
        assert_eq!(err.to_string(), "symbol `y` has no value");
        let u = c.div(x, Context::ZERO);
        assert_eq!(c.eval(u, &|_| Some(1.0)), Err(EvalError::Undefined));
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
        let v = c.eval(e, &|_| Some(0.5)).unwrap();
        assert!(v.is_finite());
    }
}
