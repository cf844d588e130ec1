//! A rapier2d twin of the five-link walker: a general-purpose multibody engine that knows
//! nothing of our equations, set up with the same links, driven by the same torques, to
//! cross-check the analytic plant where the physics is the same.
//!
//! - [`pinned::PinnedTwin`]: a reduced-coordinate multibody rooted at the stance foot, like the
//!   analytic stance model; re-rooted at each impact.
//! - [`floating`]: a free-floating multibody with point-foot colliders on a ground collider,
//!   where rapier's contact solver makes the impacts and holds the stance foot.
//! - [`footed`]: the walkers with feet (book ch. 10) from their robot files, pinned at the
//!   stance toe (welded: the flat phase; hinged: the roll) and floating on heel and toe balls.
//! - [`running`]: the floating twin running (book ch. 9) under the running controller,
//!   against the exact hybrid run.

pub mod body;
pub mod crosscheck;
pub mod floating;
pub mod footed;
pub mod metric;
pub mod pinned;
pub mod running;

pub use pinned::PinnedTwin;
