//! `pi` in model expressions and prescriptions is the constant π (unless declared).
use hamel_mech::{builtin, BuildOptions, Model};
use hamel_sym::Context;

#[test]
fn pi_is_the_constant_pi() {
    let m = builtin::load("sprung-pendulum").unwrap();
    let mut ctx = Context::new();
    let opts = BuildOptions {
        set: vec![("theta0".into(), 0.1), ("f".into(), 2.0)],
        prescribe: vec![("theta".into(), "theta0*sin(2*pi*f*t)".into())],
    };
    let sys = m.build(&mut ctx, &opts).unwrap();
    let pi = sys.parameter("pi").expect("pi is bound");
    assert_eq!(pi.value, Some(std::f64::consts::PI));
}

#[test]
fn a_declared_pi_wins() {
    let src = r#"
name = "x"
coordinates = ["x"]
kinetic = "m*x'^2/2"
potential = "pi*x^2"
[parameters]
m = { value = 1.0 }
pi = { value = 3.0 }
"#;
    let m = Model::from_toml(src, "x").unwrap();
    let mut ctx = Context::new();
    let sys = m.build(&mut ctx, &BuildOptions::default()).unwrap();
    assert_eq!(sys.parameter("pi").unwrap().value, Some(3.0));
}
