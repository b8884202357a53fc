//! Stability charts: a heat map of a scalar per grid cell with a diverging colour scale,
//! boundary curves drawn over it, a colour bar and a legend.

use super::colour::{diverging, overlay, MISSING};
use super::draw::{self, DrawError, LegendEntry, LegendKind};
use super::lines::{check_curve, Curve};
use super::{render, Axis, Figure, PlotError, PlotStyle};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A scalar sampled on a rectangular grid of cell centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarGrid<'a> {
    /// Cell centres along x, strictly increasing.
    pub x: &'a [f64],
    /// Cell centres along y, strictly increasing.
    pub y: &'a [f64],
    /// Row-major values: `values[j * x.len() + i]` is the value at `(x[i], y[j])`.
    /// Non-finite values are drawn grey as "no data".
    pub values: &'a [f64],
}

/// A stability chart, e.g. log10 of the largest Floquet multiplier modulus over
/// (frequency, amplitude), or the largest growth rate over (airspeed, altitude).
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityChart<'a> {
    /// Horizontal axis (the grid's x).
    pub x_axis: Axis,
    /// Vertical axis (the grid's y).
    pub y_axis: Axis,
    /// The scalar per cell.
    pub grid: ScalarGrid<'a>,
    /// What the scalar is, shown on the colour bar, e.g. `log10 max|μ|` or `σ [1/s]`.
    pub value_axis: Axis,
    /// The neutral value separating stable (below) from unstable (above); 0 for a growth
    /// rate or a log multiplier, 1 for a multiplier modulus.
    pub neutral: f64,
    /// Half-width of the colour scale around `neutral`; values beyond are clipped to the
    /// darkest colour. `None` uses the largest |value − neutral| in the data.
    pub colour_limit: Option<f64>,
    /// Curves drawn over the map (traced boundaries, transition curves), with legend entries.
    pub curves: Vec<Curve<'a>>,
    /// Label at the stable end of the colour bar.
    pub stable_label: String,
    /// Label at the unstable end of the colour bar.
    pub unstable_label: String,
}

impl<'a> StabilityChart<'a> {
    /// A chart of `grid` with neutral value 0 and no overlay curves.
    pub fn new(x_axis: Axis, y_axis: Axis, grid: ScalarGrid<'a>, value_axis: Axis) -> Self {
        Self {
            x_axis,
            y_axis,
            grid,
            value_axis,
            neutral: 0.0,
            colour_limit: None,
            curves: Vec::new(),
            stable_label: "stable".into(),
            unstable_label: "unstable".into(),
        }
    }

    /// Set the neutral value.
    pub fn neutral(mut self, neutral: f64) -> Self {
        self.neutral = neutral;
        self
    }

    /// Set the colour-scale half-width.
    pub fn colour_limit(mut self, limit: f64) -> Self {
        self.colour_limit = Some(limit);
        self
    }

    /// Draw `curve` over the map.
    pub fn curve(mut self, curve: Curve<'a>) -> Self {
        self.curves.push(curve);
        self
    }
}

/// Plot a stability chart to `path` (`.png` or `.svg`).
pub fn plot_stability_chart(
    path: impl AsRef<Path>,
    title: &str,
    chart: &StabilityChart<'_>,
    style: &PlotStyle,
) -> Result<(), PlotError> {
    render(path.as_ref(), style, |st| MapFigure::new(title, chart, st))
}

/// Cell edges from strictly increasing centres: midpoints, ends extended by half a cell.
fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        let h = if c[0] == 0.0 { 0.5 } else { 0.05 * c[0].abs() };
        return vec![c[0] - h, c[0] + h];
    }
    let n = c.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for w in c.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

fn check_axis(plot: &str, name: &str, c: &[f64]) -> Result<(), PlotError> {
    if c.is_empty() {
        return Err(PlotError::Empty {
            plot: plot.into(),
            what: "grid",
            name: format!("{name} cell centres"),
        });
    }
    if c.iter().any(|v| !v.is_finite()) || c.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::InvalidData {
            plot: plot.into(),
            message: format!("grid {name} cell centres must be finite and strictly increasing"),
        });
    }
    Ok(())
}

struct MapFigure<'c, 'a> {
    title: String,
    chart: &'c StabilityChart<'a>,
    xe: Vec<f64>,
    ye: Vec<f64>,
    xr: (f64, f64),
    yr: (f64, f64),
    limit: f64,
    legend: Vec<LegendEntry>,
    style: PlotStyle,
}

impl<'c, 'a> MapFigure<'c, 'a> {
    fn new(
        title: &str,
        chart: &'c StabilityChart<'a>,
        style: &PlotStyle,
    ) -> Result<Self, PlotError> {
        let g = &chart.grid;
        check_axis(title, "x", g.x)?;
        check_axis(title, "y", g.y)?;
        if g.values.len() != g.x.len() * g.y.len() {
            return Err(PlotError::InvalidData {
                plot: title.into(),
                message: format!(
                    "grid has {} values, expected {} x cells × {} y cells = {}",
                    g.values.len(),
                    g.x.len(),
                    g.y.len(),
                    g.x.len() * g.y.len()
                ),
            });
        }
        if !chart.neutral.is_finite() {
            return Err(PlotError::InvalidData {
                plot: title.into(),
                message: format!("neutral value {} must be finite", chart.neutral),
            });
        }
        let dev = g
            .values
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| (v - chart.neutral).abs())
            .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))));
        let Some(dev) = dev else {
            return Err(PlotError::NoFiniteData {
                plot: title.into(),
                series: chart.value_axis.text(),
            });
        };
        let limit = match chart.colour_limit {
            Some(l) if l.is_finite() && l > 0.0 => l,
            Some(l) => {
                return Err(PlotError::InvalidData {
                    plot: title.into(),
                    message: format!("colour limit {l} must be finite and positive"),
                })
            }
            None if dev > 0.0 => dev,
            None => 1.0,
        };
        let mut legend = Vec::new();
        for (i, c) in chart.curves.iter().enumerate() {
            check_curve(title, c)?;
            // curves of one name (the pieces of one traced boundary) share a colour and an entry
            if !c.name.is_empty() && colour_slot(&chart.curves, i) == i {
                legend.push(LegendEntry {
                    label: c.name.clone(),
                    colour: overlay(i),
                    kind: LegendKind::Line(c.kind),
                });
            }
        }
        if g.values.iter().any(|v| !v.is_finite()) {
            legend.push(LegendEntry {
                label: "no data".into(),
                colour: MISSING,
                kind: LegendKind::Swatch,
            });
        }
        let xe = edges(g.x);
        let ye = edges(g.y);
        let xr = draw::axis_range(&chart.x_axis, None, 0.0, title).map(|r| {
            if chart.x_axis.range.is_some() {
                r
            } else {
                (xe[0], xe[xe.len() - 1])
            }
        })?;
        let yr = draw::axis_range(&chart.y_axis, None, 0.0, title).map(|r| {
            if chart.y_axis.range.is_some() {
                r
            } else {
                (ye[0], ye[ye.len() - 1])
            }
        })?;
        Ok(Self {
            title: title.into(),
            chart,
            xe,
            ye,
            xr,
            yr,
            limit,
            legend,
            style: style.clone(),
        })
    }

    fn side_width(&self) -> u32 {
        let fs = self.style.font_size;
        let bar = (8.5 * fs) as u32;
        let leg = if self.legend.is_empty() {
            0
        } else {
            draw::legend_width(&self.legend, &self.style)
        };
        bar.max(leg)
    }
}

/// Draw a vertical colour bar for values in `range` in `area`, labelled `label`, with
/// `ends.0` written below and `ends.1` above it, `(top, bottom)` px from the area's edges.
pub(crate) fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    colour_at: &dyn Fn(f64) -> super::Rgb,
    label: &str,
    ends: (&str, &str),
    (top, bottom): (u32, u32),
    style: &PlotStyle,
) -> Result<(), DrawError> {
    let fs = style.font_size;
    let tick = draw::font(0.8 * fs);
    let fmt = draw::tick_formatter(range);
    let (w, _) = area.dim_in_pixel();
    let bar_w = (1.2 * fs) as u32;
    let end_gap = if ends.0.is_empty() && ends.1.is_empty() {
        0
    } else {
        (1.6 * fs) as u32
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(top + end_gap)
        .margin_bottom(bottom + end_gap)
        .margin_left((0.8 * fs) as u32)
        .margin_right(w.saturating_sub(bar_w + (0.8 * fs) as u32 + (5.0 * fs) as u32))
        .right_y_label_area_size((5.0 * fs) as u32);
    let mut chart = builder.build_cartesian_2d(0.0..1.0, range.0..range.1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(7)
        .y_label_formatter(&fmt)
        .label_style(tick.clone())
        .set_all_tick_mark_size((0.3 * fs) as u32)
        .axis_style(draw::AXIS_GREY.stroke_width(draw::thin(style)))
        .draw()?;
    // The label, reading upwards, right of the widest tick label.
    let ((_, y0), (x1, y1)) = draw::plot_rect(&chart, area);
    let tick_w = (0..=10)
        .map(|i| {
            let v = range.0 + (range.1 - range.0) * i as f64 / 10.0;
            draw::text_width(&fmt(&v), 0.8 * fs)
        })
        .max()
        .unwrap_or(0) as i32;
    area.draw_text(
        label,
        &draw::font(0.9 * fs)
            .transform(plotters::style::FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Top)),
        (x1 + tick_w + (1.0 * fs) as i32, (y0 + y1) / 2),
    )?;
    let n = 160;
    let step = (range.1 - range.0) / n as f64;
    chart.draw_series((0..n).map(|k| {
        let v0 = range.0 + k as f64 * step;
        let c = colour_at(v0 + 0.5 * step).rgb();
        Rectangle::new([(0.0, v0), (1.0, v0 + step)], c.filled())
    }))?;
    draw::frame(&chart, area, style)?;
    let ((x0, y0), (_, y1)) = draw::plot_rect(&chart, area);
    let f = draw::font(0.85 * fs);
    // Ends: `ends.1` at the top (high values), `ends.0` at the bottom.
    area.draw_text(
        ends.1,
        &f.clone().pos(Pos::new(HPos::Left, VPos::Bottom)),
        (x0, y0 - (0.4 * fs) as i32),
    )?;
    area.draw_text(
        ends.0,
        &f.pos(Pos::new(HPos::Left, VPos::Top)),
        (x0, y1 + (0.4 * fs) as i32),
    )?;
    Ok(())
}

impl Figure for MapFigure<'_, '_> {
    fn size(&self) -> (u32, u32) {
        let s = &self.style;
        let title_h = if self.title.is_empty() {
            0
        } else {
            (2.4 * s.font_size) as u32
        };
        (s.panel_width + self.side_width(), s.panel_height + title_h)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let s = &self.style;
        let fs = s.font_size;
        let c = self.chart;
        let body = draw::titled(root, &self.title, s)?;
        let (bw, bh) = body.dim_in_pixel();
        let (main, side) = body.split_horizontally(bw - self.side_width());
        let plain = PlotStyle {
            grid: false,
            ..s.clone()
        };
        let mut chart = draw::build_chart(
            &main,
            "",
            &c.x_axis,
            &c.y_axis,
            (self.xr, self.yr),
            None,
            &plain,
        )?;
        let nx = c.grid.x.len();
        let colour = |v: f64| {
            if v.is_finite() {
                diverging((v - c.neutral) / self.limit)
            } else {
                MISSING
            }
        };
        // Runs of equal colour along a row become one rectangle (smaller SVG files).
        let mut rects = Vec::new();
        for j in 0..c.grid.y.len() {
            let row = &c.grid.values[j * nx..(j + 1) * nx];
            let mut start = 0;
            while start < nx {
                let col = colour(row[start]);
                let mut end = start + 1;
                while end < nx && colour(row[end]) == col {
                    end += 1;
                }
                rects.push(Rectangle::new(
                    [(self.xe[start], self.ye[j]), (self.xe[end], self.ye[j + 1])],
                    col.rgb().filled(),
                ));
                start = end;
            }
        }
        chart.draw_series(rects)?;
        for (i, curve) in c.curves.iter().enumerate() {
            let pts: Vec<(f64, f64)> = curve
                .x
                .iter()
                .copied()
                .zip(curve.y.iter().copied())
                .collect();
            let thick = PlotStyle {
                line_width: s.line_width + 1,
                ..s.clone()
            };
            let colour = overlay(colour_slot(&c.curves, i));
            draw::draw_curve(&mut chart, &pts, colour, curve.kind, &thick)?;
        }
        // Re-frame the plotting area over the cells.
        draw::frame(&chart, &main, s)?;
        let ((_, py0), (_, py1)) = draw::plot_rect(&chart, &main);
        let top = py0.max(0) as u32;
        let bottom = bh.saturating_sub(py1.max(0) as u32 + 1);
        let (bar_area, legend_area) = if self.legend.is_empty() {
            (side.clone(), None)
        } else {
            let rows = self.legend.len() as f64;
            let leg_h = ((rows * 1.5 + 1.0) * fs) as u32;
            let (a, b) = side.split_vertically(bh.saturating_sub(leg_h + bottom));
            (a, Some(b))
        };
        let bar_bottom = if legend_area.is_some() {
            (1.0 * fs) as u32
        } else {
            bottom
        };
        let range = (c.neutral - self.limit, c.neutral + self.limit);
        draw_colour_bar(
            &bar_area,
            range,
            &|v| diverging((v - c.neutral) / self.limit),
            &c.value_axis.text(),
            (&c.stable_label, &c.unstable_label),
            (top, bar_bottom),
            s,
        )?;
        if let Some(area) = legend_area {
            draw::draw_legend(&area, &self.legend, 0, s)?;
        }
        Ok(())
    }
}

/// Index of the first curve with the same (non-empty) name as curve `i`: its colour slot.
fn colour_slot(curves: &[Curve<'_>], i: usize) -> usize {
    let name = &curves[i].name;
    if name.is_empty() {
        return i;
    }
    curves.iter().position(|c| &c.name == name).unwrap_or(i)
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    #[test]
    fn cell_edges_are_midpoints() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.9, 2.1]);
    }

    /// Mathieu-like chart: growth rate of x'' + (δ + ε cos t) x = 0 is positive inside
    /// tongues around δ = k²/4; here a synthetic field with that shape.
    fn tongue_field(x: &[f64], y: &[f64]) -> Vec<f64> {
        let mut v = Vec::new();
        for &eps in y {
            for &delta in x {
                let mut g = -0.05_f64;
                for k in 1..=3 {
                    let c = (k * k) as f64 / 4.0;
                    let w = eps.powi(k) / (k as f64);
                    g = g.max(w - (delta - c).abs());
                }
                v.push(g);
            }
        }
        v
    }

    #[test]
    fn stability_chart_png_and_svg() {
        let dir = temp_dir("plot-map");
        let x: Vec<f64> = (0..120).map(|i| -0.25 + i as f64 * 2.5 / 119.0).collect();
        let y: Vec<f64> = (0..80).map(|j| j as f64 / 79.0).collect();
        let mut values = tongue_field(&x, &y);
        values[5] = f64::NAN;
        let bx: Vec<f64> = y.iter().map(|e| 0.25 - e).collect();
        let by = y.clone();
        let bx2: Vec<f64> = y.iter().map(|e| 0.25 + e).collect();
        let chart = StabilityChart::new(
            Axis::new("δ", ""),
            Axis::new("ε", ""),
            ScalarGrid {
                x: &x,
                y: &y,
                values: &values,
            },
            Axis::new("growth rate σ", "1/s"),
        )
        .curve(Curve::new("first tongue, left", &bx, &by))
        .curve(Curve::new("first tongue, right", &bx2, &by).kind(super::super::LineKind::Dashed));
        for ext in ["png", "svg"] {
            let p = dir.join(format!("chart.{ext}"));
            plot_stability_chart(&p, "Mathieu stability chart", &chart, &PlotStyle::default())
                .unwrap();
            if ext == "png" {
                check_png(&p, 20_000);
            } else {
                check_svg(
                    &p,
                    &[
                        "Mathieu stability chart",
                        "growth rate σ [1/s]",
                        "stable",
                        "unstable",
                        "first tongue, left",
                        "no data",
                        "δ",
                    ],
                );
            }
        }
        cleanup(&dir);
    }

    #[test]
    fn bad_grids_are_errors() {
        let p = std::env::temp_dir().join("never-written.png");
        let x = [0.0, 1.0];
        let y = [0.0, 1.0, 2.0];
        let v = [0.0; 6];
        let nan = [f64::NAN; 6];
        let a = || Axis::new("a", "");
        let ok = StabilityChart::new(
            a(),
            a(),
            ScalarGrid {
                x: &x,
                y: &y,
                values: &v,
            },
            a(),
        );
        let cases = [
            (
                StabilityChart {
                    grid: ScalarGrid {
                        values: &v[..5],
                        ..ok.grid
                    },
                    ..ok.clone()
                },
                "expected 2 x cells × 3 y cells",
            ),
            (
                StabilityChart {
                    grid: ScalarGrid {
                        x: &[1.0, 0.0],
                        ..ok.grid
                    },
                    ..ok.clone()
                },
                "strictly increasing",
            ),
            (
                StabilityChart {
                    grid: ScalarGrid { x: &[], ..ok.grid },
                    ..ok.clone()
                },
                "x cell centres\" is empty",
            ),
            (
                StabilityChart {
                    grid: ScalarGrid {
                        values: &nan,
                        ..ok.grid
                    },
                    ..ok.clone()
                },
                "no finite samples",
            ),
            (ok.clone().colour_limit(-1.0), "colour limit"),
        ];
        for (chart, expected) in cases {
            let e = plot_stability_chart(&p, "bad", &chart, &PlotStyle::default()).unwrap_err();
            assert!(e.to_string().contains(expected), "{e} !~ {expected}");
        }
        assert!(!p.exists());
    }
}
