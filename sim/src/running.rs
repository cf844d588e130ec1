//! RABBIT running (book ch. 9) from the front ends: which gait files run, a run with its
//! stride table, and the stride map measured in simulation beside the closed form.

use crate::control::controllers::ctpd::{Gains, THESIS_LIMITS};
use crate::control::gait::hzd::on_manifold;
use crate::control::running::controller::{LandingUpdate, RunningHzd};
use crate::control::running::gait::RunGait;
use crate::error::{Error, Result};
use crate::physics::disturbance::Disturbances;
use crate::physics::running::hybrid::{Phase, RunEvent, RunSim, RunTrajectory};
use crate::physics::trajectory::Outcome;
use crate::physics::{Model, SimConfig, State, Torques};
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use std::path::Path;

/// Whether the gait file at `path` is a running gait (`"kind": "run"`); unreadable files
/// are not (the walking loader then names the problem).
pub fn is_running_gait(path: &Path) -> bool {
    crate::physics::text::read_text(path)
        .map(|t| RunGait::is_running(&t))
        .unwrap_or(false)
}

/// A running gait file, checked on `model`.
pub fn load_gait(model: &Model, path: &Path) -> Result<RunGait> {
    Ok(RunGait::load(path, model)?)
}

/// How a run is set up.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// Strides (landings) to run.
    pub strides: usize,
    /// Enforce the friction cone in stance (book §9.5: μ 0.6).
    pub enforce_friction: bool,
    pub mu: f64,
    /// Torque limits, if saturated.
    pub limits: Option<Torques>,
    pub disturbances: Disturbances,
    /// s, the controller's zero-order hold (thesis §3.7: 1 ms).
    pub control_period: f64,
}

impl Default for RunSetup {
    fn default() -> Self {
        RunSetup {
            strides: 10,
            enforce_friction: true,
            mu: 0.6,
            limits: None,
            disturbances: Disturbances::default(),
            control_period: SimConfig::default().control_period,
        }
    }
}

/// The motors' limits of RABBIT (thesis §3.7), for a saturated run.
pub fn motor_limits() -> Torques {
    Torques::from_column_slice(&THESIS_LIMITS)
}

/// The simulator configuration of a running run.
pub fn sim_config(setup: &RunSetup) -> SimConfig {
    let mut config = SimConfig {
        steps: setup.strides,
        mu: setup.mu,
        control_period: setup.control_period,
        ..SimConfig::default()
    };
    config.limits.enforce_friction = setup.enforce_friction;
    config
}

/// The controller of a running gait.
pub fn controller(model: &Model, gait: &RunGait, setup: &RunSetup) -> RunningHzd {
    RunningHzd::new(
        model.clone(),
        gait.clone(),
        Gains::thesis(),
        setup.limits,
        setup.control_period,
    )
}

/// The take-off state on the stance manifold at `θ−` with `ζ = σ² / 2`, σ the angular
/// momentum about the stance leg end (book 9.36's coordinate).
pub fn take_off_state(model: &Model, gait: &RunGait, zeta: f64) -> State {
    let (q, lambda) = on_manifold(&gait.stance, gait.stance.theta_minus);
    // The walker runs toward +x, clockwise about its stance leg end: (D q')_5 = (D λ)_5 θ'
    // is negative for θ' > 0 (the phase's σ of `conjugate_momentum` is its opposite).
    let inertia = -(model.mass_matrix(&q) * lambda)[4];
    let sigma = (2.0 * zeta.max(0.0)).sqrt();
    State::new(q, lambda * (sigma / inertia))
}

/// `ζ = σ² / 2` of a stance state, σ its angular momentum about the stance leg end.
pub fn zeta_of(model: &Model, x: &State) -> f64 {
    let sigma = (model.mass_matrix(&x.q) * x.dq)[4];
    0.5 * sigma * sigma
}

/// One stride as it happened.
#[derive(Debug, Clone, Serialize)]
pub struct StrideRow {
    /// ζ at the take-off that began the stride.
    pub zeta_take_off: f64,
    pub flight_time: f64,
    pub stance_time: f64,
    /// World x travelled by the stance leg end to the next (the landing point's advance).
    pub length: f64,
    pub speed: f64,
}

/// How a run went, stride by stride.
#[derive(Debug, Clone, Serialize)]
pub struct RunningReport {
    pub schema_version: u32,
    pub gait: String,
    pub outcome: String,
    /// The strides run: landings, as the outcome counts them (the last ends the run).
    pub strides: usize,
    /// Each complete stride, take-off to take-off: one fewer than `strides`.
    pub rows: Vec<StrideRow>,
    pub max_torque: [f64; 4],
    pub max_friction_ratio: f64,
    pub peak_normal_force: f64,
    /// Flights whose `a5` could not land the torso at its angle.
    pub torso_misses: usize,
    /// Share of the run's time in flight.
    pub flight_share: f64,
}

impl fmt::Display for RunningReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "running gait {}: {}", self.gait, self.outcome)?;
        writeln!(
            f,
            " stride  ζ take-off  flight (s)  stance (s)  length (m)  speed (m/s)"
        )?;
        for (i, r) in self.rows.iter().enumerate() {
            writeln!(
                f,
                "{:7} {:11.2} {:11.4} {:11.4} {:11.4} {:12.3}",
                i + 1,
                r.zeta_take_off,
                r.flight_time,
                r.stance_time,
                r.length,
                r.speed
            )?;
        }
        writeln!(
            f,
            "peak torques {:.1} {:.1} {:.1} {:.1} N m; friction ratio at most {:.3}; peak \
             normal force {:.0} N; {:.0} % of the time in flight; {} torso misses",
            self.max_torque[0],
            self.max_torque[1],
            self.max_torque[2],
            self.max_torque[3],
            self.max_friction_ratio,
            self.peak_normal_force,
            100.0 * self.flight_share,
            self.torso_misses
        )
    }
}

/// A finished run.
pub struct RunningRun {
    pub trajectory: RunTrajectory,
    pub outcome: Outcome,
    pub report: RunningReport,
}

/// Runs `gait` from its orbit's take-off (ζ scaled by `speed_factor²`: 1 is on the orbit).
pub fn run(model: &Model, gait: &RunGait, setup: &RunSetup, zeta_factor: f64) -> RunningRun {
    let mut ctl = controller(model, gait, setup);
    let zeta = zeta_of(model, &gait.stance.x_minus) * zeta_factor;
    let x0 = take_off_state(model, gait, zeta);
    let sim = RunSim::from_take_off(
        model.clone(),
        sim_config(setup),
        setup.disturbances.clone(),
        x0,
        0.0,
        &mut ctl,
    );
    let (trajectory, outcome) = sim.run(&mut ctl);
    let report = report(model, gait, &trajectory, &outcome, ctl.torso_misses);
    RunningRun {
        trajectory,
        outcome,
        report,
    }
}

fn outcome_text(outcome: &Outcome) -> String {
    match outcome {
        Outcome::Walked { steps } => format!("ran {steps} strides"),
        Outcome::Fell { step, time, reason } => {
            format!("fell in stride {} at t = {time:.3} s ({reason})", step + 1)
        }
    }
}

fn report(
    model: &Model,
    gait: &RunGait,
    trajectory: &RunTrajectory,
    outcome: &Outcome,
    torso_misses: usize,
) -> RunningReport {
    // A stride: take-off, landing, the next take-off.
    let mut rows = Vec::new();
    let events = &trajectory.events;
    let take_offs: Vec<(f64, f64, State)> = events
        .iter()
        .filter_map(|e| match e {
            RunEvent::TakeOff {
                t, foot_x, state, ..
            } => Some((*t, *foot_x, *state)),
            _ => None,
        })
        .collect();
    let landings: Vec<(f64, f64)> = events
        .iter()
        .filter_map(|e| match e {
            RunEvent::Landing { t, point_x, .. } => Some((*t, *point_x)),
            _ => None,
        })
        .collect();
    for (k, pair) in take_offs.windows(2).enumerate() {
        let ((t0, x0, s0), (t1, x1, _)) = (pair[0], pair[1]);
        let Some(&(tl, _)) = landings.get(k) else {
            break;
        };
        rows.push(StrideRow {
            zeta_take_off: zeta_of(model, &s0),
            flight_time: tl - t0,
            stance_time: t1 - tl,
            length: x1 - x0,
            speed: (x1 - x0) / (t1 - t0),
        });
    }
    let mut max_torque = [0.0f64; 4];
    let mut max_ratio = 0.0f64;
    let mut peak_normal = 0.0f64;
    let mut flight = 0usize;
    for s in &trajectory.samples {
        for (m, u) in max_torque.iter_mut().zip(s.u.iter()) {
            *m = m.max(u.abs());
        }
        match s.phase {
            Phase::Stance => {
                if s.grf.normal > 0.0 {
                    max_ratio = max_ratio.max(s.grf.friction_ratio());
                }
                peak_normal = peak_normal.max(s.grf.normal);
            }
            Phase::Flight => flight += 1,
        }
    }
    RunningReport {
        schema_version: SCHEMA_VERSION,
        gait: gait.name.clone(),
        outcome: outcome_text(outcome),
        strides: landings.len(),
        rows,
        max_torque,
        max_friction_ratio: max_ratio,
        peak_normal_force: peak_normal,
        torso_misses,
        flight_share: flight as f64 / trajectory.samples.len().max(1) as f64,
    }
}

/// The stride map measured in simulation: ζ at one take-off to ζ at the next, from states
/// on the stance manifold at `θ−` (book 9.23, 9.37).
pub fn simulated_map(model: &Model, gait: &RunGait, setup: &RunSetup, zeta: f64) -> Option<f64> {
    simulated_map_with(model, gait, setup, zeta, None)
}

/// [`simulated_map`] under §9.7's update of the landing configuration.
pub fn simulated_map_with(
    model: &Model,
    gait: &RunGait,
    setup: &RunSetup,
    zeta: f64,
    update: Option<LandingUpdate>,
) -> Option<f64> {
    let mut ctl = controller(model, gait, setup);
    ctl.event = update;
    let x0 = take_off_state(model, gait, zeta);
    let mut config = sim_config(setup);
    config.steps = 2;
    let mut sim = RunSim::from_take_off(
        model.clone(),
        config,
        setup.disturbances.clone(),
        x0,
        0.0,
        &mut ctl,
    );
    loop {
        let next = sim.trajectory.events.iter().skip(1).find_map(|e| match e {
            RunEvent::TakeOff { state, .. } => Some(zeta_of(model, state)),
            _ => None,
        });
        if next.is_some() {
            return next;
        }
        if sim.tick(&mut ctl, crate::physics::Vec2::zeros()).is_some() {
            return None;
        }
    }
}

/// The fixed point and slope of the simulated stride map.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MeasuredMap {
    pub zeta_star: f64,
    pub slope: f64,
}

/// Finds the simulated map's fixed point by the secant method from the gait's orbit, and
/// its slope by central differences of ±1 %.
pub fn measure_map(model: &Model, gait: &RunGait, setup: &RunSetup) -> Result<MeasuredMap> {
    measure_map_with(model, gait, setup, None)
}

/// [`measure_map`] under §9.7's update of the landing configuration.
pub fn measure_map_with(
    model: &Model,
    gait: &RunGait,
    setup: &RunSetup,
    update: Option<LandingUpdate>,
) -> Result<MeasuredMap> {
    let map = |z: f64| simulated_map_with(model, gait, setup, z, update);
    let f = |z: f64| map(z).map(|p| p - z);
    let fail = || {
        Error::Analysis(format!(
            "the running gait {} falls from its own orbit",
            gait.name
        ))
    };
    let mut z0 = zeta_of(model, &gait.stance.x_minus);
    let mut f0 = f(z0).ok_or_else(fail)?;
    let mut z1 = z0 * 1.01;
    let mut f1 = f(z1).ok_or_else(fail)?;
    for _ in 0..30 {
        if (z1 - z0).abs() < 1e-9 * z1.abs() || f1 == f0 {
            break;
        }
        let z2 = z1 - f1 * (z1 - z0) / (f1 - f0);
        (z0, f0) = (z1, f1);
        z1 = z2;
        f1 = f(z1).ok_or_else(fail)?;
    }
    let h = 0.01 * z1;
    let up = map(z1 + h).ok_or_else(fail)?;
    let down = map(z1 - h).ok_or_else(fail)?;
    Ok(MeasuredMap {
        zeta_star: z1,
        slope: (up - down) / (2.0 * h),
    })
}

/// A push of a running run: during a stride (`step`, counted in landings) or a time window,
/// bounded as every front end bounds a push ([`crate::feet::check_pushes`]).
pub fn push_of(spec: &crate::control::scenario::PushSpec) -> Result<crate::physics::Push> {
    crate::feet::check_pushes(std::slice::from_ref(spec), "--push")?;
    crate::feet::push_of(spec).ok_or_else(|| {
        Error::Input(
            "a push of a running run acts during a stride (`step`) or a time window \
             (`start`, `end`); `onset_phase` is not yet"
                .into(),
        )
    })
}

/// The stride map of a running gait, in closed form and in simulation.
#[derive(Debug, Clone, Serialize)]
pub struct RunningPoincareReport {
    pub schema_version: u32,
    pub gait: String,
    /// Book (9.33): the coefficients of the closed form on this gait.
    pub alpha: f64,
    pub beta: f64,
    pub chi: f64,
    pub v_zero_minus: f64,
    pub v_zero_max: f64,
    /// Book (9.43), (9.44), (9.39): the closed form's fixed point, slope and domain.
    pub zeta_star: f64,
    pub mu: f64,
    pub zeta_min: f64,
    /// The same measured in simulation (the plant, the running controller, friction
    /// enforced), from take-off states on the stance manifold.
    pub simulated_zeta_star: f64,
    pub simulated_slope: f64,
}

impl fmt::Display for RunningPoincareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "running gait {}: the stride map in ζ = σ²/2 at take-off",
            self.gait
        )?;
        writeln!(
            f,
            "closed form (book 9.33): α = {:.3}, β = {:.5}, χ = {:.4}, V(θ−) = {:.2}, V^max = {:.2}",
            self.alpha, self.beta, self.chi, self.v_zero_minus, self.v_zero_max
        )?;
        writeln!(
            f,
            "fixed point ζ* = {:.2} (9.43), slope μ = {:.4} (9.44), domain ζ > {:.2} (9.39)",
            self.zeta_star, self.mu, self.zeta_min
        )?;
        writeln!(
            f,
            "simulated: ζ* = {:.2} ({:+.2} %), slope {:.4} ({:+.2} %)",
            self.simulated_zeta_star,
            100.0 * (self.simulated_zeta_star / self.zeta_star - 1.0),
            self.simulated_slope,
            100.0 * (self.simulated_slope / self.mu - 1.0)
        )
    }
}

/// The closed-form stride map of `gait` beside the simulated one.
pub fn poincare(model: &Model, gait: &RunGait) -> Result<RunningPoincareReport> {
    use crate::control::running::stride_map::coefficients_of;
    let c = coefficients_of(model, &gait.stance);
    let closed = c
        .closed_form()
        .map_err(|e| Error::Analysis(format!("running gait {}: {e}", gait.name)))?;
    let measured = measure_map(model, gait, &RunSetup::default())?;
    Ok(RunningPoincareReport {
        schema_version: SCHEMA_VERSION,
        gait: gait.name.clone(),
        alpha: c.alpha,
        beta: c.beta,
        chi: c.chi,
        v_zero_minus: c.v_zero_minus,
        v_zero_max: c.v_zero_max,
        zeta_star: closed.zeta_star,
        mu: closed.mu,
        zeta_min: closed.zeta_min,
        simulated_zeta_star: measured.zeta_star,
        simulated_slope: measured.slope,
    })
}

/// The robustness run of book §9.6.2: the compliant ground (9.58), the plant's masses and
/// inertias off by up to ±20 %, the torques saturated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompliantSetup {
    pub strides: usize,
    /// Each link's mass and inertia scaled by `1 + error` (torso, femurs, tibias).
    pub mass_error: [f64; 3],
    pub inertia_error: [f64; 3],
    /// Symmetric saturation of every joint, N m (§9.6.2: 150).
    pub saturation: f64,
}

impl CompliantSetup {
    /// §9.6.2's errors, read as: torso +20 %, femurs −20 %, tibias +20 % on the masses and
    /// the opposite on the inertias (the book gives the size, not the signs).
    pub fn book() -> CompliantSetup {
        CompliantSetup {
            strides: 30,
            mass_error: [0.2, -0.2, 0.2],
            inertia_error: [-0.2, 0.2, -0.2],
            saturation: 150.0,
        }
    }
}

/// What §9.6.2 reports: the stride map's fixed point and the speed against the prediction,
/// and the ground's forces and penetration (Fig. 9.20).
#[derive(Debug, Clone, Serialize)]
pub struct CompliantReport {
    pub schema_version: u32,
    pub gait: String,
    pub outcome: String,
    /// ζ at each take-off (σ about the stance leg end), and each stride's speed.
    pub zeta: Vec<f64>,
    pub speed: Vec<f64>,
    /// The rigid-ground prediction: the closed form's ζ* and the orbit's speed.
    pub predicted_zeta_star: f64,
    pub predicted_speed: f64,
    pub peak_normal_force: f64,
    pub peak_tangential_force: f64,
    /// The penetration at mid-stance, averaged over the strides, m.
    pub mid_stance_penetration: f64,
    pub max_penetration: f64,
}

/// The plant of §9.6.2: RABBIT with its masses and inertias scaled.
pub fn perturbed_plant(setup: &CompliantSetup) -> Result<Model> {
    let mut p = crate::physics::Params::RABBIT;
    for (link, (dm, di)) in [&mut p.torso, &mut p.femur, &mut p.tibia]
        .into_iter()
        .zip(setup.mass_error.iter().zip(&setup.inertia_error))
    {
        link.mass *= 1.0 + dm;
        link.inertia *= 1.0 + di;
    }
    Ok(Model::new(p)?)
}

/// Runs `gait` on the compliant ground from its orbit's take-off state, resting in the ground.
pub fn compliant_run(
    model: &Model,
    gait: &RunGait,
    setup: &CompliantSetup,
) -> Result<CompliantReport> {
    use crate::physics::running::compliant::CompliantSim;
    use crate::physics::running::ground::CompliantGround;
    let plant = perturbed_plant(setup)?;
    let run_setup = RunSetup {
        strides: setup.strides,
        limits: Some(Torques::repeat(setup.saturation)),
        ..RunSetup::default()
    };
    let mut ctl = controller(model, gait, &run_setup);
    let mut config = sim_config(&run_setup);
    config.limits.enforce_friction = false;
    // Start in stance a little before take-off: the orbit's take-off state moved back along
    // the manifold is not needed; the stance controller starts from the take-off state.
    let sim = CompliantSim::new(
        plant,
        CompliantGround::book(),
        config,
        &gait.stance.x_minus,
        0.0,
    );
    let done = sim.run(&mut ctl);
    let outcome = done
        .outcome()
        .map_or("unfinished".to_string(), |o| outcome_text(&o));
    let take_offs: Vec<_> = done
        .switches
        .iter()
        .filter(|s| s.phase == Phase::Flight)
        .collect();
    let zeta = take_offs.iter().map(|s| s.zeta).collect();
    let speed = take_offs
        .windows(2)
        .map(|w| (w[1].x - w[0].x) / (w[1].t - w[0].t))
        .collect();
    let mut peak_n = 0.0f64;
    let mut peak_t = 0.0f64;
    let mut max_pen = 0.0f64;
    for s in &done.samples {
        for (f, h) in s.forces.iter().zip(&s.heights) {
            peak_n = peak_n.max(f.normal);
            peak_t = peak_t.max(f.tangential.abs());
            max_pen = max_pen.max(-h);
        }
    }
    // Mid-stance: the sample halfway between each landing and the next take-off.
    let switches = &done.switches;
    let mut mids = Vec::new();
    for w in switches.windows(2) {
        if w[0].phase == Phase::Stance && w[1].phase == Phase::Flight {
            let t = 0.5 * (w[0].t + w[1].t);
            if let Some(s) = done.samples.iter().find(|s| s.t >= t) {
                mids.push(-s.heights[s.stance_leg]);
            }
        }
    }
    let closed = crate::control::running::stride_map::coefficients_of(model, &gait.stance)
        .closed_form()
        .map(|c| c.zeta_star)
        .unwrap_or(f64::NAN);
    let orbit = gait
        .stats
        .as_ref()
        .and_then(|s| s.get("speed_m_s"))
        .and_then(|v| v.as_f64());
    Ok(CompliantReport {
        schema_version: SCHEMA_VERSION,
        gait: gait.name.clone(),
        outcome,
        zeta,
        speed,
        predicted_zeta_star: closed,
        predicted_speed: orbit.unwrap_or(f64::NAN),
        peak_normal_force: peak_n,
        peak_tangential_force: peak_t,
        mid_stance_penetration: mids.iter().sum::<f64>() / mids.len().max(1) as f64,
        max_penetration: max_pen,
    })
}

/// Book §9.7: the slope of the stride map placed by event-based control of the landing
/// configuration (9.59)–(9.61).
#[derive(Debug, Clone, Serialize)]
pub struct EventReport {
    pub schema_version: u32,
    pub gait: String,
    /// The open loop's simulated fixed point and slope μ.
    pub zeta_star: f64,
    pub mu: f64,
    /// (9.61)'s sensitivities to the landing leg's hip (`w1`) and the torso (`w2`), per rad.
    pub b1: f64,
    pub b2: f64,
    /// The gains placing `μ + k1 b1 + k2 b2 = μ_d`, with `k2 = ratio k1`.
    pub k1: f64,
    pub k2: f64,
    pub mu_d: f64,
    /// The closed loop's simulated fixed point and slope.
    pub closed_zeta_star: f64,
    pub closed_slope: f64,
    /// ζ at each take-off of a run started 10 % fast (book Fig. 9.25).
    pub zeta: Vec<f64>,
}

impl fmt::Display for EventReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "running gait {}: event-based control of the landing (book §9.7)",
            self.gait
        )?;
        writeln!(
            f,
            "open loop: ζ* = {:.2}, μ = {:.4}; b1 = {:.2}, b2 = {:.2} per rad",
            self.zeta_star, self.mu, self.b1, self.b2
        )?;
        writeln!(
            f,
            "gains k1 = {:.3e}, k2 = {:.3e} place μ_d = {:.4}; measured: ζ* = {:.2}, slope {:.4}",
            self.k1, self.k2, self.mu_d, self.closed_zeta_star, self.closed_slope
        )
    }
}

/// Places the stride map's slope at `mu_d` with `k2 = ratio k1` (book §9.7.2: μ_d = 2/3,
/// `0.3 < ratio < 0.35`), `b1` and `b2` by central differences of ±`h` rad.
pub fn event_based(model: &Model, gait: &RunGait, mu_d: f64, ratio: f64) -> Result<EventReport> {
    let setup = RunSetup::default();
    let open = measure_map(model, gait, &setup)?;
    let h = 0.001;
    let at = |w1: f64, w2: f64| {
        let update = LandingUpdate {
            zeta_star: open.zeta_star,
            w1_0: w1,
            w2_0: w2,
            ..LandingUpdate::default()
        };
        simulated_map_with(model, gait, &setup, open.zeta_star, Some(update)).ok_or_else(|| {
            Error::Analysis(format!(
                "running gait {}: a landing moved by ({w1}, {w2}) rad falls",
                gait.name
            ))
        })
    };
    let b1 = (at(h, 0.0)? - at(-h, 0.0)?) / (2.0 * h);
    let b2 = (at(0.0, h)? - at(0.0, -h)?) / (2.0 * h);
    let k1 = (mu_d - open.slope) / (b1 + ratio * b2);
    let update = LandingUpdate {
        k1,
        k2: ratio * k1,
        zeta_star: open.zeta_star,
        ..LandingUpdate::default()
    };
    let closed = measure_map_with(model, gait, &setup, Some(update))?;
    let mut ctl = controller(model, gait, &setup);
    ctl.event = Some(update);
    let x0 = take_off_state(model, gait, open.zeta_star * 1.21);
    let mut config = sim_config(&setup);
    config.steps = 12;
    let sim = RunSim::from_take_off(
        model.clone(),
        config,
        setup.disturbances.clone(),
        x0,
        0.0,
        &mut ctl,
    );
    let (trajectory, _) = sim.run(&mut ctl);
    let zeta = trajectory
        .events
        .iter()
        .filter_map(|e| match e {
            RunEvent::TakeOff { state, .. } => Some(zeta_of(model, state)),
            _ => None,
        })
        .collect();
    Ok(EventReport {
        schema_version: SCHEMA_VERSION,
        gait: gait.name.clone(),
        zeta_star: open.zeta_star,
        mu: open.slope,
        b1,
        b2,
        k1,
        k2: ratio * k1,
        mu_d,
        closed_zeta_star: closed.zeta_star,
        closed_slope: closed.slope,
        zeta,
    })
}

/// Whether `scenario` runs: its gait is a running gait file.
pub fn is_running_scenario(scenario: &crate::control::Scenario) -> bool {
    scenario.gait.as_deref().is_some_and(is_running_gait)
}

/// A scenario of a running gait, as `walker simulate --scenario` and `walker.simulate` run
/// it: its gait, strides (`steps`, 1 to 1000) and `[[push]]`es (by stride or time window);
/// every other field is refused by name, the robot must be RABBIT.
pub fn run_scenario(scenario: &crate::control::Scenario, origin: &str) -> Result<RunningRun> {
    let mut fields = crate::feet::unsupported(scenario);
    if scenario.params.is_some() {
        fields.push("robot/params");
    }

    if !fields.is_empty() {
        return Err(Error::Input(format!(
            "{origin}: {} not yet for a running gait (gait, steps and [[push]] are)",
            fields.join(", ")
        )));
    }
    let strides = scenario.steps;
    if strides == 0 || strides > 1000 {
        return Err(Error::Input(format!(
            "{origin}: steps must be in 1..=1000 for a running gait (got {strides})"
        )));
    }
    let model = Model::rabbit();
    let path = scenario
        .gait
        .as_deref()
        .ok_or_else(|| Error::Input(format!("{origin}: a running scenario names its gait")))?;
    let gait = load_gait(&model, path)?;
    let mut setup = RunSetup {
        strides,
        ..RunSetup::default()
    };
    for p in &scenario.push {
        setup.disturbances.pushes.push(push_of(p)?);
    }
    Ok(run(&model, &gait, &setup, 1.0))
}

/// A running gait design from the command line (book §9.5, §9.8.2.4).
#[derive(Debug, Clone)]
pub struct RunDesignRequest {
    pub spec: crate::control::running::design::RunDesignSpec,
    /// Start from this running gait; by default the shipped one nearest in speed.
    pub from: Option<std::path::PathBuf>,
    pub out: Option<std::path::PathBuf>,
    pub name: Option<String>,
}

/// What a running design found.
#[derive(Debug, Clone, Serialize)]
pub struct RunDesignReport {
    pub schema_version: u32,
    pub converged: bool,
    /// The start: a gait file.
    pub start: String,
    pub name: String,
    pub seconds: f64,
    pub iterations: usize,
    /// The designed gait's statistics (the file's `stats`), when it converged.
    pub stats: Option<serde_json::Value>,
    /// The violated constraints by name when it did not.
    pub violated: Vec<String>,
    pub out: Option<String>,
}

impl fmt::Display for RunDesignReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.converged {
            writeln!(
                f,
                "the running design from {} did not converge:",
                self.start
            )?;
            for v in &self.violated {
                writeln!(f, "  violated: {v}")?;
            }
            return Ok(());
        }
        writeln!(
            f,
            "running gait {} designed from {} in {:.1} s ({} SQP iterations)",
            self.name, self.start, self.seconds, self.iterations
        )?;
        if let Some(s) = &self.stats {
            let num = |k: &str| s.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
            writeln!(
                f,
                "speed {:.3} m/s, stride {:.3} m in {:.3} s, flight {:.0} % ({:.3} s)",
                num("speed_m_s"),
                num("stride_length_m"),
                num("period_s"),
                100.0 * num("flight_fraction"),
                num("flight_time_s")
            )?;
            writeln!(
                f,
                "peak torques {} N m; friction ratio at most {:.3}; cost {:.0} (N m)² s/m; \
                 ζ* = {:.2}, slope {:.4}",
                s.get("peak_torque_nm")
                    .map_or("?".into(), |v| v.to_string()),
                num("max_friction_ratio"),
                num("cost"),
                num("zeta_star"),
                num("slope")
            )?;
        }
        if let Some(out) = &self.out {
            writeln!(f, "written to {out}")?;
        }
        Ok(())
    }
}

/// The shipped running gait nearest to `speed` (from `dir`).
pub fn nearest_gait(
    model: &Model,
    dir: &Path,
    speed: f64,
) -> Option<(std::path::PathBuf, RunGait)> {
    crate::library::GaitLibrary::scan(dir)
        .running
        .into_iter()
        .filter_map(|p| load_gait(model, &p).ok().map(|g| (p, g)))
        .min_by(|a, b| {
            let v = |g: &RunGait| {
                g.stats
                    .as_ref()
                    .and_then(|s| s["speed_m_s"].as_f64())
                    .unwrap_or(f64::INFINITY)
            };
            (v(&a.1) - speed).abs().total_cmp(&(v(&b.1) - speed).abs())
        })
}

/// Designs a running gait; writes it to `out` (atomically) when it converged.
pub fn optimize(
    request: &RunDesignRequest,
    on_iteration: &mut dyn FnMut(&crate::control::design::nlp::Progress),
) -> Result<RunDesignReport> {
    use crate::control::running::design::{RunDesignError, solve, variables_of};
    request
        .spec
        .validate()
        .map_err(|e| Error::Input(e.to_string()))?;
    let model = Model::rabbit();
    let (start, gait) = match &request.from {
        Some(p) => (p.clone(), load_gait(&model, p)?),
        None => crate::feet::gait_dirs()
            .iter()
            .find_map(|dir| nearest_gait(&model, dir, request.spec.speed))
            .ok_or_else(|| {
                Error::Input(format!(
                    "no running gait to start from in {} (give --from)",
                    crate::feet::gait_dirs()
                        .iter()
                        .map(|d| d.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?,
    };
    let start_name = start.display().to_string();
    let name = request
        .name
        .clone()
        .unwrap_or_else(|| format!("run-{:.1}", request.spec.speed));
    match solve(&model, &request.spec, &variables_of(&gait), on_iteration) {
        Ok(mut d) => {
            d.gait.name = name.clone();
            if let Some(out) = &request.out {
                crate::files::write_atomic("--out", out, d.gait.to_json().as_bytes())?;
            }
            Ok(RunDesignReport {
                schema_version: SCHEMA_VERSION,
                converged: true,
                start: start_name,
                name,
                seconds: d.seconds,
                iterations: d.iterations,
                stats: d.gait.stats.clone(),
                violated: Vec::new(),
                out: request.out.as_ref().map(|p| p.display().to_string()),
            })
        }
        Err(RunDesignError::NotConverged { violated, .. }) => Ok(RunDesignReport {
            schema_version: SCHEMA_VERSION,
            converged: false,
            start: start_name,
            name,
            seconds: f64::NAN,
            iterations: 0,
            stats: None,
            violated: violated
                .iter()
                .map(|(c, by)| format!("{} (by {by:.2e})", c.describe()))
                .collect(),
            out: None,
        }),
        Err(e) => Err(Error::Input(e.to_string())),
    }
}
