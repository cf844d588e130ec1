//! The checks of the analytic plant against the rapier twins (`walker crosscheck`).
//!
//! Each [`Metric`] carries its tolerance and the reason for it, so the command line, the
//! tests and the README state the same thing.

use crate::floating::ClosedLoop;
use crate::floating::FOOT_RADIUS;
use crate::footed::{FootedLoop, IMPACT_TICKS, Pinned, SETTLE, Skeleton};
use crate::metric::Metric;
use crate::pinned::PinnedTwin;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use walker_control::feet::FeetGait;
use walker_control::feet::controller::FeetHzd;
use walker_control::{ComputedTorque, Gains, Gait};
use walker_physics::External;
use walker_physics::feet::hybrid::{FootConfig, FootState, FootedSim};
use walker_physics::feet::{DOF, Feet, Phase, SOLE};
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
        let extrapolated = richardson(one_step);
        let err = (extrapolated - exact).amax() / (1.0 + exact.amax());
        worst = worst.max(err);
    }
    worst
}

/// The step of the one-step finite differences of the instantaneous checks (s).
const FD_STEP: f64 = 1e-5;

/// Richardson extrapolation of a one-step finite difference `a(dt)`: `2 a(dt/2) − a(dt)` at
/// [`FD_STEP`], which cancels the first-order term of rapier's step.
fn richardson<T>(one_step: impl Fn(f64) -> T) -> T
where
    T: std::ops::Mul<f64, Output = T> + std::ops::Sub<Output = T>,
{
    one_step(FD_STEP / 2.0) * 2.0 - one_step(FD_STEP)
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

/// A walker with feet, instantaneous: at `n` random states near the gait's post-impact state
/// `x0` (joints ±0.3 rad, rates ±3 rad/s, torques within the limits) rapier's accelerations
/// against the model's, in `phase`: welded at the stance toe against the flat phase (10.3)
/// (`q_N` as at `x0`, `q_N' = 0`), hinged there against the roll (10.1) (the sole 0 to 0.3
/// rad up from flat). Richardson-extrapolated as [`instantaneous`]; the largest error relative
/// to `1 + |q''|`.
pub fn feet_instantaneous(sk: &Skeleton, x0: &FootState, phase: Phase, n: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let model = &sk.model;
    let limits = model.tree.torque_limits.clone();
    let mut worst = 0.0f64;
    for _ in 0..n {
        let mut q = DVector::from_fn(DOF, |i, _| x0[i] + rng.random_range(-0.3..0.3));
        let mut dq = DVector::from_fn(DOF, |_, _| rng.random_range(-3.0..3.0));
        match phase {
            Phase::Flat => (q[SOLE], dq[SOLE]) = (x0[SOLE], 0.0),
            Phase::Roll => q[SOLE] = x0[SOLE] - rng.random_range(0.0..0.3),
        }
        let u = DVector::from_fn(limits.len(), |i, _| rng.random_range(-limits[i]..limits[i]));
        let Some((exact, _)) = model.accelerations(phase, &q, &dq, &u, &External::default()) else {
            return f64::NAN;
        };
        let one_step = |dt: f64| {
            let mut twin = Pinned::new(sk, phase, &q, &dq, dt);
            let (_, v0) = twin.state(sk);
            twin.step(sk, u.as_slice());
            (twin.state(sk).1 - v0) / dt
        };
        let err = (richardson(one_step) - &exact).amax() / (1.0 + exact.amax());
        worst = worst.max(err);
    }
    worst
}

/// The analytic run of a gait with feet ([`FootedSim`] under the same controller) from `x0`:
/// each step's time, length, flat phase (s) and the old stance heel's height at the impact
/// (m).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FootSteps {
    pub times: Vec<f64>,
    pub lengths: Vec<f64>,
    pub flat_times: Vec<f64>,
    pub heel_heights: Vec<f64>,
    pub outcome: String,
}

impl FootSteps {
    /// Walks `steps` steps of `gait` on the analytic model.
    pub fn analytic(
        model: &Feet,
        gait: &FeetGait,
        x0: &FootState,
        steps: usize,
        config: &FootConfig,
    ) -> FootSteps {
        let config = FootConfig { steps, ..*config };
        let mut sim = FootedSim::new(model.clone(), config, *x0);
        let mut ctl = FeetHzd::new(model.clone(), gait.clone(), FeetHzd::OMEGA);
        let outcome = sim.run(&mut ctl);
        let mut out = FootSteps {
            outcome: outcome.to_string(),
            ..FootSteps::default()
        };
        let (mut t0, mut x0) = (0.0, 0.0);
        for (k, landing) in sim.impacts.iter().enumerate() {
            out.times.push(landing.t - t0);
            out.lengths.push(landing.stance_x - x0);
            let roll = sim
                .samples
                .iter()
                .find(|s| s.step == k && s.phase == Phase::Roll)
                .map_or(landing.t, |s| s.t);
            out.flat_times.push(roll - t0);
            // The configuration is continuous through the impact: the old stance heel is the
            // new swing heel.
            out.heel_heights
                .push(model.toe_heel(1, &landing.impact.q).1.y);
            (t0, x0) = (landing.t, landing.stance_x);
        }
        out
    }

    /// The twin's, from its landings.
    pub fn of_twin(run: &FootedLoop) -> FootSteps {
        let mut t0 = 0.0;
        let mut out = FootSteps {
            outcome: run.fell.clone().unwrap_or_else(|| "walked".into()),
            flat_times: run.flat_times.clone(),
            ..FootSteps::default()
        };
        for l in &run.landings {
            out.times.push(l.t - t0);
            out.lengths.push(l.step_length);
            out.heel_heights.push(l.heel_height);
            t0 = l.t;
        }
        out
    }

    /// Mean speed over the steps (m/s).
    pub fn speed(&self) -> f64 {
        self.lengths.iter().sum::<f64>() / self.times.iter().sum::<f64>()
    }
}

/// The largest difference of two series, step by step (infinite if one is short of `n`).
fn worst_step(a: &[f64], b: &[f64], n: usize) -> f64 {
    if a.len() < n || b.len() < n {
        return f64::INFINITY;
    }
    worst(a.iter().zip(b).take(n).map(|(x, y)| (x - y).abs()))
}

/// [`worst_step`] relative to the analytic run's mean.
fn worst_relative(a: &[f64], b: &[f64], n: usize) -> f64 {
    worst_step(a, b, n) / mean(b)
}

/// The largest of a series, NaN if any is (so that a metric of it fails rather than skip it).
fn worst(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |w, x| {
        if x.is_nan() || w.is_nan() {
            f64::NAN
        } else {
            w.max(x)
        }
    })
}

/// Every check of a walker with feet against its twin (`quick`: 100 random states, not 1000,
/// and 5 steps, not 10), from the gait's post-impact state `x0` on its orbit.
pub fn run_feet(sk: &Skeleton, gait: &FeetGait, x0: &FootState, quick: bool) -> Vec<Metric> {
    let n = if quick { 100 } else { 1000 };
    let steps = if quick { 5 } else { 10 };
    let mut metrics = Vec::new();
    for (phase, what) in [
        (Phase::Flat, "flat phase (10.3), welded at the toe"),
        (Phase::Roll, "toe roll (10.1), hinged at the toe"),
    ] {
        metrics.push(Metric {
            name: format!("instantaneous: rapier q'' vs the {what}, {n} random states"),
            value: feet_instantaneous(sk, x0, phase, n, 7),
            tolerance: 1e-6,
            unit: "relative",
            why: "Richardson-extrapolated from steps of 1e-5 and 5e-6 s, as RABBIT's".into(),
        });
    }
    let config = FootConfig::default();
    let twin = FootedLoop::run(sk, gait, x0, steps, &config, FLOATING_DT);
    metrics.extend(feet_closed_loop_metrics(sk, gait, x0, &twin, steps));
    metrics
}

/// The floating twin's rapier step (s).
pub const FLOATING_DT: f64 = 1e-4;

/// The closed-loop metrics of a walker with feet: the twin's run against the analytic run of
/// the same gait from the same state, `steps` steps.
pub fn feet_closed_loop_metrics(
    sk: &Skeleton,
    gait: &FeetGait,
    x0: &FootState,
    twin: &FootedLoop,
    steps: usize,
) -> Vec<Metric> {
    let model = &sk.model;
    let analytic = FootSteps::analytic(model, gait, x0, steps, &FootConfig::default());
    let ours = FootSteps::of_twin(twin);
    let weight = model.tree.mass() * model.tree.gravity_acceleration();
    // No flat period or no landing measured is no agreement.
    let none = |empty: bool| if empty { f64::INFINITY } else { 0.0 };
    let cop = none(twin.contact.is_empty())
        + worst(twin.contact.iter().map(|c| (c.cop - c.model_cop).abs()));
    let normal = none(twin.contact.is_empty())
        + worst(
            twin.contact
                .iter()
                .map(|c| (c.normal - c.model_normal).abs()),
        ) / weight;
    let impact =
        none(twin.impact_rate_error.is_empty()) + worst(twin.impact_rate_error.iter().copied());

    let r = FOOT_RADIUS * 1e3;
    vec![
        Metric {
            name: format!(
                "closed loop with contacts: steps walked by the floating twin, of {steps}"
            ),
            value: steps as f64 - twin.landings.len() as f64,
            tolerance: 0.0,
            unit: "steps short",
            why: format!(
                "the analytic run: {}; the twin: {}",
                analytic.outcome, ours.outcome
            ),
        },
        Metric {
            name: "closed loop: step length, twin vs analytic run, worst step".into(),
            value: worst_step(&ours.lengths, &analytic.lengths, steps),
            tolerance: 5e-3,
            unit: "m",
            why: format!(
                "mean {:.4} m (analytic {:.4}): footprints toe to toe; the {r:.0} mm toe ball \
                 rolls forward on the ground as the foot turns (the model's toe is a point) and \
                 the stance foot sits in the ground by the contact's softness",
                mean(&ours.lengths),
                mean(&analytic.lengths)
            ),
        },
        Metric {
            name: "closed loop: step period, twin vs analytic run, worst step".into(),
            value: worst_relative(&ours.times, &analytic.times, steps),
            tolerance: 0.03,
            unit: "of the mean",
            why: format!(
                "mean {:.4} s (analytic {:.4}): the closed loop settles on a nearby orbit of the \
                 twin's; a step's difference (~1 %: the landings resolved over ~10 ms, the \
                 rolling toe) is amplified 1/(1 − λ) ≈ 2.5 times by the stride map (λ ≈ 0.6)",
                mean(&ours.times),
                mean(&analytic.times)
            ),
        },
        Metric {
            name: "closed loop: speed, twin vs analytic run".into(),
            value: (ours.speed() / analytic.speed() - 1.0).abs(),
            tolerance: 0.02,
            unit: "relative",
            why: format!(
                "{:.4} m/s (analytic {:.4}): the step lengths' and periods' differences",
                ours.speed(),
                analytic.speed()
            ),
        },
        Metric {
            name: "closed loop: flat phase, twin vs analytic run, worst step".into(),
            value: worst_relative(&ours.flat_times, &analytic.flat_times, steps),
            tolerance: 0.03,
            unit: "of the mean",
            why: format!(
                "mean {:.4} s (analytic {:.4}): the step period's reasons; the controller's \
                 switch θ_a = θ_a0- is located at rapier's steps (0.1 ms), as the simulator \
                 locates it inside a period",
                mean(&ours.flat_times),
                mean(&analytic.flat_times)
            ),
        },
        Metric {
            name: "closed loop: the stance heel's rise while the controller is flat".into(),
            value: twin.max_heel_lift,
            tolerance: 1e-3,
            unit: "m",
            why: format!(
                "the foot stays flat on its heel and toe balls, {:.0} ms after each landing on",
                SETTLE * 1e3
            ),
        },
        Metric {
            name: "closed loop: the old stance heel's height at each landing (the toe roll), twin vs analytic".into(),
            value: worst_step(&ours.heel_heights, &analytic.heel_heights, steps),
            tolerance: 3e-3,
            unit: "m",
            why: format!(
                "mean {:.4} m (analytic {:.4}): the foot rolls on its toe as the model's; the \
                 rolling toe ball and the earlier landing (the step length's reasons)",
                mean(&ours.heel_heights),
                mean(&analytic.heel_heights)
            ),
        },
        Metric {
            name: "closed loop: centre of pressure while flat, rapier's contacts vs (10.3) at the twin's state".into(),
            value: cop,
            tolerance: 2e-3,
            unit: "m",
            why: format!(
                "{} periods, the heel's and toe's impulses over each against the model's \
                 moment (10.3) at its start; rapier's CoP {:.4} to {:.4} m from the toe",
                twin.contact.len(),
                range(twin.contact.iter().map(|c| c.cop)).0,
                range(twin.contact.iter().map(|c| c.cop)).1,
            ),
        },
        Metric {
            name: "closed loop: normal force while flat, rapier's contacts vs (10.3) at the twin's state".into(),
            value: normal,
            tolerance: 1e-2,
            unit: "of the weight",
            why: "the impulses over a period against the model's force at its start".into(),
        },
        Metric {
            name: "closed loop: post-impact rates, rapier's contacts vs the impact map (10.7) of the twin's x-".into(),
            value: impact / twin.impact_jump,
            tolerance: 0.35,
            unit: "of the largest jump",
            why: format!(
                "{impact:.2} rad/s of jumps up to {:.1} rad/s; a flat landing on two balls rocks heel to toe \
                 (the sole at ±1 rad/s) for ~10 ms before it settles, where the model's impact \
                 is one instant; compared {} periods after the touchdown",
                twin.impact_jump,
                IMPACT_TICKS
            ),
        },
        Metric {
            name: "closed loop: the old stance foot's time on the ground after a landing".into(),
            value: twin.max_double_support,
            tolerance: 0.02,
            unit: "s",
            why: "the model's lifts at the impact (HI4.F, its velocity upward); rapier's once its \
                  contact has unloaded, while the landing rocks"
                .into(),
        },
        Metric {
            name: "closed loop: stance-toe slip (its material point, the ball's rolling taken out)".into(),
            value: twin.max_slip,
            tolerance: 5e-3,
            unit: "m",
            why: "friction 0.6 holds the toe up to the solver's velocity-level tolerance".into(),
        },
        Metric {
            name: "closed loop: deepest heel or toe penetration".into(),
            value: twin.max_penetration,
            tolerance: 1e-3,
            unit: "m",
            why: "rapier allows a small contact skin and penetration at landing".into(),
        },
    ]
}

/// The least and largest of a series.
fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}
