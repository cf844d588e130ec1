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

/// Left edge of the caption's places at the top: right of the fall banner's place (it is
/// 340 px wide at 16 px from the scene's left, frame included).
const CAPTION_LEFT: f32 = 372.0;
/// Space between the caption and the scene's edge or a view.
const GAP: f32 = 16.0;
/// The narrowest caption worth reading (px of text).
const MIN_CAPTION_WIDTH: f32 = 200.0;
/// The caption's text size.
const CAPTION_SIZE: f32 = 15.0;

/// The caption of simulated time `t` in the scene (`scene` from the top left of the window
/// to the panels), where it covers none of the teaching views (`views`, their rectangles
/// this frame) nor the fall banner's place. Returns the rectangle it covers.
pub fn caption(
    ctx: &egui::Context,
    lesson: &Lesson,
    t: f64,
    scene: egui::Vec2,
    views: &[egui::Rect],
) -> Option<egui::Rect> {
    let text = lesson.caption_at(t)?;
    let frame = egui::Frame::popup(&ctx.global_style());
    let place = caption_place(ctx, &frame, &lesson.title, text, scene, views);
    let shown = egui::Area::new("lesson-caption".into())
        .fixed_pos(place.min)
        .show(ctx, |ui| {
            frame.show(ui, |ui| {
                ui.set_width(place.width() - frame.total_margin().sum().x);
                ui.label(egui::RichText::new(&lesson.title).small().strong());
                ui.label(egui::RichText::new(text).size(CAPTION_SIZE));
            });
        });
    Some(shown.response.rect)
}

/// Where the caption goes: the first of these places that covers no view and fits in the
/// scene, with the height its text takes at that width: across the top, right of the
/// banner's place; at the top, between that place and the views on the right; across the
/// bottom of the scene; at the bottom, between the views' columns. When none is free, the
/// one that covers the least of the views.
fn caption_place(
    ctx: &egui::Context,
    frame: &egui::Frame,
    title: &str,
    text: &str,
    scene: egui::Vec2,
    views: &[egui::Rect],
) -> egui::Rect {
    let margin = frame.total_margin().sum();
    let style = ctx.global_style();
    let small = egui::TextStyle::Small.resolve(&style);
    let spacing = style.spacing.item_spacing.y;
    let height = |width: f32| {
        let measure = |s: &str, font: egui::FontId| {
            ctx.fonts_mut(|f| f.layout(s.to_string(), font, egui::Color32::WHITE, width))
                .size()
                .y
        };
        let body = measure(text, egui::FontId::proportional(CAPTION_SIZE));
        margin.y + measure(title, small.clone()) + spacing + body
    };
    // Between `x0` and the nearest view edge right of it, over the rows `rows`.
    let right_of = |x0: f32, rows: egui::Rangef| {
        views
            .iter()
            .filter(|v| v.left() >= x0 && v.y_range().intersects(rows))
            .map(|v| v.left() - GAP)
            .fold(scene.x - GAP, f32::min)
    };
    let left_of = |x1: f32, rows: egui::Rangef| {
        views
            .iter()
            .filter(|v| v.right() <= x1 && v.y_range().intersects(rows))
            .map(|v| v.right() + GAP)
            .fold(GAP, f32::max)
    };
    let top = |x0: f32, x1: f32| {
        let h = height((x1 - x0 - margin.x).max(MIN_CAPTION_WIDTH));
        egui::Rect::from_min_size(egui::pos2(x0, GAP), egui::vec2(x1 - x0, h))
    };
    let bottom = |x0: f32, x1: f32| {
        let h = height((x1 - x0 - margin.x).max(MIN_CAPTION_WIDTH));
        egui::Rect::from_min_max(
            egui::pos2(x0, scene.y - GAP - h),
            egui::pos2(x1, scene.y - GAP),
        )
    };
    let whole_top = top(CAPTION_LEFT, scene.x - GAP);
    let top_between = top(CAPTION_LEFT, right_of(CAPTION_LEFT, whole_top.y_range()));
    let top_between = top(CAPTION_LEFT, right_of(CAPTION_LEFT, top_between.y_range()));
    let whole_bottom = bottom(GAP, scene.x - GAP);
    let centre = scene.x / 2.0;
    let rows = whole_bottom.y_range();
    let bottom_between = bottom(left_of(centre, rows), right_of(centre, rows));
    let rows = bottom_between.y_range();
    let bottom_between = bottom(left_of(centre, rows), right_of(centre, rows));
    let covered = |r: &egui::Rect| -> f32 {
        views
            .iter()
            .map(|v| v.intersect(*r))
            .filter(|i| i.is_positive())
            .map(|i| i.area())
            .sum()
    };
    let places = [whole_top, top_between, whole_bottom, bottom_between];
    let usable = |r: &egui::Rect| r.width() - margin.x >= MIN_CAPTION_WIDTH;
    places
        .iter()
        .find(|r| usable(r) && r.min.y >= 0.0 && r.max.y <= scene.y && covered(r) == 0.0)
        .or_else(|| {
            places
                .iter()
                .filter(|r| usable(r))
                .min_by(|a, b| covered(a).total_cmp(&covered(b)))
        })
        .copied()
        .unwrap_or(whole_top)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viewer::live::Live;
    use crate::viewer::teach;

    /// The shipped lessons' titles, views and captions (their scenarios aside: the views'
    /// sizes do not depend on them).
    fn shipped() -> Vec<Lesson> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(DIR);
        let lessons: Vec<Lesson> = walker_sim::physics::text::files_in(&dir, "toml")
            .into_iter()
            .map(|path| {
                let text = std::fs::read_to_string(&path).unwrap();
                let file: LessonFile = toml::from_str(&text).unwrap();
                Lesson {
                    title: file.title,
                    scenario_path: file.scenario,
                    scenario: Scenario::default(),
                    overlays: file
                        .overlay
                        .as_deref()
                        .map_or(Ok(Overlays::default()), Overlays::parse)
                        .unwrap(),
                    captions: file.caption,
                    path,
                }
            })
            .collect();
        assert!(lessons.len() >= 3);
        lessons
    }

    /// The views' rectangles and the caption's, after a few frames of egui laid out at
    /// `w`x`h` as the window does (the side and bottom panels take 330 and 270 px).
    fn layout(
        live: &Live,
        lesson: &Lesson,
        overlays: &Overlays,
        t: f64,
        (w, h): (f32, f32),
    ) -> (Vec<egui::Rect>, egui::Rect) {
        let ctx = egui::Context::default();
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(w, h),
            )),
            ..Default::default()
        };
        let scene = egui::vec2(w - 330.0, h - 270.0);
        let (mut views, mut shown) = (Vec::new(), None);
        for _ in 0..3 {
            let _ = ctx.run_ui(input.clone(), |ui| {
                views = teach::windows(ui.ctx(), live, overlays, scene.x, None);
                shown = caption(ui.ctx(), lesson, t, scene, &views);
            });
        }
        (views, shown.expect("a caption at t"))
    }

    /// A lesson's caption covers no teaching view: every caption of every shipped lesson,
    /// with the lesson's own view, with every view, and with each view alone, in the window's
    /// 1280x720 and at 1920x1080, and but for every view at once at 1024x640. (It sat at a fixed place across the top right,
    /// over the energy view and at smaller sizes over the stride map.)
    #[test]
    fn a_caption_covers_no_view() {
        let mut live = Live::new(Scenario {
            steps: 100_000,
            ..Scenario::default()
        })
        .unwrap();
        live.run_for(1.5);
        let every = Overlays::parse("all").unwrap();
        let single = [
            "constraints",
            "zero-dynamics",
            "stride-map",
            "impact",
            "energy",
        ]
        .map(|v| Overlays::parse(v).unwrap());
        for lesson in shipped() {
            let sets = [&[lesson.overlays, every][..], &single[..]].concat();
            for overlays in &sets {
                // At 1024x640 every view at once leaves no room (the views' columns touch).
                let sizes: &[(f32, f32)] = if *overlays == every {
                    &[(1280.0, 720.0), (1920.0, 1080.0)]
                } else {
                    &[(1280.0, 720.0), (1920.0, 1080.0), (1024.0, 640.0)]
                };
                for &size in sizes {
                    for c in &lesson.captions {
                        let (views, cap) = layout(&live, &lesson, overlays, c.t, size);
                        for v in &views {
                            let overlap = v.intersect(cap);
                            assert!(
                                !overlap.is_positive(),
                                "{} at t = {} ({size:?}, {overlays:?}): the caption {cap:?} covers the view {v:?}",
                                lesson.title,
                                c.t
                            );
                        }
                        assert!(
                            cap.left() >= 0.0 && cap.right() <= size.0 - 330.0,
                            "{cap:?}"
                        );
                    }
                }
            }
        }
    }
}
