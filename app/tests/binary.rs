//! The real `walker` executable, spawned as a user would run it: exit codes and streams.

use std::process::Command;

fn walker(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_walker"))
        .args(args)
        .output()
        .expect("the walker binary runs")
}

#[test]
fn bad_input_exits_2_with_one_line_on_stderr() {
    for args in [
        &["simulate", "--controller", "nope"][..],
        &["simulate", "--dq5dot", "nan"][..],
        &["simulate", "--gait", "/no/such/gait.json"][..],
        &["simulate", "--bogus-flag"][..],
    ] {
        let out = walker(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn simulate_json_walks() {
    let out = walker(&["simulate", "--json", "--steps", "3"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "walked");
    assert_eq!(v["steps_completed"], 3);
}

#[test]
fn the_window_without_a_display_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_walker"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .expect("the walker binary runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no display") && err.trim_end().lines().count() == 1,
        "{err}"
    );
}

/// `walker simulate | head -1`: a closed stdout ends the run quietly, exit 0 (2 is bad input).
#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_walker"))
        .args(["simulate", "--steps", "30"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the walker binary runs");
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    // The read end is closed here, with the table still being written.
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The window checks its inputs before it looks for a display, and a display that is not
/// there is one line, without a winit dump.
#[test]
fn the_window_names_bad_input_first_and_a_broken_display_in_one_line() {
    let bad = Command::new(env!("CARGO_BIN_EXE_walker"))
        .args(["window", "--torso-mass-scale", "10"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        err.contains("--torso-mass-scale") && !err.contains("display"),
        "{err}"
    );
    let broken = Command::new(env!("CARGO_BIN_EXE_walker"))
        .args(["window", "--exit-after", "1"])
        .env("DISPLAY", ":987")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&broken.stderr);
    assert_eq!(broken.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!err.contains(".cargo/registry"), "{err}");
}
