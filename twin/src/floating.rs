//! The floating twin: the walker as a rapier multibody with a free torso root and a small ball
//! collider at each foot, on a ground collider (friction 0.6, no restitution). Nothing pins the
//! stance foot and nothing applies an impact map: rapier's contact solver holds the stance foot
//! and stops the landing one. The controller reads the twin's state in our coordinates, with
//! the stance label switched when the swing foot touches down in front.
//!
//! The tree is torso (free: x, y, angle of the hip frame) → hip → femur → knee → tibia, for
//! each leg; revolute coordinates are child-minus-parent angles as in [`crate::pinned`].

use crate::body::{self, mass_properties};
use crate::metric::Metric;
use crate::pinned::apply_joint_torques;
use rapier2d_f64::prelude::*;
use walker_control::{ComputedTorque, Gains, Gait};
use walker_physics::kinematics::{Link, Pose};
use walker_physics::{Controller, Model, State, Torques, Vec2};

/// Foot ball radius (m): small against the 0.4 m tibia; the ground's top is lowered by it so
/// that the tibia's end touches y = 0.
pub const FOOT_RADIUS: f64 = 0.005;
/// Ground friction coefficient (the thesis' mu).
pub const MU: f64 = 0.6;
/// The feet touch the ground only (never each other, when the swing foot passes).
const FOOT: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
const GROUND: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);

/// The ground: a fixed box whose top is at `y = −FOOT_RADIUS`, so that a foot ball's centre
/// (the contact point) rests at `y = 0`; friction `mu`, no restitution, touched by the feet
/// only.
pub(crate) fn ground(world: &mut PhysicsWorld, mu: f64) -> ColliderHandle {
    world
        .insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, -FOOT_RADIUS - 0.5)),
            ColliderBuilder::cuboid(1.0e4, 0.5)
                .friction(mu)
                .restitution(0.0)
                .collision_groups(GROUND),
        )
        .1
}

/// A foot ball of [`FOOT_RADIUS`] at `at` on `body` (no mass of its own), friction `mu`.
pub(crate) fn foot_ball(
    world: &mut PhysicsWorld,
    body: RigidBodyHandle,
    at: Vector,
    mu: f64,
) -> ColliderHandle {
    world.insert_collider(
        ColliderBuilder::ball(FOOT_RADIUS)
            .translation(at)
            .density(0.0)
            .friction(mu)
            .restitution(0.0)
            .collision_groups(FOOT),
        Some(body),
    )
}

/// The physical legs' bodies: femur and tibia of leg 0 and leg 1.
struct Leg {
    femur: RigidBodyHandle,
    tibia: RigidBodyHandle,
}

/// The free-floating multibody twin on its ground.
pub struct FloatingTwin {
    pub world: PhysicsWorld,
    torso: RigidBodyHandle,
    legs: [Leg; 2],
    /// The foot balls (by physical leg) and the ground, for their contact impulses.
    balls: [ColliderHandle; 2],
    ground: ColliderHandle,
    any_joint: MultibodyJointHandle,
    /// The physical leg (0 or 1) in stance.
    pub stance: usize,
    params: walker_physics::Params,
    /// Simulated time, s, and the time of the last landing.
    pub t: f64,
    last_landing: f64,
}

/// A swing foot that touched down in front of the stance foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// The twin's state just before the touchdown step, in the old labels (its x-).
    pub pre: State,
    /// Landing foot x minus stance foot x, m.
    pub step_length: f64,
}

impl FloatingTwin {
    /// The twin at state `x` with its stance foot (leg 0) at world `(foot_x, 0)`, at rest on
    /// the ground, stepping by `dt`.
    pub fn new(model: &Model, foot_x: f64, x: &State, dt: f64) -> FloatingTwin {
        let params = model.params;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -params.gravity);
        world.integration_parameters.dt = dt;
        let ground = ground(&mut world, MU);
        let body = |world: &mut PhysicsWorld, link: Link| {
            world.insert_body(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(mass_properties(&params, link))
                    .can_sleep(false),
            )
        };
        // The torso's body frame sits at its centre of mass (not at the hip, as in the pinned
        // twin): rapier integrates a free root's coordinates with the velocity of its centre
        // of mass, so the two points must coincide for positions and dynamics to agree.
        let tm = mass_properties(&params, Link::Torso);
        let torso = world.insert_body(
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    tm.mass(),
                    params.torso.inertia,
                ))
                .can_sleep(false),
        );
        let torso_com = params.torso.com;
        let (lf, lt) = (params.femur.length, params.tibia.length);
        let legs = [Link::StanceFemur, Link::SwingFemur].map(|femur_link| {
            let tibia_link = if femur_link == Link::StanceFemur {
                Link::StanceTibia
            } else {
                Link::SwingTibia
            };
            let femur = body(&mut world, femur_link);
            let tibia = body(&mut world, tibia_link);
            let ball = foot_ball(&mut world, tibia, Vector::new(lt, 0.0), MU);
            (Leg { femur, tibia }, ball)
        });
        let balls = legs.each_ref().map(|(_, b)| *b);
        let legs = legs.map(|(l, _)| l);
        let joint = |a1: f64| {
            RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(a1, 0.0))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false)
        };
        let mut any_joint = None;
        for leg in &legs {
            let hip = world
                .insert_multibody_joint(torso, leg.femur, joint(-torso_com))
                .expect("a tree joint");
            world
                .insert_multibody_joint(leg.femur, leg.tibia, joint(lf))
                .expect("a tree joint");
            any_joint = Some(hip);
        }
        let mut twin = FloatingTwin {
            world,
            torso,
            legs,
            balls,
            ground,
            any_joint: any_joint.expect("two legs"),
            stance: 0,
            params,
            t: 0.0,
            last_landing: 0.0,
        };
        {
            let (mb, _) = twin
                .world
                .multibody_joints
                .get_mut(twin.any_joint)
                .expect("the walker's multibody");
            mb.forward_kinematics(&twin.world.bodies, true);
            assert_eq!(mb.ndofs(), 7, "a free root and four revolute joints");
            let f = &params.friction;
            mb.damping_mut()
                .copy_from_slice(&[0.0, 0.0, 0.0, f.hip, f.knee, f.hip, f.knee]);
        }
        twin.set_state(model, foot_x, x);
        twin
    }

    /// Puts the twin at `x` with the stance foot (the current stance leg) at `(foot_x, 0)`.
    pub fn set_state(&mut self, model: &Model, foot_x: f64, x: &State) {
        let pose = Pose::new(&x.q);
        let hip = pose.position(&model.geometry.hip);
        let hip_v = pose.jacobian(&model.geometry.hip) * x.dq;
        let (th, w) = body::absolute_state(x);
        let s = self.stance;
        let (femur, tibia) = (Link::StanceFemur as usize, Link::StanceTibia as usize);
        let (sfemur, stibia) = (Link::SwingFemur as usize, Link::SwingTibia as usize);
        let torso = Link::Torso as usize;
        let leg_angles = |a: &[f64; 5], leg: usize| {
            if leg == s {
                (a[femur] - a[torso], a[tibia] - a[femur])
            } else {
                (a[sfemur] - a[torso], a[stibia] - a[sfemur])
            }
        };
        let (h0, k0) = leg_angles(&th, 0);
        let (h1, k1) = leg_angles(&th, 1);
        let (wh0, wk0) = leg_angles(&w, 0);
        let (wh1, wk1) = leg_angles(&w, 1);
        // The root's coordinates are the torso's centre of mass and its velocity.
        let r = self.params.torso.com * Vec2::new(th[torso].cos(), th[torso].sin());
        let com = hip + r;
        let com_v = hip_v + w[torso] * Vec2::new(-r.y, r.x);
        let target = [com.x + foot_x, com.y, th[torso], h0, k0, h1, k1];
        let rates = [com_v.x, com_v.y, w[torso], wh0, wk0, wh1, wk1];
        body::place(&mut self.world, self.any_joint, &target, &rates);
    }

    /// The state in our coordinates (stance leg = [`FloatingTwin::stance`]).
    pub fn state(&self) -> State {
        let (r, v) = body::read::<7>(&self.world, self.any_joint);
        let absolute = |c: &[f64; 7]| {
            let torso = c[2];
            let femur = [torso + c[3], torso + c[5]];
            let tibia = [femur[0] + c[4], femur[1] + c[6]];
            let (s, o) = (self.stance, 1 - self.stance);
            [femur[s], femur[o], tibia[s], tibia[o], torso]
        };
        body::state_from_absolute(&absolute(&r), &absolute(&v))
    }

    /// World positions of the two feet (the tibias' ends), indexed by physical leg.
    pub fn feet(&self) -> [Vec2; 2] {
        let lt = self.params.tibia.length;
        self.legs.each_ref().map(|leg| {
            let b = &self.world.bodies[leg.tibia];
            let p = b.position().transform_point(Vector::new(lt, 0.0));
            Vec2::new(p.x, p.y)
        })
    }

    /// World position of the hip.
    pub fn hip(&self) -> Vec2 {
        let b = &self.world.bodies[self.torso];
        let p = b
            .position()
            .transform_point(Vector::new(-self.params.torso.com, 0.0));
        Vec2::new(p.x, p.y)
    }

    /// One rapier step of `dt` with the joint torques `u` (labelled by the stance leg) and a
    /// force on the torso's centre of mass. When the swing foot touches the ground in front of
    /// the stance foot (at least 0.1 s after the last landing), the legs swap labels and the
    /// landing is returned.
    pub fn step(&mut self, u: &Torques, torso_force: Vec2) -> Option<Landing> {
        let pre = self.state();
        self.advance(u, torso_force);
        self.t += self.world.integration_parameters.dt;
        let feet = self.feet();
        let (s, o) = (self.stance, 1 - self.stance);
        let touched = feet[o].y <= 1e-6 && feet[o].x > feet[s].x;
        (touched && self.t - self.last_landing > 0.1).then(|| {
            self.stance = o;
            self.last_landing = self.t;
            Landing {
                pre,
                step_length: feet[o].x - feet[s].x,
            }
        })
    }

    /// The ground's normal impulse on a physical leg's foot ball over the last step (N s).
    pub fn normal_impulse(&self, leg: usize) -> f64 {
        self.world
            .narrow_phase
            .contact_pair(self.balls[leg], self.ground)
            .map_or(0.0, |p| p.total_impulse().y.abs())
    }

    /// World position and velocity of the stance label's leg end and of the walker's centre
    /// of mass, `(foot, foot velocity, com, com velocity)`, from the multibody's coordinates
    /// (the root's are the torso's centre of mass) and the model's geometry: valid in the air
    /// too, and before rapier's first step has computed the bodies' mass properties.
    pub fn motion(&self, model: &Model) -> (Vec2, Vec2, Vec2, Vec2) {
        let (r, v) = body::read::<7>(&self.world, self.any_joint);
        let x = self.state();
        let pose = Pose::new(&x.q);
        let e = Vec2::new(r[2].cos(), r[2].sin());
        let arm = self.params.torso.com * e;
        let hip = Vec2::new(r[0], r[1]) - arm;
        let hip_v = Vec2::new(v[0], v[1]) - v[2] * Vec2::new(-arm.y, arm.x);
        let foot = hip - pose.position(&model.geometry.hip);
        let foot_v = hip_v - pose.jacobian(&model.geometry.hip) * x.dq;
        let mu = model.first_moments() / model.total_mass();
        (
            foot,
            foot_v,
            foot + pose.position(&mu),
            foot_v + pose.jacobian(&mu) * x.dq,
        )
    }

    /// One rapier step of `dt` with the joint torques `u` (labelled by the stance leg) and a
    /// force on the torso's centre of mass, without the walking step's landing logic (the
    /// clock is the caller's).
    pub fn advance(&mut self, u: &Torques, torso_force: Vec2) {
        let (s, o) = (self.stance, 1 - self.stance);
        let mut order = [self.torso; 5];
        order[Link::StanceFemur as usize] = self.legs[s].femur;
        order[Link::SwingFemur as usize] = self.legs[o].femur;
        order[Link::StanceTibia as usize] = self.legs[s].tibia;
        order[Link::SwingTibia as usize] = self.legs[o].tibia;
        apply_joint_torques(&mut self.world.bodies, &order, u);
        let torso = &mut self.world.bodies[self.torso];
        torso.reset_forces(true);
        torso.add_force(Vector::new(torso_force.x, torso_force.y), true);
        self.world.step();
    }
}

impl FloatingTwin {
    /// A fall: the hip below 0.5 m (or not finite), or no landing for 2 s.
    pub fn fallen(&self) -> Option<String> {
        let hip = self.hip();
        if !(hip.y.is_finite() && hip.y > 0.5) {
            Some(format!("hip low at t = {:.3} s", self.t))
        } else if self.t - self.last_landing > 2.0 {
            Some(format!("no landing by t = {:.3} s", self.t))
        } else {
            None
        }
    }
}

/// A closed-loop run of the floating twin under computed torque + PD (1 kHz, zero-order hold,
/// `dt` rapier steps), with what it measured at each landing.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    pub steps: usize,
    pub fell: Option<String>,
    /// Per landing: max |q'+ (rapier) − q'+ (analytic impact map of the twin's x-)|, rad/s.
    pub impact_rate_error: Vec<f64>,
    /// Largest horizontal travel of a stance foot during its stance, m.
    pub max_slip: f64,
    /// Deepest a foot went below the ground, m.
    pub max_penetration: f64,
    pub step_lengths: Vec<f64>,
}

impl ClosedLoop {
    /// Walks the thesis gait from its x+ for `steps` steps.
    pub fn run(model: &Model, steps: usize, dt: f64) -> ClosedLoop {
        let gait = Gait::thesis();
        let mut controller =
            ComputedTorque::new(model.clone(), gait.clone(), Gains::thesis(), None);
        let post = model.impact(&gait.x_minus).post;
        let mut twin = FloatingTwin::new(model, 0.0, &post, dt);
        let substeps = (1e-3 / dt).round().max(1.0) as usize;
        let mut out = ClosedLoop {
            steps: 0,
            fell: None,
            impact_rate_error: Vec::new(),
            max_slip: 0.0,
            max_penetration: 0.0,
            step_lengths: Vec::new(),
        };
        let mut stance_range = (twin.feet()[0].x, twin.feet()[0].x);
        let mut pending: Option<(State, usize)> = None;
        while out.steps < steps {
            let x = twin.state();
            if let Some((pre, ticks)) = pending.take() {
                if ticks == 0 {
                    // Two ticks after touchdown the contact solver has resolved the landing.
                    let analytic = model.impact(&pre).post;
                    out.impact_rate_error.push((x.dq - analytic.dq).amax());
                } else {
                    pending = Some((pre, ticks - 1));
                }
            }
            let u = controller.control(twin.t, &x);
            for _ in 0..substeps {
                let landing = twin.step(&u, Vec2::zeros());
                let feet = twin.feet();
                for f in feet {
                    out.max_penetration = out.max_penetration.max(-f.y);
                }
                if let Some(l) = landing {
                    out.max_slip = out.max_slip.max(stance_range.1 - stance_range.0);
                    out.step_lengths.push(l.step_length);
                    out.steps += 1;
                    pending = Some((l.pre, 1));
                    let x = feet[twin.stance].x;
                    stance_range = (x, x);
                    controller.on_impact(twin.t, &twin.state());
                    break;
                }
                let x = feet[twin.stance].x;
                stance_range = (stance_range.0.min(x), stance_range.1.max(x));
            }
            if let Some(why) = twin.fallen() {
                out.fell = Some(why);
                break;
            }
        }
        out
    }

    /// The closed-loop metrics with their tolerances.
    pub fn metrics(&self) -> Vec<Metric> {
        let worst_impact = self.impact_rate_error.iter().copied().fold(0.0, f64::max);
        vec![
            Metric {
                name: "closed loop with contacts: ctpd steps walked by the floating twin".into(),
                value: 5.0 - self.steps as f64,
                tolerance: 0.0,
                unit: "steps short of 5",
                why: format!(
                    "every step walked (mean length {:.4} m); {}",
                    self.step_lengths.iter().sum::<f64>() / self.step_lengths.len().max(1) as f64,
                    self.fell.as_deref().unwrap_or("no fall")
                ),
            },
            Metric {
                name: "closed loop: post-impact rates, rapier contact vs analytic impact map".into(),
                value: worst_impact,
                tolerance: 0.2,
                unit: "rad/s",
                why: "rapier resolves the landing over a few steps with soft contact and \
                      velocity-level friction, and the old stance foot leaves the ground on its own \
                      rather than at the instant: a fraction of the 1–3 rad/s jump"
                    .into(),
            },
            Metric {
                name: "closed loop: stance-foot slip".into(),
                value: self.max_slip,
                tolerance: 5e-3,
                unit: "m",
                why: "friction 0.6 holds the foot up to the solver's velocity-level tolerance".into(),
            },
            Metric {
                name: "closed loop: deepest foot penetration".into(),
                value: self.max_penetration,
                tolerance: 1e-3,
                unit: "m",
                why: "rapier allows a small contact skin and penetration at landing".into(),
            },
        ]
    }
}

/// Drives a controller on the floating twin one 1 kHz tick at a time (the window's ghost).
pub struct Ghost {
    /// Simulated time at which the ghost started (its twin's clock starts at zero).
    pub start: f64,
    pub twin: FloatingTwin,
    pub controller: Box<dyn Controller + Send + Sync>,
    pub steps: usize,
    /// Why the ghost fell, once it has.
    pub fell: Option<String>,
}

impl Ghost {
    /// Rapier steps of 0.2 ms, five per control tick.
    pub const DT: f64 = 2e-4;

    /// The twin of `model` at state `x` at time `start`, its stance foot at world
    /// `(foot_x, 0)`.
    pub fn new(
        model: &Model,
        controller: Box<dyn Controller + Send + Sync>,
        x: &State,
        foot_x: f64,
        start: f64,
    ) -> Ghost {
        Ghost {
            start,
            twin: FloatingTwin::new(model, foot_x, x, Ghost::DT),
            controller,
            steps: 0,
            fell: None,
        }
    }

    /// The ghost's simulated time.
    pub fn time(&self) -> f64 {
        self.start + self.twin.t
    }

    /// World position of the twin's stance foot.
    pub fn stance_foot(&self) -> Vec2 {
        self.twin.feet()[self.twin.stance]
    }

    /// One control tick with an extra force on the torso (zero-order hold, like the plant's).
    pub fn tick(&mut self, torso_force: Vec2) {
        if self.fell.is_some() {
            return;
        }
        let x = self.twin.state();
        let u = self.controller.control(self.twin.t, &x);
        let u = Torques::from_fn(|i, _| if u[i].is_finite() { u[i] } else { 0.0 });
        for _ in 0..(1e-3 / Ghost::DT).round() as usize {
            if self.twin.step(&u, torso_force).is_some() {
                self.steps += 1;
                let post = self.twin.state();
                self.controller.on_impact(self.twin.t, &post);
            }
        }
        self.fell = self.twin.fallen();
    }
}
