"""Push the walker and plot what happens (run from the repository root):

    python python/examples/push_recovery.py [out.png]

1. The plant: the mass matrix and the accelerations at the thesis gait's pre-impact state.
2. A 40 N shove on the torso through the first step under two controllers: ``ctpd-sat``
   (computed torque within the motor limits, thesis 3.6) and ``mpc-plus``.
3. A figure: torso angle q5 against time, the hip torques, and the stance foot's friction
   ratio |F_T / F_N| against the friction coefficient 0.6 the gaits were designed for.
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import walker  # noqa: E402

model = walker.Model()
zd = walker.zero_dynamics()
print(f"RABBIT, {model.total_mass} kg; thesis gait: delta^2 = {zd['delta_zero_sq']:.3f}")

# The state at the end of one step, just before the impact.
nominal = walker.simulate(controller="ctpd", steps=1)
q, dq = nominal.q[-1], nominal.dq[-1]
print("D(q) at the end of a step:\n", np.array2string(model.mass_matrix(q), precision=3))
print("q'' with the motors off:", np.round(model.forward_dynamics(q, dq, np.zeros(4)), 2))

fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
for controller, color in [("ctpd-sat", "tab:red"), ("mpc-plus", "tab:blue")]:
    run = walker.simulate(controller=controller, steps=6, push=[{"force": 40.0, "step": 0}])
    fall = run.report["fall"]
    label = f"{controller}: {run.outcome}" + (f" ({fall['reason']}, step {fall['step']})" if fall else "")
    print(label)
    axes[0].plot(run.t, run.q[:, 4], color=color, label=label)
    axes[1].plot(run.t, run.u[:, 0], color=color)
    ratio = np.abs(run.grf[:, 0]) / np.maximum(run.grf[:, 1], 1e-9)
    axes[2].plot(run.t, ratio, color=color)
    pushed = run.t[run.push[:, 0] != 0.0]
pushed_until = pushed[-1]  # mpc-plus's first step: the push's extent
axes[0].axvspan(0, pushed_until, color="orange", alpha=0.15, label="40 N push (first step)")
axes[0].set_ylabel("torso q5 (rad)")
axes[0].legend(fontsize=8)
axes[1].set_ylabel("hip torque u1 (N m)")
axes[1].axhline(75, ls="--", color="grey")
axes[1].axhline(-75, ls="--", color="grey")
axes[2].set_ylabel("|F_T / F_N|")
axes[2].axhline(0.6, ls="--", color="grey")
axes[2].set_ylim(0, 1.2)
axes[2].set_xlabel("t (s)")
fig.suptitle("RABBIT pushed: within-stride control under a 40 N shove")
fig.tight_layout()
out = sys.argv[1] if len(sys.argv) > 1 else "push_recovery.png"
fig.savefig(out, dpi=100)
print("wrote", out)
