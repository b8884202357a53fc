//! The derivation driver: the equations of a built system by one method, with its prescribed
//! motions applied and its mass matrix checked.

use crate::eom::{EquationsOfMotion, Method};
use crate::error::MechError;
use crate::methods::{derive_full, quasi};
use crate::prescribe::apply_prescribed;
use crate::system::System;
use hamel_num::random::SplitMix64;
use hamel_sym::{Context, ExprId};

/// Derive the equations of motion of `sys` by `method`, apply its prescribed motions and check
/// the mass matrix of the free coordinates for singularity.
pub fn derive(
    ctx: &mut Context,
    sys: &System,
    method: Method,
) -> Result<EquationsOfMotion, MechError> {
    let eom = match derive_full(ctx, sys, method) {
        None => quasi::derive(ctx, sys)?,
        Some(full) => apply_prescribed(ctx, sys, method, &full?),
    };
    check_mass_matrix(ctx, sys, &eom)?;
    Ok(eom)
}

/// A zero row of `M`, or a numerically singular `M` at random states, is an error naming the
/// coordinate without inertia.
pub fn check_mass_matrix(
    ctx: &mut Context,
    sys: &System,
    eom: &EquationsOfMotion,
) -> Result<(), MechError> {
    let n = eom.ndof();
    let name = |ctx: &Context, i: usize| {
        ctx.symbol_id(eom.coordinates[i])
            .map(|s| ctx.symbol_name(s).to_string())
            .unwrap_or_default()
    };
    for i in 0..n {
        if eom.mass_matrix[i].iter().all(|&e| ctx.is_zero(e)) {
            return Err(MechError::SingularMass {
                model: sys.name.clone(),
                coordinate: name(ctx, i),
                detail: "has no inertia (its row of the mass matrix is zero: the kinetic energy does not contain its rate)".into(),
            });
        }
    }
    let roots: Vec<ExprId> = eom.mass_matrix.iter().flatten().copied().collect();
    let mut rng = SplitMix64::new(0x1234_5678);
    let mut singular_col = None;
    for _ in 0..2 {
        let vals = sys.random_state(ctx, &mut rng);
        let Ok(v) = ctx.eval_many(&roots, &|s| vals.get(s)) else {
            return Ok(());
        };
        if v.iter().any(|x| !x.is_finite()) {
            continue;
        }
        match singular_column(&v, n) {
            None => return Ok(()),
            Some(c) => singular_col = Some(c),
        }
    }
    match singular_col {
        Some(c) => Err(MechError::SingularMass {
            model: sys.name.clone(),
            coordinate: name(ctx, c),
            detail: "is not determined by the mass matrix, which is singular at random states (its column is a combination of the others)".into(),
        }),
        None => Ok(()),
    }
}

/// The column a numerically singular `n × n` matrix (row-major `a`) does not determine, or
/// `None` when it is regular: the LU's singular pivot, or, when the solve of `a x = 1` gives a
/// solution `10¹⁰` times larger than `1/max|a_ij|` (singular to round-off), the unknown with
/// the largest `|x_i|` (the null direction dominates the solution).
fn singular_column(a: &[f64], n: usize) -> Option<usize> {
    match hamel_num::linalg::solve(a, &vec![1.0; n]) {
        Err(hamel_num::linalg::LinalgError::Singular { column, .. }) => Some(column),
        Err(_) => Some(0),
        Ok(x) => {
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let (imax, xmax) = x.iter().enumerate().fold((0, 0.0f64), |acc, (i, v)| {
                if v.abs() > acc.1 {
                    (i, v.abs())
                } else {
                    acc
                }
            });
            (!xmax.is_finite() || xmax * scale > 1e10).then_some(imax)
        }
    }
}
