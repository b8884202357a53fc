//! Case files: a model, its parameter values, and a list of analyses with their options,
//! run in order by `hamel run CASE.toml`. Every result and plot goes into one output folder,
//! which appears whole or not at all (never over an existing one without `force`).
//!
//! ```toml
//! name = "spun-pendulum"          # output folder name (default: the file stem)
//! description = "..."
//! model = "sprung-pendulum"       # a built-in name or a TOML path relative to this file
//! method = "lagrange"             # lagrange | whittaker | olsen | quasi (optional)
//! [set]                           # parameter values (SI), for every analysis
//! g = 0.0
//! [prescribe]                     # prescribed motions
//! theta = "Omega*t"
//! [initial]                       # initial state (unnamed states start at 0)
//! r = 1.0
//!
//! [[analysis]]
//! kind = "boundary"               # simulate | modes | floquet | sweep | boundary | chart
//! name = "divergence"             # output file stem (default: KIND-INDEX)
//! stability = "modes"             # sweep/boundary/chart: modes | floquet
//! vary = "Omega=0:20"             # boundary: NAME=LO:HI; sweep: NAME=START:STOP:COUNT
//! set = { Omega = 1.0 }           # per-analysis overrides: set, prescribe, initial, model, method
//! ```
//!
//! Per kind, the keys that apply (others are an error naming the key):
//!
//! | kind | keys |
//! |---|---|
//! | simulate | `t_end` (required), `t_start`, `integrator` (dop853, dopri5, radau5), `rtol`, `atol`, `samples` |
//! | modes | `equilibrium` |
//! | floquet | `period`, `rtol` |
//! | sweep | `stability`, `vary` (NAME=START:STOP:COUNT), `period`, `rtol`, `equilibrium` |
//! | boundary | `stability`, `vary` (NAME=LO:HI), `samples`, `period`, `rtol`, `equilibrium` |
//! | chart | `stability`, `x`, `y` (NAME=START:STOP:COUNT), `period`, `rtol`, `equilibrium`, `trace` |
//! | boundary_curve | `stability`, `over` (outer NAME=START:STOP:COUNT), `vary` (inner NAME=LO:HI), `samples`, `tie`, `reference`, `period`, `rtol`, `equilibrium` |
//! | linear_form | `frequency` (an expression: print the Mathieu form a, q, mu in tau = frequency*t) |
//! | compare | `runs` (each `label`, `panel`, and `set`/`prescribe`/`initial`/`model` overrides), `state`, `columns`, `t_end`, `t_start`, `integrator`, `rtol`, `atol`, `samples` |
//!
//! `chart` with `trace = "X=START:STOP:COUNT"` also traces the boundaries in the chart's y
//! parameter at each of those x values (a `boundary_curve` over the y range) and draws them
//! over the map; `boundary_curve` and `compare` are in [`crate::analysis::compose`]:
//!
//! ```toml
//! [[analysis]]
//! kind = "boundary_curve"
//! stability = "floquet"
//! over = "rho=0.05:2:79"              # outer parameter
//! vary = "theta0=0.001:2.5"           # inner parameter, searched at each outer value
//! tie = { zeta = "0.01/rho" }         # parameters set from the outer one
//! reference = { "first order" = "sqrt(4*(rho^2-1)/3)" }
//!
//! [[analysis]]
//! kind = "compare"
//! state = "r"
//! columns = 2
//! t_end = 60.0
//! runs = [ { label = "0.53 rad", panel = "nonlinear", set = { theta0 = 0.53 } } ]
//! ```

use crate::analysis::compose::{
    boundary_curve, compare, linear_form, BoundaryCurveSpec, CompareRun,
};
use crate::analysis::floquet::{floquet, FloquetSettings};
use crate::analysis::modes::{modes, ModesSettings};
use crate::analysis::simulate::{simulate, OdeMethod, SimulateOptions};
use crate::analysis::stability::{
    stability_boundaries, stability_chart, stability_sweep, Evaluator, PointSettings, StabilityKind,
};
use crate::analysis::AnalysisError;
use crate::results::{OutputDir, OutputError};
use crate::session::{ModelSpec, Session};
use crate::spec::{parse_interval, parse_range, SpecError};
use hamel_mech::Method;
use hamel_num::boundary::BoundaryOptions;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Errors of a case run. Each names the case file and, where it applies, the analysis.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file `{path}`: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("case file `{path}`: {message}")]
    Parse { path: String, message: String },
    #[error("case file `{path}`, analysis {index} (`{name}`): {message}")]
    Invalid {
        path: String,
        index: usize,
        name: String,
        message: String,
    },
    #[error("case file `{path}`, analysis {index} (`{name}`): {source}")]
    Analysis {
        path: String,
        index: usize,
        name: String,
        #[source]
        source: AnalysisError,
    },
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Model-level settings, at the top of a case and as per-analysis overrides.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    model: Option<String>,
    method: Option<String>,
    #[serde(default)]
    set: BTreeMap<String, f64>,
    #[serde(default)]
    prescribe: BTreeMap<String, String>,
    #[serde(default)]
    initial: BTreeMap<String, f64>,
}

/// One `[[analysis]]` entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisEntry {
    pub kind: String,
    pub name: Option<String>,
    model: Option<String>,
    method: Option<String>,
    #[serde(default)]
    set: BTreeMap<String, f64>,
    #[serde(default)]
    prescribe: BTreeMap<String, String>,
    #[serde(default)]
    initial: BTreeMap<String, f64>,
    t_end: Option<f64>,
    t_start: Option<f64>,
    integrator: Option<String>,
    rtol: Option<f64>,
    atol: Option<f64>,
    samples: Option<usize>,
    period: Option<f64>,
    equilibrium: Option<bool>,
    stability: Option<String>,
    vary: Option<String>,
    x: Option<String>,
    y: Option<String>,
    // composed analyses (crate::analysis::compose)
    trace: Option<String>,
    over: Option<String>,
    #[serde(default)]
    tie: BTreeMap<String, String>,
    #[serde(default)]
    reference: BTreeMap<String, String>,
    #[serde(default)]
    runs: Vec<RunEntry>,
    state: Option<String>,
    columns: Option<usize>,
    frequency: Option<String>,
}

/// One simulation of a `compare` analysis.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunEntry {
    label: String,
    #[serde(default)]
    panel: String,
    model: Option<String>,
    #[serde(default)]
    set: BTreeMap<String, f64>,
    #[serde(default)]
    prescribe: BTreeMap<String, String>,
    #[serde(default)]
    initial: BTreeMap<String, f64>,
}

/// A parsed case file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: Option<String>,
    pub description: Option<String>,
    model: String,
    method: Option<String>,
    #[serde(default)]
    set: BTreeMap<String, f64>,
    #[serde(default)]
    prescribe: BTreeMap<String, String>,
    #[serde(default)]
    initial: BTreeMap<String, f64>,
    #[serde(default, rename = "analysis")]
    pub analyses: Vec<AnalysisEntry>,
    #[serde(skip)]
    path: PathBuf,
}

/// One line of the run summary.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SummaryRow {
    pub name: String,
    pub kind: String,
    pub result: String,
    pub seconds: f64,
}

/// What a run produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CaseSummary {
    pub case: String,
    pub output: PathBuf,
    pub rows: Vec<SummaryRow>,
}

impl CaseSummary {
    /// A fixed-width table for the terminal.
    pub fn table(&self) -> String {
        let w = self
            .rows
            .iter()
            .map(|r| r.name.len())
            .max()
            .unwrap_or(4)
            .max(8);
        let mut s = format!(
            "{:<w$}  {:<9}  {:>8}  result\n",
            "analysis", "kind", "time [s]"
        );
        for r in &self.rows {
            s.push_str(&format!(
                "{:<w$}  {:<9}  {:>8.3}  {}\n",
                r.name, r.kind, r.seconds, r.result
            ));
        }
        s
    }
}

/// A name that becomes a file or folder name: letters, digits, `-`, `_`, `.`, and not `.`/`..`
/// (so a case cannot write outside its output folder).
fn is_file_name(name: &str) -> bool {
    !name.is_empty()
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
}

const KEYS: &[(&str, &[&str])] = &[
    (
        "simulate",
        &["t_end", "t_start", "integrator", "rtol", "atol", "samples"],
    ),
    ("modes", &["equilibrium"]),
    ("floquet", &["period", "rtol"]),
    (
        "sweep",
        &["stability", "vary", "period", "rtol", "equilibrium"],
    ),
    (
        "boundary",
        &[
            "stability",
            "vary",
            "samples",
            "period",
            "rtol",
            "equilibrium",
        ],
    ),
    (
        "chart",
        &[
            "stability",
            "x",
            "y",
            "period",
            "rtol",
            "equilibrium",
            "trace",
            "samples",
        ],
    ),
    (
        "boundary_curve",
        &[
            "stability",
            "over",
            "vary",
            "samples",
            "tie",
            "reference",
            "period",
            "rtol",
            "equilibrium",
        ],
    ),
    ("linear_form", &["frequency"]),
    (
        "compare",
        &[
            "runs",
            "state",
            "columns",
            "t_end",
            "t_start",
            "integrator",
            "rtol",
            "atol",
            "samples",
        ],
    ),
];

impl AnalysisEntry {
    /// The integration settings of a `simulate` or `compare` entry (`t_end` required).
    fn simulate_options(&self, kind: &str) -> Result<SimulateOptions, String> {
        let t_end = self
            .t_end
            .ok_or_else(|| format!("`{kind}` needs `t_end` (s)"))?;
        let mut o = SimulateOptions::until(t_end);
        if let Some(v) = self.t_start {
            o.t_start = v;
        }
        if let Some(m) = &self.integrator {
            o.method = OdeMethod::from_name(m)
                .ok_or_else(|| format!("integrator `{m}`: expected dop853, dopri5 or radau5"))?;
        }
        if let Some(v) = self.rtol {
            o.rtol = v;
        }
        if let Some(v) = self.atol {
            o.atol = v;
        }
        if let Some(v) = self.samples {
            o.samples = v;
        }
        Ok(o)
    }

    fn present_keys(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        let mut add = |k: &'static str, p: bool| {
            if p {
                v.push(k)
            }
        };
        add("t_end", self.t_end.is_some());
        add("t_start", self.t_start.is_some());
        add("integrator", self.integrator.is_some());
        add("rtol", self.rtol.is_some());
        add("atol", self.atol.is_some());
        add("samples", self.samples.is_some());
        add("period", self.period.is_some());
        add("equilibrium", self.equilibrium.is_some());
        add("stability", self.stability.is_some());
        add("vary", self.vary.is_some());
        add("x", self.x.is_some());
        add("y", self.y.is_some());
        add("trace", self.trace.is_some());
        add("over", self.over.is_some());
        add("tie", !self.tie.is_empty());
        add("reference", !self.reference.is_empty());
        add("runs", !self.runs.is_empty());
        add("state", self.state.is_some());
        add("columns", self.columns.is_some());
        add("frequency", self.frequency.is_some());
        v
    }
}

impl Case {
    /// Read and check a case file: syntax, keys, kinds, the keys each kind takes.
    pub fn from_path(path: &Path) -> Result<Case, CaseError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
            path: p.clone(),
            source,
        })?;
        let mut case: Case = toml::from_str(&text).map_err(|e| CaseError::Parse {
            path: p.clone(),
            message: e.to_string(),
        })?;
        case.path = path.to_path_buf();
        if case.analyses.is_empty() {
            return Err(CaseError::Parse {
                path: p,
                message: "no [[analysis]] entries: nothing to run".into(),
            });
        }
        if !is_file_name(&case.case_name()) {
            return Err(CaseError::Parse {
                path: p,
                message: format!(
                    "name `{}` must use letters, digits, '-', '_' or '.' and not be `.` or `..` (it names the output folder)",
                    case.case_name()
                ),
            });
        }
        let mut names = Vec::new();
        for (i, a) in case.analyses.iter().enumerate() {
            let name = case.entry_name(i);
            let invalid = |message: String| CaseError::Invalid {
                path: p.clone(),
                index: i + 1,
                name: name.clone(),
                message,
            };
            let Some((_, allowed)) = KEYS.iter().find(|(k, _)| *k == a.kind) else {
                return Err(invalid(format!(
                    "unknown kind `{}`; expected one of {}",
                    a.kind,
                    KEYS.iter().map(|k| k.0).collect::<Vec<_>>().join(", ")
                )));
            };
            for k in a.present_keys() {
                if !allowed.contains(&k) {
                    return Err(invalid(format!(
                        "key `{k}` does not apply to `{}` (it takes: {})",
                        a.kind,
                        allowed.join(", ")
                    )));
                }
            }
            if names.contains(&name) {
                return Err(invalid(format!(
                    "two analyses are named `{name}`: give each a unique `name`"
                )));
            }
            if !is_file_name(&name) {
                return Err(invalid(format!(
                    "name `{name}` must use letters, digits, '-', '_' or '.' (it names output files)"
                )));
            }
            names.push(name);
        }
        Ok(case)
    }

    /// The output name of the case: `name`, else the file stem.
    pub fn case_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            self.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "case".into())
        })
    }

    fn entry_name(&self, i: usize) -> String {
        let a = &self.analyses[i];
        a.name
            .clone()
            .unwrap_or_else(|| format!("{}-{}", a.kind, i + 1))
    }

    /// Resolve a model reference: built-in names as they are, paths relative to the case.
    fn resolve_model(&self, m: &str) -> String {
        if hamel_mech::builtin::builtin(m).is_some() {
            return m.to_string();
        }
        let p = Path::new(m);
        if p.is_relative() {
            if let Some(dir) = self.path.parent() {
                return dir.join(p).display().to_string();
            }
        }
        m.to_string()
    }

    fn setup(&self, a: &AnalysisEntry) -> Setup {
        let mut s = Setup {
            model: Some(self.resolve_model(a.model.as_deref().unwrap_or(&self.model))),
            method: a.method.clone().or_else(|| self.method.clone()),
            set: self.set.clone(),
            prescribe: self.prescribe.clone(),
            initial: self.initial.clone(),
        };
        s.set.extend(a.set.clone());
        s.prescribe.extend(a.prescribe.clone());
        s.initial.extend(a.initial.clone());
        s
    }

    /// Run every analysis into the folder `out` (replaced only with `force`, and only once
    /// everything succeeded). Returns the summary.
    pub fn run(
        &self,
        out: &Path,
        force: bool,
        progress: crate::analysis::ProgressFactory<'_>,
    ) -> Result<CaseSummary, CaseError> {
        let p = self.path.display().to_string();
        let dir = OutputDir::create(out, force)?;
        let mut rows = Vec::new();
        for i in 0..self.analyses.len() {
            let a = &self.analyses[i];
            let name = self.entry_name(i);
            let wrap = |source: AnalysisError| CaseError::Analysis {
                path: p.clone(),
                index: i + 1,
                name: name.clone(),
                source,
            };
            let invalid = |message: String| CaseError::Invalid {
                path: p.clone(),
                index: i + 1,
                name: name.clone(),
                message,
            };
            let start = Instant::now();
            let setup = self.setup(a);
            let method = match &setup.method {
                None => Method::Lagrange,
                Some(m) => Method::from_name(m).ok_or_else(|| {
                    invalid(format!(
                        "method `{m}`: expected lagrange, whittaker, olsen or quasi"
                    ))
                })?,
            };
            let spec = ModelSpec {
                model: setup.model.clone().expect("model resolved"),
                method,
                set: setup.set.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                prescribe: setup
                    .prescribe
                    .iter()
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
                jacobian: true,
            };
            let mut session = Session::load(&spec).map_err(|e| wrap(e.into()))?;
            let initial: Vec<(String, f64)> =
                setup.initial.iter().map(|(k, v)| (k.clone(), *v)).collect();
            let x0 = session
                .initial_state(&initial)
                .map_err(|e| wrap(e.into()))?;
            let params = session.params.clone();
            let spec_err = |e: SpecError| invalid(e.to_string());
            let point = PointSettings {
                equilibrium: a.equilibrium.unwrap_or(true),
                period: a.period,
                rtol: a.rtol.unwrap_or(PointSettings::default().rtol),
                ..PointSettings::default()
            };
            let stability = || -> Result<StabilityKind, CaseError> {
                let s = a.stability.as_deref().ok_or_else(|| {
                    invalid(format!(
                        "`{}` needs `stability = \"modes\"` or `\"floquet\"`",
                        a.kind
                    ))
                })?;
                StabilityKind::from_name(s)
                    .ok_or_else(|| invalid(format!("stability `{s}`: expected modes or floquet")))
            };
            let result = match a.kind.as_str() {
                "simulate" => {
                    let o = a.simulate_options("simulate").map_err(invalid)?;
                    let sim = simulate(&session, &x0, &params, &o).map_err(wrap)?;
                    sim.write(&dir, &name).map_err(wrap)?;
                    let last: Vec<String> = sim
                        .state_names
                        .iter()
                        .zip(&sim.x_final)
                        .take(3)
                        .map(|(n, v)| format!("{n} = {v:.6}"))
                        .collect();
                    format!("t = {}: {}", sim.t_final, last.join(", "))
                }
                "modes" => {
                    let st = ModesSettings {
                        equilibrium: a.equilibrium.unwrap_or(true),
                        ..ModesSettings::default()
                    };
                    let rep = modes(&session, &x0, &params, &st).map_err(wrap)?;
                    rep.write(&dir, &name).map_err(wrap)?;
                    format!(
                        "{}, max Re = {:.6e} 1/s",
                        if rep.result.stable {
                            "stable"
                        } else {
                            "unstable"
                        },
                        rep.result.max_growth_rate
                    )
                }
                "floquet" => {
                    let st = FloquetSettings {
                        period: a.period,
                        rtol: a.rtol.unwrap_or(FloquetSettings::default().rtol),
                        ..FloquetSettings::default()
                    };
                    let rep = floquet(&mut session, &x0, &params, &st).map_err(wrap)?;
                    rep.write(&dir, &name).map_err(wrap)?;
                    format!(
                        "{}, max |mu| = {:.9}, T = {:.6} s",
                        if rep.stable() { "stable" } else { "unstable" },
                        rep.result.max_abs_multiplier,
                        rep.result.period
                    )
                }
                "sweep" => {
                    let kind = stability()?;
                    let v = a
                        .vary
                        .as_deref()
                        .ok_or_else(|| invalid("`sweep` needs `vary`".into()))?;
                    let (pname, range) = parse_range("vary", v).map_err(spec_err)?;
                    let ev = Evaluator::new(&mut session, &x0, kind, &point).map_err(wrap)?;
                    let cb = progress(&name);
                    let sw = stability_sweep(&ev, &params, &pname, &range, cb.as_deref())
                        .map_err(wrap)?;
                    sw.write(&dir, &name).map_err(wrap)?;
                    let unstable = sw.metric.iter().filter(|m| **m > 0.0).count();
                    format!("{} points, {} unstable", sw.values.len(), unstable)
                }
                "boundary" => {
                    let kind = stability()?;
                    let v = a
                        .vary
                        .as_deref()
                        .ok_or_else(|| invalid("`boundary` needs `vary`".into()))?;
                    let (pname, lo, hi) = parse_interval("vary", v).map_err(spec_err)?;
                    let ev = Evaluator::new(&mut session, &x0, kind, &point).map_err(wrap)?;
                    let opts = BoundaryOptions {
                        samples: a.samples.unwrap_or(BoundaryOptions::default().samples),
                        ..BoundaryOptions::default()
                    };
                    let rep =
                        stability_boundaries(&ev, &params, &pname, lo, hi, &opts).map_err(wrap)?;
                    dir.write_json(&format!("{name}.json"), &rep.json())?;
                    if rep.crossings.is_empty() {
                        "no stability change".to_string()
                    } else {
                        rep.crossings
                            .iter()
                            .map(|c| format!("{} at {pname} = {:.9}", c.kind, c.value))
                            .collect::<Vec<_>>()
                            .join("; ")
                    }
                }
                "chart" => {
                    let kind = stability()?;
                    let xs =
                        a.x.as_deref()
                            .ok_or_else(|| invalid("`chart` needs `x`".into()))?;
                    let ys =
                        a.y.as_deref()
                            .ok_or_else(|| invalid("`chart` needs `y`".into()))?;
                    let (xn, xr) = parse_range("x", xs).map_err(spec_err)?;
                    let (yn, yr) = parse_range("y", ys).map_err(spec_err)?;
                    if xn == yn {
                        return Err(invalid(format!("`x` and `y` both vary `{xn}`")));
                    }
                    let ev = Evaluator::new(&mut session, &x0, kind, &point).map_err(wrap)?;
                    let cb = progress(&name);
                    let ch = stability_chart(&ev, &params, (&xn, &xr), (&yn, &yr), cb.as_deref())
                        .map_err(wrap)?;
                    let mut traced = String::new();
                    match &a.trace {
                        None => ch.write(&dir, &name).map_err(wrap)?,
                        Some(t) => {
                            // composed: boundaries in y at each trace value of x, over the map
                            let (tn, tr) = parse_range("trace", t).map_err(spec_err)?;
                            if tn != xn {
                                return Err(invalid(format!(
                                    "`trace` varies `{tn}`: expected the chart's x parameter `{xn}`"
                                )));
                            }
                            drop(ev);
                            let spec = BoundaryCurveSpec {
                                outer: (tn, tr),
                                inner: (yn.clone(), yr.start, yr.stop),
                                ties: Vec::new(),
                                references: Vec::new(),
                                boundary: BoundaryOptions {
                                    samples: a
                                        .samples
                                        .unwrap_or(BoundaryOptions::default().samples),
                                    ..BoundaryOptions::default()
                                },
                            };
                            let bc =
                                boundary_curve(&mut session, &x0, &params, kind, &point, &spec)
                                    .map_err(wrap)?;
                            bc.write(&dir, &format!("{name}-traced"), None)
                                .map_err(wrap)?;
                            ch.write_with(&dir, &name, &bc.curves_by_order("traced"))
                                .map_err(wrap)?;
                            traced = format!(
                                ", {} boundaries traced at {} values of {xn}",
                                bc.crossings.iter().map(|c| c.len()).sum::<usize>(),
                                bc.values.len()
                            );
                        }
                    }
                    format!(
                        "{:.2} % of cells stable{traced}",
                        100.0 * ch.stable_fraction()
                    )
                }
                "boundary_curve" => {
                    let kind = stability()?;
                    let o = a
                        .over
                        .as_deref()
                        .ok_or_else(|| invalid("`boundary_curve` needs `over`".into()))?;
                    let v = a
                        .vary
                        .as_deref()
                        .ok_or_else(|| invalid("`boundary_curve` needs `vary`".into()))?;
                    let (on, or) = parse_range("over", o).map_err(spec_err)?;
                    let (vn, lo, hi) = parse_interval("vary", v).map_err(spec_err)?;
                    let spec = BoundaryCurveSpec {
                        outer: (on.clone(), or),
                        inner: (vn.clone(), lo, hi),
                        ties: a.tie.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
                        references: a
                            .reference
                            .iter()
                            .map(|(k, v)| (k.clone(), v.clone()))
                            .collect(),
                        boundary: BoundaryOptions {
                            samples: a.samples.unwrap_or(BoundaryOptions::default().samples),
                            ..BoundaryOptions::default()
                        },
                    };
                    let bc = boundary_curve(&mut session, &x0, &params, kind, &point, &spec)
                        .map_err(wrap)?;
                    bc.write(&dir, &name, None).map_err(wrap)?;
                    let found: Vec<f64> = bc.first_unstable.iter().flatten().copied().collect();
                    format!(
                        "{} values of {on}: unstable somewhere in {vn} at {}; smallest unstable {vn} = {:.6}",
                        bc.values.len(),
                        found.len(),
                        found.iter().copied().fold(f64::INFINITY, f64::min)
                    )
                }
                "linear_form" => {
                    let lf = linear_form(&mut session, a.frequency.as_deref()).map_err(wrap)?;
                    lf.write(&dir, &name).map_err(wrap)?;
                    lf.lines
                        .iter()
                        .skip(3)
                        .map(|(n, e)| format!("{n} = {e}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                }
                "compare" => {
                    if a.runs.is_empty() {
                        return Err(invalid("`compare` needs `runs`".into()));
                    }
                    let state = a
                        .state
                        .as_deref()
                        .ok_or_else(|| invalid("`compare` needs `state`".into()))?;
                    let o = a.simulate_options("compare").map_err(invalid)?;
                    let mut runs = Vec::new();
                    for r in &a.runs {
                        let mut su = setup.clone();
                        if let Some(m) = &r.model {
                            su.model = Some(self.resolve_model(m));
                        }
                        su.set.extend(r.set.clone());
                        su.prescribe.extend(r.prescribe.clone());
                        su.initial.extend(r.initial.clone());
                        let rs = ModelSpec {
                            model: su.model.clone().expect("model resolved"),
                            method,
                            set: su.set.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                            prescribe: su
                                .prescribe
                                .iter()
                                .map(|(k, v)| (k.clone(), v.clone()))
                                .collect(),
                            jacobian: true,
                        };
                        let s = Session::load(&rs).map_err(|e| wrap(e.into()))?;
                        let init: Vec<(String, f64)> =
                            su.initial.iter().map(|(k, v)| (k.clone(), *v)).collect();
                        let x = s.initial_state(&init).map_err(|e| wrap(e.into()))?;
                        let sim = simulate(&s, &x, &s.params, &o).map_err(wrap)?;
                        runs.push(CompareRun {
                            label: r.label.clone(),
                            panel: r.panel.clone(),
                            simulation: sim,
                        });
                    }
                    let c = compare(state, runs).map_err(wrap)?;
                    c.write(&dir, &name, a.columns.unwrap_or(0)).map_err(wrap)?;
                    c.runs
                        .iter()
                        .zip(c.envelope_growth())
                        .map(|(r, g)| {
                            format!("{} [{}]: envelope growth {g:.4} 1/s", r.label, r.panel)
                        })
                        .collect::<Vec<_>>()
                        .join("; ")
                }
                other => unreachable!("kind `{other}` checked when the case was read"),
            };
            rows.push(SummaryRow {
                name,
                kind: a.kind.clone(),
                result,
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        let summary_pre = CaseSummary {
            case: self.case_name(),
            output: out.to_path_buf(),
            rows,
        };
        dir.write_json("summary.json", &summary_pre)?;
        if let Ok(text) = std::fs::read_to_string(&self.path) {
            dir.write_text("case.toml", &text)?;
        }
        let output = dir.finish()?;
        Ok(CaseSummary {
            output,
            ..summary_pre
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("hamel-case-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write(dir: &Path, text: &str) -> PathBuf {
        let p = dir.join("case.toml");
        std::fs::write(&p, text).unwrap();
        p
    }

    const SPUN: &str = r#"
name = "spun"
model = "sprung-pendulum"
[set]
g = 0.0
Omega = 1.0
[prescribe]
theta = "Omega*t"
[initial]
r = 1.0

[[analysis]]
kind = "boundary"
name = "divergence"
stability = "modes"
vary = "Omega=0:20"

[[analysis]]
kind = "simulate"
t_end = 1.0
samples = 11

[[analysis]]
kind = "floquet"
set = { g = 9.81, Omega = 2.0 }
"#;

    #[test]
    fn a_case_runs_every_analysis_into_one_folder() {
        let d = tmp("run");
        let case = Case::from_path(&write(&d, SPUN)).unwrap();
        let out = d.join("out");
        let s = case.run(&out, false, &|_| None).unwrap();
        assert_eq!(s.rows.len(), 3);
        assert!(
            s.rows[0]
                .result
                .contains("divergence at Omega = 10.0000000"),
            "{}",
            s.rows[0].result
        );
        for f in [
            "divergence.json",
            "simulate-2.csv",
            "simulate-2.png",
            "simulate-2.svg",
            "floquet-3.json",
            "summary.json",
            "case.toml",
        ] {
            assert!(out.join(f).exists(), "{f} missing");
        }
        // never over an existing folder without force
        let e = case.run(&out, false, &|_| None).unwrap_err();
        assert!(
            matches!(e, CaseError::Output(OutputError::AlreadyExists { .. })),
            "{e}"
        );
        case.run(&out, true, &|_| None).unwrap();
    }

    #[test]
    fn a_failing_analysis_leaves_no_folder() {
        let d = tmp("fail");
        let text = SPUN.replace("t_end = 1.0", "t_end = 1.0\nrtol = -1.0");
        let case = Case::from_path(&write(&d, &text)).unwrap();
        let out = d.join("out");
        let e = case.run(&out, false, &|_| None).unwrap_err();
        assert!(e.to_string().contains("rtol"), "{e}");
        assert!(!out.exists());
        let leftovers: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "only the case file remains");
    }

    #[test]
    fn bad_case_files_are_clear_errors() {
        let d = tmp("bad");
        for (text, needle) in [
            ("model = \"sprung-pendulum\"\n", "no [[analysis]]"),
            ("model = \"sprung-pendulum\"\nbogus = 1\n[[analysis]]\nkind = \"modes\"\n", "bogus"),
            ("model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"dance\"\n", "unknown kind `dance`"),
            ("name = \"../../victim\"\nmodel = \"sprung-pendulum\"\n[[analysis]]\nkind = \"modes\"\n", "names the output folder"),
            ("model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"modes\"\nname = \"..\"\n", "must use letters"),
            ("model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"modes\"\nvary = \"k=1:2\"\n", "key `vary` does not apply to `modes`"),
            ("model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"modes\"\n[[analysis]]\nkind = \"modes\"\nname = \"modes-1\"\n", "two analyses are named"),
        ] {
            let e = Case::from_path(&write(&d, text)).unwrap_err().to_string();
            assert!(e.contains(needle), "{e} (wanted {needle})");
        }
        let case = Case::from_path(&write(
            &d,
            "model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"sweep\"\nstability = \"modes\"\nvary = \"k=1:2:0\"\n",
        ))
        .unwrap();
        let e = case
            .run(&d.join("o"), false, &|_| None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("vary"), "{e}");
        assert!(!d.join("o").exists());
    }

    /// The composed kinds (compose.rs): a traced chart, a boundary curve with a tie and a
    /// reference, a comparison and a linear form, all in one coarse case.
    #[test]
    fn composed_kinds_run_and_write_their_files() {
        let d = tmp("composed");
        let text = r#"
model = "sprung-pendulum"
[set]
rho = 1.1
theta0 = 0.5
[prescribe]
theta = "theta0*sin(sqrt(k/m)/rho*t)"
[initial]
r = 1.0

[[analysis]]
kind = "linear_form"
name = "form"
frequency = "sqrt(k/m)/rho"

[[analysis]]
kind = "boundary_curve"
name = "curve"
stability = "floquet"
over = "rho=1.05:1.15:3"
vary = "theta0=0.1:1"
samples = 31
tie = { zeta = "0.01/rho" }
reference = { "first order" = "sqrt(4*(rho^2 - 1)/3)" }

[[analysis]]
kind = "compare"
name = "cmp"
state = "r"
t_end = 2.0
runs = [ { label = "a", panel = "p", set = { theta0 = 0.3 } }, { label = "b", panel = "p", set = { theta0 = 0.6 } } ]
"#;
        let chart = r#"
model = "mathieu"
[[analysis]]
kind = "chart"
name = "map"
stability = "floquet"
x = "q=0:2:5"
y = "a=-1:5:7"
trace = "q=0.5:2:3"
samples = 41
"#;
        let case = Case::from_path(&write(&d, chart)).unwrap();
        case.run(&d.join("c"), false, &|_| None).unwrap();
        for f in [
            "map.png",
            "map.csv",
            "map-traced.csv",
            "map-traced-crossings.csv",
        ] {
            assert!(d.join("c").join(f).exists(), "{f}");
        }
        let case = Case::from_path(&write(&d, text)).unwrap();
        let sum = case.run(&d.join("o"), false, &|_| None).unwrap();
        let form = &sum.rows[0].result;
        assert!(form.contains("a = rho^2 - theta0^2/2"), "{form}");
        assert!(form.contains("q = theta0^2/4"), "{form}");
        for f in [
            "form.txt",
            "curve.csv",
            "curve-crossings.csv",
            "curve.png",
            "cmp.csv",
            "cmp.svg",
        ] {
            assert!(d.join("o").join(f).exists(), "{f}");
        }
        let t = crate::results::Table::read_csv(d.join("o").join("curve.csv")).unwrap();
        let zeta = &t.get("zeta").unwrap().values;
        assert!((zeta[0] - 0.01 / 1.05).abs() < 1e-15);
        // keys of the composed kinds are checked like the others
        let bad =
            "model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"boundary\"\ntie = { m = \"1\" }\n";
        let e = Case::from_path(&write(&d, bad)).unwrap_err().to_string();
        assert!(e.contains("key `tie` does not apply to `boundary`"), "{e}");
        let bad = "model = \"sprung-pendulum\"\n[[analysis]]\nkind = \"compare\"\nstate = \"r\"\nt_end = 1.0\n";
        let case = Case::from_path(&write(&d, bad)).unwrap();
        let e = case
            .run(&d.join("o2"), false, &|_| None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("needs `runs`"), "{e}");
    }
}
