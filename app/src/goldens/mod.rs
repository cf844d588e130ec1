//! The screenshot goldens' registry, `screenshots/goldens.toml`: each golden is a scenario
//! rendered headless at one simulated time. `tests/screenshots.rs` renders every entry and
//! compares it with `screenshots/<name>.png`; `screenshots/README.md` lists them in a table
//! generated from the registry. `walker golden add` renders a new one and registers it, so a
//! fall saved from the window becomes a regression test without editing code.
//!
//! A golden of the browser page (`page = true`) is the page of `walker serve` with the
//! scenario, opened in headless Chromium at `?at=T` ([`page`]).

pub mod page;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The registry's file, relative to the repository root.
pub const REGISTRY: &str = "screenshots/goldens.toml";
/// The README whose table lists the goldens, between these markers.
pub const README: &str = "screenshots/README.md";
const BEGIN: &str = "<!-- goldens: generated from goldens.toml by `walker golden add` -->";
const END: &str = "<!-- /goldens -->";
/// The size every golden is rendered at.
pub const SIZE: (u32, u32) = (1280, 720);
/// The frame rate of a golden's render (egui's clock; frame 0 is the one compared).
pub const FPS: f64 = 30.0;

/// One golden.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Golden {
    /// `screenshots/<name>.png`.
    pub name: String,
    /// The scenario, relative to the repository root.
    pub scenario: PathBuf,
    /// Simulated time of the frame (s).
    pub at: f64,
    /// Show the rapier twin.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub twin: bool,
    /// The browser page (`walker serve`) instead of the window.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub page: bool,
    /// Teaching views (`--overlay`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overlay: Option<String>,
    /// A lesson (its scenario is `scenario`), relative to the repository root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lesson: Option<PathBuf>,
    /// What the frame shows (the README's table).
    #[serde(default)]
    pub note: String,
}

/// Every golden, in the order they were added.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Registry {
    #[serde(default)]
    pub golden: Vec<Golden>,
}

impl Registry {
    /// Reads `root/screenshots/goldens.toml`.
    pub fn load(root: &Path) -> Result<Registry> {
        let path = root.join(REGISTRY);
        let text = walker_sim::physics::text::read_text(&path).map_err(|m| {
            anyhow::anyhow!(
                "{}: {m} (run `walker golden` from the repository root)",
                path.display()
            )
        })?;
        toml::from_str(&text).with_context(|| format!("{}", path.display()))
    }

    pub fn get(&self, name: &str) -> Option<&Golden> {
        self.golden.iter().find(|g| g.name == name)
    }

    /// Adds `golden`, replacing one of the same name.
    pub fn insert(&mut self, golden: Golden) {
        match self.golden.iter_mut().find(|g| g.name == golden.name) {
            Some(g) => *g = golden,
            None => self.golden.push(golden),
        }
    }

    /// Writes the registry and the README's table (atomically, each).
    pub fn save(&self, root: &Path) -> Result<()> {
        let text = format!(
            "# Screenshot goldens, rendered by tests/screenshots.rs; add one with\n\
             # `walker golden add NAME --scenario FILE --at SECONDS`.\n\n{}",
            toml::to_string(self).context("goldens.toml")?
        );
        walker_sim::files::write_atomic("registry", &root.join(REGISTRY), text.as_bytes())?;
        let readme_path = root.join(README);
        let readme = std::fs::read_to_string(&readme_path)
            .with_context(|| format!("{}", readme_path.display()))?;
        walker_sim::files::write_atomic(
            "README",
            &readme_path,
            self.with_table(&readme)?.as_bytes(),
        )?;
        Ok(())
    }

    /// `readme` with the table between the markers replaced by this registry's.
    pub fn with_table(&self, readme: &str) -> Result<String> {
        let (Some(a), Some(b)) = (readme.find(BEGIN), readme.find(END)) else {
            bail!("{README} has no `{BEGIN}` ... `{END}` section for the table");
        };
        Ok(format!(
            "{}{BEGIN}\n{}{}",
            &readme[..a],
            self.table(),
            &readme[b..]
        ))
    }

    /// The README's table of goldens.
    pub fn table(&self) -> String {
        let mut t = String::from("| golden | scenario | simulation time |\n|---|---|---|\n");
        for g in &self.golden {
            let mut what = format!("`{}`", g.scenario.display());
            if g.page {
                what.push_str(" in the browser page (`walker serve`, `?at=T`)");
            }
            if g.twin {
                what.push_str(" with `--twin`");
            }
            if let Some(o) = &g.overlay {
                what.push_str(&format!(" with `--overlay {o}`"));
            }
            if let Some(l) = &g.lesson {
                what.push_str(&format!(" in the lesson `{}`", l.display()));
            }
            if !g.note.is_empty() {
                what.push_str(&format!(" ({})", g.note));
            }
            t.push_str(&format!("| `{}.png` | {what} | {} s |\n", g.name, g.at));
        }
        t
    }
}

/// Checks a golden's name: lowercase letters, digits and dashes (it names a file and a test).
pub fn check_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name.starts_with(|c: char| c.is_ascii_lowercase() || c.is_ascii_digit())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
    if !ok {
        bail!(
            "golden name must be 1 to 64 lowercase letters, digits and dashes, starting with a \
             letter or digit (got `{name}`)"
        );
    }
    Ok(())
}
