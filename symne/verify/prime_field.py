"""Random evaluation in prime fields, vectorised: the exact engine's algebra.

The variables take random values in several prime fields at once (one trial
per prime); a NumPy array holds one residue per trial and per column, so all
``N`` columns of a matrix come out of one sweep of the recursion.  A non-zero
residual is a proof of failure (a zero polynomial has zero residues); a zero
one passes with the Schwartz-Zippel bound of :mod:`symne.verify.degrees`.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np

from ..errors import ArgumentError
from .algebras import Witness, exact_constant

# Primes below 2^31: a product of two residues fits in an int64 before it is
# reduced, so NumPy does the field arithmetic.  p = 3 (mod 4) keeps -1 a
# non-square, so 1 + t^2 never vanishes and every t gives a circle point.
_PRIME_LIMIT = 2**31


@lru_cache(maxsize=1)
def _primes_3_mod_4(count: int = 64) -> tuple[int, ...]:
    from sympy import prevprime

    out: list[int] = []
    p = _PRIME_LIMIT
    while len(out) < count:
        p = prevprime(p)
        if p % 4 == 3:
            out.append(p)
    return tuple(out)


class ModArray:
    """Residues of one scalar, one row per trial (each row in its own prime field).

    ``v`` has shape ``(T, k)``: ``T`` trials, and ``k`` = 1 or a batch of
    columns; ``mod`` is the ``(T, 1)`` array of primes.  Every operation
    reduces at once, so entries stay below 2^31.
    """

    __slots__ = ("v", "mod")
    __array_ufunc__ = None  # NumPy must defer to our reflected operators

    def __init__(self, v, mod):
        self.v = v
        self.mod = mod

    def _other(self, other):
        if isinstance(other, ModArray):
            return other.v
        if isinstance(other, int):
            return other
        return NotImplemented

    def __add__(self, other):
        o = self._other(other)
        if o is NotImplemented:
            return NotImplemented
        return ModArray((self.v + o) % self.mod, self.mod)

    __radd__ = __add__

    def __sub__(self, other):
        o = self._other(other)
        if o is NotImplemented:
            return NotImplemented
        return ModArray((self.v - o) % self.mod, self.mod)

    def __rsub__(self, other):
        o = self._other(other)
        if o is NotImplemented:
            return NotImplemented
        return ModArray((o - self.v) % self.mod, self.mod)

    def __neg__(self):
        return ModArray((-self.v) % self.mod, self.mod)

    def __mul__(self, other):
        o = self._other(other)
        if o is NotImplemented:
            return NotImplemented
        if isinstance(o, int):
            o = o % self.mod  # keep the product inside int64
        return ModArray((self.v * o) % self.mod, self.mod)

    __rmul__ = __mul__

    def __repr__(self) -> str:
        return f"ModArray({self.v.tolist()})"


class PrimeFieldAlgebra:
    """Random evaluation in ``trials`` prime fields at once (NumPy, vectorised).

    Parameters
    ----------
    trials : int
        Independent random points, each in its own prime field ``F_p``, ``p < 2^31``.
    seed : int
        Seed of the random points (runs are reproducible).
    assignment : dict name -> Fraction, optional
        Fixed rational values instead of random ones (certificates).
    """

    kind = "exact"

    def __init__(self, trials: int = 2, seed: int = 0, assignment: dict | None = None):
        if trials < 1:
            raise ArgumentError(f"trials: expected at least 1, got {trials}")
        self.primes = _primes_3_mod_4()[:trials]
        if len(self.primes) < trials:
            raise ArgumentError(f"trials: at most {len(_primes_3_mod_4())} supported, got {trials}")
        self.mod = np.array(self.primes, dtype=np.int64).reshape(-1, 1)
        self.trials = trials
        self._rng = np.random.default_rng(seed)
        self._assignment = assignment
        self.zero = ModArray(np.zeros((trials, 1), dtype=np.int64), self.mod)

    # -- values ------------------------------------------------------------------------

    def _random(self):
        return (self._rng.integers(0, 2**62, size=(self.trials, 1), dtype=np.int64) % self.mod).astype(
            np.int64
        )

    def _residue(self, x: Fraction) -> np.ndarray:
        x = Fraction(x)
        out = []
        for p in self.primes:
            if x.denominator % p == 0:
                raise ArgumentError(f"constant {x}: its denominator is divisible by the prime {p}")
            out.append(x.numerator * pow(x.denominator, -1, p) % p)
        return np.array(out, dtype=np.int64).reshape(-1, 1)

    def values(self, variables):
        """Random values; each ``(cos, sin)`` pair is a random point on the circle."""
        if self._assignment is not None:
            return {v.name: ModArray(self._residue(self._assignment[v.name]), self.mod) for v in variables}
        out = {}
        circle = {}
        for v in variables:
            if v.role is None:
                out[v.name] = ModArray(self._random(), self.mod)
            elif v.pair not in circle:
                circle[v.pair] = self._circle_point()
        for v in variables:
            if v.role is not None:
                c, s = circle[v.pair]
                out[v.name] = c if v.role == "cos" else s
        return out

    def _circle_point(self):
        """``((1 - t^2) / (1 + t^2), 2 t / (1 + t^2))`` for a random ``t``."""
        t = self._random()
        tt = t * t % self.mod
        inv = np.array(
            [
                pow(int(d), -1, int(p))
                for d, p in zip(((1 + tt) % self.mod).ravel(), self.primes, strict=True)
            ],
            dtype=np.int64,
        ).reshape(-1, 1)
        c = (1 - tt) % self.mod * inv % self.mod
        s = 2 * t % self.mod * inv % self.mod
        return ModArray(c, self.mod), ModArray(s, self.mod)

    def const(self, x):
        return exact_constant(x, lambda f: ModArray(self._residue(f), self.mod), integers=False)

    # -- matrices: arrays of shape (T, N, N) ---------------------------------------------

    def units(self, n: int):
        """One batch: entry ``k`` is 1 in column ``k``, so a sweep yields every column."""
        eye = np.eye(n, dtype=np.int64)
        return [[ModArray(eye[k : k + 1, :], self.mod) for k in range(n)]]

    def _full(self, x, n):
        if x is None:
            return np.zeros((self.trials, n), dtype=np.int64)
        if isinstance(x, int):
            return np.broadcast_to(x % self.mod, (self.trials, n))
        return np.broadcast_to(x.v, (self.trials, n))

    def matrix(self, columns):
        (batch,) = columns
        n = len(batch)
        return np.stack([self._full(x, n) for x in batch], axis=1)  # (T, i, j)

    def _mod3(self):
        return self.mod.reshape(-1, 1, 1)

    def combine(self, terms):
        out = 0
        for coef, m, transposed in terms:
            x = m.transpose(0, 2, 1) if transposed else m
            out = (out + (coef % self._mod3()) * x) % self._mod3()
        return out

    def vector(self, values):
        return np.stack([self._full(x, 1)[:, 0] for x in values], axis=1)  # (T, n)

    def matvec(self, m, v, transposed=False):
        x = m.transpose(0, 2, 1) if transposed else m
        vv = v if isinstance(v, np.ndarray) else self.vector(v)
        return ((x * vv[:, None, :]) % self._mod3()).sum(axis=2) % self.mod

    def vcombine(self, terms):
        out = 0
        for coef, v in terms:
            vv = v if isinstance(v, np.ndarray) else self.vector(v)
            out = (out + (coef % self.mod) * vv) % self.mod
        return out

    def judge_matrix(self, terms, upper=False, describe=True):
        m = self.combine(terms)
        nonzero = m != 0
        if upper:
            nonzero = nonzero & np.triu(np.ones(m.shape[1:], dtype=bool))[None]
        hits = np.argwhere(nonzero.any(axis=0))
        if len(hits) == 0:
            return None
        i, j = (int(k) for k in hits[0])  # argwhere is row-major: the first row, then column
        t = int(np.flatnonzero(nonzero[:, i, j])[0])
        return Witness(entry=(i + 1, j + 1), value=str(int(m[t, i, j])), trial=t, prime=self.primes[t])

    def judge_vector(self, terms, describe=True):
        vv = self.vcombine(terms)
        nonzero = vv != 0
        hits = np.flatnonzero(nonzero.any(axis=0))
        if len(hits) == 0:
            return None
        i = int(hits[0])
        t = int(np.flatnonzero(nonzero[:, i])[0])
        return Witness(entry=(i + 1, None), value=str(int(vv[t, i])), trial=t, prime=self.primes[t])
