//! `hamel simulate MODEL --t-end T [--out DIR] [--json]`: time history of the nonlinear
//! equations; CSV of the states (and constraint forces of prescribed coordinates), PNG and SVG
//! plots; `--json` prints `{"t": t_end, "state": {"r": …, "r'": …}}`.

use crate::model_args::{out_dir, prepare_parent, ModelArgs, OutArgs};
use clap::Args;
use hamel::analysis::simulate::{simulate, OdeMethod, SimulateOptions};
use hamel::results::OutputDir;
use std::error::Error;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// End time (s).
    #[arg(long)]
    pub t_end: f64,
    /// Integrator: dop853 (default), dopri5, radau5 (stiff).
    #[arg(long, default_value = "dop853")]
    pub integrator: String,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-9)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-12)]
    pub atol: f64,
    /// Output samples (equally spaced; taken from the dense output).
    #[arg(long, default_value_t = 2001)]
    pub samples: usize,
    /// Print the final state as JSON (files are written only with --out).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub out: OutArgs,
}

pub fn run(args: SimulateArgs) -> Result<(), Box<dyn Error>> {
    let (session, x0) = args.model.load()?;
    let method = OdeMethod::from_name(&args.integrator).ok_or_else(|| {
        format!(
            "--integrator `{}`: expected dop853, dopri5 or radau5",
            args.integrator
        )
    })?;
    let opts = SimulateOptions {
        method,
        rtol: args.rtol,
        atol: args.atol,
        samples: args.samples,
        ..SimulateOptions::until(args.t_end)
    };
    let sim = simulate(&session, &x0, &session.params, &opts)?;
    if !args.json || args.out.out.is_some() {
        let path = out_dir(&args.out, session.name(), "simulate");
        prepare_parent(&path)?;
        let out = OutputDir::create(&path, args.out.force)?;
        sim.write(&out, "simulate")?;
        let done = out.finish()?;
        if !args.json {
            println!("{}", done.display());
        }
    }
    if args.json {
        println!("{}", serde_json::to_string(&sim.final_json())?);
    }
    Ok(())
}
