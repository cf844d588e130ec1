//! A scenario: gait, controller, plant error and disturbances of one run, as a TOML file in
//! `assets/scenarios/` or from command-line flags. The one place that turns a description of
//! a run into a simulator and a controller.

pub mod event;
pub mod layers;
pub mod limits;
pub mod paths;
pub mod session;
pub mod spec;

pub use event::{Change, Event, EventError};
pub use layers::{StrideMode, StrideSpec};
pub use limits::MAX_TORSO_MASS_SCALE;
pub use session::{Drive, MOTOR_LIMITS, Session, Timing};
pub use spec::{PlantScale, PushSpec, Scenario, ScenarioError, Setup};
