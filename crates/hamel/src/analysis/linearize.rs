//! The equations linearised about an operating point, in state-space form
//! `δx' = A δx + B δw`: `A = ∂x'/∂x` (states `[q, u, z]`, added first-order states included)
//! and `B = ∂x'/∂w` (the model's named inputs), both exact (compiled symbolic derivatives).
//! The operating point is taken as given (use [`crate::analysis::trim`] or `modes` to find an
//! equilibrium first); its residual `max |x'|` is reported.

use super::AnalysisError;
use crate::format::fmt_sig;
use crate::results::{OutputDir, Table};
use crate::session::Session;
use hamel_num::{Dynamics, Jacobian};
use serde::Serialize;

/// `A` and `B` at an operating point.
#[derive(Clone, Debug, Serialize)]
pub struct StateSpace {
    pub model: String,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
    /// The operating point `[q, u, z]`.
    pub operating_point: Vec<f64>,
    /// `max |x'|` there (zero at an equilibrium).
    pub residual: f64,
    /// `A`, row-major `n × n`.
    pub a: Vec<f64>,
    /// `B`, row-major `n × m` (`m` inputs).
    pub b: Vec<f64>,
}

/// Linearise the session's equations at state `x` and parameters (and inputs) `params`.
pub fn linearize(
    session: &Session,
    x: &[f64],
    params: &[f64],
) -> Result<StateSpace, AnalysisError> {
    let sys = &session.compiled;
    sys.check_mass_matrix(0.0, x, params)
        .map_err(|e| AnalysisError::Session(e.into()))?;
    let n = sys.nstates();
    let m = sys.ninputs();
    let mut a = vec![0.0; n * n];
    sys.jacobian_into(0.0, x, params, &mut a);
    let mut b = vec![0.0; n * m];
    sys.input_matrix_into(0.0, x, params, &mut b);
    let dx = sys.rhs(0.0, x, params);
    Ok(StateSpace {
        model: session.name().to_string(),
        state_names: sys.state_names(),
        input_names: sys.input_names().to_vec(),
        operating_point: x.to_vec(),
        residual: dx.iter().fold(0.0f64, |r, v| r.max(v.abs())),
        a,
        b,
    })
}

impl StateSpace {
    /// Rows of a matrix as JSON arrays.
    fn rows(v: &[f64], cols: usize) -> Vec<Vec<f64>> {
        if cols == 0 {
            return vec![Vec::new(); v.len()];
        }
        v.chunks(cols).map(|r| r.to_vec()).collect()
    }

    /// `{"state_names", "input_names", "A": [[...]], "B": [[...]], "operating_point", "residual"}`.
    pub fn json(&self) -> serde_json::Value {
        let n = self.state_names.len();
        let m = self.input_names.len();
        let b = if m == 0 {
            vec![Vec::<f64>::new(); n]
        } else {
            Self::rows(&self.b, m)
        };
        serde_json::json!({
            "model": self.model,
            "state_names": self.state_names,
            "input_names": self.input_names,
            "A": Self::rows(&self.a, n),
            "B": b,
            "operating_point": self.state_names.iter().zip(&self.operating_point)
                .map(|(k, v)| (k.clone(), serde_json::json!(v)))
                .collect::<serde_json::Map<String, serde_json::Value>>(),
            "residual": self.residual,
        })
    }

    /// `A` and `B` as aligned text with row and column names.
    pub fn text(&self) -> String {
        let n = self.state_names.len();
        let m = self.input_names.len();
        let w = 12;
        let label = self
            .state_names
            .iter()
            .map(|s| s.len() + 1)
            .max()
            .unwrap_or(4)
            .max(6);
        let matrix = |title: &str, cols: &[String], v: &[f64]| -> String {
            let mut s = format!("{title} (rows: d/dt of the states)\n{:label$}", "");
            for c in cols {
                s.push_str(&format!(" {c:>w$}"));
            }
            s.push('\n');
            for (i, r) in self.state_names.iter().enumerate() {
                s.push_str(&format!("{:label$}", format!("{r}'")));
                for j in 0..cols.len() {
                    s.push_str(&format!(" {:>w$}", fmt_sig(v[i * cols.len() + j], 6)));
                }
                s.push('\n');
            }
            s
        };
        let mut s = matrix("A = dx'/dx", &self.state_names, &self.a);
        if m > 0 {
            s.push('\n');
            s.push_str(&matrix("B = dx'/dw", &self.input_names, &self.b));
        } else {
            s.push_str("\nB: the model has no inputs\n");
        }
        let _ = n;
        s
    }

    /// Write `STEM.json`, `STEM-A.csv`, `STEM-B.csv` and `STEM.txt`.
    pub fn write(&self, out: &OutputDir, stem: &str) -> Result<(), AnalysisError> {
        out.write_json(&format!("{stem}.json"), &self.json())?;
        out.write_text(&format!("{stem}.txt"), &self.text())?;
        let n = self.state_names.len();
        let mut t = Table::new().comment(format!(
            "A = dx'/dx of {} (rows: d/dt of the states)",
            self.model
        ));
        for (j, c) in self.state_names.iter().enumerate() {
            t = t.column(c, "", (0..n).map(|i| self.a[i * n + j]).collect());
        }
        out.write_csv(&format!("{stem}-A.csv"), &t)?;
        let m = self.input_names.len();
        if m > 0 {
            let mut t = Table::new().comment(format!("B = dx'/dw of {}", self.model));
            for (j, c) in self.input_names.iter().enumerate() {
                t = t.column(c, "", (0..n).map(|i| self.b[i * m + j]).collect());
            }
            out.write_csv(&format!("{stem}-B.csv"), &t)?;
        }
        Ok(())
    }
}
