//! Figure 4 (Olsen 1999): time histories at frequency ratio rho = omega_n/omega = 1.1 for
//! theta0 = 0.53, 0.54, 0.55 rad with "damping 0.02"; the paper: stable at 0.53, unstable at
//! 0.54 and 0.55.
//!
//! Readings of "damping 0.02" (mu: the damping of y'' + 2 mu y' + (a - 2 q cos 2 tau) y = 0 in
//! tau = omega t; the model's zeta is the radial damping ratio, mu = zeta rho):
//! (a) zeta = 0.02; (b) the coefficient of the velocity in normalised time, 2 mu = 0.02;
//! (c) mu = 0.02; (d) structural damping g = 0.02, viscous equivalent at the response frequency
//! omega: zeta = g rho/2. Only (b) and (d) reproduce the paper's verdicts.
//!
//! What is validation and what is not: the verdicts are the paper's words (stable at 0.53,
//! unstable at 0.54 and 0.55); which reading matches them is a *finding* fitted to those words
//! (the `reproduces` flags below record it), not an independent check of the physics. The
//! independent checks are the first-order closed form of each threshold (0.5 %) and the Floquet
//! growth against a long time integration (1 %). The six-digit thresholds are regression
//! values computed by hamel (not published numbers): they guard against silent changes.

use crate::common::{log_multiplier, params, rocked};
use hamel::analysis::boundary::boundaries;
use hamel::analysis::floquet::FloquetSettings;
use hamel::analysis::simulate::{simulate, SimulateOptions};
use hamel_num::boundary::BoundaryOptions;

const RHO: f64 = 1.1;

/// (name, zeta, reproduces the paper)
fn readings() -> [(&'static str, f64, bool); 4] {
    [
        ("(a) zeta = 0.02", 0.02, false),
        ("(b) 2 mu = 0.02", 0.01 / RHO, true),
        ("(c) mu = 0.02", 0.02 / RHO, false),
        ("(d) structural g = 0.02", 0.02 * RHO / 2.0, true),
    ]
}

#[test]
fn verdicts_at_053_054_055_for_each_reading() {
    for (name, zeta, reproduces) in readings() {
        let s = rocked(&[("rho", RHO), ("zeta", zeta)]);
        let v: Vec<bool> = [0.53, 0.54, 0.55]
            .iter()
            .map(|&th| log_multiplier(&s, &[("theta0", th)]) > 0.0)
            .collect();
        let paper = v == [false, true, true];
        assert_eq!(
            paper, reproduces,
            "{name}: unstable at 0.53/0.54/0.55 = {v:?}"
        );
        // every reading is unstable at 0.55 and stable well below
        assert!(v[2], "{name}");
        assert!(log_multiplier(&s, &[("theta0", 0.4)]) < 0.0, "{name}");
    }
}

/// The threshold of each reading (Floquet boundary), and its first-order estimate
/// q^2 - (a - 1)^2 = 4 mu^2 with a = rho^2 - theta0^2/2, q = theta0^2/4 (to 0.5 %).
#[test]
fn thresholds_of_the_readings() {
    let mut found = Vec::new();
    for (name, zeta, _) in readings() {
        let s = rocked(&[("rho", RHO), ("zeta", zeta)]);
        let p = params(&s, &[]);
        let opts = BoundaryOptions {
            samples: 26,
            ..BoundaryOptions::default()
        };
        let rep = boundaries(
            &FloquetSettings::default(),
            &s,
            &[1.0, 0.0],
            &p,
            "theta0",
            0.3,
            0.8,
            &opts,
        )
        .unwrap();
        assert_eq!(rep.crossings.len(), 1, "{name}: {:?}", rep.crossings);
        let th = rep.crossings[0].value;
        // first order: solve (3 s - D)(D - s)... in q: with D = rho^2 - 1,
        // q^2 - (D - 2q)^2 = 4 mu^2  =>  3 q^2 - 4 D q + D^2 + 4 mu^2 = 0, smaller root
        let (d, mu) = (RHO * RHO - 1.0, zeta * RHO);
        let q = (4.0 * d - (16.0 * d * d - 12.0 * (d * d + 4.0 * mu * mu)).sqrt()) / 6.0;
        let th1 = (4.0 * q).sqrt();
        assert!(
            (th - th1).abs() < 5e-3 * th1,
            "{name}: {th} vs first order {th1}"
        );
        found.push((name, th));
    }
    // regression values computed by hamel (Floquet boundary, rtol 1e-11), not published:
    // (a) 0.5477, (b) 0.5336, (c) 0.5446, (d) 0.5352 rad (cases/olsen-fig4.toml)
    let want = [0.547699, 0.533552, 0.544568, 0.535240];
    for ((name, th), w) in found.iter().zip(want) {
        assert!((th - w).abs() < 1e-5, "{name}: {th} vs {w}");
    }
}

/// Floquet growth per period against the growth of a long integration of the linear radial
/// equation (g = 0, r0 = 0) at theta0 = 0.55, reading (b): over 60 periods the ratio
/// r(t + 20 T)/r(t) at period multiples matches |mu_max|^20 to 1 %.
#[test]
fn floquet_growth_rate_matches_long_time_integration() {
    let zeta = 0.01 / RHO;
    let s = rocked(&[("rho", RHO), ("zeta", zeta), ("g", 0.0), ("r0", 0.0)]);
    let lm = log_multiplier(&s, &[("theta0", 0.55)]);
    let p = params(&s, &[("theta0", 0.55)]);
    let omega = 10.0 / RHO;
    let period = 2.0 * std::f64::consts::PI / omega;
    let n = 60;
    // (a hair past n periods: the output grid of `simulate` can round its last time above
    // t_end, which it rejects)
    let mut o = SimulateOptions::until(n as f64 * period * (1.0 + 1e-13));
    o.samples = n + 1; // at period multiples
    o.rtol = 1e-11;
    o.atol = 1e-14;
    let x0 = s.initial_state(&[("r".into(), 0.1)]).unwrap();
    let sim = simulate(&s, &x0, &p, &o).unwrap();
    let r = sim.series(0);
    let rd = sim.series(1);
    // the dominant Floquet solution takes over: the state norm grows by |mu| per period
    let norm = |k: usize| (r[k] * r[k] + (rd[k] / omega).powi(2)).sqrt();
    let growth = (norm(n) / norm(n - 20)).ln() / 20.0;
    assert!(lm > 0.0);
    assert!(
        (growth - lm).abs() < 0.01 * lm,
        "integration {growth} per period vs Floquet {lm}"
    );
}
