"""Code printers: SymPy's C99 and NumPy printers, with joint-state symbols mapped to array slots.

The only changes to SymPy's printers are made where SymPy offers a hook:

* ``_print_Symbol`` maps the symbol of ``qd[2]`` (named ``qd_2``) to the array
  slot of the target, ``qd[2]`` in C and ``qd[..., 2]`` in batched NumPy;
* ``_print_Float`` prints the shortest decimal that reads back as the same
  double (SymPy's default keeps 15 digits in NumPy code, which loses bits);
* the C printer writes small integer powers as products, ``x*x`` rather than
  ``pow(x, 2)``, which compilers only expand for exponent 2 without
  ``-ffast-math``.
"""

from __future__ import annotations

from collections.abc import Mapping

from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import PRECEDENCE

#: Integer powers up to this exponent are written as products in C.
_MAX_PRODUCT_POWER = 4


class _SlotMixin:
    """Prints argument symbols as array slots; other symbols (temporaries) by name."""

    def __init__(self, slots: Mapping[str, str], settings=None):
        # order="none": print sums in their canonical argument order instead of sorting every
        # one again for display (most of the printing time of a large routine).
        super().__init__({"order": "none", **(settings or {})})
        self._slots = dict(slots)

    def _print_Symbol(self, expr):  # noqa: N802 - SymPy's printer hook names
        slot = self._slots.get(expr.name)
        return slot if slot is not None else super()._print_Symbol(expr)

    def _print_Float(self, expr):  # noqa: N802
        return repr(float(expr))


class CPrinter(_SlotMixin, C99CodePrinter):
    """C99 expressions over ``const double *`` arguments."""

    def _print_Pow(self, expr):  # noqa: N802
        base, exponent = expr.args
        if exponent.is_Integer and 2 <= int(exponent) <= _MAX_PRODUCT_POWER:
            factor = self.parenthesize(base, PRECEDENCE["Mul"])
            return "*".join([factor] * int(exponent))
        return super()._print_Pow(expr)


class BatchNumPyPrinter(_SlotMixin, NumPyPrinter):
    """NumPy expressions over arrays of shape ``(..., N)``."""


#: Slot patterns of an argument entry: ``q[3]`` in C (``const double *``), ``q[..., 3]`` in batched NumPy.
C_SLOT = "{name}[{i}]"
NUMPY_SLOT = "{name}[..., {i}]"
_STYLES = {"c": C_SLOT, "numpy": NUMPY_SLOT}


def slots(arguments, n: int, style: str) -> dict[str, str]:
    """Symbol name to array slot, for the arguments of one routine.

    ``style`` is ``"c"`` (``q[3]``), ``"numpy"`` (``q[..., 3]``), or a pattern
    (a target's, see :mod:`symne.codegen.targets`) with ``{name}`` and the index
    ``{i}`` counted from 0, or ``{i1}`` counted from 1 (Julia, MATLAB, Fortran).
    """
    pattern = _STYLES.get(style, style)
    return {f"{name}_{i}": pattern.format(name=name, i=i, i1=i + 1) for name in arguments for i in range(n)}
