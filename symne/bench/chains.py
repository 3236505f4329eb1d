"""Deterministic random spatial robots for ``symne bench --dof N``.

Benchmarks over N need one robot per N that is generic (no parallel or
intersecting axes by accident, no zero masses or inertia products that would
let a closed form simplify) and the same on every run, so timings from two
machines or two commits compare the same arithmetic.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..errors import ArgumentError
from ..model import DH, Inertia, Joint, Link, Robot

__all__ = ["parse_dofs", "random_dh_robot"]


def _box_inertia(mass: float, dims) -> Inertia:
    """Principal inertia of a solid box: always positive and inside the triangle inequality."""
    x, y, z = dims
    return Inertia(
        ixx=mass * (y * y + z * z) / 12.0,
        iyy=mass * (x * x + z * z) / 12.0,
        izz=mass * (x * x + y * y) / 12.0,
    )


def random_dh_robot(dof: int, seed: int = 0) -> Robot:
    """A seeded random revolute chain with standard DH rows and valid inertias.

    Parameters
    ----------
    dof : int
        Number of revolute joints (at least 1).
    seed : int
        Together with ``dof`` fixes the robot: the same pair always gives the
        same robot (and fingerprint).

    Returns
    -------
    Robot
        Named ``"random<dof>r"`` (plus ``"_s<seed>"`` for a non-zero seed).
        Twists ``alpha`` stay away from 0 and pi so consecutive axes are
        skew (a spatial chain); link lengths ``a`` and offsets ``d`` are
        0.05-0.4 m; masses 0.5-5 kg with the centre of mass off every axis;
        inertias are boxes turned by a random roll-pitch-yaw, so all six
        inertia fields are non-zero; each joint has a geared rotor like the
        LWR-III's.
    """
    if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
        raise ArgumentError(f"dof: expected a positive integer, got {dof!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ArgumentError(f"seed: expected a non-negative integer, got {seed!r}")
    rng = np.random.default_rng([seed, dof])
    joints = []
    for i in range(1, dof + 1):
        sign = 1.0 if rng.random() < 0.5 else -1.0
        alpha = sign * rng.uniform(0.25 * math.pi, 0.75 * math.pi)
        mass = float(rng.uniform(0.5, 5.0))
        link = Link(
            name=f"link{i}",
            mass=mass,
            com=tuple(float(v) for v in rng.uniform(-0.15, 0.15, size=3)),
            inertia=_box_inertia(mass, rng.uniform(0.05, 0.3, size=3)),
            inertia_rpy=tuple(float(v) for v in rng.uniform(-math.pi, math.pi, size=3)),
        )
        joints.append(
            Joint(
                name=f"joint{i}",
                type="revolute",
                placement=DH(
                    alpha=float(alpha),
                    a=float(rng.uniform(0.05, 0.4)),
                    d=float(rng.uniform(0.05, 0.4)),
                    theta=float(rng.uniform(-math.pi, math.pi)),
                ),
                link=link,
                rotor_inertia=float(rng.uniform(1e-5, 1e-4)),
                gear_ratio=float(rng.uniform(50.0, 160.0)),
            )
        )
    name = f"random{dof}r" + (f"_s{seed}" if seed else "")
    return Robot(
        name=name,
        joints=joints,
        description=f"symne bench: random spatial revolute chain, dof={dof}, seed={seed}",
    )


_DOF_ITEM = re.compile(r"^\s*(\d+)\s*(?:-\s*(\d+)\s*)?$")
MAX_DOF = 200


def parse_dofs(text: str) -> list[int]:
    """``"7"``, ``"2-12"``, ``"20,50"`` or ``"2-12,20,50"`` -> sorted distinct chain lengths.

    Raises
    ------
    ValueError
        With a one-line message saying what was expected.
    """
    dofs: set[int] = set()
    for item in text.split(","):
        m = _DOF_ITEM.match(item)
        if not m:
            raise ArgumentError(f"--dof: expected N, A-B or a comma-separated list of them, got {text!r}")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) else lo
        if lo > hi:
            raise ArgumentError(f"--dof: range {item.strip()!r} runs backwards")
        if lo < 1 or hi > MAX_DOF:
            raise ArgumentError(f"--dof: expected joint counts from 1 to {MAX_DOF}, got {item.strip()!r}")
        dofs.update(range(lo, hi + 1))
    return sorted(dofs)
