//! The description of one run and its file format; [`Scenario::build`] turns it into a
//! simulator and a controller.

use super::event::{self, Event, EventError};
use super::layers::StrideSpec;
use super::limits::MAX_TORSO_MASS_SCALE;
use super::paths;
use crate::controllers::lean::LeanSpec;
use crate::controllers::mpc::MpcOptions;
use crate::controllers::{self, BoxedController};
use crate::gait::{Gait, PhaseMode};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use walker_physics::{
    Disturbances, HybridSim, InputNoise, Model, Params, Push, PushPoint, PushWindow, SimConfig,
    Vec2,
};

/// A push in a scenario file: a forward (and optional upward) force on the torso COM (or the
/// hip) during one step, a time window, or from a phase of one step for a time.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushSpec {
    /// N, forward (+x).
    pub force: f64,
    /// N, upward.
    #[serde(default)]
    pub vertical: f64,
    /// Push during this whole step (0 = the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<usize>,
    /// Or during `start <= t < end` (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<f64>,
    /// With `step` and `duration`: the push starts at the first tick of that step whose phase
    /// s (0 at the step's start, 1 at its designed end; thesis 3.2, of the gait followed)
    /// reaches this value, or at the step's impact if s never does, and lasts `duration`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub onset_phase: Option<f64>,
    /// s, with `onset_phase`; the push may last into the next steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Where it acts: the torso's centre of mass, or the hip (book §7.4.2).
    #[serde(default, skip_serializing_if = "PushPoint::is_torso")]
    pub at: PushPoint,
}

impl PushSpec {
    /// Whether the push waits for a phase of its step (`onset_phase`).
    pub fn by_phase(&self) -> bool {
        self.onset_phase.is_some()
    }
}

/// A plant whose links differ from the controller's model (`[plant]` table): each link's mass
/// and inertia multiplied (book §7.4.3: torso and tibias 1.1, femurs 0.9). `torso_mass_scale`
/// multiplies the torso's mass on top.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantScale {
    pub torso: f64,
    pub femur: f64,
    pub tibia: f64,
}

impl Default for PlantScale {
    fn default() -> Self {
        PlantScale {
            torso: 1.0,
            femur: 1.0,
            tibia: 1.0,
        }
    }
}

impl PlantScale {
    fn is_nominal(&self) -> bool {
        *self == PlantScale::default()
    }

    /// The plant on the controller's `nominal` parameters (a run's `params` file): every
    /// link's mass and inertia scaled by these (book §7.4.3), then the torso's mass by
    /// `torso_mass_scale` (the run's, or the `torso_mass_scale` event's in force). The one
    /// place a plant is built: [`Scenario::build`], the session's mass events (the window's
    /// slider) and the stride map (`walker poincare`, the window's eigenvalues) all call it,
    /// so a mass change keeps every other plant setting.
    pub fn model(
        &self,
        nominal: Params,
        torso_mass_scale: f64,
    ) -> Result<Model, walker_physics::ParamsError> {
        Model::new(
            nominal
                .with_link_scales(self.torso, self.femur, self.tibia)
                .with_torso_mass_scale(torso_mass_scale),
        )
    }
}

/// Everything that defines one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub controller: String,
    /// Gait file; `None` is the thesis gait.
    pub gait: Option<PathBuf>,
    /// The robot: a robot file (`assets/robots/*.toml`), a five-link parameter file
    /// (`assets/params/*.toml`), or a robot's name (`robot = "rabbit"`); `None` is RABBIT
    /// (thesis Table 2.1).
    #[serde(alias = "robot")]
    pub params: Option<PathBuf>,
    pub steps: usize,
    /// Multiplies the plant's torso mass; the controller keeps the nominal model.
    pub torso_mass_scale: f64,
    /// Multiplicative Gaussian torque noise, percent.
    pub noise_percent: f64,
    pub seed: u64,
    /// Offset added to q5 of the gait's x- (rad).
    pub dq5: f64,
    /// Offset added to q5' of the gait's x- (rad/s).
    pub dq5dot: f64,
    /// Enforce the stance friction cone (a slip is a fall).
    pub enforce_friction: bool,
    /// Let the stance foot pull on the ground (a pin, as the thesis' simulations treat it).
    pub pinned_stance_foot: bool,
    /// End the run at this simulated time (s), walked if it has not fallen: a recording ends
    /// where it was saved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    pub push: Vec<PushSpec>,
    /// Overrides for the predictive controllers (`[mpc]` table).
    #[serde(skip_serializing_if = "MpcOptions::is_empty")]
    pub mpc: MpcOptions,
    /// A stride-to-stride layer over the controller (`[stride]` table).
    #[serde(skip_serializing_if = "StrideSpec::is_off")]
    pub stride: StrideSpec,
    /// Leaning into a push, within the stride (`[lean]` table; `--lean`).
    #[serde(skip_serializing_if = "is_default_lean")]
    pub lean: LeanSpec,
    /// Plant links heavier or lighter than the controller's model (`[plant]` table).
    #[serde(skip_serializing_if = "PlantScale::is_nominal")]
    pub plant: PlantScale,
    /// How the controllers treat a phase s outside [0, 1] (`--phase`).
    #[serde(skip_serializing_if = "is_extrapolate")]
    pub phase: PhaseMode,
    /// Timed events (`[[event]]` tables, [`event`]), in time order. Read by
    /// [`Scenario::load`], which names the event of a bad key.
    #[serde(
        rename = "event",
        skip_deserializing,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub events: Vec<Event>,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "nominal".into(),
            description: String::new(),
            controller: "ctpd".into(),
            gait: None,
            params: None,
            steps: 10,
            torso_mass_scale: 1.0,
            noise_percent: 0.0,
            seed: 0,
            dq5: 0.0,
            dq5dot: 0.0,
            enforce_friction: false,
            pinned_stance_foot: false,
            duration: None,
            push: Vec::new(),
            mpc: MpcOptions::default(),
            stride: StrideSpec::default(),
            lean: LeanSpec::default(),
            plant: PlantScale::default(),
            phase: PhaseMode::Extrapolate,
            events: Vec::new(),
        }
    }
}

fn is_default_lean(l: &LeanSpec) -> bool {
    *l == LeanSpec::default()
}

fn is_extrapolate(p: &PhaseMode) -> bool {
    *p == PhaseMode::Extrapolate
}

/// A scenario value that cannot be run, naming the input.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario file {path}: {message}")]
    Read { path: String, message: String },
    #[error("scenario file {path}: {message}")]
    Parse { path: String, message: String },
    /// An error in the scenario file `path` (a value no run can use, a file it names). The
    /// inner error is part of the message, not a `source`: printers that walk the chain would
    /// say it twice.
    #[error("{path}: {inner}")]
    InFile {
        path: String,
        inner: Box<ScenarioError>,
    },
    #[error(
        "{key}: no {what} file {path} (a relative path in a file is taken from that file's folder)"
    )]
    NoFile {
        key: String,
        what: &'static str,
        path: String,
    },
    #[error("{field} must be {expected} (got {value})")]
    Value {
        field: &'static str,
        expected: &'static str,
        value: String,
    },
    #[error(transparent)]
    Event(#[from] EventError),
    #[error(transparent)]
    Gait(#[from] crate::gait::GaitError),
    #[error(transparent)]
    Params(#[from] walker_physics::ParamsError),
    #[error(transparent)]
    Robot(#[from] walker_physics::RobotError),
    #[error(transparent)]
    Controller(#[from] controllers::ControllerError),
}

/// A scenario made ready to run.
pub struct Setup {
    pub sim: HybridSim,
    pub controller: BoxedController,
    pub gait: Gait,
    /// The controller's model (nominal parameters).
    pub nominal: Model,
}

impl Scenario {
    /// Reads and checks the scenario file `path`. The gait and params files it names (and
    /// the gait of a `gait` event) are relative to the file's folder ([`paths::from_file`]);
    /// they are held resolved, so they read as from the working directory. An error names
    /// the file: `assets/scenarios/push-40.toml: steps (--steps) must be ...`.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let name = || path.display().to_string();
        let text =
            walker_physics::text::read_text(path).map_err(|message| ScenarioError::Read {
                path: name(),
                message,
            })?;
        let mut scenario = Scenario::parse(&text).map_err(|message| ScenarioError::Parse {
            path: name(),
            message,
        })?;
        // A robot's name (`robot = "rabbit"`) is not a path, unless a file of that name is
        // beside the scenario.
        let named = scenario.params.clone().filter(|p| {
            p.to_str().is_some_and(walker_physics::robot::is_name)
                && !paths::from_file(path, p).is_file()
        });
        scenario.map_paths(|p| paths::from_file(path, p));
        if named.is_some() {
            scenario.params = named;
        }
        let in_file = |e: ScenarioError| ScenarioError::InFile {
            path: name(),
            inner: Box::new(e),
        };
        scenario.resolve_robot().map_err(in_file)?;
        scenario.validate().map_err(in_file)?;
        for (key, what, file) in scenario.named_files() {
            if !file.is_file() {
                return Err(in_file(ScenarioError::NoFile {
                    key,
                    what,
                    path: file.display().to_string(),
                }));
            }
        }
        Ok(scenario)
    }

    /// Every path the scenario names: its key (`gait`, `params`, `event[i].gait`), what it
    /// holds, the path.
    fn named_files(&self) -> Vec<(String, &'static str, &Path)> {
        let mut out = Vec::new();
        out.extend(self.gait.as_deref().map(|p| ("gait".into(), "gait", p)));
        out.extend(
            self.params
                .as_deref()
                .map(|p| ("params".into(), "parameter", p)),
        );
        for (i, e) in self.events.iter().enumerate() {
            out.extend(
                e.gait
                    .as_deref()
                    .map(|p| (format!("event[{i}].gait"), "gait", p)),
            );
        }
        out
    }

    /// A robot named (`robot = "rabbit"`) as its file in `assets/robots/`.
    pub fn resolve_robot(&mut self) -> Result<(), ScenarioError> {
        if let Some(p) = &self.params
            && let Some(name) = p.to_str().filter(|n| walker_physics::robot::is_name(n))
        {
            let file =
                walker_physics::robot::resolve(name).map_err(|message| ScenarioError::Value {
                    field: "robot",
                    expected: "a robot's name or a file",
                    value: message,
                })?;
            self.params = Some(file);
        }
        Ok(())
    }

    /// Replaces every path the scenario names (gait, params, the gaits of events).
    fn map_paths(&mut self, f: impl Fn(&Path) -> PathBuf) {
        if let Some(g) = &mut self.gait {
            *g = f(g);
        }
        if let Some(p) = &mut self.params {
            *p = f(p);
        }
        for e in &mut self.events {
            if let Some(g) = &mut e.gait {
                *g = f(g).into_boxed_path();
            }
        }
    }

    /// Reads a scenario from TOML text; the message of an error names the key (and, in an
    /// `[[event]]`, the event's index).
    pub fn parse(text: &str) -> Result<Scenario, String> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| e.message().to_string())?;
        if table.contains_key("robot") && table.contains_key("params") {
            return Err("give `robot` or `params` (its old name), not both".into());
        }
        let events = table.remove("event");
        let mut scenario: Scenario = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| e.message().to_string())?;
        match events {
            None => {}
            Some(toml::Value::Array(items)) => {
                scenario.events = items
                    .into_iter()
                    .enumerate()
                    .map(|(i, v)| Event::from_toml(i, v))
                    .collect::<Result<_, _>>()
                    .map_err(|e| e.to_string())?;
            }
            Some(_) => {
                return Err("`event` must be a list of `[[event]]` tables".into());
            }
        }
        Ok(scenario)
    }

    /// The scenario as TOML (a recording saved by the window); [`Scenario::parse`] reads it
    /// back to the same bits (floats are written in shortest round-trip form).
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| format!("cannot write the scenario as TOML: {e}"))
    }

    /// [`Scenario::to_toml`] for a file written at `file` (the window's *save run*, a
    /// golden's copy): its paths are written so that the file names the same gait and params
    /// files from wherever it is read ([`paths::for_file`]: relative to `file`'s folder, or
    /// absolute when the two share only the root).
    pub fn to_toml_at(&self, file: &Path) -> Result<String, String> {
        let mut s = self.clone();
        s.map_paths(|p| paths::for_file(file, p));
        s.to_toml()
    }

    /// [`Scenario::to_toml`] with every path absolute: the text names the same files
    /// wherever it is written or read on this machine.
    pub fn to_toml_absolute(&self) -> Result<String, String> {
        let mut s = self.clone();
        s.map_paths(|p| {
            std::path::absolute(p).map_or_else(|_| p.to_path_buf(), |a| paths::normalize(&a))
        });
        s.to_toml()
    }

    /// Rejects values no run can use: NaN or infinite numbers, a non-positive mass scale,
    /// negative noise, zero steps, pushes without a window.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let bad = |field, expected, value: f64| {
            Err(ScenarioError::Value {
                field,
                expected,
                value: value.to_string(),
            })
        };
        if !(self.torso_mass_scale > 0.0 && self.torso_mass_scale <= MAX_TORSO_MASS_SCALE) {
            return bad(
                "torso_mass_scale (--torso-mass-scale)",
                "a number in (0, 50]",
                self.torso_mass_scale,
            );
        }
        for (field, v) in [
            ("plant.torso", self.plant.torso),
            ("plant.femur", self.plant.femur),
            ("plant.tibia", self.plant.tibia),
        ] {
            if !(v > 0.0 && v <= MAX_TORSO_MASS_SCALE) {
                return bad(field, "a mass and inertia scale in (0, 50]", v);
            }
        }
        if let Some((field, expected, v)) = self.lean.out_of_range() {
            return bad(field, expected, v);
        }
        let st = &self.stride;
        if !(st.kp.is_finite() && st.ki.is_finite()) {
            return bad(
                "stride.kp, stride.ki (--stride-kp, --stride-ki)",
                "finite gains",
                if st.kp.is_finite() { st.ki } else { st.kp },
            );
        }
        if let Some(v) = st.speed_target
            && !(v.is_finite() && (0.0..=5.0).contains(&v))
        {
            return bad(
                "stride.speed_target (--speed-target)",
                "a walking rate in [0, 5] m/s",
                v,
            );
        }
        if let Some([i, k]) = st.coefficient
            && !((1..=4).contains(&i) && (2..=crate::gait::bezier::DEGREE - 2).contains(&k))
        {
            return Err(ScenarioError::Value {
                field: "stride.coefficient",
                expected: "[output 1..=4, k 2..=4] (book 7.17 keeps the first and last two)",
                value: format!("[{i}, {k}]"),
            });
        }
        if !(self.noise_percent.is_finite() && self.noise_percent >= 0.0) {
            return bad(
                "noise_percent (--noise)",
                "a finite percentage >= 0",
                self.noise_percent,
            );
        }
        if !self.dq5.is_finite() {
            return bad("dq5 (--dq5)", "a finite angle offset (rad)", self.dq5);
        }
        if !self.dq5dot.is_finite() {
            return bad(
                "dq5dot (--dq5dot)",
                "a finite rate offset (rad/s)",
                self.dq5dot,
            );
        }
        if let Some(d) = self.duration
            && !(d.is_finite() && d >= 0.0)
        {
            // 0 is a run of no tick: the recording of a run saved before its first tick.
            return bad("duration", "a finite time >= 0 (s)", d);
        }
        event::validate(&self.events)?;
        if self.steps == 0 || self.steps > 100_000 {
            return bad("steps (--steps)", "between 1 and 100000", self.steps as f64);
        }
        for p in &self.push {
            if !p.force.is_finite() {
                return bad("push.force (--push)", "finite (N)", p.force);
            }
            if !p.vertical.is_finite() {
                return bad("push.vertical", "finite (N)", p.vertical);
            }
            match (p.step, p.start, p.end, p.onset_phase, p.duration) {
                (Some(_), None, None, None, None) => {}
                (None, Some(a), Some(b), None, None) if a.is_finite() && b.is_finite() && b > a => {
                }
                (Some(_), None, None, Some(s), Some(d)) => {
                    if !(0.0..=1.0).contains(&s) {
                        return bad("push.onset_phase", "a phase in [0, 1]", s);
                    }
                    if !(d.is_finite() && d > 0.0 && d <= 3600.0) {
                        return bad("push.duration", "a time in (0, 3600] s", d);
                    }
                }
                _ => {
                    return Err(ScenarioError::Value {
                        field: "push",
                        expected: "`step = K`, `start`/`end` times with end > start, or \
                                   `step = K` with `onset_phase` and `duration`",
                        value: format!("{p:?}"),
                    });
                }
            }
        }
        Ok(())
    }

    pub fn load_gait(&self) -> Result<Gait, ScenarioError> {
        Ok(Gait::load_or_thesis(self.gait.as_deref())?)
    }

    /// The five-link parameters of the scenario's robot or parameter file (RABBIT if none).
    pub fn load_params(&self) -> Result<Params, ScenarioError> {
        Ok(walker_physics::robot::load_params(self.params.as_deref())?)
    }

    /// The disturbances of this scenario (pushes, noise).
    pub fn disturbances(&self) -> Disturbances {
        Disturbances {
            // Pushes by phase are armed by the session, which knows the phase.
            pushes: self
                .push
                .iter()
                .filter(|p| !p.by_phase())
                .map(|p| Push {
                    force: Vec2::new(p.force, p.vertical),
                    window: match (p.step, p.start, p.end) {
                        (Some(k), _, _) => PushWindow::Step(k),
                        (None, Some(start), Some(end)) => PushWindow::Time { start, end },
                        _ => PushWindow::Time {
                            start: 0.0,
                            end: 0.0,
                        },
                    },
                    at: p.at,
                })
                .collect(),
            noise: (self.noise_percent > 0.0)
                .then(|| InputNoise::new(self.noise_percent, self.seed)),
        }
    }

    /// Simulator settings of this scenario.
    pub fn sim_config(&self) -> SimConfig {
        let mut config = SimConfig {
            steps: self.steps,
            ..SimConfig::default()
        };
        config.limits.enforce_friction = self.enforce_friction;
        config.limits.pinned_stance_foot = self.pinned_stance_foot;
        config
    }

    /// Builds the plant (with the torso-mass error), the controller (nominal model) and the
    /// simulator starting from the gait's x- with the q5, q5' offsets.
    pub fn build(&self) -> Result<Setup, ScenarioError> {
        self.build_with_gait(self.load_gait()?)
    }

    /// [`Scenario::build`] with the gait already loaded (sweeps load it once).
    pub fn build_with_gait(&self, gait: Gait) -> Result<Setup, ScenarioError> {
        self.validate()?;
        let gait = Gait {
            phase: self.phase,
            ..gait
        };
        let params = self.load_params()?;
        let nominal = Model::new(params)?;
        let plant = self.plant.model(params, self.torso_mass_scale)?;
        let controller = controllers::build_with(&self.controller, &nominal, &gait, &self.mpc)?;
        let mut x0 = gait.x_minus;
        x0.q[4] += self.dq5;
        x0.dq[4] += self.dq5dot;
        let sim = HybridSim::new(plant, self.sim_config(), self.disturbances(), &x0);
        Ok(Setup {
            sim,
            controller,
            gait,
            nominal,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use event::Change;

    fn assets() -> PathBuf {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets")).to_path_buf()
    }

    /// The test's working directory is `control/`, which has no `assets/`: the shipped
    /// scenario's `gait = "../gaits/hzd-0.5.json"` is found from the scenario's folder.
    #[test]
    fn a_scenario_file_names_its_files_from_its_folder() {
        assert!(!Path::new("assets/gaits/hzd-0.5.json").exists());
        let s = Scenario::load(&assets().join("scenarios/events.toml")).unwrap();
        let gait = s.gait.clone().unwrap();
        assert_eq!(gait, paths::normalize(&assets().join("gaits/hzd-0.5.json")));
        assert!(gait.is_file());
        assert_eq!(s.load_gait().unwrap().name, "hzd-0.5");
    }

    /// A scenario written elsewhere (the window's *save run*) names the same gait, params and
    /// event gait files when read back from there.
    #[test]
    fn a_saved_scenario_names_the_same_files_from_where_it_is_saved() {
        let dir = std::env::temp_dir().join(format!("walker-save-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("runs")).unwrap();
        let mut s = Scenario::load(&assets().join("scenarios/events.toml")).unwrap();
        s.params = Some(assets().join("params/rabbit-book.toml"));
        let slow = assets().join("gaits/hzd-0.6.json");
        s.events.push(Event::at(5.0, Change::Gait(slow.clone())));
        // Saved beside the shipped scenarios: relative to the saved file.
        let text = s
            .to_toml_at(&assets().join("scenarios/saved.toml"))
            .unwrap();
        let back = Scenario::parse(&text).unwrap();
        assert_eq!(
            back.gait.as_deref(),
            Some(Path::new("../gaits/hzd-0.5.json"))
        );
        assert_eq!(
            back.params.as_deref(),
            Some(Path::new("../params/rabbit-book.toml"))
        );
        let event = back.events.last().unwrap().gait.as_deref();
        assert_eq!(event, Some(Path::new("../gaits/hzd-0.6.json")));
        // Saved in another folder, and read back from there.
        let file = dir.join("runs/run.toml");
        std::fs::write(&file, s.to_toml_at(&file).unwrap()).unwrap();
        let read = Scenario::load(&file).unwrap();
        let same = |a: Option<&Path>, b: &Path| {
            a.unwrap().canonicalize().unwrap() == b.canonicalize().unwrap()
        };
        assert!(same(
            read.gait.as_deref(),
            &assets().join("gaits/hzd-0.5.json")
        ));
        assert!(same(
            read.params.as_deref(),
            &assets().join("params/rabbit-book.toml")
        ));
        assert!(same(read.events.last().unwrap().gait.as_deref(), &slow));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
