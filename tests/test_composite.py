"""Composite bodies (symne.composite) against the N sweeps of the one recursion they evaluate.

``christoffel_and_mass`` must give the Christoffel ``C`` (every weight 1/2, N sweeps of
``ne_star_sweep``) and ``M`` (N sweeps ``NE_0(q, 0, e_j)``, rotors included) on every kind of chain, one
state and a batch; the generated code that prints it is checked in test_codegen_numeric and
test_codegen_looped, and against Pinocchio through the numeric API in test_pinocchio.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from conftest import random_robot

import symne
from symne.composite import christoffel_and_mass
from symne.link_terms import chain_constants, link_terms

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent


def _robots():
    rng = np.random.default_rng(7)
    yield from (symne.load_robot(name) for name in ("lwr3", "puma560", "stanford"))
    yield symne.load_robot(ROOT / "tests" / "data" / "arm_fixed_offsets.urdf")
    yield symne.load_robot(ROOT / "tests" / "data" / "helical_arm.toml")
    yield symne.load_robot(ROOT / "benchmarks" / "data" / "dense7.urdf")
    for dof in (1, 2, 5, 9):
        yield random_robot(rng, dof, helical=dof == 5)


ROBOTS = list(_robots())


def _dense(matrix, shape):
    return np.array([[np.broadcast_to(0.0 if x is None else x, shape) for x in row] for row in matrix])


@pytest.mark.parametrize("robot", ROBOTS, ids=[r.name for r in ROBOTS])
@pytest.mark.parametrize("batch", [(), (6,)], ids=["single", "batch"])
def test_composite_bodies_equal_the_sweeps(robot, batch):
    rng = np.random.default_rng(robot.dof)
    q = rng.uniform(-2, 2, size=(robot.dof,) + batch)
    qd = rng.uniform(-2, 2, size=(robot.dof,) + batch)
    links = link_terms(chain_constants(robot), list(q), list(np.cos(q)), list(np.sin(q)))
    c, m = christoffel_and_mass(links, list(qd))
    c, m = _dense(c, batch), _dense(m, batch)
    # (N, N, *batch) -> (*batch, N, N), as the numeric API returns them
    c, m = np.moveaxis(c, (0, 1), (-2, -1)), np.moveaxis(m, (0, 1), (-2, -1))
    qb, qdb = np.moveaxis(q, 0, -1), np.moveaxis(qd, 0, -1)
    want_c = symne.coriolis_matrix(robot, qb, qdb, variant="christoffel")
    want_m = symne.mass_matrix(robot, qb)
    scale = 1.0 + np.abs(want_c).max()
    assert np.abs(c - want_c).max() <= 1e-12 * scale
    assert np.abs(m - want_m).max() <= 1e-12 * (1.0 + np.abs(want_m).max())
    # And it is a skew-consistent factorization of this M: Mdot = C + C^T.
    mdot = symne.mass_matrix_derivative(robot, qb, qdb)
    assert np.abs(mdot - c - np.swapaxes(c, -1, -2)).max() <= 1e-11 * scale


def test_composite_bodies_are_exact_in_exact_scalars():
    """On rationals (a rational point of each unit circle) the Christoffel C is torsion-free exactly."""
    robot = random_robot(np.random.default_rng(3), 4, prismatic=False, rotors=False)
    from symne.verify.robot_chain import exact_constants

    constants = exact_constants(robot).joints
    q = [Fraction(k, 7) for k in range(1, 5)]
    cos = [(1 - t * t) / (1 + t * t) for t in q]  # cos and sin of 2 atan(t): rational
    sin = [2 * t / (1 + t * t) for t in q]
    links = link_terms(constants, q, cos, sin, convert=lambda x: x)
    qd = [Fraction(3, 2), Fraction(-1, 3), Fraction(2, 5), Fraction(5, 4)]
    v = [Fraction(1, 9), Fraction(4, 3), Fraction(-2, 7), Fraction(1, 2)]
    c_qd, _ = christoffel_and_mass(links, qd, constant=lambda x: x)
    c_v, _ = christoffel_and_mass(links, v, constant=lambda x: x)

    def apply(c, x):
        return [sum((e or 0) * xi for e, xi in zip(row, x, strict=True)) for row in c]

    assert apply(c_qd, v) == apply(c_v, qd)  # C(qd) v = C(v) qd, exactly: torsion-free
    assert any(apply(c_qd, v))  # and not trivially zero
