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
//! * Left-over partial folders of runs that were killed (Ctrl-C, `kill`, a power cut: there
//!   is no signal handler, so nothing removes them at that moment) are removed by the next
//!   [`OutputDir::create`] of the same name, once their process is gone (see there).
//! * [`OutputDir::finish_partial`] keeps what was written when a later step failed: the
//!   folder appears with a `FAILED.txt` naming each failure.
//! * CSV files begin with their header line (`t [s],theta [rad]`), so `pandas.read_csv`
//!   reads them as they are; a table's notes (model, citation, settings) go to a sidecar
//!   `NAME.csv.meta.json` ([`csv_meta_path`]).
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
//! assert!(std::fs::read_to_string(dir.join("response.csv"))?.starts_with("t [s],theta [rad]\n"));
//! let back = Table::read_csv(dir.join("response.csv"))?; // notes from response.csv.meta.json
//! assert_eq!(back.comments, ["free response, U = 20 m/s"]);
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
    ///
    /// Stale partial folders of the same name (`.NAME.partial-PID` or
    /// `.NAME.partial-PID-N`, left by a killed run) are removed first when their process is
    /// gone: on Linux when `/proc/PID` does not exist; elsewhere (or without `/proc`) only
    /// when older than a day ([`STALE_PARTIAL_AGE`]). A partial folder of a live process
    /// (including this one) is never touched. On a folder shared between machines a
    /// process id names a process of the machine that checks, so run on one machine at a
    /// time per output folder.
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
        remove_stale_partials(&final_path, &name)?;
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let partial =
            final_path.with_file_name(format!(".{name}.partial-{}-{n}", std::process::id()));
        if partial.exists() {
            // Left by an earlier killed run of a process with the same id (ids are reused).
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

    /// Write `table` as CSV (see [`Table::to_csv`]: the header is the first line) and, when
    /// the table has notes, the sidecar `NAME.meta.json` next to it (see [`csv_meta_path`]
    /// and [`Table::meta_json`]). Returns the CSV's path.
    pub fn write_csv(&self, name: &str, table: &Table) -> Result<PathBuf, OutputError> {
        let path = self.file_path(name)?;
        let text = table.to_csv().map_err(|message| OutputError::Table {
            path: path.clone(),
            message,
        })?;
        let meta = csv_meta_path(&path);
        if table.comments.is_empty() {
            // no notes: no sidecar (nor one left from an earlier table of that name)
            match fs::remove_file(&meta) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(OutputError::Io {
                        action: "remove old sidecar",
                        path: meta,
                        source: e,
                    })
                }
                _ => {}
            }
        } else {
            let file = path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut json =
                serde_json::to_string_pretty(&table.meta_json(&file)).map_err(|source| {
                    OutputError::Json {
                        path: meta.clone(),
                        source,
                    }
                })?;
            json.push('\n');
            write_file_atomic(&meta, json.as_bytes())?;
        }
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

    /// Finish the folder with what was written although some steps failed: writes
    /// [`FAILED_MARKER`] (`FAILED.txt`) listing each `(step, error)` of `failures`, then
    /// moves the folder into place as [`finish`](Self::finish) does (an existing folder is
    /// still replaced only with `force`). With no failures this is `finish`. The caller
    /// still exits non-zero, and may list the failures in its own summary too.
    pub fn finish_partial(self, failures: &[(String, String)]) -> Result<PathBuf, OutputError> {
        if !failures.is_empty() {
            self.write_text(FAILED_MARKER, &failed_text(failures))?;
        }
        self.finish()
    }
}

/// The text of `FAILED.txt`: one paragraph per failed step.
fn failed_text(failures: &[(String, String)]) -> String {
    let mut text = format!(
        "{} step(s) failed; every other file in this folder is complete.\n",
        failures.len()
    );
    for (step, error) in failures {
        let _ = write!(text, "\n{step}: failed\n");
        for line in error.lines() {
            let _ = writeln!(text, "    {line}");
        }
    }
    text
}

/// Name of the marker file [`OutputDir::finish_partial`] writes.
pub const FAILED_MARKER: &str = "FAILED.txt";

/// Age after which a partial folder is stale when its process cannot be checked (no
/// `/proc`): one day.
pub const STALE_PARTIAL_AGE: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// Whether process `pid` is alive: `Some` where that can be told (Linux with `/proc`),
/// `None` otherwise.
fn process_alive(pid: u32) -> Option<bool> {
    if cfg!(target_os = "linux") && Path::new("/proc/self").exists() {
        Some(pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists())
    } else if pid == std::process::id() {
        Some(true)
    } else {
        None
    }
}

/// The process id in a partial folder's name `.NAME.partial-PID[-N]`, if it is one of
/// `name`'s.
fn partial_pid(entry: &str, name: &str) -> Option<u32> {
    let rest = entry.strip_prefix(&format!(".{name}.partial-"))?;
    let pid = rest.split_once('-').map_or(rest, |(p, _)| p);
    let tail_ok = rest
        .split_once('-')
        .is_none_or(|(_, n)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
    if tail_ok && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) {
        pid.parse().ok()
    } else {
        None
    }
}

/// Remove the stale partial folders of output folder `name` next to `final_path` (see
/// [`OutputDir::create`]); returns the folders removed.
fn remove_stale_partials(final_path: &Path, name: &str) -> Result<Vec<PathBuf>, OutputError> {
    let parent = match final_path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(entries) = fs::read_dir(&parent) else {
        // A missing parent is reported by create_dir with its path.
        return Ok(Vec::new());
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = partial_pid(&file_name, name) else {
            continue;
        };
        let path = entry.path();
        let is_dir = fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir());
        if !is_dir {
            continue;
        }
        let stale = match process_alive(pid) {
            Some(alive) => !alive,
            None => fs::symlink_metadata(&path)
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age > STALE_PARTIAL_AGE),
        };
        if stale {
            fs::remove_dir_all(&path).map_err(io_err("remove stale partial folder", &path))?;
            removed.push(path);
        }
    }
    Ok(removed)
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

/// The sidecar of a CSV file: `NAME.csv` → `NAME.csv.meta.json`, holding the table's notes
/// (model, citation, settings) and its columns with units (see [`Table::meta_json`]).
pub fn csv_meta_path(csv: &Path) -> PathBuf {
    let mut name = csv
        .file_name()
        .map(|f| f.to_os_string())
        .unwrap_or_default();
    name.push(".meta.json");
    csv.with_file_name(name)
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

    /// The CSV header cell: `name [unit]`, or `name` alone when dimensionless (unit `""`,
    /// `"1"` or `"-"`).
    pub fn header(&self) -> String {
        if crate::format::is_dimensionless(&self.unit) {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// A table of equal-length numeric columns, written as CSV: the header first (so
/// `pandas.read_csv` needs no options), then one row per sample. Its notes (provenance:
/// model, citation, settings) go to the sidecar `NAME.csv.meta.json`.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table {
    /// Notes on the table (model, citation, settings), written to the sidecar
    /// `NAME.csv.meta.json` by [`OutputDir::write_csv`]; read back from it, or from the
    /// `# ` lines that CSV files of earlier versions began with.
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

    /// The sidecar content for CSV file `file`: `{"csv", "notes", "columns": [{"name",
    /// "unit", "header"}], "rows"}`.
    pub fn meta_json(&self, file: &str) -> serde_json::Value {
        let notes: Vec<&str> = self.comments.iter().flat_map(|c| c.lines()).collect();
        let columns: Vec<serde_json::Value> = self
            .columns
            .iter()
            .map(|c| serde_json::json!({"name": c.name, "unit": c.unit, "header": c.header()}))
            .collect();
        serde_json::json!({
            "csv": file,
            "notes": notes,
            "columns": columns,
            "rows": self.rows(),
        })
    }

    /// The CSV text with the notes as leading `# ` lines, as earlier versions wrote it
    /// (read by [`from_csv`](Self::from_csv); pandas then needs `comment='#'`).
    pub fn to_csv_with_comments(&self) -> Result<String, String> {
        let mut out = String::new();
        for line in &self.comments {
            for l in line.lines() {
                let _ = writeln!(out, "# {l}");
            }
        }
        out.push_str(&self.to_csv()?);
        Ok(out)
    }

    /// The CSV text: the header line first (`name [unit]` cells), then the rows; the notes
    /// are not included (they go to the sidecar, see [`OutputDir::write_csv`]). Errors (as
    /// a message) if the columns differ in length.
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

    /// Parse CSV text as written by [`to_csv`](Self::to_csv) or
    /// [`to_csv_with_comments`](Self::to_csv_with_comments): optional `#` comment lines
    /// (kept as notes), a header of `name [unit]` cells, then numeric rows. Blank lines are
    /// ignored.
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

    /// Read a CSV file written by [`OutputDir::write_csv`] (see
    /// [`from_csv`](Self::from_csv)), with its notes from the sidecar `NAME.csv.meta.json`
    /// when there is one; files of earlier versions (notes as `#` lines) read the same.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        let path = path.as_ref();
        let text = fs::read_to_string(path).map_err(io_err("read", path))?;
        let mut table = Self::from_csv(&text).map_err(|message| OutputError::Table {
            path: path.to_path_buf(),
            message,
        })?;
        let meta = csv_meta_path(path);
        match fs::read_to_string(&meta) {
            Ok(json) => {
                let value: serde_json::Value =
                    serde_json::from_str(&json).map_err(|source| OutputError::Json {
                        path: meta.clone(),
                        source,
                    })?;
                let notes = value
                    .get("notes")
                    .and_then(|n| n.as_array())
                    .ok_or_else(|| OutputError::Table {
                        path: meta.clone(),
                        message: "expected a \"notes\" list of strings".into(),
                    })?;
                for n in notes {
                    let line = n.as_str().ok_or_else(|| OutputError::Table {
                        path: meta.clone(),
                        message: format!("note {n} is not a string"),
                    })?;
                    table.comments.push(line.to_string());
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(OutputError::Io {
                    action: "read",
                    path: meta,
                    source,
                })
            }
        }
        Ok(table)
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
        assert!(
            csv.starts_with("t [s],\"pitch, rate [rad/s]\",mode\n"),
            "{csv}"
        );
        let old = table.to_csv_with_comments().unwrap();
        assert!(old
            .starts_with("# case: pitch-plunge, Theodorsen\nt [s],\"pitch, rate [rad/s]\",mode\n"));
        for (text, notes) in [(&csv, vec![]), (&old, table.comments.clone())] {
            let back = Table::from_csv(text).unwrap();
            assert_eq!(back.comments, notes);
            for (a, b) in back.columns.iter().zip(&table.columns) {
                assert_eq!(a.name, b.name);
                assert_eq!(a.unit, b.unit);
                let bits = |c: &Column| c.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(a), bits(b));
            }
        }
    }

    #[test]
    fn written_csv_starts_with_its_header_and_notes_go_to_a_sidecar() {
        // issue 9 item 14: `pandas.read_csv` without `comment='#'`.
        let path = unique_temp_path("csv");
        let out = OutputDir::create(&path, false).unwrap();
        let table = Table::new()
            .comment("sweep of U\nmodel: pitch-plunge")
            .column("U", "m/s", vec![1.0, 2.0])
            .column("zeta", "1", vec![0.02, -0.01]);
        let csv = out.write_csv("sweep.csv", &table).unwrap();
        let bare = Table::new().column("x", "m", vec![0.5]);
        out.write_csv("bare.csv", &bare).unwrap();
        let dir = out.finish().unwrap();
        let text = fs::read_to_string(dir.join("sweep.csv")).unwrap();
        assert_eq!(text.lines().next(), Some("U [m/s],zeta"), "{text}");
        assert_eq!(text, "U [m/s],zeta\n1,0.02\n2,-0.01\n");
        assert!(csv.ends_with("sweep.csv"));
        let meta: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(dir.join("sweep.csv.meta.json")).unwrap())
                .unwrap();
        assert_eq!(meta["csv"], "sweep.csv");
        assert_eq!(meta["notes"][1], "model: pitch-plunge");
        assert_eq!(meta["columns"][0]["header"], "U [m/s]");
        assert_eq!(meta["columns"][1]["unit"], "1");
        assert_eq!(meta["rows"], 2);
        assert!(!dir.join("bare.csv.meta.json").exists());
        // read back with the notes, from the sidecar
        let back = Table::read_csv(dir.join("sweep.csv")).unwrap();
        assert_eq!(back.comments, ["sweep of U", "model: pitch-plunge"]);
        assert_eq!(back.get("zeta").unwrap().values, vec![0.02, -0.01]);
        // a CSV of an earlier version (`#` lines, no sidecar) reads the same
        let old = dir.join("old.csv");
        fs::write(&old, table.to_csv_with_comments().unwrap()).unwrap();
        let back_old = Table::read_csv(&old).unwrap();
        assert_eq!(back_old.comments, back.comments);
        assert_eq!(back_old.columns, back.columns);
        // a broken sidecar is an error naming it
        fs::write(dir.join("bare.csv.meta.json"), "{\"notes\": 3}").unwrap();
        let e = Table::read_csv(dir.join("bare.csv"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bare.csv.meta.json") && e.contains("notes"),
            "{e}"
        );
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn stale_partial_folders_of_dead_processes_are_removed() {
        // issue 9 item 6: a killed `hamel run` leaves `.NAME.partial-PID/`.
        let path = unique_temp_path("stale");
        let parent = path.parent().unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // A process id no process can have: above the kernel's limit.
        let pid_max: u32 = fs::read_to_string("/proc/sys/kernel/pid_max")
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(4_194_304);
        let dead = parent.join(format!(".{name}.partial-{}", pid_max + 1));
        let dead_new_form = parent.join(format!(".{name}.partial-{}-7", pid_max + 2));
        let mine = parent.join(format!(".{name}.partial-{}-999999", std::process::id()));
        let other_name = parent.join(format!(".{name}x.partial-{}", pid_max + 1));
        let not_a_pid = parent.join(format!(".{name}.partial-abc"));
        for d in [&dead, &dead_new_form, &mine, &other_name, &not_a_pid] {
            fs::create_dir(d).unwrap();
            fs::write(d.join("half.csv"), "t [s]\n0\n").unwrap();
        }
        let out = OutputDir::create(&path, false).unwrap();
        if cfg!(target_os = "linux") && Path::new("/proc/self").exists() {
            assert!(
                !dead.exists(),
                "stale partial folder of a dead process kept"
            );
            assert!(!dead_new_form.exists());
        } else {
            // elsewhere only folders older than a day go; these are new
            assert!(dead.exists() && dead_new_form.exists());
        }
        assert!(mine.exists(), "partial folder of a live process removed");
        assert!(other_name.exists() && not_a_pid.exists());
        out.write_text("a.txt", "a").unwrap();
        let done = out.finish().unwrap();
        assert!(mine.exists(), "finish must not touch other partial folders");
        for d in [&dead, &dead_new_form, &mine, &other_name, &not_a_pid] {
            let _ = fs::remove_dir_all(d);
        }
        fs::remove_dir_all(&done).unwrap();
        // two unfinished folders of one name in one process do not clash
        let a = OutputDir::create(&path, false).unwrap();
        let b = OutputDir::create(&path, false).unwrap();
        a.write_text("a.txt", "a").unwrap();
        b.write_text("b.txt", "b").unwrap();
        assert_ne!(a.file_path("x").unwrap(), b.file_path("x").unwrap());
        drop(a);
        assert!(b.file_path("b.txt").unwrap().exists());
        drop(b);
        assert!(leftovers(parent, &name).is_empty());
        assert_eq!(partial_pid(&format!(".{name}.partial-12"), &name), Some(12));
        assert_eq!(
            partial_pid(&format!(".{name}.partial-12-3"), &name),
            Some(12)
        );
        assert_eq!(partial_pid(&format!(".{name}.partial-12-"), &name), None);
        assert_eq!(partial_pid(&format!(".{name}.partial-"), &name), None);
    }

    #[test]
    fn finish_partial_keeps_finished_results_and_marks_the_failure() {
        // issue 9 item 7: one failing analysis no longer discards the finished ones.
        let path = unique_temp_path("partial");
        let out = OutputDir::create(&path, false).unwrap();
        out.write_text("modes.json", "{}").unwrap();
        let failures = vec![(
            "simulate-2".to_string(),
            "step size underflow at t = 3.2 s\nstate diverged".to_string(),
        )];
        let done = out.finish_partial(&failures).unwrap();
        assert_eq!(done, path);
        assert_eq!(fs::read_to_string(path.join("modes.json")).unwrap(), "{}");
        let marker = fs::read_to_string(path.join(FAILED_MARKER)).unwrap();
        assert!(marker.starts_with("1 step(s) failed"), "{marker}");
        assert!(
            marker.contains(
                "simulate-2: failed\n    step size underflow at t = 3.2 s\n    state diverged\n"
            ),
            "{marker}"
        );
        // still never over an existing folder without force
        let again = OutputDir::create(&path, false);
        assert!(matches!(again, Err(OutputError::AlreadyExists { .. })));
        let out = OutputDir::create(&path, true).unwrap();
        out.write_text("modes.json", "{\"new\": 1}").unwrap();
        out.finish_partial(&[]).unwrap();
        assert!(!path.join(FAILED_MARKER).exists(), "no failures, no marker");
        fs::remove_dir_all(&path).unwrap();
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
