//! Newton equilibria: known roots, exact vs finite-difference Jacobians, clear failures.

// index loops mirror the matrix formulas being checked
#![allow(clippy::needless_range_loop)]

mod lin_models;

use hamel_num::equilibrium::{
    equilibrium, equilibrium_exact, EquilibriumError, EquilibriumOptions,
};
use hamel_num::linearize::{linearize, linearize_exact, LinearizeError, LinearizeOptions};
use hamel_num::Dynamics;
use lin_models::TorquedPendulum;

#[test]
fn torqued_pendulum_equilibrium_is_asin_tau() {
    let p = [0.2, 0.6];
    let want = 0.6f64.asin();
    let fd = equilibrium(
        &TorquedPendulum,
        &[1.2, 0.5],
        &p,
        &EquilibriumOptions::default(),
    )
    .unwrap();
    let ex = equilibrium_exact(
        &TorquedPendulum,
        &[1.2, 0.5],
        &p,
        &EquilibriumOptions::default(),
    )
    .unwrap();
    for e in [&fd, &ex] {
        assert!((e.x[0] - want).abs() < 1e-10, "{e:?}");
        assert!(e.x[1].abs() < 1e-10);
        assert!(e.residual <= 1e-10);
        assert!(e.iterations < 10);
    }
    assert_eq!(fd.state_names, vec!["theta", "omega"]);
}

/// f = (x² − 2y, y³ − 8): the root from (1.5, 1.5) is (2, 2) (x > 0 branch).
struct Algebraic;
impl Dynamics for Algebraic {
    fn nstates(&self) -> usize {
        2
    }
    fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0] - 2.0 * x[1];
        dx[1] = x[1].powi(3) - 8.0;
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "y".into()]
    }
}

#[test]
fn nonlinear_algebraic_root() {
    let e = equilibrium(&Algebraic, &[1.5, 1.5], &[], &EquilibriumOptions::default()).unwrap();
    assert!(
        (e.x[0] - 2.0).abs() < 1e-10 && (e.x[1] - 2.0).abs() < 1e-10,
        "{e:?}"
    );
    // a far guess needs the line search; it must still land on a root
    let e = equilibrium(
        &Algebraic,
        &[30.0, -20.0],
        &[],
        &EquilibriumOptions::default(),
    )
    .unwrap();
    assert!(
        (e.x[0].abs() - 2.0).abs() < 1e-9 && (e.x[1] - 2.0).abs() < 1e-9,
        "{e:?}"
    );
}

/// f = (x + y, 2x + 2y): singular Jacobian, the y column depends on x.
struct Degenerate;
impl Dynamics for Degenerate {
    fn nstates(&self) -> usize {
        2
    }
    fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] + x[1] + 1.0;
        dx[1] = 2.0 * x[0] + 2.0 * x[1];
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "y".into()]
    }
}

/// f = x² + 1: no real root.
struct NoRoot;
impl Dynamics for NoRoot {
    fn nstates(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0] + 1.0;
    }
}

#[test]
fn failures_name_the_states() {
    let err = equilibrium(
        &Degenerate,
        &[0.0, 0.0],
        &[],
        &EquilibriumOptions::default(),
    )
    .unwrap_err();
    match &err {
        EquilibriumError::SingularJacobian { state, .. } => assert_eq!(state, "y"),
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("`y`"));
    let err = equilibrium(&NoRoot, &[0.3], &[], &EquilibriumOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            EquilibriumError::NoConvergence { .. } | EquilibriumError::SingularJacobian { .. }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("x0"), "{err}");
    let err = equilibrium(
        &Algebraic,
        &[f64::NAN, 0.0],
        &[],
        &EquilibriumOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("`x`"), "{err}");
    let bad = EquilibriumOptions {
        residual_tolerance: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        equilibrium(&Algebraic, &[1.0, 1.0], &[], &bad),
        Err(EquilibriumError::BadOption {
            name: "residual_tolerance",
            ..
        })
    ));
}

#[test]
fn linearize_matches_exact_jacobian_and_input_matrix() {
    let (x, p) = ([0.4, -0.3], [0.2, 0.6]);
    let fd = linearize(
        &TorquedPendulum,
        0.0,
        &x,
        &p,
        &["tau", "c"],
        &LinearizeOptions::default(),
    )
    .unwrap();
    let ex = linearize_exact(
        &TorquedPendulum,
        0.0,
        &x,
        &p,
        &["tau", "c"],
        &LinearizeOptions::default(),
    )
    .unwrap();
    let want_a = [0.0, 1.0, -0.4f64.cos(), -0.2];
    for k in 0..4 {
        assert!((fd.a.data[k] - want_a[k]).abs() < 1e-9);
        assert_eq!(ex.a.data[k], want_a[k]);
    }
    // B = ∂f/∂(tau, c) = [[0, 0], [1, −ω]]
    let want_b = [0.0, 0.0, 1.0, 0.3];
    for k in 0..4 {
        assert!((fd.b.data[k] - want_b[k]).abs() < 1e-9, "{:?}", fd.b);
    }
    let err = linearize(
        &TorquedPendulum,
        0.0,
        &x,
        &p,
        &["tau", "mass", "zz"],
        &LinearizeOptions::default(),
    )
    .unwrap_err();
    match err {
        LinearizeError::UnknownParameters { unknown, available } => {
            assert_eq!(unknown, vec!["mass", "zz"]);
            assert_eq!(available, vec!["c", "tau"]);
        }
        other => panic!("{other:?}"),
    }
}

/// `x' = exp(1000 x) − 3e216`: root x = ln(3e216)/1000 ≈ 0.49846. Neighbouring floats change
/// `exp(1000 x)` by ~1e-13 relative, so `|f|` cannot fall below ~1e203 and the absolute
/// tolerance 1e-10 alone never converged (NoConvergence). The residual relative to its scale
/// |f'|·|x| is met.
#[test]
fn badly_scaled_residual_converges_relative_to_its_scale() {
    struct Steep;
    impl Dynamics for Steep {
        fn nstates(&self) -> usize {
            1
        }
        fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
            dx[0] = (1000.0 * x[0]).exp() - 3e216;
        }
    }
    let eq = equilibrium(&Steep, &[0.499], &[], &EquilibriumOptions::default()).unwrap();
    let root = 3e216f64.ln() / 1000.0;
    // converged when the Newton step is below step_tolerance = 1e-12 (times max(|x|, 1))
    assert!((eq.x[0] - root).abs() < 1e-12, "{} vs {root}", eq.x[0]);
    assert!(eq.residual > 1e150, "absolute residual {}", eq.residual);
}
