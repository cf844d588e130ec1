//! The unpinned (n + 2)-DOF model `q_e = (q; p_e)`, `p_e` the stance-foot position
//! (thesis 2.15, Appendix A.2; book 3.14), and the stance ground reaction force it yields
//! (thesis 3.55).

use crate::dynamics::Model;
use crate::kinematics::{self, Pose};
use crate::state::{Rates, State, Torques, Vec2};
use nalgebra::{SMatrix, SVector};

/// 7x7 matrices and 7-vectors over `q_e = (q1..q5, p_e^h, p_e^v)`.
pub type Mat7 = SMatrix<f64, 7, 7>;
pub type Vec7 = SVector<f64, 7>;

/// A ground reaction force at a foot: tangential (forward) and normal (up) components.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reaction {
    /// N, along +x
    pub tangential: f64,
    /// N, along +y
    pub normal: f64,
}

impl Reaction {
    /// `|F_T / F_N|`, the friction coefficient the contact needs (infinite if F_N <= 0).
    pub fn friction_ratio(&self) -> f64 {
        if self.normal > 0.0 {
            (self.tangential / self.normal).abs()
        } else {
            f64::INFINITY
        }
    }

    pub fn as_vector(&self) -> Vec2 {
        Vec2::new(self.tangential, self.normal)
    }
}

impl Model {
    /// `S = sum_b m_b dp_b/dq` (2x5): the coupling block of `D_e` between q and `p_e`.
    pub(crate) fn momentum_jacobian(&self, pose: &Pose) -> SMatrix<f64, 2, 5> {
        pose.jacobian(self.first_moments())
    }

    /// Extended mass-inertia matrix `D_e = [D S^T; S m I]` (thesis 2.15).
    pub fn extended_mass_matrix(&self, x: &State) -> Mat7 {
        let t = self.terms(x);
        let s = self.momentum_jacobian(&t.pose);
        let mut de = Mat7::zeros();
        de.fixed_view_mut::<5, 5>(0, 0).copy_from(&t.d);
        de.fixed_view_mut::<2, 5>(5, 0).copy_from(&s);
        de.fixed_view_mut::<5, 2>(0, 5).copy_from(&s.transpose());
        let m = self.total_mass();
        de[(5, 5)] = m;
        de[(6, 6)] = m;
        de
    }

    /// Stance-foot reaction `F1` of thesis (3.55) with the 7-DOF model at `p_e' = 0`:
    /// `F1 = (J De^-1 J^T)^-1 J De^-1 (Ce qe' + Ge - Gamma_e)`, `J = [0_{2x5} I_2]`, where
    /// `Gamma_e` holds the inputs, the joint friction and the force on the torso.
    pub fn ground_reaction(&self, x: &State, u: &Torques, f_torso: Option<&Vec2>) -> Reaction {
        let t = self.terms(x);
        let de = self.extended_mass_matrix(x);
        let dth = kinematics::absolute_rates(&x.dq);
        let mu = self.first_moments();
        // Ce qe' at p_e' = 0: the q rows are C q'; the p_e rows are (dS/dt) q'.
        let w2 = dth.component_mul(&dth).component_mul(mu);
        let mut bias = Vec7::zeros();
        bias.fixed_rows_mut::<5>(0)
            .copy_from(&(t.c_dq + t.g + t.f_dq - Model::input(u)));
        bias[5] = -w2.dot(&t.pose.cos);
        bias[6] = -w2.dot(&t.pose.sin) + self.total_mass() * self.params.gravity;
        if let Some(f) = f_torso {
            let jt = self.torso_force(&t.pose, f);
            for k in 0..5 {
                bias[k] -= jt[k];
            }
            bias[5] -= f.x;
            bias[6] -= f.y;
        }
        let lu = de.lu();
        let (Some(de_inv_bias), Some(de_inv_jt)) = (
            lu.solve(&bias),
            lu.solve(&SMatrix::<f64, 7, 2>::from_fn(|i, j| {
                if i == j + 5 { 1.0 } else { 0.0 }
            })),
        ) else {
            return Reaction {
                tangential: f64::NAN,
                normal: f64::NAN,
            };
        };
        let jdj: SMatrix<f64, 2, 2> = de_inv_jt.fixed_rows::<2>(5).into_owned();
        let rhs = de_inv_bias.fixed_rows::<2>(5).into_owned();
        let f1 = jdj.lu().solve(&rhs).unwrap_or(Vec2::repeat(f64::NAN));
        Reaction {
            tangential: f1.x,
            normal: f1.y,
        }
    }

    /// The same reaction from Newton's law for the whole walker, given the pinned
    /// acceleration `q''`: `F1 = d/dt(m v_com) - m g - f`, `f` the sum of the external forces. Cheap, used in the
    /// simulation loop; equal to (3.55) (tested).
    pub fn ground_reaction_from_acceleration(
        &self,
        pose: &Pose,
        dq: &Rates,
        ddq: &Rates,
        external: Option<&Vec2>,
    ) -> Reaction {
        let mut f = self.momentum_rate(pose, dq, ddq);
        f.y += self.total_mass() * self.params.gravity;
        if let Some(ft) = external {
            f -= ft;
        }
        Reaction {
            tangential: f.x,
            normal: f.y,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Config;

    #[test]
    fn thesis_3_55_equals_newtons_law_on_the_centre_of_mass() {
        let m = Model::rabbit();
        let x = State::new(
            Config::new(2.9195, 3.5369, -0.1483, -0.3626, 0.0147),
            Rates::new(-0.2077, -0.1565, -0.2521, 0.2285, -0.8486),
        );
        let u = Torques::new(20.0, -30.0, 15.0, -5.0);
        let f = Vec2::new(40.0, 0.0);
        let a = m.ground_reaction(&x, &u, Some(&f));
        let ddq = m.forward_dynamics(&x, &u, Some(&f));
        let b = m.ground_reaction_from_acceleration(&Pose::new(&x.q), &x.dq, &ddq, Some(&f));
        assert!((a.tangential - b.tangential).abs() < 1e-9, "{a:?} {b:?}");
        assert!((a.normal - b.normal).abs() < 1e-9, "{a:?} {b:?}");
        // Standing still the stance leg carries the weight.
        let rest = State::new(
            Config::new(std::f64::consts::PI, std::f64::consts::PI, 0.0, 0.0, 0.0),
            Rates::zeros(),
        );
        let r = m.ground_reaction(&rest, &Torques::zeros(), None);
        let ddq = m.forward_dynamics(&rest, &Torques::zeros(), None);
        assert!(ddq.norm() < 1e-9, "upright equilibrium");
        assert!((r.normal - 32.0 * 9.81).abs() < 1e-9 && r.tangential.abs() < 1e-9);
    }
}
