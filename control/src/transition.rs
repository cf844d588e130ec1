//! Switching between gaits at impacts through a one-step transition gait, book §7.2
//! (7.11)–(7.13), and the controller that does it ([`GaitSchedule`]).
//!
//! From a gait α to a gait β the transition gait `(α→β)` starts where α's steps start and ends
//! where β's end: its first two columns continue α (so `Δ(S ∩ Z_α) ⊂ Z_(α→β)`, 7.12a), its
//! last two are β's (so `S ∩ Z_(α→β) = S ∩ Z_β`, 7.12b), and the middle columns are the
//! average (7.13). One step on `(α→β)` after an impact on α, then β.

use crate::bezier::{Alpha, DEGREE};
use crate::controllers::{self, BoxedController, ControllerError};
use crate::gait::Gait;
use crate::mpc::MpcOptions;
use std::collections::VecDeque;
use walker_physics::kinematics::Pose;
use walker_physics::{Controller, Model, State, Torques};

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
    }
}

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
pub struct GaitSchedule {
    name: String,
    model: Model,
    options: MpcOptions,
    /// The gait the walker is on, or is transitioning to.
    gait: Gait,
    /// Gaits still to come, one transition step each, in order.
    queue: VecDeque<Gait>,
    /// During a transition step, the name of the gait it started from.
    transition_from: Option<String>,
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
    /// `options` (e.g. the controller of a [`crate::Setup`]).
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
            queue: VecDeque::new(),
            transition_from: None,
        }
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
        self.queue = via.into();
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
        self.queue.back().unwrap_or(&self.gait).name.as_str()
    }

    fn rebuild(&mut self, gait: &Gait) {
        // The names and options were validated when the schedule was built.
        if let Ok(c) = controllers::build_with(&self.name, &self.model, gait, &self.options) {
            self.inner = c;
        }
    }
}

impl Controller for GaitSchedule {
    fn control(&mut self, t: f64, x: &State) -> Torques {
        self.inner.control(t, x)
    }

    fn control_at(&mut self, t: f64, x: &State, pose: &Pose) -> Torques {
        self.inner.control_at(t, x, pose)
    }

    fn on_impact(&mut self, t: f64, post: &State) {
        while self.queue.front().is_some_and(|g| *g == self.gait) {
            self.queue.pop_front();
        }
        if let Some(to) = self.queue.pop_front() {
            // After an impact on α (or at the end of a transition onto α) the state is in
            // Δ(S ∩ Z_α) ⊂ Z_(α→β) (7.12a).
            let step = transition(&self.gait, &to);
            self.transition_from = Some(self.gait.name.clone());
            self.rebuild(&step);
            self.gait = to;
        } else if self.transition_from.take().is_some() {
            // The transition step ended on S ∩ Z_β: β from here (7.12b).
            let target = self.gait.clone();
            self.rebuild(&target);
        }
        self.inner.on_impact(t, post);
    }

    fn fell_back(&self) -> bool {
        self.inner.fell_back()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hzd::Outputs;
    use crate::zero_dynamics::on_manifold;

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
}
