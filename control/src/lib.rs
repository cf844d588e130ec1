//! Gaits and controllers for the five-link walker: Bézier virtual constraints and HZD gaits
//! (thesis ch. 3, book ch. 5–6), computed torque with PD (thesis 3.70), adaptive and power-optimal MPC (thesis ch. 4–5),
//! scenarios.

pub mod basin;
pub mod bezier;
pub mod controllers;
pub mod ctpd;
pub mod design;
pub mod gait;
pub mod hzd;
pub mod mpc;
pub mod nlp;
pub mod poincare;
pub mod qp;
pub mod scenario;
pub mod transition;
pub mod tune;
pub mod zero_dynamics;

pub use controllers::{BoxedController, CONTROLLERS, ControllerInfo};
pub use ctpd::{ComputedTorque, Gains, THESIS_LIMITS};
pub use gait::Gait;
pub use hzd::OutputDynamics;
pub use mpc::{Mpc, MpcSettings};
pub use scenario::{Scenario, Setup};
pub use zero_dynamics::ZeroDynamics;
