//! Prescribed (rheonomic) motion.
//!
//! The full equations over every coordinate are derived first; then each prescribed
//! coordinate `q_p = g_p(t)` is substituted with its rate `g_p'` and acceleration `g_p''`.
//! The free rows keep their mass-matrix block, with `M_ip g_p''` moved into the forcing; the
//! prescribed rows become the generalised force each motion needs,
//! `Q_p = Σ_j M_pj u_j' − f_p` (reported as a [`ConstraintForce`]).

#![allow(clippy::needless_range_loop)] // index notation mirrors the formulas (m_ij, M_jk)

use crate::eom::{ConstraintForce, EquationsOfMotion, Method};
use crate::methods::FullEquations;
use crate::system::System;
use hamel_sym::{Context, DiffCache, ExprId};

/// Substitute the prescribed motions into full equations (see the module doc).
pub fn apply_prescribed(
    ctx: &mut Context,
    sys: &System,
    method: Method,
    full: &FullEquations,
) -> EquationsOfMotion {
    let n = sys.coordinates.len();
    let mut diff = DiffCache::new();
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
    let out = ctx.subs_many(&roots, &map);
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
    let mut eom = EquationsOfMotion {
        name: sys.name.clone(),
        method,
        coordinates,
        kinematics: speeds.clone(),
        speeds,
        mass_matrix,
        forcing,
        parameters: sys.parameters.iter().map(|p| p.symbol).collect(),
        constraint_forces,
        inputs: Vec::new(),
        input_values: Vec::new(),
        added_states: Vec::new(),
        added_rates: Vec::new(),
    };
    eom.attach_inputs_and_states(ctx, sys, &map);
    eom
}
