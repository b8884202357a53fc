//! Floquet analysis against published Mathieu characteristic values, Liouville's formula,
//! long-time growth, shooting for a forced orbit with a closed form, and error cases.
//!
//! Reference: M. Abramowitz & I. A. Stegun (eds.), *Handbook of Mathematical Functions*,
//! NBS AMS 55 (1964), Table 20.1 "Characteristic values, joining factors, some critical
//! values" (Blanch & Rhodes), characteristic values a_r(q), b_r(q) to 9 decimals, for the
//! Mathieu equation y'' + (a - 2q cos 2t) y = 0. Every tabulated value used here is also
//! recomputed below by an independent method (eigenvalues of the truncated tridiagonal
//! matrices of the Fourier-coefficient recurrences, by Sturm bisection).

use hamel_num::floquet::{
    check_period, floquet, floquet_with_jacobian, FloquetError, FloquetMethod, FloquetOptions,
    ShootingOptions, Stability,
};
use hamel_num::ode::{Dop853, Integrator, OdeOptions, Output};
use hamel_num::test_systems::{ForcedDuffing, Mathieu};
use hamel_num::{Dynamics, Jacobian, Periodic};
use std::f64::consts::PI;

/// Tight options for the 1e-9 checks.
fn tight() -> FloquetOptions {
    FloquetOptions {
        method: FloquetMethod::Adaptive(OdeOptions::with_tolerances(1e-13, 1e-15)),
        ..FloquetOptions::for_periodic(&Mathieu, &[0.0, 0.0, 0.0])
    }
}

// ---------- independent method: characteristic values from the Fourier recurrences ----------

/// Eigenvalues (ascending) of the symmetric tridiagonal matrix (diag d, off-diagonal e) by
/// Sturm-sequence bisection.
fn tridiagonal_eigenvalues(d: &[f64], e: &[f64]) -> Vec<f64> {
    let n = d.len();
    let count_below = |x: f64| {
        // number of eigenvalues < x
        let mut c = 0;
        let mut q = d[0] - x;
        if q < 0.0 {
            c += 1;
        }
        for i in 1..n {
            let qq = if q == 0.0 { 1e-300 } else { q };
            q = d[i] - x - e[i - 1] * e[i - 1] / qq;
            if q < 0.0 {
                c += 1;
            }
        }
        c
    };
    let bound = d.iter().zip(0..).map(|(di, i)| {
        let left = if i > 0 { e[i - 1].abs() } else { 0.0 };
        let right = if i < n - 1 { e[i].abs() } else { 0.0 };
        (di - left - right, di + left + right)
    });
    let (lo, hi) = bound.fold((f64::MAX, f64::MIN), |(l, h), (a, b)| (l.min(a), h.max(b)));
    (0..n)
        .map(|k| {
            let (mut a, mut b) = (lo - 1.0, hi + 1.0);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if count_below(m) > k {
                    b = m;
                } else {
                    a = m;
                }
            }
            0.5 * (a + b)
        })
        .collect()
}

/// Characteristic values of y'' + (a - 2q cos 2t) y = 0 from the recurrences of the Fourier
/// coefficients (A&S 20.2.5-20.2.20), truncated at 40 terms.
/// kind: 0 = a_{2r} (cos 2kt), 1 = a_{2r+1} (cos (2k+1)t), 2 = b_{2r+1} (sin (2k+1)t),
/// 3 = b_{2r+2} (sin 2kt).
fn characteristic(kind: u8, q: f64, index: usize) -> f64 {
    let m = 40;
    let (d, e): (Vec<f64>, Vec<f64>) = match kind {
        0 => {
            let d = (0..m).map(|k| (2 * k * 2 * k) as f64).collect();
            let e = (0..m - 1)
                .map(|k| if k == 0 { 2f64.sqrt() * q } else { q })
                .collect();
            (d, e)
        }
        1 | 2 => {
            let s = if kind == 1 { 1.0 } else { -1.0 };
            let d = (0..m)
                .map(|k| ((2 * k + 1) * (2 * k + 1)) as f64 + if k == 0 { s * q } else { 0.0 })
                .collect();
            (d, vec![q; m - 1])
        }
        _ => (
            (1..=m).map(|k| (2 * k * 2 * k) as f64).collect(),
            vec![q; m - 1],
        ),
    };
    tridiagonal_eigenvalues(&d, &e)[index]
}

/// (name, q, tabulated value, kind, index, multiplier sign) from A&S Table 20.1, 9 decimals.
///
/// Note on provenance: the values handed to us with the task (A&S Table 20.1 as transcribed)
/// were b1(1) = -0.110248816, b2(1) = 3.917024772, a2(1) = 4.371300982, a0(5) = -5.800046020
/// (these four agree with the independent recurrence to 1e-9 but look truncated rather than
/// rounded), and b1(5) = -5.790080720, a1(5) = 1.858191487, which disagree with both
/// independent computations here (the recurrence eigenvalues and the Floquet trace) by 1.2e-7
/// and 3.9e-6: transcription errors. The table below holds the correctly rounded values; the
/// test `transcribed_values_that_are_wrong` shows the Floquet trace rejects the two bad ones.
const TABLE_20_1: &[(&str, f64, f64, u8, usize, f64)] = &[
    ("a0", 1.0, -0.455138604, 0, 0, 1.0),
    ("b1", 1.0, -0.110248817, 2, 0, -1.0),
    ("a1", 1.0, 1.859108073, 1, 0, -1.0),
    ("b2", 1.0, 3.917024773, 3, 0, 1.0),
    ("a2", 1.0, 4.371300983, 0, 1, 1.0),
    ("a0", 5.0, -5.800046021, 0, 0, 1.0),
    ("b1", 5.0, -5.790080599, 2, 0, -1.0),
    ("a1", 5.0, 1.858187542, 1, 0, -1.0),
    ("b2", 5.0, 2.099460445, 3, 0, 1.0),
    ("a2", 5.0, 7.449109740, 0, 1, 1.0),
];

#[test]
fn transcribed_values_that_are_wrong() {
    // At b1(5) = -5.790080720 and a1(5) = 1.858191487 (as transcribed) the trace is far from
    // -2 (beyond what 9-decimal rounding allows), while at the recurrence values it is -2.
    let opts = tight();
    for &(a_bad, q, kind) in &[(-5.790080720, 5.0, 2u8), (1.858191487, 5.0, 1u8)] {
        let a_good = characteristic(kind, q, 0);
        let tr = |a: f64| {
            let r = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[a, q, 0.0], &opts).unwrap();
            r.monodromy[0] + r.monodromy[3]
        };
        let (bad, good) = (tr(a_bad), tr(a_good));
        println!("q = {q}: trace at transcribed {a_bad} = {bad:.12}, at recurrence {a_good:.12} = {good:.12}");
        assert!((good + 2.0).abs() < 1e-9);
        assert!((bad + 2.0).abs() > 1e-6);
    }
}

#[test]
fn table_20_1_agrees_with_the_recurrence_eigenvalues() {
    let mut bad = Vec::new();
    for &(name, q, a_table, kind, index, _) in TABLE_20_1 {
        let a = characteristic(kind, q, index);
        println!("{name}({q}): recurrence {a:.13}, table {a_table:.9}");
        if (a - a_table).abs() >= 6e-10 {
            bad.push(format!("{name}({q}): recurrence {a:.12}, table {a_table}"));
        }
    }
    assert!(bad.is_empty(), "{bad:?}");
    for &(name, q, a_table, kind, index, _) in TABLE_20_1 {
        let a = characteristic(kind, q, index);
        // The table is rounded to 9 decimals.
        assert!(
            (a - a_table).abs() < 6e-10,
            "{name}({q}): recurrence {a:.12}, table {a_table}"
        );
    }
}

#[test]
fn mathieu_multiplier_is_plus_or_minus_one_at_characteristic_values() {
    let opts = tight();
    for &(name, q, a_table, kind, index, sign) in TABLE_20_1 {
        let a = characteristic(kind, q, index);
        let r = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[a, q, 0.0], &opts).unwrap();
        let trace = r.monodromy[0] + r.monodromy[3];
        println!(
            "{name}({q}) = {a:.12}: trace = {trace:.13}, steps {}",
            r.stats.steps
        );
        assert!(
            (trace - 2.0 * sign).abs() < 1e-9,
            "{name}({q}): trace {trace}, expected {}",
            2.0 * sign
        );
        // A double multiplier ±1 (det = 1, Jordan block): its computed modulus is 1 only to
        // about sqrt(trace error) ~ 1e-5, so no Marginal/Unstable verdict is asserted here.
        assert!((r.max_abs_multiplier - 1.0).abs() < 1e-4);
        // At the tabulated (rounded) value the trace moves by |d tr/da| * 5e-10 at most.
        let r2 = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[a_table, q, 0.0], &opts).unwrap();
        let da = 1e-6;
        let r3 =
            floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[a_table + da, q, 0.0], &opts).unwrap();
        let slope =
            ((r3.monodromy[0] + r3.monodromy[3]) - (r2.monodromy[0] + r2.monodromy[3])) / da;
        let trace2 = r2.monodromy[0] + r2.monodromy[3];
        assert!(
            (trace2 - 2.0 * sign).abs() < 1e-9 + slope.abs() * 5e-10,
            "{name}({q}) at table value: trace {trace2}, slope {slope}"
        );
    }
}

#[test]
fn liouville_identity_for_damped_mathieu() {
    // det M = exp(∫ tr A dt) = exp(-2 mu pi) for every a, q.
    let opts = tight();
    for &(a, q, mu) in &[
        (1.0, 1.0, 0.02),
        (4.0, 3.0, 0.1),
        (-0.5, 0.5, 0.3),
        (8.0, 5.0, 0.05),
    ] {
        let r = floquet_with_jacobian(&Mathieu, &[0.3, -0.2], &[a, q, mu], &opts).unwrap();
        let exact = (-2.0 * mu * PI).exp();
        assert!(
            (r.det_monodromy - exact).abs() < 1e-10 * exact,
            "a={a} q={q}: det {} vs {exact}",
            r.det_monodromy
        );
        assert!((r.trace_integral + 2.0 * mu * PI).abs() < 1e-12);
        assert!(r.liouville_error() < 1e-10);
        // Product of multipliers = det M.
        let prod = r.multipliers[0] * r.multipliers[1];
        assert!((prod.re - exact).abs() < 1e-9 && prod.im.abs() < 1e-9);
    }
}

#[test]
fn growth_rate_matches_long_time_integration_in_an_unstable_cell() {
    // a = 1, q = 1 lies between b1(1) = -0.11 and a1(1) = 1.86: first instability tongue.
    let (a, q, mu) = (1.0, 1.0, 0.02);
    let r = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[a, q, mu], &tight()).unwrap();
    assert_eq!(r.stability, Stability::Unstable);
    let rate = r.exponents[0].re;
    assert!(rate > 0.1, "growth rate {rate}");
    // Independent: integrate y for 30 periods and measure the growth over the last 10.
    let ts: Vec<f64> = (0..=30).map(|k| k as f64 * PI).collect();
    let opts = OdeOptions {
        blowup_bound: f64::INFINITY,
        ..OdeOptions::with_tolerances(1e-12, 1e-14)
    };
    let sol = Dop853::new(opts)
        .solve(
            &Mathieu,
            &[a, q, mu],
            (0.0, 30.0 * PI),
            &[1.0, 0.0],
            Output::At(&ts),
            &[],
        )
        .unwrap();
    let norm = |k: usize| {
        let x = sol.state(k);
        (x[0] * x[0] + x[1] * x[1]).sqrt()
    };
    // Sample once per period: the norm ratio over whole periods is |mu_1|^10 up to (mu2/mu1)^20.
    let measured = (norm(30) / norm(20)).ln() / (10.0 * PI);
    assert!(
        (measured - rate).abs() < 1e-8,
        "long-run rate {measured}, Floquet {rate}"
    );
}

#[test]
fn stability_classification() {
    let opts = tight();
    // Damped, inside a stable region (a = 3, q = 0.5): stable.
    let r = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[3.0, 0.5, 0.02], &opts).unwrap();
    assert_eq!(r.stability, Stability::Stable);
    assert!(r.max_abs_multiplier < 1.0);
    // Same cell undamped: multipliers on the unit circle, marginal.
    let r = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[3.0, 0.5, 0.0], &opts).unwrap();
    assert_eq!(r.stability, Stability::Marginal);
    assert!(
        (r.multipliers[0].norm() - 1.0).abs() < 1e-10
            && (r.multipliers[1].norm() - 1.0).abs() < 1e-10
    );
    // Mathieu q = 0: y'' + a y = 0, multipliers exp(±i sqrt(a) pi).
    let r = floquet_with_jacobian(&Mathieu, &[1.0, 0.0], &[2.0, 0.0, 0.0], &opts).unwrap();
    let ang = 2f64.sqrt() * PI;
    let m = r.multipliers[0];
    assert!(
        (m.re - ang.cos()).abs() < 1e-10 && (m.im.abs() - ang.sin().abs()).abs() < 1e-10,
        "{m}"
    );
    assert!(
        (r.exponents[0].im.abs() - (2.0 * PI - ang) / PI).abs() < 1e-10
            || (r.exponents[0].im.abs() - ang / PI).abs() < 1e-10
    );
}

#[test]
fn finite_difference_jacobian_and_linear_shortcut_agree_with_exact() {
    let p = [2.5, 1.7, 0.05];
    let exact = floquet_with_jacobian(&Mathieu, &[0.0, 0.0], &p, &tight()).unwrap();
    let fd = floquet(&Mathieu, &[0.0, 0.0], &p, &tight()).unwrap();
    let lin = floquet_with_jacobian(
        &Mathieu,
        &[0.0, 0.0],
        &p,
        &FloquetOptions {
            linear_in_states: true,
            ..tight()
        },
    )
    .unwrap();
    for i in 0..4 {
        assert!(
            (fd.monodromy[i] - exact.monodromy[i]).abs() < 1e-8,
            "{:?} vs {:?}",
            fd.monodromy,
            exact.monodromy
        );
        assert!((lin.monodromy[i] - exact.monodromy[i]).abs() < 1e-11);
    }
    // Any base state gives the same monodromy for a linear system.
    let other = floquet_with_jacobian(&Mathieu, &[3.0, -1.0], &p, &tight()).unwrap();
    for i in 0..4 {
        assert!((other.monodromy[i] - exact.monodromy[i]).abs() < 1e-10);
    }
    // Fixed-step DOP853 with 200 steps agrees to well below the chart accuracy.
    let fixed = floquet_with_jacobian(
        &Mathieu,
        &[0.0, 0.0],
        &p,
        &FloquetOptions {
            method: FloquetMethod::FixedStep(200),
            linear_in_states: true,
            ..tight()
        },
    )
    .unwrap();
    assert!(
        (fixed.max_abs_multiplier - exact.max_abs_multiplier).abs()
            < 1e-10 * exact.max_abs_multiplier
    );
}

/// Two uncoupled Mathieu oscillators with different (a, q): a 4-state system, so the
/// multipliers go through the general (faer) eigenvalue path and must be the union of the
/// two 2-state results.
struct TwoMathieu;
impl Dynamics for TwoMathieu {
    fn nstates(&self) -> usize {
        4
    }
    fn nparams(&self) -> usize {
        4
    }
    fn rhs_into(&self, t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        Mathieu.rhs_into(t, &x[..2], &[p[0], p[1], 0.01], &mut dx[..2]);
        Mathieu.rhs_into(t, &x[2..], &[p[2], p[3], 0.01], &mut dx[2..]);
    }
}

#[test]
fn general_size_multipliers_via_eigen_solver() {
    let p = [1.0, 1.0, 3.0, 0.5];
    let opts = FloquetOptions::with_period(PI);
    let both = floquet(&TwoMathieu, &[0.0; 4], &p, &opts).unwrap();
    let first = floquet(&Mathieu, &[0.0; 2], &[p[0], p[1], 0.01], &opts).unwrap();
    let second = floquet(&Mathieu, &[0.0; 2], &[p[2], p[3], 0.01], &opts).unwrap();
    let mut expected: Vec<_> = first
        .multipliers
        .iter()
        .chain(&second.multipliers)
        .cloned()
        .collect();
    for m in &both.multipliers {
        let (k, d) = expected
            .iter()
            .enumerate()
            .map(|(k, e)| (k, (m - e).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(d < 1e-7, "multiplier {m} not found (closest {d:e})");
        expected.remove(k);
    }
    assert!((both.det_monodromy - (-4.0 * 0.01 * PI).exp()).abs() < 1e-8);
    assert!(both.liouville_error() < 1e-8);
}

#[test]
fn shooting_finds_the_closed_form_orbit_of_the_linear_forced_oscillator() {
    // beta = 0: y = A cos wt + B sin wt with a closed form; start the Newton far from it.
    let p = [0.3, 2.0, 0.0, 1.5, 1.2];
    let opts = FloquetOptions {
        shooting: Some(ShootingOptions::default()),
        ..FloquetOptions::for_periodic(&ForcedDuffing, &p)
    };
    let r = floquet_with_jacobian(&ForcedDuffing, &[5.0, -3.0], &p, &opts).unwrap();
    let exact = ForcedDuffing::linear_orbit_start(p[0], p[1], p[3], p[4]);
    assert!(
        (r.orbit_start[0] - exact[0]).abs() < 1e-9 && (r.orbit_start[1] - exact[1]).abs() < 1e-9,
        "{:?} vs {exact:?}",
        r.orbit_start
    );
    assert!(
        r.shooting_iterations >= 1 && r.shooting_iterations <= 3,
        "{} iterations",
        r.shooting_iterations
    );
    // Linear damped oscillator: multipliers exp((-delta/2 ± i wd) T), |mu| = exp(-delta T / 2).
    let t = ForcedDuffing.period(&p);
    assert!((r.max_abs_multiplier - (-p[0] * t / 2.0).exp()).abs() < 1e-9);
}

#[test]
fn shooting_on_the_nonlinear_duffing_oscillator() {
    let p = [0.2, 1.0, 0.5, 0.3, 1.4];
    let opts = FloquetOptions {
        shooting: Some(ShootingOptions::default()),
        ..FloquetOptions::for_periodic(&ForcedDuffing, &p)
    };
    let r = floquet_with_jacobian(&ForcedDuffing, &[0.0, 0.0], &p, &opts).unwrap();
    let t = ForcedDuffing.period(&p);
    // Periodic: an independent integration from the orbit start returns to it after T.
    let sol = Dop853::new(OdeOptions::with_tolerances(1e-12, 1e-14))
        .solve(
            &ForcedDuffing,
            &p,
            (0.0, t),
            &r.orbit_start,
            Output::Final,
            &[],
        )
        .unwrap();
    for i in 0..2 {
        assert!(
            (sol.x_final[i] - r.orbit_start[i]).abs() < 1e-8,
            "{:?} vs {:?}",
            sol.x_final,
            r.orbit_start
        );
    }
    // Liouville: tr J = -delta, det M = exp(-delta T) (nonlinear, so this tests the
    // variational equations along a non-trivial orbit).
    assert!((r.det_monodromy - (-p[0] * t).exp()).abs() < 1e-9);
    assert!(
        r.orbit_start[0].abs() > 0.1,
        "non-trivial orbit {:?}",
        r.orbit_start
    );
    // FD Jacobian reaches the same orbit.
    let fd = floquet(&ForcedDuffing, &[0.0, 0.0], &p, &opts).unwrap();
    assert!((fd.orbit_start[0] - r.orbit_start[0]).abs() < 1e-8);
}

#[test]
fn invalid_periods_are_errors() {
    let p = [1.0, 1.0, 0.0];
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = floquet(&Mathieu, &[0.0, 0.0], &p, &FloquetOptions::with_period(bad)).unwrap_err();
        assert!(matches!(e, FloquetError::InvalidPeriod { .. }), "{e}");
    }
    // Default options carry no period.
    assert!(matches!(
        floquet(&Mathieu, &[0.0, 0.0], &p, &FloquetOptions::default()),
        Err(FloquetError::InvalidPeriod { .. })
    ));
    // pi/2 is not a period of cos 2t; 2 pi is.
    let e = floquet(
        &Mathieu,
        &[0.0, 0.0],
        &p,
        &FloquetOptions {
            check_period: true,
            ..FloquetOptions::with_period(PI / 2.0)
        },
    )
    .unwrap_err();
    match e {
        FloquetError::NotAPeriod { ref state, .. } => assert_eq!(state, "y'"),
        other => panic!("{other}"),
    }
    assert!(check_period(&Mathieu, &[0.0, 0.0], &p, 2.0 * PI).is_ok());
    // Wrong sizes.
    assert!(matches!(
        floquet(&Mathieu, &[0.0], &p, &FloquetOptions::with_period(PI)),
        Err(FloquetError::InvalidInput { .. })
    ));
}

/// A periodic system whose solution blows up within one period.
struct Runaway;
impl Dynamics for Runaway {
    fn nstates(&self) -> usize {
        1
    }
    fn rhs_into(&self, t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        dx[0] = (2.0 + t.cos()) * x[0] * x[0];
    }
    fn state_names(&self) -> Vec<String> {
        vec!["amplitude".into()]
    }
}
impl Jacobian for Runaway {
    fn jacobian_into(&self, t: f64, x: &[f64], _p: &[f64], jac: &mut [f64]) {
        jac[0] = 2.0 * (2.0 + t.cos()) * x[0];
    }
}

#[test]
fn integration_failure_is_reported_with_the_state() {
    let e = floquet_with_jacobian(
        &Runaway,
        &[1.0],
        &[],
        &FloquetOptions::with_period(2.0 * PI),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, FloquetError::Integration(_)), "{msg}");
    assert!(msg.contains("amplitude"), "{msg}");
}
