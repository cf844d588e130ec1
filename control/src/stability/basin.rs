//! Basin of attraction over initial torso errors (thesis 6.1, Fig. 6.1): offsets of q5 and
//! q5' are added to the gait's pre-impact state x- and the closed loop runs until it falls or
//! completes the step cap (6 in the thesis: the "six-step failure analysis"). Cells run in
//! parallel.

use crate::scenario::{Scenario, ScenarioError, Session, Timing};
use rayon::prelude::*;
use walker_physics::{FallReason, Outcome};

/// The sweep: grid points are the centres of `nx x ny` cells spanning the ranges inclusively.
#[derive(Debug, Clone, PartialEq)]
pub struct BasinSpec {
    pub q5_range: (f64, f64),
    pub dq5dot_range: (f64, f64),
    pub nx: usize,
    pub ny: usize,
    pub steps: usize,
}

/// One run of the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub dq5: f64,
    pub dq5dot: f64,
    /// Steps completed before the fall (or the cap).
    pub steps: u32,
    pub fall: Option<FallReason>,
}

/// The result: `cells[row][col]`, rows along q5' (row 0 = lowest), columns along q5.
#[derive(Debug, Clone, PartialEq)]
pub struct Basin {
    pub spec: BasinSpec,
    pub cells: Vec<Vec<Cell>>,
}

impl BasinSpec {
    /// The thesis' sweep (§6.1, Fig. 6.1): q5 offsets in [−0.2, 0.2] rad, q5' offsets in
    /// [−1.5, 1.5] rad/s, six steps, on an `nx x ny` grid.
    pub fn thesis(nx: usize, ny: usize) -> BasinSpec {
        BasinSpec {
            q5_range: (-0.2, 0.2),
            dq5dot_range: (-1.5, 1.5),
            nx,
            ny,
            steps: 6,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        for (name, (a, b)) in [
            ("--q5-range", self.q5_range),
            ("--dq5dot-range", self.dq5dot_range),
        ] {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(format!(
                    "{name} must be two finite numbers a,b with a < b (got {a},{b})"
                ));
            }
        }
        if self.nx < 2 || self.ny < 2 || self.nx > 1000 || self.ny > 1000 {
            return Err(format!(
                "--grid must be between 2x2 and 1000x1000 (got {}x{})",
                self.nx, self.ny
            ));
        }
        if !(1..=1000).contains(&self.steps) {
            return Err(format!(
                "--steps must be between 1 and 1000 (got {})",
                self.steps
            ));
        }
        Ok(())
    }

    fn at(range: (f64, f64), n: usize, i: usize) -> f64 {
        range.0 + (range.1 - range.0) * i as f64 / (n - 1) as f64
    }
}

impl Basin {
    /// Runs the sweep on `base` (its controller, gait, plant error and disturbances; its own
    /// offsets are replaced). `progress` is called once per finished cell.
    pub fn compute(
        base: &Scenario,
        spec: &BasinSpec,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Basin, ScenarioError> {
        spec.validate().map_err(|m| ScenarioError::Value {
            field: "basin",
            expected: "a valid sweep",
            value: m,
        })?;
        // Fail early on a bad scenario (unknown controller, unreadable gait).
        Session::new(base, Timing::Latest)?;
        let gait = base.load_gait()?;
        let cells: Vec<Cell> = (0..spec.nx * spec.ny)
            .into_par_iter()
            .map(|idx| {
                let (row, col) = (idx / spec.nx, idx % spec.nx);
                let dq5 = BasinSpec::at(spec.q5_range, spec.nx, col);
                let dq5dot = BasinSpec::at(spec.dq5dot_range, spec.ny, row);
                let scenario = Scenario {
                    dq5: base.dq5 + dq5,
                    dq5dot: base.dq5dot + dq5dot,
                    steps: spec.steps,
                    // A cell walks `steps` steps: a base's `duration` (every saved recording
                    // has one) would end it early and count it as walked.
                    duration: None,
                    ..base.clone()
                };
                let cell = match Session::with_gait(&scenario, gait.clone(), Timing::Off) {
                    Ok(session) => {
                        let (traj, outcome) = session.run();
                        Cell {
                            dq5,
                            dq5dot,
                            steps: traj.impacts.len() as u32,
                            fall: match outcome {
                                Outcome::Fell { reason, .. } => Some(reason),
                                Outcome::Walked { .. } => None,
                            },
                        }
                    }
                    Err(_) => Cell {
                        dq5,
                        dq5dot,
                        steps: 0,
                        fall: Some(FallReason::Diverged),
                    },
                };
                progress();
                cell
            })
            .collect();
        Ok(Basin {
            spec: spec.clone(),
            cells: cells.chunks(spec.nx).map(|r| r.to_vec()).collect(),
        })
    }

    /// Fraction of the grid that completed every step.
    pub fn fraction_walked(&self) -> f64 {
        let total = (self.spec.nx * self.spec.ny) as f64;
        let walked = self
            .cells
            .iter()
            .flatten()
            .filter(|c| c.fall.is_none())
            .count();
        walked as f64 / total
    }

    /// Steps per cell, rows along q5'.
    pub fn steps_grid(&self) -> Vec<Vec<u32>> {
        self.cells
            .iter()
            .map(|r| r.iter().map(|c| c.steps).collect())
            .collect()
    }
}
