//! The stance dynamics of any robot file: one formulation for every planar tree of links,
//! pinned at a contact point (the stance foot, or toe).
//!
//! The absolute angle of each link is linear in the coordinates, `θ = A q + π/2`: the
//! coordinates are the joints' angles (the legs' pairs first, stance leg then swing leg,
//! then the other joints) and last the root's angle from the upward vertical, as thesis
//! (2.6) orders RABBIT's. In the complex plane (`x + i y`) every point of the robot is
//! `p = Σ_k w_k e^{i θ_k}`, with a complex weight `w_k` for each link on the way from the
//! pinned contact to the point (`along + i across` that link's axis). This is the
//! absolute-angle form of [`crate::dynamics`] with complex weights, so that points off a
//! link's axis (a heel below an ankle) are exact:
//! - the kinetic energy `K = ½ θ'ᵀ D_θ θ'` has `D_θ,jk = Re(M_jk e^{i(θ_j − θ_k)}) + δ_jk I_j`
//!   with the Hermitian mass-moment matrix `M_jk = Σ_b m_b w_bj conj(w_bk)` over the links'
//!   centres of mass (thesis (2.9) when every weight is real);
//! - the Christoffel terms (thesis (2.11)) reduce to `(C θ')_j = Σ_k S_jk θ'_k²` with
//!   `S_jk = Im(M_jk e^{i(θ_j − θ_k)})`;
//! - gravity (thesis (2.10)) is `G_θ,k = g Re(μ_k e^{i θ_k})`, `μ_k = Σ_b m_b w_bk`;
//! - a point's Jacobian has columns `(−Im(w_k e^{iθ_k}), Re(w_k e^{iθ_k}))`;
//!
//! and in the coordinates `D = Aᵀ D_θ A`, `C q' = Aᵀ (C θ')`, `G = Aᵀ G_θ`, `J = J_θ A`.

pub mod fixed;

use super::Robot;
use crate::state::Vec2;
use nalgebra::{Complex, DMatrix, DVector};

/// A robot's stance dynamics, pinned at one contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// The coordinates' names: joints, then the root's angle (`<root>-angle`).
    pub coordinates: Vec<String>,
    /// `A`: rows the links (file order), columns the coordinates.
    pub angle_map: DMatrix<f64>,
    /// `θ = A q + offset` (π/2 while the last coordinate is the root's angle from the
    /// upward vertical).
    offset: f64,
    /// `M_jk` over the links' centres of mass.
    mass_moments: DMatrix<Complex<f64>>,
    /// `μ_k = Σ_b m_b w_bk`.
    first_moments: Vec<Complex<f64>>,
    /// Each link's inertia about its centre of mass.
    inertia: Vec<f64>,
    masses: Vec<f64>,
    link_names: Vec<String>,
    /// Viscous friction on each coordinate (N m s; the root's angle has none).
    pub friction: DVector<f64>,
    /// `B`: the actuated joints' columns of the identity.
    pub input: DMatrix<f64>,
    /// The largest torque of each actuated joint, in `input`'s column order (N m).
    pub torque_limits: Vec<f64>,
    /// Each contact's weights from the pinned contact, by name.
    contacts: Vec<(String, Vec<Complex<f64>>)>,
    /// Each link's centre of mass's weights from the pinned contact.
    coms: Vec<Vec<Complex<f64>>>,
    /// The root's proximal point's weights (a biped's hip).
    root: Vec<Complex<f64>>,
    gravity: f64,
    /// The pinned contact.
    pub pinned: String,
    /// The root link (a biped's torso), its row of `angle_map`.
    pub root_link: usize,
}

impl Tree {
    /// The stance dynamics of `robot` pinned at `contact` (the stance leg is the leg the
    /// contact is on; that leg's joints are the first of each pair's two coordinates).
    pub fn new(robot: &Robot, contact: &str) -> Result<Tree, String> {
        let f = &robot.file;
        let n_links = f.links.len();
        let link = |name: &str| {
            f.links
                .iter()
                .position(|l| l.name == name)
                .expect("checked")
        };
        let joint = |name: &str| {
            f.joints
                .iter()
                .position(|j| j.name == name)
                .expect("checked")
        };
        let Some(pin) = f.contacts.iter().find(|c| c.name == contact) else {
            return Err(format!("robot `{}` has no contact `{contact}`", f.name));
        };
        // Which side of each pair the pinned contact's leg is: the pair whose first (or
        // second) contact is on the pinned link's leg.
        let pair = f.legs.contacts.iter().find(|p| p.contains(&pin.name));
        let stance_second = pair.is_some_and(|p| p[1] == pin.name);
        let mut order: Vec<usize> = Vec::new();
        for p in &f.legs.joints {
            let (a, b) = (joint(&p[0]), joint(&p[1]));
            if stance_second {
                order.extend([b, a]);
            } else {
                order.extend([a, b]);
            }
        }
        // The joints of no pair, in the file's order.
        let unpaired: Vec<usize> = (0..f.joints.len()).filter(|j| !order.contains(j)).collect();
        order.extend(unpaired);
        let n = order.len() + 1;
        let root = link(&robot.root().name);
        // The joint each link hangs from.
        let parent_joint: Vec<Option<usize>> = (0..n_links)
            .map(|l| f.joints.iter().position(|j| link(&j.child) == l))
            .collect();
        // A: each link's angle is the root's plus the joints on its way from the root.
        let mut angle_map = DMatrix::zeros(n_links, n);
        for l in 0..n_links {
            angle_map[(l, n - 1)] = 1.0;
            let mut at = l;
            while let Some(j) = parent_joint[at] {
                let col = order
                    .iter()
                    .position(|&o| o == j)
                    .expect("every joint ordered");
                angle_map[(l, col)] = 1.0;
                at = link(&f.joints[j].parent);
            }
        }
        // A point's weights from the root's proximal point: the joints on its way, then its
        // own place on its link.
        let from_root = |l: usize, along: f64, across: f64| {
            let mut w = vec![Complex::new(0.0, 0.0); n_links];
            w[l] += Complex::new(along, across);
            let mut at = l;
            while let Some(j) = parent_joint[at] {
                let p = link(&f.joints[j].parent);
                w[p] += Complex::new(f.joints[j].at, 0.0);
                at = p;
            }
            w
        };
        let base = from_root(link(&pin.link), pin.at[0], pin.at[1]);
        let relative = |w: Vec<Complex<f64>>| -> Vec<Complex<f64>> {
            w.iter().zip(&base).map(|(a, b)| a - b).collect()
        };
        let coms: Vec<Vec<Complex<f64>>> = (0..n_links)
            .map(|l| relative(from_root(l, f.links[l].com, 0.0)))
            .collect();
        let contacts = f
            .contacts
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    relative(from_root(link(&c.link), c.at[0], c.at[1])),
                )
            })
            .collect();
        let mut mass_moments = DMatrix::from_element(n_links, n_links, Complex::new(0.0, 0.0));
        let mut first_moments = vec![Complex::new(0.0, 0.0); n_links];
        for (b, w) in coms.iter().enumerate() {
            let m = f.links[b].mass;
            for j in 0..n_links {
                first_moments[j] += w[j] * m;
                for k in 0..n_links {
                    mass_moments[(j, k)] += w[j] * w[k].conj() * m;
                }
            }
        }
        let actuated: Vec<usize> = (0..order.len())
            .filter(|&c| f.joints[order[c]].actuated)
            .collect();
        let mut input = DMatrix::zeros(n, actuated.len());
        for (col, &c) in actuated.iter().enumerate() {
            input[(c, col)] = 1.0;
        }
        let mut coordinates: Vec<String> =
            order.iter().map(|&j| f.joints[j].name.clone()).collect();
        coordinates.push(format!("{}-angle", f.links[root].name));
        Ok(Tree {
            coordinates,
            angle_map,
            offset: std::f64::consts::FRAC_PI_2,
            mass_moments,
            first_moments,
            inertia: f.links.iter().map(|l| l.inertia).collect(),
            masses: f.links.iter().map(|l| l.mass).collect(),
            link_names: f.links.iter().map(|l| l.name.clone()).collect(),
            friction: DVector::from_iterator(
                n,
                order.iter().map(|&j| f.joints[j].friction).chain([0.0]),
            ),
            input,
            torque_limits: actuated
                .iter()
                .map(|&c| f.joints[order[c]].torque_limit.unwrap_or(0.0))
                .collect(),
            contacts,
            coms,
            root: relative(vec![Complex::new(0.0, 0.0); n_links]),
            gravity: f.gravity,
            pinned: pin.name.clone(),
            root_link: root,
        })
    }

    /// The same dynamics with the last coordinate the absolute angle of `link` plus `shift`
    /// in place of the root's angle: the joints stay coordinates, so `B` and the friction do
    /// not change. A walker with feet is measured so (book §10.2.2: `q_N` the angle of the
    /// stance sole to the ground, which is constant while the foot is flat). With
    /// `θ_L = q_N − shift`, every link's angle is `θ_l = Σ_j (A_lj − A_Lj) q_j + q_N − shift`
    /// (the root's angle is `θ_L` less the joints on `L`'s way from the root).
    pub fn measured_from(mut self, link: &str, shift: f64) -> Result<Tree, String> {
        let names = &self.link_names;
        let Some(l) = names.iter().position(|n| n == link) else {
            return Err(format!("no link `{link}`"));
        };
        let n = self.dof();
        let reference = self.angle_map.row(l).clone_owned();
        for r in 0..self.angle_map.nrows() {
            for c in 0..n - 1 {
                self.angle_map[(r, c)] -= reference[c];
            }
            self.angle_map[(r, n - 1)] = 1.0;
        }
        // θ = A q + π/2 before; now θ = A' q − shift.
        self.offset = -shift;
        self.coordinates[n - 1] = format!("{link}-angle");
        Ok(self)
    }

    /// The links' names, in the file's order (the rows of `angle_map`).
    pub fn links(&self) -> &[String] {
        &self.link_names
    }

    /// The links' absolute angles `θ = A q + offset` (from `+x`, counter-clockwise).
    pub fn link_angles(&self, q: &DVector<f64>) -> DVector<f64> {
        (&self.angle_map * q).add_scalar(self.offset)
    }

    /// The total mass.
    pub fn mass(&self) -> f64 {
        self.masses.iter().sum()
    }

    /// Each link's mass, in the file's order.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// The whole robot's centre of mass: `Σ_k μ_k e^{iθ_k} / m`.
    pub fn centre_of_mass(&self, q: &DVector<f64>) -> Vec2 {
        point(&self.first_moments, &self.phasors(q)) / self.mass()
    }

    /// The whole robot's centre-of-mass Jacobian `J_cm` (2 x dof).
    pub fn centre_of_mass_jacobian(&self, q: &DVector<f64>) -> DMatrix<f64> {
        jacobian(&self.first_moments, &self.phasors(q)) * &self.angle_map / self.mass()
    }

    /// The centre of mass's acceleration: `Σ_k μ_k e^{iθ_k} (i θ''_k − θ'_k²) / m`, whence
    /// the ground's force on a robot pinned at one contact, `m (p''_cm + g e_y)`.
    pub fn centre_of_mass_acceleration(
        &self,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        ddq: &DVector<f64>,
    ) -> Vec2 {
        let e = self.phasors(q);
        let (w, a) = (&self.angle_map * dq, &self.angle_map * ddq);
        let p: Complex<f64> = (0..e.len())
            .map(|k| self.first_moments[k] * e[k] * Complex::new(-w[k] * w[k], a[k]))
            .sum();
        Vec2::new(p.re, p.im) / self.mass()
    }

    /// The gravitational acceleration (m/s²).
    pub fn gravity_acceleration(&self) -> f64 {
        self.gravity
    }

    /// The number of coordinates.
    pub fn dof(&self) -> usize {
        self.coordinates.len()
    }

    /// `e^{iθ}` of each link at `q`.
    fn phasors(&self, q: &DVector<f64>) -> Vec<Complex<f64>> {
        let th = &self.angle_map * q;
        th.iter()
            .map(|t| Complex::from_polar(1.0, t + self.offset))
            .collect()
    }

    /// `D(q)`.
    pub fn mass_matrix(&self, q: &DVector<f64>) -> DMatrix<f64> {
        let e = self.phasors(q);
        let n = e.len();
        let d_th = DMatrix::from_fn(n, n, |j, k| {
            (self.mass_moments[(j, k)] * e[j] * e[k].conj()).re
                + if j == k { self.inertia[j] } else { 0.0 }
        });
        let d = self.angle_map.transpose() * d_th * &self.angle_map;
        // Symmetric to the bit (the products round each triangle their own way).
        (&d + d.transpose()) * 0.5
    }

    /// `C(q, q') q'`.
    pub fn coriolis(&self, q: &DVector<f64>, dq: &DVector<f64>) -> DVector<f64> {
        let e = self.phasors(q);
        let dth = &self.angle_map * dq;
        let n = e.len();
        let c_th = DVector::from_fn(n, |j, _| {
            (0..n)
                .map(|k| (self.mass_moments[(j, k)] * e[j] * e[k].conj()).im * dth[k] * dth[k])
                .sum()
        });
        self.angle_map.transpose() * c_th
    }

    /// `G(q)`.
    pub fn gravity(&self, q: &DVector<f64>) -> DVector<f64> {
        let e = self.phasors(q);
        let g_th = DVector::from_fn(e.len(), |k, _| {
            self.gravity * (self.first_moments[k] * e[k]).re
        });
        self.angle_map.transpose() * g_th
    }

    /// The stance accelerations, thesis (2.13)–(2.14) for any robot:
    /// `q'' = D⁻¹ (B u − C q' − G − F q')`, `u` on the actuated joints (`input`'s columns);
    /// `None` if D is not positive definite (it is, for a checked robot, up to rounding).
    pub fn forward_dynamics(
        &self,
        q: &DVector<f64>,
        dq: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        let rhs = &self.input * u
            - self.coriolis(q, dq)
            - self.gravity(q)
            - self.friction.component_mul(dq);
        Some(self.mass_matrix(q).cholesky()?.solve(&rhs))
    }

    fn weights(&self, contact: &str) -> Option<&[Complex<f64>]> {
        self.contacts
            .iter()
            .find(|(n, _)| n == contact)
            .map(|(_, w)| w.as_slice())
    }

    /// Where a contact is at `q` (the pinned contact at the origin).
    pub fn contact(&self, name: &str, q: &DVector<f64>) -> Option<Vec2> {
        Some(point(self.weights(name)?, &self.phasors(q)))
    }

    /// The root link's proximal point at `q` (a biped's hip).
    pub fn root_point(&self, q: &DVector<f64>) -> Vec2 {
        point(&self.root, &self.phasors(q))
    }

    /// The root link's proximal point's Jacobian (2 x dof).
    pub fn root_point_jacobian(&self, q: &DVector<f64>) -> DMatrix<f64> {
        jacobian(&self.root, &self.phasors(q)) * &self.angle_map
    }

    /// A link's centre of mass at `q`.
    pub fn com(&self, link: usize, q: &DVector<f64>) -> Vec2 {
        point(&self.coms[link], &self.phasors(q))
    }

    /// A contact's Jacobian `dp/dq` (2 x dof).
    pub fn contact_jacobian(&self, name: &str, q: &DVector<f64>) -> Option<DMatrix<f64>> {
        Some(jacobian(self.weights(name)?, &self.phasors(q)) * &self.angle_map)
    }

    /// A link's centre-of-mass Jacobian (2 x dof).
    pub fn com_jacobian(&self, link: usize, q: &DVector<f64>) -> DMatrix<f64> {
        jacobian(&self.coms[link], &self.phasors(q)) * &self.angle_map
    }
}

fn point(w: &[Complex<f64>], e: &[Complex<f64>]) -> Vec2 {
    let p: Complex<f64> = w.iter().zip(e).map(|(w, e)| w * e).sum();
    Vec2::new(p.re, p.im)
}

/// `dp/dθ`: columns `(−Im(w_k e_k), Re(w_k e_k))`.
fn jacobian(w: &[Complex<f64>], e: &[Complex<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(2, w.len(), |r, k| {
        let z = w[k] * e[k];
        if r == 0 { -z.im } else { z.re }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Model;
    use crate::kinematics::Pose;
    use crate::state::{Config, Rates};

    fn robot(name: &str) -> Robot {
        let path = super::super::robots_dir().join(format!("{name}.toml"));
        Robot::load(&path).unwrap()
    }

    pub(crate) use crate::robot::testing::Numbers;

    fn max_abs(m: &DMatrix<f64>) -> f64 {
        m.iter().fold(0.0, |a, v| a.max(v.abs()))
    }

    /// One formulation for every robot: RABBIT's file pinned at its first foot is the
    /// closed-form five-link model (thesis (2.9)–(2.11)) at 1000 random states: D, C q', G,
    /// the swing foot and its Jacobian, to rounding.
    #[test]
    fn rabbit_from_its_file_is_the_five_link_model() {
        let tree = Tree::new(&robot("rabbit"), "foot-1").unwrap();
        assert_eq!(
            tree.coordinates,
            ["hip-1", "hip-2", "knee-1", "knee-2", "torso-angle"]
        );
        let model = Model::rabbit();
        let mut rng = Numbers(0x9e3779b97f4a7c15);
        for _ in 0..1000 {
            let q = rng.vector(5, 3.2);
            let dq = rng.vector(5, 5.0);
            let (qs, dqs) = (
                Config::from_column_slice(q.as_slice()),
                Rates::from_column_slice(dq.as_slice()),
            );
            let d = tree.mass_matrix(&q);
            let d_ref = DMatrix::from_column_slice(5, 5, model.mass_matrix(&qs).as_slice());
            assert!(max_abs(&(&d - &d_ref)) < 1e-12, "D: {d} {d_ref}");
            let c = tree.coriolis(&q, &dq);
            let c_ref = model.coriolis(&qs, &dqs) * dqs;
            let c_ref = DVector::from_column_slice(c_ref.as_slice());
            assert!((&c - &c_ref).amax() < 1e-10, "C q': {c} {c_ref}");
            let g = tree.gravity(&q);
            let g_ref = DVector::from_column_slice(model.gravity(&qs).as_slice());
            assert!((&g - &g_ref).amax() < 1e-11, "G: {g} {g_ref}");
            let pose = Pose::new(&qs);
            let foot = tree.contact("foot-2", &q).unwrap();
            assert!((foot - pose.position(&model.geometry.swing_foot)).amax() < 1e-14);
            let j = tree.contact_jacobian("foot-2", &q).unwrap();
            let j_ref = pose.jacobian(&model.geometry.swing_foot);
            let j_ref = DMatrix::from_column_slice(2, 5, j_ref.as_slice());
            assert!(max_abs(&(&j - &j_ref)) < 1e-14);
            assert!(tree.contact("foot-1", &q).unwrap().amax() < 1e-15, "pinned");
        }
        // And the accelerations under torques, friction acting (thesis (2.13)–(2.14)).
        for _ in 0..100 {
            let (q, dq, u) = (rng.vector(5, 3.0), rng.vector(5, 4.0), rng.vector(4, 60.0));
            let x = crate::state::State::new(
                Config::from_column_slice(q.as_slice()),
                Rates::from_column_slice(dq.as_slice()),
            );
            let ours = tree.forward_dynamics(&q, &dq, &u).unwrap();
            let closed = model.forward_dynamics(
                &x,
                &crate::state::Torques::from_column_slice(u.as_slice()),
                None,
            );
            let closed = DVector::from_column_slice(closed.as_slice());
            assert!(
                (&ours - &closed).amax() < 1e-9 * (1.0 + closed.amax()),
                "{ours} {closed}"
            );
        }
        assert_eq!(tree.friction.as_slice(), [10.0, 10.0, 5.0, 5.0, 0.0]);
        assert_eq!(tree.torque_limits, [75.0, 75.0, 50.0, 50.0]);
        assert_eq!(tree.input, DMatrix::<f64>::identity(5, 4));
        // Pinned at the other foot, the legs swap their coordinates.
        let other = Tree::new(&robot("rabbit"), "foot-2").unwrap();
        assert_eq!(other.coordinates[..2], ["hip-2", "hip-1"]);
        let q = rng.vector(5, 3.0);
        assert!(max_abs(&(other.mass_matrix(&q) - tree.mass_matrix(&q))) < 1e-12);
    }

    /// For a robot pinned at a point off its link's axis (feet7 with its ankles 5 cm above
    /// the sole, so every centre of mass has a weight across an axis), D is
    /// `Σ m J_comᵀ J_com + I aᵀ a`, C q' the Christoffel terms of D by finite differences, G
    /// the gradient of the potential energy.
    #[test]
    fn the_formulation_is_the_lagrangian_of_any_tree() {
        let text = std::fs::read_to_string(super::super::robots_dir().join("feet7.toml"))
            .unwrap()
            .replace("at = [0.10, 0.0]", "at = [0.10, -0.05]")
            .replace("at = [-0.06, 0.0]", "at = [-0.06, -0.05]");
        let robot = Robot::from_toml(&text, "feet7 with ankles").unwrap();
        let tree = Tree::new(&robot, "toe-1").unwrap();
        assert_eq!(
            tree.coordinates,
            [
                "hip-1",
                "hip-2",
                "knee-1",
                "knee-2",
                "ankle-1",
                "ankle-2",
                "torso-angle"
            ]
        );
        let n = tree.dof();
        assert_eq!(n, 7);
        let mut rng = Numbers(0x2545f4914f6cdd1d);
        for _ in 0..100 {
            let q = rng.vector(n, 3.0);
            let dq = rng.vector(n, 3.0);
            // D from the links' Jacobians.
            let mut d_ref = DMatrix::zeros(n, n);
            for (b, l) in robot.file.links.iter().enumerate() {
                let jc = tree.com_jacobian(b, &q);
                let a = tree.angle_map.row(b);
                d_ref += jc.transpose() * &jc * l.mass + a.transpose() * a * l.inertia;
            }
            let d = tree.mass_matrix(&q);
            assert!(max_abs(&(&d - &d_ref)) < 1e-12, "{d} {d_ref}");
            // C q' from dD/dq: (C q')_j = Σ_kl (dD_jk/dq_l − ½ dD_kl/dq_j) q'_k q'_l.
            let h = 1e-6;
            let dd: Vec<DMatrix<f64>> = (0..n)
                .map(|l| {
                    let mut up = q.clone();
                    let mut down = q.clone();
                    up[l] += h;
                    down[l] -= h;
                    (tree.mass_matrix(&up) - tree.mass_matrix(&down)) / (2.0 * h)
                })
                .collect();
            let c_ref = DVector::from_fn(n, |j, _| {
                let mut s = 0.0;
                for k in 0..n {
                    for l in 0..n {
                        s += (dd[l][(j, k)] - 0.5 * dd[j][(k, l)]) * dq[k] * dq[l];
                    }
                }
                s
            });
            let c = tree.coriolis(&q, &dq);
            assert!(
                (&c - &c_ref).amax() < 1e-6 * (1.0 + c_ref.amax()),
                "{c} {c_ref}"
            );
            // G = dV/dq, V = g Σ m y_com.
            let potential = |q: &DVector<f64>| -> f64 {
                robot
                    .file
                    .links
                    .iter()
                    .enumerate()
                    .map(|(b, l)| l.mass * robot.file.gravity * tree.com(b, q).y)
                    .sum()
            };
            let g_ref = DVector::from_fn(n, |l, _| {
                let mut up = q.clone();
                let mut down = q.clone();
                up[l] += h;
                down[l] -= h;
                (potential(&up) - potential(&down)) / (2.0 * h)
            });
            let g = tree.gravity(&q);
            assert!((&g - &g_ref).amax() < 1e-6, "{g} {g_ref}");
            // The heel is the toe less the sole's 0.16 m along the foot.
            let (toe, heel) = (
                tree.contact("toe-2", &q).unwrap(),
                tree.contact("heel-2", &q).unwrap(),
            );
            assert!(((toe - heel).norm() - 0.16).abs() < 1e-12);
        }
        assert!((robot.total_mass() - 60.742).abs() < 1e-9);
        assert_eq!(tree.input.ncols(), 6, "every joint actuated, ankles too");
    }
}
