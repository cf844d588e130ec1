//! What a frame shows, in world coordinates (metres, x forward, y up, the ground at y = 0):
//! the walker's points, its stance leg, the forces drawn as arrows (each at the point it acts
//! on), the hip's recent path and how the run ended. [`Scene::of_session`] takes it from a
//! running [`Session`], as the window does from its live run.

use walker_control::scenario::Session;
use walker_physics::kinematics::{Link, Pose, Skeleton};
use walker_physics::{Leg, Outcome, Vec2};

/// Seconds of hip path the trail shows, one point every [`TRAIL_EVERY`] s (the window's
/// `HISTORY_S` and trail spacing, `app/src/viewer/live.rs`).
pub const TRAIL_S: f64 = 6.0;
pub const TRAIL_EVERY: f64 = 0.02;

/// A force and the point it acts on (world, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force {
    /// N (x forward, y up).
    pub force: Vec2,
    /// World point of application (m).
    pub at: Vec2,
}

/// One frame's content.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The walker's points, world coordinates (the stance foot on the ground).
    pub skeleton: Skeleton,
    /// The physical leg in stance (leg 1 is drawn red, leg 2 blue).
    pub stance_leg: Leg,
    /// The stance foot's ground reaction (N: tangential, normal), drawn at the stance foot;
    /// `None` once the run has ended, as in the window.
    pub grf: Option<Vec2>,
    /// The pushes acting now, each where it acts (the torso's centre of mass, the hip).
    pub pushes: Vec<Force>,
    /// The hip's recent world positions, oldest first.
    pub trail: Vec<Vec2>,
    /// How the run ended, for the banner; `None` while it runs.
    pub outcome: Option<Outcome>,
}

impl Scene {
    /// The walker standing at `q` with its stance foot at `foot_x`, no forces, no trail.
    pub fn standing(
        geometry: &walker_physics::kinematics::Geometry,
        q: &walker_physics::Config,
        foot_x: f64,
        stance_leg: Leg,
    ) -> Scene {
        Scene {
            skeleton: Skeleton::new(geometry, q).translated(Vec2::new(foot_x, 0.0)),
            stance_leg,
            grf: None,
            pushes: Vec::new(),
            trail: Vec::new(),
            outcome: None,
        }
    }

    /// The present of `session`: its state, the ground reaction of its last tick, the pushes
    /// acting now (the scenario's, by the point each acts on, and the one a push event holds
    /// on the torso), the hip's path over the last [`TRAIL_S`] and the outcome.
    pub fn of_session(session: &Session) -> Scene {
        let sim = &session.sim;
        let geometry = &sim.plant.geometry;
        let mut scene = Scene::standing(
            geometry,
            &sim.state().q,
            sim.stance_foot_x(),
            sim.stance_leg(),
        );
        let samples = &sim.trajectory.samples;
        scene.outcome = sim.outcome();
        if scene.outcome.is_none() {
            scene.grf = samples
                .last()
                .map(|s| Vec2::new(s.grf.tangential, s.grf.normal));
        }
        let external = sim.disturbances.external_at(sim.time(), sim.step());
        let torso = external.torso + session.held_push();
        let sk = &scene.skeleton;
        for (force, at) in [
            (torso, sk.com[Link::Torso as usize]),
            (external.hip, sk.hip),
        ] {
            if force != Vec2::zeros() {
                scene.pushes.push(Force { force, at });
            }
        }
        let now = sim.time();
        let from = samples.partition_point(|s| s.t < now - TRAIL_S);
        let mut last = f64::NEG_INFINITY;
        for s in &samples[from..] {
            if s.t - last >= TRAIL_EVERY {
                last = s.t;
                let hip = Pose::new(&s.state.q).position(&geometry.hip);
                scene.trail.push(hip + Vec2::new(s.stance_foot_x, 0.0));
            }
        }
        scene
    }
}
