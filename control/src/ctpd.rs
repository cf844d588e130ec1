//! Computed torque with PD on the virtual-constraint outputs, thesis (3.70)–(3.72):
//! `u = (LgLfh)^-1 (v - Lf²h)`, `v = -Kd y' - Kp y`, optionally clamped to actuator limits.

use crate::gait::Gait;
use crate::hzd::OutputDynamics;
use nalgebra::SVector;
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

    /// The unclamped law (3.70) at `x`.
    pub fn unclamped(&self, x: &State) -> Torques {
        let od = OutputDynamics::new(&self.model, &self.gait, x);
        let v = -self.gains.kd.component_mul(&od.dy) - self.gains.kp.component_mul(&od.y);
        od.input_for(&v)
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
    fn control(&mut self, _t: f64, x: &State) -> Torques {
        let u = self.unclamped(x);
        match &self.limits {
            Some(l) => saturate(&u, l),
            None => u,
        }
    }
}
