//! Line plots: time histories and x–y curves, in one or more panels.

use super::colour::palette;
use super::draw::{self, DrawError, LegendEntry, LegendKind};
use super::{render, Axis, Figure, LineKind, PlotError, PlotStyle};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// One named curve of an x–y plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve<'a> {
    /// Legend entry; empty for none.
    pub name: String,
    /// Abscissae (units of the panel's x axis).
    pub x: &'a [f64],
    /// Ordinates (units of the panel's y axis), as many as `x`.
    pub y: &'a [f64],
    /// How to draw it.
    pub kind: LineKind,
}

impl<'a> Curve<'a> {
    /// A solid curve.
    pub fn new(name: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            kind: LineKind::Solid,
        }
    }

    /// The same curve drawn as `kind`.
    pub fn kind(mut self, kind: LineKind) -> Self {
        self.kind = kind;
        self
    }
}

/// One panel of an x–y plot.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePanel<'a> {
    /// Panel title (empty for none).
    pub title: String,
    /// Horizontal axis.
    pub x_axis: Axis,
    /// Vertical axis.
    pub y_axis: Axis,
    /// The curves.
    pub curves: Vec<Curve<'a>>,
    /// Horizontal dashed reference lines at these y values (e.g. zero damping).
    pub reference_y: Vec<f64>,
    /// Vertical dashed reference lines at these x values (e.g. a flutter speed).
    pub reference_x: Vec<f64>,
}

impl<'a> LinePanel<'a> {
    /// An empty panel with these axes.
    pub fn new(title: impl Into<String>, x_axis: Axis, y_axis: Axis) -> Self {
        Self {
            title: title.into(),
            x_axis,
            y_axis,
            curves: Vec::new(),
            reference_y: Vec::new(),
            reference_x: Vec::new(),
        }
    }

    /// Add a curve (builder style).
    pub fn curve(mut self, curve: Curve<'a>) -> Self {
        self.curves.push(curve);
        self
    }

    /// Add a horizontal reference line at `y`.
    pub fn reference_y(mut self, y: f64) -> Self {
        self.reference_y.push(y);
        self
    }

    /// Add a vertical reference line at `x`.
    pub fn reference_x(mut self, x: f64) -> Self {
        self.reference_x.push(x);
        self
    }
}

/// One signal of a time history.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal<'a> {
    /// Legend entry, e.g. `"pitch angle"`.
    pub name: String,
    /// Samples at the panel's times (units of the panel's y axis).
    pub values: &'a [f64],
    /// How to draw it.
    pub kind: LineKind,
}

/// One panel of a time-history plot: several signals sampled at common times.
#[derive(Debug, Clone, PartialEq)]
pub struct TimePanel<'a> {
    /// Panel title, e.g. `"nonlinear model"`.
    pub title: String,
    /// Sample times.
    pub time: &'a [f64],
    /// Time axis, `t [s]` by default.
    pub time_axis: Axis,
    /// Vertical axis (quantity and unit of the signals).
    pub y_axis: Axis,
    /// The signals, each as long as `time`.
    pub signals: Vec<Signal<'a>>,
}

impl<'a> TimePanel<'a> {
    /// A panel over `time` (in s) with vertical axis `y_axis`.
    pub fn new(title: impl Into<String>, time: &'a [f64], y_axis: Axis) -> Self {
        Self {
            title: title.into(),
            time,
            time_axis: Axis::time(),
            y_axis,
            signals: Vec::new(),
        }
    }

    /// Add a solid signal.
    pub fn signal(self, name: impl Into<String>, values: &'a [f64]) -> Self {
        self.signal_kind(name, values, LineKind::Solid)
    }

    /// Add a signal drawn as `kind`.
    pub fn signal_kind(
        mut self,
        name: impl Into<String>,
        values: &'a [f64],
        kind: LineKind,
    ) -> Self {
        self.signals.push(Signal {
            name: name.into(),
            values,
            kind,
        });
        self
    }

    fn to_line_panel(&self) -> LinePanel<'a> {
        LinePanel {
            title: self.title.clone(),
            x_axis: self.time_axis.clone(),
            y_axis: self.y_axis.clone(),
            curves: self
                .signals
                .iter()
                .map(|s| Curve {
                    name: s.name.clone(),
                    x: self.time,
                    y: s.values,
                    kind: s.kind,
                })
                .collect(),
            reference_y: Vec::new(),
            reference_x: Vec::new(),
        }
    }
}

/// Time-history panels with one unit each: `signals` (`(name, unit, values)`, values at
/// `time` in s) grouped by unit in order of first appearance, one panel per unit with the
/// vertical axis `quantity [unit]` (e.g. `coordinate [rad]`, `coordinate [m]`) and the
/// panel title `title` (when one unit) or `title (unit)`. So states of different units are
/// never drawn on one axis. Dimensionless signals (unit `""`, `"1"`, `"-"`) share one
/// panel.
pub fn time_panels_by_unit<'a>(
    title: &str,
    quantity: &str,
    time: &'a [f64],
    signals: &[(String, String, &'a [f64])],
) -> Vec<TimePanel<'a>> {
    let key = |u: &str| {
        if crate::format::is_dimensionless(u) {
            String::new()
        } else {
            u.trim().to_string()
        }
    };
    let mut units: Vec<String> = Vec::new();
    for (_, u, _) in signals {
        let k = key(u);
        if !units.contains(&k) {
            units.push(k);
        }
    }
    let several = units.len() > 1;
    units
        .into_iter()
        .map(|unit| {
            let panel_title = match (several, unit.is_empty()) {
                (false, _) => title.to_string(),
                (true, true) => format!("{title} (dimensionless)"),
                (true, false) => format!("{title} ({unit})"),
            };
            let mut panel = TimePanel::new(panel_title, time, Axis::new(quantity, unit.clone()));
            for (name, u, values) in signals {
                if key(u) == unit {
                    panel = panel.signal(name.clone(), values);
                }
            }
            panel
        })
        .collect()
}

/// Plot time histories: one panel per [`TimePanel`], laid out `style.columns` per row (all
/// in one row by default), to `path` (`.png` or `.svg`). Signals of the same name get the
/// same colour in every panel; if all panels hold the same signals drawn the same way, one
/// legend is drawn at the right.
pub fn plot_time_history(
    path: impl AsRef<Path>,
    title: &str,
    panels: &[TimePanel<'_>],
    style: &PlotStyle,
) -> Result<(), PlotError> {
    let panels: Vec<LinePanel<'_>> = panels.iter().map(TimePanel::to_line_panel).collect();
    render(path.as_ref(), style, |st| {
        LinesFigure::new(title, &panels, st, 0.0)
    })
}

/// Plot x–y curves with legends: one panel per [`LinePanel`] (e.g. frequency and damping
/// against airspeed), to `path` (`.png` or `.svg`).
pub fn plot_lines(
    path: impl AsRef<Path>,
    title: &str,
    panels: &[LinePanel<'_>],
    style: &PlotStyle,
) -> Result<(), PlotError> {
    render(path.as_ref(), style, |st| {
        LinesFigure::new(title, panels, st, 0.02)
    })
}

/// Check one curve: lengths agree, not empty, some finite point.
pub(crate) fn check_curve(plot: &str, c: &Curve<'_>) -> Result<(), PlotError> {
    if c.x.len() != c.y.len() {
        return Err(PlotError::LengthMismatch {
            plot: plot.into(),
            series: c.name.clone(),
            x_len: c.x.len(),
            y_len: c.y.len(),
        });
    }
    if c.x.is_empty() {
        return Err(PlotError::Empty {
            plot: plot.into(),
            what: "series",
            name: c.name.clone(),
        });
    }
    if !c
        .x
        .iter()
        .zip(c.y)
        .any(|(x, y)| x.is_finite() && y.is_finite())
    {
        return Err(PlotError::NoFiniteData {
            plot: plot.into(),
            series: c.name.clone(),
        });
    }
    Ok(())
}

struct PreparedPanel<'p, 'a> {
    panel: &'p LinePanel<'a>,
    xr: (f64, f64),
    yr: (f64, f64),
    legend: Vec<LegendEntry>,
}

struct LinesFigure<'p, 'a> {
    title: String,
    panels: Vec<PreparedPanel<'p, 'a>>,
    colours: HashMap<String, usize>,
    style: PlotStyle,
    cols: usize,
    rows: usize,
    shared_legend: bool,
}

impl<'p, 'a> LinesFigure<'p, 'a> {
    fn new(
        title: &str,
        panels: &'p [LinePanel<'a>],
        style: &PlotStyle,
        x_pad: f64,
    ) -> Result<Self, PlotError> {
        if panels.is_empty() {
            return Err(PlotError::Empty {
                plot: title.into(),
                what: "plot",
                name: title.into(),
            });
        }
        let mut colours: HashMap<String, usize> = HashMap::new();
        let mut prepared = Vec::new();
        for p in panels {
            if p.curves.is_empty() {
                return Err(PlotError::Empty {
                    plot: title.into(),
                    what: "panel",
                    name: p.title.clone(),
                });
            }
            for c in &p.curves {
                check_curve(title, c)?;
            }
            let pairs = || {
                p.curves
                    .iter()
                    .flat_map(|c| c.x.iter().zip(c.y))
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
            };
            let xd = draw::finite_range(pairs().map(|(x, _)| *x));
            let yd = draw::finite_range(
                pairs()
                    .map(|(_, y)| *y)
                    .chain(p.reference_y.iter().copied()),
            );
            let xr = draw::axis_range(&p.x_axis, xd, x_pad, title)?;
            let yr = draw::axis_range(&p.y_axis, yd, 0.05, title)?;
            let mut legend = Vec::new();
            for (i, c) in p.curves.iter().enumerate() {
                let key = if c.name.is_empty() {
                    format!("\u{0}{i}")
                } else {
                    c.name.clone()
                };
                let n = colours.len();
                let idx = *colours.entry(key).or_insert(n);
                if !c.name.is_empty() {
                    legend.push(LegendEntry {
                        label: c.name.clone(),
                        colour: palette(idx),
                        kind: LegendKind::Line(c.kind),
                    });
                }
            }
            prepared.push(PreparedPanel {
                panel: p,
                xr,
                yr,
                legend,
            });
        }
        if style.share_y {
            let lo = prepared
                .iter()
                .map(|p| p.yr.0)
                .fold(f64::INFINITY, f64::min);
            let hi = prepared
                .iter()
                .map(|p| p.yr.1)
                .fold(f64::NEG_INFINITY, f64::max);
            for p in prepared.iter_mut() {
                if p.panel.y_axis.range.is_none() {
                    p.yr = (lo, hi);
                }
            }
        }
        let n = prepared.len();
        let cols = if style.columns == 0 {
            n
        } else {
            style.columns.min(n)
        };
        let rows = n.div_ceil(cols);
        let names = |p: &PreparedPanel<'_, '_>| {
            p.legend
                .iter()
                .map(|e| (e.label.clone(), e.kind))
                .collect::<Vec<_>>()
        };
        let shared_legend = n > 1
            && !prepared[0].legend.is_empty()
            && prepared.iter().all(|p| names(p) == names(&prepared[0]));
        Ok(Self {
            title: title.into(),
            panels: prepared,
            colours,
            style: style.clone(),
            cols,
            rows,
            shared_legend,
        })
    }

    fn shared_legend_width(&self) -> u32 {
        if self.shared_legend {
            draw::legend_width(&self.panels[0].legend, &self.style)
        } else {
            0
        }
    }
}

impl Figure for LinesFigure<'_, '_> {
    fn size(&self) -> (u32, u32) {
        let s = &self.style;
        let title_h = if self.title.is_empty() {
            0
        } else {
            (2.4 * s.font_size) as u32
        };
        (
            self.cols as u32 * s.panel_width + self.shared_legend_width(),
            self.rows as u32 * s.panel_height + title_h,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let s = &self.style;
        let body = draw::titled(root, &self.title, s)?;
        let (bw, _) = body.dim_in_pixel();
        let (grid, legend_area) = body.split_horizontally(bw - self.shared_legend_width());
        let cells = grid.split_evenly((self.rows, self.cols));
        // Panels in one column share the y tick label width, so their plot areas line up.
        let mut y_label_w = vec![0u32; self.cols];
        for (k, p) in self.panels.iter().enumerate() {
            let w = draw::y_tick_label_width(p.yr, s);
            y_label_w[k % self.cols] = y_label_w[k % self.cols].max(w);
        }
        for (k, (p, cell)) in self.panels.iter().zip(cells.iter()).enumerate() {
            let legend_w = if self.shared_legend {
                0
            } else {
                draw::legend_width(&p.legend, s)
            };
            let (cw, _) = cell.dim_in_pixel();
            let (chart_area, own_legend) = cell.split_horizontally(cw - legend_w);
            let mut chart = draw::build_chart(
                &chart_area,
                &p.panel.title,
                &p.panel.x_axis,
                &p.panel.y_axis,
                (p.xr, p.yr),
                Some(y_label_w[k % self.cols]),
                s,
            )?;
            for &y in &p.panel.reference_y {
                draw::draw_hline(&mut chart, s, y)?;
            }
            for &x in &p.panel.reference_x {
                draw::draw_vline(&mut chart, s, x)?;
            }
            for (i, c) in p.panel.curves.iter().enumerate() {
                let key = if c.name.is_empty() {
                    format!("\u{0}{i}")
                } else {
                    c.name.clone()
                };
                let colour = palette(self.colours.get(&key).copied().unwrap_or(i));
                let pts: Vec<(f64, f64)> = c.x.iter().copied().zip(c.y.iter().copied()).collect();
                draw::draw_curve(&mut chart, &pts, colour, c.kind, s)?;
            }
            if !self.shared_legend && !p.legend.is_empty() {
                let top = draw::legend_top(s, !p.panel.title.is_empty());
                draw::draw_legend(&own_legend, &p.legend, top, s)?;
            }
        }
        if self.shared_legend {
            let top = draw::legend_top(s, !self.panels[0].panel.title.is_empty());
            draw::draw_legend(&legend_area, &self.panels[0].legend, top, s)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn damped(t: &[f64], omega: f64, zeta: f64, phase: f64) -> Vec<f64> {
        t.iter()
            .map(|&t| (-zeta * omega * t).exp() * (omega * t + phase).cos())
            .collect()
    }

    #[test]
    fn time_history_two_panels_png_and_svg() {
        let dir = temp_dir("plot-th");
        let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.005).collect();
        let pitch = damped(&t, 6.0, 0.05, 0.0);
        let plunge: Vec<f64> = damped(&t, 4.0, 0.03, 1.0).iter().map(|v| 0.6 * v).collect();
        let mut pitch_lin = damped(&t, 6.1, 0.05, 0.0);
        pitch_lin[700] = f64::NAN; // a gap, skipped
        let plunge_lin: Vec<f64> = damped(&t, 4.0, 0.035, 1.0)
            .iter()
            .map(|v| 0.6 * v)
            .collect();
        let y = Axis::new("state", "rad, m");
        let panels = [
            TimePanel::new("nonlinear model", &t, y.clone())
                .signal("pitch angle θ", &pitch)
                .signal("plunge h", &plunge),
            TimePanel::new("linear model", &t, y)
                .signal("pitch angle θ", &pitch_lin)
                .signal_kind("plunge h", &plunge_lin, LineKind::Dashed),
        ];
        let style = PlotStyle {
            share_y: true,
            ..PlotStyle::default()
        };
        for ext in ["png", "svg"] {
            let p = dir.join(format!("time_history.{ext}"));
            plot_time_history(&p, "Pitch–plunge response, U = 20 m/s", &panels, &style).unwrap();
            if ext == "png" {
                check_png(&p, 20_000);
            } else {
                let svg = check_svg(
                    &p,
                    &[
                        "Pitch–plunge response, U = 20 m/s",
                        "nonlinear model",
                        "linear model",
                        "t [s]",
                        "state [rad, m]",
                        "pitch angle θ",
                        "plunge h",
                    ],
                );
                // Line kinds differ between panels: one legend per panel.
                assert_eq!(svg.matches("\nplunge h\n").count(), 2, "own legends");
            }
        }
        // Same signals drawn the same way in every panel: one shared legend.
        let y = Axis::new("pitch angle", "rad");
        let same = [
            TimePanel::new("nonlinear", &t, y.clone()).signal("θ", &pitch),
            TimePanel::new("linear", &t, y).signal("θ", &pitch_lin),
        ];
        let p = dir.join("shared.svg");
        plot_time_history(&p, "", &same, &PlotStyle::default()).unwrap();
        let svg = check_svg(&p, &["nonlinear", "linear", "pitch angle [rad]"]);
        assert_eq!(svg.matches("\nθ\n").count(), 1, "shared legend");
        no_leftover_temp_files(&dir);
        cleanup(&dir);
    }

    #[test]
    fn states_of_different_units_get_their_own_panels() {
        // issue 9 item 12: pitch [rad] and plunge [m] were drawn on one axis.
        let dir = temp_dir("plot-units");
        let t: Vec<f64> = (0..=200).map(|i| i as f64 * 0.05).collect();
        let theta = damped(&t, 6.0, 0.05, 0.0);
        let h: Vec<f64> = damped(&t, 4.0, 0.03, 1.0)
            .iter()
            .map(|v| 0.02 * v)
            .collect();
        let beta = damped(&t, 5.0, 0.02, 0.5);
        let n: Vec<f64> = t.iter().map(|_| 1.0).collect();
        let signals = vec![
            ("theta".to_string(), "rad".to_string(), theta.as_slice()),
            ("h".to_string(), "m".to_string(), h.as_slice()),
            ("beta".to_string(), " rad".to_string(), beta.as_slice()),
            ("n".to_string(), "1".to_string(), n.as_slice()),
        ];
        let panels = time_panels_by_unit("coordinates", "coordinate", &t, &signals);
        assert_eq!(panels.len(), 3);
        let names =
            |p: &TimePanel<'_>| p.signals.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
        assert_eq!(names(&panels[0]), ["theta", "beta"]);
        assert_eq!(panels[0].y_axis.text(), "coordinate [rad]");
        assert_eq!(panels[0].title, "coordinates (rad)");
        assert_eq!(names(&panels[1]), ["h"]);
        assert_eq!(panels[1].y_axis.text(), "coordinate [m]");
        assert_eq!(panels[2].y_axis.text(), "coordinate");
        assert_eq!(panels[2].title, "coordinates (dimensionless)");
        let one = time_panels_by_unit("speeds", "speed", &t, &signals[..1]);
        assert_eq!((one.len(), one[0].title.as_str()), (1, "speeds"));
        assert!(time_panels_by_unit("x", "x", &t, &[]).is_empty());
        let p = dir.join("units.svg");
        let style = PlotStyle {
            columns: 2,
            ..PlotStyle::default()
        };
        plot_time_history(&p, "pitch-plunge", &panels, &style).unwrap();
        check_svg(
            &p,
            &["coordinate [rad]", "coordinate [m]", "coordinates (rad)"],
        );
        cleanup(&dir);
    }

    #[test]
    fn xy_lines_with_legend_png_and_svg() {
        let dir = temp_dir("plot-xy");
        let u: Vec<f64> = (0..=60).map(|i| i as f64).collect();
        let f1: Vec<f64> = u.iter().map(|u| 2.0 + 0.02 * u).collect();
        let f2: Vec<f64> = u.iter().map(|u| 5.0 - 0.04 * u).collect();
        let g1: Vec<f64> = u.iter().map(|u| -0.02 - 0.001 * u).collect();
        let g2: Vec<f64> = u.iter().map(|u| -0.05 + 0.0015 * u).collect();
        let speed = || Axis::new("airspeed U", "m/s");
        let panels = [
            LinePanel::new("frequency", speed(), Axis::new("frequency", "Hz"))
                .curve(Curve::new("plunge mode", &u, &f1))
                .curve(Curve::new("pitch mode", &u, &f2)),
            LinePanel::new("damping", speed(), Axis::new("damping ratio ζ", ""))
                .curve(Curve::new("plunge mode", &u, &g1).kind(LineKind::LineMarkers))
                .curve(Curve::new("pitch mode", &u, &g2).kind(LineKind::LineMarkers))
                .reference_y(0.0)
                .reference_x(33.33),
        ];
        let style = PlotStyle {
            columns: 1,
            ..PlotStyle::default()
        };
        for ext in ["png", "svg"] {
            let p = dir.join(format!("vg.{ext}"));
            plot_lines(&p, "V–g diagram", &panels, &style).unwrap();
            if ext == "png" {
                check_png(&p, 15_000);
            } else {
                check_svg(
                    &p,
                    &[
                        "V–g diagram",
                        "airspeed U [m/s]",
                        "frequency [Hz]",
                        "damping ratio ζ",
                        "plunge mode",
                        "pitch mode",
                    ],
                );
            }
        }
        cleanup(&dir);
    }

    #[test]
    fn plots_go_into_an_output_dir_and_appear_on_finish() {
        use crate::results::OutputDir;
        let root = temp_dir("plot-outdir");
        let final_path = root.join("run");
        let out = OutputDir::create(&final_path, false).unwrap();
        let t = [0.0, 1.0, 2.0];
        let y = [0.0, 1.0, 0.0];
        let panel = TimePanel::new("", &t, Axis::new("h", "m")).signal("h", &y);
        for name in ["plots/h.png", "plots/h.svg"] {
            let p = out.file_path(name).unwrap();
            plot_time_history(
                &p,
                "plunge",
                std::slice::from_ref(&panel),
                &PlotStyle::default(),
            )
            .unwrap();
        }
        assert!(!final_path.exists());
        let done = out.finish().unwrap();
        check_png(&done.join("plots/h.png"), 5_000);
        check_svg(&done.join("plots/h.svg"), &["plunge", "h [m]", "t [s]"]);
        no_leftover_temp_files(&done.join("plots"));
        cleanup(&root);
    }

    #[test]
    fn bad_line_data_are_errors_naming_the_series() {
        let dir = temp_dir("plot-bad");
        let p = dir.join("x.png");
        let x = [0.0, 1.0, 2.0];
        let nan = [f64::NAN; 3];
        let ax = || Axis::new("x", "m");
        let cases: Vec<(Vec<LinePanel<'_>>, &str)> = vec![
            (vec![], "is empty"),
            (
                vec![LinePanel::new("p", ax(), ax())],
                "panel \"p\" is empty",
            ),
            (
                vec![LinePanel::new("p", ax(), ax()).curve(Curve::new("short", &x, &x[..2]))],
                "\"short\" has 3 x values but 2 y values",
            ),
            (
                vec![LinePanel::new("p", ax(), ax()).curve(Curve::new("none", &[], &[]))],
                "series \"none\" is empty",
            ),
            (
                vec![LinePanel::new("p", ax(), ax()).curve(Curve::new("all nan", &x, &nan))],
                "series \"all nan\" has no finite samples",
            ),
            (
                vec![LinePanel::new("p", ax().with_range(1.0, 1.0), ax())
                    .curve(Curve::new("c", &x, &x))],
                "min < max",
            ),
        ];
        for (panels, expected) in cases {
            let e = plot_lines(&p, "bad", &panels, &PlotStyle::default()).unwrap_err();
            assert!(e.to_string().contains(expected), "{e} !~ {expected}");
        }
        let panel = LinePanel::new("p", ax(), ax()).curve(Curve::new("c", &x, &x));
        let e = plot_lines(dir.join("x.pdf"), "t", &[panel], &PlotStyle::default()).unwrap_err();
        assert!(matches!(e, PlotError::UnknownFormat { .. }));
        assert!(!p.exists() && !dir.join("x.pdf").exists());
        no_leftover_temp_files(&dir);
        cleanup(&dir);
    }
}
