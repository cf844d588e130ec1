"""The exact five-link RABBIT walker (thesis Table 2.1) from Python.

Everything here calls the ``walker-sim`` Rust library, the one beneath the ``walker`` command
line and its window; nothing is implemented twice, so a number from Python equals the
command line's to the bit.

- :class:`Model`: the Lagrangian plant of thesis chapter 2 as numpy functions (mass matrix
  (2.9), Coriolis (2.11), gravity (2.10), forward dynamics (2.12), Newton-Euler inverse
  dynamics, the impact map (2.18)-(2.20), ground reaction, kinematics), one state or ``n``.
- :class:`RobotTree`: the stance dynamics (D, C q', G, contacts and their Jacobians) of any
  robot file (``assets/robots/*.toml``, ``docs/robots.md``), pinned at one of its contacts.
- :class:`Scenario`, :func:`simulate`: the scenario files of ``walker simulate`` (walking,
  running gaits and the walker with feet).
- :func:`zero_dynamics`, :func:`poincare`, :func:`basin`, :func:`optimize_gait`,
  :func:`crosscheck`: the analyses, returning the reports of ``walker <command> --json``.
- :func:`render`: frames of a scenario at given times (the window's scene: ground, walker,
  pushes where they act, the end banner), drawn in this process, as RGB arrays.
- :func:`sweep`, :func:`read_sweep`: disturbance campaigns (``walker sweep``), here on all
  cores or as shards on a Dask cluster, returned as a pandas DataFrame.
- :class:`Episode`: a run stepped from Python; :mod:`walker.envs` builds the Gymnasium
  environment ``walker/PushRecovery-v0`` on it (registered on import).
"""

from ._walker import (
    MAX_ROWS,
    OBSERVATION_LEN,
    Episode,
    FeetRunResult,
    Model,
    RobotTree,
    RunResult,
    RunningRunResult,
    Scenario,
    basin,
    crosscheck,
    optimize_gait,
    poincare,
    render,
    simulate,
    zero_dynamics,
)
from .sweeps import read_sweep, sweep

__all__ = [
    "MAX_ROWS",
    "OBSERVATION_LEN",
    "Episode",
    "FeetRunResult",
    "Model",
    "RobotTree",
    "RunResult",
    "RunningRunResult",
    "Scenario",
    "basin",
    "crosscheck",
    "optimize_gait",
    "poincare",
    "read_sweep",
    "render",
    "simulate",
    "sweep",
    "zero_dynamics",
]


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # the plant and the runs work without it
        return
    if "walker/PushRecovery-v0" not in gymnasium.registry:
        gymnasium.register(
            id="walker/PushRecovery-v0",
            entry_point="walker.envs:PushRecoveryEnv",
        )


_register()
