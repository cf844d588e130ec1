//! The flight phase (book 3.79–3.85): both leg ends in the air, seven degrees of freedom.
//!
//! **Coordinates.** `q_f = (q; p_cm)`: the five angles of the pinned model (leg end 1 is the
//! leg that took off, so the angles keep the labels of the stance that ended) and the world
//! position of the total centre of mass. The book writes `q_f = (q_b; q5; x_cm; y_cm)`
//! (3.79); ours orders the same numbers as the rest of the code does (`docs/model.md`).
//!
//! **Dynamics.** Every point is `p = p_cm + sum_j (w_j - mu_j / m) e(th_j)` (the weights of
//! [`crate::kinematics`] taken from the centre of mass), and since `sum_b m_b (w_bj - mu_j /
//! m) = 0` the kinetic energy splits: `K = 1/2 m |p_cm'|^2 + 1/2 th'^T A_th th'` with
//! `A_th,ij = (M_ij - mu_i mu_j / m) cos(th_i - th_j) + delta_ij I_i`. This is the stance
//! matrix with the mass moments about the centre of mass in place of those about the foot,
//! and the potential `m g y_cm` does not depend on the angles, so the mass matrix is
//! block-diagonal `D_f = blockdiag(A(q), m I_2)` (3.81) with `A = A_map^T A_th A_map`, and
//! - `p_cm'' = (0, -g) + f_ext / m` (3.104)–(3.105): the centre of mass is ballistic;
//! - `A q'' + C_A q' + F q' = B u + J_rel^T f_ext` with `C_A` the Christoffel form of `A`
//!   (as [`crate::dynamics`] builds it) and no gravity;
//! - the angular momentum about the centre of mass `σ_cm = 1^T A_th th'` has the rate
//!   `1^T` of the generalised force on the absolute angles, zero without external forces:
//!   the inputs and the joint friction are internal (book 9.18).

use crate::disturbance::External;
use crate::dynamics::{Model, Stance};
use crate::kinematics::{self, Pose, Weights};
use crate::state::{Config, Rates, State, Torques, Vec2};
use nalgebra::SVector;

/// The flight state `(q_f; q_f')` (book 3.84): the pinned model's angles and rates and the
/// centre of mass's world position and velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightState {
    pub q: Config,
    pub dq: Rates,
    /// m, world frame.
    pub com: Vec2,
    /// m/s.
    pub com_velocity: Vec2,
}

/// The flight state as one vector: `(q, p_cm, q', p_cm')`.
pub type FlightVector = SVector<f64, 14>;

/// The accelerations of the flight phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightAcceleration {
    pub ddq: Rates,
    pub com: Vec2,
}

impl FlightState {
    /// Take-off (book 3.102): positions and velocities are continuous, so the flight state is
    /// the stance state `x` with leg end 1 at `foot` (on the ground, at rest).
    pub fn from_stance(model: &Model, x: &State, foot: Vec2) -> FlightState {
        let pose = Pose::new(&x.q);
        let mu = model.first_moments() / model.total_mass();
        FlightState {
            q: x.q,
            dq: x.dq,
            com: foot + pose.position(&mu),
            com_velocity: pose.velocity(&mu, &x.dq),
        }
    }

    /// The angles and rates alone: the pinned model's state about leg end 1.
    pub fn pinned(&self) -> State {
        State::new(self.q, self.dq)
    }

    /// World position of the point with weights `w` (pinned-model weights from leg end 1).
    pub fn point(&self, model: &Model, w: &Weights) -> Vec2 {
        let pose = Pose::new(&self.q);
        self.com + pose.position(&(w - model.first_moments() / model.total_mass()))
    }

    /// World velocity of the point with weights `w`.
    pub fn point_velocity(&self, model: &Model, w: &Weights) -> Vec2 {
        let pose = Pose::new(&self.q);
        let rel = w - model.first_moments() / model.total_mass();
        self.com_velocity + pose.velocity(&rel, &self.dq)
    }

    /// Leg end 1 (the leg that took off), world frame.
    pub fn leg_end_one(&self, model: &Model) -> Vec2 {
        self.point(model, &Weights::zeros())
    }

    /// Leg end 2 (the leg that will land), world frame.
    pub fn leg_end_two(&self, model: &Model) -> Vec2 {
        self.point(model, &model.geometry.swing_foot)
    }

    pub fn to_vector(&self) -> FlightVector {
        let mut v = FlightVector::zeros();
        v.fixed_rows_mut::<5>(0).copy_from(&self.q);
        v.fixed_rows_mut::<2>(5).copy_from(&self.com);
        v.fixed_rows_mut::<5>(7).copy_from(&self.dq);
        v.fixed_rows_mut::<2>(12).copy_from(&self.com_velocity);
        v
    }

    pub fn from_vector(v: &FlightVector) -> FlightState {
        FlightState {
            q: v.fixed_rows::<5>(0).into_owned(),
            com: v.fixed_rows::<2>(5).into_owned(),
            dq: v.fixed_rows::<5>(7).into_owned(),
            com_velocity: v.fixed_rows::<2>(12).into_owned(),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }

    /// The acceleration of leg end 1 under the flight accelerations `acc`: `p1 = p_cm −
    /// sum (mu/m) e(th)`, so `p1'' = p_cm'' − (the momentum rate about leg end 1) / m`. At
    /// take-off the leg must leave the ground: `y1'' > 0` (book §3.5, HGR2).
    pub fn leg_end_one_acceleration(&self, model: &Model, acc: &FlightAcceleration) -> Vec2 {
        let pose = Pose::new(&self.q);
        acc.com - model.momentum_rate(&pose, &self.dq, &acc.ddq) / model.total_mass()
    }
}

impl Model {
    /// The angular part of the flight dynamics at `x`, factorised: `A_th` and `C_A th'` in
    /// absolute angles, no gravity (module docs).
    pub fn flight(&self, x: &FlightState) -> Stance {
        let pose = Pose::new(&x.q);
        let terms = self.absolute_terms_of(pose, &x.pinned(), self.centroidal_moments(), 0.0);
        Stance::from_terms(terms)
    }

    /// `A(q)` of (3.81): the mass matrix of the angles about the centre of mass.
    pub fn flight_mass_matrix(&self, q: &Config) -> crate::state::Mat5 {
        let x = FlightState {
            q: *q,
            dq: Rates::zeros(),
            com: Vec2::zeros(),
            com_velocity: Vec2::zeros(),
        };
        let a = self.angle_map();
        a.transpose() * self.flight(&x).terms.inertia * a
    }

    /// Flight forward dynamics (3.85) under torques `u` and external forces `ext`.
    pub fn flight_acceleration(
        &self,
        x: &FlightState,
        u: &Torques,
        ext: Option<&External>,
    ) -> FlightAcceleration {
        let forces = ext.map(|e| self.external_points(e));
        self.flight_acceleration_with(x, u, forces.as_ref().map_or(&[], |f| &f[..]))
    }

    /// [`Model::flight_acceleration`] with forces at any points, given by their pinned-model
    /// weights (from leg end 1).
    pub fn flight_acceleration_with(
        &self,
        x: &FlightState,
        u: &Torques,
        forces: &[(Weights, Vec2)],
    ) -> FlightAcceleration {
        let flight = self.flight(x);
        let m = self.total_mass();
        let mu = self.first_moments() / m;
        let relative: Vec<(Weights, Vec2)> = forces.iter().map(|(w, f)| (w - mu, *f)).collect();
        let force = self.absolute_force(&flight.terms, u, &relative);
        let total: Vec2 = forces.iter().map(|(_, f)| f).sum();
        FlightAcceleration {
            ddq: flight.accelerate_absolute(&force),
            com: Vec2::new(0.0, -self.params.gravity) + total / m,
        }
    }

    /// The right-hand side of the flight ODE as one vector (for the integrators).
    pub fn flight_derivative(
        &self,
        v: &FlightVector,
        u: &Torques,
        ext: Option<&External>,
    ) -> FlightVector {
        let x = FlightState::from_vector(v);
        let acc = self.flight_acceleration(&x, u, ext);
        let mut d = FlightVector::zeros();
        d.fixed_rows_mut::<5>(0).copy_from(&x.dq);
        d.fixed_rows_mut::<2>(5).copy_from(&x.com_velocity);
        d.fixed_rows_mut::<5>(7).copy_from(&acc.ddq);
        d.fixed_rows_mut::<2>(12).copy_from(&acc.com);
        d
    }

    /// `σ_cm`, the angular momentum about the centre of mass (counter-clockwise positive),
    /// `1^T A_th th'` (module docs); constant in flight without external forces (book 9.18).
    pub fn centroidal_momentum(&self, x: &FlightState) -> f64 {
        let flight = self.flight(x);
        let dth = kinematics::absolute_rates(&x.dq);
        (flight.terms.inertia * dth).sum()
    }

    /// Total mechanical energy in flight: `1/2 m |v_cm|^2 + 1/2 th'^T A_th th' + m g y_cm`.
    pub fn flight_energy(&self, x: &FlightState) -> f64 {
        let flight = self.flight(x);
        let dth = kinematics::absolute_rates(&x.dq);
        let m = self.total_mass();
        0.5 * m * x.com_velocity.norm_squared()
            + 0.5 * dth.dot(&(flight.terms.inertia * dth))
            + m * self.params.gravity * x.com.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;
    use crate::params::Params;

    fn take_off() -> (State, Vec2) {
        (
            State::new(
                Config::new(3.3, 2.9, -0.2, -0.5, 0.05),
                Rates::new(-1.2, 2.5, 0.4, -1.1, -0.3),
            ),
            Vec2::new(1.5, 0.0),
        )
    }

    fn fly(model: &Model, x0: FlightState, u: impl Fn(f64) -> Torques, t: f64) -> FlightState {
        let h = 1e-4;
        let n = (t / h).round() as usize;
        let mut v = x0.to_vector();
        for k in 0..n {
            let uk = u(k as f64 * h);
            v = rk4_step(
                &mut |v: &FlightVector| model.flight_derivative(v, &uk, None),
                &v,
                h,
            );
        }
        FlightState::from_vector(&v)
    }

    /// Book (3.104)–(3.105) and (9.18): whatever the motors do, the centre of mass flies a
    /// parabola and the angular momentum about it does not change.
    #[test]
    fn in_flight_the_centre_of_mass_is_ballistic_and_its_angular_momentum_constant() {
        let model = Model::rabbit();
        let (x, foot) = take_off();
        let x0 = FlightState::from_stance(&model, &x, foot);
        let sigma0 = model.centroidal_momentum(&x0);
        let u = |t: f64| Torques::new(40.0 * (9.0 * t).sin(), -30.0, 25.0 * t, -10.0 + 50.0 * t);
        let t = 0.12;
        let x1 = fly(&model, x0, u, t);
        let g = model.params.gravity;
        let ballistic = x0.com + x0.com_velocity * t + Vec2::new(0.0, -0.5 * g * t * t);
        assert!(
            (x1.com - ballistic).norm() < 1e-12,
            "{}",
            x1.com - ballistic
        );
        assert!((x1.com_velocity - x0.com_velocity - Vec2::new(0.0, -g * t)).norm() < 1e-12);
        let sigma1 = model.centroidal_momentum(&x1);
        assert!((sigma1 - sigma0).abs() < 1e-10, "{sigma0} -> {sigma1}");
        // The motors did move the limbs.
        assert!((x1.q - x0.q).norm() > 0.1);
    }

    /// Without inputs or joint friction the flight conserves its mechanical energy.
    #[test]
    fn an_unactuated_flight_without_friction_conserves_energy() {
        let mut p = Params::RABBIT;
        p.friction.hip = 0.0;
        p.friction.knee = 0.0;
        let model = Model::new(p).unwrap();
        let (x, foot) = take_off();
        let x0 = FlightState::from_stance(&model, &x, foot);
        let x1 = fly(&model, x0, |_| Torques::zeros(), 0.15);
        let (e0, e1) = (model.flight_energy(&x0), model.flight_energy(&x1));
        assert!((e1 - e0).abs() < 1e-9 * e0.abs(), "{e0} -> {e1}");
    }

    /// Stance is flight with the ground holding leg end 1: the flight dynamics with the
    /// stance's ground reaction (thesis 3.55) applied at leg end 1 give the pinned model's
    /// accelerations (verified against MuJoCo and Pinocchio), and leave leg end 1 at rest.
    #[test]
    fn flight_with_the_ground_reaction_at_the_foot_is_the_pinned_model() {
        let model = Model::rabbit();
        let (x, foot) = take_off();
        let u = Torques::new(20.0, -30.0, 15.0, -5.0);
        let ddq = model.forward_dynamics(&x, &u, None);
        let grf = model.ground_reaction(&x, &u, None).as_vector();
        let xf = FlightState::from_stance(&model, &x, foot);
        let acc = model.flight_acceleration_with(&xf, &u, &[(Weights::zeros(), grf)]);
        assert!((acc.ddq - ddq).norm() < 1e-10, "{} vs {}", acc.ddq, ddq);
        // Leg end 1's acceleration: p1 = p_cm - sum (mu/m) e(th): p1'' = p_cm'' - (momentum
        // rate about the foot) / m = 0.
        let pose = Pose::new(&x.q);
        let p1 = xf.leg_end_one_acceleration(&model, &acc);
        assert!(p1.norm() < 1e-10, "{p1}");
        // And its mass matrix is D - m J_cm^T J_cm (book 3.89).
        let mu = model.first_moments() / model.total_mass();
        let j = pose.jacobian(&mu);
        let a = model.flight_mass_matrix(&x.q);
        let d = model.mass_matrix(&x.q);
        assert!((d - (a + j.transpose() * j * model.total_mass())).norm() < 1e-10);
    }

    /// A force at the torso in flight moves the centre of mass by f / m and turns the body
    /// by its moment about the centre of mass.
    #[test]
    fn an_external_force_in_flight_acts_on_the_centre_of_mass_and_the_angular_momentum() {
        let model = Model::rabbit();
        let (x, foot) = take_off();
        let xf = FlightState::from_stance(&model, &x, foot);
        let f = Vec2::new(60.0, -20.0);
        let ext = External {
            torso: f,
            hip: Vec2::zeros(),
        };
        let u = Torques::new(5.0, 1.0, -3.0, 2.0);
        let acc = model.flight_acceleration(&xf, &u, Some(&ext));
        let m = model.total_mass();
        assert!((acc.com - (Vec2::new(0.0, -model.params.gravity) + f / m)).norm() < 1e-12);
        // dσ_cm/dt = (p_torso - p_cm) x f, by finite differences of one small step.
        let h = 1e-6;
        let mut v = xf.to_vector();
        v = rk4_step(
            &mut |v: &FlightVector| model.flight_derivative(v, &u, Some(&ext)),
            &v,
            h,
        );
        let rate = (model.centroidal_momentum(&FlightState::from_vector(&v))
            - model.centroidal_momentum(&xf))
            / h;
        let r = xf.point(&model, &model.geometry.com[4]) - xf.com;
        let moment = kinematics::cross(&r, &f);
        assert!(
            (rate - moment).abs() < 1e-4 * moment.abs().max(1.0),
            "{rate} vs {moment}"
        );
    }
}
