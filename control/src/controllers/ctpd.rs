//! Computed torque with PD on the virtual-constraint outputs, thesis (3.70)–(3.72):
//! `u = (LgLfh)^-1 (v - Lf²h)`, `v = -Kd y' - Kp y`, optionally clamped to actuator limits.

use crate::gait::Gait;
use crate::gait::hzd::Outputs;
use nalgebra::SVector;
use walker_physics::kinematics::Pose;
use walker_physics::{Controller, Model, State, Torques};

/// Actuator limits of thesis §3.7: hips ±75 N m, knees ±50 N m.
pub const THESIS_LIMITS: [f64; 4] = [75.0, 75.0, 50.0, 50.0];

/// PD gains on the four outputs (diagonal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    pub kp: SVector<f64, 4>,
    pub kd: SVector<f64, 4>,
}

impl Gains {
    /// Equal diagonal gains, e.g. the search's start `Kp = Kd = diag(20, 20, 20, 20)`.
    pub fn uniform(kp: f64, kd: f64) -> Gains {
        Gains {
            kp: SVector::<f64, 4>::repeat(kp),
            kd: SVector::<f64, 4>::repeat(kd),
        }
    }

    /// The result of the thesis' gain search (§3.6.1): `Kp = diag(60, 90, 90, 50)`,
    /// `Kd = diag(10, 20, 20, 10)`.
    pub fn thesis() -> Gains {
        Gains {
            kp: SVector::<f64, 4>::new(60.0, 90.0, 90.0, 50.0),
            kd: SVector::<f64, 4>::new(10.0, 20.0, 20.0, 10.0),
        }
    }
}

/// Computed torque + PD (`ctpd`), or its saturated variant (`ctpd-sat`) when `limits` is set.
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    /// The controller's own model of the walker (nominal even when the plant is not).
    pub model: Model,
    pub gait: Gait,
    pub gains: Gains,
    /// Symmetric torque limits per joint, if saturated.
    pub limits: Option<Torques>,
}

impl ComputedTorque {
    pub fn new(model: Model, gait: Gait, gains: Gains, limits: Option<Torques>) -> Self {
        ComputedTorque {
            model,
            gait,
            gains,
            limits,
        }
    }

    /// The PD law (3.72) on the outputs: `v = -Kd y' - Kp y`.
    pub fn pd(&self, out: &Outputs) -> SVector<f64, 4> {
        -self.gains.kd.component_mul(&out.dy) - self.gains.kp.component_mul(&out.y)
    }

    /// The unclamped law (3.70) at `x`, `u = (LgLfh)^-1 (v - Lf²h)`, computed without forming
    /// `D^-1` or the decoupling matrix. `y'' = v` fixes the actuated accelerations up to the
    /// phase's, `q''_a = w + g θ''` with `w = v + hd''(s) s'^2` and `g = hd'(s) / (θ- - θ+)`
    /// (the fifth column of H, since `c_5 = -1` in θ = c q, thesis 3.2). With `θ'' = c q''` and
    /// the unactuated row of the dynamics, `m q'' = -(C q' + G)_5 =: r`, that leaves two
    /// equations in θ'' and q5'':
    ///
    /// `(1 - c_a·g) θ'' + q5'' = c_a·w` and `(m_a·g) θ'' + m_5 q5'' = r - m_a·w`.
    ///
    /// The actuated rows then give `u = (D q'' + C q' + G + F q')_{1..4}`. Algebraically
    /// identical to [`crate::gait::hzd::OutputDynamics::input_for`] wherever LgLfh is
    /// invertible (tested), and a few times cheaper than the 5x5 LU it replaces on this
    /// per-tick path.
    pub fn unclamped(&self, x: &State) -> Torques {
        self.unclamped_at(&Pose::new(&x.q), x)
    }

    /// [`ComputedTorque::unclamped`] with the pose of `x.q` given.
    pub fn unclamped_at(&self, pose: &Pose, x: &State) -> Torques {
        let out = Outputs::new(&self.gait, x);
        let w = self.pd(&out) + out.curvature;
        let g: SVector<f64, 4> = out.h.fixed_view::<4, 1>(0, 4).into_owned();
        let t = self.model.absolute_terms_at(*pose, x);
        let m = t.unactuated_mass_row();
        let m_a = m.fixed_rows::<4>(0);
        let c_a = SVector::<f64, 4>::new(-1.0, 0.0, -0.5, 0.0);
        let (a11, b1) = (1.0 - c_a.dot(&g), c_a.dot(&w));
        let (a21, a22, b2) = (m_a.dot(&g), m[4], -t.unactuated_bias() - m_a.dot(&w));
        let det = a11 * a22 - a21;
        if det == 0.0 || !det.is_finite() {
            return Torques::repeat(f64::NAN);
        }
        let ddtheta = (b1 * a22 - b2) / det;
        let ddq5 = (a11 * b2 - a21 * b1) / det;
        let qa = w + g * ddtheta;
        let ddq = walker_physics::Rates::new(qa[0], qa[1], qa[2], qa[3], ddq5);
        let tau = t.generalized_force(&ddq) + t.friction;
        tau.fixed_rows::<4>(0).into_owned()
    }
}

/// Clamps each torque to `±limit`; a non-finite command becomes zero torque rather than
/// reaching the plant.
pub fn saturate(u: &Torques, limits: &Torques) -> Torques {
    Torques::from_fn(|i, _| {
        if u[i].is_finite() {
            u[i].clamp(-limits[i], limits[i])
        } else {
            0.0
        }
    })
}

impl crate::controllers::retarget::Retarget for ComputedTorque {
    fn set_alpha(&mut self, alpha: &crate::gait::bezier::Alpha) -> bool {
        self.gait.alpha = *alpha;
        true
    }
}

impl Controller for ComputedTorque {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.control_at(t, x, &Pose::new(&x.q))
    }

    fn control_at(&mut self, _t: f64, x: &State, pose: &Pose) -> Torques {
        let u = self.unclamped_at(pose, x);
        match &self.limits {
            Some(l) => saturate(&u, l),
            None => u,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::hzd::OutputDynamics;
    use walker_physics::{Config, Rates};

    /// The two-unknown form equals the textbook `(LgLfh)^-1 (v - Lf²h)` of (3.70), at the
    /// post-impact state, a state far off the gait, and 200 states spread around the gait.
    #[test]
    fn structured_solve_equals_decoupling_matrix_form() {
        let ct = ComputedTorque::new(Model::rabbit(), Gait::thesis(), Gains::thesis(), None);
        let post = ct.model.impact(&ct.gait.x_minus).post;
        let mut states = vec![
            post,
            State::new(
                Config::new(3.3, 3.1, -0.4, -0.5, -0.05),
                Rates::new(-1.0, 2.0, 0.5, -3.0, -0.8),
            ),
        ];
        for k in 0..200 {
            let f = |i: usize| ((k * 7 + i * 13) as f64).sin();
            let along = k as f64 / 200.0;
            let q = post.q * (1.0 - along) + ct.gait.x_minus.q * along;
            states.push(State::new(
                q + Config::from_fn(|i, _| 0.2 * f(i)),
                post.dq + Rates::from_fn(|i, _| 1.5 * f(i + 5)),
            ));
        }
        for x in states {
            let od = OutputDynamics::new(&ct.model, &ct.gait, &x);
            let reference = od.input_for(&ct.pd(&od.outputs));
            let fast = ct.unclamped(&x);
            assert!(
                (fast - reference).norm() < 1e-9 * reference.norm(),
                "{fast} vs {reference}"
            );
        }
    }

    #[test]
    fn saturation_clamps_and_zeroes_non_finite_commands() {
        let l = Torques::from(THESIS_LIMITS);
        let u = saturate(&Torques::new(100.0, -80.0, f64::NAN, 10.0), &l);
        assert_eq!(u, Torques::new(75.0, -75.0, 0.0, 10.0));
    }
}
