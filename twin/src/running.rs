//! The floating twin running (book ch. 9): the same free-rooted multibody and foot balls as
//! walking's [`crate::floating`], driven by the running controller ([`RunningHzd`]) with the
//! phase logic of the exact [`RunSim`]: in stance the controller reads the state about the
//! stance foot, in flight the flight state (the angles about the leg that took off and the
//! world centre of mass). Take-off is the controller's decision, `H_s^f(q) ≤ 0` (checked
//! every rapier step): `on_take_off` plans the flight from the twin's state and rapier's
//! contact lets the foot go as the flight torques lift it. Landing is the other foot
//! touching the ground (rapier's contact, or its ball at y ≤ 0 going down): the labels
//! switch and `on_landing` gets the stance state about the new stance foot. Nothing applies
//! an impact map; rapier's contact stops the landing foot.
//!
//! The exact run beside it is [`RunSim`] from the same take-off state on the gait's orbit.
//! Two small functions of `walker-sim`'s `running` module are repeated here (the twin does
//! not depend on it): [`zeta_of`] and [`take_off_state`].

use crate::body;
use crate::floating::{FOOT_RADIUS, FloatingTwin};
use crate::metric::Metric;
use walker_control::Gains;
use walker_control::gait::hzd::on_manifold;
use walker_control::running::controller::RunningHzd;
use walker_control::running::gait::RunGait;
use walker_physics::kinematics::Link;
use walker_physics::running::flight::FlightState;
use walker_physics::running::hybrid::{Phase, RunController, RunEvent, RunSim};
use walker_physics::{Disturbances, Model, Outcome, SimConfig, State, Torques, Vec2};

/// Rapier's step (s): ten per 1 ms control period, as the walking twins'.
pub const DT: f64 = 1e-4;
/// The control period (s), zero-order hold.
pub const CONTROL_PERIOD: f64 = 1e-3;
/// Ground friction (book §9.5), the exact run's friction cone and the twin's ground.
pub const MU: f64 = 0.6;
/// The normal force is compared from this long after each landing (s), when rapier's contact
/// has resolved the touchdown (the exact model's landing is an instant impulse).
pub const SETTLE: f64 = 0.01;

/// `ζ = σ² / 2` of a stance state, σ its angular momentum about the stance leg end
/// (`walker_sim::running::zeta_of`).
pub fn zeta_of(model: &Model, x: &State) -> f64 {
    let sigma = (model.mass_matrix(&x.q) * x.dq)[4];
    0.5 * sigma * sigma
}

/// The take-off state on the stance manifold at `θ−` with `ζ = σ² / 2`
/// (`walker_sim::running::take_off_state`).
pub fn take_off_state(model: &Model, gait: &RunGait, zeta: f64) -> State {
    let (q, lambda) = on_manifold(&gait.stance, gait.stance.theta_minus);
    let inertia = -(model.mass_matrix(&q) * lambda)[4];
    let sigma = (2.0 * zeta.max(0.0)).sqrt();
    State::new(q, lambda * (sigma / inertia))
}

/// The gait's take-off state on its orbit.
pub fn orbit_take_off(model: &Model, gait: &RunGait) -> State {
    take_off_state(model, gait, zeta_of(model, &gait.stance.x_minus))
}

/// The running controller as `walker_sim::running::controller` builds it (thesis gains, no
/// torque limits, 1 kHz).
pub fn controller(model: &Model, gait: &RunGait) -> RunningHzd {
    RunningHzd::new(
        model.clone(),
        gait.clone(),
        Gains::thesis(),
        None,
        CONTROL_PERIOD,
    )
}

/// One stride, take-off to take-off (`walker_sim::running::StrideRow`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stride {
    /// ζ at the take-off that began the stride.
    pub zeta_take_off: f64,
    pub flight_time: f64,
    pub stance_time: f64,
    /// The advance of the stance foot from one take-off to the next, m.
    pub length: f64,
    pub period: f64,
}

/// What a run (twin or exact) measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Strides {
    pub strides: Vec<Stride>,
    /// Why it stopped early, if it did.
    pub fell: Option<String>,
    /// The largest stance normal force from [`SETTLE`] after each landing, N (the twin's
    /// averaged over each control period from rapier's contact impulses, the exact run's at
    /// each control sample).
    pub peak_normal: f64,
    /// The twin only: deepest foot penetration and largest stance-foot slip, m.
    pub max_penetration: f64,
    pub max_slip: f64,
    /// The largest normal force in the first [`SETTLE`] after a landing, N (the twin's
    /// includes rapier's resolution of the touchdown).
    pub landing_peak: f64,
}

impl Strides {
    fn mean(&self, f: impl Fn(&Stride) -> f64) -> f64 {
        self.strides.iter().map(f).sum::<f64>() / self.strides.len().max(1) as f64
    }
}

/// Rows from the take-offs `(t, foot x, state)` and landing times.
fn rows(model: &Model, take_offs: &[(f64, f64, State)], landings: &[f64]) -> Vec<Stride> {
    take_offs
        .windows(2)
        .zip(landings)
        .map(|(pair, &tl)| {
            let ((t0, x0, s0), (t1, x1, _)) = (pair[0], pair[1]);
            Stride {
                zeta_take_off: zeta_of(model, &s0),
                flight_time: tl - t0,
                stance_time: t1 - tl,
                length: x1 - x0,
                period: t1 - t0,
            }
        })
        .collect()
}

/// The exact run: [`RunSim`] from the orbit's take-off for `strides` strides (friction cone
/// enforced, μ = [`MU`]).
pub fn exact(model: &Model, gait: &RunGait, strides: usize) -> Strides {
    let mut ctl = controller(model, gait);
    let mut config = SimConfig {
        steps: strides + 1,
        mu: MU,
        control_period: CONTROL_PERIOD,
        ..SimConfig::default()
    };
    config.limits.enforce_friction = true;
    let x0 = orbit_take_off(model, gait);
    let sim = RunSim::from_take_off(
        model.clone(),
        config,
        Disturbances::default(),
        x0,
        0.0,
        &mut ctl,
    );
    let (trajectory, outcome) = sim.run(&mut ctl);
    let mut take_offs = Vec::new();
    let mut landings = Vec::new();
    for e in &trajectory.events {
        match e {
            RunEvent::TakeOff {
                t, foot_x, state, ..
            } => take_offs.push((*t, *foot_x, *state)),
            RunEvent::Landing { t, .. } => landings.push(*t),
            RunEvent::Impact { .. } => {}
        }
    }
    // The stance normal force from SETTLE after each landing (as the twin's is taken), and
    // the largest at all.
    let (mut peak_normal, mut landing_peak) = (0.0f64, 0.0f64);
    for s in trajectory
        .samples
        .iter()
        .filter(|s| s.phase == Phase::Stance)
    {
        let since = landings
            .iter()
            .rev()
            .find(|&&tl| tl <= s.t + 1e-12)
            .map_or(f64::INFINITY, |tl| s.t - tl);
        if since >= SETTLE - 1e-9 {
            peak_normal = peak_normal.max(s.grf.normal);
        } else {
            landing_peak = landing_peak.max(s.grf.normal);
        }
    }
    Strides {
        strides: rows(model, &take_offs, &landings),
        fell: match outcome {
            Outcome::Walked { .. } => None,
            Outcome::Fell { step, time, reason } => Some(format!(
                "the exact run fell in stride {} at t = {time:.3} s ({reason})",
                step + 1
            )),
        },
        peak_normal,
        max_penetration: 0.0,
        max_slip: 0.0,
        landing_peak,
    }
}

/// The floating twin running, with its controller and phase.
pub struct RunningTwin {
    pub model: Model,
    pub twin: FloatingTwin,
    pub controller: RunningHzd,
    pub phase: Phase,
    /// Time of the last take-off or landing, s.
    pub event_time: f64,
    /// In flight: whether leg end 1 has risen clear of the ground (1 mm).
    cleared: bool,
}

impl RunningTwin {
    /// The twin at the take-off state `x` (its stance foot on the ground at x = 0), taking
    /// off at once (as [`RunSim::from_take_off`]). `None` if the controller plans no flight.
    pub fn from_take_off(model: &Model, gait: &RunGait, x: &State, dt: f64) -> Option<Self> {
        let mut t = RunningTwin {
            model: model.clone(),
            twin: FloatingTwin::new(model, 0.0, x, dt),
            controller: controller(model, gait),
            phase: Phase::Stance,
            event_time: 0.0,
            cleared: false,
        };
        t.take_off().then_some(t)
    }

    /// The flight state of the twin now: its angles about the stance label's leg end and its
    /// world centre of mass.
    pub fn flight_state(&self) -> FlightState {
        let x = self.twin.state();
        let (_, _, com, com_velocity) = self.twin.motion(&self.model);
        FlightState {
            q: x.q,
            dq: x.dq,
            com,
            com_velocity,
        }
    }

    /// World x of a physical leg's contact point: its ball's centre plus the radius times
    /// its tibia's angle, which rolling leaves unchanged (the model's foot is a point).
    pub fn contact_x(&self, leg: usize) -> f64 {
        let (th, _) = body::absolute_state(&self.twin.state());
        let tibia = if leg == self.twin.stance {
            Link::StanceTibia
        } else {
            Link::SwingTibia
        };
        self.twin.feet()[leg].x + FOOT_RADIUS * th[tibia as usize]
    }

    fn take_off(&mut self) -> bool {
        self.phase = Phase::Flight;
        self.event_time = self.twin.t;
        self.cleared = false;
        let f = self.flight_state();
        self.controller.on_take_off(self.twin.t, &f)
    }

    /// The torques of the next control period.
    pub fn torques(&mut self) -> Torques {
        match self.phase {
            Phase::Stance => self.controller.stance(self.twin.t, &self.twin.state()),
            Phase::Flight => {
                let f = self.flight_state();
                self.controller.flight(self.twin.t, &f)
            }
        }
    }
}

/// An event of one rapier step of the running twin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TwinEvent {
    /// Took off from the stance foot at world x, with the stance state just before.
    TakeOff {
        foot_x: f64,
        state: State,
    },
    /// The other foot landed at world x.
    Landing {
        foot_x: f64,
    },
    Fell(&'static str),
}

impl RunningTwin {
    /// One rapier step under `u`, then the phase logic.
    pub fn step(&mut self, u: &Torques) -> Option<TwinEvent> {
        self.twin.advance(u, Vec2::zeros());
        self.twin.t += self.twin.world.integration_parameters.dt;
        let (s, o) = (self.twin.stance, 1 - self.twin.stance);
        let feet = self.twin.feet();
        match self.phase {
            Phase::Stance => {
                let x = self.twin.state();
                if self.controller.take_off_surface(&x.q) <= 0.0 {
                    let foot_x = self.contact_x(s);
                    return Some(if self.take_off() {
                        TwinEvent::TakeOff { foot_x, state: x }
                    } else {
                        TwinEvent::Fell("no flight could be planned from the twin's take-off")
                    });
                }
                if feet[o].y <= 1e-6 || self.twin.normal_impulse(o) > 0.0 {
                    return Some(TwinEvent::Fell("the swing foot touched down in stance"));
                }
            }
            Phase::Flight => {
                // Leg end 2's vertical velocity, from the flight state.
                let f = self.flight_state();
                let v2 = f.point_velocity(&self.model, &self.model.geometry.swing_foot);
                self.cleared |= feet[s].y > 1e-3;
                if self.cleared && (feet[s].y <= 0.0 || self.twin.normal_impulse(s) > 0.0) {
                    return Some(TwinEvent::Fell(
                        "the leg that took off came down first (flight scuff)",
                    ));
                }
                let down = self.twin.normal_impulse(o) > 0.0 || (feet[o].y <= 0.0 && v2.y < 0.0);
                if down {
                    self.twin.stance = o;
                    self.phase = Phase::Stance;
                    self.event_time = self.twin.t;
                    let post = self.twin.state();
                    self.controller.on_landing(self.twin.t, &post);
                    return Some(TwinEvent::Landing {
                        foot_x: self.contact_x(o),
                    });
                }
            }
        }
        let hip = self.twin.hip();
        if !(hip.y.is_finite() && hip.y > 0.4) {
            return Some(TwinEvent::Fell("hip below 0.4 m"));
        }
        if self.twin.t - self.event_time > 2.0 {
            return Some(TwinEvent::Fell("no take-off or landing for 2 s"));
        }
        None
    }
}

/// The twin run from the orbit's take-off for `strides` strides at rapier steps of `dt`.
pub fn twin(model: &Model, gait: &RunGait, strides: usize, dt: f64) -> Strides {
    let x0 = orbit_take_off(model, gait);
    let mut out = Strides {
        strides: Vec::new(),
        fell: None,
        peak_normal: 0.0,
        max_penetration: 0.0,
        max_slip: 0.0,
        landing_peak: 0.0,
    };
    let Some(mut run) = RunningTwin::from_take_off(model, gait, &x0, dt) else {
        out.fell = Some("no flight could be planned from the orbit's take-off".into());
        return out;
    };
    let start_x = run.contact_x(run.twin.stance);
    let mut take_offs = vec![(0.0, start_x, x0)];
    let mut landings = Vec::new();
    let substeps = (CONTROL_PERIOD / dt).round().max(1.0) as usize;
    let mut stance_range = (0.0f64, 0.0f64);
    'run: while landings.len() < strides + 1 {
        let u = run.torques();
        if !u.iter().all(|v| v.is_finite()) {
            out.fell = Some(format!(
                "the controller's torques are not finite at t = {:.3} s ({} phase)",
                run.twin.t,
                run.phase.as_str()
            ));
            break;
        }
        let (mut impulse, mut ran) = (0.0, 0);
        let start = run.twin.t;
        for _ in 0..substeps {
            let event = run.step(&u);
            ran += 1;
            let feet = run.twin.feet();
            for f in feet {
                out.max_penetration = out.max_penetration.max(-f.y);
            }
            if run.phase == Phase::Stance {
                impulse += run.twin.normal_impulse(run.twin.stance);
                let x = run.contact_x(run.twin.stance);
                stance_range = (stance_range.0.min(x), stance_range.1.max(x));
            }
            match event {
                None => {}
                Some(TwinEvent::TakeOff { foot_x, state }) => {
                    out.max_slip = out.max_slip.max(stance_range.1 - stance_range.0);
                    take_offs.push((run.twin.t, foot_x, state));
                    break;
                }
                Some(TwinEvent::Landing { foot_x }) => {
                    landings.push(run.twin.t);
                    stance_range = (foot_x, foot_x);
                    impulse = 0.0;
                    ran = 0;
                    break;
                }
                Some(TwinEvent::Fell(why)) => {
                    out.fell = Some(format!(
                        "the twin fell at t = {:.3} s in stride {}: {why}",
                        run.twin.t,
                        landings.len() + 1
                    ));
                    break 'run;
                }
            }
        }
        if ran > 0 && impulse > 0.0 {
            let force = impulse / (ran as f64 * dt);
            if start - run.event_time >= SETTLE - 1e-9 {
                out.peak_normal = out.peak_normal.max(force);
            } else {
                out.landing_peak = out.landing_peak.max(force);
            }
        }
    }
    out.strides = rows(model, &take_offs, &landings);
    out
}

/// The cross-check of a running gait: the twin against the exact run over `strides` strides
/// (10; 4 when `quick`).
pub fn run_running(model: &Model, gait: &RunGait, quick: bool) -> Vec<Metric> {
    let n = if quick { 4 } else { 10 };
    metrics(&exact(model, gait, n), &twin(model, gait, n, DT), n)
}

/// The metrics of a twin run against the exact one.
pub fn metrics(exact: &Strides, twin: &Strides, n: usize) -> Vec<Metric> {
    let done = twin.strides.len();
    let fell = twin.fell.clone().unwrap_or_else(|| "no fall".into());
    let why_missing = |what: &str| -> Option<String> {
        if exact.strides.is_empty() {
            Some(format!(
                "{what}: the exact run has no stride ({})",
                exact.fell.as_deref().unwrap_or("?")
            ))
        } else if twin.strides.is_empty() {
            Some(format!("{what}: the twin ran no stride ({fell})"))
        } else {
            None
        }
    };
    let relative = |name: &str, f: &dyn Fn(&Stride) -> f64, tolerance: f64, why: &str| {
        let (a, b) = (exact.mean(f), twin.mean(f));
        match why_missing(name) {
            Some(w) => Metric {
                name: name.into(),
                value: f64::NAN,
                tolerance,
                unit: "",
                why: w,
            },
            None => Metric {
                name: name.into(),
                value: (b - a).abs() / a.abs(),
                tolerance,
                unit: "relative",
                why: format!("twin {b:.4}, exact {a:.4}: {why}"),
            },
        }
    };
    let speed = |s: &Strides| {
        s.strides.iter().map(|r| r.length).sum::<f64>()
            / s.strides.iter().map(|r| r.period).sum::<f64>()
    };
    let mut out = vec![Metric {
        name: "running twin: strides run without a fall".into(),
        value: (n - done.min(n)) as f64,
        tolerance: 0.0,
        unit: "strides short",
        why: format!(
            "{done} of {n} strides (exact: {}); {fell}",
            exact.strides.len()
        ),
    }];
    out.push(relative(
        "running twin: mean stride length",
        &|r| r.length,
        0.01,
        "contact points, rolling taken out; the length follows ζ (the exact run's strides \
         lengthen 0.46 mm per unit of ζ), and 1 % (4.6 mm) is the length at a ζ 3 % off",
    ));
    out.push(relative(
        "running twin: mean stride period",
        &|r| r.period,
        0.01,
        "the twin settles on its own orbit, ζ up to 3 % off (below); σ and the speeds go as \
         √ζ, half of that",
    ));
    out.push(relative(
        "running twin: mean flight time",
        &|r| r.flight_time,
        0.02,
        "the take-off's vertical speed goes as √ζ (up to 1.5 %), and the landing is found \
         to a rapier step (0.1 ms of 131)",
    ));
    let (sa, sb) = (speed(exact), speed(twin));
    out.push(match why_missing("running twin: speed") {
        Some(w) => Metric {
            name: "running twin: speed".into(),
            value: f64::NAN,
            tolerance: 0.01,
            unit: "",
            why: w,
        },
        None => Metric {
            name: "running twin: speed".into(),
            value: (sb - sa).abs() / sa,
            tolerance: 0.01,
            unit: "relative",
            why: format!(
                "twin {sb:.4} m/s, exact {sa:.4} m/s: total length over total time, the two above"
            ),
        },
    });
    out.push(relative(
        "running twin: mean ζ at take-off",
        &|r| r.zeta_take_off,
        0.03,
        "ζ is the stride map's state (book 9.36): each landing the contact resolves over a few \
         steps perturbs it (the twin's strides scatter ±1 %), and the map's fixed point moves \
         by the perturbation over 1 − its slope",
    ));
    let (pa, pb) = (exact.peak_normal, twin.peak_normal);
    let fall_note = twin
        .fell
        .as_ref()
        .map_or(String::new(), |f| format!("; {f}"));
    out.push(Metric {
        name: "running twin: peak stance normal force".into(),
        value: if pa > 0.0 && pb > 0.0 {
            (pb - pa).abs() / pa
        } else {
            f64::NAN
        },
        tolerance: 0.05,
        unit: "relative",
        why: format!(
            "twin {pb:.0} N (1 ms averages from {:.0} ms after each landing; in the landing's \
             resolution up to {:.0} N), exact {pa:.0} N (1 ms samples): the normal force goes \
             with ζ (up to 3 %) and the averaging{fall_note}",
            SETTLE * 1e3,
            twin.landing_peak
        ),
    });
    out.push(Metric {
        name: "running twin: stance-foot slip".into(),
        value: twin.max_slip,
        tolerance: 5e-3,
        unit: "m",
        why: "the contact point's travel in a stance (the ball's centre plus r times the \
              tibia's angle: rolling taken out); velocity-level friction, as the walking twins'"
            .into(),
    });
    out.push(Metric {
        name: "running twin: deepest foot penetration".into(),
        value: twin.max_penetration,
        tolerance: 1e-3,
        unit: "m",
        why: "rapier's contact softness at the landing".into(),
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The shipped `run-1.0` (a checkout without it fails here, not silently).
    fn gait(model: &Model) -> Option<RunGait> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/gaits/run-1.0.json");
        Some(RunGait::load(&path, model).expect("the shipped running gait loads"))
    }

    /// The twin runs the gait's strides without a fall, close to the exact run: every metric
    /// within its tolerance (docs/twin.md, "Running").
    #[test]
    fn running_twin_runs_the_gait() {
        let model = Model::rabbit();
        let Some(gait) = gait(&model) else {
            eprintln!("no assets/gaits/run-1.0.json: skipped");
            return;
        };
        let n = 4;
        let (e, t) = (exact(&model, &gait, n), twin(&model, &gait, n, DT));
        assert_eq!(e.strides.len(), n, "{:?}", e.fell);
        assert_eq!(t.strides.len(), n, "{:?}", t.fell);
        assert!(t.fell.is_none(), "{:?}", t.fell);
        // The twin takes off from the same state (the orbit's), then runs its own strides.
        assert_eq!(t.strides[0].zeta_take_off, e.strides[0].zeta_take_off);
        for (a, b) in e.strides.iter().zip(&t.strides) {
            assert!((a.length - b.length).abs() < 5e-3, "{a:?} {b:?}");
            assert!((a.flight_time - b.flight_time).abs() < 2e-3, "{a:?} {b:?}");
            assert!((a.period - b.period).abs() < 5e-3, "{a:?} {b:?}");
        }
        let metrics = metrics(&e, &t, n);
        assert_eq!(metrics.len(), 9);
        for m in &metrics {
            assert!(
                m.passed(),
                "{}: {} {} > {}: {}",
                m.name,
                m.value,
                m.unit,
                m.tolerance,
                m.why
            );
        }
    }

    /// A twin that does not run fails every stride metric and says why.
    #[test]
    fn a_twin_that_falls_fails_its_metrics_with_the_reason() {
        let row = Stride {
            zeta_take_off: 314.0,
            flight_time: 0.131,
            stance_time: 0.326,
            length: 0.458,
            period: 0.457,
        };
        let exact = Strides {
            strides: vec![row; 4],
            fell: None,
            peak_normal: 867.0,
            max_penetration: 0.0,
            max_slip: 0.0,
            landing_peak: 867.0,
        };
        let fell = Strides {
            strides: Vec::new(),
            fell: Some("the twin fell at t = 0.140 s in stride 1: hip below 0.4 m".into()),
            peak_normal: 0.0,
            max_penetration: 0.0,
            max_slip: 0.0,
            landing_peak: 0.0,
        };
        let m = metrics(&exact, &fell, 4);
        let failed: Vec<_> = m.iter().filter(|m| !m.passed()).collect();
        assert_eq!(failed.len(), 7, "{m:#?}");
        assert_eq!(m[0].value, 4.0);
        assert!(
            failed
                .iter()
                .all(|m| m.why.contains("hip below 0.4 m") || m.name.contains("normal force")),
            "{m:#?}"
        );
    }

    /// The numbers of docs/twin.md: 10 strides at three rapier steps.
    #[test]
    #[ignore = "diagnostic: prints the sweep"]
    fn running_twin_sweep() {
        let model = Model::rabbit();
        let Some(gait) = gait(&model) else {
            return;
        };
        let e = exact(&model, &gait, 10);
        println!("exact {e:#?}");
        for dt in [2e-4, 1e-4, 5e-5] {
            let t = twin(&model, &gait, 10, dt);
            println!("dt {dt}: twin {t:#?}");
            for m in metrics(&e, &t, 10) {
                println!(
                    "{} {} {:.4e} {}: {}",
                    m.passed(),
                    m.name,
                    m.value,
                    m.unit,
                    m.why
                );
            }
        }
    }
}
