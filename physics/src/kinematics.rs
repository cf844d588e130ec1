//! Positions, velocities and Jacobians of the five-link walker, stance foot at the origin.
//!
//! Every point of the walker is a weighted sum of the unit vectors of the five absolute link
//! angles (`docs/model.md`, thesis Fig. 2.1):
//! `th5 = pi/2 + q5, th1 = th5 + q1, th2 = th5 + q2, th3 = th1 + q3, th4 = th2 + q4`,
//! i.e. `th = A q + pi/2`, and a point is `p = sum_j w_j e(th_j)` with `e(a) = (cos a, sin a)`.
//! Its Jacobian follows in closed form: `dp/dth_j = w_j e_perp(th_j)`, `dp/dq = (dp/dth) A`.
//! The absolute angles are indexed like the links: 0 stance femur, 1 swing femur,
//! 2 stance tibia, 3 swing tibia, 4 torso (so index i < 4 is the link moved by joint q_{i+1}).

use crate::params::Params;
use crate::state::{Config, Rates, Vec2};
use nalgebra::{SMatrix, SVector};

/// Weights of one point over the five link unit vectors.
pub type Weights = SVector<f64, 5>;
/// A 2x5 Jacobian of a planar point with respect to q.
pub type Jacobian = SMatrix<f64, 2, 5>;

/// The rigid links, in the index order of the absolute angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Link {
    StanceFemur = 0,
    SwingFemur = 1,
    StanceTibia = 2,
    SwingTibia = 3,
    Torso = 4,
}

impl Link {
    pub const ALL: [Link; 5] = [
        Link::StanceFemur,
        Link::SwingFemur,
        Link::StanceTibia,
        Link::SwingTibia,
        Link::Torso,
    ];
}

/// Named points of the walker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Point {
    StanceFoot,
    StanceKnee,
    Hip,
    SwingKnee,
    SwingFoot,
    TorsoTop,
    /// Centre of mass of one link.
    Com(Link),
}

// The angle map of thesis (2.6), `th = A q + pi/2 (1,1,1,1,1)`, and the four ways the plant
// uses it, written out for speed (a product of the constant 0/1 matrix costs more than these
// few sums) and checked against each other in `the_angle_map_is_one_map`: `A` itself
// ([`angle_map`]), `A q` ([`absolute_angles`], [`absolute_rates`]), `r A` ([`pull_back`]),
// `A^-1` ([`to_relative`], [`relative_from_absolute`]) and `A^-T` ([`to_absolute`]). Link `l`
// hangs from its parent by coordinate `l`; the torso (link 5) turns by q5 from the vertical.

/// `th = A q + pi/2 (1,1,1,1,1)`: rows are the absolute link angles, columns q1..q5.
pub fn angle_map() -> SMatrix<f64, 5, 5> {
    SMatrix::<f64, 5, 5>::from_row_slice(&[
        1.0, 0.0, 0.0, 0.0, 1.0, // th1 = th5 + q1
        0.0, 1.0, 0.0, 0.0, 1.0, // th2 = th5 + q2
        1.0, 0.0, 1.0, 0.0, 1.0, // th3 = th1 + q3
        0.0, 1.0, 0.0, 1.0, 1.0, // th4 = th2 + q4
        0.0, 0.0, 0.0, 0.0, 1.0, // th5 = pi/2 + q5
    ])
}

/// Absolute link angles of thesis Fig. 2.1 (rad, counter-clockwise from +x).
pub fn absolute_angles(q: &Config) -> SVector<f64, 5> {
    let h = std::f64::consts::FRAC_PI_2;
    let th5 = h + q[4];
    SVector::<f64, 5>::new(
        th5 + q[0],
        th5 + q[1],
        th5 + q[0] + q[2],
        th5 + q[1] + q[3],
        th5,
    )
}

/// Absolute link rates `th' = A q'`.
pub fn absolute_rates(dq: &Rates) -> SVector<f64, 5> {
    SVector::<f64, 5>::new(
        dq[0] + dq[4],
        dq[1] + dq[4],
        dq[0] + dq[2] + dq[4],
        dq[1] + dq[3] + dq[4],
        dq[4],
    )
}

/// Maps a row vector over absolute angles into one over q: `r A`.
pub(crate) fn pull_back(r: &SVector<f64, 5>) -> SVector<f64, 5> {
    SVector::<f64, 5>::new(
        r[0] + r[2],
        r[1] + r[3],
        r[2],
        r[3],
        r[0] + r[1] + r[2] + r[3] + r[4],
    )
}

/// `A^-T tau`: a generalised force on q expressed on the absolute angles.
pub fn to_absolute(tau: &Rates) -> Weights {
    Weights::new(
        tau[0] - tau[2],
        tau[1] - tau[3],
        tau[2],
        tau[3],
        tau[4] - tau[0] - tau[1],
    )
}

/// `A^-1 a`: absolute-angle rates or accelerations as `q'` or `q''`.
pub fn to_relative(a: &Weights) -> Rates {
    Rates::new(a[0] - a[4], a[1] - a[4], a[2] - a[0], a[3] - a[1], a[4])
}

/// The absolute angles `th` back to `q`: `A^-1 (th - pi/2)`.
pub fn relative_from_absolute(th: &Weights) -> Config {
    let q = to_relative(th);
    Config::new(q[0], q[1], q[2], q[3], q[4] - std::f64::consts::FRAC_PI_2)
}

/// The weights `w` of each named point: `p = sum_j w_j e(th_j)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    pub stance_knee: Weights,
    pub hip: Weights,
    pub swing_knee: Weights,
    pub swing_foot: Weights,
    pub torso_top: Weights,
    /// Link centres of mass, indexed by [`Link`].
    pub com: [Weights; 5],
    /// Link masses, indexed by [`Link`].
    pub mass: [f64; 5],
    /// Link inertias about their centres of mass, indexed by [`Link`].
    pub inertia: [f64; 5],
}

impl Geometry {
    pub fn new(p: &Params) -> Geometry {
        let (lt, lf, l_torso) = (p.tibia.length, p.femur.length, p.torso.length);
        let w = |a: [f64; 5]| Weights::from_column_slice(&a);
        let stance_knee = w([0.0, 0.0, -lt, 0.0, 0.0]);
        let hip = w([-lf, 0.0, -lt, 0.0, 0.0]);
        let swing_knee = w([-lf, lf, -lt, 0.0, 0.0]);
        let swing_foot = w([-lf, lf, -lt, lt, 0.0]);
        let torso_top = w([-lf, 0.0, -lt, 0.0, l_torso]);
        let com = [
            w([-(lf - p.femur.com), 0.0, -lt, 0.0, 0.0]),
            w([-lf, p.femur.com, -lt, 0.0, 0.0]),
            w([0.0, 0.0, -(lt - p.tibia.com), 0.0, 0.0]),
            w([-lf, lf, -lt, p.tibia.com, 0.0]),
            w([-lf, 0.0, -lt, 0.0, p.torso.com]),
        ];
        let (mf, mt) = (p.femur.mass, p.tibia.mass);
        let (jf, jt) = (p.femur.inertia, p.tibia.inertia);
        Geometry {
            stance_knee,
            hip,
            swing_knee,
            swing_foot,
            torso_top,
            com,
            mass: [mf, mf, mt, mt, p.torso.mass],
            inertia: [jf, jf, jt, jt, p.torso.inertia],
        }
    }

    pub fn weights(&self, point: Point) -> Weights {
        match point {
            Point::StanceFoot => Weights::zeros(),
            Point::StanceKnee => self.stance_knee,
            Point::Hip => self.hip,
            Point::SwingKnee => self.swing_knee,
            Point::SwingFoot => self.swing_foot,
            Point::TorsoTop => self.torso_top,
            Point::Com(link) => self.com[link as usize],
        }
    }

    /// Mass-weighted sum of the link centres of mass: `mu_j = sum_b m_b w_bj`.
    pub fn first_moments(&self) -> Weights {
        (0..5).fold(Weights::zeros(), |acc, b| acc + self.com[b] * self.mass[b])
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

/// Sines and cosines of the absolute angles of one configuration: everything kinematic is
/// a dot product with them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub angle: SVector<f64, 5>,
    pub cos: SVector<f64, 5>,
    pub sin: SVector<f64, 5>,
}

impl Pose {
    pub fn new(q: &Config) -> Pose {
        // Sines and cosines by angle addition from the small deviations q5, q1 - pi, q2 - pi,
        // q3, q4 (the plant evaluates a pose five times per tick; see `trig`).
        use crate::trig::sin_cos;
        use std::f64::consts::PI;
        let (s5q, c5q) = sin_cos(q[4]);
        let (sin5, cos5) = (c5q, -s5q); // th5 = pi/2 + q5
        // th = th5 + pi + d: (sin, cos) = -(rotate (sin5, cos5) by d)
        let femur = |d: f64| {
            let (sd, cd) = sin_cos(d);
            (-(sin5 * cd + cos5 * sd), -(cos5 * cd - sin5 * sd))
        };
        let tibia = |(sf, cf): (f64, f64), d: f64| {
            let (sd, cd) = sin_cos(d);
            (sf * cd + cf * sd, cf * cd - sf * sd)
        };
        let f1 = femur(q[0] - PI);
        let f2 = femur(q[1] - PI);
        let t1 = tibia(f1, q[2]);
        let t2 = tibia(f2, q[3]);
        Pose {
            angle: absolute_angles(q),
            cos: SVector::<f64, 5>::new(f1.1, f2.1, t1.1, t2.1, cos5),
            sin: SVector::<f64, 5>::new(f1.0, f2.0, t1.0, t2.0, sin5),
        }
    }

    /// Position of the point with weights `w`, stance foot at the origin.
    pub fn position(&self, w: &Weights) -> Vec2 {
        Vec2::new(w.dot(&self.cos), w.dot(&self.sin))
    }

    /// Velocity of the point with weights `w`: `sum_j w_j th'_j e_perp(th_j)`.
    pub fn velocity(&self, w: &Weights, dq: &Rates) -> Vec2 {
        let r = absolute_rates(dq).component_mul(w);
        Vec2::new(-r.dot(&self.sin), r.dot(&self.cos))
    }

    /// Jacobian `dp/dq` (2x5) of the point with weights `w`.
    pub fn jacobian(&self, w: &Weights) -> Jacobian {
        let dx = pull_back(&(-w.component_mul(&self.sin)));
        let dy = pull_back(&w.component_mul(&self.cos));
        let mut j = Jacobian::zeros();
        j.set_row(0, &dx.transpose());
        j.set_row(1, &dy.transpose());
        j
    }
}

/// Every drawn point of the walker at one configuration (stance foot at the origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skeleton {
    pub stance_foot: Vec2,
    pub stance_knee: Vec2,
    pub hip: Vec2,
    pub swing_knee: Vec2,
    pub swing_foot: Vec2,
    pub torso_top: Vec2,
    pub com: [Vec2; 5],
}

impl Skeleton {
    pub fn new(geometry: &Geometry, q: &Config) -> Skeleton {
        let pose = Pose::new(q);
        let at = |w: &Weights| pose.position(w);
        Skeleton {
            stance_foot: Vec2::zeros(),
            stance_knee: at(&geometry.stance_knee),
            hip: at(&geometry.hip),
            swing_knee: at(&geometry.swing_knee),
            swing_foot: at(&geometry.swing_foot),
            torso_top: at(&geometry.torso_top),
            com: geometry.com.map(|w| at(&w)),
        }
    }

    /// Every point shifted by `offset` (e.g. the stance foot's place on the ground).
    pub fn translated(&self, offset: Vec2) -> Skeleton {
        Skeleton {
            stance_foot: self.stance_foot + offset,
            stance_knee: self.stance_knee + offset,
            hip: self.hip + offset,
            swing_knee: self.swing_knee + offset,
            swing_foot: self.swing_foot + offset,
            torso_top: self.torso_top + offset,
            com: self.com.map(|c| c + offset),
        }
    }
}

/// Total centre of mass and its velocity, stance foot at the origin.
pub fn center_of_mass(geometry: &Geometry, q: &Config, dq: &Rates) -> (Vec2, Vec2) {
    let pose = Pose::new(q);
    let mu = geometry.first_moments() / geometry.total_mass();
    (pose.position(&mu), pose.velocity(&mu, dq))
}

/// The 2D cross product `a x b` (z component).
pub fn cross(a: &Vec2, b: &Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The written-out forms of the angle map (2.6) are one map: `A q`, `r A`, `A^-1`, `A^-T`
    /// and the angles' offset, against the matrix `A`, at random vectors.
    #[test]
    fn the_angle_map_is_one_map() {
        let a = angle_map();
        let inv = a.try_inverse().unwrap();
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
        };
        for _ in 0..100 {
            let v = Weights::from_fn(|_, _| next());
            let close = |x: Weights, y: Weights| assert!((x - y).amax() < 1e-14, "{x} {y}");
            close(absolute_rates(&v), a * v);
            close(
                absolute_angles(&v),
                a * v + Weights::repeat(std::f64::consts::FRAC_PI_2),
            );
            close(pull_back(&v), a.transpose() * v);
            close(to_relative(&v), inv * v);
            close(to_absolute(&v), inv.transpose() * v);
            close(relative_from_absolute(&absolute_angles(&v)), v);
        }
    }

    /// thesis (3.67): q = (3.0196, 3.5254, -0.0873, -0.0873, -0.0873) places the swing foot
    /// at (0.4, 0) with the stance foot at the origin.
    #[test]
    fn thesis_initial_guess_puts_swing_foot_at_step_length() {
        let g = Geometry::new(&Params::RABBIT);
        let q = Config::new(3.0196, 3.5254, -0.0873, -0.0873, -0.0873);
        let p2 = Skeleton::new(&g, &q).swing_foot;
        assert!((p2.x - 0.400).abs() < 1e-3, "{p2}");
        assert!(p2.y.abs() < 1e-3, "{p2}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let g = Geometry::new(&Params::RABBIT);
        let q = Config::new(2.9, 3.4, -0.3, -0.5, 0.1);
        for point in [Point::SwingFoot, Point::Hip, Point::Com(Link::Torso)] {
            let w = g.weights(point);
            let j = Pose::new(&q).jacobian(&w);
            for k in 0..5 {
                let h = 1e-6;
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let fd = (Pose::new(&qp).position(&w) - Pose::new(&qm).position(&w)) / (2.0 * h);
                assert!((j.column(k) - fd).norm() < 1e-8, "{point:?} column {k}");
            }
            let dq = Rates::new(0.3, -1.0, 2.0, 0.5, -0.7);
            let v = Pose::new(&q).velocity(&w, &dq);
            assert!((v - j * dq).norm() < 1e-12);
        }
    }

    #[test]
    fn pose_trigonometry_matches_libm_on_the_absolute_angles() {
        for q in [
            Config::new(3.0196, 3.5254, -0.0873, -0.0873, -0.0873),
            Config::new(-2.0, 7.0, 1.5, -3.0, 2.5),
        ] {
            let p = Pose::new(&q);
            let th = absolute_angles(&q);
            assert!((p.cos - th.map(f64::cos)).amax() < 1e-15);
            assert!((p.sin - th.map(f64::sin)).amax() < 1e-15);
        }
    }

    #[test]
    fn leg_lengths_are_preserved() {
        let g = Geometry::new(&Params::RABBIT);
        let s = Skeleton::new(&g, &Config::new(3.0, 3.3, -0.2, -0.6, 0.2));
        assert!(((s.stance_knee - s.stance_foot).norm() - 0.4).abs() < 1e-12);
        assert!(((s.hip - s.stance_knee).norm() - 0.4).abs() < 1e-12);
        assert!(((s.swing_foot - s.swing_knee).norm() - 0.4).abs() < 1e-12);
        assert!(((s.torso_top - s.hip).norm() - 0.63).abs() < 1e-12);
    }
}
