//! Dense kernels: LU, faer eigen wrapper (residual identities), Hessenberg–QR against faer.

// index loops mirror the matrix formulas being checked
#![allow(clippy::needless_range_loop)]

use faer::{c64, Par};
use hamel_num::linalg::{
    eigen, eigenvalues, lu_determinant, lu_factor_in_place, lu_solve_factored, solve, HessenbergQr,
    LinalgError, Lu,
};
use hamel_num::track::max_weight_assignment;
use proptest::prelude::*;

fn norm1(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).sum::<f64>().max(1e-300)
}

#[test]
fn lu_solves_and_reports_singular_column() {
    let a = [4.0, 1.0, 2.0, 1.0, 3.0, 0.5, 2.0, 0.5, 5.0];
    let x = [1.0, -2.0, 3.0];
    let b: Vec<f64> = (0..3)
        .map(|i| (0..3).map(|j| a[i * 3 + j] * x[j]).sum())
        .collect();
    let s = solve(&a, &b).unwrap();
    for i in 0..3 {
        assert!((s[i] - x[i]).abs() < 1e-14, "{s:?}");
    }
    // column 2 = column 0 + column 1
    let sing = [1.0, 2.0, 3.0, 4.0, 5.0, 9.0, 7.0, 8.0, 15.0];
    match Lu::with_size(3).factor(&sing) {
        Err(LinalgError::Singular { column, .. }) => assert_eq!(column, 2),
        other => panic!("expected singular, got {other:?}"),
    }
    let nan = [1.0, f64::NAN, 0.0, 1.0];
    assert!(matches!(
        Lu::with_size(2).factor(&nan),
        Err(LinalgError::NonFinite { row: 0, col: 1, .. })
    ));
}

/// The in-place kernel (used by Radau5 on its own arrays): a zero leading pivot forces a row
/// swap; the determinant by hand is 0·(2−(−1)) − 2·(2−4) + 1·(−1−4) = −1.
#[test]
fn lu_kernel_pivots_solves_and_gives_the_determinant() {
    let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 1.0, 4.0, -1.0, 2.0];
    let x = [1.0, 2.0, 3.0];
    let mut b: Vec<f64> = (0..3)
        .map(|i| (0..3).map(|j| a0[i * 3 + j] * x[j]).sum())
        .collect();
    let mut a = a0;
    let mut piv = [0usize; 3];
    lu_factor_in_place(&mut a, 3, &mut piv, 0.0).unwrap();
    assert!((lu_determinant(&a, 3, &piv) - -1.0).abs() < 1e-14);
    lu_solve_factored(&a, 3, &piv, &mut b);
    for i in 0..3 {
        assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
    }
    let mut lu = Lu::with_size(3);
    lu.factor(&a0).unwrap();
    assert!((lu.determinant() - -1.0).abs() < 1e-14);
    // exactly singular: only the zero pivot fails with tolerance 0
    let mut s = [1.0, 2.0, 2.0, 4.0];
    assert!(matches!(
        lu_factor_in_place(&mut s, 2, &mut piv, 0.0),
        Err(LinalgError::Singular { column: 1, .. })
    ));
    let mut inf = [f64::INFINITY, 1.0, 1.0, 1.0];
    assert!(matches!(
        lu_factor_in_place(&mut inf, 2, &mut piv, 0.0),
        Err(LinalgError::NonFinite { row: 0, col: 0, .. })
    ));
}

/// Match two eigenvalue lists (minimum total distance) and return the largest distance.
fn max_matched_distance(a: &[c64], b: &[c64]) -> f64 {
    let n = a.len();
    let w: Vec<f64> = (0..n * n).map(|k| -(a[k / n] - b[k % n]).norm()).collect();
    let col = max_weight_assignment(&w, n);
    (0..n)
        .map(|i| (a[i] - b[col[i]]).norm())
        .fold(0.0, f64::max)
}

#[test]
fn hqr_on_known_spectra() {
    // companion matrix of (λ−1)(λ−2)(λ²+1) = λ⁴ − 3λ³ + 3λ² − 3λ + 2
    let comp = [
        3.0, -3.0, 3.0, -2.0, //
        1.0, 0.0, 0.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0,
    ];
    let mut qr = HessenbergQr::new(4);
    let (mut re, mut im) = ([0.0; 4], [0.0; 4]);
    qr.eigenvalues(&comp, &mut re, &mut im).unwrap();
    let got: Vec<c64> = (0..4).map(|k| c64::new(re[k], im[k])).collect();
    let want = [
        c64::new(1.0, 0.0),
        c64::new(2.0, 0.0),
        c64::new(0.0, 1.0),
        c64::new(0.0, -1.0),
    ];
    assert!(max_matched_distance(&got, &want) < 1e-12, "{got:?}");
    // upper triangular: eigenvalues are the diagonal
    let tri = [1.0, 5.0, -3.0, 0.0, -2.0, 7.0, 0.0, 0.0, 0.5];
    let mut qr3 = HessenbergQr::new(3);
    let (mut re, mut im) = ([0.0; 3], [0.0; 3]);
    qr3.eigenvalues(&tri, &mut re, &mut im).unwrap();
    let got: Vec<c64> = (0..3).map(|k| c64::new(re[k], im[k])).collect();
    let want = [c64::new(1.0, 0.0), c64::new(-2.0, 0.0), c64::new(0.5, 0.0)];
    assert!(max_matched_distance(&got, &want) < 1e-14, "{got:?}");
    // non-finite input is an error, not a panic
    let mut bad = tri;
    bad[4] = f64::INFINITY;
    assert!(matches!(
        qr3.eigenvalues(&bad, &mut re, &mut im),
        Err(LinalgError::NonFinite { row: 1, col: 1, .. })
    ));
}

fn matrix(max_n: usize) -> impl Strategy<Value = (usize, Vec<f64>)> {
    (1..=max_n).prop_flat_map(|n| (Just(n), prop::collection::vec(-10.0f64..10.0, n * n)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// A·V ≈ V·Λ column by column, ‖A v − λ v‖ ≤ 100 n ε ‖A‖₁ ‖v‖ (backward-stable residual).
    #[test]
    fn faer_eigen_residual((n, a) in matrix(8)) {
        let e = eigen(&a, n, Par::Seq).unwrap();
        let an = norm1(&a);
        for (l, v) in e.values.iter().zip(&e.vectors) {
            let vn: f64 = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            for i in 0..n {
                let mut r = -*l * v[i];
                for j in 0..n {
                    r += v[j] * a[i * n + j];
                }
                prop_assert!(r.norm() <= 100.0 * n as f64 * f64::EPSILON * an * vn,
                    "residual {} at n = {n}", r.norm());
            }
        }
    }

    /// Hessenberg–QR eigenvalues agree with faer's and satisfy Σλ = tr A.
    #[test]
    fn hqr_matches_faer((n, a) in matrix(8)) {
        let mut qr = HessenbergQr::new(n);
        let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
        qr.eigenvalues(&a, &mut re, &mut im).unwrap();
        let ours: Vec<c64> = (0..n).map(|k| c64::new(re[k], im[k])).collect();
        let theirs = eigenvalues(&a, n, Par::Seq).unwrap();
        let an = norm1(&a);
        // eigenvalues of random matrices can be ill-conditioned near defective cases:
        // the sqrt(ε)-level tolerance covers a double root, anything worse would be a bug
        let d = max_matched_distance(&ours, &theirs);
        prop_assert!(d <= 1e-6 * an, "n = {n}: max distance {d}, ours {ours:?}, faer {theirs:?}");
        let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
        let sum: f64 = re.iter().sum();
        let isum: f64 = im.iter().sum();
        prop_assert!((tr - sum).abs() <= 1e-12 * n as f64 * an);
        prop_assert!(isum.abs() <= 1e-12 * n as f64 * an);
    }
}

#[test]
fn generalized_eigenvalues_of_a_mass_stiffness_pair() {
    // K v = λ M v for the 2-mass chain (wall –k– m –k– m): λ = ω² = (k/m)(3 ∓ √5)/2
    let (m, k) = (2.0, 3.0);
    let kk = [2.0 * k, -k, -k, k];
    let mm = [m, 0.0, 0.0, m];
    let mut l = hamel_num::linalg::generalized_eigenvalues(&kk, &mm, 2).unwrap();
    l.sort_by(|a, b| a.re.total_cmp(&b.re));
    let s5 = 5.0f64.sqrt();
    let want = [k / m * (3.0 - s5) / 2.0, k / m * (3.0 + s5) / 2.0];
    for (g, w) in l.iter().zip(want) {
        assert!((g.re - w).abs() < 1e-12 * w && g.im.abs() < 1e-12, "{l:?}");
    }
}

fn sparse_integer_matrix(max_n: usize) -> impl Strategy<Value = (usize, Vec<f64>)> {
    // entries −2..=2, zero with probability ≈ 0.7
    let entry = (0u8..10, -2i32..=2).prop_map(|(z, v)| if z < 6 { 0.0 } else { v as f64 });
    (1..=max_n).prop_flat_map(move |n| (Just(n), prop::collection::vec(entry.clone(), n * n)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// Degenerate structure (mostly zeros, small integers: Jordan blocks, zero blocks, exact
    /// multiple roots) must not break the QR iteration: finite output and Σλ = tr A.
    #[test]
    fn hqr_on_sparse_integer_matrices((n, a) in sparse_integer_matrix(7)) {
        let mut qr = HessenbergQr::new(n);
        let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
        qr.eigenvalues(&a, &mut re, &mut im).unwrap();
        prop_assert!(re.iter().chain(&im).all(|v| v.is_finite()), "{re:?} {im:?}");
        let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
        let sum: f64 = re.iter().sum();
        prop_assert!((tr - sum).abs() <= 1e-9 * (1.0 + norm1(&a)), "trace {tr} vs {sum}");
    }
}
