//! Classical fixed-step Runge–Kutta of order 4, with cubic Hermite dense output.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the formulas; negated comparisons (`!(x > 0.0)`) deliberately reject NaN.

use super::driver::{Attempt, Method, OdeRhs, Stepper};
use super::{OdeError, OdeOptions, OdeStats};

/// Classical 4th-order Runge–Kutta with `steps` equal steps over the interval.
///
/// No error control: the accuracy is whatever `steps` gives. `options` supplies only
/// `blowup_bound` (and `max_steps`, which must be at least `steps`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Number of equal steps over the interval.
    pub steps: usize,
    /// Divergence bound and step limit.
    pub options: OdeOptions,
}

impl Rk4 {
    /// RK4 with `steps` equal steps.
    pub fn new(steps: usize) -> Self {
        Self {
            steps,
            options: OdeOptions {
                max_steps: usize::MAX,
                ..OdeOptions::default()
            },
        }
    }
}

/// RK4 work arrays.
pub(crate) struct Rk4Stepper {
    n: usize,
    k: Vec<f64>,
    y: Vec<f64>,
    h: f64,
    x_new: Vec<f64>,
    f_old: Vec<f64>,
    f_new: Vec<f64>,
}

impl Rk4Stepper {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            k: vec![0.0; 3 * n],
            y: vec![0.0; n],
            h: 0.0,
            x_new: vec![0.0; n],
            f_old: vec![0.0; n],
            f_new: vec![0.0; n],
        }
    }
}

impl Stepper for Rk4Stepper {
    const ERROR_ORDER: f64 = 3.0;
    const FIXED: bool = true;

    fn attempt<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f: &[f64],
        h: f64,
        _opts: &OdeOptions,
        x_new: &mut [f64],
        f_new: &mut [f64],
        _stats: &mut OdeStats,
    ) -> Result<Attempt, OdeError> {
        let n = self.n;
        let (k2, rest) = self.k.split_at_mut(n);
        let (k3, k4) = rest.split_at_mut(n);
        for i in 0..n {
            self.y[i] = x[i] + 0.5 * h * f[i];
        }
        rhs.eval(t + 0.5 * h, &self.y, k2);
        for i in 0..n {
            self.y[i] = x[i] + 0.5 * h * k2[i];
        }
        rhs.eval(t + 0.5 * h, &self.y, k3);
        for i in 0..n {
            self.y[i] = x[i] + h * k3[i];
        }
        rhs.eval(t + h, &self.y, k4);
        for i in 0..n {
            x_new[i] = x[i] + h / 6.0 * (f[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        rhs.eval(t + h, x_new, f_new);
        Ok(Attempt::Error(0.0))
    }

    fn prepare_dense<R: OdeRhs>(
        &mut self,
        _rhs: &mut R,
        _t: f64,
        _x: &[f64],
        f: &[f64],
        h: f64,
        x_new: &[f64],
        f_new: &[f64],
    ) {
        self.h = h;
        self.x_new.copy_from_slice(x_new);
        self.f_old.copy_from_slice(f);
        self.f_new.copy_from_slice(f_new);
    }

    fn dense(&self, s: f64, x: &[f64], out: &mut [f64]) {
        // Cubic Hermite on (x, f) at both ends of the step.
        let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
        let h10 = s * (1.0 - s) * (1.0 - s);
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * (s - 1.0);
        for i in 0..self.n {
            out[i] = h00 * x[i]
                + h10 * self.h * self.f_old[i]
                + h01 * self.x_new[i]
                + h11 * self.h * self.f_new[i];
        }
    }
}

impl Method for Rk4 {
    type Stepper = Rk4Stepper;
    const NAME: &'static str = "RK4";
    fn options(&self) -> &OdeOptions {
        &self.options
    }
    fn stepper(&self, n: usize) -> Rk4Stepper {
        Rk4Stepper::new(n)
    }
    fn fixed_steps(&self) -> Result<usize, OdeError> {
        if self.steps == 0 {
            return Err(OdeError::InvalidInput {
                what: "RK4 needs at least one step".into(),
            });
        }
        Ok(self.steps)
    }
}
