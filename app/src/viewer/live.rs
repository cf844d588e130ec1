//! The live simulation behind the window: a scenario turned into a simulator, the settings a
//! user changes, and a clock that only simulation time drives.

use super::twin::Twin;
use anyhow::Result;
use bevy::prelude::Resource;
use std::collections::VecDeque;
use std::path::Path;
use std::path::PathBuf;
use std::time::Duration;
use walker_sim::control::controllers::lean::LeanSpec;
use walker_sim::control::controllers::schedule::Phase;
use walker_sim::control::scenario::{StrideMode, StrideSpec};
use walker_sim::control::{Change, Scenario, Session, Timing};
use walker_sim::physics::kinematics::Skeleton;
use walker_sim::physics::{External, HybridSim, Leg, Outcome, Sample, Vec2};

/// Seconds of history the plots and the trail show.
pub const HISTORY_S: f64 = 6.0;
/// Ranges of the user's settings (the sliders clamp to them; files are clamped on load).
pub const MASS_SCALE_RANGE: (f64, f64) = (0.5, 3.0);
pub const NOISE_RANGE: (f64, f64) = (0.0, 100.0);
pub const SPEED_RANGE: (f64, f64) = (0.1, 4.0);
pub const OFFSET_Q5_RANGE: (f64, f64) = (-0.3, 0.3);
pub const OFFSET_DQ5_RANGE: (f64, f64) = (-2.0, 2.0);
/// The mouse spring: stiffness (N/m), damping (N s/m) and the largest force it may apply (N).
pub const DRAG_STIFFNESS: f64 = 300.0;
pub const DRAG_DAMPING: f64 = 30.0;
pub const DRAG_MAX_N: f64 = 2000.0;

/// The push button's force (N, at `direction_deg` from forward, 90 up) and duration (s), from
/// the panel's settings, clamped to what the panel offers.
pub fn button_push(force: f64, direction_deg: f64, duration: f64) -> (Vec2, f64) {
    let f = clamp(force, (0.0, DRAG_MAX_N));
    let a = direction_deg.to_radians();
    (
        Vec2::new(f * a.cos(), f * a.sin()),
        clamp(duration, (0.01, 2.0)),
    )
}

/// The mouse spring's force (N) on the torso's centre of mass at `p` moving at `v`, pulled
/// toward `anchor` (world, m): a damped spring, at most [`DRAG_MAX_N`]; nothing if it is not
/// finite.
pub fn spring_force(anchor: Vec2, p: Vec2, v: Vec2) -> Vec2 {
    let f = (anchor - p) * DRAG_STIFFNESS - v * DRAG_DAMPING;
    let n = f.norm();
    if !n.is_finite() {
        Vec2::zeros()
    } else if n > DRAG_MAX_N {
        f * (DRAG_MAX_N / n)
    } else {
        f
    }
}

/// Clamps to a range, mapping NaN to the range's low end.
pub fn clamp(v: f64, (lo, hi): (f64, f64)) -> f64 {
    if v.is_nan() { lo } else { v.clamp(lo, hi) }
}

/// The window and the headless renderer show the scenario on the panel's sliders, so its
/// values must lie within their ranges: outside, the picture would disagree with
/// `walker simulate` (which accepts any valid value). One line naming the option.
pub fn check_ranges(s: &Scenario) -> Result<()> {
    for (what, v, (lo, hi)) in [
        ("--torso-mass-scale", s.torso_mass_scale, MASS_SCALE_RANGE),
        ("--noise", s.noise_percent, NOISE_RANGE),
        ("--dq5", s.dq5, OFFSET_Q5_RANGE),
        ("--dq5dot", s.dq5dot, OFFSET_DQ5_RANGE),
    ] {
        if !(v >= lo && v <= hi) {
            anyhow::bail!(
                "{what} must be within [{lo}, {hi}] in the window and headless, the range of its \
                 slider (got {v}); `walker simulate` takes any valid value"
            );
        }
    }
    Ok(())
}

/// What the user has set in the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub controller: String,
    /// The stride-to-stride layer and the lean layer over the controller.
    pub stride: StrideMode,
    pub lean: bool,
    pub gait: Option<PathBuf>,
    pub torso_mass_scale: f64,
    pub noise_percent: f64,
    pub dq5: f64,
    pub dq5dot: f64,
    pub speed: f64,
    pub paused: bool,
    pub auto_reset: bool,
    /// The panel's push: force (N), direction (deg, 0 = forward, 90 = up), duration (s).
    pub push_force: f64,
    pub push_direction_deg: f64,
    pub push_duration: f64,
    /// Seconds **record GIF** covers.
    pub clip_seconds: f64,
}

impl Settings {
    pub fn from_scenario(s: &Scenario) -> Settings {
        Settings {
            controller: s.controller.clone(),
            stride: s.stride.mode,
            lean: s.lean.enabled,
            gait: s.gait.clone(),
            torso_mass_scale: clamp(s.torso_mass_scale, MASS_SCALE_RANGE),
            noise_percent: clamp(s.noise_percent, NOISE_RANGE),
            dq5: clamp(s.dq5, OFFSET_Q5_RANGE),
            dq5dot: clamp(s.dq5dot, OFFSET_DQ5_RANGE),
            speed: 1.0,
            paused: false,
            auto_reset: false,
            push_force: 40.0,
            push_direction_deg: 0.0,
            push_duration: 0.2,
            clip_seconds: 10.0,
        }
    }
}

/// Seconds of simulated time the timeline keeps (the window can rewind this far).
pub const TIMELINE_S: f64 = 30.0;
/// The steps the teaching view's stride map shows (the last ζ- before the tick shown). It is
/// defined here, with the history that must hold them, and the view reads it from here.
pub const STRIDE_MAP_STEPS: usize = 12;
/// Impacts kept from before the oldest sample: the stride map's last ζ- and the start of the
/// first step still sampled.
pub const IMPACTS_BEFORE: usize = STRIDE_MAP_STEPS + 1;
/// Simulated seconds between the timeline's snapshots: a rewind re-simulates at most this
/// much from the snapshot before it.
pub const SNAPSHOT_EVERY_S: f64 = 1.0;

/// The simulation the window shows.
#[derive(Resource)]
pub struct Live {
    /// The scenario the window was opened with (pushes, seed, params, steps, events).
    pub base: Scenario,
    pub settings: Settings,
    /// The run: simulator, controller and events; every input of the window that changes the
    /// run goes through [`Session::apply`], so [`Live::recording`] replays it bit for bit.
    pub session: Session,
    /// Simulated time the display has asked for.
    target: f64,
    /// The force of the mouse spring (N), zero when not dragging.
    pub drag: Vec2,
    /// Where the spring pulls the torso centre of mass to (world), when dragging.
    pub drag_anchor: Option<Vec2>,
    /// The panel's push button: force (N) and the simulated time it ends.
    button_push: Option<(Vec2, f64)>,
    /// The user's force (spring + button) last added to the run's events.
    user_force: Vec2,
    /// Hip positions (world) every 20 ms of simulated time, for the trail.
    pub trail: Vec<(f64, Vec2)>,
    /// Wall-clock time of the last controller call.
    pub compute: Duration,
    /// Why the last reset or switch failed (a bad gait file), shown in the panel.
    pub error: Option<String>,
    /// What the last save did, shown in the panel.
    pub notice: Option<String>,
    /// Where **save run** writes (`--record`, else `walker-run.toml` in the current folder).
    pub record_path: PathBuf,
    /// A GIF of the last seconds being rendered by a `walker headless` child process.
    pub clip: Option<Clip>,
    /// Where **record GIF** writes (`walker-clip.gif` in the current folder).
    pub clip_path: PathBuf,
    /// The `walker` executable **record GIF** runs (this one, unless a test says otherwise).
    pub walker_exe: Option<PathBuf>,
    /// Simulated time at which the run ended.
    ended_at: Option<f64>,
    /// The rapier twin driven by its own instance of the controller, when shown.
    pub ghost: Option<Twin>,
    /// Snapshots of the session every [`SNAPSHOT_EVERY_S`] over the last [`TIMELINE_S`].
    snapshots: VecDeque<Session>,
    /// While paused, the simulated time shown (a recorded tick's); `None` is the present.
    view: Option<f64>,
}

/// The seconds **record GIF** can cover, and where it writes.
pub const CLIP_RANGE: (f64, f64) = (1.0, TIMELINE_S);
pub const CLIP_PATH: &str = "walker-clip.gif";
/// The frame rate of **record GIF**.
pub const CLIP_FPS: f64 = 25.0;

/// A GIF being rendered: the window's recording replayed by `walker headless --gif` in a
/// child process (bit for bit the same run, so the same pictures), while the window goes on.
pub struct Clip {
    child: std::process::Child,
    pub path: PathBuf,
    scenario: PathBuf,
}

/// How far the rapier twin has drifted from the analytic walker.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// max |q_twin - q_analytic| (rad), when both are in the same step.
    pub joint_angles: Option<f64>,
    /// Hip x of the twin minus the analytic walker's (m).
    pub hip_x: f64,
    pub analytic_steps: usize,
    pub twin_steps: usize,
    pub twin_fell: Option<String>,
}

impl Live {
    pub fn new(base: Scenario) -> Result<Live> {
        let settings = Settings::from_scenario(&base);
        let session = Session::new(&Self::scenario_for(&base, &settings), Timing::Latest)?;
        let mut live = Live {
            session,
            base,
            settings,
            target: 0.0,
            drag: Vec2::zeros(),
            drag_anchor: None,
            button_push: None,
            user_force: Vec2::zeros(),
            trail: Vec::new(),
            compute: Duration::ZERO,
            error: None,
            notice: None,
            record_path: PathBuf::from("walker-run.toml"),
            clip: None,
            clip_path: PathBuf::from(CLIP_PATH),
            walker_exe: None,
            ended_at: None,
            ghost: None,
            snapshots: VecDeque::new(),
            view: None,
        };
        live.snapshots.push_back(live.session.snapshot());
        Ok(live)
    }

    /// The simulator of the run.
    pub fn sim(&self) -> &HybridSim {
        &self.session.sim
    }

    /// Shows (or hides) the rapier twin: a free-floating multibody with foot contacts,
    /// started at the analytic walker's present state, driven by its own controller of the
    /// same kind and pushed by the same forces.
    pub fn set_twin(&mut self, on: bool) {
        self.ghost = None;
        if !on {
            return;
        }
        let mut c = self.session.controller.inner.clone();
        // The twin's own controller starts afresh on the gait being followed.
        if c.switch_controller(&self.settings.controller).is_ok() {
            self.ghost = Some(Twin::new(
                &self.sim().plant,
                c,
                self.sim().state(),
                self.sim().stance_foot_x(),
                self.sim().time(),
            ));
        }
    }

    /// The twin's skeleton in world coordinates, when shown.
    pub fn twin_skeleton(&self) -> Option<Skeleton> {
        let g = self.ghost.as_ref()?;
        let x = g.twin.state();
        x.is_finite()
            .then(|| Skeleton::new(&self.sim().plant.geometry, &x.q).translated(g.stance_foot()))
    }

    /// The twin against the analytic walker, when shown.
    pub fn divergence(&self) -> Option<Divergence> {
        let g = self.ghost.as_ref()?;
        let same_step = g.steps == self.sim().step();
        let dq = (g.twin.state().q - self.sim().state().q).amax();
        Some(Divergence {
            joint_angles: (same_step && dq.is_finite()).then_some(dq),
            hip_x: g.twin.hip().x - self.skeleton().hip.x,
            analytic_steps: self.sim().step(),
            twin_steps: g.steps,
            twin_fell: g.fell.clone(),
        })
    }

    /// The scenario the current settings describe, with the opening scenario's events.
    fn scenario_for(base: &Scenario, s: &Settings) -> Scenario {
        Scenario {
            controller: s.controller.clone(),
            stride: StrideSpec {
                mode: s.stride,
                ..base.stride.clone()
            },
            lean: LeanSpec {
                enabled: s.lean,
                ..base.lean
            },
            gait: s.gait.clone(),
            torso_mass_scale: s.torso_mass_scale,
            noise_percent: s.noise_percent,
            dq5: s.dq5,
            dq5dot: s.dq5dot,
            ..base.clone()
        }
    }

    /// The scenario the panel's settings describe now (for the background analyses).
    pub fn current_scenario(&self) -> Scenario {
        Scenario {
            events: Vec::new(),
            ..Self::scenario_for(&self.base, &self.settings)
        }
    }

    /// The robot walked: its parameter or robot file's name (`rabbit` without one).
    pub fn robot_name(&self) -> String {
        self.base
            .params
            .as_deref()
            .and_then(|p| p.file_stem()?.to_str().map(str::to_string))
            .unwrap_or_else(|| "rabbit".into())
    }

    /// Restarts from the gait's x- with the current settings, without the opening scenario's
    /// events: a new run, and a new recording. A bad gait keeps the old run and says why.
    pub fn reset(&mut self) {
        self.start(self.current_scenario());
    }

    /// Opens `scenario` as if the window had been opened on it (a lesson from the panel).
    pub fn open(&mut self, scenario: Scenario) {
        self.base = scenario;
        self.restart();
    }

    /// Restarts the scenario the window was opened with, its events included (a recording
    /// plays again).
    pub fn restart(&mut self) {
        self.settings = Settings {
            paused: self.settings.paused,
            auto_reset: self.settings.auto_reset,
            speed: self.settings.speed,
            ..Settings::from_scenario(&self.base)
        };
        self.start(self.base.clone());
    }

    fn start(&mut self, scenario: Scenario) {
        match Session::new(&scenario, Timing::Latest) {
            Ok(session) => {
                self.session = session;
                self.target = 0.0;
                self.trail.clear();
                self.drag = Vec2::zeros();
                self.drag_anchor = None;
                self.button_push = None;
                self.user_force = Vec2::zeros();
                self.ended_at = None;
                self.error = None;
                self.view = None;
                self.snapshots.clear();
                self.snapshots.push_back(self.session.snapshot());
                if self.ghost.is_some() {
                    self.set_twin(true);
                }
            }
            Err(e) => self.error = Some(format!("{e}")),
        }
    }

    /// Applies a change of the run now and adds it to its events; a failure (an unreadable
    /// gait file) is shown in the panel.
    fn change(&mut self, change: Change) -> bool {
        self.go_live();
        match self.session.apply(change) {
            Ok(()) => {
                self.error = None;
                self.sync_settings();
                self.follow_requests();
                true
            }
            Err(e) => {
                self.error = Some(e);
                false
            }
        }
    }

    /// Asks for the library gait of `speed` (m/s) from the next impact on, one library speed
    /// per transition step (book 7.11–7.13).
    pub fn request_speed(&mut self, speed: f64) {
        if self.change(Change::Speed(speed)) {
            self.settings.gait = self.session.gait_path().map(Path::to_path_buf);
        }
    }

    /// Asks for the gait file `path` from the next impact on, through one transition step.
    pub fn request_gait(&mut self, path: &Path) {
        if self.change(Change::Gait(path.to_path_buf())) {
            self.settings.gait = Some(path.to_path_buf());
        }
    }

    /// Which gait the controller follows, and whether a switch is under way.
    pub fn gait_phase(&self) -> Phase {
        self.session.controller.inner.phase()
    }

    /// Switches the controller now, keeping the state and the gait (the new controller takes
    /// over at the next tick).
    pub fn set_controller(&mut self, name: &str) {
        if self.change(Change::Controller(name.into())) {
            self.settings.controller = name.into();
            if self.ghost.is_some() {
                self.set_twin(true);
            }
        }
    }

    /// Puts the stride-to-stride layer `mode` over the controller from now on (a PI layer
    /// starts on the gait being walked).
    pub fn set_stride(&mut self, mode: StrideMode) {
        self.change(Change::Stride(mode));
    }

    /// Turns the lean layer on or off from now on.
    pub fn set_lean(&mut self, on: bool) {
        self.change(Change::Lean(on));
    }

    /// Applies the plant-mass and noise settings to the running simulation.
    pub fn apply_plant_settings(&mut self) {
        self.settings.torso_mass_scale = clamp(self.settings.torso_mass_scale, MASS_SCALE_RANGE);
        self.settings.noise_percent = clamp(self.settings.noise_percent, NOISE_RANGE);
        let (mass, noise) = (self.settings.torso_mass_scale, self.settings.noise_percent);
        if mass != self.session.torso_mass_scale() && self.change(Change::TorsoMassScale(mass)) {
            // The twin is rebuilt with the new plant, from the analytic walker's present state.
            if self.ghost.is_some() {
                self.set_twin(true);
            }
        }
        if noise != self.session.noise_percent() {
            self.change(Change::NoisePercent(noise));
        }
    }

    /// The panel's push button: a push of the chosen force, direction and duration, from the
    /// next tick.
    pub fn push_now(&mut self) {
        self.go_live();
        let s = &self.settings;
        let (f, d) = button_push(s.push_force, s.push_direction_deg, s.push_duration);
        self.button_push = Some((f, self.sim().time() + d));
    }

    /// The run so far as a scenario that replays it bit for bit (`walker simulate`,
    /// `walker headless`).
    pub fn recording(&self) -> Scenario {
        let mut s = self.session.recording();
        let events = s.events.len();
        s.description = format!(
            "Recorded in `walker window` from scenario `{}`: {events} events over {:.3} s.",
            self.base.name,
            s.duration.unwrap_or(self.sim().time())
        );
        s.name = "recorded".into();
        s
    }

    /// Writes [`Live::recording`] to `path` (atomically) and says so in the panel.
    pub fn save(&mut self, path: &Path) -> Result<()> {
        let scenario = self.recording();
        // Its gait and params paths from the saved file: it replays from any folder.
        let text = scenario.to_toml_at(path).map_err(anyhow::Error::msg)?;
        walker_sim::files::write_atomic("--record", path, text.as_bytes())?;
        self.notice = Some(format!(
            "saved {} ({} events, {:.3} s)",
            path.display(),
            scenario.events.len(),
            scenario.duration.unwrap_or(self.sim().time())
        ));
        Ok(())
    }

    /// **record GIF**: the last `seconds` of the run (at most the timeline's), rendered by
    /// `walker headless` from the recording, at `width`x`height` and 25 fps, to
    /// [`Live::clip_path`].
    pub fn record_gif(&mut self, seconds: f64, (width, height): (u32, u32)) -> Result<()> {
        if self.clip.is_some() {
            anyhow::bail!("a GIF is already being rendered");
        }
        let now = self.sim().time();
        let from = (now - clamp(seconds, CLIP_RANGE)).max(0.0);
        let frames = ((now - from) * CLIP_FPS).floor() as u32;
        if frames == 0 {
            anyhow::bail!("nothing to record yet");
        }
        let scenario =
            std::env::temp_dir().join(format!("walker-clip-{}.toml", std::process::id()));
        let text = self
            .recording()
            .to_toml_at(&scenario)
            .map_err(anyhow::Error::msg)?;
        walker_sim::files::write_atomic("record GIF", &scenario, text.as_bytes())?;
        let exe = match &self.walker_exe {
            Some(p) => p.clone(),
            None => std::env::current_exe()?,
        };
        let mut command = std::process::Command::new(exe);
        command
            .arg("headless")
            .arg("--scenario")
            .arg(&scenario)
            .args(["--from", &from.to_string(), "--frames", &frames.to_string()])
            .args([
                "--fps",
                &CLIP_FPS.to_string(),
                "--size",
                &format!("{width}x{height}"),
            ])
            .arg("--gif")
            .arg(&self.clip_path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped());
        if self.ghost.is_some() {
            command.arg("--twin");
        }
        let child = command.spawn()?;
        self.notice = Some(format!(
            "rendering {}: {frames} frames from t = {from:.2} s…",
            self.clip_path.display()
        ));
        self.clip = Some(Clip {
            child,
            path: self.clip_path.clone(),
            scenario,
        });
        Ok(())
    }

    /// Checks on the GIF being rendered; says in the panel when it is done.
    pub fn poll_clip(&mut self) {
        let Some(clip) = self.clip.as_mut() else {
            return;
        };
        let done = match clip.child.try_wait() {
            Ok(None) => return,
            Ok(Some(status)) => status,
            Err(e) => {
                self.error = Some(format!("record GIF: {e}"));
                self.clip = None;
                return;
            }
        };
        let mut stderr = String::new();
        if let Some(mut s) = clip.child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut s, &mut stderr);
        }
        let _ = std::fs::remove_file(&clip.scenario);
        if done.success() {
            self.notice = Some(format!("wrote {}", clip.path.display()));
        } else {
            self.error = Some(format!("record GIF failed: {}", stderr.trim()));
        }
        self.clip = None;
    }

    /// The recorded tick shown, while the timeline looks back.
    pub fn viewed(&self) -> Option<&Sample> {
        let t = self.view?;
        let samples = &self.sim().trajectory.samples;
        samples.get(samples.partition_point(|s| s.t < t))
    }

    /// Simulated time of the picture: the viewed tick's or the present.
    pub fn view_time(&self) -> f64 {
        self.viewed().map_or(self.sim().time(), |s| s.t)
    }

    /// The timeline's range: the oldest tick it can show, and the present.
    pub fn timeline(&self) -> (f64, f64) {
        let oldest_snapshot = self.snapshots.front().map_or(0.0, |s| s.sim.time());
        let first_sample = self
            .sim()
            .trajectory
            .samples
            .first()
            .map_or(self.sim().time(), |s| s.t);
        (oldest_snapshot.max(first_sample), self.sim().time())
    }

    /// Shows the recorded tick at (or just after) simulated time `t`; at or beyond the last
    /// recorded tick, the present. Pauses.
    pub fn seek(&mut self, t: f64) {
        self.settings.paused = true;
        let (oldest, now) = self.timeline();
        let samples = &self.sim().trajectory.samples;
        let t = t.clamp(oldest, now);
        self.view = match samples.get(samples.partition_point(|s| s.t < t)) {
            Some(s) if s.t < now => Some(s.t),
            _ => None,
        };
    }

    /// Moves the view by `ticks` recorded ticks (negative: back). Forward from the present
    /// simulates one tick per step.
    pub fn step_ticks(&mut self, ticks: i64) {
        self.settings.paused = true;
        let samples = &self.sim().trajectory.samples;
        let i = self
            .viewed()
            .map_or(samples.len(), |s| samples.partition_point(|x| x.t < s.t))
            as i64;
        let (j, len) = (i + ticks, samples.len() as i64);
        if j < len {
            let oldest = self.timeline().0;
            let samples = &self.sim().trajectory.samples;
            let j = j.max(samples.partition_point(|s| s.t < oldest) as i64) as usize;
            self.view = Some(samples[j].t);
        } else {
            self.view = None;
            self.run_ticks((j - len) as usize);
            self.target = self.target.max(self.sim().time());
        }
    }

    /// Moves the view by `seconds` of simulated time (negative: back); forward from the
    /// present simulates.
    pub fn step_seconds(&mut self, seconds: f64) {
        match self.view {
            None if seconds > 0.0 => {
                self.settings.paused = true;
                self.run_for(seconds);
            }
            _ => {
                let t = self.view_time() + seconds;
                self.seek(t);
            }
        }
    }

    /// Leaves the timeline for the present: when it was looking back, the run branches there
    /// (the future and its events are discarded, the session re-simulated from the snapshot
    /// before it).
    pub fn go_live(&mut self) {
        let Some(at) = self.view.take() else {
            return;
        };
        let Some(snapshot) = self.snapshots.iter().rev().find(|s| s.sim.time() <= at) else {
            return;
        };
        self.session.rewind(snapshot, at);
        self.snapshots.retain(|s| s.sim.time() <= at);
        self.trail.retain(|(t, _)| *t <= at);
        self.target = at;
        self.ended_at = None;
        self.drag = Vec2::zeros();
        self.drag_anchor = None;
        self.button_push = None;
        self.user_force = self.session.held_push();
        self.sync_settings();
        if self.ghost.is_some() {
            self.set_twin(true);
        }
    }

    /// Pauses or runs; running from a past tick branches there ([`Live::go_live`]).
    pub fn set_paused(&mut self, paused: bool) {
        if !paused {
            self.go_live();
        }
        self.settings.paused = paused;
    }

    /// The panel shows what the run's events set (a recording changes the mass, say).
    fn sync_settings(&mut self) {
        self.settings.controller = self.session.controller.inner.name().to_string();
        self.settings.stride = self.session.stride_mode();
        self.settings.lean = self.session.leaning();
        self.settings.torso_mass_scale = self.session.torso_mass_scale();
        self.settings.noise_percent = self.session.noise_percent();
        self.settings.gait = self.session.gait_path().map(Path::to_path_buf);
    }

    /// The skeleton in world coordinates (stance foot at its place on the ground), at the
    /// tick shown.
    pub fn skeleton(&self) -> Skeleton {
        let (x, foot) = match self.viewed() {
            Some(s) => (s.state, s.stance_foot_x),
            None => (*self.sim().state(), self.sim().stance_foot_x()),
        };
        Skeleton::new(&self.sim().plant.geometry, &x.q).translated(Vec2::new(foot, 0.0))
    }

    /// The trail's points over the [`HISTORY_S`] before the tick shown.
    pub fn trail_shown(&self) -> &[(f64, Vec2)] {
        let t = self.view_time();
        let from = self.trail.partition_point(|(tp, _)| *tp < t - HISTORY_S);
        let to = self.trail.partition_point(|(tp, _)| *tp <= t);
        &self.trail[from..to.max(from)]
    }

    /// The samples over the [`HISTORY_S`] before the tick shown (the plots).
    pub fn history_shown(&self) -> &[Sample] {
        let samples = &self.sim().trajectory.samples;
        let t = self.view_time();
        let from = samples.partition_point(|s| s.t < t - HISTORY_S);
        let to = match self.viewed() {
            Some(_) => samples.partition_point(|s| s.t <= t),
            None => samples.len(),
        };
        &samples[from..to.max(from)]
    }

    /// The stance leg at the tick shown.
    pub fn stance_leg(&self) -> Leg {
        self.viewed()
            .map_or(self.sim().stance_leg(), |s| s.stance_leg)
    }

    /// The forces on the walker at the tick shown, by the point they act at, less the mouse
    /// spring's (drawn as a spring): the scenario's pushes (on the torso's centre of mass or
    /// the hip), the panel's button and recorded pushes (on the torso).
    pub fn push_shown(&self) -> External {
        match self.viewed() {
            Some(s) => External {
                torso: s.push_torso(),
                hip: s.push_hip,
            },
            None => {
                let mut e = self
                    .sim()
                    .disturbances
                    .external_at(self.sim().time(), self.sim().step());
                e.torso += self.session.held_push() - self.drag;
                e
            }
        }
    }

    /// World position and velocity of the torso centre of mass, at the tick shown.
    pub fn torso_com(&self) -> (Vec2, Vec2) {
        let g = &self.sim().plant.geometry;
        let w = g.com[walker_sim::physics::kinematics::Link::Torso as usize];
        let (x, foot) = match self.viewed() {
            Some(s) => (s.state, s.stance_foot_x),
            None => (*self.sim().state(), self.sim().stance_foot_x()),
        };
        let pose = walker_sim::physics::kinematics::Pose::new(&x.q);
        let p = pose.position(&w) + Vec2::new(foot, 0.0);
        (p, pose.velocity(&w, &x.dq))
    }

    /// Sets the mouse spring's anchor (world), or releases it.
    pub fn set_drag(&mut self, anchor: Option<Vec2>) {
        if anchor.is_some() {
            self.go_live();
        }
        self.drag_anchor = anchor;
        self.update_drag();
    }

    fn update_drag(&mut self) {
        self.drag = match self.drag_anchor {
            Some(a) => {
                let (p, v) = self.torso_com();
                spring_force(a, p, v)
            }
            None => Vec2::zeros(),
        };
    }

    /// Advances the display clock by `dt` seconds of wall or frame time (scaled by the speed
    /// setting) and the simulation with it, tick by tick.
    pub fn advance(&mut self, dt: f64) {
        if self.settings.paused {
            return;
        }
        let speed = clamp(self.settings.speed, SPEED_RANGE);
        self.run_for(dt.clamp(0.0, 0.1) * speed);
    }

    /// Runs `seconds` of simulated time (also the paused "step" button).
    pub fn run_for(&mut self, seconds: f64) {
        self.go_live();
        self.target += seconds;
        while self.sim().outcome().is_none() && self.sim().time() + 1e-9 < self.target {
            self.tick();
        }
        self.sync_settings();
        // After the analytic walker's run ends, the ghost carries on.
        self.tick_ghost(self.target);
        if let Some(end) = self
            .ended_at
            .or_else(|| self.sim().outcome().map(|_| self.sim().time()))
        {
            self.ended_at = Some(end);
            // Auto-reset 1.5 s of display time after a fall.
            if self.settings.auto_reset && self.target - end > 1.5 && !self.walked() {
                self.reset();
            }
        }
        self.forget_past(self.sim().time());
    }

    /// Forgets what lies behind the timeline at simulated time `now`: the samples and the
    /// trail (but the plots' [`HISTORY_S`] before its start), the snapshots, and the impacts
    /// but the [`IMPACTS_BEFORE`] before the samples kept. However long the walk, the window
    /// keeps about [`TIMELINE_S`] + [`HISTORY_S`] of it.
    fn forget_past(&mut self, now: f64) {
        self.trail
            .retain(|(t, _)| *t >= now - TIMELINE_S - HISTORY_S);
        while self.snapshots.len() > 1 && self.snapshots[1].sim.time() <= now - TIMELINE_S {
            self.snapshots.pop_front();
        }
        // The oldest snapshot is at most a second older than the timeline (the floor holds
        // the bound whatever the snapshots).
        let oldest = self.timeline().0.min(now - TIMELINE_S);
        let keep = oldest.max(now - TIMELINE_S - SNAPSHOT_EVERY_S) - HISTORY_S;
        self.session
            .sim
            .trajectory
            .forget_before(keep, IMPACTS_BEFORE);
    }

    /// `n` control ticks (the panel then shows what the events set).
    fn run_ticks(&mut self, n: usize) {
        for _ in 0..n {
            self.tick();
        }
        self.sync_settings();
    }

    /// One control tick: the user's force (spring and button) enters the run's events when it
    /// changes, then the session ticks.
    fn tick(&mut self) {
        if self.sim().outcome().is_some() {
            return;
        }
        let t = self.sim().time();
        if self
            .snapshots
            .back()
            .is_none_or(|s| t - s.sim.time() >= SNAPSHOT_EVERY_S)
        {
            self.snapshots.push_back(self.session.snapshot());
        }
        self.update_drag();
        let button = match self.button_push {
            Some((f, end)) if t < end => f,
            _ => Vec2::zeros(),
        };
        let user = self.drag + button;
        if user != self.user_force {
            self.user_force = user;
            let _ = self.session.apply(Change::Push(user));
        }
        self.session.tick();
        self.compute = self.session.controller.last();
        self.follow_requests();
        self.tick_ghost(self.sim().time());
        let t = self.sim().time();
        if self.trail.last().is_none_or(|(tl, _)| t - tl >= 0.02) {
            let hip = self.skeleton().hip;
            self.trail.push((t, hip));
        }
    }

    /// The twin is asked for the gaits the session was asked for (the speed selector, a
    /// `speed` or `gait` event), and switches at its own impacts.
    fn follow_requests(&mut self) {
        if let Some(twin) = self.ghost.as_mut() {
            twin.follow(&self.session.controller.inner);
        }
    }

    /// Ticks the ghost up to simulated time `until`, pushed by the same forces as the analytic
    /// walker: the scheduled pushes (by the twin's own step count) and the events' (the mouse
    /// spring and the button among them).
    fn tick_ghost(&mut self, until: f64) {
        let held = self.session.held_push();
        if let Some(g) = self.ghost.as_mut() {
            while g.fell.is_none() && g.time() + 1e-9 < until {
                let push = self.session.sim.disturbances.push_at(g.time(), g.steps) + held;
                g.tick(push);
            }
        }
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.sim().outcome()
    }

    fn walked(&self) -> bool {
        self.sim().outcome().is_some_and(|o| o.walked())
    }
}

impl super::body::Shown for Live {
    fn advance(&mut self, dt: f64) {
        Live::advance(self, dt);
    }

    fn time(&self) -> f64 {
        self.sim().time()
    }

    fn points(&self) -> Vec<bevy::math::Vec2> {
        super::body::rabbit_points(&self.skeleton(), self.stance_leg())
    }

    fn focus(&self) -> bevy::math::Vec2 {
        super::body::v2(self.skeleton().hip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use walker_sim::physics::Controller;
    use walker_sim::physics::trajectory::ImpactEvent;

    fn live(controller: &str) -> Live {
        Live::new(Scenario {
            controller: controller.into(),
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap()
    }

    fn all_finite(l: &Live) -> bool {
        l.sim().state().is_finite()
            && l.sim().trajectory.samples.iter().all(|s| {
                s.state.is_finite() && s.u.iter().all(|v| v.is_finite()) && s.grf.normal.is_finite()
            })
    }

    /// The window's timing wrapper passes the MPC's fallback flag through to the trajectory:
    /// a non-finite state makes the QP fail, and the sample records it.
    #[test]
    fn fallback_ticks_reach_the_window_trajectory() {
        let mut l = live("mpc");
        l.run_for(0.01);
        assert!(l.sim().trajectory.samples.iter().all(|s| !s.fallback));
        let mut x = *l.sim().state();
        x.dq[2] = f64::NAN;
        let pose = walker_sim::physics::kinematics::Pose::new(&x.q);
        l.session.controller.control_at(0.0, &x, &pose);
        assert!(l.session.controller.fell_back());
    }

    /// The ghost follows the analytic walker (same controller, same pushes): undisturbed it
    /// stays within a hundredth of a radian over two steps; a 2000 N push fells both, and the
    /// twin's fall is reported, never a NaN on screen.
    #[test]
    fn the_rapier_twin_follows_and_falls_gracefully() {
        let mut l = live("ctpd");
        l.set_twin(true);
        l.run_for(1.0);
        let d = l.divergence().expect("twin shown");
        assert_eq!(d.twin_steps, d.analytic_steps);
        assert!(d.joint_angles.is_some_and(|q| q < 0.02), "{d:?}");
        assert!(d.hip_x.abs() < 0.01, "{d:?}");
        l.settings.push_force = 2000.0;
        l.settings.push_duration = 0.1;
        l.push_now();
        l.run_for(3.0);
        let d = l.divergence().expect("twin shown");
        assert!(d.twin_fell.is_some(), "{d:?}");
        if let Some(s) = l.twin_skeleton() {
            assert!(
                s.hip
                    .iter()
                    .chain(s.swing_foot.iter())
                    .all(|v| v.is_finite())
            );
        }
        l.set_twin(false);
        assert!(l.divergence().is_none());
    }

    #[test]
    fn a_2000_newton_push_ends_in_a_reported_fall() {
        let mut l = live("ctpd");
        l.run_for(0.2);
        l.settings.push_force = 2000.0;
        l.settings.push_duration = 0.1;
        l.push_now();
        l.run_for(3.0);
        assert!(
            matches!(l.outcome(), Some(Outcome::Fell { .. })),
            "{:?}",
            l.outcome()
        );
        assert!(all_finite(&l));
    }

    #[test]
    fn mass_scale_and_noise_at_the_ends_of_their_ranges_never_diverge() {
        for (mass, noise) in [
            (0.5, 0.0),
            (3.0, 0.0),
            (1.0, 100.0),
            (3.0, 100.0),
            (f64::NAN, f64::INFINITY),
        ] {
            let mut l = live("ctpd-sat");
            l.settings.torso_mass_scale = mass;
            l.settings.noise_percent = noise;
            l.apply_plant_settings();
            assert!(l.settings.torso_mass_scale.is_finite() && l.settings.noise_percent <= 100.0);
            l.run_for(4.0);
            assert!(all_finite(&l), "mass {mass} noise {noise}");
            if let Some(Outcome::Fell { reason, .. }) = l.outcome() {
                assert_ne!(
                    reason,
                    walker_sim::physics::FallReason::Diverged,
                    "mass {mass} noise {noise}"
                );
            }
        }
    }

    #[test]
    fn dragging_the_torso_underground_is_a_fall_not_a_crash() {
        let mut l = live("ctpd");
        l.run_for(0.1);
        let (com, _) = l.torso_com();
        l.set_drag(Some(Vec2::new(com.x, -1.0)));
        l.run_for(2.0);
        assert!(matches!(l.outcome(), Some(Outcome::Fell { .. })));
        assert!(l.drag.norm() <= DRAG_MAX_N + 1e-9);
        assert!(all_finite(&l));
    }

    #[test]
    fn reset_restarts_and_auto_reset_follows_a_fall() {
        let mut l = live("ctpd-sat");
        l.settings.dq5dot = -0.4;
        l.reset();
        l.settings.auto_reset = true;
        l.run_for(0.5);
        assert!(l.outcome().is_some(), "falls within the first step");
        l.run_for(2.0);
        assert!(
            l.outcome().is_none() || l.sim().time() < 0.5,
            "auto-reset restarted the run"
        );
    }

    #[test]
    fn switching_controller_keeps_walking() {
        let mut l = live("ctpd");
        l.run_for(1.0);
        l.set_controller("ctpd-sat");
        l.run_for(2.0);
        assert!(l.outcome().is_none());
        assert_eq!(l.settings.controller, "ctpd-sat");
        l.set_controller("nope");
        assert!(l.error.as_deref().unwrap().contains("unknown controller"));
    }

    /// A gait requested while walking takes over through one transition step, and the walk
    /// goes on; a missing file is reported, not a crash.
    #[test]
    fn a_requested_speed_switches_through_a_transition_step() {
        let gait = |v: &str| {
            PathBuf::from(format!(
                "{}/../assets/gaits/hzd-{v}.json",
                env!("CARGO_MANIFEST_DIR")
            ))
        };
        let mut l = Live::new(Scenario {
            controller: "ctpd".into(),
            gait: Some(gait("0.7")),
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap();
        l.run_for(1.0);
        assert_eq!(l.gait_phase(), Phase::Steady("hzd-0.7".into()));
        l.request_gait(&gait("0.8"));
        assert!(matches!(l.gait_phase(), Phase::Pending { .. }));
        l.run_for(0.6);
        assert!(
            matches!(l.gait_phase(), Phase::Transition { .. }),
            "{:?}",
            l.gait_phase()
        );
        l.run_for(3.0);
        assert_eq!(l.gait_phase(), Phase::Steady("hzd-0.8".into()));
        assert!(l.outcome().is_none() && all_finite(&l));
        l.request_gait(Path::new("no/such/gait.json"));
        assert!(l.error.as_deref().unwrap().contains("no/such/gait.json"));
        assert_eq!(l.settings.gait, Some(gait("0.8")));
    }

    /// The timeline: looking back at tick k shows the state recorded at tick k; running again
    /// from there re-simulates to exactly that state, and with no new input reproduces the
    /// original run bit for bit.
    #[test]
    fn rewinding_shows_a_recorded_tick_and_resuming_reproduces_the_run() {
        let mut l = live("ctpd");
        l.settings.push_force = 60.0;
        l.run_for(0.7);
        l.push_now();
        l.run_for(2.8);
        let original = l.sim().trajectory.samples.clone();
        let impacts = l.sim().trajectory.impacts.len();
        assert!(impacts >= 5 && l.outcome().is_none());
        l.set_paused(true);
        let k = original.iter().position(|s| s.t >= 1.2345).unwrap();
        l.seek(original[k].t);
        assert_eq!(l.viewed().unwrap(), &original[k]);
        let expected = Skeleton::new(&l.sim().plant.geometry, &original[k].state.q)
            .translated(Vec2::new(original[k].stance_foot_x, 0.0));
        assert_eq!(l.skeleton(), expected);
        assert_eq!(l.history_shown().last().unwrap(), &original[k]);
        // One tick back and forward with the arrow keys' calls, then run.
        l.step_ticks(-1);
        assert_eq!(l.viewed().unwrap(), &original[k - 1]);
        l.step_ticks(1);
        assert_eq!(l.viewed().unwrap(), &original[k]);
        l.set_paused(false);
        assert_eq!(l.sim().time(), original[k].t);
        assert_eq!(l.sim().state(), &original[k].state);
        assert_eq!(l.sim().trajectory.samples, original[..k]);
        l.run_for(3.5 - original[k].t);
        let again = &l.sim().trajectory.samples;
        assert_eq!(again.len(), original.len());
        assert!(
            again == &original,
            "the resumed run differs from the original"
        );
        assert_eq!(l.sim().trajectory.impacts.len(), impacts);
    }

    /// A branch: a push after a rewind changes the future, and the recording holds the events
    /// before the branch point and the new push, not the discarded ones.
    #[test]
    fn resuming_from_an_earlier_tick_discards_the_future_events() {
        let mut l = live("ctpd");
        l.settings.push_force = 80.0;
        l.run_for(1.0);
        l.push_now();
        l.run_for(1.0);
        assert_eq!(l.recording().events.len(), 2, "push on and off");
        l.seek(0.5);
        l.set_paused(false);
        assert!(l.recording().events.is_empty());
        l.settings.push_force = 30.0;
        l.push_now();
        l.run_for(0.5);
        let events = l.recording().events;
        assert_eq!(events.len(), 2);
        assert_eq!(events[0].push, Some([30.0, 0.0]));
        assert!(events[0].t >= 0.5 && events[0].t < 0.502, "{:?}", events[0]);
    }

    /// Memory stays bounded over a long session: samples, trail and snapshots cover the last
    /// 30 s (and the plots' 6 s before them), however long the walk.
    #[test]
    fn the_timeline_keeps_a_bounded_history() {
        let mut l = live("ctpd");
        for _ in 0..90 {
            l.run_for(1.0);
        }
        assert!(l.outcome().is_none());
        let (oldest, now) = l.timeline();
        assert!(now - oldest >= TIMELINE_S - 1e-9, "{oldest} .. {now}");
        assert!(now - oldest <= TIMELINE_S + SNAPSHOT_EVERY_S + 1e-9);
        assert!(l.snapshots.len() <= 32, "{}", l.snapshots.len());
        let samples = l.sim().trajectory.samples.len();
        assert!(samples < 38_000, "{samples}");
        // About two steps a second: the timeline's, and a few before it; not all 180.
        let impacts = l.sim().trajectory.impacts.len();
        assert!(impacts <= 90 + IMPACTS_BEFORE, "{impacts}");
        l.seek(0.0);
        assert!((l.view_time() - oldest).abs() < 2e-3);
    }

    /// A day in the window, through its own structures: an impact every 0.5 s of simulated
    /// time (a sample every 10 ms, a trail point every 20 ms) for 24 h, the window forgetting
    /// as it does after each frame. What it keeps stays under a bound that does not grow
    /// with the walk (every impact was kept: 172 800 of them, 40 MB a day).
    #[test]
    fn a_day_of_walking_keeps_a_bounded_history() {
        let mut l = live("ctpd");
        l.run_for(0.6);
        let imp = l.sim().trajectory.impacts[0];
        let sample = l.sim().trajectory.samples[0];
        let t0 = l.sim().time();
        let per_window = ((TIMELINE_S + SNAPSHOT_EVERY_S + HISTORY_S) / 0.5).ceil() as usize + 2;
        let bound = per_window + IMPACTS_BEFORE;
        let mut most = 0;
        for k in 1..=(24 * 3600 * 2) {
            let t = t0 + k as f64 * 0.5;
            let traj = &mut l.session.sim.trajectory;
            for j in 0..50 {
                let ts = t - 0.5 + j as f64 * 0.01;
                traj.samples.push(Sample { t: ts, ..sample });
                if j % 2 == 0 {
                    l.trail.push((ts, Vec2::zeros()));
                }
            }
            l.session
                .sim
                .trajectory
                .impacts
                .push(ImpactEvent { t, step: k, ..imp });
            l.forget_past(t);
            most = most.max(l.sim().trajectory.impacts.len());
        }
        let traj = &l.sim().trajectory;
        assert!(most <= bound, "{most} impacts kept (bound {bound})");
        assert!(
            most >= per_window - 4,
            "the timeline's impacts are kept: {most}"
        );
        assert_eq!(traj.impacts.last().unwrap().step, 24 * 3600 * 2);
        let bytes = most * std::mem::size_of::<ImpactEvent>()
            + traj.samples.len() * std::mem::size_of::<Sample>()
            + l.trail.len() * std::mem::size_of::<(f64, Vec2)>();
        assert!(bytes < 1 << 20, "{bytes} bytes kept after a day");
        assert!(traj.samples.len() <= 3800, "{}", traj.samples.len());
        assert!(l.trail.len() <= 1850, "{}", l.trail.len());
        println!("after a simulated day: {most} impacts at most, {bytes} bytes of history");
    }

    /// The twin follows a speed switch: the gait requested from the selector takes over at
    /// the twin's own impacts, through the transition step, as it does for the analytic
    /// walker, and the twin keeps walking (it stayed on the old gait).
    #[test]
    fn the_twin_follows_a_speed_switch() {
        let mut l = Live::new(Scenario {
            controller: "ctpd".into(),
            gait: Some(PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../assets/gaits/hzd-0.7.json"
            ))),
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap();
        l.set_twin(true);
        l.run_for(1.0);
        let twin = || Phase::Steady("hzd-0.7".into());
        assert_eq!(l.ghost.as_ref().unwrap().phase(), twin());
        l.request_speed(0.8);
        assert!(
            matches!(l.ghost.as_ref().unwrap().phase(), Phase::Pending { .. }),
            "{:?}",
            l.ghost.as_ref().unwrap().phase()
        );
        l.run_for(4.0);
        assert_eq!(l.gait_phase(), Phase::Steady("hzd-0.8".into()));
        let d = l.divergence().unwrap();
        assert_eq!(
            l.ghost.as_ref().unwrap().phase(),
            Phase::Steady("hzd-0.8".into())
        );
        assert!(d.twin_fell.is_none(), "{d:?}");
        // Walking beside it (its own contacts put it about a step behind in 5 s).
        assert!(d.twin_steps + 1 >= d.analytic_steps, "{d:?}");
    }

    /// A push at the hip is shown at the hip, live and when looking back, and the samples
    /// carry where it acts; a push on the torso stays at the torso.
    #[test]
    fn a_hip_push_is_shown_where_it_acts() {
        use walker_sim::control::scenario::PushSpec;
        use walker_sim::physics::PushPoint;
        let push = |at| PushSpec {
            force: 30.0,
            vertical: -10.0,
            step: Some(0),
            at,
            ..PushSpec::default()
        };
        let mut l = Live::new(Scenario {
            push: vec![push(PushPoint::Hip), push(PushPoint::TorsoCom)],
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap();
        l.run_for(0.2);
        let f = Vec2::new(30.0, -10.0);
        assert_eq!(l.push_shown().hip, f);
        assert_eq!(l.push_shown().torso, f);
        let s = *l.sim().trajectory.samples.last().unwrap();
        assert_eq!((s.push, s.push_hip), (f * 2.0, f));
        assert_eq!(s.push_torso(), f);
        l.seek(0.1);
        assert_eq!(l.push_shown().hip, f);
        l.set_paused(false);
        let only_hip = Live::new(Scenario {
            push: vec![push(PushPoint::Hip)],
            steps: 100_000,
            ..Scenario::default()
        });
        let mut l = only_hip.unwrap();
        l.run_for(0.2);
        assert_eq!(l.push_shown().hip, f);
        assert_eq!(l.push_shown().torso, Vec2::zeros());
    }

    /// A run made in the window replays the same in `simulate` (a session run to its end) and
    /// in `headless` (the window's own loop on the recording, frame by frame at 30 fps).
    #[test]
    fn a_recording_replays_alike_in_simulate_and_headless() {
        let mut l = live("ctpd");
        l.run_for(0.5);
        l.settings.push_force = 70.0;
        l.push_now();
        l.run_for(0.3);
        let (com, _) = l.torso_com();
        l.set_drag(Some(com + Vec2::new(0.3, 0.05)));
        l.run_for(0.25);
        l.set_drag(None);
        l.settings.noise_percent = 12.0;
        l.apply_plant_settings();
        l.run_for(1.0);
        let recording = l.recording();
        assert!(recording.events.len() > 200, "{}", recording.events.len());
        let window = l.sim().trajectory.samples.clone();
        let (simulated, outcome) = Session::new(&recording, Timing::Latest).unwrap().run();
        assert!(
            simulated.samples == window,
            "simulate differs from the window"
        );
        let mut headless = Live::new(recording).unwrap();
        for _ in 0..80 {
            headless.run_for(1.0 / 30.0);
        }
        assert_eq!(headless.outcome(), Some(outcome));
        assert!(
            headless.sim().trajectory.samples == window,
            "headless differs from the window"
        );
    }

    /// The layers chosen in the window apply from that tick, are recorded as events, survive a
    /// reset, and the recording replays bit for bit: PI on the 0.5 m/s library gait, then the
    /// lean under a push, then the library layer with PI.
    #[test]
    fn layers_chosen_in_the_window_are_recorded_and_replay() {
        let mut l = Live::new(Scenario {
            controller: "ctpd".into(),
            gait: Some(PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../assets/gaits/hzd-0.5.json"
            ))),
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap();
        l.run_for(0.6);
        l.set_stride(StrideMode::Pi);
        assert_eq!(l.settings.stride, StrideMode::Pi);
        assert!(l.session.controller.inner.stride().is_some());
        l.run_for(1.0);
        l.set_lean(true);
        assert!(l.settings.lean);
        l.settings.push_force = 20.0;
        l.settings.push_duration = 0.4;
        l.push_now();
        l.run_for(1.0);
        let lean = l.session.controller.inner.lean().unwrap();
        assert!(lean.torque().is_finite());
        l.set_stride(StrideMode::LibraryPi);
        l.run_for(1.5);
        assert!(l.outcome().is_none(), "{:?}", l.outcome());
        let recording = l.recording();
        let layers: Vec<_> = recording
            .events
            .iter()
            .filter_map(|e| e.more.as_ref())
            .filter(|m| m.stride.is_some() || m.lean.is_some())
            .collect();
        assert_eq!(layers.len(), 3, "{:?}", recording.events);
        let text = recording.to_toml().unwrap();
        assert!(text.contains("stride = \"library+pi\"") && text.contains("lean = true"));
        let window = l.sim().trajectory.samples.clone();
        let (replayed, _) = Session::new(&recording, Timing::Latest).unwrap().run();
        assert!(
            replayed.samples == window,
            "the replay differs from the window"
        );
        // A reset keeps the layers chosen.
        l.reset();
        assert_eq!(l.session.stride_mode(), StrideMode::LibraryPi);
        assert!(l.session.leaning());
    }
}
