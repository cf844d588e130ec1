"""Gymnasium environments on the walker.

``walker/PushRecovery-v0`` (:class:`PushRecoveryEnv`): the RABBIT walker on the thesis gait,
pushed on the torso at a random moment; the agent keeps it walking.

- **Observation** (14 numbers, float64): ``q (5), dq (5)`` (thesis Fig. 2.1 coordinates),
  the phase ``s`` of the gait (0 at a step's start, 1 at its designed end, thesis 3.2), the
  stance leg (1 or 2) and the push acting on the torso (N; x forward, y up).
- **Action** (4 torques on q1..q4, N m, within the motors' 75/75/50/50): the torques
  themselves (``action="torque"``), or a residual added to a named controller's
  (``action="residual"``, default controller ``mpc-plus``). Either is clipped to the limits.
- **Pushes**: one per episode, drawn at ``reset`` from the seeded generator: magnitude
  uniform in ``push_force`` (N), direction uniform in ``push_direction_deg`` (0 forward, 90
  up, 180 backward), onset uniform in ``push_onset`` (s), duration uniform in
  ``push_duration`` (s).
- **Reward** per step: the hip's forward progress (m) minus ``torque_cost`` times the sum of
  squared torques times the step's duration.
- **Ends**: every end of the run ends the episode. A fall terminates it (``terminated``, the
  reason in ``info["fall_reason"]``); ``max_time``, or the scenario's own end when it comes
  first (its ``duration``), truncates it (``truncated``, ``info["end"]`` says which).
- **Randomness**: ``reset(seed=s)`` seeds all of it: the push, and the scenario's input
  noise (``noise_percent``), whose seed is drawn from the same generator.
- Each environment step holds the action for ``frame_skip`` ticks of 1 ms; a changed action
  is logged as a ``residual``/``torques`` event, so :meth:`PushRecoveryEnv.recording` is a
  scenario file that replays the episode.
- ``render_mode="rgb_array"``: :meth:`PushRecoveryEnv.render` draws the walker now in this
  process (the window's scene: ground, walker, trail, ground reaction, the push where it
  acts, the end banner; ``walker.picture`` in Rust), ``render_size`` pixels, so Gymnasium's
  ``RecordVideo`` works without the ``walker`` command line. ``metadata["render_fps"]`` is
  the environment's step rate (``1000 / frame_skip``): a recorded video plays in real time.

The simulation is ``walker.Episode``, the ``Session`` that ``walker simulate`` runs, so the
residual environment with a zero action is ``mpc-plus``'s own run, bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._walker import OBSERVATION_LEN, Episode, Scenario

__all__ = ["PushRecoveryEnv"]

MOTOR_LIMITS = np.asarray(Episode.MOTOR_LIMITS, dtype=np.float64)


def _range(name: str, value: tuple[float, float], lo: float, hi: float) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a pair of numbers (low, high), got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
        raise ValueError(f"{name}: expected {lo} <= low <= high <= {hi}, got ({a}, {b})")
    return a, b


class PushRecoveryEnv(gym.Env):
    """Keep RABBIT walking through a random push (see the module's documentation)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        action: str = "torque",
        controller: str = "mpc-plus",
        scenario: Scenario | str | dict | None = None,
        frame_skip: int = 10,
        max_time: float = 6.0,
        push_force: tuple[float, float] = (0.0, 80.0),
        push_direction_deg: tuple[float, float] = (-180.0, 180.0),
        push_onset: tuple[float, float] = (0.5, 2.5),
        push_duration: tuple[float, float] = (0.05, 0.3),
        torque_cost: float = 1e-4,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 480),
    ) -> None:
        if action not in ("torque", "residual"):
            raise ValueError(f"action: unknown {action!r} (torque, residual)")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: unknown {render_mode!r} (None, 'rgb_array')")
        if not (isinstance(frame_skip, int) and 1 <= frame_skip <= 1000):
            raise ValueError(f"frame_skip: expected an integer in [1, 1000], got {frame_skip!r}")
        if not (isinstance(max_time, (int, float)) and 0.0 < max_time <= 3600.0):
            raise ValueError(f"max_time: expected seconds in (0, 3600], got {max_time!r}")
        if not (isinstance(torque_cost, (int, float)) and math.isfinite(torque_cost) and torque_cost >= 0):
            raise ValueError(f"torque_cost: expected a finite number >= 0, got {torque_cost!r}")
        self.push_force = _range("push_force", push_force, 0.0, 5000.0)
        self.push_direction_deg = _range("push_direction_deg", push_direction_deg, -360.0, 360.0)
        self.push_onset = _range("push_onset", push_onset, 0.0, 3600.0)
        self.push_duration = _range("push_duration", push_duration, 0.0, 3600.0)
        base = Scenario(scenario) if scenario is not None else Scenario()
        # Controller: the residual's base; with torques alone it only names the gait followed.
        self.base = base.replace(controller=controller, steps=100_000, push=[])
        self.action_mode = action
        Episode(self.base, "residual")  # a bad controller or gait raises here, naming it
        self.frame_skip = frame_skip
        self.max_time = float(max_time)
        self.torque_cost = float(torque_cost)
        self.render_mode = render_mode
        try:
            w, h = (int(v) for v in render_size)
        except (TypeError, ValueError):
            raise ValueError(f"render_size: expected (width, height) in pixels, got {render_size!r}") from None
        if not (16 <= w <= 8192 and 16 <= h <= 8192):
            raise ValueError(f"render_size: each side must be 16 to 8192 pixels, got {render_size!r}")
        self.render_size = (w, h)
        # Real time: one environment step is frame_skip ms.
        self.metadata = {**type(self).metadata, "render_fps": 1000.0 / frame_skip}
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(OBSERVATION_LEN,), dtype=np.float64)
        self.action_space = spaces.Box(-MOTOR_LIMITS, MOTOR_LIMITS, dtype=np.float64)
        self.episode: Episode | None = None
        self.scenario: Scenario | None = None

    def _draw_push(self) -> dict[str, float]:
        rng = self.np_random
        force = rng.uniform(*self.push_force)
        angle = math.radians(rng.uniform(*self.push_direction_deg))
        onset = rng.uniform(*self.push_onset)
        duration = rng.uniform(*self.push_duration)
        return {
            "force": force * math.cos(angle),
            "vertical": force * math.sin(angle),
            "start": onset,
            "end": onset + duration,
        }

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        push = (options or {}).get("push") or self._draw_push()
        # The input noise from the same generator (drawn after the push, so a seed's push
        # stays what it was).
        noise_seed = int(self.np_random.integers(0, 2**62))
        self.scenario = self.base.replace(push=[push], seed=noise_seed)
        drive = "residual" if self.action_mode == "residual" else "direct"
        self.episode = Episode(self.scenario, drive)
        return self.episode.observation(), self._info()

    def step(self, action):
        if self.episode is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (4,):
            raise ValueError(f"action: expected shape (4,), got {action.shape}")
        before = self.episode.hip_x
        self.episode.step(action, self.frame_skip)
        dt = self.frame_skip * 1e-3
        u = self.episode.torques
        reward = (self.episode.hip_x - before) - self.torque_cost * float(np.dot(u, u)) * dt
        # Every end of the run ends the episode: a fall terminates it; the scenario's own end
        # (its duration) and max_time truncate it.
        terminated = self.episode.outcome == "fell"
        truncated = not terminated and (self.episode.outcome == "walked" or self.episode.time >= self.max_time)
        return self.episode.observation(), float(reward), terminated, truncated, self._info()

    def _info(self) -> dict[str, Any]:
        e = self.episode
        assert e is not None
        if e.outcome == "fell":
            end = "fell"
        elif e.outcome == "walked":
            end = "scenario"
        elif e.time >= self.max_time:
            end = "max_time"
        else:
            end = None
        return {
            "time": e.time,
            "steps": e.steps,
            "hip_x": e.hip_x,
            "fall_reason": e.fall_reason,
            "end": end,
            "push": self.scenario.push[0] if self.scenario is not None else None,
        }

    def recording(self) -> Scenario:
        """The episode so far as a scenario (the push, and the actions as events) that
        ``walker simulate``, ``walker headless --gif`` and :func:`walker.render` replay."""
        if self.episode is None:
            raise RuntimeError("call reset() before recording()")
        return self.episode.recording()

    def render(self):
        """The walker now (``render_mode="rgb_array"``): a ``(height, width, 3)`` uint8 RGB
        frame of ``render_size``, drawn in this process (about a millisecond at 640x480; no
        ``walker`` command line needed). For the full window look (panels, plots), render
        the recording with ``walker headless --scenario rec.toml``."""
        if self.render_mode != "rgb_array" or self.episode is None:
            return None
        w, h = self.render_size
        return self.episode.render(w, h)
