//! Running gait design (book §9.5, §9.8.2.4) on the SQP of `crate::design::nlp`.
//!
//! **The orbit of a variable vector.** A stride is a stance on the hybrid zero dynamics
//! (a Bézier `q_b = h_d(θ)` of degree 6 from the landing phase `θ+` to the take-off phase
//! `θ−`), a flight on the degree-4 polynomial of (9.54) and the landing impact (3.98). The
//! variables (35) are the 28 Bézier coefficients `α`, `θ+`, `θ−`, the take-off phase rate
//! `θ'−` and the flight's free coefficient on the orbit `a5*` (4). From them:
//! - the stance on the zero dynamics (9.9): `ζ(θ) = ζ+ − V_zero(θ)`, `ζ = σ²/2`, `θ' = σ/I`,
//!   sampled at `K + 1` phases (states `(q, λ θ')`, inputs `u*`, the ground reaction), with
//!   `dt = I dθ / σ` and no time integration (as the walking design);
//! - the take-off state `x−` at `θ−` with `θ'−`, its flight [`FlightPlan::unsolved`] with
//!   `a5 = a5*` to the landing at `θ+`, sampled at `N + 1` values of τ (9.53);
//! - the momentum after the landing, `σ+` = `−sigma_plus` of the plan (the project's σ of
//!   `conjugate_momentum` is minus the angular momentum about the foot), so `ζ+ =
//!   sigma_plus²/2` (book (9.32), (9.36)).
//!
//! **Equalities.** The fixed point `ζ−(next) = ζ−` (9.42)–(9.43); the target speed; the
//! torso lands at its angle with `a5*` itself, `q5(τ = 1) = q5^{f−}` (9.56)–(9.57), so that
//! `a5*` is the orbit's coefficient and the deadbeat landing solves nothing on the orbit.
//!
//! **Inequalities** (listed by [`Constraint`], each scaled to a unit of its own): the flight
//! fraction (§9.5), the friction ratio and normal force on the stance (§9.5, HGR2), torques,
//! knee and hip ranges, joint rates (§9.8.2.4), swing-leg clearance in stance and both leg
//! ends above the ground in flight, the take-off leg accelerating upward (§3.5), the landing
//! impulse pushing and in the cone (3.97), the landing approach within 45° of vertical
//! (§9.8.2.4), a positive virtual inertia and a traversable stance (9.9), `|a5*|` bounded
//! and the slope of the restricted stride map in (−1, 1) (Theorem 9.4).
//!
//! **Cost.** `∫ ‖u‖² dt` over the stride (stance and flight) per metre (book §9.8.2.3).

use super::flight::{Body, FlightPlan, LandingTarget, flight_torques};
use super::gait::{RunGait, flight_gains};
use crate::design::nlp::{self, Evaluation, Problem, Progress, SqpSettings, Status};
use crate::gait::bezier::{Alpha, DEGREE};
use crate::gait::hzd::{OutputDynamics, on_manifold};
use crate::gait::{Gait, PhaseMode};
use nalgebra::{DMatrix, DVector};
use walker_physics::kinematics::{Point, Pose};
use walker_physics::running::flight::FlightState;
use walker_physics::{Config, Model, Rates, State, Vec2};

/// Number of design variables: 28 Bézier coefficients, `θ+`, `θ−`, `θ'−` and `a5*` (4).
pub const VARIABLES: usize = 35;
const THETA_PLUS: usize = 28;
const THETA_MINUS: usize = 29;
const THETA_RATE: usize = 30;
const A5: usize = 31;

/// Units the constraints are divided by (so their multipliers are of order one).
const SIGMA_UNIT: f64 = 10.0; // kg m²/s
const ZETA_UNIT: f64 = 100.0; // (kg m²/s)²
const IMPULSE_UNIT: f64 = 10.0; // N s
const TORSO_UNIT: f64 = 0.01; // rad
/// The optimiser sees the cost in thousands of (N m)² s / m.
pub const COST_UNIT: f64 = 1000.0;
const MIN_INERTIA: f64 = 0.1; // kg m²
/// ζ along the stance at least this, (kg m²/s)²: the stance is traversed.
const TRAVERSE_MARGIN: f64 = 5.0;
/// The least phase rate after the landing, rad/s (the stance runs forward).
const MIN_RATE_PLUS: f64 = 0.2;

/// What a running gait must do (the right-hand sides of the constraints).
#[derive(Debug, Clone, PartialEq)]
pub struct RunDesignSpec {
    /// Average speed, stride length over stride time, m/s.
    pub speed: f64,
    /// Least flight time over stride time (book §9.5: 25 %).
    pub min_flight_fraction: f64,
    /// Largest stance friction ratio |F_T|/F_N (book §9.8.2.4: 0.7; 0.6 leaves a margin
    /// to the μ = 0.6 of the simulations).
    pub max_friction_ratio: f64,
    /// Least stance normal force, N (HGR2 with a margin).
    pub min_normal_force: f64,
    /// Torque bounds |u_i|, N m: hips and knees (book §9.8.2.4: 100 N m both).
    pub hip_limit: f64,
    pub knee_limit: f64,
    /// Largest |q_i'| on stance and flight, rad/s (book §9.8.2.4: 5).
    pub max_rate: f64,
    /// Knee range (book §9.8.2.4: (−70°, 0°)), rad.
    pub knee_range: (f64, f64),
    /// Hip range (book §9.8.2.4: (130°, 250°)), rad.
    pub hip_range: (f64, f64),
    /// Swing leg end above the ground all stance, and the leg ends in flight above
    /// `clearance · τ²` (take-off leg) and `clearance · (1 − τ)²` (landing leg), m.
    pub clearance: f64,
    /// Largest angle of the landing leg end's approach from the vertical, rad (§9.8.2.4: 45°).
    pub max_approach_angle: f64,
    /// Least upward acceleration of the take-off leg end under the flight torques, m/s².
    pub min_lift: f64,
    /// Bound on |a5*_i|, rad (the flight's authority over the torso is small: module docs).
    pub max_a5: f64,
    /// Bound on |dρ/dζ| of the restricted stride map (Theorem 9.4 asks < 1).
    pub max_slope: f64,
    /// Bound on `|∂q5_landing/∂θ'−|` at fixed `a5` (rad per rad/s), if any: the torso lands
    /// at its angle, to first order, whatever the take-off speed, so the deadbeat landing
    /// needs no `a5` for the stride-to-stride change of `σ−` (not a book constraint).
    pub max_torso_per_rate: Option<f64>,
    /// Stance phase intervals (even: Simpson's rule) and flight τ intervals (even).
    pub stance_samples: usize,
    pub flight_samples: usize,
}

impl Default for RunDesignSpec {
    fn default() -> Self {
        RunDesignSpec {
            speed: 1.0,
            min_flight_fraction: 0.25,
            max_friction_ratio: 0.6,
            min_normal_force: 20.0,
            hip_limit: 100.0,
            knee_limit: 100.0,
            max_rate: 5.0,
            knee_range: (-70f64.to_radians(), 0.0),
            hip_range: (130f64.to_radians(), 250f64.to_radians()),
            clearance: 0.02,
            max_approach_angle: 45f64.to_radians(),
            min_lift: 1.0,
            max_a5: 3.0,
            max_slope: 0.95,
            max_torso_per_rate: None,
            stance_samples: 40,
            flight_samples: 12,
        }
    }
}

/// Why a running design cannot be made, or did not succeed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunDesignError {
    /// A specification option out of range (one line naming the option).
    #[error("{0}")]
    Spec(String),
    #[error("the initial guess is not a usable running gait: {0}")]
    Start(String),
    /// The optimiser ended without a feasible optimum; the violated constraints by name.
    #[error("the design did not converge ({status:?}): violated {}", describe_violations(.violated))]
    NotConverged {
        status: Status,
        violated: Vec<(Constraint, f64)>,
        /// The last iterate, for a continuation.
        last: DVector<f64>,
    },
}

fn describe_violations(v: &[(Constraint, f64)]) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.iter()
        .map(|(c, x)| format!("{} (by {x:.2e})", c.describe()))
        .collect::<Vec<_>>()
        .join("; ")
}

impl RunDesignSpec {
    /// Checks every option; the error names the option (the command line's name).
    pub fn validate(&self) -> Result<(), RunDesignError> {
        let bad = |s: String| Err(RunDesignError::Spec(s));
        let within = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !within(self.speed, 0.3, 3.0) {
            return bad(format!(
                "--speed must be between 0.3 and 3 m/s (got {})",
                self.speed
            ));
        }
        if !within(self.min_flight_fraction, 0.0, 0.6) {
            return bad(format!(
                "--min-flight-fraction must be between 0 and 0.6 (got {})",
                self.min_flight_fraction
            ));
        }
        if !within(self.max_friction_ratio, 0.05, 2.0) {
            return bad(format!(
                "--friction-ratio must be between 0.05 and 2 (got {})",
                self.max_friction_ratio
            ));
        }
        if !within(self.min_normal_force, 0.0, 300.0) {
            return bad(format!(
                "--min-normal-force must be between 0 and 300 N (got {})",
                self.min_normal_force
            ));
        }
        if !within(self.hip_limit, 1.0, 1000.0) {
            return bad(format!(
                "--hip-limit must be between 1 and 1000 N m (got {})",
                self.hip_limit
            ));
        }
        if !within(self.knee_limit, 1.0, 1000.0) {
            return bad(format!(
                "--knee-limit must be between 1 and 1000 N m (got {})",
                self.knee_limit
            ));
        }
        if !within(self.max_rate, 0.5, 50.0) {
            return bad(format!(
                "--max-rate must be between 0.5 and 50 rad/s (got {})",
                self.max_rate
            ));
        }
        let (k0, k1) = self.knee_range;
        if !(within(k0, -3.0, 0.5) && within(k1, -3.0, 0.5) && k0 < k1) {
            return bad(format!(
                "--knee-range must be an increasing pair in [-3, 0.5] rad (got {k0}, {k1})"
            ));
        }
        let (h0, h1) = self.hip_range;
        if !(within(h0, 1.0, 5.5) && within(h1, 1.0, 5.5) && h0 < h1) {
            return bad(format!(
                "--hip-range must be an increasing pair in [1, 5.5] rad (got {h0}, {h1})"
            ));
        }
        if !within(self.clearance, 0.0, 0.2) {
            return bad(format!(
                "--clearance must be between 0 and 0.2 m (got {})",
                self.clearance
            ));
        }
        if !within(self.max_approach_angle, 0.05, 1.5) {
            return bad(format!(
                "--max-approach-angle must be between 0.05 and 1.5 rad (got {})",
                self.max_approach_angle
            ));
        }
        if !within(self.min_lift, 0.0, 50.0) {
            return bad(format!(
                "--min-lift must be between 0 and 50 m/s² (got {})",
                self.min_lift
            ));
        }
        if !within(self.max_a5, 0.0, 30.0) {
            return bad(format!(
                "--max-a5 must be between 0 and 30 rad (got {})",
                self.max_a5
            ));
        }
        if !within(self.max_slope, 0.0, 1.0) {
            return bad(format!(
                "--max-slope must be between 0 and 1 (got {})",
                self.max_slope
            ));
        }
        if let Some(b) = self.max_torso_per_rate
            && !within(b, 0.0, 1.0)
        {
            return bad(format!(
                "--max-torso-per-rate must be between 0 and 1 rad per rad/s (got {b})"
            ));
        }
        if !(8..=400).contains(&self.stance_samples) || self.stance_samples % 2 == 1 {
            return bad(format!(
                "--stance-samples must be even and between 8 and 400 (got {})",
                self.stance_samples
            ));
        }
        if !(4..=100).contains(&self.flight_samples) || self.flight_samples % 2 == 1 {
            return bad(format!(
                "--flight-samples must be even and between 4 and 100 (got {})",
                self.flight_samples
            ));
        }
        Ok(())
    }

    fn limits(&self) -> [f64; 4] {
        [
            self.hip_limit,
            self.hip_limit,
            self.knee_limit,
            self.knee_limit,
        ]
    }
}

/// Names of the constraints, in the order of the residuals; the sampled ones repeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Constraint {
    FixedPoint,
    Speed,
    TorsoLanding,
    FlightFraction,
    FrictionRatio,
    NormalForce,
    StanceTorque,
    FlightTorque,
    KneeRange,
    HipRange,
    JointRate,
    SwingClearance,
    TakeOffLegClearance,
    LandingLegClearance,
    VirtualInertia,
    Traversable,
    StanceForward,
    TakeOffLift,
    LandingImpulse,
    LandingFriction,
    ApproachAngle,
    A5Bound,
    Stability,
    TorsoPerRate,
}

impl Constraint {
    /// The name and its source in the book, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Constraint::FixedPoint => "fixed point of the stride map, zeta- returns (9.42)-(9.43)",
            Constraint::Speed => "target average speed (§9.5, §9.8.2.4)",
            Constraint::TorsoLanding => {
                "the torso lands at its angle with a5* itself (9.56)-(9.57)"
            }
            Constraint::FlightFraction => "flight at least the given fraction of the stride (§9.5)",
            Constraint::FrictionRatio => "stance friction ratio |F_T|/F_N bounded (§9.5, §9.8.2.4)",
            Constraint::NormalForce => "stance normal force above its margin (HGR2, §3.5)",
            Constraint::StanceTorque => "stance torque bound |u| (§9.8.2.4)",
            Constraint::FlightTorque => "flight feed-forward torque bound |u| (§9.8.2.4)",
            Constraint::KneeRange => "knees in (-70°, 0°) (§9.8.2.4)",
            Constraint::HipRange => "hips in (130°, 250°) (§9.8.2.4)",
            Constraint::JointRate => "joint rates |q'| bounded (§9.8.2.4)",
            Constraint::SwingClearance => "swing leg end above the ground in stance (§9.8.2.4)",
            Constraint::TakeOffLegClearance => {
                "take-off leg end above the ground in flight (HI4, §3.5)"
            }
            Constraint::LandingLegClearance => {
                "landing leg end above the ground until the landing (3.95)"
            }
            Constraint::VirtualInertia => "positive virtual inertia I(theta) (9.9), (6.73)",
            Constraint::Traversable => "the stance is traversed, zeta(theta) > 0 (9.9), (9.38)",
            Constraint::StanceForward => "the phase rate after the landing is positive (9.32)",
            Constraint::TakeOffLift => {
                "the leg that leaves accelerates upward, y1'' > 0 (§3.5, §9.5)"
            }
            Constraint::LandingImpulse => "landing impulse pushes on the ground (3.97), HGR4-5",
            Constraint::LandingFriction => "landing impulse in the friction cone (3.97), HI4",
            Constraint::ApproachAngle => "landing approach within 45° of vertical (§9.8.2.4)",
            Constraint::A5Bound => "|a5*| bounded: the torso through the limbs (9.54)-(9.57)",
            Constraint::Stability => {
                "stable fixed point, |d rho / d zeta| < 1 (Theorem 9.4, (9.44))"
            }
            Constraint::TorsoPerRate => {
                "torso landing insensitive to the take-off speed, |dq5/dtheta'-| bounded (9.57)"
            }
        }
    }
}

/// What a candidate running gait does on its orbit (the statistics of a designed gait).
#[derive(Debug, Clone, PartialEq)]
pub struct RunOrbit {
    pub gait: Gait,
    pub a5: Body,
    pub speed: f64,
    pub stride_length: f64,
    pub stance_time: f64,
    pub flight_time: f64,
    pub flight_fraction: f64,
    /// `∫ ‖u‖² dt / stride length`, (N m)² s / m.
    pub cost: f64,
    /// `ζ−` at take-off and `ζ+` after the landing, (kg m²/s)².
    pub zeta_minus: f64,
    pub zeta_plus: f64,
    /// `V_zero(θ−)` and its largest value over the stance.
    pub v_zero_minus: f64,
    pub v_zero_max: f64,
    /// `dρ/dζ` of the restricted stride map.
    pub slope: f64,
    /// Largest |u_i| in stance and in flight, N m.
    pub peak_stance_torque: [f64; 4],
    pub peak_flight_torque: [f64; 4],
    pub max_friction_ratio: f64,
    pub min_normal_force: f64,
    pub max_rate: f64,
    pub take_off_lift: f64,
    /// The centre of mass at landing and take-off from the stance foot, m.
    pub com_plus: Vec2,
    pub com_minus: Vec2,
    pub take_off_velocity: Vec2,
    pub sigma_cm: f64,
    /// The landing impulse, N s (tangential, normal).
    pub landing_impulse: (f64, f64),
}

/// One evaluation: the orbit and the residuals with their names.
struct Sampled {
    orbit: RunOrbit,
    eq: Vec<(Constraint, f64)>,
    ineq: Vec<(Constraint, f64)>,
}

/// The running design problem for one model and specification.
#[derive(Debug, Clone)]
pub struct RunDesign {
    pub model: Model,
    pub spec: RunDesignSpec,
}

/// The variables of a running gait.
pub fn variables_of(gait: &RunGait) -> DVector<f64> {
    let mut z = DVector::zeros(VARIABLES);
    for i in 0..4 {
        for k in 0..=DEGREE {
            z[i * 7 + k] = gait.stance.alpha[(i, k)];
        }
    }
    z[THETA_PLUS] = gait.stance.theta_plus;
    z[THETA_MINUS] = gait.stance.theta_minus;
    z[THETA_RATE] = crate::gait::phase_rate(&gait.stance.x_minus.dq);
    for j in 0..4 {
        z[A5 + j] = gait.a5[j];
    }
    z
}

/// The stance gait and `a5*` of the variables `z`; `None` where the phase runs backwards.
pub fn gait_of(z: &DVector<f64>, name: &str) -> Option<(Gait, Body)> {
    let alpha = Alpha::from_fn(|i, k| z[i * 7 + k]);
    let (tp, tm) = (z[THETA_PLUS], z[THETA_MINUS]);
    if tm - tp <= 0.05 || !z.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut gait = Gait {
        name: name.into(),
        alpha,
        theta_plus: tp,
        theta_minus: tm,
        x_minus: State::new(Config::zeros(), Rates::zeros()),
        source: None,
        stats: None,
        phase: PhaseMode::Extrapolate,
    };
    let (q, lambda) = on_manifold(&gait, tm);
    gait.x_minus = State::new(q, lambda * z[THETA_RATE]);
    let a5 = Body::new(z[A5], z[A5 + 1], z[A5 + 2], z[A5 + 3]);
    Some((gait, a5))
}

/// An initial guess from a walking gait: the stance is the arc of its step from the
/// normalised phase `s_a` to `s_b` (exactly: the Bézier of a sub-interval is a Bézier of the
/// same degree), with the take-off rate `theta_rate` and `a5* = 0`.
pub fn guess_from_walking(walk: &Gait, s_a: f64, s_b: f64, theta_rate: f64) -> DVector<f64> {
    // Bernstein interpolation at 7 nodes: exact for a polynomial of degree 6.
    let nodes: Vec<f64> = (0..=DEGREE).map(|j| j as f64 / DEGREE as f64).collect();
    let basis = DMatrix::from_fn(7, 7, |r, c| crate::gait::bezier::basis(DEGREE, nodes[r])[c]);
    let lu = basis.lu();
    let mut z = DVector::zeros(VARIABLES);
    for i in 0..4 {
        let values = DVector::from_fn(7, |r, _| {
            walk.constraint(s_a + (s_b - s_a) * nodes[r]).value[i]
        });
        let coefficients = lu.solve(&values).expect("the Bernstein basis is regular");
        for k in 0..7 {
            z[i * 7 + k] = coefficients[k];
        }
    }
    let theta = |s: f64| walk.theta_plus + s * walk.phase_span();
    z[THETA_PLUS] = theta(s_a);
    z[THETA_MINUS] = theta(s_b);
    z[THETA_RATE] = theta_rate;
    z
}

/// A running posture of the stick figure (§9.5.1, Figs. 9.6–9.7): the angles of the
/// hip–leg-end lines from the downward vertical (forward positive, rad; with equal femur and
/// tibia these are `−π − θ` for the stance leg, A4.3), the knees and the torso.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    pub stance_leg: f64,
    pub stance_knee: f64,
    pub swing_leg: f64,
    pub swing_knee: f64,
    pub torso: f64,
}

impl Posture {
    /// The configuration `q` (equal femur and tibia: the hip–foot line bisects the knee).
    pub fn config(&self) -> Config {
        let pi = std::f64::consts::PI;
        Config::new(
            pi + self.stance_leg - self.torso - 0.5 * self.stance_knee,
            pi + self.swing_leg - self.torso - 0.5 * self.swing_knee,
            self.stance_knee,
            self.swing_knee,
            self.torso,
        )
    }
}

/// An initial guess from three postures of the stance (landing, mid-stance, take-off): the
/// body coordinates on the parabola through them, the torso from the phase, `a5* = 0`.
pub fn guess_from_postures(postures: [Posture; 3], theta_rate: f64) -> DVector<f64> {
    let q: Vec<Config> = postures.iter().map(Posture::config).collect();
    let theta: Vec<f64> = q.iter().map(crate::gait::phase).collect();
    let nodes: Vec<f64> = (0..=DEGREE).map(|j| j as f64 / DEGREE as f64).collect();
    let basis = DMatrix::from_fn(7, 7, |r, c| crate::gait::bezier::basis(DEGREE, nodes[r])[c]);
    let lu = basis.lu();
    let mut z = DVector::zeros(VARIABLES);
    for i in 0..4 {
        // The parabola through (0, q0), (1/2, q1), (1, q2).
        let (a, b, c) = (q[0][i], q[1][i], q[2][i]);
        let value = |s: f64| {
            a * 2.0 * (s - 0.5) * (s - 1.0) - b * 4.0 * s * (s - 1.0) + c * 2.0 * s * (s - 0.5)
        };
        let values = DVector::from_fn(7, |r, _| value(nodes[r]));
        let coefficients = lu.solve(&values).expect("the Bernstein basis is regular");
        for k in 0..7 {
            z[i * 7 + k] = coefficients[k];
        }
    }
    z[THETA_PLUS] = theta[0];
    z[THETA_MINUS] = theta[2];
    z[THETA_RATE] = theta_rate;
    z
}

/// The stick-figure guess of a run at about 1 m/s: landing with the foot 0.19 rad ahead and
/// the knee at −0.35 rad, mid-stance knee −0.6 rad, take-off with the leg 0.33 rad behind
/// and nearly straight; the swing leg from 0.35 rad behind (knee −0.9) through the vertical
/// (knee −1.2, the foot 0.1 m up) to 0.15 rad ahead (knee −0.8); the torso 0.1 rad forward.
pub fn stick_figure_guess() -> DVector<f64> {
    let p = |stance_leg, stance_knee, swing_leg, swing_knee| Posture {
        stance_leg,
        stance_knee,
        swing_leg,
        swing_knee,
        torso: -0.1,
    };
    guess_from_postures(
        [
            p(0.30, -0.7, -0.35, -1.0),
            p(0.0, -0.8, -0.05, -1.1),
            p(-0.30, -0.35, 0.2, -0.9),
        ],
        1.3,
    )
}

/// Simpson's rule over equal intervals (`f.len()` odd).
fn simpson(f: &[f64], h: f64) -> f64 {
    let k = f.len() - 1;
    let inner: f64 = (1..k)
        .map(|j| if j % 2 == 1 { 4.0 * f[j] } else { 2.0 * f[j] })
        .sum();
    h / 3.0 * (f[0] + f[k] + inner)
}

/// The stance zero dynamics sampled at `k + 1` phases: configurations, `λ`, `I(θ)` and
/// `V_zero(θ)` (trapezoids at the samples, Simpson's rule at `θ−`).
struct StanceSamples {
    points: Vec<(Config, Rates)>,
    inertia: Vec<f64>,
    v_zero: Vec<f64>,
    v_zero_minus: f64,
    h: f64,
}

fn stance_samples(model: &Model, gait: &Gait, k: usize) -> StanceSamples {
    let mg = model.total_mass() * model.params.gravity;
    let (tp, tm) = (gait.theta_plus, gait.theta_minus);
    let h = (tm - tp) / k as f64;
    let points: Vec<(Config, Rates)> = (0..=k)
        .map(|j| on_manifold(gait, tp + h * j as f64))
        .collect();
    let mut inertia = Vec::with_capacity(k + 1);
    let mut rate = Vec::with_capacity(k + 1);
    for (q, lambda) in &points {
        let i_theta = -(model.mass_matrix(q) * lambda)[4];
        let x_cm = Pose::new(q).position(model.first_moments()).x / model.total_mass();
        inertia.push(i_theta);
        rate.push(i_theta * mg * x_cm);
    }
    let mut v_zero = vec![0.0; k + 1];
    for j in 1..=k {
        v_zero[j] = v_zero[j - 1] - 0.5 * h * (rate[j - 1] + rate[j]);
    }
    let v_zero_minus = -simpson(&rate, h);
    StanceSamples {
        points,
        inertia,
        v_zero,
        v_zero_minus,
        h,
    }
}

/// `sigma_plus` (angular momentum about the landing point after the landing) of the flight
/// from the take-off at `θ−` with the phase rate `rate`.
fn sigma_plus_at(model: &Model, gait: &Gait, target: &LandingTarget, rate: f64) -> Option<f64> {
    let (q, lambda) = on_manifold(gait, gait.theta_minus);
    let x = FlightState::from_stance(model, &State::new(q, lambda * rate), Vec2::zeros());
    FlightPlan::unsolved(model, target, &x, &Body::zeros())
        .ok()
        .map(|p| p.sigma_plus)
}

impl RunDesign {
    pub fn new(model: Model, spec: RunDesignSpec) -> Result<RunDesign, RunDesignError> {
        spec.validate()?;
        Ok(RunDesign { model, spec })
    }

    /// Evaluates the orbit of `gait` with `a5*`.
    fn sample(&self, gait: &Gait, a5: &Body, k: usize, n: usize) -> Option<Sampled> {
        let model = &self.model;
        let spec = &self.spec;
        let mg = model.total_mass() * model.params.gravity;
        let limits = spec.limits();
        let swing = model.geometry.weights(Point::SwingFoot);
        let mut eq: Vec<(Constraint, f64)> = Vec::with_capacity(4);
        let mut ineq: Vec<(Constraint, f64)> = Vec::with_capacity(24 * (k + n + 2));
        let configuration_rows = |ineq: &mut Vec<(Constraint, f64)>, q: &Config, dq: &Rates| {
            let (k0, k1) = spec.knee_range;
            let (h0, h1) = spec.hip_range;
            for i in 0..2 {
                ineq.push((Constraint::HipRange, h0 - q[i]));
                ineq.push((Constraint::HipRange, q[i] - h1));
                ineq.push((Constraint::KneeRange, k0 - q[i + 2]));
                ineq.push((Constraint::KneeRange, q[i + 2] - k1));
            }
            for i in 0..5 {
                ineq.push((Constraint::JointRate, (dq[i].abs() - spec.max_rate) / 5.0));
            }
            dq.amax()
        };

        // The flight from the take-off to the landing.
        let target = LandingTarget::of(model, gait);
        let take_off = FlightState::from_stance(model, &gait.x_minus, Vec2::zeros());
        let plan = FlightPlan::unsolved(model, &target, &take_off, a5).ok()?;
        let sigma_plus = plan.sigma_plus;
        let zeta_plus = 0.5 * sigma_plus * sigma_plus;
        // θ'+ = sigma_plus / (D λ)_5 = -sigma_plus / I(θ+).
        let rate_plus = sigma_plus / target.momentum_per_rate;
        ineq.push((Constraint::StanceForward, MIN_RATE_PLUS - rate_plus));

        // The stance on the zero dynamics.
        let st = stance_samples(model, gait, k);
        let mut peak_stance = [0.0f64; 4];
        let (mut max_ratio, mut min_fn, mut max_rate) = (0.0f64, f64::INFINITY, 0.0f64);
        let mut time_rate = Vec::with_capacity(k + 1);
        let mut cost_rate = Vec::with_capacity(k + 1);
        for (j, (q, lambda)) in st.points.iter().enumerate() {
            let i_theta = st.inertia[j];
            ineq.push((Constraint::VirtualInertia, MIN_INERTIA - i_theta));
            let zeta_true = zeta_plus - st.v_zero[j];
            ineq.push((
                Constraint::Traversable,
                (TRAVERSE_MARGIN - zeta_true) / ZETA_UNIT,
            ));
            let sigma = (2.0 * zeta_true.max(1.0)).sqrt();
            let theta_dot = sigma / i_theta.max(MIN_INERTIA);
            let x = State::new(*q, lambda * theta_dot);
            let u = OutputDynamics::new(model, gait, &x).u_star();
            if !u.iter().all(|v| v.is_finite()) {
                return None;
            }
            let f = model.ground_reaction(&x, &u, None);
            for i in 0..4 {
                ineq.push((
                    Constraint::StanceTorque,
                    (u[i].abs() - limits[i]) / limits[i],
                ));
                peak_stance[i] = peak_stance[i].max(u[i].abs());
            }
            let mu = spec.max_friction_ratio;
            ineq.push((
                Constraint::FrictionRatio,
                (f.tangential - mu * f.normal) / mg,
            ));
            ineq.push((
                Constraint::FrictionRatio,
                (-f.tangential - mu * f.normal) / mg,
            ));
            ineq.push((
                Constraint::NormalForce,
                (spec.min_normal_force - f.normal) / mg,
            ));
            max_rate = max_rate.max(configuration_rows(&mut ineq, q, &x.dq));
            let foot = Pose::new(q).position(&swing);
            ineq.push((Constraint::SwingClearance, spec.clearance - foot.y));
            max_ratio = max_ratio.max(f.friction_ratio());
            min_fn = min_fn.min(f.normal);
            let dt = i_theta.max(MIN_INERTIA) / sigma;
            time_rate.push(dt);
            cost_rate.push(u.norm_squared() * dt);
        }
        let stance_time = simpson(&time_rate, st.h);
        let stance_cost = simpson(&cost_rate, st.h);
        let v_zero_max = st.v_zero.iter().copied().fold(f64::NEG_INFINITY, f64::max);

        // Fixed point (9.42)-(9.43): σ- of the stance from ζ+ is the take-off's.
        let i_minus = st.inertia[k];
        let rate_minus = crate::gait::phase_rate(&gait.x_minus.dq);
        let sigma_minus = i_minus * rate_minus;
        let zeta_end = zeta_plus - st.v_zero_minus;
        let sigma_end = (2.0 * zeta_end.max(1.0)).sqrt();
        eq.push((
            Constraint::FixedPoint,
            (sigma_end - sigma_minus) / SIGMA_UNIT,
        ));

        // The flight, sampled in τ.
        let gains = flight_gains();
        let mut peak_flight = [0.0f64; 4];
        let mut flight_cost_rate = Vec::with_capacity(n + 1);
        let mut lift = f64::NAN;
        for j in 0..=n {
            // The last sample just before the landing: the flight controller's phase is
            // computed from the centre of mass, and at τ = 1 + ε it drops the feed-forward.
            let tau = (j as f64 / n as f64).min(1.0 - 1e-9);
            let x = if j == 0 {
                plan.take_off
            } else {
                plan.reference(model, tau)
            };
            let u = flight_torques(model, &plan, &x, (&gains.kp, &gains.kd), 0.0);
            if !u.iter().all(|v| v.is_finite()) {
                return None;
            }
            for i in 0..4 {
                ineq.push((
                    Constraint::FlightTorque,
                    (u[i].abs() - limits[i]) / limits[i],
                ));
                peak_flight[i] = peak_flight[i].max(u[i].abs());
            }
            flight_cost_rate.push(u.norm_squared() * plan.flight_time);
            if j == 0 {
                let acc = model.flight_acceleration(&x, &u, None);
                lift = x.leg_end_one_acceleration(model, &acc).y;
                ineq.push((Constraint::TakeOffLift, (spec.min_lift - lift) / 10.0));
                continue;
            }
            max_rate = max_rate.max(configuration_rows(&mut ineq, &x.q, &x.dq));
            let y1 = x.leg_end_one(model).y;
            ineq.push((
                Constraint::TakeOffLegClearance,
                spec.clearance * tau * tau - y1,
            ));
            if j < n {
                let y2 = x.leg_end_two(model).y;
                let c = spec.clearance * (1.0 - tau) * (1.0 - tau);
                ineq.push((Constraint::LandingLegClearance, c - y2));
            }
        }
        let flight_cost = simpson(&flight_cost_rate, 1.0 / n as f64);
        let q5_landing = plan.torso_at(model, 1.0);
        eq.push((
            Constraint::TorsoLanding,
            (q5_landing - plan.q5_target) / TORSO_UNIT,
        ));
        for j in 0..4 {
            ineq.push((
                Constraint::A5Bound,
                (a5[j].abs() - spec.max_a5) / spec.max_a5,
            ));
        }

        // The landing: approach direction and impulse.
        let mut pre = plan.reference(model, 1.0);
        pre.q[4] = plan.q5_target;
        let v2 = pre.point_velocity(model, &model.geometry.swing_foot);
        let t = spec.max_approach_angle.tan();
        ineq.push((Constraint::ApproachAngle, v2.x + t * v2.y));
        ineq.push((Constraint::ApproachAngle, -v2.x + t * v2.y));
        let landing = model.landing(&pre);
        let (ft, fnn) = (landing.impulse.tangential, landing.impulse.normal);
        let mu = spec.max_friction_ratio;
        ineq.push((Constraint::LandingImpulse, (0.5 - fnn) / IMPULSE_UNIT));
        ineq.push((Constraint::LandingFriction, (ft - mu * fnn) / IMPULSE_UNIT));
        ineq.push((Constraint::LandingFriction, (-ft - mu * fnn) / IMPULSE_UNIT));

        // Speed and flight fraction.
        let com_plus = target.com;
        let com_minus = take_off.com;
        let v0 = take_off.com_velocity;
        let stride_length = com_minus.x - com_plus.x + v0.x * plan.flight_time;
        let period = stance_time + plan.flight_time;
        let speed = stride_length / period;
        let fraction = plan.flight_time / period;
        eq.push((Constraint::Speed, speed - spec.speed));
        ineq.push((
            Constraint::FlightFraction,
            spec.min_flight_fraction - fraction,
        ));

        // The slope of the restricted map ζ- -> ζ-(next) = sigma_plus²/2 - V(θ-), the landing
        // configuration deadbeat (9.36), (9.44): by central differences in θ'-.
        let e = 1e-4 * rate_minus.abs().max(0.1);
        let sp = |r: f64| sigma_plus_at(model, gait, &target, r);
        let (hi, lo) = (sp(rate_minus + e)?, sp(rate_minus - e)?);
        let dzeta_next = 0.5 * (hi * hi - lo * lo) / (2.0 * e);
        let dzeta = i_minus * i_minus * rate_minus;
        let slope = dzeta_next / dzeta;
        ineq.push((Constraint::Stability, slope.abs() - spec.max_slope));

        if let Some(bound) = spec.max_torso_per_rate {
            let torso = |r: f64| {
                let (q, lambda) = on_manifold(gait, gait.theta_minus);
                let x = FlightState::from_stance(model, &State::new(q, lambda * r), Vec2::zeros());
                FlightPlan::unsolved(model, &target, &x, a5)
                    .ok()
                    .map(|p| p.torso_at(model, 1.0))
            };
            let d = (torso(rate_minus + e)? - torso(rate_minus - e)?) / (2.0 * e);
            ineq.push((Constraint::TorsoPerRate, (d.abs() - bound) / 0.01));
        }

        let orbit = RunOrbit {
            gait: gait.clone(),
            a5: *a5,
            speed,
            stride_length,
            stance_time,
            flight_time: plan.flight_time,
            flight_fraction: fraction,
            cost: (stance_cost + flight_cost) / stride_length.max(0.05),
            zeta_minus: 0.5 * sigma_minus * sigma_minus,
            zeta_plus,
            v_zero_minus: st.v_zero_minus,
            v_zero_max,
            slope,
            peak_stance_torque: peak_stance,
            peak_flight_torque: peak_flight,
            max_friction_ratio: max_ratio,
            min_normal_force: min_fn,
            max_rate,
            take_off_lift: lift,
            com_plus,
            com_minus,
            take_off_velocity: v0,
            sigma_cm: plan.sigma_cm,
            landing_impulse: (ft, fnn),
        };
        Some(Sampled { orbit, eq, ineq })
    }

    fn evaluate_gait(&self, gait: &Gait, a5: &Body) -> Option<Sampled> {
        self.sample(gait, a5, self.spec.stance_samples, self.spec.flight_samples)
    }

    /// The orbit of any running gait with this design's limits, on `k` stance and `n`
    /// flight intervals (both even), and its largest scaled violation there.
    pub fn assess(&self, gait: &RunGait, k: usize, n: usize) -> Option<(RunOrbit, f64)> {
        let s = self.sample(&gait.stance, &gait.a5, k, n)?;
        let e = s.eq.iter().map(|c| c.1.abs());
        let v = s.ineq.iter().map(|c| c.1).chain(e).fold(0.0, f64::max);
        Some((s.orbit, v))
    }

    /// Every residual at `z` with its name and index (equalities first), for reports.
    pub fn residuals(&self, z: &DVector<f64>) -> Option<(RunOrbit, Vec<(Constraint, f64)>)> {
        let (g, a5) = gait_of(z, "candidate")?;
        let s = self.evaluate_gait(&g, &a5)?;
        let mut all = s.eq.clone();
        all.extend(s.ineq.iter().copied());
        Some((s.orbit, all))
    }

    /// The constraints violated by more than `tolerance` at `z`, worst first, one entry per
    /// kind.
    pub fn violated(&self, z: &DVector<f64>, tolerance: f64) -> Vec<(Constraint, f64)> {
        let Some(s) = gait_of(z, "candidate").and_then(|(g, a5)| self.evaluate_gait(&g, &a5))
        else {
            return vec![];
        };
        let mut worst: std::collections::BTreeMap<Constraint, f64> = Default::default();
        let eq = s.eq.iter().map(|(c, v)| (*c, v.abs()));
        for (c, v) in eq.chain(s.ineq.iter().copied()) {
            if v > tolerance {
                let w = worst.entry(c).or_insert(0.0);
                *w = w.max(v);
            }
        }
        let mut list: Vec<(Constraint, f64)> = worst.into_iter().collect();
        list.sort_by(|a, b| b.1.total_cmp(&a.1));
        list
    }
}

impl Problem for RunDesign {
    fn evaluate(&self, z: &DVector<f64>) -> Option<Evaluation> {
        let (gait, a5) = gait_of(z, "candidate")?;
        let s = self.evaluate_gait(&gait, &a5)?;
        Some(Evaluation {
            cost: s.orbit.cost / COST_UNIT,
            eq: DVector::from_iterator(s.eq.len(), s.eq.iter().map(|c| c.1)),
            ineq: DVector::from_iterator(s.ineq.len(), s.ineq.iter().map(|c| c.1)),
        })
    }
}

/// A designed running gait.
#[derive(Debug, Clone, PartialEq)]
pub struct RunDesigned {
    pub gait: RunGait,
    /// How the SQP ended (converged, or feasible when the iteration limit came).
    pub status: Status,
    pub orbit: RunOrbit,
    pub iterations: usize,
    pub evaluations: usize,
    /// The largest scaled violation at the SQP's solution.
    pub violation: f64,
    /// `∂q5_landing/∂a5` on the orbit (rad per rad): the flight's authority over the torso.
    pub authority: Body,
    /// `∂q5_landing/∂θ'−` at fixed `a5` (rad per rad/s): the torso error of a faster take-off.
    pub torso_per_rate: f64,
    /// Wall time of the design, s.
    pub seconds: f64,
}

impl RunDesigned {
    /// The change of `a5` (rad, least norm) that corrects the torso error of a take-off 1 %
    /// faster than the orbit's: the deadbeat landing needs `|a5|` of this order per percent.
    pub fn a5_per_percent(&self) -> f64 {
        let rate = crate::gait::phase_rate(&self.gait.stance.x_minus.dq);
        (self.torso_per_rate * 0.01 * rate).abs() / self.authority.norm()
    }
}

/// The SQP settings of the running design.
pub fn settings() -> SqpSettings {
    SqpSettings {
        max_iterations: 100,
        violation_tolerance: 1e-8,
        optimality_tolerance: 1e-7,
        max_step: 0.1,
        ..SqpSettings::default()
    }
}

/// Designs a running gait for `spec` from the variables `start` (e.g. [`guess_from_walking`]
/// or [`variables_of`] a neighbouring gait), reporting each iteration.
pub fn solve(
    model: &Model,
    spec: &RunDesignSpec,
    start: &DVector<f64>,
    on_iteration: &mut dyn FnMut(&Progress),
) -> Result<RunDesigned, RunDesignError> {
    let clock = std::time::Instant::now();
    let design = RunDesign::new(model.clone(), spec.clone())?;
    if start.len() != VARIABLES {
        return Err(RunDesignError::Start(format!(
            "{} variables, not {VARIABLES}",
            start.len()
        )));
    }
    if design.evaluate(start).is_none() {
        return Err(RunDesignError::Start(
            "its orbit is undefined (no flight from its take-off to its landing, a backward \
             phase or a singular decoupling matrix)"
                .into(),
        ));
    }
    let sol = nlp::minimize(&design, start, &settings(), on_iteration)
        .map_err(|e| RunDesignError::Start(e.to_string()))?;
    // A feasible iterate whose steps have stalled is a design (the SQP's optimality test can
    // miss on finite-difference noise); an infeasible one is not.
    if sol.evaluation.violation() > settings().violation_tolerance {
        return Err(RunDesignError::NotConverged {
            status: sol.status.clone(),
            violated: design.violated(&sol.z, settings().violation_tolerance),
            last: sol.z.clone(),
        });
    }
    let (stance, a5) = gait_of(&sol.z, "designed").expect("the solution is defined");
    let gait = polish(model, stance, a5).ok_or_else(|| RunDesignError::NotConverged {
        status: Status::Stalled("the fixed point on the fine grid has no solution".into()),
        violated: vec![(Constraint::FixedPoint, f64::NAN)],
        last: sol.z.clone(),
    })?;
    let (orbit, _) = design
        .assess(&gait, spec.stance_samples, spec.flight_samples)
        .expect("the polished gait is defined");
    let (authority, torso_per_rate) = torso_sensitivity(model, &gait);
    let mut designed = RunDesigned {
        status: sol.status.clone(),
        gait,
        orbit,
        iterations: sol.iterations,
        evaluations: sol.evaluations,
        violation: sol.evaluation.violation(),
        authority,
        torso_per_rate,
        seconds: 0.0,
    };
    designed.seconds = clock.elapsed().as_secs_f64();
    designed.gait.name = format!("run-{:.1}", spec.speed);
    designed.gait.source = Some(format!(
        "walker optimize --run --speed {} --friction-ratio {} --hip-limit {} --knee-limit {} \
         (min_flight_fraction {}, max_rate {}, max_slope {}, max_torso_per_rate {:?})",
        spec.speed,
        spec.max_friction_ratio,
        spec.hip_limit,
        spec.knee_limit,
        spec.min_flight_fraction,
        spec.max_rate,
        spec.max_slope,
        spec.max_torso_per_rate
    ));
    designed.gait.stats = Some(stats(&designed));
    Ok(designed)
}

/// Fine stance grid of the polish, intervals (Simpson's rule).
const FINE: usize = 2000;

/// Puts the take-off on the fixed point of the finely sampled zero dynamics (a 1-D Newton
/// iteration in `θ'−`; the design's grid is coarser) and solves `a5` for the torso with
/// [`FlightPlan::new`] from the design's `a5*`: the file's orbit does not depend on the grid.
fn polish(model: &Model, mut stance: Gait, a5: Body) -> Option<RunGait> {
    let st = stance_samples(model, &stance, FINE);
    let target = LandingTarget::of(model, &stance);
    let i_minus = *st.inertia.last()?;
    let residual = |rate: f64| {
        let sp = sigma_plus_at(model, &stance, &target, rate)?;
        let zeta = 0.5 * sp * sp - st.v_zero_minus;
        (zeta > 0.0).then(|| (2.0 * zeta).sqrt() - i_minus * rate)
    };
    let mut rate = crate::gait::phase_rate(&stance.x_minus.dq);
    for _ in 0..30 {
        let r = residual(rate)?;
        if r.abs() < 1e-12 * (i_minus * rate).abs() {
            break;
        }
        let h = 1e-6 * rate.abs().max(0.1);
        let d = (residual(rate + h)? - residual(rate - h)?) / (2.0 * h);
        rate -= r / d;
    }
    let (q, lambda) = on_manifold(&stance, stance.theta_minus);
    stance.x_minus = State::new(q, lambda * rate);
    let take_off = FlightState::from_stance(model, &stance.x_minus, Vec2::zeros());
    let plan = FlightPlan::new(model, &target, &take_off, &a5).ok()?;
    Some(RunGait {
        name: "designed".into(),
        stance,
        a5: plan.polynomial.a5,
        source: None,
        stats: None,
    })
}

/// `∂q5_landing/∂a5` and `∂q5_landing/∂θ'−` (fixed `a5`) of a gait's orbit flight.
pub fn torso_sensitivity(model: &Model, gait: &RunGait) -> (Body, f64) {
    let target = gait.landing(model);
    let landing = |x: &State, a5: &Body| {
        let t = FlightState::from_stance(model, x, Vec2::zeros());
        FlightPlan::unsolved(model, &target, &t, a5)
            .map(|p| p.torso_at(model, 1.0))
            .unwrap_or(f64::NAN)
    };
    let x = gait.stance.x_minus;
    let mut authority = Body::zeros();
    let h = 1e-3;
    for j in 0..4 {
        let (mut p, mut m) = (gait.a5, gait.a5);
        p[j] += h;
        m[j] -= h;
        authority[j] = (landing(&x, &p) - landing(&x, &m)) / (2.0 * h);
    }
    let e = 1e-4;
    let (xp, xm) = (
        State::new(x.q, x.dq * (1.0 + e)),
        State::new(x.q, x.dq * (1.0 - e)),
    );
    let rate = crate::gait::phase_rate(&x.dq);
    let per_rate = (landing(&xp, &gait.a5) - landing(&xm, &gait.a5)) / (2.0 * e * rate);
    (authority, per_rate)
}

/// The `stats` of a designed gait's file.
fn stats(d: &RunDesigned) -> serde_json::Value {
    let o = &d.orbit;
    let round = |v: f64, digits: i32| {
        let s = 10f64.powi(digits);
        (v * s).round() / s
    };
    let torques = |t: &[f64; 4]| t.iter().map(|v| round(*v, 2)).collect::<Vec<_>>();
    let peak: Vec<f64> = (0..4)
        .map(|i| round(o.peak_stance_torque[i].max(o.peak_flight_torque[i]), 2))
        .collect();
    serde_json::json!({
        "speed_m_s": round(o.speed, 6),
        "stride_length_m": round(o.stride_length, 5),
        "period_s": round(o.stance_time + o.flight_time, 5),
        "stance_time_s": round(o.stance_time, 5),
        "flight_time_s": round(o.flight_time, 5),
        "flight_fraction": round(o.flight_fraction, 5),
        "peak_torque_nm": peak,
        "peak_stance_torque_nm": torques(&o.peak_stance_torque),
        "peak_flight_torque_nm": torques(&o.peak_flight_torque),
        "max_friction_ratio": round(o.max_friction_ratio, 4),
        "min_normal_force_n": round(o.min_normal_force, 2),
        "max_joint_rate_rad_s": round(o.max_rate, 3),
        "cost": round(o.cost, 2),
        "cost_unit": "(N m)^2 s / m, stance and flight (book §9.8.2.3)",
        "zeta_star": round(o.zeta_minus, 3),
        "zeta_plus": round(o.zeta_plus, 3),
        "v_zero_minus": round(o.v_zero_minus, 3),
        "v_zero_max": round(o.v_zero_max, 3),
        "slope": round(o.slope, 5),
        "take_off_lift_m_s2": round(o.take_off_lift, 3),
        "com_plus_m": [round(o.com_plus.x, 5), round(o.com_plus.y, 5)],
        "com_minus_m": [round(o.com_minus.x, 5), round(o.com_minus.y, 5)],
        "take_off_velocity_m_s": [round(o.take_off_velocity.x, 4), round(o.take_off_velocity.y, 4)],
        "sigma_cm": round(o.sigma_cm, 4),
        "landing_impulse_n_s": [round(o.landing_impulse.0, 3), round(o.landing_impulse.1, 3)],
        "torso_authority_rad_per_rad": d.authority.iter().map(|v| format!("{v:.3e}")).collect::<Vec<_>>(),
        "torso_per_take_off_rate": format!("{:.4e}", d.torso_per_rate),
        "a5_per_percent_of_sigma": round(d.a5_per_percent(), 4),
        "design_seconds": round(d.seconds, 2),
        "iterations": d.iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::hzd::{Outputs, conjugate_momentum};
    use walker_physics::integrate::rk4_step;

    fn shipped(name: &str) -> RunGait {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../assets/gaits")
            .join(name);
        RunGait::load(&path, &Model::rabbit()).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn the_specification_names_the_option_it_rejects() {
        let bad = RunDesignSpec {
            speed: 0.1,
            ..Default::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert_eq!(e, "--speed must be between 0.3 and 3 m/s (got 0.1)");
        let bad = RunDesignSpec {
            stance_samples: 41,
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .starts_with("--stance-samples")
        );
        RunDesignSpec::default().validate().unwrap();
    }

    /// A walking arc as a guess is the walking gait itself on that arc: the Bézier of a
    /// sub-interval, and the same phases.
    #[test]
    fn a_walking_arc_is_the_walking_gait_on_the_arc() {
        let walk = Gait::thesis();
        let z = guess_from_walking(&walk, 0.1, 0.8, 1.5);
        let (g, a5) = gait_of(&z, "arc").unwrap();
        assert_eq!(a5, Body::zeros());
        for s in [0.0, 0.3, 0.77, 1.0] {
            let theta = g.theta_plus + s * g.phase_span();
            let (q, _) = on_manifold(&g, theta);
            let (qw, _) = on_manifold(&walk, theta);
            assert!((q - qw).norm() < 1e-10, "{q} vs {qw}");
        }
        assert!((crate::gait::phase_rate(&g.x_minus.dq) - 1.5).abs() < 1e-12);
    }

    /// The posture guess puts the legs where it says: the stance leg end at the origin, the
    /// hip–foot line at its angle, the phase `θ = −π − angle` (A4.3).
    #[test]
    fn a_posture_is_its_stick_figure() {
        let p = Posture {
            stance_leg: 0.3,
            stance_knee: -0.7,
            swing_leg: -0.35,
            swing_knee: -1.0,
            torso: -0.1,
        };
        let q = p.config();
        let theta = crate::gait::phase(&q);
        assert!(
            (theta - (-std::f64::consts::PI - 0.3)).abs() < 1e-12,
            "{theta}"
        );
        let model = Model::rabbit();
        let pose = Pose::new(&q);
        let hip = pose.position(&model.geometry.weights(Point::Hip));
        // The foot is ahead of the hip by (leg length) sin(0.3).
        let leg = 0.8 * (0.35f64).cos();
        assert!((-hip.x - leg * 0.3f64.sin()).abs() < 1e-9, "{hip}");
    }

    /// The shipped gaits are periodic orbits of the full stance dynamics, checked
    /// without the design's quadrature: from the planned flight's landing (3.98) the five
    /// degrees of freedom are integrated in time (RK4, 0.1 ms) under the computed torque
    /// that keeps the outputs at zero, to the take-off phase θ−; there the momentum is the
    /// file's take-off momentum and the stride has the speed and flight fraction designed.
    #[test]
    fn the_shipped_running_gaits_are_periodic_orbits_of_the_full_dynamics() {
        for speed in [0.6, 0.8, 1.0, 1.2, 1.5, 2.0] {
            check_orbit(&shipped(&format!("run-{speed:.1}.json")), speed);
        }
    }

    fn check_orbit(gait: &RunGait, speed: f64) {
        let model = Model::rabbit();
        let stance = &gait.stance;
        let spec = RunDesignSpec {
            speed,
            ..RunDesignSpec::default()
        };
        let plan = gait.orbit_flight(&model).unwrap();
        // a5* is the orbit's: the torso solution moves it by nothing.
        assert!(
            (plan.polynomial.a5 - gait.a5).norm() < 1e-6,
            "{} vs {}",
            plan.polynomial.a5,
            gait.a5
        );
        let pre = plan.reference(&model, 1.0);
        let landing = model.landing(&pre);
        landing.check(spec.max_friction_ratio).unwrap();
        // Both leg ends above the ground in flight, between the design's samples too.
        for j in 1..200 {
            let x = plan.reference(&model, j as f64 / 200.0);
            assert!(x.leg_end_one(&model).y > 0.0, "take-off leg at {j}");
            assert!(x.leg_end_two(&model).y > 0.0, "landing leg at {j}");
        }
        // The stance in time.
        let (kp, kd) = (400.0, 40.0);
        let field = |v: &nalgebra::SVector<f64, 10>| {
            let x = State::from_array(v.as_slice().try_into().unwrap());
            let od = OutputDynamics::new(&model, stance, &x);
            let w = -od.outputs.y * kp - od.outputs.dy * kd;
            let u = od.input_for(&w);
            let ddq = model.forward_dynamics(&x, &u, None);
            let mut d = nalgebra::SVector::<f64, 10>::zeros();
            d.fixed_rows_mut::<5>(0).copy_from(&x.dq);
            d.fixed_rows_mut::<5>(5).copy_from(&ddq);
            (d, u, x)
        };
        let mut v = nalgebra::SVector::<f64, 10>::from_column_slice(&landing.post.to_array());
        let h = 1e-4;
        let mut t = 0.0;
        let (mut max_ratio, mut min_normal, mut max_u, mut min_swing) =
            (0.0f64, f64::INFINITY, 0.0f64, f64::INFINITY);
        let swing = model.geometry.weights(Point::SwingFoot);
        loop {
            let (_, u, x) = field(&v);
            let f = model.ground_reaction(&x, &u, None);
            max_ratio = max_ratio.max(f.friction_ratio());
            min_normal = min_normal.min(f.normal);
            max_u = max_u.max(u.amax());
            min_swing = min_swing.min(Pose::new(&x.q).position(&swing).y);
            let next = rk4_step(&mut |v: &nalgebra::SVector<f64, 10>| field(v).0, &v, h);
            let theta = crate::gait::phase(&Config::from_column_slice(&next.as_slice()[..5]));
            if theta >= stance.theta_minus {
                // The last step's fraction by the phase rate (linear in the step).
                let th0 = crate::gait::phase(&Config::from_column_slice(&v.as_slice()[..5]));
                let frac = (stance.theta_minus - th0) / (theta - th0);
                v = rk4_step(
                    &mut |v: &nalgebra::SVector<f64, 10>| field(v).0,
                    &v,
                    h * frac,
                );
                t += h * frac;
                break;
            }
            v = next;
            t += h;
            assert!(t < 2.0, "the stance does not reach θ−");
        }
        let end = State::from_array(v.as_slice().try_into().unwrap());
        let out = Outputs::new(stance, &end);
        assert!(out.y.norm() < 1e-7, "off the manifold: {}", out.y);
        let (s_end, s_file) = (
            conjugate_momentum(&model, &end),
            conjugate_momentum(&model, &stance.x_minus),
        );
        assert!(
            ((s_end * s_end) / (s_file * s_file) - 1.0).abs() < 1e-6,
            "ζ− returns to {} of itself",
            (s_end * s_end) / (s_file * s_file)
        );
        assert!((end.dq - stance.x_minus.dq).norm() < 1e-5 * stance.x_minus.dq.norm());
        // Speed and flight fraction from the integrated stance time.
        let take_off = FlightState::from_stance(&model, &stance.x_minus, Vec2::zeros());
        let target = gait.landing(&model);
        let stride = take_off.com.x - target.com.x + take_off.com_velocity.x * plan.flight_time;
        let period = t + plan.flight_time;
        // The design's speed is exact on its 40-interval Simpson grid; the stance time of
        // the time integration differs from that quadrature by up to 6e-5 relative (0.6 m/s).
        assert!(
            (stride / period - speed).abs() < 2e-4 * speed,
            "{} m/s",
            stride / period
        );
        assert!(
            plan.flight_time / period >= 0.25 - 1e-3,
            "{}",
            plan.flight_time / period
        );
        // The stance constraints, between the design's samples (a few % slack there).
        assert!(max_ratio <= spec.max_friction_ratio + 0.01, "{max_ratio}");
        assert!(min_normal >= spec.min_normal_force - 2.0, "{min_normal}");
        assert!(
            max_u <= spec.hip_limit.max(spec.knee_limit) + 1.0,
            "{max_u}"
        );
        assert!(min_swing >= spec.clearance - 1e-3, "{min_swing}");
    }

    /// A design from a shipped gait converges to a gait that meets its constraints on the
    /// design grid, and on a grid five times finer to within the sampling error.
    #[test]
    fn a_design_from_a_shipped_gait_meets_its_constraints() {
        let model = Model::rabbit();
        let start = shipped("run-1.0.json");
        let spec = RunDesignSpec {
            speed: 1.05,
            ..Default::default()
        };
        let d = solve(&model, &spec, &variables_of(&start), &mut |_| {}).unwrap();
        assert!(d.violation <= 1e-8, "{}", d.violation);
        // The speed is an equality of the design grid; the file's fixed point is put on the
        // fine grid afterwards, which moves the take-off rate by ~1e-6 and the speed by ~3e-6.
        assert!((d.orbit.speed - 1.05).abs() < 1e-5, "{}", d.orbit.speed);
        assert!(d.orbit.flight_fraction >= 0.25 - 1e-6);
        assert!(d.orbit.slope.abs() < 1.0);
        let design = RunDesign::new(model.clone(), spec).unwrap();
        let (_, fine) = design.assess(&d.gait, 200, 60).unwrap();
        assert!(fine < 2e-2, "violation between the samples {fine}");
        // It is a file the loader accepts.
        let back = RunGait::from_json(&d.gait.to_json(), "designed", &model).unwrap();
        assert_eq!(back.a5, d.gait.a5);
    }
}
