"""The numeric dynamics API: NE*, RNEA and the terms built from them.

Every function takes one state (arrays of shape ``(N,)``) or a batch (shape
``(..., N)``; arguments broadcast against each other) and returns NumPy
arrays.  A single state runs the recursion on Python floats, a batch on NumPy
arrays of the batch: the same code either way (:mod:`symne.recursion`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .dual import eps_part, lift_joints
from .errors import ArgumentError, ArgumentTypeError
from .link_terms import chain_constants, link_terms
from .model import Robot
from .recursion import ne_star_sweep
from .variants import Variant

__all__ = [
    "ne_star",
    "rnea",
    "mass_matrix",
    "mass_matrix_derivative",
    "gravity_torques",
    "coriolis_vector",
    "coriolis_matrix",
    "momentum",
    "coriolis_transpose_qd",
    "passivity_torque",
]


# A large batch runs in chunks of this many states.  Each array operation of the
# recursion then touches 64 kB, the few hundred intermediates of a sweep stay in
# the L2 cache instead of streaming through memory, and the Python overhead of an
# operation is still spread over thousands of states.  About 1.6x on 100 000 lwr3
# states against one chunk (benchmarks/bench_coriolis_transpose.py).
_CHUNK = 8192


# --- argument handling ----------------------------------------------------------


def _check_robot(robot: object) -> Robot:
    if not isinstance(robot, Robot):
        raise ArgumentTypeError(
            f"robot: expected a symne Robot (see symne.load_robot), got {type(robot).__name__}"
        )
    return robot


def check_states(
    robot: Robot, arrays: Mapping[str, ArrayLike], finite: bool = True
) -> tuple[tuple[int, ...], dict[str, NDArray[np.float64]]]:
    """Validate state arrays; return ``(broadcast shape, {name: float array})``.

    The checks, and their one-line errors, of every function here (and of
    :func:`symne.compile`'s methods, which check finiteness in C instead).
    """
    n = robot.dof
    checked = {}
    for name, value in arrays.items():
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ArgumentError(f"{name}: expected an array of numbers, got {type(value).__name__}") from None
        if a.ndim == 0 or a.shape[-1] != n:
            raise ArgumentError(
                f"{name}: expected shape (N,) or (..., N) with N = {n} joints of {robot.name!r}, "
                f"got shape {a.shape}"
            )
        if finite and not np.all(np.isfinite(a)):
            raise not_finite(name)
        checked[name] = a
    try:
        shapes = np.broadcast_shapes(*(a.shape for a in checked.values()))
    except ValueError:
        detail = ", ".join(f"{k} {a.shape}" for k, a in checked.items())
        raise ArgumentError(f"state arrays do not broadcast together: {detail}") from None
    return shapes, checked


def not_finite(name: str) -> ArgumentError:
    return ArgumentError(f"{name}: expected finite values, found NaN or infinity")


def _states(robot: Robot, **arrays: ArrayLike) -> tuple[tuple[int, ...], dict[str, list]]:
    """Validate and broadcast state arrays; return ``(batch_shape, {name: columns})``.

    Columns are per-joint scalars: Python floats for a single state, flat
    contiguous arrays for a batch.
    """
    n = robot.dof
    shapes, checked = check_states(robot, arrays)
    batch = shapes[:-1]
    columns: dict[str, list] = {}
    for name, a in checked.items():
        if batch == ():
            columns[name] = [float(x) for x in a]
        else:
            flat = np.broadcast_to(a, shapes).reshape(-1, n)
            columns[name] = [np.ascontiguousarray(flat[:, i]) for i in range(n)]
    return batch, columns


def _stack(batch: tuple[int, ...], values: Sequence[Any], n: int) -> NDArray[np.float64]:
    """Per-joint results (``None`` is zero) to an array of shape ``batch + (n,)``."""
    size = int(np.prod(batch)) if batch else 1
    out = np.zeros((size, n))
    for i, v in enumerate(values):
        if v is not None:
            out[:, i] = v
    return out.reshape(batch + (n,))


def _trig(q_cols: list) -> tuple[list, list]:
    """``(cos q_i, sin q_i)`` per joint, computed once per state or chunk.

    By the half-angle forms ``t = tan(q/2)``, ``cos = (1 - t^2)/(1 + t^2)``,
    ``sin = 2t/(1 + t^2)``: NumPy vectorises float64 ``tan`` but runs ``cos``
    and ``sin`` element by element (about 20 ns each, a quarter of a batched
    ``C^T qd`` on lwr3), and these are as accurate (a few ulp; near ``q = pi``
    ``t`` is about 1e16 and ``t^2`` stays finite).  A single state takes the
    same NumPy ``tan`` and the same IEEE operations, so a state gives bit for
    bit the same result alone as inside a batch (the momentum observer's
    streaming and batched residuals rely on this).
    """
    single = bool(q_cols) and isinstance(q_cols[0], float)
    if single:
        half_tan = np.tan(0.5 * np.array(q_cols)).tolist()
    else:
        half_tan = [np.tan(0.5 * x) for x in q_cols]
    cos, sin = [], []
    for t in half_tan:
        t2 = t * t
        d = 1.0 / (1.0 + t2)
        cos.append((1.0 - t2) * d)
        sin.append((t + t) * d)
    return cos, sin


def _terms(robot: Robot, q_cols: list, trig: tuple[list, list] | None = None) -> list:
    cos, sin = trig or _trig(q_cols)
    return link_terms(chain_constants(robot), q_cols, cos, sin)


def _dual_terms(robot: Robot, q_cols: list, qd_cols: list, trig: tuple[list, list] | None = None) -> list:
    """Link terms on dual numbers whose eps parts are the time derivatives along ``qd``."""
    cos, sin = trig or _trig(q_cols)
    return link_terms(chain_constants(robot), *lift_joints(q_cols, cos, sin, qd_cols))


def _evaluate(
    batch: tuple[int, ...],
    columns: dict[str, list],
    compute: Callable[[dict[str, list], tuple[int, ...]], NDArray[np.float64]],
) -> NDArray[np.float64]:
    """``compute(columns, rows)`` over a whole batch, chunk by chunk; shape ``batch + ...``.

    ``compute`` gets per-joint columns and the shape ``rows`` of the states
    they hold (``()`` for a single state, ``(m,)`` for a chunk), and returns
    an array of shape ``rows + ...``.  A large batch runs in chunks of
    :data:`_CHUNK` states so that the recursion's intermediates stay in cache.
    """
    if batch == ():
        return compute(columns, ())
    size = int(np.prod(batch))
    if size <= _CHUNK:
        out = compute(columns, (size,))
    else:
        parts = []
        for start in range(0, size, _CHUNK):
            chunk = {name: [col[start : start + _CHUNK] for col in cols] for name, cols in columns.items()}
            parts.append(compute(chunk, (min(_CHUNK, size - start),)))
        out = np.concatenate(parts)
    return out.reshape(batch + out.shape[1:])


def _base_acceleration(robot: Robot, gravity: bool) -> tuple | None:
    if not gravity:
        return None
    return tuple(None if g == 0 else -g for g in robot.gravity)


def _unit(n: int, j: int) -> list[int | None]:
    return [1 if k == j else None for k in range(n)]


def _columns(
    robot: Robot, rows: tuple[int, ...], sweep: Callable[[int], Sequence[Any]]
) -> NDArray[np.float64]:
    """Matrix whose column j is ``sweep(j)``, shape ``rows + (n, n)``."""
    n = robot.dof
    cols = [_stack(rows, sweep(j), n) for j in range(n)]
    return np.stack(cols, axis=-1)


# --- public API -------------------------------------------------------------------


def ne_star(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    qd_a: ArrayLike,
    qdd: ArrayLike,
    variant: str | Variant = "0001",
    gravity: bool = True,
) -> NDArray[np.float64]:
    """The modified Newton-Euler algorithm ``NE*(q, qd, qd_a, qdd)`` (paper, Sect. IV).

    Parameters
    ----------
    robot : Robot
    q, qd, qd_a, qdd : array_like, shape (N,) or (..., N)
        Position, velocity, auxiliary velocity and acceleration.
    variant : str or Variant
        The four bits ``i1 i2 i3 i4``; ``"0001"`` and ``"1110"`` give a
        skew-consistent Coriolis factorization.
    gravity : bool
        Include gravity (the paper's ``alpha = g0``) or not (``alpha = 0``).

    Returns
    -------
    numpy.ndarray, shape (..., N)
        ``M qdd + C*(q, qd) qd_a + g`` (``g`` only with gravity).
    """
    _check_robot(robot)
    variant = Variant(variant)
    batch, c = _states(robot, q=q, qd=qd, qd_a=qd_a, qdd=qdd)
    base = _base_acceleration(robot, gravity)

    def compute(c, rows):
        u = ne_star_sweep(_terms(robot, c["q"]), c["qd"], c["qd_a"], c["qdd"], variant, base)
        return _stack(rows, u, robot.dof)

    return _evaluate(batch, c, compute)


def rnea(
    robot: Robot, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, gravity: bool = True
) -> NDArray[np.float64]:
    """Inverse dynamics by the standard Newton-Euler algorithm: ``M qdd + c + g``.

    This is ``NE*`` with ``qd_a = qd`` (every variant agrees there).
    """
    _check_robot(robot)
    batch, c = _states(robot, q=q, qd=qd, qdd=qdd)
    base = _base_acceleration(robot, gravity)

    def compute(c, rows):
        u = ne_star_sweep(_terms(robot, c["q"]), c["qd"], c["qd"], c["qdd"], "0001", base)
        return _stack(rows, u, robot.dof)

    return _evaluate(batch, c, compute)


def mass_matrix(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """Joint-space inertia matrix ``M(q)``, column j = ``NE_0(q, 0, e_j)``; shape ``(..., N, N)``.

    Includes the reflected rotor inertias on the diagonal.
    """
    _check_robot(robot)
    batch, c = _states(robot, q=q)
    n = robot.dof

    def compute(c, rows):
        terms = _terms(robot, c["q"])
        return _columns(robot, rows, lambda j: ne_star_sweep(terms, None, None, _unit(n, j)))

    return _evaluate(batch, c, compute)


def mass_matrix_derivative(robot: Robot, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Exact ``Mdot = dM/dt`` along ``qd``, by one dual-number sweep per column."""
    _check_robot(robot)
    batch, c = _states(robot, q=q, qd=qd)
    n = robot.dof

    def compute(c, rows):
        terms = _dual_terms(robot, c["q"], c["qd"])

        def column(j):
            return [None if v is None else eps_part(v) for v in ne_star_sweep(terms, None, None, _unit(n, j))]

        return _columns(robot, rows, column)

    return _evaluate(batch, c, compute)


def gravity_torques(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """Gravity vector ``g(q) = NE_g(q, 0, 0)``."""
    _check_robot(robot)
    batch, c = _states(robot, q=q)
    base = _base_acceleration(robot, True)

    def compute(c, rows):
        return _stack(rows, ne_star_sweep(_terms(robot, c["q"]), None, None, None, "0001", base), robot.dof)

    return _evaluate(batch, c, compute)


def coriolis_vector(robot: Robot, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Coriolis and centrifugal vector ``c(q, qd) = NE_0(q, qd, 0)``."""
    _check_robot(robot)
    batch, c = _states(robot, q=q, qd=qd)

    def compute(c, rows):
        return _stack(rows, ne_star_sweep(_terms(robot, c["q"]), c["qd"], c["qd"], None), robot.dof)

    return _evaluate(batch, c, compute)


def coriolis_matrix(
    robot: Robot, q: ArrayLike, qd: ArrayLike, variant: str | Variant = "0001"
) -> NDArray[np.float64]:
    """Coriolis factorization ``C*(q, qd)``; column j is ``NE*_0(q, qd, e_j, 0)``.

    For the variants ``0001`` and ``1110``, ``Mdot = C* + C*^T``.  Shape ``(..., N, N)``.
    """
    _check_robot(robot)
    variant = Variant(variant)
    batch, c = _states(robot, q=q, qd=qd)
    n = robot.dof

    def compute(c, rows):
        terms = _terms(robot, c["q"])
        return _columns(robot, rows, lambda j: ne_star_sweep(terms, c["qd"], _unit(n, j), None, variant))

    return _evaluate(batch, c, compute)


def momentum(robot: Robot, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Generalized momentum ``p = M(q) qd = NE_0(q, 0, qd)``."""
    _check_robot(robot)
    batch, c = _states(robot, q=q, qd=qd)

    def compute(c, rows):
        return _stack(rows, ne_star_sweep(_terms(robot, c["q"]), None, None, c["qd"]), robot.dof)

    return _evaluate(batch, c, compute)


def coriolis_transpose_qd(
    robot: Robot, q: ArrayLike, qd: ArrayLike, method: str = "dual", variant: str | Variant = "0001"
) -> NDArray[np.float64]:
    """``C^T(q, qd) qd``, the velocity term of the momentum-observer residual.

    Parameters
    ----------
    method : {"dual", "sweeps"}
        ``"dual"`` (default, O(N)): ``Mdot qd - c``, which holds for every
        factorization with ``Mdot = C + C^T``; ``Mdot qd`` is the derivative
        of ``p = NE_0(q, 0, v)`` along ``qd`` with ``v = qd`` held fixed, one
        dual-number sweep, and ``c`` one real sweep.  ``"sweeps"`` is the
        paper's route (eq. 28): ``qd^T C*_i`` for each column, N sweeps.
    variant : str
        The NE* variant of the ``"sweeps"`` route (must be skew-consistent
        for the result to be ``C^T qd``).
    """
    _check_robot(robot)
    if method not in ("dual", "sweeps"):
        raise ArgumentError(f"method: expected 'dual' or 'sweeps', got {method!r}")
    variant = Variant(variant)
    batch, c = _states(robot, q=q, qd=qd)
    n = robot.dof

    def dual(c, rows):
        # Two sweeps: one on duals with qd = 0 (its eps part is Mdot qd), one
        # real for c; the link terms share one evaluation of cos and sin.
        trig = _trig(c["q"])
        mdot_qd = ne_star_sweep(_dual_terms(robot, c["q"], c["qd"], trig), None, None, c["qd"])
        cvec = ne_star_sweep(_terms(robot, c["q"], trig), c["qd"], c["qd"], None)
        out = [
            None if m is None and k is None else eps_part(m) - (0.0 if k is None else k)
            for m, k in zip(mdot_qd, cvec, strict=True)
        ]
        return _stack(rows, out, n)

    def sweeps(c, rows):
        terms = _terms(robot, c["q"])
        out = []
        for i in range(n):
            column = ne_star_sweep(terms, c["qd"], _unit(n, i), None, variant)
            out.append(sum((v * qd_k for v, qd_k in zip(column, c["qd"], strict=True) if v is not None), 0.0))
        return _stack(rows, out, n)

    return _evaluate(batch, c, dual if method == "dual" else sweeps)


def passivity_torque(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    qd_r: ArrayLike,
    qdd_r: ArrayLike,
    variant: str | Variant = "0001",
) -> NDArray[np.float64]:
    """``M qdd_r + C*(q, qd) qd_r + g`` in one NE* sweep (paper, eq. 25), without the PD terms."""
    return ne_star(robot, q, qd, qd_r, qdd_r, variant=variant, gravity=True)
