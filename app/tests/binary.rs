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
