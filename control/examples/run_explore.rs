use walker_control::design::nlp::Problem;
use walker_control::gait::Gait;
use walker_control::running::design::*;
use walker_physics::Model;

fn main() {
    let model = Model::rabbit();
    let args: Vec<String> = std::env::args().collect();
    let sa: f64 = args[2].parse().unwrap();
    let sb: f64 = args[3].parse().unwrap();
    let rate: f64 = args[4].parse().unwrap();
    let speed: f64 = args[5].parse().unwrap();
    let z = if args[1] == "stick" {
        let mut z = stick_figure_guess();
        z[30] = rate;
        z
    } else {
        let walk = Gait::load(std::path::Path::new(&args[1])).unwrap();
        guess_from_walking(&walk, sa, sb, rate)
    };
    let relax: f64 = std::env::var("RELAX")
        .ok()
        .map(|v| v.parse().unwrap())
        .unwrap_or(1.0);
    let spec = RunDesignSpec {
        speed,
        max_rate: 5.0 * relax,
        hip_limit: 100.0 * relax,
        knee_limit: 100.0 * relax,
        max_friction_ratio: (0.6 * relax).min(1.9),
        ..Default::default()
    };
    let d = RunDesign::new(model.clone(), spec.clone()).unwrap();
    match d.evaluate(&z) {
        None => {
            println!("undefined");
            let (g, a5) = gait_of(&z, "x").unwrap();
            let t = walker_control::running::flight::LandingTarget::of(&model, &g);
            let x = walker_physics::running::flight::FlightState::from_stance(
                &model,
                &g.x_minus,
                walker_physics::Vec2::zeros(),
            );
            println!(
                "com+ {} com- {} v- {} q+ {} q- {}",
                t.com, x.com, x.com_velocity, t.q_stance, g.x_minus.q
            );
            println!(
                "{:?}",
                walker_control::running::flight::FlightPlan::unsolved(&model, &t, &x, &a5)
                    .map(|p| p.flight_time)
            );
        }
        Some(e) => {
            println!("cost {} viol {}", e.cost, e.violation());
            for (c, v) in d.violated(&z, 1e-6) {
                println!("  {:?} {v:.3}", c);
            }
        }
    }
    if args.len() > 6 {
        let t = std::time::Instant::now();
        let r = solve(&model, &spec, &z, &mut |p| {
            eprintln!(
                "{} cost {:.4} viol {:.2e} step {:.2e} a {:.2}",
                p.iteration, p.cost, p.violation, p.step, p.alpha
            )
        });
        println!("{:.1} s", t.elapsed().as_secs_f64());
        match r {
            Ok(g) => {
                println!("{}", serde_json::to_string_pretty(&g.gait.stats).unwrap());
                std::fs::write(&args[6], g.gait.to_json()).unwrap();
            }
            Err(e) => {
                println!("{e}");
                if let RunDesignError::NotConverged { last, .. } = e {
                    let (o, rows) = d.residuals(&last).unwrap();
                    let mut o2 = o.clone();
                    o2.gait.alpha = Default::default();
                    println!(
                        "{:?}",
                        (
                            o.speed,
                            o.stride_length,
                            o.stance_time,
                            o.flight_time,
                            o.com_plus,
                            o.com_minus,
                            o.take_off_velocity,
                            o.zeta_minus,
                            o.zeta_plus,
                            o.v_zero_minus
                        )
                    );
                    println!(
                        "{:?}",
                        (
                            o.peak_stance_torque,
                            o.peak_flight_torque,
                            o.max_friction_ratio,
                            o.min_normal_force,
                            o.max_rate,
                            o.take_off_lift,
                            o.slope,
                            o.gait.theta_plus,
                            o.gait.theta_minus,
                            o.a5
                        )
                    );
                    for (i, (c, v)) in rows.iter().enumerate() {
                        if *v > 1e-3 || (i < 3 && v.abs() > 1e-3) {
                            println!("  row {i} {c:?} {v:.4}");
                        }
                    }
                    std::fs::write("/tmp/last.txt", format!("{:?}", last.as_slice())).unwrap();
                }
            }
        }
    }
}
