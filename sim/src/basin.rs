//! The basin of attraction over torso offsets of the initial state (thesis 6.1, Fig. 6.1) as
//! a report, a CSV of every cell and a heatmap (`walker basin`, the window's **basin**).

use crate::chart::analyses as figures;
use crate::error::{Error, Result};
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use std::fmt::Write as _;
use walker_control::Scenario;
use walker_control::stability::basin::{Basin, BasinSpec};

/// Sweeps `spec` around `scenario` (its controller, gait, plant error and disturbances; its
/// own offsets are added to the swept ones). `progress` is called once per finished cell,
/// from the worker threads.
pub fn basin(
    scenario: &Scenario,
    spec: &BasinSpec,
    progress: &(dyn Fn() + Sync),
) -> Result<(Basin, BasinReport)> {
    spec.validate().map_err(Error::Input)?;
    scenario.validate()?;
    let started = std::time::Instant::now();
    let basin = Basin::compute(scenario, spec, progress)?;
    let report = BasinReport {
        schema_version: SCHEMA_VERSION,
        controller: scenario.controller.clone(),
        grid: [spec.nx, spec.ny],
        q5_range: [spec.q5_range.0, spec.q5_range.1],
        dq5dot_range: [spec.dq5dot_range.0, spec.dq5dot_range.1],
        steps: spec.steps,
        fraction_walked: basin.fraction_walked(),
        seconds: started.elapsed().as_secs_f64(),
        cells: basin.steps_grid(),
    };
    Ok((basin, report))
}

/// Every cell: offsets, steps completed and the fall reason (empty when it walked).
pub fn cells_csv(basin: &Basin) -> String {
    let mut csv = String::from("q5_offset,dq5dot_offset,steps,fall\n");
    for c in basin.cells.iter().flatten() {
        let fall = c.fall.map_or("", |r| r.as_str());
        let _ = writeln!(csv, "{},{},{},{}", c.dq5, c.dq5dot, c.steps, fall);
    }
    csv
}

/// The heatmap of steps before the fall, as PNG bytes.
pub fn figure_png(basin: &Basin, controller: &str) -> Result<Vec<u8>> {
    Ok(figures::basin(basin, controller, 900, 700)?)
}

/// `walker basin --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BasinReport {
    pub schema_version: u32,
    pub controller: String,
    /// Grid points along q5, along q5'.
    pub grid: [usize; 2],
    pub q5_range: [f64; 2],
    pub dq5dot_range: [f64; 2],
    /// Steps after which a run counts as walking.
    pub steps: usize,
    pub fraction_walked: f64,
    /// Wall-clock time of the sweep (not deterministic).
    pub seconds: f64,
    /// Steps completed per cell, `cells[row][col]`, rows along q5' (row 0 lowest).
    pub cells: Vec<Vec<u32>>,
}

impl fmt::Display for BasinReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            out,
            "basin of `{}` over q5 in [{}, {}] rad x q5' in [{}, {}] rad/s ({}x{}, {} steps): {:.1} % walk; {:.1} s",
            self.controller,
            self.q5_range[0],
            self.q5_range[1],
            self.dq5dot_range[0],
            self.dq5dot_range[1],
            self.grid[0],
            self.grid[1],
            self.steps,
            100.0 * self.fraction_walked,
            self.seconds
        )
    }
}
