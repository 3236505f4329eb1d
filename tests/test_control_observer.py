"""The momentum observer (paper eq. 6): fault-free residual, step response, collisions,
streaming = batched, routes and backends."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from test_control_support import ConstantTorque, PinocchioPlant, lwr3

import symne
from symne.control import MomentumObserver, PassivityController, load_generated_backend, simulate
from symne.control.scenarios import Scenario, default_gains, default_trajectory, run_scenario

ROBOT = lwr3()


def _closed_loop(duration, dt, plant=None, faults=(), robot=ROBOT):
    trajectory = default_trajectory(robot, duration)
    kp, kd, lam = default_gains(robot, trajectory(0.0)[0])
    controller = PassivityController(robot, kp, kd, lam)
    return simulate(robot, controller, trajectory, duration, dt, faults=faults, backend=plant)


@pytest.fixture(scope="module")
def short_log():
    """0.5 s of lwr3 tracking on symne's own plant, with a collision in the middle."""
    fault = symne.ExternalForce(link=4, force=(15.0, -10.0, 5.0), start=0.2, end=0.35)
    return _closed_loop(0.5, 1e-3, faults=(fault,))


def test_no_false_alarm_over_a_10_s_motion_and_residual_is_near_zero():
    """10 s of lwr3 at 1 kHz (Pinocchio's ABA as the plant): every |r_i| stays below 1e-4 N m
    (measured 9.8e-6 N m, joint 4), far below a 0.1 N m threshold."""
    log = _closed_loop(10.0, 1e-3, plant=PinocchioPlant(ROBOT))
    assert np.abs(log.qd).max() > 0.5  # the arm really moves
    result = MomentumObserver(ROBOT, 50.0, 1e-3, thresholds=0.1).run(log.q, log.qd, log.u)
    assert result.detection is None
    assert not result.above.any()
    assert np.abs(result.residual).max() < 1e-4


@pytest.mark.slow
def test_no_false_alarm_over_a_10_s_motion_on_symne_plant():
    log = _closed_loop(10.0, 1e-3)
    result = MomentumObserver(ROBOT, 50.0, 1e-3, thresholds=0.1).run(log.q, log.qd, log.u)
    assert result.detection is None
    assert np.abs(result.residual).max() < 1e-4


def test_fault_free_residual_is_second_order_in_the_sample_period():
    """The trapezoidal rule makes the residual floor O(dt^2): halving dt divides it by about 4."""
    plant = PinocchioPlant(ROBOT)
    peaks = []
    for dt in (2e-3, 1e-3):
        log = _closed_loop(2.0, dt, plant=plant)
        peaks.append(np.abs(MomentumObserver(ROBOT, 50.0, dt).run(log.q, log.qd, log.u).residual).max())
    assert 3.0 < peaks[0] / peaks[1] < 5.0


def test_wrong_velocity_term_is_caught():
    """With c = C qd in place of C^T qd the residual is no longer fault-free: the test above can fail."""
    log = _closed_loop(2.0, 1e-3, plant=PinocchioPlant(ROBOT))
    observer = MomentumObserver(
        ROBOT, 50.0, 1e-3, thresholds=0.1, ctqd=lambda q, qd: symne.coriolis_vector(ROBOT, q, qd)
    )
    result = observer.run(log.q, log.qd, log.u)
    assert result.detection is not None
    assert np.abs(result.residual).max() > 1.0


@pytest.mark.parametrize("backend", [None, "auto"])
def test_constant_external_torque_is_reached_as_one_minus_exp(backend):
    """u_f constant from t_f: r_i(t) = u_f,i (1 - (1 + K_i dt)^-k) exactly in discrete time (to 2e-5
    relative), and within 0.2 K_i dt relative of the continuous 1 - exp(-K_i t).

    An analytic oracle, on every route: the library's Python observer (``None``) and the default
    (``"auto"``: the compiled C step), so a wrong update in either is caught here."""
    dt, t_f = 1e-3, 0.05
    gains = np.array([20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0])
    u_f = np.array([3.0, -5.0, 2.0, 4.0, -1.5, 1.0, 0.5])
    log = _closed_loop(0.3, dt, faults=(ConstantTorque(u_f, t_f),))
    r = MomentumObserver(ROBOT, gains, dt, backend=backend).run(log.q, log.qd, log.u).residual
    k = np.round((log.time - t_f) / dt)
    after = k >= 0
    tau = np.where(after, k, 0)[:, None]
    discrete = u_f * (1.0 - (1.0 + gains * dt) ** -tau)
    continuous = u_f * (1.0 - np.exp(-gains * tau * dt))
    scale = np.abs(u_f)
    assert np.all(np.abs(r[~after]) < 1e-4)
    assert np.all(np.abs(r[after] - discrete[after]) <= 2e-5 * scale)
    assert np.all(np.abs(r[after] - continuous[after]) <= 0.2 * gains * dt * scale)
    # and it gets there: 0.25 s is 5 or more time constants for every joint
    np.testing.assert_allclose(r[-1], u_f, rtol=1e-2)


@pytest.mark.parametrize("link", range(1, 8))
def test_a_collision_on_link_k_flags_only_joints_that_can_feel_it(link):
    # Link 1's centre of mass lies on joint 1's axis, where no force makes a torque: hit it off-axis.
    point = (0.08, -0.1, 0.0) if link == 1 else None
    result = run_scenario(
        ROBOT,
        Scenario(
            kind="collision",
            link=link,
            point=point,
            duration=0.4,
            at=0.15,
            fault_duration=0.15,
            thresholds=0.5,
        ),
        plant=PinocchioPlant(ROBOT),
    )
    s, r = result.summary, result.observer.residual
    assert s["detected"]
    assert s["flagged_joints"] and max(s["flagged_joints"]) <= link
    assert s["flagged_joints"] == s["joints_above_threshold_in_truth"]
    assert np.abs(r[:, link:]).max(initial=0.0) < 1e-3  # joints beyond K: numerical floor only
    assert s["false_alarms"] == []
    assert 0.0 < s["detection_delay"] < 0.02


def test_a_force_no_joint_can_feel_is_refused_with_a_reason():
    with pytest.raises(ValueError, match="on link 1 reaches any joint"):
        run_scenario(ROBOT, Scenario(kind="collision", link=1, duration=0.1))


def test_collision_and_actuator_fault_on_symne_plant():
    collision = run_scenario(
        ROBOT, Scenario(kind="collision", link=3, duration=0.25, at=0.08, fault_duration=0.15)
    )
    s = collision.summary
    assert s["detected"] and set(s["flagged_joints"]) <= {1, 2, 3}
    assert np.abs(collision.observer.residual[:, 3:]).max() < 1e-3
    # the residual estimates the generalized force of the collision (filtered, K = 50 1/s)
    late = (collision.log.time > 0.18) & (collision.log.time < 0.23)
    np.testing.assert_allclose(
        collision.observer.residual[late],
        collision.log.u_fault[late],
        atol=0.02 * np.abs(collision.log.u_fault).max(),
    )
    actuator = run_scenario(
        ROBOT, Scenario(kind="actuator", joint=2, duration=0.2, at=0.08, fault_duration=0.1)
    )
    a = actuator.summary
    assert a["detected"] and a["flagged_joints"] == [2]
    assert a["false_alarms"] == []


def test_streaming_and_batched_residuals_are_identical(short_log):
    log = short_log
    batched = MomentumObserver(ROBOT, [30.0, 40, 50, 60, 70, 80, 90], 1e-3, thresholds=1.0)
    result = batched.run(log.q, log.qd, log.u)
    streaming = MomentumObserver(ROBOT, [30.0, 40, 50, 60, 70, 80, 90], 1e-3, thresholds=1.0)
    rows = np.array([streaming.update(q, qd, u) for q, qd, u in zip(log.q, log.qd, log.u, strict=True)])
    np.testing.assert_array_equal(rows, result.residual)
    np.testing.assert_array_equal(streaming.first_crossing, result.first_crossing)
    assert streaming.detection.sample == result.detection.sample
    # in pieces: a batch, some streaming, another batch
    pieces = MomentumObserver(ROBOT, [30.0, 40, 50, 60, 70, 80, 90], 1e-3, thresholds=1.0)
    first = pieces.run(log.q[:150], log.qd[:150], log.u[:150]).residual
    middle = np.array([pieces.update(log.q[k], log.qd[k], log.u[k]) for k in range(150, 260)])
    last = pieces.run(log.q[260:], log.qd[260:], log.u[260:]).residual
    np.testing.assert_array_equal(np.vstack([first, middle, last]), result.residual)
    assert pieces.samples_seen == len(log.time)


def test_sampled_torque_input_matches_streaming_too(short_log):
    log = short_log
    a = MomentumObserver(ROBOT, 50.0, 1e-3, torque_input="sampled").run(log.q, log.qd, log.u).residual
    obs = MomentumObserver(ROBOT, 50.0, 1e-3, torque_input="sampled")
    b = np.array(
        [obs.update(q, qd, u) for q, qd, u in zip(log.q[:100], log.qd[:100], log.u[:100], strict=True)]
    )
    np.testing.assert_array_equal(a[:100], b)
    # a held command read as a smooth signal costs accuracy: O(dt) instead of exact
    held = MomentumObserver(ROBOT, 50.0, 1e-3).run(log.q[:190], log.qd[:190], log.u[:190]).residual
    assert np.abs(held).max() < np.abs(a[:190]).max()


def test_detection_reports_first_crossings_and_reset_clears_them(short_log):
    log = short_log
    obs = MomentumObserver(ROBOT, 50.0, 1e-3, thresholds=[1.0, 1.0, 1.0, 1.0, 0.2, 0.2, 0.2])
    result = obs.run(log.q, log.qd, log.u)
    above = np.abs(result.residual) > obs.thresholds
    k = int(np.argmax(above.any(axis=1)))
    assert result.detection.sample == k
    assert result.detection.time == pytest.approx(log.time[k])
    np.testing.assert_array_equal(result.detection.joints, above[k])
    assert log.time[k] >= 0.2  # nothing before the collision
    np.testing.assert_array_equal(result.flagged, above.any(axis=0))
    assert not result.flagged[4:].any()
    obs.reset()
    assert obs.detection is None and obs.samples_seen == 0 and not obs.flagged.any()
    np.testing.assert_array_equal(obs.update(log.q[300], log.qd[300], log.u[300]), np.zeros(7))


def test_paper_sweeps_and_dual_routes_give_the_same_residual(short_log):
    log = short_log
    dual = MomentumObserver(ROBOT, 50.0, 1e-3).run(log.q, log.qd, log.u).residual
    sweeps = MomentumObserver(ROBOT, 50.0, 1e-3, ctqd="sweeps").run(log.q, log.qd, log.u).residual
    np.testing.assert_allclose(sweeps, dual, atol=1e-10)
    assert np.abs(dual).max() > 1.0  # the collision is in there


class _RowOnly:
    """A backend that only takes single states (like compiled code), wrapping the library."""

    def __init__(self, robot):
        self.robot = robot
        self.calls = 0

    def _one(self, fn, *args):
        if np.ndim(args[0]) != 1:
            raise TypeError("single states only")
        self.calls += 1
        return fn(self.robot, *args)

    def momentum(self, q, qd):
        return self._one(symne.momentum, q, qd)

    def coriolis_transpose_qd(self, q, qd):
        return self._one(symne.coriolis_transpose_qd, q, qd)

    def gravity_torques(self, q):
        return self._one(symne.gravity_torques, q)


def test_single_state_backends_are_called_row_by_row(short_log):
    log = short_log
    backend = _RowOnly(ROBOT)
    a = MomentumObserver(ROBOT, 50.0, 1e-3, backend=backend).run(log.q[:50], log.qd[:50], log.u[:50]).residual
    assert backend.calls == 150
    b = MomentumObserver(ROBOT, 50.0, 1e-3).run(log.q[:50], log.qd[:50], log.u[:50]).residual
    np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize("target", ["numpy", "c"])
def test_generated_backend_matches_the_library(short_log, target):
    try:
        module = load_generated_backend("lwr3", target, root=Path(__file__).resolve().parent.parent)
    except ImportError as exc:
        pytest.skip(f"generated.lwr3.{target}_backend not available ({exc}); run `symne codegen lwr3`")
    log = short_log
    library = MomentumObserver(ROBOT, 50.0, 1e-3).run(log.q, log.qd, log.u).residual
    generated = MomentumObserver(ROBOT, 50.0, 1e-3, backend=module)
    batched = generated.run(log.q, log.qd, log.u).residual
    np.testing.assert_allclose(batched, library, atol=1e-9 * max(1.0, np.abs(library).max()))
    streaming = MomentumObserver(ROBOT, 50.0, 1e-3, backend=module)
    rows = np.array([streaming.update(q, qd, u) for q, qd, u in zip(log.q, log.qd, log.u, strict=True)])
    np.testing.assert_array_equal(rows, batched)  # one routine per state, alone or in a batch


def _generated(target):
    try:
        return load_generated_backend("lwr3", target, root=Path(__file__).resolve().parent.parent)
    except ImportError as exc:
        pytest.skip(f"generated.lwr3.{target}_backend not available ({exc}); run `symne codegen lwr3`")


@pytest.mark.parametrize("torque_input", ["held", "sampled"])
def test_c_observer_step_equals_the_python_observer_bit_for_bit(short_log, torque_input):
    """The generated C step (``lwr3_momentum_observer_step``) against symne's Python recurrence fed the
    same ``observer_terms``: identical residuals, streaming and batched, and identical detections.
    Both do the same IEEE-754 double operations in the same order (the C is built without
    floating-point contraction), so equality is exact, not approximate."""
    module = _generated("c")
    log = short_log
    gains, options = [30.0, 40, 50, 60, 70, 80, 90], {"thresholds": 1.0, "torque_input": torque_input}
    python = MomentumObserver(
        ROBOT, gains, 1e-3, backend=SimpleNamespace(observer_terms=module.observer_terms), **options
    )
    want = python.run(log.q, log.qd, log.u)
    assert np.abs(want.residual).max() > 1.0 and want.detection is not None  # the collision is in there
    standalone = module.MomentumObserver(gains, 1e-3, thresholds=1.0, torque_input=torque_input)
    np.testing.assert_array_equal(standalone.run(log.q, log.qd, log.u), want.residual)
    standalone.reset()
    rows = [standalone.update(q, qd, u) for q, qd, u in zip(log.q, log.qd, log.u, strict=True)]
    np.testing.assert_array_equal(np.array(rows), want.residual)
    assert standalone.samples_seen == len(log.time)
    np.testing.assert_array_equal(standalone.residual, want.residual[-1])
    # symne's observer with the C backend runs that step, and reports the same detection
    compiled = MomentumObserver(ROBOT, gains, 1e-3, backend=module, **options)
    streamed = np.array([compiled.update(q, qd, u) for q, qd, u in zip(log.q, log.qd, log.u, strict=True)])
    np.testing.assert_array_equal(streamed, want.residual)
    np.testing.assert_array_equal(compiled.first_crossing, want.first_crossing)
    assert compiled.detection.sample == want.detection.sample
    python.reset()
    rows = [python.update(q, qd, u) for q, qd, u in zip(log.q, log.qd, log.u, strict=True)]
    np.testing.assert_array_equal(np.array(rows), want.residual)


class _Counting:
    """Wraps a backend and counts the calls of each function."""

    def __init__(self, backend, names):
        self.calls = dict.fromkeys(names, 0)
        for name in names:
            setattr(self, name, self._counted(name, getattr(backend, name)))

    def _counted(self, name, fn):
        def call(*args):
            self.calls[name] += 1
            return fn(*args)

        return call


def test_the_observer_takes_p_and_beta_in_one_call_when_the_backend_offers_it(short_log):
    module = _generated("numpy")
    names = ("observer_terms", "momentum", "coriolis_transpose_qd", "gravity_torques")
    backend = _Counting(module, names)
    log = short_log
    obs = MomentumObserver(ROBOT, 50.0, 1e-3, backend=backend)
    batched = obs.run(log.q[:60], log.qd[:60], log.u[:60]).residual
    streamed = [
        obs.update(q, qd, u) for q, qd, u in zip(log.q[60:90], log.qd[60:90], log.u[60:90], strict=True)
    ]
    assert backend.calls == {
        "observer_terms": 1 + 30,
        "momentum": 0,
        "coriolis_transpose_qd": 0,
        "gravity_torques": 0,
    }
    three_calls = MomentumObserver(
        ROBOT, 50.0, 1e-3, backend=SimpleNamespace(**{n: getattr(module, n) for n in names[1:]})
    )
    want = three_calls.run(log.q[:90], log.qd[:90], log.u[:90]).residual
    got = np.vstack([batched, streamed])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)  # N m: round-off of p, beta (differently CSE'd)
    # a ctqd function replaces the backend's C^T qd, so the one-call route is not used
    custom = _Counting(module, names)
    MomentumObserver(ROBOT, 50.0, 1e-3, backend=custom, ctqd=module.coriolis_transpose_qd).run(
        log.q[:5], log.qd[:5], log.u[:5]
    )
    assert custom.calls["observer_terms"] == 0 and custom.calls["momentum"] == 1


def test_the_c_step_refuses_non_finite_samples_and_keeps_its_state(short_log):
    module = _generated("c")
    log = short_log
    obs = MomentumObserver(ROBOT, 50.0, 1e-3, backend=module)
    reference = MomentumObserver(ROBOT, 50.0, 1e-3, backend=module)
    for k in range(20):
        obs.update(log.q[k], log.qd[k], log.u[k])
        reference.update(log.q[k], log.qd[k], log.u[k])
    bad_q = log.q[20].copy()
    bad_q[2] = np.nan
    with pytest.raises(ValueError, match="q: expected finite numbers"):
        obs.update(bad_q, log.qd[20], log.u[20])
    fast = log.qd[20] * 1e200  # finite, but C^T qd overflows
    with pytest.raises(ValueError, match="the dynamics at this state are not finite"):
        obs.update(log.q[20], fast, log.u[20])
    assert obs.samples_seen == 20
    np.testing.assert_array_equal(obs.residual, reference.residual)
    np.testing.assert_array_equal(
        obs.update(log.q[20], log.qd[20], log.u[20]), reference.update(log.q[20], log.qd[20], log.u[20])
    )
    # a batch with an overflowing sample is refused as a whole
    qd = log.qd[21:40].copy()
    qd[7] *= 1e200
    with pytest.raises(ValueError, match="sample 7: the residual or the torque is not finite"):
        obs.run(log.q[21:40], qd, log.u[21:40])
    assert obs.samples_seen == 21
    np.testing.assert_array_equal(
        obs.run(log.q[21:40], log.qd[21:40], log.u[21:40]).residual,
        reference.run(log.q[21:40], log.qd[21:40], log.u[21:40]).residual,
    )


def test_the_generated_observer_gets_one_line_errors():
    module = _generated("c")
    for kwargs, message in (
        ({"gains": [1.0, 2.0]}, r"gains: expected a number or 7 numbers, got shape \(2,\)"),
        ({"gains": -1.0}, "gains: expected positive finite numbers"),
        ({"dt": 0.0}, "dt: expected a positive number"),
        ({"thresholds": 0.0}, "thresholds: expected positive numbers"),
        ({"torque_input": "zoh"}, "torque_input: expected 'held' or 'sampled'"),
    ):
        with pytest.raises(ValueError, match=message):
            module.MomentumObserver(**({"gains": 50.0, "dt": 1e-3} | kwargs))
    obs = module.MomentumObserver(50.0, 1e-3)
    with pytest.raises(ValueError, match=r"q, qd, u: expected shape \(7,\) each, got \(7,\), \(6,\), \(7,\)"):
        obs.update(np.zeros(7), np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"QD: expected an array of shape \(T, 7\)"):
        obs.run(np.zeros((3, 7)), np.zeros(7), np.zeros((3, 7)))
    assert obs.samples_seen == 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gains": -1.0}, "gains: expected positive"),
        ({"gains": [1.0, 2.0]}, r"gains: expected a positive number or 7 positive numbers"),
        ({"dt": 0.0}, "dt: expected a positive number"),
        ({"thresholds": [1.0] * 6}, "thresholds: expected"),
        ({"ctqd": "fast"}, "ctqd: expected 'dual', 'sweeps' or a function"),
        ({"torque_input": "zoh"}, "torque_input: expected 'held' or 'sampled'"),
    ],
)
def test_bad_arguments_get_one_clear_error(kwargs, message):
    args = {"gains": 50.0, "dt": 1e-3} | kwargs
    with pytest.raises(ValueError, match=message):
        MomentumObserver(ROBOT, **args)


def test_bad_logs_and_backends_are_refused():
    obs = MomentumObserver(ROBOT, 50.0, 1e-3)
    with pytest.raises(ValueError, match=r"QD: expected an array of shape \(T, 7\)"):
        obs.run(np.zeros((5, 7)), np.zeros((5, 6)), np.zeros((5, 7)))
    with pytest.raises(ValueError, match="same number of samples"):
        obs.run(np.zeros((5, 7)), np.zeros((4, 7)), np.zeros((5, 7)))
    with pytest.raises(ValueError, match="u: expected 7 numbers"):
        obs.update(np.zeros(7), np.zeros(7), np.zeros(3))
    with pytest.raises(TypeError, match="has no function momentum, gravity_torques, coriolis_transpose_qd"):
        MomentumObserver(ROBOT, 50.0, 1e-3, backend=object())
    six_joints = SimpleNamespace(DOF=6, observer_terms=lambda q, qd: np.zeros((2, 6)))
    with pytest.raises(ValueError, match="backend: SimpleNamespace is for 6 joints, the robot lwr3 has 7"):
        MomentumObserver(ROBOT, 50.0, 1e-3, backend=six_joints)
