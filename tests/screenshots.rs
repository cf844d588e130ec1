//! Screenshot regression: the goldens registered in `screenshots/goldens.toml` (by
//! `walker golden add`), each a scenario rendered at one simulation time, compared with
//! `screenshots/<name>.png`: the window headless (Mesa's CPU Vulkan driver), or the browser
//! page of `walker serve` in headless Chromium; and the animations.
//!
//! Tolerance: a pixel differs when any channel differs by more than 24/255; a frame matches
//! when at most 0.3 % of its pixels differ and the mean absolute channel difference is at
//! most 0.6/255. Frames were byte-identical across runs on this machine; the tolerance only
//! absorbs a different Mesa build's rasterisation of anti-aliased edges and text, while a
//! moved link (thousands of pixels) or a changed number in the panel fails.
//!
//! On a mismatch the new frame and an amplified difference image are written to
//! `screenshots/failures/` and named in the failure (every mismatch, not just the first).
//! Regenerate the goldens with
//! `UPDATE_SCREENSHOTS=1 cargo test --release -p walker-app --test screenshots`.
//!
//! (This file lives in `tests/` with the other cross-crate tests but is a test target of
//! `walker-app`, so that it can spawn the real `walker` binary: one process per render.)

use std::path::PathBuf;
use std::process::Command;
use walker_app::goldens::{Golden, Registry};

const FPS: u32 = 30;
const PIXEL_THRESHOLD: u8 = 24;
const MAX_DIFFERING: f64 = 0.003;
const MAX_MEAN: f64 = 0.6;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Renders `scenario` headless and returns the frame at simulation time `frame / FPS`.
fn render(scenario: &str, frame: u32, extra: &[&str]) -> image::RgbImage {
    let scenario_path = repo().join(format!("assets/scenarios/{scenario}.toml"));
    let scenario_path = scenario_path.to_str().expect("a UTF-8 repository path");
    render_run(scenario, &["--scenario", scenario_path], frame, extra)
}

/// Renders the run `run` names (`--scenario FILE`, `--robot feet7`, ...) headless and
/// returns the frame at simulation time `frame / FPS`; `tag` names its temporary folder.
fn render_run(tag: &str, run: &[&str], frame: u32, extra: &[&str]) -> image::RgbImage {
    let out =
        std::env::temp_dir().join(format!("walker-shots-{}-{tag}-{frame}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .arg("headless")
        .args(run)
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
        "walker headless {tag} failed: {}",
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

/// Renders one registered golden's frame, as its registry entry says, through the binary
/// (`walker golden render`: the window headless, or the page in headless Chromium).
fn render_golden(g: &Golden) -> image::RgbImage {
    let path = std::env::temp_dir().join(format!(
        "walker-golden-{}-{}.png",
        std::process::id(),
        g.name
    ));
    let run = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(["golden", "render", &g.name, "--out"])
        .arg(&path)
        .output()
        .expect("walker runs");
    assert!(
        run.status.success(),
        "walker golden render {} failed: {}",
        g.name,
        String::from_utf8_lossy(&run.stderr)
    );
    let img = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let _ = std::fs::remove_file(&path);
    img
}

/// Compares a render with its golden; on a mismatch writes the new frame and the difference
/// and returns why.
fn compare(g: &Golden, got: &image::RgbImage) -> Result<(), String> {
    let golden_path = repo().join(format!("screenshots/{}.png", g.name));
    if std::env::var_os("UPDATE_SCREENSHOTS").is_some() {
        got.save(&golden_path).expect("write golden");
        return Ok(());
    }
    let failures = repo().join("screenshots/failures");
    let fail = |why: String, diff_image: Option<&image::RgbImage>| -> String {
        std::fs::create_dir_all(&failures).expect("failures dir");
        let new = failures.join(format!("{}.new.png", g.name));
        got.save(&new).expect("write new frame");
        let mut names = new.display().to_string();
        if let Some(d) = diff_image {
            let p = failures.join(format!("{}.diff.png", g.name));
            d.save(&p).expect("write diff");
            names = format!("{names} and {}", p.display());
        }
        format!(
            "screenshot `{}` ({} at t = {} s): {why}; wrote {names}",
            g.name,
            g.scenario.display(),
            g.at
        )
    };
    let golden = match image::open(&golden_path) {
        Ok(i) => i.to_rgb8(),
        Err(e) => {
            return Err(fail(
                format!("no golden {} ({e})", golden_path.display()),
                None,
            ));
        }
    };
    if golden.dimensions() != got.dimensions() {
        return Err(fail(
            format!(
                "size {:?} vs golden {:?}",
                got.dimensions(),
                golden.dimensions()
            ),
            None,
        ));
    }
    let d = diff(got, &golden);
    if d.differing > MAX_DIFFERING || d.mean > MAX_MEAN {
        return Err(fail(
            format!(
                "{:.3} % of pixels differ (max {:.1} %), mean difference {:.3} (max {MAX_MEAN})",
                d.differing * 100.0,
                MAX_DIFFERING * 100.0,
                d.mean
            ),
            Some(&d.image),
        ));
    }
    Ok(())
}

/// Every golden of `screenshots/goldens.toml` (`walker golden add` appends to it) rendered
/// and compared, two at a time; every mismatch is reported.
#[test]
fn every_registered_golden_matches_its_render() {
    let registry = Registry::load(&repo()).expect("screenshots/goldens.toml");
    assert!(registry.golden.len() >= 8, "{registry:?}");
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(g) = registry.golden.get(i) else {
                        break;
                    };
                    if let Err(e) = compare(g, &render_golden(g)) {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `--gif` and `--apng`: valid files with the requested frame count and a frame delay of
/// 1/fps (4 cs at 25 fps), and the GIF's last frame, composited, matches the PNG frame within
/// the goldens' tolerance (no visible banding: 255 colours per frame, spent on what changed).
#[test]
fn animations_have_their_frames_and_delays_and_match_the_png_frames() {
    let dir = std::env::temp_dir().join(format!("walker-anim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let frames = 30u32;
    let run = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args([
            "headless",
            "--scenario",
            "assets/scenarios/push-40.toml",
            "--fps",
            "25",
        ])
        .args([
            "--frames",
            &frames.to_string(),
            "--size",
            "640x360",
            "--every",
            "1",
        ])
        .arg("--out")
        .arg(dir.join("png"))
        .arg("--gif")
        .arg(dir.join("a.gif"))
        .arg("--apng")
        .arg(dir.join("a.png"))
        .output()
        .expect("walker runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        stdout.contains("wrote GIF") && stdout.contains("encoded"),
        "{stdout}"
    );
    // GIF: frames, delays, and the picture.
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options
        .read_info(std::fs::File::open(dir.join("a.gif")).unwrap())
        .unwrap();
    let (w, h) = (d.width() as u32, d.height() as u32);
    assert_eq!((w, h), (640, 360));
    let mut canvas = image::RgbImage::new(w, h);
    let mut count = 0;
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(f.delay, 4, "frame {count}: delay {} cs", f.delay);
        for y in 0..f.height as u32 {
            for x in 0..f.width as u32 {
                let s = ((y * f.width as u32 + x) * 4) as usize;
                if f.buffer[s + 3] != 0 {
                    let p = image::Rgb([f.buffer[s], f.buffer[s + 1], f.buffer[s + 2]]);
                    canvas.put_pixel(x + f.left as u32, y + f.top as u32, p);
                }
            }
        }
        count += 1;
    }
    assert_eq!(count, frames);
    let last = image::open(dir.join(format!("png/frame_{:05}.png", frames - 1)))
        .unwrap()
        .to_rgb8();
    let diff = diff(&canvas, &last);
    assert!(
        diff.differing <= MAX_DIFFERING && diff.mean <= MAX_MEAN,
        "GIF vs PNG: {:.3} % differ, mean {:.3}",
        diff.differing * 100.0,
        diff.mean
    );
    // APNG: the animation control chunk and each frame's delay.
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(dir.join("a.png")).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let actl = reader.info().animation_control.expect("an APNG");
    assert_eq!(actl.num_frames, frames);
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let mut seen = 0;
    while reader.next_frame(&mut buf).is_ok() {
        let fc = reader.info().frame_control.expect("fcTL");
        assert_eq!((fc.delay_num, fc.delay_den), (1, 25));
        seen += 1;
    }
    assert_eq!(seen, frames);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Same scenario, same frame, same bytes (simulation time drives everything).
#[test]
fn headless_frames_are_deterministic() {
    let a = render("noise-30", 12, &[]);
    let b = render("noise-30", 12, &[]);
    assert!(a == b, "two renders of the same frame differ");
}

/// The pixels of the scene (left of the control panel, above the plots) within 3/255 of
/// `rgb` in every channel.
fn scene_pixels_of(img: &image::RgbImage, rgb: [u8; 3]) -> usize {
    img.enumerate_pixels()
        .filter(|(x, y, p)| {
            *x < 1280 - 330 && *y < 720 - 270 && (0..3).all(|c| p[c].abs_diff(rgb[c]) <= 3)
        })
        .count()
}

/// A walker with feet (book ch. 10) renders headless: the same frame twice is the same bytes,
/// and the scene shows both legs in their colours (red, blue), the centre of pressure's
/// marker and the support interval in its phase's colour (flat or rolling).
#[test]
fn a_walker_with_feet_renders_deterministically_with_its_markers() {
    use walker_sim::picture::palette;
    let rgb = |c: palette::Rgba| {
        let [r, g, b, _] = c.to_u8();
        [r, g, b]
    };
    for (robot, frame) in [("feet7", 12), ("rabbit-feet", 20)] {
        let a = render_run(robot, &["--robot", robot], frame, &[]);
        let b = render_run(robot, &["--robot", robot], frame, &[]);
        assert!(a == b, "{robot}: two renders of the same frame differ");
        for (what, colour, least) in [
            ("leg 1", palette::LEG1, 1000),
            ("leg 2", palette::LEG2, 1000),
            ("the centre of pressure", palette::COP, 40),
        ] {
            let n = scene_pixels_of(&a, rgb(colour));
            assert!(
                n >= least,
                "{robot}: {what} shows on {n} pixels (< {least})"
            );
        }
        let support = scene_pixels_of(&a, rgb(palette::SUPPORT_FLAT))
            + scene_pixels_of(&a, rgb(palette::SUPPORT_ROLL));
        assert!(
            support >= 100,
            "{robot}: the support interval shows on {support} pixels"
        );
    }
}

/// A walker with feet that falls (the unstable flat-footed gait of book §10.8, within
/// seven steps) renders the fall and its banner, without NaN or a panic.
#[test]
fn a_walker_with_feet_renders_its_fall() {
    let gait = "assets/gaits/feet7-flat-unstable-0.8.json";
    let run = [
        "--robot", "feet7", "--gait", gait, "--steps", "30", "--from", "6.4",
    ];
    let img = render_run("feet7-fall", &run, 6, &[]);
    assert_eq!(img.dimensions(), (1280, 720));
    use walker_sim::picture::palette;
    let [r, g, b, _] = palette::LEG1.to_u8();
    assert!(
        scene_pixels_of(&img, [r, g, b]) > 1000,
        "the fallen walker is drawn"
    );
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

/// The live processes of process group `pgid` (from /proc; zombies are not running).
fn group(pgid: u32) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            // `pid (comm) state ppid pgrp ...`: the fields after the command's parenthesis.
            std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .ok()
                .and_then(|s| {
                    let mut rest = s[s.rfind(')')? + 2..].split(' ');
                    let state = rest.next()?;
                    let pgrp = rest.nth(1)?.parse::<u32>().ok()?;
                    Some(state != "Z" && pgrp == pgid)
                })
                == Some(true)
        })
        .collect()
}

/// A page golden's browser dies with the render: `walker golden render` killed mid-render
/// (as a cancelled CI job kills it) leaves no chromedriver or Chromium behind. The browser
/// runs in a process group of its own under a watchdog that names the render's pid.
#[test]
fn a_killed_page_render_leaves_no_browser_behind() {
    let out = std::env::temp_dir().join(format!("walker-killed-{}.png", std::process::id()));
    let mut render = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .args(["golden", "render", "page-pull-fall", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("walker runs");
    let needle = format!("kill -0 {} ", render.id());
    // The watchdog, and Chromium started under it.
    let start = std::time::Instant::now();
    let pgid = loop {
        let watchdog = std::fs::read_dir("/proc").unwrap().find_map(|e| {
            let pid: u32 = e.ok()?.file_name().to_str()?.parse().ok()?;
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            String::from_utf8_lossy(&cmd)
                .contains(&needle)
                .then_some(pid)
        });
        if let Some(pid) = watchdog
            && group(pid).len() >= 3
        {
            break pid;
        }
        assert!(
            start.elapsed() < std::time::Duration::from_secs(60),
            "no browser started"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    render.kill().unwrap();
    render.wait().unwrap();
    let start = std::time::Instant::now();
    while !group(pgid).is_empty() {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(10),
            "still running 10 s after the render was killed: {:?}",
            group(pgid)
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let _ = std::fs::remove_file(&out);
}
