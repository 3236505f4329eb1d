"""Dual numbers ``a + b eps`` with ``eps**2 = 0``: exact first derivatives.

Running the recursion on dual numbers whose ``eps`` parts are the time
derivatives of the configuration (``d/dt cos q = -sin q qd``) gives the time
derivative of the result exactly, with no finite differences: this is how
symne computes ``Mdot`` and the O(N) ``Mdot qd`` behind ``C^T qd``.  The parts
may be floats, NumPy arrays (a batch) or SymPy expressions.
"""

from __future__ import annotations

from .algebra import mul, neg


class Dual:
    """A dual number; the real and ``eps`` parts may be any scalars."""

    __slots__ = ("re", "eps")
    # Keep NumPy from turning ``array * Dual`` into an object array: it must
    # defer to Dual.__rmul__ instead.
    __array_ufunc__ = None

    def __init__(self, re, eps=0.0):
        self.re = re
        self.eps = eps

    def __add__(self, other):
        if isinstance(other, Dual):
            return Dual(self.re + other.re, self.eps + other.eps)
        return Dual(self.re + other, self.eps)

    __radd__ = __add__

    def __sub__(self, other):
        if isinstance(other, Dual):
            return Dual(self.re - other.re, self.eps - other.eps)
        return Dual(self.re - other, self.eps)

    def __rsub__(self, other):
        return Dual(other - self.re, -self.eps)

    def __neg__(self):
        return Dual(-self.re, -self.eps)

    def __mul__(self, other):
        if isinstance(other, Dual):
            return Dual(self.re * other.re, self.re * other.eps + self.eps * other.re)
        return Dual(self.re * other, self.eps * other)

    __rmul__ = __mul__

    def __repr__(self) -> str:
        return f"Dual({self.re!r}, {self.eps!r})"


def real_part(x):
    """Real part of a dual, or ``x`` itself."""
    return x.re if isinstance(x, Dual) else x


def eps_part(x):
    """``eps`` part of a dual; 0 for a plain scalar (a constant) and for ``None``."""
    if isinstance(x, Dual):
        return x.eps
    return 0.0


def dual(re, eps, zero=0.0):
    """``Dual(re, eps)`` with ``None`` (exact zero) for either part; ``None`` if both are."""
    if re is None and eps is None:
        return None
    return Dual(zero if re is None else re, zero if eps is None else eps)


def lift_joint(q, cos, sin, qd, zero=0.0):
    """One joint's ``(q, cos q, sin q)`` as dual numbers along the velocity ``qd``.

    The ``eps`` parts are the time derivatives: ``q' = qd``,
    ``cos' = -sin qd``, ``sin' = cos qd``.  ``None`` is an exact zero, as in
    :mod:`symne.algebra`; a joint without an angle (``cos`` is ``None``: one
    that does not turn) keeps ``None`` for ``cos`` and ``sin``.  ``zero`` fills a
    ``None`` part of a dual in the caller's scalar type.
    """
    q = dual(q, qd, zero)
    if cos is None:
        return q, None, None
    return q, dual(cos, neg(mul(sin, qd)), zero), dual(sin, mul(cos, qd), zero)


def lift_joints(q, cos, sin, qd, zero=0.0):
    """:func:`lift_joint` over a chain: the lists ``(q, cos, sin)`` on dual numbers."""
    lifted = [lift_joint(*joint, zero) for joint in zip(q, cos, sin, qd, strict=True)]
    return [j[0] for j in lifted], [j[1] for j in lifted], [j[2] for j in lifted]
