//! Redesigns shipped running gaits under other bounds, from their own solutions (printed,
//! not saved): `cargo run --release -p walker-control --example run_variant -- HIP KNEE RATE
//! [speeds...]`, e.g. `75 50 5` for the motors' torque limits; `TORSO_PER_RATE=0.002`,
//! `MAX_SLOPE=0.8` set those bounds, `FROM=FILE` and `SAVE=DIR` the start and the output.
use walker_control::running::design::{RunDesignSpec, solve, variables_of};
use walker_control::running::gait::RunGait;
use walker_physics::Model;

fn main() {
    let model = Model::rabbit();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (hip, knee, rate) = (args[0], args[1], args[2]);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/gaits");
    for &v in &args[3..] {
        // FROM=FILE starts from another gait file (e.g. a saved variant); SAVE=DIR keeps the
        // results as DIR/run-variant-SPEED.json.
        let from = std::env::var("FROM").map_or_else(
            |_| dir.join(format!("run-{v:.1}.json")),
            std::path::PathBuf::from,
        );
        let gait = RunGait::load(&from, &model).unwrap();
        let spec = RunDesignSpec {
            speed: v,
            hip_limit: hip,
            knee_limit: knee,
            max_rate: rate,
            max_torso_per_rate: std::env::var("TORSO_PER_RATE")
                .ok()
                .map(|v| v.parse().unwrap()),
            max_slope: std::env::var("MAX_SLOPE").map_or(0.95, |v| v.parse().unwrap()),
            ..RunDesignSpec::default()
        };
        let clock = std::time::Instant::now();
        match solve(&model, &spec, &variables_of(&gait), &mut |_| {}) {
            Ok(d) => {
                if let Ok(out) = std::env::var("SAVE") {
                    let path = std::path::Path::new(&out).join(format!("run-variant-{v}.json"));
                    std::fs::write(path, d.gait.to_json()).unwrap();
                }
                let s = d.gait.stats.unwrap();
                println!(
                    "{v} m/s: {:.1} s, cost {}, peak {}, slope {}, friction {}, torso/rate {}, a5/% {}",
                    clock.elapsed().as_secs_f64(),
                    s["cost"],
                    s["peak_torque_nm"],
                    s["slope"],
                    s["max_friction_ratio"],
                    s["torso_per_take_off_rate"],
                    s["a5_per_percent_of_sigma"]
                );
            }
            Err(e) => println!("{v} m/s: {:.1} s, {e}", clock.elapsed().as_secs_f64()),
        }
    }
}
