//! Equilibrium with chosen unknowns — the base of trim.
//!
//! Given a residual function `r(z) ∈ ℝᵐ` of `n` named unknowns `z` (states, inputs,
//! parameters: whatever the caller maps them to) and `m` named residuals (targets such as
//! `u' = w' = q' = 0`), [`solve_trim`] solves `r(z) = 0` from an initial guess, within optional
//! bounds per unknown, by a Levenberg–Marquardt iteration in scaled variables:
//!
//! * square (`n = m`): damped Newton, quadratic convergence near a regular root;
//! * over-determined (`n < m`): least squares; a solution is reported only if every residual
//!   is met, otherwise the error names the residuals that remain;
//! * under-determined (`n > m`): every step is the minimum-norm (scaled) step, so the solution
//!   is the one reached from the guess with (nearly) the least change; the free combinations
//!   of unknowns are reported.
//!
//! Steps come from an SVD of the scaled Jacobian, so rank deficiency is seen, not suffered:
//! singular values below `rank_tolerance · σ_max` are dropped from the Gauss–Newton step and
//! name, in a failure, the unknowns that have no effect (a zero Jacobian column) or the
//! combination of unknowns that does not change the residuals.
//!
//! **Scaling.** Unknown `j` is measured in units of `D_j` = its `scale`, else
//! `max(|z0_j|, 1)`. Residual `i` is compared with its scale `s_i` = its `scale`, else the size
//! of the terms it is made of as the Jacobian sees them, `Σ_j |∂r_i/∂z_j| · max(|z_j|, D_j)`
//! (evaluated at the current point). So `exp(1000 z) − e⁵⁰⁰` converges at `z = 0.5` even though
//! `|r|` cannot go below ~10²⁰⁰ in floating point.
//!
//! **Convergence** needs both: every `|r_i| ≤ residual_tolerance · s_i`, and the Gauss–Newton
//! step `|δz_j| ≤ step_tolerance · max(|z_j|, D_j)` (or no further decrease being possible at
//! that residual level, i.e. round-off).
//!
//! The Jacobian is the residual's exact one when it provides it ([`Residual::jacobian_into`]
//! returns `true`), else central differences with steps `fd_relative_step · max(|z_j|, D_j)`
//! (one-sided next to a bound).

#![allow(clippy::neg_cmp_op_on_partial_ord)]
// negated comparisons (`!(x <= tol)`) deliberately treat NaN as failing

use crate::dynamics::Dynamics;
use crate::linalg::{svd, Svd};
use serde::{Deserialize, Serialize};

/// A residual function `r(z)`: `n_unknowns()` inputs, `n_residuals()` outputs.
pub trait Residual {
    /// Number of unknowns `n`.
    fn n_unknowns(&self) -> usize;
    /// Number of residuals `m`.
    fn n_residuals(&self) -> usize;
    /// Write `r(z)` into `r` (`z.len() == n`, `r.len() == m`). A point where the residual
    /// cannot be evaluated writes non-finite values; the solver then backs off.
    fn residual_into(&self, z: &[f64], r: &mut [f64]);
    /// Write the exact Jacobian `∂r_i/∂z_j` row-major into `jac` (`m × n`) and return `true`,
    /// or return `false` (the default) to have it taken by central differences.
    fn jacobian_into(&self, _z: &[f64], _jac: &mut [f64]) -> bool {
        false
    }
}

/// A [`Residual`] from closures: `f(z, r)` and optionally an exact Jacobian `g(z, jac)`.
pub struct ResidualFn<F, G> {
    n: usize,
    m: usize,
    f: F,
    jac: Option<G>,
}

/// Placeholder type of the Jacobian of a [`ResidualFn`] without one.
pub type NoJacobian = fn(&[f64], &mut [f64]);

/// A residual of `n` unknowns and `m` residuals computed by `f(z, r)`; no exact Jacobian.
pub fn residual_fn<F: Fn(&[f64], &mut [f64])>(
    n: usize,
    m: usize,
    f: F,
) -> ResidualFn<F, NoJacobian> {
    ResidualFn { n, m, f, jac: None }
}

impl<F, G> ResidualFn<F, G> {
    /// The same residual with the exact Jacobian `g(z, jac)` (row-major `m × n`).
    pub fn with_jacobian<G2: Fn(&[f64], &mut [f64])>(self, g: G2) -> ResidualFn<F, G2> {
        ResidualFn {
            n: self.n,
            m: self.m,
            f: self.f,
            jac: Some(g),
        }
    }
}

impl<F: Fn(&[f64], &mut [f64]), G: Fn(&[f64], &mut [f64])> Residual for ResidualFn<F, G> {
    fn n_unknowns(&self) -> usize {
        self.n
    }
    fn n_residuals(&self) -> usize {
        self.m
    }
    fn residual_into(&self, z: &[f64], r: &mut [f64]) {
        (self.f)(z, r)
    }
    fn jacobian_into(&self, z: &[f64], jac: &mut [f64]) -> bool {
        match &self.jac {
            Some(g) => {
                g(z, jac);
                true
            }
            None => false,
        }
    }
}

/// One unknown: its name, initial guess, bounds and scale (all in the unknown's own units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    /// Name used in results and errors (`theta`, `elevator`, `T`).
    pub name: String,
    /// Initial guess; must lie within the bounds.
    pub initial: f64,
    /// Lower bound (`-∞` for none).
    pub lower: f64,
    /// Upper bound (`+∞` for none).
    pub upper: f64,
    /// Typical size of changes of this unknown; `None`: `max(|initial|, 1)`.
    pub scale: Option<f64>,
}

impl Unknown {
    /// An unbounded unknown with automatic scale.
    pub fn new(name: impl Into<String>, initial: f64) -> Self {
        Self {
            name: name.into(),
            initial,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            scale: None,
        }
    }
    /// The same unknown restricted to `[lower, upper]`.
    pub fn bounded(mut self, lower: f64, upper: f64) -> Self {
        self.lower = lower;
        self.upper = upper;
        self
    }
    /// The same unknown with a given scale (> 0).
    pub fn with_scale(mut self, scale: f64) -> Self {
        self.scale = Some(scale);
        self
    }
}

/// One residual (target): its name and optional scale (residual units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Name used in results and errors (`u'`, `q'`).
    pub name: String,
    /// Size against which the residual is judged met; `None`: the size of its terms (see the
    /// module documentation).
    pub scale: Option<f64>,
}

impl Target {
    /// A residual with automatic scale.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            scale: None,
        }
    }
    /// The same residual with a given scale (> 0).
    pub fn with_scale(mut self, scale: f64) -> Self {
        self.scale = Some(scale);
        self
    }
}

/// Settings of [`solve_trim`].
///
/// | setting | default | meaning |
/// |---|---|---|
/// | `max_iterations` | 100 | Levenberg–Marquardt iterations (accepted or not) |
/// | `residual_tolerance` | 1e-10 | residual met when `|r_i| ≤ residual_tolerance · s_i` |
/// | `step_tolerance` | 1e-10 | converged when also `|δz_j| ≤ step_tolerance · max(|z_j|, D_j)` |
/// | `rank_tolerance` | 1e-8 | singular values below `rank_tolerance · σ_max` count as zero |
/// | `fd_relative_step` | ε^(1/3) | central-difference step relative to `max(|z_j|, D_j)` |
/// | `finite_differences` | false | take the Jacobian by differences even if an exact one exists |
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrimOptions {
    pub max_iterations: usize,
    pub residual_tolerance: f64,
    pub step_tolerance: f64,
    pub rank_tolerance: f64,
    pub fd_relative_step: f64,
    pub finite_differences: bool,
}

impl Default for TrimOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            residual_tolerance: 1e-10,
            step_tolerance: 1e-10,
            rank_tolerance: 1e-8,
            fd_relative_step: f64::EPSILON.cbrt(),
            finite_differences: false,
        }
    }
}

/// A residual's value at the end, with the tolerance it was judged against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResidualValue {
    pub name: String,
    /// `r_i` (residual units).
    pub value: f64,
    /// `residual_tolerance · s_i`: met when `|value| ≤ tolerance`.
    pub tolerance: f64,
}

/// Which bound an unknown ended on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BoundSide {
    Lower,
    Upper,
}

/// An unknown that ended on one of its bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtBound {
    pub name: String,
    pub value: f64,
    pub side: BoundSide,
}

/// A combination `Σ c_j (δz_j / D_j)` of unknowns (unit vector in scaled units) that does not
/// change the residuals to first order. Coefficients below 1e-3 are left out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Combination(pub Vec<(String, f64)>);

impl std::fmt::Display for Combination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (k, (name, c)) in self.0.iter().enumerate() {
            match (k, *c < 0.0) {
                (0, false) => write!(f, "{:.3}·{name}", c)?,
                (0, true) => write!(f, "−{:.3}·{name}", -c)?,
                (_, false) => write!(f, " + {:.3}·{name}", c)?,
                (_, true) => write!(f, " − {:.3}·{name}", -c)?,
            }
        }
        Ok(())
    }
}

/// A solved trim.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrimSolution {
    /// Names of the unknowns, in order.
    pub names: Vec<String>,
    /// The solution `z*` (units of each unknown).
    pub z: Vec<f64>,
    /// Every residual at `z*`.
    pub residuals: Vec<ResidualValue>,
    /// `max_i |r_i| / s_i` at `z*`.
    pub scaled_residual: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Residual evaluations (including finite differences).
    pub evaluations: usize,
    /// Numerical rank of the Jacobian at `z*`.
    pub rank: usize,
    /// Unknowns with no effect on any residual at `z*` (their values are the guesses).
    pub ineffective: Vec<String>,
    /// Combinations of unknowns left free (under-determined or rank-deficient problems).
    pub free_combinations: Vec<Combination>,
    /// Unknowns that ended on a bound.
    pub at_bounds: Vec<AtBound>,
    /// `∂r/∂z` at `z*`, row-major `m × n`.
    pub jacobian: Vec<f64>,
    /// `true` if the Jacobian was the residual's exact one.
    pub exact_jacobian: bool,
}

impl TrimSolution {
    /// The value of the unknown called `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names.iter().position(|n| n == name).map(|j| self.z[j])
    }
}

/// Why the targets could not all be met.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FailureReason {
    /// The least-squares minimum was reached with residuals left: no solution near the guess.
    Minimum,
    /// The iteration limit was reached.
    IterationLimit,
    /// No step decreased the residuals (the residual cannot be evaluated around the point, or
    /// it is not smooth there).
    NoDecrease,
}

impl std::fmt::Display for FailureReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FailureReason::Minimum => "the least-squares minimum leaves them nonzero",
            FailureReason::IterationLimit => "iteration limit reached",
            FailureReason::NoDecrease => "no step decreases them further",
        })
    }
}

/// The diagnosis of a trim without solution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrimFailure {
    pub reason: FailureReason,
    /// Residuals that are not met at the best (least-squares) point, with their values.
    pub unmet: Vec<ResidualValue>,
    /// Residuals each of which, left out alone, lets every other residual be met: the targets
    /// that cannot be met given the others. Each value is what remains of it at the solution
    /// of the others. Empty when no single residual is to blame.
    pub culprits: Vec<ResidualValue>,
    /// Unknowns with no effect on any residual (a zero Jacobian column).
    pub ineffective: Vec<String>,
    /// Combinations of the effective unknowns that do not change the residuals (rank
    /// deficiency beyond the ineffective unknowns).
    pub rank_deficient: Vec<Combination>,
    /// Unknowns held at a bound.
    pub at_bounds: Vec<AtBound>,
    /// The best point found, in the order of the unknowns.
    pub z: Vec<f64>,
    pub names: Vec<String>,
    pub iterations: usize,
}

impl std::fmt::Display for TrimFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let unmet: Vec<String> = self
            .unmet
            .iter()
            .map(|r| format!("`{}` = {:e} (tolerance {:e})", r.name, r.value, r.tolerance))
            .collect();
        if self.culprits.is_empty() {
            write!(f, "cannot meet {} ({})", unmet.join(", "), self.reason)?;
        } else {
            let c: Vec<String> = self
                .culprits
                .iter()
                .map(|r| format!("`{}` (remains {:e})", r.name, r.value))
                .collect();
            write!(
                f,
                "cannot meet {} together with the other targets; at the least-squares point {} ({})",
                c.join(" or "),
                unmet.join(", "),
                self.reason
            )?;
        }
        if !self.ineffective.is_empty() {
            write!(
                f,
                "; no effect on any residual: {}",
                self.ineffective
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )?;
        }
        for c in &self.rank_deficient {
            write!(f, "; the combination {c} changes no residual")?;
        }
        for b in &self.at_bounds {
            let side = match b.side {
                BoundSide::Lower => "lower",
                BoundSide::Upper => "upper",
            };
            write!(f, "; `{}` is at its {side} bound {}", b.name, b.value)?;
        }
        Ok(())
    }
}

/// Errors of [`solve_trim`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrimError {
    /// The problem itself is malformed (lengths, names, bounds, options).
    #[error("trim problem: {0}")]
    BadProblem(String),
    /// The residual is not finite at the initial guess.
    #[error("residual `{residual}` is not finite ({value}) at the initial guess")]
    NonFiniteAtGuess { residual: String, value: f64 },
    /// The Jacobian is not finite at an iterate.
    #[error("Jacobian entry ∂`{residual}`/∂`{unknown}` is not finite at iteration {iteration}")]
    NonFiniteJacobian {
        residual: String,
        unknown: String,
        iteration: usize,
    },
    /// No solution: which residuals remain and why.
    #[error("{0}")]
    NoSolution(Box<TrimFailure>),
}

struct Problem<'a, R: Residual + ?Sized> {
    res: &'a R,
    n: usize,
    m: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    d: Vec<f64>,
    user_s: Vec<Option<f64>>,
    opts: &'a TrimOptions,
    evals: usize,
    exact: bool,
}

impl<R: Residual + ?Sized> Problem<'_, R> {
    fn eval(&mut self, z: &[f64], r: &mut [f64]) -> bool {
        self.evals += 1;
        self.res.residual_into(z, r);
        r.iter().all(|v| v.is_finite())
    }

    /// Jacobian at `z` (`r0 = r(z)`), row-major `m × n`.
    fn jacobian(&mut self, z: &[f64], jac: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        if !self.opts.finite_differences && self.res.jacobian_into(z, jac) {
            self.exact = true;
            return;
        }
        self.exact = false;
        let mut zp = z.to_vec();
        let mut rp = vec![0.0; m];
        let mut rm = vec![0.0; m];
        for j in 0..n {
            let h = self.opts.fd_relative_step * z[j].abs().max(self.d[j]);
            let up = (z[j] + h <= self.hi[j]) as u8 as f64;
            let dn = (z[j] - h >= self.lo[j]) as u8 as f64;
            // central if both sides are inside the bounds, else one-sided into the box
            let (a, b) = match (up > 0.0, dn > 0.0) {
                (true, true) | (false, false) => (z[j] + h, z[j] - h),
                (true, false) => (z[j] + h, z[j]),
                (false, true) => (z[j], z[j] - h),
            };
            zp[j] = a;
            self.eval(&zp, &mut rp);
            zp[j] = b;
            self.eval(&zp, &mut rm);
            zp[j] = z[j];
            let dz = a - b;
            for i in 0..m {
                jac[i * n + j] = (rp[i] - rm[i]) / dz;
            }
        }
    }

    /// Residual scales `s_i` at `z` with Jacobian `jac`.
    fn scales(&self, z: &[f64], jac: &[f64]) -> Vec<f64> {
        (0..self.m)
            .map(|i| {
                self.user_s[i].unwrap_or_else(|| {
                    (0..self.n)
                        .map(|j| jac[i * self.n + j].abs() * z[j].abs().max(self.d[j]))
                        .sum::<f64>()
                })
            })
            .collect()
    }
}

/// Scaled Jacobian `Ĵ_ij = w_i J_ij D_j` restricted to the columns `cols`.
fn scaled_jac(jac: &[f64], n: usize, m: usize, w: &[f64], d: &[f64], cols: &[usize]) -> Vec<f64> {
    let k = cols.len();
    let mut a = vec![0.0; m * k];
    for i in 0..m {
        for (c, &j) in cols.iter().enumerate() {
            a[i * k + c] = w[i] * jac[i * n + j] * d[j];
        }
    }
    a
}

/// Damped step in scaled units from the SVD of `Ĵ` (columns `cols`): `δ = −Σ σ/(σ²+μ) (u·r̂) v`,
/// singular values below `cut` dropped.
fn svd_step(sv: &Svd, rhat: &[f64], mu: f64, cut: f64) -> Vec<f64> {
    let (m, k) = (sv.m, sv.n);
    let mut step = vec![0.0; k];
    for (q, &sig) in sv.s.iter().enumerate() {
        if !(sig > cut) {
            continue;
        }
        let ur: f64 = (0..m).map(|i| sv.u[i * m + q] * rhat[i]).sum();
        let c = -sig / (sig * sig + mu) * ur;
        for (c2, st) in step.iter_mut().enumerate() {
            *st += c * sv.v[c2 * k + q];
        }
    }
    step
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

/// Solve `r(z) = 0` for the named `unknowns`; `targets` name the residuals, in order.
///
/// See the module documentation for scaling, convergence and the diagnosis on failure.
pub fn solve_trim<R: Residual + ?Sized>(
    residual: &R,
    unknowns: &[Unknown],
    targets: &[Target],
    opts: &TrimOptions,
) -> Result<TrimSolution, TrimError> {
    solve_impl(residual, unknowns, targets, opts, true)
}

/// A sized handle on a possibly unsized residual (so it can become `&dyn Residual`).
struct ByRef<'a, R: ?Sized>(&'a R);

impl<R: Residual + ?Sized> Residual for ByRef<'_, R> {
    fn n_unknowns(&self) -> usize {
        self.0.n_unknowns()
    }
    fn n_residuals(&self) -> usize {
        self.0.n_residuals()
    }
    fn residual_into(&self, z: &[f64], r: &mut [f64]) {
        self.0.residual_into(z, r)
    }
    fn jacobian_into(&self, z: &[f64], jac: &mut [f64]) -> bool {
        self.0.jacobian_into(z, jac)
    }
}

/// The residuals of `inner` but row `skip`.
struct Without<'a> {
    inner: &'a dyn Residual,
    skip: usize,
}

impl Residual for Without<'_> {
    fn n_unknowns(&self) -> usize {
        self.inner.n_unknowns()
    }
    fn n_residuals(&self) -> usize {
        self.inner.n_residuals() - 1
    }
    fn residual_into(&self, z: &[f64], r: &mut [f64]) {
        let mut full = vec![0.0; self.inner.n_residuals()];
        self.inner.residual_into(z, &mut full);
        full.remove(self.skip);
        r.copy_from_slice(&full);
    }
    fn jacobian_into(&self, z: &[f64], jac: &mut [f64]) -> bool {
        let n = self.inner.n_unknowns();
        let mut full = vec![0.0; self.inner.n_residuals() * n];
        if !self.inner.jacobian_into(z, &mut full) {
            return false;
        }
        full.drain(self.skip * n..(self.skip + 1) * n);
        jac.copy_from_slice(&full);
        true
    }
}

fn solve_impl<R: Residual + ?Sized>(
    residual: &R,
    unknowns: &[Unknown],
    targets: &[Target],
    opts: &TrimOptions,
    diagnose: bool,
) -> Result<TrimSolution, TrimError> {
    let n = residual.n_unknowns();
    let m = residual.n_residuals();
    let bad = |s: String| Err(TrimError::BadProblem(s));
    if unknowns.len() != n {
        return bad(format!(
            "{} unknowns named, the residual function takes {n}",
            unknowns.len()
        ));
    }
    if targets.len() != m {
        return bad(format!(
            "{} residuals named, the residual function returns {m}",
            targets.len()
        ));
    }
    if n == 0 {
        return bad("no unknowns".into());
    }
    for (k, u) in unknowns.iter().enumerate() {
        if unknowns[..k].iter().any(|v| v.name == u.name) {
            return bad(format!("unknown `{}` is named twice", u.name));
        }
        if !u.initial.is_finite() {
            return bad(format!("initial guess of `{}` is {}", u.name, u.initial));
        }
        if u.lower.is_nan() || u.upper.is_nan() || u.lower > u.upper {
            return bad(format!(
                "bounds of `{}` are [{}, {}]: expected lower <= upper",
                u.name, u.lower, u.upper
            ));
        }
        if !(u.initial >= u.lower && u.initial <= u.upper) {
            return bad(format!(
                "initial guess of `{}` = {} lies outside its bounds [{}, {}]",
                u.name, u.initial, u.lower, u.upper
            ));
        }
        if let Some(s) = u.scale {
            if !(s > 0.0 && s.is_finite()) {
                return bad(format!("scale of `{}` is {s}: expected > 0", u.name));
            }
        }
    }
    for (k, t) in targets.iter().enumerate() {
        if targets[..k].iter().any(|v| v.name == t.name) {
            return bad(format!("residual `{}` is named twice", t.name));
        }
        if let Some(s) = t.scale {
            if !(s > 0.0 && s.is_finite()) {
                return bad(format!(
                    "scale of residual `{}` is {s}: expected > 0",
                    t.name
                ));
            }
        }
    }
    let pos = |name: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(TrimError::BadProblem(format!(
                "option {name} = {v}: expected finite and > 0"
            )))
        }
    };
    pos("residual_tolerance", opts.residual_tolerance)?;
    pos("step_tolerance", opts.step_tolerance)?;
    pos("rank_tolerance", opts.rank_tolerance)?;
    pos("fd_relative_step", opts.fd_relative_step)?;

    let names: Vec<String> = unknowns.iter().map(|u| u.name.clone()).collect();
    let mut p = Problem {
        res: residual,
        n,
        m,
        lo: unknowns.iter().map(|u| u.lower).collect(),
        hi: unknowns.iter().map(|u| u.upper).collect(),
        d: unknowns
            .iter()
            .map(|u| u.scale.unwrap_or(u.initial.abs().max(1.0)))
            .collect(),
        user_s: targets.iter().map(|t| t.scale).collect(),
        opts,
        evals: 0,
        exact: false,
    };
    let mut z: Vec<f64> = unknowns.iter().map(|u| u.initial).collect();
    let mut r = vec![0.0; m];
    if !p.eval(&z, &mut r) {
        let i = r.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(TrimError::NonFiniteAtGuess {
            residual: targets[i].name.clone(),
            value: r[i],
        });
    }
    let mut jac = vec![0.0; m * n];
    let check_jac = |jac: &[f64], it: usize| -> Result<(), TrimError> {
        if let Some(k) = jac.iter().position(|v| !v.is_finite()) {
            return Err(TrimError::NonFiniteJacobian {
                residual: targets[k / n].name.clone(),
                unknown: names[k % n].clone(),
                iteration: it,
            });
        }
        Ok(())
    };
    p.jacobian(&z, &mut jac);
    check_jac(&jac, 0)?;
    // Fixed residual weights of the least-squares objective: 1 / s_i at the guess (a zero
    // scale, a residual no unknown moves, falls back to |r_i| or 1).
    let s0 = p.scales(&z, &jac);
    let w: Vec<f64> = s0
        .iter()
        .zip(&r)
        .map(|(&s, &ri)| {
            let s = if s > 0.0 && s.is_finite() {
                s
            } else if ri != 0.0 {
                ri.abs()
            } else {
                1.0
            };
            1.0 / s
        })
        .collect();
    let d = p.d.clone();
    let all_cols: Vec<usize> = (0..n).collect();
    let rhat_of = |r: &[f64]| -> Vec<f64> { r.iter().zip(&w).map(|(a, b)| a * b).collect() };
    let mut rhat = rhat_of(&r);
    let mut mu: Option<f64> = None;
    let mut nu = 2.0;
    let mut zt = vec![0.0; n];
    let mut rt = vec![0.0; m];
    let mut iterations = 0usize;
    let met = |r: &[f64], s: &[f64]| (0..m).all(|i| r[i].abs() <= opts.residual_tolerance * s[i]);

    let reason = loop {
        let s = p.scales(&z, &jac);
        let residual_met = met(&r, &s);
        // Active set: unknowns on a bound whose descent direction points outward are held.
        let jh_all = scaled_jac(&jac, n, m, &w, &d, &all_cols);
        let grad: Vec<f64> = (0..n)
            .map(|j| (0..m).map(|i| jh_all[i * n + j] * rhat[i]).sum())
            .collect();
        let cols: Vec<usize> = (0..n)
            .filter(|&j| {
                !((z[j] <= p.lo[j] && grad[j] > 0.0) || (z[j] >= p.hi[j] && grad[j] < 0.0))
            })
            .collect();
        let jh = scaled_jac(&jac, n, m, &w, &d, &cols);
        let sv = svd(&jh, m, cols.len()).map_err(|e| TrimError::BadProblem(e.to_string()))?;
        let smax = sv.s.first().copied().unwrap_or(0.0);
        let cut = opts.rank_tolerance * smax;
        let gn = svd_step(&sv, &rhat, 0.0, cut);
        let step_small = cols
            .iter()
            .enumerate()
            .all(|(c, &j)| (gn[c] * d[j]).abs() <= opts.step_tolerance * z[j].abs().max(d[j]));
        if residual_met && step_small {
            break None;
        }
        if !residual_met && (step_small || smax == 0.0 || cols.is_empty()) {
            break Some(FailureReason::Minimum);
        }
        if iterations >= opts.max_iterations {
            break Some(FailureReason::IterationLimit);
        }
        iterations += 1;
        // Nielsen's start: μ₀ = τ σ_max² with τ = 1e-6 (the guess is expected to be fair)
        let mut mu_now = *mu.get_or_insert(1e-6 * smax * smax);
        // inner loop: increase the damping until a step decreases the objective
        let mut accepted = false;
        for _ in 0..60 {
            let st = svd_step(&sv, &rhat, mu_now, cut);
            zt.copy_from_slice(&z);
            for (c, &j) in cols.iter().enumerate() {
                zt[j] = (z[j] + st[c] * d[j]).clamp(p.lo[j], p.hi[j]);
            }
            // predicted decrease with the clipped step
            let mut lin = rhat.clone();
            for (i, li) in lin.iter_mut().enumerate() {
                for (c, &j) in cols.iter().enumerate() {
                    *li += jh[i * cols.len() + c] * (zt[j] - z[j]) / d[j];
                }
            }
            let phi = norm2(&rhat);
            let pred = phi - norm2(&lin);
            if p.eval(&zt, &mut rt) {
                let rth = rhat_of(&rt);
                let act = phi - norm2(&rth);
                if pred > 0.0 && act > 1e-4 * pred {
                    let rho = act / pred;
                    mu_now *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                    nu = 2.0;
                    std::mem::swap(&mut z, &mut zt);
                    std::mem::swap(&mut r, &mut rt);
                    rhat = rth;
                    accepted = true;
                    break;
                }
            }
            mu_now = mu_now.max(1e-30 * smax * smax).max(f64::MIN_POSITIVE) * nu;
            nu *= 2.0;
        }
        mu = Some(mu_now);
        if !accepted {
            if residual_met {
                // round-off floor: the residuals are met and cannot decrease further
                break None;
            }
            // no decrease although the Gauss–Newton step is tiny: a (round-off) minimum
            let near_min = cols
                .iter()
                .enumerate()
                .all(|(c, &j)| (gn[c] * d[j]).abs() <= 1e-6 * z[j].abs().max(d[j]));
            break Some(if near_min {
                FailureReason::Minimum
            } else {
                FailureReason::NoDecrease
            });
        }
        p.jacobian(&z, &mut jac);
        check_jac(&jac, iterations)?;
    };

    // Report at z.
    let s = p.scales(&z, &jac);
    let residuals: Vec<ResidualValue> = (0..m)
        .map(|i| ResidualValue {
            name: targets[i].name.clone(),
            value: r[i],
            tolerance: opts.residual_tolerance * s[i],
        })
        .collect();
    let jh = scaled_jac(&jac, n, m, &w, &d, &all_cols);
    let colnorm: Vec<f64> = (0..n)
        .map(|j| (0..m).map(|i| jh[i * n + j].powi(2)).sum::<f64>().sqrt())
        .collect();
    let cmax = colnorm.iter().fold(0.0f64, |a, &b| a.max(b));
    let ineffective_idx: Vec<usize> = (0..n)
        .filter(|&j| colnorm[j] <= opts.rank_tolerance * cmax || colnorm[j] == 0.0)
        .collect();
    let ineffective: Vec<String> = ineffective_idx.iter().map(|&j| names[j].clone()).collect();
    let eff: Vec<usize> = (0..n).filter(|j| !ineffective_idx.contains(j)).collect();
    // Right singular vectors of the scaled Jacobian (effective columns) beyond its rank:
    // directions q in rank..min(m, k) are a deficiency, q in m..k (k > m) are free by count.
    let combos = |cols: &[usize], deficient_only: bool| -> (usize, Vec<Combination>) {
        let a = scaled_jac(&jac, n, m, &w, &d, cols);
        let k = cols.len();
        let Ok(sv) = svd(&a, m, k) else {
            return (0, vec![]);
        };
        let smax = sv.s.first().copied().unwrap_or(0.0);
        let rank =
            sv.s.iter()
                .filter(|&&x| x > opts.rank_tolerance * smax)
                .count();
        let end = if deficient_only { m.min(k) } else { k };
        let out = (rank..end)
            .map(|q| {
                let mut c: Vec<(String, f64)> = (0..k)
                    .map(|c| (names[cols[c]].clone(), sv.v[c * k + q]))
                    .filter(|(_, v)| v.abs() >= 1e-3)
                    .collect();
                c.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
                if c.first().is_some_and(|x| x.1 < 0.0) {
                    c.iter_mut().for_each(|x| x.1 = -x.1);
                }
                Combination(c)
            })
            .collect();
        (rank, out)
    };
    let at_bounds: Vec<AtBound> = (0..n)
        .filter_map(|j| {
            let side = if z[j] <= p.lo[j] {
                BoundSide::Lower
            } else if z[j] >= p.hi[j] {
                BoundSide::Upper
            } else {
                return None;
            };
            Some(AtBound {
                name: names[j].clone(),
                value: z[j],
                side,
            })
        })
        .collect();
    match reason {
        None => {
            let (rank, free) = combos(&eff, false);
            Ok(TrimSolution {
                names,
                z,
                scaled_residual: (0..m)
                    .map(|i| if r[i] == 0.0 { 0.0 } else { r[i].abs() / s[i] })
                    .fold(0.0, f64::max),
                residuals,
                iterations,
                evaluations: p.evals,
                rank,
                ineffective,
                free_combinations: free,
                at_bounds,
                jacobian: jac,
                exact_jacobian: p.exact,
            })
        }
        Some(reason) => {
            let (_, deficient) = combos(&eff, true);
            // Which single target is to blame: leave each out and solve the rest from here.
            let mut culprits = vec![];
            if diagnose && (2..=24).contains(&m) {
                let start: Vec<Unknown> = unknowns
                    .iter()
                    .zip(&z)
                    .map(|(u, &v)| Unknown {
                        initial: v,
                        ..u.clone()
                    })
                    .collect();
                for skip in 0..m {
                    let handle = ByRef(residual);
                    let sub = Without {
                        inner: &handle,
                        skip,
                    };
                    let mut t2 = targets.to_vec();
                    t2.remove(skip);
                    if let Ok(sol) = solve_impl(&sub, &start, &t2, opts, false) {
                        let mut full = vec![0.0; m];
                        residual.residual_into(&sol.z, &mut full);
                        culprits.push(ResidualValue {
                            name: targets[skip].name.clone(),
                            value: full[skip],
                            tolerance: residuals[skip].tolerance,
                        });
                    }
                }
            }
            Err(TrimError::NoSolution(Box::new(TrimFailure {
                reason,
                culprits,
                unmet: residuals
                    .into_iter()
                    .filter(|r| !(r.value.abs() <= r.tolerance))
                    .collect(),
                ineffective,
                rank_deficient: deficient,
                at_bounds,
                z,
                names,
                iterations,
            })))
        }
    }
}

/// What an unknown of an equilibrium trim sets in a [`Dynamics`]: a state or a parameter
/// (inputs such as controls are parameters at this level).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Slot {
    /// State `x_i`.
    State(usize),
    /// Parameter `p_i`.
    Param(usize),
}

/// The trim residual of a [`Dynamics`]: chosen rates `f_i(t, x, p) − target_i` as functions of
/// chosen states and parameters, every other state and parameter held at its base value.
///
/// For level flight, e.g.: unknowns `θ` (a state), thrust and elevator (parameters); residuals
/// the rates of `V`, `γ`, `q` with target 0.
pub struct EquilibriumResidual<'a, D: Dynamics + ?Sized> {
    sys: &'a D,
    t: f64,
    x: Vec<f64>,
    p: Vec<f64>,
    unknowns: Vec<Slot>,
    rates: Vec<(usize, f64)>,
}

impl<'a, D: Dynamics + ?Sized> EquilibriumResidual<'a, D> {
    /// Residual at time `t` (s) around the base state `x` and parameters `p`; `rates` lists
    /// `(state index, target rate)`.
    pub fn new(
        sys: &'a D,
        t: f64,
        x: &[f64],
        p: &[f64],
        unknowns: &[Slot],
        rates: &[(usize, f64)],
    ) -> Result<Self, TrimError> {
        let (ns, np) = (sys.nstates(), sys.nparams());
        if x.len() != ns || p.len() != np {
            return Err(TrimError::BadProblem(format!(
                "base point has {} states and {} parameters, the system {ns} and {np}",
                x.len(),
                p.len()
            )));
        }
        for (k, s) in unknowns.iter().enumerate() {
            let ok = match *s {
                Slot::State(i) => i < ns,
                Slot::Param(i) => i < np,
            };
            if !ok {
                return Err(TrimError::BadProblem(format!(
                    "unknown {k} is {s:?}: out of range"
                )));
            }
            if unknowns[..k].contains(s) {
                return Err(TrimError::BadProblem(format!(
                    "unknown {s:?} is given twice"
                )));
            }
        }
        if let Some((i, _)) = rates.iter().find(|(i, _)| *i >= ns) {
            return Err(TrimError::BadProblem(format!(
                "residual rate of state {i}: the system has {ns} states"
            )));
        }
        Ok(Self {
            sys,
            t,
            x: x.to_vec(),
            p: p.to_vec(),
            unknowns: unknowns.to_vec(),
            rates: rates.to_vec(),
        })
    }

    /// [`Unknown`]s named after the system's states and parameters, guessed at the base point.
    pub fn unknowns(&self) -> Vec<Unknown> {
        let (sn, pn) = (self.sys.state_names(), self.sys.param_names());
        self.unknowns
            .iter()
            .map(|s| match *s {
                Slot::State(i) => Unknown::new(sn[i].clone(), self.x[i]),
                Slot::Param(i) => Unknown::new(pn[i].clone(), self.p[i]),
            })
            .collect()
    }

    /// [`Target`]s named `STATE'` (the rate of that state).
    pub fn targets(&self) -> Vec<Target> {
        let sn = self.sys.state_names();
        self.rates
            .iter()
            .map(|&(i, _)| Target::new(format!("{}'", sn[i])))
            .collect()
    }

    /// The full state and parameter vectors for unknowns `z`.
    pub fn point(&self, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (mut x, mut p) = (self.x.clone(), self.p.clone());
        for (s, &v) in self.unknowns.iter().zip(z) {
            match *s {
                Slot::State(i) => x[i] = v,
                Slot::Param(i) => p[i] = v,
            }
        }
        (x, p)
    }
}

impl<D: Dynamics + ?Sized> Residual for EquilibriumResidual<'_, D> {
    fn n_unknowns(&self) -> usize {
        self.unknowns.len()
    }
    fn n_residuals(&self) -> usize {
        self.rates.len()
    }
    fn residual_into(&self, z: &[f64], r: &mut [f64]) {
        let (x, p) = self.point(z);
        let f = self.sys.rhs(self.t, &x, &p);
        for (ri, &(i, target)) in r.iter_mut().zip(&self.rates) {
            *ri = f[i] - target;
        }
    }
}
