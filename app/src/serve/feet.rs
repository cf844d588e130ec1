//! A walker with feet (book ch. 10: `feet7`, `rabbit-feet`) in a browser tab: its session is
//! a [`FeetLive`], the run behind the window, and the page draws what the window draws (every
//! link and the soles from the robot file, the stance foot's support interval coloured by its
//! phase, the centre of pressure, the foot-rotation indicator, the ground's force at the
//! centre of pressure, the pushes) in the window's colours (`walker_sim::picture::palette`).
//!
//! Its teaching views are the window's ([`crate::viewer::teach::feet`]): the zero dynamics
//! of both phases and the stride map in `ζ_a-`, the orbit's curves in a `views` message
//! ([`crate::serve::views::feet_curves`]), the robot's `(θ, ζ)` in each sample and its steps'
//! `ζ_a-` in each frame.
//!
//! What RABBIT's page has that a walker with feet cannot do yet (controllers, library speeds,
//! the stride layer, the mass and noise sliders, the timeline, the constraints, impact and
//! energy views, saving and exporting a run) is refused in one line and greyed out on the
//! page, with [`NOT_YET`] (and [`VIEWS_NOT_YET`] on the views).

use crate::serve::protocol::{Action, Choices};
use crate::viewer::body::{Part, Shape, Shown};
use crate::viewer::feet::FeetLive;
use crate::viewer::scene::{GRF_SCALE, MAX_ARROW, PUSH_SCALE};
use crate::viewer::teach::feet::{FeetView, StrideMap, point};
use serde_json::{Value, json};
use std::path::Path;
use walker_sim::control::Scenario;
use walker_sim::physics::feet::hybrid::FootSample;
use walker_sim::physics::feet::{DOF, Feet};
use walker_sim::physics::{Leg, Outcome, Vec2};
use walker_sim::picture::palette::{self, Rgba};

/// Why the page greys out RABBIT's other controls for a walker with feet (one line).
pub const NOT_YET: &str = "A walker with feet runs its gait's controller (book ch. 10): \
     controllers, library speeds, the stride layer, mass and noise, the timeline, the \
     constraints, impact and energy views, save and export are RABBIT's only for now.";
/// Why the page greys out the teaching views a walker with feet does not have (one line,
/// the window's `--overlay` refusal's).
pub const VIEWS_NOT_YET: &str = "not yet for a robot with feet (it has zero-dynamics, stride-map)";

/// The push button's push for a walker with feet: the window's default (40 N forward for
/// 0.2 s, as RABBIT's `Settings`).
const PUSH_N: f64 = 40.0;
const PUSH_S: f64 = 0.2;

/// A tab's walker with feet: the run and its robot's name.
pub struct FeetSession {
    pub live: FeetLive,
    pub robot: String,
}

impl FeetSession {
    /// The run of the walker with feet `robot` (a robot file) that `scenario` describes, its
    /// pushes every run: through `walker window`'s own checks, walking until the user stops it.
    pub fn start(robot: &Path, scenario: &Scenario) -> anyhow::Result<FeetSession> {
        let mut s = scenario.clone();
        s.steps = 100_000;
        s.duration = None;
        let live = crate::commands::window::feet_live_of(robot, &s, None)?;
        let robot = robot
            .file_stem()
            .and_then(|n| n.to_str())
            .map_or_else(|| live.model.name.clone(), str::to_string);
        Ok(FeetSession { live, robot })
    }

    /// What a page may choose for this robot: RABBIT's library speeds (so that such a message
    /// is checked as ever, then refused by [`Self::act`]), the robot's gaits, the robots.
    pub fn choices(&self, speeds: Vec<f64>, robots: Vec<String>) -> Choices {
        Choices {
            speeds,
            gaits: self.gait_names(),
            robots,
        }
    }

    fn gait_names(&self) -> Vec<String> {
        self.live
            .gaits
            .iter()
            .filter_map(|p| p.file_name()?.to_str().map(str::to_string))
            .collect()
    }

    /// The `hello`: the robot, its gaits, the window's colours and arrow scales, and what is
    /// not yet for a walker with feet.
    pub fn hello(&self, robots: &[String]) -> Value {
        let hex = |c: Rgba| {
            let [r, g, b, _] = c.to_u8();
            format!("#{r:02x}{g:02x}{b:02x}")
        };
        json!({
            "type": "hello",
            "robot": self.robot,
            "robots": robots,
            "gaits": self.gait_names(),
            "gait": self.gait_file(),
            "controllers": [],
            "controller": "",
            "speeds": [],
            "strides": [],
            "limits": null,
            "rate_range": [crate::viewer::live::SPEED_RANGE.0, crate::viewer::live::SPEED_RANGE.1],
            "feet": {
                "sole": self.live.model.sole,
                "not_yet": NOT_YET,
                "views_not_yet": VIEWS_NOT_YET,
                // Metres of arrow per newton, the window's.
                "grf_scale": GRF_SCALE,
                "push_scale": PUSH_SCALE,
                "max_arrow": MAX_ARROW,
                "palette": {
                    "flat": hex(palette::SUPPORT_FLAT),
                    "roll": hex(palette::SUPPORT_ROLL),
                    "cop": hex(palette::COP),
                    "fri": hex(palette::FRI),
                    "grf": hex(palette::GRF),
                    "push": hex(palette::PUSH),
                    "drag": hex(palette::DRAG),
                    "leg1": hex(palette::LEG1),
                    "leg2": hex(palette::LEG2),
                    "torso": hex(palette::TORSO),
                    "joint": hex(palette::JOINT),
                },
            },
        })
    }

    /// The gait file walked (`None`: the robot's shipped gait).
    fn gait_file(&self) -> Option<String> {
        self.live
            .gait_path
            .as_ref()
            .and_then(|p| p.file_name()?.to_str().map(str::to_string))
    }

    /// Applies one checked action; an error for the page if it is not yet for a walker with
    /// feet, or did not take. (A robot switch is the session's.)
    pub fn act(&mut self, action: Action) -> Result<(), String> {
        let not_yet = |what: &str| {
            Err(format!(
                "{what}: not yet for a robot with feet (robot `{}`)",
                self.robot
            ))
        };
        match action {
            Action::Drag(anchor) => self.live.set_drag(Some(anchor)),
            Action::Release => self.live.set_drag(None),
            Action::Push => self.live.push_now(Vec2::new(PUSH_N, 0.0), PUSH_S),
            Action::Pause(paused) => self.live.paused = paused,
            Action::Reset => self.live.reset_to(None),
            Action::Rate(times) => self.live.speed = times,
            Action::Gait(i) => match self.live.gaits.get(i) {
                Some(file) => self.live.reset_to(Some(file.clone())),
                None => return Err(format!("robot `{}` has no gait {i}", self.robot)),
            },
            Action::Mass(_) => return not_yet("the torso mass"),
            Action::Noise(_) => return not_yet("input noise"),
            Action::Controller(_) => return not_yet("another controller"),
            Action::Speed(_) => return not_yet("a library speed"),
            Action::Stride(_) => return not_yet("the stride layer"),
            Action::Seek(_) => return not_yet("the timeline"),
            Action::Save => return not_yet("save run"),
            Action::Export => return not_yet("export HTML"),
            Action::Robot(_) => {}
        }
        match self.live.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// What the teaching views read of the run (the window's [`FeetView`]).
    pub fn view(&self) -> FeetView<'_> {
        FeetView {
            model: &self.live.model,
            orbit: &self.live.orbit,
            samples: &self.live.sim.samples,
            impacts: &self.live.sim.impacts,
            step: self.live.sim.step(),
        }
    }

    /// What the page draws now: the body's bones (ends, radius, part) and discs, the support
    /// interval and its phase, the centre of pressure, the foot-rotation indicator, the
    /// ground's force, the pushes; the panel's numbers; the plots' sample; the stride map's
    /// steps, its cobweb and range ([`StrideMap`]). (`fell`, the
    /// followers and the pace are the session's.)
    pub fn frame(&self) -> Value {
        let live = &self.live;
        let (body, points) = live.body_in_world();
        let part = |p: Part| match p {
            Part::Leg(Leg::One) => "leg1",
            Part::Leg(Leg::Two) => "leg2",
            Part::Torso => "torso",
            Part::Joint => "joint",
        };
        let mut bones = Vec::new();
        let mut discs = Vec::new();
        for piece in &body.pieces {
            let r = f64::from(piece.radius);
            match piece.shape {
                Shape::Bone { from, to, .. } => {
                    let (a, b) = (points[from], points[to]);
                    bones.push(json!([a.x, a.y, b.x, b.y, r, part(piece.part)]));
                }
                Shape::Disc { at } => {
                    let p = points[at];
                    discs.push(json!([p.x, p.y, r, part(piece.part)]));
                }
            }
        }
        let (com, hip) = live.torso_com_and_hip();
        let (heel, toe) = live.stance_heel_toe();
        let sample = live.sample();
        let push = sample.map(|s| s.push).unwrap_or_default();
        let stride = StrideMap::of(&self.view());
        json!({
            "type": "frame",
            "t": live.time(),
            "live": true,
            "timeline": [live.time(), live.time()],
            "paused": live.paused,
            "rate": live.speed,
            "gait": live.gait_label(),
            "bones": bones,
            "discs": discs,
            "links": [],
            "contacts": [],
            "joints": [],
            "hip": [hip.x, hip.y],
            "grab": [com.x, com.y],
            "push": {
                "torso": [push.torso.x, push.torso.y],
                "hip": [push.hip.x, push.hip.y],
                "anchor": self.live.drag_anchor.map(|a| [a.x, a.y]),
            },
            "feet": {
                "phase": live.sim.phase().as_str(),
                "support": [heel.x.min(toe.x), heel.x.max(toe.x)],
                "cop": sample.map(|s| s.stance_x + s.cop),
                "fri": sample.map(|s| s.stance_x + s.fri),
                "cop_from_toe": sample.map(|s| s.cop),
                "fri_from_toe": sample.map(|s| s.fri),
                "force": sample.map(|s| [s.force.x, s.force.y]),
                "step": live.sim.step(),
                "stance": match live.stance_leg() { Leg::One => "leg 1", Leg::Two => "leg 2" },
                "speed": live.last_step_speed(),
            },
            "sample": sample.map(|s| plotted(&live.model, s)),
            "steps": {
                "zeta": stride.measured,
                "web": stride.web,
                "range": [stride.range.0, stride.range.1],
            },
        })
    }

    /// The samples of the page's plots over the last `seconds` kept (the window keeps 6 s),
    /// one every `every` s and ending now: a tab at `?at=T` starts with its plots full.
    pub fn history(&self, seconds: f64, every: f64) -> Value {
        let t = self.live.time();
        let mut next = f64::INFINITY;
        let mut samples: Vec<Value> = self
            .live
            .sim
            .samples
            .iter()
            .rev()
            .filter(|s| s.t > t - seconds)
            .filter(|s| {
                let take = s.t <= next + 1e-9;
                if take {
                    next = s.t - every;
                }
                take
            })
            .map(|s| plotted(&self.live.model, s))
            .collect();
        samples.reverse();
        json!({"type": "history", "samples": samples})
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.live.outcome()
    }
}

/// What the plots show of one period: the angles (the stance sole's last), the torques, the
/// friction ratio |F_T / F_N| (against μ = 0.6, book ch. 6), the step, the centre of pressure
/// and the foot-rotation indicator from the stance toe; the teaching views' `zd = [θ, ζ]` on
/// its phase's zero dynamics ((10.43), (10.48)) and the phase.
fn plotted(model: &Feet, s: &FootSample) -> Value {
    let ratio = if s.force.y > 1.0 {
        (s.force.x / s.force.y).abs()
    } else {
        0.0
    };
    json!({
        "t": s.t,
        "step": s.step,
        "q": &s.x.as_slice()[..DOF],
        "u": s.u.as_slice(),
        "ratio": ratio,
        "cop": s.cop,
        "fri": s.fri,
        "zd": point(model, s),
        "phase": s.phase.as_str(),
    })
}
