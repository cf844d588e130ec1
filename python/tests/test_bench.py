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
