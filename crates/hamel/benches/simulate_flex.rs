//! End-to-end simulation benchmark: the free-flying flexible body with 8 lumped masses and
//! N = 4 modes (6 + 4 DOF, 20 states), derived by Lagrange from the peer benchmark's own model
//! file (crates/hamel-mech/benches/data/flex-4.toml, made by ../shared/peer-bench), compiled
//! to a tape, and integrated for 10 s with DOP853 at rtol 1e-8, atol 1e-10 — the settings of
//! peer benchmark 2ii (BASELINE.md: solve_ivp RK45 with PyDy's Cython backend 0.50 s,
//! lambdify(cse) 18.0 s; 21 476 RHS calls).
//!
//! Initial state and parameters as numeric.py: x = y = z = 0, (psi, theta, phi) = (0.1, 0.05,
//! 0.2) rad, eta_i = 0.01; x' = 50 m/s, z' = −2 m/s, (psi', theta', phi') = (0.05, 0.1, 0.2)
//! rad/s; m_p = 10 kg, g = 9.81, k = 5334, 59560, 82133, 236260 N/m. The run also reports
//! the relative energy drift (peers: 3.5e-10).
//!
//! `cargo bench -p hamel --bench simulate_flex`

use hamel::session::{ModelSpec, Session};
use hamel_num::ode::{Dop853, Dopri5, Integrator, OdeOptions, Output};
use hamel_num::Dynamics;
use hamel_sym::compile::Tape;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../hamel-mech/benches/data/flex-4.toml"
    );
    let mut set: Vec<(String, f64)> = (1..=8).map(|p| (format!("m{p}"), 10.0)).collect();
    set.push(("g".into(), 9.81));
    for (i, k) in [5334.0, 59560.0, 82133.0, 236260.0].iter().enumerate() {
        set.push((format!("k{}", i + 1), *k));
    }
    let t0 = Instant::now();
    let mut spec = ModelSpec::new(path);
    spec.set = set;
    spec.jacobian = false;
    let s = Session::load(&spec).expect("flex-4 loads");
    let t_load = t0.elapsed().as_secs_f64();
    let mut init: Vec<(String, f64)> = vec![
        ("psi".into(), 0.1),
        ("theta".into(), 0.05),
        ("phi".into(), 0.2),
        ("x'".into(), 50.0),
        ("z'".into(), -2.0),
        ("psi'".into(), 0.05),
        ("theta'".into(), 0.1),
        ("phi'".into(), 0.2),
    ];
    for i in 1..=4 {
        init.push((format!("eta{i}"), 0.01));
    }
    let x0 = s.initial_state(&init).unwrap();
    let p = s.params.clone();
    let sys = &s.compiled;

    // energy E = T + V as a compiled expression, for the drift check
    let energy = {
        let mut ctx_copy = s.ctx.clone();
        let ctx = &mut ctx_copy;
        let e = ctx.add(s.system.kinetic, s.system.potential);
        let mut inputs = vec![ctx.time()];
        inputs.extend_from_slice(&s.eom.coordinates);
        inputs.extend_from_slice(&s.eom.speeds);
        inputs.extend_from_slice(&s.eom.parameters);
        Tape::compile(ctx, &inputs, &[e]).unwrap()
    };
    let e_at = |x: &[f64]| {
        let mut inp = vec![0.0];
        inp.extend_from_slice(x);
        inp.extend_from_slice(&p);
        energy.eval_to_vec(&inp)[0]
    };

    // one right-hand side
    let mut dx = vec![0.0; sys.nstates()];
    let reps = 20_000;
    let mut per = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..reps {
            sys.rhs_into(0.0, &x0, &p, &mut dx);
        }
        per.push(t.elapsed().as_secs_f64() / reps as f64 * 1e6);
    }
    let rhs_us = median(per);

    let opts = OdeOptions {
        rtol: 1e-8,
        atol: 1e-10,
        ..OdeOptions::default()
    };
    let mut rows = Vec::new();
    for (name, method) in [("DOP853", 0), ("DOPRI5", 1)] {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..5 {
            let t = Instant::now();
            let sol = if method == 0 {
                Dop853::new(opts).solve(sys, &p, (0.0, 10.0), &x0, Output::Final, &[])
            } else {
                Dopri5::new(opts).solve(sys, &p, (0.0, 10.0), &x0, Output::Final, &[])
            }
            .expect("integrates");
            times.push(t.elapsed().as_secs_f64());
            last = Some(sol);
        }
        let sol = last.unwrap();
        let drift = (e_at(&sol.x_final) - e_at(&x0)).abs() / e_at(&x0).abs();
        rows.push((
            name,
            median(times),
            sol.stats.rhs_evals,
            sol.stats.steps,
            drift,
        ));
    }

    println!("flexible body, 8 masses, N = 4 modes (20 states), 10 s, rtol 1e-8, atol 1e-10");
    println!(
        "derive + compile (Lagrange, from flex-4.toml): {:.3} s; ops after CSE: {} per RHS + {} once per parameter set [SymPy after cse: 18 112]",
        t_load,
        sys.op_count(),
        sys.parameter_op_count()
    );
    println!("one RHS (M, f, LU solve): {rhs_us:.2} us   [peers: PyDy Cython 14.9-22.7 us, lambdify(cse) 594-953 us]");
    println!(
        "{:<28} {:>10} {:>10} {:>8} {:>12}",
        "variant", "wall [s]", "RHS calls", "steps", "energy drift"
    );
    for (name, t, n, st, d) in &rows {
        println!(
            "{:<28} {:>10.4} {:>10} {:>8} {:>12.2e}",
            format!("hamel {name}"),
            t,
            n,
            st,
            d
        );
    }
    println!(
        "{:<28} {:>10.4} {:>10} {:>8} {:>12}",
        "peer: PyDy Cython + RK45", 0.499, 21476, 3496, "3.5e-10"
    );
    println!(
        "{:<28} {:>10.4} {:>10} {:>8} {:>12}",
        "peer: lambdify(cse) + RK45", 18.0, 21476, 3496, "3.5e-10"
    );
    println!("target: < 0.05 s");
}
