//! The derivation methods. Lagrange, Whittaker and Olsen give the full equations over every
//! coordinate ([`FullEquations`], prescribed ones included; [`crate::prescribe`] then takes
//! the prescribed motions out); Boltzmann–Hamel ([`quasi`]) gives the canonical form directly.

pub mod lagrange;
pub mod olsen;
pub mod quasi;
pub mod whittaker;

use crate::eom::Method;
use crate::error::MechError;
use crate::system::System;
use hamel_sym::{Context, DiffCache, ExprId};

/// `M(q, t) q'' = f(q, q', t)` over every coordinate of a system (prescribed ones included).
#[derive(Clone, Debug)]
pub struct FullEquations {
    /// `n × n`, row-major.
    pub mass: Vec<Vec<ExprId>>,
    /// Length `n`.
    pub forcing: Vec<ExprId>,
}

/// The forcing terms every method shares: `Q_j − ∂D/∂q'_j − ∂V/∂q_j`.
pub(crate) fn applied(ctx: &mut Context, sys: &System, diff: &mut DiffCache) -> Vec<ExprId> {
    let n = sys.coordinates.len();
    (0..n)
        .map(|j| {
            let dd = diff.diff(ctx, sys.dissipation, sys.rates[j]);
            let dv = diff.diff(ctx, sys.potential, sys.coordinates[j]);
            let a = ctx.sub(sys.forces[j], dd);
            ctx.sub(a, dv)
        })
        .collect()
}

/// The full (unprescribed) equations by Lagrange's, Whittaker's or Olsen's method (`None` for
/// Boltzmann–Hamel, which has its own driver).
pub(crate) fn derive_full(
    ctx: &mut Context,
    sys: &System,
    method: Method,
) -> Option<Result<FullEquations, MechError>> {
    Some(match method {
        Method::Lagrange => lagrange::lagrange(ctx, sys),
        Method::Whittaker => whittaker::whittaker(ctx, sys),
        Method::Olsen => olsen::olsen(ctx, sys),
        Method::Quasi => return None,
    })
}
