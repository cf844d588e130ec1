//! Stability analysis of the closed loop and of a gait's zero dynamics (thesis ch. 3 and 6,
//! book ch. 4–5); the figures that show them are drawn by the front ends' library
//! (`walker_sim::chart`):
//! - [`crate::gait::zero_dynamics`] (a gait's own, so it lives with the gaits): the hybrid
//!   zero dynamics of a gait, δ², V_zero, ζ*, existence and stability (thesis 3.19–3.53);
//! - [`poincare`]: the stride-to-stride map, its fixed point and Jacobian, by the thesis'
//!   stencil (6.2)–(6.3) and by the variational equations;
//! - [`basin`]: the basin of attraction over torso offsets (thesis 6.1);
//! - [`tune`]: the thesis' PD gain search on the stride map's eigenvalues (§3.6.1).

pub mod basin;
pub mod poincare;
pub mod tune;
