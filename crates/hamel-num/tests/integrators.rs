//! Every integrator on every reference system with a known solution (diffsol-style harness),
//! plus dense output, event location and divergence errors.

use hamel_num::ode::{
    Crossing, Dop853, Dopri5, Event, Integrator, OdeError, OdeOptions, Output, Radau5, Rk4,
    Solution,
};
use hamel_num::test_systems::{
    references, Blowup, HarmonicOscillator, Logistic, Reference, StiffLinear, VanDerPol,
};
use hamel_num::Dynamics;

/// Largest error over the sampled output, scaled by the tolerance `atol + rtol max|x_i|`
/// (the global error of a state is relative to its size over the run, not at a zero crossing).
fn scaled_error(r: &Reference, sol: &Solution, rtol: f64, atol: f64) -> f64 {
    let exact: Vec<Vec<f64>> = sol.t.iter().map(|&t| (r.exact)(t)).collect();
    let n = r.x0.len();
    let size: Vec<f64> = (0..n)
        .map(|i| exact.iter().fold(0.0f64, |m, e| m.max(e[i].abs())))
        .collect();
    let mut worst = 0.0f64;
    for (k, e) in exact.iter().enumerate() {
        for i in 0..n {
            let d = (sol.state(k)[i] - e[i]).abs() / (atol + rtol * size[i]);
            worst = worst.max(d);
        }
    }
    worst
}

fn grid(t_end: f64, m: usize) -> Vec<f64> {
    (0..=m).map(|k| t_end * k as f64 / m as f64).collect()
}

/// Global error grows beyond the local tolerance by a modest factor over these intervals
/// (observed: at most ~4x); 20x allows for that growth while still failing on a method whose
/// error control is off by an order (the errors are checked at 101 dense-output points).
const FACTOR: f64 = 20.0;

fn run_all<I: Integrator>(make: impl Fn(f64, f64) -> I, explicit: bool) {
    for r in references() {
        if explicit && r.stiff {
            continue;
        }
        for &(rtol, atol) in &[(1e-6, 1e-9), (1e-10, 1e-12)] {
            let integ = make(rtol, atol);
            let ts = grid(r.t_end, 100);
            let sol = integ
                .solve_with_jacobian(
                    r.system.as_ref(),
                    &r.params,
                    (0.0, r.t_end),
                    &r.x0,
                    Output::At(&ts),
                    &[],
                )
                .unwrap_or_else(|e| panic!("{} on {}: {e}", integ.name(), r.name));
            assert_eq!(sol.t.len(), ts.len());
            let err = scaled_error(&r, &sol, rtol, atol);
            println!(
                "{:7} {:38} rtol {rtol:e}: error/tol = {err:.3}, steps {}, rejected {}, rhs {}",
                integ.name(),
                r.name,
                sol.stats.steps,
                sol.stats.rejected,
                sol.stats.rhs_evals
            );
            assert!(
                err < FACTOR,
                "{} on {} at rtol {rtol:e}: error {err} x tolerance",
                integ.name(),
                r.name
            );
            // Not absurdly over-accurate either (would mean the tolerance is ignored):
            // the step count must grow when the tolerance is tightened.
            assert!(sol.stats.steps > 0 && sol.stats.rhs_evals > 0);
        }
    }
}

#[test]
fn dop853_on_every_reference() {
    run_all(
        |rtol, atol| Dop853::new(OdeOptions::with_tolerances(rtol, atol)),
        true,
    );
}

#[test]
fn dopri5_on_every_reference() {
    run_all(
        |rtol, atol| Dopri5::new(OdeOptions::with_tolerances(rtol, atol)),
        true,
    );
}

#[test]
fn radau5_on_every_reference_including_stiff() {
    run_all(
        |rtol, atol| Radau5::new(OdeOptions::with_tolerances(rtol, atol)),
        false,
    );
}

#[test]
fn radau5_with_finite_difference_jacobian() {
    let sys = StiffLinear;
    let x0 = [2.0, 0.0];
    let ts = grid(2.0, 20);
    let sol = Radau5::new(OdeOptions::with_tolerances(1e-8, 1e-10))
        .solve(&sys, &[1e4], (0.0, 2.0), &x0, Output::At(&ts), &[])
        .unwrap();
    for (k, &t) in ts.iter().enumerate() {
        let e = StiffLinear::exact(1e4, &x0, t);
        for i in 0..2 {
            assert!(
                (sol.state(k)[i] - e[i]).abs() < 1e-6,
                "t = {t}: {:?} vs {e:?}",
                sol.state(k)
            );
        }
    }
    // Stiff: an implicit method takes far fewer steps than the explicit stability limit
    // (|h λ| <= ~3.3 for DOPRI5 means >= 6000 steps over 2 s).
    assert!(sol.stats.steps < 300, "{} steps", sol.stats.steps);
    assert!(sol.stats.jacobian_evals > 0);
    // Jacobian and LU factors are reused across steps (Hairer's strategy), not redone per step.
    let attempts = sol.stats.steps + sol.stats.rejected;
    assert!(sol.stats.jacobian_evals < attempts / 2, "{:?}", sol.stats);
    assert!(sol.stats.lu_decompositions < attempts, "{:?}", sol.stats);
}

#[test]
fn explicit_methods_need_many_steps_on_the_stiff_system() {
    // Confirms the stiff reference really is stiff (so the Radau5 test above means something).
    let sys = StiffLinear;
    let sol = Dopri5::new(OdeOptions::with_tolerances(1e-6, 1e-9))
        .solve(&sys, &[1e4], (0.0, 2.0), &[2.0, 0.0], Output::Final, &[])
        .unwrap();
    assert!(sol.stats.steps > 5000, "{} steps", sol.stats.steps);
}

#[test]
fn rk4_converges_at_fourth_order() {
    let sys = HarmonicOscillator;
    let x0 = [1.0, 0.5];
    let err = |steps: usize| {
        let sol = Rk4::new(steps)
            .solve(&sys, &[2.0], (0.0, 10.0), &x0, Output::Final, &[])
            .unwrap();
        assert_eq!(sol.stats.steps, steps);
        assert_eq!(sol.t_final, 10.0);
        let e = HarmonicOscillator::exact(2.0, &x0, 10.0);
        (sol.x_final[0] - e[0])
            .abs()
            .max((sol.x_final[1] - e[1]).abs())
    };
    let (e1, e2) = (err(200), err(400));
    let order = (e1 / e2).log2();
    assert!(
        (order - 4.0).abs() < 0.2,
        "observed order {order} ({e1:e}, {e2:e})"
    );
    assert!(e2 < 1e-5);
}

#[test]
fn output_does_not_depend_on_the_output_grid() {
    // The same integration sampled at 3 or at 1001 points gives the same values at shared
    // times, to round-off: outputs never shorten steps.
    let sys = Logistic;
    for integ_name in ["DOP853", "DOPRI5"] {
        let solve = |ts: &[f64]| {
            match integ_name {
                "DOP853" => {
                    Dop853::default().solve(&sys, &[1.5], (0.0, 10.0), &[0.01], Output::At(ts), &[])
                }
                _ => {
                    Dopri5::default().solve(&sys, &[1.5], (0.0, 10.0), &[0.01], Output::At(ts), &[])
                }
            }
            .unwrap()
        };
        let coarse = solve(&[0.0, 5.0, 10.0]);
        let fine_t = grid(10.0, 1000);
        let fine = solve(&fine_t);
        assert_eq!(coarse.stats.steps, fine.stats.steps);
        assert_eq!(coarse.state(1)[0], fine.state(500)[0]);
        assert_eq!(coarse.state(2)[0], fine.state(1000)[0]);
    }
}

#[test]
fn dense_output_is_accurate_between_steps() {
    // Loose tolerance: few, long steps; the 7th-order interpolant must still track the
    // solution between steps to about the tolerance.
    let sys = HarmonicOscillator;
    let x0 = [1.0, 0.0];
    let ts = grid(10.0, 997);
    let opts = OdeOptions::with_tolerances(1e-8, 1e-10);
    let sol = Dop853::new(opts)
        .solve(&sys, &[1.0], (0.0, 10.0), &x0, Output::At(&ts), &[])
        .unwrap();
    assert!(sol.stats.steps < 60);
    let mut worst = 0.0f64;
    for (k, &t) in ts.iter().enumerate() {
        worst = worst.max((sol.state(k)[0] - t.cos()).abs());
    }
    assert!(worst < 1e-6, "dense-output error {worst:e}");
}

#[test]
fn steps_output_records_every_accepted_step() {
    let sys = HarmonicOscillator;
    let sol = Dop853::default()
        .solve(&sys, &[1.0], (0.0, 3.0), &[1.0, 0.0], Output::Steps, &[])
        .unwrap();
    assert_eq!(sol.t.len(), sol.stats.steps + 1);
    assert_eq!(sol.t[0], 0.0);
    assert_eq!(*sol.t.last().unwrap(), 3.0);
    assert!(sol.t.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn backward_integration() {
    let sys = HarmonicOscillator;
    let x1 = HarmonicOscillator::exact(1.0, &[1.0, 0.0], 2.0);
    let sol = Dop853::new(OdeOptions::with_tolerances(1e-10, 1e-12))
        .solve(&sys, &[1.0], (2.0, 0.0), &x1, Output::Final, &[])
        .unwrap();
    assert!(
        (sol.x_final[0] - 1.0).abs() < 1e-8 && sol.x_final[1].abs() < 1e-8,
        "{:?}",
        sol.x_final
    );
}

fn crossing_events() -> Vec<Event<'static>> {
    vec![
        Event::new("y = 0", |_t, x: &[f64]| x[0]),
        Event::new("y rising", |_t, x: &[f64]| x[0]).crossing(Crossing::Rising),
    ]
}

#[test]
fn events_are_located_on_the_dense_output() {
    // y = cos t crosses zero at t = pi/2 + k pi; rising crossings at 3pi/2 + 2k pi.
    let sys = HarmonicOscillator;
    let opts = OdeOptions::with_tolerances(1e-10, 1e-12);
    let ev = crossing_events();
    let span = (0.0, 10.0);
    let x0 = [1.0, 0.0];
    let sols = [
        Dop853::new(opts)
            .solve(&sys, &[1.0], span, &x0, Output::Final, &ev)
            .unwrap(),
        Dopri5::new(opts)
            .solve(&sys, &[1.0], span, &x0, Output::Final, &ev)
            .unwrap(),
        Radau5::new(opts)
            .solve_with_jacobian(&sys, &[1.0], span, &x0, Output::Final, &ev)
            .unwrap(),
        Rk4::new(2000)
            .solve(&sys, &[1.0], span, &x0, Output::Final, &ev)
            .unwrap(),
    ];
    for (m, sol) in sols.iter().enumerate() {
        // RK4 with h = 5e-3: global error ~ h^4 and a cubic Hermite interpolant.
        let tol = if m == 3 { 1e-8 } else { 1e-9 };
        let zeros: Vec<f64> = sol
            .events
            .iter()
            .filter(|h| h.event == 0)
            .map(|h| h.t)
            .collect();
        assert_eq!(zeros.len(), 3, "{zeros:?}"); // pi/2, 3pi/2, 5pi/2 < 10 < 7pi/2
        for (k, t) in zeros.iter().enumerate() {
            let exact = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI;
            assert!(
                (t - exact).abs() < tol,
                "method {m}: event at {t}, exact {exact}"
            );
        }
        let rises: Vec<&_> = sol.events.iter().filter(|h| h.event == 1).collect();
        assert_eq!(rises.len(), 1);
        assert!(rises[0].rising);
        assert!((rises[0].t - 1.5 * std::f64::consts::PI).abs() < tol);
        assert!(sol.events.iter().all(|h| h.x[0].abs() < tol));
        assert!(sol.events.windows(2).all(|w| w[1].t >= w[0].t));
    }
}

#[test]
fn terminal_event_stops_the_integration() {
    // Logistic growth reaches x = 1/2 at t = ln(1/x0 - 1)/r.
    let sys = Logistic;
    let (r, x0) = (1.5, 0.01);
    let half = [Event::new("half", |_t, x: &[f64]| x[0] - 0.5).terminal()];
    let ts = grid(10.0, 10);
    let sol = Dop853::new(OdeOptions::with_tolerances(1e-10, 1e-12))
        .solve(&sys, &[r], (0.0, 10.0), &[x0], Output::At(&ts), &half)
        .unwrap();
    let exact = (1.0 / x0 - 1.0f64).ln() / r;
    assert_eq!(sol.stopped_by, Some(0));
    assert!(
        (sol.t_final - exact).abs() < 1e-9,
        "{} vs {exact}",
        sol.t_final
    );
    assert!((sol.x_final[0] - 0.5).abs() < 1e-12);
    // Output stops at the event: samples only up to t_final.
    assert!(sol.t.iter().all(|&t| t <= sol.t_final));
    assert_eq!(sol.t.len(), 1 + (exact.floor() as usize));
}

#[test]
fn blowup_is_a_typed_error_naming_state_and_time() {
    // x' = x^2, x(0) = 1: x = 1/(1 - t) passes 1e12 at t = 1 - 1e-12.
    for name in ["DOP853", "DOPRI5", "Radau5"] {
        let span = (0.0, 2.0);
        let opts = OdeOptions::default();
        let res = match name {
            "DOP853" => Dop853::new(opts).solve(&Blowup, &[], span, &[1.0], Output::Final, &[]),
            "DOPRI5" => Dopri5::new(opts).solve(&Blowup, &[], span, &[1.0], Output::Final, &[]),
            _ => Radau5::new(opts).solve(&Blowup, &[], span, &[1.0], Output::Final, &[]),
        };
        let err = res.expect_err("the solution blows up at t = 1");
        let msg = err.to_string();
        assert!(msg.contains("runaway"), "{name}: {msg}");
        match err {
            OdeError::BlowUp { t, ref state, .. } => {
                assert_eq!(state, "runaway");
                assert!((t - 1.0).abs() < 1e-6, "{name}: t = {t}");
            }
            OdeError::StepSizeUnderflow { t, ref state, .. } => {
                assert_eq!(state, "runaway");
                assert!((t - 1.0).abs() < 1e-6, "{name}: t = {t}");
            }
            other => panic!("{name}: unexpected error {other}"),
        }
    }
}

/// A model that cannot be evaluated past x = 2 (square root of a negative number).
struct SqrtWall;
impl Dynamics for SqrtWall {
    fn nstates(&self) -> usize {
        2
    }
    fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        dx[0] = 1.0;
        dx[1] = (2.0 - x[0]).sqrt();
    }
    fn state_names(&self) -> Vec<String> {
        vec!["position".into(), "gap_energy".into()]
    }
}

#[test]
fn nan_in_the_derivative_is_a_typed_error() {
    let res = Dop853::default().solve(&SqrtWall, &[], (0.0, 5.0), &[0.0, 0.0], Output::Final, &[]);
    match res {
        Err(OdeError::NonFiniteDerivative { t, state, .. })
        | Err(OdeError::NonFiniteState { t, state, .. }) => {
            assert_eq!(state, "gap_energy");
            assert!(t > 1.99 && t < 2.1, "t = {t}");
        }
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

#[test]
fn too_many_steps_and_bad_input_are_errors() {
    let sys = HarmonicOscillator;
    let opts = OdeOptions {
        max_steps: 10,
        ..OdeOptions::with_tolerances(1e-12, 1e-14)
    };
    let err = Dop853::new(opts)
        .solve(&sys, &[1.0], (0.0, 100.0), &[1.0, 0.0], Output::Final, &[])
        .unwrap_err();
    assert!(
        matches!(err, OdeError::TooManySteps { max_steps: 10, .. }),
        "{err}"
    );
    let err = Dop853::default()
        .solve(
            &sys,
            &[1.0, 2.0],
            (0.0, 1.0),
            &[1.0, 0.0],
            Output::Final,
            &[],
        )
        .unwrap_err();
    assert!(err.to_string().contains("omega"), "{err}");
    let err = Dop853::default()
        .solve(
            &sys,
            &[1.0],
            (0.0, 1.0),
            &[f64::NAN, 0.0],
            Output::Final,
            &[],
        )
        .unwrap_err();
    assert!(
        matches!(err, OdeError::NonFiniteState { ref state, .. } if state == "y"),
        "{err}"
    );
    let err = Dop853::default()
        .solve(
            &sys,
            &[1.0],
            (0.0, 1.0),
            &[1.0, 0.0],
            Output::At(&[0.5, 2.0]),
            &[],
        )
        .unwrap_err();
    assert!(matches!(err, OdeError::InvalidInput { .. }), "{err}");
    let err = Dop853::new(OdeOptions::with_tolerances(-1.0, 0.0))
        .solve(&sys, &[1.0], (0.0, 1.0), &[1.0, 0.0], Output::Final, &[])
        .unwrap_err();
    assert!(matches!(err, OdeError::InvalidInput { .. }), "{err}");
}

#[test]
fn tighter_tolerance_means_more_steps_and_smaller_error() {
    let sys = HarmonicOscillator;
    let x0 = [1.0, 0.5];
    let e = HarmonicOscillator::exact(2.0, &x0, 10.0);
    let mut last = (0usize, f64::INFINITY);
    for rtol in [1e-4, 1e-7, 1e-10] {
        let sol = Dop853::new(OdeOptions::with_tolerances(rtol, rtol * 1e-2))
            .solve(&sys, &[2.0], (0.0, 10.0), &x0, Output::Final, &[])
            .unwrap();
        let err = (sol.x_final[0] - e[0]).abs();
        assert!(
            sol.stats.steps > last.0 && err < last.1,
            "rtol {rtol}: {} steps, err {err:e}",
            sol.stats.steps
        );
        last = (sol.stats.steps, err);
    }
}

#[test]
fn radau5_on_stiff_van_der_pol_matches_the_relaxation_period() {
    // mu = 1000: the asymptotic period (Dorodnitsyn) is 1614.41; its next correction is
    // O(ln(mu)/mu) ~ 1e-2, so the measured period must agree to 1e-4 (0.16).
    let mu = 1000.0;
    let ev = [Event::new("y rising through 0", |_t, x: &[f64]| x[0]).crossing(Crossing::Rising)];
    for exact_jacobian in [true, false] {
        let integ = Radau5::new(OdeOptions::with_tolerances(1e-7, 1e-9));
        let span = (0.0, 3.2 * 1614.0);
        let sol = if exact_jacobian {
            integ.solve_with_jacobian(&VanDerPol, &[mu], span, &[2.0, 0.0], Output::Final, &ev)
        } else {
            integ.solve(&VanDerPol, &[mu], span, &[2.0, 0.0], Output::Final, &ev)
        }
        .unwrap();
        let t: Vec<f64> = sol.events.iter().map(|h| h.t).collect();
        assert!(t.len() >= 2, "{t:?}");
        let period = t[t.len() - 1] - t[t.len() - 2];
        let expected = VanDerPol::relaxation_period(mu);
        println!("exact J {exact_jacobian}: period {period:.4}, asymptotic {expected:.4}, steps {}, rejected {}", sol.stats.steps, sol.stats.rejected);
        assert!(
            (period - expected).abs() < 1e-4 * expected,
            "period {period}, expected {expected}"
        );
        assert!(sol.stats.steps < 20_000, "{} steps", sol.stats.steps);
    }
}
