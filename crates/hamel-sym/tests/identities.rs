//! One-line identity tests of the calculus and simplification passes (`sym!`, see
//! `hamel_sym::testing`). `=>` checks equality by the canonical normal form of the difference,
//! `=>>` checks the exact canonical form an operation returns. Expected results are the
//! textbook derivatives and identities (worked by hand).

use hamel_sym::sym;

// ----- derivatives of every function ---------------------------------------------------------

#[test]
fn derivatives_of_functions() {
    sym!("d(sin(x), x)" =>> "cos(x)");
    sym!("d(cos(x), x)" =>> "-sin(x)");
    sym!("d(tan(x), x)" =>> "1/cos(x)^2");
    sym!("d(tan(x), x)" => "1 + tan(x)^2");
    sym!("d(exp(x), x)" =>> "exp(x)");
    sym!("d(ln(x), x)" =>> "1/x");
    sym!("d(abs(x), x)" =>> "sign(x)");
    sym!("d(sign(x), x)" =>> "0");
    sym!("d(sqrt(x), x)" =>> "1/(2*sqrt(x))");
    sym!("d(x^n, x)" =>> "n*x^(n-1)");
    sym!("d(a^x, x)" =>> "a^x*ln(a)");
    sym!("d(x^x, x)" => "x^x*(ln(x) + 1)");
    sym!("d(x^3, x)" =>> "3*x^2");
    sym!("d(1/x, x)" =>> "-1/x^2");
    sym!("d(5, x)" =>> "0");
    sym!("d(y, x)" =>> "0");
    sym!("d(x, x)" =>> "1");
}

#[test]
fn chain_product_quotient_rules() {
    sym!("d(sin(x)^2, x)" => "2*sin(x)*cos(x)");
    sym!("d(sin(x)^2, x)" =>> "2*sin(x)*cos(x)");
    sym!("d(sin(x^2), x)" =>> "2*x*cos(x^2)");
    sym!("d(exp(sin(x)), x)" =>> "cos(x)*exp(sin(x))");
    sym!("d(ln(cos(x)), x)" => "-tan(x)");
    sym!("d(sqrt(1 + x^2), x)" => "x/sqrt(1 + x^2)");
    sym!("d(x*sin(x), x)" =>> "sin(x) + x*cos(x)");
    sym!("d(x*y*z, y)" =>> "x*z");
    sym!("d(sin(x)/x, x)" => "cos(x)/x - sin(x)/x^2");
    sym!("d((x + 1)/(x - 1), x)" => "-2/(x - 1)^2");
    sym!("d(abs(sin(x)), x)" =>> "sign(sin(x))*cos(x)");
    sym!("d(x^4, x, 2)" =>> "12*x^2");
    sym!("d(sin(x), x, 4)" =>> "sin(x)");
    sym!("d(d(x^2*y^3, x), y)" =>> "6*x*y^2");
    sym!("d(d(x^2*y^3, y), x)" =>> "6*x*y^2");
}

#[test]
fn derivative_with_respect_to_subexpressions() {
    sym!("d(sin(theta)^3 + cos(theta), sin(theta))" =>> "3*sin(theta)^2");
    sym!("d(1/2*m*r'^2 + 1/2*m*r^2*theta'^2, r')" =>> "m*r'");
    sym!("d(1/2*m*r'^2 + 1/2*m*r^2*theta'^2, theta')" =>> "m*r^2*theta'");
    sym!("d(1/2*m*r'^2 + 1/2*m*r^2*theta'^2, r)" =>> "m*r*theta'^2");
}

// ----- time derivatives ------------------------------------------------------------------------

#[test]
fn time_derivatives_of_coordinates() {
    sym!("dt(1/2*m*(r'^2 + r^2*theta'^2))" => "m*r'*r'' + m*r*r'*theta'^2 + m*r^2*theta'*theta''");
    sym!("expand(dt(1/2*m*(r'^2 + r^2*theta'^2)))" =>> "m*r'*r'' + m*r*r'*theta'^2 + m*r^2*theta'*theta''");
    sym!(coords "x"; "dt(x^2)" =>> "2*x*x'");
    sym!(coords "x"; "dt(x')" =>> "x''");
    sym!(coords "theta"; "dt(sin(theta))" =>> "cos(theta)*theta'");
    sym!(coords "theta"; "dt(dt(sin(theta)))" => "cos(theta)*theta'' - sin(theta)*theta'^2");
    sym!("dt(t^2)" =>> "2*t");
    sym!(coords "x"; "dt(x*cos(Omega*t))" => "x'*cos(Omega*t) - Omega*x*sin(Omega*t)");
    sym!("dt(m*g*l)" =>> "0");
    sym!(coords "x"; "dt(exp(-c*t)*x)" => "exp(-c*t)*(x' - c*x)");
}

#[test]
fn lagrange_equation_of_a_pendulum() {
    // T = 1/2 m l^2 theta'^2, V = -m g l cos(theta): d/dt dL/dtheta' - dL/dtheta
    sym!(coords "theta"; "dt(d(1/2*m*l^2*theta'^2 + m*g*l*cos(theta), theta'))" =>> "m*l^2*theta''");
    sym!(coords "theta"; "d(1/2*m*l^2*theta'^2 + m*g*l*cos(theta), theta)" =>> "-m*g*l*sin(theta)");
}

// ----- trigonometric identities -----------------------------------------------------------------

#[test]
fn trigonometric_identities() {
    sym!("sin(x)^2 + cos(x)^2" => "1");
    sym!("simplify(sin(x)^2 + cos(x)^2)" =>> "1");
    sym!("simplify(sin(a)^4 - cos(a)^4)" =>> "2*sin(a)^2 - 1");
    sym!("sin(a)^4 - cos(a)^4" => "1 - 2*cos(a)^2");
    sym!("1 + tan(x)^2" => "1/cos(x)^2");
    sym!("tan(x)*cos(x)" => "sin(x)");
    sym!("simplify(sin(x)/cos(x))" =>> "tan(x)");
    sym!("(sin(x) + cos(x))^2" => "1 + 2*sin(x)*cos(x)");
    sym!("sin(x)^6 + cos(x)^6" => "1 - 3*sin(x)^2*cos(x)^2");
    sym!("simplify(m*l^2*sin(theta)^2*phi'^2 + m*l^2*cos(theta)^2*phi'^2)" =>> "m*l^2*phi'^2");
    sym!("simplify(sqrt(sin(x)^2 + cos(x)^2))" =>> "1");
    sym!("simplify(exp(sin(y)^2 + cos(y)^2))" =>> "exp(1)");
    sym!("cos(-x) - cos(x)" =>> "0");
    sym!("sin(-x) + sin(x)" =>> "0");
}

#[test]
fn not_equal_is_detected() {
    let r = std::panic::catch_unwind(|| sym!("sin(x)^2" => "cos(x)^2"));
    assert!(r.is_err());
    let r = std::panic::catch_unwind(|| sym!("(x + 1)^2" => "x^2 + 1"));
    assert!(r.is_err());
    let r = std::panic::catch_unwind(|| sym!("expand((x + 1)^2)" =>> "(x + 1)^2"));
    assert!(r.is_err());
}

// ----- expansion --------------------------------------------------------------------------------

#[test]
fn expansion() {
    sym!("expand((x + 1)^2)" =>> "x^2 + 2*x + 1");
    sym!("expand((x + y)^3)" =>> "x^3 + 3*x^2*y + 3*x*y^2 + y^3");
    sym!("expand((a + b)*(c + d))" =>> "a*c + a*d + b*c + b*d");
    sym!("expand((x - y)*(x + y))" =>> "x^2 - y^2");
    sym!("expand(sin((x + 1)^2))" =>> "sin(x^2 + 2*x + 1)");
    sym!("expand((a + b)^2/(c + d))" =>> "a^2/(c + d) + 2*a*b/(c + d) + b^2/(c + d)");
    sym!("expand(x*(1 + x*(1 + x)))" =>> "x + x^2 + x^3");
    sym!("expand(((a + b)*c)^2)" =>> "a^2*c^2 + 2*a*b*c^2 + b^2*c^2");
    sym!("expand((x + 1)^2 - x^2 - 2*x)" =>> "1");
    sym!("expand(2*(x + y)*z)" =>> "2*x*z + 2*y*z");
    sym!("expand(sqrt((x + 1)^2))" =>> "sqrt(x^2 + 2*x + 1)");
}

// ----- rational functions -----------------------------------------------------------------------

#[test]
fn rational_functions() {
    sym!("1/x + 1/y" => "(x + y)/(x*y)");
    sym!("together(1/x + 1/y)" =>> "(x + y)/(x*y)");
    sym!("a/(x + 1) + b/(x + 1)" => "(a + b)/(x + 1)");
    sym!("simplify(a/(x + 1) + b/(x + 1))" =>> "(a + b)/(x + 1)");
    sym!("simplify(x/(x + 1) + 1/(x + 1))" =>> "1");
    sym!("1/(x - 1) - 1/(x + 1)" => "2/(x^2 - 1)");
    sym!("sin(x)/cos(x) - tan(x)" => "0");
    sym!("1/(1 + 1/x)" => "x/(x + 1)");
}

// ----- substitution -----------------------------------------------------------------------------

#[test]
fn substitution() {
    sym!("subs(x + y + z, x + y = u)" =>> "u + z");
    sym!("subs(2*x + 2*y + z, x + y = u)" =>> "2*u + z");
    sym!("subs(m^2*l^3*g, m*l = a)" =>> "a^2*l*g");
    sym!("subs(x^5, x^2 = y)" =>> "y^2*x");
    sym!("subs(x - y, x = y, y = x)" =>> "y - x");
    sym!("subs(sin(theta)^2 + cos(theta), sin(theta) = s, cos(theta) = c)" =>> "s^2 + c");
    sym!("subs(sin(x)^2, x = 0)" =>> "0");
    sym!("subs(cos(x + y), x = -y)" =>> "1");
}

// ----- coefficients and collection on a sprung pendulum ------------------------------------------

/// Radial equation of a spring pendulum (mass m on a spring of stiffness k, rest length L,
/// damper c, polar coordinates r, theta from the downward vertical):
/// `m r'' - m r theta'^2 + c r' + k (r - L) - m g cos(theta) = 0`.
const RADIAL: &str = "m*r'' - m*r*theta'^2 + c*r' + k*(r - L) - m*g*cos(theta)";

fn with(op: &str, args: &str) -> String {
    format!("{op}({RADIAL}, {args})")
}

#[test]
fn mass_damping_stiffness_of_a_sprung_pendulum() {
    use hamel_sym::testing::check;
    check("", &with("coeff", "r'', 1"), "m", true);
    check("", &with("coeff", "r', 1"), "c", true);
    check("", &with("coeff", "r, 1"), "k - m*theta'^2", true);
    check(
        "",
        &with("coeff", "r, 0"),
        "m*r'' + c*r' - k*L - m*g*cos(theta)",
        true,
    );
    check("", &with("coeff", "theta', 2"), "-m*r", true);
    check("", &with("coeff", "cos(theta), 1"), "-m*g", true);
    check("", &with("coeff", "r'', 2"), "0", true);
    check("", &with("collect", "r"), RADIAL, false);
    check(
        "",
        &with("collect", "r"),
        "(k - m*theta'^2)*r + m*r'' + c*r' - k*L - m*g*cos(theta)",
        true,
    );
}

#[test]
fn coefficient_and_collect() {
    sym!("coeff((x + 1)^3, x, 2)" =>> "3");
    sym!("coeff(a*x^2 + b*x + c, x, 0)" =>> "c");
    sym!("coeff(a*sin(t)^2 + b*sin(t), sin(t), 2)" =>> "a");
    sym!("coeff(k*x - m*Omega^2*x + m*x'', x, 1)" =>> "k - m*Omega^2");
    sym!("collect(a*x + b*x + a*y, x)" =>> "(a + b)*x + a*y");
    sym!("collect(a*x^2 + b*x^2 + c*x*y + d*x*y, x, y)" =>> "(a + b)*x^2 + (c + d)*x*y");
    sym!("collect(a*x*sin(p)^2 + a*x*cos(p)^2, x)" =>> "a*x");
    sym!("simplify(k*x - m*Omega^2*x + m*x'')" =>> "(k - m*Omega^2)*x + m*x''");
}

// ----- rotation matrices ------------------------------------------------------------------------

#[test]
fn rotation_matrix_321_is_orthogonal_with_unit_determinant() {
    use hamel_sym::{parse, Context};
    let mut c = Context::new();
    // 3-2-1 (yaw psi, pitch theta, roll phi) direction cosine matrix (Stevens & Lewis, eq. 1.3-20)
    let src = [
        ["cos(theta)*cos(psi)", "cos(theta)*sin(psi)", "-sin(theta)"],
        [
            "sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi)",
            "sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi)",
            "sin(phi)*cos(theta)",
        ],
        [
            "cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi)",
            "cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi)",
            "cos(phi)*cos(theta)",
        ],
    ];
    let r: Vec<Vec<_>> = src
        .iter()
        .map(|row| row.iter().map(|s| parse(&mut c, s).unwrap()).collect())
        .collect();
    // R^T R = I
    for i in 0..3 {
        for j in 0..3 {
            let terms: Vec<_> = (0..3).map(|k| c.mul(r[k][i], r[k][j])).collect();
            let s = c.add_many(terms);
            let want = if i == j { 1 } else { 0 };
            let w = c.int(want);
            assert!(c.equivalent(s, w), "(R^T R)[{i}][{j}]");
            assert_eq!(c.simplify(s), w);
        }
    }
    // det R = 1 by cofactor expansion
    let m = |c: &mut hamel_sym::Context, a, b, d, e| {
        let x = c.mul(a, e);
        let y = c.mul(b, d);
        c.sub(x, y)
    };
    let c0 = m(&mut c, r[1][1], r[1][2], r[2][1], r[2][2]);
    let c1 = m(&mut c, r[1][0], r[1][2], r[2][0], r[2][2]);
    let c2 = m(&mut c, r[1][0], r[1][1], r[2][0], r[2][1]);
    let t0 = c.mul(r[0][0], c0);
    let t1 = c.mul(r[0][1], c1);
    let t2 = c.mul(r[0][2], c2);
    let d = c.sub(t0, t1);
    let d = c.add(d, t2);
    assert_eq!(c.simplify(d), hamel_sym::Context::ONE);
    assert_eq!(c.trig_normal(d), hamel_sym::Context::ONE);
}

// ----- Taylor expansion / linearisation ----------------------------------------------------------

#[test]
fn taylor_and_linearisation() {
    sym!("taylor(sin(x), x = 0, 5)" =>> "x - x^3/6 + x^5/120");
    sym!("taylor(cos(x), x = 0, 4)" =>> "1 - x^2/2 + x^4/24");
    sym!("taylor(exp(x), x = 0, 3)" =>> "1 + x + x^2/2 + x^3/6");
    sym!("taylor(1/(1 - x), x = 0, 3)" =>> "1 + x + x^2 + x^3");
    sym!("taylor(x*y, x = 1, y = 2, 1)" => "2 + 2*(x - 1) + (y - 2)");
    sym!("taylor(x*y, x = 1, y = 2, 2)" => "x*y");
    sym!("taylor(sin(x)*cos(y), x = 0, y = 0, 3)" => "x - x^3/6 - x*y^2/2");
    // pendulum linearised about the hanging equilibrium, and about any angle a
    sym!("taylor(m*l^2*theta'' + m*g*l*sin(theta), theta = 0, theta'' = 0, 1)" =>> "m*l^2*theta'' + m*g*l*theta");
    sym!("taylor(m*g*l*sin(theta), theta = a, 1)" => "m*g*l*sin(a) + m*g*l*cos(a)*(theta - a)");
    sym!("taylor(ln(x), x = 1, 2)" =>> "(x - 1) - (x - 1)^2/2");
}

#[test]
fn linear_coefficients_and_common_factors() {
    use hamel_sym::{parse, Context};
    let mut c = Context::new();
    let e = parse(
        &mut c,
        "m*l^2*a'' + m*l*b''*cos(a - b) + c*a' + m*g*l*sin(a)",
    )
    .unwrap();
    let add = parse(&mut c, "a''").unwrap();
    let bdd = parse(&mut c, "b''").unwrap();
    let (k, rest) = c.linear_coefficients(e, &[add, bdd]).unwrap();
    assert_eq!(k[0], parse(&mut c, "m*l^2").unwrap());
    assert_eq!(k[1], parse(&mut c, "m*l*cos(a - b)").unwrap());
    assert_eq!(rest, parse(&mut c, "c*a' + m*g*l*sin(a)").unwrap());
    let nl = parse(&mut c, "a''^2 + b''").unwrap();
    assert!(c.linear_coefficients(nl, &[add, bdd]).is_none());
    let inside = parse(&mut c, "sin(a'') + b''").unwrap();
    assert!(c.linear_coefficients(inside, &[add, bdd]).is_none());
    let s = parse(&mut c, "g*l*m0 + g*l^2*m1").unwrap();
    let f = c.factor_common(s);
    assert_eq!(f, parse(&mut c, "g*l*(m0 + l*m1)").unwrap());
    sym!("simplify(g*l*m0*sin(theta) + g*l*m1*sin(theta))" =>> "g*l*(m0 + m1)*sin(theta)");
}

/// Spring pendulum by Lagrange's equations, `L = T - V` with
/// `T = 1/2 m (r'^2 + r^2 theta'^2)`, `V = -m g r cos(theta) + 1/2 k (r - L0)^2`; the textbook
/// equations (e.g. Goldstein-style derivation): `m r'' - m r theta'^2 - m g cos(theta) +
/// k (r - L0) = 0` and `m r^2 theta'' + 2 m r r' theta' + m g r sin(theta) = 0`.
#[test]
fn spring_pendulum_by_lagrange() {
    const L: &str = "1/2*m*(r'^2 + r^2*theta'^2) + m*g*r*cos(theta) - 1/2*k*(r - L0)^2";
    use hamel_sym::testing::check;
    let radial = format!("simplify(dt(d({L}, r')) - d({L}, r))");
    check(
        "r, theta",
        &radial,
        "m*r'' - m*r*theta'^2 - m*g*cos(theta) + k*r - k*L0",
        true,
    );
    let angular = format!("simplify(dt(d({L}, theta')) - d({L}, theta))");
    check(
        "r, theta",
        &angular,
        "m*r^2*theta'' + 2*m*r*r'*theta' + m*g*r*sin(theta)",
        true,
    );
    // rotating-frame oscillator: the centrifugal term joins the stiffness
    let rot = "1/2*m*(x'^2 + Omega^2*x^2) - 1/2*k*x^2";
    let eq = format!("simplify(dt(d({rot}, x')) - d({rot}, x))");
    check("x", &eq, "m*x'' + (k - m*Omega^2)*x", true);
    let eq = format!("coeff(dt(d({rot}, x')) - d({rot}, x), x, 1)");
    check("x", &eq, "k - m*Omega^2", true);
}

#[test]
fn deep_expressions_do_not_overflow_the_stack() {
    use hamel_sym::Context;
    let mut c = Context::new();
    let x = c.symbol("x");
    let y = c.symbol("y");
    let mut e = x;
    for i in 0..10_000 {
        let s = if i % 2 == 0 { c.sin(e) } else { c.cos(e) };
        let p = c.add(s, y);
        e = c.mul(p, x);
    }
    let d = c.diff(e, x);
    let s = c.subs(d, &[(y, Context::ONE)]);
    let v = c.eval(s, &|_| Some(0.1)).unwrap();
    assert!(v.is_finite());
    let ex = c.expand(e);
    let tn = c.trig_normal(e);
    assert!(c.dag_size(&[ex]) > 10_000 && c.dag_size(&[tn]) > 10_000);
    let z = c.sub(e, e);
    assert!(c.equivalent(z, Context::ZERO));
    let t = c.dt(e);
    assert_eq!(t, Context::ZERO); // x and y are parameters
}

#[test]
fn differentiator_memo_is_shared_across_calls() {
    use hamel_sym::{parse, Context, DiffCache, Differentiator};
    let mut c = Context::new();
    let t = parse(
        &mut c,
        "1/2*m*(x'^2 + y'^2) + 1/2*J*(x'*cos(a) + y'*sin(a))^2 + k*x*y*cos(a)",
    )
    .unwrap();
    let x = c.coordinate("x");
    let xd = c.symbol("x'");
    let yd = c.symbol("y'");
    // dT/dq'_j for both j, then d/dx of those with one memo
    let px = c.diff(t, xd);
    let py = c.diff(t, yd);
    let a_sym = c.symbol("a");
    let mut dx = Differentiator::partial(&c, a_sym);
    let a = dx.diff(&mut c, px);
    let after_first = dx.memo_len();
    let b = dx.diff(&mut c, py);
    assert!(
        dx.memo_len() < 2 * after_first,
        "shared nodes are not differentiated twice"
    );
    assert_eq!(a, c.diff(px, a_sym));
    assert_eq!(b, c.diff(py, a_sym));
    let again = dx.memo_len();
    let _ = dx.diff(&mut c, px);
    assert_eq!(dx.memo_len(), again);
    // DiffCache gives the same as the one-off calls
    let mut cache = DiffCache::new();
    assert_eq!(cache.diff(&mut c, t, xd), px);
    assert_eq!(cache.dt(&mut c, px), c.dt(px));
    let e = c.diff(t, x);
    let want = parse(&mut c, "k*y*cos(a)").unwrap();
    assert_eq!(e, want);
    let an = c.symbol("a");
    let e = c.diff(px, an);
    let want = parse(
        &mut c,
        "J*(-x'*sin(a) + y'*cos(a))*cos(a) - J*(x'*cos(a) + y'*sin(a))*sin(a)",
    )
    .unwrap();
    assert!(c.equivalent(e, want));
}

#[test]
fn evaluation_of_derived_expressions() {
    use hamel_sym::{parse, Context, EvalError};
    let mut c = Context::new();
    let e = parse(&mut c, "sin(x)^2*exp(y)/x").unwrap();
    let x = c.symbol("x");
    let d = c.diff(e, x);
    let xs = c.symbol_id(x).unwrap();
    let y = c.symbol("y");
    let ys = c.symbol_id(y).unwrap();
    let val = |s| {
        if s == xs {
            Some(0.7)
        } else if s == ys {
            Some(-0.3)
        } else {
            None
        }
    };
    let got = c.eval(d, &val).unwrap();
    let (xv, yv) = (0.7f64, -0.3f64);
    let want = yv.exp() * (2.0 * xv.sin() * xv.cos() / xv - xv.sin().powi(2) / (xv * xv));
    assert!((got - want).abs() < 1e-14, "{got} vs {want}");
    let z = parse(&mut c, "z + x").unwrap();
    match c.eval(z, &val) {
        Err(EvalError::UnboundSymbol { name, .. }) => assert_eq!(name, "z"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn more_collect_and_equivalence() {
    sym!("collect(a*sin(q)*x + b*sin(q) + c*x, sin(q))" => "(a*x + b)*sin(q) + c*x");
    sym!("collect(a*sin(q)*x + b*sin(q) + c*x, sin(q))" =>> "(a*x + b)*sin(q) + c*x");
    sym!("coeff(m*l^2*theta'' + m*l*cos(theta)*x'' + c*theta', x'', 1)" =>> "m*l*cos(theta)");
    sym!("coeff((1 + sin(a))^2, sin(a), 1)" =>> "2");
    sym!("simplify((x^2 - 1)/(x - 1) - (x + 1))" =>> "0");
    sym!("simplify(cos(b)^2*sin(a)^2 + cos(a)^2*cos(b)^2 + sin(b)^2)" =>> "1");
}

#[test]
fn trig_normal_form_and_trigsimp() {
    sym!("normal(sin(x)^2)" =>> "1 - cos(x)^2");
    sym!("normal(sin(x)^3)" =>> "sin(x) - sin(x)*cos(x)^2");
    sym!("normal(tan(x)*cos(x)^2)" =>> "sin(x)*cos(x)");
    sym!("normal(cos(x)^2 - 1)" =>> "normal(-sin(x)^2)");
    sym!("trigsimp(cos(x)^4 - 2*cos(x)^2 + 1)" =>> "sin(x)^4");
    sym!("trigsimp(sin(y)*cos(y)^2 + sin(y)^3)" =>> "sin(y)");
    sym!("trigsimp(sin(x)^2/cos(x)^2)" =>> "tan(x)^2");
    // angle-addition is outside the normal form: a different atom, reported unequal
    let r = std::panic::catch_unwind(|| sym!("sin(2*x)" => "2*sin(x)*cos(x)"));
    assert!(r.is_err());
}

#[test]
fn float_constants_and_undefined() {
    sym!("d(float(2.5)*x^2, x)" =>> "float(5.0)*x");
    sym!("expand(float(0.5)*(x + y))" =>> "float(0.5)*x + float(0.5)*y");
    use hamel_sym::Context;
    let mut c = Context::new();
    let x = c.symbol("x");
    let u = c.div(x, Context::ZERO);
    assert_eq!(c.diff(u, x), Context::UNDEFINED);
    assert_eq!(c.simplify(u), Context::UNDEFINED);
    assert!(!c.equivalent(u, u));
    // 1/(sin^2 + cos^2 - 1) divides by an expression that is identically zero
    let s = c.sin(x);
    let co = c.cos(x);
    let s2 = c.powi(s, 2);
    let c2 = c.powi(co, 2);
    let z = c.add_many([s2, c2, Context::MINUS_ONE]);
    let q = c.div(Context::ONE, z);
    assert_eq!(c.simplify(q), Context::UNDEFINED);
}

#[test]
fn readable_grouping_keeps_the_sign_outside() {
    sym!(coords "q"; "simplify(-m1*l*q'^2 - m2*l*q'^2 + k*q)" =>> "-l*(m1 + m2)*q'^2 + k*q");
}

// ----- inverse trigonometric, hyperbolic, atan2 ------------------------------------------------

#[test]
fn derivatives_of_inverse_and_hyperbolic_functions() {
    sym!("d(asin(x), x)" =>> "1/sqrt(1 - x^2)");
    sym!("d(acos(x), x)" =>> "-1/sqrt(1 - x^2)");
    sym!("d(atan(x), x)" =>> "1/(1 + x^2)");
    sym!("d(sinh(x), x)" =>> "cosh(x)");
    sym!("d(cosh(x), x)" =>> "sinh(x)");
    sym!("d(tanh(x), x)" =>> "1/cosh(x)^2");
    sym!("d(tanh(x), x)" => "1 - tanh(x)^2");
    sym!("d(atan2(y, x), y)" => "x/(x^2 + y^2)");
    sym!("d(atan2(y, x), x)" => "-y/(x^2 + y^2)");
    // chain rule through the new functions
    sym!("d(asin(2*x), x)" => "2/sqrt(1 - 4*x^2)");
    sym!("d(atan(x^2), x)" => "2*x/(1 + x^4)");
    sym!("d(cosh(a*x)^2, x)" => "2*a*sinh(a*x)*cosh(a*x)");
    sym!("d(atan2(sin(x), cos(x)), x)" => "1");
    sym!("d(atan2(w, u), w)" =>> "u/(u^2 + w^2)");
    // angle of attack of a velocity (u, w): d alpha/dt = (u w' - w u')/(u^2 + w^2)
    sym!(coords "u, w"; "dt(atan2(w, u))" => "(u*w' - w*u')/(u^2 + w^2)");
    sym!(coords "x"; "dt(tanh(x))" => "x'/cosh(x)^2");
}

#[test]
fn atan2_agrees_with_atan_for_positive_abscissa() {
    sym!("atan2(y, 2)" =>> "atan(y/2)");
    sym!("atan2(y, 1/3)" =>> "atan(3*y)");
    sym!("d(atan2(y, x), y) - d(atan(y/x), y)" => "0");
    sym!("d(atan2(y, x), x) - d(atan(y/x), x)" => "0");
}

#[test]
fn parity_and_exact_values() {
    sym!("asin(-x)" =>> "-asin(x)");
    sym!("atan(-x)" =>> "-atan(x)");
    sym!("sinh(-x)" =>> "-sinh(x)");
    sym!("tanh(-x)" =>> "-tanh(x)");
    sym!("cosh(-x)" =>> "cosh(x)");
    sym!("atan2(-y, x)" =>> "-atan2(y, x)");
    sym!("atan2(-y, x) + atan2(y, x)" =>> "0");
    sym!("sinh(x) + sinh(-x) + tanh(x) + tanh(-x)" =>> "0");
    sym!("cosh(-2*x) - cosh(2*x)" =>> "0");
    sym!("asin(0) + atan(0) + sinh(0) + tanh(0) + acos(1)" =>> "0");
    sym!("cosh(0)" =>> "1");
}

#[test]
fn hyperbolic_identities_in_the_normal_form() {
    sym!("cosh(x)^2 - sinh(x)^2" => "1");
    sym!("normal(cosh(x)^2 - sinh(x)^2)" =>> "1");
    sym!("simplify(cosh(x)^2 - sinh(x)^2)" =>> "1");
    sym!("tanh(x)" => "sinh(x)/cosh(x)");
    sym!("1 - tanh(x)^2" => "1/cosh(x)^2");
    sym!("cosh(x)^4 - sinh(x)^4" => "cosh(x)^2 + sinh(x)^2");
    sym!("(cosh(x) + sinh(x))*(cosh(x) - sinh(x))" => "1");
    // trigonometric and hyperbolic squares reduce side by side
    sym!("sin(x)^2 + cos(x)^2 + cosh(y)^2 - sinh(y)^2" => "2");
    // opaque atoms for the normal form: atan2, asin, atan
    sym!("normal(atan2(y, x)*(1 - sin(x)^2))" =>> "atan2(y, x)*cos(x)^2");
    sym!("simplify((asin(x) + atan(x))^2 - asin(x)^2 - atan(x)^2)" =>> "2*asin(x)*atan(x)");
}

#[test]
fn taylor_series_of_the_new_functions() {
    // textbook Maclaurin series
    sym!("taylor(atan(x), x = 0, 5)" =>> "x - x^3/3 + x^5/5");
    sym!("taylor(asin(x), x = 0, 5)" =>> "x + x^3/6 + 3*x^5/40");
    sym!("taylor(sinh(x), x = 0, 5)" =>> "x + x^3/6 + x^5/120");
    sym!("taylor(cosh(x), x = 0, 4)" =>> "1 + x^2/2 + x^4/24");
    sym!("taylor(tanh(x), x = 0, 5)" =>> "x - x^3/3 + 2*x^5/15");
    // about (x, y) = (1, 0): atan2(y, x) = y - (x - 1) y + ...
    sym!("expand(taylor(atan2(y, x), x = 1, y = 0, 2))" =>> "2*y - x*y");
}

#[test]
fn powers_of_negative_numbers_follow_the_numeric_convention() {
    // a negative base with a non-integer exponent is not folded (it is NaN numerically)
    sym!("(-8)^(1/3)" =>> "(-8)^(1/3)");
    sym!("subs(x^(1/3), x = -8)" =>> "(-8)^(1/3)");
    sym!("-8^(1/3)" =>> "-2");
    sym!("(-2)^3" =>> "-8");
    sym!("(-1/8)^(-1)" =>> "-8");
    sym!("(27/8)^(2/3)" =>> "9/4");
    sym!("subs(x^(2/3), x = 27/8)" =>> "9/4");
}
