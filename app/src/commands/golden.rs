//! `walker golden add`: from a saved run to a screenshot regression test in one command.

use crate::goldens::{self, FPS, Golden, Registry, SIZE};
use crate::viewer::{self, Headless};
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use walker_sim::control::Scenario;

#[derive(Args, Debug)]
pub struct GoldenArgs {
    #[command(subcommand)]
    pub action: GoldenAction,
}

#[derive(Subcommand, Debug)]
pub enum GoldenAction {
    /// Render a scenario's frame at a time, write screenshots/NAME.png and register it in
    /// screenshots/goldens.toml (tests/screenshots.rs and the README table pick it up). Run
    /// from the repository root; a scenario from elsewhere is copied to
    /// assets/scenarios/NAME.toml.
    Add(AddArgs),
}

#[derive(Args, Debug)]
pub struct AddArgs {
    /// The golden's name: lowercase letters, digits, dashes.
    pub name: String,
    /// The scenario to render (a run saved from the window, say).
    #[arg(long, required_unless_present = "lesson")]
    pub scenario: Option<PathBuf>,
    /// Or a lesson (assets/lessons/*.toml): its scenario, views and captions.
    #[arg(long, conflicts_with = "scenario")]
    pub lesson: Option<PathBuf>,
    /// Simulated time of the frame, in [0, 3600] s.
    #[arg(long, allow_hyphen_values = true)]
    pub at: f64,
    /// Show the rapier twin.
    #[arg(long)]
    pub twin: bool,
    /// Teaching views to show (as `headless --overlay`).
    #[arg(long)]
    pub overlay: Option<String>,
    /// What the frame shows, for the README's table.
    #[arg(long, default_value = "")]
    pub note: String,
    /// Replace a golden (and a copied scenario) of the same name.
    #[arg(long)]
    pub force: bool,
}

pub fn golden(g: &GoldenArgs, out: &mut dyn Write) -> Result<()> {
    match &g.action {
        GoldenAction::Add(a) => add(a, Path::new("."), out),
    }
}

fn add(a: &AddArgs, root: &Path, out: &mut dyn Write) -> Result<()> {
    goldens::check_name(&a.name)?;
    if !(a.at.is_finite() && a.at >= 0.0 && a.at <= Headless::MAX_FROM) {
        bail!(
            "--at must be a time in [0, {}] s (got {})",
            Headless::MAX_FROM,
            a.at
        );
    }
    let mut registry = Registry::load(root)?;
    if registry.get(&a.name).is_some() && !a.force {
        bail!(
            "golden `{}` exists (screenshots/{}.png); --force replaces it",
            a.name,
            a.name
        );
    }
    let (lesson, views) =
        super::window::lesson_and_views(&a.lesson, &a.overlay, a.scenario.is_some())?;
    let scenario_file = match (&a.scenario, &lesson) {
        (Some(s), _) => s.clone(),
        (None, Some(l)) => l.scenario_path.clone(),
        (None, None) => bail!("give --scenario FILE or --lesson FILE"),
    };
    // A lesson golden names its lesson where the tests find it.
    let lesson_path = match &a.lesson {
        Some(p) => Some(inside_of(root, "assets/lessons", p).with_context(|| {
            format!(
                "--lesson {}: a golden's lesson must be in assets/lessons/",
                p.display()
            )
        })?),
        None => None,
    };
    let mut scenario = match &lesson {
        Some(l) => l.scenario.clone(),
        None => Scenario::load(&scenario_file)?,
    };
    // Where the registry will find the scenario: in assets/scenarios/ already, or a copy.
    let inside = inside_of(root, "assets/scenarios", &scenario_file);
    let copy = Path::new("assets/scenarios").join(format!("{}.toml", a.name));
    if inside.is_none() && root.join(&copy).exists() && !a.force {
        bail!(
            "{} exists; --force replaces it with a copy of {}",
            copy.display(),
            scenario_file.display()
        );
    }
    let golden_png = root.join(format!("screenshots/{}.png", a.name));
    walker_sim::files::check_writable("golden", &golden_png)?;
    // Render first: nothing is written if it fails.
    let frames =
        std::env::temp_dir().join(format!("walker-golden-{}-{}", std::process::id(), a.name));
    let _ = std::fs::remove_dir_all(&frames);
    let report = viewer::run_headless(
        scenario.clone(),
        Headless {
            frames: 1,
            fps: FPS,
            width: SIZE.0,
            height: SIZE.1,
            out: Some(frames.clone()),
            gif: None,
            apng: None,
            from: a.at,
            every: 1,
            twin: a.twin,
            progress: false,
            overlays: views,
            lesson,
        },
    )?;
    let png = report
        .written
        .first()
        .context("the render wrote no frame")?;
    let bytes = std::fs::read(png).with_context(|| format!("{}", png.display()))?;
    let _ = std::fs::remove_dir_all(&frames);
    let scenario_path = match inside {
        Some(rel) => rel,
        None => {
            scenario.name = a.name.clone();
            let at = root.join(&copy);
            let text = scenario.to_toml_at(&at).map_err(anyhow::Error::msg)?;
            walker_sim::files::write_atomic("scenario copy", &at, text.as_bytes())?;
            copy
        }
    };
    walker_sim::files::write_atomic("golden", &golden_png, &bytes)?;
    registry.insert(Golden {
        name: a.name.clone(),
        scenario: scenario_path.clone(),
        at: a.at,
        twin: a.twin,
        overlay: a.overlay.clone(),
        lesson: lesson_path,
        note: a.note.clone(),
    });
    registry.save(root)?;
    writeln!(
        out,
        "added golden `{}`: screenshots/{}.png ({} at t = {} s{}); tests/screenshots.rs checks it from now on",
        a.name,
        a.name,
        scenario_path.display(),
        a.at,
        if a.twin { ", twin" } else { "" }
    )?;
    Ok(())
}

/// `file` relative to the repository as `dir/...`, if it lies in `root/dir`.
fn inside_of(root: &Path, dir: &str, file: &Path) -> Option<PathBuf> {
    let (file, base) = (
        file.canonicalize().ok()?,
        root.join(dir).canonicalize().ok()?,
    );
    file.strip_prefix(&base)
        .ok()
        .map(|rel| Path::new(dir).join(rel))
}
