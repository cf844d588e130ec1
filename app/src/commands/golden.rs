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
    /// Render a registered golden's frame as its registry entry says (the window headless,
    /// or the browser page) into a PNG file: what tests/screenshots.rs compares.
    Render(RenderArgs),
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The golden's name in screenshots/goldens.toml.
    pub name: String,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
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
    /// The browser page of `walker serve` at `?at=T` instead of the window (headless
    /// Chromium; `--overlay all` opens the page's teaching views).
    #[arg(long, conflicts_with_all = ["twin", "lesson"])]
    pub page: bool,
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
        GoldenAction::Render(r) => {
            let root = Path::new(".");
            let registry = Registry::load(root)?;
            let Some(g) = registry.get(&r.name) else {
                bail!(
                    "no golden `{}` in {} (goldens: {})",
                    r.name,
                    goldens::REGISTRY,
                    registry
                        .golden
                        .iter()
                        .map(|g| g.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            };
            walker_sim::files::check_writable("--out", &r.out)?;
            let (lesson, views) = lesson_and_views(root, g)?;
            let scenario = match &lesson {
                Some(l) => l.scenario.clone(),
                None => Scenario::load(&root.join(&g.scenario))?,
            };
            let png = render(g, scenario, lesson, views)?;
            walker_sim::files::write_atomic("--out", &r.out, &png)?;
            writeln!(out, "wrote {}", r.out.display())?;
            Ok(())
        }
    }
}

/// A golden's lesson and teaching views, its paths relative to `root`.
fn lesson_and_views(
    root: &Path,
    g: &Golden,
) -> Result<(Option<viewer::lesson::Lesson>, viewer::Overlays)> {
    super::window::lesson_and_views(&g.lesson.as_ref().map(|l| root.join(l)), &g.overlay, false)
}

/// Renders a golden's frame: the window headless (Mesa's CPU Vulkan driver), or the page in
/// headless Chromium. PNG bytes.
fn render(
    g: &Golden,
    scenario: Scenario,
    lesson: Option<viewer::lesson::Lesson>,
    views: viewer::Overlays,
) -> Result<Vec<u8>> {
    if g.page {
        return goldens::page::render(scenario, g.at, g.overlay.is_some());
    }
    let frames =
        std::env::temp_dir().join(format!("walker-golden-{}-{}", std::process::id(), g.name));
    let _ = std::fs::remove_dir_all(&frames);
    // A walker with feet (`robot = "feet7"`): its own window and views (run_feet_headless
    // refuses the views it lacks).
    let feet = super::window::feet_scenario(scenario.clone())?;
    if feet.is_some() && (g.twin || lesson.is_some()) {
        bail!("a golden of a walker with feet has no twin or lesson yet");
    }
    let opts = Headless {
        frames: 1,
        fps: FPS,
        width: SIZE.0,
        height: SIZE.1,
        out: Some(frames.clone()),
        gif: None,
        apng: None,
        from: g.at,
        every: 1,
        twin: g.twin,
        progress: false,
        overlays: views,
        lesson,
    };
    let report = match feet {
        Some((robot, s)) => {
            viewer::run_feet_headless(super::window::feet_live_of(&robot, &s, None)?, opts)?
        }
        None => viewer::run_headless(scenario, opts)?,
    };
    let png = report
        .written
        .first()
        .context("the render wrote no frame")?;
    let bytes = std::fs::read(png).with_context(|| format!("{}", png.display()))?;
    let _ = std::fs::remove_dir_all(&frames);
    Ok(bytes)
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
    if a.page && a.overlay.as_deref().is_some_and(|o| o != "all") {
        bail!("--page: the page shows all its teaching views or none: --overlay all");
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
    let golden = Golden {
        name: a.name.clone(),
        scenario: scenario_file.clone(),
        at: a.at,
        twin: a.twin,
        page: a.page,
        overlay: a.overlay.clone(),
        lesson: lesson_path,
        note: a.note.clone(),
    };
    // Render first: nothing is written if it fails.
    let bytes = render(&golden, scenario.clone(), lesson, views)?;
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
        scenario: scenario_path.clone(),
        ..golden
    });
    registry.save(root)?;
    writeln!(
        out,
        "added golden `{}`: screenshots/{}.png ({} at t = {} s{}); tests/screenshots.rs checks it from now on",
        a.name,
        a.name,
        scenario_path.display(),
        a.at,
        if a.twin {
            ", twin"
        } else if a.page {
            ", the browser page"
        } else {
            ""
        }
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
