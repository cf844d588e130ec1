//! Paths inside files resolve from the file (issue #25): a gait or params path in a
//! scenario, a scenario in a lesson, the `base` (and `gait` axis values) of a sweep spec.
//! The binary is run from folders other than the repository root, as a user of a clone
//! would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const WALKER: &str = env!("CARGO_BIN_EXE_walker");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walker-paths-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `walker <args>` run from `cwd`.
fn walker_in(cwd: &Path, args: &[&std::ffi::OsStr]) -> Output {
    Command::new(WALKER)
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn files(dir: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(repo().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    out.sort();
    out
}

/// Every shipped scenario, lesson and sweep spec loads, and runs, with the working directory
/// a temporary folder: each names its files relative to itself.
#[test]
fn every_shipped_file_loads_from_another_folder() {
    let cwd = scratch("shipped");
    let scenarios = files("assets/scenarios");
    assert!(scenarios.len() >= 16, "{scenarios:?}");
    for s in &scenarios {
        let o = walker_in(
            &cwd,
            &[
                "simulate".as_ref(),
                "--scenario".as_ref(),
                s.as_os_str(),
                "--steps".as_ref(),
                "1".as_ref(),
                "--json".as_ref(),
            ],
        );
        let report: serde_json::Value =
            serde_json::from_str(&ok(&o, &s.display().to_string())).unwrap();
        assert!(report["outcome"].is_string(), "{}: {report}", s.display());
    }
    let lessons = files("assets/lessons");
    assert_eq!(lessons.len(), 3);
    for l in &lessons {
        let out = cwd.join(l.file_stem().unwrap());
        let o = walker_in(
            &cwd,
            &[
                "headless".as_ref(),
                "--lesson".as_ref(),
                l.as_os_str(),
                "--frames".as_ref(),
                "1".as_ref(),
                "--size".as_ref(),
                "160x90".as_ref(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
        );
        ok(&o, &l.display().to_string());
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1, "one frame");
    }
    let sweeps = files("assets/sweeps");
    assert_eq!(sweeps.len(), 4);
    for (i, s) in sweeps.iter().enumerate() {
        // One shard of many: a run or two of the sweep, enough to build its scenario.
        let out = cwd.join(format!("sweep-{i}"));
        let o = walker_in(
            &cwd,
            &[
                "sweep".as_ref(),
                s.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
                "--shard".as_ref(),
                "0/99999".as_ref(),
                "--json".as_ref(),
            ],
        );
        ok(&o, &s.display().to_string());
        // The copy kept with the shards says where its paths resolve from.
        let kept = std::fs::read_to_string(out.join("_spec.toml")).unwrap();
        let from = format!(
            "paths_from = {}",
            toml::Value::String(repo().join("assets/sweeps").display().to_string())
        );
        assert!(kept.starts_with(&from), "{kept}");
    }
    // The README's commands, from the repository root, are unchanged.
    let o = walker_in(
        &repo(),
        &[
            "simulate".as_ref(),
            "--scenario".as_ref(),
            "assets/scenarios/book-7.4.2.toml".as_ref(),
            "--steps".as_ref(),
            "1".as_ref(),
        ],
    );
    ok(&o, "from the root");
    std::fs::remove_dir_all(&cwd).unwrap();
}

/// A tree of files that name each other relatively (a scenario naming a gait and a params
/// file, a sweep naming the scenario and a gait axis), moved away from the repository, runs
/// from any folder to the same numbers as the same run named by absolute flags; its sweep
/// merges from a third folder.
#[test]
fn a_tree_of_files_resolves_inside_itself() {
    let tree = scratch("tree");
    for d in ["scenarios", "gaits", "params", "sweeps", "elsewhere"] {
        std::fs::create_dir_all(tree.join(d)).unwrap();
    }
    let gait = tree.join("gaits/slow.json");
    let params = tree.join("params/book.toml");
    std::fs::copy(repo().join("assets/gaits/hzd-0.5.json"), &gait).unwrap();
    std::fs::copy(repo().join("assets/params/rabbit-book.toml"), &params).unwrap();
    std::fs::write(
        tree.join("scenarios/s.toml"),
        "controller = \"ctpd\"\ngait = \"../gaits/slow.json\"\nparams = \"../params/book.toml\"\n\
         steps = 3\n",
    )
    .unwrap();
    // A gait event's file, too.
    std::fs::write(
        tree.join("scenarios/e.toml"),
        "steps = 4\n[[event]]\nt = 0.3\ngait = \"../gaits/slow.json\"\n",
    )
    .unwrap();
    let json = |o: &Output| -> serde_json::Value {
        let mut v: serde_json::Value = serde_json::from_str(&ok(o, "simulate")).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("controller_tick_us");
        o.remove("scenario");
        v
    };
    let relative = json(&walker_in(
        &tree.join("elsewhere"),
        &[
            "simulate".as_ref(),
            "--scenario".as_ref(),
            "../scenarios/s.toml".as_ref(),
            "--json".as_ref(),
        ],
    ));
    let by_flags = json(&walker_in(
        &repo(),
        &[
            "simulate".as_ref(),
            "--gait".as_ref(),
            gait.as_os_str(),
            "--params".as_ref(),
            params.as_os_str(),
            "--steps".as_ref(),
            "3".as_ref(),
            "--json".as_ref(),
        ],
    ));
    assert_eq!(relative["outcome"], "walked", "{relative}");
    assert_eq!(relative, by_flags);
    // The book's friction (16.5 / 5.48 N m s) and the slow gait: not the default run.
    let default = json(&walker_in(
        &repo(),
        &[
            "simulate".as_ref(),
            "--steps".as_ref(),
            "3".as_ref(),
            "--json".as_ref(),
        ],
    ));
    assert_ne!(relative["steps"], default["steps"]);
    let event = json(&walker_in(
        &tree.join("elsewhere"),
        &[
            "simulate".as_ref(),
            "--scenario".as_ref(),
            tree.join("scenarios/e.toml").as_os_str(),
            "--json".as_ref(),
        ],
    ));
    assert_eq!(event["outcome"], "walked", "{event}");

    std::fs::write(
        tree.join("sweeps/sw.toml"),
        "base = \"../scenarios/s.toml\"\nsteps = 2\n[[axis]]\nfield = \"gait\"\n\
         values = [\"../gaits/slow.json\"]\n[[axis]]\nfield = \"torso_mass_scale\"\n\
         values = [1.0, 1.2]\n",
    )
    .unwrap();
    let out = tree.join("out");
    ok(
        &walker_in(
            &tree.join("elsewhere"),
            &[
                "sweep".as_ref(),
                "../sweeps/sw.toml".as_ref(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
        ),
        "sweep",
    );
    // Resumed from another folder: the same spec (nothing to run), and merged from a third.
    let again = ok(
        &walker_in(
            &tree,
            &[
                "sweep".as_ref(),
                "sweeps/sw.toml".as_ref(),
                "--out".as_ref(),
                out.as_os_str(),
                "--json".as_ref(),
            ],
        ),
        "resume",
    );
    let again: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(again["ran"], serde_json::json!([]), "{again}");
    assert_eq!(again["skipped"], serde_json::json!([0]), "{again}");
    let merged = ok(
        &walker_in(
            &std::env::temp_dir(),
            &["sweep".as_ref(), "--merge".as_ref(), out.as_os_str()],
        ),
        "merge",
    );
    assert!(merged.contains("all 2 runs there"), "{merged}");
    std::fs::remove_dir_all(&tree).unwrap();
}

/// A value no run can use names the file it comes from, and so does a file it names that
/// is not there (with the path it was looked for at).
#[test]
fn value_errors_name_the_file() {
    let dir = scratch("errors");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "steps = 0\n").unwrap();
    let missing = dir.join("missing.toml");
    std::fs::write(&missing, "gait = \"gaits/none.json\"\n").unwrap();
    let spec = dir.join("spec.toml");
    let out = dir.join("out");
    std::fs::write(
        &spec,
        "base = \"bad.toml\"\n[[axis]]\nfield = \"seed\"\nvalues = [1]\n",
    )
    .unwrap();
    let cases = [
        (
            vec!["simulate".as_ref(), "--scenario".as_ref(), bad.as_os_str()],
            format!(
                "{}: steps (--steps) must be between 1 and 100000",
                bad.display()
            ),
        ),
        (
            vec![
                "simulate".as_ref(),
                "--scenario".as_ref(),
                missing.as_os_str(),
            ],
            format!(
                "{}: gait: no gait file {}",
                missing.display(),
                dir.join("gaits/none.json").display()
            ),
        ),
        (
            vec![
                "sweep".as_ref(),
                spec.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
            format!(
                "{}: base: {}: steps (--steps) must be",
                spec.display(),
                bad.display()
            ),
        ),
    ];
    for (args, needle) in &cases {
        let o = walker_in(Path::new("/"), args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains(needle.as_str()),
            "{err:?} should hold {needle:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
