//! `hamel run CASE.toml [--out DIR] [--force]`: run every analysis of a case file into one
//! output folder (default `hamel-out/NAME`), then print a summary table; the folder's path is
//! the last line of standard output.

use crate::model_args::prepare_parent;
use clap::Args;
use hamel::case::Case;
use hamel::progress::ProgressBar;
use std::error::Error;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The case file.
    pub case: PathBuf,
    /// Output folder (default `hamel-out/<case name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output folder (only once the new results are complete).
    #[arg(long)]
    pub force: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: RunArgs) -> Result<(), Box<dyn Error>> {
    let case = Case::from_path(&args.case)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("hamel-out").join(case.case_name()));
    prepare_parent(&out)?;
    let quiet = args.quiet;
    let progress = move |name: &str| -> Option<Box<dyn Fn(usize, usize) + Sync>> {
        let bar = ProgressBar::new(0, name.to_string(), quiet);
        if !bar.is_visible() {
            return None;
        }
        let cb = bar.callback();
        Some(Box::new(cb))
    };
    let summary = case.run(&out, args.force, &progress)?;
    print!("{}", summary.table());
    println!("{}", summary.output.display());
    Ok(())
}
