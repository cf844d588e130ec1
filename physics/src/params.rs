//! Physical parameters of the walker: thesis Table 2.1 (RABBIT).
//!
//! Inertias are about each link's own centre of mass (thesis eq. 2.4), centre-of-mass
//! distances are measured from the hip for the torso and femurs and from the knee for the
//! tibias, exactly as in the table. Parameter sets are TOML files in `assets/params/`.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// One rigid link: a uniform-free bar described by its mass, length, inertia about its centre
/// of mass, and the distance of that centre of mass from the link's upper joint
/// (hip for torso and femur, knee for tibia).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// kg
    pub mass: f64,
    /// m
    pub length: f64,
    /// kg m², about the link's centre of mass
    pub inertia: f64,
    /// m, from the hip (torso, femur) or the knee (tibia)
    pub com: f64,
}

/// Viscous joint friction acting on the relative joint rates: `-b * dq_i`, i = 1..4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// N m s, both hips
    pub hip: f64,
    /// N m s, both knees
    pub knee: f64,
}

/// The whole parameter set of the five-link walker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    pub torso: Link,
    pub femur: Link,
    pub tibia: Link,
    pub friction: Friction,
    /// m/s²
    pub gravity: f64,
}

/// A parameter that failed validation, named by its TOML path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamsError {
    #[error("parameter `{field}` must be a finite number greater than zero (got {value})")]
    NotPositive { field: &'static str, value: f64 },
    #[error("parameter `{field}` must be a finite number not below zero (got {value})")]
    Negative { field: &'static str, value: f64 },
    #[error("parameter `{field}` = {value} must lie within the link length {length}")]
    ComOutsideLink {
        field: &'static str,
        value: f64,
        length: f64,
    },
    #[error("parameter `{field}` = {value} is beyond a walker's scale (at most {max})")]
    TooLarge {
        field: &'static str,
        value: f64,
        max: f64,
    },
    #[error("cannot read parameter file {path}: {message}")]
    File { path: String, message: String },
}

impl Params {
    /// RABBIT, thesis Table 2.1: viscous friction hip 10, knee 5 N m s, g = 9.81.
    pub const RABBIT: Params = Params {
        torso: Link {
            mass: 12.0,
            length: 0.63,
            inertia: 1.33,
            com: 0.24,
        },
        femur: Link {
            mass: 6.8,
            length: 0.4,
            inertia: 0.47,
            com: 0.11,
        },
        tibia: Link {
            mass: 3.2,
            length: 0.4,
            inertia: 0.20,
            com: 0.24,
        },
        friction: Friction {
            hip: 10.0,
            knee: 5.0,
        },
        gravity: 9.81,
    };

    /// Total mass of the five links.
    pub fn total_mass(&self) -> f64 {
        self.torso.mass + 2.0 * (self.femur.mass + self.tibia.mass)
    }

    /// Leg length (femur + tibia), the scale of every geometric threshold.
    pub fn leg_length(&self) -> f64 {
        self.femur.length + self.tibia.length
    }

    /// The same walker with the torso mass multiplied by `scale` (a plant-model error).
    pub fn with_torso_mass_scale(mut self, scale: f64) -> Params {
        self.torso.mass *= scale;
        self
    }

    /// The same walker with each link's mass and inertia multiplied (a plant-model error,
    /// book §7.4.3).
    pub fn with_link_scales(mut self, torso: f64, femur: f64, tibia: f64) -> Params {
        for (link, k) in [
            (&mut self.torso, torso),
            (&mut self.femur, femur),
            (&mut self.tibia, tibia),
        ] {
            link.mass *= k;
            link.inertia *= k;
        }
        self
    }

    /// Rejects non-finite, zero or negative masses, lengths, inertias and gravity,
    /// negative friction, and centres of mass outside their link; names the field.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let positive = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ParamsError::NotPositive { field, value })
            }
        };
        // Bounds of reason: a walker of up to a tonne per link, ten metres, 1000 kg m², so a
        // typo like 1e308 is an error, not an overflow in the dynamics.
        let within = |field, value: f64, max: f64| {
            positive(field, value)?;
            if value > max {
                return Err(ParamsError::TooLarge { field, value, max });
            }
            Ok(())
        };
        let (t, f, b) = (&self.torso, &self.femur, &self.tibia);
        for (field, value, max) in [
            ("torso.mass", t.mass, 1e3),
            ("torso.length", t.length, 10.0),
            ("torso.inertia", t.inertia, 1e3),
            ("femur.mass", f.mass, 1e3),
            ("femur.length", f.length, 10.0),
            ("femur.inertia", f.inertia, 1e3),
            ("tibia.mass", b.mass, 1e3),
            ("tibia.length", b.length, 10.0),
            ("tibia.inertia", b.inertia, 1e3),
        ] {
            within(field, value, max)?;
        }
        for (field, link) in [("torso.com", t), ("femur.com", f), ("tibia.com", b)] {
            if !(link.com.is_finite() && link.com >= 0.0) {
                return Err(ParamsError::Negative {
                    field,
                    value: link.com,
                });
            }
            if link.com > link.length {
                return Err(ParamsError::ComOutsideLink {
                    field,
                    value: link.com,
                    length: link.length,
                });
            }
        }
        for (field, value) in [
            ("friction.hip", self.friction.hip),
            ("friction.knee", self.friction.knee),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamsError::Negative { field, value });
            }
            if value > 1e3 {
                return Err(ParamsError::TooLarge {
                    field,
                    value,
                    max: 1e3,
                });
            }
        }
        within("gravity", self.gravity, 100.0)
    }

    /// Parses and validates a TOML parameter set.
    pub fn from_toml(text: &str) -> Result<Params, ParamsError> {
        let params: Params = toml::from_str(text).map_err(|e| ParamsError::File {
            path: "<toml>".into(),
            message: e.message().to_string(),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// The parameters at `path`, or RABBIT when there is none.
    pub fn load_or_rabbit(path: Option<&Path>) -> Result<Params, ParamsError> {
        path.map_or(Ok(Params::RABBIT), Params::load)
    }

    /// Loads `assets/params/*.toml`-style files; the error names the file or the field.
    pub fn load(path: &Path) -> Result<Params, ParamsError> {
        let text = crate::text::read_text(path).map_err(|message| ParamsError::File {
            path: path.display().to_string(),
            message,
        })?;
        Params::from_toml(&text).map_err(|e| match e {
            ParamsError::File { message, .. } => ParamsError::File {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }
}

impl Default for Params {
    fn default() -> Self {
        Params::RABBIT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rabbit_is_valid_and_weighs_32_kg() {
        Params::RABBIT.validate().unwrap();
        assert!((Params::RABBIT.total_mass() - 32.0).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_bad_field() {
        let mut p = Params::RABBIT;
        p.femur.mass = -1.0;
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("femur.mass"), "{msg}");
        let mut p = Params::RABBIT;
        p.tibia.inertia = f64::NAN;
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("tibia.inertia")
        );
        let mut p = Params::RABBIT;
        p.torso.length = 0.0;
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("torso.length")
        );
        let mut p = Params::RABBIT;
        p.friction.knee = -5.0;
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("friction.knee")
        );
    }

    #[test]
    fn toml_round_trip_and_unknown_fields_rejected() {
        let text = toml::to_string(&Params::RABBIT).unwrap();
        assert_eq!(Params::from_toml(&text).unwrap(), Params::RABBIT);
        let bad = text.replace("gravity", "gravty");
        assert!(Params::from_toml(&bad).is_err());
    }
}
