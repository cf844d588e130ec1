//! The controller of walking with feet (book §10.3, §11.2): computed torque plus PD on the
//! outputs of the stance foot's phase, with the stance ankle's torque chosen by a law of
//! its own while the foot is flat.
//! - **Roll** (10.42): six outputs, six torques, `y'' = −K_P y − K_D y'` exactly.
//! - **Flat** (10.47): five outputs; the ankle torque `u_A` is given first, by
//!   - the convergence-rate law (10.74), `u_A = −κ_2a + κ_1a (k_a (ζ_a − ζ_a*) + ζ_a*')`
//!     (our `u_A` is the torque on the stance ankle's coordinate, so `κ_2a = −G_ankle`,
//!     `κ_1a = 1 / I_a(θ_a)` taken on the manifold), or
//!   - potential-energy shaping (§10.4.2), `u_A(θ_a)` given by the gait, or
//!   - FRI tracking (11.8): the `u_A` that puts the FRI (10.24) at `p_FRI^d(θ_a)`; the FRI
//!     is affine in `u_A` once the other torques follow (10.47), which is what (11.8)
//!     writes as `γ_0/γ_2 + (γ_1/γ_2) σ_a²`; here the affine map is evaluated at the
//!     measured state, so the law holds off the manifold too,
//!
//!   and the five other torques track the outputs given it.
//!
//! The law is the gait's ([`super::AnkleLaw`]) unless [`FeetHzd::with_law`] says otherwise.
//! The roll begins when `θ_a` reaches `θ_{a,0}⁻` (the gait's `θ_a-`; a flat-footed gait
//! never rolls): the torques jump to
//! the roll's law (footnote 7), which puts the FRI ahead of the toe, and the foot rotates.
//! Every torque is clipped to its joint's limit.

use super::{AnkleLaw, FLAT_OUTPUTS, FeetGait, Phase};
use nalgebra::{DMatrix, DVector};
use walker_physics::feet::hybrid::{FootCommand, FootController, FootState, FootTorques, split};
use walker_physics::feet::{Feet, INPUTS, STANCE_ANKLE};

/// The flat phase's law at one state (see [`FeetHzd::flat_frame`]).
struct FlatFrame {
    outputs: super::Outputs,
    d: DMatrix<f64>,
    gravity: DVector<f64>,
    a: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    /// `v + curvature + J D_a⁻¹ h_a`: `a u_b = rhs − ankle_column u_A`.
    rhs: DVector<f64>,
    ankle_column: DVector<f64>,
}

/// The HZD controller of a gait with feet.
#[derive(Debug, Clone)]
pub struct FeetHzd {
    pub model: Feet,
    pub gait: FeetGait,
    pub law: AnkleLaw,
    pub kp: f64,
    pub kd: f64,
    rolling: bool,
}

impl FeetHzd {
    /// The pole `ω` (rad/s) of every run of a gait: the simulator's, `walker poincare`'s and
    /// the rapier twin's.
    pub const OMEGA: f64 = 20.0;

    /// The gait's law, with PD gains placing both poles of each output's error at `−ω`
    /// (`K_P = ω²`, `K_D = 2ω`).
    pub fn new(model: Feet, gait: FeetGait, omega: f64) -> FeetHzd {
        FeetHzd {
            model,
            law: gait.ankle_law.clone(),
            gait,
            kp: omega * omega,
            kd: 2.0 * omega,
            rolling: false,
        }
    }

    /// The same controller with another ankle law.
    pub fn with_law(mut self, law: AnkleLaw) -> FeetHzd {
        self.law = law;
        self
    }

    /// Whether the controller has begun the roll this step.
    pub fn rolling(&self) -> bool {
        self.rolling
    }

    /// The torques of the roll's law (10.42) + PD.
    fn roll(&self, q: &DVector<f64>, dq: &DVector<f64>) -> DVector<f64> {
        let t = &self.model.tree;
        let o = self.gait.outputs(&self.model, Phase::Roll, q, dq);
        let d = t.mass_matrix(q);
        let h = t.coriolis(q, dq) + t.gravity(q) + t.friction.component_mul(dq);
        let chol = d.cholesky().expect("D is positive definite");
        let dinv_b = chol.solve(&t.input);
        let dinv_h = chol.solve(&h);
        let v = -&o.y * self.kp - &o.dy * self.kd;
        let a = &o.jacobian * dinv_b;
        let rhs = v + &o.curvature + &o.jacobian * dinv_h;
        a.lu().solve(&rhs).unwrap_or_else(|| DVector::zeros(INPUTS))
    }

    /// What the flat phase's law needs at a state, computed once per sample: the outputs,
    /// `D`, `G`, and the factors of (10.47).
    fn flat_frame(&self, q: &DVector<f64>, dq: &DVector<f64>) -> FlatFrame {
        let t = &self.model.tree;
        let n = INPUTS;
        let outputs = self.gait.outputs(&self.model, Phase::Flat, q, dq);
        let d = t.mass_matrix(q);
        let gravity = t.gravity(q);
        let h = (t.coriolis(q, dq) + &gravity + t.friction.component_mul(dq))
            .rows(0, n)
            .clone_owned();
        let chol = d
            .view((0, 0), (n, n))
            .clone_owned()
            .cholesky()
            .expect("D_a is positive definite");
        let j = outputs.jacobian.columns(0, n).clone_owned();
        // The five other joints' columns of B_a (the identity without the ankle's).
        let b = DMatrix::from_fn(n, FLAT_OUTPUTS.len(), |r, c| {
            if r == FLAT_OUTPUTS[c] { 1.0 } else { 0.0 }
        });
        let a = (&j * chol.solve(&b)).lu();
        let v = -&outputs.y * self.kp - &outputs.dy * self.kd;
        FlatFrame {
            rhs: v + &outputs.curvature + &j * chol.solve(&h),
            // y'' is affine in u_A: J D_a⁻¹ e_ankle is its column.
            ankle_column: &j
                * chol.solve(&DVector::from_fn(n, |i, _| {
                    if i == STANCE_ANKLE { 1.0 } else { 0.0 }
                })),
            a,
            outputs,
            d,
            gravity,
        }
    }

    /// The torques of the flat phase's law (10.47) + PD for a given ankle torque.
    fn flat_given(&self, frame: &FlatFrame, u_ankle: f64) -> DVector<f64> {
        let rhs = &frame.rhs - &frame.ankle_column * u_ankle;
        let ub = frame
            .a
            .solve(&rhs)
            .unwrap_or_else(|| DVector::zeros(FLAT_OUTPUTS.len()));
        let mut u = DVector::zeros(INPUTS);
        for (c, &i) in FLAT_OUTPUTS.iter().enumerate() {
            u[i] = ub[c];
        }
        u[STANCE_ANKLE] = u_ankle;
        u
    }

    /// The stance ankle's torque of the law, while flat.
    fn ankle(&self, q: &DVector<f64>, dq: &DVector<f64>, frame: &FlatFrame) -> f64 {
        let t = &self.model.tree;
        let theta = frame.outputs.theta;
        let s = self.gait.normalised(Phase::Flat, theta).clamp(0.0, 1.0);
        match &self.law {
            AnkleLaw::Shaping { .. } => self.law.shaping(s).unwrap_or(0.0),
            AnkleLaw::ConvergenceRate => {
                let sigma = (&frame.d * dq)[STANCE_ANKLE];
                let zeta = 0.5 * sigma * sigma;
                let on = self.gait.on_manifold(&self.model, Phase::Flat, s);
                let inertia = (t.mass_matrix(&on.q) * &on.lambda)[STANCE_ANKLE];
                let [a, b] = self.gait.theta_a;
                let (target, slope) = self.gait.momentum(a + s * (b - a));
                let kappa2 =
                    -frame.gravity[STANCE_ANKLE] - t.friction[STANCE_ANKLE] * dq[STANCE_ANKLE];
                -kappa2 + (self.gait.k_a * (zeta - target) + slope) / inertia
            }
            &AnkleLaw::Fri { start, end } => {
                let want = start + s * (end - start);
                let fri = |u_a: f64| {
                    let u = self.flat_given(frame, u_a);
                    self.model.flat(q, dq, &u).map(|m| m.fri)
                };
                match (fri(0.0), fri(1.0)) {
                    (Some(f0), Some(f1)) if (f1 - f0).abs() > 1e-12 => (want - f0) / (f1 - f0),
                    _ => 0.0,
                }
            }
        }
    }

    /// The torques at a state (before clipping).
    pub fn torques(&mut self, x: &FootState, phase: Phase) -> DVector<f64> {
        let (q, dq) = split(x);
        if phase == Phase::Roll
            || (self.gait.rolls() && super::phase_at(&self.model, &q) >= self.gait.theta_a[1])
        {
            self.rolling = true;
        }
        if self.rolling {
            self.roll(&q, &dq)
        } else {
            let frame = self.flat_frame(&q, &dq);
            let u_a = self.ankle(&q, &dq, &frame);
            self.flat_given(&frame, u_a)
        }
    }
}

impl FootController for FeetHzd {
    fn control(&mut self, _t: f64, x: &FootState, phase: Phase) -> FootCommand {
        let u = self.torques(x, phase);
        let limits = &self.model.tree.torque_limits;
        let u = FootTorques::from_fn(|i, _| {
            let v = if u[i].is_finite() { u[i] } else { 0.0 };
            v.clamp(-limits[i], limits[i])
        });
        FootCommand {
            u,
            roll: self.rolling,
        }
    }

    fn on_impact(&mut self, _t: f64, _post: &FootState) {
        self.rolling = false;
    }

    fn switching(&self, x: &FootState) -> f64 {
        if self.rolling || !self.gait.rolls() {
            return f64::INFINITY;
        }
        let q = split(x).0;
        self.gait.theta_a[1] - super::phase_at(&self.model, &q)
    }
}
