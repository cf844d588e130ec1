//! Prints the constraints a running gait file violates under the default design spec:
//! `cargo run --release -p walker-control --example run_check -- FILE [speed]`.
use walker_control::running::design::{RunDesign, RunDesignSpec, variables_of};
use walker_control::running::gait::RunGait;
use walker_physics::Model;

fn main() {
    let model = Model::rabbit();
    let args: Vec<String> = std::env::args().collect();
    let gait = RunGait::load(std::path::Path::new(&args[1]), &model).unwrap();
    let speed = args.get(2).map_or(1.0, |s| s.parse().unwrap());
    let rate = args.get(3).map_or(5.0, |s| s.parse().unwrap());
    let spec = RunDesignSpec {
        speed,
        max_rate: rate,
        ..Default::default()
    };
    let design = RunDesign::new(model, spec).unwrap();
    for (c, v) in design.violated(&variables_of(&gait), 1e-9) {
        println!("{v:.3e} {}", c.describe());
    }
    let (_, rows) = design.residuals(&variables_of(&gait)).unwrap();
    for (i, (c, v)) in rows.iter().enumerate() {
        if *v > 1e-9 || (i < 3) {
            println!("row {i} {c:?} {v:.3e}");
        }
    }
}
