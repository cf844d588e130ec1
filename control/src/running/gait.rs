//! A running gait (book §9.5): the stance phase's virtual constraints and the flight's
//! free coefficient on the orbit, `a5*`.
//!
//! The stance phase is an HZD stance like walking's, a Bézier `q_b = h_d(θ)` in the phase
//! `θ = c q` (9.2) (the book regresses a degree-4 polynomial; the walking gaits' degree-6
//! Bézier is used here, so one gait type serves both), from `θ+` (the landing
//! configuration `q0^{s+}`) to `θ−` (take-off, `q0^{s−}`), which unlike walking's are not
//! relabellings of each other. `x_minus` is the take-off state on the orbit. The flight
//! needs nothing else: its polynomial follows from the take-off and the landing
//! ([`super::flight`]), except `a5*`, the coefficient the orbit's own flight uses.
//!
//! The file: `{"kind": "run", "name", "stance": {a walking gait file's fields}, "a5": [4],
//! "source"?, "stats"?}`.

use super::flight::{Body, FlightError, FlightPlan, LandingTarget, flight_torques};
use crate::controllers::ctpd::Gains;
use crate::gait::{Gait, GaitError};
use serde::{Deserialize, Serialize};
use std::path::Path;
use walker_physics::Model;
use walker_physics::running::flight::FlightState;
use walker_physics::{Torques, Vec2};

/// The least flight a running gait's orbit must have, s (a "run" without one walks).
pub const MIN_FLIGHT_TIME: f64 = 0.01;

/// A running gait.
#[derive(Debug, Clone, PartialEq)]
pub struct RunGait {
    pub name: String,
    pub stance: Gait,
    /// `a5*` of the orbit's flight (rad).
    pub a5: Body,
    pub source: Option<String>,
    pub stats: Option<serde_json::Value>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunGaitFile {
    kind: String,
    name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    source: Option<String>,
    stance: serde_json::Value,
    a5: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stats: Option<serde_json::Value>,
}

/// The flight gains (9.20): `Kp = ω²`, `Kd = 2ω`, critically damped at ω = 30 rad/s. The
/// book gives none (SEED-ROBOTS A4.5); the walking gains' time constants (0.1–0.2 s) are as
/// long as a flight (0.13 s), so a landing would keep most of the hold's tracking error: at
/// 1 kHz the walking gains land 8 mrad off the landing configuration, these 0.8 mrad.
pub fn flight_gains() -> Gains {
    Gains::uniform(900.0, 60.0)
}

impl RunGait {
    /// Whether a gait file's text is a running gait's (`"kind": "run"`).
    pub fn is_running(text: &str) -> bool {
        crate::gait::is_running_text(text)
    }

    /// Reads and checks a running gait on `model`: the numbers are finite, the orbit's
    /// take-off flies (a landing the ballistic centre of mass reaches, a torso solution, at
    /// least [`MIN_FLIGHT_TIME`] in the air) and leaves the ground (`y1'' > 0` under the
    /// flight controller's first torques).
    pub fn from_json(text: &str, path: &str, model: &Model) -> Result<RunGait, GaitError> {
        let file: RunGaitFile = serde_json::from_str(text).map_err(|e| GaitError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| GaitError::Invalid {
            path: path.into(),
            message,
        };
        if file.kind != "run" {
            return Err(invalid(format!(
                "`kind` is \"{}\": a running gait's is \"run\"",
                file.kind
            )));
        }
        if file.a5.len() != 4 || !file.a5.iter().all(|v| v.is_finite() && v.abs() <= 100.0) {
            return Err(invalid(format!(
                "`a5` must be 4 finite coefficients of at most 100 rad (got {:?})",
                file.a5
            )));
        }
        let mut stance_value = file.stance;
        if let Some(obj) = stance_value.as_object_mut() {
            obj.entry("name").or_insert(file.name.clone().into());
        }
        let stance = Gait::from_json(&stance_value.to_string(), &format!("{path} (`stance`)"))?;
        let gait = RunGait {
            name: file.name,
            stance,
            a5: Body::from_column_slice(&file.a5),
            source: file.source,
            stats: file.stats,
        };
        gait.check(model).map_err(invalid)?;
        Ok(gait)
    }

    pub fn load(path: &Path, model: &Model) -> Result<RunGait, GaitError> {
        let text = walker_physics::text::read_text(path).map_err(|message| GaitError::Read {
            path: path.display().to_string(),
            message,
        })?;
        RunGait::from_json(&text, &path.display().to_string(), model)
    }

    pub fn to_json(&self) -> String {
        let mut stance: serde_json::Value =
            serde_json::from_str(&self.stance.to_json()).expect("a gait serialises");
        if let Some(obj) = stance.as_object_mut() {
            obj.remove("name");
            obj.remove("stats");
            obj.remove("source");
        }
        let file = RunGaitFile {
            kind: "run".into(),
            name: self.name.clone(),
            source: self.source.clone(),
            stance,
            a5: self.a5.iter().copied().collect(),
            stats: self.stats.clone(),
        };
        serde_json::to_string_pretty(&file).expect("a running gait serialises")
    }

    /// The landing the flights aim at.
    pub fn landing(&self, model: &Model) -> LandingTarget {
        LandingTarget::of(model, &self.stance)
    }

    /// The orbit's flight: planned from the take-off state `x_minus`, its foot at the origin.
    pub fn orbit_flight(&self, model: &Model) -> Result<FlightPlan, FlightError> {
        let take_off = FlightState::from_stance(model, &self.stance.x_minus, Vec2::zeros());
        FlightPlan::new(model, &self.landing(model), &take_off, &self.a5)
    }

    /// The flight controller's torques at a take-off state and the vertical acceleration of
    /// the leg that leaves the ground under them.
    pub fn take_off_lift(&self, model: &Model, plan: &FlightPlan) -> (Torques, f64) {
        let gains = flight_gains();
        let u = flight_torques(model, plan, &plan.take_off, (&gains.kp, &gains.kd), 0.0);
        let acc = model.flight_acceleration(&plan.take_off, &u, None);
        (u, plan.take_off.leg_end_one_acceleration(model, &acc).y)
    }

    fn check(&self, model: &Model) -> Result<(), String> {
        let plan = self.orbit_flight(model).map_err(|e| {
            format!(
                "the take-off state `stance.x_minus` has no flight to the landing at \
                 `stance.theta_plus`: {}",
                match e {
                    FlightError::NoLanding =>
                        "the centre of mass never comes down to the landing height",
                    FlightError::NotForward => "the centre of mass does not move forward",
                    FlightError::NoTorsoSolution => "no `a5` lands the torso at its angle",
                }
            )
        })?;
        if plan.flight_time < MIN_FLIGHT_TIME {
            return Err(format!(
                "the orbit's flight lasts {:.4} s, less than {MIN_FLIGHT_TIME} s: no flight \
                 (`stance.x_minus` takes off too slowly upward)",
                plan.flight_time
            ));
        }
        let (u, lift) = self.take_off_lift(model, &plan);
        if lift.is_nan() || lift <= 0.0 || !u.iter().all(|v| v.is_finite()) {
            return Err(format!(
                "at take-off (`stance.x_minus`) the foot would need to pull on the ground: the \
                 flight controller's torques give it a vertical acceleration of {lift:.3} m/s², \
                 not > 0 (book §3.5)"
            ));
        }
        Ok(())
    }
}
