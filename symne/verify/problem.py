"""What the checks need of a chain: its link terms at one instant and their time derivatives.

A formulation (world frame, DH, or a concrete robot) lists its variables, and,
given their values in some algebra, builds a :class:`Problem`: the
:class:`~symne.recursion.LinkTerms` of the chain, the joint velocity and
acceleration, and :attr:`Problem.dual_terms`, the same link terms as dual
numbers whose ``eps`` parts are the derivatives along a joint velocity.  The
checks then call :func:`~symne.recursion.ne_star_sweep` on them, nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..dual import dual
from ..errors import ArgumentError
from ..joints import LETTERS, letters_help

INERTIA_FIELDS = ("xx", "yy", "zz", "xy", "xz", "yz")
PARTS = ("all", "mass", "inertia")


@dataclass
class Problem:
    """A chain at one instant, in one algebra.

    Attributes
    ----------
    joints : str
        A letter per joint (:data:`symne.joints.LETTERS`).
    terms : list of LinkTerms
        The chain at the configuration.
    qd, qdd : lists of scalars
        Joint velocity and acceleration (free variables or random values).
    dual_terms : callable
        ``dual_terms(v)``: the link terms as :class:`~symne.dual.Dual` numbers
        whose ``eps`` parts are the derivatives along the joint velocity ``v``
        (``v = qd`` gives time derivatives, ``v = e_j`` partial derivatives
        by ``q_j``).
    """

    joints: str
    terms: list
    qd: list
    qdd: list
    dual_terms: Callable[[list], list]

    @property
    def dof(self) -> int:
        return len(self.joints)


def dual_vec(v, dv, zero):
    if v is None and dv is None:
        return None
    v = v or (None, None, None)
    dv = dv or (None, None, None)
    return tuple(dual(a, b, zero) for a, b in zip(v, dv, strict=True))


def dual_mat(m, dm, zero):
    dm = dm or ((None,) * 3,) * 3
    return tuple(
        tuple(dual(a, b, zero) for a, b in zip(row, drow, strict=True))
        for row, drow in zip(m, dm, strict=True)
    )


def symmetric(xx, yy, zz, xy, xz, yz):
    """The 3x3 tuple of a symmetric tensor from its named entries."""
    return ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))


ZERO_MATRIX = ((None,) * 3,) * 3


def check_joints(joints: str) -> str:
    if not isinstance(joints, str) or not joints or set(joints) - set(LETTERS):
        raise ArgumentError(f"joints: expected letters {letters_help()} such as 'RRPR', got {joints!r}")
    return joints


def check_part(massive, part, dof):
    if part not in PARTS:
        raise ArgumentError(f"part: expected one of {', '.join(PARTS)}, got {part!r}")
    if massive is not None and not 0 <= massive < dof:
        raise ArgumentError(f"massive: expected a link index 0..{dof - 1}, got {massive}")
