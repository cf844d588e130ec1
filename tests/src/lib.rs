//! Helpers for the integration tests: run the `walker` command line in-process (the binary
//! is a three-line wrapper around the same function) and read its JSON.

use std::path::PathBuf;

/// What one command line produced.
pub struct CliRun {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl CliRun {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", self.stdout))
    }
}

/// Runs `walker <args>` with the repository root as the base of relative paths.
pub fn walker(args: &[&str]) -> CliRun {
    let (code, out, stderr) = walker_bytes(args);
    CliRun {
        code,
        stdout: String::from_utf8(out).expect("utf-8 stdout"),
        stderr,
    }
}

/// [`walker`] for a command that writes bytes to stdout (`--png -`): the exit code, stdout
/// as it is, and stderr.
pub fn walker_bytes(args: &[&str]) -> (i32, Vec<u8>, String) {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let argv = std::iter::once("walker").chain(args.iter().copied());
    let code = walker_app::cli::run(argv, &mut out, &mut err);
    (code, out, String::from_utf8(err).expect("utf-8 stderr"))
}

/// Runs `args`; it must be refused: exit 2, one line on stderr containing `needle`, no
/// panic, nothing on stdout.
pub fn refused(args: &[&str], needle: &str) -> CliRun {
    let run = walker(args);
    let err = run.stderr.trim_end();
    assert_eq!(
        run.code, 2,
        "walker {args:?} should be refused (exit 2); stderr: {err}"
    );
    assert_eq!(
        err.lines().count(),
        1,
        "walker {args:?}: not one line: {err:?}"
    );
    assert!(
        err.contains(needle),
        "walker {args:?}: {err:?} should name {needle:?}"
    );
    assert!(!err.contains("panicked"), "walker {args:?}: {err}");
    assert!(
        run.stdout.is_empty(),
        "walker {args:?} printed {:?}",
        run.stdout
    );
    run
}

/// `walker simulate --json <args>`, which must succeed, as JSON.
pub fn simulate(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["simulate", "--json"];
    all.extend_from_slice(args);
    let run = walker(&all);
    assert_eq!(run.code, 0, "walker {all:?} failed: {}", run.stderr);
    run.json()
}

/// The repository root (assets/ lives there).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh scratch file path for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walker-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(name)
}
