//! Parser and printer tests: worked examples, every error case, limits, round trips.

use hamel_sym::parse::{parse, parse_with, ParseError, ParseOptions};
use hamel_sym::{Context, ExprId, Number, SymbolKind};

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
            "unknown function `foo`; known: sin, cos, tan, exp, ln (log), sqrt, abs, sign (sgn), float"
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
