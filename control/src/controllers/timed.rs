//! A wrapper that times every command of a controller, wall-clock (`controller_tick_us` of
//! `walker simulate --json`, the window's tick readout, the bench's tick rows). Timing never
//! feeds back into the commands, so the run itself stays deterministic.

use std::time::{Duration, Instant};
use walker_physics::kinematics::Pose;
use walker_physics::{Controller, State, Torques};

/// At most this many tick times are kept (8 MiB). Beyond, every other one is dropped and only
/// every `stride`-th tick is recorded from then on: a uniform subsample, so the median and
/// p99 of a 100 000-step run stay estimates of the whole run's, in bounded memory.
pub const MAX_RECORDED: usize = 1 << 20;

/// `inner`, timed.
#[derive(Clone)]
pub struct Timed<C> {
    pub inner: C,
    last: Duration,
    /// Microseconds per recorded tick, in tick order (only when recording).
    ticks_us: Option<Vec<f64>>,
    /// Whether the clock is read at all (not in a sweep, where nobody looks at it).
    clock: bool,
    /// Ticks seen, and every how many one is recorded.
    count: usize,
    stride: usize,
}

impl<C: Controller> Timed<C> {
    /// Keeps every tick's time (for statistics over a run of bounded length).
    pub fn recording(inner: C) -> Timed<C> {
        Timed {
            inner,
            last: Duration::ZERO,
            ticks_us: Some(Vec::new()),
            clock: true,
            count: 0,
            stride: 1,
        }
    }

    /// Keeps only the latest tick's time (for a window that runs indefinitely).
    pub fn latest(inner: C) -> Timed<C> {
        Timed {
            inner,
            last: Duration::ZERO,
            ticks_us: None,
            clock: true,
            count: 0,
            stride: 1,
        }
    }

    /// Never reads the clock (a sweep's millions of runs: two clock reads a tick were 3 % of
    /// the time); [`Timed::last`] stays zero.
    pub fn untimed(inner: C) -> Timed<C> {
        Timed {
            clock: false,
            ..Timed::latest(inner)
        }
    }

    /// The latest tick's time.
    pub fn last(&self) -> Duration {
        self.last
    }

    /// The recorded ticks' times, µs (empty unless [`Timed::recording`]; every tick's up to
    /// [`MAX_RECORDED`] ticks, a uniform subsample beyond).
    pub fn ticks_us(&self) -> &[f64] {
        self.ticks_us.as_deref().unwrap_or(&[])
    }

    /// `(median, p99)` of the recorded tick times, µs (`None` before the first tick).
    pub fn median_p99_us(&self) -> Option<(f64, f64)> {
        median_p99(self.ticks_us())
    }

    fn timed(&mut self, f: impl FnOnce(&mut C) -> Torques) -> Torques {
        if !self.clock {
            return f(&mut self.inner);
        }
        let start = Instant::now();
        let u = f(&mut self.inner);
        self.last = start.elapsed();
        self.count += 1;
        if let Some(ticks) = &mut self.ticks_us
            && self.count.is_multiple_of(self.stride)
        {
            ticks.push(self.last.as_secs_f64() * 1e6);
            if ticks.len() == MAX_RECORDED {
                let mut i = 0usize;
                ticks.retain(|_| {
                    i += 1;
                    i.is_multiple_of(2)
                });
                self.stride *= 2;
            }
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

    /// A run of 100 000 steps (5·10⁷ ticks) keeps at most 2^20 tick times: a uniform
    /// subsample, every `stride`-th tick.
    #[test]
    fn a_long_run_keeps_a_bounded_uniform_subsample() {
        let x = State::new(Default::default(), Default::default());
        let mut t = Timed::recording(Constant(0.0));
        let ticks = 3 * MAX_RECORDED + 5;
        for _ in 0..ticks {
            t.control(0.0, &x);
        }
        let kept = t.ticks_us().len();
        assert_eq!(t.stride, 4);
        assert_eq!(kept, ticks / 4);
        assert!(kept < MAX_RECORDED, "{kept}");
    }

    #[test]
    fn median_and_p99_by_nearest_rank() {
        let v: Vec<f64> = (1..=101).rev().map(f64::from).collect();
        assert_eq!(median_p99(&v), Some((51.0, 100.0)));
        assert_eq!(median_p99(&[]), None);
    }
}
