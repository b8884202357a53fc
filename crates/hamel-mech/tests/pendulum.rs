//! Olsen's sprung pendulum (Olsen 1999, §3): L = ½m(r'² + r²θ'²) − ½k(r − r0)² − m g r sin θ,
//! radial damping c = 2 ζ m ω_n (ω_n = √(k/m)) and a radial force F_r.

use hamel_mech::linearize::linearize;
use hamel_mech::{derive, BuildOptions, Method};
use hamel_sym::{parse, Context, ExprId};

const METHODS: [Method; 3] = [Method::Lagrange, Method::Whittaker, Method::Olsen];

fn model() -> hamel_mech::Model {
    hamel_mech::builtin::builtin("sprung-pendulum")
        .unwrap()
        .unwrap()
}

fn p(ctx: &mut Context, s: &str) -> ExprId {
    parse(ctx, s).unwrap()
}

/// Canonical equality after simplification (and, as a diagnostic, the engine's equivalence).
fn assert_same(ctx: &mut Context, got: ExprId, want: ExprId, what: &str) {
    let g = ctx.simplify(got);
    let w = ctx.simplify(want);
    let diff = ctx.sub(g, w);
    let d = ctx.simplify(diff);
    assert!(
        g == w || d == Context::ZERO,
        "{what}:\n  got  {}\n  want {}",
        hamel_sym::print::to_text(ctx, g),
        hamel_sym::print::to_text(ctx, w)
    );
}

#[test]
fn radial_equation_by_every_method() {
    for method in METHODS {
        let mut ctx = Context::new();
        let sys = model().build(&mut ctx, &BuildOptions::default()).unwrap();
        let eom = derive(&mut ctx, &sys, method).unwrap();
        let r = eom.residual(&mut ctx)[0];
        // M u' - f = 0  <=>  m r'' + c r' + k (r - r0) - m r θ'^2 + m g sin θ - F_r = 0
        let want = p(
            &mut ctx,
            "m*r'' + 2*zeta*m*sqrt(k/m)*r' + k*(r - r0) - m*r*theta'^2 + m*g*sin(theta) - F_r",
        );
        assert_same(
            &mut ctx,
            r,
            want,
            &format!("radial equation by {}", method.name()),
        );
        // and the angular one: m r^2 θ'' + 2 m r r' θ' + m g r cos θ = 0
        let a = eom.residual(&mut ctx)[1];
        let want = p(
            &mut ctx,
            "m*r^2*theta'' + 2*m*r*r'*theta' + m*g*r*cos(theta)",
        );
        assert_same(
            &mut ctx,
            a,
            want,
            &format!("angular equation by {}", method.name()),
        );
    }
}

#[test]
fn constant_spin_lowers_the_radial_stiffness_to_k_minus_m_omega_squared() {
    for method in METHODS {
        let mut ctx = Context::new();
        let opts = BuildOptions {
            prescribe: vec![("theta".into(), "Omega*t".into())],
            ..Default::default()
        };
        let sys = model().build(&mut ctx, &opts).unwrap();
        assert!(
            sys.parameter("Omega").is_some(),
            "Omega becomes a parameter"
        );
        let eom = derive(&mut ctx, &sys, method).unwrap();
        assert_eq!(eom.ndof(), 1, "theta has left the state");
        // Olsen §3.1: m r'' + c r' + (k - m Ω²) r = F_r + k r0 - m g sin(Ω t)
        let res = eom.residual(&mut ctx)[0];
        let want = p(
            &mut ctx,
            "m*r'' + 2*zeta*m*sqrt(k/m)*r' + (k - m*Omega^2)*r - k*r0 + m*g*sin(Omega*t) - F_r",
        );
        assert_same(&mut ctx, res, want, "radial equation, theta = Omega t");
        let lin = linearize(&mut ctx, &eom, &[]).unwrap();
        let k_eff = p(&mut ctx, "k - m*Omega^2");
        assert_same(
            &mut ctx,
            lin.stiffness[0][0],
            k_eff,
            "linearised radial stiffness",
        );
        let c = p(&mut ctx, "2*zeta*m*sqrt(k/m)");
        assert_same(&mut ctx, lin.damping[0][0], c, "linearised radial damping");
        let m = p(&mut ctx, "m");
        assert_same(&mut ctx, lin.mass[0][0], m, "linearised mass");
        // The torque the prescribed spin needs: m r² θ'' + 2 m r r' θ' + m g r cos θ at θ = Ω t.
        assert_eq!(eom.constraint_forces.len(), 1);
        let cf = &eom.constraint_forces[0];
        assert_eq!(cf.coordinate, ctx.lookup("theta").unwrap());
        let want = p(&mut ctx, "2*m*r*r'*Omega + m*g*r*cos(Omega*t)");
        assert_same(&mut ctx, cf.force, want, "constraint torque");
    }
}

#[test]
fn harmonic_rotation_gives_a_periodic_radial_stiffness() {
    // Olsen §3.2: θ = θ0 sin ωt gives the Mathieu-type stiffness k − m θ0² ω² cos²(ωt)
    // (= k − m θ0² ω² (1 + cos 2ωt)/2).
    let mut ctx = Context::new();
    let opts = BuildOptions {
        prescribe: vec![("theta".into(), "theta0*sin(omega*t)".into())],
        ..Default::default()
    };
    let sys = model().build(&mut ctx, &opts).unwrap();
    let eom = derive(&mut ctx, &sys, Method::Lagrange).unwrap();
    let lin = linearize(&mut ctx, &eom, &[]).unwrap();
    let want = p(&mut ctx, "k - m*theta0^2*omega^2*cos(omega*t)^2");
    assert_same(
        &mut ctx,
        lin.stiffness[0][0],
        want,
        "periodic radial stiffness",
    );
}

#[test]
fn prescribed_table_in_the_file_and_set_values_for_its_new_symbols() {
    let src = hamel_mech::builtin::BUILTINS
        .iter()
        .find(|b| b.name == "sprung-pendulum")
        .unwrap()
        .toml
        .to_string()
        + "\n[prescribed]\ntheta = \"Omega*t\"\n";
    let model = hamel_mech::Model::from_toml(&src, "spun.toml").unwrap();
    assert_eq!(model.prescribed.len(), 1);
    let mut ctx = Context::new();
    let opts = BuildOptions {
        set: vec![("Omega".into(), 3.0)],
        ..Default::default()
    };
    let sys = model.build(&mut ctx, &opts).unwrap();
    assert_eq!(sys.parameter("Omega").unwrap().value, Some(3.0));
    let eom = derive(&mut ctx, &sys, Method::Olsen).unwrap();
    assert_eq!(eom.ndof(), 1);
    assert_eq!(eom.constraint_forces.len(), 1);
}
