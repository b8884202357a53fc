//! Mechanical models as data: a TOML file with energies, parameters, loads and point masses.
//!
//! ```toml
//! name = "sprung-pendulum"
//! source = "Olsen 1999, §3"                  # citation (optional)
//! description = "..."                        # optional
//! coordinates = ["r", "theta"]               # or, with units and docs, a table (below)
//! kinetic = "m*(r'^2 + r^2*theta'^2)/2"      # T(q, q', t); x' is the rate of coordinate x
//! potential = "k*(r - r0)^2/2 + m*g*r*sin(theta)"  # V(q, t)
//! dissipation = "c*r'^2/2"                   # Rayleigh's D(q, q', t), a power
//!
//! [coordinates]                              # table form: order of the keys is state order
//! r = { unit = "m", doc = "radial position" }
//! theta = { unit = "rad" }
//!
//! [parameters]
//! m = { value = 1.0, unit = "kg", doc = "bob mass" }
//!
//! [generalized_forces]                       # Q_j given directly (energy / unit of q_j)
//! r = "F_r"
//!
//! [[loads]]                                  # virtual work: Q_j += F · ∂R/∂q_j
//! force = ["Fx", "0", "0"]
//! point = ["r*cos(theta)", "r*sin(theta)", "0"]
//!
//! [[loads]]                                  # virtual power: Q_j += F · ∂v/∂q'_j, with v any
//! force = ["Mx", "My", "Mz"]                 # velocity (point velocity, or angular velocity for
//! velocity = ["p", "q", "r"]                 # a moment) in the frame F is written in
//!
//! [[masses]]                                 # inertial positions of point masses: T is formed
//! mass = "m"                                 # from them when `kinetic` is absent; they enable
//! position = ["r*cos(theta)", "r*sin(theta)", "0"]   # Olsen's method
//!
//! [prescribed]                               # rheonomic constraints q_p = g(t)
//! theta = "Omega*t"
//!
//! [quasi]                                    # quasi-velocities (Boltzmann–Hamel), passed on
//! w1 = "theta'"
//! ```
//!
//! Every expression may use the coordinates, their rates (`x'`), the declared parameters and
//! time `t`; prescribed motions may introduce new symbols, which become parameters without a
//! value (set them with `--set`). If any coordinate has a unit, every energy, dissipation
//! function, generalised force, load, mass and position is checked for consistent units.
//! When both `kinetic` and `[[masses]]` are given they must agree (checked numerically).
//!
//! Problems are collected and reported together, each with its key and line.

use crate::units::{dimension_of, parse_unit, show, Dim};
use hamel_sym::{Context, ExprId, SymbolId, SymbolKind};
use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use toml::Spanned;

// ----- errors ------------------------------------------------------------------------------

/// One problem in a model file.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// 1-based line in the model file, when known.
    pub line: Option<usize>,
    /// The key the problem is under (`kinetic`, `parameters.m`, `masses[1].position`).
    pub key: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "line {l}, `{}`: {}", self.key, self.message),
            None => write!(f, "`{}`: {}", self.key, self.message),
        }
    }
}

/// All problems found in one model, reported together.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelProblems {
    /// The model's name or file path.
    pub model: String,
    pub problems: Vec<Problem>,
}

impl fmt::Display for ModelProblems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "model `{}`: {} problem{}",
            self.model,
            n,
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            write!(f, "\n  {p}")?;
        }
        Ok(())
    }
}

/// Errors of model building and derivation.
#[derive(Debug, thiserror::Error)]
pub enum MechError {
    /// Problems in the model file (syntax, keys, symbols, values, units).
    #[error("{0}")]
    Model(ModelProblems),
    /// The mass matrix is singular: a coordinate has no inertia.
    #[error("singular mass matrix in `{model}`: coordinate `{coordinate}` {detail}; give it inertia in the kinetic energy, prescribe its motion, or remove it")]
    SingularMass {
        model: String,
        coordinate: String,
        detail: String,
    },
    /// Olsen's method needs point-mass positions.
    #[error("Olsen's method needs the inertial positions of point masses, but model `{model}` has no [[masses]]: add them (`mass = \"m\"`, `position = [x, y, z]`) or use --method lagrange")]
    NoMasses { model: String },
    /// Whittaker's explicit form needs T quadratic in the rates.
    #[error("Whittaker's form needs the kinetic energy of `{model}` to be at most quadratic in the rates, but it is not in `{rate}`; use --method lagrange")]
    NotQuadratic { model: String, rate: String },
    /// The Boltzmann–Hamel derivation failed.
    #[error("{0}")]
    Quasi(#[from] crate::quasi::QuasiError),
    /// A linearisation point names something that is not a coordinate or speed.
    #[error("linearisation: {0}")]
    Linearize(String),
}

impl MechError {
    pub(crate) fn problems(model: &str, problems: Vec<Problem>) -> MechError {
        MechError::Model(ModelProblems {
            model: model.to_string(),
            problems,
        })
    }
}

// ----- the file format (serde) ----------------------------------------------------------------

/// A map that keeps the order of the file's keys.
#[derive(Debug)]
struct Ordered<V>(Vec<(String, V)>);

impl<V> Default for Ordered<V> {
    fn default() -> Self {
        Ordered(Vec::new())
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Vis<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Vis<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some((k, val)) = m.next_entry::<String, V>()? {
                    v.push((k, val));
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(Vis(std::marker::PhantomData))
    }
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct CoordFields {
    #[serde(default)]
    unit: Option<String>,
    #[serde(default)]
    doc: Option<String>,
}

/// `coordinates = ["r", "theta"]` or a `[coordinates]` table of `{ unit, doc }`.
#[derive(Debug)]
struct Coords(Vec<(String, CoordFields)>);

impl<'de> Deserialize<'de> for Coords {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Vis;
        impl<'de> Visitor<'de> for Vis {
            type Value = Coords;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "an array of coordinate names or a table `name = { unit = \"m\", doc = \"...\" }`",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<Coords, A::Error> {
                let mut v = Vec::new();
                while let Some(n) = s.next_element::<String>()? {
                    v.push((n, CoordFields::default()));
                }
                Ok(Coords(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Coords, A::Error> {
                let mut v = Vec::new();
                while let Some((k, val)) = m.next_entry::<String, CoordFields>()? {
                    v.push((k, val));
                }
                Ok(Coords(v))
            }
        }
        d.deserialize_any(Vis)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamFields {
    #[serde(default)]
    value: Option<f64>,
    #[serde(default)]
    unit: Option<String>,
    #[serde(default)]
    doc: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LoadFields {
    force: Vec<String>,
    #[serde(default)]
    point: Option<Vec<String>>,
    #[serde(default)]
    velocity: Option<Vec<String>>,
    #[serde(default)]
    doc: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MassFields {
    mass: String,
    position: Vec<String>,
    #[serde(default)]
    doc: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    name: String,
    #[serde(default)]
    source: Option<String>,
    #[serde(default)]
    description: Option<String>,
    coordinates: Spanned<Coords>,
    #[serde(default)]
    kinetic: Option<Spanned<String>>,
    #[serde(default)]
    potential: Option<Spanned<String>>,
    #[serde(default)]
    dissipation: Option<Spanned<String>>,
    #[serde(default)]
    parameters: Ordered<Spanned<ParamFields>>,
    #[serde(default)]
    generalized_forces: Ordered<Spanned<String>>,
    #[serde(default)]
    loads: Vec<Spanned<LoadFields>>,
    #[serde(default)]
    masses: Vec<Spanned<MassFields>>,
    #[serde(default)]
    prescribed: Ordered<Spanned<String>>,
    #[serde(default)]
    quasi: Ordered<Spanned<String>>,
}

// ----- the public data model --------------------------------------------------------------

/// An expression given as text, with the line it is on.
#[derive(Clone, Debug, PartialEq)]
pub struct Text {
    pub text: String,
    /// 1-based line in the model file (0 when not from a file).
    pub line: usize,
}

impl Text {
    pub fn new(text: &str) -> Text {
        Text {
            text: text.to_string(),
            line: 0,
        }
    }
}

/// A generalised coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateSpec {
    pub name: String,
    /// SI unit string (`m`, `rad`), if given.
    pub unit: Option<String>,
    pub doc: Option<String>,
}

/// A parameter with its value (SI), unit and meaning.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSpec {
    pub name: String,
    pub value: Option<f64>,
    pub unit: Option<String>,
    pub doc: Option<String>,
    pub line: usize,
}

/// A force applied through virtual work (`point`) or virtual power (`velocity`).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSpec {
    /// Force (or moment) components, in the frame of `point` / `velocity`.
    pub force: Vec<String>,
    /// Inertial position of the point of application (virtual work: `Q_j = F·∂R/∂q_j`).
    pub point: Option<Vec<String>>,
    /// A velocity in the frame of `force` (virtual power: `Q_j = F·∂v/∂q'_j`).
    pub velocity: Option<Vec<String>>,
    pub doc: Option<String>,
    pub line: usize,
}

/// A point mass and its inertial position.
#[derive(Clone, Debug, PartialEq)]
pub struct MassSpec {
    pub mass: String,
    pub position: Vec<String>,
    pub doc: Option<String>,
    pub line: usize,
}

/// A mechanical model as read from TOML (expressions still text).
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    /// Citation.
    pub source: Option<String>,
    pub description: Option<String>,
    pub coordinates: Vec<CoordinateSpec>,
    /// Line of the coordinates key.
    pub coordinates_line: usize,
    /// Kinetic energy `T(q, q', t)`, J.
    pub kinetic: Option<Text>,
    /// Potential energy `V(q, t)`, J.
    pub potential: Option<Text>,
    /// Rayleigh dissipation function `D(q, q', t)`, W.
    pub dissipation: Option<Text>,
    pub parameters: Vec<ParameterSpec>,
    /// Generalised forces given directly: coordinate name → `Q`.
    pub generalized_forces: Vec<(String, Text)>,
    pub loads: Vec<LoadSpec>,
    pub masses: Vec<MassSpec>,
    /// Prescribed motions: coordinate name → `g(t)`.
    pub prescribed: Vec<(String, Text)>,
    /// Quasi-velocities: name → linear expression in the rates (for Boltzmann–Hamel).
    pub quasi: Vec<(String, String)>,
}

fn line_of(src: &str, byte: usize) -> usize {
    src[..byte.min(src.len())].matches('\n').count() + 1
}

/// The known keys of each table, for the list of all unknown keys.
fn known_keys(section: &str) -> &'static [&'static str] {
    match section {
        "" => &[
            "name",
            "source",
            "description",
            "coordinates",
            "kinetic",
            "potential",
            "dissipation",
            "parameters",
            "generalized_forces",
            "loads",
            "masses",
            "prescribed",
            "quasi",
        ],
        "parameter" => &["value", "unit", "doc"],
        "coordinate" => &["unit", "doc"],
        "loads" => &["force", "point", "velocity", "doc"],
        "masses" => &["mass", "position", "doc"],
        _ => &[],
    }
}

/// The 1-based line of `key = ...`, searched under the header `[table]` / `[[table]]` (`None`:
/// the top level), else the first line where `key =` occurs (inline tables).
fn find_key_line(src: &str, table: Option<&str>, key: &str) -> Option<usize> {
    let mut in_table = table.is_none();
    for (i, line) in src.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            let h = l.trim_start_matches('[').trim_end_matches(']').trim();
            if table.is_none() && h == key {
                return Some(i + 1);
            }
            in_table = table == Some(h);
            continue;
        }
        if in_table {
            if let Some(rest) = l.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return Some(i + 1);
                }
            }
        }
    }
    let pat = format!("{key} =");
    let pat2 = format!("{key}=");
    src.lines()
        .position(|l| l.contains(&pat) || l.contains(&pat2))
        .map(|i| i + 1)
}

/// Walk the TOML tree and list every key the format does not know.
fn unknown_keys(src: &str, root: &toml::Table) -> Vec<Problem> {
    let mut out = Vec::new();
    let mut check = |tbl: &toml::Table, section: &str, path: &str, header: Option<&str>| {
        for k in tbl.keys() {
            if !known_keys(section).contains(&k.as_str()) {
                out.push(Problem {
                    line: find_key_line(src, header, k),
                    key: if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    },
                    message: format!(
                        "unknown key `{k}` (expected one of: {})",
                        known_keys(section).join(", ")
                    ),
                });
            }
        }
    };
    check(root, "", "", None);
    if let Some(toml::Value::Table(ps)) = root.get("parameters") {
        for (name, v) in ps {
            if let toml::Value::Table(t) = v {
                check(t, "parameter", &format!("parameters.{name}"), None);
            }
        }
    }
    if let Some(toml::Value::Table(cs)) = root.get("coordinates") {
        for (name, v) in cs {
            if let toml::Value::Table(t) = v {
                check(t, "coordinate", &format!("coordinates.{name}"), None);
            }
        }
    }
    for arr in ["loads", "masses"] {
        if let Some(toml::Value::Array(items)) = root.get(arr) {
            for (i, v) in items.iter().enumerate() {
                if let toml::Value::Table(t) = v {
                    check(t, arr, &format!("{arr}[{}]", i + 1), Some(arr));
                }
            }
        }
    }
    out
}

impl Model {
    /// Read a model from TOML text. `origin` (a path or built-in name) names it in errors.
    /// Unknown keys are all listed at once; other structural errors (syntax, a wrong type, a
    /// missing required key) are toml's message with the line.
    pub fn from_toml(src: &str, origin: &str) -> Result<Model, MechError> {
        let file: ModelFile = match toml::from_str(src) {
            Ok(f) => f,
            Err(e) => {
                let mut problems = match toml::from_str::<toml::Table>(src) {
                    Ok(root) => unknown_keys(src, &root),
                    Err(_) => Vec::new(),
                };
                if problems.is_empty() {
                    problems.push(Problem {
                        line: e.span().map(|s| line_of(src, s.start)),
                        key: "(file)".into(),
                        message: e.message().trim().to_string(),
                    });
                }
                return Err(MechError::problems(origin, problems));
            }
        };
        let coordinates_line = line_of(src, file.coordinates.span().start);
        let coordinates = file
            .coordinates
            .into_inner()
            .0
            .into_iter()
            .map(|(name, f)| CoordinateSpec {
                name,
                unit: f.unit,
                doc: f.doc,
            })
            .collect();
        let text = |s: Spanned<String>| Text {
            line: line_of(src, s.span().start),
            text: s.into_inner(),
        };
        Ok(Model {
            name: file.name,
            source: file.source,
            description: file.description,
            coordinates,
            coordinates_line,
            kinetic: file.kinetic.map(text),
            potential: file.potential.map(text),
            dissipation: file.dissipation.map(text),
            parameters: file
                .parameters
                .0
                .into_iter()
                .map(|(name, p)| {
                    let line = line_of(src, p.span().start);
                    let p = p.into_inner();
                    ParameterSpec {
                        name,
                        value: p.value,
                        unit: p.unit,
                        doc: p.doc,
                        line,
                    }
                })
                .collect(),
            generalized_forces: file
                .generalized_forces
                .0
                .into_iter()
                .map(|(k, v)| (k, text(v)))
                .collect(),
            loads: file
                .loads
                .into_iter()
                .map(|l| {
                    let line = line_of(src, l.span().start);
                    let l = l.into_inner();
                    LoadSpec {
                        force: l.force,
                        point: l.point,
                        velocity: l.velocity,
                        doc: l.doc,
                        line,
                    }
                })
                .collect(),
            masses: file
                .masses
                .into_iter()
                .map(|m| {
                    let line = line_of(src, m.span().start);
                    let m = m.into_inner();
                    MassSpec {
                        mass: m.mass,
                        position: m.position,
                        doc: m.doc,
                        line,
                    }
                })
                .collect(),
            prescribed: file
                .prescribed
                .0
                .into_iter()
                .map(|(k, v)| (k, text(v)))
                .collect(),
            quasi: file
                .quasi
                .0
                .into_iter()
                .map(|(k, v)| (k, v.into_inner()))
                .collect(),
        })
    }

    /// Read a model file from disk.
    pub fn from_path(path: &std::path::Path) -> Result<Model, MechError> {
        let origin = path.display().to_string();
        let src = std::fs::read_to_string(path).map_err(|e| {
            MechError::problems(
                &origin,
                vec![Problem {
                    line: None,
                    key: "(file)".into(),
                    message: format!("cannot read the model file: {e}"),
                }],
            )
        })?;
        Model::from_toml(&src, &origin)
    }

    fn coordinate_names(&self) -> String {
        self.coordinates
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

// ----- building the symbolic system -------------------------------------------------------

/// Options for [`Model::build`].
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {
    /// Parameter values overriding the file's (`--set name=value`).
    pub set: Vec<(String, f64)>,
    /// Extra prescribed motions (`--prescribe 'theta=Omega*t'`), added to the file's.
    pub prescribe: Vec<(String, String)>,
}

/// A parameter of the built system.
#[derive(Clone, Debug)]
pub struct Parameter {
    pub symbol: ExprId,
    pub name: String,
    /// Value in SI units (`None`: introduced by a prescription and not set).
    pub value: Option<f64>,
    pub unit: Option<String>,
    pub doc: Option<String>,
}

/// A point mass with its inertial position `R(q, t)`.
#[derive(Clone, Debug)]
pub struct PointMass {
    pub mass: ExprId,
    pub position: [ExprId; 3],
}

/// A model with every expression parsed and checked: the input of every method.
#[derive(Clone, Debug)]
pub struct System {
    pub name: String,
    pub source: Option<String>,
    /// All generalised coordinates (prescribed ones included), in state order.
    pub coordinates: Vec<ExprId>,
    /// Their rates `q'`.
    pub rates: Vec<ExprId>,
    /// Coordinate units, where given.
    pub coordinate_units: Vec<Option<String>>,
    /// `T(q, q', t)` (from `kinetic`, or formed from the point masses).
    pub kinetic: ExprId,
    /// `V(q, t)`.
    pub potential: ExprId,
    /// Rayleigh's `D(q, q', t)`.
    pub dissipation: ExprId,
    /// Generalised forces `Q_j` (direct + loads), one per coordinate.
    pub forces: Vec<ExprId>,
    pub masses: Vec<PointMass>,
    /// Prescribed coordinates: (index into `coordinates`, motion `g(t)`).
    pub prescribed: Vec<(usize, ExprId)>,
    /// Quasi-velocities: name → linear expression in the rates.
    pub quasi: Vec<(String, ExprId)>,
    /// Parameters, sorted by name.
    pub parameters: Vec<Parameter>,
}

impl System {
    /// Index of the coordinate of that name.
    pub fn coordinate_index(&self, ctx: &Context, name: &str) -> Option<usize> {
        self.coordinates
            .iter()
            .position(|&c| ctx.symbol_id(c).map(|s| ctx.symbol_name(s)) == Some(name))
    }

    /// The parameter of that name.
    pub fn parameter(&self, name: &str) -> Option<&Parameter> {
        self.parameters.iter().find(|p| p.name == name)
    }
}

/// What a symbol in an expression may be.
#[derive(Clone, Copy, PartialEq)]
enum Allow {
    /// q, q', t, parameters (kinetic energy, dissipation, forces, velocities).
    Rates,
    /// q, t, parameters (potential, positions, masses).
    Positions,
    /// t and parameters; new symbols become parameters (prescribed motions).
    Motion,
}

struct Builder<'a> {
    ctx: &'a mut Context,
    problems: Vec<Problem>,
    coords: Vec<ExprId>,
    params: Vec<Parameter>,
    /// Symbols introduced by prescriptions.
    introduced: Vec<ExprId>,
}

impl Builder<'_> {
    fn problem(&mut self, line: usize, key: &str, message: String) {
        self.problems.push(Problem {
            line: (line > 0).then_some(line),
            key: key.to_string(),
            message,
        });
    }

    fn is_coordinate(&self, s: SymbolId) -> bool {
        self.coords
            .iter()
            .any(|&c| self.ctx.symbol_id(c) == Some(s))
    }

    fn is_parameter(&self, e: ExprId) -> bool {
        self.params.iter().any(|p| p.symbol == e) || self.introduced.contains(&e)
    }

    /// Parse `src` and check its symbols; `None` after recording the problems.
    fn expr(&mut self, src: &str, line: usize, key: &str, allow: Allow) -> Option<ExprId> {
        let e = match hamel_sym::parse::parse(self.ctx, src) {
            Ok(e) => e,
            Err(err) => {
                self.problem(line, key, format!("cannot parse `{src}`: {err}"));
                return None;
            }
        };
        let mut ok = true;
        for s in self.ctx.free_symbols(e) {
            let info = self.ctx.symbol_info(s).clone();
            let se = info.expr();
            let bad = match info.kind {
                SymbolKind::Time => None,
                SymbolKind::Coordinate { base, order } => {
                    if !self.is_coordinate(base) {
                        Some(format!(
                            "unknown symbol `{}`: `{}` is not a coordinate (coordinates: {})",
                            info.name,
                            self.ctx.symbol_name(base),
                            self.coord_names()
                        ))
                    } else if allow == Allow::Motion {
                        Some(format!(
                            "`{}`: a prescribed motion may depend only on `t` and parameters",
                            info.name
                        ))
                    } else if order >= 1 && allow == Allow::Positions {
                        Some(format!(
                            "`{}`: rates are not allowed here (only coordinates, parameters and `t`)",
                            info.name
                        ))
                    } else if order >= 2 {
                        Some(format!(
                            "`{}`: accelerations are not allowed in a model",
                            info.name
                        ))
                    } else {
                        None
                    }
                }
                SymbolKind::Parameter => {
                    if self.is_parameter(se) {
                        None
                    } else if info.name == "pi" {
                        // the constant π, unless the model declares a parameter of that name
                        self.introduced.push(se);
                        None
                    } else if allow == Allow::Motion {
                        self.introduced.push(se);
                        None
                    } else {
                        Some(format!(
                            "unknown symbol `{}`: not a coordinate, a coordinate rate, a parameter or `t` (declare it under [parameters])",
                            info.name
                        ))
                    }
                }
            };
            if let Some(msg) = bad {
                self.problem(line, key, msg);
                ok = false;
            }
        }
        ok.then_some(e)
    }

    fn coord_names(&self) -> String {
        self.coords
            .iter()
            .filter_map(|&c| self.ctx.symbol_id(c))
            .map(|s| self.ctx.symbol_name(s).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn vector(
        &mut self,
        parts: &[String],
        line: usize,
        key: &str,
        allow: Allow,
    ) -> Option<[ExprId; 3]> {
        if parts.len() != 3 {
            self.problem(
                line,
                key,
                format!(
                    "expected 3 components [x, y, z], found {} (write \"0\" for a zero component)",
                    parts.len()
                ),
            );
            return None;
        }
        let mut out = [Context::ZERO; 3];
        let mut ok = true;
        for (i, p) in parts.iter().enumerate() {
            match self.expr(p, line, key, allow) {
                Some(e) => out[i] = e,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }
}

fn dot(ctx: &mut Context, a: &[ExprId; 3], b: &[ExprId; 3]) -> ExprId {
    let t: Vec<ExprId> = (0..3).map(|i| ctx.mul(a[i], b[i])).collect();
    ctx.add_many(t)
}

fn is_name(s: &str) -> bool {
    let mut ch = s.chars();
    matches!(ch.next(), Some(c) if c.is_alphabetic() || c == '_')
        && ch.all(|c| c.is_alphanumeric() || c == '_')
}

/// `T = Σ ½ m_p |dR_p/dt|²` of point masses.
fn kinetic_of_masses(
    ctx: &mut Context,
    masses: &[PointMass],
    diff: &mut crate::matrix_util::Partials,
) -> ExprId {
    let mut terms = Vec::new();
    for m in masses {
        let v: Vec<ExprId> = m.position.iter().map(|&x| diff.dt(ctx, x)).collect();
        let v = [v[0], v[1], v[2]];
        let v2 = dot(ctx, &v, &v);
        terms.push(ctx.mul_many([Context::HALF, m.mass, v2]));
    }
    ctx.add_many(terms)
}

type Check<'a> = (String, usize, ExprId, Dim, &'a str);

impl Model {
    /// Parse and check every expression into `ctx` (use a fresh context per model). All
    /// problems are reported together.
    pub fn build(&self, ctx: &mut Context, opts: &BuildOptions) -> Result<System, MechError> {
        let mut b = Builder {
            ctx,
            problems: Vec::new(),
            coords: Vec::new(),
            params: Vec::new(),
            introduced: Vec::new(),
        };
        let cl = self.coordinates_line;
        // Coordinates first, so that `x'` is the rate of a declared coordinate.
        if self.coordinates.is_empty() {
            b.problem(cl, "coordinates", "no coordinates given".into());
        }
        for c in &self.coordinates {
            if !is_name(&c.name) || c.name == "t" {
                b.problem(
                    cl,
                    "coordinates",
                    format!("`{}` is not a valid coordinate name", c.name),
                );
                continue;
            }
            let e = b.ctx.coordinate(&c.name);
            if b.coords.contains(&e) {
                b.problem(
                    cl,
                    "coordinates",
                    format!("coordinate `{}` listed twice", c.name),
                );
                continue;
            }
            b.coords.push(e);
            if let Some(u) = &c.unit {
                if let Err(msg) = parse_unit(u) {
                    b.problem(
                        cl,
                        &format!("coordinates.{}", c.name),
                        format!("bad unit: {msg}"),
                    );
                }
            }
        }
        let rates: Vec<ExprId> = b
            .coords
            .clone()
            .into_iter()
            .map(|c| {
                let s = b.ctx.symbol_id(c).expect("symbol");
                b.ctx.derivative_of_symbol(s, 1)
            })
            .collect();
        // Parameters.
        for p in &self.parameters {
            let key = format!("parameters.{}", p.name);
            if !is_name(&p.name) || p.name == "t" {
                b.problem(
                    p.line,
                    &key,
                    format!("`{}` is not a valid parameter name", p.name),
                );
                continue;
            }
            if self.coordinates.iter().any(|c| c.name == p.name) {
                b.problem(
                    p.line,
                    &key,
                    format!("`{}` is both a coordinate and a parameter", p.name),
                );
                continue;
            }
            let value = opts
                .set
                .iter()
                .rev()
                .find(|(n, _)| *n == p.name)
                .map(|x| x.1)
                .or(p.value);
            if value.is_none() {
                b.problem(
                    p.line,
                    &key,
                    format!(
                        "parameter `{}` has no value: give `value = ...` or set it (--set {}=...)",
                        p.name, p.name
                    ),
                );
            }
            if let Some(u) = &p.unit {
                if let Err(msg) = parse_unit(u) {
                    b.problem(p.line, &key, format!("bad unit: {msg}"));
                }
            }
            let symbol = b.ctx.symbol(&p.name);
            b.params.push(Parameter {
                symbol,
                name: p.name.clone(),
                value,
                unit: p.unit.clone(),
                doc: p.doc.clone(),
            });
        }
        // Energies.
        let get = |b: &mut Builder, t: &Option<Text>, key: &str, allow: Allow| match t {
            None => Some(Context::ZERO),
            Some(t) => b.expr(&t.text, t.line, key, allow),
        };
        let kinetic = get(&mut b, &self.kinetic, "kinetic", Allow::Rates);
        let potential = get(&mut b, &self.potential, "potential", Allow::Positions);
        let dissipation = get(&mut b, &self.dissipation, "dissipation", Allow::Rates);
        // Point masses (constant masses).
        let mut masses = Vec::new();
        let mut mass_index = Vec::new();
        for (i, m) in self.masses.iter().enumerate() {
            let key = format!("masses[{}]", i + 1);
            let mass = b.expr(&m.mass, m.line, &format!("{key}.mass"), Allow::Positions);
            if let Some(me) = mass {
                let t = b.ctx.symbol_id(b.ctx.time()).expect("t");
                let varies = b
                    .ctx
                    .free_symbols(me)
                    .into_iter()
                    .any(|s| s == t || b.ctx.is_time_dependent(s));
                if varies {
                    b.problem(
                        m.line,
                        &format!("{key}.mass"),
                        "a point mass must be constant (parameters only)".into(),
                    );
                }
            }
            let pos = b.vector(
                &m.position,
                m.line,
                &format!("{key}.position"),
                Allow::Positions,
            );
            if let (Some(mass), Some(position)) = (mass, pos) {
                masses.push(PointMass { mass, position });
                mass_index.push(i);
            }
        }
        if self.kinetic.is_none() && self.masses.is_empty() {
            b.problem(
                0,
                "kinetic",
                "no kinetic energy: give `kinetic = \"...\"` or the point masses ([[masses]])"
                    .into(),
            );
        }
        // Generalised forces, direct and by virtual work / power.
        let n = b.coords.len();
        let mut forces: Vec<Vec<ExprId>> = vec![Vec::new(); n];
        let mut direct: Vec<(String, usize, usize, ExprId)> = Vec::new();
        let mut diff = crate::matrix_util::Partials::new();
        for (name, t) in &self.generalized_forces {
            let key = format!("generalized_forces.{name}");
            let idx = self.coordinates.iter().position(|c| c.name == *name);
            let e = b.expr(&t.text, t.line, &key, Allow::Rates);
            match (idx, e) {
                (Some(i), Some(e)) if i < n => {
                    forces[i].push(e);
                    direct.push((key, t.line, i, e));
                }
                (None, _) => b.problem(
                    t.line,
                    &key,
                    format!(
                        "`{name}` is not a coordinate (coordinates: {})",
                        self.coordinate_names()
                    ),
                ),
                _ => {}
            }
        }
        let mut load_terms: Vec<(usize, ExprId, bool)> = Vec::new();
        for (li, l) in self.loads.iter().enumerate() {
            let key = format!("loads[{}]", li + 1);
            let f = b.vector(&l.force, l.line, &format!("{key}.force"), Allow::Rates);
            let (v, power) = match (&l.point, &l.velocity) {
                (Some(p), None) => (
                    b.vector(p, l.line, &format!("{key}.point"), Allow::Positions),
                    false,
                ),
                (None, Some(v)) => (
                    b.vector(v, l.line, &format!("{key}.velocity"), Allow::Rates),
                    true,
                ),
                _ => {
                    b.problem(
                        l.line,
                        &key,
                        "give exactly one of `point` (virtual work) or `velocity` (virtual power)"
                            .into(),
                    );
                    continue;
                }
            };
            if let (Some(f), Some(v)) = (f, v) {
                for j in 0..n {
                    let wrt = if power { rates[j] } else { b.coords[j] };
                    let dv: Vec<ExprId> = v.iter().map(|&x| diff.d(b.ctx, x, wrt)).collect();
                    let q = dot(b.ctx, &f, &[dv[0], dv[1], dv[2]]);
                    forces[j].push(q);
                }
                let fv = dot(b.ctx, &f, &v);
                load_terms.push((li, fv, power));
            }
        }
        // Prescribed motions.
        let mut prescribed: Vec<(usize, ExprId)> = Vec::new();
        let mut all_presc: Vec<(String, Text, String)> = self
            .prescribed
            .iter()
            .map(|(k, t)| (k.clone(), t.clone(), format!("prescribed.{k}")))
            .collect();
        for (k, v) in &opts.prescribe {
            all_presc.push((k.clone(), Text::new(v), format!("--prescribe {k}")));
        }
        for (name, t, key) in &all_presc {
            match self.coordinates.iter().position(|c| c.name == *name) {
                None => b.problem(
                    t.line,
                    key,
                    format!(
                        "cannot prescribe `{name}`: it is not a coordinate of the model (coordinates: {})",
                        self.coordinate_names()
                    ),
                ),
                Some(i) => {
                    if let Some(e) = b.expr(&t.text, t.line, key, Allow::Motion) {
                        prescribed.retain(|(j, _)| *j != i);
                        prescribed.push((i, e));
                    }
                }
            }
        }
        prescribed.sort_by_key(|x| x.0);
        // Quasi-velocities.
        let mut quasi = Vec::new();
        for (name, text) in &self.quasi {
            if let Some(e) = b.expr(text, 0, &format!("quasi.{name}"), Allow::Rates) {
                quasi.push((name.clone(), e));
            }
        }
        // Symbols introduced by prescriptions become parameters.
        for e in std::mem::take(&mut b.introduced) {
            if b.params.iter().any(|p| p.symbol == e) {
                continue;
            }
            let s = b.ctx.symbol_id(e).expect("symbol");
            let name = b.ctx.symbol_name(s).to_string();
            let value = opts.set.iter().rev().find(|(n, _)| *n == name).map(|x| x.1);
            let (value, unit, doc) = if name == "pi" {
                (
                    value.or(Some(std::f64::consts::PI)),
                    Some("1".to_string()),
                    "the constant π",
                )
            } else {
                (value, None, "introduced by a prescribed motion")
            };
            b.params.push(Parameter {
                symbol: e,
                name,
                value,
                unit,
                doc: Some(doc.into()),
            });
        }
        for (name, _) in &opts.set {
            if !b.params.iter().any(|p| p.name == *name) {
                b.problem(
                    0,
                    &format!("--set {name}"),
                    format!("`{name}` is not a parameter of the model"),
                );
            }
        }
        // Kinetic energy from the masses when not given.
        let kinetic = if self.kinetic.is_none() && !masses.is_empty() {
            Some(kinetic_of_masses(b.ctx, &masses, &mut diff))
        } else {
            kinetic
        };
        // Units.
        // (checked on every expression that parsed, so unit problems are listed with the rest)
        if self.coordinates.iter().any(|c| c.unit.is_some()) {
            let t_sym = b.ctx.symbol_id(b.ctx.time()).expect("t");
            let mut sym_dims: Vec<(SymbolId, Option<Dim>)> = vec![(t_sym, Some(Dim::TIME))];
            for (i, c) in self.coordinates.iter().enumerate() {
                let d = c.unit.as_deref().and_then(|u| parse_unit(u).ok());
                sym_dims.push((b.ctx.symbol_id(b.coords[i]).expect("symbol"), d));
                sym_dims.push((
                    b.ctx.symbol_id(rates[i]).expect("symbol"),
                    d.map(|d| d.per(Dim::TIME)),
                ));
            }
            for p in &b.params {
                let d = p.unit.as_deref().and_then(|u| parse_unit(u).ok());
                sym_dims.push((b.ctx.symbol_id(p.symbol).expect("symbol"), d));
            }
            let lookup = |s: SymbolId| sym_dims.iter().find(|x| x.0 == s).and_then(|x| x.1);
            let mut checks: Vec<Check> = Vec::new();
            if let (Some(t), Some(e)) = (&self.kinetic, kinetic) {
                checks.push(("kinetic".into(), t.line, e, Dim::ENERGY, "an energy"));
            }
            if let (Some(t), Some(e)) = (&self.potential, potential) {
                checks.push(("potential".into(), t.line, e, Dim::ENERGY, "an energy"));
            }
            if let (Some(t), Some(e)) = (&self.dissipation, dissipation) {
                checks.push((
                    "dissipation".into(),
                    t.line,
                    e,
                    Dim::POWER,
                    "a power (Rayleigh's dissipation function)",
                ));
            }
            for (key, line, i, e) in &direct {
                let qe = b.ctx.mul(*e, b.coords[*i]);
                checks.push((
                    key.clone(),
                    *line,
                    qe,
                    Dim::ENERGY,
                    "an energy when multiplied by the coordinate",
                ));
            }
            for &(li, e, power) in &load_terms {
                let (want, what) = if power {
                    (Dim::POWER, "a power (force · velocity)")
                } else {
                    (Dim::ENERGY, "an energy (force · position)")
                };
                checks.push((
                    format!("loads[{}]", li + 1),
                    self.loads[li].line,
                    e,
                    want,
                    what,
                ));
            }
            for (&i, pm) in mass_index.iter().zip(&masses) {
                let m = &self.masses[i];
                checks.push((
                    format!("masses[{}].mass", i + 1),
                    m.line,
                    pm.mass,
                    Dim::MASS,
                    "a mass",
                ));
                for &x in &pm.position {
                    checks.push((
                        format!("masses[{}].position", i + 1),
                        m.line,
                        x,
                        Dim::LENGTH,
                        "a length",
                    ));
                }
            }
            for &(i, e) in &prescribed {
                let c = &self.coordinates[i];
                if let Some(d) = c.unit.as_deref().and_then(|u| parse_unit(u).ok()) {
                    checks.push((
                        format!("prescribed.{}", c.name),
                        0,
                        e,
                        d,
                        "the unit of the coordinate",
                    ));
                }
            }
            for (key, line, e, want, what) in checks {
                match dimension_of(b.ctx, e, &lookup) {
                    Err(msg) => b.problem(line, &key, format!("inconsistent units: {msg}")),
                    Ok(Some(d)) if !d.same(want) => b.problem(
                        line,
                        &key,
                        format!(
                            "inconsistent units: `{}` has units {d}, expected {what} ({want})",
                            show(b.ctx, e)
                        ),
                    ),
                    _ => {}
                }
            }
        }
        if !b.problems.is_empty() {
            b.problems.sort_by_key(|p| p.line.unwrap_or(usize::MAX));
            return Err(MechError::problems(&self.name, b.problems));
        }
        let forces: Vec<ExprId> = forces.into_iter().map(|v| b.ctx.add_many(v)).collect();
        let mut parameters = b.params;
        parameters.sort_by(|a, c| a.name.cmp(&c.name));
        let sys = System {
            name: self.name.clone(),
            source: self.source.clone(),
            coordinates: b.coords,
            rates,
            coordinate_units: self.coordinates.iter().map(|c| c.unit.clone()).collect(),
            kinetic: kinetic.expect("checked"),
            potential: potential.expect("checked"),
            dissipation: dissipation.expect("checked"),
            forces,
            masses,
            prescribed,
            quasi,
            parameters,
        };
        if self.kinetic.is_some() && !sys.masses.is_empty() {
            check_masses_match_kinetic(ctx, &sys, &mut diff)?;
        }
        Ok(sys)
    }
}

/// When both `kinetic` and `[[masses]]` are given they must describe the same kinetic energy
/// (else Olsen's method would derive another system): compared at random states.
fn check_masses_match_kinetic(
    ctx: &mut Context,
    sys: &System,
    diff: &mut crate::matrix_util::Partials,
) -> Result<(), MechError> {
    let tm = kinetic_of_masses(ctx, &sys.masses, diff);
    let mut rng = crate::matrix_util::SplitMix(0x5eed);
    for _ in 0..3 {
        let vals = crate::matrix_util::random_state(ctx, sys, &mut rng);
        let r = crate::matrix_util::eval_many(ctx, &[sys.kinetic, tm], &|s| vals.get(s));
        let Ok(r) = r else { continue };
        let scale = r[0].abs().max(r[1].abs()).max(1e-300);
        if (r[0] - r[1]).abs() > 1e-9 * scale {
            return Err(MechError::problems(
                &sys.name,
                vec![Problem {
                    line: None,
                    key: "masses".into(),
                    message: format!(
                        "the kinetic energy of the point masses ({:.6e} J) differs from `kinetic` ({:.6e} J) at a random state: both must describe the same system (Olsen's method uses the masses)",
                        r[1], r[0]
                    ),
                }],
            ));
        }
    }
    Ok(())
}
