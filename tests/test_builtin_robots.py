"""The built-in robots load and carry the numbers their files document."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import rel_err

import symne
from symne import robots
from symne.model import DH, Inertia

PI = math.pi


def test_available_lists_the_shipped_files():
    assert robots.available() == ["lwr3", "planar2r", "puma560", "stanford"]
    for name in robots.available():
        assert robots.path(name).name == f"{name}.toml"
        robot = symne.load_robot(name)
        assert robot.name == name
        assert robot.source.endswith(f"{name}.toml")
        assert robot.description


def test_unknown_builtin_lists_the_builtins():
    with pytest.raises(symne.RobotModelError) as err:
        robots.path("lwr4")
    message = str(err.value)
    assert "unknown robot 'lwr4'" in message
    assert "lwr3, planar2r, puma560, stanford" in message
    assert "\n" not in message


def _dh_rows(robot):
    return [(j.placement.alpha, j.placement.a, j.placement.d, j.placement.theta) for j in robot.joints]


# --- lwr3: the paper's Table I ------------------------------------------------------

L = 0.2  # d3 = 2L = 0.40 m, the real LWR's shoulder-to-elbow length
A7 = 0.078
RADIUS = 0.06


def test_lwr3_is_table_one_of_the_paper():
    robot = symne.load_robot("lwr3")
    assert robot.dof == 7 and robot.joint_types == "RRRRRRR"
    assert all(isinstance(j.placement, DH) and not j.placement.modified for j in robot.joints)
    alpha = [PI / 2, -PI / 2, PI / 2, -PI / 2, -PI / 2, PI / 2, 0.0]
    a = [0, 0, 0, 0, 0, 0, A7]
    d = [L, 0, 2 * L, 0, 2 * L, 0, 0]
    assert _dh_rows(robot) == [
        (al, float(ai), float(di), 0.0) for al, ai, di in zip(alpha, a, d, strict=True)
    ]
    assert robot.gravity == (0.0, 0.0, -9.81)


def _cylinder(mass, length, axis):
    axial = mass * RADIUS**2 / 2
    transverse = mass * (3 * RADIUS**2 + length**2) / 12
    moments = [transverse] * 3
    moments["xyz".index(axis)] = axial
    return moments


def test_lwr3_masses_centres_and_inertias_follow_the_stated_bodies():
    robot = symne.load_robot("lwr3")
    masses = [4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3]
    assert [j.link.mass for j in robot.joints] == masses
    assert robot.total_mass == pytest.approx(17.5, abs=1e-12)
    coms = [
        (0, -L / 2, 0),
        (0, 0, L / 2),
        (0, -L / 2, 0),
        (0, 0, L / 2),
        (0, L / 2, 0),
        (0, 0, 0),
        (-A7 / 2, 0, 0),
    ]
    shapes = [
        _cylinder(4.0, L, "y"),
        _cylinder(4.0, L, "z"),
        _cylinder(3.0, L, "y"),
        _cylinder(2.7, L, "z"),
        _cylinder(1.7, L, "y"),
        [2 * 1.8 * RADIUS**2 / 5] * 3,
        _cylinder(0.3, A7, "x"),
    ]
    for joint, com, moments in zip(robot.joints, coms, shapes, strict=True):
        link = joint.link
        assert np.allclose(link.com, com, rtol=0, atol=1e-15), link.name
        assert (link.inertia.ixy, link.inertia.ixz, link.inertia.iyz) == (0.0, 0.0, 0.0)
        assert link.inertia_rpy == (0.0, 0.0, 0.0)
        got = [link.inertia.ixx, link.inertia.iyy, link.inertia.izz]
        assert rel_err(got, moments) < 1e-15, link.name
        assert joint.reflected_inertia == 0.0


def _dh_frames(robot, q):
    """World poses of the standard-DH link frames, written out here (independent of symne.link_terms)."""
    from symne.transforms import homogeneous, rot_x, rot_z

    frames, t = [np.eye(4)], np.eye(4)
    for joint, qi in zip(robot.joints, q, strict=True):
        p = joint.placement
        t = t @ homogeneous(rot_z(p.theta + qi), [0, 0, p.d]) @ homogeneous(rot_x(p.alpha), [p.a, 0, 0])
        frames.append(t)
    return frames


def test_lwr3_centres_of_mass_lie_where_the_file_says():
    # The file's body model: link 1 is the base-to-shoulder column, links 2 and 3 the two halves of the
    # upper arm, 4 and 5 of the forearm, link 6 a ball at the wrist centre, link 7 the flange segment.
    robot = symne.load_robot("lwr3")
    q = np.random.default_rng(8).uniform(-PI, PI, 7)
    frames = _dh_frames(robot, q)
    origin = [f[:3, 3] for f in frames]
    com = [f[:3, :3] @ np.array(j.link.com) + f[:3, 3] for f, j in zip(frames[1:], robot.joints, strict=True)]
    shoulder, elbow, wrist = origin[1], origin[3], origin[5]
    assert (
        np.allclose(origin[2], shoulder) and np.allclose(origin[4], elbow) and np.allclose(origin[6], wrist)
    )

    def along(a, b, s):
        return a + s * (b - a)

    expected = [
        along(origin[0], shoulder, 0.5),
        along(shoulder, elbow, 0.25),
        along(shoulder, elbow, 0.75),
        along(elbow, wrist, 0.25),
        along(elbow, wrist, 0.75),
        wrist,
        along(wrist, origin[7], 0.5),
    ]
    for i, (got, want) in enumerate(zip(com, expected, strict=True), start=1):
        assert np.allclose(got, want, rtol=0, atol=1e-14), f"link {i}"
    # Each cylinder's axial moment m r^2 / 2 is about its segment's direction, seen in the link frame.
    segments = {1: (origin[0], shoulder), 2: (shoulder, elbow), 3: (shoulder, elbow), 4: (elbow, wrist)}
    segments.update({5: (elbow, wrist), 7: (wrist, origin[7])})
    for i, (a, b) in segments.items():
        direction = frames[i][:3, :3].T @ (b - a) / np.linalg.norm(b - a)
        link = robot.joints[i - 1].link
        axial = direction @ link.inertia.matrix() @ direction
        assert axial == pytest.approx(link.mass * RADIUS**2 / 2, rel=1e-12), f"link {i}"
    assert np.linalg.norm(elbow - shoulder) == pytest.approx(2 * L)
    assert np.linalg.norm(origin[7] - wrist) == pytest.approx(A7)


def test_lwr3_mass_matrix_is_positive_definite_without_rotors():
    robot = symne.load_robot("lwr3")
    rng = np.random.default_rng(7)
    for q in rng.uniform(-PI, PI, (20, 7)):
        m = symne.mass_matrix(robot, q)
        assert np.allclose(m, m.T, rtol=0, atol=1e-15)
        assert np.linalg.eigvalsh(m)[0] > 1e-5


# --- puma560: Armstrong/Corke as in the Robotics Toolbox ------------------------------

# The toolbox's numbers (roboticstoolbox/models/DH/Puma560.py), written out independently of the file:
# d, a, alpha, (Ixx, Iyy, Izz), r, m, Jm, G
PUMA_RTB = [
    (0.672, 0.0, PI / 2, (0.0, 0.35, 0.0), (0, 0, 0), 0.0, 200e-6, -62.6111),
    (0.0, 0.4318, 0.0, (0.13, 0.524, 0.539), (-0.3638, 0.006, 0.2275), 17.4, 200e-6, 107.815),
    (0.15005, 0.0203, -PI / 2, (0.066, 0.086, 0.0125), (-0.0203, -0.0141, 0.070), 4.8, 200e-6, -53.7063),
    (0.4318, 0.0, PI / 2, (1.8e-3, 1.3e-3, 1.8e-3), (0, 0.019, 0), 0.82, 33e-6, 76.0364),
    (0.0, 0.0, -PI / 2, (0.3e-3, 0.4e-3, 0.3e-3), (0, 0, 0), 0.34, 33e-6, 71.923),
    (0.0, 0.0, 0.0, (0.15e-3, 0.15e-3, 0.04e-3), (0, 0, 0.032), 0.09, 33e-6, 76.686),
]
# The two documented changes: link 1 Ixx, Izz (no effect, tested below) and link 3 Izz.
PUMA_CHANGED = {(0, "ixx"): 0.175, (0, "izz"): 0.175, (2, "izz"): 0.02}


def test_puma560_has_the_toolbox_numbers_except_the_documented_changes():
    robot = symne.load_robot("puma560")
    assert robot.dof == 6 and robot.joint_types == "RRRRRR"
    for i, (joint, row) in enumerate(zip(robot.joints, PUMA_RTB, strict=True)):
        d, a, alpha, moments, r, m, jm, g = row
        p = joint.placement
        assert (p.d, p.a, p.alpha, p.theta, p.modified) == (d, a, alpha, 0.0, False)
        assert joint.link.com == tuple(float(x) for x in r)
        assert joint.link.mass == m
        assert (joint.rotor_inertia, joint.gear_ratio) == (jm, g)
        for name, value in zip(("ixx", "iyy", "izz"), moments, strict=True):
            expected = PUMA_CHANGED.get((i, name), value)
            assert getattr(joint.link.inertia, name) == expected, (i, name)


def _with_inertia(robot, index, **moments):
    joints = list(robot.joints)
    link = joints[index].link
    joints[index] = dataclasses.replace(
        joints[index], link=dataclasses.replace(link, inertia=dataclasses.replace(link.inertia, **moments))
    )
    return dataclasses.replace(robot, joints=tuple(joints))


@pytest.mark.parametrize("ixx, izz", [(0.175, 0.5), (0.3, 0.2), (2.0, 2.0)])
def test_puma560_link1_moments_off_its_axis_do_not_enter_the_dynamics(ixx, izz):
    robot = symne.load_robot("puma560")
    varied = _with_inertia(robot, 0, ixx=ixx, izz=izz)
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.uniform(-2, 2, (3, 16, 6))
    assert rel_err(symne.mass_matrix(varied, q), symne.mass_matrix(robot, q)) < 1e-14
    assert rel_err(symne.coriolis_vector(varied, q, qd), symne.coriolis_vector(robot, q, qd)) < 1e-13
    assert rel_err(symne.gravity_torques(varied, q), symne.gravity_torques(robot, q)) < 1e-14
    assert rel_err(symne.rnea(varied, q, qd, qdd), symne.rnea(robot, q, qd, qdd)) < 1e-13


def test_puma560_link1_moment_about_its_axis_does_enter():
    # The check above could not fail if no inertia of link 1 mattered; Iyy must.
    robot = symne.load_robot("puma560")
    varied = _with_inertia(robot, 0, iyy=0.3)
    q = np.random.default_rng(4).uniform(-2, 2, (4, 6))
    diff = symne.mass_matrix(robot, q) - symne.mass_matrix(varied, q)
    assert np.allclose(diff[:, 0, 0], 0.05, rtol=1e-12)


def test_puma560_reflected_rotor_inertias_are_on_the_diagonal():
    robot = symne.load_robot("puma560")
    bare = dataclasses.replace(
        robot, joints=tuple(dataclasses.replace(j, rotor_inertia=0.0) for j in robot.joints)
    )
    q = np.random.default_rng(5).uniform(-2, 2, 6)
    expected = np.diag([g**2 * jm for *_, jm, g in PUMA_RTB])
    assert rel_err(symne.mass_matrix(robot, q) - symne.mass_matrix(bare, q), expected) < 1e-12


# --- stanford: RRPRRR ---------------------------------------------------------------

# mdl_stanford.m: theta, d, a, alpha, (Ixx, Iyy, Izz), r, m, Jm
STANFORD_RTB = [
    (0.0, 0.412, 0.0, -PI / 2, (0.276, 0.255, 0.071), (0, 0.0175, -0.1105), 9.29, 0.953),
    (0.0, 0.154, 0.0, PI / 2, (0.108, 0.018, 0.100), (0, -1.054, 0), 5.01, 2.193),
    (-PI / 2, 0.0, 0.0, 0.0, (2.51, 2.51, 0.006), (0, 0, -6.447), 4.25, 0.782),
    (0.0, 0.0, 0.0, -PI / 2, (0.002, 0.001, 0.001), (0, 0.092, -0.054), 1.08, 0.106),
    (0.0, 0.0, 0.0, PI / 2, (0.003, 0.0004, 0.0), (0, 0.566, 0.003), 0.630, 0.097),
    (0.0, 0.263, 0.0, 0.0, (0.013, 0.013, 0.0003), (0, 0, 1.554), 0.51, 0.020),
]


def test_stanford_has_the_toolbox_numbers_and_a_prismatic_third_joint():
    robot = symne.load_robot("stanford")
    assert robot.joint_types == "RRPRRR"
    for i, (joint, row) in enumerate(zip(robot.joints, STANFORD_RTB, strict=True)):
        theta, d, a, alpha, moments, r, m, jm = row
        p = joint.placement
        assert (p.theta, p.d, p.a, p.alpha) == (theta, d, a, alpha)
        assert joint.link.com == tuple(float(x) for x in r)
        assert (joint.link.mass, joint.rotor_inertia, joint.gear_ratio) == (m, jm, 1.0)
        expected = (0.003, 0.0004, 0.0026) if i == 4 else moments  # link 5 Izz raised (documented)
        assert (joint.link.inertia.ixx, joint.link.inertia.iyy, joint.link.inertia.izz) == expected


def test_stanford_prismatic_joint_moves_its_link_along_the_axis():
    # With q2 = 0 the slide axis z2 points straight up (alpha1 = -pi/2, then alpha2 = pi/2), so the
    # force holding joint 3 against gravity is the weight of links 3..6, whatever the other joints do.
    robot = symne.load_robot("stanford")
    q = np.array([0.3, 0.0, 0.5, 0.2, -0.4, 0.1])
    g = symne.gravity_torques(robot, q)
    weight = 9.81 * sum(j.link.mass for j in robot.joints[2:])
    assert g[2] == pytest.approx(weight, rel=1e-12)


# --- planar2r -------------------------------------------------------------------------


def test_planar2r_round_numbers():
    robot = symne.load_robot("planar2r")
    assert robot.dof == 2 and robot.joint_types == "RR"
    assert _dh_rows(robot) == [(0.0, 1.0, 0.0, 0.0), (0.0, 0.5, 0.0, 0.0)]
    assert robot.gravity == (0.0, -9.81, 0.0)
    assert [j.link.mass for j in robot.joints] == [2.0, 1.0]
    assert robot.joints[0].reflected_inertia == pytest.approx(0.01, rel=1e-15)
    assert robot.joints[1].link.inertia == Inertia(0.005, 0.05, 0.05)


def test_planar2r_mass_matrix_matches_the_textbook_formula():
    # Two-link planar arm: M11 = I1 + I2 + m1 c1^2 + m2 (l1^2 + c2^2 + 2 l1 c2 cos q2) + rotor, with the
    # COM offsets (x, y) of each link from its far end; written out by hand, independent of the recursion.
    robot = symne.load_robot("planar2r")
    q2 = 0.7
    m1, m2, l1 = 2.0, 1.0, 1.0
    r1 = np.array([1.0 - 0.5, 0.1])  # link 1 COM from joint 1, in link 1's x-y axes
    r2 = np.array([0.5 - 0.25, 0.0])  # link 2 COM from joint 2
    i1, i2 = 0.2, 0.05
    c, s = math.cos(q2), math.sin(q2)
    r2_in_1 = np.array([l1 + c * r2[0] - s * r2[1], s * r2[0] + c * r2[1]])
    m11 = i1 + m1 * r1 @ r1 + i2 + m2 * r2_in_1 @ r2_in_1 + 0.01
    m12 = i2 + m2 * (r2 @ r2 + l1 * (c * r2[0] - s * r2[1]))
    m22 = i2 + m2 * r2 @ r2
    expected = np.array([[m11, m12], [m12, m22]])
    assert rel_err(symne.mass_matrix(robot, [0.3, q2]), expected) < 1e-14
