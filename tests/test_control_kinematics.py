"""Forward kinematics and point Jacobians (symne.forward_kinematics) against Pinocchio, finite
differences and the dynamics of an external force."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_robot

import symne
from symne.forward_kinematics import link_poses, point_jacobian, point_position

pin = pytest.importorskip("pinocchio")
from symne.interop.pinocchio import to_pinocchio  # noqa: E402


def _robots():
    rng = np.random.default_rng(20260501)
    robots = [symne.load_robot("lwr3"), symne.load_robot("puma560")]
    robots += [random_robot(rng, dof) for dof in (3, 5, 6)]  # DH, modified DH, origins, prismatic joints
    return robots


ROBOTS = _robots()


def _pin_point_frame(model, robot, link, point):
    """Add a Pinocchio frame at ``point`` of symne link ``link``; return its id."""
    link_frame = model.frames[model.getFrameId(robot.joints[link - 1].link.name)]
    placement = link_frame.placement * pin.SE3(np.eye(3), np.asarray(point, dtype=float))
    return model.addFrame(
        pin.Frame(f"point_{link}", link_frame.parentJoint, 0, placement, pin.FrameType.OP_FRAME)
    )


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.joint_types}")
def test_point_jacobian_and_position_match_pinocchio(robot):
    rng = np.random.default_rng(7)
    model = to_pinocchio(robot)
    points = {k: rng.uniform(-0.2, 0.2, 3) for k in range(1, robot.dof + 1)}
    frames = {k: _pin_point_frame(model, robot, k, p) for k, p in points.items()}
    data = model.createData()
    for _ in range(4):
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for k, p in points.items():
            expected = pin.getFrameJacobian(model, data, frames[k], pin.LOCAL_WORLD_ALIGNED)
            jac = point_jacobian(robot, q, k, p, angular=True)
            np.testing.assert_allclose(jac, expected, atol=1e-12)
            np.testing.assert_allclose(
                point_position(robot, q, k, p), data.oMf[frames[k]].translation, atol=1e-12
            )
            # Joints beyond the link do not move the point.
            assert np.all(jac[:, k:] == 0.0)


@pytest.mark.parametrize("robot", ROBOTS[::2], ids=lambda r: r.name)
def test_jacobian_is_the_derivative_of_the_position(robot):
    rng = np.random.default_rng(3)
    h = 1e-6
    for k in range(1, robot.dof + 1):
        q, qd = rng.uniform(-2, 2, (2, robot.dof))
        p = rng.uniform(-0.2, 0.2, 3)
        numeric = (point_position(robot, q + h * qd, k, p) - point_position(robot, q - h * qd, k, p)) / (
            2 * h
        )
        np.testing.assert_allclose(point_jacobian(robot, q, k, p) @ qd, numeric, atol=1e-8)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.joint_types}")
def test_force_through_jacobian_transpose_matches_pinocchio_external_force_dynamics(robot):
    """``M qdd + c + g = u + J^T F``: Pinocchio's RNEA with the force as an external wrench
    gives ``tau = rnea(q, qd, qdd) - J^T F``."""
    rng = np.random.default_rng(11)
    model = to_pinocchio(robot)
    data = model.createData()
    for k in range(1, robot.dof + 1):
        q, qd, qdd = rng.uniform(-2, 2, (3, robot.dof))
        p, force = rng.uniform(-0.2, 0.2, 3), rng.uniform(-30, 30, 3)
        x = point_position(robot, q, k, p)
        pin.forwardKinematics(model, data, q)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        joint_id = model.getJointId(robot.joints[k - 1].name)
        world_wrench = pin.Force(force, np.cross(x, force))  # about the base origin
        fext[joint_id] = data.oMi[joint_id].actInv(world_wrench)
        tau = pin.rnea(model, data, q, qd, qdd, pin.StdVec_Force(fext))
        expected = symne.rnea(robot, q, qd, qdd) - point_jacobian(robot, q, k, p).T @ force
        np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-9)


def test_batches_match_single_configurations():
    robot = ROBOTS[-1]
    rng = np.random.default_rng(1)
    q = rng.uniform(-2, 2, (4, 3, robot.dof))
    jac = point_jacobian(robot, q, 2, (0.1, 0.0, -0.05), angular=True)
    poses = link_poses(robot, q)
    assert jac.shape == (4, 3, 6, robot.dof)
    for idx in np.ndindex(4, 3):
        np.testing.assert_array_equal(
            jac[idx], point_jacobian(robot, q[idx], 2, (0.1, 0.0, -0.05), angular=True)
        )
        np.testing.assert_array_equal(poses.origins[idx], link_poses(robot, q[idx]).origins)
    rotations = poses.rotations.reshape(-1, 3, 3)
    np.testing.assert_allclose(
        rotations @ np.swapaxes(rotations, -1, -2), np.broadcast_to(np.eye(3), rotations.shape), atol=1e-12
    )


@pytest.mark.parametrize("link", [0, 8, 2.0, True])
def test_bad_link_numbers_are_refused(link):
    robot = ROBOTS[0]
    with pytest.raises(ValueError, match="link: expected a link number from 1 to 7"):
        point_jacobian(robot, np.zeros(7), link)


def test_bad_configuration_shape_is_refused():
    with pytest.raises(ValueError, match=r"q: expected shape \(N,\)"):
        link_poses(ROBOTS[0], np.zeros(6))
