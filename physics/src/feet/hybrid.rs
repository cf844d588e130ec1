//! The hybrid system of walking with feet, book (10.9): the flat phase, the toe roll, the
//! impact, sampled by a controller at a fixed rate with its torques held over each period
//! (as [`crate::hybrid`] does for point feet).
//!
//! The ground decides the stance foot's phase, not the controller: a flat foot stays flat
//! while the centre of pressure that holds it is strictly between heel and toe (10.114).
//! When it reaches the toe the foot starts to roll, which is the planned switch (10.8) if
//! the controller has begun its roll (at `θ_a = θ_{a,0}⁻` it jumps the torques so that
//! `q_N'' < 0`, book footnote 7) and a fall otherwise; at the heel it is always a fall. A
//! rolling foot whose heel comes back down, a normal force that is not positive, a force
//! outside the friction cone (10.112), a landing that is not flat or does not push, a
//! stance foot that does not lift after the impact (HI4.F): each ends the run with its
//! reason. The positions and velocities are continuous across the switch (10.8); the
//! accelerations are not (torque discontinuities are allowed, §10.2.6).

use super::{DOF, Feet, INPUTS, Motion, Phase, SOLE};
use crate::disturbance::{External, Push};
use crate::integrate::{self, Integrator};
use crate::state::Vec2;
use crate::trajectory::{FallReason, Outcome};
use nalgebra::{DVector, SVector};

/// The state `(q, q')` (14).
pub type FootState = SVector<f64, { 2 * DOF }>;
/// The joint torques (6).
pub type FootTorques = SVector<f64, INPUTS>;

/// A landing sole within this angle of flat (rad) lands flat; a steeper one is a fall: the
/// model of ch. 10 has no heel or toe strike.
pub const MAX_TILT: f64 = 0.05;
/// The stance toe rolling back within this angle of flat (rad) is the heel coming down.
const HEEL_DOWN: f64 = 1e-9;

/// What a controller commands for one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootCommand {
    pub u: FootTorques,
    /// Whether the controller has begun the toe roll (the foot may start to rotate).
    pub roll: bool,
}

/// A feedback law for a walker with feet.
pub trait FootController {
    /// The command to hold over the next period, from the state and the stance foot's phase.
    fn control(&mut self, t: f64, x: &FootState, phase: Phase) -> FootCommand;

    /// Called after each impact with the relabelled state (a new step, flat).
    fn on_impact(&mut self, _t: f64, _post: &FootState) {}

    /// The controller's switching surface `S_a^u` of (10.9), as a function that crosses zero
    /// downward where the controller switches laws (`θ_{a,0}⁻ − θ_a`): the simulator
    /// locates the crossing inside a period, as it does the impact, and samples the
    /// controller again there. `+∞` (the default) where there is none.
    fn switching(&self, _x: &FootState) -> f64 {
        f64::INFINITY
    }
}

/// One recorded control period (its start).
#[derive(Debug, Clone, PartialEq)]
pub struct FootSample {
    pub t: f64,
    pub step: usize,
    pub x: FootState,
    pub u: FootTorques,
    pub phase: Phase,
    /// The ground's force on the stance foot (N).
    pub force: Vec2,
    /// The centre of pressure and the foot-rotation indicator, from the stance toe (m).
    pub cop: f64,
    pub fri: f64,
    /// The stance toe's `x` in the world (m).
    pub stance_x: f64,
    /// The pushes acting over the period (N), by the point they act at.
    pub push: External,
}

/// An impact of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Landing {
    pub t: f64,
    /// The new stance toe's `x` in the world (m).
    pub stance_x: f64,
    /// The state just before, in the step's own labels.
    pub pre: FootState,
    pub impact: super::impact::FootImpact,
}

/// Settings of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootConfig {
    /// s, the zero-order-hold period (1 ms).
    pub control_period: f64,
    pub integrator: Integrator,
    /// Impacts after which the run has walked.
    pub steps: usize,
    /// The ground's friction coefficient (book ch. 6: 0.6).
    pub mu: f64,
    /// The hip below this height is a fall (m).
    pub min_hip_height: f64,
    /// No impact within this long is `stalled` (s).
    pub max_step_time: f64,
}

impl Default for FootConfig {
    fn default() -> Self {
        FootConfig {
            control_period: 1e-3,
            integrator: Integrator::Rk4 { substeps: 1 },
            steps: 10,
            mu: 0.6,
            min_hip_height: 0.4,
            max_step_time: 2.0,
        }
    }
}

/// A running simulation of a walker with feet.
#[derive(Debug, Clone)]
pub struct FootedSim {
    pub model: Feet,
    pub config: FootConfig,
    pub samples: Vec<FootSample>,
    /// Each impact, as it happened, with its time and the new stance toe's `x`.
    pub impacts: Vec<Landing>,
    /// Pushes on the torso's centre of mass or the hip, each held over the control periods
    /// it covers (sampled at each period's start, as the torques are).
    pub pushes: Vec<Push>,
    x: FootState,
    phase: Phase,
    t: f64,
    step: usize,
    stance_x: f64,
    step_start: f64,
    h_hint: f64,
    /// The stance sole's angle as it landed (flat: `π`, within `MAX_TILT`).
    landed: f64,
    outcome: Option<Outcome>,
}

/// A state's angles and rates.
pub fn split(x: &FootState) -> (DVector<f64>, DVector<f64>) {
    (
        DVector::from_column_slice(&x.as_slice()[..DOF]),
        DVector::from_column_slice(&x.as_slice()[DOF..]),
    )
}

fn join(q: &DVector<f64>, dq: &DVector<f64>) -> FootState {
    FootState::from_iterator(q.iter().chain(dq.iter()).copied())
}

impl FootedSim {
    /// Starts a run from a post-impact state: the stance foot flat (`q_N` at its flat angle,
    /// `q_N' = 0`).
    pub fn new(model: Feet, config: FootConfig, x0: FootState) -> FootedSim {
        FootedSim {
            model,
            config,
            samples: Vec::new(),
            impacts: Vec::new(),
            pushes: Vec::new(),
            x: x0,
            phase: Phase::Flat,
            t: 0.0,
            step: 0,
            stance_x: 0.0,
            step_start: 0.0,
            h_hint: 1e-3,
            landed: x0[SOLE],
            outcome: None,
        }
    }

    pub fn state(&self) -> &FootState {
        &self.x
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn step(&self) -> usize {
        self.step
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    fn fall(&mut self, reason: FallReason) -> Option<Outcome> {
        self.outcome = Some(Outcome::Fell {
            step: self.step,
            time: self.t,
            reason,
        });
        self.outcome
    }

    /// Advances one control period; the outcome once the run has ended.
    pub fn tick(&mut self, controller: &mut dyn FootController) -> Option<Outcome> {
        if self.outcome.is_some() {
            return self.outcome;
        }
        if !self.x.iter().all(|v| v.is_finite()) {
            return self.fall(FallReason::Diverged);
        }
        let command = controller.control(self.t, &self.x, self.phase);
        if !command.u.iter().all(|v| v.is_finite()) {
            return self.fall(FallReason::Diverged);
        }
        let u = DVector::from_column_slice(command.u.as_slice());
        let (q, dq) = split(&self.x);
        let push = External::of(&self.pushes, self.t, self.step);
        let model = &self.model;
        let Some(mut motion) = model.motion(self.phase, &q, &dq, &u, &push) else {
            return self.fall(FallReason::Diverged);
        };
        if let Some(reason) = self.contact_violation(&motion) {
            return self.fall(reason);
        }
        if self.phase == Phase::Flat {
            if motion.cop >= 0.0 {
                if !command.roll {
                    return self.fall(FallReason::FootRotatedToe);
                }
                // (10.8): the roll starts with the positions and velocities as they are.
                self.phase = Phase::Roll;
                let Some(m) = model.motion(Phase::Roll, &q, &dq, &u, &push) else {
                    return self.fall(FallReason::Diverged);
                };
                motion = m;
            } else if motion.cop <= -model.sole {
                return self.fall(FallReason::FootRotatedHeel);
            }
        }
        if let Some(reason) = self.contact_violation(&motion) {
            return self.fall(reason);
        }
        self.samples.push(FootSample {
            t: self.t,
            step: self.step,
            x: self.x,
            u: command.u,
            phase: self.phase,
            force: motion.force,
            cop: motion.cop,
            fri: motion.fri,
            stance_x: self.stance_x,
            push,
        });
        let phase = self.phase;
        let mut f = |x: &FootState| -> FootState {
            let (q, dq) = split(x);
            let ddq = model
                .accelerations(phase, &q, &dq, &u, &push)
                .map(|(ddq, _)| ddq)
                .unwrap_or_else(|| DVector::from_element(DOF, f64::NAN));
            join(&dq, &ddq)
        };
        let mut event =
            |x: &FootState| model.swing_height(&split(x).0).min(controller.switching(x));
        let dx0 = join(&dq, &motion.ddq);
        let g0 = event(&self.x);
        let advance = integrate::advance(
            self.config.integrator,
            &mut f,
            &mut event,
            &self.x,
            &dx0,
            g0,
            self.config.control_period,
            &mut self.h_hint,
        );
        self.x = advance.x;
        self.t += advance.elapsed;
        if !self.x.iter().all(|v| v.is_finite()) {
            return self.fall(FallReason::Diverged);
        }
        if self.phase == Phase::Roll
            && self.x[SOLE] >= self.landed - HEEL_DOWN
            && self.x[DOF + SOLE] > 0.0
        {
            return self.fall(FallReason::HeelDown);
        }
        // The event is the landing unless it is the controller's switch (the sole above the
        // ground): then the next period starts at the switch.
        if advance.event && model.swing_height(&split(&self.x).0) <= 1e-9 {
            if let Some(outcome) = self.land() {
                return Some(outcome);
            }
            controller.on_impact(self.t, &self.x);
        }
        let (q, _) = split(&self.x);
        if self.model.tree.root_point(&q).y < self.config.min_hip_height {
            return self.fall(FallReason::HipLow);
        }
        if self.t - self.step_start > self.config.max_step_time {
            return self.fall(FallReason::Stalled);
        }
        None
    }

    /// The stance contact's checks: a pushing normal force, inside the friction cone.
    fn contact_violation(&self, motion: &Motion) -> Option<FallReason> {
        if motion.force.y.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            Some(FallReason::StanceLiftoff)
        } else if motion.force.x.abs() > self.config.mu * motion.force.y {
            Some(FallReason::Slip)
        } else {
            None
        }
    }

    /// The swing sole has reached the ground: the impact, its checks, the relabelling.
    fn land(&mut self) -> Option<Outcome> {
        let (q, dq) = split(&self.x);
        let model = &self.model;
        let (toe, _) = model.toe_heel(1, &q);
        if toe.x <= 0.0 {
            return self.fall(FallReason::Scuff);
        }
        let Some(impact) = model.impact(&q, &dq) else {
            return self.fall(FallReason::Diverged);
        };
        let reason = if impact.tilt.abs() > MAX_TILT {
            Some(FallReason::LandedTilted)
        } else if impact.impulse.y.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            Some(FallReason::StanceLiftoff)
        } else if impact.impulse.x.abs() > self.config.mu * impact.impulse.y {
            Some(FallReason::Slip)
        } else if impact.impulse_cop > 0.0 {
            Some(FallReason::FootRotatedToe)
        } else if impact.impulse_cop < -model.sole {
            Some(FallReason::FootRotatedHeel)
        } else if impact.lift.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            Some(FallReason::NoLiftoff)
        } else {
            None
        };
        if let Some(reason) = reason {
            return self.fall(reason);
        }
        let pre = self.x;
        self.x = join(&impact.q, &impact.dq);
        self.landed = impact.q[SOLE];
        self.stance_x += toe.x;
        self.impacts.push(Landing {
            t: self.t,
            stance_x: self.stance_x,
            pre,
            impact,
        });
        self.step += 1;
        self.step_start = self.t;
        self.phase = Phase::Flat;
        if self.step >= self.config.steps {
            self.outcome = Some(Outcome::Walked { steps: self.step });
            return self.outcome;
        }
        None
    }

    /// Runs to the end (at most `max_step_time` per step); the records stay in `samples`
    /// and `impacts`.
    pub fn run(&mut self, controller: &mut dyn FootController) -> Outcome {
        loop {
            if let Some(outcome) = self.tick(controller) {
                return outcome;
            }
        }
    }
}
