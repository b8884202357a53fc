//! Derive the free-flying flexible body (benches/data/flex-N.toml, 6 + N DOF, 8 lumped
//! masses) by Lagrange's equations and compile `M` and `f` to a tape; time each stage and
//! print beside SymPy's `LagrangesMethod` figures on this machine kind (docs/benchmarks.md,
//! from ../shared/peer-bench/BASELINE.md §1, median wall time and ops after `sympy.cse`).
//!
//! `cargo bench -p hamel-mech --bench derive_flex` (release build). Each N is run `RUNS` times
//! in one process (fresh `Context` each run; the median is reported).

use hamel_mech::{derive, BuildOptions, Method, Model};
use hamel_sym::compile::Tape;
use hamel_sym::Context;
use std::time::Instant;

const RUNS: usize = 5;

/// (N, SymPy median wall s, SymPy median CPU s, SymPy ops after cse) from BASELINE.md §1.
const SYMPY: [(usize, f64, f64, usize); 4] = [
    (1, 47.7, 47.7, 8894),
    (2, 61.1, 61.1, 12080),
    (4, 115.0, 101.0, 18112),
    (8, 269.0, 268.0, 29562),
];

/// CPU time of this thread, s (Linux `schedstat`; falls back to 0 elsewhere). Reported beside
/// wall time because the benchmark machine is shared (the load average often exceeds the
/// core count, which inflates wall time but not CPU time).
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

struct Timing {
    cpu: f64,
    parse: f64,
    derive: f64,
    compile: f64,
    ops: usize,
    num_ops: usize,
    dag: usize,
}

fn run(src: &str, origin: &str) -> Timing {
    let c0 = cpu_s();
    let t0 = Instant::now();
    let mut ctx = Context::new();
    let model = Model::from_toml(src, origin).expect("model parses");
    let sys = model
        .build(&mut ctx, &BuildOptions::default())
        .expect("model builds");
    let t1 = Instant::now();
    let eom = derive(&mut ctx, &sys, Method::Lagrange).expect("derives");
    let t2 = Instant::now();
    let mut inputs = eom.coordinates.clone();
    inputs.extend(&eom.speeds);
    inputs.extend(sys.parameters.iter().map(|p| p.symbol));
    inputs.push(ctx.time());
    let mut outputs: Vec<_> = eom.mass_matrix.iter().flatten().copied().collect();
    outputs.extend(&eom.forcing);
    if std::env::var_os("HAMEL_NO_HORNER").is_none() {
        outputs = outputs
            .iter()
            .map(|&e| hamel_mech::matrix_util::horner(&mut ctx, e))
            .collect();
    }
    let tape = Tape::compile(&ctx, &inputs, &outputs).expect("compiles");
    let t3 = Instant::now();
    let cpu = cpu_s() - c0;
    // The same with the parameter values substituted (what a simulation with fixed
    // parameters evaluates): the mass and inertia combinations fold into constants.
    let values: Vec<(hamel_sym::ExprId, hamel_sym::ExprId)> = sys
        .parameters
        .iter()
        .filter_map(|p| Some((p.symbol, ctx.float(p.value?))))
        .collect();
    let mut num_out = hamel_mech::matrix_util::subs_all(&mut ctx, &outputs, &values);
    num_out = num_out
        .iter()
        .map(|&e| hamel_mech::matrix_util::horner(&mut ctx, e))
        .collect();
    let num_inputs: Vec<_> = inputs[..2 * eom.ndof()]
        .iter()
        .copied()
        .chain([ctx.time()])
        .collect();
    let num_tape = Tape::compile(&ctx, &num_inputs, &num_out).expect("compiles");
    Timing {
        cpu,
        parse: (t1 - t0).as_secs_f64(),
        derive: (t2 - t1).as_secs_f64(),
        compile: (t3 - t2).as_secs_f64(),
        ops: tape.op_count(),
        num_ops: num_tape.op_count(),
        dag: ctx.dag_size(&outputs),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/data");
    println!("derive flex-N by Lagrange (hamel, median of {RUNS}) beside SymPy LagrangesMethod (BASELINE.md §1)");
    println!(
        "| N | dof | parse+build ms | derive ms | compile ms | total wall ms | total CPU ms | SymPy wall / CPU s | speed-up (CPU) | DAG nodes | tape ops (after CSE) | SymPy ops after cse | SymPy / hamel ops | tape ops, parameters numeric |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (n, sympy_s, sympy_cpu, sympy_ops) in SYMPY {
        let path = format!("{dir}/flex-{n}.toml");
        let src = std::fs::read_to_string(&path).expect("bench data present");
        let runs: Vec<Timing> = (0..RUNS).map(|_| run(&src, &path)).collect();
        let parse = median(runs.iter().map(|r| r.parse).collect());
        let der = median(runs.iter().map(|r| r.derive).collect());
        let comp = median(runs.iter().map(|r| r.compile).collect());
        let total = median(
            runs.iter()
                .map(|r| r.parse + r.derive + r.compile)
                .collect(),
        );
        let cpu = median(runs.iter().map(|r| r.cpu).collect());
        let ops = runs[0].ops;
        println!(
            "| {n} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {sympy_s} / {sympy_cpu} | {:.0}x | {} | {ops} | {sympy_ops} | {:.2} | {} |",
            6 + n,
            parse * 1e3,
            der * 1e3,
            comp * 1e3,
            total * 1e3,
            cpu * 1e3,
            sympy_cpu / cpu.max(1e-9),
            runs[0].dag,
            sympy_ops as f64 / ops as f64,
            runs[0].num_ops
        );
    }
}
