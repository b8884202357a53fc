//! Prescribed (rheonomic) motion and the derivation driver.
//!
//! The full equations over every coordinate are derived first; then each prescribed
//! coordinate `q_p = g_p(t)` is substituted with its rate `g_p'` and acceleration `g_p''`.
//! The free rows keep their mass-matrix block, with `M_ip g_p''` moved into the forcing; the
//! prescribed rows become the generalised force each motion needs,
//! `Q_p = Σ_j M_pj u_j' − f_p` (reported as a [`ConstraintForce`]).

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use crate::eom::{ConstraintForce, EquationsOfMotion, Method};
use crate::lagrange::{lagrange, FullEquations};
use crate::matrix_util::{eval_many, random_state, solve_dense, subs_all, Partials, SplitMix};
use crate::model::{MechError, System};
use crate::olsen::olsen;
use crate::whittaker::whittaker;
use hamel_sym::{Context, ExprId};

/// The full (unprescribed) equations by one method.
pub(crate) fn derive_full(
    ctx: &mut Context,
    sys: &System,
    method: Method,
) -> Result<FullEquations, MechError> {
    match method {
        Method::Lagrange => lagrange(ctx, sys),
        Method::Whittaker => whittaker(ctx, sys),
        Method::Olsen => olsen(ctx, sys),
        Method::Quasi => unreachable!("the quasi method has its own driver"),
    }
}

/// Derive the equations of motion of `sys` by `method`, apply its prescribed motions and check
/// the mass matrix of the free coordinates for singularity.
pub fn derive(
    ctx: &mut Context,
    sys: &System,
    method: Method,
) -> Result<EquationsOfMotion, MechError> {
    if method == Method::Quasi {
        let eom = crate::quasi::derive(ctx, sys)?;
        check_mass_matrix(ctx, sys, &eom)?;
        return Ok(eom);
    }
    let full = derive_full(ctx, sys, method)?;
    let eom = apply_prescribed(ctx, sys, method, &full);
    check_mass_matrix(ctx, sys, &eom)?;
    Ok(eom)
}

/// Substitute the prescribed motions into full equations (see the module doc).
pub fn apply_prescribed(
    ctx: &mut Context,
    sys: &System,
    method: Method,
    full: &FullEquations,
) -> EquationsOfMotion {
    let n = sys.coordinates.len();
    let mut diff = Partials::new();
    let mut map = Vec::new();
    let mut accel = vec![None; n];
    for &(p, g) in &sys.prescribed {
        let g1 = diff.dt(ctx, g);
        let g2 = diff.dt(ctx, g1);
        map.push((sys.coordinates[p], g));
        map.push((sys.rates[p], g1));
        accel[p] = Some(g2);
    }
    let free: Vec<usize> = (0..n).filter(|&i| accel[i].is_none()).collect();
    // Substitute everything in one pass (shared subexpressions are substituted once).
    let mut roots: Vec<ExprId> = full.mass.iter().flatten().copied().collect();
    roots.extend(&full.forcing);
    let out = subs_all(ctx, &roots, &map);
    let m = |i: usize, j: usize| out[i * n + j];
    let f = |i: usize| out[n * n + i];
    let mut mass_matrix = Vec::with_capacity(free.len());
    let mut forcing = Vec::with_capacity(free.len());
    for &i in &free {
        mass_matrix.push(free.iter().map(|&j| m(i, j)).collect::<Vec<_>>());
        let mut terms = vec![f(i)];
        for (j, a) in accel.iter().enumerate() {
            if let Some(a) = a {
                let t = ctx.mul(m(i, j), *a);
                terms.push(ctx.neg(t));
            }
        }
        forcing.push(ctx.add_many(terms));
    }
    let mut constraint_forces = Vec::new();
    for &(p, g) in &sys.prescribed {
        let mut terms = Vec::new();
        for j in 0..n {
            let acc = match accel[j] {
                Some(a) => a,
                None => {
                    let s = ctx.symbol_id(sys.rates[j]).expect("rate");
                    ctx.derivative_of_symbol(s, 1)
                }
            };
            terms.push(ctx.mul(m(p, j), acc));
        }
        terms.push(ctx.neg(f(p)));
        constraint_forces.push(ConstraintForce {
            coordinate: sys.coordinates[p],
            motion: g,
            force: ctx.add_many(terms),
        });
    }
    let coordinates: Vec<ExprId> = free.iter().map(|&i| sys.coordinates[i]).collect();
    let speeds: Vec<ExprId> = free.iter().map(|&i| sys.rates[i]).collect();
    EquationsOfMotion {
        name: sys.name.clone(),
        method,
        coordinates,
        kinematics: speeds.clone(),
        speeds,
        mass_matrix,
        forcing,
        parameters: sys.parameters.iter().map(|p| p.symbol).collect(),
        constraint_forces,
    }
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
    let mut rng = SplitMix(0x1234_5678);
    let mut singular_col = None;
    for _ in 0..2 {
        let vals = random_state(ctx, sys, &mut rng);
        let Ok(v) = eval_many(ctx, &roots, &|s| vals.get(s)) else {
            return Ok(());
        };
        if v.iter().any(|x| !x.is_finite()) {
            continue;
        }
        let a: Vec<Vec<f64>> = (0..n).map(|i| v[i * n..(i + 1) * n].to_vec()).collect();
        match solve_dense(&a, &vec![1.0; n]) {
            Ok(_) => return Ok(()),
            Err(c) => singular_col = Some(c),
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
