//! A gait's periodic orbit on the hybrid zero dynamics (10.60), sampled without time
//! integration: on each manifold the robot is one degree of freedom, `(θ, ζ)` with
//! `ζ = σ² / 2`, and `ζ(θ)` is known in closed form:
//! - flat phase, with the convergence-rate law (10.74) on the orbit: `ζ_a = ζ_a*(θ_a)`
//!   (10.79a with `ζ_a+ = ζ_a*(θ_a+)`), the ankle torque `u_A` making `dζ_a/dθ_a = ζ_a*'`;
//! - roll: `ζ_u(θ_u) = ζ_u+ − V_u(θ_u)` with `V_u = ∫ I_u G_N dθ` ((10.43), (10.65));
//! - the switch (10.49): `ζ_u+ = (δ_a^u)² ζ_a-`, `δ_a^u = I_u(θ_u+) / I_a(θ_a-)` (the
//!   joints' rates are continuous, (10.8), and `σ = I θ'`; this is (10.52));
//! - the impact (10.53): `ζ_a+ = (δ_u^a)² ζ_u-`, `δ_u^a = σ_a+ / σ_u-` of the impact map
//!   (10.6) applied on `Z_u` (this is (10.59)).
//!
//! The orbit is periodic when `γ_0` is (10.110), and exponentially stable on the hybrid
//! zero dynamics when (10.89) holds: `0 < (δ_u^a)² (δ_a^u)² e^{k_a (θ_a- − θ_a+)} < 1` (the
//! book prints `(δ_a^a)²` for `(δ_a^u)²` there, SEED-ROBOTS B4.5).
//!
//! [`complete`] fills the coefficients that impact invariance fixes: `β_0`, `β_1` from the
//! flat phase's end (10.103), (10.106); `α_0`, `α_1` and `θ_a+` from the impact at the
//! roll's end (10.104), (10.108); `γ_0` from (10.110).

use super::{DEGREE, FLAT_OUTPUTS, FeetGait, OnManifold, ROLL_OUTPUTS, phase_at, phase_row};
use nalgebra::DVector;
use walker_physics::feet::hybrid::FootState;
use walker_physics::feet::impact::FootImpact;
use walker_physics::feet::{Feet, INPUTS, Phase, SOLE, STANCE_ANKLE};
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
    /// `δ_a^u` (10.52) and `δ_u^a` (10.59).
    pub delta_au: f64,
    pub delta_ua: f64,
    /// `V_u(θ_u-)` and its largest value over the roll.
    pub v_roll_minus: f64,
    pub v_roll_max: f64,
    /// `ζ_a-` (= `γ_m`), `ζ_u+`, `ζ_u-`, `ζ_a+` on the orbit.
    pub zeta_a_minus: f64,
    pub zeta_u_plus: f64,
    pub zeta_u_minus: f64,
    pub zeta_a_plus: f64,
    /// The slope of the restricted Poincaré map (10.85): `(δ_u^a)² (δ_a^u)² e^{k_a Δθ_a}`.
    pub slope: f64,
    /// Step length (stance toe to the landing toe, m), time (s), speed (10.111).
    pub step_length: f64,
    pub step_time: f64,
    pub speed: f64,
    /// The flat phase's and the roll's durations (s).
    pub flat_time: f64,
    /// (10.113): `(1 / L_s) ∫ Σ |q_k' u_k| dt` (J/m).
    pub cost: f64,
    /// The impact at the roll's end.
    pub impact: FootImpact,
    /// The post-impact state of the orbit (the start of a step).
    pub x_plus: FootState,
    /// Whether the robot can walk the orbit: `ζ > 0` at every sample of both phases
    /// (HGW3.F, (10.87); where it is not, the samples take `ζ` as a tiny positive number so
    /// that a design can still measure how far off it is), and every quantity finite.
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

/// Fills the coefficients impact invariance fixes (see the module's documentation), in the
/// order they depend on each other: the impact needs only the roll's end (`β_5`, `β_6`,
/// `θ_u±`) and gives `θ_a+`, which the flat phase's end rates (hence `β_1`) need.
pub fn complete(model: &Feet, gait: &FeetGait, n: usize) -> FeetGait {
    let mut g = gait.clone();
    g.theta_u[0] = g.theta_a[1];
    // (10.104), (10.108): the flat phase starts where the impact puts the robot.
    let pre = g.on_manifold(model, Phase::Roll, 1.0);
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
    // (10.103), (10.106): the roll starts where the flat phase ends, at the same rates.
    let end = g.on_manifold(model, Phase::Flat, 1.0);
    let span_u = g.theta_u[1] - g.theta_u[0];
    for (r, &i) in ROLL_OUTPUTS.iter().enumerate() {
        g.beta[r][0] = end.q[i];
        g.beta[r][1] = end.q[i] + end.lambda[i] * span_u / DEGREE as f64;
    }
    // (10.110), once the roll's potential and the δ's are known.
    if let Some(o) = Orbit::quantities(model, &g, n) {
        let m = g.gamma.len() - 1;
        g.gamma[0] = o.delta_ua.powi(2) * (o.delta_au.powi(2) * g.gamma[m] - o.v_roll_minus);
    }
    g
}

/// The roll's potential and the δ's, which (10.110) needs.
struct Quantities {
    delta_au: f64,
    delta_ua: f64,
    v_roll_minus: f64,
    roll: Vec<OnManifold>,
    v: Vec<f64>,
}

impl Orbit {
    fn quantities(model: &Feet, g: &FeetGait, n: usize) -> Option<Quantities> {
        let end = g.on_manifold(model, Phase::Flat, 1.0);
        let start = g.on_manifold(model, Phase::Roll, 0.0);
        let delta_au = inertia(model, &start, SOLE) / inertia(model, &end, STANCE_ANKLE);
        let (roll, v) = roll_potential(model, g, n);
        let pre = g.on_manifold(model, Phase::Roll, 1.0);
        let imp = model.impact(&pre.q, &pre.lambda)?;
        let sigma_u = inertia(model, &pre, SOLE);
        let sigma_a = (model.tree.mass_matrix(&imp.q) * &imp.dq)[STANCE_ANKLE];
        Some(Quantities {
            delta_au,
            delta_ua: sigma_a / sigma_u,
            v_roll_minus: *v.last()?,
            roll,
            v,
        })
    }

    /// Samples the orbit of a completed gait at `n + 1` phases in each phase. `None` where
    /// it is undefined (a singular impact).
    pub fn new(model: &Feet, g: &FeetGait, n: usize) -> Option<Orbit> {
        let t = &model.tree;
        let q = Orbit::quantities(model, g, n)?;
        let m = g.gamma.len() - 1;
        let zeta_a_minus = g.gamma[m];
        let zeta_u_plus = q.delta_au.powi(2) * zeta_a_minus;
        let (roll, v) = (&q.roll, &q.v);
        let v_roll_minus = q.v_roll_minus;
        let v_roll_max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let zeta_u_minus = zeta_u_plus - v_roll_minus;
        let zeta_a_plus = q.delta_ua.powi(2) * zeta_u_minus;
        let mut samples = Vec::with_capacity(2 * n + 2);
        let mut time = 0.0;
        let mut cost = 0.0;
        let mut flat_time = 0.0;
        let mut exists = true;
        for phase in [Phase::Flat, Phase::Roll] {
            let mut last: Option<(f64, f64, f64)> = None; // θ, 1/θ', Σ|λ u|
            for i in 0..=n {
                let s = i as f64 / n as f64;
                let (on, zeta) = match phase {
                    Phase::Flat => (
                        g.on_manifold(model, phase, s),
                        g.momentum(g.theta_a[0] + s * (g.theta_a[1] - g.theta_a[0]))
                            .0,
                    ),
                    Phase::Roll => (roll[i].clone(), zeta_u_plus - v[i]),
                };
                let row = if phase == Phase::Flat {
                    STANCE_ANKLE
                } else {
                    SOLE
                };
                let d = t.mass_matrix(&on.q);
                let dl = &d * &on.lambda;
                let inertia = dl[row];
                exists &= zeta > 0.0 && inertia.is_finite() && inertia != 0.0;
                let rate = (2.0 * zeta.max(1e-9)).sqrt() / inertia.abs().max(1e-12);
                let dq = rates(&on, rate);
                let c1 = t.coriolis(&on.q, &on.lambda);
                let grav = t.gravity(&on.q);
                let fric = t.friction.component_mul(&dq);
                let d2 = &d * &on.lambda2;
                // θ'' from the momentum's row: its input is the law's (flat) or none (roll).
                let accel = match phase {
                    Phase::Flat => {
                        let dzeta = g.momentum(on.theta).1;
                        (dzeta / inertia - (d2[row] + c1[row]) * rate * rate) / inertia
                    }
                    Phase::Roll => -((d2[row] + c1[row]) * rate * rate + grav[row]) / inertia,
                };
                let ddq = &on.lambda * accel + &on.lambda2 * (rate * rate);
                let full = &d * &ddq + &c1 * (rate * rate) + &grav + &fric;
                let u = full.rows(0, INPUTS).clone_owned();
                let motion = model.motion(phase, &on.q, &dq, &u)?;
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
        let span_a = g.theta_a[1] - g.theta_a[0];
        exists &= time.is_finite()
            && time > 0.0
            && step_length.is_finite()
            && step_length > 0.0
            && cost.is_finite()
            && x_plus.iter().chain(x_minus.iter()).all(|v| v.is_finite());
        Some(Orbit {
            exists,
            delta_au: q.delta_au,
            delta_ua: q.delta_ua,
            v_roll_minus,
            v_roll_max,
            zeta_a_minus,
            zeta_u_plus,
            zeta_u_minus,
            zeta_a_plus,
            slope: q.delta_ua.powi(2) * q.delta_au.powi(2) * (g.k_a * span_a).exp(),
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
}
