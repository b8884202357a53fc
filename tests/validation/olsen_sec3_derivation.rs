//! Olsen (1999) section 3: the radial equation of the sprung pendulum re-derived by hamel
//! (Lagrange's equations of the built-in model, the angle prescribed), against the hand
//! derivation. From L = m(r'^2 + r^2 theta'^2)/2 - k(r - r0)^2/2 - m g r sin(theta) and
//! D = c r'^2/2, c = 2 zeta m omega_n:
//!     m r'' + c r' + (k - m theta'^2) r = k r0 - m g sin(theta) + F_r.
//! 3.1, theta = Omega t:  omega_eff^2 = k/m - Omega^2 = omega_n^2 - Omega^2, steady radius
//!     r_s = k r0/(k - m Omega^2) (g = 0), divergence at Omega = omega_n.
//! 3.2, theta = theta0 sin(omega t): theta'^2 = theta0^2 omega^2 (1 + cos 2 omega t)/2, so in
//!     tau = omega t with rho = omega_n/omega:  a = rho^2 - theta0^2/2,  q = theta0^2/4,
//!     mu = zeta rho  (y'' + 2 mu y' + (a - 2 q cos 2 tau) y = 0).

use crate::common::params;
use hamel::analysis::boundary::{boundaries, CrossingKind};
use hamel::analysis::compose::mathieu_form;
use hamel::analysis::modes::{modes, ModesSettings};
use hamel::session::{ModelSpec, Session};
use hamel_mech::{BuildOptions, Method};
use hamel_num::boundary::BoundaryOptions;
use hamel_sym::{to_text, Context, ExprId};

/// Derive and linearise the pendulum with `theta = motion`: (ctx, M, C, K) of the r equation.
fn linearised(motion: &str) -> (Context, ExprId, ExprId, ExprId) {
    let model = hamel_mech::builtin::load("sprung-pendulum").unwrap();
    let mut ctx = Context::new();
    let opts = BuildOptions {
        set: vec![],
        prescribe: vec![("theta".into(), motion.into())],
    };
    let sys = model.build(&mut ctx, &opts).unwrap();
    let eom = hamel_mech::derive(&mut ctx, &sys, Method::Lagrange).unwrap();
    let lin = hamel_mech::linearize::linearize(&mut ctx, &eom, &[]).unwrap();
    let (m, c, k) = (lin.mass[0][0], lin.damping[0][0], lin.stiffness[0][0]);
    (ctx, m, c, k)
}

fn eval(ctx: &Context, e: ExprId, vals: &[(&str, f64)]) -> f64 {
    ctx.eval(e, &|s| {
        let n = ctx.symbol_name(s);
        vals.iter().find(|(k, _)| *k == n).map(|(_, v)| *v)
    })
    .unwrap()
}

#[test]
fn constant_rate_effective_frequency_is_omega_n_squared_minus_omega_squared() {
    let (mut ctx, m, _c, k) = linearised("Omega*t");
    let w2 = ctx.div(k, m);
    let w2 = ctx.simplify(w2);
    let text = to_text(&ctx, w2);
    println!("omega_eff^2 = {text}");
    // symbolic identity with the hand result k/m - Omega^2
    let hand = hamel_sym::parse(&mut ctx, "k/m - Omega^2").unwrap();
    assert!(ctx.equivalent(w2, hand), "omega_eff^2 = {text}");
    for vals in [
        [("k", 100.0), ("m", 1.0), ("Omega", 3.0)],
        [("k", 7.0), ("m", 0.3), ("Omega", 5.5)],
    ] {
        let (kk, mm, om) = (vals[0].1, vals[1].1, vals[2].1);
        assert!((eval(&ctx, w2, &vals) - (kk / mm - om * om)).abs() < 1e-12 * kk / mm);
    }
}

#[test]
fn constant_rate_steady_radius_and_divergence() {
    let mut spec = ModelSpec::new("sprung-pendulum");
    spec.prescribe = vec![("theta".into(), "Omega*t".into())];
    spec.set = vec![("Omega".into(), 6.0), ("g".into(), 0.0)];
    let s = Session::load(&spec).unwrap();
    let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
    let p = params(&s, &[]);
    let rep = modes(&s, &x0, &p, &ModesSettings::default()).unwrap();
    // r_s = k r0/(k - m Omega^2) = 100/(100 - 36)
    let rs = 100.0 / 64.0;
    assert!(
        (rep.operating_point[0] - rs).abs() < 1e-10,
        "{:?}",
        rep.operating_point
    );
    // omega_eff = sqrt(64) = 8 rad/s (undamped natural frequency of the radial mode)
    let wn = rep.result.modes[0].natural_frequency_rad_s;
    assert!((wn - 8.0).abs() < 1e-9, "{wn}");
    let b = boundaries(
        &ModesSettings::default(),
        &s,
        &x0,
        &p,
        "Omega",
        0.0,
        20.0,
        &BoundaryOptions::default(),
    )
    .unwrap();
    assert_eq!(b.crossings.len(), 1);
    assert_eq!(b.crossings[0].kind, CrossingKind::Divergence);
    assert!((b.crossings[0].value - 10.0).abs() < 1e-7);
}

#[test]
fn harmonic_rotation_mathieu_parameters_match_the_hand_derivation() {
    let (mut ctx, m, c, k) = linearised("theta0*sin(sqrt(k/m)/rho*t)");
    let t = ctx.lookup("t").expect("time symbol");
    let omega = hamel_sym::parse(&mut ctx, "sqrt(k/m)/rho").unwrap();
    let f = mathieu_form(&mut ctx, m, c, k, t, omega).unwrap();
    let (a, q, mu) = (to_text(&ctx, f.a), to_text(&ctx, f.q), to_text(&ctx, f.mu));
    println!("a = {a}\nq = {q}\nmu = {mu}");
    for (e, hand) in [
        (f.a, "rho^2 - theta0^2/2"),
        (f.q, "theta0^2/4"),
        (f.mu, "zeta*rho"),
    ] {
        let h = hamel_sym::parse(&mut ctx, hand).unwrap();
        let vals = [
            ("k", 100.0),
            ("m", 1.3),
            ("rho", 1.1),
            ("theta0", 0.54),
            ("zeta", 0.02),
        ];
        let (x, y) = (eval(&ctx, e, &vals), eval(&ctx, h, &vals));
        assert!(
            (x - y).abs() < 1e-12 * y.abs().max(1.0),
            "{} vs {hand}: {x} vs {y}",
            to_text(&ctx, e)
        );
    }
    // a and q do not depend on k, m (only on rho and theta0): the stability depends only on
    // the frequency ratio and the amplitude, as the paper says
    for e in [f.a, f.q] {
        let syms: Vec<String> = ctx
            .free_symbols(e)
            .into_iter()
            .map(|s| ctx.symbol_name(s).to_string())
            .collect();
        let v1 = eval(
            &ctx,
            e,
            &[("k", 100.0), ("m", 1.0), ("rho", 1.3), ("theta0", 0.3)],
        );
        let v2 = eval(
            &ctx,
            e,
            &[("k", 3.0), ("m", 7.0), ("rho", 1.3), ("theta0", 0.3)],
        );
        assert!((v1 - v2).abs() < 1e-12, "{syms:?}");
    }
    // a constant rate has no Mathieu form beyond a = omega_eff^2/Omega^2, q = 0
    let (mut ctx2, m2, c2, k2) = linearised("Omega*t");
    let t2 = ctx2.lookup("t").unwrap();
    let om = ctx2.lookup("Omega").unwrap();
    let f2 = mathieu_form(&mut ctx2, m2, c2, k2, t2, om).unwrap();
    assert!(ctx2.is_zero(f2.q));
}
