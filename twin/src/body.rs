//! The walker's five links as rapier rigid bodies, and the conversions between our coordinates
//! (`q`, thesis 2.6) and rapier's (glam-based poses), at the boundary.
//!
//! Each link's body frame has its origin at the link's proximal point (the hip for the torso
//! and the femurs, the knee for the tibias) and its x-axis along the link's unit vector
//! `e(th)` of `docs/model.md`, so the body's rotation angle is the absolute link angle `th`, and the
//! centre of mass sits at `(l_cm, 0)` in the body frame.

use rapier2d_f64::prelude::*;
use std::f64::consts::PI;
use walker_physics::kinematics::{Link, absolute_angles, absolute_rates};
use walker_physics::{Config, Params, Rates, State};

/// The absolute angles (or rates) `th` back to `q`: the inverse of `th = A q + pi/2`
/// ([`walker_physics::kinematics::relative_from_absolute`]).
pub fn relative_from_absolute(th: &[f64; 5], rates: bool) -> [f64; 5] {
    let th = walker_physics::kinematics::Weights::from(*th);
    let q = if rates {
        walker_physics::kinematics::to_relative(&th)
    } else {
        walker_physics::kinematics::relative_from_absolute(&th)
    };
    std::array::from_fn(|i| q[i])
}

/// `q` with each angle brought to its natural branch: hips in (0, 2π], knees and torso in
/// (−π, π]. Angles read from rotations are only known modulo 2π.
pub fn unwrap_config(q: [f64; 5]) -> Config {
    let wrap = |a: f64, centre: f64| centre + (a - centre + PI).rem_euclid(2.0 * PI) - PI;
    Config::new(
        wrap(q[0], PI),
        wrap(q[1], PI),
        wrap(q[2], 0.0),
        wrap(q[3], 0.0),
        wrap(q[4], 0.0),
    )
}

/// Mass properties of one link about its body frame.
pub fn mass_properties(params: &Params, link: Link) -> MassProperties {
    let l = match link {
        Link::Torso => params.torso,
        Link::StanceFemur | Link::SwingFemur => params.femur,
        Link::StanceTibia | Link::SwingTibia => params.tibia,
    };
    MassProperties::new(Vector::new(l.com, 0.0), l.mass, l.inertia)
}

/// Absolute link angles and rates of a state, indexed like [`Link::ALL`].
pub fn absolute_state(x: &State) -> ([f64; 5], [f64; 5]) {
    let th = absolute_angles(&x.q);
    let w = absolute_rates(&x.dq);
    (
        std::array::from_fn(|i| th[i]),
        std::array::from_fn(|i| w[i]),
    )
}

/// The state from absolute angles and rates (both indexed like [`Link::ALL`]).
pub fn state_from_absolute(th: &[f64; 5], w: &[f64; 5]) -> State {
    let q = unwrap_config(relative_from_absolute(th, false));
    let dq = relative_from_absolute(w, true);
    State::new(q, Rates::from(dq))
}

/// The generalised coordinates of a multibody in dof order: a free root's x, y and angle, then
/// one angle per revolute joint (a welded link has none).
pub fn coordinates(mb: &Multibody) -> Vec<f64> {
    let mut r = vec![0.0; mb.ndofs()];
    for link in mb.links() {
        let (c, id) = (link.joint().coords(), link.assembly_id());
        match link.joint().ndofs() {
            3 => r[id..id + 3].copy_from_slice(&[c[0], c[1], c[2]]),
            1 => r[id] = c[2],
            _ => {}
        }
    }
    r
}

/// Puts the multibody holding `joint` at coordinates `target` and velocities `rates` (dof
/// order), and moves its link bodies there.
pub fn place(world: &mut PhysicsWorld, joint: MultibodyJointHandle, target: &[f64], rates: &[f64]) {
    let (mb, _) = world
        .multibody_joints
        .get_mut(joint)
        .expect("the walker's multibody");
    let current = coordinates(mb);
    let disp: Vec<f64> = target.iter().zip(&current).map(|(t, c)| t - c).collect();
    mb.apply_displacements(&disp);
    mb.generalized_velocity_mut().copy_from_slice(rates);
    mb.forward_kinematics(&world.bodies, false);
    mb.update_rigid_bodies(&mut world.bodies, true);
}

/// The coordinates and velocities of the multibody holding `joint` (dof order).
pub fn read_all(world: &PhysicsWorld, joint: MultibodyJointHandle) -> (Vec<f64>, Vec<f64>) {
    let (mb, _) = world
        .multibody_joints
        .get(joint)
        .expect("the walker's multibody");
    (
        coordinates(mb),
        mb.generalized_velocity().iter().copied().collect(),
    )
}

/// [`read_all`] of a multibody of `N` dofs.
pub fn read<const N: usize>(
    world: &PhysicsWorld,
    joint: MultibodyJointHandle,
) -> ([f64; N], [f64; N]) {
    let (c, v) = read_all(world, joint);
    (std::array::from_fn(|i| c[i]), std::array::from_fn(|i| v[i]))
}

/// Torques in equal and opposite pairs: each `(child, parent, u)` adds `u` to the body of link
/// `child` and `−u` to that of `parent` (indices into `bodies`), so that the pair's work is `u`
/// times the joint's relative rate. Replaces the bodies' previous torques.
pub fn apply_pair_torques(
    set: &mut RigidBodySet,
    bodies: &[RigidBodyHandle],
    pairs: impl IntoIterator<Item = (usize, usize, f64)>,
) {
    let mut torque = vec![0.0; bodies.len()];
    for (child, parent, u) in pairs {
        torque[child] += u;
        torque[parent] -= u;
    }
    for (handle, t) in bodies.iter().zip(torque) {
        if let Some(b) = set.get_mut(*handle) {
            b.reset_torques(true);
            b.add_torque(t, true);
        }
    }
}

/// The rotation angle of a rapier body.
pub fn angle(body: &RigidBody) -> f64 {
    body.rotation().angle()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_and_relative_coordinates_round_trip() {
        let x = State::new(
            Config::new(3.3, 2.9, -0.4, -0.2, 0.05),
            Rates::new(-1.0, 2.0, 0.5, -3.0, -0.8),
        );
        let (th, w) = absolute_state(&x);
        // Angles known only modulo 2π still come back on their branch.
        let shifted = th.map(|a| a + 4.0 * PI);
        let back = state_from_absolute(&shifted, &w);
        assert!((back.to_vector() - x.to_vector()).amax() < 1e-12);
    }
}
