//! A gait's periodic orbit on the hybrid zero dynamics (10.60), sampled without time
//! integration: on each manifold the robot is one degree of freedom, `(θ, ζ)` with
//! `ζ = σ² / 2`, and `ζ(θ)` is known in closed form or by one linear ODE:
//! - flat phase: `dζ_a/dθ_a = I_a (u_A − G_ankle)` ((10.48) with `θ_a' = σ_a / I_a`), and
//!   each ankle law makes `u_A` affine in `ζ_a` at each `θ_a`, so that the flat phase is an
//!   affine map `ζ_a- = P ζ_a+ + R`:
//!   - the convergence-rate law (10.74): `dζ_a/dθ_a = k_a (ζ_a − ζ_a*) + ζ_a*'`, so
//!     `ζ_a − ζ_a* = e^{k_a (θ_a − θ_a+)} (ζ_a+ − ζ_a*(θ_a+))` (10.79), `P = e^{k_a Δθ_a}`;
//!   - potential-energy shaping (§10.4.2): `u_A(θ_a)`, so `P = 1` and
//!     `R = −V_{Z_a}^{u_A}(θ_a-)` of (10.67a), `V = −∫ I_a (u_A − G_ankle) dθ_a`;
//!   - FRI tracking (11.8): `u_A = γ_0/γ_2 + (γ_1/γ_2) σ_a²`, affine in `ζ_a`; the ODE is
//!     solved on the samples (an exponential trapezoid rule) and [`FriMap`] gives its
//!     numbers in the book's coordinates `ζ_FRI` ((11.15), (11.29)–(11.31));
//! - roll: `ζ_u(θ_u) = ζ_u+ − V_u(θ_u)` with `V_u = ∫ I_u G_N dθ` ((10.43), (10.65));
//! - the switch (10.49): `ζ_u+ = (δ_a^u)² ζ_a-`, `δ_a^u = I_u(θ_u+) / I_a(θ_a-)` (the
//!   joints' rates are continuous, (10.8), and `σ = I θ'`; this is (10.52));
//! - the impact (10.53): `ζ_a+ = (δ_u^a)² ζ_u-`, `δ_u^a = σ_a+ / σ_u-` of the impact map
//!   (10.6) applied on `Z_u` (this is (10.59)); after a flat-footed step,
//!   `ζ_a+ = (δ_a^a)² ζ_a-` (10.115), `δ_a^a = σ_a+ / σ_a-` (10.116).
//!
//! The restricted Poincaré map is then affine in `ζ_a-`: its slope is
//! `P (δ_u^a)² (δ_a^u)²` ((10.85), (10.89); the book prints `(δ_a^a)²` for `(δ_a^u)²` there,
//! SEED-ROBOTS B4.5), or `P (δ_a^a)²` for a flat-footed gait ((10.115), (11.30)), and the
//! orbit is its fixed point: (10.117) for shaping, (11.31) for the FRI law, and for the
//! convergence-rate law `ζ_a- = γ_m` when `γ_0` is (10.110).
//!
//! [`complete`] fills the coefficients that impact invariance fixes: `β_0`, `β_1` from the
//! flat phase's end (10.103), (10.106); `α_0`, `α_1` and `θ_a+` from the impact at the
//! step's end (10.104), (10.108); `γ_0` from (10.110).

use super::{
    AnkleLaw, DEGREE, FLAT_OUTPUTS, FeetGait, OnManifold, ROLL_OUTPUTS, phase_at, phase_row,
};
use nalgebra::DVector;
use walker_physics::feet::hybrid::FootState;
use walker_physics::feet::impact::FootImpact;
use walker_physics::feet::{Feet, INPUTS, Motion, Phase, SOLE, STANCE_ANKLE};
use walker_physics::state::Vec2;

/// One sample of the orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitSample {
    pub phase: Phase,
    pub theta: f64,
    /// Since the step began (s).
    pub t: f64,
    pub q: DVector<f64>,
    pub dq: DVector<f64>,
    pub ddq: DVector<f64>,
    /// The torques that keep the robot on the orbit.
    pub u: DVector<f64>,
    /// `ζ` of the phase, and the phase's virtual inertia `I = σ / θ'`.
    pub zeta: f64,
    pub inertia: f64,
    /// The ground's force on the stance foot, the centre of pressure and the FRI (10.24).
    pub force: Vec2,
    pub cop: f64,
    pub fri: f64,
    pub swing_toe: Vec2,
    pub swing_heel: Vec2,
    pub hip: Vec2,
}

/// The orbit and the quantities of its Poincaré map.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    pub samples: Vec<OrbitSample>,
    /// `δ_a^u` (10.52); 1 for a flat-footed gait.
    pub delta_au: f64,
    /// The impact's `σ_a+ / σ-`: `δ_u^a` (10.59) after a roll, `δ_a^a` (10.116) after a
    /// flat-footed step.
    pub delta_ua: f64,
    /// `V_u(θ_u-)` and its largest value over the roll (0 without a roll).
    pub v_roll_minus: f64,
    pub v_roll_max: f64,
    /// The flat phase's affine map `ζ_a- = flat_gain ζ_a+ + flat_offset` (see the module's
    /// documentation): `flat_gain` is `e^{k_a Δθ_a}` for (10.74), 1 for shaping, and
    /// `flat_offset` is `−V_{Z_a}^{u_A}(θ_a-)` for shaping (10.115).
    pub flat_gain: f64,
    pub flat_offset: f64,
    /// The least `ζ_a+` that carries the robot through the flat phase, `max (−R(θ) / P(θ))`
    /// over it: for shaping `V_{Z_a}^{u_A,max}` of (10.118b) (Table 10.2's `V^max`).
    pub flat_least_start: f64,
    /// The fixed point's `ζ_a-`, `ζ_u+`, `ζ_u-` (equal to `ζ_u+` and `ζ_a-` without a
    /// roll), `ζ_a+`.
    pub zeta_a_minus: f64,
    pub zeta_u_plus: f64,
    pub zeta_u_minus: f64,
    pub zeta_a_plus: f64,
    /// The slope of the restricted Poincaré map in `ζ_a-` (see the module's documentation).
    pub slope: f64,
    /// Step length (stance toe to the landing toe, m), time (s), speed (10.111).
    pub step_length: f64,
    pub step_time: f64,
    pub speed: f64,
    /// The flat phase's duration (s).
    pub flat_time: f64,
    /// (10.113): `(1 / L_s) ∫ Σ |q_k' u_k| dt` (J/m).
    pub cost: f64,
    /// The impact at the step's end.
    pub impact: FootImpact,
    /// The post-impact state of the orbit (the start of a step).
    pub x_plus: FootState,
    /// Whether the robot can walk the orbit: a fixed point, `ζ > 0` at every sample of both
    /// phases (HGW3.F, (10.87), (10.118b); where it is not, the samples take `ζ` as a tiny
    /// positive number so that a design can still measure how far off it is), and every
    /// quantity finite.
    pub exists: bool,
    /// The pre-impact state of the orbit.
    pub x_minus: FootState,
}

/// `I = (D λ)_row` at a point of a manifold.
fn inertia(model: &Feet, m: &OnManifold, row: usize) -> f64 {
    (model.tree.mass_matrix(&m.q) * &m.lambda)[row]
}

/// The rates on the manifold for `θ' = rate`.
fn rates(m: &OnManifold, rate: f64) -> DVector<f64> {
    &m.lambda * rate
}

/// The row of the momentum of a phase: the stance ankle's while flat, `q_N`'s while rolling.
fn momentum_row(phase: Phase) -> usize {
    match phase {
        Phase::Flat => STANCE_ANKLE,
        Phase::Roll => SOLE,
    }
}

/// The robot's point `(θ, ζ)` on its phase's zero dynamics at `(q, q')`, as the orbit's
/// samples have it: the phase `θ` and `ζ = σ² / 2`, `σ` the phase's momentum, the stance
/// ankle's while flat ((10.48)) and `q_N`'s while rolling ((10.43)): a row of `D(q) q'`.
/// Off the manifold (a push) it is the momentum the robot has, which the zero dynamics
/// carry on from when the outputs have converged.
pub fn zero_dynamics_point(
    model: &Feet,
    phase: Phase,
    q: &DVector<f64>,
    dq: &DVector<f64>,
) -> (f64, f64) {
    let sigma = (model.tree.mass_matrix(q) * dq)[momentum_row(phase)];
    (phase_at(model, q), 0.5 * sigma * sigma)
}

/// Fills the coefficients impact invariance fixes (see the module's documentation), in the
/// order they depend on each other: the impact's configuration needs only the step's last
/// pose and gives `θ_a+`; the landing rates need the last phase's span (for a flat-footed
/// gait that is `θ_a- − θ_a+`, hence the impact twice); the flat phase's end rates (hence
/// `β_1`) need `θ_a+`.
pub fn complete(model: &Feet, gait: &FeetGait, n: usize) -> FeetGait {
    let mut g = gait.clone();
    let last = g.last_phase();
    if g.rolls() {
        g.theta_u[0] = g.theta_a[1];
    }
    // (10.104), (10.108): the flat phase starts where the impact puts the robot.
    let passes = if g.rolls() { 1 } else { 2 };
    for _ in 0..passes {
        let pre = g.on_manifold(model, last, 1.0);
        if let Some(imp) = model.impact(&pre.q, &pre.lambda) {
            let mut q = imp.q.clone();
            q[SOLE] = std::f64::consts::PI;
            g.theta_a[0] = phase_at(model, &q);
            let (c, _) = phase_row(model);
            let rate = c.dot(&imp.dq);
            let span_a = g.theta_a[1] - g.theta_a[0];
            for (r, &i) in FLAT_OUTPUTS.iter().enumerate() {
                g.alpha[r][0] = q[i];
                g.alpha[r][1] = q[i] + imp.dq[i] / rate * span_a / DEGREE as f64;
            }
        }
    }
    // (10.103), (10.106): the roll starts where the flat phase ends, at the same rates.
    if g.rolls() {
        let end = g.on_manifold(model, Phase::Flat, 1.0);
        let span_u = g.theta_u[1] - g.theta_u[0];
        for (r, &i) in ROLL_OUTPUTS.iter().enumerate() {
            g.beta[r][0] = end.q[i];
            g.beta[r][1] = end.q[i] + end.lambda[i] * span_u / DEGREE as f64;
        }
    }
    // (10.110), once the roll's potential and the δ's are known.
    if g.ankle_law == AnkleLaw::ConvergenceRate
        && let Some(o) = StepEnd::new(model, &g, n)
    {
        let m = g.gamma.len() - 1;
        g.gamma[0] = o.delta_ua.powi(2) * (o.delta_au.powi(2) * g.gamma[m] - o.v_roll_minus);
    }
    g
}

/// The roll's potential and the δ's, which (10.110) needs.
struct StepEnd {
    delta_au: f64,
    delta_ua: f64,
    v_roll_minus: f64,
    roll: Vec<OnManifold>,
    v: Vec<f64>,
}

impl StepEnd {
    fn new(model: &Feet, g: &FeetGait, n: usize) -> Option<StepEnd> {
        let last = g.last_phase();
        let (delta_au, roll, v) = if g.rolls() {
            let end = g.on_manifold(model, Phase::Flat, 1.0);
            let start = g.on_manifold(model, Phase::Roll, 0.0);
            let delta_au = inertia(model, &start, SOLE) / inertia(model, &end, STANCE_ANKLE);
            let (roll, v) = roll_potential(model, g, n);
            (delta_au, roll, v)
        } else {
            (1.0, Vec::new(), vec![0.0])
        };
        let pre = g.on_manifold(model, last, 1.0);
        let imp = model.impact(&pre.q, &pre.lambda)?;
        let sigma_minus = inertia(model, &pre, momentum_row(last));
        let sigma_a = (model.tree.mass_matrix(&imp.q) * &imp.dq)[STANCE_ANKLE];
        Some(StepEnd {
            delta_au,
            delta_ua: sigma_a / sigma_minus,
            v_roll_minus: *v.last()?,
            roll,
            v,
        })
    }
}

/// The robot on the flat phase's manifold at one sample: `ζ_a = gain ζ_a+ + offset` and
/// `dζ_a/dθ_a = a + b ζ_a`.
pub(super) struct FlatPoint {
    pub on: OnManifold,
    pub inertia: f64,
    pub gain: f64,
    pub offset: f64,
    a: f64,
    b: f64,
}

/// The robot at one state of a manifold.
struct ManifoldState {
    dq: DVector<f64>,
    ddq: DVector<f64>,
    /// The torques that hold the outputs on the manifold.
    u: DVector<f64>,
    /// The stance dynamics they give.
    motion: Motion,
}

/// A state on the flat manifold at `ζ` with the ankle torque `u_ankle`.
fn flat_state(
    model: &Feet,
    on: &OnManifold,
    inertia: f64,
    zeta: f64,
    u_ankle: f64,
) -> Option<ManifoldState> {
    on_state(model, Phase::Flat, on, inertia, zeta, Some(u_ankle))
}

/// A state on a manifold at `ζ`: `θ' = √(2ζ) / |I|`, `θ''` from the momentum's row with the
/// ankle torque `u_ankle` (flat) or none (roll); the torques that hold the outputs on the
/// manifold, and the stance dynamics they give.
fn on_state(
    model: &Feet,
    phase: Phase,
    on: &OnManifold,
    inertia: f64,
    zeta: f64,
    u_ankle: Option<f64>,
) -> Option<ManifoldState> {
    let t = &model.tree;
    let row = momentum_row(phase);
    let rate = (2.0 * zeta.max(1e-9)).sqrt() / inertia.abs().max(1e-12);
    let dq = rates(on, rate);
    let d = t.mass_matrix(&on.q);
    let c1 = t.coriolis(&on.q, &on.lambda);
    let grav = t.gravity(&on.q);
    let d2 = &d * &on.lambda2;
    let input = u_ankle.unwrap_or(0.0);
    let accel = (input - grav[row] - (d2[row] + c1[row]) * rate * rate) / inertia;
    let ddq = &on.lambda * accel + &on.lambda2 * (rate * rate);
    let full = &d * &ddq + &c1 * (rate * rate) + &grav + t.friction.component_mul(&dq);
    let u = full.rows(0, INPUTS).clone_owned();
    let motion = model.motion(phase, &on.q, &dq, &u, &Default::default())?;
    Some(ManifoldState { dq, ddq, u, motion })
}

/// The flat phase's samples under the gait's ankle law (see the module's documentation).
pub(super) fn flat_profile(model: &Feet, g: &FeetGait, n: usize) -> Option<Vec<FlatPoint>> {
    let t = &model.tree;
    let th_plus = g.theta_a[0];
    let mut points: Vec<FlatPoint> = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let s = i as f64 / n as f64;
        let on = g.on_manifold(model, Phase::Flat, s);
        let inertia = inertia(model, &on, STANCE_ANKLE);
        let grav = t.gravity(&on.q)[STANCE_ANKLE];
        let (a, b) = match &g.ankle_law {
            AnkleLaw::ConvergenceRate => {
                let (target, slope) = g.momentum(on.theta);
                (slope - g.k_a * target, g.k_a)
            }
            AnkleLaw::Shaping { .. } => (inertia * (g.ankle_law.shaping(s)? - grav), 0.0),
            &AnkleLaw::Fri { start, end } => {
                // (fri − p) F_y is affine in (u_A, ζ_a): three states give it.
                let want = start + s * (end - start);
                let residual = |zeta: f64, u: f64| {
                    flat_state(model, &on, inertia, zeta, u)
                        .map(|x| (x.motion.fri - want) * x.motion.force.y)
                };
                let r0 = residual(1.0, 0.0)?;
                let ru = residual(1.0, 1.0)? - r0;
                let rz = residual(2.0, 0.0)? - r0;
                // u_A = −(r0 − rz + rz ζ) / ru.
                let (ua, ub) = (-(r0 - rz) / ru, -rz / ru);
                (inertia * (ua - grav), inertia * ub)
            }
        };
        let (gain, offset) = match (&g.ankle_law, points.last()) {
            (AnkleLaw::ConvergenceRate, _) => {
                let e = (g.k_a * (on.theta - th_plus)).exp();
                (e, g.momentum(on.theta).0 - e * g.momentum(th_plus).0)
            }
            (_, None) => (1.0, 0.0),
            (_, Some(p)) => {
                // dζ/dθ = a + b ζ over one interval, b and a taken linear: the exponential
                // trapezoid rule.
                let h = on.theta - p.on.theta;
                let e = (0.5 * h * (p.b + b)).exp();
                (p.gain * e, p.offset * e + 0.5 * h * (p.a * e + a))
            }
        };
        points.push(FlatPoint {
            on,
            inertia,
            gain,
            offset,
            a,
            b,
        });
    }
    Some(points)
}

impl Orbit {
    /// Samples the orbit of a completed gait at `n + 1` phases in each phase. `None` where
    /// it is undefined (a singular impact).
    pub fn new(model: &Feet, g: &FeetGait, n: usize) -> Option<Orbit> {
        let t = &model.tree;
        let end = StepEnd::new(model, g, n)?;
        let flat = flat_profile(model, g, n)?;
        let (flat_gain, flat_offset) = {
            let last = flat.last()?;
            (last.gain, last.offset)
        };
        let flat_least_start = flat
            .iter()
            .map(|p| -p.offset / p.gain)
            .fold(f64::NEG_INFINITY, f64::max);
        let (du, da) = (end.delta_ua.powi(2), end.delta_au.powi(2));
        // ζ_a-' = P ζ_a+ + R with ζ_a+ = δ_u^a² (δ_a^u² ζ_a- − V_u-).
        let slope = flat_gain * du * da;
        let zeta_a_minus = (flat_offset - flat_gain * du * end.v_roll_minus) / (1.0 - slope);
        let zeta_u_plus = da * zeta_a_minus;
        let (roll, v) = (&end.roll, &end.v);
        let v_roll_minus = end.v_roll_minus;
        let v_roll_max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let zeta_u_minus = zeta_u_plus - v_roll_minus;
        let zeta_a_plus = du * zeta_u_minus;
        let mut samples = Vec::with_capacity(2 * n + 2);
        let mut time = 0.0;
        let mut cost = 0.0;
        let mut flat_time = 0.0;
        let mut exists = zeta_a_minus.is_finite() && zeta_a_minus > 0.0;
        let phases: &[Phase] = if g.rolls() {
            &[Phase::Flat, Phase::Roll]
        } else {
            &[Phase::Flat]
        };
        for &phase in phases {
            let mut last: Option<(f64, f64, f64)> = None; // θ, 1/θ', Σ|λ u|
            for i in 0..=n {
                let (on, inertia, zeta, u_ankle) = match phase {
                    Phase::Flat => {
                        let p = &flat[i];
                        let zeta = p.gain * zeta_a_plus + p.offset;
                        let dzeta = p.a + p.b * zeta;
                        let grav = t.gravity(&p.on.q)[STANCE_ANKLE];
                        (
                            p.on.clone(),
                            p.inertia,
                            zeta,
                            Some(dzeta / p.inertia + grav),
                        )
                    }
                    Phase::Roll => {
                        let on = roll[i].clone();
                        let inertia = inertia(model, &on, SOLE);
                        (on, inertia, zeta_u_plus - v[i], None)
                    }
                };
                exists &= zeta > 0.0 && inertia.is_finite() && inertia != 0.0;
                let ManifoldState { dq, ddq, u, motion } =
                    on_state(model, phase, &on, inertia, zeta, u_ankle)?;
                let rate = (2.0 * zeta.max(1e-9)).sqrt() / inertia.abs().max(1e-12);
                let (swing_toe, swing_heel) = model.toe_heel(1, &on.q);
                let power: f64 = (0..INPUTS).map(|k| (on.lambda[k] * u[k]).abs()).sum();
                if let Some((th, inv, p)) = last {
                    let dth = on.theta - th;
                    time += 0.5 * (inv + 1.0 / rate) * dth;
                    cost += 0.5 * (p + power) * dth;
                }
                last = Some((on.theta, 1.0 / rate, power));
                samples.push(OrbitSample {
                    phase,
                    theta: on.theta,
                    t: time,
                    q: on.q.clone(),
                    dq,
                    ddq,
                    u,
                    zeta,
                    inertia,
                    force: motion.force,
                    cop: motion.cop,
                    fri: motion.fri,
                    swing_toe,
                    swing_heel,
                    hip: t.root_point(&on.q),
                });
            }
            if phase == Phase::Flat {
                flat_time = time;
            }
        }
        let last = samples.last()?;
        let step_length = last.swing_toe.x;
        let impact = model.impact(&last.q, &last.dq)?;
        let join = |q: &DVector<f64>, dq: &DVector<f64>| {
            FootState::from_iterator(q.iter().chain(dq.iter()).copied())
        };
        let x_minus = join(&last.q, &last.dq);
        let x_plus = join(&impact.q, &impact.dq);
        exists &= time.is_finite()
            && time > 0.0
            && step_length.is_finite()
            && step_length > 0.0
            && cost.is_finite()
            && x_plus.iter().chain(x_minus.iter()).all(|v| v.is_finite());
        Some(Orbit {
            exists,
            delta_au: end.delta_au,
            delta_ua: end.delta_ua,
            v_roll_minus: if g.rolls() { v_roll_minus } else { 0.0 },
            v_roll_max: if g.rolls() { v_roll_max } else { 0.0 },
            flat_gain,
            flat_offset,
            flat_least_start,
            zeta_a_minus,
            zeta_u_plus,
            zeta_u_minus,
            zeta_a_plus,
            slope,
            step_length,
            step_time: time,
            speed: step_length / time,
            flat_time,
            cost: cost / step_length.abs().max(1e-9),
            impact,
            x_plus,
            x_minus,
            samples,
        })
    }
}

/// Corollary 10.1, (10.117): the fixed point `ζ_a* = −V_{Z_a}^{u_A}(θ_a-) / (1 − (δ_a^a)²)`
/// of the flat-footed map (10.115), `ρ(ζ_a-) = (δ_a^a)² ζ_a- − V_{Z_a}^{u_A}(θ_a-)`.
pub fn flat_fixed_point(delta_aa: f64, v_minus: f64) -> f64 {
    -v_minus / (1.0 - delta_aa * delta_aa)
}

/// The roll's manifold points and `V_u(θ) = ∫_{θ_u+}^{θ} I_u G_N dθ` (trapezoids).
fn roll_potential(model: &Feet, g: &FeetGait, n: usize) -> (Vec<OnManifold>, Vec<f64>) {
    let t = &model.tree;
    let points: Vec<OnManifold> = (0..=n)
        .map(|i| g.on_manifold(model, Phase::Roll, i as f64 / n as f64))
        .collect();
    let f: Vec<f64> = points
        .iter()
        .map(|p| inertia(model, p, SOLE) * t.gravity(&p.q)[SOLE])
        .collect();
    let mut v = vec![0.0; n + 1];
    for i in 1..=n {
        v[i] = v[i - 1] + 0.5 * (f[i - 1] + f[i]) * (points[i].theta - points[i - 1].theta);
    }
    (points, v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feet::Outputs;

    /// Book Table 10.2 prints `ζ_a* = 1678` beside `δ_a^a = 1.266` and
    /// `V_{Z_a}^{u_A}(θ_a-) = 505`, from which (10.117) gives 838, half of it
    /// (SEED-ROBOTS B4.6; `docs/reproduction.md` records it). The formula is the fixed point
    /// of (10.115): mapping 838 returns 838.
    #[test]
    fn table_10_2_gives_838_by_10_117_not_the_printed_1678() {
        let zeta = flat_fixed_point(1.266, 505.0);
        assert!((zeta - 837.8).abs() < 0.1, "{zeta}");
        assert!((1.266f64.powi(2) * zeta - 505.0 - zeta).abs() < 1e-9);
        assert!((1678.0 / zeta - 2.0).abs() < 0.01);
    }

    fn shipped() -> (Feet, FeetGait) {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/gaits/feet7-1.0.json");
        (Feet::load("feet7").unwrap(), FeetGait::load(&path).unwrap())
    }

    fn small(o: &Outputs) -> f64 {
        o.y.amax().max(o.dy.amax())
    }

    /// (10.61)–(10.62), made true by (10.103)–(10.108): the switch puts the end of the flat
    /// phase on the roll's manifold, the impact puts the end of the roll on the flat phase's,
    /// and (10.110) closes the orbit, `ζ_a+ = γ_0`.
    #[test]
    fn impact_invariance_puts_every_switch_on_the_next_manifold() {
        let (model, gait) = shipped();
        let orbit = Orbit::new(&model, &gait, 200).unwrap();
        let split = |x: &FootState| {
            (
                DVector::from_column_slice(&x.as_slice()[..7]),
                DVector::from_column_slice(&x.as_slice()[7..]),
            )
        };
        let (q, dq) = split(&orbit.x_plus);
        assert!(small(&gait.outputs(&model, Phase::Flat, &q, &dq)) < 1e-9);
        let end = orbit
            .samples
            .iter()
            .rfind(|s| s.phase == Phase::Flat)
            .unwrap();
        assert!(small(&gait.outputs(&model, Phase::Roll, &end.q, &end.dq)) < 1e-9);
        assert!(
            (orbit.zeta_a_plus / gait.gamma[0] - 1.0).abs() < 1e-9,
            "{} {}",
            orbit.zeta_a_plus,
            gait.gamma[0]
        );
        // And the flat phase's momentum on the orbit is the desired one (10.79a).
        let s = &orbit.samples[0];
        assert!((s.zeta - gait.gamma[0]).abs() < 1e-9 * s.zeta);
    }

    /// The robot's `(θ, ζ)` from its state is the orbit's own at every sample of both
    /// phases: what the window plots against the orbit is the same quantity.
    #[test]
    fn the_zero_dynamics_point_of_a_state_on_the_orbit_is_the_orbits() {
        let (model, gait) = shipped();
        let orbit = Orbit::new(&model, &gait, 200).unwrap();
        let mut phases = std::collections::HashSet::new();
        for s in &orbit.samples {
            let (theta, zeta) = zero_dynamics_point(&model, s.phase, &s.q, &s.dq);
            assert!((theta - s.theta).abs() < 1e-12, "{theta} {}", s.theta);
            assert!((zeta - s.zeta).abs() < 1e-9 * s.zeta, "{zeta} {}", s.zeta);
            phases.insert(s.phase);
        }
        assert_eq!(phases.len(), 2);
    }
}
