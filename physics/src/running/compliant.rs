//! Running on the compliant ground of book §9.6 (9.58): the robot is always the free
//! seven-degree-of-freedom body of the flight phase (3.84), with the ground's forces at both
//! leg ends, so that a stride is one ordinary differential equation and the landing takes
//! time (§9.6.1). The controller still runs in phases (§9.6.2): the stance ends, as on rigid
//! ground, when the phase reaches the take-off surface; the flight ends when the landing leg
//! end has sunk [`LANDING_DEPTH`] into the ground.
//!
//! The leg labels of the state are physical and never swap; the controller sees the walker
//! from its stance leg end (or, in flight, from the leg that took off): a state about the
//! other leg is the same configuration relabelled (3.101), with the same centre of mass.

use super::flight::{FlightState, FlightVector};
use super::ground::{CompliantGround, GroundReaction};
use super::hybrid::{Phase, RunController};
use crate::dynamics::Model;
use crate::hybrid::SimConfig;
use crate::kinematics::Weights;
use crate::state::{State, Torques, Vec2, relabel};
use crate::trajectory::{FallReason, Outcome};
use nalgebra::SVector;

/// §9.6.2: "the flight→stance switch when the penetration exceeds 2 mm".
pub const LANDING_DEPTH: f64 = 0.002;

/// The state: the flight state (physical labels) and the bristle deflection of each leg end.
pub type CompliantVector = SVector<f64, 16>;

/// One control tick on the compliant ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompliantSample {
    pub t: f64,
    pub phase: Phase,
    /// The stance (or last stance) leg: 0 or 1, physical.
    pub stance_leg: usize,
    pub state: FlightState,
    pub u: Torques,
    /// The ground's forces on the two leg ends, physical order.
    pub forces: [GroundReaction; 2],
    /// The leg ends' heights (negative: penetration), m.
    pub heights: [f64; 2],
}

/// A switch of the controller's phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompliantSwitch {
    pub t: f64,
    pub phase: Phase,
    /// ζ = σ²/2 about the stance leg end at a take-off (σ its angular momentum about it).
    pub zeta: f64,
    /// World x of the leg end that takes off or lands.
    pub x: f64,
}

/// A run on the compliant ground.
#[derive(Debug, Clone)]
pub struct CompliantSim {
    pub plant: Model,
    pub ground: CompliantGround,
    pub config: SimConfig,
    /// RK4 steps per control period (the ground's bristles relax in about a millisecond).
    pub substeps: usize,
    pub samples: Vec<CompliantSample>,
    pub switches: Vec<CompliantSwitch>,
    x: CompliantVector,
    phase: Phase,
    stance_leg: usize,
    t: f64,
    strides: usize,
    /// Whether each leg end has been out of the ground since its last stance (only such a
    /// leg end can land, or scuff).
    airborne: [bool; 2],
    /// In flight: whether the flight has been planned again since the take-off leg end
    /// left the ground.
    replanned: bool,
    outcome: Option<Outcome>,
}

/// The weights of leg end `leg` (physical) in the state's labels.
fn leg_end(model: &Model, leg: usize) -> Weights {
    if leg == 0 {
        Weights::zeros()
    } else {
        model.geometry.swing_foot
    }
}

impl CompliantSim {
    /// Starts in stance on leg 0 at the rigid-ground state `x` (foot at `foot_x`), resting
    /// in the ground at the depth that carries the weight.
    pub fn new(
        plant: Model,
        ground: CompliantGround,
        config: SimConfig,
        x: &State,
        foot_x: f64,
    ) -> CompliantSim {
        let depth = ground.static_penetration(plant.total_mass() * plant.params.gravity);
        let f = FlightState::from_stance(&plant, x, Vec2::new(foot_x, -depth));
        let mut v = CompliantVector::zeros();
        v.fixed_rows_mut::<14>(0).copy_from(&f.to_vector());
        CompliantSim {
            plant,
            ground,
            config,
            substeps: 20,
            samples: Vec::new(),
            switches: Vec::new(),
            x: v,
            phase: Phase::Stance,
            stance_leg: 0,
            t: 0.0,
            strides: 0,
            airborne: [false, true],
            replanned: false,
            outcome: None,
        }
    }

    pub fn state(&self) -> FlightState {
        FlightState::from_vector(&self.x.fixed_rows::<14>(0).into_owned())
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// The state seen from physical leg `leg` as leg end 1.
    fn seen_from(f: &FlightState, leg: usize) -> FlightState {
        if leg == 0 {
            *f
        } else {
            FlightState {
                q: relabel(&f.q),
                dq: relabel(&f.dq),
                ..*f
            }
        }
    }

    /// Both leg ends' heights, vertical and horizontal velocities.
    fn leg_ends(&self, f: &FlightState) -> [(Vec2, Vec2); 2] {
        [0, 1].map(|leg| {
            let w = leg_end(&self.plant, leg);
            (f.point(&self.plant, &w), f.point_velocity(&self.plant, &w))
        })
    }

    /// The derivative of the whole state under torques `u` (physical labels).
    fn derivative(
        &self,
        v: &CompliantVector,
        u: &Torques,
    ) -> (CompliantVector, [GroundReaction; 2]) {
        let f = FlightState::from_vector(&v.fixed_rows::<14>(0).into_owned());
        let ends = self.leg_ends(&f);
        let forces = [0, 1].map(|leg| {
            let (p, vel) = ends[leg];
            self.ground.reaction(p.y, vel.y, vel.x, v[14 + leg])
        });
        let points: Vec<(Weights, Vec2)> = [0, 1]
            .iter()
            .map(|&leg| {
                (
                    leg_end(&self.plant, leg),
                    Vec2::new(forces[leg].tangential, forces[leg].normal),
                )
            })
            .collect();
        let acc = self.plant.flight_acceleration_with(&f, u, &points);
        let mut d = CompliantVector::zeros();
        d.fixed_rows_mut::<5>(0).copy_from(&f.dq);
        d.fixed_rows_mut::<2>(5).copy_from(&f.com_velocity);
        d.fixed_rows_mut::<5>(7).copy_from(&acc.ddq);
        d.fixed_rows_mut::<2>(12).copy_from(&acc.com);
        d[14] = forces[0].deflection_rate;
        d[15] = forces[1].deflection_rate;
        (d, forces)
    }

    fn fall(&mut self, reason: FallReason) -> Option<Outcome> {
        self.outcome = Some(Outcome::Fell {
            step: self.strides,
            time: self.t,
            reason,
        });
        self.outcome
    }

    /// One control period: sample the controller in its phase, hold, integrate, switch.
    pub fn tick(&mut self, controller: &mut dyn RunController) -> Option<Outcome> {
        if self.outcome.is_some() {
            return self.outcome;
        }
        let f = self.state();
        let seen = Self::seen_from(&f, self.stance_leg);
        let u = match self.phase {
            Phase::Stance => controller.stance(self.t, &seen.pinned()),
            Phase::Flight => controller.flight(self.t, &seen),
        };
        // The controller's torques are in its labels: joint i of leg "1" is the stance leg's.
        let u_phys = if self.stance_leg == 0 {
            u
        } else {
            Torques::new(u[1], u[0], u[3], u[2])
        };
        let (_, forces) = self.derivative(&self.x, &u_phys);
        let ends = self.leg_ends(&f);
        self.samples.push(CompliantSample {
            t: self.t,
            phase: self.phase,
            stance_leg: self.stance_leg,
            state: f,
            u: u_phys,
            forces,
            heights: [ends[0].0.y, ends[1].0.y],
        });
        if !(f.is_finite() && u.iter().all(|v| v.is_finite())) {
            return self.fall(FallReason::Diverged);
        }
        let hip = f.point(&self.plant, &self.plant.geometry.hip);
        if hip.y < self.config.limits.min_hip_height {
            return self.fall(FallReason::HipLow);
        }
        let h = self.config.control_period / self.substeps.max(1) as f64;
        for _ in 0..self.substeps.max(1) {
            let mut rhs = |v: &CompliantVector| self.derivative(v, &u_phys).0;
            self.x = crate::integrate::rk4_step(&mut rhs, &self.x, h);
        }
        self.t += self.config.control_period;
        let f = self.state();
        if !f.is_finite() {
            return self.fall(FallReason::Diverged);
        }
        // Bristles that touch nothing unload: a leg end in the air lands with d = 0.
        for (leg, (p, _)) in self.leg_ends(&f).iter().enumerate() {
            if p.y > 0.0 {
                self.x[14 + leg] = 0.0;
                self.airborne[leg] = true;
            }
        }
        let seen = Self::seen_from(&f, self.stance_leg);
        match self.phase {
            Phase::Stance if controller.take_off_surface(&seen.q) <= 0.0 => {
                let ends = self.leg_ends(&f);
                let (foot, foot_velocity) = ends[self.stance_leg];
                let sigma =
                    self.plant
                        .angular_momentum(&seen.pinned(), &foot, &foot_velocity, &foot);
                self.switches.push(CompliantSwitch {
                    t: self.t,
                    phase: Phase::Flight,
                    zeta: 0.5 * sigma * sigma,
                    x: foot.x,
                });
                self.phase = Phase::Flight;
                self.replanned = false;
                if !controller.on_take_off(self.t, &seen) {
                    return self.fall(FallReason::TakeOffFailed);
                }
            }
            Phase::Flight => {
                let other = 1 - self.stance_leg;
                let ends = self.leg_ends(&f);
                // The take-off leg end goes on pushing until it leaves the ground: the
                // ballistic flight begins then, and is planned again from there.
                if !self.replanned && ends[self.stance_leg].0.y > 0.0 {
                    self.replanned = true;
                    if !controller.on_take_off(self.t, &seen) {
                        return self.fall(FallReason::TakeOffFailed);
                    }
                }
                if self.airborne[self.stance_leg] && ends[self.stance_leg].0.y < -LANDING_DEPTH {
                    return self.fall(FallReason::FlightScuff);
                }
                if self.airborne[other] && ends[other].0.y < -LANDING_DEPTH {
                    self.airborne[other] = false;
                    self.stance_leg = other;
                    self.phase = Phase::Stance;
                    self.strides += 1;
                    self.switches.push(CompliantSwitch {
                        t: self.t,
                        phase: Phase::Stance,
                        zeta: f64::NAN,
                        x: ends[other].0.x,
                    });
                    let post = Self::seen_from(&f, self.stance_leg).pinned();
                    controller.on_landing(self.t, &post);
                    if self.strides >= self.config.steps {
                        self.outcome = Some(Outcome::Walked {
                            steps: self.strides,
                        });
                        return self.outcome;
                    }
                }
            }
            Phase::Stance => {}
        }
        if self.t > self.config.limits.max_step_time * (self.config.steps as f64 + 1.0) {
            return self.fall(FallReason::Stalled);
        }
        None
    }

    /// Runs to the end.
    pub fn run(mut self, controller: &mut dyn RunController) -> CompliantSim {
        while self.tick(controller).is_none() {}
        self
    }

    /// The flight part of the state vector (for tests).
    pub fn vector(&self) -> FlightVector {
        self.x.fixed_rows::<14>(0).into_owned()
    }
}
