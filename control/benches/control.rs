//! Criterion benchmarks of the controllers and of whole closed-loop runs.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use walker_control::{Gait, Scenario, controllers};
use walker_physics::Model;

fn control(c: &mut Criterion) {
    let model = Model::rabbit();
    let gait = Gait::thesis();
    let post = model.impact(&gait.x_minus).post;
    let mut ctpd = controllers::build("ctpd", &model, &gait).unwrap();
    c.bench_function("ctpd_tick", |b| {
        b.iter(|| ctpd.control(0.0, black_box(&post)))
    });
    let scenario = Scenario::default();
    c.bench_function("ten_steps_ctpd_1khz", |b| {
        b.iter(|| {
            let setup = scenario.build().unwrap();
            let mut ctl = setup.controller;
            setup.sim.run(ctl.as_mut())
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = control
}
criterion_main!(benches);
