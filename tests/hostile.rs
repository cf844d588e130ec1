//! Hostile input, as a careless or malicious user would give it, across every subcommand and
//! file format: each case must exit 2 with one line on stderr that names the input (never a
//! panic, a hang or a partial file), and leave the file system as it was. The classes and
//! their counts are in `docs/hostile-input.md`; each test prints its count.
//!
//! Cases run in-process (the binary is a thin wrapper around the same function); those that
//! need the real executable (a closed pipe, the window without a display, the renderer's
//! environment) are in `app/tests/binary.rs` and `tests/screenshots.rs`.

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use walker_tests::{refused, repo, walker};

/// A scratch folder of its own for one test.
fn folder(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("walker-hostile-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file below `dir`, with its bytes (to compare before and after).
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            if m.is_dir() {
                stack.push(p.clone());
                out.push((p, Vec::new()));
            } else if m.is_file() {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            } else {
                out.push((p, b"(special)".to_vec()));
            }
        }
    }
    out.sort();
    out
}

/// `args` with every `{}` replaced by `value`.
fn fill<'a>(args: &[&'a str], value: &'a str) -> Vec<&'a str> {
    args.iter()
        .map(|a| if *a == "{}" { value } else { a })
        .collect()
}

/// Option values no command may accept: (command line with `{}` for the value, the values,
/// what the message must name).
const BAD_VALUES: &[(&[&str], &[&str], &str)] = &[
    // simulate: the run options, in every form.
    (
        &["simulate", "--steps", "{}"],
        &["0", "-1", "x", "100001", "1e3", ""],
        "steps",
    ),
    (
        &["simulate", "--torso-mass-scale", "{}"],
        &["NaN", "-2", "0", "inf", "51", "x"],
        "torso",
    ),
    (
        &["simulate", "--noise", "{}"],
        &["NaN", "-1", "inf", "x"],
        "noise",
    ),
    (&["simulate", "--dq5", "{}"], &["NaN", "inf", "x"], "dq5"),
    (
        &["simulate", "--dq5dot", "{}"],
        &["NaN", "-inf", "x"],
        "dq5dot",
    ),
    (&["simulate", "--seed", "{}"], &["-1", "x", "1.5"], "--seed"),
    (&["simulate", "--push", "{}"], &["NaN", "inf", "x"], "push"),
    (
        &["simulate", "--push", "10", "--push-step", "{}"],
        &["-1", "x"],
        "--push-step",
    ),
    (
        &["simulate", "--controller", "{}"],
        &["pid", "", "MPC"],
        "controller",
    ),
    (
        &["simulate", "--controller", "mpc", "--mpc-horizon", "{}"],
        &["0", "51"],
        "horizon",
    ),
    (
        &["simulate", "--controller", "mpc", "--mpc-horizon", "{}"],
        &["-1", "x"],
        "--mpc-horizon",
    ),
    (
        &["simulate", "--controller", "mpc", "--mpc-prediction", "{}"],
        &["1001", "2"],
        "prediction",
    ),
    (
        &["simulate", "--controller", "mpc", "--mpc-inner", "{}"],
        &["foo", ""],
        "--mpc-inner",
    ),
    (
        &["simulate", "--controller", "mpc", "--mpc-sensitivity", "{}"],
        &["foo"],
        "--mpc-sensitivity",
    ),
    (
        &["simulate", "--controller", "mpc", "--mpc-qp", "{}"],
        &["osqp"],
        "--mpc-qp",
    ),
    (
        &[
            "simulate",
            "--controller",
            "mpc",
            "--mpc-friction-cone",
            "{}",
        ],
        &["NaN", "-1"],
        "friction cone",
    ),
    (
        &["simulate", "--mpc-horizon", "{}"],
        &["3"],
        "not predictive",
    ),
    (
        &["simulate", "--gait", "{}"],
        &["/nonexistent/gait.json", "/"],
        "gait file",
    ),
    (
        &["simulate", "--params", "{}"],
        &["/nonexistent/p.toml", "/"],
        "parameter file",
    ),
    (
        &["simulate", "--scenario", "{}"],
        &["/nonexistent/s.toml", "/"],
        "scenario file",
    ),
    // The window and the headless renderer: the slider ranges, their own options.
    (
        &[
            "headless",
            "--out",
            "/tmp/walker-never",
            "--torso-mass-scale",
            "{}",
        ],
        &["0.25", "3.5", "1e6"],
        "torso-mass-scale",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--noise", "{}"],
        &["100.5", "1e6"],
        "noise",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--dq5", "{}"],
        &["0.31", "-1"],
        "dq5",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--dq5dot", "{}"],
        &["2.5", "-3"],
        "dq5dot",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--fps", "{}"],
        &["1", "9.9", "0", "NaN", "1001", "x"],
        "--fps",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--frames", "{}"],
        &["0", "-1", "100001", "x"],
        "--frames",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--size", "{}"],
        &["x", "10x10", "9000x100", "axb", "1280"],
        "--size",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--every", "{}"],
        &["0", "-1", "61"],
        "--every",
    ),
    (
        &["window", "--torso-mass-scale", "{}"],
        &["0.25", "3.5"],
        "torso-mass-scale",
    ),
    (&["window", "--noise", "{}"], &["101"], "noise"),
    (
        &["window", "--exit-after", "{}"],
        &["0", "-1", "NaN", "x"],
        "--exit-after",
    ),
    // The analyses.
    (&["poincare", "--method", "{}"], &["x", ""], "--method"),
    (
        &["poincare", "--torso-mass-scale", "{}"],
        &["NaN", "-1", "0", "51"],
        "--torso-mass-scale",
    ),
    (
        &["poincare", "--controller", "{}"],
        &["x"],
        "unknown controller",
    ),
    (
        &["poincare", "--gait", "{}"],
        &["/nonexistent.json"],
        "gait file",
    ),
    (
        &["poincare", "--params", "{}"],
        &["/nonexistent.toml"],
        "parameter file",
    ),
    (
        &["basin", "--grid", "{}"],
        &["0x5", "3", "axb", "1001x2", "-1x3", "2x1001"],
        "--grid",
    ),
    (
        &["basin", "--q5-range", "{}"],
        &["0.2,-0.2", "a,b", "NaN,1", "1", "1,2,3"],
        "--q5-range",
    ),
    (
        &["basin", "--dq5dot-range", "{}"],
        &["1,-1", "x", "inf,2"],
        "--dq5dot-range",
    ),
    (
        &["basin", "--grid", "2x2", "--steps", "{}"],
        &["0", "1001", "-1"],
        "--steps",
    ),
    (
        &["basin", "--grid", "2x2", "--torso-mass-scale", "{}"],
        &["NaN", "-1", "60"],
        "torso",
    ),
    (
        &["basin", "--grid", "2x2", "--controller", "{}"],
        &["x"],
        "unknown controller",
    ),
    (
        &["tune-pd", "--start", "{}"],
        &["-1", "0", "NaN", "1e5"],
        "--start",
    ),
    (
        &["tune-pd", "--delta", "{}"],
        &["0", "-1", "inf"],
        "--delta",
    ),
    (
        &["tune-pd", "--max-sweeps", "{}"],
        &["-1", "0", "1001", "x"],
        "--max-sweeps",
    ),
    (
        &["tune-pd", "--gait", "{}"],
        &["/nonexistent.json"],
        "gait file",
    ),
    (
        &["zero-dynamics", "--gait", "{}"],
        &["/nonexistent.json", "/"],
        "gait file",
    ),
    (
        &["zero-dynamics", "--params", "{}"],
        &["/nonexistent.toml"],
        "parameter file",
    ),
    // Gait design.
    (
        &["optimize", "--speed", "{}"],
        &["NaN", "-1", "0", "6"],
        "--speed",
    ),
    (
        &["optimize", "--step-length", "{}"],
        &["x", "NaN", "-1", "2"],
        "--step-length",
    ),
    (
        &["optimize", "--mu", "{}"],
        &["NaN", "-1", "0", "10"],
        "--mu",
    ),
    (
        &["optimize", "--hip-limit", "{}"],
        &["0", "-1", "NaN", "1e5"],
        "--hip-limit",
    ),
    (
        &["optimize", "--knee-limit", "{}"],
        &["0", "NaN"],
        "--knee-limit",
    ),
    (
        &["optimize", "--min-normal-force", "{}"],
        &["-1", "NaN"],
        "--min-normal-force",
    ),
    (
        &["optimize", "--min-hip-height", "{}"],
        &["-0.1", "0.9"],
        "--min-hip-height",
    ),
    (
        &["optimize", "--swing-clearance", "{}"],
        &["-0.1", "0.5"],
        "--swing-clearance",
    ),
    (
        &["optimize", "--max-torso-lean", "{}"],
        &["0", "2", "NaN"],
        "--max-torso-lean",
    ),
    (
        &["optimize", "--samples", "{}"],
        &["0", "7", "401", "-1"],
        "--samples",
    ),
    (
        &["optimize", "--max-iterations", "{}"],
        &["0", "-1", "10001"],
        "--max-iterations",
    ),
    (
        &["optimize", "--from", "{}"],
        &["/nonexistent.json"],
        "gait file",
    ),
    (
        &["optimize", "--params", "{}"],
        &["/nonexistent.toml"],
        "parameter file",
    ),
    // Where a headless render starts, its animations, and recordings.
    (
        &["headless", "--out", "/tmp/walker-never", "--from", "{}"],
        &["-1", "nan", "inf", "1e9", "soon"],
        "--from",
    ),
    (
        &["headless", "--gif", "{}"],
        &["/proc/walker.gif", "/"],
        "--gif",
    ),
    (
        &["headless", "--apng", "{}"],
        &["/proc/walker.png", "/"],
        "--apng",
    ),
    (
        &["window", "--record", "{}"],
        &["/proc/walker-run.toml", "/"],
        "--record",
    ),
    (
        &[
            "golden",
            "add",
            "{}",
            "--scenario",
            "assets/scenarios/push-40.toml",
            "--at",
            "0.2",
        ],
        &["Bad Name", "x_y", "", "a/b", "ü"],
        "golden name",
    ),
    (
        &[
            "golden",
            "add",
            "x",
            "--scenario",
            "assets/scenarios/push-40.toml",
            "--at",
            "{}",
        ],
        &["-1", "nan", "1e9"],
        "--at",
    ),
    (
        &["headless", "--out", "/tmp/walker-never", "--overlay", "{}"],
        &["bogus", "", "constraints,", "ALL", "energy;impact"],
        "--overlay",
    ),
    (
        &["window", "--overlay", "{}"],
        &["bogus", "zero_dynamics"],
        "--overlay",
    ),
    (&["golden", "{}"], &["remove"], "remove"),
    (&["golden", "{}"], &["--bogus"], "--bogus"),
    // Anything else.
    (&["crosscheck", "{}"], &["--quick=yes", "--bogus"], "--"),
    (
        &["crosscheck", "--quick", "--gait", "{}"],
        &["assets/gaits/feet7-1.0.json"],
        "--gait",
    ),
    (&["{}"], &["walk", "--bogus"], "walk"),
];

#[test]
fn bad_option_values_are_refused_naming_the_option() {
    let mut n = 0;
    for (args, values, needle) in BAD_VALUES {
        for v in *values {
            let args = fill(args, v);
            // An unknown top-level argument is named by what it is.
            let needle = if args == ["--bogus"] {
                "--bogus"
            } else {
                needle
            };
            refused(&args, needle);
            n += 1;
        }
    }
    assert!(
        !Path::new("/tmp/walker-never").exists(),
        "a refused headless created --out"
    );
    println!("bad option values: {n} cases");
    assert!(n >= 150, "{n}");
}

#[test]
fn missing_and_conflicting_arguments_are_named() {
    let cases: &[(&[&str], &str)] = &[
        (&["headless"], "--out"),
        (&["simulate", "--csv", "-", "--json"], "--csv -"),
        (&["simulate", "--steps"], "--steps"),
        (&["basin", "--grid"], "--grid"),
        // The tests run in tests/, which has no screenshots/goldens.toml.
        (
            &["golden", "add", "fine", "--scenario", "x.toml", "--at", "1"],
            "repository root",
        ),
        (&["golden", "add", "fine", "--at", "1"], "--scenario"),
    ];
    for (args, needle) in cases {
        refused(args, needle);
    }
    println!("missing or conflicting arguments: {} cases", cases.len());
}

/// The thesis gait as JSON, changed by `f`, written to `dir/name`.
fn gait_file(dir: &Path, name: &str, f: impl FnOnce(&mut Value)) -> String {
    let text = std::fs::read_to_string(repo().join("assets/gaits/thesis.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    f(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path.display().to_string()
}

fn raw_file(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.display().to_string()
}

/// A named pipe nobody writes to (opening it to read would wait forever).
fn fifo(dir: &Path, name: &str) -> String {
    let path = dir.join(name);
    let made = std::process::Command::new("mkfifo").arg(&path).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    path.display().to_string()
}

fn utf16(text: &str) -> Vec<u8> {
    let mut b = vec![0xFF, 0xFE];
    b.extend(text.encode_utf16().flat_map(|u| u.to_le_bytes()));
    b
}

#[test]
fn bad_gait_files_are_refused_naming_the_field() {
    let dir = folder("gaits");
    let thesis = std::fs::read_to_string(repo().join("assets/gaits/thesis.json")).unwrap();
    let cases: Vec<(String, &str)> = vec![
        (
            raw_file(&dir, "truncated.json", b"{ \"name\": \"x\", \"alpha\": ["),
            "not valid gait JSON",
        ),
        (raw_file(&dir, "empty.json", b""), "not valid gait JSON"),
        (
            raw_file(&dir, "binary.json", &[0x00, 0x9f, 0x92, 0x96, 0xff, 0x00]),
            "not UTF-8",
        ),
        (raw_file(&dir, "utf16.json", &utf16(&thesis)), "UTF-16"),
        (
            raw_file(
                &dir,
                "huge-number.json",
                thesis.replacen("3.73", "1e999", 1).as_bytes(),
            ),
            "not valid gait JSON",
        ),
        (
            gait_file(&dir, "string-alpha.json", |v| v["alpha"] = json!("x")),
            "not valid gait JSON",
        ),
        (
            gait_file(&dir, "no-alpha.json", |v| {
                v.as_object_mut().unwrap().remove("alpha");
            }),
            "alpha",
        ),
        (
            gait_file(&dir, "extra-field.json", |v| v["speed"] = json!(1)),
            "speed",
        ),
        (
            gait_file(&dir, "three-rows.json", |v| {
                v["alpha"].as_array_mut().unwrap().pop();
            }),
            "4 rows of 7",
        ),
        (
            gait_file(&dir, "short-row.json", |v| {
                v["alpha"][1].as_array_mut().unwrap().pop();
            }),
            "4 rows of 7",
        ),
        (
            gait_file(&dir, "short-x.json", |v| {
                v["x_minus"].as_array_mut().unwrap().pop();
            }),
            "10 entries",
        ),
        (
            gait_file(&dir, "big-alpha.json", |v| v["alpha"][0][3] = json!(1e308)),
            "alpha[0][3]",
        ),
        (
            gait_file(&dir, "swapped.json", |v| {
                let (a, b) = (v["theta_plus"].clone(), v["theta_minus"].clone());
                v["theta_plus"] = b;
                v["theta_minus"] = a;
            }),
            "theta_minus",
        ),
        (
            gait_file(&dir, "equal.json", |v| {
                v["theta_minus"] = v["theta_plus"].clone()
            }),
            "theta_minus",
        ),
        (
            gait_file(&dir, "off-surface.json", |v| {
                v["x_minus"][1] = json!(v["x_minus"][1].as_f64().unwrap() + 0.2)
            }),
            "x_minus[1]",
        ),
        (
            gait_file(&dir, "off-phase.json", |v| {
                v["x_minus"][4] = json!(v["x_minus"][4].as_f64().unwrap() + 0.2)
            }),
            "phase",
        ),
        (
            gait_file(&dir, "fast.json", |v| v["x_minus"][7] = json!(1e6)),
            "x_minus[7]",
        ),
        (
            gait_file(&dir, "big-angle.json", |v| v["x_minus"][2] = json!(40.0)),
            "x_minus[2]",
        ),
        ("/dev/zero".into(), "larger than"),
        (dir.display().to_string(), "is a directory"),
        (fifo(&dir, "fifo.json"), "pipe"),
    ];
    let before = snapshot(&dir);
    for (path, needle) in &cases {
        for cmd in [
            &["simulate", "--gait", path.as_str()][..],
            &["zero-dynamics", "--gait", path.as_str()][..],
        ] {
            refused(cmd, needle);
        }
    }
    assert_eq!(snapshot(&dir), before);
    std::fs::remove_dir_all(&dir).unwrap();
    println!("bad gait files: {} cases", 2 * cases.len());
}

#[test]
fn bad_parameter_files_are_refused_naming_the_field() {
    let dir = folder("params");
    let rabbit = std::fs::read_to_string(repo().join("assets/params/rabbit.toml")).unwrap();
    let edit = |name: &str, from: &str, to: &str| {
        assert!(rabbit.contains(from), "{from}");
        raw_file(&dir, name, rabbit.replacen(from, to, 1).as_bytes())
    };
    let cases: Vec<(String, &str)> = vec![
        (
            raw_file(
                &dir,
                "truncated.toml",
                &rabbit.as_bytes()[..rabbit.len() / 2],
            ),
            "parameter file",
        ),
        (
            edit("negative.toml", "mass = 6.8", "mass = -6.8"),
            "femur.mass",
        ),
        (edit("nan.toml", "mass = 6.8", "mass = nan"), "femur.mass"),
        (edit("inf.toml", "mass = 6.8", "mass = inf"), "femur.mass"),
        (
            edit("huge.toml", "mass = 6.8", "mass = 1e308"),
            "femur.mass",
        ),
        (
            edit("string.toml", "mass = 6.8", "mass = \"heavy\""),
            "parameter file",
        ),
        (
            edit("unknown.toml", "mass = 6.8", "mass = 6.8\ncolour = 1"),
            "colour",
        ),
        (edit("missing.toml", "mass = 6.8", ""), "mass"),
        (
            raw_file(&dir, "binary.toml", &[0xde, 0xad, 0xbe, 0xef, 0x00]),
            "not UTF-8",
        ),
        (raw_file(&dir, "utf16.toml", &utf16(&rabbit)), "UTF-16"),
        (raw_file(&dir, "empty.toml", b""), "parameter file"),
        ("/dev/zero".into(), "larger than"),
        (fifo(&dir, "fifo.toml"), "pipe"),
    ];
    for (path, needle) in &cases {
        refused(&["simulate", "--params", path], needle);
    }
    std::fs::remove_dir_all(&dir).unwrap();
    println!("bad parameter files: {} cases", cases.len());
}

/// `--robot`: a robot file that cannot be used, on every command that takes one, is one line
/// naming the file and the field, exit 2 (the checks themselves: `walker-physics`'
/// `robot::tests`, field by field).
#[test]
fn bad_robot_files_are_refused_naming_the_file_and_field() {
    let dir = folder("robots");
    let rabbit = std::fs::read_to_string(repo().join("assets/robots/rabbit.toml")).unwrap();
    let edit = |name: &str, from: &str, to: &str| {
        assert!(rabbit.contains(from), "{from}");
        raw_file(&dir, name, rabbit.replacen(from, to, 1).as_bytes())
    };
    let many: String = (0..100)
        .map(|i| {
            format!(
                "[[link]]\nname = \"l{i}\"\nmass = 1.0\nlength = 1.0\ninertia = 1.0\ncom = 0.5\n"
            )
        })
        .collect();
    let cases: Vec<(String, String)> = vec![
        (
            edit("negative.toml", "mass = 6.8", "mass = -6.8"),
            "`link[1].mass`".into(),
        ),
        (
            edit("nan.toml", "mass = 12.0", "mass = nan"),
            "`link[0].mass`".into(),
        ),
        (
            edit(
                "missing-link.toml",
                "parent = \"femur-1\"",
                "parent = \"thigh\"",
            ),
            "`joint[1].parent` names no link: `thigh`".into(),
        ),
        (
            edit("cycle.toml", "child = \"tibia-1\"", "child = \"torso\""),
            "cycle".into(),
        ),
        (
            raw_file(
                &dir,
                "no-contact.toml",
                rabbit.split("[[contact]]").next().unwrap().as_bytes(),
            ),
            "missing field `contact`".into(),
        ),
        (
            raw_file(&dir, "many.toml", format!("{rabbit}{many}").as_bytes()),
            "`link` 105 of them: at most 64".into(),
        ),
        ("/dev/zero".into(), "larger than".into()),
        (
            edit("heels.toml", "at = [0.4, 0.0]", "at = [0.4, -0.05]"),
            "legs.contacts[0]".into(),
        ),
    ];
    for command in [
        &["simulate", "--robot", "{}"][..],
        &["zero-dynamics", "--robot", "{}"],
        &["poincare", "--robot", "{}"],
        &["crosscheck", "--quick", "--robot", "{}"],
    ] {
        for (path, needle) in &cases {
            let run = refused(&fill(command, path), needle);
            assert!(run.stderr.contains(path.as_str()), "{}", run.stderr);
        }
    }
    // An unknown name lists the robots.
    refused(
        &["simulate", "--robot", "zzz"],
        "unknown robot `zzz` (robots: feet7, rabbit, rabbit-feet;",
    );
    std::fs::remove_dir_all(&dir).unwrap();
    println!("bad robot files: {} cases", 4 * cases.len() + 1);
}

/// A robot with feet runs only what it can: the point-foot flags are refused, not silently
/// dropped; a gait with no orbit the robot can walk, one for another robot, or a malformed
/// foot is one line and exit 2.
#[test]
fn a_robot_with_feet_refuses_what_it_cannot_run() {
    for flags in [
        &["--noise", "5", "--seed", "3"][..],
        &["--controller", "mpc"],
        &["--torso-mass-scale", "2"],
        &["--csv", "/tmp/never.csv"],
    ] {
        let mut args = vec!["simulate", "--robot", "feet7", "--steps", "2"];
        args.extend_from_slice(flags);
        let run = refused(&args, "not yet for a robot with feet");
        assert!(run.stderr.contains(flags[0]), "{}", run.stderr);
    }
    // The window and headless frames show a walker with feet, but not what only RABBIT runs
    // (refused before a display or a renderer is looked for, and before --out is made).
    let out = std::env::temp_dir().join(format!("walker-feet-refused-{}", std::process::id()));
    let out = out.to_str().expect("a UTF-8 temporary folder");
    for (command, flags) in [
        ("headless", &["--dq5", "0.1"][..]),
        ("headless", &["--twin"]),
        ("headless", &["--overlay", "all"]),
        ("headless", &["--controller", "ctpd"]),
        (
            "window",
            &["--lesson", "assets/lessons/1-virtual-constraints.toml"],
        ),
        ("window", &["--record", "/tmp/never.toml"]),
        ("window", &["--noise", "5"]),
    ] {
        let mut args = vec![command, "--robot", "feet7"];
        if command == "headless" {
            args.extend_from_slice(&["--frames", "2", "--out", out]);
        }
        args.extend_from_slice(flags);
        let run = refused(&args, "not yet for a robot with feet");
        assert!(run.stderr.contains(flags[0]), "{}", run.stderr);
        assert!(!std::path::Path::new(out).exists(), "{args:?} made {out}");
    }
    // A push of a walker with feet beyond 10 kN either way, from a scenario or a flag: the
    // same line from every command that runs one, nothing written.
    let dir = std::env::temp_dir().join(format!("walker-feet-pushes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, push) in [
        ("huge", "force = 1e300"),
        ("up", "force = 1.0\nvertical = 1e300"),
    ] {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(
            &file,
            format!("robot = \"feet7\"\nsteps = 2\n[[push]]\n{push}\nstep = 0\n"),
        )
        .unwrap();
        let f = file.to_str().unwrap();
        for args in [
            vec!["simulate", "--scenario", f],
            vec!["headless", "--scenario", f, "--frames", "2", "--out", out],
            vec!["serve", "--bind", "127.0.0.1:0", "--scenario", f],
        ] {
            refused(&args, "a push must be finite and at most 10000 N each way");
            assert!(!std::path::Path::new(out).exists(), "{args:?} made {out}");
        }
    }
    refused(
        &[
            "headless", "--robot", "feet7", "--push", "1e300", "--frames", "2", "--out", out,
        ],
        "--push: a push must be finite and at most 10000 N",
    );
    let _ = std::fs::remove_dir_all(&dir);
    // A scenario for a walker with feet: the fields it does not run are named.
    let book = repo().join("assets/scenarios/book-7.4.2.toml");
    let run = refused(
        &[
            "headless",
            "--robot",
            "feet7",
            "--frames",
            "1",
            "--out",
            std::env::temp_dir().join("walker-never").to_str().unwrap(),
            "--scenario",
            book.to_str().unwrap(),
        ],
        "not yet for a robot with feet",
    );
    assert!(run.stderr.contains("[stride]"), "{}", run.stderr);
    let run = refused(
        &[
            "simulate",
            "--robot",
            "feet7",
            "--scenario",
            book.to_str().unwrap(),
        ],
        "not yet for a robot with feet",
    );
    assert!(
        run.stderr.contains("book-7.4.2.toml: [stride] not yet"),
        "{}",
        run.stderr
    );
    refused(
        &["poincare", "--robot", "feet7", "--controller", "mpc"],
        "--controller not yet for a robot with feet",
    );
    refused(
        &["optimize", "--robot", "feet7", "--hip-limit", "60"],
        "--hip-limit not yet for a robot with feet",
    );
    // The feet-only design flags, for RABBIT and out of range.
    for flag in [
        &["--flat-footed"][..],
        &["--ankle-law", "shaping"],
        &["--min-slope", "1.2"],
    ] {
        let mut args = vec!["optimize"];
        args.extend_from_slice(flag);
        let run = refused(&args, "only for a robot with feet");
        assert!(run.stderr.contains(flag[0]), "{}", run.stderr);
    }
    for (flags, says) in [
        (&["--ankle-law", "fri"][..], "--ankle-law fri needs --fri"),
        (
            &["--ankle-law", "fri", "--fri=-0.3,-0.1"],
            "--fri must be START,END",
        ),
        (
            &["--ankle-law", "fri", "--fri=nan,-0.1"],
            "--fri must be START,END",
        ),
        (&["--fri=-0.1,-0.05"], "--fri is for --ankle-law fri"),
        (&["--min-slope", "7"], "--min-slope must be in [0, 3]"),
        (
            &["--torque-margin", "0"],
            "--torque-margin must be in (0, 1]",
        ),
    ] {
        let mut args = vec!["optimize", "--robot", "feet7", "--flat-footed"];
        args.extend_from_slice(flags);
        refused(&args, says);
    }
    let dir = folder("feet");
    // An ankle pushing hard all through the unstable flat-footed gait: its map's fixed
    // point (10.117) is negative, there is no orbit.
    let flat =
        std::fs::read_to_string(repo().join("assets/gaits/feet7-flat-unstable-0.8.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&flat).unwrap();
    v["ankle_law"]["torque"] = serde_json::json!([150.0, 150.0, 150.0, 150.0, 150.0, 150.0]);
    let pushing = raw_file(&dir, "no-orbit.json", v.to_string().as_bytes());
    refused(
        &["simulate", "--robot", "feet7", "--gait", &pushing],
        "has no orbit robot `feet7` can walk",
    );
    // An FRI path off the sole, and a --push-step without its push.
    let mut fri = serde_json::from_str::<serde_json::Value>(&flat).unwrap();
    fri["ankle_law"] = serde_json::json!({"kind": "fri", "start": 5.0, "end": -3.0});
    fri["gamma"] = serde_json::json!([]);
    let off = raw_file(&dir, "fri-off.json", fri.to_string().as_bytes());
    refused(
        &["simulate", "--robot", "feet7", "--gait", &off],
        "outside robot `feet7`'s sole",
    );
    refused(
        &["simulate", "--robot", "feet7", "--push-step", "3"],
        "--push-step needs --push",
    );
    // A flat-footed gait's laws are checked as the rest of the file is.
    v["ankle_law"]["torque"] = serde_json::json!([]);
    let bad = raw_file(&dir, "no-torque.json", v.to_string().as_bytes());
    refused(
        &["simulate", "--robot", "feet7", "--gait", &bad],
        "`ankle_law.torque` must have 1 to 21",
    );
    v["ankle_law"] = serde_json::json!({"kind": "zmp"});
    let bad = raw_file(&dir, "unknown-law.json", v.to_string().as_bytes());
    refused(
        &["simulate", "--robot", "feet7", "--gait", &bad],
        "unknown variant `zmp`",
    );
    let thesis = repo().join("assets/gaits/thesis.json");
    // RABBIT's gait is not a gait with feet: the file is named.
    refused(
        &[
            "simulate",
            "--robot",
            "feet7",
            "--gait",
            thesis.to_str().unwrap(),
        ],
        "thesis.json",
    );
    let feet7 = std::fs::read_to_string(repo().join("assets/robots/feet7.toml")).unwrap();
    let across = raw_file(
        &dir,
        "across.toml",
        feet7
            .replace("at = [0.10, 0.0]", "at = [0.0, 0.05]")
            .replace("at = [-0.06, 0.0]", "at = [0.0, -0.05]")
            .as_bytes(),
    );
    refused(
        &["simulate", "--robot", &across],
        "the toe is the contact farther along the link's axis",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_scenario_files_are_refused_naming_the_field() {
    let dir = folder("scenarios");
    let toml = |name: &str, text: &str| raw_file(&dir, name, text.as_bytes());
    let cases: Vec<(String, &str)> = vec![
        (toml("unknown.toml", "colour = 1\n"), "colour"),
        (toml("type.toml", "steps = \"x\"\n"), "scenario file"),
        (toml("zero-steps.toml", "steps = 0\n"), "steps"),
        (toml("negative-steps.toml", "steps = -1\n"), "scenario file"),
        (toml("too-many-steps.toml", "steps = 1000000000\n"), "steps"),
        (
            toml("nan-mass.toml", "torso_mass_scale = nan\n"),
            "torso_mass_scale",
        ),
        (
            toml("inf-noise.toml", "noise_percent = inf\n"),
            "noise_percent",
        ),
        (toml("no-window.toml", "[[push]]\nforce = 40.0\n"), "push"),
        (
            toml(
                "reversed.toml",
                "[[push]]\nforce = 40.0\nstart = 0.5\nend = 0.2\n",
            ),
            "push",
        ),
        (
            toml(
                "vertical.toml",
                "[[push]]\nforce = 40.0\nvertical = inf\nstep = 0\n",
            ),
            "push.vertical",
        ),
        (
            toml("controller.toml", "controller = \"pid\"\n"),
            "unknown controller",
        ),
        (
            toml("mpc-key.toml", "controller = \"mpc\"\n[mpc]\nhorizon = 3\n"),
            "horizon",
        ),
        (
            toml(
                "mpc-floor.toml",
                "controller = \"power-plus\"\n[mpc]\npower_floor = 0.0\n",
            ),
            "power floor 0 must be positive",
        ),
        (
            toml(
                "mpc-floor-torque.toml",
                "controller = \"mpc\"\n[mpc]\npower_floor = 2.0\n",
            ),
            "power_floor needs a power input weight",
        ),
        (
            toml(
                "mpc-normal.toml",
                "controller = \"mpc-plus\"\n[mpc]\nmin_normal_force = 1e9\n",
            ),
            "minimum normal force 1000000000 must be in 0..=3000 N",
        ),
        (
            toml(
                "mpc-normal-rows.toml",
                "controller = \"mpc\"\n[mpc]\nmin_normal_force = 50.0\n",
            ),
            "min_normal_force needs the contact rows",
        ),
        (
            toml(
                "mpc-weight.toml",
                "controller = \"mpc\"\n[mpc]\ninput_weight = \"bogus\"\n",
            ),
            "unknown variant `bogus`",
        ),
        (
            toml(
                "mpc-scale.toml",
                "controller = \"mpc\"\n[mpc]\nerror_weight_scale = [1.0, 2.0]\n",
            ),
            "expected an array of length 10",
        ),
        (
            toml(
                "mpc-input-scale.toml",
                "controller = \"mpc\"\n[mpc]\ninput_weight_scale = -1.0\n",
            ),
            "input weight scale -1 must be positive",
        ),
        (
            toml("gait.toml", "gait = \"/nonexistent/gait.json\"\n"),
            "gait file",
        ),
        (
            toml(
                "push-at.toml",
                "[[push]]\nforce = 3.0\nstep = 0\nat = \"knee\"\n",
            ),
            "unknown variant `knee`",
        ),
        (toml("plant.toml", "[plant]\nfemur = -0.9\n"), "plant.femur"),
        (toml("plant-key.toml", "[plant]\nhead = 2.0\n"), "head"),
        (
            toml("stride-mode.toml", "[stride]\nmode = \"pd\"\n"),
            "unknown variant `pd`",
        ),
        (
            toml("stride-gain.toml", "[stride]\nmode = \"pi\"\nkp = nan\n"),
            "stride.kp",
        ),
        (
            toml(
                "stride-coefficient.toml",
                "[stride]\nmode = \"pi\"\ncoefficient = [2, 6]\n",
            ),
            "stride.coefficient",
        ),
        (
            toml(
                "stride-speed.toml",
                "[stride]\nmode = \"pi\"\nspeed_target = 9.0\n",
            ),
            "stride.speed_target",
        ),
        (
            toml("lean-max.toml", "[lean]\nenabled = true\nmax = 3.0\n"),
            "lean.max (--lean-max) must be in [0, 1.2] rad (got 3)",
        ),
        (
            toml("lean-rate.toml", "[lean]\nrate = 0.0\n"),
            "lean.rate must be in (0, 100] rad/s",
        ),
        (toml("lean-key.toml", "[lean]\nangle = 1.0\n"), "angle"),
        (
            toml(
                "event-stride.toml",
                "[[event]]\nt = 1.0\nstride = \"fast\"\n",
            ),
            "event[0].stride: must be one of off, pi, library, library+pi",
        ),
        (
            toml("event-lean.toml", "[[event]]\nt = 1.0\nlean = \"yes\"\n"),
            "event[0].lean: must be true or false",
        ),
        (toml("truncated.toml", "steps = [1, 2\n"), "scenario file"),
        (
            raw_file(&dir, "binary.toml", &[0xff, 0xfe, 0x00, 0x01]),
            "UTF-16",
        ),
        (
            raw_file(&dir, "latin1.toml", b"name = \"caf\xe9\"\n"),
            "not UTF-8",
        ),
        ("/dev/zero".into(), "larger than"),
    ];
    for (path, needle) in &cases {
        refused(&["simulate", "--scenario", path], needle);
    }
    std::fs::remove_dir_all(&dir).unwrap();
    println!("bad scenario files: {} cases", cases.len());
}

/// Bad `[[event]]` lists: each refused in one line naming the event's index and key, by
/// `simulate` (with `--csv` and `--json` targets, which stay unwritten) and by `headless`
/// (which creates no folder).
#[test]
fn bad_event_lists_are_refused_naming_the_event_and_field() {
    let dir = folder("events");
    let ev = |body: &str| format!("controller = \"ctpd\"\nsteps = 2\n{body}");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unsorted",
            ev("[[event]]\nt = 0.5\npush = [1.0, 0.0]\n[[event]]\nt = 0.2\npush = [0.0, 0.0]\n"),
            "event[1].t",
        ),
        ("negative", ev("[[event]]\nt = -0.1\nnoise_percent = 5.0\n"), "event[0].t"),
        ("nan-time", ev("[[event]]\nt = nan\nnoise_percent = 5.0\n"), "event[0].t"),
        ("no-time", ev("[[event]]\npush = [1.0, 0.0]\n"), "event[0].t"),
        ("text-time", ev("[[event]]\nt = \"soon\"\npush = [1.0, 0.0]\n"), "event[0].t"),
        ("no-change", ev("[[event]]\nt = 0.1\n"), "event[0]: changes nothing"),
        ("unknown-key", ev("[[event]]\nt = 0.1\nshove = [1.0, 0.0]\n"), "unknown key `shove`"),
        ("nan-push", ev("[[event]]\nt = 0.1\npush = [nan, 0.0]\n"), "event[0].push"),
        ("short-push", ev("[[event]]\nt = 0.1\npush = [40.0]\n"), "event[0].push"),
        ("short-residual", ev("[[event]]\nt = 0.1\nresidual = [1.0, 2.0]\n"), "event[0].residual"),
        ("nan-torques", ev("[[event]]\nt = 0.1\ntorques = [nan, 0.0, 0.0, 0.0]\n"), "event[0].torques"),
        (
            "two-drives",
            ev("[[event]]\nt = 0.1\nresidual = [0.0, 0.0, 0.0, 0.0]\ntorques = [0.0, 0.0, 0.0, 0.0]\n"),
            "event[0].torques",
        ),
        ("text-push", ev("[[event]]\nt = 0.1\npush = \"hard\"\n"), "event[0].push"),
        (
            "mass",
            ev("[[event]]\nt = 0.1\npush = [0.0, 0.0]\n[[event]]\nt = 0.2\ntorso_mass_scale = 0.0\n"),
            "event[1].torso_mass_scale",
        ),
        ("inf-noise", ev("[[event]]\nt = 0.1\nnoise_percent = inf\n"), "event[0].noise_percent"),
        ("controller", ev("[[event]]\nt = 0.1\ncontroller = \"pid\"\n"), "event[0].controller"),
        (
            "ctpd-with-mpc-options",
            "controller = \"mpc\"\nsteps = 2\n[mpc]\ncontrol_horizon = 3\n[[event]]\nt = 0.1\ncontroller = \"ctpd\"\n".into(),
            "event[0].controller",
        ),
        (
            "gait",
            ev("[[event]]\nt = 0.1\ngait = \"/nonexistent/gait.json\"\n"),
            "event[0].gait",
        ),
        ("speed", ev("[[event]]\nt = 0.1\nspeed = 9.5\n"), "event[0].speed"),
        ("negative-speed", ev("[[event]]\nt = 0.1\nspeed = -1.0\n"), "event[0].speed"),
        ("not-a-table", ev("event = [1, 2]\n"), "event"),
        ("duration", ev("duration = -1.0\n"), "duration"),
    ];
    for (name, text, needle) in &cases {
        let path = raw_file(&dir, &format!("{name}.toml"), text.as_bytes());
        let before = snapshot(&dir);
        let csv = dir.join(format!("{name}.csv"));
        let csv = csv.to_str().unwrap();
        refused(&["simulate", "--scenario", &path, "--csv", csv], needle);
        let frames = dir.join(format!("{name}-frames"));
        let frames = frames.to_str().unwrap();
        refused(
            &[
                "headless",
                "--scenario",
                &path,
                "--frames",
                "1",
                "--out",
                frames,
            ],
            needle,
        );
        assert_eq!(snapshot(&dir), before, "{name}: something was written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
    println!("bad event lists: {} cases", cases.len());
}

/// Bad lesson files: each refused in one line naming the lesson and its field, by `headless`
/// (nothing created) and `window` (before any display).
#[test]
fn bad_lessons_are_refused_naming_the_field() {
    let dir = folder("lessons");
    let scenario = repo().join("assets/scenarios/push-40.toml");
    let scenario = scenario.to_str().unwrap();
    let head = format!("title = \"t\"\nscenario = \"{scenario}\"\n");
    let cases: Vec<(&str, String, &str)> = vec![
        ("no-title", format!("scenario = \"{scenario}\"\n"), "title"),
        (
            "empty-title",
            format!("title = \" \"\nscenario = \"{scenario}\"\n"),
            "title",
        ),
        ("no-scenario", "title = \"t\"\n".into(), "scenario"),
        (
            "missing-scenario",
            "title = \"t\"\nscenario = \"/nonexistent.toml\"\n".into(),
            "scenario",
        ),
        (
            "overlay",
            format!("{head}overlay = \"everything\"\n"),
            "overlay",
        ),
        ("unknown-key", format!("{head}colour = 1\n"), "colour"),
        (
            "unsorted",
            format!(
                "{head}[[caption]]\nt = 2.0\ntext = \"a\"\n[[caption]]\nt = 1.0\ntext = \"b\"\n"
            ),
            "caption[1].t",
        ),
        (
            "nan-time",
            format!("{head}[[caption]]\nt = nan\ntext = \"a\"\n"),
            "caption[0].t",
        ),
        (
            "empty-text",
            format!("{head}[[caption]]\nt = 0.0\ntext = \"\"\n"),
            "caption[0].text",
        ),
        (
            "long-text",
            format!(
                "{head}[[caption]]\nt = 0.0\ntext = \"{}\"\n",
                "x".repeat(401)
            ),
            "caption[0].text",
        ),
    ];
    for (name, text, needle) in &cases {
        let path = raw_file(&dir, &format!("{name}.toml"), text.as_bytes());
        let frames = dir.join(format!("{name}-frames"));
        refused(
            &[
                "headless",
                "--lesson",
                &path,
                "--frames",
                "1",
                "--out",
                frames.to_str().unwrap(),
            ],
            needle,
        );
        assert!(!frames.exists(), "{name}: created --out");
        refused(&["window", "--lesson", &path], needle);
    }
    refused(
        &[
            "headless",
            "--lesson",
            "x.toml",
            "--scenario",
            scenario,
            "--out",
            "/tmp/walker-never",
        ],
        "not both",
    );
    std::fs::remove_dir_all(&dir).unwrap();
    println!("bad lessons: {} cases", cases.len() + 1);
}

/// `dir/name` with old contents, for checking that a failure leaves it alone.
fn existing(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, b"old contents\n").unwrap();
    p
}

#[test]
fn failing_targets_leave_nothing_behind_and_clobber_nothing() {
    let dir = folder("targets");
    let blocker = existing(&dir, "blocker");
    let old_csv = existing(&dir, "old.csv");
    let under = blocker.join("x.csv");
    let under = under.to_str().unwrap();
    let d = dir.to_str().unwrap();
    let old = old_csv.to_str().unwrap();
    let frames = dir.join("frames");
    let frames = frames.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["simulate", "--steps", "1", "--csv", d],
            "is a directory",
        ),
        (
            vec!["simulate", "--steps", "1", "--csv", under],
            "not a directory",
        ),
        // A rejected run does not touch the old output.
        (vec!["simulate", "--steps", "0", "--csv", old], "steps"),
        (vec!["simulate", "--dq5", "NaN", "--csv", old], "dq5"),
        (
            vec!["optimize", "--quiet", "--out", under],
            "not a directory",
        ),
        (vec!["optimize", "--out", d], "is a directory"),
        (
            vec!["basin", "--grid", "2x2", "--csv", under],
            "not a directory",
        ),
        (vec!["basin", "--grid", "2x2", "--png", d], "is a directory"),
        (vec!["zero-dynamics", "--png", under], "not a directory"),
        (vec!["zero-dynamics", "--png", d], "is a directory"),
        (
            vec![
                "headless",
                "--frames",
                "1",
                "--out",
                blocker.to_str().unwrap(),
            ],
            "not a directory",
        ),
        (vec!["headless", "--fps", "1", "--out", frames], "--fps"),
        (
            vec!["simulate", "--steps", "1", "--csv", "/dev/full"],
            "No space left",
        ),
    ];
    let before = snapshot(&dir);
    for (args, needle) in &cases {
        let started = std::time::Instant::now();
        let run = refused(args, needle);
        // Output paths are checked before the work starts: optimize prints no progress.
        assert!(
            !run.stderr.contains("designing"),
            "{args:?}: {}",
            run.stderr
        );
        assert!(
            started.elapsed().as_secs_f64() < 30.0,
            "{args:?} ran the work first"
        );
    }
    assert_eq!(snapshot(&dir), before, "the failures changed the folder");
    let full = full_disk_cases(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    println!(
        "failing targets: {} cases (+{full} on a full file system)",
        cases.len()
    );
}

/// A 64 KiB tmpfs (when this process may mount one): a CSV that does not fit fails, leaves
/// the old file and no temporary file. Returns the cases run.
fn full_disk_cases(dir: &Path) -> usize {
    let mount = dir.join("tmpfs");
    std::fs::create_dir_all(&mount).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mount)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        // Not root: a read-only folder stands in (root writes through permission bits).
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("read-only");
        std::fs::create_dir_all(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let target = ro.join("run.csv");
        refused(
            &[
                "simulate",
                "--steps",
                "1",
                "--csv",
                target.to_str().unwrap(),
            ],
            "cannot write",
        );
        assert!(std::fs::read_dir(&ro).unwrap().next().is_none());
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
        return 1;
    }
    struct Unmount(PathBuf);
    impl Drop for Unmount {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(&self.0).status();
        }
    }
    let _guard = Unmount(mount.clone());
    let old = existing(&mount, "run.csv");
    let before = snapshot(&mount);
    refused(
        &["simulate", "--steps", "2", "--csv", old.to_str().unwrap()],
        "No space left",
    );
    assert_eq!(
        snapshot(&mount),
        before,
        "the full disk kept a partial file"
    );
    1
}

#[test]
fn special_targets_work_as_users_expect() {
    let dir = folder("special");
    // Through a symlink: the file it points to is replaced, the link stays.
    let real = existing(&dir, "real.csv");
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    let run = walker(&["simulate", "--steps", "1", "--csv", link.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(&real)
            .unwrap()
            .starts_with("t,step")
    );
    // A 250-byte file name.
    let long = dir.join(format!("{}.csv", "n".repeat(246)));
    let run = walker(&["simulate", "--steps", "1", "--csv", long.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(long.exists());
    // `-` is stdout: the CSV there, the table on stderr.
    let run = walker(&["simulate", "--steps", "1", "--csv", "-"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.starts_with("t,step,stance_leg"),
        "{}",
        &run.stdout[..80]
    );
    assert!(
        run.stderr.contains("outcome: walked 1 steps"),
        "{}",
        run.stderr
    );
    // A FIFO is a stream.
    let fifo = dir.join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let run = walker(&["simulate", "--steps", "1", "--csv", fifo.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let streamed = reader.join().unwrap();
    assert!(streamed.starts_with("t,step") && streamed.lines().count() > 400);
    // No temporary file anywhere.
    assert!(
        snapshot(&dir)
            .iter()
            .all(|(p, _)| !p.to_string_lossy().ends_with(".tmp"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
    println!("special targets: 4 cases");
}

/// A gait whose constraints bend the stance knee through the step: its virtual inertia I(θ)
/// changes sign. The zero dynamics say so honestly (no orbit exists, not stable, every number
/// finite), and the analyses that need a fixed point fail instead of reporting one.
#[test]
fn results_without_an_answer_are_failures_not_reports() {
    let dir = folder("nonfinite");
    let bent = gait_file(&dir, "bent.json", |v| {
        for (k, a) in v["alpha"][2].as_array_mut().unwrap().iter_mut().enumerate() {
            if (1..6).contains(&k) {
                *a = json!(a.as_f64().unwrap() - 3.0);
            }
        }
    });
    let zd = walker(&["zero-dynamics", "--json", "--gait", &bent]);
    assert_eq!(zd.code, 0, "{}", zd.stderr);
    let v = zd.json();
    assert_eq!(
        (v["exists"].as_bool(), v["stable"].as_bool()),
        (Some(false), Some(false))
    );
    assert!(v["inertia_range"][0].as_f64().unwrap() < 0.0, "{v}");
    for k in ["delta_zero_sq", "v_zero_max", "v_zero_minus", "zeta_star"] {
        assert!(v[k].as_f64().is_some_and(f64::is_finite), "{k}: {v}");
    }
    refused(&["poincare", "--gait", &bent], "does not complete a step");
    // The gain search: every gain set falls, the search fails (its progress line precedes).
    let tune = walker(&["tune-pd", "--gait", &bent, "--max-sweeps", "1"]);
    assert_eq!(tune.code, 2);
    let last = tune.stderr.trim_end().lines().last().unwrap();
    assert!(
        last.contains("found no gains with a fixed point"),
        "{}",
        tune.stderr
    );
    assert!(tune.stdout.is_empty());
    std::fs::remove_dir_all(dir).unwrap();
    println!("results without an answer: 3 cases");
}
