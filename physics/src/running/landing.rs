//! The landing impact of running (book 3.95–3.101, HGR4–5, HI4): leg end 2 strikes the
//! ground at the end of a flight; the impact is rigid and inelastic, the landing point does
//! not slip or rebound, and the leg that took off stays in the air.
//!
//! In the flight coordinates `(q; p_cm)` (book 3.98): with `f_2(q) = p_cm - p_2`, the centre
//! of mass seen from leg end 2, the landing point at rest after the impact gives
//! `p_cm'+ = (∂f_2/∂q) q'+`; the impulse `F` on leg end 2 changes the momentum,
//! `m (p_cm'+ - p_cm'-) = F` (3.97), and the angles by `A (q'+ - q'-) = -(∂f_2/∂q)^T F`,
//! so `q'+ = [A + m ∂f_2^T ∂f_2]^{-1} [A q'- + m ∂f_2^T p_cm'-]` (3.98). Positions do not
//! change; the legs are then relabelled (3.101), so the stance begins about the landing point.

use super::flight::FlightState;
use crate::contact::Reaction;
use crate::dynamics::Model;
use crate::kinematics::Pose;
use crate::state::{Rates, State, Vec2, relabel};

/// The result of a landing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// The stance state after the impact, relabelled: the landing leg is the stance leg.
    pub post: State,
    /// The rates after the impact in the flight's labels.
    pub rates_before_relabel: Rates,
    /// The impulse on the landing leg end (N s), book (3.97).
    pub impulse: Reaction,
    /// World position of the landing point.
    pub point: Vec2,
    /// World position of the other leg end (the one that took off), which stays in the air.
    pub other_leg_end: Vec2,
}

/// Why a landing cannot be the book's (HGR4–5, HI4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandingViolation {
    /// The impulse would pull the leg end into the ground.
    NegativeNormalImpulse,
    /// The impulse lies outside the friction cone: the landing point slips.
    OutsideCone,
    /// The leg that took off is on or below the ground.
    OtherLegDown,
}

impl Landing {
    /// The book's assumptions at friction coefficient `mu`.
    pub fn check(&self, mu: f64) -> Result<(), LandingViolation> {
        if self.impulse.normal.is_nan() || self.impulse.normal <= 0.0 {
            Err(LandingViolation::NegativeNormalImpulse)
        } else if self.impulse.tangential.abs() > mu * self.impulse.normal {
            Err(LandingViolation::OutsideCone)
        } else if self.other_leg_end.y <= 0.0 {
            Err(LandingViolation::OtherLegDown)
        } else {
            Ok(())
        }
    }
}

impl Model {
    /// The landing map of book (3.98) at the pre-impact flight state `pre`.
    pub fn landing(&self, pre: &FlightState) -> Landing {
        let m = self.total_mass();
        let pose = Pose::new(&pre.q);
        let f2 = pose.jacobian(&(self.first_moments() / m - self.geometry.swing_foot));
        let a = self.flight_mass_matrix(&pre.q);
        let lhs = a + f2.transpose() * f2 * m;
        let rhs = a * pre.dq + f2.transpose() * pre.com_velocity * m;
        let rates = lhs
            .cholesky()
            .map(|c| c.solve(&rhs))
            .unwrap_or(Rates::repeat(f64::NAN));
        let com_velocity = f2 * rates;
        let impulse = (com_velocity - pre.com_velocity) * m;
        Landing {
            post: State::new(relabel(&pre.q), relabel(&rates)),
            rates_before_relabel: rates,
            impulse: Reaction {
                tangential: impulse.x,
                normal: impulse.y,
            },
            point: pre.leg_end_two(self),
            other_leg_end: pre.leg_end_one(self),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Config;

    /// A flight state just before leg end 2 lands: falling, moving forward, limbs swinging.
    fn pre_landing(model: &Model) -> FlightState {
        let q = Config::new(3.45, 2.95, -0.7, -0.1, 0.02);
        let dq = Rates::new(-0.8, 1.1, -0.6, 0.9, -0.4);
        let mut x = FlightState::from_stance(model, &State::new(q, dq), Vec2::zeros());
        x.com_velocity = Vec2::new(1.6, -0.7);
        // Put leg end 2 on the ground.
        let p2 = x.leg_end_two(model);
        x.com.y -= p2.y;
        x
    }

    /// Book (3.114): the angular momentum about the landing point is conserved through the
    /// impact, and the landing point is at rest after it.
    #[test]
    fn a_landing_conserves_angular_momentum_about_the_landing_point() {
        let model = Model::rabbit();
        let pre = pre_landing(&model);
        let landing = model.landing(&pre);
        let mid = FlightState {
            dq: landing.rates_before_relabel,
            com_velocity: pre.com_velocity + landing.impulse.as_vector() / model.total_mass(),
            ..pre
        };
        let v2 = mid.point_velocity(&model, &model.geometry.swing_foot);
        assert!(v2.norm() < 1e-12, "{v2}");
        let about = landing.point;
        let h = |x: &FlightState| {
            let foot = x.leg_end_one(&model);
            let foot_velocity = x.point_velocity(&model, &Default::default());
            model.angular_momentum(&x.pinned(), &foot, &foot_velocity, &about)
        };
        let (h_pre, h_post) = (h(&pre), h(&mid));
        assert!(
            (h_pre - h_post).abs() < 1e-10 * h_pre.abs(),
            "{h_pre} vs {h_post}"
        );
        // After relabelling, the stance state's own angular momentum about its foot is it.
        let pinned = model.angular_momentum(
            &landing.post,
            &Vec2::zeros(),
            &Vec2::zeros(),
            &Vec2::zeros(),
        );
        assert!(
            (pinned - h_post).abs() < 1e-10 * h_pre.abs(),
            "{pinned} vs {h_post}"
        );
        assert!(landing.impulse.normal > 0.0, "{:?}", landing.impulse);
        landing.check(0.6).unwrap();
    }

    /// (3.98) in the centre-of-mass coordinates equals the thesis' impact (2.19)–(2.20) in
    /// the coordinates of the foot that took off, with that foot moving: two derivations,
    /// one map.
    #[test]
    fn the_landing_equals_the_extended_models_impact_with_the_foot_moving() {
        let model = Model::rabbit();
        let pre = pre_landing(&model);
        let landing = model.landing(&pre);
        let v1 = pre.point_velocity(&model, &Default::default());
        let imp = model.impact_moving(&pre.pinned(), &v1);
        assert!(
            (imp.post.dq - landing.post.dq).norm() < 1e-10,
            "{} vs {}",
            imp.post.dq,
            landing.post.dq
        );
        assert!((imp.impulse.as_vector() - landing.impulse.as_vector()).norm() < 1e-9);
        assert!((imp.step - (landing.point - landing.other_leg_end)).norm() < 1e-12);
    }

    /// A landing that would need a pulling or sliding foot, or with the other foot on the
    /// ground, is refused.
    #[test]
    fn invalid_landings_are_named() {
        let model = Model::rabbit();
        let mut pre = pre_landing(&model);
        // Rising: the impulse would pull.
        pre.com_velocity.y = 0.7;
        let up = model.landing(&pre);
        assert!(up.check(0.6).is_err(), "{:?}", up.impulse);
        // Landing fast and steeply: the impulse leans past the cone (|F_T| = 1.1 F_N).
        let mut pre = pre_landing(&model);
        pre.com_velocity = Vec2::new(6.0, -2.0);
        assert_eq!(
            model.landing(&pre).check(0.6),
            Err(LandingViolation::OutsideCone)
        );
        // Both legs down.
        let mut pre = pre_landing(&model);
        pre.q[0] = pre.q[1];
        pre.q[2] = pre.q[3];
        let p2 = pre.leg_end_two(&model);
        pre.com.y -= p2.y;
        assert_eq!(
            model.landing(&pre).check(0.6),
            Err(LandingViolation::OtherLegDown)
        );
    }
}
