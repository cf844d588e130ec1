//! `walker optimize`: HZD gait design (thesis 3.66) from the command line.

use crate::atomic;
use anyhow::{Context, Result, bail};
use clap::Args;
use serde_json::{Value, json};
use std::io::Write;
use std::path::PathBuf;
use walker_control::design::{
    COST_UNIT, Design, DesignOutcome, DesignSpec, Orbit, thesis_guess, variables_of,
};
use walker_control::mpc::{InnerInput, MpcOptions};
use walker_control::nlp::{SqpSettings, Status};
use walker_control::{Gait, Scenario};
use walker_physics::Outcome;
use walker_physics::{Model, Params};

#[derive(Args, Debug, Clone)]
pub struct OptimizeArgs {
    /// Average walking rate (3.58), m/s.
    #[arg(long, default_value_t = 0.8)]
    pub speed: f64,
    /// Step length (3.60), m; `free` leaves it to the optimiser.
    #[arg(long, default_value = "0.4")]
    pub step_length: String,
    /// Friction coefficient of the stance and impact cones (3.55).
    #[arg(long, default_value_t = 0.6)]
    pub mu: f64,
    /// Hip torque limit (3.65), N m.
    #[arg(long, default_value_t = 75.0)]
    pub hip_limit: f64,
    /// Knee torque limit (3.65), N m.
    #[arg(long, default_value_t = 50.0)]
    pub knee_limit: f64,
    /// Least stance normal force along the step (3.56), N.
    #[arg(long, default_value_t = 50.0)]
    pub min_normal_force: f64,
    /// Least hip height (book 6.116), m.
    #[arg(long, default_value_t = 0.6)]
    pub min_hip_height: f64,
    /// Swing-foot clearance at mid-step, m.
    #[arg(long, default_value_t = 0.04)]
    pub swing_clearance: f64,
    /// Largest torso lean |q5| along the step, rad (an upright-torso preference; unbounded
    /// if not given).
    #[arg(long, allow_hyphen_values = true)]
    pub max_torso_lean: Option<f64>,
    /// Phase intervals for the sampled constraints and the integrals.
    #[arg(long, default_value_t = 40)]
    pub samples: usize,
    /// Start from this gait's coefficients and fixed point instead of thesis (3.67)/(3.68).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Parameter file (default: RABBIT).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Write the designed gait here (only when the design converged).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Name of the designed gait.
    #[arg(long)]
    pub name: Option<String>,
    /// SQP iteration limit.
    #[arg(long, default_value_t = 200)]
    pub max_iterations: usize,
    /// Print one JSON object on stdout (progress still goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Stop after the design on `--samples`; by default it is refined on twice as many.
    #[arg(long)]
    pub no_refine: bool,
}

impl OptimizeArgs {
    pub fn spec(&self) -> Result<DesignSpec> {
        let step_length = match self.step_length.as_str() {
            "free" => None,
            s => Some(s.parse::<f64>().ok().with_context(|| {
                format!("--step-length must be a number of metres or `free` (got `{s}`)")
            })?),
        };
        let spec = DesignSpec {
            speed: self.speed,
            step_length,
            mu: self.mu,
            hip_limit: self.hip_limit,
            knee_limit: self.knee_limit,
            min_normal_force: self.min_normal_force,
            min_hip_height: self.min_hip_height,
            swing_clearance: self.swing_clearance,
            max_torso_lean: self.max_torso_lean,
            samples: self.samples,
        };
        spec.validate()?;
        Ok(spec)
    }
}

/// The statistics a designed gait file carries (and `--json` prints).
pub fn statistics(orbit: &Orbit) -> Value {
    json!({
        "cost": orbit.cost,
        "cost_unit": "(N m)^2 s / m (thesis 3.54)",
        "delta_zero_sq": orbit.delta_zero_sq,
        "zeta_star": orbit.zeta_star,
        "v_zero_minus": orbit.v_zero_minus,
        "v_zero_max": orbit.v_zero_max,
        "speed_m_s": orbit.speed,
        "step_length_m": orbit.step_length,
        "step_time_s": orbit.step_time,
        "peak_torque_nm": orbit.peak_torque,
        "max_friction_ratio": orbit.max_friction_ratio,
        "min_normal_force_n": orbit.min_normal_force,
        "min_hip_height_m": orbit.min_hip_height,
        "max_torso_lean_rad": orbit.max_torso_lean,
    })
}

fn status_word(status: &Status) -> &'static str {
    match status {
        Status::Converged => "converged",
        Status::Infeasible => "infeasible",
        Status::MaxIterations => "not converged (iteration limit)",
        Status::Stalled(_) => "not converged (stalled)",
    }
}

/// Runs the design; returns whether it converged (the exit code is 1 otherwise).
pub fn run(a: &OptimizeArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<bool> {
    let spec = a.spec()?;
    let params = match &a.params {
        Some(p) => Params::load(p)?,
        None => Params::RABBIT,
    };
    let model = Model::new(params)?;
    if a.max_iterations == 0 {
        bail!("--max-iterations must be at least 1");
    }
    let design = Design::new(model.clone(), spec.clone())?;
    let (z0, start) = match &a.from {
        Some(path) => (variables_of(&Gait::load(path)?), path.display().to_string()),
        None => (
            thesis_guess(&model, spec.step_length.unwrap_or(0.4)).context(
                "the thesis initial guess (3.67) cannot place the swing foot at this step length",
            )?,
            "thesis initial guess (3.67)/(3.68)".to_string(),
        ),
    };
    let settings = SqpSettings {
        max_iterations: a.max_iterations,
        ..SqpSettings::default()
    };
    if !a.quiet {
        writeln!(err, "designing from the {start}")?;
        writeln!(
            err,
            " iter          cost  max violation      step   penalty"
        )?;
    }
    let started = std::time::Instant::now();
    let mut stage = spec.samples;
    let mut report = |samples: usize, p: &walker_control::nlp::Progress| {
        if a.quiet {
            return;
        }
        if samples != stage {
            stage = samples;
            let _ = writeln!(err, "refining on {samples} phase samples");
        }
        let _ = writeln!(
            err,
            "{:5} {:13.4} {:14.3e} {:9.2e} {:9.1e}",
            p.iteration,
            p.cost * COST_UNIT,
            p.violation,
            p.step,
            p.penalty
        );
    };
    let outcome = if a.no_refine {
        design.solve(&z0, &settings, &mut |p| report(spec.samples, p))?
    } else {
        design.solve_refined(&z0, &settings, &mut report)?
    };
    let seconds = started.elapsed().as_secs_f64();
    let converged = outcome.converged();
    let name = a
        .name
        .clone()
        .unwrap_or_else(|| format!("hzd-{:.2}", spec.speed));
    let mut gait = outcome.orbit.gait.clone();
    gait.name = name;
    // Statistics on a fine grid (400 phase intervals), and the violation there: between the
    // design's samples the constraints are not imposed.
    let (orbit, fine_violation) = design
        .assess(&gait, 400)
        .unwrap_or((outcome.orbit.clone(), f64::NAN));
    let walks = walk_check(&gait, &a.params);
    let mut stats = statistics(&orbit);
    stats["walk_check_20_steps"] = json!(
        walks
            .iter()
            .map(|(c, o)| (c.to_string(), json!(o)))
            .collect::<serde_json::Map<String, Value>>()
    );
    stats["max_violation"] = json!(outcome.violation);
    stats["max_violation_400_samples"] = json!(fine_violation);
    stats["iterations"] = json!(outcome.iterations);
    stats["samples"] = json!(outcome.samples);
    stats["exponentially_stable"] = json!(orbit.delta_zero_sq > 0.0 && orbit.delta_zero_sq < 1.0);
    gait.stats = Some(stats.clone());
    gait.source = Some(format!(
        "walker optimize --speed {} --step-length {} --mu {} --hip-limit {} --knee-limit {} (from the {start})",
        spec.speed,
        spec.step_length.map_or("free".into(), |l| l.to_string()),
        spec.mu,
        spec.hip_limit,
        spec.knee_limit
    ));
    if converged && let Some(path) = &a.out {
        atomic::write(path, gait.to_json().as_bytes())?;
    }
    let worst = outcome.worst.map(|c| c.describe());
    if a.json {
        let v = json!({
            "status": status_word(&outcome.status),
            "converged": converged,
            "iterations": outcome.iterations,
            "evaluations": outcome.evaluations,
            "seconds": seconds,
            "max_violation": outcome.violation,
            "worst_constraint": worst,
            "statistics": stats,
            "alpha": (0..4).map(|i| gait.alpha.row(i).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
            "x_minus": gait.x_minus.to_array().to_vec(),
            "theta_plus": gait.theta_plus,
            "theta_minus": gait.theta_minus,
            "out": a.out.as_ref().filter(|_| converged).map(|p| p.display().to_string()),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        print_report(out, &outcome, &orbit, worst, seconds, fine_violation)?;
        let line: Vec<String> = walks.iter().map(|(c, o)| format!("{c}: {o}")).collect();
        writeln!(out, "  20 steps from x-        {}", line.join("; "))?;
        if let (true, Some(p)) = (converged, &a.out) {
            writeln!(out, "wrote {}", p.display())?;
        }
    }
    Ok(converged)
}

/// The controllers a designed gait is tried with, as `--controller` and `--mpc-inner`.
const WALK_CHECK: [(&str, &str, Option<InnerInput>); 3] = [
    ("ctpd", "ctpd", None),
    (
        "mpc --mpc-inner u-star",
        "mpc",
        Some(InnerInput::FeedbackLinearising),
    ),
    ("mpc", "mpc", None),
];

/// Simulates 20 steps of `gait` from its fixed point under each controller of [`WALK_CHECK`]:
/// `walked` or how it fell. A converged design meets its constraints at the phase samples
/// only, and a controller is not the zero dynamics, so the check is worth its 0.2 s.
fn walk_check(gait: &Gait, params: &Option<PathBuf>) -> Vec<(&'static str, String)> {
    WALK_CHECK
        .iter()
        .map(|(label, name, inner)| {
            let scenario = Scenario {
                controller: (*name).into(),
                params: params.clone(),
                steps: 20,
                mpc: MpcOptions {
                    inner: *inner,
                    ..MpcOptions::default()
                },
                ..Scenario::default()
            };
            let result = match scenario.build_with_gait(gait.clone()) {
                Ok(mut setup) => match setup.sim.run(setup.controller.as_mut()).1 {
                    Outcome::Walked { steps } => format!("walked {steps} steps"),
                    Outcome::Fell { step, reason, .. } => {
                        format!("fell in step {step} ({})", reason.as_str())
                    }
                },
                Err(e) => format!("not simulated: {e}"),
            };
            (*label, result)
        })
        .collect()
}

fn print_report(
    out: &mut dyn Write,
    outcome: &DesignOutcome,
    o: &Orbit,
    worst: Option<&str>,
    seconds: f64,
    fine_violation: f64,
) -> Result<()> {
    match &outcome.status {
        Status::Converged => writeln!(
            out,
            "converged in {} iterations ({} evaluations, {seconds:.2} s); max violation {:.1e} \
             on {} samples ({:.1e} on 400)",
            outcome.iterations,
            outcome.evaluations,
            outcome.violation,
            outcome.samples,
            fine_violation
        )?,
        Status::Infeasible => writeln!(
            out,
            "infeasible: no gait meets these constraints near the start; the smallest violation \
             found is {:.3e}, of the {} (after {} iterations)",
            outcome.violation,
            worst.unwrap_or("constraints"),
            outcome.iterations
        )?,
        status => writeln!(
            out,
            "{}: after {} iterations the max violation is {:.3e} ({}){}",
            status_word(status),
            outcome.iterations,
            outcome.violation,
            worst.unwrap_or("no constraint violated"),
            match status {
                Status::Stalled(why) => format!("; {why}"),
                _ => String::new(),
            }
        )?,
    }
    writeln!(out, "  cost J (3.54)           {:.2} (N m)² s/m", o.cost)?;
    writeln!(
        out,
        "  delta_zero²             {:.4}  ({})",
        o.delta_zero_sq,
        if o.delta_zero_sq > 0.0 && o.delta_zero_sq < 1.0 {
            "exponentially stable"
        } else {
            "not stable"
        }
    )?;
    writeln!(out, "  zeta*                   {:.1}", o.zeta_star)?;
    writeln!(
        out,
        "  V_zero(theta-), V_max   {:.1}, {:.1}",
        o.v_zero_minus, o.v_zero_max
    )?;
    writeln!(
        out,
        "  speed, step, duration   {:.4} m/s, {:.4} m, {:.4} s",
        o.speed, o.step_length, o.step_time
    )?;
    writeln!(
        out,
        "  peak |u*| (q1..q4)      {:.1} {:.1} {:.1} {:.1} N m",
        o.peak_torque[0], o.peak_torque[1], o.peak_torque[2], o.peak_torque[3]
    )?;
    writeln!(
        out,
        "  max |F_T/F_N|, min F_N  {:.3}, {:.1} N; min hip height {:.3} m",
        o.max_friction_ratio, o.min_normal_force, o.min_hip_height
    )?;
    writeln!(out, "  max torso lean |q5|     {:.3} rad", o.max_torso_lean)?;
    Ok(())
}
