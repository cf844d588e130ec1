//! The energy balance of a walk, step by step. Along a stance phase the mechanical energy
//! `E = K + V` (thesis (2.9): `K = 1/2 q'ᵀ D(q) q'`, `V` the links' weight above the stance
//! foot) changes by the motors' work, less what the viscous joint friction dissipates, plus
//! the work of the pushes, each at the point it acts on (the torso's centre of mass, or the
//! hip); the stance foot does no work (it does not move). At the
//! impact the kinetic energy drops (the rigid impact of thesis (2.18) is inelastic at the
//! landing foot); the relabelling keeps it.
//!
//! From a recorded trajectory: the torque and the push are held over each 1 ms control
//! period, so their work over a period is exact from the states at its ends
//! (`u · Δq_(1..4)`, and `F_torso · Δp_torso + F_hip · Δp_hip`: a force held constant does
//! the work `F · Δp` of the displacement of its own point of application, the
//! generalised force `J_pᵀ F` of thesis (2.12) integrated along the motion); the friction loss `∫ q'ᵀ F q' dt` is integrated by
//! the trapezoid rule over the same periods. What is left, [`StepEnergy::residual`], is the
//! integration error of the simulation and of that quadrature: it shrinks with the period.

use crate::dynamics::Model;
use crate::kinematics::{Link, Pose};
use crate::state::State;
use crate::trajectory::{ImpactEvent, Trajectory};

/// The energy account of one step (J).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepEnergy {
    pub step: usize,
    /// `E` just after the impact that began the step (at t = 0, the run's first state).
    pub start: f64,
    /// `E` just before the impact that ends it.
    pub end: f64,
    /// `∫ u · q'_(1..4) dt` (positive: the motors put energy in).
    pub motor_work: f64,
    /// `∫ q'ᵀ F q' dt` (positive: dissipated).
    pub friction_loss: f64,
    /// `∫ (F_torso · v_torso + F_hip · v_hip) dt`, each push at its own point.
    pub push_work: f64,
    /// Kinetic energy lost in the impact that ends the step, `K(x-) - K(x+)`.
    pub impact_loss: f64,
}

impl StepEnergy {
    /// `ΔE - (motor - friction + push)`: zero up to the integration error.
    pub fn residual(&self) -> f64 {
        (self.end - self.start) - (self.motor_work - self.friction_loss + self.push_work)
    }
}

/// The account of every completed step of `trajectory` (its samples must reach back to the
/// step's start: a trajectory recorded in full, as `walker_sim::run::run` keeps it).
pub fn step_energies(model: &Model, trajectory: &Trajectory) -> Vec<StepEnergy> {
    trajectory
        .impacts
        .iter()
        .filter_map(|imp| step_energy(model, trajectory, imp))
        .collect()
}

/// The account of the step that `imp` ended, if its samples are still recorded.
pub fn step_energy(
    model: &Model,
    trajectory: &Trajectory,
    imp: &ImpactEvent,
) -> Option<StepEnergy> {
    let torso = model.geometry.com[Link::Torso as usize];
    let hip = model.geometry.hip;
    // The points the pushes act at, relative to the stance foot (which does not move).
    let points = |x: &State| {
        let pose = Pose::new(&x.q);
        (pose.position(&torso), pose.position(&hip))
    };
    let from = trajectory.samples.partition_point(|s| s.step < imp.step);
    let to = trajectory.samples.partition_point(|s| s.step <= imp.step);
    let samples = &trajectory.samples[from..to];
    let first = samples.first()?;
    // The step's first tick starts at the impact that began it (t = 0 for the first step); a
    // step whose start was forgotten (the window keeps the last seconds) has no account.
    let began = match imp.step {
        0 => 0.0,
        k => trajectory.impacts.iter().find(|i| i.step == k - 1)?.t,
    };
    if first.t != began {
        return None;
    }
    let mut e = StepEnergy {
        step: imp.step,
        start: model.energy(&first.state),
        end: model.energy(&imp.pre),
        motor_work: 0.0,
        friction_loss: 0.0,
        push_work: 0.0,
        impact_loss: model.kinetic_energy(&imp.pre) - model.kinetic_energy(&imp.post),
    };
    for (i, s) in samples.iter().enumerate() {
        let (t1, x1) = match samples.get(i + 1) {
            Some(next) => (next.t, next.state),
            None => (imp.t, imp.pre),
        };
        let dq = x1.q - s.state.q;
        e.motor_work += (0..4).map(|j| s.u[j] * dq[j]).sum::<f64>();
        let ((torso0, hip0), (torso1, hip1)) = (points(&s.state), points(&x1));
        e.push_work += s.push_torso().dot(&(torso1 - torso0)) + s.push_hip.dot(&(hip1 - hip0));
        e.friction_loss +=
            0.5 * (t1 - s.t) * (model.friction_power(&s.state.dq) + model.friction_power(&x1.dq));
    }
    Some(e)
}
