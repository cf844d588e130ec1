//! RABBIT running (book §3.5 and ch. 9): a stance phase on one point foot, a flight phase
//! with both leg ends in the air, take-off as a control decision and landing as an impact.
//!
//! - [`flight`]: the flight dynamics (3.79)–(3.85) in the coordinates `(q; p_cm)`, where the
//!   mass matrix is block-diagonal (3.81): the centre of mass is ballistic and the angles
//!   move about it with the angular momentum `σ_cm` conserved;
//! - [`landing`]: the landing impact (3.95)–(3.101) in those coordinates;
//! - [`hybrid`]: the hybrid simulator (stance, take-off, flight, landing, and walking's
//!   impacts) and the [`hybrid::RunController`] interface;
//! - [`ground`]: the compliant ground of §9.6.1 (9.58) with Table 9.2's constants;
//! - [`compliant`]: a run on that ground, one ODE over the whole stride (§9.6.2).

pub mod compliant;
pub mod flight;
pub mod ground;
pub mod hybrid;
pub mod landing;
