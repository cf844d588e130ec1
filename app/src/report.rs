//! What `walker simulate` prints: the per-step table, the JSON summary, the CSV of samples.

use serde_json::{Value, json};
use std::fmt::Write as _;
use walker_physics::{Outcome, StepStats, Trajectory};

/// The `--json` summary of a run.
pub fn summary_json(
    scenario: &walker_control::Scenario,
    traj: &Trajectory,
    outcome: &Outcome,
    controller_tick_us: Option<(f64, f64)>,
) -> Value {
    let steps: Vec<Value> = traj.steps().iter().map(step_json).collect();
    let fall = match outcome {
        Outcome::Walked { .. } => Value::Null,
        Outcome::Fell { step, time, reason } => {
            json!({ "step": step, "time": time, "reason": reason.as_str() })
        }
    };
    json!({
        "outcome": if outcome.walked() { "walked" } else { "fell" },
        "steps_completed": traj.impacts.len(),
        "fall": fall,
        "controller": scenario.controller,
        // Wall-clock time of the controller per 1 kHz tick: the one field that is not
        // deterministic.
        "controller_tick_us": controller_tick_us.map(|(median, p99)| json!({ "median": median, "p99": p99 })),
        "fallback_ticks": traj.fallback_ticks(),
        "peak_power_w": traj.peak_power_w(0..usize::MAX),
        "peak_abs_torque_nm": peak_abs_torque(traj),
        "scenario": scenario,
        "steps": steps,
    })
}

/// max |u_i| (N m) per joint over the run.
fn peak_abs_torque(traj: &Trajectory) -> [f64; 4] {
    let mut peak = [0.0f64; 4];
    for s in &traj.samples {
        for (m, u) in peak.iter_mut().zip(s.u.iter()) {
            *m = m.max(u.abs());
        }
    }
    peak
}

fn step_json(s: &StepStats) -> Value {
    json!({
        "index": s.index,
        "duration_s": s.duration_s,
        "length_m": s.length_m,
        "speed_mps": s.speed_mps,
        "peak_abs_torque_nm": s.peak_abs_torque_nm,
        "peak_power_w": s.peak_power_w,
    })
}

/// The human-readable per-step table.
pub fn step_table(traj: &Trajectory, outcome: &Outcome) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:>4} {:>8} {:>8} {:>8} | {:>31} | {:>31}",
        "step",
        "time s",
        "length m",
        "speed",
        "peak |u| N·m  (q1 q2 q3 q4)",
        "peak |power| W (q1 q2 q3 q4)"
    );
    for s in traj.steps() {
        let u = s.peak_abs_torque_nm;
        let p = s.peak_power_w;
        let _ = writeln!(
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
        );
    }
    let _ = writeln!(out, "outcome: {outcome}");
    out
}

/// Every sample as CSV (one row per control tick).
pub fn samples_csv(traj: &Trajectory) -> String {
    let mut out = String::from(
        "t,step,stance_leg,stance_foot_x,q1,q2,q3,q4,q5,dq1,dq2,dq3,dq4,dq5,u1,u2,u3,u4,grf_t,grf_n,push_x,push_y\n",
    );
    for s in &traj.samples {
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
            ",{},{},{},{}",
            s.grf.tangential, s.grf.normal, s.push.x, s.push.y
        );
    }
    out
}
