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

use crate::matrix_util::{directional, group_by_state, Partials};
use crate::model::{MechError, System};
use hamel_sym::{Context, ExprId};

/// `M(q, t) q'' = f(q, q', t)` over every coordinate of a system (prescribed ones included).
#[derive(Clone, Debug)]
pub struct FullEquations {
    /// `n × n`, row-major.
    pub mass: Vec<Vec<ExprId>>,
    /// Length `n`.
    pub forcing: Vec<ExprId>,
}

/// The forcing terms every method shares: `Q_j − ∂D/∂q'_j − ∂V/∂q_j`.
pub(crate) fn applied(ctx: &mut Context, sys: &System, diff: &mut Partials) -> Vec<ExprId> {
    let n = sys.coordinates.len();
    (0..n)
        .map(|j| {
            let dd = diff.d(ctx, sys.dissipation, sys.rates[j]);
            let dv = diff.d(ctx, sys.potential, sys.coordinates[j]);
            let a = ctx.sub(sys.forces[j], dd);
            ctx.sub(a, dv)
        })
        .collect()
}

/// Derive by Lagrange's equations.
pub fn lagrange(ctx: &mut Context, sys: &System) -> Result<FullEquations, MechError> {
    let mut diff = Partials::new();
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
    let mut mass = vec![vec![Context::ZERO; n]; n];
    let mut forcing = Vec::with_capacity(n);
    let momenta: Vec<ExprId> = (0..n)
        .map(|j| {
            let p = diff.d(ctx, kinetic, sys.rates[j]);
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
                diff.d(ctx, p, sys.rates[k])
            };
        }
        // Σ_k ∂p_j/∂q_k q'_k + ∂p_j/∂t in one pass.
        let dp = directional(ctx, p, &dirs);
        let dt_q = diff.d(ctx, kinetic, sys.coordinates[j]);
        let e = ctx.add(applied[j], dt_q);
        let e = ctx.sub(e, dp);
        forcing.push(e);
    }
    Ok(FullEquations { mass, forcing })
}
