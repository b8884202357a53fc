//! Hand-written linear(isable) models for the modes / sweep / boundary tests and the
//! flutter-sweep bench. Each model documents its closed-form answers.
#![allow(dead_code)]

use hamel_num::{Dynamics, Jacobian};

/// Mass–spring–damper with a destabilising feedback:
/// `m x'' + (c − g) x' + (k − q) x = 0`, states `x` (m), `x'` (m/s),
/// parameters `m` (kg), `c` (N s/m), `k` (N/m), `g` (N s/m, negative damping), `q` (N/m, negative stiffness).
///
/// λ = −(c−g)/2m ± sqrt(((c−g)/2m)² − (k−q)/m); ω_n = sqrt((k−q)/m), ζ = (c−g) / (2 sqrt((k−q) m)).
/// Flutter-like boundary at g = c (frequency sqrt((k−q)/m)), divergence at q = k.
pub struct Oscillator;

impl Dynamics for Oscillator {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        5
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (m, c, k, g, q) = (p[0], p[1], p[2], p[3], p[4]);
        dx[0] = x[1];
        dx[1] = -((c - g) * x[1] + (k - q) * x[0]) / m;
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "x'".into()]
    }
    fn param_names(&self) -> Vec<String> {
        ["m", "c", "k", "g", "q"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
}

/// Two equal masses `m` in a chain: wall –k– m₁ –k– m₂ (free end), undamped.
/// States `x1, x2, x1', x2'`; parameters `m`, `k`.
/// Natural frequencies ω² = (k/m)(3 ∓ √5)/2 (rad/s).
pub struct Chain2;

impl Dynamics for Chain2 {
    fn nstates(&self) -> usize {
        4
    }
    fn nparams(&self) -> usize {
        2
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (m, k) = (p[0], p[1]);
        dx[0] = x[2];
        dx[1] = x[3];
        dx[2] = (-2.0 * k * x[0] + k * x[1]) / m;
        dx[3] = (k * x[0] - k * x[1]) / m;
    }
    fn state_names(&self) -> Vec<String> {
        ["x1", "x2", "x1'", "x2'"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn param_names(&self) -> Vec<String> {
        vec!["m".into(), "k".into()]
    }
}

/// Damped pendulum with a constant torque: `θ' = ω`, `ω' = −sin θ − c ω + τ`.
/// Equilibria: `ω = 0`, `sin θ = τ` (θ* = asin τ for |τ| ≤ 1). Exact Jacobian provided.
pub struct TorquedPendulum;

impl Dynamics for TorquedPendulum {
    fn nstates(&self) -> usize {
        2
    }
    fn nparams(&self) -> usize {
        2
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -x[0].sin() - p[0] * x[1] + p[1];
    }
    fn state_names(&self) -> Vec<String> {
        vec!["theta".into(), "omega".into()]
    }
    fn param_names(&self) -> Vec<String> {
        vec!["c".into(), "tau".into()]
    }
}

impl Jacobian for TorquedPendulum {
    fn jacobian_into(&self, _t: f64, x: &[f64], p: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[0.0, 1.0, -x[0].cos(), -p[0]]);
    }
}

/// 2-DOF typical section, quasi-steady aerodynamics (peer-bench flutter.py, BASELINE.md §4).
///
/// Nondimensional: b = 1, ω_θ = 1, m = 1, a = −0.2 (elastic axis), x_θ = 0.1, μ = m/(πρb²) = 20,
/// r² = 0.24, σ = ω_h/ω_θ = 0.4, c_lα = 2π. States `h, theta, h', theta'` (h plunge, down
/// positive; θ pitch, nose up); parameter `U` (airspeed, units of b ω_θ).
/// `(Ms + Ma) x'' + U C1 x' + (K0 + U² K2) x = 0`, `x = (h, θ)`.
pub struct TypicalSection {
    minv: [[f64; 2]; 2],
    c1: [[f64; 2]; 2],
    k0: [[f64; 2]; 2],
    k2: [[f64; 2]; 2],
}

/// Aerodynamic variants of flutter.py.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Aero {
    /// Theodorsen with C(k) = 1, apparent-mass terms kept (the benchmark model).
    QuasiSteady,
    /// Quasi-steady without the apparent-mass (acceleration) terms:
    /// L = c_lα ρ U b w, M_ea = −π ρ b³ U θ' + b (½ + a) L.
    QuasiSteadyNoApparentMass,
    /// L = c_lα ρ U² b θ only: no aerodynamic damping.
    Steady,
}

pub const A: f64 = -0.2;
pub const B: f64 = 1.0;
pub const M: f64 = 1.0;
pub const X_TH: f64 = 0.1;
pub const MU: f64 = 20.0;
pub const R2: f64 = 0.24;
pub const SIGMA: f64 = 0.4;
pub const W_TH: f64 = 1.0;
pub const CLA: f64 = 2.0 * std::f64::consts::PI;

impl TypicalSection {
    pub fn new(aero: Aero) -> Self {
        let (a, b, m) = (A, B, M);
        let rho = m / (MU * std::f64::consts::PI * b * b);
        let (s, i) = (m * b * X_TH, m * R2 * b * b);
        let (k_h, k_th) = (m * (SIGMA * W_TH).powi(2), i * W_TH * W_TH);
        let pr = std::f64::consts::PI * rho;
        let k0 = [[k_h, 0.0], [0.0, k_th]];
        let k2 = [[0.0, CLA * rho * b], [0.0, -CLA * rho * b * b * (0.5 + a)]];
        let ms = [[m, s], [s, i]];
        let (mm, c1) = match aero {
            Aero::QuasiSteady => (
                [
                    [ms[0][0] + pr * b * b, ms[0][1] - pr * b.powi(3) * a],
                    [
                        ms[1][0] - pr * b.powi(3) * a,
                        ms[1][1] + pr * b.powi(4) * (0.125 + a * a),
                    ],
                ],
                [
                    [CLA * rho * b, pr * b * b + CLA * rho * b * b * (0.5 - a)],
                    [
                        -CLA * rho * b * b * (0.5 + a),
                        pr * b.powi(3) * (0.5 - a) - CLA * rho * b.powi(3) * (0.5 + a) * (0.5 - a),
                    ],
                ],
            ),
            Aero::QuasiSteadyNoApparentMass => (
                ms,
                [
                    [CLA * rho * b, CLA * rho * b * b * (0.5 - a)],
                    [
                        -CLA * rho * b * b * (0.5 + a),
                        pr * b.powi(3) - CLA * rho * b.powi(3) * (0.5 + a) * (0.5 - a),
                    ],
                ],
            ),
            Aero::Steady => (ms, [[0.0; 2]; 2]),
        };
        let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
        let minv = [
            [mm[1][1] / det, -mm[0][1] / det],
            [-mm[1][0] / det, mm[0][0] / det],
        ];
        Self { minv, c1, k0, k2 }
    }

    /// The 4×4 state matrix A(U), row-major: `[[0, I], [−M⁻¹K(U), −M⁻¹ U C1]]`.
    pub fn state_matrix(&self, u: f64, a: &mut [f64]) {
        a.fill(0.0);
        a[2] = 1.0;
        a[7] = 1.0;
        for r in 0..2 {
            for c in 0..2 {
                let mut kk = 0.0;
                let mut cc = 0.0;
                for s in 0..2 {
                    kk += self.minv[r][s] * (self.k0[s][c] + u * u * self.k2[s][c]);
                    cc += self.minv[r][s] * u * self.c1[s][c];
                }
                a[(2 + r) * 4 + c] = -kk;
                a[(2 + r) * 4 + 2 + c] = -cc;
            }
        }
    }

    /// Closed-form divergence speed (units of b ω_θ): det(K0 + U² K2) = k_h (k_θ − U² c_lα ρ b² (½ + a)) = 0, so
    /// `U_D = sqrt(k_θ / (c_lα ρ b² (½ + a))) = b ω_θ sqrt(π μ r² / (c_lα (½ + a)))` = sqrt(8) for these numbers.
    pub fn divergence_speed() -> f64 {
        B * W_TH * (std::f64::consts::PI * MU * R2 / (CLA * (0.5 + A))).sqrt()
    }
}

impl Dynamics for TypicalSection {
    fn nstates(&self) -> usize {
        4
    }
    fn nparams(&self) -> usize {
        1
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let u = p[0];
        dx[0] = x[2];
        dx[1] = x[3];
        for r in 0..2 {
            let mut acc = 0.0;
            for s in 0..2 {
                let f = (self.k0[s][0] + u * u * self.k2[s][0]) * x[0]
                    + (self.k0[s][1] + u * u * self.k2[s][1]) * x[1]
                    + u * (self.c1[s][0] * x[2] + self.c1[s][1] * x[3]);
                acc -= self.minv[r][s] * f;
            }
            dx[2 + r] = acc;
        }
    }
    fn state_names(&self) -> Vec<String> {
        ["h", "theta", "h'", "theta'"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn param_names(&self) -> Vec<String> {
        vec!["U".into()]
    }
}
