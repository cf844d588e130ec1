//! The analysis commands: `zero-dynamics`, `poincare`, `basin`, `tune-pd`, `crosscheck`.

use crate::args::{MpcFlags, parse_dims, parse_pair};
use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};
use walker_sim::Scenario;
use walker_sim::control::stability::basin::BasinSpec;
use walker_sim::files;
use walker_sim::poincare::PoincareRequest;
use walker_sim::tune::TuneRequest;

#[derive(Args, Debug, Clone, Default)]
pub struct CrosscheckArgs {
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// 100 random states instead of 1000 for the instantaneous checks (and 5 steps, not 10,
    /// for a walker with feet; 4 strides, not 10, for a running gait).
    #[arg(long)]
    pub quick: bool,
    /// The robot: a name or a robot file (default: RABBIT); a walker with feet (`feet7`,
    /// `rabbit-feet`) is checked on its shipped gait.
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub robot: Option<PathBuf>,
    /// The gait of a walker with feet (default: the robot's shipped gait), or a running
    /// gait (`"kind": "run"`): the floating twin runs it beside the exact run.
    #[arg(long, value_name = "FILE")]
    pub gait: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct StrideDirectionArgs {
    /// Gait files (default: every gait of assets/gaits/).
    #[arg(long)]
    pub gait: Vec<PathBuf>,
    /// The robot of the controller's model: a name, a robot file or a parameter file
    /// (default: RABBIT).
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub params: Option<PathBuf>,
    /// K_P the closed loops are judged with (default 5, the book's §7.4).
    #[arg(long, allow_hyphen_values = true, default_value_t = 5.0)]
    pub stride_kp: f64,
    /// K_I (default 2).
    #[arg(long, allow_hyphen_values = true, default_value_t = 2.0)]
    pub stride_ki: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ZeroDynamicsArgs {
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// The robot: a name, a robot file or a parameter file (default: RABBIT).
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub params: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Plot V_zero(θ) and ρ(ζ) with its fixed point to this PNG, or to stdout with `-` (the
    /// report then goes to stderr).
    #[arg(long)]
    pub png: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct PoincareArgs {
    /// Controller: ctpd | ctpd-sat | mpc | power | mpc-plus | power-plus.
    #[arg(long, default_value = "ctpd")]
    pub controller: String,
    /// Multiplies the plant's torso mass, in (0, 50] (the controller keeps the nominal model).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub torso_mass_scale: f64,
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// The robot: a name, a robot file or a parameter file (default: RABBIT).
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub params: Option<PathBuf>,
    /// Jacobian method: variational, stencil (thesis 6.2–6.3) or both.
    #[arg(long, default_value = "both")]
    pub method: String,
    #[command(flatten)]
    pub mpc: MpcFlags,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct BasinArgs {
    /// Scenario file (assets/scenarios/*.toml): its controller, gait, parameters, plant
    /// error, pushes, noise, layers and offsets (the swept offsets add to its own); the flags
    /// below override it. Its `steps` is not used: `--steps` says when a run counts as walking.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Controller: ctpd | ctpd-sat | mpc | power | mpc-plus | power-plus (default: the scenario's, else
    /// ctpd-sat).
    #[arg(long)]
    pub controller: Option<String>,
    /// Gait file (default: the scenario's, else the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// The robot: a name, a robot file or a parameter file (default: the scenario's, else
    /// RABBIT).
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub params: Option<PathBuf>,
    /// Multiplies the plant's torso mass, in (0, 50] (default: the scenario's, else 1).
    #[arg(long, allow_hyphen_values = true)]
    pub torso_mass_scale: Option<f64>,
    /// Grid points along q5 x along q5', from 2x2 to 1000x1000.
    #[arg(long, default_value = "21x21", allow_hyphen_values = true)]
    pub grid: String,
    /// q5 offsets swept, rad: a,b (finite, a < b).
    #[arg(long, default_value = "-0.2,0.2", allow_hyphen_values = true)]
    pub q5_range: String,
    /// q5' offsets swept, rad/s: a,b (finite, a < b).
    #[arg(long, default_value = "-1.5,1.5", allow_hyphen_values = true)]
    pub dq5dot_range: String,
    /// Steps after which a run counts as walking, 1..=1000.
    #[arg(long, allow_hyphen_values = true, default_value_t = 6)]
    pub steps: usize,
    /// Heatmap PNG, or stdout with `-` (the report then goes to stderr).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Every cell as CSV, or stdout with `-` (the report then goes to stderr).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Let the stance foot pull on the ground (a pin, as the thesis' simulations treat it).
    #[arg(long)]
    pub pinned_foot: bool,
    #[command(flatten)]
    pub mpc: MpcFlags,
}

impl BasinArgs {
    /// The scenario swept: `--scenario` (or the default with `ctpd-sat`), the flags over it.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = match &self.scenario {
            Some(path) => Scenario::load(path)?,
            None => Scenario {
                controller: "ctpd-sat".into(),
                ..Scenario::default()
            },
        };
        if let Some(c) = &self.controller {
            s.controller = c.clone();
        }
        if let Some(g) = &self.gait {
            s.gait = Some(g.clone());
        }
        if let Some(p) = &self.params {
            s.params = Some(p.clone());
        }
        if let Some(x) = self.torso_mass_scale {
            s.torso_mass_scale = x;
        }
        s.pinned_stance_foot |= self.pinned_foot;
        s.mpc = self.mpc.options(&s.mpc)?;
        s.validate()?;
        Ok(s)
    }
}

#[derive(Args, Debug)]
pub struct TunePdArgs {
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// Starting gains Kp = Kd = diag(s, s, s, s), s > 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 20.0)]
    pub start: f64,
    /// Increment tried on each gain, > 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 10.0)]
    pub delta: f64,
    /// At most this many sweeps, 1..=1000.
    #[arg(long, allow_hyphen_values = true, default_value_t = 30)]
    pub max_sweeps: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Prints `report` as pretty JSON or as its text.
fn print<R: serde::Serialize + std::fmt::Display>(
    report: &R,
    json: bool,
    out: &mut dyn Write,
) -> Result<()> {
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(report)?)?;
    } else {
        write!(out, "{report}")?;
    }
    Ok(())
}

/// Where an analysis writes an output (`--png`, `--csv`): a file, or stdout with `-`.
enum Sink<'a> {
    File(&'a Path),
    Stdout,
}

impl<'a> Sink<'a> {
    fn of(path: &'a Path) -> Sink<'a> {
        if path.as_os_str() == "-" {
            Sink::Stdout
        } else {
            Sink::File(path)
        }
    }
}

/// The outputs of an analysis, checked before it runs: every file writable, and stdout
/// claimed by at most one of them and `--json` (one line naming both otherwise). Returns
/// whether an output goes to stdout (the report then goes to stderr).
fn check_outputs(outputs: &[(&str, &Option<PathBuf>)], json: bool) -> Result<bool> {
    let mut on_stdout: Vec<&str> = Vec::new();
    for (what, path) in outputs {
        match path.as_deref().map(Sink::of) {
            Some(Sink::File(p)) => files::check_writable(what, p)?,
            Some(Sink::Stdout) => on_stdout.push(what),
            None => {}
        }
    }
    if json && let Some(a) = on_stdout.first() {
        bail!("{a} - and --json would both write to stdout; give {a} a file name");
    }
    if let [a, b, ..] = on_stdout.as_slice() {
        bail!("{a} - and {b} - would both write to stdout; give {a} a file name");
    }
    Ok(!on_stdout.is_empty())
}

/// Writes an output for `what` (`--png`, `--csv`): atomically to its file, or to stdout.
fn write_output(
    what: &str,
    path: &Path,
    bytes: walker_sim::Result<Vec<u8>>,
    out: &mut dyn Write,
) -> Result<()> {
    let bytes = bytes.map_err(|e| anyhow::anyhow!("{what} {}: {e}", path.display()))?;
    match Sink::of(path) {
        Sink::File(p) => Ok(files::write_atomic(what, p, &bytes)?),
        Sink::Stdout => {
            out.write_all(&bytes)?;
            Ok(out.flush()?)
        }
    }
}

/// `walker zero-dynamics`.
pub fn zero_dynamics(a: &ZeroDynamicsArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let gait = walker_sim::inputs::gait(a.gait.as_deref())?;
    let model = walker_sim::inputs::model(a.params.as_deref())?;
    let report_to_stderr = check_outputs(&[("--png", &a.png)], a.json)?;
    let (zd, report) = walker_sim::zero_dynamics::analyse(&model, &gait)?;
    if let Some(path) = &a.png {
        let png = walker_sim::zero_dynamics::figure_png(&zd, &gait.name);
        write_output("--png", path, png, out)?;
    }
    print(&report, a.json, if report_to_stderr { err } else { out })
}

/// `walker stride-direction`.
pub fn stride_direction(a: &StrideDirectionArgs, out: &mut dyn Write) -> Result<()> {
    let model = walker_sim::inputs::model(a.params.as_deref())?;
    let paths = if a.gait.is_empty() {
        walker_sim::library::GaitLibrary::scan(Path::new(walker_sim::library::DEFAULT_DIR)).files
    } else {
        a.gait.clone()
    };
    if paths.is_empty() {
        bail!("no gait files (give --gait, or run from the repository with assets/gaits/)");
    }
    let gaits = paths
        .iter()
        .map(|p| walker_sim::inputs::gait(Some(p)))
        .collect::<walker_sim::Result<Vec<_>>>()?;
    print(
        &walker_sim::stride::directions(&model, &gaits, a.stride_kp, a.stride_ki)?,
        a.json,
        out,
    )
}

/// The flags of `walker poincare` given that only RABBIT's walking map reads: its controller,
/// plant error, method and MPC settings.
fn point_foot_poincare_flags(a: &PoincareArgs) -> Vec<&'static str> {
    let mut given = a.mpc.given();
    if a.controller != "ctpd" {
        given.push("--controller");
    }
    if a.torso_mass_scale != 1.0 {
        given.push("--torso-mass-scale");
    }
    if a.method != "both" {
        given.push("--method");
    }
    given
}

/// `walker poincare`.
pub fn poincare(a: &PoincareArgs, out: &mut dyn Write) -> Result<()> {
    if let Some(path) = a.gait.as_deref()
        && walker_sim::running::is_running_gait(path)
    {
        let mut unused = point_foot_poincare_flags(a);
        if a.params.is_some() {
            unused.push("--robot/--params");
        }
        if !unused.is_empty() {
            bail!(
                "{} not yet for a running gait ({}: --gait and --json are)",
                unused.join(", "),
                path.display()
            );
        }
        let model = walker_sim::physics::Model::rabbit();
        let gait = walker_sim::running::load_gait(&model, path)?;
        return print(&walker_sim::running::poincare(&model, &gait)?, a.json, out);
    }
    if let Some(model) = walker_sim::feet::footed_robot(a.params.as_deref())? {
        let unused = point_foot_poincare_flags(a);
        if !unused.is_empty() {
            bail!(
                "{} not yet for a robot with feet (robot `{}`: --gait and --json are)",
                unused.join(", "),
                model.name
            );
        }
        let gait = walker_sim::feet::load_gait(&model, a.gait.as_deref())?;
        let report = walker_sim::feet::poincare(&model, &gait)?;
        return print(&report, a.json, out);
    }
    let request = PoincareRequest {
        controller: a.controller.clone(),
        torso_mass_scale: a.torso_mass_scale,
        plant: Default::default(),
        gait: a.gait.clone(),
        params: a.params.clone(),
        method: a.method.parse()?,
        mpc: a.mpc.options(&Default::default())?,
    };
    print(&walker_sim::poincare::poincare(&request)?, a.json, out)
}

/// `walker basin`.
pub fn basin(a: &BasinArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<()> {
    let (nx, ny) = parse_dims(&a.grid, "--grid", "41x41")?;
    let spec = BasinSpec {
        q5_range: parse_pair(&a.q5_range, "--q5-range")?,
        dq5dot_range: parse_pair(&a.dq5dot_range, "--dq5dot-range")?,
        nx,
        ny,
        steps: a.steps,
    };
    let scenario = a.scenario()?;
    let report_to_stderr = check_outputs(&[("--csv", &a.csv), ("--png", &a.png)], a.json)?;
    let bar = indicatif::ProgressBar::new((nx * ny) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "basin {bar:40} {pos}/{len} cells  {elapsed} (eta {eta})",
        )
        .expect("valid template"),
    );
    let (basin, report) = walker_sim::basin::basin(&scenario, &spec, &|| bar.inc(1))?;
    bar.finish_and_clear();
    if let Some(path) = &a.csv {
        let csv = walker_sim::basin::cells_csv(&basin).into_bytes();
        write_output("--csv", path, Ok(csv), out)?;
    }
    if let Some(path) = &a.png {
        let png = walker_sim::basin::figure_png(&basin, &scenario.controller);
        write_output("--png", path, png, out)?;
    }
    print(&report, a.json, if report_to_stderr { err } else { out })
}

/// `walker tune-pd`: each sweep on stderr as it is found (not with `--json`).
pub fn tune_pd(a: &TunePdArgs, out: &mut dyn Write) -> Result<()> {
    let request = TuneRequest {
        gait: a.gait.clone(),
        start: a.start,
        delta: a.delta,
        max_sweeps: a.max_sweeps,
    };
    let report = walker_sim::tune::tune_pd(&request, &mut |s| {
        if !a.json {
            eprintln!("{s}");
        }
    })?;
    print(&report, a.json, out)
}

/// `walker crosscheck`: exit 2 when a metric is outside its tolerance.
pub fn crosscheck(a: &CrosscheckArgs, out: &mut dyn Write) -> Result<()> {
    let report =
        walker_sim::crosscheck::crosscheck_robot(a.robot.as_deref(), a.gait.as_deref(), a.quick)?;
    print(&report, a.json, out)?;
    if report.failed > 0 {
        bail!(
            "crosscheck: {} of {} metrics outside their tolerance",
            report.failed,
            report.metrics.len()
        );
    }
    Ok(())
}
