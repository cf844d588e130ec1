"""The plant against MuJoCo, an independent engine (`mujoco_rabbit.py`: an MJCF model of
RABBIT from the same parameters, rooted at the stance foot by a hinge, contacts off, joint
damping = the viscous friction), at 1000 random states: mass matrix, bias C q' + G, and
accelerations under random torques, to 1e-9 relative after mapping MuJoCo's relative hinge
angles onto our coordinates."""

import numpy as np
import pytest

import walker

import mujoco  # noqa: E402  (a test dependency: scripts/test installs it)
from mujoco_rabbit import MujocoRabbit  # noqa: E402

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
    return model, MujocoRabbit(model.params)


def test_mass_matrix_bias_and_accelerations_agree_with_mujoco(both, states):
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
    print("worst relative differences from MuJoCo", mujoco.__version__, worst)
    for name, value in worst.items():
        assert value < TOLERANCE, f"{name}: {value:.2e}"


def test_a_changed_parameter_is_seen_by_the_comparison(both, states):
    # The comparison can fail: a 5 % heavier torso in MuJoCo only is far outside the tolerance.
    ours, _ = both
    p = ours.params
    p["torso"]["mass"] *= 1.05
    other = MujocoRabbit(p)
    q, dq, u = (s[0] for s in states)
    assert relative(ours.forward_dynamics(q, dq, u), other.forward_dynamics(q, dq, u)) > 1e-4
