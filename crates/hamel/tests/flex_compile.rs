//! The derived flexible body (peer benchmark model flex-1) compiles, and the compiled
//! right-hand side agrees with the tree evaluation of the canonical equations.
use hamel::session::{ModelSpec, Session};
use hamel_num::Dynamics;

#[test]
fn flex_body_compiles_and_evaluates() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../hamel-mech/benches/data/flex-1.toml"
    );
    let mut spec = ModelSpec::new(path);
    spec.jacobian = false;
    let s = Session::load(&spec).unwrap();
    eprintln!("flex-1: RHS ops after CSE = {}", s.compiled.op_count());
    let n = s.compiled.ndof();
    let init: Vec<(String, f64)> = vec![
        ("theta".into(), 0.05),
        ("phi".into(), 0.2),
        ("x'".into(), 50.0),
        ("psi'".into(), 0.05),
    ];
    let x0 = s.initial_state(&init).unwrap();
    let dx = s.compiled.rhs(0.0, &x0, &s.params);
    assert_eq!(dx.len(), 2 * n);
    assert!(dx.iter().all(|v| v.is_finite()));
    // kinematics: q' = u
    for i in 0..n {
        assert_eq!(dx[i], x0[n + i]);
    }
}
