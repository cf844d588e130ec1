//! HZD gait design: the optimisation problem of thesis §3.5 (3.54)–(3.68), book §6.3 and
//! §6.6.2, solved by the SQP of [`crate::design::nlp`] instead of fmincon.
//!
//! **Variables (22, thesis §3.5.3).** The Bézier coefficients `alpha_2 .. alpha_6` of the four
//! outputs (20) and the unactuated pre-impact state (2): `q5-` and the phase rate `θ'- = c q'-`.
//! The thesis names `q5'-`; on Z the two are proportional, `q'- = omega- θ'-` (3.41), but
//! `q5'- = omega5 θ'-` loses the speed wherever the torso's rate at impact passes zero
//! (`omega5 = 0`), where the optimiser then stalls, so `θ'-` is the variable. The rest follows:
//! - `q- = (alpha_6, q5-)`, `theta- = c q-` (3.37);
//! - `alpha_0` and `theta+` from the relabelled `q-` (3.38);
//! - the pre-impact velocity direction `omega-` from `alpha_5, alpha_6` (3.41), and `alpha_1`
//!   from the impact of `omega-` (3.43), so that `Delta(S ∩ Z) ⊂ Z`: the hybrid zero dynamics
//!   exist by construction.
//!
//! **Evaluation on the zero dynamics.** On Z the walker is the one-degree-of-freedom system of
//! [`crate::gait::zero_dynamics`]. On the periodic orbit `ζ(θ) = δ² ζ* - V_zero(θ)` (3.48–3.50),
//! so at each of `K + 1` phases the state is `(q(θ), λ(θ) θ')` with `θ' = sqrt(2 ζ) / I(θ)`,
//! and the input is `u*` (3.5); no time integration is needed.
//!
//! **Cost (3.54)** `J = (1 / p2h(q-)) ∫ ||u*||² dt`, with `dt = I dθ / σ`.
//!
//! **Constraints**, each scaled to a unit of its own (listed by [`Constraint`]):
//! swing foot on the ground at the end (3.57), step length (3.60), average walking rate
//! (3.58), the fixed point `σ(x-)² / 2 = ζ*` that makes `q5'-` the orbit's; along the orbit
//! the friction cone and normal force (3.55–3.56), swing-foot height (3.57), knee
//! hyperextension (3.63–3.64), input limits (3.65), minimum hip height (book 6.116) and a
//! positive virtual inertia (θ monotonic); at the impact the ground separation (3.59) and the
//! validity of the impulse (thesis 2.18); existence (3.61) and stability (3.62) of the
//! fixed point.

pub mod nlp;

use crate::gait::bezier::{Alpha, DEGREE};
use crate::gait::hzd::OutputDynamics;
use crate::gait::hzd::conjugate_momentum;
use crate::gait::hzd::on_manifold;
use crate::gait::zero_dynamics::ZeroDynamics;
use crate::gait::{Gait, phase};
use nalgebra::DVector;
use nlp::{Evaluation, Problem, SqpSettings, Status};
use walker_physics::kinematics::{Point, Pose};
use walker_physics::state::relabel;
use walker_physics::{Config, Model, Rates, State};

/// Number of decision variables: 20 Bézier coefficients and `q5-`, `θ'-`.
pub const VARIABLES: usize = 22;

/// What a gait must do (the right-hand sides of the constraints).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpec {
    /// Average walking rate `ν̄` (3.58), m/s.
    pub speed: f64,
    /// Step length `L_s` (3.60), m; free (at least 0.1 m) when `None`.
    pub step_length: Option<f64>,
    /// Friction coefficient of the cone (3.55).
    pub mu: f64,
    /// Torque limits (3.65), N m: hips and knees.
    pub hip_limit: f64,
    pub knee_limit: f64,
    /// Least stance normal force along the step (3.56), N.
    pub min_normal_force: f64,
    /// Least hip height (book 6.116), m.
    pub min_hip_height: f64,
    /// Swing-foot clearance at mid-step, m: the swing foot stays above `c 4 s (1 - s)`. The
    /// thesis asks only for a positive height (3.57), which the optimum meets by grazing the
    /// ground between the phase samples.
    pub swing_clearance: f64,
    /// Largest torso lean `|q5|` along the step, rad, if bounded. Not a thesis constraint: a
    /// preference for an upright, human-like torso, like the hyperextension rows (3.63–3.64).
    pub max_torso_lean: Option<f64>,
    /// Phase intervals at which the constraints are imposed and the integrals taken.
    pub samples: usize,
}

impl Default for DesignSpec {
    fn default() -> Self {
        DesignSpec {
            speed: 0.8,
            step_length: Some(0.4),
            mu: 0.6,
            hip_limit: 75.0,
            knee_limit: 50.0,
            min_normal_force: 50.0,
            min_hip_height: 0.6,
            swing_clearance: 0.04,
            max_torso_lean: None,
            samples: 40,
        }
    }
}

/// A specification that cannot be designed for, with the input it concerns.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DesignError {
    #[error("{name} must be {what} (got {value})")]
    Spec {
        name: &'static str,
        what: &'static str,
        value: String,
    },
    #[error("the initial guess is not a usable gait: {0}")]
    Start(String),
}

impl DesignSpec {
    pub fn validate(&self) -> Result<(), DesignError> {
        let check = |name: &'static str, value: f64, ok: bool, what: &'static str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(DesignError::Spec {
                    name,
                    what,
                    value: value.to_string(),
                })
            }
        };
        check(
            "--speed",
            self.speed,
            self.speed > 0.0 && self.speed <= 5.0,
            "in (0, 5] m/s",
        )?;
        if let Some(l) = self.step_length {
            check("--step-length", l, l > 0.05 && l < 1.2, "in (0.05, 1.2) m")?;
        }
        check(
            "--mu",
            self.mu,
            self.mu > 0.0 && self.mu <= 5.0,
            "in (0, 5]",
        )?;
        check(
            "--hip-limit",
            self.hip_limit,
            self.hip_limit > 0.0 && self.hip_limit <= 1e4,
            "in (0, 10000] N m",
        )?;
        check(
            "--knee-limit",
            self.knee_limit,
            self.knee_limit > 0.0 && self.knee_limit <= 1e4,
            "in (0, 10000] N m",
        )?;
        check(
            "--min-normal-force",
            self.min_normal_force,
            (0.0..=1e4).contains(&self.min_normal_force),
            "in [0, 10000] N",
        )?;
        check(
            "--swing-clearance",
            self.swing_clearance,
            self.swing_clearance >= 0.0 && self.swing_clearance < 0.3,
            "in [0, 0.3) m",
        )?;
        check(
            "--min-hip-height",
            self.min_hip_height,
            self.min_hip_height >= 0.0 && self.min_hip_height < 0.8,
            "in [0, 0.8) m",
        )?;
        if let Some(lean) = self.max_torso_lean {
            check(
                "--max-torso-lean",
                lean,
                lean > 0.0 && lean < 1.5,
                "in (0, 1.5) rad",
            )?;
        }
        if !(8..=400).contains(&self.samples) {
            return Err(DesignError::Spec {
                name: "--samples",
                what: "between 8 and 400",
                value: self.samples.to_string(),
            });
        }
        Ok(())
    }
}

/// Names of the constraints, in the order of [`Evaluation::eq`] and [`Evaluation::ineq`];
/// the sampled ones repeat at every phase sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    SwingFootOnGround,
    StepLength,
    WalkingRate,
    FixedPoint,
    FrictionCone,
    NormalForce,
    TorqueLimit,
    Hyperextension,
    HipHeight,
    TorsoLean,
    VirtualInertia,
    SwingFootHeight,
    GroundSeparation,
    ImpactImpulse,
    ImpactFriction,
    MinimumStep,
    Existence,
    Stability,
}

impl Constraint {
    /// The name and its source, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Constraint::SwingFootOnGround => {
                "swing foot on the ground at the end of the step (3.57)"
            }
            Constraint::StepLength => "step length (3.60)",
            Constraint::WalkingRate => "average walking rate (3.58)",
            Constraint::FixedPoint => "x- on the periodic orbit (3.50)",
            Constraint::FrictionCone => "friction cone |F_T| <= mu F_N (3.55)",
            Constraint::NormalForce => "stance normal force (3.56)",
            Constraint::TorqueLimit => "input limits (3.65)",
            Constraint::Hyperextension => "knee hyperextension (3.63-3.64)",
            Constraint::HipHeight => "minimum hip height (book 6.116)",
            Constraint::TorsoLean => "torso lean |q5| at most --max-torso-lean",
            Constraint::VirtualInertia => "positive virtual inertia, theta monotonic (3.19)",
            Constraint::SwingFootHeight => "swing foot above the ground during the step (3.57)",
            Constraint::GroundSeparation => "ground separation after impact (3.59)",
            Constraint::ImpactImpulse => "positive normal impulse at impact (2.18)",
            Constraint::ImpactFriction => "impact impulse in the friction cone (2.18)",
            Constraint::MinimumStep => "step length at least 0.1 m",
            Constraint::Existence => "existence of the fixed point (3.61)",
            Constraint::Stability => "stability of the fixed point, 0 < delta^2 < 1 (3.62)",
        }
    }
}

/// Margins that make the strict inequalities of the thesis closed ones.
const EXISTENCE_MARGIN: f64 = 5.0; // (kg m^2/s)^2 of ζ+ above V_max
const STABILITY_MARGIN: f64 = 1e-3;
const SEPARATION_MARGIN: f64 = 0.02; // m/s
const MIN_INERTIA: f64 = 0.1; // kg m^2
/// Units the constraints are divided by.
const SIGMA_UNIT: f64 = 10.0; // kg m^2/s
const ZETA_UNIT: f64 = 100.0; // (kg m^2/s)^2
const IMPULSE_UNIT: f64 = 10.0; // N s
/// The optimiser sees the cost (3.54) in thousands of (N m)² s / m, so that it and the
/// scaled constraints have multipliers of order one.
pub const COST_UNIT: f64 = 1000.0;

/// The gait design problem for one model and specification.
#[derive(Debug, Clone)]
pub struct Design {
    pub model: Model,
    pub spec: DesignSpec,
}

/// What a candidate gait does on its periodic orbit (the statistics of a designed gait).
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    pub gait: Gait,
    /// Cost (3.54), (N m)² s per m.
    pub cost: f64,
    pub delta_zero_sq: f64,
    pub zeta_star: f64,
    pub v_zero_minus: f64,
    pub v_zero_max: f64,
    pub step_length: f64,
    pub step_time: f64,
    pub speed: f64,
    /// Largest |u*_i| along the step, N m.
    pub peak_torque: [f64; 4],
    /// Largest |F_T / F_N| and least F_N along the step.
    pub max_friction_ratio: f64,
    pub min_normal_force: f64,
    pub min_hip_height: f64,
    /// Largest torso lean |q5| along the step, rad.
    pub max_torso_lean: f64,
}

fn layout(i: usize, k: usize) -> usize {
    i * 5 + (k - 2)
}

/// The 22 variables of a gait: `alpha_2..alpha_6` row by row, then `q5-`, `θ'-`.
pub fn variables_of(gait: &Gait) -> DVector<f64> {
    let mut z = DVector::zeros(VARIABLES);
    for i in 0..4 {
        for k in 2..=DEGREE {
            z[layout(i, k)] = gait.alpha[(i, k)];
        }
    }
    z[20] = gait.x_minus.q[4];
    z[21] = crate::gait::phase_rate(&gait.x_minus.dq);
    z
}

/// The gait of the variables `z`: completes `alpha_0`, `alpha_1`, `theta±` and `x-` by the HZD
/// conditions (3.37), (3.38), (3.41), (3.43). `None` where they are singular.
pub fn gait_of(model: &Model, z: &DVector<f64>, name: &str) -> Option<Gait> {
    let mut alpha = Alpha::zeros();
    for i in 0..4 {
        for k in 2..=DEGREE {
            alpha[(i, k)] = z[layout(i, k)];
        }
    }
    let m = DEGREE as f64;
    // (3.37): q- from alpha_M and q5-; (3.38): alpha_0 and theta+ from the relabelled q-.
    let q_minus = Config::new(
        alpha[(0, 6)],
        alpha[(1, 6)],
        alpha[(2, 6)],
        alpha[(3, 6)],
        z[20],
    );
    let q_plus = relabel(&q_minus);
    let (theta_minus, theta_plus) = (phase(&q_minus), phase(&q_plus));
    let span = theta_minus - theta_plus;
    // θ increases during a step (thesis 3.29): a gait that runs it backwards is no gait.
    if span < 0.05 {
        return None;
    }
    for i in 0..4 {
        alpha[(i, 0)] = q_plus[i];
    }
    // (3.41): omega- = H^-1 [M (alpha_M - alpha_{M-1}) / span; 1].
    let dqb: [f64; 4] = std::array::from_fn(|i| m * (alpha[(i, 6)] - alpha[(i, 5)]) / span);
    let omega = Rates::new(
        dqb[0],
        dqb[1],
        dqb[2],
        dqb[3],
        crate::gait::torso_for_phase(1.0, &dqb),
    );
    // (3.43): alpha_1 = H0 Δ omega- span / (M c Δ omega-) + alpha_0.
    let post = model.impact(&State::new(q_minus, omega)).post.dq;
    let c_post = crate::gait::phase_rate(&post);
    if c_post.abs() < 1e-6 || !c_post.is_finite() {
        return None;
    }
    for i in 0..4 {
        alpha[(i, 1)] = post[i] * span / (m * c_post) + alpha[(i, 0)];
    }
    let x_minus = State::new(q_minus, omega * z[21]);
    Some(Gait::from_fixed_point(name, alpha, x_minus))
}

/// The thesis' initial guess (3.67)–(3.68) for a step length `l`: knees and torso at -5°,
/// the hips placing the swing foot at `(l, 0)`, `q'- = (0, 0, 0, 0, -1)`, the intermediate
/// coefficients of (3.68), and `alpha_5 = alpha_6` (zero joint rates at the end, 3.41).
pub fn thesis_guess(model: &Model, l: f64) -> Option<DVector<f64>> {
    let a = -5f64.to_radians();
    // Newton on (q1, q2) for p2 = (l, 0), from the thesis' 0.4 m solution.
    let (mut q1, mut q2) = (3.0196, 3.5254);
    let foot = |q1: f64, q2: f64| {
        Pose::new(&Config::new(q1, q2, a, a, a)).position(&model.geometry.weights(Point::SwingFoot))
    };
    for _ in 0..50 {
        let p = foot(q1, q2);
        let r = [p.x - l, p.y];
        if r[0].abs().max(r[1].abs()) < 1e-13 {
            break;
        }
        let h = 1e-7;
        let p1 = foot(q1 + h, q2);
        let p2 = foot(q1, q2 + h);
        let j = nalgebra::Matrix2::new(
            (p1.x - p.x) / h,
            (p2.x - p.x) / h,
            (p1.y - p.y) / h,
            (p2.y - p.y) / h,
        );
        let d = j.lu().solve(&nalgebra::Vector2::new(-r[0], -r[1]))?;
        q1 += d[0];
        q2 += d[1];
    }
    let p = foot(q1, q2);
    if (p.x - l).abs() > 1e-9 || p.y.abs() > 1e-9 {
        return None;
    }
    let end = [q1, q2, a, a];
    let middle = [
        [3.45, 3.30, 3.15],
        [3.5, 3.5, 3.5],
        [0.0, 0.0, 0.0],
        [-0.8, -0.8, -0.8],
    ];
    let mut z = DVector::zeros(VARIABLES);
    for i in 0..4 {
        for k in 2..=4 {
            z[layout(i, k)] = middle[i][k - 2];
        }
        z[layout(i, 5)] = end[i];
        z[layout(i, 6)] = end[i];
    }
    z[20] = a;
    // q'- = (0, 0, 0, 0, -1) lies along omega- = (0, 0, 0, 0, -1): theta'- = 1.
    z[21] = 1.0;
    Some(z)
}

/// One evaluation: the orbit's statistics and the constraint residuals with their names.
struct Sampled {
    orbit: Orbit,
    eq: Vec<(Constraint, f64)>,
    ineq: Vec<(Constraint, f64)>,
}

impl Design {
    pub fn new(model: Model, spec: DesignSpec) -> Result<Design, DesignError> {
        spec.validate()?;
        Ok(Design { model, spec })
    }

    fn limits(&self) -> [f64; 4] {
        let s = &self.spec;
        [s.hip_limit, s.hip_limit, s.knee_limit, s.knee_limit]
    }

    /// Samples the zero dynamics of `gait` on `k + 1` phases and evaluates everything.
    fn sample(&self, gait: &Gait, k: usize) -> Option<Sampled> {
        let model = &self.model;
        let spec = &self.spec;
        let mg = model.total_mass() * model.params.gravity;
        let (tp, tm) = (gait.theta_plus, gait.theta_minus);
        let h = (tm - tp) / k as f64;
        let points: Vec<(Config, Rates)> = (0..=k)
            .map(|j| on_manifold(gait, tp + h * j as f64))
            .collect();
        let poses: Vec<Pose> = points.iter().map(|(q, _)| Pose::new(q)).collect();
        let mut inertia = Vec::with_capacity(k + 1);
        let mut v = vec![0.0; k + 1];
        for (j, (q, lambda)) in points.iter().enumerate() {
            let i_theta = -(model.mass_matrix(q) * lambda)[4];
            let x_cm = poses[j].position(model.first_moments()).x / model.total_mass();
            inertia.push((i_theta, mg * x_cm));
            if j > 0 {
                let (a, b) = (inertia[j - 1], inertia[j]);
                v[j] = v[j - 1] - 0.5 * h * (a.0 * a.1 + b.0 * b.1);
            }
        }
        // δ_zero from the impact at θ- with θ' = 1 (3.27).
        let (q_minus, lambda_minus) = points[k];
        let unit = model.impact(&State::new(q_minus, lambda_minus));
        let delta = conjugate_momentum(model, &unit.post)
            / conjugate_momentum(model, &State::new(q_minus, lambda_minus));
        let delta_sq = delta * delta;
        if !(delta_sq.is_finite() && delta_sq < 1.0 - 1e-6) {
            return None;
        }
        let v_minus = v[k];
        let v_max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let zeta_star = -v_minus / (1.0 - delta_sq);
        let limits = self.limits();
        let mut ineq: Vec<(Constraint, f64)> = Vec::with_capacity(16 * (k + 1));
        let mut cost_rate = Vec::with_capacity(k + 1);
        let mut time_rate = Vec::with_capacity(k + 1);
        let mut peak = [0.0f64; 4];
        let (mut max_ratio, mut min_fn, mut min_hip) = (0.0f64, f64::INFINITY, f64::INFINITY);
        let mut max_lean = 0.0f64;
        let swing = model.geometry.weights(Point::SwingFoot);
        let hip = model.geometry.weights(Point::Hip);
        for (j, (q, lambda)) in points.iter().enumerate() {
            // Off the feasible set ζ may dip below zero; a floor keeps the evaluation defined
            // there while the existence row reports the true margin.
            let zeta = (delta_sq * zeta_star - v[j]).max(1.0);
            let i_theta = inertia[j].0;
            ineq.push((Constraint::VirtualInertia, MIN_INERTIA - i_theta));
            let sigma = (2.0 * zeta).sqrt();
            let theta_dot = sigma / i_theta.max(MIN_INERTIA);
            let x = State::new(*q, lambda * theta_dot);
            let u = OutputDynamics::new(model, gait, &x).u_star();
            if !u.iter().all(|v| v.is_finite()) {
                return None;
            }
            let f = model.ground_reaction(&x, &u, None);
            for i in 0..4 {
                ineq.push((Constraint::TorqueLimit, (u[i] - limits[i]) / limits[i]));
                ineq.push((Constraint::TorqueLimit, (-u[i] - limits[i]) / limits[i]));
                peak[i] = peak[i].max(u[i].abs());
            }
            ineq.push((
                Constraint::FrictionCone,
                (f.tangential - spec.mu * f.normal) / mg,
            ));
            ineq.push((
                Constraint::FrictionCone,
                (-f.tangential - spec.mu * f.normal) / mg,
            ));
            ineq.push((
                Constraint::NormalForce,
                (spec.min_normal_force - f.normal) / mg,
            ));
            ineq.push((Constraint::Hyperextension, q[2]));
            ineq.push((Constraint::Hyperextension, q[3]));
            if let Some(lean) = spec.max_torso_lean {
                ineq.push((Constraint::TorsoLean, q[4].abs() - lean));
            }
            let pose = &poses[j];
            let hip_y = pose.position(&hip).y;
            ineq.push((Constraint::HipHeight, spec.min_hip_height - hip_y));
            if j > 0 && j < k {
                let s = j as f64 / k as f64;
                let clearance = spec.swing_clearance * 4.0 * s * (1.0 - s);
                ineq.push((
                    Constraint::SwingFootHeight,
                    clearance - pose.position(&swing).y,
                ));
            }
            max_ratio = max_ratio.max(f.friction_ratio());
            max_lean = max_lean.max(q[4].abs());
            min_fn = min_fn.min(f.normal);
            min_hip = min_hip.min(hip_y);
            let dt_dtheta = i_theta.max(MIN_INERTIA) / sigma;
            time_rate.push(dt_dtheta);
            cost_rate.push(u.norm_squared() * dt_dtheta);
        }
        let trapezoid = |f: &[f64]| h * (f.iter().sum::<f64>() - 0.5 * (f[0] + f[k]));
        let step_time = trapezoid(&time_rate);
        let step = poses[k].position(&swing);
        let cost = trapezoid(&cost_rate) / step.x.max(0.05);
        // The impact on the orbit: θ'- = σ* / I(θ-).
        let sigma_star = (2.0 * zeta_star.max(0.5)).sqrt();
        let pre = State::new(
            q_minus,
            lambda_minus * (sigma_star / inertia[k].0.max(MIN_INERTIA)),
        );
        let impact = model.impact(&pre);
        ineq.push((
            Constraint::GroundSeparation,
            SEPARATION_MARGIN - impact.old_stance_foot_velocity.y,
        ));
        ineq.push((
            Constraint::ImpactImpulse,
            -impact.impulse.normal / IMPULSE_UNIT,
        ));
        let (ft, fnn) = (impact.impulse.tangential, impact.impulse.normal);
        ineq.push((
            Constraint::ImpactFriction,
            (ft - spec.mu * fnn) / IMPULSE_UNIT,
        ));
        ineq.push((
            Constraint::ImpactFriction,
            (-ft - spec.mu * fnn) / IMPULSE_UNIT,
        ));
        ineq.push((
            Constraint::Existence,
            (v_max + EXISTENCE_MARGIN - delta_sq * zeta_star) / ZETA_UNIT,
        ));
        ineq.push((Constraint::Stability, delta_sq - (1.0 - STABILITY_MARGIN)));
        ineq.push((Constraint::Stability, STABILITY_MARGIN - delta_sq));
        let mut eq = vec![(Constraint::SwingFootOnGround, step.y)];
        match spec.step_length {
            Some(l) => eq.push((Constraint::StepLength, step.x - l)),
            None => ineq.push((Constraint::MinimumStep, 0.1 - step.x)),
        }
        eq.push((Constraint::WalkingRate, step.x / step_time - spec.speed));
        let sigma_given = conjugate_momentum(model, &gait.x_minus);
        eq.push((
            Constraint::FixedPoint,
            (sigma_given - sigma_star) / SIGMA_UNIT,
        ));
        let orbit = Orbit {
            gait: gait.clone(),
            cost,
            delta_zero_sq: delta_sq,
            zeta_star,
            v_zero_minus: v_minus,
            v_zero_max: v_max,
            step_length: step.x,
            step_time,
            speed: step.x / step_time,
            peak_torque: peak,
            max_friction_ratio: max_ratio,
            min_normal_force: min_fn,
            min_hip_height: min_hip,
            max_torso_lean: max_lean,
        };
        Some(Sampled { orbit, eq, ineq })
    }

    fn evaluate_gait(&self, gait: &Gait) -> Option<Sampled> {
        self.sample(gait, self.spec.samples)
    }
}

impl Problem for Design {
    fn evaluate(&self, z: &DVector<f64>) -> Option<Evaluation> {
        let gait = gait_of(&self.model, z, "candidate")?;
        let s = self.evaluate_gait(&gait)?;
        Some(Evaluation {
            cost: s.orbit.cost / COST_UNIT,
            eq: DVector::from_iterator(s.eq.len(), s.eq.iter().map(|c| c.1)),
            ineq: DVector::from_iterator(s.ineq.len(), s.ineq.iter().map(|c| c.1)),
        })
    }
}

/// How a design ended.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOutcome {
    /// The gait at the last iterate, with its fixed point refined on a fine phase grid.
    pub orbit: Orbit,
    pub status: Status,
    pub iterations: usize,
    pub evaluations: usize,
    /// Largest scaled constraint violation, and the worst constraint's description.
    pub violation: f64,
    pub worst: Option<Constraint>,
    /// Phase intervals of the final solve (twice the specification's after a refinement).
    pub samples: usize,
}

impl DesignOutcome {
    pub fn converged(&self) -> bool {
        self.status == Status::Converged
    }
}

impl Design {
    /// Runs the SQP from `z0` (e.g. [`thesis_guess`] or [`variables_of`] a gait).
    pub fn solve(
        &self,
        z0: &DVector<f64>,
        settings: &SqpSettings,
        progress: &mut dyn FnMut(&nlp::Progress),
    ) -> Result<DesignOutcome, DesignError> {
        if gait_of(&self.model, z0, "start").is_none_or(|g| self.evaluate_gait(&g).is_none()) {
            return Err(DesignError::Start(
                "its zero dynamics are undefined (no stable impact map or a singular decoupling matrix)"
                    .into(),
            ));
        }
        let sol = nlp::minimize(self, z0, settings, progress)
            .map_err(|e| DesignError::Start(e.to_string()))?;
        let gait = gait_of(&self.model, &sol.z, "designed").expect("the iterate is defined");
        let sampled = self.evaluate_gait(&gait).expect("the iterate is defined");
        let worst = sol.evaluation.worst().map(|(is_eq, i)| {
            if is_eq {
                sampled.eq[i].0
            } else {
                sampled.ineq[i].0
            }
        });
        let mut orbit = sampled.orbit;
        orbit.gait = self.on_fine_orbit(&orbit.gait);
        Ok(DesignOutcome {
            violation: sol.evaluation.violation(),
            worst,
            orbit,
            status: sol.status,
            iterations: sol.iterations,
            evaluations: sol.evaluations,
            samples: self.spec.samples,
        })
    }

    /// [`Design::solve`], then, if it converged, the same problem on twice as many phase
    /// samples (at most 400) from its solution: a continuation that tightens the constraints
    /// between the coarse samples for a few more iterations (0.8 m/s: 5 iterations, +0.65 s;
    /// the violation on 400 samples falls from 1.5e-4 to 3.6e-5). `progress` gets the number
    /// of samples of the stage. If the refinement does not converge, the coarse design stands.
    pub fn solve_refined(
        &self,
        z0: &DVector<f64>,
        settings: &SqpSettings,
        progress: &mut dyn FnMut(usize, &nlp::Progress),
    ) -> Result<DesignOutcome, DesignError> {
        let coarse = self.solve(z0, settings, &mut |p| progress(self.spec.samples, p))?;
        let samples = (2 * self.spec.samples).min(400);
        if !coarse.converged() || samples == self.spec.samples {
            return Ok(coarse);
        }
        let fine = Design {
            model: self.model.clone(),
            spec: DesignSpec {
                samples,
                ..self.spec.clone()
            },
        };
        let z = variables_of(&coarse.orbit.gait);
        let refined = fine.solve(&z, settings, &mut |p| progress(samples, p))?;
        if !refined.converged() {
            return Ok(coarse);
        }
        Ok(DesignOutcome {
            iterations: coarse.iterations + refined.iterations,
            evaluations: coarse.evaluations + refined.evaluations,
            ..refined
        })
    }

    /// Puts `x-` on the periodic orbit of the finely sampled zero dynamics (2001 phases), so
    /// the fixed point a gait file carries does not depend on the design grid.
    fn on_fine_orbit(&self, gait: &Gait) -> Gait {
        let zd = ZeroDynamics::new(&self.model, gait, 2001);
        let mut g = gait.clone();
        if zd.zeta_star.is_finite() && zd.zeta_star > 0.0 {
            let (_, lambda) = on_manifold(gait, gait.theta_minus);
            let unit = conjugate_momentum(&self.model, &State::new(gait.x_minus.q, lambda));
            g.x_minus.dq = lambda * ((2.0 * zd.zeta_star).sqrt() / unit);
        }
        g
    }

    /// The statistics of any gait (e.g. the thesis' rounded Table 3.1), evaluated on a fine
    /// grid of `samples` phases with this design's limits.
    pub fn statistics(&self, gait: &Gait, samples: usize) -> Option<Orbit> {
        self.sample(gait, samples).map(|s| s.orbit)
    }

    /// The statistics of `gait` on `samples` phases and its largest scaled constraint
    /// violation there (e.g. between the samples a design was made on).
    pub fn assess(&self, gait: &Gait, samples: usize) -> Option<(Orbit, f64)> {
        let s = self.sample(gait, samples)?;
        let e = s.eq.iter().map(|c| c.1.abs());
        let violation = s.ineq.iter().map(|c| c.1).chain(e).fold(0.0, f64::max);
        Some((s.orbit, violation))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The HZD conditions hold by construction: the outputs and their rates vanish after the
    /// impact of any point of S ∩ Z (3.38, 3.43).
    #[test]
    fn completed_gaits_have_invariant_impacts() {
        let m = Model::rabbit();
        let z = thesis_guess(&m, 0.4).unwrap();
        let g = gait_of(&m, &z, "guess").unwrap();
        let post = m.impact(&g.x_minus).post;
        let out = crate::gait::hzd::Outputs::new(&g, &post);
        assert!(out.y.norm() < 1e-12, "y+ = {}", out.y);
        assert!(out.dy.norm() < 1e-12, "y'+ = {}", out.dy);
        assert!((out.s).abs() < 1e-12);
    }

    /// The thesis' initial posture (3.67): the swing foot at (0.4, 0).
    #[test]
    fn thesis_guess_reproduces_the_printed_hip_angles() {
        let m = Model::rabbit();
        let z = thesis_guess(&m, 0.4).unwrap();
        assert!(
            (z[layout(0, 6)] - 3.0196).abs() < 1e-4,
            "{}",
            z[layout(0, 6)]
        );
        assert!(
            (z[layout(1, 6)] - 3.5254).abs() < 1e-4,
            "{}",
            z[layout(1, 6)]
        );
    }

    /// The design grid's zero dynamics agree with the fine ones of `ZeroDynamics`.
    #[test]
    fn sampled_zero_dynamics_match_the_fine_grid() {
        let m = Model::rabbit();
        let d = Design::new(m.clone(), DesignSpec::default()).unwrap();
        let g = Gait::thesis();
        let o = d.statistics(&g, 40).unwrap();
        let zd = ZeroDynamics::new(&m, &g, 2001);
        assert!((o.delta_zero_sq - zd.delta_zero_sq).abs() < 1e-12);
        assert!((o.v_zero_minus - zd.v_zero_minus).abs() < 1e-3 * zd.v_zero_minus.abs());
        let t = zd.step_time_s.unwrap();
        assert!((o.step_time - t).abs() < 1e-3 * t, "{} vs {t}", o.step_time);
    }
}
