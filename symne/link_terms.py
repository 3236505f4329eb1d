"""From a robot model and a configuration to the recursion's per-link terms.

:func:`chain_constants` turns each joint's placement into float constants once;
:func:`link_terms` then builds the :class:`~symne.recursion.LinkTerms` at a
configuration for any scalar type.  A revolute joint's rotation is affine in
``cos q`` and ``sin q`` (Rodrigues' formula), so the caller supplies those two
scalars per joint: NumPy cosines for a batch, ``sympy.cos(q)`` for symbols,
dual numbers for time derivatives.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .algebra import add, mul, vadd, vscale
from .model import DH, Robot
from .recursion import LinkTerms
from .transforms import rot_x, rot_z, skew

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
    """Float constants of one joint and its link, in the link frame.

    The rotation from the parent frame into the link frame is
    ``r_const + cos(q) r_cos + sin(q) r_sin`` (revolute) or ``r_const``
    (prismatic); for a prismatic joint ``to_next`` and ``to_com`` grow by
    ``q * axis``.
    """

    prismatic: bool
    r_const: np.ndarray
    r_cos: np.ndarray
    r_sin: np.ndarray
    axis: np.ndarray
    to_next: np.ndarray
    next_to_com: np.ndarray
    to_com: np.ndarray
    mass: float
    inertia: np.ndarray
    rotor: float


def placement_frames(placement):
    """A joint placement as ``(R_pre, p_pre, axis, R_post, p_post)``.

    The link frame is ``T(R_pre, p_pre) @ J(axis, q) @ T(R_post, p_post)`` in the
    parent link frame, with ``J`` the joint's rotation about, or translation
    along, ``axis`` (a unit vector in the joint frame).
    """
    if isinstance(placement, DH):
        ct = rot_z(placement.theta)
        if placement.modified:  # Craig: Rx(alpha) Tx(a) | Rz(theta + q) Tz(d + q)
            return (
                rot_x(placement.alpha),
                np.array([placement.a, 0.0, 0.0]),
                np.array([0.0, 0.0, 1.0]),
                ct,
                np.array([0.0, 0.0, placement.d]),
            )
        # Standard: | Rz(theta + q) Tz(d + q) Tx(a) Rx(alpha); the joint moves first.
        post_r = ct @ rot_x(placement.alpha)
        post_p = ct @ np.array([placement.a, 0.0, 0.0]) + np.array([0.0, 0.0, placement.d])
        return np.eye(3), np.zeros(3), np.array([0.0, 0.0, 1.0]), post_r, post_p
    axis = np.asarray(placement.axis, dtype=float)
    return (
        placement.rotation_matrix(),
        np.asarray(placement.xyz, dtype=float),
        axis / np.linalg.norm(axis),
        np.eye(3),
        np.zeros(3),
    )


@lru_cache(maxsize=64)
def chain_constants(robot: Robot) -> tuple[JointConstants, ...]:
    """Per-joint constants of a robot, computed once per robot."""
    frames = [placement_frames(j.placement) for j in robot.joints]
    out = []
    for i, joint in enumerate(robot.joints):
        r_pre, _, axis, r_post, p_post = frames[i]
        k = skew(axis)
        # Parent -> link: (R_pre Rj(q) R_post)^T with Rj^T = I - s K + (1 - c) K^2.
        if joint.type == "revolute":
            r_const = r_post.T @ (np.eye(3) + k @ k) @ r_pre.T
            r_cos = -r_post.T @ (k @ k) @ r_pre.T
            r_sin = -r_post.T @ k @ r_pre.T
        else:
            r_const = r_post.T @ r_pre.T
            r_cos = r_sin = np.zeros((3, 3))
        # Joint point P_i seen from the link origin is -R_post^T p_post; the
        # next joint point is the next joint's pre-translation (the link
        # origin itself after the last joint).
        joint_to_origin = r_post.T @ p_post
        next_point = frames[i + 1][1] if i + 1 < len(frames) else np.zeros(3)
        com = np.asarray(joint.link.com, dtype=float)
        out.append(
            JointConstants(
                prismatic=joint.type == "prismatic",
                r_const=_snap(r_const),
                r_cos=_snap(r_cos),
                r_sin=_snap(r_sin),
                axis=_snap(r_post.T @ axis),
                to_next=_snap(next_point + joint_to_origin),
                next_to_com=_snap(com - next_point),
                to_com=_snap(com + joint_to_origin),
                mass=float(joint.link.mass),
                # Exactly symmetric (R I R^T in floats is not), as the identities need.
                inertia=_symmetric(joint.link.inertia_in_link_frame()),
                rotor=float(joint.reflected_inertia),
            )
        )
    return tuple(out)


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
    constants : from :func:`chain_constants`
    q : joint positions (used by prismatic joints only)
    cos, sin : ``cos(q_i)``, ``sin(q_i)`` of each joint (unused for prismatic)
    convert : callable
        Applied to every float constant, e.g. ``sympy.Float`` or a rational
        conversion; the default keeps Python floats.
    """
    terms = []
    for fixed, qi, ci, si in zip(_converted(tuple(constants), convert), q, cos, sin, strict=False):
        if fixed.prismatic:
            rotation = fixed.rotation
            slide = vscale(qi, fixed.axis)
            to_next = vadd(fixed.to_next, slide)
            to_com = vadd(fixed.to_com, slide)
        else:
            const, c_part, s_part = fixed.rotation
            rotation = tuple(
                tuple(add(add(k, mul(kc, ci)), mul(ks, si)) for k, kc, ks in zip(*rows, strict=False))
                for rows in zip(const, c_part, s_part, strict=False)
            )
            to_next, to_com = fixed.to_next, fixed.to_com
        terms.append(
            LinkTerms(
                rotation=rotation,
                axis=fixed.axis,
                prismatic=fixed.prismatic,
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

    ``rotation`` holds the matrix for a prismatic joint, and the three
    matrices (constant, cos, sin parts) for a revolute one.
    """

    def vec(a):
        return tuple(_const(x, convert) for x in a)

    def mat(a):
        return tuple(vec(row) for row in a)

    out = []
    for jc in constants:
        rotation = mat(jc.r_const) if jc.prismatic else (mat(jc.r_const), mat(jc.r_cos), mat(jc.r_sin))
        to_next, next_to_com = vec(jc.to_next), vec(jc.next_to_com)
        out.append(
            LinkTerms(
                rotation=rotation,
                axis=vec(jc.axis),
                prismatic=jc.prismatic,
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


def _const(x: float, convert):
    """A float constant in the target algebra: ``None`` for 0, plain ints for +-1."""
    x = float(x)
    if x == 0:
        return None
    if x in (1.0, -1.0):
        return int(x)  # folded by the algebra, and exact in every scalar type
    return convert(x)
