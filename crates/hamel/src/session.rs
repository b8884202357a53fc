//! A model made ready for numeric work: loaded (built-in name or TOML path), built with the
//! user's parameter values and prescribed motions, derived by one method, compiled, and its
//! parameters bound strictly by name.
//!
//! ```text
//! ModelSpec --load/build--> hamel_mech::System --derive--> EquationsOfMotion --compile--> CompiledSystem
//! ```

use crate::period::{depends_on_time, PeriodError, PeriodicTerms};
use crate::system::{bind_parameters, BindError, CompiledSystem, SystemError};
use hamel_mech::{BuildOptions, EquationsOfMotion, MechError, Method, System};
use hamel_num::Dynamics;
use hamel_sym::{Context, ExprId, SymbolId};

/// What to load and how: the model, the derivation method, parameter values and prescribed
/// motions (as on the command line: `--set name=value`, `--prescribe 'theta=Omega*t'`).
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// A built-in model name or a path to a TOML model file.
    pub model: String,
    /// Derivation method (default Lagrange).
    pub method: Method,
    /// Parameter values (SI units), overriding the model file's.
    pub set: Vec<(String, f64)>,
    /// Prescribed motions `coordinate = expression in t`.
    pub prescribe: Vec<(String, String)>,
    /// Compile exact Jacobians (for Newton, implicit integration, Floquet).
    pub jacobian: bool,
}

impl ModelSpec {
    /// A spec for `model` with defaults: Lagrange, no overrides, exact Jacobians.
    pub fn new(model: impl Into<String>) -> ModelSpec {
        ModelSpec {
            model: model.into(),
            method: Method::Lagrange,
            set: Vec::new(),
            prescribe: Vec::new(),
            jacobian: true,
        }
    }
}

/// Anything that can go wrong between a model name and a runnable system.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error(transparent)]
    Mech(#[from] MechError),
    #[error(transparent)]
    System(#[from] SystemError),
    #[error("model `{model}`: {source}")]
    Bind {
        model: String,
        #[source]
        source: BindError,
    },
    #[error("unknown state name{} {} in the initial conditions (the states are: {})", if .unknown.len() > 1 { "s" } else { "" }, .unknown.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", "), .known.join(", "))]
    UnknownState {
        unknown: Vec<String>,
        known: Vec<String>,
    },
    #[error("initial value of `{name}` is {value}: expected a finite number")]
    BadInitial { name: String, value: f64 },
    #[error("unknown parameter `{name}` (the model's parameters are: {})", .known.join(", "))]
    UnknownParameter { name: String, known: Vec<String> },
    #[error(transparent)]
    Period(#[from] PeriodError),
}

/// A loaded, derived and compiled model with its parameters bound.
pub struct Session {
    /// The expression arena of this model.
    pub ctx: Context,
    /// The checked symbolic model.
    pub system: System,
    /// The equations of motion.
    pub eom: EquationsOfMotion,
    /// The compiled numeric system.
    pub compiled: CompiledSystem,
    /// Parameter values in the order of `compiled.param_names()` (SI units).
    pub params: Vec<f64>,
}

impl Session {
    /// Load, build, derive and compile `spec`.
    pub fn load(spec: &ModelSpec) -> Result<Session, SessionError> {
        let model = hamel_mech::builtin::load(&spec.model)?;
        let mut ctx = Context::new();
        let opts = BuildOptions {
            set: spec.set.clone(),
            prescribe: spec.prescribe.clone(),
        };
        let system = model.build(&mut ctx, &opts)?;
        let eom = hamel_mech::derive(&mut ctx, &system, spec.method)?;
        let compiled = CompiledSystem::new(&mut ctx, &eom, spec.jacobian)?;
        let names = compiled.param_names();
        let defaults = |n: &str| system.parameter(n).and_then(|p| p.value);
        // the build step has already applied and checked `--set`; bind what it produced, and
        // report parameters still without a value (introduced by a prescription, say)
        let overrides: Vec<(String, f64)> = spec
            .set
            .iter()
            .filter(|(k, _)| names.iter().any(|n| n == k))
            .cloned()
            .collect();
        let params = bind_parameters(&names, &defaults, &overrides).map_err(|source| {
            SessionError::Bind {
                model: eom.name.clone(),
                source,
            }
        })?;
        Ok(Session {
            ctx,
            system,
            eom,
            compiled,
            params,
        })
    }

    /// The model's display name.
    pub fn name(&self) -> &str {
        &self.eom.name
    }

    /// State names `[q..., u...]`.
    pub fn state_names(&self) -> Vec<String> {
        self.compiled.state_names()
    }

    /// Index of a parameter in [`Session::params`].
    pub fn param_index(&self, name: &str) -> Result<usize, SessionError> {
        let names = self.compiled.param_names();
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| SessionError::UnknownParameter {
                name: name.to_string(),
                known: names.clone(),
            })
    }

    /// The initial state from `name=value` pairs (coordinates and speeds by name, `r'` for a
    /// rate); unnamed states start at zero. Unknown names are reported all at once.
    pub fn initial_state(&self, initial: &[(String, f64)]) -> Result<Vec<f64>, SessionError> {
        let names = self.state_names();
        let mut x = vec![0.0; names.len()];
        let mut unknown = Vec::new();
        for (k, v) in initial {
            match names.iter().position(|n| n == k) {
                Some(i) => {
                    if !v.is_finite() {
                        return Err(SessionError::BadInitial {
                            name: k.clone(),
                            value: *v,
                        });
                    }
                    x[i] = *v
                }
                None => unknown.push(k.clone()),
            }
        }
        if unknown.is_empty() {
            Ok(x)
        } else {
            Err(SessionError::UnknownState {
                unknown,
                known: names,
            })
        }
    }

    /// All expressions the compiled right-hand side reads.
    fn rhs_expressions(&self) -> Vec<ExprId> {
        let mut v: Vec<ExprId> = self.eom.mass_matrix.iter().flatten().copied().collect();
        v.extend_from_slice(&self.eom.forcing);
        v.extend_from_slice(&self.eom.kinematics);
        v
    }

    /// Whether the equations depend explicitly on time (rheonomic: prescribed motion, or `t` in
    /// the model), i.e. have no equilibrium in general.
    pub fn is_time_dependent(&self) -> bool {
        depends_on_time(&self.ctx, &self.rhs_expressions())
    }

    /// Whether the equations, with parameter values `params`, change with time: structurally
    /// (no `t` in them: no), else checked numerically at a few states and times, so that a
    /// term like `m*g*cos(Omega*t)` with `g = 0` does not count.
    pub fn varies_in_time(&self, x0: &[f64], params: &[f64]) -> bool {
        if !self.is_time_dependent() {
            return false;
        }
        let n = self.compiled.nstates();
        let mut seed = 0x9e3779b97f4a7c15u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..3 {
            let x: Vec<f64> = x0
                .iter()
                .map(|v| v + 0.5 * (rnd() - 0.5) * (1.0 + v.abs()))
                .collect();
            let f0 = self.compiled.rhs(0.0, &x, params);
            for _ in 0..3 {
                let t = 10.0 * rnd() + 0.1;
                let f1 = self.compiled.rhs(t, &x, params);
                let scale = f0.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
                // a NaN difference counts as a change (`> ` would miss it)
                if (0..n).any(|i| {
                    (f1[i] - f0[i]).abs().partial_cmp(&(1e-12 * scale))
                        != Some(std::cmp::Ordering::Less)
                        && f1[i] != f0[i]
                }) {
                    return true;
                }
            }
        }
        false
    }

    /// The periodic functions of time in the equations (see [`crate::period`]).
    pub fn periodic_terms(&mut self) -> Result<PeriodicTerms, SessionError> {
        let roots = self.rhs_expressions();
        Ok(PeriodicTerms::of(&mut self.ctx, &roots)?)
    }

    /// The period (s) of the equations with `params` bound, from [`Session::periodic_terms`].
    pub fn period_of(&self, terms: &PeriodicTerms, params: &[f64]) -> Result<f64, SessionError> {
        let names = self.compiled.param_names();
        let ids: Vec<(SymbolId, f64)> = names
            .iter()
            .zip(params)
            .filter_map(|(n, v)| {
                self.ctx
                    .lookup(n)
                    .and_then(|e| self.ctx.symbol_id(e))
                    .map(|s| (s, *v))
            })
            .collect();
        let value = move |s: SymbolId| ids.iter().find(|(k, _)| *k == s).map(|(_, v)| *v);
        Ok(terms.period(&self.ctx, &value)?)
    }

    /// The period of the equations read off the expressions, with `params` bound.
    pub fn infer_period(&mut self, params: &[f64]) -> Result<f64, SessionError> {
        let terms = self.periodic_terms()?;
        self.period_of(&terms, params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sprung_pendulum_loads_and_runs() {
        let mut spec = ModelSpec::new("sprung-pendulum");
        spec.prescribe = vec![("theta".into(), "Omega*t".into())];
        spec.set = vec![("Omega".into(), 0.5)];
        let mut s = Session::load(&spec).unwrap();
        assert_eq!(s.compiled.ndof(), 1);
        assert!(s.is_time_dependent() || s.params.iter().all(|v| v.is_finite()));
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let dx = s.compiled.rhs(0.0, &x0, &s.params);
        assert!(dx.iter().all(|v| v.is_finite()));
        let p = s.params.clone();
        if s.is_time_dependent() {
            let t = s.infer_period(&p).unwrap();
            assert!((t - 2.0 * std::f64::consts::PI / 0.5).abs() < 1e-9, "{t}");
        }
    }

    #[test]
    fn a_prescription_parameter_must_be_set() {
        let mut spec = ModelSpec::new("sprung-pendulum");
        spec.prescribe = vec![("theta".into(), "Omega*t".into())];
        let e = Session::load(&spec).err().expect("Omega has no value");
        assert!(e.to_string().contains("Omega"), "{e}");
    }

    #[test]
    fn unknown_initial_state_names_are_listed() {
        let s = Session::load(&ModelSpec::new("sprung-pendulum")).unwrap();
        let e = s
            .initial_state(&[
                ("rr".into(), 1.0),
                ("theta'".into(), 0.1),
                ("zz".into(), 0.0),
            ])
            .unwrap_err();
        let m = e.to_string();
        assert!(m.contains("`rr`") && m.contains("`zz`"), "{m}");
    }
}
