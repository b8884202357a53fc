//! Linearisation about an equilibrium or a steady motion.
//!
//! With `M(q, t) u' = f(q, u, t)` and a reference state `(q0, u0)` (values of some coordinates
//! and speeds, and of prescribed-motion parameters; anything not given stays symbolic), the
//! perturbation equations are
//!
//! ```text
//!   M δu' + C δu + K δq = δf_ext,   M = M(q0),  C = −∂f/∂u |0,  K = −∂f/∂q |0
//! ```
//!
//! (exact for an equilibrium or a steady motion with `u0' = 0`; `t` is kept for rheonomic
//! systems, so `K(t)` may be periodic). `C` holds damping and gyroscopic terms, `K` elastic,
//! geometric and centrifugal ones; every entry is simplified with its constant coefficients
//! grouped, so effective stiffnesses print as `k - m*Omega^2`.

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use crate::eom::EquationsOfMotion;
use crate::error::MechError;
use hamel_sym::{Context, DiffCache, ExprId, SymbolKind};

/// Linearised equations `M δu' + C δu + K δq = 0` about a reference state.
#[derive(Clone, Debug)]
pub struct Linearized {
    /// Perturbed coordinates (the free coordinates of the equations).
    pub coordinates: Vec<ExprId>,
    /// The reference values substituted (symbol → value).
    pub point: Vec<(ExprId, ExprId)>,
    pub mass: Vec<Vec<ExprId>>,
    /// Damping + gyroscopic.
    pub damping: Vec<Vec<ExprId>>,
    /// Elastic + geometric/centrifugal.
    pub stiffness: Vec<Vec<ExprId>>,
    /// `f` at the reference state: zero at an equilibrium, else the unbalanced (or
    /// time-dependent) load.
    pub residual_forcing: Vec<ExprId>,
}

/// Linearise about `point` (pairs of a coordinate, speed or parameter symbol and its value).
pub fn linearize(
    ctx: &mut Context,
    eom: &EquationsOfMotion,
    point: &[(ExprId, ExprId)],
) -> Result<Linearized, MechError> {
    for &(s, _) in point {
        let ok = match ctx.symbol_id(s) {
            Some(id) => {
                eom.coordinates.contains(&s)
                    || eom.speeds.contains(&s)
                    || matches!(ctx.symbol_info(id).kind, SymbolKind::Parameter)
            }
            None => false,
        };
        if !ok {
            let name = ctx
                .symbol_id(s)
                .map(|id| ctx.symbol_name(id).to_string())
                .unwrap_or_else(|| hamel_sym::print::to_text(ctx, s));
            return Err(MechError::Linearize(format!(
                "`{name}` is not a free coordinate, speed or parameter of the equations"
            )));
        }
    }
    let n = eom.ndof();
    let mut diff = DiffCache::new();
    let mut roots = Vec::with_capacity(3 * n * n + n);
    for i in 0..n {
        roots.extend(&eom.mass_matrix[i]);
    }
    for i in 0..n {
        for j in 0..n {
            let d = diff.diff(ctx, eom.forcing[i], eom.speeds[j]);
            roots.push(ctx.neg(d));
        }
    }
    for i in 0..n {
        for j in 0..n {
            let d = diff.diff(ctx, eom.forcing[i], eom.coordinates[j]);
            roots.push(ctx.neg(d));
        }
    }
    roots.extend(&eom.forcing);
    let at = ctx.subs_many(&roots, point);
    let at: Vec<ExprId> = at.into_iter().map(|e| ctx.simplify(e)).collect();
    let block = |k: usize| -> Vec<Vec<ExprId>> {
        (0..n)
            .map(|i| (0..n).map(|j| at[k * n * n + i * n + j]).collect())
            .collect()
    };
    Ok(Linearized {
        coordinates: eom.coordinates.clone(),
        point: point.to_vec(),
        mass: block(0),
        damping: block(1),
        stiffness: block(2),
        residual_forcing: at[3 * n * n..].to_vec(),
    })
}
