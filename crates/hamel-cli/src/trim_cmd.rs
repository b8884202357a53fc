//! `hamel trim MODEL --free NAME,... [--target NAME',...] [--json]`: an equilibrium with chosen
//! unknowns (states, inputs, parameters), then the state-space matrices `A = ∂x'/∂x` and
//! `B = ∂x'/∂w` at the trimmed point. JSON: `{"trim": {"unknowns": {…}, "units": {…},
//! "residuals": {…}, "state": {…}, "iterations": n}, "state_space": {"state_names", "input_names",
//! "A", "B", …}}`.
//!
//! `hamel linearize MODEL [--initial …] [--json]`: `A` and `B` at the given state.

use crate::model_args::{out_dir, prepare_parent, ModelArgs, OutArgs};
use clap::Args;
use hamel::analysis::linearize::linearize;
use hamel::analysis::trim::{trim, TrimSettings};
use hamel::results::OutputDir;
use std::error::Error;

#[derive(Args, Debug)]
pub struct TrimArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub settings: TrimSettings,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub out: OutArgs,
}

pub fn run_trim(args: TrimArgs) -> Result<(), Box<dyn Error>> {
    let (session, x0) = args.model.load()?;
    let rep = trim(&session, &x0, &session.params, &args.settings)?;
    let ss = linearize(&session, &rep.state, &rep.parameters)?;
    if args.out.out.is_some() {
        let path = out_dir(&args.out, session.name(), "trim");
        prepare_parent(&path)?;
        let out = OutputDir::create(&path, args.out.force)?;
        out.write_json("trim.json", &rep.json())?;
        ss.write(&out, "state-space")?;
        out.finish()?;
    }
    if args.json {
        let j = serde_json::json!({"trim": rep.json(), "state_space": ss.json()});
        println!("{}", serde_json::to_string(&j)?);
    } else {
        print!("{}", rep.text());
        println!();
        print!("{}", ss.text());
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub out: OutArgs,
}

pub fn run_linearize(args: LinearizeArgs) -> Result<(), Box<dyn Error>> {
    let (session, x0) = args.model.load()?;
    let ss = linearize(&session, &x0, &session.params)?;
    if ss.residual > 1e-8 * x0.iter().fold(1.0f64, |m, v| m.max(v.abs())) {
        eprintln!(
            "warning: the state is not an equilibrium (max |x'| = {:e}); trim first (`hamel trim`)",
            ss.residual
        );
    }
    if args.out.out.is_some() {
        let path = out_dir(&args.out, session.name(), "linearize");
        prepare_parent(&path)?;
        let out = OutputDir::create(&path, args.out.force)?;
        ss.write(&out, "state-space")?;
        out.finish()?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&ss.json())?);
    } else {
        print!("{}", ss.text());
    }
    Ok(())
}
