//! Named inputs and added first-order states: what the built system and the equations carry,
//! and every misuse reported with its key and line.

use hamel_mech::{derive, BuildOptions, Method, Model};
use hamel_sym::Context;

/// A cart `m x'' = -k x - c x' + F + lag` with a first-order lag `lag' = (K F - lag)/tau`.
const LAGGED: &str = r#"name = "lagged"
kinetic = "m*x'^2/2"
potential = "k*x^2/2"
[coordinates]
x = { unit = "m", doc = "position" }
[parameters]
m = { value = 2.0, unit = "kg" }
k = { value = 8.0, unit = "N/m" }
c = { value = 0.5, unit = "N*s/m" }
tau = { value = 100.0, unit = "ms" }
K = { value = 0.5, unit = "1" }
[inputs]
F = { value = 1.0, unit = "lbf", doc = "push" }
[states]
lag = { rate = "(K*F - lag)/tau", unit = "N", doc = "lagged force" }
[generalized_forces]
x = "F + lag - c*x'"
[[masses]]
mass = "m"
position = ["x", "0", "0"]
"#;

fn build(src: &str) -> Result<(Context, hamel_mech::System), String> {
    let model = Model::from_toml(src, "test.toml").map_err(|e| e.to_string())?;
    let mut ctx = Context::new();
    let sys = model
        .build(&mut ctx, &BuildOptions::default())
        .map_err(|e| e.to_string())?;
    Ok((ctx, sys))
}

fn err(src: &str) -> String {
    match build(src) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

#[test]
fn the_system_and_the_equations_carry_inputs_and_states() {
    let (mut ctx, sys) = build(LAGGED).unwrap();
    assert_eq!(sys.inputs.len(), 1);
    let f = &sys.inputs[0];
    assert_eq!(f.name, "F");
    assert_eq!(f.unit.as_deref(), Some("N"));
    assert_eq!(f.given_unit.as_deref(), Some("lbf"));
    assert_eq!(f.doc.as_deref(), Some("push"));
    // 1 lbf = 0.45359237 kg × 9.80665 m/s² (NIST SP 811)
    let lbf = 0.453_592_37 * 9.806_65;
    assert!((f.value.unwrap() - lbf).abs() < 1e-14);
    assert!(sys.parameter("F").is_none(), "an input is not a parameter");
    let z = &sys.added_states[0];
    assert_eq!(
        (z.name.as_str(), z.unit.as_deref(), z.doc.as_deref()),
        ("lag", Some("N"), Some("lagged force"))
    );
    for method in Method::ALL {
        let eom = derive(&mut ctx, &sys, method).unwrap();
        assert_eq!(eom.inputs, vec![f.symbol]);
        assert_eq!(eom.input_values, vec![f.value]);
        assert_eq!(eom.added_states, vec![z.symbol]);
        assert_eq!(eom.state_len(), 3);
        assert!(!eom.parameters.contains(&f.symbol));
        // at x = 0.1, x' = -0.3, lag = 0.7, F = 2: m x'' = -k x - c x' + F + lag,
        // lag' = (K F - lag)/tau with tau = 0.1 s
        let val = |ctx: &Context, e| {
            ctx.eval(e, &|s| match ctx.symbol_name(s) {
                "x" => Some(0.1),
                "x'" => Some(-0.3),
                "lag" => Some(0.7),
                "F" => Some(2.0),
                n => sys.parameter(n).and_then(|p| p.value),
            })
            .unwrap()
        };
        let acc = val(&ctx, eom.forcing[0]) / val(&ctx, eom.mass_matrix[0][0]);
        let want = (-8.0 * 0.1 + 0.5 * 0.3 + 2.0 + 0.7) / 2.0;
        assert!(
            (acc - want).abs() < 1e-12,
            "{}: {acc} vs {want}",
            method.name()
        );
        let zd = val(&ctx, eom.added_rates[0]);
        assert!((zd - (0.5 * 2.0 - 0.7) / 0.1).abs() < 1e-12, "{zd}");
    }
}

#[test]
fn set_gives_inputs_their_value_in_si_and_typed_values_convert() {
    let model = Model::from_toml(LAGGED, "test.toml").unwrap();
    let mut ctx = Context::new();
    let opts = BuildOptions {
        set: vec![("F".into(), 3.0)],
        ..Default::default()
    };
    let sys = model.build(&mut ctx, &opts).unwrap();
    assert_eq!(sys.input("F").unwrap().value, Some(3.0));
    let v = sys.quantity_to_si(&ctx, "F", "2 kN").unwrap();
    assert_eq!(v, 2000.0);
    assert!(sys.quantity_to_si(&ctx, "F", "2 m").is_err());
    assert_eq!(sys.quantity_to_si(&ctx, "lag", "5").unwrap(), 5.0);
    assert_eq!(sys.unit_of(&ctx, "lag").as_deref(), Some("N"));
}

#[test]
fn inputs_and_states_where_they_are_not_allowed_are_errors_with_lines() {
    // an input in the kinetic energy (line 2)
    let e = err(&LAGGED.replace(
        "kinetic = \"m*x'^2/2\"",
        "kinetic = \"(m + F*tau^2/k)*x'^2/2\"",
    ));
    assert!(
        e.contains("line 2, `kinetic`") && e.contains("`F` is an input"),
        "{e}"
    );
    // an added state in a point mass (the second [[masses]] entry is on line 21)
    let src =
        format!("{LAGGED}[[masses]]\nmass = \"m + lag*tau^2\"\nposition = [\"x\", \"0\", \"0\"]\n");
    let e = err(&src);
    assert!(
        e.contains("line 21, `masses[2].mass`") && e.contains("`lag` is an added state"),
        "{e}"
    );
    // the rate of an added state inside an expression, an acceleration in a rate
    let e = err(&LAGGED.replace("F + lag - c*x'", "F + lag' - c*x'"));
    assert!(
        e.contains("line 17, `generalized_forces.x`") && e.contains("`lag'`"),
        "{e}"
    );
    let e = err(&LAGGED.replace("(K*F - lag)/tau", "(K*F - lag)/tau + x''*m/tau"));
    assert!(
        e.contains("line 15, `states.lag.rate`") && e.contains("accelerations"),
        "{e}"
    );
    // an unknown symbol in a rate
    let e = err(&LAGGED.replace("(K*F - lag)/tau", "(K*G - lag)/tau"));
    assert!(
        e.contains("line 15") && e.contains("unknown symbol `G`"),
        "{e}"
    );
    // names taken twice
    let e = err(&LAGGED.replace("F = { value = 1.0", "k = { value = 1.0"));
    assert!(
        e.contains("line 13, `inputs.k`") && e.contains("also a parameter"),
        "{e}"
    );
    let e = err(&LAGGED.replace("lag = { rate", "x = { rate"));
    assert!(
        e.contains("line 15, `states.x`") && e.contains("also a coordinate"),
        "{e}"
    );
    // an unknown key
    let e = err(&LAGGED.replace("unit = \"N\", doc", "units = \"N\", doc"));
    assert!(
        e.contains("states.lag.units") && e.contains("rate, unit, doc"),
        "{e}"
    );
    // a quasi-velocity named like a state
    let e = err(&format!("{LAGGED}[quasi]\nlag = \"x'\"\n"));
    assert!(e.contains("quasi.lag"), "{e}");
}

#[test]
fn a_rate_has_the_unit_of_its_state_per_second() {
    // lag in N: lag' must be N/s; (K*F - lag) alone is N
    let e = err(&LAGGED.replace("(K*F - lag)/tau", "K*F - lag"));
    assert!(
        e.contains("line 15, `states.lag.rate`")
            && e.contains("inconsistent units")
            && e.contains("the unit of the state per second"),
        "{e}"
    );
    // an input of the wrong unit in a force
    let e = err(&LAGGED.replace("unit = \"lbf\"", "unit = \"m\""));
    assert!(
        e.contains("generalized_forces.x") && e.contains("inconsistent units"),
        "{e}"
    );
}
