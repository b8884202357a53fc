//! `hamel expr …` run as a process on worked examples (results checked analytically).

use hamel_sym::{parse, Context};
use std::process::{Command, Output};

fn hamel(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hamel"))
        .args(args)
        .output()
        .expect("run hamel")
}

/// The last line of standard output of a successful run.
fn ok(args: &[&str]) -> String {
    let o = hamel(args);
    let stdout = String::from_utf8(o.stdout).unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert!(o.status.success(), "{args:?} failed: {stderr}");
    stdout.lines().last().unwrap_or("").to_string()
}

/// Standard error of a failing run (and a check that it failed with nothing on stdout).
fn fails(args: &[&str]) -> String {
    let o = hamel(args);
    assert!(!o.status.success(), "{args:?} should fail");
    assert_eq!(o.status.code(), Some(1), "{args:?}");
    assert!(o.stdout.is_empty(), "{args:?} printed to stdout");
    String::from_utf8(o.stderr).unwrap()
}

/// Whether the printed result equals `expected` (both parsed in one context; `coords` declared).
fn equivalent(result: &str, expected: &str, coords: &[&str]) -> bool {
    let mut c = Context::new();
    for k in coords {
        c.coordinate(k);
    }
    let a = parse(&mut c, result).unwrap_or_else(|e| panic!("output {result:?}: {e}"));
    let b = parse(&mut c, expected).unwrap();
    c.equivalent(a, b)
}

const T_POLAR: &str = "1/2*m*(r'^2 + r^2*theta'^2)";

#[test]
fn diff_of_polar_kinetic_energy() {
    // ∂T/∂θ' = m r² θ'  (the angular momentum)
    assert_eq!(ok(&["expr", "diff", T_POLAR, "theta'"]), "m*r^2*theta'");
    // ∂T/∂r = m r θ'²  (the centripetal term)
    let r = ok(&["expr", "diff", T_POLAR, "r"]);
    assert!(equivalent(&r, "m*r*theta'^2", &[]), "{r}");
    // ∂T/∂r' = m r'
    assert_eq!(ok(&["expr", "diff", T_POLAR, "r'"]), "m*r'");
    // values applied after differentiating
    assert_eq!(
        ok(&["expr", "diff", T_POLAR, "theta'", "--set", "r=2", "--set", "m=1/2"]),
        "2*theta'"
    );
}

#[test]
fn time_derivative_of_polar_kinetic_energy() {
    // dT/dt = m r' r'' + m r r' θ'² + m r² θ' θ''
    let r = ok(&["expr", "dt", T_POLAR]);
    assert!(
        equivalent(
            &r,
            "m*r'*r'' + m*r*r'*theta'^2 + m*r^2*theta'*theta''",
            &["r", "theta"]
        ),
        "{r}"
    );
    // d/dt of the angular momentum m r² θ' = m (2 r r' θ' + r² θ'')
    let r = ok(&["expr", "dt", "m*r(t)^2*theta'"]);
    assert!(
        equivalent(&r, "2*m*r*r'*theta' + m*r^2*theta''", &["r", "theta"]),
        "{r}"
    );
}

#[test]
fn coordinates_by_prime_by_function_of_time_or_declared() {
    assert_eq!(ok(&["expr", "dt", "x^2"]), "0");
    assert_eq!(ok(&["expr", "dt", "x^2", "--coord", "x"]), "2*x*x'");
    assert_eq!(ok(&["expr", "dt", "x*y", "--coord", "x,y"]), "x'*y + x*y'");
    let r = ok(&["expr", "dt", "sin(theta(t))"]);
    assert!(equivalent(&r, "cos(theta)*theta'", &["theta"]), "{r}");
    let r = ok(&["expr", "dt", "l*sin(omega*t)"]);
    assert!(equivalent(&r, "l*omega*cos(omega*t)", &[]), "{r}");
    let e = fails(&["expr", "dt", "x", "--coord", "x'"]);
    assert!(e.contains("--coord `x'`"), "{e}");
}

#[test]
fn simplify_and_latex() {
    assert_eq!(ok(&["expr", "simplify", "sin(x)^2 + cos(x)^2"]), "1");
    assert_eq!(ok(&["expr", "simplify", "(x + 1)^2 - x^2 - 2*x"]), "1");
    assert_eq!(ok(&["expr", "simplify", "0.5*m*v^2 - m*v^2/2"]), "0");
    assert_eq!(
        ok(&["expr", "latex", T_POLAR]),
        r"\frac{m \left(r^{2} \dot{\theta}^{2} + \dot{r}^{2}\right)}{2}"
    );
    assert_eq!(
        ok(&["expr", "latex", "k_alpha*alpha + m_w*h''"]),
        r"\alpha k_{\alpha} + \ddot{h} m_{w}"
    );
    assert_eq!(
        ok(&["expr", "latex", "m*g*l", "--set", "g=981/100"]),
        r"\frac{981 l m}{100}"
    );
}

#[test]
fn eval_needs_every_symbol_and_reports_all_missing() {
    // T = 1/2 * 2 * (0.3^2 + 1^2 * 2^2) = 4.09
    let v: f64 = ok(&[
        "expr", "eval", T_POLAR, "--set", "m=2", "--set", "r'=0.3", "--set", "r=1", "--set",
        "theta'=2",
    ])
    .parse()
    .unwrap();
    assert!((v - 4.09).abs() < 1e-12, "{v}");
    let e = fails(&["expr", "eval", T_POLAR, "--set", "m=2"]);
    assert!(e.contains("no value for `r`, `r'`, `theta'`"), "{e}");
    // pi is π unless set
    let v: f64 = ok(&["expr", "eval", "cos(pi)"]).parse().unwrap();
    assert_eq!(v, -1.0);
    let v: f64 = ok(&["expr", "eval", "2*pi", "--set", "pi=3"])
        .parse()
        .unwrap();
    assert_eq!(v, 6.0);
    // a period of a pendulum: 2π sqrt(l/g), l = 1 m, g = 9.81 m/s^2 -> 2.00607 s
    let v: f64 = ok(&[
        "expr",
        "eval",
        "2*pi*sqrt(l/g)",
        "--set",
        "l=1",
        "--set",
        "g=9.81",
    ])
    .parse()
    .unwrap();
    assert!((v - 2.0060666807106475).abs() < 1e-12, "{v}");
    let e = fails(&["expr", "eval", "x", "--set", "x=y"]);
    assert!(e.contains("--set x"), "{e}");
}

#[test]
fn errors_name_the_column_or_symbol() {
    let e = fails(&["expr", "simplify", "x^2 + "]);
    assert!(
        e.contains("in EXPR: column 7: expected an expression after '+', found end of input"),
        "{e}"
    );
    let e = fails(&["expr", "diff", "x", "sin(x"]);
    assert!(
        e.contains("in WRT: column 6: unclosed '(' opened at column 4"),
        "{e}"
    );
    let e = fails(&["expr", "simplify", "2*foo(x)"]);
    assert!(
        e.contains("column 3: unknown function `foo`; known: sin, cos"),
        "{e}"
    );
    let e = fails(&["expr", "simplify", "1/(x-x)"]);
    assert!(e.contains("column 2: division by zero"), "{e}");
    let e = fails(&["expr", "diff", "x^2", "2"]);
    assert!(e.contains("constant `2`"), "{e}");
    let e = fails(&["expr", "eval", "x", "--set", "x"]);
    assert!(e.contains("expected NAME=VALUE"), "{e}");
    let e = fails(&["expr", "eval", "x", "--set", "x=1+"]);
    assert!(e.contains("in --set x: column 3"), "{e}");
    // usage errors come from clap with exit code 2
    let o = hamel(&["expr", "frobnicate", "x"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn expressions_may_start_with_a_minus_sign() {
    assert_eq!(ok(&["expr", "simplify", "-x^2 + x^2 - y"]), "-y");
    assert_eq!(ok(&["expr", "diff", "-x^2", "x"]), "-2*x");
    let v: f64 = ok(&["expr", "eval", "-m*g", "--set", "m=2", "--set", "g=9.81"])
        .parse()
        .unwrap();
    assert_eq!(v, -19.62);
}

#[test]
fn inverse_trigonometric_hyperbolic_and_atan2() {
    // angle of attack alpha = atan2(w, u): d alpha/dw = u/(u^2 + w^2), d alpha/du = -w/(u^2 + w^2)
    let r = ok(&["expr", "diff", "atan2(w, u)", "w"]);
    assert!(equivalent(&r, "u/(u^2 + w^2)", &[]), "{r}");
    let r = ok(&["expr", "diff", "atan2(w, u)", "u"]);
    assert!(equivalent(&r, "-w/(u^2 + w^2)", &[]), "{r}");
    let r = ok(&["expr", "dt", "atan2(w, u)", "--coord", "u", "--coord", "w"]);
    assert!(
        equivalent(&r, "(u*w' - w*u')/(u^2 + w^2)", &["u", "w"]),
        "{r}"
    );
    let r = ok(&["expr", "diff", "tanh(k*x)", "x"]);
    assert!(equivalent(&r, "k*(1 - tanh(k*x)^2)", &[]), "{r}");
    let r = ok(&["expr", "diff", "asin(x) + acos(x)", "x"]);
    assert_eq!(r, "0");
    assert_eq!(ok(&["expr", "simplify", "cosh(x)^2 - sinh(x)^2"]), "1");
    assert_eq!(
        ok(&["expr", "latex", "atan2(w, u) + atan(x)"]),
        r"\arctan\left(x\right) + \operatorname{atan2}\left(w, u\right)"
    );
    // atan2(1, -1) = 3π/4 (second quadrant, unlike atan(-1) = -π/4)
    let v: f64 = ok(&["expr", "eval", "atan2(1, -1)"]).parse().unwrap();
    assert!((v - 0.75 * std::f64::consts::PI).abs() < 1e-15, "{v}");
    // asin(1) = π/2; outside [-1, 1] the value is NaN
    let v: f64 = ok(&["expr", "eval", "2*asin(1)"]).parse().unwrap();
    assert!((v - std::f64::consts::PI).abs() < 1e-15, "{v}");
    let e = fails(&["expr", "simplify", "atan2(y)"]);
    assert!(
        e.contains("column 1: `atan2` takes two arguments, found 1"),
        "{e}"
    );
}
