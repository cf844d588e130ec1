//! Stride-to-stride control: event-based PI control of the average walking rate, book §7.3
//! (Case I). Just after each impact the virtual constraints' parameters become
//! `α = α* + w δα`, with `w` from a PI law on the error in average walking rate of the step
//! that just ended (7.23), realised on the full model as in Remark 7.1 (7.26):
//!
//! `e⁺ = e⁻ + (η* − η)`, `w⁺ = K_P (η* − η) + K_I e⁻`, `η = step length / step time`.
//!
//! `δα` is one Bézier coefficient `α_k^i`, `2 ≤ k ≤ M − 2` (7.17): the first two and last two
//! coefficients are untouched, so the post-impact state of every step stays on the zero
//! dynamics manifold of the updated gait (7.18), the end-of-step posture and the step length
//! are the nominal ones, and no transition gait is needed.
//!
//! Which coefficient, and its sign: [`direction`] computes by finite differences, at the gait's
//! fixed point, the linearised stride loop (7.20) — `a11 = ∂ρ/∂z`, `a21 = ∂ν̄/∂z`, and for every
//! candidate `b1 = ∂ρ/∂α_k^i`, `b2 = ∂ν̄/∂α_k^i` (7.21), `z = s'` just before impact. Those
//! passing the test of (7.28) (`b1`, `b2` non-zero with one sign) are admissible.
//! [`Direction::choose`] takes the book's coefficient (§7.4.1: the swing femur's mid-step
//! one, output q2, k = 3) when it is admissible and the loop it closes with the gains in use
//! (7.24) converges (spectral radius below 1), and otherwise the admissible one with the
//! smallest radius. Why not always the smallest radius: on `hzd-0.5` it ranks q2, k = 2 first
//! (0.46 against 0.60), but on the full model that choice falls under book §7.4.2's pull
//! (the linearisation holds for small `w` only), while the book's holds 0.50 m/s with 41 N·m.
//! The largest `|b2|` (q1, k = 2) is worse still: under §7.4.3's mismatch the rate rings.

use crate::controllers::ctpd::{ComputedTorque, Gains};
use crate::gait::bezier::{Alpha, DEGREE};
use crate::gait::{Gait, phase_rate};
use serde::Serialize;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};
use walker_physics::kinematics::Pose;
use walker_physics::{Disturbances, HybridSim, Model, Outcome, SimConfig, State};

/// One candidate coefficient of (7.28): output `output` (1-based, q1..q4 as in the gait file's
/// rows), coefficient `k`, and the derivatives at the gait's fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Candidate {
    pub output: usize,
    pub k: usize,
    /// `∂ρ/∂α_k^i`, ρ the restricted stride map on `z = s'` just before impact (1/s per rad).
    pub d_rho: f64,
    /// `∂ν̄/∂α_k^i`, ν̄ the average walking rate of the step (m/s per rad).
    pub d_rate: f64,
}

impl Candidate {
    /// Whether (7.28) holds: both derivatives non-zero with one sign.
    pub fn admissible(&self) -> bool {
        self.d_rho * self.d_rate > 0.0
    }
}

/// The linearised stride loop of a gait at its fixed point (book 7.20–7.21): the candidates,
/// and the gait's own average walking rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Direction {
    pub gait: String,
    /// ν̄(z*, α*), m/s, and z* = s' before impact (1/s).
    pub rate: f64,
    pub z: f64,
    /// `a11 = ∂ρ/∂z` (the restricted stride map's eigenvalue) and `a21 = ∂ν̄/∂z` (m).
    pub a11: f64,
    pub a21: f64,
    pub candidates: Vec<Candidate>,
}

impl Direction {
    /// The spectral radius of the loop (7.20) closed by the PI law (7.23)/(7.24) with gains
    /// `kp`, `ki`, updating `c` signed to speed the walker up: states `(δz, δη, e)`,
    /// `w = −K_P δη + K_I e`. Below 1 the walking rate converges; the smaller, the faster.
    pub fn radius(&self, c: &Candidate, kp: f64, ki: f64) -> f64 {
        let sign = c.d_rate.signum();
        let (b1, b2) = (sign * c.d_rho, sign * c.d_rate);
        let m = nalgebra::Matrix3::new(
            self.a11,
            -b1 * kp,
            b1 * ki,
            self.a21,
            -b2 * kp,
            b2 * ki,
            0.0,
            -1.0,
            1.0,
        );
        m.complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }

    /// The coefficient `--stride pi` updates under gains `kp`, `ki`, with its closed loop's
    /// spectral radius (module docs): the book's (q2, k = 3) if admissible and convergent, else
    /// the admissible one that converges fastest; `None` if none is admissible.
    pub fn choose(&self, kp: f64, ki: f64) -> Option<(Candidate, f64)> {
        let scored = self
            .candidates
            .iter()
            .filter(|c| c.admissible())
            .map(|c| (*c, self.radius(c, kp, ki)));
        let book = scored
            .clone()
            .find(|(c, r)| (c.output, c.k) == BOOK_COEFFICIENT && *r < 1.0);
        book.or_else(|| scored.min_by(|a, b| a.1.total_cmp(&b.1)))
    }
}

/// `δα` for candidate `c`: its coefficient, signed so that `w > 0` speeds the walker up.
pub fn delta_alpha(c: &Candidate) -> Alpha {
    let mut d = Alpha::zeros();
    d[(c.output - 1, c.k)] = c.d_rate.signum();
    d
}

/// The book's choice (§7.4.1): the swing femur's (q2's) mid-step coefficient.
pub const BOOK_COEFFICIENT: (usize, usize) = (2, 3);

/// Step of the finite differences (rad): central differences, well inside the region where
/// the stride map is smooth (checked against half the step in the tests).
pub const FD_STEP: f64 = 1e-3;

/// One step of `gait` with coefficients `alpha`, from the fixed point with its rates scaled by
/// `1 + dz` (which keeps the state on the zero dynamics manifold and scales z), under
/// unsaturated computed torque on `model` (which keeps it there): `(s' just before impact,
/// step length / step time)`.
fn one_step(model: &Model, gait: &Gait, alpha: &Alpha, dz: f64) -> Option<(f64, f64)> {
    let g = Gait {
        alpha: *alpha,
        ..gait.clone()
    };
    let config = SimConfig {
        steps: 1,
        ..SimConfig::default()
    };
    let x = State::new(gait.x_minus.q, gait.x_minus.dq * (1.0 + dz));
    let sim = HybridSim::new(model.clone(), config, Disturbances::default(), &x);
    let mut ctl = ComputedTorque::new(model.clone(), g, Gains::thesis(), None);
    let (traj, outcome) = sim.run(&mut ctl);
    if !matches!(outcome, Outcome::Walked { .. }) {
        return None;
    }
    let imp = traj.impacts.first()?;
    Some((
        phase_rate(&imp.pre.dq) / gait.phase_span(),
        imp.step_vector.x / imp.t,
    ))
}

/// The finite-difference test of book (7.27)–(7.28) on `gait` under `model`: for every output
/// and every coefficient `2 ≤ k ≤ M − 2`, the derivatives of the stride map and of the
/// average walking rate, by central differences of one simulated step from the fixed point.
pub fn direction(model: &Model, gait: &Gait) -> Option<Direction> {
    let (z, rate) = one_step(model, gait, &gait.alpha, 0.0)?;
    let (zp, rp) = one_step(model, gait, &gait.alpha, FD_STEP)?;
    let (zm, rm) = one_step(model, gait, &gait.alpha, -FD_STEP)?;
    // The pre-impact rates scale with the post-impact ones (the impact is linear in them).
    let dz = 2.0 * FD_STEP * z;
    let (a11, a21) = ((zp - zm) / dz, (rp - rm) / dz);
    let mut candidates = Vec::new();
    for output in 1..=4 {
        for k in 2..=DEGREE - 2 {
            let at = |h: f64| {
                let mut a = gait.alpha;
                a[(output - 1, k)] += h;
                one_step(model, gait, &a, 0.0)
            };
            let (Some(plus), Some(minus)) = (at(FD_STEP), at(-FD_STEP)) else {
                continue;
            };
            candidates.push(Candidate {
                output,
                k,
                d_rho: (plus.0 - minus.0) / (2.0 * FD_STEP),
                d_rate: (plus.1 - minus.1) / (2.0 * FD_STEP),
            });
        }
    }
    Some(Direction {
        gait: gait.name.clone(),
        rate,
        z,
        a11,
        a21,
        candidates,
    })
}

/// [`direction`], computed once per gait and model in a process (a sweep builds many runs of
/// one gait): 27 one-step simulations, a few milliseconds.
pub fn direction_cached(model: &Model, gait: &Gait) -> Option<Direction> {
    static CACHE: OnceLock<Mutex<HashMap<String, Option<Direction>>>> = OnceLock::new();
    let key = format!(
        "{:?}|{:?}|{}|{}|{:?}",
        model.params,
        gait.alpha.as_slice(),
        gait.theta_plus,
        gait.theta_minus,
        gait.x_minus
    );
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(d) = cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
        return d;
    }
    let d = direction(model, gait);
    if let Ok(mut c) = cache.lock() {
        c.insert(key, d.clone());
    }
    d
}

/// The event-based PI law's state (book 7.26).
#[derive(Debug, Clone, PartialEq)]
pub struct StridePi {
    pub kp: f64,
    pub ki: f64,
    /// η*, m/s.
    pub target: f64,
    /// Updates start at the impact that begins this step (0: the first impact, which ends
    /// step 0, already updates).
    pub from_step: usize,
    /// α*.
    pub nominal: Alpha,
    pub delta: Alpha,
    /// The integrated error e and the last update w.
    pub e: f64,
    pub w: f64,
    /// The time of the last impact (the start of the step under way; `None`: taken up within
    /// a step, which is not measured) and the step's index.
    last_impact: Option<f64>,
    step: usize,
}

/// Keeps `w` where the updated gait is still a gait: a coefficient moved by at most this much
/// (rad) from α*. The book's examples stay well inside it; a PI wound up by a fall would not.
pub const MAX_W: f64 = 1.0;

impl StridePi {
    pub fn new(
        kp: f64,
        ki: f64,
        target: f64,
        from_step: usize,
        nominal: Alpha,
        delta: Alpha,
    ) -> Self {
        StridePi {
            kp,
            ki,
            target,
            from_step,
            nominal,
            delta,
            e: 0.0,
            w: 0.0,
            last_impact: Some(0.0),
            step: 0,
        }
    }

    /// At the impact at time `t` that ended a step of length `length` (m), with the post-impact
    /// state `post`: updates e and w (7.26) and returns the coefficients of the next step.
    pub fn on_impact(&mut self, t: f64, length: f64) -> Alpha {
        let start = self.last_impact.replace(t);
        self.step += 1;
        if let Some(start) = start
            && self.step >= self.from_step.max(1)
            && t > start
        {
            let duration = t - start;
            let error = self.target - length / duration;
            let e_before = self.e;
            self.e += error;
            self.w = (self.kp * error + self.ki * e_before).clamp(-MAX_W, MAX_W);
        }
        self.alpha()
    }

    /// The same law, reset (no error, no update), with the step under way begun at the impact
    /// at `start`, or, if `None` (taken up within a step), not measured: its first update is
    /// at the end of the next full step.
    pub fn restarted(&self, start: Option<f64>) -> StridePi {
        StridePi {
            e: 0.0,
            w: 0.0,
            last_impact: start,
            step: 0,
            ..self.clone()
        }
    }

    /// `α* + w δα`.
    pub fn alpha(&self) -> Alpha {
        self.nominal + self.delta * self.w
    }
}

/// The length of the step that just ended, from the relabelled post-impact state: the new
/// swing foot (the old stance foot) lies that far behind the new stance foot.
pub fn step_length(model: &Model, post: &State) -> f64 {
    -Pose::new(&post.q).position(&model.geometry.swing_foot).x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 0.5 m/s library gait: the book's choice (7.4.1), the swing femur's mid-step
    /// coefficient (output 2, k = 3), passes (7.28), and the derivatives are differences of a
    /// smooth map (half the step changes them by < 1 %).
    #[test]
    fn the_swing_femur_mid_step_coefficient_passes_the_test_of_7_28() {
        let model = Model::rabbit();
        let gait = Gait::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../assets/gaits/hzd-0.5.json"
        )))
        .unwrap();
        let d = direction(&model, &gait).unwrap();
        assert!((d.rate - 0.5).abs() < 0.02, "rate {}", d.rate);
        assert_eq!(d.candidates.len(), 4 * 3);
        let femur = d
            .candidates
            .iter()
            .find(|c| c.output == 2 && c.k == 3)
            .unwrap();
        assert!(femur.admissible(), "{femur:?}");
        // (That a11 is the zero dynamics' δ² is checked in tests/stride.rs.)
        assert!(d.a11.abs() < 1.0);
        assert!(d.a21 > 0.0, "{d:?}");
        let (chosen, radius) = d.choose(5.0, 2.0).unwrap();
        assert!(chosen.admissible() && radius < 1.0, "{chosen:?} {radius}");
        assert_eq!((chosen.output, chosen.k), BOOK_COEFFICIENT);
        // With gains that make the book's loop diverge, the fastest convergent one instead.
        let (other, r) = d.choose(40.0, 30.0).unwrap();
        assert!(d.radius(&chosen, 40.0, 30.0) >= 1.0 && r < d.radius(&chosen, 40.0, 30.0));
        assert_ne!((other.output, other.k), BOOK_COEFFICIENT);
        let mut a = gait.alpha;
        a[(chosen.output - 1, chosen.k)] += FD_STEP / 2.0;
        let (_, plus) = one_step(&model, &gait, &a, 0.0).unwrap();
        a[(chosen.output - 1, chosen.k)] -= FD_STEP;
        let (_, minus) = one_step(&model, &gait, &a, 0.0).unwrap();
        let half = (plus - minus) / FD_STEP;
        assert!((half - chosen.d_rate).abs() < 0.01 * chosen.d_rate.abs());
    }

    #[test]
    fn the_pi_law_integrates_the_rate_error() {
        let mut pi = StridePi::new(5.0, 2.0, 0.5, 0, Alpha::zeros(), Alpha::identity());
        // A step of 0.4 m in 1 s: 0.4 m/s, error 0.1; w = 5 * 0.1 + 2 * 0.
        let a = pi.on_impact(1.0, 0.4);
        assert!((pi.w - 0.5).abs() < 1e-12 && (pi.e - 0.1).abs() < 1e-12);
        assert!((a[(0, 0)] - 0.5).abs() < 1e-12);
        // The same again: w = 5 * 0.1 + 2 * 0.1.
        pi.on_impact(2.0, 0.4);
        assert!((pi.w - 0.7).abs() < 1e-12 && (pi.e - 0.2).abs() < 1e-12);
        // From step 2 only: the first impact is measured but does not update.
        let mut late = StridePi::new(5.0, 2.0, 0.5, 2, Alpha::zeros(), Alpha::identity());
        late.on_impact(1.0, 0.4);
        assert_eq!((late.w, late.e), (0.0, 0.0));
        late.on_impact(2.0, 0.4);
        assert!((late.w - 0.5).abs() < 1e-12);
    }
}

/// Gait adaptation from the library (`--stride library`): at each impact, a step toward the
/// library gait whose post-impact fixed point is nearest the measured post-impact state in the
/// zero dynamics' coordinate σ (the momentum conjugate to θ, book 5.4: on Z the state is
/// (θ, σ), and θ+ is the same 0.4 m-step posture for every library gait), entered through a
/// one-step transition gait (book 7.11–7.13).
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryAdaptation {
    /// The gaits, and σ+ at each one's post-impact fixed point, slowest first.
    pub gaits: Vec<(Gait, f64)>,
    /// `--stride library+pi`: each gait's PI layer, by gait name, taken up when the walker
    /// settles on that gait.
    pi: HashMap<String, StridePi>,
}

impl LibraryAdaptation {
    /// The library's gaits on the controller's `model`, ordered by σ+.
    pub fn new(model: &Model, gaits: Vec<Gait>) -> LibraryAdaptation {
        let mut gaits: Vec<(Gait, f64)> = gaits
            .into_iter()
            .map(|g| {
                let post = model.impact(&g.x_minus).post;
                let sigma = crate::gait::hzd::conjugate_momentum(model, &post);
                (g, sigma)
            })
            .collect();
        gaits.sort_by(|a, b| a.1.total_cmp(&b.1));
        LibraryAdaptation {
            gaits,
            pi: HashMap::new(),
        }
    }

    /// Runs `pi` while the walker is on gait `name` (`--stride library+pi`).
    pub fn set_pi(&mut self, name: &str, pi: StridePi) {
        self.pi.insert(name.into(), pi);
    }

    /// The PI layer for gait `name`, if the combination is on.
    pub fn pi_for(&self, name: &str) -> Option<&StridePi> {
        self.pi.get(name)
    }

    /// The gait to walk next from `post`, on gait `current`: one library gait toward the one
    /// nearest `post` in σ (the book changed speed 0.1 m/s at a time; a larger jump in one
    /// transition step asks for more than the motors give), or `current` itself.
    pub fn next(&self, model: &Model, current: &str, post: &State) -> Option<&Gait> {
        let sigma = crate::gait::hzd::conjugate_momentum(model, post);
        let nearest = (0..self.gaits.len()).min_by(|&a, &b| {
            (self.gaits[a].1 - sigma)
                .abs()
                .total_cmp(&(self.gaits[b].1 - sigma).abs())
        })?;
        let Some(here) = self.gaits.iter().position(|(g, _)| g.name == current) else {
            return Some(&self.gaits[nearest].0);
        };
        let to = match nearest.cmp(&here) {
            std::cmp::Ordering::Greater => here + 1,
            std::cmp::Ordering::Less => here - 1,
            std::cmp::Ordering::Equal => here,
        };
        Some(&self.gaits[to].0)
    }
}
