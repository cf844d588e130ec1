//! Disturbances of the plant that the controller does not know about: a push on the torso,
//! multiplicative input noise. (Model errors such as a heavier torso are a different plant
//! `Model`; initial-state offsets are applied to the initial state.)

use crate::state::{Torques, Vec2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// When a push acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PushWindow {
    /// During the whole of step `k` (0 is the first stance phase).
    Step(usize),
    /// During `start <= t < end` (s).
    Time { start: f64, end: f64 },
}

/// Where a push acts (`at = "torso"` or `"hip"` in a scenario's `[[push]]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PushPoint {
    /// The torso's centre of mass (the thesis' pushes, §3.7, §4.6; the window's mouse).
    #[default]
    #[serde(rename = "torso")]
    TorsoCom,
    /// The hip joint (book §7.4.2's constant 3 N).
    Hip,
}

/// External forces on the walker at one instant, by the point they act at.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct External {
    /// N at the torso's centre of mass.
    pub torso: Vec2,
    /// N at the hip.
    pub hip: Vec2,
}

impl PushPoint {
    pub fn is_torso(&self) -> bool {
        *self == PushPoint::TorsoCom
    }
}

impl External {
    /// The sum of `pushes` acting at time `t` in step `step`, by point.
    pub fn of(pushes: &[Push], t: f64, step: usize) -> External {
        let mut e = External::default();
        for p in pushes {
            match p.at {
                PushPoint::TorsoCom => e.torso += p.force_at(t, step),
                PushPoint::Hip => e.hip += p.force_at(t, step),
            }
        }
        e
    }

    pub fn is_zero(&self) -> bool {
        self.torso == Vec2::zeros() && self.hip == Vec2::zeros()
    }

    /// Their sum (what the ground must balance, and what a frame draws).
    pub fn total(&self) -> Vec2 {
        self.torso + self.hip
    }
}

/// A constant force on the torso centre of mass (or the hip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// N (x forward, y up).
    pub force: Vec2,
    pub window: PushWindow,
    pub at: PushPoint,
}

impl Push {
    /// A forward push of `newtons` during step `step` (the thesis' disturbance, §3.7, §4.6).
    pub fn forward_during_step(newtons: f64, step: usize) -> Push {
        Push {
            force: Vec2::new(newtons, 0.0),
            window: PushWindow::Step(step),
            at: PushPoint::TorsoCom,
        }
    }

    /// The force at time `t` during step `step`.
    pub fn force_at(&self, t: f64, step: usize) -> Vec2 {
        let on = match self.window {
            PushWindow::Step(k) => step == k,
            PushWindow::Time { start, end } => t >= start && t < end,
        };
        if on { self.force } else { Vec2::zeros() }
    }
}

/// Multiplicative Gaussian torque noise: `u_i (1 + sigma n_i)`, `n_i ~ N(0, 1)`,
/// `sigma = percent / 100`, drawn per tick and joint from a seeded ChaCha8 stream.
#[derive(Debug, Clone)]
pub struct InputNoise {
    sigma: f64,
    rng: ChaCha8Rng,
}

impl InputNoise {
    pub fn new(percent: f64, seed: u64) -> InputNoise {
        InputNoise {
            sigma: percent / 100.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    pub fn percent(&self) -> f64 {
        self.sigma * 100.0
    }

    pub fn apply(&mut self, u: &Torques) -> Torques {
        if self.sigma == 0.0 {
            return *u;
        }
        u.map(|ui| {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            ui * (1.0 + self.sigma * n)
        })
    }
}

/// Everything that disturbs one run.
#[derive(Debug, Clone, Default)]
pub struct Disturbances {
    pub pushes: Vec<Push>,
    pub noise: Option<InputNoise>,
}

impl Disturbances {
    /// The sum of all pushes acting at time `t` in step `step`, wherever they act.
    pub fn push_at(&self, t: f64, step: usize) -> Vec2 {
        self.external_at(t, step).total()
    }

    /// The pushes acting at time `t` in step `step`, by point.
    pub fn external_at(&self, t: f64, step: usize) -> External {
        External::of(&self.pushes, t, step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_reproducible_from_its_seed() {
        let u = Torques::new(10.0, -20.0, 30.0, 5.0);
        let mut a = InputNoise::new(30.0, 7);
        let mut b = InputNoise::new(30.0, 7);
        let mut c = InputNoise::new(30.0, 8);
        let (ua, ub, uc) = (a.apply(&u), b.apply(&u), c.apply(&u));
        assert_eq!(ua, ub);
        assert_ne!(ua, uc);
        assert_ne!(ua, u);
    }
}
