//! The rigid impact of the swing foot with the ground, thesis (2.15)–(2.23), book (3.20).
//!
//! Instantaneous, inelastic, no slip: with `q_e = (q; p_e)` and `E2 = d p2 / d q_e`,
//! `[De -E2^T; E2 0] [qe'+; F2] = [De qe'-; 0]` (thesis 2.19–2.20), then the legs are
//! relabelled (thesis 2.22–2.23). Positions do not change.

use crate::contact::{Mat7, Reaction, Vec7};
use crate::dynamics::Model;
use crate::kinematics::Pose;
use crate::state::{Rates, State, Vec2, relabel};
use nalgebra::{SMatrix, SVector};

/// The result of one impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// Post-impact state, already relabelled (the old swing leg is the new stance leg).
    pub post: State,
    /// Post-impact rates before relabelling (old labels), for checks.
    pub rates_before_relabel: Rates,
    /// The impulse `F2` on the swing foot (N s).
    pub impulse: Reaction,
    /// Velocity of the old stance foot just after impact (it must lift off).
    pub old_stance_foot_velocity: Vec2,
    /// Position of the swing foot at impact relative to the stance foot: the step.
    pub step: Vec2,
}

/// Why an impact is not physically consistent with the walking assumptions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImpactViolation {
    /// `F2_N <= 0`: the ground would have to pull the foot.
    NegativeNormalImpulse,
    /// `|F2_T| > mu F2_N`: the landing foot slips.
    Slip,
    /// The old stance foot's vertical velocity after impact is negative.
    NoLiftOff,
}

impl Impact {
    /// Checks the impact's validity (thesis 2.18 and its assumptions): `F2_N > 0`,
    /// `|F2_T| <= mu F2_N` and lift-off of the old stance foot.
    pub fn check(&self, mu: f64) -> Result<(), ImpactViolation> {
        if self.impulse.normal.is_nan() || self.impulse.normal <= 0.0 {
            Err(ImpactViolation::NegativeNormalImpulse)
        } else if self.impulse.tangential.abs() > mu * self.impulse.normal {
            Err(ImpactViolation::Slip)
        } else if self.old_stance_foot_velocity.y < 0.0 {
            Err(ImpactViolation::NoLiftOff)
        } else {
            Ok(())
        }
    }
}

impl Model {
    /// The impact map `Delta(x-)` of thesis (2.19)–(2.23).
    pub fn impact(&self, pre: &State) -> Impact {
        self.impact_moving(pre, &Vec2::zeros())
    }

    /// The same impact with the old stance foot (the origin of `q_e`'s `p_e`) moving at
    /// `foot_velocity` before it: `qe'- = (q'-, p_e'-)`. In walking it is at rest; at the end
    /// of a flight it is in the air (book 3.98, the running landing).
    pub fn impact_moving(&self, pre: &State, foot_velocity: &Vec2) -> Impact {
        let pose = Pose::new(&pre.q);
        let de: Mat7 = self.extended_mass_matrix(pre);
        let j2 = pose.jacobian(&self.geometry.swing_foot);
        // E2 = [dp2/dq, I2]
        let mut e2 = SMatrix::<f64, 2, 7>::zeros();
        e2.fixed_view_mut::<2, 5>(0, 0).copy_from(&j2);
        e2[(0, 5)] = 1.0;
        e2[(1, 6)] = 1.0;
        let mut lhs = SMatrix::<f64, 9, 9>::zeros();
        lhs.fixed_view_mut::<7, 7>(0, 0).copy_from(&de);
        lhs.fixed_view_mut::<7, 2>(0, 7)
            .copy_from(&(-e2.transpose()));
        lhs.fixed_view_mut::<2, 7>(7, 0).copy_from(&e2);
        let mut dqe = Vec7::zeros();
        dqe.fixed_rows_mut::<5>(0).copy_from(&pre.dq);
        dqe.fixed_rows_mut::<2>(5).copy_from(foot_velocity);
        let mut rhs = SVector::<f64, 9>::zeros();
        rhs.fixed_rows_mut::<7>(0).copy_from(&(de * dqe));
        let sol = lhs
            .lu()
            .solve(&rhs)
            .unwrap_or(SVector::<f64, 9>::repeat(f64::NAN));
        let rates: Rates = sol.fixed_rows::<5>(0).into_owned();
        Impact {
            post: State::new(relabel(&pre.q), relabel(&rates)),
            rates_before_relabel: rates,
            impulse: Reaction {
                tangential: sol[7],
                normal: sol[8],
            },
            old_stance_foot_velocity: Vec2::new(sol[5], sol[6]),
            step: pose.position(&self.geometry.swing_foot),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Config;

    fn thesis_x_minus() -> State {
        State::from_array([
            2.9195, 3.5369, -0.1483, -0.3626, 0.0147, -0.2077, -0.1565, -0.2521, 0.2285, -0.8486,
        ])
    }

    /// At the thesis x- (3.75) the impact is valid: F2_N > 0, the landing foot stops, the
    /// other foot lifts off, and angular momentum about the impact point is conserved (book 3.36).
    #[test]
    fn thesis_impact_is_valid_and_conserves_angular_momentum() {
        let m = Model::rabbit();
        let pre = thesis_x_minus();
        let imp = m.impact(&pre);
        assert!(imp.impulse.normal > 0.0, "{:?}", imp.impulse);
        imp.check(0.6).unwrap();
        // Post-impact swing-foot (landing foot) velocity is zero, old labels.
        let mid = State::new(pre.q, imp.rates_before_relabel);
        let v2 = Pose::new(&pre.q).velocity(&m.geometry.swing_foot, &mid.dq)
            + imp.old_stance_foot_velocity;
        assert!(v2.norm() < 1e-12, "{v2}");
        let p2 = imp.step;
        let h_pre = m.angular_momentum(&pre, &Vec2::zeros(), &Vec2::zeros(), &p2);
        let h_post = m.angular_momentum(&mid, &Vec2::zeros(), &imp.old_stance_foot_velocity, &p2);
        assert!(
            (h_pre - h_post).abs() < 1e-10 * h_pre.abs(),
            "{h_pre} vs {h_post}"
        );
        // After relabelling the new stance foot is at the old swing foot: the new swing foot is
        // one step behind, at ground height.
        let back = Pose::new(&imp.post.q).position(&m.geometry.swing_foot);
        assert!((back + p2).norm() < 1e-12, "{back} {p2}");
        assert_eq!(
            imp.post.q,
            Config::new(pre.q[1], pre.q[0], pre.q[3], pre.q[2], pre.q[4])
        );
    }

    #[test]
    fn impact_loses_kinetic_energy() {
        let m = Model::rabbit();
        let pre = thesis_x_minus();
        let imp = m.impact(&pre);
        let mid = State::new(pre.q, imp.rates_before_relabel);
        // The post-impact kinetic energy of the 7-DOF model includes the moving old foot; in the
        // relabelled pinned model the new stance foot is still, so compare pinned energies.
        assert!(m.kinetic_energy(&imp.post) < m.kinetic_energy(&pre));
        assert!(m.kinetic_energy(&mid).is_finite());
    }
}
