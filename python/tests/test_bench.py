"""pytest-benchmark timings (`pytest --benchmark-enable python/tests/test_bench.py`; by default
each runs once, as a test that the call works). `python/benchmarks/compare.py` puts the same
numbers beside MuJoCo's."""

import numpy as np

import walker
from walker.envs import PushRecoveryEnv

RNG = np.random.default_rng(0)
N = 100_000
Q = RNG.uniform([2.6, 2.6, -1.2, -1.2, -0.5], [3.8, 3.8, 0.0, 0.0, 0.5], size=(N, 5))
DQ = RNG.uniform(-3, 3, size=(N, 5))
U = RNG.uniform(-50, 50, size=(N, 4))
MODEL = walker.Model()


def test_vectorised_forward_dynamics(benchmark):
    out = benchmark(MODEL.forward_dynamics, Q, DQ, U)
    assert out.shape == (N, 5)


def test_one_forward_dynamics_call(benchmark):
    out = benchmark(MODEL.forward_dynamics, Q[0], DQ[0], U[0])
    assert out.shape == (5,)


def test_env_step(benchmark):
    env = PushRecoveryEnv(action="residual", controller="ctpd-sat", max_time=1e3)
    env.reset(seed=0)
    obs, *_ = benchmark(env.step, np.zeros(4))
    assert obs.shape == (14,)


def test_env_render_640x480(benchmark):
    # A frame of the environment as RecordVideo takes it: the walker now, drawn in-process.
    env = PushRecoveryEnv(action="residual", controller="ctpd-sat", render_mode="rgb_array", render_size=(640, 480))
    env.reset(seed=0, options={"push": {"force": 40.0, "start": 0.0, "end": 1.0}})
    for _ in range(50):
        env.step(np.zeros(4))
    frame = benchmark(env.render)
    assert frame.shape == (480, 640, 3)


FEET7 = walker.RobotTree("feet7")
Q7 = RNG.uniform(-1.0, 1.0, size=(N, 7)) + np.array([np.pi, np.pi, -0.3, -0.3, 1.5, 1.5, np.pi])
DQ7 = RNG.uniform(-3, 3, size=(N, 7))
U7 = RNG.uniform(-50, 50, size=(N, 6))


def test_feet7_vectorised_forward_dynamics(benchmark):
    # The seven-link walker with feet (book Table 10.1) by the fixed-size path.
    out = benchmark(FEET7.forward_dynamics, Q7, DQ7, U7)
    assert out.shape == (N, 7)


def test_feet7_one_forward_dynamics_call(benchmark):
    out = benchmark(FEET7.forward_dynamics, Q7[0], DQ7[0], U7[0])
    assert out.shape == (7,)
