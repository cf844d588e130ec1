//! A walker with feet (book ch. 10: `feet7`, `rabbit-feet`) in the window and the headless
//! renderer: its run ([`FeetLive`]), its body drawn from the robot file (every link; each
//! foot as its sole, heel to toe), the stance foot's support interval coloured by its phase
//! (flat, or rolling on the toe), the centre of pressure, the foot-rotation indicator and the
//! ground's force at the centre of pressure, and its panels. The scene's cameras, ground,
//! labels, palette, banner and clocks are RABBIT's (`scene.rs`, `panel.rs`, `mod.rs`).

use super::body::{self, Body, Part, Piece, Shape, Shown, v2};
use super::palette::{color, color32};
use super::panel::{JOINT_COLORS, LIMIT_COLOR, banner, side_and_bottom, small_plot};
use super::plot::finite;
use super::resources::Layout;
use super::scene::{
    GRF_COLOR, GRF_SCALE, MainCamera, PUSH_COLOR, PUSH_SCALE, ThickGizmos, arrow, draw_ground,
    draw_spring, draw_trail, spawn_body, spawn_ground,
};
use super::teach::Overlays;
use super::teach::feet::FeetView;
use anyhow::{Result, bail};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use egui_plot::{HLine, Line, LineStyle};
use std::path::{Path, PathBuf};
use walker_sim::control::feet::FeetGait;
use walker_sim::control::feet::controller::FeetHzd;
use walker_sim::control::feet::orbit::Orbit;
use walker_sim::control::scenario::PushSpec;
use walker_sim::feet::PushSchedule;
use walker_sim::physics::Leg;
use walker_sim::physics::disturbance::{Push, PushPoint, PushWindow};
use walker_sim::physics::feet::hybrid::{FootSample, FootState, FootedSim, split};
use walker_sim::physics::feet::{DOF, Feet, Phase};
use walker_sim::physics::robot::Robot;
use walker_sim::physics::trajectory::Outcome;
use walker_sim::picture::palette;

type P2 = walker_sim::physics::Vec2;

/// Seconds of samples kept (the plots' history); a longer run forgets the older ones.
const HISTORY_S: f64 = 6.0;
/// Impacts kept (the last step's length and time).
const IMPACTS_KEPT: usize = 16;
/// Speed × range of the panel's slider, as RABBIT's.
const SPEED_RANGE: (f64, f64) = super::live::SPEED_RANGE;
/// Radii (m) of a sole and of the struts from an ankle above its sole to heel and toe.
const SOLE_RADIUS: f32 = 0.022;
const STRUT_RADIUS: f32 = 0.014;
/// The support interval's bar under the ground line (m), the centre of pressure's triangle
/// (its apex at the ground, its base this far below and this wide), and the foot-rotation
/// indicator's ring around it.
const BAR_HEIGHT: f32 = 0.05;
const BAR_Y: f32 = -0.03;
const COP_DEPTH: f32 = 0.09;
const COP_WIDTH: f32 = 0.075;
const FRI_Y: f32 = -0.06;
const FRI_RADIUS: f32 = 0.05;

const FLAT_COLOR: Color = color(palette::SUPPORT_FLAT);
const ROLL_COLOR: Color = color(palette::SUPPORT_ROLL);
const COP_COLOR: Color = color(palette::COP);
const FRI_COLOR: Color = color(palette::FRI);

/// Where each link is, from the robot file: its parent and the joint's place on it, its
/// length, its leg (0 for leg 1, 1 for leg 2, none for the torso) and its depth in the tree.
#[derive(Debug, Clone)]
struct Link {
    parent: Option<(usize, f64)>,
    length: f64,
    leg: Option<usize>,
    depth: usize,
}

/// The robot's links, in the file's order (the rows of the model's `Tree`), and the order
/// they can be placed in (parents first).
#[derive(Debug, Clone)]
struct Geometry {
    links: Vec<Link>,
    order: Vec<usize>,
    /// Each link's counterpart on the other leg (the torso its own).
    other: Vec<usize>,
    root: usize,
}

impl Geometry {
    fn new(robot: &Robot, model: &Feet) -> Result<Geometry> {
        let f = &robot.file;
        let names = model.tree.links();
        let index = |n: &str| names.iter().position(|l| l == n);
        let n = names.len();
        let mut links: Vec<Link> = Vec::with_capacity(n);
        for name in names {
            let spec = f
                .links
                .iter()
                .find(|l| &l.name == name)
                .ok_or_else(|| anyhow::anyhow!("robot `{}`: no link `{name}`", f.name))?;
            let joint = f.joints.iter().find(|j| &j.child == name);
            let parent = match joint {
                Some(j) => Some((
                    index(&j.parent).ok_or_else(|| {
                        anyhow::anyhow!("robot `{}`: no link `{}`", f.name, j.parent)
                    })?,
                    j.at,
                )),
                None => None,
            };
            let leg = joint.and_then(|j| {
                f.legs
                    .joints
                    .iter()
                    .find_map(|pair| pair.iter().position(|p| p == &j.name))
            });
            links.push(Link {
                parent,
                length: spec.length,
                leg,
                depth: 0,
            });
        }
        let root = model.tree.root_link;
        // Parents first; the depth on the way.
        let mut order = vec![root];
        while order.len() < n {
            let next = (0..n).find(|&i| {
                !order.contains(&i) && links[i].parent.is_some_and(|(p, _)| order.contains(&p))
            });
            let Some(i) = next else {
                bail!("robot `{}`: its links do not make a tree", f.name);
            };
            links[i].depth = links[links[i].parent.expect("found").0].depth + 1;
            order.push(i);
        }
        let mut other: Vec<usize> = (0..n).collect();
        for pair in &f.legs.joints {
            let child = |j: &String| {
                f.joints
                    .iter()
                    .find(|x| &x.name == j)
                    .and_then(|x| index(&x.child))
            };
            if let (Some(a), Some(b)) = (child(&pair[0]), child(&pair[1])) {
                other[a] = b;
                other[b] = a;
            }
        }
        Ok(Geometry {
            links,
            order,
            other,
            root,
        })
    }

    /// The points of the body ([`Points`]' layout) in the model's frame (the stance toe at
    /// the origin), each physical leg's links at its place this step (`swapped`: leg 2
    /// stands).
    fn points(&self, model: &Feet, q: &nalgebra::DVector<f64>, swapped: bool) -> Vec<P2> {
        let n = self.links.len();
        let theta = model.tree.link_angles(q);
        let axis = |i: usize| P2::new(theta[i].cos(), theta[i].sin());
        let mut prox = vec![P2::zeros(); n];
        prox[self.root] = model.tree.root_point(q);
        for &i in &self.order[1..] {
            let (p, at) = self.links[i].parent.expect("a child");
            prox[i] = prox[p] + axis(p) * at;
        }
        let far: Vec<P2> = (0..n)
            .map(|i| prox[i] + axis(i) * self.links[i].length)
            .collect();
        let shown = |i: usize| if swapped { self.other[i] } else { i };
        let mut points = vec![P2::zeros(); Points::len(n)];
        for i in 0..n {
            points[Points::prox(i)] = prox[shown(i)];
            points[Points::far(n, i)] = far[shown(i)];
        }
        for leg in 0..2 {
            let (toe, heel) = model.toe_heel(leg ^ usize::from(swapped), q);
            points[Points::toe(n, leg)] = toe;
            points[Points::heel(n, leg)] = heel;
        }
        let (hip, top) = (prox[self.root], far[self.root]);
        let up = (top - hip).try_normalize(0.0).unwrap_or_else(P2::zeros);
        points[Points::head(n)] = top + up * body::HEAD_OFFSET as f64;
        points
    }

    /// The body: each leg's links (leg 2 first, behind; a foot as its sole, and struts to an
    /// ankle above the sole), their joints, the torso, the hip and the head; each bone's
    /// length measured at `points`.
    fn body(&self, model: &Feet, points: &[P2]) -> Body {
        let n = self.links.len();
        let length = |a: usize, b: usize| (points[b] - points[a]).norm() as f32;
        let mut pieces = Vec::new();
        let bone = |from: usize, to: usize, radius: f32, part: Part, z: f32| Piece {
            shape: Shape::Bone {
                from,
                to,
                length: length(from, to),
            },
            radius,
            part,
            z,
        };
        let is_foot = |i: usize| model.feet.iter().any(|f| f.link == i);
        for (leg, physical) in [(1, Leg::Two), (0, Leg::One)] {
            let z = body::leg_z(physical);
            let part = Part::Leg(physical);
            let links = self
                .order
                .iter()
                .copied()
                .filter(|&i| self.links[i].leg == Some(leg));
            for i in links.clone() {
                if is_foot(i) {
                    let (toe, heel, ankle) =
                        (Points::toe(n, leg), Points::heel(n, leg), Points::prox(i));
                    pieces.push(bone(heel, toe, SOLE_RADIUS, part, z));
                    // An ankle above the sole (rabbit-feet's 8 cm) stands on two struts.
                    let (a, b, c) = (points[ankle], points[heel], points[toe]);
                    let off = ((c - b).perp(&(a - b))).abs() / (c - b).norm().max(1e-9);
                    if off > 0.01 {
                        pieces.push(bone(ankle, heel, STRUT_RADIUS, part, z));
                        pieces.push(bone(ankle, toe, STRUT_RADIUS, part, z));
                    }
                } else {
                    let radius = match self.links[i].depth {
                        0 | 1 => body::FEMUR_RADIUS,
                        _ => body::TIBIA_RADIUS,
                    };
                    pieces.push(bone(Points::prox(i), Points::far(n, i), radius, part, z));
                }
            }
            for i in links {
                pieces.push(Piece {
                    shape: Shape::Disc {
                        at: Points::prox(i),
                    },
                    radius: body::JOINT_RADIUS,
                    part: Part::Joint,
                    z: z + body::JOINT_LIFT,
                });
            }
        }
        let r = self.root;
        pieces.push(bone(
            Points::prox(r),
            Points::far(n, r),
            body::TORSO_RADIUS,
            Part::Torso,
            body::TORSO_Z,
        ));
        pieces.push(Piece {
            shape: Shape::Disc {
                at: Points::prox(r),
            },
            radius: body::JOINT_RADIUS,
            part: Part::Joint,
            z: body::HIP_Z,
        });
        pieces.push(Piece {
            shape: Shape::Disc {
                at: Points::head(n),
            },
            radius: body::HEAD_RADIUS,
            part: Part::Torso,
            z: body::TORSO_Z,
        });
        Body { pieces }
    }
}

/// The layout of a walker with feet's points (`n` links): each link's proximal joint, each
/// link's far end, each physical leg's toe and heel, the head.
struct Points;

impl Points {
    const fn len(n: usize) -> usize {
        2 * n + 5
    }
    const fn prox(i: usize) -> usize {
        i
    }
    const fn far(n: usize, i: usize) -> usize {
        n + i
    }
    const fn toe(n: usize, leg: usize) -> usize {
        2 * n + 2 * leg
    }
    const fn heel(n: usize, leg: usize) -> usize {
        2 * n + 2 * leg + 1
    }
    const fn head(n: usize) -> usize {
        2 * n + 4
    }
}

/// A run of a walker with feet as the window shows it: the simulator and its controller
/// from the gait's orbit, and the panel's settings. Simulation time is the only clock, as
/// for RABBIT ([`super::live::Live`]): frame i of a headless render shows time i / fps.
#[derive(Resource)]
pub struct FeetLive {
    pub model: Feet,
    /// The robot file.
    pub robot: PathBuf,
    geometry: Geometry,
    body: Body,
    /// The gait walked, and its file (`None`: the robot's shipped one).
    pub gait: FeetGait,
    pub gait_path: Option<PathBuf>,
    /// The robot's gaits in `assets/gaits` (the panel's list).
    pub gaits: Vec<PathBuf>,
    /// Impacts after which the run has walked.
    pub steps: usize,
    /// The pushes of every run (`--push` during `--push-step`, or a scenario's `[[push]]`).
    pushes: Vec<PushSpec>,
    /// Those waiting for their step's phase.
    schedule: PushSchedule,
    pub sim: FootedSim,
    controller: FeetHzd,
    /// The gait's orbit (the teaching views draw it).
    pub orbit: Orbit,
    /// Simulated time the display has asked for.
    target: f64,
    pub paused: bool,
    /// Speed × (simulated per displayed second).
    pub speed: f64,
    pub auto_reset: bool,
    /// Hip positions (world) every 20 ms of simulated time, for the trail.
    pub trail: Vec<(f64, P2)>,
    /// Why the last reset or gait switch failed, shown in the panel.
    pub error: Option<String>,
    /// Simulated time at which the run ended.
    ended_at: Option<f64>,
    /// The panel's push: force (N), direction (deg, 0 forward, 90 up), duration (s).
    pub push_force: f64,
    pub push_direction_deg: f64,
    pub push_duration: f64,
    /// The mouse spring's anchor (world, m) while the torso is held.
    pub drag_anchor: Option<P2>,
    /// The push button's force (N) and the time it ends (s): one at a time, a press
    /// replaces it (as RABBIT's).
    button: Option<(P2, f64)>,
    /// How many of the simulator's pushes are the scenario's: the user's (the button's, the
    /// spring's) follow them, given anew before each tick.
    scenario_pushes: usize,
}

/// The simulator and controller of `gait` from its orbit, pushed by `pushes` (as the CLI's
/// run starts; the error says the gait cannot be walked).
fn start(model: &Feet, gait: &FeetGait, steps: usize, pushes: &[PushSpec]) -> Result<Started> {
    let s = walker_sim::feet::start(model, gait, steps, 1.0, pushes)?;
    Ok((s.sim, s.controller, s.schedule, s.orbit))
}

/// A run started: the simulator, the controller, the pushes waiting, the orbit.
type Started = (FootedSim, FeetHzd, PushSchedule, Box<Orbit>);

impl FeetLive {
    /// A run of the robot file `robot` (a walker with feet) on `gait` (none: its shipped
    /// gait), `steps` steps long, from the gait's orbit, pushed by `pushes`.
    pub fn new(
        robot: &Path,
        gait: Option<&Path>,
        steps: usize,
        pushes: Vec<PushSpec>,
    ) -> Result<FeetLive> {
        let Some(model) = walker_sim::feet::footed(robot)? else {
            bail!("{}: not a walker with feet", robot.display());
        };
        let file = Robot::load(robot)?;
        let geometry = Geometry::new(&file, &model)?;
        let g = walker_sim::feet::load_gait(&model, gait)?;
        let (sim, controller, schedule, orbit) = start(&model, &g, steps, &pushes)?;
        let q0 = split(sim.state()).0;
        let points = geometry.points(&model, &q0, false);
        let body = geometry.body(&model, &points);
        let prefix = format!("{}-", model.name);
        let mut gaits: Vec<PathBuf> = walker_sim::feet::gait_dirs()
            .iter()
            .flat_map(|d| walker_sim::physics::text::files_in(d, "json"))
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&prefix))
            })
            .collect();
        gaits.sort();
        gaits.dedup();
        // The scenario's pushes of a fixed window are the simulator's from the start.
        let fixed_pushes = sim.pushes.len();
        Ok(FeetLive {
            model,
            robot: robot.to_path_buf(),
            geometry,
            body,
            gait: g,
            gait_path: gait.map(Path::to_path_buf),
            gaits,
            steps,
            pushes,
            schedule,
            sim,
            controller,
            orbit: *orbit,
            target: 0.0,
            paused: false,
            speed: 1.0,
            auto_reset: false,
            trail: Vec::new(),
            error: None,
            ended_at: None,
            push_force: 40.0,
            push_direction_deg: 0.0,
            push_duration: 0.2,
            drag_anchor: None,
            button: None,
            scenario_pushes: fixed_pushes,
        })
    }

    /// Starts again from the orbit of the gait `path` (none: the one walked); a gait that
    /// cannot be walked keeps the run and says why.
    pub fn reset_to(&mut self, path: Option<PathBuf>) {
        let gait = match &path {
            Some(p) => walker_sim::feet::load_gait(&self.model, Some(p)).map_err(Into::into),
            None => Ok(self.gait.clone()),
        };
        let started =
            gait.and_then(|g| start(&self.model, &g, self.steps, &self.pushes).map(|s| (g, s)));
        match started {
            Ok((g, (sim, controller, schedule, orbit))) => {
                self.gait = g;
                if path.is_some() {
                    self.gait_path = path;
                }
                // The scenario's pushes of a fixed window are the simulator's from the start.
                self.scenario_pushes = sim.pushes.len();
                self.sim = sim;
                self.controller = controller;
                self.schedule = schedule;
                self.orbit = *orbit;
                self.target = 0.0;
                self.trail.clear();
                self.error = None;
                self.ended_at = None;
                self.drag_anchor = None;
                self.button = None;
            }
            Err(e) => self.error = Some(format!("{e:#}")),
        }
    }

    /// Runs `seconds` of simulated time, tick by tick (also the paused "step" button).
    pub fn run_for(&mut self, seconds: f64) {
        self.target += seconds;
        while self.sim.outcome().is_none() && self.sim.time() + 1e-9 < self.target {
            self.pull();
            self.sim.tick(&mut self.controller);
            let t = self.sim.time();
            if self.trail.last().is_none_or(|(tl, _)| t - tl >= 0.02) {
                let hip = self.world(self.model.tree.root_point(&self.q()));
                self.trail.push((t, hip));
            }
        }
        self.forget_past();
        if let Some(end) = self
            .ended_at
            .or_else(|| self.sim.outcome().map(|_| self.sim.time()))
        {
            self.ended_at = Some(end);
            // Auto-reset 1.5 s of display time after a fall, as RABBIT's window does.
            let fell = self.sim.outcome().is_some_and(|o| !o.walked());
            if self.auto_reset && self.target - end > 1.5 && fell {
                self.reset_to(None);
            }
        }
    }

    /// Keeps the samples and the trail of the last [`HISTORY_S`] and the last impacts: the
    /// window's memory stays bounded however long the walk.
    fn forget_past(&mut self) {
        let ticks = (HISTORY_S / self.sim.config.control_period) as usize;
        if self.sim.samples.len() > 2 * ticks {
            let drop = self.sim.samples.len() - ticks;
            self.sim.samples.drain(..drop);
        }
        if self.sim.impacts.len() > 2 * IMPACTS_KEPT {
            let drop = self.sim.impacts.len() - IMPACTS_KEPT;
            self.sim.impacts.drain(..drop);
        }
        let now = self.sim.time();
        if self
            .trail
            .first()
            .is_some_and(|(t, _)| *t < now - 2.0 * HISTORY_S)
        {
            self.trail.retain(|(t, _)| *t >= now - HISTORY_S);
        }
    }

    /// The joint angles now.
    fn q(&self) -> nalgebra::DVector<f64> {
        split(self.sim.state()).0
    }

    /// The stance toe's place in the world (m): the last landing's, or the start's.
    pub fn stance_x(&self) -> f64 {
        self.sim.impacts.last().map_or(0.0, |l| l.stance_x)
    }

    /// A point of the model's frame (the stance toe at the origin) in the world.
    fn world(&self, p: P2) -> P2 {
        p + P2::new(self.stance_x(), 0.0)
    }

    /// The physical leg standing this step (leg 1 stands first; they swap at each impact).
    pub fn stance_leg(&self) -> Leg {
        if self.sim.step().is_multiple_of(2) {
            Leg::One
        } else {
            Leg::Two
        }
    }

    /// The last control period's sample (what the panel and the markers show), if it is of
    /// the step shown (a period that ended in an impact sampled the step before, on the other
    /// foot) and its numbers are finite.
    pub fn sample(&self) -> Option<&FootSample> {
        self.sim.samples.last().filter(|s| {
            s.step == self.sim.step()
                && [s.cop, s.fri, s.force.x, s.force.y, s.stance_x]
                    .iter()
                    .all(|v| v.is_finite())
        })
    }

    /// The pushes of `sample`'s period that act, each with the point it acts at (world).
    pub fn push_points(&self, sample: &FootSample) -> Vec<(P2, P2)> {
        let q = self.q();
        let root = self.geometry.root;
        [
            (self.model.tree.com(root, &q), sample.push.torso),
            (self.model.tree.root_point(&q), sample.push.hip),
        ]
        .into_iter()
        .filter(|(_, f)| f.norm() > 0.0)
        .map(|(at, f)| (self.world(at), f))
        .collect()
    }

    /// The stance foot's heel and toe in the world.
    pub fn stance_heel_toe(&self) -> (P2, P2) {
        let (toe, heel) = self.model.toe_heel(0, &self.q());
        (self.world(heel), self.world(toe))
    }

    /// The speed of the last finished step (m/s), once there is one.
    pub fn last_step_speed(&self) -> Option<f64> {
        let imp = &self.sim.impacts;
        let (last, before) = match imp.len() {
            0 => return None,
            1 => (&imp[0], (0.0, 0.0)),
            k => (&imp[k - 1], (imp[k - 2].t, imp[k - 2].stance_x)),
        };
        // Trimmed impacts are never the first: the one before is kept.
        (self.sim.step() == 1 || imp.len() > 1)
            .then(|| (last.stance_x - before.1) / (last.t - before.0))
            .filter(|v| v.is_finite())
    }

    pub fn outcome(&self) -> Option<Outcome> {
        self.sim.outcome()
    }

    /// A push on the torso's centre of mass of `force` (N) for `duration` (s) from now (the
    /// panel's button; the page's), in place of one still acting. Not finite, or not a
    /// positive duration: nothing.
    pub fn push_now(&mut self, force: P2, duration: f64) {
        if force.iter().all(|f| f.is_finite()) && duration.is_finite() && duration > 0.0 {
            self.button = Some((force, self.sim.time() + duration));
        }
    }

    /// Sets the mouse spring's anchor (world, m), or releases it (`None`, or not finite).
    pub fn set_drag(&mut self, anchor: Option<P2>) {
        self.drag_anchor = anchor.filter(|a| a.iter().all(|v| v.is_finite()));
    }

    /// Before a tick: the scenario's pushes due (their schedule), then the user's for this
    /// control period alone: the button's while it lasts, the mouse spring's from the torso's
    /// centre of mass now. Last period's user pushes are taken off first, so that nothing
    /// accumulates and a period cut short (a switch, a landing) holds each force once.
    fn pull(&mut self) {
        self.sim.pushes.truncate(self.scenario_pushes);
        self.schedule.fire(&mut self.sim, &self.gait);
        self.scenario_pushes = self.sim.pushes.len();
        let now = self.sim.time();
        let during = |force: P2| Push {
            force,
            window: PushWindow::Time {
                start: now,
                end: f64::INFINITY,
            },
            at: PushPoint::TorsoCom,
        };
        self.button = self.button.filter(|(_, end)| now < *end);
        if let Some((force, _)) = self.button {
            self.sim.pushes.push(during(force));
        }
        if let Some(anchor) = self.drag_anchor {
            let (p, v) = self.torso_com();
            self.sim
                .pushes
                .push(during(super::live::spring_force(anchor, p, v)));
        }
    }

    /// The torso's centre of mass in the world and its velocity (m, m/s).
    fn torso_com(&self) -> (P2, P2) {
        self.torso_com_at(self.sim.state(), self.stance_x())
    }

    /// The torso's centre of mass and its velocity at the state `x` of a step whose stance
    /// toe is at `stance_x`.
    fn torso_com_at(&self, x: &FootState, stance_x: f64) -> (P2, P2) {
        let (q, dq) = split(x);
        let root = self.geometry.root;
        let v = self.model.tree.com_jacobian(root, &q) * dq;
        (
            self.model.tree.com(root, &q) + P2::new(stance_x, 0.0),
            P2::new(v[0], v[1]),
        )
    }

    /// The robot's name: its file's (`feet7` for `assets/robots/feet7.toml`), as RABBIT's
    /// run and the page name theirs.
    pub fn robot_name(&self) -> String {
        self.robot
            .file_stem()
            .and_then(|s| s.to_str())
            .map_or_else(|| self.model.name.clone(), str::to_string)
    }

    /// The gait's name as the panel shows it.
    pub fn gait_label(&self) -> String {
        match &self.gait_path {
            Some(p) => p.file_stem().map_or_else(
                || self.gait.name.clone(),
                |s| s.to_string_lossy().into_owned(),
            ),
            None => self.gait.name.clone(),
        }
    }

    /// The body the window draws (its bones, soles and discs over [`Points`]' layout) and
    /// its points in the world (m) now: what the browser page draws (`serve/feet.rs`).
    pub fn body_in_world(&self) -> (&Body, Vec<P2>) {
        let swapped = self.stance_leg() == Leg::Two;
        let points = self.geometry.points(&self.model, &self.q(), swapped);
        (
            &self.body,
            points.into_iter().map(|p| self.world(p)).collect(),
        )
    }

    /// The torso's centre of mass and the hip in the world (m) now: where a push acts and
    /// the mouse spring pulls ([`Self::push_points`]).
    pub fn torso_com_and_hip(&self) -> (P2, P2) {
        let hip = self.world(self.model.tree.root_point(&self.q()));
        (self.torso_com().0, hip)
    }
}

impl Shown for FeetLive {
    fn advance(&mut self, dt: f64) {
        if self.paused {
            return;
        }
        let speed = super::live::clamp(self.speed, SPEED_RANGE);
        self.run_for(dt.clamp(0.0, 0.1) * speed);
    }

    fn time(&self) -> f64 {
        self.sim.time()
    }

    fn points(&self) -> Vec<Vec2> {
        let swapped = self.stance_leg() == Leg::Two;
        self.geometry
            .points(&self.model, &self.q(), swapped)
            .into_iter()
            .map(|p| v2(self.world(p)))
            .collect()
    }

    fn focus(&self) -> Vec2 {
        v2(self.world(self.model.tree.root_point(&self.q())))
    }
}

impl super::input::Grabbable for FeetLive {
    fn torso(&self) -> (P2, P2) {
        let q = self.q();
        let r = self.geometry.root;
        let n = self.geometry.links.len();
        let points = self.geometry.points(&self.model, &q, false);
        (
            self.world(points[Points::prox(r)]),
            self.world(points[Points::far(n, r)]),
        )
    }
    fn can_grab(&self) -> bool {
        self.outcome().is_none()
    }
    fn dragging(&self) -> bool {
        self.drag_anchor.is_some()
    }
    fn set_drag(&mut self, anchor: Option<P2>) {
        FeetLive::set_drag(self, anchor);
    }
}

/// Space pauses and runs (the window only).
pub fn pause_key(
    keys: Res<ButtonInput<KeyCode>>,
    pointer: Res<super::input::Pointer>,
    mut live: ResMut<FeetLive>,
) {
    if !pointer.ui_wants_keys && keys.just_pressed(KeyCode::Space) {
        live.paused = !live.paused;
    }
}

/// The feet's scene and panels (the cameras, ground and clocks are added by `mod.rs`).
pub struct FeetPlugin;

impl Plugin for FeetPlugin {
    fn build(&self, app: &mut App) {
        super::scene::add_scene::<FeetLive, _, _>(app, setup_feet, draw_feet);
        app.add_systems(EguiPrimaryContextPass, feet_panels);
    }
}

/// The support interval's bar (in the phase's colour) and the centre of pressure's disc.
#[derive(Component)]
enum Marker {
    Support(Phase),
    Cop,
}

fn setup_feet(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
    live: Res<FeetLive>,
) {
    spawn_body(&mut commands, &mut meshes, &mut materials, &live.body);
    spawn_ground(&mut commands, &mut meshes, &mut materials);
    let bar = meshes.add(Rectangle::new(1.0, BAR_HEIGHT));
    for (phase, c) in [(Phase::Flat, FLAT_COLOR), (Phase::Roll, ROLL_COLOR)] {
        commands.spawn((
            Marker::Support(phase),
            Mesh2d(bar.clone()),
            MeshMaterial2d(materials.add(c)),
            Transform::from_xyz(0.0, BAR_Y, 0.05),
            Visibility::Hidden,
        ));
    }
    commands.spawn((
        Marker::Cop,
        Mesh2d(meshes.add(Triangle2d::new(
            Vec2::new(0.0, -0.004),
            Vec2::new(-0.5 * COP_WIDTH, -COP_DEPTH),
            Vec2::new(0.5 * COP_WIDTH, -COP_DEPTH),
        ))),
        MeshMaterial2d(materials.add(COP_COLOR)),
        Transform::from_xyz(0.0, 0.0, 0.06),
        Visibility::Hidden,
    ));
}

/// The ground, the trail, the support interval, the centre of pressure with the ground's
/// force, and the foot-rotation indicator.
fn draw_feet(
    live: Res<FeetLive>,
    layout: Res<Layout>,
    cam: Single<&Transform, (With<MainCamera>, Without<Marker>)>,
    mut markers: Query<(&Marker, &mut Transform, &mut Visibility)>,
    mut gizmos: Gizmos,
    mut thick: Gizmos<ThickGizmos>,
) {
    draw_ground(&mut gizmos, &mut thick, cam.translation.x, &layout);
    let t = live.sim.time();
    let from = live.trail.partition_point(|(tp, _)| *tp < t - HISTORY_S);
    draw_trail(&mut gizmos, &live.trail[from..]);
    let (heel, toe) = live.stance_heel_toe();
    let (x0, x1) = (v2(heel).x.min(v2(toe).x), v2(heel).x.max(v2(toe).x));
    let phase = live.sim.phase();
    let sample = live.sample();
    let cop = sample.map(|s| Vec2::new((s.stance_x + s.cop) as f32, 0.0));
    for (m, mut tf, mut vis) in &mut markers {
        match m {
            Marker::Support(p) => {
                tf.translation.x = 0.5 * (x0 + x1);
                tf.scale.x = (x1 - x0).max(0.01);
                *vis = if *p == phase {
                    Visibility::Inherited
                } else {
                    Visibility::Hidden
                };
            }
            Marker::Cop => match cop {
                Some(c) => {
                    tf.translation.x = c.x;
                    *vis = Visibility::Inherited;
                }
                None => *vis = Visibility::Hidden,
            },
        }
    }
    if let Some(s) = sample {
        let at = Vec2::new((s.stance_x + s.cop) as f32, 0.0);
        let force = Vec2::new(s.force.x as f32, s.force.y as f32);
        arrow(&mut thick, at, force, GRF_SCALE, GRF_COLOR);
        // A push, where it acts (the torso's centre of mass, the hip), as RABBIT's.
        for (at, f) in live.push_points(s) {
            arrow(&mut thick, v2(at), v2(f), PUSH_SCALE, PUSH_COLOR);
        }
        if let Some(anchor) = live.drag_anchor {
            draw_spring(&mut gizmos, v2(live.torso_com().0), v2(anchor));
        }
        let fri = Vec2::new((s.stance_x + s.fri) as f32, FRI_Y);
        gizmos
            .circle_2d(Isometry2d::from_translation(fri), FRI_RADIUS, FRI_COLOR)
            .resolution(32);
    }
}

/// The phase's name and colour.
fn phase_label(phase: Phase) -> (&'static str, egui::Color32) {
    match phase {
        Phase::Flat => ("flat (fully actuated)", color32(palette::SUPPORT_FLAT)),
        Phase::Roll => ("toe roll (underactuated)", color32(palette::SUPPORT_ROLL)),
    }
}

fn feet_panels(
    mut contexts: EguiContexts,
    mut live: ResMut<FeetLive>,
    mut overlays: ResMut<Overlays>,
    shell: super::panel::Shell,
) -> bevy::prelude::Result {
    let ctx = contexts.ctx_mut()?;
    let live: &mut FeetLive = &mut live;
    let super::panel::Shell {
        layout,
        headless,
        choice,
    } = shell;
    let headless = headless.is_some();
    side_and_bottom(
        ctx,
        &layout,
        live,
        |ui, live| {
            super::panel::robot_picker(ui, choice);
            controls(ui, live, headless);
            ui.separator();
            ui.label("teach");
            ui.checkbox(&mut overlays.zero_dynamics, "zero dynamics of both phases");
            ui.checkbox(&mut overlays.stride_map, "stride map");
        },
        plots,
    );
    let view = FeetView {
        model: &live.model,
        orbit: &live.orbit,
        samples: &live.sim.samples,
        impacts: &live.sim.impacts,
        step: live.sim.step(),
    };
    super::teach::feet::windows(ctx, &view, &overlays, layout.width - layout.side_panel);
    if let Some(outcome) = live.outcome()
        && banner(ctx, outcome)
    {
        live.reset_to(None);
    }
    Ok(())
}

fn controls(ui: &mut egui::Ui, live: &mut FeetLive, headless: bool) {
    ui.add_space(4.0);
    ui.heading(format!("{}: walking with feet", live.model.name));
    let t = live.sim.time();
    let (phase, phase_color) = phase_label(live.sim.phase());
    let m = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:+.3} m"));
    let sample = live.sample();
    egui::Grid::new("feet-status")
        .num_columns(2)
        .show(ui, |ui| {
            ui.label("robot");
            ui.monospace(&live.model.name);
            ui.end_row();
            ui.label("gait");
            ui.monospace(live.gait_label());
            ui.end_row();
            ui.label("time");
            ui.monospace(format!("{t:.3} s"));
            ui.end_row();
            // Steps taken (impacts), as RABBIT's panel and the banner count them.
            ui.label("steps");
            ui.monospace(format!(
                "{} ({} stands)",
                live.sim.step(),
                match live.stance_leg() {
                    Leg::One => "leg 1",
                    Leg::Two => "leg 2",
                }
            ));
            ui.end_row();
            ui.label("phase");
            ui.label(egui::RichText::new(phase).color(phase_color).strong());
            ui.end_row();
            ui.label("CoP from the toe");
            ui.monospace(m(sample.map(|s| s.cop)));
            ui.end_row();
            ui.label("FRI from the toe");
            ui.monospace(m(sample.map(|s| s.fri)));
            ui.end_row();
            ui.label("sole, heel to toe");
            ui.monospace(format!("{:+.3} to 0 m", -live.model.sole));
            ui.end_row();
            ui.label("ground force (x, y)");
            ui.monospace(sample.map_or("—".into(), |s| {
                format!("{:+.0}, {:+.0} N", s.force.x, s.force.y)
            }));
            ui.end_row();
            ui.label("push");
            ui.monospace(sample.map_or("—".into(), |s| {
                let f = s.push.torso + s.push.hip;
                if f.norm() > 0.0 {
                    format!("{:+.0}, {:+.0} N", f.x, f.y)
                } else {
                    "none".into()
                }
            }));
            ui.end_row();
            ui.label("speed (last step)");
            ui.monospace(
                live.last_step_speed()
                    .map_or("—".into(), |v| format!("{v:.3} m/s")),
            );
            ui.end_row();
            ui.label("outcome");
            ui.monospace(match live.outcome() {
                None => "walking".to_string(),
                Some(Outcome::Walked { steps }) => format!("walked {steps} steps"),
                Some(Outcome::Fell { reason, .. }) => format!("fell: {reason}"),
            });
            ui.end_row();
        });
    if let Some(e) = &live.error {
        ui.colored_label(LIMIT_COLOR, e);
    }
    ui.separator();
    // What the marks on the ground are, each beside a swatch of its colour.
    let key = |ui: &mut egui::Ui, c: egui::Color32, text: &str| {
        ui.horizontal(|ui| {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(18.0, 8.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 1.0, c);
            ui.label(egui::RichText::new(text).small());
        });
    };
    for (c, text) in [
        (palette::SUPPORT_FLAT, "support, heel to toe: the foot flat"),
        (
            palette::SUPPORT_ROLL,
            "support: the foot rolling on its toe",
        ),
        (palette::COP, "centre of pressure (CoP), the triangle"),
        (palette::FRI, "foot-rotation indicator (FRI), the ring"),
        (palette::GRF, "ground reaction force, at the CoP"),
    ] {
        key(ui, color32(c), text);
    }
    ui.separator();

    let current = live.gait_path.clone();
    let label = |p: &Option<PathBuf>| match p {
        Some(p) => p
            .file_stem()
            .map_or("?".into(), |s| s.to_string_lossy().into_owned()),
        None => format!("{} (shipped)", live.gait.name),
    };
    let mut chosen = current.clone();
    egui::ComboBox::from_label("gait")
        .selected_text(label(&current))
        .show_ui(ui, |ui| {
            for f in &live.gaits {
                ui.selectable_value(&mut chosen, Some(f.clone()), label(&Some(f.clone())));
            }
        });
    if chosen != current {
        live.reset_to(chosen);
    }
    ui.add(
        egui::Slider::new(&mut live.speed, SPEED_RANGE.0..=SPEED_RANGE.1)
            .logarithmic(true)
            .clamping(egui::SliderClamping::Always)
            .text("speed ×"),
    );
    ui.horizontal(|ui| {
        let label = if live.paused { "▶ run" } else { "⏸ pause" };
        if ui.button(label).clicked() {
            live.paused = !live.paused;
        }
        if ui
            .add_enabled(live.paused, egui::Button::new("step 10 ms"))
            .clicked()
        {
            live.run_for(0.01);
        }
        if ui.button("⟲ reset").clicked() {
            live.reset_to(None);
        }
    });
    ui.checkbox(&mut live.auto_reset, "reset automatically after a fall");
    ui.separator();
    if super::panel::push_controls(
        ui,
        &mut live.push_force,
        &mut live.push_direction_deg,
        &mut live.push_duration,
    ) {
        let (f, d) =
            super::live::button_push(live.push_force, live.push_direction_deg, live.push_duration);
        live.push_now(f, d);
    }
    if headless {
        ui.label(egui::RichText::new("rendered headless").small());
    }
    ui.separator();
    ui.label(
        egui::RichText::new(
            "Walking with feet (book ch. 10): --push, or a scenario's [[push]], pushes every \
             run; the button and the mouse (drag the torso) push now. Controllers, the twin \
             and the timeline are RABBIT's only for now.",
        )
        .small(),
    );
}

/// Seven coordinates' colours: RABBIT's five and two more.
const COORD_COLORS: [egui::Color32; DOF] = [
    JOINT_COLORS[0],
    JOINT_COLORS[1],
    JOINT_COLORS[2],
    JOINT_COLORS[3],
    egui::Color32::from_rgb(110, 180, 80),
    egui::Color32::from_rgb(190, 120, 200),
    JOINT_COLORS[4],
];

fn plots(ui: &mut egui::Ui, live: &mut FeetLive) {
    let live: &FeetLive = live;
    let size = (
        (ui.available_width() - 16.0) / 3.0,
        (ui.available_height() - 22.0).max(40.0),
    );
    let samples = &live.sim.samples;
    let t = live.sim.time();
    let from = samples.partition_point(|s| s.t < t - HISTORY_S);
    let shown = &samples[from..];
    let stride = (shown.len() / 150).max(1);
    let thin: Vec<&FootSample> = shown.iter().step_by(stride).collect();
    // The joints by their pair's name, stance (st) or swing (sw) leg: the coordinates swap
    // legs at each impact (the relabelling); last the stance sole's angle q_N.
    let owned: Vec<String> = live.model.tree.coordinates[..DOF - 1]
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let base = n
                .trim_end_matches(|c: char| c.is_ascii_digit())
                .trim_end_matches('-');
            format!("{base} {}", if i % 2 == 0 { "st" } else { "sw" })
        })
        .chain(std::iter::once("sole q_N".to_string()))
        .collect();
    let names: Vec<&str> = owned.iter().map(String::as_str).collect();
    ui.horizontal(|ui| {
        let cop = color32(palette::COP);
        let fri = color32(palette::FRI);
        let series = [("CoP", cop), ("FRI", fri), ("heel, toe", LIMIT_COLOR)];
        small_plot(ui, "cop", "m from the toe:", &series, size, |p| {
            p.line(Line::new("CoP", finite(thin.iter().map(|s| [s.t, s.cop]))).color(cop));
            let pts = finite(thin.iter().map(|s| [s.t, s.fri.clamp(-1.0, 1.0)]));
            p.line(Line::new("FRI", pts).color(fri));
            for y in [0.0, -live.model.sole] {
                p.hline(
                    HLine::new("heel, toe", y)
                        .color(LIMIT_COLOR)
                        .style(LineStyle::dashed_loose()),
                );
            }
        });
        // One line per coordinate over time: the angles (the sole's too), the torques.
        let per_coordinate =
            |ui: &mut egui::Ui,
             id: &str,
             title: &str,
             n: usize,
             value: &dyn Fn(&FootSample, usize) -> f64| {
                let series: Vec<(&str, egui::Color32)> =
                    names[..n].iter().copied().zip(COORD_COLORS).collect();
                small_plot(ui, id, title, &series, size, |p| {
                    for (j, (name, c)) in series.iter().enumerate() {
                        let pts = finite(thin.iter().map(|s| [s.t, value(s, j)]));
                        p.line(Line::new(*name, pts).color(*c));
                    }
                });
            };
        per_coordinate(ui, "feet-angles", "angles (rad):", DOF, &|s, j| s.x[j]);
        per_coordinate(ui, "feet-torques", "torques (N·m):", DOF - 1, &|s, j| {
            s.u[j]
        });
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn live(robot: &str, gait: Option<&str>, steps: usize) -> FeetLive {
        let path = walker_sim::physics::robot::resolve(robot).unwrap();
        let gait = gait.map(|g| {
            walker_sim::physics::robot::robots_dir()
                .join("../gaits")
                .join(g)
        });
        FeetLive::new(&path, gait.as_deref(), steps, Vec::new()).unwrap()
    }

    /// Every bone's ends keep the bone's length (a link is rigid), both legs' in every step:
    /// the points follow the links and the legs' swap at each impact.
    fn bones_keep_their_lengths(l: &FeetLive) {
        let p = l.points();
        assert!(p.iter().all(|v| v.is_finite()), "{p:?}");
        for piece in &l.body.pieces {
            if let Shape::Bone { from, to, length } = piece.shape {
                let d = (p[to] - p[from]).length();
                assert!(
                    (d - length).abs() < 1e-4,
                    "bone {from}-{to}: {d} for {length}"
                );
            }
        }
    }

    #[test]
    fn every_link_is_drawn_and_stays_rigid_through_the_steps() {
        // feet7's ankle is on its sole: seven bones; rabbit-feet's is 8 cm above: each foot
        // also stands on two struts.
        for (robot, bones) in [("feet7", 7), ("rabbit-feet", 11)] {
            let mut l = live(robot, None, 10);
            let n = l
                .body
                .pieces
                .iter()
                .filter(|p| matches!(p.shape, Shape::Bone { .. }));
            assert_eq!(n.count(), bones, "{robot}");
            let mut phases = std::collections::HashSet::new();
            let mut legs = std::collections::HashSet::new();
            for _ in 0..60 {
                l.run_for(0.025);
                bones_keep_their_lengths(&l);
                phases.insert(l.sim.phase());
                legs.insert(l.stance_leg() == Leg::One);
                // The stance toe is on the ground at the stance toe's place.
                let (heel, toe) = l.stance_heel_toe();
                assert!((toe.x - l.stance_x()).abs() < 1e-9 && toe.y.abs() < 1e-9);
                // The centre of pressure shown is under the stance foot, heel to toe.
                let s = l.sample().expect("a sample of the step shown");
                let cop = s.stance_x + s.cop;
                assert_eq!(s.stance_x, l.stance_x());
                assert!(
                    cop >= heel.x.min(toe.x) - 1e-9 && cop <= toe.x + 1e-9,
                    "{cop}"
                );
            }
            assert!(l.outcome().is_none(), "{robot}: {:?}", l.outcome());
            assert_eq!(legs.len(), 2, "{robot}: both legs stood");
            if robot == "feet7" {
                assert_eq!(phases.len(), 2, "feet7 rolls on its toe");
            }
        }
    }

    #[test]
    fn a_fall_is_reported_and_a_long_walk_keeps_a_bounded_history() {
        let mut l = live("feet7", Some("feet7-flat-unstable-0.8.json"), 100);
        l.run_for(10.0);
        assert!(
            matches!(l.outcome(), Some(Outcome::Fell { .. })),
            "{:?}",
            l.outcome()
        );
        bones_keep_their_lengths(&l);
        assert!(l.sample().is_some());
        // Auto-reset starts again 1.5 s of display time after the fall.
        l.auto_reset = true;
        l.run_for(2.0);
        assert!(l.outcome().is_none() && l.sim.time() < 0.6);

        let mut l = live("feet7", None, 100_000);
        l.run_for(30.0);
        assert!(l.outcome().is_none(), "{:?}", l.outcome());
        let ticks = (HISTORY_S / l.sim.config.control_period) as usize;
        assert!(l.sim.samples.len() <= 2 * ticks && l.sim.samples.len() >= ticks);
        assert!(l.sim.impacts.len() <= 2 * IMPACTS_KEPT);
        assert!(l.trail.len() <= 2 * (2.0 * HISTORY_S / 0.02) as usize);
        let v = l.last_step_speed().unwrap();
        assert!((v - 1.0).abs() < 0.05, "{v}");
    }

    #[test]
    fn the_push_button_and_the_mouse_spring_push_the_torso() {
        use super::super::input::Grabbable;
        // Unpushed, pushed by the button, pulled by the spring: same start, 0.3 s.
        let run = |act: &dyn Fn(&mut FeetLive)| {
            let mut l = live("feet7", None, 10);
            l.run_for(0.1);
            act(&mut l);
            l.run_for(0.3);
            l
        };
        let hip_x = |l: &FeetLive| l.torso().0.x;
        let free = run(&|_| {});
        let pushed = run(&|l| l.push_now(P2::new(150.0, 0.0), 0.2));
        // The button's push acted for its 0.2 s on the torso's centre of mass (200 periods
        // of 1 ms, or 201 as the summed clock rounds), then ended and was forgotten.
        let acted = pushed
            .sim
            .samples
            .iter()
            .filter(|s| s.push.torso.x == 150.0);
        assert!((200..=201).contains(&acted.count()));
        assert!(pushed.sim.pushes.is_empty() && pushed.button.is_none());
        assert!(hip_x(&pushed) > hip_x(&free) + 0.005);
        // The spring pulls the torso back toward an anchor behind it, at most DRAG_MAX_N.
        let pulled = run(&|l| {
            let (hip, _) = l.torso();
            l.set_drag(Some(hip - P2::new(0.5, 0.0)));
        });
        assert!(pulled.dragging());
        let forces: Vec<f64> = pulled.sim.samples.iter().map(|s| s.push.torso.x).collect();
        assert!(forces.iter().rev().take(300).all(|f| *f < 0.0));
        assert!(
            forces
                .iter()
                .all(|f| f.abs() <= super::super::live::DRAG_MAX_N)
        );
        assert!(hip_x(&pulled) < hip_x(&free) - 0.005);
        // Only this period's pull is held: the list stays one push long.
        assert_eq!(pulled.sim.pushes.len(), 1);
        // Pressed again and again (paused, say): one push, the last press's, not their sum.
        let mut l = live("feet7", None, 10);
        l.paused = true;
        for _ in 0..300 {
            l.push_now(P2::new(40.0, 0.0), 0.2);
        }
        l.run_for(0.05);
        assert!(l.sim.samples.iter().all(|s| s.push.torso.x == 40.0));
        // Held across the periods a switch or a landing cuts short: each period holds the
        // spring's force at its own start, once.
        let mut l = live("feet7", None, 10);
        l.run_for(0.05);
        let anchor = l.torso().0 + P2::new(0.3, 0.0);
        l.set_drag(Some(anchor));
        let from = l.sim.samples.len();
        l.run_for(0.6);
        assert!(
            l.outcome().is_none() && !l.sim.impacts.is_empty(),
            "{:?}",
            l.outcome()
        );
        let held = &l.sim.samples[from..];
        let short = held
            .windows(2)
            .filter(|w| w[1].t - w[0].t < 0.999e-3)
            .count();
        assert!(short >= 2, "a switch and a landing in the second: {short}");
        for s in held {
            let (p, v) = l.torso_com_at(&s.x, s.stance_x);
            let f = super::super::live::spring_force(anchor, p, v);
            assert!(
                (s.push.torso - f).norm() < 1e-9,
                "t {}: {} for {}",
                s.t,
                s.push.torso,
                f
            );
        }
        // Released, or NaN: no spring; a NaN push is ignored.
        let mut l = run(&|l| {
            l.set_drag(Some(P2::new(f64::NAN, 0.0)));
            l.push_now(P2::new(f64::NAN, 0.0), 0.2);
            l.push_now(P2::new(10.0, 0.0), -1.0);
        });
        assert!(!l.dragging() && l.sim.pushes.is_empty());
        assert_eq!(l.torso(), free.torso());
        l.set_drag(Some(P2::new(0.0, 1.0)));
        l.set_drag(None);
        assert!(!l.dragging());
    }

    /// The stride map's dots are the run's own `ζ_a-`, at the section exactly: on feet7 (a
    /// roll) and rabbit-feet (flat-footed) they sit at the orbit's fixed point, within what
    /// the discrete controller (and rabbit-feet's clipped torques, docs/robots.md) move it.
    #[test]
    fn the_stride_map_measures_each_steps_zeta_at_the_end_of_its_flat_phase() {
        for (robot, within) in [("feet7", 0.006), ("rabbit-feet", 0.025)] {
            let mut l = live(robot, None, 12);
            l.run_for(20.0);
            assert!(
                matches!(l.outcome(), Some(Outcome::Walked { .. })),
                "{robot}"
            );
            let z =
                super::super::teach::feet::zeta_a_minus(&l.model, &l.sim.samples, &l.sim.impacts);
            assert!(z.len() >= 11, "{robot}: {}", z.len());
            let star = l.orbit.zeta_a_minus;
            for v in &z {
                assert!(
                    (v / star - 1.0).abs() < within,
                    "{robot}: {v} against {star}"
                );
            }
            // Settling: the change from step to step shrinks (the closed loop's map is a
            // contraction near its fixed point).
            let change = |k: usize| (z[k + 1] - z[k]).abs();
            let (first, last) = (change(1), change(z.len() - 2));
            assert!(last < 0.5 * first, "{robot}: {z:?}");
        }
    }

    /// A push of a fixed window (`--push N --push-step K`) acts through its step with the
    /// user's pushes given around it, after a reset too.
    #[test]
    fn a_push_of_a_step_acts_beside_the_users() {
        use walker_sim::control::scenario::PushSpec;
        let path = walker_sim::physics::robot::resolve("feet7").unwrap();
        let push = PushSpec {
            force: 30.0,
            step: Some(1),
            ..PushSpec::default()
        };
        let mut l = FeetLive::new(&path, None, 10, vec![push]).unwrap();
        for _ in 0..2 {
            l.push_now(P2::new(5.0, 0.0), 0.05);
            l.run_for(1.2);
            let in_step = |k: usize| l.sim.samples.iter().filter(move |s| s.step == k);
            assert!(in_step(1).count() > 100);
            assert!(in_step(1).all(|s| (s.push.torso.x - 30.0).abs() < 1e-12));
            assert!(in_step(0).take(40).all(|s| s.push.torso.x == 5.0));
            l.reset_to(None);
        }
    }
}
