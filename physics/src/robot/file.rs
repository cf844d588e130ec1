//! The file form of a robot (`assets/robots/NAME.toml`), as it is read: every field named as
//! in the file, so that an error names it. [`super::Robot`] is the checked form.

use serde::{Deserialize, Serialize};

/// A robot file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Short name (`rabbit`, `feet7`): what `--robot NAME` finds.
    pub name: String,
    /// One line on what the robot is.
    #[serde(default)]
    pub description: String,
    /// Where the numbers come from (a table of a seed, a datasheet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// m/s²
    pub gravity: f64,
    /// The rigid links, a tree: each but the root hangs from one joint.
    #[serde(rename = "link")]
    pub links: Vec<LinkSpec>,
    /// The revolute joints, each between a parent link and a child link.
    #[serde(rename = "joint")]
    pub joints: Vec<JointSpec>,
    /// The points that may touch the ground.
    #[serde(rename = "contact")]
    pub contacts: Vec<ContactSpec>,
    /// The two legs, which swap the roles of stance and swing leg at every impact.
    pub legs: LegsSpec,
}

/// One rigid link: a bar from its proximal joint (where it hangs from its parent; the root's
/// is the point its children hang from) to its far end, `length` along its axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub name: String,
    /// kg
    pub mass: f64,
    /// m, from the proximal joint along the link's axis.
    pub length: f64,
    /// kg m², about the link's centre of mass.
    pub inertia: f64,
    /// m, the centre of mass from the proximal joint along the link's axis.
    pub com: f64,
}

/// A revolute joint. Its angle is the child's absolute angle less the parent's
/// (counter-clockwise positive), so a joint at 0 continues the parent straight on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub name: String,
    pub parent: String,
    pub child: String,
    /// m, where on the parent the joint is, from the parent's proximal joint along its axis
    /// (0: at the proximal joint, the parent's `length`: at its far end).
    pub at: f64,
    /// A motor drives the joint.
    #[serde(default = "yes")]
    pub actuated: bool,
    /// N m, the largest torque the motor gives (required when actuated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<f64>,
    /// N m s, viscous friction on the joint's rate.
    #[serde(default)]
    pub friction: f64,
}

fn yes() -> bool {
    true
}

/// A point of a link that may touch the ground: a point foot, a heel, a toe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    pub name: String,
    pub link: String,
    /// m, `[along, across]` the link's axis from its proximal joint (across: to the left of
    /// the axis, counter-clockwise).
    pub at: [f64; 2],
}

/// The legs, joint by joint and contact by contact: in each pair the first belongs to the leg
/// that stands at the start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegsSpec {
    pub joints: Vec<[String; 2]>,
    pub contacts: Vec<[String; 2]>,
}
