//! Characteristic values of Mathieu's equation `y'' + (a − 2q cos 2z) y = 0` — a published
//! reference routine (the Abramowitz & Stegun / SciPy convention), used to draw and to check
//! the transition curves that the general Floquet machinery traces.
//!
//! For each `q` the periodic solutions (period π or 2π) exist only at the characteristic
//! values `a_r(q)` (even solutions `ce_r`) and `b_r(q)` (odd solutions `se_r`), the transition
//! curves of the Ince–Strutt chart between stable and unstable regions. Substituting the
//! Fourier series of `ce_r`, `se_r` gives three-term recurrences for the coefficients
//! (Abramowitz & Stegun 1964, eqs. 20.2.5–20.2.11; DLMF §28.4), i.e. the eigenvalue problem of
//! a symmetric tridiagonal matrix, one for each of the four classes:
//!
//! | class | solution | diagonal | off-diagonal |
//! |---|---|---|---|
//! | `a_{2n}` | `ce_{2n}`, period π, Σ A_{2k} cos 2kz | 0, 4, 16, … | √2·q, q, q, … |
//! | `a_{2n+1}` | `ce_{2n+1}`, period 2π, Σ A_{2k+1} cos (2k+1)z | 1 + q, 9, 25, … | q, q, … |
//! | `b_{2n+1}` | `se_{2n+1}`, period 2π, Σ B_{2k+1} sin (2k+1)z | 1 − q, 9, 25, … | q, q, … |
//! | `b_{2n+2}` | `se_{2n+2}`, period π, Σ B_{2k+2} sin (2k+2)z | 4, 16, 36, … | q, q, … |
//!
//! The eigenvalues come from Sturm-sequence bisection (to the last bit); the truncation grows
//! with the order and with `|q|` and is checked by doubling it. Negative `q` follows from
//! `a_{2n}(−q) = a_{2n}(q)`, `a_{2n+1}(−q) = b_{2n+1}(q)`, `b_{2n+2}(−q) = b_{2n+2}(q)`,
//! which the recurrences reproduce by themselves.

/// Which characteristic value: `A(r)` is `a_r(q)` (r ≥ 0), `B(r)` is `b_r(q)` (r ≥ 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Characteristic {
    /// `a_r(q)`: the even periodic solution `ce_r`.
    A(usize),
    /// `b_r(q)`: the odd periodic solution `se_r` (r ≥ 1).
    B(usize),
}

impl Characteristic {
    /// `a0`, `b1`, … as in the tables.
    pub fn name(self) -> String {
        match self {
            Characteristic::A(r) => format!("a{r}"),
            Characteristic::B(r) => format!("b{r}"),
        }
    }

    /// The order `r`.
    pub fn order(self) -> usize {
        match self {
            Characteristic::A(r) | Characteristic::B(r) => r,
        }
    }
}

/// Errors of [`characteristic_value`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MathieuError {
    #[error("b_0 does not exist: the odd characteristic values start at b_1")]
    NoB0,
    #[error("q = {0} must be finite")]
    BadQ(f64),
}

/// Ascending eigenvalues of the symmetric tridiagonal matrix with diagonal `d` and
/// off-diagonal `e` (`e.len() == d.len() − 1`), the `k`-th (0-based) only, by Sturm-sequence
/// bisection to the resolution of f64.
pub fn tridiagonal_eigenvalue(d: &[f64], e: &[f64], k: usize) -> f64 {
    let n = d.len();
    assert!(e.len() + 1 == n && k < n, "tridiagonal sizes");
    // number of eigenvalues below x (Sturm count of the LDLᵀ pivots)
    let count_below = |x: f64| {
        let mut c = 0;
        let mut p = d[0] - x;
        if p < 0.0 {
            c += 1;
        }
        for i in 1..n {
            let pp = if p == 0.0 { f64::MIN_POSITIVE } else { p };
            p = d[i] - x - e[i - 1] * e[i - 1] / pp;
            if p < 0.0 {
                c += 1;
            }
        }
        c
    };
    // Gershgorin bounds
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = if i > 0 { e[i - 1].abs() } else { 0.0 } + if i + 1 < n { e[i].abs() } else { 0.0 };
        lo = lo.min(d[i] - r);
        hi = hi.max(d[i] + r);
    }
    let (mut a, mut b) = (lo - 1.0, hi + 1.0);
    for _ in 0..2000 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if count_below(m) > k {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

fn matrix(which: Characteristic, q: f64, m: usize) -> (Vec<f64>, Vec<f64>, usize) {
    match which {
        Characteristic::A(r) if r % 2 == 0 => {
            let d = (0..m).map(|k| (4 * k * k) as f64).collect();
            let e = (0..m - 1)
                .map(|k| {
                    if k == 0 {
                        std::f64::consts::SQRT_2 * q
                    } else {
                        q
                    }
                })
                .collect();
            (d, e, r / 2)
        }
        Characteristic::A(r) | Characteristic::B(r) if r % 2 == 1 => {
            let s = if matches!(which, Characteristic::A(_)) {
                1.0
            } else {
                -1.0
            };
            let d = (0..m)
                .map(|k| ((2 * k + 1) * (2 * k + 1)) as f64 + if k == 0 { s * q } else { 0.0 })
                .collect();
            (d, vec![q; m - 1], r / 2)
        }
        Characteristic::A(r) | Characteristic::B(r) => {
            // b_{2n+2} (r even; r = 0 is rejected by the caller)
            let d = (1..=m).map(|k| (4 * k * k) as f64).collect();
            (d, vec![q; m - 1], r / 2 - 1)
        }
    }
}

/// The characteristic value `a_r(q)` or `b_r(q)` of `y'' + (a − 2q cos 2z) y = 0`
/// (Abramowitz & Stegun 1964, ch. 20; `scipy.special.mathieu_a`/`mathieu_b`), accurate to
/// about 1e-13 relative for |q| up to a few hundred.
pub fn characteristic_value(which: Characteristic, q: f64) -> Result<f64, MathieuError> {
    if which == Characteristic::B(0) {
        return Err(MathieuError::NoB0);
    }
    if !q.is_finite() {
        return Err(MathieuError::BadQ(q));
    }
    // the coefficients decay once (2k)² ≫ |q|: start well beyond both the order and √|q|
    let mut m = which.order() / 2 + 20 + (4.0 * q.abs().sqrt()) as usize;
    let mut prev = f64::NAN;
    loop {
        let (d, e, k) = matrix(which, q, m);
        let v = tridiagonal_eigenvalue(&d, &e, k);
        if (v - prev).abs() <= 1e-14 * v.abs().max(1.0) || m > 4000 {
            return Ok(v);
        }
        prev = v;
        m *= 2;
    }
}

/// `a_r(q)`.
pub fn mathieu_a(r: usize, q: f64) -> Result<f64, MathieuError> {
    characteristic_value(Characteristic::A(r), q)
}

/// `b_r(q)` (r ≥ 1).
pub fn mathieu_b(r: usize, q: f64) -> Result<f64, MathieuError> {
    characteristic_value(Characteristic::B(r), q)
}

/// The transition curve `a_r(q)` or `b_r(q)` at each of `qs`.
pub fn transition_curve(which: Characteristic, qs: &[f64]) -> Result<Vec<f64>, MathieuError> {
    qs.iter().map(|&q| characteristic_value(which, q)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At q = 0 the characteristic values are r² (A&S 20.2.25).
    #[test]
    fn q_zero_gives_squares() {
        for r in 0..8 {
            assert_eq!(mathieu_a(r, 0.0).unwrap(), (r * r) as f64);
            if r > 0 {
                assert_eq!(mathieu_b(r, 0.0).unwrap(), (r * r) as f64);
            }
        }
    }

    /// Small-q series (A&S 20.2.25): a0 = −q²/2 + 7q⁴/128, a1 = 1 + q − q²/8 − q³/64,
    /// b1 = 1 − q − q²/8 + q³/64, b2 = 4 − q²/12, a2 = 4 + 5q²/12; at q = 0.01 the next terms are
    /// below 1e-10.
    #[test]
    fn small_q_series() {
        let q: f64 = 0.01;
        let cases = [
            (mathieu_a(0, q), -q * q / 2.0 + 7.0 * q.powi(4) / 128.0),
            (mathieu_a(1, q), 1.0 + q - q * q / 8.0 - q.powi(3) / 64.0),
            (mathieu_b(1, q), 1.0 - q - q * q / 8.0 + q.powi(3) / 64.0),
            (
                mathieu_b(2, q),
                4.0 - q * q / 12.0 + 5.0 * q.powi(4) / 13824.0,
            ),
            (
                mathieu_a(2, q),
                4.0 + 5.0 * q * q / 12.0 - 763.0 * q.powi(4) / 13824.0,
            ),
        ];
        for (i, (v, s)) in cases.into_iter().enumerate() {
            let v = v.unwrap();
            assert!((v - s).abs() < 1e-10, "case {i}: {v} vs series {s}");
        }
    }

    #[test]
    fn symmetry_in_q_and_errors() {
        for q in [0.5, 3.0, 12.0] {
            let a1m = mathieu_a(1, -q).unwrap();
            let b1 = mathieu_b(1, q).unwrap();
            assert!((a1m - b1).abs() < 1e-11 * b1.abs().max(1.0), "{a1m} {b1}");
            let a0m = mathieu_a(0, -q).unwrap();
            assert!((a0m - mathieu_a(0, q).unwrap()).abs() < 1e-11 * q);
        }
        assert_eq!(mathieu_b(0, 1.0), Err(MathieuError::NoB0));
        assert!(mathieu_a(0, f64::NAN).is_err());
        // ordering a0 < b1 < a1 < b2 < a2 for q > 0 (A&S 20.2.23)
        let q = 2.0;
        let v = [
            mathieu_a(0, q).unwrap(),
            mathieu_b(1, q).unwrap(),
            mathieu_a(1, q).unwrap(),
            mathieu_b(2, q).unwrap(),
            mathieu_a(2, q).unwrap(),
        ];
        assert!(v.windows(2).all(|w| w[0] < w[1]), "{v:?}");
    }
}
