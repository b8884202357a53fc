//! Bad input gives a clear error naming what and where, never a panic.

use hamel_mech::{derive, BuildOptions, MechError, Method, Model};
use hamel_sym::Context;

fn build_err(src: &str) -> String {
    build_err_with(src, &BuildOptions::default())
}

fn build_err_with(src: &str, opts: &BuildOptions) -> String {
    let model = match Model::from_toml(src, "test.toml") {
        Ok(m) => m,
        Err(e) => return e.to_string(),
    };
    let mut ctx = Context::new();
    match model.build(&mut ctx, opts) {
        Ok(sys) => match derive(&mut ctx, &sys, Method::Lagrange) {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

const GOOD: &str = r#"name = "cart"
kinetic = "m*x'^2/2"
potential = "k*x^2/2"
[coordinates]
x = { unit = "m" }
[parameters]
m = { value = 1.0, unit = "kg" }
k = { value = 2.0, unit = "N/m" }
"#;

#[test]
fn the_good_model_builds() {
    let model = Model::from_toml(GOOD, "test.toml").unwrap();
    let mut ctx = Context::new();
    let sys = model.build(&mut ctx, &BuildOptions::default()).unwrap();
    derive(&mut ctx, &sys, Method::Lagrange).unwrap();
}

#[test]
fn singular_mass_matrix_names_the_coordinate() {
    let src = r#"name = "no-inertia"
coordinates = ["x", "y"]
kinetic = "m*x'^2/2"
potential = "k*(x^2 + y^2)/2"
[parameters]
m = { value = 1.0 }
k = { value = 2.0 }
"#;
    let e = build_err(src);
    assert!(
        e.contains("singular mass matrix") && e.contains("`y`"),
        "{e}"
    );
    // numerically singular: T depends only on (x' + y')
    let src = r#"name = "dependent"
coordinates = ["x", "y"]
kinetic = "m*(x' + y')^2/2"
[parameters]
m = { value = 1.0 }
"#;
    let e = build_err(src);
    assert!(
        e.contains("singular mass matrix") && e.contains("`y`"),
        "{e}"
    );
}

#[test]
fn prescribing_an_unknown_coordinate_is_an_error() {
    let opts = BuildOptions {
        prescribe: vec![("phi".into(), "Omega*t".into())],
        ..Default::default()
    };
    let e = build_err_with(GOOD, &opts);
    assert!(
        e.contains("cannot prescribe `phi`") && e.contains("coordinates: x"),
        "{e}"
    );
    let src = format!("{GOOD}[prescribed]\nz = \"t\"\n");
    let e = build_err(&src);
    assert!(e.contains("line 10") && e.contains("prescribed.z"), "{e}");
}

#[test]
fn unknown_symbols_are_listed_with_key_and_line() {
    let src = GOOD.replace("k*x^2/2", "kk*x^2/2 + q'*x");
    let e = build_err(&src);
    assert!(e.contains("line 3, `potential`"), "{e}");
    assert!(e.contains("unknown symbol `kk`"), "{e}");
    assert!(e.contains("`q`"), "{e}");
    assert!(e.contains("2 problems"), "{e}");
}

#[test]
fn unknown_keys_are_all_listed() {
    let src = GOOD.replace("name = \"cart\"", "name = \"cart\"\nkinetik = \"x\"")
        + "[parameters.c]\nvalue = 1.0\nunits = \"N\"\n";
    let e = build_err(&src);
    assert!(
        e.contains("unknown key `kinetik`") && e.contains("line 2"),
        "{e}"
    );
    assert!(e.contains("unknown key `units`"), "{e}");
    assert!(e.contains("2 problems"), "{e}");
}

#[test]
fn bad_unit_is_an_error() {
    let src = GOOD.replace("\"N/m\"", "\"N/furlong\"");
    let e = build_err(&src);
    assert!(
        e.contains("parameters.k") && e.contains("unknown unit `furlong`"),
        "{e}"
    );
    assert!(e.contains("line 8"), "{e}");
}

#[test]
fn inconsistent_units_name_the_term() {
    // k x (N) is not an energy
    let src = GOOD.replace("k*x^2/2", "k*x/2");
    let e = build_err(&src);
    assert!(
        e.contains("`potential`") && e.contains("inconsistent units"),
        "{e}"
    );
    // adding an energy and a momentum
    let src = GOOD.replace("m*x'^2/2", "m*x'^2/2 + m*x'");
    let e = build_err(&src);
    assert!(
        e.contains("`kinetic`") && e.contains("different units"),
        "{e}"
    );
    // a generalised force that is not a force on x (m)
    let src = format!("{GOOD}[generalized_forces]\nx = \"k\"\n");
    let e = build_err(&src);
    assert!(
        e.contains("generalized_forces.x") && e.contains("inconsistent units"),
        "{e}"
    );
}

#[test]
fn missing_values_and_parse_errors() {
    let src = GOOD
        .replace(
            "k = { value = 2.0, unit = \"N/m\" }",
            "k = { unit = \"N/m\" }",
        )
        .replace("m*x'^2/2", "m*x'^2/(2");
    let e = build_err(&src);
    assert!(e.contains("parameter `k` has no value"), "{e}");
    assert!(e.contains("`kinetic`") && e.contains("cannot parse"), "{e}");
    assert!(e.contains("2 problems"), "{e}");
}

#[test]
fn olsen_needs_masses() {
    let model = Model::from_toml(GOOD, "test.toml").unwrap();
    let mut ctx = Context::new();
    let sys = model.build(&mut ctx, &BuildOptions::default()).unwrap();
    let e = derive(&mut ctx, &sys, Method::Olsen).unwrap_err();
    assert!(matches!(e, MechError::NoMasses { .. }), "{e}");
    assert!(e.to_string().contains("[[masses]]"));
}

#[test]
fn masses_that_disagree_with_the_kinetic_energy_are_an_error() {
    let src = format!("{GOOD}[[masses]]\nmass = \"m\"\nposition = [\"2*x\", \"0\", \"0\"]\n");
    let e = build_err(&src);
    assert!(e.contains("differs from `kinetic`"), "{e}");
}

#[test]
fn syntax_errors_give_the_line() {
    let e = build_err("name = \"x\"\ncoordinates = [\"x\"\nkinetic = 3\n");
    assert!(e.contains("line"), "{e}");
}

#[test]
fn unit_problems_are_listed_with_the_others_in_line_order() {
    let src = GOOD
        .replace("k*x^2/2", "k*x/2")
        .replace("m*x'^2/2", "m*x'^2/2 + mm*x'^2");
    let e = build_err(&src);
    assert!(e.contains("2 problems"), "{e}");
    let a = e
        .find("unknown symbol `mm`")
        .expect("unknown symbol listed");
    let b = e.find("inconsistent units").expect("units listed");
    assert!(a < b, "line order: {e}");
}

#[test]
fn a_point_mass_that_is_not_positive_is_refused_naming_it() {
    let src = format!(
        "{GOOD}[[masses]]\nmass = \"m\"\nposition = [\"x\", \"0\", \"0\"]\n[[masses]]\nmass = \"m - 1\"\nposition = [\"0\", \"x\", \"0\"]\n"
    );
    for (m, bad) in [(-50.0, "-50 kg with m = -50"), (0.0, "0 kg with m = 0")] {
        let opts = BuildOptions {
            set: vec![("m".into(), m)],
            ..Default::default()
        };
        let e = build_err_with(&src, &opts);
        assert!(
            e.contains("line 9, `masses[1].mass`")
                && e.contains(&format!("the point mass `m` is {bad}")),
            "{e}"
        );
        // the second mass, m - 1, is not positive either
        assert!(e.contains("masses[2].mass") && e.contains("`m - 1`"), "{e}");
    }
    // m = 1 makes the second mass zero: only it is named
    let opts = BuildOptions {
        set: vec![("m".into(), 1.0)],
        ..Default::default()
    };
    let e = build_err_with(&src, &opts);
    assert!(
        !e.contains("masses[1]") && e.contains("line 12, `masses[2].mass`"),
        "{e}"
    );
}
