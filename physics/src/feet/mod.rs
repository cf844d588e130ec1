//! Walking with feet and actuated ankles (book ch. 10): a stance foot that is flat on the
//! ground (the fully actuated phase), then rolls about its toe (the underactuated phase),
//! and a swing foot that lands flat, heel and toe together (the impact).
//!
//! [`Feet`] is the model of a seven-link robot file with a heel and a toe on each foot
//! (`feet7`; `rabbit-feet` of §11.4 is to come): the stance dynamics of [`Tree`] pinned at the stance toe and
//! measured as book §10.2.2 measures them, the last coordinate `q_N` the angle of the
//! stance sole to the ground (`π` while the foot is flat, Remark 10.1). From it:
//! - [`Feet::flat`]: the fully actuated phase (10.3)–(10.4), the sole held flat, with the
//!   ground's moment that holds it, hence the centre of pressure;
//! - [`Feet::roll`]: the underactuated phase (10.1)–(10.2), a pivot at the toe;
//! - in both, the foot-rotation indicator (10.24) and the ground's force;
//! - [`Feet::impact`]: the flat-foot impact (10.5)–(10.7) and the relabelling;
//!
//! and [`hybrid`] runs them as the hybrid system (10.9).
//!
//! The coordinates are the joints' angles, the legs' pairs first, stance leg then swing leg
//! (`hip-1, hip-2, knee-1, knee-2, ankle-1, ankle-2` with leg 1 standing), and last `q_N`;
//! a joint's angle is its child's absolute angle less its parent's (the foot's less the
//! tibia's at an ankle: the book's `q_{N−1}` is the opposite, the tibia's less the foot's).
//! The stance toe is the origin, walking is toward `+x`.

pub mod hybrid;
pub mod impact;

use crate::disturbance::External;
use crate::robot::Robot;
use crate::robot::tree::Tree;
use crate::state::Vec2;
use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::PI;

/// The number of links (and coordinates) of a walker with feet: torso, two femurs, two
/// tibias, two feet, as book Fig. 10.3.
pub const DOF: usize = 7;
/// The actuated joints (all of them, HR4.F).
pub const INPUTS: usize = DOF - 1;
/// The index of `q_N`, the stance sole's angle.
pub const SOLE: usize = DOF - 1;
/// The index of the stance ankle's angle (and torque).
pub const STANCE_ANKLE: usize = 4;

/// The stance foot's phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Flat on the ground: fully actuated (book §10.2.4).
    Flat,
    /// Rolling about the toe: underactuated (book §10.2.3).
    Roll,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Flat => "flat",
            Phase::Roll => "roll",
        }
    }
}

/// One foot: its link, its toe and heel, and where they are on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Foot {
    pub link: usize,
    pub toe: String,
    pub heel: String,
    /// The toe's weight on the foot's link (`along + i across` its axis from the ankle).
    toe_at: Complex<f64>,
}

/// A seven-link walker with feet, ready to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Feet {
    pub name: String,
    /// Pinned at the stance (leg 1's) toe, the last coordinate `q_N`.
    pub tree: Tree,
    /// Leg 1's foot, then leg 2's.
    pub feet: [Foot; 2],
    /// The sole's length, toe to heel (m).
    pub sole: f64,
    /// The stance ankle in the flat pose, from the toe (m): `(p_a^h, p_a^v)` of Fig. 10.5.
    pub ankle: Vec2,
    /// `q_N − θ_foot`: the sole's angle (toe to heel) less the foot link's axis angle.
    shift: f64,
    /// The foot's mass (for (10.24)).
    foot_mass: f64,
    /// Where each coordinate goes when the legs swap (the pairs' two members exchange).
    swap: [usize; DOF],
}

/// What the stance dynamics give at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// `q''` (with `q_N'' = 0` while flat).
    pub ddq: DVector<f64>,
    /// The ground's force on the stance foot (N): `m (p''_cm + g e_y)` less the pushes.
    pub force: Vec2,
    /// The centre of pressure's `x` from the stance toe (m): the ground's moment about the
    /// toe over the normal force while flat (between `−sole` and 0 for the foot to stay
    /// flat, (10.114)), the toe (0) while rolling.
    pub cop: f64,
    /// The foot-rotation indicator's `x` from the toe, (10.24) (m).
    pub fri: f64,
}

impl Feet {
    /// The model of `robot`, which must have seven links, every joint actuated, and two
    /// contact pairs on the feet (a toe ahead of a heel on each).
    pub fn new(robot: &Robot) -> Result<Feet, String> {
        let f = &robot.file;
        let name = &f.name;
        if f.links.len() != DOF {
            return Err(format!(
                "robot `{name}` has {} links; walking with feet needs {DOF} (torso, femurs, \
                 tibias, feet: book Fig. 10.3)",
                f.links.len()
            ));
        }
        if let Some(j) = f.joints.iter().find(|j| !j.actuated) {
            return Err(format!(
                "robot `{name}`: joint `{}` is not actuated; walking with feet needs every \
                 joint actuated (book HR4.F)",
                j.name
            ));
        }
        if f.legs.contacts.len() != 2 {
            return Err(format!(
                "robot `{name}` has {} contact pairs; walking with feet needs two (toe and heel)",
                f.legs.contacts.len()
            ));
        }
        let contact = |n: &str| f.contacts.iter().find(|c| c.name == n).expect("checked");
        let link = |n: &str| f.links.iter().position(|l| l.name == n).expect("checked");
        let foot = |leg: usize| -> Result<Foot, String> {
            let (a, b) = (
                contact(&f.legs.contacts[0][leg]),
                contact(&f.legs.contacts[1][leg]),
            );
            if a.link != b.link {
                return Err(format!(
                    "robot `{name}`: contacts `{}` and `{}` are on different links; a foot has \
                     its heel and toe on one",
                    a.name, b.name
                ));
            }
            let (toe, heel) = if a.at[0] >= b.at[0] { (a, b) } else { (b, a) };
            if (toe.at[0] - heel.at[0]).hypot(toe.at[1] - heel.at[1]) < 1e-3 {
                return Err(format!(
                    "robot `{name}`: the foot `{}` is shorter than 1 mm",
                    a.link
                ));
            }
            if toe.at[0] == heel.at[0] {
                return Err(format!(
                    "robot `{name}`: on the foot `{}` the toe is the contact farther along the \
                     link's axis, and `{}` and `{}` are equally far",
                    a.link, a.name, b.name
                ));
            }
            Ok(Foot {
                link: link(&a.link),
                toe: toe.name.clone(),
                heel: heel.name.clone(),
                toe_at: Complex::new(toe.at[0], toe.at[1]),
            })
        };
        let feet = [foot(0)?, foot(1)?];
        // The coordinates' roles (STANCE_ANKLE, the knee of the phase variable) need the
        // pairs listed hip, knee, ankle down each leg.
        let chain = f.legs.joints.iter().map(|p| &p[0]).collect::<Vec<_>>();
        let child = |j: &str| {
            f.joints
                .iter()
                .find(|x| x.name == j)
                .map(|x| x.child.clone())
        };
        let down = chain.len() == 3
            && child(chain[2]).as_deref() == Some(f.links[feet[0].link].name.as_str())
            && f.joints
                .iter()
                .find(|x| &x.name == chain[2])
                .map(|x| &x.parent)
                == child(chain[1]).as_ref()
            && f.joints
                .iter()
                .find(|x| &x.name == chain[1])
                .map(|x| &x.parent)
                == child(chain[0]).as_ref();
        if !down {
            return Err(format!(
                "robot `{name}`: `legs.joints` must list the hip, knee and ankle pairs in that \
                 order, down the leg (walking with feet)"
            ));
        }
        let (toe, heel) = (contact(&feet[0].toe), contact(&feet[0].heel));
        let (dx, dy) = (toe.at[0] - heel.at[0], toe.at[1] - heel.at[1]);
        // q_N is the angle of the vector from the toe to the heel: the foot's axis angle
        // plus the sole's angle on the link (atan2(dy, dx)) plus π.
        let shift = PI + dy.atan2(dx);
        let tree = Tree::new(robot, &feet[0].toe)?.measured_from(&toe.link, shift)?;
        if tree.dof() != DOF {
            return Err(format!("robot `{name}` does not make {DOF} coordinates"));
        }
        let mut swap = [0; DOF];
        for (i, s) in swap.iter_mut().enumerate() {
            *s = if i < 2 * f.legs.joints.len() {
                i ^ 1
            } else {
                i
            };
        }
        let foot_mass = f.links[feet[0].link].mass;
        let mut model = Feet {
            name: name.clone(),
            tree,
            sole: dx.hypot(dy),
            ankle: Vec2::zeros(),
            shift,
            foot_mass,
            swap,
            feet,
        };
        let flat = model.flat_pose();
        model.ankle = model.ankle_of(0, &flat);
        Ok(model)
    }

    /// Loads a robot file (or name) and builds its model.
    pub fn load(name_or_path: &str) -> Result<Feet, String> {
        let path = crate::robot::resolve(name_or_path)?;
        let robot = Robot::load(&path).map_err(|e| e.to_string())?;
        Feet::new(&robot)
    }

    /// A pose with every joint straight and the stance sole flat (for the ankle's place).
    fn flat_pose(&self) -> DVector<f64> {
        let mut q = DVector::zeros(DOF);
        q[SOLE] = PI;
        q
    }

    /// A link's absolute angle at `q`.
    pub fn link_angle(&self, link: usize, q: &DVector<f64>) -> f64 {
        self.tree.link_angles(q)[link]
    }

    /// The sole angle of leg `leg`'s foot (0 stance, 1 swing), measured as `q_N`: `π` when
    /// flat.
    pub fn sole_angle(&self, leg: usize, q: &DVector<f64>) -> f64 {
        self.link_angle(self.feet[leg].link, q) + self.shift
    }

    /// Leg `leg`'s toe and heel.
    pub fn toe_heel(&self, leg: usize, q: &DVector<f64>) -> (Vec2, Vec2) {
        let foot = &self.feet[leg];
        (
            self.tree.contact(&foot.toe, q).expect("checked"),
            self.tree.contact(&foot.heel, q).expect("checked"),
        )
    }

    /// Leg `leg`'s ankle: its toe less the toe's place on the foot.
    pub fn ankle_of(&self, leg: usize, q: &DVector<f64>) -> Vec2 {
        let (toe, _) = self.toe_heel(leg, q);
        let w = self.feet[leg].toe_at
            * Complex::from_polar(1.0, self.link_angle(self.feet[leg].link, q));
        toe - Vec2::new(w.re, w.im)
    }

    /// The swing ankle's Jacobian (2 x 7).
    pub fn swing_ankle_jacobian(&self, q: &DVector<f64>) -> DMatrix<f64> {
        let foot = &self.feet[1];
        let w = foot.toe_at * Complex::from_polar(1.0, self.link_angle(foot.link, q));
        let a = self.tree.angle_map.row(foot.link);
        let mut j = self.tree.contact_jacobian(&foot.toe, q).expect("checked");
        // d(w e^{iθ})/dθ = i w e^{iθ} = (−Im, Re).
        for c in 0..DOF {
            j[(0, c)] += w.im * a[c];
            j[(1, c)] -= w.re * a[c];
        }
        j
    }

    /// The height of the swing sole's lowest point (the event of the impact: the heel, as
    /// the book's `H_u^a`, or the toe if it is lower).
    pub fn swing_height(&self, q: &DVector<f64>) -> f64 {
        let (toe, heel) = self.toe_heel(1, q);
        toe.y.min(heel.y)
    }

    /// The coordinates with the legs' roles exchanged (the relabelling `R` of (10.6)).
    pub fn swap_legs(&self, v: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(DOF, |i, _| v[self.swap[i]])
    }

    /// The generalised forces other than the inertial ones: `B u − C q' − G − F q' + Q`,
    /// `Q` the pushes' (`J_torso,cmᵀ F_torso + J_hipᵀ F_hip`).
    fn forces(
        &self,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        u: &DVector<f64>,
        external: &External,
    ) -> DVector<f64> {
        let t = &self.tree;
        let mut f = &t.input * u - t.coriolis(q, dq) - t.gravity(q) - t.friction.component_mul(dq);
        if !external.is_zero() {
            let torso = t.com_jacobian(t.root_link, q).transpose()
                * nalgebra::Vector2::new(external.torso.x, external.torso.y);
            let hip = t.root_point_jacobian(q).transpose()
                * nalgebra::Vector2::new(external.hip.x, external.hip.y);
            f += torso + hip;
        }
        f
    }

    /// The ground's force from the centre of mass's acceleration and the pushes, and (10.24).
    fn ground(
        &self,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        ddq: DVector<f64>,
        u: &DVector<f64>,
        external: &External,
        cop: Option<f64>,
    ) -> Motion {
        let t = &self.tree;
        let (m, g) = (t.mass(), t.gravity_acceleration());
        let a = t.centre_of_mass_acceleration(q, dq, &ddq);
        let push = external.total();
        let force = Vec2::new(m * a.x - push.x, m * (a.y + g) - push.y);
        let ankle = self.ankle_of(0, q);
        let foot_com = t.com(self.feet[0].link, q);
        // book (10.24), with the ground's force `F` for its `m p''_cm` (the same without
        // pushes): the moments about the ankle on the still foot balance. The book's u_A is
        // the ankle's torque on the tibia (its q_{N−1} is the tibia's angle less the foot's),
        // ours the torque on the foot.
        let u_a = -u[STANCE_ANKLE];
        let fri = ankle.x
            + (-ankle.y * force.x + self.foot_mass * g * (foot_com.x - ankle.x) + u_a) / force.y;
        Motion {
            ddq,
            force,
            cop: cop.unwrap_or(0.0),
            fri,
        }
    }

    /// The fully actuated phase, (10.3)–(10.4): the stance sole held flat (`q_N = π`,
    /// `q_N' = 0`), `q_a'' = D_a⁻¹ (B_a u − C_a q_a' − G_a)`, and the moment `λ` the ground
    /// must apply about the toe to hold it (the last row of (10.1) with `q_N'' = 0`), whence
    /// the centre of pressure `λ / F_N`. `None` if `D_a` is singular.
    pub fn flat(&self, q: &DVector<f64>, dq: &DVector<f64>, u: &DVector<f64>) -> Option<Motion> {
        self.motion(Phase::Flat, q, dq, u, &External::default())
    }

    /// The underactuated phase, (10.1)–(10.2): the toe a pivot, `q'' = D⁻¹ (B u − C q' − G)`.
    pub fn roll(&self, q: &DVector<f64>, dq: &DVector<f64>, u: &DVector<f64>) -> Option<Motion> {
        self.motion(Phase::Roll, q, dq, u, &External::default())
    }

    /// The phase's `q''` and the ground's moment about the toe (`λ`, zero while rolling),
    /// without the ground's force: what the integrator needs at each stage.
    pub fn accelerations(
        &self,
        phase: Phase,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        u: &DVector<f64>,
        external: &External,
    ) -> Option<(DVector<f64>, f64)> {
        let d = self.tree.mass_matrix(q);
        let rhs = self.forces(q, dq, u, external);
        match phase {
            Phase::Flat => {
                let n = INPUTS;
                let da = d.view((0, 0), (n, n)).clone_owned();
                let ddq_a = da.cholesky()?.solve(&rhs.rows(0, n).clone_owned());
                let lambda = (d.view((SOLE, 0), (1, n)) * &ddq_a)[0] - rhs[SOLE];
                let mut ddq = DVector::zeros(DOF);
                ddq.rows_mut(0, n).copy_from(&ddq_a);
                Some((ddq, lambda))
            }
            Phase::Roll => Some((d.cholesky()?.solve(&rhs), 0.0)),
        }
    }

    /// The phase's motion, with pushes on the torso's centre of mass and the hip.
    pub fn motion(
        &self,
        phase: Phase,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        u: &DVector<f64>,
        external: &External,
    ) -> Option<Motion> {
        let (ddq, lambda) = self.accelerations(phase, q, dq, u, external)?;
        let mut motion = self.ground(q, dq, ddq, u, external, Some(0.0));
        if phase == Phase::Flat {
            motion.cop = lambda / motion.force.y;
        }
        Some(motion)
    }
}

#[cfg(test)]
mod tests;
