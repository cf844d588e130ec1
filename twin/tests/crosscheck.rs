//! The rapier twins against the analytic plant (issue: "The rapier2d multibody twin").

use walker_physics::Model;
use walker_twin::crosscheck;
use walker_twin::floating::ClosedLoop;

/// At 1000 random states and torques rapier's multibody accelerations equal the closed-form
/// forward dynamics (thesis 2.13) to 1e-6 of `1 + |q''|`: the two share nothing but the link
/// parameters. The bound is set by the finite difference of rapier's velocities, whose
/// first-order step error is cancelled by Richardson extrapolation (what remains is O(dt²)
/// and round-off, ~5e-8 here).
#[test]
fn rapier_accelerations_equal_the_closed_form_forward_dynamics() {
    let worst = crosscheck::instantaneous(&Model::rabbit(), 1000, 7);
    assert!(worst < 1e-6, "largest relative error {worst:e}");
}

/// One stance phase of the thesis gait, replayed open loop from the recorded torques in the
/// pinned twin: rapier's semi-implicit Euler makes the joint-angle divergence at impact time
/// shrink in proportion to dt (ratio 2 per halving, to 10 %), and at dt = 1e-4 it is below
/// 2e-4 rad.
#[test]
fn open_loop_divergence_at_impact_shrinks_with_dt_at_first_order() {
    let m = Model::rabbit();
    let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4]
        .iter()
        .map(|dt| crosscheck::open_loop(&m, *dt))
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.8..=2.2).contains(&ratio), "{errors:?}");
    }
    let fine = crosscheck::open_loop(&m, 1e-4);
    assert!(fine < 2e-4, "{fine}");
}

/// The pinned twin, re-rooted at each impact with the analytic impact map, walks the thesis
/// gait under ctpd like the analytic plant: the same step lengths to 1e-4 m over five steps
/// (4e-5 here; the stance phases differ only by rapier's first-order integration), and the
/// same landing times to 2 ms.
#[test]
fn pinned_twin_walks_like_the_analytic_plant() {
    let (length, time) = crosscheck::pinned_walk_errors(&Model::rabbit(), 5);
    assert!(length < 1e-4, "step lengths differ by {length} m");
    assert!(time < 2e-3, "landing times differ by {time} s");
}

/// With a free root and point-foot colliders, rapier's contact solver makes the impacts and
/// holds the stance foot: the walker takes five steps of 0.405 m under ctpd, the post-impact
/// rates agree with the analytic impact map of the twin's own pre-impact state to 0.2 rad/s
/// (of jumps of 1–3 rad/s), the stance foot slips less than 5 mm and no foot sinks 1 mm.
#[test]
fn floating_twin_walks_with_rapier_contacts_and_impacts() {
    let run = ClosedLoop::run(&Model::rabbit(), 5, 1e-4);
    assert_eq!(run.steps, 5, "{:?}", run.fell);
    for len in &run.step_lengths {
        assert!((len - 0.405).abs() < 2e-3, "{:?}", run.step_lengths);
    }
    let worst = run.impact_rate_error.iter().copied().fold(0.0, f64::max);
    assert!(worst < 0.2, "{:?}", run.impact_rate_error);
    assert!(run.max_slip < 5e-3, "{}", run.max_slip);
    assert!(run.max_penetration < 1e-3, "{}", run.max_penetration);
}

mod feet {
    use std::path::Path;
    use walker_control::feet::FeetGait;
    use walker_control::feet::orbit::Orbit;
    use walker_physics::feet::hybrid::FootState;
    use walker_physics::robot::Robot;
    use walker_twin::footed::Skeleton;

    fn assets() -> &'static Path {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets"))
    }

    /// The skeleton of a robot, its gait and the gait's post-impact state on its orbit.
    pub fn setup(robot: &str, gait: &str) -> (Skeleton, FeetGait, FootState) {
        let robot = Robot::load(&assets().join(format!("robots/{robot}.toml"))).unwrap();
        let sk = Skeleton::new(&robot).unwrap();
        let gait = FeetGait::load(&assets().join(format!("gaits/{gait}.json"))).unwrap();
        let orbit = Orbit::new(&sk.model, &gait, 200).unwrap();
        (sk, gait, orbit.x_plus)
    }
}

/// The rapier twin of feet7 built from its robot file: at 1000 random states and torques,
/// welded at the stance toe its accelerations are the flat phase's (10.3) and hinged there the
/// toe roll's (10.1), to 1e-6 of `1 + |q''|` (4e-8 here, Richardson-extrapolated as RABBIT's).
/// rabbit-feet's massless feet (1e-12 kg in rapier, 0 in the model) agree as well (1e-10).
#[test]
fn twin_accelerations_of_the_walkers_with_feet_equal_the_flat_and_roll_dynamics() {
    use walker_physics::feet::Phase;
    for (robot, gait, n, bound) in [
        ("feet7", "feet7-1.0", 1000, 1e-7),
        ("rabbit-feet", "rabbit-feet-0.945", 100, 1e-9),
    ] {
        let (sk, _, x0) = feet::setup(robot, gait);
        for phase in [Phase::Flat, Phase::Roll] {
            let worst = crosscheck::feet_instantaneous(&sk, &x0, phase, n, 7);
            assert!(worst < bound, "{robot} {phase:?}: {worst:e}");
        }
    }
}

/// The floating twin of feet7 with heel and toe balls walks the 1.0 m/s gait under its own
/// controller for 10 steps as the analytic run does: the same step length to 3 mm (1.3 mm
/// here: the toe ball rolls as the foot turns), speed to 1.5 % (0.65),
/// the foot flat while the controller is (the heel never rises) and rolling on its toe before
/// each landing (the heel 4.9 cm up, the model's 5.0), the centre of pressure of rapier's
/// heel and toe impulses at the model's (10.3) to 2 mm (0.4), the normal force to 1 % of the
/// weight (0.2), and every metric of `walker crosscheck --robot feet7` within its tolerance.
#[test]
fn floating_twin_with_feet_walks_like_the_analytic_run() {
    use walker_physics::feet::hybrid::FootConfig;
    use walker_twin::crosscheck::FootSteps;
    use walker_twin::footed::FootedLoop;
    let (sk, gait, x0) = feet::setup("feet7", "feet7-1.0");
    let config = FootConfig::default();
    let run = FootedLoop::run(&sk, &gait, &x0, 10, &config, crosscheck::FLOATING_DT);
    assert_eq!(run.landings.len(), 10, "{:?}", run.fell);
    let (ours, theirs) = (
        FootSteps::of_twin(&run),
        FootSteps::analytic(&sk.model, &gait, &x0, 10, &config),
    );
    assert!((theirs.speed() - 0.998).abs() < 1e-3, "{}", theirs.speed());
    assert!((ours.speed() - theirs.speed()).abs() < 0.015 * theirs.speed());
    for (a, b) in ours.lengths.iter().zip(&theirs.lengths) {
        assert!(
            (a - b).abs() < 3e-3,
            "{:?} {:?}",
            ours.lengths,
            theirs.lengths
        );
    }
    for h in &ours.heel_heights {
        assert!((0.045..0.052).contains(h), "{:?}", ours.heel_heights);
    }
    assert!(run.max_heel_lift < 1e-3, "{}", run.max_heel_lift);
    assert!(run.contact.len() > 2000, "{}", run.contact.len());
    for c in &run.contact {
        assert!((c.cop - c.model_cop).abs() < 2e-3, "{c:?}");
        // Near the ankle, 0.10 m behind the toe, as the analytic run's (docs/robots.md).
        assert!((-0.105..-0.095).contains(&c.cop), "{c:?}");
    }
    for m in crosscheck::feet_closed_loop_metrics(&sk, &gait, &x0, &run, 10) {
        assert!(m.passed(), "{} {} > {}", m.name, m.value, m.tolerance);
    }
}
