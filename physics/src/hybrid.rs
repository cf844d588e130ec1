//! The hybrid simulator of walking: stance ODE → impact event → impact map → relabel,
//! repeated (thesis 2.13, 2.23; book 3.4). A controller is sampled at a fixed rate (1 kHz by
//! default) and its torques are held over each period (zero-order hold).
//!
//! The event is the swing-foot height crossing zero downward (book's `S`): in front of the
//! stance foot it is an impact, behind it a scuff. A run starts from a pre-impact state `x-`
//! (thesis 3.75) and begins with its impact, as the thesis does (`x+ = Delta(x-)`). After an
//! initial-state offset the new swing foot may start below the ground; it must rise before it
//! can land, so only downward crossings from above count.
//!
//! After an impact the control clock restarts: the controller is sampled at the impact instant.

use crate::contact::Reaction;
use crate::disturbance::Disturbances;
use crate::dynamics::Model;
use crate::impact::ImpactViolation;
use crate::integrate::{self, Integrator};
use crate::kinematics::Pose;
use crate::state::{State, Torques, Vec2};
use crate::trajectory::{FallReason, ImpactEvent, Leg, Outcome, Sample, Trajectory};
use nalgebra::SVector;

/// A feedback law sampled by the simulator.
pub trait Controller {
    /// The torques to hold over the next control period, from the measured state.
    fn control(&mut self, t: f64, x: &State) -> Torques;

    /// The same, given the pose of `x.q` the simulator has already evaluated (a controller
    /// with a model of its own can skip the trigonometry). Must equal `control`.
    fn control_at(&mut self, t: f64, x: &State, _pose: &Pose) -> Torques {
        self.control(t, x)
    }

    /// Called after each impact with the relabelled post-impact state (a new step begins).
    fn on_impact(&mut self, _t: f64, _post: &State) {}

    /// Whether the last command came from a fallback law because the controller's own method
    /// failed (an optimiser that did not converge). Recorded in each [`Sample`].
    fn fell_back(&self) -> bool {
        false
    }
}

/// A boxed controller is a controller (the registry hands them out boxed).
impl<C: Controller + ?Sized> Controller for Box<C> {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        (**self).control(t, x)
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        (**self).control_at(t, x, pose)
    }

    fn on_impact(&mut self, t: f64, post: &State) {
        (**self).on_impact(t, post)
    }

    fn fell_back(&self) -> bool {
        (**self).fell_back()
    }
}

/// When a run is declared a fall, besides the impact-validity checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallLimits {
    /// m; the hip below this height is a fall (`hip-low`).
    pub min_hip_height: f64,
    /// s; no impact within this long after the last one is `stalled`.
    pub max_step_time: f64,
    /// m; the hip moving this far backward from the farthest it got this step is `stalled`.
    pub max_backward_hip: f64,
    /// Enforce the friction cone `|F_T| <= mu F_N` in stance (`slip`).
    pub enforce_friction: bool,
    /// The stance foot is a pin that may pull on the ground: a negative normal force in
    /// stance is not a fall. The thesis' simulations evidently treat the foot so (README);
    /// off by default, because a point foot cannot pull.
    pub pinned_stance_foot: bool,
}

impl Default for FallLimits {
    fn default() -> Self {
        FallLimits {
            min_hip_height: 0.5,
            max_step_time: 2.0,
            max_backward_hip: 0.1,
            enforce_friction: false,
            pinned_stance_foot: false,
        }
    }
}

/// Settings of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// s, the zero-order-hold period of the controller (1 ms: thesis §3.7).
    pub control_period: f64,
    pub integrator: Integrator,
    /// Impacts after which the run ends as `Walked`.
    pub steps: usize,
    /// Ground friction coefficient for the impact and stance checks (thesis: 0.6).
    pub mu: f64,
    pub limits: FallLimits,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            control_period: 1e-3,
            integrator: Integrator::default(),
            steps: 10,
            mu: 0.6,
            limits: FallLimits::default(),
        }
    }
}

/// A running simulation; advance it tick by tick (the window does) or `run` it to the end.
#[derive(Debug, Clone)]
pub struct HybridSim {
    pub plant: Model,
    pub config: SimConfig,
    pub disturbances: Disturbances,
    pub trajectory: Trajectory,
    state: State,
    t: f64,
    step: usize,
    stance_leg: Leg,
    stance_foot_x: f64,
    step_start: f64,
    hip_x_max: f64,
    h_hint: f64,
    /// Swing-foot height at `state` (the event function).
    swing_height: f64,
    /// The pose of `state.q`, when the event function already evaluated it.
    pose: Option<Pose>,
    outcome: Option<Outcome>,
}

impl HybridSim {
    /// Starts a run from the pre-impact state `x_minus`: its impact is applied first
    /// (without validity checks: it is how the thesis initialises, and offsets may make it
    /// unphysical), and step 0 begins at t = 0 with leg 1 in stance.
    pub fn new(
        plant: Model,
        config: SimConfig,
        disturbances: Disturbances,
        x_minus: &State,
    ) -> HybridSim {
        let post = plant.impact(x_minus).post;
        let pose = Pose::new(&post.q);
        let hip_x = pose.position(&plant.geometry.hip).x;
        let swing_height = pose.position(&plant.geometry.swing_foot).y;
        // One sample per tick: reserve for the run (capped) so the 1 kHz loop does not
        // reallocate and copy the record as it grows.
        let expected = (config.steps.min(20) as f64 * 0.6 / config.control_period) as usize;
        let mut trajectory = Trajectory::default();
        trajectory.samples.reserve(expected);
        HybridSim {
            plant,
            config,
            disturbances,
            trajectory,
            state: post,
            t: 0.0,
            step: 0,
            stance_leg: Leg::One,
            stance_foot_x: 0.0,
            step_start: 0.0,
            hip_x_max: hip_x,
            h_hint: config.control_period,
            swing_height,
            pose: Some(pose),
            outcome: if post.is_finite() {
                None
            } else {
                Some(Outcome::Fell {
                    step: 0,
                    time: 0.0,
                    reason: FallReason::Diverged,
                })
            },
        }
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    /// Index of the step in progress.
    pub fn step(&self) -> usize {
        self.step
    }

    pub fn stance_leg(&self) -> Leg {
        self.stance_leg
    }

    /// World x of the stance foot.
    pub fn stance_foot_x(&self) -> f64 {
        self.stance_foot_x
    }

    /// `Some` once the run has ended.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// A copy without the recorded samples and impacts (a snapshot to resume from).
    pub fn clone_without_record(&self) -> HybridSim {
        HybridSim {
            plant: self.plant.clone(),
            config: self.config,
            disturbances: self.disturbances.clone(),
            trajectory: Trajectory::default(),
            state: self.state,
            t: self.t,
            step: self.step,
            stance_leg: self.stance_leg,
            stance_foot_x: self.stance_foot_x,
            step_start: self.step_start,
            hip_x_max: self.hip_x_max,
            h_hint: self.h_hint,
            swing_height: self.swing_height,
            pose: self.pose,
            outcome: self.outcome,
        }
    }

    /// Ends the run here as walked, with the steps completed so far (a run limited by time,
    /// such as a recording that stops where it was saved). No effect on an ended run.
    pub fn end(&mut self) -> Outcome {
        *self
            .outcome
            .get_or_insert(Outcome::Walked { steps: self.step })
    }

    fn fall(&mut self, reason: FallReason) -> Option<Outcome> {
        self.outcome = Some(Outcome::Fell {
            step: self.step,
            time: self.t,
            reason,
        });
        self.outcome
    }

    /// One control period: sample the controller, hold its torques, integrate to the next
    /// tick or to an impact. `extra_force` is added to the scheduled pushes on the torso
    /// (the window's mouse drag). Returns the outcome once the run has ended.
    pub fn tick(&mut self, controller: &mut dyn Controller, extra_force: Vec2) -> Option<Outcome> {
        if self.outcome.is_some() {
            return self.outcome;
        }
        let pose = match self.pose.take() {
            Some(p) => p,
            None => Pose::new(&self.state.q),
        };
        let commanded = controller.control_at(self.t, &self.state, &pose);
        let fallback = controller.fell_back();
        let u = match self.disturbances.noise.as_mut() {
            Some(noise) => noise.apply(&commanded),
            None => commanded,
        };
        let mut ext = self.disturbances.external_at(self.t, self.step);
        ext.torso += extra_force;
        let push = ext.total();
        let f_ext = (!ext.is_zero()).then_some(ext);
        let f_total = f_ext.map(|e| e.total());
        let x = self.state;

        // Stance force at the tick from the acceleration the held input produces.
        let st = self.plant.stance_at(pose, &x);
        let ddq = self.plant.accelerate_external(&st, &u, f_ext.as_ref());
        let grf = self.plant.ground_reaction_from_acceleration(
            &st.terms.pose,
            &x.dq,
            &ddq,
            f_total.as_ref(),
        );
        self.trajectory.samples.push(Sample {
            t: self.t,
            step: self.step,
            stance_leg: self.stance_leg,
            stance_foot_x: self.stance_foot_x,
            state: x,
            u,
            grf,
            push,
            push_hip: ext.hip,
            fallback,
        });
        if !(x.is_finite() && u.iter().all(|v| v.is_finite()) && ddq.iter().all(|v| v.is_finite()))
        {
            return self.fall(FallReason::Diverged);
        }
        if let Some(reason) = self
            .stance_violation(&grf)
            .or_else(|| self.posture_violation(&st.terms.pose))
        {
            return self.fall(reason);
        }

        let plant = &self.plant;
        let mut f = |xv: &SVector<f64, 10>| plant.stance_derivative(xv, &u, f_ext.as_ref());
        let swing_foot = plant.geometry.swing_foot;
        // The pose at the last event evaluation is the pose at the end of the tick: keep it
        // for the next tick's controller and stance terms.
        let last_pose = std::cell::Cell::new(None::<Pose>);
        let mut height = |xv: &SVector<f64, 10>| {
            let p = Pose::new(&xv.fixed_rows::<5>(0).into_owned());
            last_pose.set(Some(p));
            p.position(&swing_foot).y
        };
        let mut dx = SVector::<f64, 10>::zeros();
        dx.fixed_rows_mut::<5>(0).copy_from(&x.dq);
        dx.fixed_rows_mut::<5>(5).copy_from(&ddq);
        let adv = integrate::advance(
            self.config.integrator,
            &mut f,
            &mut height,
            &x.to_vector(),
            &dx,
            self.swing_height,
            self.config.control_period,
            &mut self.h_hint,
        );
        self.t += adv.elapsed;
        self.state = State::from_vector(&adv.x);
        self.swing_height = adv.g;
        // Valid only if the last evaluation was at the returned state (always for RK4 and
        // accepted adaptive steps; checked to be sure).
        self.pose = last_pose
            .take()
            .filter(|p| p.angle == crate::kinematics::absolute_angles(&self.state.q));
        if !self.state.is_finite() {
            return self.fall(FallReason::Diverged);
        }
        if adv.event {
            return self.land(controller);
        }
        if self.t - self.step_start > self.config.limits.max_step_time {
            return self.fall(FallReason::Stalled);
        }
        None
    }

    fn stance_violation(&self, grf: &Reaction) -> Option<FallReason> {
        if grf.normal < 0.0 && !self.config.limits.pinned_stance_foot {
            Some(FallReason::StanceLiftoff)
        } else if self.config.limits.enforce_friction
            && grf.tangential.abs() > self.config.mu * grf.normal
        {
            Some(FallReason::Slip)
        } else {
            None
        }
    }

    /// Hip too low, or moving backward; checked on the state at the start of each tick.
    fn posture_violation(&mut self, pose: &Pose) -> Option<FallReason> {
        let hip = pose.position(&self.plant.geometry.hip);
        self.hip_x_max = self.hip_x_max.max(hip.x);
        if hip.y < self.config.limits.min_hip_height {
            Some(FallReason::HipLow)
        } else if hip.x < self.hip_x_max - self.config.limits.max_backward_hip {
            Some(FallReason::Stalled)
        } else {
            None
        }
    }

    /// The swing foot reached the ground: impact (thesis 2.19–2.23) or scuff.
    fn land(&mut self, controller: &mut dyn Controller) -> Option<Outcome> {
        let pre = self.state;
        let imp = self.plant.impact(&pre);
        if imp.step.x <= 0.0 {
            return self.fall(FallReason::Scuff);
        }
        if let Err(v) = imp.check(self.config.mu) {
            return self.fall(match v {
                ImpactViolation::NegativeNormalImpulse => FallReason::StanceLiftoff,
                ImpactViolation::Slip => FallReason::Slip,
                ImpactViolation::NoLiftOff => FallReason::Scuff,
            });
        }
        let new_leg = self.stance_leg.other();
        self.trajectory.impacts.push(ImpactEvent {
            t: self.t,
            step: self.step,
            pre,
            post: imp.post,
            impulse: imp.impulse,
            step_vector: imp.step,
            new_stance_leg: new_leg,
        });
        self.state = imp.post;
        self.stance_leg = new_leg;
        self.stance_foot_x += imp.step.x;
        self.step += 1;
        self.step_start = self.t;
        let pose = Pose::new(&imp.post.q);
        self.hip_x_max = pose.position(&self.plant.geometry.hip).x;
        self.swing_height = pose.position(&self.plant.geometry.swing_foot).y;
        self.pose = Some(pose);
        controller.on_impact(self.t, &imp.post);
        if self.step >= self.config.steps {
            self.outcome = Some(Outcome::Walked { steps: self.step });
        }
        self.outcome
    }

    /// Runs to the end: `Walked` after `config.steps` impacts, or the first fall.
    pub fn run(mut self, controller: &mut dyn Controller) -> (Trajectory, Outcome) {
        loop {
            if let Some(outcome) = self.tick(controller, Vec2::zeros()) {
                return (self.trajectory, outcome);
            }
        }
    }
}
