"""Reference models that share no code with symne: the oracles of the cross-checks.

Nothing here imports symne's kinematics, placement or dynamics code.  Each
oracle starts from the *raw* robot data (the DH rows, origins, masses, centres
of mass and named inertia fields, as written in a robot file or held in a
``symne.Robot``'s plain fields) and rebuilds the chain by the textbook
formulas:

* :func:`lagrangian_terms` -- not Newton-Euler at all: forward kinematics by
  4x4 homogeneous transforms, link velocities by differentiating positions
  and rotations (dual numbers), ``T = 1/2 sum (m v_c.v_c + w.I w)`` plus the
  rotors' ``1/2 G^2 J_m qd_i^2``, ``V = -sum m g.p_c``, and then ``M``, ``g``,
  ``c`` and ``Mdot`` from the Euler-Lagrange equations.
* :func:`pinocchio_reference` -- a Pinocchio model assembled here from
  ``pin.SE3`` and ``pin.Inertia`` objects, one per DH row or origin, with
  Pinocchio's own joint models (``RZ``/``PZ`` for DH rows, unaligned ones for
  general axes, ``HelicalUnaligned`` for helical joints), so Pinocchio's C++
  does the rest.
* :func:`rtb_reference` -- a Robotics Toolbox ``DHRobot`` (its own DH code)
  for robots made of DH rows.

A raw robot is a :class:`RawRobot`: from a ``symne.Robot`` by
:func:`raw_from_robot` (copying fields, no computation) or from a robot TOML
file by :func:`raw_from_toml` (its own reader, not symne's loader).
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# --- raw robot data ------------------------------------------------------------------


@dataclass(frozen=True)
class RawJoint:
    """One joint as written: ``kind`` is "dh", "mdh" or "origin", ``params`` its numbers.

    ``type`` is "revolute", "prismatic" or "helical" (turns by ``q`` and slides ``pitch * q``).
    """

    type: str
    kind: str
    params: dict
    mass: float
    com: tuple
    inertia: dict  # ixx, iyy, izz, ixy, ixz, iyz about the centre of mass
    inertia_rpy: tuple
    rotor_inertia: float
    gear_ratio: float
    pitch: float = 0.0

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"

    @property
    def turns(self) -> bool:
        """The joint turns by ``q`` about its axis (revolute or helical)."""
        return self.type in ("revolute", "helical")

    @property
    def travel(self) -> float:
        """How far the joint slides along its axis per unit ``q``: 1 (prismatic), the pitch (helical), 0."""
        return {"revolute": 0.0, "prismatic": 1.0, "helical": self.pitch}[self.type]


@dataclass(frozen=True)
class RawRobot:
    joints: tuple
    gravity: tuple

    @property
    def dof(self) -> int:
        return len(self.joints)


_INERTIA = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")


def raw_from_robot(robot) -> RawRobot:
    """The plain fields of a ``symne.Robot`` (no symne function is called)."""
    joints = []
    for j in robot.joints:
        p = j.placement
        if hasattr(p, "alpha"):
            kind = "mdh" if p.modified else "dh"
            params = {"alpha": p.alpha, "a": p.a, "d": p.d, "theta": p.theta}
        else:
            kind, params = "origin", {"xyz": tuple(p.xyz), "rpy": tuple(p.rpy), "axis": tuple(p.axis)}
        link = j.link
        joints.append(
            RawJoint(
                type=j.type,
                pitch=0.0 if j.pitch is None else float(j.pitch),
                kind=kind,
                params=params,
                mass=float(link.mass),
                com=tuple(float(x) for x in link.com),
                inertia={k: float(getattr(link.inertia, k)) for k in _INERTIA},
                inertia_rpy=tuple(float(x) for x in link.inertia_rpy),
                rotor_inertia=float(j.rotor_inertia),
                gear_ratio=float(j.gear_ratio),
            )
        )
    return RawRobot(tuple(joints), tuple(float(g) for g in robot.gravity))


_ANGLE = re.compile(r"^\s*(-?)\s*(?:([0-9.]+)\s*\*\s*)?pi\s*(?:/\s*([0-9.]+))?\s*$")


def _number(value) -> float:
    """A TOML number, or an angle written ``"pi/2"``, ``"-pi/2"``, ``"3*pi/4"``."""
    if isinstance(value, str):
        m = _ANGLE.match(value)
        if not m:
            raise ValueError(f"reference reader: cannot read {value!r}")
        sign, k, n = m.groups()
        return (-1.0 if sign else 1.0) * float(k or 1) * math.pi / float(n or 1)
    return float(value)


def raw_from_toml(path) -> RawRobot:
    """A robot TOML file read with ``tomllib`` alone (the fields the built-in robots use)."""
    data = tomllib.loads(Path(path).read_text())
    joints = []
    for j in data["joint"]:
        kind = next(k for k in ("dh", "mdh", "origin") if k in j)
        if kind == "origin":
            params = {
                "xyz": tuple(map(_number, j["origin"].get("xyz", (0, 0, 0)))),
                "rpy": tuple(map(_number, j["origin"].get("rpy", (0, 0, 0)))),
                "axis": tuple(map(_number, j.get("axis", (0, 0, 1)))),
            }
        else:
            params = {k: _number(j[kind].get(k, 0.0)) for k in ("alpha", "a", "d", "theta")}
        link = j["link"]
        joints.append(
            RawJoint(
                type=j["type"],
                pitch=_number(j.get("pitch", 0.0)),
                kind=kind,
                params=params,
                mass=_number(link["mass"]),
                com=tuple(map(_number, link.get("com", (0, 0, 0)))),
                inertia={k: _number(link["inertia"].get(k, 0.0)) for k in _INERTIA},
                inertia_rpy=tuple(map(_number, link.get("inertia_rpy", (0, 0, 0)))),
                rotor_inertia=_number(j.get("rotor_inertia", 0.0)),
                gear_ratio=_number(j.get("gear_ratio", 1.0)),
            )
        )
    gravity = tuple(map(_number, data["robot"].get("gravity", (0.0, 0.0, -9.81))))
    return RawRobot(tuple(joints), gravity)


def inertia_tensor(joint: RawJoint) -> np.ndarray:
    """The inertia about the centre of mass with the link frame's axes: ``R I R^T``, R from inertia_rpy."""
    i = joint.inertia
    tensor = np.array(
        [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
    )
    r = _rpy(*joint.inertia_rpy, cos=math.cos, sin=math.sin)[:3, :3].astype(float)
    return r @ tensor @ r.T


# --- dual numbers, nestable ----------------------------------------------------------


class Jet:
    """``re + du * eps`` with ``eps**2 = 0``; ``level`` keeps nested jets apart.

    A jet of a higher level may hold lower-level jets in its parts (the inner
    derivative of an outer one); arithmetic with a lower-level jet treats it
    as a constant.
    """

    __slots__ = ("re", "du", "level")

    def __init__(self, re, du, level):
        self.re, self.du, self.level = re, du, level

    def _split(self, other):
        if isinstance(other, Jet) and other.level == self.level:
            return other.re, other.du
        return other, 0.0

    def _defer(self, other):
        return isinstance(other, Jet) and other.level > self.level

    def __add__(self, other):
        if self._defer(other):
            return NotImplemented
        re, du = self._split(other)
        return Jet(self.re + re, self.du + du, self.level)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.re, -self.du, self.level)

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if self._defer(other):
            return NotImplemented
        re, du = self._split(other)
        return Jet(self.re * re, self.re * du + self.du * re, self.level)

    __rmul__ = __mul__


def _cos(x):
    return Jet(_cos(x.re), -_sin(x.re) * x.du, x.level) if isinstance(x, Jet) else math.cos(x)


def _sin(x):
    return Jet(_sin(x.re), _cos(x.re) * x.du, x.level) if isinstance(x, Jet) else math.sin(x)


def _parts(x, level):
    """``(value, derivative)`` of ``x`` at ``level`` (a constant has derivative 0)."""
    if isinstance(x, Jet) and x.level == level:
        return x.re, x.du
    return x, 0.0


# --- textbook forward kinematics -------------------------------------------------------


def _h(rows) -> np.ndarray:
    return np.array(rows, dtype=object)


def _rx(c, s):
    return _h([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _ry(c, s):
    return _h([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])


def _rz(c, s):
    return _h([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def _t(x, y, z):
    return _h([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def _rpy(roll, pitch, yaw, cos, sin):
    """URDF's roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    return _rz(cos(yaw), sin(yaw)) @ _ry(cos(pitch), sin(pitch)) @ _rx(cos(roll), sin(roll))


def _about(axis, c, s):
    """Rotation by an angle about a unit axis (Rodrigues: ``c I + s [k] + (1 - c) k k^T``)."""
    x, y, z = axis
    v = 1 - c
    return _h(
        [
            [c + x * x * v, x * y * v - z * s, x * z * v + y * s, 0],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s, 0],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v, 0],
            [0, 0, 0, 1],
        ]
    )


def joint_transform(joint: RawJoint, q) -> np.ndarray:
    """Frame ``i - 1`` to link frame ``i`` at joint position ``q`` (float or Jet)."""
    p = joint.params
    if joint.kind in ("dh", "mdh"):
        theta = p["theta"] + q if joint.turns else p["theta"]
        d = p["d"] + joint.travel * q if joint.travel else p["d"]
        rz_tz = _rz(_cos(theta), _sin(theta)) @ _t(0, 0, d)
        tx_rx = _t(p["a"], 0, 0) @ _rx(math.cos(p["alpha"]), math.sin(p["alpha"]))
        if joint.kind == "dh":  # Rz(theta) Tz(d) Tx(a) Rx(alpha)
            return rz_tz @ tx_rx
        return tx_rx @ rz_tz  # Craig: Rx(alpha) Tx(a) Rz(theta) Tz(d)
    axis = np.asarray(p["axis"], dtype=float)
    axis = axis / math.sqrt(float(axis @ axis))
    fixed = _t(*p["xyz"]) @ _rpy(*p["rpy"], cos=math.cos, sin=math.sin)
    if joint.turns:
        fixed = fixed @ _about(axis, _cos(q), _sin(q))
    if joint.travel:  # along the axis: commutes with the turn about it
        fixed = fixed @ _t(*(axis * joint.travel * q))
    return fixed


def link_frames(raw: RawRobot, q) -> list[np.ndarray]:
    """World poses of every link frame (4x4, object arrays of floats or jets)."""
    pose = _h(np.eye(4).tolist())
    out = []
    for joint, qi in zip(raw.joints, q, strict=True):
        pose = pose @ joint_transform(joint, qi)
        out.append(pose)
    return out


# --- the Lagrangian -------------------------------------------------------------------

_OUTER, _TIME = 1, 2


def _energies(raw: RawRobot, q, qd):
    """Kinetic and potential energy; ``q`` may hold outer jets (derivatives along q)."""
    moving = [Jet(qi, vi, _TIME) for qi, vi in zip(q, qd, strict=True)]
    kinetic, potential = 0.0, 0.0
    gravity = raw.gravity
    for joint, pose, v in zip(raw.joints, link_frames(raw, moving), qd, strict=True):
        com = pose @ _h([*joint.com, 1.0])
        position = [_parts(com[k], _TIME) for k in range(3)]
        velocity = [dp for _, dp in position]
        rotation = [[_parts(pose[r, c], _TIME) for c in range(3)] for r in range(3)]
        r0 = _h([[x for x, _ in row] for row in rotation])
        r1 = _h([[dx for _, dx in row] for row in rotation])
        w_hat = r1 @ r0.T  # Rdot R^T = [w]x, world frame
        w = [w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]]
        inertia = r0 @ _h(inertia_tensor(joint).tolist()) @ r0.T
        iw = inertia @ _h(w)
        kinetic = kinetic + 0.5 * (
            joint.mass * sum(x * x for x in velocity) + sum(a * b for a, b in zip(w, iw, strict=True))
        )
        kinetic = kinetic + 0.5 * joint.gear_ratio**2 * joint.rotor_inertia * v * v
        potential = potential - joint.mass * sum(g * x for g, (x, _) in zip(gravity, position, strict=True))
    return kinetic, potential


def _along(q, direction):
    return [Jet(float(a), float(b), _OUTER) for a, b in zip(q, direction, strict=True)]


def _mass_matrix(raw, q, qd_unit=None):
    """``M = d2T/dqd2`` by polarisation of the quadratic form T (exact in floats).

    With ``q`` holding outer jets the entries are jets too (their derivative along q).
    """
    n = raw.dof
    e = np.eye(n)
    half = [_energies(raw, q, e[i])[0] for i in range(n)]
    m = [[None] * n for _ in range(n)]
    for i in range(n):
        m[i][i] = 2.0 * half[i]
        for j in range(i + 1, n):
            m[i][j] = m[j][i] = _energies(raw, q, e[i] + e[j])[0] - half[i] - half[j]
    return m


def lagrangian_terms(raw: RawRobot, q, qd) -> dict[str, np.ndarray]:
    """``M``, ``g``, ``c``, ``Mdot`` and ``C^T qd`` from the Lagrangian, at one state.

    ``M = d2T/dqd2``; ``g = dV/dq``; the Euler-Lagrange equations at ``qdd = 0``
    give ``c = d/dt (dT/dqd) - dT/dq = Mdot qd - dT/dq``; ``C^T qd = Mdot qd - c``
    for every skew-consistent ``C``.
    """
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    n = raw.dof
    e = np.eye(n)
    m = np.array(_mass_matrix(raw, q), dtype=float)
    m_along = _mass_matrix(raw, _along(q, qd))
    mdot = np.array([[_parts(x, _OUTER)[1] for x in row] for row in m_along], dtype=float)
    # One pass along each e_k: dT/dq_k and dV/dq_k = g_k.
    along = [_energies(raw, _along(q, e[k]), qd) for k in range(n)]
    dt_dq = np.array([_parts(kinetic, _OUTER)[1] for kinetic, _ in along], dtype=float)
    g = np.array([_parts(potential, _OUTER)[1] for _, potential in along], dtype=float)
    c = mdot @ qd - dt_dq
    return {"M": m, "g": g, "c": c, "Mdot": mdot, "C^T qd": mdot @ qd - c}


# --- Pinocchio, assembled from SE3 and Inertia objects ---------------------------------


def pinocchio_reference(raw: RawRobot):
    """A ``pinocchio.Model`` of the raw robot, built here (not by ``symne.interop``).

    A Pinocchio joint frame is where the joint moves: for a standard DH row the
    parent's frame (the row's ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` then follows
    the joint), for a modified row ``Rx(alpha) Tx(a) Rz(theta) Tz(d)`` from the
    parent, for an origin its ``xyz``/``rpy``.  What follows the joint is
    folded into the next placement and the link's inertia.  A frame named
    ``link{i}`` sits at each link frame.
    """
    import pinocchio as pin
    from pinocchio.utils import rotate

    def se3(rotation=None, translation=(0.0, 0.0, 0.0)):
        return pin.SE3(np.eye(3) if rotation is None else rotation, np.asarray(translation, dtype=float))

    model = pin.Model()
    parent, after = 0, se3()  # after: joint frame -> link frame of the previous joint
    for i, joint in enumerate(raw.joints, start=1):
        p = joint.params
        if joint.kind in ("dh", "mdh"):
            screw = se3(rotate("z", p["theta"]), (0, 0, p["d"]))
            twist = se3(rotate("x", p["alpha"]), (p["a"], 0, 0))
            before, post = (se3(), screw * twist) if joint.kind == "dh" else (twist * screw, se3())
            model_type = (
                pin.JointModelHelicalUnaligned(np.array([0.0, 0.0, 1.0]), joint.pitch)
                if joint.type == "helical"
                else pin.JointModelRZ()
                if joint.revolute
                else pin.JointModelPZ()
            )
        else:
            before, post = se3(pin.rpy.rpyToMatrix(*p["rpy"]), p["xyz"]), se3()
            axis = np.asarray(p["axis"], dtype=float) / np.linalg.norm(p["axis"])
            model_type = (
                pin.JointModelHelicalUnaligned(axis, joint.pitch)
                if joint.type == "helical"
                else pin.JointModelRevoluteUnaligned(axis)
                if joint.revolute
                else pin.JointModelPrismaticUnaligned(axis)
            )
        joint_id = model.addJoint(parent, model_type, after * before, f"j{i}")
        link = pin.Inertia(joint.mass, np.asarray(joint.com, dtype=float), inertia_tensor(joint))
        model.appendBodyToJoint(joint_id, post.act(link), se3())
        model.addFrame(pin.Frame(f"link{i}", joint_id, 0, post, pin.FrameType.BODY))
        parent, after = joint_id, post
    model.armature = np.array([j.gear_ratio**2 * j.rotor_inertia for j in raw.joints])
    model.gravity = pin.Motion(np.asarray(raw.gravity, dtype=float), np.zeros(3))
    return model


def pinocchio_reference_terms(model, q, qd, qdd) -> dict[str, np.ndarray]:
    """Pinocchio's terms on a model whose configuration is ``q`` itself (nq == nv)."""
    import pinocchio as pin

    data = model.createData()
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    c = pin.nonLinearEffects(model, data, q, qd).copy() - g
    cmat = pin.computeCoriolisMatrix(model, data, q, qd).copy()
    return {
        "M": m,
        "g": g,
        "c": c,
        "C^T qd": cmat.T @ qd,
        "Mdot": cmat + cmat.T,
        "tau": pin.rnea(model, data, q, qd, qdd).copy(),
    }


# --- the Robotics Toolbox ------------------------------------------------------------------


def rtb_reference(raw: RawRobot):
    """A Robotics Toolbox ``DHRobot`` (no friction) of a robot made of DH rows."""
    import roboticstoolbox as rtb

    links = []
    for joint in raw.joints:
        if joint.kind not in ("dh", "mdh") or joint.type == "helical":
            raise ValueError("rtb_reference: only revolute and prismatic DH rows")
        p = joint.params
        common = dict(
            a=p["a"],
            alpha=p["alpha"],
            m=joint.mass,
            r=list(joint.com),
            I=inertia_tensor(joint),
            Jm=joint.rotor_inertia,
            G=joint.gear_ratio,
            B=0.0,
            Tc=[0.0, 0.0],
        )
        modified = joint.kind == "mdh"
        if joint.revolute:
            cls = rtb.RevoluteMDH if modified else rtb.RevoluteDH
            links.append(cls(d=p["d"], offset=p["theta"], **common))
        else:
            cls = rtb.PrismaticMDH if modified else rtb.PrismaticDH
            links.append(cls(theta=p["theta"], offset=p["d"], **common))
    robot = rtb.DHRobot(links, name="reference")
    robot.gravity = np.asarray(raw.gravity, dtype=float)
    return robot
