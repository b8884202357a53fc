//! Writing results to disk: an output folder that appears whole or not at all, CSV tables
//! with units in the header, pretty JSON, and text / LaTeX files.
//!
//! * [`OutputDir::create`] builds the folder as a hidden sibling `.NAME.partial-<pid>` and
//!   [`OutputDir::finish`] renames it into place, so a run that fails midway (an error, a
//!   panic) leaves no partial output folder behind: dropping an unfinished `OutputDir`
//!   removes the partial folder. An existing folder is refused unless `force` is set; with
//!   `force` the old folder is replaced only once the new one is complete.
//! * Every file is written atomically ([`write_file_atomic`]): to a temporary file in the
//!   same folder, synced, then renamed over the target.
//! * CSV numbers use a shortest round-trip form (Rust's `{}` or `{:e}` for f64, whichever
//!   is plain), so `parse::<f64>()` gives back the exact value; `NaN`, `inf` and `-inf`
//!   are written as such.
//!
//! ```
//! use hamel::results::{OutputDir, Table};
//! let dir = std::env::temp_dir().join(format!("hamel-doc-out-{}", std::process::id()));
//! let out = OutputDir::create(&dir, false)?;
//! let table = Table::new()
//!     .comment("free response, U = 20 m/s")
//!     .column("t", "s", vec![0.0, 0.1])
//!     .column("theta", "rad", vec![0.1, 0.0975]);
//! out.write_csv("response.csv", &table)?;
//! out.write_json("summary.json", &[("flutter_speed_m_s", 23.4)])?;
//! let dir = out.finish()?; // the folder appears only now
//! assert!(std::fs::read_to_string(dir.join("response.csv"))?.contains("t [s],theta [rad]"));
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Something failed while writing or reading results; every variant names the path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output folder exists and `force` was not given.
    #[error("output folder {path} already exists (use --force to replace it)")]
    AlreadyExists {
        /// The existing folder.
        path: PathBuf,
    },
    /// The output path exists but is not a folder, so it is never replaced.
    #[error("output path {path} exists and is not a folder; refusing to replace it")]
    NotAFolder {
        /// The offending path.
        path: PathBuf,
    },
    /// A file name inside the output folder is not a plain relative path.
    #[error("invalid output file name {name:?}: {reason}")]
    InvalidName {
        /// The name given.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// An I/O operation failed.
    #[error("could not {action} {path}: {source}")]
    Io {
        /// What was being done ("create folder", "write", "rename", ...).
        action: &'static str,
        /// The path it was done to.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Serialising a value to JSON failed.
    #[error("could not serialise JSON for {path}: {source}")]
    Json {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// A table is malformed (ragged columns, bad header, unparsable number).
    #[error("table {path}: {message}")]
    Table {
        /// The file being written or read.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

fn io_err<'p>(
    action: &'static str,
    path: &'p Path,
) -> impl FnOnce(std::io::Error) -> OutputError + 'p {
    move |source| OutputError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A temporary sibling of `path`: same folder, hidden name, unique per process and call,
/// keeping the extension (some writers pick the format from it).
pub(crate) fn temp_sibling(path: &Path) -> PathBuf {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let name = format!(".{stem}.tmp-{}-{n}{ext}", std::process::id());
    path.with_file_name(name)
}

/// Write `bytes` to `path` atomically: to a temporary file in the same folder, flushed to
/// disk, then renamed over `path`. On error the temporary file is removed and `path` is
/// untouched.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let tmp = temp_sibling(path);
    let result = (|| {
        let mut f = fs::File::create(&tmp).map_err(io_err("create", &tmp))?;
        f.write_all(bytes).map_err(io_err("write", &tmp))?;
        f.sync_all().map_err(io_err("sync", &tmp))?;
        drop(f);
        fs::rename(&tmp, path).map_err(io_err("rename into place", path))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// An output folder under construction. Files go into a hidden sibling folder
/// `.NAME.partial-<pid>`; [`finish`](Self::finish) moves it to its final name. Dropped
/// without `finish` (an error or panic midway), the partial folder is deleted.
#[derive(Debug)]
pub struct OutputDir {
    final_path: PathBuf,
    partial: PathBuf,
    force: bool,
    finished: bool,
}

impl OutputDir {
    /// Start a new output folder at `path`. Fails with [`OutputError::AlreadyExists`] if
    /// `path` exists and `force` is false; with `force` an existing folder is replaced, but
    /// only by [`finish`](Self::finish). The parent folder must exist.
    pub fn create(path: impl AsRef<Path>, force: bool) -> Result<Self, OutputError> {
        let final_path = path.as_ref().to_path_buf();
        let name = final_path
            .file_name()
            .ok_or_else(|| OutputError::InvalidName {
                name: final_path.display().to_string(),
                reason: "an output folder path must end in a folder name",
            })?
            .to_string_lossy()
            .into_owned();
        check_existing(&final_path, force)?;
        let partial = final_path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
        if partial.exists() {
            // Left by an earlier crashed run of a process with the same id.
            fs::remove_dir_all(&partial).map_err(io_err("remove stale folder", &partial))?;
        }
        fs::create_dir(&partial).map_err(io_err("create folder", &partial))?;
        Ok(Self {
            final_path,
            partial,
            force,
            finished: false,
        })
    }

    /// The folder's final path (where it will be after [`finish`](Self::finish)).
    pub fn final_path(&self) -> &Path {
        &self.final_path
    }

    /// The path of file `name` inside the folder under construction, for writers that take a
    /// path (such as the plot functions). `name` must be relative, without `..`; missing
    /// subfolders are created.
    pub fn file_path(&self, name: &str) -> Result<PathBuf, OutputError> {
        let rel = Path::new(name);
        if name.is_empty() {
            return Err(OutputError::InvalidName {
                name: name.into(),
                reason: "empty name",
            });
        }
        if !rel
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        {
            return Err(OutputError::InvalidName {
                name: name.into(),
                reason: "expected a relative path inside the output folder, without '..'",
            });
        }
        let path = self.partial.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(io_err("create folder", parent))?;
        }
        Ok(path)
    }

    /// Write raw bytes to file `name` atomically; returns the file's path.
    pub fn write_bytes(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        let path = self.file_path(name)?;
        write_file_atomic(&path, bytes)?;
        Ok(path)
    }

    /// Write a text file (plain text, Markdown, LaTeX, ...) atomically.
    pub fn write_text(&self, name: &str, text: &str) -> Result<PathBuf, OutputError> {
        self.write_bytes(name, text.as_bytes())
    }

    /// Write `value` as pretty-printed JSON (with a trailing newline).
    pub fn write_json<T: serde::Serialize + ?Sized>(
        &self,
        name: &str,
        value: &T,
    ) -> Result<PathBuf, OutputError> {
        let path = self.file_path(name)?;
        let mut text = serde_json::to_string_pretty(value).map_err(|source| OutputError::Json {
            path: path.clone(),
            source,
        })?;
        text.push('\n');
        write_file_atomic(&path, text.as_bytes())?;
        Ok(path)
    }

    /// Write `table` as CSV (see [`Table::to_csv`]).
    pub fn write_csv(&self, name: &str, table: &Table) -> Result<PathBuf, OutputError> {
        let path = self.file_path(name)?;
        let text = table.to_csv().map_err(|message| OutputError::Table {
            path: path.clone(),
            message,
        })?;
        write_file_atomic(&path, text.as_bytes())?;
        Ok(path)
    }

    /// Move the completed folder to its final path and return that path. With `force`, an
    /// existing folder there is replaced (renamed aside, then deleted).
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        check_existing(&self.final_path, self.force)?;
        let mut old = None;
        if self.final_path.exists() {
            let aside = temp_sibling(&self.final_path.with_extension("old"));
            fs::rename(&self.final_path, &aside)
                .map_err(io_err("move old folder aside", &self.final_path))?;
            old = Some(aside);
        }
        if let Err(e) = fs::rename(&self.partial, &self.final_path) {
            if let Some(aside) = &old {
                let _ = fs::rename(aside, &self.final_path);
            }
            return Err(OutputError::Io {
                action: "move finished output folder into place",
                path: self.final_path.clone(),
                source: e,
            });
        }
        self.finished = true;
        if let Some(aside) = old {
            fs::remove_dir_all(&aside).map_err(io_err("remove old folder", &aside))?;
        }
        Ok(self.final_path.clone())
    }
}

fn check_existing(path: &Path, force: bool) -> Result<(), OutputError> {
    match fs::symlink_metadata(path) {
        Ok(meta) if !meta.is_dir() => Err(OutputError::NotAFolder {
            path: path.to_path_buf(),
        }),
        Ok(_) if !force => Err(OutputError::AlreadyExists {
            path: path.to_path_buf(),
        }),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(OutputError::Io {
            action: "inspect",
            path: path.to_path_buf(),
            source,
        }),
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.finished {
            let _ = fs::remove_dir_all(&self.partial);
        }
    }
}

/// One named column of numbers with its unit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Column {
    /// Quantity name, e.g. `t` or `pitch_rate`.
    pub name: String,
    /// Unit, e.g. `s` or `rad/s`; empty for none (then the header is the name alone).
    pub unit: String,
    /// The values, one per row.
    pub values: Vec<f64>,
}

impl Column {
    /// A column `name [unit]`.
    pub fn new(name: impl Into<String>, unit: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            values,
        }
    }

    /// The CSV header cell: `name [unit]`, or `name` when the unit is empty.
    pub fn header(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// A table of equal-length numeric columns, written as CSV with `# ` comment lines first
/// (for provenance: model, citation, settings), then the header, then one row per sample.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table {
    /// Comment lines written before the header, each prefixed with `# `.
    pub comments: Vec<String>,
    /// The columns, all of one length.
    pub columns: Vec<Column>,
}

/// Format an f64 so that `str::parse::<f64>` gives back exactly the same value, in the
/// shorter of plain (`0.125`) and exponent (`1.5e-9`) notation.
pub fn format_f64(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn csv_quote(cell: &str) -> String {
    if cell.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_string()
    }
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a comment line (builder style).
    pub fn comment(mut self, line: impl Into<String>) -> Self {
        self.comments.push(line.into());
        self
    }

    /// Add a column (builder style).
    pub fn column(
        mut self,
        name: impl Into<String>,
        unit: impl Into<String>,
        values: Vec<f64>,
    ) -> Self {
        self.columns.push(Column::new(name, unit, values));
        self
    }

    /// Number of rows (0 for a table without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// The column called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The CSV text. Errors (as a message) if the columns differ in length.
    pub fn to_csv(&self) -> Result<String, String> {
        let rows = self.rows();
        if let Some(c) = self.columns.iter().find(|c| c.values.len() != rows) {
            return Err(format!(
                "column {:?} has {} values but column {:?} has {rows}",
                c.name,
                c.values.len(),
                self.columns[0].name
            ));
        }
        let mut out = String::new();
        for line in &self.comments {
            for l in line.lines() {
                let _ = writeln!(out, "# {l}");
            }
        }
        let header: Vec<String> = self
            .columns
            .iter()
            .map(|c| csv_quote(&c.header()))
            .collect();
        let _ = writeln!(out, "{}", header.join(","));
        for r in 0..rows {
            for (i, c) in self.columns.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&format_f64(c.values[r]));
            }
            out.push('\n');
        }
        Ok(out)
    }

    /// Parse CSV text as written by [`to_csv`](Self::to_csv): `#` comment lines, a header of
    /// `name [unit]` cells, then numeric rows. Blank lines are ignored.
    pub fn from_csv(text: &str) -> Result<Self, String> {
        let mut table = Table::new();
        let mut header_seen = false;
        for (lineno, line) in text.lines().enumerate() {
            let line = line.trim_end_matches('\r');
            if line.trim().is_empty() {
                continue;
            }
            if let Some(c) = line.strip_prefix('#') {
                if !header_seen {
                    table
                        .comments
                        .push(c.strip_prefix(' ').unwrap_or(c).to_string());
                }
                continue;
            }
            if !header_seen {
                header_seen = true;
                for cell in split_csv_line(line) {
                    let cell = cell.trim();
                    let (name, unit) =
                        match cell.strip_suffix(']').and_then(|s| s.rsplit_once(" [")) {
                            Some((n, u)) => (n.trim(), u.trim()),
                            None => (cell, ""),
                        };
                    table.columns.push(Column::new(name, unit, Vec::new()));
                }
                continue;
            }
            let cells = split_csv_line(line);
            if cells.len() != table.columns.len() {
                return Err(format!(
                    "line {}: {} cells, expected {} (one per header column)",
                    lineno + 1,
                    cells.len(),
                    table.columns.len()
                ));
            }
            for (cell, col) in cells.iter().zip(&mut table.columns) {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    format!(
                        "line {}: column {:?}: {:?} is not a number",
                        lineno + 1,
                        col.name,
                        cell
                    )
                })?;
                col.values.push(v);
            }
        }
        if !header_seen {
            return Err("no header line".into());
        }
        Ok(table)
    }

    /// Read a CSV file written by [`to_csv`](Self::to_csv) (see [`from_csv`](Self::from_csv)).
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        let path = path.as_ref();
        let text = fs::read_to_string(path).map_err(io_err("read", path))?;
        Self::from_csv(&text).map_err(|message| OutputError::Table {
            path: path.to_path_buf(),
            message,
        })
    }

    /// The table as a LaTeX `tabular` (booktabs rules), numbers printed with `digits`
    /// significant digits; header cells are `name [unit]` with `_` escaped.
    pub fn to_latex(&self, digits: usize) -> String {
        let digits = digits.max(1);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "\\begin{{tabular}}{{{}}}",
            "r".repeat(self.columns.len())
        );
        out.push_str("\\toprule\n");
        let header: Vec<String> = self
            .columns
            .iter()
            .map(|c| latex_escape(&c.header()))
            .collect();
        let _ = writeln!(out, "{} \\\\", header.join(" & "));
        out.push_str("\\midrule\n");
        for r in 0..self.rows() {
            let cells: Vec<String> = self
                .columns
                .iter()
                .map(|c| {
                    let v = c.values.get(r).copied().unwrap_or(f64::NAN);
                    latex_number(v, digits)
                })
                .collect();
            let _ = writeln!(out, "{} \\\\", cells.join(" & "));
        }
        out.push_str("\\bottomrule\n\\end{tabular}\n");
        out
    }
}

fn latex_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '_' | '%' | '&' | '#' | '$' | '{' | '}' => {
                out.push('\\');
                out.push(ch);
            }
            _ => out.push(ch),
        }
    }
    out
}

fn latex_number(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "--".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let exp = v.abs().log10().floor() as i32;
    if (-3..6).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        let s = format!("{:.*e}", digits - 1, v);
        match s.split_once('e') {
            Some((m, e)) => format!("${m}\\times10^{{{e}}}$"),
            None => s,
        }
    }
}

fn split_csv_line(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cur)),
            _ => cur.push(ch),
        }
    }
    cells.push(cur);
    cells
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A fresh, unique, not-yet-existing path in the system temp folder.
    pub(crate) fn unique_temp_path(tag: &str) -> PathBuf {
        static N: AtomicU64 = AtomicU64::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        std::env::temp_dir().join(format!(
            "hamel-test-{tag}-{}-{nanos}-{n}",
            std::process::id()
        ))
    }

    fn leftovers(parent: &Path, name: &str) -> Vec<String> {
        fs::read_dir(parent)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(name))
            .collect()
    }

    #[test]
    fn f64_round_trips_through_csv_text() {
        let values = vec![
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            -2.5e-300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            123456789.12345679,
            1e15,
            9.999999999999999e14,
            std::f64::consts::PI,
            -1e-5,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for &v in &values {
            let s = format_f64(v);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v:?} -> {s}");
        }
        assert_eq!(format_f64(0.25), "0.25");
        assert_eq!(format_f64(1.5e-9), "1.5e-9");
        assert!(format_f64(f64::NAN).parse::<f64>().unwrap().is_nan());

        let table = Table::new()
            .comment("case: pitch-plunge, Theodorsen")
            .column("t", "s", values.clone())
            .column("pitch, rate", "rad/s", values.iter().map(|v| -v).collect())
            .column("mode", "", vec![1.0; values.len()]);
        let csv = table.to_csv().unwrap();
        assert!(csv
            .starts_with("# case: pitch-plunge, Theodorsen\nt [s],\"pitch, rate [rad/s]\",mode\n"));
        let back = Table::from_csv(&csv).unwrap();
        assert_eq!(back.comments, table.comments);
        for (a, b) in back.columns.iter().zip(&table.columns) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.unit, b.unit);
            let bits = |c: &Column| c.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn ragged_table_and_bad_csv_are_errors() {
        let t = Table::new()
            .column("a", "", vec![1.0, 2.0])
            .column("b", "", vec![1.0]);
        let msg = t.to_csv().unwrap_err();
        assert!(msg.contains("\"b\" has 1 values"), "{msg}");
        let msg = Table::from_csv("x [m],y [m]\n1,2\n3,foo\n").unwrap_err();
        assert!(msg.contains("line 3") && msg.contains("\"y\""), "{msg}");
        assert!(Table::from_csv("x,y\n1\n").unwrap_err().contains("1 cells"));
    }

    #[test]
    fn output_dir_refuses_existing_and_force_replaces_after_success() {
        let path = unique_temp_path("outdir");
        let out = OutputDir::create(&path, false).unwrap();
        out.write_text("a.txt", "first").unwrap();
        out.write_json("r.json", &vec![1.0, 2.0]).unwrap();
        assert!(!path.exists(), "folder must not appear before finish");
        assert_eq!(out.finish().unwrap(), path);
        assert_eq!(fs::read_to_string(path.join("a.txt")).unwrap(), "first");
        assert_eq!(
            fs::read_to_string(path.join("r.json")).unwrap(),
            "[\n  1.0,\n  2.0\n]\n"
        );

        match OutputDir::create(&path, false) {
            Err(OutputError::AlreadyExists { path: p }) => assert_eq!(p, path),
            other => panic!("expected AlreadyExists, got {other:?}"),
        }

        let out = OutputDir::create(&path, true).unwrap();
        out.write_text("b.txt", "second").unwrap();
        // The old folder is untouched until finish.
        assert!(path.join("a.txt").exists());
        out.finish().unwrap();
        assert!(!path.join("a.txt").exists());
        assert_eq!(fs::read_to_string(path.join("b.txt")).unwrap(), "second");

        let parent = path.parent().unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(leftovers(parent, &name), vec![name.clone()]);
        fs::remove_dir_all(&path).unwrap();
    }

    #[test]
    fn failure_midway_leaves_nothing_and_keeps_old_folder() {
        let path = unique_temp_path("fail");
        let parent = path.parent().unwrap().to_path_buf();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();

        let run = |force: bool| -> Result<PathBuf, OutputError> {
            let out = OutputDir::create(&path, force)?;
            out.write_text("partial.txt", "half")?;
            // A failing step: a ragged table.
            let bad = Table::new()
                .column("a", "", vec![1.0])
                .column("b", "", vec![]);
            out.write_csv("bad.csv", &bad)?;
            out.finish()
        };
        let err = run(false).unwrap_err();
        assert!(matches!(err, OutputError::Table { .. }), "{err}");
        assert!(err.to_string().contains("bad.csv"), "{err}");
        assert!(
            leftovers(&parent, &name).is_empty(),
            "{:?}",
            leftovers(&parent, &name)
        );

        // A panic midway is cleaned up as well.
        let p2 = path.clone();
        let r = std::panic::catch_unwind(move || {
            let out = OutputDir::create(&p2, false).unwrap();
            out.write_text("x.txt", "x").unwrap();
            panic!("simulated crash");
        });
        assert!(r.is_err());
        assert!(leftovers(&parent, &name).is_empty());

        // With force, a failed run keeps the old folder intact.
        let out = OutputDir::create(&path, false).unwrap();
        out.write_text("keep.txt", "old").unwrap();
        out.finish().unwrap();
        assert!(run(true).is_err());
        assert_eq!(fs::read_to_string(path.join("keep.txt")).unwrap(), "old");
        assert!(!path.join("partial.txt").exists());
        assert_eq!(leftovers(&parent, &name), vec![name.clone()]);
        fs::remove_dir_all(&path).unwrap();
    }

    #[test]
    fn bad_names_and_non_folder_targets_are_errors() {
        let path = unique_temp_path("names");
        let out = OutputDir::create(&path, false).unwrap();
        for bad in ["", "../x.csv", "/etc/passwd"] {
            assert!(
                matches!(out.file_path(bad), Err(OutputError::InvalidName { .. })),
                "{bad}"
            );
        }
        let p = out.write_text("sub/dir/t.tex", "\\alpha").unwrap();
        assert!(p.ends_with("sub/dir/t.tex"));
        let done = out.finish().unwrap();
        assert!(done.join("sub/dir/t.tex").is_file());
        fs::remove_dir_all(&done).unwrap();

        let file = unique_temp_path("file");
        fs::write(&file, "x").unwrap();
        assert!(matches!(
            OutputDir::create(&file, true),
            Err(OutputError::NotAFolder { .. })
        ));
        fs::remove_file(&file).unwrap();
    }

    #[test]
    fn latex_table_has_units_and_escapes() {
        let t = Table::new()
            .column("flutter_speed", "m/s", vec![123.456, 1.0e-7])
            .column("omega", "rad/s", vec![0.5, f64::NAN]);
        let tex = t.to_latex(3);
        assert!(
            tex.contains("flutter\\_speed [m/s] & omega [rad/s] \\\\"),
            "{tex}"
        );
        assert!(tex.contains("123 & 0.500 \\\\"), "{tex}");
        assert!(tex.contains("$1.00\\times10^{-7}$ & -- \\\\"), "{tex}");
    }
}
