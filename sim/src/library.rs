//! The gait library: the gait files of a folder (`assets/gaits/`), and among them the designed
//! ones with their speed (`stats.speed_m_s` of `walker optimize`), slowest first: the choices
//! of the window's speed selector. `scripts/gait-library` regenerates them.

use std::path::{Path, PathBuf};
use walker_control::gait::Gait;

/// The folder the window and the scripts use.
pub const DEFAULT_DIR: &str = "assets/gaits";

/// A designed gait of the library.
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryGait {
    pub speed: f64,
    pub path: PathBuf,
    /// `stats.walk_check_20_steps`: controller → `walked 20 steps` or how it fell.
    pub walk_check: Option<serde_json::Value>,
}

/// The gait files of a folder.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GaitLibrary {
    /// Every `*.json`, sorted by path.
    pub files: Vec<PathBuf>,
    /// The designed gaits with a finite speed, slowest first.
    pub speeds: Vec<LibraryGait>,
}

impl GaitLibrary {
    /// Reads `dir` (an unreadable folder or gait file is left out, not an error: the window
    /// opens without a library).
    pub fn scan(dir: &Path) -> GaitLibrary {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "json"))
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        let mut speeds: Vec<LibraryGait> = files
            .iter()
            .filter_map(|p| {
                let stats = Gait::load(p).ok()?.stats?;
                let speed = stats.get("speed_m_s")?.as_f64()?;
                speed.is_finite().then(|| LibraryGait {
                    speed,
                    path: p.clone(),
                    walk_check: stats.get("walk_check_20_steps").cloned(),
                })
            })
            .collect();
        speeds.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        GaitLibrary { files, speeds }
    }
}
