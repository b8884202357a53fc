//! hamel-num: numerics that know nothing of symbols.
//!
//! Every analysis is a free function over `&impl Dynamics` with a `Default` options struct and
//! a typed result. Depends on no symbolic code, so a hand-written model reaches the numerics
//! through the same trait as a derived one.

pub mod boundary;
pub mod chart;
pub mod equilibrium;
pub mod dynamics;
pub mod floquet;
pub mod ode;
pub mod test_systems;
pub mod linalg;
pub mod linearize;
pub mod modes;
pub mod sweep;
pub mod track;

pub use dynamics::{Dynamics, Jacobian, Periodic};
