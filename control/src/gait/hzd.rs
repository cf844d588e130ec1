//! Virtual constraints and their input-output linearisation, thesis (3.1)–(3.5), book (5.4).
//!
//! Output `y = h(q) = H0 q - hd(s(theta(q)))` with `H0 = [I4 0]` (3.3), the Bézier `hd` of
//! the gait (3.30) and the phase `theta = c q` (3.2). Differentiating twice along the stance
//! dynamics (with the viscous friction in the drift, as the thesis folds it into C):
//! `y'' = Lf²h + LgLfh u` (3.4), where with `H = dh/dq = H0 - hd'(s) c / (theta- - theta+)`
//! - `LgLfh = H D^-1 B` (the decoupling matrix),
//! - `Lf²h = H D^-1 (-C q' - G - F q') - hd''(s) s'^2`.

use crate::gait::bezier;
use crate::gait::{Gait, phase, phase_rate};
use nalgebra::{SMatrix, SVector};
use walker_physics::{Config, Model, Rates, State, Torques};

/// The outputs at one state: what the virtual constraints say without the dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// Phase `theta = c q`.
    pub theta: f64,
    /// Normalised phase `s` (3.29).
    pub s: f64,
    /// `y = H0 q - hd(s)`.
    pub y: SVector<f64, 4>,
    /// `y' = H q'`.
    pub dy: SVector<f64, 4>,
    /// `H = dh/dq = H0 - hd'(s) c / (theta- - theta+)`.
    pub h: SMatrix<f64, 4, 5>,
    /// `hd''(s) s'^2`: with it, `y'' = H q'' - hd''(s) s'^2`.
    pub curvature: SVector<f64, 4>,
}

impl Outputs {
    pub fn new(gait: &Gait, x: &State) -> Outputs {
        let span = gait.phase_span();
        let theta = phase(&x.q);
        let s = gait.normalised_phase(theta);
        let ds = phase_rate(&x.dq) / span;
        let hd = gait.constraint(s);
        let c = SMatrix::<f64, 1, 5>::new(-1.0, 0.0, -0.5, 0.0, -1.0);
        let h = Model::input_matrix().transpose() - hd.d1 * c / span;
        Outputs {
            theta,
            s,
            y: x.q.fixed_rows::<4>(0) - hd.value,
            dy: h * x.dq,
            h,
            curvature: hd.d2 * (ds * ds),
        }
    }
}

/// The outputs and their Lie derivatives at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputDynamics {
    pub outputs: Outputs,
    /// `Lf²h(q, q')`.
    pub lf2h: SVector<f64, 4>,
    /// Decoupling matrix `LgLfh(q)`.
    pub decoupling: SMatrix<f64, 4, 4>,
}

impl OutputDynamics {
    /// Evaluates the outputs of `gait` on the controller's `model` at `x`.
    pub fn new(model: &Model, gait: &Gait, x: &State) -> OutputDynamics {
        let outputs = Outputs::new(gait, x);
        let st = model.stance(x);
        let drift = st.acceleration(&(-st.terms.friction));
        let d_inv_b = st.input_response();
        OutputDynamics {
            lf2h: outputs.h * drift - outputs.curvature,
            decoupling: outputs.h * d_inv_b,
            outputs,
        }
    }

    /// `u = (LgLfh)^-1 (v - Lf²h)`: the input that gives `y'' = v` (thesis 3.70–3.71).
    pub fn input_for(&self, v: &SVector<f64, 4>) -> Torques {
        self.decoupling
            .lu()
            .solve(&(v - self.lf2h))
            .unwrap_or(Torques::repeat(f64::NAN))
    }

    /// `u* = -(LgLfh)^-1 Lf²h`, the input that keeps the zero-dynamics manifold invariant (3.5).
    pub fn u_star(&self) -> Torques {
        self.input_for(&SVector::<f64, 4>::zeros())
    }
}

/// σ = -(D q')_5, the momentum conjugate to θ (minus the angular momentum about the stance foot).
pub fn conjugate_momentum(model: &Model, x: &State) -> f64 {
    -(model.mass_matrix(&x.q) * x.dq)[4]
}

/// A point of Z at phase θ: the configuration and `λ = dq/dθ`.
pub fn on_manifold(gait: &Gait, theta: f64) -> (Config, Rates) {
    let span = gait.phase_span();
    let hd = bezier::evaluate(&gait.alpha, gait.normalised_phase(theta));
    let qb = hd.value;
    let dqb = hd.d1 / span;
    let q5 = crate::gait::torso_for_phase(theta, qb.as_slice());
    let dq5 = crate::gait::torso_for_phase(1.0, dqb.as_slice());
    (
        Config::new(qb[0], qb[1], qb[2], qb[3], q5),
        Rates::new(dqb[0], dqb[1], dqb[2], dqb[3], dq5),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use walker_physics::Rates;

    /// Applying u = input_for(v) to the plant gives y'' = v (checked by finite differences of
    /// y' along the true dynamics).
    #[test]
    fn input_output_linearisation_is_exact() {
        let m = Model::rabbit();
        let g = Gait::thesis();
        let x = State::new(
            walker_physics::Config::new(3.4, 3.0, -0.35, -0.3, 0.02),
            Rates::new(-0.8, 1.5, 0.3, -1.0, -0.6),
        );
        let v = SVector::<f64, 4>::new(1.0, -2.0, 3.0, 0.5);
        let od = OutputDynamics::new(&m, &g, &x);
        let u = od.input_for(&v);
        let ddq = m.forward_dynamics(&x, &u, None);
        let h = 1e-6;
        let step = |sign: f64| {
            let xs = State::new(
                x.q + x.dq * (sign * h) + ddq * (0.5 * h * h),
                x.dq + ddq * (sign * h),
            );
            OutputDynamics::new(&m, &g, &xs).outputs.dy
        };
        let ddy = (step(1.0) - step(-1.0)) / (2.0 * h);
        assert!((ddy - v).norm() < 1e-5, "y'' = {ddy}, v = {v}");
    }
}
