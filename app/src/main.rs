//! `walker`: see `walker --help`.

fn main() {
    private_runtime_dir();
    // The streams are not locked for the whole run: progress bars draw on stderr from worker
    // threads (the basin's rayon pool, the renderer's systems), and a lock held here would
    // deadlock them in a terminal.
    let code = walker_app::cli::run(
        std::env::args_os(),
        &mut std::io::stdout(),
        &mut std::io::stderr(),
    );
    std::process::exit(code);
}

/// Mesa and winit complain on stderr when `XDG_RUNTIME_DIR` is unset (a cron job, a CI
/// container); give them a private one, as a login session would.
fn private_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| !d.is_empty()) {
        return;
    }
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    // One per user (the owner of this process), reused from run to run.
    let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("walker-runtime-{uid}"));
    let private = std::fs::create_dir_all(&dir).is_ok()
        && std::fs::metadata(&dir).is_ok_and(|m| m.uid() == uid)
        && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok();
    if private {
        // SAFETY: called first thing in `main`, before any other thread exists, so no other
        // thread can be reading the environment.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}
