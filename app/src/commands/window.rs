//! `walker window` (the default) and `walker headless`: the Bevy front end.

use crate::args::{RunArgs, parse_dims};
use crate::viewer;
use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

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
    if let Some(s) = w.exit_after
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--exit-after must be a positive number of seconds (got {s})");
    }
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
    if w.exit_after.is_some() {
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
    let (lesson, views) = lesson_and_views(&h.lesson, &h.overlay, h.run.scenario.is_some())?;
    let scenario = match &lesson {
        Some(l) => l.scenario.clone(),
        None => h.run.scenario()?,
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
    let report = viewer::run_headless(scenario, opts)?;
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
