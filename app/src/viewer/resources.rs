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
    pub out: PathBuf,
    /// Write every k-th frame only (frame_00000.png, frame_0000k.png, ...).
    pub every: u32,
    /// Show the rapier twin as a ghost.
    pub twin: bool,
}

impl Headless {
    pub fn validate(&self) -> Result<()> {
        if self.frames == 0 {
            bail!("--frames must be at least 1");
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            bail!("--fps must be a number in (0, 1000] (got {})", self.fps);
        }
        if !(16..=8192).contains(&self.width) || !(16..=8192).contains(&self.height) {
            bail!(
                "--size must be between 16x16 and 8192x8192 (got {}x{})",
                self.width,
                self.height
            );
        }
        if self.every == 0 {
            bail!("--every must be at least 1");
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
