"""Type stubs of the compiled half of ``walker`` (``python/src/*.rs``)."""

from os import PathLike
from typing import Any, Literal, Sequence, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
PathArg = Union[str, PathLike[str]]

MAX_ROWS: int
OBSERVATION_LEN: int

class RobotTree:
    """The stance dynamics of a robot file pinned at one of its contacts (``docs/robots.md``).

    ``D(q) q'' + C(q, q') q' + G(q) + F q' = B u`` in the robot's coordinates (``coordinates``):
    its joints' angles, the legs' pairs first, then the root's angle from the upward
    vertical; the pinned contact at the origin."""

    def __init__(self, robot: str, pinned: str | None = None) -> None: ...
    @property
    def coordinates(self) -> list[str]: ...
    @property
    def pinned(self) -> str: ...
    @property
    def torque_limits(self) -> list[float]: ...
    def input_matrix(self) -> Array: ...
    def mass_matrix(self, q: ArrayLike) -> Array: ...
    def coriolis(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def gravity(self, q: ArrayLike) -> Array: ...
    def friction(self, dq: ArrayLike) -> Array: ...
    def forward_dynamics(self, q: ArrayLike, dq: ArrayLike, u: ArrayLike) -> Array:
        """q'' = D^-1 (B u - C q' - G - F q'): (dof,) or (n, dof); u on the actuated joints."""
    def contact(self, name: str, q: ArrayLike) -> Array: ...
    def contact_jacobian(self, name: str, q: ArrayLike) -> Array: ...

class Model:
    """The five-link walker's plant: RABBIT (thesis Table 2.1) or another parameter set;
    Model("feet7") a walker with feet (book ch. 10, seven coordinates, a phase)."""

    POINTS: list[str]
    def __init__(self, params: PathArg | dict[str, Any] | None = None) -> None: ...
    @property
    def params(self) -> dict[str, Any]: ...
    @property
    def total_mass(self) -> float: ...
    @property
    def coordinates(self) -> list[str]: ...
    @property
    def points(self) -> list[str]: ...
    def centre_of_pressure(
        self, q: ArrayLike, dq: ArrayLike, u: ArrayLike, push: ArrayLike | None = None, phase: str = "flat"
    ) -> Array:
        """A walker with feet: (CoP, FRI (10.24)), m from the stance toe."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """D(q), thesis (2.9): (5, 5) or (n, 5, 5)."""
    def coriolis(self, q: ArrayLike, dq: ArrayLike) -> Array:
        """C(q, q'), thesis (2.11): (5, 5) or (n, 5, 5)."""
    def gravity(self, q: ArrayLike) -> Array:
        """G(q), thesis (2.10): (5,) or (n, 5)."""
    def friction(self, dq: ArrayLike) -> Array: ...
    def forward_dynamics(
        self, q: ArrayLike, dq: ArrayLike, u: ArrayLike, push: ArrayLike | None = None, phase: str | None = None
    ) -> Array:
        """q'' of thesis (2.12) under torques u (and a torso push, N); with feet, of a phase."""
    def inverse_dynamics(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        """Newton-Euler: D q'' + C q' + G."""
    def impact(self, q: ArrayLike, dq: ArrayLike) -> tuple[Array, Array, Array]:
        """Thesis (2.18)-(2.20): (q_plus, dq_plus, impulse F2)."""
    def flight_acceleration(
        self, q: ArrayLike, dq: ArrayLike, com: ArrayLike, com_velocity: ArrayLike, u: ArrayLike
    ) -> tuple[Array, Array]:
        """Flight, book (3.85): (ddq, com_acceleration), (5,), (2,) or (n, 5), (n, 2); the
        pinned model's angles and rates about leg end 1 and the world centre of mass."""
    def landing(self, q: ArrayLike, dq: ArrayLike, com: ArrayLike, com_velocity: ArrayLike) -> dict[str, Array]:
        """The landing impact of leg end 2, book (3.98): dq (post-impact rates, pre-impact labels),
        com_velocity (post-impact), impulse (N s; tangential, normal), point, other_leg_end,
        q_plus and dq_plus (relabelled)."""
    def centroidal_momentum(self, q: ArrayLike, dq: ArrayLike) -> float | Array:
        """sigma_cm, the angular momentum about the centre of mass (kg m^2/s, counter-clockwise)."""
    def ground_reaction(
        self, q: ArrayLike, dq: ArrayLike, u: ArrayLike, push: ArrayLike | None = None, phase: str | None = None
    ) -> Array: ...
    def position(self, point: str, q: ArrayLike) -> Array: ...
    def velocity(self, point: str, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def jacobian(self, point: str, q: ArrayLike) -> Array: ...
    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike) -> float | Array: ...
    def potential_energy(self, q: ArrayLike) -> float | Array: ...

class Scenario:
    """One run's definition (the TOML files of assets/scenarios/)."""

    def __init__(self, source: PathArg | dict[str, Any] | Scenario | None = None, /, **fields: Any) -> None: ...
    def replace(self, **fields: Any) -> Scenario: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_toml(self, path: PathArg | None = None) -> str: ...
    def __getattr__(self, name: str) -> Any: ...

class RunResult:
    """One finished run: its report and its 1 kHz samples."""

    report: dict[str, Any]
    t: Array
    q: Array
    dq: Array
    u: Array
    grf: Array
    push: Array
    stance_leg: npt.NDArray[np.int8]
    step: npt.NDArray[np.int64]
    stance_foot_x: Array
    fallback: npt.NDArray[np.bool_]
    @property
    def outcome(self) -> str: ...
    def dataframe(self, library: Literal["pandas", "polars"] = "pandas") -> Any: ...

class FeetRunResult:
    """One finished run of a walker with feet (``robot = "feet7"``): its report and its 1 kHz
    samples (seven coordinates, six torques)."""

    report: dict[str, Any]
    t: Array
    q: Array
    dq: Array
    u: Array
    force: Array
    cop: Array
    fri: Array
    rolling: npt.NDArray[np.bool_]
    step: npt.NDArray[np.int64]
    stance_x: Array
    push: Array
    @property
    def outcome(self) -> str: ...

class RunningRunResult:
    """One finished run of a running gait (``"kind": "run"``, book ch. 9): its report and its
    1 kHz samples. ``phase`` is 0 in stance and 1 in flight; ``q``, ``dq`` and ``base`` are
    about the end of ``leg`` (the stance leg, or in flight the leg that took off)."""

    report: dict[str, Any]
    outcome: Literal["ran", "fell"]
    t: Array
    phase: npt.NDArray[np.int8]
    leg: npt.NDArray[np.int8]
    q: Array
    dq: Array
    base: Array
    com: Array
    com_velocity: Array
    u: Array
    grf: Array
    push: Array
    stride: npt.NDArray[np.int64]

class Episode:
    """A run stepped tick by tick (1 kHz), for learning code."""

    MOTOR_LIMITS: list[float]
    def __init__(self, scenario: Scenario | PathArg | dict[str, Any] | None = None, drive: Literal["controller", "residual", "direct"] = "controller") -> None: ...
    def step(self, action: ArrayLike | None = None, ticks: int = 1) -> int: ...
    def recording(self) -> Scenario: ...
    def observation(self) -> Array: ...
    def render(self, width: int = 640, height: int = 480) -> npt.NDArray[np.uint8]:
        """The walker now, ``(height, width, 3)`` RGB, drawn in this process."""
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def hip_x(self) -> float: ...
    @property
    def torques(self) -> Array: ...
    @property
    def outcome(self) -> Literal["walked", "fell"] | None: ...
    @property
    def fall_reason(self) -> str | None: ...
    @property
    def fall(self) -> tuple[int, float] | None: ...

def simulate(scenario: Scenario | PathArg | dict[str, Any] | None = None, /, **fields: Any) -> RunResult | RunningRunResult | FeetRunResult: ...
def zero_dynamics(gait: PathArg | None = None, params: PathArg | None = None) -> dict[str, Any]: ...
def poincare(controller: str = "ctpd", torso_mass_scale: float = 1.0, gait: PathArg | None = None, params: PathArg | None = None, method: Literal["variational", "stencil", "both"] = "variational") -> dict[str, Any]: ...
def basin(scenario: Scenario | PathArg | dict[str, Any] | None = None, nx: int = 21, ny: int = 21, q5_range: tuple[float, float] = (-0.2, 0.2), dq5dot_range: tuple[float, float] = (-1.5, 1.5), steps: int = 6) -> dict[str, Any]: ...
def optimize_gait(speed: float = 0.8, step_length: float | None = 0.4, max_iterations: int = 200, params: PathArg | None = None, out: PathArg | None = None, name: str | None = None) -> dict[str, Any]: ...
def crosscheck(quick: bool = True, robot: PathArg | None = None, gait: PathArg | None = None) -> dict[str, Any]: ...
def render(scenario: Scenario | PathArg | dict[str, Any], t: float | Sequence[float] = 0.0, width: int = 640, height: int = 480) -> npt.NDArray[np.uint8]:
    """Frames of ``scenario`` at ``t`` (s), drawn in this process: ``(height, width, 3)`` RGB for
    a time, ``(n, height, width, 3)`` for ``n`` times (one run, drawn at each)."""
def sweep_toml(spec: dict[str, Any]) -> str: ...
def sweep_anchor(text: str, file: PathArg | None = None) -> str: ...
def sweep_plan(text: str, shards: int | None = None, yes: bool = False) -> tuple[int, int]: ...
def sweep_prepare(text: str, out: PathArg, n: int) -> list[int]: ...
def sweep_shard(text: str, i: int, n: int) -> bytes: ...
def sweep_store(text: str, out: PathArg, i: int, n: int, data: bytes) -> None: ...
def sweep_merge(out: PathArg, plot: tuple[str, str] | None = None) -> dict[str, Any]: ...
def sweep_local(text: str, out: PathArg, shards: int | None = None, csv: bool = False, yes: bool = False, plot: tuple[str, str] | None = None) -> dict[str, Any]: ...
