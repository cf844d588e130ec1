//! Walkers with feet (book ch. 10) from the front ends: which robot files are walkers with
//! feet, their gaits, a run, the stride map's eigenvalues, a design, each with a report.

use crate::control::design::nlp::{self, Hessian, SqpSettings, Status};
use crate::control::feet::FeetGait;
use crate::control::feet::controller::FeetHzd;
use crate::control::feet::design::{self, DesignSpec};
use crate::control::feet::orbit::Orbit;
use crate::control::scenario::PushSpec;
use crate::error::{Error, Result};
use crate::physics::Vec2;
use crate::physics::disturbance::{Push, PushWindow};
use crate::physics::feet::hybrid::{FootConfig, FootSample, FootState, FootedSim};
use crate::physics::feet::{DOF, Feet};
use crate::physics::robot::{self, Robot};
use crate::physics::trajectory::Outcome;
use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};

fn analysis(message: &str) -> Error {
    Error::Analysis(message.to_string())
}

/// The model of `path` if it is a walker with feet (not of RABBIT's shape); `None` for a
/// five-link robot or parameter file.
pub fn footed(path: &Path) -> Result<Option<Feet>> {
    // A robot's name (`robot = "feet7"` in a scenario), unless a file of that name is here.
    let named;
    let path = match path.to_str() {
        Some(n) if robot::is_name(n) && !path.is_file() => {
            named = robot::find(n);
            named.as_path()
        }
        _ => path,
    };
    // A robot file (whatever its name) has links; a five-link parameter file has none.
    let is_robot = crate::physics::text::read_text(path)
        .map(|t| t.contains("[[link]]"))
        .unwrap_or(false);
    if !is_robot {
        return Ok(None);
    }
    let robot = Robot::load(path)?;
    if robot.five_link().is_ok() || robot.file.legs.contacts.len() < 2 {
        return Ok(None);
    }
    Ok(Some(Feet::new(&robot).map_err(|e| {
        Error::Input(format!("{}: {e}", path.display()))
    })?))
}

/// [`footed`] of an optional `--robot` (none: RABBIT).
pub fn footed_robot(path: Option<&Path>) -> Result<Option<Feet>> {
    path.map(footed).transpose().map(Option::flatten)
}

/// The folders the gaits of robots with feet are looked for in (`assets/gaits` beside each
/// folder of [`robot::robot_dirs`]).
pub fn gait_dirs() -> Vec<PathBuf> {
    robot::robot_dirs()
        .iter()
        .filter_map(|d| d.parent().map(|p| p.join("gaits")))
        .collect()
}

/// The robot's shipped gait at 1.0 m/s (in `assets/gaits`, named for the robot and the
/// speed: `feet7-1.0.json`), else its first shipped gait by name (`rabbit-feet-0.945.json`),
/// or `gait` if given.
pub fn load_gait(model: &Feet, gait: Option<&Path>) -> Result<FeetGait> {
    let path = match gait {
        Some(p) => p.to_path_buf(),
        None => {
            let file = format!("{}-1.0.json", model.name);
            let prefix = format!("{}-", model.name);
            let first = |d: &PathBuf| {
                crate::physics::text::files_in(d, "json")
                    .into_iter()
                    .filter(|p| {
                        p.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| n.starts_with(&prefix))
                    })
                    .min()
            };
            let dirs = gait_dirs();
            dirs.iter()
                .map(|d| d.join(&file))
                .find(|p| p.is_file())
                .or_else(|| dirs.iter().find_map(first))
                .ok_or_else(|| {
                    Error::Input(format!(
                        "no gait for robot `{}` (looked for {}*.json in assets/gaits); give --gait",
                        model.name, prefix
                    ))
                })?
        }
    };
    let gait = FeetGait::load(&path).map_err(|e| Error::Input(e.to_string()))?;
    if gait.robot != model.name {
        return Err(Error::Input(format!(
            "{}: the gait was designed for robot `{}`, not `{}`",
            path.display(),
            gait.robot,
            model.name
        )));
    }
    if let crate::control::feet::AnkleLaw::Fri { start, end } = gait.ankle_law
        && (!(-model.sole..=0.0).contains(&start) || !(-model.sole..=0.0).contains(&end))
    {
        return Err(Error::Input(format!(
            "{}: `ankle_law` puts the FRI at {start} to {end} m from the toe, outside robot `{}`'s \
             sole ({:.3} to 0)",
            path.display(),
            model.name,
            -model.sole
        )));
    }
    Ok(gait)
}

/// The gait's periodic orbit, if it has one the robot can walk (every momentum positive).
pub fn orbit(model: &Feet, gait: &FeetGait) -> Result<Orbit> {
    match Orbit::new(model, gait, 200) {
        Some(o) if o.exists => Ok(o),
        Some(_) => Err(analysis(&format!(
            "gait `{}` has no orbit robot `{}` can walk: its momentum does not stay positive \
             through the step (ζ ≤ 0), or a quantity is not finite",
            gait.name, model.name
        ))),
        None => Err(analysis(
            "the gait's orbit is undefined (a singular impact)",
        )),
    }
}

/// How a run of a walker with feet went, step by step.
#[derive(Debug, Clone, Serialize)]
pub struct FeetRunReport {
    pub schema_version: u32,
    pub robot: String,
    pub gait: String,
    pub outcome: String,
    pub steps: usize,
    /// The orbit's step time, length and speed (the designed gait).
    pub orbit_step_time: f64,
    pub orbit_step_length: f64,
    /// Each finished step's duration and length (a step a fall cut short left out).
    pub step_times: Vec<f64>,
    pub step_lengths: Vec<f64>,
    /// Each step's flat phase, s.
    pub flat_times: Vec<f64>,
    /// The centre of pressure's range while flat, m from the toe.
    pub cop_range: [f64; 2],
    pub max_torque: f64,
}

impl fmt::Display for FeetRunReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "robot {}, gait {}: {}",
            self.robot, self.gait, self.outcome
        )?;
        writeln!(
            f,
            "the orbit: steps of {:.4} s and {:.4} m ({:.3} m/s)",
            self.orbit_step_time,
            self.orbit_step_length,
            self.orbit_step_length / self.orbit_step_time
        )?;
        writeln!(f, " step   time (s)  flat (s)  length (m)")?;
        for (i, ((t, l), a)) in self
            .step_times
            .iter()
            .zip(&self.step_lengths)
            .zip(&self.flat_times)
            .enumerate()
        {
            writeln!(f, "{:5} {:10.4} {:9.4} {:11.4}", i + 1, t, a, l)?;
        }
        writeln!(
            f,
            "centre of pressure while flat: {:.3} to {:.3} m from the toe; largest torque {:.1} N m",
            self.cop_range[0], self.cop_range[1], self.max_torque
        )
    }
}

/// A finished run.
pub struct FeetRun {
    pub samples: Vec<FootSample>,
    pub outcome: Outcome,
    pub report: FeetRunReport,
}

/// The controller a gait runs under.
pub fn controller(model: &Feet, gait: &FeetGait) -> FeetHzd {
    FeetHzd::new(model.clone(), gait.clone(), FeetHzd::OMEGA)
}

/// Runs `steps` steps from the gait's orbit, its velocities scaled by `scale` (1: on the
/// orbit).
pub fn run(model: &Feet, gait: &FeetGait, steps: usize, scale: f64) -> Result<FeetRun> {
    run_pushed(model, gait, steps, scale, &[])
}

/// Runs `scenario` (from `origin`, for messages: its file, or "the scenario") on the walker
/// with feet `model`, as `walker simulate --scenario` and `walker.simulate` do: its gait
/// (or the robot's shipped one) from the orbit, its steps, its pushes ([`check_scenario`]).
pub fn run_scenario(
    model: &Feet,
    scenario: &crate::control::Scenario,
    origin: &str,
) -> Result<FeetRun> {
    check_scenario(model, scenario, origin)?;
    let gait = load_gait(model, scenario.gait.as_deref())?;
    run_pushed(model, &gait, scenario.steps, 1.0, &scenario.push)
}

/// What a walker with feet runs of `scenario`: its steps (1 to 1000) and finite pushes of at
/// most 10 kN; a field it does not run is refused by name.
pub fn check_scenario(
    model: &Feet,
    scenario: &crate::control::Scenario,
    origin: &str,
) -> Result<()> {
    let fields = unsupported(scenario);
    if !fields.is_empty() {
        return Err(Error::Input(format!(
            "{origin}: {} not yet for a robot with feet (robot `{}`: robot, gait, steps and \
             [[push]] are)",
            fields.join(", "),
            model.name
        )));
    }
    let steps = scenario.steps;
    if steps == 0 || steps > 1000 {
        return Err(Error::Input(format!(
            "{origin}: steps must be in 1..=1000 for a robot with feet (got {steps})"
        )));
    }
    check_pushes(&scenario.push, origin)
}

/// The most a push of a walker with feet may be, each component (N).
pub const MAX_PUSH_N: f64 = 1e4;

/// Pushes a walker with feet runs: each component finite and at most [`MAX_PUSH_N`]
/// (`--push`, a scenario's `[[push]]`, the window's, the page's, Python's alike).
pub fn check_pushes(pushes: &[PushSpec], origin: &str) -> Result<()> {
    let bad = |v: f64| !(v.is_finite() && v.abs() <= MAX_PUSH_N);
    match pushes.iter().find(|p| bad(p.force) || bad(p.vertical)) {
        Some(p) => Err(Error::Input(format!(
            "{origin}: a push must be finite and at most {MAX_PUSH_N} N each way (got {:?}, {:?} N)",
            p.force, p.vertical
        ))),
        None => Ok(()),
    }
}

/// The robots of `assets/robots` the simulator runs: of RABBIT's five-link shape, or with
/// feet (the window's and the page's robot pickers).
pub fn runnable_robots() -> Vec<String> {
    robot::names()
        .into_iter()
        .filter(|n| {
            let file = robot::find(n);
            Robot::load(&file).and_then(|r| r.five_link()).is_ok()
                || footed(&file).is_ok_and(|f| f.is_some())
        })
        .collect()
}

/// The fields of `scenario` a walker with feet does not run (yet): everything but its
/// robot, gait, steps, pushes, name and description (and friction, always enforced with
/// feet). Named as the scenario file names them.
pub fn unsupported(scenario: &crate::control::Scenario) -> Vec<&'static str> {
    let d = crate::control::Scenario::default();
    let s = scenario;
    [
        ("controller", s.controller != d.controller),
        ("torso_mass_scale", s.torso_mass_scale != d.torso_mass_scale),
        ("noise_percent", s.noise_percent != d.noise_percent),
        ("seed", s.seed != d.seed),
        ("dq5", s.dq5 != d.dq5),
        ("dq5dot", s.dq5dot != d.dq5dot),
        ("pinned_stance_foot", s.pinned_stance_foot),
        ("duration", s.duration.is_some()),
        ("[mpc]", s.mpc != d.mpc),
        ("[stride]", s.stride != d.stride),
        ("[lean]", s.lean != d.lean),
        ("[plant]", s.plant != d.plant),
        ("phase", s.phase != d.phase),
        ("[[event]]", !s.events.is_empty()),
    ]
    .iter()
    .filter(|(_, given)| *given)
    .map(|(name, _)| *name)
    .collect()
}

/// The motors' effort over a run: peaks of the hips and knees (coordinates 0..4) and the
/// positive work of every joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effort {
    pub peak_torque: [f64; 4],
    pub peak_power: [f64; 4],
    /// J.
    pub motor_work: f64,
}

/// The effort of a run's samples (each held over its control period).
pub fn effort(samples: &[FootSample]) -> Effort {
    let mut e = Effort {
        peak_torque: [0.0; 4],
        peak_power: [0.0; 4],
        motor_work: 0.0,
    };
    for (i, s) in samples.iter().enumerate() {
        let dt = samples.get(i + 1).map_or(0.0, |n| n.t - s.t);
        for k in 0..s.u.len() {
            let power = s.u[k] * s.x[DOF + k];
            if k < 4 {
                e.peak_torque[k] = e.peak_torque[k].max(s.u[k].abs());
                e.peak_power[k] = e.peak_power[k].max(power.abs());
            }
            e.motor_work += power.max(0.0) * dt;
        }
    }
    e
}

/// A scenario's push (`[[push]]`) as the simulator of feet takes it: during a whole step, a
/// time window, or from the first tick of its step whose phase ([`FeetGait::step_phase`])
/// reaches `onset_phase` (at the step's impact if it never does), for `duration`, as
/// [`crate::control::scenario::Session`] fires RABBIT's.
pub(crate) fn push_of(spec: &PushSpec) -> Option<Push> {
    let force = Vec2::new(spec.force, spec.vertical);
    let window = match (spec.step, spec.start, spec.end, spec.onset_phase) {
        (Some(k), _, _, None) => PushWindow::Step(k),
        (None, Some(start), Some(end), None) => PushWindow::Time { start, end },
        _ => return None,
    };
    Some(Push {
        force,
        window,
        at: spec.at,
    })
}

/// A scenario's pushes on a run of a walker with feet: those of a fixed window given to the
/// simulator at the start, those by phase each given when its step reaches its phase
/// ([`push_of`]). Call [`PushSchedule::fire`] before every tick.
#[derive(Debug, Clone, Default)]
pub struct PushSchedule {
    waiting: Vec<PushSpec>,
}

impl PushSchedule {
    /// Gives `sim` the pushes of a fixed window; keeps the others.
    pub fn start(sim: &mut FootedSim, pushes: &[PushSpec]) -> PushSchedule {
        sim.pushes = pushes.iter().filter_map(push_of).collect();
        PushSchedule {
            waiting: pushes.iter().filter(|p| p.by_phase()).cloned().collect(),
        }
    }

    /// Gives `sim` each waiting push whose step has reached its phase (or has ended), from
    /// now for its duration.
    pub fn fire(&mut self, sim: &mut FootedSim, gait: &FeetGait) {
        if self.waiting.is_empty() {
            return;
        }
        let q = walker_physics::feet::hybrid::split(sim.state()).0;
        let phase = gait.step_phase(&sim.model, &q);
        let (step, now) = (sim.step(), sim.time());
        let mut fired = Vec::new();
        self.waiting.retain(|p| {
            let (k, onset) = (p.step.unwrap_or(0), p.onset_phase.unwrap_or(0.0));
            let due = step > k || (step == k && phase >= onset);
            if due {
                fired.push(Push {
                    force: Vec2::new(p.force, p.vertical),
                    window: PushWindow::Time {
                        start: now,
                        end: now + p.duration.unwrap_or(0.0),
                    },
                    at: p.at,
                });
            }
            !due
        });
        sim.pushes.extend(fired);
    }
}

/// A run ready to tick: the simulator from the gait's orbit (its velocities scaled by
/// `scale`), `steps` steps long, its controller, and `pushes` scheduled; and the orbit.
pub struct Start {
    pub sim: FootedSim,
    pub controller: FeetHzd,
    pub schedule: PushSchedule,
    pub orbit: Box<Orbit>,
}

/// The [`Start`] of `gait` on `model` (every front end's: the CLI, the window, Python).
pub fn start(
    model: &Feet,
    gait: &FeetGait,
    steps: usize,
    scale: f64,
    pushes: &[PushSpec],
) -> Result<Start> {
    let orbit = orbit(model, gait)?;
    let mut x0 = orbit.x_plus;
    for v in x0.as_mut_slice()[DOF..].iter_mut() {
        *v *= scale;
    }
    let config = FootConfig {
        steps,
        ..FootConfig::default()
    };
    let mut sim = FootedSim::new(model.clone(), config, x0);
    let schedule = PushSchedule::start(&mut sim, pushes);
    Ok(Start {
        sim,
        controller: controller(model, gait),
        schedule,
        orbit: Box::new(orbit),
    })
}

/// [`run`] with a scenario's pushes (see [`push_of`]).
pub fn run_pushed(
    model: &Feet,
    gait: &FeetGait,
    steps: usize,
    scale: f64,
    pushes: &[PushSpec],
) -> Result<FeetRun> {
    let Start {
        mut sim,
        controller: mut ctl,
        mut schedule,
        orbit,
    } = start(model, gait, steps, scale, pushes)?;
    let outcome = loop {
        schedule.fire(&mut sim, gait);
        if let Some(outcome) = sim.tick(&mut ctl) {
            break outcome;
        }
    };
    let samples = std::mem::take(&mut sim.samples);
    // Each finished step: from the previous impact (or the start) to its own; flat until
    // the roll's first sample (the switch is located, so a period starts there).
    let mut step_times = Vec::new();
    let mut step_lengths = Vec::new();
    let mut flat_times = Vec::new();
    let (mut t0, mut x0) = (0.0, 0.0);
    for (k, landing) in sim.impacts.iter().enumerate() {
        step_times.push(landing.t - t0);
        step_lengths.push(landing.stance_x - x0);
        let roll = samples
            .iter()
            .find(|s| s.step == k && s.phase == crate::physics::feet::Phase::Roll)
            .map_or(landing.t, |s| s.t);
        flat_times.push(roll - t0);
        (t0, x0) = (landing.t, landing.stance_x);
    }
    let flat = samples
        .iter()
        .filter(|s| s.phase == crate::physics::feet::Phase::Flat);
    let cop_range = flat.fold([f64::INFINITY, f64::NEG_INFINITY], |r, s| {
        [r[0].min(s.cop), r[1].max(s.cop)]
    });
    // No flat sample (a fall in the first tick): no range.
    let cop_range = if cop_range[0].is_finite() {
        cop_range
    } else {
        [0.0, 0.0]
    };
    let max_torque = samples
        .iter()
        .flat_map(|s| s.u.iter().copied())
        .fold(0.0, |m: f64, v| m.max(v.abs()));
    let report = FeetRunReport {
        schema_version: 1,
        robot: model.name.clone(),
        gait: gait.name.clone(),
        outcome: outcome.to_string(),
        steps: match outcome {
            Outcome::Walked { steps } => steps,
            Outcome::Fell { step, .. } => step,
        },
        orbit_step_time: orbit.step_time,
        orbit_step_length: orbit.step_length,
        step_times,
        step_lengths,
        flat_times,
        cop_range,
        max_torque,
    };
    Ok(FeetRun {
        samples,
        outcome,
        report,
    })
}

/// The stride map's eigenvalues (the full model, closed loop).
#[derive(Debug, Clone, Serialize)]
pub struct FeetPoincareReport {
    pub schema_version: u32,
    pub robot: String,
    pub gait: String,
    /// The fixed point's post-impact state, found by iterating the map.
    pub fixed_point: Vec<f64>,
    /// The fixed point's residual `|P(x*) − x*|`.
    pub residual: f64,
    /// Eigenvalue magnitudes of `dP/dx` at the fixed point, largest first.
    pub eigenvalues: Vec<f64>,
    pub max_eigenvalue: f64,
    /// The slope of the restricted map (10.85) the design predicts.
    pub restricted_slope: f64,
    pub stable: bool,
}

impl fmt::Display for FeetPoincareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "robot {}, gait {}", self.robot, self.gait)?;
        writeln!(f, "fixed point found to |P(x) - x| = {:.2e}", self.residual)?;
        let l: Vec<String> = self.eigenvalues.iter().map(|v| format!("{v:.4}")).collect();
        writeln!(f, "|eigenvalues| of dP/dx: {}", l.join(" "))?;
        writeln!(
            f,
            "max |lambda| = {:.4} ({}); the restricted map's slope (10.85): {:.4}",
            self.max_eigenvalue,
            if self.stable { "stable" } else { "unstable" },
            self.restricted_slope
        )
    }
}

/// One step of the closed loop from a post-impact state: the next post-impact state.
fn stride(model: &Feet, gait: &FeetGait, x: &FootState) -> Option<FootState> {
    let config = FootConfig {
        steps: 1,
        ..FootConfig::default()
    };
    let mut sim = FootedSim::new(model.clone(), config, *x);
    let mut c = controller(model, gait);
    loop {
        if let Some(o) = sim.tick(&mut c) {
            return o.walked().then(|| *sim.state());
        }
    }
}

/// The post-impact states' coordinates the map acts on: the six joints, the stance sole's
/// angle (a landing is kept at the angle it has, within `MAX_TILT` of flat), the joints'
/// rates (the new stance sole is still after every impact).
const MAP: [usize; 13] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12];

/// Finds the closed loop's fixed point by iterating the stride map from the orbit, then its
/// Jacobian by central differences.
pub fn poincare(model: &Feet, gait: &FeetGait) -> Result<FeetPoincareReport> {
    let orbit = orbit(model, gait)?;
    let n = MAP.len();
    let h = 1e-6;
    let jacobian = |x: &FootState| -> Result<nalgebra::DMatrix<f64>> {
        let mut jac = nalgebra::DMatrix::zeros(n, n);
        for (c, &i) in MAP.iter().enumerate() {
            let (mut up, mut down) = (*x, *x);
            up[i] += h;
            down[i] -= h;
            let (pu, pd) = (
                stride(model, gait, &up).ok_or_else(|| analysis("a perturbed step fell"))?,
                stride(model, gait, &down).ok_or_else(|| analysis("a perturbed step fell"))?,
            );
            for (r, &j) in MAP.iter().enumerate() {
                jac[(r, c)] = (pu[j] - pd[j]) / (2.0 * h);
            }
        }
        Ok(jac)
    };
    // Iterating the map finds a stable fixed point; an unstable one (book §10.8) runs away
    // from it, and then Newton's method on P(x) − x takes over from the closest iterate.
    let mut x = orbit.x_plus;
    if stride(model, gait, &x).is_none() {
        return Err(analysis("the gait falls from its own orbit"));
    }
    let mut best = (f64::INFINITY, x);
    for _ in 0..60 {
        let Some(next) = stride(model, gait, &x) else {
            break;
        };
        let residual = (next - x).amax();
        if residual < best.0 {
            best = (residual, x);
        }
        if residual < 1e-10 || residual > 4.0 * best.0 {
            break;
        }
        x = next;
    }
    let (mut residual, mut x) = best;
    for _ in 0..8 {
        if residual < 1e-10 {
            break;
        }
        let jac = jacobian(&x)?;
        let next =
            stride(model, gait, &x).ok_or_else(|| analysis("the gait falls from its own orbit"))?;
        let r = nalgebra::DVector::from_iterator(n, MAP.iter().map(|&i| next[i] - x[i]));
        let a = jac - nalgebra::DMatrix::identity(n, n);
        let dx = a
            .lu()
            .solve(&(-r))
            .ok_or_else(|| analysis("the stride map's Jacobian less I is singular"))?;
        for (c, &i) in MAP.iter().enumerate() {
            x[i] += dx[c];
        }
        let next =
            stride(model, gait, &x).ok_or_else(|| analysis("the gait falls from its own orbit"))?;
        residual = (next - x).amax();
    }
    if residual.is_nan() || residual >= 1e-8 {
        return Err(analysis(&format!(
            "the stride map did not settle on a fixed point (|P(x) - x| = {residual:.2e})"
        )));
    }
    let jac = jacobian(&x)?;
    let mut eigenvalues: Vec<f64> = jac.complex_eigenvalues().iter().map(|z| z.norm()).collect();
    eigenvalues.sort_by(|a, b| b.total_cmp(a));
    let max_eigenvalue = eigenvalues[0];
    Ok(FeetPoincareReport {
        schema_version: 1,
        robot: model.name.clone(),
        gait: gait.name.clone(),
        fixed_point: x.iter().copied().collect(),
        residual,
        eigenvalues,
        max_eigenvalue,
        restricted_slope: orbit.slope,
        stable: max_eigenvalue < 1.0,
    })
}

/// How a design went.
#[derive(Debug, Clone, Serialize)]
pub struct FeetDesignReport {
    pub schema_version: u32,
    pub robot: String,
    pub status: String,
    pub converged: bool,
    pub iterations: usize,
    pub evaluations: usize,
    pub violation: f64,
    /// The constraints still violated, worst first.
    pub violated: Vec<String>,
    pub speed: f64,
    pub step_length: f64,
    pub step_time: f64,
    pub flat_time: f64,
    /// (10.113), J/m.
    pub cost: f64,
    /// (10.89)'s slope, `δ_a^u`, `δ_u^a`, `k_a`; for a flat-footed gait (10.115)'s slope,
    /// `δ_a^u = 1` and `δ_a^a` (10.116) in `delta_ua`.
    pub slope: f64,
    pub delta_au: f64,
    pub delta_ua: f64,
    pub k_a: f64,
    #[serde(skip)]
    pub gait: FeetGait,
}

impl fmt::Display for FeetDesignReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} after {} iterations ({} evaluations), largest violation {:.2e}",
            self.status, self.iterations, self.evaluations, self.violation
        )?;
        for v in &self.violated {
            writeln!(f, "  violated: {v}")?;
        }
        writeln!(
            f,
            "speed {:.4} m/s: steps of {:.4} m in {:.4} s, flat for {:.4} s; cost (10.113) {:.2} J/m",
            self.speed, self.step_length, self.step_time, self.flat_time, self.cost
        )?;
        if self.gait.rolls() {
            writeln!(
                f,
                "restricted map (10.85): slope {:.4} (delta_a^u {:.4}, delta_u^a {:.4}, k_a {:.4})",
                self.slope, self.delta_au, self.delta_ua, self.k_a
            )
        } else {
            writeln!(
                f,
                "flat-footed, restricted map (10.115): slope {:.4} (delta_a^a {:.4}){}",
                self.slope,
                self.delta_ua,
                if self.slope > 1.0 { ": unstable" } else { "" }
            )
        }
    }
}

/// Designs a gait for `spec` (book §10.5), from the stick figure or from `start`.
pub fn optimize(
    model: &Feet,
    spec: &DesignSpec,
    start: Option<FeetGait>,
    max_iterations: usize,
    name: Option<&str>,
    progress: &mut dyn FnMut(&nlp::Progress),
) -> Result<FeetDesignReport> {
    let settings = SqpSettings {
        max_iterations,
        violation_tolerance: 1e-6,
        optimality_tolerance: 1e-6,
        hessian: Hessian::DampedBfgs,
        ..SqpSettings::default()
    };
    let designed = match start {
        Some(g) => design::design_from(model, spec, g, &settings, progress),
        None => design::design(model, spec, &settings, progress),
    }
    .map_err(Error::Analysis)?;
    let mut gait = designed.gait;
    if let Some(n) = name {
        gait.name = n.to_string();
    }
    let orbit = designed
        .orbit
        .ok_or_else(|| analysis("the designed gait's orbit is undefined"))?;
    Ok(FeetDesignReport {
        schema_version: 1,
        robot: model.name.clone(),
        status: format!("{:?}", designed.status),
        converged: designed.status == Status::Converged,
        iterations: designed.iterations,
        evaluations: designed.evaluations,
        violation: designed.violation,
        violated: designed
            .violated
            .iter()
            .take(5)
            .map(|(c, v)| format!("{} by {v:.3}", c.describe()))
            .collect(),
        speed: orbit.speed,
        step_length: orbit.step_length,
        step_time: orbit.step_time,
        flat_time: orbit.flat_time,
        cost: orbit.cost,
        slope: orbit.slope,
        delta_au: orbit.delta_au,
        delta_ua: orbit.delta_ua,
        k_a: gait.k_a,
        gait,
    })
}
