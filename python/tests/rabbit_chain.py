"""The joint chain both engine models of RABBIT share (`mujoco_rabbit.py`,
`pinocchio_rabbit.py`): rooted at the stance foot, stance tibia -> knee -> stance femur ->
hip -> torso, and swing femur -> swing knee -> swing tibia from the hip. Their joint angles are
``qpos = P q + c`` of our coordinates (thesis Fig. 2.1, `physics/src/kinematics.rs`), with the
same ``P`` and an offset ``c`` that depends on how each engine draws a link at zero angle."""

import numpy as np

#: ``qpos = P q + c`` (module docstring). Rows: the engine's joints in order
#: (stance_foot, stance_knee, stance_hip, swing_hip, swing_knee); columns: q1..q5.
P = np.array(
    [
        [1.0, 0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, -1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
    ]
)
#: ``P^-1`` (rates and accelerations: ``q' = P^-1 qvel``).
P_INV = np.array(
    [
        [0.0, 0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0, 0.0, 0.0],
    ]
)
#: Input matrix of thesis (2.12): motor torques act on q1..q4, the torso angle q5 is
#: unactuated.
B = np.vstack([np.eye(4), np.zeros((1, 4))])


class Mapping:
    """``qpos = P q + c`` for one engine's offset ``c``."""

    def __init__(self, offset):
        self.offset = np.asarray(offset, dtype=float)

    def qpos(self, q) -> np.ndarray:
        """The engine's joint positions of our configuration ``q``: ``P q + c``."""
        return P @ np.asarray(q, dtype=float) + self.offset

    def qvel(self, dq) -> np.ndarray:
        """The engine's joint velocities of our rates ``q'``: ``P q'``."""
        return P @ np.asarray(dq, dtype=float)

    def q(self, qpos) -> np.ndarray:
        """Our configuration of the engine's joint positions: ``P^-1 (qpos - c)``."""
        return P_INV @ (np.asarray(qpos, dtype=float) - self.offset)
