//! Stability as a function of parameters: sweeps, boundaries and charts, for either stability
//! analysis — `modes` (eigenvalues about the equilibrium of time-invariant equations) or
//! `floquet` (multipliers of time-periodic equations).
//!
//! The scalar stability metric, positive on the unstable side:
//! - `modes`: the largest growth rate `max Re λ` (1/s);
//! - `floquet`: `ln max|μ| − ε` (growth per period), with `ε` (`floquet_margin`, default 1e-8)
//!   keeping undamped systems, whose stable multipliers sit on the unit circle to round-off,
//!   on the stable side.
//!
//! Boundaries are sign changes of the metric, bracketed on a sweep and refined by Brent to
//! 1e-8 relative, and classified: `flutter` (a complex pair of eigenvalues crosses the imaginary
//! axis), `divergence` (a real eigenvalue crosses zero), `parametric` (a Floquet multiplier
//! leaves the unit circle at +1, −1 or as a complex pair). Frequencies are in Hz.
//!
//! | setting | type | default | meaning |
//! |---|---|---|---|
//! | `equilibrium` | bool | true | modes: Newton for the equilibrium from the initial state at each parameter value (skipped when the equations are linear in the states: their state matrix does not depend on the state) |
//! | `period` | f64 | inferred | floquet: the period, else read off the equations at each parameter value |
//! | `rtol` | f64 | 1e-11 | floquet: relative tolerance of the variational integration |
//! | `floquet_margin` | f64 | 1e-8 | floquet: `ε` above |
//! | `samples` | usize | 201 | boundary: bracketing samples over the range |

use super::{check_option, AnalysisError};
use crate::period::PeriodicTerms;
use crate::plot::{
    plot_lines, plot_root_locus, plot_stability_chart, Axis, Curve, LineKind, LinePanel, PlotStyle,
    RootColouring, RootLocus, RootLocusPoint, ScalarGrid, StabilityChart,
};
use crate::results::{OutputDir, Table};
use crate::session::Session;
use hamel_num::boundary::{
    classify_multiplier, find_boundaries, BoundaryKind, BoundaryOptions, Crossing,
    StabilityIndicator,
};
use hamel_num::chart::chart;
use hamel_num::equilibrium::{equilibrium_exact, EquilibriumOptions};
use hamel_num::floquet::{floquet_with_jacobian, FloquetMethod, FloquetOptions, ShootingOptions};
use hamel_num::linalg::{Complex, DenseMatrix};
use hamel_num::modes::{modes_of_matrix_par, ModesOptions, ModesResult};
use hamel_num::ode::OdeOptions;
use hamel_num::sweep::{sweep, ParamRange};
use hamel_num::track::{match_modes, TrackOptions};
use hamel_num::{Dynamics, Jacobian};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which stability analysis a sweep, boundary or chart runs at each parameter value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StabilityKind {
    Modes,
    Floquet,
}

impl StabilityKind {
    /// Parse a command-line name.
    pub fn from_name(s: &str) -> Option<StabilityKind> {
        match s {
            "modes" => Some(StabilityKind::Modes),
            "floquet" => Some(StabilityKind::Floquet),
            _ => None,
        }
    }
}

fn yes() -> bool {
    true
}
fn default_rtol() -> f64 {
    1e-11
}
fn default_margin() -> f64 {
    1e-8
}

/// Settings of the per-point analysis (see the module table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSettings {
    #[serde(default = "yes")]
    pub equilibrium: bool,
    #[serde(default)]
    pub period: Option<f64>,
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    #[serde(default = "default_margin")]
    pub floquet_margin: f64,
}

impl Default for PointSettings {
    fn default() -> Self {
        PointSettings {
            equilibrium: true,
            period: None,
            rtol: default_rtol(),
            floquet_margin: default_margin(),
        }
    }
}

/// The stability analysis at one point of parameter space.
#[derive(Clone, Debug)]
pub enum PointResult {
    Modes(ModesResult),
    Floquet {
        period: f64,
        multipliers: Vec<Complex>,
        max_abs: f64,
    },
}

/// Evaluates the stability analysis at any parameter vector; shareable across threads.
pub struct Evaluator<'a> {
    session: &'a Session,
    x0: Vec<f64>,
    kind: StabilityKind,
    settings: PointSettings,
    periodic: Option<PeriodicTerms>,
    linear: bool,
}

impl<'a> Evaluator<'a> {
    /// Prepare `kind` for `session` (period terms are read off the equations once).
    pub fn new(
        session: &'a mut Session,
        x0: &[f64],
        kind: StabilityKind,
        settings: &PointSettings,
    ) -> Result<Evaluator<'a>, AnalysisError> {
        check_option(
            "rtol",
            settings.rtol,
            settings.rtol > 0.0,
            "a positive tolerance",
        )?;
        check_option(
            "floquet_margin",
            settings.floquet_margin,
            settings.floquet_margin >= 0.0,
            "a non-negative margin",
        )?;
        let periodic = match (kind, settings.period) {
            (StabilityKind::Floquet, None) => Some(session.periodic_terms()?),
            (StabilityKind::Floquet, Some(t)) => {
                check_option("period", t, t > 0.0, "a positive period (s)")?;
                None
            }
            (StabilityKind::Modes, _) => {
                if session.varies_in_time(x0, &session.params) {
                    return Err(AnalysisError::TimeDependent {
                        model: session.name().to_string(),
                    });
                }
                None
            }
        };
        let session: &'a Session = session;
        let linear = session.compiled.linear_in_states().unwrap_or(false);
        Ok(Evaluator {
            session,
            x0: x0.to_vec(),
            kind,
            settings: settings.clone(),
            periodic,
            linear,
        })
    }

    /// The model's name.
    pub fn model(&self) -> &str {
        self.session.name()
    }

    /// The analysis at parameter vector `p`.
    pub fn at(&self, p: &[f64]) -> Result<PointResult, AnalysisError> {
        let sys = &self.session.compiled;
        let model = || self.session.name().to_string();
        match self.kind {
            StabilityKind::Modes => {
                if self.session.varies_in_time(&self.x0, p) {
                    return Err(AnalysisError::TimeDependent { model: model() });
                }
                sys.check_mass_matrix(0.0, &self.x0, p)
                    .map_err(|e| AnalysisError::Session(e.into()))?;
                let x = if self.settings.equilibrium && !self.linear {
                    equilibrium_exact(sys, &self.x0, p, &EquilibriumOptions::default())
                        .map_err(|source| AnalysisError::Equilibrium {
                            model: model(),
                            source,
                        })?
                        .x
                } else {
                    self.x0.clone()
                };
                let n = sys.nstates();
                let mut a = DenseMatrix::zeros(n, n);
                sys.jacobian_into(0.0, &x, p, &mut a.data);
                let r = modes_of_matrix_par(
                    &a,
                    &sys.state_names(),
                    &ModesOptions::default(),
                    faer::Par::Seq,
                )
                .map_err(|source| AnalysisError::Modes {
                    model: model(),
                    source,
                })?;
                Ok(PointResult::Modes(r))
            }
            StabilityKind::Floquet => {
                let period = match (&self.periodic, self.settings.period) {
                    (_, Some(t)) => t,
                    (Some(terms), None) => self.session.period_of(terms, p)?,
                    (None, None) => unreachable!("period terms prepared in new()"),
                };
                let opts = FloquetOptions {
                    period,
                    method: FloquetMethod::Adaptive(OdeOptions {
                        rtol: self.settings.rtol,
                        atol: self.settings.rtol * 1e-2,
                        max_steps: 1_000_000,
                        ..OdeOptions::default()
                    }),
                    linear_in_states: self.linear,
                    shooting: (!self.linear).then(ShootingOptions::default),
                    // a period the user gave must be a period of the equations at this point
                    check_period: self.settings.period.is_some(),
                    stability_tol: 1e-6,
                };
                let r = floquet_with_jacobian(sys, &self.x0, p, &opts).map_err(|source| {
                    AnalysisError::Floquet {
                        model: model(),
                        source,
                    }
                })?;
                Ok(PointResult::Floquet {
                    period,
                    multipliers: r.multipliers.iter().map(|&z| Complex::from(z)).collect(),
                    max_abs: r.max_abs_multiplier,
                })
            }
        }
    }

    /// The stability metric (positive = unstable) of a point result.
    pub fn metric(&self, r: &PointResult) -> f64 {
        match r {
            // the modal analysis' own marginal band: Re λ within it is neutral, not unstable, so
            // round-off on an undamped mode (Re λ ~ 1e-16) does not make boundaries
            PointResult::Modes(m) => m.max_growth_rate - m.tolerance,
            PointResult::Floquet { max_abs, .. } => max_abs.ln() - self.settings.floquet_margin,
        }
    }

    /// Classify the critical root of a point result on a boundary (frequency in rad/s).
    pub fn classify(&self, r: &PointResult) -> Crossing {
        match r {
            PointResult::Modes(m) => {
                let crit = m
                    .modes
                    .iter()
                    .max_by(|a, b| a.eigenvalue.re.total_cmp(&b.eigenvalue.re));
                match crit {
                    Some(c) if c.is_real => Crossing {
                        kind: BoundaryKind::Divergence,
                        frequency_rad_s: Some(0.0),
                    },
                    Some(c) => Crossing {
                        kind: BoundaryKind::Flutter,
                        frequency_rad_s: Some(c.eigenvalue.im.abs()),
                    },
                    None => Crossing {
                        kind: BoundaryKind::Unclassified,
                        frequency_rad_s: None,
                    },
                }
            }
            PointResult::Floquet {
                period,
                multipliers,
                ..
            } => {
                let crit = multipliers
                    .iter()
                    .max_by(|a, b| a.abs().total_cmp(&b.abs()))
                    .copied()
                    .unwrap_or_default();
                let kind = classify_multiplier(crit.re, crit.im, 1e-4 * crit.abs().max(1.0));
                // the response frequency of the critical Floquet solution: arg(μ)/T (π/T for a
                // −1 multiplier: period doubling)
                let w = crit.im.atan2(crit.re).abs() / period;
                Crossing {
                    kind,
                    frequency_rad_s: Some(w),
                }
            }
        }
    }
}

/// A one-parameter sweep of a stability analysis.
#[derive(Clone, Debug)]
pub struct StabilitySweep {
    pub model: String,
    pub parameter: String,
    pub values: Vec<f64>,
    pub points: Vec<PointResult>,
    pub metric: Vec<f64>,
}

/// Sweep `param` over `range`, in parallel; modes are tracked across steps by eigenvector
/// correlation (MAC) and eigenvalue proximity.
pub fn stability_sweep(
    eval: &Evaluator<'_>,
    params: &[f64],
    param: &str,
    range: &ParamRange,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> Result<StabilitySweep, AnalysisError> {
    let k = eval.session.param_index(param)?;
    let mut points = sweep(
        param,
        range,
        || params.to_vec(),
        |pw, _i, v| {
            pw[k] = v;
            eval.at(pw)
        },
        progress,
    )
    .map_err(|e| sweep_error(e, eval.model()))?;
    // track modes from step to step
    for s in 1..points.len() {
        let (head, tail) = points.split_at_mut(s);
        if let (PointResult::Modes(prev), PointResult::Modes(next)) = (&head[s - 1], &mut tail[0]) {
            let pv: Vec<Complex> = prev.modes.iter().map(|m| m.eigenvalue).collect();
            let ps: Vec<Vec<Complex>> = prev.modes.iter().map(|m| m.shape.clone()).collect();
            let nv: Vec<Complex> = next.modes.iter().map(|m| m.eigenvalue).collect();
            let ns: Vec<Vec<Complex>> = next.modes.iter().map(|m| m.shape.clone()).collect();
            let perm = match_modes(&pv, &ps, &nv, &ns, &TrackOptions::default());
            let mut slots: Vec<Option<_>> = std::mem::take(&mut next.modes)
                .into_iter()
                .map(Some)
                .collect();
            next.modes = perm
                .iter()
                .map(|&j| slots[j].take().expect("assignment is a permutation"))
                .collect();
        }
    }
    let metric = points.iter().map(|p| eval.metric(p)).collect();
    Ok(StabilitySweep {
        model: eval.model().to_string(),
        parameter: param.to_string(),
        values: range.values(),
        points,
        metric,
    })
}

fn sweep_error(e: hamel_num::sweep::SweepError<AnalysisError>, model: &str) -> AnalysisError {
    match e {
        hamel_num::sweep::SweepError::Range(r) => AnalysisError::BadOption {
            name: "range".into(),
            value: String::new(),
            expected: r.to_string(),
        },
        hamel_num::sweep::SweepError::Point {
            parameter,
            value,
            source,
            ..
        } => AnalysisError::AtPoint {
            model: model.to_string(),
            at: format!("{parameter} = {value}"),
            source: Box::new(source),
        },
    }
}

impl StabilitySweep {
    /// The sweep as a table: parameter, metric, and per mode/multiplier its values.
    pub fn table(&self) -> Table {
        let mut t = Table::new()
            .comment(format!(
                "stability sweep of {} over {}",
                self.model, self.parameter
            ))
            .column(&self.parameter, "", self.values.clone())
            .column("metric", "", self.metric.clone());
        match self.points.first() {
            Some(PointResult::Modes(m0)) => {
                for j in 0..m0.modes.len() {
                    let get = |f: &dyn Fn(&hamel_num::modes::Mode) -> f64| -> Vec<f64> {
                        self.points
                            .iter()
                            .map(|p| match p {
                                PointResult::Modes(m) => m.modes.get(j).map(f).unwrap_or(f64::NAN),
                                _ => f64::NAN,
                            })
                            .collect()
                    };
                    t = t
                        .column(format!("re_{}", j + 1), "1/s", get(&|m| m.eigenvalue.re))
                        .column(format!("im_{}", j + 1), "rad/s", get(&|m| m.eigenvalue.im))
                        .column(
                            format!("frequency_{}", j + 1),
                            "Hz",
                            get(&|m| m.damped_frequency_hz),
                        )
                        .column(
                            format!("damping_ratio_{}", j + 1),
                            "",
                            get(&|m| m.damping_ratio),
                        );
                }
            }
            Some(PointResult::Floquet { multipliers, .. }) => {
                let n = multipliers.len();
                let col = |f: &dyn Fn(&PointResult) -> f64| -> Vec<f64> {
                    self.points.iter().map(f).collect()
                };
                t = t
                    .column(
                        "period",
                        "s",
                        col(&|p| match p {
                            PointResult::Floquet { period, .. } => *period,
                            _ => f64::NAN,
                        }),
                    )
                    .column(
                        "max_abs_multiplier",
                        "",
                        col(&|p| match p {
                            PointResult::Floquet { max_abs, .. } => *max_abs,
                            _ => f64::NAN,
                        }),
                    );
                for j in 0..n {
                    let get = |f: &dyn Fn(Complex) -> f64| -> Vec<f64> {
                        self.points
                            .iter()
                            .map(|p| match p {
                                PointResult::Floquet { multipliers, .. } => {
                                    multipliers.get(j).map(|z| f(*z)).unwrap_or(f64::NAN)
                                }
                                _ => f64::NAN,
                            })
                            .collect()
                    };
                    t = t
                        .column(format!("mu_re_{}", j + 1), "", get(&|z| z.re))
                        .column(format!("mu_im_{}", j + 1), "", get(&|z| z.im));
                }
            }
            None => {}
        }
        t
    }

    /// Write `STEM.csv` and plots: root locus (`STEM-locus`), frequency and damping against
    /// the parameter (`STEM-frequency`) for modes; max |μ| against the parameter for Floquet.
    pub fn write(&self, out: &OutputDir, stem: &str) -> Result<(), AnalysisError> {
        let table = self.table();
        out.write_csv(&format!("{stem}.csv"), &table)?;
        let style = PlotStyle::default();
        let title = format!("{}: sweep of {}", self.model, self.parameter);
        match self.points.first() {
            Some(PointResult::Modes(m0)) => {
                let mut pts = Vec::new();
                for (k, p) in self.points.iter().enumerate() {
                    if let PointResult::Modes(m) = p {
                        for (j, md) in m.modes.iter().enumerate() {
                            pts.push(RootLocusPoint {
                                real: md.eigenvalue.re,
                                imag: md.eigenvalue.im,
                                parameter: self.values[k],
                                mode: j,
                            });
                        }
                    }
                }
                let locus = RootLocus::new(
                    &pts,
                    RootColouring::Parameter(Axis::new(self.parameter.clone(), "")),
                );
                for ext in ["png", "svg"] {
                    plot_root_locus(
                        out.file_path(&format!("{stem}-locus.{ext}"))?,
                        &title,
                        &locus,
                        &style,
                    )?;
                }
                let nm = m0.modes.len();
                let freq: Vec<Vec<f64>> = (0..nm)
                    .map(|j| {
                        table
                            .get(&format!("frequency_{}", j + 1))
                            .map(|c| c.values.clone())
                            .unwrap_or_default()
                    })
                    .collect();
                let damp: Vec<Vec<f64>> = (0..nm)
                    .map(|j| {
                        table
                            .get(&format!("damping_ratio_{}", j + 1))
                            .map(|c| c.values.clone())
                            .unwrap_or_default()
                    })
                    .collect();
                // one curve per conjugate pair / real root: keep the modes with Im >= 0
                let keep: Vec<usize> = (0..nm)
                    .filter(|&j| m0.modes[j].eigenvalue.im >= 0.0)
                    .collect();
                let freq_curves: Vec<Curve<'_>> = keep
                    .iter()
                    .map(|&j| Curve::new(format!("mode {}", j + 1), &self.values, &freq[j]))
                    .collect();
                let damp_curves: Vec<Curve<'_>> = keep
                    .iter()
                    .map(|&j| Curve::new(format!("mode {}", j + 1), &self.values, &damp[j]))
                    .collect();
                let panels = vec![
                    LinePanel {
                        title: "frequency".into(),
                        x_axis: Axis::new(self.parameter.clone(), ""),
                        y_axis: Axis::new("damped frequency", "Hz"),
                        curves: freq_curves,
                        reference_y: vec![],
                        reference_x: vec![],
                    },
                    LinePanel {
                        title: "damping".into(),
                        x_axis: Axis::new(self.parameter.clone(), ""),
                        y_axis: Axis::new("damping ratio", ""),
                        curves: damp_curves,
                        reference_y: vec![0.0],
                        reference_x: vec![],
                    },
                ];
                for ext in ["png", "svg"] {
                    plot_lines(
                        out.file_path(&format!("{stem}-frequency.{ext}"))?,
                        &title,
                        &panels,
                        &style,
                    )?;
                }
            }
            Some(PointResult::Floquet { .. }) => {
                let mx = table
                    .get("max_abs_multiplier")
                    .map(|c| c.values.clone())
                    .unwrap_or_default();
                let panels = vec![LinePanel {
                    title: "largest Floquet multiplier".into(),
                    x_axis: Axis::new(self.parameter.clone(), ""),
                    y_axis: Axis::new("max |μ|", ""),
                    curves: vec![Curve::new("max |μ|", &self.values, &mx).kind(LineKind::Solid)],
                    reference_y: vec![1.0],
                    reference_x: vec![],
                }];
                for ext in ["png", "svg"] {
                    plot_lines(
                        out.file_path(&format!("{stem}-multipliers.{ext}"))?,
                        &title,
                        &panels,
                        &style,
                    )?;
                }
            }
            None => {}
        }
        Ok(())
    }
}

/// One stability boundary in the contract's JSON shape.
#[derive(Clone, Debug, Serialize)]
pub struct BoundaryCrossing {
    /// Parameter value at the boundary.
    pub value: f64,
    /// `flutter`, `divergence` or `parametric`.
    pub kind: String,
    /// Frequency of the critical root (Hz).
    pub frequency: f64,
    /// Finer classification (`parametric+1`, `parametric-1`, `parametric-complex`).
    pub detail: String,
    /// `destabilising` or `restabilising` as the parameter increases.
    pub direction: String,
}

/// All boundaries of one parameter range.
#[derive(Clone, Debug, Serialize)]
pub struct BoundaryReport {
    pub model: String,
    pub parameter: String,
    pub lo: f64,
    pub hi: f64,
    pub crossings: Vec<BoundaryCrossing>,
}

struct Indicator<'e, 'a> {
    eval: &'e Evaluator<'a>,
    params: Vec<f64>,
    k: usize,
    name: String,
}

impl Indicator<'_, '_> {
    fn point(&self, v: f64) -> Result<PointResult, AnalysisError> {
        let mut p = self.params.clone();
        p[self.k] = v;
        self.eval.at(&p)
    }
}

/// Boxed analysis error so it is `Send + Sync` for the boundary finder.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PointFailure(String);

impl StabilityIndicator for Indicator<'_, '_> {
    type Error = PointFailure;
    fn channels(&self) -> usize {
        1
    }
    fn parameter_name(&self) -> String {
        self.name.clone()
    }
    fn evaluate(&self, value: f64, out: &mut [f64]) -> Result<(), PointFailure> {
        let r = self
            .point(value)
            .map_err(|e| PointFailure(format!("at {} = {value}: {e}", self.name)))?;
        out[0] = self.eval.metric(&r);
        Ok(())
    }
    fn classify(&self, _channel: usize, value: f64) -> Result<Crossing, PointFailure> {
        let r = self
            .point(value)
            .map_err(|e| PointFailure(format!("at {} = {value}: {e}", self.name)))?;
        Ok(self.eval.classify(&r))
    }
}

/// Every value of `param` in `[lo, hi]` where stability changes, refined and classified.
pub fn stability_boundaries(
    eval: &Evaluator<'_>,
    params: &[f64],
    param: &str,
    lo: f64,
    hi: f64,
    opts: &BoundaryOptions,
) -> Result<BoundaryReport, AnalysisError> {
    let k = eval.session.param_index(param)?;
    let ind = Indicator {
        eval,
        params: params.to_vec(),
        k,
        name: param.to_string(),
    };
    let res = find_boundaries(&ind, lo, hi, opts).map_err(|e| AnalysisError::BadOption {
        name: format!("boundary search over {param}"),
        value: format!("{lo}:{hi}"),
        expected: e.to_string(),
    })?;
    let crossings = res
        .boundaries
        .iter()
        .map(|b| {
            let (kind, detail) = match b.kind {
                BoundaryKind::Flutter => ("flutter", "flutter"),
                BoundaryKind::Divergence => ("divergence", "divergence"),
                BoundaryKind::ParametricPlusOne => ("parametric", "parametric+1"),
                BoundaryKind::ParametricMinusOne => ("parametric", "parametric-1"),
                BoundaryKind::ParametricComplex => ("parametric", "parametric-complex"),
                BoundaryKind::Unclassified => ("unclassified", "unclassified"),
            };
            BoundaryCrossing {
                value: b.value,
                kind: kind.to_string(),
                frequency: b.frequency_rad_s.unwrap_or(f64::NAN) / (2.0 * PI),
                detail: detail.to_string(),
                direction: match b.direction {
                    hamel_num::boundary::Direction::Destabilising => "destabilising",
                    hamel_num::boundary::Direction::Restabilising => "restabilising",
                }
                .to_string(),
            }
        })
        .collect();
    Ok(BoundaryReport {
        model: eval.model().to_string(),
        parameter: param.to_string(),
        lo,
        hi,
        crossings,
    })
}

impl BoundaryReport {
    /// `{"crossings": [{"value": v, "kind": "flutter|divergence|parametric", "frequency": f}, ...], ...}`.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "parameter": self.parameter,
            "range": [self.lo, self.hi],
            "crossings": self.crossings,
        })
    }
}

/// A stability chart over two parameters.
#[derive(Clone, Debug)]
pub struct StabilityChartResult {
    pub model: String,
    pub kind: StabilityKind,
    pub chart: hamel_num::chart::Chart,
}

/// Evaluate the metric on the grid `x × y` (parallel over cells).
pub fn stability_chart(
    eval: &Evaluator<'_>,
    params: &[f64],
    x: (&str, &ParamRange),
    y: (&str, &ParamRange),
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> Result<StabilityChartResult, AnalysisError> {
    let kx = eval.session.param_index(x.0)?;
    let ky = eval.session.param_index(y.0)?;
    let c = chart(
        x.0,
        x.1,
        y.0,
        y.1,
        |xv, yv| {
            let mut p = params.to_vec();
            p[kx] = xv;
            p[ky] = yv;
            eval.at(&p).map(|r| eval.metric(&r))
        },
        progress,
    )
    .map_err(|e| match e {
        hamel_num::chart::ChartError::Point {
            x_parameter,
            y_parameter,
            x,
            y,
            source,
        } => AnalysisError::AtPoint {
            model: eval.model().to_string(),
            at: format!("{x_parameter} = {x}, {y_parameter} = {y}"),
            source: Box::new(source),
        },
        other => AnalysisError::BadOption {
            name: "chart".into(),
            value: String::new(),
            expected: other.to_string(),
        },
    })?;
    Ok(StabilityChartResult {
        model: eval.model().to_string(),
        kind: eval.kind,
        chart: c,
    })
}

impl StabilityChartResult {
    /// Fraction of cells on the stable side.
    pub fn stable_fraction(&self) -> f64 {
        let v = &self.chart.values;
        v.iter().filter(|m| **m < 0.0).count() as f64 / v.len().max(1) as f64
    }

    /// Write `STEM.csv` (x, y, metric per cell, stable flag) and `STEM.png`/`.svg` (the map with
    /// the traced boundaries), plus `STEM-boundaries.csv` (polylines).
    pub fn write(&self, out: &OutputDir, stem: &str) -> Result<(), AnalysisError> {
        self.write_with(out, stem, &[])
    }

    /// As [`StabilityChartResult::write`], drawing extra named curves over the map.
    pub fn write_with(
        &self,
        out: &OutputDir,
        stem: &str,
        extra: &[(String, Vec<f64>, Vec<f64>)],
    ) -> Result<(), AnalysisError> {
        let c = &self.chart;
        let (nx, ny) = (c.x.len(), c.y.len());
        let mut xs = Vec::with_capacity(nx * ny);
        let mut ys = Vec::with_capacity(nx * ny);
        let mut stable = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                xs.push(c.x[i]);
                ys.push(c.y[j]);
                stable.push(if c.value(i, j) < 0.0 { 1.0 } else { 0.0 });
            }
        }
        let metric_name = match self.kind {
            StabilityKind::Modes => "max_growth_rate",
            StabilityKind::Floquet => "log_max_multiplier",
        };
        let t = Table::new()
            .comment(format!("stability chart of {}", self.model))
            .comment(format!("metric: {metric_name} (positive = unstable)"))
            .column(&c.x_parameter, "", xs)
            .column(&c.y_parameter, "", ys)
            .column(metric_name, "", c.values.clone())
            .column("stable", "", stable);
        out.write_csv(&format!("{stem}.csv"), &t)?;
        let lines = c.boundaries(0.0);
        let mut bx = Vec::new();
        let mut by = Vec::new();
        let mut bid = Vec::new();
        for (k, l) in lines.iter().enumerate() {
            for p in &l.points {
                bx.push(p[0]);
                by.push(p[1]);
                bid.push(k as f64);
            }
        }
        let bt = Table::new()
            .comment("traced stability boundaries (marching squares on metric = 0)")
            .column("curve", "", bid)
            .column(&c.x_parameter, "", bx)
            .column(&c.y_parameter, "", by);
        out.write_csv(&format!("{stem}-boundaries.csv"), &bt)?;
        let coords: Vec<(Vec<f64>, Vec<f64>)> = lines
            .iter()
            .map(|l| {
                (
                    l.points.iter().map(|p| p[0]).collect(),
                    l.points.iter().map(|p| p[1]).collect(),
                )
            })
            .collect();
        let mut curves: Vec<Curve<'_>> = coords
            .iter()
            .map(|(x, y)| Curve::new("traced boundary", x, y))
            .collect();
        for (name, x, y) in extra {
            curves.push(Curve::new(name.clone(), x, y).kind(LineKind::Dashed));
        }
        let chart = StabilityChart {
            x_axis: Axis::new(c.x_parameter.clone(), ""),
            y_axis: Axis::new(c.y_parameter.clone(), ""),
            grid: ScalarGrid {
                x: &c.x,
                y: &c.y,
                values: &c.values,
            },
            value_axis: Axis::new(metric_name, ""),
            neutral: 0.0,
            colour_limit: None,
            curves,
            stable_label: "stable".into(),
            unstable_label: "unstable".into(),
        };
        let title = format!("{}: stability chart", self.model);
        for ext in ["png", "svg"] {
            plot_stability_chart(
                out.file_path(&format!("{stem}.{ext}"))?,
                &title,
                &chart,
                &PlotStyle::default(),
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::ModelSpec;

    fn spun(omega: f64) -> Session {
        let mut spec = ModelSpec::new("sprung-pendulum");
        spec.prescribe = vec![("theta".into(), "Omega*t".into())];
        spec.set = vec![("Omega".into(), omega), ("g".into(), 0.0)];
        Session::load(&spec).unwrap()
    }

    /// Divergence of the spun pendulum at Ω = ω_n = sqrt(k/m), found to 1e-8 relative.
    #[test]
    fn spun_pendulum_diverges_at_the_radial_frequency() {
        let mut s = spun(1.0);
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let p = s.params.clone();
        let wn = (p[s.param_index("k").unwrap()] / p[s.param_index("m").unwrap()]).sqrt();
        let ev =
            Evaluator::new(&mut s, &x0, StabilityKind::Modes, &PointSettings::default()).unwrap();
        let rep =
            stability_boundaries(&ev, &p, "Omega", 0.0, 2.0 * wn, &BoundaryOptions::default())
                .unwrap();
        assert_eq!(rep.crossings.len(), 1, "{:?}", rep.crossings);
        let c = &rep.crossings[0];
        assert_eq!(c.kind, "divergence");
        assert!((c.value - wn).abs() < 1e-8 * wn, "{} vs {wn}", c.value);
        let j = rep.json();
        assert_eq!(j["crossings"][0]["kind"], "divergence");
    }

    #[test]
    fn sweep_tracks_and_reports_the_effective_frequency() {
        let mut s = spun(1.0);
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let p = s.params.clone();
        let (k, m) = (
            p[s.param_index("k").unwrap()],
            p[s.param_index("m").unwrap()],
        );
        let ev =
            Evaluator::new(&mut s, &x0, StabilityKind::Modes, &PointSettings::default()).unwrap();
        let range = ParamRange::new(0.0, 5.0, 11);
        let sw = stability_sweep(&ev, &p, "Omega", &range, None).unwrap();
        for (i, pt) in sw.points.iter().enumerate() {
            let om = sw.values[i];
            let PointResult::Modes(r) = pt else { panic!() };
            // |λ|² = k/m − Ω² for the undamped-part natural frequency of m r'' + c r' + (k − mΩ²) r
            let wn2 = r.modes[0].natural_frequency_rad_s.powi(2);
            assert!(
                (wn2 - (k / m - om * om)).abs() < 1e-8 * k / m,
                "Ω = {om}: {wn2}"
            );
        }
        assert!(sw.table().rows() == 11);
    }

    #[test]
    fn empty_or_bad_ranges_are_errors() {
        let mut s = spun(1.0);
        let x0 = s.initial_state(&[("r".into(), 1.0)]).unwrap();
        let p = s.params.clone();
        let ev =
            Evaluator::new(&mut s, &x0, StabilityKind::Modes, &PointSettings::default()).unwrap();
        assert!(stability_sweep(&ev, &p, "Omega", &ParamRange::new(0.0, 1.0, 0), None).is_err());
        assert!(stability_sweep(&ev, &p, "nope", &ParamRange::new(0.0, 1.0, 3), None).is_err());
        assert!(
            stability_boundaries(&ev, &p, "Omega", 1.0, 1.0, &BoundaryOptions::default()).is_err()
        );
    }
}
