//! Trim with chosen unknowns: closed-form aircraft trim, impossible targets, ineffective
//! unknowns, rank deficiency, exact against finite-difference Jacobians, badly scaled residuals.

// index loops compare vectors component by component
#![allow(clippy::needless_range_loop)]

use hamel_num::test_systems::PointMassAircraft;
use hamel_num::trim::{
    residual_fn, solve_trim, BoundSide, EquilibriumResidual, FailureReason, Slot, Target,
    TrimError, TrimOptions, Unknown,
};
use hamel_num::Dynamics;

const THETA: Slot = Slot::State(3);
const THRUST: Slot = Slot::Param(14);
const ELEVATOR: Slot = Slot::Param(15);
/// Rates of V, γ and q must vanish (θ' = q = 0 holds by the base state).
const LEVEL: [(usize, f64); 3] = [(0, 0.0), (1, 0.0), (2, 0.0)];

fn aircraft_residual(
    p: &[f64],
    v: f64,
    gamma: f64,
    unknowns: &[Slot],
) -> EquilibriumResidual<'static, PointMassAircraft> {
    EquilibriumResidual::new(
        &PointMassAircraft,
        0.0,
        &[v, gamma, 0.0, 0.05],
        p,
        unknowns,
        &LEVEL,
    )
    .unwrap()
}

/// Level flight and a 3° climb against the closed form (PointMassAircraft::trim): θ, T, δe
/// to 1e-9 relative (the solver's tolerances are 1e-10 on the scaled step and residual).
#[test]
fn aircraft_trim_matches_the_closed_form() {
    let p = PointMassAircraft::light_aircraft();
    for (v, gamma) in [(50.0, 0.0), (60.0, 3f64.to_radians()), (35.0, -0.02)] {
        let res = aircraft_residual(&p, v, gamma, &[THETA, THRUST, ELEVATOR]);
        let sol = solve_trim(
            &res,
            &res.unknowns(),
            &res.targets(),
            &TrimOptions::default(),
        )
        .unwrap_or_else(|e| panic!("V = {v}: {e}"));
        let (th, t, de) = PointMassAircraft::trim(&p, v, gamma);
        for (name, exact) in [("theta", th), ("T", t), ("de", de)] {
            let got = sol.get(name).unwrap();
            assert!(
                (got - exact).abs() <= 1e-9 * exact.abs().max(1e-3),
                "V = {v}: {name} = {got}, closed form {exact}"
            );
        }
        assert_eq!(sol.rank, 3);
        assert!(sol.ineffective.is_empty() && sol.free_combinations.is_empty());
        assert!(!sol.exact_jacobian);
        assert!(sol.iterations < 20, "{} iterations", sol.iterations);
        // the residuals really vanish at the solution
        let (x, pp) = res.point(&sol.z);
        let f = PointMassAircraft.rhs(0.0, &x, &pp);
        for (k, r) in sol.residuals.iter().enumerate() {
            assert!(f[k].abs() <= r.tolerance.max(1e-12), "{}: {}", r.name, f[k]);
        }
        assert_eq!(sol.residuals[0].name, "V'");
    }
}

/// Thrust capped at 500 N below the drag of level flight at 50 m/s (931 N by the closed form):
/// `V'` cannot be met, thrust is reported on its upper bound, `gamma'` and `q'` are met.
#[test]
fn impossible_thrust_is_reported_by_name() {
    let p = PointMassAircraft::light_aircraft();
    let (_, t_needed, _) = PointMassAircraft::trim(&p, 50.0, 0.0);
    assert!((t_needed - 931.0).abs() < 1.0, "{t_needed}");
    let res = aircraft_residual(&p, 50.0, 0.0, &[THETA, THRUST, ELEVATOR]);
    let mut u = res.unknowns();
    u[1] = Unknown::new("T", 400.0).bounded(0.0, 500.0);
    match solve_trim(&res, &u, &res.targets(), &TrimOptions::default()) {
        Err(TrimError::NoSolution(f)) => {
            assert!(f.unmet.iter().any(|r| r.name == "V'"), "{f}");
            let names: Vec<&str> = f.culprits.iter().map(|r| r.name.as_str()).collect();
            assert_eq!(names, ["V'"], "{f}");
            // with the other targets met, the deceleration left is (T_max − D)/m
            let expected = (500.0 - t_needed) / 1000.0;
            assert!(
                (f.culprits[0].value - expected).abs() < 1e-6 * expected.abs(),
                "{f}"
            );
            assert_eq!(f.at_bounds.len(), 1);
            assert_eq!(f.at_bounds[0].name, "T");
            assert_eq!(f.at_bounds[0].side, BoundSide::Upper);
            assert_eq!(f.reason, FailureReason::Minimum);
            let text = f.to_string();
            assert!(
                text.contains("`V'`") && text.contains("upper bound"),
                "{text}"
            );
        }
        other => panic!("expected no solution, got {other:?}"),
    }
}

/// `Cmq` multiplies q = 0, so as an unknown (in place of the elevator) it moves nothing:
/// reported as ineffective, and the lift and moment balances cannot both be met.
#[test]
fn ineffective_unknown_is_named() {
    let p = PointMassAircraft::light_aircraft();
    let res = aircraft_residual(&p, 50.0, 0.0, &[THETA, THRUST, Slot::Param(13)]);
    match solve_trim(
        &res,
        &res.unknowns(),
        &res.targets(),
        &TrimOptions::default(),
    ) {
        Err(TrimError::NoSolution(f)) => {
            assert_eq!(f.ineffective, ["Cmq"], "{f}");
            // α alone (through θ) can balance either lift or moment, not both: either of
            // γ' and q' may be given up.
            let names: Vec<&str> = f.culprits.iter().map(|r| r.name.as_str()).collect();
            assert_eq!(names, ["gamma'", "q'"], "{f}");
            let qs = 0.5 * 1.225 * 2500.0 * 16.0;
            // q' met: α = C_m0/(−C_mα) = 0.0625, so γ' = q̄ S C_L/(m V) − g/V remains
            let gamma_rate = qs * (0.3 + 5.0 * 0.0625) / 50_000.0 - 9.81 / 50.0;
            assert!(
                (f.culprits[0].value - gamma_rate).abs() < 1e-6 * gamma_rate,
                "{f}"
            );
            // γ' met: α = (m g/(q̄ S) − C_L0)/C_Lα from the lift balance, q' = q̄ S c C_m / I_y
            let alpha = (9810.0 / qs - 0.3) / 5.0;
            let q_rate = qs * 1.5 * (0.05 - 0.8 * alpha) / 1800.0;
            assert!((f.culprits[1].value - q_rate).abs() < 1e-6 * q_rate, "{f}");
        }
        other => panic!("expected no solution, got {other:?}"),
    }
}

/// `a + b = 1` and `2a + 2b = 3` cannot both hold, and `a − b` changes neither: the failure
/// names both residuals and the combination (1/√2)(a − b).
#[test]
fn rank_deficient_combination_is_named() {
    let r = residual_fn(2, 2, |z, r| {
        r[0] = z[0] + z[1] - 1.0;
        r[1] = 2.0 * z[0] + 2.0 * z[1] - 3.0;
    });
    let u = [Unknown::new("a", 0.0), Unknown::new("b", 0.0)];
    let t = [Target::new("sum"), Target::new("double")];
    match solve_trim(&r, &u, &t, &TrimOptions::default()) {
        Err(TrimError::NoSolution(f)) => {
            assert_eq!(f.unmet.len(), 2, "{f}");
            assert!(f.ineffective.is_empty());
            assert_eq!(f.rank_deficient.len(), 1, "{f}");
            let c = &f.rank_deficient[0].0;
            let h = std::f64::consts::FRAC_1_SQRT_2;
            assert_eq!(c.len(), 2);
            assert!(
                (c[0].1 - h).abs() < 1e-8 && (c[1].1 + h).abs() < 1e-8,
                "{c:?}"
            );
            // residual scales at the guess are 2 and 4 (Σ|∂r/∂z|·1), so the weighted least
            // squares (s − 1)²/4 + (2s − 3)²/16 is least at s = a + b = 5/4
            assert!((f.z[0] + f.z[1] - 1.25).abs() < 1e-9, "{:?}", f.z);
            // each equation alone is solvable: both are culprits
            assert_eq!(f.culprits.len(), 2);
        }
        other => panic!("expected no solution, got {other:?}"),
    }
}

/// Under-determined `x + y = 2` from (0, 0): the minimum-norm step lands on (1, 1) and the
/// free combination (x − y)/√2 is reported. Over-determined but consistent: solved.
#[test]
fn under_and_over_determined() {
    let r = residual_fn(2, 1, |z, r| r[0] = z[0] + z[1] - 2.0);
    let u = [Unknown::new("x", 0.0), Unknown::new("y", 0.0)];
    let sol = solve_trim(&r, &u, &[Target::new("sum")], &TrimOptions::default()).unwrap();
    assert!((sol.z[0] - 1.0).abs() < 1e-12 && (sol.z[1] - 1.0).abs() < 1e-12);
    assert_eq!(sol.rank, 1);
    assert_eq!(sol.free_combinations.len(), 1);
    let over = residual_fn(1, 3, |z, r| {
        r[0] = z[0] * z[0] - 4.0;
        r[1] = z[0] - 2.0;
        r[2] = z[0].powi(3) - 8.0;
    });
    let t = [Target::new("sq"), Target::new("lin"), Target::new("cube")];
    let sol = solve_trim(
        &over,
        &[Unknown::new("x", 3.0)],
        &t,
        &TrimOptions::default(),
    )
    .unwrap();
    assert!((sol.z[0] - 2.0).abs() < 1e-12, "{}", sol.z[0]);
}

/// `exp(1000 z₀) = e⁵⁰⁰` (|r| cannot go below ~1e201 in floating point, so an absolute residual
/// tolerance never converges), `z₁³ + z₀ z₁ = 9`, `sin z₂ = z₁/4`: root (0.5, 2, π/6). The exact
/// and the finite-difference Jacobian paths both reach it within the tolerances (1e-10 on the
/// scaled step and residual: 1e-9 absolute here) and agree to that.
#[test]
fn exact_and_fd_jacobians_agree_on_a_badly_scaled_system() {
    let f = |z: &[f64], r: &mut [f64]| {
        r[0] = (1000.0 * z[0]).exp() - 500f64.exp();
        r[1] = z[1].powi(3) + z[0] * z[1] - 9.0;
        r[2] = z[2].sin() - z[1] / 4.0;
    };
    let jac = |z: &[f64], j: &mut [f64]| {
        j.iter_mut().for_each(|v| *v = 0.0);
        j[0] = 1000.0 * (1000.0 * z[0]).exp();
        j[3] = z[1];
        j[4] = 3.0 * z[1] * z[1] + z[0];
        j[7] = -0.25;
        j[8] = z[2].cos();
    };
    let exact = residual_fn(3, 3, f).with_jacobian(jac);
    let u = [
        Unknown::new("z0", 0.499).with_scale(0.01),
        Unknown::new("z1", 1.5),
        Unknown::new("z2", 0.3),
    ];
    let t = [
        Target::new("exp"),
        Target::new("cubic"),
        Target::new("sine"),
    ];
    let a = solve_trim(&exact, &u, &t, &TrimOptions::default()).unwrap();
    let fd_opts = TrimOptions {
        finite_differences: true,
        ..TrimOptions::default()
    };
    let b = solve_trim(&exact, &u, &t, &fd_opts).unwrap();
    assert!(a.exact_jacobian && !b.exact_jacobian);
    let want = [0.5, 2.0, std::f64::consts::FRAC_PI_6];
    for k in 0..3 {
        assert!((a.z[k] - want[k]).abs() < 1e-9, "exact {:?}", a.z);
        assert!((b.z[k] - want[k]).abs() < 1e-9, "fd {:?}", b.z);
        assert!((a.z[k] - b.z[k]).abs() < 1e-9, "{:?} vs {:?}", a.z, b.z);
    }
    assert!(
        a.residuals[0].value.abs() > 1e150,
        "the exp residual is huge in absolute terms"
    );
}

#[test]
fn malformed_problems_are_refused() {
    let r = residual_fn(1, 1, |z, r| r[0] = z[0]);
    let t = [Target::new("r")];
    let bad = |u: Unknown| solve_trim(&r, &[u], &t, &TrimOptions::default()).unwrap_err();
    assert!(
        matches!(bad(Unknown::new("x", 2.0).bounded(0.0, 1.0)), TrimError::BadProblem(s) if s.contains("outside"))
    );
    assert!(matches!(
        bad(Unknown::new("x", 0.5).bounded(1.0, 0.0)),
        TrimError::BadProblem(_)
    ));
    assert!(matches!(
        bad(Unknown::new("x", f64::NAN)),
        TrimError::BadProblem(_)
    ));
    let nan = residual_fn(1, 1, |_z, r| r[0] = f64::NAN);
    assert!(matches!(
        solve_trim(&nan, &[Unknown::new("x", 0.0)], &t, &TrimOptions::default()),
        Err(TrimError::NonFiniteAtGuess { .. })
    ));
    assert!(matches!(
        solve_trim(
            &r,
            &[Unknown::new("x", 0.0), Unknown::new("y", 0.0)],
            &t,
            &TrimOptions::default()
        ),
        Err(TrimError::BadProblem(_))
    ));
}
