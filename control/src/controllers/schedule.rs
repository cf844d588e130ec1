//! A controller whose gait can be changed while walking: the requested gait takes over at an
//! impact through one transition step of book §7.2 (7.11)–(7.13)
//! ([`crate::gait::transition::transition`]).

use crate::controllers::lean::{self, Lean};
use crate::controllers::mpc::MpcOptions;
use crate::controllers::stride::{self, LibraryAdaptation, StridePi};
use crate::controllers::{self, BoxedController, ControllerError};
use crate::gait::Gait;
use crate::gait::transition::{FrictionCheck, transition};
use std::collections::VecDeque;
use walker_physics::kinematics::Pose;
use walker_physics::{Controller, Model, State, Torques};

/// Where a [`GaitSchedule`] is.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Walking on one gait.
    Steady(String),
    /// A switch is requested; it starts at the next impact.
    Pending { from: String, to: String },
    /// The transition step `(α→β)` is under way; β takes over at the next impact, and the
    /// schedule ends on `target`.
    Transition {
        from: String,
        to: String,
        target: String,
    },
}

/// A controller of one kind (`ctpd`, `mpc`, ...) whose gait can be changed while walking:
/// a requested gait takes effect through one transition step, switching at impacts.
#[derive(Clone)]
pub struct GaitSchedule {
    name: String,
    model: Model,
    options: MpcOptions,
    /// The gait the walker is on, or is transitioning to.
    gait: Gait,
    /// The gait `inner` follows: `gait`, or during a transition step the transition gait.
    following: Gait,
    /// Gaits still to come, one transition step each, in order.
    queue: VecDeque<Gait>,
    /// During a transition step, the name of the gait it started from.
    transition_from: Option<String>,
    /// Event-based PI control of the walking rate (book §7.3) while on `gait`.
    stride: Option<StridePi>,
    /// Gait adaptation from the library at each impact.
    adapt: Option<LibraryAdaptation>,
    /// Leaning into a push, within the stride.
    lean: Option<Lean>,
    /// The lean last applied to `inner`'s coefficients, rad.
    leaning: f64,
    /// Requests made so far ([`GaitSchedule::request_via`]) and the gaits of the last one,
    /// for a second walker that must follow the same requests (the window's twin).
    requests: (u64, Vec<Gait>),
    /// The friction check of transition steps, if the ground's cone is enforced.
    friction: Option<FrictionCheck>,
    /// Transition steps the friction check refused (each waited an impact).
    refused: usize,
    /// Transition steps the friction check replaced by a gentler one.
    replaced: usize,
    inner: BoxedController,
}

impl GaitSchedule {
    pub fn new(
        name: &str,
        model: &Model,
        gait: &Gait,
        options: &MpcOptions,
    ) -> Result<GaitSchedule, ControllerError> {
        let inner = controllers::build_with(name, model, gait, options)?;
        Ok(GaitSchedule::around(inner, name, model, gait, options))
    }

    /// A schedule around `inner`, already built as `name` on `model` and `gait` with
    /// `options` (e.g. the controller of a [`crate::scenario::Setup`]).
    pub fn around(
        inner: BoxedController,
        name: &str,
        model: &Model,
        gait: &Gait,
        options: &MpcOptions,
    ) -> GaitSchedule {
        GaitSchedule {
            inner,
            name: name.into(),
            model: model.clone(),
            options: options.clone(),
            gait: gait.clone(),
            following: gait.clone(),
            queue: VecDeque::new(),
            transition_from: None,
            stride: None,
            adapt: None,
            lean: None,
            leaning: 0.0,
            requests: (0, Vec::new()),
            friction: None,
            refused: 0,
            replaced: 0,
        }
    }

    /// Puts on (or takes off) the friction check of transition steps
    /// ([`FrictionCheck`]): a transition that would slip waits for the next impact.
    pub fn set_friction_check(&mut self, check: Option<FrictionCheck>) {
        self.friction = check;
    }

    /// How many times the friction check made a transition wait an impact.
    pub fn refused(&self) -> usize {
        self.refused
    }

    /// Transition steps the friction check replaced by [`FrictionCheck::gentle`]'s.
    pub fn replaced(&self) -> usize {
        self.replaced
    }

    /// Puts on (or, with `None`, takes off) the lean layer: every tick, the torso turns against
    /// the external torque about the stance foot estimated from the state
    /// ([`crate::controllers::lean`]).
    pub fn set_lean(&mut self, lean: Option<Lean>) {
        if lean.is_none() && self.leaning != 0.0 {
            self.inner.set_alpha(&self.following.alpha);
            self.leaning = 0.0;
        }
        self.lean = lean;
    }

    /// Takes the stride-to-stride layers off (a switch under way goes on).
    pub fn clear_stride(&mut self) {
        if let Some(pi) = self.stride.take()
            && pi.w != 0.0
        {
            // Back to the gait's own coefficients.
            let alpha = self.gait.alpha;
            if self.transition_from.is_none() && self.inner.set_alpha(&alpha) {
                self.following.alpha = alpha;
            }
        }
        self.adapt = None;
    }

    /// The gait the walker is on, or is switching to.
    pub fn gait(&self) -> &Gait {
        &self.gait
    }

    /// The lean layer, if on.
    pub fn lean(&self) -> Option<&Lean> {
        self.lean.as_ref()
    }

    /// Adds gait adaptation from the library: at each impact where no switch is under way, the
    /// gait nearest the post-impact state takes over through a transition step.
    pub fn set_adaptation(&mut self, adapt: LibraryAdaptation) {
        self.adapt = Some(adapt);
    }

    /// Adds event-based PI control of the walking rate around the schedule's gait (book §7.3):
    /// from the next impact on, each impact updates the gait's coefficients. A gait switch
    /// ends it (its `α*` is the gait it was built on).
    pub fn set_stride(&mut self, pi: StridePi) {
        self.stride = Some(pi);
    }

    /// The PI layer, if on.
    pub fn stride(&self) -> Option<&StridePi> {
        self.stride.as_ref()
    }

    /// Asks for `gait` from the next impact on (replacing an earlier request).
    pub fn request(&mut self, gait: Gait) {
        self.request_via(vec![gait]);
    }

    /// Asks for the gaits `via` in turn, one transition step each, from the next impact on:
    /// a large change of speed in small ones (the book's experiments changed speed by
    /// 0.1 m/s at a time). The end of a transition step lies on `S ∩ Z_β` (7.12b), so the next
    /// transition `(β→γ)` can start at once. Replaces an earlier request.
    pub fn request_via(&mut self, via: Vec<Gait>) {
        // The run's phase mode carries over to every gait it switches to.
        let phase = self.gait.phase;
        self.requests = (self.requests.0 + 1, via.clone());
        self.queue = via.into_iter().map(|g| Gait { phase, ..g }).collect();
    }

    /// How many requests were made so far, and the gaits of the last one as asked for.
    pub fn last_request(&self) -> (u64, &[Gait]) {
        (self.requests.0, &self.requests.1)
    }

    pub fn phase(&self) -> Phase {
        let target = self.target().to_string();
        if let Some(from) = &self.transition_from {
            Phase::Transition {
                from: from.clone(),
                to: self.gait.name.clone(),
                target,
            }
        } else if !self.queue.is_empty() && target != self.gait.name {
            Phase::Pending {
                from: self.gait.name.clone(),
                to: target,
            }
        } else {
            Phase::Steady(self.gait.name.clone())
        }
    }

    /// The name of the gait the schedule ends on.
    pub fn target(&self) -> &str {
        self.target_gait().name.as_str()
    }

    /// The gait the schedule ends on: the last one asked for, or the one it is on.
    pub fn target_gait(&self) -> &Gait {
        self.queue.back().unwrap_or(&self.gait)
    }

    /// The gait the controller follows now (during a transition step, the transition gait).
    pub fn following(&self) -> &Gait {
        &self.following
    }

    /// The controller's name (`ctpd`, `mpc`, ...).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Switches to the controller `name` now, on the gait being followed (during a transition
    /// step, the transition gait), keeping the schedule.
    pub fn switch_controller(&mut self, name: &str) -> Result<(), ControllerError> {
        self.inner = controllers::build_with(name, &self.model, &self.following, &self.options)?;
        self.name = name.into();
        Ok(())
    }

    fn rebuild(&mut self, gait: &Gait) {
        // The names and options were validated when the schedule was built.
        if let Ok(c) = controllers::build_with(&self.name, &self.model, gait, &self.options) {
            self.inner = c;
            self.following = gait.clone();
        }
    }
}

impl Controller for GaitSchedule {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.control_at(t, x, &Pose::new(&x.q))
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        if let Some(lean) = &mut self.lean {
            let angle = lean.update(&self.model, t, x, pose);
            if angle != 0.0 || self.leaning != 0.0 {
                // Every controller here follows new coefficients in place.
                self.inner
                    .set_alpha(&lean::leaned(&self.following.alpha, angle));
                self.leaning = angle;
            }
        }
        self.inner.control_at(t, x, pose)
    }

    fn on_impact(&mut self, t: f64, post: &State) {
        if let Some(lean) = &mut self.lean {
            lean.on_impact();
        }
        let mut adapted = false;
        if let Some(adapt) = &self.adapt
            && self.queue.is_empty()
            && self.transition_from.is_none()
            && let Some(g) = adapt.next(&self.model, &self.gait.name, post)
            && g.name != self.gait.name
        {
            adapted = true;
            // Asked for now, so the transition step starts at this impact: the state is in
            // Δ(S ∩ Z_α) of the gait just walked (7.12a).
            self.queue.push_back(Gait {
                phase: self.gait.phase,
                ..g.clone()
            });
        }
        while self.queue.front().is_some_and(|g| *g == self.gait) {
            self.queue.pop_front();
        }
        // Friction check (book 7.11–7.13 with the cone of thesis 3.55): a transition that
        // would slip or lift the stance foot is replaced by one with other middle columns
        // that does not ([`FrictionCheck::gentle`]); if there is none it waits, one more step
        // on the gait being walked and the check again at the next impact; the library layer
        // asks afresh then.
        let mut gentle = None;
        let wait = match (&mut self.friction, self.queue.front()) {
            (Some(check), Some(to)) => {
                if check.admits(&self.model, &self.gait, to, post) {
                    false
                } else {
                    gentle = check.gentle(&self.model, &self.gait, to, post);
                    gentle.is_none()
                }
            }
            _ => false,
        };
        self.replaced += usize::from(gentle.is_some());
        if wait {
            self.refused += 1;
            if adapted {
                self.queue.clear();
            }
        } else if !self.queue.is_empty() {
            self.stride = None;
        }
        let next = if wait { None } else { self.queue.pop_front() };
        if let Some(to) = next {
            // After an impact on α (or at the end of a transition onto α) the state is in
            // Δ(S ∩ Z_α) ⊂ Z_(α→β) (7.12a).
            let step = gentle.unwrap_or_else(|| transition(&self.gait, &to));
            self.transition_from = Some(self.gait.name.clone());
            self.rebuild(&step);
            self.gait = to;
        } else if self.transition_from.take().is_some() {
            // The transition step ended on S ∩ Z_β: β from here (7.12b).
            let target = self.gait.clone();
            self.rebuild(&target);
            // With `library+pi`, β's own PI layer takes over from this impact. (A PI put on
            // during the transition step, around β, carries on.)
            if let Some(adapt) = &self.adapt {
                self.stride = adapt.pi_for(&target.name).map(|pi| pi.restarted(Some(t)));
            }
        } else if let Some(pi) = &mut self.stride {
            // Case I (7.17): the post-impact state is on the updated gait's manifold already.
            let alpha = pi.on_impact(t, stride::step_length(&self.model, post));
            if self.inner.set_alpha(&alpha) {
                self.following.alpha = alpha;
            } else {
                let gait = Gait {
                    alpha,
                    ..self.gait.clone()
                };
                self.rebuild(&gait);
            }
        }
        self.inner.on_impact(t, post);
    }

    fn fell_back(&self) -> bool {
        self.inner.fell_back()
    }
}
