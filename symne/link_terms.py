"""From a robot model and a configuration to the recursion's per-link terms.

:func:`joint_constants` turns each joint's placement into constants once, in
the number type of a *reading* (:class:`FloatReading` for floats; the exact
rational one is :class:`symne.verify.robot_chain._Reader`), and
:func:`chain_constants` caches the float reading; :func:`link_terms` then
builds the :class:`~symne.recursion.LinkTerms` at a configuration for any
scalar type.  How ``q`` enters is the joint kind's (:mod:`symne.joints`): a
joint that turns has a rotation affine in ``cos q`` and ``sin q`` (Rodrigues'
formula), so the caller supplies those two scalars per joint (NumPy cosines
for a batch, ``sympy.cos(q)`` for symbols, dual numbers for time
derivatives); a joint that slides moves ``to_next`` and ``to_com`` by
``b q`` along its axis (``b`` = 1, or a helical joint's pitch).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .algebra import add, mul, vadd, vscale
from .joints import JointKind
from .model import DH, Robot
from .recursion import LinkTerms
from .transforms import matmul, norm, rot_x, rot_z, skew

# Entries this close to 0 or +-1 are float noise of cos(pi/2) and friends;
# snapping them keeps zeros out of the arithmetic and out of generated code.
_SNAP = 1e-14


def _snap(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a[np.abs(a) < _SNAP] = 0.0
    a[np.abs(a - 1.0) < _SNAP] = 1.0
    a[np.abs(a + 1.0) < _SNAP] = -1.0
    return a


@dataclass(frozen=True, eq=False)  # hashed by identity: cached per robot
class JointConstants:
    """Constants of one joint and its link, in the link frame.

    The rotation from the parent frame into the link frame is
    ``r_const + cos(q) r_cos + sin(q) r_sin`` if the joint's ``kind`` turns,
    ``r_const`` if not; if it slides, ``to_next`` and ``to_com`` grow by
    ``slide * q * axis``.  ``spin`` and ``slide`` are the kind's motion
    subspace ``(a, b)`` in the reading's numbers.  Entries are floats (NumPy
    arrays, from :func:`chain_constants`) or exact rationals (tuples, from
    :func:`symne.verify.robot_chain.exact_constants`).
    """

    kind: JointKind
    spin: Any
    slide: Any
    r_const: Any
    r_cos: Any
    r_sin: Any
    axis: Any
    to_next: Any
    next_to_com: Any
    to_com: Any
    mass: Any
    inertia: Any
    rotor: Any


class FloatReading:
    """How :func:`joint_constants` reads a robot's numbers: as floats, with NumPy's 3x3 algebra.

    A reading supplies the numbers (``number``, ``vector``, ``unit``, the
    rotations and the link's inertia and rotor) and the small linear algebra
    on them; :class:`symne.verify.robot_chain` has the exact (rational) one.
    ``where`` names the field for a reading that reports approximations.
    """

    def number(self, x):
        return float(x)

    def vector(self, v):
        return np.asarray(v, dtype=float)

    def unit(self, v, where: str):
        v = np.asarray(v, dtype=float)
        return v / norm(v)

    def rot_x(self, angle, where: str):
        return rot_x(angle)

    def rot_z(self, angle, where: str):
        return rot_z(angle)

    def placement_rotation(self, placement, where: str):
        return placement.rotation_matrix()

    def inertia(self, link):
        # Exactly symmetric (R I R^T in floats is not), as the identities need.
        return _symmetric(link.inertia_in_link_frame())

    def rotor(self, joint):
        return float(joint.reflected_inertia)

    def finish(self, a):
        return _snap(a)

    def eye(self):
        return np.eye(3)

    def zeros(self):
        return np.zeros(3)

    def zero_matrix(self):
        return np.zeros((3, 3))

    def skew(self, v):
        return skew(v)

    def t(self, a):
        return a.T

    def mm(self, a, b):
        return matmul(a, b)

    def add(self, a, b):
        return a + b

    def sub(self, a, b):
        return a - b

    def neg(self, a):
        return -a


_FLOAT = FloatReading()


def placement_frames(placement, reading=_FLOAT, where: str = ""):
    """A joint placement as ``(R_pre, p_pre, axis, R_post, p_post)``.

    The link frame is ``T(R_pre, p_pre) @ J(axis, q) @ T(R_post, p_post)`` in the
    parent link frame, with ``J`` the joint's rotation about, or translation
    along, ``axis`` (a unit vector in the joint frame).  ``reading`` chooses the
    number type (floats by default; see :class:`FloatReading`).
    """
    r = reading
    z_axis = r.vector((0, 0, 1))
    if isinstance(placement, DH):
        alpha = r.rot_x(placement.alpha, f"{where}: dh.alpha")
        ct = r.rot_z(placement.theta, f"{where}: dh.theta")
        a, d = r.vector((placement.a, 0, 0)), r.vector((0, 0, placement.d))
        if placement.modified:  # Craig: Rx(alpha) Tx(a) | Rz(theta + q) Tz(d + q)
            return alpha, a, z_axis, ct, d
        # Standard: | Rz(theta + q) Tz(d + q) Tx(a) Rx(alpha); the joint moves first.
        post_r = r.mm(ct, alpha)
        post_p = r.add(r.mm(ct, a), d)
        return r.eye(), r.zeros(), z_axis, post_r, post_p
    return (
        r.placement_rotation(placement, where),
        r.vector(placement.xyz),
        r.unit(placement.axis, f"{where}: axis"),
        r.eye(),
        r.zeros(),
    )


def joint_constants(robot: Robot, reading=_FLOAT) -> tuple[JointConstants, ...]:
    """Per-joint constants of a robot in the number type of ``reading`` (floats by default)."""
    r = reading
    frames = [
        placement_frames(j.placement, r, f"joint {k + 1} ({j.name!r})") for k, j in enumerate(robot.joints)
    ]
    out = []
    for i, joint in enumerate(robot.joints):
        r_pre, _, axis, r_post, p_post = frames[i]
        post_t, pre_t = r.t(r_post), r.t(r_pre)
        k = r.skew(axis)
        # Parent -> link: (R_pre Rj(q) R_post)^T with Rj^T = I - s K + (1 - c) K^2.
        kind = joint.kind
        spin, slide = kind.subspace(None if joint.pitch is None else r.number(joint.pitch))
        if kind.turns:
            k2 = r.mm(k, k)
            r_const = r.mm(r.mm(post_t, r.add(r.eye(), k2)), pre_t)
            r_cos = r.mm(r.mm(r.neg(post_t), k2), pre_t)
            r_sin = r.mm(r.mm(r.neg(post_t), k), pre_t)
        else:
            r_const = r.mm(post_t, pre_t)
            r_cos = r_sin = r.zero_matrix()
        # Joint point P_i seen from the link origin is -R_post^T p_post; the
        # next joint point is the next joint's pre-translation (the link
        # origin itself after the last joint).
        joint_to_origin = r.mm(post_t, p_post)
        next_point = frames[i + 1][1] if i + 1 < len(frames) else r.zeros()
        com = r.vector(joint.link.com)
        out.append(
            JointConstants(
                kind=kind,
                spin=spin,
                slide=slide,
                r_const=r.finish(r_const),
                r_cos=r.finish(r_cos),
                r_sin=r.finish(r_sin),
                axis=r.finish(r.mm(post_t, axis)),
                to_next=r.finish(r.add(next_point, joint_to_origin)),
                next_to_com=r.finish(r.sub(com, next_point)),
                to_com=r.finish(r.add(com, joint_to_origin)),
                mass=r.number(joint.link.mass),
                inertia=r.inertia(joint.link),
                rotor=r.rotor(joint),
            )
        )
    return tuple(out)


@lru_cache(maxsize=64)
def chain_constants(robot: Robot) -> tuple[JointConstants, ...]:
    """Per-joint float constants of a robot, computed once per robot."""
    return joint_constants(robot)


def link_terms(
    constants: Sequence[JointConstants],
    q: Sequence[Any],
    cos: Sequence[Any],
    sin: Sequence[Any],
    convert=float,
) -> list[LinkTerms]:
    """The recursion's link terms at one configuration, in any scalar type.

    Parameters
    ----------
    constants : from :func:`chain_constants` (floats) or :func:`joint_constants` (any reading)
    q : joint positions (used by joints that slide only)
    cos, sin : ``cos(q_i)``, ``sin(q_i)`` of each joint (used by joints that turn only)
    convert : callable
        Applied to every constant other than 0 and +-1, e.g. ``sympy.Float``
        or an exact algebra's ``const``; the default keeps Python floats.
    """
    terms = []
    for fixed, jc, qi, ci, si in zip(
        _converted(tuple(constants), convert), constants, q, cos, sin, strict=False
    ):
        if jc.kind.turns:
            const, c_part, s_part = fixed.rotation
            rotation = tuple(
                tuple(add(add(k, mul(kc, ci)), mul(ks, si)) for k, kc, ks in zip(*rows, strict=False))
                for rows in zip(const, c_part, s_part, strict=False)
            )
        else:
            rotation = fixed.rotation
        to_next, to_com = fixed.to_next, fixed.to_com
        if fixed.slide is not None:
            slide = vscale(mul(fixed.slide, qi), fixed.axis)
            to_next = vadd(to_next, slide)
            to_com = vadd(to_com, slide)
        terms.append(
            LinkTerms(
                rotation=rotation,
                axis=fixed.axis,
                spin=fixed.spin,
                slide=fixed.slide,
                to_next=to_next,
                next_to_com=fixed.next_to_com,
                to_com=to_com,
                mass=fixed.mass,
                inertia=fixed.inertia,
                rotor=fixed.rotor,
            )
        )
    return terms


@lru_cache(maxsize=256)
def _converted(constants: tuple[JointConstants, ...], convert) -> list[LinkTerms]:
    """The configuration-independent parts of each link, converted once per scalar type.

    ``rotation`` holds the matrix for a joint that does not turn, and the
    three matrices (constant, cos, sin parts) for one that does.
    """

    def vec(a):
        return tuple(_const(x, convert) for x in a)

    def mat(a):
        return tuple(vec(row) for row in a)

    out = []
    for jc in constants:
        rotation = (mat(jc.r_const), mat(jc.r_cos), mat(jc.r_sin)) if jc.kind.turns else mat(jc.r_const)
        to_next, next_to_com = vec(jc.to_next), vec(jc.next_to_com)
        out.append(
            LinkTerms(
                rotation=rotation,
                axis=vec(jc.axis),
                spin=_const(jc.spin, convert),
                slide=_const(jc.slide, convert),
                to_next=to_next,
                next_to_com=next_to_com,
                # Summed in the target algebra: the float constants agree only to
                # an ulp, and exact scalars (rationals, prime fields) must see
                # to_com == to_next + next_to_com exactly for the identities to hold.
                to_com=vadd(to_next, next_to_com),
                mass=_const(jc.mass, convert),
                inertia=mat(jc.inertia),
                rotor=_const(jc.rotor, convert),
            )
        )
    return out


def _symmetric(m: np.ndarray) -> np.ndarray:
    return 0.5 * (m + m.T)


def _const(x, convert):
    """A constant in the target algebra: ``None`` for 0, plain ints for +-1.

    Floats (NumPy's included) are passed to ``convert`` as Python floats;
    exact rationals as they are, so an exact reading stays exact.
    """
    if isinstance(x, np.floating):
        x = float(x)
    if x == 0:
        return None
    if x in (1.0, -1.0):
        return int(x)  # folded by the algebra, and exact in every scalar type
    return convert(x)
