"""An independent Pinocchio model of RABBIT, a second engine to compare the exact
Lagrangian plant against (the first is ``mujoco_rabbit.py``).

Nothing here shares code with the Rust plant (``physics/src/dynamics.rs``) or with the
MuJoCo model: a ``pinocchio.Model`` is built joint by joint from the same parameter set
(``assets/params/rabbit.toml``, thesis Table 2.1), no URDF or other file involved, and
Pinocchio computes the dynamics by its own recursive algorithms (composite rigid body
``crba`` for the inertia matrix, recursive Newton-Euler ``nonLinearEffects`` for the bias,
articulated body ``aba`` for the accelerations). Only numpy, pinocchio and the standard
library are imported.

The Pinocchio model
-------------------
Planar motion in Pinocchio's x-y plane, which is ours as it is (x forward, y up); gravity
is ``(0, -g, 0)``. Every joint is a revolute about the body z axis (``JointModelRZ``), so
a positive joint angle turns a link counter-clockwise in the (x, y) plane, the same sense
as our absolute angles. The tree is rooted at the stance foot (a revolute joint at the
world origin: the pinned stance model of thesis (2.8)-(2.14)) and runs

    universe -> stance tibia (joint ``stance_foot``) -> stance femur (``stance_knee``)
             -> torso (``stance_hip``) -> swing femur (``swing_hip``)
             -> swing tibia (``swing_knee``),

the swing femur being a child of the torso at the hip. Every link lies along the local
+x axis of its body frame, starting at its own joint: the stance tibia from the foot to
the knee, the stance femur from the knee to the hip, the torso from the hip to its top,
the swing femur from the hip to the swing knee, the swing tibia from the swing knee to the
swing foot. So the joint placements are pure translations, ``(l, 0, 0)`` along the parent
link (the stance knee at ``l_tibia``, the stance hip at ``l_femur``, the swing hip at the
torso's origin, the swing knee at ``l_femur``), with no rotation, and at ``qpos = 0`` the
whole walker is stretched out along +x. Each body carries a ``pinocchio.Inertia`` with the
mass of its link, the centre of mass on the local x axis (``l_tibia - com`` from the foot
for the stance tibia and ``l_femur - com`` from the knee for the stance femur, because
``com`` is measured from the knee resp. the hip; ``com`` for the other three) and the
rotational inertia ``diag(I, I, I)`` about the centre of mass, ``I`` the planar inertia of
thesis eq. 2.4. Only the z entry enters planar motion (all joint axes are z and no centre
of mass leaves the plane); the other two equal it, which is positive definite and
satisfies the triangle inequalities of a physical inertia. No armature, no joint limits,
no joint friction in the model: the viscous friction is applied as a generalised force.

The coordinate map
------------------
Our ``q = (q1..q5)`` (thesis eq. 2.6; ``physics/src/kinematics.rs``): hip angles of the
stance/swing femur relative to the torso, knee angles of the stance/swing tibia relative
to the femur, absolute torso angle from the upward vertical, with absolute link angles
(counter-clockwise from +x) ``th = A q + pi/2``::

    th5 = pi/2 + q5,  th1 = th5 + q1,  th2 = th5 + q2,  th3 = th1 + q3,  th4 = th2 + q4,

``th1``/``th2`` pointing from the hip to the knee, ``th3``/``th4`` from the knee to the
foot and ``th5`` from the hip to the torso top. A Pinocchio body's orientation is the sum
of the joint angles from the root, and its link points along that orientation. Matching
the directions foot->knee (``th3 + pi``), knee->hip (``th1 + pi``), hip->torso top
(``th5``), hip->swing knee (``th2``) and swing knee->swing foot (``th4``) gives, modulo
2 pi,

    qpos[0] stance_foot =  q1 + q3 + q5 - pi/2   (th3 + pi: stance tibia, foot to knee)
    qpos[1] stance_knee = -q3                     (th1 - th3)
    qpos[2] stance_hip  = -q1 + pi                (th5 - th1 - pi)
    qpos[3] swing_hip   =  q2                     (th2 - th5)
    qpos[4] swing_knee  =  q4                     (th4 - th2)

i.e. ``qpos = P q + c`` with ``P`` the same constant matrix as in ``mujoco_rabbit.py``
(the same tree, the same joint order) and the offset ``c = (-pi/2, 0, pi, 0, 0)`` of this
chain's link axes (``C_OFFSET``). The stance knee and hip change sign because the chain
runs through them from the foot upward while our angles are measured from the torso down.
With ``P`` constant, ``v = P q'`` and ``a = P q''``, the kinetic energy is
``1/2 q'^T P^T M P q'``, and the equations of motion ``M a + nle = tau`` transform as

    D(q)            = P^T M P            (thesis 2.9; ``crba``, upper triangle mirrored)
    C(q, q') q' + G = P^T nle(qpos, v)   (thesis 2.10, 2.11; ``nonLinearEffects``)
    tau             = P^-T (B u - F q')  (our generalised force, same power:
                                          tau . v = (B u - F q') . q')
    q''             = P^-1 aba(qpos, v, tau),

with ``B = [I4; 0]`` (thesis 2.12) and ``F = diag(b_hip, b_hip, b_knee, b_knee, 0)`` the
viscous joint friction on the relative joint rates. So ``forward_dynamics`` is thesis
(2.13)-(2.14) with friction: ``q'' = D^-1 (B u - C q' - G - F q')``.
"""

from __future__ import annotations

import math

import numpy as np
from rabbit_chain import B, P, P_INV, Mapping
import pinocchio

#: The constant offset ``c`` of ``qpos = P q + c``.
C_OFFSET = np.array([-math.pi / 2, 0.0, math.pi, 0.0, 0.0])
MAPPING = Mapping(C_OFFSET)
#: Pinocchio joint positions and velocities of ours, and ours of its positions.
to_qpos, to_v, from_qpos = MAPPING.qpos, MAPPING.qvel, MAPPING.q


def _along_x(x: float) -> pinocchio.SE3:
    """A pure translation by ``x`` along the local x axis."""
    return pinocchio.SE3(np.eye(3), np.array([float(x), 0.0, 0.0]))


def _link_inertia(link: dict, com_x: float) -> pinocchio.Inertia:
    """Mass, centre of mass ``(com_x, 0, 0)`` and ``diag(I, I, I)`` about it."""
    i = float(link["inertia"])
    return pinocchio.Inertia(
        float(link["mass"]), np.array([float(com_x), 0.0, 0.0]), np.diag([i, i, i])
    )


def build_model(params: dict) -> pinocchio.Model:
    """The pinned RABBIT as a ``pinocchio.Model`` (stance foot jointed at the origin).

    ``params`` has the structure of ``assets/params/rabbit.toml``: ``torso``, ``femur``,
    ``tibia`` each with ``mass``, ``length``, ``inertia`` (about the link's centre of
    mass) and ``com`` (distance of the centre of mass from the hip for torso and femur,
    from the knee for the tibia); ``friction`` with ``hip`` and ``knee`` (viscous,
    N m s, on the relative joint rates; not part of the model, see
    :meth:`PinocchioRabbit.forward_dynamics`); ``gravity`` (m/s^2).
    """
    t, f, s = params["torso"], params["femur"], params["tibia"]
    lt, lf = float(s["length"]), float(f["length"])
    model = pinocchio.Model()
    model.name = "rabbit"
    model.gravity = pinocchio.Motion(
        np.array([0.0, -float(params["gravity"]), 0.0]), np.zeros(3)
    )

    def link(parent: int, joint_name: str, body_name: str, placement, inertia) -> int:
        joint = model.addJoint(parent, pinocchio.JointModelRZ(), placement, joint_name)
        model.appendBodyToJoint(joint, inertia, pinocchio.SE3.Identity())
        joint_frame = model.addJointFrame(joint)
        model.addBodyFrame(body_name, joint, pinocchio.SE3.Identity(), joint_frame)
        return joint

    # From the stance foot up to the torso: each link along +x from its own joint.
    stance_tibia = link(
        0, "stance_foot", "stance_tibia", _along_x(0.0), _link_inertia(s, lt - s["com"])
    )
    stance_femur = link(
        stance_tibia, "stance_knee", "stance_femur", _along_x(lt), _link_inertia(f, lf - f["com"])
    )
    torso = link(stance_femur, "stance_hip", "torso", _along_x(lf), _link_inertia(t, t["com"]))
    # The swing leg from the hip (the torso's origin) out to the swing foot.
    swing_femur = link(
        torso, "swing_hip", "swing_femur", _along_x(0.0), _link_inertia(f, f["com"])
    )
    link(swing_femur, "swing_knee", "swing_tibia", _along_x(lf), _link_inertia(s, s["com"]))
    return model


class PinocchioRabbit:
    """The pinned RABBIT in Pinocchio, evaluated in our coordinates ``q`` (thesis eq. 2.6)."""

    def __init__(self, params: dict):
        self.params = params
        self.model = build_model(params)
        self.data = self.model.createData()
        if self.model.nq != 5 or self.model.nv != 5:
            raise ValueError(
                f"expected 5 revolute joints, got nq={self.model.nq}, nv={self.model.nv}"
            )
        b_hip, b_knee = float(params["friction"]["hip"]), float(params["friction"]["knee"])
        #: ``F``: viscous friction on q1', q2' (hips) and q3', q4' (knees); none on q5'.
        self.friction_matrix = np.diag([b_hip, b_hip, b_knee, b_knee, 0.0])

    def mass_matrix(self, q) -> np.ndarray:
        """``D(q) = P^T M P`` (5x5), thesis (2.9).

        Pinocchio's ``crba`` fills only the upper triangle of ``data.M`` (its lower
        triangle holds stale values); the Python binding of 4.1 returns a mirrored copy,
        and the upper triangle is mirrored here again so as not to depend on that."""
        m = np.array(pinocchio.crba(self.model, self.data, to_qpos(q)), dtype=float)
        m = np.triu(m) + np.triu(m, 1).T
        return P.T @ m @ P

    def bias(self, q, dq) -> np.ndarray:
        """``C(q, q') q' + G(q) = P^T nle`` (5,), thesis (2.10)-(2.11); no friction.

        ``nonLinearEffects`` is recursive Newton-Euler at zero acceleration."""
        nle = pinocchio.nonLinearEffects(self.model, self.data, to_qpos(q), to_v(dq))
        return P.T @ np.asarray(nle, dtype=float)

    def friction(self, q, dq) -> np.ndarray:
        """``F q'`` (5,): the viscous joint friction on the relative joint rates."""
        return self.friction_matrix @ np.asarray(dq, dtype=float)

    def forward_dynamics(self, q, dq, u) -> np.ndarray:
        """``q''`` (5,) under motor torques ``u`` (4,) on q1..q4, friction acting.

        ``q'' = D^-1 (B u - C q' - G - F q')`` (thesis 2.13-2.14): Pinocchio's ``aba``
        gets ``tau = P^-T (B u - F q')`` and the result is ``P^-1 a``.
        """
        generalized = B @ np.asarray(u, dtype=float) - self.friction(q, dq)
        a = pinocchio.aba(self.model, self.data, to_qpos(q), to_v(dq), P_INV.T @ generalized)
        return P_INV @ np.asarray(a, dtype=float)
