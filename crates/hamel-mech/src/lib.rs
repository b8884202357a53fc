//! hamel-mech: equations of motion from energies, by every method of the texts.
//!
//! Every method produces one [`EquationsOfMotion`]: `M(q,t) u' = f(q,u,t)`, `q' = G(q) u`.

pub mod builtin;
pub mod eom;
pub mod lagrange;
pub mod linearize;
pub mod matrix;
pub mod matrix_util;
pub mod model;
pub mod olsen;
pub mod prescribe;
pub mod quasi;
pub mod units;
pub mod whittaker;

pub use eom::{ConstraintForce, EquationsOfMotion, Method};
pub use model::{BuildOptions, MechError, Model, System};
pub use prescribe::derive;
