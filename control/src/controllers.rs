//! The controllers a user can pick by name (`--controller`, the window's selector).

use crate::ctpd::{ComputedTorque, Gains, THESIS_LIMITS};
use crate::gait::Gait;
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
];

/// A controller name that is not in [`CONTROLLERS`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller `{name}` (available: {available})")]
pub struct UnknownController {
    pub name: String,
    pub available: String,
}

/// A boxed controller that can live in the window's resources and move to background tasks.
pub type BoxedController = Box<dyn Controller + Send + Sync>;

/// Builds the controller `name` around the controller's own (nominal) `model` and `gait`.
pub fn build(name: &str, model: &Model, gait: &Gait) -> Result<BoxedController, UnknownController> {
    let ct = |limits| ComputedTorque::new(model.clone(), gait.clone(), Gains::thesis(), limits);
    match name {
        "ctpd" => Ok(Box::new(ct(None))),
        "ctpd-sat" => Ok(Box::new(ct(Some(Torques::from(THESIS_LIMITS))))),
        _ => Err(UnknownController {
            name: name.into(),
            available: CONTROLLERS
                .iter()
                .map(|c| c.name)
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}
