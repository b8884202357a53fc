//! Analyses of a loaded model ([`crate::session::Session`]), each a free function with a
//! documented options struct and a typed, serialisable result that knows how to write itself
//! (CSV, JSON, plots) into an [`crate::results::OutputDir`].
//!
//! | analysis | module | needs |
//! |---|---|---|
//! | time simulation | [`simulate`] | any model |
//! | equilibrium + modes | [`modes`] | time-invariant equations |
//! | Floquet multipliers | [`floquet`] | time-periodic equations |
//! | sweeps, boundaries, charts | [`stability`] | either of the two above at each point |
//! | boundary curves, side-by-side simulations | [`compose`] | the analyses above |

pub mod compose;
pub mod floquet;
pub mod modes;
pub mod simulate;
pub mod stability;

use crate::plot::PlotError;
use crate::results::OutputError;
use crate::session::SessionError;

/// Makes a progress callback `(done, total)` for the named analysis, or none (no terminal).
pub type ProgressFactory<'a> = &'a dyn Fn(&str) -> Option<Box<dyn Fn(usize, usize) + Sync>>;

/// Errors of the analyses.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error("simulation of `{model}` failed: {source}")]
    Integration {
        model: String,
        #[source]
        source: hamel_num::ode::OdeError,
    },
    #[error("equilibrium of `{model}`: {source}")]
    Equilibrium {
        model: String,
        #[source]
        source: hamel_num::equilibrium::EquilibriumError,
    },
    #[error("modes of `{model}`: {source}")]
    Modes {
        model: String,
        #[source]
        source: hamel_num::modes::ModesError,
    },
    #[error("Floquet analysis of `{model}`: {source}")]
    Floquet {
        model: String,
        #[source]
        source: hamel_num::floquet::FloquetError,
    },
    #[error("`{model}` depends explicitly on time (prescribed motion or t in the model), so it has no equilibrium to take modes about; use `floquet` for periodic motion, or prescribe a motion that makes the equations time-invariant")]
    TimeDependent { model: String },
    #[error("invalid option `{name}` = {value}: {expected}")]
    BadOption {
        name: String,
        value: String,
        expected: String,
    },
    #[error("`{model}` at {at}: {source}")]
    AtPoint {
        model: String,
        at: String,
        #[source]
        source: Box<AnalysisError>,
    },
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Check an option is a finite number satisfying `ok`.
pub(crate) fn check_option(
    name: &str,
    value: f64,
    ok: bool,
    expected: &str,
) -> Result<(), AnalysisError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(AnalysisError::BadOption {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        })
    }
}
