//! Guided lessons (`assets/lessons/*.toml`): a scenario, the teaching views it needs, and
//! captions shown from given simulated times, for a demo in class or frames for slides
//! (`walker window --lesson FILE`, `walker headless --lesson FILE --gif ...`, or the panel's
//! *lesson* list).
//!
//! ```toml
//! title = "What a virtual constraint is"
//! scenario = "../scenarios/push-40.toml"   # relative to this lesson's folder
//! overlay = "constraints"
//! [[caption]]
//! t = 0.0
//! text = "Four joint angles are slaved to the phase θ ..."
//! ```

use super::teach::Overlays;
use anyhow::{Context, Result, bail};
use bevy::prelude::Resource;
use bevy_egui::egui;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use walker_sim::control::Scenario;
use walker_sim::control::scenario::paths;

/// The folder of the shipped lessons (the panel lists it).
pub const DIR: &str = "assets/lessons";
/// The longest caption (characters): a caption is read while the walker moves.
pub const MAX_CAPTION: usize = 400;

/// One lesson, loaded and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Lesson {
    pub path: PathBuf,
    pub title: String,
    /// The scenario file the lesson names, resolved from the lesson's folder.
    pub scenario_path: PathBuf,
    pub scenario: Scenario,
    pub overlays: Overlays,
    /// In time order.
    pub captions: Vec<Caption>,
}

/// A caption, shown from `t` until the next one.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Caption {
    pub t: f64,
    pub text: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LessonFile {
    title: String,
    scenario: PathBuf,
    #[serde(default)]
    overlay: Option<String>,
    #[serde(default)]
    caption: Vec<Caption>,
}

impl Lesson {
    /// Reads and checks a lesson: its scenario loads, its views exist, its captions are in
    /// time order, finite, and short enough to read. One line naming the field otherwise.
    pub fn load(path: &Path) -> Result<Lesson> {
        let name = path.display();
        let text = walker_sim::physics::text::read_text(path)
            .map_err(|m| anyhow::anyhow!("cannot read lesson {name}: {m}"))?;
        let file: LessonFile =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("lesson {name}: {}", e.message()))?;
        if file.title.trim().is_empty() {
            bail!("lesson {name}: title must not be empty");
        }
        let scenario_path = paths::from_file(path, &file.scenario);
        let scenario =
            Scenario::load(&scenario_path).with_context(|| format!("lesson {name}: scenario"))?;
        let overlays = match &file.overlay {
            Some(list) => {
                Overlays::parse(list).with_context(|| format!("lesson {name}: overlay"))?
            }
            None => Overlays::default(),
        };
        let mut previous = 0.0;
        for (i, c) in file.caption.iter().enumerate() {
            if !(c.t.is_finite() && c.t >= previous) {
                bail!(
                    "lesson {name}: caption[{i}].t must be finite and not before the previous \
                     caption's ({previous} s) (got {})",
                    c.t
                );
            }
            previous = c.t;
            let chars = c.text.chars().count();
            if c.text.trim().is_empty() || chars > MAX_CAPTION {
                bail!(
                    "lesson {name}: caption[{i}].text must hold 1 to {MAX_CAPTION} characters \
                     (got {chars})"
                );
            }
        }
        Ok(Lesson {
            path: path.to_path_buf(),
            title: file.title,
            scenario_path,
            scenario,
            overlays,
            captions: file.caption,
        })
    }

    /// The caption shown at simulated time `t`.
    pub fn caption_at(&self, t: f64) -> Option<&str> {
        self.captions
            .iter()
            .rev()
            .find(|c| c.t <= t)
            .map(|c| c.text.as_str())
    }
}

/// The lessons of a folder that load, by file name (the panel's list; a file that does not
/// load is left out here and named when opened from the command line).
pub fn scan(dir: &Path) -> Vec<(PathBuf, String)> {
    let files = walker_sim::physics::text::files_in(dir, "toml");
    files
        .into_iter()
        .filter_map(|p| Lesson::load(&p).ok().map(|l| (p, l.title)))
        .collect()
}

/// The lesson being shown, if any.
#[derive(Resource, Debug, Clone, Default)]
pub struct ActiveLesson(pub Option<Lesson>);

/// The shipped lessons (path, title), for the panel's list.
#[derive(Resource, Debug, Clone, Default)]
pub struct LessonFiles(pub Vec<(PathBuf, String)>);

/// The caption of simulated time `t`, across the top of the scene right of the fall
/// banner's place (the left-hand teaching views sit below that place, the stride map lower
/// right; only the energy view shares the top right).
pub fn caption(ctx: &egui::Context, lesson: &Lesson, t: f64, scene_width: f32) {
    let Some(text) = lesson.caption_at(t) else {
        return;
    };
    let left = 372.0;
    let width = (scene_width - left - 32.0).max(200.0);
    egui::Area::new("lesson-caption".into())
        .fixed_pos(egui::pos2(left, 16.0))
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_width(width);
                ui.label(egui::RichText::new(&lesson.title).small().strong());
                ui.label(egui::RichText::new(text).size(15.0));
            });
        });
}
