"""Fault models for the simulator: what the robot feels that the controller does not command.

Each fault gives a generalized force ``u_f`` (joint space) during a time
window ``start <= t < end``; the robot then moves by
``M qdd + c + g = u_c + u_f`` (paper, eq. 5), and the momentum observer's
residual should show ``u_f``, filtered.

* :class:`ExternalForce` -- a force at a point of a link, e.g. a collision:
  ``u_f = J(q)^T F`` with ``J`` the point's Jacobian, so joints beyond that
  link feel nothing.
* :class:`ActuatorFault` -- a joint's drive delivers ``scale * u_c + bias``
  instead of ``u_c`` (``scale = 0``: torque lost; ``bias``: an offset).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ArgumentError
from ..forward_kinematics import point_jacobian
from ..model import Robot

__all__ = ["ExternalForce", "ActuatorFault"]


def _window(start, end, what):
    start, end = float(start), float(end)
    if not (np.isfinite(start) and end > start):
        raise ArgumentError(f"{what}: expected a window start < end, got start={start}, end={end}")
    return start, end


def _check_number(value, robot: Robot, name: str, what: str) -> None:
    """``value`` is a whole number 1 to N (a link or a joint of ``robot``), not a bool."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= robot.dof:
        raise ArgumentError(f"{name}: expected a {what} number from 1 to {robot.dof}, got {value!r}")


@dataclass(frozen=True)
class ExternalForce:
    """A force on a link at a point, in a time window (a collision, a push).

    Parameters
    ----------
    link : int
        The link hit, 1 to N (joint ``k`` moves link ``k``).
    force : 3 numbers
        The force on the robot, in the base frame (N).
    start, end : float
        The window ``start <= t < end`` (s).
    point : 3 numbers or None
        Where the force acts, in link ``link``'s frame; ``None``: the link's
        centre of mass.
    profile : {"step", "pulse"}
        ``"step"``: the full force throughout the window; ``"pulse"``: a
        half sine over the window, like an impact that builds up and ends.
    """

    link: int
    force: tuple
    start: float
    end: float
    point: tuple | None = None
    profile: str = "step"

    def __post_init__(self):
        force = np.asarray(self.force, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise ArgumentError(f"force: expected 3 finite numbers (N, base frame), got {self.force!r}")
        object.__setattr__(self, "force", tuple(float(x) for x in force))
        if self.point is not None:
            point = np.asarray(self.point, dtype=float)
            if point.shape != (3,) or not np.all(np.isfinite(point)):
                raise ArgumentError(f"point: expected 3 finite numbers (link frame, m), got {self.point!r}")
            object.__setattr__(self, "point", tuple(float(x) for x in point))
        if self.profile not in ("step", "pulse"):
            raise ArgumentError(f"profile: expected 'step' or 'pulse', got {self.profile!r}")
        _window(self.start, self.end, "ExternalForce")

    def check(self, robot: Robot) -> None:
        _check_number(self.link, robot, "link", "link")

    def application_point(self, robot: Robot) -> tuple:
        """The point in link coordinates: the given one, or the centre of mass."""
        return self.point if self.point is not None else tuple(robot.joints[self.link - 1].link.com)

    def magnitude(self, t: float) -> float:
        """The force's scale factor at time ``t``: 0 outside the window."""
        if not self.start <= t < self.end:
            return 0.0
        if self.profile == "step":
            return 1.0
        return float(np.sin(np.pi * (t - self.start) / (self.end - self.start)))

    def generalized_force(
        self, robot: Robot, t: float, q: NDArray[np.float64], qd: NDArray[np.float64], u: NDArray[np.float64]
    ) -> np.ndarray:
        """``J(q)^T F`` at time ``t`` (zeros outside the window); shape (N,)."""
        scale = self.magnitude(t)
        if scale == 0.0:
            return np.zeros(robot.dof)
        jac = point_jacobian(robot, q, self.link, self.application_point(robot))
        return jac.T @ (scale * np.asarray(self.force))


@dataclass(frozen=True)
class ActuatorFault:
    """A drive that stops delivering what it is told, in a time window.

    Parameters
    ----------
    joint : int
        The joint, 1 to N.
    start, end : float
        The window ``start <= t < end`` (s).
    scale : float
        Fraction of the commanded torque delivered (0: lost entirely).
    bias : float
        Offset added to the delivered torque (N m or N).
    """

    joint: int
    start: float
    end: float
    scale: float = 0.0
    bias: float = 0.0

    def __post_init__(self):
        _window(self.start, self.end, "ActuatorFault")
        for name in ("scale", "bias"):
            if not np.isfinite(float(getattr(self, name))):
                raise ArgumentError(f"{name}: expected a finite number, got {getattr(self, name)!r}")

    def check(self, robot: Robot) -> None:
        _check_number(self.joint, robot, "joint", "joint")

    def generalized_force(
        self, robot: Robot, t: float, q: NDArray[np.float64], qd: NDArray[np.float64], u: NDArray[np.float64]
    ) -> np.ndarray:
        """``(scale - 1) u_c + bias`` on the faulty joint while active; shape (N,)."""
        out = np.zeros(robot.dof)
        if self.start <= t < self.end:
            i = self.joint - 1
            out[i] = (self.scale - 1.0) * float(u[i]) + self.bias
        return out
