//! The layers a run puts over its controller, as a scenario names them: the stride-to-stride
//! layer (`[stride]`, `--stride`, an event's `stride`). A leaf module: the scenario file and
//! its events both use it.

use serde::{Deserialize, Serialize};

/// Which stride-to-stride layer runs over the controller (`[stride] mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StrideMode {
    #[default]
    Off,
    /// Event-based PI control of the average walking rate, book §7.3
    /// ([`crate::controllers::stride`]).
    Pi,
    /// Gait adaptation: at each impact the library gait nearest the post-impact state,
    /// through a transition step ([`crate::controllers::stride::LibraryAdaptation`]).
    Library,
    /// Both: gait adaptation from the library, and event-based PI control of the walking rate
    /// on whichever library gait the walker is on (restarted on each at its first impact).
    #[serde(rename = "library+pi")]
    LibraryPi,
}

impl StrideMode {
    /// Every layer, in the order the window lists them.
    pub const ALL: [StrideMode; 4] = [
        StrideMode::Off,
        StrideMode::Pi,
        StrideMode::Library,
        StrideMode::LibraryPi,
    ];

    /// The layer's name, as `--stride`, `[stride] mode`, an event and a sweep's `stride` axis
    /// take it (the serde names).
    pub fn name(self) -> &'static str {
        match self {
            StrideMode::Off => "off",
            StrideMode::Pi => "pi",
            StrideMode::Library => "library",
            StrideMode::LibraryPi => "library+pi",
        }
    }

    /// The layer named `name`, if any.
    pub fn parse(name: &str) -> Option<StrideMode> {
        StrideMode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Every name, for messages: `off, pi, library, library+pi`.
    pub fn names() -> String {
        StrideMode::ALL.map(StrideMode::name).join(", ")
    }

    /// Whether the layer runs PI control of the walking rate.
    pub fn pi(self) -> bool {
        matches!(self, StrideMode::Pi | StrideMode::LibraryPi)
    }

    /// Whether the layer adapts the gait from the library.
    pub fn library(self) -> bool {
        matches!(self, StrideMode::Library | StrideMode::LibraryPi)
    }
}

/// The stride-to-stride layer (`[stride]` table; `--stride pi --stride-kp --stride-ki
/// --speed-target`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StrideSpec {
    pub mode: StrideMode,
    /// K_P and K_I of (7.23) (the book's examples: 5 and 2).
    pub kp: f64,
    pub ki: f64,
    /// η*, m/s; `None`: the gait's own average walking rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_target: Option<f64>,
    /// The first step whose start updates the gait (book §7.4.2 starts on the second, 1).
    pub from_step: usize,
    /// `[output, k]`: update this coefficient `α_k` of output q1..q4 instead of the one the
    /// test of (7.28) ranks first (book §7.4.1 used the swing femur's mid-step one, [2, 3]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coefficient: Option<[usize; 2]>,
}

impl Default for StrideSpec {
    fn default() -> Self {
        StrideSpec {
            mode: StrideMode::Off,
            kp: 5.0,
            ki: 2.0,
            speed_target: None,
            from_step: 0,
            coefficient: None,
        }
    }
}

impl StrideSpec {
    pub(super) fn is_off(&self) -> bool {
        *self == StrideSpec::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `name` and `parse` agree with the names the scenario file (serde) uses.
    #[test]
    fn every_layer_is_named_as_the_scenario_file_names_it() {
        for m in StrideMode::ALL {
            assert_eq!(StrideMode::parse(m.name()), Some(m));
            assert_eq!(serde_json::to_value(m).unwrap(), m.name());
        }
        assert_eq!(StrideMode::parse("fast"), None);
        assert_eq!(StrideMode::names(), "off, pi, library, library+pi");
    }
}
