//! The derived free-flying flexible bodies of the peer benchmark (flex-1 and flex-2: 6 rigid
//! coordinates + 1 or 2 modal coordinates, 8 lumped masses; the model files are
//! `crates/hamel-mech/benches/data/flex-N.toml`, copied from `../shared/peer-bench/`, see the
//! README there) checked against references independent of the compiled code:
//!
//! * the harness of `common/` for Lagrange, Whittaker and Boltzmann–Hamel (the files have no
//!   point masses, so no Olsen): compiled right-hand side against the tree-evaluated residual
//!   and kinematics (1e-10), exact Jacobian against central differences (1e-6);
//! * two derivation methods agree: the compiled accelerations of Lagrange (momenta
//!   differentiated by the chain rule), Whittaker (Christoffel symbols) and Boltzmann–Hamel
//!   (here with the rates as speeds) at random states, to 1e-9 relative;
//! * a conserved quantity: the body is undamped, unforced and autonomous, so the energy
//!   `T + V`, evaluated from the model's own energy expressions by the tree evaluator, must not
//!   drift along an accurate integration (DOP853, rtol 1e-12) of the compiled equations
//!   (1e-9 relative to `T + |V|` over 1 s).

mod common;

use common::{assert_none, jacobian_mismatches, load, random_point, rhs_mismatches, SplitMix64};
use hamel_mech::Method;
use hamel_num::ode::{Dop853, Integrator, OdeOptions, Output};
use hamel_num::Dynamics;
use std::collections::HashMap;

fn flex(n: usize) -> String {
    format!(
        "{}/../hamel-mech/benches/data/flex-{n}.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

const METHODS: [Method; 3] = [Method::Lagrange, Method::Whittaker, Method::Quasi];

#[test]
fn flex_bodies_compiled_rhs_and_jacobian_against_the_tree() {
    for n in [1, 2] {
        let mut rng = SplitMix64::new(0xf1e8 + n as u64);
        for method in METHODS {
            let mut s = load(&flex(n), method, &[], &[]);
            assert!(
                s.system.masses.is_empty(),
                "flex-{n} has energies only (no Olsen)"
            );
            assert_eq!(s.compiled.ndof(), 6 + n);
            let label = format!("flex-{n} ({})", method.name());
            for _ in 0..3 {
                let pt = random_point(&s, &mut rng);
                let compiled = s.compiled.clone();
                assert_none(&label, &rhs_mismatches(&mut s, &compiled, &pt));
                assert_none(&label, &jacobian_mismatches(&label, &compiled, &pt));
            }
        }
    }
}

#[test]
fn flex_body_methods_agree() {
    for n in [1, 2] {
        let sessions: Vec<_> = METHODS
            .iter()
            .map(|&m| {
                let mut spec = hamel::session::ModelSpec::new(flex(n));
                spec.method = m;
                spec.jacobian = false;
                hamel::session::Session::load(&spec).unwrap()
            })
            .collect();
        let names = sessions[0].compiled.state_names();
        for s in &sessions[1..] {
            assert_eq!(s.compiled.state_names(), names, "same speeds (no [quasi])");
            assert_eq!(s.compiled.param_names(), sessions[0].compiled.param_names());
        }
        let mut rng = SplitMix64::new(0xa9e + n as u64);
        for _ in 0..10 {
            let pt = random_point(&sessions[0], &mut rng);
            let reference = sessions[0].compiled.rhs(pt.t, &pt.x, &pt.p);
            let scale = reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for s in &sessions[1..] {
                let dx = s.compiled.rhs(pt.t, &pt.x, &pt.p);
                for i in 0..dx.len() {
                    assert!(
                        (dx[i] - reference[i]).abs() <= 1e-9 * scale,
                        "flex-{n}: {} {} = {} vs lagrange {} at {pt:?}",
                        s.eom.method.name(),
                        names[i],
                        dx[i],
                        reference[i]
                    );
                }
            }
        }
    }
}

#[test]
fn undamped_flex_body_conserves_energy() {
    for n in [1, 2] {
        let mut s = load(&flex(n), Method::Lagrange, &[], &[]);
        assert!(!s.is_time_dependent());
        let mut rng = SplitMix64::new(0xe4e + n as u64);
        let pt = random_point(&s, &mut rng);
        // T and V as the model file gives them, evaluated by the tree evaluator
        let energy = |s: &mut hamel::session::Session, x: &[f64]| -> (f64, f64) {
            let dof = s.eom.ndof();
            let mut vals = HashMap::new();
            for i in 0..dof {
                vals.insert(s.ctx.symbol_id(s.system.coordinates[i]).unwrap(), x[i]);
                vals.insert(s.ctx.symbol_id(s.system.rates[i]).unwrap(), x[dof + i]);
            }
            for (k, &e) in s.eom.parameters.iter().enumerate() {
                vals.insert(s.ctx.symbol_id(e).unwrap(), pt.p[k]);
            }
            let v = s
                .ctx
                .eval_many(&[s.system.kinetic, s.system.potential], &|sym| {
                    vals.get(&sym).copied()
                })
                .unwrap();
            (v[0], v[1])
        };
        assert_eq!(s.system.coordinates, s.eom.coordinates);
        assert_eq!(s.system.rates, s.eom.speeds);
        let ts: Vec<f64> = (0..=10).map(|k| 0.1 * k as f64).collect();
        let sol = Dop853::new(OdeOptions::with_tolerances(1e-12, 1e-12))
            .solve(&s.compiled, &pt.p, (0.0, 1.0), &pt.x, Output::At(&ts), &[])
            .unwrap();
        let (t0, v0) = energy(&mut s, &pt.x);
        let scale = t0 + v0.abs();
        let mut worst = 0.0f64;
        for k in 0..ts.len() {
            let (t, v) = energy(&mut s, sol.state(k));
            worst = worst.max(((t + v) - (t0 + v0)).abs() / scale);
        }
        // the motion is not trivial: the state moved
        let end = sol.state(ts.len() - 1);
        let moved = end
            .iter()
            .zip(&pt.x)
            .fold(0.0f64, |a, (e, x)| a.max((e - x).abs()));
        println!("flex-{n}: energy drift {worst:e} of T + |V| = {scale:e}; state moved {moved}");
        assert!(moved > 0.1, "{moved}");
        assert!(worst < 1e-9, "flex-{n}: energy drift {worst:e}");
        // and the check can fail: the same integration with the modal acceleration eta1''
        // off by a relative 1e-5 drifts by far more than the tolerance
        let eta = s.compiled.ndof() + 6;
        let wrong = Scaled {
            inner: &s.compiled,
            index: eta,
            factor: 1.0 + 1e-5,
        };
        let sol = Dop853::new(OdeOptions::with_tolerances(1e-12, 1e-12))
            .solve(&wrong, &pt.p, (0.0, 1.0), &pt.x, Output::At(&ts), &[])
            .unwrap();
        let wrong_drift = (0..ts.len())
            .map(|k| {
                let (t, v) = energy(&mut s, sol.state(k));
                ((t + v) - (t0 + v0)).abs() / scale
            })
            .fold(0.0f64, f64::max);
        println!("flex-{n}: energy drift with eta1'' off by 1e-5: {wrong_drift:e}");
        assert!(wrong_drift > 1e-8, "{wrong_drift:e}");
    }
}

/// The compiled system with the derivative of state `index` multiplied by `factor`.
struct Scaled<'a> {
    inner: &'a hamel::system::CompiledSystem,
    index: usize,
    factor: f64,
}

impl Dynamics for Scaled<'_> {
    fn nstates(&self) -> usize {
        self.inner.nstates()
    }
    fn nparams(&self) -> usize {
        self.inner.nparams()
    }
    fn rhs_into(&self, t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        self.inner.rhs_into(t, x, p, dx);
        dx[self.index] *= self.factor;
    }
}
