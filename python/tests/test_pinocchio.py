"""The plant against Pinocchio, a second independent engine (`pinocchio_rabbit.py`: a
`pinocchio.Model` of RABBIT built joint by joint from the same parameters, rooted at the
stance foot by a revolute joint, the viscous friction applied as a generalised force), at
1000 random states: mass matrix (crba), bias C q' + G (recursive Newton-Euler), and
accelerations under random torques (articulated body algorithm), to 1e-9 relative after
mapping Pinocchio's relative joint angles onto our coordinates."""

import copy

import numpy as np
import pytest

import walker

import pinocchio  # noqa: E402  (a test dependency: the test environment installs `pin`)
from pinocchio_rabbit import PinocchioRabbit  # noqa: E402

STATES = 1000
TOLERANCE = 1e-9


def relative(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(16)
    lo = np.array([2.6, 2.6, -1.2, -1.2, -0.5])
    hi = np.array([3.8, 3.8, 0.0, 0.0, 0.5])
    q = rng.uniform(lo, hi, size=(STATES, 5))
    dq = rng.uniform(-3.0, 3.0, size=(STATES, 5))
    u = rng.uniform([-75, -75, -50, -50], [75, 75, 50, 50], size=(STATES, 4))
    return q, dq, u


@pytest.fixture(scope="module")
def both():
    model = walker.Model()
    return model, PinocchioRabbit(model.params)


def test_mass_matrix_bias_and_accelerations_agree_with_pinocchio(both, states):
    ours, theirs = both
    q, dq, u = states
    d = ours.mass_matrix(q)
    bias = np.einsum("nij,nj->ni", ours.coriolis(q, dq), dq) + ours.gravity(q)
    ddq = ours.forward_dynamics(q, dq, u)
    worst = {"mass matrix": 0.0, "bias": 0.0, "accelerations": 0.0}
    for i in range(STATES):
        worst["mass matrix"] = max(worst["mass matrix"], relative(d[i], theirs.mass_matrix(q[i])))
        worst["bias"] = max(worst["bias"], relative(bias[i], theirs.bias(q[i], dq[i])))
        worst["accelerations"] = max(
            worst["accelerations"], relative(ddq[i], theirs.forward_dynamics(q[i], dq[i], u[i]))
        )
    print("worst relative differences from Pinocchio", pinocchio.__version__, worst)
    for name, value in worst.items():
        assert value < TOLERANCE, f"{name}: {value:.2e}"


def test_a_changed_parameter_is_seen_by_the_comparison(both, states):
    # The comparison can fail: a 5 % heavier torso in Pinocchio only is far outside the
    # tolerance.
    ours, _ = both
    p = copy.deepcopy(ours.params)
    p["torso"]["mass"] *= 1.05
    other = PinocchioRabbit(p)
    q, dq, u = (s[0] for s in states)
    assert relative(ours.forward_dynamics(q, dq, u), other.forward_dynamics(q, dq, u)) > 1e-4
