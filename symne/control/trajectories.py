"""Desired joint trajectories ``q_d(t)`` with their first two derivatives.

Each trajectory is a callable: ``traj(t)`` returns ``(q_d, qd_d, qdd_d)``,
each of shape ``(N,)`` for a scalar ``t`` or ``(T, N)`` for an array of
times, so a controller can ask for one sample and a plot for a whole run.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ArgumentError
from ._args import joint_vector, positive_number

__all__ = ["Quintic", "Sinusoid"]


def _times(t: ArrayLike) -> NDArray[np.float64]:
    times = np.asarray(t, dtype=float)
    if times.ndim > 1:
        raise ArgumentError(f"t: expected a time or a 1-D array of times, got shape {times.shape}")
    return times


class Quintic:
    """Rest-to-rest point-to-point motion: a quintic blend from ``q_start`` to ``q_goal``.

    ``q_d = q_start + (q_goal - q_start) s(tau)`` with ``tau = (t - t_start) /
    duration`` and ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``: zero velocity and
    acceleration at both ends, so the torque it asks for is continuous.  Before
    ``t_start`` it holds ``q_start``, after the end ``q_goal``.

    Parameters
    ----------
    q_start, q_goal : array_like, shape (N,)
    duration : float
        Time of the motion (s).
    t_start : float
    """

    def __init__(self, q_start: ArrayLike, q_goal: ArrayLike, duration: float, t_start: float = 0.0) -> None:
        self.q_start = joint_vector(q_start, np.size(q_start), "q_start")
        self.q_goal = joint_vector(q_goal, self.q_start.size, "q_goal")
        self.duration = positive_number(duration, "duration")
        self.t_start = float(t_start)

    @property
    def dof(self) -> int:
        return self.q_start.size

    def __call__(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        times = _times(t)
        tau = np.clip((times - self.t_start) / self.duration, 0.0, 1.0)[..., None]
        inside = ((times >= self.t_start) & (times <= self.t_start + self.duration))[..., None]
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / self.duration
        dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / self.duration**2
        delta = self.q_goal - self.q_start
        return self.q_start + delta * s, delta * ds * inside, delta * dds * inside


class Sinusoid:
    """``q_d = offset + amplitude * sin(2 pi f t + phase)``, per joint.

    Parameters
    ----------
    offset, amplitude : array_like, shape (N,)
    frequency : float or array_like, shape (N,)
        In Hz.
    phase : float or array_like, shape (N,)
        In rad.  ``-pi/2`` starts at rest at ``offset - amplitude``
        (:meth:`from_rest` builds that).
    """

    def __init__(
        self, offset: ArrayLike, amplitude: ArrayLike, frequency: ArrayLike, phase: ArrayLike = 0.0
    ) -> None:
        self.offset = joint_vector(offset, np.size(offset), "offset")
        n = self.offset.size
        self.amplitude = joint_vector(amplitude, n, "amplitude")
        self.frequency = joint_vector(frequency, n, "frequency")
        if np.any(self.frequency < 0):
            raise ArgumentError(f"frequency: expected frequencies >= 0 Hz, got {self.frequency.tolist()}")
        self.phase = joint_vector(phase, n, "phase")

    @classmethod
    def from_rest(cls, q_start: ArrayLike, amplitude: ArrayLike, frequency: ArrayLike) -> Sinusoid:
        """A sinusoid that starts at rest at ``q_start`` and swings to ``q_start + 2 amplitude``."""
        q_start = np.asarray(q_start, dtype=float)
        amplitude = np.broadcast_to(np.asarray(amplitude, dtype=float), q_start.shape)
        return cls(q_start + amplitude, amplitude, frequency, -np.pi / 2)

    @property
    def dof(self) -> int:
        return self.offset.size

    def __call__(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        times = _times(t)[..., None]
        w = 2.0 * np.pi * self.frequency
        angle = w * times + self.phase
        s, c = np.sin(angle), np.cos(angle)
        return self.offset + self.amplitude * s, self.amplitude * w * c, -self.amplitude * w**2 * s
