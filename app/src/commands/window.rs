//! `walker window` (the default) and `walker headless`: the Bevy front end.

use crate::args::{RunArgs, parse_dims};
use crate::viewer;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use walker_sim::control::Scenario;

#[derive(Args, Debug, Default)]
pub struct WindowArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Close after this many seconds (> 0) and print frames/s and simulated/real time.
    #[arg(long, allow_hyphen_values = true)]
    pub exit_after: Option<f64>,
    /// Show the rapier2d twin as a ghost beside the analytic walker.
    #[arg(long)]
    pub twin: bool,
    /// Write the run as a scenario that replays it bit for bit, when the window closes (and
    /// on **save run**; without this flag that writes walker-run.toml).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Teaching views, comma-separated: constraints, zero-dynamics, stride-map, impact,
    /// energy, or all.
    #[arg(long)]
    pub overlay: Option<String>,
    /// Open a lesson (assets/lessons/*.toml): its scenario, views and captions.
    #[arg(long)]
    pub lesson: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct HeadlessArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Frames to render, 1..=100000; frame i shows simulation time i / fps.
    #[arg(long, allow_hyphen_values = true, default_value_t = 60)]
    pub frames: u32,
    /// Frames per simulated second, in [10, 1000] (a frame advances at most 0.1 s).
    #[arg(long, allow_hyphen_values = true, default_value_t = 30.0)]
    pub fps: f64,
    /// Image size, WxH, from 16x16 to 8192x8192.
    #[arg(long, default_value = "1280x720", allow_hyphen_values = true)]
    pub size: String,
    /// Output directory for PNG frames (frame_00000.png, ...).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the frames as an animated GIF (a palette of 255 colours per frame, unchanged
    /// pixels transparent), each shown for every/fps.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Write the frames as an animated PNG (every colour exact; larger).
    #[arg(long)]
    pub apng: Option<PathBuf>,
    /// Simulated time of frame 0, in [0, 3600] s (the run is simulated to it first).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    pub from: f64,
    /// Show the rapier2d twin as a ghost beside the analytic walker.
    #[arg(long)]
    pub twin: bool,
    /// Teaching views, comma-separated: constraints, zero-dynamics, stride-map, impact,
    /// energy, or all.
    #[arg(long)]
    pub overlay: Option<String>,
    /// Render a lesson (assets/lessons/*.toml): its scenario, views and captions.
    #[arg(long)]
    pub lesson: Option<PathBuf>,
    /// Write every k-th frame only, 1..=frames.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    pub every: u32,
}

pub fn window(w: &WindowArgs, out: &mut dyn Write) -> Result<()> {
    if let Some((robot, scenario)) = feet_run(&w.run)? {
        let unused = not_for_feet(
            &w.run,
            &[
                ("--twin", w.twin),
                ("--record", w.record.is_some()),
                ("--lesson", w.lesson.is_some()),
            ],
        );
        refuse_for_feet(
            &unused,
            &robot,
            "--scenario, --gait, --steps, --push, --push-step, --overlay and --exit-after",
        )?;
        check_exit_after(w.exit_after)?;
        let views = feet_views(&w.overlay)?;
        let live = feet_live(&robot, &w.run, scenario.as_ref(), 100_000)?;
        let stats = viewer::run_feet_window(live, views, w.exit_after)?;
        return print_stats(&stats, w.exit_after, out);
    }
    let (lesson, views) = lesson_and_views(&w.lesson, &w.overlay, w.run.scenario.is_some())?;
    let mut scenario = match &lesson {
        Some(l) => l.scenario.clone(),
        None => w.run.scenario()?,
    };
    // The window opens on the thesis' contribution, the adaptive MPC (ARCHITECTURE).
    if w.run.controller.is_none() && w.run.scenario.is_none() && lesson.is_none() {
        scenario.controller = "mpc".into();
    }
    // The window walks until the user stops it, unless told otherwise.
    scenario.steps = w.run.steps.unwrap_or(100_000);
    check_exit_after(w.exit_after)?;
    // A recording opened in the window plays on past its end.
    scenario.duration = None;
    let stats = viewer::run_window(
        scenario,
        w.exit_after,
        w.twin,
        w.record.clone(),
        views,
        lesson,
    )?;
    match &stats.record {
        Some(Ok(notice)) => writeln!(out, "{notice}")?,
        Some(Err(e)) => bail!("{e}"),
        None => {}
    }
    print_stats(&stats, w.exit_after, out)
}

fn check_exit_after(exit_after: Option<f64>) -> Result<()> {
    if let Some(s) = exit_after
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--exit-after must be a positive number of seconds (got {s})");
    }
    Ok(())
}

/// Opens a window on `robot` in this process's place (the panel's robot picker closed the
/// window: one event loop per process).
fn reopen(robot: &str) -> Result<()> {
    let exe = std::env::current_exe().context("the walker binary")?;
    let mut command = std::process::Command::new(exe);
    command.args(["window", "--robot", robot]);
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // exec returns only if it failed.
        let e = command.exec();
        bail!("cannot open the window on robot {robot}: {e}")
    }
    #[cfg(not(unix))]
    {
        command
            .spawn()
            .with_context(|| format!("cannot open the window on robot {robot}"))?;
        Ok(())
    }
}

/// With `--exit-after`, the frame rate and the simulated time; after a pick of the robot
/// picker, the window on it.
fn print_stats(
    stats: &viewer::WindowStats,
    exit_after: Option<f64>,
    out: &mut dyn Write,
) -> Result<()> {
    if let Some(robot) = &stats.switch_robot {
        return reopen(robot);
    }
    if exit_after.is_some() {
        writeln!(
            out,
            "window: {} frames in {:.1} s ({:.1} frames/s); simulated {:.2} s in {:.2} s of wall time ({:.2}x real time)",
            stats.frames,
            stats.wall_s,
            stats.frames as f64 / stats.wall_s.max(1e-9),
            stats.simulated_s,
            stats.wall_s,
            stats.simulated_s / stats.wall_s.max(1e-9)
        )?;
    }
    Ok(())
}

pub fn headless(h: &HeadlessArgs, out: &mut dyn Write) -> Result<()> {
    let feet = feet_run(&h.run)?;
    if let Some((robot, _)) = &feet {
        let unused = not_for_feet(
            &h.run,
            &[("--twin", h.twin), ("--lesson", h.lesson.is_some())],
        );
        refuse_for_feet(
            &unused,
            robot,
            "--scenario, --gait, --steps, --push, --push-step, --overlay and the frame, size \
             and output flags",
        )?;
        feet_views(&h.overlay)?;
    }
    let (lesson, views) = lesson_and_views(&h.lesson, &h.overlay, h.run.scenario.is_some())?;
    let scenario = match (&feet, &lesson) {
        (Some(_), _) => None,
        (None, Some(l)) => Some(l.scenario.clone()),
        (None, None) => Some(h.run.scenario()?),
    };
    let (width, height) = parse_dims(&h.size, "--size", "1280x720")?;
    let opts = viewer::Headless {
        frames: h.frames,
        fps: h.fps,
        width,
        height,
        out: h.out.clone(),
        gif: h.gif.clone(),
        apng: h.apng.clone(),
        from: h.from,
        every: h.every,
        twin: h.twin,
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr())
            && h.frames as f64 / h.fps > 1.0,
        overlays: views,
        lesson,
    };
    let report = match (&feet, scenario) {
        (_, Some(scenario)) => viewer::run_headless(scenario, opts)?,
        // As `walker simulate --robot feet7`: 10 steps unless told.
        (Some((robot, s)), None) => {
            viewer::run_feet_headless(feet_live(robot, &h.run, s.as_ref(), 10)?, opts)?
        }
        (None, None) => unreachable!("a point-foot run has its scenario"),
    };
    if let Some(dir) = &h.out {
        writeln!(
            out,
            "wrote {} frames ({width}x{height}) to {}; rendered {:.1} frames/s{}",
            report.written.len(),
            dir.display(),
            report.fps,
            match report.removed_stale {
                0 => String::new(),
                n => format!("; removed {n} stale frames of an earlier render"),
            }
        )?;
    }
    for a in &report.animations {
        writeln!(
            out,
            "wrote {} {} ({} frames, {width}x{height}, {} fps{}); rendered {:.1} frames/s, encoded {:.1} frames/s",
            a.format.name(),
            a.path.display(),
            a.frames,
            h.fps / h.every as f64,
            match a.dropped {
                0 => String::new(),
                n => format!(
                    "; {n} frames dropped to keep time, a GIF frame showing for at least 2 cs"
                ),
            },
            report.fps,
            a.encode_fps,
        )?;
    }
    Ok(())
}

/// The robot file of `--robot` when it is a walker with feet (book ch. 10).
fn robot_with_feet(run: &RunArgs) -> Result<Option<PathBuf>> {
    Ok(match &run.params {
        Some(p) if walker_sim::feet::footed(p)?.is_some() => Some(p.clone()),
        _ => None,
    })
}

/// A run of a walker with feet: its robot file and its scenario, if any (`--robot` a walker
/// with feet and maybe `--scenario`, or a `--scenario` whose robot is one, `robot = "feet7"`),
/// the flags applied to it. `None` for RABBIT.
pub fn feet_run(run: &RunArgs) -> Result<Option<(PathBuf, Option<Scenario>)>> {
    if let Some(robot) = robot_with_feet(run)? {
        let scenario = run.scenario.is_some().then(|| run.scenario()).transpose()?;
        return Ok(Some((robot, scenario)));
    }
    if run.scenario.is_none() {
        return Ok(None);
    }
    let scenario = run.scenario()?;
    feet_scenario(scenario).map(|f| f.map(|(robot, s)| (robot, Some(s))))
}

/// The robot file of `scenario` if its robot is a walker with feet.
pub fn feet_scenario(scenario: Scenario) -> Result<Option<(PathBuf, Scenario)>> {
    let Some(p) = scenario.params.clone() else {
        return Ok(None);
    };
    let path = match p.to_str() {
        Some(n) if walker_sim::physics::robot::is_name(n) && !p.is_file() => {
            walker_sim::physics::robot::find(n)
        }
        _ => p,
    };
    Ok(walker_sim::feet::footed(&path)?.map(|_| (path, scenario)))
}

/// The flags given that the window and headless cannot show for a walker with feet: the
/// point-foot ones (less `--scenario`, which they take) and `extra`'s.
fn not_for_feet<'a>(run: &RunArgs, extra: &[(&'a str, bool)]) -> Vec<&'a str> {
    let mut unused = run.point_foot_flags();
    unused.retain(|f| *f != "--scenario");
    unused.extend(extra.iter().filter(|(_, given)| *given).map(|(f, _)| *f));
    unused
}

/// Refuses, in one line, the flags a walker with feet cannot run yet (as `walker simulate`).
fn refuse_for_feet(unused: &[&str], robot: &std::path::Path, allowed: &str) -> Result<()> {
    if !unused.is_empty() {
        let name = robot.file_stem().map_or_else(
            || robot.display().to_string(),
            |s| s.to_string_lossy().into(),
        );
        bail!(
            "{} not yet for a robot with feet (robot `{name}`: {allowed} are)",
            unused.join(", ")
        );
    }
    Ok(())
}

/// The run of a walker with feet: `--gait` (or the robot's shipped gait), `--steps` (or
/// `default_steps`), from the gait's orbit, pushed by `--push` during `--push-step` (as
/// `walker simulate --robot feet7 --push` is).
pub fn feet_live(
    robot: &std::path::Path,
    run: &RunArgs,
    scenario: Option<&Scenario>,
    default_steps: usize,
) -> Result<viewer::feet::FeetLive> {
    if let Some(s) = scenario {
        return feet_live_of(robot, s, run.scenario.as_deref());
    }
    let steps = run.steps.unwrap_or(default_steps);
    if !(1..=100_000).contains(&steps) {
        bail!(
            "--steps must be in 1..=100000 for a robot with feet in the window and headless (got {steps})"
        );
    }
    if run.push_step_without_push() {
        bail!("--push-step needs --push");
    }
    let pushes = run.push_flags();
    walker_sim::feet::check_pushes(&pushes, "--push")?;
    viewer::feet::FeetLive::new(robot, run.gait.as_deref(), steps, pushes)
}

/// The run of a walker with feet that `scenario` (from the file `path`, for messages)
/// describes, the flags applied to it: its gait, steps and pushes; the fields it does not
/// run yet are refused by name.
pub fn feet_live_of(
    robot: &std::path::Path,
    scenario: &Scenario,
    path: Option<&std::path::Path>,
) -> Result<viewer::feet::FeetLive> {
    let fields = walker_sim::feet::unsupported(scenario);
    if !fields.is_empty() {
        bail!(
            "{}: {} not yet for a robot with feet (its robot, gait, steps and [[push]] are)",
            path.map_or("the scenario".into(), |p| p.display().to_string()),
            fields.join(", ")
        );
    }
    let origin = path.map_or("the scenario".into(), |p| p.display().to_string());
    walker_sim::feet::check_pushes(&scenario.push, &origin)?;
    if !(1..=100_000).contains(&scenario.steps) {
        bail!(
            "steps must be in 1..=100000 for a robot with feet (got {})",
            scenario.steps
        );
    }
    viewer::feet::FeetLive::new(
        robot,
        scenario.gait.as_deref(),
        scenario.steps,
        scenario.push.clone(),
    )
}

/// The teaching views of `--overlay` for a walker with feet (those it has).
pub fn feet_views(overlay: &Option<String>) -> Result<viewer::Overlays> {
    let views = overlay
        .as_deref()
        .map_or(Ok(viewer::Overlays::default()), viewer::Overlays::parse)?;
    viewer::teach::feet::check(&views)?;
    Ok(views)
}

/// The lesson of `--lesson`, if any, and the views: `--overlay`'s, else the lesson's.
pub fn lesson_and_views(
    lesson: &Option<PathBuf>,
    overlay: &Option<String>,
    scenario_given: bool,
) -> Result<(Option<viewer::lesson::Lesson>, viewer::Overlays)> {
    let lesson = match lesson {
        Some(_) if scenario_given => {
            bail!("--lesson brings its own scenario: give --lesson or --scenario, not both")
        }
        Some(p) => Some(viewer::lesson::Lesson::load(p)?),
        None => None,
    };
    let views = match (overlay, &lesson) {
        (Some(list), _) => viewer::Overlays::parse(list)?,
        (None, Some(l)) => l.overlays,
        (None, None) => viewer::Overlays::default(),
    };
    Ok((lesson, views))
}
