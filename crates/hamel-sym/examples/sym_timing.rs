//! Self-check timing of the calculus passes on an N-link planar pendulum chain
//! (`cargo run --release -p hamel-sym --example sym_timing -- 8`).
//!
//! Builds the kinetic energy `T = Σ 1/2 m_i (x_i'^2 + y_i'^2)` with
//! `x_i = Σ_{j≤i} l_j sin(θ_j)`, `y_i = -Σ_{j≤i} l_j cos(θ_j)`, then the Lagrange equations
//! `d/dt ∂L/∂θ'_k − ∂L/∂θ_k` (`L = T − V`, `V = Σ m_i g y_i`) and simplifies them.

use hamel_sym::{Context, DiffCache, ExprId};
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(6);
    if let Some(big) = std::env::args().nth(2).and_then(|s| s.parse().ok()) {
        big_sum(big);
        return;
    }
    let mut c = Context::new();
    let g = c.symbol("g");
    let th: Vec<ExprId> = (0..n).map(|i| c.coordinate(&format!("theta{i}"))).collect();
    let thd: Vec<ExprId> = th.iter().map(|&q| c.dt(q)).collect();
    let l: Vec<ExprId> = (0..n).map(|i| c.symbol(&format!("l{i}"))).collect();
    let m: Vec<ExprId> = (0..n).map(|i| c.symbol(&format!("m{i}"))).collect();
    let t0 = Instant::now();
    let (mut x, mut y) = (Context::ZERO, Context::ZERO);
    let mut t_terms = Vec::new();
    let mut v_terms = Vec::new();
    for i in 0..n {
        let s = c.sin(th[i]);
        let co = c.cos(th[i]);
        let ls = c.mul(l[i], s);
        let lc = c.mul(l[i], co);
        x = c.add(x, ls);
        y = c.sub(y, lc);
        let xd = c.dt(x);
        let yd = c.dt(y);
        let xd2 = c.powi(xd, 2);
        let yd2 = c.powi(yd, 2);
        let v2 = c.add(xd2, yd2);
        t_terms.push(c.mul_many([Context::HALF, m[i], v2]));
        v_terms.push(c.mul_many([m[i], g, y]));
    }
    let t = c.add_many(t_terms);
    let v = c.add_many(v_terms);
    let lag = c.sub(t, v);
    let t_build = t0.elapsed();
    let t1 = Instant::now();
    let te = c.expand(lag);
    let t_expand = t1.elapsed();
    let t2 = Instant::now();
    let mut cache = DiffCache::new();
    let mut eoms = Vec::new();
    for k in 0..n {
        let p = cache.diff(&mut c, te, thd[k]);
        let dp = cache.dt(&mut c, p);
        let q = cache.diff(&mut c, te, th[k]);
        eoms.push(c.sub(dp, q));
    }
    let t_diff = t2.elapsed();
    let t3 = Instant::now();
    let simp: Vec<ExprId> = eoms.iter().map(|&e| c.simplify(e)).collect();
    let t_simp = t3.elapsed();
    let t4 = Instant::now();
    let mass: Vec<ExprId> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| {
            let thdd = c.dt(thd[j]);
            c.coefficient(simp[i], thdd, 1)
        })
        .collect();
    let t_coeff = t4.elapsed();
    let t6 = Instant::now();
    let qdd: Vec<ExprId> = thd.iter().map(|&v| c.dt(v)).collect();
    let rows: Vec<_> = simp
        .iter()
        .map(|&e| c.linear_coefficients(e, &qdd).expect("linear in q''"))
        .collect();
    for (i, (row, _)) in rows.iter().enumerate() {
        for (j, &mij) in row.iter().enumerate() {
            assert!(c.equivalent(mij, mass[i * n + j]), "M[{i}][{j}]");
        }
    }
    println!(
        "mass matrix by linear_coefficients (one pass per row, checked): {:?}",
        t6.elapsed()
    );
    if std::env::var("SHOW").is_ok() {
        for &e in &simp {
            println!("{}", hamel_sym::testing::show(&c, e));
        }
    }
    let t5 = Instant::now();
    let ex = c.expand_many(&simp);
    println!(
        "expand of the simplified equations: {:?} ({} terms)",
        t5.elapsed(),
        ex.iter().map(|&e| c.terms(e).len()).sum::<usize>()
    );
    let terms_l: usize = c.terms(te).len();
    let size: usize = c.dag_size(&simp);
    println!(
        "N = {n}: build {t_build:?}, expand L ({terms_l} terms) {t_expand:?}, \
         {n} Lagrange equations {t_diff:?}, simplify {t_simp:?} (DAG {size}), \
         mass matrix by coefficient {t_coeff:?} ({} entries); arena {} nodes",
        mass.len(),
        c.len()
    );
}

/// Linear-time check on a big flat sum: `Σ_{i<n} c_i (x + y_i)`, expanded, differentiated,
/// substituted, evaluated.
fn big_sum(n: usize) {
    let mut c = Context::new();
    let x = c.symbol("x");
    let t0 = Instant::now();
    let terms: Vec<ExprId> = (0..n)
        .map(|i| {
            let ci = c.symbol(&format!("c{i}"));
            let yi = c.symbol(&format!("y{i}"));
            let s = c.add(x, yi);
            c.mul(ci, s)
        })
        .collect();
    let e = c.add_many(terms);
    let t_build = t0.elapsed();
    let t1 = Instant::now();
    let ex = c.expand(e);
    let t_expand = t1.elapsed();
    let t2 = Instant::now();
    let d = c.diff(ex, x);
    let t_diff = t2.elapsed();
    let t3 = Instant::now();
    let z = c.symbol("z");
    let s = c.subs(ex, &[(x, z)]);
    let t_subs = t3.elapsed();
    let t4 = Instant::now();
    let v = c.eval(s, &|_| Some(1.0)).unwrap();
    let t_eval = t4.elapsed();
    println!(
        "big sum n = {n}: build {t_build:?}, expand to {} terms {t_expand:?}, d/dx ({} terms) {t_diff:?}, subs {t_subs:?}, eval {t_eval:?} (= {v})",
        c.terms(ex).len(),
        c.terms(d).len()
    );
}
