//! Screenshot regression: scenarios rendered headless (Mesa's CPU Vulkan driver) at fixed
//! simulation times and compared with the goldens in `screenshots/`.
//!
//! Tolerance: a pixel differs when any channel differs by more than 24/255; a frame matches
//! when at most 0.3 % of its pixels differ and the mean absolute channel difference is at
//! most 0.6/255. Frames were byte-identical across runs on this machine; the tolerance only
//! absorbs a different Mesa build's rasterisation of anti-aliased edges and text, while a
//! moved link (thousands of pixels) or a changed number in the panel fails.
//!
//! On a mismatch the new frame and an amplified difference image are written to
//! `screenshots/failures/` and named in the failure. Regenerate the goldens with
//! `UPDATE_SCREENSHOTS=1 cargo test --release -p walker-app --test screenshots`.
//!
//! (This file lives in `tests/` with the other cross-crate tests but is a test target of
//! `walker-app`, so that it can spawn the real `walker` binary: one process per render.)

use std::path::PathBuf;
use std::process::Command;

const FPS: u32 = 30;
const PIXEL_THRESHOLD: u8 = 24;
const MAX_DIFFERING: f64 = 0.003;
const MAX_MEAN: f64 = 0.6;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Renders `scenario` headless and returns the frame at simulation time `frame / FPS`.
fn render(scenario: &str, frame: u32, extra: &[&str]) -> image::RgbImage {
    let out = std::env::temp_dir().join(format!(
        "walker-shots-{}-{scenario}-{frame}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let scenario_path = repo().join(format!("assets/scenarios/{scenario}.toml"));
    let status = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(["headless", "--scenario"])
        .arg(&scenario_path)
        .args([
            "--frames",
            &(frame + 1).to_string(),
            "--fps",
            &FPS.to_string(),
        ])
        .args([
            "--every",
            &frame.max(1).to_string(),
            "--size",
            "1280x720",
            "--out",
        ])
        .arg(&out)
        .args(extra)
        .output()
        .expect("walker runs");
    assert!(
        status.status.success(),
        "walker headless {scenario} failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let path = out.join(format!("frame_{frame:05}.png"));
    let img = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let _ = std::fs::remove_dir_all(&out);
    img
}

struct Diff {
    differing: f64,
    mean: f64,
    image: image::RgbImage,
}

fn diff(a: &image::RgbImage, b: &image::RgbImage) -> Diff {
    let mut image = image::RgbImage::new(a.width(), a.height());
    let (mut differing, mut total) = (0usize, 0u64);
    for ((pa, pb), pd) in a.pixels().zip(b.pixels()).zip(image.pixels_mut()) {
        let d: [u8; 3] = std::array::from_fn(|c| pa[c].abs_diff(pb[c]));
        total += d.iter().map(|&v| v as u64).sum::<u64>();
        if d.iter().any(|&v| v > PIXEL_THRESHOLD) {
            differing += 1;
        }
        *pd = image::Rgb(d.map(|v| v.saturating_mul(8)));
    }
    let n = (a.width() * a.height()) as f64;
    Diff {
        differing: differing as f64 / n,
        mean: total as f64 / (3.0 * n),
        image,
    }
}

fn check(name: &str, scenario: &str, seconds: f64) {
    check_with(name, scenario, seconds, &[]);
}

fn check_with(name: &str, scenario: &str, seconds: f64, extra: &[&str]) {
    let frame = (seconds * FPS as f64).round() as u32;
    let got = render(scenario, frame, extra);
    let golden_path = repo().join(format!("screenshots/{name}.png"));
    if std::env::var_os("UPDATE_SCREENSHOTS").is_some() {
        got.save(&golden_path).expect("write golden");
        return;
    }
    let failures = repo().join("screenshots/failures");
    let fail = |why: String, diff_image: Option<&image::RgbImage>| -> ! {
        std::fs::create_dir_all(&failures).expect("failures dir");
        let new = failures.join(format!("{name}.new.png"));
        got.save(&new).expect("write new frame");
        let mut names = new.display().to_string();
        if let Some(d) = diff_image {
            let p = failures.join(format!("{name}.diff.png"));
            d.save(&p).expect("write diff");
            names = format!("{names} and {}", p.display());
        }
        panic!("screenshot `{name}` ({scenario} at t = {seconds} s): {why}; wrote {names}");
    };
    let golden = match image::open(&golden_path) {
        Ok(g) => g.to_rgb8(),
        Err(e) => fail(format!("no golden {} ({e})", golden_path.display()), None),
    };
    if golden.dimensions() != got.dimensions() {
        fail(
            format!(
                "size {:?} vs golden {:?}",
                got.dimensions(),
                golden.dimensions()
            ),
            None,
        );
    }
    let d = diff(&got, &golden);
    if d.differing > MAX_DIFFERING || d.mean > MAX_MEAN {
        fail(
            format!(
                "{:.3} % of pixels differ (max {:.1} %), mean difference {:.3} (max {MAX_MEAN})",
                d.differing * 100.0,
                MAX_DIFFERING * 100.0,
                d.mean
            ),
            Some(&d.image),
        );
    }
}

#[test]
fn nominal_walking_at_one_second() {
    check("nominal", "nominal", 1.0);
}

#[test]
fn forty_newton_push_during_the_first_step() {
    check("push-40", "push-40", 0.2);
}

/// The improved MPC mid-recovery from the 40 N push: torques pinned at the limits, the
/// controller's tick shown as headless.
#[test]
fn mpc_plus_recovering_from_the_forty_newton_push() {
    check("mpc-plus-push-40", "mpc-plus-push-40", 1.2);
}

/// The rapier twin as a ghost over the analytic walker after the 40 N push (ctpd), with the
/// divergence readout in the panel. Rapier is deterministic too, so the frame is fixed.
#[test]
fn rapier_twin_ghost_after_the_forty_newton_push() {
    check_with("twin-push-40", "push-40", 1.5, &["--twin"]);
}

/// A designed library gait: the speed selector on 1.0 m/s, and the gait file's walk check
/// warning that the thesis MPC (prediction with u = 0) slips on it, before it does.
#[test]
fn library_gait_with_its_walk_check_warning() {
    check("fast-gait-mpc", "fast-gait-mpc", 0.367);
}

#[test]
fn doubled_torso_mass() {
    check("heavy-torso", "heavy-torso", 0.5);
}

#[test]
fn thirty_percent_input_noise() {
    check("noise-30", "noise-30", 1.5);
}

#[test]
fn a_fall_shows_its_reason() {
    check("fall", "fall", 0.5);
}

/// Same scenario, same frame, same bytes (simulation time drives everything).
#[test]
fn headless_frames_are_deterministic() {
    let a = render("noise-30", 12, &[]);
    let b = render("noise-30", 12, &[]);
    assert!(a == b, "two renders of the same frame differ");
}

/// An absurd push ends in a reported fall, rendered, without NaN or a panic.
#[test]
fn extreme_push_renders_a_fall() {
    let img = render("push-2000", 15, &[]);
    assert_eq!(img.dimensions(), (1280, 720));
}

/// A render into a folder that holds a longer, earlier render removes the frames it did not
/// write, and says so; without `XDG_RUNTIME_DIR` (a cron job, a bare container) a successful
/// run prints nothing on stderr.
#[test]
fn stale_frames_are_removed_and_a_clean_environment_stays_quiet() {
    let out = std::env::temp_dir().join(format!("walker-shots-{}-stale", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    for stale in ["frame_00001.png", "frame_00007.png"] {
        std::fs::write(out.join(stale), b"old").unwrap();
    }
    std::fs::write(out.join("notes.txt"), b"keep").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .env_remove("XDG_RUNTIME_DIR")
        .args(["headless", "--frames", "2", "--size", "320x200", "--out"])
        .arg(&out)
        .output()
        .expect("walker runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.is_empty(), "stderr: {stderr}");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("removed 1 stale frames"), "{stdout}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["frame_00000.png", "frame_00001.png", "notes.txt"]);
    let _ = std::fs::remove_dir_all(&out);
}
