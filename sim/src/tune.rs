//! The thesis' PD gain search (§3.6.1) on the Poincaré eigenvalues, as a report
//! (`walker tune-pd`).

use crate::error::{Error, Result, input_error};
use crate::inputs;
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use std::path::PathBuf;
use walker_control::controllers::ctpd::Gains;
use walker_control::stability::tune::{self, Sweep};
use walker_physics::Model;

/// Where the search starts and how it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneRequest {
    pub gait: Option<PathBuf>,
    /// Starting gains Kp = Kd = diag(s, s, s, s).
    pub start: f64,
    /// Increment tried on each gain.
    pub delta: f64,
    pub max_sweeps: usize,
}

impl Default for TuneRequest {
    fn default() -> Self {
        TuneRequest {
            gait: None,
            start: 20.0,
            delta: 10.0,
            max_sweeps: 30,
        }
    }
}

/// Runs the search; `on_sweep` sees each sweep's result as it is found.
pub fn tune_pd(r: &TuneRequest, on_sweep: &mut dyn FnMut(&TuneStep)) -> Result<TuneReport> {
    if !(r.start > 0.0 && r.start <= 1e4 && r.delta > 0.0 && r.delta <= 1e4) {
        input_error!(
            "--start and --delta must be numbers in (0, 10000] (got {} and {})",
            r.start,
            r.delta
        );
    }
    if !(1..=1000).contains(&r.max_sweeps) {
        input_error!(
            "--max-sweeps must be between 1 and 1000 (got {})",
            r.max_sweeps
        );
    }
    let gait = inputs::gait(r.gait.as_deref())?;
    let model = Model::rabbit();
    let mut index = 0;
    let path = tune::tune_pd(
        &model,
        &model,
        &gait,
        Gains::uniform(r.start, r.start),
        r.delta,
        r.max_sweeps,
        &mut |_, s| {
            on_sweep(&TuneStep::new(index, s));
            index += 1;
        },
    );
    let path: Vec<TuneStep> = path
        .iter()
        .enumerate()
        .map(|(i, s)| TuneStep::new(i, s))
        .collect();
    let best = path
        .iter()
        .min_by(|x, y| x.cost.total_cmp(&y.cost))
        .expect("the path holds the start")
        .clone();
    if !(best.cost.is_finite() && best.max_abs_eigenvalue.is_finite()) {
        return Err(Error::Analysis(format!(
            "the gain search found no gains with a fixed point of the stride map (best cost \
             {}, max |lambda| {}): start from other gains (--start) or another gait",
            best.cost, best.max_abs_eigenvalue
        )));
    }
    let thesis = Gains::thesis();
    let (cost, max_abs_eigenvalue) = tune::cost(&model, &model, &gait, &thesis);
    Ok(TuneReport {
        schema_version: SCHEMA_VERSION,
        kp: best.kp,
        kd: best.kd,
        cost: best.cost,
        max_abs_eigenvalue: best.max_abs_eigenvalue,
        path,
        thesis: TuneStep {
            sweep: 0,
            kp: thesis.kp.into(),
            kd: thesis.kd.into(),
            cost,
            max_abs_eigenvalue,
        },
    })
}

/// One sweep of the search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneStep {
    #[serde(skip)]
    pub sweep: usize,
    pub kp: [f64; 4],
    pub kd: [f64; 4],
    /// Σ (1 + |λ_i|)²; infinite when the closed loop has no fixed point.
    pub cost: f64,
    pub max_abs_eigenvalue: f64,
}

impl TuneStep {
    fn new(sweep: usize, s: &Sweep) -> TuneStep {
        TuneStep {
            sweep,
            kp: s.gains.kp.into(),
            kd: s.gains.kd.into(),
            cost: s.cost,
            max_abs_eigenvalue: s.max_abs_eigenvalue,
        }
    }

    /// `Kp = diag(..), Kd = diag(..)`.
    pub fn gains(&self) -> String {
        let (p, d) = (self.kp, self.kd);
        format!(
            "Kp = diag({:.0}, {:.0}, {:.0}, {:.0}), Kd = diag({:.0}, {:.0}, {:.0}, {:.0})",
            p[0], p[1], p[2], p[3], d[0], d[1], d[2], d[3]
        )
    }
}

impl fmt::Display for TuneStep {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            out,
            "sweep {:>2}: {}  cost {:.4}  max |lambda| {:.4}",
            self.sweep,
            self.gains(),
            self.cost,
            self.max_abs_eigenvalue
        )
    }
}

/// `walker tune-pd --json`: the path of sweeps and the best gains on it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneReport {
    pub schema_version: u32,
    pub path: Vec<TuneStep>,
    pub kp: [f64; 4],
    pub kd: [f64; 4],
    pub cost: f64,
    pub max_abs_eigenvalue: f64,
    /// The thesis' gains under the same cost, for comparison (text only).
    #[serde(skip)]
    pub thesis: TuneStep,
}

impl fmt::Display for TuneReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        for s in &self.path {
            writeln!(out, "{s}")?;
        }
        let best = TuneStep {
            sweep: 0,
            kp: self.kp,
            kd: self.kd,
            cost: self.cost,
            max_abs_eigenvalue: self.max_abs_eigenvalue,
        };
        writeln!(
            out,
            "result: {}  (cost {:.4}, max |lambda| {:.4})",
            best.gains(),
            self.cost,
            self.max_abs_eigenvalue
        )?;
        writeln!(
            out,
            "thesis:  {}  (cost {:.4}, max |lambda| {:.4})",
            self.thesis.gains(),
            self.thesis.cost,
            self.thesis.max_abs_eigenvalue
        )
    }
}
