//! Radau IIA of order 5 (3 stages), implicit and L-stable, for stiff systems.
//!
//! Hairer & Wanner, *Solving Ordinary Differential Equations II*, §IV.8: simplified Newton on
//! the stage increments with the Jacobian frozen at the start of the step, the embedded error
//! estimate of `radau5.f` (filtered through `(I - γ₀ h J)⁻¹`) and the collocation polynomial as
//! dense output. The `3n × 3n` Newton matrix is factored directly with a dense LU (no complex
//! transformation): fine for the small systems of flight mechanics.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the formulas; negated comparisons (`!(x > 0.0)`) deliberately reject NaN.

use super::driver::{Attempt, Method, OdeRhs, Stepper};
use super::{OdeError, OdeOptions, OdeStats};
use crate::linalg::{lu_factor_in_place, lu_solve_factored};

/// Implicit adaptive Radau IIA method of order 5 for stiff systems.
///
/// `solve` uses a forward-difference Jacobian; `solve_with_jacobian` the system's exact one.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Radau5 {
    /// Tolerances and limits.
    pub options: OdeOptions,
}

impl Radau5 {
    /// Radau5 with the given options.
    pub fn new(options: OdeOptions) -> Self {
        Self { options }
    }
}

const S6: f64 = 2.449_489_742_783_178;
const NEWTON_MAXITER: usize = 7;

fn tableau() -> ([f64; 3], [[f64; 3]; 3]) {
    let c = [(4.0 - S6) / 10.0, (4.0 + S6) / 10.0, 1.0];
    let a = [
        [
            (88.0 - 7.0 * S6) / 360.0,
            (296.0 - 169.0 * S6) / 1800.0,
            (-2.0 + 3.0 * S6) / 225.0,
        ],
        [
            (296.0 + 169.0 * S6) / 1800.0,
            (88.0 + 7.0 * S6) / 360.0,
            (-2.0 - 3.0 * S6) / 225.0,
        ],
        [(16.0 - S6) / 36.0, (16.0 + S6) / 36.0, 1.0 / 9.0],
    ];
    (c, a)
}

/// Real eigenvalue of the inverse Radau IIA matrix, `3 + 3^(2/3) - 3^(1/3)`.
fn mu_real() -> f64 {
    3.0 + 3f64.powf(2.0 / 3.0) - 3f64.powf(1.0 / 3.0)
}

/// Lagrange basis on the nodes (0, c1, c2, 1), for k = 1..3 (the node 0 carries value 0).
fn lagrange(c: &[f64; 3], s: f64) -> [f64; 3] {
    let nodes = [0.0, c[0], c[1], c[2]];
    let mut l = [0.0; 3];
    for k in 1..4 {
        let mut v = 1.0;
        for m in 0..4 {
            if m != k {
                v *= (s - nodes[m]) / (nodes[k] - nodes[m]);
            }
        }
        l[k - 1] = v;
    }
    l
}

/// Radau5 work arrays.
pub(crate) struct Radau5Stepper {
    n: usize,
    c: [f64; 3],
    a: [[f64; 3]; 3],
    e: [f64; 3],
    mu: f64,
    jac: Vec<f64>,
    /// A Jacobian is held (possibly from an earlier step).
    jac_valid: bool,
    /// The held Jacobian was evaluated at the current step's start.
    jac_current: bool,
    /// Step size of the held LU factors (NaN: none).
    lu_h: f64,
    big: Vec<f64>,
    piv_big: Vec<usize>,
    small: Vec<f64>,
    piv_small: Vec<usize>,
    z: Vec<f64>,
    dz: Vec<f64>,
    fz: Vec<f64>,
    y: Vec<f64>,
    xw: Vec<f64>,
    fw: Vec<f64>,
    v: Vec<f64>,
    z_prev: Vec<f64>,
    h_prev: f64,
    have_prev: bool,
    n_iter: usize,
    worst: usize,
}

impl Radau5Stepper {
    pub(crate) fn new(n: usize) -> Self {
        let (c, a) = tableau();
        Self {
            n,
            c,
            a,
            e: [
                (-13.0 - 7.0 * S6) / 3.0,
                (-13.0 + 7.0 * S6) / 3.0,
                -1.0 / 3.0,
            ],
            mu: mu_real(),
            jac: vec![0.0; n * n],
            jac_valid: false,
            jac_current: false,
            lu_h: f64::NAN,
            big: vec![0.0; 9 * n * n],
            piv_big: vec![0; 3 * n],
            small: vec![0.0; n * n],
            piv_small: vec![0; n],
            z: vec![0.0; 3 * n],
            dz: vec![0.0; 3 * n],
            fz: vec![0.0; 3 * n],
            y: vec![0.0; n],
            xw: vec![0.0; n],
            fw: vec![0.0; n],
            v: vec![0.0; n],
            z_prev: vec![0.0; 3 * n],
            h_prev: 0.0,
            have_prev: false,
            n_iter: 1,
            worst: 0,
        }
    }

    fn scaled_norm(v: &[f64], scale: impl Fn(usize) -> f64, n: usize) -> f64 {
        let m = v.len();
        if m == 0 {
            return 0.0;
        }
        (v.iter()
            .enumerate()
            .map(|(k, e)| (e / scale(k % n)).powi(2))
            .sum::<f64>()
            / m as f64)
            .sqrt()
    }
}

impl Stepper for Radau5Stepper {
    const ERROR_ORDER: f64 = 3.0;

    fn attempt<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f: &[f64],
        h: f64,
        opts: &OdeOptions,
        x_new: &mut [f64],
        f_new: &mut [f64],
        stats: &mut OdeStats,
    ) -> Result<Attempt, OdeError> {
        let n = self.n;
        let m = 3 * n;
        // Jacobian and LU reuse as in Hairer's radau5: the Jacobian is kept across steps while
        // Newton converges fast, the factors while h is unchanged.
        if !self.jac_valid {
            rhs.jacobian(t, x, f, &mut self.jac, &mut self.xw, &mut self.fw);
            self.jac_valid = true;
            self.jac_current = true;
            self.lu_h = f64::NAN;
            if self.jac.iter().any(|v| !v.is_finite()) {
                self.jac_valid = false;
                return Ok(Attempt::Error(f64::INFINITY));
            }
        }
        if self.lu_h != h {
            // Newton matrix I - h (A ⊗ J) and the error filter I - (h/mu) J.
            for i in 0..3 {
                for j in 0..3 {
                    let ha = h * self.a[i][j];
                    for r in 0..n {
                        for s in 0..n {
                            let d = if i == j && r == s { 1.0 } else { 0.0 };
                            self.big[(i * n + r) * m + j * n + s] = d - ha * self.jac[r * n + s];
                        }
                    }
                }
            }
            for r in 0..n {
                for s in 0..n {
                    let d = if r == s { 1.0 } else { 0.0 };
                    self.small[r * n + s] = d - h / self.mu * self.jac[r * n + s];
                }
            }
            stats.lu_decompositions += 2;
            // Only an exactly zero or non-finite pivot fails (a smaller step is then tried).
            if lu_factor_in_place(&mut self.big, m, &mut self.piv_big, 0.0).is_err()
                || lu_factor_in_place(&mut self.small, n, &mut self.piv_small, 0.0).is_err()
            {
                self.lu_h = f64::NAN;
                return Ok(Attempt::Failed);
            }
            self.lu_h = h;
        }
        // Starting guess: extrapolate the previous collocation polynomial.
        if self.have_prev {
            for i in 0..3 {
                let l = lagrange(&self.c, 1.0 + self.c[i] * h / self.h_prev);
                for r in 0..n {
                    let zp = |k: usize| self.z_prev[k * n + r];
                    self.z[i * n + r] = l[0] * zp(0) + l[1] * zp(1) + l[2] * zp(2) - zp(2);
                }
            }
        } else {
            self.z.iter_mut().for_each(|v| *v = 0.0);
        }
        let scale = |r: usize| opts.atol + opts.rtol * x[r].abs();
        let tol = (10.0 * f64::EPSILON / opts.rtol).max(opts.rtol.sqrt().min(0.03));
        let mut converged = false;
        let mut dw_old: Option<f64> = None;
        let mut rate: Option<f64> = None;
        self.n_iter = NEWTON_MAXITER;
        for k in 0..NEWTON_MAXITER {
            for i in 0..3 {
                for r in 0..n {
                    self.y[r] = x[r] + self.z[i * n + r];
                }
                rhs.eval(t + self.c[i] * h, &self.y, &mut self.fz[i * n..(i + 1) * n]);
            }
            if self.fz.iter().any(|v| !v.is_finite()) {
                return Ok(Attempt::Failed);
            }
            for i in 0..3 {
                for r in 0..n {
                    let mut acc = 0.0;
                    for j in 0..3 {
                        acc += self.a[i][j] * self.fz[j * n + r];
                    }
                    self.dz[i * n + r] = -self.z[i * n + r] + h * acc;
                }
            }
            lu_solve_factored(&self.big, m, &self.piv_big, &mut self.dz);
            for (zi, di) in self.z.iter_mut().zip(&self.dz) {
                *zi += di;
            }
            let dw = Self::scaled_norm(&self.dz, scale, n);
            if let Some(old) = dw_old {
                let r = dw / old;
                rate = Some(r);
                if r >= 1.0 || r.powi((NEWTON_MAXITER - k) as i32) / (1.0 - r) * dw > tol {
                    break;
                }
            }
            if dw == 0.0 || rate.is_some_and(|r| r / (1.0 - r) * dw < tol) {
                converged = true;
                self.n_iter = k + 1;
                break;
            }
            dw_old = Some(dw);
        }
        if !converged {
            if !self.jac_current {
                // Retry with a Jacobian at the current point.
                self.jac_valid = false;
            }
            return Ok(Attempt::Failed);
        }
        for r in 0..n {
            x_new[r] = x[r] + self.z[2 * n + r];
        }
        // Error estimate: (h/mu) (I - (h/mu) J)^-1 (f + (e · Z)/h).
        let ze = |r: usize, z: &[f64]| {
            (self.e[0] * z[r] + self.e[1] * z[n + r] + self.e[2] * z[2 * n + r]) / h
        };
        for r in 0..n {
            self.v[r] = f[r] + ze(r, &self.z);
        }
        lu_solve_factored(&self.small, n, &self.piv_small, &mut self.v);
        self.v.iter_mut().for_each(|e| *e *= h / self.mu);
        let sc = |r: usize| opts.atol + opts.rtol * x[r].abs().max(x_new[r].abs());
        let mut err = Self::scaled_norm(&self.v, sc, n);
        if err > 1.0 {
            for r in 0..n {
                self.y[r] = x[r] + self.v[r];
            }
            rhs.eval(t, &self.y, &mut self.fw);
            for r in 0..n {
                self.v[r] = self.fw[r] + ze(r, &self.z);
            }
            lu_solve_factored(&self.small, n, &self.piv_small, &mut self.v);
            self.v.iter_mut().for_each(|e| *e *= h / self.mu);
            err = Self::scaled_norm(&self.v, sc, n);
        }
        self.worst = (0..n)
            .max_by(|&a, &b| {
                (self.v[a] / sc(a))
                    .abs()
                    .total_cmp(&(self.v[b] / sc(b)).abs())
            })
            .unwrap_or(0);
        rhs.eval(t + h, x_new, f_new);
        Ok(Attempt::Error(err))
    }

    fn accepted(&mut self, h: f64) {
        self.z_prev.copy_from_slice(&self.z);
        self.h_prev = h;
        self.have_prev = true;
        self.jac_current = false;
        if self.n_iter > 2 {
            // Slow Newton convergence: evaluate a new Jacobian for the next step.
            self.jac_valid = false;
        }
    }

    fn prepare_dense<R: OdeRhs>(
        &mut self,
        _rhs: &mut R,
        _t: f64,
        _x: &[f64],
        _f: &[f64],
        _h: f64,
        _x_new: &[f64],
        _f_new: &[f64],
    ) {
    }

    fn dense(&self, theta: f64, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        let l = lagrange(&self.c, theta);
        for r in 0..n {
            out[r] = x[r]
                + l[0] * self.z_prev[r]
                + l[1] * self.z_prev[n + r]
                + l[2] * self.z_prev[2 * n + r];
        }
    }

    fn factor(&self, err: f64) -> f64 {
        let safety =
            0.9 * (2 * NEWTON_MAXITER + 1) as f64 / (2 * NEWTON_MAXITER + self.n_iter) as f64;
        let fac = if err == 0.0 {
            10.0
        } else {
            (safety * err.powf(-0.25)).clamp(0.2, 10.0)
        };
        // Keep h (and so the LU factors) when the proposed growth is small (Hairer's radau5).
        if err <= 1.0 && (1.0..=1.2).contains(&fac) {
            1.0
        } else {
            fac
        }
    }

    fn worst_state(&self) -> usize {
        self.worst
    }
}

impl Method for Radau5 {
    type Stepper = Radau5Stepper;
    const NAME: &'static str = "Radau5";
    fn options(&self) -> &OdeOptions {
        &self.options
    }
    fn stepper(&self, n: usize) -> Radau5Stepper {
        Radau5Stepper::new(n)
    }
}
