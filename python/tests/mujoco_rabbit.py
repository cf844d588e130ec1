"""An independent MuJoCo model of RABBIT, for comparing against the exact Lagrangian plant.

Nothing here shares code with the Rust plant (``physics/src/dynamics.rs``): the model is
written as MJCF from the same parameter set (``assets/params/rabbit.toml``, thesis
Table 2.1) and MuJoCo computes the dynamics by its own recursive algorithms (composite
rigid body for the inertia matrix, recursive Newton-Euler for the bias). Only numpy and
mujoco are imported.

The MuJoCo model
----------------
Planar motion in MuJoCo's x-z plane: our ``(x, y)`` (x forward, y up; the coordinates of `physics/src/kinematics.rs`, thesis Fig. 2.1)
is MuJoCo's ``(x, z)``. Every hinge axis is ``0 -1 0`` (along y, pointing to -y), so a
positive MuJoCo joint angle turns a link counter-clockwise in the (x, z) plane, the same
sense as our absolute angles. The tree is rooted at the stance foot (a hinge at the world
origin: the pinned stance model of thesis (2.8)-(2.14)) and runs

    world -> stance tibia (hinge ``stance_foot``) -> stance femur (hinge ``stance_knee``)
          -> torso (hinge ``stance_hip``) -> swing femur (hinge ``swing_hip``)
          -> swing tibia (hinge ``swing_knee``),

the swing femur being a child of the torso located at the hip. At ``qpos = 0`` the
walker stands straight up: stance tibia and femur vertical above the foot, torso
vertical above the hip, swing leg hanging straight down from the hip to the ground. Every
body carries an explicit ``<inertial>`` (``inertiafromgeom="false"``): the mass and
centre of mass of its link and ``diaginertia="I I I"`` with ``I`` the planar inertia
about the link's centre of mass (thesis eq. 2.4). Only the y entry enters planar motion;
the other two are set equal to it, which satisfies MuJoCo's triangle inequality. The
capsule geoms are visual only (no mass, no contact; contacts are disabled anyway).
Joint damping is the viscous joint friction (hip on both hips, knee on both knees,
0 on the root hinge), no armature, no springs, no limits.

The coordinate map
------------------
Our ``q = (q1..q5)`` (thesis eq. 2.6; ``physics/src/kinematics.rs``): hip angles of the
stance/swing femur relative to the torso, knee angles of the stance/swing tibia relative
to the femur, absolute torso angle from the upward vertical, with absolute link angles
(counter-clockwise from +x) ``th = A q + pi/2``::

    th5 = pi/2 + q5,  th1 = th5 + q1,  th2 = th5 + q2,  th3 = th1 + q3,  th4 = th2 + q4.

Each MuJoCo body's orientation (counter-clockwise in x-z) is the sum of the hinge angles
from the root, and a link drawn along its local +z (stance tibia, stance femur, torso) or
-z (swing femur, swing tibia) points at that orientation plus or minus pi/2. Matching the
directions foot->knee (``th3 + pi``), knee->hip (``th1 + pi``), hip->torso top
(``th5``), hip->knee (``th2``) and knee->foot (``th4``) gives, modulo 2 pi,

    qpos[0] stance_foot =  q1 + q3 + q5 - pi   (absolute angle of the stance tibia)
    qpos[1] stance_knee = -q3
    qpos[2] stance_hip  = -q1 + pi
    qpos[3] swing_hip   =  q2 - pi
    qpos[4] swing_knee  =  q4

i.e. ``qpos = P q + c`` with the constant matrix ``P`` and offset ``c`` (``P`` and
``C_OFFSET`` below). The stance knee and hip change sign because MuJoCo's chain runs
through them from the foot upward (tibia -> femur -> torso) while our angles are measured
the other way (torso -> femur -> tibia). Because the map is linear with constant ``P``,
``qvel = P q'`` and ``qacc = P q''``, and the equations of motion transform as

    D(q)            = P^T M_mj P              (thesis 2.9; ``mj_fullM``)
    C(q, q') q' + G = P^T qfrc_bias           (thesis 2.10, 2.11)
    F q'            = -P^T qfrc_passive       (joint damping: each actuated joint rate
                                               is plus or minus one MuJoCo joint rate)
    qfrc_applied    = P^-T B u, B = [I4; 0]   (thesis 2.12; same power as u . q'_{1..4})
    q''             = P^-1 qacc               (after ``mj_forward``)

so ``forward_dynamics`` is thesis (2.13)-(2.14) with friction:
``q'' = D^-1 (B u - C q' - G - F q')``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from rabbit_chain import B, P, P_INV, Mapping

#: The constant offset ``c`` of ``qpos = P q + c``.
C_OFFSET = np.array([-math.pi, 0.0, math.pi, -math.pi, 0.0])
MAPPING = Mapping(C_OFFSET)
#: MuJoCo joint positions and velocities of ours, and ours of its positions.
to_qpos, to_qvel, from_qpos = MAPPING.qpos, MAPPING.qvel, MAPPING.q


def _num(x: float) -> str:
    """A float for MJCF, at full double precision (``repr`` round-trips)."""
    return repr(float(x))


def mjcf(params: dict) -> str:
    """MJCF of the pinned RABBIT model (stance foot hinged at the origin).

    ``params`` has the structure of ``assets/params/rabbit.toml``: ``torso``, ``femur``,
    ``tibia`` each with ``mass``, ``length``, ``inertia`` (about the link's centre of
    mass) and ``com`` (distance of the centre of mass from the hip for torso and femur,
    from the knee for the tibia); ``friction`` with ``hip`` and ``knee`` (viscous,
    N m s, on the relative joint rates); ``gravity`` (m/s^2).
    """
    t, f, s = params["torso"], params["femur"], params["tibia"]
    b_hip, b_knee = params["friction"]["hip"], params["friction"]["knee"]
    lt, lf, l_torso = s["length"], f["length"], t["length"]

    def inertial(link: dict, z: float) -> str:
        i = _num(link["inertia"])
        return (
            f'<inertial pos="0 0 {_num(z)}" mass="{_num(link["mass"])}" '
            f'diaginertia="{i} {i} {i}"/>'
        )

    def capsule(z: float) -> str:
        return f'<geom type="capsule" fromto="0 0 0 0 0 {_num(z)}"/>'

    return f"""<mujoco model="rabbit">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 0 {_num(-params["gravity"])}" timestep="0.001">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 -1 0" armature="0" stiffness="0" frictionloss="0"/>
    <geom size="0.02" contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <!-- links along local +z from the stance foot up to the torso top -->
    <body name="stance_tibia" pos="0 0 0">
      <joint name="stance_foot" damping="0"/>
      {inertial(s, lt - s["com"])}
      {capsule(lt)}
      <body name="stance_femur" pos="0 0 {_num(lt)}">
        <joint name="stance_knee" damping="{_num(b_knee)}"/>
        {inertial(f, lf - f["com"])}
        {capsule(lf)}
        <body name="torso" pos="0 0 {_num(lf)}">
          <joint name="stance_hip" damping="{_num(b_hip)}"/>
          {inertial(t, t["com"])}
          {capsule(l_torso)}
          <!-- the swing leg hangs along local -z from the hip -->
          <body name="swing_femur" pos="0 0 0">
            <joint name="swing_hip" damping="{_num(b_hip)}"/>
            {inertial(f, -f["com"])}
            {capsule(-lf)}
            <body name="swing_tibia" pos="0 0 {_num(-lf)}">
              <joint name="swing_knee" damping="{_num(b_knee)}"/>
              {inertial(s, -s["com"])}
              {capsule(-lt)}
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


class MujocoRabbit:
    """The pinned RABBIT in MuJoCo, evaluated in our coordinates ``q`` (thesis eq. 2.6)."""

    def __init__(self, params: dict):
        self.params = params
        self.model = mujoco.MjModel.from_xml_string(mjcf(params))
        self.data = mujoco.MjData(self.model)
        if self.model.nq != 5 or self.model.nv != 5:
            raise ValueError(f"expected 5 hinges, got nq={self.model.nq}, nv={self.model.nv}")

    def _forward(self, q, dq=None, qfrc_applied=None) -> None:
        """Sets the MuJoCo state from ours and runs ``mj_forward``."""
        d = self.data
        d.qpos[:] = to_qpos(q)
        d.qvel[:] = 0.0 if dq is None else to_qvel(dq)
        d.qfrc_applied[:] = 0.0 if qfrc_applied is None else qfrc_applied
        d.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, d)

    def _full_inertia(self) -> np.ndarray:
        """MuJoCo's dense joint-space inertia matrix ``M_mj`` at the current state."""
        m = np.zeros((self.model.nv, self.model.nv))
        try:  # MuJoCo 4.x: mj_fullM(m, d, dst)
            mujoco.mj_fullM(self.model, self.data, m)
        except TypeError:  # MuJoCo 3.x: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(self.model, m, self.data.qM)
        return m

    def mass_matrix(self, q) -> np.ndarray:
        """``D(q) = P^T M_mj P`` (5x5), thesis (2.9)."""
        self._forward(q)
        return P.T @ self._full_inertia() @ P

    def bias(self, q, dq) -> np.ndarray:
        """``C(q, q') q' + G(q) = P^T qfrc_bias`` (5,), thesis (2.10)-(2.11); no friction."""
        self._forward(q, dq)
        return P.T @ self.data.qfrc_bias

    def friction(self, q, dq) -> np.ndarray:
        """``F q' = -P^T qfrc_passive`` (5,): the viscous joint friction as MuJoCo damps it."""
        self._forward(q, dq)
        return -(P.T @ self.data.qfrc_passive)

    def forward_dynamics(self, q, dq, u) -> np.ndarray:
        """``q''`` (5,) under motor torques ``u`` (4,) on q1..q4, friction acting.

        ``q'' = D^-1 (B u - C q' - G - F q')`` (thesis 2.13-2.14): MuJoCo gets
        ``qfrc_applied = P^-T B u`` and its damping supplies ``-F q'`` through
        ``qfrc_passive``; the result is ``P^-1 qacc``.
        """
        tau = B @ np.asarray(u, dtype=float)
        self._forward(q, dq, qfrc_applied=P_INV.T @ tau)
        return P_INV @ self.data.qacc
