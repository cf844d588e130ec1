//! What a simulation leaves behind: one record per control tick, the impact events, the
//! outcome. Every consumer (CSV/JSON, plots, renderer, analyses) reads this one type.

use crate::contact::Reaction;
use crate::state::{State, Torques, Vec2};
use std::fmt;

/// A physical leg. Leg 1 is the stance leg of the first step; the legs alternate at impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Leg {
    One,
    Two,
}

impl Leg {
    pub fn other(self) -> Leg {
        match self {
            Leg::One => Leg::Two,
            Leg::Two => Leg::One,
        }
    }

    pub fn number(self) -> u8 {
        match self {
            Leg::One => 1,
            Leg::Two => 2,
        }
    }
}

/// One control tick: the state at its start and the input held over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// s
    pub t: f64,
    /// Index of the step in progress (0 is the first stance phase).
    pub step: usize,
    pub stance_leg: Leg,
    /// World x of the stance foot (m): the sum of the steps taken so far.
    pub stance_foot_x: f64,
    pub state: State,
    /// Torques applied to the plant (after noise), N m.
    pub u: Torques,
    /// Stance-foot ground reaction (thesis 3.55).
    pub grf: Reaction,
    /// Every external force on the walker, N: their sum (what the ground balances, the CSV's
    /// `push_x, push_y`).
    pub push: Vec2,
    /// The part of [`Sample::push`] that acts at the hip (`[[push]] at = "hip"`), N; the rest
    /// acts at the torso's centre of mass.
    pub push_hip: Vec2,
    /// The controller's method failed this tick and its fallback law supplied `u`.
    pub fallback: bool,
}

/// A swing-foot impact that ended step `step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactEvent {
    pub t: f64,
    /// Index of the step this impact ended.
    pub step: usize,
    pub pre: State,
    /// Relabelled post-impact state: the initial state of step `step + 1`.
    pub post: State,
    /// Impulse on the landing foot, N s.
    pub impulse: Reaction,
    /// Landing-foot position relative to the stance foot (the step length is `.x`).
    pub step_vector: Vec2,
    /// The leg that lands and becomes the stance leg.
    pub new_stance_leg: Leg,
}

/// Why a run stopped before its steps were done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FallReason {
    /// The swing foot crossed the ground downward behind (or at) the stance foot, or the
    /// old stance foot did not lift off after an impact.
    Scuff,
    /// The hip dropped below the fall height.
    HipLow,
    /// The stance foot's normal force became negative (or the landing impulse was not pushing).
    StanceLiftoff,
    /// The stance force left the friction cone (when enforced), or the landing foot slipped.
    Slip,
    /// No impact within the time limit, or the walker moved backward.
    Stalled,
    /// The state became non-finite.
    Diverged,
    /// A flat stance foot started to rotate about its toe before the controller began the
    /// roll (the centre of pressure reached the toe), or a landing impulse would act ahead
    /// of the landing toe (walking with feet, book §10.2.6, (10.114)).
    FootRotatedToe,
    /// A flat stance foot started to rotate about its heel (the centre of pressure reached
    /// the heel), or a landing impulse would act behind the landing heel.
    FootRotatedHeel,
    /// The heel of a foot rolling on its toe came back down to the ground.
    HeelDown,
    /// The swing foot reached the ground more than a small angle from flat (the model lands
    /// feet flat, heel and toe together: book HI3.F).
    LandedTilted,
    /// The old stance foot did not lift off after an impact (book HI4.F).
    NoLiftoff,
    /// Running: no flight could be planned from the take-off, or the flight controller's
    /// first torques would not lift the leg end off the ground (`ÿ_1 <= 0`, book §3.5).
    TakeOffFailed,
    /// Running: the leg that took off came back to the ground before the other landed, or
    /// was on the ground at the landing.
    FlightScuff,
    /// Running: the landing impulse lies outside the friction cone (book HGR4–5).
    LandingOutsideCone,
}

impl FallReason {
    pub fn as_str(self) -> &'static str {
        match self {
            FallReason::Scuff => "scuff",
            FallReason::HipLow => "hip-low",
            FallReason::StanceLiftoff => "stance-liftoff",
            FallReason::Slip => "slip",
            FallReason::Stalled => "stalled",
            FallReason::Diverged => "diverged",
            FallReason::FootRotatedToe => "foot-rotated-toe",
            FallReason::FootRotatedHeel => "foot-rotated-heel",
            FallReason::HeelDown => "heel-down",
            FallReason::LandedTilted => "landed-tilted",
            FallReason::NoLiftoff => "no-liftoff",
            FallReason::TakeOffFailed => "take-off-failed",
            FallReason::FlightScuff => "flight-scuff",
            FallReason::LandingOutsideCone => "landing-outside-cone",
        }
    }
}

impl fmt::Display for FallReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    Walked {
        steps: usize,
    },
    Fell {
        step: usize,
        time: f64,
        reason: FallReason,
    },
}

impl Outcome {
    pub fn walked(&self) -> bool {
        matches!(self, Outcome::Walked { .. })
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::Walked { steps } => write!(f, "walked {steps} steps"),
            Outcome::Fell { step, time, reason } => {
                write!(f, "fell in step {step} at t = {time:.3} s ({reason})")
            }
        }
    }
}

/// Per-step statistics (the `steps` of the run report).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepStats {
    pub index: usize,
    pub duration_s: f64,
    pub length_m: f64,
    pub speed_mps: f64,
    /// max |u_i| over the step, i = 1..4 (N m)
    pub peak_abs_torque_nm: [f64; 4],
    /// max |u_i q_i'| over the step (W)
    pub peak_power_w: [f64; 4],
}

/// The record of one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub samples: Vec<Sample>,
    pub impacts: Vec<ImpactEvent>,
}

impl Sample {
    /// The part of [`Sample::push`] that acts at the torso's centre of mass, N.
    pub fn push_torso(&self) -> Vec2 {
        self.push - self.push_hip
    }

    /// Actuator power `u_i q_i'` (W) of joints 1..4 (the relative joint rates are the
    /// actuator rates, so this is the mechanical power of each motor; thesis ch. 5).
    pub fn power(&self) -> [f64; 4] {
        std::array::from_fn(|i| self.u[i] * self.state.dq[i])
    }
}

impl Trajectory {
    /// Ticks on which the controller's fallback law supplied the input.
    pub fn fallback_ticks(&self) -> usize {
        self.samples.iter().filter(|s| s.fallback).count()
    }

    /// max |u_i q_i'| (W) per joint over the samples of steps `steps` (all: `0..usize::MAX`).
    pub fn peak_power_w(&self, steps: std::ops::Range<usize>) -> [f64; 4] {
        let mut peak = [0.0f64; 4];
        for s in self.samples.iter().filter(|s| steps.contains(&s.step)) {
            for (m, p) in peak.iter_mut().zip(s.power()) {
                *m = m.max(p.abs());
            }
        }
        peak
    }

    /// Drops samples older than `t` (a long interactive run keeps a rolling window), and the
    /// impacts older than `t` but the last `impacts_before` of them (what a view of the steps
    /// before needs: the start of the first step still sampled, the last ζ- of a stride map).
    /// What is kept no longer grows with the run.
    pub fn forget_before(&mut self, t: f64, impacts_before: usize) {
        let keep_from = self.samples.partition_point(|s| s.t < t);
        self.samples.drain(..keep_from);
        let older = self.impacts.partition_point(|i| i.t < t);
        self.impacts.drain(..older.saturating_sub(impacts_before));
    }

    /// Statistics of every completed step (those that ended in an impact).
    pub fn steps(&self) -> Vec<StepStats> {
        self.summary().steps
    }

    /// The run's [`Summary`], as if accumulated while it ran.
    pub fn summary(&self) -> Summary {
        let mut summary = Summary::default();
        let mut impacts = self.impacts.iter().peekable();
        for s in &self.samples {
            while let Some(imp) = impacts.next_if(|imp| imp.step < s.step) {
                summary.impact(imp);
            }
            summary.sample(s);
        }
        impacts.for_each(|imp| summary.impact(imp));
        summary
    }
}

/// What a run's report needs, accumulated sample by sample and impact by impact, so that a
/// long run need not keep its samples (`walker simulate --steps 100000` streams them to
/// `--csv` and keeps this, a few hundred bytes a step).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    /// Every completed step.
    pub steps: Vec<StepStats>,
    /// Control ticks seen.
    pub samples: usize,
    /// Ticks on which the controller's fallback law supplied the input.
    pub fallback_ticks: usize,
    /// max |u_i q_i'| (W) per joint over the run.
    pub peak_power_w: [f64; 4],
    /// max |u_i| (N m) per joint over the run.
    pub peak_abs_torque_nm: [f64; 4],
    /// Positive mechanical work of the motors (J): `sum_i max(u_i q_i', 0)` held over each
    /// tick; negative work is not recovered (the numerator of a mechanical cost of transport).
    pub motor_work_j: f64,
    /// The previous tick: its time and positive motor power.
    last: Option<(f64, f64)>,
    /// The step in progress: when it began, its peaks.
    step_start: Option<f64>,
    step_peak_torque: [f64; 4],
    step_peak_power: [f64; 4],
}

impl Summary {
    /// One control tick, in order.
    pub fn sample(&mut self, s: &Sample) {
        self.step_start.get_or_insert(s.t);
        self.samples += 1;
        self.fallback_ticks += usize::from(s.fallback);
        let positive: f64 = s.power().iter().map(|p| p.max(0.0)).sum();
        if let Some((t, p)) = self.last {
            self.motor_work_j += p * (s.t - t);
        }
        self.last = Some((s.t, positive));
        let torque: [f64; 4] = std::array::from_fn(|i| s.u[i].abs());
        let power = s.power().map(f64::abs);
        for (peak, v) in [
            (&mut self.step_peak_torque, torque),
            (&mut self.peak_abs_torque_nm, torque),
            (&mut self.step_peak_power, power),
            (&mut self.peak_power_w, power),
        ] {
            for (m, x) in peak.iter_mut().zip(v) {
                *m = m.max(x);
            }
        }
    }

    /// The impact that ends the step whose samples came since the last one.
    pub fn impact(&mut self, imp: &ImpactEvent) {
        let start = self.step_start.unwrap_or(0.0);
        let duration = imp.t - start;
        self.steps.push(StepStats {
            index: imp.step,
            duration_s: duration,
            length_m: imp.step_vector.x,
            speed_mps: imp.step_vector.x / duration,
            peak_abs_torque_nm: std::mem::take(&mut self.step_peak_torque),
            peak_power_w: std::mem::take(&mut self.step_peak_power),
        });
        self.step_start = Some(imp.t);
    }
}
