//! One browser tab's simulation: a [`Live`] (the window's model) or, for a walker with feet,
//! a [`FeetSession`] (the window's `FeetLive`), driven by the tab's messages and by the wall
//! clock, sending a frame about 60 times a second.

use crate::serve::feet::FeetSession;
use crate::serve::follow::Board;
use crate::serve::places::Slot;
use crate::serve::protocol::{self, Action, Choices, RateLimit};
use crate::serve::views::{Curves, Steps, curves, sample_values};
use crate::serve::websocket::{Message, WebSocket};
use crate::viewer::body::Shown;
use crate::viewer::live::{Live, MASS_SCALE_RANGE, NOISE_RANGE, SPEED_RANGE};
use serde_json::{Value, json};
use std::time::{Duration, Instant};
use walker_sim::control::controllers::CONTROLLERS;
use walker_sim::control::gait::library::{GaitLibrary, default_dir};
use walker_sim::control::{Gait, Scenario};
use walker_sim::physics::kinematics::{Link, Skeleton};
use walker_sim::physics::trajectory::Sample;
use walker_sim::physics::{Model, Outcome, Vec2};

/// How long a read waits for the page before the loop simulates and sends.
pub const POLL: Duration = Duration::from_millis(2);
/// The same for a follower, which forwards frames at most this late.
pub const FOLLOWER_POLL: Duration = Duration::from_millis(15);
/// Between frames sent.
const FRAME: Duration = Duration::from_micros(16_667);
/// Between two `history` messages while the timeline is scrubbed.
const HISTORY_EVERY: Duration = Duration::from_millis(200);
/// Messages read in one turn of a session's loop.
const MESSAGES_PER_TURN: usize = 64;
/// Seconds of samples the page's plots show (its `HISTORY_S`): what a `history` message
/// fills them with.
pub const PAGE_HISTORY_S: f64 = 10.0;

/// A tab's walker: one of RABBIT's shape, a [`Live`] (the window's model, with its timeline,
/// teaching views and recording), or a walker with feet, a [`FeetSession`] (the window's
/// `FeetLive`). An enum, not a trait both implement: the two share the loop (its clock, its
/// messages, its frames to the page and the followers) but little of what they do, so a
/// trait would be RABBIT's methods with stubs for feet; each variant keeps its own code.
enum Walker {
    Point(Box<Live>),
    Feet(Box<FeetSession>),
}

impl Walker {
    /// The run `scenario` describes: a walker with feet if its robot is one (`robot =
    /// "feet7"`), else RABBIT's shape, walking until the user stops it.
    fn start(scenario: &Scenario) -> anyhow::Result<Walker> {
        if let Some((robot, s)) = crate::commands::window::feet_scenario(scenario.clone())? {
            return Ok(Walker::Feet(Box::new(FeetSession::start(&robot, &s)?)));
        }
        let mut base = scenario.clone();
        base.steps = 100_000;
        base.duration = None;
        Ok(Walker::Point(Box::new(Live::new(base)?)))
    }

    /// Switches to the robot file `file` (a name of [`Choices::robots`]): the server's own
    /// scenario if it is that robot's, a walker with feet on its shipped gait, or RABBIT's
    /// shape with the tab's settings (the server's scenario's, from a walker with feet). A
    /// robot that does not start keeps the walker and says why.
    fn switch(&mut self, file: std::path::PathBuf, server: &Scenario) -> Result<(), String> {
        let own = crate::commands::window::feet_scenario(server.clone())
            .ok()
            .flatten()
            .is_some_and(|(robot, _)| same_file(&robot, &file));
        let footed = walker_sim::feet::footed(&file).map_err(|e| format!("{e:#}"))?;
        let next = match (own, footed, &mut *self) {
            (true, ..) => Walker::start(server),
            (false, Some(_), _) => {
                FeetSession::start(&file, &Scenario::default()).map(|f| Walker::Feet(Box::new(f)))
            }
            (false, None, Walker::Point(live)) => {
                let mut scenario = live.current_scenario();
                scenario.params = Some(file);
                live.open(scenario);
                return live.error.take().map_or(Ok(()), Err);
            }
            (false, None, Walker::Feet(_)) => {
                let mut scenario = match crate::commands::window::feet_scenario(server.clone()) {
                    Ok(None) => server.clone(),
                    _ => Scenario {
                        controller: "mpc".into(),
                        ..Scenario::default()
                    },
                };
                scenario.params = Some(file);
                Walker::start(&scenario)
            }
        };
        *self = next.map_err(|e| format!("{e:#}"))?;
        Ok(())
    }

    /// The `hello` (without the session's number) and what its page may choose from.
    fn hello(&self, library: &GaitLibrary) -> (Value, Choices) {
        let speeds: Vec<f64> = library.speeds.iter().map(|g| g.speed).collect();
        let robots = Choices::runnable_robots();
        match self {
            Walker::Feet(feet) => (feet.hello(&robots), feet.choices(speeds, robots)),
            Walker::Point(live) => {
                let choices = Choices {
                    speeds,
                    gaits: library
                        .files
                        .iter()
                        .filter_map(|p| p.file_name()?.to_str().map(str::to_string))
                        .collect(),
                    robots,
                };
                let hello = json!({
                    "type": "hello",
                    "controllers": CONTROLLERS.iter().map(|c| json!({"name": c.name, "summary": c.summary})).collect::<Vec<_>>(),
                    "controller": live.settings.controller,
                    "speeds": choices.speeds,
                    "gaits": choices.gaits,
                    "gait": live.settings.gait.as_ref().and_then(|p| p.file_name()).and_then(|n| n.to_str()),
                    // The robots of assets/robots/ the simulator runs, and the scenario's.
                    "robots": choices.robots,
                    "robot": robot_name(live),
                    "strides": ["off", "pi", "library", "library+pi"],
                    "mass_range": [MASS_SCALE_RANGE.0, MASS_SCALE_RANGE.1],
                    "noise_range": [NOISE_RANGE.0, NOISE_RANGE.1],
                    "rate_range": [SPEED_RANGE.0, SPEED_RANGE.1],
                    "limits": walker_sim::control::THESIS_LIMITS,
                });
                (hello, choices)
            }
        }
    }

    /// The robot's name, as the frames give it.
    fn robot(&self) -> String {
        match self {
            Walker::Point(live) => robot_name(live),
            Walker::Feet(feet) => feet.robot.clone(),
        }
    }

    /// Runs `seconds` of simulated time and pauses there (`?at=T`).
    fn run_to(&mut self, seconds: f64) {
        match self {
            Walker::Point(live) => {
                live.run_for(seconds);
                live.set_paused(true);
            }
            Walker::Feet(feet) => {
                feet.live.run_for(seconds);
                feet.live.paused = true;
            }
        }
    }

    /// Advances by `dt` seconds of wall time, at the run's speed ×.
    fn advance(&mut self, dt: f64) {
        match self {
            Walker::Point(live) => live.advance(dt),
            Walker::Feet(feet) => feet.live.advance(dt),
        }
    }

    fn time(&self) -> f64 {
        match self {
            Walker::Point(live) => live.sim().time(),
            Walker::Feet(feet) => feet.live.time(),
        }
    }

    /// Simulated seconds per wall second asked for (the speed × slider).
    fn rate(&self) -> f64 {
        crate::viewer::live::clamp(
            match self {
                Walker::Point(live) => live.settings.speed,
                Walker::Feet(feet) => feet.live.speed,
            },
            SPEED_RANGE,
        )
    }

    /// Whether the clock runs: not paused, not ended, not looking back.
    fn running(&self) -> bool {
        match self {
            Walker::Point(live) => {
                !live.settings.paused && live.outcome().is_none() && live.viewed().is_none()
            }
            Walker::Feet(feet) => !feet.live.paused && feet.outcome().is_none(),
        }
    }

    /// The history that fills the page's plots up to now.
    fn history(&self) -> Value {
        match self {
            Walker::Point(live) => history(live),
            Walker::Feet(feet) => feet.history(PAGE_HISTORY_S, FRAME.as_secs_f64()),
        }
    }
}

/// Serves one session until the page closes (or breaks the protocol). Without a `slot` the
/// cap is reached: the page is told so, and the connection closed. With `at` (the page's
/// `?at=T`) the session starts paused at simulated time T, its plots filled.
pub(crate) fn run(
    mut ws: WebSocket,
    scenario: &Scenario,
    slot: Option<Slot>,
    cap: usize,
    board: &Board,
    at: Option<&str>,
) {
    let Some(_slot) = slot else {
        let _ = ws.send_text(
            &json!({
                "type": "full",
                "message": format!("all {cap} sessions of this server are in use; try again when a tab closes"),
            })
            .to_string(),
        );
        ws.close(1013, "sessions full");
        return;
    };
    let mut walker = match Walker::start(scenario) {
        Ok(w) => w,
        Err(e) => {
            let _ = ws.send_text(&error(&format!("{e:#}")));
            ws.close(1011, "cannot start the scenario");
            return;
        }
    };
    let at = match at.map(protocol::parse_at).transpose() {
        Ok(at) => at,
        Err(e) => {
            let _ = ws.send_text(&error(&e));
            ws.close(1008, "bad ?at");
            return;
        }
    };
    if let Some(t) = at {
        walker.run_to(t);
    }
    let library = GaitLibrary::scan(&default_dir());
    let (mut hello, mut choices) = walker.hello(&library);
    // On the board, so that other tabs can follow it; the page learns its number.
    let broadcast = board.open(hello.to_string());
    let with_number = |hello: &Value| {
        let mut h = hello.clone();
        h["session"] = broadcast.id.into();
        h.to_string()
    };
    if ws.send_text(&with_number(&hello)).is_err() {
        return;
    }
    let mut curves = Curves::default();
    let mut steps = Steps::default();
    if at.is_some() {
        let text = walker.history().to_string();
        broadcast.retain("history", &text);
        if ws.send_text(&text).is_err() {
            return;
        }
    }
    // The tick the page's history ends at while it looks back (None: live), and when the
    // next history may be sent: the plots follow the timeline, at most 5 times a second.
    let mut history_at: Option<u64> = None;
    let mut next_history = Instant::now();
    // The clock of the last frame (a reset or a branch takes it back).
    let mut shown_before = walker.time();
    // The session's robot, as the frames name it (it changes only by a robot message).
    let mut robot = walker.robot();
    let mut limit = RateLimit::default();
    let mut last = Instant::now();
    let mut next_frame = last;
    let mut pace = Pace::new(last, walker.time());
    loop {
        // What the page sent (at most a budget a turn, so that a flood cannot starve the
        // simulation), then the simulation up to now, then a frame when due.
        for _ in 0..MESSAGES_PER_TURN {
            match ws.read() {
                Ok(Some(Message::Text(text))) => {
                    match admit(&mut ws, &mut limit) {
                        None => return,
                        Some(false) => continue,
                        Some(true) => {}
                    }
                    let reply = match protocol::parse(&text, &choices) {
                        // Another robot: a new run, a new hello (for the followers too).
                        Ok(Action::Robot(file)) => match walker.switch(file, scenario) {
                            Ok(()) => {
                                (hello, choices) = walker.hello(&library);
                                broadcast.hello(&hello.to_string());
                                robot = walker.robot();
                                (curves, steps, history_at) =
                                    (Curves::default(), Steps::default(), None);
                                shown_before = walker.time();
                                Some(with_number(&hello))
                            }
                            Err(e) => Some(error(&e)),
                        },
                        Ok(action) => match &mut walker {
                            Walker::Point(live) => act(live, action, &hello, &library),
                            Walker::Feet(feet) => feet.act(action).err().map(|e| error(&e)),
                        },
                        Err(e) => Some(error(&e)),
                    };
                    if let Some(reply) = reply
                        && ws.send_text(&reply).is_err()
                    {
                        return;
                    }
                }
                Ok(Some(Message::Control)) => {
                    if admit(&mut ws, &mut limit).is_none() {
                        return;
                    }
                }
                Ok(Some(Message::Close)) | Err(_) => return,
                Ok(None) => break,
            }
        }
        let now = Instant::now();
        walker.advance(now.duration_since(last).as_secs_f64());
        last = now;
        pace.update(now, walker.time(), walker.running());
        if now >= next_frame {
            // The teaching views' curves, when the gait changed.
            let views = match &walker {
                Walker::Point(live) => curves.changed(live),
                Walker::Feet(feet) => curves.changed_feet(feet),
            };
            if let Some(views) = views {
                let text = views.to_string();
                broadcast.retain("views", &text);
                if ws.send_text(&text).is_err() {
                    return;
                }
            }
            let mut f = match &walker {
                Walker::Point(live) => {
                    let viewed = live.viewed().map(|s| s.t.to_bits());
                    let shown = live.view_time();
                    // Back to live after a look back, or a new run (a reset, another robot, a
                    // branch: the clock went back): the history that stands for late
                    // followers is this run's, up to now.
                    let restarted =
                        viewed.is_none() && (history_at.is_some() || shown < shown_before);
                    shown_before = shown;
                    if restarted {
                        let text = history(live).to_string();
                        broadcast.retain("history", &text);
                        if ws.send_text(&text).is_err() {
                            return;
                        }
                        history_at = None;
                    } else if viewed.is_some() && viewed != history_at && now >= next_history {
                        let text = history(live).to_string();
                        broadcast.retain("history", &text);
                        if ws.send_text(&text).is_err() {
                            return;
                        }
                        (history_at, next_history) = (viewed, now + HISTORY_EVERY);
                    }
                    frame(live, &mut steps)
                }
                Walker::Feet(feet) => {
                    // A new run (a reset, another gait): the late followers' history is its.
                    let shown = feet.live.time();
                    if shown < shown_before {
                        broadcast.retain("history", &walker.history().to_string());
                    }
                    shown_before = shown;
                    let mut f = feet.frame();
                    f["fell"] = fell(feet.outcome());
                    f
                }
            };
            f["followers"] = broadcast.followers().into();
            f["robot"] = robot.as_str().into();
            // Real time is the speed × asked for (a slow motion is not a slow server).
            f["realtime"] = (pace.factor / walker.rate()).into();
            let text = f.to_string();
            broadcast.publish(&text);
            if ws.send_text(&text).is_err() {
                return;
            }
            next_frame = (next_frame + FRAME).max(now);
        }
    }
}

/// How fast the session runs against the wall clock, over windows of [`PACE_WINDOW`] while it
/// runs (1 is real time). A machine with too many sessions for its cores shows it here, and
/// the page says so, instead of the walker silently slowing down.
struct Pace {
    since: Instant,
    sim_since: f64,
    /// The last window's simulated seconds per wall second.
    factor: f64,
}

const PACE_WINDOW: Duration = Duration::from_secs(1);

impl Pace {
    fn new(now: Instant, sim: f64) -> Pace {
        Pace {
            since: now,
            sim_since: sim,
            factor: 1.0,
        }
    }

    fn update(&mut self, now: Instant, sim: f64, running: bool) {
        if !running {
            // Paused, fallen or looking back: nothing to measure; start afresh.
            (self.since, self.sim_since) = (now, sim);
            return;
        }
        if sim < self.sim_since {
            // A reset or a branch: time went back; measure afresh.
            (self.since, self.sim_since) = (now, sim);
            return;
        }
        let wall = now.duration_since(self.since);
        if wall >= PACE_WINDOW {
            self.factor = (sim - self.sim_since) / wall.as_secs_f64();
            (self.since, self.sim_since) = (now, sim);
        }
    }
}

/// A tab that follows session `id`: its hello and recent frames first, then its frames as
/// they come; what the tab sends changes nothing (an error reply says why). Without a `slot`
/// the followers' cap is reached.
pub(crate) fn follow(mut ws: WebSocket, board: &Board, id: u64, slot: Option<Slot>) {
    let Some(_slot) = slot else {
        let _ = ws.send_text(
            &json!({"type": "full", "message": "too many tabs follow sessions of this server"})
                .to_string(),
        );
        ws.close(1013, "followers full");
        return;
    };
    let Some((first, frames)) = board.follow(id) else {
        let _ = ws.send_text(
            &json!({"type": "full", "message": format!("there is no session {id} to follow")})
                .to_string(),
        );
        ws.close(1000, "no such session");
        return;
    };
    if ws
        .send_text(&json!({"type": "following", "session": id}).to_string())
        .is_err()
    {
        return;
    }
    for text in &first {
        if ws.send_text(text).is_err() {
            return;
        }
    }
    let mut limit = RateLimit::default();
    loop {
        match ws.read() {
            Ok(Some(Message::Text(_))) => {
                let Some(taken) = admit(&mut ws, &mut limit) else {
                    return;
                };
                let e = error(&format!(
                    "this tab follows session {id}: open the page without ?follow to run your own"
                ));
                if taken && ws.send_text(&e).is_err() {
                    return;
                }
            }
            Ok(Some(Message::Control)) => {
                if admit(&mut ws, &mut limit).is_none() {
                    return;
                }
            }
            Ok(Some(Message::Close)) | Err(_) => return,
            Ok(None) => {}
        }
        loop {
            match frames.try_recv() {
                Ok(text) => {
                    if ws.send_text(&text).is_err() {
                        return;
                    }
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => break,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    let _ = ws.send_text(
                        &json!({"type": "ended", "message": format!("session {id} has ended")})
                            .to_string(),
                    );
                    ws.close(1000, "the session has ended");
                    return;
                }
            }
        }
    }
}

/// The name of the session's robot: its file's stem (`rabbit` when the scenario names none).
fn robot_name(live: &Live) -> String {
    live.current_scenario()
        .params
        .as_deref()
        .and_then(|p| p.file_stem()?.to_str().map(str::to_string))
        .unwrap_or_else(|| "rabbit".into())
}

/// Counts one message against the rate limit: `Some(true)` takes it, `Some(false)` refuses
/// it (with a reply now and then), `None` ends a client that floods (the connection closed).
fn admit(ws: &mut WebSocket, limit: &mut RateLimit) -> Option<bool> {
    if limit.take(Instant::now()) {
        return Some(true);
    }
    if limit.flooding() {
        ws.close(1008, "too many messages");
        return None;
    }
    if limit.refused % 100 == 1 {
        let _ = ws.send_text(&error("too many messages: slow down"));
    }
    Some(false)
}

fn error(message: &str) -> String {
    json!({"type": "error", "message": message}).to_string()
}

/// Applies one action; a reply for the page, if it has one.
fn act(live: &mut Live, action: Action, hello: &Value, library: &GaitLibrary) -> Option<String> {
    match action {
        Action::Drag(anchor) => live.set_drag(Some(anchor)),
        Action::Release => live.set_drag(None),
        Action::Push => live.push_now(),
        Action::Pause(paused) => live.set_paused(paused),
        Action::Reset => live.reset(),
        Action::Mass(scale) => {
            live.settings.torso_mass_scale = scale;
            live.apply_plant_settings();
        }
        Action::Noise(percent) => {
            live.settings.noise_percent = percent;
            live.apply_plant_settings();
        }
        Action::Controller(name) => live.set_controller(&name),
        Action::Speed(speed) => live.request_speed(speed),
        Action::Gait(i) => live.request_gait(&library.files[i]),
        Action::Stride(mode) => live.set_stride(mode),
        Action::Rate(times) => live.settings.speed = times,
        // Another robot is the session's ([`Walker::switch`]).
        Action::Robot(_) => {}
        Action::Seek(t) => {
            live.set_paused(true);
            live.seek(t);
        }
        Action::Save => {
            // The file is saved wherever the browser puts it: its paths are absolute.
            let mut run = live.recording();
            run.description = run.description.replace("`walker window`", "`walker serve`");
            return Some(match run.to_toml_absolute() {
                Ok(text) => json!({"type": "recording", "toml": text}).to_string(),
                Err(e) => error(&format!("cannot write the run: {e}")),
            });
        }
        Action::Export => {
            return Some(json!({"type": "export", "html": export(live, hello)}).to_string());
        }
    }
    live.error.take().map(|e| error(&e))
}

/// The links of a skeleton, as the page draws them: `[x1, y1, x2, y2]` each, and the points
/// that touch the ground.
fn links(s: &Skeleton) -> (Vec<[f64; 4]>, Vec<[f64; 2]>) {
    let seg = |a: Vec2, b: Vec2| [a.x, a.y, b.x, b.y];
    (
        vec![
            seg(s.stance_foot, s.stance_knee),
            seg(s.stance_knee, s.hip),
            seg(s.hip, s.swing_knee),
            seg(s.swing_knee, s.swing_foot),
            seg(s.hip, s.torso_top),
        ],
        vec![
            [s.stance_foot.x, s.stance_foot.y],
            [s.swing_foot.x, s.swing_foot.y],
        ],
    )
}

/// The walker at one recorded tick, as the page draws it: links, contact points, joints, the
/// torso's centre of mass (where the mouse grabs), the pushes at their points, and the values
/// the plots show ([`plotted`]).
fn picture(plant: &Model, gait: &Gait, s: &Sample) -> Value {
    let skeleton =
        Skeleton::new(&plant.geometry, &s.state.q).translated(Vec2::new(s.stance_foot_x, 0.0));
    let (links, contacts) = links(&skeleton);
    let com = skeleton.com[Link::Torso as usize];
    let (torso, hip) = (s.push_torso(), s.push_hip);
    let k = &skeleton;
    json!({
        "t": s.t,
        "links": links,
        "contacts": contacts,
        "joints": [[k.stance_knee.x, k.stance_knee.y], [k.hip.x, k.hip.y], [k.swing_knee.x, k.swing_knee.y]],
        "grab": [com.x, com.y],
        "hip": [k.hip.x, k.hip.y],
        "push": {"torso": [torso.x, torso.y], "hip": [hip.x, hip.y], "anchor": null},
        "fell": null,
        "sample": plotted(plant, gait, s),
    })
}

/// What the plots show of one sample: the live plots' angles, torques, friction ratio and
/// step, and the teaching views' values ([`sample_values`]).
fn plotted(plant: &Model, gait: &Gait, s: &Sample) -> Value {
    let mut v = json!({
        "t": s.t,
        "step": s.step,
        "q": s.state.q.as_slice(),
        "u": s.u.as_slice(),
        "ratio": if s.grf.normal > 1.0 { (s.grf.tangential / s.grf.normal).abs() } else { 0.0 },
    });
    if let (Value::Object(v), Value::Object(teach)) = (&mut v, sample_values(plant, gait, s)) {
        v.extend(teach);
    }
    v
}

/// The samples of the page's plots up to the tick shown, at the page's frame rate and ending
/// at that tick: sent when a session starts at `?at=T`, so that its plots are full from the
/// first frame, and while the timeline is scrubbed, so that they end at the tick shown.
fn history(live: &Live) -> Value {
    let (plant, gait) = (&live.sim().plant, live.session.controller.inner.following());
    let t = live.view_time();
    let mut next = f64::INFINITY;
    let mut samples: Vec<Value> = live
        .sim()
        .trajectory
        .samples
        .iter()
        .rev()
        .filter(|s| s.t > t - PAGE_HISTORY_S && s.t <= t)
        .filter(|s| {
            let take = s.t <= next + 1e-9;
            if take {
                next = s.t - FRAME.as_secs_f64();
            }
            take
        })
        .map(|s| plotted(plant, gait, s))
        .collect();
    samples.reverse();
    json!({"type": "history", "samples": samples})
}

/// How a run ended, for the banner.
fn fell(outcome: Option<Outcome>) -> Value {
    match outcome {
        Some(Outcome::Fell { step, time, reason }) => {
            json!({"step": step, "t": time, "reason": reason.as_str()})
        }
        _ => Value::Null,
    }
}

/// The run's state before its first tick, as a sample (no torque, no reaction yet): what a
/// session at `?at=0`, or just reset, shows.
fn first_sample(live: &Live) -> Sample {
    let sim = live.sim();
    Sample {
        t: sim.time(),
        step: sim.step(),
        stance_leg: sim.stance_leg(),
        stance_foot_x: sim.stance_foot_x(),
        state: *sim.state(),
        u: Default::default(),
        grf: Default::default(),
        push: Vec2::zeros(),
        push_hip: Vec2::zeros(),
        fallback: false,
    }
}

/// What the page draws at the tick shown.
fn frame(live: &Live, steps: &mut Steps) -> Value {
    let samples = &live.sim().trajectory.samples;
    let (plant, gait) = (&live.sim().plant, live.session.controller.inner.following());
    let start;
    let shown = match live.viewed().or(samples.last()) {
        Some(s) => s,
        None => {
            start = first_sample(live);
            &start
        }
    };
    let mut f = picture(plant, gait, shown);
    // Live, the pushes less the mouse spring's (drawn as a spring), and the spring.
    let push = live.push_shown();
    let (lo, hi) = live.timeline();
    f["type"] = "frame".into();
    f["t"] = live.view_time().into();
    f["live"] = live.viewed().is_none().into();
    f["timeline"] = json!([lo, hi]);
    f["paused"] = live.settings.paused.into();
    f["controller"] = live.settings.controller.clone().into();
    f["mass"] = live.settings.torso_mass_scale.into();
    f["noise"] = live.settings.noise_percent.into();
    f["rate"] = live.settings.speed.into();
    f["gait"] = live
        .settings
        .gait
        .as_ref()
        .and_then(|p| p.file_name())
        .and_then(|n| n.to_str())
        .into();
    f["push"] = json!({
        "torso": [push.torso.x, push.torso.y],
        "hip": [push.hip.x, push.hip.y],
        "anchor": live.drag_anchor.map(|a| [a.x, a.y]),
    });
    f["fell"] = fell(live.outcome());
    f["steps"] = steps.at(plant, &live.sim().trajectory, live.view_time());
    f
}

/// The run kept (the timeline's 30 s) as one HTML file that plays it offline: the page and its
/// script inline, the frames at 60 a second as JSON in it (MeshCat's static HTML export; this
/// one keeps the plots and the scrub bar).
pub fn export(live: &Live, hello: &Value) -> String {
    let samples = &live.sim().trajectory.samples;
    let (lo, _) = live.timeline();
    let (plant, gait) = (&live.sim().plant, live.session.controller.inner.following());
    let trajectory = &live.sim().trajectory;
    let mut steps = Steps::default();
    let mut frames = Vec::new();
    let mut next = lo;
    for s in samples.iter().filter(|s| s.t >= lo) {
        if s.t + 1e-9 >= next {
            let mut f = picture(plant, gait, s);
            f["steps"] = steps.at(plant, trajectory, s.t);
            frames.push(f);
            next = s.t + FRAME.as_secs_f64();
        }
    }
    if let Some(last) = frames.last_mut() {
        last["fell"] = fell(live.outcome());
    }
    let recording = json!({
        "hello": hello,
        "description": live.session.scenario().description,
        "views": curves(live),
        "frames": frames,
    });
    // `<` escaped, so that no text in the data can end the script element.
    let data = recording.to_string().replace('<', "\\u003c");
    crate::serve::page::INDEX_HTML.replace(
        "<script src=\"walker.js\"></script>",
        &format!(
            "<script>window.WALKER_RECORDING = {data};</script>\n<script>\n{}</script>",
            crate::serve::page::WALKER_JS
        ),
    )
}

/// Whether two paths name one file (`assets/robots/feet7.toml`, `./assets/robots/...`, the
/// absolute path the picker resolves to).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
