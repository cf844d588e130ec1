//! A sweep spec (`walker sweep SPEC.toml`): a base scenario, the swept push, and the axes
//! whose product (times the sampled points) is the list of runs.
//!
//! ```toml
//! base = "../scenarios/nominal.toml"   # any scenario file, relative to this spec's folder
//! steps = 15
//! [push]                 # the swept push (added to the base's own pushes)
//! step = 0
//! duration_s = 0.2
//! [[axis]]
//! field = "push.force"
//! from = -80.0
//! to = 80.0
//! count = 33             # a grid: `values = [...]`, or `from`/`to`/`count`
//! [[axis]]
//! field = "controller"
//! values = ["ctpd-sat", "mpc-plus"]
//! [[axis]]
//! field = "torso_mass_scale"
//! from = 0.8
//! to = 1.5               # no `count`: sampled, with the other sampled axes, at
//! [sample]               # `n` points of a Sobol sequence (or "random") from `seed`
//! method = "sobol"
//! n = 256
//! seed = 1
//! ```
//!
//! Paths in a spec (`base`, the values of a `gait` axis) are relative to the folder in its
//! `paths_from` key. [`SweepSpec::load`] sets it to the spec file's folder, and
//! [`SweepSpec::anchored`] to the working directory for a spec given inline; the text kept in
//! the sweep's folder, in every shard and sent to a remote worker carries it, so it names the
//! same files from any working directory.

use crate::{Error, Result};
use std::path::{Path, PathBuf};
use walker_control::Scenario;
use walker_control::scenario::paths;
use walker_control::scenario::{PushSpec, StrideMode};

/// Above this many runs a sweep needs `--yes` (about 35 core-days of 15-step MPC runs).
pub const CONFIRM_ABOVE: u64 = 10_000_000;
/// The key holding the folder a spec's relative paths resolve from.
pub const PATHS_FROM: &str = "paths_from";
/// No sweep is longer than this.
pub const MAX_RUNS: u64 = 1_000_000_000_000;
/// The longest Sobol sample: `sobol_burley`'s sequence has 2^16 points (its docs; past them
/// the index wraps and points repeat).
pub const SOBOL_MAX_POINTS: u64 = 1 << 16;

/// What an axis sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    PushForce,
    PushDirection,
    PushOnsetPhase,
    PushDuration,
    PushStep,
    TorsoMassScale,
    NoisePercent,
    Seed,
    Dq5,
    Dq5dot,
    Steps,
    Controller,
    Gait,
    /// The stride-to-stride layer: `off`, `pi`, `library` or `library+pi` (the base's
    /// `[stride]` settings otherwise).
    Stride,
    /// The lean layer, `off` or `on` (`[lean] enabled`).
    Lean,
    /// The robot: a name of `assets/robots/` or a robot file (the scenario's `robot`). A
    /// robot with feet walks its own gait under its own controller (`sim/src/feet.rs`); the
    /// other axes of RABBIT's controllers do not apply to it.
    Robot,
}

impl Field {
    pub const ALL: [(&'static str, Field); 16] = [
        ("push.force", Field::PushForce),
        ("push.direction_deg", Field::PushDirection),
        ("push.onset_phase", Field::PushOnsetPhase),
        ("push.duration_s", Field::PushDuration),
        ("push.step", Field::PushStep),
        ("torso_mass_scale", Field::TorsoMassScale),
        ("noise_percent", Field::NoisePercent),
        ("seed", Field::Seed),
        ("dq5", Field::Dq5),
        ("dq5dot", Field::Dq5dot),
        ("steps", Field::Steps),
        ("controller", Field::Controller),
        ("gait", Field::Gait),
        ("stride", Field::Stride),
        ("lean", Field::Lean),
        ("robot", Field::Robot),
    ];

    pub fn name(self) -> &'static str {
        Field::ALL.iter().find(|f| f.1 == self).expect("listed").0
    }

    /// Whether the axis takes names (a categorical axis), not numbers.
    pub fn categorical(self) -> bool {
        matches!(
            self,
            Field::Controller | Field::Gait | Field::Stride | Field::Lean | Field::Robot
        )
    }

    /// Whether the axis takes whole numbers.
    pub fn integral(self) -> bool {
        matches!(self, Field::Seed | Field::PushStep | Field::Steps)
    }

    fn is_push(self) -> bool {
        self.name().starts_with("push.")
    }
}

/// The values of one axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Numbers(Vec<f64>),
    Names(Vec<String>),
    /// Drawn from `[sample]` in `[from, to]`.
    Sampled {
        from: f64,
        to: f64,
    },
}

/// One axis of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub field: Field,
    pub values: Values,
}

impl Axis {
    /// Grid points (`None` for a sampled axis).
    pub fn grid_len(&self) -> Option<usize> {
        match &self.values {
            Values::Numbers(v) => Some(v.len()),
            Values::Names(v) => Some(v.len()),
            Values::Sampled { .. } => None,
        }
    }
}

/// How the sampled axes are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// A scrambled Sobol sequence (Burley 2020, `sobol_burley`): low discrepancy.
    Sobol,
    /// Independent uniform draws (ChaCha8 from the seed and the point's index).
    Random,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    pub method: Method,
    pub n: u64,
    pub seed: u64,
}

/// The swept push's fixed parameters (`[push]`), which `push.*` axes override.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweptPush {
    pub step: usize,
    pub force: f64,
    pub direction_deg: f64,
    pub onset_phase: f64,
    pub duration_s: f64,
    /// Through the whole of step `step` instead (`whole_step = true`; the thesis' push, §4.6):
    /// no onset phase or duration.
    pub whole_step: bool,
}

impl Default for SweptPush {
    fn default() -> Self {
        SweptPush {
            step: 0,
            force: 0.0,
            direction_deg: 0.0,
            onset_phase: 0.0,
            duration_s: 0.2,
            whole_step: false,
        }
    }
}

impl SweptPush {
    /// As a scenario push by phase: `force` N at `direction_deg` (0 forward, 90 up).
    pub fn spec(&self) -> PushSpec {
        let a = self.direction_deg.to_radians();
        let (onset_phase, duration) = match self.whole_step {
            true => (None, None),
            false => (Some(self.onset_phase), Some(self.duration_s)),
        };
        PushSpec {
            force: self.force * a.cos(),
            vertical: self.force * a.sin(),
            step: Some(self.step),
            onset_phase,
            duration,
            ..PushSpec::default()
        }
    }
}

/// A checked sweep spec.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The folder the spec's relative paths resolve from (`paths_from`; the working
    /// directory without it).
    pub paths_from: Option<PathBuf>,
    /// The base scenario's file, resolved.
    pub base_path: PathBuf,
    pub base: Scenario,
    /// `None`: no swept push (no `[push]` table and no `push.*` axis).
    pub push: Option<SweptPush>,
    pub axes: Vec<Axis>,
    pub sampling: Option<Sampling>,
    /// The spec file's text: embedded in every shard and hashed for resuming.
    pub text: String,
    /// [`input_hash`], taken when the spec was read.
    hash: String,
}

/// `path` from the folder `paths_from` (the working directory if `None`).
fn resolved(paths_from: Option<&Path>, path: &str) -> PathBuf {
    match paths_from {
        Some(dir) if Path::new(path).is_relative() => paths::normalize(&dir.join(path)),
        _ => PathBuf::from(path),
    }
}

fn input(message: String) -> Error {
    Error::Input(message)
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl SweepSpec {
    /// Reads and checks the spec file `path`: its paths are relative to its folder (the text
    /// is [`SweepSpec::anchored`] there). An error names the file.
    pub fn load(path: &Path) -> Result<SweepSpec> {
        let in_file = |m: String| input(format!("{}: {m}", path.display()));
        let text = walker_physics::text::read_text(path).map_err(in_file)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        SweepSpec::anchored(&text, dir)
            .and_then(|t| SweepSpec::parse(&t))
            .map_err(|e| in_file(e.to_string()))
    }

    /// `text` with `paths_from` set to the absolute folder `dir` (the working directory if
    /// empty), unless it already has one: the spec then resolves its paths as from `dir`
    /// wherever it is read.
    pub fn anchored(text: &str, dir: &Path) -> Result<String> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| input(format!("sweep spec: {}", e.message())))?;
        if table.contains_key(PATHS_FROM) {
            return Ok(text.to_string());
        }
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let abs = std::path::absolute(dir)
            .map(|d| paths::normalize(&d))
            .map_err(|e| input(format!("{}: {e}", dir.display())))?;
        let Some(abs) = abs.to_str() else {
            return Err(input(format!(
                "{}: the folder's name is not UTF-8 (a TOML string cannot hold it)",
                abs.display()
            )));
        };
        Ok(format!(
            "{PATHS_FROM} = {}   # where the paths below resolve from\n{text}",
            toml::Value::String(abs.to_string())
        ))
    }

    /// Reads and checks a spec; every error is one line naming the key. Relative paths
    /// resolve from `paths_from`, or from the working directory without it.
    pub fn parse(text: &str) -> Result<SweepSpec> {
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| input(format!("sweep spec: {}", e.message())))?;
        let paths_from = match table.remove(PATHS_FROM) {
            None => None,
            Some(toml::Value::String(s)) => Some(PathBuf::from(s)),
            Some(_) => {
                return Err(input(format!("{PATHS_FROM}: must be the path of a folder")));
            }
        };
        const KEYS: [&str; 5] = ["base", "steps", "push", "axis", "sample"];
        if let Some(k) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(input(format!(
                "sweep spec: unknown key `{k}` (a spec holds {})",
                KEYS.join(", ")
            )));
        }
        let base_path = match table.remove("base") {
            Some(toml::Value::String(s)) => resolved(paths_from.as_deref(), &s),
            Some(_) => return Err(input("base: must be the path of a scenario file".into())),
            None => {
                return Err(input(
                    "base: missing (the scenario file every run starts from)".into(),
                ));
            }
        };
        let mut base = Scenario::load(&base_path).map_err(|e| input(format!("base: {e}")))?;
        if let Some(v) = table.remove("steps") {
            match v {
                toml::Value::Integer(n) if (1..=100_000).contains(&n) => base.steps = n as usize,
                other => {
                    return Err(input(format!(
                        "steps: must be a whole number in 1..=100000 (got {other})"
                    )));
                }
            }
        }
        let mut push = match table.remove("push") {
            None => None,
            Some(toml::Value::Table(t)) => Some(swept_push(&t)?),
            Some(_) => return Err(input("push: must be a table (`[push]`)".into())),
        };
        let axes = match table.remove("axis") {
            None => return Err(input("axis: a sweep needs at least one `[[axis]]`".into())),
            Some(toml::Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| axis(i, v))
                .collect::<Result<Vec<_>>>()?,
            Some(_) => return Err(input("axis: must be a list of `[[axis]]` tables".into())),
        };
        if axes.is_empty() {
            return Err(input("axis: a sweep needs at least one `[[axis]]`".into()));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.field == a.field) {
                return Err(input(format!(
                    "axis[{i}].field: `{}` is swept twice",
                    a.field.name()
                )));
            }
        }
        if push.is_none() && axes.iter().any(|a| a.field.is_push()) {
            push = Some(SweptPush::default());
        }
        if let Some(a) = axes.iter().find(|a| {
            push.is_some_and(|p| p.whole_step)
                && matches!(a.field, Field::PushOnsetPhase | Field::PushDuration)
        }) {
            return Err(input(format!(
                "axis: `{}` cannot be swept with a whole-step push",
                a.field.name()
            )));
        }
        let sampled = axes.iter().any(|a| a.grid_len().is_none());
        let sampling = match table.remove("sample") {
            None if sampled => {
                return Err(input(
                    "sample: an axis without `count` or `values` is sampled: give `[sample]` \
                     with method and n"
                        .into(),
                ));
            }
            None => None,
            Some(_) if !sampled => {
                return Err(input(
                    "sample: no axis is sampled (give one an interval without `count`)".into(),
                ));
            }
            Some(toml::Value::Table(t)) => Some(sampling(&t)?),
            Some(_) => return Err(input("sample: must be a table (`[sample]`)".into())),
        };
        let mut spec = SweepSpec {
            paths_from,
            base_path,
            base,
            push,
            axes,
            sampling,
            text: text.to_string(),
            hash: String::new(),
        };
        spec.runs()?;
        for (i, a) in spec.axes.iter().enumerate() {
            if let Values::Names(names) = &a.values {
                for name in names {
                    let known = match a.field {
                        Field::Controller => walker_control::controllers::CONTROLLERS
                            .iter()
                            .any(|c| c.name == name)
                            .then_some(())
                            .ok_or_else(|| {
                                let all: Vec<_> = walker_control::controllers::CONTROLLERS
                                    .iter()
                                    .map(|c| c.name)
                                    .collect();
                                format!(
                                    "unknown controller `{name}` (available: {})",
                                    all.join(", ")
                                )
                            }),
                        Field::Stride => StrideMode::parse(name).map(|_| ()).ok_or_else(|| {
                            format!("unknown stride layer `{name}` ({})", StrideMode::names())
                        }),
                        Field::Lean => match name.as_str() {
                            "off" | "on" => Ok(()),
                            _ => Err(format!("unknown lean `{name}` (off, on)")),
                        },
                        Field::Robot => walker_physics::Robot::load(&spec.robot_path(name))
                            .map(|_| ())
                            .map_err(|e| e.to_string()),
                        _ => walker_control::gait::Gait::load(&spec.gait_path(name))
                            .map(|_| ())
                            .map_err(|e| e.to_string()),
                    };
                    known.map_err(|m| input(format!("axis[{i}].values: {m}")))?;
                }
            }
        }
        // Every grid value must make a valid scenario: check each alone now, not at run time.
        for (i, a) in spec.axes.iter().enumerate() {
            let count = a.grid_len().unwrap_or(2);
            for k in 0..count {
                let mut point = spec.first_point();
                point[i] = match a.grid_len() {
                    Some(_) => spec.value(i, k, 0.0),
                    // A sampled axis: both ends of its interval.
                    None => spec.value(i, 0, [0.0, 0.999_999][k]),
                };
                spec.scenario(&point)
                    .validate()
                    .map_err(|e| input(format!("axis[{i}] ({}): {e}", a.field.name())))?;
            }
        }
        spec.hash = input_hash(&spec);
        Ok(spec)
    }

    /// The number of runs: the grid's product, times the sampled points.
    pub fn runs(&self) -> Result<u64> {
        let mut runs: u64 = 1;
        for a in &self.axes {
            if let Some(n) = a.grid_len() {
                runs = runs.saturating_mul(n as u64);
            }
        }
        if let Some(s) = self.sampling {
            runs = runs.saturating_mul(s.n);
        }
        if runs > MAX_RUNS {
            return Err(input(format!(
                "sweep spec: {runs} runs is more than any sweep runs ({MAX_RUNS})"
            )));
        }
        Ok(runs)
    }

    /// The grid points and sample of run `index`: grid axes in spec order, the last fastest,
    /// then the sample point fastest of all.
    pub fn point(&self, index: u64) -> Vec<Value> {
        let n = self.sampling.map_or(1, |s| s.n);
        let (mut grid, sample) = (index / n, index % n);
        let mut out = vec![Value::Number(0.0); self.axes.len()];
        let mut dim = 0;
        for (i, a) in self.axes.iter().enumerate().rev() {
            if let Some(len) = a.grid_len() {
                out[i] = self.value(i, (grid % len as u64) as usize, 0.0);
                grid /= len as u64;
            }
        }
        for (i, a) in self.axes.iter().enumerate() {
            if a.grid_len().is_none() {
                let u = self.unit(sample, dim);
                out[i] = self.value(i, 0, u);
                dim += 1;
            }
        }
        out
    }

    fn first_point(&self) -> Vec<Value> {
        (0..self.axes.len())
            .map(|i| self.value(i, 0, 0.5))
            .collect()
    }

    /// Axis `i`'s `k`-th grid value, or its sampled value at `u` in [0, 1).
    fn value(&self, i: usize, k: usize, u: f64) -> Value {
        let a = &self.axes[i];
        match &a.values {
            Values::Numbers(v) => Value::Number(v[k]),
            Values::Names(v) => Value::Name(v[k].clone()),
            Values::Sampled { from, to } => {
                let x = from + (to - from) * u;
                Value::Number(if a.field.integral() { x.floor() } else { x })
            }
        }
    }

    /// Coordinate `dim` of sample point `j`, in [0, 1).
    fn unit(&self, j: u64, dim: u32) -> f64 {
        let s = self.sampling.expect("sampled axes have a sampling");
        match s.method {
            Method::Sobol => f64::from(sobol_burley::sample(j as u32, dim, s.seed as u32)),
            Method::Random => {
                use rand::{Rng, SeedableRng};
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s.seed);
                rng.set_stream(j);
                rng.set_word_pos(u128::from(dim) * 2);
                rng.random::<f64>()
            }
        }
    }

    /// The scenario of one point.
    pub fn scenario(&self, point: &[Value]) -> Scenario {
        let mut s = self.base.clone();
        // A run walks the spec's steps: a base's `duration` (every saved recording has one)
        // would end it early as walked.
        s.duration = None;
        let mut push = self.push;
        for (a, v) in self.axes.iter().zip(point) {
            let x = v.number();
            match a.field {
                Field::PushForce => push.as_mut().expect("push").force = x,
                Field::PushDirection => push.as_mut().expect("push").direction_deg = x,
                Field::PushOnsetPhase => push.as_mut().expect("push").onset_phase = x,
                Field::PushDuration => push.as_mut().expect("push").duration_s = x,
                Field::PushStep => push.as_mut().expect("push").step = x as usize,
                Field::TorsoMassScale => s.torso_mass_scale = x,
                Field::NoisePercent => s.noise_percent = x,
                Field::Seed => s.seed = x as u64,
                Field::Dq5 => s.dq5 = x,
                Field::Dq5dot => s.dq5dot = x,
                Field::Steps => s.steps = x as usize,
                Field::Controller => s.controller = v.name().to_string(),
                Field::Gait => s.gait = Some(self.gait_path(v.name())),
                Field::Stride => {
                    // Checked when the spec was read.
                    s.stride.mode = StrideMode::parse(v.name()).unwrap_or_default();
                }
                Field::Lean => s.lean.enabled = v.name() == "on",
                Field::Robot => s.params = Some(self.robot_path(v.name())),
            }
        }
        if let Some(p) = push {
            s.push.push(p.spec());
        }
        s
    }

    /// The file of a `robot` axis value: a robot's name, or a file resolved from
    /// `paths_from`.
    pub fn robot_path(&self, value: &str) -> PathBuf {
        if walker_physics::robot::is_name(value) {
            walker_physics::robot::find(value)
        } else {
            resolved(self.paths_from.as_deref(), value)
        }
    }

    /// The file of a `gait` axis value, resolved from `paths_from`.
    pub fn gait_path(&self, value: &str) -> PathBuf {
        resolved(self.paths_from.as_deref(), value)
    }

    /// A hash of the spec's text and of the files its runs read, taken when it was read
    /// ([`input_hash`]): a shard written for another spec, or before its base scenario or a
    /// gait file changed, is not resumed.
    pub fn hash(&self) -> String {
        self.hash.clone()
    }
}

/// One axis value of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Number(f64),
    Name(String),
}

impl Value {
    pub fn number(&self) -> f64 {
        match self {
            Value::Number(x) => *x,
            Value::Name(_) => f64::NAN,
        }
    }

    pub fn name(&self) -> &str {
        match self {
            Value::Name(s) => s,
            Value::Number(_) => "",
        }
    }
}

fn swept_push(t: &toml::Table) -> Result<SweptPush> {
    let mut p = SweptPush::default();
    let mut timed = None;
    for (k, v) in t {
        if k == "whole_step" {
            p.whole_step = v
                .as_bool()
                .ok_or_else(|| input("push.whole_step: must be true or false".into()))?;
            continue;
        }
        if k == "onset_phase" || k == "duration_s" {
            timed = Some(k.clone());
        }
        let x = number(v).ok_or_else(|| input(format!("push.{k}: must be a number")))?;
        match k.as_str() {
            "step" if x >= 0.0 && x.fract() == 0.0 => p.step = x as usize,
            "step" => {
                return Err(input(format!(
                    "push.step: must be a step index >= 0 (got {x})"
                )));
            }
            "force" => p.force = x,
            "direction_deg" => p.direction_deg = x,
            "onset_phase" => p.onset_phase = x,
            "duration_s" => p.duration_s = x,
            other => {
                return Err(input(format!(
                    "push.{other}: unknown (the swept push has step, force, direction_deg, \
                     onset_phase, duration_s, whole_step)"
                )));
            }
        }
    }
    if let (true, Some(k)) = (p.whole_step, timed) {
        return Err(input(format!(
            "push.{k}: a whole-step push has no {k} (it lasts the whole of step `push.step`)"
        )));
    }
    Ok(p)
}

fn axis(i: usize, v: &toml::Value) -> Result<Axis> {
    let err = |key: &str, m: String| input(format!("axis[{i}].{key}: {m}"));
    let toml::Value::Table(t) = v else {
        return Err(input(format!("axis[{i}]: must be a table (`[[axis]]`)")));
    };
    const KEYS: [&str; 5] = ["field", "values", "from", "to", "count"];
    if let Some(k) = t.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(err(
            k,
            format!("unknown key (an axis holds {})", KEYS.join(", ")),
        ));
    }
    let name = match t.get("field") {
        Some(toml::Value::String(s)) => s.clone(),
        _ => return Err(err("field", "missing: the field this axis sweeps".into())),
    };
    let field = Field::ALL
        .iter()
        .find(|f| f.0 == name)
        .map(|f| f.1)
        .ok_or_else(|| {
            let names: Vec<_> = Field::ALL.iter().map(|f| f.0).collect();
            err(
                "field",
                format!("unknown axis `{name}` (axes: {})", names.join(", ")),
            )
        })?;
    let values = match (t.get("values"), t.get("from"), t.get("to"), t.get("count")) {
        (Some(toml::Value::Array(items)), None, None, None) => {
            if items.is_empty() {
                return Err(err(
                    "values",
                    "empty: an axis needs at least one value".into(),
                ));
            }
            if field.categorical() {
                let names = items
                    .iter()
                    .map(|v| v.as_str().map(str::to_string))
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| err("values", format!("`{name}` takes names (strings)")))?;
                Values::Names(names)
            } else {
                let xs = items
                    .iter()
                    .map(number)
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| err("values", format!("`{name}` takes numbers")))?;
                if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
                    return Err(err("values", format!("must be finite (got {x})")));
                }
                Values::Numbers(xs)
            }
        }
        (Some(_), None, None, None) => return Err(err("values", "must be a list".into())),
        (None, Some(a), Some(b), count) if !field.categorical() => {
            let (a, b) = match (number(a), number(b)) {
                (Some(a), Some(b)) if a.is_finite() && b.is_finite() => (a, b),
                _ => return Err(err("from", "`from` and `to` must be finite numbers".into())),
            };
            if b < a {
                return Err(err(
                    "to",
                    format!("empty range: to ({b}) is below from ({a})"),
                ));
            }
            match count {
                None => Values::Sampled { from: a, to: b },
                Some(toml::Value::Integer(n)) if *n >= 1 && *n <= 1_000_000 => {
                    let n = *n as usize;
                    if n == 1 && a != b {
                        return Err(err(
                            "count",
                            "1 point cannot span from..to; use values".into(),
                        ));
                    }
                    Values::Numbers(
                        (0..n)
                            .map(|k| {
                                if n == 1 {
                                    a
                                } else {
                                    a + (b - a) * k as f64 / (n - 1) as f64
                                }
                            })
                            .collect(),
                    )
                }
                Some(c) => {
                    return Err(err(
                        "count",
                        format!("must be a whole number in 1..=1000000 (got {c})"),
                    ));
                }
            }
        }
        (None, _, _, _) if field.categorical() => {
            return Err(err(
                "values",
                format!("`{name}` is categorical: give `values = [...]`"),
            ));
        }
        _ => {
            return Err(err(
                "values",
                "give `values = [...]`, or `from` and `to` (with `count` for a grid)".into(),
            ));
        }
    };
    if field.integral()
        && let Values::Numbers(xs) = &values
        && let Some(x) = xs.iter().find(|x| x.fract() != 0.0 || **x < 0.0)
    {
        return Err(err(
            "values",
            format!("`{name}` takes whole numbers >= 0 (got {x})"),
        ));
    }
    Ok(Axis { field, values })
}

fn sampling(t: &toml::Table) -> Result<Sampling> {
    let method = match t.get("method").and_then(|v| v.as_str()) {
        Some("sobol") => Method::Sobol,
        Some("random") => Method::Random,
        _ => {
            return Err(input(
                "sample.method: must be \"sobol\" or \"random\"".into(),
            ));
        }
    };
    let n = match t.get("n") {
        Some(toml::Value::Integer(n)) if *n >= 1 && *n <= i64::from(u32::MAX) => *n as u64,
        other => {
            return Err(input(format!(
                "sample.n: must be a whole number in 1..={} (got {})",
                u32::MAX,
                other.map_or("nothing".into(), |v| v.to_string())
            )));
        }
    };
    let seed = match t.get("seed") {
        None => 0,
        Some(toml::Value::Integer(s)) if *s >= 0 => *s as u64,
        Some(other) => {
            return Err(input(format!(
                "sample.seed: must be a whole number >= 0 (got {other})"
            )));
        }
    };
    if method == Method::Sobol && n > SOBOL_MAX_POINTS {
        return Err(input(format!(
            "sample.n: a Sobol sample has at most {SOBOL_MAX_POINTS} points (2^16, the \
             sequence's length; beyond it points repeat), got {n}: use method = \"random\", or \
             sweep an axis on a grid"
        )));
    }
    if method == Method::Sobol && seed > u64::from(u32::MAX) {
        return Err(input(format!(
            "sample.seed: a Sobol seed is at most {} (got {seed})",
            u32::MAX
        )));
    }
    if let Some(k) = t
        .keys()
        .find(|k| !["method", "n", "seed"].contains(&k.as_str()))
    {
        return Err(input(format!(
            "sample.{k}: unknown (sample holds method, n, seed)"
        )));
    }
    Ok(Sampling { method, n, seed })
}

// What a sweep's rows depend on besides its spec text: the files its runs read (the base
// scenario, every gait file, the parameter file). Their bytes go into the spec's hash, so a
// resumed sweep reruns the shards written before one of them changed.

/// The files the runs of `spec` read, as the runs open them, each once, in a fixed order.
pub fn input_files(spec: &SweepSpec) -> Vec<PathBuf> {
    let mut files = vec![spec.base_path.clone()];
    files.extend(spec.base.gait.clone());
    files.extend(spec.base.params.clone());
    // The gait files its `[[event]] gait = ...` switch to. (The library a `speed` event or a
    // library stride layer reads is not hashed: a changed library gait is not noticed.)
    files.extend(
        spec.base
            .events
            .iter()
            .filter_map(|e| e.gait.as_deref().map(PathBuf::from)),
    );
    for (i, a) in spec.axes.iter().enumerate() {
        if let (Field::Gait | Field::Robot, Values::Names(names)) = (a.field, &a.values) {
            let mut point = spec.point(0);
            for name in names {
                point[i] = Value::Name(name.clone());
                let s = spec.scenario(&point);
                files.extend(if a.field == Field::Gait {
                    s.gait
                } else {
                    s.params
                });
            }
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    files.retain(|f| seen.insert(f.clone()));
    files
}

/// FNV-1a (64 bits) of the spec's text and of each input file's path and bytes (a file that
/// cannot be read hashes as absent): the hash every shard carries.
fn input_hash(spec: &SweepSpec) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(spec.text.as_bytes());
    for f in input_files(spec) {
        eat(b"\0");
        eat(f.as_os_str().as_encoded_bytes());
        match std::fs::read(&f) {
            Ok(bytes) => {
                eat(b"\0");
                eat(&(bytes.len() as u64).to_le_bytes());
                eat(&bytes);
            }
            Err(_) => eat(b"\0absent"),
        }
    }
    format!("{h:016x}")
}
