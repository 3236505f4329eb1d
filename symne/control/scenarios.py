"""Ready-made experiments: track a motion, inject a fault, run the observer, score the detection.

This is what ``symne simulate`` runs, as a library function so that scripts
and tests get the same numbers as the command line.  Defaults adapt to the
robot: gains scale with the joint-space inertia at the start, motions with
the joint type (radians or metres).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import dynamics
from ..errors import ArgumentError
from ..forward_kinematics import point_jacobian
from ..model import Robot
from ._args import joint_vector, positive_diagonal, positive_number
from .backends import AUTO, resolve_backend
from .controller import PassivityController
from .faults import ActuatorFault, ExternalForce
from .observer import MomentumObserver, ObserverResult
from .simulator import SimulationLog, simulate
from .trajectories import Quintic, Sinusoid

__all__ = ["Scenario", "ScenarioResult", "run_scenario", "default_gains", "default_trajectory"]

SCENARIOS = ("collision", "actuator", "none")

# Closed-loop bandwidth of the default gains (rad/s) and the PD split: with
# e'' + (lam + kd/m) e' + (kp/m) e = 0 per joint, kp = W^2 m, kd = (2 W - lam) m
# is critically damped, and W dt = 0.03 at 1 kHz leaves the hold far behind.
_BANDWIDTH = 30.0
_LAMBDA = 10.0
# A residual above threshold this long after a fault window still counts as
# the fault's (the residual decays as exp(-K t)): 5 time constants.
_SETTLE_TIME_CONSTANTS = 5.0


def default_gains(robot: Robot, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(kp, kd, lam)`` scaled by the diagonal of ``M(q)``: critically damped at 30 rad/s."""
    m = np.diag(dynamics.mass_matrix(robot, np.asarray(q, dtype=float)))
    lam = np.full(robot.dof, _LAMBDA)
    return _BANDWIDTH**2 * m, (2.0 * _BANDWIDTH - _LAMBDA) * m, lam


def default_trajectory(robot: Robot, duration: float, kind: str = "sine", q_start=None):
    """A motion of every joint: 0.4 rad (a joint that turns) or 0.05 m (one that only slides) each way.

    ``"sine"``: starts at rest at ``q_start`` and swings at 0.2 Hz + 0.03 Hz per
    joint (so the joints do not move in lockstep); ``"quintic"``: rest to rest
    from ``q_start`` to ``q_start + 2 amplitude`` over the whole duration.
    """
    n = robot.dof
    amplitude = np.array([0.4 if j.kind.turns else 0.05 for j in robot.joints])
    q_start = np.zeros(n) if q_start is None else joint_vector(q_start, n, "q_start")
    if kind == "sine":
        return Sinusoid.from_rest(q_start, amplitude, 0.2 + 0.03 * np.arange(n))
    if kind == "quintic":
        return Quintic(q_start, q_start + 2.0 * amplitude, duration)
    raise ArgumentError(f"trajectory: expected 'sine' or 'quintic', got {kind!r}")


@dataclass(frozen=True)
class Scenario:
    """One experiment; every field has a default that suits any robot.

    Parameters
    ----------
    kind : {"collision", "actuator", "none"}
    link : int or None
        Collision: the link hit (default: the last).
    joint : int or None
        Actuator fault: the faulty joint (default: 2, or 1 on a 1-DOF robot).
    at : float or None
        Fault onset (s); default: 40 % of the duration, rounded to a sample.
    fault_duration : float
        Length of the fault window (s).
    duration, dt : float
        Simulated time and control period (s).
    force : 3 numbers or None
        Collision force in the base frame (N); default: ``force_magnitude``
        along the direction the joints feel most (the top singular direction
        of the point Jacobian at the desired pose at onset).
    force_magnitude : float
    point : 3 numbers or None
        Collision point in the link frame; default: the link's centre of mass.
    profile : {"step", "pulse"}
    actuator_scale, actuator_bias : float
        The faulty drive delivers ``scale * u + bias`` (default: torque lost).
    trajectory : {"sine", "quintic"}
    kp, kd, lam : None, float or (N,)
        Controller gains; default: :func:`default_gains`.
    observer_gain : float or (N,)
        ``K_I`` (1/s).
    thresholds : float or (N,)
        Residual thresholds (N m or N).
    ctqd : {"dual", "sweeps"}
    """

    kind: str = "collision"
    link: int | None = None
    joint: int | None = None
    at: float | None = None
    fault_duration: float = 0.2
    duration: float = 2.0
    dt: float = 1e-3
    force: tuple | None = None
    force_magnitude: float = 20.0
    point: tuple | None = None
    profile: str = "step"
    actuator_scale: float = 0.0
    actuator_bias: float = 0.0
    trajectory: str = "sine"
    kp: object = None
    kd: object = None
    lam: object = None
    observer_gain: object = 50.0
    thresholds: object = 1.0
    ctqd: str = "dual"

    def __post_init__(self):
        if self.kind not in SCENARIOS:
            raise ArgumentError(f"scenario: expected one of {', '.join(SCENARIOS)}, got {self.kind!r}")
        for name in ("duration", "dt", "fault_duration", "force_magnitude"):
            positive_number(getattr(self, name), name)
        if self.dt > self.duration:
            raise ArgumentError(
                f"dt: expected a period shorter than the duration {self.duration} s, got {self.dt}"
            )


@dataclass(frozen=True)
class ScenarioResult:
    """A finished experiment: the log, the residuals and the scores."""

    scenario: Scenario
    robot: Robot
    log: SimulationLog
    observer: ObserverResult
    thresholds: np.ndarray
    fault: object
    summary: dict = field(default_factory=dict)


def _fault(robot: Robot, sc: Scenario, trajectory, start: float):
    end = start + sc.fault_duration
    if sc.kind == "collision":
        link = robot.dof if sc.link is None else sc.link
        if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 1 <= link <= robot.dof:
            raise ArgumentError(f"link: expected a link number from 1 to {robot.dof}, got {link!r}")
        point = sc.point if sc.point is not None else tuple(robot.joints[link - 1].link.com)
        if sc.force is not None:
            force = tuple(sc.force)
        else:
            q_hit = trajectory(start)[0]
            jac = point_jacobian(robot, q_hit, link, point)
            # The force direction with the largest joint-space effect |J^T F|.
            u, sigma, _ = np.linalg.svd(jac)
            if sigma[0] < 1e-9:
                raise ArgumentError(
                    f"point: no force at {tuple(round(x, 6) for x in point)} on link {link} "
                    "reaches any joint (it lies on the joint axes there); choose another point"
                )
            direction = u[:, 0] * np.sign(u[np.argmax(np.abs(u[:, 0])), 0])
            force = tuple(sc.force_magnitude * direction)
        return ExternalForce(
            link=int(link), force=force, start=start, end=end, point=point, profile=sc.profile
        )
    if sc.kind == "actuator":
        joint = (2 if robot.dof > 1 else 1) if sc.joint is None else sc.joint
        if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 1 <= joint <= robot.dof:
            raise ArgumentError(f"joint: expected a joint number from 1 to {robot.dof}, got {joint!r}")
        return ActuatorFault(
            joint=int(joint), start=start, end=end, scale=sc.actuator_scale, bias=sc.actuator_bias
        )
    return None


def _rising_edges(above: np.ndarray) -> np.ndarray:
    """Samples where a bool signal (T, N) turns on, per joint: (T, N) bool."""
    prev = np.vstack([np.zeros((1, above.shape[1]), dtype=bool), above[:-1]])
    return above & ~prev


def run_scenario(
    robot: Robot, scenario: Scenario | None = None, backend="auto", plant=None, progress=None
) -> ScenarioResult:
    """Simulate ``scenario`` on ``robot`` with the passivity controller and score the observer.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario, optional
    backend : object or module, optional
        Dynamics for the controller and the observer (e.g. a generated C
        module), and for the plant unless ``plant`` is given; ``"auto"`` (default): see
        :func:`~symne.control.backends.auto_backend`; ``None``: the library.
    plant : object or module, optional
        Dynamics of the simulated robot (see :func:`simulate`).
    progress : callable, optional
        ``progress(k, total)``, passed to :func:`simulate`.

    Returns
    -------
    ScenarioResult
        ``summary`` holds plain numbers (JSON-ready): detection time and
        delay, joints flagged and expected, false alarms, peak tracking
        error, peak fault-free residual.
    """
    sc = scenario or Scenario()
    if isinstance(backend, str) and backend == AUTO:  # once, for the controller, plant and observer
        backend = resolve_backend(robot, backend, (), ctqd=sc.ctqd)
    n = robot.dof
    dt = sc.dt
    trajectory = default_trajectory(robot, sc.duration, sc.trajectory)
    q0 = trajectory(0.0)[0]
    kp0, kd0, lam0 = default_gains(robot, q0)
    kp = kp0 if sc.kp is None else positive_diagonal(sc.kp, n, "kp")
    kd = kd0 if sc.kd is None else positive_diagonal(sc.kd, n, "kd")
    lam = lam0 if sc.lam is None else positive_diagonal(sc.lam, n, "lam")
    start = None
    if sc.kind != "none":
        at = 0.4 * sc.duration if sc.at is None else float(sc.at)
        start = round(at / dt) * dt  # on a sample, so the onset is sharp
        if not 0.0 < start < sc.duration:
            raise ArgumentError(f"at: expected a fault time inside (0, {sc.duration}) s, got {at}")
    fault = _fault(robot, sc, trajectory, start) if start is not None else None
    controller = PassivityController(robot, kp, kd, lam, backend=backend)
    log = simulate(
        robot,
        controller,
        trajectory,
        sc.duration,
        dt,
        faults=() if fault is None else (fault,),
        backend=backend if plant is None else plant,
        progress=progress,
    )
    observer = MomentumObserver(
        robot, sc.observer_gain, dt, thresholds=sc.thresholds, ctqd=sc.ctqd, backend=backend
    )
    result = observer.run(log.q, log.qd, log.u)
    thresholds = observer.thresholds
    summary = _summarise(robot, sc, log, result, thresholds, observer.gains, fault, kp, kd, lam)
    return ScenarioResult(sc, robot, log, result, thresholds, fault, summary)


def _summarise(robot, sc, log, result, thresholds, gains, fault, kp, kd, lam) -> dict:
    t = log.time
    r = result.residual
    above = result.above
    if fault is None:
        fault_mask = np.zeros(t.shape, dtype=bool)
        accepted = fault_mask
        fault_info = None
    else:
        fault_mask = (t >= fault.start) & (t < fault.end)
        settle = _SETTLE_TIME_CONSTANTS / float(np.min(gains))
        accepted = (t >= fault.start) & (t < fault.end + settle)
        fault_info = {"start": float(fault.start), "end": float(fault.end)}
        if isinstance(fault, ExternalForce):
            fault_info.update(
                kind="collision",
                link=fault.link,
                point=list(fault.point),
                force=list(fault.force),
                profile=fault.profile,
            )
        else:
            fault_info.update(kind="actuator", joint=fault.joint, scale=fault.scale, bias=fault.bias)
    edges = _rising_edges(above)
    false_alarm_edges = edges & ~accepted[:, None]
    false_alarms = [
        {"joint": int(j + 1), "time": float(t[k])}
        for k, j in zip(*np.nonzero(false_alarm_edges), strict=True)
    ]
    pre = t < fault.start if fault is not None else np.ones(t.shape, dtype=bool)
    err = np.abs(log.error)
    summary = {
        "robot": robot.name,
        "dof": robot.dof,
        "joint_types": robot.joint_types,  # R: errors in rad, torques in N m; P: m and N
        "scenario": sc.kind,
        "duration": float(t[-1]),
        "dt": float(log.dt),
        "trajectory": sc.trajectory,
        "gains": {"kp": kp.tolist(), "kd": kd.tolist(), "lam": lam.tolist(), "observer": gains.tolist()},
        "thresholds": thresholds.tolist(),
        "fault": fault_info,
        "peak_tracking_error": float(err.max()),
        "peak_tracking_error_per_joint": err.max(axis=0).tolist(),
        "peak_tracking_error_before_fault": float(err[pre].max()) if pre.any() else None,
        "peak_tracking_error_before_fault_per_joint": err[pre].max(axis=0).tolist() if pre.any() else None,
        "final_tracking_error": float(err[-1].max()),
        "final_tracking_error_per_joint": err[-1].tolist(),
        "peak_residual_fault_free": float(np.abs(r[pre]).max()) if pre.any() else None,
        "peak_residual_fault_free_per_joint": np.abs(r[pre]).max(axis=0).tolist() if pre.any() else None,
        "false_alarms": false_alarms,
    }
    if fault is not None:
        in_window = accepted[:, None] & above
        flagged = in_window.any(axis=0)
        first = np.where(flagged, t[np.argmax(in_window, axis=0)], np.nan)
        # Joints whose true fault torque ever exceeded the threshold: those
        # the observer should flag (it sees a filtered u_f).
        feels = (np.abs(log.u_fault[fault_mask]) > thresholds).any(axis=0)
        detected = bool(flagged.any())
        t_detect = float(np.nanmin(first)) if detected else None
        summary.update(
            detected=detected,
            detection_time=t_detect,
            detection_delay=(t_detect - fault.start) if detected else None,
            flagged_joints=[int(j + 1) for j in np.nonzero(flagged)[0]],
            first_crossing={str(j + 1): float(first[j]) for j in np.nonzero(flagged)[0]},
            joints_above_threshold_in_truth=[int(j + 1) for j in np.nonzero(feels)[0]],
            peak_fault_torque_per_joint=np.abs(log.u_fault).max(axis=0).tolist(),
            peak_residual_per_joint=np.abs(r[accepted]).max(axis=0).tolist(),
        )
        if isinstance(fault, ExternalForce):
            summary["joints_beyond_link"] = list(range(fault.link + 1, robot.dof + 1))
    return summary
