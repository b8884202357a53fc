//! Kinetic-energy benchmark: the free-flying flexible body of the peer benchmark
//! (../shared/peer-bench, `models.flex(N)`) with N = 1, 2, 4, 8 mode shapes.
//!
//! Stages (each timed on a fresh context, median of several runs): build T (kinematics and
//! `dt`), simplify T, differentiate (the momenta dT/dq', one output per speed), compile tapes
//! of T and of dT/dq', generate Rust source. Then ns per evaluation of the tape, of the
//! checked-in generated Rust (`generated/flex_kinetic.rs`) and of hand-written Rust, with
//! ratios. Also Lagrange's M and f through one tape (operation count after CSE, to compare
//! with SymPy's `count_ops` after `cse` in BASELINE.md).
//!
//! Run: `cargo bench -p hamel-sym --bench kinetic_energy` (add `-- --quick` for fewer
//! repetitions, `-- --windows` for the tape's scheduling-window sweep instead).

#[path = "support/flex_model.rs"]
mod flex_model;

#[allow(
    clippy::all,
    clippy::pedantic,
    unused_variables,
    unused_parens,
    non_snake_case
)]
mod generated {
    include!("generated/flex_kinetic.rs");
}

use flex_model::*;
use hamel_sym::codegen::rust_source;
use hamel_sym::compile::Tape;
use hamel_sym::Context;
use std::hint::black_box;
use std::time::{Duration, Instant};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median wall time of `f` over `runs` runs, in ms.
fn time_ms<R>(runs: usize, mut f: impl FnMut() -> R) -> f64 {
    let v = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            black_box(f());
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    median(v)
}

/// Median wall time of `f(setup())` over `runs` runs, in ms, without the setup.
fn time_ms_with<S, R>(runs: usize, mut setup: impl FnMut() -> S, mut f: impl FnMut(S) -> R) -> f64 {
    let v = (0..runs)
        .map(|_| {
            let s = setup();
            let t0 = Instant::now();
            black_box(f(s));
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    median(v)
}

/// ns per call of `f` on a set of input points: the best of several batches of ~20 ms.
fn ns_per_eval(points: &[Vec<f64>], mut f: impl FnMut(&[f64]) -> f64) -> f64 {
    // calibrate
    let mut reps = 1usize;
    loop {
        let t0 = Instant::now();
        for _ in 0..reps {
            for p in points {
                black_box(f(black_box(p)));
            }
        }
        if t0.elapsed() > Duration::from_millis(5) {
            break;
        }
        reps *= 2;
    }
    let mut best = f64::INFINITY;
    for _ in 0..25 {
        let t0 = Instant::now();
        for _ in 0..reps {
            for p in points {
                black_box(f(black_box(p)));
            }
        }
        let ns = t0.elapsed().as_secs_f64() * 1e9 / (reps * points.len()) as f64;
        best = best.min(ns);
    }
    best
}

struct Row {
    n: usize,
    build_ms: f64,
    simplify_ms: f64,
    diff_ms: f64,
    compile_t_ms: f64,
    compile_p_ms: f64,
    codegen_ms: f64,
    dag_t: usize,
    dag_ts: usize,
    dag_p: usize,
    ops_t: usize,
    ops_ts: usize,
    ops_p: usize,
    work_t: usize,
    work_p: usize,
    runs_t: usize,
    runs_p: usize,
    // ns/eval: (tape, generated, hand)
    t_ns: (f64, f64, f64),
    p_ns: (f64, f64, f64),
}

type GenFn<const NI: usize, const NO: usize> = fn(&[f64; NI], &mut [f64; NO]);

fn row<const N: usize, const NI: usize, const NP: usize>(
    runs: usize,
    gen_t: GenFn<NI, 1>,
    gen_p: GenFn<NI, NP>,
) -> Row {
    // ----- stages -----
    let build_ms = time_ms(runs, || {
        let mut c = Context::new();
        FlexModel::build(&mut c, N).t
    });
    let mut c = Context::new();
    let model = FlexModel::build(&mut c, N);
    let inputs = model.inputs();
    assert_eq!(inputs.len(), NI);
    // each timed on a copy of the context as built (the copy is not timed)
    let diff_ms = time_ms_with(runs, || c.clone(), |mut c2| model.momenta(&mut c2, model.t));
    let simplify_ms = time_ms_with(runs, || c.clone(), |mut c2| c2.simplify(model.t));
    let p = model.momenta(&mut c, model.t);
    let ts = c.simplify(model.t);
    assert_eq!(p.len(), NP);
    let compile_t_ms = time_ms(runs, || Tape::compile(&c, &inputs, &[model.t]).unwrap());
    let compile_p_ms = time_ms(runs, || Tape::compile(&c, &inputs, &p).unwrap());
    let codegen_ms = time_ms(runs, || {
        let a = rust_source(&c, "t", &inputs, &[model.t]).unwrap();
        let b = rust_source(&c, "p", &inputs, &p).unwrap();
        a.len() + b.len()
    });
    let tape_t = Tape::compile(&c, &inputs, &[model.t]).unwrap();
    let tape_ts = Tape::compile(&c, &inputs, &[ts]).unwrap();
    let tape_p = Tape::compile(&c, &inputs, &p).unwrap();

    // ----- evaluation -----
    let d = FlexData::<N>::new();
    let points: Vec<Vec<f64>> = (1..=16).map(|s| sample_inputs(N, s)).collect();
    // all three agree before they are timed
    for x in &points {
        let h = kinetic_energy_by_hand(&d, x);
        let mut o = [0.0; 1];
        gen_t(x.as_slice().try_into().unwrap(), &mut o);
        let t = tape_t.eval_to_vec(x)[0];
        let t2 = tape_ts.eval_to_vec(x)[0];
        for v in [o[0], t, t2] {
            assert!((v - h).abs() <= 1e-10 * h.abs(), "N={N}: {v} vs hand {h}");
        }
        let mut ph = [0.0; NP];
        momenta_by_hand(&d, x, &mut ph);
        let mut pg = [0.0; NP];
        gen_p(x.as_slice().try_into().unwrap(), &mut pg);
        let pt = tape_p.eval_to_vec(x);
        let scale = ph.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for k in 0..NP {
            assert!((pg[k] - ph[k]).abs() <= 1e-10 * scale);
            assert!((pt[k] - ph[k]).abs() <= 1e-10 * scale);
        }
    }
    let mut work = tape_t.work_buffer();
    let mut out1 = [0.0; 1];
    let t_tape = ns_per_eval(&points, |x| {
        tape_t.eval(x, &mut work, &mut out1);
        out1[0]
    });
    let t_gen = ns_per_eval(&points, |x| {
        let mut o = [0.0; 1];
        gen_t(x.try_into().unwrap(), &mut o);
        o[0]
    });
    let t_hand = ns_per_eval(&points, |x| kinetic_energy_by_hand(&d, x));
    let mut work = tape_p.work_buffer();
    let mut outp = [0.0; NP];
    let p_tape = ns_per_eval(&points, |x| {
        tape_p.eval(x, &mut work, &mut outp);
        outp[NP - 1]
    });
    let p_gen = ns_per_eval(&points, |x| {
        let mut o = [0.0; NP];
        gen_p(x.try_into().unwrap(), &mut o);
        o[NP - 1]
    });
    let p_hand = ns_per_eval(&points, |x| {
        let mut o = [0.0; NP];
        momenta_by_hand(&d, x, &mut o);
        o[NP - 1]
    });
    Row {
        n: N,
        build_ms,
        simplify_ms,
        diff_ms,
        compile_t_ms,
        compile_p_ms,
        codegen_ms,
        dag_t: c.dag_size(&[model.t]),
        dag_ts: c.dag_size(&[ts]),
        dag_p: c.dag_size(&p),
        ops_t: tape_t.op_count(),
        ops_ts: tape_ts.op_count(),
        ops_p: tape_p.op_count(),
        work_t: tape_t.work_len(),
        work_p: tape_p.work_len(),
        runs_t: tape_t.runs(),
        runs_p: tape_p.runs(),
        t_ns: (t_tape, t_gen, t_hand),
        p_ns: (p_tape, p_gen, p_hand),
    }
}

/// Tape evaluation time against the scheduler's window (longer runs vs longer lifetimes).
fn window_table<const N: usize>() {
    let mut c = Context::new();
    let model = FlexModel::build(&mut c, N);
    let inputs = model.inputs();
    let p = model.momenta(&mut c, model.t);
    let points: Vec<Vec<f64>> = (1..=16).map(|s| sample_inputs(N, s)).collect();
    println!("\nScheduling window, N = {N}: ns/eval (work length, runs)\n");
    println!("| window | T | dT/dq' |");
    println!("|---|---|---|");
    for w in [1, 16, 48, 96, 256, 1024, usize::MAX / 4] {
        let mut cells = Vec::new();
        for outs in [vec![model.t], p.clone()] {
            let tape = Tape::compile_with_window(&c, &inputs, &outs, w).unwrap();
            let mut work = tape.work_buffer();
            let mut o = vec![0.0; outs.len()];
            let ns = ns_per_eval(&points, |x| {
                tape.eval(x, &mut work, &mut o);
                o[0]
            });
            cells.push(format!("{ns:.1} ({}, {})", tape.work_len(), tape.runs()));
        }
        println!("| {w} | {} | {} |", cells[0], cells[1]);
    }
}

/// Lagrange's equations M q'' = f: derivation time, operations after CSE (to compare with
/// SymPy's count_ops after cse in BASELINE.md) and ns per evaluation of M and f together.
fn eom_row(n: usize, runs: usize) -> String {
    let mut c = Context::new();
    let model = FlexModel::build(&mut c, n);
    let derive_ms = time_ms_with(
        runs.min(3),
        || c.clone(),
        |mut c2| {
            let p = model.momenta(&mut c2, model.t);
            model.mass_and_forcing(&mut c2, &p)
        },
    );
    let p = model.momenta(&mut c, model.t);
    let (m, f) = model.mass_and_forcing(&mut c, &p);
    let mut inputs = model.inputs();
    inputs.extend(model.eom_parameters(&mut c));
    let outs: Vec<_> = m.iter().chain(&f).copied().collect();
    let t0 = Instant::now();
    let tape = Tape::compile(&c, &inputs, &outs).unwrap();
    let compile_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t0 = Instant::now();
    let src = rust_source(&c, "eom", &inputs, &outs).unwrap();
    let codegen_ms = t0.elapsed().as_secs_f64() * 1e3;
    let points: Vec<Vec<f64>> = (1..=8)
        .map(|s| {
            let mut x = sample_inputs(n, s);
            x.push(9.81);
            x.extend((1..=n).map(|i| 100.0 * i as f64));
            x
        })
        .collect();
    let mut work = tape.work_buffer();
    let mut o = vec![0.0; outs.len()];
    let ns = ns_per_eval(&points, |x| {
        tape.eval(x, &mut work, &mut o);
        o[0]
    });
    format!(
        "| {n} | {} | {derive_ms:.1} | {compile_ms:.1} | {codegen_ms:.1} ({} kB) | {} | {} | {} | {:.1} |",
        6 + n,
        src.len() / 1000,
        c.dag_size(&outs),
        tape.op_count(),
        tape.work_len(),
        ns / 1e3
    )
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    if std::env::args().any(|a| a == "--windows") {
        window_table::<1>();
        window_table::<8>();
        return;
    }
    let runs = if quick { 3 } else { 7 };
    let rows = vec![
        row::<1, 22, 7>(
            runs,
            generated::flex1_kinetic_energy,
            generated::flex1_momenta,
        ),
        row::<2, 24, 8>(
            runs,
            generated::flex2_kinetic_energy,
            generated::flex2_momenta,
        ),
        row::<4, 28, 10>(
            runs,
            generated::flex4_kinetic_energy,
            generated::flex4_momenta,
        ),
        row::<8, 36, 14>(
            runs,
            generated::flex8_kinetic_energy,
            generated::flex8_momenta,
        ),
    ];
    println!("\nLagrange's equations M q'' = f (M upper triangle + f in one tape)\n");
    println!("| N | dof | derive M, f from T (incl. dT/dq'), ms | compile tape, ms | rust_source, ms | DAG nodes | ops after CSE | work | tape us/eval |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for n in MODE_COUNTS {
        println!("{}", eom_row(n, runs));
    }
    println!("\nStages, ms (median of {runs} runs on a fresh context)\n");
    println!("| N | build T | simplify T | dT/dq' (all) | compile T | compile dT/dq' | rust_source both |");
    println!("|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r.n, r.build_ms, r.simplify_ms, r.diff_ms, r.compile_t_ms, r.compile_p_ms, r.codegen_ms
        );
    }
    println!(
        "\nSizes: DAG nodes; tape operations after CSE, work buffer length, runs (dispatches)\n"
    );
    println!("| N | DAG T | DAG simplify(T) | DAG dT/dq' | ops T | ops simplify(T) | ops dT/dq' | work T | work dT/dq' | runs T | runs dT/dq' |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.n,
            r.dag_t,
            r.dag_ts,
            r.dag_p,
            r.ops_t,
            r.ops_ts,
            r.ops_p,
            r.work_t,
            r.work_p,
            r.runs_t,
            r.runs_p
        );
    }
    println!("\nEvaluation, ns per call (best of 25 batches of about 5 ms, 16 input points)\n");
    println!(
        "| N | what | tape | generated Rust | hand-written Rust | tape / hand | generated / hand |"
    );
    println!("|---|---|---|---|---|---|---|");
    for r in &rows {
        for (what, (t, g, h)) in [("T", r.t_ns), ("dT/dq'", r.p_ns)] {
            println!(
                "| {} | {what} | {t:.1} | {g:.1} | {h:.1} | {:.2} | {:.2} |",
                r.n,
                t / h,
                g / h
            );
        }
    }
}
