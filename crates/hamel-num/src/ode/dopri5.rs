//! Dormand–Prince 5(4) with Shampine's 4th-order dense output.
//!
//! Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19–26; dense output from Shampine,
//! Math. Comp. 46 (1986) 135–150 (the same coefficients as SciPy's `RK45`).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the formulas; negated comparisons (`!(x > 0.0)`) deliberately reject NaN.

use super::driver::{error_norm, Attempt, Method, OdeRhs, Stepper};
use super::{OdeError, OdeOptions, OdeStats};

/// Explicit adaptive Runge–Kutta method of order 5 with a 4th-order error estimate (DOPRI5).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dopri5 {
    /// Tolerances and limits.
    pub options: OdeOptions,
}

impl Dopri5 {
    /// DOPRI5 with the given options.
    pub fn new(options: OdeOptions) -> Self {
        Self { options }
    }
}

const C: [f64; 6] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0];
const A: [[f64; 5]; 6] = [
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ],
];
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
const E: [f64; 7] = [
    -71.0 / 57600.0,
    0.0,
    71.0 / 16695.0,
    -71.0 / 1920.0,
    17253.0 / 339200.0,
    -22.0 / 525.0,
    1.0 / 40.0,
];
/// Dense-output polynomial coefficients (stage j, power r+1 of theta).
const P: [[f64; 4]; 7] = [
    [
        1.0,
        -8048581381.0 / 2820520608.0,
        8663915743.0 / 2820520608.0,
        -12715105075.0 / 11282082432.0,
    ],
    [0.0, 0.0, 0.0, 0.0],
    [
        0.0,
        131558114200.0 / 32700410799.0,
        -68118460800.0 / 10900136933.0,
        87487479700.0 / 32700410799.0,
    ],
    [
        0.0,
        -1754552775.0 / 470086768.0,
        14199869525.0 / 1410260304.0,
        -10690763975.0 / 1880347072.0,
    ],
    [
        0.0,
        127303824393.0 / 49829197408.0,
        -318862633887.0 / 49829197408.0,
        701980252875.0 / 199316789632.0,
    ],
    [
        0.0,
        -282668133.0 / 205662961.0,
        2019193451.0 / 616988883.0,
        -1453857185.0 / 822651844.0,
    ],
    [
        0.0,
        40617522.0 / 29380423.0,
        -110615467.0 / 29380423.0,
        69997945.0 / 29380423.0,
    ],
];

/// DOPRI5 work arrays.
pub(crate) struct Dopri5Stepper {
    n: usize,
    k: Vec<f64>,
    y: Vec<f64>,
    q: Vec<f64>,
    h: f64,
    worst: usize,
}

impl Dopri5Stepper {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            k: vec![0.0; 7 * n],
            y: vec![0.0; n],
            q: vec![0.0; 4 * n],
            h: 0.0,
            worst: 0,
        }
    }
}

impl Stepper for Dopri5Stepper {
    const ERROR_ORDER: f64 = 4.0;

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
        _stats: &mut OdeStats,
    ) -> Result<Attempt, OdeError> {
        let n = self.n;
        self.k[..n].copy_from_slice(f);
        for s in 1..6 {
            let (done, rest) = self.k.split_at_mut(s * n);
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += A[s][j] * done[j * n + i];
                }
                self.y[i] = x[i] + h * acc;
            }
            rhs.eval(t + C[s] * h, &self.y, &mut rest[..n]);
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..6 {
                acc += B[j] * self.k[j * n + i];
            }
            x_new[i] = x[i] + h * acc;
        }
        rhs.eval(t + h, x_new, f_new);
        self.k[6 * n..7 * n].copy_from_slice(f_new);
        let k = &self.k;
        let (err, worst) = error_norm(
            |i| {
                let mut acc = 0.0;
                for j in 0..7 {
                    acc += E[j] * k[j * n + i];
                }
                h * acc
            },
            x,
            x_new,
            opts,
        );
        self.worst = worst;
        Ok(Attempt::Error(err))
    }

    fn prepare_dense<R: OdeRhs>(
        &mut self,
        _rhs: &mut R,
        _t: f64,
        _x: &[f64],
        _f: &[f64],
        h: f64,
        _x_new: &[f64],
        _f_new: &[f64],
    ) {
        let n = self.n;
        self.h = h;
        for r in 0..4 {
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..7 {
                    acc += self.k[j * n + i] * P[j][r];
                }
                self.q[r * n + i] = acc;
            }
        }
    }

    fn dense(&self, theta: f64, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut y = 0.0;
            for r in (0..4).rev() {
                y = (y + self.q[r * n + i]) * theta;
            }
            out[i] = x[i] + self.h * y;
        }
    }

    fn worst_state(&self) -> usize {
        self.worst
    }
}

impl Method for Dopri5 {
    type Stepper = Dopri5Stepper;
    const NAME: &'static str = "DOPRI5";
    fn options(&self) -> &OdeOptions {
        &self.options
    }
    fn stepper(&self, n: usize) -> Dopri5Stepper {
        Dopri5Stepper::new(n)
    }
}
