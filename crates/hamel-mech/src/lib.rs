//! hamel-mech: equations of motion from energies, by every method of the texts.
//!
//! Every method produces one [`EquationsOfMotion`]: `M(q,t) u' = f(q,u,t)`, `q' = G(q) u`.

pub mod eom;

pub use eom::{ConstraintForce, EquationsOfMotion, Method};
