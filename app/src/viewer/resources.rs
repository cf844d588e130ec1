//! The resources the window's systems share: the headless options, the layout, the gait
//! files, the off-screen render target and the frame clock.

use anyhow::{Result, bail};
use bevy::prelude::*;
use std::path::PathBuf;
use walker_sim::library::GaitLibrary;

/// What the headless renderer writes.
#[derive(Debug, Clone, Resource)]
pub struct Headless {
    /// Frames to simulate and render; frame i shows simulation time i / fps.
    pub frames: u32,
    pub fps: f64,
    pub width: u32,
    pub height: u32,
    /// Folder of numbered PNG frames, if any.
    pub out: Option<PathBuf>,
    /// Animations of the frames, if any.
    pub gif: Option<PathBuf>,
    pub apng: Option<PathBuf>,
    /// Simulated time of frame 0 (s): the run is simulated up to it first.
    pub from: f64,
    /// Write every k-th frame only (frame_00000.png, frame_0000k.png, ...; an animation shows
    /// each for k / fps).
    pub every: u32,
    /// Show the rapier twin as a ghost.
    pub twin: bool,
    /// Show a progress bar on stderr (a terminal, and more than a second of frames).
    pub progress: bool,
    /// The teaching views shown.
    pub overlays: super::teach::Overlays,
    /// The lesson whose captions are shown.
    pub lesson: Option<super::lesson::Lesson>,
}

impl Headless {
    /// Each frame advances the simulation by 1/fps, and the simulation advances at most
    /// 0.1 s at a time (`Live::advance`), so that frame i shows time i/fps.
    pub const FPS_RANGE: (f64, f64) = (10.0, 1000.0);
    pub const MAX_FRAMES: u32 = 100_000;
    pub const SIZE_RANGE: (u32, u32) = (16, 8192);
    /// The latest `--from` (s): an hour of walking simulates in seconds.
    pub const MAX_FROM: f64 = 3600.0;

    pub fn validate(&self) -> Result<()> {
        if !(1..=Self::MAX_FRAMES).contains(&self.frames) {
            bail!(
                "--frames must be between 1 and {} (got {})",
                Self::MAX_FRAMES,
                self.frames
            );
        }
        let (lo, hi) = Self::FPS_RANGE;
        if !(self.fps.is_finite() && self.fps >= lo && self.fps <= hi) {
            bail!(
                "--fps must be a number in [{lo}, {hi}] (a frame advances the simulation by \
                 1/fps, at most 0.1 s) (got {})",
                self.fps
            );
        }
        let (a, b) = Self::SIZE_RANGE;
        if !(a..=b).contains(&self.width) || !(a..=b).contains(&self.height) {
            bail!(
                "--size must be between {a}x{a} and {b}x{b} (got {}x{})",
                self.width,
                self.height
            );
        }
        if self.out.is_none() && self.gif.is_none() && self.apng.is_none() {
            bail!("nothing to write: give --out DIR (PNG frames), --gif FILE or --apng FILE");
        }
        if !(self.from.is_finite() && self.from >= 0.0 && self.from <= Self::MAX_FROM) {
            bail!(
                "--from must be a time in [0, {}] s (got {})",
                Self::MAX_FROM,
                self.from
            );
        }
        if !(1..=self.frames).contains(&self.every) {
            bail!(
                "--every must be between 1 and --frames ({}) (got {})",
                self.frames,
                self.every
            );
        }
        Ok(())
    }
}

/// The logical size of the picture and of the panels, for laying out the scene.
#[derive(Debug, Clone, Copy, Resource)]
pub struct Layout {
    pub width: f32,
    pub height: f32,
    pub side_panel: f32,
    pub bottom_panel: f32,
}

/// The gait files offered in the panel (`assets/gaits/*.json`) and the library speeds.
#[derive(Debug, Clone, Resource, Deref)]
pub struct GaitFiles(pub GaitLibrary);

/// Render target of the headless camera.
#[derive(Resource)]
pub struct OffscreenTarget(pub Handle<Image>);

/// Counts frames and holds the simulation during the headless warm-up.
#[derive(Resource, Default)]
pub struct FrameClock {
    pub frames: u64,
    pub hold: bool,
}

/// The window's robot picker: the robots in `assets/robots`, the one shown, and the one
/// picked. The window closes on a pick and the command opens a new one on it (a window
/// holds one walker's systems; winit opens one event loop per process).
#[derive(Resource, Debug, Clone, Default)]
pub struct RobotChoice {
    pub names: Vec<String>,
    pub current: String,
    pub picked: Option<String>,
}
