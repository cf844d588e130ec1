//! Gait design with feet (book §10.5): the free Bézier coefficients, the momentum's, the
//! phases' ends and `k_a`, chosen by the SQP of [`crate::design::nlp`] to minimise (10.113)
//! subject to EC1 and IEC1–IEC8, on the hybrid zero dynamics of [`super::orbit`] (no time
//! integration). Impact invariance ((10.103)–(10.110)) is built in by
//! [`super::orbit::complete`], so every iterate has a hybrid zero dynamics.
//!
//! **Variables** (63 for a gait with a roll and the convergence-rate law). `α_2 .. α_6` of
//! the five flat outputs (25), `β_2 .. β_6` of the six roll outputs (30, none for a
//! flat-footed gait), the ankle law's: `γ_1 .. γ_5` of `ζ_a*` (5, in units of
//! 1000 (kg m²/s)²) and `k_a` for (10.74), the shaping torque's Bézier coefficients (6, in
//! units of 10 N m) for §10.4.2, none for the FRI law of (11.8) (its FRI is the spec's);
//! `θ_a-`, and `θ_u-` with a roll.
//!
//! **Constraints**, each scaled to a unit of its own ([`Constraint`]): EC1 the speed
//! (10.111); the landing foot flat and at the ground at the step's end (HI3.F). IEC1 the
//! map's slope (10.89) between [`DesignSpec::min_slope`] (0; §10.8 asks for an unstable
//! gait) and [`DesignSpec::max_slope`]; IEC2 friction (10.112) and IEC3 a positive
//! normal force in both phases and in the landing impulse; IEC4 the swing sole above the
//! ground; IEC5 the centre of pressure inside the sole with a margin while flat (10.114),
//! the FRI ahead of the toe as the roll begins, the foot rolling (`q_N < π`) throughout the
//! roll, the landing impulse inside the landing sole; IEC6 the old stance toe lifting after
//! the impact; IEC7 knees flexed, ankles within reach, the hip high, the torso upright;
//! IEC8 the torque limits. Also: `ζ_a* > 0` (10.87), `ζ_a > 0` and `ζ_u > 0` on the orbit
//! ((10.118b)), virtual inertias of one sign (HGW3.F), phases of some length, `k_a ≤ 0`.
//!
//! **The start** is a stick-figure gait built by inverse kinematics (the hip advancing one
//! step length at a constant height, the torso upright, the stance foot rolling over the
//! last part of the step, the swing ankle on an arc to the next footprint), fitted by the
//! Bézier polynomials.

use super::orbit::{Orbit, complete};
use super::{AnkleLaw, DEGREE, FLAT_OUTPUTS, FeetGait, MOMENTUM_DEGREE, ROLL_OUTPUTS, phase_at};
use crate::design::nlp::{self, Evaluation, Problem, SqpSettings, Status};
use crate::gait::bezier;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::{FRAC_PI_2, PI};
use walker_physics::feet::impact::wrap;
use walker_physics::feet::{DOF, Feet, INPUTS, Phase, SOLE, STANCE_ANKLE};

/// What a gait must do.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpec {
    /// EC1, m/s.
    pub speed: f64,
    /// The ground's friction coefficient (book ch. 6: 0.6).
    pub mu: f64,
    /// IEC1: the largest slope of the restricted map (10.89) (below 1: stable).
    pub max_slope: f64,
    /// IEC1: the least slope (0; above 1 designs the unstable gait of §10.8).
    pub min_slope: f64,
    /// Whether the stance foot rolls on its toe (a flat-footed gait, §10.7, if not).
    pub roll: bool,
    /// The ankle law the gait is designed for; a shaping law's torque is a start, which the
    /// design changes (only its degree is kept), an FRI law's profile is kept.
    pub law: AnkleLaw,
    /// IEC5: the centre of pressure this far inside the sole's ends while flat (m).
    pub cop_margin: f64,
    /// IEC4: the swing sole's clearance at mid-step (m).
    pub clearance: f64,
    /// IEC3: the least normal force, a fraction of the weight.
    pub min_normal: f64,
    /// IEC7: the least hip height (m).
    pub min_hip_height: f64,
    /// IEC8: the fraction of each joint's torque limit the orbit may use (1: all of it; less
    /// leaves the feedback room before the limits clip it).
    pub torque_margin: f64,
    /// Samples of each phase.
    pub samples: usize,
}

impl Default for DesignSpec {
    fn default() -> Self {
        DesignSpec {
            speed: 1.0,
            mu: 0.6,
            max_slope: 0.8,
            min_slope: 0.0,
            roll: true,
            law: AnkleLaw::ConvergenceRate,
            cop_margin: 0.02,
            clearance: 0.03,
            min_normal: 0.2,
            min_hip_height: 0.6,
            torque_margin: 1.0,
            samples: 20,
        }
    }
}

/// Each constraint's kind, for reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    Speed,
    LandingHeight,
    LandingFlat,
    Slope,
    Friction,
    NormalForce,
    SwingHeight,
    CopInside,
    FriAhead,
    Rolling,
    ImpulseInside,
    Liftoff,
    Knee,
    Ankle,
    Hip,
    Torso,
    Torque,
    Momentum,
    Inertia,
    Span,
    Rate,
}

impl Constraint {
    pub fn describe(self) -> &'static str {
        match self {
            Constraint::Speed => "the speed (EC1, (10.111))",
            Constraint::LandingHeight => "the landing sole at the ground (HI3.F)",
            Constraint::LandingFlat => "the landing sole flat (HI3.F)",
            Constraint::Slope => "the stability of the map (IEC1, (10.89))",
            Constraint::Friction => "friction (IEC2, (10.112))",
            Constraint::NormalForce => "a positive normal force (IEC3)",
            Constraint::SwingHeight => "the swing sole above the ground (IEC4)",
            Constraint::CopInside => "the centre of pressure inside the sole (IEC5, (10.114))",
            Constraint::FriAhead => "the FRI ahead of the toe as the roll begins (IEC5)",
            Constraint::Rolling => "the stance foot rolling through the roll",
            Constraint::ImpulseInside => "the landing impulse inside the landing sole",
            Constraint::Liftoff => "the stance foot lifting after the impact (IEC6)",
            Constraint::Knee => "knees flexed (IEC7)",
            Constraint::Ankle => "ankles within reach (IEC7)",
            Constraint::Hip => "the hip height (IEC7)",
            Constraint::Torso => "an upright torso (IEC7)",
            Constraint::Torque => "the torque limits (IEC8)",
            Constraint::Momentum => "a positive momentum (10.87)",
            Constraint::Inertia => "a virtual inertia of one sign (HGW3.F)",
            Constraint::Span => "phases of some length",
            Constraint::Rate => "k_a at most 0",
        }
    }
}

const GAMMA_UNIT: f64 = 1000.0;
const TORQUE_UNIT: f64 = 10.0;
/// The degree of a designed shaping torque (as `ζ_a*`'s, §10.6's `m = 5`).
pub const SHAPING_DEGREE: usize = MOMENTUM_DEGREE;

/// The number of variables of a gait like `template` (see the module's documentation).
pub fn variables(template: &FeetGait) -> usize {
    variables_of(template).len()
}

/// The gait a vector of variables makes (completed by impact invariance).
pub fn gait_of(model: &Feet, template: &FeetGait, z: &DVector<f64>, samples: usize) -> FeetGait {
    let mut g = template.clone();
    let mut i = 0;
    let mut next = || {
        i += 1;
        z[i - 1]
    };
    for row in g.alpha.iter_mut().chain(g.beta.iter_mut()) {
        for v in row[2..=DEGREE].iter_mut() {
            *v = next();
        }
    }
    match &mut g.ankle_law {
        AnkleLaw::ConvergenceRate => {
            for k in 1..=MOMENTUM_DEGREE {
                g.gamma[k] = next() * GAMMA_UNIT;
            }
        }
        AnkleLaw::Shaping { torque } => {
            for v in torque.iter_mut() {
                *v = next() * TORQUE_UNIT;
            }
        }
        AnkleLaw::Fri { .. } => {}
    }
    g.theta_a[1] = next();
    if g.rolls() {
        g.theta_u[1] = next();
    }
    if g.ankle_law == AnkleLaw::ConvergenceRate {
        g.k_a = next();
    }
    complete(model, &g, samples)
}

/// The variables of a gait.
pub fn variables_of(g: &FeetGait) -> DVector<f64> {
    let mut z = Vec::new();
    for row in g.alpha.iter().chain(&g.beta) {
        z.extend_from_slice(&row[2..=DEGREE]);
    }
    match &g.ankle_law {
        AnkleLaw::ConvergenceRate => z.extend(g.gamma[1..].iter().map(|v| v / GAMMA_UNIT)),
        AnkleLaw::Shaping { torque } => z.extend(torque.iter().map(|v| v / TORQUE_UNIT)),
        AnkleLaw::Fri { .. } => {}
    }
    z.push(g.theta_a[1]);
    if g.rolls() {
        z.push(g.theta_u[1]);
    }
    if g.ankle_law == AnkleLaw::ConvergenceRate {
        z.push(g.k_a);
    }
    DVector::from_vec(z)
}

/// The design problem.
pub struct FeetDesign<'a> {
    pub model: &'a Feet,
    pub spec: &'a DesignSpec,
    pub template: FeetGait,
    /// The torso (the root link; its lean is bounded).
    pub root: usize,
}

/// Rows of the evaluation, with their kinds.
#[derive(Default)]
struct Rows {
    eq: Vec<(Constraint, f64)>,
    ineq: Vec<(Constraint, f64)>,
}

impl<'a> FeetDesign<'a> {
    pub fn new(model: &'a Feet, spec: &'a DesignSpec, template: FeetGait) -> FeetDesign<'a> {
        let root = model.tree.root_link;
        FeetDesign {
            model,
            spec,
            template,
            root,
        }
    }

    fn rows(&self, z: &DVector<f64>) -> Option<(f64, Rows)> {
        let (model, spec) = (self.model, self.spec);
        let g = gait_of(model, &self.template, z, spec.samples);
        let o = Orbit::new(model, &g, spec.samples)?;
        let weight = model.tree.mass() * model.tree.gravity_acceleration();
        let mut r = Rows::default();
        let last = o.samples.last()?;
        r.eq.push((Constraint::Speed, (o.speed - spec.speed) / spec.speed));
        r.eq.push((Constraint::LandingHeight, last.swing_heel.y / 0.01));
        r.eq.push((Constraint::LandingFlat, o.impact.tilt / 0.01));
        r.ineq
            .push((Constraint::Slope, (o.slope - spec.max_slope) / 0.1));
        if spec.min_slope > 0.0 {
            r.ineq
                .push((Constraint::Slope, (spec.min_slope - o.slope) / 0.1));
        }
        let n = o.samples.len();
        let mut first_roll = true;
        for (i, s) in o.samples.iter().enumerate() {
            let f = s.force;
            r.ineq.push((
                Constraint::Friction,
                (f.x.abs() - spec.mu * f.y) / weight * 10.0,
            ));
            r.ineq.push((
                Constraint::NormalForce,
                (spec.min_normal * weight - f.y) / weight * 10.0,
            ));
            if i + 1 < n {
                let sigma = i as f64 / (n - 1) as f64;
                let want = spec.clearance * 4.0 * sigma * (1.0 - sigma);
                let low = s.swing_toe.y.min(s.swing_heel.y);
                r.ineq.push((Constraint::SwingHeight, (want - low) / 0.01));
            }
            match s.phase {
                Phase::Flat => {
                    r.ineq
                        .push((Constraint::CopInside, (s.cop + spec.cop_margin) / 0.01));
                    r.ineq.push((
                        Constraint::CopInside,
                        (-model.sole + spec.cop_margin - s.cop) / 0.01,
                    ));
                    if g.ankle_law != AnkleLaw::ConvergenceRate {
                        r.ineq.push((
                            Constraint::Momentum,
                            (0.05 * o.zeta_a_minus.abs() - s.zeta) / 100.0,
                        ));
                    }
                }
                Phase::Roll => {
                    if first_roll {
                        r.ineq.push((Constraint::FriAhead, (0.01 - s.fri) / 0.01));
                        first_roll = false;
                    } else {
                        r.ineq
                            .push((Constraint::Rolling, (s.q[SOLE] - PI + 0.005) / 0.01));
                    }
                    r.ineq.push((
                        Constraint::Momentum,
                        (0.05 * o.zeta_u_plus - s.zeta) / 100.0,
                    ));
                }
            }
            for knee in [2, 3] {
                r.ineq.push((Constraint::Knee, (s.q[knee] + 0.05) / 0.1));
            }
            for ankle in [4, 5] {
                r.ineq.push((
                    Constraint::Ankle,
                    ((s.q[ankle] - FRAC_PI_2).abs() - 0.9) / 0.1,
                ));
            }
            r.ineq
                .push((Constraint::Hip, (spec.min_hip_height - s.hip.y) / 0.05));
            let torso = wrap(model.link_angle(self.root, &s.q) - FRAC_PI_2);
            r.ineq.push((Constraint::Torso, (torso.abs() - 0.3) / 0.1));
            for k in 0..INPUTS {
                let limit = model.tree.torque_limits[k] * spec.torque_margin;
                r.ineq
                    .push((Constraint::Torque, (s.u[k].abs() - limit) / limit * 10.0));
            }
            let first = if s.phase == Phase::Flat {
                o.samples[0].inertia
            } else {
                o.samples.iter().find(|x| x.phase == Phase::Roll)?.inertia
            };
            r.ineq.push((Constraint::Inertia, 0.2 - s.inertia / first));
        }
        let imp = &o.impact;
        r.ineq
            .push((Constraint::NormalForce, (1.0 - imp.impulse.y) / 1.0));
        r.ineq.push((
            Constraint::Friction,
            (imp.impulse.x.abs() - spec.mu * imp.impulse.y) / 1.0,
        ));
        r.ineq
            .push((Constraint::ImpulseInside, (imp.impulse_cop + 0.005) / 0.01));
        r.ineq.push((
            Constraint::ImpulseInside,
            (-model.sole + 0.005 - imp.impulse_cop) / 0.01,
        ));
        r.ineq.push((Constraint::Liftoff, (0.05 - imp.lift) / 0.05));
        if g.ankle_law == AnkleLaw::ConvergenceRate {
            for gk in &g.gamma {
                r.ineq.push((Constraint::Momentum, (50.0 - gk) / 100.0));
            }
        }
        r.ineq
            .push((Constraint::Momentum, (50.0 - o.zeta_a_minus) / 100.0));
        r.ineq.push((
            Constraint::Span,
            (0.05 - (g.theta_a[1] - g.theta_a[0])) / 0.01,
        ));
        if g.rolls() {
            r.ineq.push((
                Constraint::Span,
                (0.05 - (g.theta_u[1] - g.theta_u[0])) / 0.01,
            ));
        }
        if g.ankle_law == AnkleLaw::ConvergenceRate {
            r.ineq.push((Constraint::Rate, g.k_a / 0.1));
            r.ineq.push((Constraint::Rate, (-5.0 - g.k_a) / 0.1));
        }
        Some((o.cost / 100.0, r))
    }

    /// The constraints violated at `z`, worst first (for a report).
    pub fn violated(&self, z: &DVector<f64>) -> Vec<(Constraint, f64)> {
        let Some((_, r)) = self.rows(z) else {
            return Vec::new();
        };
        let mut v: Vec<(Constraint, f64)> =
            r.eq.iter()
                .map(|(c, x)| (*c, x.abs()))
                .chain(r.ineq.iter().copied())
                .filter(|(_, x)| *x > 1e-6)
                .collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v
    }
}

impl Problem for FeetDesign<'_> {
    fn evaluate(&self, z: &DVector<f64>) -> Option<Evaluation> {
        let (cost, r) = self.rows(z)?;
        Some(Evaluation {
            cost,
            eq: DVector::from_iterator(r.eq.len(), r.eq.iter().map(|x| x.1)),
            ineq: DVector::from_iterator(r.ineq.len(), r.ineq.iter().map(|x| x.1)),
        })
    }
}

/// Two links of one length reaching from `from` to `to`, the middle joint ahead (+x) of
/// the line: the absolute angles of the first and second link (each from its proximal end).
fn two_links(from: (f64, f64), to: (f64, f64), length: f64) -> (f64, f64) {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let d = dx.hypot(dy).min(2.0 * length * 0.999);
    let phi = dy.atan2(dx);
    let beta = (d / (2.0 * length)).acos();
    (phi + beta, phi - beta)
}

/// A stick-figure start for `spec` (a roll or not, its ankle law): see the module's
/// documentation.
pub fn initial_guess(model: &Feet, spec: &DesignSpec) -> FeetGait {
    let speed = spec.speed;
    let length = 0.4; // femur and tibia (both robots of the book)
    let step = 0.45;
    // A flat-footed gait: no roll, the hip centred over the step.
    let (roll_from, roll_angle, hip_from) = if spec.roll {
        (0.55, 0.25, -0.23)
    } else {
        (1.0, 0.0, model.ankle.x - 0.5 * step)
    };
    let hip_y = 0.74 + model.ankle.y;
    let shift = model.sole_angle(0, &DVector::zeros(DOF))
        - model.link_angle(model.feet[0].link, &DVector::zeros(DOF));
    let ankle0 = model.ankle;
    let rotate = |p: nalgebra::Vector2<f64>, a: f64| {
        nalgebra::Vector2::new(p.x * a.cos() - p.y * a.sin(), p.x * a.sin() + p.y * a.cos())
    };
    let sole_at = |sigma: f64| {
        if sigma <= roll_from {
            PI
        } else {
            PI - roll_angle * ((sigma - roll_from) / (1.0 - roll_from)).powi(2)
        }
    };
    let pose = |sigma: f64| -> DVector<f64> {
        let q_n = sole_at(sigma);
        let stance_ankle = rotate(ankle0, q_n - PI);
        let hip = (hip_from + step * sigma, hip_y);
        // The swing foot: rolled on its toe at −step at the start, flat at +step at the end.
        let sw_sole = sole_at(1.0) + (PI - sole_at(1.0)) * (sigma / 0.8).min(1.0);
        let start = rotate(ankle0, sole_at(1.0) - PI) + nalgebra::Vector2::new(-step, 0.0);
        let end = ankle0 + nalgebra::Vector2::new(step, 0.0);
        let smooth = sigma * sigma * (3.0 - 2.0 * sigma);
        let sw_ankle = (
            start.x + (end.x - start.x) * smooth,
            start.y + (end.y - start.y) * sigma + 0.07 * (PI * sigma).sin(),
        );
        let torso = FRAC_PI_2;
        let (fem1, tib1) = {
            // From the ankle up: the knee ahead, so solve hip → ankle.
            two_links(hip, (stance_ankle.x, stance_ankle.y), length)
        };
        let (fem2, tib2) = two_links(hip, sw_ankle, length);
        let foot1 = q_n - shift;
        let foot2 = sw_sole - shift;
        let mut q = DVector::zeros(DOF);
        q[0] = fem1 - torso;
        q[1] = fem2 - torso;
        q[2] = tib1 - fem1;
        q[3] = tib2 - fem2;
        q[4] = foot1 - tib1;
        q[5] = foot2 - tib2;
        q[SOLE] = q_n;
        // Hips near π in [0, 2π), the other joints in (−π, π]: continuous along the step.
        for (i, v) in q.iter_mut().enumerate().take(SOLE) {
            *v = if i < 2 {
                v.rem_euclid(2.0 * PI)
            } else {
                wrap(*v)
            };
        }
        q
    };
    let samples = 60;
    let poses: Vec<(f64, DVector<f64>)> = (0..=samples)
        .map(|i| i as f64 / samples as f64)
        .map(|s| (s, pose(s)))
        .collect();
    let theta = |q: &DVector<f64>| phase_at(model, q);
    let theta_plus = theta(&poses[0].1);
    let split = poses
        .iter()
        .position(|(s, _)| *s >= roll_from)
        .unwrap_or(samples);
    let theta_switch = theta(&poses[split].1);
    let theta_minus = theta(&poses[samples].1);
    let fit = |rows: &[usize], range: &[(f64, DVector<f64>)], a: f64, b: f64| -> Vec<Vec<f64>> {
        // Least squares in the Bernstein basis.
        let m = DEGREE;
        let rows_of_basis: Vec<Vec<f64>> = range
            .iter()
            .map(|(_, q)| bezier::basis(m, ((theta(q) - a) / (b - a)).clamp(0.0, 1.0)))
            .collect();
        let basis = DMatrix::from_fn(range.len(), m + 1, |i, k| rows_of_basis[i][k]);
        let svd = basis.clone().svd(true, true);
        rows.iter()
            .map(|&i| {
                let y = DVector::from_iterator(range.len(), range.iter().map(|(_, q)| q[i]));
                let x = svd.solve(&y, 1e-12).expect("least squares");
                x.iter().copied().collect()
            })
            .collect()
    };
    let alpha = fit(&FLAT_OUTPUTS, &poses[..=split], theta_plus, theta_switch);
    let beta = if spec.roll {
        fit(&ROLL_OUTPUTS, &poses[split..], theta_switch, theta_minus)
    } else {
        Vec::new()
    };
    let mut g = FeetGait {
        name: format!("{}-{speed:.1}", model.name),
        robot: model.name.clone(),
        alpha,
        beta,
        gamma: vec![0.0; MOMENTUM_DEGREE + 1],
        k_a: -1.0,
        theta_a: [theta_plus, theta_switch],
        theta_u: if spec.roll {
            [theta_switch, theta_minus]
        } else {
            [0.0; 2]
        },
        ankle_law: spec.law.clone(),
        speed,
    };
    match &mut g.ankle_law {
        AnkleLaw::ConvergenceRate => {
            // ζ_a* from the speed: σ_a ≈ I_a θ', θ' ≈ v / (leg length).
            let mid = g.on_manifold(model, Phase::Flat, 0.5);
            let inertia = (model.tree.mass_matrix(&mid.q) * &mid.lambda)[STANCE_ANKLE];
            let zeta = 0.5 * (inertia * speed / hip_y).powi(2);
            g.gamma = vec![zeta; MOMENTUM_DEGREE + 1];
        }
        AnkleLaw::Shaping { torque } => {
            if torque.is_empty() {
                *torque = vec![0.0; SHAPING_DEGREE + 1];
            }
            g.gamma.clear();
            g.k_a = 0.0;
        }
        AnkleLaw::Fri { .. } => {
            g.gamma.clear();
            g.k_a = 0.0;
        }
    }
    complete(model, &g, 20)
}

/// The outcome of a design.
#[derive(Debug, Clone)]
pub struct Designed {
    pub gait: FeetGait,
    pub orbit: Option<Orbit>,
    pub status: Status,
    pub iterations: usize,
    pub evaluations: usize,
    pub violation: f64,
    pub violated: Vec<(Constraint, f64)>,
}

/// The steps in which [`design`] raises the least slope of an unstable design.
const SLOPE_STEP: f64 = 0.15;

/// Designs a gait for `spec` from the stick-figure start. An unstable gait (a least slope
/// above 1, §10.8) is reached by continuation: a stable gait first, then the least slope
/// raised in steps of [`SLOPE_STEP`], each design starting from the last (started at the
/// stick figure, whose slope is below 1, the SQP steps into gaits whose momentum does not
/// stay positive and stalls there).
pub fn design(
    model: &Feet,
    spec: &DesignSpec,
    settings: &SqpSettings,
    progress: &mut dyn FnMut(&nlp::Progress),
) -> Result<Designed, String> {
    let start = initial_guess(model, spec);
    if spec.min_slope <= 1.0 {
        return design_from(model, spec, start, settings, progress);
    }
    let mut stage = DesignSpec {
        min_slope: 0.0,
        max_slope: spec.max_slope.min(0.95),
        ..spec.clone()
    };
    let mut designed = design_from(model, &stage, start, settings, progress)?;
    let mut least = 1.0;
    while least < spec.min_slope {
        least = (least + SLOPE_STEP).min(spec.min_slope);
        stage = DesignSpec {
            min_slope: least,
            ..spec.clone()
        };
        designed = design_from(model, &stage, designed.gait, settings, progress)?;
    }
    Ok(designed)
}

/// Designs a gait for `spec` from `start` (a gait of the spec's kind: a roll or not, the
/// same ankle law), e.g. a gait designed to a nearby spec.
pub fn design_from(
    model: &Feet,
    spec: &DesignSpec,
    start: FeetGait,
    settings: &SqpSettings,
    progress: &mut dyn FnMut(&nlp::Progress),
) -> Result<Designed, String> {
    let same_law = std::mem::discriminant(&start.ankle_law) == std::mem::discriminant(&spec.law);
    if start.rolls() != spec.roll || !same_law {
        return Err(format!(
            "the start gait `{}` is not of the spec's kind (a roll: {} against {}; its ankle \
             law against the spec's)",
            start.name,
            start.rolls(),
            spec.roll
        ));
    }
    let mut start = start;
    if let (AnkleLaw::Fri { .. }, law) = (&start.ankle_law, &spec.law) {
        start.ankle_law = law.clone();
    }
    // Another law's ζ_a* and k_a (a file may carry them) are neither variables nor used.
    if start.ankle_law != AnkleLaw::ConvergenceRate {
        start.gamma.clear();
        start.k_a = 0.0;
    }
    let start = complete(model, &start, spec.samples);
    let problem = FeetDesign::new(model, spec, start.clone());
    let z0 = variables_of(&start);
    let solution = nlp::minimize(&problem, &z0, settings, progress)
        .map_err(|e| format!("the start `{}` is not a usable gait: {e}", start.name))?;
    // γ_0 once more on a finer roll, so that the orbit closes on 200 samples too.
    let mut gait = complete(
        model,
        &gait_of(model, &start, &solution.z, spec.samples),
        200,
    );
    gait.speed = spec.speed;
    let orbit = Orbit::new(model, &gait, 200);
    Ok(Designed {
        violated: problem.violated(&solution.z),
        violation: solution.evaluation.violation(),
        gait,
        orbit,
        status: solution.status,
        iterations: solution.iterations,
        evaluations: solution.evaluations,
    })
}
