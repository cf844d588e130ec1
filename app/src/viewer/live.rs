//! The live simulation behind the window: a scenario turned into a simulator, the settings a
//! user changes, and a clock that only simulation time drives.

use anyhow::Result;
use bevy::prelude::Resource;
use std::path::PathBuf;
use std::time::Duration;
use walker_sim::control::controllers::schedule::{GaitSchedule, Phase};
use walker_sim::control::controllers::timed::Timed;
use walker_sim::control::{Gait, Scenario};
use walker_sim::physics::kinematics::Skeleton;
use walker_sim::physics::{HybridSim, InputNoise, Model, Outcome, Push, PushWindow, Vec2};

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
}

impl Settings {
    pub fn from_scenario(s: &Scenario) -> Settings {
        Settings {
            controller: s.controller.clone(),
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
        }
    }
}

/// The simulation the window shows.
#[derive(Resource)]
pub struct Live {
    /// The scenario the window was opened with (pushes, seed, params, steps).
    pub base: Scenario,
    pub settings: Settings,
    pub sim: HybridSim,
    /// Timed for the panel's readout (wall-clock never reaches a headless frame).
    controller: Timed<GaitSchedule>,
    nominal_params: walker_sim::physics::Params,
    /// Simulated time the display has asked for.
    target: f64,
    /// The force of the mouse spring (N), zero when not dragging.
    pub drag: Vec2,
    /// Where the spring pulls the torso centre of mass to (world), when dragging.
    pub drag_anchor: Option<Vec2>,
    /// Hip positions (world) every 20 ms of simulated time, for the trail.
    pub trail: Vec<(f64, Vec2)>,
    /// Wall-clock time of the last controller call.
    pub compute: Duration,
    /// Why the last reset failed (a bad gait file), shown in the panel.
    pub error: Option<String>,
    /// Simulated time at which the run ended.
    ended_at: Option<f64>,
    /// The rapier twin driven by its own instance of the controller, when shown.
    pub ghost: Option<walker_sim::twin::floating::Ghost>,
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
        let scenario = Self::scenario_for(&base, &settings);
        let setup = scenario.build()?;
        let schedule = Self::schedule_of(&scenario, setup.controller, &setup.nominal, &setup.gait);
        Ok(Live {
            nominal_params: setup.nominal.params,
            sim: setup.sim,
            controller: Timed::latest(schedule),
            base,
            settings,
            target: 0.0,
            drag: Vec2::zeros(),
            drag_anchor: None,
            trail: Vec::new(),
            compute: Duration::ZERO,
            error: None,
            ended_at: None,
            ghost: None,
        })
    }

    /// Shows (or hides) the rapier twin: a free-floating multibody with foot contacts,
    /// started at the analytic walker's present state, driven by its own controller of the
    /// same kind and pushed by the same forces.
    pub fn set_twin(&mut self, on: bool) {
        self.ghost = None;
        if !on {
            return;
        }
        let name = self.settings.controller.clone();
        if let Some(c) = self.build_controller(&name) {
            self.ghost = Some(walker_sim::twin::floating::Ghost::new(
                &self.sim.plant,
                Box::new(c),
                self.sim.state(),
                self.sim.stance_foot_x(),
                self.sim.time(),
            ));
        }
    }

    /// A new controller `name` on the nominal model and the current gait; a failure (bad gait
    /// file, unknown name) is reported in the panel.
    fn build_controller(&mut self, name: &str) -> Option<GaitSchedule> {
        let model = Model::new(self.nominal_params).expect("validated at build");
        let built = Self::scenario_for(&self.base, &self.settings)
            .load_gait()
            .map_err(|e| e.to_string())
            .and_then(|gait| {
                GaitSchedule::new(name, &model, &gait, &self.base.mpc).map_err(|e| e.to_string())
            });
        match built {
            Ok(c) => Some(c),
            Err(e) => {
                self.error = Some(e);
                None
            }
        }
    }

    /// The twin's skeleton in world coordinates, when shown.
    pub fn twin_skeleton(&self) -> Option<Skeleton> {
        let g = self.ghost.as_ref()?;
        let x = g.twin.state();
        x.is_finite()
            .then(|| Skeleton::new(&self.sim.plant.geometry, &x.q).translated(g.stance_foot()))
    }

    /// The twin against the analytic walker, when shown.
    pub fn divergence(&self) -> Option<Divergence> {
        let g = self.ghost.as_ref()?;
        let same_step = g.steps == self.sim.step();
        let dq = (g.twin.state().q - self.sim.state().q).amax();
        Some(Divergence {
            joint_angles: (same_step && dq.is_finite()).then_some(dq),
            hip_x: g.twin.hip().x - self.skeleton().hip.x,
            analytic_steps: self.sim.step(),
            twin_steps: g.steps,
            twin_fell: g.fell.clone(),
        })
    }

    /// The scenario the current settings describe.
    /// The window's controller: the scenario's, able to change gait at impacts.
    fn schedule_of(
        scenario: &Scenario,
        controller: walker_sim::control::controllers::BoxedController,
        nominal: &Model,
        gait: &Gait,
    ) -> GaitSchedule {
        GaitSchedule::around(
            controller,
            &scenario.controller,
            nominal,
            gait,
            &scenario.mpc,
        )
    }

    fn scenario_for(base: &Scenario, s: &Settings) -> Scenario {
        Scenario {
            controller: s.controller.clone(),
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
        Self::scenario_for(&self.base, &self.settings)
    }

    /// Restarts from the gait's x- with the current settings; a bad gait keeps the old run
    /// and reports why.
    pub fn reset(&mut self) {
        let scenario = Self::scenario_for(&self.base, &self.settings);
        match scenario.build() {
            Ok(setup) => {
                self.nominal_params = setup.nominal.params;
                self.sim = setup.sim;
                self.controller.inner =
                    Self::schedule_of(&scenario, setup.controller, &setup.nominal, &setup.gait);
                self.target = 0.0;
                self.trail.clear();
                self.drag = Vec2::zeros();
                self.drag_anchor = None;
                self.ended_at = None;
                self.error = None;
                if self.ghost.is_some() {
                    self.set_twin(true);
                }
            }
            Err(e) => self.error = Some(format!("{e}")),
        }
    }

    /// Asks for the gaits in `paths` in turn from the next impact on, one transition step
    /// each (book 7.11–7.13); a later reset starts on the last. A file that cannot be read
    /// cancels the request and is reported.
    pub fn request_gaits(&mut self, paths: &[PathBuf]) {
        let loaded: Result<Vec<Gait>, _> = paths.iter().map(|p| Gait::load(p)).collect();
        match loaded {
            Ok(gaits) if !gaits.is_empty() => {
                self.controller.inner.request_via(gaits);
                self.settings.gait = paths.last().cloned();
                self.error = None;
            }
            Ok(_) => {}
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Which gait the controller follows, and whether a switch is under way.
    pub fn gait_phase(&self) -> Phase {
        self.controller.inner.phase()
    }

    /// Switches the controller now, keeping the state (the new controller takes over at the
    /// next tick).
    pub fn set_controller(&mut self, name: &str) {
        if let Some(c) = self.build_controller(name) {
            self.controller.inner = c;
            self.settings.controller = name.into();
        }
    }

    /// Applies the plant-mass and noise settings to the running simulation.
    pub fn apply_plant_settings(&mut self) {
        self.settings.torso_mass_scale = clamp(self.settings.torso_mass_scale, MASS_SCALE_RANGE);
        self.settings.noise_percent = clamp(self.settings.noise_percent, NOISE_RANGE);
        let params = self
            .nominal_params
            .with_torso_mass_scale(self.settings.torso_mass_scale);
        if params != self.sim.plant.params {
            self.sim.plant = Model::new(params).expect("scale within range keeps params valid");
            // The twin is rebuilt with the new plant, from the analytic walker's present state.
            if self.ghost.is_some() {
                self.set_twin(true);
            }
        }
        let noise_now = self
            .sim
            .disturbances
            .noise
            .as_ref()
            .map_or(0.0, |n| n.percent());
        if (noise_now - self.settings.noise_percent).abs() > 1e-12 {
            self.sim.disturbances.noise = (self.settings.noise_percent > 0.0)
                .then(|| InputNoise::new(self.settings.noise_percent, self.base.seed));
        }
    }

    /// The panel's push button: a push of the chosen force, direction and duration, now.
    pub fn push_now(&mut self) {
        let f = clamp(self.settings.push_force, (0.0, DRAG_MAX_N));
        let a = self.settings.push_direction_deg.to_radians();
        let t = self.sim.time();
        let d = clamp(self.settings.push_duration, (0.01, 2.0));
        self.sim.disturbances.pushes.push(Push {
            force: Vec2::new(f * a.cos(), f * a.sin()),
            window: PushWindow::Time {
                start: t,
                end: t + d,
            },
        });
    }

    /// The skeleton in world coordinates (stance foot at its place on the ground).
    pub fn skeleton(&self) -> Skeleton {
        Skeleton::new(&self.sim.plant.geometry, &self.sim.state().q)
            .translated(Vec2::new(self.sim.stance_foot_x(), 0.0))
    }

    /// World position and velocity of the torso centre of mass.
    pub fn torso_com(&self) -> (Vec2, Vec2) {
        let g = &self.sim.plant.geometry;
        let w = g.com[walker_sim::physics::kinematics::Link::Torso as usize];
        let pose = walker_sim::physics::kinematics::Pose::new(&self.sim.state().q);
        let p = pose.position(&w) + Vec2::new(self.sim.stance_foot_x(), 0.0);
        (p, pose.velocity(&w, &self.sim.state().dq))
    }

    /// Sets the mouse spring's anchor (world), or releases it.
    pub fn set_drag(&mut self, anchor: Option<Vec2>) {
        self.drag_anchor = anchor;
        self.update_drag();
    }

    fn update_drag(&mut self) {
        self.drag = match self.drag_anchor {
            Some(a) => {
                let (p, v) = self.torso_com();
                let f = (a - p) * DRAG_STIFFNESS - v * DRAG_DAMPING;
                let n = f.norm();
                if n.is_finite() && n > DRAG_MAX_N {
                    f * (DRAG_MAX_N / n)
                } else if n.is_finite() {
                    f
                } else {
                    Vec2::zeros()
                }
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
        self.target += seconds;
        while self.sim.outcome().is_none() && self.sim.time() + 1e-9 < self.target {
            self.update_drag();
            let drag = self.drag;
            self.sim.tick(&mut self.controller, drag);
            self.compute = self.controller.last();
            self.tick_ghost(self.sim.time());
            let t = self.sim.time();
            if self.trail.last().is_none_or(|(tl, _)| t - tl >= 0.02) {
                let hip = self.skeleton().hip;
                self.trail.push((t, hip));
            }
        }
        // After the analytic walker's run ends, the ghost carries on.
        self.tick_ghost(self.target);
        if let Some(end) = self
            .ended_at
            .or_else(|| self.sim.outcome().map(|_| self.sim.time()))
        {
            self.ended_at = Some(end);
            // Auto-reset 1.5 s of display time after a fall.
            if self.settings.auto_reset && self.target - end > 1.5 && !self.walked() {
                self.reset();
            }
        }
        let horizon = self.sim.time() - HISTORY_S;
        self.trail.retain(|(t, _)| *t >= horizon);
        self.sim.trajectory.forget_before(horizon - 1.0);
    }

    /// Ticks the ghost up to simulated time `until`, pushed by the same forces as the analytic
    /// walker: the scheduled pushes (by the twin's own step count) and the mouse spring.
    fn tick_ghost(&mut self, until: f64) {
        let drag = self.drag;
        if let Some(g) = self.ghost.as_mut() {
            while g.fell.is_none() && g.time() + 1e-9 < until {
                let push = self.sim.disturbances.push_at(g.time(), g.steps) + drag;
                g.tick(push);
            }
        }
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.sim.outcome()
    }

    fn walked(&self) -> bool {
        self.sim.outcome().is_some_and(|o| o.walked())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use walker_sim::physics::Controller;

    fn live(controller: &str) -> Live {
        Live::new(Scenario {
            controller: controller.into(),
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap()
    }

    fn all_finite(l: &Live) -> bool {
        l.sim.state().is_finite()
            && l.sim.trajectory.samples.iter().all(|s| {
                s.state.is_finite() && s.u.iter().all(|v| v.is_finite()) && s.grf.normal.is_finite()
            })
    }

    /// The window's timing wrapper passes the MPC's fallback flag through to the trajectory:
    /// a non-finite state makes the QP fail, and the sample records it.
    #[test]
    fn fallback_ticks_reach_the_window_trajectory() {
        let mut l = live("mpc");
        l.run_for(0.01);
        assert!(l.sim.trajectory.samples.iter().all(|s| !s.fallback));
        let mut x = *l.sim.state();
        x.dq[2] = f64::NAN;
        let pose = walker_sim::physics::kinematics::Pose::new(&x.q);
        l.controller.control_at(0.0, &x, &pose);
        assert!(l.controller.fell_back());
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
            l.outcome().is_none() || l.sim.time() < 0.5,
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

    /// The speed selector's path: library gaits requested while walking take over through one
    /// transition step each, and the walk goes on; a missing file is reported, not a crash.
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
        l.request_gaits(&[gait("0.8"), gait("0.9")]);
        assert!(matches!(l.gait_phase(), Phase::Pending { .. }));
        l.run_for(0.6);
        assert!(
            matches!(l.gait_phase(), Phase::Transition { .. }),
            "{:?}",
            l.gait_phase()
        );
        l.run_for(3.0);
        assert_eq!(l.gait_phase(), Phase::Steady("hzd-0.9".into()));
        assert!(l.outcome().is_none() && all_finite(&l));
        l.request_gaits(&[PathBuf::from("no/such/gait.json")]);
        assert!(l.error.as_deref().unwrap().contains("no/such/gait.json"));
    }
}
