"""The generalized-momentum residual of De Luca et al. (paper, eq. 6), in discrete time.

In continuous time

    r(t) = K [ p(t) - p(0) - int_0^t (u + C^T(q, qd) qd - g(q) + r) ds ],   r(0) = 0,

and along the robot's motion ``dr/dt = K (u_f - r)``: each joint's residual is
a first-order low-pass image of the unknown generalized force ``u_f``
(collision, actuator fault), decoupled joint by joint.  ``p = M(q) qd``.

Discretisation (sample period ``dt``, samples ``k = 0, 1, ...``)::

    r_k = (I + K dt)^-1 K ( p_k - p_0 - dt sum_{j<k} (u'_j + beta'_j + r_j) )

with ``beta = C^T qd - g`` and

* ``beta'_j = (beta_j + beta_{j+1}) / 2`` -- the trapezoidal rule: ``beta``
  is a smooth function of the sampled state, and the trapezoid makes the
  fault-free residual O(dt^2) instead of the rectangle rule's O(dt) (about
  three orders of magnitude smaller at 1 kHz, see docs/control.md);
* ``u'_j = u_j`` for ``torque_input="held"`` (default): the torque commanded
  at sample ``j`` is held over ``[t_j, t_{j+1})`` by the drives, so this is
  the exact integral; ``(u_j + u_{j+1}) / 2`` for ``"sampled"``, a smooth
  measured torque such as a joint-torque sensor's;
* ``r`` is integrated implicitly (backward Euler, the ``(I + K dt)^-1``):
  the discrete pole ``1 / (1 + K_i dt)`` lies in (0, 1) for every gain and
  rate, so the residual never rings or goes unstable, at 1 ms or at 5 ms.  A
  constant fault ``u_f`` from sample 0 gives ``r_k = (1 - (1 + K dt)^-k) u_f``,
  the exact ``1 - exp(-K t)`` to within ``K dt / 2`` relative in the time
  constant.

Written as ``X_k = p_k - p_0 - dt sum_{j<k} (u'_j + beta'_j)`` and
``S_k = dt sum_{j<k} r_j``, each sample costs ``r_k = G (X_k - S_k)``,
``S_{k+1} = S_k + dt r_k`` with ``G = K / (1 + K dt)``.  The batched
:meth:`MomentumObserver.run` computes ``p``, ``beta`` and ``X`` for a whole
log in vectorised calls and runs only this two-operation recurrence
sequentially; :meth:`MomentumObserver.update` does the same operations one
sample at a time, so both give the same numbers, bit for bit, when the
backend computes a state alone as it does in a batch: the generated C and
NumPy code do; with the library, update() evaluates a
one-row batch to the same end.  A user's ``ctqd`` function, or a backend
whose single-state path rounds differently, agrees to round-off.

Where the terms come from, fastest first: a backend with a compiled observer
(the generated C backend's ``MomentumObserver``, which runs this recurrence in
C, calling ``observer_terms`` for ``p`` and ``beta``, in the same operations and
order as here, so it gives these numbers bit for bit); a backend with
``observer_terms(q, qd) -> [p, beta]`` (one call per sample or log); or
``momentum``, ``coriolis_transpose_qd`` and ``gravity_torques`` (the library,
and any backend with just those).
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ArgumentError, ArgumentTypeError
from ..model import Robot
from ..variants import Variant
from ._args import call_rows, joint_vector, positive_diagonal, positive_number, samples
from .backends import AUTO, DynamicsBackend, LibraryDynamics, resolve_backend

__all__ = ["MomentumObserver", "ObserverResult", "Detection"]


@dataclass(frozen=True)
class Detection:
    """The first threshold crossing since the observer started (or was reset).

    Attributes
    ----------
    time : float
        Time of the first sample at which some ``|r_i|`` exceeded its threshold.
    sample : int
        Its index, counted from the observer's first sample.
    joints : ndarray of bool, shape (N,)
        Joints whose residual crossed at that very sample.
    """

    time: float
    sample: int
    joints: np.ndarray


@dataclass(frozen=True)
class ObserverResult:
    """Residuals over a logged trajectory, from :meth:`MomentumObserver.run`.

    Attributes
    ----------
    time : ndarray, shape (T,)
    residual : ndarray, shape (T, N)
        ``r_k`` in the units of the joint torques (N m or N).
    above : ndarray of bool, shape (T, N)
        ``|r_k| > threshold`` (all False without thresholds).
    first_crossing : ndarray, shape (N,)
        Time each joint first crossed its threshold since the observer
        started, NaN if it has not.
    detection : Detection or None
    """

    time: np.ndarray
    residual: np.ndarray
    above: np.ndarray
    first_crossing: np.ndarray
    detection: Detection | None

    @property
    def flagged(self) -> np.ndarray:
        """Joints that crossed their thresholds at some point (bool, shape (N,))."""
        return np.isfinite(self.first_crossing)


class MomentumObserver:
    """Sensorless fault and collision detection by the generalized-momentum residual.

    Parameters
    ----------
    robot : Robot
    gains : float or array_like, shape (N,)
        Diagonal of ``K_I`` (1/s); the residual's time constant is ``1 / K_i``.
    dt : float
        Sample period (s), e.g. 0.001 for a 1 kHz loop.
    thresholds : None, float or array_like, shape (N,)
        Detection threshold on ``|r_i|`` (N m or N); ``None`` detects nothing.
    ctqd : {"dual", "sweeps"} or callable
        How ``C^T(q, qd) qd`` is computed: the O(N) dual-number route
        (default), the paper's N sweeps of NE* (eq. 28), or a function
        ``f(q, qd)`` (single states; batches too if it can).
    backend : object or module, optional
        A dynamics backend with ``observer_terms``, or with ``momentum``,
        ``coriolis_transpose_qd`` and ``gravity_torques`` (e.g.
        ``generated.lwr3.c_backend``); ``"auto"`` (default): the robot compiled by
        ``symne.compile`` (C, else its generated NumPy code), else the library;
        ``None``: the library.  When it also
        has a compiled ``MomentumObserver`` (the generated C backend does),
        each sample is one call into C.  A callable ``ctqd`` overrides the
        backend's ``C^T qd``, and then only its ``momentum`` and
        ``gravity_torques`` are used.
    torque_input : {"held", "sampled"}
        ``"held"``: ``u_k`` is the command applied over ``[t_k, t_{k+1})``
        (a control loop's zero-order hold); ``"sampled"``: ``u`` is a smooth
        signal sampled at ``t_k`` (trapezoidal rule).
    variant : str
        NE* variant for ``ctqd="sweeps"``.
    t0 : float
        Time of the first sample, for the reported times.

    Notes
    -----
    The residual starts at ``r_0 = 0`` from whatever momentum the first
    sample has (the paper assumes the robot at rest, ``p(0) = 0``; subtracting
    ``p_0`` makes any start valid).  See the module docstring for the
    discretisation.

    Examples
    --------
    >>> obs = MomentumObserver(robot, gains=50.0, dt=1e-3, thresholds=2.0)   # doctest: +SKIP
    >>> for q, qd, u in loop():                                              # doctest: +SKIP
    ...     r = obs.update(q, qd, u)
    ...     if obs.detection: react(obs.detection)
    """

    def __init__(
        self,
        robot: Robot,
        gains: ArrayLike,
        dt: float,
        thresholds: ArrayLike | None = None,
        ctqd: str | Callable[[NDArray[np.float64], NDArray[np.float64]], ArrayLike] = "dual",
        backend: DynamicsBackend | types.ModuleType | str | None = "auto",
        torque_input: str = "held",
        variant: str | Variant = "0001",
        t0: float = 0.0,
    ) -> None:
        if not isinstance(robot, Robot):
            raise ArgumentTypeError(f"robot: expected a symne Robot, got {type(robot).__name__}")
        n = robot.dof
        self.robot = robot
        self.gains = positive_diagonal(gains, n, "gains")
        self.dt = positive_number(dt, "dt")
        self.thresholds = None if thresholds is None else positive_diagonal(thresholds, n, "thresholds")
        if torque_input not in ("held", "sampled"):
            raise ArgumentError(f"torque_input: expected 'held' or 'sampled', got {torque_input!r}")
        self.torque_input = torque_input
        self.t0 = float(t0)
        self._ctqd: Callable | None
        if callable(ctqd):
            self._ctqd = ctqd
            library_ctqd = "dual"
        elif ctqd in ("dual", "sweeps"):
            self._ctqd = None
            library_ctqd = ctqd
        else:
            raise ArgumentError(f"ctqd: expected 'dual', 'sweeps' or a function f(q, qd), got {ctqd!r}")
        if isinstance(backend, str) and backend == AUTO:  # first: what follows asks the backend what it has
            backend = resolve_backend(robot, backend, (), ctqd=library_ctqd, variant=variant)
        # p and beta in one call when the backend has it and no ctqd function replaces its C^T qd.
        self._terms = None if callable(ctqd) else getattr(backend, "observer_terms", None)
        needs: tuple[str, ...]
        if callable(self._terms):
            needs = ("observer_terms",)
        else:
            self._terms = None
            needs = ("momentum", "gravity_torques") + (() if self._ctqd else ("coriolis_transpose_qd",))
        self.backend = resolve_backend(robot, backend, needs, ctqd=library_ctqd, variant=variant)
        self._rows_only = isinstance(self.backend, LibraryDynamics) and not callable(ctqd)
        if self._ctqd is None and self._terms is None:
            self._ctqd = self.backend.coriolis_transpose_qd
        # G = (I + K dt)^-1 K, the implicit step's gain.
        self._g = self.gains / (1.0 + self.gains * self.dt)
        self._shape = (n,)
        self._g_list = self._g.tolist()
        self._thresholds_list = None if self.thresholds is None else self.thresholds.tolist()
        self._lowest_threshold = None if self.thresholds is None else float(self.thresholds.min())
        # The whole step in compiled code, when the backend offers it (generated C does).
        compiled = getattr(self.backend, "MomentumObserver", None) if self._terms is not None else None
        self._compiled = (
            None
            if compiled is None
            else compiled(self.gains, self.dt, thresholds=self.thresholds, torque_input=torque_input)
        )
        self.reset()

    # --- state -------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget everything: the next sample starts a new residual at ``r = 0``."""
        n = self.robot.dof
        self._k = 0
        # The state is plain Python floats: a streaming step is then a single
        # pass over the joints, far cheaper than a dozen tiny NumPy operations.
        self._w = [0.0] * n  # p_0 + dt sum_{j<k} (u'_j + beta'_j)
        self._s = [0.0] * n  # dt sum_{j<k} r_j
        self._r = [0.0] * n
        self._u_prev = [0.0] * n
        self._beta_prev = [0.0] * n
        self._first = np.full(n, -1, dtype=np.int64)  # first crossing sample per joint
        if self._compiled is not None:  # it then holds the state instead of the lists above
            self._compiled.reset()

    @property
    def samples_seen(self) -> int:
        """Samples processed since the start or the last reset."""
        return self._k

    @property
    def residual(self) -> np.ndarray:
        """The latest residual ``r_k`` (zeros before the first sample)."""
        return self._compiled.residual if self._compiled is not None else np.array(self._r)

    @property
    def time(self) -> float:
        """Time of the latest sample."""
        return self.t0 + (self._k - 1) * self.dt

    @property
    def first_crossing(self) -> np.ndarray:
        """Time each joint first crossed its threshold, NaN where it has not."""
        return np.where(self._first >= 0, self.t0 + self._first * self.dt, np.nan)

    @property
    def flagged(self) -> np.ndarray:
        """Joints that have crossed their thresholds (bool, shape (N,))."""
        return self._first >= 0

    @property
    def detection(self) -> Detection | None:
        """The first crossing since the start or reset, or None."""
        if not np.any(self._first >= 0):
            return None
        k = int(self._first[self._first >= 0].min())
        return Detection(time=self.t0 + k * self.dt, sample=k, joints=self._first == k)

    # --- the residual ----------------------------------------------------------------------

    def _increment(self, u_prev, u, beta_prev, beta):
        """``u'_{k-1} + beta'_{k-1}``, elementwise, the same expression in both modes."""
        if self.torque_input == "held":
            return u_prev + 0.5 * (beta_prev + beta)
        return 0.5 * (u_prev + u) + 0.5 * (beta_prev + beta)

    def _joint_input(self, value, name: str) -> np.ndarray:
        # A control loop's float64 (N,) arrays pass straight through: the hot
        # path checks finiteness once, on the result (see update()).
        if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == self._shape:
            return value
        return joint_vector(value, self.robot.dof, name)

    def update(self, q: ArrayLike, qd: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """Process one sample; return the residual ``r_k`` (shape (N,)).

        Parameters
        ----------
        q, qd : array_like, shape (N,)
            Measured joint positions and velocities at ``t_k``.
        u : array_like, shape (N,)
            The commanded torque at ``t_k`` (held until the next sample, with
            ``torque_input="held"``).

        Raises
        ------
        ValueError
            For a wrong shape, or a NaN or infinity in the inputs; the
            observer's state is then left as it was.
        """
        q = self._joint_input(q, "q")
        qd = self._joint_input(qd, "qd")
        u = self._joint_input(u, "u")
        compiled = self._compiled
        if compiled is not None:
            try:
                r = compiled.update(q, qd, u)
            except ValueError:  # not finite: say which input, as below
                self._refuse(q, qd, u)
            if compiled.above:
                self._note_sample(r.tolist())
            self._k += 1
            return r
        if self._terms is not None:
            terms = np.asarray(self._terms(q, qd), dtype=float)
            p, beta = terms[0], terms[1]
        elif self._rows_only:
            # The library rounds a lone state (math.cos) and a batch (vectorised
            # half-angle forms) differently in the last bits; a one-row batch
            # keeps streaming identical to run().
            q1, qd1 = q[None, :], qd[None, :]
            p = np.asarray(self.backend.momentum(q1, qd1), dtype=float)[0]
            beta = (np.asarray(self._ctqd(q1, qd1), dtype=float) - self.backend.gravity_torques(q1))[0]
        else:
            p = np.asarray(self.backend.momentum(q, qd), dtype=float)
            beta = np.asarray(self._ctqd(q, qd), dtype=float) - np.asarray(
                self.backend.gravity_torques(q), dtype=float
            )
        p, beta, u_list = p.tolist(), beta.tolist(), u.tolist()
        dt = self.dt
        if self._k == 0:
            w_new, s_new = p, self._s
        else:
            # The same IEEE operations, in the same order, as run()'s arrays.
            if self.torque_input == "held":
                inc = [a + 0.5 * (b + c) for a, b, c in zip(self._u_prev, self._beta_prev, beta, strict=True)]
            else:
                inc = [
                    0.5 * (a + d) + 0.5 * (b + c)
                    for a, d, b, c in zip(self._u_prev, u_list, self._beta_prev, beta, strict=True)
                ]
            w_new = [w + dt * x for w, x in zip(self._w, inc, strict=True)]
            s_new = [s + dt * r for s, r in zip(self._s, self._r, strict=True)]
        r_new = [g * ((a - b) - c) for g, a, b, c in zip(self._g_list, p, w_new, s_new, strict=True)]
        check = sum(r_new) + sum(u_list)  # NaN or infinity anywhere makes this non-finite
        # A NaN or infinity in q or qd reaches r now, one in u the next sample: check both before committing.
        if not math.isfinite(check):
            self._refuse(q, qd, u)
        self._w, self._s, self._r = w_new, s_new, r_new
        self._u_prev, self._beta_prev = u_list, beta
        if self._thresholds_list is not None and max(map(abs, r_new)) > self._lowest_threshold:
            self._note_sample(r_new)
        self._k += 1
        return np.array(r_new)

    def _refuse(self, q, qd, u):
        """Raise for a sample whose residual is not finite, naming the input at fault if one is."""
        for value, name in ((q, "q"), (qd, "qd"), (u, "u")):
            joint_vector(value, self.robot.dof, name)
        raise ArgumentError("q, qd: the dynamics at this state are not finite")

    def _note_sample(self, r: list) -> None:
        """Record the joints of sample ``k`` that cross their thresholds for the first time."""
        limits = self._thresholds_list
        assert limits is not None  # called only with thresholds
        for i, x in enumerate(r):
            if abs(x) > limits[i] and self._first[i] < 0:
                self._first[i] = self._k

    def run(self, Q: ArrayLike, QD: ArrayLike, U: ArrayLike) -> ObserverResult:  # noqa: N803 (logs)
        """Process a whole log at once; continue from the current state.

        Parameters
        ----------
        Q, QD, U : array_like, shape (T, N)
            Positions, velocities and commanded torques at ``t_k = t0 + k dt``.

        Returns
        -------
        ObserverResult
            The same numbers :meth:`update` gives sample by sample.  The
            observer is left after the last sample, so a log can be processed
            in pieces, or continued by :meth:`update`.
        """
        n = self.robot.dof
        Q, QD, U = samples(Q, n, "Q"), samples(QD, n, "QD"), samples(U, n, "U")
        t = Q.shape[0]
        if QD.shape[0] != t or U.shape[0] != t:
            raise ArgumentError(
                f"Q, QD, U: expected the same number of samples, got {t}, {QD.shape[0]}, {U.shape[0]}"
            )
        start = self._k
        if t == 0:
            return self._result(np.zeros((0, n)), start)
        if self._compiled is not None:
            R = self._compiled.run(Q, QD, U)
            self._note_crossings(np.abs(R), start)
            self._k = start + t
            return self._result(R, start)
        if self._terms is not None:
            terms = _terms_rows(self._terms, Q, QD)
            P, beta = terms[:, 0], terms[:, 1]
        else:
            P = call_rows(self.backend.momentum, Q, QD)
            beta = call_rows(self._ctqd, Q, QD) - call_rows(self.backend.gravity_torques, Q)
        # W_k = p_0 + dt sum_{j<k} (u'_j + beta'_j), as the running sum update() keeps.
        u_prev = np.vstack([np.array(self._u_prev)[None, :], U[:-1]])
        beta_prev = np.vstack([np.array(self._beta_prev)[None, :], beta[:-1]])
        steps = self.dt * self._increment(u_prev, U, beta_prev, beta)
        if start == 0:
            steps[0] = P[0]  # the first sample sets p_0
            w = np.cumsum(steps, axis=0)
        else:
            steps[0] = np.array(self._w) + steps[0]
            w = np.cumsum(steps, axis=0)
        X = P - w
        columns = []
        dt = self.dt
        # The sequential part, joint by joint on Python floats: the same IEEE
        # operations update() does, so the numbers match.
        for i in range(n):
            g = self._g_list[i]
            s = self._s[i]
            r = self._r[i]
            col = X[:, i].tolist()
            if start == 0:  # the first sample has no past to integrate
                r = g * (col[0] - s)
                out = [r]
                rest = col[1:]
            else:
                out = []
                rest = col
            append = out.append
            for x in rest:
                s = s + dt * r
                r = g * (x - s)
                append(r)
            columns.append(out)
            self._s[i] = s
        R = np.array(columns).T
        self._w = w[-1].tolist()
        self._r = R[-1].tolist()
        self._u_prev, self._beta_prev = U[-1].tolist(), beta[-1].tolist()
        self._note_crossings(np.abs(R), start)
        self._k = start + t
        return self._result(R, start)

    # --- detection ---------------------------------------------------------------------------

    def _note_crossings(self, magnitude: np.ndarray, start: int) -> None:
        if self.thresholds is None:
            return
        above = magnitude > self.thresholds
        hit = above.any(axis=0) & (self._first < 0)
        if hit.any():
            self._first[hit] = start + np.argmax(above[:, hit], axis=0)

    def _result(self, R: np.ndarray, start: int) -> ObserverResult:
        time = self.t0 + (start + np.arange(R.shape[0])) * self.dt
        above = np.zeros(R.shape, dtype=bool) if self.thresholds is None else np.abs(R) > self.thresholds
        return ObserverResult(
            time=time, residual=R, above=above, first_crossing=self.first_crossing, detection=self.detection
        )


def _terms_rows(fn, Q: np.ndarray, QD: np.ndarray) -> np.ndarray:
    """``observer_terms`` over a log, shape ``(T, 2, N)``: one batched call, or row by row if need be."""
    t, n = Q.shape
    try:
        out = np.asarray(fn(Q, QD), dtype=float)
    except (TypeError, ValueError):
        out = None
    if out is not None and out.shape == (t, 2, n):
        return out
    rows = [np.asarray(fn(q, qd), dtype=float) for q, qd in zip(Q, QD, strict=True)]
    return np.array(rows).reshape(t, 2, n)
