//! The one-step transition gait between two gaits, book §7.2 (7.11)–(7.13); the controller
//! that switches through it at impacts is [`crate::controllers::schedule::GaitSchedule`].
//!
//! From a gait α to a gait β the transition gait `(α→β)` starts where α's steps start and ends
//! where β's end: its first two columns continue α (so `Δ(S ∩ Z_α) ⊂ Z_(α→β)`, 7.12a), its
//! last two are β's (so `S ∩ Z_(α→β) = S ∩ Z_β`, 7.12b), and the middle columns are the
//! average (7.13). One step on `(α→β)` after an impact on α, then β.

use crate::gait::Gait;
use crate::gait::bezier::{Alpha, DEGREE};
use crate::gait::hzd::{OutputDynamics, conjugate_momentum, on_manifold};
use std::collections::HashMap;
use walker_physics::kinematics::Pose;
use walker_physics::{Model, Reaction, State, Torques};

/// The transition gait `(α→β)` of book (7.11) and (7.13), all of degree M = 6.
pub fn transition(a: &Gait, b: &Gait) -> Gait {
    let (ta_p, ta_m) = (a.theta_plus, a.theta_minus);
    let (tb_p, tb_m) = (b.theta_plus, b.theta_minus);
    let m = DEGREE;
    let mut alpha = Alpha::zeros();
    for i in 0..4 {
        let (ai, bi) = (a.alpha.row(i), b.alpha.row(i));
        alpha[(i, 0)] = ai[0];
        alpha[(i, 1)] = (tb_m - ta_p) / (ta_m - ta_p) * (ai[1] - ai[0]) + ai[0];
        for k in 2..=m - 2 {
            alpha[(i, k)] = 0.5 * (ai[k] + bi[k]);
        }
        alpha[(i, m - 1)] = (tb_m - ta_p) / (tb_m - tb_p) * (bi[m - 1] - bi[m]) + bi[m];
        alpha[(i, m)] = bi[m];
    }
    Gait {
        name: format!("{} → {}", a.name, b.name),
        alpha,
        theta_plus: ta_p,
        theta_minus: tb_m,
        x_minus: b.x_minus,
        source: Some("transition gait, book (7.11)–(7.13)".into()),
        stats: None,
        phase: a.phase,
    }
}

/// Phase intervals at which [`StanceForces`] samples a step (the design's, thesis §3.5.3).
pub const FRICTION_SAMPLES: usize = 40;

/// A step of a gait on its zero dynamics, as a function of the momentum σ+ it starts with:
/// the stance foot's ground reaction along it, for the friction check of transition steps.
///
/// On Z the state at phase θ is `(q(θ), λ(θ) θ')` and the input is u* (thesis 3.5). The
/// dynamics are quadratic in the rates, the joints' viscous friction linear, so u* and the
/// stance reaction of thesis (3.55) are exactly `a(θ) θ'² + b(θ) θ' + c(θ)`; the three
/// coefficients come from θ' = −1, 0, 1. Along the step `ζ = σ²/2` follows
/// `ζ(θ) = ζ+ − V_zero(θ)` (thesis 3.46–3.48) and `θ' = σ / I(θ)` (3.19, 3.24), so the whole
/// step's forces follow from σ+ without integrating anything.
#[derive(Debug, Clone, PartialEq)]
pub struct StanceForces {
    /// I(θ) at the samples (3.19).
    inertia: Vec<f64>,
    /// V_zero(θ) at the samples (3.46), V_zero(θ+) = 0.
    v_zero: Vec<f64>,
    /// `[a, b, c]` of F_T and of F_N at the samples, N.
    tangential: Vec<[f64; 3]>,
    normal: Vec<[f64; 3]>,
    /// `[a, b, c]` of each joint's u* at the samples, N m.
    torques: Vec<[[f64; 3]; 4]>,
    /// σ+/σ- of the impact that ends the step (3.27).
    delta: f64,
}

/// One step predicted by [`StanceForces::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedStep {
    /// The largest `|F_T / F_N|` along the step (infinite where F_N ≤ 0: the foot lifts).
    pub friction_ratio: f64,
    /// The largest `|u*_i|` along the step, N m.
    pub peak_torque: [f64; 4],
    /// σ- at the end of the step, and σ+ after its impact (3.27).
    pub sigma_minus: f64,
    pub sigma_plus_next: f64,
}

impl StanceForces {
    /// Samples `gait`'s step on `model` at [`FRICTION_SAMPLES`] intervals; `None` where u* is
    /// undefined (a singular decoupling matrix).
    pub fn new(model: &Model, gait: &Gait) -> Option<StanceForces> {
        let (tp, tm) = (gait.theta_plus, gait.theta_minus);
        let k = FRICTION_SAMPLES;
        let h = (tm - tp) / k as f64;
        let mg = model.total_mass() * model.params.gravity;
        let mut forces = StanceForces {
            inertia: Vec::with_capacity(k + 1),
            v_zero: Vec::with_capacity(k + 1),
            tangential: Vec::with_capacity(k + 1),
            normal: Vec::with_capacity(k + 1),
            torques: Vec::with_capacity(k + 1),
            delta: 0.0,
        };
        let mut last = 0.0;
        for j in 0..=k {
            let (q, lambda) = on_manifold(gait, tp + h * j as f64);
            let inertia = -(model.mass_matrix(&q) * lambda)[4];
            // κ2 = m g x_cm (3.23); V_zero = −∫ I κ2 dθ (3.46), by the trapezoidal rule.
            let kappa = mg * Pose::new(&q).position(model.first_moments()).x / model.total_mass();
            let v = match j {
                0 => 0.0,
                _ => forces.v_zero[j - 1] - 0.5 * h * (inertia * kappa + last),
            };
            last = inertia * kappa;
            let at = |rate: f64| {
                let x = State::new(q, lambda * rate);
                let u = OutputDynamics::new(model, gait, &x).u_star();
                u.iter()
                    .all(|v| v.is_finite())
                    .then(|| (model.ground_reaction(&x, &u, None), u))
            };
            let (back, still, ahead) = (at(-1.0)?, at(0.0)?, at(1.0)?);
            let fit = |f: &dyn Fn(&(Reaction, Torques)) -> f64| {
                let (m, c, p) = (f(&back), f(&still), f(&ahead));
                [0.5 * (p + m) - c, 0.5 * (p - m), c]
            };
            forces.inertia.push(inertia);
            forces.v_zero.push(v);
            forces.tangential.push(fit(&|(r, _)| r.tangential));
            forces.normal.push(fit(&|(r, _)| r.normal));
            forces
                .torques
                .push(std::array::from_fn(|i| fit(&|(_, u)| u[i])));
        }
        let (q, lambda) = on_manifold(gait, tm);
        let pre = State::new(q, lambda);
        let post = model.impact(&pre).post;
        forces.delta = conjugate_momentum(model, &post) / conjugate_momentum(model, &pre);
        Some(forces)
    }

    /// The step from the post-impact momentum `sigma_plus`, or `None` if it is not completed
    /// (ζ reaches zero before θ-: the walker falls back, 3.53).
    pub fn step(&self, sigma_plus: f64) -> Option<PredictedStep> {
        let zeta_plus = 0.5 * sigma_plus * sigma_plus;
        let mut ratio = 0.0f64;
        let mut peak_torque = [0.0f64; 4];
        let mut sigma = sigma_plus;
        for j in 0..self.inertia.len() {
            let zeta = zeta_plus - self.v_zero[j];
            if !(zeta > 0.0 && sigma_plus > 0.0) {
                return None;
            }
            sigma = (2.0 * zeta).sqrt();
            let rate = sigma / self.inertia[j];
            let eval = |[a, b, c]: [f64; 3]| (a * rate + b) * rate + c;
            let (ft, fnn) = (eval(self.tangential[j]), eval(self.normal[j]));
            ratio = ratio.max(if fnn > 0.0 {
                (ft / fnn).abs()
            } else {
                f64::INFINITY
            });
            for (peak, u) in peak_torque.iter_mut().zip(&self.torques[j]) {
                *peak = peak.max(eval(*u).abs());
            }
        }
        Some(PredictedStep {
            friction_ratio: ratio,
            peak_torque,
            sigma_minus: sigma,
            sigma_plus_next: self.delta * sigma,
        })
    }
}

/// A step's forces, cached by the gait's coefficients and phase range (a gait file's name
/// need not be unique).
type GaitKey = Vec<u64>;

fn key(gait: &Gait) -> GaitKey {
    gait.alpha
        .iter()
        .chain([&gait.theta_plus, &gait.theta_minus])
        .map(|v| v.to_bits())
        .collect()
}

/// β's steps after a transition are followed until σ+ changes by less than this, relatively
/// (the restricted map contracts by δ² ≈ 0.65 a step, 3.49: a few dozen steps).
const SETTLED: f64 = 1e-4;
const MAX_FOLLOWED_STEPS: usize = 60;

/// The friction check of the transition steps of book (7.11)–(7.13): a transition `(α→β)`
/// started at an impact is admitted if, on the zero dynamics, neither its step nor β's steps
/// after it (from where it ends to β's fixed point, 3.49) need more than `limit · μ` of the
/// friction cone or lift the stance foot. The forces of every gait checked are kept, so a
/// repeated check costs one pass over [`FRICTION_SAMPLES`] phases per step followed.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionCheck {
    /// The ground's friction coefficient.
    pub mu: f64,
    /// The fraction of μ a predicted step may use ([`FrictionCheck::LIMIT`]).
    pub limit: f64,
    /// The motors' torque limits, N m: a gentle step ([`FrictionCheck::gentle`]) needs at
    /// most `limit` of each on the zero dynamics. `None`: not checked.
    pub motors: Option<Torques>,
    forces: HashMap<GaitKey, Option<StanceForces>>,
    /// [`FrictionCheck::gentle`]'s searches, by the pair and the σ+ bucket searched from.
    gentle: HashMap<(GaitKey, GaitKey, i64), Option<Gait>>,
}

impl FrictionCheck {
    /// The fraction of μ a predicted step may use by default: the controllers are not on Z
    /// exactly (tracking errors, the 1 kHz hold), so the check keeps a margin.
    pub const LIMIT: f64 = 0.9;

    /// The check for a ground of friction coefficient `mu`, with [`FrictionCheck::LIMIT`].
    pub fn new(mu: f64) -> FrictionCheck {
        FrictionCheck {
            mu,
            limit: FrictionCheck::LIMIT,
            motors: None,
            forces: HashMap::new(),
            gentle: HashMap::new(),
        }
    }

    /// The check with the motors' torque limits for [`FrictionCheck::gentle`]'s steps.
    pub fn with_motors(self, motors: Torques) -> FrictionCheck {
        FrictionCheck {
            motors: Some(motors),
            ..self
        }
    }

    fn forces(&mut self, model: &Model, gait: &Gait) -> Option<&StanceForces> {
        self.forces
            .entry(key(gait))
            .or_insert_with(|| StanceForces::new(model, gait))
            .as_ref()
    }

    /// The largest `|F_T / F_N|` predicted from the post-impact momentum `sigma_plus` of α
    /// for one step on `(α→β)` and then β's steps to its fixed point (infinite if the stance
    /// foot lifts or a step is not completed).
    pub fn predicted(&mut self, model: &Model, from: &Gait, to: &Gait, sigma_plus: f64) -> f64 {
        self.predicted_through(model, &transition(from, to), to, sigma_plus)
    }

    /// [`FrictionCheck::predicted`] for the transition step `step` (any gait from α's
    /// post-impact manifold onto β's, such as [`FrictionCheck::gentle`]'s).
    fn predicted_through(&mut self, model: &Model, step: &Gait, to: &Gait, sigma: f64) -> f64 {
        let Some(first) = self.forces(model, step).and_then(|f| f.step(sigma)) else {
            return f64::INFINITY;
        };
        match self.forces(model, to) {
            Some(on) => followed(&first, on),
            None => f64::INFINITY,
        }
    }

    /// Whether the transition `(α→β)` may start at this impact, `post` being the state after
    /// it (on α's manifold, 7.12a).
    pub fn admits(&mut self, model: &Model, from: &Gait, to: &Gait, post: &State) -> bool {
        let sigma = conjugate_momentum(model, post);
        self.predicted(model, from, to, sigma) <= self.limit * self.mu
    }

    /// A transition step from α to β that this check admits from `post`, in place of the
    /// book's when that one would slip; `None` if none is found.
    ///
    /// (7.12) fixes only the first two columns (α's start: the step begins on Z_α's
    /// post-impact set) and the last two (β's end: it ends on S ∩ Z_β). The middle ones are
    /// free; the book takes their average (7.13) as one simple choice. Here they move away
    /// from that average, one coefficient at a time by a shrinking step (a compass search,
    /// deterministic), each move kept only if it lowers the predicted friction ratio, and the
    /// search stops as soon as the step and β's steps after it are predicted inside
    /// `limit · μ`. A candidate must also keep u* inside `limit` of the motors' limits along
    /// its step (a step the motors cannot follow lands early, off β's orbit), and the swing
    /// foot at least half of the book step's clearance in mid-step (no friction bought with a
    /// scuff).
    ///
    /// The search starts from σ+ rounded to a 1 % bucket, so its answer depends on the pair
    /// and the bucket only and is kept: a walker that repeats an impact near a fixed point
    /// searches once. The answer is then checked from the exact σ+.
    pub fn gentle(&mut self, model: &Model, from: &Gait, to: &Gait, post: &State) -> Option<Gait> {
        let sigma = conjugate_momentum(model, post);
        if !(sigma.is_finite() && sigma > 0.0) {
            return None;
        }
        let bucket = (sigma.ln() / SIGMA_BUCKET).round();
        let cache = (key(from), key(to), bucket as i64);
        let found = match self.gentle.get(&cache) {
            Some(found) => found.clone(),
            None => {
                let found = self.search(model, from, to, (bucket * SIGMA_BUCKET).exp());
                self.gentle.insert(cache, found.clone());
                found
            }
        }?;
        let on = self.forces(model, to)?.clone();
        let fits = StanceForces::new(model, &found)
            .and_then(|f| f.step(sigma))
            .is_some_and(|first| {
                self.fits(&first) && followed(&first, &on) <= self.limit * self.mu
            });
        fits.then_some(found)
    }

    /// Whether a predicted step's torques fit `limit` of the motors.
    fn fits(&self, step: &PredictedStep) -> bool {
        self.motors.is_none_or(|motors| {
            step.peak_torque
                .iter()
                .zip(motors.iter())
                .all(|(u, m)| *u <= self.limit * m)
        })
    }

    /// [`FrictionCheck::gentle`]'s compass search from σ+ = `sigma`.
    fn search(&mut self, model: &Model, from: &Gait, to: &Gait, sigma: f64) -> Option<Gait> {
        let book = transition(from, to);
        let on = self.forces(model, to)?.clone();
        let floor = 0.5 * clearance(model, &book);
        let target = self.limit * self.mu;
        let score = |g: &Gait| -> f64 {
            if clearance(model, g) < floor {
                return f64::INFINITY;
            }
            match StanceForces::new(model, g).and_then(|f| f.step(sigma)) {
                Some(first) if self.fits(&first) => followed(&first, &on),
                _ => f64::INFINITY,
            }
        };
        let mut best = book;
        let mut worst = score(&best);
        let mut evaluations = 0;
        let mut size = GENTLE_FIRST_MOVE;
        'search: while size >= GENTLE_LAST_MOVE {
            let mut moved = false;
            for k in 2..=DEGREE - 2 {
                for i in 0..4 {
                    for sign in [1.0, -1.0] {
                        if worst <= target || evaluations == GENTLE_EVALUATIONS {
                            break 'search;
                        }
                        evaluations += 1;
                        let mut g = best.clone();
                        g.alpha[(i, k)] += sign * size;
                        let r = score(&g);
                        if r < worst {
                            (best, worst, moved) = (g, r, true);
                            break;
                        }
                    }
                }
            }
            if !moved {
                size *= 0.5;
            }
        }
        (worst <= target).then(|| Gait {
            name: format!("{} ⇢ {}", from.name, to.name),
            source: Some("transition gait, book (7.11)–(7.12), middle columns for friction".into()),
            ..best
        })
    }
}

/// The largest friction ratio of `first` and of β's steps after it, followed on β's zero
/// dynamics (`on`) until σ+ settles (infinite if one is not completed).
fn followed(first: &PredictedStep, on: &StanceForces) -> f64 {
    let mut worst = first.friction_ratio;
    let mut sigma = first.sigma_plus_next;
    for _ in 0..MAX_FOLLOWED_STEPS {
        let Some(s) = on.step(sigma) else {
            return f64::INFINITY;
        };
        worst = worst.max(s.friction_ratio);
        let settled = (s.sigma_plus_next - sigma).abs() <= SETTLED * sigma.abs();
        sigma = s.sigma_plus_next;
        if settled {
            break;
        }
    }
    worst
}

/// The lowest height of the swing foot over the middle of a step (its phase 0.2–0.8), m.
fn clearance(model: &Model, gait: &Gait) -> f64 {
    let (tp, tm) = (gait.theta_plus, gait.theta_minus);
    (4..=16)
        .map(|j| {
            let (q, _) = on_manifold(gait, tp + (tm - tp) * j as f64 / 20.0);
            Pose::new(&q).position(&model.geometry.swing_foot).y
        })
        .fold(f64::INFINITY, f64::min)
}

/// The compass search of [`FrictionCheck::gentle`]: its first and last move of a Bézier
/// coefficient (rad), and how many candidate steps it predicts at most (each is one
/// [`StanceForces`] sampling, about a third of a millisecond here).
const GENTLE_FIRST_MOVE: f64 = 0.04;
const GENTLE_LAST_MOVE: f64 = 0.0025;
const GENTLE_EVALUATIONS: usize = 600;
/// The width of [`FrictionCheck::gentle`]'s σ+ buckets, in ln σ+ (1 %).
const SIGMA_BUCKET: f64 = 0.01;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::hzd::Outputs;
    use crate::gait::hzd::on_manifold;
    use walker_physics::{Model, State};

    fn library(speed: &str) -> Gait {
        let path = format!(
            "{}/../assets/gaits/hzd-{speed}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        Gait::load(std::path::Path::new(&path)).unwrap()
    }

    /// (7.12a): α's post-impact states lie on Z_(α→β); (7.12b): the end of the transition
    /// step lies on Z_β, with the same velocity direction.
    #[test]
    fn transition_gait_joins_the_two_zero_dynamics_manifolds() {
        let m = Model::rabbit();
        let (a, b) = (library("0.6"), library("1.0"));
        let ab = transition(&a, &b);
        let post = m.impact(&a.x_minus).post;
        let on_a = Outputs::new(&a, &post);
        assert!(on_a.y.norm() < 1e-9 && on_a.dy.norm() < 1e-9);
        let out = Outputs::new(&ab, &post);
        assert!(out.y.norm() < 1e-9, "y = {}", out.y);
        assert!(out.dy.norm() < 1e-9, "y' = {}", out.dy);
        let (q, lambda) = on_manifold(&ab, ab.theta_minus);
        let end = Outputs::new(&b, &State::new(q, lambda));
        assert!(end.y.norm() < 1e-9, "y_β = {}", end.y);
        assert!(end.dy.norm() < 1e-9, "y'_β = {}", end.dy);
    }

    /// The forces predicted from σ+ at a gait's own fixed point are the design's: the largest
    /// friction ratio its `stats` carry (400 samples against these 40) and σ+ again after the
    /// step's impact (3.50).
    #[test]
    fn predicted_steps_at_the_fixed_point_are_the_designed_orbit() {
        let m = Model::rabbit();
        for v in ["0.5", "0.8", "1.2"] {
            let g = library(v);
            let sigma = conjugate_momentum(&m, &m.impact(&g.x_minus).post);
            let step = StanceForces::new(&m, &g).unwrap().step(sigma).unwrap();
            let designed = g.stats.as_ref().unwrap()["max_friction_ratio"]
                .as_f64()
                .unwrap();
            assert!(
                (step.friction_ratio - designed).abs() < 0.01,
                "{v}: {} vs {designed}",
                step.friction_ratio
            );
            assert!(
                (step.sigma_plus_next - sigma).abs() < 1e-3 * sigma,
                "{v}: σ+ {sigma} → {}",
                step.sigma_plus_next
            );
        }
    }

    /// 1.0 → 0.7 m/s in one transition, which lifts the stance foot on the slow gait
    /// (tests/gait_design.rs), is refused. (Neighbouring library speeds are refused too from
    /// hzd-0.5, where the transition step needs 0.62 against μ = 0.6: tests/stride.rs checks
    /// the prediction against the simulator.)
    #[test]
    fn the_check_refuses_a_lift_off() {
        let m = Model::rabbit();
        let mut check = FrictionCheck::new(0.6);
        let (a, b) = (library("1.0"), library("0.7"));
        let post = m.impact(&a.x_minus).post;
        assert!(!check.admits(&m, &a, &b, &post));
    }

    /// Issue #25: the book's transition 0.5 → 0.6 m/s needs 0.62 of the cone (μ 0.6); the
    /// gentle one keeps (7.12)'s first two and last two columns, moves only the middle ones,
    /// and is predicted inside the check's 0.9 μ, its swing foot still clear of the ground.
    #[test]
    fn a_gentle_transition_keeps_the_end_columns_and_fits_the_cone() {
        let m = Model::rabbit();
        let mut check = FrictionCheck::new(0.6).with_motors(Torques::new(75.0, 75.0, 50.0, 50.0));
        let (a, b) = (library("0.5"), library("0.6"));
        let post = m.impact(&a.x_minus).post;
        assert!(!check.admits(&m, &a, &b, &post));
        let book = transition(&a, &b);
        let gentle = check
            .gentle(&m, &a, &b, &post)
            .expect("a gentle transition");
        for k in [0, 1, DEGREE - 1, DEGREE] {
            assert_eq!(gentle.alpha.column(k), book.alpha.column(k), "column {k}");
        }
        assert!((gentle.alpha - book.alpha).norm() > 1e-3);
        let sigma = conjugate_momentum(&m, &post);
        let ratio = check.predicted_through(&m, &gentle, &b, sigma);
        assert!(ratio <= 0.9 * 0.6, "{ratio}");
        let step = StanceForces::new(&m, &gentle).unwrap().step(sigma).unwrap();
        assert!(check.fits(&step), "{:?}", step.peak_torque);
        assert!(clearance(&m, &gentle) >= 0.5 * clearance(&m, &book));
        assert!(clearance(&m, &book) > 0.01, "{}", clearance(&m, &book));
    }
}
