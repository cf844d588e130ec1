//! Turning the torso against a push: a within-stride layer over any controller (`--lean`,
//! `[lean]`).
//!
//! A walker on a point foot cannot resist a horizontal push with its ankle. The motors cannot
//! change the angular momentum `σ` about the stance foot at all: `σ' = −m g x_c + τ_ext`
//! (their torques are internal, the foot is a pivot; `x_c` is the centre of mass ahead of the
//! foot). A pull whose torque `τ_ext` about the foot outlasts the step drains `σ` until the
//! walker no longer vaults over its stance leg (ζ below V_max, thesis §3.4); a shove fills it
//! until a landing slips. What the motors can do within the step is move `x_c`, and share `σ`
//! between the links: `σ = m (r_c × v_c) + L_c`, with `L_c` the momentum about the centre of
//! mass. Turning the torso one way turns the legs the other.
//!
//! The layer estimates `τ_ext` from the state alone, by the identity above in generalised
//! coordinates: `σ = (D(q) q')_5` and `σ' = −G_5(q) + Q_ext,5` (thesis (2.9)–(2.10); `q5` is
//! the absolute angle, so `∂T/∂q5 = 0`, and no motor acts on it: `B = [I4; 0]`). The
//! difference of `σ` over one tick, plus `G_5`, is the external torque about the foot, low-pass
//! filtered. Against a pull, while the centre of mass is behind the stance foot (where gravity
//! drains σ with the pull), and beyond a dead band (what the gait absorbs on its own), the
//! torso turns by `β = asin(gain · τ_excess / (m_T l_T g))`, capped and rate-limited. It is applied by adding
//! `β` to both hip outputs (q1, q2) of the gait: the femurs keep their absolute angles and the
//! phase `θ = −q1 − q3/2 − q5` (3.2) is unchanged, so only the torso turns (`q5 → q5 − β`,
//! forward for `β > 0`). The impact map swaps q1 and q2, which carry the same offset, so the
//! turn survives the impact.
//!
//! The sign of `gain`. A positive gain leans into the push: the torso's centre of mass moves
//! against the push's torque, the static answer. Measured on the thesis gait it makes every
//! pull worse: turning the torso forward turns the legs backward, and over a 0.5 s push that
//! reaction outweighs the shift (`docs/stride.md`). The default, `gain = −1`, turns the torso
//! away from the push, so that under a pull the legs turn forward over the stance foot.
//!
//! This is not in the seeds: it is the within-stride action issue #18 asks to try where the
//! stride-to-stride layers cannot act, a pull that stalls the walker before its first impact.

use crate::gait::bezier::Alpha;
use crate::gait::hzd::conjugate_momentum;
use serde::{Deserialize, Serialize};
use walker_physics::kinematics::Pose;
use walker_physics::{Model, State};

/// The lean layer's settings (`[lean]` table; `--lean`, `--lean-max`). The defaults are the
/// measured best on the thesis gait's 0.5 s pushes (`docs/stride.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeanSpec {
    /// Whether the layer runs.
    pub enabled: bool,
    /// The largest lean, rad (either way).
    pub max: f64,
    /// Time constant of the torque estimate's low-pass filter, s.
    pub time_constant: f64,
    /// The fastest the lean may grow, rad/s.
    pub rate: f64,
    /// The fastest it may shrink back, rad/s: slower, since turning the torso back turns the
    /// legs the other way.
    pub return_rate: f64,
    /// The fraction of the estimated torque the turn answers: positive leans into the push,
    /// negative (the default) away from it (module docs).
    pub gain: f64,
    /// The torque about the foot the gait absorbs on its own, N·m: the lean answers only the
    /// excess.
    pub deadband: f64,
    /// Whether it answers shoves too, not only pulls. A pull stalls the walker (σ runs out);
    /// a shove makes a landing slip, and turning the torso then only costs hip torque while
    /// the swing leg must come through (measured, `docs/stride.md`).
    pub shoves: bool,
}

impl Default for LeanSpec {
    fn default() -> Self {
        LeanSpec {
            enabled: false,
            max: 0.8,
            time_constant: 0.03,
            rate: 4.0,
            return_rate: 2.0,
            gain: -1.0,
            deadband: 25.0,
            shoves: false,
        }
    }
}

impl LeanSpec {
    /// The first setting out of range, if any: `(field, what it must be, its value)`.
    pub fn out_of_range(&self) -> Option<(&'static str, &'static str, f64)> {
        let within = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        [
            (
                "lean.max (--lean-max)",
                "in [0, 1.2] rad",
                self.max,
                within(self.max, 0.0, 1.2),
            ),
            (
                "lean.time_constant",
                "in [0, 10] s",
                self.time_constant,
                within(self.time_constant, 0.0, 10.0),
            ),
            (
                "lean.rate",
                "in (0, 100] rad/s",
                self.rate,
                within(self.rate, 0.0, 100.0) && self.rate > 0.0,
            ),
            (
                "lean.return_rate",
                "in (0, 100] rad/s",
                self.return_rate,
                within(self.return_rate, 0.0, 100.0) && self.return_rate > 0.0,
            ),
            (
                "lean.gain",
                "in [-10, 10]",
                self.gain,
                within(self.gain, -10.0, 10.0),
            ),
            (
                "lean.deadband",
                "in [0, 1000] N·m",
                self.deadband,
                within(self.deadband, 0.0, 1000.0),
            ),
        ]
        .into_iter()
        .find(|f| !f.3)
        .map(|(field, expected, value, _)| (field, expected, value))
    }
}

/// The running layer: the torque estimate and the lean it commands.
#[derive(Debug, Clone, PartialEq)]
pub struct Lean {
    spec: LeanSpec,
    /// `m_T l_T g`, N·m: the torque about the foot a lean of 90° would move.
    torso_torque: f64,
    /// `(t, σ)` at the last tick of this step.
    last: Option<(f64, f64)>,
    /// The filtered external torque about the stance foot, N·m, counter-clockwise (a pull
    /// toward −x above the foot is positive).
    torque: f64,
    /// The lean now, rad, forward positive.
    angle: f64,
}

impl Lean {
    pub fn new(model: &Model, spec: LeanSpec) -> Lean {
        let p = &model.params;
        Lean {
            spec,
            torso_torque: p.torso.mass * p.torso.com * p.gravity,
            last: None,
            torque: 0.0,
            angle: 0.0,
        }
    }

    /// The estimated external torque about the stance foot, N·m (counter-clockwise).
    pub fn torque(&self) -> f64 {
        self.torque
    }

    /// The lean now, rad (forward positive).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// One tick at time `t` in state `x` with its `pose` (on `model`, the controller's):
    /// updates the estimate and returns the lean.
    pub fn update(&mut self, model: &Model, t: f64, x: &State, pose: &Pose) -> f64 {
        let sigma = -conjugate_momentum(model, x);
        // Σ m_i x_i ahead of the foot: G_5 = g Σ m_i x_i (rotating the whole walker about the
        // foot raises each mass by its x), and its sign says where the centre of mass is.
        let moment_x = pose.position(model.first_moments()).x;
        if let Some((t0, s0)) = self.last {
            let dt = t - t0;
            if dt > 0.0 {
                // σ' = −G_5 + Q_ext,5 (module docs).
                let raw = (sigma - s0) / dt + model.params.gravity * moment_x;
                if raw.is_finite() {
                    let a = dt / (self.spec.time_constant + dt);
                    self.torque += a * (raw - self.torque);
                }
                // A pull's torque about the foot is counter-clockwise (positive).
                let answered = if self.spec.shoves {
                    self.torque
                } else {
                    self.torque.max(0.0)
                };
                // Only while the centre of mass is behind the foot, where gravity drains σ
                // with the pull; past it, gravity gives σ back and the walker needs no help.
                let answered = if moment_x < 0.0 { answered } else { 0.0 };
                let excess = (answered.abs() - self.spec.deadband).max(0.0);
                let wanted = (self.spec.gain * excess.copysign(answered) / self.torso_torque)
                    .clamp(-1.0, 1.0)
                    .asin()
                    .clamp(-self.spec.max, self.spec.max);
                let growing = wanted * self.angle >= 0.0 && wanted.abs() > self.angle.abs();
                let rate = if growing {
                    self.spec.rate
                } else {
                    self.spec.return_rate
                };
                let step = rate * dt;
                self.angle += (wanted - self.angle).clamp(-step, step);
            }
        }
        self.last = Some((t, sigma));
        self.angle
    }

    /// At an impact `σ` jumps and the stance foot changes: the next tick starts a new
    /// difference (the estimate and the lean carry on).
    pub fn on_impact(&mut self) {
        self.last = None;
    }
}

/// `alpha` with the torso leaned forward by `angle`: both hip outputs (q1, q2) raised by it.
pub fn leaned(alpha: &Alpha, angle: f64) -> Alpha {
    let mut a = *alpha;
    for k in 0..a.ncols() {
        a[(0, k)] += angle;
        a[(1, k)] += angle;
    }
    a
}
