//! The built model: every expression parsed and checked, the input of every derivation method.

use crate::random::SplitMix64;
use hamel_sym::expr::FxMap;
use hamel_sym::{Context, ExprId, SymbolId};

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

/// Numeric values of the symbols of a system at one random state: coordinates, rates,
/// accelerations and `t` uniform in `[0.3, 1.3)`, parameters their value (or uniform in
/// `[0.5, 1.5)` when they have none).
pub struct StateValues(pub FxMap<SymbolId, f64>);

impl StateValues {
    /// The value of symbol `s`, if it has one.
    pub fn get(&self, s: SymbolId) -> Option<f64> {
        self.0.get(&s).copied()
    }
}

impl System {
    /// A random state (see [`StateValues`]), for numerical checks of symbolic identities.
    pub fn random_state(&self, ctx: &mut Context, rng: &mut SplitMix64) -> StateValues {
        let mut m: FxMap<SymbolId, f64> = FxMap::default();
        let t = ctx.symbol_id(ctx.time()).expect("t");
        m.insert(t, rng.uniform(0.3, 1.3));
        for &c in &self.coordinates {
            let s = ctx.symbol_id(c).expect("coordinate");
            for k in 0..3 {
                let d = ctx.derivative_of_symbol(s, k);
                let ds = ctx.symbol_id(d).expect("derivative");
                m.insert(ds, rng.uniform(0.3, 1.3));
            }
        }
        for p in &self.parameters {
            let s = ctx.symbol_id(p.symbol).expect("parameter");
            m.insert(s, p.value.unwrap_or_else(|| rng.uniform(0.5, 1.5)));
        }
        StateValues(m)
    }
}
