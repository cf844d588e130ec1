//! The flight-phase plan and controller of book §9.5.3: the body coordinates follow a
//! degree-4 polynomial in `τ` from the take-off to the landing configuration (9.53)–(9.55),
//! its free coefficient `a5` solved at every take-off so that the torso lands at its angle
//! (9.56)–(9.57): the landing configuration is deadbeat and the stride map one-dimensional.
//!
//! **The polynomial (9.54).** `fcn(τ) = a1 h00 + a2 h10 + a3 h01 + a4 h11 + a5 τ²(1 − τ)²`
//! with the cubic Hermite basis `h..(τ)`: a polynomial of degree four with four end
//! conditions per joint has exactly one coefficient left, `a5 ∈ ℝ⁴` (the book's count).
//! The book writes `a2`, `a4` as time derivatives; as slopes in τ they are multiplied by the
//! flight time `t_f` (SEED-ROBOTS A4.6, compare (9.73)): `a2 = q_b'(take-off) t_f`,
//! `a4 = q_b'(landing) t_f`.
//!
//! **Boundary conditions (9.49)–(9.52).** The landing configuration is the gait's, `q0^{f−}
//! = R⁻¹ q0^{s+}`, which fixes the height of the centre of mass at landing and so the flight
//! time `t_f` of the ballistic centre of mass (C.58). The landing velocity is chosen so that
//! the impact puts the robot on the stance zero-dynamics manifold: after the impact
//! `q'+ = λ(θ+) θ'+` with `θ'+` from the angular momentum about the landing point, which the
//! impact conserves (3.114): `σ+ = σ_cm + m r × v_cm` (the book's δ, (9.32)); before it,
//! from (3.98) solved backwards (9.51), `q'− = A⁻¹ [(A + m f2'ᵀ f2') q'+ − m f2'ᵀ v_cm−]`.
//!
//! **The torso (9.56)–(9.57).** `q5` is not actuated: it follows the flight zero dynamics
//! (9.19), `q5' = (σ_cm − Σ_i A_5i q_i')/A_55`, integrated over `τ` (Gauss–Legendre). The
//! landing error in `q5` is one equation in four unknowns; Gauss–Newton steps of least norm
//! from the orbit's `a5*` solve it (the book minimises `‖a5 − a5*‖`; least-norm steps
//! reach a solution near that minimiser, SEED-ROBOTS A4.7).

use crate::gait::Gait;
use crate::gait::hzd::on_manifold;
use nalgebra::{SMatrix, SVector};
use walker_physics::kinematics::{Pose, cross};
use walker_physics::running::flight::FlightState;
use walker_physics::state::relabel;
use walker_physics::{Config, Model, Rates, Torques, Vec2};

/// A vector over the four body coordinates `q_b = (q1..q4)`.
pub type Body = SVector<f64, 4>;

/// The Gauss–Legendre nodes and weights on [0, 1] per interval, three points.
const GAUSS: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];
/// How far past τ = 1 a late landing follows the flight polynomial on.
const TAU_HOLD: f64 = 1.25;
/// Intervals of the torso integral over τ.
const INTERVALS: usize = 8;
/// The longest Gauss–Newton step in `a5`, rad, and how far `a5` may go from the orbit's
/// `a5*` (a bump of `(a5 − a5*) / 16` in each joint mid-flight): beyond 2 rad the curvature
/// of the bump, `12 (a5 − a5*) / t_f²`, asks for hundreds of N m in a 0.13 s flight, and the
/// first torques of a flight may push the take-off leg back into the ground.
const MAX_A5_STEP: f64 = 1.0;
pub const MAX_A5_CHANGE: f64 = 2.0;

/// The degree-4 polynomial of (9.54) for one flight, all four joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightPolynomial {
    pub a1: Body,
    pub a2: Body,
    pub a3: Body,
    pub a4: Body,
    pub a5: Body,
}

impl FlightPolynomial {
    /// `fcn(τ)` and its first two τ-derivatives.
    pub fn eval(&self, tau: f64) -> (Body, Body, Body) {
        let t = tau;
        let (t2, t3) = (t * t, t * t * t);
        let h00 = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            6.0 * t2 - 6.0 * t,
            12.0 * t - 6.0,
        );
        let h10 = (t3 - 2.0 * t2 + t, 3.0 * t2 - 4.0 * t + 1.0, 6.0 * t - 4.0);
        let h01 = (-2.0 * t3 + 3.0 * t2, -6.0 * t2 + 6.0 * t, -12.0 * t + 6.0);
        let h11 = (t3 - t2, 3.0 * t2 - 2.0 * t, 6.0 * t - 2.0);
        let b = bump(t);
        let part = |k: usize| {
            let pick = |h: (f64, f64, f64)| [h.0, h.1, h.2][k];
            self.a1 * pick(h00)
                + self.a2 * pick(h10)
                + self.a3 * pick(h01)
                + self.a4 * pick(h11)
                + self.a5 * [b.0, b.1, b.2][k]
        };
        (part(0), part(1), part(2))
    }
}

/// `τ²(1 − τ)²` and its derivatives: the shape `a5` scales.
fn bump(t: f64) -> (f64, f64, f64) {
    let v = t * t * (1.0 - t) * (1.0 - t);
    let d1 = 2.0 * t * (1.0 - t) * (1.0 - 2.0 * t);
    let d2 = 2.0 - 12.0 * t + 12.0 * t * t;
    (v, d1, d2)
}

/// Why a take-off has no flight to land from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlightError {
    /// The centre of mass never comes down to the landing height (it is too low and falling).
    NoLanding,
    /// The centre of mass does not move forward: the phase τ of (9.53) is undefined.
    NotForward,
    /// No `a5` brings the torso to its landing angle (the Newton iteration failed).
    NoTorsoSolution,
}

/// What the gait fixes about every flight: the landing configuration and the stance
/// manifold's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingTarget {
    /// `q0^{f−} = R⁻¹ q0^{s+}`: the configuration at landing, flight labels.
    pub q: Config,
    /// `q0^{s+}`, stance labels.
    pub q_stance: Config,
    /// `λ(θ+) = dq/dθ` at `q0^{s+}`, stance labels.
    pub lambda: Rates,
    /// `(D λ)_5` at `q0^{s+}`: the angular momentum about the stance point per unit θ'.
    pub momentum_per_rate: f64,
    /// The centre of mass seen from the landing point, `(x_cm^{s+}, y_cm^{s+})`.
    pub com: Vec2,
}

impl LandingTarget {
    pub fn of(model: &Model, gait: &Gait) -> LandingTarget {
        let (q_stance, lambda) = on_manifold(gait, gait.theta_plus);
        let com = Pose::new(&q_stance).position(model.first_moments()) / model.total_mass();
        LandingTarget {
            q: relabel(&q_stance),
            q_stance,
            lambda,
            momentum_per_rate: (model.mass_matrix(&q_stance) * lambda)[4],
            com,
        }
    }
}

/// One flight, planned at take-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightPlan {
    /// The state at take-off.
    pub take_off: FlightState,
    /// s, the ballistic flight time to the landing height (C.58).
    pub flight_time: f64,
    /// `σ_cm`, conserved.
    pub sigma_cm: f64,
    /// The centre of mass's velocity at landing.
    pub landing_velocity: Vec2,
    /// The angular momentum about the landing point after the impact, `δ(σ−)` (9.32).
    pub sigma_plus: f64,
    /// The body rates the landing needs (9.51), flight labels (all five).
    pub landing_rates: Rates,
    pub polynomial: FlightPolynomial,
    /// The torso angle at landing the plan reaches, and the gait's.
    pub q5_landing: f64,
    pub q5_target: f64,
}

impl FlightPlan {
    /// Plans the flight from `take_off` to the gait's landing (module docs), `a5` solved
    /// from `a5_star`.
    pub fn new(
        model: &Model,
        target: &LandingTarget,
        take_off: &FlightState,
        a5_star: &Body,
    ) -> Result<FlightPlan, FlightError> {
        let mut plan = FlightPlan::unsolved(model, target, take_off, a5_star)?;
        plan.solve_torso(model)?;
        Ok(plan)
    }

    /// The plan with `a5 = a5_star`, the torso's landing not yet solved for.
    pub fn unsolved(
        model: &Model,
        target: &LandingTarget,
        take_off: &FlightState,
        a5_star: &Body,
    ) -> Result<FlightPlan, FlightError> {
        let g = model.params.gravity;
        let m = model.total_mass();
        let (y0, v0) = (take_off.com.y, take_off.com_velocity);
        if v0.x <= 1e-3 {
            return Err(FlightError::NotForward);
        }
        // (C.58): y0 + vy t - g t²/2 = y_cm^{s+}, the later root.
        let disc = v0.y * v0.y + 2.0 * g * (y0 - target.com.y);
        if disc.is_nan() || disc < 0.0 {
            return Err(FlightError::NoLanding);
        }
        let flight_time = (v0.y + disc.sqrt()) / g;
        if flight_time.is_nan() || flight_time <= 1e-4 {
            return Err(FlightError::NoLanding);
        }
        let landing_velocity = Vec2::new(v0.x, v0.y - g * flight_time);
        let sigma_cm = model.centroidal_momentum(take_off);
        // (3.114): conserved about the landing point through the impact.
        let sigma_plus = sigma_cm + m * cross(&target.com, &landing_velocity);
        let post = relabel(&(target.lambda * (sigma_plus / target.momentum_per_rate)));
        // (9.51): the rates before the impact that give `post` after it.
        let a = model.flight_mass_matrix(&target.q);
        let pose = Pose::new(&target.q);
        let f2 = pose.jacobian(&(model.first_moments() / m - model.geometry.swing_foot));
        let rhs = (a + f2.transpose() * f2 * m) * post - f2.transpose() * landing_velocity * m;
        let landing_rates = a
            .cholesky()
            .map(|c| c.solve(&rhs))
            .ok_or(FlightError::NoLanding)?;
        let body = |v: &Rates| Body::new(v[0], v[1], v[2], v[3]);
        let polynomial = FlightPolynomial {
            a1: body(&take_off.q),
            a2: body(&take_off.dq) * flight_time,
            a3: body(&target.q),
            a4: body(&landing_rates) * flight_time,
            a5: *a5_star,
        };
        let q5_target = target.q[4];
        Ok(FlightPlan {
            take_off: *take_off,
            flight_time,
            sigma_cm,
            landing_velocity,
            sigma_plus,
            landing_rates,
            polynomial,
            q5_landing: f64::NAN,
            q5_target,
        })
    }

    /// Solves (9.57) for `a5` by Gauss–Newton steps of least norm, each at most
    /// [`MAX_A5_STEP`] rad long (the landing error's slope in `a5` is small: the limbs turn
    /// the torso slowly, so a torso error of a few degrees takes radians of `a5`).
    fn solve_torso(&mut self, model: &Model) -> Result<(), FlightError> {
        let plan = self;
        let q5_target = plan.q5_target;
        let a5_star = plan.polynomial.a5;
        for _ in 0..12 {
            let r = plan.torso_at_landing(model) - q5_target;
            if !r.is_finite() {
                return Err(FlightError::NoTorsoSolution);
            }
            if r.abs() < 1e-11 {
                break;
            }
            let h = 1e-6;
            let mut jac = Body::zeros();
            for j in 0..4 {
                let mut p = *plan;
                p.polynomial.a5[j] += h;
                jac[j] = (p.torso_at_landing(model) - q5_target - r) / h;
            }
            let n2 = jac.norm_squared();
            if n2.is_nan() || n2 <= 1e-14 {
                return Err(FlightError::NoTorsoSolution);
            }
            let mut step = jac * (r / n2);
            if step.norm() > MAX_A5_STEP {
                step *= MAX_A5_STEP / step.norm();
            }
            plan.polynomial.a5 -= step;
            if (plan.polynomial.a5 - a5_star).norm() > MAX_A5_CHANGE {
                return Err(FlightError::NoTorsoSolution);
            }
        }
        plan.q5_landing = plan.torso_at_landing(model);
        let miss = (plan.q5_landing - q5_target).abs();
        if miss.is_nan() || miss >= 1e-8 {
            return Err(FlightError::NoTorsoSolution);
        }
        Ok(())
    }

    /// `dq5/dτ` of the flight zero dynamics (9.19) at `τ`, with the body on the polynomial.
    fn torso_slope(&self, model: &Model, tau: f64) -> f64 {
        let (qb, dqb, _) = self.polynomial.eval(tau);
        let q = Config::new(qb[0], qb[1], qb[2], qb[3], 0.0);
        let a = model.flight_mass_matrix(&q);
        let coupling: f64 = (0..4).map(|i| a[(4, i)] * dqb[i]).sum();
        (self.sigma_cm * self.flight_time - coupling) / a[(4, 4)]
    }

    /// `q5` at `τ`, integrating (9.19) from the take-off (Gauss–Legendre, [`INTERVALS`]).
    pub fn torso_at(&self, model: &Model, tau: f64) -> f64 {
        let n = INTERVALS;
        let step = tau / n as f64;
        let mut q5 = self.take_off.q[4];
        for k in 0..n {
            for (node, weight) in GAUSS {
                q5 += step * weight * self.torso_slope(model, (k as f64 + node) * step);
            }
        }
        q5
    }

    fn torso_at_landing(&self, model: &Model) -> f64 {
        self.torso_at(model, 1.0)
    }

    /// The phase of (9.53), `τ = (x_cm − x_cm^{f+}) / (t_f ẋ_cm^{f+})`, and its rate.
    pub fn phase(&self, x: &FlightState) -> (f64, f64) {
        let scale = self.flight_time * self.take_off.com_velocity.x;
        (
            (x.com.x - self.take_off.com.x) / scale,
            x.com_velocity.x / scale,
        )
    }

    /// The planned state at `τ`: the body on the polynomial, the torso on the zero dynamics,
    /// the centre of mass ballistic (flight labels).
    pub fn reference(&self, model: &Model, tau: f64) -> FlightState {
        let (qb, dqb, _) = self.polynomial.eval(tau);
        let rate = 1.0 / self.flight_time;
        let q5 = self.torso_at(model, tau);
        let dq5 = self.torso_slope(model, tau) * rate;
        let t = tau * self.flight_time;
        let g = model.params.gravity;
        let v0 = self.take_off.com_velocity;
        FlightState {
            q: Config::new(qb[0], qb[1], qb[2], qb[3], q5),
            dq: Rates::new(
                dqb[0] * rate,
                dqb[1] * rate,
                dqb[2] * rate,
                dqb[3] * rate,
                dq5,
            ),
            com: self.take_off.com + v0 * t + Vec2::new(0.0, -0.5 * g * t * t),
            com_velocity: Vec2::new(v0.x, v0.y - g * t),
        }
    }
}

/// The flight controller (9.20): computed torque on `y_f = q_b − fcn(τ)` with PD gains,
/// `y_f'' + Kd y_f' + Kp y_f = 0`. The torques are held over a control period; the
/// feed-forward curvature is taken `lead` seconds ahead (half the period), at the middle
/// of the hold, which makes the hold's tracking error second order in the period (a flight
/// is 0.1 s long and its accelerations change fast: at 1 kHz the plain law misses the
/// landing configuration by 0.03 rad, this one by a few milliradians).
pub fn flight_torques(
    model: &Model,
    plan: &FlightPlan,
    x: &FlightState,
    gains: (&Body, &Body),
    lead: f64,
) -> Torques {
    let (kp, kd) = gains;
    let (tau, rate) = plan.phase(x);
    // Past the planned landing (a late touchdown) the polynomial is followed on, smoothly:
    // a reference that stopped at τ = 1 would make the last torques, and so the landing,
    // jump with the speed of the flight. Beyond `TAU_HOLD` it is held.
    let hold = |t: f64| t.clamp(0.0, TAU_HOLD);
    let moving = |t: f64| (0.0..=TAU_HOLD).contains(&t);
    let (want, slope, _) = plan.polynomial.eval(hold(tau));
    let ahead = tau + rate * lead;
    let (_, _, curve) = plan.polynomial.eval(hold(ahead));
    let slope = if moving(tau) { slope } else { Body::zeros() };
    let curve = if moving(ahead) { curve } else { Body::zeros() };
    let body = |v: &Rates| Body::new(v[0], v[1], v[2], v[3]);
    let y = body(&x.q) - want;
    let dy = body(&x.dq) - slope * rate;
    let v = curve * rate * rate - kd.component_mul(&dy) - kp.component_mul(&y);
    let flight = model.flight(x);
    let free = flight.acceleration(&(-flight.terms.friction));
    let response: SMatrix<f64, 5, 4> = flight.input_response();
    let rb: SMatrix<f64, 4, 4> = response.fixed_rows::<4>(0).into_owned();
    rb.lu()
        .solve(&(v - body(&free)))
        .unwrap_or(Torques::repeat(f64::NAN))
}

#[cfg(test)]
mod tests {
    use super::*;
    use walker_physics::State;
    use walker_physics::integrate::rk4_step;
    use walker_physics::running::flight::FlightVector;

    /// A flight state: the thesis gait's end of step, the centre of mass thrown forward and
    /// up (the landing is the thesis gait's start of step).
    fn take_off(model: &Model) -> (LandingTarget, FlightState) {
        let gait = Gait::thesis();
        let (q, lambda) = on_manifold(&gait, gait.theta_minus);
        let mut x = FlightState::from_stance(model, &State::new(q, lambda * 1.4), Vec2::zeros());
        x.com_velocity = Vec2::new(1.3, 0.5);
        let target = LandingTarget::of(model, &gait);
        // Turn the torso at take-off so that a flight with a5 = 0 lands it 0.2 mrad off: the
        // limbs' authority over the torso is small (about 1e-3 rad per rad of a5).
        let free = FlightPlan::unsolved(model, &target, &x, &Body::zeros()).unwrap();
        x.q[4] -= free.torso_at(model, 1.0) - target.q[4] - 2e-4;
        (target, x)
    }

    /// The plan lands in the gait's landing configuration with the rates (9.51) asks for,
    /// and its impact puts the robot on the stance manifold (9.46)–(9.47): configuration
    /// `q0^{s+}`, rates along `λ(θ+)`, with the momentum δ of (3.114).
    #[test]
    fn a_planned_flight_lands_on_the_stance_manifold() {
        let model = Model::rabbit();
        let (target, x0) = take_off(&model);
        let plan = FlightPlan::new(&model, &target, &x0, &Body::zeros()).unwrap();
        assert!(plan.flight_time > 0.05, "{}", plan.flight_time);
        let end = plan.reference(&model, 1.0);
        assert!(
            (end.q - target.q).norm() < 1e-9,
            "{} vs {}",
            end.q,
            target.q
        );
        assert!(
            (end.dq - plan.landing_rates).norm() < 1e-8,
            "{} vs {}",
            end.dq,
            plan.landing_rates
        );
        // The landing foot is on the ground at τ = 1.
        assert!(
            end.leg_end_two(&model).y.abs() < 1e-12,
            "{}",
            end.leg_end_two(&model)
        );
        let landing = model.landing(&end);
        assert!((landing.post.q - target.q_stance).norm() < 1e-9);
        let on_z = target.lambda * (plan.sigma_plus / target.momentum_per_rate);
        assert!(
            (landing.post.dq - on_z).norm() < 1e-7,
            "{} vs {on_z}",
            landing.post.dq
        );
        // σ_cm of the reference is the take-off's all along.
        for tau in [0.0, 0.3, 0.8] {
            let s = model.centroidal_momentum(&plan.reference(&model, tau));
            assert!((s - plan.sigma_cm).abs() < 1e-9, "{s} vs {}", plan.sigma_cm);
        }
    }

    /// Tracked by the flight controller at 1 kHz (zero-order hold), the plant lands where
    /// the plan does.
    #[test]
    fn the_flight_controller_tracks_the_plan_to_the_landing() {
        let model = Model::rabbit();
        let (target, x0) = take_off(&model);
        let plan = FlightPlan::new(&model, &target, &x0, &Body::zeros()).unwrap();
        let gains = crate::controllers::ctpd::Gains::thesis();
        let mut v: FlightVector = x0.to_vector();
        let (dt, sub) = (1e-3, 10);
        let mut t = 0.0;
        while t < plan.flight_time - 1e-9 {
            let x = FlightState::from_vector(&v);
            let u = flight_torques(&model, &plan, &x, (&gains.kp, &gains.kd), dt / 2.0);
            let h = (plan.flight_time - t).min(dt) / sub as f64;
            for _ in 0..sub {
                v = rk4_step(
                    &mut |v: &FlightVector| model.flight_derivative(v, &u, None),
                    &v,
                    h,
                );
            }
            t += h * sub as f64;
        }
        let end = FlightState::from_vector(&v);
        // 1.5 mrad measured: the hold's error (0.03 rad without the half-period lead).
        assert!(
            (end.q - target.q).norm() < 3e-3,
            "{} vs {}",
            end.q,
            target.q
        );
        assert!(
            end.leg_end_two(&model).y.abs() < 1e-3,
            "{}",
            end.leg_end_two(&model)
        );
    }
}
