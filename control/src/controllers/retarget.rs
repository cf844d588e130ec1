//! Replacing a controller's gait coefficients in place ([`Retarget`]): the stride layer's
//! update at an impact. A leaf module, so the controllers and the registry can all use it.

use crate::gait::bezier::Alpha;

/// A controller whose gait's Bézier coefficients can be replaced in place: the stride layer's
/// update at an impact (book 7.26) without rebuilding the controller, which for the MPC would
/// cost more than the 5 µs an impact may take (and would drop its warm start).
pub trait Retarget {
    /// Follows the coefficients `alpha` from now on (same phase range); `false` if it cannot,
    /// and the caller rebuilds it.
    fn set_alpha(&mut self, _alpha: &Alpha) -> bool {
        false
    }
}
