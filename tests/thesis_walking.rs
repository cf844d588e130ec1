//! The thesis' walking claims (Sovukluk 2022, §3.7 and §4.6), end to end through the CLI.

use walker_tests::{simulate, walker};

fn fall_step(v: &serde_json::Value) -> Option<u64> {
    v["fall"]["step"].as_u64()
}

/// thesis §3.7, Fig. 3.2: the Table 3.1 gait walks with 0.4 m steps of about 0.5 s under
/// computed torque + PD. The coefficients are rounded to two decimals, so the closed loop
/// settles on a nearby orbit: here 0.4044 m in 0.5155 s (0.785 m/s).
#[test]
fn ctpd_walks_the_thesis_gait_with_point_four_metre_half_second_steps() {
    let v = simulate(&["--controller", "ctpd", "--steps", "10"]);
    assert_eq!(v["outcome"], "walked");
    assert_eq!(v["steps_completed"], 10);
    assert!(v["fall"].is_null());
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 10);
    for s in &steps[3..] {
        let (len, dur) = (
            s["length_m"].as_f64().unwrap(),
            s["duration_s"].as_f64().unwrap(),
        );
        assert!(
            (len - 0.40).abs() <= 0.01,
            "step {}: length {len}",
            s["index"]
        );
        assert!(
            (0.49..=0.54).contains(&dur),
            "step {}: duration {dur}",
            s["index"]
        );
        let speed = s["speed_mps"].as_f64().unwrap();
        assert!((speed - len / dur).abs() < 1e-12);
    }
    // Undisturbed, the unsaturated controller stays inside the thesis limits (Fig. 3.5, 4.1).
    for s in steps {
        let u: Vec<f64> = s["peak_abs_torque_nm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(
            u[0] < 75.0 && u[1] < 75.0 && u[2] < 50.0 && u[3] < 50.0,
            "{u:?}"
        );
    }
}

/// thesis §3.7 (end): with hips saturating at 75 N m and knees at 50 N m, a −0.4 rad/s error
/// in the torso rate of x- makes the walker fall before completing a single step.
#[test]
fn saturated_ctpd_cannot_finish_a_step_after_torso_rate_error() {
    let v = simulate(&["--controller", "ctpd-sat", "--dq5dot", "-0.4"]);
    assert_eq!(v["outcome"], "fell");
    assert_eq!(v["steps_completed"], 0);
    assert_eq!(fall_step(&v), Some(0));
}

/// thesis §4.6: a 40 N forward push on the torso during the first step topples the saturated
/// computed-torque controller (here in step 1, within two steps).
#[test]
fn saturated_ctpd_falls_within_two_steps_of_a_40_newton_push() {
    let v = simulate(&[
        "--controller",
        "ctpd-sat",
        "--push",
        "40",
        "--push-step",
        "0",
    ]);
    assert_eq!(v["outcome"], "fell");
    assert!(fall_step(&v).unwrap() <= 1, "{}", v["fall"]);
}

/// thesis Fig. 3.8: without torque limits the same disturbances are rejected; the torques
/// needed exceed the limits, which is why the saturated controller fails.
#[test]
fn unsaturated_ctpd_recovers_from_both_disturbances() {
    for args in [["--dq5dot", "-0.4"], ["--push", "40"]] {
        let mut all = vec!["--controller", "ctpd", "--steps", "10"];
        all.extend_from_slice(&args);
        let v = simulate(&all);
        assert_eq!(v["outcome"], "walked", "{args:?}: {}", v["fall"]);
        assert_eq!(v["steps_completed"], 10);
        let first = &v["steps"][0]["peak_abs_torque_nm"];
        let hip = first[0].as_f64().unwrap().max(first[1].as_f64().unwrap());
        assert!(
            hip > 75.0,
            "{args:?}: peak hip torque {hip} should exceed the 75 N m limit"
        );
    }
}

/// Same inputs and seed, same bits (everything but the wall-clock `controller_tick_us`);
/// another seed, another run. For computed torque and for the MPC (its QP is warm-started
/// from its own previous plan, which is part of the deterministic state).
#[test]
fn runs_are_deterministic_including_noise() {
    let run = |controller: &str, seed: &str| {
        let r = walker(&[
            "simulate",
            "--json",
            "--controller",
            controller,
            "--noise",
            "20",
            "--seed",
            seed,
            "--steps",
            "4",
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let mut v = r.json();
        assert!(v["controller_tick_us"]["median"].as_f64().unwrap() > 0.0);
        v.as_object_mut().unwrap().remove("controller_tick_us");
        serde_json::to_string(&v).unwrap()
    };
    for controller in ["ctpd", "mpc"] {
        let (a, b, c) = (
            run(controller, "3"),
            run(controller, "3"),
            run(controller, "4"),
        );
        assert_eq!(a, b, "{controller}");
        assert_ne!(a, c, "{controller}");
    }
}
