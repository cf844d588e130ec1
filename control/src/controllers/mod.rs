//! The controllers, and the registry of those a user can pick by name (`--controller`, the
//! window's selector): computed torque + PD ([`ctpd`]), the predictive controllers ([`mpc`],
//! on the QP solvers of [`qp`]), a gait schedule that changes gait at impacts ([`schedule`]),
//! stride-to-stride control of the walking rate over any of them ([`stride`]), and a wrapper
//! that times any of them ([`timed`]).

pub mod ctpd;
pub mod lean;
pub mod mpc;
pub mod qp;
pub mod retarget;
pub mod schedule;
pub mod stride;
pub mod timed;

use crate::controllers::ctpd::{ComputedTorque, Gains, THESIS_LIMITS};
use crate::controllers::mpc::{Mpc, MpcOptions, MpcSettings};
use crate::gait::Gait;
use crate::gait::bezier::Alpha;
use retarget::Retarget;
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
    ControllerInfo {
        name: "power-plus",
        summary: "power-optimal MPC with mpc-plus's rows and weight, its power weight normalised to the gait (beyond the thesis)",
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

/// A controller that can be copied behind a box: the window's timeline keeps snapshots of a
/// run (controller state included: an MPC's warm start, a schedule's queue) and resumes from
/// them bit for bit.
pub trait CloneController: Controller + Send + Sync {
    fn clone_boxed(&self) -> BoxedController;
    /// [`Retarget::set_alpha`] through the box.
    fn set_alpha(&mut self, alpha: &Alpha) -> bool;
}

impl<C: Controller + Retarget + Clone + Send + Sync + 'static> CloneController for C {
    fn clone_boxed(&self) -> BoxedController {
        Box::new(self.clone())
    }

    fn set_alpha(&mut self, alpha: &Alpha) -> bool {
        Retarget::set_alpha(self, alpha)
    }
}

/// A boxed controller that can live in the window's resources, move to background tasks and
/// be copied.
pub type BoxedController = Box<dyn CloneController>;

impl Clone for BoxedController {
    fn clone(&self) -> Self {
        // The boxed value's own clone (`self.clone_boxed()` would box the box).
        (**self).clone_boxed()
    }
}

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
        "power-plus" => MpcSettings::power_plus(),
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
