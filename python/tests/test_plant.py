"""The plant from Python equals the Rust crate bit for bit (the reference file is written by
`tests/python_reference.rs`, which fails when it is out of date), batched or one at a time,
and it is consistent with itself: inverse dynamics undoes forward dynamics, energy is
q'ᵀDq'/2, the Jacobian is the velocity map."""

import json
import pathlib

import numpy as np
import pytest

import walker

REFERENCE = json.loads((pathlib.Path(__file__).parent / "data" / "plant_reference.json").read_text())
ROWS = REFERENCE["states"]


def column(key):
    return np.array([r[key] for r in ROWS])


@pytest.fixture(scope="module")
def model():
    return walker.Model()


def test_every_function_equals_the_crate_bit_for_bit_batched(model):
    q, dq, ddq, u, push = (column(k) for k in ("q", "dq", "ddq", "u", "push"))
    q_plus, dq_plus, impulse = model.impact(q, dq)
    got = {
        "mass_matrix": model.mass_matrix(q),
        "coriolis": model.coriolis(q, dq),
        "gravity": model.gravity(q),
        "forward_dynamics": model.forward_dynamics(q, dq, u),
        "forward_dynamics_pushed": model.forward_dynamics(q, dq, u, push),
        "inverse_dynamics": model.inverse_dynamics(q, dq, ddq),
        "impact_q": q_plus,
        "impact_dq": dq_plus,
        "impulse": impulse,
        "ground_reaction_pushed": model.ground_reaction(q, dq, u, push),
        "swing_foot": model.position("swing_foot", q),
        "swing_foot_velocity": model.velocity("swing_foot", q, dq),
        "swing_foot_jacobian": model.jacobian("swing_foot", q),
        "kinetic_energy": model.kinetic_energy(q, dq),
        "potential_energy": model.potential_energy(q),
    }
    for key, value in got.items():
        np.testing.assert_array_equal(value, column(key), err_msg=key)


def test_one_state_equals_its_row_of_a_batch(model):
    r = ROWS[3]
    np.testing.assert_array_equal(model.mass_matrix(r["q"]), np.array(r["mass_matrix"]))
    np.testing.assert_array_equal(model.forward_dynamics(r["q"], r["dq"], r["u"]), r["forward_dynamics"])
    assert model.kinetic_energy(r["q"], r["dq"]) == r["kinetic_energy"]
    assert isinstance(model.potential_energy(r["q"]), float)


def test_shapes_follow_the_input(model):
    q = column("q")
    assert model.mass_matrix(q[0]).shape == (5, 5)
    assert model.mass_matrix(q).shape == (len(q), 5, 5)
    assert model.gravity(q).shape == (len(q), 5)
    assert model.jacobian("hip", q).shape == (len(q), 2, 5)
    # A single vector goes with a batch of the others.
    a = model.forward_dynamics(q, column("dq")[0], column("u")[0])
    b = model.forward_dynamics(q, np.tile(column("dq")[0], (len(q), 1)), np.tile(column("u")[0], (len(q), 1)))
    np.testing.assert_array_equal(a, b)
    # Integers are numbers too.
    assert model.gravity([3, 3, 0, 0, 0]).shape == (5,)


def test_inverse_dynamics_undoes_forward_dynamics(model):
    q, dq, u = column("q"), column("dq"), column("u")
    ddq = model.forward_dynamics(q, dq, u)
    tau = model.inverse_dynamics(q, dq, ddq)
    bu = np.concatenate([u, np.zeros((len(u), 1))], axis=1)
    # D q'' + C q' + G = B u - F q' (thesis 2.12); Newton-Euler carries no friction.
    np.testing.assert_allclose(tau, bu - model.friction(dq), rtol=0, atol=1e-9)


def test_energy_and_jacobian_agree_with_the_matrices(model):
    q, dq = column("q"), column("dq")
    d = model.mass_matrix(q)
    np.testing.assert_allclose(model.kinetic_energy(q, dq), 0.5 * np.einsum("ni,nij,nj->n", dq, d, dq), rtol=1e-13)
    j = model.jacobian("swing_foot", q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", j, dq), model.velocity("swing_foot", q, dq), atol=1e-13)
    # Christoffel symbols: D' - 2C is skew-symmetric (thesis 2.11).
    h = 1e-6
    d_dot = (model.mass_matrix(q + h * dq) - model.mass_matrix(q - h * dq)) / (2 * h)
    n = d_dot - 2 * model.coriolis(q, dq)
    np.testing.assert_allclose(n, -np.transpose(n, (0, 2, 1)), atol=1e-7)


def test_the_impact_keeps_the_pose_and_swaps_the_legs(model):
    # Thesis (2.20): the configuration is continuous through the impact; relabelling swaps
    # the legs (q1 <-> q2, q3 <-> q4).
    q, dq = ROWS[0]["q"], ROWS[0]["dq"]
    q_plus, dq_plus, impulse = model.impact(q, dq)
    np.testing.assert_array_equal(q_plus, np.array(q)[[1, 0, 3, 2, 4]])
    assert impulse.shape == (2,)


def test_params_round_trip_and_a_changed_model_differs(model):
    p = model.params
    assert p["torso"]["mass"] == 12.0
    assert walker.Model(p).mass_matrix(ROWS[0]["q"]).tolist() == model.mass_matrix(ROWS[0]["q"]).tolist()
    p["torso"]["mass"] = 20.0
    heavy = walker.Model(p)
    assert heavy.total_mass == model.total_mass + 8.0
    assert not np.array_equal(heavy.gravity(ROWS[0]["q"]), model.gravity(ROWS[0]["q"]))
    assert walker.Model("assets/params/rabbit.toml").params == model.params


def test_every_named_point_has_a_position(model):
    q = column("q")
    for name in walker.Model.POINTS:
        assert model.position(name, q).shape == (len(q), 2)
    np.testing.assert_array_equal(model.position("stance_foot", q), 0.0)
