"""The 16 variants of the modified Newton-Euler algorithm NE*.

A variant is four bits ``i1 i2 i3 i4`` in the paper's order.  Each picks which
factor of a velocity-quadratic term takes the auxiliary velocity ``qd_a``:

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
"""

from __future__ import annotations

from functools import total_ordering

from .errors import ArgumentError


@total_ordering
class Variant:
    """One of the 16 NE* variants, written as its four bits, e.g. ``Variant("0001")``."""

    __slots__ = ("bits",)

    def __init__(self, bits: str | Variant):
        if isinstance(bits, Variant):
            bits = str(bits)
        if not isinstance(bits, str) or len(bits) != 4 or set(bits) - {"0", "1"}:
            raise ArgumentError(f"variant: expected four bits such as '0001', got {bits!r}")
        self.bits = tuple(int(b) for b in bits)

    @classmethod
    def all(cls) -> list[Variant]:
        """The 16 variants in binary order, ``0000`` to ``1111``."""
        return [cls(format(k, "04b")) for k in range(16)]

    @property
    def aar(self) -> int:
        return self.bits[0]

    @property
    def origin(self) -> int:
        return self.bits[1]

    @property
    def com(self) -> int:
        return self.bits[2]

    @property
    def torque(self) -> int:
        return self.bits[3]

    def dual(self) -> Variant:
        """The variant with every bit flipped: swapping ``qd`` and ``qd_a`` maps one to the other."""
        return Variant("".join(str(1 - b) for b in self.bits))

    def __str__(self) -> str:
        return "".join(str(b) for b in self.bits)

    def __repr__(self) -> str:
        return f"Variant({str(self)!r})"

    def __eq__(self, other) -> bool:
        if isinstance(other, str):
            return str(self) == other
        return isinstance(other, Variant) and self.bits == other.bits

    def __lt__(self, other: Variant) -> bool:
        return self.bits < Variant(other).bits

    def __hash__(self) -> int:
        return hash(self.bits)


#: The two skew-consistent variants found by the paper.
SKEW_CONSISTENT = (Variant("0001"), Variant("1110"))
