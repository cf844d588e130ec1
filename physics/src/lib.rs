//! The five-link planar point-foot walker (RABBIT) of Sovukluk's thesis (ch. 2) and
//! Westervelt et al. (ch. 3): exact Lagrangian plant, an independent recursive Newton–Euler
//! formulation, the rigid impact map, and a hybrid simulator.
//!
//! Conventions (binding; `docs/model.md`): `q = (q1..q5)` = stance hip, swing hip (femur
//! relative to torso), stance knee, swing knee (tibia relative to femur), absolute torso
//! angle from the upward vertical; stance foot at the origin, walking toward +x.

pub mod contact;
pub mod disturbance;
pub mod dynamics;
pub mod energy;
pub mod feet;
pub mod hybrid;
pub mod impact;
pub mod integrate;
pub mod kinematics;
pub mod linalg;
pub mod params;
pub mod rnea;
pub mod robot;
pub mod running;
pub mod state;
pub mod text;
pub mod trajectory;
pub mod trig;

pub use contact::Reaction;
pub use disturbance::{Disturbances, External, InputNoise, Push, PushPoint, PushWindow};
pub use dynamics::Model;
pub use hybrid::{Controller, FallLimits, HybridSim, SimConfig};
pub use impact::Impact;
pub use integrate::Integrator;
pub use params::{Params, ParamsError};
pub use robot::{Robot, RobotError};
pub use state::{Config, Mat5, Rates, State, Torques, Vec2};
pub use trajectory::{FallReason, Leg, Outcome, Sample, StepStats, Summary, Trajectory};
