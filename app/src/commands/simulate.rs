//! `walker simulate`: the per-step table, `--json` (the run report), `--csv` (every sample).

use crate::args::RunArgs;
use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use walker_sim::files;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write every sample (1 kHz) to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

pub fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let run = walker_sim::run::run(&a.run.scenario()?)?;
    if let Some(path) = &a.csv {
        files::write_atomic("--csv", path, run.samples_csv().as_bytes())?;
    }
    let report = run.report();
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        write!(out, "{report}")?;
    }
    if run.trajectory.samples.is_empty() {
        bail!("the simulation produced no samples");
    }
    Ok(())
}
