//! Whittaker's explicit form of Lagrange's equations (Whittaker 1904, §§ 26–27; Olsen 1999 §2).
//!
//! Split the kinetic energy by degree in the rates, `T = ½ Σ m_ij q'_i q'_j + Σ a_i q'_i + T0`
//! with `m_ij = ∂²T/∂q'_i∂q'_j`, `a_i = ∂T/∂q'_i |_{q'=0}`, `T0 = T|_{q'=0}` (all functions of
//! `q` and `t`). Then `d/dt ∂T/∂q'_i − ∂T/∂q_i` is, term by term,
//!
//! ```text
//!   quadratic part:  Σ_j m_ij q''_j + Σ_jk [jk, i] q'_j q'_k + Σ_j ∂m_ij/∂t q'_j
//!   linear part:     Σ_j (∂a_i/∂q_j − ∂a_j/∂q_i) q'_j + ∂a_i/∂t      (gyroscopic + rheonomic)
//!   zero-order part: −∂T0/∂q_i
//! ```
//!
//! with the Christoffel symbols of the first kind `[jk, i] = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j −
//! ∂m_jk/∂q_i)` (the quadratic part: `d/dt(m_ij q'_j) = m_ij q''_j + Σ_k ∂m_ij/∂q_k q'_j q'_k +
//! ∂m_ij/∂t q'_j`, minus `½ Σ_jk ∂m_jk/∂q_i q'_j q'_k`, symmetrised in `j, k`). So
//!
//! ```text
//!   Σ_j m_ij q''_j = Q_i − ∂D/∂q'_i − ∂V/∂q_i − Σ_jk [jk, i] q'_j q'_k − Σ_j ∂m_ij/∂t q'_j
//!                    − Σ_j (∂a_i/∂q_j − ∂a_j/∂q_i) q'_j − ∂a_i/∂t + ∂T0/∂q_i.
//! ```

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use super::{applied, FullEquations};
use crate::error::MechError;
use crate::system::System;
use hamel_sym::{Context, DiffCache, ExprId};

/// Derive by Whittaker's explicit form. Errors when `T` is not quadratic in the rates.
pub fn whittaker(ctx: &mut Context, sys: &System) -> Result<FullEquations, MechError> {
    let mut diff = DiffCache::new();
    let n = sys.coordinates.len();
    let t = ctx.time();
    let q = &sys.coordinates;
    let u = &sys.rates;
    let rate_syms: Vec<_> = u.iter().map(|&x| ctx.symbol_id(x).expect("rate")).collect();
    // Inertia coefficients.
    let mut m = vec![vec![Context::ZERO; n]; n];
    let grad: Vec<ExprId> = (0..n).map(|i| diff.diff(ctx, sys.kinetic, u[i])).collect();
    for i in 0..n {
        for j in i..n {
            let mij = diff.diff(ctx, grad[i], u[j]);
            if let Some(bad) = ctx
                .free_symbols(mij)
                .into_iter()
                .find(|s| rate_syms.contains(s))
            {
                return Err(MechError::NotQuadratic {
                    model: sys.name.clone(),
                    rate: ctx.symbol_name(bad).to_string(),
                });
            }
            m[i][j] = mij;
            m[j][i] = mij;
        }
    }
    // Linear and zero-order parts at q' = 0.
    let zero: Vec<(ExprId, ExprId)> = u.iter().map(|&x| (x, Context::ZERO)).collect();
    let mut roots = grad.clone();
    roots.push(sys.kinetic);
    let at_rest = ctx.subs_many(&roots, &zero);
    let a = &at_rest[..n];
    let t0 = at_rest[n];
    let applied = applied(ctx, sys, &mut diff);
    let mut mass = m.clone();
    let mut forcing = Vec::with_capacity(n);
    for i in 0..n {
        let mut terms = vec![applied[i]];
        // Christoffel symbols, j <= k with weight 2 off the diagonal.
        for j in 0..n {
            for k in j..n {
                let a1 = diff.diff(ctx, m[i][j], q[k]);
                let a2 = diff.diff(ctx, m[i][k], q[j]);
                let a3 = diff.diff(ctx, m[j][k], q[i]);
                let s = ctx.add(a1, a2);
                let s = ctx.sub(s, a3);
                if ctx.is_zero(s) {
                    continue;
                }
                // ½ s (weight 1 on the diagonal, 2 off it).
                let w = if j == k { Context::HALF } else { Context::ONE };
                let term = ctx.mul_many([Context::MINUS_ONE, w, s, u[j], u[k]]);
                terms.push(term);
            }
        }
        for j in 0..n {
            // ∂m_ij/∂t q'_j
            let mt = diff.diff(ctx, m[i][j], t);
            let g1 = diff.diff(ctx, a[i], q[j]);
            let g2 = diff.diff(ctx, a[j], q[i]);
            let g = ctx.sub(g1, g2);
            let c = ctx.add(mt, g);
            if !ctx.is_zero(c) {
                let term = ctx.mul_many([Context::MINUS_ONE, c, u[j]]);
                terms.push(term);
            }
        }
        let at = diff.diff(ctx, a[i], t);
        terms.push(ctx.neg(at));
        terms.push(diff.diff(ctx, t0, q[i]));
        forcing.push(ctx.add_many(terms));
    }
    mass.truncate(n);
    Ok(FullEquations { mass, forcing })
}
