//! Drawing helpers shared by the plot kinds: text styles, ranges, tick labels, charts and
//! legends.

use super::colour::Rgb;
use super::{Axis, LineKind, PlotError, PlotStyle, FONT_FAMILY};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// A drawing failure (backend message).
#[derive(Debug)]
pub(crate) struct DrawError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub(crate) const TEXT: RGBColor = RGBColor(30, 30, 30);
pub(crate) const AXIS_GREY: RGBColor = RGBColor(90, 90, 90);
pub(crate) const GRID_GREY: RGBColor = RGBColor(225, 225, 225);
pub(crate) const REFERENCE_GREY: RGBColor = RGBColor(120, 120, 120);

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&TEXT)
}

pub(crate) fn bold(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size, FontStyle::Bold).into_font()).color(&TEXT)
}

/// Min and max of the finite values, if any.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in values.into_iter().filter(|v| v.is_finite()) {
        r = Some(match r {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    r
}

/// Widen a data range by `pad` of its span on each side; a degenerate range gets a
/// sensible nonzero width.
pub(crate) fn padded((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 && span.is_finite() {
        (lo - pad * span, hi + pad * span)
    } else {
        let w = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - w, hi + w)
    }
}

/// A user-fixed axis range, checked.
pub(crate) fn axis_range(
    axis: &Axis,
    data: Option<(f64, f64)>,
    pad: f64,
    plot: &str,
) -> Result<(f64, f64), PlotError> {
    match axis.range {
        Some((a, b)) if a.is_finite() && b.is_finite() && a < b => Ok((a, b)),
        Some((a, b)) => Err(PlotError::InvalidData {
            plot: plot.into(),
            message: format!(
                "axis {:?}: range {a}..{b} must be finite with min < max",
                axis.text()
            ),
        }),
        None => Ok(padded(data.unwrap_or((0.0, 1.0)), pad)),
    }
}

/// Tick label formatter for a range: a fixed number of decimals for the tick spacing,
/// trailing zeros trimmed; exponent notation for very large or very small magnitudes.
pub(crate) fn tick_formatter((lo, hi): (f64, f64)) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs();
    let mag = lo.abs().max(hi.abs());
    let scientific = mag >= 1e5 || (mag < 1e-3 && mag > 0.0);
    let decimals = if span > 0.0 {
        (-(span / 20.0).log10()).ceil().clamp(0.0, 12.0) as usize
    } else {
        3
    };
    move |v: &f64| {
        let v = *v;
        if v.abs() < span * 1e-9 {
            return "0".into();
        }
        if scientific {
            let s = format!("{v:.2e}");
            match s.split_once('e') {
                Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
                None => s,
            }
        } else {
            trim_zeros(&format!("{v:.decimals$}")).to_string()
        }
    }
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Width (px) of the widest y tick label for range `yr`.
pub(crate) fn y_tick_label_width(yr: (f64, f64), style: &PlotStyle) -> u32 {
    let fmt = tick_formatter(yr);
    (0..=10)
        .map(|i| {
            let v = yr.0 + (yr.1 - yr.0) * i as f64 / 10.0;
            text_width(&fmt(&v), 0.85 * style.font_size)
        })
        .max()
        .unwrap_or(0)
}

/// Build a Cartesian chart with labelled axes, ticks and a light grid; `y_label_w` fixes the
/// room for y tick labels (to align stacked panels), `None` measures it.
pub(crate) fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x_axis: &Axis,
    y_axis: &Axis,
    (xr, yr): ((f64, f64), (f64, f64)),
    y_label_w: Option<u32>,
    style: &PlotStyle,
) -> Result<Chart<'a, DB>, DrawError> {
    let fs = style.font_size;
    let tick = font(0.85 * fs);
    let y_fmt = tick_formatter(yr);
    let x_fmt = tick_formatter(xr);
    let y_label_w = y_label_w.unwrap_or_else(|| y_tick_label_width(yr, style));
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top((0.6 * fs) as u32)
        .margin_right((1.2 * fs) as u32)
        .margin_left((0.4 * fs) as u32)
        .margin_bottom((0.4 * fs) as u32)
        .x_label_area_size((2.9 * fs) as u32)
        .y_label_area_size(y_label_w + (2.6 * fs) as u32);
    if !title.is_empty() {
        builder.caption(title, bold(1.1 * fs));
    }
    let mut chart = builder.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_axis.text())
        .y_desc(y_axis.text())
        .axis_desc_style(font(fs))
        .label_style(tick.clone())
        .x_labels(8)
        .y_labels(7)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .axis_style(AXIS_GREY.stroke_width(thin(style)))
        .light_line_style(TRANSPARENT);
    if style.grid {
        mesh.bold_line_style(GRID_GREY.stroke_width(thin(style)));
    } else {
        mesh.disable_mesh();
    }
    mesh.draw()?;
    frame(&chart, area, style)?;
    Ok(chart)
}

/// The chart's plotting rectangle in pixels relative to `area`: (left, top), (right, bottom).
pub(crate) fn plot_rect<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    area: &DrawingArea<DB, Shift>,
) -> ((i32, i32), (i32, i32)) {
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (bx, by) = area.get_base_pixel();
    (
        (px.start - bx, py.start - by),
        (px.end - 1 - bx, py.end - 1 - by),
    )
}

/// Draw a thin frame around the chart's plotting rectangle.
pub(crate) fn frame<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    area: &DrawingArea<DB, Shift>,
    style: &PlotStyle,
) -> Result<(), DrawError> {
    let (a, b) = plot_rect(chart, area);
    area.draw(&Rectangle::new([a, b], AXIS_GREY.stroke_width(thin(style))))?;
    Ok(())
}

/// Width of thin lines (axes, frames, grid, reference lines): half the curve width.
pub(crate) fn thin(style: &PlotStyle) -> u32 {
    style.line_width.div_ceil(2).max(1)
}

/// The finite runs of a sequence of points: lines are broken at non-finite samples.
pub(crate) fn finite_runs(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|r| !r.is_empty())
        .collect()
}

/// Draw one curve (already in data coordinates) in `colour`.
pub(crate) fn draw_curve<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[(f64, f64)],
    colour: Rgb,
    kind: LineKind,
    style: &PlotStyle,
) -> Result<(), DrawError> {
    let c = colour.rgb();
    let line = c.stroke_width(style.line_width);
    let dash = (4 * style.line_width + 4) as i32;
    for run in finite_runs(points) {
        match kind {
            LineKind::Solid | LineKind::LineMarkers => {
                chart.draw_series(LineSeries::new(run.iter().copied(), line))?;
            }
            LineKind::Dashed => {
                chart.draw_series(DashedLineSeries::new(
                    run.iter().copied(),
                    dash,
                    dash * 2 / 3,
                    line,
                ))?;
            }
            LineKind::Markers => {}
        }
        if matches!(kind, LineKind::Markers | LineKind::LineMarkers) {
            let r = style.marker_size;
            chart.draw_series(run.iter().map(|&p| Circle::new(p, r, c.mix(0.85).filled())))?;
        }
    }
    Ok(())
}

/// Draw a horizontal reference line across the chart.
pub(crate) fn draw_hline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    style: &PlotStyle,
    y: f64,
) -> Result<(), DrawError> {
    let xr = chart.x_range();
    chart.draw_series(DashedLineSeries::new(
        [(xr.start, y), (xr.end, y)],
        6 * thin(style) as i32,
        4 * thin(style) as i32,
        REFERENCE_GREY.stroke_width(thin(style)),
    ))?;
    Ok(())
}

/// Draw a vertical reference line across the chart.
pub(crate) fn draw_vline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    style: &PlotStyle,
    x: f64,
) -> Result<(), DrawError> {
    let yr = chart.y_range();
    chart.draw_series(DashedLineSeries::new(
        [(x, yr.start), (x, yr.end)],
        6 * thin(style) as i32,
        4 * thin(style) as i32,
        REFERENCE_GREY.stroke_width(thin(style)),
    ))?;
    Ok(())
}

/// One legend row.
#[derive(Debug, Clone)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub colour: Rgb,
    pub kind: LegendKind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LegendKind {
    Line(LineKind),
    /// A filled square (for colour-map classes).
    Swatch,
}

const SAMPLE_W: f64 = 2.2; // legend sample length, in font sizes

/// Width (px) of `text` in the embedded font at `size` px.
pub(crate) fn text_width(text: &str, size: f64) -> u32 {
    plotters::style::FontDesc::new(FONT_FAMILY.into(), size, FontStyle::Normal)
        .box_size(text)
        .map_or(size as u32 * text.chars().count() as u32 / 2, |s| s.0)
}

/// Width (px) a vertical legend with these entries needs (0 for none).
pub(crate) fn legend_width(entries: &[LegendEntry], style: &PlotStyle) -> u32 {
    if entries.is_empty() {
        return 0;
    }
    let text_w = entries
        .iter()
        .map(|e| text_width(&e.label, 0.9 * style.font_size))
        .max()
        .unwrap_or(0);
    text_w + ((SAMPLE_W + 2.2) * style.font_size) as u32
}

/// Draw a vertical legend in `area`, starting `top` px from its top.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    top: i32,
    style: &PlotStyle,
) -> Result<(), DrawError> {
    let fs = style.font_size;
    let f = font(0.9 * fs);
    let row_h = (1.5 * fs) as i32;
    let x0 = (0.3 * fs) as i32;
    let sample_w = (SAMPLE_W * fs) as i32;
    for (i, e) in entries.iter().enumerate() {
        let yc = top + row_h / 2 + i as i32 * row_h;
        let c = e.colour.rgb();
        match e.kind {
            LegendKind::Line(kind) => {
                let line = c.stroke_width(style.line_width);
                match kind {
                    LineKind::Solid | LineKind::LineMarkers => {
                        area.draw(&PathElement::new(vec![(x0, yc), (x0 + sample_w, yc)], line))?
                    }
                    LineKind::Dashed => {
                        let seg = sample_w / 3;
                        area.draw(&PathElement::new(vec![(x0, yc), (x0 + seg, yc)], line))?;
                        area.draw(&PathElement::new(
                            vec![(x0 + 2 * seg, yc), (x0 + sample_w, yc)],
                            line,
                        ))?;
                    }
                    LineKind::Markers => {}
                }
                if matches!(kind, LineKind::Markers | LineKind::LineMarkers) {
                    area.draw(&Circle::new(
                        (x0 + sample_w / 2, yc),
                        style.marker_size + 1,
                        c.filled(),
                    ))?;
                }
            }
            LegendKind::Swatch => {
                let h = (0.45 * fs) as i32;
                area.draw(&Rectangle::new(
                    [
                        (x0 + sample_w / 2 - h, yc - h),
                        (x0 + sample_w / 2 + h, yc + h),
                    ],
                    c.filled(),
                ))?;
                area.draw(&Rectangle::new(
                    [
                        (x0 + sample_w / 2 - h, yc - h),
                        (x0 + sample_w / 2 + h, yc + h),
                    ],
                    AXIS_GREY.stroke_width(thin(style)),
                ))?;
            }
        }
        area.draw_text(
            &e.label,
            &f.clone().pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
            (x0 + sample_w + (0.5 * fs) as i32, yc),
        )?;
    }
    Ok(())
}

/// Top offset (px) at which a panel's plotting area begins, so legends line up with it.
pub(crate) fn legend_top(style: &PlotStyle, has_title: bool) -> i32 {
    let fs = style.font_size;
    let caption = if has_title { 1.1 * fs * 1.6 } else { 0.0 };
    (0.6 * fs + caption) as i32
}

/// Lay out a figure: an optional bold title, then the rest of the area.
pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    style: &PlotStyle,
) -> Result<DrawingArea<DB, Shift>, DrawError> {
    let fs = style.font_size;
    if title.is_empty() {
        return Ok(root.margin((0.5 * fs) as u32, 0, 0, 0));
    }
    let (_, h) = root.dim_in_pixel();
    let title_h = (2.4 * fs) as u32;
    let (top, rest) = root.split_vertically(title_h.min(h / 3));
    let (w, th) = top.dim_in_pixel();
    top.draw_text(
        title,
        &bold(1.3 * fs).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        )),
        (w as i32 / 2, th as i32 * 6 / 10),
    )?;
    Ok(rest)
}
