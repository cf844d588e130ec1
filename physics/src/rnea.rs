//! Recursive Newton–Euler inverse dynamics (paper §3.2, the virtual-decomposition form of
//! Zhu as used by Al-Shuka et al.), written independently of the Lagrangian closed form so
//! that each checks the other.
//!
//! The single-support walker is an open tree rooted at the stance foot: stance tibia →
//! stance femur → torso → swing femur → swing tibia (the swing femur hangs from the torso
//! because q2 is measured relative to it). The forward pass propagates angular and linear
//! accelerations joint by joint (paper 36–44); the backward pass sums, from the leaves to the
//! root, the force wrench each link needs from its parent (paper 45, 48–54, with the swing
//! foot's wrench zero). Joint torques are the z components at each cutting point
//! (paper 55–60); the generalised forces on q follow from virtual work.

use crate::kinematics::{absolute_angles, absolute_rates, cross};
use crate::params::Params;
use crate::state::{Config, Rates, Vec2};

/// One link of the tree: parent, joint at the parent end, centre of mass and child joint as
/// signed distances along the link's unit vector `e(th)` from its own parent joint.
struct TreeLink {
    /// Index into absolute angles (same order as `kinematics::Link`).
    angle: usize,
    mass: f64,
    inertia: f64,
    /// Centre of mass: `joint + com * e(th)`.
    com: f64,
    /// Where the next joint of the chain sits: `joint + child * e(th)`.
    child: f64,
}

fn e(a: f64) -> Vec2 {
    Vec2::new(a.cos(), a.sin())
}

fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// Inverse dynamics: the generalised forces `tau` on q1..q5 that produce `ddq` at `(q, dq)`
/// with the stance foot pinned, without joint friction. Equals `D q'' + C q' + G`.
pub fn inverse_dynamics(p: &Params, q: &Config, dq: &Rates, ddq: &Rates) -> Rates {
    let th = absolute_angles(q);
    let w = absolute_rates(dq);
    let al = absolute_rates(ddq);
    let (lt, lf) = (p.tibia.length, p.femur.length);
    // Root to leaves. The stance tibia runs from the foot (its parent joint) up to the knee,
    // i.e. against e(th3); the stance femur from the knee up to the hip, against e(th1).
    let chain = [
        TreeLink {
            angle: 2,
            mass: p.tibia.mass,
            inertia: p.tibia.inertia,
            com: -(lt - p.tibia.com),
            child: -lt,
        },
        TreeLink {
            angle: 0,
            mass: p.femur.mass,
            inertia: p.femur.inertia,
            com: -(lf - p.femur.com),
            child: -lf,
        },
        // The torso's parent joint is the hip; the swing femur hangs from the torso at the
        // hip too (torso `child` = 0).
        TreeLink {
            angle: 4,
            mass: p.torso.mass,
            inertia: p.torso.inertia,
            com: p.torso.com,
            child: 0.0,
        },
        TreeLink {
            angle: 1,
            mass: p.femur.mass,
            inertia: p.femur.inertia,
            com: p.femur.com,
            child: lf,
        },
        TreeLink {
            angle: 3,
            mass: p.tibia.mass,
            inertia: p.tibia.inertia,
            com: p.tibia.com,
            child: lt,
        },
    ];
    // parent[i]: index of the link whose child joint is link i's joint (None: the ground).
    // With the swing femur hanging from the torso the tree is a serial chain.
    let parent: [Option<usize>; 5] = [None, Some(0), Some(1), Some(2), Some(3)];
    let gravity = Vec2::new(0.0, -p.gravity);

    // Forward pass: joint position, velocity, acceleration of each link's parent joint.
    let mut joint = [Vec2::zeros(); 5];
    let mut joint_acc = [Vec2::zeros(); 5];
    let mut com = [Vec2::zeros(); 5];
    let mut com_acc = [Vec2::zeros(); 5];
    for (i, link) in chain.iter().enumerate() {
        if let Some(pi) = parent[i] {
            let pl = &chain[pi];
            let (u, wp, ap) = (e(th[pl.angle]), w[pl.angle], al[pl.angle]);
            let r = u * pl.child;
            joint[i] = joint[pi] + r;
            // a = a_parent + alpha x r - w^2 r
            joint_acc[i] = joint_acc[pi] + perp(r) * ap - r * (wp * wp);
        }
        let (u, wl, al_l) = (e(th[link.angle]), w[link.angle], al[link.angle]);
        let r = u * link.com;
        com[i] = joint[i] + r;
        com_acc[i] = joint_acc[i] + perp(r) * al_l - r * (wl * wl);
    }

    // Backward pass: force f[i] and moment n[i] the parent exerts on link i at its joint.
    let mut force = [Vec2::zeros(); 5];
    let mut moment = [0.0; 5];
    for i in (0..5).rev() {
        let link = &chain[i];
        let inertial = (com_acc[i] - gravity) * link.mass;
        let mut f = inertial;
        let mut n = link.inertia * al[link.angle] + cross(&(com[i] - joint[i]), &inertial);
        for c in (0..5).filter(|&c| parent[c] == Some(i)) {
            f += force[c];
            n += moment[c] + cross(&(joint[c] - joint[i]), &force[c]);
        }
        force[i] = f;
        moment[i] = n;
    }

    // Joint torques on the tree's relative coordinates:
    // r_ankle = th3 (absolute), r_knee1 = th1 - th3 = -q3, r_hip1 = th5 - th1 = -q1,
    // r_hip2 = th2 - th5 = q2, r_knee2 = th4 - th2 = q4. Virtual work:
    // tau_q = P^T tau_r with r = P q.
    let (ankle, knee1, torso_hip, hip2, knee2) =
        (moment[0], moment[1], moment[2], moment[3], moment[4]);
    Rates::new(
        ankle - torso_hip, // dr_ankle/dq1 = 1, dr_hip1/dq1 = -1
        hip2,
        ankle - knee1,
        knee2,
        ankle,
    )
}
