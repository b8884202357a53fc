//! Tape compiler and Rust code generation: exact values, the optimisations (counted
//! operations), errors, and generated source that rustc compiles and that agrees with the tape.

use hamel_sym::codegen::rust_source;
use hamel_sym::compile::{CompileError, Tape};
use hamel_sym::{to_text, Context, ExprId, Func};

fn xyz(c: &mut Context) -> (ExprId, ExprId, ExprId) {
    (c.symbol("x"), c.symbol("y"), c.symbol("z"))
}

#[test]
fn values_match_the_closed_form() {
    let mut c = Context::new();
    let (x, y, z) = xyz(&mut c);
    // f = x^2 y + sin(x)/y - 3 z^(3/2) + exp(-x) ,  g = (x - y)^-2 + ln(z) cos(x)
    let x2 = c.powi(x, 2);
    let a = c.mul(x2, y);
    let sx = c.sin(x);
    let b = c.div(sx, y);
    let r32 = c.rational(3, 2);
    let z32 = c.pow(z, r32);
    let m3 = c.int(-3);
    let cterm = c.mul(m3, z32);
    let mx = c.neg(x);
    let ex = c.func(Func::Exp, mx);
    let f = c.add_many([a, b, cterm, ex]);
    let d = c.sub(x, y);
    let d2 = c.powi(d, -2);
    let lz = c.func(Func::Ln, z);
    let cx = c.cos(x);
    let lc = c.mul(lz, cx);
    let g = c.add(d2, lc);
    let tape = Tape::compile(&c, &[x, y, z], &[f, g]).unwrap();
    let (xv, yv, zv) = (0.7_f64, -1.3_f64, 2.1_f64);
    let out = tape.eval_to_vec(&[xv, yv, zv]);
    let fe = xv * xv * yv + xv.sin() / yv - 3.0 * zv.powf(1.5) + (-xv).exp();
    let ge = (xv - yv).powi(-2) + zv.ln() * xv.cos();
    assert!(
        (out[0] - fe).abs() < 1e-14 * fe.abs().max(1.0),
        "{} vs {fe}",
        out[0]
    );
    assert!(
        (out[1] - ge).abs() < 1e-14 * ge.abs().max(1.0),
        "{} vs {ge}",
        out[1]
    );
    assert_eq!(tape.num_inputs(), 3);
    assert_eq!(tape.num_outputs(), 2);
}

#[test]
fn integer_powers_are_multiplication_chains() {
    let mut c = Context::new();
    let x = c.symbol("x");
    // x^5 = ((x^2)^2) x: three multiplications
    let x5 = c.powi(x, 5);
    let t = Tape::compile(&c, &[x], &[x5]).unwrap();
    assert_eq!(t.op_count(), 3);
    assert!((t.eval_to_vec(&[1.1])[0] - 1.1f64.powi(5)).abs() < 1e-14);
    // x^-1 is one reciprocal, x^(1/2) one sqrt, x^(3/2) = x sqrt(x) two
    let xm1 = c.powi(x, -1);
    let xh = c.sqrt(x);
    let r32 = c.rational(3, 2);
    let x32 = c.pow(x, r32);
    for (e, n) in [(xm1, 1), (xh, 1), (x32, 2)] {
        assert_eq!(Tape::compile(&c, &[x], &[e]).unwrap().op_count(), n);
    }
    // x^2, x^3, x^4 together share the square: x2, x2*x, x2*x2
    let x2 = c.powi(x, 2);
    let x3 = c.powi(x, 3);
    let x4 = c.powi(x, 4);
    assert_eq!(
        Tape::compile(&c, &[x], &[x2, x3, x4]).unwrap().op_count(),
        3
    );
}

#[test]
fn negative_terms_are_subtracted_and_quotients_are_one_division() {
    let mut c = Context::new();
    let (x, y, z) = xyz(&mut c);
    let d = c.sub(x, y); // x + (-1) y
    assert_eq!(Tape::compile(&c, &[x, y], &[d]).unwrap().op_count(), 1);
    // x*y/z^2 = (x*y)/(z*z): three operations, no reciprocal
    let z2 = c.powi(z, -2);
    let q = c.mul_many([x, y, z2]);
    let t = Tape::compile(&c, &[x, y, z], &[q]).unwrap();
    assert_eq!(t.op_count(), 3);
    assert!((t.eval_to_vec(&[2.0, 3.0, 4.0])[0] - 6.0 / 16.0).abs() < 1e-15);
    // x - 3 y z: a fused multiply-subtract after y*z
    let three = c.int(3);
    let yz3 = c.mul_many([three, y, z]);
    let s = c.sub(x, yz3);
    let t = Tape::compile(&c, &[x, y, z], &[s]).unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(t.eval_to_vec(&[1.0, 2.0, 5.0])[0], 1.0 - 30.0);
}

#[test]
fn products_are_shared_across_outputs() {
    let mut c = Context::new();
    let (x, y, z) = xyz(&mut c);
    let w = c.symbol("w");
    let a = c.mul_many([x, y, z]);
    let b = c.mul_many([x, y, w]);
    let t = Tape::compile(&c, &[x, y, z, w], &[a, b]).unwrap();
    // x*y once, then *z and *w
    assert_eq!(t.op_count(), 3);
    assert_eq!(t.eval_to_vec(&[2.0, 3.0, 5.0, 7.0]), vec![30.0, 42.0]);
    // the same subtree in two outputs is computed once
    let s = c.sin(a);
    let e1 = c.add(s, x);
    let e2 = c.mul(s, y);
    let t = Tape::compile(&c, &[x, y, z, w], &[e1, e2]).unwrap();
    assert_eq!(t.op_count(), 2 + 1 + 2);
}

#[test]
fn liveness_keeps_the_work_buffer_small() {
    // a long sum of products of sines: 200 terms, each live only briefly
    let mut c = Context::new();
    let x = c.symbol("x");
    let mut terms = Vec::new();
    let mut expect = 0.0;
    let xv = 0.3_f64;
    for k in 1..=200 {
        let kc = c.int(k);
        let kx = c.mul(kc, x);
        let s = c.sin(kx);
        let co = c.cos(kx);
        terms.push(c.mul(s, co));
        expect += (k as f64 * xv).sin() * (k as f64 * xv).cos();
    }
    let f = c.add_many(terms);
    let t = Tape::compile(&c, &[x], &[f]).unwrap();
    assert!(t.len() > 700, "{} instructions", t.len());
    // 1 input + 200 constants + registers: without slot reuse one per instruction (> 700);
    // with it, bounded by the scheduler's look-ahead window
    let registers = t.work_len() - 201;
    assert!(
        registers * 4 < t.len(),
        "{registers} registers for {} instructions",
        t.len()
    );
    let v = t.eval_to_vec(&[xv])[0];
    assert!((v - expect).abs() < 1e-12, "{v} vs {expect}");
}

#[test]
fn errors_name_the_problem() {
    let mut c = Context::new();
    let (x, y, _) = xyz(&mut c);
    let m = c.symbol("m");
    let f = c.mul(m, x);
    let e = Tape::compile(&c, &[x], &[y, f]).unwrap_err();
    assert_eq!(
        e,
        CompileError::UnknownSymbol {
            name: "y".into(),
            output: 0
        }
    );
    let e = Tape::compile(&c, &[x, y], &[y, f]).unwrap_err();
    assert_eq!(
        e,
        CompileError::UnknownSymbol {
            name: "m".into(),
            output: 1
        }
    );
    assert!(e.to_string().contains("`m`"), "{e}");
    let e = Tape::compile(&c, &[x, f], &[x]).unwrap_err();
    assert_eq!(e, CompileError::InputNotSymbol { index: 1 });
    let e = Tape::compile(&c, &[x, y, x], &[x]).unwrap_err();
    assert_eq!(
        e,
        CompileError::DuplicateInput {
            name: "x".into(),
            first: 0,
            second: 2
        }
    );
    let u = c.div(x, Context::ZERO);
    let e = Tape::compile(&c, &[x], &[x, u]).unwrap_err();
    assert_eq!(e, CompileError::Undefined { output: 1 });
    let e = rust_source(&c, "not valid", &[x], &[x]).unwrap_err();
    assert!(matches!(e, CompileError::InvalidName { .. }));
    assert!(rust_source(&c, "fn", &[x], &[x]).is_err());
}

#[test]
fn outputs_that_are_inputs_or_constants() {
    let mut c = Context::new();
    let (x, y, _) = xyz(&mut c);
    let h = Context::HALF;
    let t = Tape::compile(&c, &[x, y], &[y, h, x]).unwrap();
    assert!(t.is_empty());
    assert_eq!(t.eval_to_vec(&[1.5, 2.5]), vec![2.5, 0.5, 1.5]);
}

/// A deterministic pseudo-random expression over x, y, z (every operation kind appears).
fn pseudo_random_expr(c: &mut Context, seed: &mut u64, depth: u32) -> ExprId {
    let mut next = || {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 33) as u32
    };
    let r = next();
    if depth == 0 || r % 7 == 0 {
        return match next() % 5 {
            0 => c.symbol("x"),
            1 => c.symbol("y"),
            2 => c.symbol("z"),
            3 => c.rational((next() % 9) as i64 - 4, (next() % 3 + 1) as i64),
            _ => c.float(0.25 + (next() % 100) as f64 / 37.0),
        };
    }
    let a = pseudo_random_expr(c, seed, depth - 1);
    let b = pseudo_random_expr(c, seed, depth - 1);
    match r % 11 {
        0 | 1 => c.add(a, b),
        2 => c.sub(a, b),
        3 | 4 => c.mul(a, b),
        5 => {
            let one = Context::ONE;
            let sq = c.mul(b, b);
            let den = c.add(one, sq);
            c.div(a, den)
        }
        6 => c.powi(a, (r % 5) as i64 - 2),
        7 => c.sin(a),
        8 => c.cos(b),
        9 => {
            let sq = c.mul(a, a);
            let one = Context::ONE;
            let p = c.add(sq, one);
            c.sqrt(p)
        }
        _ => {
            let sq = c.mul(a, a);
            let p = c.add(sq, Context::TWO);
            let l = c.func(Func::Ln, p);
            let e = c.func(Func::Abs, b);
            c.add(l, e)
        }
    }
}

/// The values of `src` (from `rust_source`, a function `name`) at `points`, compiled with rustc
/// and run: `points.len() * n_outputs` values, point by point.
fn run_generated(src: &str, name: &str, points: &[[f64; 3]], n_outputs: usize) -> Vec<f64> {
    let dir = std::env::temp_dir().join(format!("hamel_codegen_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let main = format!(
        "{src}\nfn main() {{\n    let pts: [[f64; 3]; {np}] = {points:?};\n    for p in &pts {{\n        let mut out = [0.0f64; {n_outputs}];\n        {name}(p, &mut out);\n        for v in &out {{ println!(\"{{:e}}\", v); }}\n    }}\n}}\n",
        np = points.len()
    );
    let file = dir.join("gen.rs");
    std::fs::write(&file, &main).unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let exe = dir.join("gen_bin");
    let status = std::process::Command::new(&rustc)
        .args(["--edition", "2021", "-O", "-o"])
        .arg(&exe)
        .arg(&file)
        .status()
        .expect("rustc runs");
    assert!(status.success(), "generated code does not compile:\n{main}");
    let run = std::process::Command::new(&exe).output().unwrap();
    let text = String::from_utf8(run.stdout).unwrap();
    let got: Vec<f64> = text.lines().map(|l| l.parse().unwrap()).collect();
    assert_eq!(got.len(), points.len() * n_outputs);
    let _ = std::fs::remove_dir_all(&dir);
    got
}

/// Generated source compiles with rustc and gives the tape's values.
#[test]
fn generated_rust_compiles_and_agrees_with_the_tape() {
    let mut c = Context::new();
    let (x, y, z) = xyz(&mut c);
    let mut seed = 42;
    let outs: Vec<ExprId> = (0..24)
        .map(|_| pseudo_random_expr(&mut c, &mut seed, 5))
        .collect();
    let inputs = [x, y, z];
    let src = rust_source(&c, "random_exprs", &inputs, &outs).unwrap();
    let tape = Tape::compile(&c, &inputs, &outs).unwrap();
    let points = [[0.3, -0.8, 1.7], [1.9, 0.4, -0.6], [-2.2, 1.1, 0.05]];
    let got = run_generated(&src, "random_exprs", &points, outs.len());
    let mut k = 0;
    let mut compared = 0;
    for p in &points {
        let want = tape.eval_to_vec(p);
        for w in want {
            let g = got[k];
            k += 1;
            if w.is_nan() {
                assert!(g.is_nan());
                continue;
            }
            // same operations in the same order: identical up to the printed digits
            assert!(
                (g - w).abs() <= 1e-15 * w.abs().max(1e-300) || g == w,
                "{g} vs {w}"
            );
            compared += 1;
        }
    }
    assert!(compared > 50);
}

/// `asin acos atan atan2 sinh cosh tanh` through the tape and the generated Rust: the values
/// of `f64`'s own functions at the same points (1e-14 relative: the tape computes `x/3` and
/// `y*z` itself; everything else is one call), NaN outside the domain of `asin`/`acos`.
#[test]
fn inverse_and_hyperbolic_functions_compile() {
    let mut c = Context::new();
    let (x, y, z) = xyz(&mut c);
    let three = c.int(3);
    let x3 = c.div(x, three);
    let yz = c.mul(y, z);
    let mz = c.neg(z);
    let outs = [
        c.func(Func::Asin, x3),
        c.func(Func::Acos, y),
        c.func(Func::Atan, z),
        c.atan2(y, x),
        c.atan2(mz, yz),
        c.func(Func::Sinh, x),
        c.func(Func::Cosh, y),
        c.func(Func::Tanh, yz),
    ];
    let closed = |p: &[f64; 3]| {
        let [x, y, z] = *p;
        [
            (x / 3.0).asin(),
            y.acos(),
            z.atan(),
            y.atan2(x),
            (-z).atan2(y * z),
            x.sinh(),
            y.cosh(),
            (y * z).tanh(),
        ]
    };
    let inputs = [x, y, z];
    let tape = Tape::compile(&c, &inputs, &outs).unwrap();
    let src = rust_source(&c, "inverse_hyperbolic", &inputs, &outs).unwrap();
    // every quadrant of atan2 and a point with |y| > 1 (acos undefined)
    let points = [
        [0.3, -0.8, 1.7],
        [-1.9, 0.4, -0.6],
        [-2.2, -0.1, 0.05],
        [2.5, 1.5, -2.0],
    ];
    let got = run_generated(&src, "inverse_hyperbolic", &points, outs.len());
    for (i, p) in points.iter().enumerate() {
        let want = closed(p);
        let t = tape.eval_to_vec(p);
        let g = &got[i * outs.len()..(i + 1) * outs.len()];
        for k in 0..outs.len() {
            if want[k].is_nan() {
                assert!(t[k].is_nan() && g[k].is_nan(), "output {k} at {p:?}");
                continue;
            }
            let tol = 1e-14 * want[k].abs().max(1.0);
            assert!(
                (t[k] - want[k]).abs() <= tol,
                "tape output {k} at {p:?}: {} vs {}",
                t[k],
                want[k]
            );
            assert!(
                (g[k] - want[k]).abs() <= tol,
                "generated output {k} at {p:?}: {} vs {}",
                g[k],
                want[k]
            );
        }
    }
    assert!(
        closed(&points[3])[1].is_nan(),
        "the last point tests the domain"
    );
}

#[path = "../benches/support/flex_model.rs"]
mod flex_model;

/// The benchmark's checked-in generated code is what `rust_source` gives today.
#[test]
fn generated_benchmark_code_is_current() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches")
        .join("generated")
        .join("flex_kinetic.rs");
    let fresh = flex_model::generated_source();
    if std::env::var_os("HAMEL_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        stored == fresh,
        "{} is stale (the model, the compiler or diff changed): regenerate with \
         HAMEL_BLESS=1 cargo test -p hamel-sym --test compile generated_benchmark_code",
        path.display()
    );
}

/// The symbolic kinetic energy (through `dt`, `diff` and the tape) equals the hand-written
/// one, an independent formulation (body rates from the Euler rates, w x r).
#[test]
fn flex_kinetic_energy_tape_equals_hand_written() {
    use flex_model::*;
    fn check<const N: usize>() {
        let mut c = Context::new();
        let m = FlexModel::build(&mut c, N);
        let p = m.momenta(&mut c, m.t);
        let inputs = m.inputs();
        let tt = Tape::compile(&c, &inputs, &[m.t]).unwrap();
        let tp = Tape::compile(&c, &inputs, &p).unwrap();
        let d = FlexData::<N>::new();
        for seed in 1..6 {
            let x = sample_inputs(N, seed);
            let t_hand = kinetic_energy_by_hand(&d, &x);
            let t_tape = tt.eval_to_vec(&x)[0];
            assert!(
                (t_hand - t_tape).abs() <= 1e-11 * t_hand.abs(),
                "N={N}: T tape {t_tape} vs hand {t_hand}"
            );
            let mut ph = vec![0.0; 6 + N];
            momenta_by_hand(&d, &x, &mut ph);
            let pt = tp.eval_to_vec(&x);
            let scale = ph.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (k, (a, b)) in ph.iter().zip(&pt).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-11 * scale,
                    "N={N} dT/dq'_{k}: tape {b} vs hand {a}"
                );
            }
        }
    }
    check::<1>();
    check::<2>();
    check::<4>();
    check::<8>();
}

/// Lagrange's M and f of the benchmark body agree with the hand-written energies: T is
/// quadratic in q', so M_jk = T(e_j + e_k) - T(e_j) - T(e_k); f = dL/dq - (dp/dq) q' with the
/// partial derivatives by central differences of the hand-written T, p and V.
#[test]
fn flex_equations_of_motion_match_the_hand_written_energies() {
    use flex_model::*;
    const N: usize = 2;
    let nq = 6 + N;
    let mut c = Context::new();
    let model = FlexModel::build(&mut c, N);
    let p = model.momenta(&mut c, model.t);
    let (m_upper, f) = model.mass_and_forcing(&mut c, &p);
    let mut inputs = model.inputs();
    inputs.extend(model.eom_parameters(&mut c));
    let outs: Vec<ExprId> = m_upper.iter().chain(&f).copied().collect();
    let tape = Tape::compile(&c, &inputs, &outs).unwrap();
    let d = FlexData::<N>::new();
    let (g, k) = (9.81, [40.0, 90.0]);
    let potential = |x: &[f64]| {
        let (sth, cth) = x[4].sin_cos();
        let (sph, cph) = x[5].sin_cos();
        let mut v = 0.5 * (k[0] * x[6] * x[6] + k[1] * x[7] * x[7]);
        for pm in 0..P_MASSES {
            let mut r = d.pos[pm];
            for i in 0..N {
                for (rj, phi) in r.iter_mut().zip(&d.modes[i][pm]) {
                    *rj += phi * x[6 + i];
                }
            }
            let z = x[2] - sth * r[0] + sph * cth * r[1] + cph * cth * r[2];
            v -= g * x[2 * nq + pm] * z;
        }
        v
    };
    for seed in 1..4 {
        let x = sample_inputs(N, seed);
        let mut xin = x.clone();
        xin.push(g);
        xin.extend(k);
        let got = tape.eval_to_vec(&xin);
        // mass matrix from the quadratic form
        let t_at = |qd: &[f64]| {
            let mut y = x.clone();
            y[nq..2 * nq].copy_from_slice(qd);
            kinetic_energy_by_hand(&d, &y)
        };
        let mut at = 0;
        let mut mscale = 0.0f64;
        let mut mh = vec![0.0; nq * nq];
        for j in 0..nq {
            for kk in j..nq {
                let mut e = vec![0.0; nq];
                e[j] += 1.0;
                e[kk] += 1.0;
                let ej: Vec<f64> = (0..nq).map(|i| (i == j) as u8 as f64).collect();
                let ek: Vec<f64> = (0..nq).map(|i| (i == kk) as u8 as f64).collect();
                let v = if j == kk {
                    2.0 * t_at(&ej)
                } else {
                    t_at(&e) - t_at(&ej) - t_at(&ek)
                };
                mh[at] = v;
                mscale = mscale.max(v.abs());
                at += 1;
            }
        }
        for (a, (h, s)) in mh[..at].iter().zip(&got[..at]).enumerate() {
            assert!((h - s).abs() <= 1e-10 * mscale, "M entry {a}: {s} vs {h}");
        }
        // forcing by central differences (step 1e-6, truncation ~1e-12 relative)
        let hstep = 1e-6;
        let lag = |y: &[f64]| kinetic_energy_by_hand(&d, y) - potential(y);
        let mut fscale = 0.0f64;
        let mut fh = vec![0.0; nq];
        for j in 0..nq {
            let (mut a, mut b) = (x.clone(), x.clone());
            a[j] += hstep;
            b[j] -= hstep;
            let dl = (lag(&a) - lag(&b)) / (2.0 * hstep);
            let (mut pa, mut pb) = (vec![0.0; nq], vec![0.0; nq]);
            let mut acc = dl;
            for kk in 0..nq {
                let (mut a, mut b) = (x.clone(), x.clone());
                a[kk] += hstep;
                b[kk] -= hstep;
                momenta_by_hand(&d, &a, &mut pa);
                momenta_by_hand(&d, &b, &mut pb);
                acc -= (pa[j] - pb[j]) / (2.0 * hstep) * x[nq + kk];
            }
            fh[j] = acc;
            fscale = fscale.max(acc.abs());
        }
        for j in 0..nq {
            let s = got[at + j];
            assert!(
                (s - fh[j]).abs() <= 1e-6 * fscale,
                "f_{j}: tape {s} vs finite differences {}",
                fh[j]
            );
        }
    }
}

/// Very deep expressions compile and run without recursion problems.
#[test]
fn deep_expressions_compile() {
    let mut c = Context::new();
    let x = c.symbol("x");
    let mut e = x;
    let mut want = 0.4_f64;
    let xv = want;
    for k in 0..20_000 {
        if k % 2 == 0 {
            e = c.sin(e);
            want = want.sin();
        } else {
            let h = Context::HALF;
            let he = c.mul(h, e);
            e = c.add(he, x);
            want = 0.5 * want + xv;
        }
    }
    let t = Tape::compile(&c, &[x], &[e]).unwrap();
    // per pair of levels: sin, and x + 0.5*(...) as one multiply-add (two operations)
    assert_eq!(t.op_count(), 30_000);
    assert_eq!(t.len(), 20_000);
    let got = t.eval_to_vec(&[xv])[0];
    assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    let src = rust_source(&c, "deep", &[x], &[e]).unwrap();
    assert_eq!(src.matches("let v").count(), 20_001);
}

/// One convention for powers of negative numbers (see the `expr` module docs): a negative
/// base with a non-integer exponent is NaN in every numeric path, and the constructors do not
/// fold it to a real root, so simplification and evaluation agree.
#[test]
fn negative_bases_with_fractional_exponents_are_nan_everywhere() {
    let mut c = Context::new();
    let (x, y, z) = xyz(&mut c);
    let third = c.rational(1, 3);
    let two_thirds = c.rational(2, 3);
    let m8 = c.int(-8);
    // constructors: not folded to -2 or 4
    let folded = [c.pow(m8, third), c.pow(m8, two_thirds)];
    for &e in &folded {
        assert!(c.as_number(e).is_none(), "{} was folded", to_text(&c, e));
        assert!(c.eval(e, &|_| None).unwrap().is_nan());
    }
    assert_eq!(hamel_sym::parse(&mut c, "(-8)^(1/3)").unwrap(), folded[0]);
    // the real cube root is written as minus the root of the magnitude
    assert_eq!(hamel_sym::parse(&mut c, "-8^(1/3)").unwrap(), c.int(-2));
    // integer powers and roots of non-negative numbers still fold
    assert_eq!(hamel_sym::parse(&mut c, "(-2)^3").unwrap(), m8);
    let nine_quarters = c.rational(9, 4);
    assert_eq!(
        hamel_sym::parse(&mut c, "(27/8)^(2/3)").unwrap(),
        nine_quarters
    );
    // the same expressions with the base a symbol: tree evaluation and the tape at x = -8
    let three_halves = c.rational(3, 2);
    let roots = [
        c.pow(x, third),
        c.pow(x, two_thirds),
        c.sqrt(x),
        c.pow(x, three_halves),
    ];
    let at = |s| (s == c.symbol_id(x).unwrap()).then_some(-8.0);
    let inputs = [x, y, z];
    let tape = Tape::compile(&c, &inputs, &roots).unwrap();
    let t = tape.eval_to_vec(&[-8.0, 0.0, 0.0]);
    for (k, &e) in roots.iter().enumerate() {
        assert!(
            c.eval(e, &at).unwrap().is_nan(),
            "eval of {}",
            to_text(&c, e)
        );
        assert!(t[k].is_nan(), "tape of {}", to_text(&c, e));
    }
    // and at x = 8 the exact values 2, 4, 2 sqrt(2), 16 sqrt(2) (1e-15 relative)
    let t = tape.eval_to_vec(&[8.0, 0.0, 0.0]);
    let want = [2.0, 4.0, 8f64.sqrt(), 8f64.powf(1.5)];
    for k in 0..4 {
        assert!(
            (t[k] - want[k]).abs() <= 1e-15 * want[k],
            "{k}: {} vs {}",
            t[k],
            want[k]
        );
    }
    // the generated Rust computes the same operations (powf and sqrt of the base)
    let src = rust_source(&c, "roots", &inputs, &roots).unwrap();
    assert!(src.contains(".powf(") && src.contains(".sqrt()"), "{src}");
    let points = [[-8.0, 0.0, 0.0], [8.0, 0.0, 0.0]];
    let got = run_generated(&src, "roots", &points, roots.len());
    assert!(got[..4].iter().all(|v| v.is_nan()), "{got:?}");
    for k in 0..4 {
        assert!(
            (got[4 + k] - want[k]).abs() <= 1e-15 * want[k],
            "{k}: {got:?}"
        );
    }
}
