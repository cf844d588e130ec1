//! The messages between the page and its session, as JSON text frames.
//!
//! Page → server ([`Input`]): each is validated before it touches the simulation (finite
//! numbers inside the window's ranges, names from the registries); a bad one gets an
//! `{"type": "error", "message": …}` reply and changes nothing. At most [`RATE`] messages a
//! second are taken, with bursts of [`BURST`]; past that they are refused with an error
//! reply, and a client that keeps flooding is disconnected.
//!
//! Server → page: `hello` (the choices: controllers, library speeds, stride layers, the
//! sliders' ranges and the torque limits; for a walker with feet its gaits, the window's
//! colours and what is not yet for it, `serve/feet.rs`), again after a robot switch, then a
//! `frame` about 60 times a second (the skeleton as links and contact points, or a walker
//! with feet's bones and markers; the push, the fall, the clock, the latest sample for the
//! plots), `recording` (the run as a scenario file, on `save`), and `error`.

use crate::viewer::live::{MASS_SCALE_RANGE, NOISE_RANGE, SPEED_RANGE};
use serde::Deserialize;
use std::time::Instant;
use walker_sim::control::controllers::CONTROLLERS;
use walker_sim::control::scenario::StrideMode;
use walker_sim::physics::Vec2;

/// Messages a second the session takes, and the burst above it.
pub const RATE: f64 = 200.0;
pub const BURST: f64 = 400.0;
/// Refused messages, less [`RATE`] a second, after which the client is disconnected: a
/// client over the rate now and then is only refused; one that floods is cut off.
pub const FLOOD: f64 = 2000.0;
/// How far from the walker a drag anchor may be (m).
pub const DRAG_REACH: f64 = 50.0;

/// The latest simulated time a page may start at (`?at=T`): the timeline's length.
pub const MAX_AT: f64 = crate::viewer::live::TIMELINE_S;

/// Checks `?at=T`: the simulated time (s) a session starts paused at.
pub fn parse_at(text: &str) -> Result<f64, String> {
    let shown: String = text.chars().take(40).collect();
    match text.parse::<f64>() {
        Ok(t) if (0.0..=MAX_AT).contains(&t) => Ok(t),
        _ => Err(format!(
            "?at={shown}: must be a number of seconds in [0, {MAX_AT}]"
        )),
    }
}

/// What the page asks.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Input {
    /// The mouse spring's anchor, world coordinates (m).
    Drag {
        x: f64,
        y: f64,
    },
    Release {},
    /// The push button (the window's default push).
    Push {},
    Pause {
        paused: bool,
    },
    Reset {},
    /// Simulated seconds per wall second (the window's *speed ×* slider).
    Rate {
        scale: f64,
    },
    Mass {
        scale: f64,
    },
    Noise {
        percent: f64,
    },
    Controller {
        name: String,
    },
    /// A library speed, from the next impact.
    Speed {
        speed: f64,
    },
    /// A gait file of the library folder, by name, from the next impact.
    Gait {
        name: String,
    },
    Stride {
        mode: String,
    },
    /// Another robot of `assets/robots/`, by name: a new run.
    Robot {
        name: String,
    },
    /// Shows the run at simulated time `t` (the timeline).
    Seek {
        t: f64,
    },
    /// Asks for the run as a scenario file.
    Save {},
    /// Asks for the run kept as one HTML file that plays it offline.
    Export {},
}

/// A validated input, ready for the session.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Drag(Vec2),
    Release,
    Push,
    Pause(bool),
    Reset,
    Rate(f64),
    Mass(f64),
    Noise(f64),
    Controller(String),
    Speed(f64),
    /// The index of a gait in [`Choices::gaits`].
    Gait(usize),
    Stride(StrideMode),
    /// The file of a robot of [`Choices::robots`].
    Robot(std::path::PathBuf),
    Seek(f64),
    Save,
    Export,
}

/// What a page may choose from: the library's speeds, its gait files and the robots the
/// simulator runs (by name: no message names a path).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Choices {
    pub speeds: Vec<f64>,
    pub gaits: Vec<String>,
    pub robots: Vec<String>,
}

impl Choices {
    /// The robots of `assets/robots/` the simulator runs: RABBIT's shape, or a walker with
    /// feet (book ch. 10).
    pub fn runnable_robots() -> Vec<String> {
        walker_sim::feet::runnable_robots()
    }
}

/// Parses and checks one message; the error is one line for the reply.
pub fn parse(text: &str, choices: &Choices) -> Result<Action, String> {
    let speeds = &choices.speeds;
    let input: Input = serde_json::from_str(text).map_err(|e| format!("bad message: {e}"))?;
    let finite = |what: &str, v: f64| {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{what} must be a finite number"))
        }
    };
    let within = |what: &str, v: f64, (lo, hi): (f64, f64)| {
        if (lo..=hi).contains(&finite(what, v)?) {
            Ok(v)
        } else {
            Err(format!("{what} must be in [{lo}, {hi}] (got {v})"))
        }
    };
    Ok(match input {
        Input::Drag { x, y } => {
            let (x, y) = (finite("drag x", x)?, finite("drag y", y)?);
            if y.abs() > DRAG_REACH || x.abs() > 1e6 {
                return Err(format!("drag anchor ({x}, {y}) is out of reach"));
            }
            Action::Drag(Vec2::new(x, y))
        }
        Input::Release {} => Action::Release,
        Input::Push {} => Action::Push,
        Input::Pause { paused } => Action::Pause(paused),
        Input::Reset {} => Action::Reset,
        Input::Rate { scale } => Action::Rate(within("speed ×", scale, SPEED_RANGE)?),
        Input::Mass { scale } => Action::Mass(within("torso mass scale", scale, MASS_SCALE_RANGE)?),
        Input::Noise { percent } => Action::Noise(within("noise percent", percent, NOISE_RANGE)?),
        Input::Controller { name } => {
            if !CONTROLLERS.iter().any(|c| c.name == name) {
                return Err(format!(
                    "unknown controller `{}`",
                    name.chars().take(40).collect::<String>()
                ));
            }
            Action::Controller(name)
        }
        Input::Speed { speed } => {
            let speed = finite("speed", speed)?;
            if !speeds.iter().any(|s| (s - speed).abs() < 1e-6) {
                return Err(format!("no library gait walks at {speed} m/s"));
            }
            Action::Speed(speed)
        }
        Input::Gait { name } => match choices.gaits.iter().position(|g| *g == name) {
            Some(i) => Action::Gait(i),
            None => {
                return Err(format!(
                    "no gait `{}` in the library",
                    name.chars().take(40).collect::<String>()
                ));
            }
        },
        Input::Stride { mode } => Action::Stride(match mode.as_str() {
            "off" => StrideMode::Off,
            "pi" => StrideMode::Pi,
            "library" => StrideMode::Library,
            "library+pi" => StrideMode::LibraryPi,
            _ => return Err("stride must be one of off, pi, library, library+pi".into()),
        }),
        Input::Robot { name } => {
            if !choices.robots.contains(&name) {
                return Err(format!(
                    "no robot `{}` the simulator runs (robots: {})",
                    name.chars().take(40).collect::<String>(),
                    choices.robots.join(", ")
                ));
            }
            Action::Robot(walker_sim::physics::robot::find(&name))
        }
        Input::Seek { t } => Action::Seek(finite("seek t", t)?),
        Input::Save {} => Action::Save,
        Input::Export {} => Action::Export,
    })
}

/// A token bucket: [`RATE`] a second, [`BURST`] deep.
#[derive(Debug, Clone)]
pub struct RateLimit {
    tokens: f64,
    last: Instant,
    /// Messages refused so far.
    pub refused: usize,
    /// Refusals, decaying at [`RATE`] a second ([`FLOOD`]).
    strikes: f64,
}

impl Default for RateLimit {
    fn default() -> Self {
        RateLimit {
            tokens: BURST,
            last: Instant::now(),
            refused: 0,
            strikes: 0.0,
        }
    }
}

impl RateLimit {
    /// Whether one more message may be taken now.
    pub fn take(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * RATE).min(BURST);
        self.strikes = (self.strikes - dt * RATE).max(0.0);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            self.refused += 1;
            self.strikes += 1.0;
            false
        }
    }

    /// Whether the client floods: refusals faster than they decay, past [`FLOOD`].
    pub fn flooding(&self) -> bool {
        self.strikes > FLOOD
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn choices() -> Choices {
        Choices {
            speeds: vec![0.5, 0.6],
            gaits: vec!["hzd-0.5.json".into(), "thesis.json".into()],
            robots: vec!["rabbit".into(), "feet7".into()],
        }
    }

    #[test]
    fn good_messages_become_actions() {
        assert_eq!(
            parse(r#"{"type":"drag","x":1.5,"y":0.9}"#, &choices()),
            Ok(Action::Drag(Vec2::new(1.5, 0.9)))
        );
        assert_eq!(
            parse(r#"{"type":"mass","scale":2}"#, &choices()),
            Ok(Action::Mass(2.0))
        );
        assert_eq!(
            parse(r#"{"type":"controller","name":"mpc-plus"}"#, &choices()),
            Ok(Action::Controller("mpc-plus".into()))
        );
        assert_eq!(
            parse(r#"{"type":"speed","speed":0.6}"#, &choices()),
            Ok(Action::Speed(0.6))
        );
        assert_eq!(
            parse(r#"{"type":"gait","name":"thesis.json"}"#, &choices()),
            Ok(Action::Gait(1))
        );
        assert_eq!(
            parse(r#"{"type":"stride","mode":"library+pi"}"#, &choices()),
            Ok(Action::Stride(StrideMode::LibraryPi))
        );
        assert_eq!(
            parse(r#"{"type":"robot","name":"rabbit"}"#, &choices()),
            Ok(Action::Robot(walker_sim::physics::robot::find("rabbit")))
        );
        assert_eq!(
            parse(r#"{"type":"robot","name":"feet7"}"#, &choices()),
            Ok(Action::Robot(walker_sim::physics::robot::find("feet7")))
        );
        assert_eq!(
            parse(r#"{"type":"rate","scale":0.25}"#, &choices()),
            Ok(Action::Rate(0.25))
        );
        // The robots the page offers: RABBIT and the walkers with feet of assets/robots.
        assert_eq!(
            Choices::runnable_robots(),
            ["feet7", "rabbit", "rabbit-feet"]
        );
    }

    /// Every hostile message is refused in one line, naming what is wrong.
    #[test]
    fn bad_messages_are_refused_naming_the_fault() {
        for (text, needle) in [
            ("", "bad message"),
            ("not json", "bad message"),
            ("[1,2]", "bad message"),
            (r#"{"type":"teleport"}"#, "unknown variant"),
            (
                r#"{"type":"robot","name":"atlas"}"#,
                "no robot `atlas` the simulator runs (robots: rabbit, feet7)",
            ),
            (
                r#"{"type":"rate","scale":0}"#,
                "speed × must be in [0.1, 4]",
            ),
            (r#"{"type":"rate","scale":"fast"}"#, "bad message"),
            (
                r#"{"type":"robot","name":"../../etc/passwd"}"#,
                "no robot `../../etc/passwd`",
            ),
            (r#"{"type":"drag","x":1}"#, "missing field `y`"),
            (r#"{"type":"drag","x":1,"y":2,"z":3}"#, "unknown field `z`"),
            (r#"{"type":"drag","x":"1","y":2}"#, "bad message"),
            (r#"{"type":"drag","x":1e999,"y":2}"#, "bad message"),
            (r#"{"type":"drag","x":0,"y":1e9}"#, "out of reach"),
            (
                r#"{"type":"mass","scale":0}"#,
                "torso mass scale must be in [0.5, 3]",
            ),
            (r#"{"type":"mass","scale":-1}"#, "torso mass scale"),
            (r#"{"type":"noise","percent":101}"#, "noise percent"),
            (
                r#"{"type":"controller","name":"../../etc/passwd"}"#,
                "unknown controller",
            ),
            (r#"{"type":"speed","speed":0.55}"#, "no library gait"),
            (r#"{"type":"stride","mode":"pd"}"#, "stride must be one of"),
            (
                r#"{"type":"gait","name":"../../etc/passwd"}"#,
                "no gait `../../etc/passwd`",
            ),
            (r#"{"type":"pause","paused":"yes"}"#, "bad message"),
            (r#"{"type":"push","evil":1}"#, "unknown field `evil`"),
            (r#"{"type":"reset","x":[1]}"#, "unknown field `x`"),
        ] {
            let e = parse(text, &choices()).expect_err(text);
            assert!(e.contains(needle), "{text}: {e}");
            assert!(!e.contains('\n'), "{text}: {e}");
        }
    }

    #[test]
    fn a_start_time_is_a_number_of_seconds_within_the_timeline() {
        assert_eq!(parse_at("1.5"), Ok(1.5));
        assert_eq!(parse_at("0"), Ok(0.0));
        for bad in [
            "-1",
            "NaN",
            "inf",
            "31",
            "1e400",
            "",
            "one",
            &"9".repeat(500),
        ] {
            let e = parse_at(bad).expect_err(bad);
            assert!(e.contains("[0, 30]") && e.len() < 120, "{bad}: {e}");
        }
    }

    #[test]
    fn the_rate_limit_takes_a_burst_then_the_rate() {
        let mut limit = RateLimit::default();
        let t0 = limit.last;
        let burst = (0..1000).filter(|_| limit.take(t0)).count();
        assert_eq!(burst, BURST as usize);
        // One second later, RATE more.
        let later = t0 + std::time::Duration::from_secs(1);
        let more = (0..1000).filter(|_| limit.take(later)).count();
        assert_eq!(more, RATE as usize);
        assert_eq!(limit.refused, 2000 - BURST as usize - RATE as usize);
        assert!(!limit.flooding());
        // Over the rate now and then is no flood; thousands at once are.
        let much_later = later + std::time::Duration::from_secs(100);
        assert!(limit.take(much_later) && !limit.flooding());
        for _ in 0..3000 {
            limit.take(much_later);
        }
        assert!(limit.flooding());
    }
}
