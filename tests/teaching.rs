//! The teaching views' numbers come from the model: the energy balance of each step closes,
//! and better with a finer integration.

use walker_sim::control::Scenario;
use walker_sim::control::scenario::PushSpec;
use walker_sim::physics::energy::step_energies;
use walker_sim::physics::{HybridSim, SimConfig};

/// Runs the thesis gait under ctpd for six steps with a 40 N push in step 1, at the given
/// control period, and returns the worst |residual| / |motor work| over the steps.
fn worst_balance(period: f64) -> (f64, Vec<walker_sim::physics::energy::StepEnergy>) {
    let scenario = Scenario {
        steps: 6,
        push: vec![PushSpec {
            force: 40.0,
            vertical: 0.0,
            step: Some(1),
            start: None,
            end: None,
        }],
        ..Scenario::default()
    };
    let setup = scenario.build().unwrap();
    let config = SimConfig {
        control_period: period,
        ..setup.sim.config
    };
    let x0 = setup.gait.x_minus;
    let sim = HybridSim::new(
        setup.sim.plant.clone(),
        config,
        scenario.disturbances(),
        &x0,
    );
    let mut controller = setup.controller;
    let (trajectory, outcome) = sim.run(controller.as_mut());
    assert!(outcome.walked(), "{outcome:?}");
    let steps = step_energies(&setup.sim.plant, &trajectory);
    assert_eq!(steps.len(), 6);
    let worst = steps
        .iter()
        .map(|e| e.residual().abs() / e.motor_work.abs())
        .fold(0.0, f64::max);
    (worst, steps)
}

/// Per step, impact loss aside: ΔE = motor work − friction loss + push work, to 0.1 % of the
/// motor work; the push does work in step 1 only; every impact loses kinetic energy; and the
/// residual shrinks when the control period (and with it the RK4 step and the quadrature)
/// is halved.
#[test]
fn the_energy_balance_of_each_step_closes() {
    let (worst, steps) = worst_balance(1e-3);
    for e in &steps {
        assert!(e.motor_work > 1.0 && e.friction_loss > 0.1, "{e:?}");
        assert!(e.impact_loss > 0.5, "{e:?}");
        assert_eq!(e.push_work != 0.0, e.step == 1, "{e:?}");
    }
    assert!(steps[1].push_work > 1.0, "{:?}", steps[1]);
    assert!(worst < 1e-3, "worst residual {worst:.2e} of the motor work");
    let (finer, _) = worst_balance(5e-4);
    // Second order: halving the period quarters it.
    assert!(finer < worst / 3.0, "{finer:.2e} vs {worst:.2e}");
    println!("worst residual / motor work: {worst:.2e} at 1 ms, {finer:.2e} at 0.5 ms");
}
