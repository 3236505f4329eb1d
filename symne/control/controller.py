"""Passivity-based (Slotine-Li) trajectory tracking, paper eq. 8 computed as eq. 25.

    u = M(q) qdd_r + C(q, qd) qd_r + g(q) + K_P e + K_D e_dot,
    e = q_d - q,   qd_r = qd_d + Lambda e,   qdd_r = qdd_d + Lambda e_dot.

The model part is one sweep of the modified Newton-Euler algorithm,
``NE*_g(q, qd, qd_r, qdd_r)`` (eq. 25): O(N), with no matrix formed.  ``C``
must satisfy ``Mdot = C + C^T`` for the law to be passive, which holds for
the variants ``0001``, ``1110`` and ``christoffel`` (every bit weighted 1/2:
the Christoffel-symbol ``C``, torsion-free, the choice Wensing and Slotine
(2023) recommend since the closed loop then does not twist trajectories).

With ``s = qd_r - qd = e_dot + Lambda e`` the closed loop is
``M s_dot + C s + K_P e + K_D e_dot = 0``, and for diagonal positive gains

    V = 1/2 s^T M(q) s + 1/2 e^T (K_P + Lambda K_D) e

has ``V_dot = -e_dot^T K_D e_dot - e^T Lambda K_P e <= 0``; the cross terms
cancel exactly because ``s^T (Mdot - 2 C) s = 0``.  :meth:`lyapunov` and
:meth:`lyapunov_rate` evaluate both, so a run can be checked against them.
"""

from __future__ import annotations

import types

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import dynamics
from ..errors import ArgumentTypeError
from ..model import Robot
from ..variants import CHRISTOFFEL, Variant
from ._args import positive_diagonal
from .backends import DynamicsBackend, resolve_backend

__all__ = ["PassivityController"]


class PassivityController:
    """The passivity-based tracking law of eq. 8, one NE* sweep per sample (eq. 25).

    Parameters
    ----------
    robot : Robot
    kp, kd, lam : float or array_like, shape (N,)
        Diagonals of ``K_P``, ``K_D`` and ``Lambda`` (positive).
    variant : str
        The NE* variant; ``"0001"``, ``"1110"`` or ``"christoffel"`` for a passive loop.
    backend : "auto", None, object or module
        Anything with ``passivity_torque(q, qd, qd_r, qdd_r)`` (e.g. a
        generated module; for ``variant="christoffel"``, its
        ``passivity_torque_christoffel``); ``"auto"`` (default): the robot
        compiled by ``symne.compile``, else the library (see
        :func:`~symne.control.backends.auto_backend`); ``None``:
        :func:`symne.ne_star` with ``gravity=True``.

    Examples
    --------
    >>> ctrl = PassivityController(robot, kp=400.0, kd=40.0, lam=10.0)   # doctest: +SKIP
    >>> u = ctrl.torque(q, qd, *trajectory(t))                           # doctest: +SKIP
    """

    def __init__(
        self,
        robot: Robot,
        kp: ArrayLike,
        kd: ArrayLike,
        lam: ArrayLike,
        variant: str | Variant = "0001",
        backend: DynamicsBackend | types.ModuleType | str | None = "auto",
    ) -> None:
        if not isinstance(robot, Robot):
            raise ArgumentTypeError(f"robot: expected a symne Robot, got {type(robot).__name__}")
        n = robot.dof
        self.robot = robot
        self.kp = positive_diagonal(kp, n, "kp")
        self.kd = positive_diagonal(kd, n, "kd")
        self.lam = positive_diagonal(lam, n, "lam")
        self.variant = str(Variant(variant))
        resolved = resolve_backend(robot, backend, (), variant=self.variant)
        # The library and symne.compile's dynamics compute their own variant's torque; a generated
        # package names the Christoffel torque apart from its own variant's.
        own = str(getattr(resolved, "variant", "")) == self.variant
        christoffel = Variant(variant) == CHRISTOFFEL and not own
        name = "passivity_torque_christoffel" if christoffel else "passivity_torque"
        self.backend = resolve_backend(robot, resolved, (name,), variant=self.variant)
        self._passivity_torque = getattr(self.backend, name)

    def reference(
        self, q: ArrayLike, qd: ArrayLike, q_d: ArrayLike, qd_d: ArrayLike, qdd_d: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(e, e_dot, qd_r, qdd_r)`` for a state and a desired sample (arrays broadcast)."""
        e = np.asarray(q_d, dtype=float) - np.asarray(q, dtype=float)
        e_dot = np.asarray(qd_d, dtype=float) - np.asarray(qd, dtype=float)
        return e, e_dot, qd_d + self.lam * e, qdd_d + self.lam * e_dot

    def torque(
        self, q: ArrayLike, qd: ArrayLike, q_d: ArrayLike, qd_d: ArrayLike, qdd_d: ArrayLike
    ) -> NDArray[np.float64]:
        """The control torque ``u`` (shape ``(N,)``, or ``(..., N)`` for batches).

        ``NE*_g(q, qd, qd_r, qdd_r) + K_P e + K_D e_dot``.
        """
        e, e_dot, qd_r, qdd_r = self.reference(q, qd, q_d, qd_d, qdd_d)
        model = np.asarray(self._passivity_torque(q, qd, qd_r, qdd_r), dtype=float)
        return model + self.kp * e + self.kd * e_dot

    def lyapunov(
        self, q: ArrayLike, qd: ArrayLike, q_d: ArrayLike, qd_d: ArrayLike, qdd_d: ArrayLike
    ) -> NDArray[np.float64]:
        """``V = 1/2 s^T M s + 1/2 e^T (K_P + Lambda K_D) e`` (scalar, or shape ``(...)``)."""
        e, e_dot, _, _ = self.reference(q, qd, q_d, qd_d, qdd_d)
        s = e_dot + self.lam * e
        m = dynamics.mass_matrix(self.robot, q)
        kinetic = 0.5 * np.einsum("...i,...ij,...j->...", s, m, s)
        return kinetic + 0.5 * np.sum((self.kp + self.lam * self.kd) * e * e, axis=-1)

    def lyapunov_rate(
        self, q: ArrayLike, qd: ArrayLike, q_d: ArrayLike, qd_d: ArrayLike, qdd_d: ArrayLike
    ) -> NDArray[np.float64]:
        """What passivity predicts for ``dV/dt`` in closed loop: ``-e_dot^T K_D e_dot - e^T Lambda K_P e``."""
        e, e_dot, _, _ = self.reference(q, qd, q_d, qd_d, qdd_d)
        return -np.sum(self.kd * e_dot * e_dot, axis=-1) - np.sum(self.lam * self.kp * e * e, axis=-1)
