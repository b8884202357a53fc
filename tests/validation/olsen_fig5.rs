//! Figure 5 (Olsen 1999): the smallest rocking amplitude that makes the sprung pendulum
//! unstable against the frequency ratio rho = omega_n/omega, for the damping that reproduces
//! figure 4 (2 mu = 0.02 in tau = omega t, i.e. zeta tied to 0.01/rho), and Olsen's conclusion
//! (coupling matters for flexible frequencies up to about 1.3-1.5 times the rigid-body one).

use crate::common::{log_multiplier, mathieu, params, rocked};
use hamel::analysis::compose::{boundary_curve, BoundaryCurve, BoundaryCurveSpec};
use hamel::analysis::floquet::FloquetSettings;
use hamel_num::boundary::BoundaryOptions;
use hamel_num::sweep::ParamRange;

const FIRST_ORDER: &str = "sqrt((8*(rho^2 - 1) - 4*sqrt((rho^2 - 1)^2 - 12*(zeta*rho)^2))/3)";

fn curve(lo: f64, hi: f64, n: usize) -> BoundaryCurve {
    let s = rocked(&[]);
    let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
    let p = params(&s, &[]);
    let spec = BoundaryCurveSpec {
        outer: ("rho".into(), ParamRange::new(lo, hi, n)),
        inner: ("theta0".into(), 0.001, 3.0),
        ties: vec![("zeta".into(), "0.01/rho".into())],
        references: vec![("first order".into(), FIRST_ORDER.into())],
        boundary: BoundaryOptions {
            samples: 121,
            ..BoundaryOptions::default()
        },
    };
    boundary_curve(&FloquetSettings::default(), &s, &x0, &p, &spec).unwrap()
}

/// Each computed critical amplitude is a neutral point of the *normalised* Mathieu equation
/// (the built-in `mathieu` model, an independent set of equations and time scale) with
/// a = rho^2 - theta0^2/2, q = theta0^2/4, mu = 0.01: ln max|mu| = 0 there to 1e-6.
fn check_on_mathieu(rho: f64, th: f64) {
    let m = mathieu(&[]);
    let (a, q) = (rho * rho - th * th / 2.0, th * th / 4.0);
    let lm = log_multiplier(&m, &[("a", a), ("q", q), ("mu", 0.01)]);
    assert!(lm.abs() < 1e-6, "rho = {rho}, theta0 = {th}: ln|mu| = {lm}");
}

/// At Olsen's ratios 1.3 and 1.5 (his conclusion 2; the paper gives no numbers): hamel's
/// critical amplitudes 0.9646 rad (55.3 deg) and 1.3035 rad (74.7 deg) are *regression values*
/// computed by hamel (cases/olsen-fig5.toml); the independent check is that each is a neutral
/// point of the separate `mathieu` model to 1e-6, and that they grow monotonically.
#[test]
fn critical_amplitudes_at_olsens_ratios() {
    let bc = curve(1.1, 1.5, 3);
    let want = [0.533552, 0.964591, 1.303453];
    for (i, &rho) in bc.values.iter().enumerate() {
        let th = bc.first_unstable[i].expect("unstable somewhere below 3 rad");
        assert!(
            (th - want[i]).abs() < 1e-5,
            "rho = {rho}: {th} vs {}",
            want[i]
        );
        check_on_mathieu(rho, th);
    }
}

/// At and just above rho = 1: for rho <= 1 the principal region is out of reach at small
/// amplitudes (a = rho^2 - 2q starts below b1 and moves away from it) and the first instability
/// is the a0 region at about 1.5 rad; just above 1 the critical amplitude drops to the first-order
/// minimum theta0^2 = 8 mu (0.2828 rad at rho^2 = 1 + 4 mu); the first-order closed form agrees
/// to 1 % there and has no real value below rho^2 = 1 + 2 sqrt(3) mu.
#[test]
fn behaviour_at_and_just_above_ratio_one() {
    let bc = curve(0.98, 1.06, 5); // 0.98, 1.00, 1.02, 1.04, 1.06
    let th: Vec<f64> = bc.first_unstable.iter().map(|v| v.unwrap()).collect();
    assert!(th[0] > 1.4 && th[1] > 1.4, "{th:?}");
    assert!((th[2] - (8.0f64 * 0.01).sqrt()).abs() < 2e-3, "{th:?}");
    for (i, &t) in th.iter().enumerate().skip(2) {
        let r = bc.references[0].2[i];
        assert!(
            (t - r).abs() < 0.01 * r,
            "rho = {}: {t} vs {r}",
            bc.values[i]
        );
        check_on_mathieu(bc.values[i], t);
    }
    assert!(bc.references[0].2[0].is_nan() && bc.references[0].2[1].is_nan());
    check_on_mathieu(bc.values[1], th[1]);
}
