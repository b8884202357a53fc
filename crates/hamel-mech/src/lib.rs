//! hamel-mech: equations of motion from energies, by every method of the texts.
//!
//! Every method produces one [`EquationsOfMotion`]: `M(q,t) u' = f(q,u,t)`, `q' = G(q) u`.
//!
//! - [`model`]: the model file (TOML) — [`model::Model`] as read, its builder, [`units`];
//! - [`system`]: the built model [`System`] every method takes;
//! - [`methods`]: Lagrange, Whittaker, Olsen, Boltzmann–Hamel ([`methods::quasi`]);
//! - [`derive()`]: the driver (method, [`prescribe`]d motions, mass-matrix check);
//! - [`eom`]: the canonical form; [`linearize`]: `M, C, K`; [`matrix`]: symbolic matrices;
//! - [`builtin`]: the built-in models.

pub mod builtin;
pub mod derive;
pub mod eom;
pub mod error;
pub mod linearize;
pub mod matrix;
pub mod matrix_util;
pub mod methods;
pub mod model;
pub mod prescribe;
pub mod system;

pub use derive::derive;
pub use eom::{ConstraintForce, EquationsOfMotion, Method};
pub use error::{MechError, ModelProblems, Problem};
pub use methods::{lagrange, olsen, quasi, whittaker};
pub use model::{units, BuildOptions, Model};
pub use system::{Parameter, PointMass, System};
