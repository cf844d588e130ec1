"""The plant against two independent engines, at 1000 random states: mass matrix, bias
C q' + G, and accelerations under random torques, to 1e-9 relative after mapping each
engine's relative joint angles onto our coordinates.

- MuJoCo (`mujoco_rabbit.py`): an MJCF model of RABBIT from the same parameters, rooted at
  the stance foot by a hinge, contacts off, joint damping = the viscous friction.
- Pinocchio (`pinocchio_rabbit.py`): a `pinocchio.Model` built joint by joint, rooted the same
  way; crba, recursive Newton-Euler and the articulated body algorithm, with the friction as
  a generalised force.

Both engines are test dependencies (`scripts/test` installs `mujoco` and `pin`)."""

import numpy as np
import pytest

import mujoco
import pinocchio
import walker
from mujoco_rabbit import MujocoRabbit
from pinocchio_rabbit import PinocchioRabbit

STATES = 1000
TOLERANCE = 1e-9
ENGINES = {
    "mujoco": (MujocoRabbit, mujoco.__version__),
    "pinocchio": (PinocchioRabbit, pinocchio.__version__),
}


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


@pytest.mark.parametrize("engine", ENGINES)
def test_mass_matrix_bias_and_accelerations_agree_with_the_engine(engine, states):
    ours = walker.Model()
    build, version = ENGINES[engine]
    theirs = build(ours.params)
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
    print(f"worst relative differences from {engine} {version}", worst)
    for name, value in worst.items():
        assert value < TOLERANCE, f"{name}: {value:.2e}"


@pytest.mark.parametrize("engine", ENGINES)
def test_a_changed_parameter_is_seen_by_the_comparison(engine, states):
    # The comparison can fail: a 5 % heavier torso in the engine only is far outside the
    # tolerance.
    ours = walker.Model()
    p = ours.params  # a fresh dict each time
    p["torso"]["mass"] *= 1.05
    other = ENGINES[engine][0](p)
    q, dq, u = (s[0] for s in states)
    assert relative(ours.forward_dynamics(q, dq, u), other.forward_dynamics(q, dq, u)) > 1e-4
