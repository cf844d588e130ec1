//! Running gaits and their control (book ch. 9).
//!
//! - [`stride_map`]: the closed-form restricted Poincaré map of running, Theorem 9.2–9.4
//!   (9.31)–(9.44).

pub mod stride_map;
