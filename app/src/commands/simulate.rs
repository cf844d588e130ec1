//! `walker simulate`: the per-step table, `--json` (the run report), `--csv` (every sample,
//! streamed: memory does not grow with the run; `-` is stdout).

use crate::args::RunArgs;
use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use walker_sim::files::{self, Output};
use walker_sim::run::{CSV_HEADER, csv_row};

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write every sample (1 kHz) to this CSV file, or to stdout with `-` (the table then
    /// goes to stderr). The file is replaced only when the run has ended.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

pub fn simulate(a: &SimulateArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    if a.run
        .gait
        .as_deref()
        .is_some_and(walker_sim::running::is_running_gait)
    {
        return simulate_running(a, out);
    }
    if let Some(model) = walker_sim::feet::footed_robot(a.run.params.as_deref())? {
        let scenario = a
            .run
            .scenario
            .is_some()
            .then(|| a.run.scenario())
            .transpose()?;
        return simulate_feet(a, &model, scenario.as_ref(), out);
    }
    let scenario = a.run.scenario()?;
    if walker_sim::running::is_running_scenario(&scenario) {
        return simulate_running(a, out);
    }
    // A scenario whose robot has feet (`robot = "feet7"`).
    if let Some(model) = walker_sim::feet::footed_robot(scenario.params.as_deref())? {
        return simulate_feet(a, &model, Some(&scenario), out);
    }
    let to_stdout = a.csv.as_deref().is_some_and(|p| p.as_os_str() == "-");
    if to_stdout && a.json {
        bail!("--csv - and --json would both write to stdout; give --csv a file name");
    }
    let mut file = match &a.csv {
        Some(path) if !to_stdout => {
            files::check_writable("--csv", path)?;
            Some(Output::create("--csv", path)?)
        }
        _ => None,
    };
    let mut csv: Option<&mut dyn Write> = match (&mut file, to_stdout) {
        (Some(f), _) => Some(f),
        (None, true) => Some(&mut *out),
        (None, false) => None,
    };
    if let Some(w) = csv.as_mut() {
        w.write_all(CSV_HEADER.as_bytes())?;
    }
    let mut row = String::new();
    let run = walker_sim::run::run_streaming(&scenario, &mut |s| match csv.as_mut() {
        Some(w) => {
            row.clear();
            csv_row(s, &mut row);
            w.write_all(row.as_bytes())
        }
        None => Ok(()),
    })?;
    if run.summary.samples == 0 {
        bail!(
            "the run diverged before its first tick: the post-impact state of the gait's x_minus \
             is not finite with these parameters (nothing written)"
        );
    }
    if let Some(f) = file {
        f.commit()?;
    }
    let report = run.report();
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else if to_stdout {
        write!(err, "{report}")?;
    } else {
        write!(out, "{report}")?;
    }
    Ok(())
}

/// A walker with feet (book ch. 10): its gait (`--gait`, the scenario's, or the robot's
/// shipped one) from its orbit, `--steps` steps (the scenario's, or 10), the pushes of the
/// scenario and of `--push`, the step table or `--json`. A scenario with a field the walker
/// with feet does not run is refused naming it.
fn simulate_feet(
    a: &SimulateArgs,
    model: &walker_sim::physics::feet::Feet,
    scenario: Option<&walker_sim::control::Scenario>,
    out: &mut dyn Write,
) -> Result<()> {
    let mut unused = a.run.point_foot_flags();
    if scenario.is_some() {
        unused.retain(|f| *f != "--scenario");
    }
    if a.csv.is_some() {
        unused.push("--csv");
    }
    if !unused.is_empty() {
        bail!(
            "{} not yet for a robot with feet (robot `{}`: --gait, --steps, --push, --push-step \
             and --json are)",
            unused.join(", "),
            model.name
        );
    }
    if a.run.push_step_without_push() {
        bail!("--push-step needs --push");
    }
    // The flags (--gait, --steps, --push) are in the scenario already (`RunArgs::scenario`).
    let run = match scenario {
        Some(s) => {
            let origin = a
                .run
                .scenario
                .as_deref()
                .map_or("the scenario".into(), |p| p.display().to_string());
            walker_sim::feet::run_scenario(model, s, &origin)?
        }
        None => {
            let steps = a.run.steps.unwrap_or(10);
            if steps == 0 || steps > 1000 {
                bail!("--steps must be in 1..=1000 for a robot with feet (got {steps})");
            }
            let gait = walker_sim::feet::load_gait(model, a.run.gait.as_deref())?;
            let pushes = a.run.push_flags();
            walker_sim::feet::check_pushes(&pushes, "--push")?;
            walker_sim::feet::run_pushed(model, &gait, steps, 1.0, &pushes)?
        }
    };
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&run.report)?)?;
    } else {
        write!(out, "{}", run.report)?;
    }
    Ok(())
}

/// A running gait (book ch. 9): `--steps` strides (10) from the orbit's take-off, friction
/// enforced (μ 0.6), the pushes of the scenario and of `--push` (during stride
/// `--push-step`), the stride table or `--json`.
fn simulate_running(a: &SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let mut unused = a.run.point_foot_flags();
    unused.retain(|f| *f != "--enforce-friction" && *f != "--scenario");
    if a.csv.is_some() {
        unused.push("--csv");
    }
    if !unused.is_empty() {
        bail!(
            "{} not yet for a running gait (--gait, --scenario, --steps, --push, --push-step \
             and --json are)",
            unused.join(", ")
        );
    }
    if a.run.push_step_without_push() {
        bail!("--push-step needs --push");
    }
    let mut scenario = a.run.scenario()?;
    if a.run.scenario.is_none() {
        scenario.steps = a.run.steps.unwrap_or(10);
    }
    let origin = a
        .run
        .scenario
        .as_deref()
        .map_or("the command line".into(), |p| p.display().to_string());
    let run = walker_sim::running::run_scenario(&scenario, &origin)?;
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&run.report)?)?;
    } else {
        write!(out, "{}", run.report)?;
    }
    Ok(())
}
