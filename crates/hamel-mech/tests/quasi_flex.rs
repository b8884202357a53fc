//! The free-flying flexible body in quasi-coordinates (body-axis `u v w p q r`, modal rates
//! kept as they are), after Olsen (1999, §5.3–5.7), against Lagrange's equations in inertial
//! coordinates; and Olsen's "perfect masses and modes" flat airplane, symbolically.
//!
//! Flexible bodies: `benches/data/flex-N.toml` (the peer benchmark's models, 8 lumped masses
//! at fixed body positions displaced by N pseudo-random mode shapes; kinetic energy from
//! SymPy), with the quasi-velocity table appended here.
//!
//! Perfect masses and modes (Olsen §5.7: mass symmetry, origin at the centre of mass,
//! orthogonal free–free modes), for a flat airplane in the body x-y plane with modes normal to
//! it: six equal masses `m` at `(±a, {−b, 0, b}, 0)`, modal z-displacements
//! `φ1 = 3Y² − 2`, `φ2 = X Y`, `φ3 = X (3Y² − 2)` (X = ±1, Y ∈ {−1, 0, 1}), which are
//! orthogonal to each other and to the rigid z-modes 1, x, y, with generalised masses
//! `m_i = m Σ_p φ_ip² = 12 m, 4 m, 12 m`. Derivation of the expected equations (body velocity
//! `v_p = V + ω × r_p + ṙ_p`, `r_p = (x_p, y_p, Σ_i φ_ip η_i)`):
//!
//! - `∂T/∂η_i' = Σ_p m φ_ip (W + P y_p − Q x_p + ż_p) = m_i η_i'` (orthogonality);
//! - `∂T/∂η_i = Σ_p m φ_ip [Q (U + Q z_p − R y_p) − P (V + R x_p − P z_p)] = (P² + Q²) m_i η_i`;
//! - gravity does no work on the modes (`Σ_p m φ_ip = 0`) and gives no moment (c.m. at origin);
//!
//! so each modal equation is exactly `m_i η_i'' + (k_i − m_i (P² + Q²)) η_i = 0`: the effective
//! frequency is `ω_i² − (P² + Q²)` (roll and pitch rate; the yaw rate R does not enter because
//! the modes are normal to the plane: the centrifugal stiffness is `|ω × e_z|²`). The linear
//! momentum is exactly `6 m V` and the angular momentum exactly `J(η) ω` with
//! `J = diag(4 m b² + Σ m_i η_i², 6 m a² + Σ m_i η_i², 6 m a² + 4 m b²)` (no products of
//! inertia, no relative angular momentum), so the rigid equations are the usual ones,
//! `6m(U' + QW − RV) = −6 m g sin θ`, …, `d/dt(J ω) + ω × J ω = 0`, with an inertia that
//! differs from the rigid one only at second order in η.

#![allow(clippy::needless_range_loop)] // index notation of the formulas

use hamel_mech::lagrange::lagrange;
use hamel_mech::model::{BuildOptions, Model, System};
use hamel_mech::quasi;
use hamel_mech::EquationsOfMotion;
use hamel_sym::print::to_text;
use hamel_sym::{parse, Context, ExprId, SymbolId};
use std::collections::HashMap;

const QUASI_RIGID: &str = r#"
[quasi]
u = "cos(theta)*cos(psi)*x' + cos(theta)*sin(psi)*y' - sin(theta)*z'"
v = "(sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi))*x' + (sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi))*y' + sin(phi)*cos(theta)*z'"
w = "(cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi))*x' + (cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi))*y' + cos(phi)*cos(theta)*z'"
p = "phi' - psi'*sin(theta)"
q = "theta'*cos(phi) + psi'*cos(theta)*sin(phi)"
r = "psi'*cos(theta)*cos(phi) - theta'*sin(phi)"
"#;

fn quasi_table(n_modes: usize) -> String {
    let mut s = QUASI_RIGID.to_string();
    for i in 1..=n_modes {
        s.push_str(&format!("\"eta{i}'\" = \"eta{i}'\"\n"));
    }
    s
}

fn flex_model(n: usize) -> String {
    let path = format!("{}/benches/data/flex-{n}.toml", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    src + &quasi_table(n)
}

fn build(ctx: &mut Context, src: &str) -> System {
    Model::from_toml(src, "flex")
        .expect("model parses")
        .build(ctx, &BuildOptions::default())
        .expect("model builds")
}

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

/// `Σ_i G_ir (M_L q'' − f_L)_i` against `(M u' − f)_r` at random states and accelerations
/// (`q' = G u`, `q'' = d/dt(G u)`), relative tolerance `tol`.
fn check_against_lagrange(ctx: &mut Context, sys: &System, eom: &EquationsOfMotion, tol: f64) {
    let n = eom.ndof();
    let full = lagrange(ctx, sys).expect("lagrange");
    let rl: Vec<ExprId> = (0..n)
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
        .collect();
    let rq = eom.residual(ctx);
    let acc: Vec<ExprId> = eom.kinematics.iter().map(|&k| ctx.dt(k)).collect();
    let gm: Vec<Vec<ExprId>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|r| ctx.diff(eom.kinematics[i], eom.speeds[r]))
                .collect()
        })
        .collect();
    let mut rng = Lcg(0xf1e5_0001);
    for _ in 0..8 {
        let mut values: HashMap<SymbolId, f64> = HashMap::new();
        for par in &sys.parameters {
            let v = par.value.unwrap_or(1.0) * rng.uniform(0.8, 1.25);
            values.insert(ctx.symbol_id(par.symbol).unwrap(), v);
        }
        for &q in &eom.coordinates {
            values.insert(ctx.symbol_id(q).unwrap(), rng.uniform(-1.0, 1.0));
        }
        for &u in &eom.speeds {
            let s = ctx.symbol_id(u).unwrap();
            values.insert(s, rng.uniform(-2.0, 2.0));
            let ud = ctx.derivative_of_symbol(s, 1);
            values.insert(ctx.symbol_id(ud).unwrap(), rng.uniform(-2.0, 2.0));
        }
        let rates = {
            let v = &values;
            ctx.eval_many(&eom.kinematics, &|s| v.get(&s).copied())
                .unwrap()
        };
        for (i, &q) in eom.coordinates.iter().enumerate() {
            let s = ctx.symbol_id(q).unwrap();
            let qd = ctx.derivative_of_symbol(s, 1);
            values.insert(ctx.symbol_id(qd).unwrap(), rates[i]);
        }
        let accv = {
            let v = &values;
            ctx.eval_many(&acc, &|s| v.get(&s).copied()).unwrap()
        };
        for (i, &q) in eom.coordinates.iter().enumerate() {
            let s = ctx.symbol_id(q).unwrap();
            let qdd = ctx.derivative_of_symbol(s, 2);
            values.insert(ctx.symbol_id(qdd).unwrap(), accv[i]);
        }
        let v = &values;
        let f = |s: SymbolId| v.get(&s).copied();
        let l = ctx.eval_many(&rl, &f).unwrap();
        let q = ctx.eval_many(&rq, &f).unwrap();
        let scale = 1.0 + l.iter().chain(&q).fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(q.iter().any(|x| x.abs() > 1e-3 * scale));
        for r in 0..n {
            let mut t = 0.0;
            for i in 0..n {
                t += ctx.eval(gm[i][r], &f).unwrap() * l[i];
            }
            assert!(
                (t - q[r]).abs() <= tol * scale,
                "equation {r}: Gᵀ·Lagrange = {t}, quasi = {} (scale {scale})",
                q[r]
            );
        }
    }
}

#[test]
fn flexible_body_quasi_agrees_with_inertial_lagrange_n1() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, &flex_model(1));
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    assert_eq!(eom.ndof(), 7);
    check_against_lagrange(&mut ctx, &sys, &eom, 1e-10);
}

#[test]
fn flexible_body_quasi_agrees_with_inertial_lagrange_n2() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, &flex_model(2));
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    assert_eq!(eom.ndof(), 8);
    // the quasi mass matrix does not depend on the Euler angles or the position (it is the
    // body-frame mass matrix of Olsen §5.4)
    for row in &eom.mass_matrix {
        for &e in row {
            let text = to_text(&ctx, e);
            for a in ["psi", "theta", "phi", "x", "y", "z"] {
                assert!(
                    !ctx.free_symbols(e).iter().any(|&s| ctx.symbol_name(s) == a),
                    "M entry depends on {a}: {text}"
                );
            }
        }
    }
    check_against_lagrange(&mut ctx, &sys, &eom, 1e-10);
}

/// The perfect flat airplane as a model file with point masses (T formed from them).
fn perfect_flat_airplane() -> String {
    let grid: [(i32, i32); 6] = [(-1, -1), (-1, 0), (-1, 1), (1, -1), (1, 0), (1, 1)];
    let modes = |x: i32, y: i32| [3 * y * y - 2, x * y, x * (3 * y * y - 2)];
    let mut s = String::from(
        "name = \"perfect flat airplane\"\n\
         coordinates = [\"x\", \"y\", \"z\", \"psi\", \"theta\", \"phi\", \"eta1\", \"eta2\", \"eta3\"]\n",
    );
    let mut gravity = Vec::new();
    let mut masses = String::new();
    for &(gx, gy) in &grid {
        let ph = modes(gx, gy);
        let (bx, by) = (format!("({gx})*a"), format!("({gy})*b"));
        let bz = format!("(({})*eta1 + ({})*eta2 + ({})*eta3)", ph[0], ph[1], ph[2]);
        // inertial position: [x y z] + L_ib · r_body
        let px = format!(
            "x + cos(theta)*cos(psi)*{bx} + (sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi))*{by} + (cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi))*{bz}"
        );
        let py = format!(
            "y + cos(theta)*sin(psi)*{bx} + (sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi))*{by} + (cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi))*{bz}"
        );
        let pz =
            format!("z - sin(theta)*{bx} + sin(phi)*cos(theta)*{by} + cos(phi)*cos(theta)*{bz}");
        gravity.push(format!("({pz})"));
        masses.push_str(&format!(
            "[[masses]]\nmass = \"m\"\nposition = [\"{px}\", \"{py}\", \"{pz}\"]\n"
        ));
    }
    s.push_str(&format!(
        "potential = \"-m*g*({}) + (k1*eta1^2 + k2*eta2^2 + k3*eta3^2)/2\"\n",
        gravity.join(" + ")
    ));
    s.push_str(&masses);
    s.push_str(&quasi_table(3));
    s.push_str(
        "[parameters]\nm = { value = 10.0 }\na = { value = 2.0 }\nb = { value = 8.0 }\ng = { value = 9.81 }\n\
         k1 = { value = 5000.0 }\nk2 = { value = 3000.0 }\nk3 = { value = 9000.0 }\n",
    );
    s
}

#[test]
fn perfect_masses_and_modes_flat_airplane_decouples_with_effective_frequency() {
    let mut ctx = Context::new();
    let sys = build(&mut ctx, &perfect_flat_airplane());
    let eom = quasi::derive(&mut ctx, &sys).expect("quasi derivation");
    let res = eom.residual(&mut ctx);
    let jxx = "(4*m*b^2 + 12*m*eta1^2 + 4*m*eta2^2 + 12*m*eta3^2)";
    let jyy = "(6*m*a^2 + 12*m*eta1^2 + 4*m*eta2^2 + 12*m*eta3^2)";
    let jzz = "(6*m*a^2 + 4*m*b^2)";
    let jdot = "(24*m*eta1*eta1' + 8*m*eta2*eta2' + 24*m*eta3*eta3')";
    let expected = [
        "6*m*(u' + q*w - r*v) + 6*m*g*sin(theta)".to_string(),
        "6*m*(v' + r*u - p*w) - 6*m*g*cos(theta)*sin(phi)".to_string(),
        "6*m*(w' + p*v - q*u) - 6*m*g*cos(theta)*cos(phi)".to_string(),
        format!("{jxx}*p' + {jdot}*p + ({jzz} - {jyy})*q*r"),
        format!("{jyy}*q' + {jdot}*q + ({jxx} - {jzz})*r*p"),
        format!("{jzz}*r' + ({jyy} - {jxx})*p*q"),
        "12*m*eta1'' + (k1 - 12*m*(p^2 + q^2))*eta1".to_string(),
        "4*m*eta2'' + (k2 - 4*m*(p^2 + q^2))*eta2".to_string(),
        "12*m*eta3'' + (k3 - 12*m*(p^2 + q^2))*eta3".to_string(),
    ];
    for (r, e) in expected.iter().enumerate() {
        let e = parse(&mut ctx, e).unwrap();
        let d = ctx.sub(res[r], e);
        assert!(
            ctx.equivalent(d, Context::ZERO),
            "equation {r}: residual − expected = {}",
            {
                let s = ctx.simplify(d);
                to_text(&ctx, s)
            }
        );
    }
    // and the general machinery agrees with Lagrange on this model too
    check_against_lagrange(&mut ctx, &sys, &eom, 1e-10);
}
