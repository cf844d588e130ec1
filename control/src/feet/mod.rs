//! Gaits for walking with feet (book §10.3–10.5): virtual constraints for the flat phase and
//! for the toe roll, the desired ankle momentum of the convergence-rate law (10.74), and the
//! hybrid zero dynamics they make (10.60).
//!
//! **Outputs** (book (10.93), the choice of `../docs/robots.md` where the book names none).
//! The phase variable is the lean of the virtual leg, the line from the stance ankle to the
//! hip, from the vertical (positive forward): with femur and tibia of one length the line is
//! at the mean of their angles, so that `θ = c q + c_0` is linear, with
//! `c q = q_ankle + q_knee / 2 − q_N`. While the foot is flat (`q_N = π`) it is the book's
//! `θ_a`; while it rolls it is `θ_u = π − q_N + θ_a`. The flat phase controls the five
//! joints other than the stance ankle, `h_a^t = (hips, knees, swing ankle)`; the roll the six
//! joints, `h_u^t = (hips, knees, ankles)` (SEED-ROBOTS B4.3). Each desired curve is a Bézier
//! polynomial in the phase's own normalised `s` (10.92), of degree `M_a = M_u = 6` as §10.6.
//!
//! **The ankle's momentum.** `σ_a`, the angular momentum about the stance ankle, is the
//! momentum conjugate to the stance ankle's angle: turning it with the other joints fixed
//! turns the whole robot above the foot rigidly, so the kinetic energy does not depend on
//! it and `σ_a' = −G_ankle + u_ankle` (10.48b), `σ_a = (D q')_ankle`. Likewise `σ_u`, the
//! angular momentum about the toe, is conjugate to `q_N` and `σ_u' = −G_N` (10.43b). On each
//! zero-dynamics manifold `q' = λ(θ) θ'`, so `σ = I(θ) θ'` with `I = (D λ)_row`
//! (`κ_1 = 1/I`).

pub mod controller;
pub mod design;
pub mod fri;
pub mod orbit;

use crate::gait::bezier;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use walker_physics::feet::{DOF, Feet, Phase, SOLE, STANCE_ANKLE};

/// The degree of the outputs' polynomials (book §10.6: `M_a = M_u = 6`).
pub const DEGREE: usize = 6;
/// The degree of the desired ankle momentum's polynomial (book §10.6: `m = 5`).
pub const MOMENTUM_DEGREE: usize = 5;
/// The flat phase's outputs: the coordinates other than the stance ankle and `q_N`.
pub const FLAT_OUTPUTS: [usize; 5] = [0, 1, 2, 3, 5];
/// The roll's outputs: the six joints.
pub const ROLL_OUTPUTS: [usize; 6] = [0, 1, 2, 3, 4, 5];
/// The stance knee's coordinate.
const STANCE_KNEE: usize = 2;

/// How the stance ankle's torque is chosen while the foot is flat (book §10.4, §11.2). Our
/// ankle torque is `u[STANCE_ANKLE]`, the torque on the stance foot's coordinate (the book's
/// `u_A` with the opposite sign: its `q_{N−1}` is the tibia's angle less the foot's).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum AnkleLaw {
    /// (10.74) with the gait's `ζ_a*` (`gamma`) and `k_a`.
    #[default]
    ConvergenceRate,
    /// §10.4.2: the ankle torque a function of `θ_a` alone, which shapes the flat phase's
    /// potential energy (10.67a); `torque` is its Bézier polynomial in the flat phase's `s`
    /// (N m, any degree).
    Shaping { torque: Vec<f64> },
    /// (11.8): the FRI from `start` (m from the toe) at `θ_a+` to `end` at `θ_a-`, linear in
    /// `θ_a` as §11.4's `p_FRI^d`.
    Fri { start: f64, end: f64 },
}

impl AnkleLaw {
    /// The shaping law's ankle torque at the flat phase's normalised `s` (N m); `None` for
    /// the other laws.
    pub fn shaping(&self, s: f64) -> Option<f64> {
        let AnkleLaw::Shaping { torque } = self else {
            return None;
        };
        let g = DMatrix::from_row_slice(1, torque.len(), torque);
        Some(bezier::curve(&g, s).0[0])
    }
}

/// A gait with feet: both phases' virtual constraints and the ankle's law. Without a roll
/// (`beta` empty) it is a flat-footed gait (book §10.7): the swing foot lands at the end of
/// the flat phase, `θ_a-`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeetGait {
    pub name: String,
    /// The robot it was designed for.
    pub robot: String,
    /// The flat phase's Bézier coefficients: rows [`FLAT_OUTPUTS`], columns `α_0 .. α_6`.
    pub alpha: Vec<Vec<f64>>,
    /// The roll's: rows [`ROLL_OUTPUTS`], columns `β_0 .. β_6`; none for a flat-footed gait.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub beta: Vec<Vec<f64>>,
    /// The desired `ζ_a* = σ_a*² / 2` over the flat phase of the convergence-rate law,
    /// `γ_0 .. γ_5` (10.98), (kg m²/s)²; none for the other laws.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gamma: Vec<f64>,
    /// The convergence rate `k_a < 0` of (10.74).
    #[serde(default)]
    pub k_a: f64,
    /// The flat phase's `θ_a+`, `θ_a-` (`θ_{a,0}⁻`, where the roll begins) (rad).
    pub theta_a: [f64; 2],
    /// The roll's `θ_u+` (= `θ_a-`), `θ_u-` (rad); unused by a flat-footed gait.
    #[serde(default)]
    pub theta_u: [f64; 2],
    /// The stance ankle's law while flat.
    #[serde(default)]
    pub ankle_law: AnkleLaw,
    /// Designed for (m/s; informative).
    #[serde(default)]
    pub speed: f64,
}

/// A gait file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeetGaitError {
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

/// Where the zero-dynamics manifold puts the robot at one phase.
#[derive(Debug, Clone, PartialEq)]
pub struct OnManifold {
    pub theta: f64,
    pub q: DVector<f64>,
    /// `dq/dθ`.
    pub lambda: DVector<f64>,
    /// `d²q/dθ²`.
    pub lambda2: DVector<f64>,
}

/// The phase variable's row `c` and offset `c_0`: `θ = c q + c_0` (the shift is `q_N`'s
/// offset from the stance foot's axis angle, π for a sole along the axis).
pub fn phase_row(model: &Feet) -> (DVector<f64>, f64) {
    let mut c = DVector::zeros(DOF);
    c[STANCE_ANKLE] = 1.0;
    c[STANCE_KNEE] = 0.5;
    c[SOLE] = -1.0;
    // The virtual leg's angle from +x is θ_tibia − q_knee/2 + π with θ_tibia = θ_foot −
    // q_ankle and θ_foot = q_N − shift; its lean from the vertical is π/2 less that.
    let shift = model.sole_angle(0, &DVector::zeros(DOF))
        - model.link_angle(model.feet[0].link, &DVector::zeros(DOF));
    (c, shift - FRAC_PI_2)
}

/// The phase `θ` at `q`.
pub fn phase_at(model: &Feet, q: &DVector<f64>) -> f64 {
    let (c, c0) = phase_row(model);
    c.dot(q) + c0
}

/// The rows of the outputs and the phase for one phase of the step: `H q = (h^t; θ − c_0)`,
/// over the phase's coordinates (six while flat, seven while rolling).
fn output_matrix(model: &Feet, phase: Phase) -> DMatrix<f64> {
    let (c, _) = phase_row(model);
    let (rows, n): (&[usize], usize) = match phase {
        Phase::Flat => (&FLAT_OUTPUTS, DOF - 1),
        Phase::Roll => (&ROLL_OUTPUTS, DOF),
    };
    let mut h = DMatrix::zeros(n, n);
    for (r, &i) in rows.iter().enumerate() {
        h[(r, i)] = 1.0;
    }
    for j in 0..n {
        h[(n - 1, j)] = c[j];
    }
    h
}

impl FeetGait {
    /// Whether the stance foot rolls on its toe before the impact (the gait has a roll).
    pub fn rolls(&self) -> bool {
        !self.beta.is_empty()
    }

    /// The phase at whose end the swing foot lands: the roll, or the flat phase of a
    /// flat-footed gait.
    pub fn last_phase(&self) -> Phase {
        if self.rolls() {
            Phase::Roll
        } else {
            Phase::Flat
        }
    }

    /// How far through its step the robot is at `q`, 0 at `θ_a+` and 1 at the step's
    /// designed end (`θ_u-`, or `θ_a-` without a roll): the phase `θ` runs on through the
    /// switch (`θ_u = θ_a` there).
    pub fn step_phase(&self, model: &Feet, q: &DVector<f64>) -> f64 {
        let end = if self.rolls() {
            self.theta_u[1]
        } else {
            self.theta_a[1]
        };
        (phase_at(model, q) - self.theta_a[0]) / (end - self.theta_a[0])
    }

    /// The shaping law's ankle torque at `θ_a` (N m); `None` for the other laws.
    pub fn shaping_torque(&self, theta: f64) -> Option<f64> {
        self.ankle_law.shaping(self.normalised(Phase::Flat, theta))
    }

    fn coefficients(&self, phase: Phase) -> DMatrix<f64> {
        let rows = match phase {
            Phase::Flat => &self.alpha,
            Phase::Roll => &self.beta,
        };
        DMatrix::from_fn(rows.len(), DEGREE + 1, |i, k| rows[i][k])
    }

    /// The phase's `θ+`, `θ-`.
    pub fn span(&self, phase: Phase) -> [f64; 2] {
        match phase {
            Phase::Flat => self.theta_a,
            Phase::Roll => self.theta_u,
        }
    }

    /// The normalised phase `s = (θ − θ+) / (θ- − θ+)` of (10.92).
    pub fn normalised(&self, phase: Phase, theta: f64) -> f64 {
        let [a, b] = self.span(phase);
        (theta - a) / (b - a)
    }

    /// The desired outputs `h^d` and their derivatives in θ at `θ`.
    pub fn desired(&self, phase: Phase, theta: f64) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
        let [a, b] = self.span(phase);
        let span = b - a;
        let (v, d1, d2) = bezier::curve(&self.coefficients(phase), self.normalised(phase, theta));
        (v, d1 / span, d2 / (span * span))
    }

    /// `ζ_a*(θ_a)` and its derivative in `θ_a` (10.98).
    pub fn momentum(&self, theta: f64) -> (f64, f64) {
        let span = self.theta_a[1] - self.theta_a[0];
        let g = DMatrix::from_row_slice(1, self.gamma.len(), &self.gamma);
        let (v, d1, _) = bezier::curve(&g, self.normalised(Phase::Flat, theta));
        (v[0], d1[0] / span)
    }

    /// The robot's configuration on the phase's zero-dynamics manifold at `s`.
    pub fn on_manifold(&self, model: &Feet, phase: Phase, s: f64) -> OnManifold {
        let [a, b] = self.span(phase);
        let theta = a + s * (b - a);
        let (_, c0) = phase_row(model);
        let h = output_matrix(model, phase);
        let n = h.nrows();
        let inv = h
            .try_inverse()
            .expect("the outputs and the phase are independent");
        let (v, d1, d2) = self.desired(phase, theta);
        let stack = |top: &DVector<f64>, last: f64| {
            DVector::from_iterator(n, top.iter().copied().chain([last]))
        };
        let flat = (PI) * phase_row(model).0[SOLE];
        let (offset, sole) = match phase {
            // θ = c_a q_a + c_N π + c_0 while flat.
            Phase::Flat => (c0 + flat, Some(PI)),
            Phase::Roll => (c0, None),
        };
        let full = |x: DVector<f64>, sole_value: f64| {
            let mut q = DVector::zeros(DOF);
            q.rows_mut(0, n).copy_from(&x);
            if sole.is_some() {
                q[SOLE] = sole_value;
            }
            q
        };
        OnManifold {
            theta,
            q: full(&inv * stack(&v, theta - offset), PI),
            lambda: full(&inv * stack(&d1, 1.0), 0.0),
            lambda2: full(&inv * stack(&d2, 0.0), 0.0),
        }
    }

    /// The outputs `y = h^t(q) − h^d(θ)` and their rates at a measured state, for the phase.
    pub fn outputs(
        &self,
        model: &Feet,
        phase: Phase,
        q: &DVector<f64>,
        dq: &DVector<f64>,
    ) -> Outputs {
        let (c, _) = phase_row(model);
        let theta = phase_at(model, q);
        let rate = c.dot(dq);
        let (v, d1, d2) = self.desired(phase, theta);
        let rows: &[usize] = match phase {
            Phase::Flat => &FLAT_OUTPUTS,
            Phase::Roll => &ROLL_OUTPUTS,
        };
        let k = rows.len();
        let mut jacobian = DMatrix::zeros(k, DOF);
        for (r, &i) in rows.iter().enumerate() {
            jacobian[(r, i)] = 1.0;
            for j in 0..DOF {
                jacobian[(r, j)] -= d1[r] * c[j];
            }
        }
        let y = DVector::from_fn(k, |r, _| q[rows[r]] - v[r]);
        let dy = &jacobian * dq;
        Outputs {
            theta,
            rate,
            y,
            dy,
            jacobian,
            curvature: d2 * (rate * rate),
        }
    }

    /// Reads a gait file, checked against the robot's model.
    pub fn from_json(text: &str, path: &str) -> Result<FeetGait, FeetGaitError> {
        let invalid = |message: String| FeetGaitError::Invalid {
            path: path.to_string(),
            message,
        };
        let gait: FeetGait = serde_json::from_str(text).map_err(|e| invalid(e.to_string()))?;
        let rows_ok = |rows: &Vec<Vec<f64>>, n: usize| {
            rows.len() == n && rows.iter().all(|r| r.len() == DEGREE + 1)
        };
        if !rows_ok(&gait.alpha, FLAT_OUTPUTS.len()) {
            return Err(invalid(format!(
                "`alpha` must be 5 rows of {} coefficients",
                DEGREE + 1
            )));
        }
        if !gait.beta.is_empty() && !rows_ok(&gait.beta, ROLL_OUTPUTS.len()) {
            return Err(invalid(format!(
                "`beta` must be 6 rows of {} coefficients (or absent: a flat-footed gait)",
                DEGREE + 1
            )));
        }
        let convergence = gait.ankle_law == AnkleLaw::ConvergenceRate;
        if convergence && gait.gamma.len() != MOMENTUM_DEGREE + 1 {
            return Err(invalid(format!(
                "`gamma` must have {} coefficients (the convergence-rate law's ζ_a*)",
                MOMENTUM_DEGREE + 1
            )));
        }
        let law_numbers: Vec<f64> = match &gait.ankle_law {
            AnkleLaw::ConvergenceRate => Vec::new(),
            AnkleLaw::Shaping { torque } => {
                if torque.is_empty() || torque.len() > 21 {
                    return Err(invalid(
                        "`ankle_law.torque` must have 1 to 21 Bézier coefficients".into(),
                    ));
                }
                torque.clone()
            }
            AnkleLaw::Fri { start, end } => vec![*start, *end],
        };
        let finite = gait
            .alpha
            .iter()
            .chain(&gait.beta)
            .flatten()
            .chain(&gait.gamma)
            .chain(&gait.theta_a)
            .chain(&gait.theta_u)
            .chain(&law_numbers)
            .chain([&gait.k_a])
            .all(|v| v.is_finite());
        if !finite {
            return Err(invalid("every number must be finite".into()));
        }
        if gait.rolls() && (gait.theta_u[0] - gait.theta_a[1]).abs() > 1e-9 {
            return Err(invalid(
                "`theta_u[0]` must equal `theta_a[1]` (the roll starts where the flat phase ends)"
                    .into(),
            ));
        }
        if gait.theta_a[1] <= gait.theta_a[0]
            || (gait.rolls() && gait.theta_u[1] <= gait.theta_u[0])
        {
            return Err(invalid("`theta_a` and `theta_u` must each increase".into()));
        }
        // Finite by now.
        if gait.k_a > 0.0 {
            return Err(invalid(format!(
                "`k_a` must be at most 0 (got {})",
                gait.k_a
            )));
        }
        if convergence && gait.gamma.iter().any(|g| *g <= 0.0) {
            return Err(invalid(
                "`gamma` must be positive (ζ_a* > 0, (10.87))".into(),
            ));
        }
        Ok(gait)
    }

    /// Reads a gait file from disk.
    pub fn load(path: &std::path::Path) -> Result<FeetGait, FeetGaitError> {
        let shown = path.display().to_string();
        let text = walker_physics::text::read_text(path).map_err(|e| FeetGaitError::Invalid {
            path: shown.clone(),
            message: e,
        })?;
        FeetGait::from_json(&text, &shown)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a gait serialises")
    }
}

/// The outputs at a measured state.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    pub theta: f64,
    pub rate: f64,
    pub y: DVector<f64>,
    pub dy: DVector<f64>,
    /// `∂y/∂q`.
    pub jacobian: DMatrix<f64>,
    /// `(d²h^d/dθ²) θ'²`: `y'' = J q'' − curvature`.
    pub curvature: DVector<f64>,
}
