"""Forward kinematics and point Jacobians, built from the recursion's own constants.

The dynamics never needs where the links are in space (the recursion works in
link frames), but a force applied at a point of a link does: it reaches the
joints as ``J(q)^T F`` with ``J`` the Jacobian of that point.  Everything here
comes from :func:`symne.link_terms.chain_constants`, the same constants the
recursion uses, so the kinematics cannot drift from the dynamics:

* ``R_i = r_const + cos(q_i) r_cos + sin(q_i) r_sin`` maps parent-frame
  vectors into link frame ``i``; the link's orientation in the base frame is
  ``W_i = W_{i-1} R_i^T`` (``W_0 = I``);
* the joint points chain as ``P_{i+1} = P_i + W_i to_next_i``, with ``P_1``
  the first joint's fixed pre-translation in the base frame;
* the link-frame origin is ``O_i = P_i + W_i (to_com_i - com_i)``, since
  ``to_com`` runs from ``P_i`` to the centre of mass ``com_i`` (link frame);
* a joint that slides moves ``to_next`` and ``to_com`` by ``b q_i`` along its
  axis (``b`` its kind's linear part, :mod:`symne.joints`: 1, or the pitch).

Links are numbered as the model numbers them: joint ``k`` moves link ``k``,
``k = 1..N``; a point on link ``k`` is given in link ``k``'s frame (the frame
of its centre of mass and inertia).  All functions take one configuration
(shape ``(N,)``) or a batch (``(..., N)``); results are in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ArgumentError, ArgumentTypeError
from .link_terms import chain_constants, placement_frames
from .model import Robot

__all__ = ["LinkPoses", "link_poses", "point_position", "point_jacobian"]


@dataclass(frozen=True)
class LinkPoses:
    """Where every link is, in the base frame, for a configuration or a batch.

    Attributes
    ----------
    rotations : ndarray, shape (..., N, 3, 3)
        ``W_k``: link ``k``'s frame axes as columns (link coordinates to base).
    origins : ndarray, shape (..., N, 3)
        Origin of link frame ``k``.
    joint_points : ndarray, shape (..., N, 3)
        ``P_k``: a point on the axis of joint ``k``.
    axes : ndarray, shape (..., N, 3)
        Unit axis of joint ``k``.
    """

    rotations: np.ndarray
    origins: np.ndarray
    joint_points: np.ndarray
    axes: np.ndarray


def _check(robot: Robot, q) -> np.ndarray:
    if not isinstance(robot, Robot):
        raise ArgumentTypeError(f"robot: expected a symne Robot, got {type(robot).__name__}")
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != robot.dof:
        raise ArgumentError(f"q: expected shape (N,) or (..., N) with N = {robot.dof}, got shape {q.shape}")
    return q


def _check_link(robot: Robot, link) -> int:
    if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 1 <= link <= robot.dof:
        raise ArgumentError(
            f"link: expected a link number from 1 to {robot.dof} (joint k moves link k), got {link!r}"
        )
    return int(link)


def link_poses(robot: Robot, q) -> LinkPoses:
    """Poses of all links and joint axes at ``q`` (shape ``(N,)`` or ``(..., N)``)."""
    q = _check(robot, q)
    batch = q.shape[:-1]
    constants = chain_constants(robot)
    first_point = np.asarray(placement_frames(robot.joints[0].placement)[1], dtype=float)
    w = np.broadcast_to(np.eye(3), batch + (3, 3))
    point = np.broadcast_to(first_point, batch + (3,))
    rotations, origins, points, axes = [], [], [], []
    for i, (jc, joint) in enumerate(zip(constants, robot.joints, strict=True)):
        qi = q[..., i, None]
        if jc.kind.turns:
            c, s = np.cos(qi)[..., None], np.sin(qi)[..., None]
            r = jc.r_const + c * jc.r_cos + s * jc.r_sin
        else:
            r = np.broadcast_to(jc.r_const, batch + (3, 3))
        if not jc.slide:
            slide = 0.0
        else:
            slide = qi * jc.axis if jc.slide == 1 else (jc.slide * qi) * jc.axis
        w = w @ np.swapaxes(r, -1, -2)
        to_origin = jc.to_com - np.asarray(joint.link.com, dtype=float) + slide
        points.append(point)
        rotations.append(w)
        axes.append(np.einsum("...ij,j->...i", w, jc.axis))
        origins.append(point + np.einsum("...ij,...j->...i", w, np.broadcast_to(to_origin, batch + (3,))))
        point = point + np.einsum("...ij,...j->...i", w, np.broadcast_to(jc.to_next + slide, batch + (3,)))
    return LinkPoses(
        rotations=np.stack(rotations, axis=-3),
        origins=np.stack(origins, axis=-2),
        joint_points=np.stack(points, axis=-2),
        axes=np.stack(axes, axis=-2),
    )


def point_position(robot: Robot, q, link: int, point=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Base-frame position of ``point`` (link-``link`` coordinates) at ``q``; shape ``(..., 3)``."""
    link = _check_link(robot, link)
    poses = link_poses(robot, q)
    p = np.asarray(point, dtype=float)
    return poses.origins[..., link - 1, :] + np.einsum(
        "...ij,j->...i", poses.rotations[..., link - 1, :, :], p
    )


def point_jacobian(robot: Robot, q, link: int, point=(0.0, 0.0, 0.0), angular: bool = False) -> np.ndarray:
    """Jacobian of a point fixed on a link, in the base frame.

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (N,) or (..., N)
    link : int
        The link carrying the point, 1 to N (joint ``k`` moves link ``k``).
    point : 3 numbers
        The point in link ``link``'s frame.
    angular : bool
        Also return the angular-velocity rows (the link's, which the point shares).

    Returns
    -------
    ndarray, shape (..., 3, N), or (..., 6, N) with ``angular`` (linear rows first)
        ``v = J qd``; columns of joints beyond ``link`` are zero, since those
        joints do not move the point.  A force ``F`` (base frame) at the point
        acts on the joints as ``J^T F``.
    """
    link = _check_link(robot, link)
    q = _check(robot, q)
    poses = link_poses(robot, q)
    x = poses.origins[..., link - 1, :] + np.einsum(
        "...ij,j->...i", poses.rotations[..., link - 1, :, :], np.asarray(point, dtype=float)
    )
    n = robot.dof
    jac = np.zeros(q.shape[:-1] + (6, n))
    for j in range(link):
        z = poses.axes[..., j, :]
        spin, slide = robot.joints[j].subspace  # the motion subspace: angular spin z, linear slide z
        jac[..., :3, j] = slide * z
        if spin:
            jac[..., :3, j] += spin * np.cross(z, x - poses.joint_points[..., j, :])
            jac[..., 3:, j] = spin * z
    return jac if angular else jac[..., :3, :]
