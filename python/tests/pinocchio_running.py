"""RABBIT with a floating base in Pinocchio: the flight phase and the landing impact of
running (book 3.79-3.98), a second engine for ``physics/src/running/{flight,landing}.rs``.

The Pinocchio model
-------------------
The chain of ``pinocchio_rabbit.py`` (the same bodies, inertias, joint placements and the
same joint order), with its root joint, the revolute ``stance_foot`` at the world origin,
replaced by a planar floating joint ``JointModelPlanar`` at leg end 1 (the end of the leg
that took off, the pinned model's "stance foot"): three degrees of freedom, configuration
``(x, y, cos th, sin th)``, velocity ``(v_x, v_y, w_z)`` in the joint's own frame. Its angle
``th`` is the old ``qpos[0]``; the other four joints are the old ``qpos[1:]``. No frame of
ours is assumed for the base's linear velocity: it is solved from the centre of mass's
(``from_ours`` below). Gravity ``(0, -g, 0)``; no contact in the model: the landing is
``pinocchio.impulseDynamics`` with the 2-D translational Jacobian (world x and y) of a frame
``leg_end_2`` at the end of the swing tibia, restitution 0.

The state map
-------------
Our flight state is ``(q, dq, p_cm, p_cm')`` (``walker.Model.flight_acceleration``): the
pinned model's five angles and rates about leg end 1 and the world centre of mass. The
angles map as in the pinned model (``qpos = P q + c``, ``rabbit_chain.py``); the base's
position is the one that puts Pinocchio's own centre of mass (``centerOfMass``) at ``p_cm``,
and its linear velocity the one that gives Pinocchio's centre-of-mass velocity
(``jacobianCenterOfMass``) ``p_cm'``. Back, our rates are ``P^-1`` of Pinocchio's angular
rates (``w_z`` and the four joints) and our centre-of-mass velocity and acceleration are
Pinocchio's ``vcom``/``acom``. Only physical quantities cross between the models: link
angles and their rates, and the centre of mass.

Joint friction is a generalised force here as in ``pinocchio_rabbit.py``: ``tau = P^-T (B u
- F q')`` on the five angles, whose entry on the base angle is zero (the motors and the
friction are internal), so the base gets no force.
"""

from __future__ import annotations

import numpy as np
from pinocchio_rabbit import C_OFFSET, _along_x, _link_inertia
from rabbit_chain import B, P, P_INV
import pinocchio

LWA = pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED


def build_floating_model(params: dict) -> tuple[pinocchio.Model, int]:
    """RABBIT with a planar floating base at leg end 1, and the id of the frame at leg end 2."""
    t, f, s = params["torso"], params["femur"], params["tibia"]
    lt, lf = float(s["length"]), float(f["length"])
    model = pinocchio.Model()
    model.name = "rabbit-floating"
    model.gravity = pinocchio.Motion(
        np.array([0.0, -float(params["gravity"]), 0.0]), np.zeros(3)
    )

    def link(parent, joint_model, joint_name, body_name, placement, inertia):
        joint = model.addJoint(parent, joint_model, placement, joint_name)
        model.appendBodyToJoint(joint, inertia, pinocchio.SE3.Identity())
        joint_frame = model.addJointFrame(joint)
        model.addBodyFrame(body_name, joint, pinocchio.SE3.Identity(), joint_frame)
        return joint

    rz = pinocchio.JointModelRZ
    leg1_tibia = link(
        0, pinocchio.JointModelPlanar(), "leg_end_1", "stance_tibia", _along_x(0.0),
        _link_inertia(s, lt - s["com"]),
    )
    leg1_femur = link(
        leg1_tibia, rz(), "stance_knee", "stance_femur", _along_x(lt),
        _link_inertia(f, lf - f["com"]),
    )
    torso = link(leg1_femur, rz(), "stance_hip", "torso", _along_x(lf), _link_inertia(t, t["com"]))
    leg2_femur = link(torso, rz(), "swing_hip", "swing_femur", _along_x(0.0), _link_inertia(f, f["com"]))
    leg2_tibia = link(
        leg2_femur, rz(), "swing_knee", "swing_tibia", _along_x(lf), _link_inertia(s, s["com"])
    )
    parent_frame = model.getFrameId("swing_tibia")
    end = model.addFrame(
        pinocchio.Frame("leg_end_2", leg2_tibia, parent_frame, _along_x(lt), pinocchio.FrameType.OP_FRAME)
    )
    return model, end


class PinocchioFlight:
    """The floating RABBIT in Pinocchio, evaluated at our flight states."""

    def __init__(self, params: dict):
        self.params = params
        self.model, self.end_frame = build_floating_model(params)
        self.data = self.model.createData()
        if self.model.nq != 8 or self.model.nv != 7:
            raise ValueError(f"expected nq=8, nv=7, got {self.model.nq}, {self.model.nv}")
        self.mass = pinocchio.computeTotalMass(self.model)
        b_hip, b_knee = float(params["friction"]["hip"]), float(params["friction"]["knee"])
        self.friction_matrix = np.diag([b_hip, b_hip, b_knee, b_knee, 0.0])

    # --- the state map -------------------------------------------------------------------

    def configuration(self, q, com) -> np.ndarray:
        """Pinocchio's configuration with the angles ``q`` and the centre of mass at ``com``."""
        qpos = P @ np.asarray(q, dtype=float) + C_OFFSET
        th = qpos[0]
        x = np.concatenate([[0.0, 0.0, np.cos(th), np.sin(th)], qpos[1:]])
        c0 = pinocchio.centerOfMass(self.model, self.data, x)
        x[:2] = np.asarray(com, dtype=float) - c0[:2]
        return x

    def velocity(self, x, dq, com_velocity) -> np.ndarray:
        """Pinocchio's velocity at configuration ``x`` with our rates ``dq`` and the centre of
        mass moving at ``com_velocity``: the angular rates are ``P dq``, the base's linear
        velocity solves ``J_cm v = p_cm'``."""
        w = P @ np.asarray(dq, dtype=float)
        v = np.concatenate([[0.0, 0.0], w])
        jcm = pinocchio.jacobianCenterOfMass(self.model, self.data, x)[:2]
        v[:2] = np.linalg.solve(jcm[:, :2], np.asarray(com_velocity, dtype=float) - jcm[:, 2:] @ w)
        return v

    def from_ours(self, q, dq, com, com_velocity) -> tuple[np.ndarray, np.ndarray]:
        x = self.configuration(q, com)
        return x, self.velocity(x, dq, com_velocity)

    def rates(self, v) -> np.ndarray:
        """Our rates of Pinocchio's velocity: ``P^-1`` of its five angular rates."""
        return P_INV @ np.asarray(v, dtype=float)[2:]

    def angles(self, x) -> np.ndarray:
        """Our angles of Pinocchio's configuration (modulo 2 pi in the base angle)."""
        th = np.arctan2(x[3], x[2])
        return P_INV @ (np.concatenate([[th], x[4:]]) - C_OFFSET)

    def com(self, x, v=None, a=None):
        """Pinocchio's world centre of mass (and its velocity, acceleration), ``(2,)`` each."""
        if v is None:
            return pinocchio.centerOfMass(self.model, self.data, x)[:2].copy()
        if a is None:
            pinocchio.centerOfMass(self.model, self.data, x, v)
            return self.data.com[0][:2].copy(), self.data.vcom[0][:2].copy()
        pinocchio.centerOfMass(self.model, self.data, x, v, a)
        return (
            self.data.com[0][:2].copy(),
            self.data.vcom[0][:2].copy(),
            self.data.acom[0][:2].copy(),
        )

    # --- dynamics --------------------------------------------------------------------------

    def torques(self, dq, u) -> np.ndarray:
        """The joint torques of ``B u - F q'``: ``P^-T`` of it on the five angles, whose base
        entry is zero (checked), and no force on the base's translation."""
        generalized = B @ np.asarray(u, dtype=float) - self.friction_matrix @ np.asarray(dq, dtype=float)
        angular = P_INV.T @ generalized
        if abs(angular[0]) > 1e-12 * max(1.0, np.abs(angular).max()):
            raise AssertionError(f"the internal torques load the base angle: {angular}")
        return np.concatenate([[0.0, 0.0, 0.0], angular[1:]])

    def flight_acceleration(self, q, dq, com, com_velocity, u):
        """``(q'', p_cm'')`` by the articulated body algorithm (``aba``) of the floating model."""
        x, v = self.from_ours(q, dq, com, com_velocity)
        a = pinocchio.aba(self.model, self.data, x, v, self.torques(dq, u))
        _, _, acom = self.com(x, v, a)
        return self.rates(a), acom

    def centroidal_momentum(self, q, dq, com, com_velocity) -> tuple[float, np.ndarray]:
        """``(sigma_cm, m p_cm')``: ``computeCentroidalMomentum`` (about the centre of mass)."""
        x, v = self.from_ours(q, dq, com, com_velocity)
        return self.momentum(x, v)

    def momentum(self, x, v) -> tuple[float, np.ndarray]:
        h = pinocchio.computeCentroidalMomentum(self.model, self.data, x, v)
        return float(h.angular[2]), np.array(h.linear[:2])

    def leg_end_2(self, x) -> np.ndarray:
        """World position of leg end 2, ``(2,)``."""
        pinocchio.framesForwardKinematics(self.model, self.data, x)
        return self.data.oMf[self.end_frame].translation[:2].copy()

    def point_velocity(self, frame: str, x, v, along: float = 0.0) -> np.ndarray:
        """World velocity of the point ``along`` metres down the local x axis of ``frame``."""
        fid = self.model.getFrameId(frame)
        pinocchio.forwardKinematics(self.model, self.data, x, v)
        pinocchio.updateFramePlacements(self.model, self.data)
        vel = pinocchio.getFrameVelocity(self.model, self.data, fid, LWA)
        rot = self.data.oMf[fid].rotation
        r = rot @ np.array([along, 0.0, 0.0])
        return (vel.linear + np.cross(vel.angular, r))[:2].copy()

    def contact_jacobian(self, x) -> np.ndarray:
        """``(2, 7)``: world x and y velocity of leg end 2 per unit of Pinocchio's velocity."""
        pinocchio.computeJointJacobians(self.model, self.data, x)
        pinocchio.updateFramePlacements(self.model, self.data)
        return pinocchio.getFrameJacobian(self.model, self.data, self.end_frame, LWA)[:2].copy()

    def landing(self, q, dq, com, com_velocity) -> dict:
        """``impulseDynamics`` at leg end 2 (restitution 0, no damping): our post-impact rates
        (pre-impact labels), the post-impact centre-of-mass velocity, the impulse on leg end 2
        (world x, y), the landing point, and Pinocchio's own states before and after."""
        x, v = self.from_ours(q, dq, com, com_velocity)
        j = self.contact_jacobian(x)
        after = np.array(pinocchio.impulseDynamics(self.model, self.data, x, v, j, 0.0, 0.0))
        impulse = np.array(self.data.impulse_c, dtype=float)
        _, vcom = self.com(x, after)
        return {
            "dq": self.rates(after),
            "com_velocity": vcom,
            "impulse": impulse,
            "point": self.leg_end_2(x),
            "x": x,
            "v_before": v,
            "v_after": after,
            "jacobian": j,
        }
