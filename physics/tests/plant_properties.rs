//! Property tests of the closed-form plant over random states (issue: "the plant is exact").

use nalgebra::SVector;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use walker_physics::integrate::{self, Integrator};
use walker_physics::rnea;
use walker_physics::{Config, Mat5, Model, Params, Rates, State, Torques};

fn config() -> impl Strategy<Value = Config> {
    proptest::array::uniform5(-std::f64::consts::PI..std::f64::consts::PI).prop_map(Config::from)
}

fn rates(scale: f64) -> impl Strategy<Value = Rates> {
    proptest::array::uniform5(-scale..scale).prop_map(Rates::from)
}

/// `dD/dq_i` by central differences (test oracle only; the plant never differentiates numerically).
fn d_partial(m: &Model, q: &Config, i: usize) -> Mat5 {
    let h = 1e-6;
    let (mut qp, mut qm) = (*q, *q);
    qp[i] += h;
    qm[i] -= h;
    (m.mass_matrix(&qp) - m.mass_matrix(&qm)) / (2.0 * h)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// thesis (2.9): D is symmetric positive definite everywhere.
    #[test]
    fn mass_matrix_is_symmetric_positive_definite(q in config()) {
        let d = Model::rabbit().mass_matrix(&q);
        prop_assert!((d - d.transpose()).norm() <= 1e-14 * d.norm());
        let eig = d.symmetric_eigenvalues();
        prop_assert!(eig.min() > 1e-3, "eigenvalues {eig}");
    }

    /// With C from Christoffel symbols (thesis 2.11), `D' - 2C` is skew-symmetric.
    #[test]
    fn d_dot_minus_two_c_is_skew(q in config(), dq in rates(5.0)) {
        let m = Model::rabbit();
        let h = 1e-6;
        let d_dot = (m.mass_matrix(&(q + dq * h)) - m.mass_matrix(&(q - dq * h))) / (2.0 * h);
        let n = d_dot - m.coriolis(&q, &dq) * 2.0;
        let scale = d_dot.norm().max(1.0);
        prop_assert!((n + n.transpose()).norm() < 1e-7 * scale, "N + N^T = {}", n + n.transpose());
    }

    /// The closed-form C equals a finite-difference evaluation of the Christoffel sum (2.11).
    #[test]
    fn coriolis_matches_finite_difference_christoffel(q in config(), dq in rates(5.0)) {
        let m = Model::rabbit();
        let partials: Vec<Mat5> = (0..5).map(|i| d_partial(&m, &q, i)).collect();
        let c_fd = Mat5::from_fn(|k, j| {
            (0..5)
                .map(|i| 0.5 * (partials[i][(k, j)] + partials[j][(k, i)] - partials[k][(i, j)]) * dq[i])
                .sum::<f64>()
        });
        let c = m.coriolis(&q, &dq);
        prop_assert!((c - c_fd).norm() < 1e-6 * c.norm().max(1.0), "C - C_fd = {}", c - c_fd);
    }

    /// paper §3.2: recursive Newton–Euler equals `D q'' + C q' + G` (friction is outside both).
    #[test]
    fn rnea_equals_lagrangian(q in config(), dq in rates(5.0), ddq in rates(30.0)) {
        let m = Model::rabbit();
        let lagrange = m.mass_matrix(&q) * ddq + m.coriolis(&q, &dq) * dq + m.gravity(&q);
        let newton_euler = rnea::inverse_dynamics(&Params::RABBIT, &q, &dq, &ddq);
        prop_assert!((lagrange - newton_euler).norm() <= 1e-10 * lagrange.norm().max(1.0),
            "Lagrange {lagrange} vs RNEA {newton_euler}");
    }

    /// Forward dynamics inverts RNEA: torques from RNEA reproduce the accelerations.
    #[test]
    fn forward_dynamics_inverts_rnea(q in config(), dq in rates(3.0), ddq in rates(20.0)) {
        let mut p = Params::RABBIT;
        p.friction.hip = 0.0;
        p.friction.knee = 0.0;
        let m = Model::new(p).unwrap();
        let tau = rnea::inverse_dynamics(&p, &q, &dq, &ddq);
        // Only q1..q4 are actuated: hold the torso's generalised force in the state by
        // choosing ddq consistent with zero q5 torque.
        let u = Torques::new(tau[0], tau[1], tau[2], tau[3]);
        let acc = m.forward_dynamics(&State::new(q, dq), &u, None);
        let residual = rnea::inverse_dynamics(&p, &q, &dq, &acc);
        prop_assert!((residual.fixed_rows::<4>(0) - u).norm() < 1e-8 * u.norm().max(1.0));
        prop_assert!(residual[4].abs() < 1e-8 * u.norm().max(1.0));
    }
}

/// Without friction and torques the pinned walker is conservative: the adaptive integrator
/// keeps the total energy to 1e-8 relative over 2 s from random states.
#[test]
fn energy_is_conserved_without_friction_or_torque() {
    let mut p = Params::RABBIT;
    p.friction.hip = 0.0;
    p.friction.knee = 0.0;
    let m = Model::new(p).unwrap();
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    for _ in 0..8 {
        let q = config().new_tree(&mut runner).unwrap().current();
        let dq = rates(2.0).new_tree(&mut runner).unwrap().current();
        let x0 = State::new(q, dq);
        let mut f = |x: &SVector<f64, 10>| {
            let s = State::from_vector(x);
            let acc = m.forward_dynamics(&s, &Torques::zeros(), None);
            let mut d = SVector::<f64, 10>::zeros();
            d.fixed_rows_mut::<5>(0).copy_from(&s.dq);
            d.fixed_rows_mut::<5>(5).copy_from(&acc);
            d
        };
        let mut never = |_: &SVector<f64, 10>| 1.0;
        let mut hint = 1e-3;
        let adaptive = Integrator::Adaptive {
            rtol: 1e-12,
            atol: 1e-12,
        };
        let (xv, dxv) = (x0.to_vector(), f(&x0.to_vector()));
        let r = integrate::advance(adaptive, &mut f, &mut never, &xv, &dxv, 1.0, 2.0, &mut hint);
        let e0 = m.energy(&x0);
        let e1 = m.energy(&State::from_vector(&r.x));
        let scale = m.kinetic_energy(&x0) + m.potential_energy(&x0.q).abs();
        assert!(
            (e1 - e0).abs() < 1e-8 * scale,
            "energy drift {} of {scale}",
            e1 - e0
        );
    }
}
