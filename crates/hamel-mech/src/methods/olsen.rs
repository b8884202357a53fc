//! Olsen's form from the position partials (Olsen 1999 §2, after Olsen's earlier work):
//! with point masses `m_p` at inertial positions `R_p(q, t)`,
//!
//! ```text
//!   m_ij  = Σ_p m_p ∂R_p/∂q_i · ∂R_p/∂q_j
//!   m_ijk = Σ_p m_p ∂R_p/∂q_i · ∂²R_p/∂q_j∂q_k
//!   Σ_j m_ij q''_j + Σ_jk m_ijk q'_j q'_k = Q_i − ∂V/∂q_i − ∂D/∂q'_i − Σ_p m_p ∂R_p/∂q_i · b_p
//! ```
//!
//! The last term is the rheonomic one, derived from d'Alembert's principle
//! `Σ_p m_p R_p'' · ∂R_p/∂q_i = Q_i − ∂V/∂q_i − ∂D/∂q'_i` with
//! `R_p'' = Σ_j R_p,j q''_j + Σ_jk R_p,jk q'_j q'_k + b_p`,
//! `b_p = 2 Σ_j ∂²R_p/∂q_j∂t q'_j + ∂²R_p/∂t²` (zero when the positions do not depend on `t`
//! explicitly). The masses are taken as constants.

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use super::{applied, FullEquations};
use crate::error::MechError;
use crate::system::System;
use hamel_sym::{Context, DiffCache, ExprId};

/// Derive by Olsen's form. Errors when the model has no point masses.
pub fn olsen(ctx: &mut Context, sys: &System) -> Result<FullEquations, MechError> {
    if sys.masses.is_empty() {
        return Err(MechError::NoMasses {
            model: sys.name.clone(),
        });
    }
    let mut diff = DiffCache::new();
    let n = sys.coordinates.len();
    let t = ctx.time();
    let q = &sys.coordinates;
    let u = &sys.rates;
    let np = sys.masses.len();
    // dr[p][i][c] = ∂R_pc/∂q_i
    let mut dr = vec![vec![[Context::ZERO; 3]; n]; np];
    let mut bvec = vec![[Context::ZERO; 3]; np];
    for (p, pm) in sys.masses.iter().enumerate() {
        for c in 0..3 {
            let r = pm.position[c];
            let mut b_terms = Vec::new();
            for i in 0..n {
                dr[p][i][c] = diff.diff(ctx, r, q[i]);
                let rit = diff.diff(ctx, dr[p][i][c], t);
                if !ctx.is_zero(rit) {
                    b_terms.push(ctx.mul_many([Context::TWO, rit, u[i]]));
                }
            }
            let rt = diff.diff(ctx, r, t);
            b_terms.push(diff.diff(ctx, rt, t));
            bvec[p][c] = ctx.add_many(b_terms);
        }
    }
    let dot = |ctx: &mut Context, a: &[ExprId; 3], b: &[ExprId; 3]| -> ExprId {
        let t: Vec<ExprId> = (0..3).map(|c| ctx.mul(a[c], b[c])).collect();
        ctx.add_many(t)
    };
    let mut mass = vec![vec![Context::ZERO; n]; n];
    for i in 0..n {
        for j in i..n {
            let terms: Vec<ExprId> = (0..np)
                .map(|p| {
                    let d = dot(ctx, &dr[p][i], &dr[p][j]);
                    ctx.mul(sys.masses[p].mass, d)
                })
                .collect();
            let mij = ctx.add_many(terms);
            mass[i][j] = mij;
            mass[j][i] = mij;
        }
    }
    let applied = applied(ctx, sys, &mut diff);
    let mut forcing = Vec::with_capacity(n);
    for i in 0..n {
        let mut terms = vec![applied[i]];
        for j in 0..n {
            for k in j..n {
                // m_ijk + m_ikj = 2 m_ijk (R_jk symmetric): weight 1 on the diagonal, 2 off it.
                let mut parts = Vec::with_capacity(np);
                for p in 0..np {
                    let mut d2 = [Context::ZERO; 3];
                    for c in 0..3 {
                        d2[c] = diff.diff(ctx, dr[p][j][c], q[k]);
                    }
                    let d = dot(ctx, &dr[p][i], &d2);
                    if !ctx.is_zero(d) {
                        parts.push(ctx.mul(sys.masses[p].mass, d));
                    }
                }
                if parts.is_empty() {
                    continue;
                }
                let mijk = ctx.add_many(parts);
                let w = if j == k {
                    Context::MINUS_ONE
                } else {
                    ctx.int(-2)
                };
                terms.push(ctx.mul_many([w, mijk, u[j], u[k]]));
            }
        }
        for p in 0..np {
            let d = dot(ctx, &dr[p][i], &bvec[p]);
            if !ctx.is_zero(d) {
                terms.push(ctx.mul_many([Context::MINUS_ONE, sys.masses[p].mass, d]));
            }
        }
        forcing.push(ctx.add_many(terms));
    }
    Ok(FullEquations { mass, forcing })
}
