//! What the teaching views show, as numbers: computed from the same model and trajectory
//! as the rest of the window, drawn by the window's views ([`super`]) and sent to the
//! browser page (`walker serve`), so that both show the same quantities.

use crate::viewer::live::{Live, STRIDE_MAP_STEPS};
use nalgebra::SVector;
use walker_sim::control::Gait;
use walker_sim::control::gait::hzd::conjugate_momentum;
use walker_sim::control::gait::hzd::{Outputs, on_manifold};
use walker_sim::control::gait::zero_dynamics::ZeroDynamics;
use walker_sim::physics::energy::{StepEnergy, step_energy};
use walker_sim::physics::kinematics::{Pose, Skeleton};
use walker_sim::physics::trajectory::ImpactEvent;
use walker_sim::physics::{Model, Sample, State, Trajectory, Vec2};

/// Simulated seconds an impact stays drawn (and, in the window, slowed down).
pub const IMPACT_SHOWN_S: f64 = 0.3;

/// The outputs `y = h(q) − h_d(θ)` of each sample on `gait` (thesis (3.3)), with its time.
pub fn constraint_outputs(gait: &Gait, samples: &[Sample]) -> Vec<(f64, SVector<f64, 4>)> {
    samples
        .iter()
        .map(|s| (s.t, Outputs::new(gait, &s.state).y))
        .collect()
}

/// The desired pose at the tick shown: the configuration the virtual constraints ask for at
/// the robot's own phase θ (`q_b = h_d(s)`, `q5` from `θ = c q`), standing on the same foot.
pub fn desired_pose(live: &Live) -> Option<Skeleton> {
    let gait = live.session.controller.inner.following();
    let x = live.viewed().map_or(*live.sim().state(), |s| s.state);
    let foot = live
        .viewed()
        .map_or(live.sim().stance_foot_x(), |s| s.stance_foot_x);
    let theta = Outputs::new(gait, &x).theta;
    let (q, _) = on_manifold(gait, theta);
    q.iter()
        .all(|v| v.is_finite())
        .then(|| Skeleton::new(&live.sim().plant.geometry, &q).translated(Vec2::new(foot, 0.0)))
}

/// The zero dynamics of the gait being followed, on the controller's (nominal) model.
pub fn zero_dynamics(live: &Live) -> ZeroDynamics {
    ZeroDynamics::new(
        live.session.nominal(),
        live.session.controller.inner.following(),
        ZD_SAMPLES,
    )
}

/// Phase samples of the drawn zero dynamics.
pub const ZD_SAMPLES: usize = 200;

/// The periodic orbit of the hybrid zero dynamics in the plane (θ, ζ), `ζ = σ²/2`: along the
/// step `ζ(θ) = ζ+ − V_zero(θ)` with `ζ+ = δ² ζ*` (thesis (3.46)–(3.50), book 5.4); the
/// impact then takes `(θ-, ζ*)` back to `(θ+, δ² ζ*)`.
pub fn orbit(zd: &ZeroDynamics) -> Vec<[f64; 2]> {
    let plus = zd.delta_zero_sq * zd.zeta_star;
    zd.theta
        .iter()
        .zip(&zd.v_zero)
        .map(|(t, v)| [*t, plus - v])
        .collect()
}

/// The slowest step that is still completed: started at `ζ+ = V_max` it reaches ζ = 0 where
/// `V_zero` peaks (thesis (3.52)). A state below this curve stalls before the end of the step.
pub fn existence_bound(zd: &ZeroDynamics) -> Vec<[f64; 2]> {
    zd.theta
        .iter()
        .zip(&zd.v_zero)
        .map(|(t, v)| [*t, zd.v_zero_max - v])
        .collect()
}

/// `(θ, ζ)` of a state: `θ = c q` (thesis (3.2)) and `ζ = σ²/2` with σ the momentum conjugate
/// to θ on `model` (3.13).
pub fn phase_point(model: &Model, x: &State) -> [f64; 2] {
    let sigma = conjugate_momentum(model, x);
    [walker_sim::control::gait::phase(&x.q), 0.5 * sigma * sigma]
}

/// `ζ-` of each completed step (at its pre-impact state), on `model`.
pub fn zeta_minus(model: &Model, trajectory: &Trajectory) -> Vec<f64> {
    trajectory
        .impacts
        .iter()
        .map(|i| phase_point(model, &i.pre)[1])
        .collect()
}

/// The last `n` impacts at or before time `t`: the steps the stride map draws at the tick
/// shown.
pub fn impacts_before(trajectory: &Trajectory, t: f64, n: usize) -> &[ImpactEvent] {
    let to = trajectory.impacts.partition_point(|i| i.t <= t);
    &trajectory.impacts[to.saturating_sub(n)..to]
}

/// `ζ-` of the steps the stride map draws at the tick shown (the last
/// [`STRIDE_MAP_STEPS`] completed by it), on the plant.
pub fn zeta_minus_shown(live: &Live) -> Vec<f64> {
    impacts_before(&live.sim().trajectory, live.view_time(), STRIDE_MAP_STEPS)
        .iter()
        .map(|i| phase_point(&live.sim().plant, &i.pre)[1])
        .collect()
}

/// The cobweb of a restricted Poincaré map `rho` (RABBIT's `ρ(ζ) = δ² ζ − V_zero(θ-)`,
/// thesis (3.49), book Theorem 5.5; a walker with feet's affine map in `ζ_a-`, (10.85)) from
/// `zeta`, `n` iterations: up to the map, across to the identity.
pub fn cobweb(rho: impl Fn(f64) -> f64, mut zeta: f64, n: usize) -> Vec<[f64; 2]> {
    let mut out = vec![[zeta, zeta]];
    for _ in 0..n {
        let next = rho(zeta);
        out.push([zeta, next]);
        out.push([next, next]);
        zeta = next;
    }
    out
}

/// What the `impact` view draws of one impact (world coordinates, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactView {
    pub t: f64,
    /// The step the impact ended.
    pub step: usize,
    /// Where the swing foot lands, and its velocity just before (just after it is zero).
    pub foot: Vec2,
    pub foot_velocity_pre: Vec2,
    pub foot_velocity_post: Vec2,
    /// The hip, and its velocity before and after.
    pub hip: Vec2,
    pub hip_velocity_pre: Vec2,
    pub hip_velocity_post: Vec2,
    /// The impulse on the landing foot, `F2` of thesis (2.18) (N s).
    pub impulse: Vec2,
    /// Kinetic energy lost, `K(x-) − K(x+)` (J).
    pub kinetic_lost: f64,
}

/// The impact view of `imp`, with `foot_x` the world x of the foot that lands. The
/// velocities after the impact are the impact map's (thesis (2.18)–(2.20)) in the labels
/// before the relabelling (plus the lift-off velocity of the old stance foot, their origin),
/// so each point is the same point before and after.
pub fn impact_view(model: &Model, imp: &ImpactEvent, foot_x: f64) -> ImpactView {
    let g = &model.geometry;
    let pose = Pose::new(&imp.pre.q);
    // After the impact the old stance foot lifts off: a point's velocity is that foot's plus
    // its own relative to it.
    let map = model.impact(&imp.pre);
    let (after, base) = (map.rates_before_relabel, map.old_stance_foot_velocity);
    // Before the impact the stance foot is a step behind the landing foot.
    let origin = Vec2::new(foot_x - imp.step_vector.x, 0.0);
    ImpactView {
        t: imp.t,
        step: imp.step,
        foot: origin + imp.step_vector,
        foot_velocity_pre: pose.velocity(&g.swing_foot, &imp.pre.dq),
        foot_velocity_post: base + pose.velocity(&g.swing_foot, &after),
        hip: origin + pose.position(&g.hip),
        hip_velocity_pre: pose.velocity(&g.hip, &imp.pre.dq),
        hip_velocity_post: base + pose.velocity(&g.hip, &after),
        impulse: Vec2::new(imp.impulse.tangential, imp.impulse.normal),
        kinetic_lost: model.kinetic_energy(&imp.pre) - model.kinetic_energy(&imp.post),
    }
}

/// The last impact at or before the tick shown, if it happened less than
/// [`IMPACT_SHOWN_S`] before it.
pub fn shown_impact(live: &Live) -> Option<&ImpactEvent> {
    let t = live.view_time();
    let imp = live
        .sim()
        .trajectory
        .impacts
        .iter()
        .rev()
        .find(|i| i.t <= t)?;
    (t - imp.t <= IMPACT_SHOWN_S).then_some(imp)
}

/// What the `impact` view draws of [`shown_impact`].
pub fn recent_impact(live: &Live) -> Option<ImpactView> {
    let imp = shown_impact(live)?;
    // The landing foot is the next step's stance foot.
    let samples = &live.sim().trajectory.samples;
    let foot_x = samples
        .get(samples.partition_point(|s| s.t < imp.t))
        .filter(|s| s.step == imp.step + 1)
        .map_or(live.sim().stance_foot_x(), |s| s.stance_foot_x);
    Some(impact_view(&live.sim().plant, imp, foot_x))
}

/// The energy account of the last step completed by the tick shown.
pub fn last_step_energy(live: &Live) -> Option<StepEnergy> {
    let t = live.view_time();
    let trajectory = &live.sim().trajectory;
    let imp = trajectory.impacts.iter().rev().find(|i| i.t <= t)?;
    step_energy(&live.sim().plant, trajectory, imp)
}
