//! Gaits, controllers, scenarios, stability analysis and gait design for the five-link walker,
//! in four layers, each importing only those before it (checked by `tests/architecture.rs`):
//!
//! 1. [`gait`]: the representation of an HZD gait: Bézier virtual constraints, the gait file,
//!    the outputs and their linearisation, transition gaits (thesis ch. 3, book ch. 5–7);
//! 2. [`controllers`]: computed torque + PD (thesis 3.70), the adaptive and power-optimal MPC
//!    (thesis ch. 4–5) and its improved variant, the QP solvers, the registry by name, the gait
//!    schedule, the timing wrapper;
//! 3. [`scenario`]: one run described (gait, controller, plant error, disturbances, timed
//!    events) and built into a simulator and a controller, and run as a [`Session`];
//! 4. [`stability`]: zero dynamics, Poincaré map, basin, gain search, and their figures
//!    (thesis ch. 3 and 6);
//! 5. [`design`]: HZD gait design (thesis 3.66) by SQP.
//!
//! The names below are re-exported for users of the crate; inside it, modules import from
//! the module that defines a name.

pub mod controllers;
pub mod design;
pub mod feet;
pub mod gait;
pub mod running;
pub mod scenario;
pub mod stability;

pub use controllers::ctpd::{ComputedTorque, Gains, THESIS_LIMITS};
pub use controllers::mpc::{Mpc, MpcSettings};
pub use controllers::{BoxedController, CONTROLLERS, ControllerInfo};
pub use gait::Gait;
pub use gait::hzd::OutputDynamics;
pub use gait::zero_dynamics::ZeroDynamics;
pub use scenario::{Change, Event, Scenario, Session, Setup, Timing};
