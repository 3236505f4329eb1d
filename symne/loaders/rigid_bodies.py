"""Lumping rigidly attached bodies into one: mass, centre of mass, inertia.

A URDF link hung on its parent by a fixed joint moves with the parent, so the
two are one rigid body.  Its inertia is rotated into the parent's axes and
moved to the common centre of mass by the parallel-axis theorem.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..transforms import matmul

__all__ = ["Body", "lump"]


@dataclass(frozen=True)
class Body:
    """A rigid body: mass, centre of mass and inertia about it, in one frame's axes."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def moved(self, rotation: np.ndarray, translation: np.ndarray) -> Body:
        """The same body seen from a frame in which this body's frame sits at ``(rotation, translation)``."""
        return Body(
            mass=self.mass,
            com=matmul(rotation, self.com) + translation,
            inertia=matmul(matmul(rotation, self.inertia), rotation.T),
        )


def lump(bodies) -> Body:
    """One body equivalent to several rigidly joined ones (all given in the same frame).

    ``I = sum_k I_k + m_k (|d_k|^2 E - d_k d_k^T)`` with ``d_k`` the offset of
    body ``k``'s centre of mass from the common one.  Massless bodies add
    their rotational inertia only.
    """
    bodies = list(bodies)
    if not bodies:
        raise ValueError("lump: expected at least one body")
    mass = sum(b.mass for b in bodies)
    if mass > 0:
        com = sum(b.mass * b.com for b in bodies) / mass
    else:
        com = np.zeros(3)
    inertia = np.zeros((3, 3))
    for b in bodies:
        d = b.com - com
        inertia += b.inertia + b.mass * (float(matmul(d, d)) * np.eye(3) - np.outer(d, d))
    return Body(mass=float(mass), com=com, inertia=0.5 * (inertia + inertia.T))
