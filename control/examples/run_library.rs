//! Designs the running gait library `assets/gaits/run-*.json` (book §9.5, §9.8.2.4) by
//! continuation in speed from the stick-figure guess:
//! `cargo run --release -p walker-control --example run_library [speeds...]`.
//! The first speed is designed in stages from loose torque and rate bounds to the spec's;
//! every next speed starts from its neighbour's solution.

use nalgebra::DVector;
use walker_control::running::design::{
    RunDesignSpec, RunDesigned, solve, stick_figure_guess, variables_of,
};
use walker_physics::Model;

/// The spec of a library gait: the defaults (book §9.8.2.4: |u| ≤ 100 N m, |q'| ≤ 5 rad/s,
/// friction ratio ≤ 0.6), with the torque, rate and friction bounds multiplied by `relax`.
fn spec(speed: f64, relax: f64) -> RunDesignSpec {
    let base = RunDesignSpec {
        speed,
        ..RunDesignSpec::default()
    };
    RunDesignSpec {
        hip_limit: base.hip_limit * relax,
        knee_limit: base.knee_limit * relax,
        max_rate: base.max_rate * relax,
        max_friction_ratio: base.max_friction_ratio * relax,
        ..base
    }
}

fn design(model: &Model, s: &RunDesignSpec, z: &DVector<f64>) -> Option<RunDesigned> {
    let verbose = std::env::var("VERBOSE").is_ok();
    let mut report = |p: &walker_control::design::nlp::Progress| {
        if verbose {
            eprintln!(
                "{} cost {:.4} viol {:.2e} step {:.1e}",
                p.iteration, p.cost, p.violation, p.step
            );
        }
    };
    match solve(model, s, z, &mut report) {
        Ok(d) => Some(d),
        Err(e) => {
            eprintln!("  {} m/s: {e}", s.speed);
            None
        }
    }
}

fn main() {
    let model = Model::rabbit();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let speeds = if args.is_empty() {
        vec![1.0, 0.8, 0.6, 1.2, 1.5, 2.0]
    } else {
        args
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/gaits");
    let mut done: Vec<(f64, DVector<f64>)> = Vec::new();
    for &v in &speeds {
        let clock = std::time::Instant::now();
        // From the nearest designed speed, or the stick figure in stages.
        let nearest = done
            .iter()
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|(w, z)| (*w, z.clone()));
        let mut result = None;
        if let Some((from, z)) = nearest {
            // Continuation in steps of at most 0.25 m/s (the intermediate gaits not kept).
            let steps = ((v - from).abs() / 0.25).ceil().max(1.0) as usize;
            let mut z = z;
            for k in 1..=steps {
                let w = from + (v - from) * k as f64 / steps as f64;
                result = design(&model, &spec(w, 1.0), &z);
                match &result {
                    Some(d) => z = variables_of(&d.gait),
                    None => break,
                }
            }
        }
        if result.is_none() {
            // From the stick figure, the torque, rate and friction bounds twice the spec's,
            // tightened step by step (halving the step when a stage fails).
            let mut z = stick_figure_guess();
            let (mut relax, mut step) = (2.0f64, 0.5f64);
            let mut tried = 2.0f64;
            while step > 0.02 {
                match design(&model, &spec(v, tried), &z) {
                    Some(d) => {
                        eprintln!("  relax {tried:.3}: feasible, cost {:.1}", d.orbit.cost);
                        z = variables_of(&d.gait);
                        relax = tried;
                        if relax <= 1.0 {
                            result = Some(d);
                            break;
                        }
                    }
                    None => step /= 2.0,
                }
                tried = (relax - step).max(1.0);
            }
        }
        let Some(mut d) = result else {
            eprintln!("{v} m/s: no design");
            continue;
        };
        d.seconds = clock.elapsed().as_secs_f64();
        let stats = d.gait.stats.as_mut().unwrap();
        stats["design_seconds"] = serde_json::json!((d.seconds * 100.0).round() / 100.0);
        let path = dir.join(format!("run-{v:.1}.json"));
        std::fs::write(&path, d.gait.to_json() + "\n").unwrap();
        println!(
            "{v} m/s: {:.1} s, {:?}, {}",
            d.seconds,
            d.status,
            serde_json::to_string(&d.gait.stats).unwrap()
        );
        done.push((v, variables_of(&d.gait)));
    }
}
