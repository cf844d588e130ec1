//! The flat-foot impact of book §10.2.5, (10.5)–(10.7): the swing foot lands flat, heel and
//! toe together, the stance foot lifts off without interaction (HI1.F–HI7.F).
//!
//! The impact is solved on the robot freed of the ground, the stance toe's position `p`
//! added to the coordinates, `q_e = (q, p)` (the book adds the centre of mass's; the motion
//! is the same). Its mass matrix is `D_e = [[D, m J_cmᵀ], [m J_cm, m I]]`. The landing foot
//! is held by three impulsive constraints, `E q_e' = 0`: its ankle's velocity (`E^F`, two
//! rows) and its sole's angular rate (`E^τ`, one). (10.7):
//!
//! ```text
//! [ D_e  −Eᵀ ] [ q_e'+ ]   [ D_e q_e'- ]
//! [ E     0  ] [ Λ     ] = [ 0         ]
//! ```
//!
//! with `q_e'- = (q'-, 0)` (the stance toe a pivot before the impact) and
//! `Λ = (δF, δτ)` the impulse at the ankle and the impulsive couple. The landing foot then
//! stands flat and still, so the new state is the relabelled joints (10.6), `q_N = π`,
//! `q_N' = 0`. A foot that lands within [`super::hybrid::MAX_TILT`] of flat is taken as
//! landed flat at the angle it has (the configuration does not jump); the simulator calls a
//! steeper landing a fall, as the model has no heel or toe strike.

use super::{DOF, Feet, SOLE};
use crate::state::Vec2;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// What an impact did.
#[derive(Debug, Clone, PartialEq)]
pub struct FootImpact {
    /// The new stance foot down: the relabelled joints, `q_N` the landing sole's angle (`π`
    /// when it lands flat, as the book's feet do; the configuration is kept as it is).
    pub q: DVector<f64>,
    /// The relabelled joint rates, `q_N' = 0`.
    pub dq: DVector<f64>,
    /// The impulse on the landing foot, at its ankle (N s).
    pub impulse: Vec2,
    /// The impulsive couple on the landing foot (N m s).
    pub couple: f64,
    /// Where the impulse acts on the landing sole, from its toe (m; between `−sole` and 0
    /// when heel and toe both push).
    pub impulse_cop: f64,
    /// The old stance foot's vertical velocity just after (m/s; positive: it lifts, HI4.F):
    /// its toe's, or, if its heel was down too (a flat-footed step), the lower of its toe's
    /// and its heel's.
    pub lift: f64,
    /// The landing sole's angle from flat just before (rad; the model lands it flat).
    pub tilt: f64,
    /// The kinetic energy lost (J).
    pub loss: f64,
    /// `q_e'+` before the relabelling: the old coordinates' rates, then the old stance
    /// toe's velocity.
    pub extended: DVector<f64>,
}

impl Feet {
    /// The extended mass matrix `D_e` (9 x 9) and the landing constraints `E` (3 x 9).
    fn extended(&self, q: &DVector<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let t = &self.tree;
        let n = DOF + 2;
        let m = t.mass();
        let mut de = DMatrix::zeros(n, n);
        de.view_mut((0, 0), (DOF, DOF)).copy_from(&t.mass_matrix(q));
        let jm = t.centre_of_mass_jacobian(q) * m;
        de.view_mut((DOF, 0), (2, DOF)).copy_from(&jm);
        de.view_mut((0, DOF), (DOF, 2)).copy_from(&jm.transpose());
        de[(DOF, DOF)] = m;
        de[(DOF + 1, DOF + 1)] = m;
        let mut e = DMatrix::zeros(3, n);
        e.view_mut((0, 0), (2, DOF))
            .copy_from(&self.swing_ankle_jacobian(q));
        e[(0, DOF)] = 1.0;
        e[(1, DOF + 1)] = 1.0;
        e.view_mut((2, 0), (1, DOF))
            .copy_from(&t.angle_map.row(self.feet[1].link));
        (de, e)
    }

    /// The impact at the pre-impact state `(q, q')` (the stance foot rolling on its toe, the
    /// swing sole at the ground): (10.5)–(10.7), then the relabelling of (10.6). `None` if
    /// the system (10.7) is singular.
    pub fn impact(&self, q: &DVector<f64>, dq: &DVector<f64>) -> Option<FootImpact> {
        let (de, e) = self.extended(q);
        let n = DOF + 2;
        let mut kkt = DMatrix::zeros(n + 3, n + 3);
        kkt.view_mut((0, 0), (n, n)).copy_from(&de);
        kkt.view_mut((0, n), (n, 3)).copy_from(&(-e.transpose()));
        kkt.view_mut((n, 0), (3, n)).copy_from(&e);
        let mut pre = DVector::zeros(n);
        pre.rows_mut(0, DOF).copy_from(dq);
        let mut rhs = DVector::zeros(n + 3);
        rhs.rows_mut(0, n).copy_from(&(&de * &pre));
        let sol = kkt.lu().solve(&rhs)?;
        if !sol.iter().all(|v| v.is_finite()) {
            return None;
        }
        let post = sol.rows(0, n).clone_owned();
        let toe_rate = post[DOF + 1];
        let (_, heel) = self.toe_heel(0, q);
        let lift = if heel.y <= 1e-9 {
            let joints = post.rows(0, DOF).clone_owned();
            let heel_rate = (self
                .tree
                .contact_jacobian(&self.feet[0].heel, q)
                .expect("checked")
                * joints)[1]
                + toe_rate;
            toe_rate.min(heel_rate)
        } else {
            toe_rate
        };
        let (impulse, couple) = (Vec2::new(sol[n], sol[n + 1]), sol[n + 2]);
        // The resultant at the ankle with the couple is one impulse on the sole at `x_c`
        // from the ankle: δτ = x_c δF_y + h δF_x, h the ankle's height above the sole.
        let h = self.ankle.y;
        let from_ankle = (couple - h * impulse.x) / impulse.y;
        let impulse_cop = from_ankle + self.ankle.x;
        let loss = 0.5 * (pre.dot(&(&de * &pre)) - post.dot(&(&de * &post)));
        let tilt = wrap(self.sole_angle(1, q) - PI);
        let mut q_new = self.swap_legs(q);
        q_new[SOLE] = PI + tilt;
        let mut dq_new = self.swap_legs(&post.rows(0, DOF).clone_owned());
        // The landing sole's rate is zero by (10.7); the new stance sole's is that.
        dq_new[SOLE] = 0.0;
        Some(FootImpact {
            q: q_new,
            dq: dq_new,
            impulse,
            couple,
            impulse_cop,
            lift,
            tilt,
            loss,
            extended: post,
        })
    }
}

/// An angle in (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}
