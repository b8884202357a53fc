//! Time integration cost per method on a 20-state system (a chain of 10 masses and springs
//! with light damping, 10 s, rtol 1e-8, atol 1e-10: the size and settings of peer benchmark
//! 2ii in docs/benchmarks.md, from ../shared/peer-bench/BASELINE.md). Plain `main` printing a
//! table: `cargo bench -p hamel-num --bench simulate`.
//!
//! The right-hand side is cheap here (~40 flops), so the figures measure the integrators' own
//! overhead per step and per RHS call; the peer figure for comparison is solve_ivp's overhead
//! per RHS call, ~7-8 us (0.48 s for 21 476 calls of a 15-23 us compiled RHS).

use hamel_num::ode::{Dop853, Dopri5, Integrator, OdeOptions, Output, Radau5, Rk4};
use hamel_num::{Dynamics, Jacobian};
use std::time::Instant;

const M: usize = 10;

/// Chain of M unit masses, unit springs between neighbours and to the walls, damping 0.01.
struct Chain;
impl Dynamics for Chain {
    fn nstates(&self) -> usize {
        2 * M
    }
    fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        let (q, v) = x.split_at(M);
        let (dq, dv) = dx.split_at_mut(M);
        dq.copy_from_slice(v);
        for i in 0..M {
            let left = if i > 0 { q[i - 1] } else { 0.0 };
            let right = if i + 1 < M { q[i + 1] } else { 0.0 };
            dv[i] = left - 2.0 * q[i] + right - 0.01 * v[i];
        }
    }
}
impl Jacobian for Chain {
    fn jacobian_into(&self, _t: f64, _x: &[f64], _p: &[f64], jac: &mut [f64]) {
        let n = 2 * M;
        jac.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..M {
            jac[i * n + M + i] = 1.0;
            let r = (M + i) * n;
            jac[r + i] = -2.0;
            if i > 0 {
                jac[r + i - 1] = 1.0;
            }
            if i + 1 < M {
                jac[r + i + 1] = 1.0;
            }
            jac[r + M + i] = -0.01;
        }
    }
}

fn time<I: Integrator>(integ: &I, x0: &[f64], reps: usize) {
    let mut best = f64::INFINITY;
    let mut sol = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let s = integ
            .solve_with_jacobian(&Chain, &[], (0.0, 10.0), x0, Output::Final, &[])
            .expect("chain integrates");
        best = best.min(t0.elapsed().as_secs_f64());
        sol = Some(s);
    }
    let s = sol.expect("at least one run");
    println!(
        "| {} | {:.3} | {} | {} | {} | {:.2} |",
        integ.name(),
        best * 1e3,
        s.stats.steps,
        s.stats.rejected,
        s.stats.rhs_evals,
        best / s.stats.rhs_evals as f64 * 1e6
    );
}

fn main() {
    let mut x0 = vec![0.0; 2 * M];
    x0[0] = 0.1;
    x0[M + 3] = 0.5;
    let opts = OdeOptions::with_tolerances(1e-8, 1e-10);
    println!("20-state spring chain, t in [0, 10] s, rtol 1e-8, atol 1e-10 (best of 20 runs)\n");
    println!(
        "| method | wall ms | steps | rejected | RHS calls | us per RHS call (all included) |"
    );
    println!("|---|---|---|---|---|---|");
    time(&Dop853::new(opts), &x0, 20);
    time(&Dopri5::new(opts), &x0, 20);
    time(&Radau5::new(opts), &x0, 20);
    time(&Rk4::new(2000), &x0, 20);
    println!(
        "\npeer: solve_ivp RK45 overhead ~7-8 us per RHS call (BASELINE.md 2ii, PyDy Cython row)"
    );
}
