"""The variants of the modified Newton-Euler algorithm NE*: the paper's 16, and the Christoffel one.

A paper variant is four bits ``i1 i2 i3 i4`` in the paper's order.  Each picks
which factor of a velocity-quadratic term takes the auxiliary velocity ``qd_a``:

===  =====================  ==========================  ==========================
bit  term (paper, Sect. IV)  0                           1
===  =====================  ==========================  ==========================
i1   AAR, ``qd_i w_{i-1}xz``  ``qd_i (w_a,{i-1} x z)``     ``qd_a,i (w_{i-1} x z)``
i2   LAR', frame origin      ``w x (w_a x r_{i-1,i})``     ``w_a x (w x r_{i-1,i})``
i3   LAR, centre of mass     ``w x (w_a x r_{i,Bi})``      ``w_a x (w x r_{i,Bi})``
i4   TR, ``w x (I w)``       ``w x (I w_a)``               ``w_a x (I w)``
===  =====================  ==========================  ==========================

The paper (and symne's proof) finds only ``0001`` and its dual ``1110``
skew-consistent.

NE* is affine in its bits: each bit picks one of two velocity-bilinear terms,
and everything downstream is linear in those terms with bit-free coefficients.
So a bit may be a *weight* ``b`` in ``[0, 1]``, the term then being
``(1 - b) * (term at 0) + b * (term at 1)``.  ``Variant("christoffel")`` has
every weight 1/2: it is the average of ``0001`` and ``1110``, skew-consistent,
symmetric in ``(qd, qd_a)``, and therefore the Christoffel-symbol ``C`` (see
docs/verify.md for the proof).  Other weights, written ``"w:1/3"`` (all four
equal) or ``"w:1/3;1/2;0;1"``, exist to test the proof: they must fail it.
"""

from __future__ import annotations

from fractions import Fraction
from functools import total_ordering

from .errors import ArgumentError

CHRISTOFFEL_NAME = "christoffel"
_HALF = Fraction(1, 2)


def _weight(text: str, spec) -> Fraction:
    try:
        w = Fraction(text)
    except (ValueError, ZeroDivisionError):
        w = None
    if w is None or not 0 <= w <= 1:
        raise ArgumentError(f"variant: weight {text!r} in {spec!r} is not a fraction between 0 and 1")
    return w


def _parse(spec) -> tuple[Fraction, ...]:
    if not isinstance(spec, str):
        raise ArgumentError(f"variant: expected four bits such as '0001', or 'christoffel', got {spec!r}")
    text = spec.strip().lower()
    if text == CHRISTOFFEL_NAME:
        return (_HALF,) * 4
    if text.startswith("w:"):
        parts = text[2:].split(";")
        if len(parts) == 1:
            parts = parts * 4
        if len(parts) != 4:
            raise ArgumentError(
                f"variant: expected one weight or four ('w:1/3' or 'w:0;1/2;1;1'), got {spec!r}"
            )
        return tuple(_weight(p.strip(), spec) for p in parts)
    if len(text) != 4 or set(text) - {"0", "1"}:
        raise ArgumentError(f"variant: expected four bits such as '0001', or 'christoffel', got {spec!r}")
    return tuple(Fraction(int(b)) for b in text)


@total_ordering
class Variant:
    """An NE* variant: ``Variant("0001")``, or ``Variant("christoffel")`` (every weight 1/2).

    Attributes
    ----------
    weights : tuple of 4 Fraction
        The weight of each bit ``i1 i2 i3 i4`` (0 or 1 for the paper's variants).
    """

    __slots__ = ("weights",)

    def __init__(self, spec: str | Variant):
        self.weights = spec.weights if isinstance(spec, Variant) else _parse(spec)

    @classmethod
    def all(cls) -> list[Variant]:
        """The paper's 16 variants in binary order, ``0000`` to ``1111``."""
        return [cls(format(k, "04b")) for k in range(16)]

    @classmethod
    def weighted(cls, *weights: Fraction | int | str) -> Variant:
        """The variant with these weights: one for all four bits, or four, e.g. ``Fraction(1, 3)``."""
        if len(weights) == 1:
            weights = weights * 4
        return cls("w:" + ";".join(str(Fraction(w)) for w in weights))

    @property
    def is_paper(self) -> bool:
        """One of the paper's 16 (every weight 0 or 1)."""
        return all(w in (0, 1) for w in self.weights)

    @property
    def bits(self) -> tuple[int, ...]:
        """The four bits of a paper variant."""
        if not self.is_paper:
            raise ValueError(f"variant {self}: has weights, not bits")
        return tuple(int(w) for w in self.weights)

    @property
    def aar(self) -> Fraction:
        return self.weights[0]

    @property
    def origin(self) -> Fraction:
        return self.weights[1]

    @property
    def com(self) -> Fraction:
        return self.weights[2]

    @property
    def torque(self) -> Fraction:
        return self.weights[3]

    def dual(self) -> Variant:
        """Every weight ``b`` as ``1 - b``: swapping ``qd`` and ``qd_a`` maps a variant to its dual."""
        return Variant.weighted(*(1 - w for w in self.weights))

    def __str__(self) -> str:
        if self.is_paper:
            return "".join(str(int(w)) for w in self.weights)
        if self.weights == (_HALF,) * 4:
            return CHRISTOFFEL_NAME
        if len(set(self.weights)) == 1:
            return f"w:{self.weights[0]}"
        return "w:" + ";".join(str(w) for w in self.weights)

    def __repr__(self) -> str:
        return f"Variant({str(self)!r})"

    def __eq__(self, other) -> bool:
        if isinstance(other, str):
            try:
                other = Variant(other)
            except ValueError:
                return False
        return isinstance(other, Variant) and self.weights == other.weights

    def __lt__(self, other: Variant) -> bool:
        return self.weights < Variant(other).weights

    def __hash__(self) -> int:
        return hash(self.weights)


#: The two skew-consistent variants found by the paper.
SKEW_CONSISTENT = (Variant("0001"), Variant("1110"))
#: Every weight 1/2: the Christoffel-symbol factorization, by the recursion.
CHRISTOFFEL = Variant(CHRISTOFFEL_NAME)
#: The variants whose ``C*`` is a proven skew-consistent factorization.
FACTORIZATIONS = (*SKEW_CONSISTENT, CHRISTOFFEL)
