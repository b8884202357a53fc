//! Parser and printer tests: worked examples, every error case, limits, round trips.

mod common;

use hamel_sym::parse::{parse, parse_with, ParseError, ParseOptions};
use hamel_sym::print::{to_latex, to_text};
use hamel_sym::{Context, ExprId, Number, SymbolKind};
use proptest::prelude::*;

fn p(c: &mut Context, s: &str) -> ExprId {
    parse(c, s).unwrap_or_else(|e| panic!("parse of {s:?} failed: {e}"))
}

fn err(s: &str) -> ParseError {
    let mut c = Context::new();
    match parse(&mut c, s) {
        Ok(e) => panic!("{s:?} parsed to {e:?}, expected an error"),
        Err(e) => e,
    }
}

#[test]
fn kinetic_energy_of_a_polar_point_mass() {
    let mut c = Context::new();
    let e = p(&mut c, "1/2*m*(r'^2 + r^2*theta'^2)");
    let m = c.symbol("m");
    let r = c.symbol("r");
    let rd = c.symbol("r'");
    let thd = c.symbol("theta'");
    let rd2 = c.powi(rd, 2);
    let r2 = c.powi(r, 2);
    let thd2 = c.powi(thd, 2);
    let inner0 = c.mul(r2, thd2);
    let inner = c.add(rd2, inner0);
    let mi = c.mul(m, inner);
    let expect = c.mul(Context::HALF, mi);
    assert_eq!(e, expect);
    // primes declared r and theta coordinates
    let rs = c.symbol_id(r).unwrap();
    assert!(matches!(
        c.symbol_info(rs).kind,
        SymbolKind::Coordinate { order: 0, .. }
    ));
    let th = c.lookup("theta").unwrap();
    assert!(c.is_time_dependent(c.symbol_id(th).unwrap()));
    assert!(!c.is_time_dependent(c.symbol_id(m).unwrap()));
}

#[test]
fn precedence_and_associativity() {
    let mut c = Context::new();
    let x = c.symbol("x");
    let y = c.symbol("y");
    let z = c.symbol("z");
    // -x^2 = -(x^2)
    let x2 = c.powi(x, 2);
    assert_eq!(p(&mut c, "-x^2"), c.neg(x2));
    assert_eq!(p(&mut c, "-x**2"), c.neg(x2));
    // right-associative power
    let yz = c.pow(y, z);
    let e = c.pow(x, yz);
    assert_eq!(p(&mut c, "x^y^z"), e);
    assert_eq!(p(&mut c, "x**y**z"), e);
    // a/b*c = (a/b)*c, a-b-c = (a-b)-c
    let xy = c.div(x, y);
    assert_eq!(p(&mut c, "x/y*z"), c.mul(xy, z));
    let d0 = c.sub(x, y);
    assert_eq!(p(&mut c, "x - y - z"), c.sub(d0, z));
    // exponent with unary minus, double negation, unary plus
    let xm2 = c.powi(x, -2);
    assert_eq!(p(&mut c, "x^-2"), xm2);
    assert_eq!(p(&mut c, "--x"), x);
    assert_eq!(p(&mut c, "+x - -y"), c.add(x, y));
    // 2^3^2 = 2^9
    assert_eq!(p(&mut c, "2^3^2"), c.int(512));
    assert_eq!(p(&mut c, "(2^3)^2"), c.int(64));
    // -2^2 = -4
    assert_eq!(p(&mut c, "-2^2"), c.int(-4));
}

#[test]
fn numbers_are_exact_decimals() {
    let mut c = Context::new();
    assert_eq!(p(&mut c, "0.5"), Context::HALF);
    assert_eq!(p(&mut c, "1e-3"), c.rational(1, 1000));
    assert_eq!(p(&mut c, "2.5E3"), c.int(2500));
    assert_eq!(p(&mut c, ".25"), c.rational(1, 4));
    assert_eq!(p(&mut c, "0.1 + 0.2"), c.rational(3, 10));
    assert_eq!(p(&mut c, "170141183460469231731687303715884105727"), {
        c.number(Number::int(i128::MAX))
    });
    // too large for an exact i128 rational: nearest f64
    assert_eq!(p(&mut c, "1e-60"), c.float(1e-60));
    assert_eq!(
        p(&mut c, "1234567890123456789012345678901234567890"),
        c.float(1234567890123456789012345678901234567890.0)
    );
    // floats written explicitly
    assert_eq!(p(&mut c, "float(0.1)"), c.float(0.1));
    assert_eq!(
        p(&mut c, "float(-0.30000000000000004)"),
        c.float(-0.30000000000000004)
    );
    assert_eq!(p(&mut c, "float(1/4)"), c.float(0.25));
    assert_eq!(p(&mut c, "float(1e300)"), c.float(1e300));
    assert_eq!(p(&mut c, "float(inf)"), c.float(f64::INFINITY));
    assert_eq!(p(&mut c, "float(-inf)"), c.float(f64::NEG_INFINITY));
    let nan = p(&mut c, "float(NaN)");
    assert!(c.as_number(nan).unwrap().to_f64().is_nan());
    assert!(
        c.lookup("inf").is_none(),
        "float(inf) must not create a symbol"
    );
}

#[test]
fn names_functions_and_coordinates() {
    let mut c = Context::new();
    for name in ["theta", "Omega", "m_w", "k_alpha", "x_1", "_a", "θ"] {
        let e = p(&mut c, name);
        assert_eq!(e, c.symbol(name), "{name}");
    }
    let x = c.symbol("x");
    let sx = c.sin(x);
    assert_eq!(p(&mut c, "sin(x)"), sx);
    let lx = c.func(hamel_sym::Func::Ln, x);
    assert_eq!(p(&mut c, "log(x)"), lx);
    assert_eq!(p(&mut c, "ln(x)"), lx);
    assert_eq!(p(&mut c, "sqrt(x)"), c.sqrt(x));
    assert_eq!(p(&mut c, "sgn(x)"), p(&mut c, "sign(x)"));
    assert_eq!(p(&mut c, "sqrt(4)"), Context::TWO);
    assert_eq!(p(&mut c, "cos(0)"), Context::ONE);
    // t is time
    assert_eq!(p(&mut c, "t"), c.time());
    // phi(t) declares a coordinate
    let phi = p(&mut c, "phi(t)");
    assert_eq!(Some(phi), c.lookup("phi"));
    assert!(c.is_time_dependent(c.symbol_id(phi).unwrap()));
    let psid = p(&mut c, "psi'( t )");
    assert_eq!(Some(psid), c.lookup("psi'"));
    assert!(c.is_time_dependent(c.symbol_id(c.lookup("psi").unwrap()).unwrap()));
    // pi is an exact symbol
    assert_eq!(p(&mut c, "pi"), c.symbol("pi"));
    // a 1/2 power of a sum
    let e = p(&mut c, "(x + 1)^(1/2)");
    let s = c.add(x, Context::ONE);
    assert_eq!(e, c.sqrt(s));
}

#[test]
fn error_messages_name_the_column_and_expectation() {
    let e = err("a + b +");
    assert_eq!(e.column, 8);
    assert_eq!(
        e.to_string(),
        "column 8: expected an expression after '+', found end of input"
    );
    let e = err("x * (y + 1");
    assert_eq!(e.to_string(), "column 11: unclosed '(' opened at column 5");
    let e = err("sin(x");
    assert_eq!(e.to_string(), "column 6: unclosed '(' opened at column 4");
    let e = err("(x + y z");
    assert_eq!(e.column, 8);
    assert!(
        e.message
            .contains("expected ')' to close '(' opened at column 1"),
        "{e}"
    );
    let e = err("x)");
    assert_eq!(e.to_string(), "column 2: unmatched ')'");
    let e = err("");
    assert_eq!(
        e.to_string(),
        "column 1: expected an expression, found end of input"
    );
    let e = err("   ");
    assert_eq!(e.column, 4);
    let e = err("2x");
    assert_eq!(e.column, 2);
    assert!(e.message.contains("implicit multiplication"), "{e}");
    let e = err("x # y");
    assert_eq!(e.to_string(), "column 3: unexpected character `#`");
    let e = err("θ + ∂");
    assert_eq!(e.to_string(), "column 5: unexpected character `∂`");
    let e = err("(x)'");
    assert_eq!(e.column, 4);
    assert!(e.message.contains("prime"), "{e}");
    let e = err("x * * y");
    assert_eq!(
        e.to_string(),
        "column 5: expected an expression after '*', found '*'"
    );
    let e = err("x^");
    assert_eq!(e.column, 3);
    let e = err("sin x");
    assert_eq!(
        e.to_string(),
        "column 5: expected '(' after function `sin`, found name `x`"
    );
    let e = err("sin(x, y)");
    assert_eq!(e.to_string(), "column 1: `sin` takes one argument, found 2");
    let e = err("sin()");
    assert_eq!(e.column, 5);
    let e = err("float(1 2)");
    assert!(e.message.contains("expected ')'"), "{e}");
    let e = err("float(x)");
    assert!(e.message.contains("constant"), "{e}");
    let e = err("1e400");
    assert_eq!(
        e.to_string(),
        "column 1: number `1e400` is outside the range of f64"
    );
    let e = err("x + 1e-400");
    assert_eq!(e.column, 5);
    let e = err("t(t)");
    assert!(e.message.contains("time"), "{e}");
    let e = err(".");
    assert_eq!(e.column, 1);
}

#[test]
fn unknown_functions_list_the_known_ones() {
    let e = err("2*foo(x)");
    assert_eq!(e.column, 3);
    assert!(
        e.message.starts_with(
            "unknown function `foo`; known: sin, cos, tan, asin, acos, atan, atan2, sinh, cosh, tanh, exp, ln (log), sqrt, abs, sign (sgn), float"
        ),
        "{e}"
    );
    let e = err("theta(t, x)");
    assert!(e.message.contains("unknown function `theta`"), "{e}");
    let e = err("theta(2*t)");
    assert!(e.message.contains("unknown function `theta`"), "{e}");
}

#[test]
fn division_by_a_constant_zero_is_an_error_at_the_slash() {
    let e = err("1/(x-x)");
    assert_eq!(e.column, 2);
    assert!(e.message.contains("division by zero"), "{e}");
    let e = err("y + x/0");
    assert_eq!(e.column, 6);
    let e = err("x/(2*sin(0))");
    assert_eq!(e.column, 2);
    let e = err("0^-1");
    assert_eq!(e.column, 2);
    let e = err("ln(0)");
    assert_eq!(e.column, 1);
    // not zero: fine
    let mut c = Context::new();
    let x = c.symbol("x");
    assert_eq!(p(&mut c, "x/(x-0)"), Context::ONE);
    let _ = x;
}

fn deep(prefix: &str, core: &str, suffix: &str, n: usize) -> String {
    let mut s = String::with_capacity(n * (prefix.len() + suffix.len()) + core.len());
    for _ in 0..n {
        s.push_str(prefix);
    }
    s.push_str(core);
    for _ in 0..n {
        s.push_str(suffix);
    }
    s
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for (pre, core, suf) in [
        ("(", "x", ")"),
        ("-(", "x", ")"),
        ("sin(", "x", ")"),
        ("x^", "x", ""),
        ("x^(", "x", ")"),
    ] {
        let s = deep(pre, core, suf, 10_000);
        let e = err(&s);
        assert!(e.message.contains("depth limit"), "{pre}: {e}");
        assert!(e.column > 500 && e.column < 3000, "{pre}: {e}");
    }
    // 10^4 unary minus signs are a loop, not nesting
    let s = deep("-", "x", "", 10_000);
    let mut c = Context::new();
    assert_eq!(p(&mut c, &s), c.symbol("x"));
    // just under the default limit parses
    let s = deep("(", "x", ")", 499);
    assert_eq!(p(&mut c, &s), c.symbol("x"));
    let s = deep("-(", "x", ")", 499);
    let x = c.symbol("x");
    assert_eq!(p(&mut c, &s), c.neg(x));
    let s = deep("x^", "x", "", 490);
    assert!(parse(&mut c, &s).is_ok());
    // a raised limit parses 10^4 levels (the parser reserves the stack it needs)
    let opts = ParseOptions { max_depth: 20_000 };
    let s = deep("-(", "x", ")", 10_000);
    assert_eq!(parse_with(&mut c, &s, &opts), Ok(x));
    let s = deep("x^", "x", "", 10_000);
    assert!(parse_with(&mut c, &s, &opts).is_ok());
    // a lowered limit
    let opts = ParseOptions { max_depth: 3 };
    assert!(parse_with(&mut c, "((x))", &opts).is_ok());
    assert!(parse_with(&mut c, "(((x)))", &opts).is_err());
}

#[test]
fn a_million_term_sum_parses_quickly() {
    let n = 1_000_000;
    let mut s = String::with_capacity(n * 12);
    for i in 0..n {
        if i > 0 {
            s.push_str(if i % 2 == 0 { " + " } else { " - " });
        }
        s.push_str(&format!("x_{}", i % 1000));
        if i % 3 == 0 {
            s.push_str("^2");
        }
    }
    let mut c = Context::new();
    let t0 = std::time::Instant::now();
    let e = p(&mut c, &s);
    let dt = t0.elapsed();
    // in unoptimised test builds allow generous time; release builds take ~0.2 s
    assert!(dt.as_secs_f64() < 20.0, "took {dt:?}");
    // independent count: each x_k (k < 1000) appears 1000 times; compute its coefficient
    let terms = c.terms(e);
    let mut expect = std::collections::HashMap::new();
    for i in 0..n {
        let sign = if i == 0 || i % 2 == 0 { 1 } else { -1 };
        *expect.entry((i % 1000, i % 3 == 0)).or_insert(0i64) += sign;
    }
    let nonzero = expect.values().filter(|&&v| v != 0).count();
    assert_eq!(terms.len(), nonzero);
    let x7 = c.symbol("x_7");
    let coeff = expect[&(7, false)];
    let want = {
        let k = c.int(coeff);
        c.mul(k, x7)
    };
    assert!(terms.contains(&want));

    // a million distinct symbols in one sum
    let mut s = String::new();
    for i in 0..n {
        if i > 0 {
            s.push('+');
        }
        s.push_str(&format!("a{i}"));
    }
    let mut c = Context::new();
    let e = p(&mut c, &s);
    assert_eq!(c.terms(e).len(), n);
}

// ----- printers ------------------------------------------------------------------------------

/// Text of `src` after parsing, and a check that it reads back to the same expression.
fn text_of(c: &mut Context, src: &str) -> String {
    let e = p(c, src);
    let t = to_text(c, e);
    assert_eq!(
        parse(c, &t),
        Ok(e),
        "{src:?} printed as {t:?} does not read back"
    );
    t
}

#[test]
fn text_is_readable_and_reads_back() {
    let mut c = Context::new();
    for (src, want) in [
        ("1/2*m*(r'^2 + r^2*theta'^2)", "m*(r^2*theta'^2 + r'^2)/2"),
        ("x + -1*y", "x - y"),
        ("-y + x", "x - y"),
        ("x^-2*y", "y/x^2"),
        ("m*g/l", "g*m/l"),
        ("x^(1/2)", "sqrt(x)"),
        ("x^(-1/2)", "1/sqrt(x)"),
        ("x^(3/2)", "x^(3/2)"),
        ("1/(x + y)/z", "1/(z*(x + y))"),
        ("1/(2*(x - 1))", "1/(2*x - 2)"),
        ("1/2/(x - 1)", "1/(x - 1)/2"),
        ("3*x/4", "3*x/4"),
        ("-x/2", "-x/2"),
        ("(x + 1)^2", "(x + 1)^2"),
        ("x^y^z", "x^y^z"),
        ("(x^y)^z", "(x^y)^z"),
        ("x^(1/y)", "x^(1/y)"),
        ("x^(-y)", "1/x^y"),
        ("(-x)^(1/3)", "(-x)^(1/3)"),
        ("2^x*3", "3*2^x"),
        ("sqrt(2)*x", "sqrt(2)*x"),
        ("1 + x + x^2", "x^2 + x + 1"),
        ("exp(-x)*sin(omega*t)", "exp(-x)*sin(omega*t)"),
        ("0.1*x", "x/10"),
        ("float(0.1)*x - float(2.5)", "float(0.1)*x - float(2.5)"),
        ("float(-1.0)*x", "-float(1.0)*x"),
        ("1e-60*x", "float(1e-60)*x"),
        ("x''''^2", "x''''^2"),
        ("abs(x)*sign(y)", "abs(x)*sign(y)"),
        ("ln(x) + log(y)", "ln(x) + ln(y)"),
    ] {
        assert_eq!(text_of(&mut c, src), want, "{src}");
    }
}

#[test]
fn text_order_does_not_depend_on_creation_order() {
    let src = "k_alpha*alpha^2/2 - m*g*l*cos(theta) + q'^2*m_w + sin(theta)*x_1 + 3";
    let mut a = Context::new();
    let ea = p(&mut a, src);
    // create the symbols in reverse order first
    let mut b = Context::new();
    for s in [
        "x_1", "theta", "m_w", "q'", "l", "g", "m", "alpha", "k_alpha",
    ] {
        b.symbol(s);
    }
    let eb = p(&mut b, src);
    assert_eq!(to_text(&a, ea), to_text(&b, eb));
    assert_eq!(to_latex(&a, ea), to_latex(&b, eb));
    assert_eq!(
        to_text(&a, ea),
        "alpha^2*k_alpha/2 + m_w*q'^2 - g*l*m*cos(theta) + x_1*sin(theta) + 3"
    );
}

#[test]
fn extreme_numbers_read_back() {
    let mut c = Context::new();
    let x = c.symbol("x");
    for n in [
        Number::int(i128::MAX),
        Number::int(i128::MIN + 1),
        Number::rational(1, i128::MAX).unwrap(),
        Number::rational(i128::MAX, 7).unwrap(),
        Number::float(f64::MAX),
        Number::float(f64::MIN_POSITIVE),
        Number::float(5e-324),
        Number::float(-0.1),
        Number::float(f64::INFINITY),
        Number::float(f64::NEG_INFINITY),
    ] {
        let k = c.number(n);
        let kx = c.mul(k, x);
        for e in [k, kx] {
            let t = to_text(&c, e);
            assert_eq!(parse(&mut c, &t), Ok(e), "{n:?}: {t}");
        }
    }
}

#[test]
fn latex_of_mechanics_expressions() {
    let mut c = Context::new();
    let cases = [
        (
            "1/2*m*(r'^2 + r^2*theta'^2)",
            r"\frac{m \left(r^{2} \dot{\theta}^{2} + \dot{r}^{2}\right)}{2}",
        ),
        (
            "m*l^2*theta'' + m*g*l*sin(theta)",
            r"l^{2} m \ddot{\theta} + g l m \sin\left(\theta\right)",
        ),
        (
            "k_alpha*alpha + m_w*x_1''' - Omega^2*x''''",
            r"-\Omega^{2} x^{(4)} + \alpha k_{\alpha} + m_{w} \dddot{x}_{1}",
        ),
        (
            "sqrt(g/l)*cos(omega*t)^2",
            r"\cos^{2}\left(\omega t\right) \sqrt{\frac{g}{l}}",
        ),
        ("exp(-zeta*omega_n*t)", r"e^{-\omega_{n} t \zeta}"),
        ("2*3^x - 1/sqrt(x)", r"2 \cdot 3^{x} - \frac{1}{\sqrt{x}}"),
        ("(x + y)/(2*z)", r"\frac{x + y}{2 z}"),
        ("float(2.5e-7)*E_mod", r"2.5 \cdot 10^{-7} E_{\mathrm{mod}}"),
        ("abs(v)*v*rho/2", r"\frac{\rho v \left|v\right|}{2}"),
        ("(-x)^(1/3) + x^(2/3)", r"x^{\frac{2}{3}} + \sqrt[3]{-x}"),
        ("x''''^2", r"\left(x^{(4)}\right)^{2}"),
        ("Alpha + pi", r"A + \pi"),
    ];
    for (src, want) in cases {
        let e = p(&mut c, src);
        assert_eq!(to_latex(&c, e), want, "{src}");
    }
    let e = p(&mut c, "x - y");
    assert_eq!(format!("{}", c.display(e)), "x - y");
    assert_eq!(format!("{}", c.display_latex(e)), "x - y");
}

#[test]
fn deep_trees_built_by_the_api_print_without_overflow() {
    let mut c = Context::new();
    let x = c.symbol("x");
    let mut e = x;
    for i in 0..10_000 {
        e = match i % 3 {
            0 => c.sin(e),
            1 => {
                let k = c.int(i as i64);
                c.add(e, k)
            }
            _ => c.pow(e, x),
        };
    }
    let t = to_text(&c, e);
    let l = to_latex(&c, e);
    assert!(t.len() > 30_000 && l.len() > t.len());
    // the default parser limit rejects it; a raised limit reads it back
    assert!(parse(&mut c, &t).is_err());
    let opts = ParseOptions { max_depth: 30_000 };
    assert_eq!(parse_with(&mut c, &t, &opts), Ok(e));
}

#[test]
fn a_big_sum_prints_and_reads_back() {
    let mut c = Context::new();
    let terms: Vec<ExprId> = (0..100_000)
        .map(|i| {
            let s = c.symbol(&format!("a_{i}"));
            let k = c.int(i % 7 - 3);
            c.mul(k, s)
        })
        .collect();
    let e = c.add_many(terms);
    let t = to_text(&c, e);
    assert_eq!(parse(&mut c, &t), Ok(e));
}

/// Random expressions built through the constructors print to text that parses back to the
/// same id; LaTeX prints too.
#[test]
fn text_round_trips() {
    use std::cell::Cell;
    let config = ProptestConfig {
        cases: 3000,
        ..ProptestConfig::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let (total, skipped) = (Cell::new(0usize), Cell::new(0usize));
    let result = runner.run(&common::ast(), |a| {
        let mut c = common::context();
        let e = a.build(&mut c);
        if e == Context::UNDEFINED {
            return Ok(());
        }
        total.set(total.get() + 1);
        // the printer can only promise to reproduce what the constructors reproduce: skip the
        // rare forms that rebuilding through the constructors does not give back (an engine
        // matter, e.g. `float(0.0)*(x + y)` distributes to `0.0*x + 0.0*y`, which `add_many`
        // collapses to 0)
        if !is_fixpoint(&mut c, e) {
            skipped.set(skipped.get() + 1);
            return Ok(());
        }
        let t = to_text(&c, e);
        let back = parse(&mut c, &t);
        prop_assert_eq!(
            back.clone(),
            Ok(e),
            "{:?} printed as {:?} read back as {:?}",
            a,
            t,
            back.map(|b| to_text(&c, b))
        );
        prop_assert!(!to_latex(&c, e).is_empty());
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    eprintln!(
        "round trip: {} defined cases, {} skipped",
        total.get(),
        skipped.get()
    );
    assert!(total.get() > 2000, "{} defined cases", total.get());
    assert!(
        skipped.get() * 50 < total.get(),
        "{} of {} cases are not constructor fixpoints",
        skipped.get(),
        total.get()
    );
}

/// Whether rebuilding `e` bottom-up through the canonical constructors gives `e` back.
fn is_fixpoint(c: &mut Context, e: ExprId) -> bool {
    let r = c.map_bottom_up(&[e], |ctx, node, kids| ctx.rebuild(node, kids));
    r[0] == e
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn printing_is_independent_of_creation_order(a in common::ast()) {
        let mut c1 = common::context();
        let e1 = a.build(&mut c1);
        let mut c2 = common::context();
        // put other nodes into the arena first so the ids differ
        let junk = common::Ast::Add(vec![common::Ast::Sym(2), common::Ast::Sym(0), common::Ast::Int(5)]);
        let j = junk.build(&mut c2);
        let _ = c2.sin(j);
        let e2 = a.build(&mut c2);
        prop_assert_eq!(to_text(&c1, e1), to_text(&c2, e2));
    }

    #[test]
    fn parser_never_panics_on_junk(s in "[-+*/^()xy0-9.e', sinqt]{0,40}") {
        let mut c = Context::new();
        if let Ok(e) = parse(&mut c, &s) {
            let t = to_text(&c, e);
            prop_assert_eq!(parse(&mut c, &t), Ok(e), "{:?} -> {:?}", s, t);
        }
    }
}

/// Replays the fuzz corpus (fuzz/corpus/parse, grown by `cargo +nightly fuzz run parse`) on
/// stable: every input parses or fails cleanly, and accepted ones read back from their text.
#[test]
fn fuzz_corpus_replays() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/parse");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        panic!("no fuzz corpus at {}", dir.display());
    };
    let mut n = 0;
    for entry in entries {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let Ok(src) = std::str::from_utf8(&bytes) else {
            continue;
        };
        n += 1;
        let mut c = Context::new();
        if let Ok(e) = parse(&mut c, src) {
            let t = to_text(&c, e);
            let _ = to_latex(&c, e);
            match parse(&mut c, &t) {
                Ok(back) => assert_eq!(back, e, "{}: {src:?} -> {t:?}", path.display()),
                Err(err) => assert!(
                    err.message.contains("depth limit"),
                    "{src:?} -> {t:?}: {err}"
                ),
            }
        }
    }
    assert!(n >= 10, "corpus too small: {n}");
}

#[test]
fn latex_subscripts_trailing_digits() {
    let mut ctx = Context::new();
    let e = parse(&mut ctx, "k*(r - r0) + m1*eta12'' + x_1 + k_alpha").unwrap();
    let l = to_latex(&ctx, e);
    for want in [
        "r_{0}",
        "m_{1}",
        "\\ddot{\\eta}_{12}",
        "x_{1}",
        "k_{\\alpha}",
    ] {
        assert!(l.contains(want), "{want} not in {l}");
    }
}

// ----- inverse trigonometric, hyperbolic and two-argument functions ---------------------------

#[test]
fn new_functions_parse_print_and_read_back() {
    let mut c = Context::new();
    for (src, want) in [
        ("asin(x) + acos(y)", "acos(y) + asin(x)"),
        ("atan(-x)", "-atan(x)"),
        ("asin(-2*x)", "-asin(2*x)"),
        ("acos(-x)", "acos(-x)"),
        ("sinh(-x)*cosh(-y)", "-cosh(y)*sinh(x)"),
        ("tanh(x)^2", "tanh(x)^2"),
        ("atan2(y, x)", "atan2(y, x)"),
        ("atan2(-w, u)", "-atan2(w, u)"),
        ("atan2(u, -w)", "atan2(u, -w)"),
        ("atan2(y, 2)", "atan(y/2)"),
        ("atan2(w, sqrt(u^2 + v^2))^2", "atan2(w, sqrt(u^2 + v^2))^2"),
        ("1/atan2(x + 1, y*z)", "1/atan2(x + 1, y*z)"),
        ("atan2(atan2(a, b), c)", "atan2(atan2(a, b), c)"),
    ] {
        assert_eq!(text_of(&mut c, src), want, "{src}");
    }
}

#[test]
fn new_functions_in_latex() {
    let mut c = Context::new();
    for (src, want) in [
        ("atan(x)", r"\arctan\left(x\right)"),
        (
            "asin(x)*acos(y)",
            r"\arccos\left(y\right) \arcsin\left(x\right)",
        ),
        (
            "sinh(x) + cosh(x)",
            r"\cosh\left(x\right) + \sinh\left(x\right)",
        ),
        ("tanh(omega*t)^2", r"\tanh^{2}\left(\omega t\right)"),
        ("atan2(w, u)", r"\operatorname{atan2}\left(w, u\right)"),
        (
            "atan2(w, u)^2",
            r"\operatorname{atan2}^{2}\left(w, u\right)",
        ),
    ] {
        let e = p(&mut c, src);
        assert_eq!(to_latex(&c, e), want, "{src}");
    }
}

#[test]
fn new_functions_report_arity_and_missing_parentheses_with_columns() {
    let e = err("1 + atan2(x)");
    assert_eq!(
        e.to_string(),
        "column 5: `atan2` takes two arguments, found 1"
    );
    let e = err("atan2(x, y, z)");
    assert_eq!(
        e.to_string(),
        "column 1: `atan2` takes two arguments, found 3"
    );
    let e = err("2*tanh(x, y)");
    assert_eq!(
        e.to_string(),
        "column 3: `tanh` takes one argument, found 2"
    );
    let e = err("asin x");
    assert_eq!(
        e.to_string(),
        "column 6: expected '(' after function `asin`, found name `x`"
    );
    let e = err("atan2 + 1");
    assert_eq!(
        e.to_string(),
        "column 7: expected '(' after function `atan2`, found '+'"
    );
    let e = err("atan2(x, )");
    assert_eq!(e.column, 10);
    // a function name is not a symbol
    let e = err("cosh");
    assert_eq!(e.column, 5);
}

#[test]
fn new_functions_exact_values_and_domain() {
    let mut c = Context::new();
    // exact rational values
    for src in [
        "asin(0)",
        "atan(0)",
        "sinh(0)",
        "tanh(0)",
        "acos(1)",
        "atan2(0, 3)",
    ] {
        assert_eq!(p(&mut c, src), Context::ZERO, "{src}");
    }
    assert_eq!(p(&mut c, "cosh(0)"), Context::ONE);
    // π-valued points stay unevaluated (`pi` is an ordinary symbol a model may redefine)
    for src in [
        "asin(1)",
        "acos(0)",
        "atan(1)",
        "atan2(1, 0)",
        "atan2(0, -1)",
    ] {
        let e = p(&mut c, src);
        assert!(
            c.as_number(e).is_none(),
            "{src} evaluated to {}",
            to_text(&c, e)
        );
        let v = c.eval(e, &|_| None).unwrap();
        let want = match src {
            "asin(1)" | "acos(0)" | "atan2(1, 0)" => std::f64::consts::FRAC_PI_2,
            "atan(1)" => std::f64::consts::FRAC_PI_4,
            _ => std::f64::consts::PI,
        };
        assert!((v - want).abs() < 1e-15, "{src} = {v}");
    }
    // float arguments are evaluated
    let e = p(&mut c, "atan2(float(1.0), float(-1.0))");
    assert_eq!(
        c.as_number(e),
        Some(Number::float(0.75 * std::f64::consts::PI))
    );
    let e = p(&mut c, "tanh(float(0.5))");
    assert_eq!(c.as_number(e), Some(Number::float(0.5f64.tanh())));
    // outside [-1, 1]: accepted, NaN when evaluated (like ln of a negative number)
    for src in ["asin(2)", "acos(-3/2)", "ln(-1)"] {
        let e = p(&mut c, src);
        assert!(c.eval(e, &|_| None).unwrap().is_nan(), "{src}");
    }
    let e = p(&mut c, "asin(float(2.0))");
    assert!(c.as_number(e).is_some_and(|n| n.to_f64().is_nan()));
}
