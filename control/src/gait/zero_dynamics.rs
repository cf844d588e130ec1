//! The hybrid zero dynamics of a gait (thesis 3.12–3.27 and 3.44–3.53, book 5.4–5.5): on the
//! zero-dynamics manifold Z the walker is a one-degree-of-freedom system in the phase θ and
//! the momentum σ conjugate to it,
//! `θ' = κ1(θ) σ`, `σ' = κ2(θ)` (3.24), with `κ1 = 1/I(θ)` (3.19, 3.25) and
//! `κ2 = m g x_cm(θ)` (3.23, 3.25), and each impact scales σ by δ_zero (3.27).
//!
//! Here σ is computed without the special coordinates of (3.13): with `θ = c q` and the body
//! coordinates `q_b = (q1..q4)`, the coordinate conjugate to θ at fixed q_b is `-q5`, so
//! `σ = ∂K/∂θ' = -(D q')_5`, minus the angular momentum about the stance foot; on Z,
//! `q' = λ(θ) θ'` with `λ = dq/dθ` along the constraints, hence `I(θ) = -(D λ)_5`. The torso
//! row of the dynamics has neither input nor friction, so `σ' = -G_5 ... = m g x_cm`.
//! δ_zero is `σ+ / σ-` of the full impact map (thesis 2.19–2.23) applied on Z.

use crate::gait::Gait;
use crate::gait::hzd::{conjugate_momentum, on_manifold};
use walker_physics::kinematics::Pose;
use walker_physics::{Model, State};

/// The zero dynamics of one gait on one model, sampled over a step.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroDynamics {
    pub theta_plus: f64,
    pub theta_minus: f64,
    /// Phase samples from θ+ to θ-.
    pub theta: Vec<f64>,
    /// Virtual inertia I(θ) (3.19).
    pub inertia: Vec<f64>,
    /// κ1 = 1/I (3.25).
    pub kappa1: Vec<f64>,
    /// κ2 = m g x_cm (3.25), N m.
    pub kappa2: Vec<f64>,
    /// V_zero(θ) = -∫_{θ+}^{θ} κ2/κ1 (3.46).
    pub v_zero: Vec<f64>,
    /// δ_zero² (3.27), the restricted map's slope.
    pub delta_zero_sq: f64,
    /// V_zero(θ-).
    pub v_zero_minus: f64,
    /// max V_zero over the step (3.52).
    pub v_zero_max: f64,
    /// ζ* = -V_zero(θ-) / (1 - δ²) (3.50), the fixed point of ρ.
    pub zeta_star: f64,
    /// ζ* > V_max / δ² (3.53): a step can be completed at the fixed point.
    pub exists: bool,
    /// 0 < δ² < 1 (3.51).
    pub stable: bool,
    /// Duration of a step on the periodic orbit, ∫ I/σ dθ (s), when it exists.
    pub step_time_s: Option<f64>,
}

impl ZeroDynamics {
    /// Samples the zero dynamics at `n` phases (n ≥ 3) and evaluates the restricted
    /// Poincaré map. Integrals by the trapezoidal rule.
    pub fn new(model: &Model, gait: &Gait, n: usize) -> ZeroDynamics {
        let n = n.max(3);
        let (tp, tm) = (gait.theta_plus, gait.theta_minus);
        let mg = model.total_mass() * model.params.gravity;
        let mut theta = Vec::with_capacity(n);
        let mut inertia = Vec::with_capacity(n);
        let mut kappa2 = Vec::with_capacity(n);
        for i in 0..n {
            let th = tp + (tm - tp) * i as f64 / (n - 1) as f64;
            let (q, lambda) = on_manifold(gait, th);
            let i_theta = -(model.mass_matrix(&q) * lambda)[4];
            let com = Pose::new(&q).position(model.first_moments()).x / model.total_mass();
            theta.push(th);
            inertia.push(i_theta);
            kappa2.push(mg * com);
        }
        let mut v_zero = vec![0.0; n];
        for i in 1..n {
            let d = theta[i] - theta[i - 1];
            v_zero[i] =
                v_zero[i - 1] - 0.5 * d * (inertia[i] * kappa2[i] + inertia[i - 1] * kappa2[i - 1]);
        }
        // δ_zero from the impact at θ- with θ' = 1 (σ is linear in θ').
        let (q_minus, lambda_minus) = on_manifold(gait, tm);
        let pre = State::new(q_minus, lambda_minus);
        let post = model.impact(&pre).post;
        let delta = conjugate_momentum(model, &post) / conjugate_momentum(model, &pre);
        let delta_zero_sq = delta * delta;
        let v_zero_minus = v_zero[n - 1];
        let v_zero_max = v_zero.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let zeta_star = -v_zero_minus / (1.0 - delta_zero_sq);
        let stable = delta_zero_sq > 0.0 && delta_zero_sq < 1.0;
        let exists = stable && zeta_star.is_finite() && zeta_star > v_zero_max / delta_zero_sq;
        // On the orbit ζ(θ) = δ² ζ* - V_zero(θ) and σ = sqrt(2 ζ); dt = I dθ / σ.
        let step_time_s = exists.then(|| {
            let rate =
                |i: usize| inertia[i] / (2.0 * (delta_zero_sq * zeta_star - v_zero[i])).sqrt();
            (1..n)
                .map(|i| 0.5 * (theta[i] - theta[i - 1]) * (rate(i) + rate(i - 1)))
                .sum()
        });
        ZeroDynamics {
            theta_plus: tp,
            theta_minus: tm,
            kappa1: inertia.iter().map(|i| 1.0 / i).collect(),
            theta,
            inertia,
            kappa2,
            v_zero,
            delta_zero_sq,
            v_zero_minus,
            v_zero_max,
            zeta_star,
            exists,
            stable,
            step_time_s,
        }
    }

    /// The restricted Poincaré map ρ(ζ) = δ² ζ - V_zero(θ-) (3.49).
    pub fn rho(&self, zeta: f64) -> f64 {
        self.delta_zero_sq * zeta - self.v_zero_minus
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On Z the phase is θ and the outputs vanish.
    #[test]
    fn manifold_points_satisfy_the_constraints() {
        let g = Gait::thesis();
        for th in [g.theta_plus, -3.1, g.theta_minus] {
            let (q, l) = on_manifold(&g, th);
            assert!((crate::gait::phase(&q) - th).abs() < 1e-12);
            assert!((crate::gait::phase_rate(&l) - 1.0).abs() < 1e-12);
            let out = crate::gait::hzd::Outputs::new(&g, &State::new(q, l));
            assert!(out.y.norm() < 1e-12 && out.dy.norm() < 1e-12);
        }
    }

    /// σ' = κ2 along the zero dynamics: check σ = I θ' and σ' = m g x_cm against the
    /// closed-loop plant driven by u* (3.5) on Z.
    #[test]
    fn conjugate_momentum_obeys_the_zero_dynamics() {
        let m = Model::rabbit();
        let g = Gait::thesis();
        let zd = ZeroDynamics::new(&m, &g, 201);
        let k = 100;
        let (q, l) = on_manifold(&g, zd.theta[k]);
        let x = State::new(q, l * 1.3);
        assert!((conjugate_momentum(&m, &x) - zd.inertia[k] * 1.3).abs() < 1e-10);
        let u = crate::gait::hzd::OutputDynamics::new(&m, &g, &x).u_star();
        let ddq = m.forward_dynamics(&x, &u, None);
        let sigma_dot = -(m.mass_matrix(&q) * ddq + m.coriolis(&q, &x.dq) * x.dq)[4];
        assert!(
            (sigma_dot - zd.kappa2[k]).abs() < 1e-8 * zd.kappa2[k].abs().max(1.0),
            "{sigma_dot} vs {}",
            zd.kappa2[k]
        );
    }
}
