//! Command-line interface (the contract of ARCHITECTURE.md). Errors are one line on stderr
//! naming the bad input, exit code 2.

use crate::{analysis, atomic, bench, optimize, report, viewer};
use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;
use walker_control::Scenario;
use walker_control::mpc::MpcOptions;
use walker_control::scenario::PushSpec;

#[derive(Parser, Debug)]
#[command(
    name = "walker",
    version,
    about = "Underactuated planar bipedal walking: the five-link RABBIT walker"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario: per-step table, --csv with every sample, --json summary.
    Simulate(Box<SimulateArgs>),
    /// The performance table (medians of repeated timings).
    Bench(BenchArgs),
    /// The hybrid zero dynamics of a gait: V_zero, δ², ζ*, existence and stability.
    ZeroDynamics(ZeroDynamicsArgs),
    /// Fixed point and eigenvalues of the closed-loop stride-to-stride map.
    Poincare(PoincareArgs),
    /// Basin of attraction over q5, q5' offsets of the initial state (thesis 6.1).
    Basin(Box<BasinArgs>),
    /// The thesis' PD gain search (§3.6.1) on the Poincaré eigenvalues.
    TunePd(TunePdArgs),
    /// Open the window (the default without a subcommand).
    Window(Box<WindowArgs>),
    /// Render a scenario off-screen to numbered PNGs (the window's frames, deterministic).
    Headless(Box<HeadlessArgs>),
    /// The analytic plant against its rapier2d multibody twins, each metric with its tolerance.
    Crosscheck(CrosscheckArgs),
    /// HZD gait design (thesis 3.66): SQP over the Bézier coefficients; --out gait.json.
    /// Exit code 1 when the design is infeasible or does not converge.
    Optimize(Box<optimize::OptimizeArgs>),
}

#[derive(Args, Debug, Clone, Default)]
pub struct CrosscheckArgs {
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// 100 random states instead of 1000 for the instantaneous check.
    #[arg(long)]
    pub quick: bool,
}

/// The options shared by every command that runs the walker.
#[derive(Args, Debug, Clone, Default)]
pub struct RunArgs {
    /// Scenario file (assets/scenarios/*.toml); the flags below override it.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Gait file (default: the thesis gait, assets/gaits/thesis.json).
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Parameter file (default: RABBIT, assets/params/rabbit.toml).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Controller: ctpd | ctpd-sat | mpc | power | mpc-plus.
    #[arg(long)]
    controller: Option<String>,
    /// Steps to walk.
    #[arg(long)]
    steps: Option<usize>,
    /// Multiplies the plant's torso mass (the controller keeps the nominal model).
    #[arg(long, allow_hyphen_values = true)]
    torso_mass_scale: Option<f64>,
    /// Forward force on the torso COM (N) during --push-step.
    #[arg(long, allow_hyphen_values = true)]
    push: Option<f64>,
    /// The step during which --push acts (0 is the first).
    #[arg(long, default_value_t = 0)]
    push_step: usize,
    /// Multiplicative Gaussian torque noise (percent).
    #[arg(long, allow_hyphen_values = true)]
    noise: Option<f64>,
    /// Seed of the noise.
    #[arg(long)]
    seed: Option<u64>,
    /// Offset added to q5 of the initial pre-impact state (rad).
    #[arg(long, allow_hyphen_values = true)]
    dq5: Option<f64>,
    /// Offset added to q5' of the initial pre-impact state (rad/s).
    #[arg(long, allow_hyphen_values = true)]
    dq5dot: Option<f64>,
    /// Treat leaving the friction cone (mu = 0.6) as a fall.
    #[arg(long)]
    enforce_friction: bool,
    /// Let the stance foot pull on the ground (a pin): a negative normal force is not a fall.
    #[arg(long)]
    pinned_foot: bool,
    #[command(flatten)]
    mpc: MpcFlags,
}

/// The predictive controllers' options (thesis ch. 4 and beyond), shared by every command
/// that builds a controller.
#[derive(Args, Debug, Clone, Default)]
pub struct MpcFlags {
    /// MPC: number of optimised inputs N (thesis: 5).
    #[arg(long)]
    pub mpc_horizon: Option<usize>,
    /// MPC: predicted steps P >= N; inputs after N are held (thesis: P = N).
    #[arg(long)]
    pub mpc_prediction: Option<usize>,
    /// MPC: inner input of the prediction: zero (thesis) | u-star (feedback linearising, 4.4).
    #[arg(long)]
    pub mpc_inner: Option<String>,
    /// MPC: input sensitivities: thesis (4.7 as printed) | propagated (through the Euler steps).
    #[arg(long)]
    pub mpc_sensitivity: Option<String>,
    /// MPC: continue the prediction through the impact map.
    #[arg(long)]
    pub mpc_through_impact: bool,
    /// MPC: friction-cone and contact rows with this coefficient (0 removes them).
    #[arg(long, allow_hyphen_values = true)]
    pub mpc_friction_cone: Option<f64>,
    /// MPC: QP method: auto (active set, Clarabel when a row binds) | clarabel.
    #[arg(long)]
    pub mpc_qp: Option<String>,
}

impl MpcFlags {
    /// These flags as scenario overrides (on top of `base`).
    pub fn options(&self, base: &MpcOptions) -> Result<MpcOptions> {
        let mut m = base.clone();
        if let Some(n) = self.mpc_horizon {
            m.control_horizon = Some(n);
        }
        if let Some(p) = self.mpc_prediction {
            m.prediction_horizon = Some(p);
        }
        if let Some(v) = &self.mpc_inner {
            m.inner = Some(option_value("mpc-inner", "zero | u-star", v)?);
        }
        if let Some(v) = &self.mpc_sensitivity {
            m.sensitivity = Some(option_value("mpc-sensitivity", "thesis | propagated", v)?);
        }
        if self.mpc_through_impact {
            m.through_impact = Some(true);
        }
        if let Some(mu) = self.mpc_friction_cone {
            m.friction_cone = Some(mu);
        }
        if let Some(v) = &self.mpc_qp {
            m.qp = Some(option_value("mpc-qp", "auto | clarabel", v)?);
        }
        Ok(m)
    }
}

/// Parses a kebab-case option value with serde (the names the scenario file uses).
fn option_value<T: serde::de::DeserializeOwned>(
    flag: &str,
    accepted: &str,
    value: &str,
) -> Result<T> {
    serde_json::from_value(serde_json::Value::String(value.into()))
        .map_err(|_| anyhow::anyhow!("--{flag}: `{value}` is not one of {accepted}"))
}

impl RunArgs {
    /// The scenario file (or the default) with the flags applied.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = match &self.scenario {
            Some(path) => Scenario::load(path)?,
            None => Scenario::default(),
        };
        if let Some(g) = &self.gait {
            s.gait = Some(g.clone());
        }
        if let Some(p) = &self.params {
            s.params = Some(p.clone());
        }
        if let Some(c) = &self.controller {
            s.controller = c.clone();
        }
        if let Some(n) = self.steps {
            s.steps = n;
        }
        if let Some(x) = self.torso_mass_scale {
            s.torso_mass_scale = x;
        }
        if let Some(f) = self.push {
            s.push.push(PushSpec {
                force: f,
                vertical: 0.0,
                step: Some(self.push_step),
                start: None,
                end: None,
            });
        }
        if let Some(n) = self.noise {
            s.noise_percent = n;
        }
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if let Some(x) = self.dq5 {
            s.dq5 = x;
        }
        if let Some(x) = self.dq5dot {
            s.dq5dot = x;
        }
        if self.pinned_foot {
            s.pinned_stance_foot = true;
        }
        s.mpc = self.mpc.options(&s.mpc)?;
        s.enforce_friction |= self.enforce_friction;
        s.validate()?;
        Ok(s)
    }
}

#[derive(Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Write every sample (1 kHz) to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ZeroDynamicsArgs {
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Parameter file (default: RABBIT).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Plot V_zero(θ) and ρ(ζ) with its fixed point to this PNG.
    #[arg(long)]
    png: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct PoincareArgs {
    /// Controller: ctpd | ctpd-sat | mpc | power | mpc-plus.
    #[arg(long, default_value = "ctpd")]
    pub controller: String,
    /// Multiplies the plant's torso mass (the controller keeps the nominal model).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub torso_mass_scale: f64,
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// Parameter file (default: RABBIT).
    #[arg(long)]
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
    /// Controller: ctpd | ctpd-sat | mpc | power | mpc-plus.
    #[arg(long, default_value = "ctpd-sat")]
    pub controller: String,
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// Parameter file (default: RABBIT).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Multiplies the plant's torso mass.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub torso_mass_scale: f64,
    /// Grid points along q5 x along q5'.
    #[arg(long, default_value = "21x21")]
    pub grid: String,
    /// q5 offsets swept, rad: a,b.
    #[arg(long, default_value = "-0.2,0.2", allow_hyphen_values = true)]
    pub q5_range: String,
    /// q5' offsets swept, rad/s: a,b.
    #[arg(long, default_value = "-1.5,1.5", allow_hyphen_values = true)]
    pub dq5dot_range: String,
    /// Steps after which a run counts as walking.
    #[arg(long, default_value_t = 6)]
    pub steps: usize,
    /// Heatmap PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Every cell as CSV.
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

#[derive(Args, Debug)]
pub struct TunePdArgs {
    /// Gait file (default: the thesis gait).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// Starting gains Kp = Kd = diag(s, s, s, s).
    #[arg(long, default_value_t = 20.0)]
    pub start: f64,
    /// Increment tried on each gain.
    #[arg(long, default_value_t = 10.0)]
    pub delta: f64,
    /// At most this many sweeps.
    #[arg(long, default_value_t = 30)]
    pub max_sweeps: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug, Default)]
struct WindowArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Close after this many seconds and print frames/s and simulated/real time.
    #[arg(long)]
    exit_after: Option<f64>,
    /// Show the rapier2d twin as a ghost beside the analytic walker.
    #[arg(long)]
    twin: bool,
}

#[derive(Args, Debug)]
struct HeadlessArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Frames to render; frame i shows simulation time i / fps.
    #[arg(long, default_value_t = 60)]
    frames: u32,
    /// Frames per simulated second.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// Image size, WxH.
    #[arg(long, default_value = "1280x720")]
    size: String,
    /// Output directory (frame_00000.png, ...).
    #[arg(long)]
    out: PathBuf,
    /// Show the rapier2d twin as a ghost beside the analytic walker.
    #[arg(long)]
    twin: bool,
    /// Write every k-th frame only.
    #[arg(long, default_value_t = 1)]
    every: u32,
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Fewer repetitions (for a quick look; medians get noisier).
    #[arg(long)]
    quick: bool,
}

/// Runs the command line `args` (including the program name); returns the exit code.
pub fn run<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let text = e.render().to_string();
            let _ = if code == 0 {
                write!(out, "{text}")
            } else {
                // One line: clap's first line names the problem.
                writeln!(
                    err,
                    "{}",
                    text.lines().next().unwrap_or("invalid arguments")
                )
            };
            return code;
        }
    };
    match dispatch(cli, out, err) {
        Ok(code) => code,
        Err(e) => {
            let _ = writeln!(err, "error: {}", one_line(&e));
            2
        }
    }
}

fn one_line(e: &anyhow::Error) -> String {
    let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
    chain.join(": ").replace('\n', " ")
}

fn dispatch(cli: Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<i32> {
    match cli.command {
        Some(Command::Simulate(a)) => simulate(&a, out),
        Some(Command::Bench(b)) => bench::run(b.quick, out),
        Some(Command::ZeroDynamics(z)) => {
            analysis::zero_dynamics(&z.gait, &z.params, z.json, z.png.as_deref(), out)
        }
        Some(Command::Poincare(p)) => analysis::poincare(&p, out),
        Some(Command::Basin(b)) => analysis::basin(&b, out),
        Some(Command::TunePd(t)) => analysis::tune_pd(&t, out),
        Some(Command::Window(w)) => window(&w, out),
        Some(Command::Headless(h)) => headless(&h, out),
        Some(Command::Crosscheck(c)) => crosscheck(&c, out),
        Some(Command::Optimize(o)) => return Ok(if optimize::run(&o, out, err)? { 0 } else { 1 }),
        None => window(&WindowArgs::default(), out),
    }
    .map(|()| 0)
}

fn window(w: &WindowArgs, out: &mut dyn Write) -> Result<()> {
    let mut scenario = w.run.scenario()?;
    // The window opens on the thesis' contribution, the adaptive MPC (ARCHITECTURE).
    if w.run.controller.is_none() && w.run.scenario.is_none() {
        scenario.controller = "mpc".into();
    }
    // The window walks until the user stops it, unless told otherwise.
    scenario.steps = w.run.steps.unwrap_or(100_000);
    if let Some(s) = w.exit_after
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--exit-after must be a positive number of seconds (got {s})");
    }
    let stats = viewer::run_window(scenario, w.exit_after, w.twin)?;
    if w.exit_after.is_some() {
        writeln!(
            out,
            "window: {} frames in {:.1} s ({:.1} frames/s); simulated {:.2} s in {:.2} s of wall time ({:.2}x real time)",
            stats.frames,
            stats.wall_s,
            stats.frames as f64 / stats.wall_s.max(1e-9),
            stats.simulated_s,
            stats.wall_s,
            stats.simulated_s / stats.wall_s.max(1e-9)
        )?;
    }
    Ok(())
}

fn headless(h: &HeadlessArgs, out: &mut dyn Write) -> Result<()> {
    let scenario = h.run.scenario()?;
    let (width, height) = viewer::parse_size(&h.size)?;
    let opts = viewer::Headless {
        frames: h.frames,
        fps: h.fps,
        width,
        height,
        out: h.out.clone(),
        every: h.every,
        twin: h.twin,
    };
    let report = viewer::run_headless(scenario, opts)?;
    writeln!(
        out,
        "wrote {} frames ({width}x{height}) to {}; rendered {:.1} frames/s",
        report.written.len(),
        h.out.display(),
        report.fps
    )?;
    Ok(())
}

fn crosscheck(a: &CrosscheckArgs, out: &mut dyn Write) -> Result<()> {
    let metrics = walker_twin::crosscheck::run(&walker_physics::Model::rabbit(), a.quick);
    let failed = metrics.iter().filter(|m| !m.passed()).count();
    if a.json {
        let rows: Vec<serde_json::Value> = metrics
            .iter()
            .map(|m| {
                serde_json::json!({
                    "name": m.name,
                    "value": m.value,
                    "tolerance": m.tolerance,
                    "unit": m.unit,
                    "passed": m.passed(),
                    "why": m.why,
                })
            })
            .collect();
        let v = serde_json::json!({ "metrics": rows, "failed": failed });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        for m in &metrics {
            writeln!(
                out,
                "{} {}\n     {:.3e} {} (tolerance {:.1e}): {}",
                if m.passed() { "ok  " } else { "FAIL" },
                m.name,
                m.value,
                m.unit,
                m.tolerance,
                m.why
            )?;
        }
    }
    if failed > 0 {
        bail!(
            "crosscheck: {failed} of {} metrics outside their tolerance",
            metrics.len()
        );
    }
    Ok(())
}

fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let scenario = a.run.scenario()?;
    let setup = scenario.build()?;
    let mut controller = setup.controller;
    let mut timed = walker_control::controllers::Timed::new(controller.as_mut());
    let (traj, outcome) = setup.sim.run(&mut timed);
    let tick_us = timed.median_p99_us();
    if let Some(path) = &a.csv {
        atomic::write(path, report::samples_csv(&traj).as_bytes())
            .with_context(|| format!("--csv {}", path.display()))?;
    }
    if a.json {
        let v = report::summary_json(&scenario, &traj, &outcome, tick_us);
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        write!(out, "{}", report::step_table(&traj, &outcome))?;
    }
    if traj.samples.is_empty() {
        bail!("the simulation produced no samples");
    }
    Ok(())
}
