//! Plots for hamel results, written as PNG or SVG (chosen by the file extension) from the
//! same drawing code.
//!
//! Four kinds:
//! * [`plot_time_history`]: signals against time, one or more panels side by side
//!   (e.g. nonlinear model | linearised model), optionally on a shared y range;
//! * [`plot_lines`]: x–y curves with a legend (frequency / damping / boundaries against a
//!   parameter), one or more panels;
//! * [`plot_root_locus`]: complex eigenvalues in the plane, coloured by a parameter (with a
//!   colour bar) or by mode (with a legend);
//! * [`plot_stability_chart`]: a heat map of a scalar per grid cell with a diverging colour
//!   scale centred on the neutral value (blue stable, red unstable), boundary curves drawn
//!   over it, a colour bar and a legend.
//!
//! Helpers for the labels: axes read `name [unit]` ([`Axis::text`], bare when
//! dimensionless); [`time_panels_by_unit`] puts signals of different units on panels of
//! their own; [`mode_label`] names a swept mode (`mode 2 (3.1 Hz at start)`);
//! [`one_root_per_pair`] picks the samples of a tracked eigenvalue for frequency / damping
//! curves so a pair that goes real shows both roots.
//!
//! Text is set in Liberation Sans, embedded in the crate (`assets/LiberationSans-*.ttf`,
//! SIL Open Font License 1.1, see `assets/LICENSE`) and registered with plotters' ab_glyph
//! renderer, so plots render identically on a bare CI machine without system fonts. SVG
//! files name the family `Liberation Sans, Arial, Helvetica, sans-serif`, so viewers use a
//! metric-compatible font.
//!
//! Data problems are [`PlotError`] values, never panics: empty data names the series;
//! non-finite samples are skipped (lines are broken at them) and only data without any
//! finite sample is an error.
//!
//! ```
//! use hamel::plot::{plot_time_history, Axis, PlotStyle, TimePanel};
//! let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
//! let theta: Vec<f64> = t.iter().map(|t| (-0.3 * t).exp() * (6.0 * t).cos()).collect();
//! let panel = TimePanel::new("free response", &t, Axis::new("pitch angle", "rad"))
//!     .signal("θ", &theta);
//! let path = std::env::temp_dir().join(format!("hamel-doc-{}.png", std::process::id()));
//! plot_time_history(&path, "Pitch", &[panel], &PlotStyle::default())?;
//! assert!(std::fs::metadata(&path)?.len() > 1000);
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod colour;
mod draw;
mod lines;
mod map;
mod root_locus;

pub(crate) use colour::Rgb;
pub use lines::{
    plot_lines, plot_time_history, time_panels_by_unit, Curve, LinePanel, Signal, TimePanel,
};
pub use map::{plot_stability_chart, ScalarGrid, StabilityChart};
pub use root_locus::{
    plot_root_locus, RootColouring, RootLocus, RootLocusPoint, StabilityBoundary,
};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Font family name under which the embedded font is registered (also written into SVG).
pub(crate) const FONT_FAMILY: &str = "Liberation Sans, Arial, Helvetica, sans-serif";

static FONT_REGULAR: &[u8] = include_bytes!("../../assets/LiberationSans-Regular.ttf");
static FONT_BOLD: &[u8] = include_bytes!("../../assets/LiberationSans-Bold.ttf");

/// What went wrong while making a plot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The output file's extension is neither `.png` nor `.svg`.
    #[error("cannot plot to {path}: unknown file type (expected a .png or .svg extension)")]
    UnknownFormat {
        /// The path given.
        path: PathBuf,
    },
    /// A series, panel or grid has no data at all.
    #[error("plot {plot:?}: {what} {name:?} is empty")]
    Empty {
        /// Plot title.
        plot: String,
        /// `"series"`, `"panel"`, `"plot"` or `"grid"`.
        what: &'static str,
        /// Name of the empty thing.
        name: String,
    },
    /// A series has samples but none of them is finite.
    #[error("plot {plot:?}: series {series:?} has no finite samples (all NaN or infinite)")]
    NoFiniteData {
        /// Plot title.
        plot: String,
        /// Series name.
        series: String,
    },
    /// Paired data have different lengths.
    #[error("plot {plot:?}: series {series:?} has {x_len} x values but {y_len} y values")]
    LengthMismatch {
        /// Plot title.
        plot: String,
        /// Series name.
        series: String,
        /// Number of x (or time) values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// Some other input is invalid (grid not increasing, bad axis range, ...).
    #[error("plot {plot:?}: {message}")]
    InvalidData {
        /// Plot title.
        plot: String,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// The embedded font could not be loaded (a build problem, not a user error).
    #[error("embedded font could not be registered with plotters")]
    Font,
    /// Rendering or writing the file failed.
    #[error("could not draw {path}: {message}")]
    Draw {
        /// The output file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

/// Sizes and widths shared by all plots. Pixel sizes refer to the PNG; SVG uses the same
/// numbers as user units.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotStyle {
    /// Width of one panel (including its axis labels and legend) in px.
    pub panel_width: u32,
    /// Height of one panel in px.
    pub panel_height: u32,
    /// Panels per row; `0` puts all panels in one row.
    pub columns: usize,
    /// Use one y range for all panels (for side-by-side comparisons).
    pub share_y: bool,
    /// Font size of axis labels and legend entries in px (tick labels are 0.85 of it,
    /// panel titles 1.1, the figure title 1.3).
    pub font_size: f64,
    /// Line width in px.
    pub line_width: u32,
    /// Marker radius in px.
    pub marker_size: u32,
    /// Draw light grid lines.
    pub grid: bool,
}

impl Default for PlotStyle {
    fn default() -> Self {
        Self {
            panel_width: 900,
            panel_height: 560,
            columns: 0,
            share_y: false,
            font_size: 18.0,
            line_width: 2,
            marker_size: 4,
            grid: true,
        }
    }
}

/// A legend label for a tracked mode of a sweep: `mode 2 (3.1 Hz at start)`, with
/// `number` as shown to users (1-based) and the damped frequency at the first swept value
/// in Hz (3 significant digits); `mode 3 (real root at start)` for a zero frequency and
/// `mode 4` when it is not finite.
pub fn mode_label(number: usize, start_frequency_hz: f64) -> String {
    if !start_frequency_hz.is_finite() {
        format!("mode {number}")
    } else if start_frequency_hz == 0.0 {
        format!("mode {number} (real root at start)")
    } else {
        format!(
            "mode {number} ({} Hz at start)",
            crate::format::fmt_sig(start_frequency_hz.abs(), 3)
        )
    }
}

/// The samples of one tracked eigenvalue to draw in frequency / damping plots, one curve
/// per conjugate pair and per real root: `values` where `Im λ ≥ 0` (`imag`, same length),
/// NaN (a gap) where `Im λ < 0`, since there the conjugate partner is drawn. `None` when
/// the eigenvalue is in the lower half-plane at every finite sample (never drawn). So a
/// pair that splits into two real roots shows both, from where it splits.
pub fn one_root_per_pair(imag: &[f64], values: &[f64]) -> Option<Vec<f64>> {
    assert_eq!(imag.len(), values.len(), "one imaginary part per sample");
    let shown: Vec<f64> = imag
        .iter()
        .zip(values)
        .map(|(&im, &v)| if im >= 0.0 { v } else { f64::NAN })
        .collect();
    shown
        .iter()
        .zip(imag)
        .any(|(v, im)| v.is_finite() && im.is_finite())
        .then_some(shown)
}

/// An axis: quantity name and unit (shown as `label [unit]`), optionally a fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Quantity, e.g. `"pitch angle"` or `"U"`.
    pub label: String,
    /// Unit, e.g. `"rad"` or `"m/s"`; empty for none.
    pub unit: String,
    /// Fixed (min, max); `None` fits the data with a small margin.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// An axis `label [unit]` fitted to the data.
    pub fn new(label: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            unit: unit.into(),
            range: None,
        }
    }

    /// The time axis `t [s]`.
    pub fn time() -> Self {
        Self::new("t", "s")
    }

    /// Fix the axis range to `min..max`.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    /// The text shown on the axis: `label [unit]`, or `label` alone when dimensionless
    /// (unit `""`, `"1"` or `"-"`).
    pub fn text(&self) -> String {
        if crate::format::is_dimensionless(&self.unit) {
            self.label.clone()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }
}

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineKind {
    /// A solid line.
    #[default]
    Solid,
    /// A dashed line.
    Dashed,
    /// Markers only.
    Markers,
    /// A solid line with markers at the samples.
    LineMarkers,
}

fn fonts() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        use plotters::style::{register_font, FontStyle};
        register_font(FONT_FAMILY, FontStyle::Normal, FONT_REGULAR).is_ok()
            && register_font(FONT_FAMILY, FontStyle::Bold, FONT_BOLD).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(PlotError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// A drawing that can be rendered on any plotters backend.
pub(crate) trait Figure {
    /// Total size in px.
    fn size(&self) -> (u32, u32);
    /// Draw onto `root` (already filled white).
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), draw::DrawError>;
}

/// PNG supersampling factor: drawn at this multiple of the size, then averaged down, so
/// lines and text are anti-aliased.
const SUPERSAMPLE: u32 = 2;

impl PlotStyle {
    fn scaled(&self, k: u32) -> Self {
        Self {
            panel_width: self.panel_width * k,
            panel_height: self.panel_height * k,
            font_size: self.font_size * k as f64,
            line_width: self.line_width * k,
            marker_size: self.marker_size * k,
            ..self.clone()
        }
    }
}

/// Average `k`×`k` blocks of an RGB buffer of size `(w k)`×`(h k)`.
fn downsample(big: &[u8], (w, h): (u32, u32), k: u32) -> Vec<u8> {
    let (w, h, k) = (w as usize, h as usize, k as usize);
    let bw = w * k;
    let mut out = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..k {
                    let row = (y * k + dy) * bw;
                    for dx in 0..k {
                        sum += big[(row + x * k + dx) * 3 + c] as u32;
                    }
                }
                out[(y * w + x) * 3 + c] = ((sum + (k * k / 2) as u32) / (k * k) as u32) as u8;
            }
        }
    }
    out
}

/// Build a figure for `style` with `build` and render it to `path` (PNG or SVG by
/// extension), atomically. PNGs are drawn at [`SUPERSAMPLE`] times the size and averaged
/// down.
pub(crate) fn render<F: Figure>(
    path: &Path,
    style: &PlotStyle,
    build: impl Fn(&PlotStyle) -> Result<F, PlotError>,
) -> Result<(), PlotError> {
    use plotters::prelude::*;
    let format = format_of(path)?;
    fonts()?;
    let draw_err = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    match format {
        Format::Png => {
            let k = SUPERSAMPLE;
            let fig = build(&style.scaled(k))?;
            let (bw, bh) = fig.size();
            let size = (bw / k, bh / k);
            let mut big = vec![255u8; (size.0 * k * size.1 * k * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut big, (size.0 * k, size.1 * k))
                    .into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                fig.draw(&root).map_err(|e| draw_err(e.0))?;
                root.present().map_err(|e| draw_err(e.to_string()))?;
            }
            let small = downsample(&big, size, k);
            let tmp = crate::results::temp_sibling(path);
            let result = (|| {
                let mut backend = BitMapBackend::new(&tmp, size);
                backend
                    .blit_bitmap((0, 0), size, &small)
                    .map_err(|e| e.to_string())?;
                backend.present().map_err(|e| e.to_string())?;
                drop(backend);
                std::fs::rename(&tmp, path).map_err(|e| format!("rename into place: {e}"))
            })();
            if result.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            result.map_err(draw_err)
        }
        Format::Svg => {
            let fig = build(style)?;
            let size = fig.size();
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                fig.draw(&root).map_err(|e| draw_err(e.0))?;
                root.present().map_err(|e| draw_err(e.to_string()))?;
            }
            crate::results::write_file_atomic(path, text.as_bytes())
                .map_err(|e| draw_err(e.to_string()))
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use std::path::{Path, PathBuf};

    /// A fresh temp folder for plot tests; with `HAMEL_KEEP_PLOTS=DIR` set, plots go to
    /// `DIR/<tag>` and are kept for inspection.
    pub fn temp_dir(tag: &str) -> PathBuf {
        let p = match std::env::var_os("HAMEL_KEEP_PLOTS") {
            Some(d) => PathBuf::from(d).join(tag),
            None => crate::results::tests::unique_temp_path(tag),
        };
        std::fs::create_dir_all(&p).unwrap();
        p
    }

    /// Remove a test folder unless plots are kept.
    pub fn cleanup(dir: &Path) {
        if std::env::var_os("HAMEL_KEEP_PLOTS").is_none() {
            std::fs::remove_dir_all(dir).unwrap();
        }
    }

    /// Check a rendered PNG: exists, PNG magic, at least `min_bytes`.
    pub fn check_png(path: &Path, min_bytes: usize) {
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.len() >= min_bytes,
            "{}: {} bytes",
            path.display(),
            bytes.len()
        );
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    }

    /// Check a rendered SVG has a text element reading exactly each of `texts`.
    pub fn check_svg(path: &Path, texts: &[&str]) -> String {
        let svg = std::fs::read_to_string(path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(100)]);
        assert!(svg.trim_end().ends_with("</svg>"));
        for t in texts {
            let escaped = t
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;");
            assert!(
                svg.contains(&format!(">\n{escaped}\n</text>")),
                "{} lacks text {t:?}",
                path.display()
            );
        }
        svg
    }

    /// No hidden temporary files (from atomic writes) are left in `dir`.
    pub fn no_leftover_temp_files(dir: &Path) {
        for e in std::fs::read_dir(dir).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.starts_with('.'), "temporary file left: {name}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_extension_is_an_error() {
        for p in ["out.pdf", "out", "out.png.txt"] {
            let e = format_of(Path::new(p)).unwrap_err();
            assert!(matches!(e, PlotError::UnknownFormat { .. }), "{p}");
            assert!(e.to_string().contains(".png or .svg"));
        }
        assert_eq!(format_of(Path::new("a/B.PNG")).unwrap(), Format::Png);
        assert_eq!(format_of(Path::new("b.svg")).unwrap(), Format::Svg);
    }

    #[test]
    fn embedded_font_registers_and_measures_text() {
        use plotters::style::{FontDesc, FontStyle};
        fonts().unwrap();
        let font = FontDesc::new(FONT_FAMILY.into(), 20.0, FontStyle::Normal);
        let (w_short, _) = font.box_size("ω").unwrap();
        let (w_long, h) = font.box_size("damping ratio ζ [-]").unwrap();
        assert!(
            w_short > 0 && w_long > 5 * w_short && h > 10,
            "{w_short} {w_long} {h}"
        );

        // The font really rasterises glyphs (no system font is involved): text paints pixels.
        use plotters::prelude::*;
        let (w, h) = (200u32, 40u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.draw_text("Re(λ) [1/s]", &draw::font(20.0), (5, 10))
                .unwrap();
            root.present().unwrap();
        }
        let dark = buf.chunks(3).filter(|p| p[0] < 128).count();
        assert!(dark > 100, "only {dark} dark pixels: text was not rendered");
    }

    #[test]
    fn downsample_averages_blocks() {
        // 4x2 RGB image -> 2x1 with k = 2.
        let mut big = vec![0u8; 4 * 2 * 3];
        for (i, px) in big.chunks_mut(3).enumerate() {
            px.copy_from_slice(&[(i * 10) as u8, 100, 255]);
        }
        let small = downsample(&big, (2, 1), 2);
        // Block 0: pixels 0, 1, 4, 5 -> mean red 25; block 1: 2, 3, 6, 7 -> 45.
        assert_eq!(small, vec![25, 100, 255, 45, 100, 255]);
    }

    #[test]
    fn axis_text_has_units() {
        assert_eq!(Axis::time().text(), "t [s]");
        assert_eq!(Axis::new("U", "m/s").text(), "U [m/s]");
        assert_eq!(Axis::new("damping ratio", "").text(), "damping ratio");
        // issue 9 item 12: dimensionless stays bare, never `zeta [1]`
        assert_eq!(Axis::new("zeta", "1").text(), "zeta");
        assert_eq!(Axis::new("zeta", "-").text(), "zeta");
    }

    #[test]
    fn mode_labels_say_which_mode() {
        // issue 9 item 12: the sweep legend says which mode.
        assert_eq!(mode_label(2, 3.0999), "mode 2 (3.1 Hz at start)");
        assert_eq!(mode_label(1, 12.3456), "mode 1 (12.3 Hz at start)");
        assert_eq!(mode_label(3, 0.0), "mode 3 (real root at start)");
        assert_eq!(mode_label(4, f64::NAN), "mode 4");
    }

    #[test]
    fn a_pair_that_goes_real_shows_both_roots() {
        // λ = -1 ± sqrt(u - 2) for u = 0..4: a conjugate pair for u < 2, two real roots
        // after. Tracked as two eigenvalues, the upper and the lower one.
        let u = [0.0, 1.0, 2.0, 3.0, 4.0];
        let im_upper: Vec<f64> = u.iter().map(|&u: &f64| (2.0 - u).max(0.0).sqrt()).collect();
        let im_lower: Vec<f64> = im_upper.iter().map(|v| -v).collect();
        let re_upper: Vec<f64> = u
            .iter()
            .map(|&u: &f64| -1.0 + (u - 2.0).max(0.0).sqrt())
            .collect();
        let re_lower: Vec<f64> = u
            .iter()
            .map(|&u: &f64| -1.0 - (u - 2.0).max(0.0).sqrt())
            .collect();
        let up = one_root_per_pair(&im_upper, &re_upper).unwrap();
        assert_eq!(up, re_upper, "the upper root is drawn everywhere");
        let low = one_root_per_pair(&im_lower, &re_lower).unwrap();
        assert!(
            low[0].is_nan() && low[1].is_nan(),
            "conjugate not drawn twice"
        );
        assert_eq!(&low[2..], &re_lower[2..], "the second real root is drawn");
        // a conjugate that never becomes real is not drawn at all
        assert!(one_root_per_pair(&[-1.0, -2.0], &[0.1, 0.2]).is_none());
        assert!(one_root_per_pair(&[f64::NAN], &[0.1]).is_none());
    }
}
