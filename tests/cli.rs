//! The command line as a user meets it: outputs, files, and one-line errors with exit code 2.

use walker_tests::{refused as assert_one_line_error, repo, scratch, simulate, walker};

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
    assert_eq!(v["robot"], "rabbit");
}

/// `walker crosscheck --robot feet7` checks the walker with feet against its rapier twin with
/// heel and toe contacts: 15 metrics, all within their tolerances (their numbers are tested in
/// `twin/tests/crosscheck.rs`).
#[test]
fn crosscheck_of_the_walker_with_feet_holds() {
    let run = walker(&["crosscheck", "--robot", "feet7", "--json", "--quick"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v = run.json();
    assert_eq!(v["robot"], "feet7");
    let metrics = v["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), 15);
    for m in metrics {
        assert_eq!(m["passed"], true, "{m}");
    }
    assert!(
        metrics
            .iter()
            .any(|m| m["name"].as_str().unwrap().contains("centre of pressure"))
    );
    assert_eq!(v["failed"], 0);
}

/// `walker crosscheck --gait RUN.json` runs the floating twin on a running gait beside the
/// exact run: 9 metrics, all within their tolerances (their numbers are tested in
/// `twin/src/running.rs`); a running gait is refused for a walker with feet.
#[test]
fn crosscheck_of_a_running_gait_holds() {
    let gait = repo().join("assets/gaits/run-1.0.json");
    if !gait.exists() {
        eprintln!("no assets/gaits/run-1.0.json: skipped");
        return;
    }
    let path = gait.to_str().unwrap();
    let run = walker(&["crosscheck", "--gait", path, "--json", "--quick"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v = run.json();
    assert_eq!(v["robot"], "rabbit");
    let metrics = v["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), 9);
    for m in metrics {
        assert_eq!(m["passed"], true, "{m}");
        assert!(m["name"].as_str().unwrap().starts_with("running twin"));
    }
    assert_eq!(v["failed"], 0);
    assert_one_line_error(
        &["crosscheck", "--robot", "feet7", "--gait", path],
        "not a walker with feet",
    );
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
        (
            &["crosscheck", "--json", "--quick"],
            &["failed", "metrics", "robot"],
        ),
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

/// The cells of `walker basin --json ARGS` on a 3x3 grid (3 steps).
fn basin_cells(args: &[&str]) -> serde_json::Value {
    let grid = ["basin", "--json", "--grid", "3x3", "--steps", "3"];
    let run = walker(&[&grid[..], args].concat());
    assert_eq!(run.code, 0, "basin {args:?}: {}", run.stderr);
    let report = run.json();
    serde_json::json!([report["controller"], report["cells"]])
}

/// `walker basin --scenario FILE` sweeps around the scenario, as the other commands that run
/// one take it: its controller and plant error (`heavy-torso`: ctpd, torso x2) give the cells
/// of the same settings given as flags; a flag overrides the file; a push in the file acts in
/// every cell; without `--scenario` the default stays ctpd-sat on the nominal plant.
#[test]
fn basin_takes_a_scenario_and_flags_override_it() {
    let heavy = repo().join("assets/scenarios/heavy-torso.toml");
    let heavy = heavy.to_str().unwrap();
    let from_file = basin_cells(&["--scenario", heavy]);
    let as_flags = basin_cells(&["--controller", "ctpd", "--torso-mass-scale", "2"]);
    assert_eq!(from_file, as_flags);
    assert_eq!(from_file[0], "ctpd");
    let overridden = basin_cells(&["--scenario", heavy, "--controller", "ctpd-sat"]);
    assert_eq!(
        overridden,
        basin_cells(&["--controller", "ctpd-sat", "--torso-mass-scale", "2"])
    );
    assert_ne!(overridden, from_file, "--controller overrides the file");
    let default = basin_cells(&[]);
    assert_eq!(default[0], "ctpd-sat");
    assert_eq!(default, basin_cells(&["--controller", "ctpd-sat"]));
    // The 40 N push of `push-40` in step 0 changes which cells walk 3 steps.
    let push = repo().join("assets/scenarios/push-40.toml");
    let pushed = basin_cells(&["--scenario", push.to_str().unwrap()]);
    assert_ne!(pushed[1], basin_cells(&["--controller", "ctpd"])[1]);
    walker_tests::refused(
        &["basin", "--scenario", "no/such/scenario.toml"],
        "no/such/scenario.toml",
    );
}

/// A saved recording ends with `duration` (the time it was saved at): `walker basin
/// --scenario` on it walks every cell its `--steps`, as without it (the duration ended each
/// cell early and counted it as walked: 24 % of a 5x5 grid instead of 4 %).
#[test]
fn basin_cells_walk_their_steps_whatever_the_scenarios_duration() {
    let dir = scratch("basin-duration");
    std::fs::create_dir_all(&dir).unwrap();
    let saved = dir.join("saved.toml");
    std::fs::write(&saved, "controller = \"ctpd\"\nduration = 0.3\n").unwrap();
    assert_eq!(
        basin_cells(&["--scenario", saved.to_str().unwrap()]),
        basin_cells(&["--controller", "ctpd"])
    );
}

/// `--png -` writes the figure to stdout (the report to stderr), for the heatmap of `basin`
/// and the zero-dynamics figure; with `--json` (or another `-`) it is refused in one line.
#[test]
fn png_dash_writes_the_figure_to_stdout() {
    for args in [
        &["zero-dynamics", "--png", "-"][..],
        &["basin", "--grid", "2x2", "--steps", "1", "--png", "-"][..],
    ] {
        let (code, out, err) = walker_tests::walker_bytes(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(out.starts_with(b"\x89PNG\r\n\x1a\n"), "{args:?}: not a PNG");
        // The IHDR chunk, first: its width and height.
        assert_eq!(&out[12..16], b"IHDR", "{args:?}");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        let (w, h) = (be(&out[16..20]), be(&out[20..24]));
        assert!(w >= 400 && h >= 300, "{args:?}: {w}x{h}");
        assert_eq!(
            &out[out.len() - 8..out.len() - 4],
            b"IEND",
            "{args:?}: a whole PNG"
        );
        assert!(!err.is_empty(), "{args:?}: the report goes to stderr");
        assert!(!std::path::Path::new("-").exists(), "no file named -");
    }
    walker_tests::refused(
        &["zero-dynamics", "--png", "-", "--json"],
        "--png - and --json would both write to stdout",
    );
    walker_tests::refused(
        &["basin", "--png", "-", "--csv", "-"],
        "--csv - and --png - would both write to stdout",
    );
}

/// The samples say where a push acts: the CSV keeps its columns (a reader by position or by
/// name reads what it read) and adds `push_hip_x, push_hip_y` at the end, the part of
/// `push_x, push_y` at the hip.
#[test]
fn csv_samples_carry_the_push_at_the_hip() {
    let scenario = scratch("hip-push.toml");
    std::fs::write(
        &scenario,
        "steps = 1\n[[push]]\nforce = 40.0\nvertical = -5.0\nstep = 0\nat = \"hip\"\n\n\
         [[push]]\nforce = 10.0\nstep = 0\n",
    )
    .unwrap();
    let csv = scratch("hip-push.csv");
    let run = walker(&[
        "simulate",
        "--scenario",
        scenario.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let old = "t,step,stance_leg,stance_foot_x,q1,q2,q3,q4,q5,dq1,dq2,dq3,dq4,dq5,u1,u2,u3,u4,\
               grf_t,grf_n,push_x,push_y";
    assert_eq!(header[..22].join(","), old);
    assert_eq!(header[22..], ["push_hip_x", "push_hip_y"]);
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row[20..], [50.0, -5.0, 40.0, -5.0]);
}

/// RABBIT as data: `--robot rabbit` (assets/robots/rabbit.toml), the robot file by path, a
/// scenario's `robot = "rabbit"` and the old parameter file all walk the same run to the bit
/// (the report's wall-clock timing, and the file its scenario names, aside).
#[test]
fn rabbit_as_a_robot_file_walks_exactly_as_the_built_in_rabbit() {
    let strip = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("controller_tick_us");
        v["scenario"].as_object_mut().unwrap().remove("params");
        v
    };
    let args = [
        "--controller",
        "mpc",
        "--steps",
        "4",
        "--push",
        "20",
        "--push-step",
        "1",
    ];
    let base = strip(simulate(&args));
    let robot_file = repo().join("assets/robots/rabbit.toml");
    let params_file = repo().join("assets/params/rabbit.toml");
    for robot in [
        "rabbit",
        robot_file.to_str().unwrap(),
        params_file.to_str().unwrap(),
    ] {
        let mut with = args.to_vec();
        with.extend(["--robot", robot]);
        assert_eq!(strip(simulate(&with)), base, "--robot {robot}");
    }
    let scenario = scratch("robot-rabbit.toml");
    std::fs::write(
        &scenario,
        "controller = \"mpc\"\nsteps = 4\nrobot = \"rabbit\"\n\n[[push]]\nforce = 20.0\nstep = 1\n",
    )
    .unwrap();
    let run = strip(simulate(&["--scenario", scenario.to_str().unwrap()]));
    assert_eq!(run, base, "a scenario's robot = \"rabbit\"");
}
