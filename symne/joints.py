"""Joint kinds: what differs between a revolute, a prismatic and a helical joint, in one place.

Every joint symne models moves its link about and along one axis ``z``, by
one coordinate ``q``: a screw motion.  As in Featherstone's ``jcalc`` and
Pinocchio's joint models, a kind is then its *motion subspace*: the angular
part ``a z`` and the linear part ``b z`` of the link's velocity per unit
``qd``,

=========== ======== ================== ===================================
kind        letter   ``(a, b)``         ``q`` enters the link terms as
=========== ======== ================== ===================================
revolute    R        ``(1, 0)``         a rotation about ``z``, affine in ``cos q``, ``sin q``
prismatic   P        ``(0, 1)``         a translation ``q z``
helical     H        ``(1, h)``         both: the rotation and ``h q z`` (pitch ``h``, m/rad)
=========== ======== ================== ===================================

Everything else follows from ``(a, b)``: the recursion's velocity and
acceleration terms, the force projection ``u = a tau.z + b f.z``, the free
variables a proof needs (``cos q``, ``sin q`` if ``a != 0``; a position if
``b != 0``; the pitch if ``b`` is a parameter), and the derivative rule.
A kind also names its counterparts elsewhere: its verify letter, its
Pinocchio joint model, its URDF and MJCF types (``None``: the format has
none) and its units.

Adding a kind is adding a :class:`JointKind` to :data:`KINDS` (plus its
tests); the rest of symne reads the kind, never its name.  A kind whose
``b`` is a parameter other than ``pitch``, or whose motion is not a screw
about a fixed axis, would need more than that (see ``docs/architecture.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .transforms import matmul, norm

__all__ = [
    "JointKind",
    "KINDS",
    "LETTERS",
    "REVOLUTE",
    "PRISMATIC",
    "HELICAL",
    "joint_kind",
    "kind_of_letter",
]


@dataclass(frozen=True)
class JointKind:
    """One kind of one-degree-of-freedom joint: a screw motion about its axis.

    Attributes
    ----------
    name : str
        The model's and the TOML file's word (``Joint.type``).
    letter : str
        Its letter in a joint string (``"RRPH"``), as ``symne verify --joints`` takes it.
    turns : bool
        The angular part ``a`` is 1: the link turns by ``q`` about the axis
        (else ``a = 0``).
    slides : bool
        The linear part ``b`` is non-zero: the link moves ``b q`` along the axis.
    pitched : bool
        ``b`` is the joint's ``pitch`` (metres per radian), not 1.
    unit, effort_unit, effort : str
        Units of ``q`` and of the joint force, and what the force is called.
    urdf : tuple of str
        URDF joint types read as this kind (empty: URDF has none).
    mjcf : str or None
        MuJoCo's joint type (``mjtJoint`` without ``mjJNT_``), or None.
    toolbox : bool
        The Robotics Toolbox has a DH link of this kind (revolute or prismatic).
    """

    name: str
    letter: str
    turns: bool
    slides: bool
    pitched: bool = False
    unit: str = "rad"
    effort_unit: str = "N m"
    effort: str = "torque"
    urdf: tuple[str, ...] = ()
    mjcf: str | None = None
    toolbox: bool = False

    def subspace(self, pitch=None) -> tuple:
        """``(a, b)``: the angular and linear parts of the motion subspace, as exact ints where they are.

        ``pitch`` is the joint's pitch (any number type: float, Fraction, a
        symbol); it is ``b`` of a pitched kind and ignored otherwise.
        """
        a = 1 if self.turns else 0
        if not self.slides:
            return a, 0
        return a, (pitch if self.pitched else 1)

    def weights(self, pitch=None) -> tuple:
        """:meth:`subspace` as the recursion's weights: ``None`` (an exact zero) for a zero part.

        The int 1 of a part that is 1 folds in :mod:`symne.algebra`, so
        revolute and prismatic joints cost only their own terms.
        """
        a, b = self.subspace(pitch)
        return (a if self.turns else None), (b if self.slides else None)

    def motion(self, axis, q: float, pitch=None) -> tuple[np.ndarray, np.ndarray]:
        """The joint's own motion at ``q`` in floats: ``(rotation, translation)`` about/along ``axis``.

        ``axis`` need not be unit length.  The rotation is about the axis by
        ``a q`` (Rodrigues), the translation ``b q`` along it; the two commute.
        """
        axis = np.asarray(axis, dtype=float)
        length = norm(axis)
        if length == 0:  # no direction to move in (the model refuses it on a chain)
            return np.eye(3), np.zeros(3)
        axis = axis / length
        a, b = self.subspace(pitch)
        rotation = np.eye(3)
        if a:
            k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
            rotation = np.eye(3) + math.sin(a * q) * k + (1.0 - math.cos(a * q)) * matmul(k, k)
        return rotation, (float(b) * q) * axis if b else np.zeros(3)

    def pinocchio_model(self, pin, pitch=None):
        """Pinocchio's joint model of this kind along the joint frame's ``z`` axis."""
        if self.turns and self.slides:
            return pin.JointModelHelicalUnaligned(np.array([0.0, 0.0, 1.0]), float(self.subspace(pitch)[1]))
        return pin.JointModelRZ() if self.turns else pin.JointModelPZ()


REVOLUTE = JointKind(
    "revolute", "R", turns=True, slides=False, urdf=("revolute", "continuous"), mjcf="hinge", toolbox=True
)
PRISMATIC = JointKind(
    "prismatic",
    "P",
    turns=False,
    slides=True,
    unit="m",
    effort_unit="N",
    effort="force",
    urdf=("prismatic",),
    mjcf="slide",
    toolbox=True,
)
# URDF and MJCF have no helical joint; the Robotics Toolbox's DH links neither.
HELICAL = JointKind("helical", "H", turns=True, slides=True, pitched=True)

#: Every kind by its name, in the order messages list them.
KINDS: dict[str, JointKind] = {k.name: k for k in (REVOLUTE, PRISMATIC, HELICAL)}
#: Every kind by its letter.
LETTERS: dict[str, JointKind] = {k.letter: k for k in KINDS.values()}


def joint_kind(name: str) -> JointKind:
    """The kind named ``name`` (``KeyError`` if there is none; the model validates names first)."""
    return KINDS[name]


def kind_of_letter(letter: str) -> JointKind:
    """The kind of a joint-string letter (``"R"``, ``"P"``, ``"H"``)."""
    return LETTERS[letter]


def letters_help() -> str:
    """``"R (revolute), P (prismatic) and H (helical)"``, for messages."""
    parts = [f"{k.letter} ({k.name})" for k in KINDS.values()]
    return ", ".join(parts[:-1]) + " and " + parts[-1]
