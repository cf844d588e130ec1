//! The rapier twin beside the analytic walker (`--twin`): a [`Ghost`] driven by its own copy
//! of the session's controller schedule, which the window hands every gait request the
//! session gets (the speed selector, a `speed` or `gait` event), so that the twin switches
//! gaits at its own impacts as the analytic walker does at its.

use std::sync::{Arc, Mutex};
use walker_sim::control::controllers::schedule::{GaitSchedule, Phase};
use walker_sim::physics::kinematics::Pose;
use walker_sim::physics::{Controller, Model, State, Torques};
use walker_sim::twin::floating::Ghost;

/// The twin's schedule, shared between its ghost (which ticks it) and the window (which
/// passes it the session's requests).
#[derive(Clone)]
struct Shared(Arc<Mutex<GaitSchedule>>);

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, GaitSchedule> {
        // A panic inside the controller poisons the lock; the schedule is still whole.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Controller for Shared {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.lock().control(t, x)
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        self.lock().control_at(t, x, pose)
    }

    fn on_impact(&mut self, t: f64, post: &State) {
        self.lock().on_impact(t, post)
    }

    fn fell_back(&self) -> bool {
        self.lock().fell_back()
    }
}

/// The ghost and a handle on its schedule.
pub struct Twin {
    pub ghost: Ghost,
    schedule: Shared,
    /// The session's request count the twin has been given.
    requests_seen: u64,
}

impl Twin {
    /// The twin of `model` driven by `schedule` (a copy of the session's, its requests so
    /// far among it), at state `x` at time `start`, its stance foot at world `(foot_x, 0)`.
    pub fn new(model: &Model, schedule: GaitSchedule, x: &State, foot_x: f64, start: f64) -> Twin {
        let requests_seen = schedule.last_request().0;
        let schedule = Shared(Arc::new(Mutex::new(schedule)));
        Twin {
            ghost: Ghost::new(model, Box::new(schedule.clone()), x, foot_x, start),
            schedule,
            requests_seen,
        }
    }

    /// Hands the twin the session's gait requests it has not seen yet (the last one replaces
    /// the earlier ones, as in the session).
    pub fn follow(&mut self, session: &GaitSchedule) {
        let (n, via) = session.last_request();
        if n != self.requests_seen {
            self.requests_seen = n;
            self.schedule.lock().request_via(via.to_vec());
        }
    }

    /// Which gait the twin's controller follows, and whether a switch is under way.
    pub fn phase(&self) -> Phase {
        self.schedule.lock().phase()
    }
}

impl std::ops::Deref for Twin {
    type Target = Ghost;
    fn deref(&self) -> &Ghost {
        &self.ghost
    }
}

impl std::ops::DerefMut for Twin {
    fn deref_mut(&mut self) -> &mut Ghost {
        &mut self.ghost
    }
}
