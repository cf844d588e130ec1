//! The Rust crate's own numbers for the Python package's bit-for-bit test
//! (`python/tests/test_plant.py`): `python/tests/data/plant_reference.json` holds states and
//! what `walker_physics::Model` computes at them. This test recomputes the file and fails if it
//! differs, so the Python test always compares with today's crate; `UPDATE_REFERENCE=1`
//! rewrites it. Floats are written in shortest round-trip form, so the file is exact.

use serde_json::{Value, json};
use walker_sim::physics::kinematics::{Point, Pose};
use walker_sim::physics::rnea::inverse_dynamics;
use walker_sim::physics::{Config, Model, Rates, State, Torques, Vec2};

const STATES: usize = 32;

/// A fixed pseudo-random stream (SplitMix64), so the states never change.
struct Stream(u64);

impl Stream {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn list(v: &[f64]) -> Value {
    json!(v)
}

fn matrix<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Value {
    json!(
        (0..R)
            .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

fn reference() -> Value {
    let model = Model::rabbit();
    let mut rng = Stream(20261216);
    let mut rows = Vec::new();
    for _ in 0..STATES {
        let q = Config::new(
            rng.uniform(2.6, 3.8),
            rng.uniform(2.6, 3.8),
            rng.uniform(-1.2, 0.0),
            rng.uniform(-1.2, 0.0),
            rng.uniform(-0.5, 0.5),
        );
        let dq = Rates::from_fn(|_, _| rng.uniform(-3.0, 3.0));
        let ddq = Rates::from_fn(|_, _| rng.uniform(-20.0, 20.0));
        let u = Torques::new(
            rng.uniform(-75.0, 75.0),
            rng.uniform(-75.0, 75.0),
            rng.uniform(-50.0, 50.0),
            rng.uniform(-50.0, 50.0),
        );
        let push = Vec2::new(rng.uniform(-100.0, 100.0), rng.uniform(-50.0, 50.0));
        let x = State::new(q, dq);
        let imp = model.impact(&x);
        let grf = model.ground_reaction(&x, &u, Some(&push));
        let pose = Pose::new(&q);
        let swing = model.geometry.weights(Point::SwingFoot);
        rows.push(json!({
            "q": list(q.as_slice()),
            "dq": list(dq.as_slice()),
            "ddq": list(ddq.as_slice()),
            "u": list(u.as_slice()),
            "push": list(push.as_slice()),
            "mass_matrix": matrix(&model.mass_matrix(&q)),
            "coriolis": matrix(&model.coriolis(&q, &dq)),
            "gravity": list(model.gravity(&q).as_slice()),
            "forward_dynamics": list(model.forward_dynamics(&x, &u, None).as_slice()),
            "forward_dynamics_pushed": list(model.forward_dynamics(&x, &u, Some(&push)).as_slice()),
            "inverse_dynamics": list(inverse_dynamics(&model.params, &q, &dq, &ddq).as_slice()),
            "impact_q": list(imp.post.q.as_slice()),
            "impact_dq": list(imp.post.dq.as_slice()),
            "impulse": [imp.impulse.tangential, imp.impulse.normal],
            "ground_reaction_pushed": [grf.tangential, grf.normal],
            "swing_foot": list(pose.position(&swing).as_slice()),
            "swing_foot_velocity": list(pose.velocity(&swing, &dq).as_slice()),
            "swing_foot_jacobian": matrix(&pose.jacobian(&swing)),
            "kinetic_energy": model.kinetic_energy(&x),
            "potential_energy": model.potential_energy(&q),
        }));
    }
    json!({ "model": "RABBIT (thesis Table 2.1)", "states": rows })
}

#[test]
fn the_python_reference_file_is_what_the_crate_computes_today() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../python/tests/data/plant_reference.json");
    let text = serde_json::to_string_pretty(&reference()).unwrap() + "\n";
    if std::env::var_os("UPDATE_REFERENCE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &text).unwrap();
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == text,
        "{} is not what the crate computes: run UPDATE_REFERENCE=1 cargo test --release \
         -p walker-tests --test python_reference",
        path.display()
    );
}
