//! The one canonical form every derivation method produces:
//!
//! ```text
//!     M(q, t) · u' = f(q, u, t)          (dynamics)
//!     q' = G(q) · u                      (kinematics)
//! ```
//!
//! with added first-order states `z' = g(q, u, z, inputs, t)` and named inputs (controls,
//! loads) that `f` and `g` may read.
//!
//! For ordinary generalised coordinates the speeds are the coordinate rates (`u = q'`,
//! `G = I`); for quasi-coordinates (Boltzmann–Hamel) they are the named quasi-velocities
//! (body-axis `u v w p q r`, say). Prescribed (rheonomic) coordinates have left the state:
//! their equations survive as `constraint_forces`, the generalised force the prescribed motion
//! needs, as Olsen reports it.

use hamel_sym::{Context, ExprId};

/// Which derivation produced the equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Lagrange's equations `d/dt ∂T/∂q' − ∂T/∂q + ∂V/∂q + ∂D/∂q' = Q`.
    Lagrange,
    /// Whittaker's explicit form with Christoffel symbols of the first kind.
    Whittaker,
    /// Olsen's form from the position partials (mass integrals `m_ij`, `m_ijk`).
    Olsen,
    /// Boltzmann–Hamel: Lagrange's equations in quasi-coordinates.
    Quasi,
}

impl Method {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Lagrange => "lagrange",
            Method::Whittaker => "whittaker",
            Method::Olsen => "olsen",
            Method::Quasi => "quasi",
        }
    }

    /// Parse a command-line name.
    pub fn from_name(s: &str) -> Option<Method> {
        Some(match s {
            "lagrange" => Method::Lagrange,
            "whittaker" => Method::Whittaker,
            "olsen" => Method::Olsen,
            "quasi" | "boltzmann-hamel" | "hamel" => Method::Quasi,
            _ => return None,
        })
    }

    pub const ALL: [Method; 4] = [
        Method::Lagrange,
        Method::Whittaker,
        Method::Olsen,
        Method::Quasi,
    ];
}

/// The generalised force a prescribed coordinate's motion requires.
#[derive(Clone, Debug)]
pub struct ConstraintForce {
    /// The prescribed coordinate (e.g. `theta`).
    pub coordinate: ExprId,
    /// Its prescribed motion as a function of `t` (and parameters).
    pub motion: ExprId,
    /// The required generalised force, an expression in `q, u, u', t` (with `u'` the speed
    /// derivative symbols of the free coordinates): substitute the solved `u'` to evaluate it.
    pub force: ExprId,
}

/// Equations of motion in the canonical form `M(q,t) u' = f(q,u,t)`, `q' = G(q) u`.
///
/// All expressions live in the [`Context`] the derivation used.
#[derive(Clone, Debug)]
pub struct EquationsOfMotion {
    /// Display name of the system.
    pub name: String,
    /// Method that derived these equations.
    pub method: Method,
    /// Free generalised coordinates `q` (coordinate symbols), in state order.
    pub coordinates: Vec<ExprId>,
    /// Speeds `u`: the coordinate rates `q'` or named quasi-velocities (coordinate symbols, so
    /// that `u'` exists).
    pub speeds: Vec<ExprId>,
    /// `M(q, t)`, `n × n` row-major rows.
    pub mass_matrix: Vec<Vec<ExprId>>,
    /// `f(q, u, t)`, length `n`.
    pub forcing: Vec<ExprId>,
    /// `q'_i` in terms of `q` and `u`, length `n` (`q'_i = u_i` for ordinary coordinates).
    pub kinematics: Vec<ExprId>,
    /// Parameter symbols the equations depend on, sorted by name.
    pub parameters: Vec<ExprId>,
    /// Prescribed coordinates with the force each needs.
    pub constraint_forces: Vec<ConstraintForce>,
    /// Named inputs (controls, loads), input symbols, sorted by declaration order; not in
    /// `parameters`. `forcing` and `added_rates` may contain them.
    pub inputs: Vec<ExprId>,
    /// Default value of each input (SI), if given.
    pub input_values: Vec<Option<f64>>,
    /// Added first-order states `z` (symbols of coordinate kind so that `z'` exists), after
    /// the speeds in the state `(q, u, z)`. `forcing` may contain them.
    pub added_states: Vec<ExprId>,
    /// `z' = g(q, u, z, inputs, t)` per added state, with coordinate rates already replaced
    /// by the kinematics (`q' = G u`) and prescribed motions substituted.
    pub added_rates: Vec<ExprId>,
}

impl EquationsOfMotion {
    /// Number of degrees of freedom (free coordinates).
    pub fn ndof(&self) -> usize {
        self.coordinates.len()
    }

    /// Length of the state `(q, u, z)`: `2 ndof` plus the added states.
    pub fn state_len(&self) -> usize {
        2 * self.ndof() + self.added_states.len()
    }

    /// Take the inputs and added states of `sys` into equations derived without them: the
    /// rates with `q' → kinematics` and `map` (prescribed motions) substituted, and the
    /// inputs removed from `parameters`.
    pub(crate) fn attach_inputs_and_states(
        &mut self,
        ctx: &mut Context,
        sys: &crate::system::System,
        map: &[(ExprId, ExprId)],
    ) {
        self.inputs = sys.inputs.iter().map(|i| i.symbol).collect();
        self.input_values = sys.inputs.iter().map(|i| i.value).collect();
        self.added_states = sys.added_states.iter().map(|z| z.symbol).collect();
        self.parameters.retain(|p| !self.inputs.contains(p));
        let rates: Vec<ExprId> = sys.added_states.iter().map(|z| z.rate).collect();
        let mut full_map = map.to_vec();
        for (i, &q) in self.coordinates.iter().enumerate() {
            let s = ctx.symbol_id(q).expect("coordinate is a symbol");
            let qd = ctx.derivative_of_symbol(s, 1);
            if qd != self.kinematics[i] {
                full_map.push((qd, self.kinematics[i]));
            }
        }
        self.added_rates = ctx.subs_many(&rates, &full_map);
        // parameters read only by the rates
        let mut extra = Vec::new();
        for &e in &self.added_rates {
            for s in ctx.free_symbols(e) {
                let x = ctx.symbol_info(s).expr();
                if matches!(ctx.symbol_info(s).kind, hamel_sym::SymbolKind::Parameter)
                    && !self.parameters.contains(&x)
                    && !self.inputs.contains(&x)
                    && !extra.contains(&x)
                {
                    extra.push(x);
                }
            }
        }
        if !extra.is_empty() {
            self.parameters.extend(extra);
            let name = |x: &ExprId| {
                ctx.symbol_name(ctx.symbol_id(*x).expect("symbol"))
                    .to_string()
            };
            self.parameters.sort_by_key(name);
        }
    }

    /// The residual of the dynamics, `M u' − f`, as expressions in `q, u, u', t`.
    pub fn residual(&self, ctx: &mut Context) -> Vec<ExprId> {
        let n = self.ndof();
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let mut terms = Vec::with_capacity(n + 1);
            for j in 0..n {
                let s = ctx.symbol_id(self.speeds[j]).expect("speed is a symbol");
                let ud = ctx.derivative_of_symbol(s, 1);
                terms.push(ctx.mul(self.mass_matrix[i][j], ud));
            }
            terms.push(ctx.neg(self.forcing[i]));
            out.push(ctx.add_many(terms));
        }
        out
    }
}
