//! One run of a sweep, as one row: its index, its axis values, and its run report flattened.

use super::spec::{SweepSpec, Value};
use crate::Result;
use walker_physics::Outcome;

/// One finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Its position in the unsharded order.
    pub run: u64,
    pub point: Vec<Value>,
    pub walked: bool,
    pub steps_completed: u32,
    pub fall_step: Option<u32>,
    pub fall_time_s: Option<f64>,
    pub fall_reason: Option<&'static str>,
    pub peak_torque_nm: [f64; 4],
    pub peak_power_w: [f64; 4],
    /// Distance over time of the completed steps (m/s); `None` before the first impact.
    pub mean_speed_mps: Option<f64>,
    /// Positive motor work per metre walked (J/m); `None` before the first impact.
    pub energy_per_m_j: Option<f64>,
    pub fallback_ticks: u64,
}

/// Runs point `run` of `spec` (its samples streamed and dropped: memory stays flat).
pub fn run(spec: &SweepSpec, run: u64) -> Result<Row> {
    let point = spec.point(run);
    let scenario = spec.scenario(&point);
    if let Some(model) = crate::feet::footed_robot(scenario.params.as_deref())? {
        return feet_row(run, point, &model, &scenario);
    }
    let done = crate::run::run_untimed(&scenario)?;
    let s = &done.summary;
    let (distance, time) = s.steps.iter().fold((0.0, 0.0), |(d, t), st| {
        (d + st.length_m, t + st.duration_s)
    });
    Ok(row_of(
        run,
        point,
        done.outcome,
        Stats {
            steps: s.steps.len() as u32,
            distance,
            time,
            peak_torque: s.peak_abs_torque_nm,
            peak_power: s.peak_power_w,
            work: s.motor_work_j,
            fallback_ticks: s.fallback_ticks as u64,
        },
    ))
}

/// What a row takes from a finished run, whichever the robot.
struct Stats {
    /// The completed steps, their total length (m) and duration (s).
    steps: u32,
    distance: f64,
    time: f64,
    peak_torque: [f64; 4],
    peak_power: [f64; 4],
    /// Positive motor work, J.
    work: f64,
    fallback_ticks: u64,
}

fn row_of(run: u64, point: Vec<Value>, outcome: Outcome, s: Stats) -> Row {
    let walked_some = s.steps > 0 && s.distance > 0.0;
    let (walked, fall) = match outcome {
        Outcome::Walked { .. } => (true, None),
        Outcome::Fell { step, time, reason } => (false, Some((step as u32, time, reason.as_str()))),
    };
    Row {
        run,
        point,
        walked,
        steps_completed: s.steps,
        fall_step: fall.map(|f| f.0),
        fall_time_s: fall.map(|f| f.1),
        fall_reason: fall.map(|f| f.2),
        peak_torque_nm: s.peak_torque,
        peak_power_w: s.peak_power,
        mean_speed_mps: walked_some.then(|| s.distance / s.time),
        energy_per_m_j: walked_some.then(|| s.work / s.distance),
        fallback_ticks: s.fallback_ticks,
    }
}

/// A run of a robot with feet: its own gait (the scenario's if it is a gait with feet for this
/// robot, else the robot's shipped one; a gait file that is neither RABBIT's nor a usable gait
/// with feet is an error) under its own controller, with the scenario's pushes
/// and steps; the peaks are of the hips and knees (its first four coordinates, as RABBIT's
/// `q1..q4`), the work of all six joints.
fn feet_row(
    run: u64,
    point: Vec<Value>,
    model: &walker_physics::feet::Feet,
    scenario: &walker_control::Scenario,
) -> Result<Row> {
    let gait = match scenario.gait.as_deref() {
        Some(path) => match walker_control::feet::FeetGait::load(path) {
            Ok(g) if g.robot == model.name => crate::feet::load_gait(model, Some(path))?,
            Ok(_) => crate::feet::load_gait(model, None)?,
            // RABBIT's gait (the base's, for the point-foot runs of the sweep): the robot's own.
            Err(_) if walker_control::gait::Gait::load(path).is_ok() => {
                crate::feet::load_gait(model, None)?
            }
            Err(e) => return Err(crate::Error::Input(e.to_string())),
        },
        None => crate::feet::load_gait(model, None)?,
    };
    let done = crate::feet::run_pushed(model, &gait, scenario.steps, 1.0, &scenario.push)?;
    let effort = crate::feet::effort(&done.samples);
    let r = &done.report;
    Ok(row_of(
        run,
        point,
        done.outcome,
        Stats {
            steps: r.step_times.len() as u32,
            distance: r.step_lengths.iter().sum(),
            time: r.step_times.iter().sum(),
            peak_torque: effort.peak_torque,
            peak_power: effort.peak_power,
            work: effort.motor_work,
            fallback_ticks: 0,
        },
    ))
}
