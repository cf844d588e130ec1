//! Running gaits and their control (book ch. 9).
//!
//! - [`stride_map`]: the closed-form restricted Poincaré map of running, Theorem 9.2–9.4
//!   (9.31)–(9.44): the coefficients α, β, χ, V_zero(θ⁻), V^max of a gait read as a running
//!   stance phase, and the fixed point ζ*, its slope μ and the domain's ζ_min.

pub mod stride_map;
