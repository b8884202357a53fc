//! Errors of model building and derivation: every problem of a model file at once, with its
//! key and line, and the derivation errors.

use std::fmt;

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
    Quasi(#[from] crate::methods::quasi::QuasiError),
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
