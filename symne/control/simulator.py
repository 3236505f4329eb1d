"""Closed-loop simulation: a digital controller driving the rigid-body robot, with faults.

The plant is ``M(q) qdd = u + u_f - (c(q, qd) + g(q))``, with ``M`` from
:func:`symne.mass_matrix` and ``c + g`` from one standard Newton-Euler sweep
(:func:`symne.rnea` with ``qdd = 0``) -- not from the ``C^T qd`` and NE*
routes the observer and the controller use, so a simulation checks those
against the plain dynamics.

Integration.  The controller runs at the sample period ``dt``: at ``t_k`` it
reads ``(q_k, qd_k)``, computes ``u_k`` and holds it until ``t_{k+1}``
(zero-order hold, as real drives do).  Over each period the dynamics is
then smooth in time, and the state is advanced by one classical Runge-Kutta
step (RK4, four forward-dynamics evaluations, faults evaluated at each stage
time).  RK4 keeps its fourth order inside a held period, so the simulated
motion is exact to about ``1e-10`` in the state at 1 kHz: far below the
observer's own O(dt^2) discretisation, which is what a simulation meant to
test the observer needs.  A semi-implicit Euler step would cost a quarter as
much but leave an O(dt) momentum error that the residual would show (about
1e-2 N m at 1 kHz on an LWR-like arm), larger than the effect being studied.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ArgumentError, ArgumentTypeError
from ..model import Robot
from ._args import joint_vector, positive_number
from .backends import resolve_backend

__all__ = ["SimulationLog", "simulate", "forward_dynamics"]


@dataclass(frozen=True)
class SimulationLog:
    """Everything sampled at the control instants ``t_k = k dt``.

    Attributes
    ----------
    time : ndarray, shape (T,)
    q, qd : ndarray, shape (T, N)
        The robot's state at ``t_k``.
    u : ndarray, shape (T, N)
        The commanded torque, held over ``[t_k, t_{k+1})``.
    u_fault : ndarray, shape (T, N)
        The faults' generalized force at ``t_k`` (the truth the observer estimates).
    q_d, qd_d, qdd_d : ndarray, shape (T, N)
        The desired trajectory at ``t_k``.
    dt : float
    faults : tuple
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    u_fault: np.ndarray
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    dt: float
    faults: tuple = field(default_factory=tuple)

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``e = q_d - q``, shape (T, N)."""
        return self.q_d - self.q

    @property
    def error_rate(self) -> np.ndarray:
        """``e_dot = qd_d - qd``, shape (T, N)."""
        return self.qd_d - self.qd


def forward_dynamics(backend: Any, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> np.ndarray:
    """``qdd = M(q)^-1 (tau - c(q, qd) - g(q))`` for one state.

    A backend with its own ``forward_dynamics(q, qd, tau)`` (for instance an
    articulated-body solver) is used as it is.
    """
    own = getattr(backend, "forward_dynamics", None)
    if callable(own):
        return np.asarray(own(q, qd, tau), dtype=float)
    m = np.asarray(backend.mass_matrix(q), dtype=float)
    bias = np.asarray(backend.inverse_dynamics(q, qd, np.zeros_like(q)), dtype=float)
    return np.linalg.solve(m, tau - bias)


def simulate(
    robot: Robot,
    controller: Any,
    trajectory: Callable[[float], tuple[ArrayLike, ArrayLike, ArrayLike]],
    duration: float,
    dt: float,
    faults: Iterable[Any] = (),
    q0: ArrayLike | None = None,
    qd0: ArrayLike | None = None,
    backend: Any = "auto",
    progress: Callable[[int, int], None] | None = None,
) -> SimulationLog:
    """Run a controller on the robot for ``duration`` seconds, with faults.

    Parameters
    ----------
    robot : Robot
    controller : object
        With ``torque(q, qd, q_d, qd_d, qdd_d) -> u``, e.g. a
        :class:`~symne.control.PassivityController`.
    trajectory : callable
        ``trajectory(t) -> (q_d, qd_d, qdd_d)``, e.g. :class:`Quintic`.
    duration : float
        Simulated time (s); samples at ``t_k = k dt`` for ``k = 0 ..
        round(duration / dt)``.
    dt : float
        Control period (s): the zero-order-hold and RK4 step.
    faults : sequence
        :class:`ExternalForce` / :class:`ActuatorFault` objects (anything
        with ``generalized_force(robot, t, q, qd, u)``).
    q0, qd0 : array_like, shape (N,), optional
        Initial state; default: the trajectory's start, at rest.
    backend : object or module, optional
        Plant dynamics: ``forward_dynamics(q, qd, tau)``, or ``mass_matrix``
        and ``inverse_dynamics``; ``"auto"`` (default): ``symne.compile``'s, else the library
        (see :func:`~symne.control.backends.auto_backend`); ``None``: the library.
    progress : callable, optional
        Called as ``progress(k, total)`` every 100 samples.

    Returns
    -------
    SimulationLog
    """
    if not isinstance(robot, Robot):
        raise ArgumentTypeError(f"robot: expected a symne Robot, got {type(robot).__name__}")
    n = robot.dof
    dt = positive_number(dt, "dt")
    duration = positive_number(duration, "duration")
    steps = int(round(duration / dt))
    if steps < 1:
        raise ArgumentError(f"duration: expected at least one period dt = {dt}, got {duration}")
    faults = tuple(faults)
    for fault in faults:
        if hasattr(fault, "check"):
            fault.check(robot)
    plant_needs = ("forward_dynamics",) if callable(getattr(backend, "forward_dynamics", None)) else ()
    plant = resolve_backend(robot, backend, plant_needs or ("mass_matrix", "inverse_dynamics"))
    q_start, _, _ = trajectory(0.0)
    q = joint_vector(q_start if q0 is None else q0, n, "q0")
    qd = joint_vector(np.zeros(n) if qd0 is None else qd0, n, "qd0")

    def fault_force(t, q, qd, u):
        total = np.zeros(n)
        for fault in faults:
            total = total + fault.generalized_force(robot, t, q, qd, u)
        return total

    def accel(t, q, qd, u):
        return forward_dynamics(plant, q, qd, u + fault_force(t, q, qd, u))

    size = steps + 1
    log = {name: np.empty((size, n)) for name in ("q", "qd", "u", "u_fault", "q_d", "qd_d", "qdd_d")}
    time = dt * np.arange(size)
    for k in range(size):
        t = time[k]
        q_d, qd_d, qdd_d = trajectory(t)
        u = np.asarray(controller.torque(q, qd, q_d, qd_d, qdd_d), dtype=float)
        for name, value in (("q", q), ("qd", qd), ("u", u), ("q_d", q_d), ("qd_d", qd_d), ("qdd_d", qdd_d)):
            log[name][k] = value
        log["u_fault"][k] = fault_force(t, q, qd, u)
        if not np.all(np.isfinite(u)) or not np.all(np.isfinite(qd)):
            raise FloatingPointError(f"simulation diverged at t = {t:.4f} s (non-finite state or torque)")
        if k == steps:
            break
        # One RK4 step over [t, t + dt) with u held.
        h = dt
        a1 = accel(t, q, qd, u)
        q2, qd2 = q + 0.5 * h * qd, qd + 0.5 * h * a1
        a2 = accel(t + 0.5 * h, q2, qd2, u)
        q3, qd3 = q + 0.5 * h * qd2, qd + 0.5 * h * a2
        a3 = accel(t + 0.5 * h, q3, qd3, u)
        q4, qd4 = q + h * qd3, qd + h * a3
        # The last stage belongs to this held period: take the fault just
        # before t + h, so a window opening at t_{k+1} does not leak into it.
        a4 = accel(np.nextafter(t + h, t), q4, qd4, u)
        q = q + (h / 6.0) * (qd + 2.0 * qd2 + 2.0 * qd3 + qd4)
        qd = qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        if progress is not None and k % 100 == 0:
            progress(k, steps)
    if progress is not None:
        progress(steps, steps)
    return SimulationLog(time=time, dt=dt, faults=faults, **log)
