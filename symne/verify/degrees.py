"""Degree bounds through the same sweeps: the Schwartz-Zippel degree of the exact engine.

No values at all: every scalar is an upper bound on a polynomial's degree per
group of variables, so running the checks on :class:`DegreeAlgebra` bounds the
degree of every residual without working it out by hand.
"""

from __future__ import annotations

from itertools import zip_longest

from .algebras import circle_pairs, exact_constant


class Degree:
    """Upper bounds on the degree of a polynomial, per group of variables.

    Group 0 holds the free variables, group ``k`` the ``k``-th circle pair
    (a missing trailing group is degree 0).  ``+`` and ``-`` take the maximum
    per group, ``*`` the sum: upper bounds of the true degrees, whatever
    cancels.  ``bounds is None`` is an exact zero.
    """

    __slots__ = ("bounds",)

    def __init__(self, bounds):
        self.bounds = bounds

    def __add__(self, other):
        if type(other) is not Degree:
            if not isinstance(other, int):
                return NotImplemented
            other = Degree(()) if other != 0 else Degree(None)
        a, b = self.bounds, other.bounds
        if a is None or a == b:
            return other
        if b is None:
            return self
        if len(a) == 1 and len(b) == 1:  # one group (the world formulation): the fast path
            return self if a[0] >= b[0] else other
        return Degree(tuple(max(x, y) for x, y in zip_longest(a, b, fillvalue=0)))

    __radd__ = __add__
    __sub__ = __add__
    __rsub__ = __add__

    def __neg__(self):
        return self

    def __mul__(self, other):
        if type(other) is not Degree:
            if not isinstance(other, int):
                return NotImplemented
            return self if other != 0 else Degree(None)
        a, b = self.bounds, other.bounds
        if a is None or b is None:
            return Degree(None)
        if len(a) == 1 and len(b) == 1:
            return Degree((a[0] + b[0],))
        return Degree(tuple(x + y for x, y in zip_longest(a, b, fillvalue=0)))

    __rmul__ = __mul__

    def __repr__(self) -> str:
        return f"Degree({self.bounds})"


class DegreeAlgebra:
    """Degree bounds through the same sweeps; a matrix is one bound for all its entries.

    The Schwartz-Zippel bound of a residual ``P`` evaluated at a random point
    (circle pairs through ``t -> ((1 - t^2), 2t) / (1 + t^2)``) is
    ``degree / p`` with ``degree = d_free + 2 * sum(d_pair)``: clearing the
    denominators ``(1 + t^2)^d_pair`` gives a polynomial of at most that degree.
    """

    kind = "degree"

    def __init__(self, variables):
        self._pairs = [c for c, _ in circle_pairs(variables)]
        self._groups = 1 + len(self._pairs)
        self.zero = Degree(None)

    def _unit(self, group):
        return Degree(tuple(1 if g == group else 0 for g in range(self._groups)))

    def values(self, variables):
        pair_group = {}
        for v in variables:
            if v.role is not None and v.pair not in pair_group:
                pair_group[v.pair] = 1 + len(pair_group)
        return {v.name: self._unit(0 if v.role is None else pair_group[v.pair]) for v in variables}

    def const(self, x):
        return exact_constant(x, lambda _: Degree((0,) * self._groups), integers=False)

    def units(self, n: int):
        return [[Degree((0,) * self._groups)] * n]

    def _max(self, items):
        out = Degree(None)
        for x in items:
            if x is not None:
                out = out + x
        return out

    def matrix(self, columns):
        return self._max(x for col in columns for x in col)

    def combine(self, terms):
        return self._max(m for _, m, _ in terms)

    def vector(self, values):
        return self._max(values)

    def matvec(self, m, v, transposed=False):
        vv = v if isinstance(v, Degree) else self.vector(v)
        return m * vv

    def vcombine(self, terms):
        return self._max(v if isinstance(v, Degree) else self.vector(v) for _, v in terms)

    def judge_matrix(self, terms, upper=False, describe=True):
        return self.combine(terms)

    def judge_vector(self, terms, describe=True):
        return self.vcombine(terms)

    @staticmethod
    def schwartz_zippel_degree(d: Degree) -> int:
        """Degree of the cleared numerator: ``d_free + 2 * sum(d_pair)`` (0 for an exact zero)."""
        if d.bounds is None:
            return 0
        free, *pairs = d.bounds or (0,)
        return free + 2 * sum(pairs)
