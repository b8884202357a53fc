//! `hamel sweep|boundary|chart ANALYSIS MODEL ...` with ANALYSIS `modes` or `floquet`:
//!
//! - `sweep ANALYSIS MODEL --vary name=start:stop:count`: the analysis at every value (in
//!   parallel, progress bar), modes tracked across steps; CSV + plots (root locus, frequency
//!   and damping against the parameter; or max |μ|).
//! - `boundary ANALYSIS MODEL --vary name=lo:hi [--json]`: every value where stability
//!   changes, refined to 1e-8 relative and classified. JSON:
//!   `{"crossings": [{"value": v, "kind": "flutter|divergence|parametric", "frequency": f}]}`
//!   (frequency in Hz).
//! - `chart ANALYSIS MODEL --x name=a:b:n --y name=c:d:m`: the stable/unstable map with the
//!   largest growth rate or log multiplier per cell, as CSV and as an image with the
//!   boundaries traced.

use crate::model_args::{out_dir, prepare_parent, ModelArgs, OutArgs};
use clap::Args;
use hamel::analysis::stability::{
    stability_boundaries, stability_chart, stability_sweep, Evaluator, PointSettings, StabilityKind,
};
use hamel::progress::ProgressBar;
use hamel::results::OutputDir;
use hamel::spec::{parse_interval, parse_range};
use hamel_num::boundary::BoundaryOptions;
use std::error::Error;

/// Options of the per-point analysis.
#[derive(Args, Debug, Clone)]
pub struct PointArgs {
    /// The period (s) for floquet; inferred from the equations when absent.
    #[arg(long)]
    pub period: Option<f64>,
    /// Relative tolerance of the Floquet integration.
    #[arg(long, default_value_t = 1e-11)]
    pub rtol: f64,
    /// Modes about the initial state as given (no Newton equilibrium).
    #[arg(long)]
    pub no_equilibrium: bool,
}

impl PointArgs {
    fn settings(&self) -> PointSettings {
        PointSettings {
            equilibrium: !self.no_equilibrium,
            period: self.period,
            rtol: self.rtol,
            ..PointSettings::default()
        }
    }
}

fn kind(s: &str) -> Result<StabilityKind, Box<dyn Error>> {
    StabilityKind::from_name(s)
        .ok_or_else(|| format!("ANALYSIS `{s}`: expected `modes` or `floquet`").into())
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// `modes` or `floquet`.
    pub analysis: String,
    #[command(flatten)]
    pub model: ModelArgs,
    /// The parameter and its range: `--vary name=start:stop:count`.
    #[arg(long)]
    pub vary: String,
    #[command(flatten)]
    pub point: PointArgs,
    #[command(flatten)]
    pub out: OutArgs,
}

pub fn run_sweep(args: SweepArgs) -> Result<(), Box<dyn Error>> {
    let kind = kind(&args.analysis)?;
    let (name, range) = parse_range("--vary", &args.vary)?;
    let (mut session, x0) = args.model.load_varying(&[(&name, range.start)])?;
    session.param_index(&name)?;
    let params = session.params.clone();
    let path = out_dir(&args.out, session.name(), "sweep");
    let ev = Evaluator::new(&mut session, &x0, kind, &args.point.settings())?;
    let bar = ProgressBar::new(range.count, format!("sweep {name}"), args.out.quiet);
    let cb = bar.callback();
    let sw = stability_sweep(&ev, &params, &name, &range, Some(&cb))?;
    bar.finish_and_clear();
    prepare_parent(&path)?;
    let out = OutputDir::create(&path, args.out.force)?;
    sw.write(&out, "sweep")?;
    let done = out.finish()?;
    println!("{}", done.display());
    Ok(())
}

#[derive(Args, Debug)]
pub struct BoundaryArgs {
    /// `modes` or `floquet`.
    pub analysis: String,
    #[command(flatten)]
    pub model: ModelArgs,
    /// The parameter and its interval: `--vary name=lo:hi`.
    #[arg(long)]
    pub vary: String,
    /// Bracketing samples over the interval.
    #[arg(long, default_value_t = 201)]
    pub samples: usize,
    #[command(flatten)]
    pub point: PointArgs,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run_boundary(args: BoundaryArgs) -> Result<(), Box<dyn Error>> {
    let kind = kind(&args.analysis)?;
    let (name, lo, hi) = parse_interval("--vary", &args.vary)?;
    let (mut session, x0) = args.model.load_varying(&[(&name, lo)])?;
    session.param_index(&name)?;
    let params = session.params.clone();
    let ev = Evaluator::new(&mut session, &x0, kind, &args.point.settings())?;
    let opts = BoundaryOptions {
        samples: args.samples,
        ..BoundaryOptions::default()
    };
    let rep = stability_boundaries(&ev, &params, &name, lo, hi, &opts)?;
    if args.json {
        println!("{}", serde_json::to_string(&rep.json())?);
    } else {
        if rep.crossings.is_empty() {
            println!("no stability change for {name} in [{lo}, {hi}]");
        }
        for c in &rep.crossings {
            println!(
                "{name} = {:.10e}  {} ({}), {}, frequency {:.6e} Hz",
                c.value, c.kind, c.detail, c.direction, c.frequency
            );
        }
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct ChartArgs {
    /// `modes` or `floquet`.
    pub analysis: String,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Horizontal parameter and range: `--x name=a:b:n`.
    #[arg(long)]
    pub x: String,
    /// Vertical parameter and range: `--y name=c:d:m`.
    #[arg(long)]
    pub y: String,
    #[command(flatten)]
    pub point: PointArgs,
    #[command(flatten)]
    pub out: OutArgs,
}

pub fn run_chart(args: ChartArgs) -> Result<(), Box<dyn Error>> {
    let kind = kind(&args.analysis)?;
    let (xn, xr) = parse_range("--x", &args.x)?;
    let (yn, yr) = parse_range("--y", &args.y)?;
    if xn == yn {
        return Err(
            format!("--x and --y both vary `{xn}`: choose two different parameters").into(),
        );
    }
    let (mut session, x0) = args
        .model
        .load_varying(&[(&xn, xr.start), (&yn, yr.start)])?;
    session.param_index(&xn)?;
    session.param_index(&yn)?;
    let params = session.params.clone();
    let path = out_dir(&args.out, session.name(), "chart");
    let ev = Evaluator::new(&mut session, &x0, kind, &args.point.settings())?;
    let bar = ProgressBar::new(xr.count * yr.count, "chart", args.out.quiet);
    let cb = bar.callback();
    let ch = stability_chart(&ev, &params, (&xn, &xr), (&yn, &yr), Some(&cb))?;
    bar.finish_and_clear();
    prepare_parent(&path)?;
    let out = OutputDir::create(&path, args.out.force)?;
    ch.write(&out, "chart")?;
    let done = out.finish()?;
    eprintln!("stable cells: {:.2} %", 100.0 * ch.stable_fraction());
    println!("{}", done.display());
    Ok(())
}
