//! Reference systems with analytic solutions or known facts, for tests in this and other crates.
//!
//! Each system implements [`Dynamics`] (and [`Jacobian`], and [`Periodic`] where the right-hand
//! side is periodic in time). [`references`] returns every system that has a closed-form
//! solution together with that solution, so one harness can run every integrator on all of them.
//!
//! | system | states | parameters | fact |
//! |---|---|---|---|
//! | [`HarmonicOscillator`] | y, y' | ω (rad/s) | y = y₀ cos ωt + (v₀/ω) sin ωt |
//! | [`DampedOscillator`] | y, y' | ω (rad/s), ζ (-) | underdamped closed form |
//! | [`Mathieu`] | y, y' | a, q, μ (-) | period π; det M = exp(-2μπ) |
//! | [`StiffLinear`] | x1, x2 | λ_fast (1/s) | eigenvalues -1 and -λ_fast, closed form |
//! | [`Logistic`] | x | r (1/s) | x = 1 / (1 + (1/x₀ - 1) e^{-rt}) |
//! | [`ForcedDuffing`] | y, y' | δ, α, β, γ, ω | period 2π/ω; tr J = -δ; for β = 0 a closed-form periodic orbit |
//! | [`Blowup`] | x | — | x' = x², x = x₀ / (1 - x₀ t) blows up at t = 1/x₀ |
//! | [`VanDerPol`] | y, y' | μ (-) | relaxation period ≈ (3 - 2 ln 2) μ + 7.014 μ^(-1/3) for large μ |
//! | [`PointMassAircraft`] | V, γ, q, θ | mass, aero and control (T, δe) | closed-form trim at given V, γ |

use crate::dynamics::{Dynamics, Jacobian, Periodic};

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// `y'' + ω² y = 0`; parameters `[omega]` (rad/s); states `[y, y']`.
#[derive(Debug, Clone, Copy, Default)]
pub struct HarmonicOscillator;

impl HarmonicOscillator {
    /// Exact state at `t` (s) from `x0 = [y0, v0]`.
    pub fn exact(omega: f64, x0: &[f64], t: f64) -> Vec<f64> {
        let (s, c) = (omega * t).sin_cos();
        vec![
            x0[0] * c + x0[1] / omega * s,
            -x0[0] * omega * s + x0[1] * c,
        ]
    }
}

impl Dynamics for HarmonicOscillator {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -p[0] * p[0] * x[0];
    }
    fn state_names(&self) -> Vec<String> {
        names(&["y", "y'"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["omega"])
    }
}

impl Jacobian for HarmonicOscillator {
    fn jacobian_into(&self, _t: f64, _x: &[f64], p: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[0.0, 1.0, -p[0] * p[0], 0.0]);
    }
}

/// `y'' + 2ζω y' + ω² y = 0`; parameters `[omega, zeta]` (rad/s, -); states `[y, y']`.
#[derive(Debug, Clone, Copy, Default)]
pub struct DampedOscillator;

impl DampedOscillator {
    /// Exact state at `t` (s) for the underdamped case `0 <= zeta < 1`.
    pub fn exact(omega: f64, zeta: f64, x0: &[f64], t: f64) -> Vec<f64> {
        let sigma = zeta * omega;
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let (y0, v0) = (x0[0], x0[1]);
        let b = (v0 + sigma * y0) / wd;
        let (s, c) = (wd * t).sin_cos();
        let e = (-sigma * t).exp();
        let y = e * (y0 * c + b * s);
        let v = e * (-sigma * (y0 * c + b * s) + wd * (-y0 * s + b * c));
        vec![y, v]
    }
}

impl Dynamics for DampedOscillator {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        2
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (w, z) = (p[0], p[1]);
        dx[0] = x[1];
        dx[1] = -2.0 * z * w * x[1] - w * w * x[0];
    }
    fn state_names(&self) -> Vec<String> {
        names(&["y", "y'"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["omega", "zeta"])
    }
}

impl Jacobian for DampedOscillator {
    fn jacobian_into(&self, _t: f64, _x: &[f64], p: &[f64], jac: &mut [f64]) {
        let (w, z) = (p[0], p[1]);
        jac.copy_from_slice(&[0.0, 1.0, -w * w, -2.0 * z * w]);
    }
}

/// Damped Mathieu equation `y'' + 2μ y' + (a - 2q cos 2t) y = 0` (Abramowitz & Stegun §20.1 /
/// SciPy convention, time dimensionless); parameters `[a, q, mu]`; states `[y, y']`; period π.
///
/// Known facts: for `mu = 0` and `a` a characteristic value `a_r(q)` or `b_r(q)` the equation
/// has a π- or 2π-periodic solution (a multiplier ±1); `det M = exp(-2 mu pi)` for any `a, q`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Mathieu;

impl Dynamics for Mathieu {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        3
    }
    #[inline]
    fn rhs_into(&self, t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (a, q, mu) = (p[0], p[1], p[2]);
        dx[0] = x[1];
        dx[1] = -2.0 * mu * x[1] - (a - 2.0 * q * (2.0 * t).cos()) * x[0];
    }
    fn state_names(&self) -> Vec<String> {
        names(&["y", "y'"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["a", "q", "mu"])
    }
}

impl Jacobian for Mathieu {
    #[inline]
    fn jacobian_into(&self, t: f64, _x: &[f64], p: &[f64], jac: &mut [f64]) {
        let (a, q, mu) = (p[0], p[1], p[2]);
        jac[0] = 0.0;
        jac[1] = 1.0;
        jac[2] = -(a - 2.0 * q * (2.0 * t).cos());
        jac[3] = -2.0 * mu;
    }
}

impl Periodic for Mathieu {
    fn period(&self, _p: &[f64]) -> f64 {
        std::f64::consts::PI
    }
}

/// Stiff linear system `x' = A x` with eigenvalues `-1` and `-lambda_fast`:
/// `A = V diag(-1, -λ) V⁻¹`, `V = [[1, 1], [1, -1]]`; parameters `[lambda_fast]` (1/s).
#[derive(Debug, Clone, Copy, Default)]
pub struct StiffLinear;

impl StiffLinear {
    fn matrix(l: f64) -> [f64; 4] {
        // V diag(-1, -l) V^-1 with V^-1 = 0.5 [[1, 1], [1, -1]].
        [
            0.5 * (-1.0 - l),
            0.5 * (-1.0 + l),
            0.5 * (-1.0 + l),
            0.5 * (-1.0 - l),
        ]
    }
    /// Exact state at `t` (s).
    pub fn exact(lambda_fast: f64, x0: &[f64], t: f64) -> Vec<f64> {
        let c1 = 0.5 * (x0[0] + x0[1]) * (-t).exp();
        let c2 = 0.5 * (x0[0] - x0[1]) * (-lambda_fast * t).exp();
        vec![c1 + c2, c1 - c2]
    }
}

impl Dynamics for StiffLinear {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let a = Self::matrix(p[0]);
        dx[0] = a[0] * x[0] + a[1] * x[1];
        dx[1] = a[2] * x[0] + a[3] * x[1];
    }
    fn state_names(&self) -> Vec<String> {
        names(&["x1", "x2"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["lambda_fast"])
    }
}

impl Jacobian for StiffLinear {
    fn jacobian_into(&self, _t: f64, _x: &[f64], p: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&Self::matrix(p[0]));
    }
}

/// Logistic growth `x' = r x (1 - x)`; parameters `[r]` (1/s); state `[x]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Logistic;

impl Logistic {
    /// Exact state at `t` (s).
    pub fn exact(r: f64, x0: f64, t: f64) -> f64 {
        1.0 / (1.0 + (1.0 / x0 - 1.0) * (-r * t).exp())
    }
}

impl Dynamics for Logistic {
    fn nstates(&self) -> usize {
        1
    }
    fn nparams(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        dx[0] = p[0] * x[0] * (1.0 - x[0]);
    }
    fn state_names(&self) -> Vec<String> {
        names(&["population"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["r"])
    }
}

impl Jacobian for Logistic {
    fn jacobian_into(&self, _t: f64, x: &[f64], p: &[f64], jac: &mut [f64]) {
        jac[0] = p[0] * (1.0 - 2.0 * x[0]);
    }
}

/// Forced damped Duffing oscillator `y'' + δ y' + α y + β y³ = γ cos ωt`;
/// parameters `[delta, alpha, beta, gamma, omega]`; states `[y, y']`; period `2π/ω`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ForcedDuffing;

impl ForcedDuffing {
    /// The periodic orbit's starting state `[y(0), y'(0)]` in the linear case `beta = 0`:
    /// `y = A cos ωt + B sin ωt` with `(α - ω²) A + δω B = γ`, `-δω A + (α - ω²) B = 0`.
    pub fn linear_orbit_start(delta: f64, alpha: f64, gamma: f64, omega: f64) -> [f64; 2] {
        let k = alpha - omega * omega;
        let c = delta * omega;
        let det = k * k + c * c;
        let a = gamma * k / det;
        let b = gamma * c / det;
        [a, b * omega]
    }
}

impl Dynamics for ForcedDuffing {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        5
    }
    fn rhs_into(&self, t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (d, a, b, g, w) = (p[0], p[1], p[2], p[3], p[4]);
        dx[0] = x[1];
        dx[1] = -d * x[1] - a * x[0] - b * x[0] * x[0] * x[0] + g * (w * t).cos();
    }
    fn state_names(&self) -> Vec<String> {
        names(&["y", "y'"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["delta", "alpha", "beta", "gamma", "omega"])
    }
}

impl Jacobian for ForcedDuffing {
    fn jacobian_into(&self, _t: f64, x: &[f64], p: &[f64], jac: &mut [f64]) {
        let (d, a, b) = (p[0], p[1], p[2]);
        jac.copy_from_slice(&[0.0, 1.0, -a - 3.0 * b * x[0] * x[0], -d]);
    }
}

impl Periodic for ForcedDuffing {
    fn period(&self, p: &[f64]) -> f64 {
        2.0 * std::f64::consts::PI / p[4]
    }
}

/// `x' = x²`: from `x0 > 0` the solution `x0 / (1 - x0 t)` blows up at `t = 1/x0` (s).
/// For divergence tests.
#[derive(Debug, Clone, Copy, Default)]
pub struct Blowup;

impl Dynamics for Blowup {
    fn nstates(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], _p: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
    fn state_names(&self) -> Vec<String> {
        names(&["runaway"])
    }
}

impl Jacobian for Blowup {
    fn jacobian_into(&self, _t: f64, x: &[f64], _p: &[f64], jac: &mut [f64]) {
        jac[0] = 2.0 * x[0];
    }
}

/// Van der Pol oscillator `y'' - μ (1 - y²) y' + y = 0`; parameters `[mu]`; states `[y, y']`.
/// Stiff for large μ. Known fact: the limit-cycle period for large μ is
/// `T ≈ (3 - 2 ln 2) μ + 3 α μ^(-1/3)` with `α = 2.338107` (first zero of -Ai)
/// (Dorodnitsyn 1947; see Bender & Orszag, *Advanced Mathematical Methods*, §11.2).
#[derive(Debug, Clone, Copy, Default)]
pub struct VanDerPol;

impl VanDerPol {
    /// Asymptotic relaxation-oscillation period for large `mu`.
    pub fn relaxation_period(mu: f64) -> f64 {
        (3.0 - 2.0 * std::f64::consts::LN_2) * mu
            + 3.0 * 2.338_107_410_459_767 * mu.powf(-1.0 / 3.0)
    }
}

impl Dynamics for VanDerPol {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = p[0] * (1.0 - x[0] * x[0]) * x[1] - x[0];
    }
    fn state_names(&self) -> Vec<String> {
        names(&["y", "y'"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&["mu"])
    }
}

impl Jacobian for VanDerPol {
    fn jacobian_into(&self, _t: f64, x: &[f64], p: &[f64], jac: &mut [f64]) {
        let mu = p[0];
        jac.copy_from_slice(&[
            0.0,
            1.0,
            -2.0 * mu * x[0] * x[1] - 1.0,
            mu * (1.0 - x[0] * x[0]),
        ]);
    }
}

/// Longitudinal rigid aircraft with thrust along the flight path (a textbook reduction, e.g.
/// Stevens & Lewis, *Aircraft Control and Simulation*, §2.5, with the thrust angle zero):
///
/// `V' = (T − D)/m − g sin γ`, `γ' = L/(m V) − g cos γ / V`, `q' = M / I_y`, `θ' = q`,
/// with `α = θ − γ`, `q̄ = ½ ρ V²`, `L = q̄ S (C_L0 + C_Lα α)`, `D = q̄ S (C_D0 + k C_L²)`,
/// `M = q̄ S c (C_m0 + C_mα α + C_mδ δe + C_mq q c / (2V))`.
///
/// States `[V (m/s), γ (rad), q (rad/s), θ (rad)]`; parameters (SI) in the order of
/// [`PointMassAircraft::PARAMS`]; [`PointMassAircraft::trim`] is the closed-form trim.
#[derive(Debug, Clone, Copy, Default)]
pub struct PointMassAircraft;

impl PointMassAircraft {
    /// Parameter names, in order.
    pub const PARAMS: [&'static str; 16] = [
        "m", "g", "rho", "S", "c", "Iy", "CL0", "CLa", "CD0", "k", "Cm0", "Cma", "Cmd", "Cmq", "T",
        "de",
    ];
    /// A light aircraft: 1000 kg, 16 m², c = 1.5 m (T = 2000 N, δe = 0 as base values).
    pub fn light_aircraft() -> Vec<f64> {
        vec![
            1000.0, 9.81, 1.225, 16.0, 1.5, 1800.0, 0.3, 5.0, 0.03, 0.05, 0.05, -0.8, -1.2, -12.0,
            2000.0, 0.0,
        ]
    }
    /// Closed-form trim at speed `v` (m/s) and flight-path angle `gamma` (rad), `q = 0`:
    /// returns `(theta, thrust, elevator)` (rad, N, rad).
    pub fn trim(p: &[f64], v: f64, gamma: f64) -> (f64, f64, f64) {
        let (m, g, rho, s) = (p[0], p[1], p[2], p[3]);
        let qs = 0.5 * rho * v * v * s;
        let cl = m * g * gamma.cos() / qs;
        let alpha = (cl - p[6]) / p[7];
        let thrust = qs * (p[8] + p[9] * cl * cl) + m * g * gamma.sin();
        let de = -(p[10] + p[11] * alpha) / p[12];
        (alpha + gamma, thrust, de)
    }
}

impl Dynamics for PointMassAircraft {
    fn nstates(&self) -> usize {
        4
    }
    fn nparams(&self) -> usize {
        16
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (v, gam, q, th) = (x[0], x[1], x[2], x[3]);
        let (m, g, rho, s, c, iy) = (p[0], p[1], p[2], p[3], p[4], p[5]);
        let alpha = th - gam;
        let qs = 0.5 * rho * v * v * s;
        let cl = p[6] + p[7] * alpha;
        let lift = qs * cl;
        let drag = qs * (p[8] + p[9] * cl * cl);
        let mom = qs * c * (p[10] + p[11] * alpha + p[12] * p[15] + p[13] * q * c / (2.0 * v));
        dx[0] = (p[14] - drag) / m - g * gam.sin();
        dx[1] = lift / (m * v) - g * gam.cos() / v;
        dx[2] = mom / iy;
        dx[3] = q;
    }
    fn state_names(&self) -> Vec<String> {
        names(&["V", "gamma", "q", "theta"])
    }
    fn param_names(&self) -> Vec<String> {
        names(&Self::PARAMS)
    }
}

/// A system, its parameters, initial state, interval and exact solution.
pub struct Reference {
    /// Short name for messages.
    pub name: &'static str,
    /// The system.
    pub system: Box<dyn Jacobian + Send>,
    /// Parameter values.
    pub params: Vec<f64>,
    /// Initial state at `t = 0`.
    pub x0: Vec<f64>,
    /// End of the interval (s).
    pub t_end: f64,
    /// Exact state at time `t` (s).
    pub exact: Box<dyn Fn(f64) -> Vec<f64> + Send + Sync>,
    /// `true` if an explicit method needs very many steps (stiff).
    pub stiff: bool,
}

/// Every reference system with a closed-form solution.
pub fn references() -> Vec<Reference> {
    vec![
        Reference {
            name: "harmonic oscillator",
            system: Box::new(HarmonicOscillator),
            params: vec![2.0],
            x0: vec![1.0, 0.5],
            t_end: 10.0,
            exact: Box::new(|t| HarmonicOscillator::exact(2.0, &[1.0, 0.5], t)),
            stiff: false,
        },
        Reference {
            name: "damped oscillator",
            system: Box::new(DampedOscillator),
            params: vec![3.0, 0.1],
            x0: vec![0.2, -1.0],
            t_end: 8.0,
            exact: Box::new(|t| DampedOscillator::exact(3.0, 0.1, &[0.2, -1.0], t)),
            stiff: false,
        },
        Reference {
            name: "logistic",
            system: Box::new(Logistic),
            params: vec![1.5],
            x0: vec![0.01],
            t_end: 10.0,
            exact: Box::new(|t| vec![Logistic::exact(1.5, 0.01, t)]),
            stiff: false,
        },
        Reference {
            name: "stiff linear (eigenvalues -1, -1e4)",
            system: Box::new(StiffLinear),
            params: vec![1e4],
            x0: vec![2.0, 0.0],
            t_end: 2.0,
            exact: Box::new(|t| StiffLinear::exact(1e4, &[2.0, 0.0], t)),
            stiff: true,
        },
    ]
}
