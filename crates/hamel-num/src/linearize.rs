//! Linearisation at a point: the state matrix `A = ∂f/∂x` and the input matrix `B = ∂f/∂p`
//! for named parameters, so that `δx' ≈ A δx + B δp`.
//!
//! [`linearize`] uses central finite differences on any [`Dynamics`]; [`linearize_exact`]
//! takes `A` from the model's exact [`Jacobian`] (and `B`, which has no trait, by central
//! differences). Matrices are row-major [`DenseMatrix`] values, rows = equations `f_i`.

use crate::dynamics::{Dynamics, Jacobian};
use crate::linalg::DenseMatrix;
use serde::{Deserialize, Serialize};

/// Settings of the finite-difference linearisation.
///
/// | setting | type | default | meaning |
/// |---|---|---|---|
/// | `relative_step` | `f64` | `6.06e-6` (= ε^(1/3)) | central-difference step for variable `v`: `h = relative_step · max(|v|, 1)` |
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearizeOptions {
    pub relative_step: f64,
}

impl Default for LinearizeOptions {
    fn default() -> Self {
        Self {
            relative_step: f64::EPSILON.cbrt(),
        }
    }
}

/// Errors of linearisation; every value names the state or parameter involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearizeError {
    #[error("{kind} `{name}` is not finite ({value})")]
    NonFiniteInput {
        kind: &'static str,
        name: String,
        value: f64,
    },
    #[error("right-hand side `{equation}'` is not finite when perturbing {kind} `{perturbed}`")]
    NonFiniteRhs {
        equation: String,
        kind: &'static str,
        perturbed: String,
    },
    #[error("exact Jacobian entry d f[{equation}] / d {state} is not finite")]
    NonFiniteJacobian { equation: String, state: String },
    #[error("unknown parameter(s) {unknown:?}; the model's parameters are {available:?}")]
    UnknownParameters {
        unknown: Vec<String>,
        available: Vec<String>,
    },
    #[error("relative_step must be finite and > 0, got {0}")]
    BadStep(f64),
}

/// A linear model `δx' = A δx + B δp` about `(t, x, p)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Linearization {
    /// State matrix `∂f/∂x` (n × n, 1/s).
    pub a: DenseMatrix,
    /// Input matrix `∂f/∂p` for [`Linearization::input_names`] (n × m).
    pub b: DenseMatrix,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
    /// Time, state and parameters of the operating point.
    pub t: f64,
    pub x: Vec<f64>,
    pub p: Vec<f64>,
}

/// Resolve parameter names to indices in `p`, reporting every unknown name at once.
pub fn resolve_params<D: Dynamics + ?Sized>(
    sys: &D,
    names: &[&str],
) -> Result<Vec<usize>, LinearizeError> {
    let available = sys.param_names();
    let mut idx = Vec::with_capacity(names.len());
    let mut unknown = Vec::new();
    for n in names {
        match available.iter().position(|a| a == n) {
            Some(i) => idx.push(i),
            None => unknown.push((*n).to_string()),
        }
    }
    if unknown.is_empty() {
        Ok(idx)
    } else {
        Err(LinearizeError::UnknownParameters { unknown, available })
    }
}

pub(crate) fn check_point<D: Dynamics + ?Sized>(
    sys: &D,
    x: &[f64],
    p: &[f64],
) -> Result<(), LinearizeError> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(LinearizeError::NonFiniteInput {
            kind: "state",
            name: sys.state_names()[i].clone(),
            value: x[i],
        });
    }
    if let Some(i) = p.iter().position(|v| !v.is_finite()) {
        return Err(LinearizeError::NonFiniteInput {
            kind: "parameter",
            name: sys.param_names()[i].clone(),
            value: p[i],
        });
    }
    Ok(())
}

/// Workspace for allocation-free central-difference state matrices (used inside sweeps).
#[derive(Clone, Debug)]
pub struct FdWorkspace {
    xp: Vec<f64>,
    fp: Vec<f64>,
    fm: Vec<f64>,
}

impl FdWorkspace {
    pub fn new(n: usize) -> Self {
        Self {
            xp: vec![0.0; n],
            fp: vec![0.0; n],
            fm: vec![0.0; n],
        }
    }
}

/// Central-difference `∂f/∂x` into the row-major `a` (`n × n`). Non-finite right-hand sides
/// are reported naming the equation and the perturbed state.
#[track_caller]
pub fn state_matrix_fd_into<D: Dynamics + ?Sized>(
    sys: &D,
    t: f64,
    x: &[f64],
    p: &[f64],
    relative_step: f64,
    ws: &mut FdWorkspace,
    a: &mut [f64],
) -> Result<(), LinearizeError> {
    let n = sys.nstates();
    assert_eq!(x.len(), n, "state length");
    assert_eq!(p.len(), sys.nparams(), "parameter length");
    assert_eq!(a.len(), n * n, "state matrix length");
    if !(relative_step.is_finite() && relative_step > 0.0) {
        return Err(LinearizeError::BadStep(relative_step));
    }
    ws.xp.copy_from_slice(x);
    for j in 0..n {
        let h = relative_step * x[j].abs().max(1.0);
        ws.xp[j] = x[j] + h;
        sys.rhs_into(t, &ws.xp, p, &mut ws.fp);
        ws.xp[j] = x[j] - h;
        sys.rhs_into(t, &ws.xp, p, &mut ws.fm);
        ws.xp[j] = x[j];
        let inv = 0.5 / h;
        for i in 0..n {
            let d = (ws.fp[i] - ws.fm[i]) * inv;
            if !d.is_finite() {
                let names = sys.state_names();
                return Err(LinearizeError::NonFiniteRhs {
                    equation: names[i].clone(),
                    kind: "state",
                    perturbed: names[j].clone(),
                });
            }
            a[i * n + j] = d;
        }
    }
    Ok(())
}

/// Central-difference `∂f/∂p_k` for the parameter indices `cols`, into row-major `b` (`n × cols.len()`).
fn input_matrix_fd<D: Dynamics + ?Sized>(
    sys: &D,
    t: f64,
    x: &[f64],
    p: &[f64],
    cols: &[usize],
    relative_step: f64,
) -> Result<DenseMatrix, LinearizeError> {
    let n = sys.nstates();
    let m = cols.len();
    let mut b = DenseMatrix::zeros(n, m);
    let mut pp = p.to_vec();
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for (c, &k) in cols.iter().enumerate() {
        let h = relative_step * p[k].abs().max(1.0);
        pp[k] = p[k] + h;
        sys.rhs_into(t, x, &pp, &mut fp);
        pp[k] = p[k] - h;
        sys.rhs_into(t, x, &pp, &mut fm);
        pp[k] = p[k];
        for i in 0..n {
            let d = (fp[i] - fm[i]) * (0.5 / h);
            if !d.is_finite() {
                return Err(LinearizeError::NonFiniteRhs {
                    equation: sys.state_names()[i].clone(),
                    kind: "parameter",
                    perturbed: sys.param_names()[k].clone(),
                });
            }
            b.data[i * m + c] = d;
        }
    }
    Ok(b)
}

/// Linearise `sys` about `(t, x, p)` by central differences: `A = ∂f/∂x`, and `B = ∂f/∂p`
/// for the parameters named in `inputs` (may be empty).
#[track_caller]
pub fn linearize<D: Dynamics + ?Sized>(
    sys: &D,
    t: f64,
    x: &[f64],
    p: &[f64],
    inputs: &[&str],
    opts: &LinearizeOptions,
) -> Result<Linearization, LinearizeError> {
    let n = sys.nstates();
    assert_eq!(x.len(), n, "state length");
    assert_eq!(p.len(), sys.nparams(), "parameter length");
    check_point(sys, x, p)?;
    let cols = resolve_params(sys, inputs)?;
    let mut a = DenseMatrix::zeros(n, n);
    let mut ws = FdWorkspace::new(n);
    state_matrix_fd_into(sys, t, x, p, opts.relative_step, &mut ws, &mut a.data)?;
    let b = input_matrix_fd(sys, t, x, p, &cols, opts.relative_step)?;
    Ok(Linearization {
        a,
        b,
        state_names: sys.state_names(),
        input_names: inputs.iter().map(|s| s.to_string()).collect(),
        t,
        x: x.to_vec(),
        p: p.to_vec(),
    })
}

/// As [`linearize`], with `A` from the model's exact [`Jacobian`].
#[track_caller]
pub fn linearize_exact<D: Jacobian + ?Sized>(
    sys: &D,
    t: f64,
    x: &[f64],
    p: &[f64],
    inputs: &[&str],
    opts: &LinearizeOptions,
) -> Result<Linearization, LinearizeError> {
    let n = sys.nstates();
    assert_eq!(x.len(), n, "state length");
    assert_eq!(p.len(), sys.nparams(), "parameter length");
    check_point(sys, x, p)?;
    if !(opts.relative_step.is_finite() && opts.relative_step > 0.0) {
        return Err(LinearizeError::BadStep(opts.relative_step));
    }
    let cols = resolve_params(sys, inputs)?;
    let mut a = DenseMatrix::zeros(n, n);
    sys.jacobian_into(t, x, p, &mut a.data);
    if let Some(k) = a.data.iter().position(|v| !v.is_finite()) {
        let names = sys.state_names();
        return Err(LinearizeError::NonFiniteJacobian {
            equation: names[k / n].clone(),
            state: names[k % n].clone(),
        });
    }
    let b = input_matrix_fd(sys, t, x, p, &cols, opts.relative_step)?;
    Ok(Linearization {
        a,
        b,
        state_names: sys.state_names(),
        input_names: inputs.iter().map(|s| s.to_string()).collect(),
        t,
        x: x.to_vec(),
        p: p.to_vec(),
    })
}
