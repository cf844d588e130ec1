//! A wrapper that times every command of a controller, wall-clock (`controller_tick_us` of
//! `walker simulate --json`, the window's tick readout, the bench's tick rows). Timing never
//! feeds back into the commands, so the run itself stays deterministic.

use std::time::{Duration, Instant};
use walker_physics::kinematics::Pose;
use walker_physics::{Controller, State, Torques};

/// `inner`, timed.
pub struct Timed<C> {
    pub inner: C,
    last: Duration,
    /// Microseconds per tick, in tick order (only when recording).
    ticks_us: Option<Vec<f64>>,
}

impl<C: Controller> Timed<C> {
    /// Keeps every tick's time (for statistics over a run of bounded length).
    pub fn recording(inner: C) -> Timed<C> {
        Timed {
            inner,
            last: Duration::ZERO,
            ticks_us: Some(Vec::new()),
        }
    }

    /// Keeps only the latest tick's time (for a window that runs indefinitely).
    pub fn latest(inner: C) -> Timed<C> {
        Timed {
            inner,
            last: Duration::ZERO,
            ticks_us: None,
        }
    }

    /// The latest tick's time.
    pub fn last(&self) -> Duration {
        self.last
    }

    /// Every recorded tick's time, µs (empty unless [`Timed::recording`]).
    pub fn ticks_us(&self) -> &[f64] {
        self.ticks_us.as_deref().unwrap_or(&[])
    }

    /// `(median, p99)` of the recorded tick times, µs (`None` before the first tick).
    pub fn median_p99_us(&self) -> Option<(f64, f64)> {
        median_p99(self.ticks_us())
    }

    fn timed(&mut self, f: impl FnOnce(&mut C) -> Torques) -> Torques {
        let start = Instant::now();
        let u = f(&mut self.inner);
        self.last = start.elapsed();
        if let Some(ticks) = &mut self.ticks_us {
            ticks.push(self.last.as_secs_f64() * 1e6);
        }
        u
    }
}

/// `(median, p99)` of `values` (nearest rank; `None` when empty).
pub fn median_p99(values: &[f64]) -> Option<(f64, f64)> {
    let mut v = values.to_vec();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    Some((at(0.5), at(0.99)))
}

impl<C: Controller> Controller for Timed<C> {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.timed(|c| c.control(t, x))
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        self.timed(|c| c.control_at(t, x, pose))
    }

    fn on_impact(&mut self, t: f64, post: &State) {
        self.inner.on_impact(t, post);
    }

    fn fell_back(&self) -> bool {
        self.inner.fell_back()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Constant(f64);

    impl Controller for Constant {
        fn control(&mut self, _t: f64, _x: &State) -> Torques {
            Torques::repeat(self.0)
        }
    }

    #[test]
    fn passes_commands_through_and_records_one_time_per_tick() {
        let x = State::new(Default::default(), Default::default());
        let mut t = Timed::recording(Constant(3.0));
        for k in 0..5 {
            assert_eq!(t.control(k as f64 * 1e-3, &x), Torques::repeat(3.0));
        }
        assert_eq!(t.ticks_us().len(), 5);
        let (median, p99) = t.median_p99_us().unwrap();
        assert!(median <= p99 && median >= 0.0);
        let mut latest = Timed::latest(Constant(1.0));
        latest.control(0.0, &x);
        assert!(latest.ticks_us().is_empty() && latest.median_p99_us().is_none());
    }

    #[test]
    fn median_and_p99_by_nearest_rank() {
        let v: Vec<f64> = (1..=101).rev().map(f64::from).collect();
        assert_eq!(median_p99(&v), Some((51.0, 100.0)));
        assert_eq!(median_p99(&[]), None);
    }
}
