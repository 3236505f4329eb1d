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


def _spatial_polarization(robot, q, qd, b, c):
    """``C`` from composite bodies with the link tensor ``B = -(1-b) I v x + (1-c) v x* I + c X(I v)``.

    An experiment, with 6x6 NumPy matrices of its own: ``b = c = 1/2`` is the Christoffel tensor of
    symne.composite; the test below asks whether any other choice gives a bit variant's ``C*``.
    """

    def cross_m(v):  # v x (motion)
        w, u = skew(v[:3]), skew(v[3:])
        return np.block([[w, np.zeros((3, 3))], [u, w]])

    def cross_f(v):  # v x* (force) = -(v x)^T
        return -cross_m(v).T

    def bar(h):  # X(h) u = u x* h
        return np.column_stack([cross_f(e) @ h for e in np.eye(6)])

    def skew(x):
        return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])

    def vec(x):
        return np.array([0.0 if e is None else e for e in x])

    links = link_terms(chain_constants(robot), list(q), list(np.cos(q)), list(np.sin(q)))
    n = robot.dof
    world, point, v = np.eye(3), np.zeros(3), np.zeros(6)
    motions, velocities, inertias = [], [], []
    for i, link in enumerate(links):
        if i > 0 and link.rotation is not None:
            world = world @ np.array([[0.0 if x is None else x for x in row] for row in link.rotation]).T
        z = world @ vec(link.axis)
        spin, slide = link.spin or 0, link.slide or 0
        s = np.concatenate([spin * z, slide * z + spin * np.cross(point, z)])
        v = v + s * qd[i]
        com = point + world @ vec(link.to_com)
        m = link.mass or 0.0
        ic = world @ np.array([[0.0 if x is None else x for x in row] for row in link.inertia]) @ world.T
        k = skew(com)
        inertias.append(np.block([[ic - m * k @ k, m * k], [-m * k, m * np.eye(3)]]))
        motions.append(s)
        velocities.append(v.copy())
        point = point + world @ vec(link.to_next)
    tensors = [
        -(1 - b) * i_ @ cross_m(v_) + (1 - c) * cross_f(v_) @ i_ + c * bar(i_ @ v_)
        for i_, v_ in zip(inertias, velocities, strict=True)
    ]
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            m_ = max(i, j)
            ic, bc = sum(inertias[m_:]), sum(tensors[m_:])
            out[i, j] = motions[i] @ (bc @ motions[j] + ic @ cross_m(velocities[j]) @ motions[j])
    return out


def test_only_the_christoffel_c_has_a_spatial_composite_form():
    """Of the tensors B(b, c), b and c in {0, 1/2, 1}, only b = c = 1/2 gives an NE* C*: the Christoffel one.

    Why composite bodies serve the Christoffel C and not the paper's bit variants, which choose
    factors of point accelerations (docs/codegen.md); a spatial dense chain, since planar ones make
    all variants coincide.
    """
    robot = symne.load_robot(ROOT / "benchmarks" / "data" / "dense7.urdf")
    rng = np.random.default_rng(2)
    q, qd = rng.uniform(-2, 2, robot.dof), rng.uniform(-2, 2, robot.dof)
    forms = {(b, c): _spatial_polarization(robot, q, qd, b, c) for b in (0, 0.5, 1) for c in (0, 0.5, 1)}
    for variant in [*map(str, symne.Variant.all()), "christoffel"]:
        want = symne.coriolis_matrix(robot, q, qd, variant=variant)
        matches = [bc for bc, got in forms.items() if np.abs(got - want).max() <= 1e-9 * np.abs(want).max()]
        assert matches == ([(0.5, 0.5)] if variant == "christoffel" else []), variant
