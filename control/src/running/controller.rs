//! The running controller of book §9.3–9.5: computed torque on the stance virtual
//! constraints (9.4) and, from each take-off, the flight plan and its controller (9.20) with
//! `a5` solved for a deadbeat landing (9.56)–(9.57) ([`super::flight`]).
//!
//! **Event-based control of the landing configuration (§9.7).** At each take-off the
//! landing configuration may be moved, `q0^{f−}(k) = q0^{f−} + w1 e_hip + w2 e_5` (9.59),
//! with `w = K δζ` from the take-off's `δζ = ζ − ζ*`; the next stance's virtual constraints
//! start from the moved configuration (their first two Bézier columns shifted by the body's
//! change, `θ+` its phase), as (3.101) requires, so the landing is still on the stance
//! manifold. The book's `[0; 0; 1; 0; 0]` names the coordinate that sets "the horizontal
//! distance between the center of mass and the stance leg"; in our coordinates that is the
//! hip of the landing leg (flight labels: `q2`), the choice SEED-ROBOTS A4.8 leaves open.
//!
//! **When `a5` cannot land the torso.** The limbs' authority over the torso in a flight of a
//! tenth of a second is small (`docs/running.md`): where no `a5` within bounds lands it at its
//! angle, the torso's landing angle is taken as the flight's own (with the orbit's `a5*`)
//! and the next stance starts there (a `w2` of the flight's choosing). The landing stays on
//! the (moved) stance manifold; the configuration is no longer the same every stride. Each
//! such flight is counted (`torso_misses`).

use super::flight::{FlightError, FlightPlan, LandingTarget, flight_torques};
use super::gait::{RunGait, flight_gains};
use crate::controllers::ctpd::{ComputedTorque, Gains, saturate};
use crate::gait::{Gait, phase};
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
    /// §9.7's stride-to-stride update of the landing configuration, if on.
    pub event: Option<LandingUpdate>,
    /// The landing configuration's offset of the flight in progress, `(w1, w2)`.
    pub offset: (f64, f64),
}

/// The law of (9.59)–(9.61): `w1 = w1_0 + k1 (ζ − ζ*)`, `w2 = w2_0 + k2 (ζ − ζ*)`, gains in
/// rad per (kg m²/s)²; the constant offsets `w_0` (zero in the book's law) give the map's
/// sensitivities `b1`, `b2` of (9.61) by differences.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LandingUpdate {
    pub k1: f64,
    pub k2: f64,
    pub zeta_star: f64,
    pub w1_0: f64,
    pub w2_0: f64,
}

/// The stance gait whose virtual constraints start from the landing configuration moved by
/// `w1` on the landing leg's hip and `w2` on the torso (flight labels, (9.59)): the first
/// two Bézier columns shifted by the body's change (the start's slope kept), `θ+` the
/// moved configuration's phase.
pub fn moved_stance(gait: &Gait, w1: f64, w2: f64) -> Gait {
    let mut g = gait.clone();
    if w1 == 0.0 && w2 == 0.0 {
        return g;
    }
    // The landing leg's hip is q2 in flight labels, q1 (row 0) after relabelling.
    for k in 0..2 {
        g.alpha[(0, k)] += w1;
    }
    let (q, _) = crate::gait::hzd::on_manifold(gait, gait.theta_plus);
    let mut moved = q;
    moved[0] += w1;
    moved[4] += w2;
    g.theta_plus = phase(&moved);
    g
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
            event: None,
            offset: (0.0, 0.0),
        }
    }

    /// ζ = σ²/2 of a take-off (σ the angular momentum about the leg end that leaves).
    fn zeta(&self, x: &FlightState) -> f64 {
        let sigma = (self.model.mass_matrix(&x.q) * x.dq)[4];
        0.5 * sigma * sigma
    }

    /// The plan from a take-off, the torso solved if it can be: within [`super::flight::MAX_A5_CHANGE`]
    /// of the orbit's `a5*`, and with first torques that lift the leg off the ground. If
    /// not, the plan keeps `a5*` (`false`).
    pub fn plan(&self, x: &FlightState) -> Result<(FlightPlan, bool), FlightError> {
        let solved = FlightPlan::new(&self.model, &self.target, x, &self.gait.a5);
        match solved {
            Ok(p) if self.gait.take_off_lift(&self.model, &p).1 > 0.0 => Ok((p, true)),
            Ok(_) | Err(FlightError::NoTorsoSolution) => {
                let mut p = FlightPlan::unsolved(&self.model, &self.target, x, &self.gait.a5)?;
                p.q5_landing = p.torso_at(&self.model, 1.0);
                Ok((p, false))
            }
            Err(e) => Err(e),
        }
    }
}

impl RunController for RunningHzd {
    /// Computed torque (9.4) at the state half a control period ahead, predicted with the
    /// law's own acceleration at `x`: the torques are held over the period, and taking them
    /// at its middle makes the hold's error second order, as in flight. At 1 kHz the plain
    /// law let the first designed gait settle 1 % below the closed form's fixed point (the
    /// take-off states lag the manifold) with flight torques near 190 N m (the torso's landing
    /// costs `a5`); with the lead, 0.3 % above it with the design's 100 N m. The shipped
    /// library's simulated fixed points are 0.2–0.7 % below the closed form's
    /// (`docs/running-design.md`).
    fn stance(&mut self, t: f64, x: &State) -> Torques {
        let u0 = self.stance.control(t, x);
        let ddq = self.model.forward_dynamics(x, &u0, None);
        let mid = State::new(x.q + x.dq * self.lead, x.dq + ddq * self.lead);
        self.stance.control(t, &mid)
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
        let (w1, w2) = match self.event {
            Some(e) => {
                let dz = self.zeta(x) - e.zeta_star;
                (e.w1_0 + e.k1 * dz, e.w2_0 + e.k2 * dz)
            }
            None => (0.0, 0.0),
        };
        let mut stance = moved_stance(&self.gait.stance, w1, w2);
        self.target = LandingTarget::of(&self.model, &stance);
        self.offset = (w1, w2);
        let planned = match self.plan(x) {
            Ok((p, true)) => Ok(p),
            Ok((p, false)) => {
                // The torso lands where the flight takes it: the next stance starts there.
                self.torso_misses += 1;
                let w2 = w2 + (p.q5_landing - p.q5_target);
                stance = moved_stance(&self.gait.stance, w1, w2);
                self.target = LandingTarget::of(&self.model, &stance);
                self.offset = (w1, w2);
                FlightPlan::unsolved(&self.model, &self.target, x, &self.gait.a5)
            }
            Err(e) => Err(e),
        };
        match planned {
            Ok(p) => {
                self.plan = Some(p);
                self.stance.gait = stance;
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
