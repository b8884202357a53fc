//! The rigid aircraft in quasi-coordinates (Boltzmann–Hamel) is exactly the body-axis
//! Newton–Euler system, and Lagrange's equations in the Euler-angle coordinates are the same
//! equations transformed.
//!
//! Model: `models/rigid-aircraft.toml` (F. Silvestre, "Lagrangian mechanics applied to
//! rigid-body dynamics", AB-267 lecture notes: T = m|V|²/2 + ωᵀJω/2, U = −m g h; NED, 3-2-1
//! Euler angles, Jxz = ∫xz dm). The expected equations are the standard body-axis ones
//! (e.g. Etkin & Reid, *Dynamics of Flight*, §4.7, with the NED gravity vector):
//!
//! ```text
//!   m(u' + q w − r v) = Fx − m g sin θ
//!   m(v' + r u − p w) = Fy + m g cos θ sin φ
//!   m(w' + p v − q u) = Fz + m g cos θ cos φ
//!   Jxx p' − Jxz r' + (Jzz − Jyy) q r − Jxz p q   = Mx
//!   Jyy q' + (Jxx − Jzz) p r + Jxz (p² − r²)      = My
//!   Jzz r' − Jxz p' + (Jyy − Jxx) p q + Jxz q r   = Mz
//! ```
//!
//! (the last three are `J ω' + ω × J ω = M` with `J = [[Jxx, 0, −Jxz], [0, Jyy, 0], [−Jxz, 0, Jzz]]`).

#![allow(clippy::needless_range_loop)] // index notation of the formulas

use hamel_mech::lagrange::lagrange;
use hamel_mech::model::{BuildOptions, Model, System};
use hamel_mech::quasi::{self, QuasiError};
use hamel_mech::EquationsOfMotion;
use hamel_sym::print::to_text;
use hamel_sym::{parse, Context, ExprId, SymbolId};
use std::collections::HashMap;

const RIGID: &str = include_str!("../models/rigid-aircraft.toml");

fn build(ctx: &mut Context, src: &str) -> System {
    Model::from_toml(src, "rigid-aircraft.toml")
        .expect("model parses")
        .build(ctx, &BuildOptions::default())
        .expect("model builds")
}

fn p(ctx: &mut Context, s: &str) -> ExprId {
    parse(ctx, s).unwrap_or_else(|e| panic!("parse `{s}`: {e}"))
}

/// A small deterministic generator (no dependency): uniform in [lo, hi).
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * x
    }
}

#[test]
fn rigid_aircraft_quasi_equations_are_newton_euler_exactly() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, RIGID);
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    let names: Vec<String> = eom
        .speeds
        .iter()
        .map(|&s| ctx.symbol_name(ctx.symbol_id(s).unwrap()).to_string())
        .collect();
    assert_eq!(names, ["u", "v", "w", "p", "q", "r"]);

    // The mass matrix is the constant rigid-body one, entry by entry, exactly.
    let expected_mass = [
        ["m", "0", "0", "0", "0", "0"],
        ["0", "m", "0", "0", "0", "0"],
        ["0", "0", "m", "0", "0", "0"],
        ["0", "0", "0", "Jxx", "0", "-Jxz"],
        ["0", "0", "0", "0", "Jyy", "0"],
        ["0", "0", "0", "-Jxz", "0", "Jzz"],
    ];
    for (i, row) in expected_mass.iter().enumerate() {
        for (j, s) in row.iter().enumerate() {
            let e = p(&mut ctx, s);
            assert_eq!(
                eom.mass_matrix[i][j],
                e,
                "M[{i}][{j}] = {}",
                to_text(&ctx, eom.mass_matrix[i][j])
            );
        }
    }

    // Dynamics: the residual M u' − f equals the Newton–Euler residual, simplified to zero.
    let newton_euler = [
        "m*(u' + q*w - r*v) - (Fx - m*g*sin(theta))",
        "m*(v' + r*u - p*w) - (Fy + m*g*cos(theta)*sin(phi))",
        "m*(w' + p*v - q*u) - (Fz + m*g*cos(theta)*cos(phi))",
        "Jxx*p' - Jxz*r' + (Jzz - Jyy)*q*r - Jxz*p*q - Mx",
        "Jyy*q' + (Jxx - Jzz)*p*r + Jxz*(p^2 - r^2) - My",
        "Jzz*r' - Jxz*p' + (Jyy - Jxx)*p*q + Jxz*q*r - Mz",
    ];
    let res = eom.residual(&mut ctx);
    for (r, ne) in newton_euler.iter().enumerate() {
        let e = p(&mut ctx, ne);
        let d = ctx.sub(res[r], e);
        let d = ctx.simplify(d);
        assert!(
            ctx.is_zero(d),
            "equation {r}: residual − Newton–Euler = {}",
            to_text(&ctx, d)
        );
    }

    // Kinematics q' = G u: x' y' z' = L_ib [u v w], and the inverse Euler-rate kinematics.
    let kin = [
        "cos(theta)*cos(psi)*u + (sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi))*v + (cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi))*w",
        "cos(theta)*sin(psi)*u + (sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi))*v + (cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi))*w",
        "-sin(theta)*u + sin(phi)*cos(theta)*v + cos(phi)*cos(theta)*w",
        "(q*sin(phi) + r*cos(phi))/cos(theta)",
        "q*cos(phi) - r*sin(phi)",
        "p + (q*sin(phi) + r*cos(phi))*sin(theta)/cos(theta)",
    ];
    for (i, k) in kin.iter().enumerate() {
        let e = p(&mut ctx, k);
        assert!(
            ctx.equivalent(eom.kinematics[i], e),
            "kinematics {i}: {}",
            to_text(&ctx, eom.kinematics[i])
        );
    }
    // The forcing reads like the textbook: no Euler-angle rates, no 1/cos θ left, compact.
    for (r, &f) in eom.forcing.iter().enumerate() {
        let text = to_text(&ctx, f);
        assert!(!text.contains('\''), "f[{r}] = {text}");
        assert!(!text.contains("tan"), "f[{r}] = {text}");
        assert!(ctx.dag_size(&[f]) < 40, "f[{r}] is not compact: {text}");
    }
}

/// Values for every symbol: parameters and coordinates at random, rates from `q' = G u`,
/// `q''` from `d/dt (G u)`, and `G` evaluated.
struct State {
    values: HashMap<SymbolId, f64>,
    g: Vec<Vec<f64>>,
}

fn random_state(ctx: &mut Context, sys: &System, eom: &EquationsOfMotion, rng: &mut Lcg) -> State {
    let n = eom.ndof();
    let mut values = HashMap::new();
    for par in &sys.parameters {
        values.insert(ctx.symbol_id(par.symbol).unwrap(), rng.uniform(0.5, 2.0));
    }
    for &q in &eom.coordinates {
        values.insert(ctx.symbol_id(q).unwrap(), rng.uniform(-1.2, 1.2));
    }
    let t = ctx.time();
    values.insert(ctx.symbol_id(t).unwrap(), rng.uniform(-3.0, 3.0));
    for &u in &eom.speeds {
        let s = ctx.symbol_id(u).unwrap();
        values.insert(s, rng.uniform(-2.0, 2.0));
        let ud = ctx.derivative_of_symbol(s, 1);
        values.insert(ctx.symbol_id(ud).unwrap(), rng.uniform(-2.0, 2.0));
    }
    let rates: Vec<f64> = {
        let v = values.clone();
        let f = move |s: SymbolId| v.get(&s).copied();
        ctx.eval_many(&eom.kinematics, &f).unwrap()
    };
    for (i, &q) in eom.coordinates.iter().enumerate() {
        let s = ctx.symbol_id(q).unwrap();
        let qd = ctx.derivative_of_symbol(s, 1);
        values.insert(ctx.symbol_id(qd).unwrap(), rates[i]);
    }
    let acc: Vec<ExprId> = eom.kinematics.iter().map(|&k| ctx.dt(k)).collect();
    let accv: Vec<f64> = {
        let v = values.clone();
        let f = move |s: SymbolId| v.get(&s).copied();
        ctx.eval_many(&acc, &f).unwrap()
    };
    for (i, &q) in eom.coordinates.iter().enumerate() {
        let s = ctx.symbol_id(q).unwrap();
        let qdd = ctx.derivative_of_symbol(s, 2);
        values.insert(ctx.symbol_id(qdd).unwrap(), accv[i]);
    }
    let mut g = vec![vec![0.0; n]; n];
    for i in 0..n {
        for r in 0..n {
            let d = ctx.diff(eom.kinematics[i], eom.speeds[r]);
            let v = &values;
            g[i][r] = ctx.eval(d, &|s| v.get(&s).copied()).unwrap();
        }
    }
    State { values, g }
}

/// Lagrange's residual `M q'' − f` of mech-core's Lagrange derivation.
fn lagrange_residual(ctx: &mut Context, sys: &System) -> Vec<ExprId> {
    let full = lagrange(ctx, sys).expect("lagrange");
    let n = sys.coordinates.len();
    (0..n)
        .map(|i| {
            let mut terms = Vec::new();
            for k in 0..n {
                let s = ctx.symbol_id(sys.coordinates[k]).unwrap();
                let qdd = ctx.derivative_of_symbol(s, 2);
                terms.push(ctx.mul(full.mass[i][k], qdd));
            }
            terms.push(ctx.neg(full.forcing[i]));
            ctx.add_many(terms)
        })
        .collect()
}

/// Hamel's equation `r` is `Σ_i G_ir · (Lagrange's equation i)` at any state and any `u'`.
#[test]
fn euler_angle_lagrange_equals_quasi_transformed_numerically() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, RIGID);
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    let rl = lagrange_residual(&mut ctx, &sys);
    let rq = eom.residual(&mut ctx);
    let mut rng = Lcg(0x5eed_1234);
    for _ in 0..20 {
        let st = random_state(&mut ctx, &sys, &eom, &mut rng);
        let f = |s: SymbolId| st.values.get(&s).copied();
        let l = ctx.eval_many(&rl, &f).unwrap();
        let q = ctx.eval_many(&rq, &f).unwrap();
        let scale = 1.0 + l.iter().chain(&q).fold(0.0f64, |a, x| a.max(x.abs()));
        for r in 0..eom.ndof() {
            let transformed: f64 = (0..eom.ndof()).map(|i| st.g[i][r] * l[i]).sum();
            assert!(
                (transformed - q[r]).abs() <= 1e-10 * scale,
                "equation {r}: Gᵀ·Lagrange = {transformed}, quasi = {}",
                q[r]
            );
        }
        // not a vacuous identity: the residuals are far from zero at random accelerations
        assert!(q.iter().any(|x| x.abs() > 1e-3));
    }
}

/// The same identity, symbolically: `Σ_i G_ir R_L,i(q, G u, d/dt(G u)) − R_Q,r ≡ 0`.
#[test]
fn euler_angle_lagrange_equals_quasi_transformed_symbolically() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, RIGID);
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    let rl = lagrange_residual(&mut ctx, &sys);
    let rq = eom.residual(&mut ctx);
    let n = eom.ndof();
    // q'' → d/dt(G u) (which contains q'), then q' → G u
    let mut qdd_map = Vec::new();
    let mut qd_map = Vec::new();
    for i in 0..n {
        let s = ctx.symbol_id(eom.coordinates[i]).unwrap();
        let qd = ctx.derivative_of_symbol(s, 1);
        let qdd = ctx.derivative_of_symbol(s, 2);
        let acc = ctx.dt(eom.kinematics[i]);
        qdd_map.push((qdd, acc));
        qd_map.push((qd, eom.kinematics[i]));
    }
    for r in 0..n {
        let mut terms = Vec::new();
        for i in 0..n {
            let gir = ctx.diff(eom.kinematics[i], eom.speeds[r]);
            if !ctx.is_zero(gir) {
                terms.push(ctx.mul(gir, rl[i]));
            }
        }
        let t = ctx.add_many(terms);
        let t = ctx.subs(t, &qdd_map);
        let t = ctx.subs(t, &qd_map);
        let d = ctx.sub(t, rq[r]);
        let ok = ctx.equivalent(d, Context::ZERO);
        assert!(ok, "equation {r} differs: {}", {
            let s = ctx.simplify(d);
            to_text(&ctx, s)
        });
    }
}

#[test]
fn singular_quasi_map_is_an_error_naming_the_map() {
    let mut ctx = Context::new();
    let src = RIGID.replace(
        "r = \"psi'*cos(theta)*cos(phi) - theta'*sin(phi)\"",
        "r = \"2*phi' - 2*psi'*sin(theta)\"",
    );
    assert_ne!(src, RIGID);
    let sys = build(&mut ctx, &src);
    let err = quasi::derive(&mut ctx, &sys).unwrap_err();
    match &err {
        QuasiError::Singular { block, .. } => {
            assert!(block.contains(&"p".to_string()) && block.contains(&"r".to_string()))
        }
        e => panic!("expected Singular, got {e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("not invertible") && msg.contains("u, v, w, p, q, r"),
        "{msg}"
    );
}

#[test]
fn nonlinear_quasi_map_is_an_error_naming_the_term() {
    let mut ctx = Context::new();
    let src = RIGID.replace(
        "p = \"phi' - psi'*sin(theta)\"",
        "p = \"phi' - psi'^2*sin(theta)\"",
    );
    assert_ne!(src, RIGID);
    let sys = build(&mut ctx, &src);
    let err = quasi::derive(&mut ctx, &sys).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, QuasiError::NotLinear { name, .. } if name == "p"),
        "{msg}"
    );
    assert!(msg.contains("psi'^2"), "{msg}");

    let mut ctx = Context::new();
    let src = RIGID.replace(
        "q = \"theta'*cos(phi)",
        "q = \"sin(theta) + theta'*cos(phi)",
    );
    assert_ne!(src, RIGID);
    let sys = build(&mut ctx, &src);
    let err = quasi::derive(&mut ctx, &sys).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, QuasiError::NotLinear { name, .. } if name == "q"),
        "{msg}"
    );
    assert!(
        msg.contains("sin(theta)") && msg.contains("no coordinate rate"),
        "{msg}"
    );
}

#[test]
fn quasi_name_colliding_with_a_coordinate_or_parameter_is_an_error() {
    for (name, what) in [
        ("theta", "coordinate"),
        ("m", "parameter"),
        ("Jxz", "parameter"),
        ("t", "time"),
    ] {
        let mut ctx = Context::new();
        let src = RIGID.replacen("\nu = \"", &format!("\n{name} = \""), 1);
        assert_ne!(src, RIGID);
        let sys = build(&mut ctx, &src);
        let err = quasi::derive(&mut ctx, &sys).unwrap_err();
        match &err {
            QuasiError::NameCollision { name: n, what: w } => {
                assert_eq!(n, name);
                assert_eq!(*w, what);
            }
            e => panic!("expected NameCollision for {name}, got {e}"),
        }
        assert!(err.to_string().contains(name));
    }
}

/// Sign convention: with `u = A q'`, `γ^l_rs = Σ_ij (∂A_li/∂q_j − ∂A_lj/∂q_i) G_ir G_js`; for the
/// rigid body these are the structure constants of the body-axis cross products, constants
/// in {−1, 0, 1}: `γ^l_rs = ε_lrs` among `p q r` (so Σ γ u π gives ω × H) and
/// `γ^{v_l}_{v_r ω_s} = −γ^{v_l}_{ω_s v_r} = ε_rsl` (ω × m V), all others zero.
#[test]
fn hamel_coefficients_of_the_rigid_body_are_the_cross_product_constants() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, RIGID);
    let qv = quasi::quasi_velocities(&mut ctx, &sys.coordinates, &sys.quasi, &[], &[])
        .expect("quasi-velocities");
    let gamma = quasi::hamel_coefficients(&mut ctx, &sys.coordinates, &qv);
    let eps = |a: usize, b: usize, c: usize| -> i64 {
        // Levi-Civita on 0..3
        if a == b || b == c || a == c {
            0
        } else if (a, b, c) == (0, 1, 2) || (a, b, c) == (1, 2, 0) || (a, b, c) == (2, 0, 1) {
            1
        } else {
            -1
        }
    };
    for l in 0..6 {
        for r in 0..6 {
            for s in 0..6 {
                let expect = match (l / 3, r / 3, s / 3) {
                    (1, 1, 1) => eps(l - 3, r - 3, s - 3),
                    (0, 0, 1) => eps(r, s - 3, l),
                    (0, 1, 0) => -eps(s, r - 3, l),
                    _ => 0,
                };
                let want = ctx.int(expect);
                assert_eq!(
                    gamma[l][r][s],
                    want,
                    "γ^{}_{}{} = {}",
                    qv.names[l],
                    qv.names[r],
                    qv.names[s],
                    to_text(&ctx, gamma[l][r][s])
                );
            }
        }
    }
}

#[test]
fn quasi_table_of_the_wrong_size_is_an_error() {
    let mut ctx = Context::new();
    let src = RIGID.replace("r = \"psi'*cos(theta)*cos(phi) - theta'*sin(phi)\"\n", "");
    assert_ne!(src, RIGID);
    let sys = build(&mut ctx, &src);
    let err = quasi::derive(&mut ctx, &sys).unwrap_err();
    assert!(
        matches!(
            err,
            QuasiError::WrongCount {
                count: 5,
                ncoords: 6
            }
        ),
        "{err}"
    );
}

/// A time-dependent quasi-velocity map (velocity components in a frame turning at the rate
/// `W` about z), where the `β_lr = Σ_i ∂A_li/∂t G_ir` term and `∂T*/∂t` matter: Hamel's
/// equations are still `Gᵀ` times Lagrange's, at random states, times and accelerations; and
/// they are the rotating-frame equations `m(u1' − W u2) = −k(...)`, exactly.
#[test]
fn time_dependent_quasi_map_is_gt_times_lagrange() {
    let src = r#"
name = "particle seen from a turning frame"
coordinates = ["x", "y"]
kinetic = "m*(x'^2 + y'^2)/2"
potential = "k*(x^2 + y^2)/2 + c*x"
[quasi]
u1 = "cos(W*t)*x' + sin(W*t)*y'"
u2 = "-sin(W*t)*x' + cos(W*t)*y'"
[parameters]
m = { value = 2.0 }
k = { value = 3.0 }
c = { value = 0.5 }
W = { value = 0.7 }
"#;
    let mut ctx = Context::new();
    let sys = build(&mut ctx, src);
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    let rl = lagrange_residual(&mut ctx, &sys);
    let rq = eom.residual(&mut ctx);
    let mut rng = Lcg(77);
    for _ in 0..10 {
        let st = random_state(&mut ctx, &sys, &eom, &mut rng);
        let f = |s: SymbolId| st.values.get(&s).copied();
        let l = ctx.eval_many(&rl, &f).unwrap();
        let q = ctx.eval_many(&rq, &f).unwrap();
        let scale = 1.0 + l.iter().chain(&q).fold(0.0f64, |a, x| a.max(x.abs()));
        for r in 0..2 {
            let transformed: f64 = (0..2).map(|i| st.g[i][r] * l[i]).sum();
            assert!(
                (transformed - q[r]).abs() <= 1e-12 * scale,
                "equation {r}: {transformed} vs {}",
                q[r]
            );
        }
    }
    // u1' − W u2 is the acceleration along the turning x axis
    let expected = [
        "m*(u1' - W*u2) + k*(x*cos(W*t) + y*sin(W*t)) + c*cos(W*t)",
        "m*(u2' + W*u1) + k*(-x*sin(W*t) + y*cos(W*t)) - c*sin(W*t)",
    ];
    for (r, e) in expected.iter().enumerate() {
        let e = p(&mut ctx, e);
        let d = ctx.sub(rq[r], e);
        assert!(ctx.equivalent(d, Context::ZERO), "equation {r}: {}", {
            let s = ctx.simplify(d);
            to_text(&ctx, s)
        });
    }
}
