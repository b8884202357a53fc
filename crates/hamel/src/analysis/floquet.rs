//! Floquet analysis of time-periodic equations: the monodromy matrix of the equations
//! linearised about the periodic solution (found by Newton shooting from the initial state
//! when the equations are nonlinear in the states; for equations linear in the states any
//! base state gives the same), its multipliers and exponents, and the Liouville check
//! `det M = exp ∫ tr A dt`.
//!
//! | setting | type | default | meaning |
//! |---|---|---|---|
//! | `period` | f64 | inferred | period (s); inferred from the prescribed motion / explicit `t` (see [`crate::period`]) when absent |
//! | `rtol` | f64 | 1e-10 | relative tolerance of the variational integration |
//! | `atol` | f64 | 1e-12 | absolute tolerance |
//! | `shooting` | bool | auto | find the periodic orbit first (default: when the equations are nonlinear in the states) |
//! | `stability_tolerance` | f64 | 1e-6 | `max|μ|` within this of 1 is marginal |

use super::{check_option, AnalysisError};
use crate::results::{OutputDir, Table};
use crate::session::Session;
use hamel_num::floquet::{
    check_period, floquet_with_jacobian, FloquetMethod, FloquetOptions, FloquetResult,
    ShootingOptions, Stability,
};
use hamel_num::ode::OdeOptions;
use serde::{Deserialize, Serialize};

fn default_rtol() -> f64 {
    1e-10
}
fn default_atol() -> f64 {
    1e-12
}
fn default_stab() -> f64 {
    1e-6
}

/// Settings of [`floquet`] (see the module table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloquetSettings {
    #[serde(default)]
    pub period: Option<f64>,
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    #[serde(default = "default_atol")]
    pub atol: f64,
    #[serde(default)]
    pub shooting: Option<bool>,
    #[serde(default = "default_stab")]
    pub stability_tolerance: f64,
}

impl Default for FloquetSettings {
    fn default() -> Self {
        FloquetSettings {
            period: None,
            rtol: default_rtol(),
            atol: default_atol(),
            shooting: None,
            stability_tolerance: default_stab(),
        }
    }
}

/// A Floquet analysis result with its model context.
#[derive(Clone, Debug)]
pub struct FloquetReport {
    pub model: String,
    pub state_names: Vec<String>,
    pub result: FloquetResult,
}

/// The period to use: the explicit one (checked to be a period of the equations) or the one
/// read off the expressions.
pub fn resolve_period(
    session: &mut Session,
    x0: &[f64],
    params: &[f64],
    explicit: Option<f64>,
) -> Result<f64, AnalysisError> {
    let model = session.name().to_string();
    match explicit {
        Some(t) => {
            check_option("period", t, t > 0.0, "a positive period (s)")?;
            check_period(&session.compiled, x0, params, t).map_err(|source| {
                AnalysisError::Floquet {
                    model: model.clone(),
                    source,
                }
            })?;
            Ok(t)
        }
        None => Ok(session.infer_period(params)?),
    }
}

/// Floquet multipliers of the session's equations over one period.
pub fn floquet(
    session: &mut Session,
    x0: &[f64],
    params: &[f64],
    settings: &FloquetSettings,
) -> Result<FloquetReport, AnalysisError> {
    check_option(
        "rtol",
        settings.rtol,
        settings.rtol > 0.0,
        "a positive tolerance",
    )?;
    check_option(
        "atol",
        settings.atol,
        settings.atol > 0.0,
        "a positive tolerance",
    )?;
    let period = resolve_period(session, x0, params, settings.period)?;
    let linear = session.compiled.linear_in_states().unwrap_or(false);
    let shooting = settings.shooting.unwrap_or(!linear);
    let opts = FloquetOptions {
        period,
        method: FloquetMethod::Adaptive(OdeOptions {
            rtol: settings.rtol,
            atol: settings.atol,
            max_steps: 1_000_000,
            ..OdeOptions::default()
        }),
        linear_in_states: linear,
        shooting: shooting.then(ShootingOptions::default),
        check_period: false,
        stability_tol: settings.stability_tolerance,
    };
    let result = floquet_with_jacobian(&session.compiled, x0, params, &opts).map_err(|source| {
        AnalysisError::Floquet {
            model: session.name().to_string(),
            source,
        }
    })?;
    Ok(FloquetReport {
        model: session.name().to_string(),
        state_names: hamel_num::Dynamics::state_names(&session.compiled),
        result,
    })
}

impl FloquetReport {
    /// Whether the periodic solution is stable (marginal counts as stable: bounded).
    pub fn stable(&self) -> bool {
        !matches!(self.result.stability, Stability::Unstable)
    }

    /// `{"period": T, "multipliers": [[re, im], ...], "max_abs": m, "stable": bool, ...}`.
    pub fn json(&self) -> serde_json::Value {
        let r = &self.result;
        serde_json::json!({
            "period": r.period,
            "multipliers": r.multipliers.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
            "max_abs": r.max_abs_multiplier,
            "stable": self.stable(),
            "stability": format!("{:?}", r.stability).to_lowercase(),
            "exponents": r.exponents.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
            "det_monodromy": r.det_monodromy,
            "liouville_det": r.liouville_det,
            "orbit_start": self.state_names.iter().zip(&r.orbit_start)
                .map(|(n, v)| (n.clone(), serde_json::json!(v)))
                .collect::<serde_json::Map<String, serde_json::Value>>(),
        })
    }

    /// Write `STEM.json` and the multipliers as `STEM.csv`.
    pub fn write(&self, out: &OutputDir, stem: &str) -> Result<(), AnalysisError> {
        out.write_json(&format!("{stem}.json"), &self.json())?;
        let m = &self.result.multipliers;
        let t = Table::new()
            .comment(format!(
                "Floquet multipliers of {} over T = {} s",
                self.model, self.result.period
            ))
            .column("re", "", m.iter().map(|z| z.re).collect())
            .column("im", "", m.iter().map(|z| z.im).collect())
            .column("abs", "", m.iter().map(|z| z.norm()).collect());
        out.write_csv(&format!("{stem}.csv"), &t)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::ModelSpec;

    /// The sprung pendulum spun at a constant rate without gravity has constant coefficients;
    /// its monodromy over any T is exp(A T): the multipliers are exp(λ T) of the modes, and
    /// the Liouville identity holds. With gravity the period 2π/Ω is inferred.
    #[test]
    fn constant_rate_floquet_matches_exponentials() {
        let mut spec = ModelSpec::new("sprung-pendulum");
        spec.prescribe = vec![("theta".into(), "Omega*t".into())];
        spec.set = vec![("Omega".into(), 2.0)];
        let mut s = Session::load(&spec).unwrap();
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let p = s.params.clone();
        let rep = floquet(&mut s, &x0, &p, &FloquetSettings::default()).unwrap();
        assert!((rep.result.period - std::f64::consts::PI).abs() < 1e-12);
        assert!(
            rep.result.liouville_error() < 1e-8,
            "{}",
            rep.result.liouville_error()
        );
        // radial damping c/m = 2 zeta omega_n: det M = exp(-2 zeta omega_n T)
        let get = |n: &str| p[s.param_index(n).unwrap()];
        let wn = (get("k") / get("m")).sqrt();
        let det = (-2.0 * get("zeta") * wn * rep.result.period).exp();
        assert!(
            (rep.result.det_monodromy - det).abs() < 1e-8 * det,
            "{} vs {det}",
            rep.result.det_monodromy
        );
        let j = rep.json();
        assert_eq!(j["multipliers"].as_array().unwrap().len(), 2);
        assert!(j["stable"].as_bool().unwrap());
    }

    #[test]
    fn a_wrong_period_is_an_error() {
        let mut spec = ModelSpec::new("sprung-pendulum");
        spec.prescribe = vec![("theta".into(), "theta0*sin(omega*t)".into())];
        spec.set = vec![("theta0".into(), 0.3), ("omega".into(), 1.0)];
        let mut s = Session::load(&spec).unwrap();
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let p = s.params.clone();
        let st = FloquetSettings {
            period: Some(1.0),
            ..FloquetSettings::default()
        };
        assert!(floquet(&mut s, &x0, &p, &st).is_err());
        let st = FloquetSettings {
            period: Some(-1.0),
            ..FloquetSettings::default()
        };
        let e = floquet(&mut s, &x0, &p, &st).unwrap_err();
        assert!(e.to_string().contains("period"), "{e}");
    }
}
