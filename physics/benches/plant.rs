//! Criterion benchmarks of the plant (the `walker bench` table reports the same medians).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use walker_physics::{Model, Params, Rates, State, Torques, rnea};

fn x_minus() -> State {
    State::from_array([
        2.9195, 3.5369, -0.1483, -0.3626, 0.0147, -0.2077, -0.1565, -0.2521, 0.2285, -0.8486,
    ])
}

fn plant(c: &mut Criterion) {
    let m = Model::rabbit();
    let x = x_minus();
    let u = Torques::new(20.0, -30.0, 10.0, 5.0);
    let ddq = Rates::new(1.0, -2.0, 3.0, -4.0, 0.5);
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| m.forward_dynamics(black_box(&x), black_box(&u), None))
    });
    c.bench_function("mass_matrix", |b| b.iter(|| m.mass_matrix(black_box(&x.q))));
    c.bench_function("rnea", |b| {
        b.iter(|| rnea::inverse_dynamics(&Params::RABBIT, black_box(&x.q), &x.dq, &ddq))
    });
    c.bench_function("impact_map", |b| b.iter(|| m.impact(black_box(&x))));
    c.bench_function("ground_reaction_3_55", |b| {
        b.iter(|| m.ground_reaction(black_box(&x), &u, None))
    });
}

criterion_group!(benches, plant);
criterion_main!(benches);
