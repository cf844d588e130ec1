//! The running controller of book §9.3–9.5: computed torque on the stance virtual
//! constraints (9.4) and, from each take-off, the flight plan and its controller (9.20) with
//! `a5` solved for a deadbeat landing (9.56)–(9.57) ([`super::flight`]).
//!
//! When no `a5` within bounds lands the torso at its angle (the limbs' authority over the
//! torso in a flight of a tenth of a second is small, `docs/running.md`), the flight keeps
//! the orbit's `a5*` and lands with the torso off; the stance controller then takes the
//! robot back to its manifold. Each such flight is counted (`torso_misses`).

use super::flight::{FlightError, FlightPlan, LandingTarget, flight_torques};
use super::gait::{RunGait, flight_gains};
use crate::controllers::ctpd::{ComputedTorque, Gains, saturate};
use crate::gait::phase;
use walker_physics::running::flight::FlightState;
use walker_physics::running::hybrid::RunController;
use walker_physics::{Config, Controller, Model, State, Torques};

/// Computed torque in stance, the planned flight in the air.
#[derive(Debug, Clone)]
pub struct RunningHzd {
    pub model: Model,
    pub gait: RunGait,
    pub stance: ComputedTorque,
    pub flight_gains: Gains,
    pub target: LandingTarget,
    /// The plan of the flight in progress.
    pub plan: Option<FlightPlan>,
    /// Flights whose `a5` could not land the torso at its angle.
    pub torso_misses: usize,
    /// Symmetric torque limits per joint, if saturated.
    pub limits: Option<Torques>,
    /// Half the control period, s: the flight law's feed-forward lead.
    lead: f64,
}

impl RunningHzd {
    pub fn new(
        model: Model,
        gait: RunGait,
        gains: Gains,
        limits: Option<Torques>,
        control_period: f64,
    ) -> RunningHzd {
        let target = gait.landing(&model);
        RunningHzd {
            stance: ComputedTorque::new(model.clone(), gait.stance.clone(), gains, limits),
            model,
            gait,
            flight_gains: flight_gains(),
            target,
            plan: None,
            torso_misses: 0,
            limits,
            lead: control_period / 2.0,
        }
    }

    /// The plan from a take-off, the torso solved if it can be.
    pub fn plan(&self, x: &FlightState) -> Result<(FlightPlan, bool), FlightError> {
        match FlightPlan::new(&self.model, &self.target, x, &self.gait.a5) {
            Ok(p) => Ok((p, true)),
            Err(FlightError::NoTorsoSolution) => {
                let mut p = FlightPlan::unsolved(&self.model, &self.target, x, &self.gait.a5)?;
                p.q5_landing = p.torso_at(&self.model, 1.0);
                Ok((p, false))
            }
            Err(e) => Err(e),
        }
    }
}

impl RunController for RunningHzd {
    fn stance(&mut self, t: f64, x: &State) -> Torques {
        self.stance.control(t, x)
    }

    fn flight(&mut self, _t: f64, x: &FlightState) -> Torques {
        let Some(plan) = &self.plan else {
            return Torques::repeat(f64::NAN);
        };
        let g = &self.flight_gains;
        let u = flight_torques(&self.model, plan, x, (&g.kp, &g.kd), self.lead);
        match &self.limits {
            Some(l) => saturate(&u, l),
            None => u,
        }
    }

    /// `H_s^f = θ_s^− − θ_s(q)` (book L.1616, with θ of (6.111b)).
    fn take_off_surface(&self, q: &Config) -> f64 {
        self.gait.stance.theta_minus - phase(q)
    }

    fn on_take_off(&mut self, _t: f64, x: &FlightState) -> bool {
        match self.plan(x) {
            Ok((p, solved)) => {
                self.torso_misses += usize::from(!solved);
                self.plan = Some(p);
                true
            }
            Err(_) => {
                self.plan = None;
                false
            }
        }
    }

    fn on_landing(&mut self, _t: f64, _post: &State) {
        self.plan = None;
    }

    fn on_impact(&mut self, _t: f64, _post: &State) {}
}
