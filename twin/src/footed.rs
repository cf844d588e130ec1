//! The twin of a walker with feet (book ch. 10), built from its robot file: every link a
//! rapier body with the file's mass, centre of mass and inertia, every joint a revolute
//! multibody joint with the file's viscous friction as its damping, the joint torques as equal
//! and opposite pairs on the two links of each joint ([`body::apply_pair_torques`]), and each
//! foot a rigid link with its heel and toe.
//!
//! - [`Pinned`]: a reduced-coordinate multibody rooted at the stance toe, welded to the ground
//!   there (the flat phase, book (10.3)) or hinged (the toe roll, (10.1)), for the
//!   accelerations state by state against [`Feet::accelerations`].
//! - [`Floating`]: a free torso root with a ball of [`FOOT_RADIUS`] at each heel and toe, on
//!   the ground collider of [`crate::floating`]: rapier's contact solver holds the stance foot
//!   flat on its two balls, lets it roll on its toe, and stops the landing foot. No impact map
//!   and no phase is imposed.
//!
//! Body frames as in [`crate::body`]: the origin at the link's proximal joint, the x-axis along
//! the link's axis, so a body's rotation is the link's absolute angle `θ` (for the free root,
//! the origin at its centre of mass: see `docs/twin.md`). The analytic coordinates follow from
//! the angles by [`walker_physics::robot::tree::Tree::link_angles`] inverted,
//! `q = A⁻¹ (θ − θ(0))`, with the legs' links exchanged while leg 2 stands (the relabelling of
//! book (10.6)).
//!
//! A massless link of the file (rabbit-feet's feet, 0 kg and 1e-6 kg m²) gets [`MIN_MASS`]:
//! rapier stores a body's inverse mass, and an inverse of 0 is what it uses for an infinite
//! mass. The Python suite gives MuJoCo the same 1e-12 kg.

use crate::body;
use crate::floating::{FOOT_RADIUS, foot_ball, ground};
use nalgebra::{DMatrix, DVector};
use rapier2d_f64::prelude::*;
use walker_control::feet::FeetGait;
use walker_control::feet::controller::FeetHzd;
use walker_physics::Vec2;
use walker_physics::feet::hybrid::{FootConfig, FootController, FootState};
use walker_physics::feet::{DOF, Feet, Phase};
use walker_physics::robot::Robot;

/// The mass (kg) rapier gets for a link the file makes massless.
pub const MIN_MASS: f64 = 1e-12;

/// A link's mass properties about its proximal joint, along its axis.
#[derive(Debug, Clone, Copy)]
struct Part {
    mass: f64,
    com: f64,
    inertia: f64,
}

/// A joint of the file: its parent and child links, where on the parent, its friction.
#[derive(Debug, Clone, Copy)]
struct Hinge {
    parent: usize,
    child: usize,
    at: f64,
    friction: f64,
}

/// A walker with feet as rapier builds it: the links, joints and contacts of its robot file,
/// and the maps between rapier's bodies and the analytic model's coordinates.
#[derive(Debug, Clone)]
pub struct Skeleton {
    /// The analytic model of the same file.
    pub model: Feet,
    parts: Vec<Part>,
    hinges: Vec<Hinge>,
    /// Each contact's link and place on it (`[along, across]`).
    points: Vec<(usize, [f64; 2])>,
    /// While leg 2 stands: the file's link (joint) that plays each one's role.
    link_swap: Vec<usize>,
    joint_swap: Vec<usize>,
    /// `A⁻¹` and `θ(0)`: `q = A⁻¹ (θ − θ(0))`.
    angle_inverse: DMatrix<f64>,
    angle_offset: DVector<f64>,
    /// The file joint of each torque (the columns of the model's `B`), leg 1 standing.
    inputs: Vec<usize>,
    /// Each leg's toe and heel (indices of `points`), leg 1 first.
    pub toe: [usize; 2],
    pub heel: [usize; 2],
    root: usize,
    gravity: f64,
}

impl Skeleton {
    /// The skeleton of a walker with feet ([`Feet::new`]'s robots).
    pub fn new(robot: &Robot) -> Result<Skeleton, String> {
        let model = Feet::new(robot)?;
        let f = &robot.file;
        let link = |n: &str| f.links.iter().position(|l| l.name == n).expect("checked");
        let joint = |n: &str| f.joints.iter().position(|j| j.name == n).expect("checked");
        let contact = |n: &str| {
            f.contacts
                .iter()
                .position(|c| c.name == n)
                .expect("checked")
        };
        let parts = f
            .links
            .iter()
            .map(|l| Part {
                mass: l.mass,
                com: l.com,
                inertia: l.inertia,
            })
            .collect();
        let hinges = f
            .joints
            .iter()
            .map(|j| Hinge {
                parent: link(&j.parent),
                child: link(&j.child),
                at: j.at,
                friction: j.friction,
            })
            .collect::<Vec<_>>();
        let points = f.contacts.iter().map(|c| (link(&c.link), c.at)).collect();
        let mut link_swap: Vec<usize> = (0..f.links.len()).collect();
        let mut joint_swap: Vec<usize> = (0..f.joints.len()).collect();
        for [a, b] in &f.legs.joints {
            let (a, b) = (joint(a), joint(b));
            joint_swap.swap(a, b);
            let (la, lb) = (hinges[a].child, hinges[b].child);
            link_swap.swap(la, lb);
        }
        let tree = &model.tree;
        let inputs = (0..tree.input.ncols())
            .map(|k| {
                let c = (0..tree.dof())
                    .find(|&c| tree.input[(c, k)] == 1.0)
                    .expect("each input drives a coordinate");
                joint(&tree.coordinates[c])
            })
            .collect();
        let angle_offset = tree.link_angles(&DVector::zeros(DOF));
        let angle_inverse = tree
            .angle_map
            .clone()
            .try_inverse()
            .ok_or_else(|| format!("robot `{}`: its link angles do not fix q", f.name))?;
        let toe = [contact(&model.feet[0].toe), contact(&model.feet[1].toe)];
        let heel = [contact(&model.feet[0].heel), contact(&model.feet[1].heel)];
        Ok(Skeleton {
            parts,
            hinges,
            points,
            link_swap,
            joint_swap,
            angle_inverse,
            angle_offset,
            inputs,
            toe,
            heel,
            root: tree.root_link,
            gravity: f.gravity,
            model,
        })
    }

    /// The file's link playing link `l`'s role while leg `stance` (0 or 1) stands.
    fn physical(&self, stance: usize, l: usize) -> usize {
        if stance == 0 { l } else { self.link_swap[l] }
    }

    /// The analytic state (leg `stance` standing) from the links' absolute angles and rates.
    pub fn state_of(&self, stance: usize, th: &[f64], w: &[f64]) -> (DVector<f64>, DVector<f64>) {
        let n = self.parts.len();
        let th = DVector::from_fn(n, |l, _| {
            th[self.physical(stance, l)] - self.angle_offset[l]
        });
        let w = DVector::from_fn(n, |l, _| w[self.physical(stance, l)]);
        (&self.angle_inverse * th, &self.angle_inverse * w)
    }

    /// The links' absolute angles and rates (file order) of the analytic state, leg `stance`
    /// standing: the inverse of [`Skeleton::state_of`].
    pub fn angles_of(
        &self,
        stance: usize,
        q: &DVector<f64>,
        dq: &DVector<f64>,
    ) -> (Vec<f64>, Vec<f64>) {
        let t = &self.model.tree;
        let (th_l, w_l) = (t.link_angles(q), &t.angle_map * dq);
        let n = self.parts.len();
        let (mut th, mut w) = (vec![0.0; n], vec![0.0; n]);
        for l in 0..n {
            th[self.physical(stance, l)] = th_l[l];
            w[self.physical(stance, l)] = w_l[l];
        }
        (th, w)
    }

    /// The model's torques `u` (leg `stance` standing) on `bodies` (one per link, file order).
    fn apply(&self, set: &mut RigidBodySet, bodies: &[RigidBodyHandle], stance: usize, u: &[f64]) {
        let pairs = self.inputs.iter().zip(u).map(|(&j, &u)| {
            let j = if stance == 0 { j } else { self.joint_swap[j] };
            (self.hinges[j].child, self.hinges[j].parent, u)
        });
        body::apply_pair_torques(set, bodies, pairs);
    }

    /// A world with this robot's gravity, stepping by `dt`.
    fn world(&self, dt: f64) -> PhysicsWorld {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -self.gravity);
        world.integration_parameters.dt = dt;
        world
    }

    /// The links as rapier bodies joined into one multibody grown from `root_link`.
    fn build(&self, world: &mut PhysicsWorld, root_link: usize, root: Root) -> Assembly {
        let n = self.parts.len();
        let free = matches!(root, Root::Free);
        let origin: Vec<f64> = (0..n)
            .map(|l| {
                if free && l == root_link {
                    self.parts[l].com
                } else {
                    0.0
                }
            })
            .collect();
        let bodies: Vec<RigidBodyHandle> = (0..n)
            .map(|l| {
                let p = self.parts[l];
                world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .additional_mass_properties(MassProperties::new(
                            Vector::new(p.com - origin[l], 0.0),
                            p.mass.max(MIN_MASS),
                            p.inertia,
                        ))
                        .can_sleep(false),
                )
            })
            .collect();
        let local = |l: usize, at: [f64; 2]| Vector::new(at[0] - origin[l], at[1]);
        let mut handle = match root {
            Root::Free => None,
            Root::Welded { ground, at } => world.multibody_joints.insert(
                ground,
                bodies[root_link],
                FixedJointBuilder::new()
                    .local_anchor1(Vector::ZERO)
                    .local_anchor2(local(root_link, at))
                    .contacts_enabled(false),
                true,
            ),
            Root::Hinged { ground, at } => world.multibody_joints.insert(
                ground,
                bodies[root_link],
                RevoluteJointBuilder::new()
                    .local_anchor1(Vector::ZERO)
                    .local_anchor2(local(root_link, at))
                    .contacts_enabled(false),
                true,
            ),
        };
        let mut nodes = vec![Node {
            link: root_link,
            parent: None,
            dof: None,
            friction: 0.0,
        }];
        let mut seen = vec![false; n];
        seen[root_link] = true;
        let mut i = 0;
        while i < nodes.len() {
            let a = nodes[i].link;
            for h in &self.hinges {
                // Down the file's tree, or up it (from a foot to its tibia): either way the
                // multibody's coordinate is the new link's angle less this one's.
                let (b, at_a, at_b) = if h.parent == a {
                    (h.child, h.at, 0.0)
                } else if h.child == a {
                    (h.parent, 0.0, h.at)
                } else {
                    continue;
                };
                if seen[b] {
                    continue;
                }
                seen[b] = true;
                let joint = RevoluteJointBuilder::new()
                    .local_anchor1(local(a, [at_a, 0.0]))
                    .local_anchor2(local(b, [at_b, 0.0]))
                    .contacts_enabled(false);
                handle = world
                    .multibody_joints
                    .insert(bodies[a], bodies[b], joint, true)
                    .or(handle);
                nodes.push(Node {
                    link: b,
                    parent: Some(a),
                    dof: None,
                    friction: h.friction,
                });
            }
            i += 1;
        }
        let joint = handle.expect("a walker with feet has joints");
        let (mb, _) = world
            .multibody_joints
            .get_mut(joint)
            .expect("the walker's multibody");
        mb.forward_kinematics(&world.bodies, true);
        let mut damping = vec![0.0; mb.ndofs()];
        for link in mb.links() {
            let Some(node) = nodes
                .iter_mut()
                .find(|nd| bodies[nd.link] == link.rigid_body_handle())
            else {
                continue;
            };
            let id = link.assembly_id();
            node.dof = match link.joint().ndofs() {
                0 => None,
                1 => Some(id),
                // A free root: x, y, then its angle.
                _ => Some(id + 2),
            };
            if link.joint().ndofs() == 1 {
                damping[id] = node.friction;
            }
        }
        mb.damping_mut().copy_from_slice(&damping);
        let ndofs = mb.ndofs();
        Assembly {
            bodies,
            origin,
            nodes,
            joint,
            ndofs,
        }
    }
}

/// How the multibody's root link is held.
#[derive(Debug, Clone, Copy)]
enum Root {
    /// Free (x, y, angle): the floating twin's torso.
    Free,
    /// Welded at the point `at` of the root link to the fixed body `ground`.
    Welded {
        ground: RigidBodyHandle,
        at: [f64; 2],
    },
    /// Hinged there.
    Hinged {
        ground: RigidBodyHandle,
        at: [f64; 2],
    },
}

/// One link in the multibody's order: the link it hangs from there, its coordinate.
#[derive(Debug, Clone, Copy)]
struct Node {
    link: usize,
    parent: Option<usize>,
    dof: Option<usize>,
    friction: f64,
}

/// A multibody of the links.
#[derive(Debug, Clone)]
struct Assembly {
    /// One per link, file order.
    bodies: Vec<RigidBodyHandle>,
    /// Each body frame's origin from its link's proximal joint, along the axis (the free
    /// root's centre of mass; 0 otherwise).
    origin: Vec<f64>,
    nodes: Vec<Node>,
    joint: MultibodyJointHandle,
    ndofs: usize,
}

impl Assembly {
    /// The links' absolute angles (or rates) from the multibody's coordinates (or velocities),
    /// the root's held frame at angle `base`.
    fn angles(&self, c: &[f64], base: f64) -> Vec<f64> {
        let mut th = vec![0.0; self.bodies.len()];
        for node in &self.nodes {
            let from = node.parent.map_or(base, |p| th[p]);
            th[node.link] = from + node.dof.map_or(0.0, |d| c[d]);
        }
        th
    }

    /// The inverse of [`Assembly::angles`], a free root's x and y given.
    fn coordinates(&self, th: &[f64], base: f64, xy: [f64; 2]) -> Vec<f64> {
        let mut c = vec![0.0; self.ndofs];
        for node in &self.nodes {
            if let Some(d) = node.dof {
                c[d] = th[node.link] - node.parent.map_or(base, |p| th[p]);
            }
        }
        if self.ndofs > DOF {
            c[..2].copy_from_slice(&xy);
        }
        c
    }

    /// A point `[along, across]` of link `l` in the world.
    fn point(&self, world: &PhysicsWorld, l: usize, at: [f64; 2]) -> Vec2 {
        let p = world.bodies[self.bodies[l]]
            .position()
            .transform_point(Vector::new(at[0] - self.origin[l], at[1]));
        Vec2::new(p.x, p.y)
    }
}

/// The pinned twin of a walker with feet: the stance (leg 1's) foot welded to the ground at its
/// toe (the flat phase) or hinged there (the roll), the toe at the origin.
pub struct Pinned {
    pub world: PhysicsWorld,
    assembly: Assembly,
    /// The ground's rotation: the stance foot's angle as it was built.
    base: f64,
}

impl Pinned {
    /// The twin at `(q, q')` in `phase` (while flat, `q_N` is held where it is and `q_N'` is
    /// taken as 0), stepping by `dt`.
    pub fn new(
        sk: &Skeleton,
        phase: Phase,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        dt: f64,
    ) -> Pinned {
        let mut world = sk.world(dt);
        let (th, w) = sk.angles_of(0, q, dq);
        let foot = sk.model.feet[0].link;
        let at = sk.points[sk.toe[0]].1;
        let base = th[foot];
        let ground = world.insert_body(RigidBodyBuilder::fixed().rotation(base));
        let root = match phase {
            Phase::Flat => Root::Welded { ground, at },
            Phase::Roll => Root::Hinged { ground, at },
        };
        let assembly = sk.build(&mut world, foot, root);
        let c = assembly.coordinates(&th, base, [0.0; 2]);
        let v = assembly.coordinates(&w, 0.0, [0.0; 2]);
        body::place(&mut world, assembly.joint, &c, &v);
        Pinned {
            world,
            assembly,
            base,
        }
    }

    /// The analytic state read back from the multibody.
    pub fn state(&self, sk: &Skeleton) -> (DVector<f64>, DVector<f64>) {
        let (c, v) = body::read_all(&self.world, self.assembly.joint);
        let a = &self.assembly;
        sk.state_of(0, &a.angles(&c, self.base), &a.angles(&v, 0.0))
    }

    /// One rapier step with the model's torques `u` held.
    pub fn step(&mut self, sk: &Skeleton, u: &[f64]) {
        sk.apply(&mut self.world.bodies, &self.assembly.bodies, 0, u);
        self.world.step();
    }
}

/// The floating twin of a walker with feet on the ground.
pub struct Floating {
    pub world: PhysicsWorld,
    assembly: Assembly,
    ground: ColliderHandle,
    /// Each contact's ball, in the file's order.
    balls: Vec<ColliderHandle>,
    /// The physical leg (0: leg 1) standing.
    pub stance: usize,
    /// Simulated time (s).
    pub t: f64,
}

impl Floating {
    /// The twin at the analytic state `(q, q')`, leg 1 standing with its toe at the world's
    /// origin, ground friction `mu`, stepping by `dt`.
    pub fn new(sk: &Skeleton, q: &DVector<f64>, dq: &DVector<f64>, mu: f64, dt: f64) -> Floating {
        let mut world = sk.world(dt);
        let ground = ground(&mut world, mu);
        let assembly = sk.build(&mut world, sk.root, Root::Free);
        let balls = sk
            .points
            .iter()
            .map(|&(l, at)| {
                let centre = Vector::new(at[0] - assembly.origin[l], at[1]);
                foot_ball(&mut world, assembly.bodies[l], centre, mu)
            })
            .collect();
        let mut twin = Floating {
            world,
            assembly,
            ground,
            balls,
            stance: 0,
            t: 0.0,
        };
        let t = &sk.model.tree;
        let (th, w) = sk.angles_of(0, q, dq);
        let com = t.com(sk.root, q);
        let v = t.com_jacobian(sk.root, q) * dq;
        let a = &twin.assembly;
        let c = a.coordinates(&th, 0.0, [com.x, com.y]);
        let r = a.coordinates(&w, 0.0, [v[0], v[1]]);
        body::place(&mut twin.world, twin.assembly.joint, &c, &r);
        twin
    }

    /// The analytic state, the leg [`Floating::stance`] standing.
    pub fn state(&self, sk: &Skeleton) -> (DVector<f64>, DVector<f64>) {
        let (c, v) = body::read_all(&self.world, self.assembly.joint);
        let a = &self.assembly;
        sk.state_of(self.stance, &a.angles(&c, 0.0), &a.angles(&v, 0.0))
    }

    /// A contact point (index of the file) in the world.
    pub fn point(&self, sk: &Skeleton, contact: usize) -> Vec2 {
        let (l, at) = sk.points[contact];
        self.assembly.point(&self.world, l, at)
    }

    /// The world `x` of leg `leg`'s toe as a material point of the ground's frame: its ball's
    /// centre plus the radius times the foot's angle (a ball rolling without slipping keeps
    /// it; the model's toe is a point and does not roll).
    pub fn toe_material_x(&self, sk: &Skeleton, leg: usize) -> f64 {
        let foot = sk.model.feet[leg].link;
        let angle = self.world.bodies[self.assembly.bodies[foot]]
            .rotation()
            .angle();
        self.point(sk, sk.toe[leg]).x + FOOT_RADIUS * angle
    }

    /// The hip (the root's proximal joint) in the world.
    pub fn hip(&self) -> Vec2 {
        self.assembly.point(&self.world, self.root(), [0.0, 0.0])
    }

    fn root(&self) -> usize {
        self.assembly.nodes[0].link
    }

    /// The ground's normal impulse on a contact's ball over the last step (N s).
    pub fn normal_impulse(&self, contact: usize) -> f64 {
        self.world
            .narrow_phase
            .contact_pair(self.balls[contact], self.ground)
            .map_or(0.0, |p| p.total_impulse().y.abs())
    }

    /// One rapier step with the model's torques `u` (labelled by the stance leg).
    pub fn step(&mut self, sk: &Skeleton, u: &[f64]) {
        sk.apply(
            &mut self.world.bodies,
            &self.assembly.bodies,
            self.stance,
            u,
        );
        self.world.step();
        self.t += self.world.integration_parameters.dt;
    }

    /// Whether a ball touches the ground: its centre within 1 µm of the ground's top (rapier's
    /// contact skin lets a resting ball sit a little in or above it).
    pub fn touches(&self, sk: &Skeleton, contact: usize) -> bool {
        self.point(sk, contact).y <= 1e-6
    }
}

/// A landing of the floating twin: the swing foot's heel or toe reached the ground in front.
#[derive(Debug, Clone, PartialEq)]
pub struct FootLanding {
    pub t: f64,
    /// The new stance toe's `x` less the old one's (m).
    pub step_length: f64,
    /// The twin's state just before, in the old labels.
    pub pre: FootState,
    /// The old stance heel's height then (m): how far the foot had rolled on its toe.
    pub heel_height: f64,
}

/// A closed-loop run of the floating twin under a gait's controller ([`FeetHzd`], reading the
/// twin's own state at 1 kHz, torques held over each period), with what it measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FootedLoop {
    pub landings: Vec<FootLanding>,
    pub fell: Option<String>,
    /// Each step's flat phase (the controller's, until it begins its roll), s.
    pub flat_times: Vec<f64>,
    /// The stance heel's highest point while the controller's flat phase ran, once the
    /// landing had settled ([`SETTLE`]), m.
    pub max_heel_lift: f64,
    /// The largest horizontal travel of a stance toe within its stance, m.
    pub max_slip: f64,
    /// The deepest a heel or toe went into the ground, m.
    pub max_penetration: f64,
    /// The longest the old stance foot stayed on the ground after a landing (s).
    pub max_double_support: f64,
    /// Per flat period after [`SETTLE`] in single support: the centre of pressure (m from the stance toe) and the
    /// normal force (N) of rapier's contact impulses over the period, and the model's (10.3)
    /// at the twin's state and torques at its start.
    pub contact: Vec<ContactSample>,
    /// Per landing: max |q'+ (rapier) − q'+ (the impact map (10.7) of the twin's own x-)|,
    /// rad/s, at the start of the fourth period after the touchdown ([`IMPACT_TICKS`]).
    pub impact_rate_error: Vec<f64>,
    /// The largest jump of the rates the impact map gives, max |q'+ − R q'-| (rad/s).
    pub impact_jump: f64,
}

/// The post-impact rates are compared this many periods after the one of the touchdown
/// (3.5 ms on average): the flat landing on two balls rocks heel to toe for about 10 ms
/// before it settles, and the controller acts meanwhile.
pub const IMPACT_TICKS: usize = 3;

/// One flat period's ground force: rapier's against the model's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// The period's start (s) and the time since the step's (s).
    pub t: f64,
    pub since_landing: f64,
    pub cop: f64,
    pub model_cop: f64,
    pub normal: f64,
    pub model_normal: f64,
}

/// After a landing the contacts settle for this long (s) before the flat foot is judged.
pub const SETTLE: f64 = 0.03;

fn split(x: &FootState) -> (DVector<f64>, DVector<f64>) {
    (
        DVector::from_column_slice(&x.as_slice()[..DOF]),
        DVector::from_column_slice(&x.as_slice()[DOF..]),
    )
}

fn join(q: &DVector<f64>, dq: &DVector<f64>) -> FootState {
    FootState::from_iterator(q.iter().chain(dq.iter()).copied())
}

impl FootedLoop {
    /// Walks `steps` steps of `gait` on the floating twin from the post-impact state `x0`
    /// (leg 1 standing, flat), the control period and ground friction of `config`, rapier
    /// steps of `dt`. The controller begins its roll itself, at `θ_a = θ_{a,0}⁻`, checked
    /// every rapier step (the simulator locates that switch inside a period: so does this).
    /// Stops at a fall: the hip below `config.min_hip_height` or no landing within
    /// `config.max_step_time`.
    pub fn run(
        sk: &Skeleton,
        gait: &FeetGait,
        x0: &FootState,
        steps: usize,
        config: &FootConfig,
        dt: f64,
    ) -> FootedLoop {
        let model = &sk.model;
        let mut ctl = FeetHzd::new(model.clone(), gait.clone(), FeetHzd::OMEGA);
        let (q0, dq0) = split(x0);
        let mut twin = Floating::new(sk, &q0, &dq0, config.mu, dt);
        let substeps = (config.control_period / dt).round().max(1.0) as usize;
        let mut out = FootedLoop {
            landings: Vec::new(),
            fell: None,
            flat_times: Vec::new(),
            max_heel_lift: 0.0,
            max_slip: 0.0,
            max_penetration: 0.0,
            max_double_support: 0.0,
            contact: Vec::new(),
            impact_rate_error: Vec::new(),
            impact_jump: 0.0,
        };
        // The stance toe's material point: its ball's centre less the ball's rolling, so that a
        // toe rolling without slipping stays put.
        let toe_x = |twin: &Floating| twin.toe_material_x(sk, twin.stance);
        let mut footprint = twin.point(sk, sk.toe[0]).x;
        let mut stance_range = (toe_x(&twin), toe_x(&twin));
        let (mut step_start, mut roll_start) = (0.0, None);
        let mut pending: Option<(FootState, usize)> = None;
        let mut last_roll = false;
        while out.landings.len() < steps {
            let (q, dq) = twin.state(sk);
            let x = join(&q, &dq);
            if let Some((pre, ticks)) = pending.take() {
                if ticks == 0 {
                    let (qp, dqp) = split(&pre);
                    if let Some(i) = model.impact(&qp, &dqp) {
                        out.impact_rate_error.push((&dq - &i.dq).amax());
                        out.impact_jump =
                            out.impact_jump.max((&i.dq - model.swap_legs(&dqp)).amax());
                    }
                } else {
                    pending = Some((pre, ticks - 1));
                }
            }
            let command = ctl.control(twin.t, &x, Phase::Flat);
            if command.roll && !last_roll {
                roll_start = Some(twin.t);
            }
            last_roll = command.roll;
            let u: Vec<f64> = command.u.iter().copied().collect();
            let flat = !command.roll && twin.t - step_start > SETTLE;
            let predicted = flat
                .then(|| model.flat(&q, &dq, &DVector::from_column_slice(&u)))
                .flatten();
            let (s, o) = (twin.stance, 1 - twin.stance);
            let period_start = twin.t;
            let mut impulse = [0.0; 2];
            let mut swing_impulse = 0.0;
            let mut ran = 0;
            let mut landed = false;
            for _ in 0..substeps {
                let before = twin.state(sk);
                twin.step(sk, &u);
                ran += 1;
                impulse[0] += twin.normal_impulse(sk.toe[s]);
                impulse[1] += twin.normal_impulse(sk.heel[s]);
                swing_impulse += twin.normal_impulse(sk.toe[o]) + twin.normal_impulse(sk.heel[o]);
                for c in 0..sk.points.len() {
                    out.max_penetration = out.max_penetration.max(-twin.point(sk, c).y);
                }
                let toe = toe_x(&twin);
                stance_range = (stance_range.0.min(toe), stance_range.1.max(toe));
                if flat {
                    let heel = twin.point(sk, sk.heel[s]).y;
                    out.max_heel_lift = out.max_heel_lift.max(heel);
                }
                let down = twin.touches(sk, sk.toe[o]) || twin.touches(sk, sk.heel[o]);
                let ahead = twin.point(sk, sk.toe[o]).x > twin.point(sk, sk.toe[s]).x;
                if down && ahead && twin.t - step_start > 0.1 {
                    let pre = join(&before.0, &before.1);
                    let new = twin.point(sk, sk.toe[o]).x;
                    out.landings.push(FootLanding {
                        t: twin.t,
                        step_length: new - footprint,
                        pre,
                        heel_height: twin.point(sk, sk.heel[s]).y,
                    });
                    out.flat_times
                        .push(roll_start.unwrap_or(twin.t) - step_start);
                    out.max_slip = out.max_slip.max(stance_range.1 - stance_range.0);
                    footprint = new;
                    twin.stance = o;
                    let x = toe_x(&twin);
                    stance_range = (x, x);
                    let (qn, dqn) = twin.state(sk);
                    ctl.on_impact(twin.t, &join(&qn, &dqn));
                    (step_start, roll_start, last_roll) = (twin.t, None, false);
                    pending = Some((pre, IMPACT_TICKS));
                    landed = true;
                    break;
                }
                if !ctl.rolling() && {
                    let (qn, dqn) = twin.state(sk);
                    ctl.switching(&join(&qn, &dqn)) <= 0.0
                } {
                    break;
                }
            }
            // The old stance foot still on the ground after a landing: double support, which
            // the model does not have (its old stance foot lifts at the impact, HI4.F).
            if swing_impulse > 0.0 && !landed {
                let since = twin.t - step_start;
                out.max_double_support = out.max_double_support.max(since);
            }
            if let (Some(m), false, true, false) =
                (predicted, landed, ran == substeps, swing_impulse > 0.0)
            {
                let normal = (impulse[0] + impulse[1]) / (ran as f64 * dt);
                let (toe, heel) = (twin.point(sk, sk.toe[s]), twin.point(sk, sk.heel[s]));
                let cop = impulse[1] * (heel.x - toe.x) / (impulse[0] + impulse[1]);
                out.contact.push(ContactSample {
                    t: period_start,
                    since_landing: period_start - step_start,
                    cop,
                    model_cop: m.cop,
                    normal,
                    model_normal: m.force.y,
                });
            }
            let hip = twin.hip();
            if !(hip.y.is_finite() && hip.y > config.min_hip_height) {
                out.fell = Some(format!("hip low at t = {:.3} s", twin.t));
                break;
            }
            if twin.t - step_start > config.max_step_time {
                out.fell = Some(format!("no landing by t = {:.3} s", twin.t));
                break;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skeleton(name: &str) -> Skeleton {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../assets/robots/{name}.toml"));
        Skeleton::new(&Robot::load(&path).unwrap()).unwrap()
    }

    /// The maps between rapier's bodies and the model's coordinates: a state put into the
    /// pinned and the floating twin reads back the same, for either leg standing (the
    /// relabelling of (10.6)), and the twin's contacts are where the model puts them.
    #[test]
    fn states_round_trip_through_the_twins() {
        for name in ["feet7", "rabbit-feet"] {
            let sk = skeleton(name);
            let m = &sk.model;
            let mut q = DVector::from_fn(DOF, |i, _| 0.1 * i as f64 - 0.2);
            q[walker_physics::feet::SOLE] = std::f64::consts::PI - 0.1;
            let dq = DVector::from_fn(DOF, |i, _| 0.3 * i as f64 - 1.0);
            for stance in [0, 1] {
                let (th, w) = sk.angles_of(stance, &q, &dq);
                let (q2, dq2) = sk.state_of(stance, &th, &w);
                assert!((&q2 - &q).amax() < 1e-12 && (&dq2 - &dq).amax() < 1e-12);
            }
            let (qr, dqr) = Pinned::new(&sk, Phase::Roll, &q, &dq, 1e-4).state(&sk);
            assert!(
                (&qr - &q).amax() < 1e-12 && (&dqr - &dq).amax() < 1e-12,
                "{name}"
            );
            let twin = Floating::new(&sk, &q, &dq, 0.6, 1e-4);
            let (qf, dqf) = twin.state(&sk);
            assert!(
                (&qf - &q).amax() < 1e-12 && (&dqf - &dq).amax() < 1e-12,
                "{name}"
            );
            for leg in [0, 1] {
                let (toe, heel) = m.toe_heel(leg, &q);
                assert!((twin.point(&sk, sk.toe[leg]) - toe).amax() < 1e-12);
                assert!((twin.point(&sk, sk.heel[leg]) - heel).amax() < 1e-12);
            }
            let hip = m.tree.root_point(&q);
            assert!((twin.hip() - hip).amax() < 1e-12, "{name}");
        }
    }
}
