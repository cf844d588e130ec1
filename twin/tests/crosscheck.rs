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

    #[test]
    fn scratch_feet7() {
        let (r, g) = std::env::var("TWIN_ROBOT").map(|r| (r.clone(), std::env::var("TWIN_GAIT").unwrap())).unwrap_or(("feet7".into(), "feet7-1.0".into()));
        let (sk, gait, x0) = setup(&r, &g);
        let t = std::time::Instant::now();
        for m in walker_twin::crosscheck::run_feet(&sk, &gait, &x0, true) {
            println!("{} {:.3e} {} (tol {:.1e}) {}", m.name, m.value, m.unit, m.tolerance, m.why);
        }
        println!("{:?}", t.elapsed());
    }
}

#[test]
fn scratch_detail() {
    use walker_physics::feet::hybrid::FootConfig;
    use walker_twin::crosscheck::FootSteps;
    use walker_twin::footed::FootedLoop;
    let (sk, gait, x0) = feet::setup("feet7", "feet7-1.0");
    let a = FootSteps::analytic(&sk.model, &gait, &x0, 10, &FootConfig::default());
    println!("analytic {:?}", a);
    for dt in [2e-4, 1e-4, 5e-5] {
        let run = FootedLoop::run(&sk, &gait, &x0, 10, &FootConfig::default(), dt);
        let t = FootSteps::of_twin(&run);
        println!("dt {dt}: {:?}\n impact {:?}\n slip {} pen {} speed {} vs {}", t, run.impact_rate_error, run.max_slip, run.max_penetration, t.speed(), a.speed());
        let cop = run.contact.iter().fold(0.0f64, |w, c| w.max((c.cop - c.model_cop).abs()));
        let copr = run.contact.iter().fold((1.0f64, -1.0f64), |w, c| (w.0.min(c.cop), w.1.max(c.cop)));
        println!(" cop {cop} range {copr:?}");
    }
}

#[test]
fn scratch_rf() {
    use walker_physics::feet::hybrid::FootConfig;
    use walker_twin::footed::FootedLoop;
    let (sk, gait, x0) = feet::setup("rabbit-feet", "rabbit-feet-0.945");
    for dt in [1e-4, 2e-5, 1e-5] {
        let run = FootedLoop::run(&sk, &gait, &x0, 3, &FootConfig::default(), dt);
        println!("dt {dt}: landings {} fell {:?} pen {} first contacts {:?}", run.landings.len(), run.fell, run.max_penetration, run.contact.iter().take(3).collect::<Vec<_>>());
    }
}
