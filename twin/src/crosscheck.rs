//! The checks of the analytic plant against the rapier twins (`walker crosscheck`).
//!
//! Each [`Metric`] carries its tolerance and the reason for it, so the command line, the
//! tests and the README state the same thing.

use crate::floating::ClosedLoop;
use crate::metric::Metric;
use crate::pinned::PinnedTwin;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use walker_control::{ComputedTorque, Gains, Gait};
use walker_physics::{
    Config, Disturbances, HybridSim, Model, Rates, SimConfig, State, Torques, Trajectory,
};

/// Instantaneous dynamics: at `n` random states and torques, rapier's accelerations against
/// the analytic forward dynamics (thesis 2.13). Rapier's multibody step is first order in
/// `dt` (its joint damping and Coriolis terms are implicit), so its acceleration from one step
/// is `q'' + O(dt)`; Richardson extrapolation of the steps of `dt` and `dt/2` cancels the
/// first-order term. Returns the largest error relative to `1 + |q''|`.
pub fn instantaneous(model: &Model, n: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let gait = Gait::thesis();
    let base = model.impact(&gait.x_minus).post;
    let mut worst = 0.0f64;
    for _ in 0..n {
        let q = Config::from_fn(|i, _| base.q[i] + rng.random_range(-0.3..0.3));
        let dq = Rates::from_fn(|_, _| rng.random_range(-3.0..3.0));
        let u = Torques::from_fn(|i, _| {
            let l = if i < 2 { 75.0 } else { 50.0 };
            rng.random_range(-l..l)
        });
        let x = State::new(q, dq);
        let exact = model.forward_dynamics(&x, &u, None);
        let one_step = |dt: f64| {
            let mut twin = PinnedTwin::new(&model.params, 0.0, &x, dt);
            let v0 = twin.state().dq;
            twin.step(&u);
            (twin.state().dq - v0) / dt
        };
        let dt = 1e-5;
        let extrapolated = one_step(dt / 2.0) * 2.0 - one_step(dt);
        let err = (extrapolated - exact).amax() / (1.0 + exact.amax());
        worst = worst.max(err);
    }
    worst
}

/// The recorded first stance phase of the thesis gait under `ctpd` at 1 kHz.
pub fn reference_step(model: &Model) -> (Trajectory, State) {
    let gait = Gait::thesis();
    let config = SimConfig {
        steps: 1,
        ..SimConfig::default()
    };
    let mut ct = ComputedTorque::new(model.clone(), gait.clone(), Gains::thesis(), None);
    let sim = HybridSim::new(
        model.clone(),
        config,
        Disturbances::default(),
        &gait.x_minus,
    );
    let (traj, _) = sim.run(&mut ct);
    let pre = traj.impacts.first().map_or(gait.x_minus, |i| i.pre);
    (traj, pre)
}

/// Open loop: the recorded torques of one stance phase replayed in the pinned twin at `dt`
/// (each held over its 1 ms tick); the largest joint-angle difference from the analytic run,
/// at the analytic impact time.
pub fn open_loop(model: &Model, dt: f64) -> f64 {
    let (traj, pre) = reference_step(model);
    let Some(first) = traj.samples.first() else {
        return f64::NAN;
    };
    let mut twin = PinnedTwin::new(&model.params, 0.0, &first.state, dt);
    let impact_t = traj.impacts.first().map_or(f64::NAN, |i| i.t);
    let mut t = first.t;
    for (k, s) in traj.samples.iter().enumerate() {
        let end = traj.samples.get(k + 1).map_or(impact_t, |n| n.t);
        let substeps = ((end - t) / dt).round() as usize;
        for _ in 0..substeps {
            twin.step(&s.u);
        }
        t += substeps as f64 * dt;
    }
    (twin.state().q - pre.q).amax()
}

/// The pinned twin re-rooted at each impact (`pinned::walk`) against the analytic hybrid
/// simulation, both under ctpd from the thesis gait's x-: the largest step-length (m) and
/// landing-time (s) differences over `steps` steps (infinite if either falls short).
pub fn pinned_walk_errors(model: &Model, steps: usize) -> (f64, f64) {
    let gait = Gait::thesis();
    let ct = || ComputedTorque::new(model.clone(), gait.clone(), Gains::thesis(), None);
    let post = model.impact(&gait.x_minus).post;
    let landings = crate::pinned::walk(model, &mut ct(), &post, steps, 1e-4);
    let config = SimConfig {
        steps,
        ..SimConfig::default()
    };
    let sim = HybridSim::new(
        model.clone(),
        config,
        Disturbances::default(),
        &gait.x_minus,
    );
    let (traj, _) = sim.run(&mut ct());
    if landings.len() < steps || traj.impacts.len() < steps {
        return (f64::INFINITY, f64::INFINITY);
    }
    landings
        .iter()
        .zip(&traj.impacts)
        .fold((0.0f64, 0.0f64), |(l, t), (a, b)| {
            (
                l.max((a.step_length - b.step_vector.x).abs()),
                t.max((a.t - b.t).abs()),
            )
        })
}

/// Every check, as the command line prints them (`quick`: 100 random states, not 1000).
pub fn run(model: &Model, quick: bool) -> Vec<Metric> {
    let n = if quick { 100 } else { 1000 };
    let mut metrics = vec![Metric {
        name: format!("instantaneous: rapier q'' vs forward dynamics, {n} random states"),
        value: instantaneous(model, n, 7),
        tolerance: 1e-6,
        unit: "relative",
        why: "Richardson-extrapolated from steps of 1e-5 and 5e-6 s; the O(dt²) remainder and \
              round-off in (v1 - v0)/dt are ~5e-8"
            .into(),
    }];
    for (dt, tolerance) in [(1e-3, 2e-3), (1e-4, 2e-4)] {
        metrics.push(Metric {
            name: format!(
                "open loop: one stance replayed at dt = {dt:.0e} s, max |q - q_analytic| at impact"
            ),
            value: open_loop(model, dt),
            tolerance,
            unit: "rad",
            why:
                "rapier integrates semi-implicit Euler, first order: the divergence halves with dt"
                    .into(),
        });
    }
    let (length_error, _) = pinned_walk_errors(model, 5);
    metrics.push(Metric {
        name: "pinned twin re-rooted at impacts: 5 ctpd steps, max step-length difference".into(),
        value: length_error,
        tolerance: 1e-4,
        unit: "m",
        why: "the same impact map; the stance phases differ by rapier's first-order integration"
            .into(),
    });
    metrics.extend(ClosedLoop::run(model, 5, 1e-4).metrics());
    metrics
}
