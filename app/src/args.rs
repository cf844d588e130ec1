//! The options several commands share: how to describe a run (`RunArgs`, turned into a
//! [`Scenario`]) and the predictive controllers' options (`MpcFlags`), and the parsers of
//! the composite values (`a,b`, `NxM`).

use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;
use walker_sim::Scenario;
use walker_sim::control::controllers::mpc::MpcOptions;
use walker_sim::control::scenario::PushSpec;

/// The options shared by every command that runs the walker.
#[derive(Args, Debug, Clone, Default)]
pub struct RunArgs {
    /// Scenario file (assets/scenarios/*.toml); the flags below override it.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Gait file (default: the thesis gait, assets/gaits/thesis.json).
    #[arg(long)]
    pub gait: Option<PathBuf>,
    /// The robot: a name (`rabbit`, assets/robots/NAME.toml), a robot file, or a five-link
    /// parameter file (default: RABBIT, thesis Table 2.1).
    #[arg(long = "robot", visible_alias = "params", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub params: Option<PathBuf>,
    /// Controller: ctpd | ctpd-sat | mpc | power | mpc-plus | power-plus.
    #[arg(long)]
    pub controller: Option<String>,
    /// Steps to walk, 1..=100000.
    #[arg(long, allow_hyphen_values = true)]
    pub steps: Option<usize>,
    /// Multiplies the plant's torso mass (the controller keeps the nominal model), in
    /// (0, 50]; the window and headless take [0.5, 3], their slider's range.
    #[arg(long, allow_hyphen_values = true)]
    torso_mass_scale: Option<f64>,
    /// Forward force on the torso COM (N, finite) during --push-step.
    #[arg(long, allow_hyphen_values = true)]
    push: Option<f64>,
    /// The step during which --push acts (0 is the first).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    push_step: usize,
    /// Multiplicative Gaussian torque noise (percent, >= 0; the window and headless take
    /// at most 100).
    #[arg(long, allow_hyphen_values = true)]
    noise: Option<f64>,
    /// Seed of the noise, 0..=2^64-1.
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Offset added to q5 of the initial pre-impact state (rad, finite; the window and
    /// headless take [-0.3, 0.3]).
    #[arg(long, allow_hyphen_values = true)]
    dq5: Option<f64>,
    /// Offset added to q5' of the initial pre-impact state (rad/s, finite; the window and
    /// headless take [-2, 2]).
    #[arg(long, allow_hyphen_values = true)]
    dq5dot: Option<f64>,
    /// Treat leaving the friction cone (mu = 0.6) as a fall.
    #[arg(long)]
    enforce_friction: bool,
    /// Let the stance foot pull on the ground (a pin): a negative normal force is not a fall.
    #[arg(long)]
    pinned_foot: bool,
    /// Stride-to-stride layer over the controller: off | pi (event-based PI control of the
    /// average walking rate, book §7.3: the gait's coefficients updated at each impact) |
    /// library (at each impact the library gait nearest the state, via a transition step) |
    /// library+pi (both: PI on whichever library gait the walker is on).
    #[arg(long)]
    stride: Option<String>,
    /// K_P of --stride pi (default 5, the book's §7.4).
    #[arg(long, allow_hyphen_values = true)]
    stride_kp: Option<f64>,
    /// K_I of --stride pi (default 2).
    #[arg(long, allow_hyphen_values = true)]
    stride_ki: Option<f64>,
    /// The walking rate --stride pi holds (m/s; default: the gait's own).
    #[arg(long, allow_hyphen_values = true)]
    speed_target: Option<f64>,
    /// Within the stride, turn the torso against a push: by the external torque about the
    /// stance foot, estimated from the state every tick ([lean] in a scenario for the rest).
    #[arg(long)]
    lean: bool,
    /// The largest torso turn of --lean (rad, 0..=1.2; default 0.8).
    #[arg(long, allow_hyphen_values = true)]
    lean_max: Option<f64>,
    /// How the controllers treat a phase s outside [0, 1]: extrapolate (the Bézier curves
    /// beyond the step, the default) | saturate (s held in [0, 1]).
    #[arg(long)]
    phase: Option<String>,
    #[command(flatten)]
    mpc: MpcFlags,
}

/// The predictive controllers' options (thesis ch. 4 and beyond), shared by every command
/// that builds a controller.
#[derive(Args, Debug, Clone, Default)]
pub struct MpcFlags {
    /// MPC: number of optimised inputs N, 1..=50 (thesis: 5).
    #[arg(long, allow_hyphen_values = true)]
    pub mpc_horizon: Option<usize>,
    /// MPC: predicted steps P, N..=1000; inputs after N are held (thesis: P = N).
    #[arg(long, allow_hyphen_values = true)]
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
    /// MPC: friction-cone and contact rows with this coefficient, >= 0 (0 removes them).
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

impl MpcFlags {
    /// The flags given, by name.
    pub fn given(&self) -> Vec<&'static str> {
        let set = [
            ("--mpc-horizon", self.mpc_horizon.is_some()),
            ("--mpc-prediction", self.mpc_prediction.is_some()),
            ("--mpc-inner", self.mpc_inner.is_some()),
            ("--mpc-sensitivity", self.mpc_sensitivity.is_some()),
            ("--mpc-through-impact", self.mpc_through_impact),
            ("--mpc-friction-cone", self.mpc_friction_cone.is_some()),
            ("--mpc-qp", self.mpc_qp.is_some()),
        ];
        set.iter().filter(|(_, s)| *s).map(|(n, _)| *n).collect()
    }
}

impl RunArgs {
    /// The flags given that only a point-foot run (RABBIT's shape) reads: a robot with feet
    /// refuses them rather than run without them.
    pub fn point_foot_flags(&self) -> Vec<&'static str> {
        let set = [
            ("--scenario", self.scenario.is_some()),
            ("--controller", self.controller.is_some()),
            ("--torso-mass-scale", self.torso_mass_scale.is_some()),
            ("--noise", self.noise.is_some()),
            ("--seed", self.seed.is_some()),
            ("--dq5", self.dq5.is_some()),
            ("--dq5dot", self.dq5dot.is_some()),
            ("--enforce-friction", self.enforce_friction),
            ("--pinned-foot", self.pinned_foot),
            ("--stride", self.stride.is_some()),
            ("--stride-kp", self.stride_kp.is_some()),
            ("--stride-ki", self.stride_ki.is_some()),
            ("--speed-target", self.speed_target.is_some()),
            ("--lean", self.lean),
            ("--lean-max", self.lean_max.is_some()),
            ("--phase", self.phase.is_some()),
        ];
        let mut given: Vec<&'static str> =
            set.iter().filter(|(_, s)| *s).map(|(n, _)| *n).collect();
        given.extend(self.mpc.given());
        given
    }

    /// `--push-step` given without `--push`.
    pub fn push_step_without_push(&self) -> bool {
        self.push.is_none() && self.push_step != 0
    }

    /// `--push` during `--push-step`, as a push on the torso's centre of mass (a robot with
    /// feet reads these two without a scenario).
    pub fn push_flags(&self) -> Vec<PushSpec> {
        self.push
            .map(|force| PushSpec {
                force,
                step: Some(self.push_step),
                ..PushSpec::default()
            })
            .into_iter()
            .collect()
    }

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
                ..PushSpec::default()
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
        if let Some(v) = &self.phase {
            s.phase = option_value("phase", "extrapolate | saturate", v)?;
        }
        if let Some(v) = &self.stride {
            s.stride.mode = option_value("stride", "off | pi | library | library+pi", v)?;
        }
        if let Some(k) = self.stride_kp {
            s.stride.kp = k;
        }
        if let Some(k) = self.stride_ki {
            s.stride.ki = k;
        }
        if let Some(v) = self.speed_target {
            s.stride.speed_target = Some(v);
        }
        s.lean.enabled |= self.lean;
        if let Some(v) = self.lean_max {
            s.lean.max = v;
        }
        s.enforce_friction |= self.enforce_friction;
        s.validate()?;
        Ok(s)
    }
}

/// Parses `a,b` (two numbers) for option `flag`.
pub fn parse_pair(s: &str, flag: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b] = parts.as_slice() else {
        bail!("{flag} must be two numbers a,b (got `{s}`)");
    };
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| anyhow::anyhow!("{flag} must be two numbers a,b (got `{s}`)"))
    };
    Ok((num(a)?, num(b)?))
}

/// Parses `NxM` for option `flag`, with `example` in the message.
pub fn parse_dims<T: std::str::FromStr>(s: &str, flag: &str, example: &str) -> Result<(T, T)> {
    let err = || anyhow::anyhow!("{flag} must look like {example} (got `{s}`)");
    let (a, b) = s.split_once(['x', 'X']).ok_or_else(err)?;
    Ok((
        a.trim().parse().map_err(|_| err())?,
        b.trim().parse().map_err(|_| err())?,
    ))
}

/// `--robot NAME|FILE`: a robot's name as its file in `assets/robots/` (an unknown name is an
/// error listing the robots), a path as is.
pub fn robot(value: &str) -> Result<PathBuf, String> {
    walker_sim::physics::robot::resolve(value)
}
