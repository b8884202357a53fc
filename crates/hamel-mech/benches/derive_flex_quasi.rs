//! Derive the free-flying flexible body (benches/data/flex-N.toml, 6 + N DOF, 8 lumped
//! masses) by Boltzmann–Hamel in body-axis quasi-velocities (`u v w p q r` and the modal
//! rates, Olsen 1999 §5.3), and print the times beside SymPy's `LagrangesMethod` derivation
//! of the same model in inertial coordinates (docs/benchmarks.md, from
//! ../shared/peer-bench/BASELINE.md §1, median wall time: 47.7 s, 61.1 s, 115 s, 269 s for
//! N = 1, 2, 4, 8).
//!
//! `cargo bench -p hamel-mech --bench derive_flex_quasi` (release build). Each N is run
//! `RUNS` times in one process (fresh `Context` each run); the median is reported.

use hamel_mech::{derive, BuildOptions, Method, Model};
use hamel_sym::Context;
use std::time::Instant;

const RUNS: usize = 3;

/// (N, SymPy median wall s) from BASELINE.md §1.
const SYMPY: [(usize, f64); 4] = [(1, 47.7), (2, 61.1), (4, 115.0), (8, 269.0)];

/// The body-axis quasi-velocities of `models/rigid-aircraft.toml` plus `deta_i = eta_i'`.
fn quasi_table(n: usize) -> String {
    let mut s = String::from(
        r#"
[quasi]
u = "cos(theta)*cos(psi)*x' + cos(theta)*sin(psi)*y' - sin(theta)*z'"
v = "(sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi))*x' + (sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi))*y' + sin(phi)*cos(theta)*z'"
w = "(cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi))*x' + (cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi))*y' + cos(phi)*cos(theta)*z'"
p = "phi' - psi'*sin(theta)"
q = "theta'*cos(phi) + psi'*cos(theta)*sin(phi)"
r = "psi'*cos(theta)*cos(phi) - theta'*sin(phi)"
"#,
    );
    for i in 1..=n {
        s.push_str(&format!("deta{i} = \"eta{i}'\"\n"));
    }
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/data");
    println!(
        "derive flex-N by Boltzmann–Hamel in body axes (hamel, median of {RUNS}) beside SymPy LagrangesMethod in inertial coordinates (BASELINE.md §1)"
    );
    println!("| N | dof | parse+build ms | derive ms | total ms | SymPy s | speed-up | DAG nodes of M, f |");
    println!("|---|---|---|---|---|---|---|---|");
    for (n, sympy_s) in SYMPY {
        let path = format!("{dir}/flex-{n}.toml");
        let src = std::fs::read_to_string(&path).expect("bench data present") + &quasi_table(n);
        let mut build = Vec::new();
        let mut der = Vec::new();
        let mut dag = 0;
        for _ in 0..RUNS {
            let t0 = Instant::now();
            let mut ctx = Context::new();
            let sys = Model::from_toml(&src, &path)
                .expect("model parses")
                .build(&mut ctx, &BuildOptions::default())
                .expect("model builds");
            let t1 = Instant::now();
            let eom = derive(&mut ctx, &sys, Method::Quasi).expect("derives");
            let t2 = Instant::now();
            build.push((t1 - t0).as_secs_f64());
            der.push((t2 - t1).as_secs_f64());
            let mut roots: Vec<_> = eom.mass_matrix.iter().flatten().copied().collect();
            roots.extend(&eom.forcing);
            dag = ctx.dag_size(&roots);
        }
        let (b, d) = (median(build), median(der));
        let total = b + d;
        println!(
            "| {n} | {} | {:.1} | {:.1} | {:.1} | {sympy_s} | {:.0}x | {dag} |",
            6 + n,
            b * 1e3,
            d * 1e3,
            total * 1e3,
            sympy_s / total
        );
    }
}
