//! The gait library: the gait files of a folder (`assets/gaits/`), and among them the designed
//! ones with their speed (`stats.speed_m_s` of `walker optimize`), slowest first: the choices
//! of the window's speed selector. `scripts/gait-library` regenerates them.

use crate::gait::Gait;
use std::path::{Path, PathBuf};

/// The folder the window and the scripts use, relative to the working directory.
pub const DEFAULT_DIR: &str = "assets/gaits";

/// The library a run uses: [`DEFAULT_DIR`] under the working directory, or, if there is none,
/// the one in the source tree this was built from (a test, or a command run from elsewhere
/// in the checkout).
pub fn default_dir() -> PathBuf {
    let here = PathBuf::from(DEFAULT_DIR);
    let source = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/gaits"));
    if !here.is_dir() && source.is_dir() {
        source.to_path_buf()
    } else {
        here
    }
}

/// A designed gait of the library.
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryGait {
    pub speed: f64,
    pub path: PathBuf,
    /// `path` with links and `..` resolved, taken when the library was read (for
    /// [`GaitLibrary::position`], which the window asks every frame).
    pub real: Option<PathBuf>,
    /// `stats.walk_check_20_steps`: controller → `walked 20 steps` or how it fell.
    pub walk_check: Option<serde_json::Value>,
}

/// The gait files of a folder.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GaitLibrary {
    /// Every walking `*.json`, sorted by path (the running gaits, `"kind": "run"`, are in
    /// [`GaitLibrary::running`]).
    pub files: Vec<PathBuf>,
    /// The designed gaits with a finite speed, slowest first.
    pub speeds: Vec<LibraryGait>,
    /// The running gait files (`"kind": "run"`, `crate::running::gait::RunGait`), sorted by path.
    pub running: Vec<PathBuf>,
}

impl GaitLibrary {
    /// Reads `dir` (an unreadable folder or gait file is left out, not an error: the window
    /// opens without a library).
    pub fn scan(dir: &Path) -> GaitLibrary {
        let (running, files): (Vec<PathBuf>, Vec<PathBuf>) =
            walker_physics::text::files_in(dir, "json")
                .into_iter()
                .partition(|p| {
                    walker_physics::text::read_text(p)
                        .is_ok_and(|t| crate::gait::is_running_text(&t))
                });
        let mut speeds: Vec<LibraryGait> = files
            .iter()
            .filter_map(|p| {
                let stats = Gait::load(p).ok()?.stats?;
                let speed = stats.get("speed_m_s")?.as_f64()?;
                speed.is_finite().then(|| LibraryGait {
                    speed,
                    path: p.clone(),
                    real: p.canonicalize().ok(),
                    walk_check: stats.get("walk_check_20_steps").cloned(),
                })
            })
            .collect();
        speeds.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        GaitLibrary {
            files,
            speeds,
            running,
        }
    }
}

impl GaitLibrary {
    /// The library gait whose speed is `speed` to within 0.05 m/s (the window's selector
    /// shows speeds to 0.1 m/s), as its index in [`GaitLibrary::speeds`].
    pub fn at_speed(&self, speed: f64) -> Option<usize> {
        self.speeds
            .iter()
            .enumerate()
            .map(|(i, g)| (i, (g.speed - speed).abs()))
            .filter(|(_, d)| *d < 0.05)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// The position of the gait file `path` among the speeds, if it is one of them.
    /// The same file named two ways (`assets/gaits/hzd-0.5.json` from a scenario, the library's
    /// folder from the source tree) is the same gait.
    pub fn position(&self, path: Option<&Path>) -> Option<usize> {
        let path = path?;
        if let Some(i) = self.speeds.iter().position(|g| g.path == path) {
            return Some(i);
        }
        let real = path.canonicalize().ok()?;
        self.speeds
            .iter()
            .position(|g| g.real.as_ref() == Some(&real))
    }

    /// The library gaits from the one after `from` to `to`, in order: a speed change one
    /// library step at a time. From a gait outside the library, straight to `to`.
    pub fn steps_between(&self, from: Option<usize>, to: usize) -> Vec<PathBuf> {
        let path = |i: usize| self.speeds[i].path.clone();
        match from {
            Some(i) if i < to => (i + 1..=to).map(path).collect(),
            Some(i) if i > to => (to..i).rev().map(path).collect(),
            _ => vec![path(to)],
        }
    }

    /// The speeds, for an error message.
    pub fn speed_list(&self) -> String {
        if self.speeds.is_empty() {
            return "none".into();
        }
        self.speeds
            .iter()
            .map(|g| format!("{}", (g.speed * 100.0).round() / 100.0))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Running gait files (`"kind": "run"`) are not walking gaits: the library lists them
    /// apart, and every file it offers as a walking gait loads as one.
    #[test]
    fn the_library_sets_running_gaits_apart() {
        let dir = std::env::temp_dir().join(format!("walker-library-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("walk.json"), Gait::thesis().to_json()).unwrap();
        let run = r#"{"kind": "run", "name": "r", "stance": {}, "a5": [0, 0, 0, 0]}"#;
        std::fs::write(dir.join("run-1.0.json"), run).unwrap();
        let library = GaitLibrary::scan(&dir);
        assert_eq!(library.files, vec![dir.join("walk.json")]);
        assert_eq!(library.running, vec![dir.join("run-1.0.json")]);
        std::fs::remove_dir_all(&dir).unwrap();
        // The shipped library: its running gaits are set apart, and none is offered as a
        // walking gait or a speed of the selector.
        let shipped = GaitLibrary::scan(&default_dir());
        let is_run = |p: &PathBuf| p.file_name().unwrap().to_string_lossy().starts_with("run-");
        assert!(shipped.running.len() >= 4, "{:?}", shipped.running);
        assert!(shipped.running.iter().all(is_run));
        assert!(!shipped.files.iter().any(is_run));
        assert!(!shipped.speeds.iter().any(|g| is_run(&g.path)));
        assert!(!shipped.speeds.is_empty());
    }
}
