"""Argument checks shared by the control classes: one-line errors naming the argument."""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentError


def _per_joint(value, n: int, name: str, expected: str) -> np.ndarray:
    """A scalar (broadcast) or ``n`` numbers as an ``(n,)`` float array; ``expected`` words the errors."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected {expected}, got {value!r}") from None
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ArgumentError(f"{name}: expected {expected}, got shape {a.shape}")
    return a


def positive_diagonal(value, n: int, name: str) -> np.ndarray:
    """A scalar or ``n`` positive finite numbers, as an ``(n,)`` array (a diagonal gain)."""
    a = _per_joint(value, n, name, f"a positive number or {n} positive numbers")
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ArgumentError(f"{name}: expected positive finite numbers, got {a.tolist()}")
    return a


def positive_number(value, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected a positive number, got {value!r}") from None
    if not np.isfinite(x) or x <= 0:
        raise ArgumentError(f"{name}: expected a positive number, got {value!r}")
    return x


def joint_vector(value, n: int, name: str) -> np.ndarray:
    """``n`` finite numbers (or a scalar broadcast to ``n``) as an ``(n,)`` array."""
    a = _per_joint(value, n, name, f"{n} numbers (one per joint)")
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{name}: expected finite numbers, got {a.tolist()}")
    return a


def samples(value, n: int, name: str) -> np.ndarray:
    """A logged signal: a float array of shape ``(T, n)`` with finite entries."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(
            f"{name}: expected an array of shape (T, {n}), got {type(value).__name__}"
        ) from None
    if a.ndim != 2 or a.shape[1] != n:
        raise ArgumentError(f"{name}: expected an array of shape (T, {n}), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ArgumentError(f"{name}: expected finite values, found NaN or infinity")
    return a


def call_rows(fn, *arrays) -> np.ndarray:
    """``fn`` over rows of ``(T, n)`` arrays: in one batched call when ``fn`` takes batches.

    The library and generated NumPy functions broadcast over a leading axis;
    a compiled single-state function (the generated C) returns one row or
    refuses a 2-D input, and is then called row by row.
    """
    t, n = arrays[0].shape
    try:
        out = np.asarray(fn(*arrays), dtype=float)
    except (TypeError, ValueError):
        out = None
    if out is not None and out.shape == (t, n):
        return out
    return np.array([np.asarray(fn(*row), dtype=float) for row in zip(*arrays, strict=True)]).reshape(t, n)
