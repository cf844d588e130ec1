//! Timed events of a scenario (`[[event]]` tables): changes of a run at a simulation time,
//! applied at the first control tick at or after it. The window records every input that
//! changes a run as events stamped with their tick, so a saved run replays bit for bit.
//!
//! ```toml
//! [[event]]
//! t = 0.25
//! push = [35.0, 0.0]      # N on the torso centre of mass, held until the next push event
//! [[event]]
//! t = 1.0
//! torso_mass_scale = 1.5  # the plant only; the controller keeps the nominal model
//! [[event]]
//! t = 3.0
//! controller = "mpc-plus" # now; also noise_percent, and gait/speed (at the next impact)
//! [[event]]
//! t = 4.0
//! residual = [5.0, 0.0, 0.0, 0.0]  # N m added to the controller's torques from now on;
//!                                  # or `torques = [...]`, the motors driven directly
//! [[event]]
//! t = 5.0
//! stride = "pi"           # a stride-to-stride layer from now on (off, pi, library, library+pi)
//! lean = true             # the lean layer on or off (the scenario's `[lean]` settings)
//! ```

use super::layers::StrideMode;
use super::limits::MAX_TORSO_MASS_SCALE;
use crate::controllers::CONTROLLERS;
use serde::Serialize;
use std::path::{Path, PathBuf};
use walker_physics::Vec2;

/// One timed change of a run. Several changes in one event apply in the order of the fields.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Event {
    /// s; the event applies at the first control tick at or after `t`.
    pub t: f64,
    /// N on the torso centre of mass (x forward, y up), held until the next push event. Adds
    /// to the `[[push]]` windows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub push: Option<[f64; 2]>,
    /// Multiplies the plant's nominal torso mass from now on (as the window's slider).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torso_mass_scale: Option<f64>,
    /// Input noise from now on, percent; the noise stream restarts from the scenario's seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_percent: Option<f64>,
    /// Switches the controller now, on the gait being followed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// Switches to this gait file at the next impact, through one transition step (book
    /// 7.11–7.13).
    /// (Boxed, as the motors below: the window logs an event per tick while the mouse drags,
    /// so an event is kept to 128 bytes, and 2^19 of them to 64 MiB.)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gait: Option<Box<Path>>,
    /// Switches to the library gait of this speed (m/s) at the next impact, one library
    /// speed per step (the window's speed selector).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// What drives the motors from now on (`residual` or `torques`), and the layers over the
    /// controller (`stride`, `lean`).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub more: Option<Box<More>>,
}

/// The keys an event holds rarely, boxed: `residual`, `torques`, `stride` and `lean`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct More {
    /// N m on q1..q4 added to the controller's torques from now on, the sum clipped to the
    /// motor limits (a learning agent's residual action, `walker.envs`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual: Option<[f64; 4]>,
    /// N m on q1..q4 driving the motors directly from now on (clipped to the motor limits);
    /// the controller only follows the steps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torques: Option<[f64; 4]>,
    /// The stride-to-stride layer from now on (PI restarts on the gait being walked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride: Option<StrideMode>,
    /// The lean layer on or off from now on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lean: Option<bool>,
}

impl More {
    fn with(set: impl FnOnce(&mut More)) -> More {
        let mut m = More::default();
        set(&mut m);
        m
    }
}

/// One change, as applied.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    Push(Vec2),
    TorsoMassScale(f64),
    NoisePercent(f64),
    Controller(String),
    Gait(PathBuf),
    Speed(f64),
    Residual([f64; 4]),
    Torques([f64; 4]),
    Stride(StrideMode),
    Lean(bool),
}

/// The keys an `[[event]]` table may hold.
pub const KEYS: &[&str] = &[
    "t",
    "push",
    "torso_mass_scale",
    "noise_percent",
    "controller",
    "gait",
    "speed",
    "residual",
    "torques",
    "stride",
    "lean",
];

/// A bad event: its index in the list, the key, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("event[{index}]{}: {message}", field_suffix(.field))]
pub struct EventError {
    pub index: usize,
    pub field: Option<&'static str>,
    pub message: String,
}

fn field_suffix(field: &Option<&'static str>) -> String {
    field.map_or(String::new(), |f| format!(".{f}"))
}

impl Event {
    /// An event holding one change.
    pub fn at(t: f64, change: Change) -> Event {
        let mut e = Event {
            t,
            ..Event::default()
        };
        match change {
            Change::Push(f) => e.push = Some([f.x, f.y]),
            Change::TorsoMassScale(v) => e.torso_mass_scale = Some(v),
            Change::NoisePercent(v) => e.noise_percent = Some(v),
            Change::Controller(c) => e.controller = Some(c),
            Change::Gait(g) => e.gait = Some(g.into_boxed_path()),
            Change::Speed(v) => e.speed = Some(v),
            Change::Residual(u) => e.more = Some(Box::new(More::with(|m| m.residual = Some(u)))),
            Change::Torques(u) => e.more = Some(Box::new(More::with(|m| m.torques = Some(u)))),
            Change::Stride(v) => e.more = Some(Box::new(More::with(|m| m.stride = Some(v)))),
            Change::Lean(v) => e.more = Some(Box::new(More::with(|m| m.lean = Some(v)))),
        }
        e
    }

    /// The changes of this event, in the order they apply.
    pub fn changes(&self) -> Vec<Change> {
        let mut out = Vec::new();
        if let Some([x, y]) = self.push {
            out.push(Change::Push(Vec2::new(x, y)));
        }
        if let Some(v) = self.torso_mass_scale {
            out.push(Change::TorsoMassScale(v));
        }
        if let Some(v) = self.noise_percent {
            out.push(Change::NoisePercent(v));
        }
        if let Some(c) = &self.controller {
            out.push(Change::Controller(c.clone()));
        }
        if let Some(g) = &self.gait {
            out.push(Change::Gait(g.to_path_buf()));
        }
        if let Some(v) = self.speed {
            out.push(Change::Speed(v));
        }
        if let Some(m) = &self.more {
            if let Some(u) = m.residual {
                out.push(Change::Residual(u));
            }
            if let Some(u) = m.torques {
                out.push(Change::Torques(u));
            }
            if let Some(v) = m.stride {
                out.push(Change::Stride(v));
            }
            if let Some(v) = m.lean {
                out.push(Change::Lean(v));
            }
        }
        out
    }

    /// Reads the `index`-th `[[event]]` table, naming the key that is wrong.
    pub fn from_toml(index: usize, value: toml::Value) -> Result<Event, EventError> {
        let err = |field, message: String| EventError {
            index,
            field,
            message,
        };
        let toml::Value::Table(table) = value else {
            return Err(err(
                None,
                "must be a table (write each event as an `[[event]]` section)".into(),
            ));
        };
        if let Some(k) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(err(
                None,
                format!("unknown key `{k}` (an event may hold {})", KEYS.join(", ")),
            ));
        }
        let number = |key: &'static str| -> Result<Option<f64>, EventError> {
            match table.get(key) {
                None => Ok(None),
                Some(toml::Value::Float(v)) => Ok(Some(*v)),
                Some(toml::Value::Integer(v)) => Ok(Some(*v as f64)),
                Some(other) => Err(err(
                    Some(key),
                    format!("must be a number (got {})", other.type_str()),
                )),
            }
        };
        let text = |key: &'static str| -> Result<Option<String>, EventError> {
            match table.get(key) {
                None => Ok(None),
                Some(toml::Value::String(s)) => Ok(Some(s.clone())),
                Some(other) => Err(err(
                    Some(key),
                    format!("must be a string (got {})", other.type_str()),
                )),
            }
        };
        let t = number("t")?.ok_or_else(|| {
            err(
                Some("t"),
                "missing: every event needs its time `t` (s)".into(),
            )
        })?;
        let push = numbers::<2>(&table, "push", "two numbers [forward, up] (N)")
            .map_err(|(f, m)| err(f, m))?;
        let residual = numbers::<4>(&table, "residual", "four torques [q1, q2, q3, q4] (N m)")
            .map_err(|(f, m)| err(f, m))?;
        let torques = numbers::<4>(&table, "torques", "four torques [q1, q2, q3, q4] (N m)")
            .map_err(|(f, m)| err(f, m))?;
        let stride = text("stride")?
            .map(|v| {
                StrideMode::parse(&v).ok_or_else(|| {
                    err(
                        Some("stride"),
                        format!("must be one of {} (got `{v}`)", StrideMode::names()),
                    )
                })
            })
            .transpose()?;
        let lean = match table.get("lean") {
            None => None,
            Some(toml::Value::Boolean(b)) => Some(*b),
            Some(other) => {
                return Err(err(
                    Some("lean"),
                    format!("must be true or false (got {})", other.type_str()),
                ));
            }
        };
        let more = More {
            residual,
            torques,
            stride,
            lean,
        };
        Ok(Event {
            t,
            push,
            torso_mass_scale: number("torso_mass_scale")?,
            noise_percent: number("noise_percent")?,
            controller: text("controller")?,
            gait: text("gait")?.map(|g| PathBuf::from(g).into_boxed_path()),
            speed: number("speed")?,
            more: (more != More::default()).then(|| Box::new(more)),
        })
    }
}

/// The array of `N` numbers under `key`, if any; the error names the key and says `what`.
fn numbers<const N: usize>(
    table: &toml::Table,
    key: &'static str,
    what: &str,
) -> Result<Option<[f64; N]>, (Option<&'static str>, String)> {
    let Some(value) = table.get(key) else {
        return Ok(None);
    };
    let bad = || (Some(key), format!("must be {what}"));
    let toml::Value::Array(items) = value else {
        return Err(bad());
    };
    if items.len() != N {
        return Err(bad());
    }
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(items) {
        *o = match v {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            _ => return Err(bad()),
        };
    }
    Ok(Some(out))
}

/// Checks an event list: times finite, non-negative and in order, every event changing
/// something, every value one a run can use. (Gait files and library speeds are checked when
/// the run is built: they need the disk.)
pub fn validate(events: &[Event]) -> Result<(), EventError> {
    let mut previous = 0.0;
    for (index, e) in events.iter().enumerate() {
        let err = |field, message: String| EventError {
            index,
            field: Some(field),
            message,
        };
        if !(e.t.is_finite() && e.t >= 0.0) {
            return Err(err(
                "t",
                format!("must be a finite time >= 0 s (got {})", e.t),
            ));
        }
        if e.t < previous {
            return Err(err(
                "t",
                format!(
                    "must not be before the previous event's ({previous} s): events are listed \
                     in time order (got {})",
                    e.t
                ),
            ));
        }
        previous = e.t;
        if e.changes().is_empty() {
            return Err(EventError {
                index,
                field: None,
                message: format!(
                    "changes nothing: give at least one of {}",
                    KEYS[1..].join(", ")
                ),
            });
        }
        if let Some(p) = e.push
            && !p.iter().all(|v| v.is_finite())
        {
            return Err(err(
                "push",
                format!("must be finite (N) (got [{}, {}])", p[0], p[1]),
            ));
        }
        if let Some(v) = e.torso_mass_scale
            && !(v > 0.0 && v <= MAX_TORSO_MASS_SCALE)
        {
            return Err(err(
                "torso_mass_scale",
                format!("must be a number in (0, {MAX_TORSO_MASS_SCALE}] (got {v})"),
            ));
        }
        if let Some(v) = e.noise_percent
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(err(
                "noise_percent",
                format!("must be a finite percentage >= 0 (got {v})"),
            ));
        }
        if let Some(c) = &e.controller
            && !CONTROLLERS.iter().any(|k| k.name == c)
        {
            let names: Vec<_> = CONTROLLERS.iter().map(|k| k.name).collect();
            return Err(err(
                "controller",
                format!("unknown controller `{c}` (available: {})", names.join(", ")),
            ));
        }
        let motors = e.more.as_deref().cloned().unwrap_or_default();
        for (key, u) in [("residual", motors.residual), ("torques", motors.torques)] {
            if let Some(u) = u
                && !u.iter().all(|v| v.is_finite())
            {
                return Err(err(key, format!("must be finite (N m) (got {u:?})")));
            }
        }
        if motors.residual.is_some() && motors.torques.is_some() {
            return Err(err(
                "torques",
                "an event drives the motors one way: give `residual` or `torques`, not both".into(),
            ));
        }
        if let Some(v) = e.speed
            && !(v.is_finite() && v > 0.0)
        {
            return Err(err(
                "speed",
                format!("must be a positive speed (m/s) (got {v})"),
            ));
        }
    }
    Ok(())
}
