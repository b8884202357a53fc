//! Lagrange's equations without ever forming `q''`:
//!
//! ```text
//!   d/dt ∂T/∂q'_j − ∂T/∂q_j + ∂V/∂q_j + ∂D/∂q'_j = Q_j
//! ```
//!
//! With the momenta `p_j = ∂T/∂q'_j`, the chain rule gives `d/dt p_j = Σ_k M_jk q''_k +
//! Σ_k (∂p_j/∂q_k) q'_k + ∂p_j/∂t` with `M_jk = ∂p_j/∂q'_k`, so that `M q'' = f` with
//!
//! ```text
//!   f_j = Q_j − ∂D/∂q'_j − ∂V/∂q_j + ∂T/∂q_j − Σ_k (∂p_j/∂q_k) q'_k − ∂p_j/∂t
//! ```
//!
//! (scleronomic and rheonomic alike). Every partial derivative goes through one memoised cache,
//! so the shared subexpressions of `T` are differentiated once per variable.

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use super::{applied, FullEquations};
use crate::error::MechError;
use crate::system::System;
use hamel_sym::expr::FxMap;
use hamel_sym::{Context, DiffCache, Differentiator, ExprId, Node};

/// Derive by Lagrange's equations.
pub fn lagrange(ctx: &mut Context, sys: &System) -> Result<FullEquations, MechError> {
    let mut diff = DiffCache::new();
    let n = sys.coordinates.len();
    let t = ctx.time();
    // Group the energies by their state-dependent factors first (exact): the parameter
    // combinations become shared nodes, and everything downstream is smaller.
    let kinetic = group_by_state(ctx, sys.kinetic, &mut diff);
    let applied = applied(ctx, sys, &mut diff);
    let mut dirs: Vec<(ExprId, ExprId)> = sys
        .coordinates
        .iter()
        .copied()
        .zip(sys.rates.iter().copied())
        .collect();
    dirs.push((t, Context::ONE));
    let mut along = Differentiator::directional(ctx, &dirs);
    let mut mass = vec![vec![Context::ZERO; n]; n];
    let mut forcing = Vec::with_capacity(n);
    let momenta: Vec<ExprId> = (0..n)
        .map(|j| {
            let p = diff.diff(ctx, kinetic, sys.rates[j]);
            group_by_state(ctx, p, &mut diff)
        })
        .collect();
    for j in 0..n {
        let p = momenta[j];
        for k in 0..n {
            // M is symmetric: M_jk = ∂²T/∂q'_j∂q'_k.
            mass[j][k] = if k < j {
                mass[k][j]
            } else {
                diff.diff(ctx, p, sys.rates[k])
            };
        }
        // Σ_k ∂p_j/∂q_k q'_k + ∂p_j/∂t in one pass.
        let dp = diff.along(ctx, &mut along, p);
        let dt_q = diff.diff(ctx, kinetic, sys.coordinates[j]);
        let e = ctx.add(applied[j], dt_q);
        let e = ctx.sub(e, dp);
        forcing.push(e);
    }
    Ok(FullEquations { mass, forcing })
}

/// Regroup a sum by its state-dependent factors: terms `c·s` with the same state part `s`
/// (factors containing coordinates, rates or `t`) and constant parts `c` (numbers and
/// parameters) become `(Σ c)·s`. Exact; makes the parameter combinations (mass moments,
/// inertias) shared nodes, which the compiler evaluates once.
pub fn group_by_state(ctx: &mut Context, e: ExprId, diff: &mut DiffCache) -> ExprId {
    let Node::Add(ts) = ctx.node(e).clone() else {
        return e;
    };
    let deps = diff.dependence();
    let mut order: Vec<ExprId> = Vec::new();
    let mut groups: FxMap<ExprId, Vec<ExprId>> = FxMap::default();
    for &t in ts.iter() {
        let fs = ctx.factors(t);
        let mut c = Vec::new();
        let mut st = Vec::new();
        for f in fs {
            if deps.is_time_dependent(ctx, f) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouping_by_state_is_exact_and_merges_constant_parts() {
        let mut c = Context::new();
        c.coordinate("x");
        c.coordinate("y");
        let e = hamel_sym::parse(&mut c, "a*x^2*y + b*x^2*y + 3*x*y + c*y + a*b*x*y").unwrap();
        let mut d = DiffCache::new();
        let g = group_by_state(&mut c, e, &mut d);
        let val =
            |c: &Context, e: ExprId| c.eval(e, &|s| Some(0.4 + 0.3 * s.index() as f64)).unwrap();
        let (ve, vg) = (val(&c, e), val(&c, g));
        assert!((ve - vg).abs() < 1e-13 * ve.abs(), "{ve} vs {vg}");
        // three state parts: x^2*y, x*y, y
        assert_eq!(c.terms(g).len(), 3, "{}", hamel_sym::to_text(&c, g));
    }
}
