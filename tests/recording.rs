//! A run made in the window replays bit for bit from the command line: a scripted mouse drives
//! the window's own input systems (the pointer, mouse-button messages, the panel's calls) in
//! an app without a display, **save run** writes the scenario, and `walker simulate` replays
//! it: the same samples at every tick (compared as CSV text, whose floats round-trip), the
//! same outcome and fall at the same tick.
//!
//! (A test target of `walker-app`, like `screenshots.rs`, so that it can drive the viewer's
//! systems and spawn the real `walker` binary.)

use bevy::input::ButtonState;
use bevy::input::mouse::MouseButtonInput;
use bevy::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use walker_app::viewer::live::Live;
use walker_app::viewer::{Pointer, input_app};
use walker_sim::control::{Change, Event, Scenario};
use walker_sim::physics::{Outcome, Vec2 as V2};
use walker_sim::run::{CSV_HEADER, csv_row};

const FPS: f64 = 50.0;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("walker-recording-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One frame of the script: where the pointer is, and a button press or release.
fn frame(app: &mut App, pointer: Option<V2>, button: Option<ButtonState>) {
    app.world_mut().resource_mut::<Pointer>().world = pointer;
    if let Some(state) = button {
        app.world_mut().write_message(MouseButtonInput {
            button: MouseButton::Left,
            state,
            window: Entity::PLACEHOLDER,
        });
    }
    app.update();
}

/// The window's input systems on a ctpd walk that goes on as long as the test needs.
fn walking_app() -> App {
    let scenario = Scenario {
        controller: "ctpd".into(),
        steps: 100_000,
        ..Scenario::default()
    };
    input_app(Live::new(scenario).unwrap(), FPS)
}

fn live(app: &mut App) -> Mut<'_, Live> {
    app.world_mut().resource_mut::<Live>()
}

/// The window's session: walk, change the plant and the noise from the panel, grab the torso
/// and drag it by `pull` (m, relative to where it was grabbed) over half a second, let go, and
/// walk on to `seconds`. Returns the window's samples as CSV, its outcome, and the saved file.
fn record(name: &str, pull: V2, seconds: f64) -> (String, Outcome, PathBuf) {
    let mut app = walking_app();
    for _ in 0..10 {
        frame(&mut app, None, None);
    }
    {
        let mut l = live(&mut app);
        l.settings.torso_mass_scale = 1.2;
        l.settings.noise_percent = 5.0;
        l.apply_plant_settings();
    }
    for _ in 0..15 {
        frame(&mut app, None, None);
    }
    drag(&mut app, pull, 0.5);
    walk_to(&mut app, seconds);
    save(&mut app, name)
}

/// Presses on the torso (where it is shown: at a tick looked back at, the press branches the
/// run there, and **run** then goes on from it), drags it by `pull` (m, relative to where it
/// was grabbed) over `seconds` of frames, and lets go.
fn drag(app: &mut App, pull: V2, seconds: f64) {
    let s = live(app).skeleton();
    let grab = (s.hip + s.torso_top) / 2.0;
    frame(app, Some(grab), Some(ButtonState::Pressed));
    assert!(
        live(app).drag_anchor.is_some(),
        "the press at {grab:?} grabbed the torso (t = {} s, outcome {:?})",
        live(app).sim().time(),
        live(app).outcome()
    );
    if live(app).settings.paused {
        assert!(
            live(app).viewed().is_none(),
            "the press went back to the present"
        );
        live(app).set_paused(false);
    }
    let frames = (seconds * FPS) as usize;
    for k in 1..=frames {
        let at = grab + pull * (k as f64 / frames as f64);
        frame(app, Some(at), None);
    }
    frame(app, None, Some(ButtonState::Released));
    assert!(live(app).drag_anchor.is_none());
}

/// Frames until the run reaches `seconds` of simulated time (or ends).
fn walk_to(app: &mut App, seconds: f64) {
    while live(app).sim().time() < seconds && live(app).outcome().is_none() {
        frame(app, None, None);
    }
}

/// **save run**: the window's samples as CSV, its outcome, and the saved file.
fn save(app: &mut App, name: &str) -> (String, Outcome, PathBuf) {
    let mut l = live(app);
    let mut csv = String::from(CSV_HEADER);
    for s in &l.sim().trajectory.samples {
        csv_row(s, &mut csv);
    }
    let outcome = l.sim().outcome().unwrap_or(Outcome::Walked {
        steps: l.sim().step(),
    });
    let path = scratch(name).join("run.toml");
    l.save(&path).unwrap();
    (csv, outcome, path)
}

fn simulate(scenario: &PathBuf, csv: &PathBuf) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_walker"))
        .current_dir(repo())
        .args(["simulate", "--json", "--scenario"])
        .arg(scenario)
        .arg("--csv")
        .arg(csv)
        .output()
        .expect("walker runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("json report")
}

fn check_replay(name: &str, pull: V2, seconds: f64) -> Outcome {
    let (window_csv, outcome, path) = record(name, pull, seconds);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("[[event]]"), "{text}");
    let dragged = text.matches("push = [").count();
    assert!(
        dragged > 20,
        "one push event per tick of the drag: {dragged}"
    );
    replays_as_in_the_window(&window_csv, outcome, &path);
    outcome
}

/// `walker simulate` on the file the window saved replays the window's run: the same samples
/// at every tick (as CSV text), the same outcome.
fn replays_as_in_the_window(window_csv: &str, outcome: Outcome, path: &PathBuf) {
    let csv_path = path.with_file_name("replay.csv");
    let report = simulate(path, &csv_path);
    let replay_csv = std::fs::read_to_string(&csv_path).unwrap();
    let (w, r): (Vec<_>, Vec<_>) = (window_csv.lines().collect(), replay_csv.lines().collect());
    if let Some(i) = w.iter().zip(&r).position(|(a, b)| a != b) {
        panic!("tick {i} differs:\n window {}\n replay {}", w[i], r[i]);
    }
    assert_eq!(
        w.len(),
        r.len(),
        "the replay has as many ticks as the window's run"
    );
    match outcome {
        Outcome::Fell { step, time, reason } => {
            assert_eq!(report["outcome"], "fell");
            assert_eq!(report["fall"]["step"], step);
            assert_eq!(report["fall"]["time"].as_f64(), Some(time));
            assert_eq!(report["fall"]["reason"], reason.as_str());
        }
        Outcome::Walked { steps } => {
            assert_eq!(report["outcome"], "walked");
            assert_eq!(report["steps_completed"], steps);
        }
    }
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

/// A backward pull of the torso that the controller cannot take: the replay falls for the same
/// reason at the same tick, every tick before it equal.
#[test]
fn a_pull_that_fells_the_walker_replays_to_the_same_fall() {
    let outcome = check_replay("pull", V2::new(-0.6, -0.1), 6.0);
    assert!(matches!(outcome, Outcome::Fell { .. }), "{outcome:?}");
}

/// A short forward shove it recovers from: the replay walks the same steps to the saved time.
#[test]
fn a_recovered_shove_replays_step_for_step() {
    let outcome = check_replay("shove", V2::new(0.3, 0.0), 3.0);
    assert!(
        matches!(outcome, Outcome::Walked { steps } if steps >= 4),
        "{outcome:?}"
    );
}

/// The saved run's push events: time and force.
fn pushes(path: &Path) -> Vec<(f64, [f64; 2])> {
    let s = Scenario::load(path).unwrap();
    s.events
        .iter()
        .filter_map(|e| Some((e.t, e.push?)))
        .collect()
}

/// Issue #25, point 9, as a user of the window hits it: drag the torso forward, then back,
/// look back (pause, the timeline slider) to a tick between the two drags, grab the torso
/// there and drag it again, run on, **save run**. The saved run keeps the first drag, drops
/// the second and holds the third, and `walker simulate` replays the window's samples bit for
/// bit. (The third drag's first input panicked the window: the branch had no events.)
#[test]
fn drags_after_a_rewind_past_one_replay_bit_for_bit() {
    let mut app = walking_app();
    walk_to(&mut app, 0.2);
    drag(&mut app, V2::new(0.2, 0.0), 0.3);
    walk_to(&mut app, 1.2);
    let second = live(&mut app).sim().time();
    drag(&mut app, V2::new(-0.2, 0.0), 0.3); // pulls it over: the rewind undoes the fall
    walk_to(&mut app, 2.2);
    let back = 0.8;
    {
        let mut l = live(&mut app);
        l.set_paused(true);
        l.seek(back);
        assert!(l.viewed().is_some());
    }
    drag(&mut app, V2::new(0.15, 0.05), 0.3);
    walk_to(&mut app, 2.6);
    let (csv, outcome, path) = save(&mut app, "rewound-drags");
    assert_eq!(
        outcome,
        Outcome::Walked {
            steps: live(&mut app).sim().step()
        }
    );
    let pushed = pushes(&path);
    let before = pushed.iter().filter(|(t, _)| *t < back).count();
    assert!(before > 10, "the first drag is kept: {before} events");
    assert!(
        !pushed
            .iter()
            .any(|(t, f)| *t >= second && *t < back + 0.3 && f[0] < 0.0),
        "the second drag (backward) is gone"
    );
    let after = pushed.iter().filter(|(t, _)| *t >= back).count();
    assert!(after > 10, "the third drag is recorded: {after} events");
    replays_as_in_the_window(&csv, outcome, &path);
}

/// The same with the opened scenario's own events: a rewind past its push and mass change
/// keeps them in the saved run (they were gone from it), drops its later noise event with
/// the rest of the future, and the saved run replays bit for bit.
#[test]
fn a_scenarios_own_events_survive_a_rewind_in_the_window() {
    let scenario = Scenario {
        controller: "ctpd".into(),
        steps: 100_000,
        events: vec![
            Event::at(0.3, Change::Push(V2::new(30.0, 0.0))),
            Event::at(0.45, Change::Push(V2::zeros())),
            Event::at(0.6, Change::TorsoMassScale(1.15)),
            Event::at(1.4, Change::NoisePercent(3.0)),
        ],
        ..Scenario::default()
    };
    let mut app = input_app(Live::new(scenario).unwrap(), FPS);
    walk_to(&mut app, 2.0);
    let back = 1.0;
    {
        let mut l = live(&mut app);
        assert_eq!(l.settings.noise_percent, 3.0);
        l.set_paused(true);
        l.seek(back);
    }
    drag(&mut app, V2::new(0.1, 0.0), 0.3);
    walk_to(&mut app, 2.4);
    assert_eq!(
        live(&mut app).settings.noise_percent,
        0.0,
        "the noise event is gone"
    );
    let (csv, outcome, path) = save(&mut app, "rewound-events");
    let saved = Scenario::load(&path).unwrap();
    let own: Vec<_> = saved.events.iter().filter(|e| e.t < back).collect();
    assert_eq!(own.len(), 3, "{:?}", saved.events);
    assert_eq!(own[2].torso_mass_scale, Some(1.15));
    assert!(saved.events.iter().all(|e| e.noise_percent.is_none()));
    assert!(saved.events.iter().filter(|e| e.t > back).count() > 10);
    replays_as_in_the_window(&csv, outcome, &path);
}

/// The shipped scenario with every kind of event (push on and off, torso mass, noise, a
/// controller switch, a library speed change) runs twice to the same report, timing aside;
/// the push acts from the first tick at or after 0.25 s to the last before 0.45 s.
#[test]
fn every_kind_of_event_runs_and_reruns_to_the_same_bits() {
    let dir = scratch("events");
    let scenario = repo().join("assets/scenarios/events.toml");
    let mut reports = Vec::new();
    let mut csvs = Vec::new();
    for k in 0..2 {
        let csv = dir.join(format!("run{k}.csv"));
        let mut report = simulate(&scenario, &csv);
        report.as_object_mut().unwrap().remove("controller_tick_us");
        reports.push(report);
        csvs.push(std::fs::read_to_string(&csv).unwrap());
    }
    assert_eq!(reports[0], reports[1]);
    assert!(csvs[0] == csvs[1], "the samples differ between runs");
    assert_eq!(reports[0]["scenario"]["event"].as_array().unwrap().len(), 6);
    assert_eq!(reports[0]["outcome"], "walked");
    let pushed: Vec<f64> = csvs[0]
        .lines()
        .skip(1)
        .filter(|l| l.ends_with(",35,0,0,0")) // push_x, push_y, then the hip part
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        pushed.len() >= 199 && pushed.len() <= 201,
        "{}",
        pushed.len()
    );
    assert!(pushed[0] >= 0.25 && pushed[0] < 0.251, "{}", pushed[0]);
    assert!(*pushed.last().unwrap() < 0.45);
    // The library speed change (0.5 -> 0.7 m/s, one library step per transition) shows in the
    // last steps: faster than the same run without it.
    let text = std::fs::read_to_string(&scenario).unwrap();
    let without = dir.join("without-speed.toml");
    std::fs::write(
        &without,
        // Written elsewhere: its gait named from the repository, not from its own folder.
        text.replace("[[event]]\nt = 4.0\nspeed = 0.7\n", "")
            .replace(
                "\"../gaits/",
                &format!("\"{}/assets/gaits/", repo().display()),
            ),
    )
    .unwrap();
    let slower = simulate(&without, &dir.join("without.csv"));
    assert_eq!(slower["scenario"]["event"].as_array().unwrap().len(), 5);
    let mean_speed = |r: &serde_json::Value| {
        let steps = r["steps"].as_array().unwrap();
        steps[10..]
            .iter()
            .map(|s| s["speed_mps"].as_f64().unwrap())
            .sum::<f64>()
            / 4.0
    };
    let (with, without) = (mean_speed(&reports[0]), mean_speed(&slower));
    assert!(with > without + 0.05, "{with} vs {without} m/s");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The timeline's keys through the window's input systems: space pauses, ← steps one recorded
/// tick back, shift+← 10 ms, End returns to the present, space runs on.
#[test]
fn the_timeline_keys_pause_step_back_and_return() {
    use bevy::input::keyboard::{Key, KeyboardInput};
    let mut app = walking_app();
    for _ in 0..50 {
        frame(&mut app, None, None);
    }
    let key = |app: &mut App, code: KeyCode, state: ButtonState| {
        app.world_mut().write_message(KeyboardInput {
            key_code: code,
            logical_key: Key::Unidentified(bevy::input::keyboard::NativeKey::Unidentified),
            state,
            text: None,
            repeat: false,
            window: Entity::PLACEHOLDER,
        });
    };
    let tap = |app: &mut App, code: KeyCode| {
        key(app, code, ButtonState::Pressed);
        app.update();
        key(app, code, ButtonState::Released);
        app.update();
    };
    tap(&mut app, KeyCode::Space);
    assert!(live(&mut app).settings.paused);
    let now = live(&mut app).sim().time();
    let samples = live(&mut app).sim().trajectory.samples.clone();
    tap(&mut app, KeyCode::ArrowLeft);
    assert_eq!(live(&mut app).viewed(), samples.last());
    tap(&mut app, KeyCode::ArrowLeft);
    assert_eq!(live(&mut app).viewed(), samples.get(samples.len() - 2));
    key(&mut app, KeyCode::ShiftLeft, ButtonState::Pressed);
    tap(&mut app, KeyCode::ArrowLeft);
    key(&mut app, KeyCode::ShiftLeft, ButtonState::Released);
    let t = live(&mut app).view_time();
    assert!(
        (t - (samples[samples.len() - 2].t - 0.01)).abs() < 1.5e-3,
        "{t}"
    );
    tap(&mut app, KeyCode::Home);
    let oldest = live(&mut app).timeline().0;
    assert_eq!(live(&mut app).view_time(), oldest);
    tap(&mut app, KeyCode::End);
    assert!(live(&mut app).viewed().is_none());
    assert_eq!(
        live(&mut app).sim().time(),
        now,
        "looking back does not simulate"
    );
    tap(&mut app, KeyCode::Space);
    frame(&mut app, None, None);
    assert!(live(&mut app).sim().time() > now);
}

/// **record GIF**: the last two seconds rendered by a `walker headless` child from the
/// recording: 50 frames at 25 fps.
#[test]
fn record_gif_renders_the_last_seconds_from_the_recording() {
    let dir = scratch("clip");
    let mut app = walking_app();
    for _ in 0..150 {
        frame(&mut app, None, None);
    }
    let mut l = live(&mut app);
    l.walker_exe = Some(PathBuf::from(env!("CARGO_BIN_EXE_walker")));
    l.clip_path = dir.join("clip.gif");
    l.record_gif(2.0, (320, 180)).unwrap();
    assert!(l.record_gif(2.0, (320, 180)).is_err(), "one at a time");
    let start = std::time::Instant::now();
    while l.clip.is_some() && start.elapsed().as_secs() < 300 {
        std::thread::sleep(std::time::Duration::from_millis(100));
        l.poll_clip();
    }
    assert!(l.error.is_none(), "{:?}", l.error);
    assert!(
        l.notice.as_deref().unwrap().starts_with("wrote"),
        "{:?}",
        l.notice
    );
    let mut d = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(dir.join("clip.gif")).unwrap())
        .unwrap();
    let mut frames = 0;
    while d.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, 50);
    let _ = std::fs::remove_dir_all(&dir);
}
