"""Bad input from Python raises an exception naming the input; the interpreter never crashes
(every case runs in this process)."""

import math

import numpy as np
import pytest

import walker

Q = np.array([2.9, 3.4, -0.3, -0.5, 0.1])
DQ = np.ones(5)
U = np.zeros(4)
MODEL = walker.Model()


def rabbit(**change):
    p = MODEL.params
    for path, value in change.items():
        link, key = path.split("__")
        p[link][key] = value
    return p


CASES = [
    # (call, exception, words the message must contain)
    (lambda: MODEL.mass_matrix([1.0, 2.0, math.nan, 4.0, 5.0]), ValueError, "q[2] is NaN"),
    (lambda: MODEL.gravity(np.full((3, 5), math.inf)), ValueError, "q[0, 0] is inf"),
    (lambda: MODEL.mass_matrix(np.zeros(4)), ValueError, "q: expected shape (5,) or (n, 5), got (4,)"),
    (lambda: MODEL.mass_matrix(np.zeros((2, 3, 5))), ValueError, "got (2, 3, 5)"),
    (lambda: MODEL.forward_dynamics(Q, DQ, np.zeros(5)), ValueError, "u: expected shape (4,)"),
    (lambda: MODEL.mass_matrix(["a", "b", "c", "d", "e"]), TypeError, "q: expected real numbers"),
    (lambda: MODEL.mass_matrix(Q.astype(complex)), TypeError, "dtype complex128"),
    (lambda: MODEL.mass_matrix([[1, 2], [3]]), ValueError, "q: not an array of numbers"),
    (lambda: MODEL.coriolis(np.zeros((3, 5)), np.zeros((4, 5))), ValueError, "q has 3 rows but dq has 4"),
    (lambda: MODEL.position("elbow", Q), ValueError, 'unknown name "elbow"'),
    (lambda: MODEL.forward_dynamics(Q, DQ, U, push=[1.0, 2.0, 3.0]), ValueError, "push: expected shape (2,)"),
    (lambda: MODEL.flight_acceleration(Q, DQ, [0.0, math.nan], [1.0, 0.0], U), ValueError, "com[1] is NaN"),
    (lambda: MODEL.flight_acceleration(Q, DQ, [0.0, 1.0], [1.0, 0.0], np.zeros(5)), ValueError, "u: expected shape (4,)"),
    (lambda: MODEL.landing(Q, DQ, [0.0, 1.0], [1.0, 0.0, 0.0]), ValueError, "com_velocity: expected shape (2,) or (n, 2), got (3,)"),
    (lambda: MODEL.landing(Q, [1.0, math.inf, 0, 0, 0], [0.0, 1.0], [1.0, 0.0]), ValueError, "dq[1] is inf"),
    (lambda: MODEL.landing(np.zeros((3, 5)), DQ, np.zeros((4, 2)), [1.0, 0.0]), ValueError, "q has 3 rows but com has 4"),
    (lambda: MODEL.centroidal_momentum(Q, np.zeros(4)), ValueError, "dq: expected shape (5,)"),
    (lambda: walker.Model("feet7").landing(Q, DQ, [0.0, 1.0], [1.0, 0.0]), ValueError, "Model.landing is the five-link model's"),
    (lambda: walker.Model(rabbit(torso__mass=-12.0)), ValueError, "torso.mass"),
    (lambda: walker.Model(rabbit(femur__length=math.nan)), ValueError, "femur.length"),
    (lambda: walker.Model({"torso": 1}), ValueError, "params"),
    (lambda: walker.Model(42), TypeError, "params: expected None"),
    (lambda: walker.Model("no/such/params.toml"), ValueError, "no/such/params.toml"),
    (lambda: walker.Scenario(steps=0), ValueError, "steps"),
    (lambda: walker.Scenario(controller="telepathy").replace(steps=2) and walker.simulate(controller="telepathy"), ValueError, "telepathy"),
    (lambda: walker.Scenario(torso_mass_scale=-1.0), ValueError, "torso_mass_scale"),
    (lambda: walker.Scenario(noise_percent=math.nan), ValueError, "noise"),
    (lambda: walker.Scenario(colour="red"), ValueError, "unknown field `colour`"),
    (lambda: walker.Scenario(steps="ten"), ValueError, "steps"),
    (lambda: walker.Scenario("no/such/scenario.toml"), ValueError, "no/such/scenario.toml"),
    (lambda: walker.Scenario(push=[{"force": 10.0}]), ValueError, "push"),
    (lambda: walker.Scenario(gait="no/such/gait.json").replace() and walker.simulate(gait="no/such/gait.json"), ValueError, "no/such/gait.json"),
    (lambda: walker.poincare(method="guess"), ValueError, "method"),
    (lambda: walker.basin(nx=0), ValueError, "grid"),
    (lambda: walker.optimize_gait(speed=-1.0), ValueError, "speed"),
    (lambda: walker.Episode(drive="autopilot"), ValueError, "drive"),
    (lambda: walker.Episode().step(np.zeros(3)), ValueError, "action: expected shape (4,)"),
    (lambda: walker.Episode(drive="direct").step([math.nan] * 4), ValueError, "action[0] is NaN"),
    (lambda: walker.Episode().step(None, 10**9), ValueError, "ticks"),
    (lambda: MODEL.mass_matrix(np.broadcast_to(Q, (walker.MAX_ROWS + 1, 5))), ValueError, "more than one call takes"),
]


@pytest.mark.parametrize("call, error, words", CASES, ids=[c[2][:40] for c in CASES])
def test_bad_input_raises_naming_it(call, error, words):
    with pytest.raises(error) as raised:
        call()
    assert words in str(raised.value), str(raised.value)


def test_there_are_at_least_fifteen_cases():
    assert len(CASES) >= 15
