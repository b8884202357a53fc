//! Reference tables kept as data files in `tests/data/` at the repository root, read by every
//! test that needs them (the validation suite here, and hamel-num's tests, which include this
//! file as a module: it uses the standard library only).
//!
//! A table file is CSV with a header of `# key: value` lines before the column names:
//!
//! ```text
//! # citation: where the numbers are published (required)
//! # units: the units of the columns (required)
//! # tolerance: 6e-10 (required; the first word is the number, the rest says why)
//! # note: anything else (any other key is kept too)
//! name,q,value
//! a0,1,-0.455138604
//! ```
//!
//! Blank lines and lines starting with `#` after the header are ignored.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem reading a reference table, with the file and line.
#[derive(Debug, Clone, PartialEq)]
pub struct TableError {
    /// The file (as given to [`ReferenceTable::load`] or [`ReferenceTable::parse`]).
    pub origin: String,
    /// 1-based line, when the problem is on one line.
    pub line: Option<usize>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.origin, self.message),
            None => write!(f, "{}: {}", self.origin, self.message),
        }
    }
}

impl std::error::Error for TableError {}

/// One data row: its line in the file and its fields.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub line: usize,
    pub fields: Vec<String>,
}

/// A reference table: header entries, column names, rows.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTable {
    pub origin: String,
    /// `# key: value` entries in file order.
    pub header: Vec<(String, String)>,
    pub columns: Vec<String>,
    pub rows: Vec<Row>,
    tolerance: f64,
}

/// The folder of the reference tables: `tests/data/` at the repository root (every crate of
/// the workspace lives in `crates/<name>/`).
pub fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

impl ReferenceTable {
    /// Read `tests/data/<file>`.
    pub fn load(file: &str) -> Result<ReferenceTable, TableError> {
        let path = data_dir().join(file);
        let origin = format!("tests/data/{file}");
        let text = std::fs::read_to_string(&path).map_err(|e| TableError {
            origin: origin.clone(),
            line: None,
            message: format!("cannot read the file: {e}"),
        })?;
        ReferenceTable::parse(&text, &origin)
    }

    /// Parse the text of a table file; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<ReferenceTable, TableError> {
        let err = |line: Option<usize>, message: String| TableError {
            origin: origin.to_string(),
            line,
            message,
        };
        let mut header = Vec::new();
        let mut columns: Option<Vec<String>> = None;
        let mut rows = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let l = raw.trim();
            if l.is_empty() {
                continue;
            }
            if let Some(h) = l.strip_prefix('#') {
                if columns.is_none() {
                    if let Some((key, value)) = h.split_once(':') {
                        header.push((key.trim().to_string(), value.trim().to_string()));
                    }
                }
                continue;
            }
            let fields: Vec<String> = l.split(',').map(|f| f.trim().to_string()).collect();
            match &columns {
                None => columns = Some(fields),
                Some(c) => {
                    if fields.len() != c.len() {
                        return Err(err(
                            Some(line),
                            format!(
                                "{} fields, expected {} ({})",
                                fields.len(),
                                c.len(),
                                c.join(",")
                            ),
                        ));
                    }
                    rows.push(Row { line, fields });
                }
            }
        }
        let columns = columns.ok_or_else(|| err(None, "no column names".into()))?;
        for key in ["citation", "units", "tolerance"] {
            if !header.iter().any(|(k, _)| k == key) {
                return Err(err(
                    None,
                    format!("the header has no `# {key}: ...` line (required)"),
                ));
            }
        }
        let tol_text = &header.iter().find(|(k, _)| k == "tolerance").unwrap().1;
        let first = tol_text.split_whitespace().next().unwrap_or("");
        let tolerance = first
            .parse::<f64>()
            .ok()
            .filter(|t| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| {
                err(
                    None,
                    format!(
                        "tolerance `{tol_text}`: expected a non-negative number first, e.g. `6e-10 (why)`"
                    ),
                )
            })?;
        if rows.is_empty() {
            return Err(err(None, "no data rows".into()));
        }
        Ok(ReferenceTable {
            origin: origin.to_string(),
            header,
            columns,
            rows,
            tolerance,
        })
    }

    /// The header entry `key`, if present.
    pub fn header(&self, key: &str) -> Option<&str> {
        self.header
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The citation of the numbers.
    pub fn citation(&self) -> &str {
        self.header("citation").expect("checked on reading")
    }

    /// The tolerance of a comparison with the tabulated numbers (the header's first number).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    fn column(&self, name: &str) -> Result<usize, TableError> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| TableError {
                origin: self.origin.clone(),
                line: None,
                message: format!(
                    "no column `{name}` (the columns are {})",
                    self.columns.join(", ")
                ),
            })
    }

    /// The text of column `name` in every row.
    pub fn texts(&self, name: &str) -> Result<Vec<&str>, TableError> {
        let c = self.column(name)?;
        Ok(self.rows.iter().map(|r| r.fields[c].as_str()).collect())
    }

    /// The numbers of column `name` in every row.
    pub fn numbers(&self, name: &str) -> Result<Vec<f64>, TableError> {
        let c = self.column(name)?;
        self.rows
            .iter()
            .map(|r| {
                r.fields[c].parse::<f64>().map_err(|_| TableError {
                    origin: self.origin.clone(),
                    line: Some(r.line),
                    message: format!("column `{name}`: `{}` is not a number", r.fields[c]),
                })
            })
            .collect()
    }
}

/// One tabulated Mathieu characteristic value.
#[derive(Debug, Clone, PartialEq)]
pub struct CharacteristicValue {
    /// `a0`, `b1`, … (`a_r(q)`: even solution `ce_r`; `b_r(q)`: odd solution `se_r`).
    pub name: String,
    /// The parameter q (dimensionless).
    pub q: f64,
    /// The tabulated value (dimensionless).
    pub value: f64,
}

/// Abramowitz & Stegun Table 20.1 as read from `tests/data/abramowitz-stegun-table-20.1.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct MathieuTable {
    pub rows: Vec<CharacteristicValue>,
    /// The tolerance of a comparison with the tabulated numbers (from the header).
    pub tolerance: f64,
    pub citation: String,
}

/// The Mathieu characteristic values of Abramowitz & Stegun Table 20.1.
pub fn mathieu_characteristic_values() -> Result<MathieuTable, TableError> {
    let t = ReferenceTable::load("abramowitz-stegun-table-20.1.csv")?;
    let names = t.texts("name")?;
    let q = t.numbers("q")?;
    let v = t.numbers("value")?;
    let rows = names
        .iter()
        .zip(q.iter().zip(&v))
        .map(|(n, (q, v))| CharacteristicValue {
            name: n.to_string(),
            q: *q,
            value: *v,
        })
        .collect();
    Ok(MathieuTable {
        rows,
        tolerance: t.tolerance(),
        citation: t.citation().to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_header_columns_and_rows_and_reports_problems() {
        let text =
            "# citation: somewhere\n# units: none\n# tolerance: 1e-3 (why)\nname,x\nA,1.5\n\nB,2\n";
        let t = ReferenceTable::parse(text, "t.csv").unwrap();
        assert_eq!(t.tolerance(), 1e-3);
        assert_eq!(t.citation(), "somewhere");
        assert_eq!(t.texts("name").unwrap(), ["A", "B"]);
        assert_eq!(t.numbers("x").unwrap(), [1.5, 2.0]);
        let e = t.numbers("y").unwrap_err();
        assert!(e.to_string().contains("no column `y`"), "{e}");
        let e = ReferenceTable::parse("# citation: c\n# units: u\nname\nA\n", "t.csv").unwrap_err();
        assert!(e.to_string().contains("tolerance"), "{e}");
        let e = ReferenceTable::parse(
            "# citation: c\n# units: u\n# tolerance: x\nname\nA\n",
            "t.csv",
        )
        .unwrap_err();
        assert!(e.to_string().contains("non-negative number"), "{e}");
        let e = ReferenceTable::parse(
            "# citation: c\n# units: u\n# tolerance: 1\nname,x\nA\n",
            "t.csv",
        )
        .unwrap_err();
        assert_eq!(e.line, Some(5));
        let e = ReferenceTable::parse(
            "# citation: c\n# units: u\n# tolerance: 1\nname,x\nA,one\n",
            "t.csv",
        )
        .unwrap()
        .numbers("x")
        .unwrap_err();
        assert!(e.to_string().starts_with("t.csv:5:"), "{e}");
    }

    #[test]
    fn the_mathieu_table_is_complete() {
        let t = mathieu_characteristic_values().unwrap();
        assert_eq!(t.rows.len(), 10);
        assert_eq!(t.tolerance, 6e-10);
        assert!(t.citation.contains("Abramowitz"));
        assert!(t.rows.iter().all(|r| r.q == 1.0 || r.q == 5.0));
    }
}
