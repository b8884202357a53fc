//! Every derivation method against every other, numerically, on every built-in and test
//! model: the coordinate accelerations `q''` at random states (random `q`, `q'`, `t`,
//! parameters) must agree to 1e-9 relative, and so must the constraint forces of prescribed
//! coordinates.
//!
//! To add a method or a model: push a [`Case`] in [`cases`]. Methods with quasi-speeds are
//! compared through [`coordinate_accelerations`], which maps the speeds back to `q''` with the
//! kinematics `q' = G(q) u`.

use hamel_mech::{derive, BuildOptions, EquationsOfMotion, Method, Model, System};
use hamel_num::linalg::solve;
use hamel_num::random::SplitMix64;
use hamel_sym::{Context, DiffCache, ExprId, SymbolId};
use std::collections::HashMap;

/// One model and the methods to compare on it.
pub struct Case {
    /// Label for messages.
    pub label: String,
    pub model: Model,
    pub opts: BuildOptions,
    pub methods: Vec<Method>,
}

fn builtin(name: &str) -> Model {
    hamel_mech::builtin::builtin(name)
        .expect("built-in exists")
        .expect("built-in parses")
}

/// A cart with a pendulum, point masses (so Olsen applies), two named inputs (a force `F` and
/// an angle `delta`) and two added first-order states (a lagged velocity `lag` and a force
/// actuator `act`) feeding the generalised forces, a load and the potential. `quasi` adds a
/// `[quasi]` table (speeds other than the rates).
pub const LAGGED_CART: &str = r#"name = "lagged-cart-pendulum"
potential = "k*x^2/2 - m*g*l*cos(theta) + k*l*delta*x"
dissipation = "c*x'^2/2 + c*lag*x'"
[coordinates]
x = { unit = "m" }
theta = { unit = "rad" }
[parameters]
M = { value = 2.0, unit = "kg" }
m = { value = 0.5, unit = "kg" }
l = { value = 0.8, unit = "m" }
g = { value = 9.81, unit = "m/s^2" }
k = { value = 20.0, unit = "N/m" }
c = { value = 0.3, unit = "N*s/m" }
b = { value = 1.5, unit = "N*s/m" }
tau = { value = 0.2, unit = "s" }
[inputs]
F = { value = 0.0, unit = "N", doc = "force on the cart" }
delta = { value = 0.0, unit = "rad", doc = "tilt of the spring anchor" }
[states]
lag = { rate = "(l*theta'*cos(theta) + x' - lag)/tau", unit = "m/s", doc = "lagged bob velocity" }
act = { rate = "(F + b*lag*delta - act)/tau", unit = "N", doc = "actuator force" }
[generalized_forces]
x = "act - b*lag"
theta = "m*g*l*delta*sin(theta)"
[[masses]]
mass = "M"
position = ["x", "0", "0"]
[[masses]]
mass = "m"
position = ["x + l*sin(theta)", "-l*cos(theta)", "0"]
[[loads]]
force = ["F/10", "act/5", "0"]
point = ["x + l*sin(theta)", "-l*cos(theta)", "0"]
"#;

fn lagged_cart(quasi: bool) -> Model {
    let mut src = LAGGED_CART.to_string();
    if quasi {
        src.push_str("[quasi]\nv = \"x' + l*cos(theta)*theta'\"\nw = \"theta'\"\n");
    }
    Model::from_toml(&src, "lagged-cart").expect("lagged cart parses")
}

fn flex(n: usize) -> Model {
    let path = format!("{}/benches/data/flex-{n}.toml", env!("CARGO_MANIFEST_DIR"));
    Model::from_path(std::path::Path::new(&path)).expect("flex model parses")
}

const ALL3: [Method; 3] = [Method::Lagrange, Method::Whittaker, Method::Olsen];
/// Unprescribed models: Boltzmann–Hamel too (with no [quasi] table its speeds are the rates).
const ALL4: [Method; 4] = [
    Method::Lagrange,
    Method::Whittaker,
    Method::Olsen,
    Method::Quasi,
];

pub fn cases() -> Vec<Case> {
    let case = |label: &str, model: Model, prescribe: &[(&str, &str)], methods: &[Method]| Case {
        label: label.to_string(),
        model,
        opts: BuildOptions {
            set: vec![],
            prescribe: prescribe
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
        },
        methods: methods.to_vec(),
    };
    vec![
        case("sprung-pendulum", builtin("sprung-pendulum"), &[], &ALL4),
        case(
            "sprung-pendulum, theta = Omega t",
            builtin("sprung-pendulum"),
            &[("theta", "Omega*t")],
            &ALL3,
        ),
        case(
            "sprung-pendulum, theta = theta0 sin(omega t)",
            builtin("sprung-pendulum"),
            &[("theta", "theta0*sin(omega*t)")],
            &ALL3,
        ),
        case(
            "sprung-pendulum, r prescribed",
            builtin("sprung-pendulum"),
            &[("r", "r0 + a*cos(w*t)")],
            &ALL3,
        ),
        case("double-pendulum", builtin("double-pendulum"), &[], &ALL4),
        case(
            "double-pendulum, th1 = A sin(w t)",
            builtin("double-pendulum"),
            &[("th1", "A*sin(w*t)")],
            &ALL3,
        ),
        case("spring-chain", builtin("spring-chain"), &[], &ALL4),
        case(
            "spring-chain, x1 = a sin(W t)",
            builtin("spring-chain"),
            &[("x1", "a*sin(W*t)")],
            &ALL3,
        ),
        case(
            "rotating-particle",
            builtin("rotating-particle"),
            &[],
            &ALL4,
        ),
        case(
            "flex-1 (energies only: no masses for Olsen)",
            flex(1),
            &[],
            &[Method::Lagrange, Method::Whittaker, Method::Quasi],
        ),
        case(
            "lagged cart-pendulum (inputs, added states)",
            lagged_cart(false),
            &[],
            &ALL4,
        ),
        case(
            "lagged cart-pendulum, [quasi] speeds",
            lagged_cart(true),
            &[],
            &ALL4,
        ),
        case(
            "lagged cart-pendulum, x = a sin(w t)",
            lagged_cart(false),
            &[("x", "a*sin(w*t)")],
            &ALL3,
        ),
        case(
            "rigid-aircraft (body-axis quasi-velocities)",
            builtin("rigid-aircraft"),
            &[],
            &[Method::Lagrange, Method::Whittaker, Method::Quasi],
        ),
    ]
}

/// Symbol values: a random state plus overrides.
struct Values(HashMap<SymbolId, f64>);

impl Values {
    fn get(&self, s: SymbolId) -> Option<f64> {
        self.0.get(&s).copied()
    }
}

fn eval(ctx: &Context, es: &[ExprId], v: &Values) -> Vec<f64> {
    ctx.eval_many(es, &|s| v.get(s)).expect("evaluates")
}

/// `q''` of the free coordinates at the state in `v` (coordinates `q`, rates `q'`, `t`,
/// parameters). Generic in the speeds: solves `G u = q'` for `u` (with `G = ∂(q')/∂u` of the
/// kinematics, which are linear in `u`), `M u' = f` for `u'`, and forms
/// `q'' = Σ_j ∂k/∂q_j q'_j + Σ_k ∂k/∂u_k u'_k + ∂k/∂t` with `k` the kinematics.
/// Returns `(q'', u')`; `v` gets the speed and speed-rate values.
pub fn coordinate_accelerations(
    ctx: &mut Context,
    eom: &EquationsOfMotion,
    v: &mut HashMap<SymbolId, f64>,
) -> (Vec<f64>, Vec<f64>) {
    let n = eom.ndof();
    let mut d = DiffCache::new();
    let t = ctx.time();
    let rate = |ctx: &mut Context, e: ExprId| {
        let s = ctx.symbol_id(e).expect("symbol");
        ctx.derivative_of_symbol(s, 1)
    };
    let qd: Vec<ExprId> = eom.coordinates.iter().map(|&q| rate(ctx, q)).collect();
    let ud: Vec<ExprId> = eom.speeds.iter().map(|&u| rate(ctx, u)).collect();
    // u from q' (skip when the speeds are the rates)
    if eom.speeds != qd {
        let mut g = Vec::new();
        for i in 0..n {
            for k in 0..n {
                g.push(d.diff(ctx, eom.kinematics[i], eom.speeds[k]));
            }
        }
        for &u in &eom.speeds {
            v.insert(ctx.symbol_id(u).unwrap(), 0.0);
        }
        let vals = Values(v.clone());
        let gv = eval(ctx, &g, &vals);
        let qdv: Vec<f64> = qd.iter().map(|&x| v[&ctx.symbol_id(x).unwrap()]).collect();
        let u = solve(&gv, &qdv).expect("kinematics invertible");
        for (k, &s) in eom.speeds.iter().enumerate() {
            v.insert(ctx.symbol_id(s).unwrap(), u[k]);
        }
    }
    let vals = Values(v.clone());
    let mut roots: Vec<ExprId> = eom.mass_matrix.iter().flatten().copied().collect();
    roots.extend(&eom.forcing);
    let r = eval(ctx, &roots, &vals);
    let udv = solve(&r[..n * n], &r[n * n..]).expect("mass matrix invertible");
    for (k, &s) in ud.iter().enumerate() {
        v.insert(ctx.symbol_id(s).unwrap(), udv[k]);
    }
    // q'' from the kinematics
    let mut qdd_terms = Vec::new();
    for i in 0..n {
        let k = eom.kinematics[i];
        let mut terms = Vec::new();
        for j in 0..n {
            let a = d.diff(ctx, k, eom.coordinates[j]);
            terms.push(ctx.mul(a, qd[j]));
            let b = d.diff(ctx, k, eom.speeds[j]);
            terms.push(ctx.mul(b, ud[j]));
        }
        terms.push(d.diff(ctx, k, t));
        qdd_terms.push(ctx.add_many(terms));
    }
    let vals = Values(v.clone());
    (eval(ctx, &qdd_terms, &vals), udv)
}

struct Outcome {
    qdd: Vec<f64>,
    constraint: Vec<f64>,
    /// `z'` of the added states.
    zdot: Vec<f64>,
}

/// Every expression of the canonical form reads only the state `(q, u, z)`, the inputs, the
/// parameters and `t` (prescribed coordinates substituted; with quasi-speeds no `q'` left).
fn check_canonical_symbols(ctx: &Context, eom: &EquationsOfMotion, label: &str) {
    let mut allowed: Vec<ExprId> = eom.coordinates.clone();
    allowed.extend(&eom.speeds);
    allowed.extend(&eom.added_states);
    allowed.extend(&eom.inputs);
    allowed.extend(&eom.parameters);
    allowed.push(ctx.time());
    let mut roots: Vec<ExprId> = eom.mass_matrix.iter().flatten().copied().collect();
    roots.extend(&eom.forcing);
    roots.extend(&eom.kinematics);
    roots.extend(&eom.added_rates);
    for e in roots {
        for s in ctx.free_symbols(e) {
            let x = ctx.symbol_info(s).expr();
            assert!(
                allowed.contains(&x),
                "{label} by {}: `{}` in `{}` is not a state, input, parameter or t",
                eom.method.name(),
                ctx.symbol_name(s),
                hamel_sym::to_text(ctx, e)
            );
        }
    }
    for p in &eom.inputs {
        assert!(
            !eom.parameters.contains(p),
            "{label}: an input among the parameters"
        );
    }
}

fn run(case: &Case, method: Method, seed: u64) -> Outcome {
    let mut ctx = Context::new();
    let sys: System = case
        .model
        .build(&mut ctx, &case.opts)
        .unwrap_or_else(|e| panic!("{}: {e}", case.label));
    let eom = derive(&mut ctx, &sys, method)
        .unwrap_or_else(|e| panic!("{} by {}: {e}", case.label, method.name()));
    let mut rng = SplitMix64::new(seed);
    let state = sys.random_state(&mut ctx, &mut rng);
    let mut v: HashMap<SymbolId, f64> = state.0.into_iter().collect();
    // Parameters that are zero in the file (applied forces, say) get random values, so that
    // every term is exercised.
    for p in &sys.parameters {
        if p.value == Some(0.0) {
            v.insert(ctx.symbol_id(p.symbol).unwrap(), rng.uniform(0.5, 1.5));
        }
    }
    check_canonical_symbols(&ctx, &eom, &case.label);
    assert_eq!(eom.added_states.len(), sys.added_states.len());
    assert_eq!(eom.added_rates.len(), sys.added_states.len());
    assert_eq!(eom.inputs.len(), eom.input_values.len());
    let (qdd, _) = coordinate_accelerations(&mut ctx, &eom, &mut v);
    let forces: Vec<ExprId> = eom.constraint_forces.iter().map(|c| c.force).collect();
    let vals = Values(v);
    let constraint = eval(&ctx, &forces, &vals);
    let zdot = eval(&ctx, &eom.added_rates, &vals);
    Outcome {
        qdd,
        constraint,
        zdot,
    }
}

fn close(a: &[f64], b: &[f64]) -> bool {
    let scale = a.iter().chain(b).fold(1e-12f64, |s, x| s.max(x.abs()));
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-9 * scale)
}

#[test]
fn every_method_agrees_with_every_other_on_every_model() {
    for case in cases() {
        for seed in [1u64, 2, 3] {
            let results: Vec<(Method, Outcome)> = case
                .methods
                .iter()
                .map(|&m| (m, run(&case, m, seed)))
                .collect();
            let (m0, r0) = &results[0];
            for (m, r) in &results[1..] {
                assert!(
                    close(&r0.qdd, &r.qdd),
                    "{} (seed {seed}): q'' by {} {:?} vs {} {:?}",
                    case.label,
                    m0.name(),
                    r0.qdd,
                    m.name(),
                    r.qdd
                );
                assert!(
                    close(&r0.zdot, &r.zdot),
                    "{} (seed {seed}): added-state rates by {} {:?} vs {} {:?}",
                    case.label,
                    m0.name(),
                    r0.zdot,
                    m.name(),
                    r.zdot
                );
                assert!(
                    close(&r0.constraint, &r.constraint),
                    "{} (seed {seed}): constraint forces by {} {:?} vs {} {:?}",
                    case.label,
                    m0.name(),
                    r0.constraint,
                    m.name(),
                    r.constraint
                );
            }
        }
    }
}

/// The double pendulum against its textbook closed form (e.g. Meirovitch 1970):
/// with `d = th1 - th2`, `M = m1 + m2`,
/// `th1'' = (−g(2m1+m2) sin th1 − m2 g sin(th1−2th2) − 2 sin d m2 (th2'² l2 + th1'² l1 cos d)) / (l1 (2m1 + m2 − m2 cos 2d))`,
/// `th2'' = 2 sin d (th1'² l1 M + g M cos th1 + th2'² l2 m2 cos d) / (l2 (2m1 + m2 − m2 cos 2d))`.
#[test]
fn double_pendulum_matches_closed_form() {
    let case = &cases()[4];
    assert_eq!(case.label, "double-pendulum");
    for method in ALL3 {
        let mut ctx = Context::new();
        let sys = case.model.build(&mut ctx, &case.opts).unwrap();
        let eom = derive(&mut ctx, &sys, method).unwrap();
        let mut rng = SplitMix64::new(7);
        let state = sys.random_state(&mut ctx, &mut rng);
        let mut v: HashMap<SymbolId, f64> = state.0.into_iter().collect();
        let (qdd, _) = coordinate_accelerations(&mut ctx, &eom, &mut v);
        let val = |ctx: &Context, n: &str| v[&ctx.symbol_id(ctx.lookup(n).unwrap()).unwrap()];
        let (t1, t2, w1, w2) = (
            val(&ctx, "th1"),
            val(&ctx, "th2"),
            val(&ctx, "th1'"),
            val(&ctx, "th2'"),
        );
        let (m1, m2, l1, l2, g) = (
            val(&ctx, "m1"),
            val(&ctx, "m2"),
            val(&ctx, "l1"),
            val(&ctx, "l2"),
            val(&ctx, "g"),
        );
        let d = t1 - t2;
        let den = 2.0 * m1 + m2 - m2 * (2.0 * d).cos();
        let a1 = (-g * (2.0 * m1 + m2) * t1.sin()
            - m2 * g * (t1 - 2.0 * t2).sin()
            - 2.0 * d.sin() * m2 * (w2 * w2 * l2 + w1 * w1 * l1 * d.cos()))
            / (l1 * den);
        let a2 = 2.0
            * d.sin()
            * (w1 * w1 * l1 * (m1 + m2) + g * (m1 + m2) * t1.cos() + w2 * w2 * l2 * m2 * d.cos())
            / (l2 * den);
        assert!(
            close(&qdd, &[a1, a2]),
            "{}: {qdd:?} vs {:?}",
            method.name(),
            [a1, a2]
        );
    }
}
