//! The controllers a user can pick by name (`--controller`, the window's selector).

use crate::ctpd::{ComputedTorque, Gains, THESIS_LIMITS};
use crate::gait::Gait;
use crate::mpc::{Mpc, MpcOptions, MpcSettings};
use walker_physics::{Controller, Model, Torques};

/// A selectable controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerInfo {
    pub name: &'static str,
    pub summary: &'static str,
}

/// Every controller, in the order the window lists them.
pub const CONTROLLERS: &[ControllerInfo] = &[
    ControllerInfo {
        name: "ctpd",
        summary: "computed torque + PD on the HZD outputs (thesis 3.70), unlimited torque",
    },
    ControllerInfo {
        name: "ctpd-sat",
        summary: "the same, clamped to hips ±75 N·m and knees ±50 N·m (thesis §3.7)",
    },
    ControllerInfo {
        name: "mpc",
        summary: "adaptive MPC on the sampled whole-body dynamics, N = 5, torque-limited QP (thesis ch. 4)",
    },
    ControllerInfo {
        name: "power",
        summary: "the same with the input weight scaled by the joint rates: power-optimal (thesis ch. 5)",
    },
    ControllerInfo {
        name: "mpc-plus",
        summary: "MPC with friction-cone and contact rows and a re-tuned swing-hip weight (beyond the thesis)",
    },
];

/// A controller that cannot be built: an unknown name, or predictive-controller options it
/// cannot use.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ControllerError {
    #[error("unknown controller `{name}` (available: {available})")]
    Name { name: String, available: String },
    #[error("mpc options: {0}")]
    Options(String),
    #[error("mpc options are given but controller `{0}` is not predictive")]
    NotPredictive(String),
}

/// A boxed controller that can live in the window's resources and move to background tasks.
pub type BoxedController = Box<dyn Controller + Send + Sync>;

/// Builds the controller `name` around the controller's own (nominal) `model` and `gait`.
pub fn build(name: &str, model: &Model, gait: &Gait) -> Result<BoxedController, ControllerError> {
    build_with(name, model, gait, &MpcOptions::default())
}

/// [`build`] with overrides for the predictive controllers.
pub fn build_with(
    name: &str,
    model: &Model,
    gait: &Gait,
    options: &MpcOptions,
) -> Result<BoxedController, ControllerError> {
    let ct = |limits| ComputedTorque::new(model.clone(), gait.clone(), Gains::thesis(), limits);
    let base = match name {
        "ctpd" | "ctpd-sat" if !options.is_empty() => {
            return Err(ControllerError::NotPredictive(name.into()));
        }
        "ctpd" => return Ok(Box::new(ct(None))),
        "ctpd-sat" => return Ok(Box::new(ct(Some(Torques::from(THESIS_LIMITS))))),
        "mpc" => MpcSettings::thesis(),
        "power" => MpcSettings::power(),
        "mpc-plus" => MpcSettings::plus(),
        _ => {
            return Err(ControllerError::Name {
                name: name.into(),
                available: CONTROLLERS
                    .iter()
                    .map(|c| c.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    };
    let settings = options.apply(base).map_err(ControllerError::Options)?;
    Ok(Box::new(Mpc::new(model.clone(), gait.clone(), settings)))
}

/// Wraps a controller and records the wall-clock time of every command it computes (the
/// `controller_tick_us` of `walker simulate --json`). Timing never feeds back into the
/// commands, so the run itself stays deterministic.
pub struct Timed<'a> {
    pub inner: &'a mut (dyn Controller + Send + Sync),
    /// Microseconds per tick, in tick order.
    pub ticks_us: Vec<f64>,
}

impl<'a> Timed<'a> {
    pub fn new(inner: &'a mut (dyn Controller + Send + Sync)) -> Timed<'a> {
        Timed {
            inner,
            ticks_us: Vec::new(),
        }
    }

    /// `(median, p99)` of the recorded tick times, µs (`None` before the first tick).
    pub fn median_p99_us(&self) -> Option<(f64, f64)> {
        median_p99(&self.ticks_us)
    }
}

/// `(median, p99)` of `values` (nearest rank; `None` when empty).
pub fn median_p99(values: &[f64]) -> Option<(f64, f64)> {
    let mut v = values.to_vec();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    Some((at(0.5), at(0.99)))
}

impl Controller for Timed<'_> {
    fn control(&mut self, t: f64, x: &walker_physics::State) -> Torques {
        let start = std::time::Instant::now();
        let u = self.inner.control(t, x);
        self.ticks_us.push(start.elapsed().as_secs_f64() * 1e6);
        u
    }

    fn control_at(
        &mut self,
        t: f64,
        x: &walker_physics::State,
        pose: &walker_physics::kinematics::Pose,
    ) -> Torques {
        let start = std::time::Instant::now();
        let u = self.inner.control_at(t, x, pose);
        self.ticks_us.push(start.elapsed().as_secs_f64() * 1e6);
        u
    }

    fn on_impact(&mut self, t: f64, post: &walker_physics::State) {
        self.inner.on_impact(t, post);
    }

    fn fell_back(&self) -> bool {
        self.inner.fell_back()
    }
}
