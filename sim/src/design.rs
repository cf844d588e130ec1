//! HZD gait design (thesis 3.66) end to end: the SQP from the thesis guess or a gait, the
//! statistics a designed gait file carries, the walk check under the controllers, and the
//! design report (`walker optimize`).

use crate::error::{Error, Result, input_error};
use crate::files;
use crate::inputs;
use crate::report::SCHEMA_VERSION;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;
use walker_control::Scenario;
use walker_control::controllers::mpc::{InnerInput, MpcOptions};
use walker_control::design::nlp::{Progress, SqpSettings, Status};
use walker_control::design::{
    Design, DesignError, DesignOutcome, DesignSpec, Orbit, thesis_guess, variables_of,
};
use walker_control::gait::Gait;
use walker_physics::Outcome;

impl From<DesignError> for Error {
    fn from(e: DesignError) -> Error {
        Error::Input(e.to_string())
    }
}

/// A design to run.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRequest {
    pub spec: DesignSpec,
    /// Start from this gait's coefficients and fixed point instead of thesis (3.67)/(3.68).
    pub from: Option<PathBuf>,
    pub params: Option<PathBuf>,
    /// Where the designed gait is written (atomically, and only when the design converged).
    pub out: Option<PathBuf>,
    /// The designed gait's name (default `hzd-<speed>`).
    pub name: Option<String>,
    pub max_iterations: usize,
    /// Refine on twice the phase samples after the first solve.
    pub refine: bool,
}

impl Default for DesignRequest {
    fn default() -> Self {
        DesignRequest {
            spec: DesignSpec::default(),
            from: None,
            params: None,
            out: None,
            name: None,
            max_iterations: 200,
            refine: true,
        }
    }
}

impl DesignRequest {
    /// What the design starts from, in words.
    pub fn start(&self) -> String {
        match &self.from {
            Some(path) => path.display().to_string(),
            None => "thesis initial guess (3.67)/(3.68)".to_string(),
        }
    }
}

/// A finished design: the report and the gait (written to `out` when it converged).
#[derive(Debug, Clone)]
pub struct DesignResult {
    pub report: DesignReport,
    pub gait: Gait,
}

/// Runs the design; `on_iteration(samples, progress)` sees every SQP iteration.
pub fn optimize(
    r: &DesignRequest,
    on_iteration: &mut dyn FnMut(usize, &Progress),
) -> Result<DesignResult> {
    r.spec.validate()?;
    let model = inputs::model(r.params.as_deref())?;
    if !(1..=10_000).contains(&r.max_iterations) {
        input_error!(
            "--max-iterations must be between 1 and 10000 (got {})",
            r.max_iterations
        );
    }
    let spec = &r.spec;
    let design = Design::new(model.clone(), spec.clone())?;
    let z0 = match &r.from {
        Some(path) => variables_of(&Gait::load(path)?),
        None => thesis_guess(&model, spec.step_length.unwrap_or(0.4)).ok_or_else(|| {
            Error::Input(
                "the thesis initial guess (3.67) cannot place the swing foot at this step length"
                    .into(),
            )
        })?,
    };
    let settings = SqpSettings {
        max_iterations: r.max_iterations,
        ..SqpSettings::default()
    };
    let started = std::time::Instant::now();
    let outcome = if r.refine {
        design.solve_refined(&z0, &settings, on_iteration)?
    } else {
        design.solve(&z0, &settings, &mut |p| on_iteration(spec.samples, p))?
    };
    let seconds = started.elapsed().as_secs_f64();
    let converged = outcome.converged();
    let mut gait = outcome.orbit.gait.clone();
    gait.name = r
        .name
        .clone()
        .unwrap_or_else(|| format!("hzd-{:.2}", spec.speed));
    // Statistics on a fine grid (400 phase intervals), and the violation there: between the
    // design's samples the constraints are not imposed.
    let (orbit, fine_violation) = design
        .assess(&gait, 400)
        .unwrap_or((outcome.orbit.clone(), f64::NAN));
    let walk_check = walk_check(&gait, &r.params);
    let statistics = GaitStatistics::new(&orbit, &outcome, fine_violation, &walk_check);
    gait.stats = Some(serde_json::to_value(&statistics).expect("statistics serialise"));
    gait.source = Some(format!(
        "walker optimize --speed {} --step-length {} --mu {} --hip-limit {} --knee-limit {} (from the {})",
        spec.speed,
        spec.step_length.map_or("free".into(), |l| l.to_string()),
        spec.mu,
        spec.hip_limit,
        spec.knee_limit,
        r.start()
    ));
    let out = r.out.as_ref().filter(|_| converged);
    if let Some(path) = out {
        files::write_atomic("--out", path, gait.to_json().as_bytes())?;
    }
    let report = DesignReport {
        schema_version: SCHEMA_VERSION,
        status: status_word(&outcome.status),
        converged,
        iterations: outcome.iterations,
        evaluations: outcome.evaluations,
        seconds,
        max_violation: outcome.violation,
        worst_constraint: outcome.worst.map(|c| c.describe()),
        statistics,
        alpha: (0..4)
            .map(|i| gait.alpha.row(i).iter().copied().collect())
            .collect(),
        x_minus: gait.x_minus.to_array().to_vec(),
        theta_plus: gait.theta_plus,
        theta_minus: gait.theta_minus,
        out: out.map(|p| p.display().to_string()),
        stalled: match &outcome.status {
            Status::Stalled(why) => Some(why.to_string()),
            _ => None,
        },
        walk_check,
    };
    Ok(DesignResult { report, gait })
}

fn status_word(status: &Status) -> &'static str {
    match status {
        Status::Converged => "converged",
        Status::Infeasible => "infeasible",
        Status::MaxIterations => "not converged (iteration limit)",
        Status::Stalled(_) => "not converged (stalled)",
    }
}

/// The controllers a designed gait is tried with: label, `--controller`, `--mpc-inner`.
const WALK_CHECK: [(&str, &str, Option<InnerInput>); 3] = [
    ("ctpd", "ctpd", None),
    (
        "mpc --mpc-inner u-star",
        "mpc",
        Some(InnerInput::FeedbackLinearising),
    ),
    ("mpc", "mpc", None),
];

/// Simulates 20 steps of `gait` from its fixed point under each controller of the walk check
/// (ctpd, mpc with u*, mpc): `walked` or how it fell. A converged design meets its
/// constraints at the phase samples only, and a controller is not the zero dynamics, so the
/// check is worth its 0.2 s.
pub fn walk_check(gait: &Gait, params: &Option<PathBuf>) -> Vec<(String, String)> {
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
            (label.to_string(), result)
        })
        .collect()
}

/// The statistics a designed gait file carries (`stats`), and `walker optimize --json`
/// prints: the orbit on 400 phase intervals (thesis 3.54–3.65), the solver's result, the walk
/// check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitStatistics {
    /// Cost (3.54).
    pub cost: f64,
    pub cost_unit: String,
    pub delta_zero_sq: f64,
    pub zeta_star: f64,
    pub v_zero_minus: f64,
    pub v_zero_max: f64,
    /// Average walking rate (3.58).
    pub speed_m_s: f64,
    pub step_length_m: f64,
    pub step_time_s: f64,
    /// Largest |u*_i| along the step.
    pub peak_torque_nm: [f64; 4],
    pub max_friction_ratio: f64,
    pub min_normal_force_n: f64,
    pub min_hip_height_m: f64,
    pub max_torso_lean_rad: f64,
    /// Controller → `walked 20 steps` or how it fell.
    pub walk_check_20_steps: BTreeMap<String, String>,
    /// Largest scaled violation on the design's samples, and on 400.
    pub max_violation: f64,
    pub max_violation_400_samples: Option<f64>,
    pub iterations: usize,
    pub samples: usize,
    /// 0 < δ² < 1 (3.51).
    pub exponentially_stable: bool,
}

impl GaitStatistics {
    fn new(
        orbit: &Orbit,
        outcome: &DesignOutcome,
        fine_violation: f64,
        walks: &[(String, String)],
    ) -> GaitStatistics {
        GaitStatistics {
            cost: orbit.cost,
            cost_unit: "(N m)^2 s / m (thesis 3.54)".into(),
            delta_zero_sq: orbit.delta_zero_sq,
            zeta_star: orbit.zeta_star,
            v_zero_minus: orbit.v_zero_minus,
            v_zero_max: orbit.v_zero_max,
            speed_m_s: orbit.speed,
            step_length_m: orbit.step_length,
            step_time_s: orbit.step_time,
            peak_torque_nm: orbit.peak_torque,
            max_friction_ratio: orbit.max_friction_ratio,
            min_normal_force_n: orbit.min_normal_force,
            min_hip_height_m: orbit.min_hip_height,
            max_torso_lean_rad: orbit.max_torso_lean,
            walk_check_20_steps: walks.iter().cloned().collect(),
            max_violation: outcome.violation,
            max_violation_400_samples: fine_violation.is_finite().then_some(fine_violation),
            iterations: outcome.iterations,
            samples: outcome.samples,
            exponentially_stable: orbit.delta_zero_sq > 0.0 && orbit.delta_zero_sq < 1.0,
        }
    }
}

/// `walker optimize --json`. Its `Display` is the text report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    pub schema_version: u32,
    /// `converged`, `infeasible`, `not converged (iteration limit)`, `not converged (stalled)`.
    pub status: &'static str,
    pub converged: bool,
    pub iterations: usize,
    pub evaluations: usize,
    /// Wall-clock time of the design (not deterministic).
    pub seconds: f64,
    pub max_violation: f64,
    pub worst_constraint: Option<&'static str>,
    pub statistics: GaitStatistics,
    /// The Bézier coefficients, 4 rows of 7 (thesis 3.34).
    pub alpha: Vec<Vec<f64>>,
    pub x_minus: Vec<f64>,
    pub theta_plus: f64,
    pub theta_minus: f64,
    /// The gait file written, when the design converged and one was asked for.
    pub out: Option<String>,
    /// Why the line search stalled (text only).
    #[serde(skip)]
    pub stalled: Option<String>,
    /// The walk check in the order it ran (text only; `statistics` has it as a map).
    #[serde(skip)]
    pub walk_check: Vec<(String, String)>,
}

impl fmt::Display for DesignReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.statistics;
        let fine = s.max_violation_400_samples.unwrap_or(f64::NAN);
        match self.status {
            "converged" => writeln!(
                out,
                "converged in {} iterations ({} evaluations, {:.2} s); max violation {:.1e} \
                 on {} samples ({:.1e} on 400)",
                self.iterations,
                self.evaluations,
                self.seconds,
                self.max_violation,
                s.samples,
                fine
            )?,
            "infeasible" => writeln!(
                out,
                "infeasible: no gait meets these constraints near the start; the smallest violation \
                 found is {:.3e}, of the {} (after {} iterations)",
                self.max_violation,
                self.worst_constraint.unwrap_or("constraints"),
                self.iterations
            )?,
            status => writeln!(
                out,
                "{status}: after {} iterations the max violation is {:.3e} ({}){}",
                self.iterations,
                self.max_violation,
                self.worst_constraint.unwrap_or("no constraint violated"),
                self.stalled
                    .as_ref()
                    .map_or(String::new(), |why| format!("; {why}"))
            )?,
        }
        writeln!(out, "  cost J (3.54)           {:.2} (N m)² s/m", s.cost)?;
        writeln!(
            out,
            "  delta_zero²             {:.4}  ({})",
            s.delta_zero_sq,
            if s.exponentially_stable {
                "exponentially stable"
            } else {
                "not stable"
            }
        )?;
        writeln!(out, "  zeta*                   {:.1}", s.zeta_star)?;
        writeln!(
            out,
            "  V_zero(theta-), V_max   {:.1}, {:.1}",
            s.v_zero_minus, s.v_zero_max
        )?;
        writeln!(
            out,
            "  speed, step, duration   {:.4} m/s, {:.4} m, {:.4} s",
            s.speed_m_s, s.step_length_m, s.step_time_s
        )?;
        let u = s.peak_torque_nm;
        writeln!(
            out,
            "  peak |u*| (q1..q4)      {:.1} {:.1} {:.1} {:.1} N m",
            u[0], u[1], u[2], u[3]
        )?;
        writeln!(
            out,
            "  max |F_T/F_N|, min F_N  {:.3}, {:.1} N; min hip height {:.3} m",
            s.max_friction_ratio, s.min_normal_force_n, s.min_hip_height_m
        )?;
        writeln!(
            out,
            "  max torso lean |q5|     {:.3} rad",
            s.max_torso_lean_rad
        )?;
        let line: Vec<String> = self
            .walk_check
            .iter()
            .map(|(c, o)| format!("{c}: {o}"))
            .collect();
        writeln!(out, "  20 steps from x-        {}", line.join("; "))?;
        if let Some(p) = &self.out {
            writeln!(out, "wrote {p}")?;
        }
        Ok(())
    }
}
