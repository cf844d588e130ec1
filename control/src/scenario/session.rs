//! A run in progress: the simulator, the controller, and the scenario's timed events applied at
//! their ticks. `walker simulate`, the headless renderer, the window and the basin all run
//! scenarios through a [`Session`], so a run recorded in the window (its inputs logged as
//! events with their ticks, [`Session::apply`]) replays bit for bit anywhere.

use super::event::{Change, Event, EventError};
use super::layers::{StrideMode, StrideSpec};
use super::spec::{Scenario, ScenarioError};
use crate::controllers::lean::Lean;
use crate::controllers::schedule::GaitSchedule;
use crate::controllers::stride::{self, StridePi};
use crate::controllers::timed::Timed;
use crate::controllers::{self};
use crate::gait::Gait;
use crate::gait::library::{self, GaitLibrary};
use crate::gait::phase;
use crate::gait::transition::FrictionCheck;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use walker_physics::kinematics::Pose;
use walker_physics::{
    Controller, HybridSim, InputNoise, Model, Outcome, State, Torques, Trajectory, Vec2,
};
use walker_physics::{Push, PushWindow};

/// At most this many events are logged in one run (64 MiB of 128-byte events; nearly nine
/// minutes of continuous mouse dragging, one event per tick, and drags are seconds long).
/// Beyond, changes still apply but the recording ends at the first one that was not logged.
pub const MAX_LOGGED: usize = 1 << 19;

/// Whether the controller's wall-clock time is kept for every tick (a finite run's statistics),
/// only the latest (a window that runs indefinitely), or not measured (a sweep's runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    EveryTick,
    Latest,
    Off,
}

/// A scenario being run, tick by tick.
/// What drives the motors: the controller, or (after a `residual` or `torques` event) it plus
/// a residual, or torques given directly (a learning agent's action). The last two are clipped
/// to the motor limits (thesis: 75 N m at the hips, 50 at the knees); the controller still
/// sees every impact, so a zero residual is the controller itself while it keeps within them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// The session's controller.
    Controller,
    /// The controller's torques plus these, clipped to the motor limits.
    Residual(Torques),
    /// These torques, clipped to the motor limits.
    Direct(Torques),
}

/// The motor limits of [`Drive`] (N m): thesis §3.6, RABBIT's hip and knee motors.
pub const MOTOR_LIMITS: [f64; 4] = crate::controllers::ctpd::THESIS_LIMITS;

fn clipped(u: Torques) -> Torques {
    Torques::from_fn(|i, _| u[i].clamp(-MOTOR_LIMITS[i], MOTOR_LIMITS[i]))
}

/// The session's controller under a [`Drive`] for one tick.
struct Driven<'a, C> {
    inner: &'a mut C,
    drive: &'a Drive,
}

impl<C: Controller> Controller for Driven<'_, C> {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.control_at(t, x, &Pose::new(&x.q))
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        match self.drive {
            Drive::Controller => self.inner.control_at(t, x, pose),
            Drive::Residual(r) => clipped(self.inner.control_at(t, x, pose) + r),
            Drive::Direct(u) => clipped(*u),
        }
    }

    fn on_impact(&mut self, t: f64, post: &State) {
        self.inner.on_impact(t, post);
    }

    fn fell_back(&self) -> bool {
        !matches!(self.drive, Drive::Direct(_)) && self.inner.fell_back()
    }
}

#[derive(Clone)]
pub struct Session {
    pub sim: HybridSim,
    pub controller: Timed<GaitSchedule>,
    /// The scenario as it was started, without its events.
    scenario: Scenario,
    /// The events of the run: the scenario's, with the window's inputs inserted as they
    /// happen ([`Session::apply`]).
    events: Vec<Event>,
    nominal: Model,
    /// The next scheduled event to apply.
    next: usize,
    /// Simulated time of the first change that did not fit in the event list.
    log_full_at: Option<f64>,
    /// The push held by the last push event.
    held: Vec2,
    /// The plant's torso-mass scale and the input noise (percent) in force.
    torso_mass_scale: f64,
    noise_percent: f64,
    /// The stride-to-stride layer in force.
    stride_mode: StrideMode,
    /// The gait file the controller's schedule ends on (`None`: the built-in thesis gait).
    gait_path: Option<PathBuf>,
    gaits: HashMap<PathBuf, Gait>,
    library: Option<GaitLibrary>,
    /// What drives the motors (`residual`/`torques` events).
    drive: Drive,
    /// The scenario's pushes by phase, waiting for their step and phase.
    armed: Vec<Armed>,
}

/// Whether `a` and `b` are the same gait, whatever their phase mode (a run's setting).
fn same_gait(a: &Gait, b: &Gait) -> bool {
    a.name == b.name
        && a.alpha == b.alpha
        && a.theta_plus == b.theta_plus
        && a.theta_minus == b.theta_minus
        && a.x_minus == b.x_minus
}

/// A push by phase (`[[push]] step, onset_phase, duration`) until it fires.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Armed {
    step: usize,
    onset: f64,
    duration: f64,
    force: Vec2,
    at: walker_physics::PushPoint,
    fired: bool,
}

/// The PI layer of `spec` around `gait`: its direction by the test of book (7.28) on the
/// controller's model, its target the gait's own rate unless given.
fn stride_pi(spec: &StrideSpec, model: &Model, gait: &Gait) -> Result<StridePi, ScenarioError> {
    let unusable = |why: &str| ScenarioError::Value {
        field: "stride (--stride pi)",
        expected: "a gait with a coefficient that passes the test of book (7.28)",
        value: format!("{}: {why}", gait.name),
    };
    let d = stride::direction_cached(model, gait)
        .ok_or_else(|| unusable("it does not walk a step from its own fixed point"))?;
    let chosen = match spec.coefficient {
        None => d
            .choose(spec.kp, spec.ki)
            .map(|c| c.0)
            .ok_or_else(|| unusable("no coefficient's derivatives share a sign"))?,
        Some([output, k]) => *d
            .candidates
            .iter()
            .find(|c| c.output == output && c.k == k)
            .filter(|c| c.admissible())
            .ok_or_else(|| unusable("the coefficient asked for fails the test"))?,
    };
    let delta = stride::delta_alpha(&chosen);
    Ok(StridePi::new(
        spec.kp,
        spec.ki,
        spec.speed_target.unwrap_or(d.rate),
        spec.from_step,
        gait.alpha,
        delta,
    ))
}

/// Puts the stride-to-stride layers of `spec` on `schedule` (replacing any), around the gait
/// it walks. `step_start`: when the step under way began, if it began at an impact the layer
/// saw (a run's start); `None` mid-step, and a PI layer then first measures the next full step.
/// `library`: the library's gaits, slowest first (read only for a library layer).
fn install_stride(
    schedule: &mut GaitSchedule,
    spec: &StrideSpec,
    model: &Model,
    step_start: Option<f64>,
    library: Vec<Gait>,
) -> Result<(), ScenarioError> {
    schedule.clear_stride();
    let gait = schedule.gait().clone();
    let mode = spec.mode;
    if mode.pi() {
        schedule.set_stride(stride_pi(spec, model, &gait)?.restarted(step_start));
    }
    if mode.library() {
        // The run's own gait is a candidate too: undisturbed, it stays on it.
        let mut gaits: Vec<Gait> = library
            .into_iter()
            .filter(|g| g.name != gait.name)
            .collect();
        gaits.push(gait.clone());
        if gaits.len() < 2 {
            return Err(ScenarioError::Value {
                field: "stride (--stride library)",
                expected: "a gait library",
                value: format!("none in {}/", library::default_dir().display()),
            });
        }
        let mut adapt = stride::LibraryAdaptation::new(model, gaits.clone());
        if mode.pi() {
            // Each library gait's own PI layer, its direction found now (cached per process),
            // so that an impact never waits for it. The target is the run's.
            let each = StrideSpec {
                speed_target: Some(match spec.speed_target {
                    Some(v) => v,
                    None => schedule.stride().map_or(0.0, |p| p.target),
                }),
                from_step: 0,
                ..spec.clone()
            };
            for g in &gaits {
                adapt.set_pi(&g.name, stride_pi(&each, model, g)?);
            }
        }
        schedule.set_adaptation(adapt);
    }
    Ok(())
}

impl Session {
    /// Builds `scenario` (validated, its events included: an unreadable gait or a speed the
    /// library lacks is an error naming the event) and stands at t = 0.
    pub fn new(scenario: &Scenario, timing: Timing) -> Result<Session, ScenarioError> {
        Session::with_gait(scenario, scenario.load_gait()?, timing)
    }

    /// [`Session::new`] with the gait already loaded (sweeps load it once).
    pub fn with_gait(
        scenario: &Scenario,
        gait: Gait,
        timing: Timing,
    ) -> Result<Session, ScenarioError> {
        let setup = scenario.build_with_gait(gait)?;
        let mut schedule = GaitSchedule::around(
            setup.controller,
            &scenario.controller,
            &setup.nominal,
            &setup.gait,
            &scenario.mpc,
        );
        // Where the ground's cone is enforced, the transition steps respect it too (and a
        // gentler step replacing one that would slip, the motors' limits).
        schedule.set_friction_check(scenario.enforce_friction.then(|| {
            FrictionCheck::new(scenario.sim_config().mu).with_motors(Torques::from(MOTOR_LIMITS))
        }));
        schedule.set_lean(
            scenario
                .lean
                .enabled
                .then(|| Lean::new(&setup.nominal, scenario.lean)),
        );
        let controller = match timing {
            Timing::EveryTick => Timed::recording(schedule),
            Timing::Latest => Timed::latest(schedule),
            Timing::Off => Timed::untimed(schedule),
        };
        let mut session = Session {
            sim: setup.sim,
            controller,
            scenario: Scenario {
                events: Vec::new(),
                ..scenario.clone()
            },
            events: scenario.events.clone(),
            nominal: setup.nominal,
            next: 0,
            log_full_at: None,
            held: Vec2::zeros(),
            torso_mass_scale: scenario.torso_mass_scale,
            noise_percent: scenario.noise_percent,
            stride_mode: scenario.stride.mode,
            gait_path: scenario.gait.clone(),
            gaits: (scenario.gait.iter())
                .map(|p| (p.clone(), setup.gait.clone()))
                .collect(),
            library: None,
            drive: Drive::Controller,
            armed: scenario
                .push
                .iter()
                .filter_map(|p| {
                    Some(Armed {
                        step: p.step?,
                        onset: p.onset_phase?,
                        duration: p.duration?,
                        force: Vec2::new(p.force, p.vertical),
                        at: p.at,
                        fired: false,
                    })
                })
                .collect(),
        };
        session.install_stride(&scenario.stride, Some(0.0))?;
        session.check_events(&setup.gait)?;
        Ok(session)
    }

    /// Resolves every event that needs the disk or a model (gait files, library speeds,
    /// controllers with the scenario's `[mpc]` options) before the run starts.
    fn check_events(&mut self, gait: &Gait) -> Result<(), ScenarioError> {
        for (index, e) in self.events.clone().iter().enumerate() {
            let err = |field, message: String| {
                ScenarioError::Event(EventError {
                    index,
                    field: Some(field),
                    message,
                })
            };
            for change in e.changes() {
                match &change {
                    Change::Gait(p) => {
                        self.load(p).map_err(|m| err("gait", m))?;
                    }
                    Change::Speed(v) => {
                        // Planned when it applies, from the gait walked then: every library
                        // gait may be on the way.
                        self.library_speed(*v).map_err(|m| err("speed", m))?;
                    }
                    Change::Controller(name) => {
                        controllers::build_with(name, &self.nominal, gait, &self.scenario.mpc)
                            .map_err(|e| err("controller", e.to_string()))?;
                    }
                    Change::Stride(mode) => {
                        // On the starting gait: a layer the run's gait cannot take fails now.
                        let spec = StrideSpec {
                            mode: *mode,
                            ..self.scenario.stride.clone()
                        };
                        if mode.library() {
                            // Read once, here, not by the trial only.
                            self.library_gaits();
                        }
                        self.clone()
                            .install_stride(&spec, None)
                            .map_err(|e| err("stride", e.to_string()))?;
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }

    /// Puts the stride-to-stride layers of `spec` on the controller ([`install_stride`]).
    fn install_stride(
        &mut self,
        spec: &StrideSpec,
        step_start: Option<f64>,
    ) -> Result<(), ScenarioError> {
        let library = if spec.mode.library() {
            self.library_gaits()
        } else {
            Vec::new()
        };
        install_stride(
            &mut self.controller.inner,
            spec,
            &self.nominal,
            step_start,
            library,
        )?;
        self.stride_mode = spec.mode;
        Ok(())
    }

    /// The library's gaits, slowest first, each loaded once and kept (so that the gait a
    /// library layer chooses has a file, [`Session::gait_path`]).
    fn library_gaits(&mut self) -> Vec<Gait> {
        let lib = self.scanned_library().clone();
        lib.speeds
            .iter()
            .filter_map(|g| self.load(&g.path).ok().cloned())
            .collect()
    }

    /// The gait library of [`library::default_dir`], read once.
    fn scanned_library(&mut self) -> &GaitLibrary {
        self.library
            .get_or_insert_with(|| GaitLibrary::scan(&library::default_dir()))
    }

    /// The gait file `path`, loaded once and kept.
    fn load(&mut self, path: &Path) -> Result<&Gait, String> {
        if !self.gaits.contains_key(path) {
            let gait = Gait::load(path).map_err(|e| e.to_string())?;
            self.gaits.insert(path.to_path_buf(), gait);
        }
        Ok(&self.gaits[path])
    }

    /// The library gait of `speed` (its index among the library's speeds), with every
    /// library gait loaded.
    fn library_speed(&mut self, speed: f64) -> Result<usize, String> {
        let lib = self.scanned_library().clone();
        let to = lib.at_speed(speed).ok_or_else(|| {
            format!(
                "no gait of {speed} m/s in the library {}/ (speeds: {})",
                library::DEFAULT_DIR,
                lib.speed_list()
            )
        })?;
        for g in &lib.speeds {
            self.load(&g.path)?;
        }
        Ok(to)
    }

    /// The position among the library's speeds of the gait the walker is on (during a
    /// transition step, the gait it is entering), if it is a library gait: whatever put it
    /// there (the run's start, a request, the library layer).
    fn walked_library_gait(&self) -> Option<usize> {
        let walked = self.controller.inner.gait();
        let lib = self.library.as_ref()?;
        lib.speeds.iter().position(|g| {
            self.gaits
                .get(&g.path)
                .is_some_and(|l| same_gait(l, walked))
        })
    }

    /// The gait files a gait or speed change asks for, in order: a speed is planned one
    /// library gait per step from the gait the walker is on (not from an earlier request's
    /// target). Each is loaded (and kept).
    fn requested_paths(&mut self, change: &Change) -> Result<Vec<PathBuf>, String> {
        match change {
            Change::Gait(p) => {
                self.load(p)?;
                Ok(vec![p.clone()])
            }
            Change::Speed(v) => {
                let to = self.library_speed(*v)?;
                let from = self.walked_library_gait();
                let lib = self.library.as_ref().expect("scanned by library_speed");
                Ok(lib.steps_between(from, to))
            }
            _ => Ok(Vec::new()),
        }
    }

    /// The scenario the session runs, without its events ([`Session::events`]).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The push (N) the last push event holds.
    pub fn held_push(&self) -> Vec2 {
        self.held
    }

    /// The gait file the controller's schedule ends on, whatever chose it (the run's start, a
    /// `gait` or `speed` request, the library layer); `None`: the thesis gait.
    pub fn gait_path(&self) -> Option<&Path> {
        let target = self.controller.inner.target_gait();
        let holds = |p: &Path| self.gaits.get(p).is_some_and(|g| same_gait(g, target));
        if let Some(p) = self.gait_path.as_deref().filter(|p| holds(p)) {
            return Some(p);
        }
        let library = self.library.iter().flat_map(|l| &l.speeds);
        library
            .map(|g| g.path.as_path())
            .chain(self.scenario.gait.as_deref())
            .find(|p| holds(p))
    }

    /// The plant's torso-mass scale in force.
    pub fn torso_mass_scale(&self) -> f64 {
        self.torso_mass_scale
    }

    /// The input noise in force, percent.
    pub fn noise_percent(&self) -> f64 {
        self.noise_percent
    }

    /// The stride-to-stride layer in force: a PI layer alone ends at a gait switch (its `α*`
    /// is the gait it was put on), and then none is.
    pub fn stride_mode(&self) -> StrideMode {
        match self.stride_mode {
            StrideMode::Pi if self.controller.inner.stride().is_none() => StrideMode::Off,
            mode => mode,
        }
    }

    /// Whether the lean layer is on.
    pub fn leaning(&self) -> bool {
        self.controller.inner.lean().is_some()
    }

    /// The nominal model the controllers use.
    pub fn nominal(&self) -> &Model {
        &self.nominal
    }

    /// The events of the run: those applied so far (scheduled ones at their scheduled time,
    /// [`Session::apply`]'s at their tick) and those still to come.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// One control period: the events due at this tick (those at or before the simulation
    /// time, in order), then the simulator's tick. Returns the outcome once the run has ended
    /// (by a fall, its steps, or its `duration`).
    pub fn tick(&mut self) -> Option<Outcome> {
        if let Some(o) = self.sim.outcome() {
            return Some(o);
        }
        if self.scenario.duration.is_some_and(|d| self.sim.time() >= d) {
            return Some(self.sim.end());
        }
        self.apply_due();
        self.fire_armed();
        if self.drive == Drive::Controller {
            return self.sim.tick(&mut self.controller, self.held);
        }
        let mut driven = Driven {
            inner: &mut self.controller,
            drive: &self.drive,
        };
        self.sim.tick(&mut driven, self.held)
    }

    /// Starts the pushes by phase whose step has come and whose phase s has been reached (or
    /// whose step has ended first): each becomes a time window from this tick.
    fn fire_armed(&mut self) {
        if self.armed.iter().all(|a| a.fired) {
            return;
        }
        let (t, step) = (self.sim.time(), self.sim.step());
        let gait = self.controller.inner.following();
        let s = gait.normalised_phase(phase(&self.sim.state().q));
        for a in self.armed.iter_mut().filter(|a| !a.fired) {
            if step > a.step || (step == a.step && s >= a.onset) {
                a.fired = true;
                self.sim.disturbances.pushes.push(Push {
                    force: a.force,
                    window: PushWindow::Time {
                        start: t,
                        end: t + a.duration,
                    },
                    at: a.at,
                });
            }
        }
    }

    /// What drives the motors now.
    pub fn drive(&self) -> Drive {
        self.drive
    }

    /// Runs to the end.
    pub fn run(mut self) -> (Trajectory, Outcome) {
        loop {
            if let Some(outcome) = self.tick() {
                return (self.sim.trajectory, outcome);
            }
        }
    }

    /// Applies the scheduled events due at this tick (at or before the simulation time), in
    /// order.
    fn apply_due(&mut self) {
        while let Some(e) = self.events.get(self.next)
            && e.t <= self.sim.time()
        {
            self.next += 1;
            for change in e.clone().changes() {
                // Checked when the session was built: a failure cannot happen here.
                let _ = self.change(&change);
            }
        }
    }

    /// Applies `change` now (before the next tick, after the scheduled events due at it) and
    /// adds it to the run's events at the tick's time: the window's inputs (once the run has
    /// ended, it is not logged). An unreadable gait or a missing library speed is an error and
    /// changes nothing.
    pub fn apply(&mut self, change: Change) -> Result<(), String> {
        self.apply_due();
        self.change(&change)?;
        let now = self.sim.time();
        if self.sim.outcome().is_some() {
            // The run has ended (a fall leaves the clock at the falling tick): the change
            // cannot act on it, and logged at that time it would act on the falling tick of
            // the replay.
            return Ok(());
        }
        if self.events.len() < MAX_LOGGED && self.log_full_at.is_none() {
            self.events.insert(self.next, Event::at(now, change));
            self.next += 1;
        } else {
            self.log_full_at.get_or_insert(now);
        }
        Ok(())
    }

    fn change(&mut self, change: &Change) -> Result<(), String> {
        match change {
            Change::Push(f) => self.held = *f,
            Change::Residual(u) => self.drive = Drive::Residual(Torques::from(*u)),
            Change::Torques(u) => self.drive = Drive::Direct(Torques::from(*u)),
            Change::TorsoMassScale(v) => {
                self.sim.plant = self
                    .scenario
                    .plant
                    .model(self.nominal.params, *v)
                    .map_err(|e| e.to_string())?;
                self.torso_mass_scale = *v;
            }
            Change::NoisePercent(v) => {
                self.sim.disturbances.noise =
                    (*v > 0.0).then(|| InputNoise::new(*v, self.scenario.seed));
                self.noise_percent = *v;
            }
            Change::Controller(name) => self
                .controller
                .inner
                .switch_controller(name)
                .map_err(|e| e.to_string())?,
            Change::Stride(mode) => {
                let spec = StrideSpec {
                    mode: *mode,
                    ..self.scenario.stride.clone()
                };
                self.install_stride(&spec, None)
                    .map_err(|e| e.to_string())?;
            }
            Change::Lean(on) => {
                let lean = on.then(|| Lean::new(&self.nominal, self.scenario.lean));
                self.controller.inner.set_lean(lean);
            }
            Change::Gait(_) | Change::Speed(_) => {
                let paths = self.requested_paths(change)?;
                let gaits = paths.iter().map(|p| self.gaits[p].clone()).collect();
                self.controller.inner.request_via(gaits);
                self.gait_path = paths.last().cloned();
            }
        }
        Ok(())
    }

    /// The run so far as a scenario that replays it bit for bit: the starting scenario with
    /// its events (those applied, the window's inputs among them, and those to come) and a
    /// `duration` that ends it here (unless it has ended by itself), or where the event list
    /// filled up ([`MAX_LOGGED`]).
    pub fn recording(&self) -> Scenario {
        // A run that has ended ends by itself in the replay too (the tick that falls leaves
        // the clock where it was, so a duration would stop the replay a tick early).
        let until = match (self.log_full_at, self.sim.outcome()) {
            (Some(t), _) => Some(t),
            (None, Some(_)) => self.scenario.duration,
            (None, None) => Some(self.sim.time()),
        };
        Scenario {
            events: self.events.clone(),
            duration: until,
            ..self.scenario.clone()
        }
    }

    /// A copy of the session without its samples and its events (the timeline keeps one every
    /// second; [`Session::rewind`] takes the events from the run it branches).
    pub fn snapshot(&self) -> Session {
        Session {
            sim: self.sim.clone_without_record(),
            controller: self.controller.clone(),
            scenario: self.scenario.clone(),
            events: Vec::new(),
            nominal: self.nominal.clone(),
            next: self.next,
            log_full_at: self.log_full_at,
            held: self.held,
            torso_mass_scale: self.torso_mass_scale,
            noise_percent: self.noise_percent,
            stride_mode: self.stride_mode,
            gait_path: self.gait_path.clone(),
            gaits: self.gaits.clone(),
            library: self.library.clone(),
            drive: self.drive,
            armed: self.armed.clone(),
        }
    }

    /// Branches the run at simulation time `at` from `snapshot` (taken at or before `at`, from
    /// this run or a branch it shares the past before `at` with): the run's events before
    /// `at` are kept (the scenario's own and the window's inputs alike; and those the
    /// snapshot had applied), every later one is discarded, the session is re-simulated from the snapshot up to the first tick at or
    /// after `at`, and the samples and impacts recorded before `at` are kept. Deterministic,
    /// so the state reached is the one the run had there, and [`Session::recording`] replays
    /// the branch bit for bit.
    pub fn rewind(&mut self, snapshot: &Session, at: f64) {
        let mut branch = snapshot.clone();
        // The snapshot holds no events (one is kept every second); the run's own list has them
        // all, the scenario's and the inputs in the order they applied. The snapshot had
        // applied the first `snapshot.next`, at or before its time: those stay (an input at
        // the very tick of the snapshot, before it was taken, among them).
        assert!(
            snapshot.next <= self.events.len(),
            "a snapshot of another run: it applied {} events, this run has {}",
            snapshot.next,
            self.events.len()
        );
        let kept = self.events.partition_point(|e| e.t < at).max(snapshot.next);
        branch.events = self.events[..kept].to_vec();
        branch.log_full_at = self.log_full_at.filter(|t| *t < at);
        while branch.sim.outcome().is_none() && branch.sim.time() < at {
            if branch.tick().is_some() {
                break;
            }
        }
        // What was recorded before the branch's present (the tick it stands at is still to
        // come, unless the run had fallen there, the fall's sample then being the last).
        let (end, fell) = (branch.sim.time(), branch.sim.outcome().is_some());
        let mut record = std::mem::take(&mut self.sim.trajectory);
        record.samples.truncate(
            record
                .samples
                .partition_point(|s| s.t < end || (fell && s.t == end)),
        );
        record
            .impacts
            .truncate(record.impacts.partition_point(|i| i.t <= end));
        branch.sim.trajectory = record;
        *self = branch;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::spec::{PlantScale, PushSpec};

    fn samples(scenario: &Scenario) -> (Trajectory, Outcome) {
        Session::new(scenario, Timing::Latest).unwrap().run()
    }

    /// A `[[push]]` window and the pair of push events that opens and closes it act at the
    /// same ticks with the same force: the same trajectory, bit for bit.
    #[test]
    fn a_push_window_and_its_pair_of_events_give_the_same_bits() {
        let base = Scenario {
            steps: 4,
            ..Scenario::default()
        };
        let window = Scenario {
            push: vec![PushSpec {
                force: 35.0,
                vertical: -5.0,
                step: None,
                start: Some(0.25),
                end: Some(0.45),
                ..PushSpec::default()
            }],
            ..base.clone()
        };
        let events = Scenario {
            events: vec![
                Event::at(0.25, Change::Push(Vec2::new(35.0, -5.0))),
                Event::at(0.45, Change::Push(Vec2::zeros())),
            ],
            ..base.clone()
        };
        let (a, oa) = samples(&window);
        let (b, ob) = samples(&events);
        assert_eq!(oa, ob);
        assert!(a.samples.iter().any(|s| s.push.x == 35.0));
        assert_eq!(a.samples.len(), b.samples.len());
        assert!(a.samples == b.samples, "trajectories differ");
        assert!(a.impacts == b.impacts);
        // And the push did something: the undisturbed run differs.
        let (c, _) = samples(&base);
        assert!(c.samples != a.samples);
    }

    /// A zero residual is the controller while it keeps within the motor limits (`ctpd-sat`
    /// does), and `torques` drive the motors with exactly the torques given, clipped.
    #[test]
    fn residual_and_torque_events_drive_the_motors() {
        let base = Scenario {
            controller: "ctpd-sat".into(),
            steps: 3,
            ..Scenario::default()
        };
        let residual = Scenario {
            events: vec![Event::at(0.0, Change::Residual([0.0; 4]))],
            ..base.clone()
        };
        let (a, oa) = samples(&base);
        let (b, ob) = samples(&residual);
        assert_eq!(oa, ob);
        assert!(a.samples == b.samples, "a zero residual changed the run");
        let driven = Scenario {
            events: vec![
                Event::at(0.0, Change::Residual([5.0, 0.0, 0.0, 0.0])),
                Event::at(0.1, Change::Torques([10.0, -200.0, 3.0, 60.0])),
            ],
            ..base
        };
        let (c, _) = samples(&driven);
        // The first tick starts from the same state: its torque is the controller's plus 5.
        assert_eq!(
            c.samples[0].u[0],
            (a.samples[0].u[0] + 5.0).clamp(-75.0, 75.0)
        );
        assert_eq!(c.samples[0].u[1], a.samples[0].u[1]);
        let held = c.samples.iter().find(|s| s.t >= 0.1).unwrap();
        assert_eq!(held.u.as_slice(), &[10.0, -75.0, 3.0, 50.0]);
    }

    /// A push by phase starts at the first tick of its step whose phase reaches the onset and
    /// is then the time window from that tick: the same bits as that window written out.
    #[test]
    fn a_push_by_phase_starts_where_the_phase_is_reached() {
        let by_phase = Scenario {
            steps: 4,
            push: vec![PushSpec {
                force: 40.0,
                step: Some(0),
                onset_phase: Some(0.5),
                duration: Some(0.2),
                ..PushSpec::default()
            }],
            ..Scenario::default()
        };
        by_phase.validate().unwrap();
        let (a, oa) = samples(&by_phase);
        let gait = by_phase.load_gait().unwrap();
        let s = |q: &walker_physics::Config| gait.normalised_phase(phase(q));
        let first = a.samples.iter().position(|x| x.push.x != 0.0).unwrap();
        assert_eq!(a.samples[first].step, 0);
        assert!(s(&a.samples[first].state.q) >= 0.5);
        assert!(s(&a.samples[first - 1].state.q) < 0.5);
        let start = a.samples[first].t;
        let window = Scenario {
            push: vec![PushSpec {
                force: 40.0,
                start: Some(start),
                end: Some(start + 0.2),
                ..PushSpec::default()
            }],
            ..by_phase.clone()
        };
        let (b, ob) = samples(&window);
        assert_eq!(oa, ob);
        assert!(
            a.samples == b.samples,
            "the phase push is not its time window"
        );
        let bad = Scenario {
            push: vec![PushSpec {
                onset_phase: Some(1.5),
                ..by_phase.push[0].clone()
            }],
            ..by_phase
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("push.onset_phase")
        );
    }

    /// An event applies at the first tick at or after its time, and only from then on.
    #[test]
    fn events_apply_at_the_first_tick_at_or_after_their_time() {
        let scenario = Scenario {
            steps: 2,
            events: vec![
                Event::at(0.1004, Change::TorsoMassScale(2.0)),
                Event::at(0.2, Change::NoisePercent(10.0)),
                Event::at(0.3, Change::Controller("ctpd-sat".into())),
            ],
            ..Scenario::default()
        };
        let mut s = Session::new(&scenario, Timing::Latest).unwrap();
        while s.sim.time() < 0.1004 {
            s.tick();
        }
        assert_eq!(
            s.torso_mass_scale(),
            1.0,
            "not before the tick at or after t"
        );
        s.tick();
        assert_eq!(s.torso_mass_scale(), 2.0);
        assert_eq!(
            s.sim.plant.params.torso.mass,
            2.0 * s.nominal().params.torso.mass
        );
        while s.sim.time() < 0.35 {
            s.tick();
        }
        assert_eq!(s.noise_percent(), 10.0);
        assert_eq!(s.controller.inner.name(), "ctpd-sat");
    }

    /// The recording of a run replays it: the window's inputs (here, applied by hand between
    /// ticks) and the scheduled events, written as TOML and read back.
    #[test]
    fn a_recording_written_as_toml_replays_bit_for_bit() {
        let scenario = Scenario {
            steps: 100,
            noise_percent: 3.0,
            seed: 9,
            events: vec![Event::at(0.3, Change::NoisePercent(8.0))],
            ..Scenario::default()
        };
        let mut s = Session::new(&scenario, Timing::Latest).unwrap();
        for k in 0..1500 {
            if (200..400).contains(&k) {
                s.apply(Change::Push(Vec2::new(0.1 * k as f64 / 7.0, -1.0 / 3.0)))
                    .unwrap();
            }
            if k == 400 {
                s.apply(Change::Push(Vec2::zeros())).unwrap();
                s.apply(Change::TorsoMassScale(1.25)).unwrap();
            }
            s.tick();
        }
        let recording = s.recording();
        assert_eq!(recording.events.len(), 200 + 2 + 1);
        let text = recording.to_toml().unwrap();
        let back = Scenario::parse(&text).unwrap();
        assert_eq!(back, recording);
        let (replay, outcome) = samples(&back);
        assert_eq!(
            outcome,
            Outcome::Walked {
                steps: s.sim.step()
            }
        );
        assert!(replay.samples == s.sim.trajectory.samples, "replay differs");
    }

    /// The event list is bounded: past [`MAX_LOGGED`] events, changes still apply but the
    /// recording ends at the first one it could not hold, and replays exactly to there.
    #[test]
    fn a_full_event_list_ends_the_recording_where_it_filled() {
        let scenario = Scenario {
            steps: 100_000,
            ..Scenario::default()
        };
        let mut s = Session::new(&scenario, Timing::Latest).unwrap();
        let mut k = 0u64;
        let mut full_at = None;
        while full_at.is_none() {
            // Tiny pushes that change every call, several per tick (a drag at 1 kHz logs
            // one per tick; this fills the list without simulating 2^19 ticks).
            for _ in 0..64 {
                k += 1;
                s.apply(Change::Push(Vec2::new(1e-9 * (k % 1000) as f64, 0.0)))
                    .unwrap();
            }
            if s.events().len() == MAX_LOGGED && full_at.is_none() {
                full_at = Some(s.sim.time());
            }
            s.tick();
        }
        s.apply(Change::Push(Vec2::new(30.0, 0.0))).unwrap();
        assert_eq!(
            s.held_push(),
            Vec2::new(30.0, 0.0),
            "the change still applies"
        );
        assert_eq!(s.events().len(), MAX_LOGGED);
        let recording = s.recording();
        assert!(recording.duration.unwrap() <= s.sim.time());
        assert!(recording.events.len() == MAX_LOGGED);
        assert!(std::mem::size_of::<Event>() * MAX_LOGGED <= 64 << 20);
    }

    /// Runs `s` to simulated time `t`.
    fn run_to(s: &mut Session, t: f64) {
        while s.sim.time() < t && s.tick().is_none() {}
    }

    /// The recording of `s` replays it: written as TOML, read back and run, the same samples
    /// and impacts, bit for bit.
    fn assert_replays(s: &Session) {
        let recording = s.recording();
        let back = Scenario::parse(&recording.to_toml().unwrap()).unwrap();
        assert_eq!(back, recording);
        let (replay, _) = samples(&back);
        assert_eq!(replay.samples.len(), s.sim.trajectory.samples.len());
        assert!(
            replay.samples == s.sim.trajectory.samples,
            "the replay differs from the run"
        );
        assert!(replay.impacts == s.sim.trajectory.impacts);
    }

    /// Issue #25, point 9, as the window hits it: a push at 0.5 s released at 0.6 s, a
    /// snapshot at 1.0 s, the run to 2.0 s, back to 1.5 s, and a new push. The branch keeps
    /// the two logged events (it had none, and the push panicked: "insertion index (is 2)
    /// should be <= len (is 0)"), and the scenario's own events before the rewind point (its
    /// noise at 0.3 s); the events after it (a scheduled mass change at 1.8 s, the inputs
    /// after 1.5 s) are gone; the recording replays the branch bit for bit.
    #[test]
    fn a_rewind_keeps_the_events_before_it_and_takes_new_inputs() {
        let scenario = Scenario {
            steps: 1000,
            seed: 4,
            events: vec![
                Event::at(0.3, Change::NoisePercent(4.0)),
                Event::at(1.8, Change::TorsoMassScale(1.3)),
            ],
            ..Scenario::default()
        };
        let mut s = Session::new(&scenario, Timing::Latest).unwrap();
        run_to(&mut s, 0.5);
        s.apply(Change::Push(Vec2::new(30.0, 0.0))).unwrap();
        run_to(&mut s, 0.6);
        s.apply(Change::Push(Vec2::zeros())).unwrap();
        run_to(&mut s, 1.0);
        let snapshot = s.snapshot();
        run_to(&mut s, 1.6);
        s.apply(Change::Push(Vec2::new(-20.0, 0.0))).unwrap();
        run_to(&mut s, 2.0);
        assert_eq!(s.events().len(), 5);
        assert_eq!(s.torso_mass_scale(), 1.3);
        s.rewind(&snapshot, 1.5);
        assert!(s.sim.time() >= 1.5 && s.sim.time() < 1.5 + 1.001e-3);
        let kept: Vec<f64> = s.events().iter().map(|e| e.t).collect();
        assert_eq!(kept.len(), 3, "{kept:?}");
        assert!(kept[0] == 0.3 && kept[1] >= 0.5 && kept[2] >= 0.6 && kept[2] < 0.602);
        assert_eq!(s.noise_percent(), 4.0);
        assert_eq!(s.torso_mass_scale(), 1.0, "the mass event at 1.8 s is gone");
        assert!(s.sim.trajectory.samples.last().unwrap().t < 1.5);
        assert_eq!(s.sim.trajectory.samples.first().unwrap().t, 0.0);
        s.apply(Change::Push(Vec2::new(25.0, 5.0))).unwrap();
        run_to(&mut s, 1.7);
        s.apply(Change::Push(Vec2::zeros())).unwrap();
        run_to(&mut s, 2.5);
        assert_eq!(s.events().len(), 5);
        assert!(s.sim.outcome().is_none());
        assert_replays(&s);
    }

    /// A snapshot taken at the tick of an input (after it applied) and a rewind to exactly
    /// that tick: the input stays, since the snapshot's state holds it.
    #[test]
    fn a_rewind_to_a_snapshots_own_tick_keeps_what_it_applied() {
        let mut s = Session::new(&Scenario::default(), Timing::Latest).unwrap();
        run_to(&mut s, 0.4);
        s.apply(Change::TorsoMassScale(1.4)).unwrap();
        let snapshot = s.snapshot();
        let at = s.sim.time();
        run_to(&mut s, 0.9);
        s.rewind(&snapshot, at);
        assert_eq!(s.events().len(), 1);
        assert_eq!(s.torso_mass_scale(), 1.4);
        run_to(&mut s, 1.2);
        assert_replays(&s);
    }

    /// Issue #25, point 10: the plant is built in one place, so a mass event (the window's
    /// slider) keeps the `[plant]` link scales of book §7.4.3, the params file and the noise.
    /// Before, `torso_mass_scale = 1.0` gave back the nominal plant (torso 12.0 kg, femur
    /// 6.8 kg) of RABBIT's parameters, not the file's.
    #[test]
    fn a_mass_event_keeps_every_other_plant_setting() {
        let params = PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../assets/params/rabbit-book.toml"
        ));
        let scenario = Scenario {
            plant: PlantScale {
                torso: 1.1,
                femur: 0.9,
                tibia: 1.1,
            },
            params: Some(params),
            noise_percent: 3.0,
            seed: 7,
            ..Scenario::default()
        };
        let file = scenario.load_params().unwrap();
        assert_ne!(
            file,
            walker_physics::Params::RABBIT,
            "a params file of its own"
        );
        let mut s = Session::new(&scenario, Timing::Latest).unwrap();
        let built = s.sim.plant.params;
        assert_eq!(built.torso.mass, file.torso.mass * 1.1);
        assert_eq!(built.femur.mass, file.femur.mass * 0.9);
        run_to(&mut s, 0.2);
        s.apply(Change::TorsoMassScale(1.0)).unwrap();
        assert_eq!(s.sim.plant.params, built, "1.0 is the scenario's own plant");
        s.apply(Change::TorsoMassScale(2.0)).unwrap();
        let p = s.sim.plant.params;
        assert_eq!(p.torso.mass, file.torso.mass * 1.1 * 2.0);
        assert_eq!(p.torso.inertia, file.torso.inertia * 1.1);
        let only_the_torso_mass = walker_physics::Params {
            torso: walker_physics::params::Link {
                mass: built.torso.mass * 2.0,
                ..built.torso
            },
            ..built
        };
        assert_eq!(p, only_the_torso_mass);
        assert_eq!(p.friction, file.friction, "the file's joint friction");
        // The same plant as a scenario that starts with that mass.
        let heavy = Scenario {
            torso_mass_scale: 2.0,
            ..scenario.clone()
        };
        assert_eq!(heavy.build().unwrap().sim.plant.params, p);
        assert_eq!(s.noise_percent(), 3.0);
        assert!(s.sim.disturbances.noise.is_some());
        assert_eq!(
            s.nominal().params,
            file,
            "the controller keeps the file's model"
        );
    }

    fn library_gait(speed: &str) -> Option<PathBuf> {
        Some(library::default_dir().join(format!("hzd-{speed}.json")))
    }

    /// The gaits walked, step by step (during a transition step, the gait entered), until
    /// step `steps`; the run must not fall.
    fn gaits_walked(s: &mut Session, steps: usize) -> Vec<String> {
        let mut walked = vec![s.controller.inner.gait().name.clone()];
        while s.sim.step() < steps {
            assert!(s.tick().is_none(), "fell: {:?}", s.sim.outcome());
            let now = &s.controller.inner.gait().name;
            if walked.last() != Some(now) {
                walked.push(now.clone());
            }
        }
        walked
    }

    /// The library's names for the speeds, in order.
    fn names(speeds: &[&str]) -> Vec<String> {
        speeds.iter().map(|v| format!("hzd-{v}")).collect()
    }

    /// Issue #25, point 14: a speed request is planned from the gait being walked, not from
    /// an earlier request's target. Two requests before the next impact: from `hzd-0.5`,
    /// `speed 0.9` then `speed 0.6` walks 0.5 → 0.6 (it went to `hzd-0.8` first, three
    /// library gaits in one step, then down); `1.2` then `1.1` walks up one library gait per
    /// step (it jumped 0.5 → 1.1 in one).
    #[test]
    fn two_speed_requests_plan_the_second_from_the_gait_walked() {
        let start = Scenario {
            gait: library_gait("0.5"),
            steps: 1000,
            ..Scenario::default()
        };
        for (first, second, expected) in [
            (0.9, 0.6, names(&["0.5", "0.6"])),
            (
                1.2,
                1.1,
                names(&["0.5", "0.6", "0.7", "0.8", "0.9", "1.0", "1.1"]),
            ),
        ] {
            let mut s = Session::new(&start, Timing::Off).unwrap();
            run_to(&mut s, 0.1);
            s.apply(Change::Speed(first)).unwrap();
            run_to(&mut s, 0.2);
            s.apply(Change::Speed(second)).unwrap();
            assert_eq!(s.sim.step(), 0, "both before the first impact");
            let walked = gaits_walked(&mut s, 12);
            assert_eq!(walked, expected, "{first} then {second}");
            assert_eq!(s.gait_path(), library_gait(&format!("{second}")).as_deref());
            // And as events in a scenario file: the same run.
            let events = Scenario {
                events: vec![
                    Event::at(0.1, Change::Speed(first)),
                    Event::at(0.2, Change::Speed(second)),
                ],
                ..start.clone()
            };
            let mut e = Session::new(&events, Timing::Off).unwrap();
            assert_eq!(gaits_walked(&mut e, 12), expected);
            assert!(e.sim.trajectory.samples == s.sim.trajectory.samples);
        }
    }

    /// A request during a transition step plans from the gait the step enters: on the way
    /// from 0.5 to 0.9, asking for 0.6 in the step 0.5 → 0.6 ends there.
    #[test]
    fn a_request_during_a_transition_plans_from_the_gait_it_enters() {
        let mut s = Session::new(
            &Scenario {
                gait: library_gait("0.5"),
                steps: 1000,
                ..Scenario::default()
            },
            Timing::Off,
        )
        .unwrap();
        s.apply(Change::Speed(0.9)).unwrap();
        while s.sim.step() < 1 {
            s.tick();
        }
        s.tick();
        assert!(matches!(
            s.controller.inner.phase(),
            crate::controllers::schedule::Phase::Transition { ref to, .. } if to == "hzd-0.6"
        ));
        s.apply(Change::Speed(0.6)).unwrap();
        assert_eq!(gaits_walked(&mut s, 10), names(&["0.6"]));
        assert_eq!(s.gait_path(), library_gait("0.6").as_deref());
    }

    /// A PI layer alone ends at a gait switch (its α* was the old gait's), and the session
    /// says so: `stride_mode()` was still `pi`. The library's own PI layers go on.
    #[test]
    fn a_gait_switch_that_ends_the_pi_layer_shows_in_the_stride_mode() {
        for (mode, after) in [
            (StrideMode::Pi, StrideMode::Off),
            (StrideMode::LibraryPi, StrideMode::LibraryPi),
        ] {
            let mut s = Session::new(
                &Scenario {
                    gait: library_gait("0.5"),
                    steps: 1000,
                    stride: StrideSpec {
                        mode,
                        ..StrideSpec::default()
                    },
                    ..Scenario::default()
                },
                Timing::Off,
            )
            .unwrap();
            run_to(&mut s, 0.1);
            s.apply(Change::Speed(0.6)).unwrap();
            assert_eq!(s.stride_mode(), mode, "until the switch");
            gaits_walked(&mut s, 3);
            assert_eq!(s.stride_mode(), after, "{mode:?}");
            if mode == StrideMode::Pi {
                assert!(s.controller.inner.stride().is_none());
            }
        }
    }
}
