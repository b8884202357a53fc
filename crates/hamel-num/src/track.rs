//! Mode tracking across the steps of a sweep.
//!
//! Modes at step `k+1` are matched to those at step `k` by maximising, over all one-to-one
//! assignments (Hungarian algorithm, O(n³)), the sum of the scores
//!
//! `s_ij = MAC(φ_i, ψ_j) − w · |λ_i − μ_j| / max(|λ_i|, |μ_j|, 1)`
//!
//! where `MAC(φ, ψ) = |φᴴψ|² / ((φᴴφ)(ψᴴψ))` is the modal assurance criterion and `w`
//! ([`TrackOptions::eigenvalue_weight`]) weighs the relative eigenvalue jump. The eigenvalue term
//! separates the two members of a conjugate pair, whose shapes can have MAC ≈ 1.

use crate::linalg::Complex;
use serde::{Deserialize, Serialize};

/// Settings of mode tracking.
///
/// | setting | type | default | meaning |
/// |---|---|---|---|
/// | `eigenvalue_weight` | `f64` | `1.0` | weight `w` of the relative eigenvalue distance in the score |
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackOptions {
    pub eigenvalue_weight: f64,
}

impl Default for TrackOptions {
    fn default() -> Self {
        Self {
            eigenvalue_weight: 1.0,
        }
    }
}

/// Modal assurance criterion of two complex vectors, in [0, 1] (0 if either is zero).
#[track_caller]
pub fn mac(a: &[Complex], b: &[Complex]) -> f64 {
    assert_eq!(a.len(), b.len(), "mac: vector lengths");
    let (mut re, mut im, mut na, mut nb) = (0.0, 0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        // conj(x) * y
        re += x.re * y.re + x.im * y.im;
        im += x.re * y.im - x.im * y.re;
        na += x.re * x.re + x.im * x.im;
        nb += y.re * y.re + y.im * y.im;
    }
    if na == 0.0 || nb == 0.0 {
        return 0.0;
    }
    (re * re + im * im) / (na * nb)
}

/// Maximum-weight perfect assignment of the square `n × n` row-major `weights`:
/// returns `col[i]`, the column given to row `i`. Hungarian algorithm with potentials.
#[track_caller]
pub fn max_weight_assignment(weights: &[f64], n: usize) -> Vec<usize> {
    assert_eq!(weights.len(), n * n, "assignment: weight matrix length");
    if n == 0 {
        return vec![];
    }
    let wmax = weights.iter().fold(f64::NEG_INFINITY, |m, &w| m.max(w));
    // cost to minimise, 1-based (row 0 / column 0 are sentinels)
    let cost = |i: usize, j: usize| wmax - weights[(i - 1) * n + (j - 1)];
    let inf = f64::INFINITY;
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; n + 1];
    let mut p = vec![0usize; n + 1];
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![inf; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0usize;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost(i0, j) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut col = vec![0usize; n];
    for j in 1..=n {
        col[p[j] - 1] = j - 1;
    }
    col
}

/// Match the modes of the next step to the previous one: returns `perm` such that next mode
/// `perm[i]` continues previous mode `i`. `prev_*` and `next_*` hold `n` eigenvalues and shapes.
#[track_caller]
pub fn match_modes(
    prev_values: &[Complex],
    prev_shapes: &[Vec<Complex>],
    next_values: &[Complex],
    next_shapes: &[Vec<Complex>],
    opts: &TrackOptions,
) -> Vec<usize> {
    let n = prev_values.len();
    assert!(
        prev_shapes.len() == n && next_values.len() == n && next_shapes.len() == n,
        "match_modes: sizes"
    );
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (prev_values[i], next_values[j]);
            let d = Complex::new(a.re - b.re, a.im - b.im).abs() / a.abs().max(b.abs()).max(1.0);
            w[i * n + j] = mac(&prev_shapes[i], &next_shapes[j]) - opts.eigenvalue_weight * d;
        }
    }
    max_weight_assignment(&w, n)
}
