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

/// A progress bar on a terminal: stderr is a pseudo-terminal, so the basin's bar draws from
/// its worker threads and the headless renderer's from its systems. (The command line held
/// the stderr lock for the whole run, and both hung on their first draw.)
#[test]
fn progress_bars_on_a_terminal_do_not_hang() {
    use std::io::Read;
    use std::os::fd::FromRawFd;
    for args in [
        &["basin", "--grid", "9x9", "--steps", "2"][..],
        &[
            "headless", "--frames", "40", "--fps", "25", "--size", "160x120", "--gif",
        ][..],
    ] {
        let (mut master, mut slave) = (0, 0);
        // SAFETY: openpty writes two new descriptors into the integers it is given; the null
        // name, termios and window size ask for the defaults.
        let r = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        assert_eq!(r, 0, "openpty");
        // SAFETY: both descriptors were just opened and are owned here alone.
        let (master, slave) = unsafe {
            (
                std::fs::File::from_raw_fd(master),
                std::process::Stdio::from(std::fs::File::from_raw_fd(slave)),
            )
        };
        let gif = std::env::temp_dir().join(format!("walker-pty-{}.gif", std::process::id()));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_walker"));
        cmd.args(args)
            .stderr(slave)
            .stdout(std::process::Stdio::null());
        if args[0] == "headless" {
            cmd.arg(&gif).env("XDG_RUNTIME_DIR", std::env::temp_dir());
        }
        let mut child = cmd.spawn().expect("walker runs");
        let reader = std::thread::spawn(move || {
            let mut master = master;
            let mut seen = Vec::new();
            let mut buf = [0u8; 4096];
            while let Ok(n) = master.read(&mut buf) {
                if n == 0 {
                    break;
                }
                seen.extend_from_slice(&buf[..n]);
            }
            seen
        });
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            if start.elapsed().as_secs() > 120 {
                let _ = child.kill();
                break None;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        drop(cmd);
        assert!(
            status.is_some_and(|s| s.success()),
            "walker {args:?} hung or failed on a terminal"
        );
        let _ = std::fs::remove_file(&gif);
        drop(reader);
    }
}
