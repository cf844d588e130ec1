//! The pinned twin: the five links as one reduced-coordinate rapier multibody rooted at the
//! stance foot, which is a revolute joint to a fixed body (the analytic model's pivot). Five
//! revolute joints, inserted stance foot → stance knee → stance hip → swing hip → swing knee;
//! rapier's coordinate of each is the child's angle relative to its parent, so with the body
//! frames of [`crate::body`] the tree coordinates are
//! `r = (th3, th1 - th3, th5 - th1, th2 - th5, th4 - th2)` in the absolute link angles.
//!
//! Joint torques act as equal and opposite torques on the two links of each joint. The
//! viscous joint friction is rapier's own per-dof joint damping, set to the plant's
//! coefficients (and zero at the foot), which replaces rapier's default damping of 0.1.

use crate::body::{self, mass_properties};
use rapier2d_f64::prelude::*;
use walker_physics::kinematics::Link;
use walker_physics::{Params, Rates, State, Torques};

/// Tree order of the joints and, for each, (parent link, child link) and the anchors in their
/// body frames, as multiples of (femur, tibia) lengths.
const STANCE_TIBIA: usize = Link::StanceTibia as usize;
const STANCE_FEMUR: usize = Link::StanceFemur as usize;
const TORSO: usize = Link::Torso as usize;
const SWING_FEMUR: usize = Link::SwingFemur as usize;
const SWING_TIBIA: usize = Link::SwingTibia as usize;

/// A rapier multibody of the walker pinned at its stance foot.
pub struct PinnedTwin {
    pub world: PhysicsWorld,
    /// Link bodies, indexed like [`Link::ALL`].
    pub bodies: [RigidBodyHandle; 5],
    foot_joint: MultibodyJointHandle,
    /// World x of the stance foot.
    pub foot_x: f64,
}

impl PinnedTwin {
    /// A twin at state `x`, its stance foot at world `(foot_x, 0)`, stepping by `dt`.
    pub fn new(params: &Params, foot_x: f64, x: &State, dt: f64) -> PinnedTwin {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -params.gravity);
        world.integration_parameters.dt = dt;
        let ground =
            world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(foot_x, 0.0)));
        let bodies = Link::ALL.map(|link| {
            world.insert_body(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(mass_properties(params, link))
                    .can_sleep(false),
            )
        });
        let (lf, lt) = (params.femur.length, params.tibia.length);
        let joint = |a1: f64, a2: f64| {
            RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(a1, 0.0))
                .local_anchor2(Vector::new(a2, 0.0))
                .contacts_enabled(false)
        };
        let mb = &mut world.multibody_joints;
        let foot_joint = mb
            .insert(ground, bodies[STANCE_TIBIA], joint(0.0, lt), true)
            .expect("the foot joint starts a tree");
        for (parent, child, a1, a2) in [
            (STANCE_TIBIA, STANCE_FEMUR, 0.0, lf),
            (STANCE_FEMUR, TORSO, 0.0, 0.0),
            (TORSO, SWING_FEMUR, 0.0, 0.0),
            (SWING_FEMUR, SWING_TIBIA, lf, 0.0),
        ] {
            mb.insert(bodies[parent], bodies[child], joint(a1, a2), true)
                .expect("a tree joint");
        }
        let mut twin = PinnedTwin {
            world,
            bodies,
            foot_joint,
            foot_x,
        };
        {
            let (multibody, _) = twin
                .world
                .multibody_joints
                .get_mut(foot_joint)
                .expect("the walker's multibody");
            // Settle the root type (a fixed root has no degrees of freedom of its own).
            multibody.forward_kinematics(&twin.world.bodies, true);
            assert_eq!(multibody.ndofs(), 5, "five revolute joints on a fixed root");
            let f = &params.friction;
            multibody
                .damping_mut()
                .copy_from_slice(&[0.0, f.knee, f.hip, f.hip, f.knee]);
        }
        twin.set_state(x);
        twin
    }

    /// Puts the multibody at state `x` (coordinates, velocities, link poses).
    pub fn set_state(&mut self, x: &State) {
        let (th, w) = body::absolute_state(x);
        let target = tree_coordinates(&th);
        let rates = tree_coordinates(&w);
        body::place(&mut self.world, self.foot_joint, &target, &rates);
    }

    /// The state read back from the multibody's coordinates and velocities.
    pub fn state(&self) -> State {
        let (r, rates) = body::read::<5>(&self.world, self.foot_joint);
        body::state_from_absolute(&absolute_from_tree(&r), &absolute_from_tree(&rates))
    }

    /// The generalised accelerations rapier computed in its last step, mapped to `q''`.
    pub fn acceleration(&self) -> Rates {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.foot_joint)
            .expect("the walker's multibody");
        let a = mb.generalized_acceleration();
        let acc: [f64; 5] = std::array::from_fn(|i| a[i]);
        Rates::from(body::relative_from_absolute(
            &absolute_from_tree(&acc),
            true,
        ))
    }

    /// One rapier step of `dt` with the joint torques `u` held.
    pub fn step(&mut self, u: &Torques) {
        apply_joint_torques(&mut self.world.bodies, &self.bodies, u);
        self.world.step();
    }
}

/// Equal and opposite torques on the two links of each actuated joint: `u1` stance hip
/// (femur, torso), `u2` swing hip, `u3` stance knee (tibia, femur), `u4` swing knee. The
/// work of each pair is `u_i` times the relative joint rate `q_i'`.
pub fn apply_joint_torques(set: &mut RigidBodySet, bodies: &[RigidBodyHandle; 5], u: &Torques) {
    let pairs = [
        (STANCE_FEMUR, TORSO),
        (SWING_FEMUR, TORSO),
        (STANCE_TIBIA, STANCE_FEMUR),
        (SWING_TIBIA, SWING_FEMUR),
    ];
    let pairs = pairs
        .into_iter()
        .enumerate()
        .map(|(i, (child, parent))| (child, parent, u[i]));
    body::apply_pair_torques(set, bodies, pairs);
}

/// Tree coordinates from absolute angles (or rates), indexed like [`Link::ALL`].
fn tree_coordinates(th: &[f64; 5]) -> [f64; 5] {
    [
        th[STANCE_TIBIA],
        th[STANCE_FEMUR] - th[STANCE_TIBIA],
        th[TORSO] - th[STANCE_FEMUR],
        th[SWING_FEMUR] - th[TORSO],
        th[SWING_TIBIA] - th[SWING_FEMUR],
    ]
}

/// The inverse of [`tree_coordinates`].
fn absolute_from_tree(r: &[f64; 5]) -> [f64; 5] {
    let mut th = [0.0; 5];
    th[STANCE_TIBIA] = r[0];
    th[STANCE_FEMUR] = th[STANCE_TIBIA] + r[1];
    th[TORSO] = th[STANCE_FEMUR] + r[2];
    th[SWING_FEMUR] = th[TORSO] + r[3];
    th[SWING_TIBIA] = th[SWING_FEMUR] + r[4];
    th
}

/// One landing of a pinned-twin walk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinnedLanding {
    pub t: f64,
    pub step_length: f64,
    /// The twin's pre-impact state.
    pub pre: State,
}

/// Walks `steps` steps on the pinned twin under `controller` (1 kHz, zero-order hold, rapier
/// steps of `dt`) from the post-impact state `post`. When the swing foot reaches the ground
/// in front, the analytic impact map (thesis 2.19–2.23) gives the post-impact state and the
/// twin is re-rooted at the new stance foot. Stops early at a scuff or when the hip drops
/// below 0.5 m.
pub fn walk(
    model: &walker_physics::Model,
    controller: &mut dyn walker_physics::Controller,
    post: &State,
    steps: usize,
    dt: f64,
) -> Vec<PinnedLanding> {
    use walker_physics::kinematics::Pose;
    let substeps = (1e-3 / dt).round().max(1.0) as usize;
    let mut twin = PinnedTwin::new(&model.params, 0.0, post, dt);
    let mut landings = Vec::new();
    let (mut t, mut step_start) = (0.0, 0.0);
    while landings.len() < steps && t - step_start < 2.0 {
        let x = twin.state();
        let u = controller.control(t, &x);
        let mut height = Pose::new(&x.q).position(&model.geometry.swing_foot).y;
        for _ in 0..substeps {
            twin.step(&u);
            t += dt;
            let x = twin.state();
            let pose = Pose::new(&x.q);
            let foot = pose.position(&model.geometry.swing_foot);
            let falling = foot.y < 0.0 && foot.y < height;
            height = foot.y;
            if pose.position(&model.geometry.hip).y < 0.5 {
                return landings;
            }
            if falling && t - step_start > 0.05 {
                if foot.x <= 0.0 {
                    return landings;
                }
                let after = model.impact(&x).post;
                landings.push(PinnedLanding {
                    t,
                    step_length: foot.x,
                    pre: x,
                });
                twin = PinnedTwin::new(&model.params, twin.foot_x + foot.x, &after, dt);
                controller.on_impact(t, &after);
                step_start = t;
                break;
            }
        }
    }
    landings
}
