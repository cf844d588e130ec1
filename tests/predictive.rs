//! The thesis' predictive-control claims (Sovukluk 2022, ch. 4–6), end to end through the CLI:
//! what the faithful `mpc` and `power` reproduce, where they depart (pinned as regressions,
//! with the evidence in the README), and what `mpc-plus` adds.

use walker_tests::{simulate, walker};

const LIMITS: [f64; 4] = [75.0, 75.0, 50.0, 50.0];

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Walked all its steps, the QP never failed, and every commanded torque stayed inside the
/// limits (without input noise the applied torque is the commanded one).
fn assert_walked_within_limits(v: &serde_json::Value, steps: u64) {
    assert_eq!(v["outcome"], "walked", "{}", v["fall"]);
    assert_eq!(v["steps_completed"], steps);
    assert_eq!(v["fallback_ticks"], 0);
    let peak = numbers(&v["peak_abs_torque_nm"]);
    for (u, l) in peak.iter().zip(LIMITS) {
        assert!(*u <= l + 1e-9, "peak torques {peak:?}");
    }
}

/// Peak hip power (W), max over both hips, over the first `steps` steps.
fn peak_hip_power(v: &serde_json::Value, steps: usize) -> f64 {
    v["steps"].as_array().unwrap()[..steps]
        .iter()
        .map(|s| {
            let p = numbers(&s["peak_power_w"]);
            p[0].max(p[1])
        })
        .fold(0.0, f64::max)
}

fn fall(v: &serde_json::Value) -> (u64, String) {
    (
        v["fall"]["step"].as_u64().expect("a fall"),
        v["fall"]["reason"].as_str().unwrap().to_string(),
    )
}

/// thesis Fig. 4.1: undisturbed, the MPC walks the thesis gait inside the torque limits. It
/// settles with a "slight steady-state error" (§4.6): here 0.41 m steps of 0.64 s instead of
/// the gait's 0.40 m in 0.52 s, because the cost trades the remaining error against R = I.
#[test]
fn mpc_walks_the_thesis_gait_inside_the_torque_limits() {
    let v = simulate(&["--controller", "mpc", "--steps", "12"]);
    assert_walked_within_limits(&v, 12);
    let last = &v["steps"][11];
    let (len, dur) = (
        last["length_m"].as_f64().unwrap(),
        last["duration_s"].as_f64().unwrap(),
    );
    assert!((len - 0.41).abs() < 0.01, "length {len}");
    assert!((0.60..=0.68).contains(&dur), "duration {dur}");
    let tick = &v["controller_tick_us"];
    assert!(tick["median"].as_f64().unwrap() <= tick["p99"].as_f64().unwrap());
}

/// thesis §3.7 and §4.6: with the torso rate of x- disturbed by −0.4 rad/s, saturated
/// computed torque cannot finish a step; the MPC walks on, inside the limits.
#[test]
fn mpc_walks_where_saturated_computed_torque_cannot_finish_a_step() {
    let sat = simulate(&[
        "--controller",
        "ctpd-sat",
        "--dq5dot",
        "-0.4",
        "--steps",
        "15",
    ]);
    assert_eq!(fall(&sat).0, 0);
    let v = simulate(&["--controller", "mpc", "--dq5dot", "-0.4", "--steps", "15"]);
    assert_walked_within_limits(&v, 15);
}

/// thesis §5.1 (Figs. 5.2–5.4): a 20 N forward push through the first step is rejected; the
/// two-step peak hip power is 221 W in the thesis, 219 W here.
#[test]
fn mpc_rejects_a_20_newton_push_with_about_220_watts_at_the_hip() {
    let v = simulate(&["--controller", "mpc", "--push", "20", "--steps", "15"]);
    assert_walked_within_limits(&v, 15);
    let p = peak_hip_power(&v, 2);
    assert!((p - 221.0).abs() < 20.0, "two-step peak hip power {p} W");
}

/// thesis §4.6: input noise. With 20 % multiplicative noise on the applied torques the MPC
/// walks 15 steps (the applied torques then exceed the limits by the noise; the commands do
/// not).
#[test]
fn mpc_walks_under_20_percent_input_noise() {
    let v = simulate(&["--controller", "mpc", "--noise", "20", "--steps", "15"]);
    assert_eq!(v["outcome"], "walked", "{}", v["fall"]);
    assert_eq!(v["fallback_ticks"], 0);
}

/// thesis §4.6, Figs. 4.5–4.7 claim the MPC rejects a 40 N push through the first step. The
/// faithful implementation does not: it lands step 1 after 0.28 s with the landing impulse
/// outside the friction cone (an independent implementation fell in step 3). Pinned here so
/// that a change to the thesis controller shows; the README has the evidence.
#[test]
fn faithful_mpc_falls_to_the_40_newton_push_at_the_second_landing() {
    let v = simulate(&["--controller", "mpc", "--push", "40", "--steps", "15"]);
    assert_eq!(fall(&v), (1, "slip".into()));
}

/// thesis Figs. 4.2–4.4: +0.1 rad on the torso angle, and +0.07 rad with the plant's torso
/// twice as heavy. The MPC's first commands make the stance foot pull on the ground
/// (F_N ≈ −260 N for ~30 ms), so with a unilateral contact the walker falls at t = 0; with the
/// stance foot pinned, as the thesis' simulation evidently treats it, both cases walk.
#[test]
fn mpc_handles_the_torso_offsets_only_with_a_pinned_stance_foot() {
    for args in [
        &["--dq5", "0.1", "--steps", "10"][..],
        &["--dq5", "0.07", "--torso-mass-scale", "2", "--steps", "10"][..],
    ] {
        let mut free = vec!["--controller", "mpc"];
        free.extend_from_slice(args);
        let v = simulate(&free);
        assert_eq!(fall(&v), (0, "stance-liftoff".into()), "{args:?}");
        assert_eq!(v["fall"]["time"].as_f64(), Some(0.0));
        free.push("--pinned-foot");
        let v = simulate(&free);
        assert_eq!(v["outcome"], "walked", "{args:?}: {}", v["fall"]);
    }
}

/// thesis Fig. 5.1: the power-optimal weighting lowers the peak hip power of an undisturbed
/// step, 83 W → 67 W in the thesis, 95 W → 65 W here.
#[test]
fn power_optimal_control_lowers_the_peak_hip_power_of_a_step() {
    let mpc = simulate(&["--controller", "mpc", "--steps", "1"]);
    let power = simulate(&["--controller", "power", "--steps", "1"]);
    let (pm, pp) = (peak_hip_power(&mpc, 1), peak_hip_power(&power, 1));
    assert!((pm - 95.0).abs() < 5.0, "mpc {pm} W");
    assert!((pp - 65.0).abs() < 5.0, "power {pp} W");
}

/// The power-optimal controller does not keep walking the thesis gait: its steps shorten to
/// 0.34 m (the heavier input weight at speed lets the swing leg lag) and the third landing
/// slips. The thesis reports 15 steps. Pinned as a regression; README has the evidence.
#[test]
fn faithful_power_optimal_control_slips_at_the_third_landing() {
    let v = simulate(&["--controller", "power", "--steps", "15"]);
    assert_eq!(fall(&v), (2, "slip".into()));
    let first = v["steps"][0]["length_m"].as_f64().unwrap();
    assert!((first - 0.34).abs() < 0.01, "first step {first} m");
}

/// Beyond the thesis: `mpc-plus` (contact rows, re-tuned swing-hip weight) survives every
/// disturbance of the thesis' chapter 4, including the 40 N push and the +0.1 rad offset
/// with a unilateral contact, inside the limits.
#[test]
fn mpc_plus_survives_every_thesis_disturbance_inside_the_limits() {
    for (args, steps) in [
        (&["--push", "40"][..], 15),
        (&["--dq5", "0.1"][..], 10),
        (&["--dq5dot", "-0.4"][..], 15),
        (&["--dq5", "0.07", "--torso-mass-scale", "2"][..], 10),
    ] {
        let n = steps.to_string();
        let mut all = vec!["--controller", "mpc-plus", "--steps", &n];
        all.extend_from_slice(args);
        let v = simulate(&all);
        assert_walked_within_limits(&v, steps);
    }
    let v = simulate(&["--controller", "mpc-plus", "--noise", "20", "--steps", "15"]);
    assert_eq!(v["outcome"], "walked", "{}", v["fall"]);
}

/// Issue #25 point 2, beyond the thesis: `power-plus` is to `power` what `mpc-plus` is to
/// `mpc` (the contact rows, the swing-hip weight ×10), with the power weight of (5.1)
/// normalised to the gait (each joint's `max(q'_i², 1)` divided by its mean over the nominal
/// step: 2.29, 2.96, 1.38, 1.93). It walks the thesis gait and rejects the 20 N push inside
/// the limits, and it shows the thesis' chapter 5–6 claims against `mpc-plus`:
/// - lower peak hip power: one undisturbed step 87 W against 100 W (thesis Fig. 5.1: 67 W
///   against 83 W); two steps under the 20 N push 190 W against 237 W (Fig. 5.2: 145 W
///   against 221 W);
/// - slower convergence after that push (Figs. 5.4–5.5, 11 steps against 5): every step's
///   duration within 1 % of the controller's own undisturbed one from step 18 on, against
///   step 13;
/// - a stride map that contracts more slowly (Table 6.1, thesis' power 0.78 and 0.84 with
///   the torso ×2): 0.772 and 0.822, against `mpc-plus`'s 0.673 and 0.729;
/// - a smaller basin (Fig. 6.1): 31 of 225 cells of the 15 × 15 grid walk 6 steps, against
///   34 (41 × 41 in `docs/`: 14.6 % against 16.1 %).
#[test]
fn power_plus_walks_and_shows_the_thesis_power_optimal_claims() {
    let run = |c: &str, args: &[&str]| {
        let mut all = vec!["--controller", c];
        all.extend_from_slice(args);
        simulate(&all)
    };
    // Walks, undisturbed and through the push, inside the limits.
    assert_walked_within_limits(&run("power-plus", &["--steps", "15"]), 15);
    let pushed = |c: &str| run(c, &["--steps", "40", "--push", "20", "--push-step", "0"]);
    let (pp, mp) = (pushed("power-plus"), pushed("mpc-plus"));
    assert_walked_within_limits(&pp, 40);
    assert_walked_within_limits(&mp, 40);
    // Peak hip power.
    let one = |c: &str| peak_hip_power(&run(c, &["--steps", "1"]), 1);
    let (p1, m1) = (one("power-plus"), one("mpc-plus"));
    assert!(
        (p1 - 87.4).abs() < 2.0 && (m1 - 99.5).abs() < 2.0,
        "{p1} vs {m1} W"
    );
    let (p2, m2) = (peak_hip_power(&pp, 2), peak_hip_power(&mp, 2));
    assert!(
        (p2 - 189.7).abs() < 4.0 && (m2 - 237.2).abs() < 4.0,
        "{p2} vs {m2} W"
    );
    // Convergence after the push, against each controller's own undisturbed steps.
    let converged = |c: &str, pushed: &serde_json::Value| {
        let own = run(c, &["--steps", "40"]);
        let reference = own["steps"][39]["duration_s"].as_f64().unwrap();
        let d: Vec<f64> = pushed["steps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["duration_s"].as_f64().unwrap())
            .collect();
        (0..d.len())
            .find(|&i| {
                d[i..]
                    .iter()
                    .all(|x| (x - reference).abs() <= 0.01 * reference)
            })
            .unwrap()
    };
    assert_eq!(
        (converged("power-plus", &pp), converged("mpc-plus", &mp)),
        (18, 13)
    );
    // Stride map.
    let lambda = |c: &str, scale: &str| {
        let run = walker(&[
            "poincare",
            "--json",
            "--method",
            "variational",
            "--controller",
            c,
            "--torso-mass-scale",
            scale,
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        run.json()["max_abs_eigenvalue"].as_f64().unwrap()
    };
    let (light, heavy) = (lambda("power-plus", "1"), lambda("power-plus", "2"));
    assert!((light - 0.772).abs() < 2e-3, "{light}");
    assert!((heavy - 0.822).abs() < 2e-3, "{heavy}");
    assert!(light > lambda("mpc-plus", "1") && heavy > lambda("mpc-plus", "2"));
    // Basin.
    let basin = |c: &str| {
        let run = walker(&["basin", "--json", "--grid", "15x15", "--controller", c]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        (run.json()["fraction_walked"].as_f64().unwrap() * 225.0).round()
    };
    assert_eq!((basin("power-plus"), basin("mpc-plus")), (31.0, 34.0));
}

/// thesis Table 6.1: the MPC's stride map contracts faster than computed torque's (0.71 vs
/// 0.75; here 0.682 vs 0.751). With the plant's torso doubled the thesis finds 0.66 (MPC)
/// against 0.94 (computed torque); here 0.730 against 0.863: the MPC is the less affected,
/// as claimed, but its own value rises instead of falling.
#[test]
fn mpc_stride_map_contracts_faster_than_computed_torque() {
    let lambda = |args: &[&str]| {
        let mut all = vec!["poincare", "--json", "--method", "variational"];
        all.extend_from_slice(args);
        let run = walker(&all);
        assert_eq!(run.code, 0, "{}", run.stderr);
        run.json()["max_abs_eigenvalue"].as_f64().unwrap()
    };
    let mpc = lambda(&["--controller", "mpc"]);
    assert!((mpc - 0.682).abs() < 2e-3, "mpc {mpc}");
    assert!(mpc < 0.75);
    let heavy = lambda(&["--controller", "mpc", "--torso-mass-scale", "2"]);
    assert!((heavy - 0.730).abs() < 2e-3, "mpc, torso x2: {heavy}");
    let ct_heavy = lambda(&["--controller", "ctpd", "--torso-mass-scale", "2"]);
    assert!(heavy < ct_heavy, "{heavy} vs ctpd {ct_heavy}");
}

#[test]
fn bad_mpc_options_are_one_line_errors() {
    for (args, needle) in [
        (
            &["--controller", "mpc", "--mpc-inner", "guess"][..],
            "--mpc-inner",
        ),
        (
            &["--controller", "mpc", "--mpc-horizon", "0"][..],
            "control horizon",
        ),
        (
            &[
                "--controller",
                "mpc",
                "--mpc-horizon",
                "6",
                "--mpc-prediction",
                "3",
            ][..],
            "prediction horizon",
        ),
        (
            &["--controller", "mpc", "--mpc-friction-cone", "-1"][..],
            "friction cone",
        ),
        (
            &["--controller", "ctpd", "--mpc-horizon", "3"][..],
            "not predictive",
        ),
    ] {
        let mut all = vec!["simulate"];
        all.extend_from_slice(args);
        let run = walker(&all);
        assert_eq!(run.code, 2, "{args:?}");
        assert!(run.stderr.contains(needle), "{args:?}: {}", run.stderr);
        assert_eq!(run.stderr.trim().lines().count(), 1, "{}", run.stderr);
    }
}

/// Every option of the thesis' method runs and walks the undisturbed gait: the inner
/// feedback-linearising input, a longer prediction horizon with propagated sensitivities and
/// the impact map inside it, the contact rows, Clarabel for every QP.
#[test]
fn every_mpc_option_walks_the_undisturbed_gait() {
    for (controller, args) in [
        ("mpc", &["--mpc-inner", "u-star"][..]),
        (
            "mpc",
            &["--mpc-sensitivity", "propagated", "--mpc-prediction", "10"][..],
        ),
        ("mpc", &["--mpc-friction-cone", "0.6"][..]),
        ("mpc", &["--mpc-qp", "clarabel"][..]),
        (
            "mpc",
            &[
                "--mpc-inner",
                "u-star",
                "--mpc-sensitivity",
                "propagated",
                "--mpc-prediction",
                "40",
                "--mpc-through-impact",
            ][..],
        ),
        ("power", &["--mpc-inner", "u-star"][..]),
    ] {
        let mut all = vec!["--controller", controller, "--steps", "3"];
        all.extend_from_slice(args);
        let v = simulate(&all);
        assert_eq!(v["outcome"], "walked", "{args:?}: {}", v["fall"]);
    }
}

/// `--phase saturate` (issue #18, point 5): holding s in [0, 1] does not make the thesis' MPC
/// walk from the offsets of Figs. 4.2–4.4 (it still pulls on the ground, later), and it is not
/// better everywhere (mpc-plus falls at +0.1 rad with it), so extrapolation stays the default.
#[test]
fn a_saturated_phase_does_not_rescue_the_thesis_offsets() {
    let run = |c: &str, phase: &str, extra: &[&str]| {
        let mut args = vec!["--controller", c, "--steps", "10", "--phase", phase];
        args.extend_from_slice(extra);
        simulate(&args)
    };
    let plus = ["--dq5", "0.1"];
    let heavy = ["--dq5", "0.07", "--torso-mass-scale", "2"];
    for case in [&plus[..], &heavy[..]] {
        for c in ["mpc", "power"] {
            let v = run(c, "saturate", case);
            let (step, reason) = fall(&v);
            let t = v["fall"]["time"].as_f64().unwrap();
            assert!(
                step == 0 && reason == "stance-liftoff" && t > 0.05,
                "{c} {case:?}: {v}"
            );
            let e = run(c, "extrapolate", case);
            assert_eq!(e["fall"]["time"].as_f64().unwrap(), 0.0, "{c} {case:?}");
        }
    }
    assert_eq!(run("mpc-plus", "extrapolate", &plus)["outcome"], "walked");
    assert_eq!(run("mpc-plus", "saturate", &plus)["outcome"], "fell");
    assert_eq!(run("ctpd", "saturate", &heavy)["outcome"], "walked");
    assert_eq!(run("ctpd", "extrapolate", &heavy)["outcome"], "fell");
}
