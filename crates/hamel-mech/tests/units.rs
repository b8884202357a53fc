//! Units convert to SI: in model files (parameter values) and in typed quantities
//! (`--set U=50 km/h`, `--initial theta=5 deg`). Factors from their definitions (NIST SP 811,
//! 2008, Appendix B: ft = 0.3048 m, lb = 0.45359237 kg, standard gravity 9.80665 m/s²,
//! nmi = 1852 m); relative tolerance 1e-12 (the conversions are one or two roundings).

use hamel_mech::units::{parse_unit, quantity_to_si, to_si, Dim};
use hamel_mech::{derive, BuildOptions, Method, Model};
use hamel_sym::Context;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
}

fn si(value: f64, unit: &str) -> f64 {
    to_si(value, &parse_unit(unit).unwrap())
}

#[test]
fn every_kind_converts_by_its_definition() {
    let lbf = 0.453_592_37 * 9.806_65;
    let cases: &[(f64, &str, f64)] = &[
        (50.0, "km/h", 50.0 / 3.6),
        (12.0, "cm", 0.12),
        (3.0, "mm", 0.003),
        (10.0, "ft", 3.048),
        (2.0, "in", 0.0508),
        (1.0, "mi", 1609.344),
        (1.0, "nmi", 1852.0),
        (100.0, "kt", 100.0 * 1852.0 / 3600.0),
        (2.0, "lb", 0.907_184_74),
        (1.0, "lbf", lbf),
        (1.0, "slug", lbf / 0.3048),
        (1.0, "psf", lbf / (0.3048 * 0.3048)),
        (1.0, "lbf/ft^2", lbf / (0.3048 * 0.3048)),
        (1.0, "psi", lbf / (0.0254 * 0.0254)),
        (2.0, "kPa", 2000.0),
        (3.0, "kN", 3000.0),
        (250.0, "g", 0.25),
        (2.0, "min", 120.0),
        (1.5, "h", 5400.0),
        (90.0, "deg", std::f64::consts::FRAC_PI_2),
        (1.0, "N m/deg", 180.0 / std::f64::consts::PI),
        (1.0, "N*m/deg", 180.0 / std::f64::consts::PI),
        (32.174, "ft/s^2", 32.174 * 0.3048),
        (9.81, "m/s^2", 9.81),
        (300.0, "K", 300.0),
        (5.0, "J", 5.0),
        (7.0, "W", 7.0),
    ];
    for &(v, u, want) in cases {
        let got = si(v, u);
        assert!(close(got, want), "{v} {u} = {got}, expected {want} SI");
    }
    // the SI unit each converts to
    assert_eq!(parse_unit("km/h").unwrap().si, "m/s");
    assert_eq!(parse_unit("N m/deg").unwrap().si, "N*m/rad");
    assert_eq!(parse_unit("lbf/ft^2").unwrap().si, "N/m^2");
    assert_eq!(parse_unit("kt").unwrap().si, "m/s");
    assert_eq!(parse_unit("slug*ft^2").unwrap().si, "kg*m^2");
    assert!(parse_unit("psf").unwrap().dim.same(Dim::PRESSURE));
    assert!(parse_unit("kt").unwrap().dim.same(Dim::SPEED));
}

#[test]
fn unknown_and_offset_units_are_refused_and_the_list_only_has_units_that_convert() {
    let e = parse_unit("furlong").unwrap_err();
    assert!(e.contains("unknown unit `furlong`"), "{e}");
    let list = e
        .split("convert to SI:")
        .nth(1)
        .expect("a list")
        .split(';')
        .next()
        .unwrap();
    for name in list.split_whitespace() {
        let u = parse_unit(name).unwrap_or_else(|e| panic!("listed `{name}` does not parse: {e}"));
        assert!(u.scale_to_si > 0.0 && u.scale_to_si.is_finite(), "{name}");
    }
    assert!(
        list.contains("kt") && list.contains("slug") && list.contains("psf"),
        "{list}"
    );
    let e = parse_unit("degC").unwrap_err();
    assert!(e.contains("kelvin"), "{e}");
}

#[test]
fn typed_quantities_convert_and_a_dimension_mismatch_is_refused() {
    let v = quantity_to_si("50 km/h", Some("m/s"), "parameter `U`").unwrap();
    assert!(close(v, 50.0 / 3.6));
    // a bare number is in the declared unit
    let v = quantity_to_si("5", Some("deg"), "`theta`").unwrap();
    assert!(close(v, 5.0_f64.to_radians()));
    assert_eq!(quantity_to_si("-2.5e-1", None, "x").unwrap(), -0.25);
    let e = quantity_to_si("50 kg", Some("m/s"), "parameter `U`").unwrap_err();
    assert!(
        e.contains("parameter `U`") && e.contains("declared in `m/s`"),
        "{e}"
    );
    let e = quantity_to_si("fast", Some("m/s"), "parameter `U`").unwrap_err();
    assert!(e.contains("not a number"), "{e}");
    let e = quantity_to_si("3 parsec", None, "parameter `d`").unwrap_err();
    assert!(e.contains("unknown unit `parsec`"), "{e}");
}

const CART: &str = r#"name = "cart"
kinetic = "m*x'^2/2"
potential = "k*x^2/2"
dissipation = "c*x'^2/2"
[coordinates]
x = { unit = "cm", doc = "position" }
[parameters]
m = { value = 2000.0, unit = "g" }
k = { value = 3.0, unit = "kN/m" }
c = { value = 36.0, unit = "N/(km/h)" }
U = { value = 180.0, unit = "km/h" }
"#;

#[test]
fn model_file_values_are_converted_at_build_and_keep_their_given_unit() {
    let model = Model::from_toml(CART, "cart.toml").unwrap();
    let mut ctx = Context::new();
    let sys = model.build(&mut ctx, &BuildOptions::default()).unwrap();
    let p = |n: &str| sys.parameter(n).unwrap();
    assert!(close(p("m").value.unwrap(), 2.0));
    assert!(close(p("k").value.unwrap(), 3000.0));
    assert!(close(p("c").value.unwrap(), 36.0 * 3.6));
    assert!(close(p("U").value.unwrap(), 50.0));
    assert_eq!(p("U").unit.as_deref(), Some("m/s"));
    assert_eq!(p("U").given_unit.as_deref(), Some("km/h"));
    assert_eq!(sys.coordinate_units[0].as_deref(), Some("m"));
    assert_eq!(sys.coordinate_given_units[0].as_deref(), Some("cm"));
    // typed quantities against the declared units
    assert!(close(model.parameter_to_si("U", "90").unwrap(), 25.0));
    assert!(close(model.parameter_to_si("U", "10 m/s").unwrap(), 10.0));
    assert!(model.parameter_to_si("U", "10 kg").is_err());
    assert!(model
        .parameter_to_si("V", "10")
        .unwrap_err()
        .contains("parameters: m, k, c, U"));
    assert!(close(sys.quantity_to_si(&ctx, "x", "5").unwrap(), 0.05));
    assert!(close(
        sys.quantity_to_si(&ctx, "x'", "36 km/h").unwrap(),
        10.0
    ));
    assert!(close(sys.quantity_to_si(&ctx, "x'", "3").unwrap(), 0.03));
    assert!(sys.quantity_to_si(&ctx, "x", "3 s").is_err());
    assert_eq!(sys.unit_of(&ctx, "x'").as_deref(), Some("m/s"));
    // the equations use the SI values: x'' = -(k x + c x')/m
    let eom = derive(&mut ctx, &sys, Method::Lagrange).unwrap();
    let (x, xd) = (0.01, 0.2);
    let f = ctx
        .eval(eom.forcing[0], &|s| match ctx.symbol_name(s) {
            "x" => Some(x),
            "x'" => Some(xd),
            n => sys.parameter(n).and_then(|p| p.value),
        })
        .unwrap();
    let m = ctx
        .eval(eom.mass_matrix[0][0], &|s| {
            sys.parameter(ctx.symbol_name(s)).and_then(|p| p.value)
        })
        .unwrap();
    assert!(close(m, 2.0));
    assert!(close(f, -(3000.0 * x + 129.6 * xd)), "{f}");
}
