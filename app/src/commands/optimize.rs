//! `walker optimize`: HZD gait design (thesis 3.66) from the command line; progress on
//! stderr, the design report on stdout.

use anyhow::{Context, Result};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use walker_sim::control::design::{COST_UNIT, DesignSpec};
use walker_sim::design::DesignRequest;

#[derive(Args, Debug, Clone)]
pub struct OptimizeArgs {
    /// Average walking rate (3.58), m/s, in (0, 5].
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.8)]
    pub speed: f64,
    /// Step length (3.60), m, in (0.05, 1.2); `free` leaves it to the optimiser.
    #[arg(long, default_value = "0.4", allow_hyphen_values = true)]
    pub step_length: String,
    /// Friction coefficient of the stance and impact cones (3.55), in (0, 5].
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.6)]
    pub mu: f64,
    /// Hip torque limit (3.65), N m, in (0, 10000] (default 75; a running design's: 100,
    /// in [1, 1000]).
    #[arg(long, allow_hyphen_values = true)]
    pub hip_limit: Option<f64>,
    /// Knee torque limit (3.65), N m, in (0, 10000] (default 50; a running design's: 100,
    /// in [1, 1000]).
    #[arg(long, allow_hyphen_values = true)]
    pub knee_limit: Option<f64>,
    /// Least stance normal force along the step (3.56), N, in [0, 10000].
    #[arg(long, allow_hyphen_values = true, default_value_t = 50.0)]
    pub min_normal_force: f64,
    /// Least hip height (book 6.116), m, in [0, 0.8).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.6)]
    pub min_hip_height: f64,
    /// Swing-foot clearance at mid-step, m, in [0, 0.3).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.04)]
    pub swing_clearance: f64,
    /// Largest torso lean |q5| along the step, rad, in (0, 1.5) (an upright-torso
    /// preference; unbounded if not given).
    #[arg(long, allow_hyphen_values = true)]
    pub max_torso_lean: Option<f64>,
    /// Phase intervals for the sampled constraints and the integrals, 8..=400.
    #[arg(long, allow_hyphen_values = true, default_value_t = 40)]
    pub samples: usize,
    /// Start from this gait's coefficients and fixed point instead of thesis (3.67)/(3.68).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// The robot: a name, a robot file or a parameter file (default: RABBIT).
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub params: Option<PathBuf>,
    /// Write the designed gait here (only when the design converged).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Name of the designed gait.
    #[arg(long)]
    pub name: Option<String>,
    /// SQP iteration limit, 1..=10000.
    #[arg(long, allow_hyphen_values = true, default_value_t = 200)]
    pub max_iterations: usize,
    /// Print one JSON object on stdout (progress still goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Stop after the design on `--samples`; by default it is refined on twice as many.
    #[arg(long)]
    pub no_refine: bool,
    /// A robot with feet: a flat-footed gait (book §10.7), no toe roll.
    #[arg(long)]
    pub flat_footed: bool,
    /// A robot with feet: the stance ankle's law while flat (book §10.4, §11.2).
    #[arg(long, value_enum)]
    pub ankle_law: Option<AnkleLawArg>,
    /// A robot with feet, `--ankle-law fri`: the FRI's path, `START,END` in m from the toe,
    /// linear in θ_a (book §11.4: -0.23,-0.08).
    #[arg(long, allow_hyphen_values = true, value_name = "START,END")]
    pub fri: Option<String>,
    /// A robot with feet: the least slope of the stride map (above 1: the unstable gait of
    /// book §10.8), in [0, 3].
    #[arg(long, allow_hyphen_values = true)]
    pub min_slope: Option<f64>,
    /// A robot with feet: the fraction of each torque limit the orbit may use, in (0, 1].
    #[arg(long, allow_hyphen_values = true)]
    pub torque_margin: Option<f64>,
    /// A running gait (book §9.5, §9.8.2.4) for RABBIT, from `--from` or the shipped running
    /// gait nearest to `--speed`; reads `--speed`, `--hip-limit`, `--knee-limit` (100 N m
    /// unless given), `--friction-ratio`, `--max-iterations` is not used.
    #[arg(long)]
    pub run: bool,
    /// A running gait: the largest stance friction ratio |F_T|/F_N, in [0.05, 2] (default 0.6;
    /// the book's 0.7 less a margin to the μ 0.6 of the simulations).
    #[arg(long, allow_hyphen_values = true)]
    pub friction_ratio: Option<f64>,
}

/// `--ankle-law`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnkleLawArg {
    /// (10.74): the momentum tracks a Bézier ζ_a* at the rate k_a.
    ConvergenceRate,
    /// §10.4.2: a torque of θ_a alone, shaping the potential energy.
    Shaping,
    /// (11.8): the FRI follows --fri.
    Fri,
}

impl OptimizeArgs {
    /// The design these flags ask for.
    pub fn request(&self) -> Result<DesignRequest> {
        let step_length = match self.step_length.as_str() {
            "free" => None,
            s => Some(s.parse::<f64>().ok().with_context(|| {
                format!("--step-length must be a number of metres or `free` (got `{s}`)")
            })?),
        };
        let spec = DesignSpec {
            speed: self.speed,
            step_length,
            mu: self.mu,
            hip_limit: self.hip_limit.unwrap_or(75.0),
            knee_limit: self.knee_limit.unwrap_or(50.0),
            min_normal_force: self.min_normal_force,
            min_hip_height: self.min_hip_height,
            swing_clearance: self.swing_clearance,
            max_torso_lean: self.max_torso_lean,
            samples: self.samples,
        };
        Ok(DesignRequest {
            spec,
            from: self.from.clone(),
            params: self.params.clone(),
            out: self.out.clone(),
            name: self.name.clone(),
            max_iterations: self.max_iterations,
            refine: !self.no_refine,
        })
    }
}

/// Runs the design; returns whether it converged (the exit code is 1 otherwise).
pub fn optimize(a: &OptimizeArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<bool> {
    if a.run {
        return optimize_run(a, out, err);
    }
    if a.friction_ratio.is_some() {
        anyhow::bail!("--friction-ratio only for a running gait (give --run)");
    }
    if let Some(model) = walker_sim::feet::footed_robot(a.params.as_deref())? {
        return optimize_feet(a, &model, out, err);
    }
    let feet_only: Vec<&str> = [
        ("--flat-footed", a.flat_footed),
        ("--ankle-law", a.ankle_law.is_some()),
        ("--fri", a.fri.is_some()),
        ("--min-slope", a.min_slope.is_some()),
        ("--torque-margin", a.torque_margin.is_some()),
    ]
    .iter()
    .filter(|(_, given)| *given)
    .map(|(name, _)| *name)
    .collect();
    if !feet_only.is_empty() {
        anyhow::bail!(
            "{} only for a robot with feet (give --robot feet7 or rabbit-feet)",
            feet_only.join(", ")
        );
    }
    let request = a.request()?;
    if let Some(path) = &request.out {
        walker_sim::files::check_writable("--out", path)?;
    }
    // The header comes with the first iteration, after every input has been accepted (a
    // rejected input is one line on stderr).
    let mut header = true;
    let mut stage = request.spec.samples;
    let result = walker_sim::design::optimize(&request, &mut |samples, p| {
        if a.quiet {
            return;
        }
        if std::mem::take(&mut header) {
            let _ = writeln!(err, "designing from the {}", request.start());
            let _ = writeln!(
                err,
                " iter          cost  max violation      step   penalty"
            );
        }
        if samples != stage {
            stage = samples;
            let _ = writeln!(err, "refining on {samples} phase samples");
        }
        let _ = writeln!(
            err,
            "{:5} {:13.4} {:14.3e} {:9.2e} {:9.1e}",
            p.iteration,
            p.cost * COST_UNIT,
            p.violation,
            p.step,
            p.penalty
        );
    })?;
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&result.report)?)?;
    } else {
        write!(out, "{}", result.report)?;
    }
    Ok(result.report.converged)
}

/// A walker with feet: book §10.5's design ([`walker_sim::feet::optimize`]). It reads
/// `--speed`, `--mu`, `--min-hip-height`, `--samples` (half of it in each phase),
/// `--max-iterations`, `--name`, `--out`, `--json`, `--quiet`, `--from` (a gait with feet
/// for the robot: its kind, a roll or not and its ankle law, unless the flags say otherwise)
/// and the feet-only flags; the point-foot design's other flags (step length, hip and knee
/// limits: the robot file's torque limits hold) are refused when given.
fn optimize_feet(
    a: &OptimizeArgs,
    model: &walker_sim::physics::feet::Feet,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<bool> {
    let unused: Vec<&str> = [
        ("--step-length", a.step_length != "0.4"),
        ("--hip-limit", a.hip_limit.is_some()),
        ("--knee-limit", a.knee_limit.is_some()),
        ("--min-normal-force", a.min_normal_force != 50.0),
        ("--swing-clearance", a.swing_clearance != 0.04),
        ("--max-torso-lean", a.max_torso_lean.is_some()),
        ("--no-refine", a.no_refine),
    ]
    .iter()
    .filter(|(_, given)| *given)
    .map(|(name, _)| *name)
    .collect();
    if !unused.is_empty() {
        anyhow::bail!(
            "{} not yet for a robot with feet (robot `{}`; its torque limits are its file's)",
            unused.join(", "),
            model.name
        );
    }
    if !(a.speed > 0.0 && a.speed <= 3.0) {
        anyhow::bail!(
            "--speed must be in (0, 3] m/s for a robot with feet (got {})",
            a.speed
        );
    }
    if !(a.mu > 0.0 && a.mu <= 5.0) {
        anyhow::bail!("--mu must be in (0, 5] (got {})", a.mu);
    }
    if !(a.min_hip_height >= 0.0 && a.min_hip_height < 2.0) {
        anyhow::bail!(
            "--min-hip-height must be in [0, 2) m (got {})",
            a.min_hip_height
        );
    }
    if !(8..=400).contains(&a.samples) || !(1..=10000).contains(&a.max_iterations) {
        anyhow::bail!("--samples must be in 8..=400 and --max-iterations in 1..=10000");
    }
    if let Some(path) = &a.out {
        walker_sim::files::check_writable("--out", path)?;
    }
    use walker_sim::control::feet::AnkleLaw;
    let fri = match &a.fri {
        None => None,
        Some(text) => {
            let parts: Vec<Option<f64>> = text.split(',').map(|p| p.trim().parse().ok()).collect();
            match parts[..] {
                [Some(start), Some(end)]
                    if start.is_finite()
                        && end.is_finite()
                        && (-model.sole..=0.0).contains(&start)
                        && (-model.sole..=0.0).contains(&end) =>
                {
                    Some((start, end))
                }
                _ => anyhow::bail!(
                    "--fri must be START,END in m from the toe, each in [{:.3}, 0] (robot `{}`'s \
                     sole; got `{text}`)",
                    -model.sole,
                    model.name
                ),
            }
        }
    };
    // A start of one's own: its kind (a roll or not, its law) unless the flags say otherwise.
    let start = a
        .from
        .as_deref()
        .map(|p| walker_sim::feet::load_gait(model, Some(p)))
        .transpose()?;
    let start_law = start.as_ref().map(|g| match g.ankle_law {
        AnkleLaw::ConvergenceRate => AnkleLawArg::ConvergenceRate,
        AnkleLaw::Shaping { .. } => AnkleLawArg::Shaping,
        AnkleLaw::Fri { .. } => AnkleLawArg::Fri,
    });
    let fri = fri.or(match start.as_ref().map(|g| &g.ankle_law) {
        Some(&AnkleLaw::Fri { start, end }) if a.ankle_law.is_none() => Some((start, end)),
        _ => None,
    });
    let flat_footed = a.flat_footed || start.as_ref().is_some_and(|g| !g.rolls());
    let law = match (a.ankle_law.or(start_law), fri) {
        (None | Some(AnkleLawArg::ConvergenceRate), None) => AnkleLaw::ConvergenceRate,
        (Some(AnkleLawArg::Shaping), None) => AnkleLaw::Shaping { torque: Vec::new() },
        (Some(AnkleLawArg::Fri), Some((start, end))) => AnkleLaw::Fri { start, end },
        (Some(AnkleLawArg::Fri), None) => anyhow::bail!("--ankle-law fri needs --fri START,END"),
        (_, Some(_)) => anyhow::bail!("--fri is for --ankle-law fri"),
    };
    let min_slope = a.min_slope.unwrap_or(0.0);
    if !(0.0..=3.0).contains(&min_slope) {
        anyhow::bail!("--min-slope must be in [0, 3] (got {min_slope})");
    }
    let torque_margin = a.torque_margin.unwrap_or(1.0);
    if !(torque_margin > 0.0 && torque_margin <= 1.0) {
        anyhow::bail!("--torque-margin must be in (0, 1] (got {torque_margin})");
    }
    let spec = walker_sim::control::feet::design::DesignSpec {
        speed: a.speed,
        mu: a.mu,
        min_hip_height: a.min_hip_height,
        roll: !flat_footed,
        law,
        min_slope,
        // A flat-footed gait's stability comes from its impact alone (book §11.4: δ_FRI² is
        // close to 1), so its slope is allowed nearer 1.
        max_slope: if min_slope > 0.8 {
            3.0
        } else if flat_footed {
            0.95
        } else {
            0.8
        },
        torque_margin,
        // Half the point-foot default: the orbit is sampled in each of two phases.
        samples: (a.samples / 2).clamp(8, 200),
        ..Default::default()
    };
    let mut header = true;
    let from = a
        .from
        .as_deref()
        .map_or("a stick figure".to_string(), |p| p.display().to_string());
    let report = walker_sim::feet::optimize(
        model,
        &spec,
        start,
        a.max_iterations,
        a.name.as_deref(),
        &mut |p| {
            if a.quiet {
                return;
            }
            if std::mem::take(&mut header) {
                let _ = writeln!(
                    err,
                    "designing a gait with feet for `{}` from {from}",
                    model.name
                );
                let _ = writeln!(err, " iter          cost  max violation      step");
            }
            let _ = writeln!(
                err,
                "{:5} {:13.4} {:14.3e} {:9.2e}",
                p.iteration,
                p.cost * 100.0,
                p.violation,
                p.step
            );
        },
    )?;
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        write!(out, "{report}")?;
    }
    if let Some(path) = a.out.as_ref().filter(|_| report.converged) {
        walker_sim::files::write_atomic("--out", path, report.gait.to_json().as_bytes())?;
        writeln!(err, "wrote {}", path.display())?;
    }
    Ok(report.converged)
}

/// A running gait (`--run`): [`walker_sim::running::optimize`]. The walking design's flags
/// that a running design does not read are refused when given.
fn optimize_run(a: &OptimizeArgs, out: &mut dyn Write, err: &mut dyn Write) -> Result<bool> {
    use walker_sim::control::running::design::RunDesignSpec;
    let defaults = OptimizeArgs::parse_defaults();
    let unused: Vec<&str> = [
        ("--step-length", a.step_length != defaults.step_length),
        ("--mu", a.mu != defaults.mu),
        (
            "--min-normal-force",
            a.min_normal_force != defaults.min_normal_force,
        ),
        (
            "--min-hip-height",
            a.min_hip_height != defaults.min_hip_height,
        ),
        (
            "--swing-clearance",
            a.swing_clearance != defaults.swing_clearance,
        ),
        ("--max-torso-lean", a.max_torso_lean.is_some()),
        ("--samples", a.samples != defaults.samples),
        ("--robot", a.params.is_some()),
        ("--no-refine", a.no_refine),
        ("--flat-footed", a.flat_footed),
        ("--ankle-law", a.ankle_law.is_some()),
        ("--fri", a.fri.is_some()),
        ("--min-slope", a.min_slope.is_some()),
        ("--torque-margin", a.torque_margin.is_some()),
        (
            "--max-iterations",
            a.max_iterations != defaults.max_iterations,
        ),
    ]
    .iter()
    .filter(|(_, given)| *given)
    .map(|(n, _)| *n)
    .collect();
    if !unused.is_empty() {
        anyhow::bail!("{} not for a running design (--run)", unused.join(", "));
    }
    let base = RunDesignSpec::default();
    // A running design's limits are the book's 100 N m unless the flags are given.
    let spec = RunDesignSpec {
        speed: a.speed,
        hip_limit: a.hip_limit.unwrap_or(base.hip_limit),
        knee_limit: a.knee_limit.unwrap_or(base.knee_limit),
        max_friction_ratio: a.friction_ratio.unwrap_or(base.max_friction_ratio),
        // As the shipped library: the torso lands at its angle whatever the take-off speed,
        // to first order (docs/running-design.md).
        max_torso_per_rate: Some(0.002),
        ..base
    };
    let request = walker_sim::running::RunDesignRequest {
        spec,
        from: a.from.clone(),
        out: a.out.clone(),
        name: a.name.clone(),
    };
    if let Some(path) = &request.out {
        walker_sim::files::check_writable("--out", path)?;
    }
    let mut header = true;
    let report = walker_sim::running::optimize(&request, &mut |p| {
        if a.quiet {
            return;
        }
        if std::mem::take(&mut header) {
            let _ = writeln!(err, " iter          cost  max violation      step");
        }
        let _ = writeln!(
            err,
            "{:5} {:13.4} {:14.3e} {:9.2e}",
            p.iteration, p.cost, p.violation, p.step
        );
    })?;
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        write!(out, "{report}")?;
    }
    Ok(report.converged)
}

impl OptimizeArgs {
    /// The flags' defaults, to tell a flag given from one left alone.
    fn parse_defaults() -> OptimizeArgs {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrap {
            #[command(flatten)]
            args: OptimizeArgs,
        }
        Wrap::parse_from(["optimize"]).args
    }
}
