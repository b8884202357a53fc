//! The `Dynamics` trait: the one door through which every model — derived symbolically or
//! written by hand — reaches the numerics.
//!
//! A system is first order, `x' = f(t, x, p)`, with `n = nstates()` states and
//! `nparams()` parameters passed explicitly (so sweeps vary `p` without cloning the model).
//! Capabilities beyond the right-hand side are separate traits (`Jacobian`, `Periodic`).

/// A first-order system `x' = f(t, x, p)`.
///
/// `rhs_into` must not allocate; it is the hot path of every analysis. A model that cannot
/// evaluate at a state (a singular mass matrix, a square root of a negative number) writes
/// non-finite values into `dx`: integrators and solvers detect them and report the time and
/// the state by name, so the model needs no error channel of its own.
pub trait Dynamics: Sync {
    /// Number of first-order states.
    fn nstates(&self) -> usize;

    /// Number of parameters the right-hand side reads from `p`.
    fn nparams(&self) -> usize {
        0
    }

    /// Evaluate `dx = f(t, x, p)`. `x.len() == dx.len() == nstates()`, `p.len() == nparams()`.
    fn rhs_into(&self, t: f64, x: &[f64], p: &[f64], dx: &mut [f64]);

    /// Names of the states, used in results and error messages (`r`, `r'`, …).
    fn state_names(&self) -> Vec<String> {
        (0..self.nstates()).map(|i| format!("x{i}")).collect()
    }

    /// Names of the parameters, in the order of `p`.
    fn param_names(&self) -> Vec<String> {
        (0..self.nparams()).map(|i| format!("p{i}")).collect()
    }

    /// Allocating convenience over [`Dynamics::rhs_into`].
    fn rhs(&self, t: f64, x: &[f64], p: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; self.nstates()];
        self.rhs_into(t, x, p, &mut dx);
        dx
    }
}

/// Exact state Jacobian `∂f/∂x`, written row-major into `jac` (`n × n`, `jac[i*n + j] = ∂f_i/∂x_j`).
pub trait Jacobian: Dynamics {
    fn jacobian_into(&self, t: f64, x: &[f64], p: &[f64], jac: &mut [f64]);
}

/// A system whose right-hand side is periodic in `t` with a known period (s).
pub trait Periodic: Dynamics {
    fn period(&self, p: &[f64]) -> f64;
}

impl<D: Dynamics + ?Sized> Dynamics for &D {
    fn nstates(&self) -> usize {
        (**self).nstates()
    }
    fn nparams(&self) -> usize {
        (**self).nparams()
    }
    fn rhs_into(&self, t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        (**self).rhs_into(t, x, p, dx)
    }
    fn state_names(&self) -> Vec<String> {
        (**self).state_names()
    }
    fn param_names(&self) -> Vec<String> {
        (**self).param_names()
    }
}
