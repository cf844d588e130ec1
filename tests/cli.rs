//! The command line as a user meets it: outputs, files, and one-line errors with exit code 2.

use walker_tests::{refused as assert_one_line_error, repo, scratch, walker};

#[test]
fn unknown_controller_is_named_with_the_alternatives() {
    assert_one_line_error(
        &["simulate", "--controller", "pid"],
        "unknown controller `pid`",
    );
    assert_one_line_error(&["simulate", "--controller", "pid"], "ctpd-sat");
}

#[test]
fn nan_and_absurd_values_are_refused() {
    assert_one_line_error(&["simulate", "--dq5", "NaN"], "dq5");
    assert_one_line_error(
        &["simulate", "--torso-mass-scale", "-2"],
        "torso_mass_scale",
    );
    assert_one_line_error(&["simulate", "--noise", "inf"], "noise_percent");
    assert_one_line_error(&["simulate", "--steps", "0"], "steps");
    assert_one_line_error(&["simulate", "--steps", "many"], "--steps");
}

#[test]
fn malformed_and_wrong_shaped_gait_files_are_refused() {
    let bad = scratch("bad.json");
    std::fs::write(&bad, "{ \"name\": \"x\", \"alpha\": [").unwrap();
    let path = bad.to_str().unwrap();
    assert_one_line_error(&["simulate", "--gait", path], "not valid gait JSON");
    let thesis = std::fs::read_to_string(repo().join("assets/gaits/thesis.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&thesis).unwrap();
    v["alpha"][2] = serde_json::json!([0.1, 0.2, 0.3]);
    let shaped = scratch("shape.json");
    std::fs::write(&shaped, v.to_string()).unwrap();
    assert_one_line_error(
        &["simulate", "--gait", shaped.to_str().unwrap()],
        "4 rows of 7",
    );
    assert_one_line_error(
        &["simulate", "--gait", "/nonexistent/gait.json"],
        "cannot read gait file",
    );
}

#[test]
fn negative_mass_is_refused_naming_the_field() {
    let text = std::fs::read_to_string(repo().join("assets/params/rabbit.toml")).unwrap();
    let bad = scratch("neg.toml");
    std::fs::write(&bad, text.replacen("mass = 6.8", "mass = -6.8", 1)).unwrap();
    assert_one_line_error(
        &["simulate", "--params", bad.to_str().unwrap()],
        "femur.mass",
    );
}

/// Two steps with `--flag` set to a shipped asset.
fn two_steps_with(flag: &str, asset: &str) -> walker_tests::CliRun {
    let path = repo().join(asset);
    let run = walker(&[
        "simulate",
        "--json",
        "--steps",
        "2",
        flag,
        path.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{flag} {asset}: {}", run.stderr);
    run
}

#[test]
fn shipped_parameter_sets_and_gait_load() {
    let default = walker(&["simulate", "--json", "--steps", "2"]).json()["steps"].clone();
    let rabbit = two_steps_with("--params", "assets/params/rabbit.toml");
    assert_eq!(
        rabbit.json()["steps"],
        default,
        "rabbit.toml is the built-in default"
    );
    let thesis = two_steps_with("--gait", "assets/gaits/thesis.json");
    assert_eq!(
        thesis.json()["steps"],
        default,
        "thesis.json is the built-in gait"
    );
    let book = two_steps_with("--params", "assets/params/rabbit-book.toml");
    assert_ne!(
        book.json()["steps"],
        default,
        "the book's friction changes the walk"
    );
}

#[test]
fn csv_has_every_sample_and_is_written_atomically() {
    let path = scratch("run.csv");
    let run = walker(&["simulate", "--steps", "2", "--csv", path.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let csv = std::fs::read_to_string(&path).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t,step,stance_leg,stance_foot_x,q1"));
    let rows: Vec<&str> = lines.collect();
    // 1 kHz over two ~0.5 s steps.
    assert!((900..1200).contains(&rows.len()), "{} rows", rows.len());
    assert!(
        rows.iter()
            .all(|r| r.split(',').count() == header.split(',').count())
    );
    let dir = path.parent().unwrap();
    let leftovers = std::fs::read_dir(dir).unwrap().filter(|e| {
        e.as_ref()
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp")
    });
    assert_eq!(leftovers.count(), 0, "temporary files left behind");
    // The table names every step and the outcome.
    assert!(
        run.stdout.contains("outcome: walked 2 steps"),
        "{}",
        run.stdout
    );
}

#[test]
fn help_lists_the_commands() {
    let run = walker(&["--help"]);
    assert_eq!(run.code, 0);
    assert!(run.stdout.contains("simulate") && run.stdout.contains("bench"));
}

/// `walker crosscheck` prints every metric of the rapier twins with its tolerance, and all of
/// them hold (the numbers themselves are tested in `twin/tests/crosscheck.rs`).
#[test]
fn crosscheck_reports_every_metric_within_its_tolerance() {
    let run = walker(&["crosscheck", "--json", "--quick"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v = run.json();
    let metrics = v["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), 8);
    for m in metrics {
        assert_eq!(m["passed"], true, "{m}");
        assert!(m["value"].as_f64().unwrap() <= m["tolerance"].as_f64().unwrap());
        assert!(!m["why"].as_str().unwrap().is_empty());
    }
    assert_eq!(v["failed"], 0);
    let text = walker(&["crosscheck", "--quick"]);
    assert_eq!(text.code, 0);
    assert_eq!(text.stdout.matches("ok   ").count(), 8, "{}", text.stdout);
}

/// The top-level fields of an object, sorted.
fn keys(v: &serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().expect("an object").keys().cloned().collect();
    k.sort();
    k
}

/// The `--json` output of every command is a report type of walker-sim: the fields of the
/// public contract (`docs/cli.md`), unchanged by the move into the library, plus
/// `schema_version` = 1. A field that disappears or is renamed fails here.
#[test]
fn json_reports_keep_their_fields_and_carry_a_schema_version() {
    let contract: [(&[&str], &[&str]); 7] = [
        (
            &["simulate", "--json", "--steps", "1"],
            &[
                "controller",
                "controller_tick_us",
                "fall",
                "fallback_ticks",
                "outcome",
                "peak_abs_torque_nm",
                "peak_power_w",
                "scenario",
                "steps",
                "steps_completed",
            ],
        ),
        (
            &["zero-dynamics", "--json"],
            &[
                "delta_zero_sq",
                "exists",
                "gait",
                "inertia_range",
                "stable",
                "step_time_s",
                "theta_minus",
                "theta_plus",
                "v_zero_max",
                "v_zero_minus",
                "zeta_star",
            ],
        ),
        (
            &["poincare", "--json"],
            &[
                "controller",
                "eigenvalues",
                "fixed_point",
                "fixed_point_residual",
                "jacobian_max_abs_difference",
                "max_abs_eigenvalue",
                "method",
                "newton_iterations",
                "stencil",
                "step_time_s",
                "torso_mass_scale",
                "variational",
            ],
        ),
        (
            &["basin", "--json", "--grid", "3x2"],
            &[
                "cells",
                "controller",
                "dq5dot_range",
                "fraction_walked",
                "grid",
                "q5_range",
                "seconds",
                "steps",
            ],
        ),
        (
            &["tune-pd", "--json", "--max-sweeps", "1"],
            &["cost", "kd", "kp", "max_abs_eigenvalue", "path"],
        ),
        (&["crosscheck", "--json", "--quick"], &["failed", "metrics"]),
        (
            &["optimize", "--json", "--quiet", "--max-iterations", "1"],
            &[
                "alpha",
                "converged",
                "evaluations",
                "iterations",
                "max_violation",
                "out",
                "seconds",
                "statistics",
                "status",
                "theta_minus",
                "theta_plus",
                "worst_constraint",
                "x_minus",
            ],
        ),
    ];
    for (args, fields) in contract {
        let run = walker(args);
        let v = run.json();
        let mut expected: Vec<String> = fields.iter().map(|f| f.to_string()).collect();
        expected.push("schema_version".into());
        expected.sort();
        assert_eq!(keys(&v), expected, "walker {args:?}");
        assert_eq!(v["schema_version"], 1, "walker {args:?}");
    }
    // Nested objects keep theirs too.
    let sim = walker(&["simulate", "--json", "--steps", "1"]).json();
    assert_eq!(
        keys(&sim["steps"][0]),
        [
            "duration_s",
            "index",
            "length_m",
            "peak_abs_torque_nm",
            "peak_power_w",
            "speed_mps"
        ]
    );
    assert_eq!(keys(&sim["controller_tick_us"]), ["median", "p99"]);
    let fell = walker(&[
        "simulate",
        "--json",
        "--controller",
        "ctpd-sat",
        "--dq5dot",
        "-0.4",
    ])
    .json();
    assert_eq!(keys(&fell["fall"]), ["reason", "step", "time"]);
    let tune = walker(&["tune-pd", "--json", "--max-sweeps", "1"]).json();
    assert_eq!(
        keys(&tune["path"][0]),
        ["cost", "kd", "kp", "max_abs_eigenvalue"]
    );
}
