"""Independent MuJoCo and Pinocchio models of any robot file (``assets/robots/*.toml``,
``docs/robots.md``), pinned at one of its contacts, for comparing against
``walker.RobotTree``.

Nothing here shares code with the Rust model (``physics/src/robot/tree.rs``): the robot file
is read with ``tomllib`` and each engine computes the dynamics by its own recursive
algorithms. The engines' trees are rooted at the pinned contact's link (a hinge at the world
origin, at the contact), and run from there through the robot's joints to every link,
whichever way the robot file's parent and child go.

Frames and angles
-----------------
Every engine body's frame is at its hinge, and turned by the absolute angle of its link
(counter-clockwise from +x, along the link from its proximal joint to its far end): the
root hinge's angle is the pinned link's absolute angle, every other hinge's the difference of
its link's and its engine parent's. A point ``[along, across]`` of a link (``across`` to the
left of its axis) is at ``(along, across) - origin`` in its body's frame, ``origin`` being
where the body's hinge is on the link: the contact for the root, for a link reached from its
parent the link's proximal joint ``(0, 0)``, for a link reached from its child the joint's
``(at, 0)``. Planar motion is MuJoCo's x-z plane (hinges about ``0 -1 0``, so that a positive
angle turns x toward z) and Pinocchio's x-y plane (``JointModelRZ``).

The coordinate map
------------------
Our coordinates are the joints' angles (child's absolute angle less the parent's), the legs'
pairs first (the pinned contact's leg, then the other), then the other joints, and last the
root link's angle from the upward vertical; the absolute angles are ``th = A q + pi/2``. The
engines' hinge angles are then ``qpos = P q + c`` with ``P`` rows ``A[pinned link]`` for the
root hinge and ``A[link] - A[engine parent]`` for the others, ``c = pi/2`` on the root hinge.
With ``P`` constant, ``D = P^T M P``, ``C q' + G = P^T bias``, ``G = P^T gravity`` and a
point's Jacobian is the engine's ``J P``.
"""

from __future__ import annotations

import math
import tomllib

import mujoco
import numpy as np
import pinocchio


class RobotFile:
    """A robot file, its coordinates and its engine tree pinned at ``pinned``."""

    def __init__(self, path, pinned: str):
        with open(path, "rb") as f:
            self.robot = tomllib.load(f)
        r = self.robot
        self.links = {l["name"]: l for l in r["link"]}
        self.link_names = [l["name"] for l in r["link"]]
        self.contacts = {c["name"]: c for c in r["contact"]}
        self.pinned = self.contacts[pinned]
        # Our coordinates: the pairs (the pinned contact's leg first), the other joints.
        second = any(p[1] == pinned for p in r["legs"]["contacts"])
        order = []
        for a, b in r["legs"]["joints"]:
            order += [b, a] if second else [a, b]
        order += [j["name"] for j in r["joint"] if j["name"] not in order]
        self.joints = {j["name"]: j for j in r["joint"]}
        children = {j["child"] for j in r["joint"]}
        (self.root,) = [n for n in self.link_names if n not in children]
        self.coordinates = order + [f"{self.root}-angle"]
        n, col = len(self.coordinates), {name: i for i, name in enumerate(order)}
        # A: a link's absolute angle is the root's plus the joints on its way from the root.
        hangs = {j["child"]: j for j in r["joint"]}
        self.angle_map = {}
        for name in self.link_names:
            row, at = np.zeros(n), name
            row[-1] = 1.0
            while at in hangs:
                row[col[hangs[at]["name"]]] = 1.0
                at = hangs[at]["parent"]
            self.angle_map[name] = row
        # The engine tree: breadth first from the pinned link.
        start = self.pinned["link"]
        self.tree = [(start, None, None)]
        self.origin = {start: tuple(self.pinned["at"])}
        seen, queue = {start}, [start]
        while queue:
            here = queue.pop(0)
            for j in r["joint"]:
                if here not in (j["parent"], j["child"]):
                    continue
                there = j["child"] if j["parent"] == here else j["parent"]
                if there in seen:
                    continue
                seen.add(there)
                self.origin[there] = (0.0, 0.0) if j["parent"] == here else (j["at"], 0.0)
                self.tree.append((there, here, j))
                queue.append(there)
        self.P = np.array(
            [
                self.angle_map[link] - (self.angle_map[parent] if parent else 0.0)
                for link, parent, _ in self.tree
            ]
        )
        self.c = np.array([math.pi / 2 if parent is None else 0.0 for _, parent, _ in self.tree])

    def joint_on(self, joint: dict, link: str) -> tuple[float, float]:
        """Where ``joint`` is on ``link``, ``(along, across)``."""
        return (joint["at"], 0.0) if joint["parent"] == link else (0.0, 0.0)

    def local(self, link: str, along: float, across: float) -> tuple[float, float]:
        """A point of ``link`` in its body's frame."""
        ox, oy = self.origin[link]
        return along - ox, across - oy

    def qpos(self, q) -> np.ndarray:
        return self.P @ np.asarray(q, dtype=float) + self.c


MUJOCO_LEAST_MASS = 1e-12


def _num(x: float) -> str:
    return repr(float(x))


class MujocoRobot:
    """The pinned robot in MuJoCo, evaluated in our coordinates."""

    def __init__(self, path, pinned: str):
        self.file = f = RobotFile(path, pinned)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf())
        self.data = mujoco.MjData(self.model)
        assert self.model.nv == len(f.coordinates)

    def mjcf(self) -> str:
        f = self.file
        bodies = {}
        for link, parent, joint in f.tree:
            l = f.links[link]
            if parent is None:
                pos = (0.0, 0.0)
            else:
                pos = f.local(parent, *f.joint_on(joint, parent))
            cx, cz = f.local(link, l["com"], 0.0)
            i = _num(l["inertia"])
            # MuJoCo refuses a moving body lighter than mjMINVAL (1e-15 kg): a massless link
            # (rabbit-feet's feet) weighs 1e-12 kg here, which changes D by less than 1e-12.
            mass = _num(max(l["mass"], MUJOCO_LEAST_MASS))
            sites = "".join(
                f'<site name="{c["name"]}" pos="{_num(f.local(link, *c["at"])[0])} 0 '
                f'{_num(f.local(link, *c["at"])[1])}"/>'
                for c in f.contacts.values()
                if c["link"] == link
            )
            bodies[link] = (
                parent,
                f'<body name="{link}" pos="{_num(pos[0])} 0 {_num(pos[1])}">'
                f'<joint name="to-{link}" type="hinge" axis="0 -1 0"/>'
                f'<inertial pos="{_num(cx)} 0 {_num(cz)}" mass="{mass}" '
                f'diaginertia="{i} {i} {i}"/>{sites}',
            )

        def body(link: str) -> str:
            kids = "".join(body(k) for k, (p, _) in bodies.items() if p == link)
            return bodies[link][1] + kids + "</body>"

        g = _num(-f.robot["gravity"])
        return (
            '<mujoco><compiler angle="radian" inertiafromgeom="false"/>'
            f'<option gravity="0 0 {g}"><flag contact="disable"/></option>'
            f"<worldbody>{body(f.tree[0][0])}</worldbody></mujoco>"
        )

    def _forward(self, q, dq=None):
        d = self.data
        d.qpos[:] = self.file.qpos(q)
        d.qvel[:] = 0.0 if dq is None else self.file.P @ np.asarray(dq, dtype=float)
        mujoco.mj_forward(self.model, d)

    def mass_matrix(self, q) -> np.ndarray:
        self._forward(q)
        m = np.zeros((self.model.nv, self.model.nv))
        try:
            mujoco.mj_fullM(self.model, self.data, m)
        except TypeError:
            mujoco.mj_fullM(self.model, m, self.data.qM)
        return self.file.P.T @ m @ self.file.P

    def bias(self, q, dq) -> np.ndarray:
        """``C q' + G``."""
        self._forward(q, dq)
        return self.file.P.T @ self.data.qfrc_bias

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """``q''`` for the generalised forces ``tau`` of our coordinates (``B u``): MuJoCo's
        ``qacc`` with ``qfrc_applied = P^-T tau``, back in our coordinates (``P^-1 qacc``)."""
        self.data.qfrc_applied[:] = np.linalg.solve(self.file.P.T, np.asarray(tau, dtype=float))
        self._forward(q, dq)
        qacc = np.array(self.data.qacc)
        self.data.qfrc_applied[:] = 0.0
        return np.linalg.solve(self.file.P, qacc)

    def contact(self, name: str, q) -> np.ndarray:
        self._forward(q)
        p = self.data.site(name).xpos
        return np.array([p[0], p[2]])

    def contact_jacobian(self, name: str, q) -> np.ndarray:
        self._forward(q)
        jacp = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, jacp, None, self.data.site(name).id)
        return jacp[[0, 2]] @ self.file.P


class PinocchioRobot:
    """The pinned robot in Pinocchio, evaluated in our coordinates."""

    def __init__(self, path, pinned: str):
        self.file = f = RobotFile(path, pinned)
        m = pinocchio.Model()
        m.gravity = pinocchio.Motion(np.array([0.0, -float(f.robot["gravity"]), 0.0]), np.zeros(3))
        ids, self.frames = {}, {}
        for link, parent, joint in f.tree:
            pos = (0.0, 0.0) if parent is None else f.local(parent, *f.joint_on(joint, parent))
            placement = pinocchio.SE3(np.eye(3), np.array([pos[0], pos[1], 0.0]))
            jid = m.addJoint(
                0 if parent is None else ids[parent], pinocchio.JointModelRZ(), placement, f"to-{link}"
            )
            l = f.links[link]
            cx, cy = f.local(link, l["com"], 0.0)
            i = float(l["inertia"])
            m.appendBodyToJoint(
                jid,
                pinocchio.Inertia(float(l["mass"]), np.array([cx, cy, 0.0]), np.diag([i, i, i])),
                pinocchio.SE3.Identity(),
            )
            ids[link] = jid
            for c in f.contacts.values():
                if c["link"] == link:
                    x, y = f.local(link, *c["at"])
                    frame = pinocchio.Frame(
                        c["name"], jid, pinocchio.SE3(np.eye(3), np.array([x, y, 0.0])),
                        pinocchio.FrameType.OP_FRAME,
                    )
                    self.frames[c["name"]] = m.addFrame(frame)
        self.model, self.data = m, m.createData()
        assert m.nv == len(f.coordinates)

    def mass_matrix(self, q) -> np.ndarray:
        mm = np.array(pinocchio.crba(self.model, self.data, self.file.qpos(q)), dtype=float)
        mm = np.triu(mm) + np.triu(mm, 1).T
        return self.file.P.T @ mm @ self.file.P

    def bias(self, q, dq) -> np.ndarray:
        v = self.file.P @ np.asarray(dq, dtype=float)
        nle = pinocchio.nonLinearEffects(self.model, self.data, self.file.qpos(q), v)
        return self.file.P.T @ np.asarray(nle, dtype=float)

    def gravity(self, q) -> np.ndarray:
        g = pinocchio.computeGeneralizedGravity(self.model, self.data, self.file.qpos(q))
        return self.file.P.T @ np.asarray(g, dtype=float)

    def contact_jacobian(self, name: str, q) -> np.ndarray:
        qpos = self.file.qpos(q)
        pinocchio.computeJointJacobians(self.model, self.data, qpos)
        pinocchio.updateFramePlacements(self.model, self.data)
        j = pinocchio.getFrameJacobian(
            self.model, self.data, self.frames[name], pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.asarray(j)[[0, 1]] @ self.file.P

    def contact(self, name: str, q) -> np.ndarray:
        pinocchio.framesForwardKinematics(self.model, self.data, self.file.qpos(q))
        p = self.data.oMf[self.frames[name]].translation
        return np.array([p[0], p[1]])
