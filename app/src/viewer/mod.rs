//! The window and the headless renderer: one Bevy app, two ways to run it. Simulation time
//! is the only clock the picture depends on: the window advances it by wall-clock time
//! (times the speed setting), the headless renderer by exactly 1/fps per frame.

pub mod body;
pub mod feet;
mod headless;
mod input;
pub mod lesson;
pub mod live;
mod palette;
mod panel;
mod plot;
mod resources;
pub mod scene;
mod stability;
pub mod teach;
pub mod twin;

use anyhow::{Context, Result, bail};
use bevy::app::ScheduleRunnerPlugin;
use bevy::log::LogPlugin;
use bevy::prelude::*;
use bevy::render::RenderPlugin;
use bevy::time::TimeUpdateStrategy;
use bevy::window::{ExitCondition, PrimaryWindow, WindowResolution};
use bevy::winit::WinitPlugin;
use bevy_egui::{
    EguiGlobalSettings, EguiInput, EguiPlugin, EguiPreUpdateSet, EguiPrimaryContextPass,
};
use body::Shown;
pub use input::Pointer;
use live::Live;
pub use resources::Headless;
use resources::{FrameClock, GaitFiles, Layout};
use std::path::{Path, PathBuf};
use std::time::Duration;
pub use teach::Overlays;
use walker_sim::control::Scenario;
use walker_sim::library::GaitLibrary;

/// Width of the right-hand control panel and height of the bottom plot panel (logical px).
const SIDE_PANEL: f32 = 330.0;
const BOTTOM_PANEL: f32 = 270.0;

/// RABBIT's resources: the run, the teaching views, the lesson, the gait files.
fn insert_rabbit(
    app: &mut App,
    live: Live,
    layout: Layout,
    overlays: Overlays,
    lesson: Option<lesson::Lesson>,
) {
    app.insert_resource(live)
        .insert_resource(overlays)
        .insert_resource(lesson::ActiveLesson(lesson))
        .insert_resource(lesson::LessonFiles(lesson::scan(Path::new(lesson::DIR))))
        .insert_resource(layout)
        // The folder the session reads its library from too (speed events, the library layer).
        .insert_resource(GaitFiles(GaitLibrary::scan(
            &walker_sim::library::default_dir(),
        )))
        .init_resource::<stability::Stability>()
        .init_resource::<FrameClock>();
}

fn add_common(app: &mut App) {
    add_egui(app);
    app.add_plugins(scene::ScenePlugin)
        .add_systems(EguiPrimaryContextPass, panel::panels);
}

/// egui on the scene's second camera (scene.rs), whichever walker is shown.
fn add_egui(app: &mut App) {
    app.insert_resource(EguiGlobalSettings {
        auto_create_primary_context: false,
        ..default()
    })
    .add_plugins(EguiPlugin::default());
}

/// The picture's size and the panels', at `width`x`height`.
fn layout(width: f32, height: f32) -> Layout {
    Layout {
        width,
        height,
        side_panel: SIDE_PANEL,
        bottom_panel: BOTTOM_PANEL,
    }
}

fn quiet_log() -> LogPlugin {
    LogPlugin {
        level: bevy::log::Level::WARN,
        filter: "wgpu=error,naga=error,bevy_egui=error,bevy_render=error,winit=error".into(),
        ..default()
    }
}

/// The window's input systems and its clock, without a display or a renderer: a script moves
/// the [`Pointer`] and sends mouse and key messages, and every frame advances the simulation
/// by `1 / fps` (tests drive the window's own inputs so).
pub fn input_app(live: Live, fps: f64) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::input::InputPlugin))
        .insert_resource(live);
    input::add_input_systems(&mut app);
    app.add_systems(Last, move |mut live: ResMut<Live>| live.advance(1.0 / fps));
    app
}

/// Frame and simulation-time counts of a window session.
#[derive(Debug, Clone, Default)]
pub struct WindowStats {
    pub frames: u64,
    pub wall_s: f64,
    pub simulated_s: f64,
    /// What `--record` did when the window closed: the panel's notice, or the error.
    pub record: Option<std::result::Result<String, String>>,
    /// The robot picked in the panel, which closed the window to open on it.
    pub switch_robot: Option<String>,
}

/// Closes the window once a robot has been picked, and says which.
fn switch_robot(
    choice: Res<resources::RobotChoice>,
    run: Res<WindowRun>,
    mut exit: MessageWriter<AppExit>,
) {
    if let Some(name) = choice.picked.as_ref().filter(|n| **n != choice.current) {
        run.stats.lock().expect("stats lock").switch_robot = Some(name.clone());
        exit.write(AppExit::Success);
    }
}

#[derive(Resource)]
struct WindowRun {
    /// Wall clock and simulation time at the first frame (window creation and shader
    /// compilation come before it).
    started: Option<std::time::Instant>,
    exit_after: Option<f64>,
    stats: std::sync::Arc<std::sync::Mutex<WindowStats>>,
    sim_start: Option<f64>,
}

/// With `--record`, the run is saved when the window closes.
#[derive(Resource)]
struct SaveAtExit(bool);

/// (Systems run on worker threads while the command line holds stdout and stderr: the result
/// goes back through the stats, never straight to a stream.)
fn save_on_exit(
    mut exits: MessageReader<AppExit>,
    save: Res<SaveAtExit>,
    run: Res<WindowRun>,
    mut live: ResMut<Live>,
) {
    if exits.read().next().is_some() && save.0 {
        let path = live.record_path.clone();
        let result = live
            .save(&path)
            .map(|()| live.notice.clone().unwrap_or_default())
            .map_err(|e| format!("{e:#}"));
        run.stats.lock().expect("stats lock").record = Some(result);
    }
}

fn count_window_frames<L: Shown>(
    mut run: ResMut<WindowRun>,
    live: Res<L>,
    mut exit: MessageWriter<AppExit>,
) {
    let wall = run
        .started
        .get_or_insert_with(std::time::Instant::now)
        .elapsed()
        .as_secs_f64();
    let t = live.time();
    let start = *run.sim_start.get_or_insert(t);
    {
        let mut s = run.stats.lock().expect("stats lock");
        s.frames += 1;
        s.wall_s = wall;
        s.simulated_s = t - start;
    }
    if run.exit_after.is_some_and(|limit| wall >= limit) {
        exit.write(AppExit::Success);
    }
}

/// Opens the window (1280x720) on `scenario`; with `exit_after` it closes itself after that
/// many seconds (for measurements and smoke tests). Returns frame and time counts.
pub fn run_window(
    scenario: Scenario,
    exit_after: Option<f64>,
    twin: bool,
    record: Option<PathBuf>,
    overlays: Overlays,
    lesson: Option<lesson::Lesson>,
) -> Result<WindowStats> {
    // Bad inputs first, then the display.
    live::check_ranges(&scenario)?;
    if let Some(path) = &record {
        walker_sim::files::check_writable("--record", path)?;
    }
    let mut live = Live::new(scenario)?;
    live.set_twin(twin);
    if let Some(path) = &record {
        live.record_path = path.clone();
    }
    let save_at_exit = SaveAtExit(record.is_some());
    let robot = live.robot_name();
    open_window(
        "walker — RABBIT, underactuated planar walking",
        &robot,
        exit_after,
        move |app| insert_rabbit(app, live, layout(1280.0, 720.0), overlays, lesson),
        move |app| {
            add_common(app);
            app.insert_resource(save_at_exit)
                .add_systems(
                    Update,
                    input::read_pointer.before(input::drag_torso::<Live>),
                )
                .add_systems(
                    Last,
                    (
                        advance_by_wall_clock,
                        count_window_frames::<Live>,
                        save_on_exit,
                    )
                        .chain(),
                );
            input::add_input_systems(app);
        },
    )
}

/// Opens the window (1280x720) titled `title`: `resources` inserts the walker's resources
/// (before the engine's plugins), `systems` its plugins and systems, which must count the
/// frames with [`count_window_frames`] after advancing the clock. Returns frame and time
/// counts.
fn open_window(
    title: &str,
    robot: &str,
    exit_after: Option<f64>,
    resources: impl FnOnce(&mut App),
    systems: impl FnOnce(&mut App),
) -> Result<WindowStats> {
    // winit panics without a display server; say so instead.
    if cfg!(target_os = "linux") && !has_display() {
        bail!(
            "no display to open the window on (DISPLAY is not set); run it under X11 or Xvfb, \
             or use `walker headless` to render frames or `walker simulate` for numbers"
        );
    }
    let stats = std::sync::Arc::new(std::sync::Mutex::new(WindowStats::default()));
    let shared = stats.clone();
    let title = title.to_string();
    let choice = resources::RobotChoice {
        names: walker_sim::feet::runnable_robots(),
        current: robot.to_string(),
        picked: None,
    };
    let result = guarded(move || {
        let mut app = App::new();
        resources(&mut app);
        app.add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        title,
                        resolution: WindowResolution::new(1280, 720),
                        ..default()
                    }),
                    ..default()
                })
                .set(quiet_log()),
        );
        app.insert_resource(WindowRun {
            started: None,
            exit_after,
            stats: shared,
            sim_start: None,
        })
        .insert_resource(choice)
        .add_systems(PreUpdate, window_layout)
        .add_systems(Last, switch_robot);
        systems(&mut app);
        app.run()
    })?;
    let stats = stats.lock().expect("stats lock").clone();
    match result {
        AppExit::Success => Ok(stats),
        AppExit::Error(code) => bail!("the window closed with error code {code}"),
    }
}

/// Opens the window on a walker with feet (book ch. 10).
pub fn run_feet_window(
    live: feet::FeetLive,
    overlays: Overlays,
    exit_after: Option<f64>,
) -> Result<WindowStats> {
    let title = format!("walker — {}, walking with feet", live.model.name);
    let robot = live.robot_name();
    open_window(
        &title,
        &robot,
        exit_after,
        move |app| {
            app.insert_resource(live)
                .insert_resource(overlays)
                .insert_resource(layout(1280.0, 720.0))
                .init_resource::<FrameClock>();
        },
        |app| {
            add_egui(app);
            app.add_plugins(feet::FeetPlugin)
                .init_resource::<Pointer>()
                .add_systems(
                    Update,
                    (
                        input::read_pointer,
                        input::drag_torso::<feet::FeetLive>,
                        feet::pause_key,
                    )
                        .chain(),
                )
                .add_systems(
                    Last,
                    (
                        advance_by_wall_clock_plain::<feet::FeetLive>,
                        count_window_frames::<feet::FeetLive>,
                    )
                        .chain(),
                );
        },
    )
}

/// Renders `scenario` off-screen to numbered PNGs and animations.
/// Every input is checked before anything is created; after the render, frames of an earlier,
/// longer render in the same folder are removed (the folder then holds this render only).
pub fn run_headless(scenario: Scenario, opts: Headless) -> Result<headless::Report> {
    opts.validate()?;
    live::check_ranges(&scenario)?;
    let mut live = Live::new(scenario)?;
    check_outputs(&opts)?;
    // Frame 0 shows `--from`; the twin walks along from the start.
    live.set_twin(opts.twin);
    live.run_for(opts.from);
    let (overlays, lesson) = (opts.overlays, opts.lesson.clone());
    let size = (opts.width as f32, opts.height as f32);
    render_headless::<Live>(
        opts,
        move |app| insert_rabbit(app, live, layout(size.0, size.1), overlays, lesson),
        add_common,
    )
}

/// Renders a walker with feet off-screen, as [`run_headless`] does RABBIT.
pub fn run_feet_headless(mut live: feet::FeetLive, opts: Headless) -> Result<headless::Report> {
    opts.validate()?;
    check_outputs(&opts)?;
    teach::feet::check(&opts.overlays)?;
    live.run_for(opts.from);
    let size = (opts.width as f32, opts.height as f32);
    let overlays = opts.overlays;
    render_headless::<feet::FeetLive>(
        opts,
        move |app| {
            app.insert_resource(live)
                .insert_resource(overlays)
                .insert_resource(layout(size.0, size.1))
                .init_resource::<FrameClock>();
        },
        |app| {
            add_egui(app);
            app.add_plugins(feet::FeetPlugin);
        },
    )
}

/// The animations' and the frames' places can be written (before anything is simulated).
fn check_outputs(opts: &Headless) -> Result<()> {
    for (what, path) in [("--gif", &opts.gif), ("--apng", &opts.apng)] {
        if let Some(p) = path {
            walker_sim::files::check_writable(what, p)?;
        }
    }
    if let Some(out) = &opts.out {
        if out.exists() && !out.is_dir() {
            bail!("--out {}: is not a directory", out.display());
        }
        walker_sim::files::check_writable("--out", &out.join("frame_00000.png"))?;
    }
    Ok(())
}

/// The headless app of a walker `L`: `resources` inserts its resources (before the
/// engine's plugins), `systems` its plugins and systems (after the capture's); every frame
/// advances `L` by 1/fps.
fn render_headless<L: Shown>(
    opts: Headless,
    resources: impl FnOnce(&mut App),
    systems: impl FnOnce(&mut App),
) -> Result<headless::Report> {
    if let Some(out) = &opts.out {
        std::fs::create_dir_all(out)
            .with_context(|| format!("--out {}: cannot create the directory", out.display()))?;
    }
    let out_dir = opts.out.clone();
    let (exit, report) = guarded(move || {
        let mut app = App::new();
        resources(&mut app);
        app.add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: None,
                    exit_condition: ExitCondition::DontExit,
                    ..default()
                })
                .set(RenderPlugin {
                    synchronous_pipeline_compilation: true,
                    ..default()
                })
                .set(quiet_log())
                .disable::<WinitPlugin>(),
        )
        .add_plugins(ScheduleRunnerPlugin::run_loop(Duration::ZERO))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / opts.fps,
        )))
        .add_systems(
            PreUpdate,
            deterministic_egui_time
                .after(EguiPreUpdateSet::ProcessInput)
                .before(EguiPreUpdateSet::BeginPass),
        )
        .add_systems(Last, advance_by_frame::<L>);
        let report = headless::install(&mut app, opts);
        systems(&mut app);
        (app.run(), report)
    })?;
    match exit {
        AppExit::Success => {
            let mut report = report.take();
            if let Some(e) = report.error.take() {
                bail!("headless rendering failed: {e}");
            }
            if let Some(dir) = &out_dir {
                report.removed_stale = remove_stale_frames(dir, &report.written)?;
            }
            Ok(report)
        }
        AppExit::Error(_) => bail!(
            "headless rendering failed: {}",
            report.take().error.unwrap_or_default()
        ),
    }
}

/// The bench's rows for animations: a 10 s run (2 s with `quick`) rendered headless at
/// 1280x720 and 25 fps, then its frames encoded as GIF and APNG, each on its own (so neither
/// slows the other on a small machine). Seconds per frame: the render's mean, the encoders'
/// median.
pub fn bench_animation(quick: bool) -> Result<Vec<walker_sim::bench::BenchRow>> {
    use walker_sim::animation::{Animation, Format};
    use walker_sim::bench::BenchRow;
    let seconds = if quick { 2.0 } else { 10.0 };
    let (fps, frames) = (25.0, (seconds * 25.0) as u32);
    let dir = std::env::temp_dir().join(format!("walker-bench-frames-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = Scenario {
        controller: "mpc".into(),
        steps: 100_000,
        ..Scenario::default()
    };
    let report = run_headless(
        scenario,
        Headless {
            frames,
            fps,
            width: 1280,
            height: 720,
            out: Some(dir.clone()),
            gif: None,
            apng: None,
            from: 0.0,
            every: 1,
            twin: false,
            progress: false,
            overlays: Overlays::default(),
            lesson: None,
        },
    )?;
    let rgba: Vec<Vec<u8>> = report
        .written
        .iter()
        .map(|p| Ok(image::open(p)?.to_rgba8().into_raw()))
        .collect::<Result<_>>()?;
    let render = 1.0 / report.fps.max(1e-9);
    let mut rows = vec![BenchRow {
        name: format!("headless render 1280x720, {frames} frames of mpc (lavapipe)"),
        seconds: render,
        note: "per frame, after the warm-up".into(),
    }];
    for format in [Format::Gif, Format::Apng] {
        let path = dir.join("bench.anim");
        let mut a = Animation::create("bench", &path, format, (1280, 720), fps, frames)?;
        let mut times = Vec::new();
        for f in &rgba {
            let t = std::time::Instant::now();
            a.push(f).map_err(anyhow::Error::msg)?;
            times.push(t.elapsed().as_secs_f64());
        }
        a.finish()?;
        let size = std::fs::metadata(&path).map_or(0, |m| m.len());
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        rows.push(BenchRow {
            name: format!("{} encode 1280x720 frame (same frames)", format.name()),
            seconds: median,
            note: format!(
                "{:.1}x faster than the render; {:.1} MB for {seconds} s",
                render / median.max(1e-12),
                size as f64 / 1e6
            ),
        });
    }
    // Every teaching view on (in a child process: one renderer per process).
    let teach_dir = dir.join("teach").display().to_string();
    let frames_arg = frames.to_string();
    let args = [
        "headless",
        "--overlay",
        "all",
        "--controller",
        "mpc",
        "--fps",
        "25",
    ];
    let more = [
        "--frames",
        &frames_arg,
        "--size",
        "1280x720",
        "--out",
        &teach_dir,
    ];
    if let Some(fps) = child_frame_rate(&[&args[..], &more[..]].concat()) {
        rows.push(BenchRow {
            name: "headless render 1280x720 with every teaching view".into(),
            seconds: 1.0 / fps,
            note: format!(
                "{fps:.1} frames/s with PNG writing; {:.2}x the time of the render without them",
                (1.0 / fps) / render
            ),
        });
    }
    // The window itself, when there is a display (Xvfb will do): with and without the views.
    if has_display() {
        let exit_after = if quick { "4" } else { "10" };
        for (views, args) in [
            ("every teaching view", &["--overlay", "all"][..]),
            ("no teaching view", &[][..]),
        ] {
            let window = [&["window", "--exit-after", exit_after][..], args].concat();
            if let Some(fps) = child_frame_rate(&window) {
                rows.push(BenchRow {
                    name: format!("window 1280x720, thesis gait, {views}"),
                    seconds: 1.0 / fps,
                    note: format!("{fps:.1} frames/s (target with every view: >= 30)"),
                });
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(rows)
}

/// The frames per second a child `walker ARGS` prints first ("rendered N frames/s",
/// "(N frames/s)"); `None` if it failed.
fn child_frame_rate(args: &[&str]) -> Option<f64> {
    let out = std::process::Command::new(std::env::current_exe().ok()?)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    let text = String::from_utf8_lossy(&out.stdout);
    let (before, _) = text.split_once(" frames/s")?;
    let number = before.rsplit([' ', '(']).next()?;
    number.parse().ok()
}

/// Whether a window can open here (X11 or Wayland).
fn has_display() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
}

/// Removes the `frame_NNNNN.png` files in `dir` that this render did not write.
fn remove_stale_frames(dir: &Path, written: &[PathBuf]) -> Result<usize> {
    let mut removed = 0;
    for entry in std::fs::read_dir(dir).with_context(|| format!("--out {}", dir.display()))? {
        let path = entry?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        let is_frame = name.as_deref().is_some_and(|n| {
            n.len() == "frame_00000.png".len()
                && n.starts_with("frame_")
                && n.ends_with(".png")
                && n[6..11].bytes().all(|b| b.is_ascii_digit())
        });
        if is_frame && !written.contains(&path) {
            std::fs::remove_file(&path)
                .with_context(|| format!("--out: cannot remove the stale {}", path.display()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Runs a Bevy app, turning a panic inside the engine (no GPU or Vulkan driver, a display
/// that went away) into a one-line error instead of a backtrace.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T> {
    let message = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let sink = message.clone();
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let text = info
            .payload()
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown panic".into());
        *sink.lock().expect("panic message lock") = text;
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(previous);
    result.map_err(|_| {
        let m = message
            .lock()
            .expect("panic message lock")
            .replace('\n', " ");
        if m.contains("event loop") || m.contains("XOpenDisplay") || m.contains("NoWaylandLib") {
            // winit could not reach the display server; its message carries a source path.
            let display = std::env::var("DISPLAY").unwrap_or_default();
            anyhow::anyhow!(
                "cannot open the display `{display}` (DISPLAY): no X server answers there; run \
                 the window under X11 or Xvfb, or use `walker headless`"
            )
        } else {
            anyhow::anyhow!(
                "the renderer stopped: {m} (headless rendering needs a Vulkan driver: apt-get \
                 install mesa-vulkan-drivers libvulkan1)"
            )
        }
    })
}

/// bevy_egui feeds egui wall-clock time; headless frames must not see it. egui's clock runs
/// 0.1 s per warm-up frame (at least 30 of them), then 1/fps per frame, so a banner shown from
/// frame 0 (`--from`) has finished fading in by the first capture.
fn deterministic_egui_time(
    mut time: Local<f64>,
    clock: Res<FrameClock>,
    h: Res<Headless>,
    mut inputs: Query<&mut EguiInput>,
) {
    let dt = if clock.hold { 0.1 } else { 1.0 / h.fps };
    *time += dt;
    for mut input in &mut inputs {
        input.0.time = Some(*time);
        input.0.predicted_dt = dt as f32;
    }
}

fn window_layout(mut layout: ResMut<Layout>, window: Single<&Window, With<PrimaryWindow>>) {
    layout.width = window.width();
    layout.height = window.height();
}

/// The window's clock: wall-clock time, slowed while the `impact` view shows an impact (with
/// its slow motion on). The headless clock is never slowed (frame i shows time i / fps).
fn advance_by_wall_clock(time: Res<Time<Real>>, overlays: Res<Overlays>, mut live: ResMut<Live>) {
    let slow = overlays.impact && overlays.slow_impacts && teach::shown_impact(&live).is_some();
    let factor = if slow { teach::IMPACT_SLOW } else { 1.0 };
    live.advance(time.delta_secs_f64() * factor);
}

/// A walker's window clock without slow motion: wall-clock time.
fn advance_by_wall_clock_plain<L: Shown>(time: Res<Time<Real>>, mut live: ResMut<L>) {
    live.advance(time.delta_secs_f64());
}

/// At the end of frame i (which showed simulation time i / fps), advance by 1 / fps.
fn advance_by_frame<L: Shown>(
    mut clock: ResMut<FrameClock>,
    h: Res<Headless>,
    mut live: ResMut<L>,
) {
    if clock.hold {
        return;
    }
    clock.frames += 1;
    live.advance(1.0 / h.fps);
}
