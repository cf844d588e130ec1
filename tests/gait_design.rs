//! Gait design (thesis §3.5, book §6.3) and the gait library: the claims of the design issue.

use walker_sim::control::Gait;
use walker_sim::control::Scenario;
use walker_sim::control::controllers::mpc::{InnerInput, MpcOptions};
use walker_sim::control::controllers::schedule::{GaitSchedule, Phase};
use walker_sim::control::design::nlp::{SqpSettings, Status};
use walker_sim::control::design::{Design, DesignSpec, thesis_guess, variables_of};
use walker_sim::physics::{Controller, Model, Outcome};
use walker_tests::{repo, scratch, simulate, walker};

fn walked(v: &serde_json::Value) -> bool {
    v["outcome"] == "walked"
}

fn last_step(v: &serde_json::Value) -> (f64, f64) {
    let s = v["steps"].as_array().unwrap().last().unwrap().clone();
    (
        s["length_m"].as_f64().unwrap(),
        s["speed_mps"].as_f64().unwrap(),
    )
}

/// From the thesis initial guess (3.67)/(3.68), `walker optimize` designs a 0.8 m/s, 0.4 m
/// gait that meets every constraint to 1e-6, is exponentially stable, and walks.
#[test]
fn the_thesis_design_from_the_thesis_guess_meets_every_constraint_and_walks() {
    let out = scratch("design-0.8.json");
    let path = out.to_str().unwrap();
    let run = walker(&[
        "optimize",
        "--speed",
        "0.8",
        "--step-length",
        "0.4",
        "--mu",
        "0.6",
        "--hip-limit",
        "75",
        "--knee-limit",
        "50",
        "--out",
        path,
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stderr.contains("max violation"),
        "progress lines on stderr"
    );
    let j = run.json();
    assert_eq!(j["status"], "converged");
    let s = &j["statistics"];
    assert!(s["max_violation"].as_f64().unwrap() <= 1e-6, "{s}");
    let d2 = s["delta_zero_sq"].as_f64().unwrap();
    assert!(d2 > 0.0 && d2 < 1.0, "exponentially stable: δ² = {d2}");
    let (z, vmax) = (
        s["zeta_star"].as_f64().unwrap(),
        s["v_zero_max"].as_f64().unwrap(),
    );
    assert!(
        z > vmax / d2,
        "the fixed point exists (3.61): ζ* = {z}, V_max/δ² = {}",
        vmax / d2
    );
    assert!((s["speed_m_s"].as_f64().unwrap() - 0.8).abs() < 1e-3, "{s}");
    assert!(
        (s["step_length_m"].as_f64().unwrap() - 0.4).abs() < 1e-6,
        "{s}"
    );
    for (i, limit) in [75.0, 75.0, 50.0, 50.0].iter().enumerate() {
        assert!(
            s["peak_torque_nm"][i].as_f64().unwrap() <= limit + 1e-3,
            "{s}"
        );
    }
    // The gait file loads and walks 20 steps on the designed orbit under computed torque...
    let g = Gait::load(&out).unwrap();
    assert!(g.stats.is_some() && g.source.is_some());
    let ct = simulate(&["--gait", path, "--controller", "ctpd", "--steps", "20"]);
    assert!(walked(&ct), "{ct}");
    let (l, v) = last_step(&ct);
    assert!(
        (l - 0.4).abs() < 5e-3 && (v - 0.8).abs() < 1e-2,
        "{l} m at {v} m/s"
    );
    // ...and under the MPC with the zero-dynamics input u* as its inner input (4.3).
    let mpc = simulate(&[
        "--gait",
        path,
        "--controller",
        "mpc",
        "--mpc-inner",
        "u-star",
        "--steps",
        "20",
    ]);
    assert!(walked(&mpc), "{mpc}");
    let (l, v) = last_step(&mpc);
    assert!(
        (l - 0.4).abs() < 5e-3 && (v - 0.8).abs() < 1e-2,
        "{l} m at {v} m/s"
    );
    // The thesis' MPC as written predicts with ũ = u = 0 (4.3–4.4). On the thesis gait that
    // bias is small; this gait uses the friction cone to its limit (max |F_T/F_N| = 0.6), the
    // prediction's drift shortens the first step to 0.35 m, the torques saturate and a landing
    // slips in step 3. Pinned, so a change in either is noticed (README).
    let thesis_mpc = simulate(&["--gait", path, "--controller", "mpc", "--steps", "20"]);
    assert_eq!(thesis_mpc["fall"]["reason"], "slip", "{thesis_mpc}");
    assert_eq!(thesis_mpc["fall"]["step"], 3, "{thesis_mpc}");
}

/// Optimising from the thesis' own Table 3.1 gait returns a gait at least as good: its cost
/// is below the thesis gait's, and it is the optimum found from the thesis guess.
#[test]
fn optimising_from_the_thesis_gait_does_not_raise_the_cost() {
    let model = Model::rabbit();
    let design = Design::new(model.clone(), DesignSpec::default()).unwrap();
    let thesis = Gait::thesis();
    let thesis_cost = design.statistics(&thesis, 400).unwrap().cost;
    let settings = SqpSettings::default();
    let from_thesis = design
        .solve(&variables_of(&thesis), &settings, &mut |_| {})
        .unwrap();
    assert_eq!(from_thesis.status, Status::Converged);
    assert!(from_thesis.violation <= 1e-6);
    assert!(
        from_thesis.orbit.cost <= thesis_cost,
        "{} > thesis {thesis_cost}",
        from_thesis.orbit.cost
    );
    let from_guess = design
        .solve(&thesis_guess(&model, 0.4).unwrap(), &settings, &mut |_| {})
        .unwrap();
    let rel = (from_guess.orbit.cost - from_thesis.orbit.cost).abs() / from_guess.orbit.cost;
    assert!(
        rel < 1e-6,
        "{} vs {}",
        from_guess.orbit.cost,
        from_thesis.orbit.cost
    );
    // The rounded thesis gait costs about twice as much (3454 against 1586 (N m)² s/m).
    assert!(thesis_cost > 2.0 * from_thesis.orbit.cost, "{thesis_cost}");
}

/// The upright-torso option bounds |q5| along the step, at a price in cost.
#[test]
fn the_torso_lean_bound_holds() {
    let free = walker(&["optimize", "--quiet", "--json"]).json();
    let run = walker(&["optimize", "--quiet", "--json", "--max-torso-lean", "0.15"]);
    assert_eq!(run.code, 0, "{}", run.stdout);
    let (j, s) = (run.json(), &free["statistics"]);
    let bounded = &j["statistics"];
    assert!(s["max_torso_lean_rad"].as_f64().unwrap() > 0.2, "{s}");
    // The statistics are taken on 400 samples; the bound holds exactly at the 41 design
    // samples and to ~1e-5 rad between them.
    assert!(
        bounded["max_torso_lean_rad"].as_f64().unwrap() <= 0.15 + 1e-4,
        "{bounded}"
    );
    assert!(bounded["cost"].as_f64().unwrap() > s["cost"].as_f64().unwrap());
    assert_eq!(
        bounded["walk_check_20_steps"]["ctpd"], "walked 20 steps",
        "{bounded}"
    );
}

/// 3 m/s with 0.4 m steps and these torque limits cannot be walked: a clear report, exit 1,
/// no gait file.
#[test]
fn infeasible_requests_are_reported_as_infeasible() {
    let out = scratch("design-3.json");
    let _ = std::fs::remove_file(&out);
    let run = walker(&[
        "optimize",
        "--speed",
        "3",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 1, "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.starts_with("infeasible:"), "{}", run.stdout);
    assert!(!out.exists());
    let bad = walker(&["optimize", "--mu=-1"]);
    assert_eq!(bad.code, 2);
    assert!(
        bad.stderr.contains("--mu") && bad.stderr.lines().count() == 1,
        "{}",
        bad.stderr
    );
    let bad = walker(&["optimize", "--step-length", "long"]);
    assert!(
        bad.code == 2 && bad.stderr.contains("--step-length"),
        "{}",
        bad.stderr
    );
}

/// Every library gait is designed for its speed and walks 20 steps at it, under computed
/// torque and under the MPC with u* inner input. The first step is the designed one (within
/// 0.5 %). Then the MPC holds the speed to 0.5 %, while computed torque + PD settles up to 3 %
/// away: its 1 kHz zero-order hold feeds the zero dynamics a little energy each step (at
/// 0.5 m/s, +2.8 %: there the orbit passes its potential barrier slowly, so the held torques
/// act longest), and the MPC's prediction accounts for the hold.
#[test]
fn library_gaits_walk_at_their_speeds() {
    for v in ["0.5", "0.6", "0.7", "0.8", "0.9", "1.0", "1.1", "1.2"] {
        let path = repo().join(format!("assets/gaits/hzd-{v}.json"));
        let g = Gait::load(&path).unwrap();
        let stats = g.stats.as_ref().unwrap();
        let speed: f64 = v.parse().unwrap();
        assert!(
            (stats["speed_m_s"].as_f64().unwrap() - speed).abs() < 2e-3,
            "{v}: {stats}"
        );
        assert!(stats["max_violation"].as_f64().unwrap() <= 1e-6, "{v}");
        let p = path.to_str().unwrap();
        for (extra, settled) in [
            (&["--controller", "ctpd"][..], 0.03),
            (&["--controller", "mpc", "--mpc-inner", "u-star"], 0.005),
        ] {
            let mut args = vec!["--gait", p, "--steps", "20"];
            args.extend_from_slice(extra);
            let r = simulate(&args);
            assert!(walked(&r), "{v} {extra:?}: {}", r["fall"]);
            let first = r["steps"][0]["speed_mps"].as_f64().unwrap();
            assert!(
                (first - speed).abs() < 0.005 * speed,
                "{v} {extra:?}: {first} m/s"
            );
            let (_, last) = last_step(&r);
            assert!(
                (last - speed).abs() < settled * speed,
                "{v} {extra:?}: {last} m/s"
            );
        }
    }
}

/// Walks `steps` steps under the MPC with u* inner input, starting on library gait `from`
/// with the library gaits `via` requested in turn; records the schedule's phase after each
/// impact.
fn switch(from: &str, via: &[&str], steps: usize) -> (Vec<f64>, Outcome, Vec<Phase>) {
    let lib = |v: &str| Gait::load(&repo().join(format!("assets/gaits/hzd-{v}.json"))).unwrap();
    let scenario = Scenario {
        controller: "mpc".into(),
        gait: Some(repo().join(format!("assets/gaits/hzd-{from}.json"))),
        steps,
        ..Scenario::default()
    };
    let setup = scenario.build().unwrap();
    let inner = MpcOptions {
        inner: Some(InnerInput::FeedbackLinearising),
        ..MpcOptions::default()
    };
    let mut schedule = GaitSchedule::new("mpc", &setup.nominal, &lib(from), &inner).unwrap();
    schedule.request_via(via.iter().map(|v| lib(v)).collect());
    assert!(matches!(schedule.phase(), Phase::Pending { .. }));
    struct Watch<'a>(&'a mut GaitSchedule, Vec<Phase>);
    impl Controller for Watch<'_> {
        fn control(
            &mut self,
            t: f64,
            x: &walker_sim::physics::State,
        ) -> walker_sim::physics::Torques {
            self.0.control(t, x)
        }
        fn on_impact(&mut self, t: f64, post: &walker_sim::physics::State) {
            self.0.on_impact(t, post);
            self.1.push(self.0.phase());
        }
    }
    let mut watch = Watch(&mut schedule, Vec::new());
    let (traj, outcome) = setup.sim.run(&mut watch);
    let speeds = traj.steps().iter().map(|s| s.speed_mps).collect();
    (speeds, outcome, watch.1)
}

/// A speed change through the transition step of book (7.11)–(7.13), switching at impacts:
/// 0.6 → 1.0 and 1.0 → 0.9 m/s in one transition step each, walking on and settling at the
/// new speed.
#[test]
fn speed_changes_go_through_one_transition_step() {
    for (from, to) in [("0.6", "1.0"), ("1.0", "0.9")] {
        let (speeds, outcome, phases) = switch(from, &[to], 12);
        assert_eq!(outcome, Outcome::Walked { steps: 12 }, "{from} → {to}");
        assert!(
            matches!(phases[0], Phase::Transition { .. }),
            "{:?}",
            phases[0]
        );
        assert_eq!(phases[1], Phase::Steady(format!("hzd-{to}")));
        let speed: f64 = to.parse().unwrap();
        let last = speeds.last().unwrap();
        assert!(
            (last - speed).abs() < 0.005 * speed,
            "{from} → {to}: {last} m/s"
        );
    }
}

/// Theorem 7.1 asks for the transition to land in the new gait's basin. Slowing from 1.0 to
/// 0.7 m/s in one transition does not: the walker reaches the slow gait's manifold with the
/// fast gait's momentum and the stance foot lifts off in the second step on it. One library
/// speed per step (the window's selector does this; the book stepped by 0.1 m/s) goes from
/// 1.0 to 0.5 and from 0.5 to 1.2 m/s without a fall; the speed lags the schedule (it is
/// still 0.69 m/s when the last transition ends at 0.5) and then converges at the orbit's rate.
#[test]
fn large_speed_changes_need_one_library_step_per_step() {
    let (_, outcome, _) = switch("1.0", &["0.7"], 8);
    assert!(
        matches!(
            outcome,
            Outcome::Fell {
                reason: walker_sim::physics::FallReason::StanceLiftoff,
                ..
            }
        ),
        "{outcome:?}"
    );
    for (from, via, to) in [
        ("1.0", &["0.9", "0.8", "0.7", "0.6", "0.5"][..], 0.5),
        (
            "0.5",
            &["0.6", "0.7", "0.8", "0.9", "1.0", "1.1", "1.2"][..],
            1.2,
        ),
    ] {
        let (speeds, outcome, phases) = switch(from, via, via.len() + 20);
        assert!(outcome.walked(), "{from} → {to}: {outcome:?}");
        for p in &phases[..via.len()] {
            assert!(matches!(p, Phase::Transition { .. }), "{p:?}");
        }
        assert_eq!(phases[via.len()], Phase::Steady(format!("hzd-{to:.1}")));
        let last = speeds.last().unwrap();
        assert!((last - to).abs() < 0.005 * to, "{from} → {to}: {last} m/s");
    }
}

/// Issue #25: designed with the friction cone at μ = 0.5 (`scripts/gait-library`), every
/// library gait walks 20 steps from its fixed point, ending within 3 % of its speed (ctpd-sat
/// settles at 0.514 on hzd-0.5), with the ground's cone (μ = 0.6)
/// enforced, inside the thesis' torque limits, under saturated computed torque and under the
/// improved MPC (designed at 0.6 exactly, all but `hzd-1.1` slipped under `ctpd`). The MPC
/// takes u* as its inner input on the library gaits (`--mpc-inner u-star`, thesis §4.4's
/// other choice): with the thesis' ũ = u it runs away from every library gait's speed
/// (hzd-0.6 settles at 0.756 m/s, hzd-0.8 climbs to 1.12 m/s and slips in step 10;
/// `docs/predictive-control.md#library-gaits`).
#[test]
fn library_gaits_walk_with_friction_enforced_inside_the_limits() {
    for v in ["0.5", "0.6", "0.7", "0.8", "0.9", "1.0", "1.1", "1.2"] {
        let path = repo().join(format!("assets/gaits/hzd-{v}.json"));
        let g = Gait::load(&path).unwrap();
        let ratio = g.stats.as_ref().unwrap()["max_friction_ratio"]
            .as_f64()
            .unwrap();
        assert!(ratio <= 0.5 + 5e-3, "{v}: designed at μ = 0.5, {ratio}");
        for controller in [&["ctpd-sat"][..], &["mpc-plus", "--mpc-inner", "u-star"]] {
            let mut args = vec![
                "--gait",
                path.to_str().unwrap(),
                "--steps",
                "20",
                "--enforce-friction",
                "--controller",
            ];
            args.extend(controller);
            let r = simulate(&args);
            let controller = controller.join(" ");
            let speeds: Vec<f64> = r["steps"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["speed_mps"].as_f64().unwrap())
                .collect();
            assert!(walked(&r), "{v} {controller}: {}", r["fall"]);
            let (last, speed) = (speeds[19], v.parse::<f64>().unwrap());
            assert!(
                (last - speed).abs() < 0.03 * speed,
                "{v} {controller}: {speeds:?}"
            );
            for (i, limit) in [75.0, 75.0, 50.0, 50.0].iter().enumerate() {
                let peak = r["peak_abs_torque_nm"][i].as_f64().unwrap();
                assert!(peak <= limit + 1e-9, "{v} {controller}: q{} {peak}", i + 1);
            }
        }
    }
}

// ---- Walking with feet (book ch. 10): the seven-link walker of Table 10.1. ----

mod feet {
    use walker_sim::control::feet::FeetGait;
    use walker_sim::control::feet::orbit::Orbit;
    use walker_sim::physics::feet::{Feet, Phase};
    use walker_tests::{repo, scratch, walker};

    fn feet7() -> Feet {
        Feet::load("feet7").unwrap()
    }

    fn shipped(speed: &str) -> FeetGait {
        FeetGait::load(&repo().join(format!("assets/gaits/feet7-{speed}.json"))).unwrap()
    }

    /// Book §10.6: a gait with a flat phase and a toe roll walks, the centre of pressure
    /// inside the sole while flat (10.114) and at the toe while rolling (Fig. 10.11). Our
    /// 1.0 m/s gait walks 30 steps under (10.42) + (10.47) + (10.74) from its orbit, each
    /// step within 0.5 % of the orbit's time and length (the orbit is sampled, the control
    /// held for 1 ms).
    #[test]
    fn feet7_walks_thirty_steps_on_its_designed_orbit() {
        let model = feet7();
        let gait = shipped("1.0");
        let run = walker_sim::feet::run(&model, &gait, 30, 1.0).unwrap();
        assert!(run.outcome.walked(), "{}", run.report);
        let r = &run.report;
        assert_eq!(r.step_times.len(), 30, "every step, the last too");
        assert_eq!(r.flat_times.len(), 30);
        for (t, l) in r.step_times.iter().zip(&r.step_lengths) {
            assert!((t / r.orbit_step_time - 1.0).abs() < 5e-3, "{r}");
            assert!((l / r.orbit_step_length - 1.0).abs() < 5e-3, "{r}");
        }
        assert!((r.orbit_step_length / r.orbit_step_time - 1.0).abs() < 1e-3);
        assert!(r.cop_range[0] > -model.sole && r.cop_range[1] < 0.0, "{r}");
        let phases = |p| run.samples.iter().filter(|s| s.phase == p).count();
        assert!(phases(Phase::Flat) > 1000 && phases(Phase::Roll) > 1000);
        // Rolling, the centre of pressure is the toe; the FRI is ahead of it as the roll
        // begins (IEC5).
        let roll: Vec<_> = run
            .samples
            .iter()
            .filter(|s| s.phase == Phase::Roll)
            .collect();
        assert!(roll.iter().all(|s| s.cop == 0.0));
        for w in run.samples.windows(2) {
            if w[0].phase == Phase::Flat && w[1].phase == Phase::Roll {
                assert!(w[1].fri > 0.0, "the FRI at the roll's start: {}", w[1].fri);
            }
        }
        assert!(r.max_torque <= 150.0);
    }

    /// Book §10.8 (Table 10.2, Figs. 10.13–10.15): a flat-footed gait whose impact gains
    /// momentum, `δ_a^a > 1` (10.116), is unstable ((10.118a) fails) although its FRI stays
    /// strictly inside the foot, so that the ZMP criterion would call it stable. Ours is
    /// designed to the book's `δ_a^a = 1.266` (`walker optimize --robot feet7 --flat-footed
    /// --ankle-law shaping --min-slope 1.6028`). Its orbit's fixed point is (10.117); started
    /// at 99.5 % of its velocities (Fig. 10.14) it slows step after step and falls, the FRI
    /// inside the foot throughout (Fig. 10.13); and the simulated map's slope is (10.115)'s
    /// `(δ_a^a)²`: with the torques held for 0.1 ms, the ratio of successive errors of `ζ_a+`
    /// tends to it (the 1 ms hold of the default loses about 1 % of `ζ` a step, which is
    /// why the orbit itself is left within a few steps).
    #[test]
    fn a_flat_footed_gait_with_delta_above_one_diverges_although_its_fri_stays_in_the_foot() {
        use walker_sim::physics::feet::hybrid::{FootConfig, FootedSim};
        use walker_sim::physics::feet::{DOF, STANCE_ANKLE};
        let model = feet7();
        let path = repo().join("assets/gaits/feet7-flat-unstable-0.8.json");
        let gait = FeetGait::load(&path).unwrap();
        assert!(!gait.rolls());
        let orbit = Orbit::new(&model, &gait, 400).unwrap();
        assert!(orbit.exists);
        assert!((orbit.delta_ua - 1.266).abs() < 1e-3, "{}", orbit.delta_ua);
        let v_minus = -orbit.flat_offset;
        let fixed = walker_sim::control::feet::orbit::flat_fixed_point(orbit.delta_ua, v_minus);
        assert!((fixed / orbit.zeta_a_minus - 1.0).abs() < 1e-12);
        // (10.118b) holds: the orbit exists; (10.118a) does not.
        let d2 = orbit.delta_ua.powi(2);
        assert!(d2 * v_minus / (1.0 - d2) + orbit.flat_least_start < 0.0);
        assert!(d2 > 1.0);
        println!(
            "delta_a^a {:.4}, V(theta_a-) {:.1}, V^max {:.1}, zeta* {:.1}, speed {:.3}",
            orbit.delta_ua, v_minus, orbit.flat_least_start, orbit.zeta_a_minus, orbit.speed
        );

        let run = walker_sim::feet::run(&model, &gait, 30, 0.995).unwrap();
        assert!(!run.outcome.walked(), "{}", run.report);
        let t = &run.report.step_times;
        assert!(
            t.len() >= 3 && t.windows(2).all(|w| w[1] > w[0]),
            "{}",
            run.report
        );
        assert!(*t.last().unwrap() > 1.3 * orbit.step_time, "{}", run.report);
        for s in &run.samples {
            assert!(
                s.fri > -model.sole && s.fri < 0.0,
                "FRI {} at {}",
                s.fri,
                s.t
            );
        }

        let mut x0 = orbit.x_plus;
        for v in x0.as_mut_slice()[DOF..].iter_mut() {
            *v *= 0.995;
        }
        let config = FootConfig {
            control_period: 1e-4,
            steps: 30,
            ..FootConfig::default()
        };
        let mut sim = FootedSim::new(model.clone(), config, x0);
        sim.run(&mut walker_sim::feet::controller(&model, &gait));
        let zeta = |x: &walker_sim::physics::feet::hybrid::FootState| {
            let q = nalgebra::DVector::from_column_slice(&x.as_slice()[..DOF]);
            let dq = nalgebra::DVector::from_column_slice(&x.as_slice()[DOF..]);
            let sigma = (model.tree.mass_matrix(&q) * dq)[STANCE_ANKLE];
            0.5 * sigma * sigma - orbit.zeta_a_plus
        };
        let errors: Vec<f64> = std::iter::once(zeta(&x0))
            .chain(sim.impacts.iter().map(|l| {
                zeta(
                    &walker_sim::physics::feet::hybrid::FootState::from_iterator(
                        l.impact.q.iter().chain(l.impact.dq.iter()).copied(),
                    ),
                )
            }))
            .collect();
        assert!(errors.len() >= 4, "{errors:?}");
        let ratios: Vec<f64> = errors.windows(2).map(|w| w[1] / w[0]).collect();
        let last = *ratios.last().unwrap();
        assert!((last - d2).abs() < 0.01, "ratios {ratios:?} against {d2}");
    }

    /// Book §11.4 on `rabbit-feet` (RABBIT with massless 28 cm feet): a flat-footed gait
    /// of ours, designed to §11.4's FRI path (linear in `θ_a` from −0.23 to −0.08 m) and
    /// speed (0.945 m/s) with `walker optimize --robot rabbit-feet --flat-footed
    /// --ankle-law fri --fri=-0.23,-0.08 --speed 0.945 --mu 0.5`. As the book's, its
    /// `δ_FRI²` is close to 1 and its stability comes from the impact; `δ_FRI²` by the book's
    /// own integral (11.16a) agrees with ours; the closed loop walks 30 steps with the FRI on
    /// its line, and converges when started 20 % faster (Fig. 11.5 starts 47 % faster; with
    /// RABBIT's torque limits, 75 and 50 N m, the swing leg then scuffs within 0.15 s, from
    /// 30 % on). Table 11.1's trend on
    /// the same kinematics: moving the FRI's mean toward the toe (15 cm of travel) lowers
    /// `ζ_FRI*` and the speed, lowers `δ_FRI²` and raises `(δ_FRI^FRI)²`, until no periodic
    /// motion is left. (Our numbers beside the book's: `docs/reproduction.md`.)
    #[test]
    fn rabbit_feet_under_fri_control_has_the_map_and_the_trend_of_section_11_4() {
        use walker_sim::control::feet::AnkleLaw;
        use walker_sim::control::feet::fri::{FriMap, com_per_momentum};
        use walker_sim::physics::feet::STANCE_ANKLE;
        let model = Feet::load("rabbit-feet").unwrap();
        let gait = FeetGait::load(&repo().join("assets/gaits/rabbit-feet-0.945.json")).unwrap();
        let AnkleLaw::Fri { start, end } = gait.ankle_law else {
            panic!("an FRI gait")
        };
        assert_eq!((start, end), (-0.23, -0.08));
        let map = FriMap::new(&model, &gait, 400).unwrap();
        let orbit = Orbit::new(&model, &gait, 400).unwrap();
        println!(
            "V^FRI {:.2}, delta_FRI^2 {:.5}, (delta_FRI^FRI)^2 {:.4}, zeta* {:.1}, slope {:.4}, \
             least zeta- {:.2}, speed {:.3}",
            map.v_minus,
            map.delta_fri_squared,
            map.delta_impact_squared,
            map.zeta,
            map.slope,
            map.least_zeta,
            map.speed
        );
        assert!(map.exists);
        assert!((map.speed - 0.945).abs() < 0.01, "{}", map.speed);
        assert!((map.delta_fri_squared - 1.0).abs() < 0.01);
        assert!(map.delta_impact_squared < 0.95 && map.slope < 0.95);
        assert!((map.slope / orbit.slope - 1.0).abs() < 1e-9);
        let g_minus = *map.gamma2.last().unwrap();
        assert!((map.zeta / (g_minus * g_minus * orbit.zeta_a_minus) - 1.0).abs() < 1e-9);
        assert!(map.least_zeta < map.zeta);
        // (11.16a): δ_FRI² = exp(2 ∫ κ_3FRI / κ_1FRI dθ_a), clockwise κ_3FRI / κ_1FRI =
        // m p_FRI' λ_y / γ_2 (11.12).
        let n = map.theta.len() - 1;
        let slope_p = (end - start) / (gait.theta_a[1] - gait.theta_a[0]);
        let m = model.tree.mass();
        let f: Vec<f64> = (0..=n)
            .map(|i| {
                let on = gait.on_manifold(&model, Phase::Flat, i as f64 / n as f64);
                let inertia = (model.tree.mass_matrix(&on.q) * &on.lambda)[STANCE_ANKLE];
                let (_, ly) = com_per_momentum(&model, &on.q, &on.lambda, inertia);
                m * slope_p * ly / map.gamma2[i]
            })
            .collect();
        let integral: f64 = (1..=n)
            .map(|i| 0.5 * (f[i - 1] + f[i]) * (map.theta[i] - map.theta[i - 1]))
            .sum();
        assert!(((2.0 * integral).exp() - map.delta_fri_squared).abs() < 1e-5);

        let run = walker_sim::feet::run(&model, &gait, 30, 1.0).unwrap();
        assert!(run.outcome.walked(), "{}", run.report);
        for s in run.samples.iter().filter(|s| s.phase == Phase::Flat) {
            let q = nalgebra::DVector::from_column_slice(&s.x.as_slice()[..7]);
            let theta = walker_sim::control::feet::phase_at(&model, &q);
            let at = gait.normalised(Phase::Flat, theta).clamp(0.0, 1.0);
            let want = start + at * (end - start);
            assert!((s.fri - want).abs() < 5e-3, "FRI {} against {want}", s.fri);
        }
        let fast = walker_sim::feet::run(&model, &gait, 30, 1.2).unwrap();
        assert!(fast.outcome.walked(), "{}", fast.report);
        let t = &fast.report.step_times;
        let settled = run.report.step_times.last().unwrap();
        assert!(
            (t.last().unwrap() / settled - 1.0).abs() < 0.02,
            "{}",
            fast.report
        );
        assert!(t[0] < 0.95 * settled, "{}", fast.report);

        let table: Vec<FriMap> = [-0.175, -0.165, -0.155, -0.145]
            .iter()
            .map(|mean| {
                let mut g = gait.clone();
                g.ankle_law = AnkleLaw::Fri {
                    start: mean - 0.075,
                    end: mean + 0.075,
                };
                FriMap::new(&model, &g, 400).unwrap()
            })
            .collect();
        for w in table.windows(2) {
            assert!(w[1].zeta < w[0].zeta);
            assert!(w[1].delta_fri_squared < w[0].delta_fri_squared);
            assert!(w[1].delta_impact_squared > w[0].delta_impact_squared);
        }
        for w in table[..3].windows(2) {
            assert!(w[0].exists && w[1].exists && w[1].speed < w[0].speed);
        }
        assert!(!table[3].exists && table[3].zeta < table[3].least_zeta);
    }

    /// Book Table 11.2 on `rabbit-feet`: the same kinematics and the same speed (our §11.4
    /// gait's, on its orbit), the FRI travelling 0, 5, 10, 15 and 20 cm over the step, its
    /// mean found for the speed. As in the book, a longer travel needs the mean nearer the
    /// toe and raises `δ_FRI²` (from 1 for a still FRI, (11.16a)) and
    /// `(δ_FRI^FRI)²`, while `ζ_FRI*` falls.
    #[test]
    fn rabbit_feet_at_one_speed_follows_table_11_2() {
        use walker_sim::control::feet::AnkleLaw;
        use walker_sim::control::feet::fri::FriMap;
        let model = Feet::load("rabbit-feet").unwrap();
        let gait = FeetGait::load(&repo().join("assets/gaits/rabbit-feet-0.945.json")).unwrap();
        let target = FriMap::new(&model, &gait, 200).unwrap().speed;
        let map = |mean: f64, travel: f64| {
            let mut g = gait.clone();
            g.ankle_law = AnkleLaw::Fri {
                start: mean - 0.5 * travel,
                end: mean + 0.5 * travel,
            };
            FriMap::new(&model, &g, 200).unwrap()
        };
        let rows: Vec<(f64, FriMap)> = [0.0, 0.05, 0.10, 0.15, 0.20]
            .iter()
            .map(|&travel| {
                // The speed falls as the mean moves toward the toe (Table 11.1): bisect.
                let (mut lo, mut hi) = (-0.28 + 0.5 * travel, -0.5 * travel);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    let m = map(mid, travel);
                    if m.exists && m.speed > target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                (lo, map(lo, travel))
            })
            .collect();
        for (mean, m) in &rows {
            println!(
                "mean {:.2} cm: zeta* {:.1}, delta_FRI^2 {:.5}, (delta_FRI^FRI)^2 {:.4}, speed {:.4}",
                mean * 100.0,
                m.zeta,
                m.delta_fri_squared,
                m.delta_impact_squared,
                m.speed
            );
            assert!((m.speed / target - 1.0).abs() < 1e-3, "{}", m.speed);
        }
        // Exactly 1 in theory (κ_3FRI = 0); ours solves the flat phase in ζ_a on 200 samples.
        let still = rows[0].1.delta_fri_squared;
        println!("a still FRI: delta_FRI^2 - 1 = {:.1e}", still - 1.0);
        assert!((still - 1.0).abs() < 1e-4, "{still}");
        for w in rows.windows(2) {
            assert!(w[1].0 > w[0].0, "the mean moves toward the toe");
            assert!(w[1].1.delta_fri_squared > w[0].1.delta_fri_squared);
            assert!(w[1].1.delta_impact_squared > w[0].1.delta_impact_squared);
            assert!(w[1].1.zeta < w[0].1.zeta);
        }
    }

    /// Book §10.4.4: an exponentially stable orbit of the hybrid zero dynamics is
    /// exponentially stable in the full model. The closed loop's stride map (its fixed point
    /// by iteration, the Jacobian by central differences, the controller's switch located as
    /// an event) has max|λ| < 1, and its dominant eigenvalue is the restricted map's slope
    /// (10.85) to within 0.03 (the other eigenvalues are the fast output dynamics).
    #[test]
    fn the_stride_map_of_feet7_is_stable_and_led_by_the_restricted_map() {
        let model = feet7();
        let p = walker_sim::feet::poincare(&model, &shipped("1.0")).unwrap();
        assert!(p.residual < 1e-8, "{p}");
        assert!(p.max_eigenvalue < 1.0, "{p}");
        assert!((p.max_eigenvalue - p.restricted_slope).abs() < 0.03, "{p}");
        assert!(p.eigenvalues[1] < 0.05, "{p}");
    }

    /// The shipped library, 0.6 to 1.4 m/s: each gait is periodic on its zero dynamics at
    /// its speed (EC1) and walks 30 steps.
    #[test]
    fn every_shipped_feet7_gait_walks_at_its_speed() {
        let model = feet7();
        for speed in ["0.6", "0.8", "1.0", "1.2", "1.4"] {
            let gait = shipped(speed);
            let orbit = Orbit::new(&model, &gait, 200).unwrap();
            let v: f64 = speed.parse().unwrap();
            assert!(
                (orbit.speed - v).abs() < 2e-3 * v,
                "{speed}: {}",
                orbit.speed
            );
            assert!(orbit.slope < 1.0, "{speed}: slope {}", orbit.slope);
            let run = walker_sim::feet::run(&model, &gait, 30, 1.0).unwrap();
            assert!(run.outcome.walked(), "{speed}: {}", run.report);
        }
    }

    /// A scenario names a walker with feet (`robot = "feet7"`): `walker simulate --scenario`
    /// runs it on its own gait with the scenario's push by phase (100 N for 0.2 s from
    /// mid-step of its second step, `assets/scenarios/feet7-push.toml`): the pushed step is
    /// quicker, the walker recovers its orbit's step time; the same push three times as
    /// strong ends the run in the next step. `--steps` overrides the scenario's.
    #[test]
    fn a_scenario_pushes_a_walker_with_feet() {
        let path = repo().join("assets/scenarios/feet7-push.toml");
        let run = walker(&["simulate", "--scenario", path.to_str().unwrap(), "--json"]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let r: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        assert_eq!(r["robot"], "feet7");
        assert_eq!(r["outcome"], "walked 10 steps");
        let times: Vec<f64> = serde_json::from_value(r["step_times"].clone()).unwrap();
        let orbit = r["orbit_step_time"].as_f64().unwrap();
        assert!((times[0] / orbit - 1.0).abs() < 5e-3, "{times:?}");
        assert!(
            times[1] < 0.95 * orbit && times[2] < 0.95 * orbit,
            "{times:?}"
        );
        assert!((times[9] / orbit - 1.0).abs() < 0.01, "{times:?}");
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("force = 100.0", "force = 300.0");
        let strong = scratch("feet7-push-300.toml");
        std::fs::write(&strong, text).unwrap();
        let run = walker(&[
            "simulate",
            "--scenario",
            strong.to_str().unwrap(),
            "--steps",
            "4",
            "--json",
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let r: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        assert!(
            r["outcome"].as_str().unwrap().starts_with("fell in step 2"),
            "{r}"
        );
    }

    /// `walker optimize --from` a gait with feet: the design starts there and keeps its kind
    /// (flat-footed, the FRI law and its path), so the shipped §11.4 gait, designed to its own
    /// spec, is a solution at once; a gait for another robot is refused naming it.
    #[test]
    fn walker_optimize_from_a_gait_with_feet_keeps_its_kind() {
        let gait = repo().join("assets/gaits/rabbit-feet-0.945.json");
        let out = scratch("rabbit-feet-again.json");
        // The §11.4 specification from a gait file, and `extra` flags.
        let redesign = |from: &std::path::Path, extra: &[&str]| {
            let mut args = vec![
                "optimize",
                "--robot",
                "rabbit-feet",
                "--speed",
                "0.945",
                "--mu",
                "0.5",
                "--max-iterations",
                "30",
                "--quiet",
                "--json",
                "--from",
                from.to_str().unwrap(),
            ];
            args.extend_from_slice(extra);
            walker(&args)
        };
        let run = redesign(&gait, &["--out", out.to_str().unwrap()]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let r: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        assert_eq!(r["converged"], true, "{r}");
        assert!(r["iterations"].as_u64().unwrap() <= 3, "{r}");
        let again = FeetGait::load(&out).unwrap();
        assert!(!again.rolls());
        assert_eq!(
            again.ankle_law,
            walker_sim::control::feet::AnkleLaw::Fri {
                start: -0.23,
                end: -0.08
            }
        );
        // A leftover ζ_a* of another law in the file changes nothing.
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&gait).unwrap()).unwrap();
        v["gamma"] = serde_json::json!([1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
        let leftover = scratch("rabbit-feet-gamma.json");
        std::fs::write(&leftover, v.to_string()).unwrap();
        let run = redesign(&leftover, &[]);
        let r: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        assert_eq!(r["converged"], true, "{r}");
        let run = walker(&[
            "optimize",
            "--robot",
            "feet7",
            "--from",
            gait.to_str().unwrap(),
        ]);
        assert_eq!(run.code, 2, "{}", run.stderr);
        assert!(
            run.stderr.contains("designed for robot `rabbit-feet`"),
            "{}",
            run.stderr
        );
    }

    /// `walker optimize --robot feet7 --speed 1.0` (book §10.5) converges from the stick
    /// figure, meets every constraint, writes a gait, and that gait walks.
    #[test]
    fn walker_optimize_designs_a_feet7_gait_that_walks() {
        let out = scratch("feet7-designed.json");
        let path = out.to_str().unwrap();
        let run = walker(&[
            "optimize",
            "--robot",
            "feet7",
            "--speed",
            "1.0",
            "--max-iterations",
            "400",
            "--quiet",
            "--json",
            "--out",
            path,
        ]);
        assert!(run.code == 0, "{}", run.stderr);
        let report: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        assert_eq!(report["converged"], true, "{report}");
        assert!(report["violation"].as_f64().unwrap() < 1e-6);
        assert!((report["speed"].as_f64().unwrap() - 1.0).abs() < 1e-3);
        assert!(report["slope"].as_f64().unwrap() < 0.8 + 1e-6);
        let sim = walker(&[
            "simulate", "--robot", "feet7", "--gait", path, "--steps", "30", "--json",
        ]);
        assert!(sim.code == 0, "{}", sim.stderr);
        let v: serde_json::Value = serde_json::from_str(&sim.stdout).unwrap();
        assert_eq!(v["outcome"], "walked 30 steps", "{v}");
    }
}
