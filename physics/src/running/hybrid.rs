//! The hybrid simulator of running (book 3.5, 9.1): stance on one point foot, take-off as a
//! control decision, flight, landing impact; and walking's impacts in the same stance, so
//! that one run can walk, run and walk again (§9.9).
//!
//! - **Stance** (3.86)–(3.93): the pinned model about the stance leg end. Its events: the
//!   controller's take-off surface `H_s^f(q) = θ_s(q) − θ_{s,0}^−` reaching zero (L.1616, a
//!   control decision: positions and velocities are continuous, the torques may jump,
//!   (3.102)), or the swing leg end reaching the ground, which is walking's impact (thesis
//!   2.19–2.23) ahead of the stance foot and a scuff behind it.
//! - **Take-off** is valid only if the leg leaves the ground: under the flight controller's
//!   first torques the leg end's vertical acceleration must be positive (book §3.5: the flight
//!   controller must give `ÿ_1 > 0`); otherwise the run falls (`take-off-failed`).
//! - **Flight** (3.79)–(3.85) in `(q; p_cm)` ([`super::flight`]); its event is a leg end
//!   reaching the ground: leg end 2 is the landing (3.98, [`super::landing`]), leg end 1 (the
//!   leg that took off) coming back down first is a fall (`flight-scuff`).
//! - In stance the normal force must stay positive (`stance-liftoff`) and, when enforced, in
//!   the friction cone (`slip`); a landing outside the cone is `landing-outside-cone`.
//!
//! The controller is sampled at a fixed rate with zero-order hold; the clock restarts at each
//! event, as in walking ([`crate::hybrid`]).

use super::flight::{FlightState, FlightVector};
use super::landing::LandingViolation;
use crate::contact::Reaction;
use crate::disturbance::Disturbances;
use crate::dynamics::Model;
use crate::hybrid::SimConfig;
use crate::impact::ImpactViolation;
use crate::integrate;
use crate::kinematics::Pose;
use crate::state::{Config, State, Torques, Vec2};
use crate::trajectory::{FallReason, Leg, Outcome};
use nalgebra::SVector;

/// The phase of a stride.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    Stance,
    Flight,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Stance => "stance",
            Phase::Flight => "flight",
        }
    }
}

/// A feedback law for a walker that may run: torques in stance and in flight, and the
/// take-off decision.
pub trait RunController {
    /// The torques to hold over the next control period in stance.
    fn stance(&mut self, t: f64, x: &State) -> Torques;

    /// The torques to hold over the next control period in flight.
    fn flight(&mut self, t: f64, x: &FlightState) -> Torques;

    /// `H_s^f(q)`: positive during a stance that will take off, reaching zero at take-off;
    /// `f64::INFINITY` while the controller walks.
    fn take_off_surface(&self, q: &Config) -> f64;

    /// Called at take-off with the flight state; `false` if no flight can be planned from it
    /// (the run then falls: `take-off-failed`).
    fn on_take_off(&mut self, t: f64, x: &FlightState) -> bool;

    /// Called after a landing with the relabelled stance state.
    fn on_landing(&mut self, t: f64, post: &State);

    /// Called after a walking step's impact with the relabelled stance state.
    fn on_impact(&mut self, t: f64, post: &State);
}

/// One control tick of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSample {
    pub t: f64,
    /// Strides (landings and walking impacts) completed before this tick.
    pub stride: usize,
    pub phase: Phase,
    /// The leg whose end is the origin of `state`: the stance leg, or in flight the leg that
    /// took off.
    pub leg: Leg,
    /// The pinned model's angles and rates about that leg end.
    pub state: State,
    /// World position of that leg end (on the ground in stance).
    pub base: Vec2,
    /// World position and velocity of the centre of mass.
    pub com: Vec2,
    pub com_velocity: Vec2,
    pub u: Torques,
    /// Stance ground reaction (zero in flight).
    pub grf: Reaction,
    /// The external force on the walker, N.
    pub push: Vec2,
}

/// What happened between ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunEvent {
    TakeOff {
        t: f64,
        stride: usize,
        /// The stance state at take-off.
        state: State,
        /// World x of the stance leg end that left.
        foot_x: f64,
    },
    Landing {
        t: f64,
        stride: usize,
        pre: FlightState,
        post: State,
        impulse: Reaction,
        /// World x of the landing point.
        point_x: f64,
    },
    /// A walking step's impact.
    Impact {
        t: f64,
        stride: usize,
        pre: State,
        post: State,
        impulse: Reaction,
        /// World x of the landing foot.
        point_x: f64,
    },
}

/// A run's record.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunTrajectory {
    pub samples: Vec<RunSample>,
    pub events: Vec<RunEvent>,
}

/// The state of the walker in its phase.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Body {
    Stance { x: State, foot: Vec2 },
    Flight(FlightState),
}

/// A run in progress.
#[derive(Debug, Clone)]
pub struct RunSim {
    pub plant: Model,
    pub config: SimConfig,
    pub disturbances: Disturbances,
    pub trajectory: RunTrajectory,
    body: Body,
    leg: Leg,
    t: f64,
    stride: usize,
    stride_start: f64,
    /// The event function at the current state.
    event: f64,
    outcome: Option<Outcome>,
}

impl RunSim {
    /// A run that starts in stance at `x`, its stance leg end at world `(foot_x, 0)`.
    pub fn from_stance(
        plant: Model,
        config: SimConfig,
        disturbances: Disturbances,
        x: State,
        foot_x: f64,
        controller: &dyn RunController,
    ) -> RunSim {
        let mut sim = RunSim {
            plant,
            config,
            disturbances,
            trajectory: RunTrajectory::default(),
            body: Body::Stance {
                x,
                foot: Vec2::new(foot_x, 0.0),
            },
            leg: Leg::One,
            t: 0.0,
            stride: 0,
            stride_start: 0.0,
            event: 0.0,
            outcome: None,
        };
        sim.event = sim.event_value(controller);
        sim
    }

    /// A run that starts at the take-off from stance state `x` (book 9.23: the Poincaré
    /// section of running), its stance leg end at world `(foot_x, 0)`.
    pub fn from_take_off(
        plant: Model,
        config: SimConfig,
        disturbances: Disturbances,
        x: State,
        foot_x: f64,
        controller: &mut dyn RunController,
    ) -> RunSim {
        let mut sim = RunSim::from_stance(plant, config, disturbances, x, foot_x, controller);
        sim.take_off(controller);
        sim
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn stride(&self) -> usize {
        self.stride
    }

    pub fn phase(&self) -> Phase {
        match self.body {
            Body::Stance { .. } => Phase::Stance,
            Body::Flight(_) => Phase::Flight,
        }
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// The flight state of the walker now (in stance, the stance state seen as one).
    pub fn flight_state(&self) -> FlightState {
        match self.body {
            Body::Stance { x, foot } => FlightState::from_stance(&self.plant, &x, foot),
            Body::Flight(f) => f,
        }
    }

    fn fall(&mut self, reason: FallReason) -> Option<Outcome> {
        self.outcome = Some(Outcome::Fell {
            step: self.stride,
            time: self.t,
            reason,
        });
        self.outcome
    }

    /// The event function of the phase: in stance the first of the take-off surface and
    /// the swing leg end's height to reach zero; in flight the landing leg end's height (the
    /// leg that took off starts on the ground, where an event function cannot be armed: its
    /// return to the ground is checked after every tick instead).
    fn event_value(&self, controller: &dyn RunController) -> f64 {
        match self.body {
            Body::Stance { x, .. } => {
                let swing = Pose::new(&x.q).position(&self.plant.geometry.swing_foot).y;
                swing.min(controller.take_off_surface(&x.q))
            }
            Body::Flight(f) => f.leg_end_two(&self.plant).y,
        }
    }

    /// One control period. `extra_force` is added to the scheduled pushes on the torso.
    pub fn tick(
        &mut self,
        controller: &mut dyn RunController,
        extra_force: Vec2,
    ) -> Option<Outcome> {
        if self.outcome.is_some() {
            return self.outcome;
        }
        let mut ext = self.disturbances.external_at(self.t, self.stride);
        ext.torso += extra_force;
        let push = ext.total();
        let f_ext = (!ext.is_zero()).then_some(ext);
        let dt = self.config.control_period;
        match self.body {
            // A stance that starts on or past the take-off surface (a run started there, or
            // a landing past it) takes off at once: the event function cannot cross.
            Body::Stance { x, .. } if controller.take_off_surface(&x.q) <= 0.0 => {
                return self.take_off(controller);
            }
            // Likewise a flight whose landing leg end is already at or below the ground,
            // coming down, lands at once.
            Body::Flight(fx)
                if fx.leg_end_two(&self.plant).y <= 0.0
                    && fx
                        .point_velocity(&self.plant, &self.plant.geometry.swing_foot)
                        .y
                        < 0.0 =>
            {
                return self.land(controller);
            }
            Body::Stance { x, foot } => {
                let commanded = controller.stance(self.t, &x);
                let u = self.noisy(&commanded);
                let st = self.plant.stance(&x);
                let ddq = self.plant.accelerate_external(&st, &u, f_ext.as_ref());
                let grf = self.plant.ground_reaction_from_acceleration(
                    &st.terms.pose,
                    &x.dq,
                    &ddq,
                    f_ext.map(|e| e.total()).as_ref(),
                );
                self.record(u, grf, push);
                if !(x.is_finite() && u.iter().all(|v| v.is_finite())) {
                    return self.fall(FallReason::Diverged);
                }
                if grf.normal < 0.0 {
                    return self.fall(FallReason::StanceLiftoff);
                }
                if self.config.limits.enforce_friction
                    && grf.tangential.abs() > self.config.mu * grf.normal
                {
                    return self.fall(FallReason::Slip);
                }
                let hip = st.terms.pose.position(&self.plant.geometry.hip);
                if hip.y < self.config.limits.min_hip_height {
                    return self.fall(FallReason::HipLow);
                }
                let plant = &self.plant;
                let mut f = |v: &SVector<f64, 10>| plant.stance_derivative(v, &u, f_ext.as_ref());
                let swing_foot = plant.geometry.swing_foot;
                let surface = |q: &Config| controller.take_off_surface(q);
                let mut g = |v: &SVector<f64, 10>| {
                    let q: Config = v.fixed_rows::<5>(0).into_owned();
                    Pose::new(&q).position(&swing_foot).y.min(surface(&q))
                };
                let mut dx = SVector::<f64, 10>::zeros();
                dx.fixed_rows_mut::<5>(0).copy_from(&x.dq);
                dx.fixed_rows_mut::<5>(5).copy_from(&ddq);
                let mut hint = dt;
                let adv = integrate::advance(
                    self.config.integrator,
                    &mut f,
                    &mut g,
                    &x.to_vector(),
                    &dx,
                    self.event,
                    dt,
                    &mut hint,
                );
                self.t += adv.elapsed;
                let x1 = State::from_vector(&adv.x);
                self.body = Body::Stance { x: x1, foot };
                self.event = adv.g;
                if !x1.is_finite() {
                    return self.fall(FallReason::Diverged);
                }
                if adv.event {
                    let swing = Pose::new(&x1.q).position(&self.plant.geometry.swing_foot).y;
                    if controller.take_off_surface(&x1.q) <= swing {
                        return self.take_off(controller);
                    }
                    return self.walking_impact(controller);
                }
            }
            Body::Flight(fx) => {
                let commanded = controller.flight(self.t, &fx);
                let u = self.noisy(&commanded);
                self.record(u, Reaction::default(), push);
                if !(fx.is_finite() && u.iter().all(|v| v.is_finite())) {
                    return self.fall(FallReason::Diverged);
                }
                let plant = &self.plant;
                let mut f = |v: &FlightVector| plant.flight_derivative(v, &u, f_ext.as_ref());
                let mut g = |v: &FlightVector| FlightState::from_vector(v).leg_end_two(plant).y;
                let v0 = fx.to_vector();
                let dx = f(&v0);
                let mut hint = dt;
                let adv = integrate::advance(
                    self.config.integrator,
                    &mut f,
                    &mut g,
                    &v0,
                    &dx,
                    self.event,
                    dt,
                    &mut hint,
                );
                self.t += adv.elapsed;
                let f1 = FlightState::from_vector(&adv.x);
                self.body = Body::Flight(f1);
                self.event = adv.g;
                if !f1.is_finite() {
                    return self.fall(FallReason::Diverged);
                }
                if adv.event {
                    return self.land(controller);
                }
                if f1.leg_end_one(&self.plant).y < 0.0 {
                    return self.fall(FallReason::FlightScuff);
                }
                if f1.point(&self.plant, &self.plant.geometry.hip).y
                    < self.config.limits.min_hip_height
                {
                    return self.fall(FallReason::HipLow);
                }
            }
        }
        if self.t - self.stride_start > self.config.limits.max_step_time {
            return self.fall(FallReason::Stalled);
        }
        None
    }

    fn noisy(&mut self, commanded: &Torques) -> Torques {
        match self.disturbances.noise.as_mut() {
            Some(noise) => noise.apply(commanded),
            None => *commanded,
        }
    }

    fn record(&mut self, u: Torques, grf: Reaction, push: Vec2) {
        let f = self.flight_state();
        let (state, base) = match self.body {
            Body::Stance { x, foot } => (x, foot),
            Body::Flight(fx) => (fx.pinned(), fx.leg_end_one(&self.plant)),
        };
        self.trajectory.samples.push(RunSample {
            t: self.t,
            stride: self.stride,
            phase: self.phase(),
            leg: self.leg,
            state,
            base,
            com: f.com,
            com_velocity: f.com_velocity,
            u,
            grf,
            push,
        });
    }

    /// Take-off (3.102): the flight begins with the stance's positions and velocities; the
    /// flight controller's first torques must lift the leg end.
    fn take_off(&mut self, controller: &mut dyn RunController) -> Option<Outcome> {
        let Body::Stance { x, foot } = self.body else {
            return None;
        };
        let fx = FlightState::from_stance(&self.plant, &x, foot);
        self.trajectory.events.push(RunEvent::TakeOff {
            t: self.t,
            stride: self.stride,
            state: x,
            foot_x: foot.x,
        });
        self.body = Body::Flight(fx);
        if !controller.on_take_off(self.t, &fx) {
            return self.fall(FallReason::TakeOffFailed);
        }
        let u = controller.flight(self.t, &fx);
        let ext = self.disturbances.external_at(self.t, self.stride);
        let acc = self
            .plant
            .flight_acceleration(&fx, &u, (!ext.is_zero()).then_some(&ext));
        let lift = fx.leg_end_one_acceleration(&self.plant, &acc).y;
        if lift.is_nan() || lift <= 0.0 {
            return self.fall(FallReason::TakeOffFailed);
        }
        self.event = self.event_value(controller);
        None
    }

    /// The landing of leg end 2 (3.98): the stance begins about it.
    fn land(&mut self, controller: &mut dyn RunController) -> Option<Outcome> {
        let Body::Flight(pre) = self.body else {
            return None;
        };
        let landing = self.plant.landing(&pre);
        if let Err(v) = landing.check(self.config.mu) {
            return self.fall(match v {
                LandingViolation::NegativeNormalImpulse => FallReason::StanceLiftoff,
                LandingViolation::OutsideCone => FallReason::LandingOutsideCone,
                LandingViolation::OtherLegDown => FallReason::FlightScuff,
            });
        }
        let point = Vec2::new(landing.point.x, 0.0);
        self.trajectory.events.push(RunEvent::Landing {
            t: self.t,
            stride: self.stride,
            pre,
            post: landing.post,
            impulse: landing.impulse,
            point_x: point.x,
        });
        self.next_stance(landing.post, point);
        controller.on_landing(self.t, &landing.post);
        self.event = self.event_value(controller);
        self.outcome
    }

    /// Walking's impact in stance (thesis 2.19–2.23), or a scuff behind the stance foot.
    fn walking_impact(&mut self, controller: &mut dyn RunController) -> Option<Outcome> {
        let Body::Stance { x, foot } = self.body else {
            return None;
        };
        let imp = self.plant.impact(&x);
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
        let point = Vec2::new(foot.x + imp.step.x, 0.0);
        self.trajectory.events.push(RunEvent::Impact {
            t: self.t,
            stride: self.stride,
            pre: x,
            post: imp.post,
            impulse: imp.impulse,
            point_x: point.x,
        });
        self.next_stance(imp.post, point);
        controller.on_impact(self.t, &imp.post);
        self.event = self.event_value(controller);
        self.outcome
    }

    fn next_stance(&mut self, post: State, foot: Vec2) {
        self.body = Body::Stance { x: post, foot };
        self.leg = self.leg.other();
        self.stride += 1;
        self.stride_start = self.t;
        if self.stride >= self.config.steps {
            self.outcome = Some(Outcome::Walked { steps: self.stride });
        }
    }

    /// Runs to the end: `Walked` after `config.steps` strides, or the first fall.
    pub fn run(mut self, controller: &mut dyn RunController) -> (RunTrajectory, Outcome) {
        if let Some(outcome) = self.outcome {
            return (self.trajectory, outcome);
        }
        loop {
            if let Some(outcome) = self.tick(controller, Vec2::zeros()) {
                return (self.trajectory, outcome);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Rates;

    /// Constant torques in stance and in flight, taking off when the phase `-q1 - q3/2 - q5`
    /// (book 6.111b) passes `theta_minus`.
    struct Constant {
        stance: Torques,
        flight: Torques,
        theta_minus: f64,
    }

    impl RunController for Constant {
        fn stance(&mut self, _t: f64, _x: &State) -> Torques {
            self.stance
        }
        fn flight(&mut self, _t: f64, _x: &FlightState) -> Torques {
            self.flight
        }
        fn take_off_surface(&self, q: &Config) -> f64 {
            self.theta_minus - (-q[0] - 0.5 * q[2] - q[4])
        }
        fn on_take_off(&mut self, _t: f64, _x: &FlightState) -> bool {
            true
        }
        fn on_landing(&mut self, _t: f64, _post: &State) {}
        fn on_impact(&mut self, _t: f64, _post: &State) {}
    }

    fn standing() -> State {
        State::new(Config::new(3.3, 3.0, -0.3, -0.6, 0.0), Rates::zeros())
    }

    fn config(enforce_friction: bool) -> SimConfig {
        let mut c = SimConfig {
            steps: 3,
            ..SimConfig::default()
        };
        c.limits.enforce_friction = enforce_friction;
        c
    }

    /// Without torques every body falls alike at take-off: the leg end accelerates at −g,
    /// it cannot leave the ground (book §3.5: the flight controller must give ÿ1 > 0).
    #[test]
    fn a_take_off_the_flight_torques_do_not_lift_fails() {
        let mut c = Constant {
            stance: Torques::zeros(),
            flight: Torques::zeros(),
            theta_minus: 0.0,
        };
        let x = standing();
        let sim = RunSim::from_take_off(
            Model::rabbit(),
            config(true),
            Disturbances::default(),
            x,
            0.0,
            &mut c,
        );
        let (trajectory, outcome) = sim.run(&mut c);
        assert!(
            matches!(
                outcome,
                Outcome::Fell {
                    reason: FallReason::TakeOffFailed,
                    ..
                }
            ),
            "{outcome:?}"
        );
        assert!(matches!(trajectory.events[0], RunEvent::TakeOff { .. }));
        // The same take-off with the take-off leg's knee bending hard lifts it off.
        let model = Model::rabbit();
        let fx = FlightState::from_stance(&model, &x, Vec2::zeros());
        let lift = |u: Torques| {
            let acc = model.flight_acceleration(&fx, &u, None);
            fx.leg_end_one_acceleration(&model, &acc).y
        };
        assert!(lift(Torques::zeros()) < 0.0);
        assert!(
            lift(Torques::new(0.0, 0.0, 60.0, 0.0)) > 0.0
                || lift(Torques::new(0.0, 0.0, -60.0, 0.0)) > 0.0
        );
    }

    /// Stance forces are checked at every tick: the reason given is the force recorded.
    #[test]
    fn a_stance_that_pulls_or_slides_falls_with_its_reason() {
        let mut seen = (false, false);
        for (k, u) in [
            Torques::new(80.0, 0.0, 0.0, 0.0),
            Torques::new(-80.0, 0.0, 0.0, 0.0),
            Torques::new(0.0, 0.0, 80.0, 0.0),
            Torques::new(0.0, 0.0, -80.0, 0.0),
            Torques::new(60.0, -60.0, 60.0, -60.0),
            Torques::new(-60.0, 60.0, -60.0, 60.0),
        ]
        .into_iter()
        .enumerate()
        {
            let mut c = Constant {
                stance: u,
                flight: Torques::zeros(),
                theta_minus: 10.0,
            };
            let sim = RunSim::from_stance(
                Model::rabbit(),
                config(true),
                Disturbances::default(),
                standing(),
                0.0,
                &c,
            );
            let (trajectory, outcome) = sim.run(&mut c);
            let last = trajectory.samples.last().unwrap();
            match outcome {
                Outcome::Fell {
                    reason: FallReason::StanceLiftoff,
                    ..
                } => {
                    // A pulling stance foot, or the swing foot's impact would pull (walking's
                    // reason for an impulse that does not push): the swing foot was coming down
                    // near the ground.
                    let pose = Pose::new(&last.state.q);
                    let swing = pose.position(&Model::rabbit().geometry.swing_foot);
                    let down = pose
                        .velocity(&Model::rabbit().geometry.swing_foot, &last.state.dq)
                        .y
                        < 0.0;
                    assert!(
                        last.grf.normal < 0.0 || (swing.y < 0.05 && down),
                        "{k}: {:?}, swing foot at {swing:?}",
                        last.grf
                    );
                    seen.0 |= last.grf.normal < 0.0;
                }
                Outcome::Fell {
                    reason: FallReason::Slip,
                    ..
                } => {
                    assert!(
                        last.grf.tangential.abs() > 0.6 * last.grf.normal,
                        "{k}: {:?}",
                        last.grf
                    );
                    seen.1 = true;
                }
                other => assert!(
                    matches!(other, Outcome::Fell { .. }),
                    "{k}: constant torques do not run: {other:?}"
                ),
            }
        }
        assert!(seen.0 && seen.1, "both reasons among the cases: {seen:?}");
    }

    /// Flights kicked off by constant torques end in the landing checks' reasons: a landing
    /// impulse outside the cone, the take-off leg back on the ground first, or a take-off
    /// that does not lift; none diverges.
    #[test]
    fn landings_are_checked() {
        let model = Model::rabbit();
        let mut reasons = Vec::new();
        for knee in [-80.0, 80.0] {
            for hip in [-60.0, 0.0, 60.0] {
                let mut c = Constant {
                    stance: Torques::zeros(),
                    flight: Torques::new(hip, -hip, knee, 0.0),
                    theta_minus: 0.0,
                };
                let mut x = standing();
                x.dq = Rates::new(-1.0, 1.0, 3.0, -1.0, -1.5);
                let sim = RunSim::from_take_off(
                    model.clone(),
                    config(false),
                    Disturbances::default(),
                    x,
                    0.0,
                    &mut c,
                );
                let (_, outcome) = sim.run(&mut c);
                if let Outcome::Fell { reason, .. } = outcome {
                    reasons.push(reason);
                }
            }
        }
        assert_eq!(reasons.len(), 6, "constant torques do not run: {reasons:?}");
        for r in [FallReason::LandingOutsideCone, FallReason::TakeOffFailed] {
            assert!(reasons.contains(&r), "{r:?} among {reasons:?}");
        }
        assert!(
            reasons
                .iter()
                .any(|r| matches!(r, FallReason::FlightScuff | FallReason::HipLow)),
            "a flight that comes down on its take-off leg: {reasons:?}"
        );
        assert!(!reasons.contains(&FallReason::Diverged), "{reasons:?}");
    }

    /// A hard downward push at take-off drives the take-off leg end back into the ground in
    /// the first instants of the flight, where no event function can be armed: the tick's
    /// check catches it at once (not a 2 s fall through the floor, `stalled`).
    #[test]
    fn a_flight_pushed_into_the_ground_falls_at_once() {
        use crate::disturbance::{Push, PushPoint, PushWindow};
        let model = Model::rabbit();
        let mut x = standing();
        x.dq = Rates::new(-1.0, 1.0, 3.0, -1.0, -1.5);
        for knee in [-80.0, 80.0] {
            let mut c = Constant {
                stance: Torques::zeros(),
                flight: Torques::new(0.0, 0.0, knee, 0.0),
                theta_minus: 0.0,
            };
            let fx = FlightState::from_stance(&model, &x, Vec2::zeros());
            let lift = {
                let acc = model.flight_acceleration(&fx, &c.flight, None);
                fx.leg_end_one_acceleration(&model, &acc).y
            };
            if lift <= 0.0 {
                continue;
            }
            let push = Push {
                force: Vec2::new(0.0, -3000.0),
                window: PushWindow::Step(0),
                at: PushPoint::TorsoCom,
            };
            let d = Disturbances {
                pushes: vec![push],
                noise: None,
            };
            let sim = RunSim::from_take_off(model.clone(), config(false), d, x, 0.0, &mut c);
            let (_, outcome) = sim.run(&mut c);
            let Outcome::Fell { time, reason, .. } = outcome else {
                panic!("{outcome:?}");
            };
            assert!(time < 0.05, "{reason:?} at {time}");
            assert!(
                matches!(reason, FallReason::TakeOffFailed | FallReason::FlightScuff),
                "{reason:?}"
            );
            return;
        }
        panic!("no knee torque lifts the leg");
    }
}
