//! `walker sweep`: the runs are the product of the axes, sharding does not change a row, a
//! killed sweep resumes to the same table (its writer's leftovers cleaned, a changed input
//! noticed), shards started at once in separate PID namespaces keep their own runs, a comma in
//! a CSV field survives, the maps are drawn, a whole-step push is the command line's `--push`,
//! and bad specs are refused in one line.

use std::path::{Path, PathBuf};
use std::process::Command;

const WALKER: &str = env!("CARGO_BIN_EXE_walker");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `walker`, run from the repository root (the specs name their base scenario from there).
fn walker() -> Command {
    let mut c = Command::new(WALKER);
    c.current_dir(repo());
    c
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walker-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Two grid axes (3 x 2) and a categorical controller axis (2): 12 runs.
/// (Its `base` is absolute: a spec file's paths are relative to its folder, here a scratch one.)
const SPEC: &str = concat!(
    "\nbase = \"",
    env!("CARGO_MANIFEST_DIR"),
    "/../assets/scenarios/nominal.toml\"",
    r#"
steps = 3
[push]
step = 0
duration_s = 0.2
[[axis]]
field = "push.force"
from = -40.0
to = 40.0
count = 3
[[axis]]
field = "push.onset_phase"
values = [0.0, 0.5]
[[axis]]
field = "controller"
values = ["ctpd", "ctpd-sat"]
"#
);

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let o = walker()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Every row of the CSV shards in `dir`, in run order (the header once).
fn table(dir: &Path) -> Vec<String> {
    let mut rows = Vec::new();
    let mut header = None;
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(f).unwrap();
        let mut lines = text.lines();
        let h = lines.next().unwrap().to_string();
        assert_eq!(header.get_or_insert(h.clone()), &h);
        rows.extend(lines.map(str::to_string));
    }
    rows.sort_by_key(|r| r.split(',').next().unwrap().parse::<u64>().unwrap());
    rows
}

#[test]
fn the_runs_are_the_product_and_shards_change_no_row() {
    let dir = scratch("product");
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let whole = dir.join("whole");
    sweep(&spec, &whole, &["--csv", "--shards", "1"]);
    let rows = table(&whole);
    assert_eq!(rows.len(), 3 * 2 * 2);
    let runs: Vec<u64> = rows
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(runs, (0..12).collect::<Vec<_>>());
    // The last axis is the fastest: run 1 is the second controller at the first force/onset.
    assert!(
        rows[0].starts_with("0,-40,0,ctpd,") && rows[1].starts_with("1,-40,0,ctpd-sat,"),
        "{rows:?}"
    );
    let sharded = dir.join("sharded");
    for i in 0..3 {
        let o = sweep(&spec, &sharded, &["--csv", "--shard", &format!("{i}/3")]);
        assert!(String::from_utf8_lossy(&o.stdout).contains("ran 1"));
    }
    assert_eq!(
        table(&sharded),
        rows,
        "the union of the shards is not the whole table"
    );
    // Parquet: the same runs, and the merge finds them all.
    let parquet = dir.join("parquet");
    let o = sweep(&spec, &parquet, &["--shards", "4", "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let walked = rows.iter().filter(|r| r.contains(",walked,")).count();
    assert_eq!(report["summary"]["walked"], walked);
    assert_eq!(report["summary"]["runs"], 12);
    // A map per controller and the page with both, over the two numeric axes.
    assert_eq!(
        report["summary"]["figures"],
        serde_json::json!(["_map-ctpd.png", "_map-ctpd-sat.png", "_comparison.png"])
    );
    for (file, size) in [
        ("_map-ctpd.png", (900, 640)),
        ("_map-ctpd-sat.png", (900, 640)),
        ("_comparison.png", (1800, 640)),
    ] {
        let png = image::open(parquet.join(file)).unwrap();
        assert_eq!((png.width(), png.height()), size, "{file}");
    }
    let merged = walker()
        .args(["sweep", "--merge"])
        .arg(&parquet)
        .output()
        .unwrap();
    assert!(merged.status.success());
    std::fs::remove_file(parquet.join("shard-00002-of-00004.parquet")).unwrap();
    let merged = walker()
        .args(["sweep", "--merge"])
        .arg(&parquet)
        .output()
        .unwrap();
    assert_eq!(merged.status.code(), Some(2));
    let err = String::from_utf8_lossy(&merged.stderr);
    assert!(
        err.contains("3 of 12 runs missing (shards 2 of 4)"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_sweep_resumes_to_the_same_table() {
    let dir = scratch("kill");
    let spec = dir.join("spec.toml");
    // 96 slower runs (mpc-plus, 8 steps) in 48 shards of 2.
    std::fs::write(
        &spec,
        SPEC.replace("count = 3", "count = 24")
            .replace("steps = 3", "steps = 8")
            .replace(r#"["ctpd", "ctpd-sat"]"#, r#"["mpc-plus", "ctpd-sat"]"#),
    )
    .unwrap();
    let clean = dir.join("clean");
    sweep(&spec, &clean, &["--csv", "--shards", "48"]);
    let killed = dir.join("killed");
    let mut child = walker()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&killed)
        .args(["--csv", "--shards", "48"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let shards = |d: &Path| {
        std::fs::read_dir(d).map_or(0, |r| {
            r.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "csv")
            })
            .count()
        })
    };
    while shards(&killed) < 3 {
        std::thread::sleep(std::time::Duration::from_millis(5));
        if child.try_wait().unwrap().is_some() {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = shards(&killed);
    assert!(before < 48, "the sweep finished before it could be killed");
    // No partial shard: every shard file there is whole (as many rows as its meta says). A
    // write the kill interrupted leaves only its hidden temporary file, never a shard.
    for e in std::fs::read_dir(&killed).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "csv") {
            let rows = std::fs::read_to_string(&p).unwrap().lines().count() - 1;
            let name = p.file_name().unwrap().to_string_lossy();
            let meta = p.with_file_name(format!("_{name}.meta"));
            // (Killed between the shard and its meta, a shard has none: it is run again.)
            let Ok(meta) = std::fs::read_to_string(&meta) else {
                continue;
            };
            assert!(
                meta.contains(&format!("rows={rows}\n")),
                "{}: {rows} rows, {meta}",
                p.display()
            );
        }
    }
    let o = sweep(&spec, &killed, &["--csv", "--shards", "48", "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report["skipped"].as_array().unwrap().len() >= before - 1);
    assert_eq!(table(&killed), table(&clean));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_specs_are_refused_in_one_line_and_nothing_is_written() {
    let dir = scratch("bad");
    let cases: [(&str, String, &str); 9] = [
        (
            "unknown-axis",
            SPEC.replace("push.onset_phase", "push.colour"),
            "unknown axis `push.colour`",
        ),
        (
            "empty-range",
            SPEC.replace("to = 40.0", "to = -50.0"),
            "empty range",
        ),
        (
            "count-0",
            SPEC.replace("count = 3", "count = 0"),
            "axis[0].count",
        ),
        (
            "empty-values",
            SPEC.replace("[0.0, 0.5]", "[]"),
            "axis[1].values: empty",
        ),
        (
            "bad-controller",
            SPEC.replace("\"ctpd-sat\"", "\"telepathy\""),
            "telepathy",
        ),
        (
            "bad-onset",
            SPEC.replace("[0.0, 0.5]", "[0.0, 1.5]"),
            "push.onset_phase",
        ),
        (
            "huge",
            SPEC.replace("count = 3", "count = 1000000")
                .replace("values = [0.0, 0.5]", "from = 0.0\nto = 1.0\ncount = 100"),
            "pass --yes",
        ),
        (
            "10^12",
            SPEC.replace("count = 3", "count = 1000000")
                .replace(
                    "values = [0.0, 0.5]",
                    "from = 0.0\nto = 1.0\ncount = 1000000",
                )
                .replace("values = [\"ctpd\", \"ctpd-sat\"]", "values = [\"ctpd\"]"),
            "1000000000000 runs (more than 10000000): pass --yes",
        ),
        (
            "whole-step-onset",
            SPEC.replace("duration_s = 0.2", "whole_step = true"),
            "`push.onset_phase` cannot be swept with a whole-step push",
        ),
    ];
    for (name, text, needle) in cases {
        let spec = dir.join(format!("{name}.toml"));
        std::fs::write(&spec, text).unwrap();
        let out = dir.join(name);
        let o = walker()
            .arg("sweep")
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(
            !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
            "{name} wrote"
        );
    }
    // An unwritable folder: a file in the way.
    let spec = dir.join("ok.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let o = walker()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a directory"));
    // A folder that cannot be made (as root, permissions do not stop us; /proc does).
    let o = walker()
        .arg("sweep")
        .arg(&spec)
        .args(["--out", "/proc/walker-sweep"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("/proc/walker-sweep: cannot create it"),
        "{err}"
    );
    // Map axes that are not the spec's, or not numeric: refused before any run.
    for (plot, needle) in [
        (
            "push.force,torso_mass_scale",
            "`torso_mass_scale` is not an axis",
        ),
        ("controller,push.force", "`controller` is categorical"),
        ("push.force", "--plot must name two axes"),
    ] {
        let out = dir.join("plot");
        let o = walker()
            .arg("sweep")
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .args(["--plot", plot])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{plot}: {err}");
        assert!(err.contains(needle), "{plot}: {err}");
        assert!(!out.exists(), "{plot} wrote");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A whole-step swept push is the thesis' push of `walker simulate --push F --push-step 0`:
/// the same outcome, steps and fall, for a shove that `ctpd-sat` does not survive (§4.6) and
/// one it does.
#[test]
fn a_whole_step_push_is_the_command_line_push() {
    let dir = scratch("whole");
    let spec = dir.join("spec.toml");
    std::fs::write(
        &spec,
        format!(
            r#"
base = "{}/assets/scenarios/nominal.toml"
steps = 4
[push]
step = 0
whole_step = true
[[axis]]
field = "push.force"
values = [40.0, 10.0]
[[axis]]
field = "controller"
values = ["ctpd-sat"]
"#,
            repo().display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let twice = walker()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .args(["--plot", "push.force,push.force"])
        .output()
        .unwrap();
    assert_eq!(twice.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&twice.stderr).contains("two different axes"));
    sweep(&spec, &out, &["--csv"]);
    let rows = table(&out);
    for (row, force) in rows.iter().zip(["40", "10"]) {
        let o = walker()
            .args([
                "simulate",
                "--controller",
                "ctpd-sat",
                "--steps",
                "4",
                "--json",
            ])
            .args(["--push", force, "--push-step", "0"])
            .output()
            .unwrap();
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[3], r["outcome"], "{force} N");
        assert_eq!(cells[4], r["steps_completed"].to_string(), "{force} N");
        match r["fall"].as_object() {
            Some(f) => {
                assert_eq!(cells[5], f["step"].to_string());
                assert_eq!(
                    cells[6].parse::<f64>().unwrap(),
                    f["time"].as_f64().unwrap()
                );
                assert_eq!(cells[7], f["reason"]);
            }
            None => assert_eq!(cells[5], ""),
        }
    }
    assert!(
        rows[0].contains(",fell,") && rows[1].contains(",walked,"),
        "{rows:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The command that runs its arguments as PID 1 of a new PID namespace: `unshare` as root, or
/// in a user namespace of its own. Without either the test fails saying so: it cannot pass
/// without running what it tests.
fn in_own_pid_namespace() -> Vec<&'static str> {
    let ways = [
        vec!["unshare", "--pid", "--fork", "--mount-proc"],
        vec![
            "unshare",
            "--user",
            "--map-root-user",
            "--pid",
            "--fork",
            "--mount-proc",
        ],
    ];
    let mut tried = Vec::new();
    for way in ways {
        let o = Command::new(way[0])
            .args(&way[1..])
            .args(["sh", "-c", "echo $$"])
            .output();
        match o {
            Ok(o) if o.status.success() && o.stdout == b"1\n" => return way,
            Ok(o) => tried.push(format!(
                "`{}`: {}",
                way.join(" "),
                String::from_utf8_lossy(&o.stderr).trim()
            )),
            Err(e) => tried.push(format!("`{}`: {e}", way.join(" "))),
        }
    }
    panic!(
        "no PID namespaces here ({}): this test needs `unshare --pid` (util-linux) as root or \
         with unprivileged user namespaces",
        tried.join("; ")
    );
}

/// Eight `walker sweep --shard i/8` on one folder, each PID 1 of its own PID namespace (as
/// every pod of the shipped Kubernetes indexed job is), held at a barrier and released
/// together: every shard succeeds, holds its own runs only, and the folder is the one-process
/// sweep's table with its spec intact. (With temporary files named by PID, every trial failed:
/// shards refused, `spec.toml` holding CSV rows, a shard holding another's runs.)
#[test]
fn shards_started_at_once_in_separate_pid_namespaces_keep_their_own_runs() {
    let unshare = in_own_pid_namespace();
    let dir = scratch("pidns");
    let spec = dir.join("in.toml");
    let text = SPEC.replace("count = 3", "count = 8"); // 32 runs, 4 per shard
    std::fs::write(&spec, &text).unwrap();
    let whole = dir.join("whole");
    sweep(&spec, &whole, &["--csv", "--shards", "8", "--json"]);
    let reference = table(&whole);
    for trial in 0..3 {
        let out = dir.join(format!("out-{trial}"));
        let go = dir.join(format!("go-{trial}"));
        let shards: Vec<_> = (0..8)
            .map(|i| {
                Command::new(unshare[0])
                    .args(&unshare[1..])
                    .args([
                        "sh",
                        "-c",
                        r#"while [ ! -e "$1" ]; do sleep 0.002; done
                           echo "pid $$"
                           exec "$2" sweep "$3" --out "$4" --csv --shard "$5""#,
                        "sh",
                    ])
                    .arg(&go)
                    .arg(WALKER)
                    .arg(&spec)
                    .arg(&out)
                    .arg(format!("{i}/8"))
                    .current_dir(repo())
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        // All eight wait at the barrier; release them together.
        std::thread::sleep(std::time::Duration::from_millis(200));
        std::fs::write(&go, "").unwrap();
        for (i, shard) in shards.into_iter().enumerate() {
            let o = shard.wait_with_output().unwrap();
            let (stdout, stderr) = (
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr),
            );
            assert!(o.status.success(), "trial {trial}, shard {i}: {stderr}");
            assert!(
                stdout.starts_with("pid 1\n"),
                "shard {i} not PID 1: {stdout}"
            );
        }
        // The spec as every shard keeps it: anchored at its folder, then its text.
        let kept = std::fs::read_to_string(out.join("_spec.toml")).unwrap();
        assert!(
            kept.starts_with("paths_from = ") && kept.ends_with(&text),
            "{kept}"
        );
        assert_eq!(table(&out), reference, "trial {trial}");
        let merged = walker()
            .args(["sweep", "--json", "--merge"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&merged.stderr);
        assert!(merged.status.success(), "trial {trial}: {err}");
        let names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            !names.iter().any(|n| n.ends_with(".tmp")),
            "a temporary file is left: {names:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A gait file named `g,1.json`: the CSV shards quote the field, so the CSV sweep, its
/// `--merge` and the Parquet sweep of the same spec agree (2 of 2 walked, both gaits named
/// whole). Split by hand, the comma shifted every later column: 1 of 2 walked.
#[test]
fn a_comma_in_a_csv_field_survives_the_merge_and_the_summary() {
    let dir = scratch("comma");
    let gait = dir.join("g,1.json");
    std::fs::copy(repo().join("assets/gaits/thesis.json"), &gait).unwrap();
    let thesis = repo()
        .join("assets/gaits/thesis.json")
        .canonicalize()
        .unwrap();
    let spec = dir.join("in.toml");
    std::fs::write(
        &spec,
        format!(
            "base = {:?}\nsteps = 3\n[[axis]]\nfield = \"gait\"\n\
             values = [{:?}, {:?}]\n[[axis]]\nfield = \"controller\"\nvalues = [\"ctpd-sat\"]\n",
            repo()
                .join("assets/scenarios/nominal.toml")
                .to_str()
                .unwrap(),
            gait.to_str().unwrap(),
            thesis.to_str().unwrap()
        ),
    )
    .unwrap();
    let report = |out: &Path, extra: &[&str]| -> serde_json::Value {
        let o = sweep(&spec, out, &[extra, &["--json"]].concat());
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let csv = report(&dir.join("csv"), &["--csv"]);
    let parquet = report(&dir.join("parquet"), &[]);
    for r in [&csv, &parquet] {
        assert_eq!(r["summary"]["runs"], 2);
        assert_eq!(r["summary"]["walked"], 2, "{r}");
        assert_eq!(
            r["summary"]["walked_by"]["gait"],
            serde_json::json!({ gait.to_str().unwrap(): 1.0, thesis.to_str().unwrap(): 1.0 })
        );
    }
    let merged = walker()
        .args(["sweep", "--json", "--merge"])
        .arg(dir.join("csv"))
        .output()
        .unwrap();
    assert!(merged.status.success());
    let merged: serde_json::Value = serde_json::from_slice(&merged.stdout).unwrap();
    assert_eq!(merged["walked"], 2, "{merged}");
    assert_eq!(merged["walked_by"], csv["summary"]["walked_by"]);
    // The field is quoted as RFC 4180 says, the row has as many cells as the header.
    let shard = std::fs::read_to_string(dir.join("csv/shard-00000-of-00001.csv")).unwrap();
    assert!(
        shard.contains(&format!("0,\"{}\",ctpd-sat,walked,", gait.display())),
        "{shard}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A resumed sweep removes the temporary file a killed writer left (no process holds its lock)
/// and keeps one a live writer holds.
#[test]
fn a_resume_removes_a_killed_writers_temporary_and_keeps_a_held_one() {
    let dir = scratch("stale");
    let spec = dir.join("in.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let out = dir.join("out");
    sweep(&spec, &out, &["--csv", "--shards", "2"]);
    let killed = out.join(".walker-0123456789abcdef0123456789abcdef.tmp");
    std::fs::write(&killed, "0,-40,0,ctpd,wal").unwrap();
    let held = out.join(".walker-fedcba9876543210fedcba9876543210.tmp");
    let lock = std::fs::File::create(&held).unwrap();
    lock.lock().unwrap();
    let o = sweep(&spec, &out, &["--csv", "--shards", "2", "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["skipped"], serde_json::json!([0, 1]));
    assert!(
        !killed.exists(),
        "the killed writer's temporary file is still there"
    );
    assert!(
        held.exists(),
        "a temporary file held by a live writer was removed"
    );
    drop(lock);
    sweep(&spec, &out, &["--csv", "--shards", "2"]);
    assert!(!held.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Resuming hashes the files the runs read, not only the spec's text: after the gait file or
/// the base scenario changes, every shard runs again.
#[test]
fn a_resume_reruns_the_shards_after_the_base_or_a_gait_file_changed() {
    let dir = scratch("inputs");
    let gait = dir.join("gait.json");
    std::fs::copy(repo().join("assets/gaits/thesis.json"), &gait).unwrap();
    let base = dir.join("base.toml");
    let base_text = format!(
        "controller = \"ctpd\"\nsteps = 3\ngait = {:?}\n",
        gait.to_str().unwrap()
    );
    std::fs::write(&base, &base_text).unwrap();
    let spec = dir.join("in.toml");
    std::fs::write(
        &spec,
        format!(
            "base = {:?}\n[[axis]]\nfield = \"push.force\"\nvalues = [0.0, 20.0]\n",
            base.to_str().unwrap()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let ran = || -> usize {
        let o = sweep(&spec, &out, &["--csv", "--shards", "2", "--json"]);
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        report["ran"].as_array().unwrap().len()
    };
    assert_eq!(ran(), 2);
    assert_eq!(ran(), 0, "nothing changed: all resumed");
    let mut json = std::fs::read_to_string(&gait).unwrap();
    json.push('\n');
    std::fs::write(&gait, json).unwrap();
    assert_eq!(ran(), 2, "the gait file changed");
    assert_eq!(ran(), 0);
    std::fs::write(&base, base_text.replace("steps = 3", "steps = 4")).unwrap();
    assert_eq!(ran(), 2, "the base scenario changed");
    let _ = std::fs::remove_dir_all(&dir);
}
