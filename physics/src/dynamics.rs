//! The pinned (stance-foot) Lagrangian dynamics in closed form, thesis (2.8)–(2.14):
//! `D(q) q'' + C(q, q') q' + G(q) + F q' = B u + J_ext(q)^T f_ext`.
//!
//! With absolute link angles `th = A q + pi/2` every link point is `sum_j w_j e(th_j)`
//! (see [`crate::kinematics`]), so the kinetic energy is
//! `K = 1/2 th'^T Dth(th) th'` with `Dth_ij = M_ij cos(th_i - th_j) + delta_ij I_i` and the
//! constant mass-moment matrix `M_ij = sum_b m_b w_bi w_bj`. Then
//! - `D = A^T Dth A` (thesis 2.9),
//! - `C = A^T Cth A` with `Cth_ij = M_ij sin(th_i - th_j) th'_j`, which *is* the Christoffel
//!   form (thesis 2.11) in absolute angles, and Christoffel matrices transform as tensors under
//!   the linear change of coordinates `th = A q` (checked against a finite-difference
//!   Christoffel evaluation in the tests),
//! - `G = A^T Gth` with `Gth_j = g mu_j cos th_j`, `mu_j = sum_b m_b w_bj` (thesis 2.10).
//!
//! D depends only on angle differences, hence only on q1..q4 (q5 is cyclic).

use crate::disturbance::External;
use crate::kinematics::{self, Geometry, Link, Pose, Weights, to_absolute, to_relative};
use crate::linalg::Cholesky5;
use crate::params::{Params, ParamsError};
use crate::state::{Config, Mat5, Rates, State, Torques, Vec2};
use nalgebra::SMatrix;

/// An immutable walker model: its parameters and the constants derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub params: Params,
    pub geometry: Geometry,
    /// `M_ij = sum_b m_b w_bi w_bj` over link centres of mass.
    mass_moments: Mat5,
    /// `mu_j = sum_b m_b w_bj`.
    first_moments: Weights,
    /// `M_ij - mu_i mu_j / m`: the mass moments about the total centre of mass, which make
    /// the flight phase's mass matrix (book 3.81).
    centroidal_moments: Mat5,
    /// Link inertias about their centres of mass, absolute-angle order.
    inertia: Weights,
    /// `A` of `th = A q + pi/2`.
    angle_map: Mat5,
    /// Viscous friction on q1..q4: `F = diag(bH, bH, bK, bK, 0)`.
    friction: Weights,
}

/// Everything the stance dynamics needs at one state, computed once.
#[derive(Debug, Clone, Copy)]
pub struct Terms {
    pub pose: Pose,
    /// Mass-inertia matrix D(q), thesis (2.9).
    pub d: Mat5,
    /// Coriolis-centrifugal vector C(q, q') q', thesis (2.11).
    pub c_dq: Rates,
    /// Gravity vector G(q), thesis (2.10).
    pub g: Rates,
    /// Viscous friction F q'.
    pub f_dq: Rates,
}

impl Model {
    /// Builds the model after validating the parameters.
    pub fn new(params: Params) -> Result<Model, ParamsError> {
        params.validate()?;
        let geometry = Geometry::new(&params);
        let mut mass_moments = Mat5::zeros();
        for b in 0..5 {
            let w = geometry.com[b];
            mass_moments += w * w.transpose() * geometry.mass[b];
        }
        let first_moments = geometry.first_moments();
        let centroidal_moments =
            mass_moments - first_moments * first_moments.transpose() / geometry.total_mass();
        let inertia = Weights::from_column_slice(&geometry.inertia);
        let (bh, bk) = (params.friction.hip, params.friction.knee);
        Ok(Model {
            params,
            geometry,
            mass_moments,
            first_moments,
            centroidal_moments,
            inertia,
            angle_map: kinematics::angle_map(),
            friction: Weights::new(bh, bh, bk, bk, 0.0),
        })
    }

    /// RABBIT of thesis Table 2.1.
    pub fn rabbit() -> Model {
        Model::new(Params::RABBIT).expect("Table 2.1 parameters are valid")
    }

    pub fn total_mass(&self) -> f64 {
        self.geometry.total_mass()
    }

    /// `mu_j = sum_b m_b w_bj`: the total centre of mass times the total mass is
    /// `sum_j mu_j e(th_j)`.
    pub fn first_moments(&self) -> &Weights {
        &self.first_moments
    }

    /// `A` of `th = A q + pi/2`.
    pub fn angle_map(&self) -> &Mat5 {
        &self.angle_map
    }

    /// Mass-inertia matrix in absolute angles, `Dth_ij = M_ij cos(th_i - th_j) + delta_ij I_i`.
    fn inertia_absolute(&self, pose: &Pose) -> Mat5 {
        let (c, s) = (&pose.cos, &pose.sin);
        Mat5::from_fn(|i, j| {
            let cos_ij = c[i] * c[j] + s[i] * s[j];
            self.mass_moments[(i, j)] * cos_ij + if i == j { self.inertia[i] } else { 0.0 }
        })
    }

    /// `Cth(th, th')` with `Cth_ij = M_ij sin(th_i - th_j) th'_j` (Christoffel form).
    fn coriolis_absolute(&self, pose: &Pose, dth: &Weights) -> Mat5 {
        let (c, s) = (&pose.cos, &pose.sin);
        Mat5::from_fn(|i, j| self.mass_moments[(i, j)] * (s[i] * c[j] - c[i] * s[j]) * dth[j])
    }

    /// D(q), thesis (2.9): `A^T Dth A`.
    pub fn mass_matrix(&self, q: &Config) -> Mat5 {
        let a = &self.angle_map;
        a.transpose() * self.inertia_absolute(&Pose::new(q)) * a
    }

    /// C(q, q') of thesis (2.11): `A^T Cth A`.
    pub fn coriolis(&self, q: &Config, dq: &Rates) -> Mat5 {
        let a = &self.angle_map;
        let dth = kinematics::absolute_rates(dq);
        a.transpose() * self.coriolis_absolute(&Pose::new(q), &dth) * a
    }

    /// G(q) = dV/dq, thesis (2.10).
    pub fn gravity(&self, q: &Config) -> Rates {
        self.gravity_at(&Pose::new(q))
    }

    fn gravity_at(&self, pose: &Pose) -> Rates {
        let gth = self.first_moments.component_mul(&pose.cos) * self.params.gravity;
        kinematics::pull_back(&gth)
    }

    /// Viscous joint friction `F q'` (acts on the relative joint rates q1'..q4').
    pub fn friction(&self, dq: &Rates) -> Rates {
        self.friction.component_mul(dq)
    }

    /// The input matrix `B = [I4; 0]` of thesis (2.12) applied to `u`.
    pub fn input(u: &Torques) -> Rates {
        Rates::new(u[0], u[1], u[2], u[3], 0.0)
    }

    /// The input matrix `B = [I4; 0]` of thesis (2.12).
    pub fn input_matrix() -> SMatrix<f64, 5, 4> {
        SMatrix::<f64, 5, 4>::identity()
    }

    /// D, C q', G and F q' at one state, sharing the trigonometry.
    pub fn terms(&self, x: &State) -> Terms {
        let pose = Pose::new(&x.q);
        let a = &self.angle_map;
        let dth = kinematics::absolute_rates(&x.dq);
        let d = a.transpose() * self.inertia_absolute(&pose) * a;
        let c_abs = self.coriolis_absolute(&pose, &dth);
        let c_dq = kinematics::pull_back(&(c_abs * dth));
        Terms {
            pose,
            d,
            c_dq,
            g: self.gravity_at(&pose),
            f_dq: self.friction(&x.dq),
        }
    }

    /// Generalised force of a force `f` acting at the torso centre of mass: `J^T f`.
    pub fn torso_force(&self, pose: &Pose, f: &Vec2) -> Rates {
        pose.jacobian(&self.geometry.com[Link::Torso as usize])
            .transpose()
            * f
    }

    /// The stance dynamics at `x` in absolute angles (pose, `Dth`, bias), not factorised.
    pub fn absolute_terms(&self, x: &State) -> AbsoluteTerms {
        self.absolute_terms_at(Pose::new(&x.q), x)
    }

    /// [`Model::absolute_terms`] with the pose of `x.q` already evaluated.
    pub fn absolute_terms_at(&self, pose: Pose, x: &State) -> AbsoluteTerms {
        self.absolute_terms_of(pose, x, &self.mass_moments, self.params.gravity)
    }

    /// The absolute-angle terms for the mass moments `moments` and gravity `gravity`: the
    /// stance's (`M`, g) and the flight's about the centre of mass (`M - mu mu^T / m`, 0).
    pub(crate) fn absolute_terms_of(
        &self,
        pose: Pose,
        x: &State,
        moments: &Mat5,
        gravity: f64,
    ) -> AbsoluteTerms {
        let dth = kinematics::absolute_rates(&x.dq);
        let (c, s) = (&pose.cos, &pose.sin);
        // Dth_ij = M_ij cos(th_i - th_j) + delta_ij I_i, and the bias Cth th' + Gth with
        // (Cth th')_i = sum_j M_ij sin(th_i - th_j) th'_j^2: each pair i < j once.
        let w2 = dth.component_mul(&dth);
        let mut inertia = Mat5::zeros();
        let mut bias = self.first_moments.component_mul(c) * gravity;
        for i in 0..5 {
            inertia[(i, i)] = moments[(i, i)] + self.inertia[i];
            for j in i + 1..5 {
                let m = moments[(i, j)];
                let cos_ij = c[i] * c[j] + s[i] * s[j];
                let sin_ij = s[i] * c[j] - c[i] * s[j];
                inertia[(i, j)] = m * cos_ij;
                inertia[(j, i)] = m * cos_ij;
                bias[i] += m * sin_ij * w2[j];
                bias[j] -= m * sin_ij * w2[i];
            }
        }
        AbsoluteTerms {
            pose,
            inertia,
            bias,
            friction: self.friction(&x.dq),
        }
    }

    /// The mass moments about the centre of mass, `M - mu mu^T / m` (book 3.81).
    pub(crate) fn centroidal_moments(&self) -> &Mat5 {
        &self.centroidal_moments
    }

    /// The stance dynamics at `x`, factorised once: accelerations for any generalised force.
    pub fn stance(&self, x: &State) -> Stance {
        self.stance_at(Pose::new(&x.q), x)
    }

    /// [`Model::stance`] with the pose of `x.q` already evaluated.
    pub fn stance_at(&self, pose: Pose, x: &State) -> Stance {
        Stance::from_terms(self.absolute_terms_at(pose, x))
    }

    /// Forward dynamics of the pinned model, thesis (2.13)–(2.14) with friction and an
    /// optional force at the torso centre of mass: `q'' = D^-1 (B u + J^T f - C q' - G - F q')`.
    pub fn forward_dynamics(&self, x: &State, u: &Torques, f_torso: Option<&Vec2>) -> Rates {
        self.accelerate(&self.stance(x), u, f_torso)
    }

    /// Forward dynamics from an already evaluated [`Stance`].
    pub fn accelerate(&self, st: &Stance, u: &Torques, f_torso: Option<&Vec2>) -> Rates {
        let ext = f_torso.map(|&torso| External {
            torso,
            hip: Vec2::zeros(),
        });
        self.accelerate_external(st, u, ext.as_ref())
    }

    /// [`Model::accelerate`] with forces at the torso's centre of mass and at the hip: each
    /// adds `J_p^T f` on the absolute angles, `J_p` the point's Jacobian (thesis 2.12).
    pub fn accelerate_external(&self, st: &Stance, u: &Torques, ext: Option<&External>) -> Rates {
        let forces = ext.map(|e| self.external_points(e));
        let force = self.absolute_force(&st.terms, u, forces.as_ref().map_or(&[], |f| &f[..]));
        st.accelerate_absolute(&force)
    }

    /// The points (weights) and forces of an [`External`]: the torso's centre of mass, the hip.
    pub(crate) fn external_points(&self, e: &External) -> [(Weights, Vec2); 2] {
        [
            (self.geometry.com[Link::Torso as usize], e.torso),
            (self.geometry.hip, e.hip),
        ]
    }

    /// The generalised force on the absolute angles: the inputs less the joint friction, and
    /// `J_p^T f` of each force `f` at a point of weights `w` (thesis 2.12), the weights taken
    /// from the origin of the coordinates (the stance foot; in flight the centre of mass).
    pub(crate) fn absolute_force(
        &self,
        terms: &AbsoluteTerms,
        u: &Torques,
        forces: &[(Weights, Vec2)],
    ) -> Weights {
        let mut force = to_absolute(&(Self::input(u) - terms.friction));
        let (c, s) = (&terms.pose.cos, &terms.pose.sin);
        for (w, f) in forces {
            if *f != Vec2::zeros() {
                force += Weights::from_fn(|j, _| w[j] * (-s[j] * f.x + c[j] * f.y));
            }
        }
        force
    }

    /// [`Model::forward_dynamics`] with forces at the torso and the hip.
    pub fn forward_dynamics_external(
        &self,
        x: &State,
        u: &Torques,
        ext: Option<&External>,
    ) -> Rates {
        self.accelerate_external(&self.stance(x), u, ext)
    }

    /// The right-hand side of the stance ODE as one vector `(q, q')` (for the integrators).
    pub fn stance_derivative(
        &self,
        v: &nalgebra::SVector<f64, 10>,
        u: &Torques,
        ext: Option<&External>,
    ) -> nalgebra::SVector<f64, 10> {
        let s = State::from_vector(v);
        let acc = self.forward_dynamics_external(&s, u, ext);
        let mut d = nalgebra::SVector::<f64, 10>::zeros();
        d.fixed_rows_mut::<5>(0).copy_from(&s.dq);
        d.fixed_rows_mut::<5>(5).copy_from(&acc);
        d
    }

    /// Kinetic energy `1/2 q'^T D q'`, thesis (2.9).
    pub fn kinetic_energy(&self, x: &State) -> f64 {
        0.5 * x.dq.dot(&(self.mass_matrix(&x.q) * x.dq))
    }

    /// Potential energy `g sum_b m_b y_b`, stance foot at height zero.
    pub fn potential_energy(&self, q: &Config) -> f64 {
        self.params.gravity * self.first_moments.dot(&Pose::new(q).sin)
    }

    /// Total mechanical energy.
    pub fn energy(&self, x: &State) -> f64 {
        self.kinetic_energy(x) + self.potential_energy(&x.q)
    }

    /// Power dissipated by the viscous joint friction, `q'^T F q'` (W).
    pub fn friction_power(&self, dq: &Rates) -> f64 {
        dq.iter()
            .zip(self.friction.iter())
            .map(|(v, b)| b * v * v)
            .sum()
    }

    /// Acceleration of the total centre of mass times the total mass,
    /// `sum_j mu_j (th''_j e_perp(th_j) - th'_j^2 e(th_j))`.
    pub fn momentum_rate(&self, pose: &Pose, dq: &Rates, ddq: &Rates) -> Vec2 {
        let dth = kinematics::absolute_rates(dq);
        let ddth = kinematics::absolute_rates(ddq);
        let mu = &self.first_moments;
        let (c, s) = (&pose.cos, &pose.sin);
        let mut p = Vec2::zeros();
        for j in 0..5 {
            let w2 = dth[j] * dth[j];
            p.x += mu[j] * (-s[j] * ddth[j] - c[j] * w2);
            p.y += mu[j] * (c[j] * ddth[j] - s[j] * w2);
        }
        p
    }

    /// Angular momentum about the point `about` (book 3.36), with the stance foot at `foot`
    /// moving at `foot_velocity` (zero in stance; non-zero just after an impact).
    pub fn angular_momentum(
        &self,
        x: &State,
        foot: &Vec2,
        foot_velocity: &Vec2,
        about: &Vec2,
    ) -> f64 {
        let pose = Pose::new(&x.q);
        let dth = kinematics::absolute_rates(&x.dq);
        (0..5)
            .map(|b| {
                let w = &self.geometry.com[b];
                let r = pose.position(w) + foot - about;
                let v = pose.velocity(w, &x.dq) + foot_velocity;
                self.geometry.mass[b] * kinematics::cross(&r, &v) + self.inertia[b] * dth[b]
            })
            .sum()
    }
}

/// Solves `D x = b` for a symmetric positive-definite D by Cholesky; falls back to LU (and
/// then NaN, which the simulator reports as `diverged`) if D is not positive definite.
pub fn solve_spd(d: &Mat5, b: &Rates) -> Rates {
    match d.cholesky() {
        Some(ch) => ch.solve(b),
        None => d.lu().solve(b).unwrap_or(Rates::repeat(f64::NAN)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matrix_is_independent_of_torso_angle() {
        let m = Model::rabbit();
        let q = Config::new(3.0, 3.4, -0.2, -0.4, 0.0);
        let mut q2 = q;
        q2[4] = 1.3;
        assert!((m.mass_matrix(&q) - m.mass_matrix(&q2)).norm() < 1e-12);
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let m = Model::rabbit();
        let q = Config::new(2.9, 3.6, -0.3, -0.2, 0.1);
        let g = m.gravity(&q);
        for k in 0..5 {
            let h = 1e-6;
            let mut qp = q;
            let mut qm = q;
            qp[k] += h;
            qm[k] -= h;
            let fd = (m.potential_energy(&qp) - m.potential_energy(&qm)) / (2.0 * h);
            assert!((g[k] - fd).abs() < 1e-6, "G[{k}] = {} vs {fd}", g[k]);
        }
    }

    #[test]
    fn torso_com_force_is_virtual_work() {
        // A force at the torso COM does the same work as J^T f on any virtual displacement.
        let m = Model::rabbit();
        let x = State::new(
            Config::new(3.0, 3.4, -0.2, -0.4, 0.05),
            Rates::new(0.1, -0.2, 0.3, 0.4, -0.5),
        );
        let pose = Pose::new(&x.q);
        let f = Vec2::new(40.0, -3.0);
        let v = pose.velocity(&m.geometry.com[Link::Torso as usize], &x.dq);
        assert!((m.torso_force(&pose, &f).dot(&x.dq) - f.dot(&v)).abs() < 1e-12);
    }
}

/// The stance dynamics at one state in absolute link angles, where the mass matrix is
/// `Dth = A^-T D A^-1` and the Coriolis and gravity terms are a few products (module docs).
#[derive(Debug, Clone, Copy)]
pub struct AbsoluteTerms {
    pub pose: Pose,
    /// `Dth`.
    pub inertia: Mat5,
    /// `Cth th' + Gth`.
    pub bias: Weights,
    /// `F q'`.
    pub friction: Rates,
}

impl AbsoluteTerms {
    /// Inverse dynamics without friction: `D q'' + C q' + G = A^T (Dth A q'' + Cth th' + Gth)`.
    pub fn generalized_force(&self, ddq: &Rates) -> Rates {
        kinematics::pull_back(&(self.inertia * kinematics::absolute_rates(ddq) + self.bias))
    }

    /// Row 5 of D (the unactuated torso row): `1^T Dth A`.
    pub fn unactuated_mass_row(&self) -> Rates {
        let ones = Weights::repeat(1.0);
        kinematics::pull_back(&(self.inertia.transpose() * ones))
    }

    /// `(C q' + G)_5`, the torso row of the bias: `1^T (Cth th' + Gth)`.
    pub fn unactuated_bias(&self) -> f64 {
        self.bias.sum()
    }
}

/// [`AbsoluteTerms`] with `Dth` factorised: accelerations for any generalised force, mapped
/// back to q.
#[derive(Debug, Clone)]
pub struct Stance {
    pub terms: AbsoluteTerms,
    chol: Option<Cholesky5>,
}

impl Stance {
    /// Factorises `terms` (the stance's or the flight's).
    pub(crate) fn from_terms(terms: AbsoluteTerms) -> Stance {
        Stance {
            chol: Cholesky5::new(&terms.inertia),
            terms,
        }
    }

    pub(crate) fn accelerate_absolute(&self, force: &Weights) -> Rates {
        match &self.chol {
            Some(ch) => to_relative(&ch.solve(&(force - self.terms.bias))),
            None => Rates::repeat(f64::NAN),
        }
    }

    /// `q'' = D^-1 (tau - C q' - G)` for a generalised force `tau` on q (friction not included).
    pub fn acceleration(&self, tau: &Rates) -> Rates {
        self.accelerate_absolute(&to_absolute(tau))
    }

    /// `D^-1 b`, without the Coriolis and gravity terms.
    pub fn solve(&self, b: &Rates) -> Rates {
        match &self.chol {
            Some(ch) => to_relative(&ch.solve(&to_absolute(b))),
            None => Rates::repeat(f64::NAN),
        }
    }

    /// `D^-1 B`, thesis (2.13): the accelerations per unit torque of each actuated joint
    /// (q1..q4), one column each; the input matrix of the decoupling matrix (3.70) and of the
    /// predictive controllers' linearisation (4.4).
    pub fn input_response(&self) -> nalgebra::SMatrix<f64, 5, 4> {
        let mut d_inv_b = nalgebra::SMatrix::<f64, 5, 4>::zeros();
        for j in 0..4 {
            d_inv_b.set_column(j, &self.solve(&Rates::ith(j, 1.0)));
        }
        d_inv_b
    }
}
