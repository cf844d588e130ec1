//! Adaptive model predictive control on the sampled whole-body dynamics, thesis ch. 4, its
//! power-optimal variant (ch. 5), and the extensions the thesis lists as future work (7.1).
//!
//! Every tick, from the measured state `x0`:
//! 1. simulate ahead with `ũ = 0` by the Euler steps of (4.3), `x_{k+1} = x_k + f_k T`, storing
//!    `f_k = f + g u` and `g_k = [D^-1 B T/2; D^-1 B]` (4.4) at each predicted state;
//! 2. at each predicted state take the desired state from the gait at the same phase (4.15):
//!    `hd(s(theta))` for the actuated joints, and the torso from `theta = c q^d`;
//! 3. form the errors `E = F + T G U` (4.7), the cost (4.8) and the QP (4.11), with the
//!    torques inside the actuator box;
//! 4. solve, and apply the first input `ũ_0` (plus the inner input `u_0`) for one period.
//!
//! What the thesis writes down and this module does by default ([`MpcSettings::thesis`]):
//! the inner input is zero, so `ũ` is the whole torque; an input changes only the state of the
//! step it acts on and, through the sum in (4.5), every later one by the same amount (the
//! columns of `G` in (4.7) are constant: nothing propagates an early velocity change into later
//! positions); control and prediction horizon are one `N = 5`; the prediction ignores the
//! impact. Each of those is an option here:
//! - [`InnerInput::FeedbackLinearising`]: `u = u*` of (3.5) in the prediction (4.4), limits on
//!   the total `u* + ũ`;
//! - [`Sensitivity::Propagated`]: the exact sensitivities of the Euler recursion, where a
//!   velocity change at step j moves the positions of every later step (`x_{k+1} = A x_k +
//!   ...`, `A = [I, T I; 0, I]`); with it a prediction horizon longer than the control
//!   horizon (inputs held at `ũ_{N-1}`) becomes meaningful;
//! - `through_impact`: when the predicted swing foot lands, the prediction continues through
//!   the impact map (thesis 2.23) and the relabelling, and the sensitivities through its
//!   velocity Jacobian;
//! - `friction_cone`: rows keeping the predicted stance force in the cone (linear in `ũ_k`);
//! - [`InputWeight::Power`]: the input weight of joint i scaled by its present rate squared,
//!   floored at 1 (5.1);
//! - [`InputWeight::NormalisedPower`]: the same, divided by the factor's mean over the gait's
//!   nominal step (`power-plus`).

use crate::controllers::ctpd::{ComputedTorque, Gains, saturate};
use crate::controllers::qp::{self, Qp, QpError, QpSolution};
use crate::gait::hzd::{Outputs, on_manifold};
use crate::gait::zero_dynamics::ZeroDynamics;
use crate::gait::{Gait, phase, phase_rate};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};
use walker_physics::kinematics::Pose;
use walker_physics::{Controller, Model, Rates, State, Torques};

/// The input the prediction assumes besides the optimised `ũ` (thesis 4.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InnerInput {
    /// `u = 0`: `ũ` is the whole torque (thesis §4.4, "for ũ = u = 0").
    Zero,
    /// `u = u*`, the torque that keeps the outputs' second derivative zero (thesis 3.5).
    #[serde(rename = "u-star")]
    FeedbackLinearising,
}

/// How an input moves the predicted states (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sensitivity {
    /// The columns of G in (4.7) as printed: `∂x_k/∂ũ_j = T g_j` for `j < k`.
    Thesis,
    /// Propagated through the Euler recursion (positions integrate the velocity changes).
    Propagated,
}

/// The input term of the cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputWeight {
    /// `ũ_k^T R ũ_k` (4.8).
    Torque,
    /// `(ũ_k · q'_0)^T R (ũ_k · q'_0)`, each joint's factor `q'_i²` floored at 1 (5.1).
    Power,
    /// (5.1) with each joint's factor divided by its time average over the gait's periodic
    /// orbit ([`mean_rate_factors`]): on the nominal step the input term then costs on
    /// average what (4.8)'s does, and the rates only move that cost from slow instants to
    /// fast ones (`power-plus`).
    NormalisedPower,
}

/// Which QP method solves (4.11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QpMethod {
    /// The active-set box solver; Clarabel only when its answer violates a general row
    /// ([`qp::solve`]).
    Auto,
    /// Clarabel always.
    Clarabel,
}

/// The largest floor on the predicted normal force a user may ask for, N.
pub const MAX_NORMAL_FORCE: f64 = 3000.0;

/// Everything that defines one predictive controller.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcSettings {
    /// `N`: the number of optimised inputs.
    pub control_horizon: usize,
    /// Predicted steps (`>= N`); inputs after the control horizon are held at `ũ_{N-1}`.
    pub prediction_horizon: usize,
    /// `T`, s.
    pub period: f64,
    /// Diagonal of `Q` (errors e_0 .. e_{P-1}), order q1..q5, q1'..q5'.
    pub q: [f64; 10],
    /// Diagonal of `Qf` (the last error).
    pub qf: [f64; 10],
    /// Diagonal of `R`.
    pub r: [f64; 4],
    /// Symmetric limits on the total torque.
    pub limits: Torques,
    pub inner: InnerInput,
    pub sensitivity: Sensitivity,
    pub input_weight: InputWeight,
    /// With [`InputWeight::Power`], the floor on each joint's rate factor `q'_i²` (thesis: 1).
    pub power_floor: f64,
    pub through_impact: bool,
    /// Friction coefficient of the cone rows, if enforced.
    pub friction_cone: Option<f64>,
    /// N; with the cone rows, the predicted normal force is kept at least this high (a margin
    /// for what the controller's model does not know: plant errors, input noise).
    pub min_normal_force: f64,
    pub solver: QpMethod,
}

impl MpcSettings {
    /// Thesis §4.4–4.5 exactly: N = 5, T = 1 ms, (4.16), R = I, hips ±75 N m, knees ±50 N m.
    pub fn thesis() -> MpcSettings {
        /// thesis (4.16)
        const Q: [f64; 10] = [
            6e8, 2e9, 9e8, 5e8, 6e8, //
            1e5, 2e5, 2e5, 1e5, 1e5,
        ];
        MpcSettings {
            control_horizon: 5,
            prediction_horizon: 5,
            period: 1e-3,
            q: Q,
            qf: Q,
            r: [1.0; 4],
            limits: Torques::from(crate::controllers::ctpd::THESIS_LIMITS),
            inner: InnerInput::Zero,
            sensitivity: Sensitivity::Thesis,
            input_weight: InputWeight::Torque,
            power_floor: 1.0,
            through_impact: false,
            friction_cone: None,
            min_normal_force: 0.0,
            solver: QpMethod::Auto,
        }
    }

    /// Thesis ch. 5: the same with the power-weighted input term (5.1).
    pub fn power() -> MpcSettings {
        MpcSettings {
            input_weight: InputWeight::Power,
            ..MpcSettings::thesis()
        }
    }

    /// The power-optimal controller that walks (`power-plus`): `mpc-plus`'s two changes (the
    /// contact rows, the swing-hip weight ×10) on [`MpcSettings::power`], and the power
    /// weight normalised to the gait ([`InputWeight::NormalisedPower`]). (5.1) as written
    /// weights each input by `q'_i²` ≥ 1 with the same R as (4.8), so on the nominal step the
    /// input term costs 1.4–3.0 times (4.8)'s (the hips' means are 2.29 and 2.96): the swing
    /// leg lags, the steps shorten, and a short step lands outside the cone
    /// (`docs/predictive-control.md#power-plus`).
    pub fn power_plus() -> MpcSettings {
        MpcSettings {
            input_weight: InputWeight::NormalisedPower,
            ..MpcSettings::plus()
        }
    }

    /// The improved controller (`mpc-plus`): the thesis' method with the stance force kept in
    /// the friction cone and pressing on the ground with at least 100 N (a third of the
    /// walker's weight; rows linear in `ũ`, `mu = 0.6`), and the weight of the swing-hip angle
    /// error raised tenfold. The thesis raised that one weight above the PD ratio "to enhance
    /// the forward disturbance rejection" (§4.5); after a forward push the swing leg must come
    /// forward fast, and the contact rows keep the resulting hip torques from lifting the
    /// stance foot or slipping it (the two ways the thesis controller falls here). The margin
    /// covers what the controller's model does not know (torso mass, input noise). The longer prediction horizons and the prediction through the impact were
    /// tried and measured (README); with this prediction model they do not help.
    pub fn plus() -> MpcSettings {
        let mut s = MpcSettings::thesis();
        s.q[1] *= 10.0;
        s.qf[1] *= 10.0;
        s.friction_cone = Some(0.6);
        s.min_normal_force = 100.0;
        s
    }

    /// Checks the settings a user can reach (sizes, signs, finiteness).
    pub fn validate(&self) -> Result<(), String> {
        if self.control_horizon == 0 || self.control_horizon > 50 {
            return Err(format!(
                "control horizon {} must be 1..=50",
                self.control_horizon
            ));
        }
        if self.prediction_horizon < self.control_horizon || self.prediction_horizon > 1000 {
            return Err(format!(
                "prediction horizon {} must be between the control horizon and 1000",
                self.prediction_horizon
            ));
        }
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(format!("period {} must be positive", self.period));
        }
        let weights = self.q.iter().chain(&self.qf);
        if weights.clone().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err("error weights must be finite and non-negative".into());
        }
        if self.r.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err("input weights must be finite and positive".into());
        }
        if !(self.power_floor.is_finite() && self.power_floor > 0.0) {
            return Err(format!("power floor {} must be positive", self.power_floor));
        }
        // More than ten times RABBIT's weight could never be met: every QP would fail.
        if !(self.min_normal_force.is_finite()
            && (0.0..=MAX_NORMAL_FORCE).contains(&self.min_normal_force))
        {
            return Err(format!(
                "minimum normal force {} must be in 0..={MAX_NORMAL_FORCE} N",
                self.min_normal_force
            ));
        }
        if self.limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err("torque limits must be finite and positive".into());
        }
        Ok(())
    }
}

/// Overrides of [`MpcSettings`] a user can give (scenario `[mpc]` table, `--mpc-*` flags); each
/// `None` keeps the controller's own value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcOptions {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control_horizon: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prediction_horizon: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inner: Option<InnerInput>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<Sensitivity>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub through_impact: Option<bool>,
    /// Friction coefficient of the cone rows; 0 removes them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_cone: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qp: Option<QpMethod>,
    /// `torque` (4.8) or `power` (5.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_weight: Option<InputWeight>,
    /// The floor on the power weight's rate factor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub power_floor: Option<f64>,
    /// Multiplies every input weight `R_i`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_weight_scale: Option<f64>,
    /// Multiplies the error weights `Q` and `Qf`, one factor per coordinate (q1..q5, q1'..q5').
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_weight_scale: Option<[f64; 10]>,
    /// N; the contact rows' floor on the predicted normal force.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_normal_force: Option<f64>,
}

impl MpcOptions {
    pub fn is_empty(&self) -> bool {
        *self == MpcOptions::default()
    }

    /// `base` with these overrides, validated. A prediction horizon shorter than a new control
    /// horizon grows with it.
    pub fn apply(&self, base: MpcSettings) -> Result<MpcSettings, String> {
        let mut s = base;
        if let Some(n) = self.control_horizon {
            s.control_horizon = n;
            s.prediction_horizon = s.prediction_horizon.max(n);
        }
        if let Some(p) = self.prediction_horizon {
            s.prediction_horizon = p;
        }
        if let Some(v) = self.inner {
            s.inner = v;
        }
        if let Some(v) = self.sensitivity {
            s.sensitivity = v;
        }
        if let Some(v) = self.through_impact {
            s.through_impact = v;
        }
        if let Some(mu) = self.friction_cone {
            if !(mu.is_finite() && mu >= 0.0) {
                return Err(format!(
                    "friction cone coefficient {mu} must be finite and >= 0"
                ));
            }
            s.friction_cone = (mu > 0.0).then_some(mu);
        }
        if let Some(v) = self.qp {
            s.solver = v;
        }
        if let Some(v) = self.input_weight {
            s.input_weight = v;
        }
        if let Some(v) = self.power_floor {
            s.power_floor = v;
        }
        if let Some(k) = self.input_weight_scale {
            if !(k.is_finite() && k > 0.0) {
                return Err(format!("input weight scale {k} must be positive"));
            }
            s.r = s.r.map(|r| r * k);
        }
        if let Some(k) = self.error_weight_scale {
            if k.iter().any(|k| !(k.is_finite() && *k >= 0.0)) {
                return Err("error weight scales must be finite and >= 0".into());
            }
            for (i, k) in k.iter().enumerate() {
                s.q[i] *= k;
                s.qf[i] *= k;
            }
        }
        if let Some(v) = self.min_normal_force {
            s.min_normal_force = v;
        }
        // Options that the resulting controller would not use are refused, not ignored.
        if self.min_normal_force.is_some() && s.friction_cone.is_none() {
            return Err("min_normal_force needs the contact rows (friction_cone > 0)".into());
        }
        if self.power_floor.is_some() && s.input_weight == InputWeight::Torque {
            return Err("power_floor needs a power input weight (input_weight)".into());
        }
        s.validate()?;
        Ok(s)
    }
}

/// The time average of each joint's rate factor `max(q'_i², floor)` (5.1) over one step of
/// `gait`'s periodic orbit on its zero dynamics: on Z `q' = λ(θ) θ'` with `θ' = σ / I(θ)`
/// and `σ = sqrt(2 (δ² ζ* − V_zero(θ)))` (thesis 3.19, 3.24, 3.48–3.50), and `dt = dθ / θ'`.
/// Ones where the orbit does not exist (3.53).
pub fn mean_rate_factors(model: &Model, gait: &Gait, floor: f64) -> [f64; 4] {
    const SAMPLES: usize = 201;
    let zd = ZeroDynamics::new(model, gait, SAMPLES);
    if !zd.exists {
        return [1.0; 4];
    }
    let mut integral = [0.0; 4];
    let mut time = 0.0;
    for j in 0..SAMPLES {
        let sigma = (2.0 * (zd.delta_zero_sq * zd.zeta_star - zd.v_zero[j])).sqrt();
        let rate = sigma / zd.inertia[j];
        let (_, lambda) = on_manifold(gait, zd.theta[j]);
        // Trapezoidal weights in θ, times dt/dθ = 1/θ'.
        let (lo, hi) = (j.saturating_sub(1), (j + 1).min(SAMPLES - 1));
        let dt = 0.5 * (zd.theta[hi] - zd.theta[lo]) / rate;
        for (i, sum) in integral.iter_mut().enumerate() {
            *sum += dt * (lambda[i] * rate).powi(2).max(floor);
        }
        time += dt;
    }
    integral.map(|s| s / time)
}

/// The desired state on the gait at the phase of `x` (thesis 4.15): the actuated joints from the
/// Bézier curves, the torso from `theta = c q^d` and `theta' = c q^d'`.
pub fn desired_state(gait: &Gait, x: &State) -> State {
    let span = gait.phase_span();
    let theta = phase(&x.q);
    let dtheta = phase_rate(&x.dq);
    let hd = gait.constraint(gait.normalised_phase(theta));
    let dhd = hd.d1 * (dtheta / span);
    let q5 = crate::gait::torso_for_phase(theta, hd.value.as_slice());
    let dq5 = crate::gait::torso_for_phase(dtheta, dhd.as_slice());
    State::new(
        walker_physics::Config::new(hd.value[0], hd.value[1], hd.value[2], hd.value[3], q5),
        Rates::new(dhd[0], dhd[1], dhd[2], dhd[3], dq5),
    )
}

/// The QP of one tick and the prediction behind it.
#[derive(Debug, Clone)]
pub struct Problem {
    pub qp: Qp,
    /// Inner input `u_0` at the measured state (zero unless feedback linearising).
    pub inner: Torques,
    /// Predicted states with `ũ = 0`, `x_0 .. x_P`.
    pub predicted: Vec<State>,
    /// Whether the prediction crossed an impact.
    pub crossed_impact: bool,
}

/// The predictive controller (`mpc`, `power`, `mpc-plus`).
#[derive(Debug, Clone)]
pub struct Mpc {
    pub model: Model,
    pub gait: Gait,
    pub settings: MpcSettings,
    /// Clamped computed torque, used when the QP has no solution.
    fallback: ComputedTorque,
    /// The previous solution, the next tick's warm start.
    warm: Option<DVector<f64>>,
    fell_back: bool,
    /// The last QP's iterations (active-set changes or interior-point iterations).
    pub last_iterations: usize,
    /// The divisors of [`InputWeight::NormalisedPower`] (ones otherwise).
    rate_factor_means: [f64; 4],
}

impl Mpc {
    pub fn new(model: Model, gait: Gait, settings: MpcSettings) -> Mpc {
        let fallback = ComputedTorque::new(
            model.clone(),
            gait.clone(),
            Gains::thesis(),
            Some(settings.limits),
        );
        let rate_factor_means = match settings.input_weight {
            InputWeight::NormalisedPower => mean_rate_factors(&model, &gait, settings.power_floor),
            InputWeight::Torque | InputWeight::Power => [1.0; 4],
        };
        Mpc {
            model,
            gait,
            settings,
            fallback,
            warm: None,
            fell_back: false,
            last_iterations: 0,
            rate_factor_means,
        }
    }

    /// Builds the QP (4.11) at `x0` (module docs, steps 1–3).
    pub fn problem(&self, x0: &State, pose0: &Pose) -> Problem {
        let s = &self.settings;
        let (n, p, t) = (s.control_horizon, s.prediction_horizon, s.period);
        let nu = 4 * n;
        let mut m = DMatrix::<f64>::zeros(nu, nu);
        let mut alpha = DVector::<f64>::zeros(nu);
        // Sensitivity of the current predicted state to U (10 x 4N).
        let mut sens = DMatrix::<f64>::zeros(10, nu);
        let mut lower = DVector::<f64>::zeros(nu);
        let mut upper = DVector::<f64>::zeros(nu);
        let mut rows: Vec<(SVector<f64, 4>, usize, f64)> = Vec::new();
        let mut predicted = Vec::with_capacity(p + 1);
        let mut x = *x0;
        let mut pose = *pose0;
        let mut inner0 = Torques::zeros();
        let mut crossed_impact = false;
        let sqrt_q = s.q.map(f64::sqrt);
        let sqrt_qf = s.qf.map(f64::sqrt);
        let foot = self.model.geometry.swing_foot;
        for k in 0..=p {
            predicted.push(x);
            // Error e_k = x_k - x_k^d and its cost; e_0 does not depend on U.
            if k > 0 {
                let w = if k == p { &sqrt_qf } else { &sqrt_q };
                let xd = desired_state(&self.gait, &x);
                let e = x.to_vector() - xd.to_vector();
                let ws = DMatrix::from_fn(10, nu, |r, c| w[r] * sens[(r, c)]);
                let we = DVector::from_fn(10, |r, _| w[r] * e[r]);
                m.gemm_tr(1.0, &ws, &ws, 1.0);
                alpha.gemv_tr(1.0, &ws, &we, 1.0);
            }
            if k == p {
                break;
            }
            let st = self.model.stance_at(pose, &x);
            let d_inv_b = st.input_response();
            let drift = st.acceleration(&(-st.terms.friction));
            let inner = match s.inner {
                InnerInput::Zero => Torques::zeros(),
                InnerInput::FeedbackLinearising => {
                    let out = Outputs::new(&self.gait, &x);
                    let lf2h = out.h * drift - out.curvature;
                    (out.h * d_inv_b)
                        .lu()
                        .solve(&(-lf2h))
                        .unwrap_or(Torques::zeros())
                }
            };
            let acc = drift + d_inv_b * inner;
            let j = k.min(n - 1);
            if k < n {
                for i in 0..4 {
                    lower[4 * k + i] = -s.limits[i] - inner[i];
                    upper[4 * k + i] = s.limits[i] - inner[i];
                }
                if k == 0 {
                    inner0 = inner;
                }
                if let (Some(mu), false) = (s.friction_cone, crossed_impact) {
                    let grf = self
                        .model
                        .ground_reaction_from_acceleration(&pose, &x.dq, &acc, None);
                    let mut kt = SVector::<f64, 4>::zeros();
                    let mut kn = SVector::<f64, 4>::zeros();
                    for i in 0..4 {
                        let col: Rates = d_inv_b.column(i).into_owned();
                        let f = self.model.momentum_rate(&pose, &Rates::zeros(), &col);
                        kt[i] = f.x;
                        kn[i] = f.y;
                    }
                    // |F_T + kt ũ| <= mu (F_N + kn ũ), F_N + kn ũ >= 0.
                    rows.push((kt - kn * mu, k, mu * grf.normal - grf.tangential));
                    rows.push((-kt - kn * mu, k, mu * grf.normal + grf.tangential));
                    rows.push((-kn, k, grf.normal - s.min_normal_force));
                }
            }
            // Sensitivities: x_{k+1} = A x_k + T (f_k + g_k ũ_j).
            if s.sensitivity == Sensitivity::Propagated {
                for r in 0..5 {
                    for c in 0..nu {
                        sens[(r, c)] += t * sens[(r + 5, c)];
                    }
                }
            }
            for r in 0..5 {
                for i in 0..4 {
                    sens[(r, 4 * j + i)] += t * t / 2.0 * d_inv_b[(r, i)];
                    sens[(r + 5, 4 * j + i)] += t * d_inv_b[(r, i)];
                }
            }
            let next = State::new(x.q + x.dq * t, x.dq + acc * t);
            let next_pose = Pose::new(&next.q);
            if s.through_impact && !crossed_impact {
                let before = pose.position(&foot);
                let after = next_pose.position(&foot);
                if after.y < 0.0 && after.y < before.y && after.x > 0.0 {
                    crossed_impact = true;
                    let imp = self.model.impact(&next);
                    // Velocity Jacobian of the (linear in q') impact map, relabelled.
                    let mut lambda = SMatrix::<f64, 5, 5>::zeros();
                    for c in 0..5 {
                        let unit = State::new(next.q, Rates::ith(c, 1.0));
                        lambda.set_column(c, &self.model.impact(&unit).post.dq);
                    }
                    // The relabelling (2.22) is a permutation of the angles.
                    let relabel = SMatrix::<f64, 5, 5>::from_fn(|r, c| {
                        walker_physics::state::relabel(&walker_physics::Config::ith(c, 1.0))[r]
                    });
                    let mut jac = SMatrix::<f64, 10, 10>::zeros();
                    jac.fixed_view_mut::<5, 5>(0, 0).copy_from(&relabel);
                    jac.fixed_view_mut::<5, 5>(5, 5).copy_from(&lambda);
                    let jd = DMatrix::from_fn(10, 10, |r, c| jac[(r, c)]);
                    sens = jd * sens;
                    x = imp.post;
                    pose = Pose::new(&x.q);
                    continue;
                }
            }
            x = next;
            pose = next_pose;
        }
        // Input weights (4.8) or (5.1), on the control horizon.
        for k in 0..n {
            for i in 0..4 {
                let factor = match s.input_weight {
                    InputWeight::Torque => 1.0,
                    InputWeight::Power | InputWeight::NormalisedPower => {
                        (x0.dq[i] * x0.dq[i]).max(s.power_floor) / self.rate_factor_means[i]
                    }
                };
                m[(4 * k + i, 4 * k + i)] += s.r[i] * factor;
            }
        }
        let rows = (!rows.is_empty()).then(|| {
            let mut a = DMatrix::<f64>::zeros(rows.len(), nu);
            let mut b = DVector::<f64>::zeros(rows.len());
            for (r, (coef, k, rhs)) in rows.iter().enumerate() {
                for i in 0..4 {
                    a[(r, 4 * k + i)] = coef[i];
                }
                b[r] = *rhs;
            }
            (a, b)
        });
        Problem {
            qp: Qp {
                h: m,
                g: alpha,
                lower,
                upper,
                rows,
            },
            inner: inner0,
            predicted,
            crossed_impact,
        }
    }

    /// Solves a tick's QP with the configured method, warm-started from `start`.
    pub fn solve(&self, qp: &Qp, start: &DVector<f64>) -> Result<QpSolution, QpError> {
        match self.settings.solver {
            QpMethod::Auto => qp::solve(qp, start),
            QpMethod::Clarabel => qp::solve_clarabel(qp),
        }
    }

    /// The command at `x0`, or the error that sends the tick to the fallback law.
    fn command(&mut self, x0: &State, pose: &Pose) -> Result<Torques, QpError> {
        let problem = self.problem(x0, pose);
        let nu = problem.qp.g.len();
        let start = match &self.warm {
            // Shift the previous plan by one tick, repeating its last input.
            Some(w) if w.len() == nu => DVector::from_fn(nu, |i, _| w[(i + 4).min(nu - 4 + i % 4)]),
            _ => DVector::zeros(nu),
        };
        let sol = self.solve(&problem.qp, &start)?;
        self.last_iterations = sol.iterations;
        let u = Torques::from_fn(|i, _| sol.u[i]) + problem.inner;
        if !u.iter().all(|v| v.is_finite()) {
            return Err(QpError::NotFinite);
        }
        self.warm = Some(sol.u);
        // The QP keeps u inside the box up to its tolerance; make it exact.
        Ok(saturate(&u, &self.settings.limits))
    }
}

impl crate::controllers::retarget::Retarget for Mpc {
    fn set_alpha(&mut self, alpha: &crate::gait::bezier::Alpha) -> bool {
        self.gait.alpha = *alpha;
        crate::controllers::retarget::Retarget::set_alpha(&mut self.fallback, alpha)
    }
}

impl Controller for Mpc {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.control_at(t, x, &Pose::new(&x.q))
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        match self.command(x, pose) {
            Ok(u) => {
                self.fell_back = false;
                u
            }
            Err(_) => {
                self.fell_back = true;
                self.warm = None;
                self.fallback.control_at(t, x, pose)
            }
        }
    }

    fn fell_back(&self) -> bool {
        self.fell_back
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The power weight's means over the thesis gait's orbit, from its zero dynamics, are what
    /// a simulated step under computed torque gives (the time average of `max(q'_i², 1)` over
    /// steps 1 and 2 of `walker simulate --controller ctpd --csv`: 2.289, 2.972, 1.380, 1.930).
    #[test]
    fn the_power_weights_means_are_the_simulated_steps() {
        let means = mean_rate_factors(&Model::rabbit(), &Gait::thesis(), 1.0);
        for (m, simulated) in means.iter().zip([2.289, 2.972, 1.380, 1.930]) {
            assert!((m - simulated).abs() < 0.02, "{means:?}");
        }
    }

    fn states() -> Vec<State> {
        let m = Model::rabbit();
        let g = Gait::thesis();
        let post = m.impact(&g.x_minus).post;
        let mut pushed = post;
        pushed.dq[4] -= 0.6;
        pushed.q[0] += 0.05;
        vec![post, g.x_minus, pushed]
    }

    /// (4.15): the desired state has the measured phase and phase rate, so taking it twice
    /// changes nothing, and on the gait's own curves the torso reference is the torso.
    #[test]
    fn desired_state_shares_the_internal_clock() {
        let g = Gait::thesis();
        for x in states() {
            let d = desired_state(&g, &x);
            assert!((phase(&d.q) - phase(&x.q)).abs() < 1e-12);
            assert!((phase_rate(&d.dq) - phase_rate(&x.dq)).abs() < 1e-12);
            let dd = desired_state(&g, &d);
            assert!((dd.to_vector() - d.to_vector()).amax() < 1e-12);
        }
    }

    /// The active-set answer is the QP's minimiser: Clarabel finds the same inputs on the
    /// controllers' own problems, with and without the contact rows, from saturated states.
    #[test]
    fn box_solver_matches_clarabel_on_the_controllers_problems() {
        let g = Gait::thesis();
        for settings in [
            MpcSettings::thesis(),
            MpcSettings::power(),
            MpcSettings::plus(),
        ] {
            let mpc = Mpc::new(Model::rabbit(), g.clone(), settings);
            for x in states() {
                let p = mpc.problem(&x, &Pose::new(&x.q));
                let fast = qp::solve(&p.qp, &DVector::zeros(20)).unwrap();
                let reference = qp::solve_clarabel(&p.qp).unwrap();
                let scale = reference.u.amax().max(1.0);
                assert!(
                    (fast.u.clone() - &reference.u).amax() < 1e-5 * scale,
                    "{} vs {}",
                    fast.u,
                    reference.u
                );
            }
        }
    }

    /// A QP that cannot be solved (here: a non-finite state) falls back to the clamped
    /// computed torque, says so, and never reaches the plant as NaN.
    #[test]
    fn a_failed_solve_falls_back_and_is_reported() {
        let mut mpc = Mpc::new(Model::rabbit(), Gait::thesis(), MpcSettings::thesis());
        let mut x = states()[0];
        let good = mpc.control(0.0, &x);
        assert!(!mpc.fell_back());
        assert!(good.iter().all(|u| u.is_finite()));
        x.dq[2] = f64::NAN;
        let u = mpc.control(0.001, &x);
        assert!(mpc.fell_back());
        assert!(u.iter().all(|v| v.is_finite()), "{u}");
    }

    /// Thesis (4.3)–(4.4): with `ũ = 0` the prediction is the Euler recursion of the drift.
    #[test]
    fn prediction_is_the_euler_recursion_of_the_drift() {
        let m = Model::rabbit();
        let mpc = Mpc::new(m.clone(), Gait::thesis(), MpcSettings::thesis());
        let x0 = states()[0];
        let p = mpc.problem(&x0, &Pose::new(&x0.q));
        assert_eq!(p.predicted.len(), 6);
        let mut x = x0;
        for k in 0..5 {
            let acc = m.forward_dynamics(&x, &Torques::zeros(), None);
            x = State::new(x.q + x.dq * 1e-3, x.dq + acc * 1e-3);
            assert!((p.predicted[k + 1].to_vector() - x.to_vector()).amax() < 1e-12);
        }
    }

    /// 7.1: with `through_impact`, a prediction that starts 10 ms before the landing crosses
    /// it: the predicted state jumps to the relabelled post-impact state (the new swing foot
    /// is the old stance foot, behind), and the inputs before the impact still act after it.
    #[test]
    fn prediction_through_the_impact_relabels_and_keeps_the_input_effect() {
        let m = Model::rabbit();
        let g = Gait::thesis();
        let x = State::new(g.x_minus.q - g.x_minus.dq * 0.01, g.x_minus.dq);
        let settings = MpcSettings {
            prediction_horizon: 30,
            sensitivity: Sensitivity::Propagated,
            through_impact: true,
            ..MpcSettings::thesis()
        };
        let mpc = Mpc::new(m.clone(), g.clone(), settings.clone());
        let p = mpc.problem(&x, &Pose::new(&x.q));
        assert!(p.crossed_impact);
        let last = p.predicted.last().unwrap();
        let swing = Pose::new(&last.q).position(&m.geometry.swing_foot);
        assert!(
            swing.x < 0.0,
            "after the impact the swing foot starts behind: {swing:?}"
        );
        // Without the option the same prediction runs on through the ground.
        let plain = Mpc::new(
            m,
            g,
            MpcSettings {
                through_impact: false,
                ..settings
            },
        );
        let q = plain.problem(&x, &Pose::new(&x.q));
        assert!(!q.crossed_impact);
        assert!(p.qp.h.iter().all(|v| v.is_finite()) && p.qp.h != q.qp.h);
    }
}
