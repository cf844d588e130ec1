//! The flight's authority over the torso on the shipped running gaits: the `a5` the deadbeat
//! landing (9.56)-(9.57) needs after a take-off off the orbit, the take-off rate scaled or
//! the torso turned: `cargo run --release -p walker-control --example run_authority`.
use walker_control::running::design::torso_sensitivity;
use walker_control::running::flight::FlightPlan;
use walker_control::running::gait::RunGait;
use walker_physics::running::flight::FlightState;
use walker_physics::{Model, State, Vec2};

fn main() {
    let model = Model::rabbit();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/gaits");
    println!(
        "speed | |da5/dq5| | a5 (rad) for take-off rate x0.99 / 1.05 / 1.10 | a5 for torso +1 / +5 mrad"
    );
    for v in [0.6, 0.8, 1.0, 1.2, 1.5, 2.0] {
        let gait = RunGait::load(&dir.join(format!("run-{v:.1}.json")), &model).unwrap();
        let (auth, _) = torso_sensitivity(&model, &gait);
        let target = gait.landing(&model);
        let a5 = |x: State| {
            let t = FlightState::from_stance(&model, &x, Vec2::zeros());
            match FlightPlan::new(&model, &target, &t, &gait.a5) {
                Ok(p) => format!("{:.2}", (p.polynomial.a5 - gait.a5).norm()),
                Err(e) => format!("{e:?}"),
            }
        };
        let x = gait.stance.x_minus;
        let scaled = |k: f64| a5(State::new(x.q, x.dq * k));
        let turned = |d: f64| {
            let mut q = x.q;
            q[4] += d;
            a5(State::new(q, x.dq))
        };
        println!(
            "{v} | {:.0} | {} / {} / {} | {} / {}",
            1.0 / auth.norm(),
            scaled(0.99),
            scaled(1.05),
            scaled(1.10),
            turned(1e-3),
            turned(5e-3)
        );
    }
}
