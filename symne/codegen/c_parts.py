"""A large C routine written as a chain of smaller functions, so that the C compiler's time stays linear.

gcc's register allocation grows about quadratically with the size of a straight-line function: alone,
at ``-O1``, a 268-temporary routine of a dense 7-joint arm compiles in 0.13 s, a 527-temporary one in
0.37 s and a 930-temporary one in 1.2 s.  A routine with more than :data:`SPLIT_ABOVE` temporaries is
therefore split, in order, into parts of :data:`PART_SIZE`; each part is a function of its own
(``noinline``, or gcc would inline it back) that reads the temporaries of earlier parts it needs from a
scratch array ``t`` and stores there those later parts need.  The arithmetic is the same, operation
for operation, so the numbers are too.

Splitting costs run time: the scratch traffic, and the compiler no longer schedules across parts.  The
dense random 7R chain's composite Christoffel ``C`` (about 800 temporaries) takes 15-22 % longer split, at
``-O1`` and at ``-O3 -march=native`` alike.  A package of ``symne codegen`` is built once and called
for good, so it splits only above :data:`SPLIT_ABOVE`; :func:`symne.compile` builds in the user's
first call, so it splits from :data:`COMPILE_SPLIT_ABOVE` (:func:`splitting_above`).
"""

from __future__ import annotations

import contextlib
import contextvars

#: Routines of a package with more temporaries than this are split.  Below it a whole dense 7-joint
#: arm, every routine one function, builds in about 4 s at -O1 (target < 10 s).
SPLIT_ABOVE = 1000
#: The same for :func:`symne.compile`, whose cold compile of that arm (three routines of 790-840
#: temporaries) would take about 25 % longer whole, against its target of 10 s.
COMPILE_SPLIT_ABOVE = 600
_split_above = contextvars.ContextVar("split_above", default=None)


@contextlib.contextmanager
def splitting_above(temporaries: int):
    """Within the block, split routines with more than ``temporaries`` (or :data:`SPLIT_ABOVE`, if fewer)."""
    token = _split_above.set(temporaries)
    try:
        yield
    finally:
        _split_above.reset(token)


#: Temporaries per part.
PART_SIZE = 100


def c_parts(temporaries, printed_temporaries, results, printed_results):
    """The parts of a routine, or None when it is small enough to stay one function.

    Parameters
    ----------
    temporaries : sequence of (sympy.Symbol, sympy.Expr)
        The routine's temporaries, each using only earlier ones.
    printed_temporaries, printed_results : sequence
        ``(name, code)`` of each temporary and ``(index, code)`` of each result, as printed in C.
    results : sequence of sympy.Expr

    Returns
    -------
    dict or None
        ``{"size": slots of scratch, "parts": [{"loads": [(name, slot)], "temporaries": [(name, code)],
        "stores": [(slot, name)], "results": [(index, code)]}]}``; the last part computes the results.
    """
    limit = SPLIT_ABOVE if _split_above.get() is None else min(SPLIT_ABOVE, _split_above.get())
    if len(temporaries) <= limit:
        return None
    part_of = {symbol.name: k // PART_SIZE for k, (symbol, _) in enumerate(temporaries)}
    count = (len(temporaries) + PART_SIZE - 1) // PART_SIZE
    uses = [set() for _ in range(count)]  # names each part reads, from any part
    for k, (_, e) in enumerate(temporaries):
        uses[k // PART_SIZE].update(s.name for s in e.free_symbols)
    for e in results:
        uses[-1].update(s.name for s in e.free_symbols)
    # A temporary is kept in scratch if a later part reads it; slots in order of definition.
    later = [set().union(*uses[j + 1 :]) for j in range(count)]
    shared = [s.name for s, _ in temporaries if s.name in later[part_of[s.name]]]
    slot = {name: k for k, name in enumerate(shared)}
    parts = []
    for j in range(count):
        chunk = printed_temporaries[j * PART_SIZE : (j + 1) * PART_SIZE]
        parts.append(
            {
                "loads": [(name, slot[name]) for name in shared if part_of[name] < j and name in uses[j]],
                "temporaries": list(chunk),
                "stores": [(slot[name], name) for name, _ in chunk if name in slot],
                "results": list(printed_results) if j == count - 1 else [],
            }
        )
    return {"size": max(len(shared), 1), "parts": parts}
