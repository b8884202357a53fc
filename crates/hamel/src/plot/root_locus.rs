//! Root locus: eigenvalues in the complex plane as a parameter varies.

use super::colour::{palette, sequential, Rgb};
use super::draw::{self, DrawError, LegendEntry, LegendKind};
use super::map::draw_colour_bar;
use super::{render, Axis, Figure, LineKind, PlotError, PlotStyle};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One eigenvalue at one parameter value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootLocusPoint {
    /// Real part (growth rate, 1/s for continuous-time eigenvalues).
    pub real: f64,
    /// Imaginary part (rad/s for continuous-time eigenvalues).
    pub imag: f64,
    /// The swept parameter's value (units of the colouring axis).
    pub parameter: f64,
    /// Index of the tracked mode this eigenvalue belongs to.
    pub mode: usize,
}

/// How root-locus points are coloured.
#[derive(Debug, Clone, PartialEq)]
pub enum RootColouring {
    /// By parameter value on a sequential colour scale, with a colour bar labelled by
    /// this axis (e.g. `U [m/s]`).
    Parameter(Axis),
    /// By mode index, with a legend; `names[mode]` labels the mode (`"mode k"` when
    /// missing). Points of one mode (in each half-plane) are joined in parameter order.
    Mode(Vec<String>),
}

/// The stability boundary drawn for reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StabilityBoundary {
    /// The imaginary axis (continuous-time eigenvalues); the right half-plane is shaded.
    #[default]
    ImaginaryAxis,
    /// The unit circle (Floquet multipliers, discrete-time eigenvalues); both axes then
    /// get the same scale.
    UnitCircle,
    /// No boundary.
    None,
}

/// Root-locus data.
#[derive(Debug, Clone, PartialEq)]
pub struct RootLocus<'a> {
    /// The eigenvalues.
    pub points: &'a [RootLocusPoint],
    /// How points are coloured.
    pub colouring: RootColouring,
    /// Horizontal axis, `Re(λ) [1/s]` by default.
    pub real_axis: Axis,
    /// Vertical axis, `Im(λ) [rad/s]` by default.
    pub imag_axis: Axis,
    /// Reference boundary.
    pub boundary: StabilityBoundary,
}

impl<'a> RootLocus<'a> {
    /// Continuous-time eigenvalues with the default axes and the imaginary-axis boundary.
    pub fn new(points: &'a [RootLocusPoint], colouring: RootColouring) -> Self {
        Self {
            points,
            colouring,
            real_axis: Axis::new("Re(λ)", "1/s"),
            imag_axis: Axis::new("Im(λ)", "rad/s"),
            boundary: StabilityBoundary::ImaginaryAxis,
        }
    }

    /// Floquet multipliers: axes `Re(μ)`, `Im(μ)` and the unit-circle boundary.
    pub fn multipliers(points: &'a [RootLocusPoint], colouring: RootColouring) -> Self {
        Self {
            points,
            colouring,
            real_axis: Axis::new("Re(μ)", ""),
            imag_axis: Axis::new("Im(μ)", ""),
            boundary: StabilityBoundary::UnitCircle,
        }
    }
}

/// Plot a root locus to `path` (`.png` or `.svg`).
pub fn plot_root_locus(
    path: impl AsRef<Path>,
    title: &str,
    locus: &RootLocus<'_>,
    style: &PlotStyle,
) -> Result<(), PlotError> {
    render(path.as_ref(), style, |st| {
        LocusFigure::new(title, locus, st)
    })
}

struct LocusFigure<'l, 'a> {
    title: String,
    locus: &'l RootLocus<'a>,
    xr: (f64, f64),
    yr: (f64, f64),
    param: (f64, f64),
    legend: Vec<LegendEntry>,
    style: PlotStyle,
}

fn mode_name(names: &[String], mode: usize) -> String {
    names
        .get(mode)
        .filter(|n| !n.is_empty())
        .cloned()
        .unwrap_or_else(|| format!("mode {mode}"))
}

impl<'l, 'a> LocusFigure<'l, 'a> {
    fn new(title: &str, locus: &'l RootLocus<'a>, style: &PlotStyle) -> Result<Self, PlotError> {
        if locus.points.is_empty() {
            return Err(PlotError::Empty {
                plot: title.into(),
                what: "series",
                name: "eigenvalues".into(),
            });
        }
        let finite = || {
            locus
                .points
                .iter()
                .filter(|p| p.real.is_finite() && p.imag.is_finite())
        };
        if finite().next().is_none() {
            return Err(PlotError::NoFiniteData {
                plot: title.into(),
                series: "eigenvalues".into(),
            });
        }
        let mut xs: Vec<f64> = finite().map(|p| p.real).collect();
        let mut ys: Vec<f64> = finite().map(|p| p.imag).collect();
        match locus.boundary {
            StabilityBoundary::ImaginaryAxis => xs.push(0.0),
            StabilityBoundary::UnitCircle => {
                xs.extend([-1.0, 1.0]);
                ys.extend([-1.0, 1.0]);
            }
            StabilityBoundary::None => {}
        }
        let mut xr = draw::axis_range(&locus.real_axis, draw::finite_range(xs), 0.06, title)?;
        let mut yr = draw::axis_range(&locus.imag_axis, draw::finite_range(ys), 0.06, title)?;
        let free = locus.real_axis.range.is_none() && locus.imag_axis.range.is_none();
        if locus.boundary == StabilityBoundary::UnitCircle && free {
            // Equal scales, so the unit circle is round: widen the range that is too tight.
            let fs = style.font_size;
            let pw =
                style.panel_width as f64 - 4.2 * fs - draw::y_tick_label_width(yr, style) as f64;
            let ph = style.panel_height as f64 - 3.9 * fs;
            if pw > 0.0 && ph > 0.0 {
                let (ux, uy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
                let widen = |r: (f64, f64), span: f64| {
                    let c = 0.5 * (r.0 + r.1);
                    (c - 0.5 * span, c + 0.5 * span)
                };
                if ux > uy {
                    yr = widen(yr, ux * ph);
                } else {
                    xr = widen(xr, uy * pw);
                }
            }
        }
        let param = draw::finite_range(finite().map(|p| p.parameter)).unwrap_or((0.0, 1.0));
        let param = if param.1 > param.0 {
            param
        } else {
            draw::padded(param, 0.0)
        };
        let mut legend = Vec::new();
        if let RootColouring::Mode(names) = &locus.colouring {
            let mut modes: Vec<usize> = finite().map(|p| p.mode).collect();
            modes.sort_unstable();
            modes.dedup();
            for m in modes {
                legend.push(LegendEntry {
                    label: mode_name(names, m),
                    colour: palette(m),
                    kind: LegendKind::Line(LineKind::LineMarkers),
                });
            }
        }
        Ok(Self {
            title: title.into(),
            locus,
            xr,
            yr,
            param,
            legend,
            style: style.clone(),
        })
    }

    fn side_width(&self) -> u32 {
        let fs = self.style.font_size;
        match &self.locus.colouring {
            RootColouring::Parameter(_) => (8.5 * fs) as u32,
            RootColouring::Mode(_) => draw::legend_width(&self.legend, &self.style),
        }
    }

    fn colour_of(&self, p: &RootLocusPoint) -> Rgb {
        match &self.locus.colouring {
            RootColouring::Parameter(_) => {
                if p.parameter.is_finite() {
                    sequential((p.parameter - self.param.0) / (self.param.1 - self.param.0))
                } else {
                    super::colour::MISSING
                }
            }
            RootColouring::Mode(_) => palette(p.mode),
        }
    }
}

impl Figure for LocusFigure<'_, '_> {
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
        let l = self.locus;
        let body = draw::titled(root, &self.title, s)?;
        let (bw, bh) = body.dim_in_pixel();
        let (main, side) = body.split_horizontally(bw - self.side_width());
        let mut chart = draw::build_chart(
            &main,
            "",
            &l.real_axis,
            &l.imag_axis,
            (self.xr, self.yr),
            None,
            s,
        )?;
        match l.boundary {
            StabilityBoundary::ImaginaryAxis => {
                if self.xr.1 > 0.0 {
                    let shade = RGBColor(214, 39, 40).mix(0.07).filled();
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(0.0f64.max(self.xr.0), self.yr.0), (self.xr.1, self.yr.1)],
                        shade,
                    )))?;
                }
                let yr = self.yr;
                chart.draw_series(LineSeries::new(
                    [(0.0, yr.0), (0.0, yr.1)],
                    draw::REFERENCE_GREY.stroke_width(draw::thin(s)),
                ))?;
            }
            StabilityBoundary::UnitCircle => {
                let circle = (0..=360).map(|k| {
                    let a = (k as f64).to_radians();
                    (a.cos(), a.sin())
                });
                chart.draw_series(LineSeries::new(
                    circle,
                    draw::REFERENCE_GREY.stroke_width(draw::thin(s)),
                ))?;
            }
            StabilityBoundary::None => {}
        }
        draw::draw_hline(&mut chart, s, 0.0)?;
        let finite: Vec<&RootLocusPoint> = l
            .points
            .iter()
            .filter(|p| p.real.is_finite() && p.imag.is_finite())
            .collect();
        if let RootColouring::Mode(_) = &l.colouring {
            let thin = PlotStyle {
                line_width: draw::thin(s),
                ..s.clone()
            };
            for (m, pts) in branches(&finite) {
                let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.real, p.imag)).collect();
                draw::draw_curve(&mut chart, &line, palette(m), LineKind::Solid, &thin)?;
            }
        }
        let r = s.marker_size;
        chart.draw_series(finite.iter().map(|p| {
            Circle::new(
                (p.real, p.imag),
                r,
                self.colour_of(p).rgb().mix(0.9).filled(),
            )
        }))?;
        let ((_, py0), (_, py1)) = draw::plot_rect(&chart, &main);
        let top = py0.max(0) as u32;
        let bottom = bh.saturating_sub(py1.max(0) as u32 + 1);
        match &l.colouring {
            RootColouring::Parameter(axis) => {
                let p0 = self.param.0;
                let span = self.param.1 - self.param.0;
                draw_colour_bar(
                    &side,
                    self.param,
                    &|v| sequential((v - p0) / span),
                    &axis.text(),
                    ("", ""),
                    (top, bottom),
                    s,
                )?;
            }
            RootColouring::Mode(_) => {
                draw::draw_legend(&side, &self.legend, top as i32, s)?;
            }
        }
        Ok(())
    }
}

/// The polylines joining the points of each mode in parameter order: one per mode and
/// half-plane (upper, real axis, lower), so conjugates are not joined; where a mode has
/// several roots at one parameter value in one half (a pair that went real, given one mode
/// index), they are told apart by real part, the k-th from the left joined to the k-th,
/// so both roots are drawn as lines of their own instead of a zigzag between them.
fn branches<'p>(finite: &[&'p RootLocusPoint]) -> Vec<(usize, Vec<&'p RootLocusPoint>)> {
    let half = |p: &RootLocusPoint| -> i8 {
        if p.imag > 0.0 {
            1
        } else if p.imag < 0.0 {
            -1
        } else {
            0
        }
    };
    let mut keys: Vec<(usize, i8)> = finite.iter().map(|p| (p.mode, half(p))).collect();
    keys.sort_unstable();
    keys.dedup();
    let mut out = Vec::new();
    for (m, h) in keys {
        let mut pts: Vec<&RootLocusPoint> = finite
            .iter()
            .copied()
            .filter(|p| p.mode == m && half(p) == h)
            .collect();
        pts.sort_by(|a, b| {
            a.parameter
                .total_cmp(&b.parameter)
                .then(a.real.total_cmp(&b.real))
        });
        // rank of each point among those of its parameter value
        let mut ranked: Vec<Vec<&RootLocusPoint>> = Vec::new();
        let mut i = 0;
        while i < pts.len() {
            let mut j = i;
            while j < pts.len() && pts[j].parameter.total_cmp(&pts[i].parameter).is_eq() {
                let k = j - i;
                if ranked.len() <= k {
                    ranked.push(Vec::new());
                }
                ranked[k].push(pts[j]);
                j += 1;
            }
            i = j;
        }
        out.extend(ranked.into_iter().map(|b| (m, b)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    /// Two modes of a pitch–plunge-like system: one goes unstable as the parameter grows.
    fn locus_points() -> Vec<RootLocusPoint> {
        let mut v = Vec::new();
        for k in 0..=40 {
            let u = k as f64;
            for (mode, (w0, dw, s0, ds)) in [(10.0, 0.1, -0.5, 0.03), (25.0, -0.25, -0.8, -0.01)]
                .into_iter()
                .enumerate()
            {
                let re = s0 + ds * u;
                let im = w0 + dw * u;
                v.push(RootLocusPoint {
                    real: re,
                    imag: im,
                    parameter: u,
                    mode,
                });
                v.push(RootLocusPoint {
                    real: re,
                    imag: -im,
                    parameter: u,
                    mode,
                });
            }
        }
        v
    }

    #[test]
    fn root_locus_by_parameter_and_by_mode() {
        let dir = temp_dir("plot-rl");
        let mut pts = locus_points();
        pts.push(RootLocusPoint {
            real: f64::NAN,
            imag: 0.0,
            parameter: 1.0,
            mode: 0,
        });
        let by_param = RootLocus::new(&pts, RootColouring::Parameter(Axis::new("U", "m/s")));
        let by_mode = RootLocus::new(
            &pts,
            RootColouring::Mode(vec!["plunge".into(), "pitch".into()]),
        );
        for ext in ["png", "svg"] {
            let p = dir.join(format!("rl_param.{ext}"));
            plot_root_locus(
                &p,
                "Root locus against airspeed",
                &by_param,
                &PlotStyle::default(),
            )
            .unwrap();
            let q = dir.join(format!("rl_mode.{ext}"));
            plot_root_locus(&q, "Root locus by mode", &by_mode, &PlotStyle::default()).unwrap();
            if ext == "png" {
                check_png(&p, 15_000);
                check_png(&q, 15_000);
            } else {
                check_svg(
                    &p,
                    &[
                        "Root locus against airspeed",
                        "Re(λ) [1/s]",
                        "Im(λ) [rad/s]",
                        "U [m/s]",
                    ],
                );
                check_svg(&q, &["Root locus by mode", "plunge", "pitch"]);
            }
        }
        let mult = [RootLocusPoint {
            real: 0.9,
            imag: 0.3,
            parameter: 0.0,
            mode: 0,
        }];
        let fl = RootLocus::multipliers(&mult, RootColouring::Mode(vec![]));
        let png = dir.join("multipliers.png");
        plot_root_locus(&png, "Floquet multipliers", &fl, &PlotStyle::default()).unwrap();
        check_png(&png, 10_000);
        let p = dir.join("multipliers.svg");
        plot_root_locus(&p, "Floquet multipliers", &fl, &PlotStyle::default()).unwrap();
        check_svg(&p, &["Re(μ)", "mode 0"]);
        cleanup(&dir);
    }

    #[test]
    fn a_pair_given_one_mode_that_goes_real_is_two_branches() {
        // issue 9 item 12: λ = -1 ± sqrt(u - 2), one mode index for the pair. Before, both
        // real roots were joined into one zigzag line between them.
        let mut pts = Vec::new();
        for k in 0..=8 {
            let u = k as f64 * 0.5;
            let d = u - 2.0;
            let (a, b) = if d < 0.0 {
                ((-1.0, (-d).sqrt()), (-1.0, -(-d).sqrt()))
            } else {
                ((-1.0 + d.sqrt(), 0.0), (-1.0 - d.sqrt(), 0.0))
            };
            for (re, im) in [a, b] {
                pts.push(RootLocusPoint {
                    real: re,
                    imag: im,
                    parameter: u,
                    mode: 0,
                });
            }
        }
        let finite: Vec<&RootLocusPoint> = pts.iter().collect();
        let bs = branches(&finite);
        let total: usize = bs.iter().map(|(_, b)| b.len()).sum();
        assert_eq!(total, pts.len(), "every root is on a branch");
        for (_, b) in &bs {
            for w in b.windows(2) {
                assert!(w[0].parameter < w[1].parameter, "one point per value");
            }
        }
        // upper, lower, and two on the real axis: the left root and the right root
        let real: Vec<_> = bs.iter().filter(|(_, b)| b[0].imag == 0.0).collect();
        assert_eq!((bs.len(), real.len()), (4, 2));
        assert!(real[0].1.iter().all(|p| p.real <= -1.0));
        assert!(real[1].1.iter().all(|p| p.real >= -1.0));
        assert_eq!(real[1].1.last().unwrap().real, 2f64.sqrt() - 1.0);
        // drawn by mode without error
        let dir = temp_dir("plot-rl-real");
        let p = dir.join("split.svg");
        let locus = RootLocus::new(&pts, RootColouring::Mode(vec!["pair".into()]));
        plot_root_locus(&p, "split", &locus, &PlotStyle::default()).unwrap();
        check_svg(&p, &["pair"]);
        cleanup(&dir);
    }

    #[test]
    fn multiplier_plot_has_equal_scales() {
        let pts = [RootLocusPoint {
            real: 0.5,
            imag: 0.2,
            parameter: 0.0,
            mode: 0,
        }];
        let locus = RootLocus::multipliers(&pts, RootColouring::Mode(vec![]));
        let style = PlotStyle::default();
        let fig = LocusFigure::new("m", &locus, &style).unwrap();
        super::super::fonts().unwrap();
        // Measure the real plotting rectangle of a chart on a panel-sized area.
        let (w, h) = (style.panel_width, style.panel_height);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let chart = draw::build_chart(
            &root,
            "",
            &locus.real_axis,
            &locus.imag_axis,
            (fig.xr, fig.yr),
            None,
            &style,
        )
        .unwrap();
        let ((x0, y0), (x1, y1)) = draw::plot_rect(&chart, &root);
        let ux = (fig.xr.1 - fig.xr.0) / (x1 - x0) as f64;
        let uy = (fig.yr.1 - fig.yr.0) / (y1 - y0) as f64;
        assert!((ux / uy - 1.0).abs() < 0.02, "{ux} {uy}");
        assert!(fig.xr.0 <= -1.0 && fig.xr.1 >= 1.0 && fig.yr.0 <= -1.0 && fig.yr.1 >= 1.0);
    }

    #[test]
    fn empty_or_non_finite_locus_is_an_error() {
        let p = std::env::temp_dir().join("never.png");
        let e = plot_root_locus(
            &p,
            "rl",
            &RootLocus::new(&[], RootColouring::Mode(vec![])),
            &PlotStyle::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("\"eigenvalues\" is empty"), "{e}");
        let nan = [RootLocusPoint {
            real: f64::NAN,
            imag: 1.0,
            parameter: 0.0,
            mode: 0,
        }];
        let e = plot_root_locus(
            &p,
            "rl",
            &RootLocus::new(&nan, RootColouring::Mode(vec![])),
            &PlotStyle::default(),
        )
        .unwrap_err();
        assert!(matches!(e, PlotError::NoFiniteData { .. }), "{e}");
        assert!(!p.exists());
    }
}
