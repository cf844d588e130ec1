//! Running gaits and their control (book ch. 9).
//!
//! - [`gait`]: a running gait, its file and its checks (§9.5);
//! - [`controller`]: computed torque in stance, the planned flight in the air (§9.3–9.5);
//! - [`design`]: running gaits by optimisation (§9.5, §9.8.2.4), on the SQP of gait design;
//! - [`flight`]: the flight plan of every take-off and the flight controller: the body on a
//!   degree-4 polynomial to the landing configuration, `a5` solved for the torso's landing
//!   angle (9.51)–(9.57), and the computed torque of (9.20);
//! - [`stride_map`]: the closed-form restricted Poincaré map of running, Theorem 9.2–9.4
//!   (9.31)–(9.44): the coefficients α, β, χ, V_zero(θ⁻), V^max of a gait read as a running
//!   stance phase, and the fixed point ζ*, its slope μ and the domain's ζ_min.

pub mod controller;
pub mod design;
pub mod flight;
pub mod gait;
pub mod stride_map;
