//! A periodic HZD gait: Bézier virtual constraints `alpha`, the phase range `theta+ .. theta-`,
//! and the pre-impact fixed point `x-` it was designed around (thesis 3.29–3.43, 3.75).
//! Stored as JSON in `assets/gaits/`.

pub mod bezier;
pub mod hzd;
pub mod library;
pub mod transition;
pub mod zero_dynamics;

use crate::gait::bezier::{Alpha, DEGREE};
use serde::{Deserialize, Serialize};
use std::path::Path;
use walker_physics::state::relabel;
use walker_physics::{Config, State};

/// `c` of the phase variable (internal clock) of thesis (3.2): `theta = c q`, the one place
/// it is written.
pub const PHASE_ROW: [f64; 5] = [-1.0, 0.0, -0.5, 0.0, -1.0];

/// `c v`, summed in coordinate order.
fn phase_of(v: &[f64]) -> f64 {
    PHASE_ROW.iter().zip(v).fold(0.0, |acc, (c, x)| acc + c * x)
}

/// The phase variable of thesis (3.2): `theta = c q`.
pub fn phase(q: &Config) -> f64 {
    phase_of(q.as_slice())
}

/// Its rate, `theta' = c q'`.
pub fn phase_rate(dq: &walker_physics::Rates) -> f64 {
    phase_of(dq.as_slice())
}

/// (3.2) solved for the torso: the `q5` that puts the phase at `theta` with the actuated
/// joints at `qb` (q1..q4); with `theta'` and `qb'` the torso's rate.
pub fn torso_for_phase(theta: f64, qb: &[f64]) -> f64 {
    let rest = PHASE_ROW[..4]
        .iter()
        .zip(qb)
        .fold(theta, |acc, (c, x)| acc - c * x);
    rest / PHASE_ROW[4]
}

/// How the virtual constraints treat a phase outside the step, s < 0 (a state behind θ+, as
/// after an offset of q5) or s > 1 (past the designed impact).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhaseMode {
    /// The Bézier polynomial itself, extrapolated (what the thesis' equations say).
    #[default]
    Extrapolate,
    /// s held in [0, 1]: outside, the constraint is the end posture and its s-derivatives are
    /// zero (the exact derivatives of the clamped curve), as HZD code commonly does.
    Saturate,
}

/// A gait and what is known about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    pub name: String,
    /// Rows q1..q4, columns alpha_0..alpha_6.
    pub alpha: Alpha,
    /// Phase at the beginning of a step (after impact).
    pub theta_plus: f64,
    /// Phase at the end of a step (before impact).
    pub theta_minus: f64,
    /// The pre-impact state on the periodic orbit.
    pub x_minus: State,
    /// Where the gait comes from (a citation, or the optimiser's settings).
    pub source: Option<String>,
    /// Free-form statistics written by the optimiser (cost, delta², z*, ...), kept verbatim.
    pub stats: Option<serde_json::Value>,
    /// How a controller following the gait treats s outside [0, 1] (a run's setting, not the
    /// file's: `phase` of a scenario).
    pub phase: PhaseMode,
}

/// The file form of a [`Gait`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GaitFile {
    name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    source: Option<String>,
    alpha: Vec<Vec<f64>>,
    theta_plus: f64,
    theta_minus: f64,
    x_minus: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stats: Option<serde_json::Value>,
}

/// Whether a gait file's text is a running gait's (`"kind": "run"`, book ch. 9; read by
/// `crate::running::gait`): the gait library tells the two kinds apart with it.
/// A file that is not JSON counts as a running gait when it names a `"kind"` (no walking gait
/// file has one), so that the running loader reports its real parse error.
pub fn is_running_text(text: &str) -> bool {
    match serde_json::from_str::<serde_json::Value>(text) {
        Ok(v) => v
            .get("kind")
            .and_then(|k| k.as_str())
            .is_some_and(|k| k == "run"),
        Err(_) => text.contains("\"kind\""),
    }
}

/// Bounds of a gait file's numbers: angles (rad), rates (rad/s), and how far x- may lie from
/// the gait's own end of step.
const MAX_ANGLE: f64 = std::f64::consts::TAU;
const MAX_RATE: f64 = 50.0;
const SURFACE_TOLERANCE: f64 = 0.05;

/// A gait file that cannot be used, with the reason.
#[derive(Debug, thiserror::Error)]
pub enum GaitError {
    #[error("cannot read gait file {path}: {message}")]
    Read { path: String, message: String },
    #[error("gait file {path} is not valid gait JSON: {message}")]
    Parse { path: String, message: String },
    #[error("gait file {path}: {message}")]
    Invalid { path: String, message: String },
}

impl Gait {
    /// The thesis gait: Bézier coefficients of Table 3.1, fixed point x- of (3.75),
    /// `theta+- ` from x- and its relabelling.
    pub fn thesis() -> Gait {
        Gait::from_json(
            include_str!("../../../assets/gaits/thesis.json"),
            "thesis.json",
        )
        .expect("the shipped thesis gait is valid")
    }

    /// Builds a gait whose phase range follows from `x_minus`: `theta- = c q-`,
    /// `theta+ = c R q-` (the relabelled pre-impact configuration, thesis 2.22).
    pub fn from_fixed_point(name: &str, alpha: Alpha, x_minus: State) -> Gait {
        Gait {
            name: name.into(),
            alpha,
            theta_plus: phase(&relabel(&x_minus.q)),
            theta_minus: phase(&x_minus.q),
            x_minus,
            source: None,
            stats: None,
            phase: PhaseMode::Extrapolate,
        }
    }

    /// The constraint `hd(s)` and its s-derivatives under the gait's [`PhaseMode`].
    pub fn constraint(&self, s: f64) -> bezier::BezierEval {
        match self.phase {
            PhaseMode::Saturate if !(0.0..=1.0).contains(&s) => {
                let mut e = bezier::evaluate(&self.alpha, s.clamp(0.0, 1.0));
                e.d1 = nalgebra::SVector::<f64, 4>::zeros();
                e.d2 = nalgebra::SVector::<f64, 4>::zeros();
                e
            }
            _ => bezier::evaluate(&self.alpha, s),
        }
    }

    /// Normalised phase `s = (theta - theta+) / (theta- - theta+)` (thesis 3.29).
    pub fn normalised_phase(&self, theta: f64) -> f64 {
        (theta - self.theta_plus) / self.phase_span()
    }

    /// `theta- - theta+`: the phase a step covers (`ds/dtheta` is its inverse).
    pub fn phase_span(&self) -> f64 {
        self.theta_minus - self.theta_plus
    }

    pub fn from_json(text: &str, path: &str) -> Result<Gait, GaitError> {
        let file: GaitFile = serde_json::from_str(text).map_err(|e| GaitError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| GaitError::Invalid {
            path: path.into(),
            message,
        };
        if file.alpha.len() != 4 || file.alpha.iter().any(|r| r.len() != 7) {
            let shape: Vec<usize> = file.alpha.iter().map(Vec::len).collect();
            return Err(invalid(format!(
                "`alpha` must be 4 rows of 7 coefficients (got rows of lengths {shape:?})"
            )));
        }
        if file.x_minus.len() != 10 {
            return Err(invalid(format!(
                "`x_minus` must have 10 entries (q1..q5, q1'..q5'), got {}",
                file.x_minus.len()
            )));
        }
        let finite = file
            .alpha
            .iter()
            .flatten()
            .chain(&file.x_minus)
            .all(|v| v.is_finite());
        if !finite || !file.theta_plus.is_finite() || !file.theta_minus.is_finite() {
            return Err(invalid("every number must be finite".into()));
        }
        // The phase increases along a step (thesis 3.29: s runs from 0 at θ+ to 1 at θ-).
        if file.theta_minus - file.theta_plus < 1e-6 {
            return Err(invalid(format!(
                "`theta_minus` ({}) must be greater than `theta_plus` ({}): the phase θ grows \
                 along a step (thesis 3.29)",
                file.theta_minus, file.theta_plus
            )));
        }
        if let Some((i, k, v)) = (0..4)
            .flat_map(|i| (0..7).map(move |k| (i, k)))
            .map(|(i, k)| (i, k, file.alpha[i][k]))
            .find(|(_, _, v)| v.abs() > MAX_ANGLE)
        {
            return Err(invalid(format!(
                "`alpha[{i}][{k}]` = {v} is not a joint angle (|alpha| <= 2π rad)"
            )));
        }
        let alpha = Alpha::from_fn(|i, k| file.alpha[i][k]);
        let mut x = [0.0; 10];
        x.copy_from_slice(&file.x_minus);
        let x_minus = State::from_array(x);
        if let Some(i) = (0..5).find(|&i| x_minus.q[i].abs() > MAX_ANGLE) {
            return Err(invalid(format!(
                "`x_minus[{i}]` = {} is not a joint angle (|q| <= 2π rad)",
                x_minus.q[i]
            )));
        }
        if let Some(i) = (0..5).find(|&i| x_minus.dq[i].abs() > MAX_RATE) {
            return Err(invalid(format!(
                "`x_minus[{}]` = {} is not a joint rate of a walker (|q'| <= {MAX_RATE} rad/s)",
                i + 5,
                x_minus.dq[i]
            )));
        }
        // x- lies on the gait's own surface: its phase is θ- and its body coordinates are the
        // constraints' end values α_6 (hd(1) = α_M, thesis 3.30), up to the rounding of
        // published coefficients (the thesis gait misses by 0.004 rad).
        let theta = phase(&x_minus.q);
        if (theta - file.theta_minus).abs() > SURFACE_TOLERANCE {
            return Err(invalid(format!(
                "`x_minus` has phase c q- = {theta:.4}, not `theta_minus` = {} (within \
                 {SURFACE_TOLERANCE} rad): x- is not the end of this gait's step",
                file.theta_minus
            )));
        }
        if let Some(i) =
            (0..4).find(|&i| (x_minus.q[i] - alpha[(i, DEGREE)]).abs() > SURFACE_TOLERANCE)
        {
            return Err(invalid(format!(
                "`x_minus[{i}]` = {} is off the gait's constraint at θ-, `alpha[{i}][{DEGREE}]` = {} \
                 (within {SURFACE_TOLERANCE} rad)",
                x_minus.q[i],
                alpha[(i, DEGREE)]
            )));
        }
        Ok(Gait {
            name: file.name,
            alpha,
            theta_plus: file.theta_plus,
            theta_minus: file.theta_minus,
            x_minus,
            source: file.source,
            stats: file.stats,
            phase: PhaseMode::Extrapolate,
        })
    }

    /// The gait at `path`, or the thesis gait when there is none.
    pub fn load_or_thesis(path: Option<&Path>) -> Result<Gait, GaitError> {
        path.map_or_else(|| Ok(Gait::thesis()), Gait::load)
    }

    pub fn load(path: &Path) -> Result<Gait, GaitError> {
        let text = walker_physics::text::read_text(path).map_err(|message| GaitError::Read {
            path: path.display().to_string(),
            message,
        })?;
        Gait::from_json(&text, &path.display().to_string())
    }

    pub fn to_json(&self) -> String {
        let file = GaitFile {
            name: self.name.clone(),
            source: self.source.clone(),
            alpha: (0..4)
                .map(|i| self.alpha.row(i).iter().copied().collect())
                .collect(),
            theta_plus: self.theta_plus,
            theta_minus: self.theta_minus,
            x_minus: self.x_minus.to_array().to_vec(),
            stats: self.stats.clone(),
        };
        serde_json::to_string_pretty(&file).expect("a gait serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_gait_phase_range_follows_from_its_fixed_point() {
        let g = Gait::thesis();
        let from_x = Gait::from_fixed_point("x", g.alpha, g.x_minus);
        assert!((g.theta_minus - from_x.theta_minus).abs() < 1e-12);
        assert!((g.theta_plus - from_x.theta_plus).abs() < 1e-12);
        assert!(
            g.theta_minus > g.theta_plus,
            "theta increases during a step"
        );
        assert_eq!(g.alpha[(0, 0)], 3.54);
        assert_eq!(g.alpha[(3, 6)], -0.36);
    }

    #[test]
    fn malformed_gaits_are_rejected_with_the_reason() {
        let good = Gait::thesis().to_json();
        let short = good.replacen("3.54,", "", 1);
        let e = Gait::from_json(&short, "g.json").unwrap_err().to_string();
        assert!(e.contains("alpha") && e.contains("g.json"), "{e}");
        let e = Gait::from_json("{", "g.json").unwrap_err().to_string();
        assert!(e.contains("not valid gait JSON"), "{e}");
        let back = Gait::from_json(&good, "g.json").unwrap();
        assert_eq!(back.alpha, Gait::thesis().alpha);
    }
}
