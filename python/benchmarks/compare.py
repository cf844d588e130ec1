"""Timings of the Python package against MuJoCo's Python bindings, on this machine, in one run
(run from the repository root, in the test environment `scripts/test` makes):

    target/python-venv/bin/python python/benchmarks/compare.py

Rows (medians of repeated timings):
- forward dynamics over 10^6 states in one vectorised call, per state;
- one forward-dynamics call for one state, per call (the overhead of crossing into Rust);
- the same through MuJoCo (`mj_forward` on the RABBIT model of `python/tests/mujoco_rabbit.py`)
  and Pinocchio (`aba` on `python/tests/pinocchio_rabbit.py`): their Python APIs take one
  state per call, so each row is a Python loop over one call;
- the same three for the seven-link walker with feet (`feet7`, book Table 10.1), MuJoCo's
  model built from the same robot file (`python/tests/robot_engines.py`);
- environment steps per second of `walker/PushRecovery-v0` (10 ms of simulation each; an
  episode that falls is reset, and the reset is counted).
"""

import pathlib
import statistics
import sys
import time

import numpy as np

import walker
from walker.envs import PushRecoveryEnv

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from mujoco_rabbit import MujocoRabbit, to_qpos, to_qvel  # noqa: E402


def median_time(f, repeats=7):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    rng = np.random.default_rng(0)
    n = 1_000_000
    q = rng.uniform([2.6, 2.6, -1.2, -1.2, -0.5], [3.8, 3.8, 0.0, 0.0, 0.5], size=(n, 5))
    dq = rng.uniform(-3, 3, size=(n, 5))
    u = rng.uniform(-50, 50, size=(n, 4))
    model = walker.Model()
    rows = []
    batch = median_time(lambda: model.forward_dynamics(q, dq, u), repeats=5) / n
    rows.append(("walker: forward_dynamics, 10^6 states in one call", batch, "per state"))
    single = median_time(lambda: [model.forward_dynamics(q[i], dq[i], u[i]) for i in range(10_000)]) / 10_000
    rows.append(("walker: forward_dynamics, one state per call", single, "per call"))

    import mujoco

    mj = MujocoRabbit(model.params)
    m, d = mj.model, mj.data
    qpos = np.array([to_qpos(x) for x in q[:10_000]])
    qvel = np.array([to_qvel(x) for x in dq[:10_000]])

    def mj_loop():
        for i in range(10_000):
            d.qpos[:] = qpos[i]
            d.qvel[:] = qvel[i]
            mujoco.mj_forward(m, d)

    mj_per = median_time(mj_loop) / 10_000
    rows.append((f"MuJoCo {mujoco.__version__}: mj_forward from Python, per state", mj_per, "per call"))
    import pinocchio
    from pinocchio_rabbit import PinocchioRabbit
    from pinocchio_rabbit import to_qpos as pin_qpos
    from pinocchio_rabbit import to_v as pin_v

    pin = PinocchioRabbit(model.params)
    pq = np.array([pin_qpos(x) for x in q[:10_000]])
    pv = np.array([pin_v(x) for x in dq[:10_000]])
    tau = np.zeros(5)

    def pin_loop():
        for i in range(10_000):
            pinocchio.aba(pin.model, pin.data, pq[i], pv[i], tau)

    pin_per = median_time(pin_loop) / 10_000
    rows.append((f"Pinocchio {pinocchio.__version__}: aba from Python, per state", pin_per, "per call"))

    for action, controller in [("torque", "ctpd"), ("residual", "ctpd-sat"), ("residual", "mpc-plus")]:
        env = PushRecoveryEnv(action=action, controller=controller, max_time=1e3)
        env.reset(seed=0)
        zero = np.zeros(4)
        steps = 200

        def run():
            env.reset(seed=0)
            for _ in range(steps):
                _, _, terminated, truncated, _ = env.step(zero)
                if terminated or truncated:  # a fall: start again (counted in the time)
                    env.reset()

        per = median_time(run, repeats=3) / steps
        rows.append((f"env step, action={action}, {controller} (10 ms)", per, f"{1 / per:,.0f} steps/s"))

    # The seven-link walker with feet (book Table 10.1), the same model in both: ours from
    # its robot file by the fixed-size path, MuJoCo's built from the same file
    # (python/tests/robot_engines.py).
    from robot_engines import MujocoRobot

    feet7 = walker.RobotTree("feet7")
    q7 = rng.uniform(-1.0, 1.0, (n, 7)) + np.array([np.pi, np.pi, -0.3, -0.3, 1.5, 1.5, np.pi])
    dq7 = rng.uniform(-3, 3, (n, 7))
    u7 = rng.uniform(-50, 50, (n, 6))
    batch7 = median_time(lambda: feet7.forward_dynamics(q7, dq7, u7), repeats=5) / n
    rows.append(("walker: feet7 forward_dynamics, 10^6 states in one call", batch7, "per state"))
    single7 = median_time(lambda: [feet7.forward_dynamics(q7[i], dq7[i], u7[i]) for i in range(10_000)]) / 10_000
    rows.append(("walker: feet7 forward_dynamics, one state per call", single7, "per call"))
    mj7 = MujocoRobot(pathlib.Path(__file__).resolve().parents[2] / "assets/robots/feet7.toml", feet7.pinned)
    qpos7 = np.array([mj7.file.qpos(x) for x in q7[:10_000]])
    qvel7 = np.array([mj7.file.P @ x for x in dq7[:10_000]])
    m7, d7 = mj7.model, mj7.data

    def mj7_loop():
        for i in range(10_000):
            d7.qpos[:] = qpos7[i]
            d7.qvel[:] = qvel7[i]
            mujoco.mj_forward(m7, d7)

    mj7_per = median_time(mj7_loop) / 10_000
    rows.append((f"MuJoCo {mujoco.__version__}: feet7 mj_forward from Python, per state", mj7_per, "per call"))

    width = max(len(r[0]) for r in rows)
    for name, seconds, note in rows:
        value = "—" if seconds != seconds else f"{seconds * 1e6:10.3f} µs"
        print(f"{name:<{width}}  {value:>14}  {note}")
    for name, per in [("MuJoCo", mj_per), ("Pinocchio", pin_per)]:
        print(f"{name}'s Python call / walker's vectorised per state = {per / batch:.1f}x; "
              f"/ walker's one-state call = {per / single:.2f}x")
    print(f"feet7: MuJoCo's Python call / walker's vectorised per state = {mj7_per / batch7:.1f}x; "
          f"/ walker's one-state call = {mj7_per / single7:.2f}x")


if __name__ == "__main__":
    main()
