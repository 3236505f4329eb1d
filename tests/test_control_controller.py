"""The passivity-based controller (paper eq. 8 as eq. 25), its Lyapunov function, and the
desired trajectories."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_robot
from test_control_support import PinocchioPlant, lwr3

import symne
from symne.control import PassivityController, Quintic, Sinusoid, simulate
from symne.control.scenarios import default_gains, default_trajectory

pin = pytest.importorskip("pinocchio")

ROBOT = lwr3()


def _random_case(rng, robot):
    n = robot.dof
    q, qd, q_d, qd_d, qdd_d = rng.uniform(-2.0, 2.0, (5, n))
    gains = rng.uniform(5.0, 50.0, (3, n))
    return (q, qd, q_d, qd_d, qdd_d), gains


@pytest.mark.parametrize("variant", ["0001", "1110", "christoffel"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_eq25_torque_equals_the_law_built_from_matrices(variant, seed):
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, 3 + seed)
    (q, qd, q_d, qd_d, qdd_d), (kp, kd, lam) = _random_case(rng, robot)
    ctrl = PassivityController(
        robot, kp, kd, lam, variant=variant, backend=None
    )  # random robots: the library, no compile each
    e, e_dot = q_d - q, qd_d - qd
    qd_r, qdd_r = qd_d + lam * e, qdd_d + lam * e_dot
    expected = (
        symne.mass_matrix(robot, q) @ qdd_r
        + symne.coriolis_matrix(robot, q, qd, variant) @ qd_r
        + symne.gravity_torques(robot, q)
        + kp * e
        + kd * e_dot
    )
    u = ctrl.torque(q, qd, q_d, qd_d, qdd_d)
    np.testing.assert_allclose(u, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    # batched: a stack of states at once gives each one's torque
    states = rng.uniform(-2.0, 2.0, (5, 4, robot.dof))
    batch = ctrl.torque(*states)
    for k in range(4):
        np.testing.assert_allclose(batch[k], ctrl.torque(*states[:, k]), rtol=1e-12, atol=1e-12)


def _lyapunov_rate_in_closed_loop(robot, ctrl, state):
    """dV/dt of the continuous closed loop, from Pinocchio's ABA (qdd) and Christoffel C (Mdot)."""
    q, qd, q_d, qd_d, qdd_d = state
    model = symne.interop.pinocchio.to_pinocchio(robot)
    data = model.createData()
    u = ctrl.torque(q, qd, q_d, qd_d, qdd_d)
    qdd = pin.aba(model, data, q, qd, u)
    c = pin.computeCoriolisMatrix(model, data, q, qd)
    mdot = c + c.T
    m = symne.mass_matrix(robot, q)
    e, e_dot = q_d - q, qd_d - qd
    s = e_dot + ctrl.lam * e
    s_dot = (qdd_d - qdd) + ctrl.lam * e_dot
    return s @ m @ s_dot + 0.5 * s @ mdot @ s + e @ ((ctrl.kp + ctrl.lam * ctrl.kd) * e_dot)


@pytest.mark.parametrize("seed", range(4))
def test_passivity_predicts_the_lyapunov_rate_exactly_for_skew_consistent_variants_only(seed):
    """V = 1/2 s^T M s + 1/2 e^T (Kp + Lambda Kd) e has dV/dt = -e_dot^T Kd e_dot - e^T Lambda Kp e
    when Mdot = C + C^T; with variant 0000 the term s^T (Mdot/2 - C) s is left over."""
    import symne.interop.pinocchio  # noqa: F401

    rng = np.random.default_rng(100 + seed)
    robot = random_robot(rng, 5, prismatic=False)
    state, (kp, kd, lam) = _random_case(rng, robot)
    for variant in ("0001", "1110", "christoffel"):
        ctrl = PassivityController(robot, kp, kd, lam, variant=variant, backend=None)
        actual = _lyapunov_rate_in_closed_loop(robot, ctrl, state)
        predicted = ctrl.lyapunov_rate(*state)
        assert predicted < 0
        assert abs(actual - predicted) <= 1e-8 * abs(predicted)
    ctrl = PassivityController(robot, kp, kd, lam, variant="0000", backend=None)
    actual = _lyapunov_rate_in_closed_loop(robot, ctrl, state)
    assert abs(actual - ctrl.lyapunov_rate(*state)) > 1e-4 * abs(ctrl.lyapunov_rate(*state))


@pytest.fixture(scope="module")
def off_trajectory_run():
    """lwr3 starting 0.1 rad off the desired motion and moving at 0.3 rad/s: 1 s at 1 kHz (ABA plant)."""
    trajectory = default_trajectory(ROBOT, 1.0)
    ctrl = PassivityController(ROBOT, *default_gains(ROBOT, trajectory(0.0)[0]))
    q0 = trajectory(0.0)[0] + 0.1
    log = simulate(
        ROBOT, ctrl, trajectory, 1.0, 1e-3, q0=q0, qd0=np.full(7, 0.3), backend=PinocchioPlant(ROBOT)
    )
    return ctrl, log


def test_tracking_error_stays_bounded_and_decays(off_trajectory_run):
    ctrl, log = off_trajectory_run
    err = np.abs(log.error)
    assert err[0].max() == pytest.approx(0.1)
    # Bounded as passivity says: V(t) <= V(0) and V >= 1/2 e^T (Kp + Lambda Kd) e.
    v0 = ctrl.lyapunov(log.q[0], log.qd[0], log.q_d[0], log.qd_d[0], log.qdd_d[0])
    bound = np.sqrt(2.0 * v0 / (ctrl.kp + ctrl.lam * ctrl.kd))
    assert np.all(err <= bound)
    peak = err.max(axis=1)
    assert peak[-1] < 2e-3 * peak[0]  # measured 1.4e-4 rad: the zero-order hold's floor
    # decaying: each 0.1 s window's peak below the previous one's (the first holds the initial overshoot)
    windows = peak[:500].reshape(5, 100).max(axis=1)
    assert np.all(np.diff(windows) < 0)


def test_lyapunov_function_decreases_as_passivity_predicts(off_trajectory_run):
    ctrl, log = off_trajectory_run
    args = (log.q, log.qd, log.q_d, log.qd_d, log.qdd_d)
    v = ctrl.lyapunov(*args)
    rate = ctrl.lyapunov_rate(*args)
    assert np.all(rate <= 0)
    # Never increases beyond integration noise, and falls by more than six orders of magnitude.
    assert np.diff(v).max() <= 1e-8 * v[0]
    assert v[-1] < 1e-6 * v[0]
    # V(t) - V(0) is the integral of the predicted rate, to the O(dt) of the held torque (0.29 % measured).
    integral = np.concatenate([[0.0], np.cumsum(0.5 * log.dt * (rate[1:] + rate[:-1]))])
    assert np.abs((v - v[0]) - integral).max() < 5e-3 * v[0]


def test_controller_tracks_on_symne_plant_too():
    trajectory = default_trajectory(ROBOT, 0.3)
    ctrl = PassivityController(ROBOT, *default_gains(ROBOT, trajectory(0.0)[0]))
    log = simulate(ROBOT, ctrl, trajectory, 0.3, 1e-3, q0=trajectory(0.0)[0] + 0.05)
    err = np.abs(log.error).max(axis=1)
    assert err[-1] < 0.05 * err[0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kp": 0.0}, "kp: expected positive"),
        ({"kd": [1.0] * 3}, "kd: expected a positive number or 7 positive numbers"),
        ({"lam": "fast"}, "lam: expected a positive number"),
        ({"variant": "012"}, "variant: expected four bits"),
    ],
)
def test_bad_controller_arguments(kwargs, message):
    args = {"kp": 100.0, "kd": 10.0, "lam": 5.0} | kwargs
    with pytest.raises(ValueError, match=message):
        PassivityController(ROBOT, **args)


# --- trajectories -------------------------------------------------------------------------


def _numeric_derivatives(traj, t, h=1e-5):
    qp, qm = traj(t + h)[0], traj(t - h)[0]
    dp, dm = traj(t + h)[1], traj(t - h)[1]
    return (qp - qm) / (2 * h), (dp - dm) / (2 * h)


def test_quintic_is_rest_to_rest_with_consistent_derivatives():
    traj = Quintic([0.0, 1.0, -0.5], [1.0, -1.0, 0.5], duration=2.0, t_start=0.5)
    for t, q_expected in ((0.0, traj.q_start), (0.5, traj.q_start), (2.5, traj.q_goal), (4.0, traj.q_goal)):
        q, qd, qdd = traj(t)
        np.testing.assert_allclose(q, q_expected, atol=1e-15)
        np.testing.assert_allclose(qd, 0.0, atol=1e-15)
        np.testing.assert_allclose(qdd, 0.0, atol=1e-12)
    np.testing.assert_allclose(traj(1.5)[0], 0.5 * (traj.q_start + traj.q_goal))  # symmetric blend
    for t in (0.7, 1.2, 1.9, 2.4):
        qd_num, qdd_num = _numeric_derivatives(traj, t)
        np.testing.assert_allclose(traj(t)[1], qd_num, atol=1e-8)
        np.testing.assert_allclose(traj(t)[2], qdd_num, atol=1e-6)
    q, qd, qdd = traj(np.linspace(0.0, 3.0, 7))
    assert q.shape == qd.shape == qdd.shape == (7, 3)


def test_sinusoid_from_rest_starts_at_rest_with_consistent_derivatives():
    traj = Sinusoid.from_rest([0.1, -0.2], [0.4, 0.3], [0.5, 0.8])
    q, qd, _ = traj(0.0)
    np.testing.assert_allclose(q, [0.1, -0.2], atol=1e-15)
    np.testing.assert_allclose(qd, 0.0, atol=1e-15)
    np.testing.assert_allclose(
        traj(1.0)[0], [0.1 + 0.8, -0.2 + 0.3 * (1 - np.cos(2 * np.pi * 0.8))], atol=1e-12
    )
    for t in (0.3, 1.1, 2.7):
        qd_num, qdd_num = _numeric_derivatives(traj, t)
        np.testing.assert_allclose(traj(t)[1], qd_num, atol=1e-8)
        np.testing.assert_allclose(traj(t)[2], qdd_num, atol=1e-6)


def test_bad_trajectory_arguments():
    with pytest.raises(ValueError, match="duration: expected a positive number"):
        Quintic([0.0], [1.0], duration=0.0)
    with pytest.raises(ValueError, match="q_goal: expected 2 numbers"):
        Quintic([0.0, 0.0], [1.0], duration=1.0)
    with pytest.raises(ValueError, match="frequency: expected frequencies >= 0"):
        Sinusoid([0.0], [1.0], [-1.0])
