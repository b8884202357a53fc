//! Equilibrium (or steady motion) by Newton from the initial state, then the modes of the
//! equations linearised there: eigenvalues and eigenvectors of the state matrix
//! `A = ∂f/∂x` (exact, from the compiled symbolic Jacobian), frequencies, damping ratios,
//! mode shapes; real unstable roots flagged as divergence, complex ones as flutter.
//!
//! | setting | type | default | meaning |
//! |---|---|---|---|
//! | `equilibrium` | bool | true | solve `f(x) = 0` by Newton from the initial state first; `false` takes the modes about the initial state as given |
//! | `stability_tolerance` | f64 | 1e-9 | `Re λ` within this (relative to `max(1, max|λ|)`) is marginal |
//!
//! Frequencies in results: `frequency` is the damped frequency `|Im λ| / 2π` (Hz; zero for a
//! real root; equal to the natural frequency on a stability boundary), `angular_frequency`
//! the same in rad/s, `natural_frequency` `|λ| / 2π` (Hz).

use super::AnalysisError;
use crate::results::{OutputDir, Table};
use crate::session::Session;
use hamel_num::equilibrium::{equilibrium_exact, EquilibriumOptions};
use hamel_num::linalg::DenseMatrix;
use hamel_num::modes::{modes_of_matrix, ModeStability, ModesOptions, ModesResult};
use hamel_num::{Dynamics, Jacobian};
use serde::{Deserialize, Serialize};

fn yes() -> bool {
    true
}
fn default_tol() -> f64 {
    1e-9
}

/// Settings of [`modes`] (see the module table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesSettings {
    #[serde(default = "yes")]
    pub equilibrium: bool,
    #[serde(default = "default_tol")]
    pub stability_tolerance: f64,
}

impl Default for ModesSettings {
    fn default() -> Self {
        ModesSettings {
            equilibrium: true,
            stability_tolerance: default_tol(),
        }
    }
}

/// Modes about an operating point.
#[derive(Clone, Debug, Serialize)]
pub struct ModesReport {
    pub model: String,
    /// The operating point (equilibrium) `[q..., u...]`.
    pub operating_point: Vec<f64>,
    pub state_names: Vec<String>,
    /// The state matrix there, row-major.
    pub state_matrix: Vec<f64>,
    pub result: ModesResult,
}

/// The state matrix of the session's system at `x` (exact Jacobian).
pub fn state_matrix(session: &Session, t: f64, x: &[f64], params: &[f64]) -> Vec<f64> {
    let n = session.compiled.nstates();
    let mut a = vec![0.0; n * n];
    session.compiled.jacobian_into(t, x, params, &mut a);
    a
}

/// Newton for the equilibrium from `x0` (when asked), then the modes there.
pub fn modes(
    session: &Session,
    x0: &[f64],
    params: &[f64],
    settings: &ModesSettings,
) -> Result<ModesReport, AnalysisError> {
    if session.varies_in_time(x0, params) {
        return Err(AnalysisError::TimeDependent {
            model: session.name().to_string(),
        });
    }
    let sys = &session.compiled;
    let model = session.name().to_string();
    // a singular start (r = 0 for a polar coordinate, say) is named, not a NaN residual
    sys.check_mass_matrix(0.0, x0, params)
        .map_err(|e| AnalysisError::Session(e.into()))?;
    let x = if settings.equilibrium {
        equilibrium_exact(sys, x0, params, &EquilibriumOptions::default())
            .map_err(|source| AnalysisError::Equilibrium {
                model: model.clone(),
                source,
            })?
            .x
    } else {
        x0.to_vec()
    };
    let a = state_matrix(session, 0.0, &x, params);
    let n = sys.nstates();
    let opts = ModesOptions {
        stability_tolerance: settings.stability_tolerance,
        ..ModesOptions::default()
    };
    let result = modes_of_matrix(
        &DenseMatrix::from_row_major(n, n, a.clone()),
        &sys.state_names(),
        &opts,
    )
    .map_err(|source| AnalysisError::Modes {
        model: model.clone(),
        source,
    })?;
    Ok(ModesReport {
        model,
        operating_point: x,
        state_names: sys.state_names(),
        state_matrix: a,
        result,
    })
}

impl ModesReport {
    /// `{"eigenvalues": [[re, im], ...], "modes": [{"frequency": f, "damping_ratio": z,
    /// "eigenvalue": [re, im], ...}], "stable": bool, ...}` (frequencies: see the module doc).
    pub fn json(&self) -> serde_json::Value {
        let eig: Vec<[f64; 2]> = self
            .result
            .modes
            .iter()
            .map(|m| [m.eigenvalue.re, m.eigenvalue.im])
            .collect();
        let modes: Vec<serde_json::Value> = self
            .result
            .modes
            .iter()
            .map(|m| {
                serde_json::json!({
                    "frequency": m.damped_frequency_hz,
                    "angular_frequency": m.damped_frequency_rad_s,
                    "natural_frequency": m.natural_frequency_rad_s / (2.0 * std::f64::consts::PI),
                    "damping_ratio": m.damping_ratio,
                    "eigenvalue": [m.eigenvalue.re, m.eigenvalue.im],
                    "stability": match m.stability {
                        ModeStability::Stable => "stable",
                        ModeStability::Marginal => "marginal",
                        ModeStability::Divergence => "divergence",
                        ModeStability::Flutter => "flutter",
                    },
                    "shape": self.state_names.iter().zip(&m.shape)
                        .map(|(n, c)| (n.clone(), serde_json::json!([c.re, c.im])))
                        .collect::<serde_json::Map<String, serde_json::Value>>(),
                })
            })
            .collect();
        let op: serde_json::Map<String, serde_json::Value> = self
            .state_names
            .iter()
            .zip(&self.operating_point)
            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
            .collect();
        serde_json::json!({
            "eigenvalues": eig,
            "modes": modes,
            "stable": self.result.stable,
            "operating_point": op,
        })
    }

    /// The modes as a table (one row per eigenvalue).
    pub fn table(&self) -> Table {
        let m = &self.result.modes;
        Table::new()
            .comment(format!("modes of {} about its equilibrium", self.model))
            .column("re", "1/s", m.iter().map(|m| m.eigenvalue.re).collect())
            .column("im", "rad/s", m.iter().map(|m| m.eigenvalue.im).collect())
            .column(
                "frequency",
                "Hz",
                m.iter().map(|m| m.damped_frequency_hz).collect(),
            )
            .column(
                "damping_ratio",
                "",
                m.iter().map(|m| m.damping_ratio).collect(),
            )
    }

    /// Write `STEM.json` and `STEM.csv`.
    pub fn write(&self, out: &OutputDir, stem: &str) -> Result<(), AnalysisError> {
        out.write_json(&format!("{stem}.json"), &self.json())?;
        out.write_csv(&format!("{stem}.csv"), &self.table())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::ModelSpec;

    /// Sprung pendulum hanging at rest (theta = −π/2 with gravity along −y): the radial mode
    /// has ω² = k/m and damping ratio zeta; the swing mode ω² = g/r* with r* = r0 + m g / k.
    #[test]
    fn hanging_pendulum_modes_match_closed_forms() {
        let s = Session::load(&ModelSpec::new("sprung-pendulum")).unwrap();
        let p = s.params.clone();
        let get = |n: &str| p[s.param_index(n).unwrap()];
        let (m, k, r0, g, zeta) = (get("m"), get("k"), get("r0"), get("g"), get("zeta"));
        let x0 = s
            .initial_state(&[("r".into(), 1.0), ("theta".into(), -1.5)])
            .unwrap();
        let rep = modes(&s, &x0, &p, &ModesSettings::default()).unwrap();
        let rs = r0 + m * g / k;
        assert!((rep.operating_point[0] - rs).abs() < 1e-10);
        assert!((rep.operating_point[1] + std::f64::consts::FRAC_PI_2).abs() < 1e-10);
        let wn = (k / m).sqrt();
        let ws = (g / rs).sqrt();
        let modes = &rep.result.modes;
        let radial = modes
            .iter()
            .find(|md| (md.natural_frequency_rad_s - wn).abs() < 1e-8)
            .expect("radial mode");
        assert!((radial.damping_ratio - zeta).abs() < 1e-10);
        assert!(modes
            .iter()
            .any(|md| (md.natural_frequency_rad_s - ws).abs() < 1e-8
                && md.damping_ratio.abs() < 1e-10));
        let j = rep.json();
        assert_eq!(j["eigenvalues"].as_array().unwrap().len(), 4);
        assert!(j["stable"].is_boolean());
    }

    #[test]
    fn rheonomic_models_have_no_modes() {
        let mut spec = ModelSpec::new("sprung-pendulum");
        spec.prescribe = vec![("theta".into(), "theta0*sin(omega*t)".into())];
        spec.set = vec![("theta0".into(), 0.1), ("omega".into(), 1.0)];
        let s = Session::load(&spec).unwrap();
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let e = modes(&s, &x0, &s.params, &ModesSettings::default()).unwrap_err();
        assert!(e.to_string().contains("floquet"), "{e}");
    }
}
