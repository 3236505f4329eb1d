"""symne against the Robotics Toolbox's ``DHRobot``: a third implementation of the DH conventions.

The toolbox builds its own link transforms from DH rows (standard and
modified) and runs its own recursive Newton-Euler (with ``G^2 Jm`` rotor
inertia), so a mistake in symne's DH placement (say ``a`` not rotated by
``theta``) or its inertia handling shows up here.  Robots: DH robots drawn
by hypothesis, the built-ins from their TOML files (read with ``tomllib``),
and the toolbox's own Puma 560 model.

Gravity stays vertical here (``(0, 0, -9.81)``): with a prismatic first joint
and a horizontal gravity component the toolbox's ``rne`` (1.5.0) disagrees
with symne, with Pinocchio and with the Lagrangian of
``reference_models``, which all agree with each other; vertical gravity is
the toolbox's convention and tests/test_pinocchio.py covers tilted gravity.
Modified rows stay revolute: for a prismatic modified row the toolbox's
inertia matrix is not even symmetric (its first row holds only the rotor
term); tests/test_pinocchio.py and tests/test_lagrangian.py cover those rows.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import random_state, rel_err, spatial_robots
from hypothesis import given
from reference_models import raw_from_robot, raw_from_toml, rtb_reference

import symne
import symne.robots

rtb = pytest.importorskip("roboticstoolbox")

TOL = 1e-10
ROBOT_FILES = Path(symne.robots.__file__).parent


def assert_agree(robot, toolbox, state):
    q, qd, qdd = state["q"], state["qd"], state["qdd"]
    assert rel_err(symne.mass_matrix(robot, q), toolbox.inertia(q)) < TOL
    assert rel_err(symne.gravity_torques(robot, q), toolbox.gravload(q)) < TOL
    c = toolbox.rne(q, qd, np.zeros_like(q), gravity=[0.0, 0.0, 0.0])
    assert np.linalg.norm(c) > 0
    assert rel_err(symne.coriolis_vector(robot, q, qd), c) < TOL
    assert rel_err(symne.rnea(robot, q, qd, qdd), toolbox.rne(q, qd, qdd)) < TOL


@given(case=spatial_robots(max_dof=6, placements=("dh",)))
def test_random_dh_robots_agree_with_the_toolbox(case):
    robot, rng = case
    robot = replace(robot, gravity=(0.0, 0.0, -9.81))
    assert_agree(robot, rtb_reference(raw_from_robot(robot)), random_state(rng, robot))


@given(case=spatial_robots(max_dof=6, placements=("mdh",), prismatic=False))
def test_random_modified_dh_robots_agree_with_the_toolbox(case):
    robot, rng = case
    robot = replace(robot, gravity=(0.0, 0.0, -9.81))
    assert_agree(robot, rtb_reference(raw_from_robot(robot)), random_state(rng, robot))


@pytest.mark.parametrize("name", ["lwr3", "puma560", "stanford", "planar2r"])
def test_built_in_robots_agree_with_the_toolbox(name):
    robot = symne.load_robot(name)
    toolbox = rtb_reference(raw_from_toml(ROBOT_FILES / f"{name}.toml"))
    rng = np.random.default_rng(sum(map(ord, name)) + 2)
    for _ in range(3):
        assert_agree(robot, toolbox, random_state(rng, robot))


@pytest.fixture(scope="module")
def toolbox_puma():
    """The toolbox's own Puma 560, without friction, and symne's."""
    return rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=True), symne.load_robot("puma560")


def test_puma560_is_the_toolboxs_puma560(toolbox_puma):
    # Every number but the three inertias the robot file documents as raised,
    # and d1 (0.672 here, 0.67183 in toolbox 1.5.0): a shift of the whole arm
    # along joint 1's vertical axis, which changes no joint torque.
    theirs, ours = toolbox_puma
    assert ours.dof == theirs.n
    for k, (link, joint) in enumerate(zip(theirs.links, ours.joints, strict=True)):
        p = joint.placement
        assert not p.modified and not link.mdh
        assert (p.alpha, p.a, p.theta) == pytest.approx((link.alpha, link.a, link.offset))
        assert p.d == pytest.approx(link.d, abs=1e-3 if k == 0 else 1e-12)
        assert joint.link.mass == pytest.approx(link.m)
        assert joint.link.com == pytest.approx(tuple(link.r))
        assert joint.rotor_inertia == pytest.approx(link.Jm) and joint.gear_ratio == pytest.approx(link.G)
        i = joint.link.inertia
        mine = np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])
        differs = np.abs(mine - link.I) > 1e-12
        expected = {0: {(0, 0), (2, 2)}, 2: {(2, 2)}}.get(k, set())
        assert {(int(r), int(c)) for r, c in np.argwhere(differs)} == expected, k


def test_puma560_dynamics_equal_the_toolboxs_with_the_documented_inertias(toolbox_puma):
    theirs, ours = toolbox_puma
    for k in (0, 2):  # the raised moments of puma560.toml
        i = ours.joints[k].link.inertia
        theirs.links[k].I = np.diag([i.ixx, i.iyy, i.izz])
    theirs.gravity = np.asarray(ours.gravity)
    rng = np.random.default_rng(560)
    for _ in range(3):
        assert_agree(ours, theirs, random_state(rng, ours))
