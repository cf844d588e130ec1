//! Running a scenario: the trajectory, the outcome, and the run report `walker simulate`
//! prints (`--json`), its per-step table and its CSV of samples.

use crate::error::{Error, Result};
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt::{self, Write as _};
use walker_control::{Scenario, Session, Timing};
use walker_physics::{Outcome, Sample, StepStats, Summary, Trajectory};

/// One finished run.
#[derive(Debug, Clone)]
pub struct Run {
    pub scenario: Scenario,
    /// Every sample and impact ([`run`]); without the samples when they were streamed
    /// ([`run_streaming`]).
    pub trajectory: Trajectory,
    /// What the report is made of.
    pub summary: Summary,
    pub outcome: Outcome,
    /// `(median, p99)` wall-clock time of the controller per 1 kHz tick, µs: the one
    /// measurement of a run that is not deterministic.
    pub controller_tick_us: Option<(f64, f64)>,
}

/// Builds and runs `scenario` (validated first: a bad value is an error naming it), keeping
/// every sample.
pub fn run(scenario: &Scenario) -> Result<Run> {
    run_with(scenario, true, Timing::EveryTick, &mut |_| Ok(()))
}

/// [`run`] in memory bounded by the number of steps, not of samples: each sample goes to
/// `sink` (a CSV writer, say) as it is made and is then dropped. A sink error ends the run
/// with that error.
pub fn run_streaming(
    scenario: &Scenario,
    sink: &mut dyn FnMut(&Sample) -> std::io::Result<()>,
) -> Result<Run> {
    run_with(scenario, false, Timing::EveryTick, sink)
}

/// The summary and outcome of `scenario`, streaming its samples away and never reading the
/// clock (`controller_tick_us` is `None`): one run of a sweep.
pub fn run_untimed(scenario: &Scenario) -> Result<Run> {
    run_with(scenario, false, Timing::Off, &mut |_| Ok(()))
}

fn run_with(
    scenario: &Scenario,
    keep_samples: bool,
    timing: Timing,
    sink: &mut dyn FnMut(&Sample) -> std::io::Result<()>,
) -> Result<Run> {
    let mut session = Session::new(scenario, timing)?;
    let mut summary = Summary::default();
    let (mut seen, mut impacts) = (0, 0);
    let outcome = loop {
        let ended = session.tick();
        let trajectory = &mut session.sim.trajectory;
        for s in &trajectory.samples[seen..] {
            summary.sample(s);
            sink(s).map_err(Error::Sink)?;
        }
        for imp in &trajectory.impacts[impacts..] {
            summary.impact(imp);
        }
        impacts = trajectory.impacts.len();
        if keep_samples {
            seen = trajectory.samples.len();
        } else {
            trajectory.samples.clear();
        }
        if let Some(outcome) = ended {
            break outcome;
        }
    };
    Ok(Run {
        scenario: scenario.clone(),
        controller_tick_us: session.controller.median_p99_us(),
        trajectory: session.sim.trajectory,
        summary,
        outcome,
    })
}

impl Run {
    pub fn report(&self) -> RunReport {
        RunReport::new(
            &self.scenario,
            &self.summary,
            &self.outcome,
            self.controller_tick_us,
        )
    }

    /// Every sample as CSV, one row per control tick (empty but for the header when the
    /// samples were streamed).
    pub fn samples_csv(&self) -> String {
        let mut out = String::from(CSV_HEADER);
        for s in &self.trajectory.samples {
            csv_row(s, &mut out);
        }
        out
    }
}

/// How a run fell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FallReport {
    pub step: usize,
    pub time: f64,
    pub reason: &'static str,
}

/// Median and 99th percentile of a wall-clock time, µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TickTimes {
    pub median: f64,
    pub p99: f64,
}

/// The run report (`walker simulate --json`). Its `Display` is the per-step table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    pub schema_version: u32,
    /// `walked` or `fell`.
    pub outcome: &'static str,
    pub steps_completed: usize,
    pub fall: Option<FallReport>,
    pub controller: String,
    /// Wall-clock time of the controller per 1 kHz tick: the one field that is not
    /// deterministic.
    pub controller_tick_us: Option<TickTimes>,
    /// Ticks on which a predictive controller's QP failed and clamped computed torque stood in.
    pub fallback_ticks: usize,
    /// max |u_i q'_i| (W) per joint over the run.
    pub peak_power_w: [f64; 4],
    /// max |u_i| (N m) per joint over the run.
    pub peak_abs_torque_nm: [f64; 4],
    pub scenario: Scenario,
    pub steps: Vec<StepStats>,
    /// The outcome as a sentence (the table's last line).
    #[serde(skip)]
    pub summary: String,
}

impl RunReport {
    pub fn new(
        scenario: &Scenario,
        summary: &Summary,
        outcome: &Outcome,
        controller_tick_us: Option<(f64, f64)>,
    ) -> RunReport {
        RunReport {
            schema_version: SCHEMA_VERSION,
            outcome: if outcome.walked() { "walked" } else { "fell" },
            steps_completed: summary.steps.len(),
            fall: match *outcome {
                Outcome::Walked { .. } => None,
                Outcome::Fell { step, time, reason } => Some(FallReport {
                    step,
                    time,
                    reason: reason.as_str(),
                }),
            },
            controller: scenario.controller.clone(),
            controller_tick_us: controller_tick_us.map(|(median, p99)| TickTimes { median, p99 }),
            fallback_ticks: summary.fallback_ticks,
            peak_power_w: summary.peak_power_w,
            peak_abs_torque_nm: summary.peak_abs_torque_nm,
            scenario: scenario.clone(),
            steps: summary.steps.clone(),
            summary: outcome.to_string(),
        }
    }
}

impl fmt::Display for RunReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            out,
            "{:>4} {:>8} {:>8} {:>8} | {:>31} | {:>31}",
            "step",
            "time s",
            "length m",
            "speed",
            "peak |u| N·m  (q1 q2 q3 q4)",
            "peak |power| W (q1 q2 q3 q4)"
        )?;
        for s in &self.steps {
            let u = s.peak_abs_torque_nm;
            let p = s.peak_power_w;
            writeln!(
                out,
                "{:>4} {:>8.4} {:>8.4} {:>8.4} | {:>7.1} {:>7.1} {:>7.1} {:>7.1} | {:>7.1} {:>7.1} {:>7.1} {:>7.1}",
                s.index,
                s.duration_s,
                s.length_m,
                s.speed_mps,
                u[0],
                u[1],
                u[2],
                u[3],
                p[0],
                p[1],
                p[2],
                p[3]
            )?;
        }
        writeln!(out, "outcome: {}", self.summary)
    }
}

/// The columns of the samples' CSV (`--csv`). `push_x, push_y` are every external force's
/// sum; `push_hip_x, push_hip_y` the part of it at the hip (the rest acts at the torso's
/// centre of mass). New columns come last, so a reader by position keeps working.
pub const CSV_HEADER: &str = "t,step,stance_leg,stance_foot_x,q1,q2,q3,q4,q5,dq1,dq2,dq3,dq4,dq5,u1,u2,u3,u4,grf_t,grf_n,push_x,push_y,push_hip_x,push_hip_y\n";

/// Appends one sample's CSV row to `out`.
pub fn csv_row(s: &Sample, out: &mut String) {
    let _ = write!(
        out,
        "{},{},{},{}",
        s.t,
        s.step,
        s.stance_leg.number(),
        s.stance_foot_x
    );
    for v in s.state.q.iter().chain(s.state.dq.iter()).chain(s.u.iter()) {
        let _ = write!(out, ",{v}");
    }
    let _ = writeln!(
        out,
        ",{},{},{},{},{},{}",
        s.grf.tangential, s.grf.normal, s.push.x, s.push.y, s.push_hip.x, s.push_hip.y
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library runs what `walker simulate` runs: the default scenario walks its steps,
    /// and the report says so in every form.
    #[test]
    fn a_run_reports_its_steps_in_json_and_as_a_table() {
        let scenario = Scenario {
            steps: 2,
            ..Scenario::default()
        };
        let run = run(&scenario).unwrap();
        let report = run.report();
        assert_eq!(report.schema_version, SCHEMA_VERSION);
        assert_eq!((report.outcome, report.steps_completed), ("walked", 2));
        assert!(report.fall.is_none());
        assert_eq!(report.steps.len(), 2);
        // Thesis gait under ctpd: 0.4 m steps of about half a second (Fig. 3.2).
        assert!(
            (report.steps[1].length_m - 0.404).abs() < 0.01,
            "{:?}",
            report.steps[1]
        );
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["steps"][1]["index"], 1);
        assert_eq!(json["scenario"]["steps"], 2);
        assert!(
            json.get("summary").is_none(),
            "text-only fields stay out of the JSON"
        );
        let table = report.to_string();
        assert_eq!(table.lines().count(), 1 + 2 + 1, "{table}");
        assert!(table.ends_with("outcome: walked 2 steps\n"), "{table}");
        let csv = run.samples_csv();
        assert_eq!(csv.lines().count(), 1 + run.trajectory.samples.len());
    }

    /// Thesis §3.7: saturated ctpd cannot finish the first step after a −0.4 rad/s torso-rate
    /// error; the report names the fall.
    #[test]
    fn a_fall_is_reported_with_its_step_time_and_reason() {
        let scenario = Scenario {
            controller: "ctpd-sat".into(),
            dq5dot: -0.4,
            ..Scenario::default()
        };
        let report = run(&scenario).unwrap().report();
        assert_eq!(report.outcome, "fell");
        let fall = report.fall.unwrap();
        assert_eq!((fall.step, fall.reason), (0, "scuff"));
        assert!((fall.time - 0.131).abs() < 0.002, "{fall:?}");
    }

    #[test]
    fn a_bad_scenario_is_an_error_naming_the_field() {
        let scenario = Scenario {
            noise_percent: f64::NAN,
            ..Scenario::default()
        };
        let e = run(&scenario).unwrap_err().to_string();
        assert!(e.contains("noise_percent"), "{e}");
    }
}
