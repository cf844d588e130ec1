//! Tests of the model of walking with feet, named for the book's claims.

use super::hybrid::{FootCommand, FootConfig, FootController, FootState, FootTorques, FootedSim};
use super::*;
use crate::trajectory::{FallReason, Outcome};

fn feet7() -> Feet {
    Feet::load("feet7").unwrap()
}

use crate::robot::testing::Numbers;

/// A flat-footed pose near standing: small joint angles, the sole at π.
fn flat_state(rng: &mut Numbers) -> (DVector<f64>, DVector<f64>) {
    let mut q = rng.vector(DOF, 0.6);
    q[SOLE] = PI;
    let mut dq = rng.vector(DOF, 2.0);
    dq[SOLE] = 0.0;
    (q, dq)
}

#[test]
fn feet7_is_measured_as_book_fig_10_3() {
    let m = feet7();
    assert_eq!(
        m.tree.coordinates,
        [
            "hip-1",
            "hip-2",
            "knee-1",
            "knee-2",
            "ankle-1",
            "ankle-2",
            "foot-1-angle"
        ]
    );
    assert!((m.sole - 0.16).abs() < 1e-15);
    // The ankle is 0.10 m behind the toe, at the sole's height (ankle height 0).
    assert!(
        (m.ankle - Vec2::new(-0.10, 0.0)).amax() < 1e-15,
        "{}",
        m.ankle
    );
    // Flat: the heel 0.16 m behind the toe, on the ground.
    let q = m.flat_pose();
    let (toe, heel) = m.toe_heel(0, &q);
    assert!(toe.amax() < 1e-15);
    assert!((heel - Vec2::new(-0.16, 0.0)).amax() < 1e-15);
    assert!((m.sole_angle(0, &q) - PI).abs() < 1e-15);
    // Standing straight (the femurs hang from the hips at π, the feet at right angles to
    // the tibias): the hip 0.8 m above the ankle.
    let mut q = q;
    q.rows_mut(0, 6)
        .copy_from_slice(&[PI, PI, 0.0, 0.0, PI / 2.0, PI / 2.0]);
    let hip = m.tree.root_point(&q);
    assert!((hip - Vec2::new(-0.10, 0.8)).amax() < 1e-12, "{hip}");
}

/// Book §11.4: RABBIT with massless 28 cm feet, the ankle 0.20 m behind the toe and 0.08 m
/// above the sole; its mass is RABBIT's (thesis Table 2.1: 32 kg).
#[test]
fn rabbit_feet_is_book_section_11_4() {
    let m = Feet::load("rabbit-feet").unwrap();
    assert!((m.sole - 0.28).abs() < 1e-15);
    assert!(
        (m.ankle - Vec2::new(-0.20, 0.08)).amax() < 1e-15,
        "{}",
        m.ankle
    );
    assert!((m.tree.mass() - 32.0).abs() < 1e-12);
    assert_eq!(m.foot_mass, 0.0);
    let q = m.flat_pose();
    let (toe, heel) = m.toe_heel(0, &q);
    assert!(toe.amax() < 1e-15);
    assert!((heel - Vec2::new(-0.28, 0.0)).amax() < 1e-15);
    // The flat phase's D_a stays positive definite with a massless swing foot.
    let mut rng = Numbers(114);
    for _ in 0..100 {
        let (q, dq) = flat_state(&mut rng);
        assert!(m.flat(&q, &dq, &DVector::zeros(INPUTS)).is_some());
    }
}

/// Book (10.24): in the fully actuated phase the foot-rotation indicator is the centre of
/// pressure, the ground's moment about the toe over its normal force.
#[test]
fn in_the_flat_phase_the_fri_of_10_24_is_the_centre_of_pressure() {
    let m = feet7();
    let mut rng = Numbers(0x853c49e6748fea9b);
    for _ in 0..1000 {
        let (q, dq) = flat_state(&mut rng);
        let u = rng.vector(INPUTS, 100.0);
        let flat = m.flat(&q, &dq, &u).unwrap();
        assert_eq!(flat.ddq[SOLE], 0.0);
        assert!(
            (flat.cop - flat.fri).abs() < 1e-9 * (1.0 + flat.cop.abs()),
            "cop {} fri {}",
            flat.cop,
            flat.fri
        );
    }
}

/// The flat phase is the full model (10.1) with the ground's moment `λ = cop F_N` on `q_N`:
/// the sole does not turn and the other accelerations are the flat phase's.
#[test]
fn the_flat_phase_is_the_full_model_held_by_the_grounds_moment() {
    let m = feet7();
    let mut rng = Numbers(0xda3e39cb94b95bdb);
    for _ in 0..200 {
        let (q, dq) = flat_state(&mut rng);
        let u = rng.vector(INPUTS, 100.0);
        let flat = m.flat(&q, &dq, &u).unwrap();
        let t = &m.tree;
        let mut rhs = &t.input * &u - t.coriolis(&q, &dq) - t.gravity(&q);
        rhs[SOLE] += flat.cop * flat.force.y;
        let full = t.mass_matrix(&q).cholesky().unwrap().solve(&rhs);
        assert!(
            (&full - &flat.ddq).amax() < 1e-9 * (1.0 + full.amax()),
            "{full} {}",
            flat.ddq
        );
    }
}

/// The ground's force is the rate of the robot's momentum less its weight, `m (p''_cm + g)`:
/// the centre of mass's acceleration against finite differences of its velocity.
#[test]
fn the_grounds_force_is_the_rate_of_momentum() {
    let m = feet7();
    let t = &m.tree;
    let mut rng = Numbers(0x9e3779b97f4a7c15);
    for _ in 0..100 {
        let q = rng.vector(DOF, 3.0);
        let dq = rng.vector(DOF, 3.0);
        let u = rng.vector(INPUTS, 100.0);
        let roll = m.roll(&q, &dq, &u).unwrap();
        let h = 1e-6;
        let v = |s: f64| t.centre_of_mass_jacobian(&(&q + &dq * s)) * (&dq + &roll.ddq * s);
        let a = (v(h) - v(-h)) / (2.0 * h);
        let force = Vec2::new(a[0], a[1] + t.gravity_acceleration()) * t.mass();
        assert!(
            (force - roll.force).amax() < 1e-5 * (1.0 + force.amax()),
            "{force} {}",
            roll.force
        );
        assert_eq!(roll.cop, 0.0, "the toe is the pivot");
    }
}

/// Book (10.5)–(10.7): after the impact the landing foot is still (its ankle and its sole's
/// rate), the momentum changed by the impulse alone, energy was lost, not made; and the
/// relabelled state (10.6) is the same motion seen from the new stance toe.
#[test]
fn the_flat_foot_impact_stops_the_landing_foot_and_keeps_the_motion() {
    let m = feet7();
    let t = &m.tree;
    let mut rng = Numbers(0x2545f4914f6cdd1d);
    for _ in 0..500 {
        let mut q = rng.vector(DOF, 0.8);
        q[SOLE] = PI - 0.3 * rng.next().abs();
        let dq = rng.vector(DOF, 2.0);
        let imp = m.impact(&q, &dq).unwrap();
        assert!(imp.loss >= -1e-9, "energy made: {}", imp.loss);
        let post = imp.extended.rows(0, DOF).clone_owned();
        let toe_velocity = Vec2::new(imp.extended[DOF], imp.extended[DOF + 1]);
        // The landing foot is still: its ankle, and its sole's rate.
        let ankle = m.swing_ankle_jacobian(&q) * &post;
        assert!((Vec2::new(ankle[0], ankle[1]) + toe_velocity).amax() < 1e-10);
        let sole_rate = (t.angle_map.row(m.feet[1].link) * &post)[0];
        assert!(sole_rate.abs() < 1e-10);
        // The momentum changed by the impulse.
        let v_pre = t.centre_of_mass_jacobian(&q) * &dq;
        let v_post = t.centre_of_mass_jacobian(&q) * &post;
        let dp = (Vec2::new(v_post[0], v_post[1]) + toe_velocity - Vec2::new(v_pre[0], v_pre[1]))
            * t.mass();
        assert!(
            (dp - imp.impulse).amax() < 1e-9 * (1.0 + dp.amax()),
            "{dp} {}",
            imp.impulse
        );
        // The relabelled state is the same motion: the hip's velocity seen from the new
        // stance toe (which is still) is its velocity in the world.
        let hip_world = t.root_point_jacobian(&q) * &post;
        let hip_world = Vec2::new(hip_world[0], hip_world[1]) + toe_velocity;
        let hip_new = t.root_point_jacobian(&imp.q) * &imp.dq;
        assert!((Vec2::new(hip_new[0], hip_new[1]) - hip_world).amax() < 1e-10);
        // And the hip is where it was, the new stance toe at the origin.
        let (old_swing_toe, _) = m.toe_heel(1, &q);
        let hip_at = t.root_point(&q) - old_swing_toe;
        assert!((t.root_point(&imp.q) - hip_at).amax() < 1e-12);
    }
}

/// Holds a standing pose by computed torque on the flat foot: `u = B_a⁻¹ (D_a v + H_a)` with
/// a PD law `v` toward the pose.
struct Stand {
    model: Feet,
    pose: DVector<f64>,
}

impl FootController for Stand {
    fn control(&mut self, _t: f64, x: &FootState, _phase: Phase) -> FootCommand {
        let q = DVector::from_column_slice(&x.as_slice()[..DOF]);
        let dq = DVector::from_column_slice(&x.as_slice()[DOF..]);
        let t = &self.model.tree;
        let n = INPUTS;
        let v = (&self.pose - &q).rows(0, n) * 100.0 - dq.rows(0, n) * 20.0;
        let d = t.mass_matrix(&q);
        let h = t.coriolis(&q, &dq) + t.gravity(&q);
        let u = d.view((0, 0), (n, n)) * v + h.rows(0, n);
        FootCommand {
            u: FootTorques::from_column_slice(u.as_slice()),
            roll: false,
        }
    }
}

/// A robot with feet can stand: computed torque on the flat foot holds a crouch with the
/// centre of mass above the sole, the centre of pressure inside it, until the run stalls
/// (no step). Without torques it falls, with the reason.
#[test]
fn a_flat_foot_stands_and_a_limp_robot_falls() {
    let m = feet7();
    // The stance knee bent 0.4 rad, the ankle and hip compensating so that the hip is above
    // the ankle and the torso upright; the swing leg folded up.
    let pose =
        DVector::from_column_slice(&[PI - 0.2, PI - 0.2, 0.4, 1.0, PI / 2.0 - 0.2, PI / 2.0, PI]);
    let mut x0 = FootState::zeros();
    x0.as_mut_slice()[..DOF].copy_from_slice(pose.as_slice());
    x0[1] -= 0.02; // start 0.02 rad off, so that the controller works
    let config = FootConfig {
        max_step_time: 1.0,
        ..FootConfig::default()
    };
    let mut sim = FootedSim::new(m.clone(), config, x0);
    let mut stand = Stand {
        model: m.clone(),
        pose: pose.clone(),
    };
    let outcome = sim.run(&mut stand);
    let samples = &sim.samples;
    assert!(
        matches!(
            outcome,
            Outcome::Fell {
                reason: FallReason::Stalled,
                ..
            }
        ),
        "{outcome}"
    );
    assert!(samples.iter().all(|s| s.phase == Phase::Flat));
    assert!(samples.iter().all(|s| s.cop > -0.16 && s.cop < 0.0));
    let last = samples.last().unwrap();
    assert!((last.x.rows(0, DOF) - pose.fixed_rows::<DOF>(0)).amax() < 1e-3);
    // The weight on the foot: the normal force is m g at rest.
    assert!(
        (last.force.y - 60.742 * 9.81).abs() < 0.5,
        "{}",
        last.force.y
    );
    // Limp, it falls: the centre of pressure leaves the sole.
    struct Limp;
    impl FootController for Limp {
        fn control(&mut self, _: f64, _: &FootState, _: Phase) -> FootCommand {
            FootCommand {
                u: FootTorques::zeros(),
                roll: false,
            }
        }
    }
    let outcome = FootedSim::new(m, config, x0).run(&mut Limp);
    assert!(matches!(outcome, Outcome::Fell { .. }), "{outcome}");
}

/// A push on the torso's centre of mass and one on the hip: the ground's force is the rate
/// of momentum less the weight and the pushes (finite differences of the centre of mass's
/// velocity under the pushed dynamics, which checks their generalised forces `Jᵀ F`), and
/// while flat the FRI of (10.24) is still the centre of pressure.
#[test]
fn the_ground_balances_the_pushes() {
    use crate::disturbance::External;
    let m = feet7();
    let t = &m.tree;
    let mut rng = Numbers(0x2545f4914f6cdd1d);
    for _ in 0..100 {
        let push = External {
            torso: Vec2::new(80.0 * rng.next(), 40.0 * rng.next()),
            hip: Vec2::new(60.0 * rng.next(), 20.0 * rng.next()),
        };
        let q = rng.vector(DOF, 3.0);
        let dq = rng.vector(DOF, 3.0);
        let u = rng.vector(INPUTS, 100.0);
        let roll = m.motion(Phase::Roll, &q, &dq, &u, &push).unwrap();
        let unpushed = m.roll(&q, &dq, &u).unwrap();
        assert!((&roll.ddq - &unpushed.ddq).amax() > 1e-3, "the pushes act");
        let h = 1e-6;
        let v = |s: f64| t.centre_of_mass_jacobian(&(&q + &dq * s)) * (&dq + &roll.ddq * s);
        let a = (v(h) - v(-h)) / (2.0 * h);
        let force = Vec2::new(a[0], a[1] + t.gravity_acceleration()) * t.mass() - push.total();
        assert!(
            (force - roll.force).amax() < 1e-5 * (1.0 + force.amax()),
            "{force} {}",
            roll.force
        );
        let (q, dq) = flat_state(&mut rng);
        let flat = m.motion(Phase::Flat, &q, &dq, &u, &push).unwrap();
        assert!(
            (flat.cop - flat.fri).abs() < 1e-9 * (1.0 + flat.cop.abs()),
            "cop {} fri {}",
            flat.cop,
            flat.fri
        );
    }
}
