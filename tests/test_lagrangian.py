"""symne against the Lagrangian: an oracle that is not Newton-Euler at all.

``tests/reference_models.py`` rebuilds each robot from its raw data (DH rows,
origins, masses, centres of mass, named inertia fields, rotors), with its own
textbook forward kinematics, and derives the dynamics from the energies alone:
``T = 1/2 sum (m v_c.v_c + w.I w) + 1/2 sum G^2 J_m qd^2`` with link
velocities by differentiating positions and rotations (dual numbers), ``V``
from the centres of mass, ``M = d2T/dqd2``, ``g = dV/dq`` and ``c`` from the
Euler-Lagrange equations.  No line of symne's kinematics or recursion runs on
the reference side, so a wrong moment equation, a dropped rotor term, a
misplaced centre of mass or a mis-rotated inertia shows up here even where
symne's identities (which run ``ne_star_sweep`` on both sides) still hold.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import random_robot, random_state, rel_err, robots, spatial_robots
from hypothesis import find, given, settings
from reference_models import lagrangian_terms, raw_from_robot, raw_from_toml

import symne
import symne.robots
from symne import Robot, Variant

TOL = 1e-10
ROBOTS = ["lwr3", "puma560", "stanford", "planar2r"]
ROBOT_FILES = Path(symne.robots.__file__).parent


def symne_terms(robot, q, qd):
    return {
        "M": symne.mass_matrix(robot, q),
        "g": symne.gravity_torques(robot, q),
        "c": symne.coriolis_vector(robot, q, qd),
        "Mdot": symne.mass_matrix_derivative(robot, q, qd),
        "C^T qd": symne.coriolis_transpose_qd(robot, q, qd, method="dual"),
        "C^T qd (sweeps 0001)": symne.coriolis_transpose_qd(robot, q, qd, method="sweeps", variant="0001"),
        "C^T qd (sweeps 1110)": symne.coriolis_transpose_qd(robot, q, qd, method="sweeps", variant="1110"),
    }


def assert_lagrangian_agrees(robot, raw, state):
    q, qd = state["q"], state["qd"]
    reference = lagrangian_terms(raw, q, qd)
    assert np.linalg.norm(reference["c"]) > 0 and np.linalg.norm(reference["Mdot"]) > 0
    ours = symne_terms(robot, q, qd)
    for name, value in ours.items():
        assert rel_err(value, reference[name.split(" (")[0]]) < TOL, name
    # The two skew-consistent factorizations, against the Lagrangian's Mdot.
    for v in ("0001", "1110"):
        cmat = symne.coriolis_matrix(robot, q, qd, variant=v)
        assert rel_err(cmat @ qd, reference["c"]) < TOL, v
        assert rel_err(cmat.T @ qd, reference["C^T qd"]) < TOL, v
        assert np.max(np.abs(reference["Mdot"] - cmat - cmat.T)) < TOL * np.max(np.abs(reference["Mdot"])), v
    # And the whole inverse dynamics: tau = M qdd + c + g.
    expected = reference["M"] @ state["qdd"] + reference["c"] + reference["g"]
    assert rel_err(symne.rnea(robot, q, qd, state["qdd"]), expected) < TOL


@given(spatial_robots(max_dof=6))
def test_random_spatial_robots_agree_with_the_lagrangian(case):
    robot, rng = case
    assert_lagrangian_agrees(robot, raw_from_robot(robot), random_state(rng, robot))


@pytest.mark.slow
@settings(max_examples=150)
@given(spatial_robots(max_dof=7))
def test_many_random_spatial_robots_agree_with_the_lagrangian(case):
    robot, rng = case
    assert_lagrangian_agrees(robot, raw_from_robot(robot), random_state(rng, robot))


@pytest.mark.parametrize("name", ROBOTS)
def test_built_in_robots_agree_with_the_lagrangian_of_their_robot_file(name):
    # The reference reads the TOML file with tomllib, not with symne's loader.
    robot = symne.load_robot(name)
    raw = raw_from_toml(ROBOT_FILES / f"{name}.toml")
    rng = np.random.default_rng(sum(map(ord, name)) + 1)
    for _ in range(2):
        assert_lagrangian_agrees(robot, raw, random_state(rng, robot))


def test_the_other_variants_miss_the_lagrangians_mdot():
    # Not only do 0001 and 1110 pass: on a 4-joint spatial chain every other
    # variant visibly breaks Mdot = C + C^T against the independent Mdot.
    rng = np.random.default_rng(4)
    robot = random_robot(rng, 4, prismatic=False)
    s = random_state(rng, robot)
    mdot = lagrangian_terms(raw_from_robot(robot), s["q"], s["qd"])["Mdot"]
    for v in Variant.all():
        cmat = symne.coriolis_matrix(robot, s["q"], s["qd"], variant=v)
        residual = rel_err(cmat + cmat.T, mdot)
        assert (residual < TOL) == (str(v) in ("0001", "1110")), (v, residual)


def test_rotors_enter_the_lagrangian_as_symne_reflects_them():
    # A chain whose rotors carry most of M's diagonal: dropping or mis-scaling
    # the rotor term cannot hide in round-off.
    base = random_robot(np.random.default_rng(8), 3)
    robot = Robot(
        "heavy_rotors",
        [replace(j, rotor_inertia=4e-4, gear_ratio=-(100.0 + 20 * k)) for k, j in enumerate(base.joints)],
        gravity=base.gravity,
    )
    raw = raw_from_robot(robot)
    q = np.array([0.4, -0.7, 0.2])
    m = lagrangian_terms(raw, q, np.zeros(3))["M"]
    reflected = np.array([j.gear_ratio**2 * j.rotor_inertia for j in robot.joints])
    assert np.all(reflected > 0.1 * np.diag(m))
    assert rel_err(symne.mass_matrix(robot, q), m) < TOL


# --- the strategies themselves -------------------------------------------------------


@pytest.mark.slow  # shrinking builds and validates a few thousand robots (about 2 minutes)
def test_drawn_robots_shrink_to_a_minimal_chain():
    # The property "has a prismatic joint and four joints or more" fails first
    # on some large chain; hypothesis shrinks it to four joints, one prismatic,
    # with every number at the simple end of its range.
    robot = find(robots(), lambda r: r.dof >= 4 and "P" in r.joint_types)
    assert robot.dof == 4
    assert robot.joint_types.count("P") == 1


@given(robots(max_dof=4))
def test_drawn_inertias_are_physical(robot):
    for joint in robot.joints:
        moments = np.linalg.eigvalsh(joint.link.inertia.matrix())
        assert moments[0] > 0
        assert moments[2] <= moments[0] + moments[1] + 1e-12
        assert np.min(np.diff(moments)) > 1e-4 * moments[2]  # no two alike: w x (I w) is generic
