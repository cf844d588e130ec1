//! The teaching views' numbers come from the model: the energy balance of each step closes,
//! and better with a finer integration.

use walker_sim::control::Scenario;
use walker_sim::control::scenario::PushSpec;
use walker_sim::physics::energy::step_energies;
use walker_sim::physics::{HybridSim, PushPoint, SimConfig};

/// Runs `scenario` with the controller sampled every `period` seconds.
fn run_at(scenario: &Scenario, period: f64) -> walker_sim::physics::Trajectory {
    let setup = scenario.build().unwrap();
    let config = SimConfig {
        control_period: period,
        ..setup.sim.config
    };
    let sim = HybridSim::new(
        setup.sim.plant.clone(),
        config,
        scenario.disturbances(),
        &setup.gait.x_minus,
    );
    let mut controller = setup.controller;
    let (trajectory, outcome) = sim.run(controller.as_mut());
    assert!(outcome.walked(), "{outcome:?}");
    trajectory
}

/// Runs the thesis gait under ctpd for six steps with a 40 N push in step 1 (on the torso's
/// centre of mass), at the given control period, and returns the worst |residual| / |motor
/// work| over the steps.
fn worst_balance(period: f64) -> (f64, Vec<walker_sim::physics::energy::StepEnergy>) {
    worst_balance_at(period, PushPoint::TorsoCom)
}

/// [`worst_balance`] with the push at `at`.
fn worst_balance_at(
    period: f64,
    at: PushPoint,
) -> (f64, Vec<walker_sim::physics::energy::StepEnergy>) {
    let scenario = Scenario {
        steps: 6,
        push: vec![PushSpec {
            force: 40.0,
            vertical: 0.0,
            step: Some(1),
            start: None,
            end: None,
            at,
            ..PushSpec::default()
        }],
        ..Scenario::default()
    };
    let setup = scenario.build().unwrap();
    let config = SimConfig {
        control_period: period,
        ..setup.sim.config
    };
    let x0 = setup.gait.x_minus;
    let sim = HybridSim::new(
        setup.sim.plant.clone(),
        config,
        scenario.disturbances(),
        &x0,
    );
    let mut controller = setup.controller;
    let (trajectory, outcome) = sim.run(controller.as_mut());
    assert!(outcome.walked(), "{outcome:?}");
    let steps = step_energies(&setup.sim.plant, &trajectory);
    assert_eq!(steps.len(), 6);
    let worst = steps
        .iter()
        .map(|e| e.residual().abs() / e.motor_work.abs())
        .fold(0.0, f64::max);
    (worst, steps)
}

/// Per step, impact loss aside: ΔE = motor work − friction loss + push work, to 0.1 % of the
/// motor work; the push does work in step 1 only; every impact loses kinetic energy; and the
/// residual shrinks when the control period (and with it the RK4 step and the quadrature)
/// is halved.
#[test]
fn the_energy_balance_of_each_step_closes() {
    let (worst, steps) = worst_balance(1e-3);
    for e in &steps {
        assert!(e.motor_work > 1.0 && e.friction_loss > 0.1, "{e:?}");
        assert!(e.impact_loss > 0.5, "{e:?}");
        assert_eq!(e.push_work != 0.0, e.step == 1, "{e:?}");
    }
    assert!(steps[1].push_work > 1.0, "{:?}", steps[1]);
    assert!(worst < 1e-3, "worst residual {worst:.2e} of the motor work");
    let (finer, _) = worst_balance(5e-4);
    // Second order: halving the period quarters it.
    assert!(finer < worst / 3.0, "{finer:.2e} vs {worst:.2e}");
    println!("worst residual / motor work: {worst:.2e} at 1 ms, {finer:.2e} at 0.5 ms");
}

/// A push at the hip is counted at the hip: the 40 N hip push of step 1 does its work on the
/// hip's displacement, and that step closes like the others (to 0.1 % of the motor work; it
/// was multiplied by the torso's displacement and left 0.49 J, 2 % of the motor work).
#[test]
fn a_hip_push_is_counted_at_the_hip() {
    let (worst, steps) = worst_balance_at(1e-3, PushPoint::Hip);
    let residuals: Vec<f64> = steps.iter().map(|e| e.residual().abs()).collect();
    let others = residuals
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != 1)
        .map(|(_, r)| *r)
        .fold(0.0, f64::max);
    assert!(steps[1].push_work > 1.0, "{:?}", steps[1]);
    assert!(
        worst < 1e-3,
        "worst residual {worst:.2e} of the motor work: {residuals:?}"
    );
    assert!(
        residuals[1] < 3.0 * others.max(1e-3),
        "the hip-push step leaves {:.3} J, the others at most {others:.3} J",
        residuals[1]
    );
    println!(
        "hip push: work {:.3} J, residual {:.2e} J (others at most {others:.2e} J)",
        steps[1].push_work, residuals[1]
    );
}

/// The worst gap, over the outputs and the 150 ms after a push, between the recorded
/// outputs and the PD closed loop `y'' = −Kp y − Kd y'` (thesis (3.70), (3.72)) integrated
/// from where the push left them; and the largest output then.
fn pd_decay_gap(step0: &[walker_sim::physics::Sample]) -> (f64, f64) {
    use walker_sim::control::gait::hzd::Outputs;
    use walker_sim::control::{Gains, Gait};
    let (gait, gains) = (Gait::thesis(), Gains::thesis());
    let from = step0.iter().position(|s| s.t >= 0.15).unwrap();
    let o0 = Outputs::new(&gait, &step0[from].state);
    let mut gap = 0.0f64;
    for j in 0..4 {
        let (mut y, mut dy, mut t) = (o0.y[j], o0.dy[j], step0[from].t);
        let h = 1e-5;
        for s in step0[from..].iter().take_while(|s| s.t <= 0.3) {
            while t + h <= s.t + 1e-12 {
                // RK2 on the linear closed loop, fine enough at 10 µs.
                let f = |y: f64, dy: f64| -gains.kp[j] * y - gains.kd[j] * dy;
                let (ym, dym) = (y + 0.5 * h * dy, dy + 0.5 * h * f(y, dy));
                (y, dy) = (y + h * dym, dy + h * f(ym, dym));
                t += h;
            }
            gap = gap.max((Outputs::new(&gait, &s.state).y[j] - y).abs());
        }
    }
    (gap, o0.y.amax())
}

/// The `constraints` view plots `y = h(q) − h_d(θ)` (thesis (3.3)): equal, to 1e-12, to the
/// outputs recomputed here from the recorded states with the Bézier polynomials written out
/// (thesis (3.29)–(3.30)); and after a push, unsaturated computed torque brings them back as
/// the PD gains predict, each output following `y'' = −Kp y − Kd y'` from where the push
/// left it: within 15 % of the displacement with the controller sampled at 1 kHz (11 %
/// measured: the torque is held over each period while the state moves, the zero-order
/// hold's error), within 2 % at 10 kHz (1.2 %): first order in the period.
#[test]
fn the_constraints_view_plots_the_outputs_and_they_decay_as_the_gains_say() {
    use walker_sim::control::Gait;
    let scenario = Scenario {
        steps: 2,
        push: vec![PushSpec {
            force: 60.0,
            vertical: 0.0,
            step: None,
            start: Some(0.05),
            end: Some(0.15),
            ..PushSpec::default()
        }],
        ..Scenario::default()
    };
    let gait = Gait::thesis();
    let step0 = |period: f64| -> Vec<walker_sim::physics::Sample> {
        run_at(&scenario, period)
            .samples
            .into_iter()
            .filter(|s| s.step == 0)
            .collect()
    };
    let samples = step0(1e-3);
    let plotted = walker_app::viewer::teach::constraint_outputs(&gait, &samples);
    // h_d(s) by the Bernstein form, independently of the library's evaluation.
    let m = gait.alpha.ncols() - 1;
    let binomial = |k: usize| (0..k).fold(1.0, |c, i| c * (m - i) as f64 / (i + 1) as f64);
    let mut worst = 0.0f64;
    for (s, (t, y)) in samples.iter().zip(&plotted) {
        assert_eq!(*t, s.t);
        let q = s.state.q;
        let theta = -q[0] - 0.5 * q[2] - q[4];
        let sp = (theta - gait.theta_plus) / (gait.theta_minus - gait.theta_plus);
        for j in 0..4 {
            let hd: f64 = (0..=m)
                .map(|k| {
                    gait.alpha[(j, k)]
                        * binomial(k)
                        * sp.powi(k as i32)
                        * (1.0 - sp).powi((m - k) as i32)
                })
                .sum();
            worst = worst.max((y[j] - (q[j] - hd)).abs());
        }
    }
    assert_eq!(plotted.len(), samples.len());
    assert!(
        worst < 1e-12,
        "plotted outputs differ from h(q) - h_d(θ) by {worst:e}"
    );
    let (gap, peak) = pd_decay_gap(&samples);
    assert!(
        peak > 5e-3,
        "the push moved the robot off its constraints ({peak})"
    );
    let (fine_gap, fine_peak) = pd_decay_gap(&step0(1e-4));
    println!(
        "PD decay: gap {gap:.2e} of {peak:.2e} at 1 kHz, {fine_gap:.2e} of {fine_peak:.2e} at 10 kHz"
    );
    assert!(gap < 0.15 * peak, "{gap:e} of {peak:e}");
    assert!(fine_gap < 0.02 * fine_peak, "{fine_gap:e} of {fine_peak:e}");
    assert!(fine_gap < gap / 5.0);
}

/// The `zero-dynamics` and `stride-map` views: the drawn orbit is `ZeroDynamics`' (to 1e-9,
/// and it closes: the step ends at ζ* and the impact maps it to δ² ζ*); a walk under computed
/// torque on a designed gait settles onto it (within 0.2 % of ζ*; 0.06 % measured); the
/// robot's ζ- converges to the fixed point ζ* (0.3 % after 25 steps) at the rate δ² (book
/// Theorem 5.5), and the cobweb of ρ from the first step ends at ζ*.
#[test]
fn the_zero_dynamics_views_draw_the_hzd_and_the_walk_converges_onto_it() {
    use walker_app::viewer::teach::{ZD_SAMPLES, cobweb, orbit, phase_point, zeta_minus};
    use walker_sim::control::Gait;
    use walker_sim::control::gait::zero_dynamics::ZeroDynamics;
    use walker_sim::physics::Model;
    // A designed gait: its x- lies on its own constraint surface (the thesis gait's rounded
    // coefficients put it 0.004 rad off, and its walk settles 1.5 % of ζ* below the orbit).
    let gait_path = walker_tests::repo().join("assets/gaits/hzd-0.8.json");
    let gait = Gait::load(&gait_path).unwrap();
    let model = Model::rabbit();
    let zd = ZeroDynamics::new(&model, &gait, ZD_SAMPLES);
    let drawn = orbit(&zd);
    assert_eq!(drawn.len(), zd.theta.len());
    for (i, p) in drawn.iter().enumerate() {
        assert!((p[0] - zd.theta[i]).abs() < 1e-9);
        assert!((p[1] - (zd.delta_zero_sq * zd.zeta_star - zd.v_zero[i])).abs() < 1e-9);
    }
    let last = drawn.last().unwrap();
    assert!((last[0] - zd.theta_minus).abs() < 1e-9 && (last[1] - zd.zeta_star).abs() < 1e-9);
    assert!((drawn[0][1] - zd.delta_zero_sq * zd.zeta_star).abs() < 1e-9);

    let run = walker_sim::run::run(&Scenario {
        steps: 25,
        gait: Some(gait_path),
        ..Scenario::default()
    })
    .unwrap();
    let zeta = zeta_minus(&model, &run.trajectory);
    assert_eq!(zeta.len(), 25);
    let z_star = zd.zeta_star;
    let final_error = (zeta[24] - z_star).abs() / z_star;
    assert!(
        final_error < 0.01,
        "ζ- ends at {} against ζ* = {z_star}",
        zeta[24]
    );
    // The contraction step to step, while the error is large enough to measure.
    // (From step 2: the walk starts off the constraint surface.)
    let ratios: Vec<f64> = (2..9)
        .map(|k| (zeta[k + 1] - zeta[24]) / (zeta[k] - zeta[24]))
        .collect();
    for r in &ratios {
        assert!(
            (r - zd.delta_zero_sq).abs() < 0.05,
            "{ratios:?} vs δ² {}",
            zd.delta_zero_sq
        );
    }
    // The last step's (θ, ζ) path lies on the drawn orbit.
    let last_step: Vec<_> = run
        .trajectory
        .samples
        .iter()
        .filter(|s| s.step == 24)
        .collect();
    let on_orbit = |theta: f64| {
        let rising = drawn[1][0] > drawn[0][0];
        let i = drawn
            .partition_point(|p| if rising { p[0] < theta } else { p[0] > theta })
            .clamp(1, drawn.len() - 1);
        let (a, b) = (drawn[i - 1], drawn[i]);
        a[1] + (b[1] - a[1]) * (theta - a[0]) / (b[0] - a[0])
    };
    let worst = last_step
        .iter()
        .map(|s| {
            let p = phase_point(&model, &s.state);
            (p[1] - on_orbit(p[0])).abs() / z_star
        })
        .fold(0.0, f64::max);
    println!("final ζ- error {final_error:.2e}, off the orbit {worst:.2e} of ζ*");
    assert!(
        worst < 2e-3,
        "the settled walk is {worst:.3} of ζ* off the HZD orbit"
    );
    let web = cobweb(|z| zd.rho(z), zeta[0], 100);
    let end = web.last().unwrap();
    assert!(
        (end[0] - z_star).abs() < 1e-9 && (end[1] - z_star).abs() < 1e-9,
        "{end:?}"
    );
}

/// The `impact` view: at each impact the landing foot stops (its velocity after the impact
/// map is zero), the ground's impulse F2 is the change of the walker's linear momentum
/// (thesis (2.18): `D (q'+ − q'-) = E2ᵀ F2`), and the kinetic energy lost is the energy
/// account's impact loss, always positive.
#[test]
fn the_impact_view_draws_a_stopping_foot_and_the_impulse_that_stops_it() {
    use walker_app::viewer::teach::impact_view;
    use walker_sim::physics::Model;
    use walker_sim::physics::kinematics::Pose;
    let model = Model::rabbit();
    let run = walker_sim::run::run(&Scenario {
        steps: 6,
        push: vec![PushSpec {
            force: 40.0,
            vertical: 0.0,
            step: Some(2),
            start: None,
            end: None,
            ..PushSpec::default()
        }],
        ..Scenario::default()
    })
    .unwrap();
    let accounts = step_energies(&model, &run.trajectory);
    let mass = model.total_mass();
    for (imp, account) in run.trajectory.impacts.iter().zip(&accounts) {
        let foot_x = run
            .trajectory
            .samples
            .iter()
            .find(|s| s.step == imp.step + 1)
            .map_or(0.0, |s| s.stance_foot_x);
        let v = impact_view(&model, imp, foot_x);
        assert!(v.foot_velocity_pre.norm() > 0.1, "{v:?}");
        assert!(
            v.foot_velocity_post.norm() < 1e-9,
            "the landing foot moves on: {v:?}"
        );
        assert!(
            (v.foot.x - foot_x).abs() < 1e-12 && v.foot.y.abs() < 1e-9,
            "{v:?}"
        );
        // Linear momentum: the total mass times the velocity of the centre of mass (the old
        // stance foot's lift-off velocity plus the motion relative to it after the impact).
        let map = model.impact(&imp.pre);
        let pose = Pose::new(&imp.pre.q);
        let before = pose.velocity(model.first_moments(), &imp.pre.dq);
        let after = pose.velocity(model.first_moments(), &map.rates_before_relabel)
            + map.old_stance_foot_velocity * mass;
        let change = after - before;
        assert!(
            (change - v.impulse).norm() < 1e-9 * v.impulse.norm().max(1.0),
            "Δ momentum {change:?} vs impulse {:?}",
            v.impulse
        );
        assert!(v.kinetic_lost > 0.5);
        assert!((v.kinetic_lost - account.impact_loss).abs() < 1e-12);
    }
}

/// The shipped lessons load, each with its views and captions in order; a caption shows
/// from its time until the next.
#[test]
fn the_shipped_lessons_load_with_their_views_and_captions() {
    use walker_app::viewer::lesson::{Lesson, scan};
    // A lesson names its scenario relative to the repository root, as the window is run
    // from there (no other test of this file reads a relative path).
    std::env::set_current_dir(walker_tests::repo()).unwrap();
    let lessons = scan(std::path::Path::new("assets/lessons"));
    assert!(lessons.len() >= 3, "{lessons:?}");
    for (path, title) in &lessons {
        let lesson = Lesson::load(path).unwrap();
        assert_eq!(&lesson.title, title);
        assert_ne!(lesson.overlays, Default::default(), "{title}: no view");
        assert!(lesson.captions.len() >= 3, "{title}");
        let c = &lesson.captions;
        assert_eq!(lesson.caption_at(c[1].t), Some(c[1].text.as_str()));
        assert_eq!(lesson.caption_at(c[1].t - 1e-9), Some(c[0].text.as_str()));
        assert_eq!(lesson.caption_at(1e9), Some(c[c.len() - 1].text.as_str()));
    }
}
