//! Computed torque with PD on the virtual-constraint outputs, thesis (3.70)–(3.72):
//! `u = (LgLfh)^-1 (v - Lf²h)`, `v = -Kd y' - Kp y`, optionally clamped to actuator limits.

use crate::gait::Gait;
use crate::gait::hzd::Outputs;
use nalgebra::{SMatrix, SVector};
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
    /// `D^-1` or the decoupling matrix: `y'' = v` and the unactuated row of the dynamics fix
    /// `q''` through one 5x5 solve, `[D_5; H] q'' = [-(C q' + G)_5; v + hd'' s'^2]`, and the
    /// actuated rows then give `u = (D q'' + C q' + G + F q')_{1..4}`. Algebraically identical
    /// to [`crate::gait::hzd::OutputDynamics::input_for`] wherever LgLfh is invertible (tested).
    pub fn unclamped(&self, x: &State) -> Torques {
        self.unclamped_at(&Pose::new(&x.q), x)
    }

    /// [`ComputedTorque::unclamped`] with the pose of `x.q` given.
    pub fn unclamped_at(&self, pose: &Pose, x: &State) -> Torques {
        let out = Outputs::new(&self.gait, x);
        let v = self.pd(&out);
        let t = self.model.absolute_terms_at(*pose, x);
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        m.set_row(0, &t.unactuated_mass_row().transpose());
        m.fixed_view_mut::<4, 5>(1, 0).copy_from(&out.h);
        let mut rhs = SVector::<f64, 5>::zeros();
        rhs[0] = -t.unactuated_bias();
        rhs.fixed_rows_mut::<4>(1).copy_from(&(v + out.curvature));
        match m.lu().solve(&rhs) {
            Some(ddq) => {
                let tau = t.generalized_force(&ddq) + t.friction;
                tau.fixed_rows::<4>(0).into_owned()
            }
            None => Torques::repeat(f64::NAN),
        }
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

    /// The 5x5 saddle-point form equals the textbook `(LgLfh)^-1 (v - Lf²h)` of (3.70).
    #[test]
    fn structured_solve_equals_decoupling_matrix_form() {
        let ct = ComputedTorque::new(Model::rabbit(), Gait::thesis(), Gains::thesis(), None);
        for x in [
            ct.model.impact(&ct.gait.x_minus).post,
            State::new(
                Config::new(3.3, 3.1, -0.4, -0.5, -0.05),
                Rates::new(-1.0, 2.0, 0.5, -3.0, -0.8),
            ),
        ] {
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
